#pragma once
/// Closed-loop scenarios: the SAME core controller the board runs, at 1 kHz with zero-order
/// hold, through the hal/ interfaces of the Simbody plant (SimJointBus, SimImu,
/// SimFootForceTorque, SimClock). The controller sees only the sensor snapshot; the plant's
/// ground truth is read here for evaluation and logs only. Each scenario is a script
/// (scenario_scripts.hpp): what the planner commands and when, and how the run is judged.
///
/// Host only (allocates, throws std::invalid_argument on bad options).
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::sim {

enum class ScenarioKind {
  kStand, kSway, kPush, kSingleSupport,                 // balancing (Sec. III)
  kGrasp, kExpA, kExpB, kExpC, kSweep, kCombined,       // the dual-arm task (Sec. IV, V)
};
enum class PushDirection { kFront, kBack, kLeft, kRight };

const char* scenarioName(ScenarioKind kind);
const char* pushDirectionName(PushDirection d);
/// Parses "stand", "sway", "push", "single", "grasp", "exp_a", "exp_b", "exp_c", "sweep",
/// "combined" (false on anything else).
bool parseScenario(const std::string& text, ScenarioKind& out);
bool parsePushDirection(const std::string& text, PushDirection& out);
/// true for the scenarios with a held object.
bool isDualArm(ScenarioKind kind);

struct ScenarioOptions {
  ScenarioKind kind = ScenarioKind::kStand;
  double duration_s = 0.0;       ///< 0: the scenario's default
  bool feedforward = true;       ///< eqs. (12)-(13) feedforward on/off (same gains either way)
  // sway: desired CoM y = y0 + e(t) A sin(2 pi f t), e a 2 s minimum-jerk fade-in
  double sway_amplitude_m = 0.05;
  double sway_frequency_Hz = 0.5;
  // push: a constant force at the pelvis origin, horizontal
  PushDirection push_direction = PushDirection::kFront;
  double push_force_N = 75.0;
  double push_duration_s = 0.2;
  double push_start_s = 2.0;
  // sensors
  bool sensor_noise = false;     ///< realistic noise on every sensor (see docs/simulator.md)
  int sensor_latency_cycles = 0;
  std::string urdf_path;         ///< empty: the built-in models/toro_like.urdf
  std::string csv_path;          ///< empty: no log
  int log_every = 5;             ///< log one row every N control cycles
  /// Adjusts the controller's configuration (default: toro_like::defaultBalanceConfig()).
  std::function<void(wbc::toro_like::BalanceConfig&)> tune_controller;
  /// Called about every simulated second with (t, duration), e.g. for a progress bar.
  std::function<void(double, double)> progress;
};

/// The right hand's share of the vertical load over one constant-gamma segment (exp_b).
struct LoadShareSegment {
  double gamma = 0.5;
  double from_s = 0.0, to_s = 0.0;  ///< evaluated window (after the step has settled)
  double share_mean = 0.0, share_min = 0.0, share_max = 0.0;
};

/// Object figures of the dual-arm scenarios, all against ground truth: the object frame the
/// controller holds (H_O at grasp time, carried by the true object) against H_D.
struct ObjectResult {
  bool present = false;
  double error_rms_m = 0.0, error_max_m = 0.0;  ///< position error over the evaluation window
  double orientation_error_max_rad = 0.0;
  double evaluation_from_s = 0.0, evaluation_to_s = 0.0;
  // exp_c: the two phases (H_D on the CoM frame, then on the world)
  double phase1_error_max_m = 0.0, phase2_error_max_m = 0.0;
  double com_excursion_max_m = 0.0;  ///< largest true CoM displacement from its set-point
  std::vector<LoadShareSegment> shares;  ///< exp_b
  // grasp
  double slip_max_m = 0.0;       ///< palm slip on the box while it was held
  double lift_height_m = 0.0;    ///< highest true box lift above its start
  bool ended_on_table = false;   ///< the box is back on the table at the end
  bool grasp_lost = false;       ///< the controller flagged a lost grasp, or the plant lost it
  double hand_wrench_limited_cycles = 0.0;
};

struct ScenarioResult {
  ScenarioKind kind = ScenarioKind::kStand;
  bool fell = false;             ///< base below 0.55 m, tilt > 0.5 rad, or safe mode
  bool safe_mode = false;
  double duration_s = 0.0;
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;  ///< simulated / wall time (whole loop: plant + controller)
  // CoM tracking: ground-truth CoM against the controller's desired CoM (mapped into W)
  double com_error_rms_m = 0.0, com_error_max_m = 0.0;  ///< over the evaluation window
  double com_drift_m = 0.0;        ///< stand: |CoM(end) - CoM(5 s)|, truth
  double estimator_error_max_m = 0.0;  ///< |CoM estimate - truth| (mapped), evaluation window
  double evaluation_start_s = 0.0;
  // single support
  double lifted_foot_height_m = 0.0;   ///< at the end (truth, sole height above its start)
  double stance_load_fraction = 0.0;   ///< stance foot share of the vertical load at the end
  ObjectResult object;
  // controller
  int qp_iterations_max = 0;
  std::uint64_t qp_not_optimal_cycles = 0;
  std::uint64_t wrench_residual_cycles = 0;
  std::uint64_t torque_limited_cycles = 0;
  double step_time_median_us = 0.0, step_time_p999_us = 0.0, step_time_max_us = 0.0;
  std::uint64_t cycles = 0;
};

ScenarioResult runScenario(const ScenarioOptions& options);

/// Default path of the robot model (the same URDF the core's generated header comes from).
std::string defaultUrdfPath();

}  // namespace wbc::sim
