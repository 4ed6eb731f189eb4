#pragma once
// Thermal-infrared radiometry of the simulated thermal camera (after Nagatani, Otake and Yoshida,
// "Three-dimensional thermography mapping for mobile rescue robots"): a pixel measures the
// radiance that reaches it,
//
//   L = eps(theta) * B(T_surface) + (1 - eps(theta)) * L_reflected,
//
// averaged over its footprint, and reports the temperature of the blackbody with that radiance
// (the camera's emissivity setting is 1 unless set). Radiance does not depend on distance (no
// atmosphere over a few metres), so neither does the reading.
//
//  - B is Planck's law at one effective wavelength (10 µm, the middle of an 8-14 µm
//    microbolometer band): B(T) = 1 / (exp(c2 / (lambda T)) - 1), arbitrary units. Near 300 K it
//    grows as T^4.8 (the whole-spectrum Stefan-Boltzmann law: T^4); closed-form inverse.
//  - eps(theta) is the unpolarised Fresnel emissivity 1 - (Rs + Rp) / 2 of a smooth surface with
//    the real refractive index n that gives the material's normal emissivity eps_n:
//    ((n - 1) / (n + 1))^2 = 1 - eps_n. High-emissivity surfaces (eps_n >= 0.9, n <= 1.9) keep
//    their emissivity to within 0.012 up to 45 deg, then lose it (0.95 -> 0.90 at 60 deg, 0.82
//    at 70 deg, 0 at grazing), so readings of warm or cold surfaces drift towards the reflected
//    temperature beyond ~45-60 deg. Low-emissivity surfaces (aluminium 0.05-0.2) are mostly
//    mirror: their reading is the reflected radiance, whatever their own temperature, and it
//    changes with the view as the mirrored direction moves between sky and ground. (Their
//    emissivity, metal-like, even rises a little towards grazing before falling to 0.)
//  - L_reflected: the environment in the mirror direction r: ground/indoors = B(ambient); with
//    a sky set in the scene, r above the horizon sees the clear-sky radiance (appearance.hpp,
//    Environment): cold at the zenith, ambient at the horizon. No inter-reflections between
//    objects are traced.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <rc/simulation/appearance.hpp>

namespace rc::sim {

struct Radiometry {
  double wavelength_um = 10.0;  // effective wavelength of the Planck approximation, > 0

  // Blackbody radiance at t_c (°C), arbitrary units; 0 at or below absolute zero.
  double radiance(double t_c) const;
  // The inverse: temperature (°C) of a blackbody with this radiance (> 0).
  double temperatureC(double radiance) const;
  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// Emissivity at incidence angle theta (cos_incidence = |cos theta| in [0, 1]) of a surface with
// normal emissivity emissivity_normal in [0, 1] (the Fresnel model above).
double directionalEmissivity(double emissivity_normal, double cos_incidence);

// Radiance the environment sends along -dir towards a surface, i.e. what is seen looking along
// the unit world direction dir (sky above the horizon if the scene has one, else ambient).
double environmentRadiance(const Environment& env, const Radiometry& r,
                           const Eigen::Vector3d& dir_world);

// The apparent (blackbody-equivalent) temperature of a surface at surface_c with normal
// emissivity eps_n, seen at the given incidence, reflecting reflected_radiance.
double apparentTemperatureC(const Radiometry& r, double surface_c, double emissivity_normal,
                            double cos_incidence, double reflected_radiance);

// The thermal camera's sensor (the optics are a CameraModel, camera.hpp).
struct ThermalSensor {
  // Footprint integration: each pixel averages the radiance of n x n rays spread evenly over
  // its square footprint (100 % fill factor), so a pixel across an edge reads a mix and edges
  // blur over about one pixel. 1 = the pixel centre only; 1..8. (A pixel whose rays all see one
  // planar face with a uniform or gradient field, heat sources included, is shaded once at its
  // centre: the same mean to second order in the pixel size, at 1/n^2 of the cost.)
  int samples_per_axis = 3;
  double netd_c = 0.1;          // temporal noise, 1 sigma, °C (Gaussian per pixel and frame)
  double offset_sigma_c = 0.5;  // per-camera offset drawn once from seed, 1 sigma, °C
  std::uint64_t seed = 1;       // noise and offset; frames are reproducible from (seed, stamp)
  Radiometry radiometry;
  // The camera's compensation settings: 1 = report the apparent temperature (the default of
  // radiometric cameras); a lower value with a reflected temperature inverts the equation above.
  double assumed_emissivity = 1.0;
  std::optional<double> assumed_reflected_c;  // default: the scene's ambient

  // Non-uniformity of an uncooled microbolometer (all 0 = a perfectly flat sensor; docs/scenes.md,
  // "Thermal camera errors"). Each is drawn from seed, so frames stay reproducible from
  // (seed, stamp):
  //  - vignetting_c: the reading's change at the image corners (the housing's own radiation and
  //    the lens's fall-off; typically -0.5..-2 °C): + vignetting_c * (r / r_corner)^2 with r the
  //    distance from the principal point;
  //  - fixed_pattern_sigma_c: a per-pixel offset N(0, sigma) drawn once (the residual of the
  //    factory's non-uniformity correction), °C;
  //  - drift_sigma_c_per_min and ffc_interval_s: between two flat-field corrections (one every
  //    ffc_interval_s, the first at stamp 0) the offset drifts linearly at a rate drawn
  //    N(0, drift_sigma_c_per_min) per interval; each correction sets it back to offsetC().
  double vignetting_c = 0;
  double fixed_pattern_sigma_c = 0;
  double drift_sigma_c_per_min = 0;
  double ffc_interval_s = 120;

  // This camera's offset (°C): N(0, offset_sigma_c) drawn from seed.
  double offsetC() const;
  // The drift since the last flat-field correction at stamp_us (°C); 0 when drift is off.
  double driftC(std::int64_t stamp_us) const;
  // The fixed part of pixel (px, py)'s error in an image of width x height with the principal
  // point (cx, cy): vignetting plus fixed pattern (°C), offsetC() not included.
  double fixedPatternC(int px, int py, int width, int height, double cx, double cy) const;
  // True when any non-uniformity term is on.
  bool nonUniform() const { return vignetting_c != 0 || fixed_pattern_sigma_c > 0 || drift_sigma_c_per_min > 0; }
  // Throws std::invalid_argument naming the field.
  void validate() const;
};

}  // namespace rc::sim
