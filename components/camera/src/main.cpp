// camera: an RGB camera served as RoboCompCameraSimple.CameraSimple (getImage) and rc.CameraExt
// (stamped frames with intrinsics), frames published on the IceStorm topic "RgbFrames".
#include "drivers_factory.hpp"
#include "sim_driver.hpp"

#include <CameraSimple.h>
#include <RcCamera.h>

#include <rc/runtime/component.hpp>
#include <rc/runtime/topics.hpp>

#include <atomic>
#include <mutex>
#include <thread>

namespace rt = rc::runtime;
using namespace rc::camera;

namespace {

struct State {
  std::unique_ptr<CameraDriver> driver;
  std::mutex mutex;
  std::shared_ptr<const rc::RgbFrame> last;
  std::string error = "connecting to the camera";
  std::atomic<bool> ok{false};
  Intrinsics intr;
};

class CameraSimpleI : public RoboCompCameraSimple::CameraSimple {
 public:
  explicit CameraSimpleI(State& s) : s_(s) {}
  RoboCompCameraSimple::TImage getImage(const Ice::Current&) override {
    std::shared_ptr<const rc::RgbFrame> f;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      f = s_.last;
      if (!f || !s_.ok) throw RoboCompCameraSimple::HardwareFailedException(s_.error);
    }
    RoboCompCameraSimple::TImage img;
    img.compressed = false;
    img.width = f->intrinsics.width;
    img.height = f->intrinsics.height;
    img.depth = 3;
    // RoboComp's CameraSimple carries RGB; frames here are BGR, as OpenCV gives them.
    img.image.resize(f->bgr.size());
    for (size_t i = 0; i + 2 < f->bgr.size(); i += 3) {
      img.image[i] = f->bgr[i + 2];
      img.image[i + 1] = f->bgr[i + 1];
      img.image[i + 2] = f->bgr[i];
    }
    return img;
  }

 private:
  State& s_;
};

class CameraExtI : public rc::CameraExt {
 public:
  explicit CameraExtI(State& s) : s_(s) {}
  rc::CameraIntrinsics getIntrinsics(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    return toSlice(s_.intr);
  }
  GetLastFrameMarshaledResult getLastFrame(const Ice::Current& c) override {
    std::shared_ptr<const rc::RgbFrame> f;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      if (!s_.ok) throw rc::HardwareFailed(s_.error);
      f = s_.last;
    }
    if (!f) throw rc::NotAvailable("no frame yet");
    return GetLastFrameMarshaledResult(*f, c);
  }

 private:
  State& s_;
};

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("camera", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    State s;
    s.driver = makeDriver(c);
    c.setPeriod(cfg.integer("Camera.Period", 100));
    rt::TopicPublisher topic(c, cfg.str("Camera.Topic", "RgbFrames"));
    c.adapter("CameraSimple")->add(std::make_shared<CameraSimpleI>(s), Ice::stringToIdentity("camerasimple"));
    c.adapter("CameraExt")->add(std::make_shared<CameraExtI>(s), Ice::stringToIdentity("cameraext"));
    c.addParameter("Camera.Driver", {s.driver->name(), "string", false, {}});
    c.addParameter("Camera.Device", {s.driver->device(), "string", false, {}});

    std::thread acq([&] {
      rt::runDevice(
          c, "camera",
          [&] {
            s.driver->open();
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              s.intr = s.driver->intrinsics();
            }
            s.ok = true;
            rt::info("camera '", s.driver->name(), "' at ", s.driver->device(), " ready (", s.intr.width, "x",
                     s.intr.height, ")");
          },
          [&] {
            auto f = s.driver->grab(200);
            if (!f) return;
            auto frame = std::make_shared<rc::RgbFrame>();
            frame->stampUs = f->stamp_us;
            frame->frameId = f->id;
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              frame->intrinsics = toSlice(s.intr);
            }
            frame->intrinsics.width = f->width;
            frame->intrinsics.height = f->height;
            frame->bgr = std::move(f->bgr);
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              s.last = frame;
            }
            topic.publish<rc::RgbFrameTopicPrx>([&](rc::RgbFrameTopicPrx& pub) {
              pub.pushFrame(*frame);
            });
          },
          [&](const std::string& error) {
            std::lock_guard<std::mutex> lock(s.mutex);
            s.error = error;
            s.ok = false;
          });
    });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
