#include "conversions.hpp"

namespace rc::recorder {

namespace {
template <class T>
std::vector<T> vec(const std::vector<T>& v) {
  return v;
}
rec::Intrinsics toRecord(const rc::CameraIntrinsics& k) {
  return {k.width, k.height, k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, k.k3};
}
rc::CameraIntrinsics toSlice(const rec::Intrinsics& k) {
  return {k.width, k.height, k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, k.k3};
}
}  // namespace

rec::LaserLineMsg toRecord(const rc::LaserLine& m) {
  rec::LaserLineMsg r;
  r.stamp_us = m.stampUs;
  r.seq = m.seq;
  r.sweep_id = m.sweepId;
  r.beam_time_s = m.beamTimeS;
  r.angle_min_rad = m.angleMinRad;
  r.angle_step_rad = m.angleStepRad;
  r.ranges_m = vec(m.rangesM);
  r.intensities = vec(m.intensities);
  r.joint_rad = vec(m.jointRad);
  r.echo_counts = vec(m.echoCounts);  // Ice::Byte is unsigned char
  r.echo_ranges_m = vec(m.echoRangesM);
  r.echo_intensities = vec(m.echoIntensities);
  return r;
}
rc::LaserLine toSlice(const rec::LaserLineMsg& r) {
  return {r.stamp_us,    r.seq,       r.sweep_id,    r.beam_time_s,   r.angle_min_rad,   r.angle_step_rad,
          r.ranges_m,    r.intensities, r.joint_rad, r.echo_counts, r.echo_ranges_m, r.echo_intensities};
}

rec::RgbFrameMsg toRecord(const rc::RgbFrame& m) {
  rec::RgbFrameMsg r;
  r.stamp_us = m.stampUs;
  r.frame_id = m.frameId;
  r.intrinsics = toRecord(m.intrinsics);
  r.bgr = m.bgr;  // Ice::Byte is unsigned char
  return r;
}
rc::RgbFrame toSlice(const rec::RgbFrameMsg& r) {
  rc::RgbFrame m;
  m.stampUs = r.stamp_us;
  m.frameId = r.frame_id;
  m.intrinsics = toSlice(r.intrinsics);
  m.bgr = r.bgr;
  return m;
}

rec::ThermalFrameMsg toRecord(const rc::ThermalFrame& m) {
  rec::ThermalFrameMsg r;
  r.stamp_us = m.stampUs;
  r.frame_id = m.frameId;
  r.intrinsics = toRecord(m.intrinsics);
  r.pan_rad = m.panRad;
  r.temperature_c = vec(m.temperatureC);
  return r;
}
rc::ThermalFrame toSlice(const rec::ThermalFrameMsg& r) {
  return {r.stamp_us, r.frame_id, toSlice(r.intrinsics), r.pan_rad, r.temperature_c};
}

rec::OdometryMsg toRecord(const rc::Odometry& m) {
  rec::OdometryMsg r;
  r.stamp_us = m.stampUs;
  r.seq = m.seq;
  r.source = m.source;
  r.x = m.x, r.y = m.y, r.z = m.z;
  r.qw = m.qw, r.qx = m.qx, r.qy = m.qy, r.qz = m.qz;
  r.vx = m.vx, r.vy = m.vy, r.vz = m.vz;
  r.wx = m.wx, r.wy = m.wy, r.wz = m.wz;
  r.covariance = vec(m.covariance);
  return r;
}
rc::Odometry toSlice(const rec::OdometryMsg& r) {
  return {r.stamp_us, r.seq, r.source, r.x,  r.y,  r.z,  r.qw, r.qx,        r.qy,
          r.qz,       r.vx,  r.vy,     r.vz, r.wx, r.wy, r.wz, r.covariance};
}

rec::LaserInfoMsg toRecord(const rc::LaserInfo& m, int64_t stamp_us) {
  rec::LaserInfoMsg r;
  r.stamp_us = stamp_us;
  r.model = m.model;
  r.driver = m.driver;
  r.beams = m.beams;
  r.angle_min_rad = m.angleMinRad;
  r.angle_step_rad = m.angleStepRad;
  r.beam_time_s = m.beamTimeS;
  r.line_period_s = m.linePeriodS;
  r.range_min_m = m.rangeMinM;
  r.range_max_m = m.rangeMaxM;
  r.kind = m.kinematics.kind;
  r.T_head_joint = rc::runtime::toRowMajor34(m.kinematics.headFromJoint);
  r.axis_x = m.kinematics.axisX, r.axis_y = m.kinematics.axisY, r.axis_z = m.kinematics.axisZ;
  r.T_joint_laser = rc::runtime::toRowMajor34(m.kinematics.jointFromLaser);
  return r;
}
rc::LaserInfo toSlice(const rec::LaserInfoMsg& r) {
  rc::LaserInfo m;
  m.model = r.model;
  m.driver = r.driver;
  m.beams = r.beams;
  m.angleMinRad = r.angle_min_rad;
  m.angleStepRad = r.angle_step_rad;
  m.beamTimeS = r.beam_time_s;
  m.linePeriodS = r.line_period_s;
  m.rangeMinM = r.range_min_m;
  m.rangeMaxM = r.range_max_m;
  m.kinematics = {r.kind, rc::runtime::toSlice(r.T_head_joint), r.axis_x, r.axis_y, r.axis_z,
                  rc::runtime::toSlice(r.T_joint_laser)};
  return m;
}

}  // namespace rc::recorder
