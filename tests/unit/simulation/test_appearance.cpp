// Scene appearance keys: parsing (accepted and refused with file:line), the reference evaluation
// of textures, temperature fields and heat sources, victims, and the shipped scenes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <rc/simulation/appearance.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>
#include <set>
#include <string>
#include <vector>

namespace {

using Eigen::Vector3d;
using rc::sim::Hit;
using rc::sim::Scene;
using rc::sim::SceneError;
namespace fs = std::filesystem;

const std::string kScenes = RC_SCENES_DIR;
constexpr double kPi = 3.14159265358979323846;

void expectError(const std::string& text, int line, const std::string& fragment) {
  try {
    Scene::parse(text, "bad.scene");
    ADD_FAILURE() << "no SceneError for:\n" << text;
  } catch (const SceneError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.scene:" + std::to_string(line) + ":"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
        << "message '" << e.what() << "' lacks '" << fragment << "'";
  }
}

// The first hit along a ray, which must exist.
Hit hitAt(const Scene& s, const Vector3d& o, const Vector3d& d) {
  const auto h = s.cast(o, d.normalized(), 100);
  EXPECT_TRUE(h) << "no hit from " << o.transpose();
  return h.value_or(Hit{});
}

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(AppearanceParse, AcceptsEveryNewKey) {
  const Scene s = Scene::parse(
      "environment ambient 18 sky -25 ambient_light 0.4 background 0.1 0.2 0.3\n"
      "light direction 0 0 2 intensity 0.5\n"
      "light position 1 2 3\n"
      "material plain\n"
      "material chk rgb 1 1 1 texture checker rgb2 0 0 0 texture_size 0.05\n"
      "material grd texture grid rgb2 0.2 0.2 0.2 texture_size 0.5 line_width 0.02 "
      "temperature_field grid temperature 20 temperature2 30 emissivity2 0.3\n"
      "material warm temperature 30 temperature_field gradient temperature2 50 "
      "gradient_origin 0 0 1 gradient_axis 0 0 2 gradient_length 0.5\n"
      "material cells temperature 22 temperature_field checker temperature2 22 emissivity 0.1 "
      "emissivity2 0.95 texture_size 0.05\n"
      "box name wall centre 3 0 1 size 0.2 4 2 material plain\n"
      "heat_source name warmer on wall centre 2.9 0 1 temperature 45 radii 0.05 0.05 0.065\n"
      "heat_source centre 0 0 0 temperature 10 radius 0.3\n"
      "victim bob pose 1 0 0 90deg posture lying\n"
      "victim ann pose 0 2 0 0 posture sitting height 1.5 skin warm clothes chk\n",
      "ok.scene");
  const auto& env = s.environment();
  EXPECT_EQ(env.ambient_c, 18);
  ASSERT_TRUE(env.sky_c);
  EXPECT_EQ(*env.sky_c, -25);
  EXPECT_FLOAT_EQ(env.ambient_light, 0.4f);
  EXPECT_FLOAT_EQ(env.background_rgb[2], 0.3f);
  ASSERT_EQ(env.lights.size(), 2u);
  EXPECT_NEAR((env.lights[0].vector - Vector3d::UnitZ()).norm(), 0, 1e-12);  // normalised
  EXPECT_EQ(env.lights[1].kind, rc::sim::Light::Kind::Point);
  EXPECT_EQ(env.lights[1].intensity, rc::sim::Light{}.intensity);

  const auto& m = s.materials();
  const auto& plain = m[s.findMaterial("plain")];
  EXPECT_EQ(plain.texture, rc::sim::TextureKind::Solid);  // defaults = the old behaviour
  EXPECT_EQ(plain.temperature_field, rc::sim::TemperatureFieldKind::Uniform);
  EXPECT_EQ(plain.temperature2(), plain.temperature_c);
  const auto& chk = m[s.findMaterial("chk")];
  EXPECT_EQ(chk.texture, rc::sim::TextureKind::Checker);
  EXPECT_EQ(chk.texture_size_m, 0.05);
  EXPECT_EQ(chk.rgb2, Eigen::Vector3f::Zero());
  const auto& grd = m[s.findMaterial("grd")];
  EXPECT_EQ(grd.texture, rc::sim::TextureKind::Grid);
  EXPECT_EQ(grd.temperature_field, rc::sim::TemperatureFieldKind::Grid);
  EXPECT_EQ(grd.line_width_m, 0.02);
  EXPECT_EQ(grd.emissivityOdd(), 0.3);
  const auto& warm = m[s.findMaterial("warm")];
  EXPECT_EQ(warm.temperature_field, rc::sim::TemperatureFieldKind::Gradient);
  EXPECT_EQ(warm.temperature2(), 50);
  EXPECT_NEAR((warm.gradient_axis - Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_EQ(warm.gradient_length_m, 0.5);
  const auto& cells = m[s.findMaterial("cells")];
  EXPECT_EQ(cells.emissivity, 0.1);
  EXPECT_EQ(cells.emissivityOdd(), 0.95);

  ASSERT_EQ(s.heatSources().size(), 2u);
  EXPECT_EQ(s.heatSources()[0].name, "warmer");
  EXPECT_EQ(s.heatSources()[0].primitive, s.findPrimitive("wall"));
  EXPECT_EQ(s.heatSources()[0].half_width_m.z(), 0.065);
  EXPECT_EQ(s.heatSources()[1].primitive, -1);
  EXPECT_EQ(s.heatSources()[1].half_width_m, Vector3d::Constant(0.3));

  // Victims: torso, head, two legs, two upper arms, two forearms each.
  int bob = 0, ann = 0;
  for (const auto& p : s.primitives()) {
    bob += p.name.rfind("bob/", 0) == 0;
    ann += p.name.rfind("ann/", 0) == 0;
  }
  EXPECT_EQ(bob, 8);
  EXPECT_EQ(ann, 8);
  ASSERT_GE(s.findPrimitive("bob/head"), 0);
  ASSERT_GE(s.findPrimitive("bob/torso"), 0);
  // Default victim materials were created once; ann's come from the file.
  EXPECT_GE(s.findMaterial("victim_skin"), 0);
  EXPECT_EQ(s.primitives()[s.findPrimitive("ann/head")].material, s.findMaterial("warm"));
  EXPECT_EQ(s.primitives()[s.findPrimitive("ann/torso")].material, s.findMaterial("chk"));
  const auto& skin = m[s.findMaterial("victim_skin")];
  EXPECT_GE(skin.temperature_c, 30);
  EXPECT_LE(skin.temperature_c, 37);
}

TEST(AppearanceParse, RefusesBadKeysWithFileAndLine) {
  const std::string m = "material m\n";  // line 1
  expectError(m + "material a texture stripes\n", 2, "'texture' must be solid, checker");
  expectError(m + "material a texture checker texture_size 0\n", 2, "'texture_size' must be > 0");
  expectError(m + "material a texture checker rgb2 1.2 0 0\n", 2, "'rgb2' must be in [0, 1]");
  expectError(m + "material a rgb2 0.1 0.1 0.1\n", 2, "'rgb2' needs 'texture checker'");
  expectError(m + "material a texture checker rgb2 0.1 0.1\n", 2, "key 'rgb2' needs 3 numbers");
  expectError(m + "material a texture image\n", 2, "needs 'image PATH'");
  expectError(m + "material a image x.png\n", 2, "'image' needs 'texture image'");
  expectError(m + "material a texture image image /nonexistent/x.png\n", 2, "cannot read image");
  expectError(m + "material a texture checker image_face +w\n", 2, "'image_face' must be");
  expectError(m + "material a image_size 1 -1\n", 2, "'image_size' must be > 0");
  expectError(m + "material a temperature_field hot\n", 2, "'temperature_field' must be");
  expectError(m + "material a temperature_field gradient temperature2 -300\n", 2,
              "'temperature2' must be in [-273.15");
  expectError(m + "material a temperature2 30\n", 2, "'temperature2' needs");
  expectError(m + "material a emissivity2 0.5 temperature_field gradient\n", 2,
              "'emissivity2' needs");
  expectError(m + "material a temperature_field checker emissivity2 1.5\n", 2,
              "'emissivity2' must be in [0, 1]");
  expectError(m + "material a temperature_field gradient gradient_axis 0 0 0\n", 2,
              "'gradient_axis' must be non-zero");
  expectError(m + "material a temperature_field gradient gradient_length -1\n", 2,
              "'gradient_length' must be > 0");
  expectError(m + "material a gradient_origin 0 0 1\n", 2, "needs 'temperature_field gradient'");
  expectError(m + "material a texture grid texture_size 0.1 line_width 0.2\n", 2,
              "smaller than 'texture_size'");
  expectError(m + "environment ambient 20\nenvironment sky 0\n", 3, "'environment' given twice");
  expectError(m + "environment sky -300\n", 2, "'sky' must be in [-273.15");
  expectError(m + "environment fog 1\n", 2, "unknown key 'fog' for environment");
  expectError(m + "environment ambient_light -1\n", 2, "'ambient_light' must be >= 0");
  expectError(m + "light intensity 1\n", 2, "either 'position X Y Z' or 'direction X Y Z'");
  expectError(m + "light position 0 0 1 direction 0 0 1\n", 2, "either 'position");
  expectError(m + "light direction 0 0 0\n", 2, "'direction' must be non-zero");
  expectError(m + "light direction 0 0 1 intensity -2\n", 2, "'intensity' must be >= 0");
  expectError(m + "heat_source centre 0 0 0 radius 0.1\n", 2, "heat_source needs 'temperature'");
  expectError(m + "heat_source temperature 40 radius 0.1\n", 2, "heat_source needs 'centre'");
  expectError(m + "heat_source centre 0 0 0 temperature 40\n", 2, "either 'radius R' or 'radii");
  expectError(m + "heat_source centre 0 0 0 temperature 40 radius 1 radii 1 1 1\n", 2,
              "either 'radius R'");
  expectError(m + "heat_source centre 0 0 0 temperature 40 radius -0.1\n", 2,
              "'radius' must be > 0");
  expectError(m + "heat_source centre 0 0 0 temperature 40 radii 0.1 0 0.1\n", 2,
              "'radii' must be > 0");
  expectError(m + "heat_source centre 0 0 0 temperature 40 radius 0.1 on wall\n", 2,
              "unknown primitive 'wall'");
  expectError(m + "victim\n", 2, "expected 'victim NAME pose");
  expectError(m + "victim v pose 0 0 0 0\n", 2, "victim needs 'posture'");
  expectError(m + "victim v posture lying\n", 2, "victim needs 'pose'");
  expectError(m + "victim v pose 0 0 0 posture lying\n", 2, "key 'pose' needs 4 numbers");
  expectError(m + "victim v pose 0 0 0 0 posture standing\n", 2,
              "'posture' must be lying or sitting");
  expectError(m + "victim v pose 0 0 0 0 posture lying height 5\n", 2, "'height' must be in");
  expectError(m + "victim v pose 0 0 0 0 posture lying skin nope\n", 2, "unknown material 'nope'");
  expectError(m + "victim v pose 0 0 0 0 posture lying\nvictim v pose 5 0 0 0 posture sitting\n", 3,
              "victim 'v' defined twice");
  expectError(m + "victim v pose 0 0 0 0 posture lying shoes red\n", 2, "unknown key 'shoes'");
}

TEST(AppearanceParse, ImageTexturesLoadFromTheSceneFolder) {
  const fs::path dir = fs::temp_directory_path() / ("rc_tex_" + std::to_string(::getpid()));
  fs::create_directories(dir / "tex");
  // 2 x 2 image: red, green / blue, white (BGR bytes).
  const std::uint8_t bgr[12] = {0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255};
  ASSERT_TRUE(rc::sim::writeBgrImage((dir / "tex" / "a.png").string(), 2, 2, bgr));
  {
    std::FILE* f = std::fopen((dir / "t.scene").c_str(), "w");
    std::fputs(
        "material p texture image image tex/a.png image_size 0.4 0.2 image_face -x\n"
        "box name poster centre 2 0 1 size 0.01 1 1 material p\n",
        f);
    std::fclose(f);
  }
  const Scene s = Scene::load((dir / "t.scene").string());
  const auto& mat = s.materials()[0];
  ASSERT_TRUE(mat.image);
  EXPECT_EQ(mat.image->width, 2);
  EXPECT_EQ(mat.image_face, 0);
  EXPECT_EQ(mat.image_path, "tex/a.png");
  // Texel colours are decoded from sRGB to linear: 255 -> 1, 0 -> 0.
  EXPECT_NEAR((mat.image->sample(0.25, 0.25) - Eigen::Vector3f(1, 0, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR((mat.image->sample(0.75, 0.75) - Eigen::Vector3f(1, 1, 1)).norm(), 0, 1e-6);
  // On the -x face (seen from x < 2: u = -y to the right, v = z up), the 0.4 x 0.2 m image is
  // centred: its top-left texel (red) is at y in (0, 0.2), z in (1.0, 1.1).
  const auto at = [&](double y, double z) {
    return rc::sim::appearanceAt(s, hitAt(s, {0, y, z}, {1, 0, 0})).albedo;
  };
  EXPECT_NEAR((at(0.1, 1.05) - Eigen::Vector3f(1, 0, 0)).norm(), 0, 1e-5);
  EXPECT_NEAR((at(-0.1, 1.05) - Eigen::Vector3f(0, 1, 0)).norm(), 0, 1e-5);
  EXPECT_NEAR((at(0.1, 0.95) - Eigen::Vector3f(0, 0, 1)).norm(), 0, 1e-5);
  EXPECT_NEAR((at(-0.1, 0.95) - Eigen::Vector3f(1, 1, 1)).norm(), 0, 1e-5);
  EXPECT_NEAR((at(0.3, 1.0) - mat.rgb).norm(), 0, 1e-6);  // outside the image: the base colour
  // The other faces carry no image.
  const auto back = rc::sim::appearanceAt(s, hitAt(s, {4, 0.1, 1.05}, {-1, 0, 0}));
  EXPECT_EQ(back.where.part, 1);
  EXPECT_NEAR((back.albedo - mat.rgb).norm(), 0, 1e-6);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Reference evaluation

TEST(Appearance, BoxFaceCheckerStartsAtTheFaceCorner) {
  const Scene s = Scene::parse(
      "material c rgb 1 1 1 texture checker rgb2 0 0 0 texture_size 0.1\n"
      "box name b centre 0 0 0 size 0.3 0.4 0.5 yaw 30deg material c\n",
      "t");
  const Eigen::Matrix3d R = rc::geometry::Rz(30 * kPi / 180);
  // The -y face (outward normal R * -y): u along R * x from x = -0.15, v along z from z = -0.25.
  const Vector3d n = -R.col(1), eu = R.col(0), ev = R.col(2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 5; ++j) {
      const Vector3d p = 0.5 * n + (-0.15 + 0.1 * i + 0.05) * eu + (-0.25 + 0.1 * j + 0.05) * ev;
      const auto a = rc::sim::appearanceAt(s, hitAt(s, p, -n));
      EXPECT_EQ(a.where.part, 2);
      EXPECT_NEAR(a.where.uv.x(), 0.1 * i + 0.05, 1e-9);
      EXPECT_NEAR(a.where.uv.y(), 0.1 * j + 0.05, 1e-9);
      EXPECT_NEAR(a.where.part_size.x(), 0.3, 1e-12);
      EXPECT_NEAR(a.where.part_size.y(), 0.5, 1e-12);
      EXPECT_FLOAT_EQ(a.albedo.x(), (i + j) % 2 ? 0.0f : 1.0f) << i << " " << j;
    }
}

TEST(Appearance, PlaneParameterisationIsHorizontalAndUpOnWalls) {
  const Scene s = Scene::parse(
      "material c rgb 1 1 1 texture checker rgb2 0 0 0 texture_size 1\n"
      "plane name wall point 5 0 0 normal -1 0 0 material c\n"
      "plane name floor point 0 0 -2 normal 0 0 1 material c\n",
      "t");
  auto a = rc::sim::appearanceAt(s, hitAt(s, {0, 0.5, 0.25}, {1, 0, 0}));
  EXPECT_NEAR(a.where.uv.x(), -0.5, 1e-12);  // u = -y: to the right seen from the room
  EXPECT_NEAR(a.where.uv.y(), 0.25, 1e-12);  // v = z
  a = rc::sim::appearanceAt(s, hitAt(s, {1.5, 0.25, 0}, {0, 0, -1}));
  EXPECT_NEAR(a.where.uv.x(), 1.5, 1e-12);  // floor: u = x, v = y
  EXPECT_NEAR(a.where.uv.y(), 0.25, 1e-12);
  EXPECT_FLOAT_EQ(a.albedo.x(), 0.0f);  // cell (1, 0): odd
}

TEST(Appearance, GradientCheckerAndHeatSourceTemperatures) {
  const Scene s = Scene::parse(
      "material rad temperature 38 temperature_field gradient temperature2 48 "
      "gradient_origin 0 0 0.15 gradient_axis 0 0 1 gradient_length 0.6\n"
      "material board temperature 22 temperature_field checker temperature2 30 emissivity 0.1 "
      "emissivity2 0.95 texture_size 0.05\n"
      "material wall temperature 20\n"
      "box name r centre 0 0 0.45 size 1.2 0.1 0.6 material rad\n"
      "box name b centre 0 3 0.5 size 0.3 0.005 0.4 material board\n"
      "box name w centre 0 -3 1 size 4 0.2 2 material wall\n"
      "heat_source on w centre 0.5 -2.9 1.0 temperature 45 radii 0.05 0.05 0.065\n",
      "t");
  auto t = [&](const Vector3d& o, const Vector3d& d) {
    return rc::sim::appearanceAt(s, hitAt(s, o, d));
  };
  // Gradient: 38 at z = 0.15, 48 at 0.75, linear between.
  EXPECT_NEAR(t({0, -1, 0.18}, {0, 1, 0}).temperature_c, 38.5, 1e-9);
  EXPECT_NEAR(t({0, -1, 0.45}, {0, 1, 0}).temperature_c, 43, 1e-9);
  EXPECT_NEAR(t({0, -1, 0.6}, {0, 1, 0}).temperature_c, 45.5, 1e-9);
  // Checker: even cells 22 degC / eps 0.1, odd cells 30 / 0.95 (front face -y: u = x + 0.15).
  const auto even = t({-0.125, 2, 0.325}, {0, 1, 0}), odd = t({-0.075, 2, 0.325}, {0, 1, 0});
  EXPECT_EQ(even.temperature_c, 22);
  EXPECT_EQ(even.emissivity, 0.1);
  EXPECT_EQ(odd.temperature_c, 30);
  EXPECT_EQ(odd.emissivity, 0.95);
  // Heat source: the peak at the centre, half the rise at a half width, nothing far away.
  EXPECT_NEAR(t({0.5, 0, 1.0}, {0, -1, 0}).temperature_c, 45, 1e-9);
  EXPECT_NEAR(t({0.55, 0, 1.0}, {0, -1, 0}).temperature_c, 32.5, 1e-9);
  EXPECT_NEAR(t({0.5, 0, 1.065}, {0, -1, 0}).temperature_c, 32.5, 1e-9);
  EXPECT_NEAR(t({1.5, 0, 1.0}, {0, -1, 0}).temperature_c, 20, 1e-9);
  // ... and only on its primitive.
  EXPECT_NEAR(t({0, 0, 0.45}, {0, 1, 0}).temperature_c, 43, 1e-9);
}

TEST(Appearance, VictimsAreHumanSized) {
  const Scene s = Scene::parse(
      "material floor\n"
      "victim lie pose 0 0 0 0 posture lying\n"
      "victim sit pose 5 0 0 90deg posture sitting\n"
      "victim kid pose 10 0 0 0 posture lying height 1.2\n",
      "t");
  auto extent = [&](const std::string& who) {
    rc::sim::Aabb box;
    const Scene one = Scene::build("x", s.materials(), [&] {
      std::vector<rc::sim::Primitive> v;
      for (const auto& p : s.primitives())
        if (p.name.rfind(who + "/", 0) == 0) v.push_back(p);
      return v;
    }());
    return one.bounds();
  };
  const auto lie = extent("lie"), sit = extent("sit"), kid = extent("kid");
  // Lying along +x: ~1.7 m long, ~0.55 m wide (arms), ~0.22 m high, resting on the floor.
  EXPECT_NEAR(lie.max.x() - lie.min.x(), 1.71, 0.02);
  EXPECT_NEAR(lie.max.z() - lie.min.z(), 0.22, 0.01);
  EXPECT_NEAR(lie.min.z(), 0.0, 0.01);
  EXPECT_GT(lie.max.y() - lie.min.y(), 0.45);
  // Sitting, turned to +y: legs along +y, head at ~0.87 m.
  EXPECT_NEAR(sit.max.z(), 0.87, 0.01);
  EXPECT_GT(sit.max.y() - sit.min.y(), 1.0);
  EXPECT_LT(sit.max.x() - sit.min.x(), 0.6);
  EXPECT_NEAR(kid.max.x() - kid.min.x(), 1.71 * 1.2 / 1.7, 0.02);
  // Surfaces at body temperature (30-37 degC).
  for (const auto& p : s.primitives()) {
    const double t = s.materials()[p.material].temperature_c;
    if (!p.name.empty()) {
      EXPECT_GE(t, 30);
      EXPECT_LE(t, 37);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Shipped scenes

TEST(ShippedScenes, EveryFileLoads) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(kScenes)) {
    if (entry.path().extension() != ".scene") continue;
    try {
      const Scene s = Scene::load(entry.path().string());
      EXPECT_EQ(s.name(), entry.path().stem().string());
      EXPECT_FALSE(s.primitives().empty());
      names.insert(s.name());
      // Each says in its header what it reproduces and where the robot goes.
      std::FILE* f = std::fopen(entry.path().c_str(), "r");
      char first[256] = {};
      ASSERT_TRUE(std::fgets(first, sizeof first, f));
      std::fclose(f);
      EXPECT_EQ(first[0], '#') << entry.path();
    } catch (const SceneError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  for (const char* n :
       {"lab-room", "test-box", "board", "wide-area", "corridor", "novelty-empty", "novelty-box"})
    EXPECT_EQ(names.count(n), 1u) << n;
}

TEST(ShippedScenes, BoardIsTheCalibrationBoardBesideThePathAndABlockOnIt) {
  const Scene s = Scene::load(kScenes + "/board.scene");
  ASSERT_TRUE(s.environment().sky_c);
  EXPECT_LT(*s.environment().sky_c, s.environment().ambient_c - 20);
  const auto& board = std::get<rc::sim::Box>(s.primitives()[s.findPrimitive("board")].shape);
  EXPECT_NEAR(board.size.x(), 0.300, 1e-12);
  EXPECT_NEAR(board.size.z(), 0.400, 1e-12);
  EXPECT_NEAR(board.centre.y(), 1.2, 1e-12);  // from the path y = 0
  // 6 x 8 cells of 50 mm alternating aluminium (eps 0.1) and tape (eps 0.95) on the front face.
  const Vector3d n = -board.R_world_box.col(1), eu = board.R_world_box.col(0),
                 ev = board.R_world_box.col(2);
  EXPECT_GT(n.z(), 0.5);   // facing the sky
  EXPECT_LT(n.y(), -0.5);  // and the path
  int alu = 0, tape = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 8; ++j) {
      const Vector3d p =
          board.centre + 0.05 * n + (-0.125 + 0.05 * i) * eu + (-0.175 + 0.05 * j) * ev;
      const auto a = rc::sim::appearanceAt(s, hitAt(s, p, -n));
      ASSERT_EQ(s.primitives()[hitAt(s, p, -n).primitive].name, "board");
      const bool odd = (i + j) % 2;
      EXPECT_EQ(a.emissivity, odd ? 0.95 : 0.10) << i << " " << j;
      (odd ? tape : alu)++;
    }
  EXPECT_EQ(alu, 24);
  EXPECT_EQ(tape, 24);
  // The concrete block across the path, 0.15 m high.
  const auto top = s.cast({3.0, 0, 1.0}, {0, 0, -1}, 5);
  ASSERT_TRUE(top);
  EXPECT_EQ(s.primitives()[top->primitive].name, "block");
  EXPECT_NEAR(top->point.z(), 0.15, 1e-12);
}

TEST(ShippedScenes, WideAreaHasThreeRoomsACorridorAndThreeVictims) {
  const Scene s = Scene::load(kScenes + "/wide-area.scene");
  // Straight corridor: from its west end to its east wall, 24 m.
  EXPECT_NEAR(hitAt(s, {0.5, 0, 1.0}, {1, 0, 0}).point.x(), 24.0, 1e-9);
  // The doors open into the rooms: rays from the corridor reach the rooms' far walls.
  EXPECT_GT(hitAt(s, {5, 0, 1.0}, {0, 1, 0}).point.y(), 6.1);
  EXPECT_LT(hitAt(s, {13, 0, 1.0}, {0, -1, 0}).point.y(), -6.1);  // over the generator
  EXPECT_GT(hitAt(s, {21, 0, 1.8}, {0, 1, 0}).point.y(), 6.1);
  // Three victims of 8 parts, at body temperature, in three different places.
  std::set<std::string> where;
  for (const char* v : {"v1", "v2", "v3"}) {
    const int torso = s.findPrimitive(std::string(v) + "/torso");
    ASSERT_GE(torso, 0) << v;
    const auto& b = std::get<rc::sim::Box>(s.primitives()[torso].shape);
    const double x = b.centre.x(), y = b.centre.y();
    where.insert(std::abs(y) < 1 ? "corridor" : x < 8.2 ? "A" : x < 16.2 ? "B" : "C");
    const double t = s.materials()[s.primitives()[torso].material].temperature_c;
    EXPECT_GE(t, 30);
    EXPECT_LE(t, 37);
  }
  EXPECT_EQ(where.size(), 3u);
}

TEST(ShippedScenes, CorridorIsLongBareAndHasOneBodyWarmer) {
  const Scene s = Scene::load(kScenes + "/corridor.scene");
  EXPECT_GE(hitAt(s, {0.5, 0, 1.0}, {1, 0, 0}).distance, 20.0);
  EXPECT_NEAR(hitAt(s, {5, 0, 1}, {0, 1, 0}).distance + hitAt(s, {5, 0, 1}, {0, -1, 0}).distance,
              2.0, 1e-9);
  ASSERT_EQ(s.heatSources().size(), 1u);
  const auto& w = s.heatSources()[0];
  EXPECT_GE(w.temperature_c, 40);
  EXPECT_LE(w.temperature_c, 50);
  const auto a = rc::sim::appearanceAt(s, hitAt(s, {w.centre.x(), 0, w.centre.z()}, {0, 1, 0}));
  EXPECT_NEAR(a.temperature_c, w.temperature_c, 1e-6);  // on the wall
  // 10 x 13 cm: half rise at 5 cm along the wall and 6.5 cm vertically.
  const double rise = w.temperature_c - 20;
  EXPECT_NEAR(rc::sim::appearanceAt(s, hitAt(s, {w.centre.x() + 0.05, 0, w.centre.z()}, {0, 1, 0}))
                  .temperature_c,
              20 + rise / 2, 1e-6);
  EXPECT_NEAR(rc::sim::appearanceAt(s, hitAt(s, {w.centre.x(), 0, w.centre.z() + 0.065}, {0, 1, 0}))
                  .temperature_c,
              20 + rise / 2, 1e-6);
}

TEST(ShippedScenes, NoveltyBoxIsTheEmptyRoomPlusOneBox) {
  const Scene a = Scene::load(kScenes + "/novelty-empty.scene");
  const Scene b = Scene::load(kScenes + "/novelty-box.scene");
  ASSERT_EQ(b.primitives().size(), a.primitives().size() + 1);
  for (std::size_t i = 0; i < a.primitives().size(); ++i) {
    EXPECT_EQ(a.primitives()[i].name, b.primitives()[i].name);
    const auto* ba = std::get_if<rc::sim::Box>(&a.primitives()[i].shape);
    const auto* bb = std::get_if<rc::sim::Box>(&b.primitives()[i].shape);
    ASSERT_TRUE(ba && bb);
    EXPECT_EQ(ba->centre, bb->centre);
    EXPECT_EQ(ba->size, bb->size);
  }
  const auto& box = std::get<rc::sim::Box>(b.primitives().back().shape);
  EXPECT_EQ(b.primitives().back().name, "novel_box");
  EXPECT_NEAR(box.size.x() * box.size.y() * box.size.z(), 0.5 * 0.4 * 0.3, 1e-12);
  EXPECT_NEAR(box.centre.z() - box.size.z() / 2, 0.0, 1e-12);  // on the floor
  // The empty room is closed: every horizontal ray from the robot's stops hits something.
  for (const Vector3d& o :
       {Vector3d(-1.5, -1, 0.5), Vector3d(0, -1, 0.5), Vector3d(1.0, -1.4, 0.5)})
    for (int k = 0; k < 360; ++k)
      EXPECT_TRUE(a.cast(
          o, Vector3d(std::cos(k * kPi / 180), std::sin(k * kPi / 180), 0.3).normalized(), 50));
}

TEST(ShippedScenes, LabRoomHasTexturesAndWarmThings) {
  const Scene s = Scene::load(kScenes + "/lab-room.scene");
  EXPECT_EQ(s.materials()[s.findMaterial("floor")].texture, rc::sim::TextureKind::Checker);
  EXPECT_EQ(s.materials()[s.findMaterial("poster")].texture, rc::sim::TextureKind::Checker);
  EXPECT_GE(s.findPrimitive("poster"), 0);
  // The radiator is hotter at the top; the PC has a warm vent.
  const auto low = rc::sim::appearanceAt(s, hitAt(s, {2.5, 2, 0.2}, {0, 1, 0}));
  const auto high = rc::sim::appearanceAt(s, hitAt(s, {2.5, 2, 0.7}, {0, 1, 0}));
  EXPECT_GT(high.temperature_c, low.temperature_c + 5);
  EXPECT_GT(low.temperature_c, 35);
  ASSERT_EQ(s.heatSources().size(), 1u);
  EXPECT_EQ(s.heatSources()[0].primitive, s.findPrimitive("pc"));
}

}  // namespace
