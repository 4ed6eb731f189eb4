#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

using namespace rc::fusion;

namespace {

std::string tmpPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rc_fusion_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

FusedCloud sample() {
  FusedCloud c;
  c.sweep_id = 12;
  c.start_us = 1'234'567'890;
  c.end_us = c.start_us + 9'876'543;
  c.T_world_robot_start = rc::geometry::fromXyzRpy(1.5, -2.25, 0.125, 0.1, -0.2, 2.9);
  c.T_world_robot_end = rc::geometry::fromXyzRpy(2.5, -2.0, 0.2, 0.0, 0.05, -3.0);
  c.hot_threshold_c = 28.5f;
  c.resize(5);
  for (size_t p = 0; p < 5; ++p) {
    for (int a = 0; a < 3; ++a) {
      c.xyz_world[3 * p + a] = 0.1f * p + a;
      c.xyz_sensor[3 * p + a] = -0.3f * p + 2 * a;
      c.rgb[3 * p + a] = uint8_t(40 * p + a);
    }
    c.intensity[p] = 100.0f * p;
    c.stamps_us[p] = c.start_us + int64_t(p) * 2'345'678;
    c.flags[p] = uint8_t(p == 2 ? 0 : (FlagTemperature | FlagRgb | (p == 4 ? FlagHot : 0)));
    c.temperature_c[p] = p == 2 ? NAN : 20.0f + p;
    c.glancing_rad[p] = p == 2 ? NAN : 0.1f * p;
    c.thermal_frame_ids[p] = p == 2 ? -1 : int32_t(1000000 + p);
  }
  c.flags[3] |= FlagMixedEdge | FlagThermalEdge;
  return c;
}

}  // namespace

TEST(FusedIo, PlyRoundTrip) {
  const FusedCloud c = sample();
  const std::string path = tmpPath("rt.ply");
  writeFusedPly(path, c);
  const FusedCloud r = readFusedPly(path);
  std::remove(path.c_str());
  EXPECT_EQ(r.sweep_id, c.sweep_id);
  EXPECT_EQ(r.start_us, c.start_us);
  EXPECT_EQ(r.end_us, c.end_us);
  EXPECT_LT((r.T_world_robot_start.matrix() - c.T_world_robot_start.matrix()).norm(), 1e-15);
  EXPECT_LT((r.T_world_robot_end.matrix() - c.T_world_robot_end.matrix()).norm(), 1e-15);
  EXPECT_EQ(r.hot_threshold_c, c.hot_threshold_c);
  ASSERT_EQ(r.size(), c.size());
  EXPECT_EQ(r.xyz_world, c.xyz_world);
  EXPECT_EQ(r.xyz_sensor, c.xyz_sensor);
  EXPECT_EQ(r.rgb, c.rgb);
  EXPECT_EQ(r.intensity, c.intensity);
  EXPECT_EQ(r.flags, c.flags);
  EXPECT_EQ(r.thermal_frame_ids, c.thermal_frame_ids);
  EXPECT_EQ(r.stamps_us, c.stamps_us);  // dt as float seconds: within 1 us up to ~16 s
  for (size_t p = 0; p < c.size(); ++p) {
    if (std::isnan(c.temperature_c[p])) {
      EXPECT_TRUE(std::isnan(r.temperature_c[p]));
      EXPECT_TRUE(std::isnan(r.glancing_rad[p]));
    } else {
      EXPECT_EQ(r.temperature_c[p], c.temperature_c[p]);
      EXPECT_EQ(r.glancing_rad[p], c.glancing_rad[p]);
    }
    EXPECT_EQ(r.grid_index[p], -1);
  }
}

TEST(FusedIo, HeaderAndPropertiesFollowTheFormat) {
  const rc::io::Cloud io = toIoCloud(sample());
  std::istringstream is(io.comment);
  std::vector<std::string> lines;
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0], "rc-fused-sweep 1");
  EXPECT_EQ(lines[1], "sweep_id 12");
  EXPECT_EQ(lines[2], "start_us 1234567890");
  EXPECT_EQ(lines[3], "end_us 1244444433");
  EXPECT_EQ(lines[4].rfind("T_world_robot_start ", 0), 0u);
  EXPECT_EQ(lines[5].rfind("T_world_robot_end ", 0), 0u);
  EXPECT_EQ(lines[6], "hot_threshold_c 28.5");
  const std::vector<std::string> want = {"xs", "ys", "zs", "temperature", "intensity", "glancing", "dt", "flags", "thermal_frame"};
  EXPECT_EQ(io.float_names, want);
  EXPECT_EQ(io.red.size(), 5u);
  // dt of point 1: 2.345678 s.
  EXPECT_FLOAT_EQ((*io.find("dt"))[1], 2.345678f);
  EXPECT_EQ((*io.find("flags"))[4], float(FlagTemperature | FlagRgb | FlagHot));
  // NaN threshold survives.
  FusedCloud c = sample();
  c.hot_threshold_c = NAN;
  EXPECT_TRUE(std::isnan(fromIoCloud(toIoCloud(c)).hot_threshold_c));
}

TEST(FusedIo, BadFilesAreFormatErrors) {
  EXPECT_THROW(readFusedPly("/nonexistent/dir/x.ply"), FormatError);
  rc::io::Cloud io = toIoCloud(sample());
  rc::io::Cloud wrong = io;
  wrong.comment = "rc-map 1";
  EXPECT_THROW(fromIoCloud(wrong), FormatError);
  wrong = io;
  wrong.comment.replace(wrong.comment.find("sweep_id 12"), 11, "sweep_id xx");
  EXPECT_THROW(fromIoCloud(wrong), FormatError);
  wrong = io;
  wrong.float_names.pop_back();
  wrong.float_values.pop_back();
  EXPECT_THROW(fromIoCloud(wrong), FormatError);
  EXPECT_THROW(poseFromHeader("1 2 3"), FormatError);
  FusedCloud bad = sample();
  bad.flags.pop_back();
  EXPECT_THROW(toIoCloud(bad), InvalidInput);
  EXPECT_THROW(writeFusedPly("/nonexistent/dir/x.ply", sample()), FormatError);
  // A plain PLY without the header.
  const std::string path = tmpPath("plain.ply");
  rc::io::Cloud plain;
  plain.x = {1};
  plain.y = {2};
  plain.z = {3};
  rc::io::writePly(path, plain);
  EXPECT_THROW(readFusedPly(path), FormatError);
  std::remove(path.c_str());
}
