#include "drivers_factory.hpp"

namespace rc::camera {

// Each factory is defined in its driver's own file.
std::unique_ptr<CameraDriver> makeSimCamera(rc::runtime::Component& c);   // sim_driver.cpp
std::unique_ptr<CameraDriver> makeV4l2Camera(rc::runtime::Component& c);  // v4l2_driver.cpp

const CameraDrivers& cameraDrivers() {
  static const CameraDrivers r("camera", {
                                             {"sim", makeSimCamera},
                                             {"v4l2", makeV4l2Camera},
                                         });
  return r;
}

std::unique_ptr<CameraDriver> makeDriver(rc::runtime::Component& c) {
  return cameraDrivers().fromConfig(c.config(), "Camera.Driver", "sim", c);
}

}  // namespace rc::camera
