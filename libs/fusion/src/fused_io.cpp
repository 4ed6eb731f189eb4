// Fused sweep files: /work/notes/fused_format.md (copied in docs/fusion-algorithms.md).
#include <rc/fusion/fusion.hpp>

#include <cmath>
#include <iomanip>
#include <sstream>

namespace rc::fusion {
namespace {

const char* kFloatNames[] = {"xs", "ys", "zs", "temperature", "intensity", "glancing", "dt", "flags", "thermal_frame"};

// The value after `key ` on its header line, or throws.
std::string headerValue(const std::vector<std::string>& lines, size_t index, const std::string& key) {
  if (index >= lines.size()) throw FormatError("fused sweep header: missing line `" + key + "`");
  const std::string& l = lines[index];
  if (l.compare(0, key.size() + 1, key + " ") != 0 && l != key)
    throw FormatError("fused sweep header: line " + std::to_string(index + 1) + " is `" + l + "`, expected `" + key +
                      " ...`");
  return l.size() > key.size() ? l.substr(key.size() + 1) : std::string();
}

int64_t parseInt(const std::string& s, const std::string& key) {
  std::istringstream is(s);
  long long v;
  std::string rest;
  if (!(is >> v) || (is >> rest)) throw FormatError("fused sweep header: `" + key + "` is not an integer: `" + s + "`");
  return v;
}

}  // namespace

std::string poseToHeader(const Isometry3d& T) {
  std::ostringstream os;
  os << std::setprecision(17);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) os << (r || c ? " " : "") << T.matrix()(r, c);
  return os.str();
}

Isometry3d poseFromHeader(const std::string& text) {
  std::istringstream is(text);
  Isometry3d T = Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      double v;
      if (!(is >> v)) throw FormatError("pose: expected 12 numbers, got `" + text + "`");
      T.matrix()(r, c) = v;
    }
  std::string rest;
  if (is >> rest) throw FormatError("pose: more than 12 numbers in `" + text + "`");
  if (!T.matrix().allFinite()) throw FormatError("pose: non-finite value in `" + text + "`");
  return T;
}

rc::io::Cloud toIoCloud(const FusedCloud& f) {
  f.validate();
  const size_t n = f.size();
  rc::io::Cloud c;
  std::ostringstream h;
  h << std::setprecision(9);
  h << "rc-fused-sweep 1\n"
    << "sweep_id " << f.sweep_id << "\n"
    << "start_us " << f.start_us << "\n"
    << "end_us " << f.end_us << "\n"
    << "T_world_robot_start " << poseToHeader(f.T_world_robot_start) << "\n"
    << "T_world_robot_end " << poseToHeader(f.T_world_robot_end) << "\n"
    << "hot_threshold_c " << f.hot_threshold_c;
  c.comment = h.str();
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  c.red.resize(n);
  c.green.resize(n);
  c.blue.resize(n);
  for (const char* name : kFloatNames) c.property(name).resize(n);
  std::vector<float>* col[9];
  for (int k = 0; k < 9; ++k) col[k] = &c.property(kFloatNames[k]);
  for (size_t i = 0; i < n; ++i) {
    c.x[i] = f.xyz_world[3 * i];
    c.y[i] = f.xyz_world[3 * i + 1];
    c.z[i] = f.xyz_world[3 * i + 2];
    c.red[i] = f.rgb[3 * i];
    c.green[i] = f.rgb[3 * i + 1];
    c.blue[i] = f.rgb[3 * i + 2];
    (*col[0])[i] = f.xyz_sensor[3 * i];
    (*col[1])[i] = f.xyz_sensor[3 * i + 1];
    (*col[2])[i] = f.xyz_sensor[3 * i + 2];
    (*col[3])[i] = f.temperature_c[i];
    (*col[4])[i] = f.intensity[i];
    (*col[5])[i] = f.glancing_rad[i];
    (*col[6])[i] = float(double(f.stamps_us[i] - f.start_us) * 1e-6);
    (*col[7])[i] = float(f.flags[i]);
    (*col[8])[i] = float(f.thermal_frame_ids[i]);
  }
  return c;
}

FusedCloud fromIoCloud(const rc::io::Cloud& c) {
  try {
    c.validate();
  } catch (const std::exception& e) {
    throw FormatError(std::string("fused sweep: ") + e.what());
  }
  std::vector<std::string> lines;
  {
    std::istringstream is(c.comment);
    for (std::string l; std::getline(is, l);) lines.push_back(l);
  }
  if (lines.empty() || lines[0] != "rc-fused-sweep 1")
    throw FormatError("fused sweep: the first header comment is not `rc-fused-sweep 1`");
  FusedCloud f;
  f.sweep_id = int(parseInt(headerValue(lines, 1, "sweep_id"), "sweep_id"));
  f.start_us = parseInt(headerValue(lines, 2, "start_us"), "start_us");
  f.end_us = parseInt(headerValue(lines, 3, "end_us"), "end_us");
  f.T_world_robot_start = poseFromHeader(headerValue(lines, 4, "T_world_robot_start"));
  f.T_world_robot_end = poseFromHeader(headerValue(lines, 5, "T_world_robot_end"));
  {
    const std::string v = headerValue(lines, 6, "hot_threshold_c");
    if (v == "nan" || v == "-nan" || v == "NaN")
      f.hot_threshold_c = std::numeric_limits<float>::quiet_NaN();
    else {
      std::istringstream is(v);
      float t;
      if (!(is >> t)) throw FormatError("fused sweep header: hot_threshold_c is not a number: `" + v + "`");
      f.hot_threshold_c = t;
    }
  }
  const size_t n = c.size();
  const std::vector<float>* col[9];
  for (int k = 0; k < 9; ++k) {
    col[k] = c.find(kFloatNames[k]);
    if (!col[k]) throw FormatError(std::string("fused sweep: vertex property `") + kFloatNames[k] + "` is missing");
  }
  const bool colour = !c.red.empty();
  f.resize(n);
  for (size_t i = 0; i < n; ++i) {
    f.xyz_world[3 * i] = c.x[i];
    f.xyz_world[3 * i + 1] = c.y[i];
    f.xyz_world[3 * i + 2] = c.z[i];
    if (colour) {
      f.rgb[3 * i] = c.red[i];
      f.rgb[3 * i + 1] = c.green[i];
      f.rgb[3 * i + 2] = c.blue[i];
    }
    f.xyz_sensor[3 * i] = (*col[0])[i];
    f.xyz_sensor[3 * i + 1] = (*col[1])[i];
    f.xyz_sensor[3 * i + 2] = (*col[2])[i];
    f.temperature_c[i] = (*col[3])[i];
    f.intensity[i] = (*col[4])[i];
    f.glancing_rad[i] = (*col[5])[i];
    const float dt = (*col[6])[i];
    if (!std::isfinite(dt)) throw FormatError("fused sweep: non-finite dt at vertex " + std::to_string(i));
    f.stamps_us[i] = f.start_us + int64_t(std::llround(double(dt) * 1e6));
    const float fl = (*col[7])[i];
    if (!(fl >= 0 && fl <= 255)) throw FormatError("fused sweep: flags out of 0..255 at vertex " + std::to_string(i));
    f.flags[i] = uint8_t(fl);
    const float id = (*col[8])[i];
    if (!std::isfinite(id)) throw FormatError("fused sweep: non-finite thermal_frame at vertex " + std::to_string(i));
    f.thermal_frame_ids[i] = int32_t(std::lround(id));
  }
  return f;
}

void writeFusedPly(const std::string& path, const FusedCloud& cloud) {
  const rc::io::Cloud c = toIoCloud(cloud);
  try {
    rc::io::writePly(path, c, true);
  } catch (const std::exception& e) {
    throw FormatError(std::string("writeFusedPly ") + path + ": " + e.what());
  }
}

FusedCloud readFusedPly(const std::string& path) {
  rc::io::Cloud c;
  try {
    c = rc::io::readPly(path);
  } catch (const std::exception& e) {
    throw FormatError(std::string("readFusedPly ") + path + ": " + e.what());
  }
  try {
    return fromIoCloud(c);
  } catch (const FormatError& e) {
    throw FormatError(path + ": " + e.what());
  }
}

}  // namespace rc::fusion
