// The scene text format (docs/scenes.md): one statement per line, `keyword [NAME] key values...`.
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/scene.hpp>

#include "text.hpp"

namespace rc::sim {

namespace {

using Eigen::Vector3d;

enum class Kind { Number, Angle, Pose, Word };  // Pose: 3 numbers, then angles


struct KeySpec {
  const char* key;
  const char* alias;  // or nullptr
  int arity;
  Kind kind;
};

// The values of one statement's keys, by canonical key name.
class Keys {
 public:
  bool has(const char* key) const { return nums_.count(key) || words_.count(key); }
  const std::vector<double>& nums(const char* key) const { return nums_.at(key); }
  double num(const char* key) const { return nums_.at(key)[0]; }
  const std::string& word(const char* key) const { return words_.at(key); }
  Vector3d vec(const char* key) const {
    const auto& v = nums_.at(key);
    return {v[0], v[1], v[2]};
  }

  std::map<std::string, std::vector<double>> nums_;
  std::map<std::string, std::string> words_;
};


class Parser {
 public:
  Parser(std::string file, std::string default_name, std::string base_dir)
      : file_(std::move(file)), base_dir_(std::move(base_dir)), name_(std::move(default_name)) {}

  Scene run(std::string_view text) {
    int last = 0;
    detail::forEachLine(text, [&](int ln, std::string_view line) {
      last = ln;
      line_ = ln;
      std::string err;
      if (!detail::tokenize(line, tok_, err)) fail(err);
      if (tok_.empty()) return;
      statement();
    });
    if (mesh_) {
      line_ = last;
      fail("mesh block opened at line " + std::to_string(mesh_line_) +
           " is not closed by 'end' (file truncated?)");
    }
    try {
      return Scene::build(name_, std::move(materials_), std::move(prims_), std::move(env_),
                          std::move(heat_));
    } catch (const SceneError& e) {
      throw SceneError(file_, e.line(), e.message());  // name the file, not the scene
    }
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const { throw SceneError(file_, line_, msg); }

  void statement() {
    const std::string& kw = tok_[0];
    if (mesh_) return meshLine(kw);
    if (kw == "scene") {
      if (tok_.size() != 2) fail("expected 'scene NAME'");
      if (seen_scene_) fail("'scene' given twice");
      seen_scene_ = true;
      name_ = tok_[1];
    } else if (kw == "version") {
      if (tok_.size() != 2) fail("expected 'version 1'");
      if (tok_[1] != "1")
        fail("unsupported scene format version " + detail::shown(tok_[1]) +
             " (this reader knows 1)");
    } else if (kw == "material") {
      material();
    } else if (kw == "plane") {
      plane();
    } else if (kw == "box") {
      box();
    } else if (kw == "cylinder") {
      cylinder();
    } else if (kw == "sphere") {
      sphere();
    } else if (kw == "mesh") {
      mesh();
    } else if (kw == "environment") {
      environment();
    } else if (kw == "light") {
      light();
    } else if (kw == "heat_source") {
      heatSource();
    } else if (kw == "victim") {
      victim();
    } else if (kw == "v" || kw == "f" || kw == "end") {
      fail("'" + kw + "' outside a mesh block");
    } else {
      fail("unknown keyword " + detail::shown(kw) +
           " (expected scene, version, material, plane, box, cylinder, sphere, mesh, "
           "environment, light, heat_source or victim)");
    }
  }

  // Reads `key values...` pairs from token `start` on.
  Keys keys(std::size_t start, const std::vector<KeySpec>& specs, const char* what) {
    Keys out;
    std::size_t i = start;
    while (i < tok_.size()) {
      const std::string& k = tok_[i];
      const KeySpec* spec = nullptr;
      for (const KeySpec& s : specs)
        if (k == s.key || (s.alias && k == s.alias)) spec = &s;
      if (!spec) {
        std::string expected;
        for (const KeySpec& s : specs)
          expected += std::string(expected.empty() ? "" : ", ") + s.key;
        fail("unknown key " + detail::shown(k) + " for " + what + " (expected " + expected + ")");
      }
      if (out.has(spec->key)) fail(std::string("key '") + spec->key + "' given twice");
      ++i;
      if (spec->kind == Kind::Word) {
        if (i >= tok_.size()) fail(std::string("key '") + spec->key + "' needs a value");
        out.words_[spec->key] = tok_[i++];
        continue;
      }
      std::vector<double> v;
      for (int j = 0; j < spec->arity; ++j, ++i) {
        const std::string count =
            std::to_string(spec->arity) + (spec->arity == 1 ? " number" : " numbers");
        if (i >= tok_.size())
          fail(std::string("key '") + spec->key + "' needs " + count + ", got " +
               std::to_string(j));
        double x = 0;
        const bool angle = spec->kind == Kind::Angle || (spec->kind == Kind::Pose && j >= 3);
        const bool ok = angle ? detail::parseAngle(tok_[i], x) : detail::parseNumber(tok_[i], x);
        if (!ok)
          fail(std::string("key '") + spec->key + "' needs " + count + "; " +
               detail::shown(tok_[i]) + " is not a finite number");
        v.push_back(x);
      }
      out.nums_[spec->key] = std::move(v);
    }
    return out;
  }

  void require(const Keys& k, const char* key, const char* what) const {
    if (!k.has(key)) fail(std::string(what) + " needs '" + key + "'");
  }

  void positive(double v, const char* key) const {
    if (!(v > 0)) fail(std::string("'") + key + "' must be > 0, got " + std::to_string(v));
  }

  int materialRef(const Keys& k, const char* what) const {
    require(k, "material", what);
    const std::string& m = k.word("material");
    for (std::size_t i = 0; i < materials_.size(); ++i)
      if (materials_[i].name == m) return static_cast<int>(i);
    fail("unknown material " + detail::shown(m) + " (materials must be defined before use)");
  }

  void add(Shape shape, const Keys& k, const char* what) {
    Primitive p;
    p.shape = std::move(shape);
    p.material = materialRef(k, what);
    if (k.has("name")) p.name = k.word("name");
    p.line = line_;
    prims_.push_back(std::move(p));
  }

  void material() {
    if (tok_.size() < 2) fail("expected 'material NAME key value ...'");
    Material m;
    m.name = tok_[1];
    for (const Material& other : materials_)
      if (other.name == m.name) fail("material " + detail::shown(m.name) + " defined twice");
    const Keys k = keys(2,
                        {{"rgb", nullptr, 3, Kind::Number},
                         {"temperature", nullptr, 1, Kind::Number},
                         {"emissivity", nullptr, 1, Kind::Number},
                         {"reflectivity", nullptr, 1, Kind::Number},
                         {"texture", nullptr, 1, Kind::Word},
                         {"rgb2", nullptr, 3, Kind::Number},
                         {"texture_size", nullptr, 1, Kind::Number},
                         {"line_width", nullptr, 1, Kind::Number},
                         {"image", nullptr, 1, Kind::Word},
                         {"image_size", nullptr, 2, Kind::Number},
                         {"image_face", nullptr, 1, Kind::Word},
                         {"temperature_field", nullptr, 1, Kind::Word},
                         {"temperature2", nullptr, 1, Kind::Number},
                         {"emissivity2", nullptr, 1, Kind::Number},
                         {"gradient_origin", nullptr, 3, Kind::Number},
                         {"gradient_axis", nullptr, 3, Kind::Number},
                         {"gradient_length", nullptr, 1, Kind::Number}},
                        "material");
    if (k.has("rgb"))
      for (int i = 0; i < 3; ++i) m.rgb[i] = static_cast<float>(unit(k.nums("rgb")[i], "rgb"));
    if (k.has("emissivity")) m.emissivity = unit(k.num("emissivity"), "emissivity");
    if (k.has("reflectivity")) m.reflectivity = unit(k.num("reflectivity"), "reflectivity");
    if (k.has("temperature")) m.temperature_c = celsius(k.num("temperature"), "temperature");

    if (k.has("texture")) {
      const std::string& t = k.word("texture");
      if (t == "solid")
        m.texture = TextureKind::Solid;
      else if (t == "checker")
        m.texture = TextureKind::Checker;
      else if (t == "grid")
        m.texture = TextureKind::Grid;
      else if (t == "image")
        m.texture = TextureKind::Image;
      else
        fail("'texture' must be solid, checker, grid or image, got " + detail::shown(t));
    }
    if (k.has("rgb2"))
      for (int i = 0; i < 3; ++i) m.rgb2[i] = static_cast<float>(unit(k.nums("rgb2")[i], "rgb2"));
    if (k.has("texture_size")) {
      m.texture_size_m = k.num("texture_size");
      positive(m.texture_size_m, "texture_size");
    }
    if (k.has("line_width")) {
      m.line_width_m = k.num("line_width");
      positive(m.line_width_m, "line_width");
    }
    if (k.has("image")) {
      if (m.texture != TextureKind::Image) fail("'image' needs 'texture image'");
      std::filesystem::path path(k.word("image"));
      if (path.is_relative()) path = std::filesystem::path(base_dir_) / path;
      m.image_path = k.word("image");
      try {
        m.image = TextureImage::load(path.string());
      } catch (const SceneError& e) {
        fail(std::string("in image: ") + e.what());
      }
    } else if (m.texture == TextureKind::Image) {
      fail("'texture image' needs 'image PATH'");
    }
    if (k.has("image_size")) {
      for (int i = 0; i < 2; ++i) {
        m.image_size_m[i] = k.nums("image_size")[i];
        positive(m.image_size_m[i], "image_size");
      }
    }
    if (k.has("image_face")) {
      static const char* faces[] = {"-x", "+x", "-y", "+y", "-z", "+z"};
      const std::string& f = k.word("image_face");
      m.image_face = -2;
      if (f == "all") m.image_face = kAllFaces;
      for (int i = 0; i < 6; ++i)
        if (f == faces[i]) m.image_face = i;
      if (m.image_face == -2)
        fail("'image_face' must be +x, -x, +y, -y, +z, -z or all, got " + detail::shown(f));
    }
    if (k.has("temperature_field")) {
      const std::string& t = k.word("temperature_field");
      if (t == "uniform")
        m.temperature_field = TemperatureFieldKind::Uniform;
      else if (t == "gradient")
        m.temperature_field = TemperatureFieldKind::Gradient;
      else if (t == "checker")
        m.temperature_field = TemperatureFieldKind::Checker;
      else if (t == "grid")
        m.temperature_field = TemperatureFieldKind::Grid;
      else
        fail("'temperature_field' must be uniform, gradient, checker or grid, got " +
             detail::shown(t));
    }
    if (k.has("temperature2")) m.temperature2_c = celsius(k.num("temperature2"), "temperature2");
    if (k.has("emissivity2")) m.emissivity2 = unit(k.num("emissivity2"), "emissivity2");
    if (k.has("gradient_origin")) m.gradient_origin = k.vec("gradient_origin");
    if (k.has("gradient_axis")) {
      m.gradient_axis = k.vec("gradient_axis");
      if (!(m.gradient_axis.norm() > 1e-12)) fail("'gradient_axis' must be non-zero");
      m.gradient_axis.normalize();
    }
    if (k.has("gradient_length")) {
      m.gradient_length_m = k.num("gradient_length");
      positive(m.gradient_length_m, "gradient_length");
    }
    const bool grid =
        m.texture == TextureKind::Grid || m.temperature_field == TemperatureFieldKind::Grid;
    if (grid && !(m.line_width_m < m.texture_size_m))
      fail("'line_width' must be smaller than 'texture_size' for a grid");
    const bool patterned = m.texture == TextureKind::Checker || m.texture == TextureKind::Grid;
    if (k.has("rgb2") && !patterned) fail("'rgb2' needs 'texture checker' or 'texture grid'");
    const bool gradient = m.temperature_field == TemperatureFieldKind::Gradient;
    const bool cells = m.temperature_field == TemperatureFieldKind::Checker ||
                       m.temperature_field == TemperatureFieldKind::Grid;
    if (k.has("temperature2") && !gradient && !cells)
      fail("'temperature2' needs 'temperature_field gradient', 'checker' or 'grid'");
    if (k.has("emissivity2") && !cells)
      fail("'emissivity2' needs 'temperature_field checker' or 'grid'");
    for (const char* g : {"gradient_origin", "gradient_axis", "gradient_length"})
      if (k.has(g) && !gradient)
        fail(std::string("'") + g + "' needs 'temperature_field gradient'");
    materials_.push_back(std::move(m));
  }

  double unit(double v, const char* key) const {
    if (!(v >= 0 && v <= 1))
      fail(std::string("'") + key + "' must be in [0, 1], got " + std::to_string(v));
    return v;
  }

  double celsius(double v, const char* key) const {
    if (!(v >= -273.15 && v <= 1e4))
      fail(std::string("'") + key + "' must be in [-273.15, 10000] degC");
    return v;
  }

  void environment() {
    if (seen_environment_) fail("'environment' given twice");
    seen_environment_ = true;
    const Keys k = keys(1,
                        {{"ambient", nullptr, 1, Kind::Number},
                         {"sky", nullptr, 1, Kind::Number},
                         {"ambient_light", nullptr, 1, Kind::Number},
                         {"background", nullptr, 3, Kind::Number}},
                        "environment");
    if (k.has("ambient")) env_.ambient_c = celsius(k.num("ambient"), "ambient");
    if (k.has("sky")) env_.sky_c = celsius(k.num("sky"), "sky");
    if (k.has("ambient_light")) {
      env_.ambient_light = k.num("ambient_light");
      if (!(env_.ambient_light >= 0)) fail("'ambient_light' must be >= 0");
    }
    if (k.has("background"))
      for (int i = 0; i < 3; ++i)
        env_.background_rgb[i] = static_cast<float>(unit(k.nums("background")[i], "background"));
  }

  void light() {
    const Keys k = keys(1,
                        {{"position", nullptr, 3, Kind::Number},
                         {"direction", nullptr, 3, Kind::Number},
                         {"intensity", nullptr, 1, Kind::Number}},
                        "light");
    if (k.has("position") == k.has("direction"))
      fail("light needs either 'position X Y Z' or 'direction X Y Z'");
    Light l;
    if (k.has("position")) {
      l.kind = Light::Kind::Point;
      l.vector = k.vec("position");
    } else {
      l.vector = k.vec("direction");
      if (!(l.vector.norm() > 1e-12)) fail("'direction' must be non-zero");
      l.vector.normalize();
    }
    if (k.has("intensity")) {
      l.intensity = k.num("intensity");
      if (!(l.intensity >= 0)) fail("'intensity' must be >= 0");
    }
    env_.lights.push_back(l);
  }

  void heatSource() {
    const Keys k = keys(1,
                        {{"name", nullptr, 1, Kind::Word},
                         {"centre", "center", 3, Kind::Number},
                         {"temperature", nullptr, 1, Kind::Number},
                         {"radius", nullptr, 1, Kind::Number},
                         {"radii", nullptr, 3, Kind::Number},
                         {"on", nullptr, 1, Kind::Word}},
                        "heat_source");
    require(k, "centre", "heat_source");
    require(k, "temperature", "heat_source");
    if (k.has("radius") == k.has("radii"))
      fail("heat_source needs either 'radius R' or 'radii RX RY RZ'");
    HeatSource h;
    if (k.has("name")) h.name = k.word("name");
    h.centre = k.vec("centre");
    h.temperature_c = celsius(k.num("temperature"), "temperature");
    if (k.has("radius")) {
      positive(k.num("radius"), "radius");
      h.half_width_m.setConstant(k.num("radius"));
    } else {
      h.half_width_m = k.vec("radii");
      for (int i = 0; i < 3; ++i) positive(h.half_width_m[i], "radii");
    }
    if (k.has("on")) {
      const std::string& target = k.word("on");
      for (std::size_t i = 0; i < prims_.size() && h.primitive < 0; ++i)
        if (prims_[i].name == target) h.primitive = static_cast<int>(i);
      if (h.primitive < 0)
        fail("unknown primitive " + detail::shown(target) +
             " for 'on' (name a primitive defined earlier)");
    }
    h.line = line_;
    heat_.push_back(std::move(h));
  }

  // A material by name, or (for the victim defaults) one created with the given values.
  int materialOrDefault(const Keys& k, const char* key, const char* fallback,
                        const Material& defaults) {
    const std::string wanted = k.has(key) ? k.word(key) : fallback;
    for (std::size_t i = 0; i < materials_.size(); ++i)
      if (materials_[i].name == wanted) return static_cast<int>(i);
    if (k.has(key))
      fail("unknown material " + detail::shown(wanted) + " (materials must be defined before use)");
    Material m = defaults;
    m.name = wanted;
    materials_.push_back(m);
    return static_cast<int>(materials_.size()) - 1;
  }

  void victim() {
    if (tok_.size() < 2)
      fail("expected 'victim NAME pose X Y Z YAW posture lying|sitting|prone|side|curled'");
    const std::string name = tok_[1];
    for (const Primitive& p : prims_)
      if (p.name.rfind(name + "/", 0) == 0)
        fail("victim " + detail::shown(name) + " defined twice");
    const Keys k = keys(2,
                        {{"pose", nullptr, 4, Kind::Pose},
                         {"posture", nullptr, 1, Kind::Word},
                         {"height", nullptr, 1, Kind::Number},
                         {"skin", nullptr, 1, Kind::Word},
                         {"clothes", nullptr, 1, Kind::Word},
                         {"legs", nullptr, 1, Kind::Word}},
                        "victim");
    require(k, "pose", "victim");
    require(k, "posture", "victim");
    const std::string& posture = k.word("posture");
    if (posture != "lying" && posture != "sitting" && posture != "prone" && posture != "side" &&
        posture != "curled")
      fail("'posture' must be lying or sitting (on the back, upright) or prone, side or curled, "
           "got " +
           detail::shown(posture));
    double height = 1.70;
    if (k.has("height")) {
      height = k.num("height");
      if (!(height >= 0.3 && height <= 2.5)) fail("'height' must be in [0.3, 2.5] m");
    }
    Material skin_default;
    skin_default.rgb = {0.85f, 0.65f, 0.55f};
    skin_default.temperature_c = 34.0;
    skin_default.emissivity = 0.98;
    skin_default.reflectivity = 0.45;
    Material clothes_default;
    clothes_default.rgb = {0.25f, 0.30f, 0.45f};
    clothes_default.temperature_c = 31.0;
    clothes_default.emissivity = 0.95;
    clothes_default.reflectivity = 0.30;
    const int skin = materialOrDefault(k, "skin", "victim_skin", skin_default);
    const int clothes = materialOrDefault(k, "clothes", "victim_clothes", clothes_default);
    // Trousers: the legs' own material if given, else the clothes.
    int legs = clothes;
    if (k.has("legs")) legs = materialOrDefault(k, "legs", "", clothes_default);

    const auto& pose = k.nums("pose");
    const Eigen::Matrix3d R = rc::geometry::Rz(pose[3]);
    const Vector3d origin(pose[0], pose[1], pose[2]);
    const double s = height / 1.70;
    auto at = [&](double x, double y, double z) {
      return Vector3d(origin + R * (s * Vector3d(x, y, z)));
    };
    auto dir = [&](double x, double y, double z) {
      return Vector3d(R * Vector3d(x, y, z).normalized());
    };
    auto put = [&](Shape shape, int material, const std::string& part) {
      Primitive p;
      p.shape = std::move(shape);
      p.material = material;
      p.name = name + "/" + part;
      p.line = line_;
      prims_.push_back(std::move(p));
    };
    auto box = [&](Vector3d c, Vector3d size, int mat, const char* part) {
      Box b;
      b.centre = c;
      b.size = s * size;
      b.R_world_box = R;
      put(b, mat, part);
    };
    auto cyl = [&](Vector3d base, Vector3d axis, double r, double h, int mat, const char* part) {
      Cylinder c;
      c.base = base;
      c.axis = axis;
      c.radius = s * r;
      c.height = s * h;
      put(c, mat, part);
    };
    auto ball = [&](Vector3d c, double r, int mat, const char* part) {
      Sphere b;
      b.centre = c;
      b.radius = s * r;
      put(b, mat, part);
    };
    // Body frame: origin on the ground under the pelvis, +x towards the head (lying, on the
    // back) or towards the feet (sitting, legs stretched out, back upright).
    if (posture == "lying") {
      box(at(0.28, 0, 0.11), {0.56, 0.36, 0.22}, clothes, "torso");
      ball(at(0.70, 0, 0.11), 0.11, skin, "head");
      for (int side = 0; side < 2; ++side) {
        const double y = side ? -1 : 1;
        const std::string lr = side ? "right" : "left";
        cyl(at(0.0, 0.10 * y, 0.08), dir(-1, 0, 0), 0.075, 0.90, legs, ("leg_" + lr).c_str());
        cyl(at(0.50, 0.235 * y, 0.06), dir(-1, 0, 0), 0.045, 0.30, clothes,
            ("upper_arm_" + lr).c_str());
        cyl(at(0.20, 0.235 * y, 0.05), dir(-1, 0, 0), 0.04, 0.38, skin, ("forearm_" + lr).c_str());
      }
    } else if (posture == "prone") {
      // On the belly, head towards +x, the arms bent up beside the head.
      box(at(0.28, 0, 0.11), {0.56, 0.36, 0.22}, clothes, "torso");
      ball(at(0.70, 0, 0.10), 0.10, skin, "head");
      for (int side = 0; side < 2; ++side) {
        const double y = side ? -1 : 1;
        const std::string lr = side ? "right" : "left";
        cyl(at(0.0, 0.10 * y, 0.08), dir(-1, 0, 0), 0.075, 0.90, legs, ("leg_" + lr).c_str());
        cyl(at(0.50, 0.235 * y, 0.05), dir(1, 0.5 * y, 0), 0.045, 0.30, clothes,
            ("upper_arm_" + lr).c_str());
        cyl(at(0.768, 0.369 * y, 0.045), dir(0.5, -1 * y, 0), 0.04, 0.22, skin,
            ("forearm_" + lr).c_str());
      }
    } else if (posture == "side" || posture == "curled") {
      // On the left side, front towards +y, head towards +x: `side` with the legs stretched,
      // `curled` (foetal) with the thighs drawn up towards +y and the shins folded back.
      const bool curled = posture == "curled";
      const double tl = curled ? 0.50 : 0.56;  // torso length
      box(at(tl / 2, 0, 0.18), {tl, 0.22, 0.36}, clothes, "torso");
      ball(at(tl + 0.14, curled ? 0.08 : 0.02, 0.12), 0.11, skin, "head");
      for (int side = 0; side < 2; ++side) {
        const double z = side ? 0.225 : 0.075;  // left leg underneath, right leg on top
        const std::string lr = side ? "right" : "left";
        if (!curled) {
          cyl(at(0.0, 0.03 * side, z), dir(-1, 0.05 * side, 0), 0.075, 0.90, legs,
              ("leg_" + lr).c_str());
        } else {
          cyl(at(0.02 - 0.04 * side, 0, z), dir(0, 1, 0), 0.075, 0.42, legs,
              ("leg_" + lr).c_str());
          cyl(at(0.02 - 0.04 * side, 0.42, z), dir(-1, 0, 0), 0.06, 0.42, legs,
              ("shin_" + lr).c_str());
        }
        // Arms in front of the chest: the lower one on the floor, the upper one higher.
        const double az = side ? 0.26 : 0.045;
        cyl(at(tl - 0.06, 0.10, az), dir(-0.3, 1, 0), 0.045, 0.28, clothes,
            ("upper_arm_" + lr).c_str());
        cyl(at(tl - 0.06 - 0.08, 0.37, az), dir(1, 0.15, 0), 0.04, 0.28, skin,
            ("forearm_" + lr).c_str());
      }
    } else {
      box(at(-0.02, 0, 0.34), {0.22, 0.36, 0.56}, clothes, "torso");
      ball(at(-0.02, 0, 0.76), 0.11, skin, "head");
      for (int side = 0; side < 2; ++side) {
        const double y = side ? -1 : 1;
        const std::string lr = side ? "right" : "left";
        cyl(at(0.06, 0.10 * y, 0.08), dir(1, 0, 0), 0.075, 0.90, legs, ("leg_" + lr).c_str());
        cyl(at(-0.02, 0.235 * y, 0.58), dir(0, 0, -1), 0.045, 0.30, clothes,
            ("upper_arm_" + lr).c_str());
        cyl(at(-0.02, 0.235 * y, 0.28), dir(1, 0, -0.4), 0.04, 0.38, skin,
            ("forearm_" + lr).c_str());
      }
    }
  }

  static std::vector<KeySpec> common(std::vector<KeySpec> s) {
    s.push_back({"material", nullptr, 1, Kind::Word});
    s.push_back({"name", nullptr, 1, Kind::Word});
    return s;
  }

  void plane() {
    const Keys k =
        keys(1, common({{"point", nullptr, 3, Kind::Number}, {"normal", nullptr, 3, Kind::Number}}),
             "plane");
    require(k, "point", "plane");
    require(k, "normal", "plane");
    Plane s;
    s.point = k.vec("point");
    s.normal = k.vec("normal");
    if (!(s.normal.norm() > 1e-12)) fail("'normal' must be non-zero");
    s.normal.normalize();
    add(s, k, "plane");
  }

  void box() {
    const Keys k = keys(1,
                        common({{"centre", "center", 3, Kind::Number},
                                {"size", nullptr, 3, Kind::Number},
                                {"yaw", nullptr, 1, Kind::Angle},
                                {"rpy", nullptr, 3, Kind::Angle}}),
                        "box");
    require(k, "centre", "box");
    require(k, "size", "box");
    if (k.has("yaw") && k.has("rpy")) fail("give either 'yaw' or 'rpy', not both");
    Box s;
    s.centre = k.vec("centre");
    s.size = k.vec("size");
    for (int i = 0; i < 3; ++i) positive(s.size[i], "size");
    Vector3d rpy = Vector3d::Zero();
    if (k.has("yaw")) rpy.z() = k.num("yaw");
    if (k.has("rpy")) rpy = k.vec("rpy");
    s.R_world_box = rc::geometry::fromXyzRpy(0, 0, 0, rpy.x(), rpy.y(), rpy.z()).linear();
    if (rpy.isZero(0.0)) s.R_world_box.setIdentity();
    add(s, k, "box");
  }

  void cylinder() {
    const Keys k = keys(1,
                        common({{"base", nullptr, 3, Kind::Number},
                                {"radius", nullptr, 1, Kind::Number},
                                {"height", nullptr, 1, Kind::Number},
                                {"axis", nullptr, 3, Kind::Number}}),
                        "cylinder");
    require(k, "base", "cylinder");
    require(k, "radius", "cylinder");
    require(k, "height", "cylinder");
    Cylinder s;
    s.base = k.vec("base");
    s.radius = k.num("radius");
    s.height = k.num("height");
    positive(s.radius, "radius");
    positive(s.height, "height");
    if (k.has("axis")) {
      s.axis = k.vec("axis");
      if (!(s.axis.norm() > 1e-12)) fail("'axis' must be non-zero");
      s.axis.normalize();
    }
    add(s, k, "cylinder");
  }

  void sphere() {
    const Keys k = keys(
        1, common({{"centre", "center", 3, Kind::Number}, {"radius", nullptr, 1, Kind::Number}}),
        "sphere");
    require(k, "centre", "sphere");
    require(k, "radius", "sphere");
    Sphere s;
    s.centre = k.vec("centre");
    s.radius = k.num("radius");
    positive(s.radius, "radius");
    add(s, k, "sphere");
  }

  void mesh() {
    const Keys k = keys(1,
                        common({{"file", nullptr, 1, Kind::Word},
                                {"pose", nullptr, 6, Kind::Pose},
                                {"scale", nullptr, 1, Kind::Number}}),
                        "mesh");
    materialRef(k, "mesh");  // fail early on a bad material
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (k.has("pose")) {
      const auto& p = k.nums("pose");
      T = rc::geometry::fromXyzRpy(p[0], p[1], p[2], p[3], p[4], p[5]);
    }
    double scale = 1.0;
    if (k.has("scale")) {
      scale = k.num("scale");
      positive(scale, "scale");
    }
    mesh_T_ = T;
    mesh_scale_ = scale;
    mesh_keys_ = k;
    if (k.has("file")) {
      std::filesystem::path path(k.word("file"));
      if (path.is_relative()) path = std::filesystem::path(base_dir_) / path;
      Mesh m;
      try {
        m = detail::loadMeshFile(path.string());
      } catch (const SceneError& e) {
        fail(std::string("in mesh file: ") + e.what());
      }
      finishMesh(std::move(m));
      return;
    }
    mesh_ = Mesh{};
    mesh_line_ = line_;
  }

  void meshLine(const std::string& kw) {
    Mesh& m = *mesh_;
    if (kw == "v") {
      if (tok_.size() != 4) fail("expected 'v X Y Z'");
      Vector3d v;
      for (int i = 0; i < 3; ++i)
        if (!detail::parseNumber(tok_[i + 1], v[i]))
          fail(detail::shown(tok_[i + 1]) + " is not a finite number");
      m.vertices.push_back(v);
    } else if (kw == "f") {
      if (tok_.size() < 4) fail("expected 'f I J K ...' (at least 3 vertex numbers, 1-based)");
      const long long nv = static_cast<long long>(m.vertices.size());
      std::vector<int> poly;
      for (std::size_t i = 1; i < tok_.size(); ++i) {
        long long idx = 0;
        if (!detail::parseInt(tok_[i], -nv, nv, idx) || idx == 0)
          fail("vertex number " + detail::shown(tok_[i]) + " out of range 1.." +
               std::to_string(nv));
        poly.push_back(static_cast<int>(idx > 0 ? idx - 1 : nv + idx));
      }
      for (std::size_t i = 1; i + 1 < poly.size(); ++i)
        m.triangles.push_back({poly[0], poly[i], poly[i + 1]});
    } else if (kw == "end") {
      if (tok_.size() != 1) fail("expected 'end' alone");
      Mesh done = std::move(m);
      mesh_.reset();
      const int saved = line_;
      line_ = mesh_line_;
      finishMesh(std::move(done));
      line_ = saved;
    } else {
      fail("expected 'v', 'f' or 'end' inside the mesh block opened at line " +
           std::to_string(mesh_line_) + ", got " + detail::shown(kw));
    }
  }

  void finishMesh(Mesh m) {
    if (m.triangles.empty()) fail("mesh has no triangles");
    for (Vector3d& v : m.vertices) {
      v = mesh_T_ * (mesh_scale_ * v);
      if (!v.allFinite() || v.cwiseAbs().maxCoeff() > 1e6) fail("mesh vertex beyond 1e6 m");
    }
    add(std::move(m), mesh_keys_, "mesh");
  }

  std::string file_, base_dir_, name_;
  int line_ = 0;
  std::vector<std::string> tok_;
  bool seen_scene_ = false;
  bool seen_environment_ = false;
  Environment env_;
  std::vector<HeatSource> heat_;
  std::vector<Material> materials_;
  std::vector<Primitive> prims_;
  std::optional<Mesh> mesh_;  // open inline mesh block
  int mesh_line_ = 0;
  Eigen::Isometry3d mesh_T_ = Eigen::Isometry3d::Identity();
  double mesh_scale_ = 1.0;
  Keys mesh_keys_;
};

}  // namespace

Scene Scene::parse(std::string_view text, std::string name, const std::string& base_dir) {
  std::string label = name;
  return Parser(std::move(label), std::move(name), base_dir).run(text);
}

Scene Scene::load(const std::string& path) {
  std::string text;
  if (!detail::readFile(path, text)) throw SceneError(path, 0, "cannot read scene file");
  const std::filesystem::path p(path);
  const std::string dir = p.parent_path().string();
  return Parser(path, p.stem().string(), dir.empty() ? "." : dir).run(text);
}

}  // namespace rc::sim
