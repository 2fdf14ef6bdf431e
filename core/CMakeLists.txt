# wbc_core: the controller core. Fixed-size, allocation-free, no exceptions, no RTTI, no I/O.
# Builds unchanged for the host, ARM Linux and bare-metal Cortex-M7.

# Board builds get the model from a header generated at build time from the URDF. The generator
# rejects a bad URDF, or one of another robot than toro_like.hpp describes, and the build stops.
set(WBC_URDF ${PROJECT_SOURCE_DIR}/models/toro_like.urdf)
set(WBC_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(WBC_GENERATED_URDF_HEADER ${WBC_GENERATED_DIR}/wbc/generated/toro_like_urdf.hpp)
add_custom_command(
  OUTPUT ${WBC_GENERATED_URDF_HEADER}
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/urdf_to_header.py
          ${WBC_URDF} --output ${WBC_GENERATED_URDF_HEADER} --namespace toro_like
          --description ${CMAKE_CURRENT_SOURCE_DIR}/include/wbc/robots/toro_like.hpp
  DEPENDS ${WBC_URDF} ${PROJECT_SOURCE_DIR}/tools/urdf_to_header.py
          ${CMAKE_CURRENT_SOURCE_DIR}/include/wbc/robots/toro_like.hpp
  COMMENT "Generating the board model header from models/toro_like.urdf"
  VERBATIM)
add_custom_target(wbc_generated_model DEPENDS ${WBC_GENERATED_URDF_HEADER})

add_library(wbc_core STATIC
  src/status.cpp
  src/model_builder.cpp
  src/toro_like.cpp
  src/balance_config.cpp
  ${WBC_GENERATED_URDF_HEADER})
target_include_directories(wbc_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${WBC_GENERATED_DIR})
target_include_directories(wbc_core SYSTEM PUBLIC ${WBC_THIRD_PARTY_INCLUDE})
target_compile_options(wbc_core PRIVATE ${WBC_CORE_FLAGS})
# Eigen must never allocate behind our back on the real-time path: fixed sizes only, and
# Eigen's own stack-allocation limit kept (no EIGEN_STACK_ALLOCATION_LIMIT change).
target_compile_definitions(wbc_core PUBLIC EIGEN_MPL2_ONLY)
