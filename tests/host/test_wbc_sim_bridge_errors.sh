#!/usr/bin/env bash
# wbc_sim_bridge's bad input (docs/errors.md): every bad option named with its range before
# anything is built or opened (exit 2, nothing on stdout), a plant of another robot refused
# (exit 4), missing CAN interfaces named (exit 1). Needs no vcan.
#   test_wbc_sim_bridge_errors.sh WBC_SIM_BRIDGE TORO_URDF
set -u
bridge=$1
toro=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
pass=0
# refused NAME WANT_RC TEXT ARGS...: exit WANT_RC, TEXT on stderr, nothing on stdout
refused() {
  local name=$1 want_rc=$2 want=$3
  shift 3
  "$bridge" "$@" > "$tmp/out" 2> "$tmp/err"
  local rc=$?
  if [ $rc -eq "$want_rc" ] && grep -qF -- "$want" "$tmp/err" && [ ! -s "$tmp/out" ]; then
    echo "PASS $name"
    pass=$((pass + 1))
  else
    echo "FAIL $name: exit $rc (want $want_rc), stderr:"
    sed 's/^/    | /' "$tmp/err" | head -5
    [ -s "$tmp/out" ] && echo "    stdout not empty"
    fail=$((fail + 1))
  fi
}
refused "duration 0" 2 "--duration '0': out of range; must be in [0.01, 86400] s" --duration 0
refused "duration text" 2 "--duration 'abc': not a finite decimal number" --duration abc
refused "push direction" 2 "--push '1:up:75:0.2': direction 'up' must be front, back, left or right" --push 1:up:75:0.2
refused "push fields" 2 "--push '1:front:75': must be AT:DIR:FORCE:DURATION" --push 1:front:75
refused "push force" 2 "--push FORCE '9000': out of range; must be in [0, 5000] N" --push 1:front:9000:0.2
refused "push before the gantry" 2 "--push at 0.1 s for 0.2 s must lie between the gantry's release (0.5 s) and the end (10 s)" --push 0.1:front:75:0.2
refused "push after the end" 2 "must lie between the gantry's release" --push 9.9:front:75:0.2 --duration 10
refused "fault node" 2 "--fault 'drop:99:1': node '99' must be a joint 0..24, imu, ft_left or ft_right" --fault drop:99:1
refused "fault kind" 2 "--fault 'explode:3:1': kind 'explode' must be drop, corrupt, delay or duplicate" --fault explode:3:1
refused "fault cycles" 2 "--fault CYCLES '-2': out of range" --fault drop:3:1:-2
refused "ifaces count" 2 "--ifaces 'a,b': needs 4 interfaces (one per joint bus)" --ifaces a,b
refused "ifaces long" 2 "an interface name has at most 15" --ifaces a,b,c,abcdefghijklmnopq
refused "mode" 2 "--mode 'fast': must be lockstep or realtime" --mode fast
refused "gantry" 2 "--gantry 20 s must be shorter than --duration 10 s" --gantry 20 --duration 10
refused "latency" 2 "--latency '51': out of range" --latency 51
refused "drives" 2 "--drives 'foo': unknown drive model; one of ideal, realistic" --drives foo
refused "sensors" 2 "--sensors 'x': unknown sensor profile; one of ideal, realistic" --sensors x
refused "model error" 2 "--model-error '-3': one of none, realistic, or a seed 0..4294967295" --model-error -3
refused "push-at empty body" 2 "--push-at ':1': the body (a link of the URDF) is empty" --push-at :1
refused "push-at height" 2 "--push-at HEIGHT '9': out of range; must be in [0, 3] m" --push-at torso:9
refused "push-at unknown link" 2 "push body 'nosuch': the URDF" --push-at nosuch --ifaces nosuch0,nosuch1,nosuch2,nosuch3
refused "unknown option" 2 "unknown option '--bogus'" --bogus
refused "missing value" 2 "option --csv needs a value" --csv
refused "csv empty" 2 "--csv '': an empty file name" --csv ""
sed "0,/<mass value=\"3.5\"\/>/s//<mass value=\"3500\"\/>/" "$toro" > "$tmp/heavy.urdf"
refused "plant of another robot" 4 "is not the robot compiled into the firmware" --plant-urdf "$tmp/heavy.urdf"
refused "plant URDF missing" 4 "the plant's URDF is rejected: $tmp/none.urdf: cannot open file" --plant-urdf "$tmp/none.urdf"
refused "no such interfaces" 1 "cannot open the CAN interfaces nosuch0,nosuch1,nosuch2,nosuch3" --ifaces nosuch0,nosuch1,nosuch2,nosuch3
# --plant-differs: the difference is printed, then it goes on (to the interfaces here)
"$bridge" --plant-urdf "$tmp/heavy.urdf" --plant-differs --ifaces nosuch0,nosuch1,nosuch2,nosuch3 > "$tmp/out" 2> "$tmp/err"
rc=$?
if [ $rc -eq 1 ] && grep -q "model error (--plant-differs): body 'l_shank' mass: 3500 kg in the plant's URDF" "$tmp/err"; then
  echo "PASS plant-differs prints the difference"
  pass=$((pass + 1))
else
  echo "FAIL plant-differs: exit $rc"
  sed 's/^/    | /' "$tmp/err" | head -5
  fail=$((fail + 1))
fi
"$bridge" --help > "$tmp/out" 2>&1 && grep -q -- '--mode M' "$tmp/out" && { echo "PASS --help"; pass=$((pass + 1)); } || { echo "FAIL --help"; fail=$((fail + 1)); }
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
