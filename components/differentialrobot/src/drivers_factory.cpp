#include "drivers_factory.hpp"

#include <cmath>

namespace rc::base {

// Each factory is defined in its driver's own file.
std::unique_ptr<BaseDriver> makeSimBase(rc::runtime::Component& c, rc::runtime::Peer& peer);       // sim_driver.cpp
std::unique_ptr<BaseDriver> makeRoboCompBase(rc::runtime::Component& c, rc::runtime::Peer& peer);  // robocomp_driver.cpp

const BaseDrivers& baseDrivers() {
  static const BaseDrivers r("base", {
                                         {"sim", makeSimBase},
                                         {"robocomp", makeRoboCompBase},
                                     });
  return r;
}

std::unique_ptr<BaseDriver> makeDriver(rc::runtime::Component& c, rc::runtime::Peer& peer) {
  return baseDrivers().fromConfig(c.config(), "Base.Driver", "sim", c, peer);
}

rc::Odometry toSlice(const rc::sensors::OdometryState& o, const std::string& source, int64_t seq, double sigma) {
  rc::Odometry out;
  out.stampUs = o.stamp_us;
  out.seq = seq;
  out.source = source;
  const auto t = o.T_odom_robot.translation();
  const Eigen::Quaterniond q(o.T_odom_robot.linear());
  out.x = t.x();
  out.y = t.y();
  out.z = t.z();
  out.qw = q.w();
  out.qx = q.x();
  out.qy = q.y();
  out.qz = q.z();
  out.vx = o.v_robot.x();
  out.vy = o.v_robot.y();
  out.vz = o.v_robot.z();
  out.wx = o.w_robot.x();
  out.wy = o.w_robot.y();
  out.wz = o.w_robot.z();
  // Uncertainty grows with the distance travelled (sigma per metre, a rule of thumb from config).
  out.covariance.assign(36, 0.0);
  const double s2 = std::pow(sigma * o.distance_m, 2) + 1e-8;
  for (int i = 0; i < 6; ++i) out.covariance[i * 7] = i < 3 ? s2 : s2 * 0.01;
  return out;
}

}  // namespace rc::base
