#pragma once
// A pose as twelve numbers: the 3x4 [R | t], row-major. The layout of the Slice rc::Pose, the
// recording's Pose34, the fused-sweep PLY header and poses.json.
#include <rc/geometry/pose.hpp>

#include <array>

namespace rc::geometry {

using RowMajor34 = std::array<double, 12>;
RowMajor34 toRowMajor34(const Isometry3d& T);
// The numbers as they are (a rotation part that is slightly skewed stays so); last row 0 0 0 1.
Isometry3d fromRowMajor34(const RowMajor34& m);
// The rotation part re-orthonormalised (through its quaternion, normalised): numbers that went
// through text or float come back slightly skewed, and a skewed R grows with every composition.
// The rule for poses a component takes in to compose further (the mapper's).
Isometry3d fromRowMajor34Orthonormalised(const RowMajor34& m);

}  // namespace rc::geometry
