// differentialrobot's driver registry: the shipped drivers (sim, robocomp) are in the table, each
// name makes its own driver from etc/differentialrobot.conf as the component does (made, not
// connected: no simulator, no RoboComp base), and an unknown name stops the start with the config
// key, the file and the known names.
#include "drivers_factory.hpp"

#include "../runtime/component_for_test.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using rc::base::baseDrivers;
using rc::runtime::testing::componentFor;

const std::string kConfig = RC_ETC_DIR "/differentialrobot.conf";

TEST(BaseDrivers, TheTableHoldsTheShippedDrivers) {
  EXPECT_EQ(baseDrivers().names(), (std::vector<std::string>{"sim", "robocomp"}));
}

TEST(BaseDrivers, EveryNameMakesItsDriver) {
  for (const std::string& name : baseDrivers().names()) {
    auto c = componentFor("differentialrobot", kConfig,
                          {"Base.Driver=" + name, "RoboCompBaseProxy=differentialrobot:tcp -h 127.0.0.1 -p 1"});
    rc::runtime::Peer& peer = c->peer("the base", "");
    auto d = rc::base::makeDriver(*c, peer);
    ASSERT_TRUE(d) << name;
    EXPECT_EQ(d->name(), name);
    // Only the robocomp base passes RoboComp's calls through; each sets what to start.
    EXPECT_EQ(d->remote() != nullptr, name == "robocomp");
    EXPECT_EQ(d->text(), name == "robocomp" ? "differentialrobot:tcp -h 127.0.0.1 -p 1" : c->config().str("SimBaseProxy", ""));
    EXPECT_FALSE(peer.hint().empty()) << name;
  }
}

TEST(BaseDrivers, AnUnknownNameListsTheKnownOnes) {
  auto c = componentFor("differentialrobot", kConfig, {"Base.Driver=serial"});
  rc::runtime::Peer& peer = c->peer("the base", "");
  try {
    rc::base::makeDriver(*c, peer);
    FAIL() << "no exception";
  } catch (const rc::runtime::UnknownDriver& e) {
    EXPECT_EQ(std::string(e.what()),
              "config key 'Base.Driver' in " + kConfig + " must be 'sim' or 'robocomp', got 'serial'");
    EXPECT_EQ(e.known, (std::vector<std::string>{"sim", "robocomp"}));
  }
}

}  // namespace
