// GIVEN 25 joints on four vcan buses WHEN the driver runs at 1 kHz for 10 s (hal::runLoop,
// CLOCK_MONOTONIC) against the free-running emulator in its own thread THEN no frame is lost,
// corrupted, repeated or misordered, in either direction (asserted in every environment).
// Loop lateness, round-trip latency (command sent -> state frame's kernel receive stamp), held
// and late answers are figures, printed as histograms; they are asserted only on native vcan
// (WBC_VCAN_ENV=native, unless WBC_VCAN_TIMING=0).
#include <thread>

#include "hold_controller.hpp"
#include "vcan_support.hpp"
#include "wbc/hal/rt_loop.hpp"

namespace wbc::test {
namespace {

constexpr std::uint64_t kCycles = 10'000;  // 10 s at 1 kHz

class CleanTask final : public hal::CycleTask {
 public:
  CleanTask(Driver& d, board::HoldController<NJ>& hc) : driver_(d), controller_(hc) {}
  bool cycle(std::uint64_t, std::uint64_t) override {
    driver_.read(meas_);
    for (int j = 0; j < NJ; ++j) {
      const drivers::JointReading& r = driver_.engine().reading(j);
      const auto k = static_cast<std::size_t>(j);
      if (r.rx_stamp_ns != last_stamp_[k]) {  // a fresh frame this cycle (ok or node-reported fault)
        last_stamp_[k] = r.rx_stamp_ns;
        const std::uint64_t sent = sent_rt_[static_cast<std::size_t>(busOf(j))];
        if (sent != 0 && r.rx_stamp_ns > sent) round_trip.add(r.rx_stamp_ns - sent);
      }
    }
    bool reenable = false;
    controller_.step(meas_, driver_.safeMode(), cmd_, reenable);
    if (controller_.mode() == board::BoardMode::kHolding) ++holding_cycles;
    if (reenable && driver_.requestReenable()) controller_.reenabled();
    const std::uint64_t now_rt = hal::realtimeNowNs();
    driver_.write(cmd_);
    for (auto& s : sent_rt_) s = now_rt;
    return true;
  }
  hal::LatencyHistogram round_trip;
  std::uint64_t holding_cycles = 0;

 private:
  static int busOf(int j) { return j < 6 ? 0 : (j < 12 ? 1 : (j < 19 ? 2 : 3)); }
  Driver& driver_;
  board::HoldController<NJ>& controller_;
  Measurements meas_;
  Command cmd_;
  std::array<std::uint64_t, NJ> last_stamp_{};
  std::array<std::uint64_t, 4> sent_rt_{};
};

}  // namespace

TEST_CASE("GIVEN 25 joints at 1 kHz for 10 s on vcan WHEN driver and emulator run free THEN no frame is lost, corrupted or misordered") {
  const VcanEnv& env = vcanEnv();
  const char* names[4] = {env.names[0], env.names[1], env.names[2], env.names[3]};
  const drivers::JointDriverConfig cfg = drivers::toroLikeDriverConfig(names);  // production settings
  auto driver = std::make_unique<Driver>(cfg);
  auto emulator = std::make_unique<drivers::JointEmulator>();
  hal::MonotonicClock clock;
  REQUIRE(emulator->open(drivers::emulatorConfigFor(cfg), clock.nowNs()) == hal::HalStatus::kOk);
  REQUIRE(driver->configure() == hal::HalStatus::kOk);
  REQUIRE(driver->activate() == hal::HalStatus::kOk);
  std::atomic<bool> stop{false};
  std::thread joints([&] { emulator->run(stop); });

  board::HoldConfig hold;
  hold.auto_reenable_cycles = 100;
  auto controller = std::make_unique<board::HoldController<NJ>>(hold);
  auto task = std::make_unique<CleanTask>(*driver, *controller);
  hal::RtLoopConfig loop;
  loop.max_cycles = kCycles;
  auto stats = std::make_unique<hal::RtLoopStats>();
  const std::uint64_t sys0 = driver->syscalls();
  const std::uint64_t t0 = clock.nowNs();
  REQUIRE(hal::runLoop(clock, loop, *task, *stats) == hal::HalStatus::kOk);
  const std::uint64_t wall = clock.nowNs() - t0;
  const std::uint64_t sys1 = driver->syscalls();
  // Let the last answers land, then stop the joints and collect everything still in flight.
  clock.sleepUntilNs(clock.nowNs() + 50'000'000);
  stop.store(true);
  joints.join();
  clock.sleepUntilNs(clock.nowNs() + 20'000'000);
  driver->receive();

  const drivers::JointCounters j = driver->engine().totalJointCounters();
  const drivers::BusCounters b = driver->engine().totalBusCounters();
  const drivers::EmulatorBusCounters e = emulator->totalCounters();
  std::uint64_t drv_rx = 0, drv_tx = 0, emu_rx = 0, emu_tx = 0;
  for (int k = 0; k < 4; ++k) {
    drv_rx += driver->transport(k).counters().rx_frames;
    drv_tx += driver->transport(k).counters().tx_frames;
    emu_rx += emulator->transport(k).counters().rx_frames;
    emu_tx += emulator->transport(k).counters().tx_frames;
  }
  std::printf("\n==== clean run, environment %s: %llu cycles in %.2f s wall\n", env.environment,
              static_cast<unsigned long long>(stats->cycles), static_cast<double>(wall) * 1e-9);
  std::printf("frames: commands sent %llu, received by the joints %llu; states sent %llu, received %llu\n",
              static_cast<unsigned long long>(drv_tx), static_cast<unsigned long long>(emu_rx),
              static_cast<unsigned long long>(emu_tx), static_cast<unsigned long long>(drv_rx));
  std::printf("vcan throughput: %.0f frames/s sent (both directions)\n",
              static_cast<double>(drv_tx + emu_tx) / (static_cast<double>(wall) * 1e-9));
  std::printf("states accepted fresh %llu of %llu (%.3f %%), answered late (delayed) %llu, held joint-cycles %llu, stale events %llu\n",
              static_cast<unsigned long long>(j.frames_accepted), static_cast<unsigned long long>(25 * (stats->cycles - 1)),
              100.0 * static_cast<double>(j.frames_accepted) / static_cast<double>(25 * (stats->cycles - 1)),
              static_cast<unsigned long long>(j.delayed), static_cast<unsigned long long>(j.held_cycles),
              static_cast<unsigned long long>(j.stale_events));
  std::printf("joints: commands stale on arrival %llu, watchdog latches %llu; controller: damping entries %llu, loop overruns %llu\n",
              static_cast<unsigned long long>(e.stale), static_cast<unsigned long long>(emulator->totalLatchEvents()),
              static_cast<unsigned long long>(controller->dampingEntries()), static_cast<unsigned long long>(stats->overruns));
  std::printf("controller holding the posture in %.1f %% of the cycles, re-enables %llu\n",
              100.0 * static_cast<double>(task->holding_cycles) / static_cast<double>(stats->cycles),
              static_cast<unsigned long long>(controller->reenables()));
  std::printf("driver system calls per cycle: %.2f\n", static_cast<double>(sys1 - sys0) / static_cast<double>(stats->cycles));
  stats->wakeup_lateness.print(stdout, "loop wake-up lateness");
  stats->cycle_work.print(stdout, "driver read + controller + write per cycle");
  task->round_trip.print(stdout, "round trip: command sent -> state frame received (kernel stamp)");

  // Correctness, in every environment: nothing lost, corrupted, repeated or misordered.
  CHECK(stats->cycles == kCycles);
  CHECK(emu_rx == drv_tx);  // every command arrived
  CHECK(drv_rx == emu_tx);  // every state frame arrived
  CHECK(j.crc_errors == 0);
  CHECK(j.wrong_source == 0);
  CHECK(j.malformed == 0);
  CHECK(j.repeated == 0);
  CHECK(j.reordered == 0);
  CHECK(j.too_old == 0);
  CHECK(j.lost == 0);
  CHECK(b.unknown_id == 0);
  CHECK(b.socket_drops == 0);
  CHECK(b.tx_failed == 0);
  CHECK(b.error_frames == 0);
  CHECK(e.crc_errors == 0);
  CHECK(e.malformed == 0);
  CHECK(e.repeated == 0);
  CHECK(e.reordered == 0);
  CHECK(e.too_old == 0);
  CHECK(e.lost == 0);
  CHECK(e.send_failed == 0);
  CHECK(e.queue_overflows == 0);
  CHECK(e.states_sent == emu_tx);
  CHECK(j.frames_accepted + j.delayed <= drv_rx);
  CHECK(j.frames_accepted > 0);
  // Timing, only where the environment keeps time.
  if (env.timing_asserted) {
    CHECK(stats->overruns * 100 < kCycles);                 // < 1 % of cycles
    CHECK(j.held_cycles * 100 < 25 * kCycles);              // < 1 % of joint-cycles held
    CHECK(j.stale_events == 0);
    CHECK(emulator->totalLatchEvents() == 0);
    CHECK(controller->dampingEntries() == 0);
    CHECK(task->round_trip.quantileUpperUs(0.99) <= 1024);  // 99 % of answers within ~1 ms
  }
}

}  // namespace wbc::test
