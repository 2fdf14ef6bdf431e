#!/usr/bin/env bash
# Instructions per foot-QP solve (callgrind, machine-load independent), docs/performance.md:
#   - the controller's QP at quiet standing: the inclusive cost of ActiveSetQp::solve and of
#     WrenchDistribution::solve (problem set-up + solve) inside wbc_callgrind_controller balance,
#     (3000 - 1000 steps) / 2000;
#   - the saturated pair and the walking-like sequence of bench/qp_problems.hpp, cold and warm,
#     (3000 - 1000 solves) / 2000.
# Needs a host-release build of wbc_callgrind_controller and wbc_callgrind_qp.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
B=build/host-release/bench
for exe in wbc_callgrind_qp wbc_callgrind_controller; do
  [ -x "$B/$exe" ] || { echo "bench-qp: build host-release first ($B/$exe missing)" >&2; exit 1; }
done
# Instructions of a run inside the functions matching $1 (callgrind --toggle-collect, inclusive)
# ("none": the whole run).
count() { local t=(); [ "$1" = none ] || t=(--toggle-collect="$1")
          valgrind --tool=callgrind --callgrind-out-file=/dev/null "${t[@]}" "${@:2}" 2>&1 |
          awk '/refs:/ {gsub(",", "", $NF); print $NF}'; }
for f in 'wbc::qp::ActiveSetQp<*>::solve(*' 'wbc::control::WrenchDistribution<*>::solve(*'; do
  i0=$(count "$f" "$B/wbc_callgrind_controller" balance 1000); i1=$(count "$f" "$B/wbc_callgrind_controller" balance 3000)
  echo "== quiet standing (controller, balance): $(( (i1 - i0) / 2000 )) instructions per step in $f"
done
for mode in sat-cold sat-warm seq-cold seq-warm; do
  i0=$(count none "$B/wbc_callgrind_qp" "$mode" 1000)
  i1=$(count none "$B/wbc_callgrind_qp" "$mode" 3000)
  echo "== $mode: $(( (i1 - i0) / 2000 )) instructions per solve"
done
