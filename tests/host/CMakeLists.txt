# Host-only tests: urdfdom loading, the build-time generator, and the Simbody cross-check.
add_executable(test_urdf_loader test_urdf_loader.cpp ../core/doctest_main.cpp)
target_link_libraries(test_urdf_loader PRIVATE wbc_urdf_loader)
target_compile_definitions(test_urdf_loader PRIVATE
  WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf"
  WBC_BAD_URDF_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bad_urdf")
add_test(NAME test_urdf_loader COMMAND test_urdf_loader)
# A shifted and turned collision box through the generator, for the loader test to compare.
wbc_generate_robot_header(TARGET test_urdf_loader URDF bad_urdf/boxed_mini.urdf NAMESPACE boxed_mini
                          DESCRIPTION bad_urdf/mini_description.hpp)
target_link_libraries(test_urdf_loader PRIVATE wbc_core)

add_test(NAME test_urdf_to_header
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_urdf_to_header.py
          ${PROJECT_SOURCE_DIR}/tools/urdf_to_header.py ${CMAKE_CURRENT_SOURCE_DIR}/bad_urdf
          ${PROJECT_SOURCE_DIR}/models/toro_like.urdf ${CMAKE_BINARY_DIR}/generated/wbc/generated/toro_like_description.hpp
          ${PROJECT_SOURCE_DIR}/core/CMakeLists.txt ${PROJECT_SOURCE_DIR}/cmake/WbcRobot.cmake)
set_tests_properties(test_urdf_loader test_urdf_to_header PROPERTIES LABELS host)

# ---- BEGIN tool error tests (owner: drivers/tools; issue 10 items 1 and 4) -------------------
# wbc_dynamics_demo refuses unreadable or invalid masses with a message and exit 1.
add_test(NAME test_dynamics_demo_errors
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamics_demo_errors.sh $<TARGET_FILE:wbc_dynamics_demo>
          ${PROJECT_SOURCE_DIR}/models/toro_like.urdf)
set_tests_properties(test_dynamics_demo_errors PROPERTIES LABELS host)
# wbc_sim --out with shell metacharacters: the plot script runs without a shell.
if(TARGET wbc_sim)
  add_test(NAME test_wbc_sim_no_shell COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_wbc_sim_no_shell.sh $<TARGET_FILE:wbc_sim>)
  set_tests_properties(test_wbc_sim_no_shell PROPERTIES LABELS host TIMEOUT 600)
  # wbc_sim's error behaviour (issue 10 items 2, 3, 5, 6; docs/errors.md): options, planned
  # events, the plant's URDF, stdout, output folders; in release also a full disk, SIGINT and
  # SIGTERM, the longest run's memory (under the sanitizers only the cases that simulate <= 50 ms).
  if(WBC_SANITIZE)
    set(wbc_sim_errors_mode smoke)
  else()
    set(wbc_sim_errors_mode full)
  endif()
  add_test(NAME test_wbc_sim_errors
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_wbc_sim_errors.sh $<TARGET_FILE:wbc_sim>
            ${PROJECT_SOURCE_DIR}/models/toro_like.urdf ${wbc_sim_errors_mode})
  set_tests_properties(test_wbc_sim_errors PROPERTIES LABELS host TIMEOUT 900)
  # The plot script names and skips bad logs and plots the rest (issue 10 item 5).
  add_test(NAME test_plot_scenarios
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_scenarios.sh $<TARGET_FILE:wbc_sim>
            ${PROJECT_SOURCE_DIR}/scripts/plot_scenarios.py)
  set_tests_properties(test_plot_scenarios PROPERTIES LABELS host TIMEOUT 600)
  # The views (issue 12): replay.html in headless chromium, the live view under Xvfb. Release
  # only (under the sanitizers chromium and the visualizer add nothing to what they check).
  if(NOT WBC_SANITIZE)
    add_test(NAME test_replay_browser
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_replay.sh $<TARGET_FILE:wbc_sim> ${PROJECT_SOURCE_DIR}/models/toro_like.urdf
              ${PROJECT_SOURCE_DIR}/host-sim/replay/node_modules ${CMAKE_CURRENT_BINARY_DIR}/replay_screenshot.png)
    add_test(NAME test_visualize_xvfb
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_live_view.py $<TARGET_FILE:wbc_sim>
              ${CMAKE_CURRENT_BINARY_DIR}/live_view_screenshot.png)
    set_tests_properties(test_replay_browser test_visualize_xvfb PROPERTIES LABELS "host;browser" TIMEOUT 180)
  endif()
endif()
# ---- END tool error tests ---------------------------------------------------------------------

# ---- BEGIN test_simbody_crosscheck (host-sim; owner: rigid-body-dynamics) ----------------
# The core's dynamics against an independent Simbody model of the same URDF.
if(TARGET wbc_simbody_robot)
  add_executable(test_simbody_crosscheck test_simbody_crosscheck.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_simbody_crosscheck PRIVATE wbc_simbody_robot wbc_urdf_loader)
  target_compile_definitions(test_simbody_crosscheck PRIVATE
    WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
  target_compile_options(test_simbody_crosscheck PRIVATE -Wall -Wextra -Werror)
  add_test(NAME test_simbody_crosscheck COMMAND test_simbody_crosscheck)
  set_tests_properties(test_simbody_crosscheck PROPERTIES LABELS "host;simbody")
endif()
# ---- END test_simbody_crosscheck ---------------------------------------------------------

# ---- BEGIN test_simbody_plant (host-sim; owner: simulator) ----------------------------------
# The simulated robot: standing, sensor conventions, drives, ZOH, latency, noise, pushes,
# friction, bad input and the HAL devices over it.
if(TARGET wbc_simbody_plant)
  add_executable(test_simbody_plant test_simbody_plant.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_simbody_plant PRIVATE wbc_simbody_plant)
  target_compile_definitions(test_simbody_plant PRIVATE
    WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
  target_compile_options(test_simbody_plant PRIVATE -Wall -Wextra -Werror)
  # ~35 s in host-release. Under the sanitizers (-O0, ~10x slower: ~300 s) the three long
  # simulations (the stiff-hold stand, the pelvis force, friction: 27 of the 35 s) run in
  # release only; the other 11 cases (conventions, modes, ZOH, latency, noise, bad input, HAL)
  # run under ASan and UBSan too.
  if(WBC_SANITIZE)
    add_test(NAME test_simbody_plant COMMAND test_simbody_plant
             "--test-case-exclude=standing under a stiff*,an external force on the pelvis*,friction: below the limit*")
  else()
    add_test(NAME test_simbody_plant COMMAND test_simbody_plant)
  endif()
  set_tests_properties(test_simbody_plant PROPERTIES LABELS "host;simbody" TIMEOUT 1500)
endif()
# ---- END test_simbody_plant ----------------------------------------------------------------

# ---- BEGIN test_drive_model (host-sim; owner: simulator) ------------------------------------
# The realistic joint drives: the pure model against analytic references (torque-loop step
# response and -3 dB bandwidth, friction law, friction left by the loop, end stop, config
# checks) and the drives in the plant (one period of command delay, the sensor torque,
# disabled = ideal, a released wrist stopped by friction).
if(TARGET wbc_simbody_plant)
  add_executable(test_drive_model test_drive_model.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_drive_model PRIVATE wbc_simbody_plant)
  target_compile_definitions(test_drive_model PRIVATE
    WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
  target_compile_options(test_drive_model PRIVATE -Wall -Wextra -Werror)
  if(WBC_SANITIZE)  # -O0, ~30x slower: the pure model and the disabled plant; the rest in host-release
    add_test(NAME test_drive_model COMMAND test_drive_model "--test-case-exclude=*realistic drives:*,energy:*")
  else()
    add_test(NAME test_drive_model COMMAND test_drive_model)
  endif()
  set_tests_properties(test_drive_model PROPERTIES LABELS "host;simbody" TIMEOUT 900)
endif()
# ---- END test_drive_model ------------------------------------------------------------------

# ---- BEGIN test_plant_objects (host-sim; owner: simulator) ----------------------------------
# The plant's held objects: no object = the plant as before (bit-identical), the bar held on
# its grasp bushings while standing, grasp engagement / release / loss, the box on the table
# and squeezed between the palms, bad configurations, energy of a dropped bar. ~20 s in
# host-release. Under the sanitizers (-O0, ~30x slower) only the smoke subset (build, step,
# bad configurations); the rest runs in host-release.
if(TARGET wbc_simbody_plant)
  add_executable(test_plant_objects test_plant_objects.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_plant_objects PRIVATE wbc_simbody_plant)
  target_compile_definitions(test_plant_objects PRIVATE
    WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
  target_compile_options(test_plant_objects PRIVATE -Wall -Wextra -Werror)
  if(WBC_SANITIZE)
    add_test(NAME test_plant_objects COMMAND test_plant_objects "--test-case=smoke*")
  else()
    add_test(NAME test_plant_objects COMMAND test_plant_objects)
  endif()
  set_tests_properties(test_plant_objects PROPERTIES LABELS "host;simbody" TIMEOUT 900)
endif()
# ---- END test_plant_objects ----------------------------------------------------------------

# ---- BEGIN test_sensor_model, test_model_error (host-sim; owner: simulator; issue 9) -----------
# The realistic sensors (sensor_model.hpp: random walks against sigma^2 t, yaw drift, encoder
# quantisation and finite-difference velocity, seeds, the F/T carrying the foot against a hand
# computation) and the model-error profile (model_error.hpp: bounds, validity, seeds, the
# printed profile, the plant's mass); each ends with the stand scenario on it, figures
# reported, balance asserted (docs/simulator.md). Measured on the loaded 2 cores: about 3.5 min and
# 2 min wall in host-release (test_model_error: 52 s CPU).
if(TARGET wbc_scenarios)
  foreach(t test_sensor_model test_model_error)
    add_executable(${t} ${t}.cpp ../core/doctest_main.cpp)
    target_link_libraries(${t} PRIVATE wbc_scenarios wbc_urdf_loader)
    target_compile_definitions(${t} PRIVATE WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
    target_compile_options(${t} PRIVATE -Wall -Wextra -Werror)
    if(WBC_SANITIZE)
      add_test(NAME ${t} COMMAND ${t} "--test-case-exclude=closed loop*")
    else()
      add_test(NAME ${t} COMMAND ${t})
    endif()
    set_tests_properties(${t} PROPERTIES LABELS "host;simbody" TIMEOUT 900)
  endforeach()
endif()
# ---- END test_sensor_model, test_model_error ---------------------------------------------------

# ---- BEGIN test_scenarios (host-sim; owner: controller) ------------------------------------
# The simulated experiments with thresholds: stand, noisy stand, sway with/without feedforward,
# pushes from four sides, single support. ~40 s in host-release. Under the sanitizers (-O0, ~30x
# slower) only the smoke run and the option checks; the controller code itself is covered
# under ASan/UBSan by the core unit tests.
if(TARGET wbc_scenarios)
  add_executable(test_scenarios test_scenarios.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_scenarios PRIVATE wbc_scenarios)
  target_compile_options(test_scenarios PRIVATE -Wall -Wextra -Werror)
  if(WBC_SANITIZE)
    add_test(NAME test_scenarios COMMAND test_scenarios "--test-case=smoke*,*bad scenario options*")
  else()
    add_test(NAME test_scenarios COMMAND test_scenarios)
  endif()
  set_tests_properties(test_scenarios PROPERTIES LABELS "host;simbody;scenario" TIMEOUT 1200)
endif()
# ---- END test_scenarios --------------------------------------------------------------------

# ---- BEGIN test_divergence (host-sim; owner: controller) -----------------------------------
# The divergence detector in closed loop: sensor latency of 20, 30 and 50 cycles must reach safe
# mode through kFlagDivergence within 100 ms of the onset; the balancing scenarios must never
# raise it. ~70 s in host-release; under the sanitizers only the smoke run.
if(TARGET wbc_scenarios)
  add_executable(test_divergence test_divergence.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_divergence PRIVATE wbc_scenarios)
  target_compile_options(test_divergence PRIVATE -Wall -Wextra -Werror)
  if(WBC_SANITIZE)
    add_test(NAME test_divergence COMMAND test_divergence "--test-case=smoke*")
  else()
    add_test(NAME test_divergence COMMAND test_divergence)
  endif()
  set_tests_properties(test_divergence PROPERTIES LABELS "host;simbody;scenario" TIMEOUT 1200)
endif()
# ---- END test_divergence -------------------------------------------------------------------

# urdfdom's parser leaks a little (inside liburdfdom_model); keep LeakSanitizer on for our code.
get_property(wbc_host_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${wbc_host_tests} PROPERTIES
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")

# The firmware in the loop over real vcan (label vcan: scripts/vcan-run.sh runs them, natively or
# in its VM): wbc_board against wbc_sim_bridge in lockstep. test_vcan_bridge.sh says what each
# asserts. The aarch64 case runs the aarch64-linux preset's wbc_board (built by that stage of
# scripts/test-all.sh first) under qemu-aarch64.
if(TARGET wbc_sim_bridge)
  set(_bridge_sh ${CMAKE_CURRENT_SOURCE_DIR}/test_vcan_bridge.sh)
  set(_bridge_out ${CMAKE_BINARY_DIR}/bridge_runs)
  add_test(NAME test_wbc_sim_bridge_errors
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_wbc_sim_bridge_errors.sh $<TARGET_FILE:wbc_sim_bridge>
                   ${PROJECT_SOURCE_DIR}/models/toro_like.urdf)
  add_test(NAME test_vcan_bridge_push
           COMMAND bash ${_bridge_sh} push $<TARGET_FILE:wbc_sim_bridge> $<TARGET_FILE:wbc_board> $<TARGET_FILE:wbc_sim> ${_bridge_out})
  add_test(NAME test_vcan_bridge_faults
           COMMAND bash ${_bridge_sh} faults $<TARGET_FILE:wbc_sim_bridge> $<TARGET_FILE:wbc_board> ${_bridge_out})
  add_test(NAME test_vcan_bridge_aarch64
           COMMAND bash ${_bridge_sh} aarch64 $<TARGET_FILE:wbc_sim_bridge> ${PROJECT_SOURCE_DIR}/build/aarch64-linux/drivers/wbc_board
                   $<TARGET_FILE:wbc_can_broker> ${_bridge_out})
  add_test(NAME test_vcan_bridge_dualarm
           COMMAND bash ${_bridge_sh} dualarm $<TARGET_FILE:wbc_sim_bridge> $<TARGET_FILE:wbc_board> ${_bridge_out})
  add_test(NAME test_vcan_bridge_harder
           COMMAND bash ${_bridge_sh} harder $<TARGET_FILE:wbc_sim_bridge> $<TARGET_FILE:wbc_board> ${_bridge_out})
  add_test(NAME test_vcan_bridge_realtime
           COMMAND bash ${_bridge_sh} realtime $<TARGET_FILE:wbc_sim_bridge> $<TARGET_FILE:wbc_board> ${_bridge_out})
  set_tests_properties(test_vcan_bridge_push test_vcan_bridge_faults test_vcan_bridge_aarch64 test_vcan_bridge_dualarm
                       test_vcan_bridge_harder test_vcan_bridge_realtime PROPERTIES
                       LABELS vcan SKIP_RETURN_CODE 77 RESOURCE_LOCK wbc_vcan TIMEOUT 1500)
endif()

# ---- BEGIN test_body_contact (host-sim; owner: simulator) -----------------------------------
# Whole-body ground contact and pushes at any link: falls that end on the floor and carry the
# weight there, the non-sole truth, a chest push's angular impulse, the flag off = today's plant.
if(TARGET wbc_simbody_plant)
  add_executable(test_body_contact test_body_contact.cpp ../core/doctest_main.cpp)
  target_link_libraries(test_body_contact PRIVATE wbc_simbody_plant)
  target_compile_definitions(test_body_contact PRIVATE
    WBC_TORO_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
  target_compile_options(test_body_contact PRIVATE -Wall -Wextra -Werror)
  if(WBC_SANITIZE)  # -O0, ~30x slower: the point sets and the bad fields; the falls in host-release
    add_test(NAME test_body_contact COMMAND test_body_contact "--test-case=whole-body contact:*")
  else()
    add_test(NAME test_body_contact COMMAND test_body_contact)
  endif()
  set_tests_properties(test_body_contact PROPERTIES LABELS "host;simbody" TIMEOUT 900)
endif()
# ---- END test_body_contact -------------------------------------------------------------------
