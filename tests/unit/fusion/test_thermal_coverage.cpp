// thermalCoverage on closed-form scenes: a flat wall 3 m in front of the camera, points on a
// 2.5 cm grid (four to a 5 cm cell, none on a cell boundary), the camera at the origin looking
// along x with the default rules (37.5 x 50 deg, 6 m, 45 deg incidence).
#include <rc/fusion/thermal_coverage.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::fusion;

namespace {

constexpr double kStep = 0.025;

// A rectangle of points on the plane x = x0 over y in [y0, y1], z in [z0, z1], temperatures from
// warm(y, z) (NaN = none).
template <class Warm>
void addPlane(std::vector<float>& xyz, std::vector<float>& t, double x0, double y0, double y1, double z0, double z1,
              Warm warm) {
  for (double y = y0 + kStep / 2; y < y1; y += kStep)
    for (double z = z0 + kStep / 2; z < z1; z += kStep) {
      xyz.insert(xyz.end(), {float(x0), float(y), float(z)});
      t.push_back(warm(y, z));
    }
}

// Reachable area in m^2 of the points with x within 0.1 of x0 (cells of 0.05 m, four points each).
double reachableArea(const ThermalCoverageResult& r, const std::vector<float>& xyz, double x0) {
  size_t pts = 0;
  for (size_t i = 0; i < r.point_class.size(); ++i)
    pts += r.point_class[i] != 0 && std::fabs(xyz[3 * i] - x0) < 0.1;
  return double(pts) * kStep * kStep;
}

const std::vector<Isometry3d> kOrigin{Isometry3d::Identity()};
auto none = [](double, double) { return NAN; };

}  // namespace

// With the pan table held at 0, the reachable part of the wall is the camera's footprint on it:
// |y| <= 3 tan(18.75 deg), |z| <= 3 tan(25 deg) (inside the 45 deg disc y^2 + z^2 <= 9 and 6 m).
// Cells whose centroid falls inside count whole: the area is off by at most half a cell along the
// rectangle's 9.7 m perimeter (0.25 m^2); the cell grid and the rectangle here differ by less.
TEST(ThermalCoverage, FixedPanSeesTheFootprint) {
  std::vector<float> xyz, t;
  addPlane(xyz, t, 3.0, -5, 5, -3, 3, none);
  ThermalCoverageConfig cfg;
  cfg.pan_min_rad = cfg.pan_max_rad = 0;
  const auto r = thermalCoverage(xyz, t, kOrigin, cfg);
  const double expected = (2 * 3 * std::tan(cfg.hfov_rad / 2)) * (2 * 3 * std::tan(cfg.vfov_rad / 2));
  EXPECT_NEAR(reachableArea(r, xyz, 3.0), expected, 0.25);
  EXPECT_EQ(r.points_with_temperature, 0u);
  EXPECT_EQ(r.reachable_seen_cells, 0u);
  EXPECT_EQ(r.cells, size_t(200 * 120));
}

// Panning over +-90 deg centres every point horizontally, so the limits left are the vertical
// field |z| <= tan(25 deg) sqrt(9 + y^2) and the 45 deg incidence disc y^2 + z^2 <= 9: the area
// is the integral of 2 min(sqrt(9 - y^2), tan(25 deg) sqrt(9 + y^2)) over y in [-3, 3].
// Temperatures on the half y > 0 only: by symmetry half the reachable cells are seen.
TEST(ThermalCoverage, PanningSeesTheIncidenceDiscWithinTheVerticalField) {
  std::vector<float> xyz, t;
  addPlane(xyz, t, 3.0, -5, 5, -3, 3, [](double y, double) { return y > 0 ? 30.0f : NAN; });
  ThermalCoverageConfig cfg;
  const auto r = thermalCoverage(xyz, t, kOrigin, cfg);
  const double tv = std::tan(cfg.vfov_rad / 2);
  double expected = 0;
  const int N = 200000;
  for (int i = 0; i < N; ++i) {
    const double y = -3 + 6 * (i + 0.5) / N;
    expected += 2 * std::min(std::sqrt(9 - y * y), tv * std::sqrt(9 + y * y)) * 6.0 / N;
  }
  EXPECT_NEAR(reachableArea(r, xyz, 3.0), expected, 0.3);  // ~15 m of boundary, half a cell
  EXPECT_NEAR(double(r.reachable_seen_cells), 0.5 * double(r.reachable_cells), 2.0);
  EXPECT_NEAR(r.reachable_fraction(), 0.5, 0.01);
  EXPECT_NEAR(r.points_fraction(), 0.5, 1e-9);
  EXPECT_EQ(r.seen_cells, r.cells / 2);
}

// A 0.6 m plate 1.5 m away hides a 1.2 m square of the wall behind it (its shadow, twice its size
// from a point camera); the plate itself is reachable. Cells well inside the shadow must be
// hidden and cells clearly outside it seen (the splatted depth buffer widens the shadow by less
// than 0.1 m on the wall).
TEST(ThermalCoverage, AnOccluderHidesItsShadow) {
  std::vector<float> xyz, t;
  addPlane(xyz, t, 3.0, -5, 5, -3, 3, none);
  const size_t wall = t.size();
  addPlane(xyz, t, 1.5, -0.3, 0.3, -0.3, 0.3, none);
  const auto r = thermalCoverage(xyz, t, kOrigin);
  size_t inside = 0, inside_reached = 0, ring = 0, ring_reached = 0;
  for (size_t i = 0; i < wall; ++i) {
    const double y = std::fabs(xyz[3 * i + 1]), z = std::fabs(xyz[3 * i + 2]);
    if (std::max(y, z) < 0.55) {
      ++inside;
      inside_reached += r.point_class[i] != 0;
    } else if (std::max(y, z) > 0.75 && std::max(y, z) < 1.2) {
      ++ring;
      ring_reached += r.point_class[i] != 0;
    }
  }
  EXPECT_GT(inside, 1000u);
  EXPECT_EQ(inside_reached, 0u);
  EXPECT_EQ(ring_reached, ring);
  for (size_t i = wall; i < t.size(); ++i) EXPECT_NE(r.point_class[i], 0) << "plate point " << i;
}

// Behind the camera: the pan reaches +-90 deg and the field adds +-18.75 deg, so a wall 3 m
// behind is out of reach within 6 m; the floor 1 m below is seen at more than 45 deg everywhere
// within the vertical field (its normal is 65 deg or more from any ray in it).
TEST(ThermalCoverage, BehindAndGrazingAreOutOfReach) {
  std::vector<float> xyz, t;
  addPlane(xyz, t, -3.0, -5, 5, -3, 3, none);
  for (double x = -5 + kStep / 2; x < 5; x += kStep)
    for (double y = -5 + kStep / 2; y < 5; y += kStep) {
      xyz.insert(xyz.end(), {float(x), float(y), -1.0f});
      t.push_back(20.0f);
    }
  const auto r = thermalCoverage(xyz, t, kOrigin);
  EXPECT_EQ(r.reachable_cells, 0u);
  EXPECT_GT(r.seen_cells, 0u);  // the floor carries temperatures, reachable or not
}

// Viewpoints that add nothing (the same pose) are skipped; a second viewpoint that faces the
// back wall reaches it.
TEST(ThermalCoverage, ViewpointsAccumulate) {
  std::vector<float> xyz, t;
  addPlane(xyz, t, -3.0, -5, 5, -3, 3, none);
  Isometry3d back = Isometry3d::Identity();
  back.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto r = thermalCoverage(xyz, t, {Isometry3d::Identity(), Isometry3d::Identity(), back});
  EXPECT_EQ(r.viewpoints_used, 2u);
  EXPECT_GT(r.reachable_cells, 5000u);
}

TEST(ThermalCoverage, BadInputIsRefused) {
  EXPECT_THROW(thermalCoverage({0, 0}, {}, kOrigin), InvalidInput);
  EXPECT_THROW(thermalCoverage({0, 0, 0}, {}, kOrigin), InvalidInput);
  ThermalCoverageConfig cfg;
  cfg.cell_m = 0;
  EXPECT_THROW(thermalCoverage({}, {}, kOrigin, cfg), InvalidInput);
  cfg = {};
  cfg.pan_min_rad = 1, cfg.pan_max_rad = 0;
  EXPECT_THROW(cfg.validate(), InvalidInput);
  const auto r = thermalCoverage({}, {}, kOrigin);
  EXPECT_EQ(r.points, 0u);
  EXPECT_EQ(r.reachable_fraction(), 0.0);
}
