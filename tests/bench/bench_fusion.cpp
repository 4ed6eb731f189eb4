// bench_fusion: the fusion component's per-sweep work on a real simulated sweep, fast
// (rc::fusion::fuseSweep with rc::fusion::Fuser, as StreamFusion::process runs it) against a fair
// OpenCV baseline (the same steps with tests/unit/fusion/baseline's culled cv::projectPoints
// fusion in place of the Fuser), one core, CPU time.
//
// Data, generated in-process: the thermography rig (UTM-30LX tilted 60 deg on a table at 6 rpm,
// one 10 s sweep of 360 deg) on the Kenaf driving down the corridor of `wide-area` (or any
// scene), with the RGB camera (640 x 480, distorted) at 10 fps and the thermal camera
// (320 x 240 portrait on its pan table, distorted, panning +-60 deg) at 8 fps rendered by the
// simulator's renderer at the true poses; odometry = the true pose at 50 Hz.
//
// The configuration is the component's: CONFIG (default etc/fusion.conf, with its Include) read
// by the component's own reader (components/fusion/src/config.cpp, readFusionConfig) over the
// library's defaults.
//
// Usage: bench_fusion SCENE_FILE [--config FILE] [--reps N] [--rgb-fps F] [--thermal-fps F]
//                     [--no-baseline] [--no-diag] [--prune-m M] [--prune-deg D] [--dump FILE]
//                     [--kernels auto|generic|avx512]
// Prints one JSON object (rc::io::Json). --dump: the shipped run's output columns, raw, so that two
// builds can be compared byte for byte (cmp) after a change meant to keep the output. --kernels:
// the Fuser's kernel set (rc::fusion::FuserKernels; default auto, as the component). --no-diag:
// without the diagnostics (the whole sweep at once with the bench's former rules, pruned and
// exact, and the naive baseline). --prune-m / --prune-deg: the pruning of the diagnostic run.
#include "config.hpp"  // components/fusion/src: the component's reader of its Fusion.* keys
#include "fusion_baseline.hpp"
#include <rc/simulation/world.hpp>

#include <rc/fusion/fusion.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>
#include <rc/io/json.hpp>
#include <rc/runtime/component.hpp>

#include <Ice/Ice.h>
#include <rc/sensors/line_assembly.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/render.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

namespace {

double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

using rc::geometry::Isometry3d;
using rc::io::Json;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The config file as the component loads it (rc::runtime::Component): the file, then the files of
// its `Include` key for keys not set yet.
Ice::PropertiesPtr loadConfig(const std::string& file) {
  auto props = Ice::createProperties();
  props->load(file);
  const auto slash = file.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : file.substr(0, slash);
  std::istringstream list(props->getProperty("Include"));
  std::string inc;
  while (std::getline(list, inc, ',')) {
    inc.erase(0, inc.find_first_not_of(" \t"));
    inc.erase(inc.find_last_not_of(" \t") + 1);
    if (inc.empty()) continue;
    auto extra = Ice::createProperties();
    extra->load(inc[0] == '/' ? inc : dir + "/" + inc);
    for (auto& [k, v] : extra->getPropertiesForPrefix(""))
      if (props->getProperty(k).empty()) props->setProperty(k, v);
  }
  return props;
}

Isometry3d bodyOptical(bool portrait) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical z = body x, x = -body y, y = -body z
  if (portrait) T.linear() = T.linear() * rc::geometry::Rz(M_PI / 2);
  return T;
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench_fusion SCENE_FILE [--config FILE] [--reps N] [--rgb-fps F] [--thermal-fps F] "
                 "[--no-baseline] [--no-diag] [--prune-m M] [--prune-deg D] [--dump FILE] "
                 "[--kernels auto|generic|avx512]\n");
    return 2;
  }
  const std::string scene_path = argv[1];
  std::string config_path = RC_DEFAULT_CONFIG;
  int reps = 7;
  std::string dump_path;  // --dump FILE: the shipped run's output columns, raw (to compare two builds with cmp)
  double rgb_fps = 10, thermal_fps = 8;
  bool baseline = true, diag = true;
  // Near-duplicate frame pruning of the diagnostic run (FusionConfig::frame_prune_*).
  double prune_m = 0.10, prune_deg = 3.0;
  rc::fusion::FuserKernels kernels = rc::fusion::FuserKernels::Auto;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--config" && i + 1 < argc) config_path = argv[++i];
    else if (a == "--rgb-fps" && i + 1 < argc) rgb_fps = std::atof(argv[++i]);
    else if (a == "--thermal-fps" && i + 1 < argc) thermal_fps = std::atof(argv[++i]);
    else if (a == "--no-baseline") baseline = false;
    else if (a == "--no-diag") diag = false;
    else if (a == "--dump" && i + 1 < argc) dump_path = argv[++i];
    else if (a == "--prune-m" && i + 1 < argc) prune_m = std::atof(argv[++i]);
    else if (a == "--prune-deg" && i + 1 < argc) prune_deg = std::atof(argv[++i]);
    else if (a == "--kernels" && i + 1 < argc) {
      const std::string k = argv[++i];
      if (k == "auto") kernels = rc::fusion::FuserKernels::Auto;
      else if (k == "generic") kernels = rc::fusion::FuserKernels::Generic;
      else if (k == "avx512") kernels = rc::fusion::FuserKernels::Avx512;
      else {
        std::fprintf(stderr, "bench_fusion: --kernels: auto, generic or avx512, not %s\n", k.c_str());
        return 2;
      }
    }
    else {
      std::fprintf(stderr, "bench_fusion: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (kernels == rc::fusion::FuserKernels::Avx512 && !rc::fusion::avx512KernelsAvailable()) {
    std::fprintf(stderr, "bench_fusion: --kernels avx512: this CPU lacks AVX-512F/DQ\n");
    return 2;
  }
  // Large buffers kept between calls, as in every component (rc::runtime::runMain does this).
  rc::runtime::keepLargeBuffers();
  // The component's configuration (its reader logs each key it reads to stderr).
  rc::runtime::Config conf(loadConfig(config_path), config_path);
  const rc::fusion::StreamFusionConfig shipped = rc::fusioncomp::readFusionConfig(conf);
  const double t_setup0 = cpuNow();
  // --- the simulated robot --------------------------------------------------------------------
  rc::simulator::WorldConfig wc;
  wc.scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
  wc.actuator = rc::sim::ActuatorConfig::rotating();
  wc.actuator.encoder_resolution_rad = 0.00153398;
  wc.chain = rc::geometry::KinematicChain::rotating(60.0 * M_PI / 180, 0.05);
  wc.T_robot_head = rc::geometry::fromXyzRpy(0, 0, 0.60, 0, 0, 0);
  wc.robot = rc::sim::RobotConfig::kenaf();
  wc.encoders = rc::sim::WheelEncoderConfig::typicalFor(*wc.robot);
  // Drive down the corridor (wide-area) from the start: moving during the whole sweep.
  wc.path = rc::sim::Path::parse(
      "version 1\npath bench\nrobot kenaf\nstart 1 0 0\nspeed 0.2\nturnrate 0.5\nwaypoint 9 0\n", "bench");
  wc.T_world_robot = rc::geometry::fromXyzRpy(1, 0, 0, 0, 0, 0);
  rc::simulator::World world(wc);
  const double speed = 6.0 * 2 * M_PI / 60;  // 6 rpm: one 360 deg sweep per 10 s
  world.spin(wc.start_us, speed);

  rc::sensors::LaserSpec spec;
  rc::sensors::LineAssembler lines(spec, 30.0, true);
  rc::sensors::SweepAssembler::Config sac;
  sac.kind = "rotating";
  sac.min_rad = 0;
  sac.max_rad = 2 * M_PI;
  rc::sensors::SweepAssembler sweeps(sac);
  std::optional<rc::sensors::Sweep> sweep;
  int64_t last_seq = -1, last_reading = INT64_MIN;
  for (int64_t t = wc.start_us; t < wc.start_us + 40'000'000 && !sweep; t += 25'000) {
    world.advanceTo(t);
    for (const auto& r : world.readingsAfter(last_reading)) {
      lines.addReading({r.stamp_us, r.angle_rad});
      last_reading = r.stamp_us;
    }
    for (const auto& s : world.scansAfter(last_seq, 0, 1000)) {
      lines.addScan({s->seq, s->stamp_us, s->ranges_m, s->intensities, {}, {}, {}});
      last_seq = s->seq;
    }
    while (auto line = lines.next()) {
      auto done = sweeps.push(*line);
      if (done && done->lines > 300) {
        sweep = std::move(done);
        break;
      }
    }
  }
  if (!sweep) {
    std::fprintf(stderr, "bench_fusion: no sweep completed\n");
    return 1;
  }
  const rc::fusion::SweepData data = rc::fusion::SweepData::fromSensors(*sweep, spec);
  const int64_t t0 = data.startUs(), t1 = data.endUs();
  world.advanceTo(t1 + 500'000);  // the robot's pose history past the sweep
  rc::fusion::PoseBuffer poses(120.0, 1000000);
  for (int64_t t = t0 - 100'000; t <= t1 + 100'000; t += 20'000) poses.add(t, world.T_world_robot(t));

  // --- the cameras ---------------------------------------------------------------------------
  rc::sim::Renderer renderer(wc.scene);
  rc::geometry::CameraModel rgb_model = rc::geometry::CameraModel::fromFov(640, 480, 60.0 * M_PI / 180,
                                                                           2 * std::atan(std::tan(M_PI / 6) * 480 / 640));
  rgb_model.k1 = -0.12;
  rgb_model.k2 = 0.03;
  rgb_model.p1 = 0.0008;
  rgb_model.p2 = -0.0005;
  const double th_hfov = 0.872664626;
  rc::geometry::CameraModel th_model =
      rc::geometry::CameraModel::fromFov(320, 240, th_hfov, 2 * std::atan(std::tan(th_hfov / 2) * 240 / 320));
  th_model.k1 = -0.08;
  th_model.k2 = 0.01;
  const Isometry3d T_robot_rgb = rc::geometry::fromXyzRpy(0.15, 0, 0.55, 0, 0, 0) * bodyOptical(false);
  rc::fusion::PanMount pan;
  pan.T_robot_pan = rc::geometry::fromXyzRpy(0.10, 0, 0.80, 0, 0, 0);
  pan.T_pan_camera = rc::geometry::fromXyzRpy(0.03, 0, 0.05, 0, 0, 0) * bodyOptical(true);
  std::vector<rc::fusion::RgbImage> rgb;
  std::vector<rc::fusion::ThermalImage> thermal;
  const double render0 = cpuNow();
  for (int k = 0; t0 + int64_t(k * 1e6 / rgb_fps) <= t1; ++k) {
    rc::fusion::RgbImage im;
    im.stamp_us = t0 + int64_t(k * 1e6 / rgb_fps) + 3'000;
    im.frame_id = k;
    im.model = rgb_model;
    im.T_robot_camera = T_robot_rgb;
    im.bgr.resize(size_t(640) * 480 * 3);
    renderer.renderRgb(world.T_world_robot(im.stamp_us) * T_robot_rgb, rgb_model, im.bgr.data());
    rgb.push_back(std::move(im));
  }
  rc::sim::ThermalSensor sensor;
  for (int k = 0; t0 + int64_t(k * 1e6 / thermal_fps) <= t1; ++k) {
    rc::fusion::ThermalImage im;
    im.stamp_us = t0 + int64_t(k * 1e6 / thermal_fps) + 7'000;
    im.frame_id = 1000 + k;
    im.model = th_model;
    const double pan_rad = (60.0 * M_PI / 180) * std::sin(2 * M_PI * double(im.stamp_us - t0) * 1e-6 / 5.0);
    im.T_robot_camera = pan.T_robot_camera(pan_rad);
    im.temperature_c.resize(size_t(320) * 240);
    renderer.renderThermal(world.T_world_robot(im.stamp_us) * im.T_robot_camera, th_model, sensor, im.stamp_us,
                           im.temperature_c.data());
    thermal.push_back(std::move(im));
  }
  const double render_s = cpuNow() - render0;
  std::vector<const rc::fusion::RgbImage*> rp;
  std::vector<const rc::fusion::ThermalImage*> tp;
  for (const auto& im : rgb) rp.push_back(&im);
  for (const auto& im : thermal) tp.push_back(&im);
  const double setup_s = cpuNow() - t_setup0;

  // --- the shipped configuration: every per-sweep step of the component ------------------------
  rc::fusion::LaserRig rig;
  rig.chain = wc.chain;
  rig.T_robot_head = wc.T_robot_head;
  const float hot0 = shipped.fusion.hot_threshold_c;  // as StreamFusion: NaN = automatic per sweep
  Json out = Json::object();
  out.set("scene", wc.scene->name()).set("config", config_path);
  rc::fusion::FusedCloud fast;
  std::vector<double> fast_series;
  rc::fusion::FuserKernels kernels_used = kernels;
  {
    rc::fusion::Fuser fuser(rig, shipped.fusion, kernels);  // as StreamFusion::setLaserRig (one per rig)
    kernels_used = fuser.kernels();
    fast = rc::fusion::fuseSweep(fuser, data, poses, rp, tp, shipped, hot0);  // warm-up
    for (int r = 0; r < reps; ++r) {
      // The component hands its assembled sweep over (std::move): the bench's copy is not timed.
      rc::fusion::SweepData in = data;
      const double c0 = cpuNow();
      fast = rc::fusion::fuseSweep(fuser, std::move(in), poses, rp, tp, shipped, hot0);
      fast_series.push_back(cpuNow() - c0);
    }
  }
  const double fast_s = median(fast_series);
  const double points = double(fast.size());
  out.set("points_per_s", Json::fixed(points / fast_s, 0));
  out.set("points_per_s_best_run", Json::fixed(points / *std::min_element(fast_series.begin(), fast_series.end()), 0));
  out.set("fast_seconds", Json::fixed(fast_s, 5));
  out.set("fast_run_seconds", Json::array());
  for (double t : fast_series) out["fast_run_seconds"].push(Json::fixed(t, 5));
  if (!dump_path.empty()) {
    std::FILE* f = std::fopen(dump_path.c_str(), "wb");
    if (!f) {
      std::fprintf(stderr, "bench_fusion: cannot write %s\n", dump_path.c_str());
      return 1;
    }
    auto put = [&](const auto& v) { std::fwrite(v.data(), sizeof(v[0]), v.size(), f); };
    put(fast.xyz_world), put(fast.xyz_sensor), put(fast.rgb), put(fast.temperature_c), put(fast.intensity);
    put(fast.glancing_rad), put(fast.stamps_us), put(fast.flags), put(fast.thermal_frame_ids), put(fast.grid_index);
    std::fclose(f);
  }

  double fast_chunked_s = 0;  // the Fuser's chunked fusion alone (median)
  // Where the time goes: each step of fuseSweep on its own (the same calls in the same order), the
  // median of as many runs.
  {
    rc::fusion::Fuser fuser(rig, shipped.fusion, kernels);
    std::vector<double> copy_s, smooth_s, chunked_s, footprint_s, blend_s;
    size_t footprints = 0;
    rc::fusion::TimeBlendStats tbs;
    rc::fusion::FusionStats fst;
    for (int r = 0; r <= reps; ++r) {
      double c0 = cpuNow();
      rc::fusion::SweepData sweep = data;
      // As fuseSweep: the raw ranges copied for the footprint rule, the intensities moved over later
      // (the public steps: fuseChunked binarises on its own, fuseSweep once after the footprints).
      rc::fusion::SweepData raw;
      if (shipped.smooth.enabled) raw.lines = sweep.lines, raw.beams = sweep.beams, raw.ranges_m = sweep.ranges_m;
      double c1 = cpuNow();
      const double t_copy = c1 - c0;
      rc::fusion::smoothRanges(sweep, shipped.smooth);
      c0 = cpuNow();
      const double t_smooth = c0 - c1;
      rc::fusion::FusedCloud cloud = rc::fusion::fuseChunked(fuser, sweep, poses, rp, tp, shipped.chunk, hot0, shipped.hot, &fst);
      if (shipped.smooth.enabled) raw.intensities = std::move(sweep.intensities);
      c1 = cpuNow();
      const double t_chunked = c1 - c0;
      footprints = rc::fusion::flagPartialFootprints(cloud, shipped.smooth.enabled ? raw : sweep, shipped.footprint);
      if (footprints > 0) {
        try {
          rc::fusion::binarise(cloud, hot0, shipped.hot);
        } catch (const rc::fusion::InvalidInput&) {
        }
      }
      c0 = cpuNow();
      const double t_footprint = c0 - c1;
      if (shipped.time_blend && !tp.empty()) {
        rc::fusion::TimeBlendConfig tb;
        tb.max_gap_s = shipped.time_blend_max_gap_s;
        tb.mixed_test = shipped.fusion.thermal_edge_mode == rc::fusion::ThermalEdgeMode::Mixed;
        tb.mixed_band = shipped.fusion.thermal_mixed_band;
        tb.edge_step_c = shipped.fusion.thermal_edge_step_c;
        tbs = rc::fusion::blendThermalInTime(cloud, poses, tp, tb);
      }
      const double t_blend = cpuNow() - c0;
      if (r == 0) continue;  // warm-up
      copy_s.push_back(t_copy), smooth_s.push_back(t_smooth), chunked_s.push_back(t_chunked);
      footprint_s.push_back(t_footprint), blend_s.push_back(t_blend);
    }
    Json steps = Json::object();
    steps.set("copy_sweep", Json::fixed(median(copy_s), 5))
        .set("smooth_ranges", Json::fixed(median(smooth_s), 5))
        .set("fuse_chunked", Json::fixed(median(chunked_s), 5))
        .set("partial_footprints_and_binarise", Json::fixed(median(footprint_s), 5))
        .set("time_blend", Json::fixed(median(blend_s), 5));
    out.set("step_seconds", steps);
    fast_chunked_s = median(chunked_s);
    Json sh = Json::object();
    sh.set("chunk_s", shipped.chunk.chunk_s)
        .set("chunks_rgb_images", fst.rgb_images)
        .set("chunks_thermal_images", fst.thermal_images)
        .set("projections_per_point", Json::fixed(double(fst.projections) / points, 2))
        .set("fuser_seconds_geometry", Json::fixed(fst.seconds_geometry, 5))
        .set("fuser_seconds_images", Json::fixed(fst.seconds_images, 5))
        .set("fuser_seconds_total", Json::fixed(fst.seconds_total, 5))
        .set("partial_footprints", footprints)
        .set("time_blended", tbs.blended)
        .set("with_rgb", size_t(std::count_if(fast.flags.begin(), fast.flags.end(), [](uint8_t f) { return f & rc::fusion::FlagRgb; })))
        .set("with_temperature", size_t(std::count_if(fast.flags.begin(), fast.flags.end(),
                                                      [](uint8_t f) { return f & rc::fusion::FlagTemperature; })))
        .set("hot_threshold_c", fast.hot_threshold_c);
    out.set("shipped_run", sh);
  }

  // --- the fair OpenCV baseline: the same steps, the culled cv::projectPoints fusion -----------
  // Its configuration: the shipped one with the image margin the Fuser overload of fuseChunked
  // gives its fuser (the chunks pick their images themselves; a 0.5 s margin would drop the thermal
  // fallback's farther frames).
  rc::fusion::FusionConfig base_cfg = shipped.fusion;
  if (shipped.chunk.chunk_s > 0)
    base_cfg.image_time_margin_s = std::max(base_cfg.image_time_margin_s, shipped.chunk.thermal_fallback_margin_s);
  // Each chunk's points are kept (baseline::Geometry), and the thermal fallback projects them into
  // its farther frames without computing them again, as the Fuser does (Fuser::fuseThermalFallback).
  rc::fusion::baseline::Geometry base_geo;
  const std::vector<const rc::fusion::RgbImage*> no_rgb;
  const rc::fusion::FuseFunction culled = [&](const rc::fusion::SweepData& s, const std::vector<const rc::fusion::RgbImage*>& r,
                                              const std::vector<const rc::fusion::ThermalImage*>& t, rc::fusion::FusedCloud& part,
                                              rc::fusion::FusionStats& st) {
    st = {};
    rc::fusion::baseline::geometry(s, rig, base_cfg, poses, part, base_geo);
    rc::fusion::baseline::images(base_geo, base_cfg, poses, r, t, rc::fusion::baseline::Projection::Culled, part, true);
  };
  const rc::fusion::ThermalAgainFunction culled_again = [&](const std::vector<const rc::fusion::ThermalImage*>& t,
                                                            int first_line, int end_line, rc::fusion::FusedCloud& part,
                                                            rc::fusion::FusionStats& st) {
    st = {};
    const int32_t beams = data.beams;  // the chunks' sub-sweeps have the sweep's beams
    rc::fusion::baseline::images(base_geo, base_cfg, poses, no_rgb, t, rc::fusion::baseline::Projection::Culled, part,
                                 false, first_line * beams, end_line * beams);
  };
  if (baseline) {
    rc::fusion::FusedCloud base = rc::fusion::fuseSweep(culled, culled_again, data, poses, rp, tp, shipped, hot0);  // warm-up
    std::vector<double> base_series;
    for (int r = 0; r < reps; ++r) {
      rc::fusion::SweepData in = data;
      const double c0 = cpuNow();
      base = rc::fusion::fuseSweep(culled, culled_again, std::move(in), poses, rp, tp, shipped, hot0);
      base_series.push_back(cpuNow() - c0);
    }
    const double base_s = median(base_series);
    out.set("baseline_points_per_s", Json::fixed(double(base.size()) / base_s, 0));
    out.set("baseline_seconds", Json::fixed(base_s, 5));
    out.set("baseline_run_seconds", Json::array());
    for (double t : base_series) out["baseline_run_seconds"].push(Json::fixed(t, 5));
    out.set("ratio", Json::fixed(base_s / fast_s, 2));
    // The fusion step alone (fuseChunked with each fusion), the steps both share left out.
    std::vector<double> chunked_series;
    for (int r = 0; r < reps; ++r) {
      rc::fusion::SweepData sweep = data;
      rc::fusion::smoothRanges(sweep, shipped.smooth);
      const double c0 = cpuNow();
      rc::fusion::fuseChunked(culled, culled_again, sweep, poses, rp, tp, shipped.chunk, hot0, shipped.hot);
      chunked_series.push_back(cpuNow() - c0);
    }
    out.set("baseline_fuse_chunked_seconds", Json::fixed(median(chunked_series), 5));
    out.set("diag_fuse_chunked_ratio", Json::fixed(median(chunked_series) / fast_chunked_s, 2));
    // Diagnostic: the baseline's thermal fallback as a second full fusion of each chunk (its
    // points computed again), the same output.
    std::vector<double> refused_series;
    rc::fusion::FusedCloud refused;
    for (int r = 0; r < reps; ++r) {
      rc::fusion::SweepData in = data;
      const double c0 = cpuNow();
      refused = rc::fusion::fuseSweep(culled, std::move(in), poses, rp, tp, shipped, hot0);
      refused_series.push_back(cpuNow() - c0);
    }
    out.set("diag_baseline_fallback_refused_seconds", Json::fixed(median(refused_series), 5));
    out.set("diag_baseline_fallback_refused_same_output",
            refused.flags == base.flags && refused.thermal_frame_ids == base.thermal_frame_ids &&
                std::memcmp(refused.temperature_c.data(), base.temperature_c.data(), 4 * base.size()) == 0);
    const rc::fusion::baseline::Tolerance tol;
    const rc::fusion::baseline::Agreement ag = rc::fusion::baseline::agreement(fast, base, tol);
    Json a = Json::object();
    a.set("points_equal", ag.points_equal)
        .set("max_position_diff_m", Json::sig(ag.max_position_diff_m, 3))
        .set("flags_identical", Json::fixed(ag.flags_identical, 5))
        .set("temperature_flag", Json::fixed(ag.temperature_flag, 5))
        .set("rgb_flag", Json::fixed(ag.rgb_flag, 5))
        .set("thermal_frame", Json::fixed(ag.thermal_frame, 5))
        .set("temperature_within_0.05c", Json::fixed(ag.temperature_within, 5))
        .set("rgb_within_2", Json::fixed(ag.rgb_within, 5))
        .set("within_tolerance", rc::fusion::baseline::within(ag, tol));
    out.set("agreement", a);
  }
  out.set("goal_points_per_s", 1e7).set("goal_ratio", 10.0);
  out.set("kernels", kernels_used == rc::fusion::FuserKernels::Avx512 ? "avx512" : "generic");

  // --- diagnostics: the whole sweep at once with the bench's former rules ---------------------
  if (diag) {
    rc::fusion::FusionConfig cfg;
    cfg.hot_threshold_c = 28.0f;  // binarisation is not part of the timed per-point work
    // The former bench rules (not the shipped ones): every thermal-edge view rejected, both sides
    // of a depth edge mixed, a 2 deg frontal tie; no smoothing, chunks, footprints, time blend.
    cfg.thermal_edge_mode = rc::fusion::ThermalEdgeMode::Reject;
    cfg.mixed_edge_rule = rc::fusion::MixedEdgeRule::AnyJump;
    cfg.frontal_tie_rad = 2.0 * M_PI / 180.0;
    auto timeFuse = [&](const rc::fusion::FusionConfig& c, rc::fusion::FusedCloud& res, rc::fusion::FusionStats& st) {
      rc::fusion::Fuser fuser(rig, c, kernels);
      std::vector<double> times;
      fuser.fuse(data, poses, rp, tp, res);
      for (int r = 0; r < reps; ++r) {
        const double c0 = cpuNow();
        fuser.fuse(data, poses, rp, tp, res);
        times.push_back(cpuNow() - c0);
      }
      st = fuser.lastStats();
      return median(times);
    };
    rc::fusion::FusionConfig cfg_pruned = cfg;
    cfg_pruned.frame_prune_translation_m = prune_m;
    cfg_pruned.frame_prune_rotation_rad = prune_deg * M_PI / 180;
    rc::fusion::FusedCloud pruned, exact;
    rc::fusion::FusionStats st, st_exact;
    const double pruned_s = timeFuse(cfg_pruned, pruned, st);
    const double exact_s = timeFuse(cfg, exact, st_exact);
    Json d = Json::object();
    d.set("what", "Fuser::fuse alone on the whole sweep at once (no smoothing, chunks, footprints, time blend), "
                  "rules Reject / AnyJump / 2 deg tie; median of reps; naive baseline timed once");
    d.set("diag_pruned_points_per_s", Json::fixed(double(pruned.size()) / pruned_s, 0));
    d.set("diag_exact_points_per_s", Json::fixed(double(exact.size()) / exact_s, 0));
    d.set("frame_prune_translation_m", prune_m).set("frame_prune_rotation_deg", prune_deg);
    d.set("rgb_images_pruned", st.rgb_images_pruned).set("thermal_images_pruned", st.thermal_images_pruned);
    d.set("projections_per_point", Json::fixed(double(st_exact.projections) / double(exact.size()), 2));
    {
      // The pruned output against the exact one (every image used).
      const size_t n = std::min(pruned.size(), exact.size());
      size_t same_flags = 0, both_t = 0, same_frame = 0;
      double max_dt = 0;
      for (size_t p = 0; p < n; ++p) {
        same_flags += pruned.flags[p] == exact.flags[p];
        if ((pruned.flags[p] & rc::fusion::FlagTemperature) && (exact.flags[p] & rc::fusion::FlagTemperature)) {
          ++both_t;
          same_frame += pruned.thermal_frame_ids[p] == exact.thermal_frame_ids[p];
          max_dt = std::max(max_dt, std::fabs(double(pruned.temperature_c[p]) - exact.temperature_c[p]));
        }
      }
      auto fr = [](size_t a, size_t b) { return b ? double(a) / double(b) : 1.0; };
      Json pe = Json::object();
      pe.set("points_equal", pruned.size() == exact.size())
          .set("flags_identical", Json::fixed(fr(same_flags, n), 5))
          .set("thermal_frame_identical", Json::fixed(fr(same_frame, both_t), 5))
          .set("temperature_max_diff_c", Json::fixed(max_dt, 3));
      d.set("pruned_vs_exact", pe);
    }
    if (baseline) {
      const double b0 = cpuNow();
      const rc::fusion::FusedCloud naive = rc::fusion::baseline::fuse(data, rig, cfg, poses, rp, tp, rc::fusion::baseline::Projection::All);
      const double naive_s = cpuNow() - b0;
      const double c0 = cpuNow();
      const rc::fusion::FusedCloud cull = rc::fusion::baseline::fuse(data, rig, cfg, poses, rp, tp, rc::fusion::baseline::Projection::Culled);
      const double cull_s = cpuNow() - c0;
      const rc::fusion::baseline::Tolerance tol;
      d.set("diag_naive_baseline_seconds", Json::fixed(naive_s, 3));
      d.set("diag_naive_baseline_ratio", Json::fixed(naive_s / pruned_s, 2));
      d.set("diag_naive_baseline_exact_ratio", Json::fixed(naive_s / exact_s, 2));
      d.set("diag_culled_baseline_whole_sweep_seconds", Json::fixed(cull_s, 3));
      d.set("diag_culled_baseline_whole_sweep_exact_ratio", Json::fixed(cull_s / exact_s, 2));
      d.set("naive_agreement_within_tolerance", rc::fusion::baseline::within(rc::fusion::baseline::agreement(exact, naive, tol), tol));
      const rc::fusion::baseline::Agreement cn = rc::fusion::baseline::agreement(cull, naive, tol);
      d.set("culled_vs_naive_flags_identical", Json::fixed(cn.flags_identical, 6))
          .set("culled_vs_naive_temperature_within_0.05c", Json::fixed(cn.temperature_within, 6))
          .set("culled_vs_naive_rgb_within_2", Json::fixed(cn.rgb_within, 6));
    }
    out.set("diagnostics", d);
  }

  Json dd = Json::object();
  dd.set("sweep_lines", data.lines).set("sweep_beams", data.beams).set("points", fast.size());
  dd.set("sweep_seconds", Json::fixed(double(t1 - t0) * 1e-6, 3));
  dd.set("robot_travel_m", Json::fixed((poses.require(t1).translation() - poses.require(t0).translation()).norm(), 3));
  dd.set("rgb_images", rgb.size()).set("thermal_images", thermal.size());
  dd.set("reps", reps);
  dd.set("setup_cpu_seconds", Json::fixed(setup_s, 2)).set("render_cpu_seconds", Json::fixed(render_s, 2));
  out.set("data", dd);
  std::printf("%s\n", out.dump().c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_fusion: %s\n", e.what());
  return 1;
}
