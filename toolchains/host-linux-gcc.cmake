# Host build with the system GCC (x86-64 Debian 12). Nothing is cross-compiled: this file
# only pins the compilers so every preset names its toolchain explicitly.
set(CMAKE_C_COMPILER gcc)
set(CMAKE_CXX_COMPILER g++)

# The x86-64 micro-architecture level (docs/performance.md, "Compiler flags"). Empty (the
# default): the x86-64 baseline (SSE2), so that wbc_sim and the tools run on any x86-64 machine.
# x86-64-v3 (AVX2, FMA, BMI2; Haswell and later): the host-release-v3 preset.
set(WBC_HOST_MARCH "" CACHE STRING "GCC -march of the host build (empty: the x86-64 baseline)")
# With AVX, GCC 12 reports Eigen's 4-wide loads of 3-vectors (a branch for dynamic-size blocks that
# fixed sizes never take) as "partly outside array bounds" (GCC PR 106247, Eigen issue 2506): that
# one warning stays a warning there instead of an error.
if(WBC_HOST_MARCH)
  set(CMAKE_C_FLAGS_INIT "-march=${WBC_HOST_MARCH}")
  set(CMAKE_CXX_FLAGS_INIT "-march=${WBC_HOST_MARCH} -Wno-error=array-bounds")
endif()
