#!/usr/bin/env python3
"""PNG plots of wbc_sim's CSV logs: CoM (truth, desired, estimate), foot normal forces and CoPs
(truth and the controller's QP wrenches), joint torques, QP status and iterations.

    python3 scripts/plot_scenarios.py OUT_DIR      (wbc_sim calls it after a run)
"""
import csv
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}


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


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_scenarios.py OUT_DIR")
    out = pathlib.Path(sys.argv[1])
    logs = {}
    for p in sorted(out.glob("*.csv")):
        if p.stem.endswith("_search"):
            continue
        d = load(p)
        if d is None:
            print(f"plot_scenarios: {p} is empty, skipped")
            continue
        logs[p.stem] = d
        scenario_plot(p.stem, d, out)
    if "sway_ff_on" in logs and "sway_ff_off" in logs:
        sway_comparison(logs["sway_ff_on"], logs["sway_ff_off"], out)
    print(f"plot_scenarios: {len(logs)} plots in {out}")


if __name__ == "__main__":
    main()
