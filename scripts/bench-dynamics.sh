#!/usr/bin/env bash
# Measures the dynamics figures of docs/performance.md on this machine:
#   1. Google Benchmark medians (10 repetitions) of each algorithm and of the whole update;
#   2. instructions per whole update from callgrind (machine-load independent): the difference
#      of 1000 and 0 evaluations, divided by 1000, so start-up and model building cancel.
# Needs a host-release build (cmake --preset host-release && cmake --build --preset host-release -j2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
B=build/host-release/bench
[ -x "$B/wbc_bench_dynamics" ] || { echo "build host-release first" >&2; exit 1; }
echo "== load: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
"$B/wbc_bench_dynamics" --benchmark_repetitions=10 --benchmark_report_aggregates_only=true \
  --benchmark_min_time=0.2 2>&1 | grep -E "Run on|median|^Benchmark|Load"
count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$B/wbc_callgrind_dynamics" "$1" 2>&1 |
          awk '/refs:/ {gsub(",", "", $NF); print $NF}'; }
i0=$(count 0); i1=$(count 1000)
echo "== callgrind: $(( (i1 - i0) / 1000 )) instructions per whole dynamics update"
