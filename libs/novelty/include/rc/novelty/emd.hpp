#pragma once
// Exact Earth Mover's Distance: a transportation problem solved by the transportation simplex
// (u-v potentials on a spanning-tree basis, entering cell by most negative reduced cost, Bland's
// rule after degenerate pivots so it cannot cycle; no pivot cap). Ground distances between
// Gaussians that use the covariances.
#include <Eigen/Core>
#include <rc/novelty/gmm.hpp>
#include <vector>

namespace rc::novelty {

struct TransportResult {
  double cost = 0;                 // sum f_ij c_ij
  Eigen::MatrixXd flow;            // m x n
  int pivots = 0;
  bool optimal = false;
};

// Balanced problem: sum supply == sum demand (relative tolerance 1e-9, else NoveltyError);
// supplies/demands >= 0, costs finite. Exact up to floating point.
TransportResult solveTransport(const std::vector<double>& supply, const std::vector<double>& demand,
                               const Eigen::MatrixXd& cost);

// Rubner's EMD for unequal masses: the minimum-cost flow of min(sum a, sum b), divided by it.
// Implemented with a zero-cost dummy node on the lighter side.
double emd(const std::vector<double>& a, const std::vector<double>& b, const Eigen::MatrixXd& cost,
           Eigen::MatrixXd* flow = nullptr);

// 2-Wasserstein distance between Gaussians (means and covariances):
//   W2^2 = |m1 - m2|^2 + tr(S1 + S2 - 2 (S1^1/2 S2 S1^1/2)^1/2)
double wasserstein2(const Gaussian& a, const Gaussian& b);
// Hellinger distance in [0, 1] from the Bhattacharyya coefficient.
double hellinger(const Gaussian& a, const Gaussian& b);

enum class GroundDistance { Wasserstein2, Hellinger };
Eigen::MatrixXd groundDistances(const Mixture& a, const Mixture& b, GroundDistance d);

// EMD between two mixtures, weights as mass (both sum to 1).
double mixtureEmd(const Mixture& a, const Mixture& b, GroundDistance d = GroundDistance::Wasserstein2,
                  Eigen::MatrixXd* flow = nullptr);

// Partial transport with a dustbin: mass may stay unmatched at cost `lambda` per unit on either
// side (so a pair is matched only when its ground distance is below 2 lambda). Masses a, b are
// absolute (e.g. weight * mass of the mixture). Returns per component of a and of b the
// unmatched mass.
struct UnexplainedMass {
  std::vector<double> a;  // mass of a's components not matched in b (disappeared)
  std::vector<double> b;  // mass of b's components not matched in a (appeared)
  Eigen::MatrixXd flow;   // |a| x |b|, matched mass
  double cost = 0;
};
UnexplainedMass partialTransport(const std::vector<double>& a, const std::vector<double>& b,
                                 const Eigen::MatrixXd& cost, double lambda);

}  // namespace rc::novelty
