# Bare-metal proof images for Cortex-M7 (qemu-system-arm -M mps2-an500). Only configured by the
# cortex-m7 preset (toolchains/cortex-m7-none-eabi.cmake sets WBC_BAREMETAL=ON).
#
#   wbc_baremetal_proof          the controller core (wbc_core): buildModel + computeAllTerms
#   wbc_baremetal_controller     the balancing controller: configure, activate, 200 steps
#   wbc_baremetal_eigen_smoke    libm + Eigen 31x31 GEMM + 31x31 LLT, without the core
#   wbc_baremetal_trap_selftest  takes one allocation path per run and must hit "HEAP TRAP";
#                                also checks the fault reporter and the stack-overflow guard
#   wbc_baremetal_badlink        deliberately links the real malloc and C++ throw machinery;
#                                only there to prove that the symbol check rejects such an ELF
#   wbc_baremetal_dtcm_overflow  132 KiB in the 128 KiB DTCM region (not built by default): the
#                                link must fail, as it would for a controller state that big
#
# Every image except wbc_baremetal_badlink runs scripts/check-baremetal-symbols.sh POST_BUILD:
# the build fails (and the ELF is deleted) if a real allocator or exception machinery is linked.
if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_NAME STREQUAL "Generic")
  message(FATAL_ERROR "tests/baremetal needs the bare-metal toolchain "
                      "(cmake --preset cortex-m7, toolchains/cortex-m7-none-eabi.cmake)")
endif()

find_program(WBC_ARM_NM NAMES arm-none-eabi-nm REQUIRED)
find_program(WBC_ARM_SIZE NAMES arm-none-eabi-size REQUIRED)
find_program(WBC_ARM_OBJDUMP NAMES arm-none-eabi-objdump REQUIRED)
find_program(WBC_BASH NAMES bash REQUIRED)

set(WBC_BM_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
set(WBC_BM_CHECK_SCRIPT ${PROJECT_SOURCE_DIR}/scripts/check-baremetal-symbols.sh)
set(WBC_BM_RUN_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/run-expect.sh)

# Every allocation entry point of newlib. --wrap redirects each undefined reference to SYMBOL,
# in every input object and archive member (Eigen, libstdc++, newlib itself), to __wrap_SYMBOL
# (heap_traps.cpp); the real allocator is then never pulled out of libc.
set(WBC_BM_WRAPPED
  malloc free calloc realloc memalign aligned_alloc posix_memalign valloc pvalloc
  _malloc_r _free_r _calloc_r _realloc_r _memalign_r _sbrk _sbrk_r)
set(WBC_BM_WRAP_OPTIONS)
foreach(sym IN LISTS WBC_BM_WRAPPED)
  list(APPEND WBC_BM_WRAP_OPTIONS "LINKER:--wrap=${sym}")
endforeach()

set(WBC_BM_WARNINGS -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)

# Startup, semihosting and traps. An OBJECT library, so the vector table and the replacement
# operator new/delete are always linked in (an archive member is only pulled for a reference).
add_library(wbc_baremetal_runtime OBJECT startup.c semihosting.c heap_traps.cpp)
target_include_directories(wbc_baremetal_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(wbc_baremetal_runtime PRIVATE ${WBC_BM_WARNINGS}
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)
target_link_options(wbc_baremetal_runtime INTERFACE
  -nostartfiles
  "LINKER:-T,${WBC_BM_LINKER_SCRIPT}"
  ${WBC_BM_WRAP_OPTIONS}
  "LINKER:--fatal-warnings"
  "LINKER:--print-memory-usage")

# wbc_baremetal_image(NAME SOURCES... [NO_CHECK])
function(wbc_baremetal_image name)
  cmake_parse_arguments(arg "NO_CHECK" "" "" ${ARGN})
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE wbc_baremetal_runtime)
  target_include_directories(${name} SYSTEM PRIVATE ${WBC_THIRD_PARTY_INCLUDE})
  target_compile_options(${name} PRIVATE ${WBC_BM_WARNINGS}
    -fno-exceptions -fno-rtti -fno-threadsafe-statics)
  target_link_options(${name} PRIVATE "LINKER:-Map=$<TARGET_FILE:${name}>.map")
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${WBC_BM_LINKER_SCRIPT})
  if(NOT arg_NO_CHECK)
    add_custom_command(TARGET ${name} POST_BUILD
      COMMAND ${WBC_BASH} ${WBC_BM_CHECK_SCRIPT}
              --nm ${WBC_ARM_NM} --size ${WBC_ARM_SIZE} --objdump ${WBC_ARM_OBJDUMP}
              --delete-on-failure $<TARGET_FILE:${name}>
      COMMENT "Checking ${name} for heap / exception machinery"
      VERBATIM)
  endif()
endfunction()

# ---- the controller core on the target --------------------------------------------------
wbc_baremetal_image(wbc_baremetal_proof main.cpp)
target_link_libraries(wbc_baremetal_proof PRIVATE wbc_core)
# The emulator is spelled out (ctest prepends it only to a bare target name) because
# run-expect.sh checks both the exit status (0) and the output.
set(WBC_BM_FATAL_OUTPUT "HEAP TRAP;FAULT:;ASSERT FAILED;ABORT;STACK OVERFLOW;PURE VIRTUAL")
add_test(NAME baremetal_proof
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --pass "proof: OK" "stack high-water" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_proof>)
set_tests_properties(baremetal_proof PROPERTIES
  FAIL_REGULAR_EXPRESSION "${WBC_BM_FATAL_OUTPUT}" TIMEOUT 300)

# ---- the balancing controller on the target ---------------------------------------------
wbc_baremetal_image(wbc_baremetal_controller controller_step.cpp)
target_link_libraries(wbc_baremetal_controller PRIVATE wbc_core)
add_test(NAME baremetal_controller
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --pass "controller: OK" "stack high-water" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_controller>)
set_tests_properties(baremetal_controller PROPERTIES
  FAIL_REGULAR_EXPRESSION "${WBC_BM_FATAL_OUTPUT}" TIMEOUT 600)

# ---- instructions per control step (issue 13): deterministic under -icount shift=0 --------
# The budgets are the medians recorded in docs/baremetal.md plus 10 %: a change that makes the
# step 10 % longer on the target fails here (update both, with the reason, when it is meant).
wbc_baremetal_image(wbc_baremetal_step_cost step_cost.cpp)
target_link_libraries(wbc_baremetal_step_cost PRIVATE wbc_core)
target_compile_definitions(wbc_baremetal_step_cost PRIVATE
  WBC_M7_BALANCE_STEP_BUDGET=267000u WBC_M7_DUAL_ARM_STEP_BUDGET=285000u)
add_test(NAME baremetal_step_cost
  COMMAND ${CMAKE_COMMAND} -E env WBC_QEMU_ICOUNT=1
          ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --pass "step cost: OK" "calibration: a loop of 400000 instructions reads 400000" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_step_cost>)
set_tests_properties(baremetal_step_cost PROPERTIES
  FAIL_REGULAR_EXPRESSION "${WBC_BM_FATAL_OUTPUT}" TIMEOUT 600)

# ---- Eigen GEMM / LLT without the core --------------------------------------------------
wbc_baremetal_image(wbc_baremetal_eigen_smoke eigen_smoke.cpp)
add_test(NAME baremetal_eigen_smoke
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --pass "eigen smoke: OK" "stack high-water" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_eigen_smoke>)
set_tests_properties(baremetal_eigen_smoke PROPERTIES
  FAIL_REGULAR_EXPRESSION "${WBC_BM_FATAL_OUTPUT}" TIMEOUT 120)

# ---- the traps fire ---------------------------------------------------------------------
wbc_baremetal_image(wbc_baremetal_trap_selftest trap_selftest.cpp)
add_test(NAME baremetal_trap_none
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --pass "no allocation path taken" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_trap_selftest> none)
set_tests_properties(baremetal_trap_none PROPERTIES
  FAIL_REGULAR_EXPRESSION "${WBC_BM_FATAL_OUTPUT}" TIMEOUT 60)
foreach(case IN ITEMS malloc calloc realloc free malloc_r strdup new new_array new_nothrow
                      new_aligned delete eigen_dynamic)
  add_test(NAME baremetal_trap_${case}
    COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --fail "HEAP TRAP" "exit status: 86" --
            ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_trap_selftest> ${case})
  set_tests_properties(baremetal_trap_${case} PROPERTIES TIMEOUT 60)
endforeach()

# The runtime's other guards: a fault is reported (exit 3), a stack overflow is detected (exit 4).
add_test(NAME baremetal_guard_fault
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --fail "FAULT: HardFault" "exit status: 3" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_trap_selftest> fault)
add_test(NAME baremetal_guard_stack_overflow
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --fail "STACK OVERFLOW" "exit status: 4" --
          ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:wbc_baremetal_trap_selftest> stack_overflow)
set_tests_properties(baremetal_guard_fault baremetal_guard_stack_overflow PROPERTIES TIMEOUT 60)

# ---- the symbol check rejects a bad ELF -------------------------------------------------
# badlink.cpp calls __real_malloc (the wrapped-away allocator) and throws (it is compiled with
# -fexceptions). It is never run.
wbc_baremetal_image(wbc_baremetal_badlink badlink.cpp NO_CHECK)
target_compile_options(wbc_baremetal_badlink PRIVATE -fexceptions)
add_test(NAME baremetal_symbol_check_rejects_heap_and_exceptions
  COMMAND ${WBC_BASH} ${WBC_BM_RUN_EXPECT} --fail
          "FORBIDDEN: malloc " "FORBIDDEN: __cxa_throw " "FORBIDDEN: _Unwind_RaiseException " --
          ${WBC_BASH} ${WBC_BM_CHECK_SCRIPT} --nm ${WBC_ARM_NM} --size ${WBC_ARM_SIZE}
          $<TARGET_FILE:wbc_baremetal_badlink>)
set_tests_properties(baremetal_symbol_check_rejects_heap_and_exceptions PROPERTIES TIMEOUT 60)

# ---- the DTCM region refuses a state past 128 KiB ---------------------------------------
# The controller images place the Model and the controller in the DTCM region (BM_DTCM,
# mps2_an500.ld); this image puts 132 KiB there and its link must fail with the region's name.
wbc_baremetal_image(wbc_baremetal_dtcm_overflow dtcm_overflow.cpp NO_CHECK)
set_target_properties(wbc_baremetal_dtcm_overflow PROPERTIES EXCLUDE_FROM_ALL ON)
add_test(NAME baremetal_dtcm_overflow_fails_the_link
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target wbc_baremetal_dtcm_overflow)
set_tests_properties(baremetal_dtcm_overflow_fails_the_link PROPERTIES
  PASS_REGULAR_EXPRESSION "region .DTCM. overflowed by 4096 bytes" TIMEOUT 120)
