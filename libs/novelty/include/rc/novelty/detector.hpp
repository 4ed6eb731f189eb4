#pragma once
// Novelty detection between a reference cloud and a current one (the RoboComp paper's method,
// made robust and fast):
//  1. voxel pyramids of both (voxel.hpp);
//  2. residual alignment: a few robust point-to-plane iterations of the current voxels onto the
//     reference voxels (the map's registration leaves ~1-2 cm, ~0.5 deg), reported;
//  3. the reference mixture by EM with K from BIC (gmm.hpp); the current mixture warm-started
//     from it, with new components where the reference explains the current worst;
//  4. exact partial EMD between the two (2-Wasserstein ground distance, a dustbin at cost lambda):
//     per component the mass the other mixture does not explain; components with unexplained
//     mass are "novel" (current: appeared, reference: disappeared);
//  5. their voxels' points, kept where the other mixture's Mahalanobis distance exceeds the knob
//     (with the covariance widened by the noise and the voxel scale measured from the data), are
//     the segmented change; Euclidean clustering into objects;
//  6. a superquadric per object (superquadric.hpp).
// Thresholds come from the data: the noise sigma is the median thickness of the planar level-0
// voxels, the scale is the voxel edge; the only knob is `mahalanobis_k`.
#include <Eigen/Geometry>
#include <rc/novelty/emd.hpp>
#include <rc/novelty/gmm.hpp>
#include <rc/novelty/superquadric.hpp>
#include <rc/novelty/voxel.hpp>
#include <optional>
#include <string>
#include <vector>

namespace rc::novelty {

struct SupportSettings {
  double ring_m = 0.3;        // horizontal reach beyond the object's footprint, m
  double max_gap_m = 0.15;    // the object's lowest points at most this above the plane, m (where it is looked for)
  double sigma_m = 0.01;      // the map's noise (the inlier band is 3 sigma)
  void validate() const;      // throws NoveltyError naming the field
};

struct DetectorConfig {
  double voxel_m = 0.05;          // level-0 voxel edge (sampling scale), m
  int levels = 4;                 // pyramid levels (0.05, 0.1, 0.2, 0.4 m)
  double mahalanobis_k = 4.0;     // THE knob: a point is changed beyond k sigma of the other map
  bool refine_alignment = true;   // the residual point-to-plane alignment (step 2)
  int align_iterations = 12;
  double min_object_m2 = 0.01;    // objects smaller than this surface area are dropped, m^2
  bool fit_superquadrics = true;
  // Superquadrics of objects standing on a plane of their own map are fitted down to it
  // (findSupportPlane, fitObjectShape); false: the free fit only.
  bool fit_on_support = true;
  bool detect_disappeared = true;
  uint64_t seed = 1;
  PyramidFitSettings gmm;
  SupportSettings support;        // sigma_m is set from the measured noise
  // Throws NoveltyError naming the field.
  void validate() const;
};

struct NoveltyObject {
  bool appeared = true;               // false: in the reference only
  std::vector<Eigen::Vector3f> points;  // world frame (reference frame)
  std::vector<int> indices;           // into the current (appeared) or reference cloud
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  SuperquadricParams shape;
  bool has_shape = false;
};

struct DetectionResult {
  std::vector<NoveltyObject> objects;
  // Per input point: 1 when segmented as changed (before the object size filter: 2 = kept).
  std::vector<uint8_t> changed_current, changed_reference;
  Mixture reference_mixture, current_mixture;
  double emd = 0;                       // EMD between the mixtures, m (2-Wasserstein ground)
  double noise_sigma_m = 0;             // measured
  double lambda_m = 0;                  // dustbin cost used
  Eigen::Isometry3d T_reference_current = Eigen::Isometry3d::Identity();  // alignment applied
  std::vector<double> unexplained_current, unexplained_reference;  // per component, mass
  // Wall-clock phase times, s: the whole call, the voxel pyramids, the residual alignment
  // (step 2), the mixtures and the segmentation.
  double seconds = 0;
  double seconds_pyramids = 0;
  double seconds_alignment = 0;
  double seconds_mixtures = 0;
};

// Detects what appeared in `current` and (if enabled) what disappeared from `reference`. The
// clouds are in one frame (already registered up to the residual error step 2 removes). Throws
// NoveltyError on bad input (fewer than 50 finite points, bad config).
DetectionResult detectNovelty(const Points& reference, const Points& current,
                              const DetectorConfig& config = {});

// The plane an object stands on, from its own map around it (the map's z axis is up, as a map
// built from a ground robot's poses is): the map points within `ring_m` of the object's footprint
// and at most `max_gap_m` below its lowest points (its 2 % height quantile), the densest 1 cm height bin of them as
// the start, then least squares over the points within 3 sigma of the plane (three rounds). The
// plane is returned when at least 30 points support it, it is tilted less than 20 deg from
// horizontal and the object's lowest points are at most `max_gap_m` above it under the
// footprint's centre (an object higher than that above a plane is not "on" it). Throws NoveltyError on an empty object.
// `T_map` (optional) moves the map's points into the object's frame.
std::optional<SupportPlane> findSupportPlane(const Points& map, const std::vector<Eigen::Vector3d>& object_points,
                                             const SupportSettings& s = {}, const Eigen::Isometry3f* T_map = nullptr);

// Where each map was scanned from: the sensor origins of its sweeps, in that map's own frame
// (the reference's, and the current's before the residual alignment).
struct Viewpoints {
  Points reference, current;
  double bin_deg = 1.0;     // direction bins of the range images, deg
  // A return must lie this much (or 3 noise sigma) beyond the point: more than the range change
  // along a surface seen at a grazing angle within one bin (r * bin / tan(incidence): 0.125 m at
  // 2.6 m, 1 deg, 20 deg), less than the free space behind an object of interest.
  double margin_m = 0.15;
};

// The same, with the visibility test: a point is reported changed only where the other map saw
// through it, i.e. from one of the other map's viewpoints that map has a return beyond the point
// (in the point's direction, within one bin either side). Space the other map never observed
// (a corner hidden from its stops, a wall seen only from the current path) is unknown, not a
// change. An empty side of `views` leaves that direction's test off. Throws NoveltyError on bad
// input (and on non-finite viewpoints or bin_deg outside (0.05, 10]).
DetectionResult detectNovelty(const Points& reference, const Points& current, const DetectorConfig& config,
                              const Viewpoints& views);

}  // namespace rc::novelty
