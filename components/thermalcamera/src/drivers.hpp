#pragma once
// What `thermalcamera` needs from its hardware: temperature frames (degC) and a pan table.
#include <rc/geometry/camera_model.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::thermal {

struct HardwareError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Frame {
  int64_t stamp_us = 0;
  int64_t id = 0;
  float pan_rad = 0;  // pan angle at exposure
  std::vector<float> temperature_c;
};

struct Pan {
  double angle = 0, target = 0;
  bool moving = false;
};

class ThermalDriver {
 public:
  virtual ~ThermalDriver() = default;
  virtual std::string name() const = 0;
  virtual std::string device() const = 0;
  virtual void open() = 0;
  virtual rc::geometry::CameraModel intrinsics() const = 0;
  virtual std::optional<Frame> grab(int timeout_ms) = 0;
  virtual void setPan(double angle_rad, double speed_rad_s) = 0;  // throws std::invalid_argument
  // Swing between min and max at speed until the next command, timed by the table itself.
  virtual void sweepPan(double min_rad, double max_rad, double speed_rad_s) = 0;  // std::invalid_argument
  virtual Pan pan() = 0;
};

}  // namespace rc::thermal
