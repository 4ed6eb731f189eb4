// Pose graph: known answers on synthetic loops, information conversions, keyframe rules.
#include <rc/mapping/keyframes.hpp>
#include <rc/mapping/pose_graph.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace rc::mapping;

namespace {

Eigen::Isometry3d pose(double x, double y, double z, double yaw, double pitch = 0, double roll = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() << x, y, z;
  return T;
}

// A closed square loop of n poses per side, 1 m apart, turning 90 deg at the corners.
std::vector<Eigen::Isometry3d> squareLoop(int per_side) {
  std::vector<Eigen::Isometry3d> t;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < per_side; ++k) {
      t.push_back(T);
      Eigen::Isometry3d step = pose(1.0, 0, 0, k + 1 == per_side ? M_PI / 2 : 0.0);
      T = T * step;
    }
  }
  return t;
}

double angleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

}  // namespace

TEST(PoseGraph, ExactMeasurementsRecoverTruthFromPerturbedStart) {
  const auto truth = squareLoop(5);
  PoseGraph g;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.05);
  for (size_t i = 0; i < truth.size(); ++i)
    g.setNode(int(i), i == 0 ? truth[0] : truth[i] * pose(n(rng), n(rng), n(rng), n(rng), n(rng), n(rng)));
  for (size_t i = 0; i < truth.size(); ++i) {
    const size_t j = (i + 1) % truth.size();  // the last edge closes the loop
    PoseGraphEdge e;
    e.from = int(i);
    e.to = int(j);
    e.T_from_to = truth[i].inverse() * truth[j];
    e.information = Matrix6d::Identity() * 100.0;
    g.addEdge(e);
  }
  EXPECT_GT(g.chi2(), 1.0);
  const auto s = g.optimize(100);
  EXPECT_LT(g.chi2(), 1e-12);
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_LT((g.node(int(i)).translation() - truth[i].translation()).norm(), 1e-6) << i;
    EXPECT_LT(angleBetween(g.node(int(i)), truth[i]), 1e-6) << i;
  }
  EXPECT_GT(s.iterations, 0);
}

TEST(PoseGraph, LoopClosureRemovesOdometryDrift) {
  // Odometry with a yaw bias of 0.01 rad per step drifts; one loop edge with the true relative
  // pose between the last and the first node, 100x more certain, pulls the end back.
  const auto truth = squareLoop(6);
  const int n = int(truth.size());
  PoseGraph g;
  Eigen::Isometry3d odo = truth[0];
  std::vector<Eigen::Isometry3d> odo_poses{odo};
  g.setNode(0, odo);
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::Isometry3d meas = truth[i].inverse() * truth[i + 1] * pose(0.01, 0, 0, 0.01);
    odo = odo * meas;
    odo_poses.push_back(odo);
    g.setNode(i + 1, odo);
    PoseGraphEdge e;
    e.from = i;
    e.to = i + 1;
    e.T_from_to = meas;
    e.information = Matrix6d::Identity() * 1e2;
    g.addEdge(e);
  }
  const double drift_before = (odo_poses.back().translation() - truth.back().translation()).norm();
  PoseGraphEdge loop;
  loop.from = 0;
  loop.to = n - 1;
  loop.kind = EdgeKind::Loop;
  loop.T_from_to = truth[0].inverse() * truth[n - 1];
  loop.information = Matrix6d::Identity() * 1e4;
  loop.robust_scale = 0;
  g.addEdge(loop);
  g.optimize(100);
  const double drift_after = (g.node(n - 1).translation() - truth.back().translation()).norm();
  EXPECT_GT(drift_before, 0.5);    // 23 steps of 0.01 rad and 1 cm bias on a 24 m loop: 0.84 m
  EXPECT_LT(drift_after, 0.01);    // the strong loop edge pins the end to within 1 cm
  // The correction spreads over the loop: every pose improves on the odometry's worst error.
  double worst_after = 0, worst_before = 0;
  for (int i = 0; i < n; ++i) {
    worst_after = std::max(worst_after, (g.node(i).translation() - truth[i].translation()).norm());
    worst_before = std::max(worst_before, (odo_poses[i].translation() - truth[i].translation()).norm());
  }
  EXPECT_LT(worst_after, 0.25 * worst_before);
}

TEST(PoseGraph, RobustKernelLimitsAWrongLoop) {
  // A chain of exact odometry and one loop edge 1 m off: with the Cauchy kernel the chain stays
  // close to the truth; without it the error is shared out.
  auto run = [](double robust) {
    PoseGraph g;
    const int n = 10;
    for (int i = 0; i < n; ++i) g.setNode(i, pose(0.5 * i, 0, 0, 0));
    for (int i = 0; i + 1 < n; ++i) {
      PoseGraphEdge e;
      e.from = i;
      e.to = i + 1;
      e.T_from_to = pose(0.5, 0, 0, 0);
      e.information = Matrix6d::Identity() * 1e4;
      g.addEdge(e);
    }
    PoseGraphEdge bad;
    bad.from = 0;
    bad.to = n - 1;
    bad.kind = EdgeKind::Loop;
    bad.T_from_to = pose(4.5 + 2.0, 0, 0, 0);
    bad.information = Matrix6d::Identity() * 1e4;
    bad.robust_scale = robust;
    g.addEdge(bad);
    g.optimize(100);
    return std::abs(g.node(n - 1).translation().x() - 4.5);
  };
  EXPECT_NEAR(run(0.0), 1.8, 0.01);  // least squares: the wrong loop moves the end 9/10 of its 2 m error
  EXPECT_LT(run(3.0), 0.01);   // Cauchy: the outlier is down-weighted
}

TEST(PoseGraph, BadEdgesAreRefused) {
  PoseGraph g;
  g.setNode(0, Eigen::Isometry3d::Identity());
  PoseGraphEdge e;
  e.from = 0;
  e.to = 3;
  EXPECT_THROW(g.addEdge(e), std::invalid_argument);
  g.setNode(3, Eigen::Isometry3d::Identity());
  e.information(0, 1) = 5;  // not symmetric
  EXPECT_THROW(g.addEdge(e), std::invalid_argument);
  e.information = Matrix6d::Identity() * NAN;
  EXPECT_THROW(g.addEdge(e), std::invalid_argument);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = NAN;
  EXPECT_THROW(g.setNode(4, bad), std::invalid_argument);
}

TEST(PoseGraph, OdometryCovarianceBecomesInformationInTwistOrder) {
  Vector6d var;
  var << 0.01, 0.04, 1e6, 1e-4, 4e-4, 9e-4;  // x y z roll pitch yaw
  const Matrix6d I = informationFromOdometryCovariance(var.asDiagonal());
  // (rx ry rz tx ty tz) = 1 / (roll pitch yaw x y z)
  EXPECT_NEAR(I(0, 0), 1e4, 1e-6);
  EXPECT_NEAR(I(1, 1), 2500, 1e-6);
  EXPECT_NEAR(I(2, 2), 1111.111111, 1e-3);
  EXPECT_NEAR(I(3, 3), 100, 1e-9);
  EXPECT_NEAR(I(4, 4), 25, 1e-9);
  EXPECT_NEAR(I(5, 5), 1e-6, 1e-12);
  // A zero variance stays finite.
  EXPECT_TRUE(informationFromOdometryCovariance(Matrix6d::Zero()).allFinite());
}

TEST(PoseGraph, AdjointMovesLeftTwistsToRight) {
  // Exp(a) T = T Exp(Ad(T^-1) a): checked to first order with a small twist.
  const Eigen::Isometry3d T = pose(0.7, -1.2, 0.3, 0.8, 0.2, -0.4);
  Vector6d a;
  a << 1e-6, -2e-6, 1.5e-6, 3e-6, 1e-6, -2e-6;
  auto expSep = [](const Vector6d& d) {
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w = d.head<3>();
    if (w.norm() > 0) E.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    E.translation() = d.tail<3>();
    return E;
  };
  const Vector6d b = adjointRotTrans(T.inverse()) * a;
  const Eigen::Isometry3d L = expSep(a) * T, R = T * expSep(b);
  EXPECT_LT((L.matrix() - R.matrix()).norm(), 1e-10);
}

TEST(Keyframes, DistanceAngleAndGapRules) {
  KeyframeRule r;
  r.distance_m = 0.2;
  r.angle_rad = 0.1;
  r.max_gap = 3;
  const Eigen::Isometry3d kf = pose(1, 1, 0, 0.5);
  EXPECT_FALSE(r.isKeyframe(kf, kf * pose(0.19, 0, 0, 0.09), 1));
  EXPECT_TRUE(r.isKeyframe(kf, kf * pose(0.0, 0.21, 0, 0), 1));
  EXPECT_TRUE(r.isKeyframe(kf, kf * pose(0.0, 0, 0, -0.11), 1));
  EXPECT_TRUE(r.isKeyframe(kf, kf * pose(0.0, 0, 0, 0, 0.11), 1));  // pitch counts as a turn
  EXPECT_FALSE(r.isKeyframe(kf, kf, 2));
  EXPECT_TRUE(r.isKeyframe(kf, kf, 3));
  r.distance_m = -1;
  EXPECT_THROW(r.validate(), std::invalid_argument);
}

TEST(Trajectory, ErrorsAgainstTruth) {
  std::vector<Eigen::Isometry3d> truth{pose(0, 0, 0, 0), pose(1, 0, 0, 0), pose(2, 0, 0, 0)};
  std::vector<Eigen::Isometry3d> est{pose(0, 0, 0, 0), pose(1, 0.3, 0, 0), pose(2, 0, 0.4, 0.1)};
  const auto e = trajectoryErrors(est, truth);
  EXPECT_NEAR(e.ate_rmse_m, std::sqrt((0.09 + 0.16) / 3.0), 1e-12);
  EXPECT_NEAR(e.final_drift_m, 0.4, 1e-12);
  EXPECT_NEAR(e.max_rotation_error_deg, 0.1 * 180 / M_PI, 1e-9);
  EXPECT_THROW(trajectoryErrors(est, {}), std::invalid_argument);
}
