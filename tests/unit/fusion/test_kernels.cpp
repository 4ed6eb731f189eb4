// The fuser's two kernel sets (FuserKernels::Generic and ::Avx512) on one small sweep: byte for
// byte the same output, and both within the stated tolerance of the reference fusion
// (baseline/fusion_baseline.hpp). The AVX-512 half is skipped (GTEST_SKIP, ctest: "Skipped") on
// a CPU without AVX-512F/DQ.
#include <gtest/gtest.h>

#include <rc/fusion/pipeline.hpp>

#include "fusion_baseline.hpp"
#include "synth.hpp"

#include <cmath>
#include <cstring>
#include <string>

using namespace rc::fusion;
using Eigen::Vector3d;
using rc::geometry::CameraModel;

namespace {

// The robot drives forward at 0.3 m/s and turns at 0.2 rad/s: the pose changes within lines and
// odometry samples fall inside them (several pose segments per line).
Isometry3d moving(int64_t t_us) {
  const double t = double(t_us - 1'000'000) * 1e-6;
  return rc::geometry::fromXyzRpy(0.3 * t, 0.02 * t, 0, 0, 0, 0.2 * t);
}

CameraModel distorted(int w, int h, double hfov_deg, double k1) {
  const double hfov = hfov_deg * M_PI / 180;
  CameraModel m = CameraModel::fromFov(w, h, hfov, 2 * std::atan(std::tan(hfov / 2) * h / w));
  m.k1 = k1;
  m.k2 = 0.01;
  m.p1 = 0.0008;
  m.p2 = -0.0005;
  return m;
}

// A room seen from the moving robot: a wall 2.4 m wide whose temperature steps by 15 degC (thermal
// edges), a floor (glancing views), a warm box in front of the wall (occlusion, depth edges,
// mixed returns) and, beside the wall, a far wall beyond the thermal distance limit; 60 x 241 beams
// (~14,000 points: four chunks of the image passes), 6 thermal images from two cameras (160 px
// wide: rows on 32-bit words, the AVX-512 edge map; 100 px: the generic one) and 4 RGB images.
struct Room {
  LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  SweepData s;
  PoseBuffer pb{1.0};
  std::vector<ThermalImage> th;
  std::vector<RgbImage> rgb;

  Room() {
    const int wall = sc.addBox(Vector3d(3.5, -1.2, 0), Vector3d(3.6, 1.2, 3), 20);
    sc.surfaces[wall].temperature = [](const Vector3d& p) { return p.y() > 0.3 ? 35.0 : 20.0; };
    sc.surfaces[wall].rgb[0] = 200, sc.surfaces[wall].rgb[1] = 180, sc.surfaces[wall].rgb[2] = 160;
    const int floor = sc.addPlane(Vector3d(0, 0, 0), Vector3d::UnitZ(), 18);
    sc.surfaces[floor].rgb[0] = 90, sc.surfaces[floor].rgb[1] = 100, sc.surfaces[floor].rgb[2] = 110;
    const int box = sc.addBox(Vector3d(1.8, -0.5, 0), Vector3d(2.2, -0.1, 0.8), 34);
    sc.surfaces[box].rgb[0] = 220, sc.surfaces[box].rgb[1] = 40, sc.surfaces[box].rgb[2] = 30;
    sc.addPlane(Vector3d(9, 0, 0), -Vector3d::UnitX(), 25);  // beside the wall, 9 m: beyond 8 m
    synth::SweepSpec sp;
    sp.lines = 60;
    s = synth::makeSweep(sc, rig, moving, sp);
    pb = synth::poseBuffer(moving, s.startUs(), s.endUs());
    const int64_t t0 = s.startUs(), span = s.endUs() - t0;
    const CameraModel th_a = distorted(160, 120, 50, -0.08), th_b = distorted(100, 75, 45, -0.05);
    const CameraModel rgb_m = distorted(320, 240, 60, -0.12);
    for (int k = 0; k < 6; ++k) {
      // A panning thermal camera 0.8 m up; views 0.1 rad apart.
      const double pan = -0.3 + 0.1 * k;
      const Isometry3d T_robot_camera =
          synth::lookAt(Vector3d(0.1, 0, 0.8), Vector3d(0.1 + 3 * std::cos(pan), 3 * std::sin(pan), 0.4));
      const int64_t stamp = t0 + span * k / 5 + 3'000;
      ThermalImage im = synth::thermalImage(sc, k < 4 ? th_a : th_b, moving(stamp) * T_robot_camera, stamp, 100 + k);
      im.T_robot_camera = T_robot_camera;
      th.push_back(std::move(im));
    }
    for (int k = 0; k < 4; ++k) {
      const Isometry3d T_robot_camera = synth::lookAt(Vector3d(0.15, 0.05 * k, 0.55), Vector3d(3, -0.2, 0.3));
      const int64_t stamp = t0 + span * k / 3 + 7'000;
      RgbImage im = synth::rgbImage(sc, rgb_m, moving(stamp) * T_robot_camera, stamp, k);
      im.T_robot_camera = T_robot_camera;
      rgb.push_back(std::move(im));
    }
  }

  std::vector<const RgbImage*> rgbPtrs() const {
    std::vector<const RgbImage*> v;
    for (const auto& im : rgb) v.push_back(&im);
    return v;
  }
  std::vector<const ThermalImage*> thermalPtrs() const {
    std::vector<const ThermalImage*> v;
    for (const auto& im : th) v.push_back(&im);
    return v;
  }
};

const Room& room() {
  static const Room r;
  return r;
}

struct Fused {
  FusedCloud cloud;
  std::vector<float> normals;
  FusionStats stats;
};

Fused fuseWith(FuserKernels k, const FusionConfig& cfg) {
  const Room& r = room();
  Fuser f(r.rig, cfg, k);
  EXPECT_EQ(f.kernels(), k);
  Fused out;
  f.fuse(r.s, r.pb, r.rgbPtrs(), r.thermalPtrs(), out.cloud);
  out.normals = f.normals();
  out.stats = f.lastStats();
  return out;
}

template <class T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every output byte: the header, every column (NaN bit patterns included), the normals and the
// counts of the stats (not its CPU seconds).
void expectIdentical(const Fused& a, const Fused& b) {
  const FusedCloud &x = a.cloud, &y = b.cloud;
  EXPECT_EQ(x.sweep_id, y.sweep_id);
  EXPECT_EQ(x.start_us, y.start_us);
  EXPECT_EQ(x.end_us, y.end_us);
  EXPECT_TRUE(x.T_world_robot_start.isApprox(y.T_world_robot_start, 0.0));
  EXPECT_TRUE(x.T_world_robot_end.isApprox(y.T_world_robot_end, 0.0));
  EXPECT_EQ(std::memcmp(&x.hot_threshold_c, &y.hot_threshold_c, sizeof(float)), 0);
  EXPECT_TRUE(sameBytes(x.xyz_world, y.xyz_world));
  EXPECT_TRUE(sameBytes(x.xyz_sensor, y.xyz_sensor));
  EXPECT_TRUE(sameBytes(x.rgb, y.rgb));
  EXPECT_TRUE(sameBytes(x.temperature_c, y.temperature_c));
  EXPECT_TRUE(sameBytes(x.intensity, y.intensity));
  EXPECT_TRUE(sameBytes(x.glancing_rad, y.glancing_rad));
  EXPECT_TRUE(sameBytes(x.stamps_us, y.stamps_us));
  EXPECT_TRUE(sameBytes(x.flags, y.flags));
  EXPECT_TRUE(sameBytes(x.thermal_frame_ids, y.thermal_frame_ids));
  EXPECT_TRUE(sameBytes(x.grid_index, y.grid_index));
  EXPECT_TRUE(sameBytes(a.normals, b.normals));
  const FusionStats &s = a.stats, &t = b.stats;
  for (auto [u, v] : {std::pair{s.points, t.points}, {s.mixed, t.mixed}, {s.rgb_images_used, t.rgb_images_used},
                      {s.thermal_images_used, t.thermal_images_used}, {s.rgb_images_pruned, t.rgb_images_pruned},
                      {s.thermal_images_pruned, t.thermal_images_pruned}, {s.with_rgb, t.with_rgb},
                      {s.with_temperature, t.with_temperature}, {s.occluded, t.occluded}, {s.glancing, t.glancing},
                      {s.too_far, t.too_far}, {s.thermal_edge, t.thermal_edge}, {s.projections, t.projections},
                      {s.projected, t.projected}})
    EXPECT_EQ(u, v);
}

// The rules that reach the edge maps: thermal-edge views rejected, both sides of a depth edge
// mixed, a 2 deg frontal tie.
FusionConfig rejectConfig() {
  FusionConfig c;
  c.thermal_edge_mode = ThermalEdgeMode::Reject;
  c.mixed_edge_rule = MixedEdgeRule::AnyJump;
  c.frontal_tie_rad = 2.0 * M_PI / 180.0;
  return c;
}

// The configurations compared: the defaults (the deployed rules), the reject rules (the edge
// maps), and variants through the other branches of the kernels.
std::vector<std::pair<std::string, FusionConfig>> configs() {
  std::vector<std::pair<std::string, FusionConfig>> v;
  v.emplace_back("defaults", FusionConfig{});
  v.emplace_back("reject", rejectConfig());
  FusionConfig c;
  c.thermal_edge_mode = ThermalEdgeMode::Mixed;
  c.mixed_edge_rule = MixedEdgeRule::Isolated;
  c.mixed_no_return_is_jump = true;
  v.emplace_back("mixed-isolated", c);
  c = FusionConfig{};
  c.thermal_edge_mode = ThermalEdgeMode::Nearest;
  c.motion_compensation = false;
  c.hot_threshold_c = 30.0f;
  v.emplace_back("nearest-no-motion", c);
  c = FusionConfig{};
  c.thermal_edge_mode = ThermalEdgeMode::Blend;
  c.frame_prune_translation_m = 0.2;
  c.frame_prune_rotation_rad = 0.15;
  c.zbuffer_cell_px = 3;
  v.emplace_back("blend-pruned", c);
  return v;
}

}  // namespace

// The sweep reaches every case the comparisons rely on (else they would prove little).
TEST(FuserKernels, TheSweepExercisesEveryKernel) {
  const Fused r = fuseWith(FuserKernels::Generic, rejectConfig());
  const FusionStats& s = r.stats;
  EXPECT_GT(s.points, 3 * 4096u);  // more than three chunks
  EXPECT_GT(s.mixed, 50u);
  EXPECT_GT(s.with_temperature, 2000u);
  EXPECT_GT(s.with_rgb, 2000u);
  EXPECT_GT(s.occluded, 50u);
  EXPECT_GT(s.glancing, 50u);
  EXPECT_GT(s.too_far, 50u);
  EXPECT_GT(s.thermal_edge, 10u);
  EXPECT_EQ(s.rgb_images_used, 4u);
  // Temperatures from both thermal cameras (frames 100-103: 160 px wide, 104-105: 100 px).
  size_t wide = 0, narrow = 0;
  for (const int32_t id : r.cloud.thermal_frame_ids) {
    wide += id >= 100 && id <= 103;
    narrow += id >= 104;
  }
  EXPECT_GT(wide, 1000u);
  EXPECT_GT(narrow, 100u);
}

TEST(FuserKernels, Avx512GivesTheGenericOutputByteForByte) {
  if (!avx512KernelsAvailable()) GTEST_SKIP() << "this CPU has no AVX-512F/DQ: FuserKernels::Avx512 cannot run";
  for (const auto& [name, cfg] : configs()) {
    SCOPED_TRACE(name);
    expectIdentical(fuseWith(FuserKernels::Generic, cfg), fuseWith(FuserKernels::Avx512, cfg));
  }
}

// Auto is Avx512 where the CPU has it, Generic elsewhere; Avx512 is refused where it cannot run.
TEST(FuserKernels, AutoAndRefusal) {
  const Room& r = room();
  EXPECT_EQ(Fuser(r.rig).kernels(), avx512KernelsAvailable() ? FuserKernels::Avx512 : FuserKernels::Generic);
  EXPECT_EQ(Fuser(r.rig, {}, FuserKernels::Generic).kernels(), FuserKernels::Generic);
  if (avx512KernelsAvailable())
    EXPECT_EQ(Fuser(r.rig, {}, FuserKernels::Avx512).kernels(), FuserKernels::Avx512);
  else
    EXPECT_THROW(Fuser(r.rig, {}, FuserKernels::Avx512), InvalidInput);
}

namespace {

// One kernel set against the reference: every image used (no pruning), the defaults and the
// Nearest edge mode (the reference does not implement Mixed).
void expectWithinBaselineTolerance(FuserKernels k) {
  const Room& r = room();
  for (const ThermalEdgeMode mode : {ThermalEdgeMode::Reject, ThermalEdgeMode::Nearest}) {
    FusionConfig cfg;
    cfg.thermal_edge_mode = mode;
    SCOPED_TRACE(mode == ThermalEdgeMode::Reject ? "Reject" : "Nearest");
    const Fused run = fuseWith(k, cfg);
    const FusedCloud ref = baseline::fuse(r.s, r.rig, cfg, r.pb, r.rgbPtrs(), r.thermalPtrs());
    const baseline::Tolerance tol;
    const baseline::Agreement a = baseline::agreement(run.cloud, ref, tol);
    std::string why;
    EXPECT_TRUE(baseline::within(a, tol, &why)) << why;
    // Not vacuous: both give values to thousands of points.
    EXPECT_GT(a.both_temperature, 2000u);
    EXPECT_GT(a.both_rgb, 2000u);
    ::testing::Test::RecordProperty(std::string(mode == ThermalEdgeMode::Reject ? "reject" : "nearest") + "_agreement",
                   "position " + std::to_string(a.max_position_diff_m) + " m, flags " +
                       std::to_string(a.flags_identical) + ", frame " + std::to_string(a.thermal_frame) +
                       ", temperature " + std::to_string(a.temperature_within) + ", rgb " +
                       std::to_string(a.rgb_within));
  }
}

}  // namespace

TEST(FuserKernels, GenericAgreesWithTheBaseline) { expectWithinBaselineTolerance(FuserKernels::Generic); }

TEST(FuserKernels, Avx512AgreesWithTheBaseline) {
  if (!avx512KernelsAvailable()) GTEST_SKIP() << "this CPU has no AVX-512F/DQ: FuserKernels::Avx512 cannot run";
  expectWithinBaselineTolerance(FuserKernels::Avx512);
}

namespace {

// The room's sweep with the simulator's 1 cm range noise and the pipeline's smoothing: the
// normals of `k` (FusionConfig `cfg`) against the reference's (baseline::geometry, in double):
// the fraction of the points with a normal in both within 0.5 deg of each other, and whether
// both have one at the same points.
struct NormalAgreement {
  double within = 0;
  bool same_points = true;
  size_t compared = 0;
};

NormalAgreement normalsAgainstTheBaseline(FuserKernels k, const FusionConfig& fuser_cfg, const FusionConfig& ref_cfg) {
  const Room& r = room();
  synth::SweepSpec sp;
  sp.lines = 60;
  sp.noise_m = 0.01;
  SweepData s = synth::makeSweep(r.sc, r.rig, moving, sp);
  smoothRanges(s, SmoothConfig{});
  const PoseBuffer pb = synth::poseBuffer(moving, s.startUs(), s.endUs());
  Fuser f(r.rig, fuser_cfg, k);
  const FusedCloud c = f.geometry(s, pb);
  const std::vector<float>& nn = f.normals();
  FusedCloud ref_cloud;
  baseline::Geometry g;
  baseline::geometry(s, r.rig, ref_cfg, pb, ref_cloud, g);
  NormalAgreement a;
  if (g.normal.size() != c.size()) {
    a.same_points = false;
    return a;
  }
  size_t ok = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    const bool fh = !std::isnan(nn[3 * p]), rh = !std::isnan(g.normal[p].x());
    if (fh != rh) a.same_points = false;
    if (!fh || !rh) continue;
    ++a.compared;
    const Vector3d n(nn[3 * p], nn[3 * p + 1], nn[3 * p + 2]);
    ok += std::fabs(n.dot(g.normal[p])) >= std::cos(0.5 * M_PI / 180);
  }
  a.within = a.compared ? double(ok) / double(a.compared) : 0;
  return a;
}

}  // namespace

// The normal definition (FusionConfig::normal_half_beams, normal_half_lines, normal_crease_rad;
// docs/fusion.md "Point normals at the 45 deg limit") against the reference's own implementation,
// on a noisy sweep where the baseline matters: float against double moves a normal by far less
// than 0.5 deg except where a crease or jump test flips (measured: every point within; the bound
// leaves 1 % to such flips). The check discriminates: the direct neighbours (1, 1) against the
// reference's wide normals agree on 32 % of the points.
TEST(FuserKernels, NormalsAgreeWithTheBaseline) {
  for (FuserKernels k : {FuserKernels::Generic, FuserKernels::Avx512}) {
    if (k == FuserKernels::Avx512 && !avx512KernelsAvailable()) continue;
    SCOPED_TRACE(k == FuserKernels::Generic ? "generic" : "avx512");
    FusionConfig wide;
    wide.normal_half_beams = 8;
    wide.normal_half_lines = 2;
    const NormalAgreement a = normalsAgainstTheBaseline(k, wide, wide);
    EXPECT_TRUE(a.same_points);
    EXPECT_GT(a.compared, 10000u);
    EXPECT_GE(a.within, 0.99);
    FusionConfig direct;  // the defaults
    ASSERT_EQ(direct.normal_half_beams, 1);
    ASSERT_EQ(direct.normal_half_lines, 1);
    const NormalAgreement d = normalsAgainstTheBaseline(k, direct, wide);
    EXPECT_LT(d.within, 0.5);
    const NormalAgreement dd = normalsAgainstTheBaseline(k, direct, direct);  // the former definition
    EXPECT_GE(dd.within, 0.99);
    ::testing::Test::RecordProperty(k == FuserKernels::Generic ? "generic_within" : "avx512_within",
                                    std::to_string(a.within) + " (direct against wide: " + std::to_string(d.within) +
                                        ", direct against direct: " + std::to_string(dd.within) + ")");
  }
}
