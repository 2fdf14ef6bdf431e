// wbc_joint_emulator: the emulated joints of the TORO-like robot on SocketCAN (vcan or real
// CAN), free-running, answering the joint protocol. Prints its counters as key=value at exit.
//
//   wbc_joint_emulator [--ifaces a,b,c,d] [--nodes 6,6,7,6] [--duration-s S] [--period-us 1000]
//                      [--sensors toro|none] [--help]
//
// With --sensors toro (the default) it also serves the TORO-like IMU and foot F/T nodes
// (sensor_protocol.hpp) as a robot standing still, so that wbc_board's start-up finds every node.
//
// --period-us is the joints' control tick (their watchdog counts ticks); keep it equal to the
// board's loop period. Options and ranges: emulator_args.hpp (and docs/errors.md); every bad
// option is named with its valid range.
//
// Runs until SIGINT/SIGTERM or for S seconds. Exit status: 0 ok or --help, 1 cannot open,
// 2 bad arguments.
#include <net/if.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "emulator_args.hpp"
#include "wbc/drivers/joint_emulator.hpp"
#include "wbc/drivers/sensor_engine.hpp"
#include "wbc/hal/clock.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  static wbc::apps::EmulatorOptions opt;
  wbc::apps::ArgsMessage msg;
  switch (wbc::apps::parseEmulatorArgs(argc, argv, opt, msg)) {
    case wbc::apps::ArgsStatus::kOk: break;
    case wbc::apps::ArgsStatus::kHelp: std::fputs(wbc::apps::emulatorUsage(), stdout); return 0;
    case wbc::apps::ArgsStatus::kError:
      std::fprintf(stderr,
                   "wbc_joint_emulator: %s\nwbc_joint_emulator: run 'wbc_joint_emulator --help' for the options and "
                   "their ranges\n",
                   msg.text);
      return 2;
  }
  const int num = opt.num_buses;
  const double duration_s = opt.duration_s;
  const std::uint64_t period_ns = opt.period_ns;
  wbc::drivers::JointEmulatorConfig cfg;
  cfg.num_buses = num;
  cfg.period_ns = period_ns;
  cfg.max_command_age_ns = period_ns + period_ns / 2;
  for (int b = 0; b < num; ++b) {
    std::memcpy(cfg.interfaces[static_cast<std::size_t>(b)], opt.ifaces[b], 16);
    cfg.nodes_per_bus[static_cast<std::size_t>(b)] = opt.nodes[b];
  }
  if (opt.toro_sensors) {
    cfg.sensor_kind[static_cast<std::size_t>(wbc::drivers::kToroImuBus)] = static_cast<std::uint8_t>(wbc::drivers::sensor::SensorKind::kImu);
    for (int b : wbc::drivers::kToroFtBus)
      cfg.sensor_kind[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(wbc::drivers::sensor::SensorKind::kForceTorque);
  }
  static wbc::drivers::JointEmulator emulator;
  wbc::hal::MonotonicClock clock;
  const wbc::hal::HalStatus s = emulator.open(cfg, clock.nowNs());
  if (s != wbc::hal::HalStatus::kOk) {
    std::fprintf(stderr, "wbc_joint_emulator: cannot open the buses: %s\n", wbc::hal::describe(s));
    for (int b = 0; b < num; ++b)
      if (if_nametoindex(opt.ifaces[b]) == 0) std::fprintf(stderr, "wbc_joint_emulator: no network interface '%s'\n", opt.ifaces[b]);
    return 1;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::thread timer;
  if (duration_s > 0.0) {
    const std::uint64_t end = clock.nowNs() + static_cast<std::uint64_t>(duration_s * 1e9);
    timer = std::thread([end] {
      wbc::hal::MonotonicClock c;
      while (!g_stop.load() && c.nowNs() < end) c.sleepUntilNs(c.nowNs() + 10'000'000u);
      g_stop.store(true);
    });
  }
  std::printf("emulator: %d buses, ready\n", num);
  std::fflush(stdout);
  emulator.run(g_stop);
  if (timer.joinable()) timer.join();
  const auto c = emulator.totalCounters();
  std::uint64_t drops = 0;
  for (int b = 0; b < num; ++b) drops += emulator.transport(b).kernelDrops();
  std::printf("commands_received=%llu\ncommands_accepted=%llu\ncrc_errors=%llu\nmalformed=%llu\nrepeated=%llu\n"
              "reordered=%llu\ntoo_old=%llu\nlost=%llu\nstale=%llu\nstates_sent=%llu\nsend_failed=%llu\nlatch_events=%llu\n"
              "socket_drops=%llu\nqueue_overflows=%llu\nsensor_frames_sent=%llu\n",
              static_cast<unsigned long long>(c.commands_received), static_cast<unsigned long long>(c.commands_accepted),
              static_cast<unsigned long long>(c.crc_errors), static_cast<unsigned long long>(c.malformed),
              static_cast<unsigned long long>(c.repeated), static_cast<unsigned long long>(c.reordered),
              static_cast<unsigned long long>(c.too_old), static_cast<unsigned long long>(c.lost),
              static_cast<unsigned long long>(c.stale), static_cast<unsigned long long>(c.states_sent),
              static_cast<unsigned long long>(c.send_failed), static_cast<unsigned long long>(emulator.totalLatchEvents()),
              static_cast<unsigned long long>(drops), static_cast<unsigned long long>(c.queue_overflows),
              static_cast<unsigned long long>(c.sensor_frames_sent));
  std::fflush(stdout);
  return 0;
}
