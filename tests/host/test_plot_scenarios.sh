#!/usr/bin/env bash
# GIVEN a log folder with a good log, a log cut mid-row (a run stopped), a log cut inside its
# header, a non-numeric log and a binary file WHEN plot_scenarios.py plots it THEN it names every
# bad file on stderr, plots the good one and the complete rows of the cut one, exits 1 (some log
# skipped), and with only the good log named on the command line, plots only that and exits 0
# (issue 10 item 5: before, the cut row raised TypeError and nothing was plotted).
# Usage: test_plot_scenarios.sh WBC_SIM PLOT_SCENARIOS_PY
set -u
sim=$(realpath "$1")
script=$(realpath "$2")
py=/usr/bin/python3
if ! "$py" -c 'import matplotlib' 2>/dev/null; then
  # The script's own answer without matplotlib is part of its contract: exit 3, named.
  e=$(mktemp); "$py" "$script" /tmp >/dev/null 2>"$e"
  rc=$?
  [ "$rc" -eq 3 ] && grep -q "needs matplotlib" "$e" && { echo "PASS (no matplotlib: exit 3, named)"; exit 0; }
  echo "FAIL: no matplotlib, rc $rc"; exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
d=$tmp/logs
mkdir -p "$d"
fail=0
bad() { echo "FAIL $*"; fail=$((fail + 1)); }
# A real log (wbc_sim, 0.2 s of standing), and bad copies of it.
(cd "$tmp" && "$sim" --scenario stand --duration 0.2 --no-plots --out gen >gen.out 2>&1) || { echo "FAIL: wbc_sim did not write a log"; cat "$tmp/gen.out"; exit 1; }
cp "$tmp/gen/stand.csv" "$d/good.csv"
{ head -20 "$d/good.csv"; sed -n 21p "$d/good.csv" | head -c 25; } >"$d/cut.csv"  # cut mid-row, no line end
printf 't,com_x,com' >"$d/header_cut.csv"
{ head -5 "$d/good.csv"; sed -n 6p "$d/good.csv" | sed 's/^[^,]*,/abc,/'; } >"$d/text.csv"
head -c 300 /dev/urandom >"$d/binary.csv"

"$py" "$script" "$d" >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" -eq 1 ] || bad "all logs: rc $rc (want 1: some log skipped)"
grep -qF "cut.csv: 1 incomplete or non-numeric row(s) skipped" "$tmp/err" || bad "the cut row is not reported"
grep -qF "header_cut.csv: no header (cut short), skipped" "$tmp/err" || grep -qF "header_cut.csv: no complete row, skipped" "$tmp/err" ||
  bad "the log cut in its header is not reported"
grep -qF "text.csv: 1 incomplete or non-numeric row(s) skipped" "$tmp/err" || bad "the non-numeric row is not reported"
grep -qF "binary.csv" "$tmp/err" || bad "the binary file is not reported"
grep -q "Traceback" "$tmp/err" && bad "a traceback:" && sed 's/^/    | /' "$tmp/err" | head -20
pngs=$(cd "$d" && ls ./*.png 2>/dev/null | tr '\n' ' ')
case "$pngs" in *good*) ;; *) bad "good.csv was not plotted (pngs: $pngs)" ;; esac
case "$pngs" in *cut.png*) ;; *) bad "the complete rows of cut.csv were not plotted (pngs: $pngs)" ;; esac

rm -f "$d"/*.png
"$py" "$script" "$d" good.csv >"$tmp/out2" 2>"$tmp/err2"
rc=$?
pngs=$(cd "$d" && ls ./*.png 2>/dev/null | tr '\n' ' ')
[ "$rc" -eq 0 ] || { bad "only good.csv named: rc $rc"; sed 's/^/    | /' "$tmp/err2" | head; }
case "$pngs" in *cut*) bad "a log that was not named was plotted: $pngs" ;; esac
case "$pngs" in *good*) ;; *) bad "only good.csv named: not plotted ($pngs)" ;; esac

"$py" "$script" "$tmp/none" >/dev/null 2>"$tmp/err3"
rc=$?
[ "$rc" -eq 2 ] && grep -qF "not a folder" "$tmp/err3" || bad "a missing folder: rc $rc"

# plot_cop_chatter.py (docs/controller.md, "CoP chatter"): two push logs -> one PNG and each
# log's lateral CoP variation; a log without a push, a non-log and a missing one are named.
chatter="$(dirname "$script")/plot_cop_chatter.py"
(cd "$tmp" && "$sim" --scenario push --push-direction back --no-search --no-plots --duration 5.3 --out push >push.out 2>&1) ||
  bad "wbc_sim did not write a push log"
"$py" "$chatter" "$tmp/push/push_back.csv" "$tmp/push/push_back.csv" "$tmp/chatter.png" >"$tmp/c.out" 2>"$tmp/c.err"
rc=$?
[ "$rc" -eq 0 ] && [ -s "$tmp/chatter.png" ] && grep -q "lateral CoP total variation [0-9]* mm" "$tmp/c.out" ||
  { bad "plot_cop_chatter on two push logs: rc $rc"; sed 's/^/    | /' "$tmp/c.err" | head; }
"$py" "$chatter" "$d/good.csv" "$tmp/push/push_back.csv" "$tmp/c2.png" >/dev/null 2>"$tmp/c2.err"
rc=$?
[ "$rc" -eq 1 ] && grep -qF "good.csv: no push in this log" "$tmp/c2.err" || bad "plot_cop_chatter, a log without a push: rc $rc"
"$py" "$chatter" "$d/binary.csv" "$tmp/push/push_back.csv" "$tmp/c3.png" >/dev/null 2>"$tmp/c3.err"
rc=$?
[ "$rc" -eq 1 ] && grep -qF "binary.csv" "$tmp/c3.err" || bad "plot_cop_chatter, a binary file: rc $rc"
"$py" "$chatter" "$tmp/push/push_back.csv" >/dev/null 2>"$tmp/c4.err"
rc=$?
[ "$rc" -eq 2 ] && grep -qF "usage:" "$tmp/c4.err" || bad "plot_cop_chatter, one argument: rc $rc"
grep -q "Traceback" "$tmp"/c*.err && bad "plot_cop_chatter: a traceback"

if [ "$fail" -eq 0 ]; then echo "PASS: bad logs named and skipped, the rest plotted"; fi
[ "$fail" -eq 0 ]
