#!/usr/bin/env bash
# fuzz-run.sh - a bounded libFuzzer session over every frame decoder (fuzz/targets/).
#
#   scripts/fuzz-run.sh [--time SEC] [--merge] [--build-dir DIR] [TARGET...]
#
# Builds fuzz/ stand-alone with clang (-fsanitize=fuzzer,address,undefined) in DIR (default
# build/fuzz), then runs each target for SEC seconds (default 20) starting from the saved corpus
# fuzz/corpus/<target>/. New inputs go to DIR/corpus/<target>/ (the repository is not touched)
# unless --merge is given: then they are minimised into fuzz/corpus/<target>/ (-merge=1).
# A crash, leak, sanitizer report or broken invariant fails the run; the input that did it is
# kept in DIR/artifacts/. Exit status: 0 all targets clean, 1 a target failed, 2 usage/build.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TIME=20
MERGE=0
BUILD=$ROOT/build/fuzz
TARGETS=()
while [ $# -gt 0 ]; do
  case $1 in
    --time) TIME=$2; shift 2 ;;
    --merge) MERGE=1; shift ;;
    --build-dir) BUILD=$(realpath -m "$2"); shift 2 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz-run: unknown option $1" >&2; exit 2 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(state_decoder command_decoder error_frame engine_stream emulator_bus sensor_decoder)
command -v clang++ >/dev/null || { echo "fuzz-run: clang++ missing (scripts/install-deps.sh)" >&2; exit 2; }

cmake -S "$ROOT/fuzz" -B "$BUILD" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null || exit 2
cmake --build "$BUILD" -j2 || exit 2

failed=0
mkdir -p "$BUILD/artifacts"
for t in "${TARGETS[@]}"; do
  seeds=$ROOT/fuzz/corpus/$t
  work=$BUILD/corpus/$t
  mkdir -p "$work" "$seeds"
  echo "== fuzz_$t: ${TIME}s from $(find "$seeds" -type f | wc -l) saved inputs"
  # -timeout: one input may take 5 s at most; -rss_limit_mb: bounded memory; ASan leak check on.
  "$BUILD/fuzz_$t" -max_total_time="$TIME" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$BUILD/artifacts/$t-" "$work" "$seeds" > "$BUILD/$t.log" 2>&1
  rc=$?
  grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::new_units_added|stat::peak_rss_mb)" "$BUILD/$t.log" | sed 's/^/   /'
  if [ $rc -ne 0 ]; then
    echo "   FAILED (exit $rc); see $BUILD/$t.log and $BUILD/artifacts/"
    grep -E "ERROR|SUMMARY|abort|Test unit written" "$BUILD/$t.log" | head -5 | sed 's/^/   /'
    failed=1
    continue
  fi
  if [ $MERGE = 1 ]; then
    "$BUILD/fuzz_$t" -merge=1 "$seeds" "$work" > "$BUILD/$t.merge.log" 2>&1 || { echo "   merge failed"; failed=1; }
    echo "   corpus now $(find "$seeds" -type f | wc -l) inputs"
  fi
done
[ $failed -eq 0 ] && echo "fuzz-run: all ${#TARGETS[@]} targets clean" || echo "fuzz-run: FAILED"
exit $failed
