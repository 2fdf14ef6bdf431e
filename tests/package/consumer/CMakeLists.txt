# A stand-alone project using the installed wbc package (tests/package/run_consumer_test.sh),
# the way a user's own project does (docs/install.md):
#
#   cmake -S tests/package/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<wbc prefix> \
#         -DWBC_CONSUMER_URDF=<path>/models/toro_like.urdf [-DWBC_CONSUMER_EXPECT_DRIVERS=ON]
cmake_minimum_required(VERSION 3.22)
project(wbc_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(WBC_CONSUMER_URDF "" CACHE FILEPATH "URDF the consumer generates its own model header from")
option(WBC_CONSUMER_EXPECT_DRIVERS "Require the drivers component (the package was built with drivers)" OFF)
if(NOT WBC_CONSUMER_URDF)
  message(FATAL_ERROR "set WBC_CONSUMER_URDF to a URDF, e.g. models/toro_like.urdf")
endif()

if(WBC_CONSUMER_EXPECT_DRIVERS)
  find_package(wbc 0.1 REQUIRED COMPONENTS core hal drivers)
else()
  find_package(wbc 0.1 REQUIRED COMPONENTS core hal)
endif()
message(STATUS "wbc ${wbc_VERSION} from ${wbc_DIR}: components ${wbc_COMPONENTS}")

add_executable(wbc_consumer main.cpp)
target_link_libraries(wbc_consumer PRIVATE wbc::core wbc::hal)
if(TARGET wbc::drivers)
  target_link_libraries(wbc_consumer PRIVATE wbc::drivers)
  target_compile_definitions(wbc_consumer PRIVATE WBC_CONSUMER_HAS_DRIVERS=1)
endif()
target_compile_options(wbc_consumer PRIVATE -Wall -Wextra -Werror)

# The consumer's own robot header, checked against the installed TORO description header:
# wbc/generated/my_robot_urdf.hpp (wbc::generated::kMyRobotUrdf, ...).
wbc_generate_robot_header(
  TARGET wbc_consumer
  URDF ${WBC_CONSUMER_URDF}
  NAMESPACE my_robot
  DESCRIPTION ${wbc_INCLUDE_DIR}/wbc/generated/toro_like_description.hpp
  INERTIA_POLICY reject)

# A robot as data: the description generated from a robot configuration file, here the
# installed TORO one: wbc/generated/my_config_robot_description.hpp (wbc::my_config_robot::
# kDescription, kFrameLSole, ...) and wbc/generated/my_config_robot_urdf.hpp.
wbc_generate_robot_header(
  TARGET wbc_consumer
  URDF ${WBC_CONSUMER_URDF}
  NAMESPACE my_config_robot
  CONFIG ${wbc_DATA_DIR}/robots/toro_like.toml)
