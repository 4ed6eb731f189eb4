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
// roll_rad: turned about its optical axis (the plate's sides then cross the pixel grid at an angle,
// so each side samples every sub-pixel phase: the bilinear profile of a box-filtered step crosses
// halfway up to 0.08 px off the edge at a fixed phase, zero on average over the phases).
Isometry3d believedCamera(double roll_rad = 0) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.linear() = T.linear() * Eigen::AngleAxisd(roll_rad, Vector3d::UnitZ()).toRotationMatrix();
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

// The same grid with the laser's spot (ThermalAlignmentConfig::outline_from_intensity): each beam
// a cone of half angle `half_angle` (a top-hat spot, sampled by 21 x 21 rays), which reports the
// stronger of its two echoes (the plate's part of the spot, energy f / r_plate^2, against the
// wall's, (1 - f) / r_wall^2) at that echo's range, and that echo's energy as its intensity:
// near the outline the plate's echo carries the fraction f of the spot on the plate.
Scan scanWithSpot(const Plate& p, double half_angle) {
  Scan s;
  const int L = 70, B = 100, K = 21;
  const double az0 = -12.5 * M_PI / 180, el0 = -11.5 * M_PI / 180, daz = 0.25 * M_PI / 180, del = 0.33 * M_PI / 180;
  s.sweep.lines = L;
  s.sweep.beams = B;
  s.sweep.ranges_m.resize(size_t(L) * B);
  s.sweep.intensities.resize(size_t(L) * B);
  s.cloud.resize(size_t(L) * B);
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const double az = az0 + b * daz, el = el0 + l * del;
      const Vector3d d = Eigen::AngleAxisd(7.0 * M_PI / 180, Vector3d::UnitX()) *
                         Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      // Two unit vectors across the beam.
      const Vector3d e1 = d.cross(Vector3d::UnitZ()).normalized(), e2 = d.cross(e1).normalized();
      int on = 0, all = 0;
      for (int i = 0; i < K; ++i)
        for (int j = 0; j < K; ++j) {
          const double a = (2.0 * (i + 0.5) / K - 1), c = (2.0 * (j + 0.5) / K - 1);
          if (a * a + c * c > 1) continue;
          const Vector3d dk = (d + half_angle * (a * e1 + c * e2)).normalized();
          const Vector3d h = (p.x / dk.x()) * dk;
          ++all;
          on += p.inside(h.y(), h.z()) ? 1 : 0;
        }
      const double f = double(on) / all, rp = p.x / d.x(), rw = p.wall_x / d.x();
      const double ep = f / (rp * rp), ew = (1 - f) / (rw * rw);
      const double r = ep >= ew ? rp : rw;
      const size_t g = size_t(l) * B + b;
      s.sweep.ranges_m[g] = float(r);
      s.sweep.intensities[g] = float(1000 * std::max(ep, ew));
      const Vector3d q = r * d;
      for (int k = 0; k < 3; ++k) s.cloud.xyz_world[3 * g + k] = float(q[k]);
      s.cloud.intensity[g] = s.sweep.intensities[g];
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

ThermalAlignmentConfig onIntensity() {  // the outline from the laser's intensities
  ThermalAlignmentConfig c = on();
  c.outline_from_intensity = true;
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

// Each profile's a-priori 1 sigma is the laser grid's step across the edge, uniform (step / sqrt(12)),
// with the image's own 0.1 px: the test grid's beams are 0.25 deg apart (1.50 px at the thermal
// camera's 343 px/rad) and its lines 0.33 deg (1.98 px), rolled 7 deg, so across a vertical side
// (n along u) the beam step is 1.49 px and across a horizontal side (n along v) the line step 1.97 px.
TEST(ThermalAlignment, ProfileSigmaIsTheGridStepAcrossTheEdge) {
  const Plate p;
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb, Tb);
  const Scan s = scan(p, 0.0);
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, on());
  ASSERT_EQ(a.status, "applied");
  const double fx = CameraModel::thermal().fx;
  const double beam_px = fx * 0.25 * M_PI / 180 * std::cos(7 * M_PI / 180);
  const double line_px = fx * 0.33 * M_PI / 180 * std::cos(7 * M_PI / 180);
  int along = 0, across = 0;
  for (const auto& q : a.profile_list) {
    EXPECT_GT(q.rotation_row.norm(), 0.5 * fx);  // n . J: about f px per rad
    if (q.axis == 0 && std::fabs(q.n.x()) > 0.95) {
      // The projection of the step varies over the plate by perspective (a few %).
      EXPECT_NEAR(q.sigma_px, std::sqrt(beam_px * beam_px / 12 + 0.01), 0.05) << q.n.transpose();
      ++along;
    } else if (q.axis == 1 && std::fabs(q.n.y()) > 0.95) {
      EXPECT_NEAR(q.sigma_px, std::sqrt(line_px * line_px / 12 + 0.01), 0.06) << q.n.transpose();
      ++across;
    }
  }
  EXPECT_GT(along, 20);
  EXPECT_GT(across, 20);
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
    if (!expect_excluded) {
      EXPECT_NEAR(c.temperature_c[i], 10 + g * (160.0 + du[i]), 2e-3);
    }
    excluded += expect_excluded;
  }
  EXPECT_EQ(st.ambiguous, excluded);
  EXPECT_EQ(excluded, 4u);
  cfg.ambiguity_sigma_px = -1;
  EXPECT_THROW(cfg.validate(), InvalidInput);
}

// The rule's pan share (ambiguity_pan_sigma_rad): the same field linear in u, no isotropic share.
// With the pan axis along the camera's y axis a pan turn of h moves a sample at u by fx (1 + x^2)
// h px along u (x = (u - cx) / fx, a distortion-free pinhole: the 1 + x^2 decides -0.34 and 0.33), so a pan 1 sigma of s / fx rad
// excludes exactly the samples within s (1 + x^2) px of the iso-line; with the pan axis along the
// camera's x axis a pan turn moves the samples along v, across the field's gradient, and none is
// excluded; with both shares the variances add.
TEST(ThermalAlignment, TimeBlendAmbiguityRulePanShareClosedForm) {
  const double g = 2.0, s = 0.3;
  ThermalImage a;
  a.model = CameraModel::thermal();
  ASSERT_FALSE(a.model.distorted());
  a.stamp_us = 1'000'000;
  a.frame_id = 1;
  a.temperature_c.resize(size_t(a.model.width) * a.model.height);
  for (int v = 0; v < a.model.height; ++v)
    for (int u = 0; u < a.model.width; ++u) a.temperature_c[size_t(v) * a.model.width + u] = float(10 + g * u);
  a.T_world_camera = Isometry3d::Identity();
  ThermalImage b = a;
  b.stamp_us = 1'100'000;
  b.frame_id = 2;
  const double u_iso = 300.0;  // off the centre: x = (300 - 159.5) / 343, 1 + x^2 = 1.168
  const double x = (u_iso - a.model.cx) / a.model.fx, grow = 1 + x * x;
  const std::vector<double> du = {-0.45, -0.36, -0.34, -0.30, -0.05, 0.1, 0.28, 0.33, 0.39, 0.6};
  auto cloud = [&]() {
    FusedCloud c;
    c.resize(du.size());
    c.hot_threshold_c = float(10 + g * u_iso);
    for (size_t i = 0; i < du.size(); ++i) {
      const double u = u_iso + du[i], z = 2.0;
      const Vector3d p((u - a.model.cx) / a.model.fx * z, (100 - a.model.cy) / a.model.fy * z, z);
      for (int k = 0; k < 3; ++k) c.xyz_world[3 * i + size_t(k)] = float(p[k]);
      c.stamps_us[i] = 1'050'000;
      c.flags[i] = FlagTemperature;
    }
    return c;
  };
  TimeBlendConfig cfg;
  cfg.mixed_test = false;
  cfg.ambiguity_pan_sigma_rad = s / a.model.fx;
  cfg.pan_axis_camera = Vector3d::UnitY();
  FusedCloud c = cloud();
  TimeBlendStats st = blendThermalInTime(c, PoseBuffer(), {&a, &b}, cfg);
  size_t excluded = 0;
  for (size_t i = 0; i < du.size(); ++i) {
    const bool expect_excluded = std::fabs(du[i]) < s * grow;  // 0.350 px
    EXPECT_EQ(bool(c.flags[i] & FlagThermalEdge), expect_excluded) << "du " << du[i];
    excluded += expect_excluded;
  }
  EXPECT_EQ(st.ambiguous, excluded);
  EXPECT_EQ(excluded, 6u);
  cfg.pan_axis_camera = Vector3d::UnitX();  // the pan moves the samples along v only
  c = cloud();
  st = blendThermalInTime(c, PoseBuffer(), {&a, &b}, cfg);
  EXPECT_EQ(st.ambiguous, 0u);
  // Both shares: sqrt(0.2^2 + (0.3 * 1.168)^2) = 0.403 px.
  cfg.pan_axis_camera = Vector3d::UnitY();
  cfg.ambiguity_sigma_px = 0.2;
  c = cloud();
  st = blendThermalInTime(c, PoseBuffer(), {&a, &b}, cfg);
  const double both = std::sqrt(0.2 * 0.2 + (s * grow) * (s * grow));
  excluded = 0;
  for (size_t i = 0; i < du.size(); ++i) excluded += std::fabs(du[i]) < both;
  EXPECT_EQ(st.ambiguous, excluded);
  EXPECT_EQ(excluded, 8u);
  cfg.ambiguity_pan_sigma_rad = -1;
  EXPECT_THROW(cfg.validate(), InvalidInput);
  cfg.ambiguity_pan_sigma_rad = 0.001;
  cfg.pan_axis_camera = Vector3d(1, 1, 0);
  EXPECT_THROW(cfg.validate(), InvalidInput);
  StreamFusionConfig sc;
  sc.thermal_ambiguity_pan_counts = -1;
  EXPECT_THROW(sc.validate(), InvalidInput);
  sc = StreamFusionConfig{};
  sc.thermal_pan_resolution_rad = 0;
  EXPECT_THROW(sc.validate(), InvalidInput);
}

TEST(ThermalAlignment, DiscChordOffset) {
  EXPECT_NEAR(discChordOffset(0.5), 0.0, 1e-12);
  EXPECT_NEAR(discChordOffset(0.0), -1.0, 1e-9);
  EXPECT_NEAR(discChordOffset(1.0), 1.0, 1e-9);
  for (double x : {-0.8, -0.3, 0.1, 0.6, 0.95}) {
    const double f = 1 - (std::acos(x) - x * std::sqrt(1 - x * x)) / M_PI;  // the area fraction, closed form
    EXPECT_NEAR(discChordOffset(f), x, 1e-9) << x;
  }
  EXPECT_THROW(discChordOffset(1.2), InvalidInput);
  EXPECT_THROW(discChordOffset(NAN), InvalidInput);
}

// A 0.3 deg cone (half angle 2.62 mrad: a 3.9 mm spot radius on the plate at 1.5 m).
constexpr double kHalfAngle = 0.15 * M_PI / 180;
constexpr double kCameraRoll = 6.0 * M_PI / 180;

TEST(ThermalAlignment, OutlineFromIntensityRecoversTheTurn) {
  const Plate p;
  const Isometry3d Tb = believedCamera(kCameraRoll), Tt = Tb * rotation(kError);
  const ThermalImage im = render(p, Tt, Tb);
  const Scan s = scanWithSpot(p, kHalfAngle);
  const double before = cornerError(p, Tt, Tb);
  ASSERT_GT(before, 0.6);
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, onIntensity());
  ASSERT_EQ(a.status, "applied") << "profiles " << a.profiles << ", sigma " << a.sigma_px;
  EXPECT_EQ(a.outline, "intensity");
  EXPECT_GT(a.profiles, 60);
  const double after = cornerError(p, Tt, Tb * a.correction());
  // Each outline point is placed within its spot (the 441 rays' area fraction: ~0.05 px), not
  // within a grid step: well below the grid mode's 0.2 px.
  EXPECT_LT(after, 0.1) << "before " << before << " px, sigma " << a.sigma_px << ", spot " << a.spot_radius_px
                        << " px, bias " << a.edge_bias_px;
  // The turn about the optical axis (1 mrad) is not fitted (fit_roll off): what a perfect fit of
  // the other two leaves at the corners, plus the fit's own 3 sigma.
  const double roll_only = cornerError(p, Tt, Tb * rotation(Vector3d(kError.x(), kError.y(), 0)));
  EXPECT_LT(after, roll_only + 3 * a.sigma_px + 0.01) << "roll alone " << roll_only;
  // The spot's radius as the camera sees it: fx * tan(half angle) (the camera sits 5 cm from the
  // laser, so its view of the spot differs by a few %); the bias of the image edge ~0.
  const double fx = CameraModel::thermal().fx;
  EXPECT_NEAR(a.spot_radius_px, fx * std::tan(kHalfAngle), 0.2 * fx * std::tan(kHalfAngle));
  EXPECT_NEAR(a.edge_bias_px, 0.0, 0.15);
  EXPECT_TRUE(std::isnan(a.dilation_px[0]));
}

TEST(ThermalAlignment, OutlineFromIntensityNeedsNoOppositeSides) {
  // Only the plate's right and top sides are in the scan: with the outline at half a grid step
  // the shift and the dilation of each axis are one unknown (refused), and so are the shift and
  // the image edge's constant offset b (refused while b is fitted); with b = 0 the spot's
  // intensity places every outline point, so the two sides fix the turn.
  // The turn without roll (unfitted, it would shift these two sides' mean positions).
  Plate p;
  p.y0 = -1.0;
  p.z0 = -1.0;
  const Vector3d turn(kError.x(), kError.y(), 0);
  const Isometry3d Tb = believedCamera(kCameraRoll), Tt = Tb * rotation(turn);
  const ThermalImage im = render(p, Tt, Tb);
  const Scan s = scanWithSpot(p, kHalfAngle);
  const ThermalAlignmentConfig grid = on();
  EXPECT_EQ(alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, grid).status, "unconstrained");
  EXPECT_EQ(alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, onIntensity()).status, "unconstrained");
  ThermalAlignmentConfig no_bias = onIntensity();
  no_bias.fit_edge_bias = false;
  const ThermalAlignment a = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&im}, no_bias);
  ASSERT_EQ(a.status, "applied") << "profiles " << a.profiles << ", sigma " << a.sigma_px;
  EXPECT_NEAR(a.rotation_rad.x(), turn.x(), 0.15e-3);
  EXPECT_NEAR(a.rotation_rad.y(), turn.y(), 0.15e-3);
  // The corner both sides meet, seen through the corrected camera (before: ~0.8 px).
  const CameraModel m = CameraModel::thermal();
  const Vector3d P(p.x, p.y1, p.z1);
  const double err = (*m.project(Tt.inverse() * P) - *m.project((Tb * a.correction()).inverse() * P)).norm();
  EXPECT_LT(err, 0.1) << "sigma " << a.sigma_px;
  EXPECT_LT(err, 3 * a.sigma_px + 0.02) << "sigma " << a.sigma_px;
}

TEST(ThermalAlignment, IntensityConfigIsValidated) {
  ThermalAlignmentConfig bad;
  bad.min_fraction = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = ThermalAlignmentConfig{};
  bad.max_fraction = bad.min_fraction;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = ThermalAlignmentConfig{};
  bad.intensity_sigma_px = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = ThermalAlignmentConfig{};
  bad.max_incidence_rad = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

TEST(ThermalAlignment, BlendFramesCancelsAnErrorLinearInTime) {
  // Two frames 100 ms apart around the beams (all at their midpoint), from one true camera; the
  // believed poses are off by the constant turn plus and minus delta (an odometry speed error:
  // linear in time). The time-weighted profiles see the constant turn; the nearest frame alone
  // (the first of the two, equally near) sees the turn plus delta.
  const Plate p;
  const Vector3d turn(kError.x(), kError.y(), 0), delta(0.8e-3, -0.8e-3, 0);
  const Isometry3d Tt = believedCamera(kCameraRoll);
  ThermalImage a = render(p, Tt, Tt * rotation(turn + delta).inverse());
  ThermalImage b = a;
  b.T_world_camera = Tt * rotation(turn - delta).inverse();
  a.stamp_us = 950'000;
  b.stamp_us = 1'050'000;
  b.frame_id = 8;
  const Scan s = scanWithSpot(p, kHalfAngle);
  ThermalAlignmentConfig cfg = onIntensity();
  cfg.max_frame_gap_s = 0.06;
  const ThermalAlignment blended = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&a, &b}, cfg);
  ASSERT_EQ(blended.status, "applied") << blended.profiles << " profiles, sigma " << blended.sigma_px;
  EXPECT_NEAR(blended.rotation_rad.x(), turn.x(), 0.15e-3);
  EXPECT_NEAR(blended.rotation_rad.y(), turn.y(), 0.15e-3);
  cfg.blend_frames = false;
  const ThermalAlignment nearest = alignThermalToDepthEdges(s.cloud, s.sweep, PoseBuffer(), {&a, &b}, cfg);
  ASSERT_EQ(nearest.status, "applied");
  EXPECT_NEAR(nearest.rotation_rad.x(), (turn + delta).x(), 0.15e-3);
  EXPECT_NEAR(nearest.rotation_rad.y(), (turn + delta).y(), 0.15e-3);
}

namespace {

// Two passes over the plate, half a table turn apart: lines 0..69 the grid of scan() (rolled 7 deg
// about the viewing direction), lines 70..139 the same grid rolled a further 180 deg, so that the
// beams' frames are turned half a turn in the image between the passes, as a rotating table's
// two passes over an object are. Each beam is a spot of sub-rays at the angular offsets `spot`
// (along t = z x beam and z, the scan plane's normal = the grid's elevation direction), and it
// reports the plate (at its centre ray's range on the plate's plane) if any sub-ray hits the
// plate: an asymmetric spot dilates each side of the outline by its own amount, the farthest
// sub-ray's reach along that side's outward normal.
struct TwoPassScan {
  Scan scan;
  BeamFrames frames;
};
TwoPassScan scanTwoPasses(const Plate& p, const std::vector<Eigen::Vector2d>& spot) {
  TwoPassScan out;
  Scan& s = out.scan;
  const int Lp = 70, L = 2 * Lp, B = 100;
  const double az0 = -12.5 * M_PI / 180, el0 = -11.5 * M_PI / 180, daz = 0.25 * M_PI / 180, del = 0.33 * M_PI / 180;
  s.sweep.lines = L;
  s.sweep.beams = B;
  s.sweep.ranges_m.resize(size_t(L) * B);
  s.cloud.resize(size_t(L) * B);
  out.frames.origin_world.assign(3 * size_t(L) * B, 0.0f);
  out.frames.normal_world.assign(3 * size_t(L) * B, 0.0f);
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const double roll = (7.0 + (l >= Lp ? 180.0 : 0.0)) * M_PI / 180;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(roll, Vector3d::UnitX()).toRotationMatrix();
      const double az = az0 + b * daz, el = el0 + (l % Lp) * del;
      const Vector3d d = R * Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Vector3d z = (R * Vector3d(-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el))).normalized();
      const Vector3d t = z.cross(d);
      bool on = false;
      for (const auto& o : spot) {
        const Vector3d dk = (d + o.x() * t + o.y() * z).normalized();
        const Vector3d h = (p.x / dk.x()) * dk;
        on = on || p.inside(h.y(), h.z());
      }
      const double r = on ? p.x / d.x() : p.wall_x / d.x();
      const size_t g = size_t(l) * B + b;
      s.sweep.ranges_m[g] = float(r);
      const Vector3d q = r * d;
      for (int k = 0; k < 3; ++k) {
        s.cloud.xyz_world[3 * g + k] = float(q[k]);
        out.frames.normal_world[3 * g + size_t(k)] = float(z[k]);
      }
      s.cloud.grid_index[g] = int32_t(g);
      s.cloud.stamps_us[g] = 1'000'000;
    }
  return out;
}

// The simulated laser's spot (libs/simulation laser.cpp): 7 sub-rays of an equal-area Vogel
// spiral over a 0.3 deg cone, as offsets (along t, along z) in rad. Along z it reaches +0.93 and
// -0.59 of the cone's radius, so the two sides of an outline crossed by the lines dilate by 3.4 mm
// and 2.2 mm at 1.5 m.
std::vector<Eigen::Vector2d> vogelSpot() {
  std::vector<Eigen::Vector2d> o;
  const double R = 0.5 * 0.3 * M_PI / 180, golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < 7; ++k) {
    const double rho = std::tan(R * std::sqrt((k + 0.5) / 7)), phi = k * golden;
    o.emplace_back(rho * std::cos(phi), rho * std::sin(phi));
  }
  return o;
}

}  // namespace

// The outline's offset in the beam's frame, fitted (known answer): with the simulated laser's
// asymmetric spot the fitted displacement along the scan plane's normal is the spot's odd reach,
// (zmax + zmin) / 2 = 0.44 mrad, and about 0 with a symmetric spot (the spiral and its mirror
// image); the camera's correction stays what the plain fit gives (the two passes, half a turn
// apart, already give each side of the outline both reaches of the spot, so the plain fit is not
// biased by the asymmetry here: the test grid's own 0.1 px error remains in both).
TEST(ThermalAlignment, BeamOffsetRecoversTheSpotsDisplacement) {
  const Plate p;
  const auto spiral = vogelSpot();
  double zmax = -1, zmin = 1;
  for (const auto& o : spiral) zmax = std::max(zmax, o.y()), zmin = std::min(zmin, o.y());
  ASSERT_GT(zmax + zmin, 0.5e-3);  // +2.4 mrad against -1.5 mrad
  auto mirrored = spiral;
  for (const auto& o : spiral) mirrored.push_back(-o);
  ThermalAlignmentConfig plain = on(), beam = on();
  beam.fit_beam_offset = true;
  for (const bool symmetric : {false, true}) {
    const TwoPassScan s = scanTwoPasses(p, symmetric ? mirrored : spiral);
    for (const bool turned : {false, true}) {
      const Isometry3d Tb = believedCamera(), Tt = turned ? Tb * rotation(kError) : Tb;
      const ThermalImage im = render(p, Tt, Tb);
      const ThermalAlignment a0 = alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, plain);
      const ThermalAlignment a1 =
          alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, beam, &s.frames);
      ASSERT_EQ(a0.status, "applied");
      ASSERT_EQ(a1.status, "applied") << a1.profiles << " profiles, sigma " << a1.sigma_px;
      EXPECT_TRUE(std::isnan(a0.beam_offset_rad.x()));
      ASSERT_TRUE(a1.beam_offset_rad.allFinite());
      const double e0 = cornerError(p, Tt, Tb * a0.correction()), e1 = cornerError(p, Tt, Tb * a1.correction());
      EXPECT_LT(e1, 0.2) << "symmetric " << symmetric << ", turned " << turned;
      EXPECT_LT(std::fabs(e1 - e0), 0.03) << "symmetric " << symmetric << ", turned " << turned;
      // Along z the spot's odd reach (0.1 mrad ~ 0.15 mm at 1.5 m); along t the spiral is nearly
      // even (+0.75 / -0.79 of the radius).
      const double want = symmetric ? 0.0 : 0.5 * (zmax + zmin);
      EXPECT_NEAR(a1.beam_offset_rad.y(), want, 0.1e-3) << "symmetric " << symmetric << ", turned " << turned;
      EXPECT_NEAR(a1.beam_offset_rad.x(), 0.0, 0.2e-3) << "symmetric " << symmetric << ", turned " << turned;
    }
  }
  // Without the beams' frames the fit is the plain one.
  const TwoPassScan s = scanTwoPasses(p, spiral);
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb, Tb);
  const ThermalAlignment a = alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, beam);
  EXPECT_TRUE(std::isnan(a.beam_offset_rad.x()));
}

// One pass only: the beams' frames do not turn in the image, so the spot's displacement and the
// camera's turn are one unknown, and the fit is refused.
TEST(ThermalAlignment, BeamOffsetNeedsTheBeamsFramesToTurn) {
  const Plate p;
  TwoPassScan s = scanTwoPasses(p, vogelSpot());
  // Keep the first pass: the second pass's beams all report the wall (no plate, no edges).
  const size_t half = s.scan.sweep.ranges_m.size() / 2;
  for (size_t g = half; g < s.scan.sweep.ranges_m.size(); ++g) {
    const Vector3d q(s.scan.cloud.xyz_world[3 * g], s.scan.cloud.xyz_world[3 * g + 1], s.scan.cloud.xyz_world[3 * g + 2]);
    const double r = p.wall_x / q.normalized().x();
    s.scan.sweep.ranges_m[g] = float(r);
    const Vector3d w = r * q.normalized();
    for (int k = 0; k < 3; ++k) s.scan.cloud.xyz_world[3 * g + size_t(k)] = float(w[k]);
  }
  ThermalAlignmentConfig beam = on();
  beam.fit_beam_offset = true;
  const Isometry3d Tb = believedCamera();
  const ThermalImage im = render(p, Tb * rotation(kError), Tb);
  EXPECT_EQ(alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, on()).status, "applied");
  const ThermalAlignment a = alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, beam, &s.frames);
  EXPECT_EQ(a.status, "unconstrained") << a.profiles << " profiles, sigma " << a.sigma_px;
  BeamFrames bad = s.frames;
  bad.normal_world.pop_back();
  EXPECT_THROW(alignThermalToDepthEdges(s.scan.cloud, s.scan.sweep, PoseBuffer(), {&im}, beam, &bad), InvalidInput);
}

// beamFrames: the rotating chain's laser frame in closed form, p = Rz(q) Ry(beta) [r cos b, r sin b, L]:
// origin Rz(q) Ry(beta) (0, 0, L), scan plane normal (sin beta cos q, sin beta sin q, cos beta),
// moved by the robot's pose; a beam without a pose is NaN.
TEST(ThermalAlignment, BeamFramesOfARotatingTable) {
  const double beta = 60 * M_PI / 180, Lm = 0.1;
  LaserRig rig;
  rig.chain = rc::geometry::KinematicChain::rotating(beta, Lm);
  SweepData s;
  s.lines = 2;
  s.beams = 3;
  s.beam_time_s = 0.001;
  s.line_stamps_us = {1000, 2000};
  s.ranges_m.assign(6, 1.0f);
  s.joint_rad = {0.0f, 0.5f, 1.0f, 2.0f, 3.0f, 4.0f};
  Isometry3d T = Isometry3d::Identity();
  T.translation() = Vector3d(1, 2, 3);
  PoseBuffer poses;
  poses.add(0, T);
  poses.add(3000, T);  // covers line 0 and the first two beams of line 1 (2000, 3000 us), not 4000
  const BeamFrames f = beamFrames(s, poses, rig);
  ASSERT_EQ(f.origin_world.size(), 18u);
  for (int g = 0; g < 6; ++g) {
    const double q = s.joint_rad[size_t(g)];
    const int64_t t = s.line_stamps_us[size_t(g / 3)] + (g % 3) * 1000;
    if (t > 3000) {
      EXPECT_TRUE(std::isnan(f.origin_world[3 * size_t(g)])) << g;
      continue;
    }
    const Vector3d o = Vector3d(1, 2, 3) + Lm * Vector3d(std::sin(beta) * std::cos(q), std::sin(beta) * std::sin(q), std::cos(beta));
    const Vector3d z(std::sin(beta) * std::cos(q), std::sin(beta) * std::sin(q), std::cos(beta));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(f.origin_world[3 * size_t(g) + size_t(k)], o[k], 1e-6) << g;
      EXPECT_NEAR(f.normal_world[3 * size_t(g) + size_t(k)], z[k], 1e-6) << g;
    }
  }
  SweepData bad = s;
  bad.joint_rad.pop_back();
  EXPECT_THROW(beamFrames(bad, poses, rig), InvalidInput);
}
