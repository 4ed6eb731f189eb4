#pragma once
// A simulated 2D scanning laser range finder (Hokuyo UTM-30LX by default) in an rc::sim::Scene.
//
// Laser frame: x forward, y left, z up; beam i points along [cos b, sin b, 0] with
// b = angle_min_rad + i * angle_step_rad, and is measured at stamp_us + i * beam_time_s.
//
// Each beam is a cone of full angle divergence_rad sampled by sub_rays rays (equal-area spiral,
// equal weights: a top-hat spot). Every sub-ray that hits returns energy
//   e_k = w_k * reflectivity * cos(incidence) / r_k^2        (w_k = 1 / sub_rays)
// The hits are sorted by range and split into echoes wherever two consecutive ranges differ by
// more than mixing_max_gap_m. The echo with the most energy is reported, at the energy-weighted
// mean range of its sub-rays: when the footprint straddles a depth edge closer than the gap, the
// range falls between foreground and background (a "mixed pixel", as real scanners produce);
// when fore- and background are farther apart, the stronger one wins. The echo is detected if its
// energy is at least detection_threshold_m2 and its range is in [range_min_m, range_max_m];
// otherwise the beam reports 0 (no return). Gaussian range noise is added last.
//
// Multi-echo (BeamReturn::echoes, EchoBuffers; the World reports them with multi_echo): every
// echo that passes the same detection test, up to kMaxEchoes, nearest first, each at its own
// energy-weighted range and intensity. A footprint straddling a depth edge wider than
// mixing_max_gap_m gives two echoes (foreground, background); a narrower one gives one echo, the
// blended mixed pixel. The reported (primary) return stays the strongest echo.
//
// Noise is counter-based: beam i of the scan stamped stamp_us uses a generator seeded from
// (seed, stamp_us, i), so a scan is reproducible whatever else was simulated before it.
#include <cstdint>
#include <functional>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/scene.hpp>
#include <string>
#include <vector>

namespace rc::sim {

struct LaserModel {
  std::string model = "UTM-30LX";
  int beams = 1081;                                                // steps 0..1080
  double angle_min_rad = -135.0 * 3.14159265358979323846 / 180.0;  // beam 0, rad
  double angle_step_rad = 0.25 * 3.14159265358979323846 / 180.0;   // between beams, rad
  double line_period_s = 0.025;         // one scan every 25 ms (2400 rpm mirror)
  double beam_time_s = 0.025 / 1440.0;  // time between beams: 1440 steps per turn
  double range_min_m = 0.023;           // shorter returns are reported as 0
  double range_max_m = 30.0;            // longer returns are reported as 0
  double range_noise_sigma_m = 0.010;   // Gaussian, constant over range; 0 = off
  // Full angle of the beam cone. Hokuyo does not publish it for the UTM-30LX; 0.3 deg (5.2 mrad,
  // 16 cm spot at 30 m) lies between comparable scanners (SICK LMS500 HR 4.6 mrad, TiM 8.6 mrad)
  // and just above the 0.25 deg step, so footprints of neighbouring beams touch: an edge then
  // gives one or two mixed pixels, as seen in real UTM-30LX scans. 0 = an ideal thin ray.
  double divergence_rad = 0.3 * 3.14159265358979323846 / 180.0;
  int sub_rays = 7;               // rays per beam over the footprint (1 = centre ray only)
  double mixing_max_gap_m = 1.0;  // depth gap that splits sub-ray returns into separate echoes
  // Minimum returned energy reflectivity*cos(incidence)/r^2 (1/m^2) of the reported echo. 1e-3
  // reproduces the datasheet: 10 % reflectance is seen to 10 m and white (~0.9) to 30 m.
  double detection_threshold_m2 = 1e-3;
  double intensity_scale = 10000.0;    // intensity of reflectivity 1 at normal incidence, <= 1 m
  double intensity_ref_range_m = 1.0;  // intensity falls as (ref/r)^2 beyond this range
  // Pose sampling during a line: 0 = call the pose function for every beam (exact); K > 0 =
  // call it K + 1 times over the line and interpolate (translation linear, rotation slerp).
  int pose_samples = 0;
  std::uint64_t seed = 1;  // noise seed
  // Report every echo of a beam as well (the UTM-30LX's ND/NE), not only the primary return.
  // Read by whoever runs the laser (the simulator's World); SimulatedLaser fills echo buffers
  // whenever it is given some.
  bool multi_echo = false;
  static constexpr int kMaxEchoes = 3;  // echoes per beam at most (rc::sensors::kMaxEchoes)

  double beamAngle(int i) const { return angle_min_rad + i * angle_step_rad; }
  // Offset of beam i from the scan stamp, microseconds (rounded).
  std::int64_t beamOffsetUs(int i) const;
  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// One beam's measurement (for tests and ground truth).
struct BeamReturn {
  float range_m = 0.0f;            // reported, with noise; 0 = no return
  float intensity = 0.0f;          // 0 when no return
  double noiseless_range_m = 0.0;  // before noise; 0 = no return
  bool mixed = false;              // the reported echo combines sub-rays from several primitives
  int primitive = -1;              // primitive hit by the strongest sub-ray of the echo
  // Every detected echo, nearest first (with noise; the primary return's own value where it is
  // one of them); 0 past `echoes`.
  int echoes = 0;
  float echo_range_m[LaserModel::kMaxEchoes] = {};
  float echo_intensity[LaserModel::kMaxEchoes] = {};
  double echo_noiseless_range_m[LaserModel::kMaxEchoes] = {};
};

// Where a scan writes its echoes: per beam the count, and kMaxEchoes slots per beam (beam i,
// echo e at i * kMaxEchoes + e), 0 past the count. intensities may be null.
struct EchoBuffers {
  std::uint8_t* counts = nullptr;
  float* ranges_m = nullptr;
  float* intensities = nullptr;
};

struct ScanResult {
  std::int64_t stamp_us = 0;  // time of beam 0
  std::vector<float> ranges_m;
  std::vector<float> intensities;
};

using PoseAtFn = std::function<rc::geometry::Isometry3d(std::int64_t t_us)>;

class SimulatedLaser {
 public:
  // Throws std::invalid_argument if the model is invalid or the scene is null.
  SimulatedLaser(std::shared_ptr<const Scene> scene, LaserModel model = {});

  const LaserModel& model() const { return model_; }
  const Scene& scene() const { return *scene_; }

  // One scan: T_world_laser_at(t) gives the laser pose at each beam's time. ranges_m and
  // intensities (may be null) must hold model().beams values. Thread-safe (const, no state).
  void scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at, float* ranges_m,
            float* intensities) const;
  // The same, also writing every beam's echoes (EchoBuffers; counts and ranges_m not null).
  void scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at, float* ranges_m,
            float* intensities, const EchoBuffers& echoes) const;
  // The same with a laser that does not move during the line.
  void scan(std::int64_t stamp_us, const rc::geometry::Isometry3d& T_world_laser, float* ranges_m,
            float* intensities) const;
  ScanResult scan(std::int64_t stamp_us, const PoseAtFn& T_world_laser_at) const;

  // Beam i of the scan stamped stamp_us, with the laser at T_world_laser.
  BeamReturn beam(const rc::geometry::Isometry3d& T_world_laser, int i,
                  std::int64_t stamp_us) const;

  // Sub-ray k of beam i, unit direction in the laser frame.
  Eigen::Vector3d subRayDirection(int i, int k) const;
  int subRayCount() const { return static_cast<int>(offsets_.size()); }

 private:
  BeamReturn measure(const rc::geometry::Isometry3d& T_world_laser, int i,
                     std::int64_t stamp_us) const;

  std::shared_ptr<const Scene> scene_;
  LaserModel model_;
  std::vector<Eigen::Vector2d> offsets_;  // per sub-ray: tan of the angular offset (in-plane, out)
  std::vector<double> cos_b_, sin_b_;
  std::vector<Eigen::Vector3d> directions_;  // subRayDirection(i, k) at [i * subRayCount() + k]
};

}  // namespace rc::sim
