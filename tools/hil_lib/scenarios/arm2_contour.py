"""arm2-contour-circle and arm2-contour-ellipse: seed 000 (Chen & Peng) Section 5 over the bus.

The vertical 2-link arm (arm2-plant: true masses 8.344 / 0.348 kg, Stribeck friction (38)) starts
at rest at P_a(0) = (0.21, 0.25) m, the start point of Section 5 (joint angles by the inverse
kinematics (39), elbow up, q2 > 0), and follows the Section 5 circle or ellipse of eq. (4) with
one of three laws of the arm2-firmware image (controller.law):

  contour-index    the proposed law: contour index (14), backstepping integral sliding mode with
                   the adapted switching gain (19)-(34), inverse dynamics (11), nominal masses
                   7.8 / 0.37 kg
  computed-torque  baseline (a): joint-space computed torque on the references of (39)
  tn-normal        baseline (b): the same VCS law regulating eps_n (the T-N approach)

Metrics, over the RUN cycles from settle_s after the first RUN cycle (the start transient: the
ellipse does not pass through the start point, it is 0.043 m away):
  contour_error_rms_m / _max_m   the true shortest distance from the plant's end effector
                                 (plant.csv x_ee, y_ee: ground truth) to the whole desired curve:
                                 closed form for a circle, for an ellipse the closest-point
                                 problem solved by bisection to the last bit (ellipse_distance)
  tracking_error_rms_m / _max_m  |P_d(t) - P_a(t)|, P_d of eq. (4) computed here at the cycle's
                                 RUN time (command_check_max_m: its largest difference from the
                                 firmware's own xd_m, yd_m)
  contour_index_rms              the contour index (14) of the measured pose, from the firmware's
                                 VCS errors eps_n, eps_t (R = 1, |eps_t| clamped at
                                 controller.vcs.eps_t_limit_ratio as in the firmware); computed
                                 here for every law (the tn-normal law records its regulated
                                 variable eps_n in the eps_ind column)
  switching_gain_final           xi_hat of the last RUN cycle (None for computed-torque)
  step_compute_us                the firmware's compute time of the RUN cycles (p50, p99, max)
"""
import math

import numpy as np

from hil_lib import analysis, config

TARGETS = {
    "arm2-plant": "plant_sim/arm2_plant/arm2-plant",
    "arm2-firmware": "firmware/apps/arm2/arm2-firmware",
}

# Section 5: the start point and the arm's lengths (the plant's defaults)
START_XY = (0.21, 0.25)
L1, L2 = 0.25, 0.21
SETTLE_S = 1.0  # one turn at f = 1 Hz
DURATION_S = 3.0
PAPER_SWITCHING_GAIN = {"arm2-contour-circle": 18.0, "arm2-contour-ellipse": 16.5}


def inverse_kinematics(x, y, l1=L1, l2=L2, elbow=1):
    """seed 000 eq. (39) with atan2: (q1, q2) of the point (x, y), q2 of the sign of elbow."""
    c = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    q2 = math.copysign(math.acos(max(-1.0, min(1.0, c))), elbow)
    q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return q1, q2


Q0 = inverse_kinematics(*START_XY)

CONTOUR_INDEX = config.Controller(
    "contour-index",
    "seed 000 contour-index law: VCS error transform, contour index (14), tangential PD (17), "
    "backstepping integral sliding mode (19)-(34) with the adapted switching gain, inverse "
    "dynamics (11) on the nominal model (controller.vcs.*, controller.model.*)",
    firmware_sets=("controller.law=1",))
COMPUTED_TORQUE = config.Controller(
    "computed-torque",
    "baseline: joint-space computed torque with integral action on the inverse kinematics (39) "
    "of the contour, same nominal model, bandwidth of the VCS normal loop (controller.ct.*)",
    firmware_sets=("controller.law=2",))
TN_NORMAL = config.Controller(
    "tn-normal",
    "baseline: the VCS law regulating the normal error eps_n instead of the contour index (the "
    "T-N approach), same gains and adaptation (controller.vcs.*)",
    firmware_sets=("controller.law=3",))


# ---------------------------------------------------------------------------------------------
# The desired contour (seed 000 eq. (4)) from the run's parameter values

def contour_of(values):
    """{kind, beta, kx, ky, cx, cy, f, phase} of the run (the firmware's task.* keys)."""
    kind = int(values.get("task.kind", 1))
    c = {
        "kind": kind,
        "cx": float(values.get("task.contour.center_x_m", 0.21)),
        "cy": float(values.get("task.contour.center_y_m", 0.15)),
        "f": float(values.get("task.contour.frequency_hz", 1.0)),
        "phase": float(values.get("task.contour.phase_rad", 0.0)),
    }
    if kind == 2:
        c.update(beta=float(values.get("task.ellipse.beta_rad", math.pi / 3)),
                 kx=float(values.get("task.ellipse.kappa_x_m", 0.15)),
                 ky=float(values.get("task.ellipse.kappa_y_m", 0.1)))
    else:
        r = float(values.get("task.circle.radius_m", 0.1))
        c.update(beta=0.0, kx=r, ky=r)
    return c


def command(c, t):
    """P_d(t) of eq. (4): T_beta kappa (sin theta, cos theta) + c_o, theta = 2 pi f t + theta_0."""
    th = 2.0 * math.pi * c["f"] * np.asarray(t, dtype=float) + c["phase"]
    u, v = c["kx"] * np.sin(th), c["ky"] * np.cos(th)
    cb, sb = math.cos(c["beta"]), math.sin(c["beta"])
    return c["cx"] + cb * u - sb * v, c["cy"] + sb * u + cb * v


def ellipse_distance(a, b, u, v):
    """Shortest distance from the points (u, v) (arrays, in the ellipse's own frame) to the
    ellipse u^2/a^2 + v^2/b^2 = 1 (a, b > 0), to machine precision.

    By symmetry the point is taken into the first quadrant and the axes ordered so that a >= b.
    The closest point x = (a^2 u / (a^2 + s), b^2 v / (b^2 + s)) for the Lagrange multiplier s,
    the root of g(s) = (a u / (a^2 + s))^2 + (b v / (b^2 + s))^2 - 1, which decreases strictly on
    s > -b^2; for v > 0 the root lies in [-b^2 + b v, -b^2 + sqrt(a^2 u^2 + b^2 v^2)] and is
    bisected until the interval no longer shrinks (at most 1100 halvings, in practice about 60).
    v = 0 (on the major axis): x = (a^2 u / (a^2 - b^2), b sqrt(1 - x0^2 / a^2)) inside the
    evolute's cusp, u < (a^2 - b^2) / a, otherwise the vertex (a, 0)."""
    u = np.abs(np.asarray(u, dtype=float))
    v = np.abs(np.asarray(v, dtype=float))
    if a < b:
        a, b, u, v = b, a, v, u
    out = np.empty(np.broadcast(u, v).shape)
    u, v = np.broadcast_to(u, out.shape), np.broadcast_to(v, out.shape)
    on_axis = v == 0.0
    # major axis
    if on_axis.any():
        uu = u[on_axis]
        d = np.abs(uu - a)
        if a > b:
            inner = uu < (a * a - b * b) / a
            x0 = a * a * uu[inner] / (a * a - b * b)
            x1 = b * np.sqrt(np.maximum(0.0, 1.0 - (x0 / a) ** 2))
            d[inner] = np.hypot(x0 - uu[inner], x1)
        out[on_axis] = d
    m = ~on_axis
    if m.any():
        uu, vv = u[m], v[m]
        lo = -b * b + b * vv
        hi = -b * b + np.sqrt(a * a * uu * uu + b * b * vv * vv)
        for _ in range(1100):
            mid = 0.5 * (lo + hi)
            g = (a * uu / (a * a + mid)) ** 2 + (b * vv / (b * b + mid)) ** 2 - 1.0
            moved = (mid != lo) & (mid != hi)
            if not moved.any():
                break
            pos = g > 0.0
            lo = np.where(moved & pos, mid, lo)
            hi = np.where(moved & ~pos, mid, hi)
            hi = np.where(moved & (g == 0.0), mid, hi)
            lo = np.where(moved & (g == 0.0), mid, lo)
        s = 0.5 * (lo + hi)
        x0 = a * a * uu / (a * a + s)
        x1 = b * b * vv / (b * b + s)
        out[m] = np.hypot(x0 - uu, x1 - vv)
    return out


def contour_index(eps_n, eps_t, limit_ratio=0.95):
    """seed 000 eq. (14) with R = 1: eps_n - (1 - sqrt(1 - eps_t^2)), |eps_t| clamped."""
    et = np.clip(np.asarray(eps_t, dtype=float), -limit_ratio, limit_ratio)
    return np.asarray(eps_n, dtype=float) - (1.0 - np.sqrt(1.0 - et * et))


def contour_distance(c, x, y):
    """True contour error: shortest distance [m] from the work-space points (x, y) to the whole
    desired curve of c (contour_of)."""
    dx, dy = np.asarray(x, dtype=float) - c["cx"], np.asarray(y, dtype=float) - c["cy"]
    if c["kx"] == c["ky"]:
        return np.abs(np.hypot(dx, dy) - c["kx"])
    cb, sb = math.cos(c["beta"]), math.sin(c["beta"])
    u = cb * dx + sb * dy  # T_beta^T (P - c_o)
    v = -sb * dx + cb * dy
    return ellipse_distance(c["kx"], c["ky"], u, v)


# ---------------------------------------------------------------------------------------------
# Metrics and summary lines

def _r(x, digits=6):
    if x is None:
        return None
    x = float(x)
    return float("%.*g" % (digits, x)) if math.isfinite(x) else None


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else None


def contour_metrics(fw, plant, values, settle_s, scenario_name, controller_name):
    c = contour_of(values)
    m = {
        "settle_s": settle_s,
        "evaluated_cycles": 0,
        "contour": {k: c[k] for k in ("kind", "beta", "kx", "ky", "cx", "cy", "f", "phase")},
        "contour_error_rms_m": None,
        "contour_error_max_m": None,
        "tracking_error_rms_m": None,
        "tracking_error_max_m": None,
        "contour_to_tracking_rms": None,
        "contour_index_rms": None,
        "switching_gain_final": None,
        "switching_gain_paper": PAPER_SWITCHING_GAIN.get(scenario_name),
        "step_compute_us": {"p50": None, "p99": None, "max": None},
        "torque_rms_Nm": {"joint1": None, "joint2": None},
        "ci_saturated_cycles": None,
        "effort_limited_cycles": None,
        "command_check_max_m": None,
    }
    need_fw = ("cycle", "t_s", "phase", "xd_m", "yd_m", "eps_n", "eps_t", "xi_hat", "compute_ns")
    if fw.rows == 0 or plant.rows == 0 or not fw.has(*need_fw) or \
            not plant.has("cycle", "x_ee", "y_ee", "tau1_actual", "tau2_actual"):
        m["note"] = "no RUN data (firmware.csv or plant.csv missing, empty or of another law)"
        return m
    run = fw["phase"] == analysis.PHASE_RUN
    if not run.any():
        m["note"] = "the firmware never reached RUN"
        return m
    run_idx = np.nonzero(run)[0]
    cycle0 = int(fw["cycle"][run_idx[0]])
    period = float(values.get("runtime.period_us", 1000)) * 1e-6
    t_run = (fw["cycle"] - cycle0) * period  # the law's time: run_cycle * T
    sel = run & (t_run >= settle_s - 1e-9)
    cycles = fw["cycle"][sel].astype(np.int64)
    pidx = {int(k): i for i, k in enumerate(plant["cycle"].astype(np.int64))}
    keep = np.array([int(k) in pidx for k in cycles], dtype=bool)
    if not keep.any():
        m["note"] = "no cycle of RUN (after settling) is in both logs"
        return m
    fi = np.nonzero(sel)[0][keep]
    pi = np.array([pidx[int(k)] for k in cycles[keep]], dtype=np.int64)
    x, y = plant["x_ee"][pi], plant["y_ee"][pi]
    xd, yd = command(c, t_run[fi])
    ce = contour_distance(c, x, y)
    te = np.hypot(xd - x, yd - y)
    m["evaluated_cycles"] = int(len(fi))
    m["contour_error_rms_m"] = _r(_rms(ce))
    m["contour_error_max_m"] = _r(ce.max())
    m["tracking_error_rms_m"] = _r(_rms(te))
    m["tracking_error_max_m"] = _r(te.max())
    if m["tracking_error_rms_m"]:
        m["contour_to_tracking_rms"] = _r(_rms(ce) / _rms(te))
    limit = float(values.get("controller.vcs.eps_t_limit_ratio", 0.95))
    m["contour_index_rms"] = _r(_rms(contour_index(fw["eps_n"][fi], fw["eps_t"][fi], limit)))
    if controller_name != "computed-torque":
        m["switching_gain_final"] = _r(fw["xi_hat"][run_idx[-1]])
        m["switching_gain_start"] = _r(fw["xi_hat"][run_idx[0]])
    us = fw["compute_ns"][run] / 1000.0
    m["step_compute_us"] = {"p50": _r(np.percentile(us, 50)), "p99": _r(np.percentile(us, 99)),
                            "max": _r(us.max())}
    m["torque_rms_Nm"] = {"joint1": _r(_rms(plant["tau1_actual"][pi])),
                          "joint2": _r(_rms(plant["tau2_actual"][pi]))}
    if fw.has("ci_saturated_cycles", "effort_limited"):
        m["ci_saturated_cycles"] = int(fw["ci_saturated_cycles"][run_idx[-1]])
        m["effort_limited_cycles"] = int(fw["effort_limited"][run].sum())
    m["command_check_max_m"] = _r(np.hypot(xd - fw["xd_m"][fi], yd - fw["yd_m"][fi]).max(), 3)
    return m


def _metrics(d):
    return contour_metrics(d.fw, d.plant, d.values, d.scenario.settle_s, d.scenario.name,
                           d.controller.name)


def _mm(v):
    return "-" if v is None else "%.3g" % (1e3 * v)


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def _text(m):
    if not m.get("evaluated_cycles"):
        return ["metrics: %s" % m["note"]] if m.get("note") else []
    sc = m["step_compute_us"]
    tr = m["torque_rms_Nm"]
    shape = "circle" if m["contour"]["kind"] != 2 else "ellipse"
    lines = [
        "contour error after %g s of RUN [mm] (plant end effector to the %s): rms %s, max %s" % (
            m["settle_s"], shape, _mm(m["contour_error_rms_m"]), _mm(m["contour_error_max_m"])),
        "tracking error [mm]: rms %s, max %s;  contour / tracking rms %s;  contour index rms %s" % (
            _mm(m["tracking_error_rms_m"]), _mm(m["tracking_error_max_m"]),
            _g(m["contour_to_tracking_rms"]), _g(m["contour_index_rms"])),
    ]
    if m.get("switching_gain_final") is not None:
        lines.append("switching gain xi_hat: %s -> %s (paper: %s);  contour-index clamps %s "
                     "cycles, effort clamps %s cycles" % (
                         _g(m.get("switching_gain_start"), "%.4g"),
                         _g(m["switching_gain_final"], "%.4g"), _g(m["switching_gain_paper"]),
                         _g(m["ci_saturated_cycles"], "%d"), _g(m["effort_limited_cycles"], "%d")))
    else:
        lines.append("effort clamps %s cycles" % _g(m["effort_limited_cycles"], "%d"))
    lines.append("step compute [us]: p50 %s  p99 %s  max %s;  torque rms [N m]: %s / %s" % (
        _g(sc["p50"]), _g(sc["p99"]), _g(sc["max"]), _g(tr["joint1"]), _g(tr["joint2"])))
    return lines


def _plots(d, title):
    from hil_lib import plots
    c = contour_of(d.values)
    th = np.linspace(0.0, 2.0 * math.pi, 721)
    cb, sb = math.cos(c["beta"]), math.sin(c["beta"])
    u, v = c["kx"] * np.sin(th), c["ky"] * np.cos(th)
    curve = (c["cx"] + cb * u - sb * v, c["cy"] + sb * u + cb * v)
    return plots.arm2_contour_plots(
        d.out_dir, d.fw, d.plant, d.scenario.settle_s, d.budget_us, title, curve,
        lambda x, y: contour_distance(c, x, y), lambda t: command(c, t), d.period_s,
        lambda en, et: contour_index(en, et,
                                     float(d.values.get("controller.vcs.eps_t_limit_ratio", 0.95))))


def _scenario(name, kind, what, extra=()):
    return config.Scenario(
        name=name,
        description="vertical 2-link arm (seed 000 Section 5: true masses, Stribeck friction) "
                    "from rest at (0.21, 0.25) m following the %s of Section 5 (task.*)" % what,
        plant="arm2-plant",
        firmware="arm2-firmware",
        default_mode="lockstep",
        default_duration_s=DURATION_S,
        controllers=(CONTOUR_INDEX, COMPUTED_TORQUE, TN_NORMAL),
        settle_s=SETTLE_S,
        sets=("task.kind=%d" % kind, "plant.q1_0=%r" % Q0[0], "plant.q2_0=%r" % Q0[1]) +
        tuple(extra),
        firmware_columns=tuple(analysis.FIRMWARE_CONTOUR_COLUMNS),
        plant_columns=tuple(analysis.PLANT_COLUMNS),
        metrics=_metrics,
        metrics_text=_text,
        plots=_plots,
    )


SCENARIOS = [
    _scenario("arm2-contour-circle", 1, "circle (kappa = 0.1 m, centre (0.21, 0.15) m, f = 1 Hz)"),
    _scenario("arm2-contour-ellipse", 2,
              "ellipse (beta = pi/3, kappa = (0.15, 0.1) m, centre (0.21, 0.15) m, f = 1 Hz)",
              # pi/3 to the last bit (the parameter table prints 10 digits)
              extra=("task.ellipse.beta_rad=%r" % (math.pi / 3),)),
]
