#pragma once
/// Forward kinematics: body and frame placements and velocities. O(NJ), no allocation.
#include "wbc/core/data.hpp"
#include "wbc/core/robot_state.hpp"

namespace wbc {

namespace detail {

/// R <- R * Rot(axis, q); for a coordinate axis only two columns change.
inline void rotateAboutJointAxis(Matrix3& R, AxisKind kind, const Vector3& axis, double q) {
  const double c = std::cos(q), s = std::sin(q);
  auto turn = [&](int a, int b) {  // columns a, b <- (c a + s b, -s a + c b)
    const Vector3 ca = R.col(a), cb = R.col(b);
    R.col(a) = c * ca + s * cb;
    R.col(b) = c * cb - s * ca;
  };
  switch (kind) {
    case AxisKind::kX: turn(1, 2); break;
    case AxisKind::kY: turn(2, 0); break;
    case AxisKind::kZ: turn(0, 1); break;
    case AxisKind::kGeneral: R = R * rotationAboutAxis(axis, q); break;
  }
}

}  // namespace detail

/// Fills data's kinematic section from the state. Returns kNonFiniteInput /
/// kInvalidQuaternion (and leaves data untouched, kinematics_valid = false) on bad input.
template <int NJ, int NF>
Status forwardKinematics(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state) {
  if (!model.initialized) return Status::kModelNotInitialized;
  const Status valid = validateState(state);
  if (valid != Status::kOk) {
    data.kinematics_valid = false;
    return valid;
  }
  data.composite_inertia_valid = false;
  data.com_frame_valid = false;
  Pose& X0 = data.X_world_body[0];
  X0.rotation = state.base_orientation_W.normalized().toRotationMatrix();
  X0.translation = state.base_position_W;
  data.angular_velocity_W[0] = state.base_twist_W.template tail<3>();
  data.origin_velocity_W[0] = state.base_twist_W.template head<3>();

  for (int i = 1; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const auto p = static_cast<std::size_t>(model.parent[b]);
    const double q = state.joint_position_rad[i - 1];
    const double qd = state.joint_velocity_rad_s[i - 1];
    // X_world_body = X_world_parent * X_parent_joint * Rot(axis, q)
    Pose& X = data.X_world_body[b];
    X = data.X_world_body[p] * model.X_parent_joint[b];
    detail::rotateAboutJointAxis(X.rotation, model.joint_axis_kind[b], model.joint_axis[b], q);
    const Vector3 axis = X.rotation * model.joint_axis[b];
    data.joint_axis_W[b] = axis;
    data.angular_velocity_W[b] = data.angular_velocity_W[p] + qd * axis;
    data.origin_velocity_W[b] =
        data.origin_velocity_W[p] +
        data.angular_velocity_W[p].cross(data.X_world_body[b].translation - data.X_world_body[p].translation);
  }

  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const Vector3& pos = data.X_world_body[b].translation;
    const Vector3& w = data.angular_velocity_W[b];
    data.twist_O[b].template head<3>() = data.origin_velocity_W[b] + pos.cross(w);
    data.twist_O[b].template tail<3>() = w;
    data.inertia_W[b] = model.inertia[b].transformed(data.X_world_body[b]);
    if (i == 0) continue;
    const Vector3& a = data.joint_axis_W[b];
    Vector6& S = data.motion_subspace_O[b];
    S.template head<3>() = pos.cross(a);
    S.template tail<3>() = a;
    // dS/dt = V_parent x S (the axis is fixed in the parent body)
    const Vector6& Vp = data.twist_O[static_cast<std::size_t>(model.parent[b])];
    Vector6& Sd = data.motion_subspace_dot_O[b];
    Sd.template head<3>() = Vp.template tail<3>().cross(S.template head<3>()) + Vp.template head<3>().cross(a);
    Sd.template tail<3>() = Vp.template tail<3>().cross(a);
  }

  // Base: v_O = xdot_b + p_b x w_b, so S_b = [[I, [p_b]x], [0, I]] and dS_b = [[0, [xdot_b]x], [0, 0]].
  data.base_motion_subspace_O.setIdentity();
  data.base_motion_subspace_O.template topRightCorner<3, 3>() = skew(X0.translation);
  data.base_motion_subspace_dot_O.setZero();
  data.base_motion_subspace_dot_O.template topRightCorner<3, 3>() = skew(data.origin_velocity_W[0]);

  for (int f = 0; f < NF; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto b = static_cast<std::size_t>(model.frames[fi].body);
    data.X_world_frame[fi] = data.X_world_body[b] * model.frames[fi].X_body_frame;
    const Vector3& w = data.angular_velocity_W[b];
    data.frame_twist_W[fi].template head<3>() =
        data.origin_velocity_W[b] + w.cross(data.X_world_frame[fi].translation - data.X_world_body[b].translation);
    data.frame_twist_W[fi].template tail<3>() = w;
  }
  data.kinematics_valid = true;
  return Status::kOk;
}

/// Kinematics of one frame relative to the base, from the joint state alone (base at identity
/// and at rest): its pose X_base_frame and the velocity of its origin and its angular velocity,
/// both in base coordinates. Walks only the frame's chain (depth <= NJ), so it is far cheaper
/// than forwardKinematics when a few frames are needed (the state estimator). No validation:
/// the caller passes finite joint values.
template <int NJ, int NF>
void relativeFrameKinematics(const Model<NJ, NF>& model, const VectorN<NJ>& q, const VectorN<NJ>& qdot, int frame,
                             Pose& X_base_frame, Vector3& velocity_base, Vector3& angular_velocity_base) {
  const auto fi = static_cast<std::size_t>(frame);
  std::array<int, NJ + 1> chain{};
  int n = 0;
  for (int b = model.frames[fi].body; b > 0; b = model.parent[static_cast<std::size_t>(b)]) chain[static_cast<std::size_t>(n++)] = b;
  Pose X;  // base -> current body
  Vector3 w = Vector3::Zero(), v = Vector3::Zero();
  for (int k = n - 1; k >= 0; --k) {
    const auto b = static_cast<std::size_t>(chain[static_cast<std::size_t>(k)]);
    Pose Xc = X * model.X_parent_joint[b];
    detail::rotateAboutJointAxis(Xc.rotation, model.joint_axis_kind[b], model.joint_axis[b], q[static_cast<int>(b) - 1]);
    v += w.cross(Xc.translation - X.translation);
    w += qdot[static_cast<int>(b) - 1] * (Xc.rotation * model.joint_axis[b]);
    X = Xc;
  }
  X_base_frame = X * model.frames[fi].X_body_frame;
  velocity_base = v + w.cross(X_base_frame.translation - X.translation);
  angular_velocity_base = w;
}

}  // namespace wbc
