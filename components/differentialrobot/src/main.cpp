// differentialrobot: the robot's base. RoboCompDifferentialRobot and RoboCompGenericBase with
// RoboComp's units (mm, mm/s, rad; ground plane x-z, alpha the heading), and the project's
// stamped 6-DoF odometry stream (wheel and gyro-based 3D odometry) on the topic "Odometry".
#include <DifferentialRobot.h>
#include <RcOdometry.h>
#include <RcSimulator.h>

#include <rc/runtime/component.hpp>
#include <rc/runtime/topics.hpp>
#include <rc/sensors/odometry.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

namespace rt = rc::runtime;
using RoboCompGenericBase::HardwareFailedException;

namespace {

// What exists once the base has answered: the odometers (they need its wheel geometry) and the
// corrections RoboComp's calls make to them. Reached only through State::odo, i.e. through a
// check that the base is attached.
struct Odometers {
  explicit Odometers(const rc::sensors::BaseGeometry& g) : wheel(g), gyro(g) {}
  std::mutex mutex;  // guards everything below (servant threads against the acquisition thread)
  rc::sensors::WheelOdometry wheel;
  rc::sensors::GyroOdometry gyro;
  // `robocomp` driver: the remote's own odometry, converted.
  rc::sensors::OdometryState remote_state;
  // RoboComp's corrected pose = correction * raw odometry (both in the plane).
  rc::geometry::Isometry3d T_corr = rc::geometry::Isometry3d::Identity();
  double adv_cmd = 0, rot_cmd = 0;
  int64_t seq = 0;
};

struct State {
  explicit State(rt::Peer& p) : base_peer(p), odo(p) {}
  rt::Peer& base_peer;
  rt::Attached<Odometers> odo;
  rc::simhw::SimBasePrxPtr base;
  // `robocomp` driver: a RoboComp DifferentialRobot component that drives real hardware.
  RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote;
  std::string base_text;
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
      throw HardwareFailedException("the RoboComp base at '" + s_.base_text + "' does not answer: " + rt::describe(e));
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
      if (s_.remote)
        s_.remote->setSpeedBase(float(1000.0 * v), float(-w));  // RoboComp's units: mm/s, rad/s turning right
      else
        s_.base->setSpeed(float(v), float(w));
      std::lock_guard<std::mutex> lock(o.mutex);
      o.adv_cmd = v;
      o.rot_cmd = w;
    } catch (const rc::InvalidArgument& e) {
      throw HardwareFailedException(e.argument + ": " + e.reason);
    } catch (const HardwareFailedException&) {
      throw;
    } catch (const std::exception& e) {
      throw HardwareFailedException("the base at '" + s_.base_text + "' does not answer: " + rt::describe(e));
    }
  }
  State& s_;
};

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

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("differentialrobot", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    const std::string driver = cfg.str("Base.Driver", "sim");
    rt::Peer& peer = c.peer("the base", driver == "robocomp" ? "start the RoboComp base component (RoboCompBaseProxy)"
                                                             : "start the simulator (tools/rc run simulator)");
    State s(peer);
    if (driver == "sim") {
      s.base_text = cfg.required("SimBaseProxy", "the simulator's base, e.g. 'simbase:tcp -h 127.0.0.1 -p 11000'");
      s.base = c.proxy<rc::simhw::SimBasePrx>("SimBaseProxy", "the simulator's base");
    } else if (driver == "robocomp") {
      s.base_text = cfg.required("RoboCompBaseProxy",
                                 "a RoboComp DifferentialRobot that drives the hardware, e.g. 'differentialrobot:tcp -h HOST -p 10004'");
      s.remote = c.proxy<RoboCompDifferentialRobot::DifferentialRobotPrx>("RoboCompBaseProxy", "the RoboComp base");
      peer.setHint("start the RoboComp base component at '" + s.base_text + "' (RoboCompBaseProxy)");
    } else {
      throw rt::ConfigError("config key 'Base.Driver' in " + cfg.source() + " must be 'sim' or 'robocomp', got '" + driver + "'");
    }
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
    c.addParameter("Base.Driver", {driver, "string", false, {}});
    c.addParameter("Base.OdometrySource", {s.source, "string", false, {}});

    std::thread acq([&] {
      int64_t after = INT64_MIN;
      std::shared_ptr<Odometers> odo;  // this thread's handle on what s.odo publishes
      rt::runDevice(
          c, peer,
          [&] {
            if (s.remote) {
              try {
                RoboCompGenericBase::TBaseState probe;
                s.remote->ice_timeout(2000)->getBaseState(probe);
              } catch (const std::exception& e) {
                throw std::runtime_error("RoboComp base at '" + s.base_text + "' unreachable (" + rt::describe(e) +
                                         "): start its component");
              }
              if (!odo) odo = std::make_shared<Odometers>(rc::sensors::BaseGeometry{});
              s.odo.set(odo);
              rt::info("base 'robocomp' at ", s.base_text, " ready");
              return;
            }
            rc::simhw::BaseSpec spec;
            rc::simhw::WheelReadingSeq newest;
            try {
              spec = s.base->getSpec();
              newest = s.base->getReadings(INT64_MIN);
            } catch (const Ice::UnknownUserException& e) {
              // The simulator's base answers but the simulation has none (Simulator.Robot=none).
              throw std::runtime_error("the simulator at '" + s.base_text + "' refuses the base (" + e.unknown +
                                       "): start it with a robot (Simulator.Robot=robex or kenaf in etc/simulator.conf)");
            } catch (const std::exception& e) {
              throw std::runtime_error("simulated base at '" + s.base_text + "' unreachable (" + rt::describe(e) +
                                       "): start the simulator (tools/rc run simulator)");
            }
            const rc::sensors::BaseGeometry g{spec.wheelRadiusM, spec.axisLengthM, spec.ticksPerRev};
            // A simulator started again has its clock and its encoders back at zero: a new
            // odometry session (the robot is back at its start pose). Otherwise the odometry
            // goes on from the readings it missed.
            const bool restarted = after != INT64_MIN && (newest.empty() || newest.back().stampUs < after);
            if (!odo || restarted) {
              if (odo) rt::info("the simulator was restarted: odometry starts again from its start pose");
              odo = std::make_shared<Odometers>(g);
              after = INT64_MIN;
            }
            s.odo.set(odo);
            rt::info("base '", driver, "' ready (wheel radius ", spec.wheelRadiusM, " m, axis ", spec.axisLengthM, " m)");
          },
          [&] {
            if (s.remote) {
              // The remote keeps its own odometry (RoboComp's x-z plane): convert and re-publish it.
              RoboCompGenericBase::TBaseState st;
              s.remote->getBaseState(st);
              const int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                                      std::chrono::steady_clock::now().time_since_epoch())
                                      .count();
              double x, y, yaw;
              rc::sensors::fromRoboComp({st.x, st.z, st.alpha}, x, y, yaw);
              rc::Odometry o;
              {
                std::lock_guard<std::mutex> lock(odo->mutex);
                auto& r = odo->remote_state;
                const rc::geometry::Isometry3d T = rc::geometry::fromXyzRpy(x, y, 0, 0, 0, yaw);
                const double dt = r.stamp_us > 0 ? (now - r.stamp_us) * 1e-6 : 0;
                // Speeds from RoboComp's world-frame velocity (mm/s) and rotation (rad/s, turning right).
                const double vx_w = st.advVz / 1000.0, vy_w = -st.advVx / 1000.0;
                r.v_robot = Eigen::Vector3d(std::cos(yaw) * vx_w + std::sin(yaw) * vy_w, 0, 0);
                r.w_robot = Eigen::Vector3d(0, 0, -st.rotV);
                if (dt > 0) r.distance_m += (T.translation() - r.T_odom_robot.translation()).norm();
                r.T_odom_robot = T;
                r.stamp_us = now;
                o = toSlice(r, "robocomp", odo->seq++, sigma);
              }
              topic.publish<rc::OdometryTopicPrx>([&](rc::OdometryTopicPrx& pub) {
                pub.pushOdometry(o);
              });
              c.sleepFor(0.02);
              return;
            }
            const auto rs = s.base->getReadings(after);
            for (const auto& r : rs) {
              if (r.stampUs <= after) continue;
              after = r.stampUs;
              rc::Odometry w, g;
              {
                std::lock_guard<std::mutex> lock(odo->mutex);
                const auto& ow = odo->wheel.update(r.stampUs, r.leftTicks, r.rightTicks);
                const auto& og = odo->gyro.update(r.stampUs, r.leftTicks, r.rightTicks, {r.gyroX, r.gyroY, r.gyroZ});
                w = toSlice(ow, "wheel", odo->seq, sigma);
                g = toSlice(og, "gyro3d", odo->seq, sigma);
                ++odo->seq;
              }
              topic.publish<rc::OdometryTopicPrx>([&](rc::OdometryTopicPrx& pub) {
                pub.pushOdometry(g);
                pub.pushOdometry(w);
              });
            }
            c.sleepFor(0.01);
          });
    });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
