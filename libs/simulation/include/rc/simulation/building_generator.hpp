#pragma once
// A building generator: from a seed, a floor of 2-6 rooms off a corridor (doors, walls, ceiling),
// furniture and clutter, ramps, steps and rubble the robot climbs, warm and cold distractors,
// victims of many sizes and postures partly covered, and a robot path that tours every room with
// the robot's own footprint and limits. Output: scene text (docs/scenes.md) and path text
// (docs/paths.md), plus the ground truth of what was placed. docs/scenes.md, "Generated
// buildings", describes what it makes and the ranges.
//
// World frame: z up, metres; the floor's top is z = 0; the corridor runs along +x from x = 0 and
// is centred on y = 0. Temperatures are degC.
//
// Deterministic: the same config gives the same bytes on every platform (own PRNG, fixed number
// formatting, no std distributions).
#include <Eigen/Core>
#include <cstdint>
#include <rc/simulation/robot.hpp>
#include <string>
#include <vector>

namespace rc::sim {

struct BuildingConfig {
  std::uint64_t seed = 1;
  int min_rooms = 2;                 // rooms besides the corridor, [1, 8]
  int max_rooms = 6;                 // >= min_rooms
  double min_floor_area_m2 = 60.0;   // rooms + corridor, clear floor inside the walls, > 0
  double max_floor_area_m2 = 300.0;  // >= min_floor_area_m2
  int min_victims = 0;               // >= 0
  int max_victims = 5;               // >= min_victims, <= 2 * max_rooms
  double min_body_length_m = 1.0;    // victims' body length (standing height), [0.3, 2.5]
  double max_body_length_m = 1.95;   // >= min_body_length_m
  double wall_height_m = 2.6;        // floor to ceiling, [2.2, 5]
  double wall_thickness_m = 0.2;     // (0, 0.5]
  double ambient_c = 20.0;           // air, degC
  // The robot the path is planned for (footprint, turning circle, what it can climb, limits).
  RobotConfig robot = RobotConfig::kenaf();
  double drive_speed_m_s = 0.15;     // path speed, m/s, (0, robot.max_advance_m_s] (docs/thermal-coverage.md)
  double turn_rate_rad_s = 0.3;      // path turn rate, rad/s, (0, robot.max_rotation_rad_s]
  double view_spacing_m = 2.2;       // the tour visits a lattice of this pitch in every room, > 0.5
  double view_wait_s = 0.0;          // the robot stands this long on each room viewpoint, s, >= 0
  double max_climb_height_m = 0.15;  // steps, ramps and rubble at most this high, and below
                                     // robot.probe_height_m - 0.03, >= 0 (0: none)
  double max_ramp_slope_rad = 0.35;  // ramps at most this steep (20 deg), (0, 0.6]

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// An axis-aligned rectangle of clear floor (inside the walls), m.
struct FloorRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double area() const { return (x1 - x0) * (y1 - y0); }
  bool contains(double x, double y, double margin = 0.0) const {
    return x >= x0 + margin && x <= x1 - margin && y >= y0 + margin && y <= y1 - margin;
  }
};

struct GeneratedRoom {
  std::string name;  // "corridor", "room1", ...
  std::string kind;  // corridor, office, living, kitchen, storage, machine, bedroom
  FloorRect floor;
};

struct GeneratedDoor {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // on the wall's centre line
  bool wall_along_x = true;                          // the wall runs along x (door crossed along y), else along y
  double width_m = 1.0;
  int room_a = 0, room_b = 0;  // indices into Building::rooms
  // Where the path stands before and after crossing (0.85 m off the wall on each side); the
  // segment between them is straight and clear.
  Eigen::Vector2d approach_a = Eigen::Vector2d::Zero(), approach_b = Eigen::Vector2d::Zero();
};

struct GeneratedVictim {
  std::string name;                                // the scene's victim name ("v1"); its parts are "v1/torso", ...
  std::string posture;                             // lying (on the back), prone, side, curled, sitting (against a wall)
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x, y (m) of the body origin, yaw (rad)
  int room = 0;
  double body_length_m = 1.7;
  double skin_c = 34.0, clothes_c = 30.0, legs_c = 30.0;
  std::string cover_kind;                            // blanket, debris, furniture
  std::string cover_name;                            // the covering primitive's name ("v1_cover")
  double covered_fraction = 0.0;                     // share of the body's plan (seen from above) under the cover
  bool against_wall = false;                         // a wall on one long side (sitting: at its back)
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // centre of the body's plan bounds, m
};

struct GeneratedItem {
  std::string name;  // the primitive's name (or prefix of its parts)
  std::string kind;  // e.g. radiator, machine, pipe, lamp, window_sun, window_open, floor_sun,
                     // pet, cup_hot, drink_cold, laptop, table, chair, shelf, box, step, ramp,
                     // rubble
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // centre, m
  double temperature_c = 20.0;                         // hottest (or coldest) surface temperature
  int room = 0;
};

struct Building {
  std::string name;
  BuildingConfig config;
  std::vector<GeneratedRoom> rooms;  // rooms[0] is the corridor
  std::vector<GeneratedDoor> doors;
  std::vector<GeneratedVictim> victims;
  std::vector<GeneratedItem> distractors;           // warm and cold things
  std::vector<GeneratedItem> climbables;            // step, ramp, rubble (on the path)
  std::vector<GeneratedItem> furniture;             // everything else placed
  std::vector<Eigen::Vector2d> waypoints;           // the path's waypoints in order (from the start)
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  // x, y, yaw
  double floor_area_m2 = 0.0;
  std::string scene_text;  // docs/scenes.md
  std::string path_text;   // docs/paths.md; `scene NAME` names this building
};

// Generates the building called `name` (the scene's and path's name; the path says `scene
// name`, so write the scene as NAME.scene next to the path). Throws std::invalid_argument on a
// bad config and std::runtime_error if the ranges cannot be met (e.g. too many rooms for the
// largest floor area).
Building generateBuilding(const BuildingConfig& config, const std::string& name);

}  // namespace rc::sim
