// The bus layout comes from the robot configuration ([[buses]] in models/toro_like/robot.toml,
// generated as kNumBuses / kBusNodeCounts / kBusJointOfNode): driverConfigFromBuses builds the
// driver's layout from such tables, refuses bad ones, and a command reaches the joint its
// layout names.
#include <doctest/doctest.h>

#include <array>
#include <string>

#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/generated/toro_like_description.hpp"

using namespace wbc;
namespace drv = wbc::drivers;

namespace {
const char* const kNames[drv::proto::kMaxBuses + 1] = {"can0", "can1", "can2", "can3", "can4",
                                                        "can5", "can6", "can7", "can8"};
}

TEST_CASE("GIVEN TORO's robot configuration THEN the driver layout is docs/can-protocol.md's four buses") {
  const drv::JointDriverConfig c = drv::toroLikeDriverConfig(kNames);
  // Pinned: bus 0 left leg 0-5, bus 1 right leg 6-11, bus 2 torso yaw + right arm 12-18, bus 3 left arm 19-24.
  const int first[4] = {0, 6, 12, 19};
  const int count[4] = {6, 6, 7, 6};
  REQUIRE(c.num_buses == 4);
  for (int b = 0; b < 4; ++b) {
    CAPTURE(b);
    const drv::BusLayout& bus = c.buses[static_cast<std::size_t>(b)];
    CHECK(std::string(bus.interface) == kNames[b]);
    REQUIRE(bus.num_nodes == count[b]);
    for (int n = 0; n < count[b]; ++n) CHECK(bus.joint_of_node[static_cast<std::size_t>(n)] == first[b] + n);
  }
  drv::JointBusEngine engine;
  CHECK(engine.configure(c, toro_like::kNumJoints) == hal::HalStatus::kOk);
}

TEST_CASE("GIVEN an interleaved two-bus layout WHEN a command is built THEN each slot carries the joint the layout names") {
  const int counts[2] = {2, 1};
  const int joint_of_node[3] = {2, 0, 1};  // bus 0: node 1 = joint 2, node 2 = joint 0; bus 1: node 1 = joint 1
  drv::JointDriverConfig c = drv::driverConfigFromBuses(2, counts, joint_of_node, kNames);
  for (int j = 0; j < 3; ++j) c.torque_limit_Nm[static_cast<std::size_t>(j)] = 100.0;
  drv::JointBusEngine engine;
  REQUIRE(engine.configure(c, 3) == hal::HalStatus::kOk);
  const JointMode mode[3] = {JointMode::kTorque, JointMode::kTorque, JointMode::kTorque};
  const double torque[3] = {1.0, 2.0, 3.0};
  const double damping[3] = {0.0, 0.0, 0.0};
  std::array<drv::CanFrame, drv::proto::kMaxBuses> frames{};
  std::array<bool, drv::proto::kMaxBuses> send{};
  (void)engine.buildCommands(mode, torque, damping, frames, send);
  REQUIRE(send[0]);
  REQUIRE(send[1]);
  drv::proto::CommandFrameData d0, d1;
  REQUIRE(drv::proto::decodeCommand(frames[0], 0, d0) == drv::proto::DecodeStatus::kOk);
  REQUIRE(drv::proto::decodeCommand(frames[1], 1, d1) == drv::proto::DecodeStatus::kOk);
  REQUIRE(d0.num_slots == 2);
  REQUIRE(d1.num_slots == 1);
  CHECK(d0.slots[0].torque_Nm == 3.0);
  CHECK(d0.slots[1].torque_Nm == 1.0);
  CHECK(d1.slots[0].torque_Nm == 2.0);
}

TEST_CASE("GIVEN bad bus tables THEN driverConfigFromBuses gives no buses, or configure refuses the layout") {
  const int counts[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  const int joints[9] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const int nine[1] = {9};
  const int zero[1] = {0};
  CHECK(drv::driverConfigFromBuses(0, counts, joints, kNames).num_buses == 0);
  CHECK(drv::driverConfigFromBuses(9, counts, joints, kNames).num_buses == 0);       // more than kMaxBuses
  CHECK(drv::driverConfigFromBuses(-1, counts, joints, kNames).num_buses == 0);
  CHECK(drv::driverConfigFromBuses(1, nine, joints, kNames).num_buses == 0);          // more than 8 nodes
  CHECK(drv::driverConfigFromBuses(1, zero, joints, kNames).num_buses == 0);
  CHECK(drv::driverConfigFromBuses(1, nullptr, joints, kNames).num_buses == 0);
  CHECK(drv::driverConfigFromBuses(1, counts, nullptr, kNames).num_buses == 0);
  CHECK(drv::driverConfigFromBuses(1, counts, joints, nullptr).num_buses == 0);
  drv::JointBusEngine engine;
  drv::JointDriverConfig none = drv::driverConfigFromBuses(0, counts, joints, kNames);
  none.torque_limit_Nm.fill(10.0);
  CHECK(engine.configure(none, 2) == hal::HalStatus::kInvalidConfig);
  const int twice[2] = {0, 0};  // joint 0 on two nodes, joint 1 on none
  drv::JointDriverConfig dup = drv::driverConfigFromBuses(2, counts, twice, kNames);
  dup.torque_limit_Nm.fill(10.0);
  CHECK(engine.configure(dup, 2) == hal::HalStatus::kJointMappedTwice);
  drv::JointDriverConfig limits_unset = drv::driverConfigFromBuses(2, counts, joints, kNames);
  CHECK(engine.configure(limits_unset, 2) == hal::HalStatus::kInvalidConfig);  // the caller sets the limits
}
