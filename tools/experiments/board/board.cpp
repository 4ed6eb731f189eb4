// rc-experiment-board: the thermography paper's first experiment, in process (libs/simulation's World +
// rc::sim::Renderer + rc_fusion, no Ice). Scene `board`, rotating table (beta = 60 deg) at 6 rpm,
// the Kenaf climbing the block during one 10 s scan (the path's `climb1`), thermal camera
// panned towards the board at 8 fps, real resolution (320 x 240) with footprint integration.
//
// The robot is the rig file's rig as assembled for the seed (common/sim_rig.hpp: mounts, lenses,
// pan axis, thermal clock offset, encoders, a real thermal sensor); the sweep is fused by the
// fusion component's core (rc::fusion::StreamFusion) in its shipped configuration (the library's
// defaults = etc/fusion.conf), with the rig the project's calibration estimates from simulated
// board captures of that same robot (common/sim_calibration.hpp). The same sweep is fused again,
// as diagnostics: with the exact (true) rig and exposure stamps (diag_exact_calibration_*), with
// the estimate but exposure stamps (diag_no_clock_offset_*: what the clock offset costs), and
// without motion compensation.
//
// Every fused point whose central beam truly hit the board (ray cast from the true laser pose at
// the beam's stamp) is classified hot/cold by the sweep's hot threshold and compared with the
// board's true pattern there (masking tape = hot, aluminium = cold). Points the fusion rejects
// (mixed edge, glancing, too far, occluded, thermal-edge, no view) are `excluded`.
//
// Usage: rc-experiment-board --root REPO --out FILE.json [--png FILE.png] [--seed N]
//                            [--rig etc/rigs/rotating-board.conf]
// Environment (tuning and re-runs; docs/fusion.md, board): RC_BOARD_RIG_CACHE=DIR saves the
// calibration in the loop to DIR/seed-N.calibration and reads it back when it exists (the JSON then
// has `calibration_read_from`); RC_BOARD_CALIBRATE_ONLY=1 stops after the calibration;
// RC_BOARD_PROFILE_DUMP=DIR writes the thermal alignment's profiles (one iteration) for the
// estimated rig, the exact rig and the exact rig at the pan's true angle to DIR/seed-N-CASE.csv and
// stops; RC_BOARD_ALIGN_VARIANTS=1 adds alignment variants (diag_var_*); RC_BOARD_QUICK=1 fuses only
// the headline, the exact rig and the alignment's and ambiguity rule's variants and writes those keys;
// RC_BOARD_NO_CALIBRATION=1 skips the calibration (the "estimated" rig is then the nominal one: for
// the exact rig's diagnostics only).
#include "sim_calibration.hpp"
#include "board_echoes.hpp"
#include "sim_capture.hpp"

#include <rc/cli/args.hpp>
#include <rc/io/json.hpp>

#include <rc/fusion/fusion.hpp>
#include <rc/fusion/pipeline.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <chrono>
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
  Eigen::Vector2d mean_blend_px{NAN, NAN};  // the mean error vector (u, v) of the blend: its constant part
  int n = 0;
  std::vector<Eigen::Vector2d> point_px;  // per cloud point: its time-blended error vector (NaN: none)
  std::vector<int> frame;                 // per cloud point: the frame nearest its beam (-1: none)
};

Registration registration(const fu::FusedCloud& c, const Score& s, const ex::Capture& scored, const fu::PoseBuffer& poses,
                          const ex::SimRig& rig, const std::vector<fu::ThermalImage>& frames) {
  Registration r;
  r.point_px.assign(c.size(), Eigen::Vector2d(NAN, NAN));
  r.frame.assign(c.size(), -1);
  const auto& th = scored.thermal;  // in stamp order, as `frames`
  double sn = 0, sb = 0;
  Eigen::Vector2d sv = Eigen::Vector2d::Zero();
  int nb = 0;
  auto err = [&](size_t k, const Eigen::Vector3d& pw, const Eigen::Vector3d& pt) -> std::optional<Eigen::Vector2d> {
    const auto T = poses.at(frames[k].stamp_us);
    if (!T) return std::nullopt;
    // The pipeline's camera: the rig's mount and the sweep's thermal alignment (identity if refused).
    const Eigen::Isometry3d Tc = *T * frames[k].T_robot_camera * c.thermal_alignment.correction();
    const auto a = rig.thermal_model.project(Tc.inverse() * pw);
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
    while (k + 1 < frames.size() && frames[k + 1].stamp_us <= ts) ++k;
    if (k + 1 >= frames.size() || frames[k].stamp_us > ts) continue;
    const auto ea = err(k, pw, pt), eb = err(k + 1, pw, pt);
    if (!ea || !eb) continue;
    const double w = double(ts - frames[k].stamp_us) / double(frames[k + 1].stamp_us - frames[k].stamp_us);
    sn += (w < 0.5 ? *ea : *eb).norm();
    sb += ((1 - w) * *ea + w * *eb).norm();
    sv += (1 - w) * *ea + w * *eb;
    r.point_px[i] = (1 - w) * *ea + w * *eb;
    r.frame[i] = int(w < 0.5 ? k : k + 1);
    ++nb;
  }
  if (nb) {
    r.nearest_px = sn / nb;
    r.blend_px = sb / nb;
    r.mean_blend_px = sv / nb;
  }
  r.n = nb;
  return r;
}

// Diagnostic (uses the truth, only reported): why the wrong points are wrong. Per classified board
// point, from its beam's true hit in the board's frame: the face hit (front, or a 5 mm side face),
// the distance to the nearest interior edge of the pattern and to the board's outline, both in the
// thermal image (true camera of the frame nearest the beam: px), and the component of the point's
// registration error (Registration::point_px) across that pattern edge, towards it. A wrong point
// is `side_face`, `outline` (within 1.5 px of the outline), `crossed` (its error carries it over
// the edge: misregistered), or `not_crossed` (it lands on its own cell and still reads the other
// class: the image's blur, noise, non-uniformity or the threshold); `no_error` where the
// registration could not be evaluated. Also every classified point and the wrong ones by their
// distance to the pattern edge (px bins), and the alignment's profiles by the face and outline
// side of their edge point (their mean offset residual: a side with a bias shows there).
rc::io::Json breakdown(const fu::FusedCloud& c, const Score& s, const Registration& reg, const ex::Capture& scored,
                       int board_prim) {
  const auto& prim = scored.scene->primitives()[size_t(board_prim)];
  const auto& box = std::get<rc::sim::Box>(prim.shape);
  const double cell = scored.scene->materials()[size_t(prim.material)].texture_size_m;
  const Eigen::Vector3d half = 0.5 * box.size;
  auto local = [&](const ex::BeamTruth& t) { return Eigen::Vector3d(box.R_world_box.transpose() * (Eigen::Vector3d(t.x, t.y, t.z) - box.centre)); };
  auto faceOf = [&](const Eigen::Vector3d& l) {
    int axis = 0;
    (l.cwiseAbs() - half).maxCoeff(&axis);
    return 2 * axis + (l[axis] > 0 ? 1 : 0);  // 2: front (-y)
  };
  const char* sides[4] = {"left", "right", "bottom", "top"};
  auto outlineSide = [&](const Eigen::Vector3d& l) {
    const double d[4] = {l.x() + half.x(), half.x() - l.x(), l.z() + half.z(), half.z() - l.z()};
    return int(std::min_element(d, d + 4) - d);
  };
  const double bins[] = {0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 1e9};
  const char* bin_names[] = {"lt0.1", "lt0.2", "lt0.3", "lt0.5", "lt1", "lt2", "ge2"};
  int all_bin[7] = {}, wrong_bin[7] = {};
  std::map<std::string, int> cause;
  double cross_sum = 0;
  int cross_n = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    if (s.state[i] <= 0) continue;
    const bool wrong = s.state[i] == 2;
    const auto& t = scored.truth[size_t(c.grid_index[i])];
    const Eigen::Vector3d l = local(t);
    if (faceOf(l) != 2) {
      if (wrong) ++cause["side_face"];
      continue;
    }
    const int k = reg.frame[i];
    if (k < 0) {
      if (wrong) ++cause["no_error"];
      continue;
    }
    const auto& th = scored.thermal[size_t(k)];
    const Eigen::Isometry3d T_ow = th.T_world_optical_true.inverse();
    auto proj = [&](const Eigen::Vector3d& lb) { return scored.thermal_model.project(T_ow * (box.centre + box.R_world_box * lb)); };
    const auto p0 = proj(l);
    if (!p0) continue;
    // The nearest interior pattern edge (x or z) and the outline.
    double best_px = 1e9;
    Eigen::Vector2d towards(0, 0);
    for (int ax : {0, 2}) {
      const double u = l[ax] + half[ax];
      const int kk = int(std::lround(u / cell));
      if (kk <= 0 || kk >= int(std::lround(box.size[ax] / cell))) continue;  // the outline, not the pattern
      Eigen::Vector3d le = l;
      le[ax] = kk * cell - half[ax];
      const auto pe = proj(le);
      if (!pe) continue;
      const double d = (*pe - *p0).norm();
      if (d < best_px) best_px = d, towards = (*pe - *p0) / std::max(d, 1e-9);
    }
    double out_px = 1e9;
    {
      const int side = outlineSide(l);
      Eigen::Vector3d le = l;
      const int ax = side < 2 ? 0 : 2;
      le[ax] = (side % 2 == 0) ? -half[ax] : half[ax];
      if (const auto pe = proj(le)) out_px = (*pe - *p0).norm();
    }
    int b = 0;
    while (best_px >= bins[b]) ++b;
    ++all_bin[b];
    if (!wrong) continue;
    ++wrong_bin[b];
    if (out_px < 1.5) {
      ++cause["outline"];
      continue;
    }
    const Eigen::Vector2d e = reg.point_px[i];
    if (!e.allFinite()) {
      ++cause["no_error"];
      continue;
    }
    const double across = e.dot(towards);
    cross_sum += across - best_px;
    ++cross_n;
    ++cause[across >= best_px ? "crossed" : "not_crossed"];
  }
  rc::io::Json j = rc::io::Json::object();
  rc::io::Json jc = rc::io::Json::object();
  for (const auto& [k, v] : cause) jc.set(k, v);
  j.set("wrong_by_cause", jc);
  rc::io::Json ja = rc::io::Json::object(), jw = rc::io::Json::object();
  for (int b = 0; b < 7; ++b) ja.set(bin_names[b], all_bin[b]), jw.set(bin_names[b], wrong_bin[b]);
  j.set("classified_front_by_pattern_edge_px", ja).set("wrong_front_by_pattern_edge_px", jw);
  j.set("wrong_mean_overshoot_px", cross_n ? cross_sum / cross_n : NAN);
  // The alignment's profiles by where their edge point truly is.
  std::map<std::string, std::pair<int, double>> prof;
  std::map<std::string, double> inc;
  for (const auto& p : c.thermal_alignment.profile_list) {
    std::string key = "not_board";
    if (p.grid >= 0 && size_t(p.grid) < scored.truth.size() && scored.truth[size_t(p.grid)].primitive >= 0)
      key = scored.scene->primitives()[size_t(scored.truth[size_t(p.grid)].primitive)].name;
    if (p.grid >= 0 && size_t(p.grid) < scored.truth.size() && scored.truth[size_t(p.grid)].primitive == board_prim) {
      const Eigen::Vector3d l = local(scored.truth[size_t(p.grid)]);
      key = std::string(faceOf(l) == 2 ? "front_" : "side_") + sides[outlineSide(l)];
    } else if (p.grid >= 0 && size_t(p.grid) < scored.truth.size() && scored.truth[size_t(p.grid)].primitive < 0) {
      key = "no_hit";
    }
    key += p.axis == 0 ? "_along" : "_across";
    auto& q = prof[key];
    ++q.first;
    q.second += p.residual_px;
    inc[key] += std::isfinite(p.incidence_rad) ? p.incidence_rad * 180 / M_PI : 0;
  }
  rc::io::Json jp = rc::io::Json::object();
  for (const auto& [k, v] : prof)
    jp.set(k, rc::io::Json::array({v.first, v.second / v.first, inc[k] / v.first}));
  j.set("alignment_profiles_count_mean_residual_px", jp);
  return j;
}

// Tuning diagnostic (RC_BOARD_PROFILE_DUMP; uses the truth, only written out): the alignment's
// profiles as measured (one iteration: at the uncorrected projection), one CSV row each, with
// their fit columns and, from the truth, where their edge point lies (primitive, face, outline
// side) and its registration error there (the pipeline's projection of the fused point against
// the true camera's of its beam's hit, time-weighted over the two frames around the beam).
void dumpProfiles(const std::string& path, const fu::FusedCloud& c, const fu::SweepData& sweep, const fu::PoseBuffer& poses,
                  const std::vector<fu::ThermalImage>& frames, const ex::SimRig& rig, const ex::Capture& scored,
                  int board_prim, const Eigen::Vector2d& mean_error_px) {
  std::ofstream f(path);
  f << "# mean_error_px " << mean_error_px.x() << " " << mean_error_px.y() << "\n";
  f << "grid,axis,nu,nv,offset,sigma,au,av,aw,u,v,incidence,key,eu,ev,dir,r_edge,r_inner,r_outer,i_edge,i_inner,i_outer,joint,stamp,"
       "near_side,cam_side,laser_side\n";
  std::vector<int> point_of(scored.truth.size(), -1);
  for (size_t i = 0; i < c.size(); ++i)
    if (c.grid_index[i] >= 0 && size_t(c.grid_index[i]) < point_of.size()) point_of[size_t(c.grid_index[i])] = int(i);
  const auto& prim = scored.scene->primitives()[size_t(board_prim)];
  const auto& box = std::get<rc::sim::Box>(prim.shape);
  const Eigen::Vector3d half = 0.5 * box.size;
  const char* sides[4] = {"left", "right", "bottom", "top"};
  for (const auto& p : c.thermal_alignment.profile_list) {
    std::string key = "not_board";
    Eigen::Vector2d e(NAN, NAN);
    if (p.grid >= 0 && size_t(p.grid) < scored.truth.size()) {
      const auto& t = scored.truth[size_t(p.grid)];
      if (t.primitive == board_prim) {
        const Eigen::Vector3d l = box.R_world_box.transpose() * (Eigen::Vector3d(t.x, t.y, t.z) - box.centre);
        int axis = 0;
        (l.cwiseAbs() - half).maxCoeff(&axis);
        const double d[4] = {l.x() + half.x(), half.x() - l.x(), l.z() + half.z(), half.z() - l.z()};
        key = std::string(axis == 1 ? "front_" : "side_") + sides[std::min_element(d, d + 4) - d];
      } else if (t.primitive >= 0) {
        key = scored.scene->primitives()[size_t(t.primitive)].name;
      } else {
        key = "no_hit";
      }
      const int i = point_of[size_t(p.grid)];
      if (i >= 0 && t.primitive >= 0) {
        const Eigen::Vector3d pw(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]), pt(t.x, t.y, t.z);
        const int64_t ts = c.stamps_us[size_t(i)];
        size_t k = 0;
        while (k + 1 < frames.size() && frames[k + 1].stamp_us <= ts) ++k;
        if (k + 1 < frames.size() && frames[k].stamp_us <= ts) {
          auto err = [&](size_t q) -> std::optional<Eigen::Vector2d> {
            const auto T = poses.at(frames[q].stamp_us);
            if (!T) return std::nullopt;
            const auto a = rig.thermal_model.project((*T * frames[q].T_robot_camera).inverse() * pw);
            const auto b = scored.thermal_model.project(scored.thermal[q].T_world_optical_true.inverse() * pt);
            if (!a || !b) return std::nullopt;
            return Eigen::Vector2d(*a - *b);
          };
          const auto ea = err(k), eb = err(k + 1);
          const double w = double(ts - frames[k].stamp_us) / double(frames[k + 1].stamp_us - frames[k].stamp_us);
          if (ea && eb) e = (1 - w) * *ea + w * *eb;
        }
      }
    }
    key += p.axis == 0 ? "_along" : "_across";
    // The board's outline side nearest the fused point, and whether the true camera (of the frame
    // measured) and the laser head see that side's 5 mm face: (sensor - point) . the face's normal,
    // over the distance (the sine of the sight line's angle to the face's plane; > 0: seen).
    int near_side = -1;
    double cam_side = NAN, laser_side = NAN;
    {
      const int i = p.grid >= 0 && size_t(p.grid) < point_of.size() ? point_of[size_t(p.grid)] : -1;
      if (i >= 0) {
        const Eigen::Vector3d pw(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
        const Eigen::Vector3d l = box.R_world_box.transpose() * (pw - box.centre);
        const double d[4] = {l.x() + half.x(), half.x() - l.x(), l.z() + half.z(), half.z() - l.z()};
        near_side = int(std::min_element(d, d + 4) - d);
        Eigen::Vector3d t_local = Eigen::Vector3d::Zero();
        t_local[near_side < 2 ? 0 : 2] = near_side % 2 == 0 ? -1 : 1;
        const Eigen::Vector3d t = box.R_world_box * t_local;
        const int64_t ts = c.stamps_us[size_t(i)];
        size_t k = 0;
        while (k + 1 < frames.size() && frames[k + 1].stamp_us <= ts) ++k;
        const Eigen::Vector3d C = scored.thermal[k].T_world_optical_true.translation();
        cam_side = (C - pw).dot(t) / (C - pw).norm();
        if (const auto T = poses.at(ts)) {
          const Eigen::Vector3d L = (*T * rig.T_robot_head).translation();
          laser_side = (L - pw).dot(t) / (L - pw).norm();
        }
      }
    }
    // The grid neighbours across the edge: the occluded one (farther or no return) and the inner one.
    const int B = sweep.beams, G = int(sweep.ranges_m.size());
    const int step = p.axis == 0 ? 1 : B;
    auto rng = [&](int g) { return g >= 0 && g < G ? double(sweep.ranges_m[size_t(g)]) : NAN; };
    auto inten = [&](int g) {
      return g >= 0 && g < G && !sweep.intensities.empty() ? double(sweep.intensities[size_t(g)]) : NAN;
    };
    const double rp = rng(p.grid + step), rm = rng(p.grid - step);
    const bool plus_far = !(rp > 0) || (rm > 0 && rp > rm);
    const int go = plus_far ? p.grid + step : p.grid - step, gi = plus_far ? p.grid - step : p.grid + step;
    f << p.grid << "," << p.axis << "," << p.n.x() << "," << p.n.y() << "," << p.offset_px << "," << p.sigma_px << ","
      << p.rotation_row.x() << "," << p.rotation_row.y() << "," << p.rotation_row.z() << "," << p.uv.x() << ","
      << p.uv.y() << "," << p.incidence_rad << "," << key << "," << e.x() << "," << e.y() << "," << (plus_far ? 1 : -1) << ","
      << rng(p.grid) << "," << rng(gi) << "," << rng(go) << "," << inten(p.grid) << "," << inten(gi) << "," << inten(go) << ","
      << (p.grid >= 0 && p.grid < G ? double(sweep.joint_rad[size_t(p.grid)]) : NAN) << ","
      << (p.grid >= 0 && p.grid < G ? double(sweep.line_stamps_us[size_t(p.grid / B)] - sweep.line_stamps_us[0]) * 1e-6 : NAN)
      << "," << near_side << "," << cam_side << "," << laser_side << "\n";
  }
}

// Tuning and re-runs only (RC_BOARD_RIG_CACHE=DIR): the calibration in the loop (minutes a seed) saved
// to DIR/seed-N.calibration as text at full precision and read back instead of re-run when the file
// exists. The saved estimate is the calibration's output for that seed, so a run from it fuses what
// a run that calibrates fuses (up to the calibration's own run-to-run variation).
namespace cache {
void putIso(std::ostream& o, const char* k, const Eigen::Isometry3d& T) {
  o << k;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) o << " " << T.matrix()(r, c);
  o << "\n";
}
void putCam(std::ostream& o, const char* k, const rc::geometry::CameraModel& m) {
  o << k << " " << m.width << " " << m.height << " " << m.fx << " " << m.fy << " " << m.cx << " " << m.cy << " " << m.k1
    << " " << m.k2 << " " << m.p1 << " " << m.p2 << " " << m.k3 << "\n";
}
template <class V>
void putVec(std::ostream& o, const char* k, const V& v) {
  o << k;
  for (int i = 0; i < v.size(); ++i) o << " " << v[i];
  o << "\n";
}
void save(const std::string& path, const ex::SimCalibration& c) {
  std::ofstream o(path);
  o.precision(17);
  const auto& r = c.rig;
  o << "kind " << r.kind << "\nchain_kind " << r.chain.kind << "\n";
  putIso(o, "T_head_joint", r.chain.T_head_joint);
  putVec(o, "axis", r.chain.axis);
  putIso(o, "T_joint_laser", r.chain.T_joint_laser);
  putIso(o, "T_robot_head", r.T_robot_head);
  putIso(o, "T_robot_rgb", r.T_robot_rgb);
  putCam(o, "rgb_model", r.rgb_model);
  putIso(o, "T_robot_pan", r.T_robot_pan);
  putIso(o, "T_pan_thermal", r.T_pan_thermal);
  putCam(o, "thermal_model", r.thermal_model);
  o << "encoder_resolution_rad " << r.encoder_resolution_rad << "\npan_resolution_rad " << r.pan_resolution_rad << "\n";
  putVec(o, "laser_mount_correction", c.laser_mount_correction);
  putVec(o, "laser_mount_sigma", c.laser_mount_sigma);
  putVec(o, "pan_axis_correction", c.pan_axis_correction);
  o << "scalars " << c.laser_mount_rms_before_m << " " << c.laser_mount_rms_after_m << " " << c.laser_mount_matches << " "
    << c.pan_axis_rms_px << " " << c.pan_axis_rms_plane_m << " " << c.pan_axis_outlines << " " << c.pan_axis_rms_outline_m
    << " " << c.pan_axis_rms_outline_rad << " " << c.thermal_reprojection_px << " " << c.rgb_reprojection_px << " "
    << c.thermal_views_found << " " << c.thermal_views_rendered << " " << c.rgb_views_found << " " << c.extrinsic_boards
    << " " << c.extrinsic_rms_px << " " << c.extrinsic_rms_plane_m << " " << c.pan_views << " " << c.pan_placements << " "
    << c.pan_camera_sigma_m << " " << c.pan_camera_sigma_rad << " " << c.pan_axis_camera_sigma_m << " "
    << c.pan_axis_camera_sigma_rad << " " << c.pan_rms_px << " " << c.pan_joint_rms_px << " " << c.pan_joint_rms_plane_m
    << "\n";
  std::string ps = c.pan_status, pas = c.pan_axis_status;
  for (auto* q : {&ps, &pas}) std::replace(q->begin(), q->end(), '\n', ' ');
  o << "pan_status " << ps << "\npan_axis_status " << pas << "\n";
  if (!o) throw std::runtime_error("cannot write " + path);
}
bool load(const std::string& path, ex::SimCalibration& c) {
  std::ifstream in(path);
  if (!in) return false;
  std::map<std::string, std::string> kv;
  for (std::string line; std::getline(in, line);) {
    const auto sp = line.find(' ');
    if (sp != std::string::npos) kv[line.substr(0, sp)] = line.substr(sp + 1);
  }
  auto get = [&](const char* k) {
    if (!kv.count(k)) throw std::runtime_error(path + ": no " + k);
    return std::istringstream(kv[k]);
  };
  auto iso = [&](const char* k, Eigen::Isometry3d& T) {
    auto is = get(k);
    T = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int cc = 0; cc < 4; ++cc) is >> T.matrix()(r, cc);
  };
  auto cam = [&](const char* k, rc::geometry::CameraModel& m) {
    auto is = get(k);
    is >> m.width >> m.height >> m.fx >> m.fy >> m.cx >> m.cy >> m.k1 >> m.k2 >> m.p1 >> m.p2 >> m.k3;
  };
  auto vec = [&](const char* k, auto& v) {
    auto is = get(k);
    for (int i = 0; i < v.size(); ++i) is >> v[i];
  };
  auto& r = c.rig;
  r.kind = kv["kind"];
  r.chain.kind = kv["chain_kind"];
  iso("T_head_joint", r.chain.T_head_joint);
  vec("axis", r.chain.axis);
  iso("T_joint_laser", r.chain.T_joint_laser);
  iso("T_robot_head", r.T_robot_head);
  iso("T_robot_rgb", r.T_robot_rgb);
  cam("rgb_model", r.rgb_model);
  iso("T_robot_pan", r.T_robot_pan);
  iso("T_pan_thermal", r.T_pan_thermal);
  cam("thermal_model", r.thermal_model);
  get("encoder_resolution_rad") >> r.encoder_resolution_rad;
  get("pan_resolution_rad") >> r.pan_resolution_rad;
  vec("laser_mount_correction", c.laser_mount_correction);
  vec("laser_mount_sigma", c.laser_mount_sigma);
  vec("pan_axis_correction", c.pan_axis_correction);
  auto is = get("scalars");
  is >> c.laser_mount_rms_before_m >> c.laser_mount_rms_after_m >> c.laser_mount_matches >> c.pan_axis_rms_px >>
      c.pan_axis_rms_plane_m >> c.pan_axis_outlines >> c.pan_axis_rms_outline_m >> c.pan_axis_rms_outline_rad >>
      c.thermal_reprojection_px >> c.rgb_reprojection_px >> c.thermal_views_found >> c.thermal_views_rendered >>
      c.rgb_views_found >> c.extrinsic_boards >> c.extrinsic_rms_px >> c.extrinsic_rms_plane_m >> c.pan_views >>
      c.pan_placements >> c.pan_camera_sigma_m >> c.pan_camera_sigma_rad >> c.pan_axis_camera_sigma_m >>
      c.pan_axis_camera_sigma_rad >> c.pan_rms_px >> c.pan_joint_rms_px >> c.pan_joint_rms_plane_m;
  if (!is) throw std::runtime_error(path + ": bad scalars");
  c.pan_status = kv["pan_status"];
  c.pan_axis_status = kv["pan_axis_status"];
  return true;
}
}  // namespace cache

std::string arg(int argc, char** argv, const std::string& key, const std::string& def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == key) return argv[i + 1];
  return def;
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



// One sweep through the fusion component's core, configured as shipped, with `rig` as the
// pipeline's rig (mounts and lenses) and the thermal stamps shifted by -stamp_correction_us.
struct Fused {
  fu::FusedCloud cloud;
  fu::PoseBuffer poses{120.0};
  std::vector<fu::ThermalImage> thermal;
};

Fused fuseSweep(const ex::Capture& cap, const ex::SimRig& rig, const fu::SweepData& sweep, int64_t stamp_correction_us,
                bool motion_compensation, int thermal_alignment = -1, double ambiguity_sigma_px = -1,
                bool true_pan = false, const fu::ThermalAlignmentConfig* align_cfg = nullptr, double pan_counts = -1) {
  fu::LaserRig lr;
  lr.chain = rig.chain;
  lr.T_robot_head = rig.T_robot_head;
  lr.range_min_m = cap.spec.range_min_m;
  lr.range_max_m = cap.spec.range_max_m;
  fu::StreamFusionConfig cfg;  // the shipped configuration (etc/fusion.conf = the library's defaults)
  cfg.fusion.motion_compensation = motion_compensation;
  // Diagnostic runs only (-1: as shipped): the per-sweep thermal alignment on (1) or off (0), the
  // time blend's ambiguity rule at a registration uncertainty (px).
  if (align_cfg) cfg.thermal_alignment = *align_cfg;
  if (thermal_alignment >= 0) cfg.thermal_alignment.enabled = thermal_alignment == 1;
  if (ambiguity_sigma_px >= 0) cfg.thermal_ambiguity_sigma_px = ambiguity_sigma_px;
  // The ambiguity rule's pan share (counts of the pan encoder, whose count is the rig's nominal one).
  if (pan_counts >= 0) cfg.thermal_ambiguity_pan_counts = pan_counts;
  cfg.thermal_pan_resolution_rad = rig.pan_resolution_rad;
  cfg.assembly.T_robot_rgb = rig.T_robot_rgb;
  cfg.assembly.thermal_mount.T_robot_pan = rig.T_robot_pan;
  cfg.assembly.thermal_mount.T_pan_camera = rig.T_pan_thermal;
  cfg.assembly.thermal_model = rig.thermal_model;
  cfg.assembly.odometry_source = "gyro3d";
  cfg.assembly.wait_timeout_s = 3600;
  fu::StreamFusion core(lr, cfg);
  Fused out;
  for (const auto& o : cap.odom) {
    core.addOdometry(o.stamp_us, o.T_odom_robot, "gyro3d");
    out.poses.add(o.stamp_us, o.T_odom_robot);
  }
  for (const auto& f : cap.thermal) {
    fu::ThermalImage im;
    im.stamp_us = f.stamp_us - stamp_correction_us;
    im.frame_id = f.id;
    im.model = rig.thermal_model;
    im.temperature_c = f.celsius;
    // Diagnostic (true_pan): the pan table's true angle instead of its encoder's reading.
    const double pan = true_pan ? f.pan_true_rad : f.pan_rad;
    im.T_robot_camera = rig.T_robot_thermal(pan);
    out.thermal.push_back(im);
    core.addThermal(std::move(im), pan);
  }
  const int nb = sweep.beams;
  for (int l = 0; l < sweep.lines; ++l) {
    fu::LaserLineData d;
    d.stamp_us = sweep.line_stamps_us[size_t(l)];
    d.seq = l;
    d.sweep_id = 0;
    d.beam_time_s = sweep.beam_time_s;
    d.angle_min_rad = sweep.angle_min_rad;
    d.angle_step_rad = sweep.angle_step_rad;
    d.ranges_m.assign(sweep.ranges_m.begin() + long(l) * nb, sweep.ranges_m.begin() + long(l + 1) * nb);
    if (!sweep.intensities.empty())
      d.intensities.assign(sweep.intensities.begin() + long(l) * nb, sweep.intensities.begin() + long(l + 1) * nb);
    d.joint_rad.assign(sweep.joint_rad.begin() + long(l) * nb, sweep.joint_rad.begin() + long(l + 1) * nb);
    if (!sweep.echo_counts.empty())
      d.echo_counts.assign(sweep.echo_counts.begin() + long(l) * nb, sweep.echo_counts.begin() + long(l + 1) * nb);
    core.addLine(std::move(d));
  }
  core.sweepReady(0, sweep.lines);
  bool got = false;
  core.process(fu::StreamFusion::Clock::now() + std::chrono::hours(2), [&](const fu::FusedCloud& c) {
    out.cloud = c;
    got = true;
  });
  if (!got) throw std::runtime_error("the fusion core fused no sweep: " + core.status().last_error);
  return out;
}

// The score's keys, each prefixed (the headline: no prefix).
void setScore(rc::io::Json& j, const std::string& p, const Score& s, const Registration& reg, float threshold_c,
              const fu::ThermalAlignment& al) {
  auto frac = [](int a, int b) { return b > 0 ? double(a) / b : 0.0; };
  j.set(p + "board_points", s.board_points).set(p + "excluded", s.excluded).set(p + "correct", s.correct)
      .set(p + "fraction_correct", frac(s.correct, s.board_points - s.excluded))
      .set(p + "fraction_excluded", frac(s.excluded, s.board_points))
      .set(p + "wrong", s.board_points - s.excluded - s.correct)
      .set((p.empty() ? std::string("diag_") : p) + "pixel_error_nearest_frame_px", reg.nearest_px)
      .set((p.empty() ? std::string("diag_") : p) + "pixel_error_time_blend_px", reg.blend_px)
      .set((p.empty() ? std::string("diag_") : p) + "pixel_error_mean_vector_px",
           rc::io::Json::array({reg.mean_blend_px.x(), reg.mean_blend_px.y()}))
      .set(p + "hot_threshold_c", threshold_c);
  rc::io::Json by = rc::io::Json::object();
  for (const auto& [k, v] : s.excluded_by) by.set(k, v);
  j.set(p + "excluded_by", by);
  // The pipeline's per-sweep thermal alignment (rc/fusion/thermal_alignment.hpp): its decision.
  j.set(p + "thermal_alignment", rc::io::Json::object()
                                     .set("status", al.status)
                                     .set("shift_px", rc::io::Json::array({al.shift_px.x(), al.shift_px.y()}))
                                     .set("sigma_px", al.sigma_px)
                                     .set("residual_px", al.residual_px)
                                     .set("dilation_px", rc::io::Json::array({al.dilation_px[0], al.dilation_px[1]}))
                                     .set("outline", al.outline)
                                     .set("spot_radius_px", al.spot_radius_px)
                                     .set("edge_bias_px", al.edge_bias_px)
                                     .set("beam_offset_mrad", rc::io::Json::array({al.beam_offset_rad.x() * 1e3, al.beam_offset_rad.y() * 1e3}))
                                     .set("rotation_mrad", rc::io::Json::array({al.rotation_rad.x() * 1e3, al.rotation_rad.y() * 1e3,
                                                                               al.rotation_rad.z() * 1e3}))
                                     .set("edge_points", al.edge_points)
                                     .set("profiles", al.profiles));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    rc::cli::checkOptions(argc, argv,
                          "usage: rc-experiment-board --root REPO --out FILE.json [--png FILE.png] [--seed N]\n"
                          "                           [--rig etc/rigs/rotating-board.conf] [--write-capture DIR [--capture-only]]\n"
                          "The thermography paper's board experiment in process (docs/fusion.md).\n"
                          "--write-capture DIR: the calibration's pan-bundle capture (rc-calibrate pan-bundle's input,\n"
                          "docs/calibration.md) and DIR/simulation.txt (the true and the in-process estimated mount);\n"
                          "--capture-only: stop after the calibration.\n",
                          {"--root", "--out", "--png", "--seed", "--rig", "--write-capture"}, {"--capture-only"});
    const std::string root = arg(argc, argv, "--root", ".");
    const std::string out_path = arg(argc, argv, "--out", "");
    const std::string png = arg(argc, argv, "--png", "");
    const uint64_t seed = std::stoull(arg(argc, argv, "--seed", "1"));
    const double pan = 70 * M_PI / 180;  // the thermal camera turned towards the board

    ex::CaptureConfig cc;
    cc.scene_file = root + "/etc/scenes/board.scene";
    cc.path_file = root + "/etc/scenes/board.path";
    cc.rig_file = arg(argc, argv, "--rig", root + "/etc/rigs/rotating-board.conf");
    cc.seed = seed;
    cc.pan_rad = pan;
    cc.beam_truth = true;
    cc.thermal_samples_per_axis = 8;
    cc.laser_echoes = true;  // for the run with echoes (board_echoes.hpp); the plain run ignores them
    // The robot as assembled, and the rig its calibration estimates.
    const ex::SimRig nominal = ex::nominalRig(cc.rig_file);
    cc.rig_truth = ex::assembleRig(nominal, seed);
    ex::SimCalibrationConfig calcfg;
    calcfg.scene_file = root + "/etc/scenes/calib-board.scene";
    calcfg.rgb = false;  // this experiment fuses temperatures only
    calcfg.pan_capture_dir = arg(argc, argv, "--write-capture", "");
    std::cerr << "board: seed " << seed << ": calibrating the simulated rig\n";
    const char* cache_dir = std::getenv("RC_BOARD_RIG_CACHE");
    const std::string cache_file =
        cache_dir ? std::string(cache_dir) + "/seed-" + std::to_string(seed) + ".calibration" : std::string();
    ex::SimCalibration calib_loaded;
    const bool from_cache = cache_dir && calcfg.pan_capture_dir.empty() && cache::load(cache_file, calib_loaded);
    if (from_cache) std::cerr << "board: the calibration read from " << cache_file << "\n";
    // RC_BOARD_NO_CALIBRATION=1 (tuning the exact rig's diagnostics only, with RC_BOARD_QUICK): no
    // calibration; the "estimated" rig is the drawing (the nominal rig), its keys are not the experiment's.
    const bool no_calibration = std::getenv("RC_BOARD_NO_CALIBRATION") != nullptr;
    ex::SimCalibration nominal_calib;
    nominal_calib.rig = nominal;
    const ex::SimCalibration calib = no_calibration ? nominal_calib
                                     : from_cache   ? calib_loaded
                                                    : ex::calibrateSimulatedRig(nominal, *cc.rig_truth, seed, calcfg);
    if (cache_dir && !from_cache && !no_calibration) cache::save(cache_file, calib);
    if (std::getenv("RC_BOARD_CALIBRATE_ONLY")) return 0;
    const ex::SimRig& truth = cc.rig_truth->rig;
    if (!calcfg.pan_capture_dir.empty()) {
      ex::writeCaptureTruth(calcfg.pan_capture_dir + "/simulation.txt", cc.rig_file, seed, truth, calib);
      std::cerr << "board: wrote the pan-bundle capture " << calcfg.pan_capture_dir << "\n";
      for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--capture-only") return 0;
    }
    const auto cal_err = ex::calibrationErrors(calib.rig, truth);

    const auto marks = ex::pathScanMarks(cc.scene_file, cc.path_file, ex::kWorldStartUs);
    std::int64_t t0 = -1;
    for (const auto& m : marks)
      if (m.first == "climb1") t0 = m.second;
    if (t0 < 0) throw std::runtime_error("board.path has no scan 'climb1'");
    const std::int64_t t1 = t0 + 10'000'000;
    cc.t_begin_us = t0 - 100'000;
    cc.t_end_us = t1 + 100'000;
    std::cerr << "board: capturing\n";
    const ex::Capture cap = ex::capture(cc);

    // The sweep: the lines whose first beam lies in [t0, t1).
    fu::SweepData sweep;
    std::vector<ex::BeamTruth> truth_beams;
    const int nb = cap.spec.beams;
    for (size_t l = 0; l < cap.lines.size(); ++l) {
      const auto& L = cap.lines[l];
      if (L.stamp_us < t0 || L.stamp_us >= t1) continue;
      sweep.append(ex::toLineData(rc::sensors::Line(L), cap.spec, 0));
      truth_beams.insert(truth_beams.end(), cap.truth.begin() + long(l * nb), cap.truth.begin() + long((l + 1) * nb));
    }
    ex::Capture scored = cap;  // truth re-indexed to the sweep's grid
    scored.truth = std::move(truth_beams);
    const int board = cap.scene->findPrimitive("board");
    const int64_t offset_us = std::llround(cc.rig_truth->thermal_clock_offset_s * 1e6);

    struct Run {
      Score s;
      Registration reg;
      fu::FusedCloud cloud;
      rc::io::Json why;  // breakdown()
    };
    auto run = [&](const ex::SimRig& rig, int64_t correction_us, bool mc, int align = -1, double ambiguity = -1,
                   bool true_pan = false, const fu::ThermalAlignmentConfig* acfg = nullptr, double pan_counts = -1) {
      const Fused f = fuseSweep(cap, rig, sweep, correction_us, mc, align, ambiguity, true_pan, acfg, pan_counts);
      Run r;
      r.s = score(f.cloud, scored, board);
      // The registration diagnostic: where the pipeline's point falls in the image (its camera
      // pose, its rig) against where the beam's hit truly falls (the true camera at the exposure).
      r.reg = registration(f.cloud, r.s, scored, f.poses, rig, f.thermal);
      r.why = breakdown(f.cloud, r.s, r.reg, scored, board);
      r.cloud = f.cloud;
      return r;
    };
    if (const char* dir = std::getenv("RC_BOARD_PROFILE_DUMP")) {  // tuning only (seeds 101-110)
      fu::ThermalAlignmentConfig one;
      one.iterations = 1;
      struct Case {
        const char* name;
        const ex::SimRig* rig;
        int64_t corr;
        bool true_pan;
      };
      for (const Case& k : {Case{"estimated", &calib.rig, 0, false}, Case{"exact", &truth, offset_us, false},
                            Case{"exact_true_pan", &truth, offset_us, true}}) {
        const Fused plain = fuseSweep(cap, *k.rig, sweep, k.corr, true, 0, -1, k.true_pan);
        const Score sp = score(plain.cloud, scored, board);
        const Registration rp = registration(plain.cloud, sp, scored, plain.poses, *k.rig, plain.thermal);
        const Fused al = fuseSweep(cap, *k.rig, sweep, k.corr, true, 1, -1, k.true_pan, &one);
        dumpProfiles(std::string(dir) + "/seed-" + std::to_string(seed) + "-" + k.name + ".csv", al.cloud, sweep, al.poses,
                     al.thermal, *k.rig, scored, board, rp.mean_blend_px);
        std::cerr << "board: dumped " << k.name << ": fraction_correct "
                  << double(sp.correct) / std::max(1, sp.board_points - sp.excluded) << ", mean error ("
                  << rp.mean_blend_px.x() << ", " << rp.mean_blend_px.y() << ") px, " << al.cloud.thermal_alignment.profiles
                  << " profiles\n";
      }
      return 0;
    }
    std::cerr << "board: fusing\n";
    const Run head = run(calib.rig, 0, true);
    const Run exact = run(truth, offset_us, true);
    // The alignment with the outline's offset in the beam's frame (ThermalAlignmentConfig::
    // fit_beam_offset; off as shipped): estimated rig, exact rig, exact rig at the pan's true angle
    // (nothing to correct), each also with the ambiguity rule at 0.15 px.
    fu::ThermalAlignmentConfig beam_cfg;
    beam_cfg.fit_beam_offset = true;
    std::vector<std::pair<std::string, Run>> beam_runs;
    const char* quick = std::getenv("RC_BOARD_QUICK");
    const bool quick2 = quick && std::string(quick) == "2";
    for (const double sg : {-1.0, 0.15}) {
      if (quick2) break;
      const std::string suffix = sg > 0 ? "ambiguity_0.15px_" : "";
      beam_runs.emplace_back("diag_beam_offset_" + suffix, run(calib.rig, 0, true, 1, sg, false, &beam_cfg));
      beam_runs.emplace_back("diag_beam_offset_exact_" + suffix, run(truth, offset_us, true, 1, sg, false, &beam_cfg));
      beam_runs.emplace_back("diag_beam_offset_exact_true_pan_" + suffix, run(truth, offset_us, true, 1, sg, true, &beam_cfg));
    }
    if (std::getenv("RC_BOARD_QUICK")) {  // tuning only (seeds 101-110): the runs above and the exact rig's
      std::vector<std::pair<std::string, Run>> q;
      // RC_BOARD_QUICK=2: the ambiguity rule's sigma on the exact and the estimated rig only.
      for (const double sg : {0.10, 0.15, 0.20}) {
        if (!quick2) break;
        char name[64];
        std::snprintf(name, sizeof name, "diag_exact_ambiguity_%.2fpx_", sg);
        q.emplace_back(name, run(truth, offset_us, true, 0, sg, false));
        std::snprintf(name, sizeof name, "diag_ambiguity_%.2fpx_", sg);
        if (!no_calibration) q.emplace_back(name, run(calib.rig, 0, true, 0, sg, false));
      }
      if (quick2) q.emplace_back("diag_exact_true_pan_ambiguity_0.15px_", run(truth, offset_us, true, 0, 0.15, true));
      // The rule with the pan encoder's share (counts) along each sample's pan motion.
      for (const auto& [sg, counts] : std::vector<std::pair<double, double>>{{0.10, 1}, {0.12, 1}, {0.08, 1.5}, {0.10, 1.5}, {0.0, 2}}) {
        if (!quick2) break;
        char name[96];
        std::snprintf(name, sizeof name, "diag_exact_ambiguity_%.2fpx_pan_%.1fcounts_", sg, counts);
        q.emplace_back(name, run(truth, offset_us, true, 0, sg, false, nullptr, counts));
        std::snprintf(name, sizeof name, "diag_ambiguity_%.2fpx_pan_%.1fcounts_", sg, counts);
        if (!no_calibration) q.emplace_back(name, run(calib.rig, 0, true, 0, sg, false, nullptr, counts));
      }
      for (int k = 0; k < 1 && !quick2; ++k) {
      q.emplace_back("diag_exact_true_pan_", run(truth, offset_us, true, 0, -1, true));
      q.emplace_back("diag_exact_true_pan_ambiguity_0.15px_", run(truth, offset_us, true, 0, 0.15, true));
      q.emplace_back("diag_exact_ambiguity_0.15px_", run(truth, offset_us, true, 0, 0.15, false));
      q.emplace_back("diag_exact_calibration_thermal_alignment_", run(truth, offset_us, true, 1));
      q.emplace_back("diag_exact_true_pan_thermal_alignment_", run(truth, offset_us, true, 1, -1, true));
      q.emplace_back("diag_thermal_alignment_", run(calib.rig, 0, true, 1));
      q.emplace_back("diag_ambiguity_0.15px_thermal_alignment_", run(calib.rig, 0, true, 1, 0.15));
      }
      rc::io::Json js = rc::io::Json::object();
      setScore(js, "", head.s, head.reg, head.cloud.hot_threshold_c, head.cloud.thermal_alignment);
      setScore(js, "diag_exact_calibration_", exact.s, exact.reg, exact.cloud.hot_threshold_c, exact.cloud.thermal_alignment);
      for (const auto& [name, r] : beam_runs) setScore(js, name, r.s, r.reg, r.cloud.hot_threshold_c, r.cloud.thermal_alignment);
      for (const auto& [name, r] : q) setScore(js, name, r.s, r.reg, r.cloud.hot_threshold_c, r.cloud.thermal_alignment);
      js.set("seed", seed).set("quick", true).set("calibration_skipped_nominal_rig", no_calibration);
      if (from_cache) js.set("calibration_read_from", cache_file);
      if (!out_path.empty()) rc::io::writeJsonFile(out_path, js);
      std::cout << js.dump() << "\n";
      return 0;
    }
    const Run no_offset = run(calib.rig, offset_us, true);
    const Run no_mc = run(calib.rig, 0, false);
    // With the per-sweep thermal alignment (rc/fusion/thermal_alignment.hpp; off as shipped): what
    // it gains (estimated and exact rig), and the time blend's ambiguity rule at two registration
    // uncertainties (px; off as shipped), without and with the alignment.
    std::vector<std::pair<std::string, Run>> diag_runs;
    diag_runs.emplace_back("diag_thermal_alignment_", run(calib.rig, 0, true, 1));
    diag_runs.emplace_back("diag_exact_calibration_thermal_alignment_", run(truth, offset_us, true, 1));
    {
      fu::ThermalAlignmentConfig by_intensity;
      by_intensity.outline_from_intensity = true;
      diag_runs.emplace_back("diag_thermal_alignment_intensity_", run(calib.rig, 0, true, 1, -1, false, &by_intensity));
    }
    // The exact rig with the pan table's true angle (no encoder quantisation): what the encoder's
    // constant error costs; alone, with the ambiguity rule, with the alignment.
    diag_runs.emplace_back("diag_exact_true_pan_", run(truth, offset_us, true, 0, -1, true));
    diag_runs.emplace_back("diag_exact_true_pan_ambiguity_0.15px_", run(truth, offset_us, true, 0, 0.15, true));
    diag_runs.emplace_back("diag_exact_true_pan_thermal_alignment_", run(truth, offset_us, true, 1, -1, true));
    if (std::getenv("RC_BOARD_ALIGN_VARIANTS")) {  // tuning only (seeds 101-110)
      std::vector<std::pair<std::string, fu::ThermalAlignmentConfig>> vs;
      fu::ThermalAlignmentConfig v;
      v.max_incidence_rad = 60 * M_PI / 180;
      vs.emplace_back("inc60", v);
      v = {};
      v.max_incidence_rad = M_PI / 2;
      vs.emplace_back("inc90", v);
      v = {};
      v.fit_edge_bias = false;
      vs.emplace_back("nobias", v);
      v = {};
      v.min_step_c = 8;
      vs.emplace_back("step8", v);
      v = {};
      v.blend_frames = false;
      vs.emplace_back("nearest", v);
      for (const auto& [name, cfgv] : vs) {
        diag_runs.emplace_back("diag_var_" + name + "_exact_true_pan_", run(truth, offset_us, true, 1, -1, true, &cfgv));
        diag_runs.emplace_back("diag_var_" + name + "_", run(calib.rig, 0, true, 1, -1, false, &cfgv));
      }
    }
    for (const double sg : {0.15, 0.3}) {
      char name[64];
      std::snprintf(name, sizeof name, "diag_ambiguity_%.2fpx_", sg);
      diag_runs.emplace_back(std::string(name), run(calib.rig, 0, true, 0, sg));
      std::snprintf(name, sizeof name, "diag_ambiguity_%.2fpx_thermal_alignment_", sg);
      diag_runs.emplace_back(std::string(name), run(calib.rig, 0, true, 1, sg));
    }
    // The same with the laser's echoes (issue 16 §3): a beam with a second echo is flagged mixed.
    std::cerr << "board: fusing with the laser's echoes\n";
    const ex::EchoComparison echoes = ex::compareEchoes(
        sweep, cap.lines, t0, t1, {head.s.board_points, head.s.excluded, head.s.correct, 0},
        [&](const fu::SweepData& with) {
          const Fused f = fuseSweep(cap, calib.rig, with, 0, true);
          const Score se = score(f.cloud, scored, board);
          int by_echo = 0;
          for (size_t i = 0; i < f.cloud.size(); ++i)
            if (f.cloud.grid_index[i] >= 0 && (f.cloud.flags[i] & fu::FlagMixedEdge) &&
                with.echo_counts[size_t(f.cloud.grid_index[i])] >= 2)
              ++by_echo;
          return ex::BoardRun{se.board_points, se.excluded, se.correct, by_echo};
        });

    auto frac = [](int a, int b) { return b > 0 ? double(a) / b : 0.0; };
    rc::io::Json js = rc::io::Json::object();
    setScore(js, "", head.s, head.reg, head.cloud.hot_threshold_c, head.cloud.thermal_alignment);
    js.set("fraction_correct_without_motion_compensation", frac(no_mc.s.correct, no_mc.s.board_points - no_mc.s.excluded))
        .set("excluded_without_motion_compensation", no_mc.s.excluded);
    ex::setEchoKeys(js, echoes, fu::StreamFusionConfig{}.fusion.echo_mixed_rule);
    setScore(js, "diag_exact_calibration_", exact.s, exact.reg, exact.cloud.hot_threshold_c, exact.cloud.thermal_alignment);
    for (const auto& [name, r] : diag_runs) setScore(js, name, r.s, r.reg, r.cloud.hot_threshold_c, r.cloud.thermal_alignment);
    for (const auto& [name, r] : beam_runs) setScore(js, name, r.s, r.reg, r.cloud.hot_threshold_c, r.cloud.thermal_alignment);
    {
      rc::io::Json why = rc::io::Json::object();
      why.set("shipped", head.why).set("diag_exact_calibration_", exact.why);
      for (const auto& [name, r] : diag_runs) why.set(name, r.why);
      for (const auto& [name, r] : beam_runs) why.set(name, r.why);
      js.set("diag_wrong_breakdown", why);
    }
    setScore(js, "diag_no_clock_offset_", no_offset.s, no_offset.reg, no_offset.cloud.hot_threshold_c, no_offset.cloud.thermal_alignment);
    js.set("thermal_clock_offset_s", cc.rig_truth->thermal_clock_offset_s);
    js.set("calibration", ex::calibrationJson(calib, cal_err)
                              .set("laser_mount_correction_mrad_mm",
                                   rc::io::Json::array({calib.laser_mount_correction[0] * 1e3, calib.laser_mount_correction[1] * 1e3,
                                                        calib.laser_mount_correction[2] * 1e3, calib.laser_mount_correction[3] * 1e3}))
                              .set("laser_mount_rms_before_mm", calib.laser_mount_rms_before_m * 1e3)
                              .set("laser_mount_rms_after_mm", calib.laser_mount_rms_after_m * 1e3)
                              .set("laser_mount_matches", calib.laser_mount_matches)
                              .set("pan_axis_correction_mrad_mm",
                                   rc::io::Json::array({calib.pan_axis_correction[0] * 1e3, calib.pan_axis_correction[1] * 1e3,
                                                        calib.pan_axis_correction[2] * 1e3, calib.pan_axis_correction[3] * 1e3}))
                              .set("pan_axis_status", calib.pan_axis_status)
                              .set("pan_axis_rms_px", calib.pan_axis_rms_px)
                              .set("pan_axis_rms_plane_mm", calib.pan_axis_rms_plane_m * 1e3)
                              .set("diag_laser_shape_error_mm", cal_err.laser_shape_mm)
                              .set("diag_laser_shape_error_nominal_mm", ex::calibrationErrors(nominal, truth).laser_shape_mm));
    js.set("sweep_points", head.cloud.size()).set("thermal_frames", cap.thermal.size()).set("seed", seed)
        .set("rig_file", cc.rig_file)
        .set("scan_start_s", (t0 - ex::kWorldStartUs) * 1e-6).set("pan_deg", pan * 180 / M_PI)
        .set("configuration", "shipped (rc::fusion::StreamFusionConfig defaults = etc/fusion.conf)");
    if (from_cache) js.set("calibration_read_from", cache_file);
    if (!out_path.empty()) rc::io::writeJsonFile(out_path, js);
    std::cout << js.dump() << "\n";
    if (!png.empty()) drawBoard(png, head.cloud, head.s, scored, board);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-experiment-board: " << e.what() << "\n";
    return 1;
  }
}
