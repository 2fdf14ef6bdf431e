#!/usr/bin/env bash
# README "command 1": installs the dependencies, builds the host release, and runs the
# simulated experiments: wbc_sim runs the core balancing controller closed-loop on the Simbody
# TORO-like robot (1 kHz, ZOH, through the HAL; by default the realistic plant: drives, sensors,
# latency 1, the printed model-error profile, whole-body contact; --ideal for the ideal plant)
# in every scenario -- stand 30 s, CoM sway with
# the feedforward on and off, pushes from four sides with the largest survived impulse, single
# support; the dual-arm experiments -- prints a summary table and writes CSV logs, PNG plots and
# summary.txt into a fresh folder wbc_sim_out/run-DATE-TIME (wbc_sim_out/latest points to it).
#
#   bash scripts/run-main.sh [WBC_SIM OPTIONS...]     e.g. --quick, --scenario push, --ideal
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

banner() {
  echo
  echo "=================================================================================="
  echo "==== $*"
  echo "=================================================================================="
}

banner "install dependencies (Debian packages)"
bash scripts/install-deps.sh

banner "configure + build host-release (-O3 -DNDEBUG)"
cmake --preset host-release
cmake --build --preset host-release -j2 --target wbc_sim

banner "simulated experiments: build/host-release/host-sim/wbc_sim $*"
build/host-release/host-sim/wbc_sim "$@"
