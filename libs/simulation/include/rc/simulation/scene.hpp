#pragma once
// A static 3D scene for the simulator: materials and primitives (planes, boxes, cylinders,
// spheres, triangle meshes) in the world frame (right-handed, z up, metres), with fast ray casts
// (BVH) and exact distances to surfaces. The text format is described in docs/scenes.md.
//
// A Scene is immutable once built and safe to query from several threads.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <rc/simulation/appearance.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace rc::sim {

// Bad scene input. what() reads "file:line: message"; line is 0 when no line applies.
class SceneError : public std::runtime_error {
 public:
  SceneError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }  // without "file:line: "

 private:
  std::string file_;
  int line_;
  std::string message_;
};

// Surface appearance. The fields after `reflectivity` were added later (textures, temperature
// fields); their defaults are the earlier behaviour (solid colour, uniform temperature).
struct Material {
  std::string name;
  Eigen::Vector3f rgb{0.5f, 0.5f, 0.5f};  // linear colour, each in [0, 1]
  double temperature_c = 20.0;            // surface temperature, °C
  double emissivity = 0.95;               // thermal-infrared emissivity at normal incidence, [0, 1]
  double reflectivity = 0.5;              // diffuse reflectance at the laser's wavelength, [0, 1]

  // Colour texture (appearance.hpp for the surface coordinates u, v).
  TextureKind texture = TextureKind::Solid;
  Eigen::Vector3f rgb2{0.05f, 0.05f, 0.05f};  // odd checker cells / grid lines, linear, [0, 1]
  double texture_size_m = 0.1;  // checker cell or grid pitch, m, > 0 (colour and temperature)
  double line_width_m = 0.01;   // grid line width, m, in (0, texture_size_m)
  std::shared_ptr<const TextureImage> image;  // texture == Image
  std::string image_path;                     // as given in the file
  // Image extent on the surface, m; 0 = the whole box face (boxes) or 1 m (others). On a box face
  // and a plane the image is centred (outside it the colour is rgb); elsewhere it repeats.
  Eigen::Vector2d image_size_m = Eigen::Vector2d::Zero();
  int image_face = kAllFaces;  // box face 0..5 carrying the image, or kAllFaces

  // Temperature field.
  TemperatureFieldKind temperature_field = TemperatureFieldKind::Uniform;
  std::optional<double> temperature2_c;  // gradient end / odd cells, °C (default temperature_c)
  std::optional<double> emissivity2;     // odd checker cells / grid lines (default emissivity)
  Eigen::Vector3d gradient_origin = Eigen::Vector3d::Zero();  // world point at temperature_c
  Eigen::Vector3d gradient_axis = Eigen::Vector3d::UnitZ();   // unit, world
  double gradient_length_m = 1.0;  // temperature2 at origin + length * axis (clamped beyond)

  double temperature2() const { return temperature2_c.value_or(temperature_c); }
  double emissivityOdd() const { return emissivity2.value_or(emissivity); }

  // Throws SceneError(file "", line 0) naming the field if a value is out of range or not finite.
  void validate() const;
};

// An infinite plane {x : normal·(x - point) = 0}.
struct Plane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
};

// An oriented box: the solid R_world_box * [-size/2, size/2] + centre.
struct Box {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  // full edge lengths, m, > 0
  Eigen::Matrix3d R_world_box = Eigen::Matrix3d::Identity();
};

// A closed finite cylinder (side and both caps) from base along axis to base + height * axis.
struct Cylinder {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();   // centre of the bottom cap
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit
  double radius = 0.5;                              // m, > 0
  double height = 1.0;                              // m, > 0
};

struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.5;  // m, > 0
};

// Triangles in world coordinates (any pose/scale from the file already applied).
struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // indices into vertices, 0-based
};

using Shape = std::variant<Plane, Box, Cylinder, Sphere, Mesh>;

struct Primitive {
  Shape shape;
  int material = 0;  // index into Scene::materials()
  std::string name;  // optional label from the file ("" if none)
  int line = 0;      // line of the scene file that defined it (0 if built in code)
};

struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Aabb& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
};

// World-frame bounds of one primitive (empty for an infinite plane).
Aabb primitiveBounds(const Primitive& p);

// A named object: the primitives called "NAME/part" (as a victim expands into), or a primitive
// called "NAME", grouped under NAME with their joint bounds.
struct NamedBounds {
  std::string name;
  Aabb bounds;
  int primitives = 0;
  bool parts = false;  // named "NAME/part" (a composite such as a victim), not a lone "NAME"
};

struct Hit {
  double distance = 0.0;                             // along the ray, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // world
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, facing the ray: normal·dir <= 0
  int primitive = -1;                                // index into Scene::primitives()
  int material = -1;                                 // index into Scene::materials()
};

namespace detail {
struct Accel;
}

class Scene {
 public:
  Scene();  // empty scene: no hits, distanceToSurface = +inf
  ~Scene();
  Scene(const Scene&);
  Scene& operator=(const Scene&);
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  // Reads a scene file; mesh files are resolved relative to its folder. Throws SceneError.
  static Scene load(const std::string& path);
  // Parses scene text; `name` labels errors (as the file) and is the scene's name unless the
  // text has a `scene` line; mesh files are resolved relative to base_dir. Throws SceneError.
  static Scene parse(std::string_view text, std::string name, const std::string& base_dir = ".");
  // Builds from parts (validated: material indices, finite values, positive sizes, unit vectors
  // are normalised). Throws SceneError.
  static Scene build(std::string name, std::vector<Material> materials,
                     std::vector<Primitive> primitives);
  // The same with surroundings (ambient, sky, lights) and heat sources (validated too).
  static Scene build(std::string name, std::vector<Material> materials,
                     std::vector<Primitive> primitives, Environment environment,
                     std::vector<HeatSource> heat_sources);

  const std::string& name() const { return name_; }
  const std::vector<Material>& materials() const { return materials_; }
  const std::vector<Primitive>& primitives() const { return primitives_; }
  const Environment& environment() const { return environment_; }
  const std::vector<HeatSource>& heatSources() const { return heat_sources_; }
  // Index of the material with this name, or -1.
  int findMaterial(std::string_view name) const;
  // Index of the first primitive with this name, or -1.
  int findPrimitive(std::string_view name) const;

  // Nearest surface hit with distance in (0, t_max]; dir_unit must be unit length.
  std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_unit,
                          double t_max) const;
  // Same, by exhaustive test of every primitive (reference for tests; slow).
  std::optional<Hit> castBruteForce(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_unit,
                                    double t_max) const;
  // Unsigned distance from p to the nearest primitive surface, m (+inf for an empty scene).
  double distanceToSurface(const Eigen::Vector3d& p) const;

  // Bounds of the bounded primitives (infinite planes are not included; empty() if none).
  Aabb bounds() const;
  // The named objects in the order they first appear (unnamed primitives and planes left out).
  std::vector<NamedBounds> namedBounds() const;
  // Number of BVH nodes and leaf items (triangles count one each); for benchmarks.
  std::size_t bvhNodeCount() const;
  std::size_t bvhItemCount() const;

 private:
  std::string name_;
  std::vector<Material> materials_;
  std::vector<Primitive> primitives_;
  Environment environment_;
  std::vector<HeatSource> heat_sources_;
  std::shared_ptr<const detail::Accel> accel_;  // immutable, shared between copies
};

}  // namespace rc::sim
