# Host-side tools: the urdfdom model loader, and the dynamics demo. Host only.
find_package(urdfdom REQUIRED)
find_package(console_bridge REQUIRED)
# TinyXML (a dependency of liburdfdom-dev, whose parser uses it): the loader re-reads the
# numbers urdfdom may have dropped silently.
find_path(WBC_TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(WBC_TINYXML_LIBRARY tinyxml REQUIRED)

add_library(wbc_urdf_loader STATIC urdf_loader.cpp)
target_include_directories(wbc_urdf_loader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${urdfdom_INCLUDE_DIRS})
target_include_directories(wbc_urdf_loader PRIVATE ${WBC_TINYXML_INCLUDE_DIR})
target_link_libraries(wbc_urdf_loader PUBLIC wbc_core ${urdfdom_LIBRARIES} ${console_bridge_LIBRARIES}
                                      PRIVATE ${WBC_TINYXML_LIBRARY})
target_compile_options(wbc_urdf_loader PRIVATE -Wall -Wextra -Werror)

add_executable(wbc_dynamics_demo dynamics_demo.cpp)
target_link_libraries(wbc_dynamics_demo PRIVATE wbc_urdf_loader)
target_compile_definitions(wbc_dynamics_demo PRIVATE WBC_DEFAULT_URDF="${PROJECT_SOURCE_DIR}/models/toro_like.urdf")
