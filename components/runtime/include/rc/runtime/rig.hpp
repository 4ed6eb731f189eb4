#pragma once
// The rig (rc/geometry/rig.hpp: the Rig.* keys, the types) read from a component's Ice config;
// every value read is logged by Config. Throws ConfigError naming the key.
#include <rc/geometry/rig.hpp>
#include <rc/runtime/component.hpp>

namespace rc::runtime {

using ActuatorLimits = rc::geometry::ActuatorLimits;
using Rig = rc::geometry::Rig;
using CameraMount = rc::geometry::CameraMount;
using ThermalMount = rc::geometry::ThermalMount;

Rig readRig(Config& cfg);
CameraMount readCameraMount(Config& cfg);
ThermalMount readThermalMount(Config& cfg);

}  // namespace rc::runtime
