"""lwr-cutting and lwr-folding: seed 004's KUKA LWR4+ guided by a simulated human hand, with the
passive virtual-constraint controller (gac) or a baseline (dc, gc), over the bus.

The plant (plant_sim/lwr_plant, lwr-plant) simulates the 7-joint arm on Orocos KDL at 10 kHz, the
hand (human.* keys, --seed), the cutting task's virtual sphere and the F/T sensor node; the
firmware (firmware/apps/lwr, lwr-firmware) runs the law at 1 kHz. Metrics (summary.json
"metrics"), over the RUN cycles:

  psi_max               largest psi* (eq. (6)) the firmware measured
  pos_error_mean_m      mean |e_p*| (tool centre point to the nearest desired pose), firmware
  ang_error_mean_rad    mean angle of Q_e* (tool orientation to the nearest desired one)
  energy_J              int |v^T F_h| dt, the energy exchanged between hand and robot (seed
                        004, Section VI), from the plant's true hand wrench and tool velocity
  duration_s            time from the start of the hand's motion until the task was done: the
                        nearest pose reached 85 % of the arc (cutting: sigma* >= 0.85
                        sigma_max) or of the hand's fold (folding, phase 2); null if never
  path_length_m         int |p_dot| dt of the true tool centre point
  orientation_path_rad  int |omega| dt (sum of the angles between consecutive orientations)
  nearest_pose_iterations_max   largest LM iteration count of a cycle (0: closed form)
  nearest_pose_us_p99   99th percentile of the nearest-pose search's wall time per cycle
                        (firmware.timing.csv), with p50 and max beside it
  passivity_residual    the storage-function balance of (23) over the run, in joules:
                        max over k of  S_k - S_0 + W_task(0 -> k),  S = 1/2 k eps^2 (firmware,
                        0 for the baselines) and W_task = sum_j (tau_applied,j - g_fw,j-1)^T
                        (q_j+1 - q_j) the work the law's task part (J^T u_T - D_q qd) did on the
                        arm: the torque the drive latched at SYNC j is the command of cycle
                        j-1 (g_fw,j-1 its gravity part), held over [t_j, t_j+1) (ideal current
                        loop), against the plant's true joint motion. (23) with the arm's
                        kinetic energy taken out (the arm itself is passive) says this is
                        <= -int (v^T D v + qd^T D_q qd) dt <= 0; > 0 means the sampled law
                        generated energy. passivity_dissipated_J is minus its final value.
"""
import math
import os

import numpy as np

from hil_lib import analysis, config

TARGETS = {
    "lwr-plant": "plant_sim/lwr_plant/lwr-plant",
    "lwr-firmware": "firmware/apps/lwr/lwr-firmware",
}

GROUPS = {"human": "plant", "ft": "plant"}

AXES = 7
TELEMETRY = ("psi,storage_J,pos_err_m,ang_err_rad,nearest_iter,flags,task_phase,sigma1,xd_x,xd_y,"
             "xd_z,fh_x,fh_y,fh_z,mh_x,mh_y,mh_z,g1,g2,g3,g4,g5,g6,g7").split(",")
FIRMWARE_COLUMNS = (["cycle", "t_s", "phase"] + ["q%d_meas" % i for i in range(1, AXES + 1)] +
                    ["qd%d_meas" % i for i in range(1, AXES + 1)] + TELEMETRY +
                    ["tau%d_cmd" % i for i in range(1, AXES + 1)] +
                    ["statusword%d" % i for i in range(1, AXES + 1)] + ["compute_ns"])
PLANT_COLUMNS = (["cycle", "t_s"] + ["q%d" % i for i in range(1, AXES + 1)] +
                 ["qd%d" % i for i in range(1, AXES + 1)] +
                 ["tau%d_applied" % i for i in range(1, AXES + 1)] +
                 "x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,fh_x,fh_y,fh_z,mh_x,mh_y,mh_z,hand_saturated,"
                 "pushing,target_x,target_y,target_z,fs_x,fs_y,fs_z,kinetic_J,potential_J,sphere_J,"
                 "w_motor_J,w_hand_J,w_sphere_J,w_loss_J,hand_energy_abs_J,limits,"
                 "drives_enabled".split(","))

CUTTING_SIGMA_MAX = 0.125
DONE_FRACTION = 0.85  # duration_s: the task counts as done at 85 % of the arc or of the fold

GAC = config.Controller("gac", "seed 004's passive virtual-constraint law (eq. (13)-(17), "
                        "Remark 3) with gravity compensation", ("controller.law=0",))
DC = config.Controller("dc", "dissipative virtual fixture with the seed's parameter values "
                       "(control/phri_baselines.hpp)", ("controller.law=1",))
GC = config.Controller("gc", "gravity compensation only", ("controller.law=2",))

_DEG = math.pi / 180.0
FOLDING_Q0_DEG = (134.248, -73.44, -71.88, 85.197, 77.4, -54.865, 52.52)
FOLDING_TOOL = (0.2628, 0.0013, 0.0503)

# The sampled-wall damping of the gac law (controller.wall_damping_gain, control/
# virtual_constraint.hpp): the seed's law is a continuous-time result; sampled at 1 kHz with the
# bus's one-cycle command delay and the difference-quotient velocity, the stiff wall near
# psi* = 1 needs damping of about K (T/2 + 1.5 T), i.e. 4 times the classic K T / 2 level, for
# a hand that pushes off with its largest force (without it psi* passes 1 and the sampled wall
# drives a limit cycle; tests/hil_lwr push_off). It only adds dissipation and vanishes as T -> 0.
WALL_DAMPING = "controller.wall_damping_gain=4"

CUTTING_SETS = (
    "plant.task=0", "task.kind=0", WALL_DAMPING,
    "controller.r_m=0.01", "controller.theta_m_deg=5", "controller.alpha=0.05",
)
FOLDING_SETS = (
    ("plant.task=1", "plant.sphere=0", "task.kind=1", WALL_DAMPING,
     "controller.r_m=0.005", "controller.theta_m_deg=3", "controller.alpha=0.025",
     "plant.tool_x=%r" % FOLDING_TOOL[0], "plant.tool_y=%r" % FOLDING_TOOL[1],
     "plant.tool_z=%r" % FOLDING_TOOL[2],
     "human.move_s=3.5", "human.phase2_s=4.5", "human.move2_s=3", "task.phase_switch=0",
     "task.switch_s=4.5") +
    tuple("plant.q%d_0=%r" % (i + 1, v * _DEG) for i, v in enumerate(FOLDING_Q0_DEG)))


def _r(x, digits=6):
    if x is None:
        return None
    x = float(x)
    return float("%.*g" % (digits, x)) if math.isfinite(x) else None


def _join(fw, plant):
    pidx = {int(c): i for i, c in enumerate(plant["cycle"].astype(np.int64))}
    fi, pi = [], []
    for i, c in enumerate(fw["cycle"].astype(np.int64)):
        j = pidx.get(int(c))
        if j is not None:
            fi.append(i)
            pi.append(j)
    return np.array(fi, dtype=np.int64), np.array(pi, dtype=np.int64)


def _run_rows(d):
    fw, plant = d.fw, d.plant
    if fw.rows == 0 or plant.rows == 0 or not fw.has("phase", "psi") or not plant.has("x"):
        return None
    fi, pi = _join(fw, plant)
    run = fw["phase"][fi] == analysis.PHASE_RUN
    if not run.any():
        return None
    return fi[run], pi[run]


def _timing(d):
    t = analysis.Table(os.path.join(d.out_dir, "firmware.timing.csv"),
                       ("cycle", "nearest_ns", "step_ns"))
    return t if t.rows and not t.error else None


def passivity(d, fi, pi):
    """(residual_max, residual_final, series) of the balance described at the top."""
    fw, plant = d.fw, d.plant
    q = np.stack([plant["q%d" % i] for i in range(1, AXES + 1)], axis=1)
    tau = np.stack([plant["tau%d_applied" % i] for i in range(1, AXES + 1)], axis=1)
    g = np.stack([fw["g%d" % i] for i in range(1, AXES + 1)], axis=1)
    cyc_fw = {int(c): i for i, c in enumerate(fw["cycle"].astype(np.int64))}
    storage = fw["storage_J"]
    # plant row j (cycle c) carries the command of firmware cycle c-1, held over [t_j, t_j+1)
    work = [0.0]
    for a, b in zip(pi[:-1], pi[1:]):
        c = int(plant["cycle"][a])
        k = cyc_fw.get(c - 1)
        if k is None or fw["phase"][k] != analysis.PHASE_RUN:
            work.append(work[-1])
            continue
        work.append(work[-1] + float(np.dot(tau[a] - g[k], q[b] - q[a])))
    work = np.array(work)
    s = storage[fi] - storage[fi[0]]
    res = s + work
    return float(res.max()), float(res[-1]), res


def _metrics(d):
    m = {"evaluated_cycles": 0}
    rows = _run_rows(d)
    if rows is None:
        m["note"] = "no RUN data (firmware.csv or plant.csv missing, empty or without RUN)"
        return m
    fi, pi = rows
    fw, plant = d.fw, d.plant
    t = fw["t_s"][fi]
    m["evaluated_cycles"] = int(len(fi))
    m["psi_max"] = _r(fw["psi"][fi].max())
    m["psi_at_or_beyond_1_cycles"] = int((fw["psi"][fi] >= 1.0).sum())
    m["pos_error_mean_m"] = _r(fw["pos_err_m"][fi].mean())
    m["pos_error_max_m"] = _r(fw["pos_err_m"][fi].max())
    m["ang_error_mean_rad"] = _r(fw["ang_err_rad"][fi].mean())
    m["ang_error_max_rad"] = _r(fw["ang_err_rad"][fi].max())
    m["energy_J"] = _r(plant["hand_energy_abs_J"][pi[-1]] - plant["hand_energy_abs_J"][pi[0]])
    p = np.stack([plant["x"][pi], plant["y"][pi], plant["z"][pi]], axis=1)
    m["path_length_m"] = _r(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    qq = np.stack([plant["qw"][pi], plant["qx"][pi], plant["qy"][pi], plant["qz"][pi]], axis=1)
    dots = np.clip(np.abs(np.sum(qq[1:] * qq[:-1], axis=1)), 0.0, 1.0)
    m["orientation_path_rad"] = _r((2.0 * np.arccos(dots)).sum())
    # task completion
    v = d.values
    start = v.get("human.start_s", 0.5)
    done = None
    if v.get("task.kind", 0) == 0:
        hit = np.nonzero(fw["sigma1"][fi] >= DONE_FRACTION * CUTTING_SIGMA_MAX)[0]
    else:
        goal = abs(v.get("human.fold_rad", -0.8))
        hit = np.nonzero((fw["task_phase"][fi] == 2) &
                         (np.abs(fw["sigma1"][fi]) >= DONE_FRACTION * goal))[0]
    if hit.size:
        done = float(t[hit[0]] - t[0]) - start
    m["duration_s"] = _r(done)
    m["nearest_pose_iterations_max"] = int(fw["nearest_iter"][fi].max())
    m["nearest_pose_not_converged_cycles"] = int(
        ((fw["flags"][fi].astype(np.int64) & 8) != 0).sum())
    m["psi_guard_cycles"] = int(((fw["flags"][fi].astype(np.int64) & 1) != 0).sum())
    m["wrench_stale_cycles"] = int(((fw["flags"][fi].astype(np.int64) & 256) != 0).sum())
    tm = _timing(d)
    if tm is not None:
        ns = tm["nearest_ns"] / 1000.0
        st = tm["step_ns"] / 1000.0
        m["nearest_pose_us_p50"] = _r(np.percentile(ns, 50))
        m["nearest_pose_us_p99"] = _r(np.percentile(ns, 99))
        m["nearest_pose_us_max"] = _r(ns.max())
        m["law_step_us_p50"] = _r(np.percentile(st, 50))
        m["law_step_us_p99"] = _r(np.percentile(st, 99))
    else:
        ph = (d.fw_stats or {}).get("phri", {})
        m["nearest_pose_us_p99"] = (ph.get("nearest_pose_us") or {}).get("p99")
    rmax, rfin, _ = passivity(d, fi, pi)
    m["passivity_residual"] = _r(rmax)
    m["passivity_dissipated_J"] = _r(-rfin)
    m["hand_work_J"] = _r(plant["w_hand_J"][pi[-1]] - plant["w_hand_J"][pi[0]])
    fh = np.stack([plant["fh_x"][pi], plant["fh_y"][pi], plant["fh_z"][pi]], axis=1)
    m["hand_force_max_N"] = _r(np.linalg.norm(fh, axis=1).max())
    m["hand_saturated_cycles"] = int(plant["hand_saturated"][pi].sum())
    m["push_off_cycles"] = int(plant["pushing"][pi].sum())
    m["joint_limit_cycles"] = int((plant["limits"][pi] != 0).sum())
    ph = (d.fw_stats or {}).get("phri", {})
    m["phase_switch_s"] = ph.get("phase_switch_s")
    m["plant_energy_balance_error_J"] = (d.plant_stats or {}).get("energy_balance_error_J")
    return m


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def _text(m):
    if not m.get("evaluated_cycles"):
        return ["metrics: %s" % m["note"]] if m.get("note") else []
    return [
        "psi* max %s (bound 1; %d cycles at or beyond 1, %d at the guard)" % (
            _g(m["psi_max"], "%.4g"), m["psi_at_or_beyond_1_cycles"], m["psi_guard_cycles"]),
        "errors to the nearest desired pose: position mean %s mm (max %s), angle mean %s rad "
        "(max %s)" % (_g(1e3 * m["pos_error_mean_m"]), _g(1e3 * m["pos_error_max_m"]),
                      _g(m["ang_error_mean_rad"]), _g(m["ang_error_max_rad"])),
        "hand: energy int|v^T F| %s J, work %s J, max force %s N (%d cycles at its limit, %d "
        "pushing off); task done after %s s" % (
            _g(m["energy_J"]), _g(m["hand_work_J"]), _g(m["hand_force_max_N"]),
            m["hand_saturated_cycles"], m["push_off_cycles"], _g(m["duration_s"])),
        "path: position %s m, orientation %s rad" % (_g(m["path_length_m"], "%.4g"),
                                                    _g(m["orientation_path_rad"], "%.4g")),
        "nearest pose: iterations max %d; search us p50 %s p99 %s max %s" % (
            m["nearest_pose_iterations_max"], _g(m.get("nearest_pose_us_p50")),
            _g(m.get("nearest_pose_us_p99")), _g(m.get("nearest_pose_us_max"))),
        "passivity (23): residual max %s J (<= 0: passive), dissipated %s J" % (
            _g(m["passivity_residual"]), _g(m["passivity_dissipated_J"])),
    ]


def _plots(d, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = _run_rows(d)
    if rows is None:
        return []
    fi, pi = rows
    fw, plant = d.fw, d.plant
    pdir = os.path.join(d.out_dir, "plots")
    os.makedirs(pdir, exist_ok=True)
    out = []
    t = fw["t_s"][fi]

    def save(fig, name):
        path = os.path.join(pdir, name)
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        out.append(path)

    # desired (nearest x_d) and actual paths, three projections
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
    act = {"x": plant["x"][pi], "y": plant["y"][pi], "z": plant["z"][pi]}
    des = {"x": fw["xd_x"][fi], "y": fw["xd_y"][fi], "z": fw["xd_z"][fi]}
    for ax, (a, b) in zip(axes, (("x", "y"), ("x", "z"), ("y", "z"))):
        ax.plot(des[a], des[b], "g-", lw=2.0, label="desired (nearest pose)")
        ax.plot(act[a], act[b], "b-", lw=0.9, label="actual (plant)")
        ax.plot(plant["target_" + a][pi], plant["target_" + b][pi], color="0.6", lw=0.6,
                ls=":", label="hand target")
        ax.set_xlabel(a + " [m]")
        ax.set_ylabel(b + " [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title + ": tool path")
    save(fig, "paths.png")

    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(t, fw["psi"][fi], label="psi*")
    ax.axhline(1.0, color="r", ls="--", label="bound psi* = 1")
    ax.set_xlabel("RUN time [s]")
    ax.set_ylabel("psi*")
    ax.set_ylim(bottom=0.0, top=max(1.1, float(fw["psi"][fi].max()) * 1.05))
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title + ": psi* (6)")
    save(fig, "psi.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    a1.plot(t, 1e3 * fw["pos_err_m"][fi])
    a1.axhline(1e3 * d.values.get("controller.r_m", 0.01), color="r", ls="--", label="r_m")
    a1.set_ylabel("|e_p*| [mm]")
    a1.legend(fontsize=8)
    a1.grid(True, lw=0.3)
    a2.plot(t, fw["ang_err_rad"][fi])
    a2.axhline(d.values.get("controller.theta_m_deg", 5.0) * _DEG, color="r", ls="--",
               label="theta_m")
    a2.set_ylabel("angle of Q_e* [rad]")
    a2.set_xlabel("RUN time [s]")
    a2.legend(fontsize=8)
    a2.grid(True, lw=0.3)
    a1.set_title(title + ": errors to the nearest desired pose")
    save(fig, "errors.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for c, col in zip("xyz", ("C0", "C1", "C2")):
        a1.plot(t, fw["fh_" + c][fi], color=col, lw=0.7, label="F_%s (F/T sensor)" % c)
    fh = np.stack([plant["fh_x"][pi], plant["fh_y"][pi], plant["fh_z"][pi]], axis=1)
    a1.plot(t, np.linalg.norm(fh, axis=1), "k-", lw=0.8, label="|F| (true)")
    a1.axhline(d.values.get("human.max_force", 40.0), color="r", ls="--", lw=0.8,
               label="hand limit")
    a1.set_ylabel("hand force [N]")
    a1.legend(fontsize=7, ncol=3)
    a1.grid(True, lw=0.3)
    for c, col in zip("xyz", ("C0", "C1", "C2")):
        a2.plot(t, fw["mh_" + c][fi], color=col, lw=0.7, label="M_%s" % c)
    a2.set_ylabel("hand torque [N m]")
    a2.set_xlabel("RUN time [s]")
    a2.legend(fontsize=7, ncol=3)
    a2.grid(True, lw=0.3)
    a1.set_title(title + ": the human's wrench")
    save(fig, "human_wrench.png")

    _, _, res = passivity(d, fi, pi)
    fig, ax = plt.subplots(figsize=(9, 3.8))
    e0 = plant["hand_energy_abs_J"][pi[0]]
    ax.plot(t, plant["hand_energy_abs_J"][pi] - e0, label="int |v^T F_h| dt")
    ax.plot(t, plant["w_hand_J"][pi] - plant["w_hand_J"][pi[0]], label="hand work int v^T F_h dt")
    ax.plot(t, fw["storage_J"][fi], label="storage 1/2 k eps^2")
    ax.plot(t, res, label="passivity balance (<= 0)")
    ax.set_xlabel("RUN time [s]")
    ax.set_ylabel("[J]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title + ": energy")
    save(fig, "energy.png")
    return out


def _scenario(name, description, duration, sets):
    return config.Scenario(
        name=name,
        description=description,
        plant="lwr-plant",
        firmware="lwr-firmware",
        default_mode="lockstep",
        default_duration_s=duration,
        controllers=(GAC, DC, GC),
        settle_s=0.0,
        sets=sets,
        firmware_columns=tuple(FIRMWARE_COLUMNS),
        plant_columns=tuple(PLANT_COLUMNS),
        metrics=_metrics,
        metrics_text=_text,
        plots=_plots,
    )


SCENARIOS = [
    _scenario("lwr-cutting",
              "KUKA LWR4+ (seed 004), a simulated hand guides the knife along the arc (27)-(28) "
              "on the virtual sphere (2000 N/m), from q0 = [90 -45 0 90 0 -45 -35] deg",
              7.0, CUTTING_SETS),
    _scenario("lwr-folding",
              "KUKA LWR4+ (seed 004), a simulated hand folds a board: phase 1 in the inclined "
              "plane, switch at task.switch_s, phase 2 rotation about the contact line",
              8.5, FOLDING_SETS),
]
