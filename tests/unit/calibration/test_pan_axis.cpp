// The pan table's axis against the laser (rc/calibration/pan.hpp refinePanAxisJoint), against a
// known synthetic rig: the pan base tilted (6, -4 mrad) and shifted (3, -2 mm) across its axis from
// the drawing, six board placements in the laser's frame, each seen at five pan angles (corners
// with 0.05 px noise) and scanned once by the laser (points on the board with 5 mm noise along its
// normal). What the fusion needs is the camera's pose in the laser's frame at every pan angle,
// also beyond the calibration's (70 deg here; the views span -58..58 deg), as the calibration
// in the loop's captures (tools/experiments/common/sim_calibration.cpp step 4) are laid out.
#include <rc/calibration/pan.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>

namespace {

namespace cal = rc::calibration;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
constexpr double kDeg = M_PI / 180;

Isometry3d pose(const Vector3d& rotvec, const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  if (rotvec.norm() > 0) T.linear() = Eigen::AngleAxisd(rotvec.norm(), rotvec.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

double rotDeg(const Isometry3d& a, const Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

struct Synthetic {
  rc::geometry::CameraModel cam = rc::geometry::CameraModel::fromFov(320, 240, 50 * kDeg, 37.5 * kDeg);
  Isometry3d T_laser_base0, T_laser_base, T_pan_camera;
  std::vector<cal::PanJointView> views;
  std::vector<std::vector<Vector3d>> laser;
  std::vector<Isometry3d> boards;  // per placement: the true board (object frame) in the laser frame
  std::vector<double> pan_error;   // per view: true pan angle minus its reading (pan_step_rad > 0)
};

// ray_noise_m > 0: the laser's noise along its rays (from the laser frame's origin), as a real
// range finder's, instead of 5 mm along the board's normal. pan_step_rad > 0: the pan table stops
// anywhere within 1 deg of each planned angle and its encoder reads the nearest count of that step
// (the views carry the readings, their pixels the true angles).
Synthetic make(std::uint64_t seed, double ray_noise_m = 0, double pan_step_rad = 0) {
  Synthetic s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  // The drawing: the pan base 0.2 m above and 0.1 m ahead of the laser head.
  s.T_laser_base0 = pose(Vector3d::Zero(), Vector3d(0.1, 0, 0.2));
  Isometry3d D = Isometry3d::Identity();
  D.linear() = (Eigen::AngleAxisd(0.006, Vector3d::UnitX()) * Eigen::AngleAxisd(-0.004, Vector3d::UnitY())).toRotationMatrix();
  D.translation() = Vector3d(0.003, -0.002, 0);
  s.T_laser_base = s.T_laser_base0 * D;
  // The camera on the pan head: looking along the base's x, 30 mm ahead and 50 mm above the axis.
  Eigen::Matrix3d R;
  R.col(0) = Vector3d(0, -1, 0);
  R.col(1) = Vector3d(0, 0, -1);
  R.col(2) = Vector3d(1, 0, 0);
  s.T_pan_camera.setIdentity();
  s.T_pan_camera.linear() = R * Eigen::AngleAxisd(0.01, Vector3d::UnitX()).toRotationMatrix();
  s.T_pan_camera.translation() = Vector3d(0.03, 0.0, 0.05);
  const double sq = 0.05;
  std::vector<Vector3d> grid;
  for (int j = 0; j < 7; ++j)
    for (int i = 0; i < 5; ++i) grid.emplace_back(i * sq, j * sq, 0);
  const Vector3d centre(2 * sq, 3 * sq, 0);
  int p = 0;
  const double leans[3] = {35, 10, -15};
  for (double a : {-50.0, -30.0, -10.0, 10.0, 30.0, 50.0}) {
    // The board 1.1 m in front of the camera at pan a, off-centre, leaned as the stand allows.
    const Isometry3d cam_a = s.T_laser_base * cal::panCameraPose(s.T_pan_camera, a * kDeg);
    Isometry3d T_cam_board = pose(Vector3d(leans[p % 3] * kDeg, ((p % 2) ? 15 : -15) * kDeg, 0),
                                  Vector3d(0.08 * (p % 3 - 1), 0.1 * ((p % 2) * 2 - 1), 1.1));
    T_cam_board.translation() -= T_cam_board.linear() * centre;
    const Isometry3d T_laser_board = cam_a * T_cam_board;
    s.boards.push_back(T_laser_board);
    for (int k = -2; k <= 2; ++k) {
      double q = (a + 4 * k) * kDeg, reading = q;
      if (pan_step_rad > 0) {
        q += std::uniform_real_distribution<double>(-1, 1)(rng) * kDeg;
        reading = std::round(q / pan_step_rad) * pan_step_rad;
        s.pan_error.push_back(q - reading);
      }
      const Isometry3d T_cam_obj = (s.T_laser_base * cal::panCameraPose(s.T_pan_camera, q)).inverse() * T_laser_board;
      cal::PanJointView v;
      v.placement = p;
      v.pan_rad = reading;
      // Every other view finds the corners in the other order (the board's 180 deg symmetry).
      const bool flipped = (k + 2) % 2 == 1;
      for (const auto& g : grid) {
        const Vector3d o = flipped ? Vector3d(2 * centre - g) : g;
        const auto px = s.cam.project(T_cam_obj * g);
        EXPECT_TRUE(px.has_value());
        v.object_points.push_back(o);
        v.pixels.emplace_back(px->x() + 0.05 * n01(rng), px->y() + 0.05 * n01(rng));
      }
      Isometry3d F = Isometry3d::Identity();
      if (flipped) {
        F.linear() = Eigen::AngleAxisd(M_PI, Vector3d::UnitZ()).toRotationMatrix();
        F.translation() = 2 * centre;
      }
      // solvePnP's start: the view's true pose a few mm and a few mrad off.
      v.T_camera_object = T_cam_obj * F * pose(Vector3d(0.003 * n01(rng), 0.003 * n01(rng), 0.003 * n01(rng)),
                                                Vector3d(0.003 * n01(rng), 0.003 * n01(rng), 0.003 * n01(rng)));
      s.views.push_back(v);
    }
    std::vector<Vector3d> pts;
    for (int u = 1; u < 10; ++u)
      for (int w = 1; w < 13; ++w) {
        if (ray_noise_m > 0) {
          const Vector3d p0 = T_laser_board * Vector3d(-0.025 + 0.025 * u, -0.025 + 0.025 * w, 0);
          pts.push_back(p0 + ray_noise_m * n01(rng) * p0.normalized());
        } else {
          const Vector3d o(-0.025 + 0.025 * u, -0.025 + 0.025 * w, 0.005 * n01(rng));
          pts.push_back(T_laser_board * o);
        }
      }
    s.laser.push_back(pts);
    ++p;
  }
  return s;
}

TEST(PanAxis, RecoversTheCameraAgainstTheLaserBeyondTheCalibratedPanAngles) {
  const Synthetic s = make(3);
  const Isometry3d start = pose(Vector3d(0.002, -0.002, 0.001), Vector3d(0.002, 0.001, -0.002)) * s.T_pan_camera;
  const auto res = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser);
  for (double q : {-60.0, 0.0, 70.0}) {
    const Isometry3d truth = s.T_laser_base * cal::panCameraPose(s.T_pan_camera, q * kDeg);
    const Isometry3d est = res.T_laser_base * cal::panCameraPose(res.T_pan_camera, q * kDeg);
    // Measured 0.076 deg and 1.5 mm: the laser's 5 mm on 0.25 x 0.35 m boards fixes each plane to
    // ~0.05 deg, and each placement gives the camera against the laser only through its one plane.
    EXPECT_LT(rotDeg(est, truth), 0.15) << q;
    EXPECT_LT((est.translation() - truth.translation()).norm(), 3e-3) << q;
    // The drawing's base (what the fit corrects) is off by its 0.41 deg tilt.
    const Isometry3d drawn = s.T_laser_base0 * cal::panCameraPose(s.T_pan_camera, q * kDeg);
    EXPECT_GT(rotDeg(drawn, truth), 0.3) << q;
  }
  EXPECT_NEAR(res.base_correction[0], 0.006, 1.5e-3);
  EXPECT_NEAR(res.base_correction[1], -0.004, 1.5e-3);
  EXPECT_LT(res.rms_px, 0.1);  // the corners' 0.05 px noise (per corner, both axes: 0.07)
  EXPECT_NEAR(res.rms_plane_m, 0.005, 0.001);
}

// The worst camera error against the truth over pan -60..70 deg (deg, m).
std::pair<double, double> cameraError(const Synthetic& s, const cal::PanJointResult& res) {
  double deg = 0, m = 0;
  for (double q = -60; q <= 70; q += 10) {
    const Isometry3d truth = s.T_laser_base * cal::panCameraPose(s.T_pan_camera, q * kDeg);
    const Isometry3d est = res.T_laser_base * cal::panCameraPose(res.T_pan_camera, q * kDeg);
    deg = std::max(deg, rotDeg(est, truth));
    m = std::max(m, (est.translation() - truth.translation()).norm());
  }
  return {deg, m};
}

// A real laser's noise is along its rays: 10 mm (the UTM-30LX's) on boards seen at 10-50 deg
// incidence. The plane residuals are range errors along the rays (JointOptions::range_residuals,
// as refineExtrinsicsJoint); the fit must still recover the camera.
TEST(PanAxis, RecoversTheCameraWithRangeNoiseAlongTheRays) {
  const Synthetic s = make(5, 0.010);
  const Isometry3d start = pose(Vector3d(0.002, -0.002, 0.001), Vector3d(0.002, 0.001, -0.002)) * s.T_pan_camera;
  cal::PanAxisOptions o;
  o.joint.corner_sigma_px = 0.05;
  const auto res = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, o);
  const auto e = cameraError(s, res);
  // Measured 0.087 deg, 2.0 mm (orthogonal residuals: 0.073 deg, 2.6 mm; on these boards the
  // difference is within the noise).
  EXPECT_LT(e.first, 0.2);
  EXPECT_LT(e.second, 4e-3);
  EXPECT_NEAR(res.rms_plane_m, 0.010, 0.002);  // the range noise itself
}

// The fit's own 1 sigma of the camera pose (the residuals' sigmas set to the data's: 0.05 px,
// 5 mm): six placements in three leans against three of them.
TEST(PanAxis, ReportsTheCameraPoseSigma) {
  const Synthetic s = make(6);
  cal::PanAxisOptions o;
  o.joint.corner_sigma_px = 0.05;
  o.joint.plane_sigma_m = 0.005;
  o.sigma_pan_rad = {70 * kDeg};
  const auto six = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  const auto e6 = cameraError(s, six);
  std::vector<cal::PanJointView> three;
  for (const auto& v : s.views)
    if (v.placement % 2 == 0) {
      three.push_back(v);
      three.back().placement /= 2;
    }
  const auto t = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, three, {s.laser[0], s.laser[2], s.laser[4]}, o);
  std::printf("camera sigma: six placements %.2f mm %.2f mrad (error %.2f mm %.2f mrad), three %.2f mm %.2f mrad\n",
              six.camera_sigma_m * 1e3, six.camera_sigma_rad * 1e3, e6.second * 1e3, e6.first * kDeg * 1e3,
              t.camera_sigma_m * 1e3, t.camera_sigma_rad * 1e3);
  EXPECT_GT(six.camera_sigma_m, 0);
  EXPECT_GT(six.camera_sigma_rad, 0);
  // The error lies within three of the reported sigmas (a 3D sigma: the trace of the covariance).
  EXPECT_LT(e6.second, 3 * six.camera_sigma_m);
  EXPECT_LT(e6.first * kDeg, 3 * six.camera_sigma_rad);
  // Half the placements: at least sqrt(2) more.
  EXPECT_GT(t.camera_sigma_m, 1.4 * six.camera_sigma_m);
  EXPECT_GT(t.camera_sigma_rad, 1.4 * six.camera_sigma_rad);
  // The sigmas are the data's, so the weighted residuals' sum of squares over m - n is about 1
  // (m ~ 2750: its spread is sqrt(2 / m) ~ 0.03); measured: see the printout.
  std::printf("reduced chi-square: six %.3f, three %.3f\n", six.reduced_chi2, t.reduced_chi2);
  EXPECT_NEAR(six.reduced_chi2, 1.0, 0.12);
  EXPECT_NEAR(t.reduced_chi2, 1.0, 0.15);
  // The covariance behind the sigmas: symmetric, positive; the camera's 1 sigma at 70 deg from 400
  // mounts drawn from it (perturbPanMount) agrees with the reported one (the worst over 70 deg and
  // the views' pans -58..58 deg: at least the 70 deg value, and not far above it here).
  EXPECT_LT((six.covariance - six.covariance.transpose()).norm(), 1e-12 * six.covariance.norm());
  Eigen::LLT<Eigen::Matrix<double, 10, 10>> llt(six.covariance);
  ASSERT_EQ(llt.info(), Eigen::Success);
  const Eigen::Matrix<double, 10, 10> L = llt.matrixL();
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n01(0, 1);
  const Isometry3d T70 = six.T_laser_base * cal::panCameraPose(six.T_pan_camera, 70 * kDeg);
  double st = 0, sr = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    Eigen::Matrix<double, 10, 1> z;
    for (int i = 0; i < 10; ++i) z[i] = n01(rng);
    Isometry3d Tlb, Tpc;
    cal::perturbPanMount(six, L * z, Tlb, Tpc);
    const Isometry3d T = Tlb * cal::panCameraPose(Tpc, 70 * kDeg);
    st += (T.translation() - T70.translation()).squaredNorm();
    sr += std::pow(Eigen::AngleAxisd(T70.linear().transpose() * T.linear()).angle(), 2);
  }
  const double mc_m = std::sqrt(st / draws), mc_rad = std::sqrt(sr / draws);
  std::printf("camera sigma at 70 deg from the covariance: %.2f mm %.2f mrad\n", mc_m * 1e3, mc_rad * 1e3);
  EXPECT_LT(mc_m, 1.1 * six.camera_sigma_m);
  EXPECT_LT(mc_rad, 1.1 * six.camera_sigma_rad);
  EXPECT_GT(mc_m, 0.5 * six.camera_sigma_m);
  EXPECT_GT(mc_rad, 0.5 * six.camera_sigma_rad);
  // A zero offset is the fit itself; an offset of the base's tilt alone turns the base about its x.
  Isometry3d Tlb, Tpc;
  cal::perturbPanMount(six, Eigen::Matrix<double, 10, 1>::Zero(), Tlb, Tpc);
  EXPECT_LT((Tlb.matrix() - six.T_laser_base.matrix()).norm(), 1e-15);
  EXPECT_LT((Tpc.matrix() - six.T_pan_camera.matrix()).norm(), 1e-15);
  Eigen::Matrix<double, 10, 1> d = Eigen::Matrix<double, 10, 1>::Zero();
  d[0] = 0.01;
  cal::perturbPanMount(six, d, Tlb, Tpc);
  EXPECT_LT((Tlb.linear() - six.T_laser_base.linear() * Eigen::AngleAxisd(0.01, Vector3d::UnitX()).toRotationMatrix()).norm(), 1e-12);
}

// The drawing's tolerance as a prior on the base's correction: bad prior options are refused; a
// prior much wider than the data's own uncertainty changes nothing, a tight one holds the
// correction at the drawing.
TEST(PanAxis, PriorOnTheBaseCorrection) {
  const Synthetic s = make(7);
  cal::PanAxisOptions o;
  o.joint.corner_sigma_px = 0.05;
  o.joint.plane_sigma_m = 0.005;
  const auto free = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  o.prior_tilt_sigma_rad = 1.0;
  o.prior_shift_sigma_m = 1.0;
  const auto wide = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  EXPECT_LT((wide.base_correction - free.base_correction).cwiseAbs().maxCoeff(), 1e-5);
  o.prior_tilt_sigma_rad = 1e-6;
  o.prior_shift_sigma_m = 1e-6;
  const auto tight = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  EXPECT_LT(tight.base_correction.cwiseAbs().maxCoeff(), 1e-5);
  o.prior_shift_sigma_m = -1;
  EXPECT_THROW(cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o), cal::CalibrationError);
}

TEST(PanAxis, BadInputGivesTypedErrors) {
  Synthetic s = make(4);
  auto kind = [&](const std::vector<cal::PanJointView>& v, const std::vector<std::vector<Vector3d>>& l) {
    try {
      cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, v, l);
    } catch (const cal::CalibrationError& e) {
      return int(e.kind());
    }
    return -1;
  };
  // One pan angle per placement: the axis is not seen.
  std::vector<cal::PanJointView> one;
  for (const auto& v : s.views)
    if (std::abs(std::remainder(v.pan_rad / kDeg - 10, 20)) < 1e-6) one.push_back(v);
  EXPECT_EQ(kind(one, s.laser), int(cal::CalibrationError::Kind::TooFewPoints));
  auto bad = s.views;
  bad[0].placement = 9;
  EXPECT_EQ(kind(bad, s.laser), int(cal::CalibrationError::Kind::InvalidInput));
  auto nolaser = s.laser;
  nolaser[1].clear();
  EXPECT_EQ(kind(s.views, nolaser), int(cal::CalibrationError::Kind::TooFewPoints));
  EXPECT_EQ(kind(s.views, {s.laser[0]}), int(cal::CalibrationError::Kind::TooFewPoints));
}

// The laser's board outlines (PanAxisOptions::outlines): each placement's rectangle centre and
// width direction, as detectBoardInSweep fits them, with 1 mm and 3 mrad of error (the rectangle's
// size, which the conical beam dilates, is not used; the direction's sign is free). With the
// laser's 10 mm along its rays, the planes alone leave the camera's pose in the laser frame a few
// mm and mrad loose; the outlines pin it down: the fit's own sigma and its error against the
// truth must both fall.
TEST(PanAxis, LaserOutlinesPinTheCameraInTheBoardsPlanes) {
  const Synthetic s = make(8, 0.010);
  std::mt19937_64 rng(81);
  std::normal_distribution<double> n01(0, 1);
  const Vector3d centre(0.1, 0.15, 0);  // the corner grid's centre: the board's
  cal::PanAxisOptions o;
  o.joint.corner_sigma_px = 0.05;
  o.sigma_pan_rad = {70 * kDeg};
  const Isometry3d start = pose(Vector3d(0.002, -0.002, 0.001), Vector3d(0.002, 0.001, -0.002)) * s.T_pan_camera;
  const auto planes = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, o);
  o.T_object_outline.translation() = centre;
  o.outline_sigma_m = 0.001;
  o.outline_sigma_rad = 0.003;
  for (size_t p = 0; p < s.boards.size(); ++p) {
    const Isometry3d& B = s.boards[p];
    cal::PanBoardOutline ol;
    ol.valid = true;
    const Vector3d ex = B.linear().col(0), ey = B.linear().col(1), ez = B.linear().col(2);
    ol.centre_laser = B * centre + 0.001 * n01(rng) * ex + 0.001 * n01(rng) * ey;
    const double a = 0.003 * n01(rng);
    ol.axis_laser = (p % 2 ? -1.0 : 1.0) * (std::cos(a) * ex + std::sin(a) * ey);
    ol.normal_laser = (p % 3 ? 1.0 : -1.0) * ez;
    o.outlines.push_back(ol);
  }
  const auto both = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, o);
  const auto e0 = cameraError(s, planes), e1 = cameraError(s, both);
  std::printf("planes only: error %.3f deg %.2f mm, sigma %.2f mm %.2f mrad; with outlines: error %.3f deg %.2f mm, "
              "sigma %.2f mm %.2f mrad, outline rms %.2f mm %.2f mrad\n",
              e0.first, e0.second * 1e3, planes.camera_sigma_m * 1e3, planes.camera_sigma_rad * 1e3, e1.first,
              e1.second * 1e3, both.camera_sigma_m * 1e3, both.camera_sigma_rad * 1e3, both.rms_outline_m * 1e3,
              both.rms_outline_rad * 1e3);
  EXPECT_EQ(both.outlines, 6);
  EXPECT_EQ(planes.outlines, 0);
  // Measured: planes only 0.43 deg, 7.1 mm (1 sigma 4.6 mm, 5.5 mrad: six small boards with 10 mm
  // along the rays); with the outlines 0.11 deg, 1.9 mm (1 sigma 1.8 mm, 1.8 mrad). Bounds: the
  // error within three of the fit's own sigmas, below 3 mm and 0.2 deg (worst over -60..70 deg),
  // and at most half the planes-only error; the sigma at most half the planes-only one.
  EXPECT_LT(e1.second, 3e-3);
  EXPECT_LT(e1.first, 0.2);
  EXPECT_LT(e1.second, 3 * both.camera_sigma_m);
  EXPECT_LT(e1.first * kDeg, 3 * both.camera_sigma_rad);
  EXPECT_LT(e1.second, 0.5 * e0.second);
  EXPECT_LT(e1.first, 0.5 * e0.first);
  EXPECT_LT(both.camera_sigma_m, 0.5 * planes.camera_sigma_m);
  EXPECT_LT(both.camera_sigma_rad, 0.5 * planes.camera_sigma_rad);
  // The residuals are the outlines' errors (1 mm per axis, 3 mrad), not the sign of their axes.
  EXPECT_LT(both.rms_outline_m, 2e-3);
  EXPECT_LT(both.rms_outline_rad, 6e-3);
  // A wrong count and a malformed outline are refused.
  auto bad = o;
  bad.outlines.pop_back();
  EXPECT_THROW(cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, bad), cal::CalibrationError);
  bad = o;
  bad.outlines[0].axis_laser = bad.outlines[0].normal_laser;
  EXPECT_THROW(cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, bad), cal::CalibrationError);
  bad = o;
  bad.outline_sigma_m = 0;
  EXPECT_THROW(cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, bad), cal::CalibrationError);
  // Invalid outlines are skipped: all invalid is the planes-only fit.
  bad = o;
  for (auto& ol : bad.outlines) ol.valid = false;
  const auto none = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, start, s.views, s.laser, bad);
  EXPECT_LT((none.T_pan_camera.matrix() - planes.T_pan_camera.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

// The pan encoder's quantisation (4096 counts a turn, 1.53 mrad a count): each view's reading is up
// to half a count off its true angle, one error per view shared by its 35 corners (0.15 px RMS at
// f = 343 px, three times the corners' 0.05 px noise). Taken as exact readings, the fit's residuals
// exceed their sigmas and its reported 1 sigma is optimistic; with the reading's own error as a
// marginalised nuisance (PanAxisOptions::pan_reading_sigma_rad = step / sqrt(12)) the reduced
// chi-square is about 1, the reported sigma covers the error, and each view's error comes back.
TEST(PanAxis, PanReadingErrorPerViewIsMarginalisedAndRecovered) {
  const double step = 2 * M_PI / 4096;
  const Synthetic s = make(11, 0.010, step);
  ASSERT_EQ(s.pan_error.size(), s.views.size());
  double e_rms = 0;
  for (double e : s.pan_error) e_rms += e * e;
  e_rms = std::sqrt(e_rms / double(s.pan_error.size()));
  cal::PanAxisOptions o;
  o.joint.corner_sigma_px = 0.05;
  o.sigma_pan_rad = {70 * kDeg};
  // Each placement's laser outline, 1 mm and 3 mrad off the truth (as the calibration in the loop).
  std::mt19937_64 rng(111);
  std::normal_distribution<double> n01(0, 1);
  const Vector3d centre(0.1, 0.15, 0);
  o.T_object_outline.translation() = centre;
  o.outline_sigma_m = 0.001;
  o.outline_sigma_rad = 0.003;
  for (const auto& B : s.boards) {
    cal::PanBoardOutline ol;
    ol.valid = true;
    const Vector3d ex = B.linear().col(0), ey = B.linear().col(1);
    ol.centre_laser = B * centre + 0.001 * n01(rng) * ex + 0.001 * n01(rng) * ey;
    const double a = 0.003 * n01(rng);
    ol.axis_laser = std::cos(a) * ex + std::sin(a) * ey;
    ol.normal_laser = B.linear().col(2);
    o.outlines.push_back(ol);
  }
  const auto exact = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  o.pan_reading_sigma_rad = step / std::sqrt(12.0);
  const auto nuis = cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o);
  const auto ee = cameraError(s, exact), en = cameraError(s, nuis);
  ASSERT_EQ(nuis.pan_error_rad.size(), s.views.size());
  EXPECT_TRUE(exact.pan_error_rad.empty());
  double d_rms = 0;
  for (size_t v = 0; v < s.views.size(); ++v) d_rms += std::pow(nuis.pan_error_rad[v] - s.pan_error[v], 2);
  d_rms = std::sqrt(d_rms / double(s.views.size()));
  std::printf("pan reading error RMS %.3f mrad, recovered to %.3f mrad; reduced chi2 %.2f -> %.2f; corner RMS %.3f -> %.3f px; "
              "camera error %.2f mm %.3f deg (1 sigma %.2f mm %.2f mrad) -> %.2f mm %.3f deg (1 sigma %.2f mm %.2f mrad)\n",
              e_rms * 1e3, d_rms * 1e3, exact.reduced_chi2, nuis.reduced_chi2, exact.rms_px, nuis.rms_px, ee.second * 1e3,
              ee.first, exact.camera_sigma_m * 1e3, exact.camera_sigma_rad * 1e3, en.second * 1e3, en.first,
              nuis.camera_sigma_m * 1e3, nuis.camera_sigma_rad * 1e3);
  // Half a count uniform: RMS step / sqrt(12) = 0.44 mrad.
  EXPECT_NEAR(e_rms, step / std::sqrt(12.0), 0.1e-3);
  // The readings taken as exact: the corners' residual is the quantisation's, chi-square well above 1.
  EXPECT_GT(exact.reduced_chi2, 1.5);
  EXPECT_GT(exact.rms_px, 0.1);
  // Marginalised: chi-square about 1 (m ~ 3200: spread 0.03), the corners back at their noise.
  EXPECT_NEAR(nuis.reduced_chi2, 1.0, 0.15);
  EXPECT_LT(nuis.rms_px, 0.08);
  // Each view's error recovered to better than half its size (the camera's and the boards' own
  // uncertainty about the pan axis is what is left: the mean of a placement's errors trades
  // against its board's turn about the axis, which only the laser's plane holds).
  EXPECT_LT(d_rms, 0.5 * e_rms);
  // The readings taken as exact leave the camera's rotation off by more than the reported 1 sigma
  // (3.3 mrad against 1.8); marginalised, the error falls (measured 0.189 -> 0.080 deg, 2.50 ->
  // 0.84 mm; seeds 12-15: 0.29 -> 0.07, 0.20 -> 0.05, 0.12 -> 0.06, 0.27 -> 0.10 deg).
  EXPECT_GT(ee.first * kDeg, exact.camera_sigma_rad);
  EXPECT_LT(en.first, 0.6 * ee.first);
  // The reported sigma covers the error (3 sigma).
  EXPECT_LT(en.second, 3 * nuis.camera_sigma_m);
  EXPECT_LT(en.first * kDeg, 3 * nuis.camera_sigma_rad);
  EXPECT_LT(en.second, 4e-3);
  EXPECT_LT(en.first, 0.2);
  // A negative sigma is refused.
  o.pan_reading_sigma_rad = -1e-3;
  EXPECT_THROW(cal::refinePanAxisJoint(s.cam, s.T_laser_base0, s.T_pan_camera, s.views, s.laser, o), cal::CalibrationError);
}

}  // namespace
