// rc::fusion::alignThermalToDepthEdges: the thermal camera's orientation refined from the laser's
// depth edges against the thermal image's edges. Rendered ground truth: a warm plate 1.5 m in front
// of a cold wall, scanned by a grid of laser rays whose outline is dilated as a beam cone dilates
// it (a beam reports the plate while its centre is up to `dilation` outside it), and a thermal
// image rendered (8 x 8 rays per pixel, a box footprint) from the true camera, which is the
// believed camera turned by a known small rotation. The fit must find that rotation: the plate's
// corners then project within a small fraction of a pixel of where the true camera sees them.
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_alignment.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::fusion;
using Eigen::Vector3d;
using rc::geometry::CameraModel;

namespace {

struct Plate {
  double x = 1.5;                  // plane x = 1.5 m (world), facing the sensors at the origin
  double y0 = -0.15, y1 = 0.20;    // extent (m)
  double z0 = -0.12, z1 = 0.10;
  double wall_x = 5.0;
  double plate_c = 30.0, wall_c = 10.0;
  bool inside(double y, double z, double grow = 0) const {
    return y >= y0 - grow && y <= y1 + grow && z >= z0 - grow && z <= z1 + grow;
  }
};

Isometry3d rotation(const Vector3d& w) {
  Isometry3d T = Isometry3d::Identity();
  if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return T;
}

// The believed camera: at (0, 0.05, 0.02), looking along +x (optical z = world x, x = -y, y = -z).
Isometry3d believedCamera() {
  Isometry3d T = Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Vector3d(0, 0.05, 0.02);
  return T;
}

// The temperature a ray from o along d sees.
double cast(const Plate& p, const Vector3d& o, const Vector3d& d) {
  const double t = (p.x - o.x()) / d.x();
  const Vector3d h = o + t * d;
  return p.inside(h.y(), h.z()) ? p.plate_c : p.wall_c;
}

ThermalImage render(const Plate& p, const Isometry3d& T_world_camera_true, const Isometry3d& T_world_camera_believed) {
  ThermalImage im;
  im.model = CameraModel::thermal();
  im.stamp_us = 1'000'000;
  im.frame_id = 7;
  const int W = im.model.width, H = im.model.height, n = 8;
  im.temperature_c.resize(size_t(W) * H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      double s = 0;
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          const Eigen::Vector2d px(u - 0.5 + (a + 0.5) / n, v - 0.5 + (b + 0.5) / n);
          const Vector3d d = T_world_camera_true.linear() * im.model.ray(px);
          s += cast(p, T_world_camera_true.translation(), d);
        }
      im.temperature_c[size_t(v) * W + u] = float(s / (n * n));
    }
  im.T_world_camera = T_world_camera_believed;
  return im;
}

struct Scan {
  SweepData sweep;
  FusedCloud cloud;
};

// A grid of rays from the origin (lines: elevation steps 0.33 deg, beams: azimuth steps 0.25 deg). A ray
// whose centre passes within `dilation` m of the plate (in its plane) returns the plate's range
// at its centre ray's intersection with the plate's plane; the others the wall.
Scan scan(const Plate& p, double dilation) {
  Scan s;
  const int L = 70, B = 100;
  const double az0 = -12.5 * M_PI / 180, el0 = -11.5 * M_PI / 180, daz = 0.25 * M_PI / 180, del = 0.33 * M_PI / 180;
  s.sweep.lines = L;
  s.sweep.beams = B;
  s.sweep.ranges_m.resize(size_t(L) * B);
  s.cloud.resize(size_t(L) * B);
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const double az = az0 + b * daz, el = el0 + l * del;
      // The grid is rolled 7 deg about the viewing direction, as a rotating scanner's lines cross
      // an outline at an angle: the beams along a side then sample every phase of the grid step.
      const Vector3d d = Eigen::AngleAxisd(7.0 * M_PI / 180, Vector3d::UnitX()) *
                         Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const double tp = p.x / d.x();
      const Vector3d h = tp * d;
      const double r = p.inside(h.y(), h.z(), dilation) ? tp : p.wall_x / d.x();
      const size_t g = size_t(l) * B + b;
      s.sweep.ranges_m[g] = float(r);
      const Vector3d q = r * d;
      for (int k = 0; k < 3; ++k) s.cloud.xyz_world[3 * g + k] = float(q[k]);
      s.cloud.grid_index[g] = int32_t(g);
      s.cloud.stamps_us[g] = 1'000'000;
    }
  return s;
}

// Mean image distance, over the plate's corners, between the corrected believed camera's
// projection and the true camera's.
double cornerError(const Plate& p, const Isometry3d& T_true, const Isometry3d& T_believed) {
  const CameraModel m = CameraModel::thermal();
  double e = 0;
  for (double y : {p.y0, p.y1})
    for (double z : {p.z0, p.z1}) {
      const Vector3d P(p.x, y, z);
      e += (*m.project(T_true.inverse() * P) - *m.project(T_believed.inverse() * P)).norm();
    }
  return e / 4;
}

const Vector3d kError(1.5e-3, -2.0e-3, 1.0e-3);  // rad, the camera's true turn from the believed pose

ThermalAlignmentConfig on() {  // the step is off as shipped
  ThermalAlignmentConfig c;
  c.enabled = true;
  return c;
}

}  // namespace

TEST(ThermalAlignment, RecoversTheCamerasTurnFromAPlatesOutline) {
  const Plate p;
  const Isometry3d Tb = believedCamera(), Tt = Tb * rotation(kError);
  const ThermalImage im = render(p, Tt, Tb);
  const Scan s = scan(p, 0.004);  // 4 mm: a 0.3 deg cone's radius at 1.5 m
  const PoseBuffer poses;
  const double before = cornerError(p, Tt, Tb);
  ASSERT_GT(before, 0.6);  // the error to correct: ~0.7-0.9 px
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, poses, {&im}, on());
  ASSERT_EQ(a.status, "applied") << "profiles " << a.profiles << ", sigma " << a.sigma_px;
  EXPECT_TRUE(a.applied);
  EXPECT_GT(a.profiles, 100);
  const double after = cornerError(p, Tt, Tb * a.correction());
  // The laser's outline is quantised to its grid (1.5 px steps along lines, 2 px across them):
  // 25-52 edge points a side leave a statistical error, which the fit's own 1 sigma bounds.
  EXPECT_LT(after, 0.2) << "before " << before << " px, sigma " << a.sigma_px << ", dilation " << a.dilation_px[0]
                        << " / " << a.dilation_px[1];
  EXPECT_LT(after, 3 * a.sigma_px + 0.02);
  // The two rotation components about the image axes (x: tilt, y: pan) are what the outline fixes.
  EXPECT_NEAR(a.rotation_rad.x(), kError.x(), 0.3e-3);
  EXPECT_NEAR(a.rotation_rad.y(), kError.y(), 0.3e-3);
  // The dilation (4 mm at 1.5 m ~ 0.9 px) is taken up by D, not by the rotation.
  EXPECT_GT(a.dilation_px[0], 0.3);
  EXPECT_GT(a.dilation_px[1], 0.3);
}

TEST(ThermalAlignment, ExactCameraStaysPut) {
  const Plate p;
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb, Tb);
  const Scan s = scan(p, 0.0);
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, on());
  ASSERT_EQ(a.status, "applied");
  const double after = cornerError(p, Tb, Tb * a.correction());
  EXPECT_LT(after, 0.2);
  EXPECT_LT(after, 3 * a.sigma_px + 0.02) << "sigma " << a.sigma_px;
}

TEST(ThermalAlignment, RefusesWithoutThermalContrast) {
  Plate p;
  p.plate_c = p.wall_c;  // the depth edges are there, the thermal edges are not
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb * rotation(kError), Tb);
  const Scan s = scan(p, 0.004);
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, on());
  EXPECT_EQ(a.status, "too_few_edges");
  EXPECT_FALSE(a.applied);
  EXPECT_GT(a.edge_points, 100);
  EXPECT_EQ(a.profiles, 0);
  EXPECT_TRUE(a.correction().isApprox(Isometry3d::Identity()));
}

TEST(ThermalAlignment, RefusesWhenOnlyOneEdgeDirectionIsSeen) {
  // The plate's left, top and bottom sides lie outside the laser's grid: only its right side
  // (y = y1) remains, so the outline's dilation and the camera's turn across it are one unknown.
  Plate p;
  p.y0 = -1.0;
  p.z0 = -1.0;
  p.z1 = 1.0;
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb * rotation(kError), Tb);
  const Scan s = scan(p, 0.004);
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, on());
  EXPECT_EQ(a.status, "unconstrained") << a.profiles << " profiles, sigma " << a.sigma_px;
  EXPECT_FALSE(a.applied);
}

TEST(ThermalAlignment, NoFramesAndBadInput) {
  const Plate p;
  const Scan s = scan(p, 0.004);
  EXPECT_EQ(alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {}, on()).status, "no_frames");
  const ThermalAlignmentConfig off;  // the default
  EXPECT_EQ(alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {}, off).status, "off");
  ThermalAlignmentConfig bad;
  bad.plateau_px = bad.search_px;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = ThermalAlignmentConfig{};
  bad.max_sigma_px = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = ThermalAlignmentConfig{};
  bad.min_profiles = 2;
  EXPECT_THROW(bad.validate(), InvalidInput);
  Scan wrong = s;
  wrong.cloud.grid_index[0] = int32_t(wrong.sweep.ranges_m.size());  // outside the grid
  EXPECT_THROW(alignThermalToDepthEdges(wrong.cloud, wrong.sweep, PoseBuffer(), {}, on()),
               InvalidInput);
  StreamFusionConfig sc;
  sc.thermal_alignment.search_px = -1;
  EXPECT_THROW(sc.validate(), InvalidInput);
}

TEST(ThermalAlignment, TimeBlendAppliesTheCorrection) {
  // A point 2 mm inside the plate's corner, blended between two frames: through the corrected
  // pose (here the true turn itself) the blend reads the image where the true camera sees the
  // point, through the believed pose where the believed camera does (closed form: the bilinear
  // sample at each projection; both frames are the same image).
  const Plate p;
  const Isometry3d Tb = believedCamera(), Tt = Tb * rotation(kError);
  ThermalImage a = render(p, Tt, Tb), b = a;
  b.stamp_us = a.stamp_us + 100'000;
  b.frame_id = 8;
  FusedCloud c;
  c.resize(1);
  c.hot_threshold_c = 20.0f;
  const Vector3d P(p.x, p.y1 - 0.002, p.z1 - 0.002);
  for (int k = 0; k < 3; ++k) c.xyz_world[size_t(k)] = float(P[k]);
  c.stamps_us[0] = a.stamp_us + 50'000;
  c.flags[0] = FlagTemperature;
  c.temperature_c[0] = 0;
  auto bilinear = [&](const Eigen::Vector2d& uv) {
    const int u0 = int(std::floor(uv.x())), v0 = int(std::floor(uv.y()));
    const double fu = uv.x() - u0, fv = uv.y() - v0;
    const int W = a.model.width;
    auto T = [&](int u, int v) { return double(a.temperature_c[size_t(v) * W + u]); };
    return (1 - fu) * (1 - fv) * T(u0, v0) + fu * (1 - fv) * T(u0 + 1, v0) + (1 - fu) * fv * T(u0, v0 + 1) +
           fu * fv * T(u0 + 1, v0 + 1);
  };
  const CameraModel m = CameraModel::thermal();
  const double at_true = bilinear(*m.project(Tt.inverse() * P)), at_believed = bilinear(*m.project(Tb.inverse() * P));
  ASSERT_GT(std::fabs(at_true - at_believed), 0.5);  // the turn matters at this point
  TimeBlendConfig cfg;
  cfg.mixed_test = false;
  FusedCloud plain = c, corrected = c;
  blendThermalInTime(plain, PoseBuffer(), {&a, &b}, cfg);
  cfg.camera_correction = rotation(kError);
  blendThermalInTime(corrected, PoseBuffer(), {&a, &b}, cfg);
  EXPECT_NEAR(plain.temperature_c[0], at_believed, 1e-3);
  EXPECT_NEAR(corrected.temperature_c[0], at_true, 1e-3);
}

TEST(ThermalAlignment, TimeBlendAmbiguityRuleClosedForm) {
  // A field linear in u (g degC per px; bilinear sampling is exact on it, and its gradient is g):
  // with ambiguity_sigma_px = s, a point is excluded exactly when its sample lies within s * g of
  // the hot threshold, i.e. when its projection lies within s px of the threshold's iso-line.
  const double g = 2.0, s = 0.3;
  ThermalImage a;
  a.model = CameraModel::thermal();
  a.stamp_us = 1'000'000;
  a.frame_id = 1;
  a.temperature_c.resize(size_t(a.model.width) * a.model.height);
  for (int v = 0; v < a.model.height; ++v)
    for (int u = 0; u < a.model.width; ++u) a.temperature_c[size_t(v) * a.model.width + u] = float(10 + g * u);
  a.T_world_camera = Isometry3d::Identity();
  ThermalImage b = a;
  b.stamp_us = 1'100'000;
  b.frame_id = 2;
  const float threshold = float(10 + g * 160.0);  // the iso-line u = 160
  const std::vector<double> du = {-0.45, -0.25, -0.05, 0.1, 0.28, 0.35, 0.6};
  FusedCloud c;
  c.resize(du.size());
  c.hot_threshold_c = threshold;
  for (size_t i = 0; i < du.size(); ++i) {
    const double u = 160.0 + du[i], z = 2.0;
    const Vector3d p((u - a.model.cx) / a.model.fx * z, (100 - a.model.cy) / a.model.fy * z, z);
    for (int k = 0; k < 3; ++k) c.xyz_world[3 * i + size_t(k)] = float(p[k]);
    c.stamps_us[i] = 1'050'000;
    c.flags[i] = FlagTemperature;
  }
  TimeBlendConfig cfg;
  cfg.mixed_test = false;
  cfg.ambiguity_sigma_px = s;
  const TimeBlendStats st = blendThermalInTime(c, PoseBuffer(), {&a, &b}, cfg);
  size_t excluded = 0;
  for (size_t i = 0; i < du.size(); ++i) {
    const bool expect_excluded = std::fabs(du[i]) < s;
    EXPECT_EQ(bool(c.flags[i] & FlagThermalEdge), expect_excluded) << "du " << du[i];
    EXPECT_EQ(bool(c.flags[i] & FlagTemperature), !expect_excluded) << "du " << du[i];
    if (!expect_excluded) EXPECT_NEAR(c.temperature_c[i], 10 + g * (160.0 + du[i]), 2e-3);
    excluded += expect_excluded;
  }
  EXPECT_EQ(st.ambiguous, excluded);
  EXPECT_EQ(excluded, 4u);
  cfg.ambiguity_sigma_px = -1;
  EXPECT_THROW(cfg.validate(), InvalidInput);
}
