#pragma once
// The sensor rig as values: the 3D laser (kinematic chain, where its head sits, the actuator's
// limits) and the cameras' mounts, read from the `Rig.*` keys of a rig file (etc/rigs/*.conf):
//   Rig.Kind            nodding | rotating
//   Rig.HeadFromJoint   x y z roll pitch yaw (m, rad)        default identity
//   Rig.JointAxis       ax ay az                             nodding: 1 0 0, rotating: 0 0 1
//   Rig.JointFromLaser  x y z roll pitch yaw                 nodding: identity
//   Rig.Beta, Rig.L     rotating only, if JointFromLaser is not given: tilt (rad), offset (m)
//   Rig.RobotFromHead   x y z roll pitch yaw                 where the head sits on the robot
//   Rig.Actuator.MinAngle / MaxAngle (rad), MaxSpeed (rad/s), MaxAccel (rad/s^2),
//   Rig.Actuator.EncoderResolution (rad), Rig.Actuator.ReadingPeriod (s)
//   Rig.Camera.* / Rig.Thermal.*                             the mounts (readCameraMount, readThermalMount)
// The keys come through RigKeys: the components' Ice config (rc::runtime) and a plain properties
// file (PropertiesFile, for offline tools) both provide it.
#include <rc/geometry/kinematics.hpp>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace rc::geometry {

// A bad or unreadable rig key; the message names the key and the source.
struct RigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ActuatorLimits {
  std::string kind = "nodding";
  double min_rad = -1.6;
  double max_rad = 1.6;
  double max_speed_rad_s = 2.0;
  double max_accel_rad_s2 = 10.0;
  double encoder_resolution_rad = 2.0 * 3.14159265358979323846 / 25000.0;
  double reading_period_s = 0.005;
  void validate() const;  // throws RigError naming the key
};

struct Rig {
  KinematicChain chain;
  Isometry3d T_robot_head = Isometry3d::Identity();
  ActuatorLimits actuator;
};

// A camera's mount. Poses are given for the camera's body (x forward, y left, z up); the optical
// frame (OpenCV: x right, y down, z forward) follows, rolled a quarter turn about the optical axis
// for a portrait-mounted camera.
struct CameraMount {
  Isometry3d T_robot_body = Isometry3d::Identity();  // RGB: on the robot
  bool portrait = false;
  int width = 640, height = 480;
  double hfov_rad = 1.0;  // across `width`
  Isometry3d T_body_optical() const;
};

struct ThermalMount {
  Isometry3d T_robot_pan = Isometry3d::Identity();  // the pan table's base
  CameraMount camera;  // T_robot_body here is the camera body on the pan head (T_pan_body)
  double pan_min_rad = -M_PI / 2, pan_max_rad = M_PI / 2, pan_max_speed_rad_s = 2.0, pan_max_accel_rad_s2 = 8.0;
  double pan_resolution_rad = 2 * M_PI / 4096;  // Dynamixel-class servo
};

// Where the Rig.* values come from. A missing (or empty) key gives the default. The typed getters
// throw RigError naming the key when the value does not parse.
class RigKeys {
 public:
  virtual ~RigKeys() = default;
  virtual bool has(const std::string& key) const = 0;
  virtual std::string str(const std::string& key, const std::string& def) = 0;
  virtual double number(const std::string& key, double def) = 0;
  virtual int integer(const std::string& key, int def) = 0;
  virtual bool flag(const std::string& key, bool def) = 0;
  virtual std::string source() const = 0;  // for messages: the file the keys came from
};

// Throw RigError naming the key and the source.
Rig readRig(RigKeys& keys);
CameraMount readCameraMount(RigKeys& keys);
ThermalMount readThermalMount(RigKeys& keys);

// A properties file (`key = value` lines, `#` comments, `\#` `\=` `\\` escapes, as Ice writes
// them) as RigKeys; numbers parse as the components' config parses them (std::stod, the whole
// value, finite).
class PropertiesFile : public RigKeys {
 public:
  // Throws RigError if the file cannot be read.
  static PropertiesFile load(const std::string& path);
  void set(const std::string& key, const std::string& value);  // overrides (empty = unset)

  bool has(const std::string& key) const override;
  std::string str(const std::string& key, const std::string& def) override;
  double number(const std::string& key, double def) override;
  int integer(const std::string& key, int def) override;
  bool flag(const std::string& key, bool def) override;
  std::string source() const override { return path_; }

 private:
  std::string path_;
  std::map<std::string, std::string> values_;
};

}  // namespace rc::geometry
