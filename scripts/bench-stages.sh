#!/usr/bin/env bash
# Instructions per stage of the control step (callgrind inclusive costs of the stage functions
# as called from the step, scripts/stage_costs.py), balancing only and with the dual-arm task:
#   valgrind --tool=callgrind wbc_callgrind_controller balance|dual-arm 2000
# Needs a host-release build of wbc_callgrind_controller. Profiles are left in $OUT (default /tmp).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
B=build/host-release/bench
OUT=${OUT:-/tmp}
[ -x "$B/wbc_callgrind_controller" ] || { echo "bench-stages: build host-release first" >&2; exit 1; }
for mode in balance dual-arm; do
  valgrind --tool=callgrind --callgrind-out-file="$OUT/wbc_stages_$mode.out" "$B/wbc_callgrind_controller" "$mode" 2000 \
    >/dev/null 2>&1
  echo "== $mode: instructions per step"
  python3 scripts/stage_costs.py "$OUT/wbc_stages_$mode.out" 2000
done
