#include <rc/fusion/thermal_coverage.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

namespace rc::fusion {

void ThermalCoverageConfig::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(std::string("ThermalCoverageConfig.") + name + " must be > 0");
  };
  positive(cell_m, "cell_m");
  positive(max_range_m, "max_range_m");
  positive(depth_bin_rad, "depth_bin_rad");
  if (!(max_incidence_rad > 0 && max_incidence_rad <= M_PI / 2))
    throw InvalidInput("ThermalCoverageConfig.max_incidence_rad must be in (0, pi/2]");
  if (!(hfov_rad > 0 && hfov_rad < M_PI)) throw InvalidInput("ThermalCoverageConfig.hfov_rad must be in (0, pi)");
  if (!(vfov_rad > 0 && vfov_rad < M_PI)) throw InvalidInput("ThermalCoverageConfig.vfov_rad must be in (0, pi)");
  if (!(std::fabs(tilt_rad) < M_PI / 2)) throw InvalidInput("ThermalCoverageConfig.tilt_rad must be in (-pi/2, pi/2)");
  if (!(pan_min_rad <= pan_max_rad) || !(pan_min_rad >= -M_PI) || !(pan_max_rad <= M_PI))
    throw InvalidInput("ThermalCoverageConfig.pan_min_rad/pan_max_rad must satisfy -pi <= min <= max <= pi");
  if (!camera_offset_m.allFinite()) throw InvalidInput("ThermalCoverageConfig.camera_offset_m must be finite");
  if (!(occlusion_abs_m >= 0) || !(occlusion_rel >= 0))
    throw InvalidInput("ThermalCoverageConfig.occlusion_abs_m and occlusion_rel must be >= 0");
  if (!(seen_fraction > 0 && seen_fraction <= 1))
    throw InvalidInput("ThermalCoverageConfig.seen_fraction must be in (0, 1]");
  if (!(min_step_m >= 0) || !(min_turn_rad >= 0))
    throw InvalidInput("ThermalCoverageConfig.min_step_m and min_turn_rad must be >= 0");
}

void setThermalCamera(ThermalCoverageConfig& cfg, const rc::geometry::ThermalMount& mount) {
  const auto& cam = mount.camera;
  // Fields of view across the image's two axes (pinhole: the same focal length on both).
  const double f_px = 0.5 * cam.width / std::tan(0.5 * cam.hfov_rad);
  const double fov_w = cam.hfov_rad, fov_h = 2 * std::atan(0.5 * cam.height / f_px);
  // A portrait camera has its width along the pan axis.
  cfg.hfov_rad = cam.portrait ? fov_h : fov_w;
  cfg.vfov_rad = cam.portrait ? fov_w : fov_h;
  cfg.pan_min_rad = mount.pan_min_rad;
  cfg.pan_max_rad = mount.pan_max_rad;
  cfg.camera_offset_m = cam.T_robot_body.translation();
  const Eigen::Vector3d forward = cam.T_robot_body.linear().col(0);
  cfg.tilt_rad = std::atan2(forward.z(), std::hypot(forward.x(), forward.y()));
  cfg.validate();
}

namespace {

struct CellKey {
  int32_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    return size_t(uint64_t(uint32_t(k.x)) * 73856093u ^ uint64_t(uint32_t(k.y)) * 19349663u ^
                  uint64_t(uint32_t(k.z)) * 83492791u);
  }
};

struct Cell {
  CellKey key;
  size_t count = 0, with_temperature = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  Eigen::Vector3d centroid, normal;
  bool has_normal = false;
};

}  // namespace

ThermalCoverageResult thermalCoverage(const std::vector<float>& xyz, const std::vector<float>& temperature_c,
                                      const std::vector<Isometry3d>& T_world_pan, const ThermalCoverageConfig& cfg) {
  cfg.validate();
  if (xyz.size() % 3 != 0) throw InvalidInput("thermalCoverage: xyz must hold 3 floats per point");
  const size_t n = xyz.size() / 3;
  if (temperature_c.size() != n)
    throw InvalidInput("thermalCoverage: temperature_c has " + std::to_string(temperature_c.size()) +
                       " values for " + std::to_string(n) + " points");
  ThermalCoverageResult res;
  res.points = n;
  res.point_class.assign(n, 0);

  // Cells and their sums.
  std::unordered_map<CellKey, size_t, CellHash> index;
  std::vector<Cell> cells;
  std::vector<int64_t> cell_of(n, -1);
  const double inv = 1.0 / cfg.cell_m;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (!p.allFinite()) continue;
    const bool warm = std::isfinite(temperature_c[i]);
    res.points_with_temperature += warm;
    const CellKey k{int32_t(std::floor(p.x() * inv)), int32_t(std::floor(p.y() * inv)), int32_t(std::floor(p.z() * inv))};
    auto [it, inserted] = index.try_emplace(k, cells.size());
    if (inserted) {
      cells.emplace_back();
      cells.back().key = k;
    }
    Cell& c = cells[it->second];
    ++c.count;
    c.with_temperature += warm;
    c.sum += p;
    c.outer += p * p.transpose();
    cell_of[i] = int64_t(it->second);
  }
  res.cells = cells.size();

  // Centroids, and normals from the 3 x 3 x 3 block around each cell.
  for (auto& c : cells) {
    c.centroid = c.sum / double(c.count);
    size_t m = 0;
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d o = Eigen::Matrix3d::Zero();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = index.find({c.key.x + dx, c.key.y + dy, c.key.z + dz});
          if (it == index.end()) continue;
          const Cell& d = cells[it->second];
          m += d.count;
          s += d.sum;
          o += d.outer;
        }
    if (m < 3) continue;
    const Eigen::Vector3d mean = s / double(m);
    const Eigen::Matrix3d cov = o / double(m) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    if (eig.info() != Eigen::Success) continue;
    c.normal = eig.eigenvectors().col(0);  // smallest eigenvalue first
    c.has_normal = c.normal.allFinite();
  }

  // Viewpoints, near-duplicates skipped.
  std::vector<Isometry3d> views;
  for (const auto& T : T_world_pan) {
    if (!T.matrix().allFinite()) throw InvalidInput("thermalCoverage: a viewpoint is not finite");
    if (!views.empty()) {
      const Isometry3d& b = views.back();
      const double step = (T.translation() - b.translation()).norm();
      const double turn = Eigen::AngleAxisd(b.linear().transpose() * T.linear()).angle();
      if (step < cfg.min_step_m && turn < cfg.min_turn_rad) continue;
    }
    views.push_back(T);
  }
  res.viewpoints_used = views.size();

  // The spherical depth buffer (azimuth x elevation about the camera's height on the pan axis).
  const int n_az = int(std::ceil(2 * M_PI / cfg.depth_bin_rad));
  const int n_el = int(std::ceil(M_PI / cfg.depth_bin_rad)) + 1;
  std::vector<float> depth(size_t(n_az) * n_el);
  auto bin_az = [&](double a) { return int(std::floor((a + M_PI) / cfg.depth_bin_rad)) % n_az; };
  auto bin_el = [&](double e) { return std::clamp(int(std::floor((e + M_PI / 2) / cfg.depth_bin_rad)), 0, n_el - 1); };
  const double tan_h = std::tan(cfg.hfov_rad / 2), tan_v = std::tan(cfg.vfov_rad / 2);
  const double cos_inc = std::cos(cfg.max_incidence_rad);
  const double ct = std::cos(cfg.tilt_rad), st = std::sin(cfg.tilt_rad);
  const double reach2 = (cfg.max_range_m + cfg.camera_offset_m.norm() + cfg.cell_m) *
                        (cfg.max_range_m + cfg.camera_offset_m.norm() + cfg.cell_m);
  const Eigen::Vector3d axis_point(0, 0, cfg.camera_offset_m.z());
  std::vector<char> reachable(cells.size(), 0);
  std::vector<size_t> near;
  std::vector<Eigen::Vector3d> local;
  // The cells' centroids in buckets of `bucket` metres (world frame): a view looks only at the
  // buckets overlapping the cube around its pan axis point that holds the reach sphere (plus a
  // margin for rounding), then keeps exactly the cells within reach as before, in index order.
  const double reach = std::sqrt(reach2), bucket = std::max(1.0, 0.5 * reach), inv_bucket = 1.0 / bucket;
  std::unordered_map<CellKey, std::vector<size_t>, CellHash> buckets;
  auto bucketOf = [&](double v) { return int32_t(std::floor(v * inv_bucket)); };
  for (size_t k = 0; k < cells.size(); ++k) {
    const Eigen::Vector3d& c = cells[k].centroid;
    buckets[{bucketOf(c.x()), bucketOf(c.y()), bucketOf(c.z())}].push_back(k);
  }
  std::vector<size_t> candidates;
  for (const auto& T : views) {
    const Isometry3d T_pan_world = T.inverse();
    near.clear();
    local.clear();
    candidates.clear();
    const Eigen::Vector3d centre = T * axis_point;
    const double span = reach + 1e-3 * (1.0 + reach + centre.cwiseAbs().maxCoeff());
    const CellKey lo{bucketOf(centre.x() - span), bucketOf(centre.y() - span), bucketOf(centre.z() - span)};
    const CellKey hi{bucketOf(centre.x() + span), bucketOf(centre.y() + span), bucketOf(centre.z() + span)};
    for (int32_t bx = lo.x; bx <= hi.x; ++bx)
      for (int32_t by = lo.y; by <= hi.y; ++by)
        for (int32_t bz = lo.z; bz <= hi.z; ++bz) {
          const auto it = buckets.find({bx, by, bz});
          if (it != buckets.end()) candidates.insert(candidates.end(), it->second.begin(), it->second.end());
        }
    std::sort(candidates.begin(), candidates.end());
    for (const size_t k : candidates) {
      const Eigen::Vector3d p = T_pan_world * cells[k].centroid;
      if ((p - axis_point).squaredNorm() > reach2) continue;
      near.push_back(k);
      local.push_back(p);
    }
    // Pass 1: every nearby cell lowers the depth of the bins its disc covers.
    std::fill(depth.begin(), depth.end(), INFINITY);
    for (size_t j = 0; j < near.size(); ++j) {
      const Eigen::Vector3d d = local[j] - axis_point;
      const double r = d.norm();
      if (r < 1e-6) continue;
      const double az = std::atan2(d.y(), d.x()), el = std::asin(std::clamp(d.z() / r, -1.0, 1.0));
      const double ang = std::atan2(0.75 * cfg.cell_m, r);
      const int rb = int(std::ceil(ang / cfg.depth_bin_rad));
      const int ra = int(std::ceil(ang / std::max(std::cos(el), 0.05) / cfg.depth_bin_rad));
      const int a0 = bin_az(az), e0 = bin_el(el);
      // The azimuth bins a0 - ra .. a0 + ra, wrapped round (stepped, not divided per bin; a disc
      // that wraps round the whole row covers each bin once: the minimum is the same).
      const int a_first = 2 * ra + 1 >= n_az ? 0 : ((a0 - ra) % n_az + n_az) % n_az;
      const int a_count = std::min(2 * ra + 1, n_az);
      const float rf = float(r);
      for (int de = -rb; de <= rb; ++de) {
        const int e = e0 + de;
        if (e < 0 || e >= n_el) continue;
        float* row = depth.data() + size_t(e) * n_az;
        int a = a_first;
        for (int k = 0; k < a_count; ++k) {
          row[a] = std::min(row[a], rf);
          if (++a == n_az) a = 0;
        }
      }
    }
    // Pass 2: the cells the camera could see from here, at the pan nearest their azimuth.
    const Eigen::Matrix3d R_pan_world = T_pan_world.linear();
    for (size_t j = 0; j < near.size(); ++j) {
      const size_t k = near[j];
      if (reachable[k]) continue;
      const Eigen::Vector3d& p = local[j];
      const double q = std::clamp(std::atan2(p.y(), p.x()), cfg.pan_min_rad, cfg.pan_max_rad);
      const double cq = std::cos(q), sq = std::sin(q);
      // Into the turned pan frame (x along the pan direction), then from the camera centre.
      const Eigen::Vector3d pt(cq * p.x() + sq * p.y(), -sq * p.x() + cq * p.y(), p.z());
      const Eigen::Vector3d v = pt - cfg.camera_offset_m;
      const double range = v.norm();
      if (range > cfg.max_range_m || range < 1e-6) continue;
      const double fwd = ct * v.x() + st * v.z(), up = -st * v.x() + ct * v.z(), left = v.y();
      if (fwd <= 0 || std::fabs(left) > tan_h * fwd || std::fabs(up) > tan_v * fwd) continue;
      const Cell& c = cells[k];
      if (c.has_normal) {
        // The view ray in the pan frame at pan 0: rotate v back by q.
        const Eigen::Vector3d ray(cq * v.x() - sq * v.y(), sq * v.x() + cq * v.y(), v.z());
        const Eigen::Vector3d n_local = R_pan_world * c.normal;
        if (std::fabs(n_local.dot(ray)) < cos_inc * range) continue;
      }
      const Eigen::Vector3d d = p - axis_point;
      const double r = d.norm();
      const double az = std::atan2(d.y(), d.x()), el = std::asin(std::clamp(d.z() / r, -1.0, 1.0));
      const float nearest = depth[size_t(bin_el(el)) * n_az + size_t(bin_az(az))];
      if (r > nearest + cfg.occlusion_abs_m + cfg.occlusion_rel * r) continue;
      reachable[k] = 1;
    }
  }

  std::vector<char> seen(cells.size(), 0);
  for (size_t k = 0; k < cells.size(); ++k) {
    seen[k] = double(cells[k].with_temperature) >= cfg.seen_fraction * double(cells[k].count);
    res.seen_cells += seen[k];
    if (reachable[k]) {
      ++res.reachable_cells;
      res.reachable_seen_cells += seen[k];
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const int64_t k = cell_of[i];
    if (k >= 0 && reachable[size_t(k)]) res.point_class[i] = seen[size_t(k)] ? 1 : 2;
  }
  return res;
}

}  // namespace rc::fusion
