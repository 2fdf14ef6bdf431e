#!/usr/bin/env python3
"""Compares the ground-truth CoM of a wbc_sim_bridge run (the firmware over CAN, in lockstep) with
the in-process wbc_sim run of the same scenario, and plots both traces.

  compare_bridge_log.py BRIDGE_CSV REFERENCE_CSV TOLERANCE_M FROM_S [PLOT_PNG]

Both logs have a column t (plant time, s) and com_x, com_y, com_z (the true CoM in W, m); rows
are matched by t (both log every 5th period). Prints the largest difference from FROM_S on and
where it occurs; exit 0 if it is <= TOLERANCE_M, 1 if not (or if the logs have too few common
rows), 2 on bad input.
"""
import csv
import math
import sys


def read(path):
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        need = {"t", "com_x", "com_y", "com_z"}
        if not need.issubset(r.fieldnames or []):
            sys.exit(f"compare_bridge_log: {path}: needs the columns {sorted(need)}")
        return {round(float(row["t"]) * 1e6): (float(row["com_x"]), float(row["com_y"]), float(row["com_z"])) for row in r}


def main():
    if len(sys.argv) not in (5, 6):
        print(__doc__, file=sys.stderr)
        return 2
    bridge, ref = read(sys.argv[1]), read(sys.argv[2])
    tol, t0 = float(sys.argv[3]), float(sys.argv[4])
    common = sorted(k for k in bridge if k in ref)
    if len(common) < 100:
        print(f"compare_bridge_log: only {len(common)} rows in common (t of both logs must match)")
        return 1
    worst, at, n = 0.0, 0.0, 0
    for k in common:
        if k * 1e-6 < t0:
            continue
        d = math.dist(bridge[k], ref[k])
        n += 1
        if d > worst:
            worst, at = d, k * 1e-6
    print(f"compare_bridge_log: {n} rows from t = {t0:g} s to {common[-1] * 1e-6:.3f} s: "
          f"largest CoM difference {worst * 1e3:.4f} mm at t = {at:.3f} s (tolerance {tol * 1e3:g} mm)")
    if len(sys.argv) == 6:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            ts = [k * 1e-6 for k in common]
            fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
            for ax, i, name in ((axes[0], 0, "x"), (axes[1], 1, "y")):
                ax.plot(ts, [ref[k][i] * 1e3 for k in common], label="in-process (wbc_sim)", lw=2)
                ax.plot(ts, [bridge[k][i] * 1e3 for k in common], "--", label="firmware over CAN (wbc_sim_bridge)", lw=1)
                ax.set_ylabel(f"CoM {name} [mm]")
                ax.grid(True, alpha=0.3)
            axes[0].legend(loc="best", fontsize=8)
            axes[1].set_xlabel("t [s]")
            fig.suptitle(f"true CoM, largest difference {worst * 1e3:.3f} mm")
            fig.tight_layout()
            fig.savefig(sys.argv[5], dpi=80)
        except ImportError:
            print("compare_bridge_log: no matplotlib: no plot")
    return 0 if worst <= tol else 1


if __name__ == "__main__":
    sys.exit(main())
