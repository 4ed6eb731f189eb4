// thermalcamera: a thermal camera (degC per pixel) on a pan table, served as rc.ThermalCamera:
// frames with the pan angle at exposure, pan control, and a panorama mode that steps the table and
// stitches the frames (keeping each frame and its pan angle). Frames go out on "ThermalFrames".
#include "drivers_factory.hpp"

#include <RcCamera.h>

#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>
#include <rc/runtime/topics.hpp>
#include <rc/sensors/panorama.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace rt = rc::runtime;
using namespace rc::thermal;

namespace {

rc::CameraIntrinsics toSlice(const rc::geometry::CameraModel& p) {
  return {p.width, p.height, p.fx, p.fy, p.cx, p.cy, p.k1, p.k2, p.p1, p.p2, p.k3};
}

struct State {
  explicit State(rt::Peer& p) : cam(p) {}
  rt::Peer& cam;  // the thermal camera and its pan table (or the simulator's)
  rt::ThermalMount mount;
  std::unique_ptr<ThermalDriver> driver;
  std::mutex mutex;
  std::condition_variable cv;
  std::shared_ptr<const rc::ThermalFrame> last;
  rc::geometry::CameraModel intr;  // from the rig until the camera has answered, then the camera's
};

class ThermalCameraI : public rc::ThermalCamera {
 public:
  ThermalCameraI(State& s, rt::Component& c) : s_(s), c_(c) {}
  rc::CameraIntrinsics getIntrinsics(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    return toSlice(s_.intr);
  }
  GetLastFrameMarshaledResult getLastFrame(const Ice::Current& cur) override {
    auto f = last();
    return GetLastFrameMarshaledResult(*f, cur);
  }
  void setPan(float angle, float speed, const Ice::Current&) override {
    check(angle, speed);
    require("setPan");
    try {
      s_.driver->setPan(clampPan(angle), speed);
    } catch (const std::invalid_argument& e) {
      throw rc::InvalidArgument("angleRad", e.what());
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    }
  }
  void sweepPan(float lo, float hi, float speed, const Ice::Current&) override {
    require("sweepPan");
    check(lo, speed);
    if (!std::isfinite(hi) || hi < s_.mount.pan_min_rad - 1e-6 || hi > s_.mount.pan_max_rad + 1e-6 || !(hi > lo))
      throw rc::InvalidArgument("maxRad", "must be finite, above minRad and within the pan table's range");
    try {
      s_.driver->sweepPan(clampPan(lo), clampPan(hi), speed);
    } catch (const std::invalid_argument& e) {
      throw rc::InvalidArgument("minRad", e.what());
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    }
  }
  rc::PanStatus getPanStatus(const Ice::Current&) override {
    require("getPanStatus");
    try {
      const Pan p = s_.driver->pan();
      return {float(p.angle), float(p.target), p.moving, float(s_.mount.pan_min_rad), float(s_.mount.pan_max_rad),
              float(s_.mount.pan_max_speed_rad_s)};
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    }
  }
  rc::Panorama takePanorama(float lo, float hi, int steps, const Ice::Current&) override {
    if (!std::isfinite(lo) || lo < s_.mount.pan_min_rad - 1e-6)
      throw rc::InvalidArgument("minRad", "must be finite and within the pan table's range");
    if (!std::isfinite(hi) || hi > s_.mount.pan_max_rad + 1e-6 || !(hi > lo))
      throw rc::InvalidArgument("maxRad", "must be finite, above minRad and within the pan table's range");
    if (steps < 2 || steps > 64) throw rc::InvalidArgument("steps", "must be 2..64");
    require("takePanorama");
    std::lock_guard<std::mutex> busy(panorama_mutex_);  // one panorama at a time
    std::vector<rc::sensors::PanFrame> frames;
    rc::Panorama out;
    try {
      for (int k = 0; k < steps; ++k) {
        const double a = clampPan(lo + (hi - lo) * k / (steps - 1));
        s_.driver->setPan(a, s_.mount.pan_max_speed_rad_s);
        // Wait until the table has settled, then for a frame exposed after that.
        const auto t0 = std::chrono::steady_clock::now();
        // The table's state may lag the command (the simulator, a serial controller): wait until
        // it reports the new target, stopped at it.
        auto arrived = [&] {
          const auto st = s_.driver->pan();
          return !st.moving && std::abs(st.target - a) < 1e-3 && std::abs(st.angle - a) < 5e-3;
        };
        while (!arrived()) {
          require("takePanorama");  // the camera lost or the component stopping mid-panorama
          if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(10))
            throw rc::HardwareFailed("the pan table did not reach " + std::to_string(a) + " rad");
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        int64_t after = -1;
        {
          std::lock_guard<std::mutex> lock(s_.mutex);
          if (s_.last) after = s_.last->frameId;
        }
        std::shared_ptr<const rc::ThermalFrame> f;
        for (int skip = 0; skip < 2; ++skip) f = waitFrame(f ? f->frameId : after);  // a frame fully after arrival
        // A frame exposed before the table's reported arrival may still show it moving: a few more.
        for (int more = 0; more < 8 && std::abs(f->panRad - a) > 5e-3; ++more) f = waitFrame(f->frameId);
        frames.push_back({f->panRad, f->stampUs, std::vector<float>(f->temperatureC.begin(), f->temperatureC.end())});
        out.frames.push_back(*f);
      }
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    } catch (const std::invalid_argument& e) {
      throw rc::InvalidArgument("minRad", e.what());
    }
    rc::geometry::CameraModel cam;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      cam = s_.intr;
    }
    const auto g = rc::sensors::stitchPanorama(frames, cam, s_.mount.camera.T_body_optical());
    out.width = g.width;
    out.height = g.height;
    out.panMinRad = float(g.az_left_rad);
    out.radPerColumn = float(g.rad_per_column);
    out.elevationTopRad = float(g.el_top_rad);
    out.radPerRow = float(g.rad_per_row);
    out.temperatureC = g.temperature_c;
    return out;
  }

 private:
  void check(float angle, float speed) {
    if (!std::isfinite(angle)) throw rc::InvalidArgument("angleRad", "must be finite");
    if (angle < s_.mount.pan_min_rad - 1e-6 || angle > s_.mount.pan_max_rad + 1e-6)
      throw rc::InvalidArgument("angleRad", "is outside the pan table's range [" + std::to_string(s_.mount.pan_min_rad) +
                                                ", " + std::to_string(s_.mount.pan_max_rad) + "] rad");
    if (!std::isfinite(speed) || !(speed > 0) || speed > s_.mount.pan_max_speed_rad_s + 1e-6)
      throw rc::InvalidArgument("speedRadS", "must be > 0 and at most " + std::to_string(s_.mount.pan_max_speed_rad_s) + " rad/s");
  }
  void require(const char* op) {
    rt::refuseAs<rc::HardwareFailed>([&] { s_.cam.require(op); });
  }
  // Angles that pass the checks within float rounding are put exactly on the limits.
  double clampPan(double a) const { return std::clamp(a, s_.mount.pan_min_rad, s_.mount.pan_max_rad); }
  std::shared_ptr<const rc::ThermalFrame> last() {
    require("getLastFrame");
    std::lock_guard<std::mutex> lock(s_.mutex);
    if (!s_.last) throw rc::NotAvailable("no frame yet: the thermal camera is attached, the first frame is on its way");
    return s_.last;
  }
  // The next frame after `after`; refused as soon as the camera is lost or the component stops
  // (the acquisition thread and shutdown wake this wait).
  std::shared_ptr<const rc::ThermalFrame> waitFrame(int64_t after) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    std::unique_lock<std::mutex> lock(s_.mutex);
    while (!(s_.last && s_.last->frameId > after)) {
      lock.unlock();
      require("takePanorama");
      lock.lock();
      if (s_.cv.wait_until(lock, std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(100))) ==
              std::cv_status::timeout &&
          std::chrono::steady_clock::now() >= until)
        throw rc::HardwareFailed("takePanorama: no thermal frame for 5 s");
    }
    return s_.last;
  }
  State& s_;
  rt::Component& c_;
  std::mutex panorama_mutex_;
};

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("thermalcamera", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    rt::Peer& cam = rt::devicePeer(c, "the thermal camera", "Thermal.Driver", [&] {
      return "connect the thermal camera at Thermal.Device (" + cfg.str("Thermal.Device", "/dev/video1") + ")";
    });
    State s(cam);
    s.mount = rt::readThermalMount(cfg);
    s.driver = makeDriver(c, s.mount);
    const auto& m = s.mount.camera;
    s.intr = rc::geometry::CameraModel::fromFov(m.width, m.height, m.hfov_rad,
                                                2 * std::atan(std::tan(m.hfov_rad / 2) * m.height / m.width));
    rt::TopicPublisher topic(c, cfg.str("Thermal.Topic", "ThermalFrames"));
    c.adapter("ThermalCamera")->add(std::make_shared<ThermalCameraI>(s, c), Ice::stringToIdentity("thermalcamera"));
    c.addParameter("Thermal.Driver", {s.driver->name(), "string", false, {}});
    rt::ComponentThread acq(c, [&] {
      rt::runDevice(
          c, cam,
          [&] {
            s.driver->open();
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              s.intr = s.driver->intrinsics();
            }
            rt::info("thermal camera '", s.driver->name(), "' ready (", s.intr.width, "x", s.intr.height, ")");
          },
          [&] {
            auto f = s.driver->grab(200);
            if (!f) return;
            auto frame = std::make_shared<rc::ThermalFrame>();
            frame->stampUs = f->stamp_us;
            frame->frameId = f->id;
            frame->panRad = f->pan_rad;
            frame->temperatureC = std::move(f->temperature_c);
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              frame->intrinsics = toSlice(s.intr);
              s.last = frame;
            }
            s.cv.notify_all();
            topic.publish<rc::ThermalFrameTopicPrx>([&](rc::ThermalFrameTopicPrx& pub) {
              pub.pushFrame(*frame);
            });
          },
          [&](const std::string&) { s.cv.notify_all(); });
    });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
