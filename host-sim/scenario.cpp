// The scenario runner: builds the plant and the core controller, closes the loop at 1 kHz
// with zero-order hold through the HAL devices, lets the scenario's script command and judge,
// and writes the CSV log.
#include "scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "scenario_script.hpp"
#include "sim_devices.hpp"
#include "simbody_plant.hpp"

#ifndef WBC_TORO_URDF
#error "WBC_TORO_URDF must name models/toro_like.urdf"
#endif

namespace wbc::sim {

namespace {

constexpr ScenarioKind kAllKinds[] = {ScenarioKind::kStand, ScenarioKind::kSway,  ScenarioKind::kPush,
                                      ScenarioKind::kSingleSupport, ScenarioKind::kGrasp, ScenarioKind::kExpA,
                                      ScenarioKind::kExpB,  ScenarioKind::kExpC,  ScenarioKind::kSweep,
                                      ScenarioKind::kCombined};

void validate(const ScenarioOptions& o) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("scenario option " + what); };
  if (!(o.duration_s >= 0.0) || !std::isfinite(o.duration_s)) bad("duration_s must be >= 0 (0 = default)");
  if (!(o.sway_amplitude_m >= 0.0 && o.sway_amplitude_m <= 0.2)) bad("sway_amplitude_m must be in [0, 0.2] m");
  if (!(o.sway_frequency_Hz > 0.0 && o.sway_frequency_Hz <= 5.0)) bad("sway_frequency_Hz must be in (0, 5] Hz");
  if (!(o.push_force_N >= 0.0 && o.push_force_N <= 5000.0)) bad("push_force_N must be in [0, 5000] N");
  if (!(o.push_duration_s > 0.0 && o.push_duration_s <= 2.0)) bad("push_duration_s must be in (0, 2] s");
  if (!(o.push_start_s >= 0.5) || !std::isfinite(o.push_start_s)) bad("push_start_s must be >= 0.5 s");
  if (o.sensor_latency_cycles < 0 || o.sensor_latency_cycles > 50) bad("sensor_latency_cycles must be in [0, 50]");
  if (o.log_every < 1) bad("log_every must be >= 1");
}

void configureSensors(const ScenarioOptions& o, PlantConfig& pc) {
  pc.sensor_latency_cycles = o.sensor_latency_cycles;
  if (!o.sensor_noise) return;
  pc.joint_position_noise_rad = 1e-4;
  pc.joint_velocity_noise_rad_s = 5e-3;
  pc.joint_torque_noise_Nm = 0.2;
  pc.imu_orientation_noise_rad = 2e-3;
  pc.imu_gyro_noise_rad_s = 5e-3;
  pc.imu_accel_noise_m_s2 = 0.05;
  pc.ft_force_noise_N = 1.0;
  pc.ft_moment_noise_Nm = 0.1;
}

const tl::Model& controllerModel() {
  // The controller's model comes from the header generated from the same URDF; the plant
  // was built from that URDF by Simbody's own code.
  static tl::Model model;
  static bool built = false;
  if (!built) {
    if (!tl::buildModel(model).ok()) throw std::runtime_error("building the controller model failed");
    built = true;
  }
  return model;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), p * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// The CSV log: one row every log_every cycles, truth and the controller's view side by side.
class CsvLog {
 public:
  explicit CsvLog(const std::string& path) {
    if (path.empty()) return;
    f_.open(path);
    if (!f_) throw std::invalid_argument("cannot write " + path);
    f_ << "t,com_x,com_y,com_z,com_des_x,com_des_y,com_des_z,com_est_x,com_est_y,com_est_z,"
          "fz_left,fz_right,cop_left_x,cop_left_y,cop_right_x,cop_right_y,"
          "cmd_fz_left,cmd_fz_right,cmd_cop_left_x,cmd_cop_left_y,cmd_cop_right_x,cmd_cop_right_y,"
          "qp_status,qp_iterations,flags,tau_l_knee,tau_r_knee,tau_l_ankle_pitch,tau_r_ankle_pitch,"
          "tau_l_hip_roll,tau_r_hip_roll,tau_torso_yaw,tilt,push_force,step_us,qd_max,qd_max_joint,"
          "obj_x,obj_y,obj_z,obj_des_x,obj_des_y,obj_des_z,obj_est_x,obj_est_y,obj_est_z,obj_err,"
          "hand_fz_right,hand_fz_left,cmd_hand_fz_right,cmd_hand_fz_left,gamma,dual_arm_phase,slip_right,slip_left,"
          "q_r_shoulder_pitch,q_r_shoulder_roll,q_r_shoulder_yaw,q_r_elbow,q_r_wrist_roll,q_r_wrist_pitch\n";
  }
  bool open() const { return f_.is_open(); }
  void row(double t, const ScenarioContext& ctx, const tl::Command& cmd, double step_us, double tilt,
           const ObjectLogRow& obj) {
    const GroundTruth& g = ctx.truth;
    const auto& tel = ctx.controller.telemetry();
    const Eigen::Vector3d des = ctx.toWorld(tel.com_desired_W), est = ctx.toWorld(tel.com_W);
    Eigen::Index qd_joint = 0;
    const double qd_max = g.joint_velocity_rad_s.cwiseAbs().maxCoeff(&qd_joint);
    f_ << t << ',' << g.com_W.x() << ',' << g.com_W.y() << ',' << g.com_W.z() << ',' << des.x() << ',' << des.y() << ','
       << des.z() << ',' << est.x() << ',' << est.y() << ',' << est.z() << ',' << g.foot_wrench_W[0][2] << ','
       << g.foot_wrench_W[1][2] << ',' << g.foot_cop_W[0].x() << ',' << g.foot_cop_W[0].y() << ',' << g.foot_cop_W[1].x()
       << ',' << g.foot_cop_W[1].y() << ',' << tel.wrench_W[tl::kEeLeftFoot][2] << ',' << tel.wrench_W[tl::kEeRightFoot][2]
       << ',' << tel.cop_sole[tl::kEeLeftFoot].x() << ',' << tel.cop_sole[tl::kEeLeftFoot].y() << ','
       << tel.cop_sole[tl::kEeRightFoot].x() << ',' << tel.cop_sole[tl::kEeRightFoot].y() << ','
       << static_cast<int>(tel.qp_status) << ',' << tel.qp_iterations << ',' << tel.flags << ',' << cmd.torque_Nm[3] << ','
       << cmd.torque_Nm[9] << ',' << cmd.torque_Nm[4] << ',' << cmd.torque_Nm[10] << ',' << cmd.torque_Nm[1] << ','
       << cmd.torque_Nm[7] << ',' << cmd.torque_Nm[12] << ',' << tilt << ',' << ctx.push_force_N << ',' << step_us << ','
       << qd_max << ',' << qd_joint << ',' << obj.position_W.x() << ',' << obj.position_W.y() << ',' << obj.position_W.z()
       << ',' << obj.desired_W.x() << ',' << obj.desired_W.y() << ',' << obj.desired_W.z() << ',' << obj.estimate_W.x()
       << ',' << obj.estimate_W.y() << ',' << obj.estimate_W.z() << ',' << obj.error_m << ',' << obj.hand_fz_right_N
       << ',' << obj.hand_fz_left_N << ',' << obj.cmd_hand_fz_right_N << ',' << obj.cmd_hand_fz_left_N << ','
       << obj.gamma << ',' << obj.phase << ',' << obj.slip_right_m << ',' << obj.slip_left_m;
    for (int j = 13; j < 19; ++j) f_ << ',' << g.joint_position_rad[j];
    f_ << '\n';
  }

 private:
  std::ofstream f_;
};

}  // namespace

const char* scenarioName(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kStand: return "stand";
    case ScenarioKind::kSway: return "sway";
    case ScenarioKind::kPush: return "push";
    case ScenarioKind::kSingleSupport: return "single";
    case ScenarioKind::kGrasp: return "grasp";
    case ScenarioKind::kExpA: return "exp_a";
    case ScenarioKind::kExpB: return "exp_b";
    case ScenarioKind::kExpC: return "exp_c";
    case ScenarioKind::kSweep: return "sweep";
    case ScenarioKind::kCombined: return "combined";
  }
  return "?";
}

const char* pushDirectionName(PushDirection d) {
  switch (d) {
    case PushDirection::kFront: return "front";
    case PushDirection::kBack: return "back";
    case PushDirection::kLeft: return "left";
    case PushDirection::kRight: return "right";
  }
  return "?";
}

bool parseScenario(const std::string& text, ScenarioKind& out) {
  for (ScenarioKind k : kAllKinds)
    if (text == scenarioName(k)) {
      out = k;
      return true;
    }
  return false;
}

bool parsePushDirection(const std::string& text, PushDirection& out) {
  for (PushDirection d : {PushDirection::kFront, PushDirection::kBack, PushDirection::kLeft, PushDirection::kRight})
    if (text == pushDirectionName(d)) {
      out = d;
      return true;
    }
  return false;
}

bool isDualArm(ScenarioKind kind) {
  return kind == ScenarioKind::kGrasp || kind == ScenarioKind::kExpA || kind == ScenarioKind::kExpB ||
         kind == ScenarioKind::kExpC || kind == ScenarioKind::kSweep || kind == ScenarioKind::kCombined;
}

std::string defaultUrdfPath() { return WBC_TORO_URDF; }

ScenarioResult runScenario(const ScenarioOptions& o) {
  validate(o);
  std::unique_ptr<ScenarioScript> script = isDualArm(o.kind) ? makeDualArmScript(o) : makeBalanceScript(o);
  if (!script) throw std::invalid_argument("scenario option kind: unknown scenario");
  const double duration = o.duration_s > 0.0 ? o.duration_s : script->defaultDuration();

  PlantConfig pc;
  pc.urdf_path = o.urdf_path.empty() ? defaultUrdfPath() : o.urdf_path;
  configureSensors(o, pc);
  script->configurePlant(pc);
  SimbodyPlant plant(pc);
  plant.reset(script->initialPosture());

  auto controller = std::make_unique<tl::BalanceController>();
  tl::BalanceConfig config = tl::defaultBalanceConfig();
  config.feedforward_enabled = o.feedforward;
  script->configureController(config);
  if (o.tune_controller) o.tune_controller(config);
  const control::ConfigCheck check = controller->configure(controllerModel(), config);
  if (!check.ok()) throw std::runtime_error(std::string("controller configuration: ") + control::describe(check.error));

  SimJointBus bus(plant);
  SimImu imu(plant);
  SimFootForceTorque feet(plant);
  SimClock clock(plant);
  for (hal::LifecycleComponent* c : {static_cast<hal::LifecycleComponent*>(&bus), static_cast<hal::LifecycleComponent*>(&imu),
                                     static_cast<hal::LifecycleComponent*>(&feet)}) {
    if (c->configure() != hal::HalStatus::kOk || c->activate() != hal::HalStatus::kOk)
      throw std::runtime_error("simulated HAL device failed to activate");
  }
  auto snapshot = std::make_unique<tl::Snapshot>();
  const auto readSensors = [&]() {
    if (bus.read(snapshot->joints) != hal::HalStatus::kOk || imu.read(snapshot->imu) != hal::HalStatus::kOk ||
        feet.read(snapshot->force_torque) != hal::HalStatus::kOk)
      throw std::runtime_error("simulated HAL read failed");
    snapshot->timestamp_ns = clock.nowNs();
    snapshot->sequence = static_cast<std::uint32_t>(plant.stats().steps);
  };
  readSensors();
  const Status act = controller->activate(*snapshot);
  if (act != Status::kOk) throw std::runtime_error(std::string("controller activation: ") + describe(act));

  ScenarioResult res;
  res.kind = o.kind;
  res.duration_s = duration;
  ScenarioContext ctx(o, plant, *controller, res);
  ctx.duration_s = duration;
  ctx.truth = plant.truth();
  // Evaluation-side bookkeeping: where the estimator's odometry frame sits in W (from the
  // truth sole positions against the estimator's anchors at activation). Not given to the
  // controller.
  ctx.odom_to_world = 0.5 * (ctx.truth.sole_position_W[0] + ctx.truth.sole_position_W[1]) -
                      0.5 * (controller->data().X_world_frame[tl::kLeftSole].translation +
                             controller->data().X_world_frame[tl::kRightSole].translation);
  ctx.com0_desired = controller->telemetry().com_desired_W;
  script->start(ctx);

  CsvLog csv(o.csv_path);
  const double dt = plant.config().control_period_s;
  const std::uint64_t period_ns = plant.controlPeriodNs();
  const auto cycles = static_cast<std::uint64_t>(std::llround(duration / dt));
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(cycles));
  double err_sq = 0.0;
  std::uint64_t err_n = 0;
  Eigen::Vector3d com_at_5s = Eigen::Vector3d::Zero();
  bool have_5s = false;
  res.evaluation_start_s = script->evaluationStart(duration);
  double next_progress = 1.0;
  const auto wall0 = std::chrono::steady_clock::now();
  tl::Command cmd;
  ControllerStatus status;

  for (std::uint64_t k = 0; k < cycles; ++k) {
    ctx.t = static_cast<double>(k) * dt;
    if (k > 0) readSensors();
    ctx.push_force_N = 0.0;
    script->command(ctx);  // the planner's commands and the environment
    // ---- one control step: the core, timed ----
    const auto s0 = std::chrono::steady_clock::now();
    (void)controller->step(*snapshot, cmd, status);
    const auto s1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(s1 - s0).count();
    step_us.push_back(us);
    if (bus.write(cmd) != hal::HalStatus::kOk) throw std::runtime_error("simulated HAL write failed");
    clock.sleepUntilNs((k + 1) * period_ns);  // ZOH: the plant advances one period

    // ---- evaluation (ground truth) ----
    ctx.truth = plant.truth();
    ctx.t = static_cast<double>(k + 1) * dt;
    const auto& tel = controller->telemetry();
    const Eigen::Vector3d des_W = ctx.toWorld(tel.com_desired_W);
    const Eigen::Vector3d est_W = ctx.toWorld(tel.com_W);
    const Matrix3 R = ctx.truth.base_orientation_W.toRotationMatrix();
    const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
    if (ctx.truth.base_position_W.z() < 0.55 || tilt > 0.5) res.fell = true;
    if (controller->safeMode()) res.safe_mode = res.fell = true;
    if (ctx.t >= res.evaluation_start_s) {
      const double e = script->comError(ctx.truth.com_W, des_W);
      err_sq += e * e;
      ++err_n;
      res.com_error_max_m = std::max(res.com_error_max_m, e);
      res.estimator_error_max_m = std::max(res.estimator_error_max_m, (est_W - ctx.truth.com_W).norm());
    }
    if (!have_5s && ctx.t >= 5.0) {
      com_at_5s = ctx.truth.com_W;
      have_5s = true;
    }
    script->evaluate(ctx);
    res.qp_iterations_max = std::max(res.qp_iterations_max, tel.qp_iterations);
    if (tel.qp_status != qp::QpStatus::kOptimal) ++res.qp_not_optimal_cycles;
    if (tel.flags & control::kFlagWrenchResidual) ++res.wrench_residual_cycles;
    if (tel.flags & control::kFlagTorqueLimited) ++res.torque_limited_cycles;
    if (csv.open() && k % static_cast<std::uint64_t>(o.log_every) == 0) csv.row(ctx.t, ctx, cmd, us, tilt, script->objectLog(ctx));
    if (o.progress && ctx.t >= next_progress) {
      o.progress(ctx.t, duration);
      next_progress += 1.0;
    }
    if (res.fell && script->stopAfterFall(ctx.t, res.evaluation_start_s)) break;
  }
  const auto wall1 = std::chrono::steady_clock::now();
  res.cycles = step_us.size();
  res.wall_time_s = std::chrono::duration<double>(wall1 - wall0).count();
  res.real_time_factor = static_cast<double>(res.cycles) * dt / res.wall_time_s;
  res.com_error_rms_m = err_n ? std::sqrt(err_sq / static_cast<double>(err_n)) : 0.0;
  res.com_drift_m = have_5s ? (ctx.truth.com_W - com_at_5s).norm() : 0.0;
  script->finish(ctx);
  res.step_time_median_us = percentile(step_us, 0.5);
  res.step_time_p999_us = percentile(step_us, 0.999);
  res.step_time_max_us = step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end());
  return res;
}

}  // namespace wbc::sim
