// Fused sweep files: docs/fusion-algorithms.md; the columns: rc/io/fused_schema.hpp.
#include <rc/fusion/fusion.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace rc::fusion {
namespace {

const auto& kFloatNames = rc::io::kFusedPlyFloatColumns;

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
  h << rc::io::kFusedPlyMagic << "\n"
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
  if (lines.empty() || lines[0] != rc::io::kFusedPlyMagic)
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

void writeFusedPcd(const std::string& path, const FusedCloud& c) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw FormatError("cannot open '" + path + "' for writing");
  const size_t n = c.size();
  f << "# .PCD v0.7 - fused sweep " << c.sweep_id << " (rc fusion)\n"
    << "VERSION 0.7\nFIELDS " << rc::io::kFusedPcdFields << "\nSIZE " << rc::io::kFusedPcdSizes << "\n"
    << "TYPE " << rc::io::kFusedPcdTypes << "\nCOUNT 1 1 1 1 1 1 1\nWIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n
    << "\nDATA binary\n";
  std::vector<char> buf(n * 28);
  for (size_t i = 0; i < n; ++i) {
    char* p = buf.data() + i * 28;
    const uint32_t rgb = (uint32_t(c.rgb[3 * i]) << 16) | (uint32_t(c.rgb[3 * i + 1]) << 8) | uint32_t(c.rgb[3 * i + 2]);
    const uint32_t flags = c.flags[i];
    std::memcpy(p, &c.xyz_world[3 * i], 12);
    std::memcpy(p + 12, &rgb, 4);
    std::memcpy(p + 16, &c.temperature_c[i], 4);
    std::memcpy(p + 20, &c.intensity[i], 4);
    std::memcpy(p + 24, &flags, 4);
  }
  f.write(buf.data(), std::streamsize(buf.size()));
  if (!f) throw FormatError("write to '" + path + "' failed");
}

void writeFusedCloud(const std::string& path, const FusedCloud& cloud) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext == ".pcd")
    writeFusedPcd(path, cloud);
  else
    writeFusedPly(path, cloud);
}

FusedCloud concatenate(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps) {
  FusedCloud out;
  if (sweeps.empty()) return out;
  const auto& first = *sweeps.front();
  const auto& last = *sweeps.back();
  out.sweep_id = -1;
  out.start_us = first.start_us;
  out.end_us = last.end_us;
  out.T_world_robot_start = first.T_world_robot_start;
  out.T_world_robot_end = last.T_world_robot_end;
  out.hot_threshold_c = last.hot_threshold_c;
  auto app = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  for (const auto& sp : sweeps) {
    const auto& s = *sp;
    app(out.xyz_world, s.xyz_world);
    app(out.xyz_sensor, s.xyz_sensor);
    app(out.rgb, s.rgb);
    app(out.temperature_c, s.temperature_c);
    app(out.intensity, s.intensity);
    app(out.glancing_rad, s.glancing_rad);
    app(out.stamps_us, s.stamps_us);
    app(out.flags, s.flags);
    app(out.thermal_frame_ids, s.thermal_frame_ids);
    out.grid_index.insert(out.grid_index.end(), s.size(), -1);
  }
  return out;
}

}  // namespace rc::fusion
