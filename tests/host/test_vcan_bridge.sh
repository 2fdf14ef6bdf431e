#!/usr/bin/env bash
# The firmware in the loop (docs/firmware.md, "The bridge"): wbc_board, unchanged, on real vcan
# against wbc_sim_bridge (the Simbody plant as the robot's 25 joint drives, IMU and F/T sensors),
# in lockstep. Every frame counter is asserted: no frame lost, corrupted, misordered, missing or
# extra, on either side.
#
#   test_vcan_bridge.sh push   BRIDGE BOARD WBC_SIM OUTDIR
#       GIVEN the plant held until 0.3 s (the firmware starts, holds, hands over at 0.3 s) WHEN the
#       robot stands 10 s, is pushed 15 N s from the front (75 N, 0.2 s) and then from the left
#       THEN it survives both (no fall, no sole slides > 5 mm or tilts > 0.02 rad, no damping) and
#       its true CoM trace matches the in-process wbc_sim run of the same scenario within 1 mm
#       (OUTDIR/push_com.png plots both); the in-process log is OUTDIR/reference (made here if
#       missing; scripts/test-all.sh makes it natively before the VM starts)
#   test_vcan_bridge.sh faults BRIDGE BOARD OUTDIR
#       the board's first cycle stalled 600 ms: the bridge absorbs the late sets and stays in
#       phase; a joint's frames dropped for 2 cycles: it keeps balancing; a joint silenced, or the IMU's
#       frames corrupted: every joint in damping within 3 cycles, a controlled damping collapse
#   test_vcan_bridge.sh dualarm BRIDGE BOARD OUTDIR
#       experiment B's start: the firmware takes the bar (4 kg payload), lifts it 8 cm and steps
#       the load share to 0.25: bar held, true share 0.24..0.32 (in-process: 0.286), no fault
#   test_vcan_bridge.sh aarch64 BRIDGE BOARD_AARCH64 BROKER OUTDIR
#       the cross-compiled aarch64 wbc_board under qemu-aarch64 (its CAN sockets opened by the
#       native wbc_can_broker: qemu-user refuses the CAN socket options) balances 5 s
#   test_vcan_bridge.sh realtime BRIDGE BOARD OUTDIR
#       the plant at wall-clock pace, the firmware on its own timer: on native vcan it balances
#       3 s with no overrun; in the VM (which cannot keep 1 kHz) the firmware at 10 ms starts,
#       finds every node and holds the held plant
#   test_vcan_bridge.sh harder BRIDGE BOARD OUTDIR
#       the harder plant over CAN (realistic drives and sensors, model error "realistic", whole-
#       body contact, latency 1; the board told its F/T sensors weigh the feet): the robot stands
#       and takes a 15 N s push from the front at 4 s: no fall, no damping, no contact other than
#       the soles, no sole slides > 5 mm or tilts > 0.02 rad, every frame once and in order
#   test_vcan_bridge.sh reference WBC_SIM OUTDIR
#       only the in-process reference of the push case (no vcan needed; natively it takes
#       seconds, in the VM minutes)
# Exit 77 (skipped) without the interfaces, unless WBC_VCAN_REQUIRED=1 (then 1).
set -uo pipefail
mode=$1
shift
reference() {  # reference WBC_SIM OUTDIR: made anew unless newer than the wbc_sim binary
  if [ -f "$2/reference/push_front.csv" ] && [ "$2/reference/push_front.csv" -nt "$1" ]; then return 0; fi
  echo "== the in-process reference (wbc_sim, the same plant and controller)"
  mkdir -p "$2"
  "$1" --ideal --scenario push --push-direction front --push-start 10 --push2 left:13.5 --duration 16.8 --no-search --no-plots \
    --out "$2/reference" --force > "$2/reference.log" 2>&1 || { cat "$2/reference.log"; echo "FAIL: the in-process reference run failed"; return 1; }
}
if [ "$mode" = reference ]; then
  reference "$1" "$2"
  exit
fi
[ -n "${WBC_VCAN_IFACES:-}" ] || export WBC_VCAN_IFACES=wbcvcan0,wbcvcan1,wbcvcan2,wbcvcan3
for i in ${WBC_VCAN_IFACES//,/ }; do
  if [ ! -e "/sys/class/net/$i" ]; then
    echo "vcan bridge test: interface $i missing"
    [ "${WBC_VCAN_REQUIRED:-0}" = 1 ] && exit 1
    exit 77
  fi
done
echo "vcan bridge test ($mode): environment ${WBC_VCAN_ENV:-unknown}, interfaces $WBC_VCAN_IFACES"
failures=0
export MPLCONFIGDIR=${MPLCONFIGDIR:-$(mktemp -d)}  # matplotlib in the VM: no writable home
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
value() { sed -n "s/^$2=//p" "$1" | head -1; }
expect_eq() { local v; v=$(value "$1" "$2"); [ "$v" = "$3" ] || fail "$(basename "$1"): $2=$v, expected $3"; }
expect_le_f() { local v; v=$(value "$1" "$2"); awk -v v="$v" -v m="$3" 'BEGIN { exit !(v != "" && v + 0 <= m + 0) }' || fail "$(basename "$1"): $2=$v, expected <= $3"; }
clean_bridge() {  # clean_bridge BRIDGE_OUT: the bridge got every command frame, once, in order
  for k in extra_command_frames crc_errors malformed repeated reordered lost stale send_failed queue_overflows firmware_silent; do
    expect_eq "$1" $k 0
  done
}
clean_wire() {  # clean_wire BRIDGE_OUT BOARD_OUT: both sides saw every frame, once, in order
  clean_bridge "$1"
  for k in crc_errors wrong_source malformed repeated reordered lost unknown_id socket_drops tx_failed lockstep_rejected lockstep_timeouts; do
    expect_eq "$2" $k 0
  done
}

# run NAME SECONDS BOARD_ARGS BRIDGE_ARGS...: the bridge and the board side by side; OUT/NAME.*
run() {
  local name=$1 secs=$2 board_cmd=$3
  shift 3
  local end_ms
  end_ms=$(awk -v s="$secs" 'BEGIN { printf "%d", s * 1000 + 0.5 }')
  "$bridge" --duration "$secs" --gantry 0.3 --startup-timeout 300 --csv "$out/$name.csv" "$@" > "$out/$name.bridge.out" 2> "$out/$name.bridge.err" &
  local bp=$!
  # shellcheck disable=SC2086  # board_cmd is a word list (a qemu prefix and the binary)
  $board_cmd --clock lockstep --at 300:balance --at "$end_ms":stop > "$out/$name.board.out" 2> "$out/$name.board.err"
  local brc=$?
  wait $bp
  local rc=$?
  echo "== $name: board exit $brc, bridge exit $rc"
  grep -v ': t = ' "$out/$name.bridge.err"
  grep -E 'FAULT|balance:|damping|stop' "$out/$name.board.err" | head -8
  [ $brc -eq 0 ] || { fail "$name: the board exited $brc"; tail -20 "$out/$name.board.err"; }
  [ $rc -eq 0 ] || fail "$name: the bridge exited $rc"
  grep -E '^(fell|first_all_damping_cycle|sole_slip_max_m|sole_tilt_max_rad|wall_time_s)=' "$out/$name.bridge.out" | tr '\n' ' '
  echo
}

case $mode in
  push)
    bridge=$1 board=$2 wbc_sim=$3 out=$4
    mkdir -p "$out"
    reference "$wbc_sim" "$out" || exit 1
    # Bridge time = plant time + 0.3 s (the gantry).
    run push 17.1 "$board" --push 10.3:front:75:0.2 --push 13.8:left:75:0.2
    clean_wire "$out/push.bridge.out" "$out/push.board.out"
    expect_eq "$out/push.bridge.out" fell 0
    expect_eq "$out/push.bridge.out" first_all_damping_cycle -1
    expect_le_f "$out/push.bridge.out" sole_slip_max_m 0.005
    expect_le_f "$out/push.bridge.out" sole_tilt_max_rad 0.02
    # The tolerance: the protocol's quantisation (0.01 N m torque, 1 mrad/s velocity, 1 urad
    # position, 2.5 mm/s^2 acceleration) moves the CoM by micrometres; 1 mm leaves room for
    # the push transients (measured: 0.03 mm) and still catches a one-cycle latency (> 1 mm).
    /usr/bin/python3 "$(dirname "$0")/compare_bridge_log.py" "$out/push.csv" "$out/reference/push_front.csv" 0.001 0 "$out/push_com.png" ||
      fail "the CoM over CAN differs from the in-process run by more than 1 mm"
    ;;
  faults)
    bridge=$1 board=$2 out=$3
    mkdir -p "$out"
    # Joint 3 (left knee) is node 4 of bus 0. Faults start at bridge time 0.5 s (cycle 500),
    # 0.2 s after the handover.
    # The board's first cycle also stalls 600 ms (--stall 0:600, a cold start as under
    # qemu-user): the bridge publishes periods meanwhile, the board answers them after the set
    # that made contact, and the bridge must absorb those sets (startup_catchup_frames, one set
    # of 4 at least) instead of counting them as extra or taking each set one period late.
    run drop 0.8 "$board --stall 0:600" --fault drop:3:0.5:2
    clean_bridge "$out/drop.bridge.out"
    c=$(value "$out/drop.bridge.out" startup_catchup_frames)
    [ -n "$c" ] && [ "$c" -ge 4 ] || fail "drop: startup_catchup_frames=$c after a 600 ms first cycle, expected >= 4"
    echo "drop: the board counted $(value "$out/drop.board.out" lost) lost and $(value "$out/drop.board.out" held_cycles) held joint frame(s)"
    expect_eq "$out/drop.bridge.out" fell 0
    expect_eq "$out/drop.bridge.out" first_all_damping_cycle -1
    grep -q FAULT "$out/drop.board.err" && fail "drop: the board faulted on a 2-cycle gap"
    for f in "silence:--fault drop:3:0.5" "corrupt_imu:--fault corrupt:imu:0.5:0:77"; do
      name=${f%%:*}
      # shellcheck disable=SC2086
      run "$name" 0.8 "$board" ${f#*:}
      d=$(value "$out/$name.bridge.out" first_all_damping_cycle)
      if [ -z "$d" ] || [ "$d" -lt 500 ] || [ "$d" -gt 503 ]; then
        fail "$name: every joint in damping at cycle $d; expected within 3 cycles of the fault at 500"
      else
        echo "$name: every joint in damping $((d - 500)) cycle(s) after the fault"
      fi
      grep -q FAULT "$out/$name.board.err" || fail "$name: the board did not log the fault"
      # A controlled collapse: damped joints, logged, never a crash of either side.
      tail -1 "$out/$name.csv" | awk -F, '{ exit !($16 == 25) }' || fail "$name: the log's last row does not show 25 joints in damping"
    done
    ;;
  aarch64)
    bridge=$1 board=$2 broker=$3 out=$4
    mkdir -p "$out"
    qemu=$(command -v qemu-aarch64-static || command -v qemu-aarch64) || { fail "no qemu-aarch64(-static)"; exit 1; }
    [ -x "$board" ] || { fail "$board missing: build the aarch64-linux preset first (scripts/test-all.sh does, before this stage)"; exit 1; }
    sockdir=$(mktemp -d)  # not on the repository's file system: the VM's 9p cannot hold sockets
    sock="$sockdir/broker.sock"
    "$broker" --socket "$sock" > "$out/broker.log" 2>&1 &
    kp=$!
    for _ in $(seq 100); do [ -S "$sock" ] && break; sleep 0.1; done
    [ -S "$sock" ] || { cat "$out/broker.log"; fail "the CAN broker did not start"; exit 1; }
    export WBC_CAN_BROKER=$sock
    run aarch64 5.3 "$qemu -L /usr/aarch64-linux-gnu $board"
    unset WBC_CAN_BROKER
    kill $kp 2> /dev/null
    wait $kp 2> /dev/null
    rm -rf "$sockdir"
    clean_wire "$out/aarch64.bridge.out" "$out/aarch64.board.out"
    expect_eq "$out/aarch64.bridge.out" fell 0
    expect_eq "$out/aarch64.bridge.out" first_all_damping_cycle -1
    expect_le_f "$out/aarch64.bridge.out" sole_slip_max_m 0.005
    ;;
  dualarm)
    # Experiment B's start over CAN: the bar (1 kg, 4 kg payload) in the hands, the firmware
    # takes it (approach, grasp with the bar's model, lift 8 cm) and steps the load share to
    # 0.25, all by its own timed commands, as the in-process exp_b script does (plant time =
    # bridge time - 0.3 s; the step comes 0.1 s after the lift instead of 2.6 s, to keep the
    # VM run short).
    bridge=$1 board=$2 out=$3
    mkdir -p "$out"
    grasp=$("$bridge" --scenario exp_b --print-grasp) || { fail "--print-grasp failed"; exit 1; }
    echo "the firmware's grasp command: $grasp"
    run dualarm 5.8 "$board --at 301:approach --at 900:$grasp --at 1500:object:0,0,0.08,1.2 --at 2800:loadshare:0.25,0" --scenario exp_b
    clean_wire "$out/dualarm.bridge.out" "$out/dualarm.board.out"
    expect_eq "$out/dualarm.bridge.out" fell 0
    expect_eq "$out/dualarm.bridge.out" first_all_damping_cycle -1
    expect_eq "$out/dualarm.bridge.out" bar_grasped_at_end 1
    expect_le_f "$out/dualarm.bridge.out" sole_slip_max_m 0.005
    grep -q FAULT "$out/dualarm.board.err" && fail "dualarm: the board faulted"
    grep -qi refused "$out/dualarm.board.err" && fail "dualarm: the firmware refused a command"
    # The true load share (right hand's part of the bar's weight) 2-3 s after the step to 0.25
    # (in-process exp_b: 28.6 %, the eq. (14) share moved by the grasp's internal moment), and
    # the bar lifted 8 cm (its height at 1.0 s against the end).
    awk -F, 'NR > 1 && $1 >= 4.5 && $1 <= 5.5 && ($19 + $20) < -1 { s += $19 / ($19 + $20); n++ }
             NR > 1 && $1 <= 1.0 { z0 = $18 } NR > 1 { z1 = $18 }
             END { printf "dualarm: load share %.3f over %d rows (target 0.25), bar lifted %.1f mm\n", n ? s / n : -1, n, (z1 - z0) * 1e3;
                   exit !(n > 100 && s / n >= 0.24 && s / n <= 0.32 && z1 - z0 >= 0.07 && z1 - z0 <= 0.09) }' "$out/dualarm.csv" ||
      fail "dualarm: the load share or the lift is not what the firmware commanded"
    ;;
  harder)
    bridge=$1 board=$2 out=$3
    mkdir -p "$out"
    run harder 6.3 "$board --ft-sees-foot-mass" --drives realistic --sensors realistic --model-error realistic \
      --whole-body-contact --latency 1 --push 4.3:front:75:0.2
    grep -q 'DELIBERATELY DIFFERS' "$out/harder.bridge.err" || fail "harder: the model-error profile was not printed"
    clean_wire "$out/harder.bridge.out" "$out/harder.board.out"
    expect_eq "$out/harder.bridge.out" fell 0
    expect_eq "$out/harder.bridge.out" first_all_damping_cycle -1
    expect_eq "$out/harder.bridge.out" non_sole_contact_cycles 0
    expect_le_f "$out/harder.bridge.out" sole_slip_max_m 0.005
    expect_le_f "$out/harder.bridge.out" sole_tilt_max_rad 0.02
    ;;
  realtime)
    bridge=$1 board=$2 out=$3
    mkdir -p "$out"
    if [ "${WBC_VCAN_ENV:-}" = native ]; then
      # The plant at wall-clock pace, the firmware on its own 1 kHz timer: it balances 3 s.
      "$bridge" --mode realtime --duration 3.3 --gantry 0.3 --csv "$out/realtime.csv" > "$out/realtime.bridge.out" 2> "$out/realtime.bridge.err" &
      bp=$!
      "$board" --at 300:balance --at 3300:stop > "$out/realtime.board.out" 2> "$out/realtime.board.err"
      brc=$?
    else
      # Where the machine cannot keep 1 kHz (the VM): the plant held throughout, the firmware at
      # 10 ms, which starts, finds every node (answered on arrival, no time frames) and holds.
      "$bridge" --mode realtime --duration 3 --gantry 2.99 --watchdog-period 0.01 > "$out/realtime.bridge.out" 2> "$out/realtime.bridge.err" &
      bp=$!
      "$board" --period-us 10000 --max-overruns 1000000 --at 2500:stop > "$out/realtime.board.out" 2> "$out/realtime.board.err"
      brc=$?
    fi
    wait $bp
    rc=$?
    echo "== realtime: board exit $brc, bridge exit $rc"
    grep -E 'startup|holding|balance:|FAULT|stop' "$out/realtime.board.err" | head -8
    grep -E '^(realtime_overruns|realtime_skipped_periods|real_time_factor|commands_accepted|fell)=' "$out/realtime.bridge.out" | tr '\n' ' '
    echo
    [ $brc -eq 0 ] || fail "realtime: the board exited $brc"
    [ $rc -eq 0 ] || fail "realtime: the bridge exited $rc"
    for k in crc_errors malformed repeated reordered send_failed queue_overflows; do expect_eq "$out/realtime.bridge.out" $k 0; done
    grep -q 'holding the posture' "$out/realtime.board.err" || fail "realtime: the firmware never held (its nodes were not all answered)"
    if [ "${WBC_VCAN_ENV:-}" = native ]; then
      grep -q FAULT "$out/realtime.board.err" && fail "realtime: the firmware faulted"
      expect_eq "$out/realtime.bridge.out" fell 0
      expect_eq "$out/realtime.bridge.out" first_all_damping_cycle -1
      expect_eq "$out/realtime.bridge.out" realtime_overruns 0
    fi
    ;;
  *)
    echo "usage: test_vcan_bridge.sh push|faults|dualarm|aarch64|harder|realtime|reference ..."
    exit 2
    ;;
esac
[ $failures -eq 0 ] && echo "PASS" || echo "$failures failure(s)"
[ $failures -eq 0 ]
