#pragma once
// laser3d's driver registries: Laser3D.Driver names a laser driver, Laser3D.Actuator an actuator
// driver. The tables are in drivers_factory.cpp, one line per driver; each driver is its own file.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/registry.hpp>

namespace rc::laser3d {

using LaserDrivers = rc::runtime::DriverRegistry<LaserDriver, rc::runtime::Component&>;
using ActuatorDrivers = rc::runtime::DriverRegistry<ActuatorDriver, rc::runtime::Component&, const rc::runtime::Rig&>;

const LaserDrivers& laserDrivers();        // sim, scip
const ActuatorDrivers& actuatorDrivers();  // sim, stepper

// The drivers the config names (Laser3D.Driver, default sim; Laser3D.Actuator, default sim);
// an unknown name is a ConfigError listing the known ones.
std::unique_ptr<LaserDriver> makeLaserDriver(rc::runtime::Component& c);
std::unique_ptr<ActuatorDriver> makeActuatorDriver(rc::runtime::Component& c, const rc::runtime::Rig& rig);

}  // namespace rc::laser3d
