#include "wbc/drivers/joint_bus_engine.hpp"

#include "wbc/generated/toro_like_description.hpp"

#include <cmath>
#include <cstring>

namespace wbc::drivers {

using hal::HalStatus;

const char* describe(BusState s) {
  switch (s) {
    case BusState::kActive: return "active";
    case BusState::kErrorPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
    case BusState::kRecovering: return "recovering";
    case BusState::kFailed: return "failed";
    case BusState::kErrorWarning: return "error-warning";
  }
  return "unknown";
}

const char* describe(BusDegradation d) {
  switch (d) {
    case BusDegradation::kNone: return "none";
    case BusDegradation::kErrorBurst: return "protocol error burst";
    case BusDegradation::kNoAck: return "no ACK";
    case BusDegradation::kTransceiver: return "transceiver fault";
    case BusDegradation::kTxTimeout: return "TX timeout";
    case BusDegradation::kControllerOverflow: return "controller overflow";
    case BusDegradation::kSocketOverflow: return "socket queue overflow";
    case BusDegradation::kBabblingNode: return "babbling node";
    case BusDegradation::kBabblingForeign: return "babbling foreign identifiers";
  }
  return "unknown";
}

namespace {

// Counter structs hold only uint64 fields: sums and comparisons work field-blind.
template <class T>
void addCounters(T& total, const T& c) {
  static_assert(sizeof(T) % sizeof(std::uint64_t) == 0, "counter structs hold only uint64");
  std::uint64_t t[sizeof(T) / 8];
  std::uint64_t a[sizeof(T) / 8];
  std::memcpy(t, &total, sizeof(T));
  std::memcpy(a, &c, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 8; ++i) t[i] += a[i];
  std::memcpy(&total, t, sizeof(T));
}

}  // namespace

HalStatus JointBusEngine::configure(const JointDriverConfig& config, int num_joints) {
  configured_ = false;
  if (num_joints < 1 || num_joints > kMaxJoints) return HalStatus::kInvalidConfig;
  if (config.num_buses < 1 || config.num_buses > proto::kMaxBuses) return HalStatus::kInvalidConfig;
  if (config.hold_cycles < 0 || config.hold_cycles > 10) return HalStatus::kInvalidConfig;
  if (config.restart_holdoff_cycles < 1 || config.max_bus_off_events < 0 || config.recovery_timeout_cycles < 1 ||
      config.reenable_cycles < 1)
    return HalStatus::kInvalidConfig;
  if (config.error_burst_threshold < 1 || config.error_burst_threshold > 1000 || config.error_window_cycles < 1 ||
      config.error_window_cycles > kMaxErrorWindowCycles || config.degraded_clear_cycles < 1 ||
      config.degraded_clear_cycles > 1'000'000 || config.babble_max_frames_per_cycle < 1 ||
      config.babble_max_frames_per_cycle > 255 || config.babble_clear_cycles < 1 || config.babble_clear_cycles > 1'000'000)
    return HalStatus::kInvalidConfig;
  if (!(config.safe_damping_Nm_s_per_rad >= 0.0) || !(config.max_damping_Nm_s_per_rad >= 0.0) ||
      !std::isfinite(config.safe_damping_Nm_s_per_rad) || !std::isfinite(config.max_damping_Nm_s_per_rad))
    return HalStatus::kInvalidConfig;
  std::array<int, kMaxJoints> mapped{};
  for (int b = 0; b < config.num_buses; ++b) {
    const BusLayout& bus = config.buses[static_cast<std::size_t>(b)];
    const std::size_t name_len = strnlen(bus.interface, kInterfaceNameCapacity);
    if (name_len == 0 || name_len >= static_cast<std::size_t>(kInterfaceNameCapacity)) return HalStatus::kInvalidInterface;
    if (bus.num_nodes < 1 || bus.num_nodes > proto::kMaxNodesPerBus) return HalStatus::kInvalidConfig;
    for (int n = 0; n < bus.num_nodes; ++n) {
      const int j = bus.joint_of_node[static_cast<std::size_t>(n)];
      if (j < 0 || j >= num_joints) return HalStatus::kUnknownJoint;
      if (mapped[static_cast<std::size_t>(j)]++ != 0) return HalStatus::kJointMappedTwice;
    }
  }
  for (int j = 0; j < num_joints; ++j) {
    if (mapped[static_cast<std::size_t>(j)] == 0) return HalStatus::kJointNotMapped;
    const double lim = config.torque_limit_Nm[static_cast<std::size_t>(j)];
    if (!(lim > 0.0) || !std::isfinite(lim)) return HalStatus::kInvalidConfig;
  }
  config_ = config;
  num_joints_ = num_joints;
  for (int b = 0; b < config.num_buses; ++b) {
    const BusLayout& bus = config.buses[static_cast<std::size_t>(b)];
    for (int n = 0; n < bus.num_nodes; ++n) {
      JointRuntime& jr = joints_[static_cast<std::size_t>(bus.joint_of_node[static_cast<std::size_t>(n)])];
      jr.bus = b;
      jr.node = n + 1;
    }
  }
  configured_ = true;
  activate();
  return HalStatus::kOk;
}

void JointBusEngine::activate() {
  for (int j = 0; j < num_joints_; ++j) {
    JointRuntime& jr = joints_[static_cast<std::size_t>(j)];
    jr.sequence.reset();
    jr.reading = JointReading{};
    jr.fresh = false;
    jr.ever_received = false;
    jr.cycles_since_fresh = 0;
    jr.frames_this_cycle = 0;
    jr.babble_cycles_left = 0;
  }
  for (int b = 0; b < config_.num_buses; ++b) {
    BusRuntime& br = buses_[static_cast<std::size_t>(b)];
    br.protocol_errors_this_cycle = 0;
    br.unknown_this_cycle = 0;
    br.pending_degradation = BusDegradation::kNone;
    br.window.fill(0);
    br.window_next = 0;
    br.degraded_cycles_left = 0;
    br.degradation = BusDegradation::kNone;
    br.state = BusState::kActive;
    br.sent_since_activation = false;
    br.cycles_in_state = 0;
    br.bus_off_events = 0;
    br.valid_since_restart = false;
    br.restart_request = false;
  }
  safe_mode_ = false;
  fatal_ = false;
  reenable_cycles_left_ = config_.reenable_cycles;  // activation is the operator's enable
  cycle_ = 0;
}

void JointBusEngine::setBusState(BusRuntime& bus, BusState s) {
  if (bus.state == s) return;
  bus.state = s;
  bus.cycles_in_state = 0;
}

void JointBusEngine::onErrorFrame(BusRuntime& bus, const BusErrorEvents& e) {
  BusCounters& c = bus.counters;
  ++c.error_frames;
  if (e.error_warning) ++c.error_warning;
  if (e.error_passive) ++c.error_passive;
  if (e.back_to_active) ++c.back_to_active;
  if (e.restarted) ++c.restarted;
  if (e.protocol_violation || e.no_ack || e.tx_timeout || e.controller_overflow || e.transceiver ||
      e.lost_arbitration || e.bus_error)
    ++c.protocol_errors;
  if (e.bit_error) ++c.bit_errors;
  if (e.stuff_error) ++c.stuff_errors;
  if (e.form_error) ++c.form_errors;
  if (e.crc_error) ++c.crc_errors;
  if (e.ack_error) ++c.ack_errors;
  if (e.tx_timeout) ++c.tx_timeouts;
  if (e.transceiver) ++c.transceiver_errors;
  if (e.controller_overflow) ++c.controller_overflows;
  if (e.lost_arbitration) ++c.lost_arbitration;
  // Reactions (closed at finishRead): classes that mean frames did not get through degrade the
  // bus at once; single bit/stuff/form/CRC errors are retransmitted by the controller and only
  // a burst of them degrades it.
  BusDegradation immediate = BusDegradation::kNone;
  if (e.ack_error) immediate = BusDegradation::kNoAck;
  else if (e.transceiver) immediate = BusDegradation::kTransceiver;
  else if (e.tx_timeout) immediate = BusDegradation::kTxTimeout;
  else if (e.controller_overflow) immediate = BusDegradation::kControllerOverflow;
  if (immediate != BusDegradation::kNone && bus.pending_degradation == BusDegradation::kNone)
    bus.pending_degradation = immediate;
  if ((e.protocol_violation && !e.ack_error) || e.bus_error) ++bus.protocol_errors_this_cycle;
  if (e.bus_off) {
    ++c.bus_off;
    if (bus.state != BusState::kBusOff && bus.state != BusState::kFailed) {
      ++bus.bus_off_events;
      safe_mode_ = true;
      if (bus.bus_off_events > config_.max_bus_off_events) {
        setBusState(bus, BusState::kFailed);
        fatal_ = true;
      } else {
        setBusState(bus, BusState::kBusOff);
      }
    }
    return;  // a bus-off frame may carry stale controller bits; they are not acted on
  }
  if (e.restarted && bus.state == BusState::kBusOff) {
    setBusState(bus, BusState::kRecovering);  // the kernel restarted the controller (restart-ms)
    bus.valid_since_restart = false;
    return;
  }
  // The controller's error state follows the latest state it reports (up and down).
  const bool running =
      bus.state == BusState::kActive || bus.state == BusState::kErrorWarning || bus.state == BusState::kErrorPassive;
  if (!running) return;
  if (e.error_passive) setBusState(bus, BusState::kErrorPassive);
  else if (e.error_warning) setBusState(bus, BusState::kErrorWarning);
  else if (e.back_to_active) setBusState(bus, BusState::kActive);
}

void JointBusEngine::degrade(BusRuntime& bus, BusDegradation why) {
  if (bus.degraded_cycles_left == 0) ++bus.counters.degraded_events;
  bus.degradation = why;
  bus.degraded_cycles_left = static_cast<std::uint32_t>(config_.degraded_clear_cycles);
}

void JointBusEngine::closeBusFaultWindow(BusRuntime& bus) {
  const int window = config_.error_window_cycles;
  bus.window[static_cast<std::size_t>(bus.window_next)] =
      static_cast<std::uint16_t>(bus.protocol_errors_this_cycle > 0xFFFFu ? 0xFFFFu : bus.protocol_errors_this_cycle);
  bus.window_next = (bus.window_next + 1) % window;
  std::uint32_t in_window = 0;
  for (int i = 0; i < window; ++i) in_window += bus.window[static_cast<std::size_t>(i)];
  const bool errors_now = bus.protocol_errors_this_cycle > 0;
  const bool burst = errors_now && in_window >= static_cast<std::uint32_t>(config_.error_burst_threshold);
  if (burst && !(bus.degraded_cycles_left > 0 && bus.degradation == BusDegradation::kErrorBurst)) ++bus.counters.error_bursts;
  if (bus.pending_degradation != BusDegradation::kNone) degrade(bus, bus.pending_degradation);
  else if (burst) degrade(bus, BusDegradation::kErrorBurst);
  else if (errors_now && bus.degraded_cycles_left > 0) bus.degraded_cycles_left = static_cast<std::uint32_t>(config_.degraded_clear_cycles);
  else if (bus.degraded_cycles_left > 0) --bus.degraded_cycles_left;
  if (bus.unknown_this_cycle > static_cast<std::uint32_t>(config_.babble_max_frames_per_cycle)) {
    ++bus.counters.babbling_foreign_events;
    degrade(bus, BusDegradation::kBabblingForeign);
  }
  bus.protocol_errors_this_cycle = 0;
  bus.unknown_this_cycle = 0;
  bus.pending_degradation = BusDegradation::kNone;
}

void JointBusEngine::onSocketDrops(int bus, std::uint32_t total_dropped) {
  if (bus < 0 || bus >= config_.num_buses) return;
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  if (total_dropped > br.socket_drops_seen) {
    br.counters.socket_drops += total_dropped - br.socket_drops_seen;
    br.socket_drops_seen = total_dropped;
    if (br.pending_degradation == BusDegradation::kNone) br.pending_degradation = BusDegradation::kSocketOverflow;
  }
}

void JointBusEngine::onFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns) {
  if (!configured_ || bus < 0 || bus >= config_.num_buses) return;
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  ++br.counters.rx_frames;
  if ((frame.flags & CanFrame::kError) != 0) {
    BusErrorEvents e;
    if (decodeErrorFrame(frame, e)) {
      onErrorFrame(br, e);
    } else {
      ++br.counters.error_frames;
      ++br.counters.protocol_errors;
    }
    return;
  }
  onStateFrame(bus, frame, rx_stamp_ns);
}

void JointBusEngine::onStateFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns) {
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  int id_bus = 0;
  int id_node = 0;
  const BusLayout& layout = config_.buses[static_cast<std::size_t>(bus)];
  if ((frame.flags & (CanFrame::kExtended | CanFrame::kRemote)) != 0 || !proto::parseStateId(frame.id, id_bus, id_node) ||
      id_bus != bus || id_node > layout.num_nodes) {
    ++br.counters.unknown_id;
    ++br.unknown_this_cycle;
    return;
  }
  JointRuntime& jr = joints_[static_cast<std::size_t>(layout.joint_of_node[static_cast<std::size_t>(id_node - 1)])];
  JointCounters& c = jr.counters;
  ++jr.frames_this_cycle;  // whatever its content: the rate is what a babbling node gives away
  proto::StateFrameData d;
  switch (proto::decodeState(frame, bus, id_node, d)) {
    case proto::DecodeStatus::kOk: break;
    case proto::DecodeStatus::kCrcMismatch: ++c.crc_errors; return;
    case proto::DecodeStatus::kWrongSource: ++c.wrong_source; return;
    default: ++c.malformed; return;
  }
  const SequenceChecker::Result r = jr.sequence.check(d.counter);
  c.lost += r.newly_lost;
  switch (r.verdict) {
    case SequenceVerdict::kRepeated: ++c.repeated; return;
    case SequenceVerdict::kReordered: ++c.reordered; return;
    case SequenceVerdict::kTooOld: ++c.too_old; return;
    default: break;
  }
  if (br.state == BusState::kRecovering) br.valid_since_restart = true;
  if (!br.sent_since_activation || d.echo != br.last_sent_counter) {
    ++c.delayed;  // in sequence, but it answers an older command (or none of ours)
    return;
  }
  jr.fresh = true;
  jr.fresh_frame = d;
  jr.fresh_stamp_ns = rx_stamp_ns;
}

void JointBusEngine::finishRead() {
  if (!configured_) return;
  // Fault classes and babbling first: they set this cycle's hold budgets.
  for (int b = 0; b < config_.num_buses; ++b) closeBusFaultWindow(buses_[static_cast<std::size_t>(b)]);
  for (int j = 0; j < num_joints_; ++j) {
    JointRuntime& jr = joints_[static_cast<std::size_t>(j)];
    BusRuntime& br = buses_[static_cast<std::size_t>(jr.bus)];
    if (jr.frames_this_cycle > static_cast<std::uint32_t>(config_.babble_max_frames_per_cycle)) {
      if (jr.babble_cycles_left == 0) {
        ++jr.counters.babbling_events;
        ++br.counters.babbling_events;
      }
      jr.babble_cycles_left = static_cast<std::uint32_t>(config_.babble_clear_cycles);
      degrade(br, BusDegradation::kBabblingNode);
      safe_mode_ = true;  // a babbling node can starve the whole bus: nothing on it is trusted
    } else if (jr.babble_cycles_left > 0) {
      --jr.babble_cycles_left;
    }
    jr.frames_this_cycle = 0;
  }
  bool any_unusable = false;
  for (int j = 0; j < num_joints_; ++j) {
    JointRuntime& jr = joints_[static_cast<std::size_t>(j)];
    JointReading& out = jr.reading;
    JointCounters& c = jr.counters;
    const BusRuntime& br = buses_[static_cast<std::size_t>(jr.bus)];
    const bool bus_dead = br.state == BusState::kBusOff || br.state == BusState::kFailed;
    const ChannelHealth before = out.health;
    if (jr.babble_cycles_left > 0) {
      // Its frames are not used (they may be anyone's); the last good values stay for logs.
      out.health = ChannelHealth::kFault;
      out.fault_code = driver_fault::kBabbling;
      ++c.babbling_cycles;
      ++jr.cycles_since_fresh;
      jr.fresh = false;
      continue;
    }
    if (jr.fresh && !bus_dead) {
      const proto::StateFrameData& d = jr.fresh_frame;
      ++c.frames_accepted;
      out.position_rad = d.position_rad;
      out.velocity_rad_s = d.velocity_rad_s;
      out.torque_Nm = d.torque_Nm;
      out.temperature_degC = static_cast<float>(d.temperature_degC);
      out.fault_code = d.fault_code;
      out.node_mode = d.mode;
      out.rx_stamp_ns = jr.fresh_stamp_ns;
      out.health = d.fault ? ChannelHealth::kFault : ChannelHealth::kOk;
      if (d.fault && before != ChannelHealth::kFault) ++c.node_fault_events;
      jr.ever_received = true;
      jr.cycles_since_fresh = 0;
    } else if (!jr.ever_received) {
      out.health = ChannelHealth::kMissing;
      ++c.missing_cycles;
      ++jr.cycles_since_fresh;
      // Startup grace: the first answers need one command and one cycle.
      if (jr.cycles_since_fresh > static_cast<std::uint32_t>(config_.hold_cycles) + 1) any_unusable = true;
    } else {
      ++jr.cycles_since_fresh;
      const bool degraded = br.degraded_cycles_left > 0;
      const int budget = (bus_dead || br.state == BusState::kErrorPassive || degraded) ? 0
                         : br.state == BusState::kErrorWarning ? (config_.hold_cycles < 1 ? config_.hold_cycles : 1)
                                                               : config_.hold_cycles;
      if (jr.cycles_since_fresh <= static_cast<std::uint32_t>(budget)) {
        out.health = ChannelHealth::kHeld;
        ++c.held_cycles;
      } else {
        if (before != ChannelHealth::kStale) {
          ++c.stale_events;
          jr.sequence.resync();  // accept the node's next frame whatever its counter
        }
        out.health = ChannelHealth::kStale;
        ++c.stale_cycles;
        any_unusable = true;
      }
    }
    jr.fresh = false;
  }
  if (any_unusable && config_.safe_mode_on_stale) safe_mode_ = true;

  for (int b = 0; b < config_.num_buses; ++b) {
    BusRuntime& br = buses_[static_cast<std::size_t>(b)];
    if (br.degraded_cycles_left > 0) ++br.counters.degraded_cycles;
    ++br.cycles_in_state;
    if (br.state == BusState::kBusOff && br.cycles_in_state >= static_cast<std::uint32_t>(config_.restart_holdoff_cycles)) {
      br.restart_request = true;
      ++br.counters.restarts_requested;
      br.valid_since_restart = false;
      setBusState(br, BusState::kRecovering);
    } else if (br.state == BusState::kRecovering) {
      if (br.valid_since_restart) {
        setBusState(br, BusState::kActive);
      } else if (br.cycles_in_state > static_cast<std::uint32_t>(config_.recovery_timeout_cycles)) {
        setBusState(br, BusState::kFailed);
        fatal_ = true;
      }
    }
  }
  if (reenable_cycles_left_ > 0) --reenable_cycles_left_;
  ++cycle_;
}

HalStatus JointBusEngine::buildCommands(const JointMode* mode, const double* torque_Nm, const double* damping_Nm_s_per_rad,
                                        std::array<CanFrame, proto::kMaxBuses>& frames,
                                        std::array<bool, proto::kMaxBuses>& send) {
  send.fill(false);
  if (!configured_) return HalStatus::kNotActive;
  for (int b = 0; b < config_.num_buses; ++b) {
    BusRuntime& br = buses_[static_cast<std::size_t>(b)];
    if (br.state == BusState::kBusOff || br.state == BusState::kFailed) continue;
    const BusLayout& layout = config_.buses[static_cast<std::size_t>(b)];
    proto::CommandFrameData d;
    d.counter = br.next_counter;
    d.num_slots = static_cast<std::uint8_t>(layout.num_nodes);
    for (int n = 0; n < layout.num_nodes; ++n) {
      const auto j = static_cast<std::size_t>(layout.joint_of_node[static_cast<std::size_t>(n)]);
      proto::CommandSlot& s = d.slots[static_cast<std::size_t>(n)];
      s.clear_latch = reenable_cycles_left_ > 0;
      if (safe_mode_) {
        s.mode = JointMode::kDamping;
        s.torque_Nm = 0.0;
        s.damping_Nm_s_per_rad = config_.safe_damping_Nm_s_per_rad;
        continue;
      }
      const JointMode m = mode[j];
      const double tau = torque_Nm[j];
      const double damp = damping_Nm_s_per_rad[j];
      const bool valid_mode = m == JointMode::kDisabled || m == JointMode::kTorque || m == JointMode::kDamping;
      if (!valid_mode || !std::isfinite(tau) || !std::isfinite(damp) || damp < 0.0) {
        // Never forward a value the controller did not mean: damp the joint instead.
        ++br.counters.commands_sanitized;
        s.mode = JointMode::kDamping;
        s.torque_Nm = 0.0;
        s.damping_Nm_s_per_rad = config_.safe_damping_Nm_s_per_rad;
        continue;
      }
      const double lim = config_.torque_limit_Nm[j];
      s.mode = m;
      s.torque_Nm = tau > lim ? lim : (tau < -lim ? -lim : tau);
      s.damping_Nm_s_per_rad = damp > config_.max_damping_Nm_s_per_rad ? config_.max_damping_Nm_s_per_rad : damp;
      if (s.torque_Nm != tau || s.damping_Nm_s_per_rad != damp) ++br.counters.torque_clamped;
    }
    if (proto::encodeCommand(d, b, frames[static_cast<std::size_t>(b)]) == proto::EncodeStatus::kNonFinite) continue;
    if (safe_mode_) ++br.counters.safe_mode_commands;
    send[static_cast<std::size_t>(b)] = true;
  }
  return safe_mode_ ? HalStatus::kSafeMode : HalStatus::kOk;
}

void JointBusEngine::noteSent(int bus, bool sent) {
  if (bus < 0 || bus >= config_.num_buses) return;
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  if (!sent) {
    ++br.counters.tx_failed;
    return;  // the counter is not consumed: the nodes never saw it
  }
  ++br.counters.tx_frames;
  br.last_sent_counter = br.next_counter;
  br.sent_since_activation = true;
  br.next_counter = static_cast<std::uint8_t>(br.next_counter + 1u);
}

bool JointBusEngine::requestReenable() {
  if (!configured_ || fatal_) return false;
  for (int b = 0; b < config_.num_buses; ++b) {
    const BusState s = buses_[static_cast<std::size_t>(b)].state;
    if (s != BusState::kActive && s != BusState::kErrorWarning && s != BusState::kErrorPassive) return false;
  }
  for (int j = 0; j < num_joints_; ++j) {
    const JointReading& r = joints_[static_cast<std::size_t>(j)].reading;
    const bool latched_only = r.health == ChannelHealth::kFault && r.fault_code == proto::fault::kCommandWatchdog;
    if (joints_[static_cast<std::size_t>(j)].cycles_since_fresh != 0 || (r.health != ChannelHealth::kOk && !latched_only))
      return false;
  }
  safe_mode_ = false;
  reenable_cycles_left_ = config_.reenable_cycles;
  return true;
}

bool JointBusEngine::takeRestartRequest(int bus) {
  if (bus < 0 || bus >= config_.num_buses) return false;
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  const bool r = br.restart_request;
  br.restart_request = false;
  return r;
}

JointCounters JointBusEngine::totalJointCounters() const {
  JointCounters t;
  for (int j = 0; j < num_joints_; ++j) addCounters(t, joints_[static_cast<std::size_t>(j)].counters);
  return t;
}

BusCounters JointBusEngine::totalBusCounters() const {
  BusCounters t;
  for (int b = 0; b < config_.num_buses; ++b) addCounters(t, buses_[static_cast<std::size_t>(b)].counters);
  return t;
}

JointDriverConfig driverConfigFromBuses(int num_buses, const int* node_counts, const int* joint_of_node,
                                        const char* const* interfaces) {
  JointDriverConfig c;
  if (num_buses < 1 || num_buses > proto::kMaxBuses || node_counts == nullptr || joint_of_node == nullptr ||
      interfaces == nullptr)
    return c;  // num_buses = 0: refused by configure()
  int first = 0;
  for (int b = 0; b < num_buses; ++b) {
    const int count = node_counts[b];
    if (count < 1 || count > proto::kMaxNodesPerBus) return JointDriverConfig{};
    BusLayout& bus = c.buses[static_cast<std::size_t>(b)];
    std::strncpy(bus.interface, interfaces[b] != nullptr ? interfaces[b] : "", kInterfaceNameCapacity - 1);
    bus.num_nodes = count;
    for (int n = 0; n < count; ++n) bus.joint_of_node[static_cast<std::size_t>(n)] = joint_of_node[first + n];
    first += count;
  }
  c.num_buses = num_buses;
  return c;
}

JointDriverConfig toroLikeDriverConfig(const char* const interfaces[4]) {
  static_assert(toro_like::kNumBuses == 4, "models/toro_like/robot.toml: four buses");
  JointDriverConfig c =
      driverConfigFromBuses(toro_like::kNumBuses, toro_like::kBusNodeCounts, toro_like::kBusJointOfNode, interfaces);
  // Peak torques of a TORO-class robot (legs 130-180 N m, torso 100, arms 40-80 N m).
  const double limits[25] = {130, 130, 180, 180, 130, 100,  // left leg
                             130, 130, 180, 180, 130, 100,  // right leg
                             100,                           // torso yaw
                             80,  80,  60,  60,  40,  40,   // right arm
                             80,  80,  60,  60,  40,  40};  // left arm
  for (int j = 0; j < 25; ++j) c.torque_limit_Nm[static_cast<std::size_t>(j)] = limits[j];
  return c;
}

}  // namespace wbc::drivers
