#!/usr/bin/env bash
# GIVEN the board executable and the stand-alone joint emulator on the vcan buses
# WHEN the board runs its 1 kHz loop THEN it reaches joint-space hold with no frame lost,
# corrupted or misordered; and WHEN the emulator process is frozen (SIGSTOP: every joint falls
# silent at once) THEN the board drops into damping, and after SIGCONT re-enables and holds again.
# Correctness is asserted everywhere; timing (detection within 3 cycles of the freeze, no damping
# entry in the clean run) only on native vcan (WBC_VCAN_ENV=native), elsewhere it is printed.
# Loop period: 1 ms on native vcan; 10 ms in the VM (software-emulated, ~10x slower: two
# processes at 1 kHz do not keep time there), or WBC_BOARD_PERIOD_US. Runs last 3 s and 8 s.
#   test_vcan_board.sh WBC_BOARD WBC_JOINT_EMULATOR
set -uo pipefail
board=$1
emulator=$2
[ -n "${WBC_VCAN_IFACES:-}" ] || export WBC_VCAN_IFACES=wbcvcan0,wbcvcan1,wbcvcan2,wbcvcan3
env_name=${WBC_VCAN_ENV:-unknown}
timing=0
[ "$env_name" = native ] && [ "${WBC_VCAN_TIMING:-1}" != 0 ] && timing=1
for i in ${WBC_VCAN_IFACES//,/ }; do
  if [ ! -e "/sys/class/net/$i" ]; then
    echo "vcan board test: interface $i missing"
    [ "${WBC_VCAN_REQUIRED:-0}" = 1 ] && exit 1
    exit 77
  fi
done
period_us=${WBC_BOARD_PERIOD_US:-$([ "$env_name" = vm ] && echo 10000 || echo 1000)}
cycles() { echo $(($1 * 1000000 / period_us)); }  # cycles in $1 seconds
reenable=$(cycles 1)
reenable=$((reenable * 3 / 10))                    # re-enable after 0.3 s of healthy joints
echo "board test: environment $env_name, loop period ${period_us} us"
work=$(mktemp -d)
emu_pid=
trap '[ -n "$emu_pid" ] && { kill -TERM $emu_pid 2>/dev/null; wait $emu_pid 2>/dev/null; }; rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
value() { sed -n "s/^$2=//p" "$1" | head -1; }
expect_eq() { local v; v=$(value "$1" "$2"); [ "$v" = "$3" ] || fail "$1: $2=$v, expected $3"; }
expect_le() { local v; v=$(value "$1" "$2"); [ -n "$v" ] && [ "$v" -le "$3" ] || fail "$1: $2=$v, expected <= $3"; }
expect_ge() { local v; v=$(value "$1" "$2"); [ -n "$v" ] && [ "$v" -ge "$3" ] || fail "$1: $2=$v, expected >= $3"; }
no_bad_frames() {  # lost / corrupted / misordered / foreign frames: zero everywhere
  for k in crc_errors wrong_source malformed repeated reordered lost unknown_id socket_drops tx_failed; do expect_eq "$1" $k 0; done
}

start_emulator() {  # start_emulator LOG: a fresh emulator process, its counters start at 0
  "$emulator" --period-us "$period_us" > "$1" 2>&1 &
  emu_pid=$!
  for _ in $(seq 100); do grep -q ready "$1" && return 0; sleep 0.1; done
  cat "$1"
  fail "emulator did not start"
  exit 1
}
stop_emulator() {  # stop_emulator LOG
  kill -TERM $emu_pid
  wait $emu_pid
  emu_pid=
  echo "== emulator"
  cat "$1"
}

echo "== run 1 ($env_name): 3 s, clean, SCHED_FIFO 10 and mlockall requested"
start_emulator "$work/emulator1.log"
"$board" --cycles "$(cycles 3)" --period-us "$period_us" --auto-reenable-cycles "$reenable" --fifo 10 --lock-memory \
  --max-overruns 1000000 > "$work/clean.log" 2>&1
rc=$?
cat "$work/clean.log"
stop_emulator "$work/emulator1.log"
[ $rc -eq 0 ] || fail "board exit $rc"
expect_eq "$work/clean.log" model_joints 25
expect_eq "$work/clean.log" cycles "$(cycles 3)"
expect_ge "$work/clean.log" hold_entries 1
# The real-time settings: applied, or refused with a message that says why; never silently.
for setting in "SCHED_FIFO priority 10: " "mlockall: "; do
  grep -q "^wbc_board: .*$setting\|^$setting" "$work/clean.log" || fail "no report of '$setting' from the board"
done
[ "$(value "$work/clean.log" rt_fifo)" = yes ] && { grep -q "SCHED_FIFO priority 10: applied" "$work/clean.log" || fail "rt_fifo=yes but not reported applied"; }
[ "$(value "$work/clean.log" rt_fifo)" = no ] && { grep -q "SCHED_FIFO priority 10: refused (" "$work/clean.log" || fail "rt_fifo=no but no refusal message"; }
no_bad_frames "$work/clean.log"
for k in crc_errors malformed repeated reordered too_old lost send_failed socket_drops queue_overflows; do expect_eq "$work/emulator1.log" $k 0; done
if [ $timing = 1 ]; then
  expect_eq "$work/clean.log" final_mode holding
  expect_eq "$work/clean.log" damping_entries 0
  expect_le "$work/clean.log" first_hold_cycle 40
fi

echo "== run 2 ($env_name): 8 s, the joints freeze for 0.5 s after 2 s"
start_emulator "$work/emulator2.log"
"$board" --cycles "$(cycles 8)" --period-us "$period_us" --auto-reenable-cycles "$reenable" > "$work/freeze.log" 2>&1 &
board_pid=$!
sleep 2
kill -STOP $emu_pid
sleep 0.5
kill -CONT $emu_pid
wait $board_pid
rc=$?
cat "$work/freeze.log"
stop_emulator "$work/emulator2.log"
[ $rc -eq 0 ] || fail "board exit $rc"
expect_ge "$work/freeze.log" damping_entries 1
expect_ge "$work/freeze.log" stale_events 25
expect_ge "$work/freeze.log" reenables 1
expect_ge "$work/freeze.log" hold_entries 2  # held, damped through the freeze, re-enabled, held again
no_bad_frames "$work/freeze.log"
[ $timing = 1 ] && expect_eq "$work/freeze.log" final_mode holding
[ $timing = 1 ] && expect_le "$work/freeze.log" worst_detection_cycles 3
for k in crc_errors malformed repeated reordered too_old send_failed queue_overflows; do expect_eq "$work/emulator2.log" $k 0; done
# A frozen process's receive queues overflow: the commands the kernel dropped are the only losses.
drops=$(value "$work/emulator2.log" socket_drops)
expect_le "$work/emulator2.log" lost "${drops:-0}"
expect_ge "$work/emulator2.log" latch_events 25  # the freeze tripped every joint's watchdog
expect_ge "$work/emulator2.log" stale 1          # commands queued during the freeze were refused as too old
echo "board test ($env_name): $failures failure(s)"
[ $failures -eq 0 ]
