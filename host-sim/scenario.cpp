#include "scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "sim_devices.hpp"
#include "simbody_plant.hpp"
#include "wbc/robots/toro_like_balance.hpp"

#ifndef WBC_TORO_URDF
#error "WBC_TORO_URDF must name models/toro_like.urdf"
#endif

namespace wbc::sim {

namespace tl = wbc::toro_like;
using Eigen::Vector3d;

const char* scenarioName(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kStand: return "stand";
    case ScenarioKind::kSway: return "sway";
    case ScenarioKind::kPush: return "push";
    case ScenarioKind::kSingleSupport: return "single";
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
  for (ScenarioKind k : {ScenarioKind::kStand, ScenarioKind::kSway, ScenarioKind::kPush, ScenarioKind::kSingleSupport})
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

std::string defaultUrdfPath() { return WBC_TORO_URDF; }

namespace {

double defaultDuration(ScenarioKind k) {
  switch (k) {
    case ScenarioKind::kStand: return 30.0;
    case ScenarioKind::kSway: return 12.0;
    case ScenarioKind::kPush: return 6.0;
    case ScenarioKind::kSingleSupport: return 9.0;
  }
  return 10.0;
}

/// The push: "from the front" pushes the robot backwards (-x), "from the left" to the right (-y).
Vector3d pushVector(PushDirection d) {
  switch (d) {
    case PushDirection::kFront: return Vector3d(-1, 0, 0);
    case PushDirection::kBack: return Vector3d(1, 0, 0);
    case PushDirection::kLeft: return Vector3d(0, -1, 0);
    case PushDirection::kRight: return Vector3d(0, 1, 0);
  }
  return Vector3d::Zero();
}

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

/// Sway reference y(t) = e(t) A sin(w t) with e a minimum-jerk fade-in over T_e: position,
/// velocity, acceleration (all zero at t = 0).
void swaySample(double t, double A, double f, double& y, double& v, double& a) {
  const double Te = 2.0, w = 2.0 * M_PI * f;
  double e = 1.0, de = 0.0, dde = 0.0;
  if (t < Te) {
    const double r = t / Te;
    e = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
    de = 30.0 * r * r * (1.0 - 2.0 * r + r * r) / Te;
    dde = 60.0 * r * (1.0 - 3.0 * r + 2.0 * r * r) / (Te * Te);
  }
  const double s = std::sin(w * t), c = std::cos(w * t);
  y = e * A * s;
  v = de * A * s + e * A * w * c;
  a = dde * A * s + 2.0 * de * A * w * c - e * A * w * w * s;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), p * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

ScenarioResult runScenario(const ScenarioOptions& o) {
  validate(o);
  const double duration = o.duration_s > 0.0 ? o.duration_s : defaultDuration(o.kind);

  PlantConfig pc;
  pc.urdf_path = o.urdf_path.empty() ? defaultUrdfPath() : o.urdf_path;
  pc.sensor_latency_cycles = o.sensor_latency_cycles;
  if (o.sensor_noise) {
    pc.joint_position_noise_rad = 1e-4;
    pc.joint_velocity_noise_rad_s = 5e-3;
    pc.joint_torque_noise_Nm = 0.2;
    pc.imu_orientation_noise_rad = 2e-3;
    pc.imu_gyro_noise_rad_s = 5e-3;
    pc.imu_accel_noise_m_s2 = 0.05;
    pc.ft_force_noise_N = 1.0;
    pc.ft_moment_noise_Nm = 0.1;
  }
  SimbodyPlant plant(pc);
  plant.reset(tl::standingPosture());

  // The controller's model comes from the header generated from the same URDF; the plant
  // was built from that URDF by Simbody's own code.
  static tl::Model model;
  static bool model_built = false;
  if (!model_built) {
    const ModelBuildResult r = tl::buildModel(model);
    if (!r.ok()) throw std::runtime_error("building the controller model failed");
    model_built = true;
  }
  auto controller = std::make_unique<tl::BalanceController>();
  tl::BalanceConfig config = tl::defaultBalanceConfig();
  config.feedforward_enabled = o.feedforward;
  if (o.tune_controller) o.tune_controller(config);
  const control::ConfigCheck check = controller->configure(model, config);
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

  // Evaluation-side bookkeeping: where the estimator's odometry frame sits in W (from the
  // truth sole positions against the estimator's anchors at activation). Not given to the
  // controller.
  GroundTruth truth = plant.truth();
  const Vector3d odom_to_world = 0.5 * (truth.sole_position_W[0] + truth.sole_position_W[1]) -
                                 0.5 * (controller->data().X_world_frame[tl::kLeftSole].translation +
                                        controller->data().X_world_frame[tl::kRightSole].translation);
  const Vector3d com0_desired = controller->telemetry().com_desired_W;
  const Vector3d right_sole0 = truth.sole_position_W[1];
  const Vector3d left_sole_odom = controller->data().X_world_frame[tl::kLeftSole].translation;

  std::ofstream csv;
  if (!o.csv_path.empty()) {
    csv.open(o.csv_path);
    if (!csv) throw std::invalid_argument("cannot write " + o.csv_path);
    csv << "t,com_x,com_y,com_z,com_des_x,com_des_y,com_des_z,com_est_x,com_est_y,com_est_z,"
           "fz_left,fz_right,cop_left_x,cop_left_y,cop_right_x,cop_right_y,"
           "cmd_fz_left,cmd_fz_right,cmd_cop_left_x,cmd_cop_left_y,cmd_cop_right_x,cmd_cop_right_y,"
           "qp_status,qp_iterations,flags,tau_l_knee,tau_r_knee,tau_l_ankle_pitch,tau_r_ankle_pitch,"
           "tau_l_hip_roll,tau_r_hip_roll,tau_torso_yaw,tilt,push_force,step_us,qd_max,qd_max_joint\n";
  }

  ScenarioResult res;
  res.kind = o.kind;
  res.duration_s = duration;
  const std::uint64_t period_ns = plant.controlPeriodNs();
  const auto cycles = static_cast<std::uint64_t>(std::llround(duration / plant.config().control_period_s));
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(cycles));
  double err_sq = 0.0;
  std::uint64_t err_n = 0;
  Vector3d com_at_5s = Vector3d::Zero();
  bool have_5s = false;
  res.evaluation_start_s = o.kind == ScenarioKind::kStand ? 2.0 : (o.kind == ScenarioKind::kSway ? 4.0 : duration);
  const Vector3d push_dir = pushVector(o.push_direction);
  const double sway_y0 = com0_desired.y();
  double next_progress = 1.0;
  const auto wall0 = std::chrono::steady_clock::now();
  tl::Command cmd;
  ControllerStatus status;

  for (std::uint64_t k = 0; k < cycles; ++k) {
    const double t = static_cast<double>(k) * plant.config().control_period_s;
    if (k > 0) readSensors();
    // ---- the scenario's script (planner-side commands and the environment) ----
    double push = 0.0;
    switch (o.kind) {
      case ScenarioKind::kStand: break;
      case ScenarioKind::kSway: {
        double y, v, a;
        swaySample(t, o.sway_amplitude_m, o.sway_frequency_Hz, y, v, a);
        controller->setComTrajectory(Eigen::Vector3d(com0_desired.x(), sway_y0 + y, com0_desired.z()),
                                     Eigen::Vector3d(0, v, 0), Eigen::Vector3d(0, a, 0));
        break;
      }
      case ScenarioKind::kPush:
        if (t >= o.push_start_s && t < o.push_start_s + o.push_duration_s) push = o.push_force_N;
        plant.setExternalForce(push * push_dir);
        break;
      case ScenarioKind::kSingleSupport:
        // Shift the CoM over the left sole (2 s), unload the right foot (0.5 s), lift it 5 cm (1 s).
        if (k == 1000) controller->setComSetpoint(Eigen::Vector3d(left_sole_odom.x() + 0.01, left_sole_odom.y() - 0.01, com0_desired.z()), 2.0);
        if (k == 3500) controller->requestLiftOff(tl::kEeRightFoot, 0.5);
        if (k == 4200) controller->moveEndEffector(tl::kEeRightFoot, Eigen::Vector3d(0, 0, 0.05), 1.0);
        break;
    }
    // ---- one control step: the core, timed ----
    const auto s0 = std::chrono::steady_clock::now();
    (void)controller->step(*snapshot, cmd, status);
    const auto s1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(s1 - s0).count();
    step_us.push_back(us);
    if (bus.write(cmd) != hal::HalStatus::kOk) throw std::runtime_error("simulated HAL write failed");
    clock.sleepUntilNs(static_cast<std::uint64_t>(k + 1) * period_ns);  // ZOH: the plant advances one period

    // ---- evaluation (ground truth) ----
    truth = plant.truth();
    const auto& tel = controller->telemetry();
    const Vector3d des_W = tel.com_desired_W + odom_to_world;
    const Vector3d est_W = tel.com_W + odom_to_world;
    const double tn = t + plant.config().control_period_s;
    const Matrix3 R = truth.base_orientation_W.toRotationMatrix();
    const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
    if (truth.base_position_W.z() < 0.55 || tilt > 0.5) res.fell = true;
    if (controller->safeMode()) res.safe_mode = res.fell = true;
    if (tn >= res.evaluation_start_s) {
      const double e = (o.kind == ScenarioKind::kSway) ? std::abs(truth.com_W.y() - des_W.y()) : (truth.com_W - des_W).norm();
      err_sq += e * e;
      ++err_n;
      res.com_error_max_m = std::max(res.com_error_max_m, e);
      res.estimator_error_max_m = std::max(res.estimator_error_max_m, (est_W - truth.com_W).norm());
    }
    if (!have_5s && tn >= 5.0) {
      com_at_5s = truth.com_W;
      have_5s = true;
    }
    res.qp_iterations_max = std::max(res.qp_iterations_max, tel.qp_iterations);
    if (tel.qp_status != qp::QpStatus::kOptimal) ++res.qp_not_optimal_cycles;
    if (tel.flags & control::kFlagWrenchResidual) ++res.wrench_residual_cycles;
    if (tel.flags & control::kFlagTorqueLimited) ++res.torque_limited_cycles;
    if (csv.is_open() && k % static_cast<std::uint64_t>(o.log_every) == 0) {
      Eigen::Index qd_joint = 0;
      csv << tn << ',' << truth.com_W.x() << ',' << truth.com_W.y() << ',' << truth.com_W.z() << ',' << des_W.x() << ','
          << des_W.y() << ',' << des_W.z() << ',' << est_W.x() << ',' << est_W.y() << ',' << est_W.z() << ','
          << truth.foot_wrench_W[0][2] << ',' << truth.foot_wrench_W[1][2] << ',' << truth.foot_cop_W[0].x() << ','
          << truth.foot_cop_W[0].y() << ',' << truth.foot_cop_W[1].x() << ',' << truth.foot_cop_W[1].y() << ','
          << tel.wrench_W[tl::kEeLeftFoot][2] << ',' << tel.wrench_W[tl::kEeRightFoot][2] << ','
          << tel.cop_sole[tl::kEeLeftFoot].x() << ',' << tel.cop_sole[tl::kEeLeftFoot].y() << ','
          << tel.cop_sole[tl::kEeRightFoot].x() << ',' << tel.cop_sole[tl::kEeRightFoot].y() << ','
          << static_cast<int>(tel.qp_status) << ',' << tel.qp_iterations << ',' << tel.flags << ','
          << cmd.torque_Nm[3] << ',' << cmd.torque_Nm[9] << ',' << cmd.torque_Nm[4] << ',' << cmd.torque_Nm[10] << ','
          << cmd.torque_Nm[1] << ',' << cmd.torque_Nm[7] << ',' << cmd.torque_Nm[12] << ',' << tilt << ',' << push << ','
          << us << ',' << truth.joint_velocity_rad_s.cwiseAbs().maxCoeff(&qd_joint) << ',' << qd_joint << '\n';
    }
    if (o.progress && tn >= next_progress) {
      o.progress(tn, duration);
      next_progress += 1.0;
    }
    if (res.fell && o.kind != ScenarioKind::kStand) {
      // Keep going a little for the log, then stop: the outcome is known.
      if (tn > res.evaluation_start_s + 0.5 || o.kind == ScenarioKind::kPush) break;
    }
  }
  const auto wall1 = std::chrono::steady_clock::now();
  res.cycles = step_us.size();
  res.wall_time_s = std::chrono::duration<double>(wall1 - wall0).count();
  res.real_time_factor = static_cast<double>(res.cycles) * plant.config().control_period_s / res.wall_time_s;
  res.com_error_rms_m = err_n ? std::sqrt(err_sq / static_cast<double>(err_n)) : 0.0;
  res.com_drift_m = have_5s ? (truth.com_W - com_at_5s).norm() : 0.0;
  res.lifted_foot_height_m = truth.sole_position_W[1].z() - right_sole0.z();
  const double fz = truth.foot_wrench_W[0][2] + truth.foot_wrench_W[1][2];
  res.stance_load_fraction = fz > 1.0 ? truth.foot_wrench_W[0][2] / fz : 0.0;
  res.step_time_median_us = percentile(step_us, 0.5);
  res.step_time_p999_us = percentile(step_us, 0.999);
  res.step_time_max_us = step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end());
  return res;
}

}  // namespace wbc::sim
