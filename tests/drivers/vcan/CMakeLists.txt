# vcan tests (label "vcan"): need SocketCAN interfaces wbcvcan0..3 (or $WBC_VCAN_IFACES).
# scripts/vcan-run.sh provides them (native vcan, or a small VM) and runs `ctest -L vcan`.
# Without them the tests exit 77 and ctest reports them skipped. They share the interfaces, so
# they never run in parallel with each other (RESOURCE_LOCK).
function(wbc_add_vcan_test name)
  add_executable(${name} ${ARGN} vcan_main.cpp)
  target_link_libraries(${name} PRIVATE wbc_drivers)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..
                                             ${PROJECT_SOURCE_DIR}/drivers/apps)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 RESOURCE_LOCK wbc_vcan TIMEOUT 600)
endfunction()

wbc_add_vcan_test(test_vcan_socketcan test_vcan_socketcan.cpp)
wbc_add_vcan_test(test_vcan_faults test_vcan_faults.cpp ${PROJECT_SOURCE_DIR}/tests/core/alloc_counter.cpp)
wbc_add_vcan_test(test_vcan_clean test_vcan_clean.cpp)
wbc_add_vcan_test(test_vcan_interop test_vcan_interop.cpp)
# No socket()/open()/close() inside the cycle after a bus-off (a system-call shim in the test).
wbc_add_vcan_test(test_vcan_restart test_vcan_restart.cpp)
target_link_libraries(test_vcan_restart PRIVATE ${CMAKE_DL_LIBS})

# The board executable against the stand-alone emulator process (a shell script test).
add_test(NAME test_vcan_board
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_vcan_board.sh $<TARGET_FILE:wbc_board> $<TARGET_FILE:wbc_joint_emulator>)
set_tests_properties(test_vcan_board PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 RESOURCE_LOCK wbc_vcan TIMEOUT 600)
