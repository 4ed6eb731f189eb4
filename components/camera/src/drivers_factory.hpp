#pragma once
// camera's driver registry: Camera.Driver names a camera driver. The table is in
// drivers_factory.cpp, one line per driver; each driver is its own file.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/registry.hpp>

#include <memory>

namespace rc::camera {

using CameraDrivers = rc::runtime::DriverRegistry<CameraDriver, rc::runtime::Component&>;

const CameraDrivers& cameraDrivers();  // sim, v4l2

// The driver the config names (Camera.Driver, default sim); an unknown name is a ConfigError
// listing the known ones.
std::unique_ptr<CameraDriver> makeDriver(rc::runtime::Component& c);

}  // namespace rc::camera
