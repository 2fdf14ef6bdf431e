// The pure parts of the joint emulator: node model, fault injector, bus logic. No I/O.
#include <cmath>

#include "wbc/drivers/joint_emulator.hpp"

namespace wbc::drivers {

namespace {
double clampAbs(double x, double limit) { return x > limit ? limit : (x < -limit ? -limit : x); }
}  // namespace

// ---- EmulatedJointNode -------------------------------------------------------------------------

void EmulatedJointNode::reset(const EmulatedJointConfig& config, std::uint64_t period_ns, std::uint64_t now_ns) {
  *this = EmulatedJointNode{};
  cfg_ = config;
  period_ns_ = period_ns;
  next_tick_ns_ = now_ns + period_ns;
  q_ = config.initial_position_rad;
  temperature_degC_ = config.ambient_degC;
  // A drive powers up latched: it moves only after the controller's explicit enable.
  latched_ = true;
}

void EmulatedJointNode::advanceTo(std::uint64_t now_ns) {
  // Bounded catch-up: after a long pause (a stopped process) at most 1000 ticks are replayed.
  int budget = 1000;
  while (next_tick_ns_ <= now_ns && budget-- > 0) {
    tick();
    next_tick_ns_ += period_ns_;
  }
  if (next_tick_ns_ <= now_ns) next_tick_ns_ = now_ns + period_ns_;
}

void EmulatedJointNode::tick() {
  ++ticks_;
  if (command_since_tick_) {
    missed_ticks_ = 0;
  } else if (ever_commanded_ && ++missed_ticks_ >= cfg_.watchdog_ticks && !latched_) {
    latched_ = true;  // held the last command for watchdog_ticks - 1 ticks; now damp
    ++latch_events_;
  }
  command_since_tick_ = false;
  if (cfg_.external_motion) return;  // the plant moves the joint and measures it (setMeasured)

  double tau = 0.0;
  if (latched_) {
    tau = clampAbs(-cfg_.safe_damping_Nm_s_per_rad * qd_, cfg_.safe_torque_cap_Nm);
  } else {
    switch (command_.mode) {
      case JointMode::kDisabled: tau = 0.0; break;
      case JointMode::kTorque:
        tau = clampAbs(command_.torque_Nm - command_.damping_Nm_s_per_rad * qd_, cfg_.torque_limit_Nm);
        break;
      case JointMode::kDamping:
        tau = clampAbs(-command_.damping_Nm_s_per_rad * qd_, cfg_.safe_torque_cap_Nm);
        break;
    }
  }
  tau_ = tau;
  const double dt = static_cast<double>(period_ns_) * 1e-9;
  // Semi-implicit Euler: stable for the stiff viscous term at 1 kHz.
  qd_ += dt * (tau - cfg_.viscous_Nm_s_per_rad * qd_) / cfg_.inertia_kg_m2;
  q_ += dt * qd_;
  temperature_degC_ += dt * (cfg_.heating_degC_per_Nm2_s * tau * tau -
                             (temperature_degC_ - cfg_.ambient_degC) / cfg_.cooling_time_constant_s);
}

void EmulatedJointNode::applyCommand(const proto::CommandSlot& slot, std::uint8_t command_counter) {
  if (latched_ && slot.clear_latch) {
    latched_ = false;
    missed_ticks_ = 0;
    ++unlatch_events_;
  }
  command_ = slot;
  echo_ = command_counter;
  command_since_tick_ = true;
  ever_commanded_ = true;
  ++commands_applied_;
}

proto::StateFrameData EmulatedJointNode::nextState() {
  proto::StateFrameData d;
  d.counter = alive_++;
  d.echo = echo_;
  d.mode = appliedMode();
  const std::uint8_t code = drive_fault_ != 0 ? drive_fault_ : (latched_ ? proto::fault::kCommandWatchdog : proto::fault::kNone);
  d.fault = code != proto::fault::kNone;
  d.fault_code = code;
  const double t = std::nearbyint(temperature_degC_);
  d.temperature_degC = static_cast<std::int8_t>(t > 127.0 ? 127.0 : (t < -128.0 ? -128.0 : t));
  d.position_rad = q_;
  d.velocity_rad_s = qd_;
  d.torque_Nm = tau_;
  return d;
}

// ---- FaultInjector ---------------------------------------------------------------------------------

bool FaultInjector::add(const FaultRule& rule) {
  if (num_rules_ >= kMaxRules) return false;
  rules_[static_cast<std::size_t>(num_rules_++)] = rule;
  return true;
}

void FaultInjector::clear() {
  num_rules_ = 0;
  num_held_ = 0;
}

bool FaultInjector::matches(const FaultRule& r, FaultTarget target, int bus, int node, std::uint64_t cycle) const {
  if (r.target != target || r.bus != bus || cycle < r.first_cycle || cycle > r.last_cycle) return false;
  return target == FaultTarget::kCommand || r.node == 0 || r.node == node;
}

void FaultInjector::hold(const Held& h) {
  if (num_held_ >= kMaxHeld) {
    ++held_overflows_;
    return;
  }
  held_[static_cast<std::size_t>(num_held_++)] = h;
}

void FaultInjector::process(FaultTarget target, int bus, const TimedFrame& f, std::uint64_t cycle, OutQueue& out) {
  TimedFrame frame = f;
  int copies = 1;
  bool held = false;
  for (int i = 0; i < num_rules_; ++i) {
    const FaultRule& r = rules_[static_cast<std::size_t>(i)];
    if (r.kind == FaultKind::kDriveFault || !matches(r, target, bus, f.node, cycle)) continue;
    ++injected_[static_cast<std::size_t>(r.kind)];
    switch (r.kind) {
      case FaultKind::kDrop: copies = 0; break;
      case FaultKind::kDuplicate: copies = 2; break;
      case FaultKind::kBabble: copies = 1 + (r.param < 0 ? 0 : (r.param > 30 ? 30 : r.param)); break;
      case FaultKind::kCorrupt:
        if (frame.frame.len > 0) {
          const int bit = r.param % (frame.frame.len * 8);
          frame.frame.data[bit / 8] = static_cast<std::uint8_t>(frame.frame.data[bit / 8] ^ (1u << (bit % 8)));
        }
        break;
      case FaultKind::kMasquerade:
        if (target == FaultTarget::kState && r.param >= 1 && r.param <= proto::kMaxNodesPerBus) {
          TimedFrame fake = frame;
          fake.frame.id = proto::stateId(bus, r.param);
          out.push(fake);
        }
        break;
      case FaultKind::kDelay: {
        Held h;
        h.frame = frame;
        h.target = target;
        h.bus = bus;
        h.due_cycle = cycle + static_cast<std::uint64_t>(r.param > 0 ? r.param : 1);
        hold(h);
        held = true;
        break;
      }
      case FaultKind::kReorder: {
        Held h;
        h.frame = frame;
        h.target = target;
        h.bus = bus;
        h.due_cycle = cycle + 2;  // if the stream's next frame never comes
        h.after_next = true;
        hold(h);
        held = true;
        break;
      }
      case FaultKind::kDriveFault: break;
    }
    if (copies == 0 || held) break;
  }
  if (copies == 0 || held) return;
  for (int c = 0; c < copies; ++c) out.push(frame);
  // A reordered frame of this stream follows the frame that overtook it.
  for (int i = 0; i < num_held_;) {
    Held& h = held_[static_cast<std::size_t>(i)];
    if (h.after_next && h.target == target && h.bus == bus && h.frame.node == f.node) {
      out.push(h.frame);
      held_[static_cast<std::size_t>(i)] = held_[static_cast<std::size_t>(--num_held_)];
    } else {
      ++i;
    }
  }
}

void FaultInjector::release(FaultTarget target, int bus, std::uint64_t cycle, OutQueue& out) {
  // Oldest first: the held list is compacted in place, keeping order.
  int kept = 0;
  for (int i = 0; i < num_held_; ++i) {
    const Held& h = held_[static_cast<std::size_t>(i)];
    if (h.target == target && h.bus == bus && h.due_cycle <= cycle) {
      out.push(h.frame);
    } else {
      held_[static_cast<std::size_t>(kept++)] = h;
    }
  }
  num_held_ = kept;
}

std::uint8_t FaultInjector::driveFault(int bus, int node, std::uint64_t cycle) const {
  for (int i = 0; i < num_rules_; ++i) {
    const FaultRule& r = rules_[static_cast<std::size_t>(i)];
    if (r.kind == FaultKind::kDriveFault && matches(r, FaultTarget::kState, bus, node, cycle))
      return static_cast<std::uint8_t>(r.param);
  }
  return 0;
}

// ---- EmulatorBus -----------------------------------------------------------------------------------

void EmulatorBus::configure(int bus, int num_nodes, const EmulatedJointConfig& node_config, std::uint64_t period_ns,
                            std::uint64_t max_command_age_ns, std::uint64_t now_ns) {
  bus_ = bus;
  num_nodes_ = num_nodes;
  sensor_kind_ = 0;
  sensor_counter_ = 0;
  have_sample_ = deferred_ = answer_pending_ = false;
  max_command_age_ns_ = max_command_age_ns;
  sequence_.reset();
  for (int n = 1; n <= num_nodes; ++n) {
    EmulatedJointConfig c = node_config;
    // Spread the start positions so a swapped slot shows up in the tests.
    c.initial_position_rad = node_config.initial_position_rad + 0.01 * (bus * proto::kMaxNodesPerBus + n);
    node(n).reset(c, period_ns, now_ns);
  }
}

void EmulatorBus::advanceTo(std::uint64_t now_ns) {
  for (int n = 1; n <= num_nodes_; ++n) node(n).advanceTo(now_ns);
}

void EmulatorBus::onFrame(const CanFrame& frame, std::uint64_t arrival_ns, std::uint64_t now_ns, std::uint64_t cycle,
                          const FaultInjector* faults, OutQueue& out) {
  ++counters_.commands_received;
  proto::CommandFrameData cmd;
  switch (proto::decodeCommand(frame, bus_, cmd)) {
    case proto::DecodeStatus::kOk: break;
    case proto::DecodeStatus::kCrcMismatch: ++counters_.crc_errors; return;
    default: ++counters_.malformed; return;
  }
  if (cmd.num_slots != num_nodes_) {
    ++counters_.malformed;
    return;
  }
  const SequenceChecker::Result r = sequence_.check(cmd.counter);
  counters_.lost += r.newly_lost;
  switch (r.verdict) {
    case SequenceVerdict::kRepeated: ++counters_.repeated; return;
    case SequenceVerdict::kReordered: ++counters_.reordered; return;
    case SequenceVerdict::kTooOld: ++counters_.too_old; return;
    default: break;
  }
  if (now_ns > arrival_ns && now_ns - arrival_ns > max_command_age_ns_) {
    ++counters_.stale;  // sat in a queue too long: the controller has moved on
    return;
  }
  ++counters_.commands_accepted;
  for (int n = 1; n <= num_nodes_; ++n) {
    EmulatedJointNode& nd = node(n);
    nd.setDriveFault(faults != nullptr ? faults->driveFault(bus_, n, cycle) : 0);
    nd.applyCommand(cmd.slots[static_cast<std::size_t>(n - 1)], cmd.counter);
  }
  if (deferred_) {
    answer_pending_ = true;
    pending_counter_ = cmd.counter;
    return;
  }
  answer(cmd.counter, now_ns, out);
}

void EmulatorBus::answer(std::uint8_t command_counter, std::uint64_t now_ns, OutQueue& out) {
  for (int n = 1; n <= num_nodes_; ++n) {
    TimedFrame t;
    t.node = n;
    t.arrival_ns = now_ns;
    if (proto::encodeState(node(n).nextState(), bus_, n, t.frame) == proto::EncodeStatus::kNonFinite) continue;
    out.push(t);
  }
  if (sensor_kind_ == 0) return;
  TimedFrame t;
  t.node = proto::kMaxNodesPerBus + 1;  // not a joint: only whole-bus state faults reach it
  t.arrival_ns = now_ns;
  sensor::SensorHeader h;
  h.counter = sensor_counter_;
  h.echo = command_counter;
  proto::EncodeStatus s = proto::EncodeStatus::kBadArgument;
  if (sensor_kind_ == static_cast<std::uint8_t>(sensor::SensorKind::kImu)) {
    sensor::ImuFrameData d = imu_sample_;
    if (!have_sample_) {
      d = sensor::ImuFrameData{};
      d.linear_acceleration_imu_m_s2 = Vector3(0.0, 0.0, 9.81);
    }
    d.header = h;
    s = sensor::encodeImu(d, bus_, 1, t.frame);
  } else {
    sensor::ForceTorqueFrameData d;
    d.header = h;
    if (have_sample_) d.wrench_sensor = ft_sample_;
    else d.wrench_sensor[2] = standing_force_N_;
    s = sensor::encodeForceTorque(d, bus_, 1, t.frame);
  }
  // A clamped value is sent with the frame's saturated bit set (the driver reports it).
  if (s != proto::EncodeStatus::kOk && s != proto::EncodeStatus::kSaturated) return;
  ++sensor_counter_;
  if (out.push(t)) ++counters_.sensor_frames_sent;
}

void EmulatorBus::answerDeferred(FaultInjector& faults, std::uint64_t now_ns, std::uint64_t cycle, OutQueue& out) {
  faults.release(FaultTarget::kState, bus_, cycle, out);  // late state frames first, as on a wire
  if (!answer_pending_) return;
  answer_pending_ = false;
  OutQueue answers;
  answer(pending_counter_, now_ns, answers);
  for (int k = 0; k < answers.count; ++k) faults.process(FaultTarget::kState, bus_, answers.items[static_cast<std::size_t>(k)], cycle, out);
  counters_.queue_overflows += answers.overflows;
}

bool EmulatorBus::setSensor(std::uint8_t kind, double standing_force_N) {
  if (kind != 0 && kind != static_cast<std::uint8_t>(sensor::SensorKind::kImu) &&
      kind != static_cast<std::uint8_t>(sensor::SensorKind::kForceTorque))
    return false;
  if (!(standing_force_N >= -1e6 && standing_force_N <= 1e6)) return false;
  sensor_kind_ = kind;
  standing_force_N_ = standing_force_N;
  return true;
}

void EmulatorBus::serviceCycle(FaultInjector& faults, const TimedFrame* received, int num_received, std::uint64_t now_ns,
                               std::uint64_t cycle, OutQueue& out) {
  OutQueue in;
  // Delayed command frames due now come first: they were on the wire before the new ones.
  faults.release(FaultTarget::kCommand, bus_, cycle, in);
  for (int i = 0; i < num_received; ++i) faults.process(FaultTarget::kCommand, bus_, received[i], cycle, in);
  faults.release(FaultTarget::kState, bus_, cycle, out);  // late state frames first, as on a wire
  OutQueue answers;
  for (int i = 0; i < in.count; ++i) {
    const TimedFrame& f = in.items[static_cast<std::size_t>(i)];
    answers.clear();
    onFrame(f.frame, f.arrival_ns, now_ns, cycle, &faults, answers);
    for (int k = 0; k < answers.count; ++k) faults.process(FaultTarget::kState, bus_, answers.items[static_cast<std::size_t>(k)], cycle, out);
  }
  counters_.queue_overflows += in.overflows;
}

}  // namespace wbc::drivers
