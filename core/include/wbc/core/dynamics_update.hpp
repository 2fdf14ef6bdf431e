#pragma once
/// One control step's whole dynamics update: FK, frame Jacobians and Jdot, CoM and its
/// Jacobian, M (CRBA), C (Christoffel-consistent), g, and the CoM-frame transform (eqs. 1-2).
/// Real-time safe: no allocation, no exceptions, bounded work. On bad input it returns the
/// error status and leaves every result of the previous call untouched.
#include "wbc/core/center_of_mass.hpp"
#include "wbc/core/com_frame.hpp"
#include "wbc/core/coriolis.hpp"
#include "wbc/core/crba.hpp"
#include "wbc/core/gravity.hpp"
#include "wbc/core/jacobians.hpp"
#include "wbc/core/kinematics.hpp"

namespace wbc {

namespace detail {
/// The shared pipeline of computeAllTerms and computeControlTerms; with_com_matrices selects
/// computeComFrameDynamics (M_c, C_c formed) or computeComFrameKinematics (not formed).
template <int NJ, int NF>
Status computeTerms(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state, FrameMask frames,
                    bool with_com_matrices) {
  if (!model.initialized) return Status::kModelNotInitialized;
  const Status valid = validateState(state);
  if (valid != Status::kOk) return valid;  // before touching data
  Status s = forwardKinematics(model, data, state);
  if (s == Status::kOk) s = computeFrameJacobians(model, data, frames);
  if (s == Status::kOk) s = computeCenterOfMass(model, data);
  if (s == Status::kOk) s = computeMassMatrix(model, data);
  if (s == Status::kOk) s = computeCoriolisMatrix(model, data);
  if (s == Status::kOk) s = computeGravity(model, data);
  if (s == Status::kOk)
    s = with_com_matrices ? computeComFrameDynamics(model, data, frames) : computeComFrameKinematics(model, data, frames);
  return s;
}
}  // namespace detail

template <int NJ, int NF>
Status computeAllTerms(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state,
                       FrameMask frames = allFrames<NF>()) {
  return detail::computeTerms(model, data, state, frames, true);
}

/// The controller's update: computeAllTerms without the matrices M_c and C_c of eq. (1), which
/// the controller needs only as products (M_c x = T^T M T x, C_c x = T^T (C T + M dT/dt) x, see
/// applyComTransform*). data.mass_matrix_com and data.coriolis_matrix_com are not updated.
template <int NJ, int NF>
Status computeControlTerms(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state,
                           FrameMask frames = allFrames<NF>()) {
  return detail::computeTerms(model, data, state, frames, false);
}

}  // namespace wbc
