#include "v4l2_driver.hpp"

#include <rc/calibration/camera_yaml.hpp>
#include <rc/runtime/component.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <sys/stat.h>
#include <thread>

namespace rc::camera {

namespace {
int64_t nowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
bool isRegularFile(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
}  // namespace

Intrinsics readIntrinsics(const std::string& path) {
  rc::calibration::CameraYaml y;
  try {
    y = rc::calibration::readCameraYaml(path, false);  // the size may come from the device
  } catch (const rc::calibration::CameraYamlError& e) {
    throw HardwareError(std::string("intrinsics: ") + e.what());
  }
  const auto& m = y.model;
  Intrinsics in;
  in.fx = m.fx;
  in.fy = m.fy;
  in.cx = m.cx;
  in.cy = m.cy;
  in.k1 = m.k1;
  in.k2 = m.k2;
  in.p1 = m.p1;
  in.p2 = m.p2;
  in.k3 = m.k3;
  if (m.width > 0 && m.height > 0) {
    in.width = m.width;
    in.height = m.height;
  }
  return in;
}

V4l2Driver::V4l2Driver(std::string device, std::string intrinsics_file, int width, int height, double fps, bool loop)
    : device_(std::move(device)), intrinsics_file_(std::move(intrinsics_file)), width_(width), height_(height),
      fps_(fps), loop_(loop) {}

V4l2Driver::~V4l2Driver() = default;

void V4l2Driver::open() {
  cap_ = std::make_unique<cv::VideoCapture>();
  is_file_ = isRegularFile(device_);
  bool ok = false;
  try {
    const bool index = !device_.empty() && device_.find_first_not_of("0123456789") == std::string::npos;
    // A device (index or /dev/...) goes straight to V4L2: probing every backend for it (GStreamer,
    // libusb-based ones) is slow and leaves their allocations behind. Files and URLs: any backend.
    const bool device_path = device_.rfind("/dev/", 0) == 0 && !is_file_;
    ok = index         ? cap_->open(std::stoi(device_), cv::CAP_V4L2)
         : device_path ? cap_->open(device_, cv::CAP_V4L2)
                       : cap_->open(device_, cv::CAP_ANY);
  } catch (const cv::Exception& e) {
    throw HardwareError("camera '" + device_ + "': " + e.msg);
  }
  if (!ok || !cap_->isOpened())
    throw HardwareError("camera '" + device_ + "' cannot be opened (unplugged, busy, or not a video source)");
  if (!is_file_) {
    if (width_ > 0) cap_->set(cv::CAP_PROP_FRAME_WIDTH, width_);
    if (height_ > 0) cap_->set(cv::CAP_PROP_FRAME_HEIGHT, height_);
    if (fps_ > 0) cap_->set(cv::CAP_PROP_FPS, fps_);
  }
  if (!intrinsics_file_.empty()) {
    intr_ = readIntrinsics(intrinsics_file_);
  } else {
    // No calibration yet: a centred pinhole with a 60 deg horizontal field of view.
    intr_ = Intrinsics{};
    intr_.width = int(cap_->get(cv::CAP_PROP_FRAME_WIDTH));
    intr_.height = int(cap_->get(cv::CAP_PROP_FRAME_HEIGHT));
    intr_.fx = intr_.fy = intr_.width / (2 * std::tan(30 * M_PI / 180));
    intr_.cx = (intr_.width - 1) / 2.0;
    intr_.cy = (intr_.height - 1) / 2.0;
  }
  next_due_us_ = nowUs();
}

std::optional<Frame> V4l2Driver::grab(int timeout_ms) {
  if (!cap_ || !cap_->isOpened()) throw HardwareError("camera '" + device_ + "' is not open");
  if (is_file_ && fps_ > 0) {
    // A file plays at the configured rate, as a camera would deliver it.
    const int64_t wait = next_due_us_ - nowUs();
    if (wait > timeout_ms * 1000LL) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return std::nullopt;
    }
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
    next_due_us_ = std::max(next_due_us_ + int64_t(1e6 / fps_), nowUs() - 1000000);
  }
  cv::Mat img;
  bool ok = false;
  try {
    ok = cap_->read(img);
    if (!ok && is_file_ && loop_) {
      cap_->set(cv::CAP_PROP_POS_FRAMES, 0);
      ok = cap_->read(img);
    }
  } catch (const cv::Exception& e) {
    throw HardwareError("camera '" + device_ + "': " + e.msg);
  }
  if (!ok || img.empty()) {
    if (is_file_ && !loop_) throw HardwareError("video file '" + device_ + "' ended");
    throw HardwareError("camera '" + device_ + "' gave no frame (unplugged?)");
  }
  if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
  Frame f;
  f.stamp_us = nowUs();
  f.id = next_id_++;
  f.width = img.cols;
  f.height = img.rows;
  f.bgr.resize(size_t(img.cols) * img.rows * 3);
  for (int r = 0; r < img.rows; ++r) std::memcpy(f.bgr.data() + size_t(r) * img.cols * 3, img.ptr(r), size_t(img.cols) * 3);
  return f;
}

// Camera.Driver = v4l2: OpenCV's VideoCapture on Camera.Device.
std::unique_ptr<CameraDriver> makeV4l2Camera(rc::runtime::Component& c) {
  auto& cfg = c.config();
  return std::make_unique<V4l2Driver>(cfg.str("Camera.Device", "/dev/video0"), cfg.path("Camera.Intrinsics", ""),
                                      cfg.integer("Camera.Width", 640), cfg.integer("Camera.Height", 480),
                                      cfg.number("Camera.Fps", 10.0), cfg.flag("Camera.Loop", true));
}

}  // namespace rc::camera
