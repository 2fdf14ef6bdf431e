#!/usr/bin/env bash
# README "command 1": installs the dependencies, builds the host release, and runs the dynamics
# demo (model summary and timings of the whole-body dynamics update) and its benchmark.
#
#   bash scripts/run-main.sh [BENCHMARK ARGS...]   e.g. --benchmark_filter=ComputeAllTerms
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
cmake --build --preset host-release -j2

banner "dynamics demo: build/host-release/tools/wbc_dynamics_demo"
build/host-release/tools/wbc_dynamics_demo

banner "benchmark: build/host-release/bench/wbc_bench_dynamics (Google Benchmark)"
build/host-release/bench/wbc_bench_dynamics "$@"

banner "done"
echo "This issue delivers the controller core's dynamics (demo and benchmark above)."
echo "The Simbody humanoid simulator that runs the controller (host-sim/) comes in a later issue."
