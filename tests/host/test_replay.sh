#!/usr/bin/env bash
# GIVEN a 6 s sway run of wbc_sim WHEN Debian's headless chromium opens its replay.html offline
# (driven by playwright-core, pinned in host-sim/replay/package-lock.json; it never downloads a
# browser) THEN test_replay.mjs's checks pass: no console error or network request, one scene
# link per URDF visual link, the pelvis where the CSV log's true base pose says at two slider
# times, a screenshot written that shows the robot.
# Usage: test_replay.sh WBC_SIM URDF NODE_MODULES_DIR [SCREENSHOT_PNG]
# A missing chromium, node or playwright-core FAILS the test with a message (install-deps.sh).
set -u
sim=$(realpath "$1")
urdf=$(realpath "$2")
modules=$3
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
shot=${4:-$tmp/replay.png}
[ -x /usr/bin/chromium ] || { echo "FAIL: /usr/bin/chromium is missing: install Debian's chromium (scripts/install-deps.sh)"; exit 1; }
command -v node >/dev/null || { echo "FAIL: node is missing: install nodejs (scripts/install-deps.sh)"; exit 1; }
[ -d "$modules/playwright-core" ] || { echo "FAIL: $modules/playwright-core is missing: run scripts/install-deps.sh (npm ci in host-sim/replay)"; exit 1; }
(cd "$tmp" && "$sim" --scenario sway --no-feedforward --duration 6 --no-plots --out run >run.log 2>&1) ||
  { echo "FAIL: wbc_sim did not run:"; tail -5 "$tmp/run.log"; exit 1; }
[ -s "$tmp/run/replay.html" ] || { echo "FAIL: wbc_sim wrote no replay.html"; exit 1; }
echo "replay.html of 6 s of sway: $(stat -c %s "$tmp/run/replay.html") bytes"
WBC_REPLAY_NODE_MODULES=$modules timeout 120 node "$here/test_replay.mjs" "$tmp/run/replay.html" "$tmp/run/sway_ff_off.csv" "$urdf" "$shot"
