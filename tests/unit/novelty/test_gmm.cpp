// EM recovers a known mixture; BIC picks its size; the same seed gives the same result.
#include <rc/novelty/gmm.hpp>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

using namespace rc::novelty;

namespace {

Mixture truth() {
  Mixture m;
  Gaussian a, b, c;
  a.weight = 0.5, a.mean = {0, 0, 0};
  a.cov << 0.04, 0.01, 0, 0.01, 0.02, 0, 0, 0, 0.01;
  b.weight = 0.3, b.mean = {1.5, 0.5, 0.2};
  b.cov = Eigen::Vector3d(0.01, 0.03, 0.005).asDiagonal();
  c.weight = 0.2, c.mean = {-0.5, 1.5, 1.0};
  c.cov = 0.02 * Eigen::Matrix3d::Identity();
  c.cov(0, 2) = c.cov(2, 0) = -0.008;
  m.components = {a, b, c};
  return m;
}

std::vector<Eigen::Vector3d> sample(const Mixture& m, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> x;
  for (int i = 0; i < n; ++i) {
    double r = u(rng), acc = 0;
    size_t k = 0;
    for (; k + 1 < m.size(); ++k)
      if ((acc += m.components[k].weight) >= r) break;
    const Eigen::Matrix3d L = m.components[k].cov.llt().matrixL();
    x.push_back(m.components[k].mean + L * Eigen::Vector3d(g(rng), g(rng), g(rng)));
  }
  return x;
}

}  // namespace

TEST(Em, RecoversAKnownMixture) {
  const Mixture t = truth();
  const auto x = sample(t, 20000, 11);
  EmSettings s;
  s.max_iterations = 300;
  s.tolerance = 1e-8;
  s.min_variance = 1e-9;
  const EmResult r = fitEm(x, {}, 3, nullptr, s);
  ASSERT_EQ(r.mixture.size(), 3u);
  for (const auto& g : t.components) {
    // The fitted component nearest to each true mean.
    const Gaussian* best = nullptr;
    for (const auto& f : r.mixture.components)
      if (!best || (f.mean - g.mean).norm() < (best->mean - g.mean).norm()) best = &f;
    // Tolerances: a few standard errors at n = 20000 (sd/sqrt(n w) ~ 0.002 m for the means).
    EXPECT_NEAR(best->weight, g.weight, 0.01);
    EXPECT_LT((best->mean - g.mean).norm(), 0.01);
    EXPECT_LT((best->cov - g.cov).norm(), 0.1 * g.cov.norm());
  }
}

TEST(Em, WeightedPointsEqualRepeatedPoints) {
  const auto x = sample(truth(), 600, 5);
  std::vector<Eigen::Vector3d> rep;
  std::vector<double> w;
  for (size_t i = 0; i < x.size(); ++i) {
    const int k = 1 + int(i % 3);
    w.push_back(k);
    for (int j = 0; j < k; ++j) rep.push_back(x[i]);
  }
  EmSettings s;
  s.max_iterations = 20;
  s.tolerance = 0;
  const EmResult init = fitEm(x, {}, 3, nullptr, s);
  const EmResult a = fitEm(x, w, 3, &init.mixture, s);
  const EmResult b = fitEm(rep, {}, 3, &init.mixture, s);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.mixture.components[k].weight, b.mixture.components[k].weight, 1e-9);
    EXPECT_LT((a.mixture.components[k].mean - b.mixture.components[k].mean).norm(), 1e-9);
  }
}

TEST(Em, BicChoosesTheTrueNumberOfComponents) {
  const auto x = sample(truth(), 4000, 3);
  int best_k = 0;
  double best = 1e300;
  for (int k = 1; k <= 6; ++k) {
    EmSettings s;
    s.max_iterations = 200;
    s.seed = 100 + k;
    const double bic = fitEm(x, {}, k, nullptr, s).bic;
    if (bic < best) best = bic, best_k = k;
  }
  EXPECT_EQ(best_k, 3);
}

TEST(Em, DeterministicForASeed) {
  const auto x = sample(truth(), 5000, 9);
  EmSettings s;
  s.seed = 42;
  const EmResult a = fitEm(x, {}, 4, nullptr, s), b = fitEm(x, {}, 4, nullptr, s);
  ASSERT_EQ(a.mixture.size(), b.mixture.size());
  for (size_t k = 0; k < a.mixture.size(); ++k) {
    EXPECT_EQ(a.mixture.components[k].weight, b.mixture.components[k].weight);
    EXPECT_EQ(a.mixture.components[k].mean, b.mixture.components[k].mean);
  }
  EXPECT_EQ(a.log_likelihood, b.log_likelihood);
}

TEST(Em, RejectsBadInput) {
  std::vector<Eigen::Vector3d> x(10, Eigen::Vector3d::Zero());
  EXPECT_THROW(fitEm(x, {}, 6, nullptr, {}), NoveltyError);
  EXPECT_THROW(fitEm(x, std::vector<double>(3, 1.0), 2, nullptr, {}), NoveltyError);
  x[0].x() = std::nan("");
  EXPECT_THROW(fitEm(x, {}, 2, nullptr, {}), NoveltyError);
}

TEST(Pyramid, LevelsAggregateMassAndCentroids) {
  // A 1 m x 1 m plane sampled every 1 cm: at h0 = 0.1 m there are 100 voxels of 100 points; the
  // next level (0.2 m) has 25 voxels of mass 4.
  Points p;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) p.emplace_back(0.005f + 0.01f * i, 0.005f + 0.01f * j, 0.05f);
  const VoxelPyramid pyr = buildPyramid(p, 0.1, 3);
  ASSERT_EQ(pyr.levels[0].size(), 100u);
  ASSERT_EQ(pyr.levels[1].size(), 25u);
  for (size_t v = 0; v < 25; ++v) {
    EXPECT_DOUBLE_EQ(pyr.levels[1].mass[v], 4.0);
    EXPECT_EQ(pyr.levels[1].count[v], 400);
  }
  EXPECT_NEAR(pyr.levels[0].centroid[0].x(), 0.05, 1e-6);
  EXPECT_NEAR(pyr.levels[0].covariance[0](0, 0), (0.01 * 0.01) * (100 - 1) / 12.0, 1e-7);
  EXPECT_EQ(pyr.ancestor(pyr.voxelOfPoint(0), 2), pyr.ancestor(pyr.voxelOfPoint(101), 2));
  EXPECT_THROW(buildPyramid(p, 0.0, 2), NoveltyError);
}
