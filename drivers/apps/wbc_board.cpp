// wbc_board: the board firmware. The Linux real-time loop (hal::runLoop) at 1 kHz around the
// core's balancing controller, through the HAL: the SocketCAN joint driver (4 buses), the IMU
// and foot F/T drivers on the same buses, and a clock -- the board's timer, or the simulation
// bridge's time in lockstep (--clock lockstep). The start-up sequence (board_firmware.hpp,
// docs/firmware.md): configure, every node present and healthy, hold (board::HoldController),
// balance on the operator's command, damping on any fault. Commands come from the command line
// (--at MS:COMMAND) or a control FIFO (--control PATH). Prints the events as they happen and a
// key=value summary at the end.
//
//   wbc_board [--ifaces can0,can1,can2,can3] [--cycles N] [--period-us 1000] [--fifo PRIO]
//             [--cpu N] [--lock-memory] [--kp 40] [--kd 2] [--auto-reenable-cycles N]
//             [--max-overruns N] [--startup-timeout-cycles N] [--clock monotonic|lockstep]
//             [--lockstep-timeout-ms MS] [--at MS:COMMAND[:ARGS]]... [--control PATH] [--budget]
//
// Options, their ranges and the exit codes: board_args.hpp (and docs/errors.md). Every bad
// option is named with its valid range before anything is opened.
//
// Exit status: 0 the run ended (cycles done, "stop", SIGINT/SIGTERM) or --help, 1 a driver
// could not be configured or activated (or the controller configuration, or no bridge time in
// lockstep), 2 bad arguments, 3 the joint driver went to its error state, 4 the loop gave up on
// missed deadlines.
#include <fcntl.h>
#include <net/if.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <thread>

#include "board_args.hpp"
#include "board_firmware.hpp"
#include "wbc/drivers/can_joint_driver.hpp"
#include "wbc/drivers/can_sensor_drivers.hpp"
#include "wbc/drivers/lockstep_clock.hpp"
#include "wbc/hal/rt_loop.hpp"
#include "wbc/robots/toro_like_balance.hpp"

namespace {

namespace tl = wbc::toro_like;
using Driver = wbc::drivers::CanJointDriver<tl::kNumJoints>;
using FtDriver = wbc::drivers::CanForceTorqueDriver<tl::kNumForceTorque>;
using wbc::board::BoardFirmware;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }

/// The loop's clock seen from the firmware: the bridge's time in lockstep (absolute, shared
/// with the bridge), the time since the loop started on the board's timer.
class BoardTask final : public wbc::hal::CycleTask {
 public:
  BoardTask(BoardFirmware& fw, Driver& joints, wbc::drivers::CanImuDriver& imu, FtDriver& ft, std::uint64_t origin_ns,
            std::int64_t stall_cycle, std::uint64_t stall_ms)
      : fw_(fw), joints_(joints), imu_(imu), ft_(ft), origin_ns_(origin_ns), stall_cycle_(stall_cycle), stall_ms_(stall_ms) {}
  bool cycle(std::uint64_t now_ns, std::uint64_t cycle) override {
    if (origin_ns_ == kFirstCycle) origin_ns_ = now_ns;
    if (static_cast<std::int64_t>(cycle) == stall_cycle_) {  // --stall: this cycle's work starts late
      timespec ts{static_cast<time_t>(stall_ms_ / 1000u), static_cast<long>(stall_ms_ % 1000u) * 1'000'000L};
      while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
      }
    }
    return fw_.cycle(now_ns - origin_ns_, cycle, joints_, imu_, ft_);
  }
  static constexpr std::uint64_t kFirstCycle = UINT64_MAX;

 private:
  BoardFirmware& fw_;
  Driver& joints_;
  wbc::drivers::CanImuDriver& imu_;
  FtDriver& ft_;
  std::uint64_t origin_ns_;
  std::int64_t stall_cycle_;
  std::uint64_t stall_ms_;
};

void printEvents(BoardFirmware& fw) {
  wbc::board::FirmwareEvent e;
  char line[512];
  while (fw.events().pop(e)) {
    wbc::board::formatEvent(e, line, sizeof line);
    std::fprintf(stderr, "wbc_board: %s\n", line);
  }
}

/// The control FIFO: one command per line, posted to the firmware (supervisor commands) or to
/// the controller's mailbox (runtime parameters). Runs outside the real-time thread.
void controlThread(const char* path, BoardFirmware* fw, const std::atomic<bool>* done) {
  const int fd = ::open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);  // RDWR: no EOF when writers come and go
  if (fd < 0) {
    std::fprintf(stderr, "wbc_board: control: cannot open %s: %s\n", path, std::strerror(errno));
    return;
  }
  char buf[256];
  std::size_t have = 0;
  while (!done->load()) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::read(fd, buf + have, sizeof buf - 1 - have);
    if (n <= 0) continue;
    have += static_cast<std::size_t>(n);
    buf[have] = '\0';
    char* line = buf;
    for (char* nl = std::strchr(line, '\n'); nl != nullptr; nl = std::strchr(line, '\n')) {
      *nl = '\0';
      char word[32] = {};
      double a = 0.0, b = 0.0;
      char arg[16] = {};
      const int k = std::sscanf(line, "%31s %lf %lf", word, &a, &b);
      std::sscanf(line, "%*s %15s", arg);
      using wbc::board::CommandKind;
      if (k < 1) {
      } else if (std::strcmp(word, "balance") == 0) {
        fw->post(CommandKind::kBalance);
      } else if (std::strcmp(word, "damp") == 0) {
        fw->post(CommandKind::kDamp);
      } else if (std::strcmp(word, "reenable") == 0) {
        fw->post(CommandKind::kReenable);
      } else if (std::strcmp(word, "stop") == 0) {
        fw->post(CommandKind::kStop);
      } else if (std::strcmp(word, "loadshare") == 0 && k == 3) {
        const auto r = fw->mailbox().setLoadShare(a, b);
        std::fprintf(stderr, "wbc_board: control: loadshare %g over %g s: %s\n", a, b, r.ok() ? "posted" : "mailbox full");
      } else if (std::strcmp(word, "feedforward") == 0 && (std::strcmp(arg, "on") == 0 || std::strcmp(arg, "off") == 0)) {
        const auto r = fw->mailbox().setFeedforwardEnabled(std::strcmp(arg, "on") == 0);
        std::fprintf(stderr, "wbc_board: control: feedforward %s: %s\n", arg, r.ok() ? "posted" : "mailbox full");
      } else {
        std::fprintf(stderr,
                     "wbc_board: control: unknown command '%s' (balance, damp, reenable, stop, loadshare GAMMA T, "
                     "feedforward on|off)\n",
                     line);
      }
      line = nl + 1;
    }
    have = std::strlen(line);
    std::memmove(buf, line, have);
    if (have >= sizeof buf - 1) have = 0;  // an over-long line: dropped
  }
  ::close(fd);
}

void printHistogram(const char* name, const wbc::hal::LatencyHistogram& h) { h.print(stdout, name); }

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
  const bool lockstep = opt.clock == wbc::apps::BoardClock::kLockstep;

  // ---- configure: the model, the controller, the drivers, the clock --------------------------
  static tl::Model model;
  const wbc::ModelBuildResult built = tl::buildModel(model);
  if (!built.ok()) {
    std::fprintf(stderr, "wbc_board: model does not build: %s %s\n", wbc::describe(built.code), built.element);
    return 1;
  }
  wbc::board::FirmwareConfig fw_config;
  fw_config.hold = opt.hold;
  static BoardFirmware firmware;
  tl::BalanceConfig balance = tl::defaultBalanceConfig();
  balance.com_offset.ft_sees_mass_below = opt.ft_sees_foot_mass;
  fw_config.fault_damping_Nm_s_per_rad = balance.safety.safe_damping_Nms_rad;
  fw_config.hold.safe_damping_Nm_s_per_rad = balance.safety.safe_damping_Nms_rad;
  const wbc::control::ConfigCheck check = firmware.configure(model, balance, fw_config, opt.mission);
  if (!check.ok()) {
    std::fprintf(stderr, "wbc_board: the balancing controller's configuration is refused: %s\n", wbc::control::describe(check.error));
    return 1;
  }

  const char* names[4] = {opt.ifaces[0], opt.ifaces[1], opt.ifaces[2], opt.ifaces[3]};
  wbc::drivers::JointDriverConfig joint_config = wbc::drivers::toroLikeDriverConfig(names);
  joint_config.safe_damping_Nm_s_per_rad = balance.safety.safe_damping_Nms_rad;  // one damping for every safe path
  static Driver driver(joint_config);
  static wbc::drivers::CanImuDriver imu(wbc::drivers::toroLikeSensorDriverConfig(wbc::drivers::toroLikeImuConfig(), names),
                                        driver.engine());
  static FtDriver ft(wbc::drivers::toroLikeSensorDriverConfig(wbc::drivers::toroLikeForceTorqueConfig(), names), driver.engine());
  struct Named {
    wbc::hal::LifecycleComponent* c;
    const char* what;
  };
  const Named devices[] = {{&driver, "joint driver"}, {&imu, "IMU driver"}, {&ft, "F/T driver"}};
  for (const Named& d : devices) {
    wbc::hal::HalStatus s = d.c->configure();
    if (s == wbc::hal::HalStatus::kOk) s = d.c->activate();
    if (s != wbc::hal::HalStatus::kOk) {
      std::fprintf(stderr, "wbc_board: %s on %s,%s,%s,%s: %s\n", d.what, names[0], names[1], names[2], names[3],
                   wbc::hal::describe(s));
      for (const char* n : names)
        if (if_nametoindex(n) == 0) std::fprintf(stderr, "wbc_board: no network interface '%s'\n", n);
      return 1;
    }
  }

  wbc::drivers::LockstepClockConfig lc;
  lc.num_buses = 4;
  for (int b = 0; b < 4; ++b) std::strncpy(lc.interfaces[static_cast<std::size_t>(b)], names[b], wbc::drivers::kInterfaceNameCapacity - 1);
  lc.timeout_ns = opt.lockstep_timeout_ms * 1'000'000u;
  static wbc::drivers::CanLockstepClock lockstep_clock(lc);
  wbc::hal::MonotonicClock monotonic;
  wbc::hal::Clock* clock = &monotonic;
  if (lockstep) {
    const wbc::hal::HalStatus s = lockstep_clock.configure();
    if (s != wbc::hal::HalStatus::kOk) {
      std::fprintf(stderr, "wbc_board: lockstep clock on %s,%s,%s,%s: %s\n", names[0], names[1], names[2], names[3],
                   wbc::hal::describe(s));
      return 1;
    }
    std::fprintf(stderr, "wbc_board: lockstep: waiting for the bridge's time frames on %s,%s,%s,%s\n", names[0], names[1],
                 names[2], names[3]);
    if (!lockstep_clock.waitForFirstTick(lc.timeout_ns * 4)) {
      std::fprintf(stderr, "wbc_board: lockstep: no time frame from the bridge within %llu ms (is wbc_sim_bridge running?)\n",
                   static_cast<unsigned long long>(opt.lockstep_timeout_ms * 4));
      return 1;
    }
    std::fprintf(stderr, "wbc_board: lockstep: bridge time %.3f s\n", static_cast<double>(lockstep_clock.nowNs()) * 1e-9);
    clock = &lockstep_clock;
  }
  firmware.setStopwatch(&monotonic);  // the cycle budget is wall time, whatever the loop's clock

  wbc::hal::RtPrepareReport rt;
  const wbc::hal::HalStatus rt_status = wbc::hal::prepareRealtimeThread(loop, &rt);
  static char rt_message[1024];
  wbc::hal::formatRtReport(loop, rt, rt_message, sizeof rt_message);
  if (rt_message[0] != '\0')
    std::fprintf(stderr, "wbc_board: %s%s", rt_status == wbc::hal::HalStatus::kOk ? "" : "warning: real-time settings refused:\n",
                 rt_message);

  // ---- helper threads (not real-time): the event printer and the control FIFO ---------------
  std::atomic<bool> done{false};
  std::thread printer([&] {
    while (!done.load()) {
      printEvents(firmware);
      timespec ts{0, 20'000'000};
      nanosleep(&ts, nullptr);
    }
  });
  std::thread control;
  if (opt.control_path[0] != '\0') {
    struct stat st{};
    if (::stat(opt.control_path, &st) != 0 && ::mkfifo(opt.control_path, 0600) != 0)
      std::fprintf(stderr, "wbc_board: control: cannot create the FIFO %s: %s\n", opt.control_path, std::strerror(errno));
    else
      control = std::thread(controlThread, opt.control_path, &firmware, &done);
    std::fprintf(stderr, "wbc_board: control: commands on %s (echo balance > %s)\n", opt.control_path, opt.control_path);
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  static BoardTask task(firmware, driver, imu, ft, lockstep ? 0 : BoardTask::kFirstCycle, opt.stall_cycle, opt.stall_ms);
  static wbc::hal::RtLoopStats stats;
  const std::uint64_t sys0 = driver.syscalls() + imu.syscalls() + ft.syscalls() + (lockstep ? lockstep_clock.syscalls() : 0);
  const wbc::hal::HalStatus loop_status = wbc::hal::runLoop(*clock, loop, task, stats, &g_stop);
  const std::uint64_t sys1 = driver.syscalls() + imu.syscalls() + ft.syscalls() + (lockstep ? lockstep_clock.syscalls() : 0);
  if (loop_status == wbc::hal::HalStatus::kDeadlineMissed)
    std::fprintf(stderr, "wbc_board: %s (more than %llu in a row); deactivating the driver (damping)\n",
                 wbc::hal::describe(loop_status), static_cast<unsigned long long>(loop.max_consecutive_overruns));
  const bool failed = driver.state() == wbc::hal::LifecycleState::kError;
  if (driver.state() == wbc::hal::LifecycleState::kActive) driver.deactivate();  // one damping command per bus
  done.store(true);
  if (control.joinable()) control.join();
  printer.join();
  printEvents(firmware);

  // ---- summary ----------------------------------------------------------------------------------
  const auto j = driver.engine().totalJointCounters();
  const auto b = driver.engine().totalBusCounters();
  const auto si = imu.engine().totalCounters();
  const auto sf = ft.engine().totalCounters();
  const char* legacy_mode[] = {"waiting", "holding", "balancing", "damping"};
  std::printf("model_joints=%d\n", tl::kNumJoints);
  std::printf("clock=%s\n", lockstep ? "lockstep" : "monotonic");
  std::printf("cycles=%llu\noverruns=%llu\nskipped_deadlines=%llu\nmax_consecutive_overruns=%llu\n",
              static_cast<unsigned long long>(stats.cycles), static_cast<unsigned long long>(stats.overruns),
              static_cast<unsigned long long>(stats.skipped_deadlines),
              static_cast<unsigned long long>(stats.max_consecutive_overruns));
  std::printf("rt_fifo=%s\nrt_memory_locked=%s\n", rt.fifo_applied ? "yes" : "no", rt.lock_applied ? "yes" : "no");
  std::printf("firmware_mode=%s\nfinal_mode=%s\n", wbc::board::describe(firmware.mode()),
              legacy_mode[static_cast<int>(firmware.mode())]);
  std::printf("hold_entries=%llu\ndamping_entries=%llu\nreenables=%llu\nrefusals=%llu\n",
              static_cast<unsigned long long>(firmware.holdEntries()), static_cast<unsigned long long>(firmware.faults()),
              static_cast<unsigned long long>(firmware.reenables()), static_cast<unsigned long long>(firmware.refusals()));
  std::printf("first_hold_cycle=%lld\nfirst_damping_cycle=%lld\nfirst_fault_source=%d\nworst_detection_cycles=%lld\n",
              static_cast<long long>(firmware.firstHoldCycle()), static_cast<long long>(firmware.firstFaultCycle()),
              static_cast<int>(firmware.firstFaultSource()), static_cast<long long>(firmware.worstDetectionCycles()));
  std::printf("handover_cycle=%lld\nhandover_torque_step_Nm=%.4f\nmax_balance_torque_step_Nm=%.4f\n",
              static_cast<long long>(firmware.handoverCycle()), firmware.handoverTorqueStepNm(), firmware.maxBalanceTorqueStepNm());
  std::printf("controller_safe_mode=%s\ncontroller_flags=0x%X\nbalance_cycles=%llu\n",
              firmware.controller().safeMode() ? "yes" : "no", firmware.controllerStatus().fault_flags,
              static_cast<unsigned long long>(firmware.budget().balance_cycles));
  std::printf("frames_accepted=%llu\ncrc_errors=%llu\nwrong_source=%llu\nmalformed=%llu\nrepeated=%llu\nreordered=%llu\n"
              "lost=%llu\ndelayed=%llu\nheld_cycles=%llu\nstale_events=%llu\nnode_fault_events=%llu\n",
              static_cast<unsigned long long>(j.frames_accepted), static_cast<unsigned long long>(j.crc_errors),
              static_cast<unsigned long long>(j.wrong_source), static_cast<unsigned long long>(j.malformed),
              static_cast<unsigned long long>(j.repeated), static_cast<unsigned long long>(j.reordered),
              static_cast<unsigned long long>(j.lost), static_cast<unsigned long long>(j.delayed),
              static_cast<unsigned long long>(j.held_cycles), static_cast<unsigned long long>(j.stale_events),
              static_cast<unsigned long long>(j.node_fault_events));
  for (int s = 0; s < 2; ++s) {
    const auto& c = s == 0 ? si : sf;
    const char* p = s == 0 ? "imu" : "ft";
    std::printf("%s_frames_accepted=%llu\n%s_crc_errors=%llu\n%s_malformed=%llu\n%s_lost=%llu\n%s_delayed=%llu\n"
                "%s_held_cycles=%llu\n%s_stale_events=%llu\n",
                p, static_cast<unsigned long long>(c.frames_accepted), p, static_cast<unsigned long long>(c.crc_errors), p,
                static_cast<unsigned long long>(c.malformed), p, static_cast<unsigned long long>(c.lost), p,
                static_cast<unsigned long long>(c.delayed), p, static_cast<unsigned long long>(c.held_cycles), p,
                static_cast<unsigned long long>(c.stale_events));
  }
  std::printf("tx_frames=%llu\ntx_failed=%llu\nrx_frames=%llu\nunknown_id=%llu\nsocket_drops=%llu\nbus_off=%llu\n",
              static_cast<unsigned long long>(b.tx_frames), static_cast<unsigned long long>(b.tx_failed),
              static_cast<unsigned long long>(b.rx_frames), static_cast<unsigned long long>(b.unknown_id),
              static_cast<unsigned long long>(b.socket_drops + imu.engine().engineCounters().socket_drops +
                                              ft.engine().engineCounters().socket_drops),
              static_cast<unsigned long long>(b.bus_off));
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
  if (lockstep) {
    const auto& lk = lockstep_clock.counters();
    std::printf("lockstep_ticks=%llu\nlockstep_rejected=%llu\nlockstep_timeouts=%llu\n",
                static_cast<unsigned long long>(lk.ticks), static_cast<unsigned long long>(lk.rejected),
                static_cast<unsigned long long>(lk.timeouts));
  }
  std::printf("events_dropped=%u\n", firmware.events().dropped());
  std::printf("syscalls_per_cycle=%.2f\n", stats.cycles == 0 ? 0.0 : static_cast<double>(sys1 - sys0) / static_cast<double>(stats.cycles));
  const wbc::board::CycleBudget& bud = firmware.budget();
  std::printf("budget_read_mean_us=%.1f\nbudget_control_mean_us=%.1f\nbudget_write_mean_us=%.1f\nbudget_total_mean_us=%.1f\n",
              bud.read.meanUs(), bud.control.meanUs(), bud.write.meanUs(), bud.total.meanUs());
  std::printf("budget_balance_control_mean_us=%.1f\nbudget_balance_control_max_us=%.1f\nbudget_total_max_us=%.1f\n",
              bud.balance_control.meanUs(), static_cast<double>(bud.balance_control.maxNs()) * 1e-3,
              static_cast<double>(bud.total.maxNs()) * 1e-3);
  stats.wakeup_lateness.print(stdout, "wakeup_lateness");
  stats.cycle_work.print(stdout, "cycle_work");
  if (opt.budget) {
    printHistogram("budget_read", bud.read);
    printHistogram("budget_control", bud.control);
    printHistogram("budget_balance_control", bud.balance_control);
    printHistogram("budget_write", bud.write);
    printHistogram("budget_total", bud.total);
  }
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
