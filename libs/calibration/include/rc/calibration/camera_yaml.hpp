#pragma once
// The one reader of OpenCV intrinsics YAML/XML (what writeYaml and OpenCV's calibration sample
// write): camera_matrix (3x3), distortion_coefficients (up to 5: k1 k2 p1 p2 k3, optional),
// image_width, image_height; and the optional mounts the fusion component reads beside them,
// each a 4x4 or 3x4 rigid transform.
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/pose.hpp>

#include <optional>
#include <stdexcept>
#include <string>

namespace rc::calibration {

// A file that cannot be read or lacks what is asked; the message names the file and the key.
struct CameraYamlError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CameraYaml {
  rc::geometry::CameraModel model;  // width/height 0 when absent and not required
  std::optional<rc::geometry::Isometry3d> T_robot_camera, T_pan_camera, T_camera_laser;
};

// require_size: image_width and image_height must be given (and the model then validates).
// Throws CameraYamlError.
CameraYaml readCameraYaml(const std::string& path, bool require_size = true);

}  // namespace rc::calibration
