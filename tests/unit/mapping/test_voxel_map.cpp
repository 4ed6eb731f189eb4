// Voxel map: means of position, colour (coloured points only) and temperature (valid ones only);
// merging moved maps keeps them; top views put the right colour at the right pixel.
#include <rc/mapping/render.hpp>
#include <rc/mapping/voxel_map.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::mapping;

TEST(VoxelMap, KeepsMeansOfValidValues) {
  VoxelMap m(0.1);
  const uint8_t red[3] = {200, 10, 0}, blue[3] = {0, 20, 100};
  m.add({0.01, 0.02, 0.03}, red, 30.0f);
  m.add({0.03, 0.04, 0.05}, blue, NAN);         // no temperature: colour only
  m.add({0.05, 0.06, 0.07}, nullptr, 40.0f);    // no colour: temperature only
  m.add({0.25, 0.0, 0.0}, nullptr, NAN);        // another voxel, nothing but geometry
  m.add({NAN, 0.0, 0.0}, red, 10.0f);           // skipped
  ASSERT_EQ(m.size(), 2u);
  const MapPoints p = m.points();
  ASSERT_EQ(p.size(), 2u);
  // Sorted by key: x cell 0 before x cell 2.
  EXPECT_NEAR(p.xyz[0].x(), 0.03f, 1e-6);
  EXPECT_NEAR(p.xyz[0].y(), 0.04f, 1e-6);
  EXPECT_NEAR(p.xyz[0].z(), 0.05f, 1e-6);
  EXPECT_EQ(p.rgb[0], 100);  // (200 + 0) / 2
  EXPECT_EQ(p.rgb[1], 15);
  EXPECT_EQ(p.rgb[2], 50);
  EXPECT_FLOAT_EQ(p.temperature_c[0], 35.0f);  // (30 + 40) / 2, the NaN left out
  EXPECT_EQ(p.count[0], 3u);
  EXPECT_TRUE(std::isnan(p.temperature_c[1]));
  EXPECT_EQ(p.rgb[3], 0);
  EXPECT_EQ(p.count[1], 1u);
  EXPECT_THROW(VoxelMap(0.0), std::invalid_argument);
}

TEST(VoxelMap, MergeMovesMeansAndKeepsWeights) {
  VoxelMap a(0.1), b(0.1);
  a.add({0.02, 0.02, 0.02}, nullptr, 20.0f);
  a.add({0.04, 0.04, 0.04}, nullptr, 22.0f);  // mean (0.03, 0.03, 0.03), 21 degC, weight 2
  b.add({1.05, 0.02, 0.03}, nullptr, 30.0f);  // lands in the same voxel after the move below
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << 1.0, 0, 0;
  VoxelMap m(0.1);
  m.merge(a, T);  // (1.03, 0.03, 0.03)
  m.merge(b);
  const MapPoints p = m.points();
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p.xyz[0].x(), (2 * 1.03 + 1.05) / 3, 1e-6);
  EXPECT_NEAR(p.xyz[0].y(), (2 * 0.03 + 0.02) / 3, 1e-6);
  EXPECT_NEAR(p.temperature_c[0], (20 + 22 + 30) / 3.0, 1e-5);
  EXPECT_EQ(p.count[0], 3u);
}

TEST(TopView, HighestPointColouredByHeightAndTemperature) {
  MapPoints m;
  m.voxel_m = 0.05f;
  // A floor point and, at another place, a column of two points: the top one is shown.
  // Above the column, a point without temperature (seen only at a glancing angle).
  m.xyz = {{0, 0, 0}, {1, 0, 0.5f}, {1, 0, 1.0f}, {0, 1, 2.5f}, {1, 0, 1.2f}};
  m.rgb.assign(15, 0);
  m.temperature_c = {20.0f, 25.0f, 40.0f, 99.0f, NAN};
  m.count = {1, 1, 1, 1, 1};
  TopViewOptions o;
  o.metres_per_pixel = 0.1;
  o.z_cut_m = 2.0;  // the point at 2.5 m (a ceiling) is left out
  o.z_lo = 0;
  o.z_hi = 1;
  RgbImage img = renderTopView(m, o);
  auto px = [&](double x, double y) {
    const auto p = img.pixelOf(x, y);
    return &img.rgb[3 * (size_t(p.y()) * img.width + p.x())];
  };
  uint8_t lo[3], hi[3];
  heightColour(0.0, lo);
  heightColour(1.0, hi);
  EXPECT_EQ(px(0, 0)[0], lo[0]);
  EXPECT_EQ(px(0, 0)[2], lo[2]);
  EXPECT_EQ(px(1, 0)[0], hi[0]);
  EXPECT_EQ(px(1, 0)[1], hi[1]);
  EXPECT_EQ(px(0, 1)[0], 255);  // the ceiling point is cut: background
  o.colour = TopViewColour::Temperature;
  o.t_lo = 20;
  o.t_hi = 40;
  img = renderTopView(m, o);
  uint8_t cold[3], hot[3];
  ironColour(0.0, cold);
  ironColour(1.0, hot);
  EXPECT_EQ(px(0, 0)[0], cold[0]);
  EXPECT_EQ(px(1, 0)[2], hot[2]);  // the highest valid temperature of the column: 40 degC
  EXPECT_EQ(px(1, 0)[0], hot[0]);
  EXPECT_THROW(renderTopView(MapPoints{}, o), std::invalid_argument);
}
