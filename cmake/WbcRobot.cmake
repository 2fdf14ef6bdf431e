# wbc_generate_robot_header(): a robot's model header, generated at build time from its URDF by
# urdf_to_header.py, on a target's include path. The board has no file system and no XML parser,
# so the URDF is compiled in (docs/dynamics.md); the generator stops the build on a bad URDF.
#
#   wbc_generate_robot_header(TARGET <target> URDF <file.urdf> NAMESPACE <stem>
#                             [DESCRIPTION <robot.hpp> | CONFIG <robot.toml>]
#                             [INERTIA_POLICY reject|nearest-valid]
#                             [OUTPUT_DIR <dir>]
#                             [SCOPE PRIVATE|PUBLIC|INTERFACE])
#
#   TARGET          gets the header as a source (so it is generated before the target compiles)
#                   and <dir> on its include path. The header includes wbc/core/...: the target
#                   must link wbc::core.
#   URDF            the model; a relative path is relative to CMAKE_CURRENT_SOURCE_DIR.
#   NAMESPACE       identifier stem: writes <dir>/wbc/generated/<stem>_urdf.hpp, whose
#                   namespace wbc::generated holds k<Stem>Urdf, k<Stem>MovableJointCount and
#                   k<Stem>InertiaPolicy (e.g. toro_like: kToroLikeUrdf).
#   DESCRIPTION     a hand-written robot-description header the URDF must match (arrays kJointNames,
#                   kFrameNames, [kLockedJoints, kFrameDefinitions] and kDescription, as in
#                   wbc/generated/toro_like_description.hpp).
#   CONFIG          instead of DESCRIPTION: a robot configuration file (TOML: joint order, locked
#                   joints, frames, frame definitions; tools/robot_config.py, docs/robots.md) the
#                   URDF must match; its description header is generated beside the URDF header,
#                   as <dir>/wbc/generated/<stem>_description.hpp (namespace wbc::<stem>:
#                   kNumJoints, kNumFrames, kJointNames, kFrameNames, kFrame<Name>, kDescription).
#   INERTIA_POLICY  what to do with an inertia that breaks the triangle inequality (default reject).
#   OUTPUT_DIR      default ${CMAKE_CURRENT_BINARY_DIR}/<target>_generated.
#   SCOPE           of the include directory (default PRIVATE; it is a build-tree path, wrapped in
#                   $<BUILD_INTERFACE:...>, so an exported target does not carry it).
#
# Included by the wbc build (with WBC_URDF_TO_HEADER = tools/urdf_to_header.py) and by the
# installed wbcConfig.cmake (with the installed copy of the script).
include_guard(GLOBAL)

if(NOT DEFINED WBC_URDF_TO_HEADER OR NOT EXISTS "${WBC_URDF_TO_HEADER}")
  message(FATAL_ERROR "WbcRobot.cmake: WBC_URDF_TO_HEADER must name urdf_to_header.py "
                      "(is '${WBC_URDF_TO_HEADER}')")
endif()
if(NOT Python3_EXECUTABLE)
  find_package(Python3 COMPONENTS Interpreter QUIET)
endif()
# Kept globally: the function may be called from any directory of the project.
set_property(GLOBAL PROPERTY WBC_URDF_TO_HEADER "${WBC_URDF_TO_HEADER}")
set_property(GLOBAL PROPERTY WBC_PYTHON3_EXECUTABLE "${Python3_EXECUTABLE}")
if(Python3_EXECUTABLE)  # CONFIG needs tomllib (Python 3.11): known at configure time, not at build time
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sys; print('%d.%d' % sys.version_info[:2])"
                  OUTPUT_VARIABLE wbc_python_version OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  set_property(GLOBAL PROPERTY WBC_PYTHON3_VERSION "${wbc_python_version}")
endif()

# _wbc_input_file(<var> <kind> <path>): <path> made absolute (relative to
# CMAKE_CURRENT_SOURCE_DIR) into <var>; a missing file stops the configure, naming <kind>.
function(_wbc_input_file var kind path)
  get_filename_component(absolute "${path}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT EXISTS "${absolute}")
    message(FATAL_ERROR "wbc_generate_robot_header: ${kind} '${absolute}' not found")
  endif()
  set(${var} "${absolute}" PARENT_SCOPE)
endfunction()

function(wbc_generate_robot_header)
  cmake_parse_arguments(PARSE_ARGV 0 arg ""
                        "TARGET;URDF;NAMESPACE;DESCRIPTION;CONFIG;INERTIA_POLICY;OUTPUT_DIR;SCOPE" "")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "wbc_generate_robot_header: unknown arguments: ${arg_UNPARSED_ARGUMENTS}")
  endif()
  foreach(required TARGET URDF NAMESPACE)
    if(NOT arg_${required})
      message(FATAL_ERROR "wbc_generate_robot_header: ${required} is required")
    endif()
  endforeach()
  if(NOT TARGET ${arg_TARGET})
    message(FATAL_ERROR "wbc_generate_robot_header: '${arg_TARGET}' is not a target")
  endif()
  get_property(script GLOBAL PROPERTY WBC_URDF_TO_HEADER)
  get_property(python GLOBAL PROPERTY WBC_PYTHON3_EXECUTABLE)
  if(NOT python)
    message(FATAL_ERROR "wbc_generate_robot_header: no Python 3 interpreter found "
                        "(find_package(Python3 COMPONENTS Interpreter))")
  endif()

  _wbc_input_file(urdf URDF "${arg_URDF}")
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/${arg_TARGET}_generated")
  if(arg_OUTPUT_DIR)
    get_filename_component(out_dir "${arg_OUTPUT_DIR}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_BINARY_DIR}")
  endif()
  set(scope PRIVATE)
  if(arg_SCOPE)
    if(NOT arg_SCOPE MATCHES "^(PRIVATE|PUBLIC|INTERFACE)$")
      message(FATAL_ERROR "wbc_generate_robot_header: SCOPE '${arg_SCOPE}': PRIVATE, PUBLIC or INTERFACE")
    endif()
    set(scope ${arg_SCOPE})
  endif()

  set(header "${out_dir}/wbc/generated/${arg_NAMESPACE}_urdf.hpp")
  set(options --namespace ${arg_NAMESPACE})
  get_filename_component(script_dir "${script}" DIRECTORY)
  set(depends "${urdf}" "${script}" "${script_dir}/robot_config.py")  # the script imports robot_config.py
  if(arg_DESCRIPTION)
    _wbc_input_file(description DESCRIPTION "${arg_DESCRIPTION}")
    list(APPEND options --description "${description}")
    list(APPEND depends "${description}")
  endif()
  set(outputs "${header}")
  set(comment_config "")
  if(arg_CONFIG)
    if(arg_DESCRIPTION)
      message(FATAL_ERROR "wbc_generate_robot_header: DESCRIPTION and CONFIG: give one")
    endif()
    get_property(python_version GLOBAL PROPERTY WBC_PYTHON3_VERSION)
    if(NOT python_version OR python_version VERSION_LESS 3.11)
      message(FATAL_ERROR "wbc_generate_robot_header: CONFIG needs Python 3.11 or later (tomllib); "
                          "${python} is '${python_version}'")
    endif()
    _wbc_input_file(config CONFIG "${arg_CONFIG}")
    set(description_header "${out_dir}/wbc/generated/${arg_NAMESPACE}_description.hpp")
    list(APPEND options --config "${config}" --description-output "${description_header}")
    list(APPEND outputs "${description_header}")
    list(APPEND depends "${config}")
    get_filename_component(config_name "${config}" NAME)
    set(comment_config " and ${arg_NAMESPACE}_description.hpp from ${config_name}")
  endif()
  if(arg_INERTIA_POLICY)
    if(NOT arg_INERTIA_POLICY MATCHES "^(reject|nearest-valid)$")
      message(FATAL_ERROR "wbc_generate_robot_header: INERTIA_POLICY '${arg_INERTIA_POLICY}': "
                          "reject or nearest-valid")
    endif()
    list(APPEND options --inertia-policy ${arg_INERTIA_POLICY})
  endif()

  get_filename_component(urdf_name "${urdf}" NAME)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND "${python}" "${script}" "${urdf}" --output "${header}" ${options}
    DEPENDS ${depends}
    COMMENT "Generating wbc/generated/${arg_NAMESPACE}_urdf.hpp from ${urdf_name}${comment_config}"
    VERBATIM)
  target_sources(${arg_TARGET} PRIVATE ${outputs})
  target_include_directories(${arg_TARGET} ${scope} "$<BUILD_INTERFACE:${out_dir}>")
endfunction()
