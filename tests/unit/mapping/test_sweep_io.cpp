// The fused-sweep PLY: round trip of the header and the columns the mapper uses; clear errors.
#include <rc/io/cloud.hpp>
#include <rc/mapping/sweep.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace rc::mapping;
namespace fs = std::filesystem;

namespace {
fs::path tmpDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("rc_mapping_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(SweepIo, RoundTrip) {
  Sweep s;
  s.sweep_id = 42;
  s.start_us = 1'000'123;
  s.end_us = 6'000'456;
  s.T_world_robot_start.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.T_world_robot_start.translation() << 1.5, -2.0, 0.01;
  s.T_world_robot_end = s.T_world_robot_start;
  s.T_world_robot_end.translation().x() += 0.1;
  s.hot_threshold_c = 31.5f;
  s.xyz_world = {{1, 2, 3}, {4, 5, 6}};
  s.rgb = {10, 20, 30, 40, 50, 60};
  s.temperature_c = {25.0f, NAN};
  s.flags = {rc::io::FlagRgb | rc::io::FlagTemperature, rc::io::FlagRgb | rc::io::FlagGlancing};
  s.stamps_us = {1'000'123, 5'999'999};
  const auto dir = tmpDir("rt");
  writeSweepPly((dir / "sweep_000042.ply").string(), s);
  const Sweep r = readSweepPly((dir / "sweep_000042.ply").string());
  EXPECT_EQ(r.sweep_id, 42);
  EXPECT_EQ(r.start_us, 1'000'123);
  EXPECT_EQ(r.end_us, 6'000'456);
  EXPECT_LT((r.T_world_robot_start.matrix() - s.T_world_robot_start.matrix()).norm(), 1e-12);
  EXPECT_LT((r.T_world_robot_end.matrix() - s.T_world_robot_end.matrix()).norm(), 1e-12);
  EXPECT_FLOAT_EQ(r.hot_threshold_c, 31.5f);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.xyz_world[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(r.rgb, s.rgb);
  EXPECT_FLOAT_EQ(r.temperature_c[0], 25.0f);
  EXPECT_TRUE(std::isnan(r.temperature_c[1]));
  EXPECT_EQ(r.flags, s.flags);
  // Beam stamps travel as dt (s since start_us, float): exact to the microsecond over 5 s.
  EXPECT_EQ(r.stamps_us, s.stamps_us);
  // The robot-frame columns are T_world_robot_start^-1 * xyz.
  const rc::io::Cloud c = rc::io::readPly((dir / "sweep_000042.ply").string());
  const Eigen::Vector3d p = s.T_world_robot_start.inverse() * Eigen::Vector3d(1, 2, 3);
  EXPECT_NEAR((*c.find("xs"))[0], p.x(), 1e-5);
  EXPECT_NEAR((*c.find("zs"))[0], p.z(), 1e-5);
  // A directory source finds it.
  auto src = openSweepDirectory(dir.string());
  EXPECT_EQ(src->count(), 1);
  EXPECT_TRUE(src->next().has_value());
  EXPECT_FALSE(src->next().has_value());
  fs::remove_all(dir);
}

TEST(SweepIo, ClearErrors) {
  const auto dir = tmpDir("bad");
  // A PLY without the fused-sweep header.
  rc::io::Cloud c;
  c.x = {1};
  c.y = {2};
  c.z = {3};
  rc::io::writePly((dir / "plain.ply").string(), c);
  try {
    readSweepPly((dir / "plain.ply").string());
    FAIL() << "no error";
  } catch (const MappingError& e) {
    EXPECT_NE(std::string(e.what()).find("rc-fused-sweep"), std::string::npos) << e.what();
  }
  c.comment = "rc-fused-sweep 1\nsweep_id 3";  // no pose
  rc::io::writePly((dir / "nopose.ply").string(), c);
  EXPECT_THROW(readSweepPly((dir / "nopose.ply").string()), MappingError);
  c.comment = "rc-fused-sweep 2";
  rc::io::writePly((dir / "v2.ply").string(), c);
  EXPECT_THROW(readSweepPly((dir / "v2.ply").string()), MappingError);
  std::ofstream((dir / "junk.ply").string()) << "not a ply";
  EXPECT_THROW(readSweepPly((dir / "junk.ply").string()), rc::io::CloudError);
  EXPECT_THROW(openSweepDirectory((dir / "missing").string()), MappingError);
  fs::create_directories(dir / "empty");
  EXPECT_THROW(openSweepDirectory((dir / "empty").string()), MappingError);
  Sweep s;
  s.xyz_world = {{0, 0, 0}};
  s.rgb = {1, 2};
  EXPECT_THROW(s.validate(), MappingError);
  fs::remove_all(dir);
}
