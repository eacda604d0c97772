#!/usr/bin/env python3
"""tools/cycle-report runs and its figures are consistent: for every scenario asked for, a row
with status ok, compute p50 <= p99 <= p99.9 <= max (all positive, finite), wake-up jitter
p50 <= p99 <= max, 0 <= overruns <= cycles, the budget and the priority reported, and the same
rows in the JSON file as in the Markdown table.

  cycle_report_test.py --bin BUILD_DIR --work DIR   (exit 0 pass, 1 fail)
"""
import argparse
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = ["arm2-track", "arm2-contour-circle"]
fails = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        fails.append(what)


ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()
js = os.path.join(a.work, "report.json")
r = subprocess.run([os.path.join(ROOT, "tools", "cycle-report"), "--bin", a.bin, "--duration",
                    "1", "--work", a.work, "--json", js, "--scenarios", ",".join(SCENARIOS)],
                   capture_output=True, text=True, timeout=300)
print(r.stdout)
print(r.stderr[-2000:])
check(r.returncode == 0, "cycle-report exits 0 (%d)" % r.returncode)
rows = json.load(open(js))["rows"] if os.path.exists(js) else []
table = [l for l in r.stdout.splitlines() if l.startswith("| ") and not l.startswith("| scen")]
check(len(table) == len(rows), "%d table rows, %d JSON rows" % (len(table), len(rows)))
for name in SCENARIOS:
    row = next((x for x in rows if x["scenario"] == name), None)
    if not check(row is not None, "%s: a row" % name):
        continue
    check(row["status"] == "ok", "%s: status %s" % (name, row["status"]))
    c = row.get("compute_us") or {}
    v = [c.get(k) for k in ("p50", "p99", "p999", "max")]
    check(all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in v) and
          v[0] <= v[1] <= v[2] <= v[3], "%s: compute p50 <= p99 <= p99.9 <= max: %s" % (name, v))
    j = row.get("wakeup_jitter_us") or {}
    w = [j.get(k) for k in ("p50", "p99", "max")]
    check(all(isinstance(x, (int, float)) and x >= 0 for x in w) and w[0] <= w[1] <= w[2],
          "%s: jitter p50 <= p99 <= max: %s" % (name, w))
    check(isinstance(row.get("overruns"), int) and 0 <= row["overruns"] <= row["cycles"],
          "%s: overruns %s of %s cycles" % (name, row.get("overruns"), row.get("cycles")))
    check(row.get("cycles", 0) >= 1000, "%s: %s cycles (1 s at 1 kHz and more)" %
          (name, row.get("cycles")))
    check(row.get("budget_us") == 500, "%s: budget %s us" % (name, row.get("budget_us")))
    check(bool(row.get("realtime_priority")), "%s: priority reported: %s" %
          (name, row.get("realtime_priority")))
print("%d failed checks" % len(fails))
sys.exit(1 if fails else 0)
