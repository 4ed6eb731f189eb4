#include "sim_calibration.hpp"
#include "sim_board.hpp"

#include <pan_capture.hpp>

#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/board_pairs.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/laser_mount.hpp>
#include <rc/calibration/pan.hpp>
#include <rc/calibration/pan_bundle.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <opencv2/imgproc.hpp>

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace rc::experiments {

namespace {

namespace cal = rc::calibration;

// The pan bundle's priors, outlines and points as the calibration in the loop configures them
// (the caller adds what it decides per run: the reading error, the refusal limits).
cal::PanBundleOptions panBundleOptions(const SimCalibrationConfig& cfg) {
  cal::PanBundleOptions po;
  po.prior_tilt_sigma_rad = cfg.pan_prior_tilt_sigma_rad;
  po.prior_shift_sigma_m = cfg.pan_prior_shift_sigma_m;
  po.outlines = cfg.pan_outline;
  po.outline_sigma_m = cfg.pan_outline_sigma_m;
  po.outline_sigma_rad = cfg.pan_outline_sigma_rad;
  po.bundle_points = cfg.pan_bundle_points;
  return po;
}
using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::CameraModel;
using rc::geometry::Isometry3d;
constexpr double kDeg = M_PI / 180.0;
const cal::Board kBoard{{5, 7}, 0.05};
constexpr double kMargin = 0.05;

// The board's stand set to another height (its centre at centre_z_m).
std::shared_ptr<const rc::sim::Scene> raisedScene(const rc::sim::Scene& scene, double centre_z_m) {
  auto prims = scene.primitives();
  auto* box = std::get_if<rc::sim::Box>(&prims[size_t(scene.findPrimitive("board"))].shape);
  box->centre.z() = centre_z_m;
  return std::make_shared<const rc::sim::Scene>(
      rc::sim::Scene::build(scene.name(), scene.materials(), prims, scene.environment(), scene.heatSources()));
}

cv::Mat renderThermal8(rc::sim::Renderer& r, const CameraModel& m, const rc::sim::ThermalSensor& s,
                       const Isometry3d& T_world_cam, std::int64_t stamp) {
  std::vector<float> c(size_t(m.width) * m.height);
  r.renderThermal(T_world_cam, m, s, stamp, c.data());
  return cal::normaliseTo8Bit(cv::Mat(m.height, m.width, CV_32F, c.data()).clone());
}

// One slow sweep of the parked robot's laser table: scanned with the true rig, its points computed
// (head frame) with the pipeline's chain (`chain`: the nominal one with the self-calibrated laser
// mount) from the encoder's readings.
cal::LaserGrid sweep(const rc::sim::SimulatedLaser& laser, const SimRig& truth, const SimRig& nominal,
                     const rc::geometry::KinematicChain& chain, const Isometry3d& T_world_robot, int lines,
                     std::int64_t t0_us) {
  const bool rotating = nominal.kind == "rotating";
  // A rotating table's tilted plane covers the sphere twice per turn: half a turn, centred on the
  // front (the plane holds the forward direction at q = pi / 2).
  const double q0 = rotating ? 0.0 : -1.3, q1 = rotating ? M_PI : 1.3;
  const auto& lm = laser.model();
  const double period_us = lm.line_period_s * 1e6;
  const double rate = (q1 - q0) / (lines * period_us);
  cal::LaserGrid g;
  g.lines = lines;
  g.beams = lm.beams;
  g.points.assign(size_t(lines) * lm.beams, Eigen::Vector3f::Constant(std::nanf("")));
  g.intensities.assign(g.points.size(), 0.0f);  // the scanner's intensities (the UTM-30LX reports them)
  std::vector<float> r(size_t(lm.beams)), in(size_t(lm.beams));
  const Isometry3d T_world_head = T_world_robot * truth.T_robot_head;
  for (int l = 0; l < lines; ++l) {
    const std::int64_t stamp = t0_us + std::int64_t(l * period_us);
    auto q_at = [&](std::int64_t t) { return q0 + rate * double(t - t0_us); };
    laser.scan(stamp, [&](std::int64_t t) { return T_world_head * truth.chain.T_head_laser(q_at(t)); }, r.data(), in.data());
    for (int b = 0; b < lm.beams; ++b)
      if (r[size_t(b)] > 0) {
        const double q_read = quantise(q_at(stamp + lm.beamOffsetUs(b)), nominal.encoder_resolution_rad);
        g.points[size_t(l) * lm.beams + b] = chain.point(r[size_t(b)], lm.beamAngle(b), q_read).cast<float>();
        g.intensities[size_t(l) * lm.beams + b] = in[size_t(b)];
      }
  }
  return g;
}

// One full turn (and a little more) of the parked robot's rotating table, as raw beams: ranges
// scanned with the true rig, the table angle as its encoder reads it.
std::vector<cal::LaserBeam> fullTurn(const rc::sim::SimulatedLaser& laser, const SimRig& truth, const SimRig& nominal,
                                     const Isometry3d& T_world_robot, int lines, std::int64_t t0_us) {
  const auto& lm = laser.model();
  const double period_us = lm.line_period_s * 1e6;
  const int total = lines + lines / 50;  // 2 % overlap: every table angle at least once
  const double rate = 2 * M_PI / (lines * period_us);
  const Isometry3d T_world_head = T_world_robot * truth.T_robot_head;
  std::vector<cal::LaserBeam> out;
  out.reserve(size_t(total) * size_t(lm.beams));
  std::vector<float> r(size_t(lm.beams));
  for (int l = 0; l < total; ++l) {
    const std::int64_t stamp = t0_us + std::int64_t(l * period_us);
    auto q_at = [&](std::int64_t t) { return rate * double(t - t0_us); };
    laser.scan(stamp, [&](std::int64_t t) { return T_world_head * truth.chain.T_head_laser(q_at(t)); }, r.data(), nullptr);
    for (int b = 0; b < lm.beams; ++b) {
      cal::LaserBeam beam;
      beam.range_m = r[size_t(b)];
      beam.beam_rad = float(lm.beamAngle(b));
      beam.joint_rad = quantise(q_at(stamp + lm.beamOffsetUs(b)), nominal.encoder_resolution_rad);
      out.push_back(beam);
    }
  }
  return out;
}

std::pair<double, double> chainPixelError(const SimRig& est, const SimRig& truth, double q, Vector2d* mean_vector = nullptr);

// The bundle's prediction of its own registration error at pan q: mounts drawn from its
// covariance, each against the estimate (SimCalibration::pan_axis_predicted_px_at_70deg).
double predictedChainPixelError(const SimRig& est, const cal::PanJointResult& fit, const Isometry3d& T_robot_head, double q) {
  Eigen::LLT<Eigen::Matrix<double, 10, 10>> llt(fit.covariance);
  if (llt.info() != Eigen::Success) return NAN;
  const Eigen::Matrix<double, 10, 10> L = llt.matrixL();
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> n01(0, 1);
  double s = 0;
  const int draws = 64;
  for (int k = 0; k < draws; ++k) {
    Eigen::Matrix<double, 10, 1> z;
    for (int i = 0; i < 10; ++i) z[i] = n01(rng);
    Isometry3d T_head_base, T_pan_camera;
    cal::perturbPanMount(fit, L * z, T_head_base, T_pan_camera);
    SimRig d = est;
    d.T_robot_pan = T_robot_head * T_head_base;
    d.T_pan_thermal = T_pan_camera;
    s += chainPixelError(d, est, q).first;
  }
  return s / draws;
}

struct Intrinsics {
  cal::Result result;
  int rendered = 0, found = 0;
};

// Board views from random hand-held poses in front of the board (the calibration experiment's).
Intrinsics intrinsics(bool thermal, const CameraModel& true_lens, const BoardTruth& bt, rc::sim::Renderer& renderer,
                      const rc::sim::ThermalSensor& sensor, int views, std::uint64_t seed, bool corner_model = false) {
  std::mt19937_64 rng(seed);
  Intrinsics out;
  std::vector<std::vector<cv::Point2f>> sets;
  int attempts = 0;
  while (int(sets.size()) < views && attempts < 50 * views && out.rendered < 3 * views) {
    ++attempts;
    const auto view = handHeldView(bt, thermal, rng);
    if (!view) continue;
    const Isometry3d& T = *view;
    if (!boardInView(true_lens, T, bt, 6)) continue;
    const cv::Mat img = thermal ? renderThermal8(renderer, true_lens, sensor, T, std::int64_t(sets.size() + 1) * 125000)
                                : renderGrey(renderer, true_lens, T, rng);
    ++out.rendered;
    cal::DetectOptions dopt;
    dopt.refine_epsilon = 0.001;
    dopt.refine_iterations = 100;
    dopt.corner_model = corner_model;
    const auto v = cal::detectCornersAdaptive(img, kBoard, dopt);
    if (!v.found) continue;
    ++out.found;
    sets.push_back(v.corners);
  }
  cal::CalibrateOptions copt;
  copt.fix_aspect = true;
  out.result = cal::calibrate(sets, kBoard, cv::Size(true_lens.width, true_lens.height), copt);
  return out;
}

}  // namespace

void SimCalibrationConfig::validate() const {
  if (scene_file.empty()) throw std::invalid_argument("SimCalibrationConfig.scene_file is required");
  if (thermal_views < 4) throw std::invalid_argument("SimCalibrationConfig.thermal_views must be >= 4");
  if (rgb && rgb_views < 4) throw std::invalid_argument("SimCalibrationConfig.rgb_views must be >= 4");
  if (rgb && extrinsic_poses < 3) throw std::invalid_argument("SimCalibrationConfig.extrinsic_poses must be >= 3");
  if (sweep_lines < 50 || pan_sweep_lines < 50) throw std::invalid_argument("SimCalibrationConfig: sweep lines >= 50");
  if (leans_deg.empty()) throw std::invalid_argument("SimCalibrationConfig.leans_deg needs a lean");
  if (pan_leans_deg.empty()) throw std::invalid_argument("SimCalibrationConfig.pan_leans_deg needs a lean");
  if (pan_directions_deg.empty()) throw std::invalid_argument("SimCalibrationConfig.pan_directions_deg needs a direction");
  if (!(pan_outline_sigma_m > 0) || !(pan_outline_sigma_rad > 0))
    throw std::invalid_argument("SimCalibrationConfig.pan_outline_sigma_* must be > 0");
  if (pan_bundle_points < 0) throw std::invalid_argument("SimCalibrationConfig.pan_bundle_points must be >= 0");
  if (pan_leans_per_direction < 1) throw std::invalid_argument("SimCalibrationConfig.pan_leans_per_direction must be >= 1");
  if (!(pan_prior_tilt_sigma_rad >= 0) || !(pan_prior_shift_sigma_m >= 0))
    throw std::invalid_argument("SimCalibrationConfig.pan_prior_*_sigma must be >= 0");
  if (!(pan_max_sigma_m > 0) || !(pan_max_sigma_rad > 0))
    throw std::invalid_argument("SimCalibrationConfig.pan_max_sigma_* must be > 0");
  if (laser_mount && mount_sweeps < 1) throw std::invalid_argument("SimCalibrationConfig.mount_sweeps must be >= 1");
  if (laser_mount && mount_lines < 360) throw std::invalid_argument("SimCalibrationConfig.mount_lines must be >= 360");
}

rc::calibration::MountSelfCalibrationResult selfCalibrateSimulatedLaserMount(
    const SimRig& nominal, const RigTruth& truth_all, std::uint64_t seed, const SimCalibrationConfig& cfg,
    std::shared_ptr<const rc::sim::Scene> scene, const rc::calibration::MountSelfCalibrationOptions& options) {
  if (nominal.kind != "rotating") throw std::invalid_argument("selfCalibrateSimulatedLaserMount: the rig does not rotate");
  if (!scene) scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(cfg.scene_file));
  rc::sim::LaserModel mlm;
  mlm.seed = seed * 1000 + 77 + 500;
  rc::sim::SimulatedLaser laser(scene, mlm);
  std::vector<std::vector<cal::LaserBeam>> turns;
  for (int k = 0; k < cfg.mount_sweeps; ++k) {
    const double yaw = 2 * M_PI * k / cfg.mount_sweeps + 0.3;
    Isometry3d T_world_robot = Isometry3d::Identity();
    T_world_robot.linear() = rc::geometry::Rz(yaw);
    T_world_robot.translation() = Vector3d(-1.5 - 0.5 * k, 0.8 * (k - 1), 0);
    turns.push_back(fullTurn(laser, truth_all.rig, nominal, T_world_robot, cfg.mount_lines,
                             std::int64_t(seed) * 1000000000 + std::int64_t(k) * 100000000));
  }
  return cal::selfCalibrateLaserMount(turns, nominal.chain, options);
}

namespace {
// Diagnostics only (RC_PAN_DIAG; they read the truth to score, never to fit): per placement the
// truth behind step 4's data.
struct DiagPlacement {
  double a_deg = 0, lean_deg = 0;
  Isometry3d T_head_world = Isometry3d::Identity();  // the true head at this placement
  BoardTruth bt;
  std::vector<double> q_true;           // per kept view
  std::vector<Isometry3d> T_world_cam;  // per kept view (true)
  // The sweep around the board (the dump's re-detection): its grid cells line0.., beam0.. of the
  // full grid, every cell within 0.4 m of the outline's centre and 12 more on each side.
  cal::LaserGrid crop;
  int line0 = 0, beam0 = 0;
};



void cropAround(const cal::LaserGrid& g, const Vector3d& centre, DiagPlacement& dp) {
  int l0 = g.lines, l1 = -1, b0 = g.beams, b1 = -1;
  for (int l = 0; l < g.lines; ++l)
    for (int b = 0; b < g.beams; ++b) {
      const Eigen::Vector3f& p = g.at(l, b);
      if (p.allFinite() && (p.cast<double>() - centre).norm() < 0.4)
        l0 = std::min(l0, l), l1 = std::max(l1, l), b0 = std::min(b0, b), b1 = std::max(b1, b);
    }
  if (l1 < 0) return;
  l0 = std::max(0, l0 - 12), l1 = std::min(g.lines - 1, l1 + 12), b0 = std::max(0, b0 - 12), b1 = std::min(g.beams - 1, b1 + 12);
  dp.line0 = l0, dp.beam0 = b0;
  dp.crop.lines = l1 - l0 + 1, dp.crop.beams = b1 - b0 + 1;
  dp.crop.points.clear();
  dp.crop.intensities.clear();
  for (int l = l0; l <= l1; ++l)
    for (int b = b0; b <= b1; ++b) {
      dp.crop.points.push_back(g.at(l, b));
      dp.crop.intensities.push_back(g.intensities.empty() ? 0.0f : g.intensities[size_t(l) * g.beams + b]);
    }
}

// The diagnostics' data as text (RC_PAN_DIAG_DUMP=FILE writes it; rc-pan-diag FILE re-runs the
// variants on it without the capture's rendering).
struct DiagWriter {
  std::ostream& f;
  void iso(const Isometry3d& T) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) f << T.matrix()(r, c) << ' ';
    f << '\n';
  }
  void cam(const CameraModel& m) {
    f << m.width << ' ' << m.height << ' ' << m.fx << ' ' << m.fy << ' ' << m.cx << ' ' << m.cy << ' ' << m.k1 << ' ' << m.k2
      << ' ' << m.p1 << ' ' << m.p2 << ' ' << m.k3 << '\n';
  }
  void rig(const SimRig& r) {
    f << r.kind << ' ' << r.encoder_resolution_rad << ' ' << r.pan_resolution_rad << '\n';
    f << r.chain.kind << ' ' << r.chain.axis.transpose() << '\n';
    iso(r.chain.T_head_joint), iso(r.chain.T_joint_laser), iso(r.T_robot_head), iso(r.T_robot_pan), iso(r.T_pan_thermal);
    cam(r.thermal_model);
  }
  void pts(const std::vector<Vector3d>& v) {
    f << v.size() << '\n';
    for (const auto& p : v) f << p.transpose() << '\n';
  }
};
struct DiagReader {
  std::istream& f;
  Isometry3d iso() {
    Isometry3d T = Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) f >> T.matrix()(r, c);
    return T;
  }
  CameraModel cam() {
    CameraModel m;
    f >> m.width >> m.height >> m.fx >> m.fy >> m.cx >> m.cy >> m.k1 >> m.k2 >> m.p1 >> m.p2 >> m.k3;
    return m;
  }
  SimRig rig() {
    SimRig r;
    f >> r.kind >> r.encoder_resolution_rad >> r.pan_resolution_rad;
    f >> r.chain.kind >> r.chain.axis.x() >> r.chain.axis.y() >> r.chain.axis.z();
    r.chain.T_head_joint = iso(), r.chain.T_joint_laser = iso(), r.T_robot_head = iso(), r.T_robot_pan = iso(), r.T_pan_thermal = iso();
    r.thermal_model = cam();
    return r;
  }
  std::vector<Vector3d> pts() {
    size_t n = 0;
    f >> n;
    std::vector<Vector3d> v(n);
    for (auto& p : v) f >> p.x() >> p.y() >> p.z();
    return v;
  }
};

void writeDiagDump(const std::string& path, const SimRig& est0, const SimRig& truth, const SimRig& nominal,
                   const std::vector<cal::PanBundlePlacement>& bundle, const std::vector<DiagPlacement>& dps) {
  std::ofstream os(path, std::ios::trunc);
  os.precision(17);
  DiagWriter w{os};
  os << "rc-pan-diag 2\n";
  w.rig(est0), w.rig(truth), w.rig(nominal);
  os << bundle.size() << '\n';
  for (size_t p = 0; p < bundle.size(); ++p) {
    const auto& b = bundle[p].laser;
    w.iso(b.pose.T_sensor_board);
    os << b.pose.width << ' ' << b.pose.height << ' ' << b.normal.transpose() << ' ' << b.d << ' ' << b.plane_rms_m << ' '
       << b.edge_rms_m << '\n';
    w.pts(b.inliers), w.pts(b.edge_points);
    const auto& dp = dps[p];
    os << dp.a_deg << ' ' << dp.lean_deg << '\n';
    w.iso(dp.T_head_world), w.iso(dp.bt.T_world_face);
    os << dp.bt.centre.transpose() << ' ' << dp.bt.normal.transpose() << '\n';
    w.pts(dp.bt.outline);
    os << bundle[p].views.size() << '\n';
    for (size_t k = 0; k < bundle[p].views.size(); ++k) {
      const auto& v = bundle[p].views[k];
      os << v.pan_rad << ' ' << dp.q_true[k] << ' ' << v.board.pnp_rms_px << ' ' << v.board.pose.width << ' ' << v.board.pose.height << '\n';
      w.iso(dp.T_world_cam[k]), w.iso(v.board.pose.T_sensor_board), w.iso(v.board.T_camera_object);
      os << v.board.corners.size() << '\n';
      for (const auto& c : v.board.corners) os << c.x << ' ' << c.y << '\n';
    }
    // Version 2: the sweep around the board, its measured cells only.
    os << dp.line0 << ' ' << dp.beam0 << ' ' << dp.crop.lines << ' ' << dp.crop.beams << '\n';
    size_t finite = 0;
    for (const auto& q : dp.crop.points) finite += q.allFinite();
    os << finite << '\n';
    os.precision(9);
    for (size_t i = 0; i < dp.crop.points.size(); ++i)
      if (dp.crop.points[i].allFinite()) os << i << ' ' << dp.crop.points[i].transpose() << ' ' << dp.crop.intensities[i] << '\n';
    os.precision(17);
  }
}

// The pan bundle re-run with parts of its data replaced by the truth, each scored at 70 deg
// (stderr). Needs the laser's chain exact for the outline truths to be in the laser's frame.
void panDiagnostics(const SimRig& est0, const SimRig& truth, const cal::Board& board, double margin, const SimRig& nominal,
                    const std::vector<cal::PanBundlePlacement>& bundle, const std::vector<DiagPlacement>& dps,
                    const cal::PanBundleOptions& po) {
  // Per placement: the outline's error against the true board centre and width axis, in the
  // outline's axes (mm), and its direction (mrad), the true range.
  auto trueCorners = [&](const DiagPlacement& dp, size_t k) {
    std::vector<Vector2d> px;
    const Isometry3d T_cam_world = dp.T_world_cam[k].inverse();
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vector3d p = dp.bt.T_world_face * Vector3d((i - 2) * 0.05, (j - 3) * 0.05, 0);
        const auto x = truth.thermal_model.project(T_cam_world * p);
        px.push_back(x ? *x : Vector2d(1e9, 1e9));
      }
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 7; ++i) {
        const Vector3d p = dp.bt.T_world_face * Vector3d((i - 3) * 0.05, (j - 2) * 0.05, 0);
        const auto x = truth.thermal_model.project(T_cam_world * p);
        px.push_back(x ? *x : Vector2d(1e9, 1e9));
      }
    return px;
  };
  Eigen::Vector2d sum_c = Eigen::Vector2d::Zero();
  std::fprintf(stderr, "pandiag placement a lean range_m | outline err: along axis, across (mm), dir (mrad) | head frame: tangential, "
                       "up, radial (mm) | scan frame: along beams, along lines (mm) | corner bias u v (px) | pan err mrad per view\n");
  for (size_t p = 0; p < bundle.size(); ++p) {
    const auto& dp = dps[p];
    const auto& o = bundle[p].laser.pose.T_sensor_board;
    const Vector3d c_true = dp.T_head_world * dp.bt.centre;
    const Vector3d ax = o.linear().col(0), nz = o.linear().col(2), ey = nz.cross(ax);
    const Vector3d dc = o.translation() - c_true;
    const Vector3d ax_true = dp.T_head_world.linear() * dp.bt.T_world_face.linear().col(0);
    double ang = std::atan2(ax_true.dot(ey), ax_true.dot(ax));
    if (ang > M_PI / 2) ang -= M_PI;
    if (ang < -M_PI / 2) ang += M_PI;
    Vector2d cb = Vector2d::Zero();
    int nc = 0;
    for (size_t k = 0; k < bundle[p].views.size(); ++k) {
      const auto tc = trueCorners(dp, k);
      for (const auto& c : bundle[p].views[k].board.corners) {
        double best = 1e18;
        Vector2d bv = Vector2d::Zero();
        for (const auto& t : tc)
          if ((Vector2d(c.x, c.y) - t).squaredNorm() < best) best = (Vector2d(c.x, c.y) - t).squaredNorm(), bv = Vector2d(c.x, c.y) - t;
        cb += bv, ++nc;
      }
    }
    cb /= std::max(1, nc);
    sum_c += Vector2d(dc.dot(ax), dc.dot(ey));
    // The error in the head frame (z up): tangential (counter-clockwise about z), up, radial.
    const Vector3d rad = Vector3d(c_true.x(), c_true.y(), 0).normalized();
    const Vector3d tan = Vector3d::UnitZ().cross(rad);
    // And along the scan's own directions at the centre (the beam and table angles whose beam
    // passes nearest it, the chain's tangents projected into the board's plane).
    double bq = 0, bth = 0, best = 1e18;
    // (The table angles of the sweep: half a turn from 0 on a rotating table, +-1.3 rad nodding.)
    const bool rotating = est0.kind == "rotating";
    for (double q = rotating ? 0.0 : -1.3; q < (rotating ? M_PI : 1.3); q += 0.5 * kDeg)
      for (double th = -135 * kDeg; th <= 135 * kDeg; th += 0.5 * kDeg) {
        const Vector3d x = est0.chain.point(c_true.norm(), th, q);
        if ((x - c_true).squaredNorm() < best) best = (x - c_true).squaredNorm(), bq = q, bth = th;
      }
    auto inPlane = [&](const Vector3d& t) {
      const Vector3d v = t - nz * nz.dot(t);
      return Vector3d(v.normalized());
    };
    const double rr = c_true.norm(), hh = 1e-4;
    const Vector3d t_beam = inPlane(est0.chain.point(rr, bth + hh, bq) - est0.chain.point(rr, bth - hh, bq));
    const Vector3d t_line = inPlane(est0.chain.point(rr, bth, bq + hh) - est0.chain.point(rr, bth, bq - hh));
    const Vector3d dcp = dc - nz * nz.dot(dc);
    // (t_beam, t_line) need not be orthogonal: the in-plane error in that basis.
    Eigen::Matrix<double, 3, 2> Bm;
    Bm.col(0) = t_beam, Bm.col(1) = t_line;
    const Eigen::Vector2d sc = (Bm.transpose() * Bm).ldlt().solve(Bm.transpose() * dcp);
    std::fprintf(stderr, "pandiag %2zu %+4.0f %+4.0f %.2f | %+6.2f %+6.2f %+6.2f | %+6.2f %+6.2f %+6.2f | %+6.2f %+6.2f (%.0f deg apart) | %+6.3f %+6.3f |",
                 p, dp.a_deg, dp.lean_deg, c_true.norm(), dc.dot(ax) * 1e3, dc.dot(ey) * 1e3, -ang * 1e3, dc.dot(tan) * 1e3,
                 dc.z() * 1e3, dc.dot(rad) * 1e3, sc.x() * 1e3, sc.y() * 1e3, std::acos(std::abs(t_beam.dot(t_line))) / kDeg,
                 cb.x(), cb.y());
    for (size_t k = 0; k < bundle[p].views.size(); ++k)
      std::fprintf(stderr, " %+5.2f", (bundle[p].views[k].pan_rad - dp.q_true[k]) * 1e3);
    // The estimated chain's own error there (the same reading through the estimated and the true
    // chain, head frame): tangential, up, radial (mm).
    const Vector3d dchain = est0.chain.point(rr, bth, bq) - truth.chain.point(rr, bth, bq);
    std::fprintf(stderr, " | chain %+6.2f %+6.2f %+6.2f", dchain.dot(tan) * 1e3, dchain.z() * 1e3, dchain.dot(rad) * 1e3);
    std::fprintf(stderr, "\n");
  }
  std::fprintf(stderr, "pandiag mean outline err %+.2f %+.2f mm\n", sum_c.x() / bundle.size() * 1e3, sum_c.y() / bundle.size() * 1e3);
  enum { kPan = 1, kOutline = 2, kCorners = 4, kNoOutline = 8, kNuisance = 16, kLoose = 32 };
  std::vector<int> variants{0, kNuisance, kOutline, kOutline | kNuisance, kPan, kLoose, kLoose | kNuisance,
                            kCorners | kPan | kOutline};
  if (const char* e = std::getenv("RC_PAN_DIAG_VARIANTS")) {  // e.g. "0,16,2": the flags above
    variants.clear();
    std::stringstream ss(e);
    for (std::string t; std::getline(ss, t, ',');) variants.push_back(std::stoi(t));
  }
  for (int v : variants) {
    auto b = bundle;
    for (size_t p = 0; p < b.size(); ++p) {
      const auto& dp = dps[p];
      if (v & kOutline) {
        auto& T = b[p].laser.pose.T_sensor_board;
        Vector3d x = dp.T_head_world.linear() * dp.bt.T_world_face.linear().col(0);
        if (x.dot(T.linear().col(0)) < 0) x = -x;
        const Vector3d z = -(dp.T_head_world.linear() * dp.bt.normal);
        T.linear().col(0) = x;
        T.linear().col(1) = z.cross(x);
        T.linear().col(2) = z;
        T.translation() = dp.T_head_world * dp.bt.centre;
      }
      for (size_t k = 0; k < b[p].views.size(); ++k) {
        if (v & kPan) b[p].views[k].pan_rad = dp.q_true[k];
        if (v & kCorners) {
          const auto tc = trueCorners(dp, k);
          for (auto& c : b[p].views[k].board.corners) {
            double best = 1e18;
            Vector2d bt;
            for (const auto& t : tc)
              if ((Vector2d(c.x, c.y) - t).squaredNorm() < best) best = (Vector2d(c.x, c.y) - t).squaredNorm(), bt = t;
            c = cv::Point2f(float(bt.x()), float(bt.y()));
          }
        }
      }
    }
    auto o = po;
    if (v & kNoOutline) o.outlines = false;
    if (v & kLoose) o.outline_sigma_m *= 2.5;
    o.pan_reading_sigma_rad = (v & kNuisance) ? nominal.pan_resolution_rad / std::sqrt(12.0) : 0.0;
    const auto r = cal::calibratePanBundle(est0.thermal_model, board, margin, nominal.T_robot_head, nominal.T_robot_pan,
                                           nominal.T_pan_thermal, b, o);
    SimRig est = est0;
    est.T_pan_thermal = r.T_pan_camera;
    est.T_robot_pan = r.T_robot_pan;
    Vector2d mv = Vector2d::Zero();
    const auto e = chainPixelError(est, truth, 70 * kDeg, &mv);
    {
      // The camera's pose against the laser head at 70 deg: position (mm) and rotation (mrad, as a
      // rotation vector in the head frame; z = about the vertical).
      auto headCam = [&](const SimRig& r) {
        return Isometry3d(r.T_robot_head.inverse() * r.T_robot_pan * cal::panCameraPose(r.T_pan_thermal, 70 * kDeg));
      };
      const Isometry3d Te = headCam(est), Tt = headCam(truth);
      const Vector3d dt = (Te.translation() - Tt.translation()) * 1e3;
      const Eigen::AngleAxisd aa(Eigen::Matrix3d(Te.linear() * Tt.linear().transpose()));
      const Vector3d dr = aa.axis() * aa.angle() * 1e3;
      std::fprintf(stderr, "pandiag camera at 70 deg, head frame: %+.2f %+.2f %+.2f mm (%.2f), rotation %+.3f %+.3f %+.3f mrad (%.3f)\n",
                   dt.x(), dt.y(), dt.z(), dt.norm(), dr.x(), dr.y(), dr.z(), dr.norm());
    }
    std::fprintf(stderr, "pandiag variant%s%s%s%s%s%s: %s px70 %.3f (u %+.3f v %+.3f) corner rms %.3f outline %.2f mm chi2 %.3f predicted %.3f sigma %.2f mm %.2f mrad\n",
                 (v & kPan) ? " true-pan" : "", (v & kOutline) ? " true-outline" : "", (v & kCorners) ? " true-corners" : "",
                 (v & kNoOutline) ? " no-outline" : "", (v & kNuisance) ? " pan-nuisance" : "", (v & kLoose) ? " outline-sigma-x2.5" : "", r.axis_status.c_str(), e.first, mv.x(), mv.y(), r.axis.rms_px,
                 r.axis.rms_outline_m * 1e3, r.axis.reduced_chi2, predictedChainPixelError(est, r.axis, nominal.T_robot_head, 70 * kDeg),
                 r.axis.camera_sigma_m * 1e3, r.axis.camera_sigma_rad * 1e3);
  }
}
}  // namespace

SimCalibration calibrateSimulatedRig(const SimRig& nominal, const RigTruth& truth_all, std::uint64_t seed,
                                     const SimCalibrationConfig& cfg) {
  cfg.validate();
  const SimRig& truth = truth_all.rig;
  auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(cfg.scene_file));
  const BoardTruth bt = boardTruth(*scene);
  rc::sim::Renderer renderer(scene);
  const rc::sim::ThermalSensor sensor = realThermalSensor(seed * 31 + 7);
  SimCalibration out;
  out.rig = nominal;

  // 1. Thermal intrinsics.
  const auto th = intrinsics(true, truth.thermal_model, bt, renderer, sensor, cfg.thermal_views, seed * 1000 + 501,
                             cfg.thermal_corner_model);
  out.rig.thermal_model = cal::cameraModel(th.result);
  out.thermal_reprojection_px = th.result.mean_error;
  out.thermal_views_found = th.found;
  out.thermal_views_rendered = th.rendered;
  if (cfg.diag_true_thermal_lens) out.rig.thermal_model = truth.thermal_model;

  rc::sim::LaserModel lm;
  lm.seed = seed * 1000 + 77;

  // 0. The laser's mount on its rotating table, from the laser's own full turns (the robot parked
  // in the yard at mount_sweeps headings): everything after computes the laser's points with it.
  if (cfg.laser_mount && nominal.kind == "rotating") {
    const auto mount = selfCalibrateSimulatedLaserMount(nominal, truth_all, seed, cfg, scene, {});
    out.rig.chain = mount.chain;
    out.laser_mount_correction = mount.correction;
    out.laser_mount_sigma = mount.sigma;
    out.laser_mount_rms_before_m = mount.rms_before_m;
    out.laser_mount_rms_after_m = mount.rms_after_m;
    out.laser_mount_matches = mount.matches;
  }

  // 2, 3. RGB intrinsics, laser-RGB extrinsics.
  if (cfg.rgb) {
    const auto rgb = intrinsics(false, truth.rgb_model, bt, renderer, sensor, cfg.rgb_views, seed * 1000 + 1);
    const CameraModel rgb_cal = cal::cameraModel(rgb.result);
    out.rig.rgb_model = rgb_cal;
    out.rgb_reprojection_px = rgb.result.mean_error;
    out.rgb_views_found = rgb.found;
    const std::vector<BoardStand> stands = boardStands(*scene, cfg.leans_deg, lm);
    std::mt19937_64 rng(seed * 7919 + 1);
    const BoardPairs pairs = captureBoardPairs(
        stands, cfg.extrinsic_poses, truth.rgb_model, truth.T_robot_rgb, rgb_cal, kBoard, kMargin, rng,
        [&](const BoardStand& st, const Isometry3d& T_world_robot, int, int tries) {
          return sweep(*st.laser, truth, nominal, out.rig.chain, T_world_robot, cfg.sweep_lines,
                       std::int64_t(seed) * 10000000000 + std::int64_t(tries) * 100000000);
        });
    const std::vector<cal::LaserBoard>& lboards = pairs.laser;
    const std::vector<cal::ImageBoard>& ibs = pairs.image;
    const auto p = cal::pairBoards(rgb_cal, lboards, ibs);
    cal::RefineOptions ro;
    ro.pixel_sigma = 3.0;
    ro.plane_sigma_m = 0.010;
    const auto ref = cal::refineExtrinsics(rgb_cal, p.linear.T_camera_laser, p.match.laser_points, p.pixels, p.planes, ro);
    const auto joint = cal::refineExtrinsicsJoint(rgb_cal, ref.T_camera_laser, cal::jointBoards(kBoard, ibs, p.planes));
    out.extrinsic_boards = int(lboards.size());
    out.extrinsic_rms_px = joint.rms_px;
    out.extrinsic_rms_plane_m = joint.rms_plane_m;
    // T_camera_laser is the RGB optical frame <- the laser head frame; the head sits where the rig
    // file says.
    out.rig.T_robot_rgb = nominal.T_robot_head * joint.T_camera_laser.inverse();
  }

  // 4. The thermal camera on its pan table.
  {
    const bool debug = std::getenv("RC_PAN_DEBUG") != nullptr;  // one line per placement on stderr
    std::mt19937_64 rng(seed * 104729 + 3);
    std::uniform_real_distribution<double> u(0, 1);
    rc::sim::LaserModel plm = lm;
    plm.seed = lm.seed + 1000;
    // The stand at the leans of the extrinsics (board normals that differ in elevation, so that the
    // joint refinement below sees planes in several directions) and at the heights the operator
    // may set it to (a camera pitched down sees a low board).
    std::vector<std::vector<BoardStand>> stands_by_lean;
    for (double lean : cfg.pan_leans_deg) {
      const auto leaned = leanedScene(*scene, lean * kDeg);
      std::vector<BoardStand> heights;
      for (double z : {1.0, 0.8, 0.6, 0.45}) {
        BoardStand st;
        st.scene = raisedScene(*leaned, z);
        st.renderer = std::make_unique<rc::sim::Renderer>(st.scene);
        st.laser = std::make_unique<rc::sim::SimulatedLaser>(st.scene, plm);
        st.bt = boardTruth(*st.scene);
        heights.push_back(std::move(st));
      }
      stands_by_lean.push_back(std::move(heights));
    }
    std::vector<cal::PanBundlePlacement> bundle;  // per placement: its laser board and views
    std::vector<DiagPlacement> diag_placements;
    int placement = 0;
    int attempt = 0;
    std::optional<rc::pan_capture::Writer> capture;  // cfg.pan_capture_dir
    if (!cfg.pan_capture_dir.empty()) {
      capture.emplace(cfg.pan_capture_dir, kBoard, kMargin, cal::RectBoard{0.30, 0.40});
      capture->setIntrinsics(th.result);
    }
    std::vector<std::pair<double, int>> plan;  // (the board's direction in the pan base frame, lean)
    for (double a : cfg.pan_directions_deg)
      for (int j = 0; j < cfg.pan_leans_per_direction; ++j) plan.emplace_back(a, attempt++);
    for (const auto& [a, lean_index] : plan) {
      const std::vector<BoardStand>& heights = stands_by_lean[size_t(lean_index) % stands_by_lean.size()];
      const double az_world = (u(rng) - 0.5) * 50 * kDeg;
      const double d0 = 1.0 + 0.3 * u(rng);
      // The operator sets the stand's height and moves the robot back until the whole board is in
      // the thermal image at the middle pan angle and the detector finds it there (its overlay on
      // the live image: where the aluminium mirrors a warm wall instead of the sky, part of the
      // board loses its contrast, seed 6 lost four of six placements so).
      std::vector<cal::PanView> here;
      std::vector<cal::ImageBoard> here_boards;
      DiagPlacement dp;
      Isometry3d T_world_robot = Isometry3d::Identity();
      const BoardStand* stand = nullptr;
      for (const BoardStand& st : heights) {
        const Vector3d ground(st.bt.centre.x(), st.bt.centre.y(), 0);
        for (double dist = d0; dist < d0 + 1.6 && !stand; dist += 0.2) {
          T_world_robot = robotPose(ground, az_world, dist, -a * kDeg);
          const Isometry3d T_world_cam = T_world_robot * truth.T_robot_pan * cal::panCameraPose(truth.T_pan_thermal, a * kDeg);
          if (!boardInView(truth.thermal_model, T_world_cam, st.bt, 12)) continue;
          if (cfg.pan_check_detection) {
            const cv::Mat live = renderThermal8(*st.renderer, truth.thermal_model, sensor, T_world_cam,
                                                std::int64_t(placement * 10) * 125000 + 20'000'000);
            if (!cal::detectBoardInImage(live, kBoard, kMargin, out.rig.thermal_model)) continue;
          }
          stand = &st;
        }
        if (stand) break;
      }
      if (debug && !stand) std::cerr << "pan placement a=" << a << ": no stand height and distance found the board\n";
      if (!stand) continue;
      std::vector<std::tuple<cv::Mat, double, std::int64_t>> frames;  // for the capture: every frame rendered
      for (int k = -2; k <= 2; ++k) {
        const double q = a * kDeg + k * 5 * kDeg + (u(rng) - 0.5) * 2 * kDeg;
        const double q_read = quantise(q, nominal.pan_resolution_rad);
        const Isometry3d T_world_cam = T_world_robot * truth.T_robot_pan * cal::panCameraPose(truth.T_pan_thermal, q);
        if (!boardInView(truth.thermal_model, T_world_cam, stand->bt, 4)) continue;
        const std::int64_t stamp = std::int64_t(placement * 10 + k + 3) * 125000 + 40'000'000;
        const cv::Mat img = renderThermal8(*stand->renderer, truth.thermal_model, sensor, T_world_cam, stamp);
        if (capture) frames.emplace_back(img, q_read, stamp);
        cal::DetectOptions pan_dopt;
        pan_dopt.corner_model = cfg.thermal_corner_model;
        const auto ib = cal::detectBoardInImage(img, kBoard, kMargin, out.rig.thermal_model, pan_dopt);
        if (!ib) continue;
        cal::PanView v;
        v.pan_rad = q_read;
        v.placement = placement;
        v.corners = ib->corners;
        here.push_back(v);
        here_boards.push_back(*ib);
        dp.q_true.push_back(q);
        dp.T_world_cam.push_back(T_world_cam);
      }
      if (debug) std::cerr << "pan placement a=" << a << " lean " << cfg.pan_leans_deg[size_t(lean_index) % stands_by_lean.size()]
                           << " z=" << stand->bt.centre.z() << " views " << here.size() << "\n";
      if (here.size() < 2) continue;
      const std::int64_t sweep_t0 = std::int64_t(seed) * 100000000 + placement * 10000000;
      const auto grid = sweep(*stand->laser, truth, nominal, out.rig.chain, T_world_robot, cfg.pan_sweep_lines, sweep_t0);
      if (capture) {
        const int id = capture->addPlacement(
            grid, sweep_t0, sweep_t0 + std::int64_t(cfg.pan_sweep_lines * stand->laser->model().line_period_s * 1e6));
        for (const auto& [img, q_read, stamp] : frames) capture->addView(id, img, q_read, stamp);
      }
      cal::LaserBoard b;
      try {
        cal::BoardDetectOptions bo;
        if (cfg.pan_edge_from_intensity >= 0) bo.edge_from_intensity = cfg.pan_edge_from_intensity != 0;
        b = cal::detectBoardInSweep(grid, cal::RectBoard{0.30, 0.40}, bo);
      } catch (const cal::CalibrationError& e) {
        if (debug) std::cerr << "pan placement a=" << a << ": laser board not found: " << e.what() << "\n";
        continue;
      }
      if (debug)
        std::cerr << "pan placement a=" << a << ": outline edge points " << b.edge_points.size() << ", partly covered "
                  << b.edge_points_partial << " (mean " << b.edge_mean_deficit_steps << " steps), edge rms " << b.edge_rms_m * 1e3
                  << " mm\n";
      if (std::getenv("RC_PAN_DIAG_DUMP")) cropAround(grid, b.pose.T_sensor_board.translation(), dp);
      cal::PanBundlePlacement pb;
      pb.laser = b;
      for (size_t k = 0; k < here.size(); ++k) pb.views.push_back(cal::PanBundleView{here[k].pan_rad, here_boards[k]});
      bundle.push_back(std::move(pb));
      dp.a_deg = a;
      dp.lean_deg = cfg.pan_leans_deg[size_t(lean_index) % stands_by_lean.size()];
      dp.T_head_world = (T_world_robot * truth.T_robot_head).inverse();
      dp.bt = stand->bt;
      diag_placements.push_back(std::move(dp));
      ++placement;
    }
    if (capture) capture->finish();
    // The three fits (rc::calibration::calibratePanBundle, what rc-calibrate pan-bundle runs):
    // calibratePan with the laser's boards as fixed poses (rc-calibrate pan's way) lets their
    // in-plane errors (7-20 mm on seeds 101-102 in the drawn pan base frame: the laser's conical
    // edges and the chain's and base's assembly error) pull the camera by up to 3 deg (a 2.7 px fit).
    // The laser's planes are good (range noise averages out), its rectangle's pose in the drawn
    // frame is not (in the pan axis bundle, where the base is fitted, the rectangle's centre and
    // direction agree to about 1 mm and 3 mrad and are used: pan_outline): so the laser-RGB method
    // (refineExtrinsicsJoint: corners plus laser points on each board's plane, no laser edges) with
    // the pan head as the "laser" frame: every view's laser points are carried into the pan head's
    // frame at its pan reading (the nominal base), where the camera is fixed. calibratePan's
    // known-board fit starts it. Then the pan table's axis against the laser (refinePanAxisJoint):
    // one board per placement in the laser's frame, seen at its five pan readings, started from the
    // joint fit; the drawing's base would leave the tilt of the pan base and of the laser head
    // against each other in every camera pose away from the calibration's pan angles.
    // A fit that cannot be trusted is refused, not used (fewer than three placements leave the
    // camera's position against the laser free along the boards' planes: seed 6's two gave a joint
    // fit 2.1 m off at a 0.14 px corner residual; a camera 1 sigma beyond pan_max_sigma_*): a refused
    // joint fit keeps the drawing's camera mount and pan base, a refused bundle the joint fit with
    // the drawn base; pan_status and pan_axis_status say why.
    cal::PanBundleOptions po = panBundleOptions(cfg);
    if (cfg.pan_reading_error) po.pan_reading_sigma_rad = nominal.pan_resolution_rad / std::sqrt(12.0);
    po.max_sigma_m = cfg.pan_max_sigma_m;
    po.max_sigma_rad = cfg.pan_max_sigma_rad;
    po.axis = cfg.pan_axis;
    const auto r = cal::calibratePanBundle(out.rig.thermal_model, kBoard, kMargin, nominal.T_robot_head, nominal.T_robot_pan,
                                           nominal.T_pan_thermal, bundle, po);
    if (const char* dump = std::getenv("RC_PAN_DIAG_DUMP")) writeDiagDump(dump, out.rig, truth, nominal, bundle, diag_placements);
    if (std::getenv("RC_PAN_DIAG")) panDiagnostics(out.rig, truth, kBoard, kMargin, nominal, bundle, diag_placements, po);
    out.pan_views = r.views;
    out.pan_placements = r.placements;
    out.pan_rms_px = r.start_rms_px;
    out.pan_camera_sigma_m = r.joint_sigma_m;
    out.pan_camera_sigma_rad = r.joint_sigma_rad;
    out.pan_status = r.pan_status;
    out.pan_axis_status = r.axis_status;
    if (!r.pan_fitted) return out;
    out.rig.T_pan_thermal = r.T_pan_camera;
    out.rig.T_robot_pan = r.T_robot_pan;
    out.pan_joint_rms_px = r.joint_rms_px;
    out.pan_joint_rms_plane_m = r.joint_rms_plane_m;
    out.pan_axis_camera_sigma_m = r.axis.camera_sigma_m;
    out.pan_axis_camera_sigma_rad = r.axis.camera_sigma_rad;
    if (r.axis_fitted) {
      out.pan_axis_correction = r.axis.base_correction;
      out.pan_axis_rms_px = r.axis.rms_px;
      out.pan_axis_rms_plane_m = r.axis.rms_plane_m;
      out.pan_axis_outlines = r.axis.outlines;
      out.pan_axis_rms_outline_m = r.axis.rms_outline_m;
      out.pan_axis_rms_outline_rad = r.axis.rms_outline_rad;
      out.pan_axis_reduced_chi2 = r.axis.reduced_chi2;
      out.pan_axis_predicted_px_at_70deg = predictedChainPixelError(out.rig, r.axis, nominal.T_robot_head, 70 * kDeg);
    }
  }
  return out;
}

void writeCaptureTruth(const std::string& path, const std::string& rig_file, std::uint64_t seed, const SimRig& truth,
                       const SimCalibration& calib) {
  auto keys = rc::geometry::PropertiesFile::load(rig_file);
  const Isometry3d T_optical_body = rc::geometry::readThermalMount(keys).camera.T_body_optical().inverse();
  auto pose = [](const Isometry3d& T) {
    const auto v = rc::geometry::toXyzRpy(T);
    char b[200];
    std::snprintf(b, sizeof b, "%.9f %.9f %.9f %.12f %.12f %.12f", v[0], v[1], v[2], v[3], v[4], v[5]);
    return std::string(b);
  };
  std::ofstream f(path, std::ios::trunc);
  f << "# the simulation's truth (seed " << seed << ", " << rig_file << " as assembled) and the calibration in the\n"
    << "# loop's estimate; compare the camera in the head frame, RobotFromHead^-1 RobotFromPan Rz(q) PanFromCamera\n"
    << "truth.Rig.RobotFromHead=" << pose(truth.T_robot_head) << "\n"
    << "truth.Rig.Thermal.RobotFromPan=" << pose(truth.T_robot_pan) << "\n"
    << "truth.Rig.Thermal.PanFromCamera=" << pose(truth.T_pan_thermal * T_optical_body) << "\n"
    << "estimate.Rig.RobotFromHead=" << pose(calib.rig.T_robot_head) << "\n"
    << "estimate.Rig.Thermal.RobotFromPan=" << pose(calib.rig.T_robot_pan) << "\n"
    << "estimate.Rig.Thermal.PanFromCamera=" << pose(calib.rig.T_pan_thermal * T_optical_body) << "\n"
    << "estimate.pan_status=" << calib.pan_status << "\n"
    << "estimate.pan_axis_status=" << calib.pan_axis_status << "\n";
  if (!f.flush()) throw std::runtime_error("cannot write '" + path + "'");
}

rc::io::Json calibrationJson(const SimCalibration& calib, const CalibrationErrors& err) {
  rc::io::Json j = rc::io::Json::object();
  j.set("thermal_reprojection_px", calib.thermal_reprojection_px)
      .set("thermal_views_found", calib.thermal_views_found)
      .set("pan_views", calib.pan_views)
      .set("pan_rms_px", calib.pan_rms_px)
      .set("pan_placements", calib.pan_placements)
      .set("pan_status", calib.pan_status)
      .set("pan_camera_sigma_mm", calib.pan_camera_sigma_m * 1e3)
      .set("pan_camera_sigma_mrad", calib.pan_camera_sigma_rad * 1e3)
      .set("pan_axis_camera_sigma_mm", calib.pan_axis_camera_sigma_m * 1e3)
      .set("pan_axis_camera_sigma_mrad", calib.pan_axis_camera_sigma_rad * 1e3)
      .set("pan_axis_outlines", calib.pan_axis_outlines)
      .set("pan_axis_rms_outline_mm", calib.pan_axis_rms_outline_m * 1e3)
      .set("pan_axis_rms_outline_mrad", calib.pan_axis_rms_outline_rad * 1e3)
      .set("pan_axis_reduced_chi2", calib.pan_axis_reduced_chi2)
      .set("pan_axis_predicted_px_at_70deg", calib.pan_axis_predicted_px_at_70deg)
      .set("diag_thermal_fx_rel_error", err.thermal_fx_rel)
      .set("diag_thermal_mount_error_mm", err.thermal_mount_mm)
      .set("diag_thermal_mount_error_deg", err.thermal_mount_deg)
      .set("diag_thermal_px_error_at_2m", err.thermal_px_at_2m)
      .set("diag_thermal_chain_px_mean", err.thermal_chain_px_mean)
      .set("diag_thermal_chain_px_max", err.thermal_chain_px_max)
      .set("diag_thermal_chain_px_mean_worst_pan", err.thermal_chain_px_mean_worst_pan)
      .set("diag_thermal_chain_px_mean_vector",
           rc::io::Json::array({err.thermal_chain_px_mean_vector.x(), err.thermal_chain_px_mean_vector.y()}));
  rc::io::Json sub = rc::io::Json::object();
  for (const auto& [k, v] : err.thermal_chain_px_substituted) sub.set(k, v);
  j.set("diag_thermal_chain_px_mean_with_true", sub);
  return j;
}

namespace {
// Mean and worst image error of the beams the true camera sees at pan q (CalibrationErrors), and
// the mean error vector.
std::pair<double, double> chainPixelError(const SimRig& est, const SimRig& truth, double q, Vector2d* mean_vector) {
  const Isometry3d Te = (est.T_robot_head.inverse() * est.T_robot_thermal(q)).inverse();
  const Isometry3d Tt = (truth.T_robot_head.inverse() * truth.T_robot_thermal(q)).inverse();
  double s = 0, worst = 0;
  int n = 0;
  for (double a = 0; a < 2 * M_PI; a += 2.5 * kDeg)
    for (double th = -135 * kDeg; th <= 135 * kDeg; th += 2.5 * kDeg)
      for (double r = 1; r <= 4; r += 1) {
        const auto pt = truth.thermal_model.project(Tt * truth.chain.point(r, th, a));
        if (!pt || pt->x() < 0 || pt->y() < 0 || pt->x() >= truth.thermal_model.width ||
            pt->y() >= truth.thermal_model.height)
          continue;
        const auto pe = est.thermal_model.project(Te * est.chain.point(r, th, a));
        if (!pe) continue;
        const double d = (*pe - *pt).norm();
        if (mean_vector) *mean_vector += *pe - *pt;
        s += d;
        worst = std::max(worst, d);
        ++n;
      }
  if (mean_vector && n) *mean_vector /= double(n);
  return {n ? s / n : 0.0, worst};
}
}  // namespace

CalibrationErrors calibrationErrors(const SimRig& est, const SimRig& truth, double pan_rad) {
  CalibrationErrors e;
  e.laser_shape_mm = rc::calibration::chainShapeError(est.chain, truth.chain, 1.0).max_m * 1e3;
  e.thermal_fx_rel = std::abs(est.thermal_model.fx - truth.thermal_model.fx) / truth.thermal_model.fx;
  e.rgb_fx_rel = std::abs(est.rgb_model.fx - truth.rgb_model.fx) / truth.rgb_model.fx;
  // Where a point 2 m in front of the true camera appears through the estimate (head frame as the
  // common reference), against where it truly appears.
  auto pxError = [](const CameraModel& me, const Isometry3d& T_head_cam_e, const CameraModel& mt, const Isometry3d& T_head_cam_t) {
    double worst = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const Vector2d pix((0.1 + 0.4 * i) * mt.width, (0.1 + 0.4 * j) * mt.height);
        const Vector3d p_head = T_head_cam_t * Vector3d(mt.ray(pix) * (2.0 / mt.ray(pix).z()));
        const auto pe = me.project(T_head_cam_e.inverse() * p_head);
        if (pe) worst = std::max(worst, (*pe - pix).norm());
      }
    return worst;
  };
  const Isometry3d Te_rgb = est.T_robot_head.inverse() * est.T_robot_rgb, Tt_rgb = truth.T_robot_head.inverse() * truth.T_robot_rgb;
  e.rgb_mount_mm = rc::calibration::translationError(Te_rgb, Tt_rgb) * 1e3;
  e.rgb_mount_deg = rc::calibration::rotationError(Te_rgb, Tt_rgb) / kDeg;
  e.rgb_px_at_2m = pxError(est.rgb_model, Te_rgb, truth.rgb_model, Tt_rgb);
  for (double q = -60; q <= 60; q += 30) {
    const Isometry3d Te = est.T_robot_head.inverse() * est.T_robot_thermal(q * kDeg);
    const Isometry3d Tt = truth.T_robot_head.inverse() * truth.T_robot_thermal(q * kDeg);
    e.thermal_mount_mm = std::max(e.thermal_mount_mm, rc::calibration::translationError(Te, Tt) * 1e3);
    e.thermal_mount_deg = std::max(e.thermal_mount_deg, rc::calibration::rotationError(Te, Tt) / kDeg);
    e.thermal_px_at_2m = std::max(e.thermal_px_at_2m, pxError(est.thermal_model, Te, truth.thermal_model, Tt));
    e.thermal_chain_px_mean_worst_pan = std::max(e.thermal_chain_px_mean_worst_pan, chainPixelError(est, truth, q * kDeg).first);
  }
  std::tie(e.thermal_chain_px_mean, e.thermal_chain_px_max) =
      chainPixelError(est, truth, pan_rad, &e.thermal_chain_px_mean_vector);
  auto substituted = [&](const std::string& name, auto&& replace) {
    SimRig h = est;
    replace(h);
    e.thermal_chain_px_substituted.emplace_back(name, chainPixelError(h, truth, pan_rad).first);
  };
  substituted("lens", [&](SimRig& h) { h.thermal_model = truth.thermal_model; });
  substituted("camera_on_pan", [&](SimRig& h) { h.T_pan_thermal = truth.T_pan_thermal; });
  substituted("pan_base", [&](SimRig& h) { h.T_robot_pan = truth.T_robot_pan; });
  substituted("pan_mount", [&](SimRig& h) { h.T_robot_pan = truth.T_robot_pan, h.T_pan_thermal = truth.T_pan_thermal; });
  substituted("laser", [&](SimRig& h) { h.chain = truth.chain, h.T_robot_head = truth.T_robot_head; });
  return e;
}

void panDiagnosticsFromDump(const std::string& path) {
  std::ifstream is(path);
  std::string magic;
  int version = 0;
  is >> magic >> version;
  if (magic != "rc-pan-diag" || (version != 1 && version != 2)) throw std::runtime_error(path + ": not an rc-pan-diag 1 or 2 dump");
  DiagReader r{is};
  const SimRig est0 = r.rig(), truth = r.rig(), nominal = r.rig();
  size_t np = 0;
  is >> np;
  std::vector<cal::PanBundlePlacement> bundle(np);
  std::vector<DiagPlacement> dps(np);
  for (size_t p = 0; p < np; ++p) {
    auto& b = bundle[p].laser;
    b.pose.T_sensor_board = r.iso();
    is >> b.pose.width >> b.pose.height >> b.normal.x() >> b.normal.y() >> b.normal.z() >> b.d >> b.plane_rms_m >> b.edge_rms_m;
    b.inliers = r.pts(), b.edge_points = r.pts();
    auto& dp = dps[p];
    is >> dp.a_deg >> dp.lean_deg;
    dp.T_head_world = r.iso(), dp.bt.T_world_face = r.iso();
    is >> dp.bt.centre.x() >> dp.bt.centre.y() >> dp.bt.centre.z() >> dp.bt.normal.x() >> dp.bt.normal.y() >> dp.bt.normal.z();
    dp.bt.outline = r.pts();
    size_t nv = 0;
    is >> nv;
    for (size_t k = 0; k < nv; ++k) {
      cal::PanBundleView v;
      double qt = 0;
      is >> v.pan_rad >> qt >> v.board.pnp_rms_px >> v.board.pose.width >> v.board.pose.height;
      dp.q_true.push_back(qt);
      dp.T_world_cam.push_back(r.iso());
      v.board.pose.T_sensor_board = r.iso(), v.board.T_camera_object = r.iso();
      size_t nc = 0;
      is >> nc;
      v.board.corners.resize(nc);
      for (auto& c : v.board.corners) is >> c.x >> c.y;
      bundle[p].views.push_back(std::move(v));
    }
    if (version >= 2) {
      is >> dp.line0 >> dp.beam0 >> dp.crop.lines >> dp.crop.beams;
      dp.crop.points.assign(size_t(std::max(0, dp.crop.lines)) * size_t(std::max(0, dp.crop.beams)),
                            Eigen::Vector3f::Constant(std::nanf("")));
      dp.crop.intensities.assign(dp.crop.points.size(), 0.0f);
      size_t finite = 0;
      is >> finite;
      for (size_t i = 0; i < finite && is; ++i) {
        size_t k = 0;
        Eigen::Vector3f q;
        float v = 0;
        is >> k >> q.x() >> q.y() >> q.z() >> v;
        if (k >= dp.crop.points.size()) throw std::runtime_error(path + ": grid cell out of range");
        dp.crop.points[k] = q;
        dp.crop.intensities[k] = v;
      }
    }
  }
  if (!is) throw std::runtime_error(path + ": truncated dump");
  // RC_PAN_DIAG_REDETECT=0|1 (version 2): every outline found again in its sweep (the cells kept
  // around the board), with BoardDetectOptions::edge_from_intensity off or on; the rest as dumped.
  if (const char* re = std::getenv("RC_PAN_DIAG_REDETECT")) {
    if (version < 2) throw std::runtime_error(path + ": RC_PAN_DIAG_REDETECT needs an rc-pan-diag 2 dump");
    cal::BoardDetectOptions bo;
    bo.edge_from_intensity = std::string(re) != "0";
    std::fprintf(stderr, "pandiag outlines found again, edge_from_intensity %d\n", int(bo.edge_from_intensity));
    for (size_t p = 0; p < np; ++p) {
      const Vector3d old = bundle[p].laser.pose.T_sensor_board.translation();
      bundle[p].laser = cal::detectBoardInSweep(dps[p].crop, cal::RectBoard{0.30, 0.40}, bo);
      const Vector3d moved = (bundle[p].laser.pose.T_sensor_board.translation() - old) * 1e3;
      std::fprintf(stderr, "pandiag redetect %2zu: centre moved %+.2f %+.2f %+.2f mm, %d of %zu edge points partly covered (mean %.2f steps), edge rms %.2f mm\n",
                   p, moved.x(), moved.y(), moved.z(), bundle[p].laser.edge_points_partial, bundle[p].laser.edge_points.size(),
                   bundle[p].laser.edge_mean_deficit_steps, bundle[p].laser.edge_rms_m * 1e3);
    }
  }
  const cal::PanBundleOptions po = panBundleOptions(SimCalibrationConfig{});
  panDiagnostics(est0, truth, kBoard, kMargin, nominal, bundle, dps, po);
}

}  // namespace rc::experiments
