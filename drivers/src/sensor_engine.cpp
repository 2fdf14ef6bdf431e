#include "wbc/drivers/sensor_engine.hpp"

#include <cstring>

namespace wbc::drivers {

using hal::HalStatus;

HalStatus SensorBusEngine::configure(const SensorEngineConfig& config, const JointBusEngine* commands) {
  configured_ = false;
  if (commands == nullptr || config.num_nodes < 1 || config.num_nodes > kMaxSensorNodes) return HalStatus::kInvalidConfig;
  if (config.hold_cycles < 0 || config.hold_cycles > 10 || config.babble_max_frames_per_cycle < 1 ||
      config.babble_max_frames_per_cycle > 255 || config.babble_clear_cycles < 1 || config.babble_clear_cycles > 1'000'000)
    return HalStatus::kInvalidConfig;
  for (int i = 0; i < config.num_nodes; ++i) {
    const SensorNodeConfig& n = config.nodes[static_cast<std::size_t>(i)];
    if (n.bus < 0 || n.bus >= commands->numBuses() || n.node < 1 || n.node > proto::kMaxNodesPerBus) return HalStatus::kInvalidConfig;
    if (n.kind != sensor::SensorKind::kImu && n.kind != sensor::SensorKind::kForceTorque) return HalStatus::kInvalidConfig;
    for (int k = 0; k < i; ++k) {
      const SensorNodeConfig& o = config.nodes[static_cast<std::size_t>(k)];
      if (o.bus == n.bus && o.node == n.node) return HalStatus::kJointMappedTwice;
    }
  }
  config_ = config;
  commands_ = commands;
  configured_ = true;
  activate();
  return HalStatus::kOk;
}

void SensorBusEngine::activate() {
  for (int i = 0; i < config_.num_nodes; ++i) {
    NodeRuntime& n = nodes_[static_cast<std::size_t>(i)];
    n.sequence.reset();
    n.reading = SensorReading{};
    n.fresh = false;
    n.ever_received = false;
    n.cycles_since_fresh = 0;
    n.frames_this_cycle = 0;
    n.babble_cycles_left = 0;
  }
}

int SensorBusEngine::find(int bus, int node) const {
  for (int i = 0; i < config_.num_nodes; ++i) {
    const SensorNodeConfig& n = config_.nodes[static_cast<std::size_t>(i)];
    if (n.bus == bus && n.node == node) return i;
  }
  return -1;
}

void SensorBusEngine::onSocketDrops(int bus, std::uint32_t total_dropped) {
  if (bus < 0 || bus >= proto::kMaxBuses) return;
  std::uint32_t& seen = socket_drops_seen_[static_cast<std::size_t>(bus)];
  if (total_dropped > seen) {
    engine_counters_.socket_drops += total_dropped - seen;
    seen = total_dropped;
  }
}

void SensorBusEngine::onFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns) {
  if (!configured_) return;
  ++engine_counters_.rx_frames;
  int id_bus = 0;
  int id_node = 0;
  const int i = ((frame.flags & (CanFrame::kExtended | CanFrame::kRemote | CanFrame::kError)) == 0 &&
                 sensor::parseSensorId(frame.id, id_bus, id_node) && id_bus == bus)
                    ? find(bus, id_node)
                    : -1;
  if (i < 0) {
    ++engine_counters_.unknown_id;
    return;
  }
  NodeRuntime& n = nodes_[static_cast<std::size_t>(i)];
  JointCounters& c = n.counters;
  ++n.frames_this_cycle;  // whatever its content: the rate is what a babbling node gives away
  SensorReading v;
  proto::DecodeStatus s = proto::DecodeStatus::kOk;
  const sensor::SensorKind kind = config_.nodes[static_cast<std::size_t>(i)].kind;
  if (kind == sensor::SensorKind::kImu) s = sensor::decodeImu(frame, bus, id_node, v.imu);
  else s = sensor::decodeForceTorque(frame, bus, id_node, v.force_torque);
  switch (s) {
    case proto::DecodeStatus::kOk: break;
    case proto::DecodeStatus::kCrcMismatch: ++c.crc_errors; return;
    case proto::DecodeStatus::kWrongSource: ++c.wrong_source; return;
    default: ++c.malformed; return;
  }
  const sensor::SensorHeader& h = kind == sensor::SensorKind::kImu ? v.imu.header : v.force_torque.header;
  const SequenceChecker::Result r = n.sequence.check(h.counter);
  c.lost += r.newly_lost;
  switch (r.verdict) {
    case SequenceVerdict::kRepeated: ++c.repeated; return;
    case SequenceVerdict::kReordered: ++c.reordered; return;
    case SequenceVerdict::kTooOld: ++c.too_old; return;
    default: break;
  }
  if (!commands_->commandSent(bus) || h.echo != commands_->lastCommandCounter(bus)) {
    ++c.delayed;  // in sequence, but sampled on an older command (or none of ours)
    return;
  }
  v.fault_code = h.fault ? h.fault_code : 0;
  v.saturated = h.saturated;
  v.health = h.fault ? ChannelHealth::kFault : ChannelHealth::kOk;
  v.rx_stamp_ns = rx_stamp_ns;
  n.fresh = true;
  n.fresh_value = v;
}

void SensorBusEngine::finishRead() {
  if (!configured_) return;
  for (int i = 0; i < config_.num_nodes; ++i) {
    NodeRuntime& n = nodes_[static_cast<std::size_t>(i)];
    JointCounters& c = n.counters;
    SensorReading& out = n.reading;
    const ChannelHealth before = out.health;
    if (n.frames_this_cycle > static_cast<std::uint32_t>(config_.babble_max_frames_per_cycle)) {
      if (n.babble_cycles_left == 0) ++c.babbling_events;
      n.babble_cycles_left = static_cast<std::uint32_t>(config_.babble_clear_cycles);
    } else if (n.babble_cycles_left > 0) {
      --n.babble_cycles_left;
    }
    n.frames_this_cycle = 0;
    if (n.babble_cycles_left > 0) {
      out.health = ChannelHealth::kFault;  // its frames may be anyone's: not used
      out.fault_code = driver_fault::kBabbling;
      ++c.babbling_cycles;
      ++n.cycles_since_fresh;
      n.fresh = false;
      continue;
    }
    if (n.fresh) {
      ++c.frames_accepted;
      out = n.fresh_value;
      if (out.health == ChannelHealth::kFault && before != ChannelHealth::kFault) ++c.node_fault_events;
      n.ever_received = true;
      n.cycles_since_fresh = 0;
    } else if (!n.ever_received) {
      out.health = ChannelHealth::kMissing;
      ++c.missing_cycles;
      ++n.cycles_since_fresh;
    } else {
      ++n.cycles_since_fresh;
      if (n.cycles_since_fresh <= static_cast<std::uint32_t>(config_.hold_cycles)) {
        out.health = ChannelHealth::kHeld;
        ++c.held_cycles;
      } else {
        if (before != ChannelHealth::kStale) {
          ++c.stale_events;
          n.sequence.resync();  // accept the node's next frame whatever its counter
        }
        out.health = ChannelHealth::kStale;
        ++c.stale_cycles;
      }
    }
    n.fresh = false;
  }
}

JointCounters SensorBusEngine::totalCounters() const {
  JointCounters t;
  static_assert(sizeof(JointCounters) % sizeof(std::uint64_t) == 0, "counter structs hold only uint64");
  for (int i = 0; i < config_.num_nodes; ++i) {
    std::uint64_t a[sizeof(JointCounters) / 8];
    std::uint64_t s[sizeof(JointCounters) / 8];
    std::memcpy(a, &nodes_[static_cast<std::size_t>(i)].counters, sizeof a);
    std::memcpy(s, &t, sizeof s);
    for (std::size_t k = 0; k < sizeof a / 8; ++k) s[k] += a[k];
    std::memcpy(&t, s, sizeof s);
  }
  return t;
}

SensorEngineConfig toroLikeImuConfig() {
  SensorEngineConfig c;
  c.num_nodes = 1;
  c.nodes[0] = SensorNodeConfig{sensor::SensorKind::kImu, kToroImuBus, 1};
  return c;
}

SensorEngineConfig toroLikeForceTorqueConfig() {
  SensorEngineConfig c;
  c.num_nodes = 2;
  c.nodes[0] = SensorNodeConfig{sensor::SensorKind::kForceTorque, kToroFtBus[0], 1};  // left foot
  c.nodes[1] = SensorNodeConfig{sensor::SensorKind::kForceTorque, kToroFtBus[1], 1};  // right foot
  return c;
}

}  // namespace wbc::drivers
