#pragma once
/// HAL devices over a SimbodyPlant: the controller's loop talks to the simulator exactly as it
/// talks to the drivers on the robot (wbc/hal/devices.hpp, wbc/hal/clock.hpp).
///
///   SimJointBus         JointBus<25>: read() = the plant's joint sensors, write() = setCommand
///   SimImu              ImuSource: the plant's IMU sample
///   SimFootForceTorque  ForceTorqueSource<2>: [0] left, [1] right foot F/T
///   SimClock            Clock: nowNs() = simulated time; sleepUntilNs(deadline) steps the plant
///                       one control period at a time until its time reaches the deadline, so a
///                       hal::runLoop over it runs the simulation at the control rate with ZOH.
///
/// All four hold a reference to the plant, which must outlive them. Each device's read/write
/// works only in kActive (the HAL base class returns kNotActive otherwise). configure()
/// checks nothing beyond the lifecycle: the plant was validated when it was built.
/// Host only. These classes have key functions in sim_devices.cpp (built with RTTI), while
/// wbc_hal is built with -fno-rtti; the HAL bases have no key function, so this is safe.
#include <cstdint>

#include "simbody_plant.hpp"
#include "wbc/hal/clock.hpp"
#include "wbc/hal/devices.hpp"

namespace wbc::sim {

class SimJointBus final : public wbc::hal::JointBus<SimbodyPlant::kNumJoints> {
 public:
  explicit SimJointBus(SimbodyPlant& plant) : plant_(plant) {}
  ~SimJointBus() override;
  /// Commands forwarded to the plant while active.
  std::uint64_t writes() const { return writes_; }

 protected:
  wbc::hal::HalStatus onConfigure() override;
  wbc::hal::HalStatus onActivate() override;
  wbc::hal::HalStatus onDeactivate() override;
  wbc::hal::HalStatus onCleanup() override;
  wbc::hal::HalStatus onRead(wbc::JointMeasurements<SimbodyPlant::kNumJoints>& out) override;
  wbc::hal::HalStatus onWrite(const wbc::JointCommand<SimbodyPlant::kNumJoints>& command) override;

 private:
  SimbodyPlant& plant_;
  std::uint64_t writes_ = 0;
};

class SimImu final : public wbc::hal::ImuSource {
 public:
  explicit SimImu(SimbodyPlant& plant) : plant_(plant) {}
  ~SimImu() override;

 protected:
  wbc::hal::HalStatus onConfigure() override;
  wbc::hal::HalStatus onActivate() override;
  wbc::hal::HalStatus onDeactivate() override;
  wbc::hal::HalStatus onCleanup() override;
  wbc::hal::HalStatus onRead(wbc::ImuMeasurement& out) override;

 private:
  SimbodyPlant& plant_;
};

class SimFootForceTorque final : public wbc::hal::ForceTorqueSource<SimbodyPlant::kNumFt> {
 public:
  explicit SimFootForceTorque(SimbodyPlant& plant) : plant_(plant) {}
  ~SimFootForceTorque() override;

 protected:
  wbc::hal::HalStatus onConfigure() override;
  wbc::hal::HalStatus onActivate() override;
  wbc::hal::HalStatus onDeactivate() override;
  wbc::hal::HalStatus onCleanup() override;
  wbc::hal::HalStatus onRead(std::array<wbc::ForceTorqueMeasurement, SimbodyPlant::kNumFt>& out) override;

 private:
  SimbodyPlant& plant_;
};

/// Simulated time. nowNs() = start_ns + the plant's exact step count * period. sleepUntilNs()
/// steps the plant until nowNs() >= deadline (a deadline already passed returns at once).
class SimClock final : public wbc::hal::Clock {
 public:
  explicit SimClock(SimbodyPlant& plant, std::uint64_t start_ns = 0) : plant_(plant), start_ns_(start_ns) {}
  ~SimClock() override;
  std::uint64_t nowNs() override;
  void sleepUntilNs(std::uint64_t deadline_ns) override;

 private:
  SimbodyPlant& plant_;
  std::uint64_t start_ns_;
};

}  // namespace wbc::sim
