#pragma once
/// wbc::sim::SimbodyRobot: a Simbody multibody model of a URDF robot, built with Simbody's
/// own code straight from the urdfdom tree. It shares NOTHING with wbc_core's Model or its
/// algorithms (only the plain RobotState struct and the RobotDescription name lists), so it
/// is an independent reference for the core's dynamics (tests/host/test_simbody_crosscheck)
/// and the base of the host simulator (contact, joint torques and integration go on top).
///
/// Host only: allocates and throws.
///
/// ---- How the URDF becomes a Simbody tree -------------------------------------------------
///  * Every URDF link is one Simbody MobilizedBody whose body frame B is the link frame.
///  * The base link (config.base_link) is on a MobilizedBody::Free from Ground, with both
///    mobilizer frames identity: F = Ground, M = B (the base link frame).
///  * revolute/continuous joints in config.joint_names -> MobilizedBody::Pin. The Pin turns
///    about the common Z of its frames F and M, so the URDF axis a (in the joint frame J,
///    which coincides with the child link frame at q = 0) is aligned with Z by
///    R_JA = Rotation(UnitVec3(a), ZAxis):  X_PF = X_PJ * (R_JA, 0),  X_BM = (R_JA, 0).
///    Then X_PB(q) = X_PJ * Rot(a, q), which is the URDF convention; the Pin's q and u are the
///    joint angle and rate with the URDF sign.
///  * fixed joints and config.locked_joints -> MobilizedBody::Weld with
///    X_PF = X_PJ * Rot(a, lock angle), X_BM = identity.
///  * links without <inertial> (or mass 0) are Body::Massless. They are accepted only on a
///    Weld or when their movable joint carries mass further out (a subtree mass check).
///  * mass properties: the URDF inertia is about the CoM in the inertial frame I; it is
///    re-expressed in the link frame (Inertia::reexpress(R_IL)) and shifted from the CoM to
///    the link origin (Inertia::shiftFromMassCenter), then MassProperties(m, com_L, I_Lo_L).
///  * Force::Gravity with config.gravity_W (default (0, 0, -9.81): World = Ground, z up).
///
/// ---- Coordinates: core order vs Simbody order  (the whole mapping, in one place) ---------
///  Core generalised velocity  v = (xdot_b (3), w_b (3), qdot (NJ in config.joint_names order)),
///  xdot_b the velocity of the base frame origin and w_b the base angular velocity, both in W.
///  Simbody u: mobilities in MobilizedBodyIndex order. The Free mobilizer's six u are
///  (w_FM, v_FM) expressed in F (MobilizedBody_Free.h); with F = Ground and M = base frame
///  these are (w_b, xdot_b) -- the same numbers as the core's, ANGULAR FIRST. Each Pin has one
///  u = qdot of its joint. Welds have none. So v_simbody = P v_core with P a pure permutation:
///      u[baseU + 0..2] = v[3..5]   (w_b)
///      u[baseU + 3..5] = v[0..2]   (xdot_b)
///      u[pinU(k)]      = v[6 + k]  (joint k of config.joint_names)
///  simbodyUIndex(i) returns the Simbody u index of core velocity index i; toSimbodyU() and
///  toCoreOrder() apply P and P^T (P^T also maps Simbody generalised forces to core order, as
///  P is orthogonal: f_core = P^T f_sim). Consequently M_core = P^T M_sim P, J_core = R J_sim P
///  with R swapping the (angular, linear) row blocks of Simbody's frame Jacobian to the core's
///  (linear, angular), and Jdot*v, bias forces and gravity permute the same way.
///  Simbody q: the Free mobilizer (quaternion mode, the default; Euler-angle mode is rejected)
///  has q = (quaternion w, x, y, z; position x, y, z), q = the joint angle for each Pin.
///
/// All accessors below return the CORE's conventions: twists/Jacobian rows (linear; angular)
/// in W, columns in core velocity order, joints in config.joint_names order.
///
/// ---- Extra bodies (a simulator's objects) ---------------------------------------------------
///  A simulator may add its own MobilizedBodies (e.g. a held object on a Free mobilizer) to
///  matter() between construction (config.finalize = false) and finalize(). They come after
///  the robot's bodies, so their u follow the robot's nv() mobilities (u >= nv()). Every
///  quantity below is the ROBOT's: mass, CoM and its Jacobian sum over the robot's bodies only;
///  toCoreOrder() takes a Simbody u-order vector of the whole system and returns the robot's
///  part, toSimbodyU() puts zeros on the extra mobilities; the mass matrix, Jacobians and bias
///  forces are the robot's rows and columns (the tree has no coupling to a separate Free body).
#include <Simbody.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "wbc/core/robot_description.hpp"
#include "wbc/core/robot_state.hpp"

namespace urdf {
class ModelInterface;
}

namespace wbc::sim {

/// Any URDF or configuration the Simbody model cannot be built from, or a misuse of the API.
class SimbodyRobotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LockedJointSpec {
  std::string name;
  double position_rad = 0.0;  ///< the angle the joint is welded at
};

struct SimbodyRobotConfig {
  std::string base_link = "pelvis";
  /// Movable joints in core order (controller and bus order). Every revolute/continuous
  /// URDF joint must be here or in locked_joints.
  std::vector<std::string> joint_names;
  std::vector<LockedJointSpec> locked_joints;
  Eigen::Vector3d gravity_W = Eigen::Vector3d(0.0, 0.0, -9.81);
  /// false: build the tree and gravity but leave realizeTopology to finalize(), so that a
  /// simulator can add its own force elements (contact, actuators) to forces() first.
  bool finalize = true;

  /// Joint names, base link and locked joints from a core robot description.
  static SimbodyRobotConfig fromDescription(const wbc::RobotDescription& description);
};

/// Pose of a frame in World: p_W = rotation * p_frame + translation.
struct FramePose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// A frame rigidly attached to a Simbody body: X_BF is its placement in the body frame.
struct SimbodyFrame {
  SimTK::MobilizedBodyIndex body;
  SimTK::Transform X_BF;
};

class SimbodyRobot {
 public:
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  SimbodyRobot(const std::string& urdf_path, const SimbodyRobotConfig& config);
  SimbodyRobot(const urdf::ModelInterface& urdf, const SimbodyRobotConfig& config);
  /// Convenience form: joints locked at 0, base link "pelvis", default gravity.
  SimbodyRobot(const std::string& urdf_path, const std::vector<std::string>& locked_joint_names,
               const std::vector<std::string>& joint_names);

  // Simbody subsystems hold references into the system: neither copyable nor movable.
  SimbodyRobot(const SimbodyRobot&) = delete;
  SimbodyRobot& operator=(const SimbodyRobot&) = delete;

  // ---- Simbody objects, for extension (add forces before finalize()) ---------------------
  SimTK::MultibodySystem& system() { return system_; }
  const SimTK::MultibodySystem& system() const { return system_; }
  SimTK::SimbodyMatterSubsystem& matter() { return matter_; }
  const SimTK::SimbodyMatterSubsystem& matter() const { return matter_; }
  SimTK::GeneralForceSubsystem& forces() { return forces_; }
  const SimTK::Force::Gravity& gravity() const { return gravity_; }
  const SimTK::MobilizedBody::Free& baseMobilizer() const { return base_; }

  /// realizeTopology + realizeModel, builds the index tables, sets the all-zero state
  /// (identity base pose). Called by the constructor unless config.finalize == false.
  void finalize();
  bool finalized() const { return finalized_; }

  /// The working state. setState() realizes it to Stage::Velocity; if you change it
  /// yourself, realize it before calling the accessors below.
  SimTK::State& state();
  const SimTK::State& state() const;

  // ---- sizes and the core <-> Simbody mapping (needs finalize()) -------------------------
  int numJoints() const { return static_cast<int>(joint_names_.size()); }
  int nv() const { return 6 + numJoints(); }  ///< the robot's mobilities (== Simbody nu without extra bodies)
  /// Bodies of the robot, Ground included: MobilizedBodyIndex 0 .. numRobotBodies() - 1. Bodies
  /// with a larger index were added by the user (see "Extra bodies" above).
  int numRobotBodies() const { return num_robot_bodies_; }
  bool isRobotBody(SimTK::MobilizedBodyIndex body) const {
    return body.isValid() && static_cast<int>(body) > 0 && static_cast<int>(body) < num_robot_bodies_;
  }  ///< a body of the robot: neither Ground nor an extra body
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  SimTK::MobilizedBodyIndex baseBody() const { return base_.getMobilizedBodyIndex(); }
  /// Body moved by core joint k (its Pin).
  SimTK::MobilizedBodyIndex jointBody(int k) const;
  /// Simbody u index of core velocity index i (0 <= i < nv()), see the table above.
  int simbodyUIndex(int core_index) const;
  /// Simbody q index of core joint k.
  int simbodyQIndexOfJoint(int k) const;
  /// P v_core: a core-order velocity-like vector to Simbody u order (size: the system's nu,
  /// zero on extra bodies' mobilities).
  SimTK::Vector toSimbodyU(const Eigen::VectorXd& core) const;
  /// P^T u_like: Simbody u-order vector (speeds, accelerations, generalised forces) of the whole
  /// system (size nu) to core order (size nv(): the robot's entries).
  Eigen::VectorXd toCoreOrder(const SimTK::Vector& u_like) const;
  double totalMass() const;  ///< the robot's bodies only, kg

  // ---- frames: any URDF link is a frame ---------------------------------------------------
  bool hasLink(const std::string& link) const { return link_body_.count(link) != 0; }
  SimbodyFrame frame(const std::string& link) const;
  /// URDF name of the link a Simbody body was made from.
  const std::string& linkOfBody(SimTK::MobilizedBodyIndex body) const;

  // ---- state ---------------------------------------------------------------------------
  /// Sets q and u from a core state (base quaternion normalised) and realizes Velocity.
  void setState(const Eigen::Vector3d& base_position_W, const Eigen::Quaterniond& base_orientation_W,
                const Eigen::VectorXd& joint_position_rad, const Vector6d& base_twist_W,
                const Eigen::VectorXd& joint_velocity_rad_s);
  template <int NJ>
  void setState(const wbc::RobotState<NJ>& s) {
    checkJointCount(NJ);
    setState(s.base_position_W, s.base_orientation_W, s.joint_position_rad, s.base_twist_W, s.joint_velocity_rad_s);
  }
  /// Reads the core state back from the Simbody state (quaternion normalised).
  void getState(Eigen::Vector3d& base_position_W, Eigen::Quaterniond& base_orientation_W,
                Eigen::VectorXd& joint_position_rad, Vector6d& base_twist_W,
                Eigen::VectorXd& joint_velocity_rad_s) const;
  template <int NJ>
  void getState(wbc::RobotState<NJ>& s) const {
    checkJointCount(NJ);
    Eigen::VectorXd q, qd;
    getState(s.base_position_W, s.base_orientation_W, q, s.base_twist_W, qd);
    s.joint_position_rad = q;
    s.joint_velocity_rad_s = qd;
  }

  // ---- quantities in core conventions (after setState, state realized to Velocity) --------
  FramePose framePose(const std::string& link) const;
  /// (velocity of the frame origin; angular velocity), in W.
  Vector6d frameTwist(const std::string& link) const;
  /// 6 x nv mixed frame Jacobian: rows (linear; angular) in W, core column order.
  Eigen::MatrixXd frameJacobian(const std::string& link) const;
  /// Jdot * v of the frame Jacobian (linear; angular): the frame-origin acceleration at vdot = 0.
  Vector6d frameBiasAcceleration(const std::string& link) const;
  /// The robot's CoM in W (robot bodies only), and its velocity; of state(), or of any state of
  /// this system realized to Position (Velocity for the velocity).
  Eigen::Vector3d centerOfMass() const;
  Eigen::Vector3d centerOfMassVelocity() const;
  Eigen::Vector3d centerOfMass(const SimTK::State& s) const;
  Eigen::Vector3d centerOfMassVelocity(const SimTK::State& s) const;
  /// 3 x nv, the mass-weighted sum of the body mass-centre station Jacobians.
  Eigen::MatrixXd comJacobian() const;
  /// Jdot_com * v.
  Eigen::Vector3d comBiasAcceleration() const;
  /// nv x nv joint-space inertia (Simbody calcM, permuted).
  Eigen::MatrixXd massMatrix() const;
  /// C(q, v) v + g(q) of  M vdot + C v + g = (0, tau) + tau_ext: Simbody's inverse dynamics
  /// residual at udot = 0 with the gravity body forces applied (residual = f_inertial - f_gravity).
  Eigen::VectorXd biasForces() const;
  /// g(q) alone: minus the generalised gravity force, -J^T F_gravity.
  Eigen::VectorXd gravityForces() const;

 private:
  void build(const urdf::ModelInterface& urdf, const SimbodyRobotConfig& config);
  void requireFinalized(const char* what) const;
  void checkJointCount(int nj) const;
  template <class OfMassCenter>
  Eigen::Vector3d massWeightedMean(const SimTK::State& s, OfMassCenter of_mass_center) const;

  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  SimTK::MobilizedBody::Free base_;
  SimTK::State state_;
  bool finalized_ = false;

  std::vector<std::string> joint_names_;                 // core order
  std::vector<SimTK::MobilizedBodyIndex> joint_body_;    // core joint k -> its Pin body
  std::map<std::string, SimTK::MobilizedBodyIndex> link_body_;
  std::vector<std::string> body_link_;                   // MobilizedBodyIndex -> link name ("" for Ground)
  std::vector<int> core_to_u_;                           // core velocity index -> Simbody u index
  std::vector<int> joint_q_;                             // core joint k -> Simbody q index
  int num_robot_bodies_ = 1;                             // Ground + the URDF's links
};

}  // namespace wbc::sim
