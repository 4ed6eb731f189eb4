// laser3d's driver registries: the shipped laser drivers (sim, scip) and actuator drivers (sim,
// stepper) are all in the tables, each name makes its own driver from etc/laser3d.conf as the
// component does (made, not opened: no simulator, no Hokuyo), and an unknown name stops the
// start with the config key, the file and the known names.
#include "drivers_factory.hpp"

#include "../runtime/component_for_test.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using rc::laser3d::actuatorDrivers;
using rc::laser3d::laserDrivers;
using rc::runtime::testing::componentFor;

const std::string kConfig = RC_ETC_DIR "/laser3d.conf";

TEST(Laser3DDrivers, TheTablesHoldTheShippedDrivers) {
  EXPECT_EQ(laserDrivers().names(), (std::vector<std::string>{"sim", "scip"}));
  EXPECT_EQ(actuatorDrivers().names(), (std::vector<std::string>{"sim", "stepper"}));
}

TEST(Laser3DDrivers, EveryLaserNameMakesItsDriver) {
  for (const std::string& name : laserDrivers().names()) {
    auto c = componentFor("laser3d", kConfig, {"Laser3D.Driver=" + name});
    auto d = rc::laser3d::makeLaserDriver(*c);
    ASSERT_TRUE(d) << name;
    EXPECT_EQ(d->name(), name);
  }
}

TEST(Laser3DDrivers, EveryActuatorNameMakesItsDriver) {
  for (const std::string& name : actuatorDrivers().names()) {
    auto c = componentFor("laser3d", kConfig, {"Laser3D.Actuator=" + name});
    const rc::runtime::Rig rig = rc::runtime::readRig(c->config());
    auto d = rc::laser3d::makeActuatorDriver(*c, rig);
    ASSERT_TRUE(d) << name;
    EXPECT_EQ(d->name(), name);
  }
}

TEST(Laser3DDrivers, AnUnknownNameListsTheKnownOnes) {
  auto c = componentFor("laser3d", kConfig, {"Laser3D.Driver=urg", "Laser3D.Actuator=servo"});
  try {
    rc::laser3d::makeLaserDriver(*c);
    FAIL() << "no exception";
  } catch (const rc::runtime::UnknownDriver& e) {
    EXPECT_EQ(std::string(e.what()),
              "config key 'Laser3D.Driver' in " + kConfig + " must be 'sim' or 'scip', got 'urg'");
  }
  try {
    rc::laser3d::makeActuatorDriver(*c, rc::runtime::readRig(c->config()));
    FAIL() << "no exception";
  } catch (const rc::runtime::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "config key 'Laser3D.Actuator' in " + kConfig + " must be 'sim' or 'stepper', got 'servo'");
  }
}

TEST(Laser3DDrivers, BadScipSettingsAreAConfigError) {
  auto c = componentFor("laser3d", kConfig, {"Laser3D.Driver=scip", "Laser3D.Cluster=0"});
  EXPECT_THROW(rc::laser3d::makeLaserDriver(*c), rc::runtime::ConfigError);
}

}  // namespace
