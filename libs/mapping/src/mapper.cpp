#include <rc/mapping/mapper.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rc::mapping {

const char* modeName(MapperMode m) {
  switch (m) {
    case MapperMode::Icp: return "icp";
    case MapperMode::Odometry: return "odometry";
    case MapperMode::IcpOdometry: return "icp_odometry";
    case MapperMode::IcpOdometryLoop: return "icp_odometry_loop";
  }
  return "?";
}

MapperMode parseMode(const std::string& s) {
  if (s == "icp") return MapperMode::Icp;
  if (s == "odometry") return MapperMode::Odometry;
  if (s == "icp_odometry") return MapperMode::IcpOdometry;
  if (s == "icp_odometry_loop") return MapperMode::IcpOdometryLoop;
  throw std::invalid_argument("mode must be icp, odometry, icp_odometry or icp_odometry_loop, got '" + s + "'");
}

void RegistrationSettings::validate() const {
  if (method != "p2p" && method != "p2plane" && method != "gicp" && method != "thermo")
    throw std::invalid_argument("registration method must be p2p, p2plane, gicp or thermo, got '" + method + "'");
  if (!(voxel_m > 0)) throw std::invalid_argument("registration voxel must be > 0 m");
  if (adaptive_gate ? !(max_correspondence_m >= 0) : !(max_correspondence_m > 0))
    throw std::invalid_argument(std::string("max_correspondence_m must be ") + (adaptive_gate ? ">= 0 (0: from the data)" : "> 0 with a staged gate"));
  if (!(coarse_correspondence_m > 0) || !(coarse_correspondence_m >= max_correspondence_m))
    throw std::invalid_argument("coarse_correspondence_m must be > 0 and >= max_correspondence_m");
  if (!(inlier_distance_m > 0)) throw std::invalid_argument("inlier distance must be > 0 m");
  if (max_iterations < 1 || threads < 1) throw std::invalid_argument("iterations and threads must be >= 1");
}

void OdometryMotionModel::validate() const {
  for (double v : {xy_per_m, xy_min_m, yaw_per_rad, yaw_per_m, yaw_min_rad, z_m, roll_pitch_rad})
    if (!(v >= 0) || !std::isfinite(v)) throw std::invalid_argument("odometry motion model: sigmas must be finite and >= 0");
  if (!(xy_min_m > 0) || !(yaw_min_rad > 0) || !(z_m > 0) || !(roll_pitch_rad > 0))
    throw std::invalid_argument("odometry motion model: the minimum sigmas must be > 0");
}

Matrix6d OdometryMotionModel::covariance(const Eigen::Isometry3d& D) const {
  const double d = D.translation().head<2>().norm();
  const double a = Eigen::AngleAxisd(D.linear()).angle();
  const double s_xy = xy_min_m + xy_per_m * d;
  const double s_yaw = yaw_min_rad + yaw_per_rad * a + yaw_per_m * d;
  Vector6d var;
  var << s_xy * s_xy, s_xy * s_xy, z_m * z_m, roll_pitch_rad * roll_pitch_rad, roll_pitch_rad * roll_pitch_rad, s_yaw * s_yaw;
  return var.asDiagonal();
}

void DeskewConfig::validate() const {
  if (!(slice_s > 0) || !std::isfinite(slice_s)) throw std::invalid_argument("deskew.slice_s must be > 0 s");
  if (min_slice_points < 10) throw std::invalid_argument("deskew.min_slice_points must be >= 10");
  if (!(prior_translation_m > 0) || !std::isfinite(prior_translation_m)) throw std::invalid_argument("deskew.prior_translation_m must be > 0");
  if (!(max_slice_correction_m > 0)) throw std::invalid_argument("deskew.max_slice_correction_m must be > 0");
  if (!(min_rmse_gain >= 0 && min_rmse_gain < 1)) throw std::invalid_argument("deskew.min_rmse_gain must be in [0, 1)");
  if (!(min_motion_m >= 0) || !(min_turn_rad >= 0)) throw std::invalid_argument("deskew.min_motion_m and min_turn_rad must be >= 0");
  if (!(trigger_rmse_ratio >= 0) || !std::isfinite(trigger_rmse_ratio)) throw std::invalid_argument("deskew.trigger_rmse_ratio must be >= 0");
  if (recent_sweeps < 1) throw std::invalid_argument("deskew.recent_sweeps must be >= 1");
}

void MapperConfig::validate() const {
  registration.validate();
  deskew.validate();
  surface_temperature.validate();
  odometry.validate();
  keyframes.validate();
  if (!(map_voxel_m > 0)) throw std::invalid_argument("map voxel must be > 0 m");
  if (!(max_range_m >= 0)) throw std::invalid_argument("max range must be >= 0 (0 = no limit)");
  if (submap_keyframes < 1) throw std::invalid_argument("submap keyframes must be >= 1");
  if (!(min_fitness >= 0 && min_fitness <= 1) || !(max_rmse_m > 0)) throw std::invalid_argument("acceptance: fitness in [0, 1], RMSE > 0");
  if (icp_yaw_seeds_rad.empty()) throw std::invalid_argument("icp yaw seeds: give at least one (0)");
  if (!(icp_information_scale > 0) || !(icp_sigma_floor_m > 0)) throw std::invalid_argument("icp information scale and floor must be > 0");
  if (!(loop_radius_m > 0) || loop_min_gap < 1 || loop_max_candidates < 0 || !(loop_max_rmse_m > 0) ||
      !(loop_min_fitness >= 0 && loop_min_fitness <= 1) || !(loop_max_correction_m > 0) || !(loop_max_correction_rad > 0) ||
      !(loop_robust_scale >= 0))
    throw std::invalid_argument("loop closure settings out of range");
  if (optimizer_iterations < 1) throw std::invalid_argument("optimizer iterations must be >= 1");
}

Mapper::Mapper(MapperConfig config, std::shared_ptr<Registrar> registrar) : cfg_(std::move(config)), reg_(std::move(registrar)) {
  cfg_.validate();
  if (!reg_ && cfg_.mode != MapperMode::Odometry) throw std::invalid_argument(std::string("mode ") + modeName(cfg_.mode) + " needs a registrar");
}

void Mapper::reset() {
  keyframes_.clear();
  sweeps_.clear();
  graph_.clear();
  since_kf_ = 0;
  loops_ = 0;
  ++revision_;
  last_report_.reset();
  recent_rmse_m_.clear();
  submap_for_ = -1;
  submap_cache_.reset();
}

namespace {

double rotationAngle(const Eigen::Isometry3d& T) { return Eigen::AngleAxisd(T.linear()).angle(); }

// Small-correction chart of SE(3) as the ICP Hessian is written: (rotation vector, translation).
Vector6d logSmall(const Eigen::Isometry3d& E) {
  const Eigen::AngleAxisd a(E.linear());
  Vector6d v;
  v.head<3>() = a.angle() * a.axis();
  v.tail<3>() = E.translation();
  return v;
}
Eigen::Isometry3d expSmall(const Vector6d& v) {
  Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
  const double a = v.head<3>().norm();
  if (a > 1e-12) E.linear() = Eigen::AngleAxisd(a, v.head<3>() / a).toRotationMatrix();
  E.translation() = v.tail<3>();
  return E;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

}  // namespace

std::shared_ptr<const PreparedCloud> Mapper::submap(int centre, int before, int after) const {
  RegistrationCloud c;
  const Eigen::Isometry3d T_c_world = kfPose(centre).inverse();
  const int lo = std::max(0, centre - before), hi = std::min(int(keyframes_.size()) - 1, centre + after);
  for (int k = lo; k <= hi; ++k) {
    const Eigen::Isometry3f T = (T_c_world * kfPose(k)).cast<float>();
    const auto& src = keyframes_[k].reg_cloud;
    for (size_t i = 0; i < src.xyz.size(); ++i) {
      c.xyz.push_back(T * src.xyz[i]);
      c.temperature_c.push_back(src.temperature_c[i]);
    }
  }
  return reg_->prepare(c);
}

Matrix6d Mapper::icpInformation(const RegistrationOutcome& r) const {
  const double s = std::max(r.inlier_rmse_m, cfg_.icp_sigma_floor_m);
  Matrix6d info = cfg_.icp_information_scale * r.hessian / (s * s);
  return 0.5 * (info + info.transpose());
}

bool Mapper::acceptable(const RegistrationOutcome& r, double min_fitness, double max_rmse) const {
  return r.converged && r.fitness >= min_fitness && r.inlier_rmse_m <= max_rmse && r.T_target_source.matrix().allFinite();
}

AddResult Mapper::addSweep(const Sweep& s) {
  s.validate();
  // The points in the sweep frame (robot at start_us), without excluded returns.
  std::vector<Eigen::Vector3f> pts;
  std::vector<size_t> src_index;
  const Eigen::Isometry3f T_robot_world = s.T_world_robot_start.inverse().cast<float>();
  pts.reserve(s.size());
  src_index.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (!s.xyz_world[i].allFinite()) continue;
    if (!s.flags.empty() && (s.flags[i] & rc::io::FlagMixedEdge)) continue;
    const Eigen::Vector3f p = T_robot_world * s.xyz_world[i];
    if (cfg_.max_range_m > 0 && p.norm() > cfg_.max_range_m) continue;
    pts.push_back(p);
    src_index.push_back(i);
  }
  if (pts.size() < 10) throw MappingError("sweep " + std::to_string(s.sweep_id) + " has fewer than 10 usable points");
  if (!sweeps_.empty() && s.start_us < sweeps_.back().stamp_us)
    throw MappingError("sweep " + std::to_string(s.sweep_id) + " starts before the previous one");

  std::vector<float> temps(pts.size());
  for (size_t k = 0; k < pts.size(); ++k) temps[k] = s.temperature_c.empty() ? NAN : s.temperature_c[src_index[k]];
  Keyframe cand;
  cand.sweep_id = s.sweep_id;
  cand.stamp_us = s.start_us;
  cand.T_odom = s.T_world_robot_start;
  // Down-sampled cloud for registration and the sweep's voxels for the map.
  auto buildClouds = [&] {
    VoxelMap reg_vox(cfg_.registration.voxel_m);
    auto local = std::make_shared<VoxelMap>(cfg_.map_voxel_m);
    for (size_t k = 0; k < pts.size(); ++k) {
      const size_t i = src_index[k];
      const bool has_rgb = !s.rgb.empty() && (s.flags.empty() ? true : (s.flags[i] & rc::io::FlagRgb) != 0);
      const Eigen::Vector3d p = pts[k].cast<double>();
      reg_vox.add(p, nullptr, temps[k]);
      local->add(p, has_rgb ? &s.rgb[3 * i] : nullptr, temps[k]);
    }
    const MapPoints rp = reg_vox.points();
    cand.reg_cloud.xyz = rp.xyz;
    cand.reg_cloud.temperature_c = rp.temperature_c;
    cand.local_map = local;
  };
  buildClouds();

  AddResult out;
  out.pose.sweep_id = s.sweep_id;
  out.pose.stamp_us = s.start_us;
  out.pose.T_world_robot_odometry = s.T_world_robot_start;
  const bool use_icp = cfg_.mode != MapperMode::Odometry;
  const bool use_odom = cfg_.mode != MapperMode::Icp;

  if (keyframes_.empty()) {
    // The first sweep anchors the map at its odometry pose.
    if (use_icp) cand.prepared = reg_->prepare(cand.reg_cloud);
    keyframes_.push_back(std::move(cand));
    graph_.setNode(0, s.T_world_robot_start);
    graph_.setFixed(0, true);
    sweeps_.push_back({s.sweep_id, s.start_us, s.T_world_robot_start, 0, Eigen::Isometry3d::Identity(), true});
    T_prev_ = s.T_world_robot_start;
    T_odom_prev_ = s.T_world_robot_start;
    since_kf_ = 0;
    ++revision_;
    out.pose.keyframe = true;
    out.pose.T_world_robot = s.T_world_robot_start;
    return out;
  }

  const int kf = int(keyframes_.size()) - 1;
  const Eigen::Isometry3d T_kf = kfPose(kf);
  const Eigen::Isometry3d D_odom = T_odom_prev_.inverse() * s.T_world_robot_start;
  const Eigen::Isometry3d guess = use_odom ? T_prev_ * D_odom : T_prev_;
  Eigen::Isometry3d T_now = guess;
  std::optional<RegistrationOutcome> icp;
  if (use_icp) {
    if (submap_for_ != kf || !submap_cache_) {
      submap_cache_ = submap(kf, cfg_.submap_keyframes - 1, 0);
      submap_for_ = kf;
    }
    cand.prepared = reg_->prepare(cand.reg_cloud);
    const Eigen::Isometry3d init = T_kf.inverse() * guess;
    std::vector<double> seeds = cfg_.mode == MapperMode::Icp ? cfg_.icp_yaw_seeds_rad : std::vector<double>{0.0};
    std::optional<RegistrationOutcome> best;
    double seconds = 0;
    for (double yaw : seeds) {
      const Eigen::Isometry3d init_k = init * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
      RegistrationOutcome r = reg_->align(*cand.prepared, *submap_cache_, init_k);
      seconds += r.seconds;
      const bool ok = acceptable(r, cfg_.min_fitness, cfg_.max_rmse_m);
      const bool best_ok = best && acceptable(*best, cfg_.min_fitness, cfg_.max_rmse_m);
      // Prefer accepted results, then the higher fitness, then the lower RMSE.
      if (!best || (ok && !best_ok) ||
          (ok == best_ok && (r.fitness > best->fitness + 0.02 ||
                             (std::abs(r.fitness - best->fitness) <= 0.02 && r.inlier_rmse_m < best->inlier_rmse_m))))
        best = r;
      // A clean fit from the no-motion guess needs no further seeds.
      if (ok && yaw == seeds.front() && r.fitness >= 0.8) break;
    }
    best->seconds = seconds;
    icp = best;
    RegistrationReport rep;
    rep.source_sweep_id = s.sweep_id;
    rep.target_sweep_id = keyframes_[kf].sweep_id;
    rep.outcome = *best;
    rep.accepted = acceptable(*best, cfg_.min_fitness, cfg_.max_rmse_m);
    if (rep.accepted) {
      T_now = T_kf * best->T_target_source;
    } else {
      out.warning = "registration of sweep " + std::to_string(s.sweep_id) + " rejected (converged " +
                    (best->converged ? "yes" : "no") + ", fitness " + fmt(best->fitness) + ", RMSE " + fmt(best->inlier_rmse_m) +
                    " m); kept the " + (use_odom ? "odometry" : "previous-pose") + " guess";
    }
    last_report_ = rep;
    out.report = rep;
  }

  // Deskew an accepted sweep over which the odometry moved (the header's "Motion within a sweep"):
  // kept only if the corrected sweep, registered again, fits the local map clearly better.
  const Eigen::Isometry3d D_sweep = s.T_world_robot_start.inverse() * s.T_world_robot_end;
  bool fits_worse = true;
  if (icp && out.report->accepted) {
    if (cfg_.deskew.trigger_rmse_ratio > 0 && !recent_rmse_m_.empty()) {
      std::vector<double> r = recent_rmse_m_;
      std::nth_element(r.begin(), r.begin() + long(r.size() / 2), r.end());
      fits_worse = icp->inlier_rmse_m > cfg_.deskew.trigger_rmse_ratio * r[r.size() / 2];
    }
  }
  if (icp && out.report->accepted && cfg_.deskew.enabled && !s.stamps_us.empty() && fits_worse &&
      (D_sweep.translation().norm() >= cfg_.deskew.min_motion_m || rotationAngle(D_sweep) >= cfg_.deskew.min_turn_rad)) {
    std::vector<double> t_s(pts.size());
    for (size_t k = 0; k < pts.size(); ++k) t_s[k] = double(s.stamps_us[src_index[k]] - s.start_us) * 1e-6;
    std::vector<Eigen::Vector3f> bent = pts;
    const Eigen::Isometry3d T_kf_sweep = T_kf.inverse() * T_now;
    const Eigen::Isometry3d E0 = deskew(bent, temps, t_s, T_kf_sweep, out);
    if (out.deskew_max_m > 0) {
      std::swap(pts, bent);
      const Keyframe rigid_cand = cand;
      buildClouds();
      cand.prepared = reg_->prepare(cand.reg_cloud);
      RegistrationOutcome r = reg_->align(*cand.prepared, *submap_cache_, T_kf_sweep * E0);
      out.deskew_rmse_m = r.inlier_rmse_m;
      out.deskew_fitness = r.fitness;
      const bool better = acceptable(r, cfg_.min_fitness, cfg_.max_rmse_m) && r.fitness >= icp->fitness - 0.005 &&
                          r.inlier_rmse_m <= (1 - cfg_.deskew.min_rmse_gain) * icp->inlier_rmse_m;
      if (better) {
        out.deskewed = true;
        T_now = T_kf * r.T_target_source;
        r.seconds += icp->seconds;
        icp = r;
        out.report->outcome = r;
        last_report_ = out.report;
      } else {
        std::swap(pts, bent);
        cand = rigid_cand;
      }
    }
  }
  if (icp && out.report->accepted) {  // the trigger's neighbours: the sweep's final fit
    recent_rmse_m_.push_back(icp->inlier_rmse_m);
    if (int(recent_rmse_m_.size()) > cfg_.deskew.recent_sweeps) recent_rmse_m_.erase(recent_rmse_m_.begin());
  }

  const bool is_kf = cfg_.keyframes.isKeyframe(T_kf, T_now, since_kf_ + 1);
  if (!is_kf) {
    ++since_kf_;
    sweeps_.push_back({s.sweep_id, s.start_us, s.T_world_robot_start, kf, T_kf.inverse() * T_now, false});
    T_prev_ = T_now;
    T_odom_prev_ = s.T_world_robot_start;
    ++revision_;
    out.pose.T_world_robot = T_now;
    return out;
  }

  const int n = int(keyframes_.size());
  keyframes_.push_back(std::move(cand));
  graph_.setNode(n, T_now);
  if (use_odom) {
    PoseGraphEdge e;
    e.from = kf;
    e.to = n;
    e.kind = EdgeKind::Odometry;
    e.T_from_to = keyframes_[kf].T_odom.inverse() * s.T_world_robot_start;
    const Matrix6d cov = s.odometry_covariance && since_kf_ == 0 ? *s.odometry_covariance : cfg_.odometry.covariance(e.T_from_to);
    e.information = informationFromOdometryCovariance(cov);
    graph_.addEdge(e);
  }
  if (icp && out.report->accepted) {
    PoseGraphEdge e;
    e.from = kf;
    e.to = n;
    e.kind = EdgeKind::Icp;
    e.T_from_to = icp->T_target_source;
    e.information = icpInformation(*icp);
    graph_.addEdge(e);
  } else if (!use_odom) {
    // Mode icp with a rejected registration: keep the chain connected by the guess, weakly.
    PoseGraphEdge e;
    e.from = kf;
    e.to = n;
    e.kind = EdgeKind::Icp;
    e.T_from_to = T_kf.inverse() * T_now;
    e.information = Matrix6d::Identity();
    graph_.addEdge(e);
  }
  if (cfg_.mode == MapperMode::IcpOdometryLoop) out.loop_closures_added = closeLoops(n, out);
  // Fuse the parallel odometry and ICP edges (and any loops) into the estimate.
  if (use_odom && use_icp) {
    graph_.optimize(cfg_.optimizer_iterations);
    out.optimized = true;
  }
  since_kf_ = 0;
  sweeps_.push_back({s.sweep_id, s.start_us, s.T_world_robot_start, n, Eigen::Isometry3d::Identity(), true});
  T_prev_ = graph_.node(n);
  T_odom_prev_ = s.T_world_robot_start;
  ++revision_;
  out.pose.keyframe = true;
  out.pose.T_world_robot = T_prev_;
  return out;
}

Eigen::Isometry3d Mapper::deskew(std::vector<Eigen::Vector3f>& pts, const std::vector<float>& temps, const std::vector<double>& t_s,
                                  const Eigen::Isometry3d& T_kf_sweep, AddResult& out) const {
  const DeskewConfig& d = cfg_.deskew;
  const double t_max = t_s.empty() ? 0.0 : *std::max_element(t_s.begin(), t_s.end());
  const int slices = std::max(1, int(std::ceil(t_max / d.slice_s - 1e-9)));
  if (slices < 2) return Eigen::Isometry3d::Identity();
  std::vector<VoxelMap> vox(size_t(slices), VoxelMap(cfg_.registration.voxel_m));
  std::vector<double> t_sum(size_t(slices), 0.0), t_n(size_t(slices), 0.0);
  for (size_t k = 0; k < pts.size(); ++k) {
    const int j = std::clamp(int(t_s[k] / d.slice_s), 0, slices - 1);
    vox[size_t(j)].add(pts[k].cast<double>(), nullptr, temps[k]);
    t_sum[size_t(j)] += t_s[k];
    t_n[size_t(j)] += 1;
  }
  std::vector<std::pair<double, Vector6d>> knots;  // (slice's mean stamp s, correction)
  for (int j = 0; j < slices; ++j) {
    const MapPoints mp = vox[size_t(j)].points();
    if (int(mp.size()) < d.min_slice_points) continue;
    RegistrationCloud c;
    c.xyz = mp.xyz;
    c.temperature_c = mp.temperature_c;
    const RegistrationOutcome r = reg_->align(*reg_->prepare(c), *submap_cache_, T_kf_sweep);
    AddResult::SliceCorrection sc;
    sc.t_s = t_sum[size_t(j)] / t_n[size_t(j)];
    sc.fitness = r.fitness;
    sc.rmse_m = r.inlier_rmse_m;
    sc.accepted = acceptable(r, cfg_.min_fitness, cfg_.max_rmse_m);
    sc.found = logSmall(T_kf_sweep.inverse() * r.T_target_source);
    if (sc.accepted) {
      // Translation only (the gyro holds the attitude within a sweep): the slice's quadratic cost
      // about the sweep's pose, 0.5 (x - found)' H (x - found), at zero rotation, plus the prior.
      const Matrix6d H = icpInformation(r);
      const Eigen::Matrix3d Htt = H.bottomRightCorner<3, 3>(), Htr = H.bottomLeftCorner<3, 3>();
      const Eigen::Vector3d rhs = Htt * sc.found.tail<3>() + Htr * sc.found.head<3>();
      const Eigen::Matrix3d A = Htt + Eigen::Matrix3d::Identity() / (d.prior_translation_m * d.prior_translation_m);
      sc.applied.tail<3>() = A.ldlt().solve(rhs);
      if (sc.applied.tail<3>().norm() <= d.max_slice_correction_m)
        knots.emplace_back(sc.t_s, sc.applied);
      else
        sc.accepted = false;
    }
    out.deskew_slices.push_back(sc);
  }
  if (knots.empty()) return Eigen::Isometry3d::Identity();
  // Piecewise linear between the slices' mean stamps, constant beyond the first and the last.
  auto at = [&](double t) -> Vector6d {
    if (t <= knots.front().first) return knots.front().second;
    for (size_t j = 1; j < knots.size(); ++j)
      if (t <= knots[j].first) {
        const double a = (t - knots[j - 1].first) / (knots[j].first - knots[j - 1].first);
        return (1 - a) * knots[j - 1].second + a * knots[j].second;
      }
    return knots.back().second;
  };
  const Eigen::Isometry3d E0 = expSmall(at(0.0));
  const Eigen::Isometry3f E0_inv = E0.inverse().cast<float>();
  double max_m = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    const Eigen::Vector3f q = E0_inv * (expSmall(at(t_s[k])).cast<float>() * pts[k]);
    max_m = std::max(max_m, double((q - pts[k]).norm()));
    pts[k] = q;
  }
  out.deskew_max_m = max_m;
  return E0;
}

int Mapper::closeLoops(int n, AddResult& out) {
  const Eigen::Isometry3d T_n = kfPose(n);
  std::vector<std::pair<double, int>> cands;
  for (int m = 0; m + cfg_.loop_min_gap <= n - 1; ++m) {
    const double d = (kfPose(m).translation() - T_n.translation()).norm();
    if (d <= cfg_.loop_radius_m) cands.push_back({d, m});
  }
  std::sort(cands.begin(), cands.end());
  int added = 0;
  for (size_t c = 0; c < cands.size() && int(c) < cfg_.loop_max_candidates; ++c) {
    const int m = cands[c].second;
    const Eigen::Isometry3d init = kfPose(m).inverse() * T_n;
    const auto target = submap(m, 1, 1);
    RegistrationOutcome r = reg_->align(*keyframes_[n].prepared, *target, init);
    const Eigen::Isometry3d corr = init.inverse() * r.T_target_source;
    const bool ok = acceptable(r, cfg_.loop_min_fitness, cfg_.loop_max_rmse_m) &&
                    corr.translation().norm() <= cfg_.loop_max_correction_m && rotationAngle(corr) <= cfg_.loop_max_correction_rad;
    RegistrationReport rep;
    rep.source_sweep_id = keyframes_[n].sweep_id;
    rep.target_sweep_id = keyframes_[m].sweep_id;
    rep.loop = true;
    rep.accepted = ok;
    rep.outcome = r;
    last_report_ = rep;
    if (!ok) continue;
    PoseGraphEdge e;
    e.from = m;
    e.to = n;
    e.kind = EdgeKind::Loop;
    e.T_from_to = r.T_target_source;
    e.information = icpInformation(r);
    e.robust_scale = cfg_.loop_robust_scale;
    graph_.addEdge(e);
    ++added;
    ++loops_;
  }
  (void)out;
  return added;
}

std::vector<SweepPose> Mapper::poses() const {
  std::vector<SweepPose> out;
  out.reserve(sweeps_.size());
  for (const auto& r : sweeps_) {
    SweepPose p;
    p.sweep_id = r.sweep_id;
    p.stamp_us = r.stamp_us;
    p.keyframe = r.is_keyframe;
    p.T_world_robot_odometry = r.T_odom;
    p.T_world_robot = kfPose(r.keyframe) * r.T_kf_sweep;
    out.push_back(p);
  }
  return out;
}

std::vector<SweepPose> Mapper::keyframePoses() const {
  std::vector<SweepPose> out;
  for (const auto& p : poses())
    if (p.keyframe) out.push_back(p);
  return out;
}

const MapPoints& Mapper::map() const {
  if (map_revision_ != revision_) {
    VoxelMap m(cfg_.map_voxel_m);
    for (size_t k = 0; k < keyframes_.size(); ++k) m.merge(*keyframes_[k].local_map, kfPose(int(k)));
    map_cache_ = m.points(cfg_.surface_temperature);
    map_revision_ = revision_;
  }
  return map_cache_;
}

}  // namespace rc::mapping
