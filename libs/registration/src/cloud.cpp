#include <rc/io/cloud.hpp>
#include <rc/registration/registration.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace rc::reg {

bool PointCloud::temperatureValid(size_t i) const {
  if (!hasTemperature()) return false;
  if (!std::isfinite(temperature[i])) return false;
  if (temperature_valid.size() == points.size() && !temperature_valid[i]) return false;
  return true;
}

size_t PointCloud::validTemperatureCount() const {
  size_t n = 0;
  if (!hasTemperature()) return 0;
  for (size_t i = 0; i < size(); ++i) n += temperatureValid(i);
  return n;
}

void PointCloud::validate() const {
  const size_t n = points.size();
  if (!normals.empty() && normals.size() != n) throw RegistrationError("cloud: normals and points differ in count");
  if (!temperature.empty() && temperature.size() != n) throw RegistrationError("cloud: temperatures and points differ in count");
  if (!temperature_valid.empty() && temperature_valid.size() != n)
    throw RegistrationError("cloud: temperature validity and points differ in count");
  if (!colour.empty() && colour.size() != n) throw RegistrationError("cloud: colours and points differ in count");
  if (!covariances.empty() && covariances.size() != n) throw RegistrationError("cloud: covariances and points differ in count");
  for (size_t i = 0; i < n; ++i)
    if (!points[i].allFinite()) throw RegistrationError("cloud: point " + std::to_string(i) + " is not finite");
}

PointCloud fromIoCloud(const rc::io::Cloud& c, const ImportOptions& o) {
  try {
    c.validate();
  } catch (const rc::io::CloudError& e) {
    throw RegistrationError(e.what());
  }
  const size_t n = c.size();
  const std::vector<float>* temp = c.find("temperature");
  if (!temp && o.temperature_from_intensity) temp = c.find("intensity");
  const std::vector<float>* flags = c.find("flags");
  const std::vector<float>* glancing = c.find("glancing");
  const std::vector<float>* xs = c.find("xs");
  const std::vector<float>* ys = c.find("ys");
  const std::vector<float>* zs = c.find("zs");
  const bool robot_frame = xs && ys && zs;
  const std::vector<float>*nx = c.find("normal_x"), *ny = c.find("normal_y"), *nz = c.find("normal_z");
  if (!(nx && ny && nz)) nx = c.find("nx"), ny = c.find("ny"), nz = c.find("nz");
  const bool normals = o.read_normals && nx && ny && nz;
  const bool rgb = !c.red.empty();
  PointCloud out;
  out.points.reserve(n);
  if (normals) out.normals.reserve(n);
  if (temp) out.temperature.reserve(n), out.temperature_valid.reserve(n);
  if (rgb) out.colour.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(c.x[i], c.y[i], c.z[i]);
    if (!p.allFinite()) {
      if (o.drop_non_finite) continue;
      throw RegistrationError("cloud: point " + std::to_string(i) + " is not finite");
    }
    out.points.push_back(p);
    if (normals) {
      Eigen::Vector3f nn((*nx)[i], (*ny)[i], (*nz)[i]);
      const float len = nn.norm();
      out.normals.push_back(std::isfinite(len) && len > 1e-6f ? Eigen::Vector3f(nn / len) : Eigen::Vector3f(0, 0, 1));
    }
    if (rgb) out.colour.emplace_back(c.red[i], c.green[i], c.blue[i]);
    if (temp) {
      const float h = (*temp)[i];
      bool ok = std::isfinite(h);
      if (ok && flags) ok = (int((*flags)[i]) & 2) != 0;
      if (ok && glancing && std::isfinite((*glancing)[i])) ok = (*glancing)[i] <= o.max_glancing_rad;
      if (ok && o.max_range_m > 0) {
        const float r = robot_frame ? Eigen::Vector3f((*xs)[i], (*ys)[i], (*zs)[i]).norm() : p.norm();
        ok = r <= o.max_range_m;
      }
      out.temperature.push_back(h);
      out.temperature_valid.push_back(ok ? 1 : 0);
    }
  }
  return out;
}

rc::io::Cloud toIoCloud(const PointCloud& pc) {
  pc.validate();
  rc::io::Cloud c;
  const size_t n = pc.size();
  c.x.resize(n), c.y.resize(n), c.z.resize(n);
  for (size_t i = 0; i < n; ++i) c.x[i] = pc.points[i].x(), c.y[i] = pc.points[i].y(), c.z[i] = pc.points[i].z();
  if (pc.hasColour()) {
    c.red.resize(n), c.green.resize(n), c.blue.resize(n);
    auto b = [](float v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); };
    for (size_t i = 0; i < n; ++i) c.red[i] = b(pc.colour[i].x()), c.green[i] = b(pc.colour[i].y()), c.blue[i] = b(pc.colour[i].z());
  }
  if (pc.hasNormals()) {
    auto& nx = c.property("normal_x");
    auto& ny = c.property("normal_y");
    auto& nz = c.property("normal_z");
    for (size_t i = 0; i < n; ++i) nx[i] = pc.normals[i].x(), ny[i] = pc.normals[i].y(), nz[i] = pc.normals[i].z();
  }
  if (pc.hasTemperature()) {
    auto& t = c.property("temperature");
    for (size_t i = 0; i < n; ++i) t[i] = pc.temperatureValid(i) ? pc.temperature[i] : NAN;
  }
  return c;
}

PointCloud transformed(const PointCloud& cloud, const Eigen::Isometry3d& T) {
  PointCloud out = cloud;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (auto& p : out.points) p = R * p + t;
  for (auto& n : out.normals) n = R * n;
  for (auto& C : out.covariances) C = R * C * R.transpose();
  return out;
}

namespace {

// Voxel keys as voxelDownsample makes them (grid anchored at the bounding box's low corner).
struct Grid {
  Eigen::Vector3f lo;
  double inv;
  uint64_t key(const Eigen::Vector3f& p) const {
    const Eigen::Vector3d q = ((p - lo).cast<double>() * inv).array().floor();
    return (uint64_t(q.x()) << 42) | (uint64_t(q.y()) << 21) | uint64_t(q.z());
  }
};

Grid makeGrid(const PointCloud& cloud, double voxel) {
  if (!(voxel > 0) || !std::isfinite(voxel)) throw RegistrationError("voxelDownsample: the voxel size must be > 0");
  Eigen::Vector3f lo = cloud.points[0], hi = cloud.points[0];
  for (auto& p : cloud.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double inv = 1.0 / voxel;
  const Eigen::Vector3d span = ((hi - lo).cast<double>() * inv).array().floor();
  if (span.maxCoeff() >= double(1 << 21)) throw RegistrationError("voxelDownsample: the voxel is too small for the cloud's extent");
  return {lo, inv};
}

// Distinct keys by open addressing (slots reused between calls of one chooseVoxel).
size_t countDistinct(const PointCloud& cloud, const Grid& g, std::vector<uint64_t>& slots) {
  size_t cap = 16;
  while (cap < 2 * cloud.size()) cap <<= 1;
  const uint64_t empty = ~uint64_t(0);  // not a key: keys use 63 bits
  slots.assign(cap, empty);
  const uint64_t mask = cap - 1;
  size_t count = 0;
  for (const auto& p : cloud.points) {
    const uint64_t k = g.key(p);
    uint64_t h = (k * 0x9E3779B97F4A7C15ull) >> 20;
    for (;; ++h) {
      uint64_t& s = slots[h & mask];
      if (s == k) break;
      if (s == empty) {
        s = k, ++count;
        break;
      }
    }
  }
  return count;
}

}  // namespace

size_t countVoxels(const PointCloud& cloud, double voxel) {
  cloud.validate();
  if (cloud.empty()) return 0;
  std::vector<uint64_t> slots;
  return countDistinct(cloud, makeGrid(cloud, voxel), slots);
}

double chooseVoxel(const PointCloud& cloud, const AutoVoxel& rule) {
  if (rule.max_points == 0) throw RegistrationError("chooseVoxel: max_points must be > 0");
  if (!(rule.voxel_min_m > 0) || !(rule.voxel_max_m >= rule.voxel_min_m))
    throw RegistrationError("chooseVoxel: need 0 < voxel_min_m <= voxel_max_m");
  cloud.validate();
  if (cloud.size() <= rule.max_points) return 0;
  const int top = int(std::floor(4 * std::log2(rule.voxel_max_m / rule.voxel_min_m) + 1e-9));
  auto voxel = [&](int k) { return rule.voxel_min_m * std::exp2(k / 4.0); };
  std::vector<uint64_t> slots;
  Eigen::Vector3f lo_p = cloud.points[0], hi_p = cloud.points[0];
  for (auto& p : cloud.points) lo_p = lo_p.cwiseMin(p), hi_p = hi_p.cwiseMax(p);
  const double extent = double((hi_p - lo_p).maxCoeff());
  auto fits = [&](int k) {
    if (extent / voxel(k) >= double(1 << 20)) return false;  // finer than the grid can index
    return countDistinct(cloud, makeGrid(cloud, voxel(k)), slots) <= rule.max_points;
  };
  // Smallest k whose count fits (the count falls with the voxel; bisection over the ladder).
  int lo = 0, hi = top;
  if (!fits(hi)) return voxel(hi);
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (fits(mid)) hi = mid;
    else lo = mid + 1;
  }
  return voxel(lo);
}

PointCloud voxelDownsample(const PointCloud& cloud, double voxel) {
  if (!(voxel > 0) || !std::isfinite(voxel)) throw RegistrationError("voxelDownsample: the voxel size must be > 0");
  cloud.validate();
  const size_t n = cloud.size();
  if (n == 0) {
    PointCloud out = cloud;
    out.covariances.clear();
    return out;
  }
  const Grid g = makeGrid(cloud, voxel);
  std::vector<std::pair<uint64_t, uint32_t>> keys(n);
  for (size_t i = 0; i < n; ++i) keys[i] = {g.key(cloud.points[i]), uint32_t(i)};
  std::sort(keys.begin(), keys.end());
  PointCloud out;
  const bool nrm = cloud.hasNormals(), tmp = cloud.hasTemperature(), col = cloud.hasColour();
  for (size_t a = 0; a < n;) {
    size_t b = a;
    Eigen::Vector3d sp = Eigen::Vector3d::Zero(), sn = Eigen::Vector3d::Zero(), sc = Eigen::Vector3d::Zero();
    double st = 0;
    int nt = 0;
    const Eigen::Vector3f ref = cloud.points[keys[a].second];
    for (; b < n && keys[b].first == keys[a].first; ++b) {
      const uint32_t i = keys[b].second;
      sp += (cloud.points[i] - ref).cast<double>();
      if (nrm) {
        // Flip into the first normal's hemisphere before averaging.
        Eigen::Vector3d nn = cloud.normals[i].cast<double>();
        if (nn.dot(cloud.normals[keys[a].second].cast<double>()) < 0) nn = -nn;
        sn += nn;
      }
      if (col) sc += cloud.colour[i].cast<double>();
      if (tmp && cloud.temperatureValid(i)) st += cloud.temperature[i], ++nt;
    }
    const double m = double(b - a);
    out.points.push_back(ref + (sp / m).cast<float>());
    if (nrm) {
      const double len = sn.norm();
      out.normals.push_back(len > 1e-9 ? Eigen::Vector3f((sn / len).cast<float>()) : cloud.normals[keys[a].second]);
    }
    if (col) out.colour.push_back((sc / m).cast<float>());
    if (tmp) {
      out.temperature.push_back(nt ? float(st / nt) : NAN);
      out.temperature_valid.push_back(nt ? 1 : 0);
    }
    a = b;
  }
  return out;
}

Method methodFromName(const std::string& s) {
  if (s == "p2p" || s == "point-to-point") return Method::PointToPoint;
  if (s == "p2plane" || s == "point-to-plane") return Method::PointToPlane;
  if (s == "thermo" || s == "thermo-icp") return Method::Thermo;
  if (s == "gicp" || s == "generalized-icp") return Method::Gicp;
  throw RegistrationError("unknown registration method '" + s + "' (use p2p, p2plane, gicp or thermo)");
}

std::string methodName(Method m) {
  switch (m) {
    case Method::PointToPoint: return "p2p";
    case Method::PointToPlane: return "p2plane";
    case Method::Thermo: return "thermo";
    case Method::Gicp: return "gicp";
  }
  return "?";
}

bool usesPlaneMetric(const Params& p) {
  return p.method == Method::Gicp || (p.method == Method::PointToPlane && p.plane.agreement_epsilon > 0);
}

double defaultGateFloor(const Params& p, double target_spacing_m) {
  double floor = kGateFloorSpacings * target_spacing_m;
  // GICP's covariances give a pair unit variance (1 m^2) along the planes: within 1 m a pair is
  // no outlier in its own model, so its gate does not shrink below that.
  // Point-to-plane with normal agreement: the same (its weights are GICP's along the normal).
  if (usesPlaneMetric(p)) floor = std::max(floor, kPlaneMetricGateFloorM);
  return std::min(floor, p.rejection.max_distance);
}

double adaptiveKernelScale(const Params& p, double gate_m) { return usesPlaneMetric(p) ? gate_m : gate_m / 3; }

int normalNeighbours(const Params& p) {
  if (p.normal_k > 0) return p.normal_k;
  return p.method == Method::PointToPlane || p.method == Method::Gicp ? p.gicp.k : kOtherNormalK;
}

double RobustKernel::weight(double r) const {
  const double a = std::abs(r), c = scale;
  switch (type) {
    case Kernel::None: return 1;
    case Kernel::Huber: return a <= c ? 1 : c / a;
    case Kernel::Tukey: {
      if (a >= c) return 0;
      const double u = 1 - (r / c) * (r / c);
      return u * u;
    }
    case Kernel::Cauchy: return 1 / (1 + (r / c) * (r / c));
  }
  return 1;
}

double RobustKernel::rho(double r) const {
  const double a = std::abs(r), c = scale;
  switch (type) {
    case Kernel::None: return 0.5 * r * r;
    case Kernel::Huber: return a <= c ? 0.5 * r * r : c * (a - 0.5 * c);
    case Kernel::Tukey: {
      if (a >= c) return c * c / 6;
      const double u = 1 - (r / c) * (r / c);
      return c * c / 6 * (1 - u * u * u);
    }
    case Kernel::Cauchy: return 0.5 * c * c * std::log1p((r / c) * (r / c));
  }
  return 0;
}

}  // namespace rc::reg
