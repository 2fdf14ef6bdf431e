// wbc_sim_bridge: the Simbody plant served as the robot's CAN nodes on (v)can, in lockstep
// with the firmware (sim_bridge.hpp; docs/firmware.md, "The bridge"). Run it beside
//   wbc_board --ifaces IFACES --clock lockstep --at MS:balance ... --at END_MS:stop
//
//   wbc_sim_bridge [--ifaces wbcvcan0,wbcvcan1,wbcvcan2,wbcvcan3] [--duration 10] [--gantry 0.5]
//                  [--push AT:DIR:FORCE:DURATION]... [--fault KIND:NODE:FROM[:CYCLES[:PARAM]]]...
//                  [--csv PATH] [--log-every 5] [--noise] [--latency N] [--timeout 10]
//                  [--first-contact 0.2] [--plant-urdf FILE]
//
// Prints key=value lines (the run's ground-truth figures and the nodes' counters) to stdout,
// progress and errors to stderr.
// Exit status: 0 the run reached its duration, 1 a set-up or run failure, 2 bad arguments,
// 3 the firmware fell silent (no complete command set within --timeout) or never answered
// (--startup-timeout), 4 the plant's URDF is
// rejected or is not the firmware's robot (without --plant-differs), 130/143 SIGINT/SIGTERM.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "../drivers/apps/app_args.hpp"
#include "scenario.hpp"
#include "sim_bridge.hpp"

namespace {

using wbc::apps::ArgsMessage;
using wbc::apps::ArgsStatus;

volatile int g_signal = 0;
extern "C" void onSignal(int s) { g_signal = s; }

const char* usageText() {
  return "usage: wbc_sim_bridge [options]\n"
         "  --mode M             lockstep (default: the firmware's cycle released by the bridge's time frames,\n"
         "                       wbc_board --clock lockstep) or realtime (the plant at wall-clock pace, the\n"
         "                       firmware on its own timer; where the machine keeps up)\n"
         "  --ifaces A,B,C,D     the four joint buses (default wbcvcan0..3, or $WBC_VCAN_IFACES)\n"
         "  --duration S         bridge time at which the run ends, 0.01..86400 s (default 10)\n"
         "  --gantry S           the plant is held at its initial state until this bridge time, 0..duration s\n"
         "                       (default 0.5: the firmware starts, holds and hands over meanwhile)\n"
         "  --push AT:DIR:F:D    a push (at --push-at) from bridge time AT s, DIR front|back|left|right, F N\n"
         "                       (0..5000) for D s (0.001..2); repeatable, up to 16\n"
         "  --fault K:NODE:FROM[:CYCLES[:PARAM]]  a wire fault on what NODE sends, from bridge time FROM s for\n"
         "                       CYCLES periods (0 or absent: to the end); K drop|corrupt|delay|duplicate,\n"
         "                       NODE a joint 0..24 or imu|ft_left|ft_right, PARAM the bit (corrupt) or the\n"
         "                       delay in periods; repeatable, up to 16\n"
         "  --scenario NAME      the plant set-up of that wbc_sim scenario: its object, table and initial posture\n"
         "                       (default: the robot alone, standing); the firmware's commands do the rest\n"
         "  --print-grasp        print the firmware's grasp command for the scenario's bar (wbc_board --at\n"
         "                       MS:grasp:...) and exit\n"
         "  --csv PATH           the ground-truth log (written as PATH.part, renamed when complete)\n"
         "  --log-every N        log every N-th plant period, 1..1000000 (default 5)\n"
         "  --noise              wbc_sim's realistic sensor noise\n"
         "  --latency N          sensor latency, 0..50 periods (default 0)\n"
         "  --drives D           ideal | realistic joint drives (default ideal; as wbc_sim, docs/simulator.md)\n"
         "  --sensors P          ideal | realistic (default ideal; realistic adds --noise; its F/T sensors see the\n"
         "                       foot's mass: run wbc_board with --ft-sees-foot-mass)\n"
         "  --model-error M      none | realistic | SEED (default none): the plant's robot perturbed, printed\n"
         "  --whole-body-contact the ground touches every body, not only the soles (a fall ends on the floor)\n"
         "  --push-at B[:H]      the pushes act at link B's origin, or H m high above it (default pelvis)\n"
         "  --timeout S          wall time to wait for a command set once the firmware runs, 0.01..600 s (default 10)\n"
         "  --first-contact S    before the firmware's first command: wall time per period, 0.001..10 s (default 0.2)\n"
         "  --startup-timeout S  wall time to wait for the firmware's first command, 0.01..3600 s (default 120)\n"
         "  --watchdog-period S  the drives' watchdog tick, 0.0001..1 s (default: the plant's 1 ms period; real time\n"
         "                       against a firmware at a longer period: that period)\n"
         "  --plant-urdf FILE    the plant's URDF (default models/toro_like.urdf); it must be the robot compiled\n"
         "                       into the firmware\n"
         "  --plant-differs      the plant deliberately differs from the firmware's model: the differences are\n"
         "                       printed instead of refused\n"
         "  --help\n"
         "exit status: 0 the run reached its duration, 1 a set-up or run failure, 2 bad arguments,\n"
         "             3 the firmware fell silent, 4 the plant's URDF is rejected or is not the firmware's robot,\n"
         "             130/143 stopped by SIGINT/SIGTERM\n";
}

/// Splits "a:b:c" into at most max fields; the count.
int splitFields(const std::string& text, std::string* out, int max) {
  int n = 0;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = text.find(':', start);
    if (n == max) return max + 1;
    out[n++] = text.substr(start, c == std::string::npos ? std::string::npos : c - start);
    if (c == std::string::npos) return n;
    start = c + 1;
  }
}

bool parsePush(const char* v, wbc::sim::BridgePush& p, ArgsMessage& msg) {
  std::string f[4];
  if (splitFields(v, f, 4) != 4) return msg.set("--push '%s': must be AT:DIR:FORCE:DURATION", v), false;
  double x = 0.0;
  if (!wbc::apps::parseNumber("--push AT", f[0].c_str(), 0.0, 86400.0, "s", x, msg)) return false;
  p.start_s = x;
  if (!wbc::sim::parsePushDirection(f[1], p.direction))
    return msg.set("--push '%s': direction '%s' must be front, back, left or right", v, f[1].c_str()), false;
  if (!wbc::apps::parseNumber("--push FORCE", f[2].c_str(), 0.0, 5000.0, "N", x, msg)) return false;
  p.force_N = x;
  if (!wbc::apps::parseNumber("--push DURATION", f[3].c_str(), 1e-3, 2.0, "s", x, msg)) return false;
  p.duration_s = x;
  return true;
}

bool parseFault(const char* v, wbc::sim::BridgeFault& fault, ArgsMessage& msg) {
  std::string f[5];
  const int n = splitFields(v, f, 5);
  if (n < 3 || n > 5) return msg.set("--fault '%s': must be KIND:NODE:FROM[:CYCLES[:PARAM]]", v), false;
  using wbc::drivers::FaultKind;
  if (f[0] == "drop") fault.kind = FaultKind::kDrop;
  else if (f[0] == "corrupt") fault.kind = FaultKind::kCorrupt;
  else if (f[0] == "delay") fault.kind = FaultKind::kDelay;
  else if (f[0] == "duplicate") fault.kind = FaultKind::kDuplicate;
  else return msg.set("--fault '%s': kind '%s' must be drop, corrupt, delay or duplicate", v, f[0].c_str()), false;
  int bus = 0, node = 0;
  if (!wbc::sim::bridgeNodeOf(f[1], bus, node))
    return msg.set("--fault '%s': node '%s' must be a joint 0..24, imu, ft_left or ft_right", v, f[1].c_str()), false;
  fault.node = f[1];
  double x = 0.0;
  long long k = 0;
  if (!wbc::apps::parseNumber("--fault FROM", f[2].c_str(), 0.0, 86400.0, "s", x, msg)) return false;
  fault.from_s = x;
  if (n >= 4 && !wbc::apps::parseInteger("--fault CYCLES", f[3].c_str(), 0, 100'000'000, "periods", k, msg)) return false;
  fault.cycles = n >= 4 ? static_cast<std::uint64_t>(k) : 0;
  if (n == 5 && !wbc::apps::parseInteger("--fault PARAM", f[4].c_str(), 0, 511, "", k, msg)) return false;
  fault.param = n == 5 ? static_cast<int>(k) : (fault.kind == FaultKind::kDelay ? 1 : 0);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  wbc::sim::BridgeConfig cfg;
  bool realtime = false;
  cfg.urdf_path = wbc::sim::defaultUrdfPath();
  ArgsMessage msg;
  char names[4][wbc::apps::kNameCapacity] = {};
  if (wbc::apps::defaultInterfaces(names, 4, msg) != 4) {
    std::fprintf(stderr, "wbc_sim_bridge: %s\n", msg.text[0] ? msg.text : "$WBC_VCAN_IFACES must name 4 interfaces");
    return 2;
  }
  bool plant_differs = false;
  bool print_grasp = false;
  std::string sensors = "ideal", model_error = "none";
  const auto is_flag = [](const char* s) {
    return std::strcmp(s, "--noise") == 0 || std::strcmp(s, "--plant-differs") == 0 || std::strcmp(s, "--print-grasp") == 0 ||
           std::strcmp(s, "--whole-body-contact") == 0;
  };
  const auto is_option = [](const char* s) {
    for (const char* o : {"--ifaces", "--duration", "--gantry", "--push", "--fault", "--csv", "--log-every", "--latency",
                          "--timeout", "--first-contact", "--plant-urdf", "--mode", "--scenario",
                          "--startup-timeout", "--watchdog-period", "--drives", "--sensors", "--model-error", "--push-at"})
      if (std::strcmp(s, o) == 0) return true;
    return false;
  };
  const auto on = [&](const char* o, const char* v) {
    const std::string opt = o;
    double x = 0.0;
    long long n = 0;
    if (opt == "--noise") {
      cfg.noise = true;
    } else if (opt == "--whole-body-contact") {
      cfg.whole_body_contact = true;
    } else if (opt == "--drives") {
      if (!wbc::sim::parseDriveModel(v, cfg.realistic_drives))
        return msg.set("--drives '%s': unknown drive model; one of ideal, realistic", v), false;
    } else if (opt == "--sensors") {
      if (!wbc::sim::parseSensorProfile(v, cfg.sensor_profile))
        return msg.set("--sensors '%s': unknown sensor profile; one of ideal, realistic", v), false;
      if (std::strcmp(v, "realistic") == 0) cfg.noise = true;  // a real sensor has its white noise too (as wbc_sim)
      sensors = v;
    } else if (opt == "--model-error") {
      if (!wbc::sim::parseModelError(v, cfg.model_error))
        return msg.set("--model-error '%s': one of none, realistic, or a seed 0..4294967295", v), false;
      model_error = v;
    } else if (opt == "--push-at") {
      const char* colon = std::strchr(v, ':');
      cfg.push_body = colon != nullptr ? std::string(v, colon) : std::string(v);
      if (cfg.push_body.empty()) return msg.set("--push-at '%s': the body (a link of the URDF) is empty", v), false;
      if (colon != nullptr) {
        if (!wbc::apps::parseNumber("--push-at HEIGHT", colon + 1, 0.0, 3.0, "m", x, msg)) return false;
        cfg.push_height_m = x;
      }
    } else if (opt == "--plant-differs") {
      plant_differs = true;
    } else if (opt == "--print-grasp") {
      print_grasp = true;
    } else if (opt == "--scenario") {
      wbc::sim::ScenarioKind k{};
      if (!wbc::sim::parseScenario(v, k)) return msg.set("--scenario '%s': must be one of stand, sway, push, single, grasp, exp_a, exp_b, exp_c, sweep, combined", v), false;
      cfg.scenario = v;
    } else if (opt == "--mode") {
      if (std::strcmp(v, "lockstep") == 0) realtime = false;
      else if (std::strcmp(v, "realtime") == 0) realtime = true;
      else return msg.set("--mode '%s': must be lockstep or realtime", v), false;
    } else if (opt == "--ifaces") {
      if (wbc::apps::splitNames(o, v, names, 4, msg) != 4) {
        if (msg.text[0] == '\0') msg.set("--ifaces '%s': needs 4 interfaces (one per joint bus)", v);
        return false;
      }
    } else if (opt == "--duration") {
      if (!wbc::apps::parseNumber(o, v, 0.01, 86400.0, "s", x, msg)) return false;
      cfg.duration_s = x;
    } else if (opt == "--gantry") {
      if (!wbc::apps::parseNumber(o, v, 0.0, 86400.0, "s", x, msg)) return false;
      cfg.gantry_s = x;
    } else if (opt == "--push") {
      if (cfg.pushes.size() >= 16) return msg.set("--push: at most 16"), false;
      wbc::sim::BridgePush p;
      if (!parsePush(v, p, msg)) return false;
      cfg.pushes.push_back(p);
    } else if (opt == "--fault") {
      if (cfg.faults.size() >= 16) return msg.set("--fault: at most 16"), false;
      wbc::sim::BridgeFault f;
      if (!parseFault(v, f, msg)) return false;
      cfg.faults.push_back(f);
    } else if (opt == "--csv") {
      if (v[0] == '\0') return msg.set("--csv '': an empty file name"), false;
      cfg.csv_path = v;
    } else if (opt == "--plant-urdf") {
      if (v[0] == '\0') return msg.set("--plant-urdf '': an empty file name"), false;
      cfg.urdf_path = v;
    } else if (opt == "--log-every") {
      if (!wbc::apps::parseInteger(o, v, 1, 1000000, "periods", n, msg)) return false;
      cfg.log_every = static_cast<int>(n);
    } else if (opt == "--latency") {
      if (!wbc::apps::parseInteger(o, v, 0, 50, "periods", n, msg)) return false;
      cfg.latency_cycles = static_cast<int>(n);
    } else if (opt == "--timeout") {
      if (!wbc::apps::parseNumber(o, v, 0.01, 600.0, "s", x, msg)) return false;
      cfg.timeout_s = x;
    } else if (opt == "--startup-timeout") {
      if (!wbc::apps::parseNumber(o, v, 0.01, 3600.0, "s", x, msg)) return false;
      cfg.startup_timeout_s = x;
    } else if (opt == "--watchdog-period") {
      if (!wbc::apps::parseNumber(o, v, 1e-4, 1.0, "s", x, msg)) return false;
      cfg.watchdog_period_s = x;
    } else if (opt == "--first-contact") {
      if (!wbc::apps::parseNumber(o, v, 1e-3, 10.0, "s", x, msg)) return false;
      cfg.first_contact_s = x;
    }
    return true;
  };
  const ArgsStatus st = wbc::apps::walkArgs(argc, argv, is_flag, is_option, on, msg);
  if (st == ArgsStatus::kHelp) {
    std::fputs(usageText(), stdout);
    return 0;
  }
  if (st != ArgsStatus::kOk) {
    std::fprintf(stderr, "wbc_sim_bridge: %s\n(--help lists the options)\n", msg.text);
    return 2;
  }
  if (cfg.gantry_s >= cfg.duration_s) {
    std::fprintf(stderr, "wbc_sim_bridge: --gantry %g s must be shorter than --duration %g s\n", cfg.gantry_s, cfg.duration_s);
    return 2;
  }
  for (const wbc::sim::BridgePush& p : cfg.pushes)
    if (p.start_s < cfg.gantry_s || p.start_s + p.duration_s > cfg.duration_s) {
      std::fprintf(stderr, "wbc_sim_bridge: --push at %g s for %g s must lie between the gantry's release (%g s) and the end (%g s)\n",
                   p.start_s, p.duration_s, cfg.gantry_s, cfg.duration_s);
      return 2;
    }
  for (int b = 0; b < 4; ++b) cfg.interfaces[static_cast<std::size_t>(b)] = names[b];
  // The plant must be the robot compiled into the firmware (as for wbc_sim), unless declared.
  try {
    const std::vector<std::string> d = wbc::sim::compareWithControllerModel(cfg.urdf_path);
    if (!d.empty() && !plant_differs) {
      std::fprintf(stderr,
                   "wbc_sim_bridge: the plant's URDF %s is not the robot compiled into the firmware (generated from %s): %s%s\n"
                   "(--plant-differs runs it anyway, for a model-error study)\n",
                   cfg.urdf_path.c_str(), wbc::sim::controllerModelSource().c_str(), d.front().c_str(),
                   d.size() > 1 ? (" (and " + std::to_string(d.size() - 1) + " more differences)").c_str() : "");
      return 4;
    }
    for (const std::string& line : d) std::fprintf(stderr, "wbc_sim_bridge: model error (--plant-differs): %s\n", line.c_str());
  } catch (const wbc::sim::ModelMismatchError& e) {
    std::fprintf(stderr, "wbc_sim_bridge: %s\n", e.what());
    return 4;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    wbc::sim::SimBridge bridge(cfg, !print_grasp);  // --print-grasp: the plant only, no sockets
    if (print_grasp) {
      const std::string g = bridge.graspCommand(0.5);
      if (g.empty()) {
        std::fprintf(stderr, "wbc_sim_bridge: --print-grasp: the plant has no bar (give --scenario grasp, exp_a, exp_b, exp_c, sweep or combined)\n");
        return 2;
      }
      std::printf("%s\n", g.c_str());
      return 0;
    }
    std::fprintf(stderr, "wbc_sim_bridge: %s on %s,%s,%s,%s: %g s, gantry until %g s, %zu push(es), %zu fault(s)\n",
                 realtime ? "real time" : "lockstep", names[0], names[1], names[2], names[3], cfg.duration_s, cfg.gantry_s,
                 cfg.pushes.size(), cfg.faults.size());
    char where[64] = " origin";
    if (std::isfinite(cfg.push_height_m)) std::snprintf(where, sizeof where, ", %g m above the ground", cfg.push_height_m);
    std::fprintf(stderr, "wbc_sim_bridge: plant: drives %s, sensors %s%s, latency %d, model error %s, contact %s, pushes at the %s%s\n",
                 cfg.realistic_drives ? "realistic" : "ideal", sensors.c_str(), cfg.noise ? " with noise" : "", cfg.latency_cycles,
                 model_error.c_str(), cfg.whole_body_contact ? "the whole body" : "the soles only", cfg.push_body.c_str(), where);
    if (cfg.model_error.enabled)  // a declared, deliberate difference: printed in full (as wbc_sim does)
      std::fprintf(stderr, "wbc_sim_bridge: the plant's robot DELIBERATELY DIFFERS from the firmware's model (--model-error %s):\n%s",
                   model_error.c_str(), wbc::sim::describeModelError(wbc::sim::modelErrorOf(cfg.urdf_path, cfg.model_error)).c_str());
    if (cfg.sensor_profile.ft_sees_foot_mass)
      std::fprintf(stderr, "wbc_sim_bridge: the F/T sensors see the foot's mass below them: run wbc_board with --ft-sees-foot-mass\n");
    const wbc::sim::BridgeResult r = realtime ? bridge.runRealtime(&g_signal, stderr) : bridge.runLockstep(&g_signal, stderr);
    const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    std::printf("mode=%s\ncycles=%llu\nplant_cycles=%llu\nfirst_contact_cycle=%lld\n", realtime ? "realtime" : "lockstep", u(r.cycles),
                u(r.plant_cycles), static_cast<long long>(r.first_contact_cycle));
    std::printf("startup_catchup_frames=%llu\n", u(r.startup_catchup_frames));
    std::printf("extra_command_frames=%llu\nfirmware_silent=%d\nfirst_all_damping_cycle=%lld\nfell=%d\n", u(r.extra_command_frames),
                r.firmware_silent ? 1 : 0, static_cast<long long>(r.first_all_damping_cycle), r.fell ? 1 : 0);
    std::printf("sole_slip_max_m=%.6g\nsole_tilt_max_rad=%.6g\nbase_height_min_m=%.6g\nwall_time_s=%.3f\n", r.sole_slip_max_m,
                r.sole_tilt_max_rad, r.base_height_min_m, r.wall_time_s);
    std::printf("non_sole_contact_cycles=%llu\n", u(r.non_sole_contact_cycles));
    std::printf("commands_received=%llu\ncommands_accepted=%llu\ncrc_errors=%llu\nmalformed=%llu\nrepeated=%llu\nreordered=%llu\n",
                u(r.bus.commands_received), u(r.bus.commands_accepted), u(r.bus.crc_errors), u(r.bus.malformed), u(r.bus.repeated),
                u(r.bus.reordered));
    std::printf("lost=%llu\nstale=%llu\nstates_sent=%llu\nsensor_frames_sent=%llu\nsend_failed=%llu\nqueue_overflows=%llu\n", u(r.bus.lost),
                u(r.bus.stale), u(r.bus.states_sent), u(r.bus.sensor_frames_sent), u(r.bus.send_failed), u(r.bus.queue_overflows));
    std::printf("latch_events=%llu\n", u(r.latch_events));
    if (r.has_bar) std::printf("bar_grasped_at_end=%d\n", r.bar_grasped_at_end ? 1 : 0);
    if (realtime)
      std::printf("realtime_overruns=%llu\nrealtime_skipped_periods=%llu\nreal_time_factor=%.3f\n", u(r.realtime_overruns),
                  u(r.realtime_skipped_periods), r.wall_time_s > 0.0 ? static_cast<double>(r.cycles) * 1e-3 / r.wall_time_s : 0.0);
    if (r.interrupted) return g_signal == SIGTERM ? 143 : 130;
    if (r.firmware_silent) {
      if (r.first_contact_cycle < 0)
        std::fprintf(stderr, "wbc_sim_bridge: the firmware never answered: no command set within %g s (is wbc_board running on %s,...?)\n",
                     cfg.startup_timeout_s, names[0]);
      else
        std::fprintf(stderr, "wbc_sim_bridge: the firmware fell silent at cycle %llu: no complete command set within %g s\n", u(r.cycles),
                     cfg.timeout_s);
      return 3;
    }
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "wbc_sim_bridge: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wbc_sim_bridge: %s\n", e.what());
    return 1;
  }
}
