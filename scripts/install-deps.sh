#!/usr/bin/env bash
# Installs, from Debian's packages, everything the build and the tests need.
# Idempotent: only packages that are missing are installed; a second run does nothing.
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
)
# Installed without recommends (the recommends pull in a desktop stack).
NO_RECOMMENDS=(qemu-system-x86 qemu-system-arm)

missing=()
for p in "${PACKAGES[@]}" "${NO_RECOMMENDS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} + ${#NO_RECOMMENDS[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
