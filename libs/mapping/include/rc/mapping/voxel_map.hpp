#pragma once
// A voxelised cloud that keeps, per voxel, the mean position of its points, the mean colour of
// the points that have one and the mean temperature of the points whose temperature is valid.
// Voxels merge by weight, so a map rebuilt from per-keyframe voxel clouds after an optimisation
// keeps the same means as inserting every point (up to the move of each keyframe).
#include <Eigen/Geometry>
#include <cstdint>
#include <unordered_map>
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

// The voxel's content as output.
struct MapPoints {
  float voxel_m = 0.0f;
  std::vector<Eigen::Vector3f> xyz;
  std::vector<uint8_t> rgb;           // 3 per point (0 where no colour was seen)
  std::vector<float> temperature_c;   // NaN where no valid temperature
  std::vector<uint32_t> count;        // points merged in each voxel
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
  // Voxels in a deterministic order (sorted by key).
  MapPoints points() const;
  const std::unordered_map<uint64_t, VoxelAccum>& voxels() const { return voxels_; }

 private:
  uint64_t key(const Eigen::Vector3d& p) const;
  void addAccum(const Eigen::Vector3d& mean, const VoxelAccum& a);
  double voxel_m_;
  std::unordered_map<uint64_t, VoxelAccum> voxels_;
};

}  // namespace rc::mapping
