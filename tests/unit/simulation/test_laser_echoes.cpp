// The simulated laser's echoes (multi-echo) at a known depth edge, against the closed form of its
// conical beam model: sub-ray k meets the plane x = X at r_k = X / d_k.x with cos(incidence)
// d_k.x, returns e_k = w rho d_k.x / r_k^2, and an echo is the energy-weighted mean range of the
// sub-rays of one surface.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/laser.hpp>

namespace {

using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::sim::LaserModel;
using rc::sim::Scene;
using rc::sim::SimulatedLaser;

// Back wall: face at x = 3 everywhere; front face at x = near for y < 0 (up to y = -4). The laser
// at the origin looking along +x (beam 540) has the edge y = 0 across the middle of its footprint.
std::shared_ptr<const Scene> edgeScene(double near) {
  const std::string text =
      "material wall reflectivity 0.8\n"
      "box centre 3.1 0 0 size 0.2 20 20 material wall name back\n"
      "box centre " +
      std::to_string(near + 0.2) + " -2 0 size 0.4 4 4 material wall name front\n";
  return std::make_shared<const Scene>(Scene::parse(text, "edge"));
}

struct Expected {
  double range_m = 0, intensity = 0, energy = 0;
  int sub_rays = 0;
};

// The closed form of one surface's echo: the sub-rays of beam i whose ray meets the front face
// (d.y < 0 at x = near) or the back wall, per `front`.
Expected closedForm(const SimulatedLaser& laser, int i, bool front, double near, double rho) {
  const LaserModel& m = laser.model();
  const double w = 1.0 / laser.subRayCount();
  double e = 0, er = 0, ei = 0;
  Expected out;
  for (int k = 0; k < laser.subRayCount(); ++k) {
    const Vector3d d = laser.subRayDirection(i, k);
    const double X = d.y() < 0 ? near : 3.0;
    if ((X == near) != front) continue;
    const double r = X / d.x(), ek = w * rho * d.x() / (r * r);
    e += ek;
    er += ek * r;
    ei += w * rho * d.x() * std::min(1.0, m.intensity_ref_range_m * m.intensity_ref_range_m / (r * r));
    ++out.sub_rays;
  }
  out.energy = e;
  out.range_m = e > 0 ? er / e : 0;
  out.intensity = m.intensity_scale * ei;
  return out;
}

LaserModel noiseless() {
  LaserModel m;
  m.range_noise_sigma_m = 0;
  return m;
}

TEST(SimulatedLaserEchoes, EdgeFartherApartThanTheGapGivesTwoEchoes) {
  const double near = 1.0;  // 2 m in front of the wall: more than mixing_max_gap_m (1 m)
  const SimulatedLaser laser(edgeScene(near), noiseless());
  const Expected f = closedForm(laser, 540, true, near, 0.8), b = closedForm(laser, 540, false, near, 0.8);
  // The footprint straddles the edge: sub-rays on both sides (the default 7-ray spot).
  ASSERT_GT(f.sub_rays, 0);
  ASSERT_GT(b.sub_rays, 0);
  ASSERT_EQ(f.sub_rays + b.sub_rays, laser.subRayCount());
  const auto beam = laser.beam(Isometry3d::Identity(), 540, 0);
  ASSERT_EQ(beam.echoes, 2);
  // Nearest first; ranges to double rounding (the sums differ only in order), intensities to
  // float rounding.
  EXPECT_NEAR(beam.echo_noiseless_range_m[0], f.range_m, 1e-12);
  EXPECT_NEAR(beam.echo_noiseless_range_m[1], b.range_m, 1e-12);
  EXPECT_NEAR(beam.echo_intensity[0], f.intensity, 1e-6 * f.intensity);
  EXPECT_NEAR(beam.echo_intensity[1], b.intensity, 1e-6 * b.intensity);
  EXPECT_EQ(beam.echo_range_m[2], 0.0f);
  // Within the footprint's spread of the two faces (half the 0.3 deg cone off axis at most).
  const double spread = 1.0 / std::cos(0.5 * laser.model().divergence_rad);
  EXPECT_GE(f.range_m, near);
  EXPECT_LE(f.range_m, near * spread);
  EXPECT_GE(b.range_m, 3.0);
  EXPECT_LE(b.range_m, 3.0 * spread);
  // The primary return is the stronger echo, as without multi-echo: the near face, 9 times the
  // energy per sub-ray.
  ASSERT_GT(f.energy, b.energy);
  EXPECT_EQ(beam.range_m, beam.echo_range_m[0]);
  EXPECT_NEAR(beam.noiseless_range_m, f.range_m, 1e-12);

  // Clear of the edge (10 deg to the left: the back wall only) there is one echo, the primary.
  const auto clear = laser.beam(Isometry3d::Identity(), 580, 0);
  EXPECT_EQ(clear.echoes, 1);
  EXPECT_EQ(clear.echo_range_m[0], clear.range_m);
  EXPECT_NEAR(clear.range_m, 3.0 / std::cos(laser.model().beamAngle(580)), 2e-3);
}

TEST(SimulatedLaserEchoes, EdgeCloserThanTheGapGivesOneBlendedEcho) {
  const double near = 2.5;  // 0.5 m: one echo, the mixed pixel between the two faces
  const SimulatedLaser laser(edgeScene(near), noiseless());
  const Expected f = closedForm(laser, 540, true, near, 0.8), b = closedForm(laser, 540, false, near, 0.8);
  const auto beam = laser.beam(Isometry3d::Identity(), 540, 0);
  ASSERT_EQ(beam.echoes, 1);
  const double blended = (f.energy * f.range_m + b.energy * b.range_m) / (f.energy + b.energy);
  EXPECT_NEAR(beam.echo_noiseless_range_m[0], blended, 1e-12);
  EXPECT_GT(blended, near + 0.05);
  EXPECT_LT(blended, 3.0 - 0.05);
  EXPECT_TRUE(beam.mixed);
}

TEST(SimulatedLaserEchoes, ScanBuffersMatchTheBeamsAndLeaveThePrimaryUnchanged) {
  LaserModel m;  // with noise: the primary keeps its own noise, other echoes get their own
  const SimulatedLaser laser(edgeScene(1.0), m);
  const int n = m.beams, E = LaserModel::kMaxEchoes;
  std::vector<float> r0(n), i0(n), r1(n), i1(n), er(size_t(n) * E), ei(size_t(n) * E);
  std::vector<uint8_t> ec(n);
  const auto pose = [](int64_t) { return Isometry3d::Identity(); };
  laser.scan(5000, pose, r0.data(), i0.data());
  laser.scan(5000, pose, r1.data(), i1.data(), {ec.data(), er.data(), ei.data()});
  EXPECT_EQ(r0, r1);
  EXPECT_EQ(i0, i1);
  int two = 0;
  for (int i = 0; i < n; ++i) {
    const auto b = laser.beam(Isometry3d::Identity(), i, 5000);
    ASSERT_EQ(ec[i], b.echoes) << i;
    for (int e = 0; e < E; ++e) ASSERT_EQ(er[size_t(i) * E + e], b.echo_range_m[e]) << i;
    if (b.echoes >= 2) {
      two += std::abs(m.beamAngle(i)) < 0.5;  // not the front box's far corner (-76 deg)
      // The echo that is the primary return carries its value exactly.
      EXPECT_TRUE(b.echo_range_m[0] == b.range_m || b.echo_range_m[1] == b.range_m) << i;
      EXPECT_LT(b.echo_range_m[0], b.echo_range_m[1]);
    }
  }
  // Beam 540 straddles the edge; its neighbours' footprints (0.3 deg cone, 0.25 deg steps) may too.
  EXPECT_GE(two, 1);
  EXPECT_LE(two, 3);
}

}  // namespace
