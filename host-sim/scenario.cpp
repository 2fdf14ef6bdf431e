// The scenario runner: checks the options and the plant's robot, builds the plant and the
// core controller, closes the loop at 1 kHz with zero-order hold through the HAL devices, lets
// the scenario's script command and judge, and writes the CSV log.
#include "scenario.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "scenario_script.hpp"
#include "sim_devices.hpp"
#include "simbody_plant.hpp"
#include "simbody_robot.hpp"
#include "urdf_loader.hpp"
#include <urdf_model/model.h>

#ifndef WBC_TORO_URDF
#error "WBC_TORO_URDF must name models/toro_like.urdf"
#endif

namespace wbc::sim {

namespace {

constexpr ScenarioKind kAllKinds[] = {ScenarioKind::kStand, ScenarioKind::kSway,  ScenarioKind::kPush,
                                      ScenarioKind::kSingleSupport, ScenarioKind::kGrasp, ScenarioKind::kExpA,
                                      ScenarioKind::kExpB,  ScenarioKind::kExpC,  ScenarioKind::kSweep,
                                      ScenarioKind::kCombined};

/// The control period every script runs at (PlantConfig's default; no script changes it).
const double kControlPeriodS = PlantConfig{}.control_period_s;

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g s", s);
  return b;
}

void validate(const ScenarioOptions& o) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("scenario option " + what); };
  if (!(o.duration_s >= 0.0) || !std::isfinite(o.duration_s)) bad("duration_s must be >= 0 (0 = default)");
  if (o.duration_s > 0.0 && o.duration_s < kControlPeriodS)
    bad("duration_s " + seconds(o.duration_s) + " is shorter than one control period (" + seconds(kControlPeriodS) + ")");
  if (o.duration_s > kMaxDurationS) bad("duration_s " + seconds(o.duration_s) + " is longer than the maximum " + seconds(kMaxDurationS));
  if (!(o.sway_amplitude_m >= 0.0 && o.sway_amplitude_m <= 0.2)) bad("sway_amplitude_m must be in [0, 0.2] m");
  if (!(o.sway_frequency_Hz > 0.0 && o.sway_frequency_Hz <= 5.0)) bad("sway_frequency_Hz must be in (0, 5] Hz");
  if (!(o.push_force_N >= 0.0 && o.push_force_N <= 5000.0)) bad("push_force_N must be in [0, 5000] N");
  if (!(o.push_duration_s > 0.0 && o.push_duration_s <= 2.0)) bad("push_duration_s must be in (0, 2] s");
  if (o.push_duration_s < kControlPeriodS)
    bad("push_duration_s " + seconds(o.push_duration_s) + " is shorter than one control period (" + seconds(kControlPeriodS) + ")");
  if (!(o.push_start_s >= 0.5) || !std::isfinite(o.push_start_s) || o.push_start_s > kMaxDurationS)
    bad("push_start_s must be in [0.5, " + seconds(kMaxDurationS) + "]");
  if (o.push2_start_s != 0.0 && !(o.push2_start_s >= o.push_start_s + o.push_duration_s && o.push2_start_s <= kMaxDurationS))
    bad("push2_start_s must be 0 (none) or in [the first push's end, " + seconds(kMaxDurationS) + "]");
  if (o.sensor_latency_cycles < 0 || o.sensor_latency_cycles > 50) bad("sensor_latency_cycles must be in [0, 50]");
  if (!o.push_offset_link_m.allFinite() || o.push_offset_link_m.norm() > 2.0) bad("push_offset_link_m must be finite, at most 2 m long");
  if (!std::isnan(o.push_height_m) && !(o.push_height_m >= 0.0 && o.push_height_m <= 3.0))
    bad("push_height_m must be NaN (use push_offset_link_m) or in [0, 3] m");
  if (o.push_body.empty()) bad("push_body is empty (a link of the URDF, e.g. pelvis or torso)");
  if (o.push_body != "pelvis") {  // the plant's URDF must have it (the plant itself needs the pelvis)
    const std::string path = o.urdf_path.empty() ? defaultUrdfPath() : o.urdf_path;
    bool has = false;
    try {
      has = tools::readUrdfFile(path).urdfdomModel()->getLink(o.push_body) != nullptr;
    } catch (const std::exception&) {
      has = true;  // an unreadable URDF is reported by the model check, with its reason
    }
    if (!has) bad("push_body '" + o.push_body + "': the URDF " + path + " has no link of that name");
  }
  if (o.log_every < 1 || o.log_every > 1000000) bad("log_every must be in [1, 1000000]");
  try {
    validateSensorProfile(o.sensor_profile);
  } catch (const std::invalid_argument& e) {
    bad(std::string("sensor_profile: ") + e.what());
  }
  try {
    validateModelErrorProfile(o.model_error);
  } catch (const std::invalid_argument& e) {
    bad(std::string("model_error: ") + e.what());
  }
}

std::unique_ptr<ScenarioScript> makeScript(const ScenarioOptions& o) {
  std::unique_ptr<ScenarioScript> script = isDualArm(o.kind) ? makeDualArmScript(o) : makeBalanceScript(o);
  if (!script) throw std::invalid_argument("scenario option kind: unknown scenario");
  return script;
}

/// The duration an event needs: the cycle at its time (an instant), or every cycle of its window.
double neededDuration(const PlannedEvent& e) { return e.until_s > e.at_s ? e.until_s : e.at_s + kControlPeriodS; }

void checkPlannedEvents(const ScenarioOptions& o, const ScenarioScript& script) {
  if (o.partial_run) return;
  const double duration = o.duration_s > 0.0 ? o.duration_s : script.defaultDuration();
  const auto cycles = static_cast<double>(std::llround(duration / kControlPeriodS));
  for (const PlannedEvent& e : script.plannedEvents(o)) {
    const double need = neededDuration(e);
    if (cycles * kControlPeriodS >= need - 1e-9) continue;
    PlannedEvent latest;
    const double minimum = minimumDuration(o, &latest);
    std::string when = e.until_s > e.at_s ? "from " + seconds(e.at_s) + " to " + seconds(e.until_s) : "at " + seconds(e.at_s);
    throw std::invalid_argument("scenario option duration_s " + seconds(duration) + " is too short for " +
                                scenarioName(o.kind) + ": its planned event '" + e.what + "' (" + when +
                                ") would not happen; the run needs duration_s >= " + seconds(minimum) +
                                (latest.option.empty() ? std::string() : " (or a smaller " + latest.option + ")"));
  }
}

// ---- the plant's robot against the controller's ---------------------------------------------

const tl::Model& controllerModel();

std::string vec(const Vector3& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
  return b;
}
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max({1.0, std::abs(a), std::abs(b)}); }
bool same(const Vector3& a, const Vector3& b) {
  for (int i = 0; i < 3; ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}
bool same(const Matrix3& a, const Matrix3& b) {
  for (int i = 0; i < 9; ++i)
    if (!same(a.data()[i], b.data()[i])) return false;
  return true;
}

/// The differences between two Models of the robot, as text ("in the plant's URDF" first).
std::vector<std::string> compareModels(const tl::Model& p, const tl::Model& c) {
  std::vector<std::string> d;
  const auto differ = [&](const std::string& what, const std::string& plant, const std::string& controller) {
    d.push_back(what + ": " + plant + " in the plant's URDF, " + controller + " in the controller's model");
  };
  if (std::strcmp(p.robot_name.text, c.robot_name.text) != 0)
    differ("robot name", std::string("'") + p.robot_name.text + "'", std::string("'") + c.robot_name.text + "'");
  for (int b = 0; b < tl::Model::kNumBodies; ++b) {
    const std::string body = std::string("body '") + c.body_names[b].text + "'";
    if (std::strcmp(p.body_names[b].text, c.body_names[b].text) != 0)
      differ("body " + std::to_string(b) + " link", std::string("'") + p.body_names[b].text + "'", std::string("'") + c.body_names[b].text + "'");
    if (p.parent[b] != c.parent[b]) differ(body + " parent body", std::to_string(p.parent[b]), std::to_string(c.parent[b]));
    const BodyInertia &ip = p.inertia[b], &ic = c.inertia[b];
    if (!same(ip.mass_kg, ic.mass_kg)) differ(body + " mass", num(ip.mass_kg) + " kg", num(ic.mass_kg) + " kg");
    if (!same(ip.com, ic.com)) differ(body + " centre of mass", vec(ip.com) + " m", vec(ic.com) + " m");
    if (!same(ip.inertia_com, ic.inertia_com))
      differ(body + " inertia (diagonal)", vec(ip.inertia_com.diagonal()) + " kg m^2", vec(ic.inertia_com.diagonal()) + " kg m^2");
    if (b == 0) continue;
    const std::string joint = std::string("joint '") + c.joint_names[b - 1].text + "'";
    if (std::strcmp(p.joint_names[b - 1].text, c.joint_names[b - 1].text) != 0)
      differ("joint " + std::to_string(b - 1), std::string("'") + p.joint_names[b - 1].text + "'", "'" + joint + "'");
    if (!same(p.X_parent_joint[b].translation, c.X_parent_joint[b].translation))
      differ(joint + " origin xyz", vec(p.X_parent_joint[b].translation) + " m", vec(c.X_parent_joint[b].translation) + " m");
    if (!same(p.X_parent_joint[b].rotation, c.X_parent_joint[b].rotation)) differ(joint + " origin rotation", "one", "another");
    if (!same(p.joint_axis[b], c.joint_axis[b])) differ(joint + " axis", vec(p.joint_axis[b]), vec(c.joint_axis[b]));
    const JointLimits &lp = p.limits[b - 1], &lc = c.limits[b - 1];
    if (!same(lp.position_min_rad, lc.position_min_rad) || !same(lp.position_max_rad, lc.position_max_rad))
      differ(joint + " position limits", "[" + num(lp.position_min_rad) + ", " + num(lp.position_max_rad) + "] rad",
             "[" + num(lc.position_min_rad) + ", " + num(lc.position_max_rad) + "] rad");
    if (!same(lp.velocity_max_rad_s, lc.velocity_max_rad_s))
      differ(joint + " velocity limit", num(lp.velocity_max_rad_s) + " rad/s", num(lc.velocity_max_rad_s) + " rad/s");
    if (!same(lp.torque_max_Nm, lc.torque_max_Nm)) differ(joint + " effort limit", num(lp.torque_max_Nm) + " N m", num(lc.torque_max_Nm) + " N m");
  }
  for (int f = 0; f < tl::Model::kNumFrames; ++f) {
    const Frame &fp = p.frames[f], &fc = c.frames[f];
    const std::string frame = std::string("frame '") + fc.name.text + "'";
    if (std::strcmp(fp.name.text, fc.name.text) != 0) differ("frame " + std::to_string(f), std::string("'") + fp.name.text + "'", "'" + frame + "'");
    if (fp.body != fc.body) differ(frame + " body", std::to_string(fp.body), std::to_string(fc.body));
    if (!same(fp.X_body_frame.translation, fc.X_body_frame.translation))
      differ(frame + " placement", vec(fp.X_body_frame.translation) + " m", vec(fc.X_body_frame.translation) + " m");
    if (!same(fp.X_body_frame.rotation, fc.X_body_frame.rotation)) differ(frame + " orientation", "one", "another");
    if (fp.has_rectangle != fc.has_rectangle || !same(fp.rectangle_length_m, fc.rectangle_length_m) ||
        !same(fp.rectangle_width_m, fc.rectangle_width_m))
      differ(frame + " sole rectangle", num(fp.rectangle_length_m) + " x " + num(fp.rectangle_width_m) + " m",
             num(fc.rectangle_length_m) + " x " + num(fc.rectangle_width_m) + " m");
  }
  if (d.empty() && !same(p.total_mass_kg, c.total_mass_kg))
    differ("total mass", num(p.total_mass_kg) + " kg", num(c.total_mass_kg) + " kg");
  return d;
}

/// Step times, us, in a fixed-size histogram: bins 0.5 % wide from 0.01 us to 10 s (about 4200
/// bins, 33 kB), whatever the duration. A percentile is its bin's geometric centre, clamped to
/// the observed range.
class StepTimeHistogram {
 public:
  StepTimeHistogram() : bins_(static_cast<std::size_t>(std::ceil(std::log(kHigh / kLow) / std::log(kRatio))) + 2, 0) {}
  void add(double us) {
    ++n_;
    min_ = n_ == 1 ? us : std::min(min_, us);
    max_ = n_ == 1 ? us : std::max(max_, us);
    std::size_t i = 0;
    if (us >= kHigh) {
      i = bins_.size() - 1;
    } else if (us > kLow) {
      i = 1 + static_cast<std::size_t>(std::log(us / kLow) / std::log(kRatio));
      i = std::min(i, bins_.size() - 2);
    }
    ++bins_[i];
  }
  std::uint64_t count() const { return n_; }
  double max() const { return n_ ? max_ : 0.0; }
  /// The k-th smallest sample (k = floor(p (n - 1))), to the bin's width.
  double percentile(double p) const {
    if (n_ == 0) return 0.0;
    const auto k = static_cast<std::uint64_t>(std::floor(p * static_cast<double>(n_ - 1)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen > k) {
        double v = kLow;
        if (i == bins_.size() - 1) v = kHigh;
        else if (i > 0) v = kLow * std::pow(kRatio, static_cast<double>(i) - 0.5);
        return std::clamp(v, min_, max_);
      }
    }
    return max_;
  }

 private:
  static constexpr double kLow = 0.01, kHigh = 1e7, kRatio = 1.005;
  std::vector<std::uint64_t> bins_;
  std::uint64_t n_ = 0;
  double min_ = 0.0, max_ = 0.0;
};

void configureSensors(const ScenarioOptions& o, PlantConfig& pc) {
  pc.sensor_latency_cycles = o.sensor_latency_cycles;
  pc.sensor_profile = o.sensor_profile;
  pc.noise_seed = o.sensor_seed;
  pc.drives.enabled = o.realistic_drives;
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

/// The CSV log: one row every log_every cycles, truth and the controller's view side by side.
/// Written as PATH.part and renamed to PATH by finish() (after a flush, a checked close and an
/// fsync); every row is checked, so a full disk stops the run with an OutputError naming the
/// file. Destroyed without finish() (an error), it removes the partial file.
class CsvLog {
 public:
  explicit CsvLog(const std::string& path) : path_(path), part_(path + ".part") {
    if (path.empty()) return;
    f_.open(part_, std::ios::out | std::ios::trunc);
    if (!f_) {
      const int e = errno;
      throw std::invalid_argument("cannot write " + part_ + " (the log " + path_ + "): " + std::strerror(e));
    }
    f_ << "t,com_x,com_y,com_z,com_des_x,com_des_y,com_des_z,com_est_x,com_est_y,com_est_z,"
          "fz_left,fz_right,cop_left_x,cop_left_y,cop_right_x,cop_right_y,"
          "cmd_fz_left,cmd_fz_right,cmd_cop_left_x,cmd_cop_left_y,cmd_cop_right_x,cmd_cop_right_y,"
          "qp_status,qp_iterations,flags,tau_l_knee,tau_r_knee,tau_l_ankle_pitch,tau_r_ankle_pitch,"
          "tau_l_hip_roll,tau_r_hip_roll,tau_torso_yaw,tilt,push_force,step_us,qd_max,qd_max_joint,"
          "obj_x,obj_y,obj_z,obj_des_x,obj_des_y,obj_des_z,obj_est_x,obj_est_y,obj_est_z,obj_err,"
          "hand_fz_right,hand_fz_left,cmd_hand_fz_right,cmd_hand_fz_left,gamma,dual_arm_phase,slip_right,slip_left,"
          "q_r_shoulder_pitch,q_r_shoulder_roll,q_r_shoulder_yaw,q_r_elbow,q_r_wrist_roll,q_r_wrist_pitch,"
          "hand_r_fx,hand_r_fy,hand_r_fz,hand_r_mx,hand_r_my,hand_r_mz,hand_l_fx,hand_l_fy,hand_l_fz,hand_l_mx,hand_l_my,hand_l_mz,"
          "obj_rx,obj_ry,obj_rz,obj_rot_err,base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz,sole_tilt_left,sole_tilt_right\n";
    check("write");
  }
  CsvLog(const CsvLog&) = delete;
  CsvLog& operator=(const CsvLog&) = delete;
  ~CsvLog() {
    if (path_.empty() || finished_) return;
    if (f_.is_open()) f_.close();
    std::remove(part_.c_str());
  }
  bool open() const { return f_.is_open(); }
  /// Flush, close, fsync and rename PATH.part to PATH; throws OutputError on any failure.
  void finish() {
    if (path_.empty() || finished_) return;
    f_.flush();
    check("write");
    f_.close();
    check("close");
    const int fd = ::open(part_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) fail("sync");
    ::close(fd);
    if (std::rename(part_.c_str(), path_.c_str()) != 0) fail("rename to " + path_);
    finished_ = true;
  }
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
    for (int i = 0; i < 6; ++i) f_ << ',' << obj.hand_wrench_right_W[i];
    for (int i = 0; i < 6; ++i) f_ << ',' << obj.hand_wrench_left_W[i];
    f_ << ',' << obj.rotation_W.x() << ',' << obj.rotation_W.y() << ',' << obj.rotation_W.z() << ',' << obj.rotation_error_rad;
    const Eigen::Quaterniond& qb = g.base_orientation_W;  // the true pelvis pose (the replay's test reads it)
    f_ << ',' << g.base_position_W.x() << ',' << g.base_position_W.y() << ',' << g.base_position_W.z() << ',' << qb.w() << ','
       << qb.x() << ',' << qb.y() << ',' << qb.z();
    for (int i = 0; i < 2; ++i) f_ << ',' << std::acos(std::clamp(g.sole_orientation_W[i].toRotationMatrix()(2, 2), -1.0, 1.0));
    f_ << '\n';
    check("write");
  }

 private:
  void check(const std::string& what) {
    if (!f_) fail(what);
  }
  [[noreturn]] void fail(const std::string& what) {
    const int e = errno;
    if (f_.is_open()) f_.close();
    std::remove(part_.c_str());
    throw OutputError("cannot " + what + " " + part_ + " (the log " + path_ + "): " + (e != 0 ? std::strerror(e) : "I/O error") +
                      "; the partial file was removed");
  }
  std::string path_, part_;
  std::ofstream f_;
  bool finished_ = false;
};

}  // namespace

void configurePlantSensors(const ScenarioOptions& o, PlantConfig& pc) { configureSensors(o, pc); }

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

bool parseDriveModel(const std::string& text, bool& realistic) {
  if (text != "ideal" && text != "realistic") return false;
  realistic = text == "realistic";
  return true;
}

bool isDualArm(ScenarioKind kind) {
  return kind == ScenarioKind::kGrasp || kind == ScenarioKind::kExpA || kind == ScenarioKind::kExpB ||
         kind == ScenarioKind::kExpC || kind == ScenarioKind::kSweep || kind == ScenarioKind::kCombined;
}

std::string defaultUrdfPath() { return WBC_TORO_URDF; }

std::string controllerModelSource() { return WBC_TORO_URDF; }  // core/CMakeLists.txt: WBC_URDF, the same file

double scenarioDuration(const ScenarioOptions& o) { return o.duration_s > 0.0 ? o.duration_s : makeScript(o)->defaultDuration(); }

std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) { return makeScript(o)->plannedEvents(o); }

std::string pushVerdict(const ScenarioResult& r) {
  char b[200];
  if (r.safe_mode) return "safe mode";
  if (r.fell) return "fell";
  if (r.non_sole_contact_cycles > 0) {
    std::snprintf(b, sizeof b, "contact other than the soles (%s; up to %d points, %.0f N) for %llu cycles",
                  r.non_sole_contact_links.c_str(), r.non_sole_contact_points_max, r.non_sole_contact_force_max_N,
                  static_cast<unsigned long long>(r.non_sole_contact_cycles));
    return b;
  }
  if (r.sole_slip_max_m > kMaxSoleSlipM) {
    std::snprintf(b, sizeof b, "a sole slid %.1f mm (> %.0f mm)", 1e3 * r.sole_slip_max_m, 1e3 * kMaxSoleSlipM);
    return b;
  }
  if (r.sole_tilt_max_rad > kMaxSoleTiltRad) {
    std::snprintf(b, sizeof b, "a sole tilted %.3f rad (> %.2f rad)", r.sole_tilt_max_rad, kMaxSoleTiltRad);
    return b;
  }
  if (!r.com_recovery_judged) return "the run ended before the CoM's return could be judged";
  if (r.com_recovery_error_m > kComRecoveryM) {
    std::snprintf(b, sizeof b, "the CoM %.1f mm from its set-point %.0f s after the push (> %.0f mm)", 1e3 * r.com_recovery_error_m,
                  kComRecoveryS, 1e3 * kComRecoveryM);
    return b;
  }
  return "";
}

double minimumDuration(const ScenarioOptions& o, PlannedEvent* latest) {
  double need = 0.0;
  for (const PlannedEvent& e : plannedEvents(o)) {
    if (neededDuration(e) <= need) continue;
    need = neededDuration(e);
    if (latest != nullptr) *latest = e;
  }
  return need;
}

void checkOptions(const ScenarioOptions& o) {
  validate(o);
  checkPlannedEvents(o, *makeScript(o));
}

std::vector<std::string> compareWithControllerModel(const std::string& urdf_path) {
  auto plant_model = std::make_unique<tl::Model>();
  try {
    tools::loadModel(urdf_path, tl::kDescription, *plant_model);
  } catch (const std::exception& e) {
    throw ModelMismatchError("the plant's URDF is rejected: " + std::string(e.what()));
  }
  return compareModels(*plant_model, controllerModel());
}

ScenarioResult runScenario(const ScenarioOptions& o) {
  validate(o);
  std::unique_ptr<ScenarioScript> script = makeScript(o);
  checkPlannedEvents(o, *script);
  const double duration = o.duration_s > 0.0 ? o.duration_s : script->defaultDuration();

  PlantConfig pc;
  pc.urdf_path = o.urdf_path.empty() ? defaultUrdfPath() : o.urdf_path;
  // The plant must be the robot compiled into the controller, unless the options say otherwise
  // (then the plant's own loader still refuses invalid masses and inertias).
  const std::vector<std::string> differences =
      o.plant_difference.deliberate ? std::vector<std::string>{} : compareWithControllerModel(pc.urdf_path);
  if (!differences.empty()) {
    std::string text = "the plant's URDF " + pc.urdf_path + " is not the robot compiled into the controller (generated at build time from " +
                       controllerModelSource() + "): " + differences.front();
    if (differences.size() > 1) text += " (and " + std::to_string(differences.size() - 1) + " more differences)";
    throw ModelMismatchError(text);
  }
  configureSensors(o, pc);
  pc.whole_body_contact = o.whole_body_contact;
  // The model-error profile is declared in the options: a deliberate difference of its own
  // (the URDF file above is still the controller's unless plant_difference says otherwise).
  pc.model_error = o.model_error;
  script->configurePlant(pc);
  SimbodyPlant plant(pc);
  plant.reset(script->initialPosture());

  auto controller = std::make_unique<tl::BalanceController>();
  tl::BalanceConfig config = tl::defaultBalanceConfig();
  config.feedforward_enabled = o.feedforward;
  script->configureController(config);
  // The CoM model-error estimator removes the foot's weight from the F/T reading when the
  // sensors see it (the realistic profile), as a real robot's configuration would say.
  config.com_offset.ft_sees_mass_below = o.sensor_profile.ft_sees_foot_mass;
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
  if (o.observe) o.observe(0.0, plant, ctx.toWorld(ctx.com0_desired));

  CsvLog csv(o.csv_path);
  const double dt = plant.config().control_period_s;
  const std::uint64_t period_ns = plant.controlPeriodNs();
  const auto cycles = static_cast<std::uint64_t>(std::llround(duration / dt));
  StepTimeHistogram step_us;  // bounded memory, whatever the duration
  double err_sq = 0.0;
  std::uint64_t err_n = 0;
  Eigen::Vector3d com_at_5s = Eigen::Vector3d::Zero();
  bool have_5s = false;
  res.evaluation_start_s = std::isfinite(o.evaluation_start_s) ? o.evaluation_start_s : script->evaluationStart(duration);
  double next_progress = 1.0;
  const auto wall0 = std::chrono::steady_clock::now();
  tl::Command cmd;
  ControllerStatus status;
  std::uint64_t non_sole_bodies = 0;  // bit b: Simbody body b touched the ground, not by a sole point
  bool push_seen = false;             // the push's first cycle has been recorded

  // The feet and the push bound (ground truth; the soles' rectangles are the URDF's, centred).
  const std::array<int, 2> sole_frames{tl::kLeftSole, tl::kRightSole};
  std::array<Eigen::Vector2d, 2> sole_xy0;
  for (int i = 0; i < 2; ++i) sole_xy0[i] = ctx.truth.sole_position_W[i].head<2>();
  const double push_end_s = (o.push2_start_s > 0.0 ? o.push2_start_s : o.push_start_s) + o.push_duration_s;  // the last push's
  if (o.kind == ScenarioKind::kPush) {
    const Eigen::Vector3d u = pushDirectionVector(o.push_direction);
    double d = -1e9;  // the support polygon's extent beyond the CoM in the push direction
    for (int i = 0; i < 2; ++i) {
      const auto& f = controllerModel().frames[static_cast<std::size_t>(sole_frames[i])];
      const Matrix3 Rs = ctx.truth.sole_orientation_W[i].toRotationMatrix();
      for (const double sx : {-0.5, 0.5})
        for (const double sy : {-0.5, 0.5}) {
          const Eigen::Vector3d c = ctx.truth.sole_position_W[i] + Rs * Eigen::Vector3d(sx * f.rectangle_length_m, sy * f.rectangle_width_m, 0.0);
          d = std::max(d, (c - ctx.truth.com_W).dot(u));
        }
    }
    const double z = ctx.truth.com_W.z() - 0.5 * (ctx.truth.sole_position_W[0].z() + ctx.truth.sole_position_W[1].z());
    res.push_bound_Ns = ctx.truth.mass_kg * std::sqrt(9.81 / z) * std::max(d, 0.0);  // capture point at the edge
  }

  for (std::uint64_t k = 0; k < cycles; ++k) {
    if (o.stop != nullptr && *o.stop != 0) {  // at a cycle boundary: every logged row is whole
      res.interrupted = true;
      break;
    }
    ctx.t = static_cast<double>(k) * dt;
    if (k > 0) readSensors();
    ctx.push_force_N = 0.0;
    ctx.push_force_W.setZero();
    script->command(ctx);  // the planner's commands and the environment
    res.push_impulse_Ns += std::abs(ctx.push_force_N) * dt;  // held over the coming period (ZOH)
    if (ctx.push_force_W.squaredNorm() > 0.0) {  // its moment about the true CoM, at the cycle's start
      const Eigen::Vector3d p = plant.externalForcePoint_W();
      if (!push_seen) res.push_point_height_m = p.z(), res.push_com_height_m = ctx.truth.com_W.z(), push_seen = true;
      res.push_angular_impulse_Nms += (p - ctx.truth.com_W).cross(ctx.push_force_W) * dt;
    }
    // ---- one control step: the core, timed ----
    const auto s0 = std::chrono::steady_clock::now();
    (void)controller->step(*snapshot, cmd, status);
    const auto s1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(s1 - s0).count();
    step_us.add(us);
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
    if (ctx.truth.non_sole_contact_points > 0) {
      ++res.non_sole_contact_cycles;
      res.non_sole_contact_points_max = std::max(res.non_sole_contact_points_max, ctx.truth.non_sole_contact_points);
      res.non_sole_contact_force_max_N = std::max(res.non_sole_contact_force_max_N, ctx.truth.non_sole_contact_force_W.norm());
      non_sole_bodies |= ctx.truth.non_sole_contact_bodies;
    }
    for (int i = 0; i < 2; ++i) {
      if (!ctx.truth.foot_in_contact[i]) continue;
      res.sole_slip_max_m = std::max(res.sole_slip_max_m, (ctx.truth.sole_position_W[i].head<2>() - sole_xy0[i]).norm());
      const double c = ctx.truth.sole_orientation_W[i].toRotationMatrix()(2, 2);
      res.sole_tilt_max_rad = std::max(res.sole_tilt_max_rad, std::acos(std::clamp(c, -1.0, 1.0)));
    }
    if (o.kind == ScenarioKind::kPush && !res.com_recovery_judged && ctx.t >= push_end_s + kComRecoveryS - 1e-9) {
      res.com_recovery_judged = true;
      res.com_recovery_error_m = (ctx.truth.com_W - des_W).norm();
    }
    {  // odometry: the soles' estimated positions (mapped) against the true ones, horizontal
      const auto& X = controller->data().X_world_frame;
      const Eigen::Vector3d e = 0.5 * (ctx.toWorld(X[tl::kLeftSole].translation) + ctx.toWorld(X[tl::kRightSole].translation)) -
                                0.5 * (ctx.truth.sole_position_W[0] + ctx.truth.sole_position_W[1]);
      res.odometry_error_end_m = e.head<2>().norm();
    }
    if (tel.flags & control::kFlagFootMoving) ++res.foot_moving_cycles;
    if (ctx.t >= res.evaluation_start_s) {
      const double e = script->comError(ctx.truth.com_W, des_W);
      err_sq += e * e;
      ++err_n;
      ++res.com_error_cycles;
      res.com_error_max_m = std::max(res.com_error_max_m, e);
      res.com_error_horizontal_max_m = std::max(res.com_error_horizontal_max_m, (ctx.truth.com_W - des_W).head<2>().norm());
      res.com_error_vertical_max_m = std::max(res.com_error_vertical_max_m, std::abs(ctx.truth.com_W.z() - des_W.z()));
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
    if (tel.com_offset_updating) ++res.com_offset_updating_cycles;
    if (o.observe) o.observe(ctx.t, plant, des_W);
    if (csv.open() && k % static_cast<std::uint64_t>(o.log_every) == 0) csv.row(ctx.t, ctx, cmd, us, tilt, script->objectLog(ctx));
    if (o.progress && ctx.t >= next_progress) {
      o.progress(ctx.t, duration);
      next_progress += 1.0;
    }
    if (res.fell && script->stopAfterFall(ctx.t, res.evaluation_start_s)) break;
  }
  if (o.observe_end) o.observe_end();
  for (int b = 0; b < 64; ++b)
    if (non_sole_bodies & (std::uint64_t{1} << b)) {
      if (!res.non_sole_contact_links.empty()) res.non_sole_contact_links += ",";
      res.non_sole_contact_links += plant.robot().linkOfBody(SimTK::MobilizedBodyIndex(b));
    }
  const auto wall1 = std::chrono::steady_clock::now();
  res.cycles = step_us.count();
  res.wall_time_s = std::chrono::duration<double>(wall1 - wall0).count();
  res.real_time_factor = static_cast<double>(res.cycles) * dt / res.wall_time_s;
  res.com_error_rms_m = err_n ? std::sqrt(err_sq / static_cast<double>(err_n)) : 0.0;
  res.com_drift_m = have_5s ? (ctx.truth.com_W - com_at_5s).norm() : 0.0;
  res.com_drift_measured = have_5s;
  res.com_offset_end_W = controller->telemetry().com_offset_W;
  script->finish(ctx);
  res.step_time_median_us = step_us.percentile(0.5);
  res.step_time_p999_us = step_us.percentile(0.999);
  res.step_time_max_us = step_us.max();
  csv.finish();  // complete rows only, then renamed into place
  return res;
}

}  // namespace wbc::sim
