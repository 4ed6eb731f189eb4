#pragma once
// The fusion component's configuration: the Fusion.* keys as overrides of the library's defaults
// (rc::fusion::StreamFusionConfig), the mounts from the rig (Rig.Camera.*, Rig.Thermal.*) and
// the calibration files (Fusion.Calibration.Rgb / .Thermal: OpenCV YAML, see docs/fusion.md).
#include <rc/fusion/stream_fusion.hpp>
#include <rc/runtime/component.hpp>

namespace rc::fusioncomp {

// Throws rc::runtime::ConfigError naming the key.
rc::fusion::StreamFusionConfig readFusionConfig(rc::runtime::Config& cfg);

}  // namespace rc::fusioncomp
