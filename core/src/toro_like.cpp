#include "wbc/robots/toro_like.hpp"

#include "wbc/generated/toro_like_urdf.hpp"

namespace wbc::toro_like {

static_assert(generated::kToroLikeMovableJointCount == kNumJoints + kDescription.num_locked_joints,
              "models/toro_like.urdf: movable joint count differs from the description (torque-controlled + locked)");

ModelBuildResult buildModel(Model& model) {
  return wbc::buildModel(kDescription, generated::kToroLikeUrdf, model, ModelBuildOptions{generated::kToroLikeInertiaPolicy});
}

}  // namespace wbc::toro_like
