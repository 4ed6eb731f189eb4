#include <rc/calibration/laser_mount_placement.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace rc::calibration {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d rotvec(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Matrix3d skew(const Vector3d& v) {
  Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

double huberWeight(double r_sigmas, double k) { return r_sigmas <= k ? 1.0 : k / r_sigmas; }

bool finite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

}  // namespace

void PlacementHandEyeOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("PlacementHandEyeOptions.") + name + " must be > 0");
  };
  positive(rotation_sigma_rad, "rotation_sigma_rad");
  positive(translation_sigma_m, "translation_sigma_m");
  positive(prior_translation_sigma_m, "prior_translation_sigma_m");
  positive(prior_scale_sigma, "prior_scale_sigma");
  positive(huber_sigmas, "huber_sigmas");
  positive(max_rotation_sigma_rad, "max_rotation_sigma_rad");
  positive(tolerance, "tolerance");
  if (min_pairs < 2) throw std::invalid_argument("PlacementHandEyeOptions.min_pairs must be >= 2");
  if (max_iterations < 1) throw std::invalid_argument("PlacementHandEyeOptions.max_iterations must be >= 1");
}

PlacementHandEyeResult estimatePlacementHandEye(const std::vector<MotionPair>& pairs,
                                                const PlacementHandEyeOptions& o) {
  o.validate();
  for (size_t i = 0; i < pairs.size(); ++i)
    if (!finite(pairs[i].odometry) || !finite(pairs[i].registration) || !finite(pairs[i].target_start_mid) ||
        !finite(pairs[i].source_start_mid))
      throw CalibrationError(CalibrationError::Kind::InvalidInput,
                             "estimatePlacementHandEye: motion pair " + std::to_string(i) + " is not finite");
  if (int(pairs.size()) < o.min_pairs)
    throw CalibrationError(CalibrationError::Kind::TooFewPoints,
                           "estimatePlacementHandEye: " + std::to_string(pairs.size()) + " motion pairs, need " +
                               std::to_string(o.min_pairs));
  const size_t n = pairs.size();
  // Per pair, what the equations use.
  std::vector<Vector3d> aA(n), aB(n), tA(n), tB(n);
  std::vector<Matrix3d> RB(n);
  for (size_t i = 0; i < n; ++i) {
    // Between the sweeps' mean-stamp frames (see MotionPair): A' = M_t^-1 A M_s, B' = M_t^-1 B M_s,
    // both with the odometry's M (the sweep was deskewed by the odometry, so B' needs no scale).
    const Eigen::Isometry3d Mt_inv = pairs[i].target_start_mid.inverse();
    const Eigen::Isometry3d A = Mt_inv * pairs[i].odometry * pairs[i].source_start_mid;
    const Eigen::Isometry3d B = Mt_inv * pairs[i].registration * pairs[i].source_start_mid;
    aA[i] = rotvec(A.rotation());
    aB[i] = rotvec(B.rotation());
    // Near a half turn the principal rotation vector flips (axis n at pi - e is -n at pi - e'
    // once B turns past pi): take B's on the branch nearest A's (R_X is within mrad of I).
    const double thB = aB[i].norm();
    if (thB > 0.5 * M_PI) {
      const Vector3d alt = aB[i] * ((thB - 2 * M_PI) / thB);  // the same rotation, the other branch
      if ((alt - aA[i]).norm() < (aB[i] - aA[i]).norm()) aB[i] = alt;
    }
    tA[i] = A.translation();
    tB[i] = B.translation();
    RB[i] = B.rotation();
  }
  const double wr0 = 1.0 / (o.rotation_sigma_rad * o.rotation_sigma_rad);
  const double wt0 = 1.0 / (o.translation_sigma_m * o.translation_sigma_m);

  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  double s = 1.0;
  auto rotResidual = [&](size_t i) { return Vector3d(aB[i] - R * aA[i]); };
  auto transResidual = [&](size_t i) { return Vector3d(tB[i] - s * R * tA[i] - (Matrix3d::Identity() - RB[i]) * t); };
  auto rms = [&](bool rotation) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) sum += (rotation ? rotResidual(i) : transResidual(i)).squaredNorm();
    return std::sqrt(sum / double(n));
  };
  PlacementHandEyeResult out;
  out.pairs = int(n);
  out.rms_rotation_before_rad = rms(true);
  out.rms_translation_before_m = rms(false);

  std::vector<double> wr(n, 1.0), wt(n, 1.0);
  for (int it = 0; it < o.max_iterations; ++it) {
    out.iterations = it + 1;
    for (size_t i = 0; i < n; ++i) {
      wr[i] = huberWeight(rotResidual(i).norm() / o.rotation_sigma_rad, o.huber_sigmas);
      wt[i] = huberWeight(transResidual(i).norm() / o.translation_sigma_m, o.huber_sigmas);
    }
    // 1. R: maximise tr(R^T M), M = sum w b a^T (Wahba), over both kinds of vector pairs.
    Matrix3d M = Matrix3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      M += wr0 * wr[i] * aB[i] * aA[i].transpose();
      const Vector3d b = tB[i] - (Matrix3d::Identity() - RB[i]) * t;
      M += wt0 * wt[i] * b * (s * tA[i]).transpose();
    }
    Eigen::JacobiSVD<Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3d D = Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Matrix3d R_new = svd.matrixU() * D * svd.matrixV().transpose();
    // 2. (t_X, s): linear least squares with the priors; residual t_B + J theta, J = [-(I - R_B), -R t_A].
    Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    for (size_t i = 0; i < n; ++i) {
      Eigen::Matrix<double, 3, 4> J;
      J.leftCols<3>() = -(Matrix3d::Identity() - RB[i]);
      J.col(3) = -R_new * tA[i];
      N += wt0 * wt[i] * J.transpose() * J;
      g -= wt0 * wt[i] * J.transpose() * tB[i];
    }
    const double pt = 1.0 / (o.prior_translation_sigma_m * o.prior_translation_sigma_m);
    N.topLeftCorner<3, 3>() += pt * Matrix3d::Identity();
    Vector3d t_new;
    double s_new = 1.0;
    if (o.estimate_scale) {
      const double ps = 1.0 / (o.prior_scale_sigma * o.prior_scale_sigma);
      N(3, 3) += ps;
      g(3) += ps * 1.0;
      const Eigen::Vector4d th = N.ldlt().solve(g);
      t_new = th.head<3>();
      s_new = th(3);
      const Eigen::Matrix4d C = N.inverse();
      out.translation_sigma_m = C.diagonal().head<3>().cwiseSqrt();
      out.scale_sigma = std::sqrt(C(3, 3));
    } else {
      // s = 1 fixed: move its column to the right-hand side.
      const Matrix3d N3 = N.topLeftCorner<3, 3>();
      const Vector3d g3 = g.head<3>() - N.topRightCorner<3, 1>() * 1.0;
      t_new = N3.ldlt().solve(g3);
      out.translation_sigma_m = N3.inverse().diagonal().cwiseSqrt();
      out.scale_sigma = 0;
    }
    const double step = (rotvec(R_new * R.transpose())).norm() + (t_new - t).norm() + std::abs(s_new - s);
    R = R_new;
    t = t_new;
    s = s_new;
    if (step < o.tolerance) break;
  }
  // Information of the rotation (perturbation R <- Exp(d) R) at the final weights.
  Matrix3d H = Matrix3d::Zero();
  int down = 0;
  for (size_t i = 0; i < n; ++i) {
    const Matrix3d Sa = skew(R * aA[i]), St = skew(s * R * tA[i]);
    H += wr0 * wr[i] * Sa.transpose() * Sa + wt0 * wt[i] * St.transpose() * St;
    down += (wr[i] < 1.0 || wt[i] < 1.0) ? 1 : 0;
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(H);
  const double need = 1.0 / (o.max_rotation_sigma_rad * o.max_rotation_sigma_rad);
  if (!(es.eigenvalues()(0) >= need)) {
    const Vector3d d = es.eigenvectors().col(0);
    std::ostringstream msg;
    msg << "estimatePlacementHandEye: the motions do not constrain the rotation about (" << d.x() << ", " << d.y()
        << ", " << d.z() << ") (1 sigma " << (es.eigenvalues()(0) > 0 ? 1.0 / std::sqrt(es.eigenvalues()(0)) : INFINITY)
        << " rad > " << o.max_rotation_sigma_rad << "): the drive needs both turns and straight legs";
    throw CalibrationError(CalibrationError::Kind::Degenerate, msg.str());
  }
  out.rotation_sigma_rad = H.inverse().diagonal().cwiseSqrt();
  out.X.linear() = R;
  out.X.translation() = t;
  out.odometry_scale = s;
  out.rms_rotation_after_rad = rms(true);
  out.rms_translation_after_m = rms(false);
  out.downweighted = down;
  return out;
}

}  // namespace rc::calibration
