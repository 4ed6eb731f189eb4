// The `sim` base driver: the simulator's wheel encoders and gyro (rc::simhw::SimBase) feed the
// component's own wheel and gyro-based 3D odometry.
#include "drivers.hpp"

#include <RcSimulator.h>

#include <rc/runtime/component.hpp>

#include <climits>

namespace rc::base {

namespace {

namespace rt = rc::runtime;

class SimBase : public BaseDriver {
 public:
  SimBase(rt::Component& c, rt::Peer& peer) {
    peer.setHint("start the simulator (tools/rc run simulator)");
    text_ = c.config().required("SimBaseProxy", "the simulator's base, e.g. 'simbase:tcp -h 127.0.0.1 -p 11000'");
    base_ = c.proxy<rc::simhw::SimBasePrx>("SimBaseProxy", "the simulator's base");
  }
  std::string name() const override { return "sim"; }
  const std::string& text() const override { return text_; }

  std::shared_ptr<Odometers> connect(std::shared_ptr<Odometers> odo) override {
    rc::simhw::BaseSpec spec;
    rc::simhw::WheelReadingSeq newest;
    try {
      spec = base_->getSpec();
      newest = base_->getReadings(INT64_MIN);
    } catch (const Ice::UnknownUserException& e) {
      // The simulator's base answers but the simulation has none (Simulator.Robot=none).
      throw std::runtime_error("the simulator at '" + text_ + "' refuses the base (" + e.unknown +
                               "): start it with a robot (Simulator.Robot=robex or kenaf in etc/simulator.conf)");
    } catch (const std::exception& e) {
      throw std::runtime_error("simulated base at '" + text_ + "' unreachable (" + rt::describe(e) +
                               "): start the simulator (tools/rc run simulator)");
    }
    const rc::sensors::BaseGeometry g{spec.wheelRadiusM, spec.axisLengthM, spec.ticksPerRev};
    // A simulator started again has its clock and its encoders back at zero: a new odometry
    // session (the robot is back at its start pose). Otherwise the odometry goes on from the
    // readings it missed.
    const bool restarted = after_ != INT64_MIN && (newest.empty() || newest.back().stampUs < after_);
    if (!odo || restarted) {
      if (odo) rt::info("the simulator was restarted: odometry starts again from its start pose");
      odo = std::make_shared<Odometers>(g);
      after_ = INT64_MIN;
    }
    rt::info("base 'sim' ready (wheel radius ", spec.wheelRadiusM, " m, axis ", spec.axisLengthM, " m)");
    return odo;
  }

  void poll(Odometers& odo, double sigma, const PublishOdometry& publish) override {
    const auto rs = base_->getReadings(after_);
    for (const auto& r : rs) {
      if (r.stampUs <= after_) continue;
      after_ = r.stampUs;
      rc::Odometry w, g;
      {
        std::lock_guard<std::mutex> lock(odo.mutex);
        const auto& ow = odo.wheel.update(r.stampUs, r.leftTicks, r.rightTicks);
        const auto& og = odo.gyro.update(r.stampUs, r.leftTicks, r.rightTicks, {r.gyroX, r.gyroY, r.gyroZ});
        w = toSlice(ow, "wheel", odo.seq, sigma);
        g = toSlice(og, "gyro3d", odo.seq, sigma);
        ++odo.seq;
      }
      publish({g, w});
    }
  }
  double pollPeriodS() const override { return 0.01; }

  void setSpeed(double v_m_s, double w_rad_s) override { base_->setSpeed(float(v_m_s), float(w_rad_s)); }

 private:
  std::string text_;
  rc::simhw::SimBasePrxPtr base_;
  int64_t after_ = INT64_MIN;  // the newest reading used
};

}  // namespace

std::unique_ptr<BaseDriver> makeSimBase(rt::Component& c, rt::Peer& peer) { return std::make_unique<SimBase>(c, peer); }

}  // namespace rc::base
