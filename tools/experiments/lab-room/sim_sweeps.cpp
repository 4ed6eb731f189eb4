#include "sim_sweeps.hpp"

#include <rc/fusion/fusion.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/actuator.hpp>
#include <rc/simulation/appearance.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/odometry.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <rc/simulation/terrain.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace rc::experiments {

namespace fs = std::filesystem;

std::string SimSweepConfig::key() const {
  std::ostringstream k;
  k.precision(10);
  k << "v3 scene=" << fs::path(scene_file).filename().string() << " path=" << fs::path(path_file).filename().string()
    << " tilt=" << tilt_min_rad << "," << tilt_max_rad << "," << tilt_speed_rad_s << " settle=" << settle_s
    << " stride=" << beam_stride << " max_scans=" << max_scans << " sub_rays=" << sub_rays << " seed=" << seed
    << " odo=" << odometry_noise_scale;
  if (!path_text.empty()) k << " text=" << std::hash<std::string>{}(path_text);
  return k.str();
}

namespace {

uint8_t toSrgb(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(255.0f * s));
}

// Odometry poses at their stamps, interpolated for beam stamps.
class PoseTrack {
 public:
  void add(int64_t t, const Eigen::Isometry3d& T) { poses_[t] = T; }
  Eigen::Isometry3d at(int64_t t) const {
    auto hi = poses_.lower_bound(t);
    if (hi == poses_.end()) return std::prev(poses_.end())->second;
    if (hi->first == t || hi == poses_.begin()) return hi->second;
    auto lo = std::prev(hi);
    const double s = double(t - lo->first) / double(hi->first - lo->first);
    return rc::geometry::interpolate(lo->second, hi->second, s);
  }

 private:
  std::map<int64_t, Eigen::Isometry3d> poses_;
};

struct PendingScan {
  int index;
  int64_t mark_us;
};

}  // namespace

SimSweeps simulateSweeps(const SimSweepConfig& cfg, const std::function<void(int, int)>& progress) {
  if (!(cfg.tilt_speed_rad_s > 0) || !(cfg.tilt_max_rad > cfg.tilt_min_rad) || cfg.beam_stride < 1 || cfg.sub_rays < 1)
    throw std::invalid_argument("simulated sweeps: bad tilt range, speed, stride or sub-rays");
  auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(cfg.scene_file));
  const rc::sim::Path path = cfg.path_text.empty() ? rc::sim::Path::load(cfg.path_file) : rc::sim::Path::parse(cfg.path_text, "generated");
  const rc::sim::RobotConfig robot_cfg = rc::sim::RobotConfig::robex();
  const int64_t t0 = 1'000'000;
  rc::sim::RobotSim robot = rc::sim::RobotSim::fromPath(robot_cfg, rc::sim::Terrain::fromScene(scene), path, t0);

  // Odometry: Robex wheels, typical errors scaled; the odometry frame starts at the true pose.
  rc::sim::WheelOdometryConfig oc;
  oc.encoders = rc::sim::WheelEncoderConfig::typicalFor(robot_cfg);
  oc.encoders.seed = cfg.seed;
  oc.encoders.radius_error_sigma *= cfg.odometry_noise_scale;
  oc.encoders.slip_sigma *= cfg.odometry_noise_scale;
  oc.encoders.slip_mean *= cfg.odometry_noise_scale;
  const rc::sim::RobotState s0 = robot.stateAt(t0);
  rc::sim::WheelOdometrySim odo(oc, s0, s0.T_world_robot);
  PoseTrack odo_track;
  odo_track.add(t0, s0.T_world_robot);

  // The rig of etc/rigs/nodding.conf.
  rc::geometry::KinematicChain chain = rc::geometry::KinematicChain::nodding();
  const Eigen::Isometry3d T_robot_head = rc::geometry::fromXyzRpy(0.10, 0, 0.45, 0, 0, 0);
  rc::sim::ActuatorConfig ac = rc::sim::ActuatorConfig::nodding();
  ac.min_angle_rad = -1.6;
  ac.max_angle_rad = 1.6;
  ac.max_speed_rad_s = 2.0;
  ac.max_accel_rad_s2 = 10.0;
  ac.encoder_resolution_rad = 2 * M_PI / 25000.0;
  ac.initial_angle_rad = cfg.tilt_min_rad;
  rc::sim::ActuatorModel act(ac);

  rc::sim::LaserModel lm;
  lm.seed = cfg.seed;
  lm.sub_rays = cfg.sub_rays;
  const rc::sim::SimulatedLaser laser(scene, lm);
  const int64_t line_us = int64_t(std::llround(lm.line_period_s * 1e6));
  const int64_t last_beam_us = lm.beamOffsetUs(lm.beams - 1);

  SimSweeps out;
  std::vector<PendingScan> pending;
  size_t marks_seen = 0;
  const int64_t step_us = oc.periodUs();
  const int64_t pass_us = int64_t(((cfg.tilt_max_rad - cfg.tilt_min_rad) / cfg.tilt_speed_rad_s + 1.0) * 1e6);
  int total = 0;
  for (const auto& c : path.commands) total += c.kind == rc::sim::PathCommandKind::Scan;
  if (cfg.max_scans > 0) total = std::min(total, cfg.max_scans);
  bool finished = false;
  for (int64_t t = t0 + step_us; !finished || !pending.empty(); t += step_us) {
    if (t > t0 + int64_t(3600e6)) throw std::runtime_error("simulated sweeps: the path did not finish within an hour");
    robot.advanceTo(t);
    odo.update(robot.stateAt(t));
    odo_track.add(t, odo.last().T_odom_robot);
    const auto& marks = robot.scanMarks();
    for (; marks_seen < marks.size(); ++marks_seen)
      if (cfg.max_scans == 0 || int(marks_seen) < cfg.max_scans) pending.push_back({int(marks_seen), marks[marks_seen].stamp_us});
    if (!robot.followingPath() || (cfg.max_scans > 0 && int(marks_seen) >= cfg.max_scans)) finished = true;
    if (pending.empty()) continue;
    const PendingScan p = pending.front();
    // The pass must be over (and its odometry known) before the sweep is cast.
    if (t < p.mark_us + int64_t(cfg.settle_s * 1e6) + pass_us + 2 * line_us + 200'000) continue;
    pending.erase(pending.begin());
    const bool up = p.index % 2 == 0;
    const double a_from = up ? cfg.tilt_min_rad : cfg.tilt_max_rad, a_to = up ? cfg.tilt_max_rad : cfg.tilt_min_rad;
    act.moveTo(p.mark_us, a_from, ac.max_speed_rad_s);
    const int64_t ts = std::max(p.mark_us + int64_t(cfg.settle_s * 1e6), act.settleTimeUs(p.mark_us));
    act.moveTo(ts, a_to, cfg.tilt_speed_rad_s);
    const int64_t te = act.settleTimeUs(ts);
    if (te > t) throw std::runtime_error("simulated sweeps: internal timing error (pass beyond simulated time)");
    std::vector<int64_t> lines;
    for (int64_t s = ts; s + last_beam_us <= te; s += line_us) lines.push_back(s);

    struct Beam {
      Eigen::Vector3f world, robot;
      uint8_t rgb[3];
      float temp;
      uint8_t flags;
      int64_t stamp;
    };
    std::vector<std::vector<Beam>> per_line(lines.size());
    // The fusion's validity rules for temperatures (FusionConfig's defaults, the deployed ones).
    const rc::fusion::FusionConfig fusion_rules;
    const double cos_max_glancing = std::cos(fusion_rules.max_glancing_rad);
    const float max_distance_m = float(fusion_rules.thermal_max_distance_m);
    auto work = [&](size_t lo, size_t hi) {
      std::vector<float> ranges(lm.beams), intens(lm.beams);
      for (size_t l = lo; l < hi; ++l) {
        auto pose_at = [&](int64_t tb) { return Eigen::Isometry3d(robot.T_world_robot(tb) * T_robot_head * chain.T_head_laser(act.angleAt(tb))); };
        laser.scan(lines[l], pose_at, ranges.data(), intens.data());
        auto& bl = per_line[l];
        for (int i = 0; i < lm.beams; i += cfg.beam_stride) {
          const float r = ranges[i];
          if (!(r > 0)) continue;
          const double b = lm.beamAngle(i);
          const Eigen::Vector3d dir_l(std::cos(b), std::sin(b), 0.0);
          const int64_t tb = lines[l] + lm.beamOffsetUs(i);
          const Eigen::Isometry3d T_rl_meas = T_robot_head * chain.T_head_laser(act.encoderAt(tb));
          Beam be;
          be.robot = (T_rl_meas * (double(r) * dir_l)).cast<float>();
          be.world = (odo_track.at(tb) * be.robot.cast<double>()).cast<float>();
          be.stamp = tb;
          be.flags = 0;
          be.temp = std::numeric_limits<float>::quiet_NaN();
          be.rgb[0] = be.rgb[1] = be.rgb[2] = 0;
          const Eigen::Isometry3d T_wl = pose_at(tb);
          const Eigen::Vector3d d = T_wl.linear() * dir_l;
          if (auto hit = scene->cast(T_wl.translation(), d, double(r) + 0.5)) {
            const auto app = rc::sim::appearanceAt(*scene, *hit);
            for (int c = 0; c < 3; ++c) be.rgb[c] = toSrgb(app.albedo[c]);
            be.flags |= rc::io::FlagRgb;
            const double cos_inc = -hit->normal.dot(d);
            if (cos_inc >= cos_max_glancing && r <= max_distance_m) {
              be.temp = float(app.temperature_c);
              be.flags |= rc::io::FlagTemperature;
            } else {
              be.flags |= cos_inc < cos_max_glancing ? rc::io::FlagGlancing : rc::io::FlagTooFar;
            }
          }
          bl.push_back(be);
        }
      }
    };
    const int nt = std::max(1, std::min<int>(cfg.threads, int(lines.size())));
    std::vector<std::thread> pool;
    for (int k = 0; k < nt; ++k) pool.emplace_back(work, lines.size() * k / nt, lines.size() * (k + 1) / nt);
    for (auto& th : pool) th.join();

    rc::mapping::Sweep sw;
    sw.sweep_id = p.index + 1;
    sw.start_us = ts;
    sw.end_us = te;
    sw.T_world_robot_start = odo_track.at(ts);
    sw.T_world_robot_end = odo_track.at(te);
    for (const auto& bl : per_line)
      for (const auto& be : bl) {
        sw.xyz_world.push_back(be.world);
        sw.rgb.insert(sw.rgb.end(), be.rgb, be.rgb + 3);
        sw.temperature_c.push_back(be.temp);
        sw.flags.push_back(be.flags);
      }
    const Eigen::Isometry3d truth = robot.T_world_robot(ts);
    double turn = 0;
    if (!out.truth.empty()) turn = Eigen::AngleAxisd(out.truth.back().linear().transpose() * truth.linear()).angle();
    out.sweeps.push_back(std::move(sw));
    out.truth.push_back(truth);
    out.turn_rad.push_back(turn);
    if (progress) progress(int(out.sweeps.size()), total);
  }
  return out;
}

void saveSweeps(const std::string& dir, const SimSweepConfig& cfg, const SimSweeps& s) {
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".ply" || e.path().filename() == "key.txt") fs::remove(e.path());
  std::ofstream truth(dir + "/truth.txt");
  truth.precision(17);
  for (size_t i = 0; i < s.sweeps.size(); ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/sweep_%06d.ply", s.sweeps[i].sweep_id);
    rc::mapping::writeSweepPly(dir + name, s.sweeps[i]);
    double m[12];
    rc::mapping::poseTo12(s.truth[i], m);
    truth << s.sweeps[i].sweep_id;
    for (double v : m) truth << ' ' << v;
    truth << ' ' << s.turn_rad[i] << '\n';
  }
  truth.close();
  std::ofstream(dir + "/key.txt") << cfg.key() << '\n';  // last: marks the cache complete
}

bool loadCached(const std::string& dir, const SimSweepConfig& cfg, SimSweeps& out) {
  std::ifstream key(dir + "/key.txt");
  std::string k;
  if (!key || !std::getline(key, k) || k != cfg.key()) return false;
  std::ifstream truth(dir + "/truth.txt");
  SimSweeps s;
  for (std::string line; std::getline(truth, line);) {
    std::istringstream ls(line);
    int id;
    double m[12], turn;
    if (!(ls >> id)) continue;
    for (double& v : m) ls >> v;
    ls >> turn;
    if (!ls) return false;
    char name[64];
    std::snprintf(name, sizeof name, "/sweep_%06d.ply", id);
    try {
      s.sweeps.push_back(rc::mapping::readSweepPly(dir + name));
    } catch (const std::exception&) {
      return false;
    }
    s.truth.push_back(rc::mapping::poseFrom12(m));
    s.turn_rad.push_back(turn);
  }
  if (s.sweeps.empty()) return false;
  out = std::move(s);
  return true;
}

}  // namespace rc::experiments
