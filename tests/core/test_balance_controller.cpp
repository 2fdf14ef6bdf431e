// The balancing controller as a whole, on snapshots synthesised from the core model:
// sign conventions in a static stance (eq. 1 holds with the commanded torques and QP
// wrenches), the null-space torque leaves every task wrench alone, safety (bad sensors, falls,
// limits), configuration errors, ramped runtime changes, and no allocation per step.
#include <limits>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "balance_fixture.hpp"
#include "wbc/core/control/controller_mailbox.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

namespace {

tl::BalanceConfig testConfig() {
  tl::BalanceConfig c = tl::defaultBalanceConfig();
  c.torque_rate_limit_Nm_s = 1e9;  // the static checks compare the unfiltered torques
  return c;
}

struct Rig {
  tl::BalanceController ctrl;
  tl::Command cmd;
  ControllerStatus status;
  // Each step delivers x as the producer's next cycle (stamped, with sensor noise): the
  // controller rejects repeated snapshots and frozen sensors.
  std::uint32_t producer_cycle = 0;
  tl::Snapshot live;
  Status activate(const tl::BalanceConfig& c, const tl::Snapshot& x) {
    ctrl.deactivate();  // SUBCASEs re-enter a test case with the same static rig
    const ConfigCheck check = ctrl.configure(toroModel(), c);
    if (!check.ok()) return Status::kInvalidConfig;
    producer_cycle = 0;
    liveSnapshot(x, producer_cycle, live);
    return ctrl.activate(live);
  }
  Status step(const tl::Snapshot& x) {
    liveSnapshot(x, ++producer_cycle, live);
    return ctrl.step(live, cmd, status);
  }
  /// Delivers x exactly as given: its own sequence number, timestamp and values.
  Status stepAs(const tl::Snapshot& x) { return ctrl.step(x, cmd, status); }
  /// A frozen sensor stream: the last delivered values again, stamped as the next cycle.
  Status stepFrozen() {
    stamp(live, ++producer_cycle);
    return ctrl.step(live, cmd, status);
  }
};

}  // namespace

TEST_CASE("GIVEN the robot standing still WHEN one step runs THEN the commanded torques and foot wrenches satisfy eq. (1) at rest") {
  static Rig rig;
  const tl::RobotState s = standingState(0.3);
  const tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  const auto& t = rig.ctrl.telemetry();
  CHECK(t.qp_status == qp::QpStatus::kOptimal);
  const double mg = toroModel().total_mass_kg * 9.81;
  // Ground reactions: f_z > 0 up, summing to the weight; hands at their references: no wrench.
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] + t.wrench_W[tl::kEeRightFoot][2] == doctest::Approx(mg).epsilon(1e-3));
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] > 0.3 * mg);
  CHECK(t.wrench_W[tl::kEeRightHand].norm() < 1e-9);
  // Static equilibrium in the world-frame coordinates: g(q) = S^T tau + sum J_foot^T F_foot.
  static tl::Data d;
  REQUIRE(computeAllTerms(toroModel(), d, s) == Status::kOk);
  VectorN<31> rhs = VectorN<31>::Zero();
  rhs.tail<25>() = rig.cmd.torque_Nm;
  rhs.noalias() += d.frame_jacobian[tl::kLeftSole].transpose() * t.wrench_W[tl::kEeLeftFoot];
  rhs.noalias() += d.frame_jacobian[tl::kRightSole].transpose() * t.wrench_W[tl::kEeRightFoot];
  CHECK(relativeError(rhs, d.gravity) < 1e-3);  // the QP realises W to its regularisation
  for (int j = 0; j < 25; ++j) CHECK(rig.cmd.mode[static_cast<std::size_t>(j)] == JointMode::kTorque);
}

TEST_CASE("GIVEN a torso-yaw deviation WHEN the null-space stiffness changes THEN no task wrench changes (tau_n in the null coordinate of [J; Z])") {
  static Rig a, b;
  tl::RobotState s = standingState();
  const tl::Snapshot x0 = standingSnapshot(s);
  tl::BalanceConfig ca = testConfig(), cb = testConfig();
  cb.gains.null_space_stiffness_Nm_rad = 4.0 * ca.gains.null_space_stiffness_Nm_rad;
  REQUIRE(a.activate(ca, x0) == Status::kOk);
  REQUIRE(b.activate(cb, x0) == Status::kOk);
  s.joint_position_rad[tl::kTorsoYaw] += 0.1;
  const tl::Snapshot x1 = standingSnapshot(s);
  REQUIRE(a.step(x1) == Status::kOk);
  REQUIRE(b.step(x1) == Status::kOk);
  const VectorN<25> dtau = b.cmd.torque_Nm - a.cmd.torque_Nm;
  CHECK(std::abs(dtau[tl::kTorsoYaw]) > 10.0);  // the null-space torque did change
  for (int i = 0; i < 4; ++i) CHECK((a.ctrl.telemetry().wrench_W[static_cast<std::size_t>(i)] - b.ctrl.telemetry().wrench_W[static_cast<std::size_t>(i)]).norm() < 1e-9);
  // Seen through [J; Z]^-T, the torque difference has no component on any task coordinate.
  // [J; Z] of the step: the four task frames' J_i (eq. 2) and the torso-yaw row.
  MatrixRC<25, 25> J_ext = MatrixRC<25, 25>::Zero();
  for (int f = 0; f < 4; ++f) J_ext.middleRows<6>(6 * f) = frameJointJacobianCom(a.ctrl.data(), f);
  J_ext(24, tl::kTorsoYaw) = 1.0;
  const VectorN<25> forces = J_ext.transpose().fullPivLu().solve(dtau);
  CHECK(forces.head<24>().norm() < 1e-9 * dtau.norm());
  CHECK(std::abs(forces[24]) == doctest::Approx(dtau.norm()));
}

TEST_CASE("GIVEN a non-finite or out-of-range sensor WHEN stepping THEN the last good snapshot is held for 2 cycles, then the latched safe mode damps") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  const VectorN<25> tau_good = rig.cmd.torque_Nm;
  SUBCASE("NaN joint position") {
    tl::Snapshot bad = good;
    bad.joints.position_rad[3] = std::nan("");
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSensorNonFinite) != 0u);
    CHECK((rig.status.fault_flags & kFlagSensorHeld) != 0u);
    CHECK(rig.cmd.torque_Nm.allFinite());
    CHECK((rig.cmd.torque_Nm - tau_good).norm() < 1e-6 * tau_good.norm());  // held input, same command
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  SUBCASE("IMU quaternion not of unit norm") {
    tl::Snapshot bad = good;
    bad.imu.orientation_W_imu.coeffs() *= 2.0;
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSensorOutOfRange) != 0u);
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  SUBCASE("joint beyond its limit, an Inf force, a stale channel") {
    tl::Snapshot bad = good;
    bad.joints.position_rad[3] = 5.0;
    bad.force_torque[0].wrench_sensor[2] = std::numeric_limits<double>::infinity();
    bad.joints.health[7] = ChannelHealth::kStale;
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & (kFlagSensorOutOfRange | kFlagSensorNonFinite | kFlagSensorUnhealthy)) ==
          (kFlagSensorOutOfRange | kFlagSensorNonFinite | kFlagSensorUnhealthy));
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  // Safe mode: joint damping, latched even when good data returns.
  for (int j = 0; j < 25; ++j) CHECK(rig.cmd.mode[static_cast<std::size_t>(j)] == JointMode::kDamping);
  CHECK(rig.cmd.damping_Nm_s_per_rad[0] == doctest::Approx(testConfig().safety.safe_damping_Nms_rad));
  CHECK(rig.step(good) == Status::kSafeMode);
  CHECK(rig.ctrl.safeMode());
}

TEST_CASE("GIVEN a tilt beyond the limit WHEN it persists for the confirmation cycles THEN a fall is detected and safe mode latches") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  tl::RobotState tilted = standingState();
  tilted.base_orientation_W = Quaternion(Eigen::AngleAxisd(0.8, Vector3::UnitX()));
  const tl::Snapshot x = standingSnapshot(tilted);
  const int n = testConfig().safety.fall_confirm_cycles;
  for (int k = 0; k < n - 1; ++k) {
    CHECK(rig.step(x) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagTilt) != 0u);
  }
  CHECK(rig.step(x) == Status::kSafeMode);
  CHECK((rig.status.fault_flags & kFlagFallDetected) != 0u);
  CHECK(rig.step(good) == Status::kSafeMode);
}

TEST_CASE("GIVEN a desired CoM far outside the feet WHEN stepping THEN the least-violating wrenches are used, flagged, and control goes on") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagWrenchResidual) == 0u);
  // Desired CoM 0.5 m ahead: the required moment exceeds what the CoP rectangles allow.
  REQUIRE(rig.ctrl.setComTrajectory(rig.ctrl.telemetry().com_W + Vector3(0.5, 0.0, 0.0), Vector3::Zero(), Vector3::Zero()));
  CHECK(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagWrenchResidual) != 0u);
  CHECK(rig.cmd.torque_Nm.allFinite());
  CHECK(rig.ctrl.telemetry().wrench_W[0].allFinite());
}

TEST_CASE("GIVEN torque and torque-rate limits WHEN the law asks for more THEN the command is clamped and flagged") {
  static Rig rig;
  tl::BalanceConfig c = testConfig();
  c.torque_limit_scale = 0.05;
  REQUIRE(rig.activate(c, standingSnapshot(standingState())) == Status::kOk);
  REQUIRE(rig.step(standingSnapshot(standingState())) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagTorqueLimited) != 0u);
  for (int j = 0; j < 25; ++j) CHECK(std::abs(rig.cmd.torque_Nm[j]) <= 0.05 * toroModel().limits[static_cast<std::size_t>(j)].torque_max_Nm + 1e-12);

  static Rig slow;
  tl::BalanceConfig r = testConfig();
  r.torque_rate_limit_Nm_s = 1000.0;  // 1 N m per 1 ms step; activation starts from the measured 0 N m
  REQUIRE(slow.activate(r, standingSnapshot(standingState())) == Status::kOk);
  REQUIRE(slow.step(standingSnapshot(standingState())) == Status::kOk);
  CHECK((slow.status.fault_flags & kFlagTorqueRateLimited) != 0u);
  CHECK(slow.cmd.torque_Nm.cwiseAbs().maxCoeff() <= 1.0 + 1e-12);
}

TEST_CASE("GIVEN invalid configurations WHEN configured THEN each is refused with an error naming the field") {
  static tl::BalanceController ctrl;
  const auto expect = [&](const tl::BalanceConfig& c, ConfigError e) {
    ctrl.deactivate();  // SUBCASEs re-enter a test case with the same static rig
    const ConfigCheck check = ctrl.configure(toroModel(), c);
    CHECK(check.error == e);
    CHECK(std::string(describe(check.error)).size() > 5);
  };
  tl::BalanceConfig c = tl::defaultBalanceConfig();
  c.end_effectors[2].frame = 99;
  expect(c, ConfigError::kBadFrameIndex);
  c = tl::defaultBalanceConfig();
  c.end_effectors[3].frame = tl::kRightHandTcp;
  expect(c, ConfigError::kDuplicateFrame);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].role = c.end_effectors[1].role = EndEffectorRole::kInteraction;
  expect(c, ConfigError::kNoBalancingEndEffector);
  c = tl::defaultBalanceConfig();
  c.end_effectors[2].role = EndEffectorRole::kBalancing;
  expect(c, ConfigError::kContactWithoutRectangle);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].force_torque_sensor = 5;
  expect(c, ConfigError::kBadForceTorqueIndex);
  c = tl::defaultBalanceConfig();
  c.null_space_joints = {25};
  expect(c, ConfigError::kBadNullSpaceJoint);
  c = tl::defaultBalanceConfig();
  c.gains.com_hip.damping_translational_Ns_m[1] = -1.0;
  expect(c, ConfigError::kNegativeOrNonFiniteGain);
  c = tl::defaultBalanceConfig();
  c.gains.end_effector[2].stiffness_rotational_Nm_rad[0] = std::nan("");
  expect(c, ConfigError::kNegativeOrNonFiniteGain);
  c = tl::defaultBalanceConfig();
  c.gains.com_hip.stiffness_translational_N_m[2] = 0.0;
  expect(c, ConfigError::kZeroComStiffness);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].contact.cop_margin_m = 0.07;  // twice that exceeds the 0.12 m width
  expect(c, ConfigError::kBadContact);
  c = tl::defaultBalanceConfig();
  c.end_effectors[1].contact.min_normal_force_N = 2000.0;
  expect(c, ConfigError::kBadContact);
  c = tl::defaultBalanceConfig();
  c.safety.max_tilt_rad = 0.0;
  expect(c, ConfigError::kBadSafety);
  c = tl::defaultBalanceConfig();
  c.control_period_s = -1e-3;
  expect(c, ConfigError::kBadTiming);
  c = tl::defaultBalanceConfig();
  c.torque_rate_limit_Nm_s = 0.0;
  expect(c, ConfigError::kBadLimits);
  c = tl::defaultBalanceConfig();
  c.distribution.wrench_weight[3] = 0.0;
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.force_rate_weight = -0.1;
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.moment_rate_weight_sole[0] = std::numeric_limits<double>::quiet_NaN();
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.saturated_moment_rate_weight_sole[0] = -1.0;
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.saturated_moment_rate_weight_sole[1] = std::numeric_limits<double>::infinity();
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.saturation_band_m = 0.0;
  expect(c, ConfigError::kBadWeights);
  c = tl::defaultBalanceConfig();
  c.distribution.saturation_band_m = std::numeric_limits<double>::quiet_NaN();
  expect(c, ConfigError::kBadWeights);
  static tl::Model empty;
  CHECK(ctrl.configure(empty, tl::defaultBalanceConfig()).error == ConfigError::kModelNotInitialized);
  // A refused configuration leaves the controller unconfigured: activate says so.
  CHECK(ctrl.activate(standingSnapshot(standingState())) == Status::kNotConfigured);
  // And a valid one is accepted; configure while active is refused.
  REQUIRE(ctrl.configure(toroModel(), tl::defaultBalanceConfig()).ok());
  REQUIRE(ctrl.activate(standingSnapshot(standingState())) == Status::kOk);
  CHECK(ctrl.configure(toroModel(), tl::defaultBalanceConfig()).error == ConfigError::kControllerActive);
  tl::BalanceGains bad = tl::defaultBalanceGains();
  bad.null_space_damping_Nms_rad = -2.0;
  CHECK(ctrl.setGains(bad).error == ConfigError::kNegativeOrNonFiniteGain);
}

TEST_CASE("GIVEN a CoM offset WHEN gains, the CoM set-point or the feedforward switch change at run time THEN the torque moves without a jump") {
  static Rig rig;
  tl::RobotState s = standingState();
  tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  // Measure: the largest per-step torque change over a change, against the whole change.
  const auto run = [&](int steps) {
    double max_step = 0.0;
    VectorN<25> first = rig.cmd.torque_Nm, prev = first;
    for (int k = 0; k < steps; ++k) {
      REQUIRE(rig.step(x) == Status::kOk);
      max_step = std::max(max_step, (rig.cmd.torque_Nm - prev).cwiseAbs().maxCoeff());
      prev = rig.cmd.torque_Nm;
    }
    const double total = (rig.cmd.torque_Nm - first).cwiseAbs().maxCoeff();
    return std::make_pair(max_step, total);
  };
  const Vector3 com0 = rig.ctrl.telemetry().com_W;
  REQUIRE(rig.ctrl.setComSetpoint(com0 + Vector3(0.0, 0.03, 0.0), 1.0));
  auto [step_sp, total_sp] = run(1100);
  CHECK(total_sp > 10.0);
  CHECK(step_sp < 0.02 * total_sp);  // a jump would be the whole change in one step
  tl::BalanceGains g = tl::defaultBalanceGains();
  g.com_hip.stiffness_translational_N_m *= 2.0;
  REQUIRE(rig.ctrl.setGains(g).ok());
  auto [step_g, total_g] = run(600);
  CHECK(total_g > 5.0);
  CHECK(step_g < 0.02 * total_g);  // linear ramp over 500 steps
  CHECK(rig.ctrl.gains().com_hip.stiffness_translational_N_m[0] == doctest::Approx(4000.0));
}

TEST_CASE("GIVEN a hip trajectory sample WHEN stepping THEN the hip compliance damps towards its rate and the feedforward follows its acceleration (PD+)") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  const Quaternion hip = rig.ctrl.telemetry().hip_orientation_W;
  CHECK(rig.ctrl.telemetry().com_compliance_wrench.tail<3>().norm() < 1e-9);
  // A desired yaw rate with the robot at rest: the damping term D_R (w - w_d) alone.
  REQUIRE(rig.ctrl.setHipTrajectory(hip, Vector3(0.0, 0.0, 0.1), Vector3::Zero()));
  REQUIRE(rig.step(x) == Status::kOk);
  const double d_z = testConfig().gains.com_hip.damping_rotational_Nms_rad.z();
  CHECK(rig.ctrl.telemetry().com_compliance_wrench[5] == doctest::Approx(-d_z * 0.1).epsilon(1e-6));
  // A desired yaw acceleration: the feedforward's CoM moment about z is the inertia it takes.
  REQUIRE(rig.ctrl.setHipTrajectory(hip, Vector3::Zero(), Vector3(0.0, 0.0, 1.0)));
  REQUIRE(rig.step(x) == Status::kOk);
  const Vector6 F_ff = rig.ctrl.telemetry().feedforward_wrench;
  CHECK(F_ff[5] > 1.0);  // kg m^2 * rad/s^2: the body and the attached hands turning
  CHECK(F_ff.head<3>().norm() < 0.05 * F_ff[5]);
  // Bad samples are refused and change nothing.
  Quaternion twice = hip;
  twice.coeffs() *= 2.0;
  CHECK_FALSE(rig.ctrl.setHipTrajectory(twice, Vector3::Zero(), Vector3::Zero()));
  CHECK_FALSE(rig.ctrl.setHipTrajectory(hip, Vector3(std::nan(""), 0.0, 0.0), Vector3::Zero()));
  REQUIRE(rig.step(x) == Status::kOk);
  CHECK(rig.ctrl.telemetry().feedforward_wrench[5] == doctest::Approx(F_ff[5]).epsilon(1e-9));
}

TEST_CASE("GIVEN an active controller WHEN steps run THEN nothing allocates") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.ctrl.setComSetpoint(rig.ctrl.telemetry().com_W + Vector3(0.0, 0.02, 0.0), 0.05));
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 100; ++k) (void)rig.step(x);
  (void)rig.ctrl.requestLiftOff(tl::kEeRightFoot, 0.02);
  for (int k = 0; k < 50; ++k) (void)rig.step(x);
  tl::Snapshot bad = x;
  bad.joints.velocity_rad_s[0] = std::nan("");
  for (int k = 0; k < 5; ++k) (void)rig.step(bad);
  Eigen::internal::set_is_malloc_allowed(true);
  const AllocationCounts c = allocationCounts();
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(rig.ctrl.safeMode());  // the bad input did reach the safe-mode path inside the guard
}

// ---- input freshness (issue 10 item 11) ------------------------------------------------------

TEST_CASE("GIVEN a repeated or out-of-order snapshot WHEN stepping THEN it is flagged and held, the next fresh one is used, and 3 in a row latch safe mode") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  // The first step may reuse the activation snapshot (activate and step in the same cycle).
  REQUIRE(rig.stepAs(rig.live) == Status::kOk);
  CHECK(rig.status.fault_flags == 0u);
  REQUIRE(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
  const tl::Snapshot last = rig.live;  // sequence 1
  SUBCASE("the same snapshot again") {
    CHECK(rig.stepAs(last) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSnapshotRepeated) != 0u);
    CHECK((rig.status.fault_flags & kFlagSensorHeld) != 0u);
    CHECK(rig.step(good) == Status::kOk);  // the next cycle is fresh: accepted
    CHECK((rig.status.fault_flags & (kFlagSensorHeld | kSnapshotRejectFlags)) == 0u);
    for (int k = 0; k < 2; ++k) CHECK(rig.stepAs(rig.live) == Status::kOk);
    CHECK(rig.stepAs(rig.live) == Status::kSafeMode);  // the third repeat in a row
    CHECK((rig.status.fault_flags & kFlagSnapshotRepeated) != 0u);
  }
  SUBCASE("an older sequence number, or an older timestamp") {
    tl::Snapshot older = last;
    older.sequence -= 1;
    CHECK(rig.stepAs(older) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSnapshotOutOfOrder) != 0u);
    CHECK(rig.step(good) == Status::kOk);  // the reference stayed at the newest: in order again
    CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
    tl::Snapshot back_in_time = rig.live;
    back_in_time.sequence += 1;
    back_in_time.timestamp_ns -= kSyntheticPeriodNs;
    CHECK(rig.stepAs(back_in_time) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSnapshotOutOfOrder) != 0u);
    CHECK(rig.stepAs(back_in_time) == Status::kOk);
    CHECK(rig.stepAs(back_in_time) == Status::kSafeMode);
  }
  SUBCASE("a sequence number that wraps around is in order") {
    tl::Snapshot x = rig.live;
    x.sequence = 0xFFFFFFFFu;
    x.timestamp_ns = 5 * kSyntheticPeriodNs;
    rig.ctrl.deactivate();
    REQUIRE(rig.ctrl.activate(x) == Status::kOk);
    x.sequence = 0u;  // 0xFFFFFFFF + 1
    x.timestamp_ns += kSyntheticPeriodNs;
    CHECK(rig.stepAs(x) == Status::kOk);
    CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
  }
  CHECK(rig.status.cycle > 0u);
}

TEST_CASE("GIVEN an implausible time step WHEN stepping THEN a time jump, a frozen or racing clock is flagged and held, within the configured tolerance nothing is") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  tl::BalanceConfig c = testConfig();
  REQUIRE(c.safety.time_step_tolerance == doctest::Approx(0.5));
  REQUIRE(rig.activate(c, good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  const auto next = [&](std::int64_t dt_ns) {
    tl::Snapshot x = rig.live;
    x.sequence += 1;
    x.timestamp_ns = static_cast<std::uint64_t>(static_cast<std::int64_t>(x.timestamp_ns) + dt_ns);
    x.imu.angular_velocity_imu_rad_s[1] += 1e-12 * static_cast<double>(x.sequence % 7);  // live values
    rig.live = x;
    return rig.stepAs(x);
  };
  CHECK(next(1000000) == Status::kOk);
  CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
  CHECK(next(1400000) == Status::kOk);  // 1.4 ms: inside 1 ms +- 50 %
  CHECK(next(600000) == Status::kOk);
  CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
  CHECK(next(10000000) == Status::kOk);  // a 10 ms jump
  CHECK((rig.status.fault_flags & kFlagSnapshotTimeStep) != 0u);
  CHECK((rig.status.fault_flags & kFlagSensorHeld) != 0u);
  CHECK(next(1000000) == Status::kOk);  // back to the period: accepted at once
  CHECK((rig.status.fault_flags & kSnapshotRejectFlags) == 0u);
  CHECK(next(300000) == Status::kOk);   // racing clock
  CHECK((rig.status.fault_flags & kFlagSnapshotTimeStep) != 0u);
  CHECK(next(1000000) == Status::kOk);
  // A frozen clock: the counter advances, the time does not. 3 cycles in a row: safe mode.
  CHECK(next(0) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagSnapshotTimeStep) != 0u);
  CHECK(next(0) == Status::kOk);
  CHECK(next(0) == Status::kSafeMode);

  static Rig loose;
  c.safety.time_step_tolerance = 0.95;  // e.g. a non-RT kernel's wake-up jitter
  REQUIRE(loose.activate(c, good) == Status::kOk);
  tl::Snapshot x = loose.live;
  for (const std::int64_t dt : {1900000, 100000, 1000000}) {
    x.sequence += 1;
    x.timestamp_ns += static_cast<std::uint64_t>(dt);
    x.imu.angular_velocity_imu_rad_s[1] += 1e-12;
    CHECK(loose.stepAs(x) == Status::kOk);
    CHECK((loose.status.fault_flags & kSnapshotRejectFlags) == 0u);
  }
}

TEST_CASE("GIVEN a sensor frozen while its counter advances WHEN it stays bit-identical for stuck_cycles snapshots THEN kFlagSensorStuck, 2 held cycles, then safe mode") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  const tl::BalanceConfig c = testConfig();
  const int n = c.safety.stuck_cycles;
  REQUIRE(n == 50);
  REQUIRE(rig.activate(c, good) == Status::kOk);
  for (int k = 0; k < 10; ++k) REQUIRE(rig.step(good) == Status::kOk);
  // Measures the cycles from the freeze to the first flag and to safe mode.
  const auto measure = [&](auto&& deliver) {
    int first_flag = -1, safe = -1;
    for (int k = 1; k <= n + 10 && safe < 0; ++k) {
      const Status st = deliver();
      if (first_flag < 0 && (rig.status.fault_flags & kFlagSensorStuck) != 0u) first_flag = k;
      if (st == Status::kSafeMode) safe = k;
    }
    return std::make_pair(first_flag, safe);
  };
  SUBCASE("the whole snapshot frozen (a producer re-sending old data)") {
    const auto [flag, safe] = measure([&] { return rig.stepFrozen(); });
    CHECK(flag == n);      // the n-th repeat of the last value
    CHECK(safe == n + 2);  // after the 2-cycle hold
  }
  SUBCASE("the gyro alone") {
    const Vector3 frozen = rig.live.imu.angular_velocity_imu_rad_s;
    const auto [flag, safe] = measure([&] {
      liveSnapshot(good, ++rig.producer_cycle, rig.live);
      rig.live.imu.angular_velocity_imu_rad_s = frozen;
      return rig.stepAs(rig.live);
    });
    CHECK(flag == n);
    CHECK(safe == n + 2);
  }
  SUBCASE("the left foot's F/T in stance") {
    const Vector6 frozen = rig.live.force_torque[0].wrench_sensor;
    const auto [flag, safe] = measure([&] {
      liveSnapshot(good, ++rig.producer_cycle, rig.live);
      rig.live.force_torque[0].wrench_sensor = frozen;
      return rig.stepAs(rig.live);
    });
    CHECK(flag == n);
    CHECK(safe == n + 2);
  }
  SUBCASE("the accelerometer, with it not watched or the check off: nothing") {
    for (const bool off : {false, true}) {
      tl::BalanceConfig d = c;
      if (off) d.safety.stuck_cycles = 0;
      else d.safety.stuck_channels = kStuckGyro | kStuckForceTorque;
      REQUIRE(rig.activate(d, good) == Status::kOk);
      const Vector3 frozen = rig.live.imu.linear_acceleration_imu_m_s2;
      const auto [flag, safe] = measure([&] {
        liveSnapshot(good, ++rig.producer_cycle, rig.live);
        rig.live.imu.linear_acceleration_imu_m_s2 = frozen;
        return rig.stepAs(rig.live);
      });
      CHECK(flag == -1);
      CHECK(safe == -1);
    }
  }
  SUBCASE("a noisy stream never trips it") {
    const auto [flag, safe] = measure([&] { return rig.step(good); });
    CHECK(flag == -1);
    CHECK(safe == -1);
  }
}

TEST_CASE("GIVEN a lifted foot whose F/T reads an exact zero WHEN it stays so for many cycles THEN it is not taken for a stuck sensor") {
  static Rig rig;
  const tl::RobotState s = standingState();
  const tl::Snapshot two_feet = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), two_feet) == Status::kOk);
  REQUIRE(rig.ctrl.requestLiftOff(tl::kEeRightFoot, 0.02));
  Vector6 all = Vector6::Zero();
  all[2] = toroModel().total_mass_kg * 9.81;
  const tl::Snapshot one_foot = synthesizeSnapshot(s, all, Vector6::Zero());
  std::uint32_t seen = 0;
  for (int k = 0; k < 200; ++k) {
    liveSnapshot(k < 30 ? two_feet : one_foot, ++rig.producer_cycle, rig.live);
    if (k >= 30) rig.live.force_torque[1].wrench_sensor.setZero();  // an ideal, unloaded sensor
    REQUIRE(rig.stepAs(rig.live) == Status::kOk);
    seen |= rig.status.fault_flags;
  }
  CHECK(rig.ctrl.role(tl::kEeRightFoot) == EndEffectorRole::kInteraction);
  CHECK((seen & kSnapshotRejectFlags) == 0u);
}

TEST_CASE("GIVEN an implausible joint torque or temperature WHEN stepping THEN it is flagged and held for 2 cycles, then safe mode") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  const tl::BalanceConfig c = testConfig();
  REQUIRE(rig.activate(c, good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  const double effort = toroModel().limits[3].torque_max_Nm;
  tl::Snapshot bad = good;
  std::uint32_t flag = 0;
  SUBCASE("torque beyond 2 x the effort limit") {
    bad.joints.torque_Nm[3] = -2.01 * effort;
    flag = kFlagJointTorqueImplausible;
  }
  SUBCASE("over-temperature") {
    bad.joints.temperature_degC[7] = 91.0f;
    flag = kFlagJointTemperature;
  }
  SUBCASE("a temperature below the minimum (a broken sensor)") {
    bad.joints.temperature_degC[7] = -25.0f;
    flag = kFlagJointTemperature;
  }
  SUBCASE("a NaN temperature") {
    bad.joints.temperature_degC[0] = std::nanf("");
    flag = kFlagJointTemperature;
  }
  CHECK(rig.step(bad) == Status::kOk);
  CHECK((rig.status.fault_flags & flag) != 0u);
  CHECK((rig.status.fault_flags & kFlagSensorHeld) != 0u);
  CHECK(rig.step(bad) == Status::kOk);
  CHECK(rig.step(bad) == Status::kSafeMode);
  CHECK((rig.status.fault_flags & flag) != 0u);

  // Inside the limits (1.9 x effort, 89 degC) nothing is flagged; the limits are configuration.
  static Rig ok;
  tl::BalanceConfig hot = c;
  hot.safety.max_joint_temperature_degC = 120.0;
  REQUIRE(ok.activate(hot, good) == Status::kOk);
  tl::Snapshot near = good;
  near.joints.torque_Nm[3] = 1.9 * effort;
  near.joints.temperature_degC[7] = 110.0f;
  for (int k = 0; k < 5; ++k) {
    CHECK(ok.step(near) == Status::kOk);
    CHECK((ok.status.fault_flags & kSnapshotRejectFlags) == 0u);
  }
  // An implausible activation snapshot is refused.
  static tl::BalanceController fresh;
  REQUIRE(fresh.configure(toroModel(), c).ok());
  bad = good;
  bad.joints.temperature_degC[2] = 95.0f;
  CHECK(fresh.activate(bad) == Status::kNonFiniteInput);
}

TEST_CASE("GIVEN invalid freshness settings WHEN configured THEN each is refused with kBadSafety") {
  static tl::BalanceController ctrl;
  const auto refused = [&](auto&& change) {
    tl::BalanceConfig c = tl::defaultBalanceConfig();
    change(c.safety);
    return ctrl.configure(toroModel(), c).error == ConfigError::kBadSafety;
  };
  CHECK(refused([](SafetyConfig& s) { s.time_step_tolerance = 0.0; }));
  CHECK(refused([](SafetyConfig& s) { s.time_step_tolerance = 1.0; }));
  CHECK(refused([](SafetyConfig& s) { s.time_step_tolerance = std::nan(""); }));
  CHECK(refused([](SafetyConfig& s) { s.stuck_cycles = 1; }));
  CHECK(refused([](SafetyConfig& s) { s.stuck_cycles = -3; }));
  CHECK(refused([](SafetyConfig& s) { s.stuck_channels = 1u << 9; }));
  CHECK(refused([](SafetyConfig& s) { s.joint_torque_scale = 0.9; }));
  CHECK(refused([](SafetyConfig& s) { s.joint_torque_scale = std::numeric_limits<double>::infinity(); }));
  CHECK(refused([](SafetyConfig& s) { s.max_joint_temperature_degC = std::nan(""); }));
  CHECK(refused([](SafetyConfig& s) { s.min_joint_temperature_degC = 100.0; }));
  CHECK_FALSE(refused([](SafetyConfig& s) { s.stuck_cycles = 0; }));  // 0 = off
  CHECK_FALSE(refused([](SafetyConfig& s) { s.stuck_channels = kStuckAllChannels; }));
  CHECK(std::string(describe(ConfigError::kBadSafety)).find("stuck_cycles") != std::string::npos);
}

// ---- divergence detector in the safety stage (issue 10 item 10) ------------------------------

namespace {
/// The standing snapshot with the feet's measured vertical forces set to the given fractions
/// of m g (left, right): what the F/T sensors read while the loads move.
tl::Snapshot loadedSnapshot(const tl::RobotState& s, double left_fraction, double right_fraction) {
  const double mg = syntheticModel().total_mass_kg * 9.81;
  Vector6 F_left = Vector6::Zero(), F_right = Vector6::Zero();
  F_left[2] = left_fraction * mg;
  F_right[2] = right_fraction * mg;
  return synthesizeSnapshot(s, F_left, F_right);
}
}  // namespace

TEST_CASE("GIVEN a foot's measured force swinging 0.5 -> 1.3 m g every 10 ms WHEN stepped THEN kFlagDivergence rises and safe mode follows after hold_cycles") {
  static Rig rig;
  const tl::RobotState st = standingState();
  const tl::Snapshot good = standingSnapshot(st), slammed = loadedSnapshot(st, 1.3, 0.5);
  const tl::BalanceConfig c = testConfig();
  REQUIRE(rig.activate(c, good) == Status::kOk);
  for (int k = 0; k < 50; ++k) REQUIRE(rig.step(good) == Status::kOk);
  int first_flag = -1, first_safe = -1;
  for (int k = 0; k < 100 && first_safe < 0; ++k) {
    const Status s = rig.step(((k / 10) % 2) ? good : slammed);
    if (first_flag < 0 && (rig.status.fault_flags & kFlagDivergence)) first_flag = k;
    if (s == Status::kSafeMode) first_safe = k;
  }
  REQUIRE(first_flag == 0);  // a 0.8 m g swing within one window: the first slammed snapshot
  REQUIRE(first_safe >= 0);
  CHECK(first_safe - first_flag == c.safety.divergence.hold_cycles - 1);
  CHECK((rig.status.fault_flags & kFlagDivergence) != 0u);
  CHECK((rig.status.fault_flags & kFlagFallDetected) == 0u);
  CHECK(rig.ctrl.safeMode());
  // Latched until a fresh activation, which starts quiet.
  REQUIRE(rig.activate(c, good) == Status::kOk);
  CHECK(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagDivergence) == 0u);
}

TEST_CASE("GIVEN the load stepped to one foot and held (a steady push), or shifted over 100 ms, WHEN stepped THEN the divergence flag stays down") {
  static Rig rig;
  const tl::RobotState st = standingState();
  const tl::Snapshot good = standingSnapshot(st);
  std::vector<tl::Snapshot> sequence;
  // A step of 0.45 m g on each foot, held 0.5 s, and back.
  for (int k = 0; k < 50; ++k) sequence.push_back(good);
  for (int k = 0; k < 500; ++k) sequence.push_back(loadedSnapshot(st, 0.05, 0.95));
  for (int k = 0; k < 200; ++k) sequence.push_back(good);
  // The whole weight onto the right foot over 100 ms, held, and back over 100 ms.
  for (int k = 0; k <= 100; ++k) sequence.push_back(loadedSnapshot(st, 0.5 - 0.005 * k, 0.5 + 0.005 * k));
  for (int k = 0; k < 200; ++k) sequence.push_back(loadedSnapshot(st, 0.0, 1.0));
  for (int k = 100; k >= 0; --k) sequence.push_back(loadedSnapshot(st, 0.5 - 0.005 * k, 0.5 + 0.005 * k));
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  std::uint32_t seen = 0;
  for (const tl::Snapshot& x : sequence) {
    (void)rig.step(x);
    seen |= rig.status.fault_flags;
  }
  CHECK((seen & kFlagDivergence) == 0u);
  CHECK_FALSE(rig.ctrl.safeMode());
}

TEST_CASE("GIVEN the divergence detector switched off WHEN a foot's force swings THEN no flag") {
  static Rig rig;
  const tl::RobotState st = standingState();
  const tl::Snapshot good = standingSnapshot(st), slammed = loadedSnapshot(st, 1.3, 0.5);
  tl::BalanceConfig c = testConfig();
  c.safety.divergence.window_cycles = 0;
  REQUIRE(rig.activate(c, good) == Status::kOk);
  std::uint32_t seen = 0;
  for (int k = 0; k < 100; ++k) {
    (void)rig.step(((k / 10) % 2) ? good : slammed);
    seen |= rig.status.fault_flags;
  }
  CHECK((seen & kFlagDivergence) == 0u);
}

TEST_CASE("GIVEN invalid divergence thresholds WHEN configured THEN each is refused with kBadSafety") {
  static tl::BalanceController ctrl;
  const auto refused = [&](auto&& change) {
    tl::BalanceConfig c = tl::defaultBalanceConfig();
    change(c.safety.divergence);
    return ctrl.configure(toroModel(), c).error == ConfigError::kBadSafety;
  };
  CHECK(refused([](DivergenceConfig& d) { d.window_cycles = 1; }));
  CHECK(refused([](DivergenceConfig& d) { d.window_cycles = DivergenceConfig::kMaxWindowCycles + 1; }));
  CHECK(refused([](DivergenceConfig& d) { d.window_cycles = -2; }));
  CHECK(refused([](DivergenceConfig& d) { d.swing_fraction = 0.0; }));
  CHECK(refused([](DivergenceConfig& d) { d.swing_fraction = std::nan(""); }));
  CHECK(refused([](DivergenceConfig& d) { d.hold_cycles = 0; }));
  CHECK_FALSE(refused([](DivergenceConfig& d) { d.window_cycles = 0; }));  // 0 = off
  CHECK(std::string(describe(ConfigError::kBadSafety)).find("divergence") != std::string::npos);
}

// ---- no-allocation coverage of every safety and fallback path (issue 10 item 15) -------------

namespace {
/// Runs fn with Eigen's malloc guard armed and returns what the counters saw meanwhile.
template <typename Fn>
AllocationCounts guarded(Fn&& fn) {
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  fn();
  Eigen::internal::set_is_malloc_allowed(true);
  return allocationCounts();
}
}  // namespace

TEST_CASE("GIVEN each fallback and safety path WHEN it runs under the allocation guard THEN its flag is seen inside the guarded run and nothing allocates") {
  static Rig rig;
  const tl::RobotState s = standingState();
  const tl::Snapshot good = standingSnapshot(s);
  tl::RobotState tilted_state = s;
  tilted_state.base_orientation_W = Quaternion(Eigen::AngleAxisd(0.8, Vector3::UnitX()));
  const tl::Snapshot tilted = standingSnapshot(tilted_state);
  const int stuck_n = testConfig().safety.stuck_cycles;
  const int fall_n = testConfig().safety.fall_confirm_cycles;
  // Everything the guarded runs touch is prepared outside the guard.
  tl::Snapshot out_of_range = good, hot = good, torque = good, scratch;
  out_of_range.joints.position_rad[3] = 5.0;
  hot.joints.temperature_degC[4] = 150.0f;
  torque.joints.torque_Nm[0] = 3.0 * toroModel().limits[0].torque_max_Nm;
  tl::BalanceConfig qp_budget = testConfig();
  qp_budget.distribution.qp.max_iterations = 1;  // the QP cannot finish: its fallback answers
  tl::BalanceConfig clamp = testConfig();
  clamp.torque_limit_scale = 0.05;

  struct Path {
    const char* name;
    const tl::BalanceConfig* config;
    std::uint32_t flag;
    bool ends_in_safe_mode;
  };
  const tl::BalanceConfig plain = testConfig();
  const std::array<Path, 11> paths = {{
      {"QP iteration limit: fallback wrenches", &qp_budget, kFlagQpDegraded, false},
      {"torque clamp", &clamp, kFlagTorqueLimited, false},
      {"out-of-range joint: held, then safe mode", &plain, kFlagSensorOutOfRange, true},
      {"fall detector", &plain, kFlagFallDetected, true},
      {"repeated snapshot", &plain, kFlagSnapshotRepeated, true},
      {"out-of-order snapshot", &plain, kFlagSnapshotOutOfOrder, true},
      {"time jump", &plain, kFlagSnapshotTimeStep, true},
      {"stuck sensor", &plain, kFlagSensorStuck, true},
      {"implausible joint torque", &plain, kFlagJointTorqueImplausible, true},
      {"joint over-temperature", &plain, kFlagJointTemperature, true},
      {"divergence: a foot's measured force swings", &plain, kFlagDivergence, true},
  }};
  const tl::Snapshot slammed = loadedSnapshot(s, 1.3, 0.5);
  // Path i's steps; every step's flags are or-ed into `seen` (plain integers: no allocation).
  std::uint32_t seen = 0;
  const auto step = [&](Status st) {
    (void)st;
    seen |= rig.status.fault_flags;
  };
  const auto run = [&](std::size_t i) {
    switch (i) {
      case 0:
        (void)rig.ctrl.setComTrajectory(rig.ctrl.telemetry().com_W + Vector3(0.3, 0.2, 0.0), Vector3::Zero(), Vector3::Zero());
        for (int k = 0; k < 5; ++k) step(rig.step(good));
        break;
      case 1: for (int k = 0; k < 5; ++k) step(rig.step(good)); break;
      case 2: for (int k = 0; k < 4; ++k) step(rig.step(out_of_range)); break;
      case 3: for (int k = 0; k < fall_n + 1; ++k) step(rig.step(tilted)); break;
      case 4: for (int k = 0; k < 3; ++k) step(rig.stepAs(rig.live)); break;
      case 5:
        scratch = rig.live;
        scratch.sequence -= 1;
        for (int k = 0; k < 3; ++k) step(rig.stepAs(scratch));
        break;
      case 6:
        for (int k = 0; k < 3; ++k) {
          rig.producer_cycle += 20;  // 20 ms between snapshots
          step(rig.step(good));
        }
        break;
      case 7: for (int k = 0; k < stuck_n + 2; ++k) step(rig.stepFrozen()); break;
      case 8: for (int k = 0; k < 3; ++k) step(rig.step(torque)); break;
      case 9: for (int k = 0; k < 3; ++k) step(rig.step(hot)); break;
      default:
        for (int k = 0; k < 4; ++k) step(rig.step(slammed));
        break;
    }
  };
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const Path& p = paths[i];
    INFO(p.name);
    REQUIRE(rig.activate(*p.config, good) == Status::kOk);
    REQUIRE(rig.step(good) == Status::kOk);  // warm-up outside the guard
    seen = 0;
    bool safe = false;
    const AllocationCounts c = guarded([&] {
      run(i);
      safe = rig.ctrl.safeMode();
    });
    CHECK(c.total() == 0);
    CHECK(c.eigen_guard_fired == 0);
    CHECK((seen & p.flag) != 0u);  // the path was reached inside the guarded run
    CHECK(safe == p.ends_in_safe_mode);
  }
}

TEST_CASE("GIVEN commands posted to the controller mailbox WHEN posted, applied and stepped under the allocation guard THEN nothing allocates") {
  static Rig rig;
  static ControllerMailbox<tl::BalanceController, 8> mailbox;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  const Vector3 com = rig.ctrl.telemetry().com_W;
  const tl::BalanceGains gains = tl::defaultBalanceGains();
  int applied = 0;
  CommandResult result;
  MailboxStatus got = MailboxStatus::kUnknown;
  const AllocationCounts c = guarded([&] {
    for (int k = 0; k < 20; ++k) {
      (void)mailbox.setComSetpoint(com + Vector3(0.0, 0.001 * k, 0.0), 0.1);
      (void)mailbox.setGains(gains);
      const PostResult p = mailbox.beginApproach(GraspSpec{});  // refused after the first: kDualArmPhase
      applied += mailbox.apply(rig.ctrl);
      got = mailbox.result(p.ticket, result);
      (void)rig.step(good);
    }
  });
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(applied == 60);
  CHECK(got == MailboxStatus::kOk);
  CHECK(result.check.error == ConfigError::kDualArmPhase);
  CHECK(mailbox.refused() == 19u);
}
