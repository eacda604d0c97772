#!/usr/bin/python3
"""HIL over real SocketCAN: lockstep scenarios of tools/hil over socketcan:vcan0 inside Debian's
kernel under qemu (tools/vcan-vm), against the same scenarios over the user-space bus on the host.

    hil_vcan_test.py --bin BUILD_DIR --work DIR --canlog-static FILE [--vm-cache DIR]
                     --scenario NAME:PLANT:FIRMWARE:PLANT_VM:FIRMWARE_VM[:OPTIONS] ...

OPTIONS: further `tools/hil run` options of that scenario, e.g. "--duration 2" (a run under
emulation takes about 3 to 15 ms of wall time per control cycle, depending on the host's load).

Per scenario:
 1. host run: `tools/hil run NAME OPTIONS --no-build --bin STANDIN --out ...` over the default
    private user-space bus; STANDIN is a tree of small wrappers around the binaries of BUILD_DIR that
    write down every command line the runner starts (by pid, which the runner's summary.json
    "processes" field names) and then exec the real binary;
 2. the runner's command lines for `--bus socketcan:vcan0`: the same command with the wrappers
    standing in for the processes (their --list-params / --check-params still answered by the
    real binaries), so nothing of cli.py is reproduced here; they must equal those of the host
    run but for the --bus value and the run folder;
 3. one VM boot runs every scenario with exactly those command lines (in /usr/bin static twins of
    the same targets, or the binaries themselves for those that do not link statically; the run
    folder /tmp/runs/NAME), can-utils' candump -L capturing vcan0, and brings the run folders
    back over a 9p share (tools/vcan-vm/hil-guest.sh).
Checks: every process of the guest run exited 0 and both stats files say ok; the command lines
run in the guest are the runner's; the scenario's metrics (its module in tools/hil_lib) of the
guest run equal the host run's but for the wall times the processes measured (NAME_us...);
log_sha256_frames of the guest run (tools/hil_lib/analysis.py
log_sha256 with bus_timestamps=False) equals the host run's; candump's capture holds the same
frames in the same order as the run's own bus log, without drops; decoded with
firmware/protocol/drive_protocol.dbc (parsed here, independently of the project's code) the
command frames carry the effort commands the firmware logged in its RUN cycles and the feedback
frames the statuswords, positions and velocities it logged, within the fixed-point resolution.
Frames with identifiers the DBC does not have (lwr-cutting's F/T sensor frame 0x3A0) are not
decoded: they are counted and printed, and checked only as raw frames (candump against the bus
log, and through log_sha256_frames).

Processes that cannot be linked statically (HIL_VCAN_DYNAMIC_TARGETS in CMakeLists.txt, e.g.
lwr-plant with the shared Orocos KDL) go into the guest as their normal binaries, with the
libraries and the dynamic loader ldd lists at the host's paths (run-vcan-vm.sh --copy).

Exit status 0 passed, 1 failed, 77 skipped (qemu or the kernel package cannot be installed: the
reason is printed), 2 usage.
"""
import argparse
import csv
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from hil_lib import analysis, config, scenarios  # noqa: E402  (read and import only)

HIL = os.path.join(ROOT, "tools", "hil")
VM = os.path.join(ROOT, "tools", "vcan-vm", "run-vcan-vm.sh")
GUEST_SCRIPT = os.path.join(ROOT, "tools", "vcan-vm", "hil-guest.sh")
DBC = os.path.join(ROOT, "firmware", "protocol", "drive_protocol.dbc")
GUEST_BUS = "socketcan:vcan0"
GUEST_RUNS = "/tmp/runs"
CANDUMP = "/usr/bin/candump"
PROCESSES = ("canlog", "plant", "firmware")

failures = []


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what), flush=True)
    if not cond:
        failures.append(what)
    return cond


def skip(why):
    print("SKIP: %s" % why, flush=True)
    sys.exit(77)


# ---- stand-in binaries ------------------------------------------------------------------------

WRAPPER = r"""#!/bin/bash
# written by hil_vcan_test.py: note the command line (by pid), then run the real binary, or
# with HIL_VCAN_STANDIN=1 stand in for it (parameter queries still go to the real binary)
printf '%%s\0' "$0" "$@" >"$HIL_VCAN_RECORD/%(target)s.$$"
case "${1:-}" in
  --list-params | --check-params) exec %(real)s "$@" ;;
esac
[ "${HIL_VCAN_STANDIN:-0}" = 1 ] || exec %(real)s "$@"
# the runner starts the firmware once the plant has printed progress and is still alive
[ "%(role)s" = firmware ] && : >"$HIL_VCAN_RECORD/.firmware-started"
while [ $# -gt 0 ]; do
  case "$1" in
    --ready-file) : >"$2"; shift ;;
    --duration) [ "%(role)s" = plant ] && echo "progress 0 $2" ;;
  esac
  shift
done
if [ "%(role)s" = plant ]; then
  for _ in $(seq 500); do
    [ -e "$HIL_VCAN_RECORD/.firmware-started" ] && break
    sleep 0.02
  done
fi
exit 0
"""


def make_standin(bin_dir, standin, targets):
    """A tree like bin_dir with a wrapper at the runner's path of every target."""
    shutil.rmtree(standin, ignore_errors=True)
    for target, role in targets:
        real = config.find_binary(bin_dir, target)
        if real is None:
            raise SystemExit("hil_vcan: %s not found in %s (build target hil_vcan_binaries)" %
                             (target, bin_dir))
        path = os.path.join(standin, config.TARGETS[target])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(WRAPPER % {"target": target, "real": shlex.quote(real), "role": role})
        os.chmod(path, 0o755)


def recorded(record_dir):
    """pid -> (target, argv) of every command line the wrappers saw."""
    out = {}
    for name in os.listdir(record_dir):
        if name.startswith("."):
            continue
        target, _, pid = name.rpartition(".")
        with open(os.path.join(record_dir, name), "rb") as f:
            argv = [a.decode() for a in f.read().split(b"\0")[:-1]]
        out[int(pid)] = (target, argv)
    return out


def run_hil(scenario, standin, out, record_dir, extra=(), standin_mode=False, timeout=180):
    shutil.rmtree(out, ignore_errors=True)
    shutil.rmtree(record_dir, ignore_errors=True)
    os.makedirs(record_dir)
    env = dict(os.environ, HIL_VCAN_RECORD=record_dir,
               HIL_VCAN_STANDIN="1" if standin_mode else "0")
    cmd = [HIL, "run", scenario, "--no-build", "--bin", standin, "--out", out, "--no-plots"] + \
        list(extra)
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.monotonic()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    wall = time.monotonic() - t0
    summary = analysis.read_json(os.path.join(out, "summary.json"))
    argv = {}
    rec = recorded(record_dir)
    for proc in PROCESSES:
        info = ((summary or {}).get("processes") or {}).get(proc)
        if info and info.get("pid") in rec:
            argv[proc] = rec[info["pid"]][1]
    return r, summary, argv, wall


def option(argv, name):
    return argv[argv.index(name) + 1] if name in argv else None


def replace_bus_and_out(argv, bus, out_from, out_to):
    res = []
    for i, a in enumerate(argv):
        if i > 0 and argv[i - 1] == "--bus":
            a = bus
        elif a == out_from or a.startswith(out_from + "/"):
            a = out_to + a[len(out_from):]
        res.append(a)
    return res


# ---- candump logs and the DBC -----------------------------------------------------------------

_CANDUMP = re.compile(r"^\((\d+)\.(\d{6})\) (\S+) ([0-9A-Fa-f]{3}|[0-9A-Fa-f]{8})"
                      r"(##([0-9A-Fa-f])|#R|#)([0-9A-Fa-f]*)$")


def read_candump(path):
    """[(t_s, iface, id, extended, fd, brs, esi, rtr, data bytes)] of a candump -L file, and the
    lines that are not frames."""
    frames, other = [], []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            m = _CANDUMP.match(line)
            if not m:
                other.append(line)
                continue
            fd = m.group(5).startswith("##")
            flags = int(m.group(6), 16) if fd else 0  # 4 (FDF) is set by newer kernels
            rtr = m.group(5) == "#R"
            if rtr and m.group(7):
                other.append(line)
                continue
            frames.append((int(m.group(1)) + int(m.group(2)) * 1e-6, m.group(3),
                           int(m.group(4), 16), len(m.group(4)) == 8, fd, bool(flags & 1),
                           bool(flags & 2), rtr, bytes.fromhex(m.group(7))))
    return frames, other


class Signal:
    def __init__(self, name, start, size, little, signed, factor, offset):
        self.name, self.start, self.size = name, start, size
        self.little, self.signed, self.factor, self.offset = little, signed, factor, offset

    def raw(self, data):
        if not self.little:
            raise ValueError("signal %s: big-endian (@0) layout not handled" % self.name)
        v = int.from_bytes(data, "little") >> self.start
        v &= (1 << self.size) - 1
        if self.signed and v >> (self.size - 1):
            v -= 1 << self.size
        return v

    def value(self, data):
        return self.raw(data) * self.factor + self.offset


_BO = re.compile(r"^BO_ (\d+) (\w+): (\d+) (\w+)")
_SG = re.compile(r"^\s*SG_ (\w+) *: *(\d+)\|(\d+)@([01])([+-]) \(([^,]+),([^)]+)\)")


def read_dbc(path):
    """(id, extended) -> (message name, length, {signal name: Signal}) of the BO_ / SG_ lines
    (bit 31 of a BO_ id marks a 29-bit identifier)."""
    msgs = {}
    cur = None
    with open(path) as f:
        for line in f:
            m = _BO.match(line)
            if m:
                cur = (m.group(2), int(m.group(3)), {})
                raw = int(m.group(1))
                msgs[(raw & 0x1FFFFFFF, bool(raw & 0x80000000))] = cur
                continue
            m = _SG.match(line)
            if m and cur is not None:
                cur[2][m.group(1)] = Signal(m.group(1), int(m.group(2)), int(m.group(3)),
                                            m.group(4) == "1", m.group(5) == "-",
                                            float(m.group(6)), float(m.group(7)))
            elif not line.strip():
                cur = None
    return msgs


def axis_columns(header):
    """Per-axis columns of firmware.csv: effort command (NAME<i>_cmd), measured position and
    velocity (the shortest NAME<i>_meas and NAME + 'd'), statusword<i>."""
    cmd, meas = {}, {}
    for c in header:
        m = re.match(r"^([a-z]+?)(\d+)_cmd$", c)
        if m:
            cmd.setdefault(m.group(1), {})[int(m.group(2))] = c
        m = re.match(r"^([a-z]+?)(\d+)_meas$", c)
        if m:
            meas.setdefault(m.group(1), {})[int(m.group(2))] = c
    if len(cmd) != 1:
        return None
    prefix = next(iter(cmd))
    axes = sorted(cmd[prefix])
    pos_prefix = min(meas, key=len) if meas else None
    out = {}
    for i in axes:
        out[i] = {"cmd": cmd[prefix][i],
                  "pos": meas.get(pos_prefix, {}).get(i),
                  "vel": meas.get((pos_prefix or "") + "d", {}).get(i),
                  "statusword": "statusword%d" % i if "statusword%d" % i in header else None}
    return out


def decode_cycles(frames, dbc):
    """Per control cycle (counted from the first SYNC): {axis: {signal: value}} of the command
    and feedback frames between one SYNC and the next."""
    by_name = {v[0]: k for k, v in dbc.items()}
    sync_id = by_name["SYNC"]
    cycles = []
    for _, _, fid, ext, _, _, _, rtr, data in frames:
        if (fid, ext) == sync_id:
            cycles.append({})
            continue
        if not cycles or (fid, ext) not in dbc or rtr:
            continue
        name, length, sigs = dbc[(fid, ext)]
        if len(data) != length:
            raise ValueError("frame 0x%X (%s) has %d bytes, the DBC says %d" %
                             (fid, name, len(data), length))
        cyc = cycles[-1]
        m = re.match(r"^(Command|Feedback|Feedback2|FeedbackFd)_(\d+)$", name)
        if name == "PackedCommand":
            n = int(sigs["AxisCount"].value(data))
            for i in range(1, n + 1):
                a = cyc.setdefault(i, {})
                a["effort_cmd"] = sigs["Axis%d_EffortTarget" % i].value(data)
                a["controlword"] = int(sigs["Axis%d_Controlword" % i].value(data))
                a["effort_cmd_lsb"] = sigs["Axis%d_EffortTarget" % i].factor
        elif m:
            a = cyc.setdefault(int(m.group(2)), {})
            for sname, s in sigs.items():
                key = {"EffortTarget": "effort_cmd", "Position": "position",
                       "Velocity": "velocity", "Statusword": "statusword",
                       "Controlword": "controlword"}.get(sname)
                if key is None:
                    continue
                if key == "effort_cmd" and m.group(1) != "Command":
                    continue  # EffortActual is not a command
                a[key] = s.value(data)
                a[key + "_lsb"] = s.factor
    return cycles


def check_decoded(name, out_dir, dbc, frames):
    with open(os.path.join(out_dir, "firmware.csv"), newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
    cols = axis_columns(header)
    if not check(cols is not None, "%s: firmware.csv has one group of per-axis command columns "
                 "(NAME<i>_cmd) to compare with the bus" % name):
        return
    idx = {c: i for i, c in enumerate(header)}
    cycles = decode_cycles(frames, dbc)
    worst = {"effort_cmd": 0.0, "position": 0.0, "velocity": 0.0}
    counts = {"effort_cmd": 0, "position": 0, "velocity": 0, "statusword": 0}
    bad = []
    run_rows = 0
    for r in rows:
        k = int(float(r[idx["cycle"]]))
        phase = int(float(r[idx["phase"]]))
        if k >= len(cycles):
            bad.append("cycle %d: no SYNC on the bus" % k)
            continue
        for axis, c in cols.items():
            got = cycles[k].get(axis, {})
            pairs = [("position", c["pos"]), ("velocity", c["vel"])]
            if phase == analysis.PHASE_RUN:
                pairs.append(("effort_cmd", c["cmd"]))
            for key, col in pairs:
                if col is None:
                    continue
                if key not in got:
                    bad.append("cycle %d axis %d: no %s on the bus" % (k, axis, key))
                    continue
                logged = float(r[idx[col]])
                # half a step of the fixed-point format, plus the 9 significant digits of the CSV
                tol = 0.5 * got[key + "_lsb"] + 1e-8 * abs(logged) + 1e-12
                err = abs(got[key] - logged)
                worst[key] = max(worst[key], err / got[key + "_lsb"])
                counts[key] += 1
                if err > tol:
                    bad.append("cycle %d axis %d: %s %.9g on the bus, %.9g in firmware.csv" %
                               (k, axis, key, got[key], logged))
            if c["statusword"] is not None and "statusword" in got:
                counts["statusword"] += 1
                if int(got["statusword"]) != int(float(r[idx[c["statusword"]]])):
                    bad.append("cycle %d axis %d: statusword 0x%04X on the bus, %s logged" %
                               (k, axis, int(got["statusword"]), r[idx[c["statusword"]]]))
        run_rows += phase == analysis.PHASE_RUN
    for b in bad[:10]:
        print("     %s" % b)
    # frames whose identifier the DBC does not have (the LWR's F/T sensor frame 0x3A0, see
    # firmware/apps/lwr): not decoded here; what covers them is the frame-by-frame equality of
    # candump's capture with the run's bus log and log_sha256_frames (guest against host)
    unknown = {}
    for f in frames:
        if (f[2], f[3]) not in dbc:
            unknown[f[2]] = unknown.get(f[2], 0) + 1
    if unknown:
        print("     %s: not in the DBC, not decoded (checked only as raw frames): %s" % (
            name, ", ".join("0x%X x %d" % kv for kv in sorted(unknown.items()))))
    check(not bad and counts["effort_cmd"] > 0 and counts["effort_cmd"] == run_rows * len(cols),
          "%s: candump decoded with the DBC matches firmware.csv: %d effort commands of %d RUN "
          "cycles (worst %.3f LSB), %d positions (worst %.3f LSB), %d velocities (worst %.3f LSB), "
          "%d statuswords%s" % (name, counts["effort_cmd"], run_rows, worst["effort_cmd"],
                                counts["position"], worst["position"], counts["velocity"],
                                worst["velocity"], counts["statusword"],
                                "" if not bad else "; %d mismatches" % len(bad)))


# ---- the test ---------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="build tree with the processes and bus tools")
    ap.add_argument("--work", required=True, help="work directory (emptied)")
    ap.add_argument("--canlog-static", required=True)
    ap.add_argument("--scenario", action="append", required=True,
                    metavar="NAME:PLANT:FIRMWARE:PLANT_VM:FIRMWARE_VM[:OPTIONS]")
    ap.add_argument("--vm-cache", help="run-vcan-vm.sh --cache (the unpacked kernel image)")
    ap.add_argument("--vm-timeout", type=float,
                    help="limit of the VM run (default 60 s + 120 s per scenario)")
    args = ap.parse_args()
    t_start = time.monotonic()
    scenarios.load()
    jobs = []
    for spec in args.scenario:
        parts = spec.split(":", 5)
        if len(parts) < 5:
            ap.error("bad --scenario %s" % spec)
        name, plant, firmware, plant_static, fw_static = parts[:5]
        options = shlex.split(parts[5]) if len(parts) > 5 else []
        for o in options:
            if o in ("--bus", "--out", "--bin", "--no-build", "--mode", "--kill", "--kill-at"):
                raise SystemExit("hil_vcan: scenario %s: option %s is the test's own" % (name, o))
        if name not in config.SCENARIOS:
            raise SystemExit("hil_vcan: tools/hil has no scenario %s" % name)
        s = config.SCENARIOS[name]
        if (s.plant, s.firmware) != (plant, firmware):
            raise SystemExit("hil_vcan: scenario %s runs %s + %s, tests/hil_vcan/CMakeLists.txt "
                             "says %s + %s" % (name, s.plant, s.firmware, plant, firmware))
        if s.default_mode != "lockstep":
            raise SystemExit("hil_vcan: scenario %s is not a lockstep scenario" % name)
        jobs.append({"name": name, "plant": plant, "firmware": firmware, "options": options,
                     "static": {plant: plant_static, firmware: fw_static}})

    if not os.access(CANDUMP, os.X_OK):
        # tools/setup-deps run installs can-utils; as root, install it here as run-vcan-vm.sh does
        if os.geteuid() == 0 and shutil.which("apt-get"):
            subprocess.run(["apt-get", "install", "-y", "-q", "--no-install-recommends",
                            "-o", "DPkg::Lock::Timeout=600", "can-utils"], capture_output=True,
                           env=dict(os.environ, DEBIAN_FRONTEND="noninteractive"))
        if not os.access(CANDUMP, os.X_OK):
            skip("can-utils (candump) is not installed and cannot be installed here: "
                 "sudo apt-get install can-utils")

    work = os.path.abspath(args.work)
    os.makedirs(work, exist_ok=True)
    for entry in os.listdir(work):  # the VM's work directory keeps the unpacked kernel
        if entry != "vm":
            p = os.path.join(work, entry)
            shutil.rmtree(p) if os.path.isdir(p) and not os.path.islink(p) else os.unlink(p)
    standin = os.path.join(work, "standin")
    targets = [("canlog", "canlog"), ("candecode", "candecode")]
    for j in jobs:
        targets += [(j["plant"], "plant"), (j["firmware"], "firmware")]
    bin_dir = os.path.abspath(args.bin)
    make_standin(bin_dir, standin, dict(targets).items())
    share = os.path.join(work, "share")
    os.makedirs(os.path.join(share, "jobs"))

    # ---- 1 + 2: host runs and the runner's command lines ----
    for j in jobs:
        name = j["name"]
        host_out = os.path.join(work, name, "host")
        r, summary, argv, wall = run_hil(name, standin, host_out,
                                         os.path.join(work, name, "record-host"),
                                         extra=j["options"])
        j["host_summary"] = summary
        ok = check(r.returncode == 0 and summary is not None and summary.get("status") == "ok"
                   and summary.get("mode") == "lockstep",
                   "%s: lockstep host run over the user-space bus ends ok (exit %d, %.1f s wall; "
                   "%s cycles)" % (name, r.returncode, wall, (summary or {}).get("cycles")))
        if not ok:
            print(r.stdout[-3000:] + r.stderr[-3000:])
            continue
        check(set(argv) == set(PROCESSES), "%s: the wrappers saw the command line of every "
              "process in summary.json's processes field (%s)" % (name, ", ".join(sorted(argv))))
        j["host_hash"] = summary["log_sha256_frames"]
        check(analysis.log_sha256(host_out, bus_timestamps=False) == j["host_hash"],
              "%s: log_sha256_frames recomputed from the host run folder equals the summary's" %
              name)

        dry_out = os.path.join(work, name, "dry")
        r2, s2, dry_argv, _ = run_hil(name, standin, dry_out,
                                      os.path.join(work, name, "record-dry"),
                                      extra=j["options"] + ["--bus", GUEST_BUS],
                                      standin_mode=True)
        if not check(set(dry_argv) == set(PROCESSES),
                     "%s: the runner's command lines for --bus %s (stand-ins for the processes)" %
                     (name, GUEST_BUS)):
            print(r2.stdout[-3000:] + r2.stderr[-3000:])
            continue
        guest_bus = option(dry_argv["plant"], "--bus")
        check(guest_bus is not None and guest_bus.startswith(GUEST_BUS) and
              all(option(dry_argv[p], "--bus") == guest_bus for p in PROCESSES),
              "%s: every process gets --bus %s" % (name, guest_bus))
        same = all(replace_bus_and_out(argv[p], guest_bus, host_out, dry_out) ==
                   dry_argv[p] for p in PROCESSES)
        check(same, "%s: apart from --bus and the run folder the runner starts the same "
              "command lines on the host bus and on SocketCAN" % name)
        if not same:
            for p in PROCESSES:
                print("     host %s: %s\n     vcan %s: %s" % (p, argv[p], p, dry_argv[p]))
        guest_out = "%s/%s" % (GUEST_RUNS, name)
        jobdir = os.path.join(share, "jobs", name)
        os.makedirs(jobdir)
        j["guest_argv"] = {}
        for p in PROCESSES:
            g = replace_bus_and_out(dry_argv[p], guest_bus, dry_out, guest_out)
            target = {"canlog": "canlog", "plant": j["plant"], "firmware": j["firmware"]}[p]
            g[0] = "/usr/bin/" + target
            if any("\n" in a for a in g):
                raise SystemExit("hil_vcan: a newline in a command line of %s" % p)
            j["guest_argv"][p] = g
            with open(os.path.join(jobdir, p + ".argv"), "w") as f:
                f.write("".join(a + "\n" for a in g))
        j["ready"] = True
        print("     %s in the guest: %s" % (name, " ".join(j["guest_argv"]["firmware"])))

    ready = [j for j in jobs if j.get("ready")]
    if not ready:
        return finish(t_start, jobs)

    # ---- 3: the VM ----
    copies = [args.canlog_static, CANDUMP]
    for j in ready:
        for t, path in j["static"].items():
            if path not in copies:
                copies.append(path)
    for path in copies[:1] + copies[2:]:
        if os.path.basename(path) not in dict(targets):
            raise SystemExit("hil_vcan: binary %s for the guest is not named after its target" % path)
    vm_timeout = args.vm_timeout or 60.0 + 120.0 * len(ready)
    cmd = ["bash", VM, "--work-dir", os.path.join(work, "vm"), "--share", share,
           "--timeout", "%g" % vm_timeout, "--env", "RUN_TIMEOUT_S=%d" % 110,
           "--script", GUEST_SCRIPT] + (["--cache", args.vm_cache] if args.vm_cache else [])
    for c in copies:
        cmd += ["--copy", c]
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.monotonic()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=vm_timeout + 60)
    vm_wall = time.monotonic() - t0
    lines = r.stdout.splitlines()
    shown = [ln for ln in lines if ln.startswith(("vcan-vm:", "hil-guest:", "@@VM", "["))]
    print("\n".join("     " + ln for ln in shown), flush=True)
    if r.returncode == 77:
        skip("the VM cannot run here: " + " ".join(ln for ln in lines if "SKIP" in ln))
    check(r.returncode == 0, "VM: the guest ran every scenario and every process exited 0 "
          "(run-vcan-vm.sh exit %d, %.1f s wall)" % (r.returncode, vm_wall))
    if r.returncode != 0:
        print("\n".join(lines[-60:]))

    # ---- checks of the guest runs ----
    dbc = read_dbc(DBC)
    for j in ready:
        name = j["name"]
        out = os.path.join(share, "jobs", name, "out")
        if not check(os.path.isdir(out), "%s: the guest's run folder came back to the host" % name):
            continue
        procs = {}
        if os.path.exists(os.path.join(out, "guest-processes.txt")):
            with open(os.path.join(out, "guest-processes.txt")) as f:
                for line in f:
                    p, rc, wall = line.split()
                    procs[p] = (int(rc), float(wall))
        check(all(procs.get(p, (None,))[0] == 0 for p in PROCESSES + ("candump",)),
              "%s: in the guest canlog, plant, firmware and candump exited 0 (%s)" % (
                  name, ", ".join("%s %s in %.1f s" % (p, v[0], v[1]) for p, v in procs.items())))
        fws = analysis.read_json(os.path.join(out, "firmware.stats.json")) or {}
        pls = analysis.read_json(os.path.join(out, "plant.stats.json")) or {}
        hs = j["host_summary"]
        check(fws.get("status") == "ok" and pls.get("status") == "ok",
              "%s: guest run status ok (firmware %s, plant %s; cycles %s, RUN %s, rejected %s, "
              "missed feedback %s, plant missed commands %s)" % (
                  name, fws.get("status"), pls.get("status"), fws.get("cycles"),
                  fws.get("run_cycles"), fws.get("rejected_frames"),
                  fws.get("missed_feedback_cycles"), pls.get("missed_command_cycles")))
        check(fws.get("cycles") == hs.get("cycles") and
              fws.get("run_cycles") == hs.get("run_cycles"),
              "%s: same cycle counts as on the host (%s / %s)" % (name, fws.get("cycles"),
                                                                   hs.get("cycles")))
        ran = {}
        for p in PROCESSES:
            try:
                with open(os.path.join(out, ".%s.argv-run" % p)) as f:
                    ran[p] = f.read().split("\n")[:-1]
            except OSError:
                ran[p] = None
        check(all(ran[p] == j["guest_argv"][p] for p in PROCESSES),
              "%s: the guest ran the runner's command lines (--bus %s)" % (
                  name, option(j["guest_argv"]["plant"], "--bus")))

        guest_hash = analysis.log_sha256(out, bus_timestamps=False)
        j["guest_hash"] = guest_hash
        metrics = guest_metrics(name, out, fws, pls, hs,
                                {t: config.find_binary(bin_dir, t) for t in (j["plant"],
                                                                             j["firmware"])})
        host_metrics = hs.get("metrics") or {}
        timed = sorted(k for k in set(metrics) | set(host_metrics) if is_wall_time(k))
        check(set(metrics) == set(host_metrics) and
              all(metrics[k] == host_metrics[k] for k in metrics if k not in timed),
              "%s: the scenario's metrics of the guest run equal the host run's (%s), but for "
              "%d wall-time measurements (%s)" % (name, metrics_line(metrics), len(timed),
                                                  ", ".join(timed) or "none"))
        with open(os.path.join(work, name, "guest-summary.json"), "w") as f:
            json.dump({"scenario": name, "bus": option(j["guest_argv"]["plant"], "--bus"),
                       "status": "ok" if fws.get("status") == "ok" and pls.get("status") == "ok"
                       else "fault: firmware %s, plant %s" % (fws.get("status"),
                                                              pls.get("status")),
                       "cycles": fws.get("cycles"), "run_cycles": fws.get("run_cycles"),
                       "log_sha256": analysis.log_sha256(out),
                       "log_sha256_frames": guest_hash,
                       "host_log_sha256_frames": j.get("host_hash"),
                       "metrics": metrics, "cycle_compute_us": fws.get("cycle_compute_us"),
                       "processes": {p: {"exit_status": v[0], "wall_s": v[1]}
                                     for p, v in procs.items()},
                       "command_lines": j["guest_argv"], "run_folder": out}, f, indent=2)
            f.write("\n")
        print("     %s log_sha256_frames host (user-space bus) %s" % (name, j.get("host_hash")))
        print("     %s log_sha256_frames guest (vcan0)         %s" % (name, guest_hash))
        check(guest_hash == j.get("host_hash"), "%s: log_sha256_frames over vcan0 in the guest "
              "equals the host run's over the user-space bus" % name)
        if guest_hash != j.get("host_hash"):
            explain_difference(os.path.join(work, name, "host"), out)

        frames, other = read_candump(os.path.join(out, "vcan0.candump.log"))
        logged, other_logged = read_candump(os.path.join(out, "bus.candump.log"))
        check(frames and not other and all(f[1] == "vcan0" for f in frames),
              "%s: candump -L captured %d frames on vcan0 (%d other lines%s)" % (
                  name, len(frames), len(other), ": " + other[0] if other else ""))
        key = [f[2:] for f in frames]
        check(key == [f[2:] for f in logged] and not other_logged,
              "%s: candump's frames equal the run's bus log (canlog on %s), frame by frame "
              "(%d / %d)" % (name, option(j["guest_argv"]["canlog"], "--bus"), len(frames),
                             len(logged)))
        check(all(frames[i][0] <= frames[i + 1][0] for i in range(len(frames) - 1)),
              "%s: candump time stamps never go back" % name)
        try:
            check_decoded(name, out, dbc, frames)
        except (ValueError, KeyError) as e:
            check(False, "%s: decoding candump with the DBC: %s" % (name, e))
    return finish(t_start, jobs)


def guest_metrics(name, out, fw_stats, plant_stats, host_summary, bins):
    """The scenario's own metrics (its module in tools/hil_lib/scenarios) of a run folder, with
    the parameter values of the host run: the processes' defaults and the run's --set values."""
    sc = config.SCENARIOS[name]
    if sc.metrics is None:
        return {}
    try:
        values = {}
        for target, owner in ((sc.plant, "plant"), (sc.firmware, "firmware")):
            values.update({p.key: p.default for p in config.list_params(bins[target], owner)})
        for key, text in (host_summary.get("parameters") or {}).items():
            values[key] = float(text)
        ctrl = next(c for c in sc.controllers if c.name == host_summary.get("controller"))
        data = config.RunData(
            scenario=sc, controller=ctrl, out_dir=out,
            fw=analysis.Table(os.path.join(out, "firmware.csv"), sc.firmware_columns),
            plant=analysis.Table(os.path.join(out, "plant.csv"), sc.plant_columns),
            fw_stats=fw_stats, plant_stats=plant_stats, values=values,
            period_s=host_summary.get("period_s"), budget_us=fw_stats.get("budget_us"))
        return sc.metrics(data)
    except Exception as e:  # reported by the comparison with the host run
        return {"note": "metrics failed: %s: %s" % (type(e).__name__, e)}


def is_wall_time(key):
    """A metric that is a wall time the process measured (NAME_us, NAME_us_p99, NAME_ns ...):
    under emulation it differs from the host's, the rest of the metrics must not."""
    return re.search(r"_(us|ns|ms)(_|$)", key) is not None


def metrics_line(m):
    """A few numbers of a metrics dict, for the log."""
    flat = []
    for k, v in sorted(m.items()):
        if isinstance(v, dict) and "overall" in v:
            flat.append("%s overall %s" % (k, v["overall"]))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            flat.append("%s %s" % (k, v))
    return ", ".join(flat[:6]) or "none"


def explain_difference(host, guest):
    """The first differing line of each hashed file, to say where host and guest part."""
    for fname in ("plant.csv", "firmware.csv", "bus.candump.log"):
        try:
            with open(os.path.join(host, fname)) as f:
                a = f.read().splitlines()
            with open(os.path.join(guest, fname)) as f:
                b = f.read().splitlines()
        except OSError as e:
            print("     %s: %s" % (fname, e))
            continue
        if fname == "bus.candump.log":
            a = [x.split(" ", 2)[-1] for x in a]
            b = [x.split(" ", 2)[-1] for x in b]
        elif fname == "firmware.csv":
            a = [x.rsplit(",", 1)[0] for x in a]
            b = [x.rsplit(",", 1)[0] for x in b]
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                print("     %s line %d differs:\n       host  %s\n       guest %s" % (
                    fname, i + 1, x[:160], y[:160]))
                break
        else:
            if len(a) != len(b):
                print("     %s: %d lines on the host, %d in the guest" % (fname, len(a), len(b)))


def finish(t_start, jobs):
    print("\nlog_sha256_frames per scenario: host run (user-space bus) / guest run (vcan0)")
    for j in jobs:
        h, g = j.get("host_hash"), j.get("guest_hash")
        print("  %-16s host  %s\n  %-16s guest %s  %s" % (
            j["name"], h or "-", "", g or "-", "equal" if h and h == g else "DIFFERENT"))
    print("total %.1f s wall" % (time.monotonic() - t_start))
    if failures:
        print("%d check(s) failed:" % len(failures))
        for f in failures:
            print("  - " + f)
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
