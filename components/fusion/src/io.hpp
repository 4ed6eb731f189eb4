#pragma once
// The fusion component's configuration (Fusion.* keys, rig mounts, calibration files) and file
// output (fused PLY through rc_fusion, PCD written here), free of Ice servants.
#include "core.hpp"

#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>

#include <optional>
#include <string>
#include <vector>

namespace rc::fusioncomp {

// Reads the Fusion.* keys and the mounts (Rig.Camera.*, Rig.Thermal.*, overridden by
// Fusion.Calibration.Rgb / Fusion.Calibration.Thermal: OpenCV YAML, see docs/fusion.md).
// Throws rc::runtime::ConfigError naming the key.
CoreConfig readCoreConfig(rc::runtime::Config& cfg);

// A calibration file: camera_matrix (3x3), distortion_coefficients (5, optional), image_width,
// image_height, and optionally a mount: T_robot_camera (RGB), T_pan_camera (thermal) or
// T_camera_laser (laser frame at joint angle 0; needs the rig), each 4x4 or 3x4.
struct Calibration {
  rc::fusion::CameraModel model;
  std::optional<rc::fusion::Isometry3d> T_robot_camera, T_pan_camera, T_camera_laser;
};
Calibration readCalibration(const std::string& path);  // throws rc::runtime::ConfigError

// The path of `name` inside `dir`, or nullopt with *reason when name is empty, absolute, has a
// '..' component, or does not end in .ply or .pcd.
std::optional<std::string> resolveOutputPath(const std::string& dir, const std::string& name, std::string* reason);

// Several sweeps as one cloud (the accumulated map): points appended, header of the last.
rc::fusion::FusedCloud concatenate(const std::vector<std::shared_ptr<const rc::fusion::FusedCloud>>& sweeps);

// Binary PLY (rc_fusion's fused format) or binary PCD (x y z rgb temperature intensity flags),
// by extension. Throws std::runtime_error on I/O errors.
void writeCloud(const std::string& path, const rc::fusion::FusedCloud& cloud);
void writePcd(const std::string& path, const rc::fusion::FusedCloud& cloud);

}  // namespace rc::fusioncomp
