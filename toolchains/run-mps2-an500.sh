#!/usr/bin/env bash
# Runs a bare-metal Cortex-M7 ELF under qemu-system-arm on the MPS2 AN500 board model and exits
# with the image's own exit status (passed through Arm semihosting SYS_EXIT_EXTENDED).
#
#   run-mps2-an500.sh IMAGE.elf [ARG...]
#
# ARGs become the semihosting command line (SYS_GET_CMDLINE), e.g. to select a self-test case.
# WBC_QEMU_TIMEOUT (seconds, default 120) bounds the run: a hung image exits 124.
# WBC_QEMU_ICOUNT=1 runs with -icount shift=0 (1 ns of virtual time per executed instruction,
# deterministic: sleep=off, align=off) for the instruction counts of step_cost.cpp.
# The toolchain file uses this script as CMAKE_CROSSCOMPILING_EMULATOR, so ctest runs every
# bare-metal test through it.
set -u
if [ $# -lt 1 ]; then
  echo "usage: $0 IMAGE.elf [ARG...]" >&2
  exit 2
fi
elf=$1
shift
if [ ! -f "$elf" ]; then
  echo "run-mps2-an500: no such image: $elf" >&2
  exit 2
fi
timeout_s=${WBC_QEMU_TIMEOUT:-120}

icount=()
if [ "${WBC_QEMU_ICOUNT:-0}" = 1 ]; then
  icount=(-icount shift=0,align=off,sleep=off)
fi

cmdline=()
if [ $# -gt 0 ]; then
  cmdline=(-append "$*")
fi

# -nographic: no display; the UART and the semihosting console share this process's stdio.
# -monitor none: no HMP monitor on stdio (nothing can be typed into it; stdin is /dev/null).
# target=native: semihosting calls are served by QEMU itself (not by an attached gdb).
timeout -k 5 "$timeout_s" \
  qemu-system-arm -M mps2-an500 -nographic -monitor none \
    -semihosting-config enable=on,target=native \
    "${icount[@]}" -kernel "$elf" "${cmdline[@]}" </dev/null
rc=$?
if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
  echo "run-mps2-an500: TIMEOUT after ${timeout_s}s running $elf" >&2
fi
exit $rc
