# The installed package: find_package(wbc) in a user's CMake project (docs/install.md).
#
#   <prefix>/lib/cmake/wbc/   wbcConfig.cmake, wbcConfigVersion.cmake, wbcTargets*.cmake
#   <prefix>/share/wbc/       WbcRobot.cmake (wbc_generate_robot_header), urdf_to_header.py and robot_config.py,
#                             robots/toro_like.toml (TORO's robot configuration)
#   <prefix>/include/wbc/     core, robots, generated (toro_like), hal, drivers headers
#   <prefix>/lib/             libwbc_core.a, libwbc_hal.a, libwbc_can_protocol.a, libwbc_drivers.a
#   <prefix>/bin/             wbc_board, wbc_joint_emulator, wbc_can_broker (drivers builds)
#
# Components: core always; hal on Linux targets (not WBC_BAREMETAL); drivers (wbc::can_protocol
# and wbc::drivers) when WBC_BUILD_DRIVERS is on. A bare-metal build installs the core only.
# The targets themselves are put in the export set wbcTargets by core/, hal/ and drivers/.
include(CMakePackageConfigHelpers)

set(WBC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/wbc)
set(WBC_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/wbc)
set(WBC_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})

set(WBC_PACKAGE_COMPONENTS core)
if(NOT WBC_BAREMETAL)
  list(APPEND WBC_PACKAGE_COMPONENTS hal)
  if(WBC_BUILD_DRIVERS)
    list(APPEND WBC_PACKAGE_COMPONENTS drivers)
  endif()
endif()

install(EXPORT wbcTargets
  NAMESPACE wbc::
  FILE wbcTargets.cmake
  DESTINATION ${WBC_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/wbcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/wbcConfig.cmake
  INSTALL_DESTINATION ${WBC_INSTALL_CMAKEDIR}
  PATH_VARS WBC_INSTALL_DATADIR WBC_INSTALL_INCLUDEDIR)
# 0.x: a minor release may change the interface, so only the same major.minor is compatible.
# Not arch-independent: the libraries are for this build's target (pointer size checked).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/wbcConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/wbcConfig.cmake ${PROJECT_BINARY_DIR}/wbcConfigVersion.cmake
  DESTINATION ${WBC_INSTALL_CMAKEDIR})

install(FILES ${PROJECT_SOURCE_DIR}/cmake/WbcRobot.cmake DESTINATION ${WBC_INSTALL_DATADIR})
install(PROGRAMS ${WBC_URDF_TO_HEADER} DESTINATION ${WBC_INSTALL_DATADIR})
get_filename_component(wbc_tools_dir "${WBC_URDF_TO_HEADER}" DIRECTORY)
install(FILES ${wbc_tools_dir}/robot_config.py DESTINATION ${WBC_INSTALL_DATADIR})  # imported by urdf_to_header.py
# TORO's robot configuration, the example of a robot as data (wbc_generate_robot_header CONFIG).
install(FILES ${PROJECT_SOURCE_DIR}/models/toro_like/robot.toml DESTINATION ${WBC_INSTALL_DATADIR}/robots
        RENAME toro_like.toml)
