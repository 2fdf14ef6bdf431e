#pragma once
/// One control step's whole dynamics update: FK, frame Jacobians and Jdot, CoM and its
/// Jacobian, M (CRBA), g, and the CoM-frame transform (eqs. 1-2). C enters the step only as
/// products C u (coriolisTimes); the analysis overload forms the matrices.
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

/// FK, the Jacobians of `frames`, CoM, M, g and the CoM-frame kinematics (T_c, g_c, v_c,
/// Ad_i): all of Data, everything the control step reads. The matrices C, M_c and C_c are not
/// formed (the controller needs only their products: coriolisTimes, applyComTransform*): the
/// overload below adds them.
template <int NJ, int NF>
Status computeAllTerms(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state,
                       FrameMask frames = allFrames<NF>()) {
  if (!model.initialized) return Status::kModelNotInitialized;
  const Status valid = validateState(state);
  if (valid != Status::kOk) return valid;  // before touching data
  Status s = forwardKinematics(model, data, state);
  if (s == Status::kOk) s = computeFrameJacobians(model, data, frames);
  if (s == Status::kOk) s = computeCenterOfMass(model, data);
  if (s == Status::kOk) s = computeMassMatrix(model, data);
  if (s == Status::kOk) s = computeGravity(model, data);
  if (s == Status::kOk) s = computeComFrameKinematics(model, data, frames);
  return s;
}

/// computeAllTerms, then the world-frame C and eq. (1)'s M_c and C_c into `com_matrices`
/// (untouched on an error).
template <int NJ, int NF>
Status computeAllTerms(const Model<NJ, NF>& model, Data<NJ, NF>& data, const RobotState<NJ>& state,
                       ComFrameMatrices<NJ>& com_matrices, FrameMask frames = allFrames<NF>()) {
  const Status s = computeAllTerms(model, data, state, frames);
  return s == Status::kOk ? computeComFrameMatrices(model, data, com_matrices) : s;
}

}  // namespace wbc
