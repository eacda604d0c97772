#!/usr/bin/env python3
"""Lockstep determinism of the HIL runs (tools/hil), beyond tests/hil's lockstep_determinism
(two quiet repeats, one busy core, seeded noise):

  loaded   every listed scenario of the arm2 image (arm2-track and the contour scenarios when
           their binaries are built): a quiet run and a run with a busy process on each of the
           machine's cores give the same log_sha256 (plant truth, firmware record without the
           wall-clock compute_ns, bus log without the interface name) and log_sha256_frames.
  timing   arm2-track with the user-space bus's timing model off and on (bus.timing=0/1). On the
           default CAN FD bus a cycle's traffic (395 us, 525 us with heartbeats) fits in the 1 ms
           period and in the plant's 0.8 ms command deadline, so the timing model must not change
           the results: plant.csv and firmware.csv (without compute_ns) are identical and so is
           log_sha256_frames (the frames and their order, the firmware's final NMT stop
           included: the bus sends what a node queued before it left); the bus log's time stamps
           differ by design (frame durations at the bit rates), hence log_sha256 differs. On classical CAN
           (bus.fd=0) the traffic (875 us, 1005 us with heartbeats) does not fit in a period: there
           the timing model changes the frame sequence, and the check says so.

  determinism_test.py --bin BUILD_DIR --work DIR CASE   (exit 0 pass, 1 fail)
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FAILS = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        FAILS.append(what)
    return ok


def hil(args, out, timeout=180):
    cmd = [os.path.join(ROOT, "tools", "hil"), "run"] + args + [
        "--no-build", "--bin", A.bin, "--out", out, "--no-plots", "--timeout", "150"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    s = None
    try:
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    except (OSError, ValueError):
        pass
    if not (r.returncode == 0 and s and s.get("status") == "ok"):
        print(" ".join(cmd))
        print(r.stdout[-1500:], r.stderr[-1500:])
    return r, s


def firmware_rows(out):
    """firmware.csv without its wall-clock column compute_ns."""
    with open(os.path.join(out, "firmware.csv")) as f:
        lines = f.read().splitlines()
    head = lines[0].split(",")
    keep = [i for i, c in enumerate(head) if c != "compute_ns"]
    return [",".join(l.split(",")[i] for i in keep) for l in lines]


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def busy(n):
    code = "import time\nt = time.monotonic() + 300\nwhile time.monotonic() < t: pass\n"
    return [subprocess.Popen([sys.executable, "-c", code]) for _ in range(n)]


def scenarios():
    r = subprocess.run([os.path.join(ROOT, "tools", "hil"), "list", "--no-build", "--bin", A.bin],
                       capture_output=True, text=True, timeout=60)
    names = []
    for line in r.stdout.splitlines():
        w = line.split()
        if w and (w[0] == "arm2-track" or w[0] == "arm2-contour-circle"):
            names.append(w[0])
    return sorted(set(names))


def case_loaded():
    cores = os.cpu_count() or 2
    names = scenarios()
    check("arm2-track" in names, "scenarios listed: %s" % ", ".join(names))
    for name in names:
        quiet_out = os.path.join(A.work, name + "-quiet")
        r, a = hil([name, "--duration", "2"], quiet_out)
        if not check(a is not None and a.get("status") == "ok", "%s quiet: ok" % name):
            continue
        procs = busy(cores)
        try:
            r, b = hil([name, "--duration", "2"], os.path.join(A.work, name + "-loaded"))
        finally:
            for p in procs:
                p.kill()
                p.wait()
        if not check(b is not None and b.get("status") == "ok",
                     "%s with %d busy processes: ok" % (name, cores)):
            continue
        check(a["log_sha256"] == b["log_sha256"],
              "%s: log_sha256 equal quiet and loaded (%s)" % (name, a["log_sha256"][:16]))
        check(a.get("log_sha256_frames") == b.get("log_sha256_frames"),
              "%s: log_sha256_frames equal quiet and loaded" % name)
        check(a["cycles"] == b["cycles"] and a["cycles"] > 1900,
              "%s: %s cycles both" % (name, a["cycles"]))


def frames(out):
    """The bus log's frames in order, without time stamps and interface names."""
    with open(os.path.join(out, "bus.candump.log")) as f:
        return [l.split()[2] for l in f if len(l.split()) >= 3]


def case_timing():
    off_out = os.path.join(A.work, "timing-off")
    on_out = os.path.join(A.work, "timing-on")
    _, off = hil(["arm2-track", "--duration", "2", "--set", "bus.timing=0"], off_out)
    _, on = hil(["arm2-track", "--duration", "2", "--set", "bus.timing=1"], on_out)
    if not check(off is not None and off["status"] == "ok", "CAN FD, timing off: ok"):
        return
    if not check(on is not None, "CAN FD, timing on: a summary"):
        return
    check(off["bus"]["timing_model"] in (False, 0) and on["bus"]["timing_model"] in (True, 1),
          "summary says timing model off / on")
    check(on["processes"]["firmware"]["exit_status"] == 0 and on["cycles"] == off["cycles"],
          "CAN FD, timing on: the firmware completes its %s cycles" % on["cycles"])
    check(firmware_rows(off_out) == firmware_rows(on_out),
          "CAN FD: firmware.csv (without compute_ns) identical with timing on and off")
    with open(os.path.join(off_out, "plant.csv")) as f:
        p_off = f.read().splitlines()
    with open(os.path.join(on_out, "plant.csv")) as f:
        p_on = f.read().splitlines()
    check(p_on == p_off,
          "CAN FD: plant.csv (ground truth) identical with timing on and off (%d rows, %d)" %
          (len(p_off) - 1, len(p_on) - 1))
    f_off, f_on = frames(off_out), frames(on_out)
    check(digest(os.path.join(off_out, "bus.candump.log")) !=
          digest(os.path.join(on_out, "bus.candump.log")),
          "CAN FD: the bus logs differ (time stamps follow the frame durations)")
    # The firmware's last frame (the NMT stop after the drives are disabled) may still be queued
    # or in transmission on the virtual clock when the firmware exits: the user-space bus sends it
    # all the same (what send() accepted goes out), so the frames are exactly the quiet run's.
    check(on["status"] == "ok", "CAN FD, timing on: ok (status %s)" % on["status"])
    check(f_on == f_off, "CAN FD: the same %d frames in the same order with timing on and off, the "
          "firmware's last one (%s) included" % (len(f_off), f_off[-1] if f_off else "none"))
    check(off["log_sha256_frames"] == on["log_sha256_frames"],
          "CAN FD: log_sha256_frames identical with timing on and off")

    # classical CAN: the traffic does not fit in the command deadline with timing on
    c_off_out = os.path.join(A.work, "classic-off")
    c_on_out = os.path.join(A.work, "classic-on")
    _, c_off = hil(["arm2-track", "--duration", "2", "--set", "bus.fd=0", "--set",
                    "bus.timing=0"], c_off_out)
    _, c_on = hil(["arm2-track", "--duration", "2", "--set", "bus.fd=0", "--set",
                   "bus.timing=1"], c_on_out)
    if c_off is None or c_on is None:
        check(False, "classical CAN runs produced summaries")
        return
    check(c_off["status"] == "ok", "classical CAN, timing off: ok")
    check(c_on["log_sha256_frames"] != c_off["log_sha256_frames"],
          "classical CAN: the timing model changes the frames (the traffic exceeds the period; "
          "status %s, plant missed command cycles %s)" % (c_on["status"],
                                         c_on.get("plant", {}).get("missed_command_cycles")))


ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--work", required=True)
ap.add_argument("case", choices=["loaded", "timing"])
A = ap.parse_args()
os.makedirs(A.work, exist_ok=True)
{"loaded": case_loaded, "timing": case_timing}[A.case]()
print("%d failed checks" % len(FAILS))
sys.exit(1 if FAILS else 0)
