// rc-experiment-board: the thermography paper's first experiment, in process (rc_simworld +
// rc::sim::Renderer + rc_fusion, no Ice). Scene `board`, rotating table (beta = 60 deg) at 6 rpm,
// the Kenaf climbing the block during one 10 s scan (the path's `climb1`), thermal camera
// panned towards the board at 8 fps, real resolution (320 x 240) with footprint integration.
//
// Every fused point whose central beam truly hit the board (ray cast from the true laser pose at
// the beam's stamp) is classified hot/cold by the sweep's hot threshold and compared with the
// board's true pattern there (masking tape = hot, aluminium = cold). Points the fusion rejects
// (mixed edge, glancing, too far, occluded, thermal-edge, no view) are `excluded`.
//
// Registration (docs/fusion.md, "Board: registration below 0.1 px"): the table angle from a local
// fit of the encoder readings (JointFitConfig, in the capture), the temperature blended in time
// between the two frames around each beam (rc::fusion::blendThermalInTime), range smoothing over
// +-4 beams x +-1 line.
//
// Usage: rc-experiment-board --root REPO --out FILE.json [--png FILE.png] [--seed N]
//                            [--edge-mode mixed|blend|nearest|reject] [--mixed-band B]
//                            [--joint-fit 0|1] [--joint-window-s S] [--time-blend 0|1]
//                            [--time-blend-gap-s S] [--smooth-half-beams N] [--smooth-half-lines N]
//                            [--echo-rule add|replace]
//   diagnostics: [--odometry gyro3d|truth|wheel|gyro-period|true-rotation|true-translation]
//                [--odometry-noise 0] [--laser-noise 0] [--encoder-res R] [--debug 1]
#include "board_echoes.hpp"
#include "sim_capture.hpp"

#include <rc/fusion/fusion.hpp>
#include <rc/fusion/pipeline.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <map>
#include <sstream>
#include <string>

namespace fu = rc::fusion;
namespace ex = rc::experiments;

namespace {

struct Score {
  int board_points = 0, excluded = 0, correct = 0;
  std::map<std::string, int> excluded_by;
  float threshold = NAN;
  std::vector<int> state;  // per cloud point: -1 not board, 0 excluded, 1 correct, 2 wrong
};

Score score(const fu::FusedCloud& c, const ex::Capture& cap, int board_prim) {
  Score s;
  s.threshold = c.hot_threshold_c;
  s.state.assign(c.size(), -1);
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i];
    if (g < 0 || size_t(g) >= cap.truth.size()) continue;
    const auto& t = cap.truth[size_t(g)];
    if (t.primitive != board_prim) continue;
    ++s.board_points;
    const uint8_t f = c.flags[i];
    if (!(f & fu::FlagTemperature) || (f & fu::FlagMixedEdge)) {
      ++s.excluded;
      s.state[i] = 0;
      const char* why = (f & fu::FlagMixedEdge)     ? "mixed_edge"
                        : (f & fu::FlagThermalEdge) ? "thermal_edge"
                        : (f & fu::FlagGlancing)    ? "glancing"
                        : (f & fu::FlagTooFar)      ? "too_far"
                        : (f & fu::FlagOccluded)    ? "occluded"
                                                    : "not_seen";
      ++s.excluded_by[why];
      continue;
    }
    const bool hot = c.temperature_c[i] >= c.hot_threshold_c;
    const bool truth_hot = t.emissivity >= 0.5f;  // masking tape (0.95) vs aluminium (0.10)
    if (hot == truth_hot) {
      ++s.correct;
      s.state[i] = 1;
    } else {
      s.state[i] = 2;
    }
  }
  return s;
}

// Diagnostic (uses the truth, only reported): the registration error in the thermal image of the
// scored, not excluded points: where the fused point projects (the odometry's camera pose) against
// where the beam's true hit projects (the true camera pose), in the frame nearest in time and, as
// the time blend samples, the time-weighted mean of the errors in the two frames around the beam.
struct Registration {
  double nearest_px = NAN, blend_px = NAN;
  int n = 0;
};

Registration registration(const fu::FusedCloud& c, const Score& s, const ex::Capture& scored, const fu::PoseBuffer& poses) {
  Registration r;
  const auto& th = scored.thermal;  // in stamp order
  double sn = 0, sb = 0;
  int nb = 0;
  auto err = [&](size_t k, const Eigen::Vector3d& pw, const Eigen::Vector3d& pt) -> std::optional<Eigen::Vector2d> {
    const auto T = poses.at(th[k].stamp_us);
    if (!T) return std::nullopt;
    const Eigen::Isometry3d Tc = *T * scored.T_robot_thermal(th[k].pan_rad);
    const auto a = scored.thermal_model.project(Tc.inverse() * pw);
    const auto b = scored.thermal_model.project(th[k].T_world_optical_true.inverse() * pt);
    if (!a || !b) return std::nullopt;
    return Eigen::Vector2d(*a - *b);
  };
  for (size_t i = 0; i < c.size(); ++i) {
    if (s.state[i] <= 0) continue;
    const auto& t = scored.truth[size_t(c.grid_index[i])];
    const Eigen::Vector3d pw(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]), pt(t.x, t.y, t.z);
    const int64_t ts = c.stamps_us[i];
    size_t k = 0;
    while (k + 1 < th.size() && th[k + 1].stamp_us <= ts) ++k;
    if (k + 1 >= th.size() || th[k].stamp_us > ts) continue;
    const auto ea = err(k, pw, pt), eb = err(k + 1, pw, pt);
    if (!ea || !eb) continue;
    const double w = double(ts - th[k].stamp_us) / double(th[k + 1].stamp_us - th[k].stamp_us);
    sn += (w < 0.5 ? *ea : *eb).norm();
    sb += ((1 - w) * *ea + w * *eb).norm();
    ++nb;
  }
  if (nb) {
    r.nearest_px = sn / nb;
    r.blend_px = sb / nb;
  }
  r.n = nb;
  return r;
}

std::string arg(int argc, char** argv, const std::string& key, const std::string& def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == key) return argv[i + 1];
  return def;
}
// A number option; absent: `def` as it is (the library's default, so the rules have one home).
double num(int argc, char** argv, const std::string& key, double def) {
  const std::string v = arg(argc, argv, key, "");
  return v.empty() ? def : std::stod(v);
}
// An angle option in degrees; absent: `def_rad` as it is.
double deg(int argc, char** argv, const std::string& key, double def_rad) {
  const std::string v = arg(argc, argv, key, "");
  return v.empty() ? def_rad : std::stod(v) * M_PI / 180;
}

// The board seen face-on (its own u right, v up), true pattern faint, points coloured by state.
void drawBoard(const std::string& path, const fu::FusedCloud& c, const Score& s, const ex::Capture& cap,
               int board_prim) {
  const auto& prim = cap.scene->primitives()[size_t(board_prim)];
  const auto& box = std::get<rc::sim::Box>(prim.shape);
  const double px_per_m = 2000;  // 0.5 mm per pixel
  const int margin = 40;
  const int W = int(box.size.x() * px_per_m) + 2 * margin, H = int(box.size.z() * px_per_m) + 2 * margin + 30;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(40, 40, 40));
  const double cell = cap.scene->materials()[size_t(prim.material)].texture_size_m;
  auto toPx = [&](const Eigen::Vector3d& p_world) {
    const Eigen::Vector3d q = box.R_world_box.transpose() * (p_world - box.centre);  // box frame
    // Front face (-y): seen from outside, u = -x... use x right as seen from the front (-y side).
    const double u = q.x() + box.size.x() / 2, v = q.z() + box.size.z() / 2;
    return cv::Point(margin + int(std::lround(u * px_per_m)), margin + int(std::lround((box.size.z() - v) * px_per_m)));
  };
  for (int iy = 0; iy < int(std::round(box.size.z() / cell)); ++iy)
    for (int ix = 0; ix < int(std::round(box.size.x() / cell)); ++ix) {
      const cv::Point a(margin + int(ix * cell * px_per_m), margin + int((box.size.z() - (iy + 1) * cell) * px_per_m));
      const cv::Point b(margin + int((ix + 1) * cell * px_per_m), margin + int((box.size.z() - iy * cell) * px_per_m));
      // Truth at the cell centre from the material's checker (via the scene, as the beams use).
      const Eigen::Vector3d centre_box((ix + 0.5) * cell - box.size.x() / 2, -box.size.y() / 2 - 1e-3,
                                       (iy + 0.5) * cell - box.size.z() / 2);
      const Eigen::Vector3d pw = box.centre + box.R_world_box * centre_box;
      const Eigen::Vector3d n = box.R_world_box * Eigen::Vector3d(0, -1, 0);
      bool tape = false;
      if (auto h = cap.scene->cast(pw + 0.05 * n, -n, 0.1))
        tape = rc::sim::appearanceAt(*cap.scene, *h).emissivity >= 0.5;
      cv::rectangle(img, a, b, tape ? cv::Scalar(95, 110, 125) : cv::Scalar(70, 70, 70), cv::FILLED);
    }
  for (size_t i = 0; i < c.size(); ++i) {
    if (s.state[i] < 0) continue;
    const int g = c.grid_index[i];
    const auto& t = cap.truth[size_t(g)];
    const cv::Scalar col = s.state[i] == 1 ? cv::Scalar(60, 200, 60) : s.state[i] == 2 ? cv::Scalar(40, 40, 240)
                                                                                      : cv::Scalar(230, 160, 40);
    cv::circle(img, toPx(Eigen::Vector3d(t.x, t.y, t.z)), 2, col, cv::FILLED, cv::LINE_AA);
  }
  std::ostringstream title;
  title << "board: " << s.correct << " correct (green), " << (s.board_points - s.excluded - s.correct)
        << " wrong (red), " << s.excluded << " excluded (blue) of " << s.board_points;
  cv::putText(img, title.str(), cv::Point(8, H - 10), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(230, 230, 230), 1,
              cv::LINE_AA);
  cv::imwrite(path, img);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string root = arg(argc, argv, "--root", ".");
    const std::string out_path = arg(argc, argv, "--out", "");
    const std::string png = arg(argc, argv, "--png", "");
    // Mixed thermal pixels (a sample inside the middle of a step across its 3 x 3 pixels) are
    // excluded like the laser's mixed returns; --mixed-band trades exclusions for errors (docs/fusion.md).
    const std::string edge = arg(argc, argv, "--edge-mode", "mixed");
    const uint64_t seed = std::stoull(arg(argc, argv, "--seed", "1"));
    const double pan = std::stod(arg(argc, argv, "--pan-deg", "70")) * M_PI / 180;

    ex::CaptureConfig cc;
    cc.scene_file = root + "/etc/scenes/board.scene";
    cc.path_file = root + "/etc/scenes/board.path";
    cc.rig_file = root + "/etc/rigs/rotating.conf";
    cc.seed = seed;
    cc.pan_rad = pan;
    cc.beam_truth = true;
    // The thermal camera looks at the board: panned towards it, and pitched down on its pan head
    // (the board's centre is 0.35 m below it, and the base pitches up 17 deg on the block).
    const double tilt = std::stod(arg(argc, argv, "--tilt-deg", "20")) * M_PI / 180;
    cc.rig_overrides.push_back({"Rig.Thermal.PanFromCamera", "0.03 0 0.05 0 " + std::to_string(tilt) + " 0"});
    if (arg(argc, argv, "--encoder-res", "") != "")
      cc.rig_overrides.push_back({"Rig.Actuator.EncoderResolution", arg(argc, argv, "--encoder-res", "")});
    cc.laser_noise = arg(argc, argv, "--laser-noise", "1") == "1";
    cc.odometry_noise = arg(argc, argv, "--odometry-noise", "1") == "1";
    cc.joint_fit.enabled = arg(argc, argv, "--joint-fit", "1") == "1";
    cc.joint_fit.half_window_s = std::stod(arg(argc, argv, "--joint-window-s", "0.15"));
    cc.thermal_samples_per_axis = std::stoi(arg(argc, argv, "--thermal-spp", "8"));
    cc.laser_echoes = true;  // for the run with echoes (board_echoes.hpp); the plain run ignores them
    const auto marks = ex::pathScanMarks(cc.scene_file, cc.path_file, ex::kWorldStartUs);
    std::int64_t t0 = -1;
    for (const auto& m : marks)
      if (m.first == "climb1") t0 = m.second;
    if (t0 < 0) throw std::runtime_error("board.path has no scan 'climb1'");
    const std::int64_t t1 = t0 + 10'000'000;
    cc.t_begin_us = t0 - 100'000;
    cc.t_end_us = t1 + 100'000;
    const ex::Capture cap = ex::capture(cc);

    // The sweep: the lines whose first beam lies in [t0, t1).
    fu::SweepData sweep;
    std::vector<ex::BeamTruth> truth;
    const int nb = cap.spec.beams;
    for (size_t l = 0; l < cap.lines.size(); ++l) {
      const auto& L = cap.lines[l];
      if (L.stamp_us < t0 || L.stamp_us >= t1) continue;
      fu::LaserLineData d;
      d.stamp_us = L.stamp_us;
      d.seq = L.seq;
      d.sweep_id = 0;
      d.beam_time_s = cap.spec.beam_time_s;
      d.angle_min_rad = cap.spec.angle_min_rad;
      d.angle_step_rad = cap.spec.angle_step_rad;
      d.ranges_m = L.ranges_m;
      d.intensities = L.intensities;
      d.joint_rad = L.joint_rad;
      sweep.append(d);
      truth.insert(truth.end(), cap.truth.begin() + long(l * nb), cap.truth.begin() + long((l + 1) * nb));
    }
    ex::Capture scored = cap;  // truth re-indexed to the sweep's grid
    scored.truth = std::move(truth);

    fu::PoseBuffer poses(120.0);
    const std::string odo = arg(argc, argv, "--odometry", "gyro3d");
    // Diagnostics (docs/fusion.md, "board"): truth, wheel (2D), gyro-period (see OdomSample),
    // true-rotation / true-translation (the gyro odometry with one half replaced by the truth).
    if (odo != "gyro3d" && odo != "truth" && odo != "wheel" && odo != "gyro-period" && odo != "true-rotation" &&
        odo != "true-translation")
      throw std::runtime_error("--odometry must be gyro3d, truth, wheel, gyro-period, true-rotation or true-translation");
    for (const auto& o : cap.odom) {
      Eigen::Isometry3d T = o.T_odom_robot;
      if (odo == "truth") T = o.T_world_robot_true;
      if (odo == "wheel") T = o.T_odom_robot_wheel;
      if (odo == "gyro-period") T = o.T_odom_robot_period;
      if (odo == "true-rotation") T.linear() = o.T_world_robot_true.linear();
      if (odo == "true-translation") T.translation() = o.T_world_robot_true.translation();
      poses.add(o.stamp_us, T);
    }
    std::vector<fu::ThermalImage> thermal;
    for (const auto& f : cap.thermal) {
      fu::ThermalImage im;
      im.stamp_us = f.stamp_us;
      im.frame_id = f.id;
      im.model = cap.thermal_model;
      im.temperature_c = f.celsius;
      im.T_robot_camera = cap.T_robot_thermal(f.pan_rad);
      thermal.push_back(std::move(im));
    }
    fu::LaserRig rig;
    rig.chain = cap.chain;
    rig.T_robot_head = cap.T_robot_head;
    rig.range_min_m = cap.spec.range_min_m;
    rig.range_max_m = cap.spec.range_max_m;
    fu::FusionConfig fc;
    fc.thermal_edge_mode = edge == "reject"    ? fu::ThermalEdgeMode::Reject
                           : edge == "nearest" ? fu::ThermalEdgeMode::Nearest
                           : edge == "mixed"   ? fu::ThermalEdgeMode::Mixed
                                               : fu::ThermalEdgeMode::Blend;
    fc.thermal_mixed_band = std::stod(arg(argc, argv, "--mixed-band", "0.46"));
    // The library's (deployed) rules unless an option changes one.
    fc.frontal_tie_rad = deg(argc, argv, "--frontal-tie-deg", fc.frontal_tie_rad);
    fc.max_glancing_rad = deg(argc, argv, "--glancing-deg", fc.max_glancing_rad);
    const std::string mixed = arg(argc, argv, "--mixed-rule", "");
    if (!mixed.empty())
      fc.mixed_edge_rule = mixed == "any" ? fu::MixedEdgeRule::AnyJump : mixed == "off" ? fu::MixedEdgeRule::Off : fu::MixedEdgeRule::Isolated;
    fc.thermal_edge_step_c = num(argc, argv, "--edge-step", fc.thermal_edge_step_c);
    if (arg(argc, argv, "--echo-rule", "add") == "replace") fc.echo_mixed_rule = fu::EchoMixedRule::Replace;  // the run with echoes
    fu::Fuser fuser(rig, fc);
    fu::SmoothConfig smooth;
    smooth.enabled = arg(argc, argv, "--smooth", "1") == "1";
    smooth.half_beams = int(num(argc, argv, "--smooth-half-beams", smooth.half_beams));
    smooth.half_lines = int(num(argc, argv, "--smooth-half-lines", smooth.half_lines));
    const fu::SweepData raw_sweep = sweep;
    fu::smoothRanges(sweep, smooth);
    fu::FootprintConfig foot;
    foot.enabled = arg(argc, argv, "--footprint", "1") == "1";
    foot.ratio = num(argc, argv, "--footprint-ratio", foot.ratio);
    fu::ChunkConfig chunk;
    chunk.chunk_s = num(argc, argv, "--chunk-s", chunk.chunk_s);
    std::vector<const fu::ThermalImage*> tp;
    for (const auto& im : thermal) tp.push_back(&im);
    fu::FusionStats st;
    fu::FusedCloud cloud = fu::fuseChunked(fuser, sweep, poses, {}, tp, chunk, NAN, {}, &st);
    fu::flagPartialFootprints(cloud, raw_sweep, foot);
    // The temperature as the time-weighted blend of the frames before and after each beam
    // (rc/fusion/thermal_time_blend.hpp): cancels the odometry's velocity error to first order.
    fu::TimeBlendConfig tb;
    tb.max_gap_s = num(argc, argv, "--time-blend-gap-s", fu::StreamFusionConfig{}.time_blend_max_gap_s);
    tb.mixed_test = fc.thermal_edge_mode == fu::ThermalEdgeMode::Mixed;
    tb.mixed_band = fc.thermal_mixed_band;
    tb.edge_step_c = fc.thermal_edge_step_c;
    const bool blend = arg(argc, argv, "--time-blend", "1") == "1";
    fu::TimeBlendStats tbs;
    if (blend) tbs = fu::blendThermalInTime(cloud, poses, tp, tb);
    const int board = cap.scene->findPrimitive("board");
    const Score s = score(cloud, scored, board);
    const ex::EchoComparison echoes = ex::compareEchoes(
        sweep, cap.lines, t0, t1, {s.board_points, s.excluded, s.correct, 0}, [&](const fu::SweepData& sw) {
          fu::FusionStats es;
          fu::FusedCloud ce = fu::fuseChunked(fuser, sw, poses, {}, tp, chunk, NAN, {}, &es);
          fu::flagPartialFootprints(ce, raw_sweep, foot);
          if (blend) fu::blendThermalInTime(ce, poses, tp, tb);
          const Score se = score(ce, scored, board);
          return ex::BoardRun{se.board_points, se.excluded, se.correct, int(es.mixed_by_echo)};
        });
    if (arg(argc, argv, "--debug", "0") == "1") {
      std::map<int64_t, int64_t> stamp_of;
      for (const auto& f : cap.thermal) stamp_of[f.id] = f.stamp_us;
      std::vector<double> dts;
      for (size_t i = 0; i < cloud.size(); ++i)
        if (s.state[i] > 0) {
          const double dt = std::abs(double(cloud.stamps_us[i] - stamp_of[cloud.thermal_frame_ids[i]])) * 1e-6;
          dts.push_back(dt);
          if (dts.size() % 50 == 0)
            std::cerr << "pt " << i << " state " << s.state[i] << " dt " << dt << " T " << cloud.temperature_c[i]
                      << " glancing " << cloud.glancing_rad[i] * 180 / M_PI << "\n";
        }
      {  // Relative odometry error over 40 ms (two base periods), robot frame, during the sweep.
        Eigen::Vector3d se(0, 0, 0), sm(0, 0, 0);
        double sr = 0;
        int n = 0;
        for (size_t k = 2; k < cap.odom.size(); ++k) {
          const auto &a = cap.odom[k - 2], &b = cap.odom[k];
          if (a.stamp_us < t0 || b.stamp_us > t1) continue;
          const Eigen::Isometry3d dO = a.T_odom_robot.inverse() * b.T_odom_robot;
          const Eigen::Isometry3d dT = a.T_world_robot_true.inverse() * b.T_world_robot_true;
          const Eigen::Vector3d e = dO.translation() - dT.translation();
          se += e.cwiseAbs2();
          sm += dT.translation().cwiseAbs();
          sr += Eigen::AngleAxisd(dO.linear().transpose() * dT.linear()).angle();
          ++n;
          if (k % 25 == 0)
            std::cerr << "odo t " << (b.stamp_us - t0) * 1e-6 << " true d " << dT.translation().transpose() * 1e3
                      << " mm, err " << e.transpose() * 1e3 << " mm\n";
        }
        if (n)
          std::cerr << "odometry 40 ms: translation error rms xyz " << (se / n).cwiseSqrt().transpose() * 1e3
                    << " mm (true motion mean |xyz| " << (sm / n).transpose() * 1e3 << " mm), rotation error mean "
                    << sr / n * 1e3 << " mrad\n";
      }
      std::map<int64_t, const ex::ThermalShot*> shot;
      for (const auto& f : cap.thermal) shot[f.id] = &f;
      double sum_err = 0, max_err = 0, sum_wrong = 0;
      int n_err = 0, n_wrong = 0;
      Eigen::Vector2d mean_d(0, 0);
      for (size_t i = 0; i < cloud.size(); ++i) {
        if (s.state[i] <= 0) continue;
        const auto* f = shot[cloud.thermal_frame_ids[i]];
        const auto& t = scored.truth[size_t(cloud.grid_index[i])];
        const Eigen::Vector3d pw(cloud.xyz_world[3 * i], cloud.xyz_world[3 * i + 1], cloud.xyz_world[3 * i + 2]);
        const Eigen::Isometry3d Tc = poses.require(f->stamp_us) * cap.T_robot_thermal(f->pan_rad);
        auto a = cap.thermal_model.project(Tc.inverse() * pw);
        auto b = cap.thermal_model.project(f->T_world_optical_true.inverse() * Eigen::Vector3d(t.x, t.y, t.z));
        if (!a || !b) continue;
        const double e = (*a - *b).norm();
        mean_d += *a - *b;
        sum_err += e;
        max_err = std::max(max_err, e);
        ++n_err;
        if (s.state[i] == 2) {
          const auto& bx = std::get<rc::sim::Box>(cap.scene->primitives()[size_t(board)].shape);
          const Eigen::Vector3d q = bx.R_world_box.transpose() * (Eigen::Vector3d(t.x, t.y, t.z) - bx.centre);
          auto de = [](double x) { const double m = std::fmod(x + 10.0, 0.05); return std::min(m, 0.05 - m); };
          std::cerr << "wrong: edge dist u " << de(q.x() + 0.15) * 1e3 << " v " << de(q.z() + 0.2) * 1e3 << " mm, T "
                    << cloud.temperature_c[i] << " thr " << cloud.hot_threshold_c << " eps " << t.emissivity << " px " << a->transpose() << "\n";
          sum_wrong += e;
          ++n_wrong;
        }
      }
      {
        std::vector<float> hot_t, cold_t;
        for (size_t i = 0; i < cloud.size(); ++i)
          if (s.state[i] > 0) (scored.truth[size_t(cloud.grid_index[i])].emissivity >= 0.5f ? hot_t : cold_t).push_back(cloud.temperature_c[i]);
        std::sort(hot_t.begin(), hot_t.end());
        std::sort(cold_t.begin(), cold_t.end());
        if (!hot_t.empty() && !cold_t.empty())
          std::cerr << "tape T p5/p50/p95 " << hot_t[hot_t.size() / 20] << " " << hot_t[hot_t.size() / 2] << " "
                    << hot_t[hot_t.size() * 19 / 20] << "; aluminium " << cold_t[cold_t.size() / 20] << " "
                    << cold_t[cold_t.size() / 2] << " " << cold_t[cold_t.size() * 19 / 20] << "\n";
      }
      std::cerr << "pixel error mean " << sum_err / n_err << " max " << max_err << " mean vec " << (mean_d / n_err).transpose()
                << " wrong mean " << (n_wrong ? sum_wrong / n_wrong : 0) << "\n";
      std::map<int, int> ns;
      for (size_t i = 0; i < cloud.size(); ++i)
        if (s.state[i] == 0 && !(cloud.flags[i] & ~fu::FlagHot)) ns[int((cloud.stamps_us[i] - t0) / 250000)]++;
      for (auto [k, v] : ns) std::cerr << "not seen at " << k * 0.25 << " s: " << v << "\n";
      std::sort(dts.begin(), dts.end());
      if (!dts.empty())
        std::cerr << "dt median " << dts[dts.size() / 2] << " p90 " << dts[dts.size() * 9 / 10] << " max " << dts.back() << "\n";
    }

    fc.motion_compensation = false;
    fuser.setConfig(fc);
    fu::FusedCloud cloud_nm = fu::fuseChunked(fuser, sweep, poses, {}, tp, chunk, NAN);
    fu::flagPartialFootprints(cloud_nm, raw_sweep, foot);
    const Score snm = score(cloud_nm, scored, board);

    const Registration reg = registration(cloud, s, scored, poses);
    auto frac = [](int a, int b) { return b > 0 ? double(a) / b : 0.0; };
    std::ostringstream js;
    js.precision(6);
    js << "{\n  \"board_points\": " << s.board_points << ",\n  \"excluded\": " << s.excluded
       << ",\n  \"correct\": " << s.correct
       << ",\n  \"fraction_correct\": " << frac(s.correct, s.board_points - s.excluded)
       << ",\n  \"fraction_excluded\": " << frac(s.excluded, s.board_points)
       << ",\n  \"fraction_correct_without_motion_compensation\": "
       << frac(snm.correct, snm.board_points - snm.excluded)
       << ",\n  \"excluded_without_motion_compensation\": " << snm.excluded
       << ",\n  \"wrong\": " << (s.board_points - s.excluded - s.correct)
       << ex::echoJsonKeys(echoes, fc.echo_mixed_rule)
       << ",\n  \"diag_pixel_error_nearest_frame_px\": " << reg.nearest_px
       << ",\n  \"diag_pixel_error_time_blend_px\": " << reg.blend_px
       << ",\n  \"joint_fit\": " << (cc.joint_fit.enabled ? "true" : "false")
       << ",\n  \"joint_fit_half_window_s\": " << cc.joint_fit.half_window_s
       << ",\n  \"time_blend\": " << (blend ? "true" : "false")
       << ",\n  \"time_blend_points\": " << tbs.blended
       << ",\n  \"odometry\": \"" << odo << "\""
       << ",\n  \"laser_noise\": " << (cc.laser_noise ? "true" : "false")
       << ",\n  \"encoder_resolution_rad\": \"" << (arg(argc, argv, "--encoder-res", "") == "" ? std::string("rig") : arg(argc, argv, "--encoder-res", "")) << "\""
       << ",\n  \"hot_threshold_c\": " << s.threshold << ",\n  \"excluded_by\": {";
    bool first = true;
    for (const auto& [k, v] : s.excluded_by) {
      js << (first ? "" : ", ") << "\"" << k << "\": " << v;
      first = false;
    }
    js << "},\n  \"sweep_points\": " << cloud.size() << ",\n  \"thermal_frames\": " << thermal.size()
       << ",\n  \"thermal_frames_used\": " << st.thermal_images_used << ",\n  \"seed\": " << seed
       << ",\n  \"scan_start_s\": " << (t0 - ex::kWorldStartUs) * 1e-6 << ",\n  \"pan_deg\": " << pan * 180 / M_PI << ",\n  \"tilt_deg\": " << tilt * 180 / M_PI
       << ",\n  \"thermal_edge_mode\": \"" << edge << "\",\n  \"thermal_mixed_band\": " << fc.thermal_mixed_band << ",\n  \"fusion_seconds\": " << st.seconds_total << "\n}\n";
    if (!out_path.empty()) {
      std::ofstream f(out_path);
      f << js.str();
      if (!f) throw std::runtime_error("cannot write " + out_path);
    }
    std::cout << js.str();
    if (!png.empty()) drawBoard(png, cloud, s, scored, board);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-experiment-board: " << e.what() << "\n";
    return 1;
  }
}
