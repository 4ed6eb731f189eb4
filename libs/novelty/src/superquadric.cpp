#include <rc/novelty/superquadric.hpp>
#include <rc/novelty/voxel.hpp>

#include "parallel.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

namespace rc::novelty {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kEMin = 0.1, kEMax = 1.9;

Eigen::Matrix3d expSo3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

double signedPow(double v, double e) { return (v < 0 ? -1.0 : 1.0) * std::pow(std::abs(v), e); }

double inOut(const Eigen::Vector3d& a, double e1, double e2, const Eigen::Vector3d& q) {
  const double fx = std::pow(std::abs(q.x() / a.x()), 2.0 / e2);
  const double fy = std::pow(std::abs(q.y() / a.y()), 2.0 / e2);
  const double fz = std::pow(std::abs(q.z() / a.z()), 2.0 / e1);
  return std::pow(fx + fy, e2 / e1) + fz;
}

double radial(const Eigen::Vector3d& a, double e1, double e2, const Eigen::Vector3d& q) {
  const double F = inOut(a, e1, e2, q);
  if (!(F > 0) || !std::isfinite(F)) return q.norm();
  return q.norm() * (1.0 - std::pow(F, -e1 / 2.0));
}

// A parametrisation of the superquadric: x = (log a (3), e1, e2, then the pose's own parameters).
// Free: t (3), w (3) with R = R0 Exp(w). On a plane (SupportPlane): tx, ty in the plane, yaw about
// its normal, with the object axis `vertical` along the normal and the lowest point on the plane.
struct Shape {
  Eigen::Vector3d a;
  double e1, e2;
  Eigen::Vector3d t;
  Eigen::Matrix3d R;
};

struct Param {
  bool on_plane = false;
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  // free: the start frame
  Eigen::Matrix3d B = Eigen::Matrix3d::Identity();   // on a plane: columns u, v, n
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();   // object axes -> (u, v, n) frame
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // on the plane
  int vertical = 2;                                  // the object axis along n
  int dims() const { return on_plane ? 8 : 11; }
  Shape decode(const Eigen::VectorXd& x) const {
    Shape s;
    s.a = x.head<3>().array().exp();
    s.e1 = std::clamp(x(3), kEMin, kEMax), s.e2 = std::clamp(x(4), kEMin, kEMax);
    if (!on_plane) {
      s.t = x.segment<3>(5);
      s.R = R0 * expSo3(x.segment<3>(8));
    } else {
      s.R = B * Eigen::AngleAxisd(x(7), Eigen::Vector3d::UnitZ()).toRotationMatrix() * P;
      s.t = origin + B.col(0) * x(5) + B.col(1) * x(6) + B.col(2) * s.a(vertical);
    }
    return s;
  }
};

// The cyclic permutation that puts object axis k along the frame's z (a rotation: det +1).
Eigen::Matrix3d axisUp(int k) {
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  for (int j = 0; j < 3; ++j) P((j + 2 - k + 3) % 3, j) = 1;
  return P;
}

// Reference volume of the residual's volume factor (the start's), set per fit.
thread_local double vol0 = 1.0;

void residuals(const Param& pm, const Eigen::VectorXd& x, const std::vector<Eigen::Vector3d>& p, Eigen::VectorXd& r) {
  const Shape s = pm.decode(x);
  const Eigen::Matrix3d Rt = s.R.transpose();
  r.resize(p.size());
  // Solina's volume factor (its cube root on the metric residual): among superquadrics
  // that fit the points equally, the smallest wins -- what pins the hidden far faces of a
  // partial (single-view) box, where the radial residual alone is flat.
  const double f = std::cbrt(s.a.x() * s.a.y() * s.a.z() / vol0);
  for (size_t i = 0; i < p.size(); ++i) r[i] = f * radial(s.a, s.e1, s.e2, Rt * (p[i] - s.t));
}

struct FitOut {
  Eigen::VectorXd x;
  Param pm;
  double cost = 0;
  double sigma = 0;
  int iterations = 0;
};

// IRLS-weighted LM from one start.
FitOut lm(const std::vector<Eigen::Vector3d>& p, const Param& pm, Eigen::VectorXd x, const SuperquadricSettings& s,
          double diameter) {
  vol0 = std::exp(x(0) + x(1) + x(2));
  const size_t n = p.size();
  const int N = pm.dims();
  Eigen::VectorXd r, rp, w(n);
  Eigen::MatrixXd J(n, N);
  // The noise scale starts wide (a tenth of the object) and follows the EM update of the inlier
  // variance down to the sensor noise, as EMS does: a poor start sees every point as an inlier
  // first, and outliers are recognised once the surface is close.
  const double sigma_min = std::max(s.noise_sigma_m, 1e-4);
  double sigma = std::max(sigma_min, 0.1 * diameter);
  double lambda = 1e-3;
  const double uniform = 1.0 / std::max(diameter, 1e-3);
  auto weights = [&](const Eigen::VectorXd& res) {
    const double c = 1.0 / (std::sqrt(2 * kPi) * sigma);
    for (size_t i = 0; i < n; ++i) {
      const double g = (1 - s.outlier_ratio) * c * std::exp(-0.5 * res[i] * res[i] / (sigma * sigma));
      w[i] = g / (g + s.outlier_ratio * uniform);
    }
  };
  residuals(pm, x, p, r);
  weights(r);
  double cost = (w.array() * r.array().square()).sum();
  int it = 0;
  for (; it < s.max_iterations; ++it) {
    // Numerical Jacobian (forward differences).
    for (int k = 0; k < N; ++k) {
      Eigen::VectorXd xk = x;
      const double h = 1e-6 * std::max(1.0, std::abs(x(k)));
      xk(k) += h;
      residuals(pm, xk, p, rp);
      J.col(k) = (rp - r) / h;
    }
    const Eigen::MatrixXd JtW = J.transpose() * w.asDiagonal();
    const Eigen::MatrixXd H = JtW * J;
    const Eigen::VectorXd g = JtW * r;
    bool improved = false;
    for (int tries = 0; tries < 8; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal() += lambda * (H.diagonal().array() + 1e-9).matrix();
      const Eigen::VectorXd dx = -A.ldlt().solve(g);
      Eigen::VectorXd xn = x + dx;
      xn(3) = std::clamp(xn(3), kEMin, kEMax);
      xn(4) = std::clamp(xn(4), kEMin, kEMax);
      xn.head<3>() = xn.head<3>().cwiseMax(std::log(1e-3)).cwiseMin(std::log(10.0));
      residuals(pm, xn, p, rp);
      const double cn = (w.array() * rp.array().square()).sum();
      if (cn < cost) {
        const double rel = (cost - cn) / std::max(cost, 1e-30);
        x = xn, r = rp, cost = cn;
        lambda = std::max(1e-9, lambda * 0.3);
        improved = rel > 1e-7;
        break;
      }
      lambda *= 10;
    }
    // Re-estimate the inlier weights and the noise level (EM step of the outlier model).
    const double wsum = w.sum();
    if (wsum > 0) {
      const double s2 = (w.array() * r.array().square()).sum() / wsum;
      sigma = std::max(sigma_min, std::min(sigma, std::sqrt(s2)));
    }
    const double sigma_before = sigma;
    weights(r);
    cost = (w.array() * r.array().square()).sum();
    if (!improved && sigma_before <= 1.05 * sigma_min) break;
  }
  FitOut out;
  out.x = x, out.pm = pm, out.cost = cost, out.iterations = it, out.sigma = sigma;
  return out;
}

}  // namespace

double insideOutside(const SuperquadricParams& sq, const Eigen::Vector3d& p) {
  return inOut(sq.a, sq.e1, sq.e2, sq.T_world_object.inverse() * p);
}

double radialDistance(const SuperquadricParams& sq, const Eigen::Vector3d& p) {
  return radial(sq.a, sq.e1, sq.e2, sq.T_world_object.inverse() * p);
}

Eigen::Vector3d surfacePoint(const SuperquadricParams& sq, double eta, double omega) {
  const double ce = std::cos(eta), se = std::sin(eta), co = std::cos(omega), so = std::sin(omega);
  const Eigen::Vector3d q(sq.a.x() * signedPow(ce, sq.e1) * signedPow(co, sq.e2),
                          sq.a.y() * signedPow(ce, sq.e1) * signedPow(so, sq.e2),
                          sq.a.z() * signedPow(se, sq.e1));
  return sq.T_world_object * q;
}

namespace {

struct Start {
  Param pm;
  Eigen::VectorXd x;
};

// The finite points, subsampled (deterministically) to max_points. Throws below 10.
std::vector<Eigen::Vector3d> prepare(const std::vector<Eigen::Vector3d>& all, const SuperquadricSettings& s) {
  std::vector<Eigen::Vector3d> p;
  for (const auto& q : all)
    if (q.allFinite()) p.push_back(q);
  if (p.size() < 10) throw NoveltyError("superquadric: fewer than 10 points");
  if (int(p.size()) > s.max_points) {
    std::vector<Eigen::Vector3d> sub;
    const double step = double(p.size()) / s.max_points;
    for (int i = 0; i < s.max_points; ++i) sub.push_back(p[size_t(i * step)]);
    p.swap(sub);
  }
  return p;
}

// The 2 % and 98 % quantiles of the points along direction d.
std::pair<double, double> extent(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& d,
                                 const Eigen::Vector3d& o = Eigen::Vector3d::Zero()) {
  std::vector<double> c(p.size());
  for (size_t i = 0; i < p.size(); ++i) c[i] = d.dot(p[i] - o);
  std::sort(c.begin(), c.end());
  return {c[size_t(0.02 * double(c.size() - 1))], c[size_t(0.98 * double(c.size() - 1))]};
}

// Stage 1: every start, a few iterations on a subset; stage 2: the three best to convergence; the
// lowest final cost wins.
SuperquadricParams fitFromStarts(const std::vector<Eigen::Vector3d>& p, const std::vector<Start>& starts,
                                 const SuperquadricSettings& s, double diameter) {
  std::vector<Eigen::Vector3d> few;
  const size_t nf = std::min<size_t>(p.size(), 300);
  for (size_t i = 0; i < nf; ++i) few.push_back(p[i * p.size() / nf]);
  SuperquadricSettings quick = s;
  quick.max_iterations = 12;
  std::vector<FitOut> fits(starts.size());
  par::forEach(size_t(0), starts.size(),
                    [&](size_t i) { fits[i] = lm(few, starts[i].pm, starts[i].x, quick, diameter); });
  std::vector<size_t> order(fits.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return fits[a].cost < fits[b].cost; });
  const size_t keep = std::min<size_t>(3, order.size());
  std::vector<FitOut> final_fits(keep);
  par::forEach(size_t(0), keep, [&](size_t i) {
    const FitOut& f0 = fits[order[i]];
    final_fits[i] = lm(p, f0.pm, f0.x, s, diameter);
  });
  size_t best = 0;
  for (size_t i = 1; i < final_fits.size(); ++i)
    if (final_fits[i].cost < final_fits[best].cost) best = i;
  const FitOut& f = final_fits[best];
  const Shape sh = f.pm.decode(f.x);
  SuperquadricParams out;
  out.a = sh.a;
  out.e1 = sh.e1, out.e2 = sh.e2;
  out.T_world_object.linear() = sh.R;
  out.T_world_object.translation() = sh.t;
  out.iterations = f.iterations;
  double ss = 0;
  int nin = 0;
  for (const auto& q : p) {
    const double d = radialDistance(out, q);
    if (std::abs(d) < 3 * f.sigma) ss += d * d, ++nin;
  }
  out.residual_m = nin ? std::sqrt(ss / nin) : 0;
  out.inlier_fraction = double(nin) / double(p.size());
  out.on_plane = f.pm.on_plane;
  return out;
}

const std::array<std::pair<double, double>, 2> kStartExponents = {{{0.3, 0.3}, {1.0, 1.0}}};

}  // namespace

SuperquadricParams fitSuperquadric(const std::vector<Eigen::Vector3d>& all, const SuperquadricSettings& s) {
  const std::vector<Eigen::Vector3d> p = prepare(all, s);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : p) mean += q;
  mean /= double(p.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& q : p) C += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Matrix3d R_pca;
  R_pca.col(0) = es.eigenvectors().col(2);
  R_pca.col(1) = es.eigenvectors().col(1);
  R_pca.col(2) = R_pca.col(0).cross(R_pca.col(1));
  std::vector<Eigen::Matrix3d> frames = {R_pca};
  // Upright frames (z up, x along the principal horizontal direction, and turned 45 deg): objects
  // in a map mostly stand on the floor, and a partial view skews the 3-D PCA frame.
  {
    Eigen::Matrix2d C2 = C.topLeftCorner<2, 2>();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(C2);
    const Eigen::Vector2d d = es2.eigenvectors().col(1);
    for (double turn : {0.0, kPi / 4}) {
      const double yaw = std::atan2(d.y(), d.x()) + turn;
      frames.push_back(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix());
    }
  }
  for (int ax = 0; ax < 3; ++ax) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e(ax) = 1;
    frames.push_back(R_pca * Eigen::AngleAxisd(kPi / 4, e).toRotationMatrix());
  }
  std::vector<Start> starts;
  double diameter = 0;
  for (const auto& R : frames) {
    // Extents along the frame's axes (2 % .. 98 %): centre and half sizes.
    Eigen::Vector3d lo, hi;
    for (int ax = 0; ax < 3; ++ax) std::tie(lo(ax), hi(ax)) = extent(p, R.col(ax));
    diameter = std::max(diameter, (hi - lo).norm());
    const Eigen::Vector3d half = ((hi - lo) / 2).cwiseMax(0.005);
    const Eigen::Vector3d centre = R * ((hi + lo) / 2);
    for (const auto& [e1, e2] : kStartExponents) {
      Start st;
      st.pm.R0 = R;
      st.x.resize(11);
      st.x.head<3>() = half.array().log();
      st.x(3) = e1, st.x(4) = e2;
      st.x.segment<3>(5) = centre;
      st.x.tail<3>().setZero();
      starts.push_back(st);
    }
  }
  return fitFromStarts(p, starts, s, diameter);
}

SuperquadricParams fitSuperquadricOnPlane(const std::vector<Eigen::Vector3d>& all, const SupportPlane& plane,
                                          const SuperquadricSettings& s) {
  if (!plane.normal.allFinite() || std::abs(plane.normal.norm() - 1) > 1e-6 || !std::isfinite(plane.offset_m))
    throw NoveltyError("superquadric: the support plane needs a unit normal and a finite offset");
  const std::vector<Eigen::Vector3d> p = prepare(all, s);
  const Eigen::Vector3d n = plane.normal;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : p) mean += q;
  mean /= double(p.size());
  // The plane's frame: u, v in it, n up; the origin under the points' mean.
  Eigen::Matrix3d B;
  B.col(2) = n;
  B.col(0) = n.unitOrthogonal();
  B.col(1) = n.cross(B.col(0));
  const Eigen::Vector3d origin = mean - n * (n.dot(mean) - plane.offset_m);
  // Principal direction of the points in the plane.
  Eigen::Matrix2d C2 = Eigen::Matrix2d::Zero();
  for (const auto& q : p) {
    const Eigen::Vector2d c(B.col(0).dot(q - mean), B.col(1).dot(q - mean));
    C2 += c * c.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(C2);
  const Eigen::Vector2d d = es2.eigenvectors().col(1);
  const double top = std::max(0.01, extent(p, n, origin).second);
  std::vector<Start> starts;
  double diameter = 0;
  for (double turn : {0.0, kPi / 4}) {
    const double yaw = std::atan2(d.y(), d.x()) + turn;
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Vector2d lo, hi;
    for (int ax = 0; ax < 2; ++ax) std::tie(lo(ax), hi(ax)) = extent(p, B * Rz.col(ax), origin);
    diameter = std::max(diameter, std::hypot((hi - lo).norm(), top));
    const Eigen::Vector2d mid = Rz.topLeftCorner<2, 2>() * ((hi + lo) / 2);  // in (u, v)
    // Half sizes along the turned frame's x, y and along n (the object spans 0 .. top above the plane).
    const Eigen::Vector3d half_frame(std::max(0.005, (hi(0) - lo(0)) / 2), std::max(0.005, (hi(1) - lo(1)) / 2), top / 2);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Matrix3d P = axisUp(k);
      for (const auto& [e1, e2] : kStartExponents) {
        Start st;
        st.pm.on_plane = true;
        st.pm.B = B, st.pm.P = P, st.pm.origin = origin, st.pm.vertical = k;
        st.x.resize(8);
        for (int j = 0; j < 3; ++j) {
          int row = 0;
          P.col(j).maxCoeff(&row);  // the frame axis object axis j lies along
          st.x(j) = std::log(half_frame(row));
        }
        st.x(3) = e1, st.x(4) = e2;
        st.x(5) = mid.x(), st.x(6) = mid.y();
        st.x(7) = yaw;
        starts.push_back(st);
      }
    }
  }
  return fitFromStarts(p, starts, s, diameter);
}

SuperquadricParams fitObjectShape(const std::vector<Eigen::Vector3d>& points, const SupportPlane* plane,
                                  const SuperquadricSettings& s) {
  SuperquadricParams free_fit = fitSuperquadric(points, s);
  if (!plane) return free_fit;
  SuperquadricParams on = fitSuperquadricOnPlane(points, *plane, s);
  const bool as_good = on.inlier_fraction >= free_fit.inlier_fraction - 0.05 &&
                       on.residual_m <= free_fit.residual_m + 0.5 * s.noise_sigma_m;
  return as_good ? on : free_fit;
}

ShapeError shapeError(const SuperquadricParams& fit, const SuperquadricParams& truth) {
  ShapeError e;
  e.position_m = (fit.T_world_object.translation() - truth.T_world_object.translation()).norm();
  auto sorted = [](const SuperquadricParams& s) {
    std::array<int, 3> idx = {0, 1, 2};
    std::sort(idx.begin(), idx.end(), [&](int i, int j) { return s.a(i) > s.a(j); });
    return idx;
  };
  const auto fi = sorted(fit), ti = sorted(truth);
  double sum = 0;
  for (int k = 0; k < 3; ++k) sum += std::abs(fit.a(fi[k]) - truth.a(ti[k])) / truth.a(ti[k]);
  e.size_pct = 100.0 * sum / 3.0;
  // An axis is defined when its true size differs from both others by more than 5 %.
  double worst = 0;
  for (int k = 0; k < 3; ++k) {
    bool distinct = true;
    for (int l = 0; l < 3; ++l)
      if (l != k && std::abs(truth.a(ti[k]) - truth.a(ti[l])) < 0.05 * truth.a(ti[k])) distinct = false;
    if (!distinct) continue;
    const double c = std::abs(fit.T_world_object.linear().col(fi[k]).dot(truth.T_world_object.linear().col(ti[k])));
    worst = std::max(worst, std::acos(std::min(1.0, c)) * 180.0 / kPi);
  }
  e.rotation_deg = worst;
  return e;
}

}  // namespace rc::novelty
