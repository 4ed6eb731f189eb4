// Voxel map: means of position, colour (coloured points only) and temperature (valid ones only);
// merging moved maps keeps them; top views put the right colour at the right pixel.
#include <rc/mapping/render.hpp>
#include <rc/mapping/voxel_map.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

// The surface rule (SurfaceTemperatureConfig): a wall x = x0 sampled on a 1 cm grid over
// y, z in [-0.3, 0.3) by one "sweep" at x = xa with a temperature and another at x = xb without.
namespace {
void addWall(VoxelMap& m, double x, bool warm, double y_max = 0.3, double noise_m = 0, std::mt19937* rng = nullptr) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (int iy = -30; iy < 30; ++iy)
    for (int iz = -30; iz < 30; ++iz) {
      const double y = 0.01 * iy + 0.005, z = 0.01 * iz + 0.005;
      const double t = 30.0 + 10.0 * z;  // a known field, degC
      m.add({x + (rng ? noise_m * g(*rng) : 0.0), y, z}, nullptr, warm && y < y_max ? float(t) : NAN);
    }
}
}  // namespace

TEST(VoxelMap, SurfaceRuleGivesTheObservedTemperatureToTheSameSurfaceElement) {
  // Sweep A's points 1 cm before x = 3.0 (voxel layer 99), sweep B's 1 cm behind (layer 100):
  // one surface 2 cm apart along its normal, < 3 cm: every B voxel takes A's temperature at the
  // same y, z (the field varies 10 degC/m in z; a voxel's mean z is its centre, and A's voxel
  // at the same y, z has the same mean, so the value is exact up to float rounding).
  VoxelMap m(0.03);
  addWall(m, 2.99, true);
  addWall(m, 3.01, false);
  const MapPoints plain = m.points();
  EXPECT_TRUE(plain.temperature_from_surface.empty());
  size_t cold = 0;
  for (float t : plain.temperature_c) cold += !std::isfinite(t);
  ASSERT_EQ(cold, 400u);  // 20 x 20 voxels of B
  const MapPoints p = m.points(SurfaceTemperatureConfig{});
  ASSERT_EQ(p.size(), plain.size());
  EXPECT_EQ(p.surfaceTemperatures(), 400u);
  for (size_t i = 0; i < p.size(); ++i) {
    ASSERT_TRUE(std::isfinite(p.temperature_c[i]));
    EXPECT_NEAR(p.temperature_c[i], 30.0 + 10.0 * p.xyz[i].z(), 1e-4);
    EXPECT_EQ(p.temperature_from_surface[i], p.xyz[i].x() > 3.0f ? 1 : 0);
  }
  // Switched off: the same voxels, no temperature given.
  SurfaceTemperatureConfig off;
  off.enabled = false;
  const MapPoints q = m.points(off);
  EXPECT_EQ(q.surfaceTemperatures(), 0u);
  for (size_t i = 0; i < q.size(); ++i) EXPECT_EQ(std::isfinite(q.temperature_c[i]), std::isfinite(plain.temperature_c[i]));
}

TEST(VoxelMap, SurfaceRuleKeepsApartSurfacesBeyondTheRangeNoise) {
  // B 3.5 cm behind A (layers 99 and 100 again, in one block): beyond the 3 cm tolerance, another
  // surface; 2.5 cm: the same one.
  for (const double gap : {0.035, 0.025}) {
    VoxelMap m(0.03);
    addWall(m, 2.995 - gap / 2 - 0.0025, true);  // A at 2.9675 (far) / 2.9725 (near): layer 98 / 99
    addWall(m, 2.995 + gap / 2 - 0.0025, false);
    const MapPoints p = m.points(SurfaceTemperatureConfig{});
    EXPECT_EQ(p.surfaceTemperatures(), gap > 0.03 ? 0u : 400u) << "gap " << gap;
  }
}

TEST(VoxelMap, SurfaceRuleDoesNotSpreadAlongTheSurfacePastAFrameBorder) {
  // One layer: the left part (y < 0) seen, the right part not. Neighbours across the border are
  // one voxel (3 cm) apart along the surface, more than 1.5 cm: nothing is given.
  VoxelMap one(0.03);
  addWall(one, 2.985, true, 0.0);
  const MapPoints p1 = one.points(SurfaceTemperatureConfig{});
  EXPECT_EQ(p1.surfaceTemperatures(), 0u);
  // Two sweeps 2 cm apart (a registration's offset) with the laser's range noise (1 cm, the
  // simulator's sigma): A seen for y < 0, B never. Only voxels without a temperature of their own
  // take one, none past the border by more than the tangential tolerance (a given voxel's mean
  // lies within 1.5 cm across the surface of a seen voxel's, whose y < 0; the estimated normal
  // is off x by the noise, so the bound is loosened by 3 cm * sin 15 deg = 0.8 cm), each with the
  // field's value near its place (10 degC/m over at most the 3.4 cm between the two means:
  // 0.34 degC). Against the same rule with the true normal (x), the estimated one agrees on at
  // least 90 % of the voxels without a temperature of their own.
  std::mt19937 rng(7);
  VoxelMap m(0.03);
  addWall(m, 2.99, true, 0.0, 0.01, &rng);
  addWall(m, 3.01, false, 0.3, 0.01, &rng);
  const MapPoints plain = m.points();
  const MapPoints p = m.points(SurfaceTemperatureConfig{});
  size_t given = 0, cold = 0, agree = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const bool own = std::isfinite(plain.temperature_c[i]);
    if (p.temperature_from_surface[i]) {
      ++given;
      EXPECT_FALSE(own);
      EXPECT_LT(p.xyz[i].y(), 0.015f + 0.008f);
      EXPECT_NEAR(p.temperature_c[i], 30.0 + 10.0 * p.xyz[i].z(), 0.34);
    }
    if (own) continue;
    ++cold;
    bool oracle = false;  // a seen voxel within 3 cm along x and 1.5 cm across, in the block
    for (size_t j = 0; j < p.size() && !oracle; ++j) {
      if (!std::isfinite(plain.temperature_c[j])) continue;
      const Eigen::Vector3f d = plain.xyz[j] - plain.xyz[i];
      const bool block = std::fabs(std::floor(plain.xyz[j].x() / 0.03f) - std::floor(plain.xyz[i].x() / 0.03f)) <= 1 &&
                         std::fabs(std::floor(plain.xyz[j].y() / 0.03f) - std::floor(plain.xyz[i].y() / 0.03f)) <= 1 &&
                         std::fabs(std::floor(plain.xyz[j].z() / 0.03f) - std::floor(plain.xyz[i].z() / 0.03f)) <= 1;
      oracle = block && std::fabs(d.x()) <= 0.03f && std::hypot(d.y(), d.z()) <= 0.015f;
    }
    agree += oracle == (p.temperature_from_surface[i] == 1);
  }
  EXPECT_GT(given, 20u);
  ASSERT_GT(cold, 100u);
  EXPECT_GE(double(agree) / double(cold), 0.9) << agree << " of " << cold;
}

TEST(VoxelMap, SurfaceRuleConfigIsValidated) {
  SurfaceTemperatureConfig c;
  EXPECT_NO_THROW(c.validate());
  c.normal_tolerance_m = -0.01;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.tangential_tolerance_m = NAN;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.min_block_voxels = 2;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.min_block_voxels = 28;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  VoxelMap m(0.03);
  EXPECT_THROW(m.points(c), std::invalid_argument);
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
