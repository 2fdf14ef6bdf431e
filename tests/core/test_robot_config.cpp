// A robot as data (issue 14): TORO's description is generated from its robot configuration
// (models/toro_like/robot.toml, by wbc_generate_robot_header(CONFIG)); its joint order (the bus
// order) and frames are pinned here; a frame definition in a configuration reaches the Model
// where the URDF's own sole is (tests/core/robot_configs/toro_contact.toml).
#include <doctest/doctest.h>

#include <cstring>
#include <string>

#include "test_support.hpp"
#include "wbc/generated/toro_contact_description.hpp"
#include "wbc/generated/toro_contact_urdf.hpp"

using namespace wbc;
namespace tl = wbc::toro_like;

namespace {

bool samePose(const Pose& a, const Pose& b) { return a.rotation == b.rotation && a.translation == b.translation; }

}  // namespace

TEST_CASE("GIVEN models/toro_like/robot.toml THEN TORO's description has the pinned joint order, frames and locked neck") {
  // The controller and bus order (docs/can-protocol.md): changing it moves joints between buses.
  const char* const joints[] = {
      "l_hip_yaw",        "l_hip_roll",      "l_hip_pitch",    "l_knee",  "l_ankle_pitch",  "l_ankle_roll",
      "r_hip_yaw",        "r_hip_roll",      "r_hip_pitch",    "r_knee",  "r_ankle_pitch",  "r_ankle_roll",
      "torso_yaw",
      "r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist_roll",   "r_wrist_pitch",
      "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow", "l_wrist_roll",   "l_wrist_pitch"};
  const char* const frames[] = {"l_sole", "r_sole", "r_hand_tcp", "l_hand_tcp", "imu", "l_foot_ft", "r_foot_ft"};
  static_assert(sizeof(joints) / sizeof(joints[0]) == tl::kNumJoints, "25 joints");
  static_assert(sizeof(frames) / sizeof(frames[0]) == tl::kNumFrames, "7 frames");
  CHECK(std::string(tl::kDescription.base_link) == "pelvis");
  for (int j = 0; j < tl::kNumJoints; ++j) CHECK(std::string(tl::kDescription.joint_names[j]) == joints[j]);
  for (int f = 0; f < tl::kNumFrames; ++f) CHECK(std::string(tl::kDescription.frame_names[f]) == frames[f]);
  REQUIRE(tl::kDescription.num_locked_joints == 2);
  CHECK(std::string(tl::kLockedJoints[0].name) == "neck_yaw");
  CHECK(std::string(tl::kLockedJoints[1].name) == "neck_pitch");
  CHECK(tl::kLockedJoints[0].position_rad == 0.0);
  CHECK(tl::kLockedJoints[1].position_rad == 0.0);
  CHECK(tl::kDescription.num_frame_definitions == 0);
}

TEST_CASE("GIVEN a configuration with a frame definition THEN the Model's frame is where the URDF's l_sole is") {
  namespace tk = wbc::toro_contact;
  REQUIRE(tk::kDescription.num_frame_definitions == 1);
  static tl::Model model;
  REQUIRE(buildModel(tk::kDescription, generated::kToroContactUrdf, model).ok());
  const Frame& defined = model.frames[tk::kFrameLContact];
  const Frame& urdf = test::toroModel().frames[tl::kLeftSole];
  CHECK(std::string(defined.name.text) == "l_contact");
  CHECK(defined.body == urdf.body);
  CHECK(samePose(defined.X_body_frame, urdf.X_body_frame));
  CHECK(defined.rectangle_source == RectangleSource::kDefinition);
  CHECK(defined.rectangle_length_m == urdf.rectangle_length_m);
  CHECK(defined.rectangle_width_m == urdf.rectangle_width_m);
}
