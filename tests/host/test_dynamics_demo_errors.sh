#!/usr/bin/env bash
# GIVEN URDFs with an unreadable or invalid mass WHEN wbc_dynamics_demo loads them THEN it exits 1
# with a message naming the file and the link (before issue 10 it printed "mass 72.900 kg", rc 0).
# Usage: test_dynamics_demo_errors.sh DEMO TORO_URDF
set -u
demo=$1 toro=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check NAME EXPECTED_RC EXPECTED_TEXT CMD...
  local name=$1 want_rc=$2 want=$3
  shift 3
  "$@" >"$tmp/out" 2>&1
  local rc=$?
  if [ "$rc" -eq "$want_rc" ] && grep -qF -- "$want" "$tmp/out"; then
    echo "PASS $name: rc $rc: $(grep -F -- "$want" "$tmp/out" | head -1)"
  else
    echo "FAIL $name: rc $rc (want $want_rc), output:"; sed 's/^/    /' "$tmp/out" | head -5
    fail=$((fail + 1))
  fi
}
for v in nan abc 3,5 0 -3.5; do
  # the first <mass value="3.5"/> of the file is l_shank's
  sed "0,/<mass value=\"3.5\"\/>/s//<mass value=\"$v\"\/>/" "$toro" >"$tmp/shank_$v.urdf"
  check "shank mass '$v'" 1 "shank_$v.urdf: link 'l_shank':" "$demo" "$tmp/shank_$v.urdf"
done
sed '0,/<origin xyz="0 0 -0.16" rpy="0 0 0"\/>/s//<origin xyz="0 0 x" rpy="0 0 0"\/>/' "$toro" >"$tmp/origin.urdf"
check "inertial origin '0 0 x'" 1 "origin.urdf: link 'l_shank': <inertial origin xyz> '0 0 x'" "$demo" "$tmp/origin.urdf"
check "missing file" 1 "wbc_dynamics_demo: error: $tmp/none.urdf: cannot open file" "$demo" "$tmp/none.urdf"
check "two arguments" 2 "usage: wbc_dynamics_demo" "$demo" a b
check "--help" 0 "usage: wbc_dynamics_demo" "$demo" --help
# (The valid model's run is not repeated here: its 20 000 timed evaluations take a minute and a
# half under the sanitizers; test_urdf_loader checks that the same file loads bit-identically.)
echo "$fail failed"
[ "$fail" -eq 0 ]
