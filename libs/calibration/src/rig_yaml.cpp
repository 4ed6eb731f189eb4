#include <rc/calibration/rig_yaml.hpp>

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>

namespace rc::calibration {

void writeTransformYaml(const std::string& path, const std::string& name, const rc::geometry::Isometry3d& T,
                        const std::string& comment) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::WRITE);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write '" + path + "': " + e.msg);
  }
  if (!fs.isOpened()) throw std::runtime_error("cannot write '" + path + "'");
  if (!comment.empty()) fs.writeComment(comment);
  cv::Mat M(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M.at<double>(r, c) = T.matrix()(r, c);
  fs << name << M;
  const auto v = rc::geometry::toXyzRpy(T);
  cv::Mat x(1, 6, CV_64F);
  for (int i = 0; i < 6; ++i) x.at<double>(0, i) = v[size_t(i)];
  fs << (name + "_xyz_rpy") << x;
}

rc::geometry::Isometry3d readTransformYaml(const std::string& path, const std::string& name) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot read '" + path + "': " + e.msg);
  }
  if (!fs.isOpened()) throw std::runtime_error("cannot read '" + path + "' (missing or not YAML/XML)");
  cv::Mat M;
  fs[name] >> M;
  if (M.empty()) throw std::runtime_error("'" + path + "' has no '" + name + "'");
  if (M.rows != 4 || M.cols != 4) throw std::runtime_error("'" + path + "': " + name + " is not 4x4");
  M.convertTo(M, CV_64F);
  rc::geometry::Isometry3d T = rc::geometry::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = M.at<double>(r, c);
  const double orth = (T.linear() * T.linear().transpose() - Eigen::Matrix3d::Identity()).norm();
  if (!(orth < 1e-6) || std::abs(T.linear().determinant() - 1) > 1e-6 || !T.matrix().allFinite())
    throw std::runtime_error("'" + path + "': " + name + " is not a rigid transform");
  return T;
}

}  // namespace rc::calibration
