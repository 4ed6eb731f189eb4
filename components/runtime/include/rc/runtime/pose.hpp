#pragma once
// rc::Pose (the Slice 3x4, row-major) <-> Eigen::Isometry3d and the twelve row-major numbers
// (rc::geometry::RowMajor34, the recording's Pose34): the one conversion every component uses.
#include <RcCommon.h>

#include <rc/geometry/row_major34.hpp>

namespace rc::runtime {

inline rc::Pose toSlice(const rc::geometry::RowMajor34& m) {
  return {m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11]};
}

inline rc::geometry::RowMajor34 toRowMajor34(const rc::Pose& p) {
  return {p.m00, p.m01, p.m02, p.tx, p.m10, p.m11, p.m12, p.ty, p.m20, p.m21, p.m22, p.tz};
}

inline rc::Pose toSlice(const Eigen::Isometry3d& T) { return toSlice(rc::geometry::toRowMajor34(T)); }

// Exact: the twelve numbers as sent.
inline Eigen::Isometry3d fromSlice(const rc::Pose& p) { return rc::geometry::fromRowMajor34(toRowMajor34(p)); }

// The rotation re-orthonormalised (rc::geometry::fromRowMajor34Orthonormalised): for a pose the
// receiver composes further, e.g. the mapper's odometry poses.
inline Eigen::Isometry3d fromSliceOrthonormalised(const rc::Pose& p) {
  return rc::geometry::fromRowMajor34Orthonormalised(toRowMajor34(p));
}

}  // namespace rc::runtime
