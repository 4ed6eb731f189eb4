#include "drivers_factory.hpp"

namespace rc::thermal {

// Each factory is defined in its driver's own file.
std::unique_ptr<ThermalDriver> makeSimThermal(rc::runtime::Component& c,
                                              const rc::runtime::ThermalMount& m);  // sim_driver.cpp
std::unique_ptr<ThermalDriver> makeY16Thermal(rc::runtime::Component& c,
                                              const rc::runtime::ThermalMount& m);  // y16_driver.cpp

const ThermalDrivers& thermalDrivers() {
  static const ThermalDrivers r("thermal camera", {
                                                      {"sim", makeSimThermal},
                                                      {"y16", makeY16Thermal},
                                                  });
  return r;
}

std::unique_ptr<ThermalDriver> makeDriver(rc::runtime::Component& c, const rc::runtime::ThermalMount& m) {
  return thermalDrivers().fromConfig(c.config(), "Thermal.Driver", "sim", c, m);
}

}  // namespace rc::thermal
