#pragma once
/// Configuration of the dual-arm object task (paper Sec. IV; controller-spec "Virtual object"):
/// which two end-effectors hold the object, the load share gamma, the anchor of H_D, and the
/// ramps and limits of the phase machine (the object and coupling compliances K_o, D_o, K_c,
/// D_c are runtime gains: BalanceGains::object, ::coupling). Validated at configure time; the runtime
/// commands (BalanceController::beginApproach, setLoadShare, ...) check their arguments the
/// same way and name the field on an error.
#include <cstdint>

#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/object_frame.hpp"
#include "wbc/core/control/object_model.hpp"

namespace wbc::control {

/// What the desired object frame H_D is attached to (paper Sec. V-C).
enum class ObjectAnchor : std::uint8_t {
  kCom = 0,    ///< the CoM frame C: V_o = V_CoM, the object follows the CoM (and the hip)
  kWorld = 1,  ///< W: V_o = V_world, the object holds its place whatever the CoM does
};

/// Phases of the dual-arm task. Switching between the individual hand compliances (kFree) and
/// the object compliance is blended over DualArmConfig::blend_s, so it never steps a torque.
enum class DualArmPhase : std::uint8_t {
  kFree = 0,      ///< individual hand compliances (the controller of [6])
  kApproach = 1,  ///< object + coupling compliances, no object model: the hands close on it
  kHold = 2,      ///< grasped: object model ramped in, grasp-loss monitor armed (hold, transport)
  kRelease = 3,   ///< object model ramping out, hands opening; then back to kFree
};

struct DualArmConfig {
  int right_hand = -1;  ///< end-effector slot (index into BalanceConfig::end_effectors); -1 = no task
  int left_hand = -1;
  // K_o, D_o and K_c, D_c are runtime gains: BalanceGains::object and ::coupling.
  double load_share = 0.5;            ///< gamma at activation, in [0, 1]
  ObjectAnchor anchor = ObjectAnchor::kCom;  ///< default attachment of H_D
  double blend_s = 0.5;               ///< individual <-> object compliance blend
  double grasp_loss_blend_s = 0.1;    ///< the same blend after a lost grasp
  double anchor_switch_s = 0.3;       ///< blend when H_D changes its anchor
  /// Grasp-loss band: |x_RM - x_RM at grasp| beyond this (m), or the relative rotation beyond
  /// grasp_band_rad, while holding: the grasp is lost.
  double grasp_band_m = 0.03;
  double grasp_band_rad = 0.35;
  double max_hand_force_N = 400.0;     ///< per-hand wrench clamp (graceful degradation)
  double max_hand_moment_Nm = 60.0;
  double max_offset_m = 1.5;           ///< grasp offsets and the object's CoM offset
  double max_object_mass_kg = 40.0;
};

/// A grasp: where the object frame sits on the hands.
struct GraspSpec {
  /// true: X_RO and X_LO are captured now (H_O at the gamma-weighted TCP midpoint with the
  /// orientation object_orientation_W), so H_OR = H_OL and the grasp is rigid. false: the
  /// configured offsets below (the object frame outside the hands = sweeping; a pre-grasp
  /// with the hands apart = approach).
  bool capture = true;
  Quaternion object_orientation_W = Quaternion::Identity();  ///< capture: orientation of H_O in W
  GraspOffsets offsets;                                       ///< !capture: X_RO, X_LO
};

/// Command and configuration errors of the dual-arm task (ConfigError band 60-79).
namespace dual_arm_detail {
inline bool finitePose(const Pose& X, double max_offset_m) {
  if (!X.rotation.allFinite() || !X.translation.allFinite() || X.translation.norm() > max_offset_m) return false;
  return (X.rotation.transpose() * X.rotation - Matrix3::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         X.rotation.determinant() > 0.0;
}
inline bool unitQuaternion(const Quaternion& q) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= 1e-6;
}
}  // namespace dual_arm_detail

}  // namespace wbc::control
