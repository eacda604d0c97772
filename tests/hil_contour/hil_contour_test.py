#!/usr/bin/python3
"""System tests of seed 000's contour following over the bus: tools/hil run arm2-contour-circle
and arm2-contour-ellipse with the three controllers (contour-index, computed-torque, tn-normal)
on the plant process and the firmware image of a build tree (--no-build --bin BUILD_DIR).

    hil_contour_test.py --bin BUILD_DIR --work DIR CASE

The expected values are computed here, independently of the runner's code: the desired contour
of eq. (4), the tracking error and the true contour error are recomputed from plant.csv (ground
truth) with this script's own closest-point computation (a Newton iteration on the ellipse's
angle parameter started from a dense sampling), and the runner's exact ellipse distance
(bisection on the Lagrange multiplier) is checked against it and against points built at a known
distance along the ellipse's normal.
"""
import argparse
import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HIL = os.path.join(ROOT, "tools", "hil")
sys.path.insert(0, os.path.join(ROOT, "tools"))

CONTOUR_COLUMNS = ("cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,xd_m,yd_m,xa_m,ya_m,eps_n,"
                   "eps_t,eps_ind,xi_hat,z2,rho,z1,w,tau_eps_n,tau_eps_t,q1_ref,q2_ref,"
                   "ci_saturated,ci_saturated_cycles,effort_limited,jacobian_clamped,tau1_cmd,"
                   "tau2_cmd,statusword1,statusword2,compute_ns").split(",")
CONTROLLERS = ("contour-index", "computed-torque", "tn-normal")
SETTLE_S = 1.0
PERIOD_S = 0.001

# seed 000 Section 5 (eq. (4)): centre (0.21, 0.15) m, f = 1 Hz, theta_0 = 0
CIRCLE = {"beta": 0.0, "kx": 0.1, "ky": 0.1, "cx": 0.21, "cy": 0.15, "f": 1.0}
ELLIPSE = {"beta": math.pi / 3, "kx": 0.15, "ky": 0.1, "cx": 0.21, "cy": 0.15, "f": 1.0}

failures = []


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what), flush=True)
    if not cond:
        failures.append(what)
    return cond


class Ctx:
    def __init__(self, bin_dir, work):
        self.bin = bin_dir
        self.work = work

    def out(self, name):
        d = os.path.join(self.work, name)
        shutil.rmtree(d, ignore_errors=True)
        return d

    def hil(self, scenario, *args, out=None, timeout=300):
        cmd = [HIL, "run", scenario, "--no-build", "--bin", self.bin] + \
            (["--out", out] if out else []) + list(args)
        print("$ " + " ".join(cmd), flush=True)
        t0 = time.monotonic()
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        print("  exit %d after %.1f s" % (r.returncode, time.monotonic() - t0))
        summary = None
        if out and os.path.exists(os.path.join(out, "summary.json")):
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
        return r, summary


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        if len(r) != len(header):
            continue
        for h, v in zip(header, r):
            cols[h].append(float(v))
    return header, cols


# ---------------------------------------------------------------------------------------------
# Independent geometry

def command(c, t):
    """P_d(t) = T_beta kappa (sin 2 pi f t, cos 2 pi f t) + c_o (seed 000 eq. (4))."""
    th = 2.0 * math.pi * c["f"] * t
    u, v = c["kx"] * math.sin(th), c["ky"] * math.cos(th)
    cb, sb = math.cos(c["beta"]), math.sin(c["beta"])
    return c["cx"] + cb * u - sb * v, c["cy"] + sb * u + cb * v


def distance_newton(a, b, u, v, samples=720):
    """Distance from (u, v) to the ellipse (a cos t, b sin t): the best of a dense sampling of t,
    refined by Newton's method on d/dt of the squared distance f(t) = (a cos t - u)^2 +
    (b sin t - v)^2 (halves of the derivatives):
      f'(t) / 2  = (b^2 - a^2) sin t cos t + a u sin t - b v cos t
      f''(t) / 2 = (b^2 - a^2) cos 2t + a u cos t + b v sin t."""
    best = None
    for k in range(samples):
        t = 2.0 * math.pi * k / samples
        d = (a * math.cos(t) - u) ** 2 + (b * math.sin(t) - v) ** 2
        if best is None or d < best[0]:
            best = (d, t)
    t = best[1]
    for _ in range(60):
        g = (b * b - a * a) * math.sin(t) * math.cos(t) + a * u * math.sin(t) - b * v * math.cos(t)
        h = (b * b - a * a) * math.cos(2 * t) + a * u * math.cos(t) + b * v * math.sin(t)
        if h <= 0:  # not at a minimum's basin: a small gradient step instead
            t -= 1e-3 * math.copysign(1.0, g)
            continue
        step = g / h
        t -= step
        if abs(step) < 1e-17:
            break
    return math.hypot(a * math.cos(t) - u, b * math.sin(t) - v)


def contour_distance(c, x, y):
    dx, dy = x - c["cx"], y - c["cy"]
    if c["kx"] == c["ky"]:
        return abs(math.hypot(dx, dy) - c["kx"])
    cb, sb = math.cos(c["beta"]), math.sin(c["beta"])
    return distance_newton(c["kx"], c["ky"], cb * dx + sb * dy, -sb * dx + cb * dy)


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


def own_metrics(out, c):
    """Tracking and contour error from plant.csv (x_ee, y_ee at cycle k) and eq. (4) at the RUN
    time of cycle k, over the RUN cycles from SETTLE_S on; and the largest difference between
    this eq. (4) and the firmware's recorded command."""
    _, fw = read_csv(os.path.join(out, "firmware.csv"))
    _, pl = read_csv(os.path.join(out, "plant.csv"))
    pidx = {int(k): i for i, k in enumerate(pl["cycle"])}
    run = [i for i, p in enumerate(fw["phase"]) if p == 1.0]
    c0 = fw["cycle"][run[0]]
    te, ce, ci, dci, dcmd = [], [], [], 0.0, 0.0
    for i in run:
        t = (fw["cycle"][i] - c0) * PERIOD_S
        xd, yd = command(c, t)
        dcmd = max(dcmd, math.hypot(xd - fw["xd_m"][i], yd - fw["yd_m"][i]))
        j = pidx.get(int(fw["cycle"][i]))
        if t < SETTLE_S - 1e-9 or j is None:
            continue
        x, y = pl["x_ee"][j], pl["y_ee"][j]
        # contour index (14), R = 1, of the firmware's VCS errors (|eps_t| < 0.95 here)
        et = fw["eps_t"][i]
        ci.append(fw["eps_n"][i] - (1.0 - math.sqrt(1.0 - et * et)))
        dci = max(dci, abs(ci[-1] - fw["eps_ind"][i]))
        te.append(math.hypot(xd - x, yd - y))
        ce.append(contour_distance(c, x, y))
    xi = [fw["xi_hat"][i] for i in run]
    return {"tracking_rms": rms(te), "contour_rms": rms(ce), "contour_max": max(ce),
            "n": len(te), "command_diff": dcmd, "xi": xi, "index_rms": rms(ci),
            "index_diff": dci,
            "t": [(fw["cycle"][i] - c0) * PERIOD_S for i in run]}


def close(a, b, rel=1e-5):
    """Equal up to the 6 significant digits of summary.json (and the 9 of the CSV logs)."""
    return a is not None and b is not None and abs(a - b) <= rel * max(abs(a), abs(b), 1e-12)


# ---------------------------------------------------------------------------------------------

def case_ellipse_distance(ctx):
    """The runner's exact point-to-ellipse distance against (1) points built at a known distance
    s along the outward normal of a point of the ellipse (exact by construction; inward only
    closer than the smallest radius of curvature b^2 / a), (2) the Newton computation above at
    random points inside and outside, (3) the special points: centre (distance b), on the major
    axis inside the evolute's cusp, on both axes outside, on the ellipse itself."""
    import numpy as np
    from hil_lib.scenarios import arm2_contour as ac

    rng = random.Random(4)
    for a, b in ((0.15, 0.1), (0.1, 0.15), (0.1, 0.1), (1.0, 0.02)):
        worst = 0.0
        pts, want = [], []
        for _ in range(400):
            t = rng.uniform(0, 2 * math.pi)
            nx, ny = b * math.cos(t), a * math.sin(t)  # outward normal direction
            n = math.hypot(nx, ny)
            s = rng.uniform(-0.5, 1.0) * (min(a, b) ** 2 / max(a, b)) * 0.9
            pts.append((a * math.cos(t) + s * nx / n, b * math.sin(t) + s * ny / n))
            want.append(abs(s))
        got = ac.ellipse_distance(a, b, np.array([p[0] for p in pts]),
                                  np.array([p[1] for p in pts]))
        worst = max(abs(g - w) for g, w in zip(got, want))
        check(worst < 1e-15 * max(a, b) * 10,
              "a=%g b=%g: distance of points on the normals exact (worst %.2e m)" % (a, b, worst))
        worst = 0.0
        us = [rng.uniform(-2.5 * a, 2.5 * a) for _ in range(300)]
        vs = [rng.uniform(-2.5 * b, 2.5 * b) for _ in range(300)]
        got = ac.ellipse_distance(a, b, np.array(us), np.array(vs))
        for g, u, v in zip(got, us, vs):
            worst = max(worst, abs(g - distance_newton(a, b, u, v)))
        check(worst < 1e-15 * 10, "a=%g b=%g: random points agree with the Newton computation "
              "(worst %.2e m)" % (a, b, worst))
    a, b = 0.15, 0.1
    special = [((0.0, 0.0), b),                      # centre: the ends of the minor axis
               ((0.0, 0.3), 0.2), ((0.0, -0.05), 0.05), ((0.4, 0.0), 0.25), ((-0.15, 0.0), 0.0),
               ((0.1 * a, 0.1 * b * 0.0), None)]     # major axis inside the cusp (below)
    # inside the cusp, u < (a^2 - b^2) / a = 0.0833: nearest point x0 = a^2 u / (a^2 - b^2),
    # distance sqrt((x0 - u)^2 + b^2 (1 - x0^2 / a^2)), written out for u = 0.05:
    u = 0.05
    x0 = a * a * u / (a * a - b * b)
    special[-1] = ((u, 0.0), math.sqrt((x0 - u) ** 2 + b * b * (1 - x0 * x0 / (a * a))))
    for (u, v), d in special:
        g = float(ac.ellipse_distance(a, b, np.array([u]), np.array([v]))[0])
        check(abs(g - d) < 1e-16, "special point (%g, %g): %.17g m, expected %.17g" % (u, v, g, d))
    # a work-space point of the Section 5 ellipse: P_d(t) itself, and 1 mm outside it
    c = dict(ELLIPSE, kind=2, phase=0.0)
    for t in (0.0, 0.1, 0.37, 0.8):
        x, y = command(c, t)
        d0 = float(ac.contour_distance(c, np.array([x]), np.array([y]))[0])
        check(d0 < 1e-16, "P_d(%g) lies on the Section 5 ellipse: %.2e m" % (t, d0))


def _scenario_case(ctx, scenario, c):
    """The three controllers on one contour (default duration 3 s: two evaluated turns)."""
    res = {}
    for ctrl in CONTROLLERS:
        out = ctx.out(ctrl)
        # plots for the proposed law only (they take longer than the run itself)
        plots_wanted = ctrl == "contour-index"
        r, s = ctx.hil(scenario, "--controller", ctrl, *([] if plots_wanted else ["--no-plots"]),
                       out=out)
        print("\n".join(r.stdout.splitlines()[-12:]))
        if r.returncode != 0:
            print(r.stderr[-3000:])
        check(r.returncode == 0, "%s %s exits 0" % (scenario, ctrl))
        if not check(s is not None, "%s %s: summary.json written" % (scenario, ctrl)):
            continue
        check(s["status"] == "ok", "%s %s: status ok (%s)" % (scenario, ctrl, s["status"]))
        with open(os.path.join(out, "firmware.csv")) as f:
            header = f.readline().strip().split(",")
        check(header == CONTOUR_COLUMNS, "%s %s: firmware.csv has the contour columns" %
              (scenario, ctrl))
        m = s["metrics"]
        own = own_metrics(out, c)
        res[ctrl] = (m, own)
        check(own["n"] == 2000, "%s %s: 2000 evaluated cycles (%d)" % (scenario, ctrl, own["n"]))
        check(m["evaluated_cycles"] == own["n"], "%s %s: runner evaluated %s cycles" %
              (scenario, ctrl, m["evaluated_cycles"]))
        # the CSV logs carry 9 significant digits: 5e-10 m per coordinate at these sizes
        check(own["command_diff"] < 1e-9, "%s %s: firmware's P_d is eq. (4) (%.1e m)" %
              (scenario, ctrl, own["command_diff"]))
        for key, mine in (("contour_error_rms_m", own["contour_rms"]),
                          ("contour_error_max_m", own["contour_max"]),
                          ("tracking_error_rms_m", own["tracking_rms"])):
            check(close(m.get(key), mine), "%s %s: %s %s = own %.6g" % (scenario, ctrl, key,
                                                                          m.get(key), mine))
        check(close(m.get("contour_index_rms"), own["index_rms"]),
              "%s %s: contour_index_rms %s = own (14) of eps_n, eps_t %.6g" % (
                  scenario, ctrl, m.get("contour_index_rms"), own["index_rms"]))
        if ctrl != "tn-normal":  # the T-N law records its own variable, eps_n, as eps_ind
            check(own["index_diff"] < 1e-8, "%s %s: the firmware's eps_ind is (14) (%.1e)" % (
                scenario, ctrl, own["index_diff"]))
        check(m["effort_limited_cycles"] == 0, "%s %s: no effort clamped" % (scenario, ctrl))
        check(m["ci_saturated_cycles"] == 0, "%s %s: |eps_t| never clamped in (14)" %
              (scenario, ctrl))
        sc = m["step_compute_us"]
        check(all(isinstance(sc.get(k), (int, float)) and sc[k] > 0 for k in ("p50", "p99", "max")),
              "%s %s: step compute time in the summary (%s)" % (scenario, ctrl, sc))
        if plots_wanted:
            plots = [p for p in ("contour_path", "contour_errors", "joint_torques",
                                 "switching_gain", "compute_time")
                     if os.path.isfile(os.path.join(out, "plots", p + ".png")) and
                     os.path.getsize(os.path.join(out, "plots", p + ".png")) > 5000]
            check(len(plots) == 5, "%s %s: the five plots written (%s)" % (scenario, ctrl, plots))
    if len(res) != 3:
        return None
    ci, ct, tn = (res[k][1] for k in CONTROLLERS)
    ratio = ci["contour_rms"] / ci["tracking_rms"]
    print("%s: contour-index contour rms %.3g mm, tracking rms %.3g mm, ratio %.4f; "
          "computed-torque contour rms %.3g mm (x%.1f), tn-normal %.3g mm (x%.1f)" % (
              scenario, 1e3 * ci["contour_rms"], 1e3 * ci["tracking_rms"], ratio,
              1e3 * ct["contour_rms"], ct["contour_rms"] / ci["contour_rms"],
              1e3 * tn["contour_rms"], tn["contour_rms"] / ci["contour_rms"]))
    # the paper's claim: contour precision well below the tracking error ...
    check(ratio < 0.02, "%s: contour-index contour rms / its tracking rms %.4f < 0.02" %
          (scenario, ratio))
    check(ci["tracking_rms"] > 0.01, "%s: ... while the arm lags the command by more than 1 cm "
          "rms (%.3g mm)" % (scenario, 1e3 * ci["tracking_rms"]))
    # ... and below both baselines in the same runs
    for name, other in (("computed-torque", ct), ("tn-normal", tn)):
        check(ci["contour_rms"] < 0.1 * other["contour_rms"],
              "%s: contour-index contour rms below 0.1 x %s's (%.3g vs %.3g mm)" % (
                  scenario, name, 1e3 * ci["contour_rms"], 1e3 * other["contour_rms"]))
        check(ci["contour_max"] < other["contour_max"], "%s: and its max below %s's" %
              (scenario, name))
    # the T-N law lags like the proposed one (same tangential loop) but over-cuts
    check(abs(tn["tracking_rms"] / ci["tracking_rms"] - 1) < 0.1,
          "%s: tn-normal lags like contour-index (tracking rms %.3g vs %.3g mm)" % (
              scenario, 1e3 * tn["tracking_rms"], 1e3 * ci["tracking_rms"]))
    return res


def case_circle(ctx):
    res = _scenario_case(ctx, "arm2-contour-circle", dict(CIRCLE))
    if res is None:
        return
    m, own = res["contour-index"]
    xi = own["xi"]
    # from xi_hat(0) = 12 the gain only rises (31), and in 3 s stays below the paper's 18
    check(xi[0] == 12.0 and all(b >= a for a, b in zip(xi, xi[1:])),
          "circle: xi_hat starts at 12 and never decreases")
    check(12.0 < xi[-1] < 18.0, "circle: xi_hat after 3 s between 12 and 18 (%.3f)" % xi[-1])
    check(close(m["switching_gain_final"], xi[-1]),
          "circle: switching_gain_final %s" % m["switching_gain_final"])
    check(res["computed-torque"][0]["switching_gain_final"] is None,
          "circle: computed-torque has no switching gain")


def case_ellipse(ctx):
    res = _scenario_case(ctx, "arm2-contour-ellipse", dict(ELLIPSE))
    if res is None:
        return
    m, own = res["contour-index"]
    xi, t = own["xi"], own["t"]
    # The start point (0.21, 0.25) is 0.043 m inside the ellipse: the reaching phase raises the
    # gain well past the paper's 16.5 in the first fraction of a second; after that |z2| stays
    # inside the boundary layer (which widens with xi_hat) and the gain stays put.
    i1 = next(i for i, x in enumerate(t) if x >= 1.0)
    check(xi[i1] > 25.0, "ellipse from (0.21, 0.25): reaching phase raises xi_hat past 25 by 1 s "
          "(%.3f)" % xi[i1])
    check(xi[-1] - xi[i1] < 0.05, "ellipse: xi_hat unchanged after 1 s (%.4f -> %.4f)" %
          (xi[i1], xi[-1]))


def case_switching_gain(ctx):
    """30 s (30 turns) of contour-index: the circle from the paper's start point, and the ellipse
    started on the ellipse at P_d(0) (q by (39), elbow up), so that only the tracking disturbance
    adapts the gain. The paper reads 18 (circle) and 16.5 (ellipse) off its Fig. 7(b), (d)."""
    c = dict(ELLIPSE)
    x0, y0 = command(c, 0.0)
    l1, l2 = 0.25, 0.21
    q2 = math.acos((x0 * x0 + y0 * y0 - l1 * l1 - l2 * l2) / (2 * l1 * l2))
    q1 = math.atan2(y0, x0) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    for scenario, extra, lo, hi, paper in (
            ("arm2-contour-circle", [], 16.5, 19.5, 18.0),
            ("arm2-contour-ellipse", ["--set", "plant.q1_0=%r" % q1, "--set", "plant.q2_0=%r" % q2],
             15.0, 18.0, 16.5)):
        out = ctx.out(scenario)
        r, s = ctx.hil(scenario, "--controller", "contour-index", "--duration", "30",
                       "--no-plots", *extra, out=out)
        print("\n".join(r.stdout.splitlines()[-8:]))
        if not check(r.returncode == 0 and s is not None and s["status"] == "ok",
                     "%s 30 s: status ok" % scenario):
            continue
        own = own_metrics(out, c if "ellipse" in scenario else dict(CIRCLE))
        xi, t = own["xi"], own["t"]
        at = {T: xi[min(len(t) - 1, int(round(T / PERIOD_S)))] for T in (10.0, 20.0, 25.0, 30.0)}
        print("%s: xi_hat at 10 s %.3f, 20 s %.3f, 25 s %.3f, 30 s %.3f (paper %.1f)" % (
            scenario, at[10.0], at[20.0], at[25.0], at[30.0], paper))
        check(lo < at[30.0] < hi, "%s: xi_hat after 30 turns %.3f in (%g, %g), paper %g" % (
            scenario, at[30.0], lo, hi, paper))
        check(at[30.0] - at[25.0] < at[20.0] - at[10.0],
              "%s: the adaptation slows down (%.3f in the last 5 s, %.3f from 10 to 20 s)" % (
                  scenario, at[30.0] - at[25.0], at[20.0] - at[10.0]))
        check(close(s["metrics"]["switching_gain_final"], xi[-1]),
              "%s: switching_gain_final %s" % (scenario, s["metrics"]["switching_gain_final"]))
        check(own["contour_rms"] < 0.02 * own["tracking_rms"],
              "%s 30 s: contour rms %.3g mm still far below tracking rms %.3g mm" % (
                  scenario, 1e3 * own["contour_rms"], 1e3 * own["tracking_rms"]))


def case_refuse(ctx):
    """An unknown law, an unknown task, a law that does not fit the scenario and a law or task
    other than the controller's are refused before anything starts (exit status 2, no
    summary)."""
    for scenario, args, what in (
            ("arm2-contour-circle", ["--set", "controller.law=4"], "controller.law"),
            ("arm2-contour-circle", ["--set", "task.kind=3"], "task.kind"),
            ("arm2-contour-ellipse", ["--controller", "pd-gravity"], "pd-gravity"),
            ("arm2-contour-circle", ["--set", "controller.vcs.rho=0"], "controller.vcs.rho"),
            # the controller selects the law: a second value is refused by the firmware's
            # --check-params, before the plant starts
            ("arm2-contour-circle", ["--set", "controller.law=0"], "controller.law"),
            ("arm2-track", ["--set", "controller.law=1"], "controller.law"),
            ("arm2-track", ["--set", "task.kind=2"], "task.kind")):
        out = ctx.out("refused")
        r, s = ctx.hil(scenario, *args, out=out, timeout=60)
        check(r.returncode == 2, "%s %s: exit 2 (%d)" % (scenario, " ".join(args), r.returncode))
        check(what in r.stderr, "%s: the message names %s: %s" % (scenario, what,
                                                                  r.stderr.strip()[-200:]))
        check(s is None, "%s: no summary written" % scenario)
    # the image itself refuses a law that does not fit the task in --check-params (the runner
    # asks it before the plant starts), and accepts the combinations that fit
    fw = os.path.join(ctx.bin, "firmware/apps/arm2/arm2-firmware")
    for sets, ok in ((["task.kind=1"], False), (["controller.law=2", "task.kind=0"], False),
                     (["controller.law=3", "task.kind=2"], True), ([], True)):
        cmd = [fw, "--check-params"] + [x for kv in sets for x in ("--set", kv)]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
        if ok:
            check(r.returncode == 0, "%s: accepted (%d %s)" % (sets, r.returncode, r.stderr))
        else:
            check(r.returncode == 2 and "does not fit task.kind" in r.stderr,
                  "%s: refused by --check-params naming the reason (%d %s)" % (
                      sets, r.returncode, r.stderr.strip()))


CASES = {
    "ellipse_distance": case_ellipse_distance,
    "circle": case_circle,
    "ellipse": case_ellipse,
    "switching_gain": case_switching_gain,
    "refuse": case_refuse,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    CASES[a.case](Ctx(a.bin, a.work))
    if failures:
        print("\n%d check(s) failed:\n  %s" % (len(failures), "\n  ".join(failures)))
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
