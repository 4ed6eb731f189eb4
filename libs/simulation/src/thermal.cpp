// Radiometry of the simulated thermal camera (thermal.hpp).
#include <algorithm>
#include <cmath>
#include <rc/simulation/thermal.hpp>
#include <stdexcept>
#include <string>

#include "thermal_noise.hpp"

namespace rc::sim {

namespace {

constexpr double kC2 = 14387.77;  // second radiation constant, µm K
constexpr double kZeroC = 273.15;

}  // namespace

double Radiometry::radiance(double t_c) const {
  const double t_k = t_c + kZeroC;
  if (!(t_k > 0)) return 0.0;
  return 1.0 / std::expm1(kC2 / (wavelength_um * t_k));
}

double Radiometry::temperatureC(double radiance) const {
  if (!(radiance > 0)) return -kZeroC;
  return kC2 / (wavelength_um * std::log1p(1.0 / radiance)) - kZeroC;
}

void Radiometry::validate() const {
  if (!(wavelength_um > 0.1 && wavelength_um < 1000))
    throw std::invalid_argument("Radiometry.wavelength_um must be in (0.1, 1000) µm");
}

double directionalEmissivity(double eps_n, double cos_i) {
  if (!(eps_n > 0)) return 0.0;
  if (eps_n >= 1.0) return 1.0;
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  const double r0 = std::sqrt(1.0 - eps_n);
  const double n = (1.0 + r0) / (1.0 - r0);
  const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_i * cos_i)) / n;
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - sin_t * sin_t));
  const double rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
  const double rp = (n * cos_i - cos_t) / (n * cos_i + cos_t);
  return std::clamp(1.0 - 0.5 * (rs * rs + rp * rp), 0.0, 1.0);
}

double environmentRadiance(const Environment& env, const Radiometry& r,
                           const Eigen::Vector3d& dir) {
  const double l_amb = r.radiance(env.ambient_c);
  if (!env.sky_c || !(dir.z() > 0)) return l_amb;
  const double eps_z = std::clamp(r.radiance(*env.sky_c) / l_amb, 0.0, 1.0);
  const double sin_e = std::min(1.0, dir.z() / dir.norm());
  if (sin_e < 1e-6) return l_amb;
  return (1.0 - std::pow(1.0 - eps_z, 1.0 / sin_e)) * l_amb;
}

double apparentTemperatureC(const Radiometry& r, double surface_c, double eps_n, double cos_i,
                            double reflected_radiance) {
  const double e = directionalEmissivity(eps_n, cos_i);
  return r.temperatureC(e * r.radiance(surface_c) + (1.0 - e) * reflected_radiance);
}

double ThermalSensor::offsetC() const {
  return offset_sigma_c * detail::gaussianFromCounter(seed, 0x6f6666736574ULL, 0);
}

double ThermalSensor::driftC(std::int64_t stamp_us) const {
  if (!(drift_sigma_c_per_min > 0)) return 0;
  const double t_s = 1e-6 * static_cast<double>(stamp_us);
  const double k = std::floor(t_s / ffc_interval_s);
  const double since_s = t_s - k * ffc_interval_s;
  const double rate_c_per_s =
      drift_sigma_c_per_min / 60.0 *
      detail::gaussianFromCounter(seed, 0x6472696674ULL, static_cast<std::uint64_t>(static_cast<std::int64_t>(k)));
  return rate_c_per_s * since_s;
}

double ThermalSensor::fixedPatternC(int px, int py, int width, int height, double cx, double cy) const {
  double v = 0;
  if (vignetting_c != 0) {
    const double rx = std::max(cx, width - cx), ry = std::max(cy, height - cy);
    const double dx = px + 0.5 - cx, dy = py + 0.5 - cy;
    v += vignetting_c * (dx * dx + dy * dy) / (rx * rx + ry * ry);
  }
  if (fixed_pattern_sigma_c > 0)
    v += fixed_pattern_sigma_c *
         detail::gaussianFromCounter(seed, 0x66706eULL,
                                     static_cast<std::uint64_t>(py) * static_cast<std::uint64_t>(width) + px);
  return v;
}

void ThermalSensor::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("ThermalSensor." + what); };
  if (samples_per_axis < 1 || samples_per_axis > 8) bad("samples_per_axis must be in 1..8");
  if (!(netd_c >= 0 && netd_c < 100)) bad("netd_c must be in [0, 100) degC");
  if (!(offset_sigma_c >= 0 && offset_sigma_c < 100)) bad("offset_sigma_c must be in [0, 100)");
  if (!(std::abs(vignetting_c) < 50)) bad("vignetting_c must be in (-50, 50) degC");
  if (!(fixed_pattern_sigma_c >= 0 && fixed_pattern_sigma_c < 50)) bad("fixed_pattern_sigma_c must be in [0, 50) degC");
  if (!(drift_sigma_c_per_min >= 0 && drift_sigma_c_per_min < 50))
    bad("drift_sigma_c_per_min must be in [0, 50) degC/min");
  if (!(ffc_interval_s >= 1 && ffc_interval_s < 1e6)) bad("ffc_interval_s must be in [1, 1e6) s");
  if (!(assumed_emissivity > 0.01 && assumed_emissivity <= 1))
    bad("assumed_emissivity must be in (0.01, 1]");
  if (assumed_reflected_c && !(*assumed_reflected_c > -273.15 && *assumed_reflected_c < 1e4))
    bad("assumed_reflected_c must be in (-273.15, 10000) degC");
  radiometry.validate();
}

}  // namespace rc::sim
