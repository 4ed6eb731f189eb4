#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>

using namespace rc::fusion;
using rc::geometry::fromXyzRpy;

TEST(PoseBuffer, InterpolatesTranslationLinearlyAndRotationBySlerp) {
  PoseBuffer pb;
  // Yaw 0 -> 0.8 rad about a tilted axis would not be closed form; use z then check against
  // the axis-angle closed form: rotation at s is the axis-angle (axis, s * angle).
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
  Isometry3d A = Isometry3d::Identity(), B = Isometry3d::Identity();
  A.translation() << 1, 2, 3;
  B.linear() = Eigen::AngleAxisd(0.8, axis).toRotationMatrix();
  B.translation() << 2, 0, 3.5;
  ASSERT_TRUE(pb.add(1'000'000, A));
  ASSERT_TRUE(pb.add(1'100'000, B));
  for (double s : {0.0, 0.25, 0.5, 0.9, 1.0}) {
    const int64_t t = 1'000'000 + int64_t(s * 100'000);
    const auto T = pb.at(t);
    ASSERT_TRUE(T);
    const Eigen::Vector3d want_t = (1 - s) * A.translation() + s * B.translation();
    EXPECT_LT((T->translation() - want_t).norm(), 1e-12) << s;
    const Eigen::Matrix3d want_R = Eigen::AngleAxisd(0.8 * s, axis).toRotationMatrix();
    EXPECT_LT((T->linear() - want_R).norm(), 1e-12) << s;
  }
}

TEST(PoseBuffer, OutsideTheRangeIsAnErrorOrNullopt) {
  PoseBuffer pb;
  EXPECT_FALSE(pb.at(0));
  EXPECT_THROW(pb.require(0), OutOfRange);
  pb.add(100, Isometry3d::Identity());
  pb.add(200, Isometry3d::Identity());
  EXPECT_FALSE(pb.at(99));
  EXPECT_FALSE(pb.at(201));
  EXPECT_TRUE(pb.at(100));
  EXPECT_TRUE(pb.at(200));
  EXPECT_THROW(pb.require(201), OutOfRange);
  EXPECT_TRUE(pb.covers(100, 200));
  EXPECT_FALSE(pb.covers(50, 150));
  try {
    pb.require(500);
    FAIL();
  } catch (const OutOfRange& e) {
    EXPECT_NE(std::string(e.what()).find("[100, 200]"), std::string::npos) << e.what();
  }
}

TEST(PoseBuffer, IgnoresOldSamplesAndBoundsMemory) {
  PoseBuffer pb(1.0, 50);
  EXPECT_TRUE(pb.add(1000, Isometry3d::Identity()));
  EXPECT_FALSE(pb.add(1000, Isometry3d::Identity()));
  EXPECT_FALSE(pb.add(999, Isometry3d::Identity()));
  for (int k = 1; k < 1000; ++k) pb.add(1000 + k * 10'000, fromXyzRpy(k, 0, 0, 0, 0, 0));
  EXPECT_LE(pb.size(), 50u);
  EXPECT_EQ(pb.latestUs(), 1000 + 999 * 10'000);
  // keep_s = 1 s of 10 ms samples would be 101; max_samples caps it at 50.
  PoseBuffer pk(0.1, 100000);
  for (int k = 0; k < 1000; ++k) pk.add(k * 10'000, Isometry3d::Identity());
  EXPECT_LE(pk.size(), 12u);
  EXPECT_GE(pk.size(), 10u);
}

TEST(PoseBuffer, RejectsBadPoses) {
  PoseBuffer pb;
  Isometry3d T = Isometry3d::Identity();
  T.translation().x() = std::nan("");
  EXPECT_THROW(pb.add(1, T), InvalidInput);
  Isometry3d S = Isometry3d::Identity();
  S.linear() *= 2.0;
  EXPECT_THROW(pb.add(1, S), InvalidInput);
  EXPECT_THROW(PoseBuffer(0.0), InvalidInput);
  EXPECT_THROW(PoseBuffer(1.0, 1), InvalidInput);
}
