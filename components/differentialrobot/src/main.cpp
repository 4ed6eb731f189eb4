// differentialrobot: the robot's base. RoboCompDifferentialRobot and RoboCompGenericBase with
// RoboComp's units (mm, mm/s, rad; ground plane x-z, alpha the heading), and the project's
// stamped 6-DoF odometry stream (wheel and gyro-based 3D odometry) on the topic "Odometry".
#include "drivers_factory.hpp"

#include <DifferentialRobot.h>
#include <RcOdometry.h>

#include <rc/runtime/component.hpp>
#include <rc/runtime/topics.hpp>
#include <rc/sensors/odometry.hpp>

#include <cmath>
#include <mutex>
#include <thread>

namespace rt = rc::runtime;
using RoboCompGenericBase::HardwareFailedException;

namespace {

using rc::base::Odometers;

// The odometers are reached only through State::odo, i.e. through a check that the base is attached.
struct State {
  explicit State(rt::Peer& p) : base_peer(p), odo(p) {}
  rt::Peer& base_peer;
  rt::Attached<Odometers> odo;
  std::unique_ptr<rc::base::BaseDriver> driver;
  // `robocomp` driver: the RoboComp base RoboComp's calls pass through to (null otherwise).
  RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote;
  double max_adv_m_s = 1.0, max_rot_rad_s = 2.0;
  std::string source = "gyro3d";  // which odometry feeds RoboComp's state
};

rc::geometry::Isometry3d planar(const rc::geometry::Isometry3d& T) {
  return rc::geometry::fromXyzRpy(T.translation().x(), T.translation().y(), 0, 0, 0, rc::sensors::yawOf(T));
}

// Every operation runs through serve(): a call the base's state cannot serve (never attached,
// lost, shutting down) is refused with HardwareFailedException naming the state and what to start.
class Base : public RoboCompDifferentialRobot::DifferentialRobot {
 public:
  explicit Base(State& s) : s_(s) {}

  void getBaseState(RoboCompGenericBase::TBaseState& st, const Ice::Current&) override {
    serve("getBaseState", [&](Odometers& o) {
      if (s_.remote) return forward([&] { s_.remote->getBaseState(st); });
      std::lock_guard<std::mutex> lock(o.mutex);
      st = stateOf(o);
    });
  }
  void getBasePose(int& x, int& z, float& alpha, const Ice::Current&) override {
    serve("getBasePose", [&](Odometers& o) {
      RoboCompGenericBase::TBaseState st;
      if (s_.remote) {
        forward([&] { s_.remote->getBaseState(st); });
      } else {
        std::lock_guard<std::mutex> lock(o.mutex);
        st = stateOf(o);
      }
      x = int(std::lround(st.x));
      z = int(std::lround(st.z));
      alpha = st.alpha;
    });
  }
  void setSpeedBase(float adv, float rot, const Ice::Current&) override {
    if (!std::isfinite(adv)) throw HardwareFailedException("adv must be a finite speed in mm/s, got " + std::to_string(adv));
    if (!std::isfinite(rot)) throw HardwareFailedException("rot must be a finite speed in rad/s, got " + std::to_string(rot));
    if (std::abs(adv) > 1000.0 * s_.max_adv_m_s + 1e-3)
      throw HardwareFailedException("adv " + std::to_string(adv) + " mm/s is above the maximum " +
                                    std::to_string(1000.0 * s_.max_adv_m_s) + " mm/s");
    if (std::abs(rot) > s_.max_rot_rad_s + 1e-6)
      throw HardwareFailedException("rot " + std::to_string(rot) + " rad/s is above the maximum " +
                                    std::to_string(s_.max_rot_rad_s) + " rad/s");
    serve("setSpeedBase", [&](Odometers& o) { command(o, adv / 1000.0, -rot); });
  }
  void stopBase(const Ice::Current&) override {
    serve("stopBase", [&](Odometers& o) { command(o, 0, 0); });
  }
  void resetOdometer(const Ice::Current&) override {
    serve("resetOdometer", [&](Odometers& o) {
      if (s_.remote) return forward([&] { s_.remote->resetOdometer(); });
      std::lock_guard<std::mutex> lock(o.mutex);
      o.wheel.setPose(rc::geometry::Isometry3d::Identity());
      o.gyro.setPose(rc::geometry::Isometry3d::Identity());
      o.T_corr = rc::geometry::Isometry3d::Identity();
    });
  }
  void setOdometer(RoboCompGenericBase::TBaseState st, const Ice::Current&) override {
    if (!(std::abs(st.x) < 2e9f && std::abs(st.z) < 2e9f))
      throw HardwareFailedException("x and z must be finite mm (|v| < 2e9)");
    if (!std::isfinite(st.alpha)) throw HardwareFailedException("alpha must be finite");
    serve("setOdometer", [&](Odometers& o) {
      if (s_.remote) return forward([&] { s_.remote->setOdometer(st); });
      setPose(o, int(std::lround(st.x)), int(std::lround(st.z)), st.alpha);
    });
  }
  void setOdometerPose(int x, int z, float alpha, const Ice::Current&) override {
    if (!std::isfinite(alpha)) throw HardwareFailedException("alpha must be finite");
    serve("setOdometerPose", [&](Odometers& o) {
      if (s_.remote) return forward([&] { s_.remote->setOdometerPose(x, z, alpha); });
      setPose(o, x, z, alpha);
    });
  }
  void correctOdometer(int x, int z, float alpha, const Ice::Current&) override {
    if (!std::isfinite(alpha)) throw HardwareFailedException("alpha must be finite");
    serve("correctOdometer", [&](Odometers& o) {
      if (s_.remote) return forward([&] { s_.remote->correctOdometer(x, z, alpha); });
      double px, py, yaw;
      rc::sensors::fromRoboComp({double(x), double(z), alpha}, px, py, yaw);
      std::lock_guard<std::mutex> lock(o.mutex);
      // From now on the corrected pose follows the odometry from this corrected pose.
      o.T_corr = rc::geometry::fromXyzRpy(px, py, 0, 0, 0, yaw) * planar(odom(o).T_odom_robot).inverse();
    });
  }

 private:
  template <class F>
  void serve(const char* op, F&& body) {
    rt::refuseAs<HardwareFailedException>([&] { body(*s_.odo.require(op)); });
  }
  // The `robocomp` driver passes RoboComp's calls through: the remote has the same units and semantics.
  template <class F>
  void forward(F&& f) {
    try {
      f();
    } catch (const HardwareFailedException&) {
      throw;
    } catch (const std::exception& e) {
      throw HardwareFailedException("the RoboComp base at '" + s_.driver->text() + "' does not answer: " + rt::describe(e));
    }
  }
  const rc::sensors::OdometryState& odom(const Odometers& o) const {
    return s_.source == "wheel" ? o.wheel.state() : o.gyro.state();
  }
  RoboCompGenericBase::TBaseState stateOf(const Odometers& o) const {
    RoboCompGenericBase::TBaseState st;
    const auto& od = odom(o);
    const rc::geometry::Isometry3d raw = planar(od.T_odom_robot);
    const rc::geometry::Isometry3d cor = o.T_corr * raw;
    const auto r = rc::sensors::toRoboComp(raw.translation().x(), raw.translation().y(), rc::sensors::yawOf(raw));
    const auto c = rc::sensors::toRoboComp(cor.translation().x(), cor.translation().y(), rc::sensors::yawOf(cor));
    st.x = float(r.x_mm);
    st.z = float(r.z_mm);
    st.alpha = float(r.alpha_rad);
    st.correctedX = float(c.x_mm);
    st.correctedZ = float(c.z_mm);
    st.correctedAlpha = float(c.alpha_rad);
    // Velocity in RoboComp's world frame (mm/s), rotation speed positive turning right.
    const double yaw = rc::sensors::yawOf(raw), v = od.v_robot.x();
    st.advVx = float(-1000.0 * v * std::sin(yaw));
    st.advVz = float(1000.0 * v * std::cos(yaw));
    st.rotV = float(-od.w_robot.z());
    st.isMoving = std::abs(v) > 1e-3 || std::abs(od.w_robot.z()) > 1e-3;
    return st;
  }
  void setPose(Odometers& o, int x, int z, float alpha) {
    double px, py, yaw;
    rc::sensors::fromRoboComp({double(x), double(z), alpha}, px, py, yaw);
    std::lock_guard<std::mutex> lock(o.mutex);
    const auto T = rc::geometry::fromXyzRpy(px, py, 0, 0, 0, yaw);
    // Keep the 3D attitude of the gyro odometry; set its position and heading.
    auto G = o.gyro.state().T_odom_robot;
    const double dyaw = yaw - rc::sensors::yawOf(G);
    G.linear() = rc::geometry::Rz(dyaw) * G.linear();
    G.translation() = Eigen::Vector3d(px, py, G.translation().z());
    o.wheel.setPose(T);
    o.gyro.setPose(G);
    o.T_corr = rc::geometry::Isometry3d::Identity();
  }
  void command(Odometers& o, double v, double w) {
    try {
      s_.driver->setSpeed(v, w);
      std::lock_guard<std::mutex> lock(o.mutex);
      o.adv_cmd = v;
      o.rot_cmd = w;
    } catch (const rc::InvalidArgument& e) {
      throw HardwareFailedException(e.argument + ": " + e.reason);
    } catch (const HardwareFailedException&) {
      throw;
    } catch (const std::exception& e) {
      throw HardwareFailedException("the base at '" + s_.driver->text() + "' does not answer: " + rt::describe(e));
    }
  }
  State& s_;
};

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("differentialrobot", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    // The driver sets the peer's hint: what to start for its base.
    rt::Peer& peer = c.peer("the base", "start the base that Base.Driver names");
    State s(peer);
    s.driver = rc::base::makeDriver(c, peer);
    s.remote = s.driver->remote();
    s.max_adv_m_s = cfg.number("Base.MaxAdv", 1.0);
    s.max_rot_rad_s = cfg.number("Base.MaxRot", 2.0);
    s.source = cfg.str("Base.OdometrySource", "gyro3d");
    if (s.source != "wheel" && s.source != "gyro3d")
      throw rt::ConfigError("config key 'Base.OdometrySource' must be 'wheel' or 'gyro3d'");
    const double sigma = cfg.number("Base.OdometrySigmaPerMetre", 0.02);
    rt::TopicPublisher topic(c, cfg.str("Base.Topic", "Odometry"));
    auto servant = std::make_shared<Base>(s);
    c.adapter("DifferentialRobot")->add(servant, Ice::stringToIdentity("differentialrobot"));
    c.adapter("GenericBase")->add(servant, Ice::stringToIdentity("genericbase"));
    c.addParameter("Base.Driver", {s.driver->name(), "string", false, {}});
    c.addParameter("Base.OdometrySource", {s.source, "string", false, {}});

    const rc::base::PublishOdometry publish = [&](const std::vector<rc::Odometry>& msgs) {
      topic.publish<rc::OdometryTopicPrx>([&](rc::OdometryTopicPrx& pub) {
        for (const auto& m : msgs) pub.pushOdometry(m);
      });
    };

    rt::ComponentThread acq(c, [&] {
      std::shared_ptr<Odometers> odo;  // this thread's handle on what s.odo publishes
      rt::runDevice(
          c, peer,
          [&] {
            odo = s.driver->connect(odo);
            s.odo.set(odo);
          },
          [&] {
            s.driver->poll(*odo, sigma, publish);
            c.sleepFor(s.driver->pollPeriodS());
          });
    });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
