#pragma once
// What `differentialrobot` needs from its base: a connection that yields the odometers (they need
// the wheel geometry), odometry to publish, and speed commands. The `sim` driver reads the
// simulator's wheel encoders and gyro and runs the component's own odometers; the `robocomp`
// driver is a RoboComp DifferentialRobot that keeps its own odometry, to which RoboComp's calls
// pass through.
#include <DifferentialRobot.h>
#include <RcOdometry.h>

#include <rc/geometry/pose.hpp>
#include <rc/sensors/odometry.hpp>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace rc::base {

// What exists once the base has answered: the odometers and the corrections RoboComp's calls make
// to them.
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

// An odometry state as the stream's message; sigma: position uncertainty per metre travelled
// (drivers_factory.cpp).
rc::Odometry toSlice(const rc::sensors::OdometryState& o, const std::string& source, int64_t seq, double sigma);

// Publishes messages on the odometry topic, in order, in one go.
using PublishOdometry = std::function<void(const std::vector<rc::Odometry>&)>;

class BaseDriver {
 public:
  virtual ~BaseDriver() = default;
  virtual std::string name() const = 0;
  // The base's proxy as configured (for messages).
  virtual const std::string& text() const = 0;
  // Reaches the base and returns the odometers to publish: `current` if they go on, new ones for
  // a new session. Throws std::runtime_error naming what to start.
  virtual std::shared_ptr<Odometers> connect(std::shared_ptr<Odometers> current) = 0;
  // One acquisition step: reads the base, updates `odo` under its mutex, publishes.
  virtual void poll(Odometers& odo, double sigma, const PublishOdometry& publish) = 0;
  // Seconds between polls.
  virtual double pollPeriodS() const = 0;
  // Speed command, m/s forward and rad/s counter-clockwise. Throws rc::InvalidArgument or
  // RoboCompGenericBase::HardwareFailedException when the base refuses it.
  virtual void setSpeed(double v_m_s, double w_rad_s) = 0;
  // A base with its own odometry that RoboComp's calls pass through to; null for none.
  virtual RoboCompDifferentialRobot::DifferentialRobotPrxPtr remote() const { return nullptr; }
};

}  // namespace rc::base
