#!/usr/bin/env bash
# Measures the controller figures of docs/performance.md on this machine:
#   1. Google Benchmark medians (10 repetitions) of one full control step with balancing only
#      and with the dual-arm task active (holding a 4 kg object whose H_D moves), and of the
#      foot QP alone; both steps in the same run, so their ratio is not a load artefact;
#   2. instructions per step from callgrind (machine-load independent): the difference of
#      3000 and 1000 steps, divided by 2000, so start-up, model building and the grasp cancel;
#   3. from the same profiles, the instructions per stage (scripts/callgrind_stages.py).
# Needs a host-release build (cmake --preset host-release && cmake --build --preset host-release -j2),
# or with WBC_BENCH_BUILD=build/host-release-v3 the x86-64-v3 one (cmake --preset host-release-v3
# -DWBC_BUILD_BENCHMARKS=ON && cmake --build build/host-release-v3 -j2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
B=${WBC_BENCH_BUILD:-build/host-release}/bench  # WBC_BENCH_BUILD=build/host-release-v3: the x86-64-v3 build
for exe in wbc_bench_controller wbc_callgrind_controller; do
  [ -x "$B/$exe" ] || { echo "bench-controller: build it first ($B/$exe missing)" >&2; exit 1; }
done
echo "== load: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores, $(date -u +%FT%TZ)"
"$B/wbc_bench_controller" --benchmark_filter='BM_ControlStep$|BM_ControlStepDualArm|BM_DistributionQp' \
  --benchmark_repetitions=10 --benchmark_report_aggregates_only=true --benchmark_min_time=0.3 2>&1 |
  grep -E "Run on|median|^Benchmark|Load"
command -v valgrind >/dev/null || { echo "bench-controller: valgrind missing (scripts/install-deps.sh)" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
count() { # instructions of STEPS steps of MODE (empty if the run did not end normally)
  valgrind --tool=callgrind --callgrind-out-file="$out/$1.$2" "$B/wbc_callgrind_controller" "$1" "$2" >"$out/log" 2>&1 || return 0
  grep -q "Process terminating" "$out/log" && return 0
  awk '/refs:/ {gsub(",", "", $NF); print $NF}' "$out/log"
}
for mode in balance dual-arm; do
  i0=$(count "$mode" 1000); i1=$(count "$mode" 3000)
  if [ -z "$i0" ] || [ -z "$i1" ]; then
    # Debian 12's valgrind 3.19 stops with SIGILL on the VEX-encoded vmovq xmm, xmm that
    # -march=x86-64-v3 code contains: no instruction counts for that build.
    echo "== callgrind: could not run $B/wbc_callgrind_controller (valgrind: unsupported instruction?): no counts" >&2
    exit 0
  fi
  echo "== callgrind: $(( (i1 - i0) / 2000 )) instructions per control step ($mode)"
done
for mode in balance dual-arm; do
  echo "== per stage ($mode):"
  python3 scripts/callgrind_stages.py "$out/$mode.1000" 1000 "$out/$mode.3000" 3000
done
