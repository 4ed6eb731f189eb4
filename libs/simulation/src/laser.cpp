#include <algorithm>
#include <array>
#include <cmath>
#include <rc/simulation/laser.hpp>
#include <stdexcept>

namespace rc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxSubRays = 64;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A standard normal variate that depends only on (seed, stamp, beam): Box-Muller on two
// uniforms from a counter-based hash.
double gaussian(std::uint64_t seed, std::int64_t stamp_us, int beam) {
  const std::uint64_t h1 =
      splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(stamp_us) ^
                                   splitmix64(static_cast<std::uint64_t>(beam) + 0x5151ULL)));
  const std::uint64_t h2 = splitmix64(h1);
  const double u1 = (static_cast<double>(h1 >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  const double u2 = static_cast<double>(h2 >> 11) * 0x1.0p-53;          // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("LaserModel." + field + " " + why);
}

}  // namespace

std::int64_t LaserModel::beamOffsetUs(int i) const {
  return static_cast<std::int64_t>(std::llround(i * beam_time_s * 1e6));
}

void LaserModel::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (beams < 1 || beams > 1000000) bad("beams", "must be in [1, 1e6]");
  if (!finite(angle_min_rad)) bad("angle_min_rad", "must be finite");
  if (!(angle_step_rad > 0) || !finite(angle_step_rad)) bad("angle_step_rad", "must be > 0");
  if (!(line_period_s > 0) || !finite(line_period_s)) bad("line_period_s", "must be > 0");
  if (!(beam_time_s >= 0) || !finite(beam_time_s)) bad("beam_time_s", "must be >= 0");
  if ((beams - 1) * beam_time_s > line_period_s)
    bad("beam_time_s", "is too long: the beams of one line would outlast line_period_s");
  if (!(range_min_m >= 0) || !finite(range_min_m)) bad("range_min_m", "must be >= 0");
  if (!(range_max_m > range_min_m) || !finite(range_max_m))
    bad("range_max_m", "must be > range_min_m");
  if (!(range_noise_sigma_m >= 0) || !finite(range_noise_sigma_m))
    bad("range_noise_sigma_m", "must be >= 0");
  if (!(divergence_rad >= 0 && divergence_rad <= 0.2))
    bad("divergence_rad", "must be in [0, 0.2] rad");
  if (sub_rays < 1 || sub_rays > kMaxSubRays) bad("sub_rays", "must be in [1, 64]");
  if (!(mixing_max_gap_m >= 0) || !finite(mixing_max_gap_m))
    bad("mixing_max_gap_m", "must be >= 0");
  if (!(detection_threshold_m2 >= 0) || !finite(detection_threshold_m2))
    bad("detection_threshold_m2", "must be >= 0");
  if (!(intensity_scale >= 0) || !finite(intensity_scale)) bad("intensity_scale", "must be >= 0");
  if (!(intensity_ref_range_m > 0) || !finite(intensity_ref_range_m))
    bad("intensity_ref_range_m", "must be > 0");
  if (pose_samples < 0 || pose_samples >= beams) bad("pose_samples", "must be in [0, beams - 1]");
}

SimulatedLaser::SimulatedLaser(std::shared_ptr<const Scene> scene, LaserModel model)
    : scene_(std::move(scene)), model_(std::move(model)) {
  if (!scene_) throw std::invalid_argument("SimulatedLaser: scene is null");
  model_.validate();
  const int n = (model_.divergence_rad > 0) ? model_.sub_rays : 1;
  // Equal-area (Vogel) spiral over the spot: sub-ray k at angular radius R*sqrt((k+0.5)/n).
  const double R = 0.5 * model_.divergence_rad, golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    if (n == 1) {
      offsets_.emplace_back(0.0, 0.0);
      break;
    }
    const double rho = std::tan(R * std::sqrt((k + 0.5) / n)), phi = k * golden;
    offsets_.emplace_back(rho * std::cos(phi), rho * std::sin(phi));
  }
  for (int i = 0; i < model_.beams; ++i) {
    cos_b_.push_back(std::cos(model_.beamAngle(i)));
    sin_b_.push_back(std::sin(model_.beamAngle(i)));
  }
  // Every sub-ray's unit direction in the laser frame, once (measure() would recompute each per beam).
  const int subs = static_cast<int>(offsets_.size());
  directions_.reserve(static_cast<std::size_t>(model_.beams) * subs);
  for (int i = 0; i < model_.beams; ++i)
    for (int k = 0; k < subs; ++k) directions_.push_back(subRayDirection(i, k));
}

Eigen::Vector3d SimulatedLaser::subRayDirection(int i, int k) const {
  const double c = cos_b_.at(i), s = sin_b_.at(i);
  const Eigen::Vector2d& o = offsets_.at(k);
  // Beam axis, plus offsets along the in-plane normal (-s, c, 0) and the plane normal z.
  return Eigen::Vector3d(c - o.x() * s, s + o.x() * c, o.y()).normalized();
}

BeamReturn SimulatedLaser::measure(const rc::geometry::Isometry3d& T_world_laser, int i,
                                   std::int64_t stamp_us) const {
  struct Sub {
    double r, e, e_int;
    int prim;
  };
  std::array<Sub, kMaxSubRays> subs;
  int count = 0;
  const Eigen::Vector3d o = T_world_laser.translation();
  const Eigen::Matrix3d R = T_world_laser.linear();
  const double w = 1.0 / static_cast<double>(offsets_.size());
  const double t_max = model_.range_max_m + model_.mixing_max_gap_m;
  const double rref2 = model_.intensity_ref_range_m * model_.intensity_ref_range_m;
  const auto& materials = scene_->materials();
  const Eigen::Vector3d* dirs = directions_.data() + static_cast<std::size_t>(i) * offsets_.size();
  for (int k = 0; k < static_cast<int>(offsets_.size()); ++k) {
    const Eigen::Vector3d d = R * dirs[k];
    const auto hit = scene_->cast(o, d, t_max);
    if (!hit) continue;
    const double cos_inc = std::max(0.0, -hit->normal.dot(d));
    const double rho = materials[hit->material].reflectivity;
    const double r = hit->distance, r2 = std::max(r * r, 1e-6);
    const double e = w * rho * cos_inc / r2;
    if (!(e > 0)) continue;  // black or grazing: nothing comes back
    subs[count++] = {r, e, w * rho * cos_inc * std::min(1.0, rref2 / r2), hit->primitive};
  }
  BeamReturn out;
  if (count == 0) return out;
  std::sort(subs.begin(), subs.begin() + count,
            [](const Sub& a, const Sub& b) { return a.r < b.r; });
  // Split into echoes at depth gaps; keep the one with the most energy (and all of them, for
  // the echo list).
  struct Cluster {
    double e, er, ei;
  };
  std::array<Cluster, kMaxSubRays> clusters;
  int nclusters = 0, best_cluster = 0;
  double best_e = -1, best_er = 0, best_ei = 0;
  int best_first = 0, best_last = 0;
  for (int a = 0; a < count;) {
    int b = a;
    double e = subs[a].e, er = subs[a].e * subs[a].r, ei = subs[a].e_int;
    while (b + 1 < count && subs[b + 1].r - subs[b].r <= model_.mixing_max_gap_m) {
      ++b;
      e += subs[b].e;
      er += subs[b].e * subs[b].r;
      ei += subs[b].e_int;
    }
    if (e > best_e) {
      best_e = e;
      best_er = er;
      best_ei = ei;
      best_first = a;
      best_last = b;
      best_cluster = nclusters;
    }
    clusters[nclusters++] = {e, er, ei};
    a = b + 1;
  }
  const double r = best_er / best_e;
  // Echoes (in range order already): those that pass the detection test, nearest first.
  const bool primary_valid =
      !(best_e < model_.detection_threshold_m2 || r < model_.range_min_m || r > model_.range_max_m);
  auto detected = [&](const Cluster& c) {
    const double rc = c.er / c.e;
    return !(c.e < model_.detection_threshold_m2 || rc < model_.range_min_m || rc > model_.range_max_m);
  };
  double primary_noisy = 0;
  if (primary_valid) {
    primary_noisy = r;
    if (model_.range_noise_sigma_m > 0)
      primary_noisy += model_.range_noise_sigma_m * gaussian(model_.seed, stamp_us, i);
  }
  for (int c = 0; c < nclusters && out.echoes < LaserModel::kMaxEchoes; ++c) {
    if (!detected(clusters[c])) continue;
    const double rc = clusters[c].er / clusters[c].e;
    double noisy = rc;
    if (c == best_cluster) {
      noisy = primary_noisy;
    } else if (model_.range_noise_sigma_m > 0) {
      // Its own generator (echo index folded into the seed): the primary's noise is unchanged.
      noisy += model_.range_noise_sigma_m *
               gaussian(splitmix64(model_.seed + 0xEC40ULL * static_cast<std::uint64_t>(c + 1)), stamp_us, i);
    }
    out.echo_noiseless_range_m[out.echoes] = rc;
    out.echo_range_m[out.echoes] = static_cast<float>(std::max(noisy, model_.range_min_m));
    out.echo_intensity[out.echoes] = static_cast<float>(model_.intensity_scale * clusters[c].ei);
    ++out.echoes;
  }
  if (!primary_valid) return out;
  int strongest = best_first;
  bool mixed = false;
  for (int k = best_first; k <= best_last; ++k) {
    if (subs[k].e > subs[strongest].e) strongest = k;
    if (subs[k].prim != subs[best_first].prim) mixed = true;
  }
  out.noiseless_range_m = r;
  out.mixed = mixed;
  out.primitive = subs[strongest].prim;
  out.intensity = static_cast<float>(model_.intensity_scale * best_ei);
  out.range_m = static_cast<float>(std::max(primary_noisy, model_.range_min_m));
  return out;
}

BeamReturn SimulatedLaser::beam(const rc::geometry::Isometry3d& T_world_laser, int i,
                                std::int64_t stamp_us) const {
  if (i < 0 || i >= model_.beams)
    throw std::invalid_argument("SimulatedLaser::beam: index out of range");
  return measure(T_world_laser, i, stamp_us);
}

void SimulatedLaser::scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at, float* ranges_m,
                          float* intensities) const {
  scan(stamp_us, T_world_laser_at, ranges_m, intensities, EchoBuffers{});
}

void SimulatedLaser::scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at, float* ranges_m,
                          float* intensities, const EchoBuffers& echoes) const {
  const int n = model_.beams;
  const int K = model_.pose_samples;
  std::vector<rc::geometry::Isometry3d> samples;
  std::vector<int> at;
  if (K > 0) {
    for (int k = 0; k <= K; ++k) {
      at.push_back(static_cast<int>(std::llround(static_cast<double>(k) * (n - 1) / K)));
      samples.push_back(T_world_laser_at(stamp_us + model_.beamOffsetUs(at.back())));
    }
  }
  int seg = 0;
  for (int i = 0; i < n; ++i) {
    rc::geometry::Isometry3d T;
    if (K == 0) {
      T = T_world_laser_at(stamp_us + model_.beamOffsetUs(i));
    } else {
      while (seg + 1 < K && i > at[seg + 1]) ++seg;
      const double span = at[seg + 1] - at[seg];
      T = rc::geometry::interpolate(samples[seg], samples[seg + 1],
                                    span > 0 ? (i - at[seg]) / span : 0.0);
    }
    const BeamReturn b = measure(T, i, stamp_us);
    ranges_m[i] = b.range_m;
    if (intensities) intensities[i] = b.intensity;
    if (echoes.counts) {
      constexpr int E = LaserModel::kMaxEchoes;
      echoes.counts[i] = static_cast<std::uint8_t>(b.echoes);
      for (int e = 0; e < E; ++e) {
        echoes.ranges_m[size_t(i) * E + e] = b.echo_range_m[e];
        if (echoes.intensities) echoes.intensities[size_t(i) * E + e] = b.echo_intensity[e];
      }
    }
  }
}

void SimulatedLaser::scan(std::int64_t stamp_us, const rc::geometry::Isometry3d& T_world_laser,
                          float* ranges_m, float* intensities) const {
  for (int i = 0; i < model_.beams; ++i) {
    const BeamReturn b = measure(T_world_laser, i, stamp_us);
    ranges_m[i] = b.range_m;
    if (intensities) intensities[i] = b.intensity;
  }
}

ScanResult SimulatedLaser::scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at) const {
  ScanResult r;
  r.stamp_us = stamp_us;
  r.ranges_m.resize(model_.beams);
  r.intensities.resize(model_.beams);
  scan(stamp_us, T_world_laser_at, r.ranges_m.data(), r.intensities.data());
  return r;
}

}  // namespace rc::sim
