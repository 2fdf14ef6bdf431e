cmake_minimum_required(VERSION 3.22)
project(wbc_humanoid VERSION 0.1.0 LANGUAGES C CXX)

# Passivity-based whole-body controller for torque-controlled humanoids.
# core/      fixed-size, allocation-free controller core (host, ARM Linux, bare-metal Cortex-M7)
# hal/       interfaces carrying the core's data types, Linux RT loop
# drivers/   SocketCAN joint drivers                        (later issues)
# host-sim/  Simbody humanoid that links the same core      (later issues)
# tools/     host-side model tools (URDF -> Model, URDF -> generated header)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(WBC_BAREMETAL "Bare-metal build: core and its qemu-system-arm proof image only" OFF)
option(WBC_SANITIZE "Build everything with ASan and UBSan" OFF)
option(WBC_BUILD_BENCHMARKS "Build the Google Benchmark harness (host only)" ON)
# The CAN FD protocol, SocketCAN drivers and joint emulator (Linux targets; never bare metal).
option(WBC_BUILD_DRIVERS "Build drivers/, their tests and fuzz corpus replay (Linux targets)" ON)
# The Simbody plant, wbc_sim, the tools and their tests (host only).
option(WBC_BUILD_SIM "Build host-sim/, tools/ and tests/host (host only)" ON)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
include(GNUInstallDirs)
# wbc_generate_robot_header(): URDF -> generated model header (also installed, docs/install.md).
set(WBC_URDF_TO_HEADER ${PROJECT_SOURCE_DIR}/tools/urdf_to_header.py)
include(${PROJECT_SOURCE_DIR}/cmake/WbcRobot.cmake)

# Header-only third-party code lives in the host's /usr/include. A cross compiler must not
# see the host's /usr/include (it holds x86 glibc headers), so expose only Eigen and doctest
# through a folder of symlinks in the build tree.
find_path(WBC_EIGEN_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
find_path(WBC_DOCTEST_DIR doctest/doctest.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
set(WBC_THIRD_PARTY_INCLUDE ${CMAKE_BINARY_DIR}/third_party_include)
file(MAKE_DIRECTORY ${WBC_THIRD_PARTY_INCLUDE})
file(CREATE_LINK ${WBC_EIGEN_DIR}/Eigen ${WBC_THIRD_PARTY_INCLUDE}/Eigen SYMBOLIC)
if(WBC_DOCTEST_DIR)
  file(CREATE_LINK ${WBC_DOCTEST_DIR}/doctest ${WBC_THIRD_PARTY_INCLUDE}/doctest SYMBOLIC)
endif()

if(WBC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Flags every core translation unit gets, on every target (PX4 / libcanard style).
set(WBC_CORE_FLAGS
  -fno-exceptions -fno-rtti -fno-threadsafe-statics
  -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)

add_subdirectory(core)
# Install rules and find_package(wbc) config (cmake/WbcPackage.cmake); the targets of hal/ and
# drivers/, added below, join the export set there.
include(${PROJECT_SOURCE_DIR}/cmake/WbcPackage.cmake)

enable_testing()
if(WBC_BAREMETAL)
  add_subdirectory(tests/baremetal)
  return()
endif()

add_subdirectory(tests/core)
add_subdirectory(hal)               # HAL interfaces + Linux RT loop (Linux targets only)
add_subdirectory(tests/hal)
if(WBC_BUILD_DRIVERS)
  add_subdirectory(drivers)         # CAN FD joint protocol, SocketCAN driver, joint emulator
  add_subdirectory(tests/drivers)   # unit tests everywhere; the vcan-labelled ones need vcan
endif()
if(NOT CMAKE_CROSSCOMPILING)
  if(WBC_BUILD_SIM)
    add_subdirectory(tools)
    add_subdirectory(host-sim)
    add_subdirectory(tests/host)
  endif()
  if(WBC_BUILD_DRIVERS)
    add_subdirectory(fuzz)          # corpus replay test (gcc); the libFuzzer build is fuzz/ stand-alone
  endif()
  if(WBC_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
  # cmake --install + a find_package(wbc) consumer (ctest -L package); not in the sanitizer
  # builds (WBC_SANITIZE, or host-tsan's -fsanitize=thread, which builds one test only)
  if(NOT WBC_SANITIZE AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    add_subdirectory(tests/package)
  endif()
endif()
