#include "simbody_robot.hpp"

#include <cmath>
#include <functional>
#include <set>
#include <urdf_model/model.h>

#include "urdf_loader.hpp"

namespace wbc::sim {
namespace {

using SimTK::MobilizedBody;
using SimTK::MobilizedBodyIndex;

SimTK::Transform toTransform(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  // SimTK::Quaternion is (w, x, y, z), scalar first.
  const SimTK::Rotation R{SimTK::Quaternion(r.w, r.x, r.y, r.z)};
  return SimTK::Transform(R, SimTK::Vec3(pose.position.x, pose.position.y, pose.position.z));
}

bool isMovable(int type) { return type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS; }

/// The link's mass properties about the link origin, in the link frame (Simbody's Body
/// frame convention), from the URDF inertia about the CoM in the inertial frame.
SimTK::Body linkBody(const urdf::Link& link) {
  if (!link.inertial || link.inertial->mass <= 0.0) return SimTK::Body::Massless();
  const urdf::Inertial& in = *link.inertial;
  const SimTK::Transform X_LI = toTransform(in.origin);  // inertial frame I in link frame L
  const SimTK::Inertia I_com_I(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  // reexpress(R_IL): from frame I to frame L, still about the CoM.
  const SimTK::Inertia I_com_L = I_com_I.reexpress(~X_LI.R());
  const SimTK::Vec3& com_L = X_LI.p();
  // Shift from the CoM to the link origin: p is the vector from the CoM to that point.
  const SimTK::Inertia I_origin_L = I_com_L.shiftFromMassCenter(-com_L, in.mass);
  return SimTK::Body::Rigid(SimTK::MassProperties(in.mass, com_L, I_origin_L));
}

double subtreeMass(const urdf::ModelInterface& urdf, const urdf::Link& link) {
  double m = (link.inertial && link.inertial->mass > 0.0) ? link.inertial->mass : 0.0;
  for (const auto& j : link.child_joints) {
    const auto child = urdf.getLink(j->child_link_name);
    if (child) m += subtreeMass(urdf, *child);
  }
  return m;
}

Eigen::Matrix3d toEigen(const SimTK::Rotation& R) {
  const SimTK::Mat33& m = R.asMat33();
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = m(i, j);
  return out;
}

Eigen::Vector3d toEigen(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

}  // namespace

SimbodyRobotConfig SimbodyRobotConfig::fromDescription(const wbc::RobotDescription& description) {
  SimbodyRobotConfig c;
  c.base_link = description.base_link;
  for (int k = 0; k < description.num_joints; ++k) c.joint_names.emplace_back(description.joint_names[k]);
  for (int k = 0; k < description.num_locked_joints; ++k)
    c.locked_joints.push_back({description.locked_joints[k].name, description.locked_joints[k].position_rad});
  return c;
}

SimbodyRobot::SimbodyRobot(const urdf::ModelInterface& urdf, const SimbodyRobotConfig& config)
    : matter_(system_), forces_(system_), gravity_(forces_, matter_, SimTK::Vec3(config.gravity_W[0], config.gravity_W[1], config.gravity_W[2])) {
  build(urdf, config);
  if (config.finalize) finalize();
}

SimbodyRobot::SimbodyRobot(const std::string& urdf_path, const SimbodyRobotConfig& config)
    : SimbodyRobot(*wbc::tools::readUrdfFile(urdf_path).urdfdomModel(), config) {}

namespace {
SimbodyRobotConfig makeConfig(const std::vector<std::string>& locked, const std::vector<std::string>& joints) {
  SimbodyRobotConfig c;
  c.joint_names = joints;
  for (const auto& n : locked) c.locked_joints.push_back({n, 0.0});
  return c;
}
}  // namespace

SimbodyRobot::SimbodyRobot(const std::string& urdf_path, const std::vector<std::string>& locked_joint_names,
                           const std::vector<std::string>& joint_names)
    : SimbodyRobot(urdf_path, makeConfig(locked_joint_names, joint_names)) {}

void SimbodyRobot::build(const urdf::ModelInterface& urdf, const SimbodyRobotConfig& config) {
  const std::string where = "SimbodyRobot(" + urdf.getName() + "): ";
  joint_names_ = config.joint_names;
  std::map<std::string, int> core_index;
  for (int k = 0; k < numJoints(); ++k)
    if (!core_index.emplace(joint_names_[static_cast<std::size_t>(k)], k).second)
      throw SimbodyRobotError(where + "joint '" + joint_names_[static_cast<std::size_t>(k)] + "' listed twice");
  std::map<std::string, double> locked;
  for (const auto& l : config.locked_joints) {
    if (core_index.count(l.name)) throw SimbodyRobotError(where + "joint '" + l.name + "' is both controlled and locked");
    locked[l.name] = l.position_rad;
  }
  // Every named joint must exist and be revolute/continuous.
  for (const auto& [name, k] : core_index) {
    (void)k;
    const auto j = urdf.getJoint(name);
    if (!j) throw SimbodyRobotError(where + "joint '" + name + "' is not in the URDF");
    if (!isMovable(j->type)) throw SimbodyRobotError(where + "joint '" + name + "' is not revolute/continuous");
  }
  for (const auto& [name, angle] : locked) {
    (void)angle;
    const auto j = urdf.getJoint(name);
    if (!j || !isMovable(j->type)) throw SimbodyRobotError(where + "locked joint '" + name + "' is not a revolute/continuous URDF joint");
  }

  const auto base_link = urdf.getLink(config.base_link);
  if (!base_link) throw SimbodyRobotError(where + "base link '" + config.base_link + "' is not in the URDF");
  if (base_link->parent_joint) throw SimbodyRobotError(where + "base link '" + config.base_link + "' has a parent joint");
  if (!base_link->inertial || base_link->inertial->mass <= 0.0)
    throw SimbodyRobotError(where + "base link '" + config.base_link + "' needs mass on a Free mobilizer");

  // Base: Free from Ground, F = Ground frame, M = base link frame.
  base_ = MobilizedBody::Free(matter_.Ground(), SimTK::Transform(), linkBody(*base_link), SimTK::Transform());
  body_link_.assign(1, std::string());  // Ground
  const auto record = [&](const std::string& link, MobilizedBodyIndex index) {
    link_body_[link] = index;
    if (body_link_.size() <= static_cast<std::size_t>(index)) body_link_.resize(static_cast<std::size_t>(index) + 1);
    body_link_[static_cast<std::size_t>(index)] = link;
  };
  record(base_link->name, base_.getMobilizedBodyIndex());
  joint_body_.assign(static_cast<std::size_t>(numJoints()), MobilizedBodyIndex());

  // Depth-first walk; a parent's MobilizedBody always exists before its children's.
  std::function<void(const urdf::Link&, MobilizedBodyIndex)> walk = [&](const urdf::Link& parent,
                                                                         MobilizedBodyIndex parent_index) {
    for (const auto& joint : parent.child_joints) {
      const auto child = urdf.getLink(joint->child_link_name);
      if (!child) throw SimbodyRobotError(where + "joint '" + joint->name + "' has no child link");
      if (link_body_.count(child->name)) throw SimbodyRobotError(where + "link '" + child->name + "' reached twice");
      MobilizedBody& P = matter_.updMobilizedBody(parent_index);
      const SimTK::Transform X_PJ = toTransform(joint->parent_to_joint_origin_transform);
      const SimTK::Body body = linkBody(*child);
      const bool massless = !child->inertial || child->inertial->mass <= 0.0;
      MobilizedBodyIndex index;
      if (joint->type == urdf::Joint::FIXED || locked.count(joint->name)) {
        SimTK::Transform X_PF = X_PJ;
        if (joint->type != urdf::Joint::FIXED) {
          const SimTK::Vec3 a(joint->axis.x, joint->axis.y, joint->axis.z);
          if (a.norm() == 0.0) throw SimbodyRobotError(where + "joint '" + joint->name + "' has a zero axis");
          X_PF = X_PJ * SimTK::Transform(SimTK::Rotation(locked.at(joint->name), SimTK::UnitVec3(a)));
        }
        index = MobilizedBody::Weld(P, X_PF, body, SimTK::Transform()).getMobilizedBodyIndex();
      } else if (isMovable(joint->type)) {
        const auto it = core_index.find(joint->name);
        if (it == core_index.end())
          throw SimbodyRobotError(where + "movable joint '" + joint->name + "' is neither controlled nor locked");
        const SimTK::Vec3 a(joint->axis.x, joint->axis.y, joint->axis.z);
        if (a.norm() == 0.0) throw SimbodyRobotError(where + "joint '" + joint->name + "' has a zero axis");
        if (massless && subtreeMass(urdf, *child) <= 0.0)
          throw SimbodyRobotError(where + "joint '" + joint->name + "' moves only massless links");
        // Align the URDF axis (in the joint frame J) with the Pin's Z.
        const SimTK::Transform X_JA(SimTK::Rotation(SimTK::UnitVec3(a), SimTK::ZAxis));
        index = MobilizedBody::Pin(P, X_PJ * X_JA, body, X_JA).getMobilizedBodyIndex();
        joint_body_[static_cast<std::size_t>(it->second)] = index;
      } else {
        throw SimbodyRobotError(where + "joint '" + joint->name + "' has an unsupported type (prismatic/floating/planar)");
      }
      record(child->name, index);
      walk(*child, index);
    }
  };
  walk(*base_link, base_.getMobilizedBodyIndex());

  for (int k = 0; k < numJoints(); ++k)
    if (!joint_body_[static_cast<std::size_t>(k)].isValid())
      throw SimbodyRobotError(where + "joint '" + joint_names_[static_cast<std::size_t>(k)] +
                              "' is not below the base link '" + config.base_link + "'");
  if (link_body_.size() != urdf.links_.size())
    throw SimbodyRobotError(where + "some links are not connected to the base link '" + config.base_link + "'");
  num_robot_bodies_ = matter_.getNumBodies();
}

void SimbodyRobot::finalize() {
  if (finalized_) return;
  state_ = system_.realizeTopology();
  if (matter_.getUseEulerAngles(state_))
    throw SimbodyRobotError("SimbodyRobot: Euler-angle mode is not supported (the base q must be a quaternion)");
  system_.realizeModel(state_);
  int robot_mobilities = 0;
  for (MobilizedBodyIndex b(1); b < num_robot_bodies_; ++b) robot_mobilities += matter_.getMobilizedBody(b).getNumU(state_);
  if (robot_mobilities != nv())
    throw SimbodyRobotError("SimbodyRobot: the robot has " + std::to_string(robot_mobilities) +
                            " Simbody mobilities, expected " + std::to_string(nv()));
  if (base_.getNumQ(state_) != 7 || base_.getNumU(state_) != 6)
    throw SimbodyRobotError("SimbodyRobot: unexpected Free mobilizer q/u sizes");
  const int base_u = base_.getFirstUIndex(state_);
  core_to_u_.assign(static_cast<std::size_t>(nv()), -1);
  for (int i = 0; i < 3; ++i) {
    core_to_u_[static_cast<std::size_t>(i)] = base_u + 3 + i;      // xdot_b <- v_FM
    core_to_u_[static_cast<std::size_t>(3 + i)] = base_u + i;      // w_b    <- w_FM
  }
  joint_q_.assign(static_cast<std::size_t>(numJoints()), -1);
  for (int k = 0; k < numJoints(); ++k) {
    const MobilizedBody& b = matter_.getMobilizedBody(joint_body_[static_cast<std::size_t>(k)]);
    core_to_u_[static_cast<std::size_t>(6 + k)] = b.getFirstUIndex(state_);
    joint_q_[static_cast<std::size_t>(k)] = b.getFirstQIndex(state_);
  }
  // The mapping must be a permutation of 0..nv-1 (extra bodies come after the robot's).
  std::set<int> seen(core_to_u_.begin(), core_to_u_.end());
  if (static_cast<int>(seen.size()) != nv() || *seen.begin() != 0 || *seen.rbegin() != nv() - 1)
    throw SimbodyRobotError("SimbodyRobot: the core-to-Simbody velocity map is not a permutation");
  finalized_ = true;
  system_.realize(state_, SimTK::Stage::Velocity);
}

void SimbodyRobot::requireFinalized(const char* what) const {
  if (!finalized_) throw SimbodyRobotError(std::string("SimbodyRobot::") + what + ": call finalize() first");
}

void SimbodyRobot::checkJointCount(int nj) const {
  if (nj != numJoints())
    throw SimbodyRobotError("SimbodyRobot: a state with " + std::to_string(nj) + " joints for a model with " +
                            std::to_string(numJoints()));
}

SimTK::State& SimbodyRobot::state() {
  requireFinalized("state");
  return state_;
}
const SimTK::State& SimbodyRobot::state() const {
  requireFinalized("state");
  return state_;
}

SimTK::MobilizedBodyIndex SimbodyRobot::jointBody(int k) const {
  if (k < 0 || k >= numJoints()) throw SimbodyRobotError("SimbodyRobot::jointBody: bad joint index");
  return joint_body_[static_cast<std::size_t>(k)];
}

int SimbodyRobot::simbodyUIndex(int core_index) const {
  requireFinalized("simbodyUIndex");
  if (core_index < 0 || core_index >= nv()) throw SimbodyRobotError("SimbodyRobot::simbodyUIndex: bad index");
  return core_to_u_[static_cast<std::size_t>(core_index)];
}

int SimbodyRobot::simbodyQIndexOfJoint(int k) const {
  requireFinalized("simbodyQIndexOfJoint");
  if (k < 0 || k >= numJoints()) throw SimbodyRobotError("SimbodyRobot::simbodyQIndexOfJoint: bad joint index");
  return joint_q_[static_cast<std::size_t>(k)];
}

SimTK::Vector SimbodyRobot::toSimbodyU(const Eigen::VectorXd& core) const {
  requireFinalized("toSimbodyU");
  if (core.size() != nv()) throw SimbodyRobotError("SimbodyRobot::toSimbodyU: wrong size");
  SimTK::Vector u(matter_.getNumMobilities(), 0.0);
  for (int i = 0; i < nv(); ++i) u[core_to_u_[static_cast<std::size_t>(i)]] = core[i];
  return u;
}

Eigen::VectorXd SimbodyRobot::toCoreOrder(const SimTK::Vector& u_like) const {
  requireFinalized("toCoreOrder");
  if (u_like.size() != matter_.getNumMobilities()) throw SimbodyRobotError("SimbodyRobot::toCoreOrder: wrong size");
  Eigen::VectorXd out(nv());
  for (int i = 0; i < nv(); ++i) out[i] = u_like[core_to_u_[static_cast<std::size_t>(i)]];
  return out;
}

double SimbodyRobot::totalMass() const {
  double mass = 0.0;
  for (MobilizedBodyIndex b(1); b < num_robot_bodies_; ++b) mass += matter_.getMobilizedBody(b).getBodyMass(state());
  return mass;
}

SimbodyFrame SimbodyRobot::frame(const std::string& link) const {
  const auto it = link_body_.find(link);
  if (it == link_body_.end()) throw SimbodyRobotError("SimbodyRobot: no link '" + link + "'");
  return SimbodyFrame{it->second, SimTK::Transform()};  // every link is its own body
}

const std::string& SimbodyRobot::linkOfBody(SimTK::MobilizedBodyIndex body) const {
  if (!body.isValid() || static_cast<std::size_t>(body) >= body_link_.size())
    throw SimbodyRobotError("SimbodyRobot::linkOfBody: bad body index");
  return body_link_[static_cast<std::size_t>(body)];
}

void SimbodyRobot::setState(const Eigen::Vector3d& base_position_W, const Eigen::Quaterniond& base_orientation_W,
                            const Eigen::VectorXd& joint_position_rad, const Vector6d& base_twist_W,
                            const Eigen::VectorXd& joint_velocity_rad_s) {
  requireFinalized("setState");
  if (joint_position_rad.size() != numJoints() || joint_velocity_rad_s.size() != numJoints())
    throw SimbodyRobotError("SimbodyRobot::setState: wrong joint vector size");
  const Eigen::Quaterniond q = base_orientation_W.normalized();
  const SimTK::Vec3 p(base_position_W[0], base_position_W[1], base_position_W[2]);
  // Free q = (quaternion w, x, y, z; translation of Mo in F).
  base_.setQ(state_, SimTK::Vec7(q.w(), q.x(), q.y(), q.z(), p[0], p[1], p[2]));
  // Free u = (w_FM, v_FM) in F = Ground: angular first.
  base_.setU(state_, SimTK::Vec6(base_twist_W[3], base_twist_W[4], base_twist_W[5], base_twist_W[0],
                                 base_twist_W[1], base_twist_W[2]));
  for (int k = 0; k < numJoints(); ++k) {
    const MobilizedBody& b = matter_.getMobilizedBody(joint_body_[static_cast<std::size_t>(k)]);
    b.setOneQ(state_, 0, joint_position_rad[k]);
    b.setOneU(state_, 0, joint_velocity_rad_s[k]);
  }
  system_.realize(state_, SimTK::Stage::Velocity);
}

void SimbodyRobot::getState(Eigen::Vector3d& base_position_W, Eigen::Quaterniond& base_orientation_W,
                            Eigen::VectorXd& joint_position_rad, Vector6d& base_twist_W,
                            Eigen::VectorXd& joint_velocity_rad_s) const {
  requireFinalized("getState");
  const SimTK::Vec7& q = base_.getQ(state_);
  base_orientation_W = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  base_position_W = Eigen::Vector3d(q[4], q[5], q[6]);
  const SimTK::Vec6& u = base_.getU(state_);
  base_twist_W << u[3], u[4], u[5], u[0], u[1], u[2];
  joint_position_rad.resize(numJoints());
  joint_velocity_rad_s.resize(numJoints());
  for (int k = 0; k < numJoints(); ++k) {
    const MobilizedBody& b = matter_.getMobilizedBody(joint_body_[static_cast<std::size_t>(k)]);
    joint_position_rad[k] = b.getOneQ(state_, 0);
    joint_velocity_rad_s[k] = b.getOneU(state_, 0);
  }
}

FramePose SimbodyRobot::framePose(const std::string& link) const {
  const SimbodyFrame f = frame(link);
  const SimTK::Transform X_GF = matter_.getMobilizedBody(f.body).getBodyTransform(state()) * f.X_BF;
  FramePose out;
  out.rotation = toEigen(X_GF.R());
  out.translation = toEigen(X_GF.p());
  return out;
}

SimbodyRobot::Vector6d SimbodyRobot::frameTwist(const std::string& link) const {
  const SimbodyFrame f = frame(link);
  const MobilizedBody& b = matter_.getMobilizedBody(f.body);
  const SimTK::Vec3 station_G = b.getBodyRotation(state()) * f.X_BF.p();
  const SimTK::SpatialVec V = b.getBodyVelocity(state());
  Vector6d out;
  out.head<3>() = toEigen(V[1] + V[0] % station_G);
  out.tail<3>() = toEigen(V[0]);
  return out;
}

Eigen::MatrixXd SimbodyRobot::frameJacobian(const std::string& link) const {
  const SimbodyFrame f = frame(link);
  SimTK::Matrix JF;  // 6 x nu, rows (angular; linear)
  matter_.calcFrameJacobian(state(), f.body, f.X_BF.p(), JF);
  Eigen::MatrixXd J(6, nv());
  for (int c = 0; c < nv(); ++c) {
    const int u = core_to_u_[static_cast<std::size_t>(c)];
    for (int r = 0; r < 3; ++r) {
      J(r, c) = JF(3 + r, u);  // linear
      J(3 + r, c) = JF(r, u);  // angular
    }
  }
  return J;
}

SimbodyRobot::Vector6d SimbodyRobot::frameBiasAcceleration(const std::string& link) const {
  const SimbodyFrame f = frame(link);
  const SimTK::SpatialVec b = matter_.calcBiasForFrameJacobian(state(), f.body, f.X_BF.p());
  Vector6d out;
  out.head<3>() = toEigen(b[1]);
  out.tail<3>() = toEigen(b[0]);
  return out;
}

Eigen::Vector3d SimbodyRobot::centerOfMass() const { return centerOfMass(state()); }

Eigen::Vector3d SimbodyRobot::centerOfMassVelocity() const { return centerOfMassVelocity(state()); }

// The mass-weighted mean over the robot's bodies of a quantity of each body's mass centre, in
// the order Simbody's whole-system calcSystemMassCenter*InGround sum (so the numbers are
// identical when the system is the robot alone).
template <class OfMassCenter>
Eigen::Vector3d SimbodyRobot::massWeightedMean(const SimTK::State& s, OfMassCenter of_mass_center) const {
  double mass = 0.0;
  SimTK::Vec3 sum(0.0);
  for (MobilizedBodyIndex b(1); b < num_robot_bodies_; ++b) {
    const MobilizedBody& body = matter_.getMobilizedBody(b);
    const SimTK::MassProperties& mp = body.getBodyMassProperties(s);
    mass += mp.getMass();
    sum += mp.getMass() * of_mass_center(body, mp.getMassCenter());
  }
  if (mass != 0.0) sum /= mass;
  return toEigen(sum);
}

Eigen::Vector3d SimbodyRobot::centerOfMass(const SimTK::State& s) const {
  return massWeightedMean(s, [&](const MobilizedBody& body, const SimTK::Vec3& c_B) { return body.getBodyTransform(s) * c_B; });
}

Eigen::Vector3d SimbodyRobot::centerOfMassVelocity(const SimTK::State& s) const {
  return massWeightedMean(
      s, [&](const MobilizedBody& body, const SimTK::Vec3& c_B) { return body.findStationVelocityInGround(s, c_B); });
}

Eigen::MatrixXd SimbodyRobot::comJacobian() const {
  SimTK::Array_<MobilizedBodyIndex> bodies;
  SimTK::Array_<SimTK::Vec3> stations;
  std::vector<double> masses;
  for (MobilizedBodyIndex b(1); b < num_robot_bodies_; ++b) {
    const MobilizedBody& mb = matter_.getMobilizedBody(b);
    const double m = mb.getBodyMass(state());
    if (m <= 0.0) continue;
    bodies.push_back(b);
    stations.push_back(mb.getBodyMassCenterStation(state()));
    masses.push_back(m);
  }
  SimTK::Matrix JS;  // 3 nb x nu
  matter_.calcStationJacobian(state(), bodies, stations, JS);
  const double total = totalMass();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, nv());
  for (std::size_t i = 0; i < masses.size(); ++i) {
    const double share = masses[i] / total;
    for (int c = 0; c < nv(); ++c)
      for (int r = 0; r < 3; ++r)
        J(r, c) += share * JS(3 * static_cast<int>(i) + r, core_to_u_[static_cast<std::size_t>(c)]);
  }
  return J;
}

Eigen::Vector3d SimbodyRobot::comBiasAcceleration() const {
  SimTK::Array_<MobilizedBodyIndex> bodies;
  SimTK::Array_<SimTK::Vec3> stations;
  std::vector<double> masses;
  for (MobilizedBodyIndex b(1); b < num_robot_bodies_; ++b) {
    const MobilizedBody& mb = matter_.getMobilizedBody(b);
    const double m = mb.getBodyMass(state());
    if (m <= 0.0) continue;
    bodies.push_back(b);
    stations.push_back(mb.getBodyMassCenterStation(state()));
    masses.push_back(m);
  }
  SimTK::Vector_<SimTK::Vec3> bias;
  matter_.calcBiasForStationJacobian(state(), bodies, stations, bias);
  SimTK::Vec3 sum(0);
  for (std::size_t i = 0; i < masses.size(); ++i) sum += masses[i] * bias[static_cast<int>(i)];
  return toEigen(sum / totalMass());
}

Eigen::MatrixXd SimbodyRobot::massMatrix() const {
  SimTK::Matrix M;
  matter_.calcM(state(), M);
  Eigen::MatrixXd out(nv(), nv());
  for (int i = 0; i < nv(); ++i)
    for (int j = 0; j < nv(); ++j)
      out(i, j) = M(core_to_u_[static_cast<std::size_t>(i)], core_to_u_[static_cast<std::size_t>(j)]);
  return out;
}

Eigen::VectorXd SimbodyRobot::biasForces() const {
  // residual = M udot + f_inertial - f_applied with udot = 0 and f_applied = gravity:
  // = C v - (generalised gravity force) = C v + g in the core's sign convention.
  SimTK::Vector residual;
  matter_.calcResidualForceIgnoringConstraints(state(), SimTK::Vector(), gravity_.getBodyForces(state()),
                                               SimTK::Vector(), residual);
  return toCoreOrder(residual);
}

Eigen::VectorXd SimbodyRobot::gravityForces() const {
  SimTK::Vector f;
  matter_.multiplyBySystemJacobianTranspose(state(), gravity_.getBodyForces(state()), f);
  return -toCoreOrder(f);
}

}  // namespace wbc::sim
