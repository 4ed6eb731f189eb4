#include <rc/recording/messages.hpp>

#include <cstring>
#include <type_traits>

namespace rc::recording {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the format is little-endian; add byte swapping here");

namespace {

class Out {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    const size_t at = b.size();
    b.resize(at + sizeof(T));
    std::memcpy(b.data() + at, &v, sizeof(T));
  }
  template <class T>
  void seq(const std::vector<T>& v) {
    put<uint32_t>(uint32_t(v.size()));
    const size_t at = b.size();
    b.resize(at + v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(b.data() + at, v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    put<uint32_t>(uint32_t(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void pose(const Pose34& p) {
    for (double v : p) put(v);
  }
  void intrinsics(const Intrinsics& k) {
    put(k.width), put(k.height);
    for (double v : {k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, k.k3}) put(v);
  }
  std::vector<uint8_t> b;
};

class In {
 public:
  In(const uint8_t* d, size_t n, const char* what) : d_(d), n_(n), what_(what) {}
  template <class T>
  T get(const char* field) {
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, d_ + p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> seq(const char* field) {
    const uint64_t count = get<uint32_t>(field);
    need(count * sizeof(T), field);
    std::vector<T> v(count);
    if (count) std::memcpy(v.data(), d_ + p_, count * sizeof(T));
    p_ += count * sizeof(T);
    return v;
  }
  std::string str(const char* field) {
    const uint64_t count = get<uint32_t>(field);
    need(count, field);
    std::string s(reinterpret_cast<const char*>(d_ + p_), count);
    p_ += count;
    return s;
  }
  Pose34 pose(const char* field) {
    Pose34 p;
    for (double& v : p) v = get<double>(field);
    return p;
  }
  Intrinsics intrinsics() {
    Intrinsics k;
    k.width = get<int32_t>("intrinsics.width");
    k.height = get<int32_t>("intrinsics.height");
    for (double* v : {&k.fx, &k.fy, &k.cx, &k.cy, &k.k1, &k.k2, &k.p1, &k.p2, &k.k3}) *v = get<double>("intrinsics");
    if (k.width < 0 || k.height < 0) fail("intrinsics: negative image size");
    return k;
  }
  bool atEnd() const { return p_ == n_; }
  void end() {
    if (p_ != n_) fail(std::to_string(n_ - p_) + " bytes left over after the last field");
  }
  [[noreturn]] void fail(const std::string& why) { throw RecordingError(std::string(what_) + " record: " + why); }

 private:
  void need(uint64_t k, const char* field) {
    if (k > n_ - p_)
      fail(std::string("field ") + field + " needs " + std::to_string(k) + " bytes, " + std::to_string(n_ - p_) +
           " left");
  }
  const uint8_t* d_;
  size_t n_;
  size_t p_ = 0;
  const char* what_;
};

}  // namespace

std::vector<uint8_t> encode(const LaserLineMsg& m) {
  Out o;
  o.put(m.stamp_us), o.put(m.seq), o.put(m.sweep_id);
  o.put(m.beam_time_s), o.put(m.angle_min_rad), o.put(m.angle_step_rad);
  o.seq(m.ranges_m), o.seq(m.intensities), o.seq(m.joint_rad);
  o.seq(m.echo_counts), o.seq(m.echo_ranges_m), o.seq(m.echo_intensities);
  return std::move(o.b);
}
template <>
LaserLineMsg decode<LaserLineMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "LaserLine");
  LaserLineMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.seq = i.get<int64_t>("seq");
  m.sweep_id = i.get<int32_t>("sweepId");
  m.beam_time_s = i.get<float>("beamTimeS");
  m.angle_min_rad = i.get<float>("angleMinRad");
  m.angle_step_rad = i.get<float>("angleStepRad");
  m.ranges_m = i.seq<float>("rangesM");
  m.intensities = i.seq<float>("intensities");
  m.joint_rad = i.seq<float>("jointRad");
  // The echo columns follow; a line recorded before they were part of the format ends here.
  if (!i.atEnd()) {
    m.echo_counts = i.seq<uint8_t>("echoCounts");
    m.echo_ranges_m = i.seq<float>("echoRangesM");
    m.echo_intensities = i.seq<float>("echoIntensities");
    const size_t beams = m.echo_counts.size();
    if (beams != 0 && beams != m.ranges_m.size())
      i.fail("echoCounts has " + std::to_string(beams) + " beams, rangesM " + std::to_string(m.ranges_m.size()));
    if (m.echo_ranges_m.size() != kMaxEchoesPerBeam * beams || m.echo_intensities.size() != kMaxEchoesPerBeam * beams)
      i.fail("echoRangesM/echoIntensities have " + std::to_string(m.echo_ranges_m.size()) + "/" +
             std::to_string(m.echo_intensities.size()) + " values, 3 per beam of echoCounts is " +
             std::to_string(kMaxEchoesPerBeam * beams));
    for (size_t k = 0; k < beams; ++k)
      if (m.echo_counts[k] > kMaxEchoesPerBeam)
        i.fail("echoCounts[" + std::to_string(k) + "] is " + std::to_string(int(m.echo_counts[k])) + ", at most 3");
  }
  i.end();
  return m;
}

std::vector<uint8_t> encode(const SweepReadyMsg& m) {
  Out o;
  o.put(m.sweep_id), o.put(m.lines), o.put(m.start_us), o.put(m.end_us);
  return std::move(o.b);
}
template <>
SweepReadyMsg decode<SweepReadyMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "SweepReady");
  SweepReadyMsg m;
  m.sweep_id = i.get<int32_t>("sweepId");
  m.lines = i.get<int32_t>("lines");
  m.start_us = i.get<int64_t>("startUs");
  m.end_us = i.get<int64_t>("endUs");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const RgbFrameMsg& m) {
  Out o;
  o.put(m.stamp_us), o.put(m.frame_id);
  o.intrinsics(m.intrinsics);
  o.seq(m.bgr);
  return std::move(o.b);
}
template <>
RgbFrameMsg decode<RgbFrameMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "RgbFrame");
  RgbFrameMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.frame_id = i.get<int64_t>("frameId");
  m.intrinsics = i.intrinsics();
  m.bgr = i.seq<uint8_t>("bgr");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const ThermalFrameMsg& m) {
  Out o;
  o.put(m.stamp_us), o.put(m.frame_id);
  o.intrinsics(m.intrinsics);
  o.put(m.pan_rad);
  o.seq(m.temperature_c);
  return std::move(o.b);
}
template <>
ThermalFrameMsg decode<ThermalFrameMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "ThermalFrame");
  ThermalFrameMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.frame_id = i.get<int64_t>("frameId");
  m.intrinsics = i.intrinsics();
  m.pan_rad = i.get<float>("panRad");
  m.temperature_c = i.seq<float>("temperatureC");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const OdometryMsg& m) {
  Out o;
  o.put(m.stamp_us), o.put(m.seq);
  o.str(m.source);
  for (double v : {m.x, m.y, m.z, m.qw, m.qx, m.qy, m.qz, m.vx, m.vy, m.vz, m.wx, m.wy, m.wz}) o.put(v);
  o.seq(m.covariance);
  return std::move(o.b);
}
template <>
OdometryMsg decode<OdometryMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "Odometry");
  OdometryMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.seq = i.get<int64_t>("seq");
  m.source = i.str("source");
  for (double* v : {&m.x, &m.y, &m.z, &m.qw, &m.qx, &m.qy, &m.qz, &m.vx, &m.vy, &m.vz, &m.wx, &m.wy, &m.wz})
    *v = i.get<double>("pose/velocity");
  m.covariance = i.seq<double>("covariance");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const TruthPoseMsg& m) {
  Out o;
  o.put(m.stamp_us);
  o.str(m.frame);
  o.pose(m.T_world_frame);
  return std::move(o.b);
}
template <>
TruthPoseMsg decode<TruthPoseMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "TruthPose");
  TruthPoseMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.frame = i.str("frame");
  m.T_world_frame = i.pose("T_world_frame");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const LaserInfoMsg& m) {
  Out o;
  o.put(m.stamp_us);
  o.str(m.model), o.str(m.driver);
  o.put(m.beams);
  for (float v : {m.angle_min_rad, m.angle_step_rad, m.beam_time_s, m.line_period_s, m.range_min_m, m.range_max_m})
    o.put(v);
  o.str(m.kind);
  o.pose(m.T_head_joint);
  o.put(m.axis_x), o.put(m.axis_y), o.put(m.axis_z);
  o.pose(m.T_joint_laser);
  return std::move(o.b);
}
template <>
LaserInfoMsg decode<LaserInfoMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "LaserInfo");
  LaserInfoMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.model = i.str("model");
  m.driver = i.str("driver");
  m.beams = i.get<int32_t>("beams");
  for (float* v :
       {&m.angle_min_rad, &m.angle_step_rad, &m.beam_time_s, &m.line_period_s, &m.range_min_m, &m.range_max_m})
    *v = i.get<float>("spec");
  m.kind = i.str("kind");
  m.T_head_joint = i.pose("headFromJoint");
  m.axis_x = i.get<double>("axisX");
  m.axis_y = i.get<double>("axisY");
  m.axis_z = i.get<double>("axisZ");
  m.T_joint_laser = i.pose("jointFromLaser");
  i.end();
  return m;
}

std::vector<uint8_t> encode(const MetaMsg& m) {
  Out o;
  o.put(m.stamp_us);
  o.str(m.key), o.str(m.value);
  return std::move(o.b);
}
template <>
MetaMsg decode<MetaMsg>(const uint8_t* d, size_t n) {
  In i(d, n, "Meta");
  MetaMsg m;
  m.stamp_us = i.get<int64_t>("stampUs");
  m.key = i.str("key");
  m.value = i.str("value");
  i.end();
  return m;
}

}  // namespace rc::recording
