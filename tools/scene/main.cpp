// rc-scene: writes generated buildings (rc::sim::generateBuilding) as a scene, a robot path and
// their ground truth, and draws top views of any scene (optionally with a path).
#include <rc/io/json.hpp>
#include <rc/simulation/building_generator.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const char* kUsage =
    "usage: rc-scene generate --seed N --out FILE.scene [--path FILE.path] [--truth FILE.json]\n"
    "                         [--rooms A..B] [--area A..B] [--victims A..B] [--top-view PNG]\n"
    "       rc-scene top-view SCENE [--path FILE.path] --out PNG [--resolution M] [--cut Z]\n"
    "  generate: a building (docs/scenes.md, \"Generated buildings\"); the path defaults to the\n"
    "  scene's name with .path, next to it; --truth writes what was placed (JSON).\n"
    "  top-view: colour (left) and temperature (right, 10..45 degC) seen from above through a\n"
    "  horizontal cut at Z (default 2.0 m); cut solids black, the path red, victims magenta.\n";

struct Range {
  double lo, hi;
};

Range parseRange(const std::string& s, const char* what) {
  const auto dots = s.find("..");
  try {
    if (dots == std::string::npos) {
      const double v = std::stod(s);
      return {v, v};
    }
    return {std::stod(s.substr(0, dots)), std::stod(s.substr(dots + 2))};
  } catch (const std::exception&) {
    throw std::invalid_argument(std::string(what) + " takes A..B, got '" + s + "'");
  }
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

// Positions and sizes to 0.1 mm, temperatures to 0.1 mK: the truth is compared, not re-read.
rc::io::Json jnum(double v) { return rc::io::Json::fixed(v, 4); }

rc::io::Json truthJson(const rc::sim::Building& b) {
  using rc::io::Json;
  Json j = Json::object();
  j.set("name", b.name).set("seed", b.config.seed).set("floor_area_m2", jnum(b.floor_area_m2));
  Json& rooms = j["rooms"] = Json::array();
  for (const auto& r : b.rooms)
    rooms.push(Json::object()
                   .set("name", r.name)
                   .set("kind", r.kind)
                   .set("x0", jnum(r.floor.x0))
                   .set("y0", jnum(r.floor.y0))
                   .set("x1", jnum(r.floor.x1))
                   .set("y1", jnum(r.floor.y1)));
  Json& victims = j["victims"] = Json::array();
  for (const auto& v : b.victims)
    victims.push(Json::object()
                     .set("name", v.name)
                     .set("posture", v.posture)
                     .set("x", jnum(v.pose.x()))
                     .set("y", jnum(v.pose.y()))
                     .set("yaw_rad", jnum(v.pose.z()))
                     .set("centre_x", jnum(v.centre.x()))
                     .set("centre_y", jnum(v.centre.y()))
                     .set("room", b.rooms[v.room].name)
                     .set("body_length_m", jnum(v.body_length_m))
                     .set("skin_c", jnum(v.skin_c))
                     .set("clothes_c", jnum(v.clothes_c))
                     .set("legs_c", jnum(v.legs_c))
                     .set("cover", v.cover_kind)
                     .set("cover_name", v.cover_name)
                     .set("covered_fraction", jnum(v.covered_fraction))
                     .set("against_wall", v.against_wall));
  auto items = [&](const char* key, const std::vector<rc::sim::GeneratedItem>& list) {
    Json& out = j[key] = Json::array();
    for (const auto& it : list)
      out.push(Json::object()
                   .set("name", it.name)
                   .set("kind", it.kind)
                   .set("x", jnum(it.position.x()))
                   .set("y", jnum(it.position.y()))
                   .set("z", jnum(it.position.z()))
                   .set("temperature_c", jnum(it.temperature_c))
                   .set("room", b.rooms[it.room].name));
  };
  items("distractors", b.distractors);
  items("climbables", b.climbables);
  return j;
}

// Turbo-like false colour for t in [0, 1] (a few control points, linear in between).
void falseColour(double t, std::uint8_t* bgr) {
  static const double stops[][3] = {{0.19, 0.07, 0.23}, {0.16, 0.47, 0.93}, {0.10, 0.85, 0.65}, {0.65, 0.98, 0.22},
                                    {0.98, 0.73, 0.17}, {0.85, 0.22, 0.05}, {0.48, 0.02, 0.01}};
  t = std::clamp(t, 0.0, 1.0) * 6.0;
  const int i = std::min(5, static_cast<int>(t));
  const double f = t - i;
  for (int c = 0; c < 3; ++c)
    bgr[2 - c] = static_cast<std::uint8_t>(255 * ((1 - f) * stops[i][c] + f * stops[i + 1][c]));
}

void topView(const std::string& scene_path, const std::string& path_file, const std::string& out, double res,
             double cut_z) {
  const rc::sim::Scene scene = rc::sim::Scene::load(scene_path);
  rc::sim::Aabb b;
  for (const auto& p : scene.primitives()) {
    const auto pb = rc::sim::primitiveBounds(p);
    if (!pb.empty()) b.extend(pb);
  }
  if (b.empty()) throw std::runtime_error("scene has no bounded primitives");
  const double x0 = b.min.x() - 0.2, y0 = b.min.y() - 0.2;
  const int w = static_cast<int>(std::ceil((b.max.x() + 0.2 - x0) / res));
  const int h = static_cast<int>(std::ceil((b.max.y() + 0.2 - y0) / res));
  if (static_cast<double>(w) * h > 3e7) throw std::runtime_error("picture too large: raise --resolution");
  const int W = 2 * w + 10;
  std::vector<std::uint8_t> img(static_cast<std::size_t>(W) * h * 3, 255);
  std::vector<rc::sim::Aabb> pb;
  std::vector<char> boxes;
  for (const auto& p : scene.primitives()) {
    pb.push_back(rc::sim::primitiveBounds(p));
    boxes.push_back(std::holds_alternative<rc::sim::Box>(p.shape));
  }
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d o(x0 + (u + 0.5) * res, y0 + (h - v - 0.5) * res, cut_z);
      std::uint8_t* c = &img[(static_cast<std::size_t>(v) * W + u) * 3];
      std::uint8_t* t = &img[(static_cast<std::size_t>(v) * W + u + w + 10) * 3];
      // Cut through a solid box (a wall, a tall cabinet): black.
      bool inside = false;
      for (std::size_t k = 0; k < pb.size() && !inside; ++k) {
        if (!boxes[k] || (o.array() < pb[k].min.array()).any() || (o.array() > pb[k].max.array()).any()) continue;
        const auto& bx = std::get<rc::sim::Box>(scene.primitives()[k].shape);
        const Eigen::Vector3d l = bx.R_world_box.transpose() * (o - bx.centre);
        inside = (l.cwiseAbs().array() <= 0.5 * bx.size.array()).all();
      }
      if (inside) {
        c[0] = c[1] = c[2] = t[0] = t[1] = t[2] = 0;
        continue;
      }
      const auto hit = scene.cast(o, -Eigen::Vector3d::UnitZ(), cut_z + 2.0);
      if (!hit) {
        c[0] = c[1] = c[2] = t[0] = t[1] = t[2] = 40;
        continue;
      }
      const auto a = rc::sim::appearanceAt(scene, *hit);
      // Higher surfaces lighter, so furniture stands out from the floor.
      const double shade = 0.55 + 0.45 * std::clamp(hit->point.z() / 1.2, 0.0, 1.0);
      for (int k = 0; k < 3; ++k)
        c[2 - k] = static_cast<std::uint8_t>(255 * std::pow(std::clamp(a.albedo[k] * shade * 1.2, 0.0, 1.0), 1 / 2.2));
      falseColour((a.temperature_c - 10.0) / 35.0, t);
    }
  auto dot = [&](double x, double y, int r, std::uint8_t B, std::uint8_t G, std::uint8_t R) {
    const int cu = static_cast<int>((x - x0) / res), cv = static_cast<int>(h - (y - y0) / res);
    for (int dv = -r; dv <= r; ++dv)
      for (int du = -r; du <= r; ++du) {
        for (int side = 0; side < 2; ++side) {
          const int uu = cu + du + side * (w + 10), vv = cv + dv;
          if (du * du + dv * dv > r * r || vv < 0 || vv >= h || uu < 0 || uu >= W) continue;
          std::uint8_t* p = &img[(static_cast<std::size_t>(vv) * W + uu) * 3];
          p[0] = B;
          p[1] = G;
          p[2] = R;
        }
      }
  };
  // Victims: the outline of their bounds.
  for (const auto& nb : scene.namedBounds()) {
    if (!nb.parts || scene.findPrimitive(nb.name + "/torso") < 0) continue;
    for (double s = 0; s <= 1.0; s += res / 4) {
      const double xs = nb.bounds.min.x() + s * (nb.bounds.max.x() - nb.bounds.min.x());
      const double ys = nb.bounds.min.y() + s * (nb.bounds.max.y() - nb.bounds.min.y());
      dot(xs, nb.bounds.min.y(), 1, 255, 0, 255);
      dot(xs, nb.bounds.max.y(), 1, 255, 0, 255);
      dot(nb.bounds.min.x(), ys, 1, 255, 0, 255);
      dot(nb.bounds.max.x(), ys, 1, 255, 0, 255);
    }
  }
  if (!path_file.empty()) {
    const rc::sim::Path p = rc::sim::Path::load(path_file);
    double x = p.start_x_m, y = p.start_y_m;
    dot(x, y, 6, 0, 200, 0);
    for (const auto& c : p.commands) {
      if (c.kind != rc::sim::PathCommandKind::Waypoint) continue;
      const double len = std::hypot(c.x_m - x, c.y_m - y);
      for (double s = 0; s <= len; s += res) dot(x + (c.x_m - x) * s / len, y + (c.y_m - y) * s / len, 1, 0, 0, 230);
      dot(c.x_m, c.y_m, 3, 0, 0, 230);
      x = c.x_m;
      y = c.y_m;
    }
  }
  if (!rc::sim::writeBgrImage(out, W, h, img.data())) throw std::runtime_error("cannot write '" + out + "'");
  std::fprintf(stderr, "rc-scene: %s (%d x %d px, %.3f m/px)\n", out.c_str(), W, h, res);
}

int run(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string verb = argv[1];
  std::vector<std::string> pos;
  std::string out, path, truth, top, seed;
  std::string rooms, area, victims, res = "0.02", cut = "2.0";
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--out")
      out = value();
    else if (a == "--path")
      path = value();
    else if (a == "--truth")
      truth = value();
    else if (a == "--top-view")
      top = value();
    else if (a == "--seed")
      seed = value();
    else if (a == "--rooms")
      rooms = value();
    else if (a == "--area")
      area = value();
    else if (a == "--victims")
      victims = value();
    else if (a == "--resolution")
      res = value();
    else if (a == "--cut")
      cut = value();
    else if (!a.empty() && a[0] == '-')
      throw std::invalid_argument("unknown option " + a);
    else
      pos.push_back(a);
  }
  if (verb == "generate") {
    if (seed.empty() || out.empty()) throw std::invalid_argument("generate needs --seed N and --out FILE");
    rc::sim::BuildingConfig cfg;
    std::size_t used = 0;
    cfg.seed = std::stoull(seed, &used);
    if (used != seed.size()) throw std::invalid_argument("--seed takes an integer");
    if (!rooms.empty()) {
      const Range r = parseRange(rooms, "--rooms");
      cfg.min_rooms = static_cast<int>(r.lo);
      cfg.max_rooms = static_cast<int>(r.hi);
    }
    if (!area.empty()) {
      const Range r = parseRange(area, "--area");
      cfg.min_floor_area_m2 = r.lo;
      cfg.max_floor_area_m2 = r.hi;
    }
    if (!victims.empty()) {
      const Range r = parseRange(victims, "--victims");
      cfg.min_victims = static_cast<int>(r.lo);
      cfg.max_victims = static_cast<int>(r.hi);
    }
    const fs::path scene_file(out);
    const std::string name = scene_file.stem().string();
    const rc::sim::Building b = rc::sim::generateBuilding(cfg, name);
    if (path.empty()) path = (scene_file.parent_path() / (name + ".path")).string();
    writeText(out, b.scene_text);
    writeText(path, b.path_text);
    if (!truth.empty()) rc::io::writeJsonFile(truth, truthJson(b));
    std::fprintf(
        stderr,
        "rc-scene: %s and %s: %zu rooms, %.1f m2, %zu victims, %zu distractors, %zu climbables, %zu waypoints\n",
        out.c_str(), path.c_str(), b.rooms.size() - 1, b.floor_area_m2, b.victims.size(), b.distractors.size(),
        b.climbables.size(), b.waypoints.size());
    if (!top.empty()) topView(out, path, top, std::stod(res), std::stod(cut));
    return 0;
  }
  if (verb == "top-view") {
    if (pos.size() != 1 || out.empty()) throw std::invalid_argument("top-view needs SCENE and --out PNG");
    topView(pos[0], path, out, std::stod(res), std::stod(cut));
    return 0;
  }
  throw std::invalid_argument("unknown command '" + verb + "' (generate, top-view)");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rc-scene: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-scene: %s\n", e.what());
    return 1;
  }
}
