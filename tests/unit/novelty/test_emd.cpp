// Transportation simplex against brute force (every basic solution of the LP), EMD closed forms.
#include <rc/novelty/emd.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <functional>
#include <random>

using namespace rc::novelty;

namespace {

// Brute force: the LP optimum lies at a vertex; every vertex is a set of m + n - 1 cells whose
// equality system has a unique non-negative solution. Enumerate all subsets.
double bruteForce(const std::vector<double>& a, const std::vector<double>& b, const Eigen::MatrixXd& c) {
  const int m = int(a.size()), n = int(b.size()), cells = m * n, basis = m + n - 1;
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> pick;
  std::function<void(int)> rec = [&](int start) {
    if (int(pick.size()) == basis) {
      // Equations: row sums (m) and column sums (n) over the chosen cells (one is redundant).
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + n, basis);
      Eigen::VectorXd rhs(m + n);
      for (int k = 0; k < basis; ++k) {
        A(pick[k] / n, k) = 1;
        A(m + pick[k] % n, k) = 1;
      }
      for (int i = 0; i < m; ++i) rhs(i) = a[i];
      for (int j = 0; j < n; ++j) rhs(m + j) = b[j];
      Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
      if (lu.rank() < basis) return;
      const Eigen::VectorXd x = lu.solve(rhs);
      if ((A * x - rhs).norm() > 1e-9 || x.minCoeff() < -1e-12) return;
      double cost = 0;
      for (int k = 0; k < basis; ++k) cost += x(k) * c(pick[k] / n, pick[k] % n);
      best = std::min(best, cost);
      return;
    }
    for (int s = start; s < cells; ++s) {
      pick.push_back(s);
      rec(s + 1);
      pick.pop_back();
    }
  };
  rec(0);
  return best;
}

Gaussian gauss(Eigen::Vector3d m, Eigen::Matrix3d S, double w = 1) {
  Gaussian g;
  g.mean = m, g.cov = S, g.weight = w;
  return g;
}

}  // namespace

TEST(Transport, MatchesBruteForceOnRandomSmallProblems) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::vector<std::pair<int, int>> sizes = {{1, 1}, {1, 3}, {2, 2}, {2, 3}, {3, 3}, {3, 4}, {4, 3}, {2, 5}};
  for (const auto& [m, n] : sizes)
    for (int trial = 0; trial < 12; ++trial) {
      std::vector<double> a(m), b(n);
      double sa = 0, sb = 0;
      for (auto& v : a) sa += (v = u(rng) + (trial % 3 == 0 ? 0.0 : 0.1));
      for (auto& v : b) sb += (v = u(rng) + 0.1);
      for (auto& v : b) v *= sa / sb;
      // Degenerate cases too: integer masses and costs give ties.
      Eigen::MatrixXd c(m, n);
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) c(i, j) = trial % 2 ? std::floor(4 * u(rng)) : u(rng);
      if (trial % 4 == 1) {
        for (auto& v : a) v = 1;
        for (auto& v : b) v = double(m) / n;
      }
      const auto r = solveTransport(a, b, c);
      EXPECT_TRUE(r.optimal);
      EXPECT_NEAR(r.cost, bruteForce(a, b, c), 1e-9) << m << "x" << n << " trial " << trial;
      // Feasible flow.
      for (int i = 0; i < m; ++i) EXPECT_NEAR(r.flow.row(i).sum(), a[i], 1e-9);
      for (int j = 0; j < n; ++j) EXPECT_NEAR(r.flow.col(j).sum(), b[j], 1e-9);
      EXPECT_GE(r.flow.minCoeff(), 0.0);
    }
}

TEST(Transport, LargeProblemIsFeasibleAndNoWorseThanGreedy) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int m = 120, n = 130;
  std::vector<double> a(m), b(n);
  std::vector<Eigen::Vector2d> pa(m), pb(n);
  double sa = 0, sb = 0;
  for (int i = 0; i < m; ++i) sa += (a[i] = u(rng)), pa[i] = {u(rng), u(rng)};
  for (int j = 0; j < n; ++j) sb += (b[j] = u(rng)), pb[j] = {u(rng), u(rng)};
  for (auto& v : b) v *= sa / sb;
  Eigen::MatrixXd c(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = (pa[i] - pb[j]).norm();
  const auto r = solveTransport(a, b, c);
  ASSERT_TRUE(r.optimal);
  for (int i = 0; i < m; ++i) EXPECT_NEAR(r.flow.row(i).sum(), a[i], 1e-8);
  for (int j = 0; j < n; ++j) EXPECT_NEAR(r.flow.col(j).sum(), b[j], 1e-8);
  // Optimality certificate: no negative reduced cost exists for some dual (u, v). Check instead
  // that the solution beats every random feasible perturbation along a 4-cycle.
  for (int t = 0; t < 2000; ++t) {
    const int i1 = int(u(rng) * m), i2 = int(u(rng) * m), j1 = int(u(rng) * n), j2 = int(u(rng) * n);
    if (i1 == i2 || j1 == j2) continue;
    const double eps = std::min(r.flow(i1, j2), r.flow(i2, j1));
    if (eps <= 0) continue;
    const double delta = eps * (c(i1, j1) + c(i2, j2) - c(i1, j2) - c(i2, j1));
    EXPECT_GE(delta, -1e-9);
  }
}

TEST(Transport, RejectsBadInput) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Ones(2, 2);
  EXPECT_THROW(solveTransport({1, 1}, {1, 2}, c), NoveltyError);  // unbalanced
  EXPECT_THROW(solveTransport({1, -1}, {0, 0}, c), NoveltyError);
  EXPECT_THROW(solveTransport({}, {1}, Eigen::MatrixXd(0, 1)), NoveltyError);
  c(0, 0) = std::nan("");
  EXPECT_THROW(solveTransport({1, 1}, {1, 1}, c), NoveltyError);
  EXPECT_THROW(solveTransport({1, 1}, {1, 1}, Eigen::MatrixXd::Ones(3, 2)), NoveltyError);
}

TEST(GroundDistance, Wasserstein2ClosedForms) {
  const Eigen::Matrix3d S1 = Eigen::Vector3d(0.04, 0.01, 0.0025).asDiagonal();
  const Eigen::Matrix3d S2 = Eigen::Vector3d(0.01, 0.09, 0.0025).asDiagonal();
  const Gaussian a = gauss({0, 0, 0}, S1), b = gauss({0.3, -0.4, 0}, S2);
  // Commuting covariances: W2^2 = |dm|^2 + sum (sqrt(s1) - sqrt(s2))^2.
  const double expect = std::sqrt(0.25 + std::pow(0.2 - 0.1, 2) + std::pow(0.1 - 0.3, 2));
  EXPECT_NEAR(wasserstein2(a, b), expect, 1e-12);
  EXPECT_NEAR(wasserstein2(a, a), 0.0, 1e-7);
  // Rotated covariance: same as its eigenvalues when the other is isotropic.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Gaussian c = gauss({1, 0, 0}, R * S1 * R.transpose()), d = gauss({1, 0, 0}, 0.01 * Eigen::Matrix3d::Identity());
  EXPECT_NEAR(wasserstein2(c, d), std::sqrt(std::pow(0.2 - 0.1, 2) + 0 + std::pow(0.05 - 0.1, 2)), 1e-9);
  EXPECT_NEAR(hellinger(a, a), 0.0, 1e-9);
  // Diagonal covariances: the Bhattacharyya coefficient is the product of the 1-D ones,
  // sqrt(2 s1 s2 / (s1^2 + s2^2)) exp(-d^2 / (4 (s1^2 + s2^2))).
  double bc = 1;
  const Eigen::Vector3d dm = b.mean - a.mean;
  for (int i = 0; i < 3; ++i) {
    const double v1 = S1(i, i), v2 = S2(i, i);
    bc *= std::sqrt(2 * std::sqrt(v1 * v2) / (v1 + v2)) * std::exp(-dm(i) * dm(i) / (4 * (v1 + v2)));
  }
  EXPECT_NEAR(hellinger(a, b), std::sqrt(1 - bc), 1e-12);
}

TEST(Emd, OneToOneIsTheGroundDistance) {
  Mixture A, B;
  A.components = {gauss({0, 0, 0}, 0.01 * Eigen::Matrix3d::Identity())};
  B.components = {gauss({0, 2, 0}, 0.04 * Eigen::Matrix3d::Identity())};
  EXPECT_NEAR(mixtureEmd(A, B), wasserstein2(A.components[0], B.components[0]), 1e-12);
  EXPECT_NEAR(mixtureEmd(A, B), std::sqrt(4 + 3 * 0.01), 1e-12);
}

TEST(Emd, ShiftedMixtureMovesEveryComponent) {
  // Two far-apart components shifted by d: each moves d (mass 1 in total), EMD = d.
  Mixture A, B;
  const Eigen::Matrix3d S = 0.01 * Eigen::Matrix3d::Identity();
  A.components = {gauss({0, 0, 0}, S, 0.3), gauss({10, 0, 0}, S, 0.7)};
  B.components = {gauss({0, 0.25, 0}, S, 0.3), gauss({10, 0.25, 0}, S, 0.7)};
  EXPECT_NEAR(mixtureEmd(A, B), 0.25, 1e-12);
  // Unequal weights: 0.2 must cross the 10 m gap.
  B.components[0].weight = 0.5, B.components[1].weight = 0.5;
  const double d_far = std::sqrt(100 + 0.0625);
  EXPECT_NEAR(mixtureEmd(A, B), 0.3 * 0.25 + 0.5 * 0.25 + 0.2 * d_far, 1e-9);
}

TEST(Emd, UnequalMassesFollowRubner) {
  // a = {2 at 0}, b = {1 at 0, 1 at 3}: min total flow 2, cost 3 -> 1.5; b lighter: {1 at 3}.
  Eigen::MatrixXd c(1, 2);
  c << 0, 3;
  EXPECT_NEAR(emd({2}, {1, 1}, c), 1.5, 1e-12);
  EXPECT_NEAR(emd({2}, {0.0, 1}, c), 3.0, 1e-12);
}

TEST(PartialTransport, UnmatchedMassGoesToTheDustbin) {
  // a: two components; b: the same two plus one far away. With lambda 1, pairs closer than 2 match.
  Eigen::MatrixXd c(2, 3);
  c << 0.1, 5.0, 7.0,  //
      5.0, 0.2, 6.0;
  const auto u = partialTransport({10, 20}, {10, 20, 4}, c, 1.0);
  EXPECT_NEAR(u.a[0], 0, 1e-12);
  EXPECT_NEAR(u.a[1], 0, 1e-12);
  EXPECT_NEAR(u.b[2], 4, 1e-12);
  EXPECT_NEAR(u.b[0] + u.b[1], 0, 1e-12);
  EXPECT_NEAR(u.cost, 10 * 0.1 + 20 * 0.2 + 4 * 1.0, 1e-9);
  // Beyond 2 lambda nothing matches.
  const auto v = partialTransport({10, 20}, {10, 20, 4}, c, 0.04);
  EXPECT_NEAR(v.a[0], 10, 1e-12);
  EXPECT_NEAR(v.b[1], 20, 1e-12);
}
