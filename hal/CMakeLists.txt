# wbc_hal: the interfaces between the controller core and the world (joint bus, IMU, foot F/T,
# clock) with their lifecycle, and the Linux real-time loop runner. Linux only (the board is
# ARM Linux); never built for the bare-metal target. Real-time code: the core's flags.
add_library(wbc_hal STATIC
  src/hal_status.cpp
  src/lifecycle.cpp
  src/clock_linux.cpp
  src/rt_loop.cpp)
add_library(wbc::hal ALIAS wbc_hal)
set_target_properties(wbc_hal PROPERTIES EXPORT_NAME hal)
target_include_directories(wbc_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(wbc_hal PUBLIC wbc_core)
find_package(Threads REQUIRED)
target_link_libraries(wbc_hal PUBLIC Threads::Threads)
target_compile_options(wbc_hal PRIVATE ${WBC_CORE_FLAGS})

install(TARGETS wbc_hal EXPORT wbcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
