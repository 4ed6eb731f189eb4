#include <algorithm>
#include <cmath>
#include <rc/simulation/scene.hpp>
#include <sstream>

#include "accel.hpp"

namespace rc::sim {

namespace {

std::string where(const std::string& file, int line) {
  std::ostringstream s;
  s << (file.empty() ? std::string("<scene>") : file);
  if (line > 0) s << ':' << line;
  return s.str();
}

// Coordinates beyond this are rejected: they are certainly a mistake and would lose all
// precision in the intersection arithmetic.
constexpr double kMaxCoordinate = 1e6;

bool finiteVec(const Eigen::Vector3d& v) {
  return v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxCoordinate;
}

}  // namespace

SceneError::SceneError(std::string file, int line, const std::string& message)
    : std::runtime_error(where(file, line) + ": " + message),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

static std::string materialProblem(const Material& m) {
  auto unit = [](double v) { return v >= 0.0 && v <= 1.0; };
  const std::string who = "material '" + m.name + "': ";
  if (!unit(m.rgb[0]) || !unit(m.rgb[1]) || !unit(m.rgb[2])) return who + "rgb must be in [0, 1]";
  if (!unit(m.emissivity)) return who + "emissivity must be in [0, 1]";
  if (!unit(m.reflectivity)) return who + "reflectivity must be in [0, 1]";
  auto temp = [](double t) { return t >= -273.15 && t <= 1e4; };
  if (!temp(m.temperature_c)) return who + "temperature must be in [-273.15, 10000] degC";
  if (!unit(m.rgb2[0]) || !unit(m.rgb2[1]) || !unit(m.rgb2[2]))
    return who + "rgb2 must be in [0, 1]";
  if (m.temperature2_c && !temp(*m.temperature2_c))
    return who + "temperature2 must be in [-273.15, 10000] degC";
  if (m.emissivity2 && !unit(*m.emissivity2)) return who + "emissivity2 must be in [0, 1]";
  if (!(m.texture_size_m > 0 && m.texture_size_m <= kMaxCoordinate))
    return who + "texture_size must be > 0";
  const bool grid =
      m.texture == TextureKind::Grid || m.temperature_field == TemperatureFieldKind::Grid;
  if (!(m.line_width_m > 0) || (grid && !(m.line_width_m < m.texture_size_m)))
    return who + "line_width must be > 0 and < texture_size";
  if (m.texture == TextureKind::Image && !m.image) return who + "texture image needs an image";
  if (m.image && (m.image->width <= 0 || m.image->height <= 0 ||
                  m.image->rgb.size() != static_cast<std::size_t>(m.image->width) *
                                             static_cast<std::size_t>(m.image->height) * 3))
    return who + "image has no pixels or a wrong buffer size";
  if (!m.image_size_m.allFinite() || (m.image_size_m.array() < 0).any() ||
      ((m.image_size_m.array() > 0).any() && !(m.image_size_m.array() > 0).all()))
    return who + "image_size must be two numbers > 0 (or both 0 for the default)";
  if (m.image_face < kAllFaces || m.image_face > 5) return who + "image_face out of range";
  if (!finiteVec(m.gradient_origin)) return who + "gradient_origin must be finite";
  const double axis_norm = m.gradient_axis.norm();
  if (!m.gradient_axis.allFinite() || std::abs(axis_norm - 1.0) > 1e-9)
    return who + "gradient_axis must be a unit vector";
  if (!(m.gradient_length_m > 0 && m.gradient_length_m <= kMaxCoordinate))
    return who + "gradient_length must be > 0";
  return {};
}

void Material::validate() const {
  const std::string problem = materialProblem(*this);
  if (!problem.empty()) throw SceneError("", 0, problem);
}

Scene::Scene() : accel_(std::make_shared<detail::Accel>()) {}
Scene::~Scene() = default;
Scene::Scene(const Scene&) = default;
Scene& Scene::operator=(const Scene&) = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

Scene Scene::build(std::string name, std::vector<Material> materials,
                   std::vector<Primitive> primitives) {
  return build(std::move(name), std::move(materials), std::move(primitives), Environment{}, {});
}

Scene Scene::build(std::string name, std::vector<Material> materials,
                   std::vector<Primitive> primitives, Environment environment,
                   std::vector<HeatSource> heat_sources) {
  {
    auto temp = [](double t) { return t >= -273.15 && t <= 1e4; };
    const Environment& e = environment;
    if (!temp(e.ambient_c)) throw SceneError(name, 0, "ambient must be in [-273.15, 10000] degC");
    if (e.sky_c && !temp(*e.sky_c))
      throw SceneError(name, 0, "sky must be in [-273.15, 10000] degC");
    if (!(e.ambient_light >= 0 && e.ambient_light <= 1e3))
      throw SceneError(name, 0, "ambient_light must be >= 0");
    for (int i = 0; i < 3; ++i)
      if (!(e.background_rgb[i] >= 0 && e.background_rgb[i] <= 1))
        throw SceneError(name, 0, "background must be in [0, 1]");
    for (Light& l : environment.lights) {
      if (!(l.intensity >= 0 && l.intensity <= 1e3))
        throw SceneError(name, 0, "light intensity must be >= 0");
      if (!finiteVec(l.vector)) throw SceneError(name, 0, "light vector must be finite");
      if (l.kind == Light::Kind::Directional) {
        if (!(l.vector.norm() > 1e-12))
          throw SceneError(name, 0, "light direction must be non-zero");
        l.vector.normalize();
      }
    }
    for (const HeatSource& h : heat_sources) {
      auto fail = [&](const std::string& msg) {
        throw SceneError(name, h.line,
                         "heat source" + (h.name.empty() ? "" : " '" + h.name + "'") + ": " + msg);
      };
      if (!finiteVec(h.centre)) fail("centre must be finite and within 1e6 m");
      if (!h.half_width_m.allFinite() || !(h.half_width_m.minCoeff() > 0))
        fail("radius must be > 0");
      if (!temp(h.temperature_c)) fail("temperature must be in [-273.15, 10000] degC");
      if (h.primitive < -1 || h.primitive >= static_cast<int>(primitives.size()))
        fail("primitive index " + std::to_string(h.primitive) + " out of range");
    }
  }
  for (const Material& m : materials) {
    const std::string problem = materialProblem(m);
    if (!problem.empty()) throw SceneError(name, 0, problem);
  }
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    Primitive& p = primitives[i];
    auto fail = [&](const std::string& msg) {
      throw SceneError(name, p.line,
                       "primitive " + std::to_string(i) +
                           (p.name.empty() ? "" : " '" + p.name + "'") + ": " + msg);
    };
    if (p.material < 0 || p.material >= static_cast<int>(materials.size()))
      fail("material index " + std::to_string(p.material) + " out of range");
    auto unitVec = [&](Eigen::Vector3d& v, const char* what) {
      const double n = v.norm();
      if (!v.allFinite() || !(n > 1e-12))
        fail(std::string(what) + " must be a non-zero finite vector");
      v /= n;
    };
    auto positive = [&](double v, const char* what) {
      if (!(v > 0.0 && v <= kMaxCoordinate)) fail(std::string(what) + " must be > 0 and finite");
    };
    auto point = [&](const Eigen::Vector3d& v, const char* what) {
      if (!finiteVec(v)) fail(std::string(what) + " must be finite and within 1e6 m");
    };
    if (auto* s = std::get_if<Plane>(&p.shape)) {
      point(s->point, "point");
      unitVec(s->normal, "normal");
    } else if (auto* s = std::get_if<Box>(&p.shape)) {
      point(s->centre, "centre");
      for (int k = 0; k < 3; ++k) positive(s->size[k], "size");
      const Eigen::Matrix3d& R = s->R_world_box;
      if (!R.allFinite() || !(R.transpose() * R).isIdentity(1e-9) || R.determinant() < 0)
        fail("orientation must be a rotation matrix");
    } else if (auto* s = std::get_if<Cylinder>(&p.shape)) {
      point(s->base, "base");
      unitVec(s->axis, "axis");
      positive(s->radius, "radius");
      positive(s->height, "height");
    } else if (auto* s = std::get_if<Sphere>(&p.shape)) {
      point(s->centre, "centre");
      positive(s->radius, "radius");
    } else if (auto* s = std::get_if<Mesh>(&p.shape)) {
      for (const auto& v : s->vertices) point(v, "mesh vertex");
      const int nv = static_cast<int>(s->vertices.size());
      for (const auto& t : s->triangles)
        for (int k : t)
          if (k < 0 || k >= nv) fail("mesh triangle index " + std::to_string(k) + " out of range");
      if (s->triangles.empty()) fail("mesh has no triangles");
    }
  }
  Scene scene;
  scene.name_ = std::move(name);
  scene.materials_ = std::move(materials);
  scene.primitives_ = std::move(primitives);
  scene.environment_ = std::move(environment);
  scene.heat_sources_ = std::move(heat_sources);
  auto accel = std::make_shared<detail::Accel>();
  accel->build(scene.primitives_);
  scene.accel_ = std::move(accel);
  return scene;
}

int Scene::findMaterial(std::string_view name) const {
  for (std::size_t i = 0; i < materials_.size(); ++i)
    if (materials_[i].name == name) return static_cast<int>(i);
  return -1;
}

int Scene::findPrimitive(std::string_view name) const {
  for (std::size_t i = 0; i < primitives_.size(); ++i)
    if (primitives_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::optional<Hit> Scene::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_unit,
                               double t_max) const {
  detail::HitRecord rec;
  if (!(t_max > 0) || !accel_->closest(origin, dir_unit, t_max, rec)) return std::nullopt;
  return accel_->makeHit(origin, dir_unit, rec);
}

std::optional<Hit> Scene::castBruteForce(const Eigen::Vector3d& origin,
                                         const Eigen::Vector3d& dir_unit, double t_max) const {
  detail::HitRecord rec;
  if (!(t_max > 0) || !accel_->closestBrute(origin, dir_unit, t_max, rec)) return std::nullopt;
  return accel_->makeHit(origin, dir_unit, rec);
}

double Scene::distanceToSurface(const Eigen::Vector3d& p) const { return accel_->distance(p); }

Aabb Scene::bounds() const { return accel_->bounds; }

Aabb primitiveBounds(const Primitive& p) {
  Aabb b;
  if (const auto* x = std::get_if<Box>(&p.shape)) {
    const Eigen::Vector3d e = x->R_world_box.cwiseAbs() * (0.5 * x->size);
    b.extend(x->centre - e);
    b.extend(x->centre + e);
  } else if (const auto* x = std::get_if<Sphere>(&p.shape)) {
    b.extend(x->centre - Eigen::Vector3d::Constant(x->radius));
    b.extend(x->centre + Eigen::Vector3d::Constant(x->radius));
  } else if (const auto* x = std::get_if<Cylinder>(&p.shape)) {
    // A cap of radius r with unit normal a spans r * sqrt(1 - a_i^2) along axis i.
    const Eigen::Vector3d e = x->radius * (Eigen::Vector3d::Ones() - x->axis.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
    for (const Eigen::Vector3d& c : {x->base, Eigen::Vector3d(x->base + x->height * x->axis)}) {
      b.extend(c - e);
      b.extend(c + e);
    }
  } else if (const auto* x = std::get_if<Mesh>(&p.shape)) {
    for (const auto& v : x->vertices) b.extend(v);
  }
  return b;
}

std::vector<NamedBounds> Scene::namedBounds() const {
  std::vector<NamedBounds> out;
  for (const Primitive& p : primitives_) {
    if (p.name.empty()) continue;
    const Aabb b = primitiveBounds(p);
    if (b.empty()) continue;
    const size_t slash = p.name.find('/');
    const std::string name = p.name.substr(0, slash);
    auto it = std::find_if(out.begin(), out.end(), [&](const NamedBounds& n) { return n.name == name; });
    if (it == out.end()) it = out.insert(out.end(), NamedBounds{name, {}, 0, false});
    it->bounds.extend(b);
    ++it->primitives;
    it->parts = it->parts || slash != std::string::npos;
  }
  return out;
}
std::size_t Scene::bvhNodeCount() const { return accel_->nodes.size(); }
std::size_t Scene::bvhItemCount() const { return accel_->items.size(); }

}  // namespace rc::sim
