// JointEmulator: the emulated buses on SocketCAN.
#include <cstring>

#include "wbc/drivers/joint_emulator.hpp"
#include "wbc/hal/clock.hpp"

namespace wbc::drivers {

using hal::HalStatus;

// ---- JointEmulator ---------------------------------------------------------------------------------

JointEmulatorConfig emulatorConfigFor(const JointDriverConfig& driver) {
  JointEmulatorConfig c;
  c.num_buses = driver.num_buses;
  for (int b = 0; b < driver.num_buses; ++b) {
    std::memcpy(c.interfaces[static_cast<std::size_t>(b)], driver.buses[static_cast<std::size_t>(b)].interface,
                kInterfaceNameCapacity);
    c.nodes_per_bus[static_cast<std::size_t>(b)] = driver.buses[static_cast<std::size_t>(b)].num_nodes;
  }
  return c;
}

HalStatus JointEmulator::open(const JointEmulatorConfig& config, std::uint64_t now_ns) {
  close();
  if (config.num_buses < 1 || config.num_buses > proto::kMaxBuses || config.period_ns == 0) return HalStatus::kInvalidConfig;
  config_ = config;
  for (int b = 0; b < config.num_buses; ++b) {
    const int n = config.nodes_per_bus[static_cast<std::size_t>(b)];
    if (n < 1 || n > proto::kMaxNodesPerBus) return HalStatus::kInvalidConfig;
    SocketCanOptions opt;
    opt.filters[0] = CanFilter{proto::commandId(b), 0x7FFu};
    opt.num_filters = 1;
    opt.timestamps = true;
    const HalStatus s = transports_[static_cast<std::size_t>(b)].open(config.interfaces[static_cast<std::size_t>(b)], opt);
    if (s != HalStatus::kOk) {
      close();
      return s;
    }
    buses_[static_cast<std::size_t>(b)].configure(b, n, config.node, config.period_ns, config.max_command_age_ns, now_ns);
    if (!buses_[static_cast<std::size_t>(b)].setSensor(config.sensor_kind[static_cast<std::size_t>(b)])) {
      close();
      return HalStatus::kInvalidConfig;
    }
  }
  return HalStatus::kOk;
}

void JointEmulator::close() {
  for (auto& t : transports_) t.close();
}

int JointEmulator::drain(int b, std::uint64_t now_ns, bool use_kernel_age) {
  SocketCanTransport& t = transports_[static_cast<std::size_t>(b)];
  OutQueue& q = pending_[static_cast<std::size_t>(b)];
  CanFrame frames[SocketCanTransport::kBatch];
  std::uint64_t stamps[SocketCanTransport::kBatch];
  const std::uint64_t real_now = use_kernel_age ? hal::realtimeNowNs() : 0;
  int total = 0;
  // Never take more than the pending queue holds: the rest waits in the socket.
  while (q.count < static_cast<int>(q.items.size())) {
    const int room = static_cast<int>(q.items.size()) - q.count;
    const int n = t.receive(frames, stamps, room < SocketCanTransport::kBatch ? room : SocketCanTransport::kBatch);
    for (int i = 0; i < n; ++i) {
      TimedFrame f;
      f.frame = frames[i];
      f.node = 0;
      // Age since the kernel received it, mapped onto the emulator's clock.
      const std::uint64_t age = (use_kernel_age && stamps[i] != 0 && real_now > stamps[i]) ? real_now - stamps[i] : 0;
      f.arrival_ns = now_ns > age ? now_ns - age : 0;
      q.push(f);
    }
    total += n > 0 ? n : 0;
    if (n < room || n <= 0) break;
  }
  return total;
}

int JointEmulator::collect(int b, std::uint64_t now_ns) {
  if (b < 0 || b >= config_.num_buses) return 0;
  drain(b, now_ns, false);
  return pending_[static_cast<std::size_t>(b)].count;
}

void JointEmulator::acceptCollected(std::uint64_t now_ns, std::uint64_t cycle) {
  for (int b = 0; b < config_.num_buses; ++b) {
    EmulatorBus& bus = buses_[static_cast<std::size_t>(b)];
    OutQueue& q = pending_[static_cast<std::size_t>(b)];
    bus.advanceTo(now_ns);
    out_.clear();  // deferred: serviceCycle only applies; state frames come from answerDeferred
    for (int i = 0; i < q.count; ++i) bus.serviceCycle(faults_, &q.items[static_cast<std::size_t>(i)], 1, now_ns, cycle, out_);
    if (q.count == 0) bus.serviceCycle(faults_, nullptr, 0, now_ns, cycle, out_);  // delayed commands due now
    bus.counters().queue_overflows += q.overflows + out_.overflows;
    q.overflows = 0;
    q.clear();
    // serviceCycle released the late state frames due now into out_: they go first.
    sendOut(b);
  }
}

int JointEmulator::sendDeferredAnswers(std::uint64_t now_ns, std::uint64_t cycle, const CanFrame* extra) {
  int sent = 0;
  for (int b = 0; b < config_.num_buses; ++b) {
    EmulatorBus& bus = buses_[static_cast<std::size_t>(b)];
    out_.clear();
    bus.answerDeferred(faults_, now_ns, cycle, out_);
    bus.counters().queue_overflows += out_.overflows;
    sent += sendOut(b);
    if (extra != nullptr && transports_[static_cast<std::size_t>(b)].send(extra[b])) ++sent;  // after the answers
  }
  return sent;
}

void JointEmulator::waitReadable(std::int64_t timeout_ns) { waitAnyReadable(transports_.data(), config_.num_buses, timeout_ns); }

int JointEmulator::sendOut(int b) {
  EmulatorBus& bus = buses_[static_cast<std::size_t>(b)];
  SocketCanTransport& t = transports_[static_cast<std::size_t>(b)];
  int sent = 0;
  CanFrame batch[SocketCanTransport::kBatch];
  for (int first = 0; first < out_.count; first += SocketCanTransport::kBatch) {
    const int n = out_.count - first < SocketCanTransport::kBatch ? out_.count - first : SocketCanTransport::kBatch;
    for (int k = 0; k < n; ++k) batch[k] = out_.items[static_cast<std::size_t>(first + k)].frame;
    const int ok = t.sendBatch(batch, n);
    sent += ok;
    bus.counters().states_sent += static_cast<std::uint64_t>(ok);
    bus.counters().send_failed += static_cast<std::uint64_t>(n - ok);
  }
  out_.clear();
  return sent;
}

int JointEmulator::answer(int b, std::uint64_t now_ns, std::uint64_t cycle) {
  EmulatorBus& bus = buses_[static_cast<std::size_t>(b)];
  OutQueue& q = pending_[static_cast<std::size_t>(b)];
  int sent = 0;
  // One received frame at a time, so the answers of a backlog (after a stall) never exceed the
  // out queue; the first pass also releases delayed frames that are due.
  for (int i = 0; i < (q.count > 0 ? q.count : 1); ++i) {
    out_.clear();
    bus.serviceCycle(faults_, q.count > 0 ? &q.items[static_cast<std::size_t>(i)] : nullptr, q.count > 0 ? 1 : 0, now_ns,
                     cycle, out_);
    bus.counters().queue_overflows += out_.overflows;
    out_.overflows = 0;
    // One sendmmsg per batch: the answers of a command leave together, as the nodes answer at once.
    sent += sendOut(b);
  }
  bus.counters().queue_overflows += q.overflows;
  q.overflows = 0;
  q.clear();
  return sent;
}

int JointEmulator::service(std::uint64_t now_ns, std::uint64_t cycle) {
  int sent = 0;
  for (int b = 0; b < config_.num_buses; ++b) {
    buses_[static_cast<std::size_t>(b)].advanceTo(now_ns);
    drain(b, now_ns, false);
    sent += answer(b, now_ns, cycle);
    while (drain(b, now_ns, false) > 0) sent += answer(b, now_ns, cycle);  // a backlog beyond one queue
  }
  return sent;
}

void JointEmulator::run(const std::atomic<bool>& stop) {
  hal::MonotonicClock clock;
  std::uint64_t next_tick = clock.nowNs() + config_.period_ns;
  std::uint64_t cycle = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::uint64_t now = clock.nowNs();
    const std::int64_t wait = next_tick > now ? static_cast<std::int64_t>(next_tick - now) : 0;
    waitAnyReadable(transports_.data(), config_.num_buses, wait);
    const std::uint64_t t = clock.nowNs();
    for (int b = 0; b < config_.num_buses; ++b) {
      buses_[static_cast<std::size_t>(b)].advanceTo(t);
      drain(b, t, true);
      if (pending_[static_cast<std::size_t>(b)].count > 0 || faults_.numRules() > 0) answer(b, t, cycle);
      while (drain(b, t, true) > 0) answer(b, t, cycle);  // a backlog (after a stall) beyond one queue
    }
    if (t >= next_tick) {
      next_tick += config_.period_ns;
      if (next_tick <= t) next_tick = t + config_.period_ns;
      ++cycle;
    }
  }
}

EmulatorBusCounters JointEmulator::totalCounters() const {
  EmulatorBusCounters s;
  for (int b = 0; b < config_.num_buses; ++b) {
    const EmulatorBusCounters& c = buses_[static_cast<std::size_t>(b)].counters();
    s.commands_received += c.commands_received;
    s.commands_accepted += c.commands_accepted;
    s.crc_errors += c.crc_errors;
    s.malformed += c.malformed;
    s.repeated += c.repeated;
    s.reordered += c.reordered;
    s.too_old += c.too_old;
    s.lost += c.lost;
    s.stale += c.stale;
    s.states_sent += c.states_sent;
    s.send_failed += c.send_failed;
    s.queue_overflows += c.queue_overflows;
    s.sensor_frames_sent += c.sensor_frames_sent;
  }
  return s;
}

std::uint64_t JointEmulator::totalLatchEvents() const {
  std::uint64_t s = 0;
  for (int b = 0; b < config_.num_buses; ++b)
    for (int n = 1; n <= buses_[static_cast<std::size_t>(b)].numNodes(); ++n) s += buses_[static_cast<std::size_t>(b)].node(n).latchEvents();
  return s;
}

}  // namespace wbc::drivers
