#pragma once
// The command line of wbc_board (docs/errors.md lists its messages and exit codes). Parsed
// strictly before anything is opened; every bad option is named with its valid range.
#include <cstdint>
#include <cstring>

#include "app_args.hpp"
#include "hold_controller.hpp"
#include "wbc/hal/rt_loop.hpp"

namespace wbc::apps {

inline constexpr int kBoardBuses = 4;  ///< the TORO-like robot's joint buses (toroLikeDriverConfig)

struct BoardOptions {
  char ifaces[kBoardBuses][kNameCapacity] = {};
  hal::RtLoopConfig loop{};
  board::HoldConfig hold{};
};

inline const char* boardUsage() {
  return "usage: wbc_board [options]\n"
         "  --ifaces A,B,C,D           the 4 joint-bus interfaces, bus 0..3 (default $WBC_VCAN_IFACES or\n"
         "                             wbcvcan0..3); names of 1..15 characters\n"
         "  --cycles N                 stop after N cycles, 0..1000000000000 (default 0: until SIGINT/SIGTERM)\n"
         "  --period-us US             loop period, 100..100000 us (default 1000)\n"
         "  --fifo PRIO                SCHED_FIFO priority 1..99 (0, the default: leave the scheduler alone)\n"
         "  --cpu N                    pin the loop to CPU 0..1023 (default: no pinning)\n"
         "  --lock-memory              mlockall the process\n"
         "  --kp NM_PER_RAD            hold stiffness, 0..10000 N m/rad (default 40)\n"
         "  --kd NMS_PER_RAD           hold damping, 0..50 N m s/rad (default 2)\n"
         "  --auto-reenable-cycles N   re-enable after N healthy cycles in damping, 0..100000000 (0: never)\n"
         "  --max-overruns N           give up after more than N overruns in a row, 0..1000000000 (0: never)\n"
         "  --help                     this text\n"
         "exit status: 0 run ended (or --help), 1 driver could not be configured or activated, 2 bad arguments,\n"
         "             3 the driver went to its error state, 4 the loop gave up on missed deadlines\n";
}

/// Fills opt from argv (defaults first, $WBC_VCAN_IFACES included). kError with msg naming the
/// bad option; nothing is opened.
inline ArgsStatus parseBoardArgs(int argc, char** argv, BoardOptions& opt, ArgsMessage& msg) {
  opt = BoardOptions{};
  opt.loop.max_cycles = 0;
  char default_names[kBoardBuses + 1][kNameCapacity] = {};
  const int defaults = defaultInterfaces(default_names, kBoardBuses + 1, msg);
  if (defaults == kBoardBuses) std::memcpy(opt.ifaces, default_names, sizeof opt.ifaces);
  bool ifaces_given = false;
  auto is_flag = [](const char* a) { return std::strcmp(a, "--lock-memory") == 0; };
  auto is_option = [](const char* a) {
    const char* known[] = {"--ifaces", "--cycles", "--period-us", "--fifo", "--cpu", "--kp", "--kd",
                           "--auto-reenable-cycles", "--max-overruns"};
    for (const char* k : known)
      if (std::strcmp(a, k) == 0) return true;
    return false;
  };
  auto on = [&](const char* a, const char* v) {
    long long n = 0;
    double x = 0.0;
    if (std::strcmp(a, "--lock-memory") == 0) {
      opt.loop.lock_memory = true;
    } else if (std::strcmp(a, "--ifaces") == 0) {
      char names[kBoardBuses + 1][kNameCapacity] = {};
      const int count = splitNames("--ifaces", v, names, kBoardBuses + 1, msg);
      if (count < 0) return false;
      if (count != kBoardBuses) {
        msg.set("--ifaces '%s': %d interface%s given; the robot has exactly %d joint buses, one interface each", v,
                count, count == 1 ? "" : "s", kBoardBuses);
        return false;
      }
      std::memcpy(opt.ifaces, names, sizeof opt.ifaces);
      ifaces_given = true;
    } else if (std::strcmp(a, "--cycles") == 0) {
      if (!parseInteger(a, v, 0, 1'000'000'000'000LL, "cycles", n, msg)) return false;
      opt.loop.max_cycles = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--period-us") == 0) {
      if (!parseInteger(a, v, 100, 100'000, "us", n, msg)) return false;
      opt.loop.period_ns = static_cast<std::uint64_t>(n) * 1000u;
    } else if (std::strcmp(a, "--fifo") == 0) {
      if (!parseInteger(a, v, 0, 99, "", n, msg)) return false;
      opt.loop.fifo_priority = static_cast<int>(n);
    } else if (std::strcmp(a, "--cpu") == 0) {
      if (!parseInteger(a, v, 0, 1023, "", n, msg)) return false;
      opt.loop.cpu = static_cast<int>(n);
    } else if (std::strcmp(a, "--max-overruns") == 0) {
      if (!parseInteger(a, v, 0, 1'000'000'000LL, "cycles", n, msg)) return false;
      opt.loop.max_consecutive_overruns = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--kp") == 0) {
      if (!parseNumber(a, v, 0.0, 10000.0, "N m/rad", x, msg)) return false;
      opt.hold.stiffness_Nm_per_rad = x;
    } else if (std::strcmp(a, "--kd") == 0) {
      if (!parseNumber(a, v, 0.0, 50.0, "N m s/rad", x, msg)) return false;
      opt.hold.damping_Nm_s_per_rad = x;
    } else if (std::strcmp(a, "--auto-reenable-cycles") == 0) {
      if (!parseInteger(a, v, 0, 100'000'000LL, "cycles", n, msg)) return false;
      opt.hold.auto_reenable_cycles = static_cast<int>(n);
    }
    return true;
  };
  const ArgsStatus s = walkArgs(argc, argv, is_flag, is_option, on, msg);
  if (s != ArgsStatus::kOk) return s;
  if (!ifaces_given) {
    if (defaults < 0) return ArgsStatus::kError;  // msg names WBC_VCAN_IFACES
    if (defaults != kBoardBuses) {
      msg.set("WBC_VCAN_IFACES: %d interface%s; the robot has exactly %d joint buses (or give --ifaces A,B,C,D)",
              defaults, defaults == 1 ? "" : "s", kBoardBuses);
      return ArgsStatus::kError;
    }
  }
  return ArgsStatus::kOk;
}

}  // namespace wbc::apps
