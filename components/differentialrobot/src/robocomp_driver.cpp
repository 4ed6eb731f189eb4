// The `robocomp` base driver: a RoboComp DifferentialRobot component that drives the hardware and
// keeps its own odometry (RoboComp's x-z plane), converted and re-published; RoboComp's calls pass
// through to it.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>

#include <chrono>
#include <cmath>

namespace rc::base {

namespace {

namespace rt = rc::runtime;

class RoboCompBase : public BaseDriver {
 public:
  RoboCompBase(rt::Component& c, rt::Peer& peer) {
    text_ = c.config().required("RoboCompBaseProxy",
                                "a RoboComp DifferentialRobot that drives the hardware, e.g. 'differentialrobot:tcp -h HOST -p 10004'");
    remote_ = c.proxy<RoboCompDifferentialRobot::DifferentialRobotPrx>("RoboCompBaseProxy", "the RoboComp base");
    peer.setHint("start the RoboComp base component at '" + text_ + "' (RoboCompBaseProxy)");
  }
  std::string name() const override { return "robocomp"; }
  const std::string& text() const override { return text_; }
  RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote() const override { return remote_; }

  std::shared_ptr<Odometers> connect(std::shared_ptr<Odometers> odo) override {
    try {
      RoboCompGenericBase::TBaseState probe;
      remote_->ice_timeout(2000)->getBaseState(probe);
    } catch (const std::exception& e) {
      throw std::runtime_error("RoboComp base at '" + text_ + "' unreachable (" + rt::describe(e) +
                               "): start its component");
    }
    if (!odo) odo = std::make_shared<Odometers>(rc::sensors::BaseGeometry{});
    rt::info("base 'robocomp' at ", text_, " ready");
    return odo;
  }

  void poll(Odometers& odo, double sigma, const PublishOdometry& publish) override {
    RoboCompGenericBase::TBaseState st;
    remote_->getBaseState(st);
    const int64_t now =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
            .count();
    double x, y, yaw;
    rc::sensors::fromRoboComp({st.x, st.z, st.alpha}, x, y, yaw);
    rc::Odometry o;
    {
      std::lock_guard<std::mutex> lock(odo.mutex);
      auto& r = odo.remote_state;
      const rc::geometry::Isometry3d T = rc::geometry::fromXyzRpy(x, y, 0, 0, 0, yaw);
      const double dt = r.stamp_us > 0 ? (now - r.stamp_us) * 1e-6 : 0;
      // Speeds from RoboComp's world-frame velocity (mm/s) and rotation (rad/s, turning right).
      const double vx_w = st.advVz / 1000.0, vy_w = -st.advVx / 1000.0;
      r.v_robot = Eigen::Vector3d(std::cos(yaw) * vx_w + std::sin(yaw) * vy_w, 0, 0);
      r.w_robot = Eigen::Vector3d(0, 0, -st.rotV);
      if (dt > 0) r.distance_m += (T.translation() - r.T_odom_robot.translation()).norm();
      r.T_odom_robot = T;
      r.stamp_us = now;
      o = toSlice(r, "robocomp", odo.seq++, sigma);
    }
    publish({o});
  }
  double pollPeriodS() const override { return 0.02; }

  // RoboComp's units: mm/s, rad/s turning right.
  void setSpeed(double v_m_s, double w_rad_s) override { remote_->setSpeedBase(float(1000.0 * v_m_s), float(-w_rad_s)); }

 private:
  std::string text_;
  RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote_;
};

}  // namespace

std::unique_ptr<BaseDriver> makeRoboCompBase(rt::Component& c, rt::Peer& peer) {
  return std::make_unique<RoboCompBase>(c, peer);
}

}  // namespace rc::base
