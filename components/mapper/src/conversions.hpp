#pragma once
// Slice <-> rc::mapping types for the mapper component (the one place they meet).
#include <RcFusion.h>
#include <RcMapper.h>

#include <rc/mapping/mapper.hpp>
#include <rc/runtime/pose.hpp>

namespace rc::mapper {

using rc::runtime::toSlice;
// Poses come in re-orthonormalised: the mapper composes them further.
inline Eigen::Isometry3d fromSlice(const rc::Pose& p) { return rc::runtime::fromSliceOrthonormalised(p); }
// Throws rc::mapping::MappingError when the sequences do not match `points`.
rc::mapping::Sweep fromSlice(const rc::FusedSweep& s);
rc::MapCloud toSlice(const rc::mapping::MapPoints& m, int revision);
rc::KeyframePose toSlice(const rc::mapping::SweepPose& p);
rc::SweepPose sweepPoseSlice(const rc::mapping::SweepPose& p);
rc::RegistrationReport toSlice(const rc::mapping::RegistrationReport& r);

}  // namespace rc::mapper
