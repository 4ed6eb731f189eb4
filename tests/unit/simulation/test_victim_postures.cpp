// The victim postures added for generated buildings (prone, side, curled) and the optional
// `legs` material: parts, closed-form extents from the body model in parse.cpp, materials, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <rc/simulation/scene.hpp>
#include <string>

namespace {

using rc::sim::Scene;
using rc::sim::SceneError;

rc::sim::Aabb bodyBounds(const Scene& s, const std::string& name, int* parts = nullptr) {
  rc::sim::Aabb b;
  int n = 0;
  for (const auto& p : s.primitives())
    if (p.name.rfind(name + "/", 0) == 0) {
      b.extend(rc::sim::primitiveBounds(p));
      ++n;
    }
  if (parts) *parts = n;
  return b;
}

TEST(VictimPostures, EachPostureHasItsPartsAndExtent) {
  const Scene s = Scene::parse(
      "material m\n"
      "victim a pose 0 0 0 0 posture lying\n"
      "victim b pose 10 0 0 0 posture prone\n"
      "victim c pose 20 0 0 0 posture side\n"
      "victim d pose 30 0 0 0 posture curled\n"
      "victim e pose 40 0 0 0 posture sitting\n",
      "postures.scene");
  int n = 0;
  // Lying on the back (unchanged): 1.71 m from the feet (-0.90) to the head (+0.81), 0.22 high.
  auto a = bodyBounds(s, "a", &n);
  EXPECT_EQ(n, 8);
  EXPECT_NEAR(a.max.x() - a.min.x(), 1.71, 1e-9);
  EXPECT_NEAR(a.max.z(), 0.22, 1e-9);
  // Prone: the same legs (feet at -0.90); the hands reach past the head's top (0.80): a forearm
  // from x 0.768 along (1, -2)/sqrt(5) for 0.22 m, its end cap (r 0.04) adding 0.04 sqrt(0.8).
  auto b = bodyBounds(s, "b", &n);
  EXPECT_EQ(n, 8);
  EXPECT_NEAR(b.min.x() - 10, -0.90, 1e-9);
  EXPECT_NEAR(b.max.x() - 10, 0.768 + 0.22 / std::sqrt(5.0) + 0.04 * std::sqrt(0.8), 1e-9);
  EXPECT_NEAR(b.max.z(), 0.22, 1e-9);
  // On the side: torso 0.36 high on its flank, the upper leg on the lower one (0.225 + 0.075).
  auto c = bodyBounds(s, "c", &n);
  EXPECT_EQ(n, 8);
  EXPECT_NEAR(c.max.z(), 0.36, 1e-9);
  EXPECT_NEAR(c.max.x() - 20, 0.56 + 0.14 + 0.11, 1e-9);  // head top
  EXPECT_LT(c.min.y(), -0.10);
  EXPECT_GT(c.max.y(), 0.30);  // the arms reach forward (+y)
  // Curled: ten parts (thighs and shins), much shorter than lying: from the shins' ends
  // (0.02 - 0.42, less the 4 cm stagger of the upper leg) to the head's top (0.50 + 0.14 + 0.11).
  auto d = bodyBounds(s, "d", &n);
  EXPECT_EQ(n, 10);
  EXPECT_NEAR(d.max.x() - 30, 0.75, 1e-9);
  EXPECT_NEAR(d.min.x() - 30, -0.44, 1e-9);
  EXPECT_GT(d.max.y(), 0.42);  // knees drawn up towards +y
  EXPECT_GE(s.findPrimitive("d/shin_left"), 0);
  // Sitting (unchanged): head top 0.87.
  auto e = bodyBounds(s, "e", &n);
  EXPECT_EQ(n, 8);
  EXPECT_NEAR(e.max.z(), 0.87, 1e-9);
}

TEST(VictimPostures, HeightScalesEveryPosture) {
  for (const char* p : {"prone", "side", "curled"}) {
    const Scene s1 = Scene::parse(std::string("material m\nvictim v pose 0 0 0 0 posture ") + p + "\n", "a");
    const Scene s2 =
        Scene::parse(std::string("material m\nvictim v pose 0 0 0 0 posture ") + p + " height 1.19\n", "b");
    const auto b1 = bodyBounds(s1, "v"), b2 = bodyBounds(s2, "v");
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(b2.min[i], 0.7 * b1.min[i], 1e-9) << p;
      EXPECT_NEAR(b2.max[i], 0.7 * b1.max[i], 1e-9) << p;
    }
  }
}

TEST(VictimPostures, LegsMaterialDressesOnlyTheLegs) {
  const Scene s = Scene::parse(
      "material skin temperature 33\nmaterial shirt temperature 29\nmaterial jeans temperature 26\n"
      "victim v pose 0 0 0 0 posture curled skin skin clothes shirt legs jeans\n"
      "victim w pose 5 0 0 0 posture lying skin skin clothes shirt\n",
      "legs.scene");
  const int jeans = s.findMaterial("jeans"), shirt = s.findMaterial("shirt");
  for (const auto& p : s.primitives()) {
    const bool leg = p.name.find("/leg_") != std::string::npos || p.name.find("/shin_") != std::string::npos;
    if (p.name.rfind("v/", 0) == 0 && leg) {
      EXPECT_EQ(p.material, jeans) << p.name;
    }
    if (p.name.rfind("v/", 0) == 0 && p.name.find("torso") != std::string::npos) {
      EXPECT_EQ(p.material, shirt);
    }
    // Without `legs`, the legs wear the clothes, as before.
    if (p.name.rfind("w/", 0) == 0 && leg) {
      EXPECT_EQ(p.material, shirt) << p.name;
    }
  }
}

TEST(VictimPostures, ErrorsNameTheProblem) {
  auto error = [](const std::string& text) {
    try {
      Scene::parse(text, "bad.scene");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("material m\nvictim v pose 0 0 0 0 posture kneeling\n")
                .find("bad.scene:2: 'posture' must be lying or sitting"),
            std::string::npos);
  EXPECT_NE(error("material m\nvictim v pose 0 0 0 0 posture side legs nope\n").find("unknown material 'nope'"),
            std::string::npos);
  EXPECT_NE(error("material m\nvictim v pose 0 0 0 0 posture side legs m legs m\n").find("key 'legs' given twice"),
            std::string::npos);
}

}  // namespace
