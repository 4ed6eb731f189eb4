#include <rc/registration/registration.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace rc::reg {

DegeneracyReport analyseDegeneracy(const Matrix6d& H, double scale_m, const DegeneracyParams& p) {
  DegeneracyReport r;
  r.scale_m = scale_m > 0 ? scale_m : 1;
  // Scaled space: rotations times the cloud radius, so both parts are in metres.
  Vector6d s;
  s << 1 / r.scale_m, 1 / r.scale_m, 1 / r.scale_m, 1, 1, 1;
  const Matrix6d Hs = s.asDiagonal() * H * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(0.5 * (Hs + Hs.transpose()));
  r.eigenvalues = es.eigenvalues();
  r.eigenvectors = es.eigenvectors();
  const double top = std::max(r.eigenvalues(5), 0.0);
  const double bottom = std::max(r.eigenvalues(0), 0.0);
  r.condition = bottom > 0 ? top / bottom : INFINITY;
  if (!(top > 0)) {
    r.degenerate = true;
    return r;
  }
  for (int i = 0; i < 6; ++i) {
    const double rel = std::max(r.eigenvalues(i), 0.0) / top;
    if (rel >= p.relative_threshold) continue;
    DegenerateDirection d;
    Vector6d v = r.eigenvectors.col(i);
    // Sign: largest component positive, for a stable report.
    int imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v(imax) < 0) v = -v;
    d.twist = v;
    const Eigen::Vector3d rot = v.head<3>(), tr = v.tail<3>();
    d.rotation = rot.norm() > 1e-9 ? Eigen::Vector3d(rot.normalized()) : Eigen::Vector3d::Zero();
    d.translation = tr.norm() > 1e-9 ? Eigen::Vector3d(tr.normalized()) : Eigen::Vector3d::Zero();
    d.is_translation = tr.norm() >= rot.norm();
    d.eigenvalue = r.eigenvalues(i);
    d.relative = rel;
    r.directions.push_back(d);
  }
  r.degenerate = !r.directions.empty();
  return r;
}

std::string DegeneracyReport::describe() const {
  std::ostringstream o;
  char buf[256];
  if (!degenerate) {
    std::snprintf(buf, sizeof buf, "well constrained (condition %.3g, smallest relative eigenvalue %.3g)", condition,
                  eigenvalues(5) > 0 ? std::max(0.0, eigenvalues(0)) / eigenvalues(5) : 0.0);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "DEGENERATE in %zu direction(s) (condition %.3g)", directions.size(), condition);
  o << buf;
  for (auto& d : directions) {
    const Eigen::Vector3d& v = d.is_translation ? d.translation : d.rotation;
    std::snprintf(buf, sizeof buf, "\n  %s along [%.3f %.3f %.3f], relative eigenvalue %.2e",
                  d.is_translation ? "translation" : "rotation", v.x(), v.y(), v.z(), d.relative);
    o << buf;
  }
  return o.str();
}

Eigen::Isometry3d expTwist(const Vector6d& d) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = d.head<3>(), v = d.tail<3>();
  const double th = w.norm();
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  Eigen::Matrix3d R, V;
  if (th < 1e-10) {
    R = Eigen::Matrix3d::Identity() + W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W;
  } else {
    const double a = std::sin(th) / th, b = (1 - std::cos(th)) / (th * th), c = (th - std::sin(th)) / (th * th * th);
    R = Eigen::Matrix3d::Identity() + a * W + b * W * W;
    V = Eigen::Matrix3d::Identity() + b * W + c * W * W;
  }
  T.linear() = R;
  T.translation() = V * v;
  return T;
}

double rotationErrorDeg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  const Eigen::Matrix3d R = A.topLeftCorner<3, 3>().transpose() * B.topLeftCorner<3, 3>();
  // atan2 of the skew part and the trace: accurate for small angles, where acos of the trace
  // loses half the digits (and a rounded rotation matrix pushes the trace past 1).
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (R.trace() - 1)) * 180 / M_PI;
}

double translationError(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  return (A.topRightCorner<3, 1>() - B.topRightCorner<3, 1>()).norm();
}

Eigen::Isometry3d umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                          const std::vector<double>* w) {
  if (src.size() != dst.size() || src.size() < 3) throw RegistrationError("umeyama: need >= 3 pairs of equal count");
  double W = 0;
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    const double wi = w ? (*w)[i] : 1.0;
    W += wi, ms += wi * src[i], md += wi * dst[i];
  }
  if (!(W > 0)) throw RegistrationError("umeyama: weights sum to zero");
  ms /= W, md /= W;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) C += (w ? (*w)[i] : 1.0) * (dst[i] - md) * (src[i] - ms).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixU() * S * svd.matrixV().transpose();
  T.translation() = md - T.linear() * ms;
  return T;
}

}  // namespace rc::reg
