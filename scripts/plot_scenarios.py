#!/usr/bin/env python3
"""PNG plots of wbc_sim's CSV logs: CoM (truth, desired, estimate), foot normal forces and CoPs
(truth and the controller's QP wrenches), joint torques, QP status and iterations; and for the
dual-arm experiments the paper's figures: Fig. 5 (exp_a, tracking with the feedforward off and
on), Fig. 6 (exp_b, the hands' vertical forces under gamma steps), Fig. 7 (exp_c, desired and
measured object and the CoM on three axes), and the grasp, sweep and combined runs.

    python3 scripts/plot_scenarios.py OUT_DIR [LOG.csv ...]

wbc_sim calls it after a run with the logs that run wrote (names relative to OUT_DIR), so
that older files in the folder are not plotted; with no LOG it plots every *.csv in OUT_DIR.

A row that is cut short (a missing field, no line end at the end of the file) or not numeric
is dropped and counted; a file that cannot be read (missing, unreadable, not text, not CSV, no
complete row, columns missing) is reported and skipped, and so is a plot that cannot be
saved; the rest are plotted. Problems go to stderr.

Exit status: 0 every log plotted, 1 some log or plot skipped (reported), 2 usage,
3 matplotlib missing.
"""
import csv
import pathlib
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    print(f"plot_scenarios: needs matplotlib (Debian: python3-matplotlib): {e}", file=sys.stderr)
    sys.exit(3)


def warn(text):
    print(f"plot_scenarios: {text}", file=sys.stderr)


def load(path):
    """The columns of a log as float lists; rows that are cut short or not numeric are
    dropped (and counted, reported); None (reported) if the file cannot be read or nothing
    usable is left."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
        lines = text.splitlines(keepends=True)
        cut_last = bool(lines) and not lines[-1].endswith("\n")
        if cut_last:  # written without its line end: the row may stop inside a number
            lines = lines[:-1]
        rows = list(csv.reader(lines))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        warn(f"{path}: cannot read it ({e}), skipped")
        return None
    if not rows:
        warn(f"{path}: no header{' (cut short)' if cut_last else ''}, skipped")
        return None
    keys = rows[0]
    cols = {k: [] for k in keys}
    bad = 1 if cut_last else 0
    for r in rows[1:]:
        if len(r) != len(keys):
            bad += 1
            continue
        try:
            values = [float(v) for v in r]
        except ValueError:
            bad += 1
            continue
        for k, v in zip(keys, values):
            cols[k].append(v)
    if bad:
        warn(f"{path}: {bad} incomplete or non-numeric row(s) skipped")
    if not keys or not cols[keys[0]]:
        warn(f"{path}: no complete row, skipped")
        return None
    return cols


def scenario_plot(name, d, out):
    t = d["t"]
    fig, ax = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    for axis, c in zip("xyz", ("tab:blue", "tab:orange", "tab:green")):
        base = d["com_des_" + axis][0]
        ax[0].plot(t, [1e3 * (v - base) for v in d["com_" + axis]], color=c, label=f"CoM {axis} (truth)")
        ax[0].plot(t, [1e3 * (v - base) for v in d["com_des_" + axis]], "--", color=c, label=f"{axis} desired")
    ax[0].set_ylabel("CoM - start [mm]")
    ax[0].legend(ncol=3, fontsize=8)
    ax[0].set_title(f"{name}: ground truth (solid) against the controller's references (dashed)")
    ax[1].plot(t, d["fz_left"], label="left f_z (truth)")
    ax[1].plot(t, d["fz_right"], label="right f_z (truth)")
    ax[1].plot(t, d["cmd_fz_left"], "--", label="left f_z (QP)")
    ax[1].plot(t, d["cmd_fz_right"], "--", label="right f_z (QP)")
    if max(d["push_force"]) > 0:
        ax[1].plot(t, d["push_force"], ":", color="k", label="push [N]")
    ax[1].set_ylabel("force [N]")
    ax[1].legend(ncol=3, fontsize=8)
    ax[2].plot(t, [1e3 * v for v in d["cmd_cop_left_x"]], label="left CoP x (QP, sole)")
    ax[2].plot(t, [1e3 * v for v in d["cmd_cop_right_x"]], label="right CoP x (QP, sole)")
    ax[2].plot(t, [1e3 * v for v in d["cmd_cop_left_y"]], label="left CoP y (QP, sole)")
    ax[2].plot(t, [1e3 * v for v in d["cmd_cop_right_y"]], label="right CoP y (QP, sole)")
    ax[2].axhline(90, color="grey", lw=0.5)
    ax[2].axhline(-90, color="grey", lw=0.5)
    ax[2].set_ylabel("CoP [mm]")
    ax[2].legend(ncol=2, fontsize=8)
    for k in ("tau_l_knee", "tau_r_knee", "tau_l_ankle_pitch", "tau_r_ankle_pitch", "tau_l_hip_roll", "tau_r_hip_roll", "tau_torso_yaw"):
        ax[3].plot(t, d[k], label=k[4:])
    ax[3].set_ylabel("torque [N m]")
    ax[3].legend(ncol=4, fontsize=8)
    ax[4].plot(t, d["qp_iterations"], label="QP iterations (warm start)")
    ax[4].plot(t, d["qp_status"], label="QP status (0 optimal)")
    ax[4].set_ylabel("QP")
    ax[4].set_xlabel("t [s]")
    ax[4].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=90)
    plt.close(fig)


def sway_comparison(on, off, out):
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(on["t"], [1e3 * v for v in on["com_des_y"]], "k--", label="desired")
    ax[0].plot(on["t"], [1e3 * v for v in on["com_y"]], label="feedforward on")
    ax[0].plot(off["t"], [1e3 * v for v in off["com_y"]], label="feedforward off")
    ax[0].set_ylabel("CoM y [mm]")
    ax[0].legend(fontsize=8)
    ax[0].set_title("CoM sway +-5 cm at 0.5 Hz: same gains, feedforward (eqs. 12-13) on and off")
    ax[1].plot(on["t"], [1e3 * (a - b) for a, b in zip(on["com_y"], on["com_des_y"])], label="error, feedforward on")
    ax[1].plot(off["t"], [1e3 * (a - b) for a, b in zip(off["com_y"], off["com_des_y"])], label="error, feedforward off")
    ax[1].set_ylabel("CoM y error [mm]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "sway_feedforward.png", dpi=90)
    plt.close(fig)


def has_object(d):
    return "obj_z" in d and any(v != 0.0 for v in d.get("obj_des_z", []))


def exp_a_plot(on, off, out):
    """Paper Fig. 5: the object frame's height, desired and measured, and the error, with the
    feedforward off (top) and on (bottom), same gains."""
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for a, d, title in ((ax[0], off, "feedforward off"), (ax[1], on, "feedforward on")):
        t = d["t"]
        z0 = d["obj_des_z"][0]
        a.plot(t, [1e3 * (v - z0) for v in d["obj_des_z"]], "k", label="desired object z")
        a.plot(t, [1e3 * (v - z0) for v in d["obj_z"]], "r--", label="measured object z (truth)")
        a2 = a.twinx()
        a2.plot(t, [1e3 * (m - q) for m, q in zip(d["obj_z"], d["obj_des_z"])], "b", lw=0.8, label="error")
        a2.set_ylabel("error [mm]", color="b")
        a.set_ylabel("z - start [mm]")
        a.set_title(f"exp_a (paper Fig. 5): the object frame 25 cm up in 0.5 s, {title}")
        a.set_xlim(3.5, 6.5)
        a.legend(loc="upper left", fontsize=8)
    ax[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "exp_a.png", dpi=90)
    plt.close(fig)


def exp_b_plot(d, out):
    """Paper Fig. 6: the hands' vertical forces (what the object applies to them, truth) under
    the gamma steps, and the object's position error."""
    t = d["t"]
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    ax[0].plot(t, [-v for v in d["hand_fz_right"]], "r", label="right hand (truth)")
    ax[0].plot(t, [-v for v in d["hand_fz_left"]], "r--", label="left hand (truth)")
    ax[0].plot(t, [-v for v in d["cmd_hand_fz_right"]], "k:", lw=0.8, label="right, eq. (14)")
    ax[0].plot(t, [-v for v in d["cmd_hand_fz_left"]], "k-.", lw=0.8, label="left, eq. (14)")
    ax[0].set_ylabel("vertical load [N]")
    a2 = ax[0].twinx()
    a2.plot(t, d["gamma"], "g", lw=0.8)
    a2.set_ylabel("gamma", color="g")
    ax[0].legend(fontsize=8, loc="upper left")
    ax[0].set_title("exp_b (paper Fig. 6): 4 kg on the bar, gamma 0.5 / 0.25 / 0.5 / 0.75 as steps")
    for axis, c in zip("xyz", ("tab:blue", "tab:orange", "tab:green")):
        ax[1].plot(t, [1e3 * (m - q) for m, q in zip(d["obj_" + axis], d["obj_des_" + axis])], color=c, label=f"object {axis} error")
    ax[1].axhline(5, color="grey", lw=0.5)
    ax[1].axhline(-5, color="grey", lw=0.5)
    ax[1].set_ylabel("object error [mm]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "exp_b.png", dpi=90)
    plt.close(fig)


def exp_c_plot(d, out):
    """Paper Fig. 7: desired object, measured object and CoM on three axes; H_D on the CoM
    frame until 12.5 s after the start (15.5 s), then on the world."""
    t = d["t"]
    fig, ax = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    for a, axis in zip(ax, "xyz"):
        o0, c0 = d["obj_des_" + axis][0], d["com_" + axis][0]
        a.plot(t, [1e3 * (v - o0) for v in d["obj_des_" + axis]], "k", label="desired object")
        a.plot(t, [1e3 * (v - o0) for v in d["obj_" + axis]], "r--", label="measured object (truth)")
        a.plot(t, [1e3 * (v - c0) for v in d["com_" + axis]], "b", lw=0.8, label="CoM (truth)")
        a.axvline(15.5, color="grey", lw=0.5)
        a.set_ylabel(f"{axis} - start [mm]")
        a.legend(fontsize=8, ncol=3)
    ax[0].set_title("exp_c (paper Fig. 7): pushes at the pelvis; H_D on the CoM frame, on the world from the grey line")
    ax[3].plot(t, [1e3 * v for v in d["obj_err"]], "m", label="object error |truth - H_D|")
    ax[3].plot(t, d["push_force"], "k:", label="push [N]")
    ax[3].set_ylabel("mm / N")
    ax[3].set_xlabel("t [s]")
    ax[3].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "exp_c.png", dpi=90)
    plt.close(fig)


def object_plot(name, d, out):
    """Grasp, sweep, combined: the object against H_D, the hands' loads, the CoM."""
    t = d["t"]
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    # The object columns are 0 until the task starts: plot from there, relative to that pose.
    first = next((i for i, v in enumerate(d["obj_des_z"]) if v != 0.0), 0)
    t = t[first:]
    d = {k: v[first:] for k, v in d.items()}
    for axis, c in zip("xyz", ("tab:blue", "tab:orange", "tab:green")):
        base = d["obj_des_" + axis][0]
        ax[0].plot(t, [1e3 * (v - base) for v in d["obj_" + axis]], color=c, label=f"object {axis} (truth)")
        ax[0].plot(t, [1e3 * (v - base) for v in d["obj_des_" + axis]], "--", color=c, label=f"{axis} desired")
    ax[0].set_ylabel("object - start [mm]")
    ax[0].legend(ncol=3, fontsize=8)
    ax[0].set_title(f"{name}: the held object (truth) against H_D")
    ax[1].plot(t, [1e3 * v for v in d["obj_err"]], "m", label="object error")
    if name.startswith("grasp"):
        ax[1].plot(t, [1e3 * v for v in d["slip_right"]], label="right palm slip")
        ax[1].plot(t, [1e3 * v for v in d["slip_left"]], label="left palm slip")
    ax[1].set_ylabel("[mm]")
    ax[1].legend(fontsize=8)
    ax[2].plot(t, [-v for v in d["hand_fz_right"]], "r", label="right hand load (truth)")
    ax[2].plot(t, [-v for v in d["hand_fz_left"]], "r--", label="left hand load (truth)")
    base = d["com_des_y"][0]
    a2 = ax[2].twinx()
    a2.plot(t, [1e3 * (v - base) for v in d["com_y"]], "b", lw=0.8, label="CoM y (truth)")
    a2.plot(t, [1e3 * (v - base) for v in d["com_des_y"]], "b:", lw=0.8, label="CoM y desired")
    a2.set_ylabel("CoM y [mm]", color="b")
    ax[2].set_ylabel("vertical load [N]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize=8, loc="upper left")
    a2.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / f"{name}_object.png", dpi=90)
    plt.close(fig)


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print("usage: plot_scenarios.py OUT_DIR [LOG.csv ...]", file=sys.stderr)
        sys.exit(2)
    out = pathlib.Path(sys.argv[1])
    if not out.is_dir():
        warn(f"{out}: not a folder")
        sys.exit(2)
    paths = [out / n for n in sys.argv[2:]] if len(sys.argv) > 2 else sorted(out.glob("*.csv"))
    logs = {}
    failed = 0

    def attempt(what, plot, *a):
        nonlocal failed
        try:
            plot(*a)
            return True
        except (KeyError, ValueError, IndexError, ZeroDivisionError) as e:
            warn(f"{what}: cannot plot (column or value {e!r}), skipped")
        except OSError as e:
            warn(f"{what}: cannot save the plot ({e}), skipped")
        plt.close("all")
        failed += 1
        return False

    for p in paths:
        if p.stem.endswith("_search"):
            continue
        d = load(p)
        if d is None:
            failed += 1
            continue
        if not attempt(p, scenario_plot, p.stem, d, out):
            continue
        if has_object(d) and not attempt(p, object_plot, p.stem, d, out):
            continue
        logs[p.stem] = d
    if "sway_ff_on" in logs and "sway_ff_off" in logs:
        attempt("sway_feedforward.png", sway_comparison, logs["sway_ff_on"], logs["sway_ff_off"], out)
    if "exp_a_ff_on" in logs and "exp_a_ff_off" in logs:
        attempt("exp_a.png", exp_a_plot, logs["exp_a_ff_on"], logs["exp_a_ff_off"], out)
    if "exp_b" in logs:
        attempt("exp_b.png", exp_b_plot, logs["exp_b"], out)
    if "exp_c" in logs:
        attempt("exp_c.png", exp_c_plot, logs["exp_c"], out)
    print(f"plot_scenarios: {len(logs)} logs plotted in {out}" + (f"; {failed} skipped (see above)" if failed else ""))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
