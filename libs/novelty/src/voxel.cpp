#include <rc/novelty/voxel.hpp>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rc::novelty {
namespace {

constexpr uint64_t kInvalid = std::numeric_limits<uint64_t>::max();

// 21 bits per axis, offset so that +-1e6 voxels fit.
uint64_t keyOf(double x, double y, double z, double inv_h) {
  const double fx = std::floor(x * inv_h), fy = std::floor(y * inv_h), fz = std::floor(z * inv_h);
  constexpr double lim = 1 << 20;
  if (!(std::abs(fx) < lim && std::abs(fy) < lim && std::abs(fz) < lim)) return kInvalid;
  const uint64_t ix = uint64_t(int64_t(fx) + (1 << 20)), iy = uint64_t(int64_t(fy) + (1 << 20)),
                 iz = uint64_t(int64_t(fz) + (1 << 20));
  return (ix << 42) | (iy << 21) | iz;
}

// Sorted (key, item) pairs -> voxel id per item, and the run starts.
void groupByKey(std::vector<std::pair<uint64_t, uint32_t>>& keyed, std::vector<int>& voxel_of,
                std::vector<size_t>& starts) {
  tbb::parallel_sort(keyed.begin(), keyed.end());
  starts.clear();
  for (size_t i = 0; i < keyed.size(); ++i) {
    if (keyed[i].first == kInvalid) break;
    if (i == 0 || keyed[i].first != keyed[i - 1].first) starts.push_back(i);
  }
  size_t valid_end = keyed.size();
  while (valid_end > 0 && keyed[valid_end - 1].first == kInvalid) --valid_end;
  starts.push_back(valid_end);
  for (size_t v = 0; v + 1 < starts.size(); ++v)
    for (size_t i = starts[v]; i < starts[v + 1]; ++i) voxel_of[keyed[i].second] = int(v);
}

}  // namespace

int VoxelPyramid::ancestor(int v, int level) const {
  for (int l = 1; l <= level && v >= 0; ++l) v = levels[l].parent_of_child[v];
  return v;
}

VoxelPyramid buildPyramid(const Points& points, double h0, int nlevels) {
  if (!(h0 > 0) || !std::isfinite(h0)) throw NoveltyError("voxel size must be > 0");
  if (nlevels < 1 || nlevels > 12) throw NoveltyError("pyramid levels must be in 1..12");
  if (points.size() >= std::numeric_limits<uint32_t>::max()) throw NoveltyError("too many points");
  VoxelPyramid pyr;
  pyr.levels.resize(nlevels);
  // Level 0 from the raw points.
  {
    VoxelLevel& L = pyr.levels[0];
    L.voxel_m = h0;
    const double inv = 1.0 / h0;
    std::vector<std::pair<uint64_t, uint32_t>> keyed(points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 8192), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const auto& p = points[i];
        const bool ok = std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
        keyed[i] = {ok ? keyOf(p.x(), p.y(), p.z(), inv) : kInvalid, uint32_t(i)};
      }
    });
    L.parent_of_child.assign(points.size(), -1);
    std::vector<size_t> starts;
    groupByKey(keyed, L.parent_of_child, starts);
    const size_t nv = starts.size() - 1;
    L.centroid.resize(nv);
    L.mass.assign(nv, 1.0);
    L.count.resize(nv);
    L.covariance.resize(nv);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1024), [&](const auto& r) {
      for (size_t v = r.begin(); v != r.end(); ++v) {
        Eigen::Vector3d s = Eigen::Vector3d::Zero();
        Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
        const size_t n = starts[v + 1] - starts[v];
        // Moments about the first point, for numerical stability.
        const Eigen::Vector3d o = points[keyed[starts[v]].second].cast<double>();
        for (size_t i = starts[v]; i < starts[v + 1]; ++i) {
          const Eigen::Vector3d d = points[keyed[i].second].cast<double>() - o;
          s += d;
          ss += d * d.transpose();
        }
        const Eigen::Vector3d m = s / double(n);
        L.centroid[v] = o + m;
        L.count[v] = int(n);
        L.covariance[v] = n >= 2 ? Eigen::Matrix3d(ss / double(n) - m * m.transpose())
                                 : Eigen::Matrix3d::Zero();
      }
    });
  }
  for (int l = 1; l < nlevels; ++l) {
    const VoxelLevel& C = pyr.levels[l - 1];
    VoxelLevel& L = pyr.levels[l];
    L.voxel_m = h0 * std::pow(2.0, l);
    const double inv = 1.0 / L.voxel_m;
    std::vector<std::pair<uint64_t, uint32_t>> keyed(C.size());
    for (size_t i = 0; i < C.size(); ++i)
      keyed[i] = {keyOf(C.centroid[i].x(), C.centroid[i].y(), C.centroid[i].z(), inv), uint32_t(i)};
    L.parent_of_child.assign(C.size(), -1);
    std::vector<size_t> starts;
    groupByKey(keyed, L.parent_of_child, starts);
    const size_t nv = starts.size() - 1;
    L.centroid.resize(nv);
    L.mass.resize(nv);
    L.count.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      double m = 0;
      int c = 0;
      for (size_t i = starts[v]; i < starts[v + 1]; ++i) {
        const auto j = keyed[i].second;
        s += C.mass[j] * C.centroid[j];
        m += C.mass[j];
        c += C.count[j];
      }
      L.centroid[v] = s / m;
      L.mass[v] = m;
      L.count[v] = c;
    }
  }
  return pyr;
}

}  // namespace rc::novelty
