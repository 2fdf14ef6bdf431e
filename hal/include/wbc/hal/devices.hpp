#pragma once
/// The HAL's device interfaces. They carry the core's plain data types (wbc/core/io_types.hpp)
/// and nothing else: the controller sees the same SensorSnapshot and JointCommand whether a
/// SocketCAN driver, the Simbody simulator or a test double is behind them.
///
/// read() and write() are non-blocking, allocation-free and valid only in kActive (otherwise
/// they return kNotActive and leave their output untouched). Health is reported per channel
/// in the data itself (ChannelHealth), so a read() that returns kOk may still carry held,
/// stale or faulted channels.
#include <array>

#include "wbc/core/io_types.hpp"
#include "wbc/hal/lifecycle.hpp"

namespace wbc::hal {

/// NJ torque-controlled joints, in the robot description's joint order, however many buses
/// they sit on.
template <int NJ>
class JointBus : public LifecycleComponent {
 public:
  static constexpr int kNumJoints = NJ;

  /// Latest measurements of all joints (rad, rad/s, N m, degC) with per-joint health.
  HalStatus read(JointMeasurements<NJ>& out) {
    if (state() != LifecycleState::kActive) return HalStatus::kNotActive;
    return onRead(out);
  }
  /// Sends one command set. Non-finite or out-of-limit values never reach a joint: the
  /// implementation clamps or replaces them with damping and says so in its counters.
  HalStatus write(const JointCommand<NJ>& command) {
    if (state() != LifecycleState::kActive) return HalStatus::kNotActive;
    return onWrite(command);
  }
  /// True while the implementation overrides every command with damping (its safe mode).
  virtual bool safeMode() const { return false; }
  /// Asks to leave safe mode and re-enable joints that latched themselves into damping, once
  /// the fault is gone. false if refused (the implementation says when it accepts) or not active.
  bool requestReenable() { return state() == LifecycleState::kActive && onRequestReenable(); }

 protected:
  virtual HalStatus onRead(JointMeasurements<NJ>& out) = 0;
  virtual HalStatus onWrite(const JointCommand<NJ>& command) = 0;
  virtual bool onRequestReenable() { return false; }
};

/// One IMU (orientation estimate, rates, specific force).
class ImuSource : public LifecycleComponent {
 public:
  HalStatus read(ImuMeasurement& out) {
    if (state() != LifecycleState::kActive) return HalStatus::kNotActive;
    return onRead(out);
  }

 protected:
  virtual HalStatus onRead(ImuMeasurement& out) = 0;
};

/// NFT six-axis force-torque sensors (e.g. left foot, right foot).
template <int NFT>
class ForceTorqueSource : public LifecycleComponent {
 public:
  HalStatus read(std::array<ForceTorqueMeasurement, NFT>& out) {
    if (state() != LifecycleState::kActive) return HalStatus::kNotActive;
    return onRead(out);
  }

 protected:
  virtual HalStatus onRead(std::array<ForceTorqueMeasurement, NFT>& out) = 0;
};

}  // namespace wbc::hal
