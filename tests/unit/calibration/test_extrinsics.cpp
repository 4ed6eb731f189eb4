// Extrinsics, board detection and pan-axis calibration: known answers.
//  - Tsai's linear method recovers an exact pose (1e-6) from exact non-coplanar correspondences,
//    and fx/fy; n < 7, coplanar points, mismatched inputs -> typed CalibrationError.
//  - Levenberg-Marquardt refinement: from noisy correspondences it beats the linear method; planes
//    alone (3 boards) recover the exact pose.
//  - matchBoards resolves each board's 180 deg turn.
//  - detectBoardInSweep finds the 0.3 x 0.4 m board in a simulated nodding sweep (SimulatedLaser,
//    10 mm noise, conical beam) with its true centre and normal.
//  - calibratePan recovers T_pan_camera exactly with known boards, and the pan axis alone without.
#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/pan.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/scene.hpp>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <random>

namespace {

namespace cal = rc::calibration;
using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::geometry::fromXyzRpy;

constexpr double kDeg = M_PI / 180.0;

// The truth: the camera 0.3 m above the laser, looking along the laser's x (body x forward).
Isometry3d truthCameraLaser() {
  Isometry3d T_laser_body = fromXyzRpy(0.02, -0.01, 0.30, 0.02, -0.03, 0.04);
  Isometry3d T_body_optical = Isometry3d::Identity();
  T_body_optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return (T_laser_body * T_body_optical).inverse();
}

rc::geometry::CameraModel camera(bool distorted) {
  auto c = rc::geometry::CameraModel::webcam();
  if (distorted) c.k1 = -0.12, c.k2 = 0.05, c.p1 = 0.001, c.p2 = -0.0005;
  return c;
}

// Points of several boards in front of the rig (laser frame: x forward, z up).
std::vector<Vector3d> boardPoints3d(int boards, int per_board, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vector3d> pts;
  for (int b = 0; b < boards; ++b) {
    const Isometry3d T = fromXyzRpy(1.5 + 0.3 * u(rng), 0.3 * u(rng), 0.3 + 0.2 * u(rng), 0.5 * u(rng),
                                    0.5 * u(rng), 0.5 * u(rng));
    for (int i = 0; i < per_board; ++i)
      pts.push_back(T * Vector3d(0, 0.15 * u(rng), 0.2 * u(rng)));  // board in its y-z plane
  }
  return pts;
}

std::vector<Vector2d> pinholePixels(const rc::geometry::CameraModel& c, const Isometry3d& T,
                                    const std::vector<Vector3d>& pts) {
  std::vector<Vector2d> px;
  for (const auto& p : pts) {
    const Vector3d q = T * p;
    px.emplace_back(c.fx * q.x() / q.z() + c.cx, c.fy * q.y() / q.z() + c.cy);
  }
  return px;
}

TEST(LinearExtrinsics, ExactCorrespondencesGiveTheExactPose) {
  std::mt19937_64 rng(3);
  const auto T = truthCameraLaser();
  auto c = camera(false);
  c.fy = c.fx * 1.01;  // the method estimates the aspect ratio too
  const auto pts = boardPoints3d(3, 8, rng);
  const auto px = pinholePixels(c, T, pts);
  const auto r = cal::linearExtrinsics(pts, px, c.cx, c.cy);
  EXPECT_LT(cal::translationError(r.T_camera_laser, T), 1e-6);
  EXPECT_LT(cal::rotationError(r.T_camera_laser, T), 1e-6);
  EXPECT_NEAR(r.fx, c.fx, 1e-6 * c.fx);
  EXPECT_NEAR(r.fy, c.fy, 1e-6 * c.fy);
  EXPECT_LT(r.rms_px, 1e-6);
}

TEST(LinearExtrinsics, SevenPointsAreEnough) {
  std::mt19937_64 rng(5);
  const auto T = truthCameraLaser();
  const auto c = camera(false);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vector3d> pts;
  for (int i = 0; i < 7; ++i) pts.emplace_back(1.5 + 0.5 * u(rng), 0.5 * u(rng), 0.3 + 0.3 * u(rng));
  const auto r = cal::linearExtrinsics(pts, pinholePixels(c, T, pts), c.cx, c.cy);
  EXPECT_LT(cal::translationError(r.T_camera_laser, T), 1e-6);
  EXPECT_LT(cal::rotationError(r.T_camera_laser, T), 1e-6);
}

TEST(LinearExtrinsics, TypedErrors) {
  std::mt19937_64 rng(7);
  const auto T = truthCameraLaser();
  const auto c = camera(false);
  auto kindOf = [&](const std::vector<Vector3d>& p, const std::vector<Vector2d>& q) {
    try {
      cal::linearExtrinsics(p, q, c.cx, c.cy);
    } catch (const cal::CalibrationError& e) {
      return int(e.kind());
    }
    return -1;
  };
  auto pts = boardPoints3d(3, 8, rng);
  auto px = pinholePixels(c, T, pts);
  // n < 7.
  std::vector<Vector3d> six(pts.begin(), pts.begin() + 6);
  std::vector<Vector2d> six_px(px.begin(), px.begin() + 6);
  EXPECT_EQ(kindOf(six, six_px), int(cal::CalibrationError::Kind::TooFewPoints));
  // Coplanar: one board only.
  std::vector<Vector3d> flat(pts.begin(), pts.begin() + 8);
  std::vector<Vector2d> flat_px(px.begin(), px.begin() + 8);
  EXPECT_EQ(kindOf(flat, flat_px), int(cal::CalibrationError::Kind::Degenerate));
  // Mismatched sizes and non-finite input.
  auto fewer = px;
  fewer.pop_back();
  EXPECT_EQ(kindOf(pts, fewer), int(cal::CalibrationError::Kind::InvalidInput));
  auto nan = px;
  nan[3].x() = std::nan("");
  EXPECT_EQ(kindOf(pts, nan), int(cal::CalibrationError::Kind::InvalidInput));
}

TEST(RefineExtrinsics, NoisyCorrespondencesImproveOnTheLinearMethod) {
  const auto T = truthCameraLaser();
  const auto c = camera(true);
  double lin_t = 0, ref_t = 0, ref_r = 0;
  const int runs = 10;
  for (int run = 0; run < runs; ++run) {
    std::mt19937_64 rng(100 + run);
    std::normal_distribution<double> n3(0, 0.002);  // 2 mm on the laser's 3D points
    const auto truth_pts = boardPoints3d(6, 4, rng);
    std::vector<Vector3d> pts;
    std::vector<Vector2d> px, px_und;
    for (const auto& p : truth_pts) {
      px.push_back(*c.project(T * p));
      const Vector3d q = T * p;
      px_und.emplace_back(c.fx * q.x() / q.z() + c.cx, c.fy * q.y() / q.z() + c.cy);
      pts.push_back(p + Vector3d(n3(rng), n3(rng), n3(rng)));
    }
    const auto lin = cal::linearExtrinsics(pts, px_und, c.cx, c.cy);
    cal::RefineOptions o;
    o.pixel_sigma = 1.0;
    const auto ref = cal::refineExtrinsics(c, lin.T_camera_laser, pts, px, {}, o);
    lin_t += cal::translationError(lin.T_camera_laser, T);
    ref_t += cal::translationError(ref.T_camera_laser, T);
    ref_r += cal::rotationError(ref.T_camera_laser, T);
    EXPECT_TRUE(ref.converged);
  }
  lin_t /= runs, ref_t /= runs, ref_r /= runs;
  EXPECT_LT(ref_t, lin_t);
  EXPECT_LT(ref_t, 0.010);       // 2 mm point noise, 24 points: about 5 mm
  EXPECT_LT(ref_r, 0.5 * kDeg);
}

TEST(RefineExtrinsics, PlanesAloneRecoverTheExactPose) {
  const auto T = truthCameraLaser();
  const auto c = camera(true);
  std::mt19937_64 rng(11);
  const auto pts = boardPoints3d(4, 50, rng);
  std::vector<cal::PlaneConstraint> planes;
  for (int b = 0; b < 4; ++b) {
    cal::PlaneConstraint pc;
    pc.laser_points.assign(pts.begin() + 50 * b, pts.begin() + 50 * (b + 1));
    // The plane in the camera frame through three of its points.
    const Vector3d a = T * pc.laser_points[0], p = T * pc.laser_points[1], q = T * pc.laser_points[2];
    pc.normal_camera = (p - a).cross(q - a).normalized();
    pc.d_camera = pc.normal_camera.dot(a);
    planes.push_back(pc);
  }
  const Isometry3d start = fromXyzRpy(0.03, -0.02, 0.02, 0.05, -0.04, 0.03) * T;
  const auto r = cal::refineExtrinsics(c, start, {}, {}, planes);
  EXPECT_LT(cal::translationError(r.T_camera_laser, T), 1e-6);
  EXPECT_LT(cal::rotationError(r.T_camera_laser, T), 1e-6);
  // Two planes cannot fix six degrees of freedom.
  planes.resize(2);
  EXPECT_THROW(cal::refineExtrinsics(c, start, {}, {}, planes), cal::CalibrationError);
}

// Boards for the joint refinement: a 5 x 7 chessboard (0.05 m) seen by the camera at several
// depths and tilts, with laser points on each board's plane (laser frame).
std::vector<cal::JointBoard> jointBoards(const rc::geometry::CameraModel& c, const Isometry3d& T_cl, int boards,
                                         double corner_noise_px, double range_noise_m, std::mt19937_64& rng,
                                         std::vector<Isometry3d>* truth_poses = nullptr) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> npx(0, corner_noise_px > 0 ? corner_noise_px : 1), nr(0, range_noise_m > 0 ? range_noise_m : 1);
  std::vector<cal::JointBoard> out;
  for (int b = 0; b < boards; ++b) {
    // Board frame: chessboard in its x-y plane, z away from the camera; centre at depth 1..2.5 m.
    const double depth = 1.0 + 1.5 * b / std::max(1, boards - 1);
    const Isometry3d T_cb = fromXyzRpy(0.25 * u(rng), 0.15 * u(rng), depth, 0.5 * u(rng), 0.5 * u(rng), 0.3 * u(rng)) *
                            fromXyzRpy(-0.1, -0.15, 0, 0, 0, 0);
    if (truth_poses) truth_poses->push_back(T_cb);
    cal::JointBoard jb;
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vector3d P(0.05 * i, 0.05 * j, 0);
        jb.object_points.push_back(P);
        Vector2d px = *c.project(T_cb * P);
        if (corner_noise_px > 0) px += Vector2d(npx(rng), npx(rng));
        jb.pixels.push_back(px);
      }
    const Isometry3d T_lc = T_cl.inverse();
    for (int k = 0; k < 300; ++k) {
      const Vector3d q = T_lc * (T_cb * Vector3d(0.1 + 0.14 * u(rng), 0.15 + 0.19 * u(rng), 0));
      // Range noise along the laser's ray.
      jb.laser_points.push_back(range_noise_m > 0 ? Vector3d(q + q.normalized() * nr(rng)) : q);
    }
    jb.T_camera_board = T_cb;
    out.push_back(std::move(jb));
  }
  return out;
}

TEST(JointRefinement, ExactDataGiveTheExactPoseAndFocalLength) {
  const auto T = truthCameraLaser();
  const auto c = camera(true);
  std::mt19937_64 rng(21);
  auto boards = jointBoards(c, T, 5, 0, 0, rng);
  // Start from perturbed board poses, extrinsics and a focal length 0.5 % off.
  for (auto& b : boards) b.T_camera_board = fromXyzRpy(0.004, -0.003, 0.01, 0.004, -0.003, 0.002) * b.T_camera_board;
  auto c0 = c;
  c0.fx *= 1.005, c0.fy *= 1.005;
  const Isometry3d start = fromXyzRpy(0.02, -0.015, 0.01, 0.01, -0.02, 0.015) * T;
  cal::JointOptions o;
  o.estimate_focal = true;
  o.estimate_principal_point = true;
  const auto r = cal::refineExtrinsicsJoint(c0, start, boards, o);
  EXPECT_LT(cal::translationError(r.T_camera_laser, T), 1e-6);
  EXPECT_LT(cal::rotationError(r.T_camera_laser, T), 1e-6);
  EXPECT_NEAR(r.camera.fx, c.fx, 1e-6 * c.fx);
  EXPECT_NEAR(r.camera.fy, c.fy, 1e-6 * c.fy);
  EXPECT_NEAR(r.camera.cx, c.cx, 1e-5);
  EXPECT_NEAR(r.camera.cy, c.cy, 1e-5);
  EXPECT_LT(r.rms_px, 1e-6);
  EXPECT_LT(r.rms_plane_m, 1e-8);
  ASSERT_EQ(r.T_camera_board.size(), boards.size());
}

TEST(JointRefinement, NoisyDataBeatThePoseOnlyRefinementOnFixedPlanes) {
  // Corners with 0.1 px noise and laser points with 10 mm: the pose-only refinement takes each
  // board's plane from the noisy corners as exact; the joint one weighs both sensors.
  const auto T = truthCameraLaser();
  const auto c = camera(true);
  double joint_t = 0, joint_r = 0, fixed_t = 0, fixed_r = 0;
  const int runs = 6;
  for (int run = 0; run < runs; ++run) {
    std::mt19937_64 rng(300 + run);
    auto boards = jointBoards(c, T, 6, 0.1, 0.01, rng);
    // The boards' poses from the noisy corners alone (solvePnP), as the pose-only refinement
    // takes them.
    std::vector<cal::PlaneConstraint> planes;
    const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    const cv::Vec<double, 5> D(c.k1, c.k2, c.p1, c.p2, c.k3);
    for (auto& b : boards) {
      std::vector<cv::Point3d> obj;
      std::vector<cv::Point2d> img;
      for (const auto& p : b.object_points) obj.emplace_back(p.x(), p.y(), p.z());
      for (const auto& p : b.pixels) img.emplace_back(p.x(), p.y());
      cv::Vec3d rvec, tvec;
      ASSERT_TRUE(cv::solvePnP(obj, img, K, D, rvec, tvec));
      cv::Matx33d R;
      cv::Rodrigues(rvec, R);
      Isometry3d Tb = Isometry3d::Identity();
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) Tb.linear()(i, j) = R(i, j);
        Tb.translation()(i) = tvec[i];
      }
      b.T_camera_board = Tb;
      cal::PlaneConstraint pc;
      pc.normal_camera = Tb.linear().col(2);
      pc.d_camera = pc.normal_camera.dot(Tb.translation());
      pc.laser_points = b.laser_points;
      planes.push_back(pc);
    }
    const Isometry3d start = fromXyzRpy(0.02, -0.015, 0.01, 0.01, -0.02, 0.015) * T;
    const auto fixed = cal::refineExtrinsics(c, start, {}, {}, planes);
    cal::JointOptions o;
    o.estimate_focal = false;
    const auto joint = cal::refineExtrinsicsJoint(c, start, boards, o);
    EXPECT_TRUE(joint.converged);
    fixed_t += cal::translationError(fixed.T_camera_laser, T) / runs;
    fixed_r += cal::rotationError(fixed.T_camera_laser, T) / runs;
    joint_t += cal::translationError(joint.T_camera_laser, T) / runs;
    joint_r += cal::rotationError(joint.T_camera_laser, T) / runs;
  }
  std::printf("fixed planes %.2f mm %.3f deg, joint %.2f mm %.3f deg\n", fixed_t * 1e3, fixed_r / kDeg, joint_t * 1e3, joint_r / kDeg);
  // Measured: fixed planes 9.5 mm 0.42 deg, joint 7.3 mm 0.26 deg (300 laser points per board).
  EXPECT_LT(joint_r, fixed_r);
  EXPECT_LT(joint_t, fixed_t);
  EXPECT_LT(joint_t, 0.010);
  EXPECT_LT(joint_r, 0.35 * kDeg);
}

TEST(JointRefinement, TypedErrors) {
  const auto T = truthCameraLaser();
  const auto c = camera(false);
  std::mt19937_64 rng(5);
  auto boards = jointBoards(c, T, 4, 0, 0, rng);
  auto expectKind = [&](const std::vector<cal::JointBoard>& b, cal::CalibrationError::Kind k) {
    try {
      cal::refineExtrinsicsJoint(c, T, b, {});
      ADD_FAILURE() << "no error";
    } catch (const cal::CalibrationError& e) {
      EXPECT_EQ(e.kind(), k) << e.what();
    }
  };
  expectKind({boards.begin(), boards.begin() + 2}, cal::CalibrationError::Kind::TooFewPoints);
  auto bad = boards;
  bad[1].pixels.pop_back();
  expectKind(bad, cal::CalibrationError::Kind::InvalidInput);
  bad = boards;
  bad[2].laser_points[3].x() = std::nan("");
  expectKind(bad, cal::CalibrationError::Kind::InvalidInput);
  bad = boards;
  for (auto& b : bad) b.T_camera_board.linear() = boards[0].T_camera_board.linear();
  expectKind(bad, cal::CalibrationError::Kind::Degenerate);
  cal::JointOptions o;
  o.corner_sigma_px = 0;
  EXPECT_THROW(cal::refineExtrinsicsJoint(c, T, boards, o), cal::CalibrationError);
}

TEST(RefineExtrinsics, RangeResidualsRemoveTheObliqueIncidenceBias) {
  // Boards seen at 40-60 deg of incidence, 10 mm range noise along the laser's rays, many points
  // (the noise alone then gives ~0.02 deg). Orthogonal distances tilt the fitted orientation
  // towards the rays (sigma^2 sin a cos a / extent^2, ~0.3 deg); range residuals do not.
  const auto T = truthCameraLaser();
  const auto c = camera(false);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> nr(0, 0.01);
  std::vector<cal::PlaneConstraint> planes;
  // All turned the same way (as a board beside the rig leans towards it): the biases add up.
  const double yaw[4] = {40, 55, 45, 60}, pitch[4] = {-30, 0, 30, 10};
  for (int b = 0; b < 4; ++b) {
    // Board centre 1.7 m ahead of the laser, normal turned by yaw/pitch from the laser's view.
    const Isometry3d T_lb = fromXyzRpy(1.7, 0.2 * u(rng), 0.3, 0, pitch[b] * kDeg, yaw[b] * kDeg);
    cal::PlaneConstraint pc;
    for (int k = 0; k < 20000; ++k) {
      const Vector3d q = T_lb * Vector3d(0, 0.15 * u(rng), 0.2 * u(rng));
      pc.laser_points.push_back(q + q.normalized() * nr(rng));
    }
    const Isometry3d T_cb = T * T_lb;
    pc.normal_camera = T_cb.linear().col(0);
    pc.d_camera = pc.normal_camera.dot(T_cb.translation());
    planes.push_back(std::move(pc));
  }
  cal::RefineOptions o;
  o.huber = 0;
  o.range_residuals = false;
  const auto orth = cal::refineExtrinsics(c, T, {}, {}, planes, o);
  o.range_residuals = true;
  const auto range = cal::refineExtrinsics(c, T, {}, {}, planes, o);
  std::printf("orthogonal distances %.3f deg %.2f mm, range residuals %.3f deg %.2f mm\n",
              cal::rotationError(orth.T_camera_laser, T) / kDeg, cal::translationError(orth.T_camera_laser, T) * 1e3,
              cal::rotationError(range.T_camera_laser, T) / kDeg, cal::translationError(range.T_camera_laser, T) * 1e3);
  EXPECT_GT(cal::rotationError(orth.T_camera_laser, T), 0.15 * kDeg);
  EXPECT_LT(cal::rotationError(range.T_camera_laser, T), 0.05 * kDeg);
  EXPECT_LT(cal::translationError(range.T_camera_laser, T), 0.002);
  EXPECT_NEAR(range.rms_plane_m, 0.01, 0.0005);  // the range noise itself
}

TEST(MatchBoards, ResolvesTheHalfTurnOfEachBoard) {
  const auto T = truthCameraLaser();
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cal::BoardPose> laser, cam;
  std::vector<bool> turned;
  for (int b = 0; b < 5; ++b) {
    cal::BoardPose l;
    l.T_sensor_board = fromXyzRpy(1.5 + 0.3 * u(rng), 0.4 * u(rng), 0.3 * u(rng), 0.6 * u(rng), 0.6 * u(rng), 0.6 * u(rng));
    cal::BoardPose c = l;
    c.T_sensor_board = T * l.T_sensor_board;
    const bool turn = b % 2 == 1;
    if (turn) l.T_sensor_board.linear() = l.T_sensor_board.linear() * rc::geometry::Rz(M_PI);
    turned.push_back(turn);
    laser.push_back(l);
    cam.push_back(c);
  }
  const auto m = cal::matchBoards(laser, cam);
  // Flips are relative to board 0's choice (unflipped here).
  for (int b = 0; b < 5; ++b) EXPECT_EQ(m.flipped[size_t(b)], turned[size_t(b)]) << b;
  EXPECT_LT(cal::translationError(m.T_camera_laser_rigid, T), 1e-9);
  EXPECT_LT(cal::rotationError(m.T_camera_laser_rigid, T), 1e-9);
  EXPECT_THROW(cal::matchBoards({laser[0]}, {cam[0]}), cal::CalibrationError);
}

// A board box (0.3 x 0.4, front face -x toward a laser at the origin... set by rpy) in a yard.
rc::sim::Scene boardScene(const Isometry3d& T_world_board) {
  const auto rpy = rc::geometry::toXyzRpy(T_world_board);
  char text[1024];
  std::snprintf(text, sizeof text,
                "scene t\nmaterial g rgb 0.3 0.3 0.3 reflectivity 0.3\nmaterial b rgb 0.8 0.8 0.8 reflectivity 0.6\n"
                "plane name ground point 0 0 -0.6 normal 0 0 1 material g\n"
                "box name board centre %.9f %.9f %.9f size 0.005 0.30 0.40 rpy %.12f %.12f %.12f material b\n",
                rpy[0], rpy[1], rpy[2], rpy[3], rpy[4], rpy[5]);
  return rc::sim::Scene::parse(text, "test");
}

cal::LaserGrid nodSweep(const rc::sim::Scene& scene, int lines, double q0, double q1, std::uint64_t seed,
                        double noise) {
  auto sp = std::make_shared<rc::sim::Scene>(scene);
  rc::sim::LaserModel lm;
  lm.seed = seed;
  lm.range_noise_sigma_m = noise;
  rc::sim::SimulatedLaser laser(sp, lm);
  const auto chain = rc::geometry::KinematicChain::nodding();
  cal::LaserGrid g;
  g.lines = lines;
  g.beams = lm.beams;
  g.points.resize(size_t(lines) * lm.beams);
  std::vector<float> r(size_t(lm.beams));
  for (int l = 0; l < lines; ++l) {
    const double q = q0 + (q1 - q0) * l / (lines - 1);
    const Isometry3d T = chain.T_head_laser(q);
    laser.scan(int64_t(l) * 25000, T, r.data(), nullptr);
    for (int b = 0; b < lm.beams; ++b) {
      auto& p = g.points[size_t(l) * lm.beams + b];
      if (r[size_t(b)] > 0)
        p = chain.point(r[size_t(b)], lm.beamAngle(b), q).cast<float>();
      else
        p = Eigen::Vector3f::Constant(std::nanf(""));
    }
  }
  return g;
}

TEST(BoardInSweep, FindsTheBoardWithItsTrueCentreAndNormal) {
  // Board 1.4 m ahead, turned 25 deg about z and tilted 15 deg.
  const Isometry3d T_world_board = fromXyzRpy(1.4, 0.15, 0.05, 0.2, 15 * kDeg, 25 * kDeg);
  const auto scene = boardScene(T_world_board);
  const auto grid = nodSweep(scene, 240, -1.2, 1.2, 3, 0.010);
  const auto b = cal::detectBoardInSweep(grid, cal::RectBoard{});
  // The box's -x face (toward the laser) is 2.5 mm in front of its centre.
  const Vector3d face_normal = T_world_board.linear() * Vector3d(-1, 0, 0);
  const Vector3d face_centre = T_world_board.translation() + 0.0025 * face_normal;
  EXPECT_LT((b.pose.T_sensor_board.translation() - face_centre).norm(), 0.012);
  EXPECT_LT(std::acos(std::min(1.0, b.normal.dot(face_normal))), 1.0 * kDeg);
  EXPECT_GT(b.inliers.size(), 200u);
  // The long side (0.4 m, the box's z) is the board's y.
  const Vector3d long_axis = T_world_board.linear().col(2);
  EXPECT_GT(std::abs(b.pose.T_sensor_board.linear().col(1).dot(long_axis)), std::cos(3 * kDeg));
}

TEST(BoardInSweep, NoBoardIsATypedError) {
  const auto scene = rc::sim::Scene::parse("scene t\nmaterial g rgb 0.3 0.3 0.3\nplane point 0 0 -0.6 normal 0 0 1 material g\n", "t");
  const auto grid = nodSweep(scene, 40, -0.5, 0.5, 3, 0.010);
  try {
    cal::detectBoardInSweep(grid, cal::RectBoard{});
    FAIL() << "no error";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::NotFound);
  }
  cal::LaserGrid bad;
  bad.lines = 3;
  bad.beams = 4;
  EXPECT_THROW(cal::detectBoardInSweep(bad, cal::RectBoard{}), cal::CalibrationError);
}

// Pan views projected exactly.
struct PanCase {
  rc::geometry::CameraModel cam = rc::geometry::CameraModel::thermal();
  cal::Board board{{5, 7}, 0.05};
  Isometry3d X;  // T_pan_camera truth
  std::vector<Isometry3d> B;  // T_base_board (chessboard frame) per placement
  std::vector<cal::PanView> views;
};

PanCase panCase() {
  PanCase pc;
  Isometry3d T_body_optical = Isometry3d::Identity();
  T_body_optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T_body_optical.linear() = T_body_optical.linear() * rc::geometry::Rz(M_PI / 2);  // portrait
  pc.X = fromXyzRpy(0.03, 0.004, 0.05, 0.01, -0.02, 0.015) * T_body_optical;
  const auto obj = cal::boardPoints(pc.board);
  for (int j = 0; j < 3; ++j) {
    const double az = (-40 + 40 * j) * kDeg;
    // Board 1.2 m away at azimuth az, facing the camera; chessboard frame: x right, y down, z away.
    const Vector3d rad(std::cos(az), std::sin(az), 0), tan(-std::sin(az), std::cos(az), 0);
    Isometry3d B = Isometry3d::Identity();
    B.linear().col(0) = -tan;
    B.linear().col(1) = -Vector3d::UnitZ();
    B.linear().col(2) = rad;
    B.linear() = B.linear() * rc::geometry::Rz(0.3 * (j - 1));
    B.translation() = 1.2 * rad + Vector3d(0, 0, 0.05) - B.linear() * Vector3d(0.1, 0.15, 0);
    pc.B.push_back(B);
    for (int k = -2; k <= 2; ++k) {
      const double q = az + k * 4 * kDeg;
      const Isometry3d T_cam_board = cal::panCameraPose(pc.X, q).inverse() * B;
      cal::PanView v;
      v.pan_rad = q;
      v.placement = j;
      for (const auto& p : obj) {
        const auto px = pc.cam.project(T_cam_board * Vector3d(p.x, p.y, p.z));
        v.corners.emplace_back(float(px->x()), float(px->y()));
      }
      // Reverse the order in some views (the board's 180 deg symmetry).
      if (k == 1) std::reverse(v.corners.begin(), v.corners.end());
      pc.views.push_back(v);
    }
  }
  return pc;
}

TEST(PanCalibration, KnownBoardsGiveTheFullPose) {
  const auto pc = panCase();
  cal::PanOptions o;
  o.nominal_T_pan_camera = fromXyzRpy(0.01, -0.01, 0.02, 0.03, 0.02, -0.03) * pc.X;
  for (const auto& B : pc.B) {
    cal::BoardPose bp;
    bp.T_sensor_board = B * fromXyzRpy(0.1, 0.15, 0, 0, 0, 0);  // centre frame
    o.known_boards.push_back(bp);
  }
  const auto r = cal::calibratePan(pc.cam, pc.board, 0.05, pc.views, o);
  EXPECT_TRUE(r.full_pose);
  // Corners are float: ~1e-5 px rounding.
  EXPECT_LT(cal::translationError(r.T_pan_camera, pc.X), 1e-5);
  EXPECT_LT(cal::rotationError(r.T_pan_camera, pc.X), 1e-5);
  EXPECT_LT(r.rms_px, 1e-3);
}

TEST(PanCalibration, WithoutBoardsTheAxisIsStillMeasured) {
  const auto pc = panCase();
  cal::PanOptions o;
  o.nominal_T_pan_camera = fromXyzRpy(0.01, -0.01, 0.02, 0.03, 0.02, -0.03) * pc.X;
  const auto r = cal::calibratePan(pc.cam, pc.board, 0.05, pc.views, o);
  Vector3d axis, point;
  cal::panAxisInCamera(pc.X, axis, point);
  EXPECT_LT(std::acos(std::min(1.0, r.axis_camera.dot(axis))), 1e-5);
  EXPECT_LT((r.axis_point_camera - point).norm(), 1e-5);
  EXPECT_LT(r.rms_px, 1e-3);
  // Too few views / a single pan angle.
  std::vector<cal::PanView> two(pc.views.begin(), pc.views.begin() + 2);
  EXPECT_THROW(cal::calibratePan(pc.cam, pc.board, 0.05, two, o), cal::CalibrationError);
  auto same = pc.views;
  for (auto& v : same) v.pan_rad = 0.1;
  EXPECT_THROW(cal::calibratePan(pc.cam, pc.board, 0.05, same, o), cal::CalibrationError);
}

}  // namespace
