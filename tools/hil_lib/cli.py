"""Command line of the HIL runner: `tools/hil run SCENARIO ...` and `tools/hil list`.

Exit status: 0 when the run's status is ok; 1 when the run ended with a fault; 2 for refused
input (unknown scenario, controller, mode, bus scheme, parameter key or value: nothing was
started); 3 when the build failed or a binary is missing.
"""
import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys

from hil_lib import analysis, config, scenarios, supervise
from hil_lib.config import UsageError

# Frames that wake the bus logger on the user-space bus (bus option batch=N; the ring holds
# 4096 frames per node, so the logger has 3840 frames of room while it writes a batch).
LOGGER_WAKE_BATCH = 256

# How long the plant and the firmware poll the user-space bus before they sleep, in lockstep
# (bus option spin=US).
LOCKSTEP_SPIN_US = 50

RUN_FILES = ("summary.json", "summary.txt", "firmware.csv", "plant.csv", "bus.candump.log",
             "firmware.log", "plant.log")


def _parser():
    p = argparse.ArgumentParser(
        prog="tools/hil",
        description="Run a scenario with the plant simulator and a firmware image as two "
                    "processes on one bus; write the run folder with summary, logs, bus trace "
                    "and plots.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def common(sp):
        sp.add_argument("--no-build", action="store_true",
                        help="use the binaries as they are (no package check, no build)")
        sp.add_argument("--bin", metavar="BUILD_DIR",
                        help="CMake build tree with the binaries (default build/host-release, "
                             "configured with the preset host-release when missing)")

    r = sub.add_parser("run", help="run a scenario",
                       description="Run a scenario. Keys for --set: tools/hil list.")
    r.add_argument("scenario", metavar="SCENARIO", help="scenario (tools/hil list)")
    r.add_argument("--controller", metavar="NAME", help="control law (default: the scenario's)")
    r.add_argument("--bus", metavar="URI",
                   help="sim:NAME[,opt=v...], socketcan:IFACE[,...] or auto (default: a private "
                        "user-space bus sim:hil-<pid>)")
    r.add_argument("--mode", metavar="MODE", help="lockstep (the plant is the time master, "
                   "reproducible) or realtime (wall clock, the firmware produces SYNC)")
    r.add_argument("--duration", metavar="S", type=float,
                   help="seconds of RUN (cycles of the control law after enable)")
    r.add_argument("--out", metavar="DIR", help="run folder (default runs/SCENARIO-TIMESTAMP, "
                   "with runs/latest pointing to it)")
    r.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   dest="sets", help="override a parameter (repeatable)")
    r.add_argument("--seed", metavar="N", type=int, default=0,
                   help="seed of the plant's random parts (noise), default 0")
    r.add_argument("--timeout", metavar="S", type=float,
                   help="wall-clock limit of the whole run (default 120 s + 10 s per second of "
                        "duration)")
    r.add_argument("--kill", choices=("plant", "firmware"),
                   help="fault injection: SIGKILL this process once the plant's time reaches "
                        "--kill-at S (the other one must reach its safe state on its own)")
    r.add_argument("--kill-at", metavar="S", type=float, help="see --kill")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    common(r)
    lp = sub.add_parser("list", help="scenarios, controllers, buses and every settable key")
    common(lp)
    return p


def main(argv):
    p = _parser()
    args = p.parse_args(argv)
    try:
        scenarios.load()
    except (ImportError, RuntimeError, SyntaxError) as e:
        print("hil: the scenario modules (tools/hil_lib/scenarios) do not load: %s" % e,
              file=sys.stderr)
        return 3
    try:
        if args.command == "run":
            return cmd_run(args)
        if args.command == "list":
            return cmd_list(args)
        p.print_help()
        return 2
    except UsageError as e:
        print("hil: %s" % e, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nhil: interrupted", file=sys.stderr)
        return 130


# ---------------------------------------------------------------------------------------------

def _bin_dir(args):
    return os.path.abspath(args.bin) if args.bin else os.path.join(config.ROOT, "build",
                                                                   "host-release")


def build(args, targets):
    """Configure (preset host-release, when the default tree has no cache yet) and build the
    targets; cmake --build is incremental, so this is quick when nothing changed."""
    bin_dir = _bin_dir(args)
    if args.no_build:
        return bin_dir
    jobs = str(os.cpu_count() or 2)
    steps = []
    if not args.bin and not os.path.exists(os.path.join(bin_dir, "CMakeCache.txt")):
        steps.append(["cmake", "--preset", "host-release"])
    steps.append(["cmake", "--build", bin_dir, "-j", jobs, "--target"] + list(targets))
    print("hil: building %s in %s" % (" ".join(targets), os.path.relpath(bin_dir, os.getcwd())),
          flush=True)
    for cmd in steps:
        r = subprocess.run(cmd, cwd=config.ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            out = (r.stdout + r.stderr).strip().splitlines()
            print("\n".join(out[-40:]), file=sys.stderr)
            print("hil: build failed: %s" % " ".join(cmd), file=sys.stderr)
            raise SystemExit(3)
    return bin_dir


def binaries(bin_dir, targets):
    found = {}
    for t in targets:
        b = config.find_binary(bin_dir, t)
        if b is None:
            print("hil: %s not found in %s (build it, or run without --no-build)" % (t, bin_dir),
                  file=sys.stderr)
            raise SystemExit(3)
        found[t] = b
    return found


def _scenario(name):
    if name not in config.SCENARIOS:
        raise UsageError("unknown scenario '%s' (scenarios: %s)" %
                         (name, ", ".join(sorted(config.SCENARIOS))))
    return config.SCENARIOS[name]


def cmd_list(args):
    targets = sorted({t for s in config.SCENARIOS.values() for t in (s.plant, s.firmware)})
    bin_dir = build(args, targets)
    if args.no_build:
        # a tree that has only some of the binaries: list what is there, name what is not
        bins = {t: config.find_binary(bin_dir, t) for t in targets}
        missing = sorted(t for t, b in bins.items() if b is None)
        targets = [t for t in targets if bins[t] is not None]
    else:
        bins = binaries(bin_dir, targets)
        missing = []
    print("scenarios (tools/hil run SCENARIO):")
    for s in config.SCENARIOS.values():
        print("  %-22s %s" % (s.name, s.description))
        print("  %-22s default mode %s, duration %g s, controllers %s; processes %s + %s" % (
            "", s.default_mode, s.default_duration_s, ", ".join(c.name for c in s.controllers),
            s.plant, s.firmware))
    print("\ncontrollers (--controller NAME):")
    seen = set()
    for s in config.SCENARIOS.values():
        for c in s.controllers:
            if c.name not in seen:
                seen.add(c.name)
                print("  %-22s %s" % (c.name, c.description))
    print("\nmodes (--mode): lockstep (the plant is the time master and produces SYNC; virtual "
          "bus time, reproducible logs)\n                realtime (the firmware produces SYNC on "
          "CLOCK_MONOTONIC every period)")
    print("\nbuses (--bus URI):")
    print("  (default)                   a private user-space bus sim:hil-<pid>, clock=virtual in "
          "lockstep, clock=real in realtime")
    print("  sim:NAME[,own=0|1]          a named user-space bus (fd, timing, bit rates: the bus.* "
          "keys)")
    print("  socketcan:IFACE[,own=0|1]   SocketCAN (vcan0, can0, ...); lockstep works there on "
          "the wall clock (bus time stamps, and so log_sha256, not reproducible)")
    print("  auto                        socketcan:vcan0 when it is up, otherwise the default")
    print("\nparameters (--set KEY=VALUE; unit, range):")
    for target in targets:
        owner = "plant" if any(s.plant == target for s in config.SCENARIOS.values()) \
            else "firmware"
        params = config.list_params(bins[target], owner)
        print("  %s (%s):" % (target, ", ".join(sorted({k.key.split(".")[0] + ".*"
                                                         for k in params}))))
        for prm in params:
            line = prm.table_line()
            if prm.key in config.RUNNER_SET:
                line += "  [set by the runner from %s]" % config.RUNNER_SET[prm.key]
            print("  " + line)
    for target in missing:
        print("  %s: not built in %s (its keys are not listed; build it or run without "
              "--no-build)" % (target, bin_dir))
    print("  runner (bus.*):")
    for prm in config.BUS_PARAMS:
        print("  " + prm.table_line())
    return 0


# ---------------------------------------------------------------------------------------------

def _out_dir(args, scenario):
    if args.out:
        return os.path.abspath(args.out), False
    runs = os.path.join(config.ROOT, "runs")
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = os.path.join(runs, "%s-%s" % (scenario.name, stamp))
    d, n = base, 2
    while os.path.exists(d):
        d = "%s-%d" % (base, n)
        n += 1
    return d, True


def _prepare_out(out):
    os.makedirs(out, exist_ok=True)
    for name in RUN_FILES + ("canlog.log", "firmware.stats.json", "plant.stats.json",
                             ".canlog-ready"):
        p = os.path.join(out, name)
        if os.path.lexists(p):
            os.unlink(p)
    shutil.rmtree(os.path.join(out, "plots"), ignore_errors=True)


def _update_latest(out):
    link = os.path.join(os.path.dirname(out), "latest")
    tmp = link + ".tmp-%d" % os.getpid()
    try:
        os.symlink(os.path.basename(out), tmp)
        os.replace(tmp, link)
    except OSError as e:
        print("hil: could not update %s: %s" % (link, e), file=sys.stderr)


def cmd_run(args):
    scenario = _scenario(args.scenario)
    ctrl_names = [c.name for c in scenario.controllers]
    controller = scenario.controllers[0]
    if args.controller is not None:
        if args.controller not in ctrl_names:
            raise UsageError("unknown controller '%s' for %s (controllers: %s)" %
                             (args.controller, scenario.name, ", ".join(ctrl_names)))
        controller = scenario.controllers[ctrl_names.index(args.controller)]
    mode = args.mode or scenario.default_mode
    if mode not in config.MODES:
        raise UsageError("unknown mode '%s' (modes: %s)" % (mode, ", ".join(config.MODES)))
    duration = scenario.default_duration_s if args.duration is None else args.duration
    if not (0 < duration <= 3600):
        raise UsageError("--duration takes seconds in (0, 3600], not %g" % duration)
    if args.seed < 0:
        raise UsageError("--seed takes a number >= 0")
    if (args.kill is None) != (args.kill_at is None):
        raise UsageError("--kill and --kill-at go together")
    # the scenario's own values first, the user's --set values win for the same key
    sets = config.split_sets(list(scenario.sets))
    sets.update(config.split_sets(args.sets))
    bus_vals = config.bus_values(sets)
    run_id = str(os.getpid())
    bus = config.make_bus(args.bus, mode, bus_vals, run_id)

    targets = [scenario.plant, scenario.firmware, "canlog", "candecode"]
    bin_dir = build(args, targets)
    bins = binaries(bin_dir, targets)

    # parameter tables (defaults) and the values of this run
    try:
        tables = {"plant": config.list_params(bins[scenario.plant], "plant"),
                  "firmware": config.list_params(bins[scenario.firmware], "firmware")}
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        print("hil: %s" % e, file=sys.stderr)
        return 3
    defaults = {p.key: p.default for t in tables.values() for p in t}
    routed = {"plant": [], "firmware": []}
    for key, text in sets.items():
        owner = config.GROUP_OWNER[key.split(".", 1)[0]]
        if owner != "runner":
            routed[owner].append((key, text))
    values = dict(defaults)
    for owner in ("plant", "firmware"):
        for key, text in routed[owner]:
            spec = next((p for p in tables[owner] if p.key == key), None)
            if spec is None:
                raise UsageError("unknown parameter key '%s' (%s has no such key; tools/hil list "
                                 "shows every key)" % (key, getattr(scenario, owner)))
            values[key] = config.parse_value(key, text, spec)
    # one control period for both processes: set one key, the runner sets the other
    if "runtime.period_us" in sets and "plant.period_s" in sets:
        if abs(values["runtime.period_us"] * 1e-6 - values["plant.period_s"]) > 1e-12:
            raise UsageError("runtime.period_us = %s and plant.period_s = %s disagree: set one of "
                             "them" % (sets["runtime.period_us"], sets["plant.period_s"]))
    elif "runtime.period_us" in sets and "plant.period_s" in defaults:
        routed["plant"].append(("plant.period_s", repr(values["runtime.period_us"] * 1e-6)))
        values["plant.period_s"] = values["runtime.period_us"] * 1e-6
    elif "plant.period_s" in sets and "runtime.period_us" in defaults:
        us = values["plant.period_s"] * 1e6
        if abs(us - round(us)) > 1e-6:
            raise UsageError("plant.period_s = %s is not a whole number of microseconds" %
                             sets["plant.period_s"])
        routed["firmware"].append(("runtime.period_us", str(int(round(us)))))
        values["runtime.period_us"] = round(us)
    period_s = values.get("runtime.period_us", 1000) * 1e-6
    run_cycles = int(round(duration / period_s))
    if run_cycles < 1:
        raise UsageError("--duration %g s is shorter than one period (%g s)" % (duration, period_s))
    fw_sets = ["runtime.mode=%d" % (1 if mode == "lockstep" else 0),
               "runtime.run_cycles=%d" % run_cycles] + list(controller.firmware_sets)
    plant_sets = []
    # Frame layout follows the bus: on CAN FD one packed command frame and one FD feedback frame
    # per drive (about 40 % of a 1 ms cycle for the arm at 1/5 Mbit/s, against 87.5 % for the
    # four classical feedback frames and two commands); on classical CAN the classical frames.
    # Explicit --set values win.
    fd_layout = 1 if bus.fd else 0
    if "runtime.packed_commands" in defaults and "runtime.packed_commands" not in sets:
        fw_sets.append("runtime.packed_commands=%d" % fd_layout)
    if "drive.fd_feedback" in defaults and "drive.fd_feedback" not in sets:
        plant_sets.append("drive.fd_feedback=%d" % fd_layout)
    fw_sets += ["%s=%s" % kv for kv in routed["firmware"]]
    plant_sets += ["%s=%s" % kv for kv in routed["plant"]]
    for target, s in ((scenario.plant, plant_sets), (scenario.firmware, fw_sets)):
        err = config.check_params(bins[target], s)
        if err is not None:
            raise UsageError("%s refused the parameters: %s" % (target, err))

    out, default_out = _out_dir(args, scenario)
    _prepare_out(out)
    if default_out:
        _update_latest(out)
    rel_out = os.path.relpath(out, os.getcwd())
    if rel_out.startswith(".."):
        rel_out = out
    try:
        print("hil: %s, controller %s, %s, %g s, bus %s%s" % (
            scenario.name, controller.name, mode, duration, bus.uri,
            " (%s)" % bus.note if bus.note else ""))
        print("hil: run folder %s" % rel_out, flush=True)
    except OSError:
        pass

    deadline = args.timeout if args.timeout else 120.0 + 10.0 * duration
    guard = values.get("plant.lockstep_guard_s", 2.0)
    wd = values.get("drive.watchdog_cycles", 10)
    grace = {
        # the plant's watchdog faults the drives after watchdog_cycles without commands (each
        # one a lockstep guard wait), then the plant stops at the end of its run
        "plant": 10.0 + wd * (guard if mode == "lockstep" else period_s),
        # the firmware notices the missing SYNC / feedback, disables the drives and exits
        "firmware": 10.0 + values.get("runtime.sync_timeout_ms", 2000) * 1e-3,
    }
    # The logger only records: on the user-space bus it is woken once per batch of frames, not
    # for every frame (it logs the rest when it is stopped), which keeps it off the cycle.
    canlog_uri = bus.uri + (",batch=%d" % LOGGER_WAKE_BATCH if bus.kind == "sim" else "")
    canlog_cmd = [bins["canlog"], "--bus", canlog_uri, "--out", os.path.join(out, "bus.candump.log"),
                  "--ready-file", os.path.join(out, ".canlog-ready"),
                  "--duration", "%g" % (deadline + 60)]
    # In lockstep the plant and the firmware hand the cycle to each other twice a cycle: on the
    # user-space bus each polls briefly before it sleeps (adaptive: not while the other side's
    # turns are longer), which saves the futex wake-up on each hand-over.
    node_uri = bus.uri + (",spin=%d" % LOCKSTEP_SPIN_US
                          if bus.kind == "sim" and mode == "lockstep" else "")
    plant_cmd = [bins[scenario.plant], "--bus", node_uri, "--mode", mode, "--duration",
                 repr(duration), "--seed", str(args.seed), "--log", os.path.join(out, "plant.csv"),
                 "--stats", os.path.join(out, "plant.stats.json"), "--progress"]
    for s in plant_sets:
        plant_cmd += ["--set", s]
    fw_cmd = [bins[scenario.firmware], "--bus", node_uri, "--record",
              os.path.join(out, "firmware.csv"), "--stats", os.path.join(out, "firmware.stats.json")]
    if mode == "realtime":
        fw_cmd.append("--realtime-priority")
    for s in fw_sets:
        fw_cmd += ["--set", s]

    progress = supervise.Progress("hil %s" % scenario.name, duration)
    # In real time the plant stands for the drives' hardware: it gets a real-time priority too
    # (below the firmware's SCHED_FIFO 80) where the system allows it.
    plant_priority = supervise.PLANT_RT_PRIORITY if mode == "realtime" else None
    try:
        oc = supervise.run(canlog_cmd, plant_cmd, fw_cmd, out, progress, deadline, grace,
                           kill=args.kill, kill_at_s=args.kill_at, plant_priority=plant_priority)
    finally:
        if bus.private and bus.shm_name:
            try:
                os.unlink(os.path.join("/dev/shm", bus.shm_name))
            except OSError:
                pass
    if progress.stray:
        with open(os.path.join(out, "plant.log"), "a") as f:
            for line in progress.stray:
                f.write("stdout: %s\n" % line)

    summary = summarize(args, scenario, controller, mode, duration, bus, period_s, run_cycles,
                        out, oc, bins, sets, values)
    text = summary_text(summary, rel_out)
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text)
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except OSError:  # a closed pipe: the files are written, the exit status still tells
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 0 if summary["status"] == "ok" else 1


# ---------------------------------------------------------------------------------------------

def summarize(args, scenario, controller, mode, duration, bus, period_s, run_cycles, out, oc,
              bins, sets, values):
    fws = analysis.read_json(os.path.join(out, "firmware.stats.json"))
    pls = analysis.read_json(os.path.join(out, "plant.stats.json"))
    fw = analysis.Table(os.path.join(out, "firmware.csv"), scenario.firmware_columns)
    plant = analysis.Table(os.path.join(out, "plant.csv"), scenario.plant_columns)
    children = oc.children
    faults = list(oc.notes)
    if oc.injected:
        faults.insert(0, "fault injection: %s killed (SIGKILL) at t = %.3f s" % (
            oc.injected["process"], oc.injected["at_s"]))

    def proc_fault(name, stats, label):
        c = children.get(name)
        if c is None:
            return
        if not stats or "status" not in stats:
            faults.append("%s wrote no stats (%s)" % (label, c.exit_text()))
            return
        st = str(stats.get("status", "missing status"))
        if st != "ok":
            faults.append("%s: %s" % (label, st[len("fault: "):] if st.startswith("fault: ")
                                      else st))
        elif c.rc != 0:
            faults.append("%s reported ok but ended with %s" % (label, c.exit_text()))

    proc_fault("firmware", fws, "firmware")
    proc_fault("plant", pls, "plant")
    logger_failed = any(n.startswith("bus logger did not start") for n in oc.notes)
    if "canlog" in children and children["canlog"].rc not in (0, None) and not logger_failed:
        c = children["canlog"]
        if c.rc == 4:
            faults.append("bus logger lost frames (receive overruns): the bus log is incomplete")
        elif c.stopped_by_runner != "end of run" or c.rc > 0:
            faults.append("bus logger ended with %s" % c.exit_text())
    for name, t, writer in (("firmware.csv", fw, "firmware"), ("plant.csv", plant, "plant")):
        c = children.get(writer)
        # a log cut short by a killed writer is a consequence, not a fault of its own
        if c is not None and t.error and c.rc is not None and c.rc >= 0:
            faults.append("%s: %s" % (name, t.error))
    if "firmware" in children and not os.path.exists(os.path.join(out, "bus.candump.log")):
        faults.append("bus.candump.log missing")

    fws = fws or {}
    pls = pls or {}
    compute = fws.get("cycle_compute_us")
    if not isinstance(compute, dict) and fw.has("compute_ns"):
        compute = analysis.percentiles_us(fw["compute_ns"])
    load = analysis.bus_load(bins["candecode"], os.path.join(out, "bus.candump.log"), period_s,
                             bus.bitrate, bus.data_bitrate)
    data = config.RunData(scenario=scenario, controller=controller, out_dir=out, fw=fw,
                          plant=plant, fw_stats=fws, plant_stats=pls, values=values,
                          period_s=period_s,
                          budget_us=fws.get("budget_us", values.get("runtime.budget_us")))
    metrics = {}
    if scenario.metrics is not None:
        try:
            metrics = scenario.metrics(data)
        except Exception as e:  # a metrics problem must not hide the run's result
            metrics = {"note": "metrics failed: %s: %s" % (type(e).__name__, e)}

    status = "ok" if not faults else "fault: " + faults[0]
    summary = {
        "scenario": scenario.name,
        "controller": controller.name,
        "mode": mode,
        "bus": {
            "uri": bus.uri,
            "kind": bus.kind,
            "fd": bus.fd,
            "timing_model": bus.timing,
            "bitrate": bus.bitrate,
            "data_bitrate": bus.data_bitrate if bus.fd else None,
            "load_max": (load or {}).get("load_max"),
            "load_mean": (load or {}).get("load_mean"),
            "load_worst_window_start_s": (load or {}).get("worst_window_start_s"),
            "frames": (load or {}).get("frames"),
        },
        "period_s": period_s,
        "duration_s": duration,
        "seed": args.seed,
        "cycles": fws.get("cycles"),
        "run_cycles": fws.get("run_cycles", run_cycles),
        "status": status,
        "faults": faults,
        "cycle_compute_us": compute if isinstance(compute, dict) else
        {"p50": None, "p99": None, "p999": None, "max": None},
        "cycle_compute_basis": fws.get("cycle_compute_basis"),
        "cycle_compute_wall_us": fws.get("cycle_compute_wall_us"),
        "cycle_compute_cpu_us": fws.get("cycle_compute_cpu_us"),
        "budget_us": fws.get("budget_us", values.get("runtime.budget_us")),
        "overruns": fws.get("overruns"),
        "wakeup_jitter_us": fws.get("wakeup_jitter_us"),
        "realtime_priority": fws.get("realtime_priority"),
        "plant_realtime_priority": oc.plant_priority,
        "rejected_frames": fws.get("rejected_frames"),
        "rejected_by_reason": fws.get("rejected_by_reason"),
        "missed_feedback_cycles": fws.get("missed_feedback_cycles"),
        "emcy_received": fws.get("emcy_received"),
        "enable_cycles": fws.get("enable_cycles"),
        "disable_cycles": fws.get("disable_cycles"),
        "firmware_status": fws.get("status"),
        "plant": {k: pls.get(k) for k in ("status", "cycles", "watchdog_faults", "emcy_sent",
                                          "commands_rejected", "missed_command_cycles",
                                          "energy_J_final")},
        "log_sha256": analysis.log_sha256(out),
        "log_sha256_frames": analysis.log_sha256(out, bus_timestamps=False),
        "metrics": metrics,
        "parameters": dict(sets),
        "fault_injection": oc.injected,
        "processes": {name: c.info() for name, c in children.items()},
        "wall_time_s": round(oc.wall_s, 3),
        **_speed(mode, period_s, pls, fws, children),
        "run_folder": out,
        "files": [],
        "plots": [],
    }
    if not args.no_plots and scenario.plots is not None and (fw.rows or plant.rows):
        try:
            title = "%s (%s, %s)" % (scenario.name, controller.name, mode)
            summary["plots"] = [os.path.relpath(p, out) for p in scenario.plots(data, title)]
        except Exception as e:  # a plot problem must not hide the run's result
            summary["plots_error"] = "%s: %s" % (type(e).__name__, e)
    summary["files"] = sorted(f for f in os.listdir(out) if not f.startswith(".") and
                              os.path.isfile(os.path.join(out, f))) + ["summary.json",
                                                                       "summary.txt"]
    summary["files"] = sorted(set(summary["files"]))
    return summary


def _speed(mode, period_s, pls, fws, children):
    """realtime_factor (simulated time over the plant's cycling wall time, lockstep) and where the
    wall time of a cycle went, in microseconds per cycle (means): the plant is the time master,
    its cycle the critical path. plant_integrate, plant_sample and plant_bus are the plant's own
    phases; waiting_for_firmware is the plant waiting on the bus for the commands, which holds the
    firmware's handling of the frames, its compute (firmware_compute, shown apart) and the two
    hand-overs; logger_cpu is the bus logger's CPU time, spent beside the cycle on another core.
    realtime_factor_bound is the factor if nothing but the plant's own computation took time."""
    w = pls.get("lockstep_wall_s") if isinstance(pls, dict) else None
    cycles = pls.get("cycles") if isinstance(pls, dict) else None
    if mode != "lockstep" or not isinstance(w, dict) or not cycles or not w.get("cycling"):
        return {"realtime_factor": None, "realtime_factor_bound": None, "cycle_wall_us": None}
    per = lambda v: round(1e6 * v / cycles, 2)
    fw_mean = (fws.get("cycle_compute_wall_us") or {}).get("mean") if isinstance(fws, dict) \
        else None
    logger = children.get("canlog")
    own = w["integrate"] + w["sample"]
    return {
        "realtime_factor": round(pls["simulated_s"] / w["cycling"], 2),
        "realtime_factor_bound": round(pls["simulated_s"] / own, 2) if own > 0 else None,
        "cycle_wall_us": {
            "total": per(w["cycling"]),
            "plant_integrate": per(w["integrate"]),
            "plant_sample": per(w["sample"]),
            "plant_bus": per(w["publish"] + w["wait_bus"]),
            "waiting_for_firmware": per(w["wait_idle"]),
            "firmware_compute": None if fw_mean is None else round(fw_mean, 2),
            "logger_cpu": None if logger is None or logger.cpu_s is None
            else per(logger.cpu_s),
        },
    }


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def summary_text(s, rel_out):
    b = s["bus"]
    m = s["metrics"]
    c = s["cycle_compute_us"]
    lines = []
    lines.append("== %s  controller %s  mode %s  %g s  seed %d" % (
        s["scenario"], s["controller"], s["mode"], s["duration_s"], s["seed"]))
    lines.append("status: %s" % s["status"])
    for f in s["faults"][1:]:
        lines.append("        also: %s" % f)
    lines.append("cycles %s (RUN %s) at %g Hz; enable %s cycles, disable %s cycles" % (
        _g(s["cycles"], "%d"), _g(s["run_cycles"], "%d"), 1.0 / s["period_s"],
        _g(s["enable_cycles"], "%d"), _g(s["disable_cycles"], "%d")))
    lines.append("compute per cycle [us%s]: p50 %s  p99 %s  p99.9 %s  max %s  (budget %s, "
                 "overruns %s)" % (", " + s["cycle_compute_basis"] if s.get("cycle_compute_basis")
                                   else "", _g(c.get("p50")), _g(c.get("p99")), _g(c.get("p999")),
                                   _g(c.get("max")), _g(s["budget_us"], "%g"),
                                   _g(s["overruns"], "%d")))
    cw = s.get("cycle_compute_wall_us")
    if s.get("cycle_compute_basis") == "thread CPU time" and isinstance(cw, dict):
        lines.append("  wall clock beside it [us]: p50 %s  p99 %s  p99.9 %s  max %s" % (
            _g(cw.get("p50")), _g(cw.get("p99")), _g(cw.get("p999")), _g(cw.get("max"))))
    cw = s.get("cycle_wall_us")
    if isinstance(cw, dict):
        lines.append("speed: %s x real time (the plant alone: %s x); per cycle [us]: total %s = "
                     "plant %s integrate + %s sample + %s bus, waiting %s (firmware compute %s); "
                     "logger %s CPU" % (
                         _g(s["realtime_factor"]), _g(s["realtime_factor_bound"]),
                         _g(cw["total"]), _g(cw["plant_integrate"]), _g(cw["plant_sample"]),
                         _g(cw["plant_bus"]), _g(cw["waiting_for_firmware"]),
                         _g(cw["firmware_compute"]), _g(cw["logger_cpu"])))
    j = s["wakeup_jitter_us"]
    if isinstance(j, dict):
        lines.append("wake-up jitter [us]: p50 %s  p99 %s  max %s" % (
            _g(j.get("p50")), _g(j.get("p99")), _g(j.get("max"))))
        lines.append("priority: firmware %s; plant %s" % (s["realtime_priority"],
                                                          s["plant_realtime_priority"]))
    lines.append("frames rejected %s, missed feedback cycles %s, EMCY received %s" % (
        _g(s["rejected_frames"], "%d"), _g(s["missed_feedback_cycles"], "%d"),
        _g(s["emcy_received"], "%d")))
    p = s["plant"]
    lines.append("plant: %s; watchdog faults %s, EMCY sent %s, missed command cycles %s" % (
        p.get("status") or "no stats", _g(p.get("watchdog_faults"), "%d"),
        _g(p.get("emcy_sent"), "%d"), _g(p.get("missed_command_cycles"), "%d")))
    lines.append("bus %s: %s, %s bit/s%s, timing model %s; load max %s of a period" % (
        b["uri"].split(",")[0], "CAN FD" if b["fd"] else "classical CAN", _g(b["bitrate"], "%d"),
        " / %d bit/s data" % b["data_bitrate"] if b["data_bitrate"] else "",
        "on" if b["timing_model"] else "off",
        "-" if b["load_max"] is None else "%.1f %%" % (100 * b["load_max"])))
    scenario = config.SCENARIOS.get(s["scenario"])
    if m.get("note") and not (scenario and scenario.metrics_text):
        lines.append("metrics: %s" % m["note"])
    elif scenario is not None and scenario.metrics_text is not None:
        try:
            lines.extend(scenario.metrics_text(m))
        except Exception as e:  # the summary must still be written
            lines.append("metrics: (no text: %s: %s)" % (type(e).__name__, e))
    lines.append("log_sha256 %s" % s["log_sha256"])
    plots = ", ".join(os.path.basename(x) for x in s["plots"]) or "none"
    lines.append("run folder %s/ (summary.json, logs, bus.candump.log); plots in %s/plots/: %s" % (
        rel_out, rel_out, plots))
    return "\n".join(lines) + "\n"
