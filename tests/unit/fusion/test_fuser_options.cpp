// Fuser options added for speed and for the board experiment: near-duplicate frame pruning
// (FusionConfig::frame_prune_*) and mixed thermal pixels (ThermalEdgeMode::Mixed).
#include <gtest/gtest.h>

#include "kernels.hpp"
#include "synth.hpp"

using namespace rc::fusion;
using rc::geometry::CameraModel;
using Eigen::Vector3d;

namespace {

Isometry3d still(int64_t) { return Isometry3d::Identity(); }

Vector3d point(const FusedCloud& c, size_t p) {
  return Vector3d(c.xyz_world[3 * p], c.xyz_world[3 * p + 1], c.xyz_world[3 * p + 2]);
}

struct Wall {
  LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  SweepData s;
  PoseBuffer pb{1.0};
  Wall() {
    sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
    s = synth::makeSweep(sc, rig, still, synth::SweepSpec{});
    pb = synth::poseBuffer(still, s.startUs(), s.endUs());
  }
};

// A thermal image of the wall with a linear temperature field (so every view's sample differs
// unless two views coincide).
ThermalImage linearImage(const Isometry3d& T_robot_camera, int64_t stamp, int64_t id) {
  ThermalImage im;
  im.model = CameraModel::thermal();
  im.stamp_us = stamp;
  im.frame_id = id;
  im.T_robot_camera = T_robot_camera;
  im.temperature_c.resize(size_t(im.model.width) * im.model.height);
  for (int v = 0; v < im.model.height; ++v)
    for (int u = 0; u < im.model.width; ++u)
      im.temperature_c[size_t(v) * im.model.width + u] = 20.0f + 0.05f * float(u) + 0.03f * float(v);
  return im;
}

// A thermal image of the wall from one pose, pixel (u, v) = value(u, v).
template <class Value>
ThermalImage patternImage(const Wall& w, Value value) {
  ThermalImage im = linearImage(synth::lookAt(Vector3d(0.2, 0.1, 0.6), Vector3d(3, 0.1, 0.6)), w.s.startUs() + 1000, 5);
  for (int v = 0; v < im.model.height; ++v)
    for (int u = 0; u < im.model.width; ++u) im.temperature_c[size_t(v) * im.model.width + u] = value(u, v);
  return im;
}

// The wall's sweep fused with that one thermal image, with `mode` (and the figures of the run).
FusedCloud fuseWith(const Wall& w, const ThermalImage& im, ThermalEdgeMode mode, FusionStats* stats = nullptr,
                    double mixed_band = 0.25) {
  FusionConfig cfg;
  cfg.thermal_edge_mode = mode;
  cfg.thermal_mixed_band = mixed_band;
  Fuser f(w.rig, cfg, fusion_test::kernels());
  FusedCloud c = f.fuse(w.s, w.pb, std::vector<RgbImage>{}, std::vector<ThermalImage>{im});
  if (stats) *stats = f.lastStats();
  return c;
}

}  // namespace

// Two images from the same pose are one view: with pruning the second is skipped and every
// temperature is the same as without pruning (they are the same image); an image 0.3 m away is
// kept. Without pruning nothing is skipped.
TEST(FramePruning, DuplicatePosesAreSkippedDistinctOnesKept) {
  Wall w;
  const Isometry3d A = synth::lookAt(Vector3d(0.2, 0.1, 0.6), Vector3d(3, 0.1, 0.6));
  const Isometry3d B = synth::lookAt(Vector3d(0.2, -0.2, 0.6), Vector3d(3, -0.2, 0.6));
  const int64_t t = w.s.startUs();
  const std::vector<ThermalImage> th = {linearImage(A, t + 100'000, 1), linearImage(A, t + 200'000, 2),
                                        linearImage(B, t + 300'000, 3)};
  FusionConfig exact;
  Fuser f_exact(w.rig, exact, fusion_test::kernels());
  const FusedCloud ce = f_exact.fuse(w.s, w.pb, std::vector<RgbImage>{}, th);
  EXPECT_EQ(f_exact.lastStats().thermal_images_pruned, 0u);

  FusionConfig pr;
  pr.frame_prune_translation_m = 0.05;
  pr.frame_prune_rotation_rad = 2.0 * M_PI / 180;
  Fuser f_pr(w.rig, pr, fusion_test::kernels());
  const FusedCloud cp = f_pr.fuse(w.s, w.pb, std::vector<RgbImage>{}, th);
  EXPECT_EQ(f_pr.lastStats().thermal_images_pruned, 1u);
  // Pruning is exactly fusing without the duplicate: the same cloud as from frames 1 and 3 alone.
  Fuser f_13(w.rig, exact, fusion_test::kernels());
  const FusedCloud c13 = f_13.fuse(w.s, w.pb, std::vector<RgbImage>{}, std::vector<ThermalImage>{th[0], th[2]});
  ASSERT_EQ(cp.size(), ce.size());
  ASSERT_EQ(cp.size(), c13.size());
  size_t with_t = 0, from_b = 0, same_as_exact = 0;
  for (size_t p = 0; p < cp.size(); ++p) {
    ASSERT_EQ(cp.flags[p], c13.flags[p]) << p;
    ASSERT_EQ(cp.thermal_frame_ids[p], c13.thermal_frame_ids[p]) << p;
    // Frames 1 and 2 see the same points from the same place: the same points get a temperature.
    ASSERT_EQ(cp.flags[p] & FlagTemperature, ce.flags[p] & FlagTemperature) << p;
    if (!(cp.flags[p] & FlagTemperature)) continue;
    ++with_t;
    EXPECT_EQ(cp.temperature_c[p], c13.temperature_c[p]) << p;
    EXPECT_NE(cp.thermal_frame_ids[p], 2) << "the pruned frame was used";
    from_b += cp.thermal_frame_ids[p] == 3;
    // Where the exact run chose frame 1 or 2 (identical images) the pruned one has that sample;
    // elsewhere only the nearest-in-time tie-break moved the choice to another view.
    if (ce.thermal_frame_ids[p] != 3 && cp.thermal_frame_ids[p] == 1) {
      EXPECT_NEAR(cp.temperature_c[p], ce.temperature_c[p], 1e-4) << p;
      ++same_as_exact;
    }
  }
  EXPECT_GT(with_t, 1000u);
  EXPECT_GT(from_b, 0u);  // the distinct view is still used
  EXPECT_GT(same_as_exact, 100u);
}

// Rotation alone separates views: the same camera centre turned by 10 deg is not a duplicate at a
// 2 deg limit, and is one at a 20 deg limit.
TEST(FramePruning, RotationLimit) {
  Wall w;
  const Isometry3d A = synth::lookAt(Vector3d(0.2, 0.0, 0.6), Vector3d(3, 0.0, 0.6));
  Isometry3d B = A;
  B.linear() = A.linear() * Eigen::AngleAxisd(10.0 * M_PI / 180, Vector3d::UnitY()).toRotationMatrix();
  const int64_t t = w.s.startUs();
  const std::vector<ThermalImage> th = {linearImage(A, t + 100'000, 1), linearImage(B, t + 200'000, 2)};
  for (const double lim_deg : {2.0, 20.0}) {
    FusionConfig c;
    c.frame_prune_translation_m = 0.05;
    c.frame_prune_rotation_rad = lim_deg * M_PI / 180;
    Fuser f(w.rig, c, fusion_test::kernels());
    f.fuse(w.s, w.pb, std::vector<RgbImage>{}, th);
    EXPECT_EQ(f.lastStats().thermal_images_pruned, lim_deg < 10 ? 0u : 1u) << lim_deg;
  }
}

TEST(FramePruning, BadLimitsAreRefused) {
  FusionConfig c;
  c.frame_prune_translation_m = -0.1;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.frame_prune_translation_m = std::nan("");
  EXPECT_THROW(c.validate(), InvalidInput);
  c.frame_prune_translation_m = 0.1;
  c.frame_prune_rotation_rad = 0;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.frame_prune_rotation_rad = 4.0;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.frame_prune_rotation_rad = 0.05;
  EXPECT_NO_THROW(c.validate());
  c.thermal_mixed_band = 0.5;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.thermal_mixed_band = -0.01;
  EXPECT_THROW(c.validate(), InvalidInput);
}

// A vertical temperature step on the wall (0 degC left of u_edge, 30 degC right), with the column
// at the edge half way (a pixel straddling it, as footprint integration renders it). Mixed mode:
// every point whose 3 x 3 neighbourhood spans the step and whose bilinear sample lies inside the
// middle of it gets FlagThermalEdge and no temperature; every other point keeps the Blend value.
TEST(MixedThermal, PointsOnTheBlurredEdgeAreExcluded) {
  Wall w;
  const int u_edge = CameraModel::thermal().width / 2;
  const ThermalImage im = patternImage(w, [&](int u, int) { return u < u_edge ? 0.0f : u == u_edge ? 15.0f : 30.0f; });
  const int W = im.model.width, H = im.model.height;
  const double step_c = FusionConfig{}.thermal_edge_step_c;
  FusionStats stats_mixed;
  const FusedCloud cb = fuseWith(w, im, ThermalEdgeMode::Blend);
  const FusedCloud cm = fuseWith(w, im, ThermalEdgeMode::Mixed, &stats_mixed, 0.25);
  ASSERT_EQ(cb.size(), cm.size());
  const Isometry3d T_cw = im.T_robot_camera.inverse();
  size_t excluded = 0, kept = 0, kept_far = 0;
  for (size_t p = 0; p < cb.size(); ++p) {
    if (!(cb.flags[p] & FlagTemperature)) {
      EXPECT_FALSE(cm.flags[p] & FlagTemperature) << p;
      continue;
    }
    const auto px = im.model.project(T_cw * point(cb, p));
    ASSERT_TRUE(px);
    const double t = cb.temperature_c[p];
    // The 3 x 3 pixels around the nearest one span the step if it lies within a pixel of the edge
    // columns u_edge - 1 .. u_edge + 1, away from the image border.
    const int uc = int(std::lround(px->x())), vc = int(std::lround(px->y()));
    const bool spans = uc >= u_edge - 2 && uc <= u_edge + 2 && vc > 0 && vc < H - 1;
    int lo_u = std::max(0, uc - 1), hi_u = std::min(W - 1, uc + 1);
    auto val = [&](int u) { return u < u_edge ? 0.0 : u == u_edge ? 15.0 : 30.0; };
    const double lo = val(lo_u), hi = val(hi_u), span = hi - lo;
    const bool expect_mixed = spans && span > step_c && t > lo + 0.25 * span && t < hi - 0.25 * span;
    // Samples within 1e-3 of a band limit may go either way in float.
    if (spans && (std::fabs(t - (lo + 0.25 * span)) < 1e-3 || std::fabs(t - (hi - 0.25 * span)) < 1e-3)) continue;
    if (expect_mixed) {
      ++excluded;
      EXPECT_FALSE(cm.flags[p] & FlagTemperature) << p << " t " << t;
      EXPECT_TRUE(cm.flags[p] & FlagThermalEdge) << p;
    } else {
      ++kept;
      kept_far += !spans;
      ASSERT_TRUE(cm.flags[p] & FlagTemperature) << p << " t " << t << " u " << px->x();
      EXPECT_EQ(cm.temperature_c[p], cb.temperature_c[p]) << p;
      EXPECT_FALSE(cm.flags[p] & FlagThermalEdge) << p;
    }
  }
  EXPECT_GT(excluded, 20u);
  EXPECT_GT(kept_far, 1000u);
  EXPECT_EQ(stats_mixed.thermal_edge, excluded);
}

// ThermalEdgeMode::Reject on a hard step (0 / 30 C) with a block of dead (NaN) pixels: a view is
// refused exactly where the 2 x 2 sampling neighbourhood of its pixel spans the step or holds a
// NaN (FlagThermalEdge, no temperature, it being the only view); elsewhere the temperature is the
// Blend one. The image is 320 pixels wide, so the fuser's vectorised edge map is the one tested.
TEST(RejectThermal, ViewsWhoseSampleSpansAStepOrANaNAreRefused) {
  Wall w;
  const int u_edge = CameraModel::thermal().width / 2 + 7;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto val = [&](int u, int v) -> float {
    if (u >= 60 && u < 75 && v >= 100 && v < 118) return nan;
    return u < u_edge ? 0.0f : 30.0f;
  };
  const ThermalImage im = patternImage(w, val);
  const int W = im.model.width, H = im.model.height;
  ASSERT_EQ(W % 32, 0);
  const double step_c = FusionConfig{}.thermal_edge_step_c;
  const FusedCloud cb = fuseWith(w, im, ThermalEdgeMode::Blend);
  const FusedCloud cr = fuseWith(w, im, ThermalEdgeMode::Reject);
  ASSERT_EQ(cb.size(), cr.size());
  const Isometry3d T_cw = im.T_robot_camera.inverse();
  size_t refused_step = 0, refused_nan = 0, kept = 0;
  for (size_t p = 0; p < cr.size(); ++p) {
    const auto px = im.model.project(T_cw * point(cr, p));
    if (!px) continue;
    const double u = px->x(), v = px->y();
    // Too close to a pixel boundary to say which neighbourhood the float projection takes.
    if (std::fabs(u - std::round(u)) < 1e-3 || std::fabs(v - std::round(v)) < 1e-3) continue;
    const bool seen = (cr.flags[p] & FlagTemperature) || (cr.flags[p] & FlagThermalEdge);
    if (!seen) continue;  // occluded, glancing or mixed return: not this test's business
    const int u0 = std::clamp(int(std::floor(u)), 0, W - 1), v0 = std::clamp(int(std::floor(v)), 0, H - 1);
    const int u1 = std::min(W - 1, u0 + 1), v1 = std::min(H - 1, v0 + 1);
    const float q[4] = {val(u0, v0), val(u1, v0), val(u0, v1), val(u1, v1)};
    bool has_nan = false;
    float lo = 1e30f, hi = -1e30f;
    for (float x : q) {
      has_nan |= std::isnan(x);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    const bool refuse = has_nan || hi - lo > step_c;
    if (refuse) {
      (has_nan ? refused_nan : refused_step) += 1;
      EXPECT_FALSE(cr.flags[p] & FlagTemperature) << p << " u " << u << " v " << v;
      EXPECT_TRUE(cr.flags[p] & FlagThermalEdge) << p;
    } else {
      ++kept;
      ASSERT_TRUE(cr.flags[p] & FlagTemperature) << p << " u " << u << " v " << v;
      EXPECT_EQ(cr.temperature_c[p], cb.temperature_c[p]) << p;
      // One side of the step only (bilinear weights of equal pixels: within float rounding).
      EXPECT_TRUE(std::fabs(cr.temperature_c[p]) < 1e-4f || std::fabs(cr.temperature_c[p] - 30.0f) < 1e-4f)
          << cr.temperature_c[p];
    }
  }
  EXPECT_GT(refused_step, 20u);
  EXPECT_GT(refused_nan, 20u);
  EXPECT_GT(kept, 1000u);
}
