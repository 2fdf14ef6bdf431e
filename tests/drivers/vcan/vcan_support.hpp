#pragma once
// Support for the vcan tests: where they run (WBC_VCAN_ENV), which interfaces
// (WBC_VCAN_IFACES, default wbcvcan0..3, as scripts/vcan-run.sh creates them), a main() that
// skips (exit 77) when there is no vcan unless WBC_VCAN_REQUIRED=1, and VcanRig: the lockstep
// rig of rig.hpp over real SocketCAN sockets.
#include <doctest/doctest.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>
#include <linux/can.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "app_args.hpp"
#include "rig.hpp"
#include "wbc/drivers/can_joint_driver.hpp"
#include "wbc/hal/clock.hpp"

namespace wbc::test {

struct VcanEnv {
  char names[4][16] = {};
  const char* environment = "unknown";  ///< native, vm or unknown (run outside scripts/vcan-run.sh)
  bool required = false;
  bool timing_asserted = false;         ///< native and not WBC_VCAN_TIMING=0
};

inline const VcanEnv& vcanEnv() {
  static VcanEnv env = [] {
    VcanEnv e;
    apps::defaultInterfaces(e.names, 4);
    const char* where = std::getenv("WBC_VCAN_ENV");
    if (where != nullptr && (std::strcmp(where, "native") == 0 || std::strcmp(where, "vm") == 0)) e.environment = where;
    const char* req = std::getenv("WBC_VCAN_REQUIRED");
    e.required = req != nullptr && std::strcmp(req, "1") == 0;
    const char* timing = std::getenv("WBC_VCAN_TIMING");
    e.timing_asserted = std::strcmp(e.environment, "native") == 0 && !(timing != nullptr && std::strcmp(timing, "0") == 0);
    return e;
  }();
  return env;
}

/// Empty string when the four interfaces can be used; else why not.
inline const char* vcanUnavailableReason() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return "no SocketCAN in this kernel (socket(PF_CAN) failed)";
  ::close(fd);
  for (const auto& n : vcanEnv().names)
    if (if_nametoindex(n) == 0) return "the vcan interfaces are missing (run through scripts/vcan-run.sh)";
  return "";
}

/// main() of a vcan test binary: 77 = skipped (ctest SKIP_RETURN_CODE).
inline int vcanTestMain(int argc, char** argv) {
  const char* why = vcanUnavailableReason();
  if (why[0] != '\0') {
    std::printf("vcan test: %s: %s\n", vcanEnv().required ? "FAIL" : "SKIPPED", why);
    return vcanEnv().required ? 1 : 77;
  }
  std::printf("vcan test environment: %s (interfaces %s %s %s %s); timing asserted: %s\n", vcanEnv().environment,
              vcanEnv().names[0], vcanEnv().names[1], vcanEnv().names[2], vcanEnv().names[3],
              vcanEnv().timing_asserted ? "yes" : "no (figures only)");
  doctest::Context ctx(argc, argv);
  return ctx.run();
}

using Driver = drivers::CanJointDriver<NJ>;

/// The lockstep rig over vcan: the driver and the emulator each own their sockets; the rig
/// waits, after every send, until the other side's socket has received exactly what was sent
/// (a missing frame is a test failure: vcan must not lose frames).
class VcanRig final : public Rig {
 public:
  VcanRig() {
    const char* names[4] = {vcanEnv().names[0], vcanEnv().names[1], vcanEnv().names[2], vcanEnv().names[3]};
    config_ = testDriverConfig(names);
    driver_ = std::make_unique<Driver>(config_);
    REQUIRE(driver_->configure() == hal::HalStatus::kOk);
    REQUIRE(emulator_.open(drivers::emulatorConfigFor(config_), 0) == hal::HalStatus::kOk);
    drivers::SocketCanOptions send_only;  // no filters: receives nothing
    for (int b = 0; b < 4; ++b) REQUIRE(inject_[static_cast<std::size_t>(b)].open(names[b], send_only) == hal::HalStatus::kOk);
    REQUIRE(driver_->activate() == hal::HalStatus::kOk);
    for (int b = 0; b < 4; ++b) {
      drv_rx_base_[static_cast<std::size_t>(b)] = driver_->transport(b).counters().rx_frames;
      emu_rx_base_[static_cast<std::size_t>(b)] = emulator_.transport(b).counters().rx_frames;
    }
  }

  const drivers::JointBusEngine& engine() const override { return driver_->engine(); }
  drivers::FaultInjector& faults() override { return emulator_.faults(); }
  drivers::EmulatorBus& emulatorBus(int b) override { return emulator_.bus(b); }
  Driver& driver() { return *driver_; }
  drivers::JointEmulator& emulator() { return emulator_; }

  void step(const Command& cmd, Measurements& meas) override {
    driver_->read(meas);
    std::array<std::uint64_t, 4> tx{};
    for (int b = 0; b < 4; ++b) tx[static_cast<std::size_t>(b)] = driver_->engine().busCounters(b).tx_frames;
    driver_->write(cmd);
    for (int b = 0; b < 4; ++b) {
      const auto k = static_cast<std::size_t>(b);
      expect_emu_[k] += driver_->engine().busCounters(b).tx_frames - tx[k];
      last_[k] = driver_->lastCommandFrame(b);
    }
    const std::uint64_t now = cycle_ * kPeriodNs;
    waitForJoints(now);
    std::array<std::uint64_t, 4> emu_tx{};
    for (int b = 0; b < 4; ++b) emu_tx[static_cast<std::size_t>(b)] = emulator_.transport(b).counters().tx_frames;
    emulator_.service(now, cycle_);
    for (int b = 0; b < 4; ++b)
      expect_drv_[static_cast<std::size_t>(b)] += emulator_.transport(b).counters().tx_frames - emu_tx[static_cast<std::size_t>(b)];
    waitForController();
    ++cycle_;
  }
  void injectToController(int b, const drivers::CanFrame& f) override {
    REQUIRE(inject_[static_cast<std::size_t>(b)].send(f));
    ++expect_drv_[static_cast<std::size_t>(b)];
    waitForController();
  }
  void injectToJoints(int b, const drivers::CanFrame& f) override {
    REQUIRE(inject_[static_cast<std::size_t>(b)].send(f));
    ++expect_emu_[static_cast<std::size_t>(b)];
  }
  /// A frame sent by someone else (cansend) that the controller side will receive.
  void expectForeignFrameAtController(int b) {
    ++expect_drv_[static_cast<std::size_t>(b)];
    waitForController();
  }
  void expectForeignFrameAtJoints(int b) { ++expect_emu_[static_cast<std::size_t>(b)]; }
  bool requestReenable() override { return driver_->requestReenable(); }
  bool controllerFailed() const override { return driver_->state() == hal::LifecycleState::kError; }
  const drivers::CanFrame& lastCommandFrame(int b) const override { return last_[static_cast<std::size_t>(b)]; }
  drivers::SocketCanTransport& injector(int b) { return inject_[static_cast<std::size_t>(b)]; }
  /// Frames the controller's socket of bus b received beyond what the rig expected (should be 0).
  std::int64_t unexpectedAtController(int b) {
    driver_->receive();
    const auto k = static_cast<std::size_t>(b);
    return static_cast<std::int64_t>(driver_->transport(b).counters().rx_frames - drv_rx_base_[k]) -
           static_cast<std::int64_t>(expect_drv_[k]);
  }

 private:
  static constexpr std::uint64_t kWaitLimitNs = 5'000'000'000;  // generous: the VM is slow

  void waitForJoints(std::uint64_t now) {
    hal::MonotonicClock clock;
    const std::uint64_t give_up = clock.nowNs() + kWaitLimitNs;
    for (;;) {
      bool all = true;
      for (int b = 0; b < 4; ++b) {
        emulator_.collect(b, now);
        const auto k = static_cast<std::size_t>(b);
        all = all && emulator_.transport(b).counters().rx_frames - emu_rx_base_[k] >= expect_emu_[k];
      }
      if (all) return;
      if (clock.nowNs() > give_up) {
        FAIL("a command frame sent on vcan never reached the emulated joints");
        return;
      }
      drivers::waitAnyReadable(&emulator_.transport(0), 4, 1'000'000);
    }
  }
  void waitForController() {
    hal::MonotonicClock clock;
    const std::uint64_t give_up = clock.nowNs() + kWaitLimitNs;
    for (;;) {
      driver_->receive();
      bool all = true;
      for (int b = 0; b < 4; ++b) {
        const auto k = static_cast<std::size_t>(b);
        all = all && driver_->transport(b).counters().rx_frames - drv_rx_base_[k] >= expect_drv_[k];
      }
      if (all) return;
      if (clock.nowNs() > give_up) {
        FAIL("a state frame sent on vcan never reached the controller");
        return;
      }
      driver_->waitAnyReadable(1'000'000);
    }
  }

  drivers::JointDriverConfig config_{};
  std::unique_ptr<Driver> driver_;
  drivers::JointEmulator emulator_;
  std::array<drivers::SocketCanTransport, 4> inject_{};
  std::array<drivers::CanFrame, 4> last_{};
  std::array<std::uint64_t, 4> expect_emu_{};
  std::array<std::uint64_t, 4> expect_drv_{};
  std::array<std::uint64_t, 4> drv_rx_base_{};
  std::array<std::uint64_t, 4> emu_rx_base_{};
};

}  // namespace wbc::test
