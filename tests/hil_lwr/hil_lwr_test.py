#!/usr/bin/python3
"""System tests of seed 004 on the LWR4+: tools/hil runs of lwr-cutting and lwr-folding with the
plant process and the firmware image of a build tree (--no-build --bin BUILD_DIR), one case per
CTest test.

    hil_lwr_test.py --bin BUILD_DIR --work DIR CASE       CASE: cutting, folding, push_off

The checks recompute what they assert from the run's CSV files with code of this script, never
with the runner's: psi* from the plant's true tool pose against the tasks' geometry (an own
nearest-pose search: a dense grid over the parameters refined by golden-section steps), the
errors, path lengths, the sphere's force law and the passivity balance.
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HIL = os.path.join(ROOT, "tools", "hil")
PHASE_RUN = 1

# seed 004, Section VI (and ../shared/seeds/README.md)
P_C = np.array([0.0, 0.5585, -0.0869])
R_SPHERE = 0.2
V1 = np.array([0.0, 0.0, 1.0])
V2 = np.array([0.5736, -0.8192, 0.0])
Q_START = np.array([-0.0001, 0.8870, -0.4618, 0.0])
SIGMA_MAX = 0.125
P0 = np.array([-0.294, 0.6308, 0.167])
V_PLANE = np.array([0.0, -0.34, 0.93])
LAMBDA = np.array([1.0, 0.0, 0.0])
Q_D0 = np.array([0.0607, 0.0073, 0.9846, 0.1631])
P_LAMBDA = np.array([0.0, 0.69, 0.005])

failures = []


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what), flush=True)
    if not cond:
        failures.append(what)
    return cond


# ---- quaternions (scalar first, Hamilton product), written here ----------------------------

def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(np.asarray(a), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def qaxis(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    angle = np.asarray(angle, dtype=float)
    return np.concatenate([np.cos(angle / 2)[..., None],
                           np.sin(angle / 2)[..., None] * axis], axis=-1)


class Run:
    def __init__(self, out):
        self.out = out
        with open(os.path.join(out, "summary.json")) as f:
            self.summary = json.load(f)
        self.fw = read_csv(os.path.join(out, "firmware.csv"))
        self.plant = read_csv(os.path.join(out, "plant.csv"))
        pidx = {int(c): i for i, c in enumerate(self.plant["cycle"])}
        run = np.nonzero(self.fw["phase"] == PHASE_RUN)[0]
        self.fi = np.array([i for i in run if int(self.fw["cycle"][i]) in pidx])
        self.pi = np.array([pidx[int(self.fw["cycle"][i])] for i in self.fi])
        self.metrics = self.summary.get("metrics", {})

    def p(self, name):
        return self.plant[name][self.pi]

    def f(self, name):
        return self.fw[name][self.fi]

    def tool(self):
        pos = np.stack([self.p("x"), self.p("y"), self.p("z")], axis=1)
        q = np.stack([self.p("qw"), self.p("qx"), self.p("qy"), self.p("qz")], axis=1)
        return pos, q


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:] if len(r) == len(header)])
    return {n: data[:, i] for i, n in enumerate(header)}


def hil(ctx, scenario, controller, name, *sets, extra=(), timeout=240):
    out = os.path.join(ctx.work, name)
    shutil.rmtree(out, ignore_errors=True)
    cmd = [HIL, "run", scenario, "--controller", controller, "--no-build", "--bin", ctx.bin,
           "--out", out, "--no-plots"]
    for s in sets:
        cmd += ["--set", s]
    cmd += list(extra)
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    print("  exit %d after %.1f s" % (r.returncode, time.monotonic() - t0), flush=True)
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
    check(os.path.exists(os.path.join(out, "summary.json")), "%s: summary.json written" % name)
    run = Run(out)
    check(run.summary["status"] == "ok", "%s: status ok (%s)" % (name, run.summary["status"]))
    check(r.returncode == 0, "%s: exit status 0" % name)
    check(len(run.fi) > 1000, "%s: %d RUN cycles in both logs" % (name, len(run.fi)))
    return run


# ---- independent nearest poses -------------------------------------------------------------

def metric_consts(r_m, theta_m_deg):
    return r_m * r_m, 1.0 - math.cos(0.5 * math.radians(theta_m_deg))


def nearest_1d(pos, q, pose_fn, lo, hi, m_p, m_o, n=401):
    """min over s in [lo, hi] of psi(x, x_d(s)) for every sample at once: a grid of n points,
    then 40 golden-section steps inside the best grid cell's neighbours. pose_fn maps an array of
    parameters to (positions (N, 3), quaternions (N, 4)). Returns (psi, s, e_p, angle)."""
    grid = np.linspace(lo, hi, n)
    gp, gq = pose_fn(grid)

    def psi_at(sv, idx):
        p1, q1 = pose_fn(sv)
        return (np.sum((pos[idx] - p1) ** 2, axis=1) / m_p +
                (1.0 - np.abs(np.sum(q[idx] * q1, axis=1))) / m_o)

    best_j = np.empty(len(pos), dtype=np.int64)
    for c0 in range(0, len(pos), 500):
        c1 = min(c0 + 500, len(pos))
        d = np.sum((pos[c0:c1, None, :] - gp[None, :, :]) ** 2, axis=2) / m_p + \
            (1.0 - np.abs(q[c0:c1] @ gq.T)) / m_o
        best_j[c0:c1] = np.argmin(d, axis=1)
    idx = np.arange(len(pos))
    a = grid[np.maximum(best_j - 1, 0)]
    b = grid[np.minimum(best_j + 1, n - 1)]
    g = (math.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = psi_at(c, idx), psi_at(d, idx)
    for _ in range(40):
        left = fc < fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        nc = b - g * (b - a)
        nd = a + g * (b - a)
        c_new = np.where(left, nc, d)
        d_new = np.where(left, c, nd)
        f_c = np.where(left, np.nan, fd)
        f_d = np.where(left, fc, np.nan)
        c, d = c_new, d_new
        fc = np.where(left, psi_at(c, idx), f_c)
        fd = np.where(left, f_d, psi_at(d, idx))
    sm = 0.5 * (a + b)
    v = psi_at(sm, idx)
    vg = psi_at(grid[best_j], idx)
    arg = np.where(v <= vg, sm, grid[best_j])
    best = np.minimum(v, vg)
    pd, qd = pose_fn(arg)
    ep = np.linalg.norm(pos - pd, axis=1)
    ang = 2.0 * np.arccos(np.clip(np.abs(np.sum(q * qd, axis=1)), 0.0, 1.0))
    return best, arg, ep, ang


def cutting_pose(s):
    u1 = V1 / np.linalg.norm(V1)
    u2 = V2 - np.dot(V2, u1) * u1
    u2 /= np.linalg.norm(u2)
    k = np.cross(u1, u2)
    a = 2 * math.pi * np.asarray(s)
    pd = P_C + R_SPHERE * (np.cos(a)[:, None] * u1 + np.sin(a)[:, None] * u2)
    qd = qmul(qaxis(k, a), Q_START / np.linalg.norm(Q_START))
    return pd, qd


def psi_true_cutting(run, r_m=0.01, theta_deg=5.0, stride=1):
    pos, q = run.tool()
    pos, q = pos[::stride], q[::stride]
    m_p, m_o = metric_consts(r_m, theta_deg)
    return nearest_1d(pos, q, cutting_pose, 0.0, SIGMA_MAX, m_p, m_o)


def psi_true_folding(run, r_m=0.005, theta_deg=3.0, stride=1):
    """Phase 1: position projected on the bounded plane (2-D bounded least squares, here by
    projection and clamping, then a check of the edges), orientation by a 1-D search about the
    normal; phase 2 (after the firmware's switch): a 1-D search over the arc's parameter."""
    pos, q = run.tool()
    phase = run.f("task_phase")
    m_p, m_o = metric_consts(r_m, theta_deg)
    n = np.cross(V_PLANE, LAMBDA)
    n /= np.linalg.norm(n)
    psi = np.full(len(pos), np.nan)
    ph1 = np.nonzero(phase == 1)[0][::stride]
    a = np.stack([V_PLANE, LAMBDA], axis=1)
    for k in ph1:
        # bounded 2-D least squares: unconstrained, clamped, and every edge
        best = np.inf
        cands = []
        sol = np.linalg.lstsq(a, pos[k] - P0, rcond=None)[0]
        cands.append((np.clip(sol[0], 0, 2), np.clip(sol[1], -0.6, 0.6)))
        for s1 in (0.0, 2.0):
            s2 = np.clip(np.dot(LAMBDA, pos[k] - P0 - s1 * V_PLANE), -0.6, 0.6)
            cands.append((s1, s2))
        for s2 in (-0.6, 0.6):
            s1 = np.clip(np.dot(V_PLANE, pos[k] - P0 - s2 * LAMBDA) / np.dot(V_PLANE, V_PLANE),
                         0, 2)
            cands.append((s1, s2))
        for s1, s2 in cands:
            best = min(best, np.sum((pos[k] - P0 - s1 * V_PLANE - s2 * LAMBDA) ** 2) / m_p)
        psi[k] = best
    if ph1.size:
        qd0 = Q_D0 / np.linalg.norm(Q_D0)

        def circle(g):
            g = np.asarray(g, dtype=float)
            qg = qmul(qaxis(n, g), np.broadcast_to(qd0, (len(g), 4)))
            return np.zeros((len(g), 3)), qg

        # the orientation part alone (positions zero on both sides)
        ori, _, _, _ = nearest_1d(np.zeros((len(ph1), 3)), q[ph1], circle, -math.pi, math.pi,
                                  m_p, m_o, n=1441)
        psi[ph1] += ori
    ph2 = np.nonzero(phase == 2)[0]
    if ph2.size:
        k0 = ph2[0]
        p0b, q0b = pos[k0], q[k0]

        lam = LAMBDA / np.linalg.norm(LAMBDA)
        r0 = p0b - P_LAMBDA

        def arc(s):
            # Rodrigues: Rot(lambda, s) r0 = r0 cos s + (lambda x r0) sin s
            #                                 + lambda (lambda . r0)(1 - cos s)
            s = np.asarray(s, dtype=float)
            cs, sn = np.cos(s)[:, None], np.sin(s)[:, None]
            pd = P_LAMBDA + r0 * cs + np.cross(lam, r0) * sn + lam * np.dot(lam, r0) * (1 - cs)
            return pd, qmul(qaxis(lam, s), np.broadcast_to(q0b, (len(s), 4)))

        sel = ph2[::stride]
        v, _, _, _ = nearest_1d(pos[sel], q[sel], arc, -math.pi, math.pi, m_p, m_o, n=1441)
        psi[sel] = v
    return psi


# ---- the passivity balance, written here -----------------------------------------------------

def passivity_balance(run):
    """max_k [S_k - S_0 + sum_j (tau_applied,j - g_fw,j-1)^T (q_j+1 - q_j)] over RUN (see
    tools/hil_lib/scenarios/lwr.py for the statement; computed here from the CSVs)."""
    fw, pl = run.fw, run.plant
    fcyc = {int(c): i for i, c in enumerate(fw["cycle"])}
    s = fw["storage_J"]
    total, out = 0.0, [0.0]
    for a, b in zip(run.pi[:-1], run.pi[1:]):
        k = fcyc.get(int(pl["cycle"][a]) - 1)
        if k is not None and fw["phase"][k] == PHASE_RUN:
            for j in range(1, 8):
                total += (pl["tau%d_applied" % j][a] - fw["g%d" % j][k]) * \
                    (pl["q%d" % j][b] - pl["q%d" % j][a])
        out.append(total)
    res = s[run.fi] - s[run.fi[0]] + np.array(out)
    return float(res.max()), float(res[-1])


def hand_energy(run):
    h = run.p("hand_energy_abs_J")
    return float(h[-1] - h[0])


def check_passive(run, name):
    rmax, rfin = passivity_balance(run)
    e = hand_energy(run)
    check(rfin < 0.0, "%s: the law dissipated energy over the run (balance %.3g J)" % (name, rfin))
    check(rmax <= 0.05 * e + 1e-6,
          "%s: passivity balance (23) max %.3g J <= 5 %% of the energy exchanged with the hand "
          "(%.3g J)" % (name, rmax, e))
    mres = run.metrics.get("passivity_residual")
    check(mres is not None and abs(mres - rmax) <= 1e-6 + 1e-3 * abs(rmax),
          "%s: summary passivity_residual %s = %.6g recomputed" % (name, mres, rmax))


def check_psi(run, name, psi_true):
    psi_fw = run.f("psi")
    ok = np.isfinite(psi_true)
    check(float(psi_fw.max()) < 1.0, "%s: psi* < 1 in every RUN cycle (firmware: max %.4f)" %
          (name, psi_fw.max()))
    check(float(np.nanmax(psi_true)) < 1.0,
          "%s: psi < 1 from the plant's true pose (max %.4f)" % (name, np.nanmax(psi_true)))
    d = np.abs(psi_true[ok] - psi_fw[ok])
    check(float(np.percentile(d, 99)) < 0.05,
          "%s: true psi and the firmware's agree (99th percentile of |diff| %.4f)" %
          (name, np.percentile(d, 99)))
    m = run.metrics.get("psi_max")
    check(m is not None and abs(m - psi_fw.max()) < 1e-4, "%s: summary psi_max %s" % (name, m))


def check_ft(run, name):
    """The wrench the firmware received equals the hand's true wrench within the sensor noise
    (0.05 N, 0.002 N m std), quantisation and one integration step of the hand model."""
    df = np.stack([run.f("fh_" + c) - run.p("fh_" + c) for c in "xyz"], axis=1)
    dm = np.stack([run.f("mh_" + c) - run.p("mh_" + c) for c in "xyz"], axis=1)
    check(float(np.abs(df).max()) < 0.4 and float(np.abs(dm).max()) < 0.02,
          "%s: F/T wrench as received = the hand's (max |dF| %.3g N, |dM| %.3g N m)" %
          (name, np.abs(df).max(), np.abs(dm).max()))
    check(abs(float(np.std(df)) - 0.05) < 0.02,
          "%s: F/T force noise std %.3g N (ft.noise_force 0.05)" % (name, np.std(df)))


def case_cutting(ctx):
    runs = {c: hil(ctx, "lwr-cutting", c, "cutting-" + c) for c in ("gac", "dc", "gc")}
    res = {}
    for c, r in runs.items():
        psi, _, ep, ang = psi_true_cutting(r)
        res[c] = (psi, ep, ang)
        print("   %s: true psi max %.3f, mean errors %.2f mm %.4f rad; firmware %.2f mm %.4f rad" %
              (c, psi.max(), 1e3 * ep.mean(), ang.mean(), 1e3 * r.f("pos_err_m").mean(),
               r.f("ang_err_rad").mean()))
    g = runs["gac"]
    check_psi(g, "cutting gac", res["gac"][0])
    for c in ("gac", "dc"):
        check(abs(res[c][1].mean() - runs[c].metrics["pos_error_mean_m"]) < 0.0005,
              "cutting %s: mean position error from the plant's truth %.3g m = summary %.3g m "
              "(within 0.5 mm)" % (c, res[c][1].mean(), runs[c].metrics["pos_error_mean_m"]))
    check(res["gac"][1].mean() < res["dc"][1].mean(),
          "cutting: gac mean position error %.2f mm < dc %.2f mm" %
          (1e3 * res["gac"][1].mean(), 1e3 * res["dc"][1].mean()))
    check(res["gac"][2].mean() < res["dc"][2].mean(),
          "cutting: gac mean angle error %.4f rad < dc %.4f rad" %
          (res["gac"][2].mean(), res["dc"][2].mean()))
    check(g.metrics["pos_error_mean_m"] < runs["dc"].metrics["pos_error_mean_m"] and
          g.metrics["ang_error_mean_rad"] < runs["dc"].metrics["ang_error_mean_rad"],
          "cutting: the summaries say the same")
    check_passive(g, "cutting gac")
    for c in ("dc", "gc"):
        rmax, _ = passivity_balance(runs[c])
        check(rmax <= 1e-6, "cutting %s: the baseline's task part never supplies energy "
              "(balance max %.3g J)" % (c, rmax))
    check_ft(g, "cutting gac")
    # the virtual sphere: 2000 N/m along its radius, only inside
    pos, _ = g.tool()
    depth = R_SPHERE - np.linalg.norm(pos - P_C, axis=1)
    fs = np.stack([g.p("fs_x"), g.p("fs_y"), g.p("fs_z")], axis=1)
    inside = depth > 0
    check(inside.sum() > 100, "cutting: the knife is in the sphere in %d cycles" % inside.sum())
    radial = (pos - P_C) / np.linalg.norm(pos - P_C, axis=1)[:, None]
    err = np.abs(np.sum(fs * radial, axis=1) - 2000.0 * np.maximum(depth, 0.0))
    check(float(err.max()) < 0.05,
          "cutting: sphere force = 2000 N/m x depth along the radius (max deviation %.3g N)" %
          err.max())
    check(float(np.linalg.norm(fs[~inside], axis=1).max(initial=0.0)) == 0.0,
          "cutting: no sphere force outside")
    nit = int(g.f("nearest_iter").max())
    check(1 <= nit <= 20, "cutting gac: LM search within its cap (max %d iterations)" % nit)
    check(g.metrics.get("nearest_pose_us_p99") is not None,
          "cutting gac: nearest_pose_us_p99 in the summary (%s us)" %
          g.metrics.get("nearest_pose_us_p99"))


def path_length(run):
    pos, q = run.tool()
    dp = np.linalg.norm(np.diff(pos, axis=0), axis=1).sum()
    do = (2 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=1)), 0, 1))).sum()
    return dp, do


def case_folding(ctx):
    runs = {c: hil(ctx, "lwr-folding", c, "folding-" + c) for c in ("gac", "dc", "gc")}
    g = runs["gac"]
    psi = psi_true_folding(g, stride=5)
    check_psi(g, "folding gac", psi)
    lens = {c: path_length(r) for c, r in runs.items()}
    for c in runs:
        print("   %s: path %.4f m, %.4f rad; summary %s m %s rad" % (
            c, lens[c][0], lens[c][1], runs[c].metrics.get("path_length_m"),
            runs[c].metrics.get("orientation_path_rad")))
        check(abs(lens[c][0] - runs[c].metrics["path_length_m"]) < 1e-4,
              "folding %s: summary path_length_m recomputed" % c)
    check(lens["gac"][0] < lens["gc"][0], "folding: gac path %.3f m < gc %.3f m" %
          (lens["gac"][0], lens["gc"][0]))
    check(lens["gac"][1] < lens["gc"][1], "folding: gac orientation path %.3f rad < gc %.3f rad"
          % (lens["gac"][1], lens["gc"][1]))
    for c, r in runs.items():
        ph = r.f("task_phase")
        t = r.f("t_s") - r.f("t_s")[0]
        first2 = np.nonzero(ph == 2)[0]
        check(first2.size > 0 and abs(t[first2[0]] - 4.5) < 0.0015 and
              np.all(ph[first2[0]:] == 2),
              "folding %s: phase 2 from RUN time %.4f s (task.switch_s 4.5) on" %
              (c, t[first2[0]] if first2.size else float("nan")))
    nit = int(g.f("nearest_iter")[g.f("task_phase") == 2].max())
    check(1 <= nit <= 20, "folding gac phase 2: LM within its cap (max %d iterations)" % nit)
    check(int(g.f("nearest_iter")[g.f("task_phase") == 1].max()) == 0,
          "folding gac phase 1: closed-form nearest pose (0 iterations)")
    check_passive(g, "folding gac")


def case_push_off(ctx):
    for scen, name in (("lwr-cutting", "push-cutting"), ("lwr-folding", "push-folding")):
        r = hil(ctx, scen, "gac", name, "human.push_start_s=2", "human.push_s=1")
        push = r.p("pushing") > 0
        fh = np.linalg.norm(np.stack([r.p("fh_x"), r.p("fh_y"), r.p("fh_z")], axis=1), axis=1)
        check(push.sum() >= 990, "%s: %d cycles of push-off" % (name, push.sum()))
        check(float(np.median(fh[push])) > 39.9 and float(fh.max()) <= 40.0 + 1e-9,
              "%s: the hand pushes with its largest force, 40 N (median %.2f N while pushing)" %
              (name, np.median(fh[push])))
        if scen == "lwr-cutting":
            psi = psi_true_cutting(r)[0]
        else:
            psi = psi_true_folding(r, stride=5)
        check_psi(r, name, psi)
        check(int(((r.f("flags").astype(np.int64) & 1) != 0).sum()) == 0,
              "%s: the psi guard was never needed" % name)
        check_passive(r, name)
    # Lockstep runs are reproducible: the same seed gives the same logs (hash over plant.csv,
    # firmware.csv without compute_ns and the bus log, recomputed here).
    hashes = []
    for i in (1, 2):
        r = hil(ctx, "lwr-folding", "gac", "repeat-%d" % i, "human.noise_force=2",
                extra=("--seed", "11", "--duration", "1.5"))
        hashes.append(log_hash(r.out))
    check(hashes[0] == hashes[1], "two lockstep runs with seed 11: the same log hash %s" %
          hashes[0][:16])


def log_hash(out):
    import hashlib
    h = hashlib.sha256()
    with open(os.path.join(out, "plant.csv"), "rb") as f:
        h.update(f.read())
    with open(os.path.join(out, "firmware.csv"), "rb") as f:
        lines = f.read().split(b"\n")
    drop = lines[0].split(b",").index(b"compute_ns")
    for line in lines:
        fields = line.split(b",")
        if len(fields) > drop:
            del fields[drop]
        h.update(b",".join(fields) + b"\n")
    with open(os.path.join(out, "bus.candump.log"), "rb") as f:
        for line in f:
            parts = line.split(b" ", 2)
            h.update(parts[0] + b" " + parts[2] if len(parts) == 3 else line)
    return h.hexdigest()


CASES = {"cutting": case_cutting, "folding": case_folding, "push_off": case_push_off}


class Ctx:
    def __init__(self, bin_dir, work):
        self.bin = bin_dir
        self.work = work


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    t0 = time.monotonic()
    CASES[a.case](Ctx(a.bin, a.work))
    print("%s: %d failure(s), %.1f s" % (a.case, len(failures), time.monotonic() - t0))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
