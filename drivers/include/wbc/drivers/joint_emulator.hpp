#pragma once
/// The joint emulator: the joints' side of the protocol, for tests and bring-up without a robot.
///
///   EmulatedJointNode  one joint drive: motor model (J qdd = tau - b qd), torque modes, its
///                      own watchdog (3 control ticks without a valid command latch it into
///                      damping with a torque cap until a command slot asks to clear the latch)
///   FaultInjector      deterministic faults on the emulated wire, per joint or per bus:
///                      drop, delay, duplicate, reorder, corrupt, masquerade, drive fault,
///                      babble
///   EmulatorBus        the nodes of one bus: checks command frames end to end (CRC, alive
///                      counter, age) and answers each valid one with one state frame per node
///   JointEmulator      EmulatorBus instances on SocketCAN: lockstep (service()) or free-running
///                      in its own thread (run())
/// Pure parts allocate nothing; JointEmulator allocates nothing after open().
#include <array>
#include <atomic>
#include <cstdint>

#include "wbc/drivers/can_frame.hpp"
#include "wbc/drivers/e2e.hpp"
#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/joint_protocol.hpp"
#include "wbc/drivers/sensor_protocol.hpp"
#include "wbc/drivers/socketcan.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

struct EmulatedJointConfig {
  double inertia_kg_m2 = 0.05;          ///< link + reflected rotor inertia about the joint axis
  double viscous_Nm_s_per_rad = 0.4;
  double torque_limit_Nm = 150.0;       ///< drive saturation
  double safe_damping_Nm_s_per_rad = 5.0;  ///< damping applied when latched
  double safe_torque_cap_Nm = 20.0;     ///< |tau| cap in damping mode and when latched
  int watchdog_ticks = 3;               ///< ticks without a valid command before latching
  double initial_position_rad = 0.0;
  double ambient_degC = 30.0;
  double heating_degC_per_Nm2_s = 0.002;
  double cooling_time_constant_s = 60.0;
  /// The node's motion comes from outside (a simulated plant, via setMeasured()): ticks run the
  /// watchdog and the mode logic only, the motor model is not integrated.
  bool external_motion = false;
};

/// One emulated joint. Time comes in as now_ns; the node ticks every period_ns.
class EmulatedJointNode {
 public:
  void reset(const EmulatedJointConfig& config, std::uint64_t period_ns, std::uint64_t now_ns);
  /// Integrates the motor model and runs the watchdog for every tick up to now_ns.
  void advanceTo(std::uint64_t now_ns);
  /// A command slot that passed the bus's end-to-end checks.
  void applyCommand(const proto::CommandSlot& slot, std::uint8_t command_counter);
  /// The state frame content to send now (advances the alive counter).
  proto::StateFrameData nextState();
  /// A drive fault code to report (0 = none); from the fault injector.
  void setDriveFault(std::uint8_t code) { drive_fault_ = code; }
  /// external_motion: what the joint's sensors measure now (reported by nextState()).
  void setMeasured(double position_rad, double velocity_rad_s, double torque_Nm) {
    q_ = position_rad;
    qd_ = velocity_rad_s;
    tau_ = torque_Nm;
  }

  bool latched() const { return latched_; }
  double position_rad() const { return q_; }
  double velocity_rad_s() const { return qd_; }
  double appliedTorque_Nm() const { return tau_; }
  JointMode appliedMode() const { return latched_ ? JointMode::kDamping : command_.mode; }
  const proto::CommandSlot& lastCommand() const { return command_; }
  std::uint8_t lastCommandCounter() const { return echo_; }
  bool everCommanded() const { return ever_commanded_; }
  std::uint64_t latchEvents() const { return latch_events_; }
  std::uint64_t unlatchEvents() const { return unlatch_events_; }
  std::uint64_t commandsApplied() const { return commands_applied_; }
  std::uint64_t ticks() const { return ticks_; }
  /// Alive counter the next state frame will carry.
  std::uint8_t nextAliveCounter() const { return alive_; }
  /// Present temperature of the motor model, degC.
  double temperature_degC() const { return temperature_degC_; }

 private:
  void tick();
  EmulatedJointConfig cfg_{};
  std::uint64_t period_ns_ = 1'000'000;
  std::uint64_t next_tick_ns_ = 0;
  double q_ = 0.0;
  double qd_ = 0.0;
  double tau_ = 0.0;
  double temperature_degC_ = 30.0;
  proto::CommandSlot command_{};
  bool command_since_tick_ = false;
  bool ever_commanded_ = false;
  int missed_ticks_ = 0;
  bool latched_ = false;
  std::uint8_t alive_ = 0;
  std::uint8_t echo_ = 0;
  std::uint8_t drive_fault_ = 0;
  std::uint64_t latch_events_ = 0;
  std::uint64_t unlatch_events_ = 0;
  std::uint64_t commands_applied_ = 0;
  std::uint64_t ticks_ = 0;
};

/// Frames in flight with the node they belong to (0 = command frame) and their arrival time.
struct TimedFrame {
  CanFrame frame;
  std::uint64_t arrival_ns = 0;
  int node = 0;
};

template <int N>
struct FrameQueue {
  std::array<TimedFrame, N> items{};
  int count = 0;
  std::uint64_t overflows = 0;
  bool push(const TimedFrame& f) {
    if (count >= N) {
      ++overflows;
      return false;
    }
    items[static_cast<std::size_t>(count++)] = f;
    return true;
  }
  void clear() { count = 0; }
};
using OutQueue = FrameQueue<64>;

enum class FaultKind : std::uint8_t {
  kDrop = 0,        ///< the frame never arrives (a silent node, or one falling silent)
  kDelay = 1,       ///< arrives param cycles late
  kDuplicate = 2,   ///< arrives twice
  kReorder = 3,     ///< arrives after the stream's next frame
  kCorrupt = 4,     ///< bit param of the payload flipped (CRC left as it was)
  kMasquerade = 5,  ///< also sent on the identifier of node param (insertion, wrong source)
  kDriveFault = 6,  ///< the node reports drive fault code param
  kBabble = 7,      ///< a babbling node: each state frame is sent 1 + param times (param 0..30)
};
enum class FaultTarget : std::uint8_t { kState = 0, kCommand = 1 };

struct FaultRule {
  FaultKind kind = FaultKind::kDrop;
  FaultTarget target = FaultTarget::kState;
  int bus = 0;
  int node = 0;  ///< 1..8: that joint; 0: every node of the bus (state faults)
  std::uint64_t first_cycle = 0;
  std::uint64_t last_cycle = UINT64_MAX;  ///< inclusive
  int param = 0;
};

/// Deterministic wire faults, switched by emulator cycle. Fixed capacity, no allocation.
class FaultInjector {
 public:
  static constexpr int kMaxRules = 16;
  static constexpr int kMaxHeld = 128;

  bool add(const FaultRule& rule);
  void clear();
  int numRules() const { return num_rules_; }

  /// Passes one frame of (target, bus, node) at `cycle` through the active rules into out.
  void process(FaultTarget target, int bus, const TimedFrame& f, std::uint64_t cycle, OutQueue& out);
  /// Moves held frames of (target, bus) that are due at `cycle` into out, oldest first.
  void release(FaultTarget target, int bus, std::uint64_t cycle, OutQueue& out);
  /// The drive fault code rule for (bus, node) at cycle (0 = none).
  std::uint8_t driveFault(int bus, int node, std::uint64_t cycle) const;

  std::uint64_t injected(FaultKind k) const { return injected_[static_cast<std::size_t>(k)]; }
  std::uint64_t heldOverflows() const { return held_overflows_; }

 private:
  struct Held {
    TimedFrame frame;
    FaultTarget target = FaultTarget::kState;
    int bus = 0;
    std::uint64_t due_cycle = 0;
    bool after_next = false;  ///< reorder: release right after the stream's next frame
  };
  bool matches(const FaultRule& r, FaultTarget target, int bus, int node, std::uint64_t cycle) const;
  void hold(const Held& h);
  std::array<FaultRule, kMaxRules> rules_{};
  int num_rules_ = 0;
  std::array<Held, kMaxHeld> held_{};
  int num_held_ = 0;
  std::uint64_t held_overflows_ = 0;
  std::array<std::uint64_t, 8> injected_{};
};

/// Per-bus counters of the emulator (they only grow).
struct EmulatorBusCounters {
  std::uint64_t commands_received = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t malformed = 0;      ///< wrong id/length/layout, slot count != node count
  std::uint64_t repeated = 0;
  std::uint64_t reordered = 0;
  std::uint64_t too_old = 0;
  std::uint64_t lost = 0;
  std::uint64_t stale = 0;          ///< older than max_command_age when processed
  std::uint64_t states_sent = 0;
  std::uint64_t send_failed = 0;
  std::uint64_t queue_overflows = 0;  ///< frames dropped by the emulator's own fixed queues (must stay 0)
  std::uint64_t sensor_frames_sent = 0;  ///< IMU / F/T frames (sensor_protocol.hpp) answered
};

/// The emulated nodes of one bus and its command-side end-to-end checks.
class EmulatorBus {
 public:
  void configure(int bus, int num_nodes, const EmulatedJointConfig& node_config, std::uint64_t period_ns,
                 std::uint64_t max_command_age_ns, std::uint64_t now_ns);
  /// A sensor node (node 1 of the sensor block, sensor::sensorId(bus, 1)) on this bus: kind 0
  /// none (the default), sensor::SensorKind kImu or kForceTorque. It answers every accepted
  /// command frame after the joints with one frame that echoes the command's counter: a robot
  /// standing still (IMU: identity orientation, no rotation, specific force +g along z; F/T: half
  /// of the weight given, N, on z). false (nothing changed) for an unknown kind.
  bool setSensor(std::uint8_t kind, double standing_force_N = 375.0);
  /// What the sensor node reports from now on, instead of the standing-still values (a
  /// simulated plant's IMU or F/T sample; only the one of the node's kind is used).
  void setImuSample(const sensor::ImuFrameData& sample) {
    imu_sample_ = sample;
    have_sample_ = true;
  }
  void setForceTorqueSample(const Vector6& wrench_sensor) {
    ft_sample_ = wrench_sensor;
    have_sample_ = true;
  }
  /// Deferred answers (a plant stepped between a command and its answer, as in lockstep with a
  /// simulator): an accepted command is applied but not answered; answerDeferred() then sends
  /// one answer set (every node's state, then the sensor frame) for the latest accepted one.
  void setDeferredAnswers(bool deferred) { deferred_ = deferred; }
  /// Deferred answers: late state frames due now, then the answers (if a command was accepted
  /// since the last call), through the fault injector, into out.
  void answerDeferred(FaultInjector& faults, std::uint64_t now_ns, std::uint64_t cycle, OutQueue& out);
  /// Advances every node to now_ns (motor model, watchdog).
  void advanceTo(std::uint64_t now_ns);
  /// One frame received on the bus at arrival_ns, processed at now_ns; answers go to out.
  void onFrame(const CanFrame& frame, std::uint64_t arrival_ns, std::uint64_t now_ns, std::uint64_t cycle,
               const FaultInjector* faults, OutQueue& out);

  /// One emulator cycle of this bus, I/O-free: delayed command frames due now, then the
  /// frames received (in arrival order), go through the fault injector and are processed;
  /// late state frames due now, then the answers (through the injector), go to out.
  void serviceCycle(FaultInjector& faults, const TimedFrame* received, int num_received, std::uint64_t now_ns,
                    std::uint64_t cycle, OutQueue& out);

  int bus() const { return bus_; }
  int numNodes() const { return num_nodes_; }
  EmulatedJointNode& node(int n) { return nodes_[static_cast<std::size_t>(n - 1)]; }
  const EmulatedJointNode& node(int n) const { return nodes_[static_cast<std::size_t>(n - 1)]; }
  EmulatorBusCounters& counters() { return counters_; }
  const EmulatorBusCounters& counters() const { return counters_; }

 private:
  int bus_ = 0;
  int num_nodes_ = 0;
  std::uint64_t max_command_age_ns_ = 0;
  SequenceChecker sequence_;
  std::array<EmulatedJointNode, proto::kMaxNodesPerBus> nodes_{};
  EmulatorBusCounters counters_;
  /// Every node's state frame, then the sensor frame, answering the command command_counter.
  void answer(std::uint8_t command_counter, std::uint64_t now_ns, OutQueue& out);
  std::uint8_t sensor_kind_ = 0;
  std::uint8_t sensor_counter_ = 0;
  double standing_force_N_ = 375.0;
  sensor::ImuFrameData imu_sample_{};
  Vector6 ft_sample_ = Vector6::Zero();
  bool have_sample_ = false;
  bool deferred_ = false;
  bool answer_pending_ = false;
  std::uint8_t pending_counter_ = 0;
};

struct JointEmulatorConfig {
  int num_buses = 0;
  std::array<char[kInterfaceNameCapacity], proto::kMaxBuses> interfaces{};
  std::array<int, proto::kMaxBuses> nodes_per_bus{};
  EmulatedJointConfig node{};
  std::uint64_t period_ns = 1'000'000;
  std::uint64_t max_command_age_ns = 1'500'000;  ///< a command older than this when processed is rejected
  /// Per bus: the sensor node it serves (EmulatorBus::setSensor; 0 none, the default).
  std::array<std::uint8_t, proto::kMaxBuses> sensor_kind{};
};

/// Emulator config matching a driver config (same interfaces and node counts).
JointEmulatorConfig emulatorConfigFor(const JointDriverConfig& driver);

class JointEmulator {
 public:
  /// Opens one socket per bus (filter: that bus's command identifier). May allocate.
  hal::HalStatus open(const JointEmulatorConfig& config, std::uint64_t now_ns);
  void close();

  /// Lockstep: runs the emulator's cycle `cycle` at virtual time now_ns: advances the nodes,
  /// takes the frames waiting in the sockets (and those collected by collect()), runs
  /// EmulatorBus::serviceCycle and sends the answers. Returns the number of frames sent.
  int service(std::uint64_t now_ns, std::uint64_t cycle);
  /// Lockstep helper: moves the frames waiting in bus b's socket into its pending queue
  /// (arrival = now_ns) without processing them; returns the pending count.
  int collect(int b, std::uint64_t now_ns);
  /// Deferred answers (EmulatorBus::setDeferredAnswers, set on every bus): processes the frames
  /// collected so far (checks, fault injection, commands applied) without answering.
  void acceptCollected(std::uint64_t now_ns, std::uint64_t cycle);
  /// Deferred answers: sends every bus's answer set (EmulatorBus::answerDeferred), then `extra`
  /// (e.g. the lockstep time frame, extra[b] on bus b; nullptr: none). Returns frames sent.
  int sendDeferredAnswers(std::uint64_t now_ns, std::uint64_t cycle, const CanFrame* extra);
  /// Blocks until a frame is waiting on any bus or timeout_ns passed (wall time).
  void waitReadable(std::int64_t timeout_ns);
  /// Free-running until stop: answers commands as they arrive, ticks every period
  /// (CLOCK_MONOTONIC), checks command age with the kernel receive stamps. Blocks.
  void run(const std::atomic<bool>& stop);

  FaultInjector& faults() { return faults_; }
  EmulatorBus& bus(int b) { return buses_[static_cast<std::size_t>(b)]; }
  const EmulatorBus& bus(int b) const { return buses_[static_cast<std::size_t>(b)]; }
  int numBuses() const { return config_.num_buses; }
  const SocketCanTransport& transport(int b) const { return transports_[static_cast<std::size_t>(b)]; }
  /// Sums of all buses.
  EmulatorBusCounters totalCounters() const;
  std::uint64_t totalLatchEvents() const;

 private:
  int drain(int b, std::uint64_t now_ns, bool use_kernel_age);
  int answer(int b, std::uint64_t now_ns, std::uint64_t cycle);
  int sendOut(int b);
  JointEmulatorConfig config_{};
  std::array<EmulatorBus, proto::kMaxBuses> buses_{};
  std::array<SocketCanTransport, proto::kMaxBuses> transports_{};
  std::array<OutQueue, proto::kMaxBuses> pending_{};
  FaultInjector faults_;
  OutQueue out_;
};

}  // namespace wbc::drivers
