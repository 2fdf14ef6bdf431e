#pragma once
/// Closed-loop scenarios: the SAME core controller the board runs, at 1 kHz with zero-order
/// hold, through the hal/ interfaces of the Simbody plant (SimJointBus, SimImu,
/// SimFootForceTorque, SimClock). The controller sees only the sensor snapshot; the plant's
/// ground truth is read here for evaluation and logs only. Each scenario is a script
/// (scenario_scripts.hpp): what the planner commands and when, and how the run is judged.
///
/// Before anything is built, runScenario checks the options (ranges, and that the run contains
/// every event its script plans: checkOptions) and that the plant's URDF is the robot compiled
/// into the controller (compareWithControllerModel), unless the options declare a deliberate
/// difference (plant_difference).
///
/// Host only (allocates; throws std::invalid_argument on bad options, ModelMismatchError when
/// the plant is not the controller's robot, OutputError when the CSV log cannot be written).
#include <array>
#include <csignal>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "model_error.hpp"
#include "sensor_model.hpp"
#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::sim {
struct PlantConfig;
}

namespace wbc::sim {

class SimbodyPlant;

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
/// "ideal" | "realistic" joint drives (ScenarioOptions::realistic_drives); false if neither.
bool parseDriveModel(const std::string& text, bool& realistic);
/// true for the scenarios with a held object.
bool isDualArm(ScenarioKind kind);

/// The longest run the runner accepts, s (one simulated day; about 6 h of wall time at the
/// stand's real-time factor). The runner's memory does not grow with the duration (CSV rows
/// are streamed, step times go into a fixed-size histogram); the CSV file does (about 120 kB
/// per simulated second at log_every 5).
inline constexpr double kMaxDurationS = 86400.0;

/// One thing a scenario's script plans to do (a command of the planner, a push, a
/// trajectory), in scenario time. A run must contain all of them (checkOptions): an instant
/// command needs the cycle at at_s; a window needs every cycle up to until_s.
struct PlannedEvent {
  std::string what;      ///< e.g. "push at the pelvis, 75 N for 0.2 s"
  double at_s = 0.0;     ///< the command's time, or the window's start
  double until_s = 0.0;  ///< the window's end; == at_s for an instant command
  std::string option;    ///< the ScenarioOptions field that moves it ("" if none)
};

/// A plant that deliberately differs from the controller's compiled-in model (a model-error
/// study). Default off: then a plant URDF that is not the controller's robot is refused.
struct PlantModelDifference {
  bool deliberate = false;
  std::string description;  ///< how it differs (printed with the results)
};

struct ScenarioOptions {
  ScenarioKind kind = ScenarioKind::kStand;
  double duration_s = 0.0;       ///< 0: the scenario's default; else in [control period, kMaxDurationS]
  bool feedforward = true;       ///< eqs. (12)-(13) feedforward on/off (same gains either way)
  // sway: desired CoM y = y0 + e(t) A sin(2 pi f t), e a 2 s minimum-jerk fade-in
  double sway_amplitude_m = 0.05;
  double sway_frequency_Hz = 0.5;
  // push: a constant horizontal force at a point of push_body (default: the pelvis origin)
  PushDirection push_direction = PushDirection::kFront;
  double push_force_N = 75.0;
  double push_duration_s = 0.2;
  double push_start_s = 2.0;
  /// A second push of the same force and duration from push2_direction at push2_start_s (0:
  /// none; else after the first push's end). The CoM's return is then judged after it.
  double push2_start_s = 0.0;
  PushDirection push2_direction = PushDirection::kLeft;
  /// The pushed link: "pelvis" (default), "torso", or any link of the plant's URDF.
  std::string push_body = "pelvis";
  /// The push point on push_body, from its origin, in its frame (m); used when push_height_m
  /// is NaN (default). |offset| <= 2 m.
  Eigen::Vector3d push_offset_link_m = Eigen::Vector3d::Zero();
  /// Finite: the push point is the point vertically above (below) push_body's origin at this
  /// world height (m, [0, 3]) in the initial standing posture (t = 0), fixed to the link from
  /// then (e.g. torso at 1.3 m: chest height, about 0.4 m above the CoM).
  double push_height_m = std::numeric_limits<double>::quiet_NaN();
  /// The plant's whole-body ground contact (PlantConfig::whole_body_contact; default off).
  bool whole_body_contact = false;
  // sensors
  bool sensor_noise = false;     ///< realistic noise on every sensor (see docs/simulator.md)
  int sensor_latency_cycles = 0;
  /// Biases, yaw drift, F/T offsets and foot mass, encoder quantisation (sensor_model.hpp);
  /// default ideal. wbc_sim --sensors realistic sets realisticSensorProfile() and sensor_noise.
  SensorProfile sensor_profile;
  std::uint32_t sensor_seed = 1;  ///< the plant's noise_seed: white noise and sensor_profile's draws
  /// The plant's robot perturbed by a seeded profile (model_error.hpp; default none). It is a
  /// declared, deliberate difference: the URDF file is still checked against the controller's.
  ModelErrorProfile model_error;
  /// Joint drives: false (default) ideal torque sources; true the realistic harmonic drives of
  /// PlantConfig::drives (torque loop, friction, rotor inertia, one cycle of delay, end stops).
  bool realistic_drives = false;
  std::string urdf_path;         ///< the plant's URDF; empty: the built-in models/toro_like.urdf
  /// Off (default): the plant's URDF must be the robot compiled into the controller.
  PlantModelDifference plant_difference;
  /// Finite: the CoM error is evaluated from this time (s) instead of the script's start (e.g.
  /// after the CoM model-error estimate has converged). Default NaN: the script's.
  double evaluation_start_s = std::numeric_limits<double>::quiet_NaN();
  /// A deliberately short run (smoke tests): planned events after duration_s are not an error.
  bool partial_run = false;
  /// Empty: no log. Written as csv_path + ".part", renamed to csv_path when complete (also
  /// after a stop or a fall); every write, the close and the rename are checked (OutputError).
  std::string csv_path;
  int log_every = 5;             ///< log one row every N control cycles, in [1, 1000000]
  /// Non-null: the run ends at the next cycle boundary once *stop != 0 (e.g. set by a SIGINT
  /// handler); the result says interrupted, the log keeps every complete row.
  const volatile std::sig_atomic_t* stop = nullptr;
  /// Adjusts the controller's configuration (default: toro_like::defaultBalanceConfig()).
  std::function<void(wbc::toro_like::BalanceConfig&)> tune_controller;
  /// Called about every simulated second with (t, duration), e.g. for a progress bar.
  std::function<void(double, double)> progress;
  /// The views' hook (live_view.hpp, replay_writer.hpp): called once after the plant is reset
  /// (t = 0) and after every control cycle, with the scenario time, the plant (its ground
  /// truth: EVALUATION ONLY, never the controller's input) and the controller's desired CoM in W.
  std::function<void(double t, const SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W)> observe;
  /// Called once when the run ends (also after a stop or a fall), while the plant still exists.
  std::function<void()> observe_end;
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
  bool interrupted = false;      ///< ended early by options.stop (at a cycle boundary)
  double duration_s = 0.0;       ///< planned; cycles x control period is what ran
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;  ///< simulated / wall time (whole loop: plant + controller)
  // CoM tracking: ground-truth CoM against the controller's desired CoM (mapped into W)
  double com_error_rms_m = 0.0, com_error_max_m = 0.0;  ///< over the evaluation window
  std::uint64_t com_error_cycles = 0;  ///< cycles in the evaluation window (0: not evaluated)
  /// The true CoM against the set-point split, over the same window: horizontal |(.)_xy| and
  /// vertical |(.)_z| (the CoM model-error estimator corrects the horizontal part only).
  double com_error_horizontal_max_m = 0.0, com_error_vertical_max_m = 0.0;
  /// The controller's CoM model-error estimate at the end (telemetry com_offset_W), m.
  Eigen::Vector2d com_offset_end_W = Eigen::Vector2d::Zero();
  std::uint64_t com_offset_updating_cycles = 0;  ///< cycles the estimate updated (quasi-static)
  double com_drift_m = 0.0;        ///< stand: |CoM(end) - CoM(5 s)|, truth
  bool com_drift_measured = false; ///< the run reached 5 s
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
  /// Step-time percentiles from a fixed-size log histogram (bins 0.5 % wide: the median and
  /// p99.9 are within 0.25 % of the exact order statistic); the maximum is exact.
  double step_time_median_us = 0.0, step_time_p999_us = 0.0, step_time_max_us = 0.0;
  std::uint64_t cycles = 0;
  double push_impulse_Ns = 0.0;    ///< |push force| integrated over the cycles it was applied
  // The feet and the return to the set-point, from ground truth (issue 9's criteria)
  double sole_slip_max_m = 0.0;    ///< largest horizontal travel of a sole in contact from where it stood at the start
  double sole_tilt_max_rad = 0.0;  ///< largest tilt of a sole in contact (its z axis against W's z)
  bool com_recovery_judged = false;  ///< push: the run reached kComRecoveryS after the push
  double com_recovery_error_m = 0.0; ///< push: |true CoM - set-point| kComRecoveryS after the push
  /// The leg odometry's error at the end of the run: the soles' mean estimated position (mapped
  /// to W) against the true one, horizontal (a foot that slid and was trusted drags it along).
  double odometry_error_end_m = 0.0;
  std::uint64_t foot_moving_cycles = 0;  ///< cycles with kFlagFootMoving (contact_state.hpp)
  double push_bound_Ns = 0.0;      ///< push: the inverted-pendulum bound m omega d in the push direction
  /// Push: the angular impulse injected about the true CoM, sum over the push cycles of
  /// (p - c) x F dt (p the push point, c the CoM at the cycle's start; W, N m s).
  Eigen::Vector3d push_angular_impulse_Nms = Eigen::Vector3d::Zero();
  double push_point_height_m = 0.0;  ///< push: the push point's height at the push's first cycle, W
  double push_com_height_m = 0.0;    ///< push: the true CoM's height then, W
  // Contact other than the soles (ground truth; only with whole_body_contact can it happen)
  std::uint64_t non_sole_contact_cycles = 0;  ///< cycles with a body point on the ground
  int non_sole_contact_points_max = 0;
  double non_sole_contact_force_max_N = 0.0;  ///< largest |ground force on the non-sole points|
  std::string non_sole_contact_links;         ///< the links that touched, comma-separated
};

/// A push counts as survived only if (issue 9): no sole slides more than 5 mm, no sole tilts
/// more than 0.02 rad, no contact other than the soles, no safe mode, no fall, and the true
/// CoM is back within 5 mm of its set-point 3 s after the push. ("No other contact" can only
/// be violated with whole_body_contact: the default plant's contact is the soles only.)
inline constexpr double kMaxSoleSlipM = 5e-3, kMaxSoleTiltRad = 0.02, kComRecoveryM = 5e-3, kComRecoveryS = 3.0;
/// Why a push was not survived ("" if it was): the criteria, in one place.
std::string pushVerdict(const ScenarioResult& r);
inline bool pushSurvived(const ScenarioResult& r) { return pushVerdict(r).empty(); }
/// The push force's direction in W ("from the front" pushes towards -x).
Eigen::Vector3d pushDirectionVector(PushDirection d);
/// The push point at world height height_m vertically above link's origin, in the link's
/// frame, for the plant's current pose (the robot standing: --push-at BODY:HEIGHT).
Eigen::Vector3d pushOffsetAtHeight(const SimbodyPlant& plant, const std::string& link, double height_m);
/// The plant's sensor model of the options (sensor_noise's sigmas, sensor_latency_cycles,
/// sensor_profile, sensor_seed): the one wbc_sim and wbc_sim_bridge both use.
void configurePlantSensors(const ScenarioOptions& o, PlantConfig& pc);

/// Thrown by runScenario when the plant's URDF is rejected (invalid masses, inertias, ...) or
/// is not the robot compiled into the controller and no deliberate difference is declared.
class ModelMismatchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown by runScenario when the CSV log cannot be written, closed or renamed; what() names
/// the file and the reason (e.g. "No space left on device"). The partial file is removed.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs one scenario. Throws std::invalid_argument for bad options (before building anything),
/// ModelMismatchError, OutputError, std::runtime_error for a failed plant or controller.
ScenarioResult runScenario(const ScenarioOptions& options);

/// The scenario's duration: options.duration_s, or the script's default when it is 0.
double scenarioDuration(const ScenarioOptions& options);
/// What the scenario's script plans to do (cheap: builds no plant).
std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& options);
/// The shortest duration that contains every planned event (0 if none); `latest`, if given,
/// receives the event that needs it.
double minimumDuration(const ScenarioOptions& options, PlannedEvent* latest = nullptr);
/// Checks the options as runScenario does before it builds anything: ranges, and that the run
/// contains its planned events (unless partial_run). Throws std::invalid_argument naming the
/// field, e.g. "scenario option duration_s 1 s is too short for push: ...".
void checkOptions(const ScenarioOptions& options);

/// Default path of the robot model (the same URDF the core's generated header comes from).
std::string defaultUrdfPath();
/// The URDF the controller's compiled-in model was generated from at build time.
std::string controllerModelSource();
/// The plant's URDF against the controller's compiled-in model: every body's mass, CoM and
/// inertia, every joint's placement, axis and limits, every frame's placement and sole
/// rectangle, the names and the tree (relative tolerance 1e-9). Returns the differences as
/// text, empty if they are the same robot. Throws ModelMismatchError if the URDF is rejected
/// (the loader's strict checks: unreadable numbers, invalid masses or inertias, ...).
std::vector<std::string> compareWithControllerModel(const std::string& urdf_path);

}  // namespace wbc::sim
