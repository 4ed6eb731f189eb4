#include <rc/mapping/voxel_map.hpp>

#include <Eigen/Eigenvalues>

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

void SurfaceTemperatureConfig::validate() const {
  if (!(normal_tolerance_m >= 0) || !std::isfinite(normal_tolerance_m))
    throw std::invalid_argument("surface_temperature.normal_tolerance_m must be finite and >= 0");
  if (!(tangential_tolerance_m >= 0) || !std::isfinite(tangential_tolerance_m))
    throw std::invalid_argument("surface_temperature.tangential_tolerance_m must be finite and >= 0");
  if (min_block_voxels < 3 || min_block_voxels > 27)
    throw std::invalid_argument("surface_temperature.min_block_voxels must be in [3, 27]");
}

size_t MapPoints::surfaceTemperatures() const {
  return size_t(std::count(temperature_from_surface.begin(), temperature_from_surface.end(), uint8_t(1)));
}

MapPoints VoxelMap::points() const { return points(nullptr); }

MapPoints VoxelMap::points(const SurfaceTemperatureConfig& surface) const {
  surface.validate();
  return points(&surface);
}

MapPoints VoxelMap::points(const SurfaceTemperatureConfig* surface) const {
  std::vector<std::pair<uint64_t, const VoxelAccum*>> voxels;
  voxels.reserve(voxels_.size());
  for (const auto& kv : voxels_)
    if (kv.second.n > 0) voxels.emplace_back(kv.first, &kv.second);
  std::sort(voxels.begin(), voxels.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  MapPoints m;
  m.voxel_m = float(voxel_m_);
  m.xyz.reserve(voxels.size());
  m.rgb.reserve(3 * voxels.size());
  m.temperature_c.reserve(voxels.size());
  m.count.reserve(voxels.size());
  for (const auto& [k, ap] : voxels) {
    const VoxelAccum& a = *ap;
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
  if (surface) applySurfaceTemperatures(*surface, voxels, m);
  return m;
}

void VoxelMap::applySurfaceTemperatures(const SurfaceTemperatureConfig& rule,
                                        const std::vector<std::pair<uint64_t, const VoxelAccum*>>& voxels,
                                        MapPoints& m) const {
  const size_t n_vox = voxels.size();
  m.temperature_from_surface.assign(n_vox, 0);
  if (!rule.enabled) return;
  constexpr uint64_t kMask = (uint64_t(1) << 21) - 1;
  const double nt = rule.normal_tolerance_m, tt2 = rule.tangential_tolerance_m * rule.tangential_tolerance_m;
  // The 3 x 3 x 3 block of voxel i is 9 columns (x + dx, y + dy) of up to 3 keys each (z - 1 ..
  // z + 1), contiguous in the sorted keys; as i grows, each column's first key grows too, so one
  // cursor per column walks the keys once (no hashing).
  size_t cursor[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  int block[27];
  // The temperatures the rule gives are written after the pass: only observed voxels give one.
  std::vector<std::pair<size_t, float>> given;
  for (size_t i = 0; i < n_vox; ++i) {
    if (voxels[i].second->n_temp > 0) continue;
    const uint64_t key = voxels[i].first;
    const int64_t cx = int64_t(key >> 42), cy = int64_t((key >> 21) & kMask), cz = int64_t(key & kMask);
    int nb = 0;
    bool any_warm = false;
    int col = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy, ++col) {
        const int64_t x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x > int64_t(kMask) || y > int64_t(kMask)) continue;
        const uint64_t base = (uint64_t(x) << 42) | (uint64_t(y) << 21);
        const uint64_t lo = base | uint64_t(std::max<int64_t>(cz - 1, 0));
        const uint64_t hi = base | uint64_t(std::min<int64_t>(cz + 1, int64_t(kMask)));
        size_t& c = cursor[col];
        while (c < n_vox && voxels[c].first < lo) ++c;
        for (size_t j = c; j < n_vox && voxels[j].first <= hi; ++j) {
          block[nb++] = int(j);
          any_warm = any_warm || voxels[j].second->n_temp > 0;
        }
      }
    if (!any_warm || nb < rule.min_block_voxels) continue;
    Eigen::Vector3d mu = Eigen::Vector3d::Zero();
    for (int b = 0; b < nb; ++b) mu += m.xyz[size_t(block[b])].cast<double>();
    mu /= double(nb);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int b = 0; b < nb; ++b) {
      const Eigen::Vector3d d = m.xyz[size_t(block[b])].cast<double>() - mu;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(nb));
    if (eig.info() != Eigen::Success) continue;
    const Eigen::Vector3d normal = eig.eigenvectors().col(0);  // the least variance
    const Eigen::Vector3d c = m.xyz[i].cast<double>();
    double sum = 0;
    uint32_t n = 0;
    for (int b = 0; b < nb; ++b) {
      const VoxelAccum& w = *voxels[size_t(block[b])].second;
      if (w.n_temp == 0) continue;
      const Eigen::Vector3d d = m.xyz[size_t(block[b])].cast<double>() - c;
      const double along = d.dot(normal);
      if (std::fabs(along) > nt || (d - along * normal).squaredNorm() > tt2) continue;
      sum += w.sum_temp;
      n += w.n_temp;
    }
    if (n > 0) given.emplace_back(i, float(sum / double(n)));
  }
  for (const auto& [i, t] : given) {
    m.temperature_c[i] = t;
    m.temperature_from_surface[i] = 1;
  }
}

}  // namespace rc::mapping
