// RoboComp's DifferentialRobot/GenericBase conventions: units and frame mapping with round trips,
// RoboComp's own motion formula, and the odometer semantics (reset, set, set pose, correct).
#include <gtest/gtest.h>

#include <cmath>
#include <rc/simulation/odometry_robocomp.hpp>

namespace {

using namespace rc::sim::robocomp;

constexpr double kPi = 3.14159265358979323846;

TEST(RoboComp, FrameMappingExamples) {
  // Forward along our x is RoboComp's z; our left (+y) is RoboComp's -x; turning left is -alpha.
  RcPose2 p = toRoboComp({1.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(p.x_mm, 0.0);
  EXPECT_DOUBLE_EQ(p.z_mm, 1000.0);
  EXPECT_DOUBLE_EQ(p.alpha_rad, 0.0);
  p = toRoboComp({0.0, 0.25, kPi / 2});
  EXPECT_DOUBLE_EQ(p.x_mm, -250.0);
  EXPECT_DOUBLE_EQ(p.z_mm, 0.0);
  EXPECT_DOUBLE_EQ(p.alpha_rad, -kPi / 2);
}

TEST(RoboComp, PoseAndSpeedRoundTrips) {
  for (double x : {-3.2, 0.0, 1.7})
    for (double y : {-0.4, 0.0, 2.5})
      for (double yaw : {-2.0, 0.0, 0.3, 3.1}) {
        const Pose2 back = fromRoboComp(toRoboComp({x, y, yaw}));
        EXPECT_DOUBLE_EQ(back.x_m, x);
        EXPECT_DOUBLE_EQ(back.y_m, y);
        EXPECT_DOUBLE_EQ(back.yaw_rad, yaw);
      }
  const BaseSpeed s = fromSetSpeedBase(250.0f, 0.5f);  // 250 mm/s, turning right at 0.5 rad/s
  EXPECT_DOUBLE_EQ(s.advance_m_s, 0.25);
  EXPECT_DOUBLE_EQ(s.rotation_rad_s, -0.5);
  float adv, rot;
  toSetSpeedBase(s, adv, rot);
  EXPECT_FLOAT_EQ(adv, 250.0f);
  EXPECT_FLOAT_EQ(rot, 0.5f);
}

TEST(RoboComp, ForwardMotionFollowsRoboCompsFormula) {
  // RoboComp advances a base with heading alpha by d as x += d sin(alpha), z += d cos(alpha).
  for (double yaw : {-1.2, 0.0, 0.4, 2.9}) {
    const Pose2 a{0.3, -0.2, yaw};
    const Pose2 b = compose(a, {0.5, 0.0, 0.0});  // 0.5 m forward in our frame
    const RcPose2 ra = toRoboComp(a), rb = toRoboComp(b);
    EXPECT_NEAR(rb.x_mm - ra.x_mm, 500.0 * std::sin(ra.alpha_rad), 1e-9);
    EXPECT_NEAR(rb.z_mm - ra.z_mm, 500.0 * std::cos(ra.alpha_rad), 1e-9);
  }
}

TEST(RoboComp, ComposeAndBetweenAreInverse) {
  const Pose2 a{1.0, 2.0, 0.7}, d{0.3, -0.1, -0.4};
  const Pose2 b = compose(a, d);
  const Pose2 e = between(a, b);
  EXPECT_NEAR(e.x_m, d.x_m, 1e-12);
  EXPECT_NEAR(e.y_m, d.y_m, 1e-12);
  EXPECT_NEAR(e.yaw_rad, d.yaw_rad, 1e-12);
}

// Feeds the odometer an odometry that drives forward by `metres` along its heading.
void drive(Odometer& o, Pose2& odom, double metres, double turn = 0.0) {
  odom = compose(odom, {metres, 0.0, turn});
  o.update(odom, 0.2, 0.0, 0.0);
}

TEST(Odometer, IntegratesIncrementsIntoRawAndCorrected) {
  Odometer o;
  Pose2 odom{5.0, 5.0, 1.0};  // the source's own frame does not matter, only its increments
  o.update(odom, 0, 0, 0);
  drive(o, odom, 1.0);
  TBaseState s = o.state();
  EXPECT_NEAR(s.z, 1000.0f, 1e-3);
  EXPECT_NEAR(s.x, 0.0f, 1e-3);
  EXPECT_NEAR(s.correctedZ, 1000.0f, 1e-3);
  const BasePose bp = o.basePose();
  EXPECT_EQ(bp.x, 0);
  EXPECT_EQ(bp.z, 1000);
  EXPECT_FLOAT_EQ(bp.alpha, 0.0f);
}

TEST(Odometer, CorrectOdometerMovesOnlyTheCorrectedPose) {
  Odometer o;
  Pose2 odom{};
  o.update(odom, 0, 0, 0);
  drive(o, odom, 1.0);
  // A localiser says: you are at x = 500 mm, z = 0, facing right (alpha = pi/2, toward +x_rc).
  o.correctOdometer(500, 0, static_cast<float>(kPi / 2));
  TBaseState s = o.state();
  EXPECT_NEAR(s.x, 0.0f, 1e-3);  // raw odometry unchanged
  EXPECT_NEAR(s.z, 1000.0f, 1e-3);
  EXPECT_NEAR(s.alpha, 0.0f, 1e-6);
  EXPECT_NEAR(s.correctedX, 500.0f, 1e-3);
  EXPECT_NEAR(s.correctedZ, 0.0f, 1e-3);
  EXPECT_NEAR(s.correctedAlpha, kPi / 2, 1e-6);
  // One more metre forward: raw along z, corrected along its own heading (+x_rc).
  drive(o, odom, 1.0);
  s = o.state();
  EXPECT_NEAR(s.z, 2000.0f, 1e-3);
  EXPECT_NEAR(s.correctedX, 1500.0f, 1e-3);
  EXPECT_NEAR(s.correctedZ, 0.0f, 1e-3);
  // Turning left by 0.3 rad: both alphas decrease by 0.3.
  drive(o, odom, 0.0, 0.3);
  s = o.state();
  EXPECT_NEAR(s.alpha, -0.3f, 1e-6);
  EXPECT_NEAR(s.correctedAlpha, kPi / 2 - 0.3, 1e-6);
  EXPECT_EQ(o.basePose().z, 2000);  // getBasePose reports the raw pose
}

TEST(Odometer, SetOdometerPoseMovesOnlyTheRawPose) {
  Odometer o;
  Pose2 odom{};
  o.update(odom, 0, 0, 0);
  o.correctOdometer(100, 200, 0.5f);
  o.setOdometerPose(-300, 400, -1.0f);
  const TBaseState s = o.state();
  EXPECT_FLOAT_EQ(s.x, -300.0f);
  EXPECT_FLOAT_EQ(s.z, 400.0f);
  EXPECT_FLOAT_EQ(s.alpha, -1.0f);
  EXPECT_FLOAT_EQ(s.correctedX, 100.0f);
  EXPECT_FLOAT_EQ(s.correctedZ, 200.0f);
  EXPECT_FLOAT_EQ(s.correctedAlpha, 0.5f);
}

TEST(Odometer, SetOdometerSetsBothAndResetZeroesBoth) {
  Odometer o;
  Pose2 odom{};
  o.update(odom, 0, 0, 0);
  TBaseState in;
  in.x = 10;
  in.z = 20;
  in.alpha = 0.1f;
  in.correctedX = 30;
  in.correctedZ = 40;
  in.correctedAlpha = 0.2f;
  in.advVz = 999;  // velocities are the base's, not settable
  o.setOdometer(in);
  TBaseState s = o.state();
  EXPECT_FLOAT_EQ(s.x, 10.0f);
  EXPECT_FLOAT_EQ(s.z, 20.0f);
  EXPECT_FLOAT_EQ(s.alpha, 0.1f);
  EXPECT_FLOAT_EQ(s.correctedX, 30.0f);
  EXPECT_FLOAT_EQ(s.correctedZ, 40.0f);
  EXPECT_FLOAT_EQ(s.correctedAlpha, 0.2f);
  EXPECT_FLOAT_EQ(s.advVz, 0.0f);
  o.resetOdometer();
  s = o.state();
  for (float v : {s.x, s.z, s.alpha, s.correctedX, s.correctedZ, s.correctedAlpha})
    EXPECT_FLOAT_EQ(v, 0.0f);
  // After a reset, motion starts from zero again.
  drive(o, odom, 0.5);
  EXPECT_EQ(o.basePose().z, 500);
}

TEST(Odometer, VelocitiesInRoboCompUnitsAndSigns) {
  Odometer o;
  o.update({}, 0.3, 0.05, 0.4);  // forward 0.3 m/s, left 0.05 m/s, turning left 0.4 rad/s
  const TBaseState s = o.state();
  EXPECT_FLOAT_EQ(s.advVz, 300.0f);
  EXPECT_FLOAT_EQ(s.advVx, -50.0f);
  EXPECT_FLOAT_EQ(s.rotV, -0.4f);
  EXPECT_TRUE(s.isMoving);
  o.update({}, 0.0, 0.0, 0.0);
  EXPECT_FALSE(o.state().isMoving);
}

}  // namespace
