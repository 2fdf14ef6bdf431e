# Host build with the system GCC (x86-64 Debian 12). Nothing is cross-compiled: this file
# only pins the compilers so every preset names its toolchain explicitly.
set(CMAKE_C_COMPILER gcc)
set(CMAKE_CXX_COMPILER g++)
