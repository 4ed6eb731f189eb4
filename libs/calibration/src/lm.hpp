#pragma once
// Internal: a small Levenberg-Marquardt over a residual function (central-difference Jacobian,
// Huber weights by iteratively reweighted least squares). The problems here have 3..30
// parameters and up to ~1e5 residuals.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <functional>

namespace rc::calibration::detail {

struct LmResult {
  Eigen::VectorXd x;
  int iterations = 0;
  bool converged = false;
  double cost = 0;                 // 0.5 * sum of robust squared residuals
  Eigen::MatrixXd JtJ;             // at the solution (unweighted by the loss)
};

// residuals(x, r) fills r (its size fixed by the first call). step: finite-difference step per
// parameter. huber <= 0: plain least squares.
inline LmResult levenbergMarquardt(const std::function<void(const Eigen::VectorXd&, Eigen::VectorXd&)>& residuals,
                                   Eigen::VectorXd x, const Eigen::VectorXd& step, double huber,
                                   int max_iterations, double rel_tol = 1e-12) {
  LmResult out;
  const int n = static_cast<int>(x.size());
  Eigen::VectorXd r;
  residuals(x, r);
  const int m = static_cast<int>(r.size());
  auto weights = [&](const Eigen::VectorXd& res, Eigen::VectorXd& w) {
    w.setOnes(res.size());
    if (huber <= 0) return;
    for (int i = 0; i < res.size(); ++i) {
      const double a = std::abs(res[i]);
      if (a > huber) w[i] = huber / a;
    }
  };
  auto cost = [&](const Eigen::VectorXd& res) {
    double c = 0;
    for (int i = 0; i < res.size(); ++i) {
      const double a = std::abs(res[i]);
      c += (huber > 0 && a > huber) ? huber * (2 * a - huber) : a * a;
    }
    return 0.5 * c;
  };
  double c = cost(r);
  double lambda = 1e-3;
  Eigen::MatrixXd J(m, n);
  Eigen::VectorXd rp, rm, w;
  for (int it = 0; it < max_iterations; ++it) {
    out.iterations = it + 1;
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd xp = x, xm = x;
      xp[j] += step[j];
      xm[j] -= step[j];
      residuals(xp, rp);
      residuals(xm, rm);
      J.col(j) = (rp - rm) / (2 * step[j]);
    }
    weights(r, w);
    const Eigen::MatrixXd JtWJ = J.transpose() * w.asDiagonal() * J;
    const Eigen::VectorXd g = J.transpose() * (w.asDiagonal() * r);
    bool improved = false;
    for (int tries = 0; tries < 20; ++tries) {
      Eigen::MatrixXd Hd = JtWJ;
      for (int j = 0; j < n; ++j) Hd(j, j) += lambda * std::max(JtWJ(j, j), 1e-12);
      const Eigen::VectorXd dx = -Hd.ldlt().solve(g);
      if (!dx.allFinite()) {
        lambda *= 10;
        continue;
      }
      const Eigen::VectorXd xn = x + dx;
      Eigen::VectorXd rn;
      residuals(xn, rn);
      const double cn = cost(rn);
      if (std::isfinite(cn) && cn <= c) {
        const double drop = c - cn;
        const bool small_step = dx.norm() <= rel_tol * (x.norm() + rel_tol) * 1e3 + 1e-15;
        x = xn;
        r = rn;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (drop <= rel_tol * (c + 1e-300) || small_step) out.converged = true;
        c = cn;
        break;
      }
      lambda *= 10;
    }
    if (!improved) {
      out.converged = true;  // no step lowers the cost: at a minimum to working precision
      break;
    }
    if (out.converged) break;
  }
  // Jacobian at the solution for the covariance.
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd xp = x, xm = x;
    xp[j] += step[j];
    xm[j] -= step[j];
    residuals(xp, rp);
    residuals(xm, rm);
    J.col(j) = (rp - rm) / (2 * step[j]);
  }
  out.JtJ = J.transpose() * J;
  out.x = x;
  out.cost = c;
  return out;
}

}  // namespace rc::calibration::detail
