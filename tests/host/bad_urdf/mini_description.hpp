#pragma once
// Robot description of the small test URDFs in this folder (the kMini of test_urdf_loader.cpp),
// for urdf_to_header.py --description. Not compiled.
#include "wbc/core/robot_description.hpp"

namespace wbc::mini {
inline constexpr const char* kJointNames[2] = {"j1", "j2"};
inline constexpr const char* kFrameNames[1] = {"b"};
inline constexpr RobotDescription kDescription{"pelvis", kJointNames, 2, kFrameNames, 1, nullptr, 0};
}  // namespace wbc::mini
