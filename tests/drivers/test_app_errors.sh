#!/usr/bin/env bash
# GIVEN bad command lines WHEN wbc_board or wbc_joint_emulator start THEN each exits 2 with a
# message naming the bad option and its valid range, before opening anything; --help exits 0
# (issue 10 items 7 and 8: they printed only the usage or nothing, --help exited 2, and
# --kp inf, --kd inf, a 23-digit --cycles and 5 interfaces were accepted).
# Usage: test_app_errors.sh WBC_BOARD WBC_JOINT_EMULATOR
set -u
board=$1 emulator=$2
out=$(mktemp)
trap 'rm -f "$out"' EXIT
unset WBC_VCAN_IFACES
fail=0
pass=0
check() {  # check WANT_RC WANT_TEXT CMD...
  local want_rc=$1 want=$2
  shift 2
  timeout 20 "$@" >"$out" 2>&1
  local rc=$?
  if [ "$rc" -eq "$want_rc" ] && grep -qF -- "$want" "$out"; then
    pass=$((pass + 1))
    echo "PASS $(basename "$1") ${*:2}: rc $rc: $(grep -F -- "$want" "$out" | head -1)"
  else
    fail=$((fail + 1))
    echo "FAIL $(basename "$1") ${*:2}: rc $rc (want $want_rc and '$want'):"
    sed 's/^/    /' "$out" | head -4
  fi
}
B="wbc_board: "
check 0 "usage: wbc_board" "$board" --help
check 0 "usage: wbc_board" "$board" -h
check 2 "${B}--kp 'inf': not a finite decimal number; must be in [0, 10000] N m/rad" "$board" --kp inf
check 2 "${B}--kd 'inf': not a finite decimal number; must be in [0, 50] N m s/rad" "$board" --kd inf
check 2 "${B}--kp 'nan'" "$board" --kp nan
check 2 "${B}--kd '-1': out of range; must be in [0, 50]" "$board" --kd -1
check 2 "${B}--cycles '12345678901234567890123': out of range; must be an integer in [0, 1000000000000]" \
  "$board" --cycles 12345678901234567890123
check 2 "${B}--cycles '1e3': not an integer" "$board" --cycles 1e3
check 2 "${B}--period-us '0x10': not an integer; must be an integer in [100, 100000] us" "$board" --period-us 0x10
check 2 "${B}--period-us '0': out of range" "$board" --period-us 0
check 2 "${B}--fifo '100': out of range; must be an integer in [0, 99]" "$board" --fifo 100
check 2 "${B}--cpu '2.5': not an integer" "$board" --cpu 2.5
check 2 "${B}--max-overruns '-1': out of range" "$board" --max-overruns -1
check 2 "${B}--auto-reenable-cycles ' 5': not an integer" "$board" --auto-reenable-cycles " 5"
check 2 "${B}--ifaces 'a,b,c,d,e': 5 interfaces given; the robot has exactly 4 joint buses" "$board" --ifaces a,b,c,d,e
check 2 "${B}--ifaces 'a,b,c': 3 interfaces given" "$board" --ifaces a,b,c
check 2 "${B}--ifaces 'a,b,c,interface-name-too-long': name 'interface-name-too-long' has 23 characters; an interface name has at most 15" \
  "$board" --ifaces a,b,c,interface-name-too-long
check 2 "${B}--ifaces 'a,,c,d': empty name" "$board" --ifaces a,,c,d
check 2 "${B}unknown option '--kpp'" "$board" --kpp 3
check 2 "${B}unexpected argument 'can0'" "$board" can0
check 2 "${B}option --cycles needs a value" "$board" --cycles
check 2 "${B}WBC_VCAN_IFACES: 2 interfaces" env WBC_VCAN_IFACES=x0,x1 "$board" --cycles 1
check 1 "${B}no network interface 'nosuchcan0'" "$board" --ifaces nosuchcan0,nosuchcan1,nosuchcan2,nosuchcan3 --cycles 1
E="wbc_joint_emulator: "
check 0 "usage: wbc_joint_emulator" "$emulator" --help
check 2 "${E}--nodes entry 1 '9': out of range; must be an integer in [1, 8] joints" "$emulator" --nodes 9
check 2 "${E}--nodes entry 2 'x': not an integer" "$emulator" --nodes 6,x
check 2 "${E}--nodes '6,6,7,6,6': 5 entries for 4 interfaces" "$emulator" --nodes 6,6,7,6,6
check 2 "${E}--duration-s '-1': out of range; must be in [0, 10000000] s" "$emulator" --duration-s -1
check 2 "${E}--duration-s 'inf': not a finite decimal number" "$emulator" --duration-s inf
check 2 "${E}--period-us '5': out of range; must be an integer in [100, 100000] us" "$emulator" --period-us 5
check 2 "${E}--ifaces 'a,b,c,d,e,f,g,h,i': 9 names; at most 8" "$emulator" --ifaces a,b,c,d,e,f,g,h,i
check 2 "${E}option --ifaces needs a value" "$emulator" --ifaces
check 2 "${E}unknown option '--node'" "$emulator" --node 6
check 1 "${E}no network interface 'nosuchcan0'" "$emulator" --ifaces nosuchcan0 --duration-s 0.1
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
