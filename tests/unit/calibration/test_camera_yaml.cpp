// readCameraYaml: the one reader of OpenCV intrinsics YAML, on files written with cv::FileStorage
// (known values back), and its errors.
#include <gtest/gtest.h>
#include <rc/calibration/camera_yaml.hpp>
#include <rc/calibration/intrinsics.hpp>

#include <opencv2/core.hpp>

#include <filesystem>

using namespace rc::calibration;

namespace {
std::string tmp(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }
}  // namespace

TEST(CameraYaml, ReadsTheModelAndTheMounts) {
  const std::string path = tmp("rc_camera_yaml.yml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 320 << "image_height" << 240;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(300.5, 0, 161.25, 0, 301.5, 119.75, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(-0.2, 0.05, 0.001, -0.002, 0.01));
    fs << "T_pan_camera" << cv::Mat(cv::Matx34d(0, 0, 1, 0.03, -1, 0, 0, 0, 0, -1, 0, 0.05));
  }
  const CameraYaml c = readCameraYaml(path);
  EXPECT_EQ(c.model.width, 320);
  EXPECT_EQ(c.model.height, 240);
  EXPECT_EQ(c.model.fx, 300.5);
  EXPECT_EQ(c.model.fy, 301.5);
  EXPECT_EQ(c.model.cx, 161.25);
  EXPECT_EQ(c.model.cy, 119.75);
  EXPECT_EQ(c.model.k1, -0.2);
  EXPECT_EQ(c.model.p2, -0.002);
  EXPECT_EQ(c.model.k3, 0.01);
  ASSERT_TRUE(c.T_pan_camera);
  EXPECT_EQ(c.T_pan_camera->translation().z(), 0.05);
  EXPECT_FALSE(c.T_robot_camera);
  // readYaml (the calibration result) reads the same numbers through it.
  const Result r = readYaml(path);
  EXPECT_EQ(r.K(0, 0), 300.5);
  EXPECT_EQ(r.K(1, 2), 119.75);
  EXPECT_EQ(r.distortion[4], 0.01);
  EXPECT_EQ(r.image_size, cv::Size(320, 240));
  std::filesystem::remove(path);
}

TEST(CameraYaml, MissingPartsAndBadMountsAreNamed) {
  const std::string path = tmp("rc_camera_yaml_bad.yml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(300, 0, 160, 0, 300, 120, 0, 0, 1));
    fs << "T_robot_camera" << cv::Mat(cv::Matx34d(2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0));
  }
  try {
    readCameraYaml(path);
    FAIL();
  } catch (const CameraYamlError& e) {
    EXPECT_NE(std::string(e.what()).find("image_width"), std::string::npos) << e.what();
  }
  // Without the size required (a camera that takes the size from the device): the mount is checked.
  try {
    readCameraYaml(path, false);
    FAIL();
  } catch (const CameraYamlError& e) {
    EXPECT_NE(std::string(e.what()).find("T_robot_camera"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readCameraYaml("/nonexistent/camera.yml"), CameraYamlError);
  std::filesystem::remove(path);
}
