# Cross build for 32-bit ARM Linux, hard-float EABI, for a Cortex-A7 board (NEON + VFPv4: the
# compiler's Debian armhf baseline is armv7-a + VFPv3-D16).
# Tests run on the build machine under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(WBC_TRIPLE arm-linux-gnueabihf)
set(CMAKE_C_COMPILER ${WBC_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${WBC_TRIPLE}-g++)

# The board's core (docs/performance.md, "Compiler flags"): -mcpu=cortex-a7 also selects its FPU
# (-mfpu=auto: neon-vfpv4, 32 double registers and fused multiply-add) instead of the baseline's
# VFPv3-D16; the calling convention is the same hard-float one, so Debian's armhf libraries link.
# Override with -DWBC_TARGET_CPU=cortex-a9 (or another GCC -mcpu name) for a different board.
set(WBC_TARGET_CPU "cortex-a7" CACHE STRING "GCC -mcpu of the armhf target")
set(CMAKE_C_FLAGS_INIT "-mcpu=${WBC_TARGET_CPU}")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=${WBC_TARGET_CPU}")

# Libraries, headers and packages only from the target sysroot; programs (python3, ...) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${WBC_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# ctest (and add_custom_command on target executables) runs target binaries through this.
# -L points qemu at the target's dynamic loader and shared libraries.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm-static -L /usr/${WBC_TRIPLE})
