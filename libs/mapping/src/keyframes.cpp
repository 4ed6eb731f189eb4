#include <rc/mapping/keyframes.hpp>

#include <cmath>
#include <stdexcept>

namespace rc::mapping {

namespace {
double angleOf(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }
}  // namespace

void KeyframeRule::validate() const {
  if (!(distance_m >= 0) || !(angle_rad >= 0) || max_gap < 0)
    throw std::invalid_argument("keyframe rule: distance, angle and gap must be >= 0");
}

bool KeyframeRule::isKeyframe(const Eigen::Isometry3d& T_kf, const Eigen::Isometry3d& T_now, int sweeps_since) const {
  const Eigen::Isometry3d d = T_kf.inverse() * T_now;
  if (d.translation().norm() >= distance_m) return true;
  if (angleOf(d.linear()) >= angle_rad) return true;
  return max_gap > 0 && sweeps_since >= max_gap;
}

TrajectoryErrors trajectoryErrors(const std::vector<Eigen::Isometry3d>& est, const std::vector<Eigen::Isometry3d>& truth) {
  if (est.empty() || est.size() != truth.size())
    throw std::invalid_argument("trajectory errors: estimate and truth must have the same, non-zero length");
  TrajectoryErrors e;
  double sum2 = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double d = (est[i].translation() - truth[i].translation()).norm();
    sum2 += d * d;
    const double a = angleOf(est[i].linear().transpose() * truth[i].linear()) * 180.0 / M_PI;
    e.max_rotation_error_deg = std::max(e.max_rotation_error_deg, a);
    if (i + 1 == est.size()) {
      e.final_drift_m = d;
      e.final_rotation_error_deg = a;
    }
  }
  e.ate_rmse_m = std::sqrt(sum2 / double(est.size()));
  e.poses = int(est.size());
  return e;
}

}  // namespace rc::mapping
