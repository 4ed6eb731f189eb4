// Binarised thermography map and victims.
#include <rc/fusion/fusion.hpp>

#include <algorithm>
#include <array>
#include <numeric>
#include <unordered_map>

namespace rc::fusion {
namespace {

float median(std::vector<float>& v) {
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  float hi = v[m];
  if (v.size() % 2) return hi;
  const float lo = *std::max_element(v.begin(), v.begin() + m);
  return 0.5f * (lo + hi);
}

// Otsu on a histogram of bin_c wide bins: the bin edge maximising the between-class variance;
// means (optional) receives the two classes' means.
float otsu(const std::vector<float>& v, double bin_c, double* means = nullptr) {
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  const double lo = *mn, hi = *mx;
  if (hi - lo < bin_c) return float(0.5 * (lo + hi));
  const size_t bins = std::min<size_t>(size_t((hi - lo) / bin_c) + 1, 100000);
  const double w = (hi - lo) / double(bins);
  std::vector<double> h(bins, 0.0);
  for (float t : v) h[std::min(bins - 1, size_t((t - lo) / w))] += 1;
  double total = double(v.size()), sum = 0;
  for (size_t i = 0; i < bins; ++i) sum += h[i] * (lo + (i + 0.5) * w);
  double w0 = 0, s0 = 0, best = -1;
  size_t best_i = 0;
  double best_m0 = lo, best_m1 = hi;
  for (size_t i = 0; i + 1 < bins; ++i) {
    w0 += h[i];
    s0 += h[i] * (lo + (i + 0.5) * w);
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_i = i;
      best_m0 = m0;
      best_m1 = m1;
    }
  }
  if (means) {
    means[0] = best_m0;
    means[1] = best_m1;
  }
  return float(lo + (best_i + 1) * w);
}

}  // namespace

void HotThresholdConfig::validate() const {
  if (!(std::isfinite(k_mad) && k_mad >= 0)) throw InvalidInput("HotThresholdConfig.k_mad must be finite and >= 0");
  if (!(std::isfinite(clamp_lo_c) && std::isfinite(clamp_hi_c) && clamp_lo_c <= clamp_hi_c))
    throw InvalidInput("HotThresholdConfig: clamp_lo_c <= clamp_hi_c, both finite");
}

float autoHotThreshold(const std::vector<float>& temps, const HotThresholdConfig& cfg) {
  cfg.validate();
  std::vector<float> v;
  v.reserve(temps.size());
  for (float t : temps)
    if (std::isfinite(t)) v.push_back(t);
  if (v.size() < 10)
    throw InvalidInput("autoHotThreshold: " + std::to_string(v.size()) + " valid temperatures, need at least 10");
  auto background = [&]() {
    std::vector<float> w = v;
    const float med = median(w);
    for (float& t : w) t = std::fabs(t - med);
    const float mad = median(w);
    return float(std::clamp(double(med) + cfg.k_mad * 1.4826 * double(mad), cfg.clamp_lo_c, cfg.clamp_hi_c));
  };
  switch (cfg.method) {
    case HotThresholdMethod::BackgroundRelative:
      return background();
    case HotThresholdMethod::Otsu:
      return otsu(v, 0.1);
    case HotThresholdMethod::Auto: {
      double means[2];
      const float t_otsu = otsu(v, 0.1, means);
      std::vector<float> w = v;
      const float med = median(w);
      // A cold minority: split halfway between the classes' means (Otsu's own split hugs the
      // smaller class, which puts pattern-edge pixels blurred half-way on the wrong side).
      return t_otsu < med ? float(0.5 * (means[0] + means[1])) : background();
    }
  }
  return background();
}

float binarise(FusedCloud& cloud, float threshold_c, const HotThresholdConfig& cfg) {
  cloud.validate();
  float t = threshold_c;
  if (std::isnan(t)) {
    std::vector<float> valid;
    valid.reserve(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i)
      if (cloud.flags[i] & FlagTemperature) valid.push_back(cloud.temperature_c[i]);
    t = autoHotThreshold(valid, cfg);
  } else if (!std::isfinite(t)) {
    throw InvalidInput("binarise: threshold must be finite or NaN");
  }
  for (size_t i = 0; i < cloud.size(); ++i) {
    const bool hot = (cloud.flags[i] & FlagTemperature) && cloud.temperature_c[i] >= t;
    cloud.flags[i] = uint8_t(hot ? (cloud.flags[i] | FlagHot) : (cloud.flags[i] & ~FlagHot));
  }
  cloud.hot_threshold_c = t;
  return t;
}

void VictimConfig::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(cluster_radius_m)) throw InvalidInput("VictimConfig.cluster_radius_m must be > 0");
  if (min_points < 1) throw InvalidInput("VictimConfig.min_points must be >= 1");
  if (!(std::isfinite(min_extent_m) && min_extent_m >= 0)) throw InvalidInput("VictimConfig.min_extent_m must be >= 0");
  if (!pos(max_extent_m) || max_extent_m < min_extent_m) throw InvalidInput("VictimConfig.max_extent_m must be >= min_extent_m");
  if (!pos(max_height_m)) throw InvalidInput("VictimConfig.max_height_m must be > 0");
  if (!(std::isfinite(min_mean_c) && std::isfinite(max_mean_c) && min_mean_c <= max_mean_c))
    throw InvalidInput("VictimConfig: min_mean_c <= max_mean_c, both finite");
  if (!std::isfinite(max_peak_c)) throw InvalidInput("VictimConfig.max_peak_c must be finite");
}

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

struct HotPoint {
  float x, y, z, t;
  int64_t sweep_stamp;
};

}  // namespace

std::vector<Victim> detectVictims(const std::vector<const FusedCloud*>& sweeps, const VictimConfig& cfg) {
  cfg.validate();
  std::vector<HotPoint> pts;
  for (const FusedCloud* c : sweeps) {
    if (!c) throw InvalidInput("detectVictims: null sweep");
    c->validate();
    for (size_t i = 0; i < c->size(); ++i)
      if ((c->flags[i] & FlagHot) && (c->flags[i] & FlagTemperature) && std::isfinite(c->temperature_c[i]))
        pts.push_back({c->xyz_world[3 * i], c->xyz_world[3 * i + 1], c->xyz_world[3 * i + 2], c->temperature_c[i],
                       c->start_us});
  }
  if (pts.empty()) return {};
  // Voxels of side r / sqrt(3): all points of one voxel are within r of each other, and points
  // within r lie at most 2 voxels apart per axis.
  const double r = cfg.cluster_radius_m, r2 = r * r;
  const double cell = r / std::sqrt(3.0) * (1 - 1e-9);
  auto key = [](int64_t i, int64_t j, int64_t k) {
    return uint64_t((i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42));
  };
  std::unordered_map<uint64_t, int> voxel_of;  // key -> voxel index
  std::vector<std::array<int64_t, 3>> coords;
  std::vector<std::vector<int>> members;
  for (size_t p = 0; p < pts.size(); ++p) {
    const int64_t i = int64_t(std::floor(pts[p].x / cell)), j = int64_t(std::floor(pts[p].y / cell)),
                  k = int64_t(std::floor(pts[p].z / cell));
    auto [it, fresh] = voxel_of.emplace(key(i, j, k), int(coords.size()));
    if (fresh) {
      coords.push_back({i, j, k});
      members.emplace_back();
    }
    members[it->second].push_back(int(p));
  }
  UnionFind uf(int(coords.size()));
  for (size_t v = 0; v < coords.size(); ++v) {
    for (int di = -2; di <= 2; ++di)
      for (int dj = -2; dj <= 2; ++dj)
        for (int dk = -2; dk <= 2; ++dk) {
          auto it = voxel_of.find(key(coords[v][0] + di, coords[v][1] + dj, coords[v][2] + dk));
          if (it == voxel_of.end() || it->second <= int(v) || uf.find(it->second) == uf.find(int(v))) continue;
          bool linked = false;
          for (int a : members[v]) {
            for (int b : members[it->second]) {
              const double dx = pts[a].x - pts[b].x, dy = pts[a].y - pts[b].y, dz = pts[a].z - pts[b].z;
              if (dx * dx + dy * dy + dz * dz <= r2) {
                linked = true;
                break;
              }
            }
            if (linked) break;
          }
          if (linked) uf.unite(int(v), it->second);
        }
  }
  std::unordered_map<int, std::vector<int>> clusters;
  for (size_t v = 0; v < coords.size(); ++v) {
    auto& c = clusters[uf.find(int(v))];
    c.insert(c.end(), members[v].begin(), members[v].end());
  }
  std::vector<Victim> out;
  for (auto& [root, idx] : clusters) {
    if (int(idx.size()) < cfg.min_points) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, sum = Eigen::Vector3d::Zero();
    double tsum = 0;
    float peak = -1e30f;
    std::vector<int64_t> stamps;
    for (int p : idx) {
      const Eigen::Vector3d q(pts[p].x, pts[p].y, pts[p].z);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
      sum += q;
      tsum += pts[p].t;
      peak = std::max(peak, pts[p].t);
      stamps.push_back(pts[p].sweep_stamp);
    }
    const Eigen::Vector3d ext = hi - lo;
    const double mean = tsum / double(idx.size());
    if (ext.maxCoeff() < cfg.min_extent_m || ext.maxCoeff() > cfg.max_extent_m || ext.z() > cfg.max_height_m) continue;
    if (mean < cfg.min_mean_c || mean > cfg.max_mean_c || peak > cfg.max_peak_c) continue;
    std::sort(stamps.begin(), stamps.end());
    stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
    Victim v;
    v.centroid_world = sum / double(idx.size());
    v.extent = ext;
    v.peak_c = peak;
    v.mean_c = float(mean);
    v.points = int(idx.size());
    v.seen_stamps_us = std::move(stamps);
    out.push_back(std::move(v));
  }
  std::sort(out.begin(), out.end(), [](const Victim& a, const Victim& b) {
    if (a.points != b.points) return a.points > b.points;
    return a.centroid_world.x() < b.centroid_world.x();
  });
  for (size_t i = 0; i < out.size(); ++i) out[i].id = int(i);
  return out;
}

std::vector<Victim> detectVictims(const FusedCloud& sweep, const VictimConfig& cfg) {
  return detectVictims(std::vector<const FusedCloud*>{&sweep}, cfg);
}

}  // namespace rc::fusion
