"""What the runner knows before anything starts: scenarios, controllers, parameter keys and their
routing to the processes, the bus keys and the bus URI of a run.

Every check here happens before a process is started; a refused input raises UsageError, which
the command line turns into exit status 2 with the message.
"""
import dataclasses
import math
import os
import re
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class UsageError(Exception):
    """Refused input (exit status 2)."""


@dataclasses.dataclass(frozen=True)
class Param:
    key: str
    default: float
    unit: str
    lo: float
    hi: float
    integer: bool
    description: str
    owner: str  # "plant", "firmware" or "runner"

    def table_line(self):
        return "  %-34s default %-12s %-8s range [%s, %s]%s  %s" % (
            self.key, fmt_num(self.default), self.unit, fmt_num(self.lo), fmt_num(self.hi),
            " integer" if self.integer else "", self.description)


def fmt_num(v):
    return "%.10g" % v


# --set KEY=VALUE routing by key prefix. runtime.* is the firmware's runtime (budget, timeouts).
GROUP_OWNER = {
    "plant": "plant",
    "drive": "plant",
    "controller": "firmware",
    "task": "firmware",
    "runtime": "firmware",
    "bus": "runner",
}
# keys the runner sets itself, from its own options
RUNNER_SET = {
    "runtime.mode": "--mode",
    "runtime.run_cycles": "--duration",
}

# The bus keys, owned by the runner: they become options of the bus URI.
BUS_PARAMS = [
    Param("bus.fd", 1, "bool", 0, 1, True, "CAN FD bus (frames up to 64 bytes, bit-rate switch)",
          "runner"),
    Param("bus.timing", 0, "bool", 0, 1, True,
          "user-space bus timing model: frames take their worst-case time and arbitrate by id",
          "runner"),
    Param("bus.bitrate", 1_000_000, "bit/s", 10_000, 1_000_000, True,
          "nominal (arbitration) bit rate", "runner"),
    Param("bus.dbitrate", 5_000_000, "bit/s", 10_000, 16_000_000, True,
          "CAN FD data-phase bit rate, at least bus.bitrate", "runner"),
]

_PARAM_LINE = re.compile(
    r"^\s+(?P<key>\S+)\s+default\s+(?P<default>\S+)\s+(?P<unit>\S+)\s+"
    r"range \[(?P<lo>[^,\]]+), (?P<hi>[^\]]+)\](?P<int> integer)?\s*(?P<desc>.*)$")


def parse_param_table(text, owner):
    """Parse the `--list-params` table of a process (hal_linux::format_param_table)."""
    params = []
    for line in text.splitlines():
        m = _PARAM_LINE.match(line)
        if not m:
            continue
        params.append(Param(m["key"], float(m["default"]), m["unit"], float(m["lo"]),
                            float(m["hi"]), m["int"] is not None, m["desc"].strip(), owner))
    return params


def list_params(binary, owner):
    r = subprocess.run([binary, "--list-params"], capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        raise RuntimeError("%s --list-params failed (exit %d): %s" %
                           (binary, r.returncode, r.stderr.strip()))
    params = parse_param_table(r.stdout, owner)
    if not params:
        raise RuntimeError("%s --list-params printed no parameter table" % binary)
    return params


def check_params(binary, sets):
    """Ask a process to validate its --set values (--check-params). Returns None or the error."""
    cmd = [binary, "--check-params"]
    for kv in sets:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    if r.returncode == 0:
        return None
    msg = (r.stderr.strip() or r.stdout.strip() or "exit status %d" % r.returncode)
    return msg.splitlines()[-1] if msg else msg


_NUMBER = re.compile(r"^[0-9.eE+-]+$")


def parse_value(key, text, spec=None):
    """The same rules as hal_linux::apply_param_overrides: a finite decimal number, whole when
    the key is an integer one, inside the range."""
    if not _NUMBER.match(text):
        raise UsageError("parameter '%s': '%s' is not a number" % (key, text))
    try:
        v = float(text)
    except ValueError:
        raise UsageError("parameter '%s': '%s' is not a number" % (key, text)) from None
    if not math.isfinite(v):
        raise UsageError("parameter '%s': '%s' is not a number" % (key, text))
    if spec is not None:
        if spec.integer and v != math.floor(v):
            raise UsageError("parameter '%s': %s is not a whole number" % (key, text))
        if v < spec.lo or v > spec.hi:
            raise UsageError("parameter '%s' = %s is out of range [%s, %s] %s" %
                             (key, text, fmt_num(spec.lo), fmt_num(spec.hi), spec.unit))
    return v


def split_sets(assignments):
    """--set KEY=VALUE list -> ordered dict key -> text, routed groups checked. Refuses a bad
    form, a key given twice, an unknown group and the keys the runner sets itself."""
    out = {}
    for a in assignments:
        if "=" not in a or a.startswith("="):
            raise UsageError("bad --set '%s': expected KEY=VALUE" % a)
        key, text = a.split("=", 1)
        if key in out:
            raise UsageError("parameter '%s' set twice" % key)
        group = key.split(".", 1)[0] if "." in key else ""
        if group not in GROUP_OWNER:
            raise UsageError(
                "unknown parameter key '%s': keys start with plant., drive., controller., task., "
                "runtime. or bus. (tools/hil list shows every key)" % key)
        if key in RUNNER_SET:
            raise UsageError("parameter '%s' is set by the runner: use %s" %
                             (key, RUNNER_SET[key]))
        out[key] = text
    return out


def bus_values(sets):
    """Values of the bus.* keys (defaults where not set)."""
    specs = {p.key: p for p in BUS_PARAMS}
    vals = {p.key: p.default for p in BUS_PARAMS}
    for key, text in sets.items():
        if not key.startswith("bus."):
            continue
        if key not in specs:
            raise UsageError("unknown parameter key '%s' (bus keys: %s)" %
                             (key, ", ".join(sorted(specs))))
        vals[key] = parse_value(key, text, specs[key])
    if vals["bus.fd"] and vals["bus.dbitrate"] < vals["bus.bitrate"]:
        raise UsageError("parameter 'bus.dbitrate' = %s is below bus.bitrate = %s" %
                         (fmt_num(vals["bus.dbitrate"]), fmt_num(vals["bus.bitrate"])))
    return vals


@dataclasses.dataclass
class Bus:
    uri: str            # the URI every process gets
    kind: str           # "sim" or "socketcan"
    fd: bool
    timing: bool
    bitrate: int
    data_bitrate: int   # 0 on a classical bus
    private: bool       # a user-space bus named by the runner (removed after the run)
    shm_name: str = ""  # /dev/shm entry of a user-space bus
    note: str = ""


def _vcan0_up():
    try:
        with open("/sys/class/net/vcan0/flags") as f:
            return int(f.read().strip(), 16) & 1 == 1
    except (OSError, ValueError):
        return False


def make_bus(uri, mode, bus_vals, run_id):
    """The bus of a run. Without --bus: a private user-space bus sim:hil-<run id> (virtual clock in
    lockstep, real clock in real time). The bus.* keys become the URI's options; options written
    in the URI itself must agree with them."""
    fd = bool(bus_vals["bus.fd"])
    timing = bool(bus_vals["bus.timing"])
    bitrate = int(bus_vals["bus.bitrate"])
    dbitrate = int(bus_vals["bus.dbitrate"])
    private = False
    note = ""
    if uri is None or uri == "auto":
        asked_auto = uri == "auto"
        if asked_auto and _vcan0_up():
            uri = "socketcan:vcan0"
            note = "auto: vcan0 is up"
        else:
            uri = "sim:hil-%s" % run_id
            private = True
            if asked_auto:
                note = "auto: vcan0 not up, private user-space bus"
    if ":" not in uri:
        raise UsageError("unknown bus '%s': expected sim:NAME[,opt=v...], socketcan:IFACE[,...] or "
                         "auto" % uri)
    scheme, rest = uri.split(":", 1)
    parts = rest.split(",")
    target, opts = parts[0], {}
    if scheme not in ("sim", "socketcan"):
        raise UsageError("unknown bus scheme '%s' in '%s': expected sim, socketcan or auto" %
                         (scheme, uri))
    if not target:
        raise UsageError("bus '%s' names no %s" % (uri, "bus" if scheme == "sim" else "interface"))
    if scheme == "sim" and not re.match(r"^[A-Za-z0-9_.-]{1,32}$", target):
        raise UsageError("bus name '%s' must be 1..32 characters of [A-Za-z0-9_.-]" % target)
    allowed = {"own", "fd", "bitrate", "dbitrate"} | ({"timing", "clock"} if scheme == "sim" else set())
    for p in parts[1:]:
        if "=" not in p:
            raise UsageError("bus option '%s' in '%s' is not KEY=VALUE" % (p, uri))
        k, v = p.split("=", 1)
        if k not in allowed:
            raise UsageError("unknown option '%s' for a %s bus in '%s'" % (k, scheme, uri))
        opts[k] = v

    def agree(opt, want, key):
        if opt in opts and opts[opt] != want:
            raise UsageError("bus option %s=%s in '%s' disagrees with %s (%s): give one of them" %
                             (opt, opts[opt], uri, key, want))
        opts[opt] = want

    agree("fd", "1" if fd else "0", "bus.fd")
    agree("bitrate", str(bitrate), "bus.bitrate")
    if fd:
        agree("dbitrate", str(dbitrate), "bus.dbitrate")
    if scheme == "sim":
        agree("timing", "1" if timing else "0", "bus.timing")
        clock = "virtual" if mode == "lockstep" else "real"
        if "clock" in opts and opts["clock"] != clock:
            raise UsageError("%s mode needs clock=%s on a user-space bus, not clock=%s" %
                             (mode, clock, opts["clock"]))
        opts["clock"] = clock
    else:
        if timing:
            raise UsageError("bus.timing=1 needs the user-space bus (sim:NAME): the kernel owns "
                             "the timing of %s" % uri)
        if mode == "lockstep":
            note = (note + "; " if note else "") + (
                "lockstep on SocketCAN: no virtual clock, bus timestamps are wall-clock and "
                "log_sha256 is not reproducible")
    order = ["fd", "timing", "bitrate", "dbitrate", "clock", "own"]
    full = "%s:%s" % (scheme, target) + "".join(
        ",%s=%s" % (k, opts[k]) for k in order if k in opts)
    return Bus(uri=full, kind=scheme, fd=fd, timing=timing, bitrate=bitrate,
               data_bitrate=dbitrate if fd else 0, private=private,
               shm_name="mc-canbus-" + target if scheme == "sim" else "", note=note)


# ---------------------------------------------------------------------------------------------
# Binaries of the build tree (the robots' modules in hil_lib/scenarios add theirs)

TARGETS = {
    "canlog": "tools/canlog/canlog",
    "candecode": "tools/candecode/candecode",
}


def find_binary(bin_dir, target):
    p = os.path.join(bin_dir, TARGETS[target])
    if os.access(p, os.X_OK):
        return p
    for dirpath, dirnames, filenames in os.walk(bin_dir):
        dirnames[:] = [d for d in dirnames if d != "CMakeFiles" and not d.startswith(".")]
        if target in filenames:
            q = os.path.join(dirpath, target)
            if os.access(q, os.X_OK) and os.path.isfile(q):
                return q
    return None


# ---------------------------------------------------------------------------------------------
# Scenarios and controllers. Each robot describes its scenarios in a module of hil_lib/scenarios
# (see its __init__.py); hil_lib.scenarios.load() fills SCENARIOS and TARGETS from them.

@dataclasses.dataclass(frozen=True)
class Controller:
    name: str
    description: str
    firmware_sets: tuple = ()  # extra --set values that select this law in the firmware


@dataclasses.dataclass
class RunData:
    """What a scenario's metrics and plots get: the logs and the parameter values of one run."""
    scenario: "Scenario"
    controller: Controller
    out_dir: str
    fw: object              # analysis.Table of firmware.csv
    plant: object           # analysis.Table of plant.csv
    fw_stats: dict          # firmware.stats.json ({} when missing)
    plant_stats: dict       # plant.stats.json ({} when missing)
    values: dict            # every parameter value of the run (defaults and --set), by key
    period_s: float
    budget_us: float


@dataclasses.dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    plant: str               # target of the plant process
    firmware: str            # target of the firmware image
    default_mode: str
    default_duration_s: float
    controllers: tuple
    settle_s: float          # metrics: time after the start of RUN that is left out
    # The scenario's own parameter values ("KEY=VALUE", any group): applied before the user's
    # --set values, which win for the same key.
    sets: tuple = ()
    # Expected CSV headers (tuples of column names); None: whatever the process writes.
    firmware_columns: tuple = None
    plant_columns: tuple = None
    # metrics(RunData) -> dict (summary.json "metrics"); metrics_text(dict) -> list of lines of
    # summary.txt; plots(RunData, title) -> list of PNG paths written below out_dir/plots.
    metrics: object = None
    metrics_text: object = None
    plots: object = None


SCENARIOS = {}

MODES = ("lockstep", "realtime")
