#!/usr/bin/env python3
"""The lateral CoP chatter of a push from behind, with and without the saturation-scheduled
CoP rate penalty (docs/controller.md, "CoP chatter"): the QP's lateral and fore-aft CoP of the
left sole and both soles' true tilt, from two wbc_sim push logs.

    python3 scripts/plot_cop_chatter.py OFF.csv ON.csv OUT.png

e.g. OFF = wbc_sim --scenario push --push-direction back --no-search --out A (A/push_back.csv),
ON = the same with --cop-rate-weight 1. Prints each log's lateral CoP total variation over the
second after the push starts.

Exit status: 0 plotted, 1 a log unreadable or without the columns, or the plot not saved
(reported on stderr), 2 usage, 3 matplotlib missing.
"""
import pathlib
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    print(f"plot_cop_chatter: needs matplotlib (python3-matplotlib): {e}", file=sys.stderr)
    sys.exit(3)

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from plot_scenarios import load  # noqa: E402  (the tolerant CSV reader)

COLUMNS = ("t", "cmd_cop_left_x", "cmd_cop_left_y", "sole_tilt_left", "sole_tilt_right", "push_force")


def fail(text):
    print(f"plot_cop_chatter: {text}", file=sys.stderr)
    sys.exit(1)


def chatter(d):
    """Total variation (m) of the left sole's lateral CoP over the second after the push starts."""
    pushed = [t for t, f in zip(d["t"], d["push_force"]) if f > 0.0]
    if not pushed:
        return None
    t0 = pushed[0]
    y = [v for t, v in zip(d["t"], d["cmd_cop_left_y"]) if t0 <= t <= t0 + 1.0]
    return sum(abs(a - b) for a, b in zip(y[1:], y[:-1]))


def main():
    if len(sys.argv) != 4:
        print("usage: plot_cop_chatter.py OFF.csv ON.csv OUT.png", file=sys.stderr)
        sys.exit(2)
    logs = []
    for path in sys.argv[1:3]:
        d = load(path)
        if d is None:
            fail(f"{path}: no usable log")
        missing = [c for c in COLUMNS if c not in d]
        if missing:
            fail(f"{path}: not a wbc_sim push log (no column {', '.join(missing)})")
        tv = chatter(d)
        if tv is None:
            fail(f"{path}: no push in this log")
        print(f"{path}: lateral CoP total variation {1e3 * tv:.0f} mm in the second after the push")
        logs.append((d, tv))
    (off, tv_off), (on, tv_on) = logs
    fig, ax = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    for d, label in ((off, f"rate penalty off (variation {1e3 * tv_off:.0f} mm)"), (on, f"scheduled rate penalty on ({1e3 * tv_on:.0f} mm)")):
        ax[0].plot(d["t"], [1e3 * v for v in d["cmd_cop_left_y"]], label=label)
        ax[1].plot(d["t"], [1e3 * v for v in d["cmd_cop_left_x"]], label=label)
        ax[2].plot(d["t"], [max(a, b) for a, b in zip(d["sole_tilt_left"], d["sole_tilt_right"])], label=label)
    ax[2].axhline(0.02, color="k", ls="--", lw=0.8, label="survival bound 0.02 rad")
    ax[0].set_ylabel("left CoP y (QP) [mm]")
    ax[1].set_ylabel("left CoP x (QP) [mm]")
    ax[2].set_ylabel("sole tilt, true [rad]")
    ax[2].set_xlabel("t [s]")
    ax[0].set_title("15 N s push from behind: lateral CoP chatter at the front CoP limit")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    try:
        fig.savefig(sys.argv[3], dpi=90)
    except (OSError, ValueError) as e:
        fail(f"{sys.argv[3]}: cannot save the plot ({e})")
    plt.close(fig)


if __name__ == "__main__":
    main()
