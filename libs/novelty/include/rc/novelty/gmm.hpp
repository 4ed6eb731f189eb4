#pragma once
// Gaussian mixtures fitted by EM (full covariances) on weighted points, the number of components
// chosen by BIC, warm-started across the scales of a voxel pyramid. Deterministic for a seed and
// independent of the thread count (the parallel reductions are over fixed blocks, summed in
// order). The E step evaluates exactly (double) only the components within 30 nats of a point's
// best one (the others' responsibilities are below e^-30, taken as zero), found by a vectorised
// single-precision screen with a bounded rounding error: the same result as a dense E step.
#include <Eigen/Core>
#include <cstdint>
#include <rc/novelty/voxel.hpp>
#include <vector>

namespace rc::novelty {

struct Gaussian {
  double weight = 0;  // mixing weight, sums to 1 over a mixture
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
};

struct Mixture {
  std::vector<Gaussian> components;
  double mass = 0;  // total mass of the data it was fitted to (level-0 voxels = area / h0^2)
  size_t size() const { return components.size(); }
};

struct EmSettings {
  int max_iterations = 30;
  double tolerance = 1e-3;      // relative change of the mean log-likelihood that stops EM
  double min_variance = 1e-5;   // m^2 added to every covariance diagonal (regulariser)
  uint64_t seed = 1;            // k-means++ seeding
};

struct EmResult {
  Mixture mixture;
  double log_likelihood = 0;  // sum_i w_i log p(x_i), weights normalised to sum to n
  double bic = 0;             // -2 LL + p ln n (p = 10 K - 1)
  int iterations = 0;
};

// Density of one Gaussian and of the mixture at x.
double logGaussian(const Gaussian& g, const Eigen::Vector3d& x);
double mixtureLogDensity(const Mixture& m, const Eigen::Vector3d& x);

// EM on points x with weights w (> 0; empty = 1 each) from `init` (or, when init is empty, from
// k-means++ seeds for k components). Throws NoveltyError on bad input (fewer points than k, ...).
EmResult fitEm(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w, int k,
               const Mixture* init, const EmSettings& s);

// Responsibility-argmax component of each point.
std::vector<int> assign(const Mixture& m, const std::vector<Eigen::Vector3d>& x);

struct PyramidFitSettings {
  EmSettings em;
  int bic_level_max_points = 4000;  // BIC search on the finest level with at most this many voxels
  std::vector<int> candidate_k = {8, 16, 24, 32, 48, 64, 96};
  int refine_down_to_level = 1;     // warm-started EM down to this level (0 = the finest)
  int refine_iterations = 8;
};

struct PyramidFit {
  Mixture mixture;
  int chosen_k = 0;
  int bic_level = 0;
  std::vector<std::pair<int, double>> bic_curve;  // (k, BIC) tried
};

// Chooses K by BIC on a coarse level (candidates fitted in parallel), then refines the winner
// on the finer levels (warm start). Throws NoveltyError if the pyramid is empty.
PyramidFit fitPyramid(const VoxelPyramid& pyr, const PyramidFitSettings& s);

// Warm start from another mixture (e.g. the reference) plus new components `seeds` (weights
// relative to the data mass: a seed of weight w starts with w of it); EM on the pyramid's levels
// from the BIC level down in which the start's components keep their means and covariances (only
// their weights are re-estimated; they come first and are never dropped) and the seeds are free.
// Seeds that lose their data are dropped.
PyramidFit fitPyramidFrom(const VoxelPyramid& pyr, const Mixture& start, const Mixture& seeds,
                          const PyramidFitSettings& s);
// The level fitPyramid runs BIC on.
int bicLevel(const VoxelPyramid& pyr, const PyramidFitSettings& s);

}  // namespace rc::novelty
