// camera's driver registry: the shipped drivers (sim, v4l2) are in the table, each name makes its
// own driver from etc/camera.conf as the component does (made, not opened: no simulator, no
// device), and an unknown name stops the start with the config key, the file and the known names.
#include "drivers_factory.hpp"

#include "../runtime/component_for_test.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using rc::camera::cameraDrivers;
using rc::runtime::testing::componentFor;

const std::string kConfig = RC_ETC_DIR "/camera.conf";

TEST(CameraDrivers, TheTableHoldsTheShippedDrivers) {
  EXPECT_EQ(cameraDrivers().names(), (std::vector<std::string>{"sim", "v4l2"}));
}

TEST(CameraDrivers, EveryNameMakesItsDriver) {
  for (const std::string& name : cameraDrivers().names()) {
    auto c = componentFor("camera", kConfig, {"Camera.Driver=" + name, "Camera.Device=/dev/video7"});
    auto d = rc::camera::makeDriver(*c);
    ASSERT_TRUE(d) << name;
    EXPECT_EQ(d->name(), name);
    if (name == "v4l2") EXPECT_EQ(d->device(), "/dev/video7");
  }
}

TEST(CameraDrivers, AnUnknownNameListsTheKnownOnes) {
  auto c = componentFor("camera", kConfig, {"Camera.Driver=gige"});
  try {
    rc::camera::makeDriver(*c);
    FAIL() << "no exception";
  } catch (const rc::runtime::UnknownDriver& e) {
    EXPECT_EQ(std::string(e.what()),
              "config key 'Camera.Driver' in " + kConfig + " must be 'sim' or 'v4l2', got 'gige'");
    EXPECT_EQ(e.known, (std::vector<std::string>{"sim", "v4l2"}));
  }
}

}  // namespace
