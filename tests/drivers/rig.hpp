#pragma once
// Test rigs: the controller side (JointBusEngine, alone or inside CanJointDriver) and the
// emulated joints (EmulatorBus, alone or inside JointEmulator), stepped in lockstep so that
// every test is deterministic, in memory or over vcan alike.
//
// One step = the controller's cycle k: read (closes the answers to command k-1), write command
// k, the emulator's cycle k (virtual time k ms) answers it, the answers reach the controller.
#include <array>
#include <cstdint>

#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/joint_emulator.hpp"
#include "wbc/robots/toro_like.hpp"

namespace wbc::test {

inline constexpr int NJ = toro_like::kNumJoints;
inline constexpr std::uint64_t kPeriodNs = 1'000'000;
using Measurements = JointMeasurements<NJ>;
using Command = JointCommand<NJ>;

/// Driver configuration for tests: the TORO-like 4-bus layout, short bus-off holdoff, short
/// recovery from degraded buses and babbling nodes.
inline drivers::JointDriverConfig testDriverConfig(const char* const names[4]) {
  drivers::JointDriverConfig c = drivers::toroLikeDriverConfig(names);
  c.restart_holdoff_cycles = 10;
  c.recovery_timeout_cycles = 40;
  c.max_bus_off_events = 3;
  c.degraded_clear_cycles = 20;  // fault classes: shorter recovery than the default 100
  c.babble_clear_cycles = 20;
  return c;
}

class Rig {
 public:
  virtual ~Rig() = default;
  virtual const drivers::JointBusEngine& engine() const = 0;
  virtual drivers::FaultInjector& faults() = 0;
  virtual drivers::EmulatorBus& emulatorBus(int b) = 0;
  /// One lockstep step (see above); meas gets the result of the read.
  virtual void step(const Command& cmd, Measurements& meas) = 0;
  /// A foreign frame on bus b, seen by the controller before its next read.
  virtual void injectToController(int b, const drivers::CanFrame& f) = 0;
  /// A foreign frame on bus b, seen by the emulated joints in their next cycle.
  virtual void injectToJoints(int b, const drivers::CanFrame& f) = 0;
  virtual bool requestReenable() = 0;
  /// The controller side went to its error state (driver kError / engine fatal).
  virtual bool controllerFailed() const = 0;
  /// The command frame last given to bus b's transport.
  virtual const drivers::CanFrame& lastCommandFrame(int b) const = 0;
  std::uint64_t cycle() const { return cycle_; }

 protected:
  std::uint64_t cycle_ = 0;
};

/// Everything in memory: the engine's frames go straight to the emulator and back.
class MemoryRig : public Rig {
 public:
  MemoryRig() {
    const char* names[4] = {"mem0", "mem1", "mem2", "mem3"};
    config_ = testDriverConfig(names);
    ok_ = engine_.configure(config_, NJ) == hal::HalStatus::kOk;
    const drivers::JointEmulatorConfig ec = drivers::emulatorConfigFor(config_);
    for (int b = 0; b < 4; ++b)
      buses_[static_cast<std::size_t>(b)].configure(b, ec.nodes_per_bus[static_cast<std::size_t>(b)], ec.node, kPeriodNs,
                                                    ec.max_command_age_ns, 0);
  }
  bool ok() const { return ok_; }
  const drivers::JointBusEngine& engine() const override { return engine_; }
  drivers::JointBusEngine& mutableEngine() { return engine_; }
  drivers::FaultInjector& faults() override { return faults_; }
  drivers::EmulatorBus& emulatorBus(int b) override { return buses_[static_cast<std::size_t>(b)]; }

  void step(const Command& cmd, Measurements& meas) override {
    engine_.finishRead();
    drivers::exportMeasurements(engine_, meas);
    std::array<drivers::CanFrame, drivers::proto::kMaxBuses> frames{};
    std::array<bool, drivers::proto::kMaxBuses> send{};
    engine_.buildCommands(cmd.mode.data(), cmd.torque_Nm.data(), cmd.damping_Nm_s_per_rad.data(), frames, send);
    const std::uint64_t now = cycle_ * kPeriodNs;
    for (int b = 0; b < 4; ++b) {
      const auto k = static_cast<std::size_t>(b);
      drivers::OutQueue& in = to_joints_[k];
      if (send[k]) {
        engine_.noteSent(b, true);
        last_[k] = frames[k];
        drivers::TimedFrame t;
        t.frame = frames[k];
        t.arrival_ns = now;
        in.push(t);
      }
      buses_[k].advanceTo(now);
      drivers::OutQueue out;
      buses_[k].serviceCycle(faults_, in.items.data(), in.count, now, cycle_, out);
      in.clear();
      for (int i = 0; i < out.count; ++i) engine_.onFrame(b, out.items[static_cast<std::size_t>(i)].frame, now + 200'000);
    }
    ++cycle_;
  }
  void injectToController(int b, const drivers::CanFrame& f) override { engine_.onFrame(b, f, cycle_ * kPeriodNs); }
  void injectToJoints(int b, const drivers::CanFrame& f) override {
    drivers::TimedFrame t;
    t.frame = f;
    t.arrival_ns = cycle_ * kPeriodNs;
    to_joints_[static_cast<std::size_t>(b)].push(t);
  }
  bool requestReenable() override { return engine_.requestReenable(); }
  bool controllerFailed() const override { return engine_.fatal(); }
  const drivers::CanFrame& lastCommandFrame(int b) const override { return last_[static_cast<std::size_t>(b)]; }

 private:
  drivers::JointDriverConfig config_{};
  drivers::JointBusEngine engine_;
  std::array<drivers::EmulatorBus, 4> buses_{};
  std::array<drivers::OutQueue, 4> to_joints_{};
  std::array<drivers::CanFrame, 4> last_{};
  drivers::FaultInjector faults_;
  bool ok_ = false;
};

}  // namespace wbc::test
