#include <rc/geometry/row_major34.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/fused_schema.hpp>
#include <rc/mapping/sweep.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>

namespace rc::mapping {

namespace fs = std::filesystem;

Eigen::Isometry3d poseFrom12(const double* m) {
  rc::geometry::RowMajor34 a;
  std::copy(m, m + 12, a.begin());
  // A text round trip (or float Slice fields) leaves a slightly skewed matrix.
  return rc::geometry::fromRowMajor34Orthonormalised(a);
}

void poseTo12(const Eigen::Isometry3d& T, double* m) {
  const rc::geometry::RowMajor34 a = rc::geometry::toRowMajor34(T);
  std::copy(a.begin(), a.end(), m);
}

void Sweep::validate() const {
  const size_t n = xyz_world.size();
  if (!rgb.empty() && rgb.size() != 3 * n) throw MappingError("sweep " + std::to_string(sweep_id) + ": rgb must hold 3 bytes per point");
  if (!temperature_c.empty() && temperature_c.size() != n)
    throw MappingError("sweep " + std::to_string(sweep_id) + ": temperature must hold one value per point");
  if (!flags.empty() && flags.size() != n) throw MappingError("sweep " + std::to_string(sweep_id) + ": flags must hold one value per point");
  if (!stamps_us.empty() && stamps_us.size() != n)
    throw MappingError("sweep " + std::to_string(sweep_id) + ": stamps must hold one value per point");
  if (!T_world_robot_start.matrix().allFinite() || !T_world_robot_end.matrix().allFinite())
    throw MappingError("sweep " + std::to_string(sweep_id) + ": odometry pose is not finite");
  if (end_us < start_us) throw MappingError("sweep " + std::to_string(sweep_id) + ": end_us is before start_us");
}

std::vector<Eigen::Vector3f> Sweep::pointsInSweepFrame() const {
  const Eigen::Isometry3f T = T_world_robot_start.inverse().cast<float>();
  std::vector<Eigen::Vector3f> out;
  out.reserve(xyz_world.size());
  for (const auto& p : xyz_world)
    if (p.allFinite()) out.push_back(T * p);
  return out;
}

namespace {

bool parsePoseLine(std::istringstream& ls, Eigen::Isometry3d& T) {
  double m[12];
  for (double& v : m)
    if (!(ls >> v) || !std::isfinite(v)) return false;
  T = poseFrom12(m);
  return true;
}

}  // namespace

Sweep readSweepPly(const std::string& path) {
  const rc::io::Cloud c = rc::io::readPly(path);
  auto fail = [&](const std::string& why) -> MappingError { return MappingError("'" + path + "' is not a fused sweep: " + why); };
  std::istringstream cs(c.comment);
  std::string line;
  bool magic = false, have_start = false;
  Sweep s;
  bool have_end = false;
  for (int k = 0; std::getline(cs, line); ++k) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "rc-fused-sweep") {
      int version = 0;
      ls >> version;
      if (version != 1) throw fail("version " + std::to_string(version) + " (only 1 is known)");
      magic = true;
    } else if (key == "sweep_id") {
      if (!(ls >> s.sweep_id)) throw fail("bad sweep_id line");
    } else if (key == "start_us") {
      if (!(ls >> s.start_us)) throw fail("bad start_us line");
    } else if (key == "end_us") {
      if (!(ls >> s.end_us)) throw fail("bad end_us line");
    } else if (key == "T_world_robot_start") {
      if (!parsePoseLine(ls, s.T_world_robot_start)) throw fail("T_world_robot_start needs 12 finite numbers");
      have_start = true;
    } else if (key == "T_world_robot_end") {
      if (!parsePoseLine(ls, s.T_world_robot_end)) throw fail("T_world_robot_end needs 12 finite numbers");
      have_end = true;
    } else if (key == "hot_threshold_c") {
      std::string v;
      ls >> v;
      s.hot_threshold_c = v == "nan" || v.empty() ? std::numeric_limits<float>::quiet_NaN() : std::strtof(v.c_str(), nullptr);
    }
  }
  if (!magic) throw fail("no 'rc-fused-sweep 1' header comment");
  if (!have_start) throw fail("no T_world_robot_start header comment");
  if (!have_end) s.T_world_robot_end = s.T_world_robot_start;
  const size_t n = c.size();
  s.xyz_world.resize(n);
  for (size_t i = 0; i < n; ++i) s.xyz_world[i] = Eigen::Vector3f(c.x[i], c.y[i], c.z[i]);
  if (!c.red.empty()) {
    s.rgb.resize(3 * n);
    for (size_t i = 0; i < n; ++i) {
      s.rgb[3 * i] = c.red[i];
      s.rgb[3 * i + 1] = c.green[i];
      s.rgb[3 * i + 2] = c.blue[i];
    }
  }
  if (const auto* t = c.find("temperature")) s.temperature_c = *t;
  // dt: seconds since start_us, written to the nearest microsecond (docs/fusion-algorithms.md);
  // a file written without stamps (NaN or absent) leaves them unknown.
  if (const auto* d = c.find("dt"); d && !d->empty() && std::all_of(d->begin(), d->end(), [](float v) { return std::isfinite(v); })) {
    s.stamps_us.resize(n);
    for (size_t i = 0; i < n; ++i) s.stamps_us[i] = s.start_us + std::llround(double((*d)[i]) * 1e6);
  }
  if (const auto* f = c.find("flags")) {
    s.flags.resize(n);
    for (size_t i = 0; i < n; ++i) s.flags[i] = std::isfinite((*f)[i]) ? uint8_t(std::clamp((*f)[i], 0.0f, 255.0f)) : 0;
  }
  s.validate();
  return s;
}

void writeSweepPly(const std::string& path, const Sweep& s) {
  s.validate();
  rc::io::Cloud c;
  const size_t n = s.size();
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  for (size_t i = 0; i < n; ++i) {
    c.x[i] = s.xyz_world[i].x();
    c.y[i] = s.xyz_world[i].y();
    c.z[i] = s.xyz_world[i].z();
  }
  c.red.assign(n, 0);
  c.green.assign(n, 0);
  c.blue.assign(n, 0);
  if (!s.rgb.empty())
    for (size_t i = 0; i < n; ++i) {
      c.red[i] = s.rgb[3 * i];
      c.green[i] = s.rgb[3 * i + 1];
      c.blue[i] = s.rgb[3 * i + 2];
    }
  // Columns in the format's order; property() may reallocate, so each is filled before the next.
  for (const char* name : rc::io::kFusedPlyFloatColumns) c.property(name);
  const Eigen::Isometry3f T_robot_world = s.T_world_robot_start.inverse().cast<float>();
  std::vector<float>* xs = &c.property("xs");
  std::vector<float>* ys = &c.property("ys");
  std::vector<float>* zs = &c.property("zs");
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = T_robot_world * s.xyz_world[i];
    (*xs)[i] = p.x();
    (*ys)[i] = p.y();
    (*zs)[i] = p.z();
  }
  std::vector<float>& temp = c.property("temperature");
  for (size_t i = 0; i < n; ++i) temp[i] = s.temperature_c.empty() ? std::numeric_limits<float>::quiet_NaN() : s.temperature_c[i];
  std::vector<float>& glancing = c.property("glancing");
  std::fill(glancing.begin(), glancing.end(), std::numeric_limits<float>::quiet_NaN());
  std::vector<float>& dt = c.property("dt");
  for (size_t i = 0; i < n; ++i)
    dt[i] = s.stamps_us.empty() ? std::numeric_limits<float>::quiet_NaN() : float(double(s.stamps_us[i] - s.start_us) * 1e-6);
  std::vector<float>& flags = c.property("flags");
  for (size_t i = 0; i < n; ++i) flags[i] = s.flags.empty() ? 0.0f : float(s.flags[i]);
  std::vector<float>& frame = c.property("thermal_frame");
  std::fill(frame.begin(), frame.end(), -1.0f);
  std::ostringstream h;
  h.precision(17);
  double m[12];
  h << rc::io::kFusedPlyMagic << "\nsweep_id " << s.sweep_id << "\nstart_us " << s.start_us << "\nend_us " << s.end_us << "\nT_world_robot_start";
  poseTo12(s.T_world_robot_start, m);
  for (double v : m) h << ' ' << v;
  h << "\nT_world_robot_end";
  poseTo12(s.T_world_robot_end, m);
  for (double v : m) h << ' ' << v;
  h << "\nhot_threshold_c " << s.hot_threshold_c;
  c.comment = h.str();
  rc::io::writePly(path, c);
}

namespace {

class DirectorySource : public SweepSource {
 public:
  explicit DirectorySource(std::vector<std::string> files) : files_(std::move(files)) {}
  int count() const override { return int(files_.size()); }
  std::optional<Sweep> next() override {
    if (i_ >= files_.size()) return std::nullopt;
    return readSweepPly(files_[i_++]);
  }

 private:
  std::vector<std::string> files_;
  size_t i_ = 0;
};

std::mutex& factoryMutex() {
  static std::mutex m;
  return m;
}
std::vector<SweepSourceFactory>& factories() {
  static std::vector<SweepSourceFactory> f;
  return f;
}

}  // namespace

std::unique_ptr<SweepSource> openSweepDirectory(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw MappingError("'" + dir + "' is not a directory of fused sweeps");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".ply") files.push_back(e.path().string());
  if (ec) throw MappingError("cannot list '" + dir + "': " + ec.message());
  if (files.empty()) throw MappingError("'" + dir + "' holds no .ply fused sweeps");
  std::sort(files.begin(), files.end());
  return std::make_unique<DirectorySource>(std::move(files));
}

void registerSweepSourceFactory(SweepSourceFactory f) {
  std::lock_guard<std::mutex> lock(factoryMutex());
  factories().push_back(std::move(f));
}

std::unique_ptr<SweepSource> openSweepSource(const std::string& path) {
  std::vector<SweepSourceFactory> fs_copy;
  {
    std::lock_guard<std::mutex> lock(factoryMutex());
    fs_copy = factories();
  }
  for (const auto& f : fs_copy)
    if (auto s = f(path)) return s;
  return openSweepDirectory(path);
}

}  // namespace rc::mapping
