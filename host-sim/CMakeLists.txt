# host-sim: the Simbody model of the robot (wbc_simbody_robot), built from the URDF with
# Simbody's own code. It is the independent reference the core's dynamics are checked
# against (tests/host/test_simbody_crosscheck.cpp) and the base of the host simulator.
# Host only: never part of a cross or bare-metal build.
find_package(Simbody REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/simbody)

add_library(wbc_simbody_robot STATIC simbody_robot.cpp)
target_include_directories(wbc_simbody_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The imported Simbody targets carry their include directory; CMake treats it as SYSTEM,
# so Simbody's own headers do not trip -Werror.
target_link_libraries(wbc_simbody_robot PUBLIC SimTKsimbody SimTKmath SimTKcommon wbc_urdf_loader wbc_core)
target_compile_options(wbc_simbody_robot PRIVATE -Wall -Wextra -Wshadow -Werror)
