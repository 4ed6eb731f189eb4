// The `y16` driver: a radiometric camera exposed by V4L2 as 16-bit Y16, raw -> degC by a linear
// law, on an open-loop pan servo.
#include "drivers.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>
#include <rc/simulation/actuator.hpp>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

namespace rc::thermal {

namespace {

int64_t nowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

class Y16Driver : public ThermalDriver {
 public:
  // device: a V4L2 path or index, or a printf pattern of 16-bit PNG frames ("raw_%04d.png", raw
  // counts as the camera gives them), played at fps and looped, for replaying a camera's output.
  Y16Driver(std::string device, rc::geometry::CameraModel intr, double raw_offset, double raw_scale,
            const rc::runtime::ThermalMount& m, double fps)
      : device_(std::move(device)), intr_(intr), raw_offset_(raw_offset), raw_scale_(raw_scale),
        sequence_(device_.find('%') != std::string::npos), period_us_(fps > 0 ? int64_t(1e6 / fps) : 0),
        pan_(panConfig(m)) {}
  std::string name() const override { return "y16"; }
  std::string device() const override { return device_; }
  void open() override {
    cap_ = std::make_unique<cv::VideoCapture>();
    const bool index = !device_.empty() && device_.find_first_not_of("0123456789") == std::string::npos;
    bool ok = false;
    try {
      ok = sequence_ ? cap_->open(device_, cv::CAP_IMAGES)
                     : index ? cap_->open(std::stoi(device_), cv::CAP_V4L2) : cap_->open(device_);
      if (ok && !sequence_) {
        cap_->set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('Y', '1', '6', ' '));
        cap_->set(cv::CAP_PROP_CONVERT_RGB, 0);
      }
    } catch (const cv::Exception& e) {
      throw HardwareError("thermal camera '" + device_ + "': " + e.msg);
    }
    if (!ok || !cap_->isOpened()) throw HardwareError("thermal camera '" + device_ + "' cannot be opened");
  }
  rc::geometry::CameraModel intrinsics() const override { return intr_; }
  std::optional<Frame> grab(int) override {
    cv::Mat raw;
    try {
      if (sequence_) {
        // A file source runs at the configured rate, as the camera would, and loops at its end.
        const int64_t due = next_us_ == 0 ? nowUs() : next_us_;
        while (nowUs() < due) std::this_thread::sleep_for(std::chrono::microseconds(std::min<int64_t>(due - nowUs(), 20000)));
        next_us_ = std::max(due + period_us_, nowUs());
        if (!cap_->read(raw) || raw.empty()) {
          cap_->open(device_, cv::CAP_IMAGES);
          cap_->read(raw);
        }
      } else {
        cap_->read(raw);
      }
      if (raw.empty()) throw HardwareError("thermal camera '" + device_ + "' gave no frame");
    } catch (const cv::Exception& e) {
      throw HardwareError("thermal camera '" + device_ + "': " + e.msg);
    }
    if (raw.depth() != CV_16U || raw.channels() != 1)
      throw HardwareError("thermal camera '" + device_ + "' does not deliver 16-bit Y16 frames");
    if (raw.cols != intr_.width || raw.rows != intr_.height)
      throw HardwareError("thermal camera '" + device_ + "' gives " + std::to_string(raw.cols) + "x" +
                          std::to_string(raw.rows) + " frames, the rig says " + std::to_string(intr_.width) + "x" +
                          std::to_string(intr_.height) + " (Rig.Thermal.Width/Height)");
    Frame f;
    f.stamp_us = nowUs();
    f.id = next_id_++;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      f.pan_rad = float(pan_.angleAt(f.stamp_us));
    }
    f.temperature_c.resize(size_t(raw.rows) * raw.cols);
    for (int r = 0; r < raw.rows; ++r) {
      const uint16_t* p = raw.ptr<uint16_t>(r);
      for (int c = 0; c < raw.cols; ++c)
        f.temperature_c[size_t(r) * raw.cols + c] = float((p[c] - raw_offset_) / raw_scale_);
    }
    return f;
  }
  void setPan(double a, double s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    pan_.moveTo(std::max(nowUs(), last_cmd_ + 1), a, s);
    last_cmd_ = nowUs();
    target_ = a;
  }
  void sweepPan(double lo, double hi, double s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    pan_.sweep(std::max(nowUs(), last_cmd_ + 1), lo, hi, s);
    last_cmd_ = nowUs();
    target_ = hi;
  }
  Pan pan() override {
    std::lock_guard<std::mutex> lock(mutex_);
    const int64_t t = nowUs();
    return {pan_.angleAt(t), target_, !pan_.reachedTarget(t)};
  }

 private:
  static rc::sim::ActuatorConfig panConfig(const rc::runtime::ThermalMount& m) {
    rc::sim::ActuatorConfig a = rc::sim::ActuatorConfig::nodding();
    a.min_angle_rad = m.pan_min_rad;
    a.max_angle_rad = m.pan_max_rad;
    a.max_speed_rad_s = m.pan_max_speed_rad_s;
    a.max_accel_rad_s2 = m.pan_max_accel_rad_s2;
    a.encoder_resolution_rad = m.pan_resolution_rad;
    a.initial_angle_rad = 0;
    return a;
  }
  std::string device_;
  rc::geometry::CameraModel intr_;
  double raw_offset_, raw_scale_;
  std::unique_ptr<cv::VideoCapture> cap_;
  bool sequence_ = false;
  int64_t period_us_ = 0, next_us_ = 0;
  std::mutex mutex_;
  rc::sim::ActuatorModel pan_;
  int64_t last_cmd_ = 0;
  double target_ = 0;
  int64_t next_id_ = 0;
};

}  // namespace

// Thermal.Driver = y16: Thermal.Device, with the rig's thermal camera geometry and pan table.
std::unique_ptr<ThermalDriver> makeY16Thermal(rc::runtime::Component& c, const rc::runtime::ThermalMount& m) {
  auto& cfg = c.config();
  auto intr = rc::geometry::CameraModel::fromFov(
      m.camera.width, m.camera.height, m.camera.hfov_rad,
      2 * std::atan(std::tan(m.camera.hfov_rad / 2) * m.camera.height / m.camera.width));
  // Optris-style law by default: degC = (raw - 1000) / 10.
  return std::make_unique<Y16Driver>(cfg.str("Thermal.Device", "/dev/video1"), intr,
                                     cfg.number("Thermal.RawOffset", 1000), cfg.number("Thermal.RawScale", 10), m,
                                     cfg.number("Thermal.Fps", 8));
}

}  // namespace rc::thermal
