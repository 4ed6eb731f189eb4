// rc-experiment-wide-area: the thermography paper's building-floor experiment, in process
// (libs/simulation's World + rc::sim::Renderer + the fusion component's core over rc_fusion, no Ice). The
// Kenaf drives etc/scenes/wide-area-moving.path (three rooms and a corridor) without stopping while
// the table turns at 6 rpm (one sweep every 10 s) and the thermal camera pans back and forth;
// every sweep is fused as the component fuses it (rc::fusion::StreamFusion: smoothing, chunked fusion,
// automatic hot threshold, victims merged across sweeps) with gyro-based 3D odometry.
//
// Found victims are matched to the scene's (victim primitives vN/...): a found victim within
// match_m of a true one's body centre (the centre of its parts' bounds) finds it; an unmatched
// found victim is a false positive. Positions are compared in the world frame (the odometer is
// set to the true start pose, so the odometry frame starts on the world frame and its drift
// counts), and also in the odometry frame of the sweep that first saw the victim (drift removed).
//
// Three victim pipelines are scored (the headline keys are the first):
//  - "mapped": the desktop's way. Every fused sweep also goes to rc::mapping::Mapper (as the mapper
//    component gets it: icp_odometry_loop, p2plane, etc/mapper.conf's defaults); the victim
//    evidence of each sweep (rc::fusion::victimEvidence: the points around its hot points) is
//    moved by that sweep's correction T_map_odom = T_map_robot * T_odom_robot^-1 and the victims are
//    detected once over all sweeps' evidence together (rc::fusion::detectVictims, body estimate).
//  - "accumulated": the same evidence accumulated in the odometry frame (no correction).
//  - "core": StreamFusion::victims() (per-sweep detections merged by distance, odometry frame), what
//    the fusion component publishes.
// A victim's position is Victim::centre_world (the body estimate: laser points grown from the hot
// cluster above the fitted floor, completed to body length towards a hidden end); the truth is
// the centre of the axis-aligned box of the victim's primitives (trueVictims), the same kind of
// box, so the comparison is like for like.
//
// The robot is the rig file's rig as assembled for the seed (common/sim_rig.hpp); the pipeline's
// rig is the calibration's estimate from simulated board captures of that robot
// (common/sim_calibration.hpp). A second pass over a second capture (the same seed: the same data)
// fuses with the exact rig and the frames' exposure stamps (diag_exact_calibration_* keys).
//
// Usage: rc-experiment-wide-area --root REPO --out FILE.json [--top PNG] [--binarised PNG] [--seed N]
//        [--rig etc/rigs/rotating-wide-area.conf] [--path FILE] [--diag-exact 0|1]
//        [--diag-true-chain 0|1]  (a diagnostic: the estimated rig with the laser's true chain and
//        head, which no calibration estimates yet; the headline keys then measure that rig)
//        [--placement hand-eye|drawing]  the laser's rigid placement on the robot: hand-eye (the
//        default) runs the pipeline twice on the same captured data: first with the drawing's
//        placement (Rig.RobotFromHead; keys diag_drawing_placement_*), then with the placement
//        rc::calibration::estimatePlacementHandEye finds from the first pass's registrations against
//        the odometry (placement_handeye; the cameras, calibrated against the laser, moved with it);
//        drawing: one pass with the drawing's placement. [--placement-iterations N] (default 1:
//        N estimates, each on the pass the previous one corrected) [--record 0|1] (1: keep the
//        first pass's capture in memory for the later passes; 0: capture again, the same data)
//        [--handeye-rotation-sigma R]
//        [--handeye-translation-sigma M] (its options) [--handeye-mid-frames 1|0] (1, the default:
//        each pair between the two sweeps' mean-stamp frames, MotionPair::*_start_mid; 0: between
//        their start frames, the former method; diag_placement_handeye_start_frames: that
//        estimate on the same pairs and the placement error it would leave)
//        [--diag-true-placement 0|1]  (a diagnostic: the estimated chain's shape, placed on the robot
//        by the best rigid fit of its points to the true chain's (T_robot_head_true * T_fit), the
//        cameras moved with it: what the placement's error costs). placement_error_drawing and
//        placement_error: the drawing's and the final pass's placement against that fit (truth).
//   studies (not the experiment's settings): [--mapper-mode icp_odometry_loop|icp_odometry|odometry|icp]
//        [--no-body] [--body-cold-margin C] [--body-grow M] [--body-top-margin M] [--max-s S] [--match-m M]
#include "sim_calibration.hpp"
#include "sim_capture.hpp"
#include "sim_fusion.hpp"
#include "turbo.hpp"

#include <rc/cli/args.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/laser_mount_placement.hpp>
#include <rc/calibration/placement_rig.hpp>
#include <rc/io/json.hpp>

#include <rc/fusion/stream_fusion.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/terrain.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>

namespace fu = rc::fusion;
namespace ex = rc::experiments;
using rc::fusion::StreamFusion;

namespace {

std::string arg(int argc, char** argv, const std::string& key, const std::string& def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == key) return argv[i + 1];
  return def;
}

struct TrueVictim {
  std::string name;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d centre() const { return 0.5 * (lo + hi); }
};

std::vector<TrueVictim> trueVictims(const rc::sim::Scene& scene) {
  // Victims are the composite objects (primitives "vN/part"), in the order the scene gives them.
  std::vector<TrueVictim> out;
  for (const auto& n : scene.namedBounds())
    if (n.parts) out.push_back({n.name, n.bounds.min, n.bounds.max});
  return out;
}

// A found victim as scored (from rc::fusion::Victim or the core's TrackedVictim).
struct FoundVictim {
  Eigen::Vector3d centre, min, max;
  float peak_c, mean_c;
  int points, body_points;
  double completed_m;
  std::vector<int64_t> stamps;
};

// Top-view rasters: per pixel the highest point below z_max (its temperature, or hot flag).
struct TopView {
  double x0, y0, res;
  int W, H;
  std::vector<float> z, t;
  std::vector<uint8_t> hot, any;
  TopView(double x0_, double y0_, double x1, double y1, double r) : x0(x0_), y0(y0_), res(r) {
    W = int((x1 - x0) / res) + 1;
    H = int((y1 - y0) / res) + 1;
    z.assign(size_t(W) * H, -1e9f);
    t.assign(size_t(W) * H, NAN);
    hot.assign(size_t(W) * H, 0);
    any.assign(size_t(W) * H, 0);
  }
  void add(const fu::FusedCloud& c, double z_max) {
    for (size_t i = 0; i < c.size(); ++i) {
      const float x = c.xyz_world[3 * i], y = c.xyz_world[3 * i + 1], zz = c.xyz_world[3 * i + 2];
      if (!(zz < z_max) || (c.flags[i] & fu::FlagMixedEdge)) continue;
      const int u = int((x - x0) / res), v = int((y - y0) / res);
      if (u < 0 || v < 0 || u >= W || v >= H) continue;
      const size_t p = size_t(H - 1 - v) * W + u;
      any[p] = 1;
      if (c.flags[i] & fu::FlagHot) hot[p] = 1;
      if (zz > z[p]) {
        z[p] = zz;
        if (c.flags[i] & fu::FlagTemperature) t[p] = c.temperature_c[i];
      }
    }
  }
  cv::Point px(double x, double y) const { return {int((x - x0) / res), H - 1 - int((y - y0) / res)}; }
};

}  // namespace

int main(int argc, char** argv) {
  try {
    rc::cli::checkOptions(
        argc, argv,
        "usage: rc-experiment-wide-area --root REPO --out FILE.json [--top PNG] [--binarised PNG] [--seed N]\n"
        "         [--rig etc/rigs/rotating-wide-area.conf] [--path FILE] [--match-m M] [--max-s S]\n"
        "         [--diag-exact 0|1] [--diag-true-chain 0|1] [--diag-true-placement 0|1]\n"
        "         [--placement hand-eye|drawing] [--placement-iterations N] [--record 0|1] [--handeye-mid-frames 1|0]\n"
        "         [--handeye-rotation-sigma RAD] [--handeye-translation-sigma M]\n"
        "  studies: [--mapper-mode icp_odometry_loop|icp_odometry|odometry|icp] [--body-cold-margin C]\n"
        "           [--body-grow M] [--body-top-margin M]\n"
        "The wide-area experiment in process (the header of wide_area.cpp says what each key measures).\n",
        {"--root", "--out", "--top", "--binarised", "--seed", "--match-m", "--path", "--rig", "--diag-exact",
         "--diag-true-chain", "--diag-true-placement", "--mapper-mode", "--max-s", "--body-cold-margin", "--body-grow",
         "--body-top-margin", "--placement", "--placement-iterations", "--record", "--handeye-mid-frames", "--handeye-rotation-sigma",
         "--handeye-translation-sigma"});
    const std::string root = arg(argc, argv, "--root", ".");
    const std::string out_path = arg(argc, argv, "--out", "");
    const std::string top_png = arg(argc, argv, "--top", "");
    const std::string bin_png = arg(argc, argv, "--binarised", "");
    const uint64_t seed = std::stoull(arg(argc, argv, "--seed", "1"));
    const double match_m = std::stod(arg(argc, argv, "--match-m", "1.0"));

    ex::CaptureConfig cc;
    cc.scene_file = root + "/etc/scenes/wide-area.scene";
    cc.path_file = root + "/etc/scenes/" + arg(argc, argv, "--path", "wide-area-moving.path");
    cc.rig_file = arg(argc, argv, "--rig", root + "/etc/rigs/rotating-wide-area.conf");
    cc.seed = seed;
    cc.pan_rad = 0;
    cc.pan_sweep_rad = 60 * M_PI / 180;  // the thermal camera swinging +-60 deg, one period in 8 s
    cc.pan_sweep_period_s = 8.0;
    // The robot as assembled, and the rig its calibration estimates (common/sim_calibration.hpp).
    const ex::SimRig nominal = ex::nominalRig(cc.rig_file);
    cc.rig_truth = ex::assembleRig(nominal, seed);
    const bool exact_pass = arg(argc, argv, "--diag-exact", "1") == "1";
    ex::SimCalibrationConfig calcfg;
    calcfg.scene_file = root + "/etc/scenes/calib-board.scene";
    calcfg.rgb = false;  // temperatures only
    std::cerr << "wide-area: seed " << seed << ": calibrating the simulated rig\n";
    const ex::SimCalibration calib = ex::calibrateSimulatedRig(nominal, *cc.rig_truth, seed, calcfg);
    const auto cal_err = ex::calibrationErrors(calib.rig, cc.rig_truth->rig);
    cc.thermal_samples_per_axis = 3;
    // The run: until the path ends (from a dry run of the robot), plus one sweep.
    {
      auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(cc.scene_file));
      auto path = rc::sim::Path::load(cc.path_file);
      rc::sim::RobotSim robot = rc::sim::RobotSim::fromPath(rc::sim::RobotConfig::kenaf(),
                                                            rc::sim::Terrain::fromScene(scene), path, ex::kWorldStartUs);
      const auto done = robot.runPath(ex::kWorldStartUs + 3'600'000'000LL);
      if (!done) throw std::runtime_error("the path does not finish within an hour");
      const double max_s = std::stod(arg(argc, argv, "--max-s", "1e9"));
      cc.t_end_us = std::min<int64_t>(*done + 10'000'000, ex::kWorldStartUs + int64_t(max_s * 1e6));
    }
    cc.t_begin_us = ex::kWorldStartUs;
    const int64_t sweep_us = 10'000'000;  // 6 rpm: one turn of the table

    // One run of the pipeline over the capture: `prig` is the pipeline's rig; exposure_stamps: the
    // thermal frames stamped at their true exposure (the exact pass) instead of the camera's clock.
    // record: keep every capture step (a copy) for a later pass; replay: run on those instead of
    // capturing (the same robot's same data); pairs: the mapper's accepted sequential registrations
    // with the odometry's motion over the same interval (the hand-eye calibration's input).
    auto experiment = [&](const ex::SimRig& prig, bool exposure_stamps, bool pictures, const std::string& prefix,
                          rc::io::Json& js, std::vector<ex::Capture>* record, const std::vector<ex::Capture>* replay,
                          std::vector<rc::calibration::MotionPair>* pairs) {
    // The fusion component's core, configured as etc/fusion.conf does by default.
    std::unique_ptr<StreamFusion> core;
    const auto victims_true = trueVictims(rc::sim::Scene::load(cc.scene_file));
    TopView top(-0.5, -6.5, 24.5, 6.5, 0.03);
    ex::SweepCursor cursor;
    cursor.sweep_us = sweep_us;
    int sweeps_fused = 0;
    size_t points_total = 0, points_with_t = 0;
    std::vector<float> thresholds;
    std::map<std::string, int> hot_rules;
    std::vector<double> ashman;
    std::vector<std::pair<int64_t, Eigen::Isometry3d>> odom_truth_offset;  // T_world_odom at stamps
    // The victims' settings (the core's defaults, body estimate on unless --no-body).
    fu::VictimConfig victim_cfg;
    for (int i = 1; i < argc; ++i)
      if (std::string(argv[i]) == "--no-body") victim_cfg.body.enabled = false;
    victim_cfg.body.cold_margin_c = std::stod(arg(argc, argv, "--body-cold-margin", std::to_string(victim_cfg.body.cold_margin_c)));
    victim_cfg.body.grow_radius_m = std::stod(arg(argc, argv, "--body-grow", std::to_string(victim_cfg.body.grow_radius_m)));
    victim_cfg.body.top_margin_m = std::stod(arg(argc, argv, "--body-top-margin", std::to_string(victim_cfg.body.top_margin_m)));
    std::vector<fu::FusedCloud> evidence;  // per sweep, odometry frame
    // The desktop's mapper (etc/mapper.conf defaults).
    rc::mapping::MapperConfig mcfg;
    mcfg.mode = rc::mapping::parseMode(arg(argc, argv, "--mapper-mode", "icp_odometry_loop"));
    rc::mapping::Mapper mapper(mcfg, mcfg.mode == rc::mapping::MapperMode::Odometry ? nullptr
                                                                                     : rc::mapping::makeRegistrar(mcfg.registration));
    int mapper_rejected = 0;
    // The hand-eye pairs (rc::calibration::PlacementMotions, as rc-calibrate laser-placement forms
    // them): the mapper's accepted sequential registrations against the odometry's motion, each
    // between the two sweeps' mean-stamp frames (MotionPair::*_start_mid), from the odometry the
    // fusion is fed.
    rc::calibration::PlacementMotions motions;
    auto on_fused = [&](const fu::FusedCloud& c) {
      ++sweeps_fused;
      points_total += c.size();
      for (auto f : c.flags) points_with_t += (f & fu::FlagTemperature) != 0;
      thresholds.push_back(c.hot_threshold_c);
      {  // The automatic hot rule's decision for this sweep (logged in the JSON).
        std::vector<float> valid;
        for (size_t i = 0; i < c.size(); ++i)
          if (c.flags[i] & fu::FlagTemperature) valid.push_back(c.temperature_c[i]);
        try {
          const auto d = fu::decideHotThreshold(valid, fu::HotThresholdConfig{});
          hot_rules[d.ruleName()]++;
          ashman.push_back(d.ashman_d);
        } catch (const fu::InvalidInput&) {
          hot_rules["too_few"]++;
        }
      }
      top.add(c, 1.8);
      evidence.push_back(fu::victimEvidence(c, victim_cfg));
      const auto r = mapper.addSweep(ex::mappingSweep(c));
      if (r.report && !r.report->accepted) ++mapper_rejected;
      const size_t paired = motions.pairs().size();
      motions.addMapperResult(r, c);
      if (pairs && motions.pairs().size() > paired) pairs->push_back(motions.pairs().back());
      if (!r.warning.empty()) std::cerr << "wide-area: mapper: " << r.warning << "\n";
    };
    auto step = [&](ex::Capture& cap, int64_t t) {
      if (!core) {
        const fu::LaserRig rig = ex::fusionLaserRig(prig, cap.spec);
        // The component's configuration (the library's defaults = etc/fusion.conf) with this
        // rig's mounts and lenses (the calibration's estimate, or the truth in the exact pass).
        fu::StreamFusionConfig cfg;
        ex::setInProcessAssembly(cfg.assembly, prig);
        cfg.assembly.max_frames = 200;
        cfg.victims.detection = victim_cfg;
        core = std::make_unique<StreamFusion>(rig, cfg);
        cursor.t0_us = ex::kWorldStartUs + 100'000;  // the odometry starts with the first base reading
      }
      for (const auto& o : cap.odom) {
        odom_truth_offset.emplace_back(o.stamp_us, o.T_world_robot_true * o.T_odom_robot.inverse());
        motions.addOdometry(o.stamp_us, o.T_odom_robot);
      }
      ex::feedStreamFusion(*core, cap, prig.thermal_model, cursor, exposure_stamps, on_fused);
      (void)t;
    };
    if (replay) {
      for (const auto& c : *replay) {
        ex::Capture copy = c;
        step(copy, 0);
      }
    } else {
      ex::capture(cc, [](int64_t t) { std::cerr << "wide-area: t = " << (t - ex::kWorldStartUs) * 1e-6 << " s\n"; },
                  [&](ex::Capture& cap, int64_t t) {
                    if (record) record->push_back(cap);
                    step(cap, t);
                  });
    }
    ex::finishSweeps(*core, cursor);
    core->process(StreamFusion::Clock::now() + std::chrono::hours(2), on_fused);

    // Score.
    auto offsetAt = [&](int64_t t) {
      auto it = std::lower_bound(odom_truth_offset.begin(), odom_truth_offset.end(), t,
                                 [](const auto& a, int64_t s) { return a.first < s; });
      if (it == odom_truth_offset.end()) --it;
      return it->second;
    };
    // The mapper's correction per sweep start (identity for unmapped pipelines).
    std::map<int64_t, Eigen::Isometry3d> correction;  // start_us -> T_map_odom
    for (const auto& p : mapper.poses()) correction[p.stamp_us] = p.T_world_robot * p.T_world_robot_odometry.inverse();
    struct Scored {
      int found = 0, false_positives = 0;
      double max_err = 0, max_err_xy = 0, max_err_local = 0;
      rc::io::Json truth_json = rc::io::Json::array(), found_json = rc::io::Json::array();
    };
    // frame_to_world(stamp): T_world_frame for "drift removed" (the victim's frame at the first
    // sweep that saw it, mapped onto the truth with that sweep's true pose).
    auto score = [&](const std::vector<FoundVictim>& found, const std::function<Eigen::Isometry3d(int64_t)>& frame_to_world) {
      Scored r;
      std::vector<int> matched_true(victims_true.size(), -1);
      std::vector<double> err_world(victims_true.size(), NAN), err_local(victims_true.size(), NAN);
      for (size_t j = 0; j < found.size(); ++j) {
        const auto& v = found[j];
        int best = -1;
        double bd = match_m;
        for (size_t i = 0; i < victims_true.size(); ++i) {
          const double d = (v.centre - victims_true[i].centre()).norm();
          if (d < bd) {
            bd = d;
            best = int(i);
          }
        }
        const Eigen::Vector3d local = frame_to_world(v.stamps.empty() ? 0 : v.stamps.front()) * v.centre;
        r.found_json.push(rc::io::Json::object()
                              .set("x", v.centre.x()).set("y", v.centre.y()).set("z", v.centre.z())
                              .set("size", rc::io::Json::array({(v.max - v.min).x(), (v.max - v.min).y(), (v.max - v.min).z()}))
                              .set("peak_c", v.peak_c).set("mean_c", v.mean_c).set("points", v.points)
                              .set("body_points", v.body_points).set("completed_m", v.completed_m)
                              .set("sweeps", v.stamps.size())
                              .set("matches", best >= 0 ? victims_true[size_t(best)].name : std::string("none")));
        if (best < 0 || matched_true[size_t(best)] >= 0) {
          ++r.false_positives;
          continue;
        }
        matched_true[size_t(best)] = int(j);
        err_world[size_t(best)] = bd;
        err_local[size_t(best)] = (local - victims_true[size_t(best)].centre()).norm();
      }
      for (size_t i = 0; i < victims_true.size(); ++i) {
        const auto c = victims_true[i].centre();
        const Eigen::Vector3d sz = victims_true[i].hi - victims_true[i].lo;
        rc::io::Json tv = rc::io::Json::object();
        tv.set("name", victims_true[i].name).set("x", c.x()).set("y", c.y()).set("z", c.z())
            .set("size", rc::io::Json::array({sz.x(), sz.y(), sz.z()})).set("found", matched_true[i] >= 0);
        if (matched_true[i] >= 0) {
          ++r.found;
          r.max_err = std::max(r.max_err, err_world[i]);
          r.max_err_local = std::max(r.max_err_local, err_local[i]);
          const auto& v = found[size_t(matched_true[i])];
          const double exy = (v.centre - c).head<2>().norm();
          r.max_err_xy = std::max(r.max_err_xy, exy);
          tv.set("error_m", err_world[i]).set("error_xy_m", exy).set("error_drift_removed_m", err_local[i]);
        }
        r.truth_json.push(tv);
      }
      return r;
    };
    auto fromLibrary = [](const std::vector<fu::Victim>& vs) {
      std::vector<FoundVictim> out;
      for (const auto& v : vs)
        out.push_back({v.centre_world, v.body_min, v.body_max, v.peak_c, v.mean_c, v.points, v.body_points, v.completed_m,
                       v.seen_stamps_us});
      return out;
    };
    // Pipeline "mapped": evidence moved by the mapper's corrections, detected together.
    std::vector<fu::FusedCloud> moved = evidence;
    for (auto& e : moved) {
      auto it = correction.find(e.start_us);
      if (it != correction.end()) fu::transformWorld(e, it->second);
    }
    auto detectAll = [&](const std::vector<fu::FusedCloud>& ev) {
      std::vector<const fu::FusedCloud*> ptrs;
      for (const auto& e : ev) ptrs.push_back(&e);
      return fromLibrary(fu::detectVictims(ptrs, victim_cfg));
    };
    const auto found_mapped = detectAll(moved);
    const auto found_accumulated = detectAll(evidence);
    std::vector<FoundVictim> found_core;
    for (const auto& v : core->victims())
      found_core.push_back({v.centroid, v.min, v.max, v.peak_c, v.mean_c, v.points, 0, 0, v.seen_stamps_us});
    const auto odomFrame = [&](int64_t t) { return offsetAt(t); };
    const auto mapFrame = [&](int64_t t) {
      auto it = correction.find(t);
      const Eigen::Isometry3d C = it == correction.end() ? Eigen::Isometry3d::Identity() : it->second;
      return Eigen::Isometry3d(offsetAt(t) * C.inverse());  // T_world_odom * T_odom_map
    };
    const Scored sm = score(found_mapped, mapFrame), sa = score(found_accumulated, odomFrame), sc = score(found_core, odomFrame);
    // The mapper's own error: position of every sweep start against the truth.
    double traj_max_map = 0, traj_max_odom = 0;
    for (const auto& p : mapper.poses()) {
      const Eigen::Isometry3d T_true = offsetAt(p.stamp_us) * p.T_world_robot_odometry;
      traj_max_map = std::max(traj_max_map, (T_true.translation() - p.T_world_robot.translation()).norm());
      traj_max_odom = std::max(traj_max_odom, (T_true.translation() - p.T_world_robot_odometry.translation()).norm());
    }
    const auto found = found_mapped;
    auto nan_or = [](int n, double v) { return n ? v : NAN; };
    const std::string& p = prefix;
    js.set(p + "victims_true", victims_true.size()).set(p + "victims_found", sm.found)
        .set(p + "false_positives", sm.false_positives).set(p + "max_position_error_m", nan_or(sm.found, sm.max_err))
        .set(p + "max_position_error_xy_m", nan_or(sm.found, sm.max_err_xy))
        .set(p + "max_position_error_drift_removed_m", nan_or(sm.found, sm.max_err_local));
    if (!p.empty()) {
      js.set(p + "accumulated_victims_found", sa.found).set(p + "accumulated_false_positives", sa.false_positives)
          .set(p + "accumulated_max_position_error_m", nan_or(sa.found, sa.max_err))
          .set(p + "trajectory_max_error_mapped_m", traj_max_map).set(p + "trajectory_max_error_odometry_m", traj_max_odom);
      return;
    }
    js.set("pipeline", "mapped")
        .set("accumulated_victims_found", sa.found).set("accumulated_false_positives", sa.false_positives)
        .set("accumulated_max_position_error_m", nan_or(sa.found, sa.max_err))
        .set("accumulated_max_position_error_drift_removed_m", nan_or(sa.found, sa.max_err_local))
        .set("core_victims_found", sc.found).set("core_false_positives", sc.false_positives)
        .set("core_max_position_error_m", nan_or(sc.found, sc.max_err))
        .set("core_max_position_error_drift_removed_m", nan_or(sc.found, sc.max_err_local))
        .set("mapper_mode", rc::mapping::modeName(mcfg.mode)).set("mapper_keyframes", mapper.keyframes())
        .set("mapper_loop_closures", mapper.loopClosures()).set("mapper_rejected_registrations", mapper_rejected)
        .set("trajectory_max_error_odometry_m", traj_max_odom).set("trajectory_max_error_mapped_m", traj_max_map)
        .set("body_estimate", victim_cfg.body.enabled)
        .set("sweeps_fused", sweeps_fused).set("points", points_total).set("points_with_temperature", points_with_t);
    if (!thresholds.empty()) {
      auto t = thresholds;
      std::sort(t.begin(), t.end());
      js.set("hot_threshold_c_median", t[t.size() / 2]);
    } else {
      js.set("hot_threshold_c_median", nullptr);
    }
    rc::io::Json rules = rc::io::Json::object();
    for (const auto& [k, v] : hot_rules) rules.set(k, v);
    js.set("hot_rule_sweeps", rules);
    if (!ashman.empty()) {
      auto t = ashman;
      std::sort(t.begin(), t.end());
      js.set("hot_rule_ashman_d_median", t[t.size() / 2]);
    }
    js.set("last_error", core->status().last_error).set("seed", seed);
    for (const auto& [name, sr] : {std::pair<const char*, const Scored*>{"mapped", &sm}, {"accumulated", &sa}, {"core", &sc}})
      js.set(name, rc::io::Json::object().set("truth", sr->truth_json).set("found", sr->found_json));

    if (!pictures) return;
    // Pictures.
    if (!top_png.empty() || !bin_png.empty()) {
      cv::Mat a(top.H, top.W, CV_8UC3, cv::Scalar(30, 30, 30)), b(top.H, top.W, CV_8UC3, cv::Scalar(30, 30, 30));
      const double lo = 15, hi = 40;
      for (int v = 0; v < top.H; ++v)
        for (int u = 0; u < top.W; ++u) {
          const size_t p = size_t(v) * top.W + u;
          if (!top.any[p]) continue;
          a.at<cv::Vec3b>(v, u) = std::isfinite(top.t[p]) ? ex::turbo((top.t[p] - lo) / (hi - lo)) : cv::Vec3b(90, 90, 90);
          b.at<cv::Vec3b>(v, u) = top.hot[p] ? cv::Vec3b(40, 40, 235) : cv::Vec3b(110, 110, 110);
        }
      for (const auto& tvv : victims_true) {
        const auto c = tvv.centre();
        cv::drawMarker(b, top.px(c.x(), c.y()), cv::Scalar(60, 230, 60), cv::MARKER_CROSS, 24, 2);
        cv::putText(b, tvv.name, top.px(c.x() + 0.3, c.y() + 0.3), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(60, 230, 60), 1);
      }
      for (const auto& v : found) {
        cv::circle(b, top.px(v.centre.x(), v.centre.y()), int(0.6 / top.res), cv::Scalar(0, 220, 255), 2);
        cv::rectangle(b, top.px(v.min.x(), v.min.y()), top.px(v.max.x(), v.max.y()), cv::Scalar(0, 220, 255), 1);
      }
      cv::putText(a, "top view (z < 1.8 m) by temperature, 15..40 degC; grey: no temperature", cv::Point(8, 18),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(230, 230, 230), 1);
      cv::putText(b, "binarised: hot (red); victims found (yellow), true (green cross)", cv::Point(8, 18),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(230, 230, 230), 1);
      if (!top_png.empty()) cv::imwrite(top_png, a);
      if (!bin_png.empty()) cv::imwrite(bin_png, b);
    }
    };
    rc::io::Json js = rc::io::Json::object();
    ex::SimRig pipeline_rig = calib.rig;
    const bool true_chain = arg(argc, argv, "--diag-true-chain", "0") == "1";
    if (true_chain) {
      pipeline_rig.chain = cc.rig_truth->rig.chain;
      pipeline_rig.T_robot_head = cc.rig_truth->rig.T_robot_head;
      js.set("diag_true_chain", true);
    }
    // The placement error of a rig's laser on the robot (a diagnostic: it reads the truth): the
    // rig's chain shape fitted rigidly to the true chain over every beam and table angle at 1-5 m,
    // T_err = (T_robot_head_true * T_fit) * T_robot_head^-1 (the rotation vector in robot axes).
    auto truePlacement = [&](const ex::SimRig& r) {
      std::vector<Eigen::Vector3d> a, b;
      for (double q = 0; q < 2 * M_PI; q += 5 * M_PI / 180)
        for (double th = -135 * M_PI / 180; th <= 135 * M_PI / 180; th += 5 * M_PI / 180)
          for (double rr = 1; rr <= 5; rr += 1) {
            a.push_back(r.chain.point(rr, th, q));
            b.push_back(cc.rig_truth->rig.chain.point(rr, th, q));
          }
      return Eigen::Isometry3d(cc.rig_truth->rig.T_robot_head * rc::calibration::rigidFit(a, b));
    };
    auto placementErrorJson = [&](const ex::SimRig& r) {
      const Eigen::Isometry3d T_err = truePlacement(r) * r.T_robot_head.inverse();
      const Eigen::AngleAxisd aa(T_err.rotation());
      const Eigen::Vector3d w = aa.axis() * aa.angle() * 1e3;
      return rc::io::Json::object()
          .set("mrad", aa.angle() * 1e3).set("mm", T_err.translation().norm() * 1e3)
          .set("rotvec_mrad", rc::io::Json::array({w.x(), w.y(), w.z()}));
    };
    // Moves the laser head and the mounts calibrated against the laser (the cameras) by C on the
    // robot: their relation to the laser is kept.
    auto placeHead = [](ex::SimRig& r, const Eigen::Isometry3d& C) {
      r.T_robot_head = C * r.T_robot_head;
      r.T_robot_pan = C * r.T_robot_pan;
      r.T_robot_rgb = C * r.T_robot_rgb;
    };
    js.set("placement_error_drawing", placementErrorJson(pipeline_rig));
    const std::string placement = arg(argc, argv, "--placement", "hand-eye");
    if (placement != "hand-eye" && placement != "drawing")
      throw std::invalid_argument("--placement must be hand-eye or drawing, not '" + placement + "'");
    rc::calibration::PlacementHandEyeOptions he_opt;
    he_opt.rotation_sigma_rad = std::stod(arg(argc, argv, "--handeye-rotation-sigma", std::to_string(he_opt.rotation_sigma_rad)));
    he_opt.translation_sigma_m = std::stod(arg(argc, argv, "--handeye-translation-sigma", std::to_string(he_opt.translation_sigma_m)));
    // --handeye-mid-frames 1 (default): each pair between the sweeps' mean-stamp frames
    // (MotionPair::*_start_mid); 0: between their start frames (the former method, a study).
    const std::string mid_frames = arg(argc, argv, "--handeye-mid-frames", "1");
    if (mid_frames != "0" && mid_frames != "1") throw std::invalid_argument("--handeye-mid-frames must be 0 or 1");
    auto startFrames = [](std::vector<rc::calibration::MotionPair> ps) {
      for (auto& p : ps) p.target_start_mid = p.source_start_mid = Eigen::Isometry3d::Identity();
      return ps;
    };
    auto handEyeJson = [](const rc::calibration::PlacementHandEyeResult& r) {
      const Eigen::AngleAxisd aa(r.X.rotation());
      const Eigen::Vector3d w = aa.axis() * aa.angle() * 1e3;
      const Eigen::Vector3d t = r.X.translation() * 1e3;
      return rc::io::Json::object()
          .set("rotvec_mrad", rc::io::Json::array({w.x(), w.y(), w.z()}))
          .set("rotation_sigma_mrad", rc::io::Json::array({r.rotation_sigma_rad.x() * 1e3, r.rotation_sigma_rad.y() * 1e3,
                                                            r.rotation_sigma_rad.z() * 1e3}))
          .set("translation_mm", rc::io::Json::array({t.x(), t.y(), t.z()}))
          .set("odometry_scale", r.odometry_scale).set("odometry_scale_sigma", r.scale_sigma)
          .set("pairs", r.pairs).set("downweighted", r.downweighted).set("iterations", r.iterations)
          .set("rms_rotation_mrad_before", r.rms_rotation_before_rad * 1e3)
          .set("rms_rotation_mrad_after", r.rms_rotation_after_rad * 1e3)
          .set("rms_translation_mm_before", r.rms_translation_before_m * 1e3)
          .set("rms_translation_mm_after", r.rms_translation_after_m * 1e3);
    };
    std::vector<rc::calibration::MotionPair> pairs_final;
    if (arg(argc, argv, "--diag-true-placement", "0") == "1") {
      // Diagnostic: the estimated chain's shape placed on the robot by its best rigid fit to the
      // true chain (the cameras moved with it); what the placement's error costs.
      js.set("diag_true_placement", true);
      placeHead(pipeline_rig, truePlacement(pipeline_rig) * pipeline_rig.T_robot_head.inverse());
      experiment(pipeline_rig, false, true, "", js, nullptr, nullptr, &pairs_final);
    } else if (placement == "drawing") {
      experiment(pipeline_rig, false, true, "", js, nullptr, nullptr, &pairs_final);
    } else {
      // The placement from the drive itself: a first pass with the drawing's placement gives the
      // mapper's registrations; their hand-eye calibration against the odometry gives X (the
      // sweeps' frame as placed, from the true robot's); the rig is corrected by X^-1 and the same
      // captured data fused and mapped again (what a user does with a recording of the drive).
      // --record 0: every pass captures again (the capture is deterministic for a seed: the same
      // data) instead of keeping the first pass's in memory (about 1.3 GB). --placement-iterations
      // N: N estimates, each from the pass before (the rig corrected by all so far), N + 1 passes.
      const bool keep = arg(argc, argv, "--record", "1") == "1";
      const int iterations = std::stoi(arg(argc, argv, "--placement-iterations", "1"));
      if (iterations < 1) throw std::invalid_argument("--placement-iterations must be >= 1");
      std::vector<ex::Capture> recorded;
      std::vector<rc::calibration::MotionPair> pairs;
      std::cerr << "wide-area: pass 1 (the drawing's placement)\n";
      experiment(pipeline_rig, false, false, "diag_drawing_placement_", js, keep ? &recorded : nullptr, nullptr, &pairs);
      rc::io::Json steps = rc::io::Json::array();
      for (int it = 0; it < iterations; ++it) {
        if (mid_frames == "0") pairs = startFrames(pairs);
        if (it == 0 && mid_frames == "1") {
          // Diagnostic: the same pairs between the sweeps' start frames (the former method) and
          // the placement error that estimate would leave (truth), without a pass for it.
          try {
            const auto he0 = rc::calibration::estimatePlacementHandEye(startFrames(pairs), he_opt);
            ex::SimRig r0 = pipeline_rig;
            placeHead(r0, he0.X.inverse());
            js.set("diag_placement_handeye_start_frames",
                   handEyeJson(he0).set("placement_error_after", placementErrorJson(r0)));
          } catch (const rc::calibration::CalibrationError& e) {
            js.set("diag_placement_handeye_start_frames", std::string("refused: ") + e.what());
          }
        }
        try {
          const auto he = rc::calibration::estimatePlacementHandEye(pairs, he_opt);
          if (it == 0) js.set("placement_handeye", handEyeJson(he));
          placeHead(pipeline_rig, he.X.inverse());
          // The step's estimate and the placement error it leaves (truth: a diagnostic).
          steps.push(handEyeJson(he).set("placement_error_after", placementErrorJson(pipeline_rig)));
        } catch (const rc::calibration::CalibrationError& e) {
          // Refused (too few registrations, a drive that does not constrain it): the rig kept.
          if (it == 0) js.set("placement_handeye", std::string("refused: ") + e.what());
          steps.push(std::string("refused: ") + e.what());
          break;
        }
        const bool last = it + 1 == iterations;
        std::cerr << "wide-area: pass " << it + 2 << " (the hand-eye placement)\n";
        pairs.clear();
        if (last) experiment(pipeline_rig, false, true, "", js, nullptr, keep ? &recorded : nullptr, &pairs_final);
        else {
          // An intermediate pass: its figures under diag_pass_N_ (N = 2, 3, ...: the pass).
          experiment(pipeline_rig, false, false, "diag_pass_" + std::to_string(it + 2) + "_", js, nullptr,
                     keep ? &recorded : nullptr, &pairs);
        }
      }
      js.set("placement_iterations", iterations).set("placement_handeye_steps", steps);
    }
    js.set("placement", arg(argc, argv, "--diag-true-placement", "0") == "1" ? std::string("diag_true") : placement);
    js.set("placement_error", placementErrorJson(pipeline_rig));
    try {  // the same calibration on the final pass: what is left (about 0 when it converged)
      js.set("placement_handeye_recheck",
           handEyeJson(rc::calibration::estimatePlacementHandEye(mid_frames == "0" ? startFrames(pairs_final) : pairs_final, he_opt)));
    } catch (const rc::calibration::CalibrationError& e) {
      js.set("placement_handeye_recheck", std::string(e.what()));
    }
    if (exact_pass) {
      std::cerr << "wide-area: the exact-calibration pass\n";
      experiment(cc.rig_truth->rig, true, false, "diag_exact_calibration_", js, nullptr, nullptr, nullptr);
    }
    js.set("thermal_clock_offset_s", cc.rig_truth->thermal_clock_offset_s).set("rig_file", cc.rig_file)
        .set("configuration", "shipped (rc::fusion::StreamFusionConfig defaults = etc/fusion.conf)");
    js.set("calibration", ex::calibrationJson(calib, cal_err));
    if (!out_path.empty()) rc::io::writeJsonFile(out_path, js);
    std::cout << js.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-experiment-wide-area: " << e.what() << "\n";
    return 1;
  }
}
