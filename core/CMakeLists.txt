# wbc_core: the controller core. Fixed-size, allocation-free, no exceptions, no RTTI, no I/O.
# Builds unchanged for the host, ARM Linux and bare-metal Cortex-M7.

add_library(wbc_core STATIC
  src/status.cpp
  src/model_builder.cpp
  src/toro_like.cpp
  src/balance_config.cpp)
add_library(wbc::core ALIAS wbc_core)
set_target_properties(wbc_core PROPERTIES EXPORT_NAME core)
target_include_directories(wbc_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen: in the build tree the symlink folder (a cross compiler must not see the host's
# /usr/include); installed, the consumer's find_dependency(Eigen3) in wbcConfig.cmake.
target_include_directories(wbc_core SYSTEM PUBLIC $<BUILD_INTERFACE:${WBC_THIRD_PARTY_INCLUDE}>)
target_link_libraries(wbc_core PUBLIC $<INSTALL_INTERFACE:Eigen3::Eigen>)
target_compile_options(wbc_core PRIVATE ${WBC_CORE_FLAGS})

# Board builds get the model from a header generated at build time from the URDF, and the robot
# description (wbc/generated/toro_like_description.hpp, included by wbc/robots/toro_like.hpp) from
# the robot configuration models/toro_like/robot.toml. The generator rejects a bad URDF, or one of
# another robot than the configuration describes, and the build stops.
# (cmake/WbcRobot.cmake; installed, the same function serves a user's own robot: docs/robots.md.)
set(WBC_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
wbc_generate_robot_header(
  TARGET wbc_core SCOPE PUBLIC
  URDF ${PROJECT_SOURCE_DIR}/models/toro_like.urdf
  NAMESPACE toro_like
  CONFIG ${PROJECT_SOURCE_DIR}/models/toro_like/robot.toml
  OUTPUT_DIR ${WBC_GENERATED_DIR})

# Eigen must never allocate behind our back on the real-time path: fixed sizes only, and
# Eigen's own stack-allocation limit kept (no EIGEN_STACK_ALLOCATION_LIMIT change).
target_compile_definitions(wbc_core PUBLIC EIGEN_MPL2_ONLY)

# Installed: the library, its headers and the generated TORO header (wbc/generated/...).
install(TARGETS wbc_core EXPORT wbcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ ${WBC_GENERATED_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
