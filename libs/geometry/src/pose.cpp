#include <rc/geometry/pose.hpp>
#include <rc/geometry/row_major34.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rc::geometry {

Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

Isometry3d fromXyzRpy(double x, double y, double z, double roll, double pitch, double yaw) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Rz(yaw) * Ry(pitch) * Rx(roll);
  T.translation() = Vector3d(x, y, z);
  return T;
}

std::array<double, 6> toXyzRpy(const Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const Vector3d t = T.translation();
  return {t.x(), t.y(), t.z(), roll, pitch, yaw};
}

Isometry3d parseXyzRpy(const std::string& text) {
  std::istringstream in(text);
  double v[6];
  for (double& x : v) {
    if (!(in >> x) || !std::isfinite(x))
      throw std::invalid_argument("expected six finite numbers 'x y z roll pitch yaw', got '" + text + "'");
  }
  std::string rest;
  if (in >> rest) throw std::invalid_argument("expected six numbers 'x y z roll pitch yaw', got '" + text + "'");
  return fromXyzRpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}

Isometry3d interpolate(const Isometry3d& a, const Isometry3d& b, double s) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Isometry3d T = Isometry3d::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  T.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return T;
}

double rotationAngle(const Isometry3d& a, const Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

RowMajor34 toRowMajor34(const Isometry3d& T) {
  const auto& M = T.matrix();
  return {M(0, 0), M(0, 1), M(0, 2), M(0, 3), M(1, 0), M(1, 1), M(1, 2), M(1, 3), M(2, 0), M(2, 1), M(2, 2), M(2, 3)};
}

Isometry3d fromRowMajor34(const RowMajor34& m) {
  Isometry3d T = Isometry3d::Identity();
  T.matrix() << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], 0, 0, 0, 1;
  return T;
}

Isometry3d fromRowMajor34Orthonormalised(const RowMajor34& m) {
  Eigen::Matrix3d R;
  R << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  Eigen::Quaterniond q(R);
  q.normalize();
  Isometry3d T = Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() << m[3], m[7], m[11];
  return T;
}

}  // namespace rc::geometry
