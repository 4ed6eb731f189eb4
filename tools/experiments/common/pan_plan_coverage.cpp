#include "pan_plan_coverage.hpp"

#include <rc/geometry/camera_model.hpp>
#include <rc/simulation/actuator.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <rc/simulation/terrain.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <stdexcept>
#include <unordered_map>

namespace rc::experiments {

void CoverageEstimateConfig::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("CoverageEstimateConfig.") + name + " must be > 0");
  };
  positive(table_speed_rad_s, "table_speed_rad_s");
  positive(thermal_fps, "thermal_fps");
  if (beam_step < 1) throw std::invalid_argument("CoverageEstimateConfig.beam_step must be >= 1");
  positive(chunk_s, "chunk_s");
  if (!(image_margin_s >= 0)) throw std::invalid_argument("CoverageEstimateConfig.image_margin_s must be >= 0");
  if (!(sweep_frames_margin_s >= 0)) throw std::invalid_argument("CoverageEstimateConfig.sweep_frames_margin_s must be >= 0");
  if (!(fallback_margin_s >= 0)) throw std::invalid_argument("CoverageEstimateConfig.fallback_margin_s must be >= 0");
  if (!(still_translation_m >= 0) || !(still_rotation_rad >= 0))
    throw std::invalid_argument("CoverageEstimateConfig.still_translation_m and still_rotation_rad must be >= 0");
  positive(max_distance_m, "max_distance_m");
  positive(map_voxel_m, "map_voxel_m");
  if (!(keyframe_distance_m >= 0) || !(keyframe_angle_rad >= 0))
    throw std::invalid_argument("CoverageEstimateConfig.keyframe_distance_m and keyframe_angle_rad must be >= 0");
  positive(path_sample_s, "path_sample_s");
  positive(max_s, "max_s");
  if (!(tail_s >= 0)) throw std::invalid_argument("CoverageEstimateConfig.tail_s must be >= 0");
}

namespace {

struct Frame {
  std::int64_t t_us;
  Eigen::Isometry3d T_optical_world;
  Eigen::Vector3d eye;
};

struct Hit {
  Eigen::Vector3f p;
  Eigen::Vector3f n;
  std::int64_t t_us;
};

struct VoxelKeyHash {
  size_t operator()(std::int64_t k) const { return std::hash<std::int64_t>()(k * 0x9E3779B97F4A7C15LL); }
};

}  // namespace

CoverageEstimate estimateCoverage(const std::string& scene_file, const std::string& path_text,
                                  const std::string& rig_file, const std::function<double(std::int64_t)>& pan_at_us,
                                  std::int64_t t0_us, const CoverageEstimateConfig& cfg) {
  cfg.validate();
  auto keys = rc::geometry::PropertiesFile::load(rig_file);
  const rc::geometry::Rig rig = rc::geometry::readRig(keys);
  const rc::geometry::ThermalMount th = rc::geometry::readThermalMount(keys);
  auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_file));
  const rc::sim::Path path = rc::sim::Path::parse(path_text, "estimate");
  rc::sim::RobotConfig rc_cfg = rc::sim::RobotConfig::kenaf();
  rc_cfg.history_s = 30;
  rc::sim::RobotSim robot =
      rc::sim::RobotSim::fromPath(rc_cfg, rc::sim::Terrain::fromScene(scene), path, t0_us);
  std::int64_t t_end_us;
  {  // a dry run for the path's end
    rc::sim::RobotSim dry = rc::sim::RobotSim::fromPath(rc_cfg, rc::sim::Terrain::fromScene(scene), path, t0_us);
    const auto done = dry.runPath(t0_us + 7'200'000'000LL);
    if (!done) throw std::runtime_error("estimateCoverage: the path does not finish within two hours");
    t_end_us = std::min<std::int64_t>(*done + std::llround(cfg.tail_s * 1e6), t0_us + std::llround(std::min(cfg.max_s, 1e7) * 1e6));
  }

  rc::sim::ActuatorConfig ac = rig.actuator.kind == "rotating" ? rc::sim::ActuatorConfig::rotating() : rc::sim::ActuatorConfig::nodding();
  ac.max_speed_rad_s = rig.actuator.max_speed_rad_s;
  ac.max_accel_rad_s2 = rig.actuator.max_accel_rad_s2;
  ac.encoder_resolution_rad = 0;
  ac.initial_angle_rad = 0;
  rc::sim::ActuatorModel table(ac);
  table.spin(t0_us + 1, cfg.table_speed_rad_s);
  const rc::sim::LaserModel lm;
  const std::int64_t line_us = std::llround(lm.line_period_s * 1e6);
  const std::int64_t sweep_us = std::llround(M_PI / cfg.table_speed_rad_s * 1e6);
  // laser3d's cut: one half turn plus v / (2 a) after the start from rest (the first partial
  // revolution is no sweep).
  const std::int64_t first_cut_us = t0_us + sweep_us + std::llround(1e6 * cfg.table_speed_rad_s / (2 * ac.max_accel_rad_s2));

  const Eigen::Isometry3d T_pan_optical = th.camera.T_robot_body * th.camera.T_body_optical();
  const auto model = rc::geometry::CameraModel::fromFov(
      th.camera.width, th.camera.height, th.camera.hfov_rad,
      2 * std::atan(std::tan(th.camera.hfov_rad / 2) * th.camera.height / th.camera.width));
  const std::int64_t frame_us = std::llround(1e6 / cfg.thermal_fps);
  const double cos_inc = std::cos(rc::io::kThermalMaxGlancingRad);

  CoverageEstimate out;
  out.simulated_s = (t_end_us - t0_us) * 1e-6;
  std::deque<Frame> frames;  // exposed within the fallback's reach of the sweep being fused
  std::int64_t next_frame_us = t0_us + frame_us;
  const std::int64_t margin_us = std::llround(cfg.image_margin_s * 1e6);
  const std::int64_t fallback_us = std::max<std::int64_t>(margin_us, std::llround(cfg.fallback_margin_s * 1e6));
  const std::int64_t late_us = std::llround(cfg.late_margin_s * 1e6);
  const std::int64_t far_us = std::max(fallback_us, late_us);
  const std::int64_t chunk_us = std::llround(cfg.chunk_s * 1e6);
  const std::int64_t path_step_us = std::llround(cfg.path_sample_s * 1e6);
  std::int64_t next_path_us = t0_us;

  auto advance = [&](std::int64_t t_us) {
    if (robot.nowUs() < t_us) robot.advanceTo(t_us);
  };
  auto pose = [&](std::int64_t t_us) { return robot.T_world_robot(t_us); };
  auto addFramesUntil = [&](std::int64_t t_us) {
    advance(t_us);
    while (next_frame_us <= t_us) {
      const double q = pan_at_us(next_frame_us);
      const Eigen::Isometry3d T_world_optical =
          pose(next_frame_us) * th.T_robot_pan * Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ()) * T_pan_optical;
      frames.push_back({next_frame_us, T_world_optical.inverse(), T_world_optical.translation()});
      next_frame_us += frame_us;
    }
    while (next_path_us <= t_us) {
      out.path.push_back(pose(next_path_us));
      next_path_us += path_step_us;
    }
  };
  // Whether a frame sees a point.
  auto sees = [&](const Frame& f, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    const Eigen::Vector3d r = p - f.eye;
    const double d = r.norm();
    if (d > cfg.max_distance_m || d < 0.05) return false;
    if (std::fabs(n.dot(r)) < cos_inc * d) return false;
    const Eigen::Vector3d pc = f.T_optical_world * p;
    if (pc.z() <= 0) return false;
    const auto px = model.project(pc);
    if (!px || !model.inImage(*px)) return false;
    const auto h = scene->cast(f.eye, r / d, d);
    return !h || h->distance >= d - 0.02 - 0.005 * d;
  };

  std::unordered_map<std::int64_t, std::pair<std::uint32_t, std::uint32_t>, VoxelKeyHash> voxels;  // count, with t
  std::unordered_map<std::int64_t, std::uint8_t, VoxelKeyHash> voxel_late, voxel_normals;
  std::unordered_map<std::int64_t, Eigen::Vector3d, VoxelKeyHash> voxel_sum;
  const double inv_vox = 1.0 / cfg.map_voxel_m;
  auto voxelKey = [&](const Eigen::Vector3f& p) {
    auto c = [&](float v) { return std::int64_t(std::floor(v * inv_vox)) + (std::int64_t(1) << 20); };
    return (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
  };
  Eigen::Isometry3d T_last_kf;
  bool have_kf = false;
  const Eigen::Isometry3d T_robot_laser_base = rig.T_robot_head;

  std::int64_t next_line_us = t0_us;
  for (std::int64_t s0 = first_cut_us; s0 + sweep_us <= t_end_us; s0 += sweep_us) {
    const std::int64_t s1 = s0 + sweep_us;
    addFramesUntil(s1 + far_us + frame_us);
    while (!frames.empty() && frames.front().t_us < s0 - far_us - frame_us) frames.pop_front();
    ++out.sweeps;
    // The mapper's keyframe rule on the true poses at the sweep's start.
    const Eigen::Isometry3d T_start = pose(s0);
    bool keyframe = !have_kf;
    if (have_kf) {
      const Eigen::Isometry3d d = T_last_kf.inverse() * T_start;
      keyframe = d.translation().norm() >= cfg.keyframe_distance_m ||
                 Eigen::AngleAxisd(d.linear()).angle() >= cfg.keyframe_angle_rad;
    }
    while (next_line_us < s0) next_line_us += line_us;
    if (!keyframe) continue;  // its points never reach the map
    T_last_kf = T_start;
    have_kf = true;
    ++out.keyframes;
    // The sweep's lines, chunked as fuseChunked does.
    std::vector<std::int64_t> lines;
    for (std::int64_t t = next_line_us; t < s1; t += line_us) lines.push_back(t);
    const std::int64_t line_span = lm.beamOffsetUs(lm.beams - 1);
    for (size_t i0 = 0; i0 < lines.size();) {
      size_t i1 = i0 + 1;
      while (i1 < lines.size() && lines[i1] < lines[i0] + chunk_us) ++i1;
      if (cfg.still_translation_m > 0 && cfg.still_rotation_rad > 0 && i1 < lines.size()) {
        const Eigen::Isometry3d p0 = pose(lines[i0]);
        auto still = [&](size_t line) {
          const Eigen::Isometry3d d = p0.inverse() * pose(lines[line] + line_span);
          return d.translation().norm() <= cfg.still_translation_m &&
                 Eigen::AngleAxisd(d.linear()).angle() <= cfg.still_rotation_rad;
        };
        if (still(i1 - 1))
          while (i1 < lines.size() && still(i1)) ++i1;
      }
      const std::int64_t c0 = lines[i0], c1 = lines[i1 - 1] + line_span;
      std::vector<const Frame*> near, far, late;
      const std::int64_t sweep_margin_us = std::llround(cfg.sweep_frames_margin_s * 1e6);
      const std::int64_t a0 = lines.front() - sweep_margin_us, a1 = lines.back() + line_span + sweep_margin_us;
      for (const Frame& f : frames) {
        const bool assembled = f.t_us >= a0 && f.t_us <= a1;
        if (!assembled) {
          if (late_us > 0 && f.t_us >= c0 - late_us && f.t_us <= c1 + late_us) late.push_back(&f);
          continue;
        }
        if (f.t_us >= c0 - margin_us && f.t_us <= c1 + margin_us) near.push_back(&f);
        else if (cfg.fallback_margin_s > cfg.image_margin_s && f.t_us >= c0 - fallback_us && f.t_us <= c1 + fallback_us) far.push_back(&f);
        else if (late_us > 0 && f.t_us >= c0 - late_us && f.t_us <= c1 + late_us) late.push_back(&f);
      }
      for (size_t li = i0; li < i1; ++li) {
        for (int b = 0; b < lm.beams; b += cfg.beam_step) {
          const std::int64_t tb = lines[li] + lm.beamOffsetUs(b);
          const Eigen::Isometry3d T = pose(tb) * T_robot_laser_base * rig.chain.T_head_laser(table.angleAt(tb));
          const double a = lm.beamAngle(b);
          const Eigen::Vector3d dir = T.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
          const auto h = scene->cast(T.translation(), dir, lm.range_max_m);
          if (!h || h->distance < lm.range_min_m) continue;
          ++out.points;
          bool warm = false;
          for (const Frame* f : near)
            if (sees(*f, h->point, h->normal)) {
              warm = true;
              break;
            }
          if (!warm)
            for (const Frame* f : far)
              if (sees(*f, h->point, h->normal)) {
                warm = true;
                ++out.points_fallback;
                break;
              }
          out.points_with_t += warm;
          bool was_late = false;
          if (!warm)
            for (const Frame* f : late)
              if (sees(*f, h->point, h->normal)) {
                was_late = true;
                break;
              }
          const Eigen::Vector3f pf = h->point.cast<float>();
          const auto k = voxelKey(pf);
          auto& v = voxels[k];
          ++v.first;
          v.second += warm;
          if (was_late) voxel_late[k] = 1;
          const double nz = std::fabs(h->normal.z());
          voxel_normals[k] |= std::uint8_t((nz > 0.8 ? 1 : 0) | (nz < 0.6 ? 2 : 0));
          auto [it, inserted] = voxel_sum.try_emplace(k, Eigen::Vector3d::Zero());
          it->second += h->point;
        }
      }
      i0 = i1;
    }
  }
  addFramesUntil(t_end_us);
  std::vector<std::int64_t> order;
  order.reserve(voxels.size());
  for (const auto& kv : voxels) order.push_back(kv.first);
  std::sort(order.begin(), order.end());
  out.voxel_xyz.reserve(3 * order.size());
  out.voxel_t.reserve(order.size());
  for (const auto k : order) {
    const auto& v = voxels.at(k);
    const Eigen::Vector3d c = voxel_sum.at(k) / double(v.first);
    out.voxel_xyz.insert(out.voxel_xyz.end(), {float(c.x()), float(c.y()), float(c.z())});
    out.voxel_t.push_back(v.second > 0 ? 1.0f : NAN);
    out.voxel_late.push_back(v.second == 0 && voxel_late.count(k) ? 1 : 0);
    out.voxel_normals.push_back(voxel_normals[k]);
  }
  std::vector<Eigen::Isometry3d> views;
  views.reserve(out.path.size());
  for (const auto& T : out.path) views.push_back(T * th.T_robot_pan);
  rc::fusion::ThermalCoverageConfig ccfg;
  rc::fusion::setThermalCamera(ccfg, th);
  out.coverage = rc::fusion::thermalCoverage(out.voxel_xyz, out.voxel_t, views, ccfg);
  return out;
}

}  // namespace rc::experiments
