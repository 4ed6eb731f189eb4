// The base on terrain: the contact outline, resting poses against closed forms (flat, slope,
// block edge under the front contact, corner under the contact base, on top, roll), and a
// tracked base climbing a concrete block.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <rc/simulation/terrain.hpp>
#include <string>

namespace {

using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::Scene;
using rc::sim::Terrain;
using rc::sim::TrackOutline;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// A floor with its top at z = 0 and a block of height h from x = edge on, across both tracks.
constexpr double kEdge = 1.0, kH = 0.15;

std::shared_ptr<const Scene> blockScene(double h = kH, double length = 1.0) {
  const std::string text =
      "material concrete\n"
      "box name floor centre 0 0 -0.1 size 20 20 0.2 material concrete\n"
      "box name block centre " +
      std::to_string(kEdge + 0.5 * length) + " 0 " + std::to_string(0.5 * h) + " size " +
      std::to_string(length) + " 2 " + std::to_string(h) + " material concrete\n";
  return std::make_shared<const Scene>(Scene::parse(text, "block"));
}

struct Rpy {
  double x, y, z, roll, pitch, yaw;
};
Rpy rpyOf(const Eigen::Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

// Nose-up pitch of a base resting on the floor behind a corner at horizontal distance u_c ahead
// of its origin, pivoting on its rear contact: tan(p) (u_c - rear cos p) = h, by bisection.
double pitchOverCorner(double u_c, double rear, double h) {
  auto g = [&](double p) { return std::tan(p) * (u_c - rear * std::cos(p)) - h; };
  double lo = 0.0, hi = 1.2;
  for (int i = 0; i < 100; ++i) (g(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
  return 0.5 * (lo + hi);
}

TEST(Outline, HeightOfEachPart) {
  const TrackOutline o = RobotConfig::kenaf().outline;  // 0.52 m base, 45 deg ramps 0.30 m long
  EXPECT_DOUBLE_EQ(*rc::sim::outlineHeight(o, 0.2, 0.0), 0.0);
  EXPECT_NEAR(*rc::sim::outlineHeight(o, 0.36, 0.0), 0.10, 1e-12);   // front ramp at 45 deg
  EXPECT_NEAR(*rc::sim::outlineHeight(o, -0.30, 0.0), 0.04, 1e-12);  // rear ramp
  EXPECT_FALSE(rc::sim::outlineHeight(o, 0.26 + 0.30 * std::cos(kPi / 4) + 1e-6, 0.0));
  // Pitched up by p: the bottom run is the line z = u tan(p) up to front cos(p).
  const double p = 0.2;
  EXPECT_NEAR(*rc::sim::outlineHeight(o, 0.1, p), 0.1 * std::tan(p), 1e-12);
  EXPECT_NEAR(*rc::sim::outlineHeight(o, 0.26 * std::cos(p) + 0.05, p),
              0.26 * std::sin(p) + 0.05 * std::tan(p + kPi / 4), 1e-12);
}

TEST(Outline, NoGroundNoSupport) {
  EXPECT_FALSE(rc::sim::settleSide(RobotConfig::kenaf().outline, {}).valid);
  const Terrain none =
      Terrain::fromFunction([](double, double) { return std::optional<double>(); });
  EXPECT_THROW(RobotSim(RobotConfig::kenaf(), none, 0, 0, 0, 0), std::runtime_error);
}

TEST(Rest, FlatFloorIsLevelAtFloorHeight) {
  const Terrain t = Terrain::fromScene(blockScene());
  const auto rest = RobotSim::restingPose(RobotConfig::kenaf(), t, -2.0, 0.3, 0.7);
  const Rpy r = rpyOf(rest.T_world_robot);
  EXPECT_NEAR(r.z, 0.0, 1e-12);
  EXPECT_NEAR(r.pitch, 0.0, 1e-9);
  EXPECT_NEAR(r.roll, 0.0, 1e-12);
  EXPECT_NEAR(r.yaw, 0.7, 1e-12);
  EXPECT_TRUE(rest.left.bottom_contact);
  EXPECT_FALSE(rest.left.front_ramp_contact);
}

TEST(Rest, OnASlopeThePitchIsTheSlope) {
  const double phi = 10.0 * kDeg;
  const Scene s = Scene::parse("material m\nbox centre 0 0 0 size 10 4 0.2 rpy 0 " +
                                   std::to_string(-phi) + " 0 material m\n",
                               "slope");
  const Terrain t = Terrain::fromScene(std::make_shared<const Scene>(s));
  const auto rest = RobotSim::restingPose(RobotConfig::kenaf(), t, 0.0, 0.0, 0.0, 0.1);
  const Rpy r = rpyOf(rest.T_world_robot);
  EXPECT_NEAR(r.pitch, -phi, 1e-7);  // nose up is a negative pitch about y
  EXPECT_NEAR(r.z, 0.1 / std::cos(phi), 1e-7);
  // Facing down the slope: nose down.
  const Rpy d =
      rpyOf(RobotSim::restingPose(RobotConfig::kenaf(), t, 0.0, 0.0, kPi, 0.1).T_world_robot);
  EXPECT_NEAR(d.pitch, phi, 1e-7);
  // Across the slope: the left track is downhill (y left, slope rising along +x, yaw 90 deg).
  const Rpy a =
      rpyOf(RobotSim::restingPose(RobotConfig::kenaf(), t, 0.0, 0.0, kPi / 2, 0.1).T_world_robot);
  EXPECT_NEAR(a.pitch, 0.0, 1e-7);
  EXPECT_NEAR(a.roll, -phi, 1e-7);  // atan(-B tan(phi) / B)
}

TEST(Rest, FrontContactOnTheBlockEdgeTiltsByAsinHeightOverBase) {
  // The classic figure: rear on the floor, the front end of the contact base on the block's edge.
  // sin(p) = h / L along the body, i.e. tan(p) = h / (L cos p) over the horizontal base.
  const RobotConfig c = RobotConfig::kenaf();
  const double L = c.outline.contactBase();
  const double expect = std::asin(kH / L);
  ASSERT_NEAR(expect, 16.77 * kDeg, 0.01 * kDeg);
  const Terrain t = Terrain::fromScene(blockScene());
  const double x = kEdge - c.outline.front_m * std::cos(expect);
  const auto rest = RobotSim::restingPose(c, t, x, 0.0, 0.0);
  const Rpy r = rpyOf(rest.T_world_robot);
  // The edge is located to 0.2 mm; dp/du = h / (du^2 + h^2) ~ 0.55 rad/m: 1.1e-4 rad.
  EXPECT_NEAR(-r.pitch, expect, 2e-4);
  EXPECT_NEAR(-r.pitch, std::atan(kH / (L * std::cos(expect))), 2e-4);
  EXPECT_NEAR(r.z, -c.outline.rear_m * std::sin(expect), 1e-4);  // pivoting on the rear contact
  EXPECT_NEAR(r.roll, 0.0, 1e-9);
}

TEST(Rest, CornerUnderTheContactBasePivotsOnTheRearContact) {
  const RobotConfig c = RobotConfig::kenaf();
  const Terrain t = Terrain::fromScene(blockScene());
  for (double u_c : {0.05, 0.1, 0.2}) {
    const auto rest = RobotSim::restingPose(c, t, kEdge - u_c, 0.0, 0.0);
    EXPECT_NEAR(-rpyOf(rest.T_world_robot).pitch, pitchOverCorner(u_c, c.outline.rear_m, kH), 2e-4)
        << "corner " << u_c << " m ahead";
    EXPECT_TRUE(rest.left.bottom_contact);
  }
}

TEST(Rest, OnTopOfTheBlockItIsLevelAtBlockHeight) {
  const Terrain t = Terrain::fromScene(blockScene());
  const auto rest = RobotSim::restingPose(RobotConfig::kenaf(), t, kEdge + 0.6, 0.0, 0.0, kH);
  const Rpy r = rpyOf(rest.T_world_robot);
  EXPECT_NEAR(r.z, kH, 1e-9);
  EXPECT_NEAR(r.pitch, 0.0, 1e-9);
}

TEST(Rest, OneTrackOnAPlateRollsTheBase) {
  const Scene s = Scene::parse(
      "material m\n"
      "box centre 0 0 -0.1 size 20 20 0.2 material m\n"
      "box centre 0 0.6 0.025 size 4 1 0.05 material m\n",  // y 0.1 .. 1.1: under the left track
      "plate");
  const Terrain t = Terrain::fromScene(std::make_shared<const Scene>(s));
  const RobotConfig c = RobotConfig::kenaf();
  const Rpy r = rpyOf(RobotSim::restingPose(c, t, 0.0, 0.0, 0.0).T_world_robot);
  EXPECT_NEAR(r.roll, std::atan2(0.05, c.axis_length_m), 1e-9);  // left side up: positive roll
  EXPECT_NEAR(r.z, 0.025, 1e-9);
  EXPECT_NEAR(r.pitch, 0.0, 1e-9);
}

TEST(Profile, EdgesAreLocatedByBisection) {
  const TrackOutline o = RobotConfig::kenaf().outline;
  const Terrain t = Terrain::fromScene(blockScene());
  const auto prof = rc::sim::sampleProfile(t, o, kEdge - 0.1, 0.0, 0.0, 0.0, 0.2, 1.0);
  bool found = false;
  for (std::size_t i = 1; i < prof.size(); ++i) {
    if (prof[i].z_m - prof[i - 1].z_m > 0.1) {
      EXPECT_LE(prof[i].u_m - prof[i - 1].u_m, o.edge_tolerance_m);
      EXPECT_NEAR(prof[i].u_m, 0.1, o.edge_tolerance_m);
      found = true;
    }
    EXPECT_GT(prof[i].u_m, prof[i - 1].u_m);
  }
  EXPECT_TRUE(found);
}

// Drives the Kenaf across the block at 4.3 cm/s (the thermography paper's speed).
struct Climb {
  std::unique_ptr<RobotSim> r;
  std::int64_t end_us;
};
Climb climb(int support_every) {
  RobotConfig c = RobotConfig::kenaf();
  c.support_every = support_every;
  c.history_s = 120.0;
  // A 3 m block: the base ends level on top of it, well before its far end.
  Climb out{std::make_unique<RobotSim>(c, Terrain::fromScene(blockScene(kH, 3.0)), kEdge - 0.8, 0.0,
                                       0.0, 0),
            0};
  out.r->setSpeed(0, 0.043, 0.0);
  out.end_us = 40'000'000;
  out.r->advanceTo(out.end_us);
  return out;
}

TEST(Climb, TrackedBasePitchesOverTheBlockAsTheOutlineSays) {
  const Climb cl = climb(5);
  const RobotSim& r = *cl.r;
  const RobotConfig& c = r.config();
  const double L = c.outline.contactBase();
  const double at_edge = std::asin(kH / L);
  // Tipping: the centre of mass comes over the corner while the base pivots on the rear contact,
  // i.e. the corner is at u_com(p) = com_x cos p - com_h sin p: tan(p) (u_com(p) - rear cos p) = h.
  auto G = [&](double p) {
    const double u_com = c.outline.com_x_m * std::cos(p) - c.outline.com_height_m * std::sin(p);
    return std::tan(p) * (u_com - c.outline.rear_m * std::cos(p)) - kH;
  };
  double lo = 0.0, hi = c.outline.max_pitch_rad;
  ASSERT_LT(G(lo), 0.0);
  ASSERT_GT(G(hi), 0.0);
  for (int i = 0; i < 60; ++i) (G(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
  const double tip = 0.5 * (lo + hi);
  double max_pitch = 0.0, pitch_at_front_edge = -1.0, max_rate = 0.0, prev = 0.0;
  bool climbed = false;
  for (std::int64_t t = 0; t <= cl.end_us; t += 1000) {
    const auto s = r.stateAt(t);
    const Rpy p = rpyOf(s.T_world_robot);
    const double up = -p.pitch;
    if (t > 0) max_rate = std::max(max_rate, std::abs(up - prev) / 1e-3);
    prev = up;
    max_pitch = std::max(max_pitch, up);
    const double front_x = p.x + c.outline.front_m * std::cos(up);
    if (pitch_at_front_edge < 0 && front_x >= kEdge) pitch_at_front_edge = up;
    const bool steady = t >= 10'000 && t + 10'000 <= cl.end_us && r.stateAt(t - 10'000).climbing &&
                        r.stateAt(t + 10'000).climbing;
    if (s.climbing && steady) {
      // Tracks slip on the edge: the base advances edge_traction of the track speed.
      EXPECT_NEAR(s.v_world_m_s.head<2>().norm(), c.edge_traction * 0.043 * std::cos(up),
                  2e-3 * 0.043)
          << t;
      climbed = true;
    }
  }
  EXPECT_TRUE(climbed);
  EXPECT_NEAR(pitch_at_front_edge, at_edge, 1e-3) << "expected " << at_edge / kDeg << " deg";
  EXPECT_NEAR(max_pitch, tip, 2e-3) << "expected tip at " << tip / kDeg << " deg";
  EXPECT_LE(max_rate, c.tip_rate_rad_s * 1.001);  // tipping over is rate-limited, never a jump
  const Rpy end = rpyOf(r.T_world_robot(cl.end_us));
  EXPECT_NEAR(end.z, kH, 1e-6);  // level on top
  EXPECT_NEAR(end.pitch, 0.0, 1e-6);
  EXPECT_NEAR(end.y, 0.0, 1e-12);
  EXPECT_NEAR(end.roll, 0.0, 1e-12);
}

TEST(Climb, InterpolatingBetweenSupportUpdatesStaysCloseToSettlingEveryStep) {
  const Climb every = climb(1), fifth = climb(5);
  double worst_pitch = 0.0, worst_z = 0.0;
  for (std::int64_t t = 0; t <= 40'000'000; t += 10'000) {
    const Rpy a = rpyOf(every.r->T_world_robot(t)), b = rpyOf(fifth.r->T_world_robot(t));
    worst_pitch = std::max(worst_pitch, std::abs(a.pitch - b.pitch));
    worst_z = std::max(worst_z, std::abs(a.z - b.z));
  }
  // They differ most while tipping over, which starts up to one block (5 ms) apart at 2 rad/s:
  // 0.01 rad; elsewhere by < 1e-3 rad (the traction switching a block late at the edge).
  EXPECT_LT(worst_pitch, 0.015);
  EXPECT_LT(worst_z, 5e-4);
}

}  // namespace
