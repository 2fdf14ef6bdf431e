// The simulation bridge's lockstep loop: the plant behind the emulator's CAN nodes.
#include "sim_bridge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "wbc/drivers/sensor_engine.hpp"
#include "wbc/hal/clock.hpp"
#include "wbc/drivers/sensor_protocol.hpp"
#include "scenario_script.hpp"
#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::sim {

namespace {

constexpr double kSafeDampingNmSPerRad = 5.0;  // a latched drive (EmulatedJointConfig's default)

std::uint64_t toNs(double s) { return static_cast<std::uint64_t>(std::llround(s * 1e9)); }

}  // namespace

bool bridgeNodeOf(const std::string& name, int& bus, int& node) {
  if (name == "imu") {
    bus = drivers::kToroImuBus;
    node = drivers::proto::kMaxNodesPerBus + 1;  // the emulator's sensor frames (EmulatorBus::answer)
    return true;
  }
  if (name == "ft_left" || name == "ft_right") {
    bus = drivers::kToroFtBus[name == "ft_left" ? 0 : 1];
    node = drivers::proto::kMaxNodesPerBus + 1;
    return true;
  }
  if (name.empty() || name.size() > 2 || name.find_first_not_of("0123456789") != std::string::npos) return false;
  const int j = std::stoi(name);
  const char* none[4] = {"", "", "", ""};
  const drivers::JointDriverConfig layout = drivers::toroLikeDriverConfig(none);
  for (int b = 0; b < layout.num_buses; ++b)
    for (int n = 0; n < layout.buses[static_cast<std::size_t>(b)].num_nodes; ++n)
      if (layout.buses[static_cast<std::size_t>(b)].joint_of_node[static_cast<std::size_t>(n)] == j) {
        bus = b;
        node = n + 1;
        return true;
      }
  return false;
}

struct SimBridge::Impl {
  BridgeConfig cfg;
  std::unique_ptr<SimbodyPlant> plant;
  drivers::JointDriverConfig layout{};
  drivers::JointEmulator emu;
  std::FILE* csv = nullptr;
  std::uint8_t tick_counter = 0;

  ~Impl() {
    emu.close();
    if (csv != nullptr) std::fclose(csv);
  }

  /// Step 1 of a period: the nodes' measurements from the plant, then answers and time frames.
  void publish(std::uint64_t t_ns, std::uint64_t cycle, bool plant_running) {
    measure();
    std::array<drivers::CanFrame, drivers::proto::kMaxBuses> ticks{};
    for (int b = 0; b < layout.num_buses; ++b) {
      drivers::sensor::TickFrameData d;
      d.counter = tick_counter;
      d.plant_running = plant_running;
      d.time_ns = t_ns;
      (void)drivers::sensor::encodeTick(d, b, ticks[static_cast<std::size_t>(b)]);
    }
    ++tick_counter;
    emu.sendDeferredAnswers(t_ns, cycle, ticks.data());
  }

  /// What the nodes report from now on: the plant's sensors.
  void measure() {
    const SimbodyPlant::Snapshot& s = plant->sensors();
    for (int b = 0; b < layout.num_buses; ++b) {
      const drivers::BusLayout& bl = layout.buses[static_cast<std::size_t>(b)];
      for (int n = 1; n <= bl.num_nodes; ++n) {
        const int j = bl.joint_of_node[static_cast<std::size_t>(n - 1)];
        emu.bus(b).node(n).setMeasured(s.joints.position_rad[j], s.joints.velocity_rad_s[j], s.joints.torque_Nm[j]);
      }
    }
    drivers::sensor::ImuFrameData imu;
    imu.orientation_W_imu = s.imu.orientation_W_imu;
    imu.angular_velocity_imu_rad_s = s.imu.angular_velocity_imu_rad_s;
    imu.linear_acceleration_imu_m_s2 = s.imu.linear_acceleration_imu_m_s2;
    emu.bus(drivers::kToroImuBus).setImuSample(imu);
    for (int i = 0; i < 2; ++i) emu.bus(drivers::kToroFtBus[i]).setForceTorqueSample(s.force_torque[static_cast<std::size_t>(i)].wrench_sensor);
  }

  /// Collects the buses' command frames for t_ns for up to wait_s of wall time, or (until_all_set)
  /// until every bus has one. count: the frames collected per bus so far. Returns whether every
  /// bus has one.
  bool collectFor(std::uint64_t t_ns, double wait_s, bool until_all_set, int (&count)[drivers::proto::kMaxBuses]) {
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
      bool all = true;
      for (int b = 0; b < layout.num_buses; ++b) {
        count[b] = emu.collect(b, t_ns);
        all = all && count[b] > 0;
      }
      const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if ((all && until_all_set) || waited >= wait_s) return all;
      emu.waitReadable(static_cast<std::int64_t>((wait_s - waited) * 1e9));
    }
  }

  /// Step 2: waits until every bus has a command frame collected (wall timeout). Returns false
  /// on the timeout; adds the frames beyond one per bus to *extra (nullptr: not counted).
  bool awaitCommandSet(std::uint64_t t_ns, double timeout_s, std::uint64_t* extra) {
    int count[drivers::proto::kMaxBuses] = {};
    if (!collectFor(t_ns, timeout_s, true, count)) return false;
    if (extra != nullptr)
      for (int b = 0; b < layout.num_buses; ++b) *extra += static_cast<std::uint64_t>(count[b] - 1);
    return true;
  }

  /// At the first command set. A firmware whose first cycle outlasted a first-contact interval
  /// (a cold start: under qemu-user its code is translated then) has seen the periods published
  /// meanwhile and answers them too, after the set that made contact. One more interval collects
  /// those sets (the latest wins), counted as startup_catchup_frames, so that lockstep starts in
  /// phase: no set is then taken for the period after the one it answers.
  void absorbStartupCatchUp(std::uint64_t t_ns, BridgeResult& r) {
    int count[drivers::proto::kMaxBuses] = {};
    (void)collectFor(t_ns, cfg.first_contact_s, false, count);
    std::uint64_t frames = 0;
    for (int b = 0; b < layout.num_buses; ++b) frames += static_cast<std::uint64_t>(count[b]);
    r.startup_catchup_frames = frames - static_cast<std::uint64_t>(layout.num_buses);
  }

  /// Step 3's command: the nodes' latest accepted commands (a latched drive damps). Also tells
  /// whether every joint is in damping.
  SimbodyPlant::Command plantCommand(bool& all_damping) const {
    SimbodyPlant::Command c;
    all_damping = true;
    for (int b = 0; b < layout.num_buses; ++b) {
      const drivers::BusLayout& bl = layout.buses[static_cast<std::size_t>(b)];
      for (int n = 1; n <= bl.num_nodes; ++n) {
        const int j = bl.joint_of_node[static_cast<std::size_t>(n - 1)];
        const drivers::EmulatedJointNode& nd = emu.bus(b).node(n);
        const auto k = static_cast<std::size_t>(j);
        if (nd.latched()) {
          c.mode[k] = JointMode::kDamping;
          c.damping_Nm_s_per_rad[j] = kSafeDampingNmSPerRad;
        } else {
          c.mode[k] = nd.lastCommand().mode;
          c.torque_Nm[j] = nd.lastCommand().torque_Nm;
          c.damping_Nm_s_per_rad[j] = nd.lastCommand().damping_Nm_s_per_rad;
        }
        all_damping = all_damping && c.mode[k] == JointMode::kDamping;
      }
    }
    return c;
  }

  /// Step 3 (while the plant runs): the push and the command over one period, the plant
  /// stepped, then the ground-truth evaluation and the log row.
  void stepPlant(std::uint64_t t_ns, const SimbodyPlant::Command& c, BridgeResult& r) {
    const std::uint64_t period_ns = plant->controlPeriodNs();
    if (r.plant_cycles == 0) {
      const GroundTruth g0 = plant->truth();
      for (int i = 0; i < 2; ++i) sole_xy0_[static_cast<std::size_t>(i)] = g0.sole_position_W[static_cast<std::size_t>(i)].head<2>();
      if (std::isfinite(cfg.push_height_m)) push_offset_link_ = pushOffsetAtHeight(*plant, cfg.push_body, cfg.push_height_m);  // standing
    }
    const Eigen::Vector3d push = pushForce(static_cast<double>(t_ns) * 1e-9);
    plant->setExternalForce(cfg.push_body, push, push_offset_link_);
    plant->setCommand(c);
    plant->step();  // ZOH over [t, t + period)
    ++r.plant_cycles;

    // ---- evaluation (ground truth) ----
    const GroundTruth g = plant->truth();
    const double tilt = std::acos(std::clamp(g.base_orientation_W.toRotationMatrix()(2, 2), -1.0, 1.0));
    if (g.base_position_W.z() < 0.55 || tilt > 0.5) r.fell = true;
    r.base_height_min_m = std::min(r.base_height_min_m, g.base_position_W.z());
    if (g.non_sole_contact_points > 0) ++r.non_sole_contact_cycles;
    std::array<double, 2> slip{}, sole_tilt{};
    for (int i = 0; i < 2; ++i) {
      const auto u = static_cast<std::size_t>(i);
      slip[u] = (g.sole_position_W[u].head<2>() - sole_xy0_[u]).norm();
      sole_tilt[u] = std::acos(std::clamp(g.sole_orientation_W[u].toRotationMatrix()(2, 2), -1.0, 1.0));
      if (!g.foot_in_contact[u]) continue;
      r.sole_slip_max_m = std::max(r.sole_slip_max_m, slip[u]);
      r.sole_tilt_max_rad = std::max(r.sole_tilt_max_rad, sole_tilt[u]);
    }
    if (csv != nullptr && (r.plant_cycles - 1) % static_cast<std::uint64_t>(cfg.log_every) == 0) {
      int damping = 0, latched = 0;
      for (int j = 0; j < SimbodyPlant::kNumJoints; ++j) damping += c.mode[static_cast<std::size_t>(j)] == JointMode::kDamping;
      for (int b = 0; b < layout.num_buses; ++b)
        for (int n = 1; n <= emu.bus(b).numNodes(); ++n) latched += emu.bus(b).node(n).latched();
      double obj_z = 0.0, fz_r = 0.0, fz_l = 0.0;
      int grasped = 0;
      if (plant->hasObject(PlantObject::kBar)) {  // true: the object on each hand
        const ObjectTruth o = plant->objectTruth(PlantObject::kBar);
        obj_z = o.position_W.z();
        fz_r = o.hand[handIndex(Hand::kRight)].wrench_W[2];
        fz_l = o.hand[handIndex(Hand::kLeft)].wrench_W[2];
        grasped = plant->graspEngaged(Hand::kRight) && plant->graspEngaged(Hand::kLeft);
      }
      std::fprintf(csv, "%.6f,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%d,%d,%.9g,%.6g,%.6g,%d\n",
                   plant->time_s(), static_cast<double>(t_ns + period_ns) * 1e-9, g.com_W.x(), g.com_W.y(), g.com_W.z(),
                   g.base_position_W.z(), tilt, g.foot_wrench_W[0][2], g.foot_wrench_W[1][2], slip[0], slip[1], sole_tilt[0],
                   sole_tilt[1], push.x(), push.y(), damping, latched, obj_z, fz_r, fz_l, grasped);
    }
  }
  std::array<Eigen::Vector2d, 2> sole_xy0_{};
  Eigen::Vector3d push_offset_link_ = Eigen::Vector3d::Zero();  ///< the push point on cfg.push_body, its frame

  /// One progress line per second of bridge time (progress nullptr: none).
  void reportProgress(std::FILE* progress, std::uint64_t t_ns, double& next_s) const {
    if (progress == nullptr || static_cast<double>(t_ns) * 1e-9 < next_s) return;
    std::fprintf(progress, "wbc_sim_bridge: t = %.0f s of %.0f s\n", static_cast<double>(t_ns) * 1e-9, cfg.duration_s);
    std::fflush(progress);
    next_s += 1.0;
  }

  Eigen::Vector3d pushForce(double t_s) const {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    for (const BridgePush& p : cfg.pushes)
      if (t_s >= p.start_s - 1e-9 && t_s < p.start_s + p.duration_s - 1e-9) f += p.force_N * pushDirectionVector(p.direction);
    return f;
  }
};

SimBridge::SimBridge(const BridgeConfig& config, bool open_sockets) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = config;
  const auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (config.urdf_path.empty()) bad("the plant's URDF path is empty");
  if (!(config.duration_s > 0.0 && config.duration_s <= 86400.0)) bad("duration must be in (0, 86400] s");
  if (!(config.gantry_s >= 0.0 && config.gantry_s < config.duration_s)) bad("the gantry time must be in [0, duration)");
  if (!(config.first_contact_s > 0.0 && config.first_contact_s <= 10.0)) bad("the first-contact interval must be in (0, 10] s");
  if (!(config.timeout_s > 0.0 && config.timeout_s <= 600.0)) bad("the command timeout must be in (0, 600] s");
  if (!(config.startup_timeout_s > 0.0 && config.startup_timeout_s <= 3600.0)) bad("the start-up timeout must be in (0, 3600] s");
  if (!(config.watchdog_period_s >= 0.0 && config.watchdog_period_s <= 1.0)) bad("the watchdog period must be in [0, 1] s");
  if (config.log_every < 1) bad("log_every must be >= 1");
  for (const BridgePush& p : config.pushes)
    if (!(p.start_s >= config.gantry_s && p.duration_s > 0.0 && p.force_N >= 0.0 && p.force_N <= 5000.0))
      bad("a push must start after the gantry, last > 0 s and have a force in [0, 5000] N");

  if (!std::isnan(config.push_height_m) && !(config.push_height_m >= 0.0 && config.push_height_m <= 3.0))
    bad("the push height must be in [0, 3] m");
  if (config.push_body.empty()) bad("the push body is empty (a link of the URDF, e.g. pelvis or torso)");
  try {
    validateSensorProfile(config.sensor_profile);
    validateModelErrorProfile(config.model_error);
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  }

  PlantConfig pc;
  pc.urdf_path = config.urdf_path;
  ScenarioOptions so;
  so.sensor_noise = config.noise;
  so.sensor_latency_cycles = config.latency_cycles;
  so.sensor_profile = config.sensor_profile;
  so.sensor_seed = config.sensor_seed;
  so.realistic_drives = config.realistic_drives;
  configurePlantSensors(so, pc);  // wbc_sim's sensor and drive models
  pc.whole_body_contact = config.whole_body_contact;
  pc.model_error = config.model_error;
  SimbodyPlant::JointVector posture = toro_like::standingPosture();  // the in-process balancing start
  if (!config.scenario.empty()) {
    ScenarioOptions o;
    if (!parseScenario(config.scenario, o.kind)) bad("unknown scenario '" + config.scenario + "'");
    const std::unique_ptr<ScenarioScript> script = isDualArm(o.kind) ? makeDualArmScript(o) : makeBalanceScript(o);
    script->configurePlant(pc);
    posture = script->initialPosture();
  }
  m.plant = std::make_unique<SimbodyPlant>(pc);
  m.plant->reset(posture);
  try {
    (void)m.plant->linkPose_W(config.push_body);
  } catch (const std::exception&) {
    bad("push body '" + config.push_body + "': the URDF " + config.urdf_path + " has no link of that name");
  }

  const char* names[4];
  for (int b = 0; b < 4; ++b) names[b] = config.interfaces[static_cast<std::size_t>(b)].c_str();
  m.layout = drivers::toroLikeDriverConfig(names);
  drivers::JointEmulatorConfig ec = drivers::emulatorConfigFor(m.layout);
  ec.period_ns = config.watchdog_period_s > 0.0 ? toNs(config.watchdog_period_s) : m.plant->controlPeriodNs();
  ec.node.external_motion = true;
  ec.node.safe_damping_Nm_s_per_rad = kSafeDampingNmSPerRad;
  // Lockstep: a command is processed at the bridge time it was sent in; age is not an issue.
  ec.max_command_age_ns = 10 * ec.period_ns;
  ec.sensor_kind[static_cast<std::size_t>(drivers::kToroImuBus)] = static_cast<std::uint8_t>(drivers::sensor::SensorKind::kImu);
  for (int i = 0; i < 2; ++i)
    ec.sensor_kind[static_cast<std::size_t>(drivers::kToroFtBus[i])] = static_cast<std::uint8_t>(drivers::sensor::SensorKind::kForceTorque);
  if (!open_sockets) return;
  const hal::HalStatus s = m.emu.open(ec, 0);
  if (s != hal::HalStatus::kOk)
    throw std::runtime_error("cannot open the CAN interfaces " + config.interfaces[0] + "," + config.interfaces[1] + "," +
                             config.interfaces[2] + "," + config.interfaces[3] + ": " + hal::describe(s));
  for (int b = 0; b < ec.num_buses; ++b) m.emu.bus(b).setDeferredAnswers(true);

  const double period_s = static_cast<double>(ec.period_ns) * 1e-9;
  for (const BridgeFault& f : config.faults) {
    drivers::FaultRule r;
    r.kind = f.kind;
    r.target = drivers::FaultTarget::kState;
    if (!bridgeNodeOf(f.node, r.bus, r.node)) bad("fault node '" + f.node + "': must be a joint 0..24, imu, ft_left or ft_right");
    r.first_cycle = static_cast<std::uint64_t>(std::llround(f.from_s / period_s));
    r.last_cycle = f.cycles == 0 ? UINT64_MAX : r.first_cycle + f.cycles - 1;
    r.param = f.param;
    if (!m.emu.faults().add(r)) bad("too many faults (at most " + std::to_string(drivers::FaultInjector::kMaxRules) + ")");
  }
  if (!config.csv_path.empty()) {
    m.csv = std::fopen((config.csv_path + ".part").c_str(), "w");
    if (m.csv == nullptr) throw std::runtime_error("cannot write " + config.csv_path + ".part: " + std::strerror(errno));
    std::fprintf(m.csv,
                 "t,t_bridge,com_x,com_y,com_z,base_z,tilt,fz_left,fz_right,slip_left,slip_right,sole_tilt_left,"
                 "sole_tilt_right,push_fx,push_fy,damping_joints,latched_joints,obj_z,hand_fz_right,hand_fz_left,grasped\n");
  }
}

SimBridge::~SimBridge() = default;

BridgeResult SimBridge::runLockstep(const volatile int* stop, std::FILE* progress) {
  Impl& m = *impl_;
  BridgeResult r;
  const std::uint64_t period_ns = m.plant->controlPeriodNs();
  const std::uint64_t end_ns = toNs(m.cfg.duration_s);
  const std::uint64_t gantry_ns = toNs(m.cfg.gantry_s);
  const auto wall0 = std::chrono::steady_clock::now();
  double next_progress = 1.0;
  for (std::uint64_t k = 0;; ++k) {
    const std::uint64_t t_ns = k * period_ns;
    const bool running = t_ns >= gantry_ns;
    m.publish(t_ns, k, running);  // the plant at t, then the time frames of t
    r.cycles = k;
    if (t_ns >= end_ns) break;
    if (stop != nullptr && *stop != 0) {
      r.interrupted = true;
      break;
    }
    const bool contact = r.first_contact_cycle >= 0;
    // Before contact the frames beyond one set are the catch-up, counted by absorbStartupCatchUp.
    if (!m.awaitCommandSet(t_ns, contact ? m.cfg.timeout_s : m.cfg.first_contact_s, contact ? &r.extra_command_frames : nullptr)) {
      const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      if (contact || waited > m.cfg.startup_timeout_s) {
        r.firmware_silent = true;  // it stopped, or it never started
        break;
      }
      continue;  // the firmware has not started yet: time goes on (the plant is held)
    }
    if (!contact) {
      r.first_contact_cycle = static_cast<std::int64_t>(k);
      m.absorbStartupCatchUp(t_ns, r);
    }
    m.emu.acceptCollected(t_ns, k);
    bool all_damping = false;
    const SimbodyPlant::Command c = m.plantCommand(all_damping);
    if (!running) continue;
    if (all_damping && r.first_all_damping_cycle < 0) r.first_all_damping_cycle = static_cast<std::int64_t>(k);
    m.stepPlant(t_ns, c, r);
    m.reportProgress(progress, t_ns, next_progress);
  }
  finish(r, wall0);
  return r;
}

std::string SimBridge::graspCommand(double ramp_s) const {
  const Impl& m = *impl_;
  if (!m.plant->hasObject(PlantObject::kBar)) return "";
  const ObjectTruth o = m.plant->objectTruth(PlantObject::kBar);
  const control::ObjectInertia b = barModel(m.plant->config().bar, o.orientation_W.toRotationMatrix(), Matrix3::Identity());
  const Matrix3& I = b.inertia_com_O_kgm2;
  char text[320];
  std::snprintf(text, sizeof text, "grasp:%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%g", b.mass_kg, b.com_O_m.x(), b.com_O_m.y(),
                b.com_O_m.z(), I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2), ramp_s);
  return text;
}

void SimBridge::finish(BridgeResult& r, std::chrono::steady_clock::time_point wall0) {
  Impl& m = *impl_;
  r.has_bar = m.plant->hasObject(PlantObject::kBar);
  r.bar_grasped_at_end = r.has_bar && m.plant->graspEngaged(Hand::kRight) && m.plant->graspEngaged(Hand::kLeft);
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.bus = m.emu.totalCounters();
  r.latch_events = m.emu.totalLatchEvents();
  if (m.csv != nullptr) {
    const bool ok = std::fflush(m.csv) == 0 && std::ferror(m.csv) == 0;
    const bool closed = std::fclose(m.csv) == 0;
    m.csv = nullptr;
    if (!ok || !closed || std::rename((m.cfg.csv_path + ".part").c_str(), m.cfg.csv_path.c_str()) != 0)
      throw std::runtime_error("cannot write " + m.cfg.csv_path + ": " + std::strerror(errno));
  }
}

BridgeResult SimBridge::runRealtime(const volatile int* stop, std::FILE* progress) {
  Impl& m = *impl_;
  BridgeResult r;
  r.mode_realtime = true;
  for (int b = 0; b < m.layout.num_buses; ++b) m.emu.bus(b).setDeferredAnswers(false);  // answers at once, as drives do
  hal::MonotonicClock clock;
  const std::uint64_t period_ns = m.plant->controlPeriodNs();
  const std::uint64_t end_ns = toNs(m.cfg.duration_s);
  const std::uint64_t gantry_ns = toNs(m.cfg.gantry_s);
  const auto wall0 = std::chrono::steady_clock::now();
  const std::uint64_t start = clock.nowNs();
  std::uint64_t next = period_ns;  // bridge time of the next plant period
  double next_progress = 1.0;
  m.measure();
  for (std::uint64_t k = 0;;) {
    const std::uint64_t now = clock.nowNs() - start;
    m.emu.waitReadable(next > now ? static_cast<std::int64_t>(next - now) : 0);
    const std::uint64_t t_ns = clock.nowNs() - start;
    m.emu.service(t_ns, k);  // every command answered on arrival, with the plant's latest state
    if (r.first_contact_cycle < 0 && m.emu.totalCounters().commands_accepted > 0) r.first_contact_cycle = static_cast<std::int64_t>(k);
    if (t_ns < next) continue;
    // One plant period at wall-clock pace, with the nodes' latest commands.
    bool all_damping = false;
    const SimbodyPlant::Command c = m.plantCommand(all_damping);
    const std::uint64_t period_start = next - period_ns;
    if (period_start >= gantry_ns) {
      if (all_damping && r.first_all_damping_cycle < 0) r.first_all_damping_cycle = static_cast<std::int64_t>(k);
      m.stepPlant(period_start, c, r);
      m.measure();
    }
    ++k;
    r.cycles = k;
    next += period_ns;
    const std::uint64_t done = clock.nowNs() - start;
    if (done > next) {  // the plant could not keep real time: count, and skip the lost periods
      ++r.realtime_overruns;
      const std::uint64_t behind = (done - next) / period_ns;
      r.realtime_skipped_periods += behind;
      next += behind * period_ns;
    }
    if (next > end_ns) break;
    if (stop != nullptr && *stop != 0) {
      r.interrupted = true;
      break;
    }
    m.reportProgress(progress, t_ns, next_progress);
  }
  finish(r, wall0);
  return r;
}

}  // namespace wbc::sim
