// One fused-point schema: the Slice constants of interfaces/RcFusion.ice equal the library's flag
// bits (rc/io/fused_schema.hpp), and a fused sweep written by libs/fusion is read by libs/mapping
// with the same columns and flags.
#include <RcFusion.h>

#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>
#include <rc/io/fused_schema.hpp>
#include <rc/mapping/sweep.hpp>

#include <cmath>
#include <filesystem>

TEST(FusedSchema, SliceConstantsEqualTheLibraryFlags) {
  EXPECT_EQ(rc::FlagRgb, rc::io::FlagRgb);
  EXPECT_EQ(rc::FlagTemperature, rc::io::FlagTemperature);
  EXPECT_EQ(rc::FlagOccluded, rc::io::FlagOccluded);
  EXPECT_EQ(rc::FlagGlancing, rc::io::FlagGlancing);
  EXPECT_EQ(rc::FlagTooFar, rc::io::FlagTooFar);
  EXPECT_EQ(rc::FlagMixedEdge, rc::io::FlagMixedEdge);
  EXPECT_EQ(rc::FlagHot, rc::io::FlagHot);
  EXPECT_EQ(rc::FlagThermalEdge, rc::io::FlagThermalEdge);
  // Eight distinct bits of one byte.
  const int all = rc::FlagRgb | rc::FlagTemperature | rc::FlagOccluded | rc::FlagGlancing | rc::FlagTooFar |
                  rc::FlagMixedEdge | rc::FlagHot | rc::FlagThermalEdge;
  EXPECT_EQ(all, 255);
}

TEST(FusedSchema, FusionWritesWhatMappingReads) {
  rc::fusion::FusedCloud c;
  c.sweep_id = 3;
  c.start_us = 1'000'000;
  c.end_us = 2'000'000;
  c.hot_threshold_c = 30.5f;
  c.T_world_robot_start = rc::geometry::fromXyzRpy(1, 2, 0, 0, 0, 0.5);
  c.T_world_robot_end = rc::geometry::fromXyzRpy(1.5, 2, 0, 0, 0, 0.6);
  const uint8_t flags[4] = {rc::io::FlagRgb | rc::io::FlagTemperature, rc::io::FlagGlancing, rc::io::FlagMixedEdge,
                            rc::io::FlagTemperature | rc::io::FlagHot | rc::io::FlagThermalEdge};
  for (int i = 0; i < 4; ++i) {
    c.resize(size_t(i) + 1);
    for (int k = 0; k < 3; ++k) c.xyz_world[3 * i + k] = float(i + 0.25 * k);
    c.rgb[3 * i] = uint8_t(10 * i);
    c.temperature_c[i] = (flags[i] & rc::io::FlagTemperature) ? 20.0f + i : NAN;
    c.stamps_us[i] = c.start_us + i * 1000;
    c.flags[i] = flags[i];
  }
  const std::string path = (std::filesystem::temp_directory_path() / "rc_fused_schema_test.ply").string();
  rc::fusion::writeFusedPly(path, c);
  const rc::mapping::Sweep s = rc::mapping::readSweepPly(path);
  std::filesystem::remove(path);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s.sweep_id, 3);
  EXPECT_EQ(s.start_us, 1'000'000);
  EXPECT_EQ(s.end_us, 2'000'000);
  EXPECT_FLOAT_EQ(s.hot_threshold_c, 30.5f);
  EXPECT_TRUE(s.T_world_robot_start.isApprox(c.T_world_robot_start, 1e-12));
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(s.flags[i], flags[i]) << i;
    EXPECT_EQ(s.xyz_world[i].x(), c.xyz_world[3 * i]);
    EXPECT_EQ(s.rgb[3 * i], c.rgb[3 * i]);
    if (flags[i] & rc::io::FlagTemperature)
      EXPECT_EQ(s.temperature_c[i], c.temperature_c[i]);
    else
      EXPECT_TRUE(std::isnan(s.temperature_c[i]));
  }
}
