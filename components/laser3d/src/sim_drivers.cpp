#include "sim_drivers.hpp"

#include "conversions.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>

namespace rc::laser3d {

using rc::runtime::describe;

SimLaserDriver::SimLaserDriver(rc::simhw::SimLaserPrxPtr prx, std::string proxy_text)
    : prx_(std::move(prx)), proxy_text_(std::move(proxy_text)) {}

void SimLaserDriver::open() {
  try {
    spec_ = fromSlice(prx_->getSpec());
    spec_.validate();
    last_seq_ = -1;
  } catch (const std::exception& e) {
    throw HardwareError("simulated laser at '" + proxy_text_ + "' unreachable (" + describe(e) +
                        "): start the simulator (tools/rc run simulator)");
  }
}

std::vector<rc::sensors::RawScan> SimLaserDriver::read(int timeout_ms) {
  rc::simhw::RawScanSeq scans;
  try {
    // The simulator holds the call until a scan is there: the timeout must outlast the wait.
    scans = prx_->ice_invocationTimeout(timeout_ms + 2000)->getScans(last_seq_, timeout_ms);
  } catch (const std::exception& e) {
    throw HardwareError("simulated laser at '" + proxy_text_ + "': " + describe(e));
  }
  std::vector<rc::sensors::RawScan> out;
  out.reserve(scans.size());
  for (auto& s : scans) {
    if (s.seq <= last_seq_) continue;
    if (last_seq_ >= 0 && s.seq > last_seq_ + 1)
      rc::runtime::warn("simulated laser: ", s.seq - last_seq_ - 1, " scans missed");
    last_seq_ = s.seq;
    out.push_back(fromSlice(std::move(s)));
  }
  return out;
}

SimActuatorDriver::SimActuatorDriver(rc::simhw::SimActuatorPrxPtr prx) : prx_(std::move(prx)) {}

template <class F>
void SimActuatorDriver::call(const char* what, F&& f) {
  try {
    f();
  } catch (const rc::InvalidArgument& e) {
    throw HardwareError(std::string("simulated actuator refused ") + what + ": " + e.argument + " " + e.reason);
  } catch (const std::exception& e) {
    throw HardwareError(std::string("simulated actuator (") + what + "): " + describe(e));
  }
}

void SimActuatorDriver::open() {
  call("getSpec", [&] { prx_->getSpec(); });
  // A new connection may be a restarted simulator whose clock starts again: take its readings
  // from the start rather than only those after the last one of the previous run.
  last_us_ = INT64_MIN;
}
void SimActuatorDriver::moveTo(double a, double s) {
  call("moveTo", [&] { prx_->moveTo(float(a), float(s)); });
}
void SimActuatorDriver::sweep(double lo, double hi, double s) {
  call("sweep", [&] { prx_->sweep(float(lo), float(hi), float(s)); });
}
void SimActuatorDriver::spin(double s) {
  call("spin", [&] { prx_->spin(float(s)); });
}
void SimActuatorDriver::halt() {
  call("halt", [&] { prx_->halt(); });
}

std::vector<rc::sensors::EncoderReading> SimActuatorDriver::readings() {
  rc::simhw::EncoderReadingSeq rs;
  call("getReadings", [&] { rs = prx_->getReadings(last_us_); });
  std::vector<rc::sensors::EncoderReading> out;
  out.reserve(rs.size());
  for (auto& r : rs) {
    if (r.stampUs <= last_us_) continue;
    last_us_ = r.stampUs;
    out.push_back({r.stampUs, r.angleRad});
  }
  return out;
}

// Laser3D.Driver = sim: the simulator's laser (SimLaserProxy).
std::unique_ptr<LaserDriver> makeSimLaser(rc::runtime::Component& c) {
  const std::string text =
      c.config().required("SimLaserProxy", "the simulator's laser, e.g. 'simlaser:tcp -h 127.0.0.1 -p 11001'");
  return std::make_unique<SimLaserDriver>(c.proxy<rc::simhw::SimLaserPrx>("SimLaserProxy", "the simulator's laser"),
                                          text);
}

// Laser3D.Actuator = sim: the simulator's actuator (SimActuatorProxy).
std::unique_ptr<ActuatorDriver> makeSimActuator(rc::runtime::Component& c, const rc::runtime::Rig&) {
  return std::make_unique<SimActuatorDriver>(c.proxy<rc::simhw::SimActuatorPrx>(
      "SimActuatorProxy", "the simulator's actuator, e.g. 'simactuator:tcp -h 127.0.0.1 -p 11001'"));
}

}  // namespace rc::laser3d
