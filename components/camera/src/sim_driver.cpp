#include "sim_driver.hpp"

#include <rc/runtime/component.hpp>

namespace rc::camera {

Intrinsics fromSlice(const rc::CameraIntrinsics& c) {
  return {c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3};
}
rc::CameraIntrinsics toSlice(const Intrinsics& i) {
  return {i.width, i.height, i.fx, i.fy, i.cx, i.cy, i.k1, i.k2, i.p1, i.p2, i.k3};
}

void SimDriver::open() {
  last_id_ = -1;  // each connection is a new session: a restarted simulator counts its frames from 0 again
  try {
    intr_ = fromSlice(prx_->getIntrinsics());
  } catch (const std::exception& e) {
    throw HardwareError("simulated camera at '" + text_ + "' unreachable (" + rc::runtime::describe(e) +
                        "): start the simulator (tools/rc run simulator)");
  }
}

std::optional<Frame> SimDriver::grab(int timeout_ms) {
  try {
    rc::RgbFrame f = prx_->ice_invocationTimeout(timeout_ms + 2000)->getFrame(last_id_, timeout_ms);
    if (f.frameId <= last_id_) return std::nullopt;
    last_id_ = f.frameId;
    Frame out;
    out.stamp_us = f.stampUs;
    out.id = f.frameId;
    out.width = f.intrinsics.width;
    out.height = f.intrinsics.height;
    out.bgr = std::move(f.bgr);
    return out;
  } catch (const rc::NotAvailable&) {
    return std::nullopt;
  } catch (const std::exception& e) {
    throw HardwareError("simulated camera at '" + text_ + "': " + rc::runtime::describe(e));
  }
}

// Camera.Driver = sim: the simulator's camera (SimCameraProxy).
std::unique_ptr<CameraDriver> makeSimCamera(rc::runtime::Component& c) {
  const std::string text =
      c.config().required("SimCameraProxy", "the simulator's camera, e.g. 'simcamera:tcp -h 127.0.0.1 -p 11000'");
  return std::make_unique<SimDriver>(c.proxy<rc::simhw::SimCameraPrx>("SimCameraProxy", "the simulator's camera"),
                                     text);
}

}  // namespace rc::camera
