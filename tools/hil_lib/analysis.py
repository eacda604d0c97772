"""Reading the logs of a run: CSV tables, the deterministic log hash, bus load, the metrics of a
scenario and the statistics taken from the processes' stats files."""
import csv
import hashlib
import json
import math
import os
import subprocess

import numpy as np

FIRMWARE_COLUMNS = ("cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,q1_ref,q2_ref,qd1_ref,"
                    "qd2_ref,tau1_cmd,tau2_cmd,statusword1,statusword2,compute_ns").split(",")
# arm2-firmware with a contour law (controller.law 1-3): the telemetry of
# firmware/control/contour/include/control/contour/contour_telemetry.hpp in place of the four
# reference columns
FIRMWARE_CONTOUR_COLUMNS = ("cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,xd_m,yd_m,xa_m,ya_m,"
                            "eps_n,eps_t,eps_ind,xi_hat,z2,rho,z1,w,tau_eps_n,tau_eps_t,q1_ref,"
                            "q2_ref,ci_saturated,ci_saturated_cycles,effort_limited,"
                            "jacobian_clamped,tau1_cmd,tau2_cmd,statusword1,statusword2,"
                            "compute_ns").split(",")
PLANT_COLUMNS = ("cycle,t_s,q1,q2,qd1,qd2,tau1_applied,tau2_applied,tau1_actual,tau2_actual,"
                 "x_ee,y_ee,state1,state2").split(",")
PHASE_RUN = 1


class Table:
    """A CSV log as one numpy array per column (all columns are numbers)."""

    def __init__(self, path, expected):
        self.path = path
        self.columns = {}
        self.rows = 0
        self.error = None
        if not os.path.exists(path):
            self.error = "missing"
            return
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                self.error = "empty"
                return
            if expected is not None and list(header) != list(expected):
                self.error = "unexpected header: %s" % ",".join(header)
            data = []
            for row in reader:
                if len(row) != len(header):
                    continue  # a row cut short by a killed writer
                try:
                    data.append([float(x) for x in row])
                except ValueError:
                    continue
        arr = np.array(data, dtype=float).reshape(-1, len(header))
        self.rows = arr.shape[0]
        for i, name in enumerate(header):
            self.columns[name] = arr[:, i]

    def __getitem__(self, name):
        return self.columns[name]

    def has(self, *names):
        return all(n in self.columns for n in names)


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def log_sha256(out_dir, bus_timestamps=True):
    """sha256 over the deterministic content of the logs, in this order:
    plant.csv as written; firmware.csv without its compute_ns column (the one column measured on
    the wall clock); bus.candump.log without its interface column (the bus name, private to each
    run). A missing file contributes nothing.

    bus_timestamps=False leaves out the bus log's time stamps as well, keeping the frames and
    their order: the transport-independent hash (log_sha256_frames) that a lockstep run has on
    any bus, the user-space bus with its virtual clock as much as SocketCAN on the wall clock."""
    h = hashlib.sha256()
    p = os.path.join(out_dir, "plant.csv")
    if os.path.exists(p):
        with open(p, "rb") as f:
            h.update(f.read())
    p = os.path.join(out_dir, "firmware.csv")
    if os.path.exists(p):
        with open(p, "rb") as f:
            lines = f.read().split(b"\n")
        drop = None
        if lines:
            header = lines[0].split(b",")
            if b"compute_ns" in header:
                drop = header.index(b"compute_ns")
        for i, line in enumerate(lines):
            fields = line.split(b",")
            if drop is not None and len(fields) > drop:
                del fields[drop]
            h.update(b",".join(fields))
            if i + 1 < len(lines):
                h.update(b"\n")
    p = os.path.join(out_dir, "bus.candump.log")
    if os.path.exists(p):
        with open(p, "rb") as f:
            for line in f:
                parts = line.split(b" ", 2)
                if len(parts) != 3:
                    h.update(line)
                elif bus_timestamps:
                    h.update(parts[0] + b" " + parts[2])
                else:
                    h.update(parts[2])
    return h.hexdigest()


def bus_load(candecode, log_path, period_s, bitrate, data_bitrate):
    """{load_max, load_mean, worst_window_start_s, ...} from `candecode --load`, or None."""
    if not os.path.exists(log_path):
        return None
    r = subprocess.run([candecode, "--load", repr(period_s), "--bitrate", str(bitrate),
                        "--dbitrate", str(data_bitrate or bitrate), log_path],
                       capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        return {"error": r.stderr.strip()}
    out = {}
    for line in r.stdout.splitlines():
        k, _, v = line.partition(" ")
        try:
            out[k] = float(v) if "." in v or "e" in v else int(v)
        except ValueError:
            out[k] = v
    return out


def percentiles_us(values_ns):
    v = np.asarray(values_ns, dtype=float) / 1000.0
    if v.size == 0:
        return {"p50": None, "p99": None, "p999": None, "max": None}
    return {"p50": _r(np.percentile(v, 50)), "p99": _r(np.percentile(v, 99)),
            "p999": _r(np.percentile(v, 99.9)), "max": _r(v.max())}


def _r(x, digits=6):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return float("%.*g" % (digits, x))


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else None


def arm2_track_metrics(fw, plant, plant_stats, settle_s):
    """Tracking of the reference during RUN, after settle_s from the first RUN cycle.

    Error = true joint position of the plant (plant.csv q1, q2 at cycle k: the state at t_k)
    minus the firmware's reference at the same cycle (firmware.csv q1_ref, q2_ref of cycle k),
    matched on the cycle number. Per joint: RMS and largest absolute error; overall: the RMS and
    the largest value of the joint-space error norm sqrt(e1^2 + e2^2). Torques: RMS of the
    torque the arm got (plant tau*_actual, after the drive's torque response) over the same
    cycles. energy_J_final: the plant's final mechanical energy (its stats)."""
    m = {
        "settle_s": settle_s,
        "evaluated_cycles": 0,
        "run_start_s": None,
        "tracking_error_rms_rad": {"joint1": None, "joint2": None, "overall": None},
        "tracking_error_max_rad": {"joint1": None, "joint2": None, "overall": None},
        "torque_rms_Nm": {"joint1": None, "joint2": None},
        "torque_max_Nm": {"joint1": None, "joint2": None},
        "energy_J_final": (plant_stats or {}).get("energy_J_final"),
    }
    if fw.rows == 0 or plant.rows == 0 or not fw.has("phase", "q1_ref", "q2_ref", "cycle") or \
            not plant.has("cycle", "q1", "q2", "tau1_actual", "tau2_actual"):
        m["note"] = "no RUN data (firmware.csv or plant.csv missing or empty)"
        return m
    run = fw["phase"] == PHASE_RUN
    if not run.any():
        m["note"] = "the firmware never reached RUN"
        return m
    t_run0 = float(fw["t_s"][run][0])
    m["run_start_s"] = _r(t_run0, 9)
    sel = run & (fw["t_s"] >= t_run0 + settle_s - 1e-9)
    cycles = fw["cycle"][sel].astype(np.int64)
    pidx = {int(c): i for i, c in enumerate(plant["cycle"].astype(np.int64))}
    keep = np.array([int(c) in pidx for c in cycles], dtype=bool)
    if not keep.any():
        m["note"] = "no cycle of RUN (after settling) is in both logs"
        return m
    fi = np.nonzero(sel)[0][keep]
    pi = np.array([pidx[int(c)] for c in cycles[keep]], dtype=np.int64)
    e1 = plant["q1"][pi] - fw["q1_ref"][fi]
    e2 = plant["q2"][pi] - fw["q2_ref"][fi]
    en = np.hypot(e1, e2)
    t1 = plant["tau1_actual"][pi]
    t2 = plant["tau2_actual"][pi]
    m["evaluated_cycles"] = int(len(fi))
    m["tracking_error_rms_rad"] = {"joint1": _r(_rms(e1)), "joint2": _r(_rms(e2)),
                                   "overall": _r(_rms(en))}
    m["tracking_error_max_rad"] = {"joint1": _r(np.abs(e1).max()), "joint2": _r(np.abs(e2).max()),
                                   "overall": _r(en.max())}
    m["torque_rms_Nm"] = {"joint1": _r(_rms(t1)), "joint2": _r(_rms(t2))}
    m["torque_max_Nm"] = {"joint1": _r(np.abs(t1).max()), "joint2": _r(np.abs(t2).max())}
    return m
