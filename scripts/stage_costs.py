#!/usr/bin/env python3
"""Per-stage instructions of the control step from a callgrind profile of
wbc_callgrind_controller MODE STEPS (scripts/bench-stages.sh): the inclusive cost of each stage
function as called from main (where the step is inlined), divided by STEPS; the step total is
main's inclusive cost minus the set-up main calls (snapshots, model, configure, activate).
Usage: stage_costs.py PROFILE STEPS"""
import re
import subprocess
import sys

STAGES = [  # (stage, regex of the function called from main)
    ("sensor checks (acceptSnapshot)", r"BalanceController<.*>::acceptSnapshot\("),
    ("estimator (LegOdometry::update)", r"LegOdometry<.*>::update\("),
    ("dynamics (computeTerms)", r"detail::computeTerms<"),
    ("[J; Z] factorisation (factorTransforms)", r"BalanceController<.*>::factorTransforms\("),
    ("feedforward (feedforwardTerms)", r"BalanceController<.*>::feedforwardTerms\("),
    ("foot QP (distributeWrenches)", r"BalanceController<.*>::distributeWrenches\("),
    ("dual-arm (dualArmWrenches)", r"BalanceController<.*>::dualArmWrenches\("),
    ("end-effector wrenches (endEffectorWrench)", r"BalanceController<.*>::endEffectorWrench\("),
    ("safety / limits (gate)", r"BalanceController<.*>::gate\("),
    ("telemetry (report)", r"BalanceController<.*>::report\("),
]


def main():
    profile, steps = sys.argv[1], int(sys.argv[2])
    out = subprocess.run(["callgrind_annotate", "--tree=caller", "--inclusive=yes", "--threshold=100", profile],
                         capture_output=True, text=True, check=True).stdout
    callers, from_main = [], {}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(<|\*)\s+(.*)", line)
        if not m:
            callers = []
            continue
        cost, kind, name = int(m.group(1).replace(",", "")), m.group(2), m.group(3)
        if kind == "<":
            callers.append((cost, name))
            continue
        for stage, rx in STAGES:
            if re.search(rx, name):
                from_main[stage] = from_main.get(stage, 0) + sum(c for c, n in callers if re.search(r"\?\?\?:main\b", n))
        callers = []
    calling = subprocess.run(["callgrind_annotate", "--tree=calling", "--inclusive=yes", "--threshold=100", profile],
                             capture_output=True, text=True, check=True).stdout
    total, in_main = None, False
    setup = r"makeSnapshots|syntheticModel|BalanceController<[^>]*>::BalanceController\(|::activate\(|::configure\(|defaultBalanceConfig|dualArmController|holdEndEffector"
    for line in calling.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(\*|>)\s+(.*)", line)
        if not m:
            if in_main:
                break
            continue
        cost, kind, name = int(m.group(1).replace(",", "")), m.group(2), m.group(3)
        if kind == "*":
            in_main = bool(re.search(r"\?\?\?:main\b", name))
            if in_main:
                total = cost
        elif in_main and re.search(setup, name):
            total -= cost
    staged = 0
    for stage, _ in STAGES:
        staged += from_main.get(stage, 0)
        print(f"{stage:45s} {from_main.get(stage, 0) / steps:10.0f}")
    if total is not None:
        print(f"{'the rest (torque mapping, null space, inline)':45s} {(total - staged) / steps:10.0f}")
        print(f"{'whole step':45s} {total / steps:10.0f}")


main()
