#!/usr/bin/python3
"""System tests of the seed 003 hexapod over the bus: tools/hil run hexapod-circle,
hexapod-square and hexapod-square-offset with the four controllers (cf-ff, p-ff, p-sm,
p-sm-prime) on the plant process and the firmware image of a build tree (--no-build --bin).

    hil_hexapod_test.py --bin BUILD_DIR --work DIR [--claims] CASE   (circle, square, offset)

Each case runs its scenario with the four controllers and checks: every run ends with status ok;
the errors recomputed here from plant.csv (true strut lengths) and firmware.csv (q_ref), with
this script's own code, agree with the runner's metrics; the desired strut lengths equal this
script's own inverse kinematics of the desired platform position (contract geometry); the bus
ran with the timing model at the schedule's bit rates. The seed's claims
  circle, square: RMS(cf-ff) > RMS(p-ff) > RMS(p-sm) (norm of the six-strut error);
  offset:         the overshoot of p-sm exceeds that of p-sm-prime
are checked (a failure) with --claims, otherwise evaluated and printed as "claim met" or
"CLAIM NOT MET" (tests/hexapod_plant/CMakeLists.txt says which cases run with --claims).
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HIL = os.path.join(ROOT, "tools", "hil")
CONTROLLERS = ("cf-ff", "p-ff", "p-sm", "p-sm-prime")
SETTLE_S = 0.5
N = 6

# contract geometry, typed in here
R_B, R_P, Z_HOME = 0.30, 0.12, 0.45
B_DEG = (-12, 12, 108, 132, 228, 252)
P_DEG = (-48, 48, 72, 168, 192, 288)

failures = []
CLAIMS = {"hard": False}


def claim(cond, what):
    if CLAIMS["hard"]:
        return check(cond, "claim: " + what)
    print("%s %s" % ("claim met    " if cond else "CLAIM NOT MET", what), flush=True)
    return cond


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what), flush=True)
    if not cond:
        failures.append(what)
    return cond


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        if len(r) != len(header):
            continue
        for h, v in zip(header, r):
            cols[h].append(float(v))
    return cols


def ik(x, y, z):
    """Strut lengths for the platform at (x, y, z) with zero orientation."""
    out = []
    for b, p in zip(B_DEG, P_DEG):
        bx, by = R_B * math.cos(math.radians(b)), R_B * math.sin(math.radians(b))
        px, py = x + R_P * math.cos(math.radians(p)), y + R_P * math.sin(math.radians(p))
        out.append(math.sqrt((px - bx) ** 2 + (py - by) ** 2 + z * z))
    return out


def rms(xs):
    return math.sqrt(sum(v * v for v in xs) / len(xs)) if xs else float("nan")


def own_errors(out):
    """Per cycle of RUN: (t - t_run0, six errors, q_ref, x_ref), matched on the cycle number."""
    fw = read_csv(os.path.join(out, "firmware.csv"))
    pl = read_csv(os.path.join(out, "plant.csv"))
    pidx = {int(c): i for i, c in enumerate(pl["cycle"])}
    rows = []
    t0 = None
    for i, c in enumerate(fw["cycle"]):
        if fw["phase"][i] != 1 or int(c) not in pidx:
            continue
        j = pidx[int(c)]
        if t0 is None:
            t0 = fw["t_s"][i]
        e = [pl["q%d" % k][j] - fw["q%d_ref" % k][i] for k in range(1, N + 1)]
        qref = [fw["q%d_ref" % k][i] for k in range(1, N + 1)]
        xref = (fw["x_ref_m"][i], fw["y_ref_m"][i], fw["z_ref_m"][i]) if "x_ref_m" in fw else None
        rows.append((fw["t_s"][i] - t0, e, qref, xref))
    return rows


class Ctx:
    def __init__(self, bin_dir, work):
        self.bin = bin_dir
        self.work = work

    def run(self, scenario, controller):
        out = os.path.join(self.work, "%s-%s" % (scenario, controller))
        shutil.rmtree(out, ignore_errors=True)
        cmd = [HIL, "run", scenario, "--controller", controller, "--no-build", "--bin", self.bin,
               "--out", out, "--no-plots"]
        print("$ " + " ".join(cmd), flush=True)
        t0 = time.monotonic()
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
        print("  exit %d after %.1f s" % (r.returncode, time.monotonic() - t0), flush=True)
        s = None
        p = os.path.join(out, "summary.json")
        if os.path.exists(p):
            with open(p) as f:
                s = json.load(f)
        if r.returncode != 0:
            print(r.stdout[-3000:], r.stderr[-3000:])
        return out, s


def common_checks(out, s, name):
    if not check(s is not None and s.get("status") == "ok",
                 "%s: status ok (%s)" % (name, None if s is None else s.get("status"))):
        return None
    b = s["bus"]
    check(b["fd"] and b["timing_model"] and b["bitrate"] == 1000000 and
          b["data_bitrate"] == 16000000,
          "%s: CAN FD 1/16 Mbit/s with the timing model (%s)" % (name, b))
    # The schedule, from the bus log: between two SYNCs (after the first one) only the cycle's
    # frames - six FeedbackFd, one PackedCommand - and at most one heartbeat (the plant paces
    # them); the runner's load_max includes the boot window before cycling.
    bad, cycles = 0, 0
    with open(os.path.join(out, "bus.candump.log")) as f:
        cur = None
        for line in f:
            parts = line.split()
            if len(parts) < 3:
                continue
            fid = parts[2].split("#")[0]
            if fid == "080":
                if cur is not None:
                    cycles += 1
                    hb = [i for i in cur if i.startswith("70")]
                    rest = sorted(i for i in cur if not i.startswith("70") and i != "000")
                    if len(hb) > 1 or (rest and rest != ["120", "381", "382", "383", "384",
                                                         "385", "386"] and
                                       rest != ["381", "382", "383", "384", "385", "386"]):
                        bad += 1
                cur = []
            elif cur is not None:
                cur.append(fid)
    check(cycles > 100 and bad == 0,
          "%s: every cycle on the bus is SYNC, 6 FeedbackFd, the packed command and at most one "
          "heartbeat (%d cycles, %d others; runner's load_max %s incl. boot)" % (
              name, cycles, bad, b["load_max"]))
    rows = own_errors(out)
    if not check(len(rows) > 100, "%s: RUN cycles in both logs (%d)" % (name, len(rows))):
        return None
    settled = [r for r in rows if r[0] >= SETTLE_S - 1e-9]
    per = [rms([r[1][k] for r in settled]) for k in range(N)]
    norm = rms([math.sqrt(sum(v * v for v in r[1])) for r in settled])
    m = s["metrics"]
    check(all(abs(a - b) <= 1e-5 * max(abs(a), 1e-9) + 1e-12  # the runner rounds to 6 digits
              for a, b in zip(per, m["actuator_error_rms_m"])),
          "%s: RMS per strut recomputed %s = runner's %s" % (
              name, ["%.3g" % v for v in per], m["actuator_error_rms_m"]))
    check(abs(norm - m["error_rms_norm_m"]) <= 1e-5 * norm + 1e-12,
          "%s: norm RMS recomputed %.4g = runner's %.4g" % (name, norm, m["error_rms_norm_m"]))
    if rows[0][3] is not None:
        worst = max(abs(q - qi) for r in rows for q, qi in zip(r[2], ik(*r[3])))
        check(worst < 1e-7, "%s: q_ref = own inverse kinematics of x_ref (max diff %.2g m)" %
              (name, worst))
    print("  %s: RMS per strut [um] %s, norm %.2f um, peak force %s N, peak speed %s m/s, "
          "compute p50/p99 %s/%s us" % (
              name, " ".join("%.2f" % (1e6 * v) for v in per), 1e6 * norm, m["peak_force_N"],
              m["peak_speed_mps"], s["cycle_compute_us"]["p50"], s["cycle_compute_us"]["p99"]))
    return {"per": per, "norm": norm, "rows": rows, "summary": s}


def case_motion(ctx, scenario):
    res = {}
    for c in CONTROLLERS:
        out, s = ctx.run(scenario, c)
        res[c] = common_checks(out, s, "%s %s" % (scenario, c))
    if all(res[c] is not None for c in ("cf-ff", "p-ff", "p-sm")):
        a, b, c = (res[k]["norm"] for k in ("cf-ff", "p-ff", "p-sm"))
        claim(a > b > c, "%s: RMS(cf-ff) %.2f um > RMS(p-ff) %.2f um > RMS(p-sm) %.2f um" %
              (scenario, 1e6 * a, 1e6 * b, 1e6 * c))
    return res


def overshoot(rows):
    e0 = rows[0][1]
    worst = 0.0
    for k in range(N):
        s = 1.0 if e0[k] >= 0 else -1.0
        worst = max(worst, max(-s * r[1][k] for r in rows))
    return worst


def case_offset(ctx):
    res = {}
    for c in CONTROLLERS:
        out, s = ctx.run("hexapod-square-offset", c)
        res[c] = common_checks(out, s, "hexapod-square-offset %s" % c)
    if res["p-sm"] is not None and res["p-sm-prime"] is not None:
        e0 = max(abs(v) for v in res["p-sm"]["rows"][0][1])
        check(e0 > 1e-3, "offset: a significant initial error (%.2f mm)" % (1e3 * e0))
        a = overshoot(res["p-sm"]["rows"])
        b = overshoot(res["p-sm-prime"]["rows"])
        check(abs(a - res["p-sm"]["summary"]["metrics"]["overshoot_m"]) <= 1e-5 * a + 1e-12,
              "offset: overshoot recomputed = runner's (p-sm)")
        claim(a > b, "offset: overshoot p-sm %.1f um > p-sm-prime %.1f um" % (1e6 * a, 1e6 * b))


CASES = {
    "circle": lambda ctx: case_motion(ctx, "hexapod-circle"),
    "square": lambda ctx: case_motion(ctx, "hexapod-square"),
    "offset": case_offset,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--claims", action="store_true", help="the seed's claims are checks")
    ap.add_argument("case", choices=sorted(CASES))
    a = ap.parse_args()
    CLAIMS["hard"] = a.claims
    os.makedirs(a.work, exist_ok=True)
    CASES[a.case](Ctx(a.bin, a.work))
    if failures:
        print("\n%d check(s) failed:\n  %s" % (len(failures), "\n  ".join(failures)))
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
