// The mapper component's Slice <-> library conversions: round trips and refused sequences.
#include "conversions.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::mapping;

TEST(MapperConversions, PoseRoundTrip) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() << 1.5, -2.5, 0.25;
  const rc::Pose p = rc::mapper::toSlice(T);
  EXPECT_DOUBLE_EQ(p.tx, 1.5);
  EXPECT_DOUBLE_EQ(p.m01, T.linear()(0, 1));
  EXPECT_LT((rc::mapper::fromSlice(p).matrix() - T.matrix()).norm(), 1e-12);
}

TEST(MapperConversions, FusedSweepToLibraryAndBack) {
  rc::FusedSweep s;
  s.sweepId = 7;
  s.startUs = 100;
  s.endUs = 200;
  s.worldFromRobotStart = rc::mapper::toSlice(Eigen::Isometry3d::Identity());
  s.worldFromRobotEnd = s.worldFromRobotStart;
  s.points = 2;
  s.xyzWorld = {1, 2, 3, 4, 5, 6};
  s.rgb = {10, 20, 30, 40, 50, 60};
  s.temperatureC = {21.5f, NAN};
  s.flags = {3, 1};
  s.stampsUs = {100, 200};
  s.hotThresholdC = 30.0f;
  const Sweep w = rc::mapper::fromSlice(s);
  EXPECT_EQ(w.sweep_id, 7);
  EXPECT_EQ(w.start_us, 100);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w.xyz_world[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(w.rgb[5], 60);
  EXPECT_FLOAT_EQ(w.temperature_c[0], 21.5f);
  EXPECT_TRUE(std::isnan(w.temperature_c[1]));
  EXPECT_EQ(w.flags[0], 3);
  EXPECT_EQ(w.stamps_us, (std::vector<int64_t>{100, 200}));  // the mapper's deskew needs them
  s.stampsUs = {100};
  EXPECT_THROW(rc::mapper::fromSlice(s), MappingError);
  s.stampsUs.clear();
  EXPECT_EQ(rc::mapper::fromSlice(s).stamps_us.size(), 0u);  // absent: the sweep keeps its shape
  s.xyzWorld.pop_back();
  EXPECT_THROW(rc::mapper::fromSlice(s), MappingError);
  s.xyzWorld.push_back(6);
  s.flags = {1};
  EXPECT_THROW(rc::mapper::fromSlice(s), MappingError);
  s.flags.clear();
  s.points = -1;
  EXPECT_THROW(rc::mapper::fromSlice(s), MappingError);
}

TEST(MapperConversions, MapPosesAndReport) {
  MapPoints m;
  m.voxel_m = 0.03f;
  m.xyz = {{1, 2, 3}};
  m.rgb = {7, 8, 9};
  m.temperature_c = {36.0f};
  m.count = {2};
  const rc::MapCloud c = rc::mapper::toSlice(m, 5);
  EXPECT_EQ(c.points, 1);
  EXPECT_EQ(c.revision, 5);
  EXPECT_FLOAT_EQ(c.xyz[2], 3.0f);
  EXPECT_EQ(c.rgb[1], 8);
  EXPECT_FLOAT_EQ(c.temperatureC[0], 36.0f);
  SweepPose p;
  p.sweep_id = 3;
  p.stamp_us = 42;
  p.T_world_robot.translation() << 1, 0, 0;
  const rc::KeyframePose k = rc::mapper::toSlice(p);
  EXPECT_EQ(k.sweepId, 3);
  EXPECT_EQ(k.stampUs, 42);
  EXPECT_DOUBLE_EQ(k.worldFromRobot.tx, 1.0);
  RegistrationReport r;
  r.source_sweep_id = 4;
  r.target_sweep_id = 2;
  r.outcome.method = "p2plane";
  r.outcome.hessian(1, 2) = 5;
  Vector6d d = Vector6d::Zero();
  d(3) = 1;
  r.outcome.degenerate = true;
  r.outcome.degenerate_directions = {d};
  const rc::RegistrationReport o = rc::mapper::toSlice(r);
  EXPECT_EQ(o.sourceSweepId, 4);
  ASSERT_EQ(o.hessian.size(), 36u);
  EXPECT_DOUBLE_EQ(o.hessian[1 * 6 + 2], 5.0);
  ASSERT_EQ(o.degenerateDirections.size(), 6u);
  EXPECT_DOUBLE_EQ(o.degenerateDirections[3], 1.0);
}
