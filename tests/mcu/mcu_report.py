#!/usr/bin/env python3
"""Per law and target: instructions per control step (qemu -icount), estimated time at a stated
clock and cycles-per-instruction, flash and RAM from the ELF, margin against the 0.5 ms budget.

  tests/mcu/mcu_report.py [--build-prefix PREFIX] [--json FILE] [--check]

Runs tools/mcu-run for every golden image on cortex-m7, cortex-m4f and cortex-m3 and the
fixed-point images (seed 000's tangential PD, seed 003's observer) on cortex-m3 (PREFIX + m7/m4f/m3 as build trees, default build/<preset>), reads each image's
report line and `arm-none-eabi-size -A` of its ELF, prints a Markdown table and writes JSON.
Flash = vector table + code + read-only data + initialised data, minus the golden vectors the
image carries (reported by the image); RAM = .data + .bss without the 64 KiB stack reservation.
--check: exit 1 unless every law is present on both FPU targets, passed, and the figures are
consistent (mean <= max instructions, positive sizes). Exit 77 when qemu or the cross
toolchain is missing.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAWS = ["contour_index", "tn_normal", "computed_torque", "joint_pd", "virtual_constraint",
        "hexapod_p_sm", "hexapod_cf_ff", "impedance_es", "torque_impedance"]
# Clock and cycles per instruction assumed for the time estimate (see the README's timing
# section): an STM32H7-class M7, an STM32F4-class M4F, an STM32F1-class M3.
TARGETS = {
    "cortex-m7": {"short": "m7", "clock_hz": 480e6, "cpi": 1.0},
    "cortex-m4f": {"short": "m4f", "clock_hz": 168e6, "cpi": 1.0},
    "cortex-m3": {"short": "m3", "clock_hz": 72e6, "cpi": 1.0},
}
BUDGET_US = 500.0
STACK_BYTES = 64 * 1024

GOLDEN_RE = re.compile(
    r"golden (?P<law>\S+) (?P<target>\S+): steps (?P<steps>\d+), instructions per step mean "
    r"(?P<mean>\d+) max (?P<max>\d+) min \d+, max \|err\| (?P<err>\S+) \(rel (?P<rel>\S+), of "
    r"tolerance (?P<ratio>\S+) at step \d+\), max \|out\| \S+, vector bytes (?P<vec>\d+): "
    r"(?P<verdict>PASS|FAIL)")
FIXED_RE = re.compile(
    r"fixed-point (?P<law>\S+) (?P<target>\S+): steps (?P<steps>\d+), Q instructions per step "
    r"mean (?P<mean>\d+) max (?P<max>\d+), double mean (?P<dmean>\d+) max (?P<dmax>\d+), max "
    r"\|err\| (?P<err>\S+) (?:1/s\^2|N) \(of bound (?P<ratio>\S+)\), flags (?P<flags>\d+): "
    r"(?P<verdict>PASS|FAIL)")
# fixed-point images: image, law label, Q formats of the report
FIXED = [("mcu_fixed_tangential_pd", "tangential-pd (17)", "Q8.24/Q12.20"),
         ("mcu_fixed_hexapod_observer", "hexapod observer (16) + K_D (s1 - s2), 6 struts",
          "Q4.60/Q8.56/Q12.20")]


def run_image(preset, image, prefix):
    cmd = [os.path.join(ROOT, "tools", "mcu-run"), preset, image]
    if prefix:
        cmd += ["--build-dir", prefix + TARGETS[preset]["short"]]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if p.returncode == 77:
        print(p.stdout.strip())
        sys.exit(77)
    elf = None
    for line in p.stdout.splitlines():
        m = re.match(r"mcu-run: \S+: (\S+\.elf)", line)
        if m:
            elf = m.group(1)
    return p.returncode, p.stdout, elf


def sizes(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], capture_output=True, text=True,
                         check=True).stdout
    sec = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 3 and f[0].startswith(".") and f[1].isdigit():
            sec[f[0]] = int(f[1])
    flash = sum(sec.get(s, 0) for s in (".isr_vector", ".text", ".ARM.extab", ".ARM.exidx",
                                       ".data"))
    ram = sec.get(".data", 0) + sec.get(".bss", 0)
    return flash, ram


def estimate(target, instructions):
    t = TARGETS[target]
    us = instructions * t["cpi"] / t["clock_hz"] * 1e6
    return us, 1.0 - us / BUDGET_US


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build-prefix", default="")
    ap.add_argument("--json", default="")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    if not shutil.which("qemu-system-arm") or not shutil.which("arm-none-eabi-size"):
        print("mcu_report: SKIP: qemu-system-arm or the arm-none-eabi toolchain is missing")
        return 77
    rows = []
    problems = []
    for preset in ("cortex-m7", "cortex-m4f", "cortex-m3"):
        for law in LAWS:
            rc, out, elf = run_image(preset, "mcu_golden_" + law, a.build_prefix)
            m = GOLDEN_RE.search(out)
            if not m or not elf:
                problems.append(f"{preset} {law}: no report line (exit {rc})")
                continue
            flash, ram = sizes(elf)
            mean, mx = int(m["mean"]), int(m["max"])
            us, margin = estimate(preset, mx)
            rows.append({"law": m["law"], "target": preset, "arithmetic": "double",
                         "steps": int(m["steps"]), "instructions_mean": mean,
                         "instructions_max": mx, "time_max_us": us, "margin": margin,
                         "flash_bytes": flash - int(m["vec"]), "ram_bytes": ram,
                         "max_abs_error": float(m["err"]), "tolerance_ratio": float(m["ratio"]),
                         "pass": m["verdict"] == "PASS" and rc == 0})
    for image, label, formats in FIXED:
        rc, out, elf = run_image("cortex-m3", image, a.build_prefix)
        m = FIXED_RE.search(out)
        if not (m and elf):
            problems.append(f"cortex-m3 {image}: no report line (exit {rc})")
            continue
        flash, ram = sizes(elf)
        for arith, mean, mx in ((formats, m["mean"], m["max"]),
                                ("soft double", m["dmean"], m["dmax"])):
            us, margin = estimate("cortex-m3", int(mx))
            rows.append({"law": label, "target": "cortex-m3", "arithmetic": arith,
                         "steps": int(m["steps"]), "instructions_mean": int(mean),
                         "instructions_max": int(mx), "time_max_us": us, "margin": margin,
                         "flash_bytes": None, "ram_bytes": None,
                         "max_abs_error": float(m["err"]) if arith != "soft double" else 0.0,
                         "tolerance_ratio": float(m["ratio"]) if arith != "soft double" else 0.0,
                         "pass": m["verdict"] == "PASS" and rc == 0})

    print("| law | target | arithmetic | instructions per step (mean / max) | est. time at max "
          "[us] | margin vs 0.5 ms | flash [B] | RAM [B] | max abs. diff. vs host |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        t = TARGETS[r["target"]]
        fl = "-" if r["flash_bytes"] is None else str(r["flash_bytes"])
        ra = "-" if r["ram_bytes"] is None else str(r["ram_bytes"])
        print(f"| {r['law']} | {r['target']} ({t['clock_hz'] / 1e6:.0f} MHz) | {r['arithmetic']} "
              f"| {r['instructions_mean']} / {r['instructions_max']} | {r['time_max_us']:.1f} "
              f"| {100 * r['margin']:.0f} % | {fl} | {ra} | {r['max_abs_error']:.2g} |")
    print(f"\nCPI assumed 1.0 on every target; RAM excludes the {STACK_BYTES // 1024} KiB stack; "
          "flash excludes the golden vectors.")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"budget_us": BUDGET_US, "targets": TARGETS, "rows": rows,
                       "problems": problems}, f, indent=2)
    for p in problems:
        print("problem:", p)
    if a.check:
        for preset in ("cortex-m7", "cortex-m4f"):
            have = {r["law"] for r in rows if r["target"] == preset}
            if len(have) != len(LAWS):
                problems.append(f"{preset}: {len(have)} of {len(LAWS)} laws reported")
        for r in rows:
            if not r["pass"]:
                problems.append(f"{r['target']} {r['law']}: FAIL")
            if not (0 < r["instructions_mean"] <= r["instructions_max"]):
                problems.append(f"{r['target']} {r['law']}: inconsistent instruction counts")
            if r["flash_bytes"] is not None and not (r["flash_bytes"] > 0 and r["ram_bytes"] > 0):
                problems.append(f"{r['target']} {r['law']}: sizes")
        if problems:
            print("mcu_report: check failed:", "; ".join(problems))
            return 1
        print("mcu_report: check passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
