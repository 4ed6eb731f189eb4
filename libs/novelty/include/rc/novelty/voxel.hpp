#pragma once
// Voxel pyramid: the multi-scale sampling of a cloud.
//
// Level 0 is a voxel grid of edge h0 over the raw points (centroid, point count and second moments
// per occupied voxel). Level l+1 groups the level-l voxels into voxels of edge 2^(l+1) h0; its
// "mass" is the number of level-0 voxels inside, i.e. the observed surface area in units of h0^2.
// Why a pyramid of voxel grids: (1) it keeps structure -- every occupied region survives at every
// scale, thin objects included, unlike random subsampling; (2) its mass is proportional to surface
// area, not to the sensor's point density (which falls with range), so two maps taken from
// different places weigh the same surface the same; (3) it is linear in the points and
// deterministic; (4) the coarse levels give the EM a cheap start that the finer levels refine.
#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace rc::novelty {

struct NoveltyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using Points = std::vector<Eigen::Vector3f>;

struct VoxelLevel {
  double voxel_m = 0;
  std::vector<Eigen::Vector3d> centroid;  // per occupied voxel
  std::vector<double> mass;               // level-0 voxels inside (level 0: 1 each)
  std::vector<int> count;                 // raw points inside
  // Level 0 only: per voxel the covariance of its raw points (zero when count < 2), and for the
  // voxels of at least 4 points its eigenvalues (ascending) and the eigenvector of the smallest
  // (the local normal; zero vectors below 4 points). Computed once here, used by the detector.
  std::vector<Eigen::Matrix3d> covariance;
  std::vector<Eigen::Vector3d> eigenvalues, normal;
  // Level 0 only: the raw points of voxel v are point_items[point_start[v] .. point_start[v+1]),
  // in ascending order.
  std::vector<int> point_start, point_items;
  // Index of the voxel of the next-finer level's voxel i (level 0: of raw point i).
  std::vector<int> parent_of_child;
  size_t size() const { return centroid.size(); }
};

struct VoxelPyramid {
  std::vector<VoxelLevel> levels;  // 0 = finest
  double totalMass() const { return levels.empty() ? 0.0 : double(levels[0].size()); }
  // Level-0 voxel of raw point i.
  int voxelOfPoint(size_t i) const { return levels[0].parent_of_child[i]; }
  // The level-l voxel that contains level-0 voxel v.
  int ancestor(int v, int level) const;
};

// Builds `levels` levels (>= 1) with edge h0 (> 0) at level 0. Non-finite points (and points
// beyond +-2^20 voxels) are ignored (their parent index is -1). Voxels are numbered in the
// lexicographic order of their integer (x, y, z) cell. Deterministic and independent of the
// thread count (a stable radix sort over fixed chunks); parallel over points. Throws NoveltyError
// on bad arguments.
VoxelPyramid buildPyramid(const Points& points, double h0, int levels);

}  // namespace rc::novelty
