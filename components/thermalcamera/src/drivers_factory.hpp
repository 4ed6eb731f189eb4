#pragma once
// thermalcamera's driver registry: Thermal.Driver names a thermal camera driver (camera and pan
// table). The table is in drivers_factory.cpp, one line per driver; each driver is its own file.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/registry.hpp>
#include <rc/runtime/rig.hpp>

#include <memory>

namespace rc::thermal {

using ThermalDrivers =
    rc::runtime::DriverRegistry<ThermalDriver, rc::runtime::Component&, const rc::runtime::ThermalMount&>;

const ThermalDrivers& thermalDrivers();  // sim, y16

// The driver the config names (Thermal.Driver, default sim) for the rig's thermal mount; an
// unknown name is a ConfigError listing the known ones.
std::unique_ptr<ThermalDriver> makeDriver(rc::runtime::Component& c, const rc::runtime::ThermalMount& m);

}  // namespace rc::thermal
