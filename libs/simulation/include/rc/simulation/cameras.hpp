#pragma once
// The simulated cameras: each renders its frames in its own thread at its rate in simulated time,
// from the robot's true pose at the exposure stamp. Free of Ice.
#include <rc/simulation/world.hpp>

#include <rc/simulation/actuator.hpp>
#include <rc/simulation/render.hpp>

#include <atomic>
#include <deque>
#include <functional>
#include <thread>

namespace rc::simulator {

struct CameraFrame {
  int64_t id = 0;
  int64_t stamp_us = 0;
  double pan_rad = 0;
  std::vector<uint8_t> bgr;         // RGB camera
  std::vector<float> temperature_c;  // thermal camera
};

class CameraSim {
 public:
  struct Config {
    bool thermal = false;
    rc::sim::CameraModel model;
    double fps = 10;
    rc::geometry::Isometry3d T_robot_mount = rc::geometry::Isometry3d::Identity();  // RGB: the camera body; thermal: the pan base
    rc::geometry::Isometry3d T_mount_optical = rc::geometry::Isometry3d::Identity();  // RGB: body->optical; thermal: pan head->optical
    rc::sim::ThermalSensor sensor;
    rc::sim::ActuatorConfig pan;  // thermal only
  };
  // sleep(s) returns true when the simulation stops.
  CameraSim(World& world, Config cfg, std::function<double()> time_scale, std::function<bool(double)> sleep);
  ~CameraSim();
  void start();
  void stop();

  // The next frame with id > after, waiting up to wait_ms: in order while it is kept (the last
  // kKeepS seconds of frames), so a client that is briefly slower than the camera loses nothing;
  // after < 0 gives the newest.
  static constexpr double kKeepS = 2.0;
  std::shared_ptr<const CameraFrame> frameAfter(int64_t after, int wait_ms);
  const Config& config() const { return cfg_; }
  int64_t framesRendered() const { return rendered_.load(); }
  // The stamp of the next frame to render: every frame before it has been rendered.
  int64_t nextFrameUs() const { return next_us_.load(); }
  int64_t periodUs() const;
  // Frames skipped because rendering fell behind by more than two periods (0 under a paced clock).
  int64_t framesSkipped() const { return skipped_.load(); }
  // Frames a client asked for in order after they had left the kept history (it fell behind by
  // more than kKeepS): lost unread.
  int64_t framesExpired() const { return expired_.load(); }

  // Pan table (thermal): throws std::invalid_argument.
  void setPan(double angle, double speed);
  // Swing between lo and hi at speed until the next command (throws std::invalid_argument).
  void sweepPan(double lo, double hi, double speed);
  struct PanState {
    double angle, target;
    bool moving;
  };
  PanState pan();
  rc::geometry::Isometry3d T_world_optical(int64_t t_us);

 private:
  void loop();
  World& world_;
  Config cfg_;
  std::function<double()> scale_;
  std::function<bool(double)> sleep_;
  rc::sim::Renderer renderer_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<const CameraFrame>> kept_;
  size_t keep_frames_ = 2;
  rc::sim::ActuatorModel pan_;
  double pan_target_ = 0;
  int64_t last_cmd_us_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> rendered_{0};
  std::atomic<int64_t> skipped_{0};
  std::atomic<int64_t> expired_{0};
  std::atomic<int64_t> next_us_;
  std::thread thread_;
};

}  // namespace rc::simulator
