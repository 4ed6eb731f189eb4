// The rig from Rig.* keys (rc/geometry/rig.hpp) through PropertiesFile: the file syntax, the
// defaults, the camera's optical frame (closed form) and errors that name the key.
#include <gtest/gtest.h>
#include <rc/geometry/rig.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

using namespace rc::geometry;

namespace {

std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST(Rig, PropertiesFileSyntaxAsIceWritesIt) {
  const std::string path = writeFile("rc_rig_syntax.conf",
                                     "# comment\n"
                                     "  Rig.Kind = rotating   # trailing comment\n"
                                     "Rig.Beta=1.0471975512\n"
                                     "Odd.Value=a\\#b\\=c\n"
                                     "Empty.Key=\n"
                                     "no equals sign\n");
  auto p = PropertiesFile::load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(p.str("Rig.Kind", ""), "rotating");
  EXPECT_EQ(p.str("Odd.Value", ""), "a#b=c");
  EXPECT_FALSE(p.has("Empty.Key")) << "an empty value is unset, as in Ice";
  EXPECT_DOUBLE_EQ(p.number("Rig.Beta", 0), 1.0471975512);
  EXPECT_EQ(p.number("Missing", 2.5), 2.5);
  p.set("Rig.Kind", "");
  EXPECT_FALSE(p.has("Rig.Kind"));
  EXPECT_THROW(PropertiesFile::load("/nonexistent/rig.conf"), RigError);
}

TEST(Rig, RotatingRigFromKeysAndDefaults) {
  const std::string path = writeFile("rc_rig_rotating.conf",
                                     "Rig.Kind=rotating\nRig.Beta=1.0471975512\nRig.L=0.05\n"
                                     "Rig.RobotFromHead=0 0 0.60 0 0 0\nRig.Actuator.MaxSpeed=18.85\n"
                                     "Rig.Thermal.RobotFromPan=0.10 0 0.80 0 0 0\n");
  auto p = PropertiesFile::load(path);
  std::filesystem::remove(path);
  const Rig rig = readRig(p);
  EXPECT_EQ(rig.actuator.kind, "rotating");
  EXPECT_DOUBLE_EQ(rig.actuator.max_speed_rad_s, 18.85);
  EXPECT_DOUBLE_EQ(rig.actuator.max_rad, 2 * M_PI);  // the rotating defaults
  EXPECT_NEAR(rig.T_robot_head.translation().z(), 0.60, 1e-15);
  // p = Rz(q) Ry(beta) [r cos b, r sin b, L]: at q = 0, b = 0, r = 1: (cos beta + L sin beta, 0, -sin beta + L cos beta).
  const double beta = 1.0471975512, L = 0.05;
  const Eigen::Vector3d pt = rig.chain.point(1.0, 0.0, 0.0);
  EXPECT_NEAR(pt.x(), std::cos(beta) + L * std::sin(beta), 1e-12);
  EXPECT_NEAR(pt.z(), -std::sin(beta) + L * std::cos(beta), 1e-12);
  const ThermalMount th = readThermalMount(p);
  EXPECT_NEAR(th.T_robot_pan.translation().x(), 0.10, 1e-15);
  EXPECT_TRUE(th.camera.portrait);  // default: portrait
  EXPECT_EQ(th.camera.width, 320);
  const CameraMount cam = readCameraMount(p);
  EXPECT_EQ(cam.width, 640);
  EXPECT_NEAR(cam.hfov_rad, 60.0 * M_PI / 180.0, 1e-15);
}

TEST(Rig, OpticalFrameOfABodyFrameCamera) {
  // Landscape: optical z = body x (forward), optical x = -body y (right), optical y = -body z (down).
  CameraMount m;
  const Eigen::Matrix3d R = m.T_body_optical().linear();
  EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-15));
  EXPECT_TRUE(R.col(0).isApprox(-Eigen::Vector3d::UnitY(), 1e-15));
  EXPECT_TRUE(R.col(1).isApprox(-Eigen::Vector3d::UnitZ(), 1e-15));
  // Portrait: rolled a quarter turn about the optical axis (T_body_optical * Rz(90 deg)).
  m.portrait = true;
  const Eigen::Matrix3d P = m.T_body_optical().linear();
  EXPECT_TRUE(P.col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-15));
  EXPECT_TRUE(P.col(0).isApprox(-Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_TRUE(P.col(1).isApprox(Eigen::Vector3d::UnitY(), 1e-15));
}

TEST(Rig, ErrorsNameTheKey) {
  const std::string path = writeFile("rc_rig_bad.conf", "Rig.Kind=spinning\nRig.Camera.Width=wide\n");
  auto p = PropertiesFile::load(path);
  std::filesystem::remove(path);
  try {
    readRig(p);
    FAIL();
  } catch (const RigError& e) {
    EXPECT_NE(std::string(e.what()).find("Rig.Kind"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  try {
    readCameraMount(p);
    FAIL();
  } catch (const RigError& e) {
    EXPECT_NE(std::string(e.what()).find("Rig.Camera.Width"), std::string::npos);
  }
}
