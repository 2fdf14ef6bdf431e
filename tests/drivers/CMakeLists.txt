# Driver tests. Unit and fault-injection tests run everywhere (no CAN needed, also under
# qemu-user on ARM). The vcan-labelled tests need SocketCAN: scripts/vcan-run.sh runs them on
# native vcan or inside a small VM; elsewhere they exit 77 (skipped) unless WBC_VCAN_REQUIRED=1.
function(wbc_add_driver_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE wbc_drivers)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/drivers/apps)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS drivers)
endfunction()

set(WBC_DOCTEST_MAIN ${PROJECT_SOURCE_DIR}/tests/core/doctest_main.cpp)
wbc_add_driver_test(test_crc test_crc.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_joint_protocol test_joint_protocol.cpp ${WBC_DOCTEST_MAIN})
# The bus layout from the robot configuration (issue 14): driverConfigFromBuses.
wbc_add_driver_test(test_bus_layout test_bus_layout.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_e2e test_e2e.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_error_frames test_error_frames.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_bus_restarter test_bus_restarter.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_joint_emulator test_joint_emulator.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_hold_controller test_hold_controller.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_engine_faults test_engine_faults.cpp ${PROJECT_SOURCE_DIR}/tests/core/alloc_counter.cpp
                    ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_app_args test_app_args.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_sensor_protocol test_sensor_protocol.cpp ${WBC_DOCTEST_MAIN})
wbc_add_driver_test(test_sensor_engine test_sensor_engine.cpp ${WBC_DOCTEST_MAIN})
# The firmware cycle (apps/board_firmware.hpp) with in-memory HAL devices: the core controller
# runs in it, so it links wbc_core; no allocation in cycle() (the counter and Eigen's guard).
wbc_add_driver_test(test_board_firmware test_board_firmware.cpp ${PROJECT_SOURCE_DIR}/tests/core/alloc_counter.cpp
                    ${WBC_DOCTEST_MAIN})
target_link_libraries(test_board_firmware PRIVATE wbc_core)
target_compile_definitions(test_board_firmware PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_board_firmware PRIVATE -include ${PROJECT_SOURCE_DIR}/tests/core/eigen_assert_hook.hpp)
# The executables' exit codes and messages for bad command lines (host: runs the binaries).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME test_app_errors
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_app_errors.sh $<TARGET_FILE:wbc_board> $<TARGET_FILE:wbc_joint_emulator>)
  set_tests_properties(test_app_errors PROPERTIES LABELS drivers)
endif()

add_subdirectory(vcan)
