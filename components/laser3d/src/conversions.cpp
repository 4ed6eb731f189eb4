#include "conversions.hpp"

#include <rc/sensors/laser_conversions.hpp>

#include <cmath>

namespace rc::laser3d {

rc::LaserInfo toSlice(const rc::sensors::LaserSpec& spec, const rc::runtime::Rig& rig, const std::string& driver) {
  rc::LaserInfo info;
  info.model = spec.model;
  info.driver = driver;
  info.beams = spec.beams;
  info.angleMinRad = float(spec.angle_min_rad);
  info.angleStepRad = float(spec.angle_step_rad);
  info.beamTimeS = float(spec.beam_time_s);
  info.linePeriodS = float(spec.line_period_s);
  info.rangeMinM = float(spec.range_min_m);
  info.rangeMaxM = float(spec.range_max_m);
  info.kinematics.kind = rig.chain.kind;
  info.kinematics.headFromJoint = toSlice(rig.chain.T_head_joint);
  info.kinematics.axisX = rig.chain.axis.x();
  info.kinematics.axisY = rig.chain.axis.y();
  info.kinematics.axisZ = rig.chain.axis.z();
  info.kinematics.jointFromLaser = toSlice(rig.chain.T_joint_laser);
  return info;
}

rc::LaserLine toSlice(const rc::sensors::Line& line, const rc::sensors::LaserSpec& spec) {
  rc::LaserLine out;
  out.stampUs = line.stamp_us;
  out.seq = line.seq;
  out.sweepId = line.sweep_id;
  out.beamTimeS = float(spec.beam_time_s);
  out.angleMinRad = float(spec.angle_min_rad);
  out.angleStepRad = float(spec.angle_step_rad);
  out.rangesM = line.ranges_m;
  out.intensities = line.intensities;
  out.jointRad = line.joint_rad;
  out.echoCounts.assign(line.echo_counts.begin(), line.echo_counts.end());
  out.echoRangesM = line.echo_ranges_m;
  out.echoIntensities = line.echo_intensities;
  return out;
}

rc::Sweep toSlice(const rc::sensors::Sweep& s, const rc::sensors::LaserSpec& spec) {
  rc::Sweep out;
  out.sweepId = s.sweep_id;
  out.lines = s.lines;
  out.beams = s.beams;
  out.beamTimeS = float(spec.beam_time_s);
  out.angleMinRad = float(spec.angle_min_rad);
  out.angleStepRad = float(spec.angle_step_rad);
  out.lineStampsUs.assign(s.line_stamps_us.begin(), s.line_stamps_us.end());
  out.lineSeqs.assign(s.line_seqs.begin(), s.line_seqs.end());
  out.rangesM = s.ranges_m;
  out.intensities = s.intensities;
  out.jointRad = s.joint_rad;
  out.echoCounts.assign(s.echo_counts.begin(), s.echo_counts.end());
  out.echoRangesM = s.echo_ranges_m;
  out.echoIntensities = s.echo_intensities;
  return out;
}

RoboCompLaser3D::TLaserData toRoboComp(const rc::sensors::Sweep& s, const rc::sensors::LaserSpec& spec) {
  RoboCompLaser3D::TLaserData out;
  out.seqNumber = s.sweep_id;
  out.timeStamp = s.line_stamps_us.empty() ? "0" : std::to_string(s.line_stamps_us.front());
  out.vector.resize(s.ranges_m.size());
  for (int l = 0; l < s.lines; ++l)
    for (int b = 0; b < s.beams; ++b) {
      const size_t k = size_t(l) * s.beams + b;
      out.vector[k] = {rc::sensors::toRoboCompRangeMm(s.ranges_m[k]), float(spec.beamAngle(b)), s.joint_rad[k]};
    }
  return out;
}

RoboCompLaser3D::Laser3DConfData toRoboCompConf(const rc::sensors::LaserSpec& spec, const std::string& driver,
                                                const std::string& device) {
  RoboCompLaser3D::Laser3DConfData c;
  c.driver = driver;
  c.device = device;
  c.staticConf = 1;
  c.maxMeasures = spec.beams;
  c.maxDegrees = int(std::lround((spec.beams - 1) * spec.angle_step_rad * 180.0 / M_PI));
  c.maxRange = int(std::lround(spec.range_max_m * 1000));
  c.minRange = int(std::lround(spec.range_min_m * 1000));
  c.iniRange = 0;
  c.endRange = spec.beams - 1;
  c.cluster = 1;
  c.sampleRate = int(std::lround(spec.line_period_s * 1000));  // ms per line, as RoboComp's laser configs
  c.angleRes = float(spec.angle_step_rad);
  c.angleIni = float(spec.angle_min_rad);
  return c;
}

rc::sensors::LaserSpec fromSlice(const rc::simhw::LaserSpec& s) {
  rc::sensors::LaserSpec o;
  o.model = s.model;
  o.beams = s.beams;
  o.angle_min_rad = s.angleMinRad;
  o.angle_step_rad = s.angleStepRad;
  o.beam_time_s = s.beamTimeS;
  o.line_period_s = s.linePeriodS;
  o.range_min_m = s.rangeMinM;
  o.range_max_m = s.rangeMaxM;
  return o;
}

rc::sensors::RawScan fromSlice(rc::simhw::RawScan&& s) {
  rc::sensors::RawScan o;
  o.seq = s.seq;
  o.stamp_us = s.stampUs;
  o.ranges_m = std::move(s.rangesM);
  o.intensities = std::move(s.intensities);
  o.echo_counts.assign(s.echoCounts.begin(), s.echoCounts.end());
  o.echo_ranges_m = std::move(s.echoRangesM);
  o.echo_intensities = std::move(s.echoIntensities);
  return o;
}

}  // namespace rc::laser3d
