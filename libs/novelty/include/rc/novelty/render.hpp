#pragma once
// A software render of a cloud with detected objects and their superquadrics drawn as wireframes
// (perspective camera, z-buffered points coloured by height, novel points in red/blue). PNG.
#include <Eigen/Geometry>
#include <rc/novelty/detector.hpp>
#include <string>

namespace rc::novelty {

struct RenderSettings {
  int width = 1280, height = 900;
  Eigen::Vector3d eye{-2.6, -2.3, 2.3};     // camera position, m
  Eigen::Vector3d target{0.8, 0.3, 0.3};   // look-at point
  double hfov_deg = 75;
  double clip_z_above_m = 2.2;              // hide points above (the ceiling), m
  std::string title;
};

// Throws NoveltyError if the file cannot be written.
void renderScene(const std::string& png_path, const Points& cloud, const DetectionResult& result,
                 const RenderSettings& settings = {});

}  // namespace rc::novelty
