// Radiometry: Planck radiance and its inverse, Fresnel directional emissivity, sky radiance,
// apparent temperature, the sensor's offset and validation.
#include <gtest/gtest.h>

#include <cmath>
#include <rc/simulation/thermal.hpp>
#include <stdexcept>

namespace {

using rc::sim::apparentTemperatureC;
using rc::sim::directionalEmissivity;
using rc::sim::Environment;
using rc::sim::environmentRadiance;
using rc::sim::Radiometry;
using rc::sim::ThermalSensor;
constexpr double kPi = 3.14159265358979323846;

double cosd(double deg) { return std::cos(deg * kPi / 180); }

TEST(Radiometry, RadianceInvertsExactly) {
  const Radiometry r;
  for (double t = -80; t <= 500; t += 0.37)
    EXPECT_NEAR(r.temperatureC(r.radiance(t)), t, 1e-9) << t;  // closed-form inverse
  EXPECT_EQ(r.radiance(-273.15), 0.0);
  EXPECT_EQ(r.radiance(-300), 0.0);
}

TEST(Radiometry, PlanckAt10umGrowsLikeTToTheFifthNearRoomTemperature) {
  const Radiometry r;
  EXPECT_GT(r.radiance(21), r.radiance(20));
  // d ln B / d ln T = x e^x / (e^x - 1), x = c2 / (lambda T) = 4.908 at 20 degC: 4.945.
  const double T = 293.15, h = 1e-3;
  const double slope = (std::log(r.radiance(20 + h)) - std::log(r.radiance(20 - h))) /
                       (std::log(T + h) - std::log(T - h));
  EXPECT_NEAR(slope, 4.945, 2e-3);
  // A blackbody one kelvin warmer: the absolute radiance value itself (c2 = 14387.77 um K).
  EXPECT_NEAR(r.radiance(20), 1.0 / std::expm1(14387.77 / (10 * 293.15)), 1e-15);
}

TEST(Emissivity, NormalIncidenceGivesTheMaterialValue) {
  for (double e : {0.0, 0.05, 0.1, 0.5, 0.9, 0.95, 0.98, 1.0})
    EXPECT_NEAR(directionalEmissivity(e, 1.0), e, 1e-12) << e;
}

TEST(Emissivity, FresnelOfGlassAtBrewstersAngle) {
  // eps_n = 0.96 is n = 1.5 (R0 = 0.04). At Brewster's angle atan(1.5) Rp = 0 and
  // Rs = ((cos i - n cos t) / (cos i + n cos t))^2 = 0.14793, so eps = 1 - Rs / 2.
  const double ci = std::cos(std::atan(1.5)), si = std::sin(std::atan(1.5));
  const double ct = std::sqrt(1 - si * si / 2.25);
  const double rs = std::pow((ci - 1.5 * ct) / (ci + 1.5 * ct), 2);
  EXPECT_NEAR(rs, 0.14793, 1e-5);
  EXPECT_NEAR(directionalEmissivity(0.96, ci), 1 - rs / 2, 1e-12);
}

TEST(Emissivity, HighEmissivityIsFlatTo45DegreesThenFalls) {
  for (double e : {0.9, 0.95, 0.98}) {
    for (double a = 0; a <= 45; a += 5)
      EXPECT_NEAR(directionalEmissivity(e, cosd(a)), e, 0.012) << e << " at " << a << " deg";
    EXPECT_LT(directionalEmissivity(e, cosd(60)), e - 0.035) << e;
    EXPECT_LT(directionalEmissivity(e, cosd(70)), e - 0.1) << e;
    EXPECT_LT(directionalEmissivity(e, cosd(89)), 0.2) << e;
    EXPECT_NEAR(directionalEmissivity(e, 0.0), 0.0, 1e-12) << e;
    double prev = 2;  // monotone in the angle
    for (double a = 0; a <= 90; a += 1) {
      const double v = directionalEmissivity(e, cosd(a));
      EXPECT_LE(v, prev + 1e-12);
      prev = v;
    }
  }
  // Documented values (thermal.hpp): 0.95 -> 0.90 at 60 deg, 0.82 at 70 deg.
  EXPECT_NEAR(directionalEmissivity(0.95, cosd(60)), 0.8985, 5e-4);
  EXPECT_NEAR(directionalEmissivity(0.95, cosd(70)), 0.8157, 5e-4);
}

TEST(Emissivity, LowEmissivityMetalLikeRisesBeforeGrazing) {
  EXPECT_NEAR(directionalEmissivity(0.1, cosd(40)), 0.103, 1e-3);
  EXPECT_GT(directionalEmissivity(0.1, cosd(80)), 0.2);
  EXPECT_NEAR(directionalEmissivity(0.1, 0.0), 0.0, 1e-12);
}

TEST(Radiometry, ApparentTemperatureBlendsSurfaceAndReflection) {
  const Radiometry r;
  const double l20 = r.radiance(20);
  EXPECT_NEAR(apparentTemperatureC(r, 40, 1.0, 1.0, l20), 40, 1e-9);
  EXPECT_NEAR(apparentTemperatureC(r, 40, 0.0, 1.0, l20), 20, 1e-9);
  // eps 0.95 at 40 degC before 20 degC surroundings: closed form.
  const double expected = r.temperatureC(0.95 * r.radiance(40) + 0.05 * l20);
  EXPECT_NEAR(apparentTemperatureC(r, 40, 0.95, 1.0, l20), expected, 1e-9);
  EXPECT_NEAR(expected, 39.08, 0.01);
  // Reading independent of the glancing angle to 40 deg (within 1.2 NETD), not beyond 60.
  EXPECT_NEAR(apparentTemperatureC(r, 40, 0.95, cosd(40), l20), expected, 0.12);
  EXPECT_LT(apparentTemperatureC(r, 40, 0.95, cosd(60), l20), expected - 0.8);
}

TEST(Radiometry, SkyIsColdAtTheZenithAndAmbientAtTheHorizon) {
  const Radiometry r;
  Environment indoor;
  indoor.ambient_c = 18;
  for (const Eigen::Vector3d& d :
       {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, -1)})
    EXPECT_NEAR(environmentRadiance(indoor, r, d), r.radiance(18), 1e-15);
  Environment out = indoor;
  out.sky_c = -25;
  EXPECT_NEAR(r.temperatureC(environmentRadiance(out, r, {0, 0, 1})), -25, 1e-9);
  EXPECT_NEAR(r.temperatureC(environmentRadiance(out, r, {0, 0, 7})), -25, 1e-9);  // any length
  EXPECT_NEAR(r.temperatureC(environmentRadiance(out, r, {1, 0, 0})), 18, 1e-9);
  EXPECT_NEAR(r.temperatureC(environmentRadiance(out, r, {1, 0, -0.5})), 18, 1e-9);  // ground
  double prev = 1e9;
  for (double e = 1; e <= 90; e += 1) {
    const double t = r.temperatureC(
        environmentRadiance(out, r, {std::cos(e * kPi / 180), 0, std::sin(e * kPi / 180)}));
    EXPECT_LT(t, prev) << e;
    EXPECT_GE(t, -25 - 1e-9);
    prev = t;
  }
}

TEST(ThermalSensor, OffsetIsSeededAndValidated) {
  ThermalSensor a, b;
  b.seed = 2;
  EXPECT_EQ(a.offsetC(), ThermalSensor{}.offsetC());
  EXPECT_NE(a.offsetC(), b.offsetC());
  EXPECT_LT(std::abs(a.offsetC()), 5 * a.offset_sigma_c);
  a.offset_sigma_c = 0;
  EXPECT_EQ(a.offsetC(), 0.0);
  a.validate();
  ThermalSensor bad;
  bad.samples_per_axis = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = ThermalSensor{};
  bad.netd_c = -0.1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = ThermalSensor{};
  bad.assumed_emissivity = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = ThermalSensor{};
  bad.radiometry.wavelength_um = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
