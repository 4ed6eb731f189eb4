#include "scip_laser_driver.hpp"

#include <rc/runtime/component.hpp>

namespace rc::laser3d {

ScipLaserDriver::ScipLaserDriver(rc::scip::Driver::Options opt) : opt_(std::move(opt)) {
  opt_.validate();
  // The spec until the sensor has told its own: a UTM-30LX.
  spec_ = rc::sensors::LaserSpec{};
}

void ScipLaserDriver::open() {
  try {
    if (!drv_) drv_ = std::make_unique<rc::scip::Driver>(opt_);
    drv_->close();
    drv_->open();
    const auto& p = drv_->params();
    rc::sensors::LaserSpec s;
    s.model = p.model;
    s.beams = drv_->beamCount();
    s.angle_min_rad = drv_->beamAngleRad(0);
    s.angle_step_rad = s.beams > 1 ? drv_->beamAngleRad(1) - drv_->beamAngleRad(0) : 0.0;
    s.beam_time_s = s.beams > 1 ? drv_->beamTimeS(1) - drv_->beamTimeS(0) : 0.0;
    s.line_period_s = rc::scip::scanPeriodS(p) * (1 + opt_.skip_scans);
    s.range_min_m = p.dmin_mm / 1000.0;
    s.range_max_m = p.dmax_mm / 1000.0;
    s.validate();
    if (have_spec_ && (s.beams != spec_.beams || s.angle_min_rad != spec_.angle_min_rad))
      throw HardwareError("the laser at " + opt_.device + " came back with another geometry (" + std::to_string(s.beams) +
                          " beams): restart laser3d");
    spec_ = s;
    have_spec_ = true;
    drv_->startStreaming();
  } catch (const rc::scip::Error& e) {
    throw HardwareError("Hokuyo at '" + opt_.device + "': " + e.what());
  } catch (const std::invalid_argument& e) {
    throw HardwareError("Hokuyo at '" + opt_.device + "': " + e.what());
  }
}

rc::sensors::LaserSpec ScipLaserDriver::spec() const { return spec_; }

std::vector<rc::sensors::RawScan> ScipLaserDriver::read(int timeout_ms) {
  std::vector<rc::sensors::RawScan> out;
  if (!drv_ || !drv_->isOpen()) throw HardwareError("Hokuyo at '" + opt_.device + "' is not connected");
  try {
    if (auto s = drv_->readScan(timeout_ms)) {
      rc::sensors::RawScan r;
      r.seq = s->seq;
      r.stamp_us = s->stamp_us;
      r.ranges_m = std::move(s->ranges_m);
      r.intensities = std::move(s->intensities);
      r.echo_counts = std::move(s->echo_counts);
      r.echo_ranges_m = std::move(s->echo_ranges_m);
      r.echo_intensities = std::move(s->echo_intensities);
      out.push_back(std::move(r));
    }
  } catch (const rc::scip::Error& e) {
    if (e.kind() == rc::scip::Error::Kind::Timeout) return out;  // resynchronises on the next read
    throw HardwareError("Hokuyo at '" + opt_.device + "': " + e.what());
  }
  return out;
}

// Laser3D.Driver = scip: a Hokuyo on Laser3D.Device (serial or TCP).
std::unique_ptr<LaserDriver> makeScipLaser(rc::runtime::Component& c) {
  auto& cfg = c.config();
  rc::scip::Driver::Options o;
  o.device = cfg.str("Laser3D.Device", "/dev/ttyACM0");
  o.intensity = cfg.flag("Laser3D.Intensity", true);
  o.multi_echo = cfg.flag("Laser3D.MultiEcho", false);
  o.cluster = cfg.integer("Laser3D.Cluster", 1);
  o.timeout_ms = cfg.integer("Laser3D.TimeoutMs", 1000);
  o.stamp_offset_us = cfg.integer("Laser3D.StampOffsetUs", 0);
  try {
    return std::make_unique<ScipLaserDriver>(o);
  } catch (const std::invalid_argument& e) {
    throw rc::runtime::ConfigError("Laser3D.* scip settings in " + cfg.source() + ": " + e.what());
  }
}

}  // namespace rc::laser3d
