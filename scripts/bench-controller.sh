#!/usr/bin/env bash
# Measures the controller figures of docs/performance.md on this machine:
#   1. Google Benchmark medians (10 repetitions) of one full control step with balancing only
#      and with the dual-arm task active (holding a 4 kg object whose H_D moves), and of the
#      foot QP alone; both steps in the same run, so their ratio is not a load artefact;
#   2. instructions per step from callgrind (machine-load independent): the difference of
#      3000 and 1000 steps, divided by 2000, so start-up, model building and the grasp cancel.
# Needs a host-release build (cmake --preset host-release && cmake --build --preset host-release -j2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
B=build/host-release/bench
for exe in wbc_bench_controller wbc_callgrind_controller; do
  [ -x "$B/$exe" ] || { echo "bench-controller: build host-release first ($B/$exe missing)" >&2; exit 1; }
done
echo "== load: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores, $(date -u +%FT%TZ)"
"$B/wbc_bench_controller" --benchmark_filter='BM_ControlStep$|BM_ControlStepDualArm|BM_DistributionQp' \
  --benchmark_repetitions=10 --benchmark_report_aggregates_only=true --benchmark_min_time=0.3 2>&1 |
  grep -E "Run on|median|^Benchmark|Load"
command -v valgrind >/dev/null || { echo "bench-controller: valgrind missing (scripts/install-deps.sh)" >&2; exit 1; }
count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$B/wbc_callgrind_controller" "$1" "$2" 2>&1 |
          awk '/refs:/ {gsub(",", "", $NF); print $NF}'; }
for mode in balance dual-arm; do
  i0=$(count "$mode" 1000); i1=$(count "$mode" 3000)
  echo "== callgrind: $(( (i1 - i0) / 2000 )) instructions per control step ($mode)"
done
