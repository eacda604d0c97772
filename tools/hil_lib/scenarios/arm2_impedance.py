"""arm2-impedance-circle / -triangle / -sine: seed 002's 2-joint arm (Section 2.1 parameters)
pressing on a compliant surface while its tip runs along it (the paper's Cases 1-3), with the
proposed impedance law (disturbance observer, extremum seeking, CPG reference), the same law with
extremum seeking off, and a torque-based impedance baseline that reads the force sensor.

The plant (arm2-plant with plant.contact on) and the firmware (arm2-impedance-firmware) get the
same surface geometry from the scenario's values (plant.contact.* and task.*): a user who moves
the surface sets both. task.contact_force_N (50, 100, 150 N) sets how deep the path lies in the
surface (F_d / task.stiffness), the plant's start pose is 3 cm outside the surface at the
path's start.

Plant values (the true arm): seed 002's masses, centre-of-mass distances, inertias and lengths,
except 0.4 kg more on link 2 (the force sensor and the stylus at the tip) that the firmware's
model does not know; joint friction (Coulomb 1 N m, breakaway 1.2 N m, viscous 0.5 N m s/rad);
surface stiffness 1e4 N/m, damping 30 N s/m, tip friction 0.1; sensor noise 0.3 N per component;
drive torque limit 400 N m.

Firmware values beyond the paper's gains, each from a rule stated where it is set below: the
CPG's harmonic count from the Fourier fit's residual (HARMONICS), the observer gain l0 from the
Euler step of (18) on M's stiffest mode (observer_gain_rule()), lambda of (14) so that its two
terms weigh alike (COST_LAMBDA), the probe frequency off the lap's harmonics and the
demodulation phase of the window's delay (ES_OMEGA, ES_PHASE).
"""
import math
import os

import numpy as np

from hil_lib import analysis, config

TARGETS = {
    "arm2-plant": "plant_sim/arm2_plant/arm2-plant",
    "arm2-impedance-firmware": "firmware/apps/arm2_impedance/arm2-impedance-firmware",
}

FIRMWARE_COLUMNS = ("cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,q1_d,q2_d,qd1_d,qd2_d,"
                    "w1_hat,w2_hat,fx_hat,fy_hat,cost_J,ell,omega_force,z1,z2,eta,xi,tau_sw1,"
                    "tau_sw2,effort_limited,tau1_cmd,tau2_cmd,statusword1,statusword2,"
                    "compute_ns").split(",")
PLANT_COLUMNS = analysis.PLANT_COLUMNS + "fx,fy,fn,depth,fs_x,fs_y".split(",")

L1 = L2 = 0.52
ELBOW = -1
SETTLE_S = 1.0

CONTROLLERS = (
    config.Controller("impedance-es", "seed 002: impedance vector (17), observer (18)-(19), law "
                      "(21), extremum seeking on the observer gain", ("controller.law=0",)),
    config.Controller("impedance-fixed", "seed 002's law with extremum seeking off (l = "
                      "controller.ell0)", ("controller.law=1",)),
    config.Controller("torque-impedance", "torque-based impedance control on the measured contact "
                      "force (baseline, the paper's [10])", ("controller.law=2",)),
)

# geometry of the three tasks: (shape, cx, cy, size, wavelength, travel); the triangle's corner
# radius is CORNER_RADIUS
TASKS = {
    "circle": (1, 0.6, 0.0, 0.12, 0.25, 0.12),
    "triangle": (2, 0.6, 0.0, 0.12, 0.25, 0.12),
    "sine": (3, 0.6, -0.3, 0.03, 0.25, 0.12),
}
CORNER_RADIUS = 0.05
# oscillators N of (2), by the fit residual: the smallest N (of 8, 12, 16, 24, 32, 40, 48, ...)
# whose truncated series (11)-(13) of the path's joint trajectory, tracked exactly, stays within
# the force sensor's noise (0.3 N) of F_d: K_e max |n . (p(fit) - p_d)| <= 0.3 N at 50, 100 and
# 150 N. Circle: below 1e-3 N from N = 8 on (12 kept); sine: 0.22 N at N = 12 (150 N); the
# rounded triangle, whose curvature jumps at the corners make the coefficients fall off as j^-3:
# 1.16 N at N = 24, 0.39 N at 40, 0.27 N at 48 (fit_residual_N() below; the firmware's own fit
# against the plant's surfaces in tests/impedance/contact_test.cpp).
HARMONICS = {"circle": 12, "triangle": 48, "sine": 12}
FIT_RESIDUAL_TOL_N = 0.3
# the paper's gains per case (K_z, k_g, K_d, C_d) in this tree's units (x100, as printed, x40,
# as printed; see firmware/control/impedance/include/control/impedance/impedance_laws.hpp)
GAINS = {
    "circle": (3.2, 1.1, 1.3, 0.75),
    "triangle": (3.15, 1.3, 1.3, 0.75),
    "sine": (3.2, 1.2, 1.1, 0.72),
}
PAPER = {  # Tables 3-5: torque-based [10] and proposed: tracking mean/MSE [deg], force mean/MSE [N]
    "circle": ((4.2, 3.1, 3.4, 2.3), (2.7, 1.52, 2.3, 1.6)),
    "triangle": ((5.1, 3.3, 3.4, 2.5), (3.4, 1.6, 2.4, 2.1)),
    "sine": ((4.87, 3.17, 3.83, 2.4), (3.65, 2.32, 2.8, 1.95)),
}


def surface_start(task):
    """The surface point at the path's start and its outward normal (as the firmware's
    task_point() at u = 0 with delta = 0)."""
    shape, cx, cy, size, lam, travel = TASKS[task]
    if shape == 1:
        n = (-1.0, 0.0)
        return (cx + size * n[0], cy + size * n[1]), n
    if shape == 2:  # the first edge's start, rho below the core triangle's vertex at 210 deg
        a0 = math.radians(210.0)
        return (cx + size * math.cos(a0), cy + size * math.sin(a0) - CORNER_RADIUS), (0.0, -1.0)
    k = 2 * math.pi / lam
    x = cx
    dy = size * k * math.cos(0.0)
    nn = math.hypot(dy, 1.0)
    return (x, cy), (-dy / nn, 1.0 / nn)


def ik(x, y, elbow=ELBOW):
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    q2 = elbow * math.acos(max(-1.0, min(1.0, c2)))
    q1 = math.atan2(y, x) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
    return q1, q2


# lambda of (14), so that its two terms weigh alike: (1 - lambda) / lambda = mean |q_d - q|^2 /
# mean s_k^2 (deg^2 over N^2), the median over the nine cases of fixed-l runs (3 s, 1.6e-9; the
# ratio ranges over 7.6e-10 .. 6.1e-9). The image's default 1 - 1e-5 lets the force term
# (about F_d^2 = 2.5e3 .. 2.3e4 N^2) outweigh the tracking term (4e-6 .. 7e-5 deg^2) 1e4-fold:
# J is then the power of the estimate |F_hat|^2, which falls as l grows (a smoother, later
# estimate; triangle at 150 N, fixed l of 1e-3, 1.2e-3, 1.5e-3: J 0.2348, 0.2343, 0.2340) while
# the tracking worsens (0.0031, 0.0035, 0.0040 deg): its minimum is not the law's best l.
COST_LAMBDA = 1.0 - 1.6e-9
PERIOD_S = 1e-3  # runtime.period_us = 1000

# extremum seeking's probe and demodulation. The image's 5 Hz probe is the 10th harmonic of the
# 2 s lap: J's variation along the path (corners, curvature) then demodulates into a constant
# "gradient" that the integrator follows whatever J(l) does (with the image's ES values l rose
# by 2.5e-5 per second on the triangle at 150 N, from 1.12e-3 to 1.6e-3 in 18 s; at 5.25 Hz and
# otherwise the same it stayed within 2 % of 1.14e-3). At 5.25 Hz, an odd multiple of half the
# lap frequency, the path's harmonics beat at 0.25 Hz and more and cancel over two laps. The window of (14) (m = 100 samples at
# 1 kHz) delays J by (m - 1) dt / 2 = 49.5 ms, 1.63 rad of the probe: demodulated with the probe
# itself (phi = 0) the gradient would come with cos(1.63) = -0.06, the wrong sign; phi is that
# delay (control/impedance/extremum_seeking.hpp).
COST_WINDOW = 100
ES_OMEGA = 2 * math.pi * 5.25
ES_PHASE = ES_OMEGA * (COST_WINDOW - 1) * PERIOD_S / 2

# the firmware's nominal model (seed 002 Section 2.1) for the observer-gain rule below
NOMINAL = dict(m1=3.5, m2=3.5, d1=0.25, d2=0.25, i1=1.3, i2=1.9)
TASK_STIFFNESS = 1e4
FORCES_N = (50.0, 100.0, 150.0)


def path_point(task, u, fd):
    """The desired tip point and the surface's outward normal at the fraction u of the period
    (the path F_d / K inside the surface; own code, as the firmware's task_point())."""
    shape, cx, cy, size, lam, travel = TASKS[task]
    delta = fd / TASK_STIFFNESS
    u -= math.floor(u)
    if shape == 1:
        a = math.pi + 2 * math.pi * u
        n = np.array([math.cos(a), math.sin(a)])
        return np.array([cx, cy]) + (size - delta) * n, n
    if shape == 2:
        r = CORNER_RADIUS - delta
        edge = size * math.sqrt(3.0)
        arc = 2 * math.pi / 3 * r
        s = u * (3 * edge + 3 * arc)
        for k in range(3):
            a0 = math.radians(210.0 + 120.0 * k)
            v0 = np.array([cx + size * math.cos(a0), cy + size * math.sin(a0)])
            v1 = np.array([cx + size * math.cos(a0 + 2 * math.pi / 3),
                           cy + size * math.sin(a0 + 2 * math.pi / 3)])
            na = math.radians(270.0 + 120.0 * k)
            if s <= edge:
                n = np.array([math.cos(na), math.sin(na)])
                return v0 + r * n + s / edge * (v1 - v0), n
            s -= edge
            if s <= arc or k == 2:
                n = np.array([math.cos(na + s / r), math.sin(na + s / r)])
                return v1 + r * n, n
            s -= arc
    k = 2 * math.pi / lam
    x = cx + travel * math.sin(2 * math.pi * u)
    dy = size * k * math.cos(k * (x - cx))
    n = np.array([-dy, 1.0]) / math.hypot(dy, 1.0)
    return np.array([x, cy + size * math.sin(k * (x - cx))]) - delta * n, n


def path_joints(task, fd, samples=512):
    """q_i0: the inverse kinematics of the path at `samples` instants of one period, unwrapped."""
    q = np.array([ik(*path_point(task, k / samples, fd)[0]) for k in range(samples)])
    return np.unwrap(q, axis=0)


def mass_matrix_eigs(q1, q2, m=NOMINAL):
    """Eigenvalues (ascending) of the nominal M(q) of the firmware's model (Lagrange form of
    Section 2.1, see control/impedance/arm2_dynamics.hpp)."""
    c2 = math.cos(q2)
    m11 = m["m1"] * m["d1"] ** 2 + m["i1"] + m["i2"] + m["m2"] * (
        L1 * L1 + m["d2"] ** 2 + 2 * L1 * m["d2"] * c2)
    m12 = m["i2"] + m["m2"] * (m["d2"] ** 2 + L1 * m["d2"] * c2)
    m22 = m["i2"] + m["m2"] * m["d2"] ** 2
    return np.linalg.eigvalsh(np.array([[m11, m12], [m12, m22]]))


def observer_gain_rule(task, dt=PERIOD_S):
    """l0 = dt / min lambda_min(M) over the task's paths at 50, 100 and 150 N: the smallest l
    whose Euler step of the observer (18)-(19) does not overshoot on M's stiffest direction.
    Per step the error (20) of the mode with eigenvalue lambda of M is multiplied by
    1 - dt / (l lambda): l >= dt / lambda_min keeps every factor in [0, 1) (no sign alternation;
    the step is unstable below dt / (2 lambda_min)). A smaller l shortens the lag of (20),
    w~ = -l M w_e', which the rounded triangle's corners (w_e' about 1000 N m/s at 150 N) make
    the largest error of the observer (README, seed 002)."""
    lam_min = min(mass_matrix_eigs(q1, q2)[0] for fd in FORCES_N
                  for q1, q2 in path_joints(task, fd))
    return dt / lam_min


def fit_residual_N(task, fd, harmonics, samples=512, evaluate=2048):
    """The truncated Fourier series (11)-(13) of q_i0 with `harmonics` terms, tracked exactly:
    the force it would add, K_e |n . (p(fit) - p_d)|, mean and max over the period [N]."""
    q = path_joints(task, fd, samples)
    u = np.arange(evaluate) / evaluate
    fit = np.zeros((evaluate, 2))
    for i in range(2):
        c = np.fft.rfft(q[:, i]) / samples
        fit[:, i] = c[0].real
        for j in range(1, harmonics + 1):
            fit[:, i] += 2 * (c[j].real * np.cos(2 * math.pi * j * u) -
                              c[j].imag * np.sin(2 * math.pi * j * u))
    dev = []
    for k in range(evaluate):
        p, n = path_point(task, u[k], fd)
        a, b = fit[k]
        tip = np.array([L1 * math.cos(a) + L2 * math.cos(a + b),
                        L1 * math.sin(a) + L2 * math.sin(a + b)])
        dev.append(abs(float(np.dot(tip - p, n))))
    dev = TASK_STIFFNESS * np.array(dev)
    return float(np.mean(dev)), float(np.max(dev))


def scenario_sets(task):
    shape, cx, cy, size, lam, travel = TASKS[task]
    kz, kg, kd, cd = GAINS[task]
    (px, py), (nx, ny) = surface_start(task)
    q1, q2 = ik(px + 0.03 * nx, py + 0.03 * ny)
    s = [
        # the true arm: seed 002 Section 2.1, 0.4 kg of sensor and stylus on link 2
        "plant.m1=3.5", "plant.m2=3.9", "plant.l1=0.52", "plant.l2=0.52", "plant.lc1=0.25",
        "plant.lc2=0.25", "plant.i1=1.3", "plant.i2=1.9", "plant.g=9.8",
        "plant.friction=1", "plant.fc1=1", "plant.fc2=1", "plant.fs1=1.2", "plant.fs2=1.2",
        "plant.qds=0.01", "plant.sigma1=0.5", "plant.sigma2=0.5",
        "plant.q1_0=%.9f" % q1, "plant.q2_0=%.9f" % q2,
        "drive.effort_limit=400",
        "plant.contact=%d" % shape, "plant.contact.cx=%g" % cx, "plant.contact.cy=%g" % cy,
        "plant.contact.size=%g" % size, "plant.contact.wavelength=%g" % lam,
        "plant.contact.corner_radius=%g" % CORNER_RADIUS, "task.corner_radius=%g" % CORNER_RADIUS,
        "plant.contact.stiffness=10000", "plant.contact.damping=30",
        "plant.contact.friction=0.1", "plant.contact.sensor_noise_N=0.3",
        "task.shape=%d" % shape, "task.cx=%g" % cx, "task.cy=%g" % cy, "task.size=%g" % size,
        "task.wavelength=%g" % lam, "task.travel=%g" % travel, "task.period_s=2",
        "task.stiffness=10000", "task.contact_force_N=100", "task.elbow=%d" % ELBOW,
        "controller.kz=%g" % (100 * kz), "controller.kg=%g" % kg, "controller.pd=%g" % (40 * kd),
        "controller.dd=%g" % cd, "controller.cpg.harmonics=%d" % HARMONICS[task],
        "controller.ell0=%.4g" % observer_gain_rule(task),
        "controller.cost.lambda=%.12g" % COST_LAMBDA,
        "controller.cost.window=%d" % COST_WINDOW,
        "controller.es.omega=%.6g" % ES_OMEGA, "controller.es.phase=%.6g" % ES_PHASE,
    ]
    return tuple(s)


# ---- metrics ------------------------------------------------------------------------------

def _r(x, digits=6):
    """x to `digits` significant digits (None and non-finite values as None)."""
    if x is None or not math.isfinite(x):
        return None
    return float("%.*g" % (digits, x))


def _join(fw, plant, settle_s):
    run = fw["phase"] == analysis.PHASE_RUN
    if not run.any():
        return None, None, None
    t0 = float(fw["t_s"][run][0])
    sel = run & (fw["t_s"] >= t0 + settle_s - 1e-9)
    cycles = fw["cycle"][sel].astype(np.int64)
    pidx = {int(c): i for i, c in enumerate(plant["cycle"].astype(np.int64))}
    keep = np.array([int(c) in pidx for c in cycles], dtype=bool)
    fi = np.nonzero(sel)[0][keep]
    pi = np.array([pidx[int(c)] for c in cycles[keep]], dtype=np.int64)
    return fi, pi, t0


def impedance_metrics(fw, plant, values, controller, settle_s):
    """Over the RUN cycles after settle_s, matched on the cycle number:
    tracking error = true joint angle (plant.csv q1, q2) minus the law's reference q_d
    (firmware.csv q1_d, q2_d); mean of |e| and RMS over both joints' samples, in degrees;
    force error = true normal contact force (plant.csv fn) minus task.contact_force_N; mean of
    |.| and RMS; observer error = |F_hat - F| (firmware fx_hat, fy_hat: the observer's
    J^-T w_hat; plant fx, fy), RMS, for the two observer laws (null for the baseline, whose
    F_hat is the sensor itself); cost J (firmware cost_J) averaged over the first and the last
    0.5 s of the evaluated span (null for the baseline, which computes none); ell_final: the
    observer gain of the last RUN cycle."""
    m = {"settle_s": settle_s, "evaluated_cycles": 0,
         "tracking_error_mean_deg": None, "tracking_error_rms_deg": None,
         "force_error_mean_N": None, "force_error_rms_N": None, "observer_error_rms_N": None,
         "cost_J_initial": None, "cost_J_final": None, "ell_final": None,
         "contact_force_mean_N": None, "effort_limited_cycles": None}
    if fw.rows == 0 or plant.rows == 0 or not fw.has("q1_d", "cost_J") or \
            not plant.has("fn", "fx"):
        m["note"] = "no RUN data (firmware.csv or plant.csv missing, empty or without contact)"
        return m
    fi, pi, t0 = _join(fw, plant, settle_s)
    if fi is None or len(fi) == 0:
        m["note"] = "no cycle of RUN (after settling) is in both logs"
        return m
    fd = float(values.get("task.contact_force_N", 100.0))
    e = np.degrees(np.concatenate([plant["q1"][pi] - fw["q1_d"][fi],
                                   plant["q2"][pi] - fw["q2_d"][fi]]))
    ef = plant["fn"][pi] - fd
    m["evaluated_cycles"] = int(len(fi))
    m["tracking_error_mean_deg"] = _r(float(np.mean(np.abs(e))))
    m["tracking_error_rms_deg"] = _r(float(np.sqrt(np.mean(e * e))))
    m["force_error_mean_N"] = _r(float(np.mean(np.abs(ef))))
    m["force_error_rms_N"] = _r(float(np.sqrt(np.mean(ef * ef))))
    m["contact_force_mean_N"] = _r(float(np.mean(plant["fn"][pi])))
    m["effort_limited_cycles"] = int(np.sum(fw["effort_limited"][fi] != 0))
    m["ell_final"] = _r(float(fw["ell"][fi][-1])) if controller != "torque-impedance" else None
    if controller != "torque-impedance":
        d = np.hypot(fw["fx_hat"][fi] - plant["fx"][pi], fw["fy_hat"][fi] - plant["fy"][pi])
        m["observer_error_rms_N"] = _r(float(np.sqrt(np.mean(d * d))))
        t = fw["t_s"][fi]
        first = t <= t[0] + 0.5
        last = t >= t[-1] - 0.5
        m["cost_J_initial"] = _r(float(np.mean(fw["cost_J"][fi][first])))
        m["cost_J_final"] = _r(float(np.mean(fw["cost_J"][fi][last])))
    return m


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def _text(m):
    if not m.get("evaluated_cycles"):
        return ["metrics: %s" % m["note"]] if m.get("note") else []
    return [
        "tracking error after %g s of RUN [deg]: mean %s, rms %s;  contact force error [N]: mean "
        "%s, rms %s (mean force %s N)" % (
            m["settle_s"], _g(m["tracking_error_mean_deg"]), _g(m["tracking_error_rms_deg"]),
            _g(m["force_error_mean_N"]), _g(m["force_error_rms_N"]),
            _g(m["contact_force_mean_N"], "%.4g")),
        "observer error rms %s N;  cost J %s -> %s;  l final %s;  effort-limited cycles %s" % (
            _g(m["observer_error_rms_N"]), _g(m["cost_J_initial"]), _g(m["cost_J_final"]),
            _g(m["ell_final"]), m.get("effort_limited_cycles")),
    ]


# ---- plots (like the paper's Figures 5, 7 and 9) ------------------------------------------

def _plots(d, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fw, plant = d.fw, d.plant
    pdir = os.path.join(d.out_dir, "plots")
    os.makedirs(pdir, exist_ok=True)
    fi, pi, t0 = _join(fw, plant, 0.0)
    if fi is None or len(fi) == 0:
        return []
    t = fw["t_s"][fi] - t0
    fd = float(d.values.get("task.contact_force_N", 100.0))
    written = []

    def save(fig, name):
        p = os.path.join(pdir, name)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j, (qn, dn) in enumerate((("q1", "q1_d"), ("q2", "q2_d"))):
        ax[j].plot(t, np.degrees(fw[dn][fi]), label="q_d (CPG)", lw=1.2)
        ax[j].plot(t, np.degrees(plant[qn][pi]), "--", label="q (plant)", lw=1.0)
        ax[j].set_ylabel("joint %d [deg]" % (j + 1))
        ax[j].legend(loc="upper right", fontsize=8)
    ax[1].set_xlabel("time in RUN [s]")
    save(fig, "joint_tracking.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, np.degrees(plant["q1"][pi] - fw["q1_d"][fi]), label="joint 1")
    ax.plot(t, np.degrees(plant["q2"][pi] - fw["q2_d"][fi]), label="joint 2")
    ax.axvline(SETTLE_S, color="0.6", ls="--", lw=0.8, label="end of settling")
    ax.set_ylabel("q - q_d [deg]")
    ax.set_xlabel("time in RUN [s]")
    ax.legend(fontsize=8)
    save(fig, "tracking_error.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, fw["tau1_cmd"][fi], label="tau 1 commanded")
    ax.plot(t, fw["tau2_cmd"][fi], label="tau 2 commanded")
    ax.set_ylabel("torque [N m]")
    ax.set_xlabel("time in RUN [s]")
    ax.legend(fontsize=8)
    save(fig, "joint_torques.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, plant["fn"][pi], label="contact force (plant, normal)")
    ax.plot(t, np.hypot(fw["fx_hat"][fi], fw["fy_hat"][fi]), lw=0.8,
            label="|F_hat| (observer; sensor for the baseline)")
    ax.axhline(fd, color="k", ls=":", lw=1.0, label="F_d")
    ax.set_ylabel("force [N]")
    ax.set_xlabel("time in RUN [s]")
    ax.legend(fontsize=8)
    save(fig, "contact_force.png")

    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax[0].plot(t, fw["cost_J"][fi])
    ax[0].set_ylabel("cost J (14)")
    ax[1].plot(t, fw["ell"][fi])
    ax[1].set_ylabel("observer gain l")
    ax[1].set_xlabel("time in RUN [s]")
    save(fig, "cost_J.png")
    return written


def _make(task, case):
    def metrics(d):
        return impedance_metrics(d.fw, d.plant, d.values, d.controller.name, d.scenario.settle_s)

    return config.Scenario(
        name="arm2-impedance-%s" % task,
        description="seed 002 Case %d: 2-joint arm (Section 2.1) pressing on a compliant %s "
                    "(1e4 N/m) with task.contact_force_N (50, 100, 150 N), CPG reference, "
                    "force sensor on the bus" % (case, {"circle": "cylinder",
                                                        "triangle": "rounded triangular prism",
                                                        "sine": "sine floor"}[task]),
        plant="arm2-plant",
        firmware="arm2-impedance-firmware",
        default_mode="lockstep",
        default_duration_s=4.0,
        controllers=CONTROLLERS,
        settle_s=SETTLE_S,
        sets=scenario_sets(task),
        firmware_columns=tuple(FIRMWARE_COLUMNS),
        plant_columns=tuple(PLANT_COLUMNS),
        metrics=metrics,
        metrics_text=_text,
        plots=_plots,
    )


SCENARIOS = [_make("circle", 1), _make("triangle", 2), _make("sine", 3)]
