#include "drivers_factory.hpp"

namespace rc::laser3d {

// Each factory is defined in its driver's own file.
std::unique_ptr<LaserDriver> makeSimLaser(rc::runtime::Component& c);   // sim_drivers.cpp
std::unique_ptr<LaserDriver> makeScipLaser(rc::runtime::Component& c);  // scip_laser_driver.cpp
std::unique_ptr<ActuatorDriver> makeSimActuator(rc::runtime::Component& c,
                                                const rc::runtime::Rig& rig);  // sim_drivers.cpp
std::unique_ptr<ActuatorDriver> makeStepperActuator(rc::runtime::Component& c,
                                                    const rc::runtime::Rig& rig);  // stepper_driver.cpp

const LaserDrivers& laserDrivers() {
  static const LaserDrivers r("laser", {
                                           {"sim", makeSimLaser},
                                           {"scip", makeScipLaser},
                                       });
  return r;
}

const ActuatorDrivers& actuatorDrivers() {
  static const ActuatorDrivers r("actuator", {
                                                 {"sim", makeSimActuator},
                                                 {"stepper", makeStepperActuator},
                                             });
  return r;
}

std::unique_ptr<LaserDriver> makeLaserDriver(rc::runtime::Component& c) {
  return laserDrivers().fromConfig(c.config(), "Laser3D.Driver", "sim", c);
}

std::unique_ptr<ActuatorDriver> makeActuatorDriver(rc::runtime::Component& c, const rc::runtime::Rig& rig) {
  return actuatorDrivers().fromConfig(c.config(), "Laser3D.Actuator", "sim", c, rig);
}

}  // namespace rc::laser3d
