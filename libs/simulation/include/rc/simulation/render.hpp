#pragma once
// Simulated cameras: RGB (8-bit BGR, OpenCV's CV_8UC3 layout) and thermal (float °C) images of an
// rc::sim::Scene, plus ground-truth depth and primitive labels.
//
// How: the scene is tessellated once (boxes and meshes exactly, spheres and cylinders as
// circumscribed polyhedra); each frame a z-buffer rasteriser finds which face every sample sees,
// then the sample's exact ray is intersected with that face (plane, sphere or cylinder) and
// shaded. Where the rasteriser cannot be trusted (a circumscribed polyhedron's rim, a lens
// distortion sample between raster cells of different faces) the sample is cast through the
// scene's BVH instead; either way the image is what exact ray casting gives (up to ties where a
// curved primitive touches another, within the ~2 % of its radius by which its polyhedron
// bulges out). Lens distortion: samples are placed in the distorted image and mapped to rays
// with CameraModel's exact inverse.
//
// RGB: albedo (texture) * (ambient_light + sum of lights * max(0, n.l)), no shadows, then sRGB
// encoding. Thermal: thermal.hpp (radiometry, footprint integration, noise).
//
// A Renderer keeps its tessellation and buffers between frames (big buffers are kept alive on
// purpose, see docs/architecture.md, "Memory"); it is not thread-safe: use one per thread (they
// may share the scene). Frames do not depend on earlier frames.
#include <cstdint>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/camera.hpp>
#include <rc/simulation/scene.hpp>
#include <rc/simulation/thermal.hpp>
#include <string>
#include <vector>

namespace rc::sim {

struct RgbOptions {
  int samples_per_axis = 1;  // n x n rays per pixel averaged in linear colour (anti-aliasing), 1..8
  double exposure = 1.0;     // linear gain before sRGB encoding, > 0

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// Figures of the last frame, for benchmarks and tests.
struct RenderStats {
  std::size_t triangles = 0;      // triangles rasterised (after culling)
  std::size_t samples = 0;        // rays shaded
  std::size_t fallback_rays = 0;  // of which resolved by a BVH ray cast
  double raster_ms = 0.0;         // wall time of the visibility pass
  double shade_ms = 0.0;          // wall time of the shading pass (and noise)
};

class Renderer {
 public:
  // Throws std::invalid_argument if scene is null.
  explicit Renderer(std::shared_ptr<const Scene> scene);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  const Scene& scene() const;

  // bgr: model.width * model.height * 3 bytes, row-major. Throws std::invalid_argument on an
  // invalid model or options.
  void renderRgb(const rc::geometry::Isometry3d& T_world_camera, const CameraModel& model,
                 std::uint8_t* bgr, const RgbOptions& options = {});
  // celsius: model.width * model.height readings. stamp_us seeds the frame's noise.
  void renderThermal(const rc::geometry::Isometry3d& T_world_camera, const CameraModel& model,
                     const ThermalSensor& sensor, std::int64_t stamp_us, float* celsius);
  // Ground truth at pixel centres: depth along the optical axis (z, m; 0 = nothing) and the
  // primitive index (-1 = nothing); either pointer may be null.
  void renderDepth(const rc::geometry::Isometry3d& T_world_camera, const CameraModel& model,
                   float* depth_m, std::int32_t* primitive);

  const RenderStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot versions (they tessellate the scene per call; use a Renderer for a stream). The
// output vectors are resized.
void renderRgb(const Scene& scene, const rc::geometry::Isometry3d& T_world_camera,
               const CameraModel& model, std::vector<std::uint8_t>& bgr,
               const RgbOptions& options = {});
void renderThermal(const Scene& scene, const rc::geometry::Isometry3d& T_world_camera,
                   const CameraModel& model, std::vector<float>& celsius,
                   const ThermalSensor& sensor = {}, std::int64_t stamp_us = 0);

// Image files, for inspection (OpenCV): a BGR image, and a thermal image in false colour between
// t_min_c and t_max_c. Return false if the file cannot be written.
bool writeBgrImage(const std::string& path, int width, int height, const std::uint8_t* bgr);
bool writeThermalImage(const std::string& path, int width, int height, const float* celsius,
                       double t_min_c, double t_max_c);

}  // namespace rc::sim
