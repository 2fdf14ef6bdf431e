#pragma once
/// The lockstep clock: hal::Clock on the simulation bridge's time (docs/firmware.md, "Lockstep
/// protocol"). The bridge closes the frames of each sensor time t with one time frame per bus
/// (sensor::TickFrameData, identifier 0x7F0 + bus, sent after everything else of t on that
/// bus); the firmware's clock is the latest t that every bus has closed. So hal::runLoop, whose
/// sleepUntilNs(deadline) returns once that time reaches the deadline, releases the cycle of t
/// exactly when all of t's frames are in the drivers' sockets, however slow the host is, and
/// the same firmware binary runs on MonotonicClock (a timer) on the board.
///
///   configure(): opens one socket per bus (kernel filter: that bus's time frame only)
///   nowNs():     the time every bus has closed (cached; no system call)
///   sleepUntilNs(deadline): drains the sockets (recvmmsg) and waits (ppoll) until that time
///                reaches the deadline; gives up after timeout_ns of wall time without it
///                (counted: a stopped or dead bridge), so the loop runs on and the drivers'
///                timeouts take the robot to damping
/// Time frames are E2E-checked (CRC-16, alive counter); a corrupted, repeated or backward one is
/// counted and ignored. Not thread-safe; nothing allocates after configure().
#include <array>
#include <cstdint>

#include "wbc/drivers/e2e.hpp"
#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/sensor_protocol.hpp"
#include "wbc/drivers/socketcan.hpp"
#include "wbc/hal/clock.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

struct LockstepClockConfig {
  int num_buses = 0;
  std::array<char[kInterfaceNameCapacity], proto::kMaxBuses> interfaces{};
  std::uint64_t timeout_ns = 5'000'000'000;  ///< wall time without progress before sleepUntilNs gives up
};

struct LockstepClockCounters {
  std::uint64_t ticks = 0;             ///< valid time frames received (all buses)
  std::uint64_t rejected = 0;          ///< corrupted, malformed, repeated, out-of-order or backward
  std::uint64_t waits = 0;             ///< ppoll calls made while waiting
  std::uint64_t timeouts = 0;          ///< sleepUntilNs gave up (no progress for timeout_ns)
  std::uint64_t plant_running_ticks = 0;  ///< time frames that said the plant runs (gantry released)
};

class CanLockstepClock final : public hal::Clock {
 public:
  explicit CanLockstepClock(const LockstepClockConfig& config) : config_(config) {}

  /// Opens the sockets. Configure-time only.
  hal::HalStatus configure();
  void close();
  /// Blocks until every bus has delivered a time frame, up to timeout_ns; false on timeout.
  bool waitForFirstTick(std::uint64_t timeout_ns);

  std::uint64_t nowNs() override { return now_ns_; }
  // Defined inline (no key function), as MonotonicClock: code built with RTTI gets the type
  // information although the drivers are built without.
  void sleepUntilNs(std::uint64_t deadline_ns) override { waitUntil(deadline_ns); }
  /// sleepUntilNs() itself; true if the deadline was reached, false on the wall timeout.
  bool waitUntil(std::uint64_t deadline_ns);

  const LockstepClockCounters& counters() const { return counters_; }
  bool plantRunning() const { return plant_running_; }
  std::uint64_t syscalls() const;

 private:
  void drain();
  LockstepClockConfig config_;
  std::array<SocketCanTransport, proto::kMaxBuses> transports_{};
  std::array<SequenceChecker, proto::kMaxBuses> sequence_{};
  std::array<std::uint64_t, proto::kMaxBuses> latest_ns_{};
  std::array<bool, proto::kMaxBuses> heard_{};
  std::uint64_t now_ns_ = 0;
  bool plant_running_ = false;
  LockstepClockCounters counters_;
};

}  // namespace wbc::drivers
