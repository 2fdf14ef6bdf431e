// Tests of the plant's held objects (host-sim/plant_objects.hpp, docs/simulator.md "Held
// objects"): no object = the plant as before; a bar held through its two grasp bushings while
// standing (weights on the feet and the hands, bushing force = stiffness x deflection, moment
// balance); grasp engagement tolerance, release, lost grasps; the box at rest on the table and
// squeezed between the palms by a hand-space force (friction holds, or slips with too little
// squeeze); bad configurations; energy of a free bar dropped on the ground.
// Judged against physics (weights, statics, energy) and independent models (the core's CoM,
// an independent SimbodyRobot for the TCP frames), not against the plant's own numbers.
//
// No main() here: link with a doctest main (tests/core/doctest_main.cpp).
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "simbody_plant.hpp"
#include "simbody_robot.hpp"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

#ifndef WBC_TORO_URDF
#error "WBC_TORO_URDF (absolute path of models/toro_like.urdf) must be defined"
#endif

namespace {

using namespace wbc::sim;  // NOLINT: the plant's types throughout this file
using JointVector = SimbodyPlant::JointVector;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kG = 9.81;
constexpr std::size_t kR = wbc::sim::handIndex(Hand::kRight), kL = wbc::sim::handIndex(Hand::kLeft);
const char* const kTcpName[2] = {"r_hand_tcp", "l_hand_tcp"};  // [kR], [kL]

PlantConfig baseConfig() {
  PlantConfig c;
  c.urdf_path = WBC_TORO_URDF;
  return c;
}

/// Joint PD hold of a posture from the plant's own sensors (stiffHoldGains).
struct Hold {
  Hold(SimbodyPlant& p, const JointVector& q) : plant(p), q0(q) { wbc::sim::stiffHoldGains(kp, kd); }
  void run(int steps, const std::function<void(int)>& each = {}) {
    for (int i = 0; i < steps; ++i) {
      plant.setCommand(wbc::sim::jointPdCommand(plant.sensors(), q0, kp, kd));
      plant.step();
      if (each) each(i);
    }
  }
  SimbodyPlant& plant;
  JointVector q0, kp, kd;
};

/// An independent Simbody model of the robot alone (no objects), put in a true state.
wbc::sim::SimbodyRobot& robotAt(const GroundTruth& t) {
  static std::unique_ptr<wbc::sim::SimbodyRobot> robot = std::make_unique<wbc::sim::SimbodyRobot>(
      WBC_TORO_URDF, wbc::sim::SimbodyRobotConfig::fromDescription(wbc::toro_like::kDescription));
  const Eigen::VectorXd q = t.joint_position_rad, qd = t.joint_velocity_rad_s;
  robot->setState(t.base_position_W, t.base_orientation_W, q, t.base_twist_W, qd);
  return *robot;
}

/// The core's own CoM (its Model from the compiled-in URDF and its algorithms).
Eigen::Vector3d coreCom(const GroundTruth& t) {
  static wbc::toro_like::Model model;
  static wbc::toro_like::Data data;
  static const bool built = (wbc::toro_like::buildModel(model), true);
  (void)built;
  wbc::toro_like::RobotState s;
  s.base_position_W = t.base_position_W;
  s.base_orientation_W = t.base_orientation_W;
  s.joint_position_rad = t.joint_position_rad;
  s.base_twist_W = t.base_twist_W;
  s.joint_velocity_rad_s = t.joint_velocity_rad_s;
  REQUIRE(wbc::computeAllTerms(model, data, s) == wbc::Status::kOk);
  return data.com_W;
}

/// Sum of the two foot F/T forces, in W (sensor frame = foot frame, its rotation the sole's).
Eigen::Vector3d feetForceW(const SimbodyPlant& plant) {
  const GroundTruth t = plant.truth();
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  for (std::size_t side = 0; side < 2; ++side)
    f += t.sole_orientation_W[side] * plant.sensors().force_torque[side].wrench_sensor.head<3>();
  return f;
}

bool sameTruth(const GroundTruth& a, const GroundTruth& b) {
  bool same = a.time_s == b.time_s && a.base_position_W == b.base_position_W &&
              a.base_orientation_W.coeffs() == b.base_orientation_W.coeffs() && a.base_twist_W == b.base_twist_W &&
              a.com_W == b.com_W && a.com_velocity_W == b.com_velocity_W && a.mass_kg == b.mass_kg &&
              a.applied_torque_Nm == b.applied_torque_Nm && a.joint_position_rad == b.joint_position_rad &&
              a.joint_velocity_rad_s == b.joint_velocity_rad_s;
  for (std::size_t s = 0; s < 2; ++s)
    same = same && a.foot_wrench_W[s] == b.foot_wrench_W[s] && a.foot_cop_W[s] == b.foot_cop_W[s] &&
           a.foot_in_contact[s] == b.foot_in_contact[s] && a.sole_position_W[s] == b.sole_position_W[s] &&
           a.slipping_points[s] == b.slipping_points[s];
  return same;
}

bool sameSensors(const SimbodyPlant::Snapshot& a, const SimbodyPlant::Snapshot& b) {
  bool same = a.timestamp_ns == b.timestamp_ns && a.sequence == b.sequence &&
              a.joints.position_rad == b.joints.position_rad && a.joints.velocity_rad_s == b.joints.velocity_rad_s &&
              a.joints.torque_Nm == b.joints.torque_Nm &&
              a.imu.orientation_W_imu.coeffs() == b.imu.orientation_W_imu.coeffs() &&
              a.imu.angular_velocity_imu_rad_s == b.imu.angular_velocity_imu_rad_s &&
              a.imu.linear_acceleration_imu_m_s2 == b.imu.linear_acceleration_imu_m_s2;
  for (std::size_t s = 0; s < 2; ++s) same = same && a.force_torque[s].wrench_sensor == b.force_torque[s].wrench_sensor;
  return same;
}

PlantConfig allObjectsConfig() {
  PlantConfig c = baseConfig();
  c.bar.enabled = c.box.enabled = c.table.enabled = true;
  return c;
}

PlantConfig barConfig(double payload_kg = 0.0) {
  PlantConfig c = baseConfig();
  c.bar.enabled = true;
  c.bar.payload_mass_kg = payload_kg;
  c.bar.payload_offset_bar_m = Eigen::Vector3d(0.0, 0.1, 0.0);  // towards the left hand
  return c;
}

/// The bar pose a start_grasped plant gives in barHoldPosture(), and its handle spacing.
struct BarPose {
  Eigen::Vector3d p_W;
  Eigen::Quaterniond R_W;
  double spacing_m;
};
BarPose graspedBarPose() {
  SimbodyPlant plant(barConfig());
  plant.reset(wbc::sim::barHoldPosture());
  const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
  return {b.position_W, b.orientation_W, b.handle_spacing_m};
}

/// Kinetic plus gravitational energy of a free bar (rod along its y axis, no payload), from
/// its truth and the rod's textbook inertia: m v_c^2 / 2 + w^T I w / 2 + m g z_c.
double barEnergy(const ObjectTruth& b, double mass, double length, double radius) {
  const Eigen::Matrix3d R = b.orientation_W.toRotationMatrix();
  const Eigen::Vector3d I_B(mass * (3 * radius * radius + length * length) / 12.0, 0.5 * mass * radius * radius,
                            mass * (3 * radius * radius + length * length) / 12.0);
  const Eigen::Matrix3d I_W = R * I_B.asDiagonal() * R.transpose();
  const Eigen::Vector3d w = b.twist_W.tail<3>();
  return 0.5 * mass * b.com_velocity_W.squaredNorm() + 0.5 * w.dot(I_W * w) + mass * kG * b.com_W.z();
}

}  // namespace

// ---- (a) no object ------------------------------------------------------------------------

TEST_CASE("smoke: GIVEN every object WHEN plants are built and stepped THEN truth is finite and bad calls are refused") {
  SimbodyPlant plant(allObjectsConfig());
  Hold hold(plant, wbc::sim::barHoldPosture());
  hold.run(50);
  for (PlantObject o : {PlantObject::kBar, PlantObject::kBox}) {
    REQUIRE(plant.hasObject(o));
    const ObjectTruth t = plant.objectTruth(o);
    CHECK(t.position_W.allFinite());
    CHECK(t.hand[kR].wrench_W.allFinite());
    CHECK(t.hand[kL].wrench_W.allFinite());
  }
  CHECK(plant.graspEngaged(Hand::kRight));
  CHECK(plant.objectTruth(PlantObject::kBox).table_force_W.z() == doctest::Approx(3.0 * kG).epsilon(0.01));

  SimbodyPlant none(baseConfig());
  CHECK_FALSE(none.hasObject(PlantObject::kBar));
  CHECK_FALSE(none.graspEngaged(Hand::kLeft));
  CHECK_THROWS_AS(none.objectTruth(PlantObject::kBox), std::invalid_argument);
  CHECK_THROWS_AS(none.requestGrasp(Hand::kRight), std::invalid_argument);
  CHECK_THROWS_AS(none.releaseGrasp(Hand::kRight), std::invalid_argument);
  CHECK_THROWS_AS(none.markGraspClosed(), std::invalid_argument);
}

TEST_CASE("GIVEN no object WHEN the default and an explicitly objects-disabled plant run a PD hold THEN truth and sensors are bit-identical") {
  PlantConfig off = baseConfig();
  // Disabled objects whose other fields differ must not matter.
  off.bar.enabled = false;
  off.bar.mass_kg = 7.0;
  off.bar.start_grasped = true;
  off.box.enabled = false;
  off.box.mass_kg = 9.0;
  off.table.enabled = false;
  off.table.top_height_m = 0.3;
  off.object_support.stiffness_N_per_m1_5 = 1.0;
  PlantConfig on = baseConfig();
  on.joint_position_noise_rad = off.joint_position_noise_rad = 1e-4;  // the noise stream too
  on.sensor_latency_cycles = off.sensor_latency_cycles = 1;
  SimbodyPlant a(on), b(off);
  const JointVector q0 = wbc::sim::standingPosture();
  a.reset(q0);
  b.reset(q0);
  Hold ha(a, q0), hb(b, q0);
  bool identical = true;
  for (int i = 0; i < 300; ++i) {
    if (i == 150) {
      a.setExternalForce(Eigen::Vector3d(50.0, 20.0, 0.0));
      b.setExternalForce(Eigen::Vector3d(50.0, 20.0, 0.0));
    }
    ha.run(1);
    hb.run(1);
    identical = identical && sameTruth(a.truth(), b.truth()) && sameSensors(a.sensors(), b.sensors());
  }
  CHECK(identical);
  CHECK(a.stats().integrator_steps == b.stats().integrator_steps);
  // THEN the CoM is the robot's, as the core computes it from its own model.
  const GroundTruth t = a.truth();
  CHECK((t.com_W - coreCom(t)).norm() < 1e-9);
  CHECK((t.com_W - robotAt(t).centerOfMass()).norm() < 1e-12);
  CHECK(t.mass_kg == doctest::Approx(76.4).epsilon(1e-9));
}

// ---- (b) the bar held while standing ------------------------------------------------------

TEST_CASE("GIVEN a 1 kg bar with a 4 kg payload grasped at t = 0 WHEN the robot stands under a joint PD hold THEN the feet carry robot + bar and the hands the bar") {
  const PlantConfig c = barConfig(4.0);
  SimbodyPlant plant(c);
  const JointVector q0 = wbc::sim::barHoldPosture();
  plant.reset(q0);
  const ObjectTruth start = plant.objectTruth(PlantObject::kBar);
  REQUIRE(start.hand[kR].engaged);
  REQUIRE(start.hand[kL].engaged);
  CHECK(start.mass_kg == doctest::Approx(5.0));
  // THEN at t = 0 the handles are the TCP frames (bar frame between them, y from right to left).
  {
    const GroundTruth t = plant.truth();
    wbc::sim::SimbodyRobot& ref = robotAt(t);
    const Eigen::Vector3d pR = ref.framePose(kTcpName[kR]).translation, pL = ref.framePose(kTcpName[kL]).translation;
    CHECK((start.position_W - 0.5 * (pR + pL)).norm() < 1e-12);
    CHECK(start.handle_spacing_m == doctest::Approx((pL - pR).norm()).epsilon(1e-12));
    CHECK((start.orientation_W * Eigen::Vector3d::UnitY() - (pL - pR).normalized()).norm() < 1e-12);
    for (std::size_t h : {kR, kL}) {
      CHECK((start.hand[h].handle_position_W - ref.framePose(kTcpName[h]).translation).norm() < 1e-12);
      CHECK((start.hand[h].handle_orientation_W.toRotationMatrix() - ref.framePose(kTcpName[h]).rotation).norm() < 1e-12);
    }
  }
  Hold hold(plant, q0);
  hold.run(3000);  // settle (the PD-held robot sways slowly)
  // Average over 2 s: the sway's accelerations average out, the weights do not.
  const double robot_kg = plant.totalMass(), held_kg = 5.0;
  Eigen::Vector3d feet = Eigen::Vector3d::Zero(), hands = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  double worst_law = 0.0, worst_feet_now = 0.0;
  int n = 0;
  const double k = c.bar.grasp.stiffness_N_per_m;
  hold.run(2000, [&](int) {
    const GroundTruth t = plant.truth();
    const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
    wbc::sim::SimbodyRobot& ref = robotAt(t);
    const Eigen::Vector3d f_feet = feetForceW(plant);
    feet += f_feet;
    worst_feet_now = std::max(worst_feet_now, std::abs(f_feet.z() - (robot_kg + held_kg) * kG));
    const Eigen::Matrix3d R_bar = b.orientation_W.toRotationMatrix();
    for (std::size_t h : {kR, kL}) {
      const Eigen::Vector3d f = b.hand[h].wrench_W.head<3>();
      hands += f;
      // Statics of the bar: the moments of the hand wrenches about its CoM cancel.
      const Eigen::Vector3d p_tcp = ref.framePose(kTcpName[h]).translation;
      moment += b.hand[h].wrench_W.tail<3>() + (p_tcp - b.com_W).cross(f);
      // The bushing law from the geometry alone: handle centre on the bar's y axis, TCP from
      // an independent robot model; force = k (handle - TCP) (+ its small damping part).
      const double y = (h == kR ? -0.5 : 0.5) * b.handle_spacing_m;
      const Eigen::Vector3d p_handle = b.position_W + R_bar * Eigen::Vector3d(0.0, y, 0.0);
      worst_law = std::max(worst_law, (f - k * (p_handle - p_tcp)).norm());
    }
    ++n;
  });
  feet /= n;
  hands /= n;
  moment /= n;
  const GroundTruth t = plant.truth();
  const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
  MESSAGE("feet Fz mean " << feet.z() << " N vs (robot + bar) g " << (robot_kg + held_kg) * kG << " N, worst instant "
                          << worst_feet_now << " N; hands Fz " << hands.z() << " N vs -" << held_kg * kG
                          << " N; worst |f - k stretch| " << worst_law << " N; stretch R "
                          << b.hand[kR].stretch_W_m.norm() * 1e3 << " mm, L " << b.hand[kL].stretch_W_m.norm() * 1e3 << " mm");
  CHECK(feet.z() == doctest::Approx((robot_kg + held_kg) * kG).epsilon(0.002));
  CHECK(std::hypot(feet.x(), feet.y()) < 0.5);
  CHECK(worst_feet_now < 0.03 * (robot_kg + held_kg) * kG);
  // THEN the hands carry the bar: the object pulls them down with its weight.
  CHECK(hands.z() == doctest::Approx(-held_kg * kG).epsilon(0.003));
  CHECK(std::hypot(hands.x(), hands.y()) < 0.05 * held_kg * kG);
  CHECK(moment.norm() < 0.01 * held_kg * kG * 0.25);
  CHECK(worst_law < 0.5);  // N, of ~25 N per hand: the damping of the slow sway
  CHECK(b.hand[kL].wrench_W.z() < b.hand[kR].wrench_W.z());  // the payload sits towards the left
  CHECK(b.hand[kR].engaged);
  CHECK(b.hand[kL].engaged);
  // THEN GroundTruth's CoM and mass stay the robot's (the controller compares its own CoM).
  CHECK(t.mass_kg == doctest::Approx(robot_kg));
  CHECK((t.com_W - coreCom(t)).norm() < 1e-9);
  const Eigen::Vector3d system_com = (robot_kg * t.com_W + held_kg * b.com_W) / (robot_kg + held_kg);
  CHECK((system_com - t.com_W).norm() > 1e-3);  // the bar is ~0.2 m in front: ~1.2 cm of system CoM
}

// ---- (c) engagement, release, lost grasps -------------------------------------------------

TEST_CASE("GIVEN a bar placed off the hands WHEN both grasps are requested THEN they close only within the tolerance") {
  const BarPose grasped = graspedBarPose();
  struct Case {
    const char* what;
    Eigen::Vector3d shift_W;
    double twist_rad;  // about the bar's own y axis (the handles stay put, their frames turn)
    bool engages;
  };
  const Case cases[] = {{"5 cm in front", Eigen::Vector3d(0.05, 0.0, 0.0), 0.0, false},
                        {"1 cm in front", Eigen::Vector3d(0.01, 0.0, 0.0), 0.0, true},
                        {"turned 0.4 rad", Eigen::Vector3d::Zero(), 0.4, false},
                        {"turned 0.2 rad", Eigen::Vector3d::Zero(), 0.2, true}};
  for (const Case& k : cases) {
    CAPTURE(k.what);
    PlantConfig c = barConfig();
    c.bar.start_grasped = false;
    c.bar.handle_spacing_m = grasped.spacing_m;
    c.bar.initial_position_W = grasped.p_W + k.shift_W;
    c.bar.initial_orientation_W = grasped.R_W * Eigen::Quaterniond(Eigen::AngleAxisd(k.twist_rad, Eigen::Vector3d::UnitY()));
    SimbodyPlant plant(c);
    const JointVector q0 = wbc::sim::barHoldPosture();
    plant.reset(q0);
    CHECK_FALSE(plant.graspEngaged(Hand::kRight));
    plant.requestGrasp(Hand::kRight);
    plant.requestGrasp(Hand::kLeft);
    Hold hold(plant, q0);
    bool ever_engaged = false;
    hold.run(300, [&](int) { ever_engaged = ever_engaged || plant.graspEngaged(Hand::kRight) || plant.graspEngaged(Hand::kLeft); });
    CHECK(ever_engaged == k.engages);
    const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
    CHECK(b.hand[kR].grasp_requested);
    if (k.engages) {
      // THEN it holds where it closed (no snap): the bar hangs in the hands.
      CHECK(b.hand[kR].engaged);
      CHECK(b.hand[kL].engaged);
      CHECK((b.hand[kR].wrench_W.z() + b.hand[kL].wrench_W.z()) == doctest::Approx(-c.bar.mass_kg * kG).epsilon(0.05));
      CHECK(b.hand[kR].stretch_W_m.norm() < 1e-3);
    } else {
      // THEN the bar falls past the hands, which feel nothing.
      CHECK(b.position_W.z() < grasped.p_W.z() - 0.2);
      CHECK(b.hand[kR].wrench_W.norm() == 0.0);
      CHECK(b.hand[kL].wrench_W.norm() == 0.0);
    }
  }
}

TEST_CASE("GIVEN a held bar WHEN both hands release THEN it falls and comes to rest on the ground") {
  const PlantConfig c = barConfig();
  SimbodyPlant plant(c);
  const JointVector q0 = wbc::sim::barHoldPosture();
  plant.reset(q0);
  Hold hold(plant, q0);
  hold.run(300);
  REQUIRE(plant.graspEngaged(Hand::kRight));
  plant.releaseGrasp(Hand::kRight);
  plant.releaseGrasp(Hand::kLeft);
  CHECK_FALSE(plant.graspEngaged(Hand::kLeft));
  double max_speed = 0.0;
  hold.run(2500, [&](int) { max_speed = std::max(max_speed, plant.objectTruth(PlantObject::kBar).twist_W.head<3>().norm()); });
  const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
  const double drop_m = 0.81;  // barHoldPosture's TCP height
  MESSAGE("bar at rest: z " << b.position_W.z() << " m (radius " << c.bar.radius_m << "), ground force "
                            << b.ground_force_W.z() << " N, max speed " << max_speed << " m/s");
  CHECK(max_speed < std::sqrt(2.0 * kG * drop_m) * 1.05);  // no faster than free fall
  CHECK(b.twist_W.norm() < 2e-3);
  // Lying on its rod: a flat of the hexagons of points on the end circles, r cos 30 deg up.
  CHECK(b.position_W.z() == doctest::Approx(c.bar.radius_m * std::cos(M_PI / 6.0)).epsilon(0.03));
  CHECK(std::abs((b.orientation_W * Eigen::Vector3d::UnitY()).z()) < 0.01);   // horizontal
  CHECK(b.ground_force_W.z() == doctest::Approx(c.bar.mass_kg * kG).epsilon(0.01));
  CHECK(b.hand[kR].wrench_W.norm() == 0.0);
  CHECK_FALSE(b.hand[kR].grasp_lost);
}

TEST_CASE("GIVEN a grasp whose break limit is below its load WHEN the bar hangs in it THEN the grasp is lost and the bar falls") {
  PlantConfig c = barConfig(4.0);
  c.bar.grasp.break_distance_m = 2e-4;  // 10 N at 5e4 N/m; each hand carries ~25 N
  SimbodyPlant plant(c);
  const JointVector q0 = wbc::sim::barHoldPosture();
  plant.reset(q0);
  Hold hold(plant, q0);
  hold.run(200);
  const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
  CHECK(b.hand[kR].grasp_lost);
  CHECK(b.hand[kL].grasp_lost);
  CHECK_FALSE(b.hand[kR].grasp_requested);
  CHECK_FALSE(plant.graspEngaged(Hand::kLeft));
  CHECK(b.twist_W[2] < -0.5);  // falling
}

TEST_CASE("GIVEN a table top WHEN a bar drops onto it from above THEN it rests on it; WHEN a held bar starts inside its slab THEN the table does not shove it") {
  // From above: the table carries the bar.
  {
    PlantConfig c = baseConfig();
    c.bar.enabled = c.table.enabled = true;
    c.bar.start_grasped = false;
    c.bar.initial_position_W = Eigen::Vector3d(0.6, 0.0, c.table.top_height_m + 0.1);
    SimbodyPlant plant(c);
    Hold hold(plant, wbc::sim::barHoldPosture());
    hold.run(1500);
    const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
    CHECK(b.table_force_W.z() == doctest::Approx(c.bar.mass_kg * kG).epsilon(0.01));
    CHECK(b.ground_force_W.norm() == 0.0);
    CHECK(b.position_W.z() == doctest::Approx(c.table.top_height_m + c.bar.radius_m * std::cos(M_PI / 6.0)).epsilon(1e-3));
  }
  // From beside: a grasped bar (axis at 0.81 m, rod +-2 cm) under the default 0.85 m table
  // top moved to reach over the hands, within the slab's 5 cm, is not pushed up through it.
  {
    PlantConfig c = barConfig();
    c.table.enabled = true;
    c.table.centre_xy_W = Eigen::Vector2d(0.25, 0.0);
    SimbodyPlant plant(c);
    Hold hold(plant, wbc::sim::barHoldPosture());
    double table_force = 0.0;
    hold.run(300, [&](int) { table_force = std::max(table_force, plant.objectTruth(PlantObject::kBar).table_force_W.norm()); });
    CHECK(table_force == 0.0);
    CHECK(plant.graspEngaged(Hand::kRight));
    CHECK(plant.graspEngaged(Hand::kLeft));
  }
}

// ---- (d) the box: on the table, squeezed between the palms --------------------------------

TEST_CASE("GIVEN the default box on the default table WHEN the robot stands 1 s THEN the table carries the box, which does not move") {
  PlantConfig c = baseConfig();
  c.box.enabled = true;
  c.table.enabled = true;
  SimbodyPlant plant(c);
  const JointVector q0 = wbc::sim::standingPosture();
  plant.reset(q0);
  const ObjectTruth start = plant.objectTruth(PlantObject::kBox);
  CHECK(start.position_W.x() == doctest::Approx(0.40));
  CHECK(start.position_W.z() == doctest::Approx(c.table.top_height_m + 0.15).epsilon(1e-3));
  Hold hold(plant, q0);
  int slipping = 0;
  hold.run(1000, [&](int) { slipping += plant.objectTruth(PlantObject::kBox).support_slipping_points; });
  const ObjectTruth b = plant.objectTruth(PlantObject::kBox);
  MESSAGE("table force " << b.table_force_W.transpose() << " N, box moved " << (b.position_W - start.position_W).norm() * 1e3
                         << " mm");
  CHECK(b.table_force_W.z() == doctest::Approx(c.box.mass_kg * kG).epsilon(1e-3));
  CHECK(std::hypot(b.table_force_W.x(), b.table_force_W.y()) < 1e-6);
  CHECK((b.position_W - start.position_W).norm() < 1e-5);
  CHECK(b.twist_W.norm() < 1e-5);
  CHECK(slipping == 0);
  CHECK_FALSE(b.hand[kR].in_contact);
  CHECK(b.hand[kR].wrench_W.norm() == 0.0);
}

namespace {

/// Hand-space impedance of both arms (the rest of the robot under the joint PD hold): each
/// arm's joint torque J^T (K (x_d - x) - D v + f_squeeze n + f_ff; K_r log(R_d R^T) - D_r w)
/// plus its gravity torque, from an independent robot model in the plant's true state.
struct SqueezeRig {
  SqueezeRig(SimbodyPlant& p, const JointVector& q) : plant(p), hold(p, q) {
    const GroundTruth t = plant.truth();
    wbc::sim::SimbodyRobot& ref = robotAt(t);
    for (std::size_t h : {kR, kL}) {
      const wbc::sim::FramePose pose = ref.framePose(kTcpName[h]);
      x0[h] = pose.translation;
      // Palm normal (TCP z) exactly across the box (+y for the right hand), TCP x up.
      const Eigen::Vector3d z(0.0, h == kR ? 1.0 : -1.0, 0.0), x(0.0, 0.0, 1.0);
      R_d[h].col(0) = x;
      R_d[h].col(1) = z.cross(x);
      R_d[h].col(2) = z;
    }
  }
  void step(const Eigen::Vector3d* target, double squeeze_N, double lift_ff_N) {
    SimbodyPlant::Command cmd = wbc::sim::jointPdCommand(plant.sensors(), hold.q0, hold.kp, hold.kd);
    const GroundTruth t = plant.truth();
    wbc::sim::SimbodyRobot& ref = robotAt(t);
    const Eigen::VectorXd g = ref.gravityForces();
    for (std::size_t h : {kR, kL}) {
      const wbc::sim::FramePose pose = ref.framePose(kTcpName[h]);
      const Vector6d twist = ref.frameTwist(kTcpName[h]);
      const Eigen::MatrixXd J = ref.frameJacobian(kTcpName[h]);
      const Eigen::AngleAxisd err(R_d[h] * pose.rotation.transpose());
      Vector6d w;
      w.head<3>() = 1500.0 * (target[h] - pose.translation) - 60.0 * twist.head<3>() +
                    squeeze_N * pose.rotation.col(2) + Eigen::Vector3d(0.0, 0.0, lift_ff_N);
      w.tail<3>() = 30.0 * err.angle() * err.axis() - 1.0 * twist.tail<3>();
      const int first = h == kR ? 13 : 19;
      for (int j = first; j < first + 6; ++j) cmd.torque_Nm[j] = J.col(6 + j).dot(w) + g[6 + j];
    }
    plant.setCommand(cmd);
    plant.step();
  }
  SimbodyPlant& plant;
  Hold hold;
  std::array<Eigen::Vector3d, 2> x0{};
  std::array<Eigen::Matrix3d, 2> R_d{};
};

/// The squeeze-and-lift run: hands close on the box, squeeze, lift it 5 cm, hold.
struct SqueezeResult {
  ObjectTruth end;
  double lift_m = 0.0, max_slip_m = 0.0, normal_R_N = 0.0, normal_L_N = 0.0;
  double box_vs_palms_m_s = 0.0;  ///< |box centre velocity - mean palm velocity| at the end
  double rtf = 0.0;
};

SqueezeResult squeezeAndLift(double squeeze_N) {
  // The arms' posture puts the palms 2.5 cm outside a box centred between them; the box and
  // its table are placed there (the joint PD hold cannot balance the default box 0.4 m out).
  JointVector q0 = wbc::sim::standingPosture();
  q0[14] = 0.2;   // r_shoulder_roll, inwards
  q0[20] = -0.2;  // l_shoulder_roll
  q0[16] = q0[22] = -0.9;  // elbows
  SimbodyPlant probe(baseConfig());
  probe.reset(q0);
  wbc::sim::SimbodyRobot& ref = robotAt(probe.truth());
  const Eigen::Vector3d mid = 0.5 * (ref.framePose("r_hand_tcp").translation + ref.framePose("l_hand_tcp").translation);
  PlantConfig c = baseConfig();
  c.box.enabled = c.table.enabled = true;
  c.box.initial_position_W = Eigen::Vector3d(mid.x(), 0.0, 0.0);
  c.table.top_height_m = mid.z() - 0.5 * c.box.size_m.z();
  c.table.centre_xy_W = Eigen::Vector2d(mid.x() + 0.15, 0.0);
  SimbodyPlant plant(c);
  plant.reset(q0);
  SqueezeRig rig(plant, q0);
  const double face_y = 0.5 * c.box.size_m.y();
  std::array<Eigen::Vector3d, 2> target = rig.x0;
  auto smooth = [](double s) { s = std::clamp(s, 0.0, 1.0); return s * s * (3.0 - 2.0 * s); };
  SqueezeResult r;
  const double half_weight = 0.5 * c.box.mass_kg * kG;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 3300; ++i) {
    const double t = 1e-3 * i;
    double squeeze = 0.0, lift_ff = 0.0;
    for (std::size_t h : {kR, kL}) {
      const double y_face = h == kR ? -face_y : face_y;
      target[h] = rig.x0[h];
      target[h].y() = rig.x0[h].y() + (y_face - rig.x0[h].y()) * smooth(t / 0.5);  // close: 0-0.5 s
      target[h].z() = rig.x0[h].z() + 0.05 * smooth((t - 1.3) / 1.0);                // lift: 1.3-2.3 s
    }
    squeeze = squeeze_N * smooth((t - 0.5) / 0.4);  // squeeze: 0.5-0.9 s
    lift_ff = half_weight * smooth((t - 1.3) / 1.0);
    rig.step(target.data(), squeeze, lift_ff);
    if (i == 1200) plant.markGraspClosed();  // squeeze closed, box still on the table
    if (i > 1200) {
      const ObjectTruth b = plant.objectTruth(PlantObject::kBox);
      r.max_slip_m = std::max({r.max_slip_m, b.hand[kR].palm_slip_m, b.hand[kL].palm_slip_m});
    }
  }
  r.rtf = 3.3 / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.end = plant.objectTruth(PlantObject::kBox);
  {
    wbc::sim::SimbodyRobot& now = robotAt(plant.truth());
    const Eigen::Vector3d v_palms = 0.5 * (now.frameTwist("r_hand_tcp").head<3>() + now.frameTwist("l_hand_tcp").head<3>());
    r.box_vs_palms_m_s = (r.end.twist_W.head<3>() - v_palms).norm();
  }
  r.lift_m = r.end.position_W.z() - (c.table.top_height_m + 0.5 * c.box.size_m.z());
  r.normal_R_N = -r.end.hand[kR].wrench_W.y();  // the box pushes the right palm towards -y
  r.normal_L_N = r.end.hand[kL].wrench_W.y();
  return r;
}

}  // namespace

TEST_CASE("GIVEN the box on a table between the palms WHEN a 50 N squeeze lifts it 5 cm THEN friction holds it and the palms slip < 1 mm") {
  const SqueezeResult r = squeezeAndLift(50.0);
  const ObjectTruth& b = r.end;
  MESSAGE("lifted " << r.lift_m * 1e3 << " mm, table force " << b.table_force_W.z() << " N, max palm slip "
                    << r.max_slip_m * 1e3 << " mm, squeeze R " << r.normal_R_N << " L " << r.normal_L_N
                    << " N, palm points R " << b.hand[kR].contact_points << " slipping " << b.hand[kR].slipping_points
                    << ", box vs palms " << r.box_vs_palms_m_s << " m/s, RTF " << r.rtf);
  CHECK(r.lift_m > 0.04);  // of the 5 cm commanded (the arms' impedance sags under the box)
  CHECK(b.table_force_W.norm() == 0.0);
  CHECK(r.max_slip_m < 1e-3);
  CHECK(r.box_vs_palms_m_s < 1e-3);  // it moves with the hands (the PD-held robot sways)
  // THEN the palms carry the box: their vertical forces sum to its weight (held still).
  CHECK((b.hand[kR].wrench_W.z() + b.hand[kL].wrench_W.z()) == doctest::Approx(-3.0 * kG).epsilon(0.03));
  CHECK(r.normal_R_N == doctest::Approx(50.0).epsilon(0.15));
  CHECK(r.normal_L_N == doctest::Approx(50.0).epsilon(0.15));
  CHECK(b.hand[kR].slipping_points == 0);
  CHECK(b.hand[kL].slipping_points == 0);
}

TEST_CASE("GIVEN the box between the palms WHEN the squeeze is too weak (mu f_n < m g / 2) THEN the palms slide up the box, which stays on the table") {
  const SqueezeResult r = squeezeAndLift(8.0);  // 0.9 x 8 N = 7.2 N < 14.7 N per palm
  const ObjectTruth& b = r.end;
  MESSAGE("lifted " << r.lift_m * 1e3 << " mm, table force " << b.table_force_W.z() << " N, max palm slip "
                    << r.max_slip_m * 1e3 << " mm");
  CHECK(r.max_slip_m > 0.03);  // most of the 5 cm lift
  CHECK(r.lift_m < 0.005);
  CHECK(b.table_force_W.z() > 10.0);
}

// ---- (e) bad configuration ----------------------------------------------------------------

TEST_CASE("smoke: GIVEN a bad object configuration WHEN a plant is built THEN std::invalid_argument names the field") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Bad {
    std::function<void(PlantConfig&)> set;
    const char* field;
  };
  const std::vector<Bad> bad = {
      {[](PlantConfig& c) { c.bar.length_m = -0.6; }, "bar.length_m"},
      {[](PlantConfig& c) { c.bar.radius_m = 0.0; }, "bar.radius_m"},
      {[&](PlantConfig& c) { c.bar.mass_kg = nan; }, "bar.mass_kg"},
      {[](PlantConfig& c) { c.bar.handle_spacing_m = 0.7; }, "bar.handle_spacing_m"},
      {[](PlantConfig& c) { c.bar.payload_mass_kg = -4.0; }, "bar.payload_mass_kg"},
      {[&](PlantConfig& c) { c.bar.payload_offset_bar_m.x() = inf; }, "bar.payload_offset_bar_m"},
      {[](PlantConfig& c) { c.bar.initial_orientation_W = Eigen::Quaterniond(0, 0, 0, 0); }, "bar.initial_orientation_W"},
      {[](PlantConfig& c) { c.bar.grasp.stiffness_N_per_m = 0.0; }, "bar.grasp.stiffness_N_per_m"},
      {[](PlantConfig& c) { c.bar.grasp.rot_stiffness_Nm_per_rad[2] = -1.0; }, "bar.grasp.rot_stiffness_Nm_per_rad[2]"},
      {[](PlantConfig& c) { c.bar.grasp.rot_damping_Nm_s_per_rad[0] = -1.0; }, "bar.grasp.rot_damping_Nm_s_per_rad[0]"},
      {[](PlantConfig& c) { c.bar.grasp.engage_angle_rad = 4.0; }, "bar.grasp.engage_angle_rad"},
      {[&](PlantConfig& c) { c.bar.grasp.break_distance_m = inf; }, "bar.grasp.break_distance_m"},
      {[](PlantConfig& c) { c.box.size_m.y() = 0.0; }, "box.size_m[1]"},
      {[](PlantConfig& c) { c.box.mass_kg = -3.0; }, "box.mass_kg"},
      {[](PlantConfig& c) { c.table.enabled = false; }, "box.rest_on_table"},
      {[](PlantConfig& c) { c.box.bottom_points = 1; }, "box.bottom_points"},
      {[](PlantConfig& c) { c.box.palm.points_x = 100; }, "box.palm.points_x"},
      {[](PlantConfig& c) { c.box.palm.friction_static = 0.5; }, "box.palm.friction_static"},
      {[&](PlantConfig& c) { c.box.palm.stiffness_N_per_m1_5 = nan; }, "box.palm.stiffness_N_per_m1_5"},
      {[](PlantConfig& c) { c.table.size_xy_m.x() = -1.0; }, "table.size_xy_m.x"},
      {[](PlantConfig& c) { c.table.thickness_m = 0.0; }, "table.thickness_m"},
      {[](PlantConfig& c) { c.object_support.friction_dynamic = 0.0; }, "object_support.friction_dynamic"},
      {[](PlantConfig& c) { c.object_support.tangential_damping_N_s_per_m = -1.0; }, "object_support.tangential_damping_N_s_per_m"},
  };
  for (const Bad& b : bad) {
    PlantConfig c = allObjectsConfig();
    b.set(c);
    CAPTURE(b.field);
    std::string message;
    try {
      SimbodyPlant plant(c);
    } catch (const std::invalid_argument& e) {
      message = e.what();
    }
    CHECK(message.find(b.field) != std::string::npos);
  }
}

TEST_CASE("smoke: GIVEN objects WHEN reset() is given a placement that cannot be THEN it names the field and the plant runs on as before") {
  const PlantConfig c = allObjectsConfig();
  SimbodyPlant plant(c);
  Hold hold(plant, wbc::sim::barHoldPosture());
  hold.run(20);
  const GroundTruth before = plant.truth();
  auto message = [&](const JointVector& q) {
    try {
      plant.reset(q);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // standingPosture()'s TCPs are 0.69 m apart: more than the 0.6 m bar.
  const std::string spacing = message(wbc::sim::standingPosture());
  CHECK(spacing.find("bar.handle_spacing_m") != std::string::npos);
  CHECK(spacing.find("bar.length_m") != std::string::npos);
  CHECK(sameTruth(plant.truth(), before));
  hold.run(20);
  CHECK(plant.graspEngaged(Hand::kRight));

  PlantConfig off_table = c;
  off_table.box.initial_position_W.x() = 2.0;
  CHECK_THROWS_WITH_AS(SimbodyPlant{off_table}, doctest::Contains("box.initial_position_W"), std::invalid_argument);
  PlantConfig tilted = c;
  tilted.box.initial_orientation_W = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  CHECK_THROWS_WITH_AS(SimbodyPlant{tilted}, doctest::Contains("box.initial_orientation_W"), std::invalid_argument);
}

// ---- (f) energy ---------------------------------------------------------------------------

TEST_CASE("GIVEN a free bar dropped 0.3 m onto the ground WHEN contact has no dissipation THEN its energy never grows; with the default dissipation it settles") {
  for (bool dissipative : {false, true}) {
    CAPTURE(dissipative);
    PlantConfig c = baseConfig();
    c.bar.enabled = true;
    c.bar.start_grasped = false;
    c.bar.initial_position_W = Eigen::Vector3d(1.0, 0.0, 0.3 + c.bar.radius_m);  // beside the robot, 0.3 m up
    c.bar.initial_orientation_W = Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitX()));  // one end first
    if (!dissipative) {
      c.object_support.dissipation_s_per_m = 0.0;
      c.object_support.tangential_damping_N_s_per_m = 0.0;
    }
    SimbodyPlant plant(c);
    const JointVector q0 = wbc::sim::barHoldPosture();
    plant.reset(q0);
    const double m = c.bar.mass_kg, L = c.bar.length_m, r = c.bar.radius_m;
    const double e0 = barEnergy(plant.objectTruth(PlantObject::kBar), m, L, r);
    double e_max = e0, z_max_after_impact = 0.0;
    bool impacted = false, finite = true;
    Hold hold(plant, q0);
    hold.run(3000, [&](int) {
      const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
      finite = finite && b.twist_W.allFinite() && b.position_W.allFinite();
      e_max = std::max(e_max, barEnergy(b, m, L, r));
      impacted = impacted || b.ground_force_W.z() > 0.0;
      if (impacted) z_max_after_impact = std::max(z_max_after_impact, b.com_W.z());
    });
    const ObjectTruth b = plant.objectTruth(PlantObject::kBar);
    const double e_end = barEnergy(b, m, L, r), e_rest = m * kG * r * std::cos(M_PI / 6.0);
    MESSAGE(std::string(dissipative ? "dissipative" : "no dissipation") << ": E0 " << e0 << " J, max " << e_max << " J, end " << e_end
                                                             << " J (at rest on the ground " << e_rest << " J)");
    REQUIRE(finite);
    REQUIRE(impacted);
    // Kinetic + gravity energy leaves out the contact springs' (>= 0): it must never exceed E0.
    CHECK(e_max <= e0 * (1.0 + 1e-4));
    CHECK(z_max_after_impact <= c.bar.initial_position_W.z() + 1e-6);
    if (dissipative) {
      CHECK(b.twist_W.norm() < 2e-3);
      CHECK(e_end - e_rest < 1e-3);
      CHECK(b.com_W.z() == doctest::Approx(r * std::cos(M_PI / 6.0)).epsilon(0.03));
    }
  }
}
