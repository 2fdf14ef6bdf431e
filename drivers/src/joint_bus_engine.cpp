#include "wbc/drivers/joint_bus_engine.hpp"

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
  }
  return "unknown";
}

HalStatus JointBusEngine::configure(const JointDriverConfig& config, int num_joints) {
  configured_ = false;
  if (num_joints < 1 || num_joints > kMaxJoints) return HalStatus::kInvalidConfig;
  if (config.num_buses < 1 || config.num_buses > proto::kMaxBuses) return HalStatus::kInvalidConfig;
  if (config.hold_cycles < 0 || config.hold_cycles > 10) return HalStatus::kInvalidConfig;
  if (config.restart_holdoff_cycles < 1 || config.max_bus_off_events < 0 || config.recovery_timeout_cycles < 1 ||
      config.reenable_cycles < 1)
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
  }
  for (int b = 0; b < config_.num_buses; ++b) {
    BusRuntime& br = buses_[static_cast<std::size_t>(b)];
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
  if (e.error_passive && bus.state == BusState::kActive) setBusState(bus, BusState::kErrorPassive);
  if (e.back_to_active && bus.state == BusState::kErrorPassive) setBusState(bus, BusState::kActive);
}

void JointBusEngine::onSocketDrops(int bus, std::uint32_t total_dropped) {
  if (bus < 0 || bus >= config_.num_buses) return;
  BusRuntime& br = buses_[static_cast<std::size_t>(bus)];
  if (total_dropped > br.socket_drops_seen) {
    br.counters.socket_drops += total_dropped - br.socket_drops_seen;
    br.socket_drops_seen = total_dropped;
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
    return;
  }
  JointRuntime& jr = joints_[static_cast<std::size_t>(layout.joint_of_node[static_cast<std::size_t>(id_node - 1)])];
  JointCounters& c = jr.counters;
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
  bool any_unusable = false;
  for (int j = 0; j < num_joints_; ++j) {
    JointRuntime& jr = joints_[static_cast<std::size_t>(j)];
    JointReading& out = jr.reading;
    JointCounters& c = jr.counters;
    const BusRuntime& br = buses_[static_cast<std::size_t>(jr.bus)];
    const bool bus_dead = br.state == BusState::kBusOff || br.state == BusState::kFailed;
    const ChannelHealth before = out.health;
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
      const int budget = (bus_dead || br.state == BusState::kErrorPassive) ? 0 : config_.hold_cycles;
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
    if (s != BusState::kActive && s != BusState::kErrorPassive) return false;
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
  for (int j = 0; j < num_joints_; ++j) {
    const JointCounters& c = joints_[static_cast<std::size_t>(j)].counters;
    t.frames_accepted += c.frames_accepted;
    t.crc_errors += c.crc_errors;
    t.wrong_source += c.wrong_source;
    t.malformed += c.malformed;
    t.repeated += c.repeated;
    t.reordered += c.reordered;
    t.too_old += c.too_old;
    t.lost += c.lost;
    t.delayed += c.delayed;
    t.held_cycles += c.held_cycles;
    t.stale_events += c.stale_events;
    t.stale_cycles += c.stale_cycles;
    t.missing_cycles += c.missing_cycles;
    t.node_fault_events += c.node_fault_events;
  }
  return t;
}

BusCounters JointBusEngine::totalBusCounters() const {
  BusCounters t;
  for (int b = 0; b < config_.num_buses; ++b) {
    const BusCounters& c = buses_[static_cast<std::size_t>(b)].counters;
    t.rx_frames += c.rx_frames;
    t.tx_frames += c.tx_frames;
    t.tx_failed += c.tx_failed;
    t.unknown_id += c.unknown_id;
    t.error_frames += c.error_frames;
    t.error_warning += c.error_warning;
    t.error_passive += c.error_passive;
    t.back_to_active += c.back_to_active;
    t.bus_off += c.bus_off;
    t.restarted += c.restarted;
    t.restarts_requested += c.restarts_requested;
    t.protocol_errors += c.protocol_errors;
    t.commands_sanitized += c.commands_sanitized;
    t.torque_clamped += c.torque_clamped;
    t.safe_mode_commands += c.safe_mode_commands;
    t.socket_drops += c.socket_drops;
  }
  return t;
}

JointDriverConfig toroLikeDriverConfig(const char* const interfaces[4]) {
  JointDriverConfig c;
  c.num_buses = 4;
  const int first[4] = {0, 6, 12, 19};
  const int count[4] = {6, 6, 7, 6};
  for (int b = 0; b < 4; ++b) {
    BusLayout& bus = c.buses[static_cast<std::size_t>(b)];
    std::strncpy(bus.interface, interfaces[b] != nullptr ? interfaces[b] : "", kInterfaceNameCapacity - 1);
    bus.num_nodes = count[b];
    for (int n = 0; n < count[b]; ++n) bus.joint_of_node[static_cast<std::size_t>(n)] = first[b] + n;
  }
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
