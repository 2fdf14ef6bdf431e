#include "wbc/hal/lifecycle.hpp"

namespace wbc::hal {

HalStatus LifecycleComponent::configure() {
  if (state_ != LifecycleState::kUnconfigured) return HalStatus::kWrongState;
  const HalStatus s = onConfigure();
  if (s == HalStatus::kOk) state_ = LifecycleState::kInactive;
  return s;
}

HalStatus LifecycleComponent::activate() {
  if (state_ != LifecycleState::kInactive) return HalStatus::kWrongState;
  const HalStatus s = onActivate();
  if (s == HalStatus::kOk) state_ = LifecycleState::kActive;
  return s;
}

HalStatus LifecycleComponent::deactivate() {
  if (state_ != LifecycleState::kActive) return HalStatus::kWrongState;
  const HalStatus s = onDeactivate();
  // Deactivation always leaves kActive: a component that cannot stop cleanly is inactive anyway.
  state_ = LifecycleState::kInactive;
  return s;
}

HalStatus LifecycleComponent::cleanup() {
  if (state_ != LifecycleState::kInactive) return HalStatus::kWrongState;
  const HalStatus s = onCleanup();
  state_ = LifecycleState::kUnconfigured;
  return s;
}

HalStatus LifecycleComponent::reset() {
  if (state_ != LifecycleState::kError) return HalStatus::kWrongState;
  onError();
  const HalStatus s = onCleanup();
  state_ = LifecycleState::kUnconfigured;
  return s;
}

void LifecycleComponent::enterError(HalStatus cause) {
  if (state_ != LifecycleState::kActive && state_ != LifecycleState::kInactive) return;
  error_cause_ = cause;
  state_ = LifecycleState::kError;
}

}  // namespace wbc::hal
