#pragma once
// differentialrobot's driver registry: Base.Driver names a base driver. The table is in
// drivers_factory.cpp, one line per driver; each driver is its own file.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/registry.hpp>

#include <memory>

namespace rc::base {

using BaseDrivers = rc::runtime::DriverRegistry<BaseDriver, rc::runtime::Component&, rc::runtime::Peer&>;

const BaseDrivers& baseDrivers();  // sim, robocomp

// The driver the config names (Base.Driver, default sim); an unknown name is a ConfigError
// listing the known ones. `peer`: the base's peer (its hint names what to start).
std::unique_ptr<BaseDriver> makeDriver(rc::runtime::Component& c, rc::runtime::Peer& peer);

}  // namespace rc::base
