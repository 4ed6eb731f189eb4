#pragma once
// Analytic scenes for the fusion tests: axis-aligned boxes and planes with a temperature and a
// colour, exact ray casts, sweeps of a laser on a moving robot, and images rendered by ray casting
// every pixel centre (so every expected value is known in closed form).
#include <rc/fusion/fusion.hpp>

#include <functional>
#include <limits>
#include <vector>

namespace synth {

using Eigen::Vector3d;
using rc::fusion::Isometry3d;

struct Surface {
  bool box = false;
  Vector3d lo = Vector3d::Zero(), hi = Vector3d::Zero();         // box
  Vector3d point = Vector3d::Zero(), normal = Vector3d::UnitZ();  // plane (normal unit)
  // Temperature as a function of the hit point (default uniform).
  std::function<double(const Vector3d&)> temperature;
  double uniform_c = 20.0;
  uint8_t rgb[3] = {128, 128, 128};
  double tempAt(const Vector3d& p) const { return temperature ? temperature(p) : uniform_c; }
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  int surface = -1;
};

struct Scene {
  std::vector<Surface> surfaces;

  int addPlane(const Vector3d& p, const Vector3d& n, double temp_c) {
    Surface s;
    s.point = p;
    s.normal = n.normalized();
    s.uniform_c = temp_c;
    surfaces.push_back(s);
    return int(surfaces.size()) - 1;
  }
  int addBox(const Vector3d& lo, const Vector3d& hi, double temp_c) {
    Surface s;
    s.box = true;
    s.lo = lo;
    s.hi = hi;
    s.uniform_c = temp_c;
    surfaces.push_back(s);
    return int(surfaces.size()) - 1;
  }

  Hit cast(const Vector3d& o, const Vector3d& d) const {
    Hit h;
    for (size_t k = 0; k < surfaces.size(); ++k) {
      const Surface& s = surfaces[k];
      double t = std::numeric_limits<double>::infinity();
      if (s.box) {
        double t0 = -1e300, t1 = 1e300;
        bool miss = false;
        for (int a = 0; a < 3; ++a) {
          if (std::fabs(d[a]) < 1e-15) {
            if (o[a] < s.lo[a] || o[a] > s.hi[a]) miss = true;
            continue;
          }
          double ta = (s.lo[a] - o[a]) / d[a], tb = (s.hi[a] - o[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (!miss && t0 <= t1 && t0 > 1e-9) t = t0;
      } else {
        const double den = s.normal.dot(d);
        if (std::fabs(den) > 1e-12) {
          const double tt = s.normal.dot(s.point - o) / den;
          if (tt > 1e-9) t = tt;
        }
      }
      if (t < h.t) {
        h.t = t;
        h.surface = int(k);
      }
    }
    return h;
  }
};

using PoseFn = std::function<Isometry3d(int64_t)>;

inline Isometry3d staticPose(const Isometry3d& T) { return T; }

// Odometry samples every period_us over [t0, t1] (inclusive, with margins).
inline rc::fusion::PoseBuffer poseBuffer(const PoseFn& f, int64_t t0, int64_t t1, int64_t period_us = 20000) {
  rc::fusion::PoseBuffer pb(1e4, 1000000);
  for (int64_t t = t0 - 2 * period_us; t <= t1 + 2 * period_us; t += period_us) pb.add(t, f(t));
  return pb;
}

struct SweepSpec {
  int lines = 40;
  int beams = 241;
  double angle_min_rad = -120.0 * M_PI / 180;  // with noddingRig: -30 .. +30 deg about forward
  double angle_step_rad = 0.25 * M_PI / 180;
  double beam_time_s = 0.025 / 1440.0;
  double line_period_s = 0.025;
  double q0 = -0.3, q1 = 0.3;  // joint angle from the first to the last beam of the sweep
  int64_t start_us = 1'000'000;
  double noise_m = 0.0;
  uint32_t seed = 1;
};

// A sweep of the rig on the robot moving as T_world_robot(t), in the scene (exact ranges, plus
// optional Gaussian noise). Also returns the true world hit point of every grid cell.
inline rc::fusion::SweepData makeSweep(const Scene& sc, const rc::fusion::LaserRig& rig, const PoseFn& T_world_robot,
                                       const SweepSpec& sp, std::vector<Vector3d>* truth = nullptr,
                                       std::vector<int>* surface = nullptr) {
  rc::fusion::SweepData s;
  s.sweep_id = 7;
  s.lines = sp.lines;
  s.beams = sp.beams;
  s.beam_time_s = sp.beam_time_s;
  s.angle_min_rad = sp.angle_min_rad;
  s.angle_step_rad = sp.angle_step_rad;
  const size_t n = size_t(sp.lines) * sp.beams;
  s.ranges_m.resize(n);
  s.intensities.resize(n);
  s.joint_rad.resize(n);
  if (truth) truth->assign(n, Vector3d::Constant(std::nan("")));
  if (surface) surface->assign(n, -1);
  uint64_t state = sp.seed * 6364136223846793005ULL + 1442695040888963407ULL;
  auto gauss = [&]() {
    auto u01 = [&]() {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return (double((state >> 11)) + 0.5) / double(1ULL << 53);
    };
    return std::sqrt(-2 * std::log(u01())) * std::cos(2 * M_PI * u01());
  };
  const double total = (sp.lines - 1) * sp.line_period_s + (sp.beams - 1) * sp.beam_time_s;
  for (int l = 0; l < sp.lines; ++l) {
    const int64_t t0 = sp.start_us + int64_t(std::llround(l * sp.line_period_s * 1e6));
    s.line_stamps_us.push_back(t0);
    for (int b = 0; b < sp.beams; ++b) {
      const size_t k = size_t(l) * sp.beams + b;
      const double tb_s = l * sp.line_period_s + b * sp.beam_time_s;
      const double q = sp.q0 + (sp.q1 - sp.q0) * (total > 0 ? tb_s / total : 0);
      s.joint_rad[k] = float(q);
      const double qf = double(float(q));
      const int64_t tb = t0 + int64_t(std::llround(b * sp.beam_time_s * 1e6));
      const Isometry3d T = T_world_robot(tb) * rig.T_robot_head * rig.chain.T_head_laser(qf);
      const double ang = sp.angle_min_rad + b * sp.angle_step_rad;
      const Vector3d d = T.linear() * Vector3d(std::cos(ang), std::sin(ang), 0.0);
      const Hit h = sc.cast(T.translation(), d);
      if (h.surface < 0 || h.t > rig.range_max_m) {
        s.ranges_m[k] = 0;
        continue;
      }
      s.ranges_m[k] = float(h.t + sp.noise_m * gauss());
      s.intensities[k] = 1000.0f;
      if (truth) (*truth)[k] = T.translation() + h.t * d;
      if (surface) (*surface)[k] = h.surface;
    }
  }
  return s;
}

inline rc::fusion::ThermalImage thermalImage(const Scene& sc, const rc::geometry::CameraModel& m,
                                             const Isometry3d& T_world_camera, int64_t stamp, int64_t id) {
  rc::fusion::ThermalImage im;
  im.stamp_us = stamp;
  im.frame_id = id;
  im.model = m;
  im.temperature_c.resize(size_t(m.width) * m.height);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const Vector3d d = T_world_camera.linear() * m.ray(Eigen::Vector2d(u, v));
      const Hit h = sc.cast(T_world_camera.translation(), d);
      im.temperature_c[size_t(v) * m.width + u] =
          h.surface < 0 ? -30.0f : float(sc.surfaces[h.surface].tempAt(T_world_camera.translation() + h.t * d));
    }
  return im;
}

inline rc::fusion::RgbImage rgbImage(const Scene& sc, const rc::geometry::CameraModel& m,
                                     const Isometry3d& T_world_camera, int64_t stamp, int64_t id) {
  rc::fusion::RgbImage im;
  im.stamp_us = stamp;
  im.frame_id = id;
  im.model = m;
  im.bgr.resize(size_t(m.width) * m.height * 3);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const Vector3d d = T_world_camera.linear() * m.ray(Eigen::Vector2d(u, v));
      const Hit h = sc.cast(T_world_camera.translation(), d);
      uint8_t* px = &im.bgr[3 * (size_t(v) * m.width + u)];
      for (int c = 0; c < 3; ++c) px[c] = h.surface < 0 ? 0 : sc.surfaces[h.surface].rgb[2 - c];
    }
  return im;
}

// A camera at `eye` looking at `target` (optical z forward, y down, world z up).
inline Isometry3d lookAt(const Vector3d& eye, const Vector3d& target) {
  const Vector3d z = (target - eye).normalized();
  Vector3d x = z.cross(Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Vector3d::UnitX();
  x.normalize();
  const Vector3d y = z.cross(x);
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

// The nodding rig: the head 0.5 m above the robot origin, turned so that the laser's x (its
// nodding axis) is the robot's y: beam -90 deg looks forward and nodding tilts it up and down.
inline rc::fusion::LaserRig noddingRig() {
  rc::fusion::LaserRig rig;
  rig.chain = rc::geometry::KinematicChain::nodding();
  rig.T_robot_head = rc::geometry::fromXyzRpy(0, 0, 0.5, 0, 0, M_PI / 2);
  return rig;
}

}  // namespace synth
