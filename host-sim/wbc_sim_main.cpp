// wbc_sim: the simulated experiments. Runs the core balancing controller closed-loop on the
// Simbody TORO-like robot through the HAL, scenario by scenario, with progress, a summary
// table, CSV logs and PNG plots. No argument is required: `wbc_sim` runs every scenario with
// the built-in robot and defaults.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "scenario.hpp"

#ifndef WBC_SOURCE_DIR
#error "WBC_SOURCE_DIR must name the source tree (for the plot script)"
#endif

namespace {

using wbc::sim::PushDirection;
using wbc::sim::ScenarioKind;
using wbc::sim::ScenarioOptions;
using wbc::sim::ScenarioResult;

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: wbc_sim [options]\n"
               "  --scenario NAME     stand | sway | push | single |\n"
               "                      grasp | exp_a | exp_b | exp_c | sweep | combined | all   (default: all)\n"
               "  --duration S        scenario duration in s (default: per scenario)\n"
               "  --no-feedforward    run with the feedforward off (default: on; sway and exp_a run both)\n"
               "  --push-direction D  front | back | left | right | all     (default: all)\n"
               "  --push-force N      push force at the pelvis, N (default 75; 0.2 s => 15 N s)\n"
               "  --push-duration S   push duration, s (default 0.2)\n"
               "  --no-search         push: skip the search for the largest survived impulse\n"
               "  --noise             realistic sensor noise\n"
               "  --latency N         sensor latency in control cycles (default 0)\n"
               "  --out DIR           output folder for CSV logs and PNG plots (default wbc_sim_out)\n"
               "  --log-every N       log every N-th control cycle (default 5)\n"
               "  --no-plots          do not draw PNG plots\n"
               "  --quick             shorter runs (stand 10 s, no impulse search)\n"
               "  --help\n");
}

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "wbc_sim: %s\n", message.c_str());
  usage(stderr);
  std::exit(2);
}

double parseNumber(const std::string& flag, const char* text) {
  if (text == nullptr) fail(flag + " needs a value");
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') fail(flag + ": not a number: '" + text + "'");
  return v;
}

struct Row {
  std::string name;
  ScenarioResult r;
  std::string note;
};

void printProgress(const std::string& name, double t, double T) {
  static const bool tty = isatty(STDERR_FILENO) != 0;
  if (!tty) return;  // logs get one line per run (below), not a redrawn bar
  const int width = 30;
  const int done = static_cast<int>(width * t / T);
  std::fprintf(stderr, "\r  %-22s [%-*.*s] %5.1f / %.0f s", name.c_str(), width, done, "==============================", t, T);
  std::fflush(stderr);
}

ScenarioResult runOne(const std::string& name, ScenarioOptions o, const std::filesystem::path& out) {
  o.csv_path = (out / (name + ".csv")).string();
  o.progress = [&](double t, double T) { printProgress(name, t, T); };
  const ScenarioResult r = wbc::sim::runScenario(o);
  std::fprintf(stderr, "\r  %-22s done: %s, %.1f s simulated at %.2fx real time%20s\n", name.c_str(),
               r.fell ? "FELL" : "balanced", static_cast<double>(r.cycles) * 1e-3, r.real_time_factor, "");
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = "all", push_dir = "all", out_dir = "wbc_sim_out";
  ScenarioOptions base;
  bool feedforward = true, plots = true, search = true, quick = false;
  double duration = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* next = i + 1 < argc ? argv[i + 1] : nullptr;
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else if (a == "--scenario") {
      if (!next) fail("--scenario needs a value");
      scenario = argv[++i];
    } else if (a == "--duration") {
      duration = parseNumber(a, next), ++i;
    } else if (a == "--no-feedforward") {
      feedforward = false;
    } else if (a == "--push-direction") {
      if (!next) fail("--push-direction needs a value");
      push_dir = argv[++i];
    } else if (a == "--push-force") {
      base.push_force_N = parseNumber(a, next), ++i;
    } else if (a == "--push-duration") {
      base.push_duration_s = parseNumber(a, next), ++i;
    } else if (a == "--no-search") {
      search = false;
    } else if (a == "--noise") {
      base.sensor_noise = true;
    } else if (a == "--latency") {
      base.sensor_latency_cycles = static_cast<int>(parseNumber(a, next)), ++i;
    } else if (a == "--out") {
      if (!next) fail("--out needs a value");
      out_dir = argv[++i];
    } else if (a == "--log-every") {
      base.log_every = static_cast<int>(parseNumber(a, next)), ++i;
    } else if (a == "--no-plots") {
      plots = false;
    } else if (a == "--quick") {
      quick = true;
      search = false;
    } else {
      fail("unknown option '" + a + "'");
    }
  }
  ScenarioKind only{};
  const bool all = scenario == "all";
  if (!all && !wbc::sim::parseScenario(scenario, only)) fail("unknown scenario '" + scenario + "'");
  std::vector<PushDirection> dirs;
  if (push_dir == "all") {
    dirs = {PushDirection::kFront, PushDirection::kBack, PushDirection::kLeft, PushDirection::kRight};
  } else {
    PushDirection d{};
    if (!wbc::sim::parsePushDirection(push_dir, d)) fail("unknown push direction '" + push_dir + "'");
    dirs = {d};
  }
  const std::filesystem::path out(out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) fail("cannot create output folder '" + out_dir + "': " + ec.message());
  base.duration_s = duration;
  base.feedforward = feedforward;
  const auto wants = [&](ScenarioKind k) { return all || only == k; };

  std::printf("wbc_sim: passivity-based balancing on the Simbody TORO-like robot (1 kHz, ZOH, HAL)\n");
  std::printf("  model: %s\n  output: %s\n", wbc::sim::defaultUrdfPath().c_str(), out.string().c_str());
  std::vector<Row> rows, object_rows;
  std::vector<std::string> impulse_lines;
  try {
    if (wants(ScenarioKind::kStand)) {
      ScenarioOptions o = base;
      o.kind = ScenarioKind::kStand;
      if (quick && duration == 0.0) o.duration_s = 10.0;
      rows.push_back({"stand", runOne("stand", o, out), ""});
    }
    if (wants(ScenarioKind::kSway)) {
      ScenarioOptions o = base;
      o.kind = ScenarioKind::kSway;
      const bool both = all || feedforward;  // the comparison needs both runs
      o.feedforward = true;
      if (both) rows.push_back({"sway_ff_on", runOne("sway_ff_on", o, out), "feedforward on"});
      o.feedforward = false;
      rows.push_back({"sway_ff_off", runOne("sway_ff_off", o, out), "feedforward off"});
    }
    if (wants(ScenarioKind::kPush)) {
      for (PushDirection d : dirs) {
        ScenarioOptions o = base;
        o.kind = ScenarioKind::kPush;
        o.push_direction = d;
        const std::string name = std::string("push_") + wbc::sim::pushDirectionName(d);
        const ScenarioResult r = runOne(name, o, out);
        rows.push_back({name, r, std::to_string(static_cast<int>(o.push_force_N * o.push_duration_s + 0.5)) + " N s"});
        if (search) {
          // Largest survived impulse: the force of a 0.2 s push raised in 25 N steps until a fall.
          double survived = r.fell ? 0.0 : o.push_force_N;
          ScenarioOptions s = o;
          s.csv_path = (out / (name + "_search.csv")).string();  // the last search run's log
          for (double f = o.push_force_N + 25.0; !r.fell && f <= 600.0; f += 25.0) {
            s.push_force_N = f;
            s.progress = [&](double t, double T) { printProgress(name + " " + std::to_string(static_cast<int>(f)) + " N", t, T); };
            const ScenarioResult q = wbc::sim::runScenario(s);
            if (q.fell) break;
            survived = f;
          }
          if (isatty(STDERR_FILENO) != 0) std::fprintf(stderr, "\r%80s\r", "");
          char line[160];
          std::snprintf(line, sizeof line, "  %-6s largest survived: %6.1f N s  (%.0f N for %.2f s)", wbc::sim::pushDirectionName(d),
                        survived * o.push_duration_s, survived, o.push_duration_s);
          impulse_lines.emplace_back(line);
        }
      }
    }
    if (wants(ScenarioKind::kSingleSupport)) {
      ScenarioOptions o = base;
      o.kind = ScenarioKind::kSingleSupport;
      rows.push_back({"single", runOne("single", o, out), "lift the right foot 5 cm"});
    }
    // The dual-arm task (paper Sec. IV-V).
    const auto dual = [&](ScenarioKind k, const std::string& name, const std::string& note, bool ff) {
      ScenarioOptions o = base;
      o.kind = k;
      o.feedforward = ff;
      object_rows.push_back({name, runOne(name, o, out), note});
    };
    if (wants(ScenarioKind::kGrasp)) dual(ScenarioKind::kGrasp, "grasp", "box 3 kg squeezed, lifted 10 cm, held 5 s, put down", feedforward);
    if (wants(ScenarioKind::kExpA)) {
      const bool both = all || feedforward;  // the comparison needs both runs
      if (both) dual(ScenarioKind::kExpA, "exp_a_ff_on", "object 25 cm up in 0.5 s, feedforward on", true);
      dual(ScenarioKind::kExpA, "exp_a_ff_off", "same, feedforward off", false);
    }
    if (wants(ScenarioKind::kExpB)) dual(ScenarioKind::kExpB, "exp_b", "4 kg, gamma 0.5 / 0.25 / 0.5 / 0.75 (steps)", feedforward);
    if (wants(ScenarioKind::kExpC)) dual(ScenarioKind::kExpC, "exp_c", "45 N pushes; H_D on the CoM, on the world from 12.5 s", feedforward);
    if (wants(ScenarioKind::kSweep)) dual(ScenarioKind::kSweep, "sweep", "H_O at the end of a 1 m bar, on a +-0.15 rad arc", feedforward);
    if (wants(ScenarioKind::kCombined)) dual(ScenarioKind::kCombined, "combined", "CoM sway +-3 cm and object +-6 cm at 0.4 Hz", feedforward);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nwbc_sim: %s\n", e.what());
    return 1;
  }

  std::printf("\n%-13s %-9s %11s %11s %11s %10s %9s %9s %8s %6s\n", "scenario", "outcome", "CoM rms mm", "CoM max mm",
              "drift mm", "step med", "p99.9 us", "max us", "RTF", "QP it");
  bool ok = true;
  for (const Row& row : rows) {
    const ScenarioResult& r = row.r;
    ok = ok && !r.fell;
    std::printf("%-13s %-9s %11.3f %11.3f %11.3f %8.1fus %9.1f %9.1f %7.2fx %6d  %s\n", row.name.c_str(),
                r.fell ? "FELL" : "balanced", 1e3 * r.com_error_rms_m, 1e3 * r.com_error_max_m, 1e3 * r.com_drift_m,
                r.step_time_median_us, r.step_time_p999_us, r.step_time_max_us, r.real_time_factor, r.qp_iterations_max,
                row.note.c_str());
    if (r.kind == ScenarioKind::kSingleSupport)
      std::printf("%-13s lifted foot %.1f mm, stance foot carries %.1f %% of the load\n", "", 1e3 * r.lifted_foot_height_m,
                  100.0 * r.stance_load_fraction);
  }
  if (!impulse_lines.empty()) {
    std::printf("\npush recovery (impulse at the pelvis while standing):\n");
    for (const std::string& l : impulse_lines) std::printf("%s\n", l.c_str());
  }
  if (!object_rows.empty()) {
    std::printf("\ndual-arm object task (errors: the true object frame against H_D, ground truth)\n");
    std::printf("%-13s %-9s %12s %12s %11s %8s  %s\n", "scenario", "outcome", "obj rms mm", "obj max mm", "CoM max mm", "RTF",
                "what");
    for (const Row& row : object_rows) {
      const ScenarioResult& r = row.r;
      const wbc::sim::ObjectResult& ob = r.object;
      ok = ok && !r.fell && !ob.grasp_lost;
      std::printf("%-13s %-9s %12.2f %12.2f %11.2f %7.2fx  %s\n", row.name.c_str(),
                  r.fell ? "FELL" : (ob.grasp_lost ? "LOST" : "held"), 1e3 * ob.error_rms_m, 1e3 * ob.error_max_m,
                  1e3 * r.com_error_max_m, r.real_time_factor, row.note.c_str());
      for (const wbc::sim::LoadShareSegment& s : ob.shares)
        std::printf("%-13s gamma %.2f (%.1f-%.1f s): right hand carries %.1f %% (min %.1f, max %.1f)\n", "", s.gamma, s.from_s,
                    s.to_s, 100.0 * s.share_mean, 100.0 * s.share_min, 100.0 * s.share_max);
      if (r.kind == ScenarioKind::kExpC)
        std::printf("%-13s object error max %.2f mm (H_D on the CoM) and %.2f mm (on the world); CoM moved up to %.1f mm\n", "",
                    1e3 * ob.phase1_error_max_m, 1e3 * ob.phase2_error_max_m, 1e3 * ob.com_excursion_max_m);
      if (r.kind == ScenarioKind::kGrasp)
        std::printf("%-13s palm slip max %.2f mm, lifted %.1f mm, %s\n", "", 1e3 * ob.slip_max_m, 1e3 * ob.lift_height_m,
                    ob.ended_on_table ? "back on the table, hands off" : "NOT back on the table");
    }
  }
  std::printf("\nCoM errors: ground-truth CoM against the desired CoM (stand: after 2 s; sway: lateral, after 4 s).\n");
  std::printf("CSV logs in %s\n", out.string().c_str());
  if (plots) {
    // Debian's interpreter first (it has python3-matplotlib); an unrelated python3 on PATH may not.
    std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    // No shell: the folder name is one argument of the argument vector, never shell text.
    std::string script = WBC_SOURCE_DIR "/scripts/plot_scenarios.py";
    std::string folder = out.string();
    char* args[] = {python.data(), script.data(), folder.data(), nullptr};
    pid_t child = -1;
    int status = 0;
    const int spawn_error = posix_spawnp(&child, python.c_str(), nullptr, nullptr, args, environ);
    if (spawn_error != 0) {
      std::fprintf(stderr, "wbc_sim: cannot run %s: %s\n", python.c_str(), std::strerror(spawn_error));
    } else {
      pid_t waited = -1;
      do waited = waitpid(child, &status, 0);
      while (waited < 0 && errno == EINTR);
      if (waited != child || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        std::fprintf(stderr, "wbc_sim: plotting failed (needs python3-matplotlib; run scripts/install-deps.sh)\n");
    }
  }
  return ok ? 0 : 3;
}
