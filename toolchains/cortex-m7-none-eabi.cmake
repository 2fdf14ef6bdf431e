# Bare-metal Cortex-M7 (ARMv7E-M, double-precision FPv5-D16 FPU, hard-float ABI), newlib-nano.
# Selected multilib: thumb/v7e-m+dp/hard. There is no OS: the image brings its own vector table,
# reset handler, linker script and semihosting I/O (tests/baremetal/).
#
# Target executables run on the build machine under qemu-system-arm -M mps2-an500 (the Arm MPS2
# board with the AN500 Cortex-M7 FPGA image) through CMAKE_CROSSCOMPILING_EMULATOR; the wrapper
# script passes the semihosting exit status back, so ctest sees the image's exit code.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(WBC_TRIPLE arm-none-eabi)
set(CMAKE_C_COMPILER ${WBC_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${WBC_TRIPLE}-g++)
set(CMAKE_ASM_COMPILER ${WBC_TRIPLE}-gcc)

# No OS, so the compiler checks cannot link a program: try_compile builds a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(WBC_M7_ARCH_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${WBC_M7_ARCH_FLAGS} -ffunction-sections -fdata-sections")
# No C++ exceptions or RTTI anywhere in a bare-metal image (the core uses the same flags itself).
set(CMAKE_CXX_FLAGS_INIT "${WBC_M7_ARCH_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${WBC_M7_ARCH_FLAGS}")
# newlib-nano (libc_nano, libstdc++_nano); unused sections are dropped at link time.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${WBC_M7_ARCH_FLAGS} --specs=nano.specs -Wl,--gc-sections")

set(CMAKE_EXECUTABLE_SUFFIX_C .elf)
set(CMAKE_EXECUTABLE_SUFFIX_CXX .elf)

# Only the toolchain's own newlib tree is searched for libraries/headers; programs come from the host.
set(CMAKE_FIND_ROOT_PATH /usr/lib/${WBC_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The bare-metal build is the core plus its qemu-system-arm proof image (tests/baremetal) only.
set(WBC_BAREMETAL ON CACHE BOOL "Bare-metal build: core and its qemu-system-arm proof image only")

# Run target ELFs under qemu-system-arm (semihosting on; exit status propagated; bounded by a timeout).
set(CMAKE_CROSSCOMPILING_EMULATOR bash ${CMAKE_CURRENT_LIST_DIR}/run-mps2-an500.sh)
