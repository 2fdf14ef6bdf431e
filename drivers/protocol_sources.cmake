# Sources of the pure protocol part of wbc_drivers (no sockets, no clocks), shared by
# drivers/CMakeLists.txt and the stand-alone fuzz build (fuzz/CMakeLists.txt).
set(WBC_CAN_PROTOCOL_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/joint_protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/sensor_protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/sensor_engine.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/error_frames.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/joint_bus_engine.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/emulator_model.cpp)
