// Binarised thermography map and victims.
#include <rc/fusion/fusion.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <array>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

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

HotThresholdDecision decideHotThreshold(const std::vector<float>& temps, const HotThresholdConfig& cfg) {
  cfg.validate();
  std::vector<float> v;
  v.reserve(temps.size());
  for (float t : temps)
    if (std::isfinite(t)) v.push_back(t);
  if (v.size() < 10)
    throw InvalidInput("autoHotThreshold: " + std::to_string(v.size()) + " valid temperatures, need at least 10");
  HotThresholdDecision d;
  d.samples = v.size();
  {
    std::vector<float> w = v;
    d.median_c = median(w);
    for (float& t : w) t = std::fabs(t - d.median_c);
    d.mad_c = median(w);
  }
  const float background = float(std::clamp(double(d.median_c) + cfg.k_mad * 1.4826 * double(d.mad_c), cfg.clamp_lo_c, cfg.clamp_hi_c));
  if (cfg.method == HotThresholdMethod::BackgroundRelative) {
    d.threshold_c = background;
    d.rule = HotThresholdDecision::Rule::Background;
    return d;
  }
  double means[2];
  d.otsu_c = otsu(v, 0.1, means);
  // Otsu's classes: their means and spreads, and Ashman's D = sqrt(2) |m1 - m0| / sqrt(s0^2 + s1^2)
  // (D > 2: a clean separation of two classes, not one broad class cut in two).
  double n0 = 0, n1 = 0, q0 = 0, q1 = 0;
  for (float t : v) {
    if (t < d.otsu_c) {
      n0 += 1;
      q0 += (t - means[0]) * (t - means[0]);
    } else {
      n1 += 1;
      q1 += (t - means[1]) * (t - means[1]);
    }
  }
  d.class_mean_c[0] = means[0];
  d.class_mean_c[1] = means[1];
  d.cold_fraction = n0 / double(v.size());
  const double s2 = (n0 > 0 ? q0 / n0 : 0) + (n1 > 0 ? q1 / n1 : 0);
  d.ashman_d = s2 > 0 ? std::sqrt(2.0) * std::abs(means[1] - means[0]) / std::sqrt(s2) : INFINITY;
  if (cfg.method == HotThresholdMethod::Otsu) {
    d.threshold_c = d.otsu_c;
    d.rule = HotThresholdDecision::Rule::Otsu;
    return d;
  }
  // Auto: a cold minority (Otsu's split below the median) that lies as far below the background
  // as a hot point must lie above it (k_mad robust sigmas: the board's aluminium mirroring the sky,
  // tens of degrees below the tape): split halfway between the classes' means (Otsu's own split
  // hugs the smaller class, which puts pattern-edge pixels blurred half-way on the wrong side).
  // Anything else (rooms: floor, walls and ceiling a degree or two apart, which Otsu cuts between
  // two of them; people and machines a warm minority) is a background with a warm minority.
  d.cold_margin_c = d.median_c - means[0];
  d.background_spread_c = cfg.k_mad * 1.4826 * double(d.mad_c);
  if (d.otsu_c < d.median_c && d.cold_margin_c > d.background_spread_c) {
    d.threshold_c = float(0.5 * (means[0] + means[1]));
    d.rule = HotThresholdDecision::Rule::ColdMinority;
  } else {
    d.threshold_c = background;
    d.rule = HotThresholdDecision::Rule::Background;
  }
  return d;
}

const char* HotThresholdDecision::ruleName() const {
  switch (rule) {
    case Rule::Background: return "background";
    case Rule::Otsu: return "otsu";
    case Rule::ColdMinority: return "cold_minority";
  }
  return "background";
}

float autoHotThreshold(const std::vector<float>& temps, const HotThresholdConfig& cfg) {
  return decideHotThreshold(temps, cfg).threshold_c;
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
  static_assert(FlagTemperature == 2, "the loop below tests bit 1");
  // Local pointers, branch-free (the byte stores would otherwise make the compiler reload both).
  uint8_t* __restrict flags = cloud.flags.data();
  const float* __restrict temp = cloud.temperature_c.data();
  const size_t n = cloud.size();
  for (size_t i = 0; i < n; ++i) {
    const uint32_t f = flags[i];
    const uint32_t ge = temp[i] >= t ? ~0u : 0u;
    const uint32_t hot = ge & (0u - ((f >> 1) & 1u));  // FlagTemperature = 2
    flags[i] = uint8_t((f & ~uint32_t(FlagHot)) | (hot & uint32_t(FlagHot)));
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
  if (std::isnan(min_hot_c)) throw InvalidInput("VictimConfig.min_hot_c must not be NaN (-inf: no floor)");
  if (!(min_hot_consistency >= 0 && min_hot_consistency <= 1))
    throw InvalidInput("VictimConfig.min_hot_consistency must be in [0, 1]");
  body.validate();
}

void BodyModel::validate() const {
  if (!(std::isfinite(min_stature_m) && min_stature_m > 0)) throw InvalidInput("BodyModel.min_stature_m must be > 0");
  if (!(std::isfinite(max_stature_m) && max_stature_m >= min_stature_m))
    throw InvalidInput("BodyModel.max_stature_m must be >= min_stature_m");
  if (!(std::isfinite(width_per_stature) && width_per_stature > 0 && width_per_stature < 1))
    throw InvalidInput("BodyModel.width_per_stature must be in (0, 1)");
  if (!(std::isfinite(sitting_top_per_stature) && sitting_top_per_stature > 0 && sitting_top_per_stature < 1))
    throw InvalidInput("BodyModel.sitting_top_per_stature must be in (0, 1)");
  if (!(std::isfinite(min_width_m) && min_width_m >= 0)) throw InvalidInput("BodyModel.min_width_m must be >= 0");
  if (!(std::isfinite(min_top_m) && min_top_m >= 0)) throw InvalidInput("BodyModel.min_top_m must be >= 0");
  if (!(std::isfinite(max_hot_bottom_m) && max_hot_bottom_m > 0)) throw InvalidInput("BodyModel.max_hot_bottom_m must be > 0");
  if (!(std::isfinite(min_hot_p90_m) && min_hot_p90_m >= 0 && min_hot_p90_m < 1))
    throw InvalidInput("BodyModel.min_hot_p90_m must be in [0, 1) m");
}

const char* postureName(Posture p) {
  switch (p) {
    case Posture::Lying: return "lying";
    case Posture::Side: return "side";
    case Posture::Curled: return "curled";
    case Posture::Sitting: return "sitting";
    default: return "unknown";
  }
}

Posture classifyPosture(double length_m, double width_m, double height_m) {
  // Scale-free ratios of the postures' extents (docs/scenes.md, for any stature): lying (back or
  // belly) height/length 0.13, on the side 0.21, curled 0.30 with length/width 2.0 (lying and on
  // the side 3.0), sitting 0.9. The thresholds sit between them.
  if (!(length_m > 0.05 && width_m > 0.01 && height_m > 0.01)) return Posture::Unknown;
  const double hl = height_m / length_m, lw = length_m / width_m;
  if (hl > 0.5) return Posture::Sitting;
  if (lw < 2.5 && hl > 0.2) return Posture::Curled;
  if (hl > 0.17) return Posture::Side;
  return Posture::Lying;
}

VictimConfidence victimConfidence(float mean_c, float peak_c, double length_m, double height_m, bool body_estimated,
                                  int points, size_t sweeps, const VictimConfig& cfg) {
  auto clamp01 = [](double x) { return std::clamp(std::isfinite(x) ? x : 0.0, 0.0, 1.0); };
  VictimConfidence c;
  // 0.25 at the band's edge, 1 from 3 degC inside it (mean) / 3 degC below the peak limit.
  const double t_mean = std::min(clamp01((mean_c - (cfg.min_mean_c - 1.0)) / 4.0), clamp01((cfg.max_mean_c + 1.0 - mean_c) / 4.0));
  const double t_peak = clamp01((cfg.max_peak_c + 1.0 - peak_c) / 4.0);
  c.temperature = t_mean * t_peak;
  // A body of human size (any posture: from a curled child to a tall adult, arms overhead) and
  // low enough; half as sure without a body estimate (the hot points alone).
  const BodyModel& m = cfg.body.model;
  const double lo = 0.3 * m.min_stature_m, hi = 1.1 * m.max_stature_m;
  const double size = length_m < lo ? clamp01(length_m / lo) : length_m > hi ? clamp01(1.0 - (length_m - hi) / 0.5) : 1.0;
  const double tall = height_m > 1.1 ? clamp01(1.0 - (height_m - 1.1) / 0.5) : 1.0;
  c.shape = size * tall * (body_estimated ? 1.0 : 0.5);
  // Seen in several sweeps, with more hot points than the minimum.
  c.evidence = clamp01(1.0 - std::exp(-double(sweeps) / 2.0)) * clamp01(double(points) / (3.0 * cfg.min_points));
  c.value = std::cbrt(c.temperature * c.shape * c.evidence);
  return c;
}

void VictimBodyConfig::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!pos(search_m)) throw InvalidInput("VictimBodyConfig.search_m must be > 0");
  if (!pos(floor_band_m)) throw InvalidInput("VictimBodyConfig.floor_band_m must be > 0");
  if (min_floor_points < 3) throw InvalidInput("VictimBodyConfig.min_floor_points must be >= 3");
  if (!nonneg(top_margin_m)) throw InvalidInput("VictimBodyConfig.top_margin_m must be >= 0");
  if (!pos(grow_radius_m)) throw InvalidInput("VictimBodyConfig.grow_radius_m must be > 0");
  if (!nonneg(cold_margin_c)) throw InvalidInput("VictimBodyConfig.cold_margin_c must be >= 0");
  if (!std::isfinite(cold_front_above_background_c)) throw InvalidInput("VictimBodyConfig.cold_front_above_background_c must be finite");
  if (warm_column_points < 1) throw InvalidInput("VictimBodyConfig.warm_column_points must be >= 1");
  if (!pos(cover_slice_m)) throw InvalidInput("VictimBodyConfig.cover_slice_m must be > 0");
  if (!nonneg(cover_flat_m)) throw InvalidInput("VictimBodyConfig.cover_flat_m must be >= 0");
  if (!pos(cover_min_length_m)) throw InvalidInput("VictimBodyConfig.cover_min_length_m must be > 0");
  if (!(std::isfinite(cover_min_width) && cover_min_width >= 0)) throw InvalidInput("VictimBodyConfig.cover_min_width must be >= 0");
  if (!nonneg(cover_rise_m)) throw InvalidInput("VictimBodyConfig.cover_rise_m must be >= 0");
  if (!nonneg(cover_min_rest_m)) throw InvalidInput("VictimBodyConfig.cover_min_rest_m must be >= 0");
  if (!pos(cover_wider_m)) throw InvalidInput("VictimBodyConfig.cover_wider_m must be > 0");
  if (!pos(column_cell_m)) throw InvalidInput("VictimBodyConfig.column_cell_m must be > 0");
  if (!pos(column_top_m)) throw InvalidInput("VictimBodyConfig.column_top_m must be > 0");
  model.validate();
  if (!(std::isfinite(min_elongation) && min_elongation >= 1)) throw InvalidInput("VictimBodyConfig.min_elongation must be >= 1");
  if (!pos(end_probe_m)) throw InvalidInput("VictimBodyConfig.end_probe_m must be > 0");
  if (min_end_floor_points < 1) throw InvalidInput("VictimBodyConfig.min_end_floor_points must be >= 1");
  if (!(std::isfinite(open_end_ratio) && open_end_ratio >= 0 && open_end_ratio <= 1)) throw InvalidInput("VictimBodyConfig.open_end_ratio must be in [0, 1]");
  if (!nonneg(wall_band_m)) throw InvalidInput("VictimBodyConfig.wall_band_m must be >= 0");
  if (!(std::isfinite(max_wall_share) && max_wall_share >= 0 && max_wall_share <= 1))
    throw InvalidInput("VictimBodyConfig.max_wall_share must be in [0, 1]");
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
  int32_t frame_id;
};

struct BodyPoint {
  Eigen::Vector3d p;
  float t;    // NaN unless FlagTemperature
  float thr;  // the sweep's hot threshold (NaN: unknown)
  uint8_t flags;
  double h = 0;  // above the fitted floor
};

uint64_t cellKey(int64_t i, int64_t j, int64_t k = 0) {
  return uint64_t((i & 0x1FFFFF) | ((j & 0x1FFFFF) << 21) | ((k & 0x1FFFFF) << 42));
}

// A region's frame in the plane: its mean, main axis u (2D PCA), w across it, and its extent
// along u (s0..s1) and w (t0..t1) from the mean.
struct RegionAxes {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero(), u, w;
  double s0 = 1e300, s1 = -1e300, t0 = 1e300, t1 = -1e300;
};

RegionAxes regionAxes(const std::vector<int>& region, const std::vector<BodyPoint>& g) {
  RegionAxes a;
  for (int k : region) a.mean += g[size_t(k)].p.head<2>();
  a.mean /= double(region.size());
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (int k : region) {
    const Eigen::Vector2d d = g[size_t(k)].p.head<2>() - a.mean;
    C += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
  a.u = es.eigenvectors().col(1);
  a.w = Eigen::Vector2d(-a.u.y(), a.u.x());
  for (int k : region) {
    const Eigen::Vector2d d = g[size_t(k)].p.head<2>() - a.mean;
    a.s0 = std::min(a.s0, d.dot(a.u));
    a.s1 = std::max(a.s1, d.dot(a.u));
    a.t0 = std::min(a.t0, d.dot(a.w));
    a.t1 = std::max(a.t1, d.dot(a.w));
  }
  return a;
}

// A cover box over one end of the body (VictimBodyConfig::cover_trim): at an end of the region's
// main axis a run of flat slices (their cells' tops within cover_flat_m of one height) at least
// cover_min_length_m long and cover_min_width of the region's width across, higher by
// cover_rise_m than the body next to it; those slices are taken out of the region.
void trimCover(std::vector<int>& region, const std::vector<BodyPoint>& g, const VictimBodyConfig& b) {
  if (region.size() < 20) return;
  const RegionAxes ax = regionAxes(region, g);
  const Eigen::Vector2d &mean = ax.mean, &u = ax.u, &w = ax.w;
  const double s0 = ax.s0, s1 = ax.s1, t0 = ax.t0, t1 = ax.t1;
  const double cs = b.cover_slice_m;
  const int ns = int((s1 - s0) / cs) + 1, nt = int((t1 - t0) / cs) + 1;
  if (ns < 3 || ns > 1000 || nt > 1000) return;
  std::vector<double> top(size_t(ns) * size_t(nt), -1e300);
  for (int k : region) {
    const Eigen::Vector2d d = g[size_t(k)].p.head<2>() - mean;
    const int i = std::min(ns - 1, int((d.dot(u) - s0) / cs)), j = std::min(nt - 1, int((d.dot(w) - t0) / cs));
    double& c = top[size_t(i) * size_t(nt) + size_t(j)];
    c = std::max(c, g[size_t(k)].h);
  }
  struct Slice {
    int n = 0, jlo = 1 << 30, jhi = -1;
    double median = 0, spread = 1e300;
  };
  std::vector<Slice> sl(static_cast<size_t>(ns));
  std::vector<std::vector<double>> tops(static_cast<size_t>(ns));
  for (int i = 0; i < ns; ++i) {
    for (int j = 0; j < nt; ++j) {
      const double c = top[size_t(i) * size_t(nt) + size_t(j)];
      if (c < -1e299) continue;
      tops[size_t(i)].push_back(c);
      sl[size_t(i)].jlo = std::min(sl[size_t(i)].jlo, j);
      sl[size_t(i)].jhi = std::max(sl[size_t(i)].jhi, j);
    }
    auto v = tops[size_t(i)];
    Slice& x = sl[size_t(i)];
    x.n = int(v.size());
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    auto q = [&](double f) { return v[std::min(v.size() - 1, size_t(f * double(v.size() - 1) + 0.5))]; };
    x.median = q(0.5);
    x.spread = q(0.8) - q(0.2);
  }
  // The number of slices of a cover at the end dir (+1: the low end of the axis), 0 if none.
  auto plateau = [&](int dir) {
    const int first = dir > 0 ? 0 : ns - 1;
    int count = 0, flat = 0, jlo = 1 << 30, jhi = -1;
    double ref = NAN;
    for (int i = first; i >= 0 && i < ns; i += dir) {
      const Slice& x = sl[size_t(i)];
      // The outermost two slices may be ragged (the end face's few points, a sparse edge).
      if (std::isnan(ref) && count < 2 && (x.n < 3 || x.spread > b.cover_flat_m)) {
        ++count;
        continue;
      }
      if (x.n < 3 || x.spread > b.cover_flat_m) break;
      if (std::isnan(ref)) ref = x.median;
      else if (std::fabs(x.median - ref) >= b.cover_rise_m) break;  // a step: the cover ends
      ++count;
      ++flat;
      jlo = std::min(jlo, x.jlo);
      jhi = std::max(jhi, x.jhi);
    }
    if (flat * cs < b.cover_min_length_m || (jhi - jlo + 1) * cs < b.cover_min_width * (t1 - t0)) return 0;
    if ((ns - count) * cs < b.cover_min_rest_m) return 0;
    if (b.cover_wide) {
      // Wider than the body beyond it (the generator's covers span the body's whole width + 8 cm;
      // no end of a body is wider than its middle): a cover, whatever the body next to it does
      // (a sitting person's torso beside the covered legs stands higher). The body's width: the
      // 90th percentile of its slices' widths (a stray cell does not widen it).
      std::vector<double> widths;
      for (int i = first + dir * count; i >= 0 && i < ns; i += dir)
        if (sl[size_t(i)].n >= 3) widths.push_back((sl[size_t(i)].jhi - sl[size_t(i)].jlo + 1) * cs);
      if (widths.size() >= 3) {
        std::sort(widths.begin(), widths.end());
        const double rest_w = widths[std::min(widths.size() - 1, size_t(0.9 * double(widths.size() - 1) + 0.5))];
        if ((jhi - jlo + 1) * cs >= rest_w + b.cover_wider_m - 1e-9) return count;
      }
    }
    std::vector<double> next;
    for (int i = first + dir * count, m = 0; i >= 0 && i < ns && m < 3; i += dir, ++m)
      next.insert(next.end(), tops[size_t(i)].begin(), tops[size_t(i)].end());
    if (next.empty()) return 0;
    std::nth_element(next.begin(), next.begin() + long(next.size() / 2), next.end());
    return ref - next[next.size() / 2] >= b.cover_rise_m ? count : 0;
  };
  const int lo_n = plateau(+1), hi_n = plateau(-1);
  if (!lo_n && !hi_n) return;
  const bool low_end = lo_n >= hi_n;
  const double cut = low_end ? s0 + lo_n * cs : s0 + (ns - hi_n) * cs;
  std::vector<int> kept;
  for (int k : region) {
    const double s = (g[size_t(k)].p.head<2>() - mean).dot(u);
    if (low_end ? s >= cut : s < cut) kept.push_back(k);
  }
  if (!kept.empty()) region.swap(kept);
}

// The body around one hot cluster (box hot_lo..hot_hi); fills v's body fields or leaves them at
// the hot cluster's values.
// boxes: each sweep's bounding box (sweeps wholly outside the neighbourhood are skipped).
void estimateBody(Victim& v, const Eigen::Vector3d& hot_lo, const Eigen::Vector3d& hot_hi,
                  const std::vector<const FusedCloud*>& sweeps, const std::vector<Eigen::AlignedBox3d>& boxes,
                  const VictimConfig& cfg) {
  const VictimBodyConfig& b = cfg.body;
  v.centre_world = v.centroid_world;
  v.body_min = hot_lo;
  v.body_max = hot_hi;
  {  // the hot box's extents until a body is estimated
    const Eigen::Vector3d e = hot_hi - hot_lo;
    v.length_m = std::max(e.x(), e.y());
    v.width_m = std::min(e.x(), e.y());
    v.height_m = e.z();
    v.posture = Posture::Unknown;
    v.body_estimated = false;
  }
  if (!b.enabled) return;
  // 1. The points around the cluster (mixed returns excluded).
  const double x0 = hot_lo.x() - b.search_m, x1 = hot_hi.x() + b.search_m;
  const double y0 = hot_lo.y() - b.search_m, y1 = hot_hi.y() + b.search_m;
  const double z0 = hot_lo.z() - 0.6, z1 = hot_hi.z() + b.column_top_m;
  std::vector<BodyPoint> g;
  const Eigen::AlignedBox3d reach(Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1));
  for (size_t s = 0; s < sweeps.size(); ++s) {
    const FusedCloud* c = sweeps[s];
    if (s < boxes.size() && !boxes[s].intersects(reach)) continue;
    for (size_t i = 0; i < c->size(); ++i) {
      if (c->flags[i] & FlagMixedEdge) continue;
      const double x = c->xyz_world[3 * i], y = c->xyz_world[3 * i + 1], z = c->xyz_world[3 * i + 2];
      if (!(x >= x0 && x <= x1 && y >= y0 && y <= y1 && z >= z0 && z <= z1)) continue;
      const bool has_t = (c->flags[i] & FlagTemperature) && std::isfinite(c->temperature_c[i]);
      // The victims' hot rule (VictimConfig::min_hot_c): a point below it is not hot here, and the
      // cold rule counts from the same threshold.
      uint8_t f = c->flags[i];
      if (has_t && c->temperature_c[i] < cfg.min_hot_c) f = uint8_t(f & ~FlagHot);
      const float thr = std::isfinite(c->hot_threshold_c) ? std::max(c->hot_threshold_c, float(cfg.min_hot_c)) : c->hot_threshold_c;
      g.push_back({Eigen::Vector3d(x, y, z), has_t ? c->temperature_c[i] : NAN, thr, f});
    }
  }
  if (g.size() < size_t(b.min_floor_points)) return;
  // 2. The floor: a plane z = a x + b y + c through the lowest points (two trimmed fits).
  std::vector<float> low;
  for (const auto& q : g)
    if (q.p.z() <= hot_lo.z() + 0.05) low.push_back(float(q.p.z()));
  if (low.size() < size_t(b.min_floor_points)) return;
  std::nth_element(low.begin(), low.begin() + long(low.size() / 20), low.end());
  const double zf = low[low.size() / 20];
  const Eigen::Vector2d c0 = 0.5 * (hot_lo + hot_hi).head<2>();
  Eigen::Vector3d plane(0, 0, zf);  // a, b, c with z = a (x - cx) + b (y - cy) + c
  auto floorAt = [&](double x, double y) { return plane[0] * (x - c0.x()) + plane[1] * (y - c0.y()) + plane[2]; };
  for (double band : {0.06, 0.03, 0.02}) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& q : g) {
      if (std::fabs(q.p.z() - floorAt(q.p.x(), q.p.y())) > band) continue;
      const Eigen::Vector3d row(q.p.x() - c0.x(), q.p.y() - c0.y(), 1.0);
      A += row * row.transpose();
      r += row * q.p.z();
      ++n;
    }
    if (n < b.min_floor_points) return;
    Eigen::Vector3d sol = A.ldlt().solve(r);
    if (!sol.allFinite() || std::fabs(sol[0]) > 0.15 || std::fabs(sol[1]) > 0.15) sol = Eigen::Vector3d(0, 0, r[2] / A(2, 2));
    plane = sol;
  }
  for (auto& q : g) q.h = q.p.z() - floorAt(q.p.x(), q.p.y());
  // 3. Seeds: the cluster's hot points; the top of the body.
  auto inHot = [&](const Eigen::Vector3d& p) {
    return (p.array() >= hot_lo.array() - 1e-4).all() && (p.array() <= hot_hi.array() + 1e-4).all();
  };
  std::vector<char> seed(g.size(), 0);
  double top = 0, bottom = 1e300;
  std::vector<double> hot_h;
  for (size_t k = 0; k < g.size(); ++k)
    if ((g[k].flags & FlagHot) && std::isfinite(g[k].t) && inHot(g[k].p)) {
      bottom = std::min(bottom, g[k].h);
      hot_h.push_back(g[k].h);
      if (g[k].h > b.floor_band_m) {
        seed[k] = 1;
        top = std::max(top, g[k].h);
      }
    }
  v.hot_bottom_m = bottom < 1e299 ? std::max(0.0, bottom) : 0.0;
  if (!hot_h.empty()) {
    auto quantile = [&](double q) {
      auto it = hot_h.begin() + std::ptrdiff_t(std::lround(q * double(hot_h.size() - 1)));
      std::nth_element(hot_h.begin(), it, hot_h.end());
      return *it;
    };
    v.hot.height_p50_m = quantile(0.5);
    v.hot.height_p90_m = quantile(0.9);
    v.hot.raised_share = double(std::count_if(hot_h.begin(), hot_h.end(), [&](double h) { return h > b.floor_band_m; })) /
                         double(hot_h.size());
  }
  if (!(top > b.floor_band_m)) {  // every hot point lies in the floor band: flat on the floor
    v.floor_z = floorAt(c0.x(), c0.y());
    v.height_m = 0;
    return;
  }
  const double cap = top + b.top_margin_m;
  // The neighbourhood's median valid temperature (floor, walls: the room), for the cold front and
  // the warm rules.
  double background_c = NAN;
  {
    // The upper median of the valid temperatures of the points `in` takes, and how many there were.
    auto upperMedian = [&](auto in) {
      std::vector<float> ts;
      for (const auto& q : g)
        if (std::isfinite(q.t) && in(q)) ts.push_back(q.t);
      if (ts.empty()) return std::make_pair(double(NAN), size_t(0));
      std::nth_element(ts.begin(), ts.begin() + long(ts.size() / 2), ts.end());
      return std::make_pair(double(ts[ts.size() / 2]), ts.size());
    };
    background_c = upperMedian([](const BodyPoint&) { return true; }).first;
    // A body whose clothes hold most of the neighbourhood's temperatures (a large body around a
    // small hot cluster: the face) puts that median at the clothes' temperature, and the clothes
    // then count as the room. The floor's median is the room's where the floor was seen.
    if (b.background_floor) {
      const auto [floor_c, n] = upperMedian([&](const BodyPoint& q) { return q.h <= b.floor_band_m; });
      if (n >= size_t(b.min_floor_points)) background_c = std::isfinite(background_c) ? std::min(background_c, floor_c) : floor_c;
    }
  }
  // At the room's temperature (not warmed by a body) / warmer than the room, below a machine's heat.
  auto roomCold = [&](const BodyPoint& q) {
    return std::isfinite(q.t) && std::isfinite(background_c) && q.t <= background_c + b.cold_front_above_background_c;
  };
  auto warm = [&](const BodyPoint& q) {
    return std::isfinite(q.t) && std::isfinite(background_c) && q.t > background_c + b.cold_front_above_background_c &&
           q.t <= cfg.max_peak_c;
  };
  // 4. Cells holding something taller than the body (below the ceiling cut) are structure, except
  // a sitting person's warm torso (warm_columns): its cells are body up to the sitting top.
  const double cc = b.column_cell_m;
  const double sit_top = b.model.sitting_top_per_stature * b.model.max_stature_m + 0.1;
  auto cellOf = [&](const Eigen::Vector3d& p) { return cellKey(int64_t(std::floor(p.x() / cc)), int64_t(std::floor(p.y() / cc))); };
  struct Column {
    int warm_above = 0;      // warm points above the cap, up to the sitting top
    bool cold_above = false; // a point at the room's temperature above the cap
    bool above_sit = false;  // a point above the sitting top
    bool wall = false;       // a point within wall_band_m above the cap
  };
  std::unordered_map<uint64_t, Column> tall;
  for (const auto& q : g)
    if (q.h > cap && q.h <= b.column_top_m) {
      Column& col = tall[cellOf(q.p)];
      if (q.h <= cap + b.wall_band_m) col.wall = true;
      if (q.h > sit_top) col.above_sit = true;
      else if (warm(q)) ++col.warm_above;
      if (roomCold(q)) col.cold_above = true;
    }
  auto warmColumn = [&](const Column& col) {
    return b.warm_columns && col.warm_above >= b.warm_column_points && !col.cold_above && !col.above_sit;
  };
  {  // the share of the hot points on a surface going on upwards from the cluster's top
    size_t n = 0, on = 0;
    for (size_t k = 0; k < g.size(); ++k)
      if (seed[k]) {
        ++n;
        auto it = tall.find(cellOf(g[k].p));
        on += it != tall.end() && it->second.wall && !warmColumn(it->second);
      }
    v.wall_share = n ? double(on) / double(n) : 0.0;
  }
  // 5. Candidates and region growing from the seeds. Where a thing at room temperature (a cover
  // of debris, furniture) touches the body at its height, its points without a temperature (the
  // top, seen at a glancing angle like the body's) are reached from its own cold points too: a
  // cold front grows from them at the same time, over points without a temperature only, and each
  // such point belongs to the front that reaches it first.
  std::vector<char> cand(g.size(), 0), cold(g.size(), 0);
  for (size_t k = 0; k < g.size(); ++k) {
    const auto& q = g[k];
    if (seed[k]) {
      cand[k] = 1;
      continue;
    }
    auto it = tall.find(cellOf(q.p));
    const bool in_warm_column = it != tall.end() && warmColumn(it->second);
    if (it != tall.end() && !in_warm_column) continue;
    if (!(q.h > b.floor_band_m && q.h <= (in_warm_column ? sit_top : cap))) continue;
    if (b.cold_front && roomCold(q)) {
      cold[k] = 1;  // at the room's temperature: not warmed by a body
      continue;
    }
    if (std::isfinite(q.t) && std::isfinite(q.thr) && q.t < q.thr - b.cold_margin_c && !(b.warm_is_body && warm(q))) continue;
    cand[k] = 1;
  }
  const double gr = b.grow_radius_m, gr2 = gr * gr;
  std::unordered_map<uint64_t, std::vector<int>> grid;
  auto gkey = [&](const Eigen::Vector3d& p) {
    return std::array<int64_t, 3>{int64_t(std::floor(p.x() / gr)), int64_t(std::floor(p.y() / gr)), int64_t(std::floor(p.z() / gr))};
  };
  for (size_t k = 0; k < g.size(); ++k)
    if (cand[k]) {
      const auto c = gkey(g[k].p);
      grid[cellKey(c[0], c[1], c[2])].push_back(int(k));
    }
  // The cold things: the cold seeds linked within grow_radius_m, each with its footprint (2D box
  // of its cold points, widened by grow_radius_m). The cold front of one thing claims untempered
  // points inside that footprint only (cold_front_footprint): the top of a cover lies between
  // its own cold faces, a body beside a cold crate does not lie inside the crate's.
  std::vector<int> thing(g.size(), -1);
  std::vector<Eigen::AlignedBox2d> footprint;
  if (b.cold_front) {
    std::unordered_map<uint64_t, std::vector<int>> cgrid;
    std::vector<int> cidx;
    for (size_t k = 0; k < g.size(); ++k)
      if (cold[k]) {
        const auto c = gkey(g[k].p);
        cgrid[cellKey(c[0], c[1], c[2])].push_back(int(k));
        cidx.push_back(int(k));
      }
    for (int start : cidx) {
      if (thing[size_t(start)] >= 0) continue;
      const int id = int(footprint.size());
      footprint.emplace_back();
      std::vector<int> q{start};
      thing[size_t(start)] = id;
      for (size_t qi = 0; qi < q.size(); ++qi) {
        const Eigen::Vector3d& p = g[size_t(q[qi])].p;
        footprint.back().extend(p.head<2>());
        const auto c = gkey(p);
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj)
            for (int dk = -1; dk <= 1; ++dk) {
              auto it = cgrid.find(cellKey(c[0] + di, c[1] + dj, c[2] + dk));
              if (it == cgrid.end()) continue;
              for (int o : it->second)
                if (thing[size_t(o)] < 0 && (g[size_t(o)].p - p).squaredNorm() <= gr2) {
                  thing[size_t(o)] = id;
                  q.push_back(o);
                }
            }
      }
    }
    for (auto& f : footprint) {
      f.min() -= Eigen::Vector2d::Constant(gr);
      f.max() += Eigen::Vector2d::Constant(gr);
    }
  }
  // in: 1 body, 2 cold. Breadth-first from both seed sets at once (hop by hop); the cold front
  // takes only points without a temperature (inside its thing's footprint, if so configured).
  std::vector<char> in(g.size(), 0);
  std::vector<int> queue;
  // Labels the seeds 1 (the queue holds them), everything else 0.
  auto seedQueue = [&]() {
    std::fill(in.begin(), in.end(), 0);
    queue.clear();
    for (size_t k = 0; k < g.size(); ++k)
      if (seed[k]) {
        in[k] = 1;
        queue.push_back(int(k));
      }
  };
  // Calls visit(o) for every unlabelled candidate o within the growth radius of candidate from.
  auto forUnlabelledNeighbours = [&](int from, const auto& visit) {
    const Eigen::Vector3d& p = g[size_t(from)].p;
    const auto c = gkey(p);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          auto it = grid.find(cellKey(c[0] + di, c[1] + dj, c[2] + dk));
          if (it == grid.end()) continue;
          for (int o : it->second)
            if (!in[size_t(o)] && (g[size_t(o)].p - p).squaredNorm() <= gr2) visit(o);
        }
  };
  auto labelledOne = [&]() {
    std::vector<int> r;
    for (size_t k = 0; k < g.size(); ++k)
      if (in[k] == 1) r.push_back(int(k));
    return r;
  };
  seedQueue();
  for (size_t k = 0; k < g.size(); ++k)
    if (cold[k]) {
      in[k] = 2;
      queue.push_back(int(k));
    }
  for (size_t qi = 0; qi < queue.size(); ++qi) {
    const int from = queue[qi];
    const char label = in[size_t(from)];
    forUnlabelledNeighbours(from, [&](int o) {
      if (label == 2) {
        if (std::isfinite(g[size_t(o)].t)) return;
        if (b.cold_front_footprint && !footprint[size_t(thing[size_t(from)])].contains(g[size_t(o)].p.head<2>())) return;
        thing[size_t(o)] = thing[size_t(from)];
      }
      in[size_t(o)] = label;
      queue.push_back(o);
    });
  }
  auto boxOf = [&](const std::vector<int>& idx, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
    // Extremes, ignoring the outermost 0.05 % per side (single stray links; more would cut the
    // sparse ends of the body: feet, head, hands).
    lo = Eigen::Vector3d::Constant(1e300);
    hi = -lo;
    const size_t trim = idx.size() / 2000;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      v.reserve(idx.size());
      for (int k : idx) v.push_back(g[size_t(k)].p[a]);
      std::sort(v.begin(), v.end());
      lo[a] = v[trim];
      hi[a] = v[v.size() - 1 - trim];
    }
  };
  Eigen::Vector3d lo, hi;
  auto leaked = [&]() { return std::max(hi.x() - lo.x(), hi.y() - lo.y()) > cfg.max_extent_m; };
  // Labels 1 what the seeds reach over the candidates, without the cold front; with
  // tempered_only an untempered candidate joins but grows no further.
  auto growFromSeeds = [&](bool tempered_only) {
    seedQueue();
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const int from = queue[qi];
      if (tempered_only && !std::isfinite(g[size_t(from)].t)) continue;
      forUnlabelledNeighbours(from, [&](int o) {
        in[size_t(o)] = 1;
        queue.push_back(o);
      });
    }
  };
  // The grown region (labels 1 in `in`) made a body: a leak past max_extent_m grown again over
  // the tempered candidates, or the hot points alone; a cover over one end trimmed. lo, hi: its box.
  auto finish = [&]() {
    std::vector<int> region = labelledOne();
    boxOf(region, lo, hi);
    if (leaked() && b.warm_regrow) {
      // Leaked into something else (its untempered points chained past the body): grown again over
      // the candidates with a valid temperature (warm, hot), an untempered one joining only next to
      // one of those and growing no further.
      growFromSeeds(true);
      region = labelledOne();
      boxOf(region, lo, hi);
    }
    if (leaked()) {
      // Leaked into something else: the hot points alone.
      region.clear();
      for (size_t k = 0; k < g.size(); ++k)
        if (seed[k]) region.push_back(int(k));
      boxOf(region, lo, hi);
    }
    if (b.cover_trim) {
      trimCover(region, g, b);
      boxOf(region, lo, hi);
    }
    return region;
  };
  auto lengthOf = [&](const std::vector<int>& r) {
    if (r.size() < 3) return 0.0;
    const RegionAxes a = regionAxes(r, g);
    return a.s1 - a.s0;
  };
  std::vector<int> region = finish();
  const double cold_front_length = b.cold_front && b.short_regrow ? lengthOf(region) : 1e300;
  if (cold_front_length < b.model.min_stature_m) {
    // Shorter than any person: clothes at the room's temperature may have fed the cold front.
    // Grown again without it (its points stay out) and kept if longer and of human length.
    growFromSeeds(false);
    std::vector<int> regrown = finish();
    const double l = lengthOf(regrown);
    if (l > cold_front_length && l <= b.model.max_stature_m) region.swap(regrown);
    else boxOf(region, lo, hi);  // finish() left the regrown one's
  }
  double top_r = 0;
  for (int k : region) top_r = std::max(top_r, g[size_t(k)].h);
  // 6. The main axis (PCA of the region in 2D) and completion towards a hidden end.
  const RegionAxes ax = regionAxes(region, g);
  const Eigen::Vector2d &mean = ax.mean, &u = ax.u, &w = ax.w;
  const double s0 = ax.s0, s1 = ax.s1, w0 = ax.t0, w1 = ax.t1;
  const double L = s1 - s0, W = std::max(w1 - w0, 1e-3);
  v.length_m = L;
  v.width_m = W;
  Eigen::Vector2d centre_xy = 0.5 * (lo + hi).head<2>();
  v.completed_m = 0;
  // Observed floor where the rest of a body would lie means it is not there (a body hides the
  // floor under it): per axis, a side is open if the floor strip beyond it (over the missing
  // size, at least end_probe_m / a third of it across) holds fewer than min_end_floor_points and
  // fewer than open_end_ratio times the other side's; a box short of the body's size grows
  // towards the one open side.
  double e0 = s0, e1 = s1, f0 = w0, f1 = w1;
  auto complete = [&](bool along, double missing, double probe, double gap) {
    int n[2] = {0, 0};
    for (const auto& q : g) {
      if (q.h > b.floor_band_m) continue;
      const Eigen::Vector2d d = q.p.head<2>() - mean;
      const double s = d.dot(u), t = d.dot(w);
      const double a = along ? s : t, c = along ? t : s;
      const double lo_c = along ? w0 : s0, hi_c = along ? w1 : s1;
      const double lo_a = along ? s0 : w0, hi_a = along ? s1 : w1;
      if (c < lo_c || c > hi_c) continue;
      if (a < lo_a - gap && a >= lo_a - probe) ++n[0];
      if (a > hi_a + gap && a <= hi_a + probe) ++n[1];
    }
    auto open = [&](int k) {
      return n[k] < b.min_end_floor_points || double(n[k]) < b.open_end_ratio * double(n[1 - k]);
    };
    const bool o0 = open(0) && !open(1), o1 = open(1) && !open(0);
    if (!o0 && !o1) return;
    double& lo_e = along ? e0 : f0;
    double& hi_e = along ? e1 : f1;
    if (o0) lo_e -= missing;
    if (o1) hi_e += missing;
    v.completed_m += missing;
  };
  v.completed_m = 0;
  if (b.model.complete && L / W >= b.min_elongation && top < 0.5) {
    // The body the observed part implies: its stature from the width (arms included) or the
    // length, within the model's range; its width from that stature.
    const BodyModel& m = b.model;
    const double stature = std::clamp(std::max(L, W / m.width_per_stature), m.min_stature_m, m.max_stature_m);
    const double missing_l = stature - L, missing_w = m.width_per_stature * stature - W;
    if (missing_l > 0.1) complete(true, missing_l, std::max(missing_l, b.end_probe_m), 0.05);
    if (missing_w > 0.03) complete(false, missing_w, std::max(missing_w, b.end_probe_m / 3), 0.02);
    if (v.completed_m > 0) {
      v.length_m = e1 - e0;
      v.width_m = f1 - f0;
    }
  }
  if (v.completed_m > 0) {
    centre_xy = mean + 0.5 * (e0 + e1) * u + 0.5 * (f0 + f1) * w;
    // The completed box's corners widen the AABB.
    for (double s : {e0, e1})
      for (double t : {f0, f1}) {
        const Eigen::Vector2d q = mean + s * u + t * w;
        lo.head<2>() = lo.head<2>().cwiseMin(q);
        hi.head<2>() = hi.head<2>().cwiseMax(q);
      }
  }
  const double fz = floorAt(centre_xy.x(), centre_xy.y());
  v.centre_world = Eigen::Vector3d(centre_xy.x(), centre_xy.y(), fz + 0.5 * top_r);
  v.floor_z = fz;
  lo.z() = std::min(lo.z(), fz);
  v.body_min = lo;
  v.body_max = hi;
  v.body_points = int(region.size());
  v.body_estimated = true;
  v.height_m = top_r;
  v.posture = classifyPosture(v.length_m, v.width_m, v.height_m);
}

}  // namespace

const char* bodyRejection(const Victim& v, const VictimConfig& cfg) {
  const BodyModel& m = cfg.body.model;
  // Without a body estimate nothing judges the shape, except a fitted floor with every hot point
  // in its band (floor_z set, height 0): flat on the floor.
  // A hot cluster thinner than every posture (min_width_m, its hot box's smaller side in the
  // plane) without a body estimate is a warm strip on a surface (a sun-warmed window pane high on
  // a wall, where no floor lies within reach) whatever its height.
  if (!v.body_estimated) {
    if (std::isfinite(v.floor_z) && v.height_m < m.min_top_m) return "flat_on_floor";
    if (v.width_m < m.min_width_m) return "strip_without_floor";
    if (m.require_body && cfg.body.enabled) return "no_body";
    return nullptr;
  }
  if (v.height_m > m.sitting_top_per_stature * m.max_stature_m + 0.1) return "above_sitting";  // higher than sitting
  if (v.height_m < m.min_top_m) return "below_min_top";                                       // flat on the floor
  if (std::isfinite(v.floor_z) && v.hot.height_p90_m < m.min_hot_p90_m) return "hot_on_floor";  // a warm floor
  if (v.width_m < m.min_width_m) return "too_thin";                                           // a strip, not a body
  if (v.hot_bottom_m > m.max_hot_bottom_m) return "hot_bottom_high";                          // on a table, not the floor
  if (v.wall_share > cfg.body.max_wall_share) return "on_wall";                               // on a wall
  return nullptr;
}

bool bodyPlausible(const Victim& v, const VictimConfig& cfg) { return bodyRejection(v, cfg) == nullptr; }

std::vector<Victim> detectVictims(const std::vector<const FusedCloud*>& sweeps, const VictimConfig& cfg) {
  return detectVictims(sweeps, cfg, nullptr);
}

std::vector<Victim> detectVictims(const std::vector<const FusedCloud*>& sweeps, const VictimConfig& cfg,
                                  std::vector<VictimRejection>* rejected, int min_rejected_points) {
  cfg.validate();
  std::vector<HotPoint> pts;
  std::vector<Eigen::AlignedBox3d> boxes;  // each sweep's points' box (estimateBody skips the others)
  for (const FusedCloud* c : sweeps) {
    if (!c) throw InvalidInput("detectVictims: null sweep");
    c->validate();
    Eigen::AlignedBox3f box;
    for (size_t i = 0; i < c->size(); ++i) box.extend(Eigen::Vector3f(c->xyz_world[3 * i], c->xyz_world[3 * i + 1], c->xyz_world[3 * i + 2]));
    boxes.push_back(box.isEmpty() ? Eigen::AlignedBox3d() : Eigen::AlignedBox3d(box.min().cast<double>(), box.max().cast<double>()));
    for (size_t i = 0; i < c->size(); ++i)
      if ((c->flags[i] & FlagHot) && (c->flags[i] & FlagTemperature) && std::isfinite(c->temperature_c[i]) &&
          c->temperature_c[i] >= cfg.min_hot_c)
        pts.push_back({c->xyz_world[3 * i], c->xyz_world[3 * i + 1], c->xyz_world[3 * i + 2], c->temperature_c[i],
                       c->start_us, i < c->thermal_frame_ids.size() ? c->thermal_frame_ids[i] : -1});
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
  struct Candidate {
    Victim v;
    Eigen::Vector3d lo, hi;  // the hot points' box
  };
  std::vector<Candidate> cands;
  auto reject = [&](const char* rule, const Victim& v, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    if (rejected) rejected->push_back({rule, v, lo, hi});
  };
  for (auto& [root, idx] : clusters) {
    if (int(idx.size()) < cfg.min_points && !(rejected && int(idx.size()) >= min_rejected_points)) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, sum = Eigen::Vector3d::Zero();
    double tsum = 0;
    float peak = -1e30f;
    std::vector<int64_t> stamps;
    std::vector<int32_t> frames;
    for (int p : idx) {
      if (pts[p].frame_id >= 0) frames.push_back(pts[p].frame_id);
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
    // A hot cluster smaller than min_extent_m is judged by its body (below): a small person's
    // warm part can be smaller than that (a child on its side in clothes near the threshold,
    // building 1002's v2: a hot patch 0.21 m high), while the laser sees the whole body.
    const bool small = ext.maxCoeff() < cfg.min_extent_m;
    const char* rule = int(idx.size()) < cfg.min_points ? "min_points"
                       : small && !cfg.body.enabled    ? "min_extent"
                       : ext.maxCoeff() > cfg.max_extent_m ? "max_extent"
                       : ext.z() > cfg.max_height_m        ? "max_height"
                       : mean < cfg.min_mean_c             ? "min_mean"
                       : mean > cfg.max_mean_c             ? "max_mean"
                       : peak > cfg.max_peak_c             ? "max_peak"
                                                           : nullptr;
    if (rule) {
      if (rejected) {
        Victim r;
        r.centroid_world = r.centre_world = sum / double(idx.size());
        r.extent = ext;
        r.peak_c = peak;
        r.mean_c = float(mean);
        r.points = int(idx.size());
        reject(rule, r, lo, hi);
      }
      continue;
    }
    std::sort(stamps.begin(), stamps.end());
    stamps.erase(std::unique(stamps.begin(), stamps.end()), stamps.end());
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    Victim v;
    v.thermal_frame_ids = std::move(frames);
    v.centroid_world = sum / double(idx.size());
    v.extent = ext;
    v.peak_c = peak;
    v.mean_c = float(mean);
    v.points = int(idx.size());
    v.seen_stamps_us = std::move(stamps);
    estimateBody(v, lo, hi, sweeps, boxes, cfg);
    // A small hot cluster counts if its estimated body is at least half the smallest stature long
    // (every posture of a person of min_stature_m shows that much to the laser; a cup's or a
    // hand's body is the thing itself).
    if (small && !(v.body_estimated && v.length_m >= 0.5 * cfg.body.model.min_stature_m)) {
      reject("min_extent", v, lo, hi);
      continue;
    }
    if (const char* why = bodyRejection(v, cfg)) {
      reject(why, v, lo, hi);
      continue;
    }
    cands.push_back({std::move(v), lo, hi});
  }
  // Hot clusters of one body (legs apart from the torso, a part seen again from elsewhere): a
  // cluster whose hot box touches another's body box joins it (largest first) if their hot
  // points together stay of human size; the body is then estimated again from both.
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    if (a.v.points != b.v.points) return a.v.points > b.v.points;
    return a.v.centroid_world.x() < b.v.centroid_world.x();
  });
  auto touches = [&](const Eigen::Vector3d& alo, const Eigen::Vector3d& ahi, const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi) {
    const double m = cfg.body.grow_radius_m;
    return ((alo.array() - m) <= bhi.array()).all() && ((blo.array() - m) <= ahi.array()).all();
  };
  std::vector<Candidate> kept;
  for (auto& c : cands) {
    bool merged = false;
    if (cfg.body.enabled)
      for (auto& k : kept) {
        if (!(touches(c.lo, c.hi, k.v.body_min, k.v.body_max) || touches(k.lo, k.hi, c.v.body_min, c.v.body_max))) continue;
        const Eigen::Vector3d lo = k.lo.cwiseMin(c.lo), hi = k.hi.cwiseMax(c.hi), ext = hi - lo;
        if (ext.head<2>().maxCoeff() > cfg.max_extent_m || ext.z() > cfg.max_height_m) continue;
        Victim& a = k.v;
        const Victim& b = c.v;
        const double wa = a.points, wb = b.points;
        a.centroid_world = (wa * a.centroid_world + wb * b.centroid_world) / (wa + wb);
        a.mean_c = float((wa * a.mean_c + wb * b.mean_c) / (wa + wb));
        a.peak_c = std::max(a.peak_c, b.peak_c);
        a.points += b.points;
        a.seen_stamps_us.insert(a.seen_stamps_us.end(), b.seen_stamps_us.begin(), b.seen_stamps_us.end());
        std::sort(a.seen_stamps_us.begin(), a.seen_stamps_us.end());
        a.seen_stamps_us.erase(std::unique(a.seen_stamps_us.begin(), a.seen_stamps_us.end()), a.seen_stamps_us.end());
        a.thermal_frame_ids.insert(a.thermal_frame_ids.end(), b.thermal_frame_ids.begin(), b.thermal_frame_ids.end());
        std::sort(a.thermal_frame_ids.begin(), a.thermal_frame_ids.end());
        a.thermal_frame_ids.erase(std::unique(a.thermal_frame_ids.begin(), a.thermal_frame_ids.end()), a.thermal_frame_ids.end());
        a.extent = ext;
        k.lo = lo;
        k.hi = hi;
        estimateBody(a, lo, hi, sweeps, boxes, cfg);
        merged = true;
        break;
      }
    if (!merged) kept.push_back(std::move(c));
  }
  // Consistency: the points with a valid temperature in each victim's hot voxels, all sweeps.
  if (!kept.empty()) {
    const double vc = 0.06;
    auto vkey = [&](double x, double y, double z) {
      return key(int64_t(std::floor(x / vc)), int64_t(std::floor(y / vc)), int64_t(std::floor(z / vc)));
    };
    std::unordered_map<uint64_t, std::vector<int>> owners;  // voxel -> kept victims
    for (size_t k = 0; k < kept.size(); ++k) {
      std::unordered_set<uint64_t> mine;
      for (const auto& p : pts)
        if (p.x >= kept[k].lo.x() - 1e-4 && p.y >= kept[k].lo.y() - 1e-4 && p.z >= kept[k].lo.z() - 1e-4 &&
            p.x <= kept[k].hi.x() + 1e-4 && p.y <= kept[k].hi.y() + 1e-4 && p.z <= kept[k].hi.z() + 1e-4)
          mine.insert(vkey(p.x, p.y, p.z));
      for (uint64_t m : mine) owners[m].push_back(int(k));
    }
    // Warm: not confidently cold (the body's cold rule): clothes at the threshold read on either
    // side of it from view to view, a mis-registered patch reads the room's temperature.
    const double not_cold_c = cfg.min_hot_c - cfg.body.cold_margin_c;
    std::vector<int> warm(kept.size(), 0), seen(kept.size(), 0);
    for (const FusedCloud* c : sweeps)
      for (size_t i = 0; i < c->size(); ++i) {
        if (!(c->flags[i] & FlagTemperature) || !std::isfinite(c->temperature_c[i])) continue;
        auto it = owners.find(vkey(c->xyz_world[3 * i], c->xyz_world[3 * i + 1], c->xyz_world[3 * i + 2]));
        if (it == owners.end()) continue;
        for (int k : it->second) {
          ++seen[size_t(k)];
          warm[size_t(k)] += c->temperature_c[i] >= not_cold_c;
        }
      }
    for (size_t k = 0; k < kept.size(); ++k) {
      kept[k].v.hot.observations = seen[k];
      kept[k].v.hot.consistency = seen[k] ? double(warm[k]) / double(seen[k]) : 0.0;
    }
    if (cfg.min_hot_consistency > 0) {
      std::vector<Candidate> consistent;
      for (auto& k : kept)
        if (k.v.hot.consistency >= cfg.min_hot_consistency) consistent.push_back(std::move(k));
        else reject("inconsistent", k.v, k.lo, k.hi);
      kept = std::move(consistent);
    }
  }
  std::vector<Victim> out;
  for (auto& k : kept) out.push_back(std::move(k.v));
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

FusedCloud victimEvidence(const FusedCloud& sweep, const VictimConfig& cfg) {
  cfg.validate();
  sweep.validate();
  // 2D cells of side m holding a hot point; a point is kept if its cell is within the margin.
  const double margin = cfg.body.search_m + 0.3, m = 0.25;
  const int reach = int(std::ceil(margin / m));
  std::unordered_set<uint64_t> hot;
  for (size_t i = 0; i < sweep.size(); ++i)
    if ((sweep.flags[i] & FlagHot) && (sweep.flags[i] & FlagTemperature) && sweep.temperature_c[i] >= cfg.min_hot_c)
      hot.insert(cellKey(int64_t(std::floor(sweep.xyz_world[3 * i] / m)), int64_t(std::floor(sweep.xyz_world[3 * i + 1] / m))));
  std::unordered_set<uint64_t> near;
  for (uint64_t k : hot) {
    auto sx = [](uint64_t v) { return int64_t(v & 0x1FFFFF) - ((v & 0x100000) ? 0x200000 : 0); };
    const int64_t i = sx(k), j = sx(k >> 21);
    for (int di = -reach; di <= reach; ++di)
      for (int dj = -reach; dj <= reach; ++dj) near.insert(cellKey(i + di, j + dj));
  }
  FusedCloud out;
  out.sweep_id = sweep.sweep_id;
  out.start_us = sweep.start_us;
  out.end_us = sweep.end_us;
  out.T_world_robot_start = sweep.T_world_robot_start;
  out.T_world_robot_end = sweep.T_world_robot_end;
  out.hot_threshold_c = sweep.hot_threshold_c;
  std::vector<size_t> keep;
  for (size_t i = 0; i < sweep.size(); ++i)
    if (near.count(cellKey(int64_t(std::floor(sweep.xyz_world[3 * i] / m)), int64_t(std::floor(sweep.xyz_world[3 * i + 1] / m)))))
      keep.push_back(i);
  out.resize(keep.size());
  for (size_t k = 0; k < keep.size(); ++k) {
    const size_t i = keep[k];
    for (int a = 0; a < 3; ++a) {
      out.xyz_world[3 * k + a] = sweep.xyz_world[3 * i + a];
      out.xyz_sensor[3 * k + a] = sweep.xyz_sensor[3 * i + a];
    }
    out.temperature_c[k] = sweep.temperature_c[i];
    out.flags[k] = sweep.flags[i];
    out.stamps_us[k] = sweep.stamps_us[i];
    out.thermal_frame_ids[k] = sweep.thermal_frame_ids[i];
  }
  return out;
}

void transformWorld(FusedCloud& cloud, const Isometry3d& T) {
  cloud.validate();
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (size_t i = 0; i < cloud.size(); ++i) {
    Eigen::Map<Eigen::Vector3f> p(&cloud.xyz_world[3 * i]);
    p = R * p + t;
  }
  cloud.T_world_robot_start = T * cloud.T_world_robot_start;
  cloud.T_world_robot_end = T * cloud.T_world_robot_end;
}

}  // namespace rc::fusion
