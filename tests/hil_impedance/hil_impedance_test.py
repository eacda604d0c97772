#!/usr/bin/python3
"""System test of one seed 002 contact task: tools/hil run arm2-impedance-TASK with each
controller at task.contact_force_N = 50, 100 and 150 N (3 s of RUN each, lockstep), then

  - every run ends with status ok, no rejected frame, no missed feedback, the plant ok, the
    force sensor's frames all accepted by the firmware (one per cycle);
  - the metrics of summary.json agree with the ones recomputed here from plant.csv and
    firmware.csv (own code: mean |q - q_d| in degrees over both joints, mean |f_n - F_d|);
  - the plant's contact force follows the surface law f_n = K d - D (n . v) (K = 1e4 N/m,
    D = 30 N s/m): where the plant reports a depth d > 0, |f_n - K d| stays within what the
    damping term can give;
  - the proposed law (impedance-es) has a lower mean tracking error and a lower mean force error
    than the torque-based baseline at every force level (the paper's ordering, Tables 3-5). The
    closest case is the triangle at 150 N, where the observer lags the contact torque turning
    at the rounded corners by l M w_e' (20): the scenario's observer gain (l0 = dt /
    lambda_min(M)) and harmonic count (48, from the fit residual) are what keep it ahead there
    (README, seed 002).

    hil_impedance_test.py --bin BUILD_DIR --work DIR TASK
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HIL = os.path.join(ROOT, "tools", "hil")
FORCES = (50, 100, 150)
CONTROLLERS = ("impedance-es", "impedance-fixed", "torque-impedance")
SETTLE_S = 1.0

failures = []


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what), flush=True)
    if not cond:
        failures.append(what)
    return cond


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        cols = {h: [] for h in header}
        for row in r:
            if len(row) != len(header):
                continue
            for h, v in zip(header, row):
                cols[h].append(float(v))
    return cols


def own_metrics(out, fd):
    fw = read_csv(os.path.join(out, "firmware.csv"))
    pl = read_csv(os.path.join(out, "plant.csv"))
    run = [i for i, ph in enumerate(fw["phase"]) if ph == 1]
    t0 = fw["t_s"][run[0]]
    prow = {int(c): i for i, c in enumerate(pl["cycle"])}
    e, ef = [], []
    for i in run:
        if fw["t_s"][i] < t0 + SETTLE_S - 1e-9:
            continue
        j = prow.get(int(fw["cycle"][i]))
        if j is None:
            continue
        e.append(abs(math.degrees(pl["q1"][j] - fw["q1_d"][i])))
        e.append(abs(math.degrees(pl["q2"][j] - fw["q2_d"][i])))
        ef.append(abs(pl["fn"][j] - fd))
    return sum(e) / len(e), sum(ef) / len(ef), pl


def check_contact_law(pl, k=1e4):
    """Where the plant reports a depth d > 0 the static part of the force is K d; the damping part
    D (n . v) is bounded by D |v| (30 N s/m at most 1 m/s here): |f_n - K d| <= 30 N."""
    worst = 0.0
    n = 0
    for d, fn in zip(pl["depth"], pl["fn"]):
        if d > 0.0:
            worst = max(worst, abs(fn - k * d))
            n += 1
    return n, worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("task", choices=("circle", "triangle", "sine"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    res = {}
    for f in FORCES:
        for c in CONTROLLERS:
            out = os.path.join(a.work, "%d-%s" % (f, c))
            shutil.rmtree(out, ignore_errors=True)
            cmd = [HIL, "run", "arm2-impedance-%s" % a.task, "--no-build", "--bin", a.bin,
                   "--controller", c, "--set", "task.contact_force_N=%d" % f, "--duration", "3",
                   "--out", out, "--no-plots", "--timeout", "120"]
            print("$ " + " ".join(cmd), flush=True)
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
            s = json.load(open(os.path.join(out, "summary.json")))
            tag = "%s F=%d %s" % (a.task, f, c)
            check(p.returncode == 0 and s["status"] == "ok", "%s: status ok (%s)" % (tag, s["status"]))
            check(s["rejected_frames"] == 0 and s["missed_feedback_cycles"] == 0,
                  "%s: no rejected frame, no missed feedback" % tag)
            check(s["plant"]["status"] == "ok", "%s: plant ok" % tag)
            fws = json.load(open(os.path.join(out, "firmware.stats.json")))
            check(fws.get("force_sensor_rejected") == 0 and
                  fws.get("force_sensor_frames", 0) >= s["cycles"] - 2,
                  "%s: force sensor frames %s accepted, %s rejected (cycles %d)" % (
                      tag, fws.get("force_sensor_frames"), fws.get("force_sensor_rejected"),
                      s["cycles"]))
            m = s["metrics"]
            te, fe, pl = own_metrics(out, f)
            check(abs(te - m["tracking_error_mean_deg"]) <= 1e-5 * max(1.0, te) + 1e-9 and
                  abs(fe - m["force_error_mean_N"]) <= 1e-5 * max(1.0, fe),
                  "%s: metrics recomputed (tracking %.5f deg, force %.3f N)" % (tag, te, fe))
            n, worst = check_contact_law(pl)
            check(n > 1000 and worst <= 30.0,
                  "%s: %d cycles in contact, |f_n - K d| <= %.2f N" % (tag, n, worst))
            res[(f, c)] = (te, fe)
    print("\n%s: mean tracking error [deg] / mean force error [N]" % a.task)
    for f in FORCES:
        print("  F_d %3d N: " % f + "; ".join("%s %.5f / %.3f" % (c, *res[(f, c)])
                                              for c in CONTROLLERS))
    for f in FORCES:
        es, base = res[(f, "impedance-es")], res[(f, "torque-impedance")]
        check(es[0] < base[0] and es[1] < base[1],
              "%s F=%d: impedance-es below torque-impedance in tracking (%.5f < %.5f deg, ratio "
              "%.2f) and force error (%.3f < %.3f N, ratio %.2f)" % (
                  a.task, f, es[0], base[0], es[0] / base[0], es[1], base[1], es[1] / base[1]))
    if failures:
        print("\n%d check(s) failed" % len(failures))
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
