#include <rc/fusion/fusion.hpp>

#include <algorithm>
#include <sstream>

namespace rc::fusion {

PoseBuffer::PoseBuffer(double keep_s, size_t max_samples) : keep_s_(keep_s), max_samples_(max_samples) {
  if (!(keep_s > 0) || !std::isfinite(keep_s)) throw InvalidInput("PoseBuffer: keep_s must be finite and > 0");
  if (max_samples < 2) throw InvalidInput("PoseBuffer: max_samples must be >= 2");
}

bool PoseBuffer::add(int64_t stamp_us, const Isometry3d& T) {
  if (!T.matrix().allFinite()) throw InvalidInput("PoseBuffer::add: pose is not finite");
  const Eigen::Matrix3d R = T.linear();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    throw InvalidInput("PoseBuffer::add: rotation is not orthonormal");
  if (!samples_.empty() && stamp_us <= samples_.back().stamp_us) return false;
  samples_.push_back({stamp_us, T});
  const int64_t keep_us = static_cast<int64_t>(keep_s_ * 1e6);
  while (samples_.size() > 2 && (samples_.front().stamp_us < stamp_us - keep_us || samples_.size() > max_samples_))
    samples_.pop_front();
  return true;
}

void PoseBuffer::clear() { samples_.clear(); }

int64_t PoseBuffer::earliestUs() const { return samples_.empty() ? INT64_MAX : samples_.front().stamp_us; }
int64_t PoseBuffer::latestUs() const { return samples_.empty() ? INT64_MIN : samples_.back().stamp_us; }

bool PoseBuffer::covers(int64_t t0, int64_t t1) const {
  return !samples_.empty() && t0 <= t1 && t0 >= samples_.front().stamp_us && t1 <= samples_.back().stamp_us;
}

std::optional<Isometry3d> PoseBuffer::at(int64_t t) const {
  if (samples_.empty() || t < samples_.front().stamp_us || t > samples_.back().stamp_us) return std::nullopt;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const Sample& s, int64_t v) { return s.stamp_us < v; });
  if (it->stamp_us == t) return it->T_world_robot;
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  const double s = double(t - a.stamp_us) / double(b.stamp_us - a.stamp_us);
  return rc::geometry::interpolate(a.T_world_robot, b.T_world_robot, s);
}

Isometry3d PoseBuffer::require(int64_t t) const {
  auto T = at(t);
  if (!T) {
    std::ostringstream os;
    os << "PoseBuffer: stamp " << t << " us outside the covered range";
    if (samples_.empty())
      os << " (no samples)";
    else
      os << " [" << earliestUs() << ", " << latestUs() << "] us";
    throw OutOfRange(os.str());
  }
  return *T;
}

}  // namespace rc::fusion
