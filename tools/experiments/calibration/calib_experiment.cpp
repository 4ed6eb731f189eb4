// rc-experiment-calibration: the calibration experiment (issue 4 §1) against the simulator's truth.
//
//   rc-experiment-calibration --root DIR --out FILE.json [--runs N] [--rig etc/rigs/nodding.conf]
//                             [--scene etc/scenes/calib-board.scene] [--real-data DIR]
//                             [--yaml-dir DIR] [--dump DIR]
//
// Per seeded run:
//  1. RGB intrinsics: the board (etc/scenes/calib-board.scene) rendered from random poses by the
//     truth camera (640 x 480, radial-tangential distortion), 2 DN pixel noise, corners found on
//     the grey image, Zhang's method (cv::calibrateCamera, fixed aspect, 5 coefficients).
//  2. Thermal intrinsics: the same board rendered by the thermal camera (320 x 240, footprint
//     integration, NETD 0.1 degC, offset), normalised to 8 bits, corners, Zhang's method.
//  3. Laser-camera extrinsics: the robot (etc/rigs/nodding.conf) parked at several poses in front
//     of the board, the board at three leans in turn (--leans); at each a slow nodding sweep
//     (SimulatedLaser: 10 mm noise, conical beam, mixed pixels, the laser moving during each
//     line; --sweep-lines) and an RGB frame. The board is found in both (board_detect.hpp),
//     paired (matchBoards), then Tsai's linear method, the pose-only refinement with the plane
//     constraint and the joint refinement (extrinsics + board poses), with the calibrated RGB
//     intrinsics. Debug switches (environment): RC_CALIB_DEBUG=1 prints each board's errors
//     against the truth; RC_CALIB_TRUTH_INTRINSICS=1 uses the truth lens; RC_CALIB_LASER_NOISE=M
//     and RC_CALIB_DIVERGENCE=RAD change the laser; RC_CALIB_FOCAL=1 / RC_CALIB_PP=1 let the joint
//     refinement estimate the focal length / principal point; RC_CALIB_CAP=1 caps the plane
//     points at 1500 per board.
//  4. Thermal pan axis: at several robot poses, thermal frames at several pan angles plus a sweep
//     (the board's pose in the pan base frame, from the laser and the rig's mounts).
//  5. Thermal intrinsics with a hand-held board's difficulties (--hard-views, thermalHardRun):
//     partial views, a quarter of the contrast, more noise, a warm hand, both polarities, 8- and
//     16-bit; detectTarget and calibrateTargets (target.hpp) against the truth lens.
// And OpenCV's 13 real chessboard photographs (if present) through the same intrinsics code, and
// the real thermal views of a coded board (--thermal-real, ../shared/data/thermal-board): found,
// reprojection, and the spread of fx, fy, cx, cy over calibrations on random halves.
// Writes the JSON keys of the issue and, with --yaml-dir, the calibration files (OpenCV YAML).
#include <rc/cli/args.hpp>
#include <rc/io/json.hpp>
#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/board_pairs.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/pan.hpp>
#include <rc/calibration/rig_yaml.hpp>
#include <rc/calibration/target.hpp>
#include "sim_board.hpp"

#include <rc/geometry/kinematics.hpp>
#include <rc/io/cloud.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <Eigen/Eigenvalues>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace cal = rc::calibration;
using rc::experiments::BoardTruth;
using rc::experiments::boardInView;
using rc::experiments::boardTruth;
using rc::experiments::handHeldView;
using rc::experiments::leanedScene;
using rc::experiments::lookAt;
using rc::experiments::renderGrey;
using rc::experiments::robotPose;
namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::CameraModel;
using rc::geometry::Isometry3d;
constexpr double kDeg = M_PI / 180.0;

std::string num(double x, int prec = 6);

struct Truth {
  CameraModel rgb, thermal;
  Isometry3d T_robot_head, T_robot_rgb;  // rgb: optical frame
  Isometry3d T_robot_pan, T_pan_thermal;  // thermal: optical frame
  rc::geometry::KinematicChain chain;
  Isometry3d T_camera_head() const { return (T_robot_head.inverse() * T_robot_rgb).inverse(); }
};

Truth readTruth(const std::string& rig_path) {
  auto keys = rc::geometry::PropertiesFile::load(rig_path);
  const auto rig = rc::geometry::readRig(keys);
  const auto cm = rc::geometry::readCameraMount(keys);
  const auto tm = rc::geometry::readThermalMount(keys);
  Truth t;
  t.chain = rig.chain;
  t.T_robot_head = rig.T_robot_head;
  t.T_robot_rgb = cm.T_robot_body * cm.T_body_optical();
  t.T_robot_pan = tm.T_robot_pan;
  t.T_pan_thermal = tm.camera.T_robot_body * tm.camera.T_body_optical();
  // The truth lenses: the rig's fields of view with a plausible distortion (what calibration must find).
  t.rgb = CameraModel::fromFov(cm.width, cm.height, cm.hfov_rad,
                               2 * std::atan(std::tan(cm.hfov_rad / 2) * cm.height / cm.width));
  t.rgb.cx += 4.3, t.rgb.cy -= 3.1;
  t.rgb.k1 = -0.14, t.rgb.k2 = 0.06, t.rgb.p1 = 0.0008, t.rgb.p2 = -0.0006;
  const auto& tc = tm.camera;
  t.thermal = CameraModel::fromFov(tc.width, tc.height, tc.hfov_rad,
                                   2 * std::atan(std::tan(tc.hfov_rad / 2) * tc.height / tc.width));
  t.thermal.cx -= 2.2, t.thermal.cy += 1.7;
  t.thermal.k1 = -0.22, t.thermal.k2 = 0.09, t.thermal.p1 = -0.0007, t.thermal.p2 = 0.0005;
  t.rgb.validate();
  t.thermal.validate();
  return t;
}

cv::Mat renderThermal8(rc::sim::Renderer& r, const CameraModel& m, const rc::sim::ThermalSensor& s,
                       const Isometry3d& T_world_cam, std::int64_t stamp) {
  std::vector<float> c(size_t(m.width) * m.height);
  r.renderThermal(T_world_cam, m, s, stamp, c.data());
  const cv::Mat img(m.height, m.width, CV_32F, c.data());
  return cal::normaliseTo8Bit(img.clone());
}

const cal::Board kBoard{{5, 7}, 0.05};
constexpr double kMargin = 0.05;

struct IntrinsicsRun {
  cal::Result result;
  int rendered = 0, found = 0;
};

// Views from random poses in front of the board.
IntrinsicsRun intrinsicsRun(bool thermal, const Truth& truth, const BoardTruth& bt, rc::sim::Renderer& renderer,
                            int views, std::uint64_t seed, const std::string& dump_dir) {
  std::mt19937_64 rng(seed);
  const CameraModel& m = thermal ? truth.thermal : truth.rgb;
  rc::sim::ThermalSensor sensor;
  sensor.seed = seed;
  IntrinsicsRun out;
  std::vector<std::vector<cv::Point2f>> sets;
  int attempts = 0;
  while (int(sets.size()) < views && attempts < 50 * views && out.rendered < 3 * views) {
    ++attempts;
    const auto view = handHeldView(bt, thermal, rng);
    if (!view) continue;
    const Isometry3d& T = *view;
    if (!boardInView(m, T, bt, 6)) continue;
    cv::Mat img = thermal ? renderThermal8(renderer, m, sensor, T, std::int64_t(sets.size() + 1) * 125000)
                          : renderGrey(renderer, m, T, rng);
    ++out.rendered;
    cal::DetectOptions dopt;
    dopt.refine_epsilon = 0.001;
    dopt.refine_iterations = 100;
    const auto v = cal::detectCornersAdaptive(img, kBoard, dopt);
    if (!dump_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_%02d.png", thermal ? "thermal" : "rgb", out.rendered);
      cv::imwrite((fs::path(dump_dir) / name).string(), img);
    }
    if (!v.found) continue;
    ++out.found;
    sets.push_back(v.corners);
  }
  cal::CalibrateOptions copt;
  copt.fix_aspect = true;
  out.result = cal::calibrate(sets, kBoard, cv::Size(m.width, m.height), copt);
  if (std::getenv("RC_CALIB_DEBUG"))
    std::fprintf(stderr, "  %s: fx %.3f (true %.3f) cx %.3f (%.3f) cy %.3f (%.3f) k1 %.4f (%.4f) k2 %.4f k3 %.4f\n",
                 thermal ? "thermal" : "rgb", out.result.fx(), m.fx, out.result.cx(), m.cx, out.result.cy(), m.cy,
                 out.result.distortion[0], m.k1, out.result.distortion[1], out.result.distortion[4]);
  return out;
}

// The thermal board as a hand-held real one looks (issue 16): views with the board partly outside
// the image (a third of its outline may leave it), a quarter of the contrast with three times the
// noise, a warm hand-sized blob over the board's edge in every third view, the polarity inverted
// in every other view, and 16-bit counts in every fourth; found with detectTarget (partial views
// in grid coordinates), calibrated with calibrateTargets (outlier rejection).
struct HardRun {
  cal::Result result;
  int rendered = 0, found = 0, used = 0;
};

HardRun thermalHardRun(const Truth& truth, const BoardTruth& bt, rc::sim::Renderer& renderer, int views,
                       std::uint64_t seed, const std::string& dump_dir) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<float> noise(0.f, 0.3f);  // degC, on top of the sensor's 0.1 NETD
  const CameraModel& m = truth.thermal;
  rc::sim::ThermalSensor sensor;
  sensor.seed = seed;
  cal::Target target;
  target.type = cal::TargetType::Chessboard;
  target.inner = kBoard.inner;
  target.square_m = kBoard.square;
  HardRun out;
  std::vector<cal::TargetView> tviews;
  int attempts = 0;
  while (out.rendered < views && attempts < 100 * views) {
    ++attempts;
    const double d = 0.45 + 0.5 * u(rng);
    const double tilt = 60 * kDeg * std::sqrt(u(rng)), az = 2 * M_PI * u(rng);
    const Vector3d e1 = bt.T_world_face.linear().col(0), e2 = bt.T_world_face.linear().col(1);
    const Vector3d dir = (std::cos(tilt) * bt.normal + std::sin(tilt) * (std::cos(az) * e1 + std::sin(az) * e2)).normalized();
    const Vector3d pos = bt.centre + d * dir;
    if (pos.z() < 0.15) continue;
    // Aimed off the board's centre by up to 0.8 of its size: often cut by the image border.
    const Vector3d aim = bt.centre + (u(rng) - 0.5) * 0.5 * e1 + (u(rng) - 0.5) * 0.6 * e2;
    const Isometry3d T = lookAt(pos, aim, (u(rng) - 0.5) * 70 * kDeg);
    if (bt.normal.dot(T.translation() - bt.centre) <= 0) continue;
    // At least two thirds of the outline's corners... at least 2 of the 4 inside, and 35 % of the
    // board's area in view (sampled on a grid over the face).
    int inside = 0, area = 0;
    const Isometry3d Tc = T.inverse();
    for (const auto& q : bt.outline) {
      const auto px = m.project(Tc * q);
      inside += px && px->x() >= 0 && px->y() >= 0 && px->x() < m.width && px->y() < m.height;
    }
    for (int a = 0; a < 10; ++a)
      for (int b = 0; b < 10; ++b) {
        const Vector3d q = bt.T_world_face * Vector3d((a + 0.5) / 10 * 0.3 - 0.15, (b + 0.5) / 10 * 0.4 - 0.2, 0);
        const auto px = m.project(Tc * q);
        area += px && px->x() >= 2 && px->y() >= 2 && px->x() < m.width - 2 && px->y() < m.height - 2;
      }
    if (inside < 2 || area < 35) continue;
    std::vector<float> c(size_t(m.width) * m.height);
    renderer.renderThermal(T, m, sensor, std::int64_t(out.rendered + 1) * 125000, c.data());
    cv::Mat img(m.height, m.width, CV_32F, c.data());
    img = img.clone();
    const float median = [&] {
      std::vector<float> v(c);
      std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
      return v[v.size() / 2];
    }();
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        float& t = img.at<float>(y, x);
        t = median + 0.25f * (t - median) + noise(rng);
      }
    const int k = out.rendered;
    if (k % 3 == 2) {
      // A warm hand (34 degC) over the board's rim.
      const Vector3d edge = bt.T_world_face * Vector3d((u(rng) - 0.5) * 0.3, (u(rng) < 0.5 ? -1 : 1) * 0.2, 0);
      const auto px = m.project(Tc * edge);
      if (px) cv::ellipse(img, cv::Point(int(px->x()), int(px->y())), cv::Size(14, 22), 360 * u(rng), 0, 360, cv::Scalar(34), -1);
    }
    if (k % 2 == 1) img = -img;  // cold-on-warm
    cv::Mat input;
    if (k % 4 == 3) {
      double lo = 0, hi = 0;
      cv::minMaxLoc(img, &lo, &hi);
      img.convertTo(input, CV_16U, 400.0, -lo * 400.0 + 1000);  // 16-bit counts, 2.5 mK each
    } else {
      input = cal::normaliseTo8Bit(img);
    }
    ++out.rendered;
    if (!dump_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "thermal_hard_%02d.png", out.rendered);
      cv::imwrite((fs::path(dump_dir) / name).string(), input);
    }
    auto v = cal::detectTarget(input, target, {}, "hard " + std::to_string(out.rendered));
    out.found += v.found;
    tviews.push_back(std::move(v));
  }
  cal::TargetCalibrateOptions copt;
  copt.fix_aspect = true;
  const auto tc = cal::calibrateTargets(tviews, target, cv::Size(m.width, m.height), copt);
  out.result = tc.result;
  out.used = tc.used;
  return out;
}

// The real thermal views (../shared/data/thermal-board, Schramm et al.'s coded board): how many
// views give a board, the reprojection error, and the spread of fx, fy, cx, cy between
// calibrations on random halves of the views (20 seeded splits).
struct RealThermal {
  int images = 0, found = 0, identified = 0, used = 0;
  cal::Result result;
  double half_spread_median_pct = 0, half_spread_max_pct = 0;
  // Per parameter (fx, fy, cx, cy): median and worst over the splits of the relative difference
  // between the two halves (% of the parameter itself, as the goal's "within 1 % of each other").
  double param_median_pct[4] = {0, 0, 0, 0}, param_max_pct[4] = {0, 0, 0, 0};
  // calibrateTargets' own decision on p1, p2 (auto_tangent) over all views.
  std::string auto_tangential;
  bool auto_zeroed = false;
  cal::Result auto_result;
};

// detect: the corner refinement (the default: the blurred X-corner model fit; corner_model =
// false: the saddle point alone, the method before).
RealThermal realThermal(const std::string& dir, const cal::TargetDetectOptions& detect = {}) {
  RealThermal out;
  const auto paths = cal::expandPattern((fs::path(dir) / "images" / "*.png").string());
  const cal::Target target = cal::mrtCodedTarget();
  std::vector<cal::TargetView> views;
  cv::Size size;
  for (const auto& p : paths) {
    const cv::Mat img = cv::imread(p, cv::IMREAD_UNCHANGED);
    if (img.empty()) throw std::runtime_error("cannot read " + p);
    size = img.size();
    views.push_back(cal::detectTarget(img, target, detect, p));
    out.found += views.back().found;
    out.identified += views.back().found && views.back().identified;
  }
  out.images = int(paths.size());
  cal::TargetCalibrateOptions copt;
  // p1 = p2 = 0, as measured before. The decision from the data (auto_tangent: 5-fold
  // cross-validation, one-standard-error rule) keeps them on all 30 views (held-out error lower by
  // 1.6 standard errors) but fixes them on most halves, and the flip moves cx by about 1 px: its
  // outcome on all views is reported (thermal_real_auto_tangent), the splits keep the fixed model.
  copt.zero_tangent = true;
  {
    cal::TargetCalibrateOptions auto_opt;
    const auto au = cal::calibrateTargets(views, target, size, auto_opt);
    out.auto_tangential = au.tangential;
    out.auto_zeroed = au.tangent_zeroed;
    out.auto_result = au.result;
  }
  const auto all = cal::calibrateTargets(views, target, size, copt);
  out.result = all.result;
  out.used = all.used;
  std::mt19937_64 rng(16);
  std::vector<double> spread, per[4];
  for (int split = 0; split < 20; ++split) {
    std::vector<size_t> idx(views.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    std::vector<cal::TargetView> a, b;
    for (size_t i = 0; i < idx.size(); ++i) (i < idx.size() / 2 ? a : b).push_back(views[idx[i]]);
    const auto ra = cal::calibrateTargets(a, target, size, copt).result;
    const auto rb = cal::calibrateTargets(b, target, size, copt).result;
    const double pa[4] = {ra.fx(), ra.fy(), ra.cx(), ra.cy()}, pb[4] = {rb.fx(), rb.fy(), rb.cx(), rb.cy()};
    double worst = 0;
    for (int k = 0; k < 4; ++k) {
      per[k].push_back(200 * std::abs(pa[k] - pb[k]) / (pa[k] + pb[k]));
      worst = std::max(worst, per[k].back());
    }
    spread.push_back(worst);
  }
  std::sort(spread.begin(), spread.end());
  out.half_spread_median_pct = 0.5 * (spread[9] + spread[10]);
  out.half_spread_max_pct = spread.back();
  for (int k = 0; k < 4; ++k) {
    std::sort(per[k].begin(), per[k].end());
    out.param_median_pct[k] = 0.5 * (per[k][9] + per[k][10]);
    out.param_max_pct[k] = per[k].back();
  }
  return out;
}

cal::LaserGrid sweep(const rc::sim::SimulatedLaser& laser, const Truth& truth, const Isometry3d& T_world_robot,
                     int lines, double q0, double q1, std::int64_t t0_us) {
  const auto& lm = laser.model();
  const double period_us = lm.line_period_s * 1e6;
  const double rate = (q1 - q0) / (lines * period_us);  // rad per microsecond
  cal::LaserGrid g;
  g.lines = lines;
  g.beams = lm.beams;
  g.points.assign(size_t(lines) * lm.beams, Eigen::Vector3f::Constant(std::nanf("")));
  std::vector<float> r(size_t(lm.beams));
  const Isometry3d T_world_head = T_world_robot * truth.T_robot_head;
  for (int l = 0; l < lines; ++l) {
    const std::int64_t stamp = t0_us + std::int64_t(l * period_us);
    auto q_at = [&](std::int64_t t) { return q0 + rate * double(t - t0_us); };
    laser.scan(stamp, [&](std::int64_t t) { return T_world_head * truth.chain.T_head_laser(q_at(t)); }, r.data(), nullptr);
    for (int b = 0; b < lm.beams; ++b)
      if (r[size_t(b)] > 0)
        g.points[size_t(l) * lm.beams + b] =
            truth.chain.point(r[size_t(b)], lm.beamAngle(b), q_at(stamp + lm.beamOffsetUs(b))).cast<float>();
  }
  return g;
}

void dumpSweep(const cal::LaserGrid& g, const std::string& path) {
  rc::io::Cloud c;
  c.property("line");
  c.property("beam");
  for (int l = 0; l < g.lines; ++l)
    for (int b = 0; b < g.beams; ++b) {
      const auto& p = g.at(l, b);
      if (!p.allFinite()) continue;
      c.x.push_back(p.x()), c.y.push_back(p.y()), c.z.push_back(p.z());
      c.property("line").push_back(float(l));
      c.property("beam").push_back(float(b));
    }
  c.comment = "laser sweep in the head frame; line/beam: grid indices (rc-calibrate extrinsics)";
  rc::io::writePly(path, c);
}

struct ExtrinsicsRun {
  double t_lin = 0, r_lin = 0, t_ref = 0, r_ref = 0, t_corner_only = 0, r_corner_only = 0, t_planes_only = 0,
         r_planes_only = 0;
  double fx_linear = 0, rms_ref_px = 0, rms_plane_m = 0, laser_corner_err_m = 0, fx_joint = 0;
  double t_pose_only = 0, r_pose_only = 0;
  int boards = 0;
  Isometry3d T_ref;
};

// The board on its stand at another lean: the scene's `board` box turned about the world y axis
// through its centre so that its face leans back by lean_rad (the scene file's board: 35 deg).
// A calibration needs board normals that differ in elevation as well as in azimuth: with one
// lean every normal lies on one cone and the translation along the board's slope is poorly
// conditioned (a 1 mm plane error became ~7 mm).
ExtrinsicsRun extrinsicsRun(const Truth& truth, const rc::sim::Scene& base_scene, const std::vector<double>& leans_deg,
                            const CameraModel& rgb_cal, int poses, std::uint64_t seed,
                            const std::string& dump_dir, double pixel_sigma, int sweep_lines) {
  std::mt19937_64 rng(seed * 7919 + 1);
  rc::sim::LaserModel lm;
  lm.seed = seed;
  if (const char* e = std::getenv("RC_CALIB_LASER_NOISE")) lm.range_noise_sigma_m = std::atof(e);
  if (const char* e = std::getenv("RC_CALIB_DIVERGENCE")) lm.divergence_rad = std::atof(e);
  const std::vector<rc::experiments::BoardStand> stands = rc::experiments::boardStands(base_scene, leans_deg, lm);
  double corner_err = 0;
  const Isometry3d T_cam_head_true = truth.T_camera_head();
  // The leans take turns; the azimuths sweep -40..40 deg for each lean.
  const rc::experiments::BoardPairs captured = rc::experiments::captureBoardPairs(
      stands, poses, truth.rgb, truth.T_robot_rgb, rgb_cal, kBoard, kMargin, rng,
      [&](const rc::experiments::BoardStand& st, const Isometry3d& T_world_robot, int k, int) {
        // A slow calibration nod (sweep_lines lines over the same range; 1080 = 27 s): the board's
        // normal from the laser is the rotation's main source of noise.
        return sweep(*st.laser, truth, T_world_robot, sweep_lines, -1.3, 1.3,
                     std::int64_t(seed) * 10000000000 + std::int64_t(k) * 100000000);
      },
      [&](int k, const rc::experiments::BoardStand& st, const Isometry3d& T_world_robot, const cv::Mat& img,
          const cal::LaserGrid& grid, const cal::LaserBoard& b, const cal::ImageBoard& ib) {
        const BoardTruth& bt = st.bt;
        const Isometry3d T_world_cam = T_world_robot * truth.T_robot_rgb;
        if (!dump_dir.empty()) {
          char name[64];
          std::snprintf(name, sizeof name, "pair_%02d", k);
          cv::imwrite((fs::path(dump_dir) / (std::string(name) + ".png")).string(), img);
          dumpSweep(grid, (fs::path(dump_dir) / (std::string(name) + ".ply")).string());
        }
        // Laser board centre against the truth (head frame).
        const Vector3d true_centre_head = (T_world_robot * truth.T_robot_head).inverse() * bt.centre;
        corner_err += (b.pose.T_sensor_board.translation() - true_centre_head).squaredNorm();
        if (std::getenv("RC_CALIB_DEBUG")) {
          const Isometry3d T_head_world = (T_world_robot * truth.T_robot_head).inverse();
          const Vector3d n_true_head = -(T_head_world.linear() * bt.normal);  // away from the sensor
          const Vector3d n_true_cam = (T_world_cam.inverse().linear() * -bt.normal);
          const Vector3d c_true_cam = T_world_cam.inverse() * bt.centre;
          const Vector3d dl = T_head_world.linear().transpose() * (b.pose.T_sensor_board.translation() - true_centre_head);
          const Vector3d dc = ib.pose.T_sensor_board.translation() - c_true_cam;
          // The robot's azimuth and distance about the board's foot (as captureBoardPairs drew them).
          const Vector3d to_board = Vector3d(bt.centre.x(), bt.centre.y(), 0) - T_world_robot.translation();
          const double az = std::atan2(to_board.y(), to_board.x()), dist = to_board.head<2>().norm();
          std::fprintf(stderr,
                       "  board %d az %.0f dist %.2f: laser normal %.3f deg centre err %.1f mm (world %.1f %.1f %.1f), "
                       "camera normal %.3f deg centre err %.1f mm, %zu pts edge rms %.1f mm; plane offset err laser %.2f mm "
                       "camera %.2f mm\n",
                       k, az / kDeg, dist, std::acos(std::min(1.0, b.pose.T_sensor_board.linear().col(2).dot(n_true_head))) / kDeg,
                       dl.norm() * 1e3, dl.x() * 1e3, dl.y() * 1e3, dl.z() * 1e3,
                       std::acos(std::min(1.0, ib.pose.T_sensor_board.linear().col(2).dot(n_true_cam))) / kDeg, dc.norm() * 1e3,
                       b.inliers.size(), b.edge_rms_m * 1e3, n_true_head.dot(b.pose.T_sensor_board.translation() - true_centre_head) * 1e3,
                       n_true_cam.dot(dc) * 1e3);
          // The interior points' plane (what the plane constraint uses).
          const auto ip = cal::interiorPoints(b);
          Vector3d mu = Vector3d::Zero();
          for (const auto& p : ip) mu += p;
          mu /= double(ip.size());
          Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
          for (const auto& p : ip) C += (p - mu) * (p - mu).transpose();
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
          const Vector3d ni = es.eigenvectors().col(0);
          std::fprintf(stderr, "    lean %.0f: interior %zu pts normal err %.3f deg, offset err %.2f mm\n", st.lean_deg, ip.size(),
                       std::acos(std::min(1.0, std::abs(ni.dot(n_true_head)))) / kDeg,
                       n_true_head.dot(mu - true_centre_head) * 1e3);
        }
      });
  const std::vector<cal::LaserBoard>& lboards = captured.laser;
  const std::vector<cal::ImageBoard>& ibs = captured.image;
  ExtrinsicsRun out;
  out.boards = int(lboards.size());
  out.laser_corner_err_m = lboards.empty() ? 0 : std::sqrt(corner_err / double(lboards.size()));
  const auto pairs = cal::pairBoards(rgb_cal, lboards, ibs, std::getenv("RC_CALIB_CAP") ? 1500 : 0);
  const auto& match = pairs.match;
  const auto& px = pairs.pixels;
  const auto& lin = pairs.linear;
  const auto& planes = pairs.planes;
  out.t_lin = cal::translationError(lin.T_camera_laser, T_cam_head_true);
  out.r_lin = cal::rotationError(lin.T_camera_laser, T_cam_head_true);
  out.fx_linear = lin.fx;
  cal::RefineOptions ro;
  ro.pixel_sigma = pixel_sigma;  // the laser's corners: ~8 mm at 1.7 m, ~3 px
  ro.plane_sigma_m = 0.010;  // the laser's range noise
  const auto corner_only = [&] {
    cal::RefineOptions o = ro;
    o.use_planes = false;
    return cal::refineExtrinsics(rgb_cal, lin.T_camera_laser, match.laser_points, px, {}, o);
  }();
  out.t_corner_only = cal::translationError(corner_only.T_camera_laser, T_cam_head_true);
  out.r_corner_only = cal::rotationError(corner_only.T_camera_laser, T_cam_head_true);
  {
    cal::RefineOptions o = ro;
    o.use_correspondences = false;
    const auto po = cal::refineExtrinsics(rgb_cal, lin.T_camera_laser, match.laser_points, px, planes, o);
    out.t_planes_only = cal::translationError(po.T_camera_laser, T_cam_head_true);
    out.r_planes_only = cal::rotationError(po.T_camera_laser, T_cam_head_true);
  }
  const auto ref = cal::refineExtrinsics(rgb_cal, lin.T_camera_laser, match.laser_points, px, planes, ro);
  out.t_pose_only = cal::translationError(ref.T_camera_laser, T_cam_head_true);
  out.r_pose_only = cal::rotationError(ref.T_camera_laser, T_cam_head_true);
  // The joint refinement: extrinsics, board poses and the focal length, from the chessboard
  // corners and the laser points on each board's plane.
  const std::vector<cal::JointBoard> jb = cal::jointBoards(kBoard, ibs, planes);
  cal::JointOptions jo;
  jo.estimate_focal = std::getenv("RC_CALIB_FOCAL") != nullptr;
  jo.estimate_principal_point = std::getenv("RC_CALIB_PP") != nullptr;
  const auto joint = cal::refineExtrinsicsJoint(rgb_cal, ref.T_camera_laser, jb, jo);
  out.t_ref = cal::translationError(joint.T_camera_laser, T_cam_head_true);
  out.r_ref = cal::rotationError(joint.T_camera_laser, T_cam_head_true);
  out.rms_ref_px = joint.rms_px;
  out.rms_plane_m = joint.rms_plane_m;
  out.fx_joint = joint.camera.fx;
  out.T_ref = joint.T_camera_laser;
  if (std::getenv("RC_CALIB_DEBUG"))
    std::fprintf(stderr, "  pose-only %.2f mm %.3f deg; joint %.2f mm %.3f deg, fx %.3f -> %.3f (true %.3f), "
                 "cx %.2f cy %.2f, %.3f px, plane %.2f mm, %d it\n",
                 out.t_pose_only * 1e3, out.r_pose_only / kDeg, out.t_ref * 1e3, out.r_ref / kDeg, rgb_cal.fx,
                 joint.camera.fx, truth.rgb.fx, joint.camera.cx, joint.camera.cy, joint.rms_px,
                 joint.rms_plane_m * 1e3, joint.iterations);
  if (std::getenv("RC_CALIB_DEBUG")) {
    const Isometry3d E = joint.T_camera_laser * T_cam_head_true.inverse();
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(E.linear()));
    const Vector3d dt = joint.T_camera_laser.translation() - T_cam_head_true.translation();
    std::fprintf(stderr, "  joint error (camera frame): t %.2f %.2f %.2f mm, rotation %.3f deg about %.2f %.2f %.2f\n",
                 dt.x() * 1e3, dt.y() * 1e3, dt.z() * 1e3, aa.angle() / kDeg, aa.axis().x(), aa.axis().y(), aa.axis().z());
  }
  if (std::getenv("RC_CALIB_DEBUG"))
    std::fprintf(stderr, "  joint sigma: rot %.3f %.3f %.3f deg, trans %.2f %.2f %.2f mm\n",
                 std::sqrt(joint.covariance(0, 0)) / kDeg, std::sqrt(joint.covariance(1, 1)) / kDeg,
                 std::sqrt(joint.covariance(2, 2)) / kDeg, std::sqrt(joint.covariance(3, 3)) * 1e3,
                 std::sqrt(joint.covariance(4, 4)) * 1e3, std::sqrt(joint.covariance(5, 5)) * 1e3);
  return out;
}

struct PanRun {
  double t_err = 0, r_err = 0, axis_deg = 0, axis_offset = 0, rms_px = 0;
  double axis_deg_nominal = 0, axis_offset_nominal = 0;
  int views = 0, placements = 0;
  Isometry3d T;
};

PanRun panRun(const Truth& truth, const BoardTruth& bt, std::shared_ptr<const rc::sim::Scene> scene,
              rc::sim::Renderer& renderer, const CameraModel& th_cal, std::uint64_t seed, const std::string& dump_dir) {
  std::mt19937_64 rng(seed * 104729 + 3);
  std::uniform_real_distribution<double> u(0, 1);
  rc::sim::LaserModel lm;
  lm.seed = seed + 1000;
  rc::sim::SimulatedLaser laser(scene, lm);
  rc::sim::ThermalSensor sensor;
  sensor.seed = seed + 2000;
  std::vector<cal::PanView> views;
  std::vector<cal::BoardPose> known;
  const Vector3d ground(bt.centre.x(), bt.centre.y(), 0);
  const double azimuths[] = {-50, -20, 15, 45};  // the board's direction in the pan base frame
  int placement = 0;
  for (double a : azimuths) {
    const double az_world = (u(rng) - 0.5) * 50 * kDeg;  // where the robot stands around the board
    const double dist = 1.0 + 0.3 * u(rng);
    // The robot's heading puts the board at azimuth a of the pan base.
    const Isometry3d T_world_robot = robotPose(ground, az_world, dist, -a * kDeg);
    std::vector<cal::PanView> here;
    for (int k = -2; k <= 2; ++k) {
      const double q = a * kDeg + k * 5 * kDeg + (u(rng) - 0.5) * 2 * kDeg;
      // The pan table's encoder: 4096 counts per turn.
      const double q_read = std::round(q / (2 * M_PI / 4096)) * (2 * M_PI / 4096);
      const Isometry3d T_world_cam = T_world_robot * truth.T_robot_pan * cal::panCameraPose(truth.T_pan_thermal, q_read);
      if (!boardInView(truth.thermal, T_world_cam, bt, 4)) continue;
      const cv::Mat img = renderThermal8(renderer, truth.thermal, sensor, T_world_cam,
                                         std::int64_t(placement * 10 + k + 3) * 125000);
      if (!dump_dir.empty()) {
        char name[64];
        std::snprintf(name, sizeof name, "pan_%d_%+d.png", placement, k);
        cv::imwrite((fs::path(dump_dir) / name).string(), img);
      }
      const auto ib = cal::detectBoardInImage(img, kBoard, kMargin, th_cal);
      if (!ib) continue;
      if (!dump_dir.empty()) {
        std::ofstream csv((fs::path(dump_dir) / "pan_views.csv").string(), std::ios::app);
        char name[64];
        std::snprintf(name, sizeof name, "pan_%d_%+d.png", placement, k);
        csv << name << "," << num(q_read, 12) << "," << placement << "\n";
      }
      cal::PanView v;
      v.pan_rad = q_read;
      v.placement = placement;
      v.corners = ib->corners;
      here.push_back(v);
    }
    if (here.size() < 2) continue;
    const auto grid = sweep(laser, truth, T_world_robot, 360, -1.3, 1.3, std::int64_t(seed) * 100000000 + placement * 10000000);
    cal::LaserBoard b;
    try {
      b = cal::detectBoardInSweep(grid, cal::RectBoard{0.30, 0.40});
    } catch (const cal::CalibrationError&) {
      continue;
    }
    cal::BoardPose bp = b.pose;
    bp.T_sensor_board = truth.T_robot_pan.inverse() * truth.T_robot_head * b.pose.T_sensor_board;
    known.push_back(bp);
    views.insert(views.end(), here.begin(), here.end());
    ++placement;
  }
  PanRun out;
  out.views = int(views.size());
  out.placements = placement;
  // The drawing's mount: the truth off by 1 cm and 1 deg (what a mechanical drawing gives).
  cal::PanOptions po;
  po.nominal_T_pan_camera = rc::geometry::fromXyzRpy(0.01, -0.006, 0.008, 1 * kDeg, -0.8 * kDeg, 0.7 * kDeg) * truth.T_pan_thermal;
  Vector3d axis_t, point_t;
  cal::panAxisInCamera(truth.T_pan_thermal, axis_t, point_t);
  {
    const auto r = cal::calibratePan(th_cal, kBoard, kMargin, views, po);
    out.axis_deg_nominal = std::acos(std::min(1.0, r.axis_camera.dot(axis_t))) / kDeg;
    out.axis_offset_nominal = (r.axis_point_camera - point_t).norm();
  }
  po.known_boards = known;
  const auto r = cal::calibratePan(th_cal, kBoard, kMargin, views, po);
  out.t_err = cal::translationError(r.T_pan_camera, truth.T_pan_thermal);
  out.r_err = cal::rotationError(r.T_pan_camera, truth.T_pan_thermal);
  out.axis_deg = std::acos(std::min(1.0, r.axis_camera.dot(axis_t))) / kDeg;
  out.axis_offset = (r.axis_point_camera - point_t).norm();
  out.rms_px = r.rms_px;
  out.T = r.T_pan_camera;
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}
double maxOf(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}

std::string num(double x, int prec) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, x);
  return b;
}

const char* kUsage =
    "usage: rc-experiment-calibration --root DIR --out FILE.json [--runs N] [--rig FILE] [--scene FILE]\n"
    "                                 [--real-data DIR] [--yaml-dir DIR] [--dump DIR] [--rgb-views N]\n"
    "                                 [--thermal-views N] [--poses N] [--corner-sigma PX]\n"
    "                                 [--sweep-lines N] [--leans DEG,DEG,..]  (board leans for the extrinsics, default 35,10,-15)\n"
    "                                 [--thermal-real DIR] [--hard-views N]\n";

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::string root = ".", out_path, rig, scene_path, real_dir, yaml_dir, dump_dir, thermal_real_dir;
  int runs = 3, rgb_views = 30, thermal_views = 25, poses = 9, sweep_lines = 1080, hard_views = 25;
  double corner_sigma = 3.0;
  std::vector<double> leans{35, 10, -15};
  try {
    rc::cli::Args args(argc, argv);
    while (args.next()) {
      const std::string& a = args.arg();
      auto value = [&] { return args.value(); };
      if (a == "--root") root = value();
      else if (a == "--out") out_path = value();
      else if (a == "--runs") runs = std::stoi(value());
      else if (a == "--rig") rig = value();
      else if (a == "--scene") scene_path = value();
      else if (a == "--real-data") real_dir = value();
      else if (a == "--thermal-real") thermal_real_dir = value();
      else if (a == "--hard-views") hard_views = std::stoi(value());
      else if (a == "--yaml-dir") yaml_dir = value();
      else if (a == "--dump") dump_dir = value();
      else if (a == "--rgb-views") rgb_views = std::stoi(value());
      else if (a == "--thermal-views") thermal_views = std::stoi(value());
      else if (a == "--poses") poses = std::stoi(value());
      else if (a == "--sweep-lines") sweep_lines = std::stoi(value());
      else if (a == "--corner-sigma") corner_sigma = std::stod(value());
      else if (a == "--leans") {
        leans.clear();
        std::stringstream ss(value());
        for (std::string item; std::getline(ss, item, ',');) leans.push_back(std::stod(item));
        if (leans.empty()) throw std::runtime_error("--leans needs at least one angle");
        for (double l : leans)
          if (!(std::abs(l) < 60)) throw std::runtime_error("--leans: each lean must be within +-60 deg");
      }
      else if (a == "-h" || a == "--help") { std::fputs(kUsage, stdout); return 0; }
      else throw std::runtime_error("unknown option '" + a + "'");
    }
    if (out_path.empty()) throw std::runtime_error("--out FILE.json is required");
    if (runs < 1 || rgb_views < 4 || thermal_views < 4 || poses < 3 || sweep_lines < 50)
      throw std::runtime_error("--runs >= 1, --rgb-views/--thermal-views >= 4, --poses >= 3, --sweep-lines >= 50");
    if (rig.empty()) rig = (fs::path(root) / "etc/rigs/nodding.conf").string();
    if (scene_path.empty()) scene_path = (fs::path(root) / "etc/scenes/calib-board.scene").string();
    if (real_dir.empty()) real_dir = (fs::path(root) / "../shared/data/opencv-chessboard").string();
    if (thermal_real_dir.empty()) thermal_real_dir = (fs::path(root) / "../shared/data/thermal-board").string();
    if (hard_views < 4) throw std::runtime_error("--hard-views >= 4");
    if (!dump_dir.empty()) {
      fs::create_directories(dump_dir);
      fs::remove(fs::path(dump_dir) / "pan_views.csv");
    }
    if (!yaml_dir.empty()) fs::create_directories(yaml_dir);

    const Truth truth = readTruth(rig);
    auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
    const BoardTruth bt = boardTruth(*scene);
    rc::sim::Renderer renderer(scene);

    std::vector<double> rgb_rep, th_rep, rgb_fx_err, th_fx_err, t_lin, r_lin, t_ref, r_ref, t_co, r_co, t_po, r_po, fx_lin;
    std::vector<double> t_pose, r_pose;
    std::vector<double> hard_found, hard_rep, hard_fx_err, hard_used;
    std::vector<double> pan_t, pan_r, pan_axis, pan_off, pan_axis_nom, pan_off_nom, pan_rep, laser_centre, boards;
    cal::Result rgb_first, th_first;
    Isometry3d ext_first, pan_first;
    for (int run = 0; run < runs; ++run) {
      const std::uint64_t seed = 1 + run;
      const std::string dump = run == 0 ? dump_dir : "";
      std::fprintf(stderr, "run %d: RGB intrinsics\n", run + 1);
      const auto rgb = intrinsicsRun(false, truth, bt, renderer, rgb_views, seed, dump);
      std::fprintf(stderr, "run %d: thermal intrinsics\n", run + 1);
      const auto th = intrinsicsRun(true, truth, bt, renderer, thermal_views, seed + 500, dump);
      rgb_rep.push_back(rgb.result.mean_error);
      th_rep.push_back(th.result.mean_error);
      std::fprintf(stderr, "run %d: thermal intrinsics, hand-held difficulties\n", run + 1);
      const auto hard = thermalHardRun(truth, bt, renderer, hard_views, seed + 900, dump);
      hard_found.push_back(double(hard.found) / hard.rendered);
      hard_rep.push_back(hard.result.mean_error);
      hard_fx_err.push_back(std::abs(hard.result.fx() - truth.thermal.fx) / truth.thermal.fx);
      hard_used.push_back(hard.used);
      rgb_fx_err.push_back(std::abs(rgb.result.fx() - truth.rgb.fx) / truth.rgb.fx);
      th_fx_err.push_back(std::abs(th.result.fx() - truth.thermal.fx) / truth.thermal.fx);
      const CameraModel rgb_cal = std::getenv("RC_CALIB_TRUTH_INTRINSICS") ? truth.rgb : cal::cameraModel(rgb.result);
      const CameraModel th_cal = cal::cameraModel(th.result);
      std::fprintf(stderr, "run %d: laser-camera extrinsics\n", run + 1);
      const auto ex = extrinsicsRun(truth, *scene, leans, rgb_cal, poses, seed, dump, corner_sigma, sweep_lines);
      t_lin.push_back(ex.t_lin * 1000), r_lin.push_back(ex.r_lin / kDeg);
      t_ref.push_back(ex.t_ref * 1000), r_ref.push_back(ex.r_ref / kDeg);
      t_co.push_back(ex.t_corner_only * 1000), r_co.push_back(ex.r_corner_only / kDeg);
      t_po.push_back(ex.t_planes_only * 1000), r_po.push_back(ex.r_planes_only / kDeg);
      t_pose.push_back(ex.t_pose_only * 1000), r_pose.push_back(ex.r_pose_only / kDeg);
      fx_lin.push_back(ex.fx_linear);
      laser_centre.push_back(ex.laser_corner_err_m * 1000);
      boards.push_back(ex.boards);
      std::fprintf(stderr, "run %d: thermal pan axis\n", run + 1);
      const auto pan = panRun(truth, bt, scene, renderer, th_cal, seed, dump);
      pan_t.push_back(pan.t_err * 1000), pan_r.push_back(pan.r_err / kDeg);
      pan_axis.push_back(pan.axis_deg), pan_off.push_back(pan.axis_offset * 1000);
      pan_axis_nom.push_back(pan.axis_deg_nominal), pan_off_nom.push_back(pan.axis_offset_nominal * 1000);
      pan_rep.push_back(pan.rms_px);
      if (run == 0) rgb_first = rgb.result, th_first = th.result, ext_first = ex.T_ref, pan_first = pan.T;
      std::fprintf(stderr,
                   "run %d: rgb %.3f px (%d/%d views), thermal %.3f px (%d/%d), extrinsics linear %.1f mm %.3f deg, "
                   "refined %.2f mm %.3f deg (%d boards), pan %.2f mm %.3f deg (%d views)\n",
                   run + 1, rgb.result.mean_error, rgb.found, rgb.rendered, th.result.mean_error, th.found, th.rendered,
                   ex.t_lin * 1000, ex.r_lin / kDeg, ex.t_ref * 1000, ex.r_ref / kDeg, ex.boards, pan.t_err * 1000,
                   pan.r_err / kDeg, pan.views);
    }

    using rc::io::Json;
    Json js = Json::object();
    auto num6 = [](double x) { return Json::sig(x, 6); };
    auto arr = [](const std::vector<double>& v) {
      Json a = Json::array();
      for (double x : v) a.push(Json::sig(x, 6));
      return a;
    };
    js.set("runs", runs);
    js.set("rgb_reprojection_px", num6(mean(rgb_rep)));
    js.set("thermal_reprojection_px", num6(mean(th_rep)));
    js.set("extrinsic_translation_error_mm_linear", num6(mean(t_lin)));
    js.set("extrinsic_rotation_error_deg_linear", num6(mean(r_lin)));
    js.set("extrinsic_translation_error_mm_refined", num6(mean(t_ref)));
    js.set("extrinsic_rotation_error_deg_refined", num6(mean(r_ref)));
    js.set("extrinsic_translation_error_mm_refined_max", num6(maxOf(t_ref)));
    js.set("extrinsic_rotation_error_deg_refined_max", num6(maxOf(r_ref)));
    js.set("extrinsic_translation_error_mm_pose_only", num6(mean(t_pose)));
    js.set("extrinsic_rotation_error_deg_pose_only", num6(mean(r_pose)));
    js.set("extrinsic_translation_error_mm_corners_only", num6(mean(t_co)));
    js.set("extrinsic_rotation_error_deg_corners_only", num6(mean(r_co)));
    js.set("extrinsic_translation_error_mm_planes_only", num6(mean(t_po)));
    js.set("extrinsic_rotation_error_deg_planes_only", num6(mean(r_po)));
    js.set("thermal_pan_translation_error_mm", num6(mean(pan_t)));
    js.set("thermal_pan_rotation_error_deg", num6(mean(pan_r)));
    js.set("thermal_pan_axis_angle_error_deg", num6(mean(pan_axis)));
    js.set("thermal_pan_axis_offset_error_mm", num6(mean(pan_off)));
    js.set("thermal_pan_axis_angle_error_deg_without_laser", num6(mean(pan_axis_nom)));
    js.set("thermal_pan_axis_offset_error_mm_without_laser", num6(mean(pan_off_nom)));
    js.set("thermal_pan_reprojection_px", num6(mean(pan_rep)));
    js.set("rgb_fx_relative_error", num6(mean(rgb_fx_err)));
    js.set("thermal_fx_relative_error", num6(mean(th_fx_err)));
    js.set("thermal_hard_found", num6(mean(hard_found)));
    js.set("thermal_hard_reprojection_px", num6(mean(hard_rep)));
    js.set("thermal_hard_fx_relative_error", num6(mean(hard_fx_err)));
    js.set("thermal_hard_views_used", num6(mean(hard_used)));
    Json per_run = Json::object();
    per_run.set("rgb_reprojection_px", arr(rgb_rep));
    per_run.set("thermal_reprojection_px", arr(th_rep));
    per_run.set("extrinsic_translation_error_mm_linear", arr(t_lin));
    per_run.set("extrinsic_rotation_error_deg_linear", arr(r_lin));
    per_run.set("extrinsic_translation_error_mm_refined", arr(t_ref));
    per_run.set("extrinsic_rotation_error_deg_refined", arr(r_ref));
    per_run.set("extrinsic_translation_error_mm_pose_only", arr(t_pose));
    per_run.set("extrinsic_rotation_error_deg_pose_only", arr(r_pose));
    per_run.set("linear_fx_px", arr(fx_lin));
    per_run.set("laser_board_centre_error_mm", arr(laser_centre));
    per_run.set("boards", arr(boards));
    per_run.set("thermal_pan_translation_error_mm", arr(pan_t));
    per_run.set("thermal_pan_rotation_error_deg", arr(pan_r));
    per_run.set("thermal_hard_found", arr(hard_found));
    per_run.set("thermal_hard_reprojection_px", arr(hard_rep));
    per_run.set("thermal_hard_fx_relative_error", arr(hard_fx_err));
    js.set("per_run", per_run);
    // The real photographs.
    const fs::path real(real_dir);
    if (fs::exists(real / "left01.jpg")) {
      const auto paths = cal::expandPattern((real / "left*.jpg").string());
      const cal::Board b{{9, 6}, 0.025};
      const auto det = cal::detectInFiles(paths, b);
      cal::CalibrateOptions o;
      o.fix_aspect = true;
      const auto r = cal::calibrate(det, b, o);
      js.set("opencv_fx", Json::sig(r.fx(), 8));
      js.set("opencv_fy", Json::sig(r.fy(), 8));
      js.set("opencv_cx", Json::sig(r.cx(), 8));
      js.set("opencv_cy", Json::sig(r.cy(), 8));
      js.set("opencv_reprojection_px", num6(r.mean_error));
      js.set("opencv_views", r.images.size());
      js.set("opencv_corner_refinement", "cornerSubPix 11x11 window, 30 iterations / 0.1 px (OpenCV's sample)");
    } else {
      std::fprintf(stderr, "real chessboard set absent (%s): opencv_* keys skipped\n", real.string().c_str());
      js.set("opencv_skipped", real.string() + " absent");
    }
    // The real thermal views.
    if (fs::is_directory(fs::path(thermal_real_dir) / "images")) {
      std::fprintf(stderr, "real thermal views (%s)\n", thermal_real_dir.c_str());
      const auto rt = realThermal(thermal_real_dir);
      js.set("thermal_real_found", num6(double(rt.found) / rt.images));
      js.set("thermal_real_identified", num6(double(rt.identified) / rt.images));
      js.set("thermal_real_images", rt.images);
      js.set("thermal_real_views_used", rt.used);
      js.set("thermal_real_reprojection_px", num6(rt.result.mean_error));
      js.set("thermal_real_half_spread_pct", num6(rt.half_spread_median_pct));
      js.set("thermal_real_half_spread_pct_max", num6(rt.half_spread_max_pct));
      {
        Json per = Json::object();
        const char* names[4] = {"fx", "fy", "cx", "cy"};
        for (int k = 0; k < 4; ++k)
          per.set(names[k], Json::object().set("median", num6(rt.param_median_pct[k])).set("max", num6(rt.param_max_pct[k])));
        js.set("thermal_real_half_spread_pct_by_parameter", per);
      }
      // The same with the corner refinement before (the saddle point of the lightly smoothed
      // image alone), for comparison.
      {
        cal::TargetDetectOptions saddle;
        saddle.corner_model = false;
        const auto rs = realThermal(thermal_real_dir, saddle);
        Json per = Json::object();
        const char* names[4] = {"fx", "fy", "cx", "cy"};
        for (int k = 0; k < 4; ++k)
          per.set(names[k], Json::object().set("median", num6(rs.param_median_pct[k])).set("max", num6(rs.param_max_pct[k])));
        js.set("thermal_real_saddle_corners",
               Json::object()
                   .set("found", num6(double(rs.found) / rs.images))
                   .set("views_used", rs.used)
                   .set("reprojection_px", num6(rs.result.mean_error))
                   .set("half_spread_pct", num6(rs.half_spread_median_pct))
                   .set("half_spread_pct_max", num6(rs.half_spread_max_pct))
                   .set("half_spread_pct_by_parameter", per)
                   .set("fx", Json::sig(rs.result.fx(), 8))
                   .set("fy", Json::sig(rs.result.fy(), 8))
                   .set("cx", Json::sig(rs.result.cx(), 8))
                   .set("cy", Json::sig(rs.result.cy(), 8)));
      }
      js.set("thermal_real_auto_tangent", Json::object()
                                              .set("decision", rt.auto_tangential)
                                              .set("zeroed", rt.auto_zeroed)
                                              .set("reprojection_px", num6(rt.auto_result.mean_error))
                                              .set("fx", Json::sig(rt.auto_result.fx(), 8))
                                              .set("fy", Json::sig(rt.auto_result.fy(), 8))
                                              .set("cx", Json::sig(rt.auto_result.cx(), 8))
                                              .set("cy", Json::sig(rt.auto_result.cy(), 8)));
      js.set("thermal_real_corner_refinement", "X-corner model fit, window 0.4 x the distance to the next grid line");
      js.set("thermal_real_fx", Json::sig(rt.result.fx(), 8));
      js.set("thermal_real_fy", Json::sig(rt.result.fy(), 8));
      js.set("thermal_real_cx", Json::sig(rt.result.cx(), 8));
      js.set("thermal_real_cy", Json::sig(rt.result.cy(), 8));
      if (!yaml_dir.empty()) cal::writeYaml((fs::path(yaml_dir) / "thermal_real.yml").string(), rt.result);
    } else {
      std::fprintf(stderr, "real thermal views absent (%s): thermal_real_* keys skipped\n", thermal_real_dir.c_str());
      js.set("thermal_real_skipped", thermal_real_dir + " absent");
    }
    js.set("goals", Json::object().set("extrinsic_translation_mm", 5).set("extrinsic_rotation_deg", 0.2).set("reprojection_px", 0.5));
    js.set("goals_thermal_real", Json::object().set("found", 0.9).set("reprojection_px", 0.5).set("half_spread_pct", Json::fixed(1.0, 1)));
    js.set("truth", "etc/rigs/nodding.conf mounts; RGB " + std::to_string(truth.rgb.width) + "x" +
                        std::to_string(truth.rgb.height) + ", thermal " + std::to_string(truth.thermal.width) + "x" +
                        std::to_string(truth.thermal.height));
    rc::io::writeJsonFile(out_path, js);
    if (!yaml_dir.empty()) {
      cal::writeYaml((fs::path(yaml_dir) / "rgb.yml").string(), rgb_first);
      cal::writeYaml((fs::path(yaml_dir) / "thermal.yml").string(), th_first);
      cal::writeTransformYaml((fs::path(yaml_dir) / "laser_rgb.yml").string(), "T_camera_laser", ext_first,
                              "RGB optical frame <- laser head frame (rc-calibrate extrinsics, simulated nodding rig)");
      cal::writeTransformYaml((fs::path(yaml_dir) / "thermal_pan.yml").string(), "T_pan_camera", pan_first,
                              "thermal optical frame in the pan table frame: T_base_camera(q) = Rz(q) T_pan_camera");
    }
    std::puts(js.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-calibration: %s\n", e.what());
    return 1;
  }
}
