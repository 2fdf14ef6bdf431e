// wbc_board: the board executable. The Linux real-time loop (hal::runLoop) at 1 kHz around the
// SocketCAN joint driver of the TORO-like robot, in joint-space hold/damping mode until the
// balancing controller exists (board::HoldController). Prints a key=value summary at the end.
//
//   wbc_board [--ifaces can0,can1,can2,can3] [--cycles N] [--period-us 1000] [--fifo PRIO]
//             [--cpu N] [--lock-memory] [--kp 40] [--kd 2] [--auto-reenable-cycles N]
//             [--max-overruns N] [--help]
//
// Options, their ranges and the exit codes: board_args.hpp (and docs/errors.md). Every bad
// option is named with its valid range before anything is opened.
//
// --fifo/--cpu/--lock-memory: each refused setting is reported on stderr with the reason and
// the fix (the loop then runs without it). --max-overruns N: the deadline-miss policy; more
// than N overrunning cycles in a row end the loop (the driver is deactivated: damping).
//
// Exit status: 0 the run ended (cycles done or SIGINT/SIGTERM) or --help, 1 the driver could not
// be configured or activated, 2 bad arguments, 3 the driver went to its error state, 4 the loop
// gave up on missed deadlines.
#include <net/if.h>

#include <csignal>
#include <cstdio>
#include <cstring>

#include "board_args.hpp"
#include "hold_controller.hpp"
#include "wbc/drivers/can_joint_driver.hpp"
#include "wbc/hal/rt_loop.hpp"
#include "wbc/robots/toro_like.hpp"

namespace {

using Driver = wbc::drivers::CanJointDriver<wbc::toro_like::kNumJoints>;
using Controller = wbc::board::HoldController<wbc::toro_like::kNumJoints>;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }

class BoardTask final : public wbc::hal::CycleTask {
 public:
  BoardTask(Driver& driver, Controller& controller) : driver_(driver), controller_(controller) {}

  bool cycle(std::uint64_t, std::uint64_t) override {
    const wbc::hal::HalStatus r = driver_.read(measurements_);
    if (r == wbc::hal::HalStatus::kBusFailed || driver_.state() == wbc::hal::LifecycleState::kError) {
      failed_ = true;
      return false;
    }
    bool want_reenable = false;
    controller_.step(measurements_, driver_.safeMode(), command_, want_reenable);
    if (want_reenable && driver_.requestReenable()) controller_.reenabled();
    if (driver_.write(command_) == wbc::hal::HalStatus::kSafeMode) ++safe_mode_writes_;
    return true;
  }

  bool failed() const { return failed_; }
  std::uint64_t safeModeWrites() const { return safe_mode_writes_; }

 private:
  Driver& driver_;
  Controller& controller_;
  wbc::JointMeasurements<wbc::toro_like::kNumJoints> measurements_;
  wbc::JointCommand<wbc::toro_like::kNumJoints> command_;
  bool failed_ = false;
  std::uint64_t safe_mode_writes_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  static wbc::apps::BoardOptions opt;
  wbc::apps::ArgsMessage msg;
  switch (wbc::apps::parseBoardArgs(argc, argv, opt, msg)) {
    case wbc::apps::ArgsStatus::kOk: break;
    case wbc::apps::ArgsStatus::kHelp: std::fputs(wbc::apps::boardUsage(), stdout); return 0;
    case wbc::apps::ArgsStatus::kError:
      std::fprintf(stderr, "wbc_board: %s\nwbc_board: run 'wbc_board --help' for the options and their ranges\n", msg.text);
      return 2;
  }
  wbc::hal::RtLoopConfig& loop = opt.loop;
  const wbc::board::HoldConfig& hold = opt.hold;

  // The firmware model must build: it is what the balancing controller will run on.
  static wbc::toro_like::Model model;
  const wbc::ModelBuildResult built = wbc::toro_like::buildModel(model);
  if (!built.ok()) {
    std::fprintf(stderr, "wbc_board: model does not build: %s %s\n", wbc::describe(built.code), built.element);
    return 1;
  }

  const char* names[4] = {opt.ifaces[0], opt.ifaces[1], opt.ifaces[2], opt.ifaces[3]};
  static Driver driver(wbc::drivers::toroLikeDriverConfig(names));
  wbc::hal::HalStatus s = driver.configure();
  if (s == wbc::hal::HalStatus::kOk) s = driver.activate();
  if (s != wbc::hal::HalStatus::kOk) {
    std::fprintf(stderr, "wbc_board: driver on %s,%s,%s,%s: %s\n", names[0], names[1], names[2], names[3],
                 wbc::hal::describe(s));
    for (const char* n : names)
      if (if_nametoindex(n) == 0) std::fprintf(stderr, "wbc_board: no network interface '%s'\n", n);
    return 1;
  }
  wbc::hal::RtPrepareReport rt;
  const wbc::hal::HalStatus rt_status = wbc::hal::prepareRealtimeThread(loop, &rt);
  static char rt_message[1024];
  wbc::hal::formatRtReport(loop, rt, rt_message, sizeof rt_message);
  if (rt_message[0] != '\0')
    std::fprintf(stderr, "wbc_board: %s%s", rt_status == wbc::hal::HalStatus::kOk ? "" : "warning: real-time settings refused:\n",
                 rt_message);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  static Controller controller(hold);
  static BoardTask task(driver, controller);
  wbc::hal::MonotonicClock clock;
  static wbc::hal::RtLoopStats stats;
  const std::uint64_t sys0 = driver.syscalls();
  const wbc::hal::HalStatus loop_status = wbc::hal::runLoop(clock, loop, task, stats, &g_stop);
  if (loop_status == wbc::hal::HalStatus::kDeadlineMissed)
    std::fprintf(stderr, "wbc_board: %s (more than %llu in a row); deactivating the driver (damping)\n",
                 wbc::hal::describe(loop_status), static_cast<unsigned long long>(loop.max_consecutive_overruns));
  const std::uint64_t sys1 = driver.syscalls();
  const bool failed = task.failed();
  if (driver.state() == wbc::hal::LifecycleState::kActive) driver.deactivate();

  const auto j = driver.engine().totalJointCounters();
  const auto b = driver.engine().totalBusCounters();
  std::printf("model_joints=%d\n", wbc::toro_like::kNumJoints);
  std::printf("cycles=%llu\noverruns=%llu\nskipped_deadlines=%llu\nmax_consecutive_overruns=%llu\n",
              static_cast<unsigned long long>(stats.cycles), static_cast<unsigned long long>(stats.overruns),
              static_cast<unsigned long long>(stats.skipped_deadlines),
              static_cast<unsigned long long>(stats.max_consecutive_overruns));
  std::printf("rt_fifo=%s\nrt_memory_locked=%s\n", rt.fifo_applied ? "yes" : "no", rt.lock_applied ? "yes" : "no");
  std::printf("final_mode=%s\nhold_entries=%llu\ndamping_entries=%llu\nreenables=%llu\n", wbc::board::describe(controller.mode()),
              static_cast<unsigned long long>(controller.holdEntries()),
              static_cast<unsigned long long>(controller.dampingEntries()),
              static_cast<unsigned long long>(controller.reenables()));
  std::printf("first_hold_cycle=%lld\nfirst_damping_cycle=%lld\nworst_detection_cycles=%lld\n",
              static_cast<long long>(controller.firstHoldCycle()), static_cast<long long>(controller.firstDampingCycle()),
              static_cast<long long>(controller.worstDetectionCycles()));
  std::printf("safe_mode_writes=%llu\n", static_cast<unsigned long long>(task.safeModeWrites()));
  std::printf("frames_accepted=%llu\ncrc_errors=%llu\nwrong_source=%llu\nmalformed=%llu\nrepeated=%llu\nreordered=%llu\n"
              "lost=%llu\ndelayed=%llu\nheld_cycles=%llu\nstale_events=%llu\nnode_fault_events=%llu\n",
              static_cast<unsigned long long>(j.frames_accepted), static_cast<unsigned long long>(j.crc_errors),
              static_cast<unsigned long long>(j.wrong_source), static_cast<unsigned long long>(j.malformed),
              static_cast<unsigned long long>(j.repeated), static_cast<unsigned long long>(j.reordered),
              static_cast<unsigned long long>(j.lost), static_cast<unsigned long long>(j.delayed),
              static_cast<unsigned long long>(j.held_cycles), static_cast<unsigned long long>(j.stale_events),
              static_cast<unsigned long long>(j.node_fault_events));
  std::printf("tx_frames=%llu\ntx_failed=%llu\nrx_frames=%llu\nunknown_id=%llu\nsocket_drops=%llu\nbus_off=%llu\n",
              static_cast<unsigned long long>(b.tx_frames), static_cast<unsigned long long>(b.tx_failed),
              static_cast<unsigned long long>(b.rx_frames), static_cast<unsigned long long>(b.unknown_id),
              static_cast<unsigned long long>(b.socket_drops), static_cast<unsigned long long>(b.bus_off));
  std::printf("error_frames=%llu\nbit_errors=%llu\nstuff_errors=%llu\nform_errors=%llu\nack_errors=%llu\n"
              "controller_overflows=%llu\nerror_bursts=%llu\ndegraded_events=%llu\nbabbling_events=%llu\n"
              "babbling_foreign_events=%llu\nrestarts_requested=%llu\nrestart_requests_failed=%llu\n",
              static_cast<unsigned long long>(b.error_frames), static_cast<unsigned long long>(b.bit_errors),
              static_cast<unsigned long long>(b.stuff_errors), static_cast<unsigned long long>(b.form_errors),
              static_cast<unsigned long long>(b.ack_errors), static_cast<unsigned long long>(b.controller_overflows),
              static_cast<unsigned long long>(b.error_bursts), static_cast<unsigned long long>(b.degraded_events),
              static_cast<unsigned long long>(b.babbling_events), static_cast<unsigned long long>(b.babbling_foreign_events),
              static_cast<unsigned long long>(b.restarts_requested),
              static_cast<unsigned long long>(driver.ioCounters().restart_requests_failed));
  std::printf("syscalls_per_cycle=%.2f\n", stats.cycles == 0 ? 0.0 : static_cast<double>(sys1 - sys0) / static_cast<double>(stats.cycles));
  stats.wakeup_lateness.print(stdout, "wakeup_lateness");
  stats.cycle_work.print(stdout, "cycle_work");
  std::fflush(stdout);
  if (failed) {
    for (int bus = 0; bus < driver.engine().numBuses(); ++bus)
      if (driver.engine().busState(bus) == wbc::drivers::BusState::kFailed)
        std::fprintf(stderr,
                     "wbc_board: bus %d (%s) failed: more bus-offs than allowed, or no valid frame after a restart; "
                     "the driver is in its error state\n",
                     bus, names[bus]);
    std::fprintf(stderr, "wbc_board: the driver went to its error state; exiting 3\n");
    return 3;
  }
  return loop_status == wbc::hal::HalStatus::kDeadlineMissed ? 4 : 0;
}
