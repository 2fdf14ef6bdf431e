#pragma once
/// The board's joint-space hold: the firmware's start-up and hold mode (board_firmware.hpp runs
/// it until the operator hands over to the balancing controller):
///   waiting  (damping commanded) until every joint is fresh and healthy for settle_cycles; the
///            start is the operator's enable, so a driver safe mode caused by the start-up
///            transient (late first answers) is released here; after startup_timeout_cycles
///            without success: damping
///   holding  the posture captured on entry, PD about it (the D part run by the drives); any
///            stale, missing or faulted joint, or the driver's safe mode: damping at once
///   damping  needs a re-enable: automatic after auto_reenable_cycles healthy cycles if that is
///            set, else never (restart the board)
/// step() is allocation-free and never blocks.
#include <cmath>
#include <cstdint>

#include "wbc/core/io_types.hpp"

namespace wbc::board {

struct HoldConfig {
  double stiffness_Nm_per_rad = 40.0;
  double damping_Nm_s_per_rad = 2.0;       ///< while holding (applied by the drives)
  double safe_damping_Nm_s_per_rad = 3.0;  ///< while waiting and in damping mode
  double max_hold_torque_Nm = 30.0;        ///< |stiffness term| cap
  int settle_cycles = 20;                  ///< healthy cycles before the posture is captured
  int startup_timeout_cycles = 2000;       ///< waiting longer than this (never healthy): damping
  int auto_reenable_cycles = 0;            ///< 0: stay in damping until restarted
};

enum class BoardMode : std::uint8_t { kWaiting = 0, kHolding = 1, kDamping = 2 };

inline const char* describe(BoardMode m) {
  switch (m) {
    case BoardMode::kWaiting: return "waiting";
    case BoardMode::kHolding: return "holding";
    case BoardMode::kDamping: return "damping";
  }
  return "unknown";
}

template <int NJ>
class HoldController {
 public:
  explicit HoldController(const HoldConfig& config) : cfg_(config) {}

  /// One cycle. driver_safe: the driver reports safe mode. others_ok: every other node the
  /// caller watches (the IMU, the F/T sensors) is healthy; false counts as a faulty joint (it
  /// keeps waiting from completing, and ends holding). Sets want_reenable when the controller
  /// asks the driver to release its safe mode and the drives' latches.
  void step(const JointMeasurements<NJ>& m, bool driver_safe, JointCommand<NJ>& cmd, bool& want_reenable,
            bool others_ok = true) {
    want_reenable = false;
    bool all_ok = true;    // every joint fresh and fault-free
    bool usable = true;    // every joint fresh or held
    bool recoverable = true;  // every joint fresh; faults only from the drives' command watchdog
    for (int j = 0; j < NJ; ++j) {
      const ChannelHealth h = m.health[static_cast<std::size_t>(j)];
      all_ok = all_ok && h == ChannelHealth::kOk;
      usable = usable && (h == ChannelHealth::kOk || h == ChannelHealth::kHeld);
      recoverable = recoverable && (h == ChannelHealth::kOk ||
                                    (h == ChannelHealth::kFault && m.fault_code[static_cast<std::size_t>(j)] == kWatchdogFault));
    }
    all_ok = all_ok && others_ok;
    usable = usable && others_ok;
    const bool fault_while_holding = mode_ == BoardMode::kHolding && (!usable || driver_safe);
    const bool startup_failed = mode_ == BoardMode::kWaiting && waiting_cycles_ >= cfg_.startup_timeout_cycles;
    if (fault_while_holding || startup_failed) {
      mode_ = BoardMode::kDamping;
      ++damping_entries_;
      if (first_damping_cycle_ < 0) first_damping_cycle_ = static_cast<std::int64_t>(cycle_);
      const std::int64_t since_ok = static_cast<std::int64_t>(cycle_) - last_all_ok_cycle_;
      if (fault_while_holding && since_ok > worst_detection_cycles_) worst_detection_cycles_ = since_ok;
      healthy_run_ = 0;
      recoverable_run_ = 0;
    }
    if (all_ok) last_all_ok_cycle_ = static_cast<std::int64_t>(cycle_);
    healthy_run_ = (all_ok && !driver_safe) ? healthy_run_ + 1 : 0;
    switch (mode_) {
      case BoardMode::kWaiting:
        ++waiting_cycles_;
        if (driver_safe && recoverable) want_reenable = true;  // start-up transient
        if (healthy_run_ >= cfg_.settle_cycles) {
          for (int j = 0; j < NJ; ++j) hold_position_rad_[j] = m.position_rad[j];
          mode_ = BoardMode::kHolding;
          if (first_hold_cycle_ < 0) first_hold_cycle_ = static_cast<std::int64_t>(cycle_);
          ++hold_entries_;
        }
        break;
      case BoardMode::kDamping:
        recoverable_run_ = recoverable ? recoverable_run_ + 1 : 0;
        if (cfg_.auto_reenable_cycles > 0 && recoverable_run_ >= cfg_.auto_reenable_cycles) {
          want_reenable = true;  // the caller reports back through reenabled()
        }
        break;
      case BoardMode::kHolding: break;
    }
    fill(m, cmd);
    ++cycle_;
  }

  /// The driver accepted the re-enable: from damping, start over from waiting.
  void reenabled() {
    if (mode_ == BoardMode::kDamping) {
      mode_ = BoardMode::kWaiting;
      waiting_cycles_ = 0;
      ++reenables_;
    }
    healthy_run_ = 0;
    recoverable_run_ = 0;
  }

  BoardMode mode() const { return mode_; }
  std::uint64_t dampingEntries() const { return damping_entries_; }
  std::uint64_t holdEntries() const { return hold_entries_; }
  std::uint64_t reenables() const { return reenables_; }
  std::int64_t firstHoldCycle() const { return first_hold_cycle_; }
  std::int64_t firstDampingCycle() const { return first_damping_cycle_; }
  const VectorN<NJ>& holdPosition() const { return hold_position_rad_; }
  /// Largest number of cycles between the last all-healthy cycle and entering damping.
  std::int64_t worstDetectionCycles() const { return worst_detection_cycles_; }
  /// Cycles spent waiting since the start (or the last re-enable).
  int waitingCycles() const { return waiting_cycles_; }
  const HoldConfig& config() const { return cfg_; }

 private:
  static constexpr std::uint16_t kWatchdogFault = 0x20;  // proto::fault::kCommandWatchdog

  void fill(const JointMeasurements<NJ>& m, JointCommand<NJ>& cmd) const {
    cmd.sequence = static_cast<std::uint32_t>(cycle_);
    for (int j = 0; j < NJ; ++j) {
      const auto k = static_cast<std::size_t>(j);
      if (mode_ == BoardMode::kHolding) {
        double tau = cfg_.stiffness_Nm_per_rad * (hold_position_rad_[j] - m.position_rad[j]);
        tau = tau > cfg_.max_hold_torque_Nm ? cfg_.max_hold_torque_Nm : (tau < -cfg_.max_hold_torque_Nm ? -cfg_.max_hold_torque_Nm : tau);
        cmd.mode[k] = JointMode::kTorque;
        cmd.torque_Nm[j] = tau;
        cmd.damping_Nm_s_per_rad[j] = cfg_.damping_Nm_s_per_rad;
      } else {
        cmd.mode[k] = JointMode::kDamping;
        cmd.torque_Nm[j] = 0.0;
        cmd.damping_Nm_s_per_rad[j] = cfg_.safe_damping_Nm_s_per_rad;
      }
    }
  }

  HoldConfig cfg_;
  BoardMode mode_ = BoardMode::kWaiting;
  VectorN<NJ> hold_position_rad_ = VectorN<NJ>::Zero();
  std::uint64_t cycle_ = 0;
  int healthy_run_ = 0;
  int recoverable_run_ = 0;
  int waiting_cycles_ = 0;
  std::uint64_t damping_entries_ = 0;
  std::uint64_t hold_entries_ = 0;
  std::uint64_t reenables_ = 0;
  std::int64_t first_hold_cycle_ = -1;
  std::int64_t first_damping_cycle_ = -1;
  std::int64_t last_all_ok_cycle_ = 0;
  std::int64_t worst_detection_cycles_ = 0;
};

}  // namespace wbc::board
