#pragma once
// The reference fusion "the straightforward way a user of OpenCV would write it": per-point pose
// interpolation (slerp per beam), points in double through KinematicChain::point, and per image
// cv::projectPoints over the whole sweep, then the same depth-buffer occlusion rule, validity
// rules and best-view selection as rc::fusion::Fuser (docs/fusion-algorithms.md). Used by
// bench_fusion (speed ratio, agreement) and nothing else.
#include <rc/fusion/fusion.hpp>

namespace rc::fusion::baseline {

// Returns a cloud with the same columns as Fuser::fuse (no FlagHot).
FusedCloud fuse(const SweepData& sweep, const LaserRig& rig, const FusionConfig& cfg, const PoseBuffer& poses,
                const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal);

}  // namespace rc::fusion::baseline
