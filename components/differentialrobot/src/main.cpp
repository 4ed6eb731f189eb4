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

struct State {
  rc::simhw::SimBasePrxPtr base;
  // `robocomp` driver: a RoboComp DifferentialRobot component that drives real hardware.
  RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote;
  rc::sensors::OdometryState remote_state;
  std::string base_text;
  rc::sensors::BaseGeometry geometry;
  double max_adv_m_s = 1.0, max_rot_rad_s = 2.0;
  std::mutex mutex;
  std::unique_ptr<rc::sensors::WheelOdometry> wheel;
  std::unique_ptr<rc::sensors::GyroOdometry> gyro;
  std::string source = "gyro3d";  // which odometry feeds RoboComp's state
  // RoboComp's corrected pose = correction * raw odometry (both in the plane).
  rc::geometry::Isometry3d T_corr = rc::geometry::Isometry3d::Identity();
  double adv_cmd = 0, rot_cmd = 0;
  bool ok = false;
  std::string error = "connecting to the base";
  int64_t seq = 0;
};

rc::geometry::Isometry3d planar(const rc::geometry::Isometry3d& T) {
  return rc::geometry::fromXyzRpy(T.translation().x(), T.translation().y(), 0, 0, 0, rc::sensors::yawOf(T));
}

class Base : public RoboCompDifferentialRobot::DifferentialRobot {
 public:
  explicit Base(State& s) : s_(s) {}

  void getBaseState(RoboCompGenericBase::TBaseState& st, const Ice::Current&) override {
    if (s_.remote) return forward([&] { s_.remote->getBaseState(st); });
    std::lock_guard<std::mutex> lock(s_.mutex);
    ensure();
    const auto& o = odom();
    const rc::geometry::Isometry3d raw = planar(o.T_odom_robot);
    const rc::geometry::Isometry3d cor = s_.T_corr * raw;
    const auto r = rc::sensors::toRoboComp(raw.translation().x(), raw.translation().y(), rc::sensors::yawOf(raw));
    const auto c = rc::sensors::toRoboComp(cor.translation().x(), cor.translation().y(), rc::sensors::yawOf(cor));
    st.x = float(r.x_mm);
    st.z = float(r.z_mm);
    st.alpha = float(r.alpha_rad);
    st.correctedX = float(c.x_mm);
    st.correctedZ = float(c.z_mm);
    st.correctedAlpha = float(c.alpha_rad);
    // Velocity in RoboComp's world frame (mm/s), rotation speed positive turning right.
    const double yaw = rc::sensors::yawOf(raw), v = o.v_robot.x();
    st.advVx = float(-1000.0 * v * std::sin(yaw));
    st.advVz = float(1000.0 * v * std::cos(yaw));
    st.rotV = float(-o.w_robot.z());
    st.isMoving = std::abs(v) > 1e-3 || std::abs(o.w_robot.z()) > 1e-3;
  }
  void getBasePose(int& x, int& z, float& alpha, const Ice::Current& c) override {
    RoboCompGenericBase::TBaseState st;
    getBaseState(st, c);
    x = int(std::lround(st.x));
    z = int(std::lround(st.z));
    alpha = st.alpha;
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
    command(adv / 1000.0, -rot);
  }
  void stopBase(const Ice::Current&) override { command(0, 0); }
  void resetOdometer(const Ice::Current&) override {
    if (s_.remote) return forward([&] { s_.remote->resetOdometer(); });
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.wheel->setPose(rc::geometry::Isometry3d::Identity());
    s_.gyro->setPose(rc::geometry::Isometry3d::Identity());
    s_.T_corr = rc::geometry::Isometry3d::Identity();
  }
  void setOdometer(RoboCompGenericBase::TBaseState st, const Ice::Current& c) override {
    if (s_.remote) return forward([&] { s_.remote->setOdometer(st); });
    if (!(std::abs(st.x) < 2e9f && std::abs(st.z) < 2e9f))
      throw HardwareFailedException("x and z must be finite mm (|v| < 2e9)");
    setOdometerPose(int(std::lround(st.x)), int(std::lround(st.z)), st.alpha, c);
  }
  void setOdometerPose(int x, int z, float alpha, const Ice::Current&) override {
    if (s_.remote) return forward([&] { s_.remote->setOdometerPose(x, z, alpha); });
    if (!std::isfinite(alpha)) throw HardwareFailedException("alpha must be finite");
    double px, py, yaw;
    rc::sensors::fromRoboComp({double(x), double(z), alpha}, px, py, yaw);
    std::lock_guard<std::mutex> lock(s_.mutex);
    const auto T = rc::geometry::fromXyzRpy(px, py, 0, 0, 0, yaw);
    // Keep the 3D attitude of the gyro odometry; set its position and heading.
    auto G = s_.gyro->state().T_odom_robot;
    const double dyaw = yaw - rc::sensors::yawOf(G);
    G.linear() = rc::geometry::Rz(dyaw) * G.linear();
    G.translation() = Eigen::Vector3d(px, py, G.translation().z());
    s_.wheel->setPose(T);
    s_.gyro->setPose(G);
    s_.T_corr = rc::geometry::Isometry3d::Identity();
  }
  void correctOdometer(int x, int z, float alpha, const Ice::Current&) override {
    if (s_.remote) return forward([&] { s_.remote->correctOdometer(x, z, alpha); });
    if (!std::isfinite(alpha)) throw HardwareFailedException("alpha must be finite");
    double px, py, yaw;
    rc::sensors::fromRoboComp({double(x), double(z), alpha}, px, py, yaw);
    std::lock_guard<std::mutex> lock(s_.mutex);
    // From now on the corrected pose follows the odometry from this corrected pose.
    s_.T_corr = rc::geometry::fromXyzRpy(px, py, 0, 0, 0, yaw) * planar(odom().T_odom_robot).inverse();
  }

 private:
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
  const rc::sensors::OdometryState& odom() const {
    if (s_.remote) return s_.remote_state;
    return s_.source == "wheel" ? s_.wheel->state() : s_.gyro->state();
  }
  void ensure() const {
    if (!s_.ok) throw HardwareFailedException(s_.error);
  }
  void command(double v, double w) {
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      ensure();
    }
    try {
      if (s_.remote)
        s_.remote->setSpeedBase(float(1000.0 * v), float(-w));  // RoboComp's units: mm/s, rad/s turning right
      else
        s_.base->setSpeed(float(v), float(w));
      std::lock_guard<std::mutex> lock(s_.mutex);
      s_.adv_cmd = v;
      s_.rot_cmd = w;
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
    State s;
    const std::string driver = cfg.str("Base.Driver", "sim");
    if (driver == "sim") {
      s.base_text = cfg.required("SimBaseProxy", "the simulator's base, e.g. 'simbase:tcp -h 127.0.0.1 -p 11000'");
      s.base = c.proxy<rc::simhw::SimBasePrx>("SimBaseProxy", "the simulator's base");
    } else if (driver == "robocomp") {
      s.base_text = cfg.required("RoboCompBaseProxy",
                                 "a RoboComp DifferentialRobot that drives the hardware, e.g. 'differentialrobot:tcp -h HOST -p 10004'");
      s.remote = c.proxy<RoboCompDifferentialRobot::DifferentialRobotPrx>("RoboCompBaseProxy", "the RoboComp base");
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
      rt::runDevice(
          c, "base",
          [&] {
            if (s.remote) {
              try {
                RoboCompGenericBase::TBaseState probe;
                s.remote->ice_timeout(2000)->getBaseState(probe);
              } catch (const std::exception& e) {
                throw std::runtime_error("RoboComp base at '" + s.base_text + "' unreachable (" + rt::describe(e) +
                                         "): start its component");
              }
              std::lock_guard<std::mutex> lock(s.mutex);
              if (!s.wheel) {
                s.wheel = std::make_unique<rc::sensors::WheelOdometry>(s.geometry);
                s.gyro = std::make_unique<rc::sensors::GyroOdometry>(s.geometry);
              }
              s.ok = true;
              rt::info("base 'robocomp' at ", s.base_text, " ready");
              return;
            }
            rc::simhw::BaseSpec spec;
            try {
              spec = s.base->getSpec();
            } catch (const std::exception& e) {
              throw std::runtime_error("simulated base at '" + s.base_text + "' unreachable (" + rt::describe(e) +
                                       "): start the simulator (tools/rc run simulator)");
            }
            std::lock_guard<std::mutex> lock(s.mutex);
            s.geometry = {spec.wheelRadiusM, spec.axisLengthM, spec.ticksPerRev};
            if (!s.wheel) {
              s.wheel = std::make_unique<rc::sensors::WheelOdometry>(s.geometry);
              s.gyro = std::make_unique<rc::sensors::GyroOdometry>(s.geometry);
            }
            s.ok = true;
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
                std::lock_guard<std::mutex> lock(s.mutex);
                auto& r = s.remote_state;
                const rc::geometry::Isometry3d T = rc::geometry::fromXyzRpy(x, y, 0, 0, 0, yaw);
                const double dt = r.stamp_us > 0 ? (now - r.stamp_us) * 1e-6 : 0;
                // Speeds from RoboComp's world-frame velocity (mm/s) and rotation (rad/s, turning right).
                const double vx_w = st.advVz / 1000.0, vy_w = -st.advVx / 1000.0;
                r.v_robot = Eigen::Vector3d(std::cos(yaw) * vx_w + std::sin(yaw) * vy_w, 0, 0);
                r.w_robot = Eigen::Vector3d(0, 0, -st.rotV);
                if (dt > 0) r.distance_m += (T.translation() - r.T_odom_robot.translation()).norm();
                r.T_odom_robot = T;
                r.stamp_us = now;
                o = toSlice(r, "robocomp", s.seq++, sigma);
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
                std::lock_guard<std::mutex> lock(s.mutex);
                const auto& ow = s.wheel->update(r.stampUs, r.leftTicks, r.rightTicks);
                const auto& og = s.gyro->update(r.stampUs, r.leftTicks, r.rightTicks, {r.gyroX, r.gyroY, r.gyroZ});
                w = toSlice(ow, "wheel", s.seq, sigma);
                g = toSlice(og, "gyro3d", s.seq, sigma);
                ++s.seq;
              }
              topic.publish<rc::OdometryTopicPrx>([&](rc::OdometryTopicPrx& pub) {
                pub.pushOdometry(g);
                pub.pushOdometry(w);
              });
            }
            c.sleepFor(0.01);
          },
          [&](const std::string& error) {
            std::lock_guard<std::mutex> lock(s.mutex);
            s.error = "the base does not answer: " + error;
            s.ok = false;
          });
    });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
