// The `sim` driver: the simulator's SimThermal over Ice.
#include "drivers.hpp"

#include <RcSimulator.h>

#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>

namespace rc::thermal {

namespace {

rc::geometry::CameraModel fromSlice(const rc::CameraIntrinsics& c) {
  rc::geometry::CameraModel p;
  p.width = c.width;
  p.height = c.height;
  p.fx = c.fx;
  p.fy = c.fy;
  p.cx = c.cx;
  p.cy = c.cy;
  p.k1 = c.k1;
  p.k2 = c.k2;
  p.p1 = c.p1;
  p.p2 = c.p2;
  p.k3 = c.k3;
  return p;
}

class SimDriver : public ThermalDriver {
 public:
  SimDriver(rc::simhw::SimThermalPrxPtr prx, std::string text) : prx_(std::move(prx)), text_(std::move(text)) {}
  std::string name() const override { return "sim"; }
  std::string device() const override { return text_; }
  void open() override {
    last_ = -1;  // each connection is a new session: a restarted simulator counts its frames from 0 again
    try {
      intr_ = fromSlice(prx_->getIntrinsics());
    } catch (const std::exception& e) {
      throw HardwareError("simulated thermal camera at '" + text_ + "' unreachable (" + rc::runtime::describe(e) +
                          "): start the simulator (tools/rc run simulator)");
    }
  }
  rc::geometry::CameraModel intrinsics() const override { return intr_; }
  std::optional<Frame> grab(int timeout_ms) override {
    try {
      rc::ThermalFrame f = prx_->ice_invocationTimeout(timeout_ms + 2000)->getFrame(last_, timeout_ms);
      if (f.frameId <= last_) return std::nullopt;
      last_ = f.frameId;
      return Frame{f.stampUs, f.frameId, f.panRad, std::move(f.temperatureC)};
    } catch (const rc::NotAvailable&) {
      return std::nullopt;
    } catch (const std::exception& e) {
      throw HardwareError("simulated thermal camera at '" + text_ + "': " + rc::runtime::describe(e));
    }
  }
  void setPan(double a, double s) override {
    try {
      prx_->setPan(float(a), float(s));
    } catch (const rc::InvalidArgument& e) {
      throw std::invalid_argument(e.argument + ": " + e.reason);
    } catch (const std::exception& e) {
      throw HardwareError("simulated pan table: " + rc::runtime::describe(e));
    }
  }
  void sweepPan(double lo, double hi, double s) override {
    try {
      prx_->sweepPan(float(lo), float(hi), float(s));
    } catch (const rc::InvalidArgument& e) {
      throw std::invalid_argument(e.argument + ": " + e.reason);
    } catch (const std::exception& e) {
      throw HardwareError("simulated pan table: " + rc::runtime::describe(e));
    }
  }
  Pan pan() override {
    try {
      auto st = prx_->getPanStatus();
      return {st.panRad, st.targetRad, st.moving};
    } catch (const std::exception& e) {
      throw HardwareError("simulated pan table: " + rc::runtime::describe(e));
    }
  }

 private:
  rc::simhw::SimThermalPrxPtr prx_;
  std::string text_;
  rc::geometry::CameraModel intr_;
  int64_t last_ = -1;
};

}  // namespace

// Thermal.Driver = sim: the simulator's thermal camera and pan table (SimThermalProxy).
std::unique_ptr<ThermalDriver> makeSimThermal(rc::runtime::Component& c, const rc::runtime::ThermalMount&) {
  const std::string text = c.config().required(
      "SimThermalProxy", "the simulator's thermal camera, e.g. 'simthermal:tcp -h 127.0.0.1 -p 11000'");
  return std::make_unique<SimDriver>(
      c.proxy<rc::simhw::SimThermalPrx>("SimThermalProxy", "the simulator's thermal camera"), text);
}

}  // namespace rc::thermal
