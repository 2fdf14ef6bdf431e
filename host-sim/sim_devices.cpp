#include "sim_devices.hpp"

namespace wbc::sim {

using wbc::hal::HalStatus;

// ---- SimJointBus -------------------------------------------------------------------------
SimJointBus::~SimJointBus() = default;
HalStatus SimJointBus::onConfigure() { return HalStatus::kOk; }
HalStatus SimJointBus::onActivate() {
  writes_ = 0;
  return HalStatus::kOk;
}
HalStatus SimJointBus::onDeactivate() {
  // Leaving active: the drives stop producing torque.
  plant_.setCommand(SimbodyPlant::Command{});
  return HalStatus::kOk;
}
HalStatus SimJointBus::onCleanup() { return HalStatus::kOk; }
HalStatus SimJointBus::onRead(wbc::JointMeasurements<SimbodyPlant::kNumJoints>& out) {
  out = plant_.sensors().joints;
  return HalStatus::kOk;
}
HalStatus SimJointBus::onWrite(const wbc::JointCommand<SimbodyPlant::kNumJoints>& command) {
  plant_.setCommand(command);  // the plant replaces non-finite values with zero torque and counts them
  ++writes_;
  return HalStatus::kOk;
}

// ---- SimImu --------------------------------------------------------------------------------
SimImu::~SimImu() = default;
HalStatus SimImu::onConfigure() { return HalStatus::kOk; }
HalStatus SimImu::onActivate() { return HalStatus::kOk; }
HalStatus SimImu::onDeactivate() { return HalStatus::kOk; }
HalStatus SimImu::onCleanup() { return HalStatus::kOk; }
HalStatus SimImu::onRead(wbc::ImuMeasurement& out) {
  out = plant_.sensors().imu;
  return HalStatus::kOk;
}

// ---- SimFootForceTorque ----------------------------------------------------------------------
SimFootForceTorque::~SimFootForceTorque() = default;
HalStatus SimFootForceTorque::onConfigure() { return HalStatus::kOk; }
HalStatus SimFootForceTorque::onActivate() { return HalStatus::kOk; }
HalStatus SimFootForceTorque::onDeactivate() { return HalStatus::kOk; }
HalStatus SimFootForceTorque::onCleanup() { return HalStatus::kOk; }
HalStatus SimFootForceTorque::onRead(std::array<wbc::ForceTorqueMeasurement, SimbodyPlant::kNumFt>& out) {
  out = plant_.sensors().force_torque;
  return HalStatus::kOk;
}

// ---- SimClock --------------------------------------------------------------------------------
SimClock::~SimClock() = default;
std::uint64_t SimClock::nowNs() { return start_ns_ + plant_.timeNs(); }
void SimClock::sleepUntilNs(std::uint64_t deadline_ns) {
  while (nowNs() < deadline_ns) plant_.step();
}

}  // namespace wbc::sim
