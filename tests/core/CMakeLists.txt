# Core unit tests: doctest, no host-only dependencies, so they also run on aarch64 and armhf
# (under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR).
function(wbc_add_core_test name)
  add_executable(${name} ${ARGN} doctest_main.cpp)
  target_link_libraries(${name} PRIVATE wbc_core)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(${name} PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS core)
endfunction()

wbc_add_core_test(test_model_builder test_model_builder.cpp)
# Contact frames (issue 14 item 2): collision boxes on or off the frame, FrameDefinitions.
wbc_add_core_test(test_contact_frames test_contact_frames.cpp)
# A robot as data (issue 14): descriptions generated from robot configuration files (TOML).
wbc_add_core_test(test_robot_config test_robot_config.cpp)
wbc_generate_robot_header(TARGET test_robot_config URDF ${PROJECT_SOURCE_DIR}/models/toro_like.urdf
                          NAMESPACE toro_contact CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/robot_configs/toro_contact.toml)
wbc_add_core_test(test_dynamics_properties test_dynamics_properties.cpp)
wbc_add_core_test(test_com_frame test_com_frame.cpp)
wbc_add_core_test(test_no_allocation test_no_allocation.cpp alloc_counter.cpp)
target_compile_options(test_no_allocation PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_assert_hook.hpp)
wbc_add_core_test(test_bad_input test_bad_input.cpp)
wbc_add_core_test(test_active_set_qp test_active_set_qp.cpp alloc_counter.cpp)
target_compile_options(test_active_set_qp PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_assert_hook.hpp)

# Balancing controller (issue 3): compliances, QP wrench distribution, feedforward, controller.
wbc_add_core_test(test_control_compliance test_control_compliance.cpp)
wbc_add_core_test(test_wrench_distribution test_wrench_distribution.cpp)
wbc_add_core_test(test_feedforward test_feedforward.cpp)
wbc_add_core_test(test_balance_controller test_balance_controller.cpp alloc_counter.cpp)
target_compile_options(test_balance_controller PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_assert_hook.hpp)
# The divergence detector alone (issue 10 item 10): synthetic loads, thresholds, no allocation.
wbc_add_core_test(test_divergence_monitor test_divergence_monitor.cpp alloc_counter.cpp)
target_compile_options(test_divergence_monitor PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_assert_hook.hpp)

# Dual-arm object task (issue 8): object frame and eq. (6)/(14), object model, compliances and
# references, the dense Lambda~/mu~ feedforward check, the task inside the controller.
wbc_add_core_test(test_object_frame test_object_frame.cpp)
wbc_add_core_test(test_object_model test_object_model.cpp)
wbc_add_core_test(test_dual_arm_compliance test_dual_arm_compliance.cpp)
wbc_add_core_test(test_dual_arm_feedforward test_dual_arm_feedforward.cpp)
wbc_add_core_test(test_dual_arm_controller test_dual_arm_controller.cpp alloc_counter.cpp)
target_compile_options(test_dual_arm_controller PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/eigen_assert_hook.hpp)

# Runtime commands from another thread (issue 10 item 14): the lock-free controller mailbox,
# with a producer thread posting while the consumer steps. Labelled tsan too: the host-tsan
# preset builds and runs only this test under ThreadSanitizer (no allocation counter here:
# the sanitizer owns malloc).
find_package(Threads REQUIRED)
wbc_add_core_test(test_controller_mailbox test_controller_mailbox.cpp)
target_link_libraries(test_controller_mailbox PRIVATE Threads::Threads)
set_tests_properties(test_controller_mailbox PROPERTIES LABELS "core;tsan")

# The CoM model-error estimator alone (issue 9): synthetic quasi-static stance, time constant,
# hold, clamp, configuration.
wbc_add_core_test(test_com_offset_estimator test_com_offset_estimator.cpp)
# Contact state (issue 9): a sliding or tipping foot is detected from IMU, encoders and F/T,
# and the leg odometry follows the feet that stand still; synthetic motions with known truth.
wbc_add_core_test(test_contact_state test_contact_state.cpp)
