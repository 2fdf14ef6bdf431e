// wbc_board: the board executable. The Linux real-time loop (hal::runLoop) at 1 kHz around the
// SocketCAN joint driver of the TORO-like robot, in joint-space hold/damping mode until the
// balancing controller exists (board::HoldController). Prints a key=value summary at the end.
//
//   wbc_board [--ifaces can0,can1,can2,can3] [--cycles N] [--period-us 1000] [--fifo PRIO]
//             [--cpu N] [--lock-memory] [--kp 40] [--kd 2] [--auto-reenable-cycles N]
//             [--max-overruns N]
//
// --fifo/--cpu/--lock-memory: each refused setting is reported on stderr with the reason and
// the fix (the loop then runs without it). --max-overruns N: the deadline-miss policy; more
// than N overrunning cycles in a row end the loop (the driver is deactivated: damping).
//
// Exit status: 0 the run ended (cycles done or SIGINT/SIGTERM), 1 the driver could not be
// configured or activated, 2 bad arguments, 3 the driver went to its error state, 4 the loop
// gave up on missed deadlines.
#include <csignal>
#include <cstdio>
#include <cstring>

#include "app_args.hpp"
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

int usage() {
  std::fprintf(stderr,
               "usage: wbc_board [--ifaces a,b,c,d] [--cycles N] [--period-us US] [--fifo PRIO] [--cpu N]\n"
               "                 [--lock-memory] [--kp NM_PER_RAD] [--kd NMS_PER_RAD] [--auto-reenable-cycles N]\n"
               "                 [--max-overruns N]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  char ifaces[4][16] = {};
  int num_ifaces = wbc::apps::defaultInterfaces(ifaces, 4);
  wbc::hal::RtLoopConfig loop;
  loop.max_cycles = 0;
  wbc::board::HoldConfig hold;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    long n = 0;
    double x = 0.0;
    if (std::strcmp(a, "--lock-memory") == 0) {
      loop.lock_memory = true;
      continue;
    }
    if (v == nullptr) return usage();
    ++i;
    if (std::strcmp(a, "--ifaces") == 0) {
      num_ifaces = wbc::apps::splitList(v, ifaces, 4);
    } else if (std::strcmp(a, "--cycles") == 0 && wbc::apps::parseLong(v, n) && n >= 0) {
      loop.max_cycles = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--period-us") == 0 && wbc::apps::parseLong(v, n) && n > 0) {
      loop.period_ns = static_cast<std::uint64_t>(n) * 1000u;
    } else if (std::strcmp(a, "--fifo") == 0 && wbc::apps::parseLong(v, n) && n >= 0 && n <= 99) {
      loop.fifo_priority = static_cast<int>(n);
    } else if (std::strcmp(a, "--cpu") == 0 && wbc::apps::parseLong(v, n) && n >= 0) {
      loop.cpu = static_cast<int>(n);
    } else if (std::strcmp(a, "--max-overruns") == 0 && wbc::apps::parseLong(v, n) && n >= 0) {
      loop.max_consecutive_overruns = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--kp") == 0 && wbc::apps::parseDouble(v, x) && x >= 0.0) {
      hold.stiffness_Nm_per_rad = x;
    } else if (std::strcmp(a, "--kd") == 0 && wbc::apps::parseDouble(v, x) && x >= 0.0) {
      hold.damping_Nm_s_per_rad = x;
    } else if (std::strcmp(a, "--auto-reenable-cycles") == 0 && wbc::apps::parseLong(v, n) && n >= 0) {
      hold.auto_reenable_cycles = static_cast<int>(n);
    } else {
      return usage();
    }
  }
  if (num_ifaces != 4) {
    std::fprintf(stderr, "wbc_board: need 4 interfaces (one per joint bus)\n");
    return 2;
  }

  // The firmware model must build: it is what the balancing controller will run on.
  static wbc::toro_like::Model model;
  const wbc::ModelBuildResult built = wbc::toro_like::buildModel(model);
  if (!built.ok()) {
    std::fprintf(stderr, "wbc_board: model does not build: %s %s\n", wbc::describe(built.code), built.element);
    return 1;
  }

  const char* names[4] = {ifaces[0], ifaces[1], ifaces[2], ifaces[3]};
  static Driver driver(wbc::drivers::toroLikeDriverConfig(names));
  wbc::hal::HalStatus s = driver.configure();
  if (s == wbc::hal::HalStatus::kOk) s = driver.activate();
  if (s != wbc::hal::HalStatus::kOk) {
    std::fprintf(stderr, "wbc_board: driver: %s\n", wbc::hal::describe(s));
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
  std::printf("syscalls_per_cycle=%.2f\n", stats.cycles == 0 ? 0.0 : static_cast<double>(sys1 - sys0) / static_cast<double>(stats.cycles));
  stats.wakeup_lateness.print(stdout, "wakeup_lateness");
  stats.cycle_work.print(stdout, "cycle_work");
  std::fflush(stdout);
  if (failed) return 3;
  return loop_status == wbc::hal::HalStatus::kDeadlineMissed ? 4 : 0;
}
