#pragma once
// The command line of wbc_joint_emulator (docs/errors.md lists its messages and exit codes).
// Parsed strictly; every bad option is named with its valid range.
#include <cstdint>
#include <cstring>

#include "app_args.hpp"

namespace wbc::apps {

inline constexpr int kEmulatorMaxBuses = 8;
inline constexpr int kEmulatorMaxNodes = 8;

struct EmulatorOptions {
  char ifaces[kEmulatorMaxBuses][kNameCapacity] = {};
  int num_buses = 0;
  int nodes[kEmulatorMaxBuses] = {6, 6, 7, 6, 6, 6, 6, 6};  ///< the TORO-like layout, then 6
  double duration_s = 0.0;                                 ///< 0: until SIGINT/SIGTERM
  std::uint64_t period_ns = 1'000'000;
  /// Serve the TORO-like robot's sensor nodes (IMU on bus 3, left/right foot F/T on buses 0/1,
  /// each node 1 of the sensor block), as wbc_board expects them; false: joints only. Default:
  /// true with 4 or more buses, false with fewer.
  bool toro_sensors = true;
};

inline const char* emulatorUsage() {
  return "usage: wbc_joint_emulator [options]\n"
         "  --ifaces A,B,...    1..8 bus interfaces (default $WBC_VCAN_IFACES or wbcvcan0..3); names of 1..15 characters\n"
         "  --nodes N,N,...     joints per bus, each 1..8, at most one entry per interface (default 6,6,7,6, then 6)\n"
         "  --duration-s S      run for S seconds, 0..10000000 (default 0: until SIGINT/SIGTERM)\n"
         "  --period-us US      the joints' control tick, 100..100000 us (default 1000; keep it equal to the board's)\n"
         "  --sensors toro|none the sensor nodes served: toro the TORO-like IMU (bus 3) and foot F/T sensors\n"
         "                      (buses 0 and 1), a robot standing still; none: joints only (default: toro\n"
         "                      with 4 or more interfaces, none with fewer)\n"
         "  --help              this text\n"
         "exit status: 0 ok (or --help), 1 cannot open the interfaces, 2 bad arguments\n";
}

inline ArgsStatus parseEmulatorArgs(int argc, char** argv, EmulatorOptions& opt, ArgsMessage& msg) {
  opt = EmulatorOptions{};
  const int defaults = defaultInterfaces(opt.ifaces, kEmulatorMaxBuses, msg);
  bool ifaces_given = false;
  bool sensors_given = false;
  int node_entries = 0;
  char nodes_text[256] = {};
  auto is_flag = [](const char*) { return false; };
  auto is_option = [](const char* a) {
    return std::strcmp(a, "--ifaces") == 0 || std::strcmp(a, "--nodes") == 0 || std::strcmp(a, "--duration-s") == 0 ||
           std::strcmp(a, "--period-us") == 0 || std::strcmp(a, "--sensors") == 0;
  };
  auto on = [&](const char* a, const char* v) {
    if (std::strcmp(a, "--ifaces") == 0) {
      const int n = splitNames("--ifaces", v, opt.ifaces, kEmulatorMaxBuses, msg);
      if (n < 0) return false;
      opt.num_buses = n;
      ifaces_given = true;
    } else if (std::strcmp(a, "--nodes") == 0) {
      char list[kEmulatorMaxBuses][kNameCapacity] = {};
      const int k = splitNames("--nodes", v, list, kEmulatorMaxBuses, msg);
      if (k < 0) return false;
      for (int b = 0; b < k; ++b) {
        long long n = 0;
        char option[48];
        std::snprintf(option, sizeof option, "--nodes entry %d", b + 1);
        if (!parseInteger(option, list[b], 1, kEmulatorMaxNodes, "joints", n, msg)) return false;
        opt.nodes[b] = static_cast<int>(n);
      }
      node_entries = k;
      std::snprintf(nodes_text, sizeof nodes_text, "%s", v);
    } else if (std::strcmp(a, "--duration-s") == 0) {
      if (!parseNumber(a, v, 0.0, 1e7, "s", opt.duration_s, msg)) return false;
    } else if (std::strcmp(a, "--sensors") == 0) {
      sensors_given = true;
      if (std::strcmp(v, "toro") == 0) {
        opt.toro_sensors = true;
      } else if (std::strcmp(v, "none") == 0) {
        opt.toro_sensors = false;
      } else {
        msg.set("--sensors '%s': must be toro or none", v);
        return false;
      }
    } else if (std::strcmp(a, "--period-us") == 0) {
      long long us = 0;
      if (!parseInteger(a, v, 100, 100'000, "us", us, msg)) return false;
      opt.period_ns = static_cast<std::uint64_t>(us) * 1000u;
    }
    return true;
  };
  const ArgsStatus s = walkArgs(argc, argv, is_flag, is_option, on, msg);
  if (s != ArgsStatus::kOk) return s;
  if (!ifaces_given) {
    if (defaults < 0) return ArgsStatus::kError;
    opt.num_buses = defaults;
  }
  if (!sensors_given) opt.toro_sensors = opt.num_buses >= 4;
  if (opt.toro_sensors && opt.num_buses < 4) {
    msg.set("--sensors toro: needs the 4 TORO-like buses (the IMU is on bus 3), %d interface%s given; use --sensors none",
            opt.num_buses, opt.num_buses == 1 ? "" : "s");
    return ArgsStatus::kError;
  }
  if (node_entries > opt.num_buses) {
    msg.set("--nodes '%s': %d entries for %d interface%s", nodes_text, node_entries, opt.num_buses,
            opt.num_buses == 1 ? "" : "s");
    return ArgsStatus::kError;
  }
  return ArgsStatus::kOk;
}

}  // namespace wbc::apps
