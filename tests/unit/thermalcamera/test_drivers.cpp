// thermalcamera's driver registry: the shipped drivers (sim, y16) are in the table, each name makes
// its own driver from etc/thermalcamera.conf and the rig's thermal mount as the component does
// (made, not opened: no simulator, no camera), and an unknown name stops the start with the config
// key, the file and the known names.
#include "drivers_factory.hpp"

#include "../runtime/component_for_test.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using rc::runtime::testing::componentFor;
using rc::thermal::thermalDrivers;

const std::string kConfig = RC_ETC_DIR "/thermalcamera.conf";

TEST(ThermalDrivers, TheTableHoldsTheShippedDrivers) {
  EXPECT_EQ(thermalDrivers().names(), (std::vector<std::string>{"sim", "y16"}));
}

TEST(ThermalDrivers, EveryNameMakesItsDriver) {
  for (const std::string& name : thermalDrivers().names()) {
    auto c = componentFor("thermalcamera", kConfig, {"Thermal.Driver=" + name, "Thermal.Device=/dev/video9"});
    const rc::runtime::ThermalMount m = rc::runtime::readThermalMount(c->config());
    auto d = rc::thermal::makeDriver(*c, m);
    ASSERT_TRUE(d) << name;
    EXPECT_EQ(d->name(), name);
    if (name == "y16") {
      // The y16 driver takes its image size from the rig's thermal camera.
      EXPECT_EQ(d->device(), "/dev/video9");
      EXPECT_EQ(d->intrinsics().width, m.camera.width);
      EXPECT_EQ(d->intrinsics().height, m.camera.height);
    }
  }
}

TEST(ThermalDrivers, AnUnknownNameListsTheKnownOnes) {
  auto c = componentFor("thermalcamera", kConfig, {"Thermal.Driver=flir"});
  try {
    rc::thermal::makeDriver(*c, rc::runtime::readThermalMount(c->config()));
    FAIL() << "no exception";
  } catch (const rc::runtime::UnknownDriver& e) {
    EXPECT_EQ(std::string(e.what()),
              "config key 'Thermal.Driver' in " + kConfig + " must be 'sim' or 'y16', got 'flir'");
  }
}

}  // namespace
