#!/usr/bin/env bash
# Installs, from Debian's packages, everything the build and the tests need.
# Idempotent: only packages that are missing are installed; a second run does nothing.
# Also the pinned npm packages of host-sim/replay (npm ci), when they are not installed.
#   scripts/install-deps.sh            # everything (build, cross targets, sim, vcan VM, tools)
set -euo pipefail

PACKAGES=(
  # host build
  build-essential cmake ninja-build pkg-config python3
  # core numerics, tests, benchmarks
  libeigen3-dev doctest-dev libbenchmark-dev
  # host-side model loading and the Simbody reference / simulator
  liburdfdom-dev libsimbody-dev
  # cross targets: ARM Linux (run under qemu-user) and bare-metal Cortex-M7 (run under qemu-system-arm)
  g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib libnewlib-arm-none-eabi binutils-arm-none-eabi
  qemu-system-arm
  # SocketCAN tests: can-utils, and a small VM where the kernel has no vcan
  can-utils iproute2 busybox-static xz-utils cpio strace
  # fuzzing, memory checks, plots
  clang libclang-rt-dev valgrind python3-matplotlib  # libclang-rt-dev: libFuzzer, ASan, UBSan runtimes (only recommended by clang)
  # the views' tests: replay.html in headless chromium, wbc_sim --visualize under Xvfb (xwd: screenshots)
  chromium xvfb x11-apps
)
# Installed without recommends (the recommends pull in a desktop stack).
NO_RECOMMENDS=(qemu-system-x86 qemu-system-arm)

missing=()
for p in "${PACKAGES[@]}" "${NO_RECOMMENDS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node and npm: Debian's nodejs and npm, unless an npm is already on PATH (then it is used as it is).
command -v npm >/dev/null || missing+=(nodejs npm)
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} + ${#NO_RECOMMENDS[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "install-deps: done"
fi

# The npm packages of replay.html (host-sim/replay/package-lock.json, pinned): three.js (inlined
# at build time) and playwright-core (the browser test; no browser is downloaded). Only when the
# installed tree differs from the lock file.
replay="$(cd "$(dirname "$0")/.." && pwd)/host-sim/replay"
if cmp -s "$replay/package-lock.json" "$replay/node_modules/.wbc-installed-lock" 2>/dev/null; then
  echo "install-deps: npm packages of host-sim/replay present"
else
  echo "install-deps: npm ci in host-sim/replay"
  (cd "$replay" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --ignore-scripts >/dev/null)
  cp "$replay/package-lock.json" "$replay/node_modules/.wbc-installed-lock"
fi
