#pragma once
/// The SocketCAN joint driver: hal::JointBus<NJ> over several CAN FD buses, one raw socket per
/// bus, the protocol logic in JointBusEngine.
///
///   configure(): validates the layout, opens and binds the sockets, and starts the bus-off
///                restart helper (BusRestarter: its netlink socket and thread) -- the only step
///                that may allocate or fail for OS reasons
///   activate():  discards queued frames, resets health (all kMissing) and the bus states
///   read():      drains every socket (recvmmsg, non-blocking), then closes the cycle: fresh
///                frames -> kOk / kFault, missing -> kHeld for hold_cycles, then kStale
///   write():     one command frame per bus (send, non-blocking); kSafeMode when the driver
///                replaced the command by damping (bus-off, stale joint)
///   deactivate(): sends one damping command to every bus
/// A bus that fails for good (restart budget used up) sends the driver to kError. After a
/// bus-off, read() only signals the restart helper; no socket is opened in the cycle.
#include <linux/can/error.h>

#include <array>
#include <cstdint>

#include "wbc/drivers/bus_restarter.hpp"
#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/socketcan.hpp"
#include "wbc/hal/devices.hpp"

namespace wbc::drivers {

/// Per-bus transport statistics plus the restart attempts made.
struct DriverIoCounters {
  std::uint64_t receive_calls = 0;
  std::uint64_t restart_requests_sent = 0;       ///< restarts handed to the helper thread
  std::uint64_t restart_requests_succeeded = 0;  ///< the kernel acknowledged the restart
  std::uint64_t restart_requests_failed = 0;  ///< netlink restart refused (vcan, no CAP_NET_ADMIN, restart-ms set)
  std::uint64_t flushed_at_activate = 0;
};

template <int NJ>
class CanJointDriver final : public hal::JointBus<NJ> {
  static_assert(NJ >= 1 && NJ <= kMaxJoints, "joint count out of range");

 public:
  explicit CanJointDriver(const JointDriverConfig& config) : config_(config) {}

  const JointBusEngine& engine() const { return engine_; }
  const SocketCanTransport& transport(int bus) const { return transports_[static_cast<std::size_t>(bus)]; }
  const DriverIoCounters& ioCounters() const { return io_; }
  /// The bus-off restart helper (its outcomes; waitIdle() for tests).
  const BusRestarter& restarter() const { return restarter_; }
  /// Total system calls of all transports since configure, plus the restart helper's wake-ups
  /// made from the cycle (for the per-cycle budget; the helper's own calls are not the cycle's).
  std::uint64_t syscalls() const {
    std::uint64_t s = restarter_.cycleSyscalls();
    for (int b = 0; b < engine_.numBuses(); ++b) s += transports_[static_cast<std::size_t>(b)].counters().syscalls;
    return s;
  }
  /// The frame last handed to the transport for bus (for tests and logs).
  const CanFrame& lastCommandFrame(int bus) const { return frames_[static_cast<std::size_t>(bus)]; }

  /// Drains all sockets into the engine without closing the cycle (non-blocking). read()
  /// calls it; a loop may call it earlier too, e.g. while waiting for the states of a cycle.
  void receive() {
    CanFrame frames[SocketCanTransport::kBatch];
    std::uint64_t stamps[SocketCanTransport::kBatch];
    for (int b = 0; b < engine_.numBuses(); ++b) {
      SocketCanTransport& t = transports_[static_cast<std::size_t>(b)];
      // Bounded: at most kMaxBatchesPerBus x kBatch frames per bus and call.
      for (int round = 0; round < kMaxBatchesPerBus; ++round) {
        const int n = t.receive(frames, stamps, SocketCanTransport::kBatch);
        ++io_.receive_calls;
        for (int i = 0; i < n; ++i) engine_.onFrame(b, frames[i], stamps[i]);
        if (n < SocketCanTransport::kBatch) break;
      }
      engine_.onSocketDrops(b, t.kernelDrops());
    }
  }

  /// Blocks (one ppoll over all bus sockets) until a frame waits on any bus or timeout_ns
  /// passed; for loops that wait for the answers of a cycle. Returns false on timeout.
  bool waitAnyReadable(std::int64_t timeout_ns) {
    return drivers::waitAnyReadable(transports_.data(), engine_.numBuses(), timeout_ns);
  }

  /// Safe mode: bus-off, a stale joint, or one missing after the start-up grace.
  bool safeMode() const override { return engine_.safeMode(); }

 protected:
  hal::HalStatus onConfigure() override {
    hal::HalStatus s = engine_.configure(config_, NJ);
    if (s != hal::HalStatus::kOk) return s;
    SocketCanOptions opt;
    opt.filters[0] = CanFilter{proto::kStateFilterId, proto::kStateFilterMask};
    opt.num_filters = 1;
    opt.error_mask = kErrorClasses;
    opt.timestamps = true;
    int ifindex[proto::kMaxBuses] = {};
    for (int b = 0; b < engine_.numBuses(); ++b) {
      s = transports_[static_cast<std::size_t>(b)].open(config_.buses[static_cast<std::size_t>(b)].interface, opt);
      if (s != hal::HalStatus::kOk) {
        for (int k = 0; k < b; ++k) transports_[static_cast<std::size_t>(k)].close();
        return s;
      }
      ifindex[b] = transports_[static_cast<std::size_t>(b)].interfaceIndex();
    }
    s = restarter_.start(ifindex, engine_.numBuses());
    if (s != hal::HalStatus::kOk) {
      for (auto& t : transports_) t.close();
      return s;
    }
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onActivate() override {
    for (int b = 0; b < engine_.numBuses(); ++b)
      io_.flushed_at_activate += static_cast<std::uint64_t>(transports_[static_cast<std::size_t>(b)].flush());
    engine_.activate();
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onDeactivate() override {
    JointCommand<NJ> damp;
    for (int j = 0; j < NJ; ++j) {
      damp.mode[static_cast<std::size_t>(j)] = JointMode::kDamping;
      damp.damping_Nm_s_per_rad[j] = config_.safe_damping_Nm_s_per_rad;
    }
    return onWrite(damp) == hal::HalStatus::kIoError ? hal::HalStatus::kIoError : hal::HalStatus::kOk;
  }
  hal::HalStatus onCleanup() override {
    restarter_.stop();
    for (auto& t : transports_) t.close();
    return hal::HalStatus::kOk;
  }
  void onError() override {}
  /// Leave safe mode and release the nodes' watchdog latches (see JointBusEngine::requestReenable).
  bool onRequestReenable() override { return engine_.requestReenable(); }

  hal::HalStatus onRead(JointMeasurements<NJ>& out) override {
    receive();
    engine_.finishRead();
    // Bus-off restarts: only a signal to the helper thread (no socket, no netlink here). Its
    // outcomes come back as counters; a refusal (restart-ms, vcan) changes nothing, because the
    // engine watches the recovery by itself.
    std::uint64_t succeeded = 0;
    std::uint64_t failed = 0;
    for (int b = 0; b < engine_.numBuses(); ++b) {
      if (engine_.takeRestartRequest(b) && restarter_.request(b)) ++io_.restart_requests_sent;
      succeeded += restarter_.succeeded(b);
      failed += restarter_.failed(b);
    }
    if (succeeded > io_.restart_requests_succeeded) io_.restart_requests_succeeded = succeeded;
    if (failed > io_.restart_requests_failed) io_.restart_requests_failed = failed;
    exportMeasurements(engine_, out);
    if (engine_.fatal()) {
      this->enterError(hal::HalStatus::kBusFailed);
      return hal::HalStatus::kBusFailed;
    }
    for (int b = 0; b < engine_.numBuses(); ++b)
      if (engine_.busState(b) == BusState::kBusOff) return hal::HalStatus::kBusOff;
    return hal::HalStatus::kOk;
  }

  hal::HalStatus onWrite(const JointCommand<NJ>& command) override {
    std::array<bool, proto::kMaxBuses> send{};
    const hal::HalStatus s = engine_.buildCommands(command.mode.data(), command.torque_Nm.data(),
                                                   command.damping_Nm_s_per_rad.data(), frames_, send);
    bool io_error = false;
    for (int b = 0; b < engine_.numBuses(); ++b) {
      if (!send[static_cast<std::size_t>(b)]) continue;
      const bool ok = transports_[static_cast<std::size_t>(b)].send(frames_[static_cast<std::size_t>(b)]);
      engine_.noteSent(b, ok);
      io_error = io_error || !ok;
    }
    if (s == hal::HalStatus::kSafeMode) return s;
    return io_error ? hal::HalStatus::kIoError : hal::HalStatus::kOk;
  }

 private:
  static constexpr int kMaxBatchesPerBus = 8;
  // Error classes acted on or counted (not CAN_ERR_BUSERROR: it can flood).
  static constexpr std::uint32_t kErrorClasses = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX |
                                                 CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_CNT;

  JointDriverConfig config_;
  JointBusEngine engine_;
  std::array<SocketCanTransport, proto::kMaxBuses> transports_{};
  std::array<CanFrame, proto::kMaxBuses> frames_{};
  BusRestarter restarter_;
  DriverIoCounters io_;
};

}  // namespace wbc::drivers
