#pragma once
// The reference fusion, "the way a user of OpenCV would write it": per-point pose interpolation
// (slerp per beam), points in double through KinematicChain::point, and per image the points
// projected with cv::projectPoints (distortion included), then the same depth-buffer occlusion
// rule, validity rules and best-view selection as rc::fusion::Fuser (docs/fusion-algorithms.md).
// Projection::Culled (what a competent user writes; bench_fusion's `ratio`): per image the points
// are first culled by depth and by the undistorted frustum, and only those in view go through
// cv::projectPoints. Projection::All (tests/unit/fusion/test_kernels.cpp; bench_fusion's
// diag_naive_baseline_ratio): every point of the sweep through cv::projectPoints for every image,
// culled afterwards. Both give the same cloud. Target rc_fusion_baseline.
//
// What it does not do: FlagHot, frame pruning, ThermalEdgeMode::Mixed (taken as Nearest).
#include <rc/fusion/fusion.hpp>

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rc::fusion::baseline {

enum class Projection { All, Culled };

// Returns a cloud with the same columns as Fuser::fuse (no FlagHot): geometry() then images().
FusedCloud fuse(const SweepData& sweep, const LaserRig& rig, const FusionConfig& cfg, const PoseBuffer& poses,
                const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                Projection projection = Projection::All);

// fuse() in its two steps, so that other images can be fused onto the same points without computing
// them again (bench_fusion's thermal fallback: a chunk's points with farther thermal frames).
// What the image step needs of a sweep's points: world points, normals (NaN: none), the angular
// spacing, and each point's stamp, grid index and FlagMixedEdge.
struct Geometry {
  int64_t start_us = 0, end_us = 0;
  std::vector<cv::Point3d> pw;
  std::vector<Eigen::Vector3d> normal;
  double spacing = 0;
  std::vector<int64_t> stamps_us;
  std::vector<int32_t> grid_index;
  std::vector<uint8_t> mixed;
};
// The points of `sweep` into `out` (its point columns and FlagMixedEdge; the image columns rgb,
// temperature_c, glancing_rad, thermal_frame_ids are left empty for images()) and g.
void geometry(const SweepData& sweep, const LaserRig& rig, const FusionConfig& cfg, const PoseBuffer& poses,
              FusedCloud& out, Geometry& g);
// The images onto g's points: out's image columns and flags written for every point. Onto the cloud
// geometry() made with g (onto_geometry_cloud), or onto any other cloud, which then gets g's
// grid_index and stamps_us and keeps its other point columns as they are (the thermal fallback
// reads only the image columns). Only the points with grid_index in [score_lo, score_hi) are
// scored and sampled (the thermal fallback reads only a chunk's own lines); the depth buffers hold
// every point.
void images(const Geometry& g, const FusionConfig& cfg, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
            const std::vector<const ThermalImage*>& thermal, Projection projection, FusedCloud& out,
            bool onto_geometry_cloud, int32_t score_lo = 0, int32_t score_hi = INT32_MAX);

// How a Fuser's cloud (every image used, no pruning) agrees with this reference's.
struct Agreement {
  bool points_equal = false;        // the same points: count, grid_index and stamps identical
  double max_position_diff_m = 0;   // largest coordinate difference, xyz_world and xyz_sensor
  double flags_identical = 0;       // fraction of points with identical flags (FlagHot ignored)
  double temperature_flag = 0;      // fraction of points where both or neither have FlagTemperature
  double rgb_flag = 0;              // the same for FlagRgb
  double thermal_frame = 0;         // of the points with a temperature in both: the same frame
  double temperature_within = 0;    // ... temperatures within Tolerance::temperature_c
  double rgb_within = 0;            // of the points with a colour in both: every channel within Tolerance::rgb
  size_t points = 0, both_temperature = 0, both_rgb = 0;
};

// The stated tolerance. The differences come from float arithmetic in the Fuser against double
// here, and its linear pose segments against a slerp per beam: positions move by up to
// pose_tolerance_m (0.1 mm) plus float rounding; threshold decisions (range jumps, occlusion,
// glancing and distance limits, the frontal tie and the nearest-in-time tie-break, the thermal
// edge step) flip for the few points that lie within rounding of a threshold, and a flipped
// choice of view moves a sample by up to a pixel. On the bench sweep (430,735 points, 180
// images) and on the kernel test's sweep the agreement is well inside these bounds
// (docs/fusion-algorithms.md, "Benchmark").
struct Tolerance {
  double position_m = 1.5e-4;
  double flags = 0.995;             // flags_identical, temperature_flag, rgb_flag at least this
  double thermal_frame = 0.99;
  double temperature_c = 0.05;      // a temperature within this counts in temperature_within
  double temperature_within = 0.99;
  int rgb = 2;                      // levels of 255
  double rgb_within = 0.99;
};

Agreement agreement(const FusedCloud& fuser, const FusedCloud& reference, const Tolerance& tol = {});
// True if `a` is within `tol`; otherwise `why` (if given) names the first figure outside it.
bool within(const Agreement& a, const Tolerance& tol = {}, std::string* why = nullptr);

}  // namespace rc::fusion::baseline
