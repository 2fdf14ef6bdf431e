#pragma once
/// Held objects of the SimbodyPlant: their configuration (PlantConfig::bar, ::box, ::table,
/// ::object_support) and their ground truth (SimbodyPlant::objectTruth()). Host only.
/// docs/simulator.md, "Held objects", gives the models, every default and where it comes from.
///
/// Frames: W is the plant's world (z up; after reset() the robot stands with the midpoint of
/// its sole centres at x = y = 0, facing +x). The bar frame has the rod along its y axis,
/// origin midway between the handles; the box frame is at the box centre, its faces normal to
/// its axes, the squeezed faces at +-y. A hand's TCP frame is the URDF link r_hand_tcp /
/// l_hand_tcp (its +z points towards the other hand, out of the palm).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace wbc::sim {

/// The index of every per-hand array of the held objects. The order is the core's
/// end-effector order (toro_like::kFrameNames lists r_hand_tcp before l_hand_tcp): RIGHT
/// FIRST. (The foot arrays of GroundTruth and the foot F/T are [0] left, [1] right.)
enum class Hand : std::uint8_t { kRight = 0, kLeft = 1 };
inline constexpr int kNumHands = 2;
inline constexpr std::size_t handIndex(Hand hand) { return static_cast<std::size_t>(hand); }

enum class PlantObject : std::uint8_t { kBar = 0, kBox = 1 };

/// The 6-D spring-damper a closed hand makes around its handle, between the hand TCP frame F
/// and the grasp frame M on the bar (the handle frame, or where the hand was on it when the
/// grasp closed: see SimbodyPlant::requestGrasp). Force on the hand k (p_M - p_F) + d (v_M -
/// v_F) at the TCP origin; moment from the potential 1/2 theta^T K_r theta, theta = log(R_FM)
/// (exact, conservative), plus damping on the relative angular velocity; the bar gets the
/// opposite.
struct GraspBushingConfig {
  /// Translational stiffness, N/m (isotropic). Of the order of a rubber-padded power grasp
  /// (pad shear plus finger compliance, ~3e4-1e5 N/m); the order of the palm pad's linearised
  /// normal stiffness (7.5e4 N/m at 50 N, PalmContactConfig).
  double stiffness_N_per_m = 5.0e4;
  /// Translational damping, N s/m: damping ratio ~0.5 of the hand (0.8 kg) on the bushing.
  double damping_N_s_per_m = 200.0;
  /// Rotational stiffness about the handle frame's x, y, z, N m/rad (z: along the bar).
  /// Bending: the fingers clamp the handle over the hand's width L ~ 8 cm with the pads'
  /// NORMAL stiffness (a rigid-fingered gripper with 2-3 mm rubber pads, k_n ~ 1e6 N/m per
  /// pad side), k_n L^2 / 12 ... k_n (L/2)^2 = 500-1600: 1000. (A soft human-like palm, k r^2
  /// with the shear stiffness, would give ~100: the bar would then tilt in the hands by
  /// ~0.03 rad under the moments of a 4 kg load shared unevenly.) Twist about the handle
  /// axis is held only by the wrap's shear: 20.
  Eigen::Vector3d rot_stiffness_Nm_per_rad = Eigen::Vector3d(1000.0, 1000.0, 20.0);
  /// Rotational damping about the same axes, N m s/rad: bending ~0.8 of critical for the hand
  /// (~1e-3 kg m^2: 2 x 0.8 sqrt(1000 x 1e-3)), twist ~critical for the bar's own axial
  /// inertia (2e-4 kg m^2).
  Eigen::Vector3d rot_damping_Nm_s_per_rad = Eigen::Vector3d(1.6, 1.6, 0.1);
  /// A requested grasp closes only with the TCP this close to its handle frame.
  double engage_distance_m = 0.02;
  double engage_angle_rad = 0.3;
  /// An engaged grasp is lost (disengages, the request is cleared) when stretched further:
  /// 0.01 m = 500 N at the default stiffness (about a human power grasp's pull-out force,
  /// 10x a hand's share of experiment B's 5 kg), 0.35 rad (a twist of 7 N m, or far more
  /// bending than any hand can apply).
  double break_distance_m = 0.01;
  double break_angle_rad = 0.35;
};

/// A free rigid bar with two handles (experiments A, B, C and the sweep task).
struct BarConfig {
  bool enabled = false;
  double length_m = 0.6;   ///< rod length along the bar's y axis, centred on the bar frame
  /// Solid rod (its inertia); a hexagon of points on each end circle touches ground and table.
  double radius_m = 0.02;
  double mass_kg = 1.0;    ///< rod mass
  /// Distance between the handle centres, on the bar's y axis, symmetric about the origin
  /// (right handle at -y). 0: the distance of the two TCPs at reset(). At most length_m.
  double handle_spacing_m = 0.0;
  double payload_mass_kg = 0.0;  ///< 0: none; experiment B: 4 kg
  Eigen::Vector3d payload_offset_bar_m = Eigen::Vector3d::Zero();  ///< payload centre, bar frame
  /// Solid sphere (inertia 0.4 m r^2); its six extreme points touch ground and table too.
  double payload_radius_m = 0.05;
  /// true: at reset() the bar is placed in the hands (see SimbodyPlant::reset) and both grasps
  /// are engaged at t = 0. false: it starts at initial_position_W / initial_orientation_W
  /// (the bar frame in W), no grasp requested.
  bool start_grasped = true;
  Eigen::Vector3d initial_position_W = Eigen::Vector3d(0.6, 0.0, 0.02);  ///< on the floor in front
  Eigen::Quaterniond initial_orientation_W = Eigen::Quaterniond::Identity();
  GraspBushingConfig grasp;
};

/// The pad of one palm against the box: a rectangle in the TCP frame's x-y plane, centred on
/// the TCP origin, normal TCP +z. Stiffness, damping and friction are for the WHOLE palm, its
/// points_x * points_y points share them (like the soles).
struct PalmContactConfig {
  double length_x_m = 0.08, width_y_m = 0.06;
  int points_x = 3, points_y = 3;  ///< corners included, at least 2 x 2
  /// Hunt-Crossley, N/m^1.5, whole palm: 1.6e6 compresses the pad 1.0 mm at 50 N (a
  /// rubber-padded palm); linearised 7.5e4 N/m there.
  double stiffness_N_per_m1_5 = 1.6e6;
  double dissipation_s_per_m = 2.0;  ///< Hunt-Crossley c (as the soles)
  double friction_static = 0.9, friction_dynamic = 0.8;  ///< rubber on cardboard/wood
  /// Pad shear (stick spring), N/m, whole palm: 15 N (a palm's share of the 3 kg box) shears
  /// it 0.3 mm.
  double tangential_stiffness_N_per_m = 5.0e4;
  double tangential_damping_N_s_per_m = 100.0;  ///< ~0.25 of critical for the hand's 0.8 kg
};

/// A large box held only by squeezing its +-y faces between the palms.
struct BoxConfig {
  bool enabled = false;
  Eigen::Vector3d size_m = Eigen::Vector3d(0.3, 0.4, 0.3);  ///< along the box's x, y (between the palms), z
  double mass_kg = 3.0;  ///< uniform: the CoM is the box centre
  /// Box centre in W at reset(): 0.42 m in front of the pelvis, centred, at the TCP height of
  /// toro_like::standingPosture() (1.0 m); with rest_on_table only x, y are used.
  Eigen::Vector3d initial_position_W = Eigen::Vector3d(0.40, 0.0, 1.0);
  Eigen::Quaterniond initial_orientation_W = Eigen::Quaterniond::Identity();
  /// true: the box starts at rest on the table top (z from the table and its static
  /// penetration); needs table.enabled and x, y over the table top.
  bool rest_on_table = true;
  /// The box touches the table and the ground with a grid of bottom_points x bottom_points on
  /// its bottom face (corners included) and its four top corners (if it lands upside down).
  int bottom_points = 3;
  PalmContactConfig palm;
};

/// A fixed table: its top is a horizontal rectangle; a point touches it from above only.
struct TableConfig {
  bool enabled = false;
  /// Top height, m: the box's bottom at the default (its centre at 1.0 m, the hands' height).
  double top_height_m = 0.85;
  /// Top centre and size: x from 0.2 m (in front of the robot's knees) to 0.9 m, y +-0.4 m.
  Eigen::Vector2d centre_xy_W = Eigen::Vector2d(0.55, 0.0);
  Eigen::Vector2d size_xy_m = Eigen::Vector2d(0.7, 0.8);
  /// A point deeper than this below the top is under the table, not on it.
  double thickness_m = 0.05;
};

/// Objects (bar, box) against the table top and the ground plane z = 0. Values PER CONTACT
/// POINT (an object rests on few of them).
struct ObjectSupportContactConfig {
  /// Hunt-Crossley, N/m^1.5 per point: the box's 9 bottom points sink 0.22 mm on the table
  /// (wood, hard plastic).
  double stiffness_N_per_m1_5 = 1.0e6;
  double dissipation_s_per_m = 2.0;
  double friction_static = 0.5, friction_dynamic = 0.4;  ///< cardboard/wood/metal on wood
  double tangential_stiffness_N_per_m = 1.0e4;    ///< per point
  double tangential_damping_N_s_per_m = 50.0;     ///< per point: ~0.4 of critical for the box on 9
};

/// EVALUATION ONLY, never given to the controller: one hand and the object.
struct HandObjectTruth {
  /// What the object applies to the hand: (force; moment about the hand TCP origin), in W.
  /// Holding a bar still, the vertical forces of the two hands sum to minus its weight.
  Eigen::Matrix<double, 6, 1> wrench_W = Eigen::Matrix<double, 6, 1>::Zero();
  // ---- bar --------------------------------------------------------------------------------
  bool grasp_requested = false;  ///< requestGrasp() and not released (nor lost)
  bool engaged = false;          ///< the bushing is engaged (holds)
  bool grasp_lost = false;       ///< stretched beyond the break limit since the last request
  /// Deflection of the engaged bushing: grasp frame origin minus TCP origin (W), and its angle.
  Eigen::Vector3d stretch_W_m = Eigen::Vector3d::Zero();
  double stretch_angle_rad = 0.0;
  /// Handle frame X_W_handle (bar only).
  Eigen::Vector3d handle_position_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond handle_orientation_W = Eigen::Quaterniond::Identity();
  // ---- box --------------------------------------------------------------------------------
  bool in_contact = false;   ///< bar: engaged; box: some palm point touches the box
  int contact_points = 0;    ///< box: palm points touching
  int slipping_points = 0;   ///< box: of those, at the friction limit
  /// Box: displacement of the palm centre (TCP origin) in the box frame since
  /// markGraspClosed() (or reset()); palm_slip_m is its part in the face plane (box x, z).
  Eigen::Vector3d palm_slip_box_m = Eigen::Vector3d::Zero();
  double palm_slip_m = 0.0;
};

/// EVALUATION ONLY, never given to the controller: an object's state and its contacts.
struct ObjectTruth {
  PlantObject object = PlantObject::kBar;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();                  ///< object frame origin
  Eigen::Quaterniond orientation_W = Eigen::Quaterniond::Identity();     ///< R_W_object
  /// (linear velocity of the object frame origin; angular velocity), in W.
  Eigen::Matrix<double, 6, 1> twist_W = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Vector3d com_W = Eigen::Vector3d::Zero(), com_velocity_W = Eigen::Vector3d::Zero();
  double mass_kg = 0.0;  ///< bar: rod + payload
  double handle_spacing_m = 0.0;  ///< bar: in use (from the config or the TCPs at reset())
  std::array<HandObjectTruth, kNumHands> hand{};  ///< [handIndex(Hand::kRight)], [handIndex(Hand::kLeft)]
  Eigen::Vector3d table_force_W = Eigen::Vector3d::Zero();   ///< the table's force on the object
  Eigen::Vector3d ground_force_W = Eigen::Vector3d::Zero();  ///< the ground's force on the object
  int support_slipping_points = 0;  ///< object points slipping on the table or the ground
};

}  // namespace wbc::sim
