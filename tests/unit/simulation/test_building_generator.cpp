// The building generator's invariants over many seeds, checked with the scene's own geometry
// (ray casts, distances to surfaces) rather than the generator's bookkeeping; and the simulator
// driving generated paths, climbing the generated steps, ramps and rubble.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/building_generator.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::sim::Building;
using rc::sim::BuildingConfig;
using rc::sim::Path;
using rc::sim::PathCommandKind;
using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::Scene;
using rc::sim::Terrain;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kSeeds = 200;

Building make(std::uint64_t seed) {
  BuildingConfig c;
  c.seed = seed;
  return rc::sim::generateBuilding(c, "gen-" + std::to_string(seed));
}

bool startsWith(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// The robot's body as in tests/unit/motion/test_scene_paths.cpp: the footprint (tracks and
// flippers, 5 cm beside the tracks) at two heights above what the base climbs; here its outline
// only (the outline sweeps over everything the inside covers as the robot drives and turns).
std::vector<Vector3d> bodyOutline(const RobotConfig& c) {
  const auto& o = c.outline;
  const double x0 = o.rear_m - o.rear_ramp_length_m * std::cos(o.rear_ramp_angle_rad);
  const double x1 = o.front_m + o.front_ramp_length_m * std::cos(o.front_ramp_angle_rad);
  const double half = 0.5 * c.axis_length_m + 0.05;
  std::vector<Vector3d> out;
  for (double z : {c.probe_height_m + 0.03, 0.30}) {
    const int nx = static_cast<int>(std::ceil((x1 - x0) / 0.05));
    const int ny = static_cast<int>(std::ceil(2 * half / 0.05));
    for (int i = 0; i <= nx; ++i) {
      const double x = x0 + (x1 - x0) * i / nx;
      out.emplace_back(x, -half, z);
      out.emplace_back(x, half, z);
    }
    for (int j = 1; j < ny; ++j) {
      const double y = -half + 2 * half * j / ny;
      out.emplace_back(x0, y, z);
      out.emplace_back(x1, y, z);
    }
  }
  return out;
}

// Level poses along the path as the robot executes it: turn in place towards each waypoint
// (every 15 deg: the outline's corners move 12 cm), then drive straight (every 10 cm). The
// generator keeps 8 cm more than the turning circle and 12 cm beside the body, so a miss
// between samples would need an obstacle far inside those margins.
std::vector<Vector3d> pathPoses(const Path& p) {
  std::vector<Vector3d> poses;
  Vector3d cur(p.start_x_m, p.start_y_m, p.start_yaw_rad);
  poses.push_back(cur);
  for (const auto& c : p.commands) {
    if (c.kind != PathCommandKind::Waypoint) continue;
    const Vector2d d(c.x_m - cur.x(), c.y_m - cur.y());
    const double want = std::atan2(d.y(), d.x());
    const double turn = std::remainder(want - cur.z(), 2 * kPi);
    const int nt = static_cast<int>(std::ceil(std::abs(turn) / (15 * kDeg)));
    for (int k = 1; k <= nt; ++k) poses.emplace_back(cur.x(), cur.y(), cur.z() + turn * k / nt);
    const int nd = static_cast<int>(std::ceil(d.norm() / 0.10));
    for (int k = 1; k <= nd; ++k) poses.emplace_back(cur.x() + d.x() * k / nd, cur.y() + d.y() * k / nd, want);
    cur = {c.x_m, c.y_m, want};
  }
  return poses;
}

bool isClimbable(const std::string& name) {
  return startsWith(name, "step") || startsWith(name, "ramp") || startsWith(name, "rubble");
}

// Share of a victim's plan (seen from straight above, 2 cm cells) that its cover hides.
double measuredCover(const Scene& s, const rc::sim::GeneratedVictim& v) {
  rc::sim::Aabb b;
  for (const auto& p : s.primitives())
    if (startsWith(p.name, v.name + "/")) b.extend(rc::sim::primitiveBounds(p));
  int visible = 0, covered = 0;
  for (double x = b.min.x() + 0.01; x < b.max.x(); x += 0.02)
    for (double y = b.min.y() + 0.01; y < b.max.y(); y += 0.02) {
      Vector3d o(x, y, 1.5);
      bool under_cover = false;
      for (int k = 0; k < 6; ++k) {
        const auto hit = s.cast(o, -Vector3d::UnitZ(), 3.0);
        if (!hit) break;
        const std::string& n = s.primitives()[hit->primitive].name;
        if (n == v.cover_name) {
          under_cover = true;
          o = hit->point - Vector3d(0, 0, 1e-6);
          continue;
        }
        if (startsWith(n, v.name + "/")) (under_cover ? covered : visible) += 1;
        break;
      }
    }
  return static_cast<double>(covered) / std::max(1, covered + visible);
}

TEST(BuildingGenerator, SameSeedSameBytesOtherSeedOtherBuilding) {
  const Building a = make(42), b = make(42), c = make(43);
  EXPECT_EQ(a.scene_text, b.scene_text);
  EXPECT_EQ(a.path_text, b.path_text);
  EXPECT_NE(a.scene_text, c.scene_text);
  EXPECT_NE(a.path_text, c.path_text);
}

TEST(BuildingGenerator, ConfigErrorsNameTheField) {
  BuildingConfig c;
  c.max_rooms = 1;
  try {
    c.validate();
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_rooms"), std::string::npos) << e.what();
  }
  c = BuildingConfig{};
  c.drive_speed_m_s = 2.0;  // beyond the Kenaf's 0.5 m/s
  EXPECT_THROW(c.validate(), std::invalid_argument);
  // Six rooms of at least 3 x 3.2 m cannot fit in 40 m2: a clear error, not a hang.
  c = BuildingConfig{};
  c.min_rooms = 6;
  c.min_floor_area_m2 = 30;
  c.max_floor_area_m2 = 40;
  EXPECT_THROW(rc::sim::generateBuilding(c, "x"), std::runtime_error);
}

// Everything the issue asks of a building, over kSeeds seeds.
TEST(BuildingGenerator, InvariantsHoldOverManySeeds) {
  const RobotConfig robot = RobotConfig::kenaf();
  const auto outline = bodyOutline(robot);
  std::set<std::string> postures, covers, distractor_kinds;
  int victims = 0, against_wall = 0, pitch_kinds = 0, roll_kinds = 0, no_pitch = 0, no_roll = 0;
  double area_min = 1e9, area_max = 0, len_min = 9, len_max = 0, worst_clear = 9;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Building b = make(static_cast<std::uint64_t>(seed));
    // Counts and ranges.
    const int rooms = static_cast<int>(b.rooms.size()) - 1;
    ASSERT_GE(rooms, 2);
    ASSERT_LE(rooms, 6);
    double area = 0;
    for (const auto& r : b.rooms) area += r.floor.area();
    EXPECT_NEAR(area, b.floor_area_m2, 1e-9);
    EXPECT_GE(area, 60.0);
    EXPECT_LE(area, 300.0);
    area_min = std::min(area_min, area);
    area_max = std::max(area_max, area);
    EXPECT_LE(b.victims.size(), 5u);
    // The scene and the path load with the project's parsers.
    const Scene s = Scene::parse(b.scene_text, b.name + ".scene");
    const Path p = Path::parse(b.path_text, b.name + ".path");
    EXPECT_EQ(p.scene, b.name);
    EXPECT_EQ(p.robot, "kenaf");
    // Victims: sizes, temperatures, inside their room (every part's bounds within the room's
    // clear floor, so no wall is touched), the cover share measured from above.
    for (const auto& v : b.victims) {
      ++victims;
      postures.insert(v.posture);
      covers.insert(v.cover_kind);
      against_wall += v.against_wall;
      EXPECT_GE(v.body_length_m, 1.0);
      EXPECT_LE(v.body_length_m, 1.95);
      len_min = std::min(len_min, v.body_length_m);
      len_max = std::max(len_max, v.body_length_m);
      EXPECT_GE(v.skin_c, 30.0);
      EXPECT_LE(v.skin_c, 35.0);
      for (double t : {v.clothes_c, v.legs_c}) {
        EXPECT_GE(t, 24.0);
        EXPECT_LE(t, 32.0);
        EXPECT_LT(t, v.skin_c);
      }
      const auto& f = b.rooms[v.room].floor;
      ASSERT_GE(v.room, 1);
      int parts = 0;
      for (const auto& prim : s.primitives()) {
        if (!startsWith(prim.name, v.name + "/") && prim.name != v.cover_name) continue;
        ++parts;
        const auto pb = rc::sim::primitiveBounds(prim);
        EXPECT_TRUE(f.contains(pb.min.x(), pb.min.y()) && f.contains(pb.max.x(), pb.max.y()))
            << prim.name << " outside " << b.rooms[v.room].name;
      }
      EXPECT_GE(parts, 9);  // eight or ten body parts and the cover
      // The cover is placed on the plan's 2 cm cells; measured again here on a grid offset from
      // the generator's and turned with the body: the cells along the cover's edge (~30 of some 600
      // to 4000 for a child to a tall adult) may change sides: up to ~5 %.
      const double cover = measuredCover(s, v);
      EXPECT_NEAR(cover, v.covered_fraction, 0.06) << v.name;
      EXPECT_GE(cover, 0.10 - 0.04) << v.name;
      EXPECT_LE(cover, 0.60 + 0.04) << v.name;
    }
    for (const auto& d : b.distractors) {
      distractor_kinds.insert(d.kind);
      if (d.kind == "radiator") {
        EXPECT_GE(d.temperature_c, 40.0);
        EXPECT_LE(d.temperature_c, 60.0);
      }
      if (d.kind == "pet") {
        EXPECT_EQ(d.temperature_c, 38.0);
      }
    }
    // Every room is reached: a waypoint inside it; the path starts in the corridor.
    EXPECT_TRUE(b.rooms[0].floor.contains(p.start_x_m, p.start_y_m));
    for (int r = 1; r <= rooms; ++r) {
      bool in = false;
      for (const auto& c : p.commands)
        in = in || (c.kind == PathCommandKind::Waypoint && b.rooms[r].floor.contains(c.x_m, c.y_m));
      EXPECT_TRUE(in) << b.rooms[r].name << " not visited";
    }
    // Kinematic limits of the robot: speeds and turn rates, climb heights, ramp slopes.
    for (const auto& c : p.commands) {
      if (c.kind == PathCommandKind::Waypoint) {
        EXPECT_LE(c.speed_m_s, robot.max_advance_m_s);
      }
      if (c.kind == PathCommandKind::Turn) {
        EXPECT_LE(c.rate_rad_s, robot.max_rotation_rad_s);
      }
    }
    bool pitch = false, roll = false;
    for (const auto& c : b.climbables) {
      EXPECT_LE(c.position.z(), 0.15 + 1e-9) << c.name;
      EXPECT_LE(c.position.z(), robot.probe_height_m - 0.03 + 1e-9) << c.name;
      pitch = pitch || c.kind != "rubble";
      roll = roll || c.kind == "rubble";
    }
    pitch_kinds += pitch;
    roll_kinds += roll;
    no_pitch += !pitch;
    no_roll += !roll;
    for (const auto& prim : s.primitives()) {
      if (!startsWith(prim.name, "ramp")) continue;
      const auto& m = std::get<rc::sim::Mesh>(prim.shape);
      for (const auto& t : m.triangles) {
        const Vector3d n =
            (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized();
        const double tilt = std::acos(std::min(1.0, std::abs(n.z())));
        // Faces are either the slopes and the top (<= 20 deg) or vertical sides.
        EXPECT_TRUE(tilt <= 0.35 + 1e-9 || std::abs(tilt - kPi / 2) < 1e-9) << tilt;
      }
    }
    // Collision-free: the body's outline keeps 2 cm from every surface at every pose; nothing but
    // the floor and the climbables lies under its outline (a child lying on the floor is lower
    // than the body's lowest point, so it is checked from above).
    for (const Vector3d& q : pathPoses(p)) {
      const Eigen::Isometry3d T = rc::geometry::fromXyzRpy(q.x(), q.y(), 0, 0, 0, q.z());
      for (const Vector3d& o : outline) {
        const Vector3d w = T * o;
        const double d = s.distanceToSurface(w);
        worst_clear = std::min(worst_clear, d);
        ASSERT_GE(d, 0.02) << "body at (" << w.x() << ", " << w.y() << ", " << w.z() << ")";
        if (o.z() > 0.25) continue;
        const auto hit = s.cast(Vector3d(w.x(), w.y(), 0.6), -Vector3d::UnitZ(), 1.0);
        ASSERT_TRUE(hit.has_value());
        const std::string& n = s.primitives()[hit->primitive].name;
        ASSERT_TRUE(hit->point.z() < 1e-6 || isClimbable(n))
            << "over " << n << " at (" << w.x() << ", " << w.y() << ")";
      }
    }
    // Coverage: every point of clear floor in a room (0.5 m lattice) lies within 4 m of a
    // waypoint of the tour in that room or of its door.
    for (int r = 1; r <= rooms; ++r) {
      const auto& f = b.rooms[r].floor;
      for (double x = f.x0 + 0.25; x < f.x1; x += 0.5)
        for (double y = f.y0 + 0.25; y < f.y1; y += 0.5) {
          const auto hit = s.cast(Vector3d(x, y, 2.0), -Vector3d::UnitZ(), 3.0);
          if (!hit || hit->point.z() > 1e-6) continue;  // under furniture
          double best = 1e9;
          for (const auto& c : p.commands)
            if (c.kind == PathCommandKind::Waypoint && f.contains(c.x_m, c.y_m, -0.9))
              best = std::min(best, std::hypot(c.x_m - x, c.y_m - y));
          EXPECT_LE(best, 4.0) << b.rooms[r].name << " at (" << x << ", " << y << ")";
        }
    }
  }
  // Over the seeds: the ranges are used, every posture and cover appears, the distractors too.
  RecordProperty("victims", victims);
  RecordProperty("area_min_m2", std::to_string(area_min));
  RecordProperty("area_max_m2", std::to_string(area_max));
  RecordProperty("worst_clearance_m", std::to_string(worst_clear));
  RecordProperty("buildings_without_pitch", no_pitch);
  RecordProperty("buildings_without_roll", no_roll);
  EXPECT_LT(area_min, 90.0);
  EXPECT_GT(area_max, 240.0);
  EXPECT_LT(len_min, 1.1);
  EXPECT_GT(len_max, 1.85);
  EXPECT_EQ(postures.size(), 5u);
  EXPECT_EQ(covers.size(), 3u);
  EXPECT_GT(against_wall, victims / 4);
  EXPECT_GT(victims, 2 * kSeeds);  // 0..5 per building: 2.5 on average
  for (const char* k : {"radiator", "machine", "pipe", "lamp", "window_sun", "window_open", "floor_sun", "pet",
                        "cup_hot", "drink_cold", "laptop"})
    EXPECT_TRUE(distractor_kinds.count(k)) << k;
  // Pitch and roll in every building.
  EXPECT_EQ(no_pitch, 0);
  EXPECT_EQ(no_roll, 0);
}

std::shared_ptr<const Scene> loadWritten(const Building& b, Path& path) {
  const auto dir = std::filesystem::temp_directory_path() / ("rc-building-" + b.name);
  std::filesystem::create_directories(dir);
  const std::string sf = (dir / (b.name + ".scene")).string(), pf = (dir / (b.name + ".path")).string();
  std::ofstream(sf, std::ios::binary) << b.scene_text;
  std::ofstream(pf, std::ios::binary) << b.path_text;
  auto s = std::make_shared<const Scene>(Scene::load(sf));
  path = Path::load(pf);
  std::filesystem::remove_all(dir);
  return s;
}

// The simulator loads a generated building from files and drives its path (the Kenaf on the
// scene's own terrain) for 20 s: it moves as commanded and keeps its body clear.
TEST(BuildingGenerator, SimulatorDrivesAGeneratedPath) {
  const Building b = make(3);
  Path path;
  const auto scene = loadWritten(b, path);
  RobotConfig c = RobotConfig::kenaf();
  RobotSim robot = RobotSim::fromPath(c, Terrain::fromScene(scene), path, 0);
  robot.advanceTo(20'000'000);
  EXPECT_TRUE(robot.followingPath());
  const auto outline = bodyOutline(c);
  double travelled = 0;
  Vector3d last = robot.T_world_robot(0).translation();
  for (std::int64_t t = 0; t <= 20'000'000; t += 250'000) {
    const Eigen::Isometry3d T = robot.T_world_robot(t);
    travelled += (T.translation() - last).norm();
    last = T.translation();
    for (const Vector3d& o : outline) EXPECT_GE(scene->distanceToSurface(T * o), 0.02);
  }
  // 20 s at the path's speed less the turns and the accelerations: a good part of 20 s of driving,
  // never more.
  const double v = b.config.drive_speed_m_s;
  EXPECT_GT(travelled, 0.3 * 20 * v);
  EXPECT_LT(travelled, 20 * v + 1e-6);
}

// The scanning plan's knobs (docs/thermal-coverage.md) change the path's text only: the speed and
// turn rate lines, and a `wait` after each room viewpoint; the building itself stays the same
// bytes and the waypoints the same points.
TEST(BuildingGenerator, ScanningPlanChangesOnlyThePathsTiming) {
  for (std::uint64_t seed : {4u, 11u, 1004u}) {
    SCOPED_TRACE(seed);
    BuildingConfig plain;
    plain.seed = seed;
    plain.drive_speed_m_s = 0.15;
    plain.turn_rate_rad_s = 0.3;
    BuildingConfig slow = plain;
    slow.drive_speed_m_s = 0.1;
    slow.turn_rate_rad_s = 0.15;
    slow.view_wait_s = 7.5;
    const Building a = rc::sim::generateBuilding(plain, "b"), c = rc::sim::generateBuilding(slow, "b");
    EXPECT_EQ(a.scene_text, c.scene_text);
    ASSERT_EQ(a.waypoints.size(), c.waypoints.size());
    for (size_t i = 0; i < a.waypoints.size(); ++i) EXPECT_EQ(a.waypoints[i], c.waypoints[i]);
    // The slow path less its waits and its two timing lines is the plain path less its two.
    auto lines = [](const std::string& text, bool drop_waits) {
      std::vector<std::string> out;
      std::istringstream in(text);
      for (std::string l; std::getline(in, l);) {
        if (l.rfind("speed ", 0) == 0 || l.rfind("turnrate ", 0) == 0 || (drop_waits && l.rfind("wait ", 0) == 0)) continue;
        out.push_back(l);
      }
      return out;
    };
    EXPECT_EQ(lines(a.path_text, false), lines(c.path_text, true));
    EXPECT_NE(a.path_text.find("speed 0.15\nturnrate 0.3\n"), std::string::npos);
    EXPECT_NE(c.path_text.find("speed 0.1\nturnrate 0.15\n"), std::string::npos);
    EXPECT_EQ(a.path_text.find("wait "), std::string::npos);
    // Every wait follows a waypoint inside a room (not the corridor), and every room with a
    // viewpoint of its own has one.
    const Path p = Path::parse(c.path_text, "b");
    std::set<int> rooms_waited;
    int waits = 0;
    for (size_t i = 0; i < p.commands.size(); ++i) {
      if (p.commands[i].kind != PathCommandKind::Wait) continue;
      ++waits;
      EXPECT_DOUBLE_EQ(p.commands[i].duration_s, 7.5);
      ASSERT_GT(i, 0u);
      ASSERT_EQ(p.commands[i - 1].kind, PathCommandKind::Waypoint);
      int room = -1;
      for (size_t r = 1; r < c.rooms.size(); ++r)
        if (c.rooms[r].floor.contains(p.commands[i - 1].x_m, p.commands[i - 1].y_m)) room = int(r);
      EXPECT_GE(room, 1) << "a wait outside the rooms at " << p.commands[i - 1].x_m << " " << p.commands[i - 1].y_m;
      rooms_waited.insert(room);
    }
    EXPECT_GE(waits, int(c.rooms.size()) - 1);
    EXPECT_EQ(rooms_waited.size(), c.rooms.size() - 1);
  }
}

// Each climbable on the path of a few buildings, driven over by the simulated Kenaf from 1 m
// before it to 1 m after: steps and ramps pitch the body, rubble under one track rolls it, the
// robot gets across to its waypoint, and the pitch stays within what it survives.
TEST(BuildingGenerator, RobotClimbsTheStepsRampsAndRubble) {
  int climbed = 0;
  for (std::uint64_t seed : {1u, 2u, 5u}) {
    const Building b = make(seed);
    Path full;
    const auto scene = loadWritten(b, full);
    for (const auto& cl : b.climbables) {
      SCOPED_TRACE(b.name + " " + cl.name);
      // The path segment it lies on.
      Vector2d a(b.start.x(), b.start.y());
      std::optional<std::pair<Vector2d, Vector2d>> seg;
      for (const Vector2d& w : b.waypoints) {
        const Vector2d d = (w - a).normalized();
        const Vector2d q = cl.position.head<2>() - a;
        const double along = q.dot(d), across = std::abs(q.x() * d.y() - q.y() * d.x());
        if (along > 0 && along < (w - a).norm() && across < 0.2) seg = {a, w};
        a = w;
      }
      ASSERT_TRUE(seg.has_value());
      const Vector2d d = (seg->second - seg->first).normalized();
      const Vector2d q = cl.position.head<2>() - seg->first;
      const double along = q.dot(d);
      const Vector2d from = seg->first + d * std::max(0.0, along - 1.3);
      const Vector2d to = seg->first + d * std::min((seg->second - seg->first).norm(), along + 1.3);
      Path p;
      p.start_x_m = from.x();
      p.start_y_m = from.y();
      p.start_yaw_rad = std::atan2(d.y(), d.x());
      rc::sim::PathCommand go;
      go.kind = PathCommandKind::Waypoint;
      go.x_m = to.x();
      go.y_m = to.y();
      go.speed_m_s = 0.15;
      p.commands.push_back(go);
      RobotSim robot = RobotSim::fromPath(RobotConfig::kenaf(), Terrain::fromScene(scene), p, 0);
      const auto end = robot.runPath(120'000'000);
      ASSERT_TRUE(end.has_value());
      double max_pitch = 0, max_roll = 0;
      for (std::int64_t t = robot.oldestUs(); t <= *end; t += 20'000) {
        const auto rpy = rc::geometry::toXyzRpy(robot.T_world_robot(t));
        max_roll = std::max(max_roll, std::abs(rpy[3]));
        max_pitch = std::max(max_pitch, std::abs(rpy[4]));
      }
      const Vector3d fin = robot.T_world_robot(*end).translation();
      EXPECT_LT((fin.head<2>() - to).norm(), 2e-3);
      EXPECT_LT(max_pitch, 45 * kDeg);
      if (cl.kind == "rubble") {
        // One track 4..10 cm up over 0.33 m: atan(h / B) at the full height.
        EXPECT_GT(max_roll, std::atan(0.8 * cl.position.z() / 0.33)) << max_roll;
      } else {
        EXPECT_GT(max_pitch, 5 * kDeg) << max_pitch;
      }
      ++climbed;
    }
  }
  EXPECT_GE(climbed, 4);
}

}  // namespace
