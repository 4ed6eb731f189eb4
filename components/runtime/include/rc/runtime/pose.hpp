#pragma once
// rc::Pose (the Slice 3x4, row-major) <-> Eigen::Isometry3d: the one conversion every component uses.
#include <RcCommon.h>

#include <Eigen/Geometry>

namespace rc::runtime {

inline rc::Pose toSlice(const Eigen::Isometry3d& T) {
  const auto& m = T.matrix();
  return {m(0, 0), m(0, 1), m(0, 2), m(0, 3), m(1, 0), m(1, 1), m(1, 2), m(1, 3), m(2, 0), m(2, 1), m(2, 2), m(2, 3)};
}

inline Eigen::Isometry3d fromSlice(const rc::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() << p.m00, p.m01, p.m02, p.tx, p.m10, p.m11, p.m12, p.ty, p.m20, p.m21, p.m22, p.tz, 0, 0, 0, 1;
  return T;
}

}  // namespace rc::runtime
