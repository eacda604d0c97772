"""hexapod-circle, hexapod-square, hexapod-square-offset: the seed 003 hexapod (six linear direct
drives at 2 kHz over one CAN FD bus) tracking the seed's test motions with the four laws of the
firmware (cf-ff, p-ff, p-sm, p-sm-prime; firmware/apps/hexapod/INTERFACE.md).

Plant: plant_sim/hexapod_plant (hexapod-plant, GEOMETRY.md). Bus: one CAN FD bus, 1 Mbit/s
nominal and 16 Mbit/s data, SYNC + packed command + six FD feedback frames per 0.5 ms cycle, with
the user-space bus's timing model on (the schedule and its proof are in the README's seed 003
section). The commands are the cycle's last frames: they complete 428 us after SYNC (the plant
paces the heartbeats to one per cycle, after the command), so the deadline for counting a command
as late is set to 0.9 T.

Metrics (over the RUN cycles after settle_s, matched on the cycle number):
  actuator_error_rms_m     six values: RMS of (true strut length - q_ref) per strut
  error_rms_norm_m         RMS of the norm of the six-strut error vector
  cartesian_error_rms_m    RMS of |true platform position - (x_ref_m, y_ref_m, z_ref_m)|
  peak_force_N             largest |actual force| of a drive during RUN (plant)
  peak_speed_mps           largest |true strut speed| during RUN (plant)
  observer_error_rms_mps   RMS over struts of (qd_hat - true strut speed): the observer (16) for
                           p-ff / p-sm / p-sm-prime, the backward difference for cf-ff
  overshoot_m              (offset scenario, whole RUN) per strut: the largest excursion of the
                           error to the side opposite its initial sign, max over the struts
                           (after the initial offset is corrected, how far it goes past zero;
                           it includes the tracking error of the motion itself)
  settle_time_s            (offset scenario) first time after which every |error| stays below
                           10 % of the largest initial |error|
"""
import os

import numpy as np

from hil_lib import analysis, config

TARGETS = {
    "hexapod-plant": "plant_sim/hexapod_plant/hexapod-plant",
    "hexapod-firmware": "firmware/apps/hexapod/hexapod-firmware",
}

# The firmware's nominal model (model.*, INTERFACE.md).
GROUPS = {"model": "firmware"}

N = 6
PLANT_COLUMNS = (["cycle", "t_s", "x", "y", "z", "yaw", "pitch", "roll", "vx", "vy", "vz", "wx",
                  "wy", "wz"] +
                 ["%s%d%s" % (a, j, b) for a, b in (("q", ""), ("qd", ""), ("q", "_meas"),
                                                     ("qd", "_meas"), ("F", "_applied"),
                                                     ("F", "_actual"), ("alpha", ""),
                                                     ("beta", ""))
                  for j in range(1, N + 1)] +
                 ["x_fk", "y_fk", "z_fk"] + ["state%d" % j for j in range(1, N + 1)])

# The first is the scenarios' default (tools/hil run hexapod-circle: p-sm, the proposed law).
CONTROLLERS = (
    config.Controller("p-sm", "P-FF plus the sliding-mode friction correction (36)-(38), Table 2 "
                      "rho, epsilon, K_I", ("controller.law=2",)),
    config.Controller("p-ff", "passivity-based (15)-(17): desired-dynamics feedforward, K_D (s1 - "
                      "s2) with the Berghuis-Nijmeijer velocity observer", ("controller.law=1",)),
    config.Controller("cf-ff", "computed-force feedforward + PID on the actuator errors with the "
                      "differentiated velocity (Table 2: K_P 38000, k_I 85000, K_D 1000)",
                      ("controller.law=0",)),
    config.Controller("p-sm-prime", "P-SM retuned for large initial errors (P-SM')",
                      ("controller.law=3",)),
)

# The bus of the schedule (README, seed 003): timing model on, CAN FD 1 / 16 Mbit/s.
BUS_SETS = ("bus.fd=1", "bus.timing=1", "bus.bitrate=1000000", "bus.dbitrate=16000000",
            "plant.command_deadline_s=0.00045")


def _joined(d):
    fw, plant = d.fw, d.plant
    if fw.rows == 0 or plant.rows == 0 or not fw.has("cycle", "phase", "t_s"):
        return None
    pidx = {int(c): i for i, c in enumerate(plant["cycle"].astype(np.int64))}
    fi, pi = [], []
    for i, c in enumerate(fw["cycle"].astype(np.int64)):
        j = pidx.get(int(c))
        if j is not None:
            fi.append(i)
            pi.append(j)
    return np.array(fi, dtype=np.int64), np.array(pi, dtype=np.int64)


def _rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else None


def _r(x, digits=6):
    return analysis._r(x, digits)  # noqa: SLF001 (the runner's own rounding)


def _metrics(d, offset):
    m = {
        "settle_s": d.scenario.settle_s,
        "evaluated_cycles": 0,
        "actuator_error_rms_m": None,
        "error_rms_norm_m": None,
        "cartesian_error_rms_m": None,
        "peak_force_N": None,
        "peak_speed_mps": None,
        "observer_error_rms_mps": None,
    }
    if offset:
        m["overshoot_m"] = None
        m["overshoot_per_strut_m"] = None
        m["settle_time_s"] = None
    j = _joined(d)
    need_fw = ["q%d_ref" % k for k in range(1, N + 1)]
    if j is None or not d.fw.has(*need_fw) or not d.plant.has("q1", "qd1", "F1_actual"):
        m["note"] = "no RUN data (firmware.csv or plant.csv missing, empty or without q_ref)"
        return m
    fi, pi = j
    run = d.fw["phase"][fi] == analysis.PHASE_RUN
    if not run.any():
        m["note"] = "the firmware never reached RUN"
        return m
    fi, pi = fi[run], pi[run]
    t = d.fw["t_s"][fi]
    t0 = float(t[0])
    sel = t >= t0 + d.scenario.settle_s - 1e-9
    if not sel.any():
        m["note"] = "RUN shorter than the settling time"
        return m
    E = np.stack([d.plant["q%d" % k][pi] - d.fw["q%d_ref" % k][fi] for k in range(1, N + 1)], 1)
    Es = E[sel]
    m["evaluated_cycles"] = int(sel.sum())
    m["actuator_error_rms_m"] = [_r(_rms(Es[:, k])) for k in range(N)]
    m["error_rms_norm_m"] = _r(_rms(np.linalg.norm(Es, axis=1)))
    if d.fw.has("x_ref_m", "y_ref_m", "z_ref_m"):
        P = np.stack([d.plant[c][pi] for c in ("x", "y", "z")], 1)
        R = np.stack([d.fw[c][fi] for c in ("x_ref_m", "y_ref_m", "z_ref_m")], 1)
        m["cartesian_error_rms_m"] = _r(_rms(np.linalg.norm((P - R)[sel], axis=1)))
    F = np.stack([d.plant["F%d_actual" % k][pi] for k in range(1, N + 1)], 1)
    V = np.stack([d.plant["qd%d" % k][pi] for k in range(1, N + 1)], 1)
    m["peak_force_N"] = _r(np.abs(F).max())
    m["peak_speed_mps"] = _r(np.abs(V).max())
    if d.fw.has(*["qd%d_hat" % k for k in range(1, N + 1)]):
        H = np.stack([d.fw["qd%d_hat" % k][fi] for k in range(1, N + 1)], 1)
        m["observer_error_rms_mps"] = _r(_rms((H - V)[sel]))
    if offset:
        s0 = np.sign(E[0])
        s0[s0 == 0] = 1.0
        over = np.maximum(0.0, (-E * s0).max(axis=0))
        m["overshoot_per_strut_m"] = [_r(v) for v in over]
        m["overshoot_m"] = _r(over.max())
        band = 0.1 * np.abs(E[0]).max()
        outside = np.nonzero((np.abs(E) > band).any(axis=1))[0]
        if outside.size == 0:
            m["settle_time_s"] = 0.0
        elif outside[-1] + 1 < len(t):
            m["settle_time_s"] = _r(t[outside[-1] + 1] - t0)
        m["initial_error_m"] = _r(np.abs(E[0]).max())
    return m


def _um(v):
    return "-" if v is None else "%.1f" % (1e6 * v)


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def _text(m):
    if not m.get("evaluated_cycles"):
        return ["metrics: %s" % m["note"]] if m.get("note") else []
    lines = [
        "actuator error rms after %g s of RUN [um]: %s; norm %s; cartesian %s" % (
            m["settle_s"], " / ".join(_um(v) for v in m["actuator_error_rms_m"]),
            _um(m["error_rms_norm_m"]), _um(m["cartesian_error_rms_m"])),
        "peak force %s N, peak strut speed %s m/s; velocity estimate error rms %s m/s" % (
            _g(m["peak_force_N"], "%.1f"), _g(m["peak_speed_mps"], "%.3f"),
            _g(m["observer_error_rms_mps"], "%.3g")),
    ]
    if "overshoot_m" in m:
        lines.append("offset: initial error %s um, overshoot %s um, settled (10 %%) after %s s" % (
            _um(m.get("initial_error_m")), _um(m["overshoot_m"]), _g(m["settle_time_s"])))
    return lines


def _plots(d, title):
    from hil_lib import plots as hp
    import matplotlib.pyplot as plt

    pdir = os.path.join(d.out_dir, "plots")
    os.makedirs(pdir, exist_ok=True)
    out = []
    j = _joined(d)
    if j is None:
        return out
    fi, pi = j
    fw, pl = d.fw, d.plant
    t = fw["t_s"][fi]
    run = fw["phase"][fi] == analysis.PHASE_RUN
    has_ref = fw.has(*["q%d_ref" % k for k in range(1, N + 1)])

    # actuator errors (Fig. 5)
    if has_ref and run.any():
        fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
        for k, ax in enumerate(axes.T.flat, start=1):
            e = pl["q%d" % k][pi] - fw["q%d_ref" % k][fi]
            ax.plot(t[run], 1e6 * e[run], lw=0.8)
            ax.set_ylabel("e%d [um]" % k)
            ax.grid(True, lw=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        fig.suptitle(title + ": actuator errors (true length - q_ref) during RUN")
        out.append(hp._save(fig, pdir, "actuator_errors.png"))

        # per-run RMS bars (Fig. 4; several runs: tools/hexapod-compare)
        m = _metrics(d, False)
        if m.get("actuator_error_rms_m"):
            fig, ax = plt.subplots(figsize=(7, 4))
            ax.bar(range(1, N + 1), [1e6 * (v or 0) for v in m["actuator_error_rms_m"]])
            ax.set_xlabel("actuator")
            ax.set_ylabel("RMS error [um]")
            ax.set_title(title + ": RMS error per actuator (after %g s)" % d.scenario.settle_s)
            ax.grid(True, axis="y", lw=0.3)
            out.append(hp._save(fig, pdir, "rms_per_actuator.png"))

    # robust corrections (Figs. 6, 7)
    if fw.has("uf1", "uf10"):
        fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
        axes[0].plot(t, fw["uf1"][fi], lw=0.8)
        axes[0].set_ylabel("u_f,1 (f1_alpha)")
        axes[1].plot(t, fw["uf10"][fi], lw=0.8)
        axes[1].set_ylabel("u_f,10 (f2_2)")
        if fw.has("ur1"):
            for k in range(1, N + 1):
                axes[2].plot(t, fw["ur%d" % k][fi], lw=0.6, label="u_R,%d" % k)
            axes[2].legend(fontsize=7, ncol=6, loc="upper right")
        axes[2].set_ylabel("u_R = A_f u_f [N]")
        axes[2].set_xlabel("t [s]")
        for ax in axes:
            ax.grid(True, lw=0.3)
        axes[0].set_title(title + ": robust corrections")
        out.append(hp._save(fig, pdir, "robust_corrections.png"))

    # Cartesian path (Figs. 8, 9): whole path and a corner / a quarter of the circle
    if fw.has("x_ref_m", "y_ref_m") and run.any():
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 5))
        xr, yr = fw["x_ref_m"][fi][run], fw["y_ref_m"][fi][run]
        xt, yt = pl["x"][pi][run], pl["y"][pi][run]
        for ax in (a1, a2):
            ax.plot(1e3 * xr, 1e3 * yr, "k--", lw=0.8, label="desired")
            ax.plot(1e3 * xt, 1e3 * yt, lw=0.8, label="true (plant)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, lw=0.3)
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
        # zoom: the corner of largest x and y (square) / the top of the circle (Fig. 9)
        if "circle" in d.scenario.name:
            top = int(np.argmax(yr))
            cx, cy = xr[top], yr[top]
            a2.set_xlim(1e3 * cx - 1.25, 1e3 * cx + 1.25)
            a2.set_ylim(1e3 * cy - 0.4, 1e3 * cy + 0.15)
        else:
            cx, cy = xr.max(), yr.max()
            a2.set_xlim(1e3 * cx - 2.0, 1e3 * cx + 0.5)
            a2.set_ylim(1e3 * cy - 2.0, 1e3 * cy + 0.5)
        a1.legend(fontsize=8)
        a1.set_title(title + ": path")
        a2.set_title("top of the circle (zoom)" if "circle" in d.scenario.name else "corner (zoom)")
        out.append(hp._save(fig, pdir, "cartesian_path.png"))

    # forces
    if fw.has("tau1_cmd"):
        fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
        for k, ax in enumerate(axes.T.flat, start=1):
            ax.plot(t, fw["tau%d_cmd" % k][fi], lw=0.7, label="command")
            ax.plot(t, pl["F%d_actual" % k][pi], lw=0.7, ls="--", label="actual (plant)")
            ax.set_ylabel("F%d [N]" % k)
            ax.grid(True, lw=0.3)
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(title + ": strut forces")
        out.append(hp._save(fig, pdir, "forces.png"))

    if fw.has("compute_ns"):
        out.append(hp._compute_time_plot(pdir, fw, d.budget_us, title))
    return out


def _scenario(name, description, kind, duration, offset):
    return config.Scenario(
        name=name,
        description=description,
        plant="hexapod-plant",
        firmware="hexapod-firmware",
        default_mode="lockstep",
        default_duration_s=duration,
        controllers=CONTROLLERS,
        settle_s=0.5,
        sets=("task.kind=%d" % kind,) + BUS_SETS,
        firmware_columns=None,
        plant_columns=tuple(PLANT_COLUMNS),
        metrics=lambda d, o=offset: _metrics(d, o),
        metrics_text=_text,
        plots=_plots,
    )


SCENARIOS = [
    _scenario("hexapod-circle",
              "seed 003 hexapod, 20 mm circle in the xy plane at z_home (8 Hz at full speed after "
              "a smooth ramp, about 216 N peak strut force), CAN FD 1/16 Mbit/s with timing",
              0, 1.5, False),
    _scenario("hexapod-square",
              "seed 003 hexapod, 28 mm square (rest-to-rest cycloidal edges), CAN FD 1/16 Mbit/s "
              "with timing", 1, 1.5, False),
    _scenario("hexapod-square-offset",
              "the square with the reference offset from the start pose (a large initial error; "
              "overshoot of p-sm against p-sm-prime)", 2, 1.0, True),
]
