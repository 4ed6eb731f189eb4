#include <rc/mapping/voxel_map.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rc::mapping {

VoxelMap::VoxelMap(double voxel_m) : voxel_m_(voxel_m) {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) throw std::invalid_argument("voxel size must be > 0 m");
}

uint64_t VoxelMap::key(const Eigen::Vector3d& p) const {
  // 21 bits per axis around the origin: +-1e6 voxels (10 km at 1 cm).
  auto cell = [&](double v) {
    const int64_t i = int64_t(std::floor(v / voxel_m_)) + (int64_t(1) << 20);
    return uint64_t(std::clamp<int64_t>(i, 0, (int64_t(1) << 21) - 1));
  };
  return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
}

void VoxelMap::add(const Eigen::Vector3d& p, const uint8_t* rgb, float t) {
  if (!p.allFinite()) return;
  VoxelAccum& a = voxels_[key(p)];
  a.sum_xyz += p;
  ++a.n;
  if (rgb) {
    a.sum_rgb += Eigen::Vector3d(rgb[0], rgb[1], rgb[2]);
    ++a.n_rgb;
  }
  if (std::isfinite(t)) {
    a.sum_temp += t;
    ++a.n_temp;
  }
}

void VoxelMap::addAccum(const Eigen::Vector3d& mean, const VoxelAccum& src) {
  VoxelAccum& a = voxels_[key(mean)];
  a.sum_xyz += mean * double(src.n);
  a.n += src.n;
  a.sum_rgb += src.sum_rgb;
  a.n_rgb += src.n_rgb;
  a.sum_temp += src.sum_temp;
  a.n_temp += src.n_temp;
}

void VoxelMap::merge(const VoxelMap& other, const Eigen::Isometry3d& T) {
  for (const auto& [k, a] : other.voxels_) {
    if (a.n == 0) continue;
    addAccum(T * (a.sum_xyz / double(a.n)), a);
  }
}

MapPoints VoxelMap::points() const {
  std::vector<uint64_t> keys;
  keys.reserve(voxels_.size());
  for (const auto& kv : voxels_) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  MapPoints m;
  m.voxel_m = float(voxel_m_);
  m.xyz.reserve(keys.size());
  m.rgb.reserve(3 * keys.size());
  m.temperature_c.reserve(keys.size());
  m.count.reserve(keys.size());
  for (uint64_t k : keys) {
    const VoxelAccum& a = voxels_.at(k);
    if (a.n == 0) continue;
    m.xyz.push_back((a.sum_xyz / double(a.n)).cast<float>());
    if (a.n_rgb > 0) {
      const Eigen::Vector3d c = a.sum_rgb / double(a.n_rgb);
      for (int i = 0; i < 3; ++i) m.rgb.push_back(uint8_t(std::lround(std::clamp(c[i], 0.0, 255.0))));
    } else {
      m.rgb.insert(m.rgb.end(), {0, 0, 0});
    }
    m.temperature_c.push_back(a.n_temp > 0 ? float(a.sum_temp / double(a.n_temp)) : std::numeric_limits<float>::quiet_NaN());
    m.count.push_back(a.n);
  }
  return m;
}

}  // namespace rc::mapping
