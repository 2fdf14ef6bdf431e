// wbc_sim: the simulated experiments. Runs the core balancing controller closed-loop on the
// Simbody TORO-like robot through the HAL, scenario by scenario, with progress, a summary
// table, CSV logs and PNG plots. No argument is required: `wbc_sim` runs every scenario with
// the built-in robot and defaults.
//
// Everything is checked before anything is created (docs/errors.md lists the exit codes and
// messages): the options (strictly: integers are decimal integers, numbers finite decimals,
// ranges stated), that every run contains its scenario's planned events, that the plant's URDF
// is the robot compiled into the controller, and the output folder. Then the banner, the runs,
// the summary (stdout and summary.txt), the plots. SIGINT/SIGTERM end the run at a cycle
// boundary, keep the complete rows, write the summary and exit 130/143.
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../drivers/apps/app_args.hpp"  // the strict parsers of wbc_board / wbc_joint_emulator (header only)
#include "live_view.hpp"
#include "replay_writer.hpp"
#include "scenario.hpp"

#ifndef WBC_SOURCE_DIR
#error "WBC_SOURCE_DIR must name the source tree (for the plot script)"
#endif

namespace {

namespace fs = std::filesystem;
using wbc::apps::ArgsMessage;
using wbc::apps::ArgsStatus;
using wbc::sim::PushDirection;
using wbc::sim::ScenarioKind;
using wbc::sim::ScenarioOptions;
using wbc::sim::ScenarioResult;

// Exit codes (docs/errors.md).
constexpr int kExitOk = 0, kExitError = 1, kExitUsage = 2, kExitScenarioFailed = 3, kExitModel = 4;

constexpr const char* kDefaultOutBase = "wbc_sim_out";

const char* usageText() {
  return "usage: wbc_sim [options]\n"
         "  --scenario NAME     stand | sway | push | single |\n"
         "                      grasp | exp_a | exp_b | exp_c | sweep | combined | all   (default: all)\n"
         "  --duration S        scenario duration, 0.001..86400 s (default: per scenario); it must contain\n"
         "                      the scenario's planned events (e.g. push: the push, 2 s + --push-duration)\n"
         "  --no-feedforward    run with the feedforward off (default: on; sway and exp_a run both)\n"
         "  --push-direction D  front | back | left | right | all     (default: all)\n"
         "  --push-force N      push force, 0..5000 N (default 75; 0.2 s => 15 N s)\n"
         "  --push-at BODY[:H]  the pushed link (default pelvis: its origin), e.g. torso; with H, the point\n"
         "                      above the link's origin at world height H m (0..3) standing, e.g. torso:1.3\n"
         "  --push-duration S   push duration, 0.001..2 s (default 0.2)\n"
         "  --push-start S      push start, 0.5..3600 s (default 2)\n"
         "  --push2 DIR:START   a second push (same force and duration) from DIR at START s, after the first\n"
         "  --no-search         push: skip the search for the largest survived impulse\n"
         "  --ideal             the ideal plant: ideal drives and sensors, no model error, contact on the\n"
         "                      soles only, latency 0 (default: the realistic plant, docs/simulator.md); the\n"
         "                      options below still apply on top of it\n"
         "  --noise             realistic sensor noise (on with --sensors realistic)\n"
         "  --whole-body-contact  every link's boxes touch the ground, not only the soles (default: on;\n"
         "                      with --ideal: soles only)\n"
         "  --no-com-offset     the controller's CoM model-error estimator off (default on; docs/controller.md)\n"
         "  --no-contact-state  the controller's tipping/sliding foot detection off (default on; docs/controller.md)\n"
         "  --tipping-margin M  a tipping foot's CoP is kept M m further inside, 0..0.1 (default 0: no QP reaction)\n"
         "  --cop-rate-weight S rate penalty on the soles' lateral CoP while both CoPs sit at a fore-aft\n"
         "                      limit, 0..100 per (N m)^2 (docs/controller.md, \"CoP chatter\")\n"
         "  --latency N         sensor latency, 0..50 control cycles (default 1; --ideal: 0)\n"
         "  --sensors P         ideal | realistic (default realistic; --ideal: ideal): realistic adds IMU biases, bias random\n"
         "                      walks and yaw drift, F/T offsets and the foot's mass, 19-bit encoders with a\n"
         "                      finite-difference velocity, and the --noise white noise (docs/simulator.md)\n"
         "  --model-error M     none | realistic | SEED (default realistic; --ideal: none): the plant's robot is the URDF with\n"
         "                      every link's mass +-10 %, CoM moved <= 2 cm, inertias +-20 %, seeded\n"
         "                      (realistic = seed 1); the controller keeps the nominal model\n"
         "  --drives D          ideal | realistic joint drives (default realistic; --ideal: ideal; realistic: torque loop,\n"
         "                      friction, rotor inertia, one cycle of command delay, end stops)\n"
         "  --out DIR           output folder for the CSV logs, summary.txt and PNG plots; it must be new\n"
         "                      or empty unless --force (default: a fresh wbc_sim_out/run-DATE-TIME,\n"
         "                      wbc_sim_out/latest points to it)\n"
         "  --force             write into a non-empty --out folder (files of the same name are replaced)\n"
         "  --log-every N       log every N-th control cycle, 1..1000000 (default 5)\n"
         "  --no-plots          do not draw PNG plots\n"
         "  --visualize         show the runs live in Simbody's visualizer (needs an X display); every run\n"
         "                      also writes replay.html, its 3D replay, into the output folder\n"
         "  --quick             shorter runs (stand 10 s, no impulse search)\n"
         "  --plant-urdf FILE   the URDF the plant simulates (default: models/toro_like.urdf, the file the\n"
         "                      controller's compiled-in model was generated from); it must be the same robot\n"
         "  --plant-differs     the plant deliberately differs from the controller's model (a model-error\n"
         "                      study): the differences are printed instead of refused\n"
         "  --help\n"
         "exit status: 0 every scenario passed (or --help), 1 a run or its output failed, 2 bad arguments,\n"
         "             3 a scenario failed (fell, lost the grasp), 4 the plant's URDF is rejected or is not\n"
         "             the controller's robot, 130/143 stopped by SIGINT/SIGTERM\n";
}

[[noreturn]] void usageError(const std::string& message) {
  std::fprintf(stderr, "wbc_sim: %s\nwbc_sim: run 'wbc_sim --help' for the options and their ranges\n", message.c_str());
  std::exit(kExitUsage);
}

void appendf(std::string& s, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& s, const char* format, ...) {
  char line[1024];
  va_list ap;
  va_start(ap, format);
  std::vsnprintf(line, sizeof line, format, ap);
  va_end(ap);
  s += line;
}

// ---- the command line -------------------------------------------------------------------------

struct Args {
  std::string scenario = "all", push_dir = "all", out_dir, plant_urdf, sensors = "ideal", model_error = "none";
  ScenarioOptions base;
  bool feedforward = true, plots = true, search = true, quick = false, force = false, plant_differs = false, visualize = false;
  bool com_offset = true;  ///< the controller's CoM model-error estimator (--no-com-offset: off)
  bool contact_state = true;  ///< tipping / sliding feet detection (--no-contact-state: off)
  double tipping_margin_m = -1.0;  ///< --tipping-margin M (negative: the default)
  double cop_rate_weight = -1.0;   ///< --cop-rate-weight S (negative: the default)
  double duration = 0.0;
  bool duration_given = false, push_duration_given = false;
  /// --ideal: the ideal plant; otherwise the realistic one for every plant option not given.
  bool ideal = false, drives_given = false, sensors_given = false, model_error_given = false, latency_given = false;
};

/// The default plant (issue 9): as hard as the real robot. Every plant option the command line
/// did not give takes its realistic value; --ideal keeps the ideal ones.
void realisticPlantDefaults(Args& a) {
  if (!a.drives_given) a.base.realistic_drives = true;
  if (!a.sensors_given) (void)wbc::sim::parseSensorProfile("realistic", a.base.sensor_profile), a.sensors = "realistic";
  if (!a.model_error_given) (void)wbc::sim::parseModelError("realistic", a.base.model_error), a.model_error = "realistic";
  if (!a.latency_given) a.base.sensor_latency_cycles = 1;
  a.base.whole_body_contact = true;
}

Args parseArgs(int argc, char** argv) {
  Args a;
  ArgsMessage msg;
  const auto is_flag = [](const char* s) {
    for (const char* f : {"--no-feedforward", "--no-search", "--noise", "--no-plots", "--quick", "--force", "--plant-differs", "--visualize",
                          "--whole-body-contact", "--no-com-offset", "--no-contact-state", "--ideal"})
      if (std::strcmp(s, f) == 0) return true;
    return false;
  };
  const auto is_option = [](const char* s) {
    for (const char* o : {"--scenario", "--duration", "--push-direction", "--push-force", "--push-duration", "--push-start",
                          "--push2", "--push-at", "--latency", "--drives", "--out", "--log-every", "--plant-urdf",
                          "--sensors", "--model-error", "--tipping-margin", "--cop-rate-weight"})
      if (std::strcmp(s, o) == 0) return true;
    return false;
  };
  const auto on = [&](const char* o, const char* v) {
    const std::string opt = o;
    long long n = 0;
    double x = 0.0;
    if (opt == "--no-feedforward") a.feedforward = false;
    else if (opt == "--no-search") a.search = false;
    else if (opt == "--noise") a.base.sensor_noise = true;
    else if (opt == "--whole-body-contact") a.base.whole_body_contact = true;
    else if (opt == "--ideal") a.ideal = true;
    else if (opt == "--no-com-offset") a.com_offset = false;
    else if (opt == "--no-contact-state") a.contact_state = false;
    else if (opt == "--no-plots") a.plots = false;
    else if (opt == "--quick") a.quick = true, a.search = false;
    else if (opt == "--force") a.force = true;
    else if (opt == "--plant-differs") a.plant_differs = true;
    else if (opt == "--visualize") a.visualize = true;
    else if (opt == "--scenario") a.scenario = v;
    else if (opt == "--push-direction") a.push_dir = v;
    else if (opt == "--drives") {
      if (!wbc::sim::parseDriveModel(v, a.base.realistic_drives))
        return msg.set("--drives '%s': unknown drive model; one of ideal, realistic", v), false;
      a.drives_given = true;
    }
    else if (opt == "--out") {
      if (v[0] == '\0') return msg.set("--out '': an empty folder name"), false;
      a.out_dir = v;
    } else if (opt == "--plant-urdf") {
      if (v[0] == '\0') return msg.set("--plant-urdf '': an empty file name"), false;
      a.plant_urdf = v;
    } else if (opt == "--sensors") {
      if (!wbc::sim::parseSensorProfile(v, a.base.sensor_profile))
        return msg.set("--sensors '%s': unknown sensor profile; one of ideal, realistic", v), false;
      a.sensors = v;
      a.sensors_given = true;
    } else if (opt == "--model-error") {
      if (!wbc::sim::parseModelError(v, a.base.model_error))
        return msg.set("--model-error '%s': one of none, realistic, or a seed 0..4294967295", v), false;
      a.model_error = v;
      a.model_error_given = true;
    } else if (opt == "--duration") {
      if (!wbc::apps::parseNumber(o, v, 1e-3, wbc::sim::kMaxDurationS, "s", x, msg)) return false;
      a.duration = x, a.duration_given = true;
    } else if (opt == "--push-force") {
      if (!wbc::apps::parseNumber(o, v, 0.0, 5000.0, "N", x, msg)) return false;
      a.base.push_force_N = x;
    } else if (opt == "--push-duration") {
      if (!wbc::apps::parseNumber(o, v, 1e-3, 2.0, "s", x, msg)) return false;
      a.base.push_duration_s = x, a.push_duration_given = true;
    } else if (opt == "--push-start") {
      if (!wbc::apps::parseNumber(o, v, 0.5, 3600.0, "s", x, msg)) return false;
      a.base.push_start_s = x;
    } else if (opt == "--push2") {
      const char* colon = std::strchr(v, ':');
      if (colon == nullptr || !wbc::sim::parsePushDirection(std::string(v, colon), a.base.push2_direction))
        return msg.set("--push2 '%s': must be DIR:START, DIR front|back|left|right", v), false;
      if (!wbc::apps::parseNumber(o, colon + 1, 0.5, 3600.0, "s", x, msg)) return false;
      a.base.push2_start_s = x;
    } else if (opt == "--push-at") {
      const char* colon = std::strchr(v, ':');
      a.base.push_body = colon == nullptr ? std::string(v) : std::string(v, colon);
      if (a.base.push_body.empty()) return msg.set("--push-at '%s': must be BODY[:HEIGHT_M], BODY a link of the URDF", v), false;
      if (colon != nullptr) {
        if (!wbc::apps::parseNumber(o, colon + 1, 0.0, 3.0, "m", x, msg)) return false;
        a.base.push_height_m = x;
      }
    } else if (opt == "--latency") {
      if (!wbc::apps::parseInteger(o, v, 0, 50, "control cycles", n, msg)) return false;
      a.base.sensor_latency_cycles = static_cast<int>(n);
      a.latency_given = true;
    } else if (opt == "--tipping-margin") {
      if (!wbc::apps::parseNumber(o, v, 0.0, 0.1, "m", x, msg)) return false;
      a.tipping_margin_m = x;
    } else if (opt == "--cop-rate-weight") {
      if (!wbc::apps::parseNumber(o, v, 0.0, 100.0, "1/(N m)^2", x, msg)) return false;
      a.cop_rate_weight = x;
    } else if (opt == "--log-every") {
      if (!wbc::apps::parseInteger(o, v, 1, 1000000, "control cycles", n, msg)) return false;
      a.base.log_every = static_cast<int>(n);
    }
    return true;
  };
  const ArgsStatus st = wbc::apps::walkArgs(argc, argv, is_flag, is_option, on, msg);
  if (st == ArgsStatus::kHelp) {
    std::fputs(usageText(), stdout);
    std::exit(std::fflush(stdout) == 0 && !std::ferror(stdout) ? kExitOk : kExitError);
  }
  if (st == ArgsStatus::kError) usageError(msg.text);
  ScenarioKind k{};
  if (a.scenario != "all" && !wbc::sim::parseScenario(a.scenario, k))
    usageError("--scenario '" + a.scenario +
               "': unknown scenario; one of stand, sway, push, single, grasp, exp_a, exp_b, exp_c, sweep, combined, all");
  PushDirection d{};
  if (a.push_dir != "all" && !wbc::sim::parsePushDirection(a.push_dir, d))
    usageError("--push-direction '" + a.push_dir + "': unknown direction; one of front, back, left, right, all");
  if (!a.ideal) realisticPlantDefaults(a);
  if (a.sensors == "realistic") a.base.sensor_noise = true;  // a real sensor has its white noise too
  if (!a.com_offset || !a.contact_state || a.tipping_margin_m >= 0.0 || a.cop_rate_weight >= 0.0) {
    const bool com_offset = a.com_offset, contact_state = a.contact_state;
    const double margin = a.tipping_margin_m, cop_rate = a.cop_rate_weight;
    a.base.tune_controller = [=](wbc::toro_like::BalanceConfig& c) {
      c.com_offset.enabled = com_offset;
      c.contact_state.enabled = contact_state;
      if (margin >= 0.0) c.contact_state.tipping_cop_margin_m = margin;
      if (cop_rate >= 0.0) c.distribution.saturated_moment_rate_weight_sole[0] = cop_rate;
    };
  }
  if (a.force && a.out_dir.empty()) usageError("--force needs --out (without --out every run gets a fresh folder)");
  if (a.visualize) {
    const std::string why = wbc::sim::liveViewUnavailable();
    if (!why.empty()) usageError("--visualize: " + why);
  }
  return a;
}

// ---- the runs -----------------------------------------------------------------------------------

struct Run {
  std::string name;
  ScenarioOptions o;
  std::string note;
  bool object_row = false;  ///< the dual-arm table
  bool search = false;      ///< push: the largest-survived-impulse search after it
};

std::vector<Run> planRuns(const Args& a) {
  ScenarioKind only{};
  const bool all = a.scenario == "all";
  if (!all) wbc::sim::parseScenario(a.scenario, only);
  const auto wants = [&](ScenarioKind k) { return all || only == k; };
  std::vector<PushDirection> dirs;
  if (a.push_dir == "all") {
    dirs = {PushDirection::kFront, PushDirection::kBack, PushDirection::kLeft, PushDirection::kRight};
  } else {
    PushDirection d{};
    wbc::sim::parsePushDirection(a.push_dir, d);
    dirs = {d};
  }
  ScenarioOptions base = a.base;
  base.duration_s = a.duration;
  base.feedforward = a.feedforward;
  std::vector<Run> runs;
  const auto add = [&](ScenarioKind k, const std::string& name, bool ff, const std::string& note, bool object_row) {
    Run r;
    r.name = name;
    r.o = base;
    r.o.kind = k;
    r.o.feedforward = ff;
    r.note = note;
    r.object_row = object_row;
    runs.push_back(r);
    return &runs.back();
  };
  if (wants(ScenarioKind::kStand)) {
    Run* r = add(ScenarioKind::kStand, "stand", a.feedforward, "", false);
    if (a.quick && !a.duration_given) r->o.duration_s = 10.0;
  }
  if (wants(ScenarioKind::kSway)) {
    if (all || a.feedforward) add(ScenarioKind::kSway, "sway_ff_on", true, "feedforward on", false);  // the comparison needs both
    add(ScenarioKind::kSway, "sway_ff_off", false, "feedforward off", false);
  }
  if (wants(ScenarioKind::kPush))
    for (PushDirection d : dirs) {
      Run* r = add(ScenarioKind::kPush, std::string("push_") + wbc::sim::pushDirectionName(d), a.feedforward, "", false);
      r->o.push_direction = d;
      r->search = a.search;
    }
  if (wants(ScenarioKind::kSingleSupport)) add(ScenarioKind::kSingleSupport, "single", a.feedforward, "lift the right foot 5 cm", false);
  if (wants(ScenarioKind::kGrasp)) add(ScenarioKind::kGrasp, "grasp", a.feedforward, "box 3 kg squeezed, lifted 10 cm, held 5 s, put down", true);
  if (wants(ScenarioKind::kExpA)) {
    if (all || a.feedforward) add(ScenarioKind::kExpA, "exp_a_ff_on", true, "object 25 cm up in 0.5 s, feedforward on", true);
    add(ScenarioKind::kExpA, "exp_a_ff_off", false, "same, feedforward off", true);
  }
  if (wants(ScenarioKind::kExpB)) add(ScenarioKind::kExpB, "exp_b", a.feedforward, "4 kg, gamma 0.5 / 0.25 / 0.5 / 0.75 (steps)", true);
  if (wants(ScenarioKind::kExpC)) add(ScenarioKind::kExpC, "exp_c", a.feedforward, "45 N pushes; H_D on the CoM, on the world from 15.5 s", true);
  if (wants(ScenarioKind::kSweep)) add(ScenarioKind::kSweep, "sweep", a.feedforward, "H_O at the end of a 1 m bar, on a +-0.15 rad arc", true);
  if (wants(ScenarioKind::kCombined)) add(ScenarioKind::kCombined, "combined", a.feedforward, "CoM sway +-3 cm and object +-6 cm at 0.4 Hz", true);
  return runs;
}

/// Every run contains its scenario's planned events (in the command line's words), and passes
/// the runner's own checks.
void checkRuns(const Args& a, const std::vector<Run>& runs) {
  for (const Run& r : runs) {
    wbc::sim::PlannedEvent e;
    const double need = wbc::sim::minimumDuration(r.o, &e);
    const double duration = wbc::sim::scenarioDuration(r.o);
    if (static_cast<double>(std::llround(duration / 1e-3)) * 1e-3 < need - 1e-9) {
      char when[96], m[768];
      if (e.until_s > e.at_s) std::snprintf(when, sizeof when, "from %.10g s to %.10g s", e.at_s, e.until_s);
      else std::snprintf(when, sizeof when, "at %.10g s", e.at_s);
      const bool push = e.option == "push_duration_s";
      if (a.duration_given)
        std::snprintf(m, sizeof m, "--duration %.10g: too short for %s: its planned event '%s' (%s) would not happen; give --duration %.10g or more%s",
                      duration, r.name.c_str(), e.what.c_str(), when, need, push ? " (or a shorter --push-duration)" : "");
      else  // only an option can move an event past a scenario's default duration
        std::snprintf(m, sizeof m, "%s: %s's planned event '%s' (%s) does not fit in its default %.10g s; give --duration %.10g or more",
                      push ? "--push-duration" : "options", r.name.c_str(), e.what.c_str(), when, duration, need);
      usageError(m);
    }
    try {
      wbc::sim::checkOptions(r.o);
    } catch (const std::invalid_argument& ex) {
      usageError(ex.what());
    }
  }
}

// ---- signals --------------------------------------------------------------------------------------

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void onStopSignal(int sig) { g_stop_signal = sig; }

/// SIGINT and SIGTERM set g_stop_signal; the runner stops at the next cycle boundary. A second
/// signal of either kind gets the default action (SA_RESETHAND): it ends the process at once.
void installStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND | SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// ---- the output folder ------------------------------------------------------------------------------

struct OutputPlan {
  fs::path folder;
  std::string how;            ///< printed in the banner
  bool fresh_run = false;     ///< a wbc_sim_out/run-... folder (then `latest` is updated)
};

/// Decides where the run writes, creating nothing: a given --out must be new or empty (or
/// --force); without --out a fresh run folder under wbc_sim_out/.
OutputPlan planOutput(const Args& a) {
  OutputPlan p;
  std::error_code ec;
  if (!a.out_dir.empty()) {
    p.folder = a.out_dir;
    const fs::file_status st = fs::status(p.folder, ec);
    if (ec && ec != std::errc::no_such_file_or_directory) usageError("--out '" + a.out_dir + "': " + ec.message());
    if (!fs::exists(st)) {
      p.how = "a new folder";
      return p;
    }
    if (!fs::is_directory(st)) usageError("--out '" + a.out_dir + "': exists and is not a folder");
    std::size_t entries = 0;
    std::string example;
    for (fs::directory_iterator it(p.folder, ec), end; !ec && it != end; it.increment(ec)) {
      if (entries++ == 0) example = it->path().filename().string();
    }
    if (ec) usageError("--out '" + a.out_dir + "': cannot list the folder: " + ec.message());
    if (entries == 0) {
      p.how = "an empty folder";
    } else if (!a.force) {
      usageError("--out '" + a.out_dir + "': the folder is not empty (" + std::to_string(entries) + " entries, e.g. '" + example +
                 "'); give --force to write into it (files of the same name are replaced), or name a new folder (without --out "
                 "every run gets a fresh folder under " + kDefaultOutBase + "/)");
    } else {
      p.how = "NOT EMPTY (" + std::to_string(entries) + " entries): writing into it (--force); files of the same name are replaced";
    }
    return p;
  }
  const fs::path base = kDefaultOutBase;
  const fs::file_status st = fs::status(base, ec);
  if (fs::exists(st) && !fs::is_directory(st)) {
    std::fprintf(stderr, "wbc_sim: cannot make a run folder: '%s' exists and is not a folder\n", kDefaultOutBase);
    std::exit(kExitError);
  }
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::strftime(stamp, sizeof stamp, "run-%Y%m%d-%H%M%S", &tm);
  p.folder = base / stamp;
  for (int n = 2; fs::exists(p.folder, ec); ++n) p.folder = base / (std::string(stamp) + "-" + std::to_string(n));
  p.how = "a fresh run folder; " + (base / "latest").string() + " points to it";
  p.fresh_run = true;
  return p;
}

void createOutput(const OutputPlan& p) {
  std::error_code ec;
  if (p.fresh_run) {
    fs::create_directories(p.folder.parent_path(), ec);
    if (!ec && !fs::create_directory(p.folder, ec) && !ec) ec = std::make_error_code(std::errc::file_exists);
  } else {
    fs::create_directories(p.folder, ec);
  }
  if (ec) {
    std::fprintf(stderr, "wbc_sim: cannot create the output folder '%s': %s\n", p.folder.string().c_str(), ec.message().c_str());
    std::exit(kExitError);
  }
  if (!p.fresh_run) return;
  // wbc_sim_out/latest -> run-...: a new link under a temporary name, renamed over the old one.
  const fs::path link = p.folder.parent_path() / "latest";
  const fs::path tmp = p.folder.parent_path() / (".latest." + std::to_string(getpid()));
  fs::remove(tmp, ec);
  fs::create_directory_symlink(p.folder.filename(), tmp, ec);
  if (!ec) fs::rename(tmp, link, ec);
  if (ec) {
    fs::remove(tmp);
    std::fprintf(stderr, "wbc_sim: warning: cannot point %s at %s: %s\n", link.string().c_str(), p.folder.string().c_str(), ec.message().c_str());
  }
}

/// Writes text to path atomically (path.part, checked writes, fsync, rename); false with errno.
bool writeFileAtomically(const fs::path& path, const std::string& text) {
  const std::string part = path.string() + ".part";
  std::FILE* f = std::fopen(part.c_str(), "w");
  if (f == nullptr) return false;
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  const int e = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (ok && std::rename(part.c_str(), path.c_str()) == 0) return true;
  std::remove(part.c_str());
  if (!ok) errno = e;
  return false;
}

bool flushStdout() { return std::fflush(stdout) == 0 && !std::ferror(stdout); }

[[noreturn]] void stdoutFailed() {
  const int e = errno;
  std::fprintf(stderr, "wbc_sim: cannot write to stdout: %s\n", e != 0 ? std::strerror(e) : "I/O error");
  std::exit(kExitError);
}

// ---- progress and the summary ----------------------------------------------------------------------

void printProgress(const std::string& name, double t, double T) {
  static const bool tty = isatty(STDERR_FILENO) != 0;
  if (!tty) return;  // logs get one line per run (below), not a redrawn bar
  const int width = 30;
  const int done = static_cast<int>(width * t / T);
  std::fprintf(stderr, "\r  %-22s [%-*.*s] %5.1f / %.0f s", name.c_str(), width, done, "==============================", t, T);
  std::fflush(stderr);
}

struct Row {
  std::string name;
  ScenarioResult r;
  std::string note;
};

const char* outcome(const ScenarioResult& r, bool object) {
  if (r.fell) return "FELL";
  if (object && r.object.grasp_lost) return "LOST";
  if (r.interrupted) return "STOPPED";
  return object ? "held" : "balanced";
}

std::string mm(double v_m, bool valid, int width, int decimals) {
  char b[32];
  if (valid) std::snprintf(b, sizeof b, "%*.*f", width, decimals, 1e3 * v_m);
  else std::snprintf(b, sizeof b, "%*s", width, "-");
  return b;
}

std::string plotStatus(int status) {
  if (!WIFEXITED(status)) return "plot_scenarios.py was killed by signal " + std::to_string(WTERMSIG(status));
  switch (WEXITSTATUS(status)) {
    case 0: return "";
    case 1: return "plot_scenarios.py could not plot every log (its messages above name them); the others are plotted";
    case 3: return "plotting needs python3-matplotlib (run scripts/install-deps.sh)";
    default: return "plot_scenarios.py failed with exit " + std::to_string(WEXITSTATUS(status));
  }
}

}  // namespace

int main(int argc, char** argv) {
  // ---- 1. everything checked; nothing created yet ----
  const Args args = parseArgs(argc, argv);
  std::vector<Run> runs = planRuns(args);
  checkRuns(args, runs);
  const std::string plant_urdf = args.plant_urdf.empty() ? wbc::sim::defaultUrdfPath() : args.plant_urdf;
  std::vector<std::string> differences;
  try {
    differences = wbc::sim::compareWithControllerModel(plant_urdf);
  } catch (const wbc::sim::ModelMismatchError& e) {
    std::fprintf(stderr, "wbc_sim: %s\n", e.what());
    return kExitModel;
  }
  if (!differences.empty() && !args.plant_differs) {
    std::fprintf(stderr, "wbc_sim: the plant's URDF %s is not the robot compiled into the controller (its model was generated at build time from %s):\n",
                 plant_urdf.c_str(), wbc::sim::controllerModelSource().c_str());
    for (std::size_t i = 0; i < differences.size() && i < 5; ++i) std::fprintf(stderr, "wbc_sim:   %s\n", differences[i].c_str());
    if (differences.size() > 5) std::fprintf(stderr, "wbc_sim:   ... and %zu more differences\n", differences.size() - 5);
    std::fprintf(stderr, "wbc_sim: rebuild wbc_sim if the model changed (the controller's model is compiled in), or give --plant-differs to "
                         "simulate a deliberately different plant\n");
    return kExitModel;
  }
  std::string difference_note;
  if (args.plant_differs) {
    difference_note = "the plant (" + plant_urdf + ") DELIBERATELY DIFFERS from the controller's model (--plant-differs): ";
    if (differences.empty()) {
      difference_note += "no difference found in masses, inertias, joints and frames";
    } else {
      difference_note += std::to_string(differences.size()) + " difference(s): " + differences.front();
      if (differences.size() > 1) difference_note += "; ...";
    }
    for (Run& r : runs) r.o.plant_difference = {true, difference_note};
  }
  for (Run& r : runs) {
    r.o.urdf_path = plant_urdf;
    r.o.stop = &g_stop_signal;
  }
  const OutputPlan output = planOutput(args);
  // The model-error profile: a declared, deliberate difference (the URDF above is still checked).
  std::string model_error_text;
  wbc::sim::ModelErrorReport model_error_report;
  if (args.base.model_error.enabled) {
    try {
      model_error_report = wbc::sim::modelErrorOf(plant_urdf, args.base.model_error);
      model_error_text = wbc::sim::describeModelError(model_error_report);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "wbc_sim: %s\n", e.what());
      return kExitModel;
    }
  }

  // ---- 2. the banner (checked: a stdout that cannot be written stops here), the folder ----
  std::string banner;
  appendf(banner, "wbc_sim: passivity-based balancing on the Simbody TORO-like robot (1 kHz, ZOH, HAL)\n");
  appendf(banner, "  controller model: compiled in, generated at build time from %s\n", wbc::sim::controllerModelSource().c_str());
  if (args.plant_differs)
    appendf(banner, "  plant: %s\n  NOTE: %s\n", plant_urdf.c_str(), difference_note.c_str());
  else
    appendf(banner, "  plant: %s (checked: the same robot)\n", plant_urdf.c_str());
  appendf(banner, "  plant profile: %s\n", args.ideal ? "ideal (--ideal), with the options given" : "realistic (the default; --ideal for the ideal plant)");
  appendf(banner, "  ground contact: %s; pushes at the %s%s\n",
          args.base.whole_body_contact ? "the whole body (every link's boxes)" : "the soles only", args.base.push_body.c_str(),
          std::isnan(args.base.push_height_m) ? " origin" : (", " + std::to_string(args.base.push_height_m).substr(0, 4) + " m high").c_str());
  appendf(banner, "  sensors: %s%s, latency %d cycles\n", args.sensors.c_str(),
          args.sensors == "realistic" ? " (biases, walks, yaw drift, F/T offsets and foot mass, 19-bit encoders, noise)"
                                      : (args.base.sensor_noise ? " with noise" : ""),
          args.base.sensor_latency_cycles);
  if (args.base.model_error.enabled)
    appendf(banner, "  NOTE: the plant's robot DELIBERATELY DIFFERS from the controller's model (--model-error %s):\n",
            args.model_error.c_str()), banner += model_error_text;  // longer than appendf's line
  else
    appendf(banner, "  model error: none\n");
  if (args.base.realistic_drives)
    appendf(banner, "  drives: realistic (torque loop, gear friction, rotor inertia, 1 cycle of command delay, end stops)\n");
  appendf(banner, "  output: %s (%s)\n", output.folder.string().c_str(), output.how.c_str());
  std::fputs(banner.c_str(), stdout);
  if (!flushStdout()) stdoutFailed();
  createOutput(output);
  installStopHandlers();

  // ---- 3. the runs ----
  std::vector<Row> rows, object_rows;
  std::vector<std::string> impulse_lines, written;
  std::string stopped_in;
  double stopped_at_s = 0.0;
  wbc::sim::ReplayWriter replay;  // replay.html: every run of this call (not the impulse search's)
  const auto runOne = [&](const Run& run) {
    ScenarioOptions o = run.o;
    o.csv_path = (output.folder / (run.name + ".csv")).string();
    o.progress = [&](double t, double T) { printProgress(run.name, t, T); };
    replay.beginRun(run.name, run.note);
    std::unique_ptr<wbc::sim::LiveView> live;
    if (args.visualize) live = std::make_unique<wbc::sim::LiveView>("wbc_sim: " + run.name);
    o.observe = [&](double t, const wbc::sim::SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W) {
      replay.observe(t, plant, com_desired_W);
      if (live) live->observe(t, plant, com_desired_W);
    };
    o.observe_end = [&] {
      replay.endRun();
      if (live) live->finish();
    };
    const ScenarioResult r = wbc::sim::runScenario(o);
    written.push_back(run.name + ".csv");
    const double simulated = static_cast<double>(r.cycles) * 1e-3;
    std::fprintf(stderr, "\r  %-22s done: %s, %.1f s simulated at %.2fx real time%20s\n", run.name.c_str(), outcome(r, run.object_row),
                 simulated, r.real_time_factor, "");
    if (r.interrupted) stopped_in = run.name, stopped_at_s = simulated;
    return r;
  };
  try {
    for (const Run& run : runs) {
      if (g_stop_signal != 0) break;
      const ScenarioResult r = runOne(run);
      std::string note = run.note;
      if (run.o.kind == ScenarioKind::kPush) {
        char n[64];
        std::snprintf(n, sizeof n, "%.1f N s applied", r.push_impulse_Ns);
        note = n;
      }
      (run.object_row ? object_rows : rows).push_back({run.name, r, note});
      if (!run.search || r.interrupted) continue;
      // Largest survived impulse (wbc::sim::pushSurvived: no slip, no tilt, no safe mode, the
      // CoM back at its set-point).
      const ScenarioOptions& o = run.o;
      double survived = wbc::sim::pushSurvived(r) ? o.push_force_N : 0.0;
      std::string first_failure = wbc::sim::pushVerdict(r);
      double failed_at = survived > 0.0 ? 0.0 : o.push_force_N;
      bool complete = true;
      ScenarioOptions s = o;
      s.csv_path = (output.folder / (run.name + "_search.csv")).string();  // the last search run's log
      // From the scenario's impulse in 25 N steps: up while survived, or (the first one failed)
      // down to the largest one survived, >= 25 N.
      const double step_N = survived > 0.0 ? 25.0 : -25.0;
      for (double f = o.push_force_N + step_N; f <= 600.0 && f >= 25.0 - 1e-9; f += step_N) {
        s.push_force_N = f;
        s.progress = [&](double t, double T) { printProgress(run.name + " " + std::to_string(static_cast<int>(f)) + " N", t, T); };
        const ScenarioResult q = wbc::sim::runScenario(s);
        if (q.interrupted) {
          complete = false;
          stopped_in = run.name + " search (" + std::to_string(static_cast<int>(f)) + " N)";
          stopped_at_s = static_cast<double>(q.cycles) * 1e-3;
          break;
        }
        const bool ok_f = wbc::sim::pushSurvived(q);
        if (ok_f) survived = f;
        else first_failure = wbc::sim::pushVerdict(q), failed_at = f;
        if (ok_f != (step_N > 0.0)) break;  // up: the first failure; down: the first survival
      }
      if (std::find(written.begin(), written.end(), run.name + "_search.csv") == written.end() && fs::exists(s.csv_path))
        written.push_back(run.name + "_search.csv");
      if (isatty(STDERR_FILENO) != 0) std::fprintf(stderr, "\r%80s\r", "");
      char line[400];
      const double p_Ns = survived * o.push_duration_s;
      std::snprintf(line, sizeof line, "  %-6s largest survived: %6.1f N s  (%.0f N for %.2f s); inverted-pendulum bound %.1f N s (%.0f %%)%s",
                    wbc::sim::pushDirectionName(o.push_direction), p_Ns, survived, o.push_duration_s, r.push_bound_Ns,
                    r.push_bound_Ns > 0.0 ? 100.0 * p_Ns / r.push_bound_Ns : 0.0, complete ? "" : "  (search interrupted: at least)");
      impulse_lines.emplace_back(line);
      if (complete && failed_at > 0.0) {
        std::snprintf(line, sizeof line, "         %.1f N s not survived: %s", failed_at * o.push_duration_s, first_failure.c_str());
        impulse_lines.emplace_back(line);
      }
    }
  } catch (const wbc::sim::ModelMismatchError& e) {
    std::fprintf(stderr, "\nwbc_sim: %s\n", e.what());
    return kExitModel;
  } catch (const std::exception& e) {  // OutputError names the file; others the failed part
    std::fprintf(stderr, "\nwbc_sim: %s\n", e.what());
    return kExitError;
  }

  // ---- 4. the summary: stdout and summary.txt ----
  std::string summary;
  appendf(summary, "\n%-13s %-9s %11s %11s %11s %10s %9s %9s %8s %6s\n", "scenario", "outcome", "CoM rms mm", "CoM max mm", "drift mm",
          "step med", "p99.9 us", "max us", "RTF", "QP it");
  bool ok = true;
  for (const Row& row : rows) {
    const ScenarioResult& r = row.r;
    const bool push = r.kind == ScenarioKind::kPush && !r.interrupted;
    // The exit status counts falls; a push that is not survived under the strict criteria is
    // reported in its row (the back push at 15 N s tilts a sole today: issue 9).
    ok = ok && !r.fell;
    const bool evaluated = r.com_error_cycles > 0;
    appendf(summary, "%-13s %-9s %s %s %s %8.1fus %9.1f %9.1f %7.2fx %6d  %s\n", row.name.c_str(), outcome(r, false),
            mm(r.com_error_rms_m, evaluated, 11, 3).c_str(), mm(r.com_error_max_m, evaluated, 11, 3).c_str(),
            mm(r.com_drift_m, r.com_drift_measured, 11, 3).c_str(), r.step_time_median_us, r.step_time_p999_us, r.step_time_max_us,
            r.real_time_factor, r.qp_iterations_max, row.note.c_str());
    if (push)
      appendf(summary, "%-13s %s: sole slip max %.2f mm, sole tilt max %.4f rad, CoM %.2f mm from its set-point 3 s after the push\n", "",
              wbc::sim::pushSurvived(r) ? "survived" : ("NOT SURVIVED (" + wbc::sim::pushVerdict(r) + ")").c_str(), 1e3 * r.sole_slip_max_m,
              r.sole_tilt_max_rad, 1e3 * r.com_recovery_error_m);
    if (push)
      appendf(summary, "%-13s odometry error at the end %.2f mm (horizontal, truth); a foot flagged tipping or sliding for %.3f s\n", "",
              1e3 * r.odometry_error_end_m, 1e-3 * static_cast<double>(r.foot_moving_cycles));
    if (push)
      appendf(summary, "%-13s push point %.3f m high (CoM %.3f m); angular impulse about the CoM %.2f N m s (%.2f, %.2f, %.2f)\n", "",
              r.push_point_height_m, r.push_com_height_m, r.push_angular_impulse_Nms.norm(), r.push_angular_impulse_Nms.x(),
              r.push_angular_impulse_Nms.y(), r.push_angular_impulse_Nms.z());
    if (r.kind == ScenarioKind::kStand && evaluated)
      appendf(summary, "%-13s true CoM - set-point max: horizontal %.3f mm, vertical %.3f mm; CoM offset estimate (%.2f, %.2f) mm, updated %.1f s%s\n", "",
              1e3 * r.com_error_horizontal_max_m, 1e3 * r.com_error_vertical_max_m, 1e3 * r.com_offset_end_W.x(),
              1e3 * r.com_offset_end_W.y(), 1e-3 * static_cast<double>(r.com_offset_updating_cycles),
              args.com_offset ? "" : " (estimator off)");
    if (r.kind == ScenarioKind::kSingleSupport)
      appendf(summary, "%-13s lifted foot %.1f mm, stance foot carries %.1f %% of the load\n", "", 1e3 * r.lifted_foot_height_m,
              100.0 * r.stance_load_fraction);
  }
  if (!impulse_lines.empty()) {
    appendf(summary, "\npush recovery (impulse at the %s while standing; survived: no sole slides > 5 mm or tilts > 0.02 rad,\n"
                     "no contact other than the soles, no safe mode, the true CoM within 5 mm of its set-point 3 s after the\n"
                     "push; ground truth):\n", args.base.push_body.c_str());
    for (const std::string& l : impulse_lines) appendf(summary, "%s\n", l.c_str());
  }
  if (!object_rows.empty()) {
    appendf(summary, "\ndual-arm object task (errors: the true object frame against H_D, ground truth)\n");
    appendf(summary, "%-13s %-9s %12s %12s %11s %8s  %s\n", "scenario", "outcome", "obj rms mm", "obj max mm", "CoM max mm", "RTF", "what");
    for (const Row& row : object_rows) {
      const ScenarioResult& r = row.r;
      const wbc::sim::ObjectResult& ob = r.object;
      ok = ok && !r.fell && !ob.grasp_lost;
      appendf(summary, "%-13s %-9s %12.2f %12.2f %11.2f %7.2fx  %s\n", row.name.c_str(), outcome(r, true), 1e3 * ob.error_rms_m,
              1e3 * ob.error_max_m, 1e3 * r.com_error_max_m, r.real_time_factor, row.note.c_str());
      for (const wbc::sim::LoadShareSegment& s : ob.shares)
        appendf(summary, "%-13s gamma %.2f (%.1f-%.1f s): right hand carries %.1f %% (min %.1f, max %.1f)\n", "", s.gamma, s.from_s, s.to_s,
                100.0 * s.share_mean, 100.0 * s.share_min, 100.0 * s.share_max);
      if (r.kind == ScenarioKind::kExpC)
        appendf(summary, "%-13s object error max %.2f mm (H_D on the CoM) and %.2f mm (on the world); CoM moved up to %.1f mm\n", "",
                1e3 * ob.phase1_error_max_m, 1e3 * ob.phase2_error_max_m, 1e3 * ob.com_excursion_max_m);
      appendf(summary, "%-13s soles: slip max %.2f mm, tilt max %.4f rad; odometry error at the end %.2f mm (truth)\n", "",
              1e3 * r.sole_slip_max_m, r.sole_tilt_max_rad, 1e3 * r.odometry_error_end_m);
      if (r.kind == ScenarioKind::kGrasp)
        appendf(summary, "%-13s palm slip max %.2f mm, lifted %.1f mm, %s\n", "", 1e3 * ob.slip_max_m, 1e3 * ob.lift_height_m,
                ob.ended_on_table ? "back on the table, hands off" : "NOT back on the table");
    }
  }
  if (!rows.empty())
    appendf(summary, "\nCoM errors: ground-truth CoM against the desired CoM (stand: after 2 s; sway: lateral, after 4 s; '-': the run "
                     "ended before its evaluation window).\n");
  if (args.plant_differs) appendf(summary, "NOTE: %s\n", difference_note.c_str());
  if (args.base.model_error.enabled)
    appendf(summary, "NOTE: the plant's robot DELIBERATELY DIFFERS (--model-error %s: %zu links perturbed, total mass %.3f -> %.3f kg); "
                     "the controller keeps the nominal model\n",
            args.model_error.c_str(), model_error_report.links.size(), model_error_report.nominal_mass_kg, model_error_report.mass_kg);
  if (args.sensors != "ideal") appendf(summary, "NOTE: sensors %s (docs/simulator.md, \"Realistic sensors\")\n", args.sensors.c_str());
  const int sig = g_stop_signal;
  if (sig != 0)
    appendf(summary, "STOPPED by %s%s%s at t = %.3f s: every log holds complete rows; the remaining scenarios were not run, no plots.\n",
            sig == SIGINT ? "SIGINT" : "SIGTERM", stopped_in.empty() ? "" : " in ", stopped_in.c_str(), stopped_at_s);
  appendf(summary, "CSV logs, summary.txt and replay.html (open it in a browser) in %s\n", output.folder.string().c_str());
  std::fputs(summary.c_str(), stdout);
  const fs::path summary_file = output.folder / "summary.txt";
  if (!writeFileAtomically(summary_file, banner + summary)) {
    std::fprintf(stderr, "wbc_sim: cannot write %s: %s\n", summary_file.string().c_str(), std::strerror(errno));
    return kExitError;
  }
  if (!flushStdout()) stdoutFailed();
  const fs::path replay_file = output.folder / "replay.html";
  if (!writeFileAtomically(replay_file, replay.html())) {
    std::fprintf(stderr, "wbc_sim: cannot write %s: %s\n", replay_file.string().c_str(), std::strerror(errno));
    return kExitError;
  }

  // ---- 5. the plots (this run's logs only), unless stopped ----
  if (args.plots && sig == 0 && !written.empty()) {
    // Debian's interpreter first (it has python3-matplotlib); an unrelated python3 on PATH may not.
    std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    // No shell: the folder and file names are arguments of the argument vector, never shell text.
    std::string script = WBC_SOURCE_DIR "/scripts/plot_scenarios.py";
    std::string folder = output.folder.string();
    std::vector<char*> argv_plot = {python.data(), script.data(), folder.data()};
    for (std::string& w : written) argv_plot.push_back(w.data());
    argv_plot.push_back(nullptr);
    pid_t child = -1;
    int status = 0;
    const int spawn_error = posix_spawnp(&child, python.c_str(), nullptr, nullptr, argv_plot.data(), environ);
    if (spawn_error != 0) {
      std::fprintf(stderr, "wbc_sim: warning: cannot run %s: %s; no plots\n", python.c_str(), std::strerror(spawn_error));
    } else {
      pid_t waited = -1;
      do waited = waitpid(child, &status, 0);
      while (waited < 0 && errno == EINTR);
      const std::string problem = waited == child ? plotStatus(status) : "lost the plot process";
      if (!problem.empty()) std::fprintf(stderr, "wbc_sim: warning: %s\n", problem.c_str());
    }
  }
  if (g_stop_signal != 0) return 128 + g_stop_signal;
  return ok ? kExitOk : kExitScenarioFailed;
}
