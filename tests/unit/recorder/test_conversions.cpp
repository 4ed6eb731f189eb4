// components/recorder: Slice messages -> the recording's messages -> Slice is the identity, field
// for field (the recorder writes what it receives, the replay publishes it back unchanged).
#include "conversions.hpp"

#include <gtest/gtest.h>

namespace rr = rc::recorder;

namespace {

rc::CameraIntrinsics intrinsics() {
  rc::CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = 525.5, k.fy = 524.25, k.cx = 319.75, k.cy = 241.125;
  k.k1 = -0.25, k.k2 = 0.0625, k.p1 = 1e-3, k.p2 = -2e-4, k.k3 = 0.015625;
  return k;
}

rc::Pose pose(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3 + t, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  T.translation() << t, 2 * t, -t;
  return rc::runtime::toSlice(T);
}

}  // namespace

TEST(RecorderConversions, LaserLineRoundTrip) {
  rc::LaserLine m;
  m.stampUs = 1'234'567;
  m.seq = 42;
  m.sweepId = 7;
  m.beamTimeS = 1.0 / 43200;
  m.angleMinRad = -2.356194490192345;
  m.angleStepRad = 0.004363323129985824;
  m.rangesM = {0.5f, 1.25f, 30.0f};
  m.intensities = {100, 2000, 7};
  m.jointRad = {0.1, 0.2};
  m.echoCounts = {1, 2, 0};
  m.echoRangesM = {0.5f, 1.25f, 1.5f};
  m.echoIntensities = {100, 2000, 50};
  const rc::recording::LaserLineMsg r = rr::toRecord(m);
  EXPECT_EQ(r.stamp_us, m.stampUs);
  EXPECT_EQ(r.ranges_m, m.rangesM);
  EXPECT_TRUE(rr::toSlice(r) == m);
}

TEST(RecorderConversions, FramesRoundTrip) {
  rc::RgbFrame rgb;
  rgb.stampUs = 10;
  rgb.frameId = 3;
  rgb.intrinsics = intrinsics();
  rgb.bgr = {0, 128, 255, 1, 2, 3};
  EXPECT_TRUE(rr::toSlice(rr::toRecord(rgb)) == rgb);
  EXPECT_EQ(rr::toRecord(rgb).intrinsics.k3, 0.015625);

  rc::ThermalFrame th;
  th.stampUs = 20;
  th.frameId = 4;
  th.intrinsics = intrinsics();
  th.panRad = -0.75;
  th.temperatureC = {21.5f, 36.75f, -5.0f};
  EXPECT_TRUE(rr::toSlice(rr::toRecord(th)) == th);
}

TEST(RecorderConversions, OdometryRoundTrip) {
  rc::Odometry o;
  o.stampUs = 99;
  o.seq = 5;
  o.source = "wheels+gyro";
  o.x = 1.5, o.y = -2.25, o.z = 0.125;
  o.qw = 0.5, o.qx = 0.5, o.qy = -0.5, o.qz = 0.5;
  o.vx = 0.25, o.vy = 0, o.vz = 0;
  o.wx = 0, o.wy = 0, o.wz = 0.1;
  o.covariance = std::vector<double>(36, 0.0);
  o.covariance[0] = 1e-4;
  EXPECT_TRUE(rr::toSlice(rr::toRecord(o)) == o);
}

TEST(RecorderConversions, LaserInfoRoundTripTakesTheStamp) {
  rc::LaserInfo m;
  m.model = "UTM-30LX";
  m.driver = "sim";
  m.beams = 1081;
  m.angleMinRad = -2.356194490192345;
  m.angleStepRad = 0.004363323129985824;
  m.beamTimeS = 1.0 / 43200;
  m.linePeriodS = 0.025;
  m.rangeMinM = 0.023;
  m.rangeMaxM = 30;
  m.kinematics.kind = "rotating";
  m.kinematics.headFromJoint = pose(0.25);
  m.kinematics.axisX = 0, m.kinematics.axisY = 0, m.kinematics.axisZ = 1;
  m.kinematics.jointFromLaser = pose(-0.5);
  const rc::recording::LaserInfoMsg r = rr::toRecord(m, 777);
  EXPECT_EQ(r.stamp_us, 777);
  // The poses go through RowMajor34 both ways: the 12 numbers are copied, not recomputed.
  EXPECT_TRUE(rr::toSlice(r) == m);
}
