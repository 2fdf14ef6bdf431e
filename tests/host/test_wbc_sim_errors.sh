#!/usr/bin/env bash
# wbc_sim's error behaviour (docs/errors.md, issue 10 items 2, 3, 5, 6). Before issue 10 every
# case here failed: bad numbers were truncated or accepted (--latency 2.9 -> 2, 0x10 -> 16),
# --duration 1e7 died of bad_alloc after the banner and the output folder, a push run too short
# for its push reported success, a plant of another robot ran ("balanced"), a full disk and
# stdout on /dev/full gave rc 0, SIGTERM cut the log mid-row and lost the summary, and a re-run
# overwrote the folder silently.
#
# Usage: test_wbc_sim_errors.sh WBC_SIM TORO_URDF [smoke]
#   smoke: only the cases that simulate nothing or 50 ms (under the sanitizers)
set -u
sim=$(realpath "$1")
toro=$(realpath "$2")
mode=${3:-full}
[ -x "$sim" ] || { echo "FAIL: no executable $1"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
pass=0
ok() { echo "PASS $*"; pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }
show() { sed 's/^/    | /' "$1" | head -"${2:-6}"; }

# run NAME: a fresh empty working folder $tmp/NAME; sets rc, leaves out/err in it.
run() {
  local name=$1
  shift
  rm -rf "${tmp:?}/$name"
  mkdir -p "$tmp/$name"
  (cd "$tmp/$name" && "$sim" "$@" >out 2>err)
  rc=$?
  wd=$tmp/$name
}

# refused NAME WANT_RC TEXT ARGS...: exit WANT_RC, TEXT on stderr, nothing on stdout (no
# banner), nothing created (no --out folder o, no wbc_sim_out).
out_arg=(--out o)
refused() {
  local name=$1 want_rc=$2 want=$3
  shift 3
  run "$name" "${out_arg[@]}" "$@"
  if [ "$rc" -ne "$want_rc" ]; then
    bad "$name: rc $rc (want $want_rc)"; show "$wd/err"
  elif ! grep -qF -- "$want" "$wd/err"; then
    bad "$name: stderr lacks '$want':"; show "$wd/err"
  elif [ -s "$wd/out" ]; then
    bad "$name: printed on stdout (a banner before the check?):"; show "$wd/out"
  elif [ -e "$wd/o" ] || [ -e "$wd/wbc_sim_out" ]; then
    bad "$name: created an output folder before refusing"
  else
    ok "$name: rc $rc: $(grep -F -- "$want" "$wd/err" | head -1)"
  fi
}

# ---- item 6: strict numbers, checked before anything is created -------------------------------
refused "duration 1e300" 2 "--duration '1e300': out of range; must be in [0.001, 86400] s" --duration 1e300
refused "duration 1e7" 2 "--duration '1e7': out of range; must be in [0.001, 86400] s" --duration 1e7
refused "duration 0" 2 "--duration '0': out of range" --duration 0
refused "duration inf" 2 "--duration 'inf': not a finite decimal number" --duration inf
refused "duration 1,5" 2 "--duration '1,5': not a finite decimal number" --duration 1,5
refused "cop-rate-weight -1" 2 "--cop-rate-weight '-1': out of range; must be in [0, 100] 1/(N m)^2" --cop-rate-weight -1
refused "cop-rate-weight nan" 2 "--cop-rate-weight 'nan': not a finite decimal number" --cop-rate-weight nan
refused "cop-rate-weight missing" 2 "--cop-rate-weight" --cop-rate-weight
refused "latency 2.9" 2 "--latency '2.9': not an integer; must be an integer in [0, 50] control cycles" --latency 2.9
refused "latency 0x10" 2 "--latency '0x10': not an integer" --latency 0x10
refused "latency 1e10" 2 "--latency '1e10': not an integer" --latency 1e10
refused "latency 51" 2 "--latency '51': out of range; must be an integer in [0, 50] control cycles" --latency 51
refused "latency 99999999999999999999" 2 "--latency '99999999999999999999': out of range" --latency 99999999999999999999
refused "drives bogus" 2 "--drives 'bogus': unknown drive model; one of ideal, realistic" --drives bogus
refused "drives empty" 2 "--drives '': unknown drive model" --drives ""
refused "push-force nan" 2 "--push-force 'nan': not a finite decimal number; must be in [0, 5000] N" --push-force nan
refused "push-at unknown link" 2 "push_body 'no_such_link': the URDF" --scenario push --push-at no_such_link
refused "push-at empty link" 2 "--push-at ':1.3': must be BODY[:HEIGHT_M]" --scenario push --push-at :1.3
refused "push-at height 4" 2 "--push-at '4': out of range; must be in [0, 3] m" --scenario push --push-at torso:4
refused "push-at height abc" 2 "--push-at 'abc': not a finite decimal number" --scenario push --push-at torso:abc
refused "log-every 0" 2 "--log-every '0': out of range; must be an integer in [1, 1000000] control cycles" --log-every 0
refused "scenario walk" 2 "--scenario 'walk': unknown scenario" --scenario walk
refused "push-direction up" 2 "--push-direction 'up': unknown direction" --push-direction up
refused "unknown option" 2 "unknown option '--kpp'" --kpp 3
refused "positional" 2 "unexpected argument 'stand'" stand
refused "missing value" 2 "option --duration needs a value" --duration
refused "sensors perfect" 2 "--sensors 'perfect': unknown sensor profile; one of ideal, realistic" --sensors perfect
refused "sensors empty" 2 "--sensors '': unknown sensor profile" --sensors ""
refused "model-error -1" 2 "--model-error '-1': one of none, realistic, or a seed 0..4294967295" --model-error -1
refused "model-error 4294967296" 2 "--model-error '4294967296': one of none, realistic, or a seed" --model-error 4294967296
refused "model-error 1.5" 2 "--model-error '1.5': one of none, realistic, or a seed" --model-error 1.5
refused "model-error huge" 2 "--model-error 'huge': one of none, realistic, or a seed" --model-error huge
refused "model-error missing value" 2 "option --model-error needs a value" --model-error
out_arg=()
refused "force without out" 2 "--force needs --out" --scenario stand --force
out_arg=(--out o)
refused "empty out" 2 "--out '': an empty folder name" --out ""

# ---- item 3: a run too short for its planned events; shorter than a control period -----------
refused "push duration 1" 2 "--duration 1: too short for push_front: its planned event 'the CoM's return to its set-point, judged 3 s after the push' (at 5.2 s) would not happen; give --duration 5.201 or more" \
  --scenario push --push-direction front --duration 1
refused "duration 1e-9" 2 "--duration '1e-9': out of range; must be in [0.001, 86400] s" --scenario push --duration 1e-9
refused "push-duration 1e-300" 2 "--push-duration '1e-300': out of range; must be in [0.001, 2] s" --scenario push --push-duration 1e-300
refused "single 5 s" 2 "its planned event 'the right foot lifted 5 cm' (from 4.2 s to 5.2 s)" --scenario single --duration 5
refused "exp_b 2 s" 2 "its planned event 'gamma step to" --scenario exp_b --duration 2
refused "exp_c 20 s" 2 "give --duration 25.5 or more" --scenario exp_c --duration 20
refused "grasp 12 s" 2 "its planned event 'release the grasp' (at 12 s)" --scenario grasp --duration 12

# ---- item 2: the plant's URDF must be the controller's robot --------------------------------------
shank() {  # shank MASS FILE: the robot with l_shank's mass (the first <mass value="3.5"/>) replaced
  sed "0,/<mass value=\"3.5\"\/>/s//<mass value=\"$1\"\/>/" "$toro" >"$2"
}
shank 3500 "$tmp/heavy.urdf"
refused "plant 3500 kg shank" 4 "wbc_sim: the plant's URDF $tmp/heavy.urdf is not the robot compiled into the controller (its model was generated at build time from $toro)" \
  --scenario stand --duration 0.05 --plant-urdf "$tmp/heavy.urdf"
refused "plant 3500 kg shank: the difference" 4 "body 'l_shank' mass: 3500 kg in the plant's URDF, 3.5 kg in the controller's model" \
  --scenario stand --duration 0.05 --plant-urdf "$tmp/heavy.urdf"
for v in nan 0 -3.5 abc; do
  shank "$v" "$tmp/shank_$v.urdf"
  refused "plant shank mass '$v'" 4 "the plant's URDF is rejected: $tmp/shank_$v.urdf: link 'l_shank':" \
    --scenario stand --duration 0.05 --plant-urdf "$tmp/shank_$v.urdf"
done
refused "plant shank mass nan, --plant-differs" 4 "link 'l_shank': <mass value> 'nan' is not a finite decimal number" \
  --scenario stand --duration 0.05 --plant-urdf "$tmp/shank_nan.urdf" --plant-differs
refused "plant URDF missing" 4 "the plant's URDF is rejected: $tmp/none.urdf: cannot open file" --plant-urdf "$tmp/none.urdf"

# A declared difference runs, and says so in the banner, the summary and summary.txt.
shank 3.6 "$tmp/shank_3.6.urdf"
run differs --scenario stand --duration 0.05 --no-plots --out o --plant-urdf "$tmp/shank_3.6.urdf" --plant-differs
note="DELIBERATELY DIFFERS from the controller's model (--plant-differs): 1 difference(s): body 'l_shank' mass: 3.6 kg"
if [ "$rc" -eq 0 ] && [ "$(grep -cF -- "$note" "$wd/out")" -eq 2 ] && grep -qF -- "$note" "$wd/o/summary.txt"; then
  ok "declared plant difference: rc 0, printed in the banner, the summary and summary.txt"
else
  bad "declared plant difference: rc $rc:"; show "$wd/out" 12; show "$wd/err"
fi

# A model-error profile is a declared difference: it runs, prints every perturbed link in the
# banner and summary.txt, and the summary says so; --plant-differs is not needed. A plant URDF of
# another robot is still refused with it (the profile declares only itself).
run model-error --scenario stand --duration 0.05 --no-plots --out o --model-error 7 --sensors realistic
note="DELIBERATELY DIFFERS (--model-error 7: 28 links perturbed"
if [ "$rc" -eq 0 ] && grep -qF -- "$note" "$wd/out" && grep -qF "model error 'realistic, seed 7' (seed 7" "$wd/o/summary.txt" &&
  grep -qE "^  torso +mass  17.000 -> " "$wd/o/summary.txt" && grep -qF "sensors: realistic" "$wd/out"; then
  ok "--model-error 7 --sensors realistic: rc 0, the profile printed per link, the summary notes it"
else
  bad "--model-error 7: rc $rc:"; show "$wd/out" 40; show "$wd/err"
fi
refused "model error with another robot's URDF" 4 "wbc_sim: the plant's URDF $tmp/heavy.urdf is not the robot compiled into the controller" \
  --scenario stand --duration 0.05 --plant-urdf "$tmp/heavy.urdf" --model-error realistic

# ---- item 5: stdout that cannot be written ---------------------------------------------------
wd=$tmp/stdout-full
mkdir -p "$wd"
(cd "$wd" && "$sim" --scenario stand --duration 0.05 --no-plots --out o >/dev/full 2>err)
rc=$?
if [ "$rc" -ne 0 ] && grep -qF "wbc_sim: cannot write to stdout: No space left on device" "$wd/err"; then
  ok "stdout on /dev/full: rc $rc, named"
else
  bad "stdout on /dev/full: rc $rc:"; show "$wd/err"
fi
(cd "$wd" && "$sim" --help >/dev/full 2>err)
rc=$?
if [ "$rc" -ne 0 ]; then ok "--help on /dev/full: rc $rc"; else bad "--help on /dev/full: rc 0"; fi
run help --help
if [ "$rc" -eq 0 ] && grep -qF "usage: wbc_sim" "$wd/out"; then ok "--help: rc 0, usage on stdout"; else bad "--help: rc $rc"; fi

# ---- the default plant is the realistic one; --ideal the ideal one; options apply on top --------
plant_banner() {  # plant_banner NAME WANT... -- ARGS...: a 0.05 s stand's banner has every WANT line
  local name=$1 wants=() a
  shift
  while [ "$1" != -- ]; do wants+=("$1"); shift; done
  shift
  (cd "$wd" && rm -rf pb && "$sim" --scenario stand --duration 0.05 --no-plots --out pb "$@" >pb.out 2>pb.err)
  local rc=$? miss=""
  for a in "${wants[@]}"; do grep -qF -- "$a" "$wd/pb.out" || miss="$miss [$a]"; done
  if [ "$rc" -eq 0 ] && [ -z "$miss" ]; then ok "$name: rc 0, the banner says so"; else bad "$name: rc $rc, missing$miss"; show "$wd/pb.out"; fi
}
plant_banner "default plant" "plant profile: realistic" "ground contact: the whole body" "sensors: realistic" "latency 1 cycles" \
  "DELIBERATELY DIFFERS" "drives: realistic" --
plant_banner "--ideal" "plant profile: ideal" "ground contact: the soles only" "sensors: ideal, latency 0 cycles" "model error: none" -- --ideal
plant_banner "--ideal --drives realistic --latency 2" "plant profile: ideal" "drives: realistic" "sensors: ideal, latency 2 cycles" \
  "model error: none" -- --ideal --drives realistic --latency 2
plant_banner "default with --model-error none" "plant profile: realistic" "model error: none" "drives: realistic" -- --model-error none
if grep -qF "drives: realistic" <(cd "$wd" && rm -rf pb && "$sim" --ideal --scenario stand --duration 0.05 --no-plots --out pb 2>/dev/null); then
  bad "--ideal still has realistic drives"
else
  ok "--ideal: ideal drives"
fi

# ---- item 5: output folders: a fresh run folder each time, or a refused non-empty --out ---------
run folders --scenario stand --duration 0.05 --no-plots
first=$(readlink "$wd/wbc_sim_out/latest")
(cd "$wd" && "$sim" --scenario stand --duration 0.05 --no-plots >out2 2>err2)
rc2=$?
second=$(readlink "$wd/wbc_sim_out/latest")
if [ "$rc" -eq 0 ] && [ "$rc2" -eq 0 ] && [ -n "$first" ] && [ "$first" != "$second" ] && [ -s "$wd/wbc_sim_out/$first/stand.csv" ] &&
  [ -s "$wd/wbc_sim_out/$second/stand.csv" ] && [ -s "$wd/wbc_sim_out/$second/summary.txt" ] &&
  grep -qF "output: wbc_sim_out/$second (a fresh run folder; wbc_sim_out/latest points to it)" "$wd/out2"; then
  ok "default output: two runs, two fresh run folders ($first, $second), latest -> the second"
else
  bad "default output: rc $rc/$rc2, latest '$first' then '$second':"; show "$wd/out2"; ls -lR "$wd/wbc_sim_out" | head
fi
mkdir -p "$wd/mine" && echo keep >"$wd/mine/notes.txt" && printf 't,x\n0,1\n' >"$wd/mine/sway_ff_on.csv"
(cd "$wd" && "$sim" --scenario stand --duration 0.05 --no-plots --out mine >out3 2>err3)
rc=$?
if [ "$rc" -eq 2 ] && grep -qF "wbc_sim: --out 'mine': the folder is not empty (2 entries" "$wd/err3" && [ ! -e "$wd/mine/stand.csv" ] &&
  [ ! -s "$wd/out3" ]; then
  ok "--out a non-empty folder: refused, rc 2, nothing written"
else
  bad "--out a non-empty folder: rc $rc:"; show "$wd/err3"
fi
plots=0
/usr/bin/python3 -c 'import matplotlib' 2>/dev/null && plots=1
noplot=--no-plots
[ "$plots" = 1 ] && noplot=
# shellcheck disable=SC2086
(cd "$wd" && "$sim" --scenario stand --duration 0.05 $noplot --out mine --force >out4 2>err4)
rc=$?
if [ "$rc" -eq 0 ] && grep -qF "output: mine (NOT EMPTY (2 entries): writing into it (--force)" "$wd/out4" && [ -s "$wd/mine/stand.csv" ] &&
  [ "$(cat "$wd/mine/notes.txt")" = keep ] && [ ! -e "$wd/mine/sway_ff_on.png" ] && [ ! -e "$wd/mine/sway_feedforward.png" ] &&
  { [ "$plots" = 0 ] || [ -s "$wd/mine/stand.png" ]; }; then
  ok "--out a non-empty folder with --force: says so, writes its logs, leaves the rest, plots only its own logs"
else
  bad "--out a non-empty folder with --force: rc $rc:"; show "$wd/out4"; show "$wd/err4"; ls "$wd/mine"
fi

if [ "$mode" = smoke ]; then
  echo "(smoke: the full-disk, signal and memory cases run in host-release)"
  echo "$pass passed, $fail failed"
  [ "$fail" -eq 0 ]
  exit
fi

# ---- item 5: a full disk: the log write fails, rc 1 naming the file, no partial file ------------
full_disk_check() {  # full_disk_check NAME REASON
  if [ "$rc" -eq 1 ] && grep -qF "wbc_sim: cannot write $1/stand.csv.part (the log $1/stand.csv): $2; the partial file was removed" "$wd/err" &&
    [ ! -e "$wd/$1/stand.csv" ] && [ ! -e "$wd/$1/stand.csv.part" ] && ! grep -qF "CSV logs" "$wd/out"; then
    ok "full disk ($2): rc 1, the file named, no partial file, no success line"
  else
    bad "full disk ($2): rc $rc:"; show "$wd/err"; ls -la "$wd/$1" 2>&1 | head -5
  fi
}
rm -rf "$tmp/disk" && mkdir -p "$tmp/disk/small"
if unshare -m true 2>/dev/null; then
  # A 64 kB tmpfs in a private mount namespace: a real ENOSPC.
  # The listing is taken inside the namespace: the tmpfs goes with it.
  (cd "$tmp/disk" && unshare -m sh -c 'mount -t tmpfs -o size=64k tmpfs small 2>/dev/null || exit 99
    "$0" --scenario stand --duration 2 --no-plots --out small/o >out 2>err; rc=$?; ls -A small/o >listing; exit $rc' "$sim")
  rc=$?
  wd=$tmp/disk
  if [ "$rc" -eq 99 ]; then
    echo "SKIP full disk (ENOSPC): cannot mount a tmpfs here; RLIMIT_FSIZE below"
  else
    full_disk_check small/o "No space left on device"
    if grep -q "stand.csv" "$wd/listing"; then bad "full disk (ENOSPC): left $(tr '\n' ' ' <"$wd/listing")"; fi
  fi
else
  echo "SKIP full disk (ENOSPC): no private mount namespace here; RLIMIT_FSIZE below"
fi
# A file size limit (EFBIG): the same checks, anywhere.
(cd "$tmp/disk" && trap '' XFSZ && ulimit -f 16 && "$sim" --scenario stand --duration 2 --no-plots --out lim >out 2>err)
rc=$?
wd=$tmp/disk
full_disk_check lim "File too large"

# ---- item 5: SIGTERM / SIGINT: stop at a cycle boundary, complete rows, summary, 143 / 130 -------
for s in TERM INT; do
  rm -rf "$tmp/sig$s" && mkdir -p "$tmp/sig$s"
  (cd "$tmp/sig$s" && exec "$sim" --scenario stand --duration 30 --no-plots --out o >out 2>err) &
  pid=$!
  for _ in $(seq 300); do [ -e "$tmp/sig$s/o/stand.csv.part" ] && break; sleep 0.1; done
  sleep 0.5
  kill -"$s" "$pid"
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid"
    bad "SIG$s: still running 10 s after the signal (killed)"
    continue
  fi
  wait "$pid"
  rc=$?
  want=143
  [ "$s" = INT ] && want=130
  d=$tmp/sig$s/o
  fields=$(awk -F, '{print NF}' "$d/stand.csv" 2>/dev/null | sort -u | tr '\n' ' ')
  if [ "$rc" -eq "$want" ] && [ ! -e "$d/stand.csv.part" ] && [ "$(wc -l <"$d/stand.csv")" -gt 10 ] && [ "$fields" = "86 " ] &&
    [ "$(tail -c 1 "$d/stand.csv" | od -An -c | tr -d ' ')" = '\n' ] && grep -qF "STOPPED by SIG$s in stand at t = " "$tmp/sig$s/out" &&
    grep -qF "STOPPED by SIG$s" "$d/summary.txt" && grep -q "^stand  *STOPPED" "$d/summary.txt"; then
    ok "SIG$s: rc $rc, $(($(wc -l <"$d/stand.csv") - 1)) complete rows of 86 fields, the summary printed and in summary.txt"
  else
    bad "SIG$s: rc $rc (want $want), fields per line '$fields':"; show "$tmp/sig$s/out" 12; show "$tmp/sig$s/err"; ls "$d"
  fi
done

# ---- item 6: the longest run allowed does not reserve memory for its step times ---------------
rm -rf "$tmp/long" && mkdir -p "$tmp/long"
(cd "$tmp/long" && exec "$sim" --scenario stand --duration 86400 --no-plots --out o >out 2>err) &
pid=$!
for _ in $(seq 300); do [ -e "$tmp/long/o/stand.csv.part" ] && break; sleep 0.1; done
sleep 0.3
peak=$(awk '/^VmPeak:/ {print $2}' "/proc/$pid/status")
kill -INT "$pid"
for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$pid" 2>/dev/null && kill -KILL "$pid"
wait "$pid"
rc=$?
# (before: one double per cycle reserved, 86.4e6 x 8 B = 691 MB of VmPeak; now about 35 MB)
if [ "$rc" -eq 130 ] && [ -n "$peak" ] && [ "$peak" -lt 262144 ]; then
  ok "--duration 86400: VmPeak $((peak / 1024)) MB (< 256 MB), stopped by SIGINT (rc 130)"
else
  bad "--duration 86400: VmPeak ${peak:-?} kB, rc $rc:"; show "$tmp/long/err"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
