#pragma once
// A voxelised cloud that keeps, per voxel, the mean position of its points, the mean colour of
// the points that have one and the mean temperature of the points whose temperature is valid.
// Voxels merge by weight, so a map rebuilt from per-keyframe voxel clouds after an optimisation
// keeps the same means as inserting every point (up to the move of each keyframe).
#include <Eigen/Geometry>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

namespace rc::mapping {

struct VoxelAccum {
  Eigen::Vector3d sum_xyz = Eigen::Vector3d::Zero();
  uint32_t n = 0;
  Eigen::Vector3d sum_rgb = Eigen::Vector3d::Zero();
  uint32_t n_rgb = 0;
  double sum_temp = 0.0;
  uint32_t n_temp = 0;
};

// The map's temperature per surface element (docs/thermal-coverage.md, "The map's temperature
// across sweeps"). Several sweeps sample one surface; the laser's range noise (1 cm) and the
// registration put their points a voxel apart along the surface normal, so a surface element a
// thermal frame saw in one sweep may also hold a voxel of another sweep, in which the camera
// looked elsewhere, without a temperature. Such a voxel takes the observed temperature when an
// observed voxel of its 3 x 3 x 3 block is the same surface element: within normal_tolerance_m
// of it along the local surface normal and within tangential_tolerance_m across it (half a
// voxel: the same place at the map's resolution, so a temperature moves along the surface past
// a frame's border by at most that). Only voxels whose own points carried a temperature give
// one; nothing cascades.
struct SurfaceTemperatureConfig {
  bool enabled = true;
  double normal_tolerance_m = 0.03;      // 3 sigma of the laser's range noise (1 cm), m, >= 0
  double tangential_tolerance_m = 0.015; // half the map's 3 cm voxel, m, >= 0
  // The local normal: least-variance axis of the means of the block's voxels (the voxel's own
  // included), from at least min_block_voxels of them (else no transfer). At an edge or a corner
  // that axis is one of several; the two tolerances still bound a transfer to voxels whose means
  // lie within 3.4 cm, the next voxel.
  int min_block_voxels = 5;              // [3, 27]
  void validate() const;                 // throws std::invalid_argument naming the field
};

// The voxel's content as output.
struct MapPoints {
  float voxel_m = 0.0f;
  std::vector<Eigen::Vector3f> xyz;
  std::vector<uint8_t> rgb;           // 3 per point (0 where no colour was seen)
  std::vector<float> temperature_c;   // NaN where no valid temperature
  std::vector<uint32_t> count;        // points merged in each voxel
  // 1 where the temperature is a same-surface voxel's (SurfaceTemperatureConfig), 0 where it is
  // the voxel's own points' (or none); empty when the rule was not applied.
  std::vector<uint8_t> temperature_from_surface;
  size_t surfaceTemperatures() const;  // voxels whose temperature came from the rule
  size_t size() const { return xyz.size(); }
};

class VoxelMap {
 public:
  // voxel_m > 0 (throws std::invalid_argument otherwise).
  explicit VoxelMap(double voxel_m);
  double voxelM() const { return voxel_m_; }
  // Adds one point; rgb may be null (no colour); temperature NaN = invalid. Non-finite xyz is
  // skipped.
  void add(const Eigen::Vector3d& p, const uint8_t* rgb, float temperature_c);
  // Adds another map's voxels moved by T (each voxel's mean moves, with its weights).
  void merge(const VoxelMap& other, const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity());
  void clear() { voxels_.clear(); }
  size_t size() const { return voxels_.size(); }
  // Voxels in a deterministic order (sorted by key); with a rule, the voxels without a
  // temperature of their own take a same-surface voxel's (SurfaceTemperatureConfig, validated).
  MapPoints points() const;
  MapPoints points(const SurfaceTemperatureConfig& surface) const;
  const std::unordered_map<uint64_t, VoxelAccum>& voxels() const { return voxels_; }

 private:
  uint64_t key(const Eigen::Vector3d& p) const;
  MapPoints points(const SurfaceTemperatureConfig* surface) const;
  void applySurfaceTemperatures(const SurfaceTemperatureConfig& rule,
                                const std::vector<std::pair<uint64_t, const VoxelAccum*>>& voxels, MapPoints& m) const;
  void addAccum(const Eigen::Vector3d& mean, const VoxelAccum& a);
  double voxel_m_;
  std::unordered_map<uint64_t, VoxelAccum> voxels_;
};

}  // namespace rc::mapping
