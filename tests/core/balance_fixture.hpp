#pragma once
// Test fixture of the balancing controller: the synthetic standing state and snapshots
// (tests/support/synthetic_sensors.hpp) with the core tests' helpers.
#include "test_support.hpp"
#include "wbc/core/control/safety.hpp"
#include "../support/synthetic_sensors.hpp"
