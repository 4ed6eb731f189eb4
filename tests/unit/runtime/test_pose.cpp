// rc/runtime/pose.hpp: the one rc::Pose conversion. Known answers: the field order of the Slice
// 3x4 written out by hand, exact round trips, and the re-orthonormalising rule on a rotation
// rounded to float (as a float Slice field or a short text would leave it).
#include <rc/runtime/pose.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace {

Eigen::Isometry3d somepose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() << 1.5, -2.5, 0.25;
  return T;
}

double skew(const Eigen::Matrix3d& R) { return (R * R.transpose() - Eigen::Matrix3d::Identity()).norm(); }

}  // namespace

TEST(RuntimePose, FieldsAreRowMajorThreeByFour) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix().topRows<3>() << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;  // not a rotation: only the layout
  const rc::Pose p = rc::runtime::toSlice(T);
  const double got[12] = {p.m00, p.m01, p.m02, p.tx, p.m10, p.m11, p.m12, p.ty, p.m20, p.m21, p.m22, p.tz};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(got[i], i + 1) << "field " << i;
  const rc::geometry::RowMajor34 a = rc::runtime::toRowMajor34(p);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(a[size_t(i)], i + 1);
  const rc::Pose q = rc::runtime::toSlice(a);
  EXPECT_EQ(rc::runtime::toRowMajor34(q), a);
  // Exact conversion back: the numbers as they are, last row 0 0 0 1.
  const Eigen::Matrix4d M = rc::runtime::fromSlice(p).matrix();
  EXPECT_EQ(M.topRows<3>(), T.matrix().topRows<3>());
  EXPECT_EQ(M.row(3), Eigen::RowVector4d(0, 0, 0, 1));
}

TEST(RuntimePose, ExactRoundTripKeepsEveryBit) {
  const Eigen::Isometry3d T = somepose();
  EXPECT_EQ(rc::runtime::fromSlice(rc::runtime::toSlice(T)).matrix(), T.matrix());
  EXPECT_EQ(rc::geometry::fromRowMajor34(rc::geometry::toRowMajor34(T)).matrix(), T.matrix());
}

TEST(RuntimePose, OrthonormalisedRuleRepairsARotationRoundedToFloat) {
  const Eigen::Isometry3d T = somepose();
  rc::Pose p = rc::runtime::toSlice(T);
  for (double* f : {&p.m00, &p.m01, &p.m02, &p.m10, &p.m11, &p.m12, &p.m20, &p.m21, &p.m22}) *f = double(float(*f));
  // Rounded to float (relative error <= 2^-24 = 6e-8 per entry), R R^T is off by ~1e-7.
  const double skewed = skew(rc::runtime::fromSlice(p).linear());
  EXPECT_GT(skewed, 1e-9);
  EXPECT_LT(skewed, 1e-6);
  const Eigen::Isometry3d U = rc::runtime::fromSliceOrthonormalised(p);
  // Orthonormal to double precision (a few ulps), and as close to the original as float allows.
  EXPECT_LT(skew(U.linear()), 1e-14);
  EXPECT_NEAR(U.linear().determinant(), 1.0, 1e-14);
  EXPECT_LT((U.linear() - T.linear()).norm(), 1e-6);
  EXPECT_EQ(U.translation(), T.translation());  // the translation is never touched
  // The rule is the quaternion's: the same numbers as normalising Eigen's quaternion of R.
  Eigen::Quaterniond q(Eigen::Matrix3d(rc::runtime::fromSlice(p).linear()));
  q.normalize();
  EXPECT_EQ(U.linear(), q.toRotationMatrix());
  // An exact rotation goes through unchanged but for rounding.
  EXPECT_LT((rc::runtime::fromSliceOrthonormalised(rc::runtime::toSlice(T)).matrix() - T.matrix()).norm(), 1e-14);
}
