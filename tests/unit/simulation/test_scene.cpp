// Scenes: parser, ray casts against closed forms, BVH against brute force, distances.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/scene.hpp>
#include <string>

namespace {

using Eigen::Vector3d;
using rc::sim::Scene;
using rc::sim::SceneError;

constexpr double kPi = 3.14159265358979323846;
// Intersections are closed forms evaluated in double: 1e-12 m leaves room for a few roundings
// at metre scale and still catches any formula error.
constexpr double kTol = 1e-12;

const std::string kScenes = RC_SCENES_DIR;

Scene sceneOf(const std::string& body) {
  return Scene::parse(
      "material m rgb 0.5 0.5 0.5 reflectivity 0.5\n"
      "material n rgb 0.1 0.2 0.3 reflectivity 0.9 temperature 35\n" +
          body,
      "inline");
}

// Expects parse to throw SceneError at `line` with `fragment` in the message.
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

// ---------------------------------------------------------------------------------------------
// Parser

TEST(SceneParse, ValidFileGivesExpectedPrimitives) {
  const std::string text =
      "# comment line\r\n"
      "scene demo\n"
      "version 1\n"
      "\n"
      "material red rgb 1 0 0 temperature 25.5 emissivity 0.9 reflectivity 0.7  # trailing\n"
      "material grey\n"
      "plane point 0 0 0 normal 0 0 2 material grey name floor\n"
      "box centre 1 2 3 size 0.5 0.6 0.7 yaw 90deg material red name crate\n"
      "box center 0 0 1 size 1 1 1 rpy 0.1 0.2 0.3 material red\n"
      "cylinder base 0 0 0 radius 0.2 height 2 axis 0 3 0 material grey\n"
      "sphere centre 1 1 1 radius 0.25 material \"red\"\n"
      "mesh material grey pose 1 0 0 0 0 90deg scale 2\n"
      "  v 0 0 0\n  v 1 0 0\n  v 1 1 0\n  v 0 1 0\n"
      "  f 1 2 3 4\n"
      "end\n";
  const Scene s = Scene::parse(text, "demo.scene");
  EXPECT_EQ(s.name(), "demo");
  ASSERT_EQ(s.materials().size(), 2u);
  const auto& red = s.materials()[0];
  EXPECT_EQ(red.name, "red");
  EXPECT_FLOAT_EQ(red.rgb[0], 1.0f);
  EXPECT_FLOAT_EQ(red.rgb[1], 0.0f);
  EXPECT_DOUBLE_EQ(red.temperature_c, 25.5);
  EXPECT_DOUBLE_EQ(red.emissivity, 0.9);
  EXPECT_DOUBLE_EQ(red.reflectivity, 0.7);
  const auto& grey = s.materials()[1];  // defaults
  EXPECT_DOUBLE_EQ(grey.temperature_c, 20.0);
  EXPECT_DOUBLE_EQ(grey.reflectivity, 0.5);

  ASSERT_EQ(s.primitives().size(), 6u);
  const auto& p0 = s.primitives()[0];
  EXPECT_EQ(p0.name, "floor");
  EXPECT_EQ(p0.material, 1);
  EXPECT_EQ(p0.line, 7);
  EXPECT_TRUE((std::get<rc::sim::Plane>(p0.shape).normal - Vector3d::UnitZ()).norm() < kTol);

  const auto& crate = std::get<rc::sim::Box>(s.primitives()[1].shape);
  EXPECT_EQ(s.findPrimitive("crate"), 1);
  EXPECT_TRUE((crate.centre - Vector3d(1, 2, 3)).norm() < kTol);
  EXPECT_TRUE((crate.size - Vector3d(0.5, 0.6, 0.7)).norm() < kTol);
  EXPECT_TRUE((crate.R_world_box * Vector3d::UnitX() - Vector3d::UnitY()).norm() < 1e-12);

  const auto& b2 = std::get<rc::sim::Box>(s.primitives()[2].shape);
  EXPECT_TRUE(
      b2.R_world_box.isApprox(rc::geometry::fromXyzRpy(0, 0, 0, 0.1, 0.2, 0.3).linear(), 1e-12));

  const auto& cyl = std::get<rc::sim::Cylinder>(s.primitives()[3].shape);
  EXPECT_TRUE((cyl.axis - Vector3d::UnitY()).norm() < kTol);  // normalised
  EXPECT_DOUBLE_EQ(cyl.radius, 0.2);

  EXPECT_EQ(s.primitives()[4].material, 0);

  const auto& mesh = std::get<rc::sim::Mesh>(s.primitives()[5].shape);
  ASSERT_EQ(mesh.triangles.size(), 2u);  // the quad as a fan
  // Vertex (1, 0, 0) scaled by 2, turned by 90 deg about z, shifted by x + 1: (1, 2, 0).
  EXPECT_TRUE((mesh.vertices[1] - Vector3d(1, 2, 0)).norm() < 1e-12);
  EXPECT_EQ(s.primitives()[5].line, 12);
}

TEST(SceneParse, NameDefaultsToLabelOrFileStem) {
  EXPECT_EQ(Scene::parse("material m\n", "given").name(), "given");
  EXPECT_EQ(Scene::load(kScenes + "/test-box.scene").name(), "test-box");
}

TEST(SceneParse, EachErrorNamesItsLine) {
  const std::string m = "material m\n";  // line 1
  expectError(m + "wall centre 0 0 0\n", 2, "unknown keyword 'wall'");
  expectError(m + "box centre 0 0 size 1 1 1 material m\n", 2, "'centre' needs 3 numbers");
  expectError(m + "box centre 0 0 0 size 1 1\n", 2, "'size' needs 3 numbers, got 2");
  expectError(m + "box centre 0 0 0 size 1 -1 1 material m\n", 2, "'size' must be > 0");
  expectError(m + "sphere centre 0 nan 0 radius 1 material m\n", 2, "'nan' is not a finite number");
  expectError(m + "sphere centre 0 0 0 radius inf material m\n", 2, "not a finite number");
  expectError(m + "sphere centre 0 0 0 radius 1x material m\n", 2, "'1x' is not a finite number");
  expectError(m + "\n\nsphere centre 0 0 0 radius 1 material wood\n", 4, "unknown material 'wood'");
  expectError(m + "sphere centre 0 0 0 radius 1\n", 2, "sphere needs 'material'");
  expectError(m + "sphere centre 0 0 0 material m\n", 2, "sphere needs 'radius'");
  expectError(m + "sphere centre 0 0 0 radius 1 colour red material m\n", 2,
              "unknown key 'colour'");
  expectError(m + "sphere radius 1 radius 2 centre 0 0 0 material m\n", 2, "given twice");
  expectError(m + "material m\n", 2, "defined twice");
  expectError(m + "material k rgb 2 0 0\n", 2, "'rgb' must be in [0, 1]");
  expectError(m + "material k reflectivity -0.1\n", 2, "'reflectivity' must be in [0, 1]");
  expectError(m + "material k temperature -300\n", 2, "temperature");
  expectError(m + "plane point 0 0 0 normal 0 0 0 material m\n", 2, "'normal' must be non-zero");
  expectError(m + "cylinder base 0 0 0 radius 1 height 0 material m\n", 2, "'height' must be > 0");
  expectError(m + "box centre 0 0 0 size 1 1 1 yaw 1 rpy 0 0 1 material m\n", 2,
              "either 'yaw' or 'rpy'");
  expectError(m + "box centre 0 0 0 size 1 1 1 material \"m\n", 2, "unterminated");
  expectError(m + "box centre 0 0 1e7 size 1 1 1 material m\n", 2, "1e6");
  expectError("version 2\n", 1, "unsupported scene format version");
  expectError(m + "scene a\nscene b\n", 3, "'scene' given twice");
  expectError(m + "v 0 0 0\n", 2, "outside a mesh block");
  // Truncated files: a statement cut short, and a mesh block without its end.
  expectError(m + "box centre 0 0 0 size 1 1", 2, "'size' needs 3 numbers");
  expectError(m + "mesh material m\n v 0 0 0\n v 1 0 0\n v 0 1 0\n f 1 2 3\n", 6,
              "not closed by 'end'");
  expectError(m + "mesh material m\n v 0 0 0\n f 1 2 3\nend\n", 4, "out of range 1..1");
  expectError(m + "mesh material m\n v 0 0 0\n box centre 0 0 0\nend\n", 4,
              "inside the mesh block");
  expectError(m + "mesh material m\nend\n", 2, "no triangles");
  expectError(m + "mesh file missing.obj material m\n", 2, "cannot read mesh file");
}

TEST(SceneParse, MissingFileThrows) {
  EXPECT_THROW(Scene::load("/nonexistent/x.scene"), SceneError);
  EXPECT_THROW(Scene::load(kScenes), SceneError);  // a directory
}

TEST(SceneParse, MeshFilesObjAndPly) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rc_sim_mesh_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "quad.obj")
        << "# a unit quad at z = 1\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
           "vn 0 0 1\nf 1//1 2//1 3//1 -1//1\n";
    std::ofstream(dir / "tri.ply") << "ply\nformat ascii 1.0\ncomment test\nelement vertex 3\n"
                                      "property float x\nproperty float y\nproperty float z\n"
                                      "property uchar red\nelement face 1\n"
                                      "property list uchar int vertex_indices\nend_header\n"
                                      "0 0 2 255\n1 0 2 0\n0 1 2 0\n3 0 1 2\n";
    std::ofstream(dir / "cut.ply")
        << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
           "property float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n0 0 2\n1 0 2\n";
    std::ofstream(dir / "room.scene") << "material m\nmesh file quad.obj material m name q\n"
                                         "mesh file \"tri.ply\" material m pose 0 0 1 0 0 0\n";
    std::ofstream(dir / "cut.scene") << "material m\n\nmesh file cut.ply material m\n";
  }
  const Scene s = Scene::load((dir / "room.scene").string());
  ASSERT_EQ(s.primitives().size(), 2u);
  EXPECT_EQ(std::get<rc::sim::Mesh>(s.primitives()[0].shape).triangles.size(), 2u);
  EXPECT_EQ(std::get<rc::sim::Mesh>(s.primitives()[1].shape).triangles.size(), 1u);
  auto hit = s.cast(Vector3d(0.2, 0.2, 0), Vector3d::UnitZ(), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.0, kTol);
  EXPECT_EQ(hit->primitive, 0);
  hit = s.cast(Vector3d(0.2, 0.2, 1.5), Vector3d::UnitZ(), 10);  // PLY triangle at z = 2 + 1
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.5, kTol);
  EXPECT_EQ(hit->primitive, 1);
  try {
    Scene::load((dir / "cut.scene").string());
    ADD_FAILURE() << "truncated PLY accepted";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("truncated PLY"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// Mutated copies of a real scene either parse or throw SceneError; nothing else may happen.
TEST(SceneParse, GarbageNeverCrashes) {
  std::ifstream in(kScenes + "/lab-room.scene");
  const std::string base((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(base.size(), 1000u);
  std::mt19937 rng(7);
  const std::string alphabet = "0123456789 .-+e#\"\nabcdxyzmnan\t\r";
  int errors = 0, ok = 0;
  for (int iter = 0; iter < 600; ++iter) {
    std::string t = base;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % t.size();
      switch (rng() % 4) {
        case 0:
          t[pos] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          t.erase(pos, 1 + rng() % 20);
          break;
        case 2:
          t.insert(pos, 1, static_cast<char>(rng() % 256));
          break;
        default:
          t.resize(pos);
          break;  // truncation
      }
      if (t.empty()) t = "x";
    }
    try {
      Scene::parse(t, "fuzz");
      ++ok;
    } catch (const SceneError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 100);  // the mutations do break things...
  EXPECT_GT(ok, 0);        // ...and some survive (comments, whitespace)
}

// ---------------------------------------------------------------------------------------------
// Ray casts against closed forms

TEST(SceneCast, PlaneAtKnownDistanceAndAngle) {
  const Vector3d n = Vector3d(1, 2, 3).normalized();
  const double h = 2.5;  // plane n·x = h
  const Vector3d p = h * n;
  const Scene s = sceneOf("plane point " + std::to_string(p.x()) + " " + std::to_string(p.y()) +
                          " " + std::to_string(p.z()) + " normal 1 2 3 material m\n");
  // std::to_string rounds the point to 1e-6: use the plane as parsed.
  const auto& pl = std::get<rc::sim::Plane>(s.primitives()[0].shape);
  const double h_parsed = pl.normal.dot(pl.point);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g;
  int hits = 0;
  for (int i = 0; i < 200; ++i) {
    const Vector3d d = Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double cosang = n.dot(d);
    const auto hit = s.cast(Vector3d::Zero(), d, 1e3);
    if (cosang <= 0) {
      EXPECT_FALSE(hit);
      continue;
    }
    if (h_parsed / cosang > 1e3) continue;
    ASSERT_TRUE(hit);
    ++hits;
    EXPECT_NEAR(hit->distance, h_parsed / cosang, 1e-9 * hit->distance);
    EXPECT_NEAR(hit->normal.dot(-n), 1.0, 1e-12);  // faces the ray
    EXPECT_NEAR(n.dot(hit->point), h_parsed, 1e-9);
  }
  EXPECT_GT(hits, 50);
}

TEST(SceneCast, BoxFromInsideAndOutside) {
  // Box centre (1, 2, 3), size (2, 4, 6), turned 30 deg about z.
  const Scene s = sceneOf("box centre 1 2 3 size 2 4 6 yaw 30deg material m\n");
  const Eigen::Matrix3d R = rc::geometry::Rz(kPi / 6);
  const Vector3d c(1, 2, 3), half(1, 2, 3);
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      const Vector3d dir = sign * R.col(axis);
      // Inside, from the centre: the face at half-size.
      auto hit = s.cast(c, dir, 100);
      ASSERT_TRUE(hit);
      EXPECT_NEAR(hit->distance, half[axis], kTol);
      EXPECT_NEAR(hit->normal.dot(-dir), 1.0, 1e-12);
      // Outside, 10 m away, looking back at the centre.
      hit = s.cast(c + 10 * dir, -dir, 100);
      ASSERT_TRUE(hit);
      EXPECT_NEAR(hit->distance, 10 - half[axis], 1e-12);
      EXPECT_NEAR(hit->normal.dot(dir), 1.0, 1e-12);
      // Inside, off centre: distance changes by the offset along the axis.
      hit = s.cast(c + 0.25 * R.col(axis) + 0.1 * R.col((axis + 1) % 3), dir, 100);
      ASSERT_TRUE(hit);
      EXPECT_NEAR(hit->distance, half[axis] - 0.25 * sign, 1e-12);
    }
  }
  // Oblique from outside onto the x face of an axis-aligned box [0,1]^3: from (-1, 0.5, 0.5) at
  // 20 deg in the xy plane, the ray enters the x = 0 face at t = 1 / cos(20 deg).
  const Scene a = sceneOf("box centre 0.5 0.5 0.5 size 1 1 1 material m\n");
  const double ang = 20 * kPi / 180;
  const auto hit = a.cast(Vector3d(-1, 0.5, 0.5), Vector3d(std::cos(ang), std::sin(ang), 0), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1 / std::cos(ang), kTol);
  EXPECT_NEAR(hit->normal.x(), -1.0, kTol);
  // A ray passing beside the box misses.
  EXPECT_FALSE(a.cast(Vector3d(-1, 1.2, 0.5), Vector3d::UnitX(), 10));
}

TEST(SceneCast, SphereQuadraticClosedForm) {
  const Vector3d c(0.3, -0.4, 1.2);
  const double r = 0.7;
  const Scene s = sceneOf("sphere centre 0.3 -0.4 1.2 radius 0.7 material m\n");
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g;
  int outside = 0, inside = 0, misses = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vector3d o = c + Vector3d(g(rng), g(rng), g(rng));
    const Vector3d d = (c + 0.6 * Vector3d(g(rng), g(rng), g(rng)) - o).normalized();
    const Vector3d oc = o - c;
    const double b = oc.dot(d), cc = oc.squaredNorm() - r * r, disc = b * b - cc;
    const auto hit = s.cast(o, d, 100);
    if (disc < 0 || (cc > 0 && b > 0)) {  // no real root, or sphere behind the origin
      EXPECT_FALSE(hit);
      ++misses;
      continue;
    }
    const double t = cc > 0 ? -b - std::sqrt(disc) : -b + std::sqrt(disc);
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, t, 1e-12);
    EXPECT_NEAR((hit->point - c).norm(), r, 1e-12);
    EXPECT_LE(hit->normal.dot(d), 0.0);
    (cc > 0 ? outside : inside)++;
  }
  EXPECT_GT(outside, 50);
  EXPECT_GT(inside, 50);
  EXPECT_GT(misses, 20);
}

TEST(SceneCast, CylinderSideAndCaps) {
  const Scene s = sceneOf("cylinder base 0 0 0 radius 0.5 height 2 material m\n");
  auto hit = s.cast(Vector3d(3, 0, 1), -Vector3d::UnitX(), 10);  // side, from outside
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 2.5, kTol);
  EXPECT_NEAR(hit->normal.x(), 1.0, kTol);
  // Oblique onto the side: from (2, 1, 1) towards -x the side is at x = sqrt(r^2 - 1) -> misses;
  // from (2, 0.3, 1): x = sqrt(0.25 - 0.09) = 0.4, t = 1.6.
  EXPECT_FALSE(s.cast(Vector3d(2, 1, 1), -Vector3d::UnitX(), 10));
  hit = s.cast(Vector3d(2, 0.3, 1), -Vector3d::UnitX(), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.6, kTol);
  EXPECT_NEAR(hit->normal.dot(Vector3d(0.8, 0.6, 0)), 1.0, 1e-12);
  hit = s.cast(Vector3d(0.2, 0.1, 5), -Vector3d::UnitZ(), 10);  // top cap
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 3.0, kTol);
  EXPECT_NEAR(hit->normal.z(), 1.0, kTol);
  hit = s.cast(Vector3d(0.2, 0.1, -1), Vector3d::UnitZ(), 10);  // bottom cap
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.0, kTol);
  EXPECT_NEAR(hit->normal.z(), -1.0, kTol);
  hit = s.cast(Vector3d(0, 0, 1), Vector3d::UnitY(), 10);  // inside to the side
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 0.5, kTol);
  hit = s.cast(Vector3d(0.1, 0, 1.5), Vector3d::UnitZ(), 10);  // inside to a cap
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 0.5, kTol);
  EXPECT_FALSE(s.cast(Vector3d(3, 0, 2.1), -Vector3d::UnitX(), 10));  // above the top
  // Diagonal through the rim region: from (2, 0, 3) at 45 deg down towards -x: reaches the
  // top cap plane z = 2 at x = 1 (outside the radius), then the side x = 0.5 at z = 1.5.
  hit = s.cast(Vector3d(2, 0, 3), Vector3d(-1, 0, -1).normalized(), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.5 * std::sqrt(2.0), 1e-12);

  // A tilted cylinder: axis (1, 1, 0)/sqrt2 from the origin, radius 0.3, height 4. A ray along
  // -z through the axis point at s = 2 hits the side 0.3 above it.
  const Scene t = sceneOf("cylinder base 0 0 0 radius 0.3 height 4 axis 1 1 0 material m\n");
  const Vector3d mid = 2.0 * Vector3d(1, 1, 0).normalized();
  hit = t.cast(mid + Vector3d(0, 0, 5), -Vector3d::UnitZ(), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 4.7, 1e-12);
  // Along the axis from below the base: the bottom cap at distance 1.
  hit = t.cast(-1.0 * Vector3d(1, 1, 0).normalized(), Vector3d(1, 1, 0).normalized(), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.0, 1e-12);
}

TEST(SceneCast, NearestOfSeveralAndTMax) {
  const Scene s = sceneOf(
      "box centre 5 0 0 size 1 4 4 material m name far\n"
      "sphere centre 2 0 0 radius 0.5 material n name near\n"
      "plane point 10 0 0 normal -1 0 0 material m name back\n");
  auto hit = s.cast(Vector3d::Zero(), Vector3d::UnitX(), 100);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.5, kTol);
  EXPECT_EQ(hit->primitive, 1);
  EXPECT_EQ(hit->material, 1);
  hit = s.cast(Vector3d(0, 1, 0), Vector3d::UnitX(), 100);  // beside the sphere: the box
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 4.5, kTol);
  EXPECT_EQ(hit->primitive, 0);
  hit = s.cast(Vector3d(0, 3, 0), Vector3d::UnitX(), 100);  // beside both: the plane
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 10.0, kTol);
  EXPECT_EQ(hit->primitive, 2);
  EXPECT_FALSE(s.cast(Vector3d(0, 3, 0), Vector3d::UnitX(), 9.99));
  EXPECT_TRUE(s.cast(Vector3d(0, 3, 0), Vector3d::UnitX(), 10.0));  // t_max is inclusive
  EXPECT_FALSE(s.cast(Vector3d(0, 3, 0), -Vector3d::UnitX(), 100));
}

TEST(SceneCast, EmptySceneHasNoHits) {
  const Scene s = sceneOf("");
  EXPECT_FALSE(s.cast(Vector3d::Zero(), Vector3d::UnitX(), 100));
  EXPECT_TRUE(std::isinf(s.distanceToSurface(Vector3d::Zero())));
  EXPECT_TRUE(s.bounds().empty());
  EXPECT_FALSE(Scene().cast(Vector3d::Zero(), Vector3d::UnitX(), 100));
}

TEST(SceneCast, BvhEqualsBruteForceOnLabRoom) {
  const Scene s = Scene::load(kScenes + "/lab-room.scene");
  const rc::sim::Aabb b = s.bounds();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g;
  int hits = 0, same_primitive = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Vector3d o = b.min + (b.max - b.min).cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
    const Vector3d d = Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double t_max = 0.5 + 10 * u(rng);
    const auto fast = s.cast(o, d, t_max), slow = s.castBruteForce(o, d, t_max);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << "ray " << i;
    if (!fast) continue;
    ++hits;
    EXPECT_EQ(fast->distance, slow->distance) << "ray " << i;  // same arithmetic: bit-identical
    // Touching primitives can tie at exactly the same distance; then either is right.
    same_primitive += fast->primitive == slow->primitive;
  }
  EXPECT_GT(hits, n / 2);
  EXPECT_GE(same_primitive, hits - hits / 1000);
}

// ---------------------------------------------------------------------------------------------
// Distances

TEST(SceneDistance, ClosedForms) {
  const Scene sphere = sceneOf("sphere centre 1 0 0 radius 0.5 material m\n");
  EXPECT_NEAR(sphere.distanceToSurface(Vector3d(3, 0, 0)), 1.5, kTol);
  EXPECT_NEAR(sphere.distanceToSurface(Vector3d(1, 0.2, 0)), 0.3, kTol);  // inside

  const Scene plane = sceneOf("plane point 0 0 1 normal 0 0 -1 material m\n");
  EXPECT_NEAR(plane.distanceToSurface(Vector3d(5, -3, 4)), 3.0, kTol);
  EXPECT_NEAR(plane.distanceToSurface(Vector3d(5, -3, -1)), 2.0, kTol);

  // Box [-1,1] x [-2,2] x [-3,3] turned 30 deg about z, centred at c; test in box coordinates.
  const Scene box = sceneOf("box centre 1 2 3 size 2 4 6 yaw 30deg material m\n");
  const Eigen::Matrix3d R = rc::geometry::Rz(kPi / 6);
  auto bp = [&](double x, double y, double z) {
    return Vector3d(Vector3d(1, 2, 3) + R * Vector3d(x, y, z));
  };
  EXPECT_NEAR(box.distanceToSurface(bp(1.5, 0, 0)), 0.5, kTol);           // face
  EXPECT_NEAR(box.distanceToSurface(bp(2, 3, 0)), std::sqrt(2.0), kTol);  // edge
  EXPECT_NEAR(box.distanceToSurface(bp(2, 3, 4)), std::sqrt(3.0), kTol);  // corner
  EXPECT_NEAR(box.distanceToSurface(bp(0.7, 0, 0)), 0.3, kTol);           // inside
  EXPECT_NEAR(box.distanceToSurface(bp(0, 1.9, 2.95)), 0.05, kTol);       // inside, z

  // Cylinder radius 0.5, z from 0 to 2.
  const Scene cyl = sceneOf("cylinder base 0 0 0 radius 0.5 height 2 material m\n");
  EXPECT_NEAR(cyl.distanceToSurface(Vector3d(2, 0, 1)), 1.5, kTol);        // side
  EXPECT_NEAR(cyl.distanceToSurface(Vector3d(0.3, 0, 2.4)), 0.4, kTol);    // above a cap
  EXPECT_NEAR(cyl.distanceToSurface(Vector3d(0.8, 0, -0.4)), 0.5, kTol);   // rim: 0.3, 0.4
  EXPECT_NEAR(cyl.distanceToSurface(Vector3d(0.1, 0, 1)), 0.4, kTol);      // inside, side
  EXPECT_NEAR(cyl.distanceToSurface(Vector3d(0, 0.1, 1.95)), 0.05, kTol);  // inside, cap

  const Scene tri = sceneOf("mesh material m\n v 0 0 0\n v 1 0 0\n v 0 1 0\n f 1 2 3\nend\n");
  EXPECT_NEAR(tri.distanceToSurface(Vector3d(0.2, 0.2, 0.7)), 0.7, kTol);         // over the face
  EXPECT_NEAR(tri.distanceToSurface(Vector3d(-1, -1, 0)), std::sqrt(2.0), kTol);  // vertex
  EXPECT_NEAR(tri.distanceToSurface(Vector3d(0.5, -0.3, 0.4)), 0.5, kTol);        // edge
}

TEST(SceneDistance, BvhEqualsBruteForceOverManySpheres) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-5, 5), ur(0.05, 0.5);
  std::string body;
  std::vector<std::pair<Vector3d, double>> spheres;
  for (int i = 0; i < 300; ++i) {
    const Vector3d c(u(rng), u(rng), u(rng));
    const double r = ur(rng);
    spheres.push_back({c, r});
    char line[160];
    std::snprintf(line, sizeof line, "sphere centre %.17g %.17g %.17g radius %.17g material m\n",
                  c.x(), c.y(), c.z(), r);
    body += line;
  }
  const Scene s = sceneOf(body);
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p(u(rng) * 1.3, u(rng) * 1.3, u(rng) * 1.3);
    double best = INFINITY;
    for (const auto& [c, r] : spheres) best = std::min(best, std::abs((p - c).norm() - r));
    EXPECT_NEAR(s.distanceToSurface(p), best, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Shipped scenes

TEST(ShippedScenes, LabRoomLeavesRoomForTheRobot) {
  const Scene s = Scene::load(kScenes + "/lab-room.scene");
  EXPECT_EQ(s.name(), "lab-room");
  EXPECT_GT(s.primitives().size(), 40u);
  const auto b = s.bounds();
  EXPECT_NEAR(b.min.x(), -3.2, 1e-9);
  EXPECT_NEAR(b.max.x(), 5.2, 1e-9);
  EXPECT_NEAR(b.min.y(), -3.2, 1e-9);
  EXPECT_NEAR(b.max.y(), 3.2, 1e-9);
  // Horizontal rays from the robot's laser heights reach at least 1 m in every direction.
  for (double z : {0.3, 0.5, 1.0, 1.5}) {
    for (int k = 0; k < 720; ++k) {
      const double a = k * kPi / 360;
      const auto hit = s.cast(Vector3d(0, 0, z), Vector3d(std::cos(a), std::sin(a), 0), 50);
      ASSERT_TRUE(hit) << "the room must be closed";
      EXPECT_GE(hit->distance, 1.0) << "z " << z << " azimuth " << a;
    }
    // Straight up and down: floor at 0, ceiling at 3.
    EXPECT_NEAR(s.cast(Vector3d(0, 0, z), -Vector3d::UnitZ(), 50)->distance, z, kTol);
    EXPECT_NEAR(s.cast(Vector3d(0, 0, z), Vector3d::UnitZ(), 50)->distance, 3 - z, kTol);
  }
  // Every material is used by some primitive.
  std::vector<int> used(s.materials().size(), 0);
  for (const auto& p : s.primitives()) used[p.material]++;
  for (std::size_t i = 0; i < used.size(); ++i) EXPECT_GT(used[i], 0) << s.materials()[i].name;
}

TEST(ShippedScenes, TestBoxWalls) {
  const Scene s = Scene::load(kScenes + "/test-box.scene");
  const Vector3d o = Vector3d::Zero();
  EXPECT_NEAR(s.cast(o, Vector3d::UnitX(), 50)->distance, 3.0, kTol);
  EXPECT_NEAR(s.cast(o, -Vector3d::UnitX(), 50)->distance, 2.0, kTol);
  EXPECT_NEAR(s.cast(o, Vector3d::UnitY(), 50)->distance, 2.0, kTol);
  EXPECT_NEAR(s.cast(o, -Vector3d::UnitY(), 50)->distance, 1.5, kTol);
  EXPECT_NEAR(s.cast(o, Vector3d::UnitZ(), 50)->distance, 2.5, kTol);
  EXPECT_NEAR(s.cast(o, -Vector3d::UnitZ(), 50)->distance, 0.5, kTol);
  EXPECT_NEAR(s.distanceToSurface(o), 0.5, kTol);
}

}  // namespace

TEST(SceneBounds, NamedObjectsGroupTheirPartsWithClosedFormBounds) {
  const Scene s = Scene::parse(
      "material m\n"
      "plane point 0 0 0 normal 0 0 1 material m name floor\n"
      "box centre 1 2 0.5 size 2 1 1 yaw 90deg material m name crate\n"
      "sphere centre 5 0 1 radius 0.5 material m name ball/top\n"
      "cylinder base 5 0 0 radius 0.25 height 0.5 axis 0 0 1 material m name ball/stand\n"
      "box centre 9 9 9 size 1 1 1 material m\n"
      "victim v1 pose 3 4 0 0deg posture lying\n",
      "bounds.scene");
  const auto named = s.namedBounds();
  // The infinite floor and the unnamed box are left out; order of first appearance.
  ASSERT_EQ(named.size(), 3u);
  EXPECT_EQ(named[0].name, "crate");
  EXPECT_EQ(named[1].name, "ball");
  EXPECT_EQ(named[2].name, "v1");
  EXPECT_FALSE(named[0].parts);
  EXPECT_TRUE(named[1].parts);
  EXPECT_TRUE(named[2].parts);
  // A 2 x 1 x 1 box turned 90 deg about z spans 1 in x and 2 in y.
  EXPECT_NEAR(named[0].bounds.min.x(), 0.5, 1e-12);
  EXPECT_NEAR(named[0].bounds.max.x(), 1.5, 1e-12);
  EXPECT_NEAR(named[0].bounds.min.y(), 1.0, 1e-12);
  EXPECT_NEAR(named[0].bounds.max.y(), 3.0, 1e-12);
  EXPECT_NEAR(named[0].bounds.max.z(), 1.0, 1e-12);
  // Sphere over a stand: x 4.5..5.5 from the sphere, z 0..1.5.
  EXPECT_EQ(named[1].primitives, 2);
  EXPECT_NEAR(named[1].bounds.min.x(), 4.5, 1e-12);
  EXPECT_NEAR(named[1].bounds.max.x(), 5.5, 1e-12);
  EXPECT_NEAR(named[1].bounds.min.z(), 0.0, 1e-12);
  EXPECT_NEAR(named[1].bounds.max.z(), 1.5, 1e-12);
  // A lying person (docs/scenes.md: 1.71 m long, head towards +x) on the floor around its pelvis.
  EXPECT_GT(named[2].primitives, 4);
  EXPECT_NEAR(named[2].bounds.max.x() - named[2].bounds.min.x(), 1.71, 0.05);
  EXPECT_NEAR(named[2].bounds.min.z(), 0.0, 0.02);
  EXPECT_LT(named[2].bounds.max.z(), 0.4);
  EXPECT_GT(named[2].bounds.max.x(), 3.0);
  EXPECT_LT(named[2].bounds.min.x(), 3.0);
  // Every part lies inside its object's bounds (checked against each primitive's own bounds).
  for (const auto& p : s.primitives()) {
    const auto b = rc::sim::primitiveBounds(p);
    if (b.empty() || p.name.rfind("v1/", 0) != 0) continue;
    EXPECT_TRUE((b.min.array() >= named[2].bounds.min.array() - 1e-12).all());
    EXPECT_TRUE((b.max.array() <= named[2].bounds.max.array() + 1e-12).all());
  }
}
