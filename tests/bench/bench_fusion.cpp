// bench_fusion: the per-point fusion work on a real simulated sweep, fast (rc::fusion::Fuser)
// against the straightforward OpenCV way (tests/unit/fusion/baseline), one core.
//
// Data, generated in-process: the thermography rig (UTM-30LX tilted 60 deg on a table at 6 rpm,
// one 10 s sweep of 360 deg) on the Kenaf driving down the corridor of `wide-area` (or any
// scene), with the RGB camera (640 x 480, distorted) at 10 fps and the thermal camera
// (320 x 240 portrait on its pan table, distorted, panning +-60 deg) at 8 fps rendered by the
// simulator's renderer at the true poses; odometry = the true pose at 50 Hz.
//
// Usage: bench_fusion SCENE_FILE [--reps N] [--rgb-fps F] [--thermal-fps F] [--no-baseline]
//                     [--prune-m M] [--prune-deg D] [--exact-reps N] [--dump FILE]
//                     [--kernels auto|generic|avx512]
// Prints one JSON object. --exact-reps: timed runs of the exact fusion (default --reps; 1 when
// profiling the pruned one). --dump: the pruned run's output columns, raw, so that two builds
// can be compared byte for byte (cmp) after a change meant to keep the output. --kernels: the
// Fuser's kernel set (rc::fusion::FuserKernels; default auto).
#include "fusion_baseline.hpp"
#include "world.hpp"

#include <rc/fusion/fusion.hpp>
#include <rc/sensors/line_assembly.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/render.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace {

double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

using rc::geometry::Isometry3d;

Isometry3d bodyOptical(bool portrait) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical z = body x, x = -body y, y = -body z
  if (portrait) T.linear() = T.linear() * rc::geometry::Rz(M_PI / 2);
  return T;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench_fusion SCENE_FILE [--reps N] [--rgb-fps F] [--thermal-fps F] [--no-baseline] "
                 "[--prune-m M] [--prune-deg D] [--exact-reps N] [--dump FILE] [--kernels auto|generic|avx512]\n");
    return 2;
  }
  const std::string scene_path = argv[1];
  int reps = 5;
  std::string dump_path;  // --dump FILE: the timed run's output columns, raw (to compare two builds with cmp)
  int exact_reps = -1;  // timed runs of the exact (unpruned) fusion; default: reps
  double rgb_fps = 10, thermal_fps = 8;
  bool baseline = true;
  // Near-duplicate frame pruning of the timed run (FusionConfig::frame_prune_*); the exact run
  // (no pruning) is timed too and the two outputs compared.
  double prune_m = 0.10, prune_deg = 3.0;
  rc::fusion::FuserKernels kernels = rc::fusion::FuserKernels::Auto;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (a == "--rgb-fps" && i + 1 < argc) rgb_fps = std::atof(argv[++i]);
    else if (a == "--thermal-fps" && i + 1 < argc) thermal_fps = std::atof(argv[++i]);
    else if (a == "--no-baseline") baseline = false;
    else if (a == "--dump" && i + 1 < argc) dump_path = argv[++i];
    else if (a == "--exact-reps" && i + 1 < argc) exact_reps = std::max(1, std::atoi(argv[++i]));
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
      lines.addScan({s->seq, s->stamp_us, s->ranges_m, s->intensities});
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

  // --- fast ----------------------------------------------------------------------------------
  rc::fusion::LaserRig rig;
  rig.chain = wc.chain;
  rig.T_robot_head = wc.T_robot_head;
  rc::fusion::FusionConfig cfg;
  cfg.hot_threshold_c = 28.0f;  // binarisation is not part of the timed per-point work
  rc::fusion::FuserKernels kernels_used = kernels;
  // The bench's rules (its figures and dumps were taken with them; not the deployed ones): every
  // thermal-edge view rejected, both sides of a depth edge mixed, a 2 deg frontal tie.
  cfg.thermal_edge_mode = rc::fusion::ThermalEdgeMode::Reject;
  cfg.mixed_edge_rule = rc::fusion::MixedEdgeRule::AnyJump;
  cfg.frontal_tie_rad = 2.0 * M_PI / 180.0;
  // Median CPU seconds of `reps` fuse() calls after a warm-up (buffers, model validation).
  auto timeFuse = [&](const rc::fusion::FusionConfig& c, rc::fusion::FusedCloud& out, rc::fusion::FusionStats& st,
                      double& geo_s, double& min_s, int reps, std::vector<double>* series = nullptr) {
    rc::fusion::Fuser fuser(rig, c, kernels);
    kernels_used = fuser.kernels();
    std::vector<double> times, geo_times;
    fuser.fuse(data, poses, rp, tp, out);
    for (int r = 0; r < reps; ++r) {
      const double c0 = cpuNow();
      fuser.fuse(data, poses, rp, tp, out);
      times.push_back(cpuNow() - c0);
      geo_times.push_back(fuser.lastStats().seconds_geometry);
    }
    if (series) *series = times;  // in run order (the host's speed changes show here)
    std::sort(times.begin(), times.end());
    std::sort(geo_times.begin(), geo_times.end());
    st = fuser.lastStats();
    geo_s = geo_times[geo_times.size() / 2];
    min_s = times.front();
    return times[times.size() / 2];
  };
  rc::fusion::FusionConfig cfg_pruned = cfg;
  cfg_pruned.frame_prune_translation_m = prune_m;
  cfg_pruned.frame_prune_rotation_rad = prune_deg * M_PI / 180;
  rc::fusion::FusedCloud fast, exact;
  rc::fusion::FusionStats st, st_exact;
  double geo_s = 0, geo_exact_s = 0, fast_min_s = 0, exact_min_s = 0;
  std::vector<double> fast_series;
  const double fast_s = timeFuse(cfg_pruned, fast, st, geo_s, fast_min_s, reps, &fast_series);
  const double exact_s = timeFuse(cfg, exact, st_exact, geo_exact_s, exact_min_s, exact_reps > 0 ? exact_reps : reps);
  const double points = double(fast.size());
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

  std::printf("{\n");
  std::printf("  \"scene\": \"%s\",\n", wc.scene->name().c_str());
  std::printf("  \"kernels\": \"%s\",\n", kernels_used == rc::fusion::FuserKernels::Avx512 ? "avx512" : "generic");
  std::printf("  \"sweep_lines\": %d, \"sweep_beams\": %d, \"points\": %zu,\n", data.lines, data.beams, fast.size());
  std::printf("  \"sweep_seconds\": %.3f, \"robot_travel_m\": %.3f,\n", double(t1 - t0) * 1e-6,
              (poses.require(t1).translation() - poses.require(t0).translation()).norm());
  std::printf("  \"rgb_images\": %zu, \"thermal_images\": %zu, \"rgb_images_used\": %zu, \"thermal_images_used\": %zu,\n",
              rgb.size(), thermal.size(), st.rgb_images_used, st.thermal_images_used);
  std::printf("  \"projections_per_point\": %.2f, \"transforms_per_point\": %.2f,\n", double(st.projections) / points,
              double(st.projected) / points);
  std::printf("  \"with_rgb\": %zu, \"with_temperature\": %zu, \"occluded\": %zu, \"glancing\": %zu, \"too_far\": %zu, "
              "\"mixed\": %zu, \"thermal_edge\": %zu,\n",
              st.with_rgb, st.with_temperature, st.occluded, st.glancing, st.too_far, st.mixed, st.thermal_edge);
  // Median and fastest run (the machine is shared: the fastest is the least disturbed one).
  std::printf("  \"fast_seconds\": %.5f, \"fast_min_seconds\": %.5f, \"fast_geometry_seconds\": %.5f, "
              "\"points_per_s_best_run\": %.0f,\n",
              fast_s, fast_min_s, geo_s, points / fast_min_s);
  std::printf("  \"fast_run_seconds\": [");
  for (size_t k = 0; k < fast_series.size(); ++k) std::printf("%s%.5f", k ? ", " : "", fast_series[k]);
  std::printf("],\n");
  std::printf("  \"frame_prune_translation_m\": %.3f, \"frame_prune_rotation_deg\": %.2f, \"rgb_images_pruned\": %zu, "
              "\"thermal_images_pruned\": %zu,\n",
              prune_m, prune_deg, st.rgb_images_pruned, st.thermal_images_pruned);
  {
    // The pruned output against the exact one (every image used).
    const size_t n = std::min(fast.size(), exact.size());
    size_t same_flags = 0, both_t = 0, same_frame = 0, same_t = 0, both_rgb = 0, same_rgb = 0, rgb_le8 = 0, t_le05 = 0;
    double max_dt = 0, sum_dt = 0, max_drgb = 0, sum_drgb = 0;
    std::vector<float> dts, drgbs;
    for (size_t p = 0; p < n; ++p) {
      same_flags += fast.flags[p] == exact.flags[p];
      const bool ft = fast.flags[p] & rc::fusion::FlagTemperature, et = exact.flags[p] & rc::fusion::FlagTemperature;
      if (ft && et) {
        ++both_t;
        same_frame += fast.thermal_frame_ids[p] == exact.thermal_frame_ids[p];
        const double d = std::fabs(double(fast.temperature_c[p]) - exact.temperature_c[p]);
        same_t += d == 0;
        t_le05 += d <= 0.5;
        max_dt = std::max(max_dt, d);
        sum_dt += d;
        dts.push_back(float(d));
      }
      const bool fr = fast.flags[p] & rc::fusion::FlagRgb, er = exact.flags[p] & rc::fusion::FlagRgb;
      if (fr && er) {
        ++both_rgb;
        int d = 0;
        for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(fast.rgb[3 * p + c]) - int(exact.rgb[3 * p + c])));
        same_rgb += d == 0;
        rgb_le8 += d <= 8;
        max_drgb = std::max(max_drgb, double(d));
        sum_drgb += d;
        drgbs.push_back(float(d));
      }
    }
    auto p99 = [](std::vector<float>& v) {
      if (v.empty()) return 0.0;
      std::nth_element(v.begin(), v.begin() + long(v.size() * 99 / 100), v.end());
      return double(v[v.size() * 99 / 100]);
    };
    auto fr = [](size_t a, size_t b) { return b ? double(a) / double(b) : 1.0; };
    std::printf("  \"exact_seconds\": %.5f, \"exact_min_seconds\": %.5f, \"exact_points_per_s\": %.0f, "
                "\"exact_with_rgb\": %zu, \"exact_with_temperature\": %zu,\n",
                exact_s, exact_min_s, double(exact.size()) / exact_s, st_exact.with_rgb, st_exact.with_temperature);
    std::printf("  \"pruned_vs_exact\": {\"points_equal\": %s, \"flags_identical\": %.5f, "
                "\"thermal_frame_identical\": %.5f, \"temperature_identical\": %.5f, \"temperature_within_0.5c\": %.5f, "
                "\"temperature_max_diff_c\": %.3f, \"temperature_mean_diff_c\": %.4f, \"temperature_p99_diff_c\": %.3f, "
                "\"rgb_identical\": %.5f, \"rgb_within_8\": %.5f, \"rgb_max_diff\": %.0f, \"rgb_mean_diff\": %.3f, "
                "\"rgb_p99_diff\": %.0f},\n",
                fast.size() == exact.size() ? "true" : "false", fr(same_flags, n), fr(same_frame, both_t),
                fr(same_t, both_t), fr(t_le05, both_t), max_dt, both_t ? sum_dt / double(both_t) : 0.0, p99(dts),
                fr(same_rgb, both_rgb), fr(rgb_le8, both_rgb), max_drgb, both_rgb ? sum_drgb / double(both_rgb) : 0.0,
                p99(drgbs));
  }
  std::printf("  \"points_per_s\": %.0f", points / fast_s);

  if (baseline) {
    const double b0 = cpuNow();
    const rc::fusion::FusedCloud base = rc::fusion::baseline::fuse(data, rig, cfg, poses, rp, tp);
    const double base_s = cpuNow() - b0;
    // Agreement of the exact run (every image, as the baseline) with the baseline (float vs double
    // arithmetic flips a few threshold cases; the stated tolerance: baseline::Tolerance).
    const rc::fusion::baseline::Tolerance tol;
    const rc::fusion::baseline::Agreement ag = rc::fusion::baseline::agreement(exact, base, tol);
    std::printf(",\n  \"baseline_seconds\": %.4f,\n", base_s);
    std::printf("  \"baseline_points_per_s\": %.0f,\n", double(base.size()) / base_s);
    std::printf("  \"ratio\": %.2f, \"exact_ratio\": %.2f,\n", base_s / fast_s, base_s / exact_s);
    std::printf("  \"agreement\": {\"points_equal\": %s, \"max_position_diff_m\": %.6f, \"flags_identical\": %.5f, "
                "\"temperature_flag\": %.5f, \"rgb_flag\": %.5f, \"thermal_frame\": %.5f, "
                "\"temperature_within_0.05c\": %.5f, \"rgb_within_2\": %.5f, \"within_tolerance\": %s}",
                ag.points_equal ? "true" : "false", ag.max_position_diff_m, ag.flags_identical, ag.temperature_flag,
                ag.rgb_flag, ag.thermal_frame, ag.temperature_within, ag.rgb_within,
                rc::fusion::baseline::within(ag, tol) ? "true" : "false");
  }
  std::printf(",\n  \"setup_cpu_seconds\": %.2f, \"render_cpu_seconds\": %.2f\n}\n", setup_s, render_s);
  return 0;
}
