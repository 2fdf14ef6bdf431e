# Cross build for 64-bit ARM Linux (e.g. a Jetson / Raspberry Pi 4 class main computer).
# Tests run on the build machine under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(WBC_TRIPLE aarch64-linux-gnu)
set(CMAKE_C_COMPILER ${WBC_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${WBC_TRIPLE}-g++)

# The board's core (docs/performance.md, "Compiler flags"): Cortex-A72 (Raspberry Pi 4 class) by
# default; -mcpu sets both the instruction set (ARMv8.0-A + CRC) and the scheduling model. Override
# with -DWBC_TARGET_CPU=cortex-a53 (or another GCC -mcpu name) for a different board.
set(WBC_TARGET_CPU "cortex-a72" CACHE STRING "GCC -mcpu of the aarch64 target")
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
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L /usr/${WBC_TRIPLE})
