# HAL unit tests (doctest). No devices needed; they also run under qemu-user on ARM.
function(wbc_add_hal_test name)
  add_executable(${name} ${ARGN} ${PROJECT_SOURCE_DIR}/tests/core/doctest_main.cpp)
  target_link_libraries(${name} PRIVATE wbc_hal)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS hal)
endfunction()

wbc_add_hal_test(test_hal_lifecycle test_lifecycle.cpp)
wbc_add_hal_test(test_hal_rt_loop test_rt_loop.cpp)
