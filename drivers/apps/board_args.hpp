#pragma once
// The command line of wbc_board (docs/errors.md lists its messages and exit codes). Parsed
// strictly before anything is opened; every bad option is named with its valid range.
#include <cstdint>
#include <cstring>

#include "app_args.hpp"
#include "board_firmware.hpp"
#include "hold_controller.hpp"
#include "wbc/hal/rt_loop.hpp"

namespace wbc::apps {

inline constexpr int kBoardBuses = 4;  ///< the TORO-like robot's joint buses (toroLikeDriverConfig)

enum class BoardClock : std::uint8_t {
  kMonotonic = 0,  ///< the board's timer (CLOCK_MONOTONIC, absolute deadlines)
  kLockstep = 1,   ///< the simulation bridge's time frames (drivers/lockstep_clock.hpp)
};

struct BoardOptions {
  char ifaces[kBoardBuses][kNameCapacity] = {};
  hal::RtLoopConfig loop{};
  board::HoldConfig hold{};
  BoardClock clock = BoardClock::kMonotonic;
  std::uint64_t lockstep_timeout_ms = 5000;
  board::Mission mission{};
  char control_path[108] = {};  ///< the control FIFO ("" = none)
  bool budget = false;          ///< print the cycle budget histograms
  std::int64_t stall_cycle = -1;  ///< fault injection: the loop cycle whose work is delayed (-1: none)
  std::uint64_t stall_ms = 0;     ///< by this much wall time (a cold first cycle, a preempted one)
  /// The foot F/T sensors sit above the foot and weigh it (ComOffsetConfig::ft_sees_mass_below):
  /// a fact of the robot's build; wbc_sim_bridge --sensors realistic models it.
  bool ft_sees_foot_mass = false;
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
         "  --ft-sees-foot-mass        the foot F/T sensors weigh the foot below them (the CoM estimator removes\n"
         "                             its model weight; wbc_sim_bridge --sensors realistic)\n"
         "  --kp NM_PER_RAD            hold stiffness, 0..10000 N m/rad (default 40)\n"
         "  --kd NMS_PER_RAD           hold damping, 0..50 N m s/rad (default 2)\n"
         "  --auto-reenable-cycles N   re-enable after N healthy cycles in damping, 0..100000000 (0: never)\n"
         "  --max-overruns N           give up after more than N overruns in a row, 0..1000000000 (0: never)\n"
         "  --startup-timeout-cycles N damping if the nodes are not all healthy after N cycles, 1..100000000\n"
         "                             (default 2000)\n"
         "  --clock monotonic|lockstep the loop's clock: the board's timer (default), or the simulation bridge's\n"
         "                             time frames on the joint buses (wbc_sim_bridge --mode lockstep)\n"
         "  --lockstep-timeout-ms MS   lockstep: run a cycle anyway after MS ms without bridge time, 1..600000\n"
         "                             (default 5000; the drivers then report the nodes stale: damping)\n"
         "  --at MS:COMMAND[:ARGS]     a timed command, when the clock reads MS ms (lockstep: the bridge's time;\n"
         "                             timer: since the loop started); repeatable, up to 32. COMMAND is one of\n"
         "                             balance, damp, reenable, stop, approach, com:DX,DY,DZ,T,\n"
         "                             object:DX,DY,DZ,T, loadshare:GAMMA,T, release:OX,OY,OZ,T,\n"
         "                             grasp:M,CX,CY,CZ,IXX,IYY,IZZ,IXY,IXZ,IYZ,T (m, kg, kg m^2, s; W axes)\n"
         "  --control PATH             a control FIFO (created if missing): one command per line, balance, damp,\n"
         "                             reenable, stop, loadshare GAMMA T, feedforward on|off\n"
         "  --budget                   print the cycle budget (read, control, write) histograms at the end\n"
         "  --stall CYCLE:MS           fault injection: loop cycle CYCLE (0 = the first) sleeps MS ms of wall time\n"
         "                             before its work, 0..1000000000 and 1..60000 (a cold or preempted cycle)\n"
         "  --help                     this text\n"
         "exit status: 0 run ended (or --help), 1 driver could not be configured or activated, 2 bad arguments,\n"
         "             3 the driver went to its error state, 4 the loop gave up on missed deadlines\n";
}

/// Parses one --at value "MS:COMMAND[:A,B,...]" into item.
inline bool parseMissionItem(const char* text, board::MissionItem& item, ArgsMessage& msg) {
  const char* colon = std::strchr(text, ':');
  if (colon == nullptr) {
    msg.set("--at '%s': expected MS:COMMAND[:ARGS]", text);
    return false;
  }
  char ms[32] = {};
  const auto ms_len = static_cast<std::size_t>(colon - text);
  if (ms_len == 0 || ms_len >= sizeof ms) {
    msg.set("--at '%s': expected a time in ms before the ':'", text);
    return false;
  }
  std::memcpy(ms, text, ms_len);
  long long t = 0;
  if (!parseInteger("--at", ms, 0, 1'000'000'000'000LL, "ms", t, msg)) return false;
  item = board::MissionItem{};
  item.at_ns = static_cast<std::uint64_t>(t) * 1'000'000u;
  const char* cmd = colon + 1;
  const char* args = std::strchr(cmd, ':');
  char name[16] = {};
  const std::size_t name_len = args != nullptr ? static_cast<std::size_t>(args - cmd) : std::strlen(cmd);
  if (name_len >= sizeof name) {
    msg.set("--at '%s': unknown command", text);
    return false;
  }
  std::memcpy(name, cmd, name_len);
  struct Spec {
    const char* name;
    board::CommandKind kind;
    int values;  // numbers before the duration
    bool duration;
  };
  const Spec specs[] = {{"balance", board::CommandKind::kBalance, 0, false},   {"damp", board::CommandKind::kDamp, 0, false},
                        {"reenable", board::CommandKind::kReenable, 0, false}, {"stop", board::CommandKind::kStop, 0, false},
                        {"approach", board::CommandKind::kApproach, 0, false}, {"com", board::CommandKind::kComMove, 3, true},
                        {"object", board::CommandKind::kObjectMove, 3, true},  {"loadshare", board::CommandKind::kLoadShare, 1, true},
                        {"release", board::CommandKind::kRelease, 3, true},    {"grasp", board::CommandKind::kGrasp, 10, true}};
  const Spec* spec = nullptr;
  for (const Spec& sp : specs)
    if (std::strcmp(sp.name, name) == 0) spec = &sp;
  if (spec == nullptr) {
    msg.set("--at '%s': unknown command '%s' (balance, damp, reenable, stop, approach, com, object, loadshare, release, grasp)",
            text, name);
    return false;
  }
  item.kind = spec->kind;
  const int want = spec->values + (spec->duration ? 1 : 0);
  int got = 0;
  const char* p = args != nullptr ? args + 1 : nullptr;
  while (p != nullptr && *p != '\0') {
    const char* end = std::strchr(p, ',');
    char num[48] = {};
    const std::size_t len = end != nullptr ? static_cast<std::size_t>(end - p) : std::strlen(p);
    if (got >= want || len == 0 || len >= sizeof num) {
      msg.set("--at '%s': %s takes %d number%s", text, name, want, want == 1 ? "" : "s");
      return false;
    }
    std::memcpy(num, p, len);
    double x = 0.0;
    if (!parseNumber("--at", num, -1e6, 1e6, "", x, msg)) return false;
    if (got < spec->values) item.v[static_cast<std::size_t>(got)] = x;
    else item.duration_s = x;
    ++got;
    p = end != nullptr ? end + 1 : nullptr;
  }
  if (got != want) {
    msg.set("--at '%s': %s takes %d number%s, %d given", text, name, want, want == 1 ? "" : "s", got);
    return false;
  }
  if (spec->duration && item.duration_s < 0.0) {
    msg.set("--at '%s': the duration must be >= 0 s", text);
    return false;
  }
  return true;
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
  auto is_flag = [](const char* a) {
    return std::strcmp(a, "--lock-memory") == 0 || std::strcmp(a, "--budget") == 0 || std::strcmp(a, "--ft-sees-foot-mass") == 0;
  };
  auto is_option = [](const char* a) {
    const char* known[] = {"--ifaces", "--cycles", "--period-us", "--fifo", "--cpu", "--kp", "--kd",
                           "--auto-reenable-cycles", "--max-overruns", "--startup-timeout-cycles", "--clock",
                           "--lockstep-timeout-ms", "--at", "--control", "--stall"};
    for (const char* k : known)
      if (std::strcmp(a, k) == 0) return true;
    return false;
  };
  auto on = [&](const char* a, const char* v) {
    long long n = 0;
    double x = 0.0;
    if (std::strcmp(a, "--lock-memory") == 0) {
      opt.loop.lock_memory = true;
    } else if (std::strcmp(a, "--budget") == 0) {
      opt.budget = true;
    } else if (std::strcmp(a, "--ft-sees-foot-mass") == 0) {
      opt.ft_sees_foot_mass = true;
    } else if (std::strcmp(a, "--clock") == 0) {
      if (std::strcmp(v, "monotonic") == 0) opt.clock = BoardClock::kMonotonic;
      else if (std::strcmp(v, "lockstep") == 0) opt.clock = BoardClock::kLockstep;
      else {
        msg.set("--clock '%s': must be monotonic or lockstep", v);
        return false;
      }
    } else if (std::strcmp(a, "--lockstep-timeout-ms") == 0) {
      if (!parseInteger(a, v, 1, 600'000, "ms", n, msg)) return false;
      opt.lockstep_timeout_ms = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--startup-timeout-cycles") == 0) {
      if (!parseInteger(a, v, 1, 100'000'000LL, "cycles", n, msg)) return false;
      opt.hold.startup_timeout_cycles = static_cast<int>(n);
    } else if (std::strcmp(a, "--at") == 0) {
      if (opt.mission.count >= board::Mission::kMaxItems) {
        msg.set("--at '%s': more than %d timed commands", v, board::Mission::kMaxItems);
        return false;
      }
      if (!parseMissionItem(v, opt.mission.items[static_cast<std::size_t>(opt.mission.count)], msg)) return false;
      ++opt.mission.count;
    } else if (std::strcmp(a, "--stall") == 0) {
      const char* colon = std::strchr(v, ':');
      char cycle_text[24] = {};
      if (colon == nullptr || colon == v || static_cast<std::size_t>(colon - v) >= sizeof cycle_text) {
        msg.set("--stall '%s': expected CYCLE:MS", v);
        return false;
      }
      std::memcpy(cycle_text, v, static_cast<std::size_t>(colon - v));
      if (!parseInteger(a, cycle_text, 0, 1'000'000'000LL, "cycle", n, msg)) return false;
      opt.stall_cycle = n;
      if (!parseInteger(a, colon + 1, 1, 60'000, "ms", n, msg)) return false;
      opt.stall_ms = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(a, "--control") == 0) {
      if (v[0] == '\0' || std::strlen(v) >= sizeof opt.control_path) {
        msg.set("--control '%s': a path of 1..%zu characters", v, sizeof opt.control_path - 1);
        return false;
      }
      std::strncpy(opt.control_path, v, sizeof opt.control_path - 1);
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
  // Timed commands in time order (stable: equal times keep their command-line order).
  for (int i = 1; i < opt.mission.count; ++i)
    for (int k = i; k > 0 && opt.mission.items[static_cast<std::size_t>(k - 1)].at_ns > opt.mission.items[static_cast<std::size_t>(k)].at_ns; --k) {
      const board::MissionItem t = opt.mission.items[static_cast<std::size_t>(k)];
      opt.mission.items[static_cast<std::size_t>(k)] = opt.mission.items[static_cast<std::size_t>(k - 1)];
      opt.mission.items[static_cast<std::size_t>(k - 1)] = t;
    }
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
