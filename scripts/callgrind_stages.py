#!/usr/bin/env python3
"""Per-stage instructions of one control step, from two callgrind profiles of
wbc_callgrind_controller (N0 and N1 steps): inclusive counts of the functions that implement the
stages (as GCC emits them out of line in the host-release build), (c1 - c0) / (N1 - N0).

    callgrind_stages.py PROFILE_N0 N0 PROFILE_N1 N1

Used by scripts/bench-controller.sh; the table is docs/performance.md's breakdown. A stage whose
function GCC inlined into its caller is reported as "inlined" (its cost is then in the caller's).
"""
import re
import subprocess
import sys

# (stage, function-name pattern): the first function matching each pattern.
STAGES = [
    ("sensor checks and freshness", r"BalanceController<.*>::acceptSnapshot\("),
    ("state estimate (leg odometry, IMU)", r"LegOdometry<.*>::update\("),  # the CoM offset is not in it
    ("dynamics (computeAllTerms)", r"computeAllTerms<"),
    ("  forward kinematics", r"forwardKinematics<"),
    ("  frame Jacobians and derivatives", r"computeFrameJacobian<"),
    ("  CoM and its Jacobian", r"computeCenterOfMass<"),
    ("  M (CRBA)", r"computeMassMatrix<"),
    ("  g", r"computeGravity<"),
    ("  CoM-frame kinematics (T_c, Ad_i)", r"computeComFrameKinematics<"),
    ("[J; Z] factorisation (LU)", r"SmallLu<.*>::factorInPlace\("),
    ("feedforward (eqs. 12-13)", r"Feedforward<.*>::evaluate<"),
    ("  of which C T_c u's body terms (coriolisTimes)", r"bodyInertiaAndCoriolisTimes<"),
    ("compliances (CoM, hip, end-effectors)", r"BalanceController<.*>::complianceWrenches\("),
    ("dual-arm (eqs. 4-6, 14)", r"BalanceController<.*>::dualArmWrenches\("),
    ("foot QP: set-up and solve", r"BalanceController<.*>::distributeWrenches\("),
    ("  QP solve (ActiveSetQp::solve)", r"ActiveSetQp<.*>::solve\("),
    ("    of which row whitening", r"ActiveSetQp<.*>::whitenRows\(wbc"),
    ("torque mapping and null space", r"BalanceController<.*>::mapTorques\("),
    ("safety gate (fall, divergence, limits)", r"BalanceController<.*>::gate\("),
]


def inclusive(profile):
    out = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", profile],
                         check=True, capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+)\s+(?:\(\s*[\d.]+%\)\s+)?(.*)", line)
        if m and m.group(1).replace(",", "").isdigit():
            rows.append((int(m.group(1).replace(",", "")), m.group(2)))
    return rows


def first(rows, pattern):
    for count, name in rows:
        if re.search(pattern, name):
            return count
    return None


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__)
    p0, n0, p1, n1 = argv[1], int(argv[2]), argv[3], int(argv[4])
    r0, r1 = inclusive(p0), inclusive(p1)
    total0 = next(c for c, n in r0 if n.startswith("PROGRAM TOTALS"))
    total1 = next(c for c, n in r1 if n.startswith("PROGRAM TOTALS"))
    steps = n1 - n0
    total = (total1 - total0) / steps
    print(f"{'stage':44s} {'instructions':>12s} {'share':>6s}")
    for stage, pattern in STAGES:
        c0, c1 = first(r0, pattern), first(r1, pattern)
        if c0 is None or c1 is None:
            print(f"{stage:44s} {'inlined':>12s}")
            continue
        per = (c1 - c0) / steps
        print(f"{stage:44s} {per:12.0f} {100 * per / total:5.1f}%")
    print(f"{'whole step':44s} {total:12.0f} 100.0%")


if __name__ == "__main__":
    main(sys.argv)
