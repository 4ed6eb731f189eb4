// The laser's rigid placement on the robot by hand-eye calibration (rc/calibration/
// laser_mount_placement.hpp) against a known placement error X: synthetic motions A (the robot's
// true ones), the registration's B = X A X^-1 (the closed form the method inverts), the
// odometry's A with its translation scaled by 1/s (s: true / odometry).
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/laser_mount_placement.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace {

namespace cal = rc::calibration;
using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

Vector3d rotvec(const Eigen::Matrix3d& R) {
  const AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Isometry3d makeX(const Vector3d& w_rad, const Vector3d& t_m) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = AngleAxisd(w_rad.norm(), w_rad.normalized()).toRotationMatrix();
  X.translation() = t_m;
  return X;
}

Isometry3d exp6(const Vector3d& w, const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  if (w.norm() > 0) T.linear() = AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

// A ground robot's drive between sweeps: forward legs of 0.5-2 m with a yaw of up to +-0.8 rad, a
// little pitch and roll from the floor (+-0.02 rad), as the wide-area tour.
Isometry3d planarMotion(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(0.5, 2.0), yaw(-0.8, 0.8), tilt(-0.02, 0.02), side(-0.1, 0.1);
  const double y = yaw(rng);
  Isometry3d A = Isometry3d::Identity();
  A.linear() = (AngleAxisd(y, Vector3d::UnitZ()) * AngleAxisd(tilt(rng), Vector3d::UnitY()) *
                AngleAxisd(tilt(rng), Vector3d::UnitX()))
                   .toRotationMatrix();
  const double L = d(rng);
  // Along the mean heading of the leg, a little sideways (the arc's chord).
  A.translation() = AngleAxisd(0.5 * y, Vector3d::UnitZ()) * Vector3d(L, side(rng), 0.02 * tilt(rng));
  return A;
}

std::vector<cal::MotionPair> makePairs(const Isometry3d& X, double scale, int n, bool planar, double rot_noise,
                                       double trans_noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cal::MotionPair> out;
  for (int i = 0; i < n; ++i) {
    Isometry3d A;
    if (planar) {
      A = planarMotion(rng);
    } else {
      A = exp6(Vector3d(u(rng), u(rng), u(rng)) * 0.6, Vector3d(u(rng), u(rng), u(rng)));
    }
    Isometry3d B = X * A * X.inverse();
    B = exp6(rot_noise * Vector3d(g(rng), g(rng), g(rng)), trans_noise * Vector3d(g(rng), g(rng), g(rng))) * B;
    Isometry3d A_odom = A;
    A_odom.translation() /= scale;
    out.push_back({A_odom, B});
  }
  return out;
}

double angleBetween(const Isometry3d& a, const Isometry3d& b) {
  return AngleAxisd(a.rotation() * b.rotation().transpose()).angle();
}

TEST(PlacementHandEye, GeneralMotionsExactRecoverX) {
  // Closed form: noise-free general motions determine X and s exactly.
  const Isometry3d X = makeX(Vector3d(0.008, -0.011, 0.006), Vector3d(0.003, -0.002, 0.004));
  const auto pairs = makePairs(X, 1.03, 20, false, 0, 0, 1);
  // The priors (t_X 5 mm, s 0.1 by default) would pull a noise-free estimate towards (0, 1): off here.
  cal::PlacementHandEyeOptions o;
  o.prior_translation_sigma_m = 1000;
  o.prior_scale_sigma = 1000;
  const auto r2 = cal::estimatePlacementHandEye(pairs, o);
  EXPECT_LT(angleBetween(r2.X, X), 1e-9);
  EXPECT_LT((r2.X.translation() - X.translation()).norm(), 1e-9);
  EXPECT_NEAR(r2.odometry_scale, 1.03, 1e-9);
  EXPECT_LT(r2.rms_rotation_after_rad, 1e-9);
  EXPECT_LT(r2.rms_translation_after_m, 1e-9);
  EXPECT_GT(r2.rms_translation_before_m, 0.01);  // the identity leaves the 3 % scale and X
}

TEST(PlacementHandEye, PlanarDriveWithNoise) {
  // The robot's case: planar legs and turns, registration noise 2 mrad / 1 cm per motion, the
  // odometry's translation 2.5 % short (slip). The rotation (12 mrad, the wide-area seed 10's
  // placement error) is recovered within 4 of its own sigmas, each below 1.2 mrad; the
  // translation's z is not observable (turns about z do not move it) and stays at the prior's 0
  // with the prior's sigma.
  const Isometry3d X = makeX(Vector3d(0.004, -0.010, 0.005), Vector3d(0.002, -0.003, 0.002));
  const auto pairs = makePairs(X, 1.025, 80, true, 0.002, 0.01, 7);
  cal::PlacementHandEyeOptions o;
  o.rotation_sigma_rad = 0.002;
  o.translation_sigma_m = 0.01;
  const auto r = cal::estimatePlacementHandEye(pairs, o);
  const Vector3d err = rotvec(r.X.rotation() * X.rotation().transpose());
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(std::abs(err[a]), 4 * r.rotation_sigma_rad[a]) << "axis " << a;
    // 80 legs of ~1.25 m at 1 cm: the yaw from their directions to ~0.01 / 1.25 / sqrt(80) ~ 0.9 mrad.
    EXPECT_LT(r.rotation_sigma_rad[a], 0.0012) << "axis " << a;
  }
  EXPECT_NEAR(r.odometry_scale, 1.025, 0.005);
  EXPECT_LT(std::abs(r.X.translation().z()), 0.002);  // prior: 0; the data pull it little
  EXPECT_NEAR(r.translation_sigma_m.z(), o.prior_translation_sigma_m, 0.2 * o.prior_translation_sigma_m);
  // The estimate explains the motions to the noise: rotation RMS ~ sqrt(3) * 2 mrad.
  EXPECT_LT(r.rms_rotation_after_rad, 0.006);
  EXPECT_LT(r.rms_translation_after_m, 0.03);
  EXPECT_GT(r.rms_translation_before_m, r.rms_translation_after_m);
}

TEST(PlacementHandEye, OutliersAreDownweighted) {
  // A tenth of the registrations gone wrong by 0.3 m / 0.05 rad: the Huber weights keep the
  // rotation within 3 mrad per axis; plain least squares is pulled at least three times as far.
  const Isometry3d X = makeX(Vector3d(-0.006, 0.009, -0.004), Vector3d(0.001, 0.002, -0.001));
  auto pairs = makePairs(X, 1.0, 60, true, 0.002, 0.01, 11);
  for (size_t i = 0; i < pairs.size(); i += 10)
    pairs[i].registration = exp6(Vector3d(0, 0, 0.05), Vector3d(0.1, 0.28, 0.05)) * pairs[i].registration;
  cal::PlacementHandEyeOptions o;
  o.rotation_sigma_rad = 0.002;
  o.translation_sigma_m = 0.01;
  const auto r = cal::estimatePlacementHandEye(pairs, o);
  const Vector3d err = rotvec(r.X.rotation() * X.rotation().transpose());
  EXPECT_LT(err.cwiseAbs().maxCoeff(), 0.003);
  EXPECT_GE(r.downweighted, 6);
  o.huber_sigmas = 1e9;  // plain least squares
  const auto ls = cal::estimatePlacementHandEye(pairs, o);
  const Vector3d err_ls = rotvec(ls.X.rotation() * X.rotation().transpose());
  std::printf("outliers: robust %.4f rad, least squares %.4f rad\n", err.cwiseAbs().maxCoeff(), err_ls.cwiseAbs().maxCoeff());
  EXPECT_GT(err_ls.cwiseAbs().maxCoeff(), 3 * err.cwiseAbs().maxCoeff());
}

// A drive in continuous time: segments of (duration s, speed m/s, yaw rate rad/s), the pose every
// 10 ms; `scale`: the odometry's integrated translation is the true one / scale.
struct Drive {
  std::vector<Isometry3d> truth, odom;  // at t = 0.01 k s
  Isometry3d at(const std::vector<Isometry3d>& v, double t) const {
    return v[std::min(v.size() - 1, size_t(std::lround(t / 0.01)))];
  }
};

Drive makeDrive(const std::vector<Vector3d>& segments, double scale) {
  Drive d;
  Isometry3d T = Isometry3d::Identity(), O = Isometry3d::Identity();
  d.truth.push_back(T);
  d.odom.push_back(O);
  for (const auto& seg : segments)
    for (int k = 0; k < int(std::lround(seg[0] / 0.01)); ++k) {
      const Isometry3d step = exp6(Vector3d(0, 0, seg[2] * 0.01), Vector3d(seg[1] * 0.01, 0, 0));
      Isometry3d step_odom = step;
      step_odom.translation() /= scale;
      T = T * step;
      O = O * step_odom;
      d.truth.push_back(T);
      d.odom.push_back(O);
    }
  return d;
}

TEST(PlacementHandEye, SweepsScannedWhileTurningTakeTheirMeanStampFrames) {
  // Ground truth beyond the closed form: 10 s sweeps of a robot that drives and turns while it
  // scans; every point is seen at its own stamp t and placed by the odometry's pose there with the
  // placement error E (p = O(t0)^-1 O(t) E T(t)^-1 w, T the true pose, O the odometry's, 2 % short);
  // the registration of two sweeps is the best rigid fit of the same 400 world points as each
  // placed them (an ideal ICP with known correspondences). A turn at 0.09-0.16 rad/s runs through
  // whole sweeps. Taking the pairs between the sweeps' start frames (the former method) falls short
  // of E in the direction of E (a gain below 1, as the wide-area experiment showed); between the
  // mean-stamp frames (MotionPair::target_start_mid / source_start_mid) it recovers E to the
  // sweep's non-rigid remainder (a few percent of E).
  const Isometry3d E = makeX(Vector3d(0.006, -0.007, 0.004), Vector3d(0.003, -0.002, 0.001));
  const double scale = 1.02;
  const Drive d = makeDrive({{20, 0.3, 0}, {25, 0.05, 0.09}, {20, 0.3, 0}, {20, 0.1, -0.16}, {15, 0.3, 0},
                             {30, 0.0, 0.12}, {20, 0.3, 0.02}, {20, 0.05, -0.1}, {20, 0.3, 0}},
                            scale);
  const double sweep_s = 10;
  const int sweeps = int((d.truth.size() - 1) * 0.01 / sweep_s);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<cal::MotionPair> start_frames, mid_frames;
  for (int k = 1; k < sweeps; ++k)
    for (int gap = 1; gap <= 2 && k - gap >= 0; ++gap) {
      const int j = k - gap;
      const double tj0 = j * sweep_s, tk0 = k * sweep_s;
      // World points around the two sweeps' positions, 1.5-6 m away, floor to ceiling.
      const Vector3d c = 0.5 * (d.at(d.truth, tj0 + 5).translation() + d.at(d.truth, tk0 + 5).translation());
      std::vector<Vector3d> pj, pk;
      double mean_tj = 0, mean_tk = 0;
      const int n = 400;
      for (int i = 0; i < n; ++i) {
        const double az = 2 * M_PI * u(rng), r = 1.5 + 4.5 * u(rng);
        const Vector3d w = c + Vector3d(r * std::cos(az), r * std::sin(az), -0.5 + 2.5 * u(rng));
        const double tj = tj0 + sweep_s * u(rng), tk = tk0 + sweep_s * u(rng);
        mean_tj += tj / n;
        mean_tk += tk / n;
        pj.push_back(d.at(d.odom, tj0).inverse() * d.at(d.odom, tj) * E * d.at(d.truth, tj).inverse() * w);
        pk.push_back(d.at(d.odom, tk0).inverse() * d.at(d.odom, tk) * E * d.at(d.truth, tk).inverse() * w);
      }
      const Isometry3d B(cal::rigidFit(pk, pj));  // T_target_source: B pk ~ pj
      const Isometry3d A = d.at(d.odom, tj0).inverse() * d.at(d.odom, tk0);
      start_frames.push_back({A, B});
      mid_frames.push_back({A, B, d.at(d.odom, tj0).inverse() * d.at(d.odom, mean_tj),
                            d.at(d.odom, tk0).inverse() * d.at(d.odom, mean_tk)});
    }
  ASSERT_GE(mid_frames.size(), 30u);
  cal::PlacementHandEyeOptions o;
  o.rotation_sigma_rad = 0.001;
  o.translation_sigma_m = 0.005;
  const auto r_start = cal::estimatePlacementHandEye(start_frames, o);
  const auto r_mid = cal::estimatePlacementHandEye(mid_frames, o);
  const Vector3d e = rotvec(E.rotation());
  const Vector3d left_start = rotvec(E.rotation() * r_start.X.rotation().transpose());
  const Vector3d left_mid = rotvec(E.rotation() * r_mid.X.rotation().transpose());
  std::printf("placement %.2f mrad: left with start frames %.2f mrad (along E %.2f), with mean-stamp frames %.2f mrad\n",
              e.norm() * 1e3, left_start.norm() * 1e3, left_start.dot(e.normalized()) * 1e3, left_mid.norm() * 1e3);
  // Mean-stamp frames: within 8 % of |E| (10.2 mrad: 0.8 mrad), the sweep's bend about its mean
  // stamp (a turn of up to 1.6 rad a sweep) being the only model error.
  EXPECT_LT(left_mid.norm(), 0.08 * e.norm());
  EXPECT_NEAR(r_mid.odometry_scale, scale, 0.005);
  // Start frames: short of E in E's direction by more than three times as much.
  EXPECT_GT(left_start.dot(e.normalized()), 3 * left_mid.norm());
}

TEST(PlacementHandEye, HalfTurnPairsTakeTheNearestBranch) {
  // A U-turn between two sweeps: A turns by pi - 1 mrad about (about) z, the registration finds 3
  // mrad more (its noise), past pi, so B's principal rotation vector flips to about -rotvec(A):
  // a 2 pi residual on the principal branch. Taken on the branch nearest A's, the three U-turn
  // pairs carry their 3 mrad only: X within 1 mrad, the residuals those 3 mrad, no pair
  // downweighted.
  const Isometry3d X = makeX(Vector3d(0.005, -0.004, 0.003), Vector3d(0.002, 0.001, -0.001));
  auto pairs = makePairs(X, 1.0, 12, true, 0, 0, 21);
  int flipped = 0;
  for (int k = 0; k < 3; ++k) {
    const Vector3d w = Vector3d(0.01 * (k - 1), 0.01 * (1 - k), 1).normalized();
    const Isometry3d A = exp6(w * (M_PI - 0.001), Vector3d(0.3, 0.5 * k, 0));
    const Isometry3d B = X * A * X.inverse() * exp6(w * 0.003, Vector3d::Zero());
    flipped += rotvec(B.rotation()).dot(rotvec(A.rotation())) < 0 ? 1 : 0;
    pairs.push_back({A, B});
  }
  ASSERT_EQ(flipped, 3);  // the case under test occurs
  cal::PlacementHandEyeOptions o;
  o.prior_translation_sigma_m = 1000;
  o.prior_scale_sigma = 1000;
  const auto r = cal::estimatePlacementHandEye(pairs, o);
  std::printf("half turns: X off by %.3f mrad, rotation RMS %.3f mrad\n", angleBetween(r.X, X) * 1e3,
              r.rms_rotation_after_rad * 1e3);
  EXPECT_LT(angleBetween(r.X, X), 0.001);
  // 3 mrad on 3 of 15 pairs: RMS sqrt(3 * 9 / 15) = 1.34 mrad at most (less where X absorbs some).
  EXPECT_LT(r.rms_rotation_after_rad, 0.0014);
  EXPECT_LT(r.rms_rotation_before_rad, 0.02);  // not a 2 pi residual
  EXPECT_EQ(r.downweighted, 0);
}

TEST(PlacementHandEye, StraightLegsOnlyAreDegenerate) {
  // Driving straight along x without turning: the roll about x is not observed (nothing rotates,
  // every translation is along the roll axis).
  std::vector<cal::MotionPair> pairs;
  const Isometry3d X = makeX(Vector3d(0.004, 0.006, -0.003), Vector3d::Zero());
  for (int i = 0; i < 10; ++i) {
    const Isometry3d A = exp6(Vector3d::Zero(), Vector3d(1.0 + 0.1 * i, 0, 0));
    pairs.push_back({A, X * A * X.inverse()});
  }
  try {
    cal::estimatePlacementHandEye(pairs);
    FAIL() << "expected Degenerate";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::Degenerate);
  }
}

TEST(PlacementHandEye, BadInput) {
  const Isometry3d X = makeX(Vector3d(0.004, 0.006, -0.003), Vector3d::Zero());
  auto pairs = makePairs(X, 1.0, 3, true, 0, 0, 3);
  try {
    cal::estimatePlacementHandEye(pairs);
    FAIL() << "expected TooFewPoints";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::TooFewPoints);
  }
  pairs = makePairs(X, 1.0, 10, true, 0, 0, 3);
  pairs[4].odometry.translation().x() = NAN;
  try {
    cal::estimatePlacementHandEye(pairs);
    FAIL() << "expected InvalidInput";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::InvalidInput);
  }
  pairs = makePairs(X, 1.0, 10, true, 0, 0, 3);
  pairs[2].source_start_mid.translation().y() = INFINITY;
  EXPECT_THROW(cal::estimatePlacementHandEye(pairs), cal::CalibrationError);
  cal::PlacementHandEyeOptions o;
  o.translation_sigma_m = 0;
  EXPECT_THROW(cal::estimatePlacementHandEye(makePairs(X, 1.0, 10, true, 0, 0, 3), o), std::invalid_argument);
}

}  // namespace
