"""PNG plots of a run (matplotlib, Agg backend: no display needed)."""
import os

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)

from hil_lib.analysis import PHASE_RUN  # noqa: E402


def _shade_run(ax, fw, settle_s):
    if fw.rows == 0 or not fw.has("phase", "t_s"):
        return
    run = fw["phase"] == PHASE_RUN
    if run.any():
        t = fw["t_s"][run]
        ax.axvspan(t[0], t[-1], color="0.93", zorder=0, label="RUN")
        ax.axvline(t[0] + settle_s, color="0.6", lw=0.8, ls="--", label="end of settling")


def _joined(fw, plant):
    """Firmware and plant rows of the same cycle: (firmware index, plant index)."""
    if fw.rows == 0 or plant.rows == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    pidx = {int(c): i for i, c in enumerate(plant["cycle"].astype(np.int64))}
    fi, pi = [], []
    for i, c in enumerate(fw["cycle"].astype(np.int64)):
        j = pidx.get(int(c))
        if j is not None:
            fi.append(i)
            pi.append(j)
    return np.array(fi, dtype=np.int64), np.array(pi, dtype=np.int64)


def arm2_plots(out_dir, fw, plant, settle_s, budget_us, title):
    """joint_positions.png, tracking_error.png, joint_torques.png, compute_time.png."""
    pdir = os.path.join(out_dir, "plots")
    os.makedirs(pdir, exist_ok=True)
    written = []
    fi, pi = _joined(fw, plant)

    # joint positions: true (plant) against the reference (firmware) and the measurement
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for j, ax in enumerate(axes, start=1):
        _shade_run(ax, fw, settle_s)
        if plant.rows:
            ax.plot(plant["t_s"], plant["q%d" % j], lw=1.2, label="q%d true (plant)" % j)
        if fw.rows:
            ax.plot(fw["t_s"], fw["q%d_ref" % j], lw=1.0, ls="--", label="q%d reference" % j)
        ax.set_ylabel("q%d [rad]" % j)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title + ": joint positions")
    written.append(_save(fig, pdir, "joint_positions.png"))

    # tracking error over the cycles present in both logs
    fig, ax = plt.subplots(figsize=(10, 4))
    _shade_run(ax, fw, settle_s)
    if len(fi):
        t = fw["t_s"][fi]
        for j in (1, 2):
            e = plant["q%d" % j][pi] - fw["q%d_ref" % j][fi]
            ax.plot(t, 1e3 * e, lw=1.0, label="e%d = q%d true - q%d ref" % (j, j, j))
        run = fw["phase"][fi] == PHASE_RUN
        if run.any():
            t_run = t[run]
            after = t_run >= t_run[0] + settle_s
            if after.any():
                e_all = np.concatenate([1e3 * (plant["q%d" % j][pi] - fw["q%d_ref" % j][fi])[run][
                    after] for j in (1, 2)])
                lim = 1.5 * np.abs(e_all).max() if e_all.size else None
                if lim:
                    ax.set_ylim(-lim, lim)
                ax.set_xlim(t_run[0], t_run[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error [mrad]")
    ax.set_title(title + ": tracking error during RUN (y range from the settled part)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize=8)
    written.append(_save(fig, pdir, "tracking_error.png"))

    written.append(_torque_plot(pdir, fw, plant, settle_s, title))

    written.append(_compute_time_plot(pdir, fw, budget_us, title))
    return written


def _compute_time_plot(pdir, fw, budget_us, title):
    """compute_time.png: the firmware's compute time per cycle, over time and as a histogram,
    against the budget."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    if fw.rows and fw.has("compute_ns"):
        us = fw["compute_ns"] / 1000.0
        a1.plot(fw["t_s"], us, lw=0.5, marker=".", ms=1.5, ls="none")
        a2.hist(us, bins=80, log=True)
        if budget_us:
            a1.axhline(budget_us, color="r", lw=0.8, label="budget %g us" % budget_us)
            a1.legend(loc="upper right", fontsize=8)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("compute time per cycle [us]")
    a1.set_yscale("log")
    a1.grid(True, lw=0.3)
    a2.set_xlabel("compute time [us]")
    a2.set_ylabel("cycles")
    a1.set_title(title + ": compute time per cycle")
    return _save(fig, pdir, "compute_time.png")


def _torque_plot(pdir, fw, plant, settle_s, title):
    """joint_torques.png: commanded torque (firmware) and what the arm got (plant, after the
    drive's torque response)."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for j, ax in enumerate(axes, start=1):
        _shade_run(ax, fw, settle_s)
        if fw.rows:
            ax.plot(fw["t_s"], fw["tau%d_cmd" % j], lw=1.0, label="tau%d command" % j)
        if plant.rows:
            ax.plot(plant["t_s"], plant["tau%d_actual" % j], lw=1.0, ls="--",
                    label="tau%d actual (plant)" % j)
        ax.set_ylabel("tau%d [N m]" % j)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title + ": joint torques")
    return _save(fig, pdir, "joint_torques.png")


def arm2_contour_plots(out_dir, fw, plant, settle_s, budget_us, title, curve, distance, command,
                       period_s, index):
    """Seed 000 contour runs: contour_path.png (the plant's end-effector path against the desired
    contour in the plane), contour_errors.png (tracking error, true contour error and the
    contour index over time), joint_torques.png, switching_gain.png (xi_hat and the sliding
    variable z2 against its boundary layer), compute_time.png.

    curve: (x, y) arrays of the whole desired contour; distance(x, y): the true contour error;
    command(t): P_d at RUN time t; index(eps_n, eps_t): the contour index (14)."""
    pdir = os.path.join(out_dir, "plots")
    os.makedirs(pdir, exist_ok=True)
    written = []
    fi, pi = _joined(fw, plant)
    have = len(fi) and fw.has("phase", "xd_m", "eps_n", "eps_t", "xi_hat", "z2", "rho")
    run = fw["phase"][fi] == PHASE_RUN if have else np.zeros(0, dtype=bool)
    have = have and run.any()
    if have:
        fr, pr = fi[run], pi[run]
        c0 = fw["cycle"][fr][0]
        t = (fw["cycle"][fr] - c0) * period_s  # RUN time
        x, y = plant["x_ee"][pr], plant["y_ee"][pr]
        after = t >= settle_s - 1e-9

    # path in the plane
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(curve[0], curve[1], color="0.5", lw=2.5, alpha=0.5, label="desired contour")
    if have:
        ax.plot(x[~after], y[~after], lw=0.9, color="tab:orange",
                label="end effector, first %g s" % settle_s)
        ax.plot(x[after], y[after], lw=0.9, color="tab:blue", label="end effector (plant)")
        xd, yd = command(t)
        step = max(1, int(round(0.1 / period_s)))
        sel = np.arange(0, len(t), step)
        ax.plot(xd[sel], yd[sel], "o", ms=4, mfc="none", color="tab:red",
                label="command P_d every 0.1 s")
        ax.plot(x[sel], y[sel], ".", ms=4, color="tab:blue")
        for k in sel:
            ax.plot([x[k], xd[k]], [y[k], yd[k]], color="tab:red", lw=0.4, alpha=0.6)
        ax.plot(x[0], y[0], "k^", ms=7, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title + ": path against the contour")
    written.append(_save(fig, pdir, "contour_path.png"))

    # tracking and contour error over time
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    if have:
        xd, yd = command(t)
        te = np.hypot(xd - x, yd - y)
        ce = distance(x, y)
        a1.semilogy(t, np.maximum(1e3 * te, 1e-6), lw=1.0, label="tracking error |P_d - P_a|")
        a1.semilogy(t, np.maximum(1e3 * ce, 1e-6), lw=1.0,
                    label="contour error (distance to the contour)")
        a1.axvline(settle_s, color="0.6", lw=0.8, ls="--", label="end of settling")
        ind = index(fw["eps_n"][fr], fw["eps_t"][fr])
        a2.plot(t, ind, lw=1.0, label="contour index eps_Ind (14)")
        a2.plot(t, fw["eps_n"][fr], lw=0.8, alpha=0.7, label="normal error eps_n")
        a2.plot(t, fw["eps_t"][fr], lw=0.8, alpha=0.7, label="tangential error eps_t")
        if after.any():
            lim = 1.5 * max(np.abs(ind[after]).max(),
                            np.abs(fw["eps_n"][fr][after]).max(), 1e-6)
            a2.set_ylim(-lim, max(lim, 1.1 * np.abs(fw["eps_t"][fr][after]).max()))
        a2.axvline(settle_s, color="0.6", lw=0.8, ls="--")
    a1.set_ylabel("error [mm]")
    a1.grid(True, which="both", lw=0.3)
    a1.legend(loc="upper right", fontsize=8)
    a1.set_title(title + ": tracking and contour error (plant end effector)")
    a2.set_ylabel("VCS error [-]")
    a2.set_xlabel("t since start of RUN [s]")
    a2.grid(True, lw=0.3)
    a2.legend(loc="upper right", fontsize=8)
    written.append(_save(fig, pdir, "contour_errors.png"))

    written.append(_torque_plot(pdir, fw, plant, settle_s, title))

    # switching gain adaptation (31)-(32)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    if have:
        a1.plot(t, fw["xi_hat"][fr], lw=1.2, label="xi_hat (31)")
        a1.set_ylabel("switching gain [1/s^2]")
        a2.plot(t, fw["z2"][fr], lw=0.6, label="sliding variable z2 (27)")
        a2.plot(t, fw["rho"][fr], color="r", lw=0.8, ls="--", label="boundary layer +-rho_eff")
        a2.plot(t, -fw["rho"][fr], color="r", lw=0.8, ls="--")
        if after.any():
            lim = 3.0 * max(np.abs(fw["rho"][fr][after]).max(), 1e-9)
            a2.set_ylim(-lim, lim)
    a1.grid(True, lw=0.3)
    a1.legend(loc="lower right", fontsize=8)
    a1.set_title(title + ": switching gain adaptation")
    a2.set_xlabel("t since start of RUN [s]")
    a2.set_ylabel("z2 [1/s]")
    a2.grid(True, lw=0.3)
    a2.legend(loc="upper right", fontsize=8)
    written.append(_save(fig, pdir, "switching_gain.png"))

    written.append(_compute_time_plot(pdir, fw, budget_us, title))
    return written


def _save(fig, pdir, name):
    path = os.path.join(pdir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
