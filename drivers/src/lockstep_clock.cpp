#include "wbc/drivers/lockstep_clock.hpp"

#include <poll.h>

#include <ctime>

namespace wbc::drivers {

using hal::HalStatus;

namespace {
std::uint64_t wallNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
}
}  // namespace

HalStatus CanLockstepClock::configure() {
  close();
  if (config_.num_buses < 1 || config_.num_buses > proto::kMaxBuses || config_.timeout_ns == 0) return HalStatus::kInvalidConfig;
  for (int b = 0; b < config_.num_buses; ++b) {
    SocketCanOptions opt;
    opt.filters[0] = CanFilter{sensor::tickId(b), 0x7FFu};
    opt.num_filters = 1;
    opt.timestamps = false;
    const HalStatus s = transports_[static_cast<std::size_t>(b)].open(config_.interfaces[static_cast<std::size_t>(b)], opt);
    if (s != HalStatus::kOk) {
      close();
      return s;
    }
    sequence_[static_cast<std::size_t>(b)].reset();
    latest_ns_[static_cast<std::size_t>(b)] = 0;
    heard_[static_cast<std::size_t>(b)] = false;
  }
  now_ns_ = 0;
  return HalStatus::kOk;
}

void CanLockstepClock::close() {
  for (auto& t : transports_) t.close();
}

void CanLockstepClock::drain() {
  CanFrame frames[SocketCanTransport::kBatch];
  std::uint64_t stamps[SocketCanTransport::kBatch];
  bool all = true;
  std::uint64_t closed = UINT64_MAX;
  for (int b = 0; b < config_.num_buses; ++b) {
    const auto k = static_cast<std::size_t>(b);
    for (int round = 0; round < 8; ++round) {
      const int n = transports_[k].receive(frames, stamps, SocketCanTransport::kBatch);
      for (int i = 0; i < n; ++i) {
        sensor::TickFrameData d;
        if (sensor::decodeTick(frames[i], b, d) != proto::DecodeStatus::kOk ||
            !isAccepted(sequence_[k].check(d.counter).verdict) || (heard_[k] && d.time_ns < latest_ns_[k])) {
          ++counters_.rejected;
          continue;
        }
        ++counters_.ticks;
        if (d.plant_running) ++counters_.plant_running_ticks;
        plant_running_ = d.plant_running;
        latest_ns_[k] = d.time_ns;
        heard_[k] = true;
      }
      if (n < SocketCanTransport::kBatch) break;
    }
    all = all && heard_[k];
    if (latest_ns_[k] < closed) closed = latest_ns_[k];
  }
  if (all && closed > now_ns_) now_ns_ = closed;
}

bool CanLockstepClock::waitUntil(std::uint64_t deadline_ns) {
  std::uint64_t start = 0;
  std::uint64_t last_progress = now_ns_;
  for (;;) {
    drain();
    if (now_ns_ >= deadline_ns) return true;
    if (now_ns_ != last_progress) {  // progress (a bus closed a time, not yet the deadline): wait on
      last_progress = now_ns_;
      start = 0;
    }
    const std::uint64_t wall = wallNs();
    if (start == 0) start = wall;
    if (wall - start >= config_.timeout_ns) {
      ++counters_.timeouts;
      return false;
    }
    const std::int64_t left = static_cast<std::int64_t>(config_.timeout_ns - (wall - start));
    ++counters_.waits;
    waitAnyReadable(transports_.data(), config_.num_buses, left);
  }
}

bool CanLockstepClock::waitForFirstTick(std::uint64_t timeout_ns) {
  const std::uint64_t start = wallNs();
  for (;;) {
    drain();
    bool all = true;
    for (int b = 0; b < config_.num_buses; ++b) all = all && heard_[static_cast<std::size_t>(b)];
    if (all) return true;
    const std::uint64_t wall = wallNs();
    if (wall - start >= timeout_ns) return false;
    waitAnyReadable(transports_.data(), config_.num_buses, static_cast<std::int64_t>(timeout_ns - (wall - start)));
  }
}

std::uint64_t CanLockstepClock::syscalls() const {
  std::uint64_t s = counters_.waits;  // ppoll is not a transport call
  for (const auto& t : transports_) s += t.counters().syscalls;
  return s;
}

}  // namespace wbc::drivers
