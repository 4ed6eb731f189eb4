// The laser's rigid placement on the robot by hand-eye calibration (rc/calibration/
// laser_mount_placement.hpp) against a known placement error X: synthetic motions A (the robot's
// true ones), the registration's B = X A X^-1 (the closed form the method inverts), the
// odometry's A with its translation scaled by 1/s (s: true / odometry).
#include <rc/calibration/laser_mount_placement.hpp>

#include <gtest/gtest.h>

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
  cal::PlacementHandEyeOptions o;
  o.translation_sigma_m = 0;
  EXPECT_THROW(cal::estimatePlacementHandEye(makePairs(X, 1.0, 10, true, 0, 0, 3), o), std::invalid_argument);
}

}  // namespace
