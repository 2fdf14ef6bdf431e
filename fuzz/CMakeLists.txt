# Fuzzing of every frame decoder (and of the engines that consume their output).
#
#  * As part of the main build (any compiler): fuzz_replay_<target> runs the saved corpus
#    (fuzz/corpus/<target>/) through the target once, as a ctest test labelled "fuzz".
#  * Stand-alone with clang (scripts/fuzz-run.sh): cmake -S fuzz -B build/fuzz
#    -DCMAKE_CXX_COMPILER=clang++ builds fuzz_<target> with -fsanitize=fuzzer,address,undefined.
cmake_minimum_required(VERSION 3.22)
set(WBC_FUZZ_TARGETS state_decoder command_decoder error_frame engine_stream emulator_bus sensor_decoder)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  # ---- stand-alone libFuzzer build --------------------------------------------------------
  project(wbc_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "libFuzzer needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(WBC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
  find_path(WBC_EIGEN_DIR Eigen/Core PATHS /usr/include/eigen3 REQUIRED)
  include(${WBC_ROOT}/drivers/protocol_sources.cmake)
  set(WBC_FUZZ_FLAGS -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  add_library(wbc_fuzz_protocol STATIC ${WBC_CAN_PROTOCOL_SOURCES})
  target_include_directories(wbc_fuzz_protocol PUBLIC ${WBC_ROOT}/drivers/include ${WBC_ROOT}/hal/include
                                                      ${WBC_ROOT}/core/include)
  target_include_directories(wbc_fuzz_protocol SYSTEM PUBLIC ${WBC_EIGEN_DIR})
  target_compile_definitions(wbc_fuzz_protocol PUBLIC EIGEN_MPL2_ONLY)
  # toroLikeDriverConfig (in the protocol sources) reads TORO's bus layout from the description
  # generated from models/toro_like/robot.toml, as in the main build.
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(WBC_URDF_TO_HEADER ${WBC_ROOT}/tools/urdf_to_header.py)
  include(${WBC_ROOT}/cmake/WbcRobot.cmake)
  wbc_generate_robot_header(TARGET wbc_fuzz_protocol SCOPE PUBLIC URDF ${WBC_ROOT}/models/toro_like.urdf
                            NAMESPACE toro_like CONFIG ${WBC_ROOT}/models/toro_like/robot.toml)
  # The library is instrumented for coverage and the sanitizers, without libFuzzer's main.
  target_compile_options(wbc_fuzz_protocol PRIVATE -g -O1 -fno-omit-frame-pointer
                         -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -Wall -Wextra -Werror)
  foreach(t ${WBC_FUZZ_TARGETS})
    add_executable(fuzz_${t} targets/fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE wbc_fuzz_protocol)
    target_compile_options(fuzz_${t} PRIVATE ${WBC_FUZZ_FLAGS} -Wall -Wextra -Werror)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  return()
endif()

# ---- corpus replay inside the main build ----------------------------------------------------
foreach(t ${WBC_FUZZ_TARGETS})
  add_executable(fuzz_replay_${t} targets/fuzz_${t}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${t} PRIVATE wbc_can_protocol)
  target_compile_options(fuzz_replay_${t} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME fuzz_replay_${t} COMMAND fuzz_replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz_replay_${t} PROPERTIES LABELS fuzz)
endforeach()
