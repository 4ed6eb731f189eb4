// EM recovers a known mixture; BIC picks its size; the same seed gives the same result.
#include <rc/novelty/gmm.hpp>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Cholesky>
#include <cmath>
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

namespace {

// Plain EM, every component evaluated at every point (the reference for the library's screened
// E step): `iterations` E and M steps from `m`.
Mixture denseEm(const std::vector<Eigen::Vector3d>& x, Mixture m, int iterations, double min_var) {
  const size_t k = m.size();
  for (int it = 0; it < iterations; ++it) {
    std::vector<double> n(k, 0.0);
    std::vector<Eigen::Vector3d> s1(k, Eigen::Vector3d::Zero());
    std::vector<Eigen::Matrix3d> s2(k, Eigen::Matrix3d::Zero());
    std::vector<double> lp(k);
    for (const auto& p : x) {
      double mx = -INFINITY;
      for (size_t j = 0; j < k; ++j) mx = std::max(mx, lp[j] = std::log(m.components[j].weight) + logGaussian(m.components[j], p));
      double sum = 0;
      for (size_t j = 0; j < k; ++j) sum += lp[j] = std::exp(lp[j] - mx);
      for (size_t j = 0; j < k; ++j) {
        const double r = lp[j] / sum;
        n[j] += r, s1[j] += r * p, s2[j] += r * p * p.transpose();
      }
    }
    double total = 0;
    for (double v : n) total += v;
    for (size_t j = 0; j < k; ++j) {
      auto& g = m.components[j];
      g.mean = s1[j] / n[j];
      g.cov = s2[j] / n[j] - g.mean * g.mean.transpose();
      g.cov.diagonal().array() += min_var;
      g.weight = n[j] / total;
    }
  }
  return m;
}

void expectSameMixture(const Mixture& a, const Mixture& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t j = 0; j < a.size(); ++j) {
    EXPECT_NEAR(a.components[j].weight, b.components[j].weight, tol) << j;
    EXPECT_LT((a.components[j].mean - b.components[j].mean).norm(), tol) << j;
    EXPECT_LT((a.components[j].cov - b.components[j].cov).norm(), tol * b.components[j].cov.norm()) << j;
  }
}

}  // namespace

TEST(Em, ScreenedEStepEqualsTheDenseOne) {
  // Overlapping components, and small clusters 3-5 m away (far in Mahalanobis terms): the screen
  // must keep every component that carries responsibility. Tolerances: the library drops
  // responsibilities below 1e-12 and takes moments about the old means; 20 components.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-1, 1);
  Mixture init;
  for (int j = 0; j < 20; ++j) {
    Gaussian c;
    c.weight = 1.0 / 20;
    c.mean = Eigen::Vector3d(u(rng), u(rng), 0.2 * u(rng));
    c.cov = Eigen::Vector3d(0.02 + 0.01 * u(rng), 0.02 + 0.01 * u(rng), 0.0005).asDiagonal();
    init.components.push_back(c);
  }
  std::vector<Eigen::Vector3d> x = sample(init, 6000, 12);
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d centre(3 + c, -4 + c, 1);
    for (int i = 0; i < 20; ++i) x.push_back(centre + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
  }
  EmSettings s;
  s.max_iterations = 6;
  s.tolerance = 0;
  const EmResult r = fitEm(x, {}, 0, &init, s);
  ASSERT_EQ(r.iterations, 6);
  expectSameMixture(r.mixture, denseEm(x, init, 6, s.min_variance), 1e-8);
}

TEST(Em, ScreenedEStepFallsBackFarFromTheOrigin) {
  // A point 10 km away makes the single-precision screen's error bound useless: the E step must
  // then evaluate every component, and still equal the dense one.
  std::vector<Eigen::Vector3d> x = sample(truth(), 3000, 13);
  x.push_back(Eigen::Vector3d(1e4, 0, 0));
  EmSettings s;
  s.max_iterations = 4;
  s.tolerance = 0;
  const Mixture init = truth();
  const EmResult r = fitEm(x, {}, 0, &init, s);
  expectSameMixture(r.mixture, denseEm(x, init, 4, s.min_variance), 1e-8);
}

TEST(Em, AssignIsTheArgmaxOfTheWeightedDensities) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1, 1);
  Mixture m;
  for (int j = 0; j < 30; ++j) {
    Gaussian c;
    c.weight = 0.5 + 0.5 * u(rng);
    c.mean = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d A = Eigen::Matrix3d::Random() * 0.2;
    c.cov = A * A.transpose() + 0.001 * Eigen::Matrix3d::Identity();
    m.components.push_back(c);
  }
  std::vector<Eigen::Vector3d> x;
  for (int i = 0; i < 20000; ++i) x.emplace_back(2 * u(rng), 2 * u(rng), 2 * u(rng));
  const std::vector<int> got = assign(m, x);
  int mismatches = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    int best = -1;
    double bv = -INFINITY;
    for (size_t j = 0; j < m.size(); ++j) {
      const double v = std::log(m.components[j].weight) + logGaussian(m.components[j], x[i]);
      if (v > bv) bv = v, best = int(j);
    }
    mismatches += got[i] != best;
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(Em, ThreadCountDoesNotChangeThePyramidFit) {
  // Fixed reduction blocks and fixed sort chunks: one worker thread or all give the same bits.
  std::vector<Eigen::Vector3d> x = sample(truth(), 60000, 15);
  Points p;
  for (const auto& q : x) p.push_back(q.cast<float>());
  auto fit = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const VoxelPyramid pyr = buildPyramid(p, 0.02, 4);
    PyramidFitSettings s;
    s.bic_level_max_points = 3000;
    s.candidate_k = {2, 3, 4, 6};
    return fitPyramid(pyr, s);
  };
  const PyramidFit a = fit(1), b = fit(4);
  ASSERT_EQ(a.mixture.size(), b.mixture.size());
  for (size_t j = 0; j < a.mixture.size(); ++j) {
    EXPECT_EQ(a.mixture.components[j].weight, b.mixture.components[j].weight);
    EXPECT_EQ(a.mixture.components[j].mean, b.mixture.components[j].mean);
    EXPECT_EQ(a.mixture.components[j].cov, b.mixture.components[j].cov);
  }
}
