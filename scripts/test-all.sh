#!/usr/bin/env bash
# README "command 2": installs the dependencies, then builds and tests every target.
#
#   bash scripts/test-all.sh
#
# Stages (each printed with a banner and its time; a failed stage does not stop the others):
#   install-deps   scripts/install-deps.sh (Debian packages; a no-op when all are present)
#   host-debug     configure + build + ctest, ASan + UBSan
#   host-release   configure + build + ctest, -O3 -DNDEBUG
#   host-release-v3  the core and HAL tests built with -march=x86-64-v3 (AVX2, FMA): the numeric
#                  results must hold with fused multiply-adds and 4-wide vectors too
#   host-tsan      ThreadSanitizer build of the controller mailbox's two-thread test only (ctest -L
#                  tsan; a producer thread posting while the consumer steps), about 2 min
#   aarch64-linux  configure + build + ctest, the tests run under qemu-aarch64 (qemu-user)
#   armhf-linux    configure + build + ctest, the tests run under qemu-arm (qemu-user)
#   cortex-m7      configure + build (the POST_BUILD symbol check fails the build if an image
#                  links a real allocator or exception machinery) + ctest under qemu-system-arm
#   vcan           the SocketCAN tests (ctest -L vcan) on real vcan: native where the kernel has
#                  it, otherwise in a small qemu VM (scripts/vcan-run.sh); among them the firmware
#                  in the loop (wbc_board against wbc_sim_bridge; its aarch64 case needs the
#                  aarch64-linux stage's wbc_board)
#   fuzz           libFuzzer targets (clang, ASan + UBSan): saved corpus + a short bounded session
#
# Environment: WBC_FRESH=1 reconfigures every preset from scratch (cmake --fresh);
#              WBC_STAGES="cortex-m7 armhf-linux" runs only the named stages (for local use).
# Exit status: 0 only if every stage passed. The last line is "N passed, N failed" (stages).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

JOBS=2  # the machines have 2 cores

# ---- stage table: one line per stage, "name  command..." (a later stage is one more line) --
STAGES=(
  "install-deps   bash scripts/install-deps.sh"
  "host-debug     preset_stage host-debug"
  "host-release   preset_stage host-release"
  "host-release-v3 preset_stage host-release-v3"
  "host-tsan      preset_stage host-tsan"
  "aarch64-linux  preset_stage aarch64-linux"
  "armhf-linux    preset_stage armhf-linux"
  "cortex-m7      preset_stage cortex-m7"
  "vcan           vcan_stage"
  "fuzz           bash scripts/fuzz-run.sh --time 20"
)

# ---- helpers ---------------------------------------------------------------------------------
now() { date +%s; }
fmt_secs() { printf '%dm%02ds' $(($1 / 60)) $(($1 % 60)); }

step() { # step LABEL COMMAND...: one timed sub-step of a stage
  local label=$1
  shift
  local t0
  t0=$(now)
  echo "---- ${CURRENT_STAGE}: ${label}: $*"
  "$@"
  local rc=$?
  echo "---- ${CURRENT_STAGE}: ${label}: $([ $rc -eq 0 ] && echo ok || echo "FAILED (exit $rc)") in $(fmt_secs $(($(now) - t0)))"
  return $rc
}

preset_stage() { # configure + build + test one CMake preset
  local preset=$1
  local fresh=()
  [ "${WBC_FRESH:-0}" = 1 ] && fresh=(--fresh)
  step configure cmake --preset "$preset" "${fresh[@]}" || return 1
  step build cmake --build --preset "$preset" -j"$JOBS" || return 1
  step test ctest --preset "$preset" --output-on-failure || return 1
}

vcan_stage() { # the SocketCAN tests (ctest -L vcan) via scripts/vcan-run.sh: native vcan where the
  # kernel has it, else a small qemu VM; on the host-release build (configured here if missing)
  [ -f build/host-release/CMakeCache.txt ] || step configure cmake --preset host-release || return 1
  # The in-process reference of the firmware-in-the-loop push test, natively (seconds; the VM
  # would take minutes): tests/host/test_vcan_bridge.sh.
  step build cmake --build build/host-release -j"$JOBS" || return 1
  step bridge-reference bash tests/host/test_vcan_bridge.sh reference build/host-release/host-sim/wbc_sim build/host-release/bridge_runs || return 1
  step vcan bash scripts/vcan-run.sh --build-dir build/host-release
}

# ---- run -------------------------------------------------------------------------------------
results=()
passed=0
failed=0
total_t0=$(now)
n=${#STAGES[@]}
i=0
if [ -n "${WBC_STAGES:-}" ]; then
  selected=()
  for entry in "${STAGES[@]}"; do
    read -r name _ <<<"$entry"
    case " $WBC_STAGES " in *" $name "*) selected+=("$entry") ;; esac
  done
  STAGES=("${selected[@]}")
  n=${#STAGES[@]}
fi
for entry in "${STAGES[@]}"; do
  i=$((i + 1))
  read -r name cmd <<<"$entry"
  CURRENT_STAGE=$name
  echo
  echo "=================================================================================="
  echo "==== [$i/$n] $name: $cmd"
  echo "=================================================================================="
  t0=$(now)
  # shellcheck disable=SC2086  # cmd is a word list from the table above
  ( eval "$cmd" )
  rc=$?
  dt=$(($(now) - t0))
  if [ $rc -eq 0 ]; then
    passed=$((passed + 1))
    verdict=PASS
  else
    failed=$((failed + 1))
    verdict=FAIL
  fi
  line=$(printf '%-5s %-15s %8s' "$verdict" "$name" "$(fmt_secs $dt)")
  [ $rc -eq 0 ] || line="$line  (exit $rc)"
  results+=("$line")
  echo "==== [$i/$n] $name: $verdict in $(fmt_secs $dt)"
done

echo
echo "=================================================================================="
echo "==== summary ($(fmt_secs $(($(now) - total_t0))) in all)"
for line in "${results[@]}"; do
  echo "  $line"
done
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
