#!/usr/bin/env bash
# GIVEN an --out folder name with quotes and shell commands WHEN wbc_sim runs and plots THEN no
# shell ever interprets it: no file PWNED appears, and the folder is created under its literal
# name (issue 10 item 4: the name went unescaped into system()).
# Usage: test_wbc_sim_no_shell.sh WBC_SIM
set -u
sim=$(realpath "$1")
[ -x "$sim" ] || { echo "FAIL: no executable $1"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
fail=0
n=0
plots=0  # with matplotlib the plot script must have run (argument vector, no shell) and drawn
/usr/bin/python3 -c 'import matplotlib' 2>/dev/null && plots=1
for out in "q'; touch PWNED; echo '" 'q"; touch PWNED; echo "' 'q$(touch PWNED)' 'q`touch PWNED`' "q; touch PWNED"; do
  n=$((n + 1))
  "$sim" --scenario stand --duration 0.05 --out "$out" >"log$n" 2>&1
  rc=$?
  if [ -n "$(find "$tmp" -name 'PWNED*' -print -quit)" ]; then
    echo "FAIL --out '$out': a shell ran the injected command (PWNED exists), wbc_sim rc $rc"
    fail=$((fail + 1))
    find "$tmp" -name 'PWNED*' -delete
  elif [ ! -d "$out" ]; then
    echo "FAIL --out '$out': no folder of that literal name (rc $rc):"; tail -3 "log$n"
    fail=$((fail + 1))
  elif [ "$plots" = 1 ] && [ ! -s "$out/stand.png" ]; then
    echo "FAIL --out '$out': the plot script did not write $out/stand.png (rc $rc):"; tail -3 "log$n"
    fail=$((fail + 1))
  else
    echo "PASS --out '$out': no injection, folder created literally, plotted (rc $rc)"
  fi
done
echo "$fail failed"
[ "$fail" -eq 0 ]
