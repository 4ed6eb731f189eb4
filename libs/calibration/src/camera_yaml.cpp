#include <rc/calibration/camera_yaml.hpp>

#include <opencv2/core.hpp>

namespace rc::calibration {

namespace {

std::optional<rc::geometry::Isometry3d> poseKey(const cv::FileStorage& fs, const std::string& key, const std::string& path) {
  cv::Mat M;
  fs[key] >> M;
  if (M.empty()) return std::nullopt;
  if (!((M.rows == 4 || M.rows == 3) && M.cols == 4)) throw CameraYamlError(path + ": '" + key + "' must be a 4x4 or 3x4 matrix");
  M.convertTo(M, CV_64F);
  rc::geometry::Isometry3d T = rc::geometry::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = M.at<double>(r, c);
  const Eigen::Matrix3d R = T.linear();
  if (!T.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
    throw CameraYamlError(path + ": '" + key + "' is not a rigid transform (rotation not orthonormal)");
  return T;
}

}  // namespace

CameraYaml readCameraYaml(const std::string& path, bool require_size) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw CameraYamlError("cannot read calibration file '" + path + "'");
  } catch (const cv::Exception& e) {
    throw CameraYamlError("'" + path + "' is not OpenCV YAML/XML: " + e.msg);
  }
  CameraYaml c;
  try {
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    int w = 0, h = 0;
    fs["image_width"] >> w;
    fs["image_height"] >> h;
    if (K.rows != 3 || K.cols != 3 || (require_size && (w < 1 || h < 1)))
      throw CameraYamlError(path + (require_size ? ": needs camera_matrix (3x3), image_width and image_height"
                                                 : ": needs camera_matrix (3x3)"));
    K.convertTo(K, CV_64F);
    c.model.width = w > 0 && h > 0 ? w : 0;
    c.model.height = w > 0 && h > 0 ? h : 0;
    c.model.fx = K.at<double>(0, 0);
    c.model.fy = K.at<double>(1, 1);
    c.model.cx = K.at<double>(0, 2);
    c.model.cy = K.at<double>(1, 2);
    if (!D.empty()) {
      D = D.reshape(1, 1);
      D.convertTo(D, CV_64F);
      const double* d = D.ptr<double>();
      c.model.k1 = D.cols > 0 ? d[0] : 0;
      c.model.k2 = D.cols > 1 ? d[1] : 0;
      c.model.p1 = D.cols > 2 ? d[2] : 0;
      c.model.p2 = D.cols > 3 ? d[3] : 0;
      c.model.k3 = D.cols > 4 ? d[4] : 0;
    }
    c.T_robot_camera = poseKey(fs, "T_robot_camera", path);
    c.T_pan_camera = poseKey(fs, "T_pan_camera", path);
    c.T_camera_laser = poseKey(fs, "T_camera_laser", path);
  } catch (const cv::Exception& e) {
    throw CameraYamlError(path + ": " + e.msg);
  }
  if (require_size) {
    try {
      c.model.validate();
    } catch (const std::exception& e) {
      throw CameraYamlError(path + ": " + e.what());
    }
  }
  return c;
}

}  // namespace rc::calibration
