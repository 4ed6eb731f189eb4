// simulator: stands in for the robot's hardware. It owns the scene, the clock and the true poses,
// and serves the simulated laser and actuator to laser3d's `sim` drivers, plus ground truth.
#include <rc/simulation/cameras.hpp>
#include <rc/simulation/clock.hpp>
#include <rc/simulation/world.hpp>

#include <RcSimulator.h>

#include <rc/calibration/camera_yaml.hpp>
#include <rc/runtime/pose.hpp>
#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>

#include <chrono>
#include <cmath>
#include <thread>

namespace rt = rc::runtime;
using rc::simulator::World;

namespace {

using rc::runtime::toSlice;

// Simulated time: time_scale x wall time, held while a simulated sensor lags (clock.hpp).
using Clock = rc::simulator::PacedClock;

// std::invalid_argument messages from the models read "argument: why"; split them for the caller.
[[noreturn]] void rethrowInvalid(const std::invalid_argument& e) {
  const std::string m = e.what();
  const auto colon = m.find(':');
  if (colon != std::string::npos && colon < 40) throw rc::InvalidArgument(m.substr(0, colon), m.substr(colon + 2));
  throw rc::InvalidArgument("", m);
}

class SimLaserI : public rc::simhw::SimLaser {
 public:
  explicit SimLaserI(World& w) : w_(w) {}
  rc::simhw::LaserSpec getSpec(const Ice::Current&) override {
    const auto& m = w_.config().laser;
    return {m.model,
            m.beams,
            float(m.angle_min_rad),
            float(m.angle_step_rad),
            float(m.beam_time_s),
            float(m.line_period_s),
            float(m.range_min_m),
            float(m.range_max_m)};
  }
  rc::simhw::RawScanSeq getScans(long long afterSeq, int waitMs, const Ice::Current&) override {
    auto scans = w_.scansAfter(afterSeq, std::clamp(waitMs, 0, 2000));
    rc::simhw::RawScanSeq out(scans.size());
    for (size_t i = 0; i < scans.size(); ++i) {
      out[i].seq = scans[i]->seq;
      out[i].stampUs = scans[i]->stamp_us;
      out[i].rangesM = scans[i]->ranges_m;
      out[i].intensities = scans[i]->intensities;
      out[i].echoCounts.assign(scans[i]->echo_counts.begin(), scans[i]->echo_counts.end());
      out[i].echoRangesM = scans[i]->echo_ranges_m;
      out[i].echoIntensities = scans[i]->echo_intensities;
    }
    return out;
  }

 private:
  World& w_;
};

class SimActuatorI : public rc::simhw::SimActuator {
 public:
  SimActuatorI(World& w, Clock& c, rt::ActuatorLimits lim) : w_(w), clock_(c), lim_(std::move(lim)) {}
  rc::simhw::ActuatorSpec getSpec(const Ice::Current&) override {
    return {lim_.kind,
            float(lim_.min_rad),
            float(lim_.max_rad),
            float(lim_.max_speed_rad_s),
            float(lim_.max_accel_rad_s2),
            float(lim_.encoder_resolution_rad),
            float(lim_.reading_period_s)};
  }
  void moveTo(float a, float s, const Ice::Current&) override {
    try {
      w_.moveTo(clock_.now(), a, s);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  void sweep(float lo, float hi, float s, const Ice::Current&) override {
    try {
      w_.sweep(clock_.now(), lo, hi, s);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  void spin(float s, const Ice::Current&) override {
    try {
      w_.spin(clock_.now(), s);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  void halt(const Ice::Current&) override { w_.halt(clock_.now()); }
  rc::simhw::EncoderReadingSeq getReadings(long long afterUs, const Ice::Current&) override {
    auto rs = w_.readingsAfter(afterUs);
    rc::simhw::EncoderReadingSeq out(rs.size());
    for (size_t i = 0; i < rs.size(); ++i) out[i] = {rs[i].stamp_us, rs[i].angle_rad};
    return out;
  }

 private:
  World& w_;
  Clock& clock_;
  rt::ActuatorLimits lim_;
};

class SimControlI : public rc::simhw::SimControl {
 public:
  SimControlI(World& w, Clock& c) : w_(w), clock_(c) {}
  void setCameras(rc::simulator::CameraSim* rgb, rc::simulator::CameraSim* thermal) {
    rgb_ = rgb;
    thermal_ = thermal;
  }
  rc::Pose getCameraPose(std::string camera, long long stampUs, const Ice::Current&) override {
    rc::simulator::CameraSim* cam = camera == "rgb" ? rgb_ : camera == "thermal" ? thermal_ : nullptr;
    if (camera != "rgb" && camera != "thermal") throw rc::InvalidArgument("camera", "must be 'rgb' or 'thermal'");
    if (!cam) throw rc::NotAvailable("the " + camera + " camera is disabled in this simulation");
    const int64_t keep = int64_t(w_.config().keep_s * 1e6);
    if (stampUs > w_.now() || stampUs < w_.now() - keep)
      throw rc::NotAvailable("stamp " + std::to_string(stampUs) + " is outside the kept window");
    try {  // the robot's history may start later than the window (start-up): a typed error, not Unknown
      return toSlice(cam->T_world_optical(stampUs));
    } catch (const std::out_of_range& e) {
      throw rc::NotAvailable(e.what());
    }
  }
  void setPaused(bool paused, const Ice::Current&) override {
    clock_.setPaused(paused);
    rt::info(paused ? "paused" : "running");
  }
  void pauseAt(long long stampUs, const Ice::Current&) override {
    clock_.pauseAt(stampUs);
    rt::info("pausing at ", stampUs * 1e-6, " s");
  }
  rc::simhw::SimStatus getStatus(const Ice::Current&) override {
    return {w_.now(),
            clock_.scale(),
            w_.scene().name(),
            w_.scansProduced(),
            rgb_ ? rgb_->framesRendered() : 0,
            thermal_ ? thermal_->framesRendered() : 0,
            (rgb_ ? rgb_->framesSkipped() : 0) + (thermal_ ? thermal_->framesSkipped() : 0),
            clock_.heldUs(),
            w_.scansExpired(),
            (rgb_ ? rgb_->framesExpired() : 0) + (thermal_ ? thermal_->framesExpired() : 0)};
  }
  rc::Pose getLaserPose(long long stampUs, const Ice::Current&) override {
    const int64_t keep = int64_t(w_.config().keep_s * 1e6);
    if (stampUs > w_.now() || stampUs < w_.now() - keep)
      throw rc::NotAvailable("stamp " + std::to_string(stampUs) + " is outside the kept window [" +
                             std::to_string(w_.now() - keep) + ", " + std::to_string(w_.now()) + "] us");
    try {
      return toSlice(w_.T_world_laser(stampUs));
    } catch (const std::out_of_range& e) {
      throw rc::NotAvailable(e.what());
    }
  }
  rc::Pose getRobotPose(long long stampUs, const Ice::Current&) override {
    const int64_t keep = int64_t(w_.config().keep_s * 1e6);
    if (stampUs > w_.now() || stampUs < w_.now() - keep)
      throw rc::NotAvailable("stamp " + std::to_string(stampUs) + " is outside the kept window");
    try {
      return toSlice(w_.T_world_robot(stampUs));
    } catch (const std::out_of_range& e) {
      throw rc::NotAvailable(e.what());
    }
  }
  rc::FloatSeq distanceToSurfaces(rc::FloatSeq xyz, const Ice::Current&) override {
    if (xyz.size() % 3 != 0)
      throw rc::InvalidArgument("xyz", std::to_string(xyz.size()) + " floats is not a whole number of x, y, z points");
    rc::FloatSeq out(xyz.size() / 3);
    for (size_t i = 0; i < out.size(); ++i)
      out[i] = float(w_.scene().distanceToSurface(Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2])));
    return out;
  }
  rc::simhw::ObjectBoxSeq getObjectBoxes(const Ice::Current&) override {
    rc::simhw::ObjectBoxSeq out;
    for (const auto& n : w_.scene().namedBounds()) {
      const auto& b = n.bounds;
      out.push_back({n.name, b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), n.primitives});
    }
    return out;
  }

 private:
  World& w_;
  Clock& clock_;
  rc::simulator::CameraSim* rgb_ = nullptr;
  rc::simulator::CameraSim* thermal_ = nullptr;
};

rc::sim::CameraModel readCameraModel(const std::string& path) {
  try {
    return rc::calibration::readCameraYaml(path).model;
  } catch (const rc::calibration::CameraYamlError& e) {
    throw rt::ConfigError(std::string("Simulator.Camera.Intrinsics: ") + e.what());
  }
}

rc::CameraIntrinsics toSlice(const rc::sim::CameraModel& m) {
  return {m.width, m.height, m.fx, m.fy, m.cx, m.cy, m.k1, m.k2, m.p1, m.p2, m.k3};
}

class SimCameraI : public rc::simhw::SimCamera {
 public:
  explicit SimCameraI(rc::simulator::CameraSim& c) : c_(c) {}
  rc::CameraIntrinsics getIntrinsics(const Ice::Current&) override { return toSlice(c_.config().model); }
  rc::RgbFrame getFrame(long long afterId, int waitMs, const Ice::Current&) override {
    auto f = c_.frameAfter(afterId, std::clamp(waitMs, 0, 2000));
    if (!f) throw rc::NotAvailable("no frame after " + std::to_string(afterId) + " yet");
    return {f->stamp_us, f->id, toSlice(c_.config().model), f->bgr};
  }

 private:
  rc::simulator::CameraSim& c_;
};

class SimThermalI : public rc::simhw::SimThermal {
 public:
  explicit SimThermalI(rc::simulator::CameraSim& c) : c_(c) {}
  rc::CameraIntrinsics getIntrinsics(const Ice::Current&) override { return toSlice(c_.config().model); }
  rc::ThermalFrame getFrame(long long afterId, int waitMs, const Ice::Current&) override {
    auto f = c_.frameAfter(afterId, std::clamp(waitMs, 0, 2000));
    if (!f) throw rc::NotAvailable("no frame after " + std::to_string(afterId) + " yet");
    return {f->stamp_us, f->id, toSlice(c_.config().model), float(f->pan_rad), f->temperature_c};
  }
  void setPan(float a, float s, const Ice::Current&) override {
    try {
      c_.setPan(a, s);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  void sweepPan(float lo, float hi, float s, const Ice::Current&) override {
    try {
      c_.sweepPan(lo, hi, s);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  rc::PanStatus getPanStatus(const Ice::Current&) override {
    const auto p = c_.pan();
    const auto& a = c_.config().pan;
    return {float(p.angle), float(p.target), p.moving, float(a.min_angle_rad), float(a.max_angle_rad),
            float(a.max_speed_rad_s)};
  }

 private:
  rc::simulator::CameraSim& c_;
};

class SimBaseI : public rc::simhw::SimBase {
 public:
  SimBaseI(World& w, Clock& c) : w_(w), clock_(c) {}
  rc::simhw::BaseSpec getSpec(const Ice::Current&) override {
    if (!w_.hasBase()) throw Ice::UnknownUserException(__FILE__, __LINE__, "this simulation has no moving base");
    const auto& e = w_.config().encoders;
    const auto& r = *w_.config().robot;
    return {e.wheel_radius_m, e.axis_length_m, e.ticks_per_rev, r.max_advance_m_s, r.max_rotation_rad_s,
            w_.config().base_period_s};
  }
  void setSpeed(float v, float w, const Ice::Current&) override {
    try {
      w_.setBaseSpeed(clock_.now(), v, w);
    } catch (const std::invalid_argument& e) {
      rethrowInvalid(e);
    }
  }
  rc::simhw::WheelReadingSeq getReadings(long long afterUs, const Ice::Current&) override {
    auto rs = w_.baseReadingsAfter(afterUs);
    rc::simhw::WheelReadingSeq out(rs.size());
    for (size_t i = 0; i < rs.size(); ++i)
      out[i] = {rs[i].stamp_us, rs[i].left_ticks, rs[i].right_ticks, rs[i].gyro_rad_s.x(), rs[i].gyro_rad_s.y(),
                rs[i].gyro_rad_s.z()};
    return out;
  }

 private:
  World& w_;
  Clock& clock_;
};

rc::sim::ActuatorConfig actuatorConfig(const rt::ActuatorLimits& lim) {
  rc::sim::ActuatorConfig a = lim.kind == "rotating" ? rc::sim::ActuatorConfig::rotating() : rc::sim::ActuatorConfig::nodding();
  a.min_angle_rad = lim.min_rad;
  a.max_angle_rad = lim.max_rad;
  a.max_speed_rad_s = lim.max_speed_rad_s;
  a.max_accel_rad_s2 = lim.max_accel_rad_s2;
  a.encoder_resolution_rad = lim.encoder_resolution_rad;
  a.initial_angle_rad = lim.kind == "rotating" ? 0.0 : std::clamp(0.0, lim.min_rad, lim.max_rad);
  return a;
}

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("simulator", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    const rt::Rig rig = rt::readRig(cfg);
    rc::simulator::WorldConfig wc;
    const std::string scene_path = cfg.path("Simulator.Scene", "scenes/lab-room.scene");
    try {
      wc.scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
    } catch (const std::exception& e) {
      throw rt::ConfigError(std::string("Simulator.Scene: ") + e.what());
    }
    wc.laser.seed = uint64_t(cfg.integer("Simulator.Seed", 1));
    wc.laser.range_noise_sigma_m = cfg.number("Simulator.Laser.NoiseSigma", wc.laser.range_noise_sigma_m);
    wc.laser.divergence_rad = cfg.number("Simulator.Laser.Divergence", wc.laser.divergence_rad);
    wc.laser.sub_rays = cfg.integer("Simulator.Laser.SubRays", wc.laser.sub_rays);
    wc.laser.multi_echo = cfg.flag("Simulator.Laser.MultiEcho", wc.laser.multi_echo);
    wc.actuator = actuatorConfig(rig.actuator);
    wc.reading_period_s = rig.actuator.reading_period_s;
    wc.chain = rig.chain;
    wc.T_robot_head = rig.T_robot_head;
    try {
      wc.T_world_robot = rc::geometry::parseXyzRpy(cfg.str("Simulator.RobotPose", "0 0 0 0 0 0"));
    } catch (const std::exception& e) {
      throw rt::ConfigError(std::string("Simulator.RobotPose: ") + e.what());
    }
    c.setPeriod(cfg.integer("Simulator.Period", 100));
    const double scale = cfg.number("Simulator.TimeScale", 1.0);
    if (!(scale > 0 && scale <= 1000)) throw rt::ConfigError("Simulator.TimeScale must be in (0, 1000]");
    const std::string robot = cfg.str("Simulator.Robot", "none");
    if (robot == "kenaf" || robot == "robex") {
      wc.robot = robot == "kenaf" ? rc::sim::RobotConfig::kenaf() : rc::sim::RobotConfig::robex();
      wc.encoders = rc::sim::WheelEncoderConfig::typicalFor(*wc.robot);
      wc.encoders.seed = wc.laser.seed;
      wc.gyro.seed = wc.laser.seed + 1;
      wc.gyro.rate_hz = 50;
      if (!cfg.flag("Simulator.OdometryNoise", true)) {
        wc.encoders = wc.encoders.withoutNoise();
        wc.gyro = wc.gyro.withoutNoise();
      }
      const std::string path = cfg.path("Simulator.Path", "");
      if (!path.empty()) {
        try {
          wc.path = rc::sim::Path::load(path);
        } catch (const std::exception& e) {
          throw rt::ConfigError(std::string("Simulator.Path: ") + e.what());
        }
      }
    } else if (robot != "none") {
      throw rt::ConfigError("config key 'Simulator.Robot' in " + cfg.source() + " must be none, kenaf or robex");
    }
    World world(wc);
    // Started paused, the clock waits at exactly wc.start_us for SimControl.setPaused(false)
    // (docs/simulation.md).
    Clock clock(wc.start_us, scale, Clock::WallClock::now, cfg.flag("Simulator.StartPaused", false));
    rt::info("scene '", wc.scene->name(), "' from ", scene_path, ": ", wc.scene->primitives().size(), " primitives");

    auto adapter = c.adapter("Simulator");
    adapter->add(std::make_shared<SimLaserI>(world), Ice::stringToIdentity("simlaser"));
    adapter->add(std::make_shared<SimActuatorI>(world, clock, rig.actuator), Ice::stringToIdentity("simactuator"));
    auto control = std::make_shared<SimControlI>(world, clock);
    adapter->add(control, Ice::stringToIdentity("simcontrol"));

    // Cameras, each rendering in its own thread.
    auto sleeper = [&](double sec) { return c.sleepFor(sec); };
    auto scale_fn = [&] { return scale; };
    std::unique_ptr<rc::simulator::CameraSim> rgb, thermal;
    if (cfg.flag("Simulator.Camera.Enabled", true)) {
      const auto m = rt::readCameraMount(cfg);
      rc::simulator::CameraSim::Config cc;
      cc.model = rc::sim::CameraModel::fromFov(m.width, m.height, m.hfov_rad,
                                               2 * std::atan(std::tan(m.hfov_rad / 2) * m.height / m.width));
      // A calibrated webcam: intrinsics and distortion from an OpenCV YAML file.
      const std::string intr = cfg.path("Simulator.Camera.Intrinsics", "");
      if (!intr.empty()) cc.model = readCameraModel(intr);
      cc.fps = cfg.number("Simulator.Camera.Fps", 10.0);
      cc.T_robot_mount = m.T_robot_body;
      cc.T_mount_optical = m.T_body_optical();
      rgb = std::make_unique<rc::simulator::CameraSim>(world, cc, scale_fn, sleeper);
      adapter->add(std::make_shared<SimCameraI>(*rgb), Ice::stringToIdentity("simcamera"));
    }
    if (cfg.flag("Simulator.Thermal.Enabled", true)) {
      const auto m = rt::readThermalMount(cfg);
      rc::simulator::CameraSim::Config cc;
      cc.thermal = true;
      cc.model = rc::sim::CameraModel::fromFov(m.camera.width, m.camera.height, m.camera.hfov_rad,
                                               2 * std::atan(std::tan(m.camera.hfov_rad / 2) * m.camera.height / m.camera.width));
      cc.fps = cfg.number("Simulator.Thermal.Fps", 8.0);
      cc.T_robot_mount = m.T_robot_pan;
      cc.T_mount_optical = m.camera.T_robot_body * m.camera.T_body_optical();
      cc.sensor.seed = wc.laser.seed + 2;
      // The microbolometer's non-uniformity (docs/scenes.md, "Thermal camera errors"); 0 = flat.
      cc.sensor.vignetting_c = cfg.number("Simulator.Thermal.VignettingC", cc.sensor.vignetting_c);
      cc.sensor.fixed_pattern_sigma_c = cfg.number("Simulator.Thermal.FixedPatternSigmaC", cc.sensor.fixed_pattern_sigma_c);
      cc.sensor.drift_sigma_c_per_min = cfg.number("Simulator.Thermal.DriftSigmaCPerMin", cc.sensor.drift_sigma_c_per_min);
      cc.sensor.ffc_interval_s = cfg.number("Simulator.Thermal.FfcIntervalS", cc.sensor.ffc_interval_s);
      try {
        cc.sensor.validate();
      } catch (const std::invalid_argument& e) {
        throw rt::ConfigError(std::string("Simulator.Thermal: ") + e.what());
      }
      cc.pan = rc::sim::ActuatorConfig::nodding();
      cc.pan.min_angle_rad = m.pan_min_rad;
      cc.pan.max_angle_rad = m.pan_max_rad;
      cc.pan.max_speed_rad_s = m.pan_max_speed_rad_s;
      cc.pan.max_accel_rad_s2 = m.pan_max_accel_rad_s2;
      cc.pan.encoder_resolution_rad = m.pan_resolution_rad;
      cc.pan.initial_angle_rad = 0;
      thermal = std::make_unique<rc::simulator::CameraSim>(world, cc, scale_fn, sleeper);
      adapter->add(std::make_shared<SimThermalI>(*thermal), Ice::stringToIdentity("simthermal"));
    }
    adapter->add(std::make_shared<SimBaseI>(world, clock), Ice::stringToIdentity("simbase"));
    control->setCameras(rgb.get(), thermal.get());
    // The clock waits for the laser and the cameras (a line and a frame period of slack), so a
    // slow machine slows the simulation instead of losing data.
    if (cfg.flag("Simulator.PacedClock", true)) {
      clock.addProducer([&world] { return world.nextScanUs(); }, world.scanSlackUs());
      for (auto* cam : {rgb.get(), thermal.get()})
        if (cam) clock.addProducer([cam] { return cam->nextFrameUs(); }, cam->periodUs());
    }
    if (rgb) rgb->start();
    if (thermal) thermal->start();

    rt::ComponentThread sim(c, [&] {
      while (!c.stopping()) {
        try {
          world.advanceTo(clock.now());
        } catch (const std::exception& e) {
          rt::error("simulation stopped: ", e.what());
          c.shutdown();
          break;
        }
        const auto wake = clock.wallAt(world.nextEventUs());
        const double wait = std::chrono::duration<double>(wake - std::chrono::steady_clock::now()).count();
        if (wait > 0) c.sleepFor(std::min(wait, 0.1));
      }
      world.wakeAll();
    }, [&] { world.wakeAll(); });
    const int rc = c.run();
    world.wakeAll();
    sim.join();
    rt::info("simulated ", (world.now() - wc.start_us) * 1e-6, " s at ", clock.achievedScale(), "x (asked ", scale,
             "x; held ", clock.heldUs() * 1e-6, " s waiting for the sensors); frames skipped: rgb ",
             rgb ? rgb->framesSkipped() : 0, ", thermal ", thermal ? thermal->framesSkipped() : 0);
    if (rgb) rgb->stop();
    if (thermal) thermal->stop();
    return rc;
  });
}
