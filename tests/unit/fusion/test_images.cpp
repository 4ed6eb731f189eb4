#include <gtest/gtest.h>

#include "kernels.hpp"
#include "synth.hpp"

using namespace rc::fusion;
using rc::geometry::CameraModel;
using rc::geometry::fromXyzRpy;
using Eigen::Vector3d;

namespace {

Isometry3d still(int64_t) { return Isometry3d::Identity(); }

CameraModel distortedThermal() {
  CameraModel m = CameraModel::thermal();
  m.k1 = -0.20;
  m.k2 = 0.05;
  m.p1 = 0.001;
  m.p2 = -0.002;
  m.k3 = 0.0;
  m.cx = 161.3;
  m.cy = 118.2;
  return m;
}

Vector3d point(const FusedCloud& c, size_t p) {
  return Vector3d(c.xyz_world[3 * p], c.xyz_world[3 * p + 1], c.xyz_world[3 * p + 2]);
}

}  // namespace

// A wall at a known distance, a thermal image whose value is linear in the pixel coordinates:
// bilinear sampling returns exactly that linear function at the projected pixel (cv::
// projectPoints' model, evaluated here in double by CameraModel::project).
TEST(Images, PlaneProjectsIntoKnownPixels) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  synth::SweepSpec sp;
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  ThermalImage im;
  im.model = distortedThermal();
  im.stamp_us = s.startUs() + 100'000;
  im.frame_id = 42;
  im.T_robot_camera = synth::lookAt(Vector3d(0.2, 0.1, 0.6), Vector3d(3, 0.1, 0.6));
  im.temperature_c.resize(size_t(im.model.width) * im.model.height);
  for (int v = 0; v < im.model.height; ++v)
    for (int u = 0; u < im.model.width; ++u) im.temperature_c[size_t(v) * im.model.width + u] = 20.0f + 0.01f * u + 0.02f * v;
  Fuser fuser(rig, {}, fusion_test::kernels());
  const FusedCloud c = fuser.fuse(s, pb, std::vector<RgbImage>{}, std::vector<ThermalImage>{im});
  const Isometry3d T_cw = im.T_robot_camera.inverse();
  size_t checked = 0, inside = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    const auto px = im.model.project(T_cw * point(c, p));
    ASSERT_TRUE(px);
    const bool in = px->x() > 0.5 && px->x() < im.model.width - 1.5 && px->y() > 0.5 && px->y() < im.model.height - 1.5;
    if (!in) {
      EXPECT_FALSE(c.flags[p] & FlagTemperature && !im.model.inImage(*px)) << p;
      continue;
    }
    ++inside;
    if (c.flags[p] & FlagMixedEdge) continue;
    ASSERT_TRUE(c.flags[p] & FlagTemperature) << p << " at " << px->transpose();
    EXPECT_NEAR(c.temperature_c[p], 20.0 + 0.01 * px->x() + 0.02 * px->y(), 2e-3) << px->transpose();
    EXPECT_EQ(c.thermal_frame_ids[p], 42);
    const Vector3d ray = point(c, p) - im.T_robot_camera.translation();
    EXPECT_NEAR(c.glancing_rad[p], std::acos(std::fabs(ray.normalized().x())), 0.005);
    ++checked;
  }
  EXPECT_GT(checked, 3000u);
  EXPECT_EQ(checked, inside);
  EXPECT_EQ(fuser.lastStats().thermal_images_used, 1u);
  // No RGB image: nothing coloured.
  for (size_t p = 0; p < c.size(); ++p) EXPECT_FALSE(c.flags[p] & FlagRgb);
}

// A box in front of a wall, seen by a camera to the side of the laser: wall points the camera
// cannot see (its ray to them passes through the box) are not painted, visible ones are.
TEST(Images, OcclusionByTheSweepsOwnDepthBuffer) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  const int wall = sc.addPlane(Vector3d(4, 0, 0), -Vector3d::UnitX(), 20);
  const int box = sc.addBox(Vector3d(2.0, -0.3, 0.25), Vector3d(2.4, 0.3, 0.75), 35);
  synth::SweepSpec sp;
  sp.lines = 60;
  sp.q0 = -0.35;
  sp.q1 = 0.35;
  std::vector<Vector3d> truth;
  std::vector<int> surf;
  const SweepData s = synth::makeSweep(sc, rig, still, sp, &truth, &surf);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  const CameraModel m = CameraModel::thermal();
  const Isometry3d T_wc = synth::lookAt(Vector3d(0.0, 0.7, 0.5), Vector3d(4, 0.0, 0.5));
  ThermalImage im = synth::thermalImage(sc, m, T_wc, s.startUs(), 1);
  im.T_robot_camera = T_wc;
  // Samples straddling the box's 20/35 degC outline are rejected, so every temperature is exact.
  FusionConfig cfg;
  cfg.thermal_edge_mode = ThermalEdgeMode::Reject;
  Fuser fuser(rig, cfg, fusion_test::kernels());
  const FusedCloud c = fuser.fuse(s, pb, {}, std::vector<const ThermalImage*>{&im});
  // Seen from the camera, is the point (displaced by +-d across the line of sight) behind the box?
  auto hidden = [&](const Vector3d& q, double d) {
    int hid = 0;
    for (int k = 0; k < 5; ++k) {
      const Vector3d off = Vector3d(0, (k == 1) - (k == 2), (k == 3) - (k == 4)) * d;
      const Vector3d tgt = q + off;
      const Vector3d dir = (tgt - T_wc.translation()).normalized();
      const synth::Hit h = sc.cast(T_wc.translation(), dir);
      hid += h.surface == box ? 1 : 0;
    }
    return hid;
  };
  size_t deep = 0, clear = 0, clear_painted = 0, box_points = 0, box_painted = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    const int k = c.grid_index[p];
    const Vector3d q = truth[k];
    const auto px = m.project(T_wc.inverse() * q);
    if (!px || !m.inImage(*px) || (c.flags[p] & FlagMixedEdge)) continue;
    if (surf[k] == wall) {
      const int h = hidden(q, 0.05);
      if (h == 5) {
        ++deep;
        EXPECT_FALSE(c.flags[p] & FlagTemperature) << q.transpose() << " painted " << c.temperature_c[p];
        EXPECT_TRUE(c.flags[p] & FlagOccluded) << q.transpose();
      } else if (h == 0) {
        ++clear;
        if (c.flags[p] & FlagTemperature) {
          ++clear_painted;
          EXPECT_NEAR(c.temperature_c[p], 20.0, 1e-3) << q.transpose();
        }
      }
    } else if (surf[k] == box) {
      ++box_points;
      if (c.flags[p] & FlagTemperature) {
        ++box_painted;
        EXPECT_NEAR(c.temperature_c[p], 35.0, 1e-3);
      }
    }
  }
  EXPECT_GT(deep, 300u);
  EXPECT_GT(clear, 3000u);
  EXPECT_GT(double(clear_painted), 0.97 * double(clear));
  EXPECT_GT(box_points, 500u);
  EXPECT_GT(double(box_painted), 0.8 * double(box_points));
}

// The glancing rule: temperature only where the camera ray is within 45 deg of the normal;
// the distance rule: only within thermal_max_distance_m.
TEST(Images, GlancingAndDistanceRules) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  // A wall turned 45 deg about z, 3 m ahead: across the 50 deg image the angle spans ~20..70 deg.
  const Vector3d n = Vector3d(-1, -1, 0).normalized();
  sc.addPlane(Vector3d(3, 0, 0), n, 20);
  synth::SweepSpec sp;
  sp.beams = 361;
  sp.angle_min_rad = -135.0 * M_PI / 180;
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  const CameraModel m = CameraModel::thermal();
  const Isometry3d T_wc = synth::lookAt(Vector3d(0, 0, 0.5), Vector3d(3, 0, 0.5));
  ThermalImage im = synth::thermalImage(sc, m, T_wc, s.startUs(), 5);
  im.T_robot_camera = T_wc;
  FusionConfig cfg;
  cfg.thermal_max_distance_m = 2.5;  // on this wall, d = 2.12 m / cos(g)
  Fuser fuser(rig, cfg, fusion_test::kernels());
  const FusedCloud c = fuser.fuse(s, pb, {}, std::vector<const ThermalImage*>{&im});
  size_t valid = 0, glancing = 0, far = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    const Vector3d q = point(c, p);
    const auto px = m.project(T_wc.inverse() * q);
    if (!px || !m.inImage(*px) || (c.flags[p] & FlagMixedEdge)) continue;
    const Vector3d ray = q - T_wc.translation();
    const double g = std::acos(std::fabs(ray.normalized().dot(n)));
    const double d = ray.norm();
    if (px->x() < 1 || px->x() > m.width - 2 || px->y() < 1 || px->y() > m.height - 2) continue;
    if (g < 44.5 * M_PI / 180 && d < 2.49) {
      EXPECT_TRUE(c.flags[p] & FlagTemperature) << g << " " << d;
      EXPECT_NEAR(c.glancing_rad[p], g, 0.01);
      ++valid;
    } else if (g > 45.5 * M_PI / 180) {
      EXPECT_FALSE(c.flags[p] & FlagTemperature);
      EXPECT_TRUE(c.flags[p] & FlagGlancing);
      EXPECT_NEAR(c.glancing_rad[p], g, 0.01);
      ++glancing;
    } else if (d > 2.51 && g < 44.5 * M_PI / 180) {
      EXPECT_FALSE(c.flags[p] & FlagTemperature);
      EXPECT_TRUE(c.flags[p] & FlagTooFar);
      EXPECT_FALSE(c.flags[p] & FlagGlancing);
      ++far;
    }
  }
  EXPECT_GT(valid, 500u);
  EXPECT_GT(glancing, 500u);
  EXPECT_GT(far, 100u);
}

// Two views of a wall: the more frontal one wins; with equally frontal views the nearest in time.
TEST(Images, BestImageSelection) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  synth::SweepSpec sp;
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  const CameraModel m = CameraModel::thermal();
  auto uniform = [&](float t, int64_t id, int64_t stamp, const Isometry3d& T) {
    ThermalImage im;
    im.model = m;
    im.temperature_c.assign(size_t(m.width) * m.height, t);
    im.frame_id = id;
    im.stamp_us = stamp;
    im.T_robot_camera = T;
    return im;
  };
  const Isometry3d front = synth::lookAt(Vector3d(0, 0, 0.5), Vector3d(3, 0, 0.5));
  const Isometry3d oblique = synth::lookAt(Vector3d(0.5, -1.8, 0.5), Vector3d(3, 0, 0.5));
  const ThermalImage a = uniform(25, 1, s.startUs(), oblique);
  const ThermalImage b = uniform(30, 2, s.endUs(), front);  // farther in time from most beams
  // Views within 2 deg are equally frontal (the deployed 45 deg would let time decide here).
  FusionConfig cfg;
  cfg.frontal_tie_rad = 2.0 * M_PI / 180.0;
  Fuser fuser(rig, cfg, fusion_test::kernels());
  FusedCloud c = fuser.fuse(s, pb, {}, std::vector<const ThermalImage*>{&a, &b});
  size_t both = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    if (!(c.flags[p] & FlagTemperature)) continue;
    const Vector3d q = point(c, p);
    const auto pa = m.project(oblique.inverse() * q), pf = m.project(front.inverse() * q);
    const bool ina = pa && m.inImage(*pa), inf = pf && m.inImage(*pf);
    const double ga = std::acos(std::fabs((q - oblique.translation()).normalized().x()));
    const double gf = std::acos(std::fabs((q - front.translation()).normalized().x()));
    if (ina && inf && std::fabs(ga - gf) > 3 * M_PI / 180 && ga < M_PI / 4) {
      ++both;
      EXPECT_EQ(c.thermal_frame_ids[p], gf < ga ? 2 : 1);
      EXPECT_NEAR(c.temperature_c[p], gf < ga ? 30.0f : 25.0f, 1e-4);
    }
  }
  EXPECT_GT(both, 1000u);
  // Same pose, different stamps: the nearest in time to each beam.
  const int64_t t1 = s.startUs() + 200'000, t2 = s.startUs() + 800'000;
  const ThermalImage e = uniform(26, 7, t1, front), f = uniform(27, 8, t2, front);
  c = fuser.fuse(s, pb, {}, std::vector<const ThermalImage*>{&f, &e});
  size_t n = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    if (!(c.flags[p] & FlagTemperature)) continue;
    const int64_t st = c.stamps_us[p];
    if (std::llabs(std::llabs(st - t1) - std::llabs(st - t2)) < 1000) continue;
    EXPECT_EQ(c.thermal_frame_ids[p], std::llabs(st - t1) < std::llabs(st - t2) ? 7 : 8);
    ++n;
  }
  EXPECT_GT(n, 3000u);
}

// The robot moves sideways along a wall with a temperature pattern; two images exposed at
// different places. Points measured at one place and projected into images taken at another
// carry the pattern's value at their true position; with odometry ignored they do not.
TEST(Images, MotionCompensatedCameraPoses) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  const int w = sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[w].temperature = [](const Vector3d& p) { return 20.0 + 2.0 * p.y() + 3.0 * p.z(); };
  auto robot = [](int64_t t_us) {
    const double t = double(t_us - 1'000'000) * 1e-6;
    return fromXyzRpy(0.1 * t, 0.6 * t, 0, 0, 0, 0.05 * t);
  };
  synth::SweepSpec sp;
  sp.lines = 80;
  std::vector<Vector3d> truth;
  const SweepData s = synth::makeSweep(sc, rig, robot, sp, &truth);
  const PoseBuffer pb = synth::poseBuffer(robot, s.startUs(), s.endUs());
  const Isometry3d T_rc = synth::lookAt(Vector3d(0.1, 0.05, 0.6), Vector3d(3, 0.05, 0.6));
  std::vector<ThermalImage> ims;
  for (int k = 0; k < 3; ++k) {
    const int64_t t = s.startUs() + k * 900'000;
    ThermalImage im = synth::thermalImage(sc, CameraModel::thermal(), robot(t) * T_rc, t, 10 + k);
    im.T_robot_camera = T_rc;
    ims.push_back(std::move(im));
  }
  Fuser fuser(rig, {}, fusion_test::kernels());
  const FusedCloud c = fuser.fuse(s, pb, {}, ims);
  size_t n = 0;
  double worst = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    if (!(c.flags[p] & FlagTemperature)) continue;
    const Vector3d& q = truth[c.grid_index[p]];
    worst = std::max(worst, std::fabs(c.temperature_c[p] - (20.0 + 2.0 * q.y() + 3.0 * q.z())));
    ++n;
  }
  EXPECT_GT(n, 5000u);
  // Bilinear sampling of a pattern changing by ~0.02 degC per pixel (clamped at the border).
  EXPECT_LT(worst, 0.02);
  FusionConfig cfg;
  cfg.motion_compensation = false;
  fuser.setConfig(cfg);
  const FusedCloud u = fuser.fuse(s, pb, {}, ims);
  double worst_u = 0;
  for (size_t p = 0; p < u.size(); ++p) {
    if (!(u.flags[p] & FlagTemperature)) continue;
    const Vector3d& q = truth[u.grid_index[p]];
    worst_u = std::max(worst_u, std::fabs(u.temperature_c[p] - (20.0 + 2.0 * q.y() + 3.0 * q.z())));
  }
  EXPECT_GT(worst_u, 0.5);
}

TEST(Images, RgbColourAndCameraPoseOverride) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  const int w = sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[w].rgb[0] = 200;
  sc.surfaces[w].rgb[1] = 100;
  sc.surfaces[w].rgb[2] = 50;
  synth::SweepSpec sp;
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  const CameraModel m = CameraModel::webcam();
  const Isometry3d T_wc = synth::lookAt(Vector3d(0.1, 0, 0.5), Vector3d(3, 0, 0.5));
  RgbImage im = synth::rgbImage(sc, m, T_wc, s.startUs(), 3);
  im.T_robot_camera = Isometry3d::Identity();  // wrong on purpose:
  im.T_world_camera = T_wc;                    // the override wins
  Fuser fuser(rig, {}, fusion_test::kernels());
  const FusedCloud c = fuser.fuse(s, pb, std::vector<RgbImage>{im}, {});
  size_t n = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    if (!(c.flags[p] & FlagRgb)) {
      EXPECT_EQ(c.rgb[3 * p], 0);
      continue;
    }
    EXPECT_EQ(c.rgb[3 * p], 200);
    EXPECT_EQ(c.rgb[3 * p + 1], 100);
    EXPECT_EQ(c.rgb[3 * p + 2], 50);
    EXPECT_EQ(c.thermal_frame_ids[p], -1);
    EXPECT_TRUE(std::isnan(c.temperature_c[p]));
    ++n;
  }
  EXPECT_GT(n, 5000u);
}

TEST(Images, BadImagesAreTypedErrors) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  synth::SweepSpec sp;
  sp.lines = 3;
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  Fuser fuser(rig, {}, fusion_test::kernels());
  ThermalImage t;
  t.model = CameraModel::thermal();
  t.temperature_c.assign(10, 20.0f);
  EXPECT_THROW(fuser.fuse(s, pb, {}, std::vector<ThermalImage>{t}), InvalidInput);
  RgbImage r;
  r.model = CameraModel::webcam();
  r.bgr.assign(size_t(640) * 480 * 3 - 1, 0);
  EXPECT_THROW(fuser.fuse(s, pb, std::vector<RgbImage>{r}, {}), InvalidInput);
  r.bgr.push_back(0);
  r.model.fx = -1;
  EXPECT_THROW(fuser.fuse(s, pb, std::vector<RgbImage>{r}, {}), InvalidInput);
  r.model = CameraModel::webcam();
  r.T_robot_camera.translation().x() = NAN;
  EXPECT_THROW(fuser.fuse(s, pb, std::vector<RgbImage>{r}, {}), InvalidInput);
  EXPECT_THROW(fuser.fuse(s, pb, std::vector<const RgbImage*>{nullptr}, {}), InvalidInput);
  // An image far outside the sweep's time is skipped, not an error.
  ThermalImage late;
  late.model = CameraModel::thermal();
  late.temperature_c.assign(size_t(320) * 240, 20.0f);
  late.stamp_us = s.endUs() + 10'000'000;
  const FusedCloud c = fuser.fuse(s, pb, {}, std::vector<ThermalImage>{late});
  EXPECT_EQ(fuser.lastStats().thermal_images_used, 0u);
  for (uint8_t f : c.flags) EXPECT_FALSE(f & FlagTemperature);
}
