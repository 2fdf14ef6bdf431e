#!/usr/bin/env bash
# vcan-run.sh - runs the SocketCAN (vcan) tests, or any command, where vcan interfaces exist.
#
#   scripts/vcan-run.sh [options] [-- COMMAND [ARGS...]]
#
# Without COMMAND it builds BUILD_DIR and runs `ctest --test-dir BUILD_DIR -L vcan` there, and
# fails (exit 1, with a message) if ctest finds no vcan-labelled test or if any of them was
# skipped (exit 77: a vcan test must run wherever this script provides vcan).
#
# Where: native vcan when this kernel can create one (`ip link add ... type vcan`, as root or
# through `sudo -n`); otherwise a throwaway qemu-system-x86_64 VM (software emulation, no KVM
# needed) booting Debian's stock kernel, whose CAN, can-raw, can-dev and vcan modules are
# loaded from a busybox initramfs. In the VM the host's / is mounted read-only over 9p and
# chrooted into, the repository is mounted read-write at its own path, so the host-built
# binaries, ctest, candump and cansend run unchanged.
#
# Options:
#   --build-dir DIR  build tree (default: build/host-release); configured with Ninja, Release and
#                    WBC_BUILD_DRIVERS=ON when it has no CMakeCache.txt (an existing tree with
#                    WBC_BUILD_DRIVERS=OFF is reconfigured with it ON), then built with -j2
#   --no-build       use BUILD_DIR as it is
#   --mode MODE      auto (default), native or vm  (or WBC_VCAN_MODE)
#   --vcans N        number of interfaces wbcvcan0..wbcvcan(N-1) (default 4: one per joint bus)
#   --timeout SEC    wall-clock limit for COMMAND (default 900)
#   --smp N          VM CPUs (default 2)
#   --mem MB         VM memory (default 1024)
#
# The command sees: WBC_VCAN_IFACES=wbcvcan0,... WBC_VCAN_ENV=native|vm WBC_VCAN_REQUIRED=1
# (a vcan test fails instead of skipping when its interfaces are missing), and, in the VM too,
# every other WBC_* variable of the caller (e.g. WBC_VCAN_TIMING=0, WBC_BOARD_PERIOD_US=10000).
#
# Cache: ${WBC_VCAN_CACHE:-${XDG_CACHE_HOME:-~/.cache}/wbc-vcan}: the kernel package name and
# .deb (71 MB, downloaded once with apt-get download), the uncompressed kernel (66 MB) and the
# base initramfs (1.5 MB), rebuilt by themselves when the guest side of this script changes.
#
# Exit status: COMMAND's status (0-123; higher ones become 123); 2 usage; 3 configure/build failed; 124 timeout;
#              125 no vcan and no VM possible (missing tools, kernel not obtainable);
#              126 the VM crashed or ended without reporting a status.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SELF=$ROOT/scripts/vcan-run.sh
BUILD_DIR=$ROOT/build/host-release
DO_BUILD=1
MODE=${WBC_VCAN_MODE:-auto}
NVCAN=4
TIMEOUT=900
SMP=2
MEM=1024
CACHE=${WBC_VCAN_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/wbc-vcan}

say() { echo "vcan-run: $*" >&2; }
usage() { sed -n '2,/^set -euo/p' "$SELF" | sed '$d; s/^# \{0,1\}//' >&2; exit 2; }

# Internal: the default command, run where the vcan interfaces are (natively or in the VM).
if [ "${1:-}" = --ctest-inner ]; then
  dir=$2
  log=$(mktemp "${TMPDIR:-/tmp}/vcan-ctest.XXXXXX")
  set +e
  ctest --test-dir "$dir" -L vcan --no-tests=error --output-on-failure --timeout "$3" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  total=$(sed -n 's/.*tests\{0,1\} failed out of \([0-9][0-9]*\)$/\1/p' "$log" | tail -1)
  skipped=$(grep -cE '\*\*\*(Skipped|Not Run)' "$log" || true)
  rm -f "$log"
  if [ -z "$total" ] || [ "$total" -eq 0 ]; then
    echo "vcan-run: FAIL: ctest found no vcan-labelled test in $dir (configured with -DWBC_BUILD_DRIVERS=ON?)"
    exit 1
  fi
  if [ "$skipped" -gt 0 ]; then
    echo "vcan-run: FAIL: $skipped vcan test(s) skipped or not run although vcan interfaces exist here"
    exit 1
  fi
  [ "$rc" -eq 0 ] && echo "vcan-run: $total vcan test(s) ran, none skipped" || echo "vcan-run: FAIL: ctest exit $rc"
  exit "$rc"
fi

while [ $# -gt 0 ]; do
  case $1 in
    --build-dir) BUILD_DIR=$(realpath -m "$2"); shift 2 ;;
    --no-build) DO_BUILD=0; shift ;;
    --mode) MODE=$2; shift 2 ;;
    --vcans) NVCAN=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --smp) SMP=$2; shift 2 ;;
    --mem) MEM=$2; shift 2 ;;
    -h|--help) usage ;;
    --) shift; break ;;
    *) say "unknown option $1"; usage ;;
  esac
done
case $MODE in auto|native|vm) ;; *) say "--mode must be auto, native or vm"; exit 2 ;; esac
[[ $NVCAN =~ ^[1-9][0-9]?$ ]] || { say "--vcans must be 1..99"; exit 2; }

IFACES=()
for ((i = 0; i < NVCAN; i++)); do IFACES+=("wbcvcan$i"); done
IFACE_LIST=$(IFS=,; echo "${IFACES[*]}")

if [ $# -eq 0 ]; then
  # ctest -L vcan, failing on no tests (a build without the drivers) and on skipped tests
  set -- bash "$SELF" --ctest-inner "$BUILD_DIR" "$TIMEOUT"
fi

# ---- build ---------------------------------------------------------------------------------
if [ $DO_BUILD = 1 ]; then
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    say "configuring $BUILD_DIR"
    cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DWBC_BUILD_DRIVERS=ON >/dev/null || exit 3
  elif ! grep -q '^WBC_BUILD_DRIVERS:BOOL=ON$' "$BUILD_DIR/CMakeCache.txt"; then
    say "reconfiguring $BUILD_DIR with -DWBC_BUILD_DRIVERS=ON"
    cmake -B "$BUILD_DIR" -DWBC_BUILD_DRIVERS=ON >/dev/null || exit 3
  fi
  say "building $BUILD_DIR"
  cmake --build "$BUILD_DIR" -j2 >/dev/null || { cmake --build "$BUILD_DIR" -j1 || true; exit 3; }
fi

# ---- native vcan ---------------------------------------------------------------------------
AS_ROOT=()
[ "$(id -u)" -eq 0 ] || AS_ROOT=(sudo -n)
native_ok() {
  command -v ip >/dev/null || return 1
  "${AS_ROOT[@]}" modprobe vcan 2>/dev/null || true
  "${AS_ROOT[@]}" ip link add dev wbcvcanprobe type vcan 2>/dev/null || return 1
  "${AS_ROOT[@]}" ip link delete dev wbcvcanprobe 2>/dev/null || true
}

run_native() {
  local created=() ifc rc
  cleanup_native() {
    for ifc in "${created[@]}"; do "${AS_ROOT[@]}" ip link delete dev "$ifc" 2>/dev/null || true; done
  }
  trap cleanup_native EXIT
  for ifc in "${IFACES[@]}"; do
    if ! ip link show dev "$ifc" >/dev/null 2>&1; then
      "${AS_ROOT[@]}" ip link add dev "$ifc" type vcan || { say "cannot create $ifc"; exit 125; }
      created+=("$ifc")
    fi
    "${AS_ROOT[@]}" ip link set up dev "$ifc" || { say "cannot bring up $ifc"; exit 125; }
  done
  say "native vcan: ${IFACES[*]}"
  set +e
  WBC_VCAN_IFACES=$IFACE_LIST WBC_VCAN_ENV=native WBC_VCAN_REQUIRED=1 timeout "$TIMEOUT" "$@"
  rc=$?
  set -e
  [ $rc -eq 124 ] && say "timed out after ${TIMEOUT}s"
  exit $rc
}

if [ "$MODE" != vm ] && native_ok; then
  run_native "$@"
fi
if [ "$MODE" = native ]; then
  say "this kernel cannot create vcan interfaces (and --mode native was given)"
  exit 125
fi

# ---- VM: tools -----------------------------------------------------------------------------
for tool in qemu-system-x86_64 apt-get apt-cache dpkg-deb python3 gzip; do
  command -v $tool >/dev/null || { say "VM mode needs $tool (scripts/install-deps.sh installs it)"; exit 125; }
done
BUSYBOX=/bin/busybox  # Debian's busybox-static: one static binary, the guest's whole userland
[ -x "$BUSYBOX" ] || { say "VM mode needs $BUSYBOX (package busybox-static)"; exit 125; }

# ---- VM: kernel and base initramfs, cached ---------------------------------------------------
# Debian's generic amd64 kernel carries CAN as modules. The .deb is unpacked, never installed.
mkdir -p "$CACHE"
resolve_kernel() { apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*\)$/\1/p' | head -1; }
if [ ! -s "$CACHE/kernel-package" ]; then
  pkg=$(resolve_kernel)
  if [ -z "$pkg" ]; then
    "${AS_ROOT[@]}" apt-get update -qq 2>/dev/null || true
    pkg=$(resolve_kernel)
  fi
  [ -n "$pkg" ] || { say "cannot resolve the package behind linux-image-amd64 (apt sources?)"; exit 125; }
  echo "$pkg" >"$CACHE/kernel-package"
fi
KPKG=$(cat "$CACHE/kernel-package")
KVER=${KPKG#linux-image-}
MODULES=(vcan can-raw 9p 9pnet_virtio virtio_pci)  # modprobe pulls in can, can-dev, virtio, ...

build_kernel_cache() {
  local tmp=$CACHE/tmp.$$
  rm -rf "$tmp" && mkdir -p "$tmp/deb" "$tmp/ir"
  chmod 777 "$tmp/deb"  # apt's _apt user downloads into it
  if [ ! -s "$CACHE/$KPKG.deb" ]; then
    say "downloading $KPKG (once; about 71 MB)"
    (cd "$tmp/deb" && apt-get download -qq "$KPKG" 2>/dev/null) || { say "apt-get download $KPKG failed"; rm -rf "$tmp"; exit 125; }
    rm -f "$CACHE"/linux-image-*.deb
    mv "$tmp"/deb/*.deb "$CACHE/$KPKG.deb"
  fi
  dpkg-deb -x "$CACHE/$KPKG.deb" "$tmp/root"
  # The bzImage's payload is an xz stream holding the ELF vmlinux; qemu boots an ELF kernel
  # through its PVH note, which skips the slow in-guest decompression.
  python3 - "$tmp/root/boot/vmlinuz-$KVER" "$tmp/vmlinux" <<'PY' || cp "$tmp/root/boot/vmlinuz-$KVER" "$tmp/vmlinux"
import lzma, sys
blob = open(sys.argv[1], "rb").read()
at = blob.find(b"\xfd7zXZ\x00")
if at < 0:
    sys.exit(1)
elf = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(blob[at:])
if elf[:4] != b"\x7fELF":
    sys.exit(1)
open(sys.argv[2], "wb").write(elf)
PY
  # Module closure from a modules.dep generated by busybox depmod; modprobe in the guest
  # loads the dependencies in order from the same file.
  local mroot=$tmp/root/lib/modules/$KVER
  "$BUSYBOX" depmod -b "$tmp/root" "$KVER"
  python3 - "$mroot/modules.dep" "${MODULES[@]}" >"$tmp/closure" <<'PY'
import os, sys
deps = {}
for line in open(sys.argv[1]):
    mod, _, rest = line.partition(":")
    deps[mod.strip()] = rest.split()
by_name = {os.path.basename(p).split(".ko")[0].replace("-", "_"): p for p in deps}
want, todo = set(), [by_name[m.replace("-", "_")] for m in sys.argv[2:]]
while todo:
    p = todo.pop()
    if p not in want:
        want.add(p)
        todo.extend(deps[p])
for p in sorted(want):
    print(p + ": " + " ".join(deps[p]))
PY
  local ir=$tmp/ir m
  mkdir -p "$ir"/{bin,dev,proc,sys,run,host,lib/modules/$KVER}
  cp "$BUSYBOX" "$ir/bin/busybox"
  cp "$tmp/closure" "$ir/lib/modules/$KVER/modules.dep"
  while IFS=: read -r m _; do
    mkdir -p "$ir/lib/modules/$KVER/$(dirname "$m")"
    cp "$mroot/$m" "$ir/lib/modules/$KVER/$m"
  done <"$tmp/closure"
  write_init >"$ir/init"
  chmod 755 "$ir/init"
  (cd "$ir" && find . | "$BUSYBOX" cpio -o -H newc 2>/dev/null | gzip -1) >"$tmp/base.cpio.gz"
  find "$CACHE" -mindepth 1 -maxdepth 1 -type d -name "linux-image-*" -exec rm -rf {} +  # older stamps
  mkdir -p "$KDIR"
  mv "$tmp/vmlinux" "$tmp/base.cpio.gz" "$KDIR/"
  rm -rf "$tmp"
}

# The guest's /init (busybox sh). /params comes from the per-run archive.
write_init() {
  cat <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
exec </dev/console >/dev/console 2>&1
. /params
report() {  # qemu's isa-debug-exit at port 0xf4 turns the byte into its own exit status
  echo "vcan-run(guest): exit status $1"
  printf "$(printf '\\%03o' "$1")" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
  poweroff -f
}
for m in $MODULES; do modprobe "$m" || { echo "modprobe $m failed"; report 125; }; done
ip link set lo up
for ifc in $IFACES; do
  ip link add dev "$ifc" type vcan && ip link set up dev "$ifc" || report 125
done
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=512000,cache=loose hostroot /host || report 125
for d in proc sys dev; do mount --bind /$d /host/$d; done
mount -t devpts devpts /host/dev/pts 2>/dev/null || true
mount -t tmpfs tmpfs /host/dev/shm 2>/dev/null || true
mount -t tmpfs tmpfs /host/tmp
mount -t tmpfs tmpfs /host/run
mkdir -p "/host$REPO" 2>/dev/null  # the mount point, when the repository is under /tmp or /run (fresh tmpfs)
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000,cache=mmap repo "/host$REPO" || report 125
cp /cmd /host/run/vcan-run-cmd
chroot /host /bin/sh -c 'cd "$1" && exec /bin/bash /run/vcan-run-cmd' sh "$PWD_IN"
rc=$?
[ $rc -gt 124 ] && rc=123  # keep 124 (timeout); 125/126 are the runner's own
report $rc
INIT
}

# The cache is rebuilt when the guest side (init, modules) changes; the .deb is kept.
STAMP=$( (echo "format 1 ${MODULES[*]}"; write_init) | sha256sum | cut -c1-12)
KDIR=$CACHE/$KPKG.$STAMP
if [ ! -s "$KDIR/base.cpio.gz" ] || [ ! -s "$KDIR/vmlinux" ]; then
  build_kernel_cache
fi

# ---- VM: per-run archive (the kernel unpacks concatenated cpio archives in order) ------------
RUN=$(mktemp -d "${TMPDIR:-/tmp}/vcan-run.XXXXXX")
trap 'rm -rf "$RUN"' EXIT
mkdir "$RUN/ir"
{
  printf 'export HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin\n'
  for v in $(compgen -e | grep '^WBC_'); do printf 'export %s=%q\n' "$v" "${!v}"; done  # the caller's WBC_* settings
  printf 'export WBC_VCAN_IFACES=%q WBC_VCAN_ENV=vm WBC_VCAN_REQUIRED=1\n' "$IFACE_LIST"
  printf 'exec timeout %q' "$TIMEOUT"
  printf ' %q' "$@"
  printf '\n'
} >"$RUN/ir/cmd"
{
  printf 'MODULES=%q\n' "${MODULES[*]}"
  printf 'IFACES=%q\n' "${IFACES[*]}"
  printf 'REPO=%q\n' "$ROOT"
  printf 'PWD_IN=%q\n' "$PWD"
} >"$RUN/ir/params"
case $PWD/ in "$ROOT"/*) ;; *) say "run it from inside $ROOT (the VM mounts only the repository read-write)"; exit 2 ;; esac
{ cat "$KDIR/base.cpio.gz"; (cd "$RUN/ir" && find . | "$BUSYBOX" cpio -o -H newc 2>/dev/null | gzip -1); } >"$RUN/initrd"

say "VM: $KPKG, $SMP CPUs, ${MEM} MB, interfaces ${IFACES[*]}"
set +e
# Guest status s arrives as qemu exit status (s << 1) | 1: odd, never 0 or timeout's 124.
timeout $((TIMEOUT + 60)) qemu-system-x86_64 -machine pc -cpu max -smp "$SMP" -m "$MEM" \
  -nodefaults -display none -serial stdio -no-reboot -net none \
  -kernel "$KDIR/vmlinux" -initrd "$RUN/initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 mitigations=off" \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
  -virtfs local,path="$ROOT",mount_tag=repo,security_model=none,multidevs=remap \
  </dev/null | sed -u 's/\x1b\[[0-9;?]*[a-zA-Z]//g; s/\r$//'
qrc=${PIPESTATUS[0]}
set -e
if [ "$qrc" -eq 124 ]; then say "VM timed out"; exit 124; fi
if [ $((qrc & 1)) -eq 1 ]; then exit $((qrc >> 1)); fi
say "the VM ended without reporting a status (qemu exit $qrc)"
exit 126
