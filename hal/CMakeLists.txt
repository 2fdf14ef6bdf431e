# wbc_hal: the interfaces between the controller core and the world (joint bus, IMU, foot F/T,
# clock) with their lifecycle, and the Linux real-time loop runner. Linux only (the board is
# ARM Linux); never built for the bare-metal target. Real-time code: the core's flags.
add_library(wbc_hal STATIC
  src/hal_status.cpp
  src/lifecycle.cpp
  src/clock_linux.cpp
  src/rt_loop.cpp)
target_include_directories(wbc_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wbc_hal PUBLIC wbc_core)
find_package(Threads REQUIRED)
target_link_libraries(wbc_hal PUBLIC Threads::Threads)
target_compile_options(wbc_hal PRIVATE ${WBC_CORE_FLAGS})
