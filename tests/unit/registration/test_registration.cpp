#include <rc/io/cloud.hpp>
#include <rc/registration/registration.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace rc::reg;

namespace {

// Points sampled on an axis-aligned box's faces (inside view), spacing h, noise sigma.
void addBox(PointCloud& c, Eigen::Vector3d lo, Eigen::Vector3d hi, double h, std::mt19937& rng, double sigma,
            bool skip_x_ends = false) {
  std::normal_distribution<double> nd(0, sigma);
  for (int axis = 0; axis < 3; ++axis) {
    if (skip_x_ends && axis == 0) continue;
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side)
      for (double u = lo[a]; u <= hi[a]; u += h)
        for (double v = lo[b]; v <= hi[b]; v += h) {
          Eigen::Vector3d p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[a] = u, p[b] = v;
          p += Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
          c.points.push_back(p.cast<float>());
        }
  }
}

// A room with furniture: well constrained in all six directions.
PointCloud room(std::mt19937& rng, double sigma = 0.002) {
  PointCloud c;
  addBox(c, {-3, -2, 0}, {3, 2, 2.5}, 0.08, rng, sigma);
  addBox(c, {0.5, 0.3, 0}, {1.3, 1.1, 0.8}, 0.05, rng, sigma);
  addBox(c, {-2, -1.5, 0}, {-1.4, -0.6, 1.4}, 0.05, rng, sigma);
  addBox(c, {-0.5, 1.2, 0.6}, {0.4, 1.9, 1.1}, 0.05, rng, sigma);
  return c;
}

Eigen::Isometry3d pose(double x, double y, double z, double yaw_deg, double pitch_deg = 0, double roll_deg = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// Corridor along x without ends: floor, ceiling and two walls; temperature 20 degC with a hot
// Gaussian spot (45 degC) on the north wall at x = 0.
PointCloud corridor(std::mt19937& rng, double half_len, bool hot, double sigma_t = 0.05) {
  PointCloud c;
  addBox(c, {-half_len, -1, 0}, {half_len, 1, 2.5}, 0.04, rng, 0.002, true);
  std::normal_distribution<double> nt(0, sigma_t);
  for (auto& p : c.points) {
    double h = 20;
    if (hot && p.y() > 0.99) {
      const double dx = p.x() / 0.12, dz = (p.z() - 1.0) / 0.15;
      h += 25 * std::exp(-0.5 * (dx * dx + dz * dz));
    }
    c.temperature.push_back(float(h + nt(rng)));
  }
  return c;
}

// A moved copy observed from elsewhere: the source is T_true^-1 applied to the target's points.
PointCloud moved(const PointCloud& target, const Eigen::Isometry3d& T_target_source) {
  return transformed(target, T_target_source.inverse());
}

}  // namespace

TEST(Registration, KernelsAndUmeyama) {
  RobustKernel h{Kernel::Huber, 0.1};
  EXPECT_DOUBLE_EQ(h.weight(0.05), 1.0);
  EXPECT_DOUBLE_EQ(h.weight(0.2), 0.5);
  RobustKernel t{Kernel::Tukey, 0.1};
  EXPECT_DOUBLE_EQ(t.weight(0.2), 0.0);
  EXPECT_NEAR(t.weight(0.05), std::pow(1 - 0.25, 2), 1e-12);
  RobustKernel c{Kernel::Cauchy, 0.1};
  EXPECT_DOUBLE_EQ(c.weight(0.1), 0.5);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> a, b;
  const Eigen::Isometry3d T = pose(0.3, -0.2, 0.1, 25, 5, -7);
  for (int i = 0; i < 50; ++i) {
    a.emplace_back(u(rng), u(rng), u(rng));
    b.push_back(T * a.back());
  }
  const Eigen::Isometry3d E = umeyama(a, b);
  EXPECT_LT((E.matrix() - T.matrix()).norm(), 1e-9);
}

TEST(Registration, KdTreeMatchesBruteForce) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<Eigen::Vector3f> pts(3000);
  std::vector<float> w(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) pts[i] = {u(rng), u(rng), u(rng)}, w[i] = u(rng);
  KdTree t3(pts), t4(pts, w);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng));
    const float pw = u(rng);
    int best = -1, best4 = -1;
    float bd = 1e9, bd4 = 1e9;
    for (size_t i = 0; i < pts.size(); ++i) {
      const float d = (pts[i] - p).squaredNorm();
      if (d < bd) bd = d, best = int(i);
      const float d4 = d + (w[i] - pw) * (w[i] - pw);
      if (d4 < bd4) bd4 = d4, best4 = int(i);
    }
    float d = 0;
    EXPECT_EQ(t3.nearest(p, 1e9f, &d), best);
    EXPECT_FLOAT_EQ(d, bd);
    EXPECT_EQ(t4.nearest4(p, pw, 1e9f), best4);
    EXPECT_EQ(t3.nearest(p, bd * 0.99f), -1);  // radius limit honoured
    int idx[5];
    float dd[5];
    ASSERT_EQ(t3.knn(p, 5, idx, dd), 5);
    EXPECT_EQ(idx[0], best);
    for (int k = 1; k < 5; ++k) EXPECT_LE(dd[k - 1], dd[k]);
  }
}

TEST(Registration, VoxelKeepsMeansOfValidTemperatureAndColour) {
  PointCloud c;
  c.points = {{0.01f, 0.01f, 0.01f}, {0.03f, 0.03f, 0.03f}, {0.02f, 0.02f, 0.02f}, {0.51f, 0.01f, 0.01f}};
  c.temperature = {20, 30, NAN, 40};
  c.colour = {{0, 0, 0}, {100, 50, 30}, {200, 100, 60}, {9, 9, 9}};
  const PointCloud v = voxelDownsample(c, 0.1);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_NEAR(v.points[0].x(), 0.02, 1e-6);
  EXPECT_NEAR(v.temperature[0], 25, 1e-5);  // NaN ignored
  EXPECT_NEAR(v.colour[0].x(), 100, 1e-4);
  EXPECT_NEAR(v.temperature[1], 40, 1e-5);
  EXPECT_THROW(voxelDownsample(c, 0), RegistrationError);
}

TEST(Registration, NormalsOfAPlane) {
  PointCloud c;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) c.points.emplace_back(0.05f * i, 0.05f * j, 0.1f * 0.05f * i + 2.0f);
  estimateNormals(c, 10, 2);
  const Eigen::Vector3f n = Eigen::Vector3f(-0.1f, 0, 1).normalized();
  for (auto& m : c.normals) EXPECT_GT(std::abs(m.dot(n)), 0.9999);
  EXPECT_LT(c.normals[0].dot(n), 0);  // oriented towards the viewpoint at the origin (below)
}

class Methods : public ::testing::TestWithParam<Method> {};

TEST_P(Methods, RecoversAKnownRigidTransform) {
  std::mt19937 rng(3);
  PointCloud target = room(rng);
  for (auto& p : target.points) target.temperature.push_back(20 + 0.5f * p.x());  // a mild gradient
  const Eigen::Isometry3d T = pose(0.12, -0.08, 0.03, 6, 1.5, -1);
  const PointCloud source = moved(target, T);
  Params p;
  p.method = GetParam();
  p.rejection.max_distance = 0.5;
  p.convergence.max_iterations = 100;
  p.convergence.translation_eps = 1e-6;
  p.convergence.rotation_eps = 1e-6;
  const Result r = registerClouds(source, target, p);
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_LT(translationError(r.T_target_source, T.matrix()), 1e-3) << methodName(p.method);
  EXPECT_LT(rotationErrorDeg(r.T_target_source, T.matrix()), 0.02) << methodName(p.method);
  EXPECT_GT(r.fitness, 0.97);
  EXPECT_LT(r.inlier_rmse, 0.006);
  EXPECT_FALSE(r.degeneracy.degenerate) << r.degeneracy.describe();
}

INSTANTIATE_TEST_SUITE_P(All, Methods, ::testing::Values(Method::PointToPoint, Method::PointToPlane, Method::Thermo, Method::Gicp));

// Each method with its defaults from a pose 0.3 m and 8 deg off (the default first gate is 1 m).
TEST_P(Methods, RecoversAKnownTransformWithDefaults) {
  std::mt19937 rng(13);
  PointCloud target = room(rng, 0.003);
  for (auto& p : target.points) target.temperature.push_back(20 + 0.5f * p.x());
  const Eigen::Isometry3d T = pose(0.25, 0.15, -0.05, 8, -2, 1);
  const PointCloud source = moved(target, T);
  Params p;
  p.method = GetParam();
  const Result r = registerClouds(source, target, p);
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_LT(translationError(r.T_target_source, T.matrix()), 1e-3) << methodName(p.method);
  EXPECT_LT(rotationErrorDeg(r.T_target_source, T.matrix()), 0.02) << methodName(p.method);
}

// GICP's covariances on a plane: eigenvalues (epsilon, 1, 1) with the small one along the normal,
// and the normals filled from the same pass.
TEST(Registration, GicpCovariancesOfAPlane) {
  PointCloud c;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) c.points.emplace_back(0.05f * i, 0.05f * j, 0.1f * 0.05f * i + 2.0f);
  estimateCovariances(c, 20, 2, 1e-3);
  ASSERT_TRUE(c.hasCovariances());
  ASSERT_TRUE(c.hasNormals());
  const Eigen::Vector3f n = Eigen::Vector3f(-0.1f, 0, 1).normalized();
  const Eigen::Vector3f u = Eigen::Vector3f(1, 0, 0.1f).normalized();
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Matrix3f& C = c.covariances[i];
    EXPECT_NEAR(n.dot(C * n), 1e-3, 1e-4);
    EXPECT_NEAR(u.dot(C * u), 1.0, 1e-4);
    EXPECT_NEAR(C.trace(), 2.001, 1e-4);
    EXPECT_GT(std::abs(c.normals[i].dot(n)), 0.9999);
  }
  // A rigid motion rotates them: C' = R C R^T.
  const Eigen::Isometry3d T = pose(1, 2, 3, 30, 10, -5);
  const PointCloud m = transformed(c, T);
  const Eigen::Matrix3f R = T.linear().cast<float>();
  EXPECT_LT((m.covariances[7] - R * c.covariances[7] * R.transpose()).norm(), 1e-5);
  // Voxel down-sampling drops them (they belong to one density).
  EXPECT_FALSE(voxelDownsample(c, 0.1).hasCovariances());
  PointCloud bad = c;
  bad.covariances.resize(3);
  EXPECT_THROW(bad.validate(), RegistrationError);
  EXPECT_THROW(estimateCovariances(c, 2), RegistrationError);
  EXPECT_THROW(estimateCovariances(c, 20, 1, 0.0), RegistrationError);
}

// GICP on a pair sampled differently (two noisy samplings of the same room, on other grids).
TEST(Registration, GicpOnDifferentSamplings) {
  std::mt19937 rng(14);
  const PointCloud target = room(rng, 0.004);
  const Eigen::Isometry3d T = pose(0.2, -0.1, 0.04, -6, 1, 2);
  // The same surfaces on other grids (0.07 m walls, 0.04 m furniture): no point repeats.
  std::mt19937 rng2(15);
  PointCloud other;
  addBox(other, {-3, -2, 0}, {3, 2, 2.5}, 0.07, rng2, 0.004);
  addBox(other, {0.5, 0.3, 0}, {1.3, 1.1, 0.8}, 0.04, rng2, 0.004);
  addBox(other, {-2, -1.5, 0}, {-1.4, -0.6, 1.4}, 0.04, rng2, 0.004);
  addBox(other, {-0.5, 1.2, 0.6}, {0.4, 1.9, 1.1}, 0.04, rng2, 0.004);
  const PointCloud source = moved(other, T);
  Params p;
  p.method = Method::Gicp;
  const Result g = registerClouds(source, target, p);
  EXPECT_TRUE(g.converged) << g.stop_reason;
  EXPECT_LT(translationError(g.T_target_source, T.matrix()), 3e-3);
  EXPECT_LT(rotationErrorDeg(g.T_target_source, T.matrix()), 0.05);
  // Covariances given with the clouds are used as they are (the same answer).
  PointCloud s2 = source, t2 = target;
  estimateCovariances(s2, p.gicp.k, 1, p.gicp.epsilon);
  estimateCovariances(t2, p.gicp.k, 1, p.gicp.epsilon);
  s2.normals.clear();  // (source normals would switch on the normal-angle test)
  t2.normals.clear();  // the target's are then estimated for the report
  const Result g2 = registerClouds(s2, t2, p);
  EXPECT_LT((g2.T_target_source - g.T_target_source).norm(), 1e-9);
  EXPECT_TRUE(g2.converged);
}

// The adaptive gate: from max_distance it shrinks to the floor (3 x the target's point spacing) on
// a clean pair, honours a given floor, stays put when fixed, and never rises above max_distance.
// Plain point-to-plane (no normal-agreement weighting, whose floor is GICP's 1 m).
TEST(Registration, AdaptiveGateShrinksToTheResiduals) {
  std::mt19937 rng(16);
  PointCloud target;
  addBox(target, {-3, -2, 0}, {3, 2, 2.5}, 0.05, rng, 0.001);
  addBox(target, {0.5, 0.3, 0}, {1.3, 1.1, 0.8}, 0.05, rng, 0.001);
  const Eigen::Isometry3d T = pose(0.1, 0.05, 0, 3);
  const PointCloud source = moved(target, T);
  Params p;
  p.rejection.max_distance = 1.0;
  p.plane.agreement_epsilon = 0;
  const Result a = registerClouds(source, target, p);
  EXPECT_TRUE(a.converged);
  // Grid spacing 0.05 m (noise 1 mm): the median nearest neighbour is 0.05 m, floor 0.15 m.
  EXPECT_NEAR(a.final_gate_m, 0.15, 0.01);
  EXPECT_LT(translationError(a.T_target_source, T.matrix()), 1e-3);
  p.rejection.min_distance = 0.08;
  const Result b = registerClouds(source, target, p);
  EXPECT_NEAR(b.final_gate_m, 0.08, 1e-9);  // a clean pair: 3 sigmas of mm residuals are below it
  p.rejection.adaptive = false;
  const Result c = registerClouds(source, target, p);
  EXPECT_DOUBLE_EQ(c.final_gate_m, 1.0);
  p.rejection.adaptive = true;
  p.rejection.min_distance = 5.0;  // a floor above the first gate: the first gate holds
  const Result d = registerClouds(source, target, p);
  EXPECT_DOUBLE_EQ(d.final_gate_m, 1.0);
}

// Outliers: the source carries clutter the target does not have (25 % of its points, 0.1 to 0.5 m
// in front of one wall). With a fixed 0.5 m gate and no kernel they pull plain point-to-plane; its
// defaults (adaptive gate, Cauchy kernel), point-to-plane weighted by normal agreement (the
// default) and GICP land within 1 cm and 0.1 deg, the last two with the fixed gate too.
TEST(Registration, DefaultsShedOutliersAFixedGatePullsOn) {
  std::mt19937 rng(17);
  const PointCloud target = room(rng, 0.003);
  const Eigen::Isometry3d T = pose(0.15, -0.1, 0.02, 4);
  PointCloud source = moved(target, T);
  std::uniform_real_distribution<double> u(0, 1);
  const size_t n0 = source.size();
  // Clutter on one side only (towards +x of the target room), so its pull does not cancel out.
  for (size_t i = 0; i < n0 / 4; ++i) {
    const Eigen::Vector3d q(2.9 - 0.1 - 0.4 * u(rng), -1.8 + 3.6 * u(rng), 0.2 + 2.0 * u(rng));
    source.points.push_back((T.inverse() * q).cast<float>());
  }
  for (int c = 0; c < 3; ++c) {
    const Method m = c == 2 ? Method::Gicp : Method::PointToPlane;
    const bool plain = c == 0;
    const std::string name = plain ? "plain p2plane" : methodName(m);
    Params fixed;
    fixed.method = m;
    if (plain) fixed.plane.agreement_epsilon = 0;
    fixed.rejection.max_distance = 0.5;
    fixed.rejection.adaptive = false;
    fixed.kernel.type = Kernel::None;
    const Result bad = registerClouds(source, target, fixed);
    Params def;
    def.method = m;
    if (plain) def.plane.agreement_epsilon = 0;
    const Result good = registerClouds(source, target, def);
    const double e_bad = translationError(bad.T_target_source, T.matrix()), e_good = translationError(good.T_target_source, T.matrix());
    std::printf("%s: fixed gate %.2f mm %.3f deg, defaults %.2f mm %.3f deg\n", name.c_str(), 1e3 * e_bad,
                rotationErrorDeg(bad.T_target_source, T.matrix()), 1e3 * e_good, rotationErrorDeg(good.T_target_source, T.matrix()));
    EXPECT_LT(e_good, 0.01) << name;
    EXPECT_LT(rotationErrorDeg(good.T_target_source, T.matrix()), 0.1) << name;
    // Plain point-to-plane: 0.21 m with the fixed gate, 1 mm with the defaults. GICP's covariances
    // and the normal-agreement weights already discount the clutter (the clutter's normals do not
    // match the wall's): 3.5-3.6 mm with the fixed gate, 5-5.6 mm with defaults, within 1 cm.
    if (plain) EXPECT_GT(e_bad, 0.05);
    else EXPECT_LT(e_bad, 0.01) << name;
  }
}

// The voxel chosen from the data: the smallest of the ladder that fits the point budget.
TEST(Registration, ChooseVoxelIsTheSmallestThatFits) {
  std::mt19937 rng(18);
  const PointCloud c = room(rng);  // ~16k points
  AutoVoxel rule;
  rule.max_points = 4000;
  const double v = chooseVoxel(c, rule);
  ASSERT_GT(v, 0);
  EXPECT_LE(voxelDownsample(c, v).size(), rule.max_points);
  EXPECT_EQ(countVoxels(c, v), voxelDownsample(c, v).size());
  EXPECT_GT(countVoxels(c, v / std::exp2(0.25)), rule.max_points);  // one step finer does not fit
  const double k = 4 * std::log2(v / rule.voxel_min_m);
  EXPECT_NEAR(k, std::round(k), 1e-9);  // on the ladder 0.01 m x 2^(k/4)
  rule.max_points = c.size();
  EXPECT_EQ(chooseVoxel(c, rule), 0.0);  // small enough: no down-sampling
  rule.max_points = 0;
  EXPECT_THROW(chooseVoxel(c, rule), RegistrationError);
}

TEST(Registration, DeterministicForAThreadCount) {
  std::mt19937 rng(4);
  const PointCloud target = room(rng, 0.005);
  const PointCloud source = moved(target, pose(0.1, 0.05, 0, 4));
  Params p;
  p.threads = 2;
  const Result a = registerClouds(source, target, p), b = registerClouds(source, target, p);
  EXPECT_EQ(a.T_target_source, b.T_target_source);  // bit for bit
  EXPECT_EQ(a.iterations, b.iterations);
  p.threads = 1;
  const Result c = registerClouds(source, target, p);
  EXPECT_LT((a.T_target_source - c.T_target_source).norm(), 1e-6);
}

TEST(Registration, CorridorIsFlaggedDegenerateAlongItsAxis) {
  std::mt19937 rng(5);
  const PointCloud target = corridor(rng, 4, false);
  const Eigen::Isometry3d T = pose(-0.2, 0.0, 0, 3);
  const PointCloud source = moved(target, T);
  Params p;
  p.method = Method::PointToPlane;
  const Result r = registerClouds(source, target, p);
  ASSERT_TRUE(r.degeneracy.degenerate) << r.degeneracy.describe();
  ASSERT_EQ(r.degeneracy.directions.size(), 1u) << r.degeneracy.describe();
  const auto& d = r.degeneracy.directions[0];
  EXPECT_TRUE(d.is_translation);
  EXPECT_GT(std::abs(d.translation.x()), 0.99);
  // Other directions are solved: yaw and y recovered; x stays at the initial guess (no prior).
  EXPECT_LT(rotationErrorDeg(r.T_target_source, T.matrix()), 0.05);
  EXPECT_NEAR(r.T_target_source(1, 3), T.translation().y(), 0.003);
  EXPECT_NEAR(r.T_target_source(0, 3), 0.0, 0.01);
  // A room is not degenerate.
  const PointCloud rm = room(rng);
  const Result q = registerClouds(moved(rm, pose(0.05, 0, 0, 2)), rm, p);
  EXPECT_FALSE(q.degeneracy.degenerate) << q.degeneracy.describe();
}

TEST(Registration, PriorFixesTheDegenerateDirection) {
  std::mt19937 rng(6);
  const PointCloud target = corridor(rng, 4, false);
  const Eigen::Isometry3d T = pose(-0.2, 0.05, 0, 3);
  const PointCloud source = moved(target, T);
  Params p;
  p.method = Method::PointToPlane;
  p.prior.enabled = true;
  p.prior.T_target_source = pose(-0.19, 0.0, 0, 0);  // odometry: good along x, poor in y/yaw
  p.prior.information = Matrix6d::Identity() * 10;
  const Result r = registerClouds(source, target, p);
  EXPECT_NEAR(r.T_target_source(0, 3), -0.19, 0.01);  // from the prior
  EXPECT_NEAR(r.T_target_source(1, 3), 0.05, 0.005);  // from geometry
}

TEST(Registration, ThermoBeatsGeometryOnAPlanarCaseWithAHotSpot) {
  std::mt19937 rng(7);
  const PointCloud target = corridor(rng, 3, true);
  const Eigen::Isometry3d T = pose(-0.2, 0.0, 0, 5);
  PointCloud source = moved(target, T);
  Params p;
  p.rejection.max_distance = 0.5;
  p.convergence.max_iterations = 80;
  p.method = Method::PointToPoint;
  const Result icp = registerClouds(source, target, p);
  p.method = Method::Thermo;
  const Result th = registerClouds(source, target, p);
  const double e_icp = translationError(icp.T_target_source, T.matrix());
  const double e_th = translationError(th.T_target_source, T.matrix());
  EXPECT_GT(e_icp, 0.1);
  EXPECT_LT(e_th, 0.01) << th.iterations << " " << th.stop_reason;
  EXPECT_LT(rotationErrorDeg(th.T_target_source, T.matrix()), 0.1);
  EXPECT_GT(th.K, 0);
  EXPECT_TRUE(icp.degeneracy.degenerate);
}

TEST(Registration, BadInputIsATypedError) {
  PointCloud empty, few;
  few.points = {{0, 0, 0}, {1, 0, 0}};
  std::mt19937 rng(8);
  const PointCloud ok = room(rng);
  Params p;
  EXPECT_THROW(registerClouds(empty, ok, p), RegistrationError);
  EXPECT_THROW(registerClouds(ok, few, p), RegistrationError);
  PointCloud bad = ok;
  bad.normals.resize(3);
  EXPECT_THROW(registerClouds(bad, ok, p), RegistrationError);
  PointCloud nan = ok;
  nan.points[5].x() = NAN;
  EXPECT_THROW(registerClouds(nan, ok, p), RegistrationError);
  p.rejection.max_distance = 0;
  EXPECT_THROW(registerClouds(ok, ok, p), RegistrationError);
  EXPECT_THROW(methodFromName("ndt"), RegistrationError);
  EXPECT_EQ(methodFromName("gicp"), Method::Gicp);
  EXPECT_EQ(methodName(Method::Gicp), "gicp");
}

TEST(Registration, ImportsFusedSweepValidity) {
  rc::io::Cloud c;
  c.x = {1, 2, 3, NAN};
  c.y = {0, 0, 0, 0};
  c.z = {0, 0, 0, 0};
  c.property("temperature") = {20, 21, 22, 23};
  c.property("flags") = {2, 0, 2, 2};
  c.property("glancing") = {0.1f, 0.1f, 1.2f, 0.1f};
  const PointCloud pc = fromIoCloud(c);
  ASSERT_EQ(pc.size(), 3u);  // NaN point dropped
  EXPECT_TRUE(pc.temperatureValid(0));
  EXPECT_FALSE(pc.temperatureValid(1));  // flag unset
  EXPECT_FALSE(pc.temperatureValid(2));  // glancing > 45 deg
  rc::io::Cloud d;
  d.x = {1};
  d.y = {0};
  d.z = {0};
  d.property("intensity") = {7};
  EXPECT_FALSE(fromIoCloud(d).hasTemperature());
  ImportOptions o;
  o.temperature_from_intensity = true;
  EXPECT_FLOAT_EQ(fromIoCloud(d, o).temperature[0], 7);
}
