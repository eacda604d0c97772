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
# oscillators of (2): the rounded triangle's curvature jumps need more harmonics
HARMONICS = {"circle": 12, "triangle": 24, "sine": 12}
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
