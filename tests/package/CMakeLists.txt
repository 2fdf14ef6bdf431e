# The installed package, used the way a user's project uses it: run_consumer_test.sh installs
# this build into a temporary prefix, checks the installed CMake files name no path of the
# source or build tree, then configures, builds and runs consumer/ (find_package(wbc)) against
# that prefix. Host builds only (not cross, not bare metal, not the sanitizer build).
set(WBC_CONSUMER_EXPECT_DRIVERS OFF)
if(WBC_BUILD_DRIVERS)
  set(WBC_CONSUMER_EXPECT_DRIVERS ON)
endif()
# The consumer is compiled with this build's compiler and flags: Eigen's fixed-size alignment
# (so the layout of wbc::Model) depends on -march, and the library was built with them.
add_test(NAME test_package_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.sh
          ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND}
          -G ${CMAKE_GENERATOR}
          -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
          "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
          -DWBC_CONSUMER_URDF=${PROJECT_SOURCE_DIR}/models/toro_like.urdf
          -DWBC_CONSUMER_EXPECT_DRIVERS=${WBC_CONSUMER_EXPECT_DRIVERS})
set_tests_properties(test_package_consumer PROPERTIES LABELS package TIMEOUT 600)
