# wbc_drivers: the CAN FD joint protocol (pure codec, E2E checks, the controller-side engine),
# the SocketCAN transport, the joint driver (hal::JointBus over several buses) and the joint
# emulator. Linux only (the board is ARM Linux). Real-time code: the core's flags.
include(${CMAKE_CURRENT_SOURCE_DIR}/protocol_sources.cmake)

# The pure part (no sockets): also compiled into the fuzz targets (fuzz/).
add_library(wbc_can_protocol STATIC ${WBC_CAN_PROTOCOL_SOURCES})
add_library(wbc::can_protocol ALIAS wbc_can_protocol)
set_target_properties(wbc_can_protocol PROPERTIES EXPORT_NAME can_protocol)
# The codec uses the HAL's headers (types only), not the HAL library.
target_include_directories(wbc_can_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/hal/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(wbc_can_protocol PUBLIC wbc_core)
target_compile_options(wbc_can_protocol PRIVATE ${WBC_CORE_FLAGS})

add_library(wbc_drivers STATIC
  src/socketcan.cpp
  src/can_broker.cpp
  src/bus_restarter.cpp
  src/lockstep_clock.cpp
  src/joint_emulator.cpp)
add_library(wbc::drivers ALIAS wbc_drivers)
set_target_properties(wbc_drivers PROPERTIES EXPORT_NAME drivers)
target_include_directories(wbc_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(wbc_drivers PUBLIC wbc_can_protocol wbc_hal Threads::Threads)
target_compile_options(wbc_drivers PRIVATE ${WBC_CORE_FLAGS})

# Executables: the board firmware, the stand-alone joint emulator and the CAN socket broker
# (host tools: exceptions off as well, they share the real-time code paths).
add_executable(wbc_board apps/wbc_board.cpp)
target_link_libraries(wbc_board PRIVATE wbc_drivers wbc_hal wbc_core)
target_compile_options(wbc_board PRIVATE ${WBC_CORE_FLAGS})

add_executable(wbc_joint_emulator apps/wbc_joint_emulator.cpp)
target_link_libraries(wbc_joint_emulator PRIVATE wbc_drivers)
target_compile_options(wbc_joint_emulator PRIVATE ${WBC_CORE_FLAGS})

# The CAN socket broker: opens CAN sockets for a process that cannot (the aarch64 wbc_board
# under qemu-user, whose syscall layer refuses the SOL_CAN_RAW options): can_broker.hpp.
add_executable(wbc_can_broker apps/wbc_can_broker.cpp)
target_link_libraries(wbc_can_broker PRIVATE wbc_drivers)
target_compile_options(wbc_can_broker PRIVATE ${WBC_CORE_FLAGS})

# Installed: the two libraries with their headers, and the three programs.
install(TARGETS wbc_can_protocol wbc_drivers EXPORT wbcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS wbc_board wbc_joint_emulator wbc_can_broker
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
