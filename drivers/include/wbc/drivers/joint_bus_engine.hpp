#pragma once
/// The controller side of the joint protocol over several CAN FD buses, without any I/O: it
/// takes received frames in and gives frames to send out, and keeps per-joint health, the
/// per-bus error state machine, safe mode and the counters. The SocketCAN joint driver wraps
/// it around sockets; tests and the fuzzer drive it directly. Fixed-size; after configure()
/// nothing allocates.
///
/// Cycle: frames arrive through onFrame() at any time; finishRead() closes the measurement
/// side of a cycle (health, hold/stale, bus state timers); buildCommands() and noteSent()
/// form the command side. A state frame counts as fresh only when it echoes the counter of the
/// last command sent on its bus.
#include <array>
#include <cstdint>

#include "wbc/core/io_types.hpp"
#include "wbc/drivers/can_frame.hpp"
#include "wbc/drivers/e2e.hpp"
#include "wbc/drivers/error_frames.hpp"
#include "wbc/drivers/joint_protocol.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

inline constexpr int kMaxJoints = 32;
inline constexpr int kInterfaceNameCapacity = 16;  ///< IFNAMSIZ, terminating zero included

struct BusLayout {
  char interface[kInterfaceNameCapacity] = {};  ///< e.g. "can0"
  int num_nodes = 0;                            ///< 1..proto::kMaxNodesPerBus
  /// Joint index (controller order) of node i + 1, i.e. of command slot i.
  std::array<int, proto::kMaxNodesPerBus> joint_of_node{};
};

struct JointDriverConfig {
  int num_buses = 0;
  std::array<BusLayout, proto::kMaxBuses> buses{};
  /// A joint whose frame is missing is reported kHeld (last value) for this many cycles, then
  /// kStale. 0..10. On an error-passive bus the budget is 0: a missing frame is stale at once.
  int hold_cycles = 2;
  std::array<double, kMaxJoints> torque_limit_Nm{};  ///< |torque| sent is clamped to this; > 0
  double max_damping_Nm_s_per_rad = 50.0;             ///< commanded damping is clamped to this
  double safe_damping_Nm_s_per_rad = 2.0;             ///< damping sent in safe mode
  bool safe_mode_on_stale = true;  ///< a stale (or, after the startup grace, missing) joint latches safe mode
  int restart_holdoff_cycles = 100;     ///< bus-off: cycles before the driver asks for a restart
  int max_bus_off_events = 3;           ///< per activation and bus; one more fails the bus
  int recovery_timeout_cycles = 500;    ///< after a restart: no valid frame for this long fails the bus
  int reenable_cycles = 20;             ///< how long clear-latch requests are sent after a re-enable
  // Bus fault classes (docs/drivers.md, "Bus fault classes"): a degraded bus keeps running but
  // gets no hold budget, so any missing frame on it is stale, and safe mode, at once.
  int error_burst_threshold = 5;   ///< protocol errors (bit, stuff, form, CRC, other) within the window -> degraded; 1..1000
  int error_window_cycles = 10;    ///< the burst window, cycles; 1..kMaxErrorWindowCycles
  int degraded_clear_cycles = 100; ///< error-free cycles that end a degradation; 1..1000000
  /// Babbling node: more frames than this on one node's identifier within one cycle (the
  /// protocol allows 1: one answer per command; the default tolerates a late answer and a
  /// duplicate on top), or on the bus's unknown identifiers. 1..255.
  int babble_max_frames_per_cycle = 3;
  int babble_clear_cycles = 100;   ///< cycles within the rate that clear a babbling node; 1..1000000
};

inline constexpr int kMaxErrorWindowCycles = 64;

/// Counters per joint. They only ever grow (across activations too).
struct JointCounters {
  std::uint64_t frames_accepted = 0;  ///< CRC, layout and alive counter ok, fresh
  std::uint64_t crc_errors = 0;       ///< corrupted
  std::uint64_t wrong_source = 0;     ///< a valid frame of another node on this node's identifier
  std::uint64_t malformed = 0;        ///< not FD, wrong length, reserved bits, bad mode
  std::uint64_t repeated = 0;         ///< alive counter seen before
  std::uint64_t reordered = 0;        ///< older counter arriving after a newer one
  std::uint64_t too_old = 0;
  std::uint64_t lost = 0;             ///< counters that never arrived
  std::uint64_t delayed = 0;          ///< valid, in sequence, but answering an older command
  std::uint64_t held_cycles = 0;
  std::uint64_t stale_events = 0;     ///< transitions into kStale
  std::uint64_t stale_cycles = 0;
  std::uint64_t missing_cycles = 0;
  std::uint64_t node_fault_events = 0;  ///< transitions into a node-reported fault
  std::uint64_t babbling_events = 0;    ///< transitions into babbling (too many frames per cycle)
  std::uint64_t babbling_cycles = 0;    ///< cycles reported kFault / kDriverBabbling
};

/// Fault codes the driver itself reports in JointReading::fault_code (with kFault). Above the
/// wire's 8-bit range (joint_protocol.hpp, proto::fault), so they never mix with a node's codes.
namespace driver_fault {
inline constexpr std::uint16_t kBabbling = 0x101;  ///< the node sends more frames per cycle than the protocol allows
}  // namespace driver_fault

/// The controller's error state as its error frames report it, plus the driver's restart steps.
enum class BusState : std::uint8_t {
  kActive = 0,
  kErrorPassive = 1,  ///< degraded: still used, but no value is held on this bus
  kBusOff = 2,        ///< no traffic; joints stale; safe mode; restart after the holdoff
  kRecovering = 3,    ///< restart requested: commands go out, waiting for a valid frame
  kFailed = 4,        ///< restart budget used up or recovery timed out: the driver must be reset
  kErrorWarning = 5,  ///< an error counter reached 96: hold budget cut to 1 cycle
};

const char* describe(BusState s);

/// Why the driver degraded a bus (its own assessment, next to the controller's BusState).
enum class BusDegradation : std::uint8_t {
  kNone = 0,
  kErrorBurst = 1,          ///< error_burst_threshold protocol errors within error_window_cycles
  kNoAck = 2,               ///< a frame we sent was not acknowledged (nodes unpowered, cable cut)
  kTransceiver = 3,         ///< the transceiver reports a wiring fault
  kTxTimeout = 4,           ///< the controller could not send within its timeout
  kControllerOverflow = 5,  ///< frames lost in the CAN controller's buffers
  kSocketOverflow = 6,      ///< frames dropped by the kernel's socket receive queue
  kBabblingNode = 7,        ///< a node over its frame rate
  kBabblingForeign = 8,     ///< unknown identifiers over the rate (a foreign node or cross-wiring)
};

const char* describe(BusDegradation d);

/// Counters per bus. They only ever grow.
struct BusCounters {
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_failed = 0;          ///< send refused (queue full, interface down)
  std::uint64_t unknown_id = 0;         ///< state-block identifier of no node on this bus
  std::uint64_t error_frames = 0;
  std::uint64_t error_warning = 0;
  std::uint64_t error_passive = 0;
  std::uint64_t back_to_active = 0;
  std::uint64_t bus_off = 0;
  std::uint64_t restarted = 0;          ///< CAN_ERR_RESTARTED seen
  std::uint64_t restarts_requested = 0;
  std::uint64_t protocol_errors = 0;    ///< protocol violations, no-ack, tx timeouts, overflows, ...
  std::uint64_t bit_errors = 0;
  std::uint64_t stuff_errors = 0;
  std::uint64_t form_errors = 0;
  std::uint64_t crc_errors = 0;         ///< protocol errors located in the CRC field
  std::uint64_t ack_errors = 0;         ///< no ACK, or an error in the ACK slot or delimiter
  std::uint64_t tx_timeouts = 0;
  std::uint64_t transceiver_errors = 0;
  std::uint64_t controller_overflows = 0;
  std::uint64_t lost_arbitration = 0;   ///< normal CAN behaviour; counted only
  std::uint64_t error_bursts = 0;       ///< windows that reached error_burst_threshold
  std::uint64_t degraded_events = 0;    ///< transitions into degraded
  std::uint64_t degraded_cycles = 0;
  std::uint64_t babbling_events = 0;    ///< a node of this bus started babbling
  std::uint64_t babbling_foreign_events = 0;  ///< unknown identifiers over the rate
  std::uint64_t commands_sanitized = 0; ///< slots whose non-finite command was replaced by damping
  std::uint64_t torque_clamped = 0;     ///< slots clamped to the torque or damping limit
  std::uint64_t safe_mode_commands = 0; ///< command frames sent in safe mode
  std::uint64_t socket_drops = 0;       ///< frames the kernel dropped from a full receive queue
};

/// The measurement of one joint as the engine holds it.
struct JointReading {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_Nm = 0.0;
  float temperature_degC = 0.0f;
  ChannelHealth health = ChannelHealth::kMissing;
  std::uint16_t fault_code = 0;
  JointMode node_mode = JointMode::kDisabled;  ///< mode the node reports it applies
  std::uint64_t rx_stamp_ns = 0;               ///< kernel receive time of the value (CLOCK_REALTIME)
};

class JointBusEngine {
 public:
  /// Validates config for num_joints joints (each mapped to exactly one bus slot).
  hal::HalStatus configure(const JointDriverConfig& config, int num_joints);
  /// Resets the run-time state (not the counters). All joints kMissing, all buses kActive,
  /// safe mode off, latch release requested for the first reenable_cycles cycles.
  void activate();

  /// One received frame of `bus` (data or error frame); rx_stamp_ns from the kernel.
  void onFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns);
  /// The kernel's cumulative receive-queue drop count of bus's socket (SO_RXQ_OVFL).
  void onSocketDrops(int bus, std::uint32_t total_dropped);
  /// Closes the measurement side of a cycle: health of every joint, bus state timers.
  void finishRead();

  /// Builds this cycle's command frame for every bus that may send (send[b]). Inputs are in
  /// joint order (num_joints entries). Non-finite values become damping, torque and damping
  /// are clamped, safe mode overrides everything with damping. Returns kSafeMode when safe
  /// mode overrode the command, else kOk.
  hal::HalStatus buildCommands(const JointMode* mode, const double* torque_Nm, const double* damping_Nm_s_per_rad,
                               std::array<CanFrame, proto::kMaxBuses>& frames, std::array<bool, proto::kMaxBuses>& send);
  /// The transport's verdict on the frame buildCommands() gave for bus.
  void noteSent(int bus, bool sent);

  /// Asks to leave safe mode and release the nodes' watchdog latches. Refused (false) unless
  /// every bus is active or error-passive and every joint delivered a fresh frame this cycle
  /// (a node latched by its watchdog counts as fresh).
  bool requestReenable();

  /// True once for each restart the engine wants the transport to request (bus-off holdoff over).
  bool takeRestartRequest(int bus);

  bool safeMode() const { return safe_mode_; }
  /// A bus failed for good; the owner should go to its error state.
  bool fatal() const { return fatal_; }
  int numJoints() const { return num_joints_; }
  int numBuses() const { return config_.num_buses; }
  const JointDriverConfig& config() const { return config_; }
  const JointReading& reading(int joint) const { return joints_[static_cast<std::size_t>(joint)].reading; }
  const JointCounters& jointCounters(int joint) const { return joints_[static_cast<std::size_t>(joint)].counters; }
  const BusCounters& busCounters(int bus) const { return buses_[static_cast<std::size_t>(bus)].counters; }
  BusState busState(int bus) const { return buses_[static_cast<std::size_t>(bus)].state; }
  /// The bus is degraded (no hold budget) and why; kNone when not.
  BusDegradation busDegradation(int bus) const {
    const BusRuntime& b = buses_[static_cast<std::size_t>(bus)];
    return b.degraded_cycles_left > 0 ? b.degradation : BusDegradation::kNone;
  }
  /// The joint's node is currently treated as babbling (reported kFault / kBabbling).
  bool babbling(int joint) const { return joints_[static_cast<std::size_t>(joint)].babble_cycles_left > 0; }
  /// Counter of the last command frame sent on bus.
  std::uint8_t lastCommandCounter(int bus) const { return buses_[static_cast<std::size_t>(bus)].last_sent_counter; }
  /// A command frame went out on bus since activation (so lastCommandCounter() means one).
  bool commandSent(int bus) const { return buses_[static_cast<std::size_t>(bus)].sent_since_activation; }
  std::uint64_t cycle() const { return cycle_; }
  /// Sums over all joints / buses (for logs and tests).
  JointCounters totalJointCounters() const;
  BusCounters totalBusCounters() const;

 private:
  struct JointRuntime {
    SequenceChecker sequence;
    JointReading reading;
    proto::StateFrameData fresh_frame;
    std::uint64_t fresh_stamp_ns = 0;
    bool fresh = false;
    bool ever_received = false;
    std::uint32_t cycles_since_fresh = 0;
    int bus = 0;
    int node = 0;
    std::uint32_t frames_this_cycle = 0;   ///< frames on the node's identifier since the last finishRead
    std::uint32_t babble_cycles_left = 0;  ///< > 0: babbling; counts down in cycles within the rate
    JointCounters counters;
  };
  struct BusRuntime {
    BusState state = BusState::kActive;
    std::uint8_t next_counter = 0;
    std::uint8_t last_sent_counter = 0;
    bool sent_since_activation = false;
    std::uint32_t cycles_in_state = 0;
    int bus_off_events = 0;
    bool valid_since_restart = false;
    bool restart_request = false;
    std::uint32_t socket_drops_seen = 0;
    // Fault classes: this cycle's events, the burst window, the degradation.
    std::uint32_t protocol_errors_this_cycle = 0;
    std::uint32_t unknown_this_cycle = 0;
    BusDegradation pending_degradation = BusDegradation::kNone;  ///< an immediate class seen this cycle
    std::array<std::uint16_t, kMaxErrorWindowCycles> window{};  ///< protocol errors per cycle, ring
    int window_next = 0;
    std::uint32_t degraded_cycles_left = 0;
    BusDegradation degradation = BusDegradation::kNone;
    BusCounters counters;
  };

  void onErrorFrame(BusRuntime& bus, const BusErrorEvents& e);
  void degrade(BusRuntime& bus, BusDegradation why);
  void closeBusFaultWindow(BusRuntime& bus);
  void setBusState(BusRuntime& bus, BusState s);
  void onStateFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns);

  JointDriverConfig config_{};
  int num_joints_ = 0;
  bool configured_ = false;
  std::array<JointRuntime, kMaxJoints> joints_{};
  std::array<BusRuntime, proto::kMaxBuses> buses_{};
  bool safe_mode_ = false;
  bool fatal_ = false;
  int reenable_cycles_left_ = 0;
  std::uint64_t cycle_ = 0;
};

/// Copies the engine's readings into the core's measurement type (joint order).
template <int NJ>
void exportMeasurements(const JointBusEngine& engine, JointMeasurements<NJ>& out) {
  for (int j = 0; j < NJ; ++j) {
    const JointReading& r = engine.reading(j);
    const auto k = static_cast<std::size_t>(j);
    out.position_rad[j] = r.position_rad;
    out.velocity_rad_s[j] = r.velocity_rad_s;
    out.torque_Nm[j] = r.torque_Nm;
    out.temperature_degC[k] = r.temperature_degC;
    out.health[k] = r.health;
    out.fault_code[k] = r.fault_code;
  }
}

/// The bus layout of a robot configuration ([[buses]] in its robot.toml, generated as kNumBuses,
/// kBusNodeCounts and kBusJointOfNode in wbc/generated/<robot>_description.hpp; docs/robots.md):
/// node i + 1 of bus b is joint joint_of_node[node_counts[0] + ... + node_counts[b - 1] + i], and
/// interfaces[b] names bus b. The other fields keep their defaults, and torque_limit_Nm is 0:
/// the caller sets the limits. A bus count outside 1..kMaxBuses, a node count outside
/// 1..kMaxNodesPerBus or a null pointer gives num_buses = 0, which configure() refuses
/// (kInvalidConfig); configure() also refuses a joint on no bus or on two.
JointDriverConfig driverConfigFromBuses(int num_buses, const int* node_counts, const int* joint_of_node,
                                        const char* const* interfaces);

/// The TORO-like robot's 4 buses (models/toro_like/robot.toml): bus 0 left leg (joints 0-5),
/// bus 1 right leg (6-11), bus 2 torso yaw and right arm (12-18), bus 3 left arm (19-24), with
/// its peak torques as limits. interfaces[b] names bus b.
JointDriverConfig toroLikeDriverConfig(const char* const interfaces[4]);

}  // namespace wbc::drivers
