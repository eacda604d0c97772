#!/usr/bin/python3
"""System tests of the HIL runner: tools/hil with the plant process and the firmware image of a
build tree (--no-build --bin BUILD_DIR), one case per CTest test.

    hil_system_test.py --bin BUILD_DIR --work DIR CASE

The expected values are computed here, independently of the runner's code (the log hash, the
tracking metrics and the bus load are recomputed from the files with code of this script; frame
lengths for the bus load are counted by hand in the comments).
"""
import argparse
import csv
import hashlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HIL = os.path.join(ROOT, "tools", "hil")

FIRMWARE_COLUMNS = ("cycle,t_s,phase,q1_meas,q2_meas,qd1_meas,qd2_meas,q1_ref,q2_ref,qd1_ref,"
                    "qd2_ref,tau1_cmd,tau2_cmd,statusword1,statusword2,compute_ns").split(",")
PLANT_COLUMNS = ("cycle,t_s,q1,q2,qd1,qd2,tau1_applied,tau2_applied,tau1_actual,tau2_actual,"
                 "x_ee,y_ee,state1,state2").split(",")
SUMMARY_KEYS = ["scenario", "controller", "mode", "bus", "period_s", "cycles", "status",
                "cycle_compute_us", "budget_us", "overruns", "rejected_frames",
                "missed_feedback_cycles", "log_sha256", "metrics"]
CIA402_FAULT = 7  # protocol::Cia402State::kFault (8th enumerator)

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

    def hil(self, *args, out=None, command="run", scenario="arm2-track", timeout=200):
        cmd = [HIL, command] + ([scenario] if command == "run" else []) + \
            ["--no-build", "--bin", self.bin] + (["--out", out] if out else []) + list(args)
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
    return rows[0], [[float(x) for x in r] for r in rows[1:] if len(r) == len(rows[0])]


def candump(path):
    """[(t_s, id, is_fd, data bytes)] from a candump -L log."""
    out = []
    pat = re.compile(r"^\((\d+)\.(\d{6})\) \S+ ([0-9A-F]{3}|[0-9A-F]{8})(#R|##[0-9A-F]|#)"
                     r"([0-9A-F]*)$")
    with open(path) as f:
        for line in f:
            m = pat.match(line.strip())
            if not m:
                raise AssertionError("bad candump line: %r" % line)
            t = int(m[1]) + int(m[2]) * 1e-6
            out.append((t, int(m[3], 16), m[4].startswith("##"), bytes.fromhex(m[5])))
    return out


def own_log_sha256(out):
    """The contract's definition, written again: plant.csv + firmware.csv without the compute_ns
    column + bus.candump.log without the interface column."""
    h = hashlib.sha256()
    with open(os.path.join(out, "plant.csv"), "rb") as f:
        h.update(f.read())
    with open(os.path.join(out, "firmware.csv"), "rb") as f:
        lines = f.read().split(b"\n")
    col = lines[0].split(b",").index(b"compute_ns")
    h.update(b"\n".join(b",".join(c for i, c in enumerate(l.split(b",")) if i != col)
                        if l else l for l in lines))
    with open(os.path.join(out, "bus.candump.log"), "rb") as f:
        for line in f:
            ts, _iface, rest = line.split(b" ", 2)
            h.update(ts + b" " + rest)
    return h.hexdigest()


def finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


# ---------------------------------------------------------------------------------------------

def case_candecode_load(ctx):
    """candecode --load against frame lengths counted by hand (ISO 11898-1 worst case, 3-bit
    interframe space included, as protocol/can_timing.hpp documents):
      classical, 11-bit id, n bytes: 47 + 8n bits + floor((34 + 8n - 1) / 4) stuff bits
        0 bytes: 47 + 8 = 55;  1 byte (SYNC, heartbeat): 55 + 10 = 65;  2 bytes (NMT): 63 + 12
        = 75;  8 bytes: 111 + 24 = 135 bits
      classical, 29-bit id, 8 bytes: 67 + 64 + floor((54 + 64 - 1) / 4) = 131 + 29 = 160 bits
      CAN FD, 11-bit id, 8 bytes, BRS: nominal 17 + 12 = 29 bits + floor(16 / 4) = 4 stuff bits
        = 33; data phase 5 + 64 + 4 + 17 (CRC-17) + ceil(21 / 4) = 6 + 1 = 97 bits + the other
        floor((17 + 5 + 64 - 1) / 4) - 4 = 17 stuff bits = 114 bits
    At 1 Mbit/s (FD data 5 Mbit/s), period 1 ms:
      boot window (the NMT frame logged at the first SYNC's time, before it): 75 us -> 0.075
      window 1 (SYNC at 0): SYNC 65 us + classical 8 B 135 us + FD 33 + 114 / 5 = 55.8 us
                            = 255.8 us -> 0.2558
      window 2 (SYNC at 1 ms; the heartbeat logged at the same time just before it belongs to
                it): 65 + SYNC 65 + 2 x 135 + 29-bit 160 = 560 us -> 0.56
      window 3 (no SYNC; frame at 3.5 ms, window from 3 ms): 0-byte frame 55 us -> 0.055
      load_max 0.56 (window at 0.001 s), mean (75 + 255.8 + 560 + 55) / 4 / 1000 = 0.23645
    At 500 kbit/s (data 2 Mbit/s) every nominal bit takes 2 us, data bits 0.5 us:
      window 2: 2 x 560 = 1120 us -> 1.12 (window 1: 130 + 270 + 66 + 57 = 523 us)"""
    os.makedirs(ctx.work, exist_ok=True)
    log = os.path.join(ctx.work, "load.candump.log")
    with open(log, "w") as f:
        f.write("(0.000000) t 000#0100\n"
                "(0.000000) t 080#01\n"
                "(0.000100) t 181#0102030405060708\n"
                "(0.000300) t 201##11122334455667788\n"
                "(0.001000) t 701#05\n"
                "(0.001000) t 080#02\n"
                "(0.001200) t 182#0102030405060708\n"
                "(0.001400) t 282#0102030405060708\n"
                "(0.001600) t 12345678#0102030405060708\n"
                "(0.003500) t 701#\n")
    cd = os.path.join(ctx.bin, "tools", "candecode", "candecode")

    def load(*extra):
        r = subprocess.run([cd, "--load", "0.001"] + list(extra) + [log], capture_output=True,
                           text=True, timeout=30)
        check(r.returncode == 0, "candecode --load %s exits 0 (%s)" % (" ".join(extra),
                                                                       r.stderr.strip()))
        return {l.split()[0]: l.split()[1] for l in r.stdout.splitlines() if l.strip()}

    v = load()
    check(abs(float(v.get("load_max", "nan")) - 0.56) < 1e-9, "load_max 0.56: %s" %
          v.get("load_max"))
    check(abs(float(v.get("load_mean", "nan")) - 0.23645) < 1e-9,
          "load_mean 0.23645: %s" % v.get("load_mean"))
    check(abs(float(v.get("worst_window_start_s", "nan")) - 0.001) < 1e-9,
          "worst window at 0.001 s: %s" % v.get("worst_window_start_s"))
    check(v.get("windows") == "4" and v.get("frames") == "10", "4 windows, 10 frames: %s %s" % (
        v.get("windows"), v.get("frames")))
    v = load("--bitrate", "500000", "--dbitrate", "2000000")
    check(abs(float(v.get("load_max", "nan")) - 1.12) < 1e-9, "load_max 1.12 at 500 kbit/s: %s" %
          v.get("load_max"))
    r = subprocess.run([cd, "--load", "0", log], capture_output=True, text=True, timeout=30)
    check(r.returncode == 2, "candecode --load 0 is refused (exit %d)" % r.returncode)


def _common_checks(out, s, r):
    check(s is not None, "summary.json written")
    if s is None:
        return False
    for k in SUMMARY_KEYS:
        check(k in s, "summary.json has %s" % k)
    for k in ("p50", "p99", "p999", "max"):
        check(k in s.get("cycle_compute_us", {}), "cycle_compute_us has %s" % k)
    for k in ("bitrate", "data_bitrate", "load_max"):
        check(k in s.get("bus", {}), "bus has %s" % k)
    return True


def case_run_arm2_track(ctx):
    out = ctx.out("run")
    r, s = ctx.hil(out=out)
    print(r.stdout[-3000:])
    print(r.stderr[-3000:])
    check(r.returncode == 0, "tools/hil run arm2-track exits 0")
    if not _common_checks(out, s, r):
        return
    check(s["status"] == "ok", "status ok: %s" % s["status"])
    for f in ("summary.json", "summary.txt", "firmware.csv", "plant.csv", "bus.candump.log",
              "firmware.log", "plant.log"):
        check(os.path.isfile(os.path.join(out, f)), "%s written" % f)
    for f in ("joint_positions", "tracking_error", "joint_torques", "compute_time"):
        p = os.path.join(out, "plots", f + ".png")
        ok = os.path.isfile(p) and os.path.getsize(p) > 5000
        if ok:
            with open(p, "rb") as fh:
                ok = fh.read(8) == b"\x89PNG\r\n\x1a\n"
        check(ok, "plots/%s.png is a PNG" % f)
    with open(os.path.join(out, "summary.txt")) as f:
        text = f.read()
    check(text in r.stdout, "summary.txt is printed")
    check(s["scenario"] == "arm2-track" and s["controller"] == "pd-gravity" and
          s["mode"] == "lockstep", "scenario, controller, default mode lockstep")
    check(s["period_s"] == 0.001, "period 1 ms")
    check(s["rejected_frames"] == 0 and s["missed_feedback_cycles"] == 0,
          "no rejected frames, no missed feedback")
    check(re.fullmatch(r"[0-9a-f]{64}", s["log_sha256"] or "") is not None, "log_sha256 is hex")
    check(s["log_sha256"] == own_log_sha256(out), "log_sha256 = sha256(plant.csv + firmware.csv "
          "without compute_ns + bus log without interface)")
    c = s["cycle_compute_us"]
    check(all(finite(c[k]) for k in c) and c["p50"] <= c["p99"] <= c["p999"] <= c["max"],
          "compute percentiles finite and ordered: %s" % c)
    # lockstep: the budget's measure is the thread's CPU time, the wall clock beside it
    check(s.get("cycle_compute_basis") == "thread CPU time", "lockstep compute on CPU time")
    check(s.get("cycle_compute_cpu_us") == c, "cycle_compute_us is the CPU-time measure")
    cw = s.get("cycle_compute_wall_us") or {}
    check(all(finite(cw.get(k)) for k in ("p50", "p99", "p999", "max", "mean")) and
          cw["p50"] <= cw["p99"] <= cw["p999"] <= cw["max"], "wall-clock compute beside it: %s"
          % cw)
    # speed: simulated over cycling wall time, and where a cycle's wall time went
    rf, bound, w = s.get("realtime_factor"), s.get("realtime_factor_bound"), s.get("cycle_wall_us")
    check(finite(rf) and rf > 0 and finite(bound) and bound >= rf,
          "realtime_factor %s, at most its bound %s" % (rf, bound))
    if isinstance(w, dict) and finite(rf):
        parts = sum(w[k] for k in ("plant_integrate", "plant_sample", "plant_bus",
                                   "waiting_for_firmware"))
        check(finite(w["total"]) and 0.9 * w["total"] <= parts <= w["total"] * 1.001 + 0.05,
              "the phases add up to the cycle's wall time: %.2f of %.2f us" % (parts, w["total"]))
        check(abs(rf * w["total"] - 1e3) <= 0.02 * 1e3, "realtime_factor = period / wall per cycle"
              " (%.3g x %.3g us)" % (rf, w["total"]))
        check(finite(w.get("firmware_compute")) and finite(w.get("logger_cpu")),
              "firmware compute and logger CPU per cycle reported: %s" % w)
    for name, proc in s["processes"].items():
        check(finite(proc.get("cpu_s")) and proc["cpu_s"] >= 0, "%s cpu_s reported" % name)

    fh, fw = read_csv(os.path.join(out, "firmware.csv"))
    ph, pl = read_csv(os.path.join(out, "plant.csv"))
    check(fh == FIRMWARE_COLUMNS, "firmware.csv columns")
    check(ph == PLANT_COLUMNS, "plant.csv columns")
    fi = {n: i for i, n in enumerate(fh)}
    pi = {n: i for i, n in enumerate(ph)}
    run = [row for row in fw if row[fi["phase"]] == 1]
    check(len(run) == 5000, "5000 RUN cycles (5 s at 1 kHz): %d" % len(run))
    check(s.get("run_cycles") == 5000, "summary run_cycles 5000")
    # cycles are consecutive and t_s = cycle * T in both logs
    check(all(abs(row[fi["t_s"]] - row[fi["cycle"]] * 1e-3) < 1e-9 for row in fw),
          "firmware t_s = cycle * 1 ms")
    check(all(abs(row[pi["t_s"]] - row[pi["cycle"]] * 1e-3) < 1e-9 for row in pl),
          "plant t_s = cycle * 1 ms")

    # the two logs speak of the same instants: the firmware's measured position of cycle k is the
    # plant's true position of cycle k to within one encoder count (2 pi / 2^20 rad by default;
    # a shift by one cycle would show the motion of one period, about 1e-3 rad here)
    by_cycle = {int(row[pi["cycle"]]): row for row in pl}
    count = 2 * math.pi / 2 ** 20
    worst = max((abs(row[fi["q%d_meas" % j]] - by_cycle[int(row[fi["cycle"]])][pi["q%d" % j]])
                 for row in fw if int(row[fi["cycle"]]) in by_cycle for j in (1, 2)), default=None)
    check(worst is not None and worst <= count, "measured = true position within one encoder "
          "count at the same cycle: worst %.3g rad" % (worst or float("nan")))

    # the tracking metrics again, from the two CSVs
    t0 = run[0][fi["t_s"]] if run else 0.0
    e1, e2, en, t1 = [], [], [], []
    for row in run:
        if row[fi["t_s"]] < t0 + 0.5 - 1e-9:
            continue
        p = by_cycle.get(int(row[fi["cycle"]]))
        if p is None:
            continue
        a = p[pi["q1"]] - row[fi["q1_ref"]]
        b = p[pi["q2"]] - row[fi["q2_ref"]]
        e1.append(a)
        e2.append(b)
        en.append(math.hypot(a, b))
        t1.append(p[pi["tau1_actual"]])
    m = s["metrics"]
    check(len(e1) == 4500, "4500 cycles after 0.5 s of settling are in both logs: %d" % len(e1))
    if e1:
        rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))  # noqa: E731
        for key, mine in (("joint1", rms(e1)), ("joint2", rms(e2)), ("overall", rms(en))):
            got = m["tracking_error_rms_rad"][key]
            check(finite(got) and abs(got - mine) <= 1e-5 * mine + 1e-12,
                  "tracking_error_rms_rad.%s %s = %.6g" % (key, got, mine))
        got = m["tracking_error_max_rad"]["overall"]
        check(finite(got) and abs(got - max(en)) <= 1e-5 * max(en), "tracking_error_max_rad")
        got = m["torque_rms_Nm"]["joint1"]
        check(finite(got) and abs(got - rms(t1)) <= 1e-5 * rms(t1), "torque_rms_Nm.joint1")
        # a PD + gravity compensation law tracks a slow reference to well below 0.1 rad
        check(0 < rms(en) < 0.1, "tracking error rms %.3g rad is small but not zero" % rms(en))
    check(finite(m.get("energy_J_final")), "final energy reported")

    # the bus: one SYNC per plant cycle, and the load of a cycle
    frames = candump(os.path.join(out, "bus.candump.log"))
    syncs = [f for f in frames if f[1] == 0x080 and not f[2]]
    check(abs(len(syncs) - len(pl)) <= 2, "one SYNC per plant cycle: %d SYNC, %d rows" % (
        len(syncs), len(pl)))
    # load of one cycle in the middle of RUN, counted here for classical frames (11-bit id, n
    # bytes: 47 + 8n + floor((33 + 8n) / 4) bits at 1 Mbit/s); load_max is at least that
    lm = s["bus"]["load_max"]
    mid = [t for t, *_ in syncs][len(syncs) // 2: len(syncs) // 2 + 2]
    cyc = [f for f in frames if len(mid) == 2 and mid[0] <= f[0] < mid[1]]
    if cyc and not any(f[2] or f[1] > 0x7FF for f in cyc):
        us = sum(47 + 8 * len(f[3]) + (33 + 8 * len(f[3])) // 4 for f in cyc)
        check(finite(lm) and us / 1000.0 <= lm < 1.5, "bus load_max %s >= the load of a RUN "
              "cycle (%d frames, %d us of 1000)" % (lm, len(cyc), us))
    else:
        check(finite(lm) and 0 < lm < 1.5, "bus load_max %s" % lm)


def case_refuse_before_start(ctx):
    def refused(args, names, what):
        out = ctx.out("refused")
        r, _ = ctx.hil(*args, out=out)
        print("  " + r.stderr.strip().replace("\n", "\n  "))
        check(r.returncode == 2, "%s: exit 2 (got %d)" % (what, r.returncode))
        check(all(n in r.stderr for n in names), "%s: the message names %s" % (what, names))
        check(not os.path.exists(out), "%s: nothing started (no run folder)" % what)

    refused(["--set", "no.such.key=1"], ["no.such.key"], "unknown key")
    refused(["--set", "plant.no_such_key=1"], ["plant.no_such_key"], "unknown plant key")
    refused(["--set", "controller.no_such_gain=1"], ["controller.no_such_gain"],
            "unknown firmware key")
    refused(["--set", "bus.no_such_option=1"], ["bus.no_such_option"], "unknown bus key")
    refused(["--set", "bus.bitrate=2000000"], ["bus.bitrate"], "bus bit rate out of range")
    refused(["--set", "plant.m1"], ["plant.m1"], "no value")
    refused(["--mode", "fast"], ["fast"], "unknown mode")
    refused(["--controller", "none"], ["none"], "unknown controller")
    refused(["--bus", "tcp:x"], ["tcp"], "unknown bus scheme")
    refused(["--set", "runtime.mode=0"], ["runtime.mode", "--mode"], "key owned by the runner")
    out = ctx.out("refused")
    r, _ = ctx.hil(out=out, scenario="no-such-scenario")
    check(r.returncode == 2 and "no-such-scenario" in r.stderr and not os.path.exists(out),
          "unknown scenario refused")

    # out of range values, with ranges taken from the processes' own tables
    r, _ = ctx.hil(command="list")
    check(r.returncode == 0, "tools/hil list exits 0")
    listed = r.stdout
    tables = {}
    for target, rel in (("plant", "plant_sim/arm2_plant/arm2-plant"),
                        ("firmware", "firmware/apps/arm2/arm2-firmware")):
        t = subprocess.run([os.path.join(ctx.bin, rel), "--list-params"], capture_output=True,
                           text=True, timeout=30)
        rows = re.findall(r"^\s+(\S+)\s+default\s+(\S+)\s+(\S+)\s+range \[([^,]+), ([^\]]+)\]",
                          t.stdout, re.M)
        tables[target] = rows
        check(len(rows) > 3, "%s --list-params lists its keys" % target)
        missing = [k for k, *_ in rows if k not in listed]
        check(not missing, "tools/hil list shows every %s key (missing: %s)" % (target, missing))
    for k in ("bus.fd", "bus.timing", "bus.bitrate", "bus.dbitrate"):
        check(k in listed, "tools/hil list shows %s" % k)
    for group in ("plant.", "drive.", "controller.", "task."):
        rows = [row for t in tables.values() for row in t if row[0].startswith(group)]
        check(bool(rows), "some %s* key exists" % group)
        if rows:
            key, _d, _u, _lo, hi = rows[0]
            bad = float(hi) * 10 + 1
            refused(["--set", "%s=%.10g" % (key, bad)], [key], "%s above its range" % key)


def case_lockstep_determinism(ctx):
    def one(name, *args):
        out = ctx.out(name)
        r, s = ctx.hil(*args, out=out)
        ok = check(r.returncode == 0 and s is not None and s["status"] == "ok",
                   "run %s: status ok (%s)" % (name, s and s["status"]))
        if not ok:
            print(r.stdout[-2000:] + r.stderr[-2000:])
        return out, (s or {}).get("log_sha256")

    a_out, a = one("a")
    b_out, b = one("b")
    # the other core kept busy by a bounded busy loop during the third run
    busy = subprocess.Popen([sys.executable, "-c",
                             "import time\nt = time.monotonic() + 120\n"
                             "while time.monotonic() < t: pass\n"])
    try:
        c_out, c = one("c-busy")
    finally:
        busy.kill()
        busy.wait()
    check(a is not None and a == b, "two runs give the same log_sha256: %s %s" % (a, b))
    check(a is not None and a == c, "a run with the other core busy too: %s" % c)
    for f in ("plant.csv", "bus.candump.log"):
        for other in (b_out, c_out):
            pa, po = os.path.join(a_out, f), os.path.join(other, f)
            if f == "bus.candump.log":
                la = [l.split(" ", 2)[0::2] for l in open(pa)]
                lo = [l.split(" ", 2)[0::2] for l in open(po)]
            else:
                la, lo = open(pa).readlines(), open(po).readlines()
            diff = next((i + 1 for i, (x, y) in enumerate(zip(la, lo)) if x != y), None)
            check(len(la) == len(lo) and diff is None, "%s identical in %s (%d and %d lines, "
                  "first difference at line %s)" % (f, os.path.basename(other), len(la), len(lo),
                                                    diff))
    # seeded noise: the same seed gives the same logs, another seed other logs
    d_out, d = one("d-noise", "--seed", "7", "--set", "drive.position_noise_rad=1e-5")
    e_out, e = one("e-noise", "--seed", "7", "--set", "drive.position_noise_rad=1e-5")
    f_out, f = one("f-noise", "--seed", "8", "--set", "drive.position_noise_rad=1e-5")
    check(d is not None and d == e, "seed 7 twice: same log_sha256")
    check(d is not None and d != f and d != a, "seed 8 and no noise: other log_sha256")


def case_realtime_run(ctx):
    out = ctx.out("rt")
    # Timeouts of 500 cycles instead of the default 10 (firmware: missing feedback; plant: drive
    # watchdog, also its SYNC supervision): the shared test machine is a loaded 2-core VM whose
    # scheduler was seen to stall even a SCHED_FIFO process for 10 to 100 ms, which the default
    # settings rightly turn into a fault. This test is about the real-time loop running for 5 s
    # and reporting its figures.
    r, s = ctx.hil("--mode", "realtime", "--duration", "5", "--set",
                   "runtime.feedback_timeout_cycles=500", "--set", "drive.watchdog_cycles=500",
                   out=out)
    print(r.stdout[-3000:])
    print(r.stderr[-2000:])
    if not _common_checks(out, s, r):
        return
    check(r.returncode == 0 and s["status"] == "ok", "real-time run: status ok (%s)" % s["status"])
    check(s["mode"] == "realtime", "mode realtime")
    check(s.get("run_cycles") == 5000, "5000 RUN cycles at 1 kHz")
    _, fw = read_csv(os.path.join(out, "firmware.csv"))
    check(sum(1 for row in fw if row[2] == 1) == 5000, "firmware.csv: 5000 RUN rows")
    c = s["cycle_compute_us"]
    check(all(finite(c.get(k)) for k in ("p50", "p99", "p999", "max")) and
          0 <= c["p50"] <= c["p99"] <= c["p999"] <= c["max"],
          "compute percentiles present, finite, ordered: %s" % c)
    j = s.get("wakeup_jitter_us")
    check(isinstance(j, dict) and all(finite(j.get(k)) for k in ("p50", "p99", "max")) and
          j["p50"] <= j["p99"] <= j["max"], "wake-up jitter present, finite, ordered: %s" % j)
    check(isinstance(s.get("realtime_priority"), str), "real-time priority outcome reported: %s"
          % s.get("realtime_priority"))
    with open(os.path.join(out, "summary.txt")) as f:
        check("jitter" in f.read(), "summary.txt shows the wake-up jitter")
    check(s.get("cycle_compute_basis") == "wall clock", "real time: the budget on the wall clock")
    check(s.get("cycle_compute_wall_us") == c, "cycle_compute_us is the wall-clock measure")
    check(s.get("realtime_factor") is None, "no lockstep speed figures in real time")


def _decoded_commands(ctx, out):
    """[(t_s, node, controlword, effort)] of the command frames, decoded by candecode."""
    cd = os.path.join(ctx.bin, "tools", "candecode", "candecode")
    r = subprocess.run([cd, os.path.join(out, "bus.candump.log")], capture_output=True,
                       text=True, timeout=60)
    cmds = []
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) < 3:
            continue
        t = float(parts[0])
        if parts[2] == "Command":
            node = int(re.search(r"node (\d+)", line)[1])
            cw = int(re.search(r"Controlword=0x([0-9A-F]+)", line)[1], 16)
            eff = float(re.search(r"EffortTarget=(\S+)", line)[1])
            cmds.append((t, node, cw, eff))
        elif parts[2] == "PackedCommand":
            for n, cw, eff in re.findall(r"Axis(\d)_Controlword=0x([0-9A-F]+).*?"
                                         r"Axis\1_EffortTarget=(\S+)", line):
                cmds.append((t, int(n), int(cw, 16), float(eff)))
    return cmds


def case_kill_plant(ctx):
    """Real time (the firmware counts cycles on its own clock): SIGKILL the plant in RUN; the
    firmware must see the feedback missing and command zero torque with the drives disabled within
    runtime.feedback_timeout_cycles cycles, and say so."""
    # 100 cycles rather than the default 10 (and 500 for the plant's watchdog): the shared test
    # machine is a loaded 2-core VM whose scheduler was seen to stall a process for 10 to 100 ms,
    # which with 10 cycles would already be (rightly) a fault before the kill
    n = 100
    out = ctx.out("kill-plant")
    r, s = ctx.hil("--mode", "realtime", "--duration", "4", "--kill", "plant", "--kill-at", "1.0",
                   "--set", "runtime.feedback_timeout_cycles=%d" % n,
                   "--set", "drive.watchdog_cycles=500", out=out)
    print(r.stdout[-3000:])
    print(r.stderr[-2000:])
    check(r.returncode == 1, "exit status 1 (a fault)")
    if s is None:
        check(False, "summary.json written")
        return
    check(s["status"].startswith("fault:"), "status is a fault: %s" % s["status"])
    check((s.get("fault_injection") or {}).get("process") == "plant", "the plant was killed")
    fws = s.get("firmware_status") or ""
    check("feedback" in fws.lower(), "the firmware's stats name the missing feedback: %s" % fws)
    with open(os.path.join(out, "firmware.log"), errors="replace") as f:
        log = f.read()
    check("feedback" in log.lower(), "the firmware's log names the missing feedback")
    frames = candump(os.path.join(out, "bus.candump.log"))
    fb_ids = {0x180 + k for k in (1, 2)} | {0x280 + k for k in (1, 2)} | {0x380 + k for k in (1, 2)}
    fb = [f for f in frames if f[1] in fb_ids]
    check(bool(fb), "feedback frames before the kill")
    if not fb:
        return
    t_last_fb = fb[-1][0]
    syncs = [f[0] for f in frames if f[1] == 0x080 and not f[2]]
    cmds = _decoded_commands(ctx, out)
    # the first SYNC interval after the last feedback in which every drive is commanded zero
    # torque with "enable operation" (controlword bit 3) off
    after = [t for t in syncs if t > t_last_fb] + [float("inf")]
    k_safe = None
    for k in range(len(after) - 1):
        inside = [c for c in cmds if after[k] <= c[0] < after[k + 1]]
        if {c[1] for c in inside} >= {1, 2} and \
                all(c[3] == 0.0 and (c[2] & 0x08) == 0 for c in inside):
            k_safe = k + 1
            break
    check(k_safe is not None, "after the last feedback the firmware commands zero torque with "
          "the drives disabled")
    if k_safe is not None:
        check(k_safe <= n + 2, "safe within the configured %d cycles: in the %d. SYNC period "
              "after the last feedback" % (n, k_safe))
    fw_missed = s.get("missed_feedback_cycles")
    check(finite(fw_missed) and fw_missed >= n, "missed_feedback_cycles %s >= %d" % (fw_missed, n))


def case_kill_firmware(ctx):
    """Lockstep: SIGKILL the firmware in RUN; the plant's watchdog must fault both drives (EMCY,
    torque off) after drive.watchdog_cycles cycles without a command, and say so. A short
    lockstep guard keeps the missed cycles short in wall time."""
    n = 10
    out = ctx.out("kill-firmware")
    r, s = ctx.hil("--duration", "4", "--kill", "firmware", "--kill-at", "1.5",
                   "--set", "drive.watchdog_cycles=%d" % n, "--set", "plant.lockstep_guard_s=0.02",
                   out=out)
    print(r.stdout[-3000:])
    print(r.stderr[-2000:])
    check(r.returncode == 1, "exit status 1 (a fault)")
    if s is None:
        check(False, "summary.json written")
        return
    check(s["status"].startswith("fault:"), "status is a fault: %s" % s["status"])
    check((s.get("fault_injection") or {}).get("process") == "firmware", "the firmware was killed")
    p = s.get("plant") or {}
    check(finite(p.get("watchdog_faults")) and p["watchdog_faults"] >= 1,
          "plant stats: watchdog faults %s" % p.get("watchdog_faults"))
    check(finite(p.get("emcy_sent")) and p["emcy_sent"] >= 2, "plant stats: EMCY sent %s" %
          p.get("emcy_sent"))
    with open(os.path.join(out, "plant.log"), errors="replace") as f:
        check("watchdog" in f.read().lower(), "the plant's log names the watchdog")
    frames = candump(os.path.join(out, "bus.candump.log"))
    cmd_ids = {0x200 + k for k in (1, 2)} | {0x120}
    cmds = [f for f in frames if f[1] in cmd_ids]
    emcy = [f for f in frames if f[1] in (0x081, 0x082)]
    check(bool(cmds) and {f[1] for f in emcy} == {0x081, 0x082}, "EMCY from both drives")
    if cmds and emcy:
        t_last_cmd = cmds[-1][0]
        k = (emcy[0][0] - t_last_cmd) / 1e-3
        check(1 <= k <= n + 2 and emcy[0][0] > t_last_cmd, "EMCY within the configured %d cycles "
              "(virtual time): %.1f cycles after the last command" % (n, k))
    ph, pl = read_csv(os.path.join(out, "plant.csv"))
    pi = {c: i for i, c in enumerate(ph)}
    if pl:
        last = pl[-1]
        check(last[pi["state1"]] == CIA402_FAULT and last[pi["state2"]] == CIA402_FAULT,
              "both drives end in Fault")
        check(last[pi["tau1_applied"]] == 0 and last[pi["tau2_applied"]] == 0,
              "torque off at the end")


CASES = {n[len("case_"):]: f for n, f in globals().items() if n.startswith("case_")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    CASES[a.case](Ctx(os.path.abspath(a.bin), os.path.abspath(a.work)))
    if failures:
        print("\n%d check(s) failed:\n  %s" % (len(failures), "\n  ".join(failures)))
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
