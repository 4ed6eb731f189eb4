#include "sim_capture.hpp"

#include <rc/simulation/world.hpp>

#include <rc/geometry/rig.hpp>
#include <rc/sensors/line_assembly.hpp>
#include <rc/sensors/odometry.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/terrain.hpp>

#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace rc::experiments {

Eigen::Isometry3d Capture::T_robot_thermal(double pan) const {
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  P.linear() = rc::geometry::Rz(pan);
  return T_robot_pan * P * T_pan_thermal;
}

std::vector<std::pair<std::string, std::int64_t>> pathScanMarks(const std::string& scene_file,
                                                                  const std::string& path_file,
                                                                  std::int64_t t0_us) {
  auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_file));
  const auto path = rc::sim::Path::load(path_file);
  auto rc = rc::sim::RobotConfig::kenaf();
  rc::sim::RobotSim robot = rc::sim::RobotSim::fromPath(rc, rc::sim::Terrain::fromScene(scene), path, t0_us);
  robot.runPath(t0_us + 3'600'000'000LL);
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& m : robot.scanMarks()) out.emplace_back(m.label, m.stamp_us);
  return out;
}

namespace {

rc::geometry::Rig loadRig(const std::string& file, const std::vector<std::pair<std::string, std::string>>& overrides,
                          rc::geometry::CameraMount& cam, rc::geometry::ThermalMount& th) {
  auto keys = rc::geometry::PropertiesFile::load(file);
  for (const auto& [k, v] : overrides) keys.set(k, v);
  auto rig = rc::geometry::readRig(keys);
  cam = rc::geometry::readCameraMount(keys);
  th = rc::geometry::readThermalMount(keys);
  return rig;
}

rc::geometry::CameraModel modelOf(int w, int h, double hfov) {
  return rc::geometry::CameraModel::fromFov(w, h, hfov, 2 * std::atan(std::tan(hfov / 2) * h / w));
}

double panAt(const CaptureConfig& c, std::int64_t t_us) {
  if (c.pan_at_us) return c.pan_at_us(t_us);
  if (!(c.pan_sweep_rad > 0)) return c.pan_rad;
  const double s = std::fmod((t_us - kWorldStartUs) * 1e-6 / c.pan_sweep_period_s, 1.0);
  const double tri = s < 0.5 ? 4 * s - 1 : 3 - 4 * s;  // -1 .. 1 .. -1
  return c.pan_rad + c.pan_sweep_rad * tri;
}

}  // namespace

Capture capture(const CaptureConfig& cfg, const std::function<void(std::int64_t)>& progress,
                const std::function<void(Capture&, std::int64_t)>& on_step) {
  Capture out;
  rc::geometry::CameraMount cam;
  rc::geometry::ThermalMount th;
  auto rig = loadRig(cfg.rig_file, cfg.rig_overrides, cam, th);
  if (cfg.rig_truth) {
    rig.chain = cfg.rig_truth->rig.chain;
    rig.T_robot_head = cfg.rig_truth->rig.T_robot_head;
  }
  out.scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(cfg.scene_file));

  rc::simulator::WorldConfig wc;
  wc.scene = out.scene;
  wc.laser.seed = cfg.seed;
  if (!cfg.laser_noise) wc.laser.range_noise_sigma_m = 0;
  wc.laser.multi_echo = cfg.laser_echoes;
  wc.actuator = rig.actuator.kind == "rotating" ? rc::sim::ActuatorConfig::rotating() : rc::sim::ActuatorConfig::nodding();
  wc.actuator.min_angle_rad = rig.actuator.min_rad;
  wc.actuator.max_angle_rad = rig.actuator.max_rad;
  wc.actuator.max_speed_rad_s = rig.actuator.max_speed_rad_s;
  wc.actuator.max_accel_rad_s2 = rig.actuator.max_accel_rad_s2;
  wc.actuator.encoder_resolution_rad = rig.actuator.encoder_resolution_rad;
  wc.actuator.initial_angle_rad = 0;
  wc.reading_period_s = rig.actuator.reading_period_s;
  wc.chain = rig.chain;
  wc.T_robot_head = rig.T_robot_head;
  wc.start_us = kWorldStartUs;
  wc.keep_s = 3.0;
  wc.robot = rc::sim::RobotConfig::kenaf();
  wc.robot->history_s = 30;
  wc.encoders = rc::sim::WheelEncoderConfig::typicalFor(*wc.robot);
  wc.encoders.seed = cfg.seed;
  wc.gyro.seed = cfg.seed + 1;
  wc.gyro.rate_hz = 50;
  if (!cfg.odometry_noise) {
    wc.encoders = wc.encoders.withoutNoise();
    wc.gyro = wc.gyro.withoutNoise();
  }
  if (!cfg.path_file.empty()) {
    wc.path = rc::sim::Path::load(cfg.path_file);
    wc.T_world_robot = rc::geometry::fromXyzRpy(wc.path->start_x_m, wc.path->start_y_m, 0, 0, 0, wc.path->start_yaw_rad);
  }
  rc::simulator::World world(wc);

  out.spec.model = wc.laser.model;
  out.spec.beams = wc.laser.beams;
  out.spec.angle_min_rad = wc.laser.angle_min_rad;
  out.spec.angle_step_rad = wc.laser.angle_step_rad;
  out.spec.beam_time_s = wc.laser.beam_time_s;
  out.spec.line_period_s = wc.laser.line_period_s;
  out.spec.range_min_m = wc.laser.range_min_m;
  out.spec.range_max_m = wc.laser.range_max_m;
  out.chain = rig.chain;
  out.T_robot_head = rig.T_robot_head;
  out.T_robot_rgb = cam.T_robot_body * cam.T_body_optical();
  out.rgb_model = modelOf(cam.width, cam.height, cam.hfov_rad);
  out.T_robot_pan = th.T_robot_pan;
  out.T_pan_thermal = th.camera.T_robot_body * th.camera.T_body_optical();
  out.thermal_model = modelOf(th.camera.width, th.camera.height, th.camera.hfov_rad);
  double pan_resolution = 0;
  std::int64_t clock_offset_us = 0;
  if (cfg.rig_truth) {
    const SimRig& t = cfg.rig_truth->rig;
    out.T_robot_rgb = t.T_robot_rgb;
    out.rgb_model = t.rgb_model;
    out.T_robot_pan = t.T_robot_pan;
    out.T_pan_thermal = t.T_pan_thermal;
    out.thermal_model = t.thermal_model;
    pan_resolution = th.pan_resolution_rad;
    if (cfg.thermal_clock_offset) clock_offset_us = std::llround(cfg.rig_truth->thermal_clock_offset_s * 1e6);
  }
  if (wc.path && cfg.scan_marks) out.scan_marks = pathScanMarks(cfg.scene_file, cfg.path_file, wc.start_us);

  rc::sensors::JointFitConfig jf = cfg.joint_fit;
  if (!(jf.resolution_rad > 0)) jf.resolution_rad = rig.actuator.encoder_resolution_rad;
  rc::sensors::LineAssembler lines(out.spec, 5.0, rig.actuator.kind == "rotating", jf);
  const rc::sensors::BaseGeometry geo{wc.encoders.wheel_radius_m, wc.encoders.axis_length_m, wc.encoders.ticks_per_rev};
  rc::sensors::GyroOdometry gyro(geo);
  rc::sensors::WheelOdometry wheel(geo);
  // The odometer is set to the true start pose: the odometry frame starts on the world frame.
  gyro.setPose(world.T_world_robot(wc.start_us));
  Eigen::Isometry3d T_period = world.T_world_robot(wc.start_us);
  bool period_started = false;
  std::int64_t period_l = 0, period_r = 0, period_t = 0;
  wheel.setPose(world.T_world_robot(wc.start_us));

  rc::sim::Renderer renderer(out.scene);
  rc::sim::ThermalSensor sensor;
  sensor.seed = cfg.seed + 2;
  sensor.samples_per_axis = cfg.thermal_samples_per_axis;
  if (cfg.rig_truth) sensor = realThermalSensor(cfg.seed + 2, cfg.thermal_samples_per_axis);

  world.spin(wc.start_us, cfg.table_speed_rad_s);
  const std::int64_t step = 100'000;
  const std::int64_t th_period = cfg.thermal_fps > 0 ? std::llround(1e6 / cfg.thermal_fps) : 0;
  const std::int64_t rgb_period = cfg.rgb_fps > 0 ? std::llround(1e6 / cfg.rgb_fps) : 0;
  std::int64_t next_th = wc.start_us + (th_period ? th_period : 0), next_rgb = wc.start_us + (rgb_period ? rgb_period : 0);
  std::int64_t th_id = 0, rgb_id = 0, scan_seq = -1, reading_after = INT64_MIN, base_after = INT64_MIN;
  std::int64_t next_progress = wc.start_us;
  const int nb = out.spec.beams;
  std::unordered_map<std::int64_t, std::vector<BeamTruth>> truth_by_seq;
  for (std::int64_t t = wc.start_us + step; t <= cfg.t_end_us + 200'000; t += step) {
    world.advanceTo(t);
    for (const auto& b : world.baseReadingsAfter(base_after)) {
      base_after = b.stamp_us;
      const auto& g = gyro.update(b.stamp_us, b.left_ticks, b.right_ticks, b.gyro_rad_s);
      const auto& w = wheel.update(b.stamp_us, b.left_ticks, b.right_ticks);
      if (period_started && b.stamp_us > period_t) {
        const double k = 2 * M_PI * geo.wheel_radius_m / geo.ticks_per_rev;
        const double ds = 0.5 * double((b.left_ticks - period_l) + (b.right_ticks - period_r)) * k;
        const Eigen::Vector3d phi = b.gyro_rad_s * ((b.stamp_us - period_t) * 1e-6);
        const double a = phi.norm();
        Eigen::Matrix3d dR = Eigen::Matrix3d::Identity(), dRh = Eigen::Matrix3d::Identity();
        if (a > 1e-12) {
          dR = Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
          dRh = Eigen::AngleAxisd(0.5 * a, phi / a).toRotationMatrix();
        }
        const double chord = a > 1e-9 ? std::sin(0.5 * a) / (0.5 * a) : 1.0;
        T_period.translation() += T_period.linear() * dRh * Eigen::Vector3d(ds * chord, 0, 0);
        T_period.linear() = T_period.linear() * dR;
      }
      period_started = true;
      period_l = b.left_ticks;
      period_r = b.right_ticks;
      period_t = b.stamp_us;
      if (b.stamp_us >= cfg.t_begin_us - 1'000'000 && b.stamp_us <= cfg.t_end_us + 1'000'000)
        out.odom.push_back({b.stamp_us, g.T_odom_robot, w.T_odom_robot, T_period, world.T_world_robot(b.stamp_us)});
    }
    for (const auto& r : world.readingsAfter(reading_after)) {
      reading_after = r.stamp_us;
      lines.addReading({r.stamp_us, r.angle_rad});
    }
    for (const auto& s : world.scansAfter(scan_seq, 0, 1 << 20)) {
      scan_seq = s->seq;
      rc::sensors::RawScan raw;
      raw.seq = s->seq;
      raw.stamp_us = s->stamp_us;
      raw.ranges_m = s->ranges_m;
      raw.intensities = s->intensities;
      raw.echo_counts = s->echo_counts;  // empty without cfg.laser_echoes
      raw.echo_ranges_m = s->echo_ranges_m;
      raw.echo_intensities = s->echo_intensities;
      if (s->stamp_us >= cfg.t_begin_us && s->stamp_us <= cfg.t_end_us) {
        lines.addScan(std::move(raw));
        if (cfg.beam_truth) {
          auto& tv = truth_by_seq[s->seq];
          const auto& m = world.config().laser;
          for (int i = 0; i < nb; ++i) {
            const std::int64_t tb = s->stamp_us + m.beamOffsetUs(i);
            const Eigen::Isometry3d T = world.T_world_laser(tb);
            const double b = m.beamAngle(i);
            const Eigen::Vector3d d = T.linear() * Eigen::Vector3d(std::cos(b), std::sin(b), 0);
            BeamTruth bt;
            if (auto h = out.scene->cast(T.translation(), d, m.range_max_m)) {
              bt.primitive = h->primitive;
              bt.x = float(h->point.x());
              bt.y = float(h->point.y());
              bt.z = float(h->point.z());
              const auto a = rc::sim::appearanceAt(*out.scene, *h);
              bt.emissivity = float(a.emissivity);
              bt.temperature_c = float(a.temperature_c);
            }
            tv.push_back(bt);
          }
        }
      }
    }
    while (auto l = lines.next()) out.lines.push_back(std::move(*l));
    // Frames due in this step, rendered at their true poses.
    while (th_period && next_th <= t) {
      if (next_th >= cfg.t_begin_us - 500'000 && next_th <= cfg.t_end_us + 500'000) {
        ThermalShot f;
        f.id = th_id;
        f.exposure_us = next_th;
        f.stamp_us = next_th + clock_offset_us;
        f.pan_true_rad = panAt(cfg, next_th);
        f.pan_rad = quantise(f.pan_true_rad, pan_resolution);
        f.T_world_optical_true = world.T_world_robot(next_th) * out.T_robot_thermal(f.pan_true_rad);
        f.celsius.resize(size_t(out.thermal_model.width) * out.thermal_model.height);
        renderer.renderThermal(f.T_world_optical_true, out.thermal_model, sensor, next_th, f.celsius.data());
        out.thermal.push_back(std::move(f));
      }
      ++th_id;
      next_th += th_period;
    }
    while (rgb_period && next_rgb <= t) {
      if (next_rgb >= cfg.t_begin_us - 500'000 && next_rgb <= cfg.t_end_us + 500'000) {
        RgbShot f;
        f.id = rgb_id;
        f.stamp_us = next_rgb;
        f.T_world_optical_true = world.T_world_robot(next_rgb) * out.T_robot_rgb;
        f.bgr.resize(size_t(out.rgb_model.width) * out.rgb_model.height * 3);
        renderer.renderRgb(f.T_world_optical_true, out.rgb_model, f.bgr.data());
        out.rgb.push_back(std::move(f));
      }
      ++rgb_id;
      next_rgb += rgb_period;
    }
    if (on_step) on_step(out, t);
    if (progress && t >= next_progress) {
      progress(t);
      next_progress += 10'000'000;
    }
  }
  if (cfg.beam_truth) {
    out.truth.reserve(out.lines.size() * size_t(nb));
    for (const auto& l : out.lines) {
      auto it = truth_by_seq.find(l.seq);
      if (it == truth_by_seq.end()) throw std::logic_error("capture: no truth for line " + std::to_string(l.seq));
      out.truth.insert(out.truth.end(), it->second.begin(), it->second.end());
    }
  }
  return out;
}

rc::fusion::LaserLineData toLineData(rc::sensors::Line&& line, const rc::sensors::LaserSpec& spec, int sweep_id) {
  rc::fusion::LaserLineData d;
  d.stamp_us = line.stamp_us;
  d.seq = line.seq;
  d.sweep_id = sweep_id;
  d.beam_time_s = spec.beam_time_s;
  d.angle_min_rad = spec.angle_min_rad;
  d.angle_step_rad = spec.angle_step_rad;
  d.ranges_m = std::move(line.ranges_m);
  d.intensities = std::move(line.intensities);
  d.joint_rad = std::move(line.joint_rad);
  return d;
}

void feedStreamFusion(rc::fusion::StreamFusion& core, Capture& cap, const rc::geometry::CameraModel& thermal_model,
                      SweepCursor& cursor, bool exposure_stamps,
                      const std::function<void(const rc::fusion::FusedCloud&)>& on_fused) {
  for (const auto& o : cap.odom) core.addOdometry(o.stamp_us, o.T_odom_robot, "gyro3d");
  for (auto& f : cap.thermal) {
    rc::fusion::ThermalImage im;
    im.stamp_us = exposure_stamps ? f.exposure_us : f.stamp_us;
    im.frame_id = f.id;
    im.model = thermal_model;
    im.temperature_c = std::move(f.celsius);
    core.addThermal(std::move(im), f.pan_rad);
  }
  for (auto& l : cap.lines) {
    if (l.stamp_us < cursor.t0_us) continue;
    const int k = int((l.stamp_us - cursor.t0_us) / cursor.sweep_us);
    if (k != cursor.current) {
      if (cursor.current >= 0) core.sweepReady(cursor.current, cursor.lines);
      cursor.current = k;
      cursor.lines = 0;
    }
    core.addLine(toLineData(std::move(l), cap.spec, k));
    ++cursor.lines;
  }
  cap.odom.clear();
  cap.thermal.clear();
  cap.lines.clear();
  cap.rgb.clear();
  core.process(rc::fusion::StreamFusion::Clock::now(), on_fused);
}

void finishSweeps(rc::fusion::StreamFusion& core, const SweepCursor& cursor) {
  if (cursor.current >= 0) core.sweepReady(cursor.current, cursor.lines);
}

}  // namespace rc::experiments
