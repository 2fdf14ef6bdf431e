# Cross build for 32-bit ARM Linux, hard-float EABI (armv7-a + VFPv3-D16, Debian armhf baseline).
# Tests run on the build machine under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(WBC_TRIPLE arm-linux-gnueabihf)
set(CMAKE_C_COMPILER ${WBC_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${WBC_TRIPLE}-g++)

# Libraries, headers and packages only from the target sysroot; programs (python3, ...) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${WBC_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# ctest (and add_custom_command on target executables) runs target binaries through this.
# -L points qemu at the target's dynamic loader and shared libraries.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm-static -L /usr/${WBC_TRIPLE})
