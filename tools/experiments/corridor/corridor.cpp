// rc-experiment-corridor --root REPO --seed N --out FILE.json [--rig FILE] [--clouds DIR]
//                        [--calibration rig-file|estimated]
//                        [--pan track|swing|fixed] [--pan-sweep-deg A] [--pan-speed-deg-s S] [--pan-deg D]
//                        [--diag-true-chain 0|1]   (a diagnostic: the estimated rig with the laser's
//                        true chain and head, which no calibration estimates yet)
//                        [--diag-decompose 0|1]    (a diagnostic, with --calibration estimated: the
//                        same captured data fused again with the laser's true chain and head (and
//                        each alone), with the thermal camera's true mount and lens, and with the
//                        true rig; Thermo-ICP
//                        on each from the identity and from the true pose: key diag_decompose)
//                        [--diag-grids N]          (with --diag-decompose: the estimated, the true
//                        laser and the true rig's clouds also down-sampled on N shifted voxel grids)
//                        [--from-clouds DIR [--clouds-suffix S]]  (a study without simulation: the
//                        sweeps a run wrote with --clouds, Thermo-ICP at --voxel and --diag-grids;
//                        --warm-voxel M: the points with a temperature down-sampled on their own grid)
//                        [--voxel M] [--max-range M]
// The thermography paper's Thermo-ICP experiment: two sweeps of a featureless corridor
// (etc/scenes/corridor.scene), the Kenaf standing at the origin of the experiment (on the centre
// line, 0.4 m before the body warmer) and at (x, y, z, yaw) = (-200 mm, 0, 0, +10 deg) from it;
// plain ICP (point-to-point) against Thermo-ICP, both from the identity.
//
// Both sweeps come through the pipeline a user runs, in process (no Ice): the simulated robot
// (libs/simulation's World: rotating laser table at 6 rpm with its quantised encoder, the tracked base with
// its wheel encoders and gyro) and the thermal camera rendered by rc::sim::Renderer at 8 fps with
// its pan table tracking the laser as tools/rc demo drives it (--pan track, the default: legs over
// the table's whole range lasting one sweep, timed to the laser's front crossing; tools/demo.py
// pan_plan, docs/thermal-coverage.md). Studies, not what a user runs: --pan swing, the demo's former
// free swing (+-1.2 rad at 1 rad/s, a 4.8 s triangle; --pan-sweep-deg/--pan-speed-deg-s change it),
// --pan fixed --pan-deg D holds the table at D. Fused by the fusion
// component's core (rc::fusion::StreamFusion, the library's defaults = etc/fusion.conf: range
// smoothing, chunked fusion, footprint flags, the time blend, the validity rules) from the
// gyro odometry. Each fused sweep is taken into the robot frame at its start by the odometry's
// pose there; a temperature is valid where the fusion set FlagTemperature (and not a mixed edge).
//
// --calibration estimated (default): the robot is the rig file's rig as assembled for the seed and
// the fusion uses the rig its calibration estimates; rig-file: both use the rig file (exact).
#include <rc/cli/args.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/json.hpp>
#include <rc/registration/registration.hpp>

#include "pan_plan.hpp"
#include "sim_calibration.hpp"
#include "sim_capture.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <unistd.h>

namespace ex = rc::experiments;
namespace fu = rc::fusion;
using namespace rc::reg;
using rc::io::Json;

namespace {

double yawDeg(const Eigen::Matrix4d& T) { return std::atan2(T(1, 0), T(0, 0)) * 180 / M_PI; }

Json vec3(const Eigen::Vector3d& v, int decimals) {
  return Json::array({Json::fixed(v.x(), decimals), Json::fixed(v.y(), decimals), Json::fixed(v.z(), decimals)});
}

struct Pose2 {
  double x, y, yaw_deg;
};

struct Taken {
  PointCloud cloud;                  // robot frame at the sweep's start (odometry pose)
  rc::io::Cloud io;                  // the same, for --clouds
  Eigen::Isometry3d T_world_robot_true = Eigen::Isometry3d::Identity();
  size_t points = 0, with_temperature = 0;
  int thermal_frames = 0;
  double hot_threshold_c = NAN;
};

// One stop-and-scan at `pose`: a path standing there for the sweep, captured and fused.
// rig_truth / rig_fusion: with calibration in the loop, the robot as assembled (the renderer's and
// the laser's rig) and the rig its calibration estimates (the fusion's); null: the rig file for both.
struct PanMotion {
  double centre_rad = 0;       // fixed pan, or the centre of the swing
  double amplitude_rad = 0;    // > 0: a triangle wave of this amplitude about centre_rad
  double speed_rad_s = 1.0;    // of the swing
  // track: tools/rc demo's default (--pan track; common/pan_plan.hpp, the plan tools/demo.py
  // pan_plan solves): rest-to-rest legs over the table's whole range lasting one laser sweep, each
  // leg towards hi running with the laser's front crossing; the robot parks with its pan already
  // tracking (the periodic motion, TrackingPan::steadyAngleAt).
  bool track = false;
  ex::TrackingPan tracking;
};

// One stop's captured data (what the desktop side receives), kept so the same data can be fused
// with more than one rig (--diag-decompose).
struct StopCapture {
  // The capture's 0.1 s steps in order, each as the core was fed it (odometry, frames, lines).
  struct Step {
    std::vector<std::pair<int64_t, Eigen::Isometry3d>> odom;  // T_odom_robot
    std::vector<ex::ThermalShot> thermal;
    std::vector<fu::LaserLineData> lines;
  };
  std::vector<Step> steps;
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> truth;  // T_world_robot_true
  int lines = 0, frames = 0;
  // The capture's own rig (the rig file's, or the true rig with calibration in the loop).
  ex::SimRig rig;
  double range_min_m = 0, range_max_m = 0;
};

StopCapture captureStop(const std::string& root, const std::string& rig_file, const Pose2& pose, uint64_t seed,
                        const PanMotion& pan, const std::string& tmp_dir, const ex::RigTruth* rig_truth) {
  const std::string path_file = tmp_dir + "/corridor-" + std::to_string(seed) + ".path";
  {
    std::ofstream p(path_file);
    char b[256];
    std::snprintf(b, sizeof b, "start %.6f %.6f %.9fdeg\n", pose.x, pose.y, pose.yaw_deg);
    p << "version 1\npath corridor-stop\nscene corridor\nrobot kenaf\n" << b << "wait 1\nscan s\nwait 12\n";
    if (!p) throw std::runtime_error("cannot write " + path_file);
  }
  ex::CaptureConfig cc;
  cc.scene_file = root + "/etc/scenes/corridor.scene";
  cc.path_file = path_file;
  cc.rig_file = rig_file;
  if (rig_truth) cc.rig_truth = *rig_truth;
  cc.seed = seed;
  cc.thermal_fps = 8.0;
  // The thermal table swings as the demo drives it (a point gets a temperature only from frames
  // within the fusion's time margin of its beam, image_time_margin_s, so a swinging pan leaves part
  // of a standing sweep without temperature), or stands at a fixed pan (--pan-sweep-deg 0).
  cc.pan_rad = pan.centre_rad;
  cc.pan_sweep_rad = pan.amplitude_rad;
  if (pan.amplitude_rad > 0) cc.pan_sweep_period_s = 4 * pan.amplitude_rad / pan.speed_rad_s;
  if (pan.track)
    cc.pan_at_us = [plan = pan.tracking](std::int64_t t) { return plan.steadyAngleAt((t - ex::kWorldStartUs) * 1e-6); };
  cc.thermal_samples_per_axis = 3;
  const auto marks = ex::pathScanMarks(cc.scene_file, cc.path_file, ex::kWorldStartUs);
  if (marks.empty()) throw std::logic_error("corridor: the stop path has no scan mark");
  const int64_t t0 = marks.front().second, t1 = t0 + 10'000'000;  // one turn of the table (6 rpm)
  cc.t_begin_us = ex::kWorldStartUs;
  cc.t_end_us = t1 + 500'000;

  StopCapture sc;
  bool have_rig = false;
  auto step = [&](ex::Capture& cap, int64_t) {
    if (!have_rig) {
      sc.rig.chain = cap.chain;
      sc.rig.T_robot_head = cap.T_robot_head;
      sc.rig.T_robot_rgb = cap.T_robot_rgb;
      sc.rig.T_robot_pan = cap.T_robot_pan;
      sc.rig.T_pan_thermal = cap.T_pan_thermal;
      sc.rig.thermal_model = cap.thermal_model;
      sc.range_min_m = cap.spec.range_min_m;
      sc.range_max_m = cap.spec.range_max_m;
      have_rig = true;
    }
    StopCapture::Step st;
    for (const auto& o : cap.odom) {
      st.odom.emplace_back(o.stamp_us, o.T_odom_robot);
      sc.truth.emplace_back(o.stamp_us, o.T_world_robot_true);
    }
    for (auto& f : cap.thermal) st.thermal.push_back(std::move(f)), ++sc.frames;
    for (auto& l : cap.lines) {
      if (l.stamp_us < t0 || l.stamp_us >= t1) continue;
      st.lines.push_back(ex::toLineData(std::move(l), cap.spec, 0));
      ++sc.lines;
    }
    sc.steps.push_back(std::move(st));
    cap.odom.clear();
    cap.thermal.clear();
    cap.lines.clear();
    cap.rgb.clear();
  };
  ex::capture(cc, {}, step);
  if (!have_rig || sc.lines == 0) throw std::runtime_error("corridor: the capture produced no laser lines");
  return sc;
}

// The stop's data fused by the fusion component's core with `rig_fusion` (null: the capture's own
// rig, i.e. the rig file's) and taken into the robot frame at the sweep's start.
Taken fuseStop(const StopCapture& sc, const ex::SimRig* rig_fusion) {
  const ex::SimRig& r = rig_fusion ? *rig_fusion : sc.rig;
  fu::LaserRig rig;
  rig.chain = r.chain;
  rig.T_robot_head = r.T_robot_head;
  rig.range_min_m = sc.range_min_m;
  rig.range_max_m = sc.range_max_m;
  fu::StreamFusionConfig cfg;  // the library's defaults: etc/fusion.conf's values
  cfg.assembly.T_robot_rgb = r.T_robot_rgb;
  cfg.assembly.thermal_mount.T_robot_pan = r.T_robot_pan;
  cfg.assembly.thermal_mount.T_pan_camera = r.T_pan_thermal;
  if (rig_fusion) cfg.assembly.thermal_model = r.thermal_model;
  cfg.assembly.max_frames = 200;
  cfg.assembly.wait_timeout_s = 3600;
  cfg.assembly.odometry_source = "gyro3d";
  fu::StreamFusion core(rig, cfg);
  for (const auto& st : sc.steps) {
    for (const auto& [s, T] : st.odom) core.addOdometry(s, T, "gyro3d");
    for (const auto& f : st.thermal) {
      fu::ThermalImage im;
      im.stamp_us = f.stamp_us;
      im.frame_id = f.id;
      im.model = r.thermal_model;
      im.temperature_c = f.celsius;
      core.addThermal(std::move(im), f.pan_rad);
    }
    for (const auto& l : st.lines) core.addLine(l);
  }
  core.sweepReady(0, sc.lines);
  std::shared_ptr<const fu::FusedCloud> fused;
  core.process(fu::StreamFusion::Clock::now() + std::chrono::hours(2),
               [&](const fu::FusedCloud& c) { fused = std::make_shared<fu::FusedCloud>(c); });
  if (!fused) throw std::runtime_error("corridor: the sweep was not fused: " + core.status().last_error);

  Taken t;
  t.thermal_frames = sc.frames;
  t.hot_threshold_c = fused->hot_threshold_c;
  const Eigen::Isometry3f T_robot_world = fused->T_world_robot_start.inverse().cast<float>();
  auto& io = t.io;
  std::vector<float> temp;
  for (size_t i = 0; i < fused->size(); ++i) {
    const Eigen::Vector3f pw(fused->xyz_world[3 * i], fused->xyz_world[3 * i + 1], fused->xyz_world[3 * i + 2]);
    const Eigen::Vector3f p = T_robot_world * pw;
    const uint8_t f = fused->flags[i];
    const bool valid = (f & fu::FlagTemperature) && !(f & fu::FlagMixedEdge) && std::isfinite(fused->temperature_c[i]);
    t.cloud.points.push_back(p);
    t.cloud.temperature.push_back(valid ? fused->temperature_c[i] : NAN);
    io.x.push_back(p.x()), io.y.push_back(p.y()), io.z.push_back(p.z());
    temp.push_back(valid ? fused->temperature_c[i] : NAN);
    t.with_temperature += valid;
  }
  io.float_names = {"temperature"};
  io.float_values = {temp};
  t.points = fused->size();
  // The true pose at the sweep's start (nearest base reading).
  for (const auto& [s, T] : sc.truth)
    if (s <= fused->start_us) t.T_world_robot_true = T;
  return t;
}

// The registration's settings for both methods (the experiment's since issue 5).
Params corridorParams() {
  Params p;
  p.rejection.max_distance = 0.5;
  p.convergence.max_iterations = 100;
  p.threads = 2;
  p.method = Method::Thermo;
  return p;
}

// Returns beyond max_range_m are dropped (the corridor's ends, 11.6 m and 12.4 m away, would
// otherwise fix the translation along it).
PointCloud crop(const PointCloud& c, double max_range_m) {
  PointCloud o;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.points[i].norm() <= max_range_m) o.points.push_back(c.points[i]), o.temperature.push_back(c.temperature[i]);
  return o;
}

// voxelDownsample anchors its grid at the cloud's lowest corner; a lone point placed 1 m + d below
// it moves the grid by d (its own voxel is dropped again).
PointCloud voxelShifted(const PointCloud& c, double voxel_m, const Eigen::Vector3f& d) {
  PointCloud x = c;
  Eigen::Vector3f lo = x.points.front();
  for (const auto& q : x.points) lo = lo.cwiseMin(q);
  const Eigen::Vector3f anchor = lo - Eigen::Vector3f::Constant(1.0f) - d;
  x.points.push_back(anchor);
  x.temperature.push_back(NAN);
  PointCloud v = voxelDownsample(x, voxel_m), o;
  for (size_t i = 0; i < v.size(); ++i)
    if ((v.points[i] - anchor).norm() > 0.5f) o.points.push_back(v.points[i]), o.temperature.push_back(v.temperature[i]);
  return o;
}

// warm_voxel_m > 0 (a study): the points with a valid temperature down-sampled on their own, on a grid
// of that size, the others on voxel_m (both grids shifted by d).
PointCloud downsample(const PointCloud& c, double voxel_m, double warm_voxel_m, const Eigen::Vector3f& d) {
  if (!(warm_voxel_m > 0)) return voxelShifted(c, voxel_m, d);
  PointCloud warm, rest;
  for (size_t i = 0; i < c.size(); ++i) {
    PointCloud& to = std::isfinite(c.temperature[i]) ? warm : rest;
    to.points.push_back(c.points[i]), to.temperature.push_back(c.temperature[i]);
  }
  PointCloud o = rest.empty() ? rest : voxelShifted(rest, voxel_m, d);
  if (!warm.empty()) {
    const PointCloud w = voxelShifted(warm, warm_voxel_m, d);
    o.points.insert(o.points.end(), w.points.begin(), w.points.end());
    o.temperature.insert(o.temperature.end(), w.temperature.begin(), w.temperature.end());
  }
  return o;
}

// Thermo-ICP on one pair of cropped sweeps (target: stop 1, source: stop 2, robot frames) with the
// experiment's settings: from the identity (as the headline) and from the true pose (where the
// cost's minimum lies, whatever the path to it); with grids > 0 also on that many shifted voxel
// grids (quasi-random offsets within a voxel), the error along the corridor per grid.
Json thermoStudy(const PointCloud& target_full, const PointCloud& source_full, const Eigen::Matrix4d& truth, double voxel_m,
                 int grids, double warm_voxel_m = 0) {
  const PointCloud tg = warm_voxel_m > 0 ? downsample(target_full, voxel_m, warm_voxel_m, Eigen::Vector3f::Zero())
                                         : voxelDownsample(target_full, voxel_m);
  const PointCloud sr = warm_voxel_m > 0 ? downsample(source_full, voxel_m, warm_voxel_m, Eigen::Vector3f::Zero())
                                         : voxelDownsample(source_full, voxel_m);
  const Eigen::Vector3d trm = truth.topRightCorner<3, 1>() * 1000;
  const Params q = corridorParams();
  Json row = Json::object();
  if (grids > 0) {
    Json ex_mm = Json::array();
    double sum = 0, sum2 = 0, worst = 0;
    for (int k = 1; k <= grids; ++k) {
      auto frac = [](double v) { return v - std::floor(v); };
      const Eigen::Vector3f d = float(voxel_m) * Eigen::Vector3f(float(frac(k * 0.6180339887)), float(frac(k * 0.4142135624)),
                                                                 float(frac(k * 0.7320508076)));
      const Result r = registerClouds(downsample(source_full, voxel_m, warm_voxel_m, d), downsample(target_full, voxel_m, warm_voxel_m, d), q);
      const double e = r.T_target_source(0, 3) * 1000 - trm.x();
      ex_mm.push(Json::fixed(e, 3));
      sum += e, sum2 += e * e, worst = std::max(worst, std::abs(e));
    }
    const double mean = sum / grids;
    row.set("grid_thermo_error_x_mm", std::move(ex_mm));
    row.set("grid_thermo_error_x_mean_mm", Json::fixed(mean, 3));
    row.set("grid_thermo_error_x_sd_mm", Json::fixed(std::sqrt(std::max(0.0, sum2 / grids - mean * mean)), 3));
    row.set("grid_thermo_error_x_worst_mm", Json::fixed(worst, 3));
  }
  for (const bool from_truth : {false, true}) {
    const Result r = from_truth ? registerClouds(sr, tg, q, truth) : registerClouds(sr, tg, q);
    const Eigen::Vector3d t = r.T_target_source.topRightCorner<3, 1>() * 1000;
    const std::string k = from_truth ? "from_truth_" : "";
    row.set(k + "thermo_error_mm", Json::fixed((t - trm).norm(), 3));
    row.set(k + "thermo_error_vector_mm", vec3(t - trm, 3));
    row.set(k + "thermo_yaw_error_deg", Json::fixed(yawDeg(r.T_target_source) - yawDeg(truth), 4));
    row.set(k + "thermo_iterations", r.iterations);
  }
  row.set("valid_temperatures", Json::array({Json(tg.validTemperatureCount()), Json(sr.validTemperatureCount())}));
  row.set("points", Json::array({Json(tg.size()), Json(sr.size())}));
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  static const char* const kUsage =
      "usage: rc-experiment-corridor --root REPO --out FILE.json [--clouds DIR] [--rig FILE] [--seed N]\n"
      "         [--voxel M (0.03)] [--calibration estimated|...] [--pan track|swing|fixed] [--pan-deg D]\n"
      "         [--pan-sweep-deg D] [--pan-speed-deg-s D] [--max-range M (6)] [--diag-true-chain 0|1]\n"
      "         [--diag-decompose 0|1] [--diag-grids N] [--from-clouds DIR [--clouds-suffix S] [--warm-voxel M]]\n"
      "The corridor experiment in process (tests/experiments/experiment_corridor.py drives it).\n";
  try {
    rc::cli::checkOptions(argc, argv, kUsage,
                          {"--root", "--out", "--clouds", "--rig", "--seed", "--voxel", "--calibration", "--pan-deg",
                           "--pan", "--diag-true-chain", "--diag-decompose", "--diag-grids", "--from-clouds", "--clouds-suffix", "--warm-voxel", "--pan-sweep-deg", "--pan-speed-deg-s", "--max-range"});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-corridor: %s\n", e.what());
    return 2;
  }
  std::string root = ".", out, clouds, rig_file, from_clouds, clouds_suffix;
  uint64_t seed = 1;
  double voxel = 0.03, max_range = 6.0;
  // --pan swing: the demo's former free swing (sweepPan(-1.2, 1.2, 1.0)). A fixed pan (--pan fixed
  // --pan-deg 65: midway between the warmer's bearings from the thermal camera at the two stops, 75
  // and 54 deg) is an easier study condition: the warmer is in view for the whole sweep.
  double pan_deg = 0, pan_sweep_deg = 1.2 * 180 / M_PI, pan_speed_deg_s = 180 / M_PI;
  std::string calibration = "estimated", pan_mode = "track";
  bool diag_true_chain = false, diag_decompose = false;
  double warm_voxel = 0;  // --warm-voxel M (with --from-clouds): the points with a temperature on their own grid
  int diag_grids = 0;  // --diag-grids N: with --diag-decompose, N shifted voxel grids per end variant
  try {  // a bad number is a usage error (exit 2), as an unknown option
    for (int i = 1; i + 1 < argc; i += 2) {
      const std::string a = argv[i];
      if (a == "--root") root = argv[i + 1];
      else if (a == "--out") out = argv[i + 1];
      else if (a == "--clouds") clouds = argv[i + 1];
      else if (a == "--rig") rig_file = argv[i + 1];
      else if (a == "--seed") seed = std::stoull(argv[i + 1]);
      else if (a == "--voxel") voxel = std::stod(argv[i + 1]);
      else if (a == "--calibration") calibration = argv[i + 1];
      else if (a == "--pan-deg") pan_deg = std::stod(argv[i + 1]);
      else if (a == "--pan") pan_mode = argv[i + 1];
      else if (a == "--diag-true-chain") diag_true_chain = std::string(argv[i + 1]) == "1";
      else if (a == "--diag-decompose") diag_decompose = std::string(argv[i + 1]) == "1";
      else if (a == "--diag-grids") diag_grids = std::stoi(argv[i + 1]);
      else if (a == "--from-clouds") from_clouds = argv[i + 1];
      else if (a == "--clouds-suffix") clouds_suffix = argv[i + 1];
      else if (a == "--warm-voxel") warm_voxel = std::stod(argv[i + 1]);
      else if (a == "--pan-sweep-deg") pan_sweep_deg = std::stod(argv[i + 1]);
      else if (a == "--pan-speed-deg-s") pan_speed_deg_s = std::stod(argv[i + 1]);
      else if (a == "--max-range") max_range = std::stod(argv[i + 1]);
      else {
        std::fprintf(stderr, "rc-experiment-corridor: unknown option %s\n", a.c_str());
        return 2;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-corridor: a bad option value (%s)\n", e.what());
    return 2;
  }
  if (diag_grids < 0) {
    std::fprintf(stderr, "rc-experiment-corridor: --diag-grids must be >= 0\n");
    return 2;
  }
  try {
    if (rig_file.empty()) rig_file = root + "/etc/rigs/rotating.conf";
    if (!(pan_sweep_deg >= 0) || !(pan_speed_deg_s > 0))
      throw std::invalid_argument("--pan-sweep-deg must be >= 0 and --pan-speed-deg-s > 0");
    if (pan_mode != "track" && pan_mode != "swing" && pan_mode != "fixed")
      throw std::invalid_argument("--pan must be track, swing or fixed");
    PanMotion pan;
    pan.centre_rad = pan_deg * M_PI / 180;
    if (pan_mode == "swing") {
      pan.amplitude_rad = pan_sweep_deg * M_PI / 180;
      pan.speed_rad_s = pan_speed_deg_s * M_PI / 180;
    } else if (pan_mode == "track") {
      // tools/demo.py pan_plan for the rotating rig, from the rig file's limits: the laser table
      // spins up from angle 0 at kWorldStartUs (ex::capture) at its MaxAccel, so its angle is
      // omega (t - t0 - omega / (2 accel)); one sweep (half a turn) lasts P = pi / omega.
      auto keys = rc::geometry::PropertiesFile::load(rig_file);
      const auto limits = rc::geometry::readRig(keys).actuator;
      const auto th = rc::geometry::readThermalMount(keys);
      const double omega = ex::CaptureConfig{}.table_speed_rad_s;
      pan.track = true;
      pan.tracking = ex::trackingPan(th, limits.max_accel_rad_s2, M_PI / omega);
    }
    const auto wall0 = std::chrono::steady_clock::now();
    if (!from_clouds.empty()) {
      // A study on the sweeps a run wrote with --clouds (DIR/corridor_target{S}.ply, corridor_source{S}.ply):
      // Thermo-ICP as the experiment runs it at --voxel, from the identity and from the nominal
      // relative pose of the stops (the truth to well below a millimetre), and on --diag-grids
      // shifted grids. No simulation.
      auto load = [&](const std::string& name) {
        return rc::reg::fromIoCloud(rc::io::readPly(from_clouds + "/" + name + clouds_suffix + ".ply"));
      };
      const PointCloud tg = crop(load("corridor_target"), max_range), sr = crop(load("corridor_source"), max_range);
      const Eigen::Matrix4d truth = rc::geometry::fromXyzRpy(-0.2, 0, 0, 0, 0, 10.0 * M_PI / 180).matrix();
      Json j = thermoStudy(tg, sr, truth, voxel, diag_grids, warm_voxel);
      j.set("from_clouds", from_clouds + " (" + (clouds_suffix.empty() ? std::string("headline") : clouds_suffix) + ")");
      j.set("voxel_m", voxel);
      if (warm_voxel > 0) j.set("warm_voxel_m", warm_voxel);
      j.set("seconds", Json::fixed(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(), 1));
      std::cout << j.dump() << "\n";
      if (!out.empty()) rc::io::writeJsonFile(out, j);
      return 0;
    }
    const std::string tmp = std::filesystem::temp_directory_path() / ("rc-corridor-" + std::to_string(::getpid()));
    std::filesystem::create_directories(tmp);
    // Origin of the experiment: on the centre line, 0.4 m before the warmer (x = 12 on the north wall).
    const Pose2 p1{11.6, 0, 0};
    const rc::geometry::Isometry3d T_r1_r2_nominal = rc::geometry::fromXyzRpy(-0.2, 0, 0, 0, 0, 10.0 * M_PI / 180);
    const rc::geometry::Isometry3d T_w_r2 = rc::geometry::fromXyzRpy(p1.x, p1.y, 0, 0, 0, 0) * T_r1_r2_nominal;
    const Pose2 p2{T_w_r2.translation().x(), T_w_r2.translation().y(), 10.0};
    // Independent noise for the two sweeps: seeds 2N-1 and 2N of the simulator's models.
    // --calibration estimated: the robot as assembled for this seed (tools/experiments/common/
    // sim_rig.hpp) and the rig its calibration estimates from simulated board captures of it
    // (sim_calibration.hpp); rig-file: the rig file for the renderer and the fusion (exact).
    std::optional<ex::RigTruth> truth_rig;
    std::optional<ex::SimCalibration> calib;
    Json cal_json = Json::object();
    if (calibration == "estimated") {
      const ex::SimRig nominal = ex::nominalRig(rig_file);
      truth_rig = ex::assembleRig(nominal, seed);
      ex::SimCalibrationConfig calcfg;
      calcfg.scene_file = root + "/etc/scenes/calib-board.scene";
      calcfg.rgb = false;  // temperatures only
      calib = ex::calibrateSimulatedRig(nominal, *truth_rig, seed, calcfg);
      const auto e = ex::calibrationErrors(calib->rig, truth_rig->rig);
      cal_json.set("thermal_fx_rel", Json::sig(e.thermal_fx_rel, 4)).set("thermal_mount_mm", Json::fixed(e.thermal_mount_mm, 3));
      cal_json.set("thermal_mount_deg", Json::fixed(e.thermal_mount_deg, 4)).set("thermal_px_at_2m", Json::fixed(e.thermal_px_at_2m, 3));
      cal_json.set("thermal_clock_offset_s", truth_rig->thermal_clock_offset_s);
    } else if (calibration != "rig-file") {
      throw std::invalid_argument("--calibration must be estimated or rig-file");
    }
    const ex::RigTruth* rt = truth_rig ? &*truth_rig : nullptr;
    if (diag_true_chain && calib) {
      calib->rig.chain = truth_rig->rig.chain;
      calib->rig.T_robot_head = truth_rig->rig.T_robot_head;
    }
    const ex::SimRig* rf = calib ? &calib->rig : nullptr;
    const StopCapture c1 = captureStop(root, rig_file, p1, 2 * seed - 1, pan, tmp, rt);
    const StopCapture c2 = captureStop(root, rig_file, p2, 2 * seed, pan, tmp, rt);
    std::filesystem::remove_all(tmp);
    Taken s1 = fuseStop(c1, rf), s2 = fuseStop(c2, rf);
    // Returns beyond max_range are dropped (the corridor's ends, 11.6 m and 12.4 m away, would
    // otherwise fix the translation along it).
    if (!clouds.empty()) {
      std::filesystem::create_directories(clouds);
      rc::io::writePly(clouds + "/corridor_target.ply", s1.io);
      rc::io::writePly(clouds + "/corridor_source.ply", s2.io);
    }
    const PointCloud target = voxelDownsample(crop(s1.cloud, max_range), voxel), source = voxelDownsample(crop(s2.cloud, max_range), voxel);
    // Truth: the true relative pose of the two stops (the base settles on the floor: the nominal
    // (-0.2, 0, 0, 10 deg) to well below a millimetre).
    const Eigen::Matrix4d truth = (s1.T_world_robot_true.inverse() * s2.T_world_robot_true).matrix();
    Params p = corridorParams();
    p.method = Method::PointToPoint;
    const Result icp = registerClouds(source, target, p);
    p.method = Method::Thermo;
    const Result th = registerClouds(source, target, p);
    // --diag-decompose: the same captured data fused again with parts of the estimated rig swapped
    // for the truth, Thermo-ICP from the identity (as the headline) and from the true pose (where
    // the cost's minimum lies, whatever the path to it). A diagnostic: it reads the truth.
    Json decompose = Json::object();
    if (diag_decompose && calib) {
      auto thermoRow = [&](const Taken& x, const Taken& y, int grids) {
        const Eigen::Matrix4d tru = (x.T_world_robot_true.inverse() * y.T_world_robot_true).matrix();
        return thermoStudy(crop(x.cloud, max_range), crop(y.cloud, max_range), tru, voxel, grids);
      };
      const ex::SimRig& est = calib->rig;
      const ex::SimRig& tru = truth_rig->rig;
      ex::SimRig true_laser = est, true_chain = est, true_head = est, true_thermal = est;
      true_laser.chain = true_chain.chain = tru.chain;
      true_laser.T_robot_head = true_head.T_robot_head = tru.T_robot_head;
      true_thermal.T_robot_pan = tru.T_robot_pan;
      true_thermal.T_pan_thermal = tru.T_pan_thermal;
      true_thermal.thermal_model = tru.thermal_model;
      decompose.set("estimated", thermoRow(s1, s2, diag_grids));
      decompose.set("true_laser_chain_and_head", thermoRow(fuseStop(c1, &true_laser), fuseStop(c2, &true_laser), diag_grids));
      decompose.set("true_laser_chain", thermoRow(fuseStop(c1, &true_chain), fuseStop(c2, &true_chain), 0));
      decompose.set("true_laser_head", thermoRow(fuseStop(c1, &true_head), fuseStop(c2, &true_head), 0));
      decompose.set("true_thermal_mount_and_lens", thermoRow(fuseStop(c1, &true_thermal), fuseStop(c2, &true_thermal), 0));
      Taken r1 = fuseStop(c1, &tru), r2 = fuseStop(c2, &tru);
      decompose.set("true_rig", thermoRow(r1, r2, diag_grids));
      if (!clouds.empty()) {
        std::filesystem::create_directories(clouds);
        rc::io::writePly(clouds + "/corridor_target_true_rig.ply", r1.io);
        rc::io::writePly(clouds + "/corridor_source_true_rig.ply", r2.io);
      }
    }
    const Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // the corridor's axis in the target (robot 1) frame
    bool icp_deg = false;
    Eigen::Vector3d deg_dir = Eigen::Vector3d::Zero();
    for (const auto& d : icp.degeneracy.directions)
      if (d.is_translation && std::abs(d.translation.dot(axis)) > 0.9) {
        icp_deg = true;
        deg_dir = d.translation;
      }
    if (!icp_deg && !icp.degeneracy.directions.empty()) deg_dir = icp.degeneracy.directions[0].translation;
    const Eigen::Vector3d ti = icp.T_target_source.topRightCorner<3, 1>() * 1000, tt = th.T_target_source.topRightCorner<3, 1>() * 1000;
    const Eigen::Vector3d tr = truth.topRightCorner<3, 1>() * 1000;
    const double truth_yaw = yawDeg(truth);
    Json j = Json::object();
    j.set("seed", int64_t(seed));
    j.set("truth_translation_mm", vec3(tr, 3));
    j.set("truth_yaw_deg", Json::fixed(truth_yaw, 4));
    j.set("icp_translation_mm", vec3(ti, 3));
    j.set("icp_yaw_deg", Json::fixed(yawDeg(icp.T_target_source), 4));
    j.set("icp_error_mm", Json::fixed((ti - tr).norm(), 3));
    j.set("icp_rotation_error_deg", Json::fixed(rotationErrorDeg(icp.T_target_source, truth), 4));
    j.set("icp_iterations", icp.iterations);
    j.set("thermo_translation_mm", vec3(tt, 3));
    j.set("thermo_yaw_deg", Json::fixed(yawDeg(th.T_target_source), 4));
    j.set("thermo_error_mm", Json::fixed((tt - tr).norm(), 3));
    j.set("thermo_yaw_error_deg", Json::fixed(std::abs(yawDeg(th.T_target_source) - truth_yaw), 4));
    j.set("thermo_rotation_error_deg", Json::fixed(rotationErrorDeg(th.T_target_source, truth), 4));
    j.set("thermo_iterations", th.iterations);
    j.set("thermo_K", Json::sig(th.K, 6));
    j.set("icp_degenerate", icp_deg);
    j.set("degenerate_direction", vec3(deg_dir, 3));
    j.set("icp_degeneracy_relative_eigenvalue",
          Json::sig(icp.degeneracy.directions.empty() ? 1.0 : icp.degeneracy.directions[0].relative, 3));
    j.set("thermo_degenerate", th.degeneracy.degenerate);
    j.set("source_points", source.size());
    j.set("target_points", target.size());
    j.set("source_valid_temperatures", source.validTemperatureCount());
    j.set("target_valid_temperatures", target.validTemperatureCount());
    j.set("fused_points", Json::array({Json(s1.points), Json(s2.points)}));
    j.set("fused_with_temperature", Json::array({Json(s1.with_temperature), Json(s2.with_temperature)}));
    j.set("thermal_frames", Json::array({Json(s1.thermal_frames), Json(s2.thermal_frames)}));
    j.set("hot_threshold_c", Json::array({Json::fixed(s1.hot_threshold_c, 2), Json::fixed(s2.hot_threshold_c, 2)}));
    j.set("voxel_m", voxel);
    j.set("max_range_m", max_range);
    {
      char b[160];
      if (pan.track)
        std::snprintf(b, sizeof b, "tracking the laser's front crossing: %.0f..%.0f deg at %.4f rad/s, legs of %.2f s",
                      pan.tracking.lo_rad * 180 / M_PI, pan.tracking.hi_rad * 180 / M_PI, pan.tracking.speed_rad_s,
                      pan.tracking.period_s);
      else if (pan.amplitude_rad > 0)
        std::snprintf(b, sizeof b, "swinging %.1f..%.1f deg at %.1f deg/s", pan_deg - pan_sweep_deg, pan_deg + pan_sweep_deg,
                      pan_speed_deg_s);
      else
        std::snprintf(b, sizeof b, "fixed at %.1f deg", pan_deg);
      j.set("thermal_pan", std::string(b));
    }
    j.set("rig_file", rig_file);
    j.set("calibration", calibration == "estimated" ? "estimated (calibrateSimulatedRig on the assembled rig)"
                                                    : "rig file (the renderer's own: exact)");
    if (calibration == "estimated") j.set("calibration_errors", cal_json);
    if (diag_true_chain) j.set("diag_true_chain", true);
    if (diag_decompose && calib) j.set("diag_decompose", decompose);
    j.set("temperatures", "rendered thermal frames fused by rc::fusion::StreamFusion (etc/fusion.conf defaults)");
    j.set("seconds", Json::fixed(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(), 1));
    std::cout << j.dump() << "\n";
    std::cerr << "icp degeneracy: " << icp.degeneracy.describe() << "\n";
    if (!out.empty()) rc::io::writeJsonFile(out, j);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-corridor: error: %s\n", e.what());
    return 1;
  }
}
