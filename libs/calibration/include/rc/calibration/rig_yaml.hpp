#pragma once
// A rigid transform in OpenCV YAML (cv::FileStorage): a 4x4 matrix `NAME` (rotation | translation
// in metres), plus `NAME_xyz_rpy` (x y z roll pitch yaw, as the rig files write poses) and a
// comment. Used for T_camera_laser (rc-calibrate extrinsics) and T_pan_camera (thermal-pan).
#include <rc/geometry/pose.hpp>

#include <string>

namespace rc::calibration {

// Throws std::runtime_error naming the file.
void writeTransformYaml(const std::string& path, const std::string& name, const rc::geometry::Isometry3d& T,
                        const std::string& comment = "");
// Reads `name` (4x4, the last row 0 0 0 1, an orthonormal rotation); throws std::runtime_error
// naming the file and the problem.
rc::geometry::Isometry3d readTransformYaml(const std::string& path, const std::string& name);

}  // namespace rc::calibration
