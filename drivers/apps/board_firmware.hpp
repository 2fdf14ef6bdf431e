#pragma once
/// The board firmware's cycle (docs/firmware.md): the core's BalanceController through the HAL
/// (joint bus, IMU, foot F/T sensors; the clock is the loop's), inside the start-up and fault
/// sequence:
///
///   startup   every node (25 joints, IMU, 2 F/T) fresh and healthy for hold.settle_cycles
///             cycles, damping commanded meanwhile (board::HoldController's waiting state);
///             after hold.startup_timeout_cycles: damping, and an event naming the missing nodes
///   hold      board::HoldController holds the posture (joint PD, capped; the D part by the
///             drives); on the operator's "balance": the controller is activated with the
///             previous cycle's snapshot (every reference starts where the robot is, the
///             torque-rate limiter starts from the measured joint torques, which the drives
///             track from the hold's command) and stepped with this cycle's: the handover is
///             bumpless, one torque-rate step at most (the largest per-joint step is recorded)
///   balance   BalanceController::step, runtime commands from other threads through its
///             ControllerMailbox (applied before the step), timed mission commands on this thread
///   damping   every joint in damping (fault_damping_Nm_s_per_rad, capped by the drives), from
///             hold or balance on: a stale, missing or faulted joint, IMU or F/T sensor, the joint
///             driver's safe mode, or the controller's safe mode; or the operator's "damp".
///             "reenable" (accepted when the joint driver accepts it) goes back to startup.
///
/// Sensor health follows the drivers' rule (kHeld for 2 cycles is usable, then kStale), so a
/// silent joint and a silent or corrupted IMU take the same path: damping on the 3rd cycle.
/// cycle() is allocation-free and never blocks (tested under the allocation counter and Eigen's
/// malloc guard); what happens is reported as fixed-size events through an SPSC ring that a
/// non-real-time thread prints (formatEvent). Not thread-safe except post() and the mailbox.
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "hold_controller.hpp"
#include "wbc/core/control/controller_mailbox.hpp"
#include "wbc/hal/clock.hpp"
#include "wbc/hal/devices.hpp"
#include "wbc/hal/histogram.hpp"
#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::board {

namespace tl = wbc::toro_like;

enum class FirmwareMode : std::uint8_t { kStartup = 0, kHold = 1, kBalance = 2, kDamping = 3 };

inline const char* describe(FirmwareMode m) {
  switch (m) {
    case FirmwareMode::kStartup: return "startup";
    case FirmwareMode::kHold: return "hold";
    case FirmwareMode::kBalance: return "balance";
    case FirmwareMode::kDamping: return "damping";
  }
  return "unknown";
}

/// A command of the operator (control channel, command line) or of the mission.
enum class CommandKind : std::uint8_t {
  kNone = 0,
  kBalance = 1,    ///< hold -> balance
  kDamp = 2,       ///< -> damping
  kReenable = 3,   ///< damping -> startup (if the joint driver accepts)
  kStop = 4,       ///< end the loop (the caller deactivates the drivers: damping)
  kComMove = 10,   ///< CoM set-point += v[0..2] (m, W) over duration_s
  kApproach = 11,  ///< beginApproach(GraspSpec{}): object + coupling compliances take the hands
  kGrasp = 12,     ///< closeGrasp(mass v[0], CoM v[1..3] in H_O, inertia v[4..9] xx yy zz xy xz yz) over duration_s
  kObjectMove = 13,  ///< object set-point (H_D) += v[0..2] (m, W) over duration_s
  kLoadShare = 14,   ///< setLoadShare(v[0]) over duration_s (0: a step)
  kRelease = 15,     ///< releaseGrasp(opening v[0..2] m) over duration_s
};

inline const char* describe(CommandKind k);

/// A timed command: executed in the first cycle whose clock time is >= at_ns (the time cycle()
/// is given: wbc_board gives the time since its loop started).
struct MissionItem {
  std::uint64_t at_ns = 0;
  CommandKind kind = CommandKind::kNone;
  std::array<double, 10> v{};
  double duration_s = 0.0;
};

struct Mission {
  static constexpr int kMaxItems = 32;
  std::array<MissionItem, kMaxItems> items{};
  int count = 0;  ///< sorted by at_ns (the parser sorts)
};

enum class EventKind : std::uint8_t {
  kStartup = 0,      ///< waiting for the nodes
  kNodesPresent = 1, ///< every node healthy: holding (value: cycles it took)
  kStartupTimeout = 2,  ///< missing_joints / missing_sensors name who never became healthy
  kHandover = 3,     ///< hold -> balance (value: largest per-joint torque step, N m)
  kRefused = 4,      ///< a command refused in this mode (command, mode), or by the controller (flags = its ConfigError)
  kFault = 5,        ///< -> damping (source, index, health, fault_code, flags)
  kReenabled = 6,
  kCommand = 7,      ///< a command executed (command)
  kStopped = 8,
};

enum class FaultSource : std::uint8_t {
  kNone = 0,
  kJoint = 1,        ///< index: joint; health, fault_code: its state
  kImu = 2,
  kForceTorque = 3,  ///< index: sensor (0 left foot, 1 right foot)
  kJointDriver = 4,  ///< its safe mode (bus-off, a stale joint, a babbling node)
  kController = 5,   ///< its latched safe mode; flags: its fault flags
  kOperator = 6,
  kDriverError = 7,  ///< the joint driver went to its error state (a failed bus)
};

struct FirmwareEvent {
  EventKind kind = EventKind::kStartup;
  FaultSource source = FaultSource::kNone;
  CommandKind command = CommandKind::kNone;
  FirmwareMode mode = FirmwareMode::kStartup;  ///< the mode after the event
  ChannelHealth health = ChannelHealth::kOk;
  int index = -1;
  std::uint16_t fault_code = 0;
  std::uint32_t flags = 0;
  std::uint32_t missing_joints = 0;  ///< bit j: joint j not healthy (startup timeout)
  std::uint8_t missing_sensors = 0;  ///< bit 0: IMU, bit 1 + i: F/T sensor i
  std::uint64_t cycle = 0;
  std::uint64_t time_ns = 0;
  double value = 0.0;
};

/// Lock-free single-producer (the cycle) / single-consumer (a logger thread) ring of events.
/// A full ring drops the event and counts it (never blocks the cycle).
class EventRing {
 public:
  static constexpr std::uint32_t kCapacity = 256;
  bool push(const FirmwareEvent& e) {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= kCapacity) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    items_[head % kCapacity] = e;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool pop(FirmwareEvent& e) {
    const std::uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    e = items_[tail % kCapacity];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  std::uint32_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::array<FirmwareEvent, kCapacity> items_{};
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};
  std::atomic<std::uint32_t> dropped_{0};
};

/// One line of text for an event, e.g. "cycle 1234 t=1.234 s: FAULT: joint 3 (l_knee) stale:
/// damping". Host-side logging only (snprintf).
inline void formatEvent(const FirmwareEvent& e, char* buf, std::size_t size);

struct FirmwareConfig {
  HoldConfig hold{};                        ///< start-up check and hold
  double fault_damping_Nm_s_per_rad = 5.0;  ///< damping mode (the core's safe-mode damping)
};

/// The per-cycle work, in stopwatch time (ns): read (joints, IMU, F/T), control (supervisor,
/// mailbox, controller), write (joint commands).
struct CycleBudget {
  hal::LatencyHistogram read, control, write, total;
  std::uint64_t balance_cycles = 0;
  hal::LatencyHistogram balance_control;  ///< control time of the cycles in balance only
};

class BoardFirmware {
 public:
  using Mailbox = control::ControllerMailbox<tl::BalanceController>;
  static constexpr int NJ = tl::kNumJoints;
  static constexpr int NFT = tl::kNumForceTorque;

  /// Configure-time: validates and configures the controller. Returns its check.
  control::ConfigCheck configure(const tl::Model& model, const tl::BalanceConfig& balance, const FirmwareConfig& config,
                                 const Mission& mission) {
    config_ = config;
    hold_ = HoldController<NJ>(config.hold);
    mission_ = mission;
    next_item_ = 0;
    mode_ = FirmwareMode::kStartup;
    return controller_.configure(model, balance);
  }
  /// The clock the cycle budget is measured with (wall time; e.g. MonotonicClock). Optional.
  void setStopwatch(hal::Clock* stopwatch) { stopwatch_ = stopwatch; }

  /// From any thread: a supervisor command (kBalance, kDamp, kReenable, kStop), taken by the
  /// next cycle. A second post before that replaces the first.
  void post(CommandKind c) { pending_.store(static_cast<std::uint8_t>(c), std::memory_order_release); }
  /// Runtime controller commands from one other thread (the core's SPSC mailbox).
  Mailbox& mailbox() { return mailbox_; }

  /// One cycle at clock time now_ns (the snapshot's timestamp) and loop cycle `cycle` (its
  /// sequence number). Returns false once the loop should stop (kStop, or the joint driver's
  /// error state). Allocation-free, non-blocking.
  bool cycle(std::uint64_t now_ns, std::uint64_t cycle, hal::JointBus<NJ>& joints, hal::ImuSource& imu,
             hal::ForceTorqueSource<NFT>& ft) {
    const std::uint64_t t0 = stamp();
    const hal::HalStatus rj = joints.read(snapshot_.joints);
    imu.read(snapshot_.imu);
    ft.read(snapshot_.force_torque);
    snapshot_.timestamp_ns = now_ns;
    snapshot_.sequence = static_cast<std::uint32_t>(cycle);
    now_ns_ = now_ns;
    cycle_ = cycle;
    const std::uint64_t t1 = stamp();
    bool keep_running = true;
    if (rj == hal::HalStatus::kBusFailed || joints.state() == hal::LifecycleState::kError) {
      if (mode_ != FirmwareMode::kDamping) fault(FaultSource::kDriverError, -1, ChannelHealth::kFault, 0, 0);
      keep_running = false;
    }
    const CommandKind op = static_cast<CommandKind>(pending_.exchange(0, std::memory_order_acq_rel));
    if (op != CommandKind::kNone) keep_running = execute(op, nullptr, joints) && keep_running;
    while (next_item_ < mission_.count && mission_.items[static_cast<std::size_t>(next_item_)].at_ns <= now_ns) {
      const MissionItem& item = mission_.items[static_cast<std::size_t>(next_item_++)];
      keep_running = execute(item.kind, &item, joints) && keep_running;
    }
    supervise(joints);
    const std::uint64_t t2 = stamp();
    joints.write(command_);
    const std::uint64_t t3 = stamp();
    for (int j = 0; j < NJ; ++j) last_torque_[static_cast<std::size_t>(j)] = commandedTorque(j);
    // The activation reference of a handover in the next cycle: the controller's freshness
    // check takes the activation snapshot as the previous one, so the first step must get a
    // newer one (this cycle's, stepped right after activation, would count as repeated).
    previous_ = snapshot_;
    have_previous_ = true;
    if (stopwatch_ != nullptr) {
      budget_.read.add(t1 - t0);
      budget_.control.add(t2 - t1);
      budget_.write.add(t3 - t2);
      budget_.total.add(t3 - t0);
      if (mode_ == FirmwareMode::kBalance) {
        ++budget_.balance_cycles;
        budget_.balance_control.add(t2 - t1);
      }
    }
    return keep_running && !stop_;
  }

  FirmwareMode mode() const { return mode_; }
  const tl::BalanceController& controller() const { return controller_; }
  const tl::Snapshot& snapshot() const { return snapshot_; }
  const tl::Command& command() const { return command_; }
  const ControllerStatus& controllerStatus() const { return status_; }
  const HoldController<NJ>& hold() const { return hold_; }
  EventRing& events() { return events_; }
  const CycleBudget& budget() const { return budget_; }
  /// Cycle of the handover (-1: none yet) and its largest per-joint torque step, N m.
  std::int64_t handoverCycle() const { return handover_cycle_; }
  double handoverTorqueStepNm() const { return handover_step_Nm_; }
  /// Largest per-joint torque step between consecutive commands while balancing, N m.
  double maxBalanceTorqueStepNm() const { return max_balance_step_Nm_; }
  /// First cycle in damping after hold or balance (-1: never) and its cause.
  std::int64_t firstFaultCycle() const { return first_fault_cycle_; }
  FaultSource firstFaultSource() const { return first_fault_source_; }
  std::uint64_t faults() const { return faults_; }
  std::uint64_t refusals() const { return refusals_; }
  std::uint64_t holdEntries() const { return hold_entries_; }
  std::uint64_t reenables() const { return reenables_; }
  std::int64_t firstHoldCycle() const { return first_hold_cycle_; }
  /// Largest number of cycles between the last cycle with every node kOk and a fault.
  std::int64_t worstDetectionCycles() const { return worst_detection_cycles_; }

 private:
  std::uint64_t stamp() const { return stopwatch_ != nullptr ? stopwatch_->nowNs() : 0; }

  double commandedTorque(int j) const {
    return command_.mode[static_cast<std::size_t>(j)] == JointMode::kTorque ? command_.torque_Nm[j] : 0.0;
  }

  void emit(EventKind kind, FaultSource source = FaultSource::kNone, CommandKind command = CommandKind::kNone) {
    FirmwareEvent e;
    e.kind = kind;
    e.source = source;
    e.command = command;
    e.mode = mode_;
    e.cycle = cycle_;
    e.time_ns = now_ns_;
    pending_event_ = e;
  }
  void push() { events_.push(pending_event_); }

  void refuse(CommandKind c, std::uint32_t why = 0) {
    ++refusals_;
    emit(EventKind::kRefused, FaultSource::kNone, c);
    pending_event_.flags = why;
    push();
  }

  /// The first joint that is not usable (stale, missing, faulted), or -1.
  int unusableJoint() const {
    for (int j = 0; j < NJ; ++j) {
      const ChannelHealth h = snapshot_.joints.health[static_cast<std::size_t>(j)];
      if (h != ChannelHealth::kOk && h != ChannelHealth::kHeld) return j;
    }
    return -1;
  }
  static bool usable(ChannelHealth h) { return h == ChannelHealth::kOk || h == ChannelHealth::kHeld; }
  bool sensorsUsable() const {
    if (!usable(snapshot_.imu.health)) return false;
    for (const auto& f : snapshot_.force_torque)
      if (!usable(f.health)) return false;
    return true;
  }
  bool sensorsHealthy() const {
    if (snapshot_.imu.health != ChannelHealth::kOk) return false;
    for (const auto& f : snapshot_.force_torque)
      if (f.health != ChannelHealth::kOk) return false;
    return true;
  }

  void fault(FaultSource source, int index, ChannelHealth health, std::uint16_t code, std::uint32_t flags) {
    fault_from_hold_ = mode_ == FirmwareMode::kHold && hold_.mode() == BoardMode::kDamping;
    if (mode_ == FirmwareMode::kHold || mode_ == FirmwareMode::kBalance) {
      const std::int64_t since_ok = static_cast<std::int64_t>(cycle_) - last_all_ok_cycle_;
      if (since_ok > worst_detection_cycles_) worst_detection_cycles_ = since_ok;
    }
    mode_ = FirmwareMode::kDamping;
    ++faults_;
    if (first_fault_cycle_ < 0) {
      first_fault_cycle_ = static_cast<std::int64_t>(cycle_);
      first_fault_source_ = source;
    }
    emit(EventKind::kFault, source);
    pending_event_.index = index;
    pending_event_.health = health;
    pending_event_.fault_code = code;
    pending_event_.flags = flags;
    push();
  }

  /// The first unusable node as a fault (after hold or balance lost it).
  void faultFromHealth(const hal::JointBus<NJ>& joints) {
    const int j = unusableJoint();
    if (j >= 0) {
      const auto k = static_cast<std::size_t>(j);
      fault(FaultSource::kJoint, j, snapshot_.joints.health[k], snapshot_.joints.fault_code[k], 0);
    } else if (!usable(snapshot_.imu.health)) {
      fault(FaultSource::kImu, 0, snapshot_.imu.health, 0, 0);
    } else if (!sensorsUsable()) {
      int i = 0;
      while (i < NFT && usable(snapshot_.force_torque[static_cast<std::size_t>(i)].health)) ++i;
      fault(FaultSource::kForceTorque, i, snapshot_.force_torque[static_cast<std::size_t>(i < NFT ? i : 0)].health, 0, 0);
    } else if (joints.safeMode()) {
      fault(FaultSource::kJointDriver, -1, ChannelHealth::kOk, 0, 0);
    } else {
      fault(FaultSource::kController, -1, ChannelHealth::kOk, 0, status_.fault_flags);
    }
  }

  bool execute(CommandKind c, const MissionItem* item, hal::JointBus<NJ>& joints) {
    const auto done = [&] {
      emit(EventKind::kCommand, FaultSource::kNone, c);
      push();
    };
    switch (c) {
      case CommandKind::kNone: return true;
      case CommandKind::kStop:
        stop_ = true;
        emit(EventKind::kStopped, FaultSource::kOperator, c);
        push();
        return false;
      case CommandKind::kBalance:
        if (mode_ != FirmwareMode::kHold) {
          refuse(c);
          return true;
        }
        handover_ = true;  // in supervise(), after this cycle's health checks
        return true;
      case CommandKind::kDamp:
        if (mode_ != FirmwareMode::kDamping) fault(FaultSource::kOperator, -1, ChannelHealth::kOk, 0, 0);
        return true;
      case CommandKind::kReenable:
        if (mode_ != FirmwareMode::kDamping || !joints.requestReenable()) {
          refuse(c);
          return true;
        }
        hold_ = HoldController<NJ>(config_.hold);
        reenabled(c);
        return true;
      default: break;
    }
    // Controller commands: only while balancing (the controller holds the references).
    if (mode_ != FirmwareMode::kBalance || item == nullptr) {
      refuse(c);
      return true;
    }
    const std::array<double, 10>& v = item->v;
    const Vector3 d(v[0], v[1], v[2]);
    control::ConfigCheck check;
    switch (c) {
      case CommandKind::kComMove:
        if (!controller_.setComSetpoint(controller_.telemetry().com_desired_W + d, item->duration_s))
          check.error = control::ConfigError::kCommandRefused;
        break;
      case CommandKind::kApproach: check = controller_.beginApproach(control::GraspSpec{}); break;
      case CommandKind::kGrasp: {
        control::ObjectInertia o;
        o.mass_kg = v[0];
        o.com_O_m = Vector3(v[1], v[2], v[3]);
        o.inertia_com_O_kgm2 << v[4], v[7], v[8], v[7], v[5], v[9], v[8], v[9], v[6];
        check = controller_.closeGrasp(o, item->duration_s);
        break;
      }
      case CommandKind::kObjectMove: {
        Pose X = controller_.telemetry().dual_arm.X_W_object_desired;
        X.translation += d;
        check = controller_.setObjectSetpoint(X, item->duration_s);
        break;
      }
      case CommandKind::kLoadShare: check = controller_.setLoadShare(v[0], item->duration_s); break;
      case CommandKind::kRelease: check = controller_.releaseGrasp(d, item->duration_s); break;
      default: break;
    }
    if (!check.ok()) refuse(c, static_cast<std::uint32_t>(check.error));
    else done();
    return true;
  }

  void reenabled(CommandKind c) {
    controller_.deactivate();
    mode_ = FirmwareMode::kStartup;
    ++reenables_;
    emit(EventKind::kReenabled, FaultSource::kNone, c);
    push();
  }

  void fillDamping() {
    for (int j = 0; j < NJ; ++j) {
      command_.mode[static_cast<std::size_t>(j)] = JointMode::kDamping;
      command_.torque_Nm[j] = 0.0;
      command_.damping_Nm_s_per_rad[j] = config_.fault_damping_Nm_s_per_rad;
    }
    command_.sequence = static_cast<std::uint32_t>(cycle_);
  }

  void supervise(hal::JointBus<NJ>& joints) {
    if (!started_) {
      started_ = true;
      emit(EventKind::kStartup);
      push();
    }
    if (unusableJoint() < 0 && sensorsHealthy()) {
      bool all_ok = true;
      for (int j = 0; j < NJ; ++j) all_ok = all_ok && snapshot_.joints.health[static_cast<std::size_t>(j)] == ChannelHealth::kOk;
      if (all_ok) last_all_ok_cycle_ = static_cast<std::int64_t>(cycle_);
    }
    switch (mode_) {
      case FirmwareMode::kStartup:
      case FirmwareMode::kHold: {
        const bool startup = mode_ == FirmwareMode::kStartup;
        if (!startup && handover_) {
          handover_ = false;
          if (!usable(snapshot_.imu.health) || !sensorsUsable() || unusableJoint() >= 0 || joints.safeMode()) {
            refuse(CommandKind::kBalance);
          } else if (!have_previous_ || controller_.activate(previous_) != Status::kOk) {
            refuse(CommandKind::kBalance, 1);
          } else {
            mode_ = FirmwareMode::kBalance;
            handover_cycle_ = static_cast<std::int64_t>(cycle_);
            stepController(joints);
            double step = 0.0;
            for (int j = 0; j < NJ; ++j) step = std::fmax(step, std::fabs(commandedTorque(j) - last_torque_[static_cast<std::size_t>(j)]));
            handover_step_Nm_ = step;
            emit(EventKind::kHandover, FaultSource::kNone, CommandKind::kBalance);
            pending_event_.value = step;
            push();
            return;
          }
        }
        handover_ = false;
        bool want_reenable = false;
        hold_.step(snapshot_.joints, joints.safeMode(), command_, want_reenable,
                   startup ? sensorsHealthy() : sensorsUsable());
        if (want_reenable && joints.requestReenable()) hold_.reenabled();
        if (hold_.mode() == BoardMode::kHolding && startup) {
          mode_ = FirmwareMode::kHold;
          ++hold_entries_;
          if (first_hold_cycle_ < 0) first_hold_cycle_ = static_cast<std::int64_t>(cycle_);
          emit(EventKind::kNodesPresent);
          pending_event_.value = static_cast<double>(hold_.waitingCycles());
          push();
        } else if (hold_.mode() == BoardMode::kDamping) {
          if (startup) startupTimeout();
          else faultFromHealth(joints);
          fillDamping();
        }
        return;
      }
      case FirmwareMode::kBalance:
        if (unusableJoint() >= 0 || !sensorsUsable() || joints.safeMode()) {
          faultFromHealth(joints);
          fillDamping();
          return;
        }
        stepController(joints);
        if (controller_.safeMode()) {
          fault(FaultSource::kController, -1, ChannelHealth::kOk, 0, status_.fault_flags);
          fillDamping();
        }
        return;
      case FirmwareMode::kDamping:
        if (fault_from_hold_ && config_.hold.auto_reenable_cycles > 0) {
          // A fault while holding (not balancing: a robot that fell is re-enabled by the
          // operator only): the hold controller's automatic re-enable after healthy cycles.
          bool want_reenable = false;
          hold_.step(snapshot_.joints, joints.safeMode(), command_, want_reenable, sensorsHealthy());
          if (want_reenable && joints.requestReenable()) {
            hold_.reenabled();
            fault_from_hold_ = false;
            reenabled(CommandKind::kNone);
          }
        }
        fillDamping();
        return;
    }
  }

  void stepController(hal::JointBus<NJ>&) {
    mailbox_.apply(controller_);
    controller_.step(snapshot_, command_, status_);
    command_.sequence = static_cast<std::uint32_t>(cycle_);
    if (handover_cycle_ >= 0 && static_cast<std::int64_t>(cycle_) > handover_cycle_) {
      for (int j = 0; j < NJ; ++j)
        max_balance_step_Nm_ =
            std::fmax(max_balance_step_Nm_, std::fabs(commandedTorque(j) - last_torque_[static_cast<std::size_t>(j)]));
    }
  }

  void startupTimeout() {
    mode_ = FirmwareMode::kDamping;
    ++faults_;
    emit(EventKind::kStartupTimeout);
    for (int j = 0; j < NJ; ++j)
      if (snapshot_.joints.health[static_cast<std::size_t>(j)] != ChannelHealth::kOk) pending_event_.missing_joints |= 1u << j;
    if (snapshot_.imu.health != ChannelHealth::kOk) pending_event_.missing_sensors |= 1u;
    for (int i = 0; i < NFT; ++i)
      if (snapshot_.force_torque[static_cast<std::size_t>(i)].health != ChannelHealth::kOk)
        pending_event_.missing_sensors = static_cast<std::uint8_t>(pending_event_.missing_sensors | (2u << i));
    push();
  }

  FirmwareConfig config_{};
  HoldController<NJ> hold_{HoldConfig{}};
  tl::BalanceController controller_;
  Mailbox mailbox_;
  Mission mission_{};
  int next_item_ = 0;
  tl::Snapshot snapshot_;
  tl::Snapshot previous_;  ///< the last cycle's snapshot (the handover's activation reference)
  bool have_previous_ = false;
  tl::Command command_;
  ControllerStatus status_;
  std::array<double, NJ> last_torque_{};
  FirmwareMode mode_ = FirmwareMode::kStartup;
  std::atomic<std::uint8_t> pending_{0};
  bool handover_ = false;
  bool stop_ = false;
  bool started_ = false;
  std::uint64_t now_ns_ = 0, cycle_ = 0;
  std::int64_t handover_cycle_ = -1;
  double handover_step_Nm_ = 0.0, max_balance_step_Nm_ = 0.0;
  std::int64_t first_fault_cycle_ = -1;
  FaultSource first_fault_source_ = FaultSource::kNone;
  std::uint64_t faults_ = 0, refusals_ = 0, hold_entries_ = 0, reenables_ = 0;
  std::int64_t first_hold_cycle_ = -1, last_all_ok_cycle_ = 0, worst_detection_cycles_ = 0;
  bool fault_from_hold_ = false;
  hal::Clock* stopwatch_ = nullptr;
  EventRing events_;
  FirmwareEvent pending_event_{};
  CycleBudget budget_{};
};

inline const char* describe(CommandKind k) {
  switch (k) {
    case CommandKind::kNone: return "none";
    case CommandKind::kBalance: return "balance";
    case CommandKind::kDamp: return "damp";
    case CommandKind::kReenable: return "reenable";
    case CommandKind::kStop: return "stop";
    case CommandKind::kComMove: return "com";
    case CommandKind::kApproach: return "approach";
    case CommandKind::kGrasp: return "grasp";
    case CommandKind::kObjectMove: return "object";
    case CommandKind::kLoadShare: return "loadshare";
    case CommandKind::kRelease: return "release";
  }
  return "unknown";
}

inline const char* describeHealth(ChannelHealth h) {
  switch (h) {
    case ChannelHealth::kOk: return "ok";
    case ChannelHealth::kHeld: return "held";
    case ChannelHealth::kStale: return "stale";
    case ChannelHealth::kFault: return "faulted";
    case ChannelHealth::kMissing: return "missing";
  }
  return "unknown";
}

inline void formatEvent(const FirmwareEvent& e, char* buf, std::size_t size) {
  int n = std::snprintf(buf, size, "cycle %llu t=%.3f s: ", static_cast<unsigned long long>(e.cycle),
                        static_cast<double>(e.time_ns) * 1e-9);
  if (n < 0 || static_cast<std::size_t>(n) >= size) return;
  char* p = buf + n;
  const std::size_t left = size - static_cast<std::size_t>(n);
  switch (e.kind) {
    case EventKind::kStartup:
      std::snprintf(p, left, "startup: waiting for %d joints, the IMU and %d F/T sensors", tl::kNumJoints, tl::kNumForceTorque);
      break;
    case EventKind::kNodesPresent:
      std::snprintf(p, left, "startup: all %d nodes present and healthy (after %.0f cycles); holding the posture",
                    tl::kNumJoints + 1 + tl::kNumForceTorque, e.value);
      break;
    case EventKind::kStartupTimeout: {
      int m = std::snprintf(p, left, "startup FAILED: not healthy:");
      for (int j = 0; j < tl::kNumJoints && m > 0 && static_cast<std::size_t>(m) < left; ++j)
        if ((e.missing_joints & (1u << j)) != 0) m += std::snprintf(p + m, left - static_cast<std::size_t>(m), " joint %d (%s)", j, tl::kJointNames[j]);
      if ((e.missing_sensors & 1u) != 0 && m > 0 && static_cast<std::size_t>(m) < left) m += std::snprintf(p + m, left - static_cast<std::size_t>(m), " IMU");
      for (int i = 0; i < tl::kNumForceTorque && m > 0 && static_cast<std::size_t>(m) < left; ++i)
        if ((e.missing_sensors & (2u << i)) != 0) m += std::snprintf(p + m, left - static_cast<std::size_t>(m), " F/T %d (%s foot)", i, i == 0 ? "left" : "right");
      if (m > 0 && static_cast<std::size_t>(m) < left) std::snprintf(p + m, left - static_cast<std::size_t>(m), "; damping");
      break;
    }
    case EventKind::kHandover:
      std::snprintf(p, left, "balance: handed over from hold to the balancing controller (largest torque step %.3f N m)", e.value);
      break;
    case EventKind::kRefused:
      std::snprintf(p, left, "command '%s' refused in mode %s%s", describe(e.command), describe(e.mode),
                    e.flags != 0 ? " (the controller refused it)" : "");
      break;
    case EventKind::kFault:
      switch (e.source) {
        case FaultSource::kJoint:
          std::snprintf(p, left, "FAULT: joint %d (%s) %s (code 0x%X): damping", e.index, tl::kJointNames[e.index],
                        describeHealth(e.health), e.fault_code);
          break;
        case FaultSource::kImu: std::snprintf(p, left, "FAULT: IMU %s: damping", describeHealth(e.health)); break;
        case FaultSource::kForceTorque:
          std::snprintf(p, left, "FAULT: F/T sensor %d (%s foot) %s: damping", e.index, e.index == 0 ? "left" : "right",
                        describeHealth(e.health));
          break;
        case FaultSource::kJointDriver: std::snprintf(p, left, "FAULT: joint driver in safe mode: damping"); break;
        case FaultSource::kController:
          std::snprintf(p, left, "FAULT: controller safe mode (flags 0x%X): damping", e.flags);
          break;
        case FaultSource::kOperator: std::snprintf(p, left, "operator: damping"); break;
        case FaultSource::kDriverError: std::snprintf(p, left, "FAULT: joint driver error state (a bus failed): damping"); break;
        case FaultSource::kNone: std::snprintf(p, left, "FAULT: damping"); break;
      }
      break;
    case EventKind::kReenabled: std::snprintf(p, left, "re-enabled: startup again"); break;
    case EventKind::kCommand: std::snprintf(p, left, "command '%s' executed", describe(e.command)); break;
    case EventKind::kStopped: std::snprintf(p, left, "stop requested"); break;
  }
}

}  // namespace wbc::board
