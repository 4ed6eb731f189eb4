// The building generator (building_generator.hpp; docs/scenes.md, "Generated buildings").
//
// Steps: (1) a layout: a corridor along +x with rooms on one or both sides, sizes drawn until the
// floor area is in range; walls as merged axis-aligned segments with door gaps and lintels;
// (2) victims first (they must fit), then furniture, clutter and warm/cold things per room kind,
// each accepted only where it fits (inside its room, clear of the others and of the doors'
// approach zones); (3) a clearance field over a 0.1 m grid (exact distances to the 2D footprints
// of everything the robot's body could touch) and a tour: A* over the cells where the robot can
// turn in place, from the corridor into each room through its door (a straight crossing), over a
// lattice of viewpoints in the room, and back, simplified to straight segments that keep the
// body's half width clear; (4) steps, ramps and rubble put across long straight segments of the
// tour, so the robot climbs them (pitch) and drives one track over rubble (roll).
#include <rc/simulation/building_generator.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <queue>
#include <rc/simulation/scene.hpp>
#include <stdexcept>

namespace rc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Eigen::Vector2d;
using Eigen::Vector3d;

// splitmix64: the same numbers on every platform.
class Rng {
 public:
  // The seed is hashed first: consecutive seeds must not give shifted copies of one stream.
  explicit Rng(std::uint64_t seed) : s_(mix(seed ^ 0x632BE59BD9B4E019ull)) {}
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) {
    return a + (b - a) * (static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0));
  }
  int integer(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return uniform(0, 1) < p; }
  template <class T>
  const T& pick(const std::vector<T>& v) {
    return v[static_cast<std::size_t>(integer(0, static_cast<int>(v.size()) - 1))];
  }

 private:
  std::uint64_t s_;
};

std::string num(double v) {
  if (std::abs(v) < 5e-5) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  std::string s = buf;
  // Trim trailing zeros (keeps files short; still deterministic).
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}
std::string num3(const Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

// An oriented rectangle on the floor plan (footprint of something the body could touch).
struct Rect2 {
  Vector2d c = Vector2d::Zero();
  Vector2d half = Vector2d::Zero();
  double yaw = 0.0;

  Vector2d local(const Vector2d& p) const {
    const double cs = std::cos(yaw), sn = std::sin(yaw);
    const Vector2d d = p - c;
    return {cs * d.x() + sn * d.y(), -sn * d.x() + cs * d.y()};
  }
  double distance(const Vector2d& p) const {
    const Vector2d l = local(p);
    const double dx = std::max(std::abs(l.x()) - half.x(), 0.0);
    const double dy = std::max(std::abs(l.y()) - half.y(), 0.0);
    return std::hypot(dx, dy);
  }
  std::array<Vector2d, 4> corners() const {
    const double cs = std::cos(yaw), sn = std::sin(yaw);
    const Vector2d ax(cs, sn), ay(-sn, cs);
    return {c + ax * half.x() + ay * half.y(), c - ax * half.x() + ay * half.y(), c - ax * half.x() - ay * half.y(),
            c + ax * half.x() - ay * half.y()};
  }
  double radius() const { return half.norm(); }
};

// Separating axis test, with the rectangles grown by gap / 2 each.
bool overlaps(const Rect2& a, const Rect2& b, double gap) {
  if ((a.c - b.c).norm() > a.radius() + b.radius() + gap) return false;
  for (const Rect2* r : {&a, &b}) {
    for (int k = 0; k < 2; ++k) {
      const double ang = r->yaw + k * kPi / 2;
      const Vector2d ax(std::cos(ang), std::sin(ang));
      double amin = 1e18, amax = -1e18, bmin = 1e18, bmax = -1e18;
      for (const Vector2d& p : a.corners()) {
        amin = std::min(amin, p.dot(ax));
        amax = std::max(amax, p.dot(ax));
      }
      for (const Vector2d& p : b.corners()) {
        bmin = std::min(bmin, p.dot(ax));
        bmax = std::max(bmax, p.dot(ax));
      }
      if (amax + gap <= bmin || bmax + gap <= amin) return false;
    }
  }
  return true;
}

struct Circle {
  Vector2d c;
  double r;
};

// Everything placed so far, and the scene text being written.
struct Writer {
  std::string materials, prims, heat;
  std::map<std::string, int> counters;

  std::string id(const std::string& base) { return base + std::to_string(++counters[base]); }
  void material(const std::string& line) { materials += "material " + line + "\n"; }
  void box(const std::string& name, const Vector3d& c, const Vector3d& size, double yaw, const std::string& mat) {
    prims += "box name " + name + " centre " + num3(c) + " size " + num3(size);
    if (std::abs(yaw) > 1e-9) prims += " yaw " + num(yaw);
    prims += " material " + mat + "\n";
  }
  void boxRpy(const std::string& name, const Vector3d& c, const Vector3d& size, const Vector3d& rpy,
              const std::string& mat) {
    prims += "box name " + name + " centre " + num3(c) + " size " + num3(size) + " rpy " + num3(rpy) + " material " +
             mat + "\n";
  }
  void cylinder(const std::string& name, const Vector3d& base, double r, double h, const Vector3d& axis,
                const std::string& mat) {
    prims += "cylinder name " + name + " base " + num3(base) + " radius " + num(r) + " height " + num(h);
    if (!(axis - Vector3d::UnitZ()).isZero(1e-12)) prims += " axis " + num3(axis);
    prims += " material " + mat + "\n";
  }
  void sphere(const std::string& name, const Vector3d& c, double r, const std::string& mat) {
    prims += "sphere name " + name + " centre " + num3(c) + " radius " + num(r) + " material " + mat + "\n";
  }
};

// Body-frame facts about one victim shape (posture, length), from the parser's own expansion.
struct BodyShape {
  Aabb bounds;                 // body frame (yaw 0, origin 0)
  std::vector<Vector3d> plan;  // cells of the plan hit from above: x, y, top z
  double cell = 0.02;
};

BodyShape bodyShape(const std::string& posture, double length_m) {
  const Scene s =
      Scene::parse("material m\nvictim b pose 0 0 0 0 posture " + posture + " height " + num(length_m) + "\n", "body");
  BodyShape out;
  for (const auto& p : s.primitives()) out.bounds.extend(primitiveBounds(p));
  const double c = out.cell;
  for (double x = out.bounds.min.x() + c / 2; x < out.bounds.max.x(); x += c)
    for (double y = out.bounds.min.y() + c / 2; y < out.bounds.max.y(); y += c) {
      const auto hit = s.cast(Vector3d(x, y, out.bounds.max.z() + 0.5), -Vector3d::UnitZ(), 5.0);
      if (hit) out.plan.emplace_back(x, y, hit->point.z());
    }
  return out;
}

struct Footprint {
  Rect2 rect;
  bool obstacle = true;  // the robot's body could touch it (else only a placement constraint)
  bool wall = false;     // placement keeps inside the rooms' floors instead
};

class Generator {
 public:
  Generator(const BuildingConfig& cfg, std::string name) : cfg_(cfg), rng_(cfg.seed) {
    b_.name = std::move(name);
    b_.config = cfg;
    const RobotConfig& rc = cfg.robot;
    const auto& o = rc.outline;
    const double x0 = o.rear_m - o.rear_ramp_length_m * std::cos(o.rear_ramp_angle_rad);
    const double x1 = o.front_m + o.front_ramp_length_m * std::cos(o.front_ramp_angle_rad);
    const double half = 0.5 * rc.axis_length_m + (rc.kind == BaseKind::Tracked ? 0.05 : 0.03);
    // Turning in place sweeps the footprint's circumcircle; driving straight its half width.
    // The margins cover tilting on climbs (roll ~15 deg moves a point 0.3 m up by 8 cm) and
    // the body test's 2 cm.
    r_turn_ = std::hypot(std::max(-x0, x1), half) + 0.08;
    r_drive_ = half + 0.12;
    half_width_ = half;
    climb_max_ = std::min(cfg.max_climb_height_m, rc.probe_height_m - 0.03);
  }

  Building run() {
    layout();
    walls();
    for (int attempt = 0;; ++attempt) {
      Generator copy = *this;  // contents are redrawn from here if the tour fails
      copy.rng_ = Rng(cfg_.seed * 1000003ull + 17ull * static_cast<std::uint64_t>(attempt + 1));
      copy.contents();
      if (copy.tour() && copy.climbables()) {
        copy.write();
        return std::move(copy.b_);
      }
      if (attempt >= 20)
        throw std::runtime_error("building generator: no tour reaches every room (seed " + std::to_string(cfg_.seed) +
                                 "; last try: " + copy.why_ + ")");
    }
  }

 private:
  // ---- layout ---------------------------------------------------------------------------------
  void layout() {
    const double t = cfg_.wall_thickness_m;
    // A target area first, so the whole range is used; layouts are drawn until one is within
    // 10 % of it (and within the range).
    const double target = rng_.uniform(cfg_.min_floor_area_m2, cfg_.max_floor_area_m2);
    for (int tries = 0; tries < 20000; ++tries) {
      const int n = rng_.integer(cfg_.min_rooms, cfg_.max_rooms);
      int north = n == 1 ? 1 : (n / 2 + ((n % 2) && rng_.chance(0.5) ? 1 : 0));
      if (n >= 2 && rng_.chance(0.15)) north = n;  // all on one side
      const int south = n - north;
      const double wc = rng_.uniform(1.6, 2.3);
      std::vector<double> wn, ws, dn, ds;
      for (int i = 0; i < north; ++i) {
        wn.push_back(rng_.uniform(3.0, 7.0));
        dn.push_back(rng_.uniform(3.2, 6.5));
      }
      for (int i = 0; i < south; ++i) {
        ws.push_back(rng_.uniform(3.0, 7.0));
        ds.push_back(rng_.uniform(3.2, 6.5));
      }
      auto extent = [&](const std::vector<double>& w) {
        double s = 0;
        for (double x : w) s += x;
        return w.empty() ? 0.0 : s + t * (w.size() - 1);
      };
      const double len = std::max(extent(wn), extent(ws));
      if (!wn.empty()) wn.back() += len - extent(wn);
      if (!ws.empty()) ws.back() += len - extent(ws);
      double area = len * wc;
      for (int i = 0; i < north; ++i) area += wn[i] * dn[i];
      for (int i = 0; i < south; ++i) area += ws[i] * ds[i];
      if (area < cfg_.min_floor_area_m2 || area > cfg_.max_floor_area_m2) continue;
      if (tries < 15000 && std::abs(area - target) > 0.1 * target) continue;
      if (wn.size() && wn.back() > 9.0) continue;  // no stretched halls
      if (ws.size() && ws.back() > 9.0) continue;
      b_.floor_area_m2 = area;
      b_.rooms.push_back({"corridor", "corridor", {0, -wc / 2, len, wc / 2}});
      static const std::vector<std::string> kinds = {"office", "living", "kitchen", "storage", "machine", "bedroom"};
      double x = 0;
      for (int i = 0; i < north; ++i) {
        b_.rooms.push_back({"room" + std::to_string(b_.rooms.size()),
                            rng_.pick(kinds),
                            {x, wc / 2 + t, x + wn[i], wc / 2 + t + dn[i]}});
        x += wn[i] + t;
      }
      x = 0;
      for (int i = 0; i < south; ++i) {
        b_.rooms.push_back({"room" + std::to_string(b_.rooms.size()),
                            rng_.pick(kinds),
                            {x, -wc / 2 - t - ds[i], x + ws[i], -wc / 2 - t}});
        x += ws[i] + t;
      }
      north_ = north;
      return;
    }
    throw std::runtime_error("building generator: no layout with " + std::to_string(cfg_.min_rooms) + ".." +
                             std::to_string(cfg_.max_rooms) + " rooms meets the floor area " +
                             num(cfg_.min_floor_area_m2) + ".." + num(cfg_.max_floor_area_m2) + " m2");
  }

  // ---- walls and doors ------------------------------------------------------------------------
  void walls() {
    const double t = cfg_.wall_thickness_m;
    // Lines: key (horizontal?, coordinate in mm) -> intervals.
    std::map<std::pair<bool, long long>, std::vector<std::pair<double, double>>> lines;
    auto key = [](bool h, double c) { return std::make_pair(h, std::llround(c * 1000)); };
    for (const GeneratedRoom& r : b_.rooms) {
      const FloorRect& f = r.floor;
      lines[key(true, f.y0 - t / 2)].push_back({f.x0 - t, f.x1 + t});
      lines[key(true, f.y1 + t / 2)].push_back({f.x0 - t, f.x1 + t});
      lines[key(false, f.x0 - t / 2)].push_back({f.y0 - t, f.y1 + t});
      lines[key(false, f.x1 + t / 2)].push_back({f.y0 - t, f.y1 + t});
    }
    // Doors: every room to the corridor; neighbours on one side, now and then, to each other.
    const double approach = 0.85;
    for (std::size_t i = 1; i < b_.rooms.size(); ++i) {
      const FloorRect& f = b_.rooms[i].floor;
      const bool north = f.y0 > 0;
      GeneratedDoor d;
      d.width_m = rng_.uniform(0.9, 1.1);
      const double lo = f.x0 + d.width_m / 2 + 0.35, hi = f.x1 - d.width_m / 2 - 0.35;
      const double cx = rng_.uniform(lo, hi);
      const double line = north ? f.y0 - t / 2 : f.y1 + t / 2;
      d.centre = {cx, line};
      d.wall_along_x = true;
      d.room_a = 0;
      d.room_b = static_cast<int>(i);
      d.approach_a = {cx, line + (north ? -approach : approach)};
      d.approach_b = {cx, line + (north ? approach : -approach)};
      b_.doors.push_back(d);
    }
    for (std::size_t i = 1; i + 1 < b_.rooms.size(); ++i) {
      const FloorRect& a = b_.rooms[i].floor;
      const FloorRect& c = b_.rooms[i + 1].floor;
      if ((a.y0 > 0) != (c.y0 > 0) || std::abs(c.x0 - a.x1 - t) > 1e-6) continue;
      if (!rng_.chance(0.5)) continue;
      GeneratedDoor d;
      d.width_m = rng_.uniform(0.9, 1.1);
      const double y0 = std::max(a.y0, c.y0), y1 = std::min(a.y1, c.y1);
      const double lo = y0 + d.width_m / 2 + 1.0, hi = y1 - d.width_m / 2 - 0.35;
      if (hi <= lo) continue;
      const double cy = rng_.uniform(lo, hi);
      const double line = a.x1 + t / 2;
      d.centre = {line, cy};
      d.wall_along_x = false;
      d.room_a = static_cast<int>(i);
      d.room_b = static_cast<int>(i + 1);
      d.approach_a = {line - approach, cy};
      d.approach_b = {line + approach, cy};
      b_.doors.push_back(d);
    }
    // Merge each line's intervals, cut the doors out, and emit boxes.
    const double h = cfg_.wall_height_m;
    for (auto& [k, iv] : lines) {
      std::sort(iv.begin(), iv.end());
      std::vector<std::pair<double, double>> merged;
      for (const auto& s : iv) {
        if (!merged.empty() && s.first <= merged.back().second + 1e-9)
          merged.back().second = std::max(merged.back().second, s.second);
        else
          merged.push_back(s);
      }
      const double c = k.second / 1000.0;
      for (const GeneratedDoor& d : b_.doors) {
        if (d.wall_along_x != k.first) continue;
        const double dc = k.first ? d.centre.y() : d.centre.x();
        if (std::abs(dc - c) > 1e-3) continue;
        const double along = k.first ? d.centre.x() : d.centre.y();
        const double a = along - d.width_m / 2, z = along + d.width_m / 2;
        std::vector<std::pair<double, double>> cut;
        for (const auto& s : merged) {
          if (z <= s.first || a >= s.second) {
            cut.push_back(s);
            continue;
          }
          if (a > s.first) cut.push_back({s.first, a});
          if (z < s.second) cut.push_back({z, s.second});
        }
        merged = cut;
        const Vector3d lc = k.first ? Vector3d(along, c, (door_h_ + h) / 2) : Vector3d(c, along, (door_h_ + h) / 2);
        const Vector3d ls = k.first ? Vector3d(d.width_m, t, h - door_h_) : Vector3d(t, d.width_m, h - door_h_);
        w_.box(w_.id("lintel"), lc, ls, 0, "wall");
      }
      for (const auto& s : merged) {
        const double mid = (s.first + s.second) / 2, len = s.second - s.first;
        const Vector3d centre = k.first ? Vector3d(mid, c, h / 2) : Vector3d(c, mid, h / 2);
        const Vector3d size = k.first ? Vector3d(len, t, h) : Vector3d(t, len, h);
        w_.box(w_.id("wall"), centre, size, 0, "wall");
        Footprint f;
        f.rect.c = centre.head<2>();
        f.rect.half = size.head<2>() / 2;
        f.wall = true;
        foot_.push_back(f);
      }
    }
    // The start and the corridor's far end stay clear too.
    const FloorRect& cor = b_.rooms[0].floor;
    b_.start = {cor.x0 + approach, 0.0, 0.0};
    keep_out_.push_back({b_.start.head<2>(), 1.0});
    keep_out_.push_back({Vector2d(cor.x1 - approach, 0.0), 1.0});
    for (const GeneratedDoor& d : b_.doors) {
      keep_out_.push_back({d.approach_a, 1.0});
      keep_out_.push_back({d.approach_b, 1.0});
      keep_out_.push_back({d.centre, 0.9});
    }
  }

  // ---- placement ------------------------------------------------------------------------------
  bool fits(const Rect2& r, int room, double gap = 0.05, double wall_gap = 0.02) const {
    const FloorRect& f = b_.rooms[room].floor;
    for (const Vector2d& p : r.corners())
      if (!f.contains(p.x(), p.y(), wall_gap)) return false;
    for (const Circle& k : keep_out_)
      if (r.distance(k.c) < k.r) return false;
    for (const Footprint& o : foot_)
      if (!o.wall && overlaps(r, o.rect, gap)) return false;
    return true;
  }

  void take(const Rect2& r, bool obstacle = true) { foot_.push_back({r, obstacle, false}); }

  // A position with the rectangle's local -y side against a wall of the room (wall: 0 south,
  // 1 north, 2 west, 3 east), `along` in [0, 1] along it. Returns the rect (yaw set).
  Rect2 againstWall(int room, int wall, double sx, double sy, double along, double gap) const {
    const FloorRect& f = b_.rooms[room].floor;
    Rect2 r;
    r.half = {sx / 2, sy / 2};
    switch (wall) {
      case 0:  // south wall: back to -y, facing +y
        r.yaw = 0;
        r.c = {f.x0 + sx / 2 + along * (f.x1 - f.x0 - sx), f.y0 + gap + sy / 2};
        break;
      case 1:
        r.yaw = kPi;
        r.c = {f.x0 + sx / 2 + along * (f.x1 - f.x0 - sx), f.y1 - gap - sy / 2};
        break;
      case 2:
        r.yaw = -kPi / 2;
        r.c = {f.x0 + gap + sy / 2, f.y0 + sx / 2 + along * (f.y1 - f.y0 - sx)};
        break;
      default:
        r.yaw = kPi / 2;
        r.c = {f.x1 - gap - sy / 2, f.y0 + sx / 2 + along * (f.y1 - f.y0 - sx)};
        break;
    }
    return r;
  }

  // The wall of a room that is an outside wall (windows): north rooms north, south rooms south.
  int outerWall(int room) const {
    if (room == 0) return north_ == static_cast<int>(b_.rooms.size()) - 1 ? 0 : 1;
    return b_.rooms[room].floor.y0 > 0 ? 1 : 0;
  }

  Vector3d at(const Rect2& r, double z) const { return {r.c.x(), r.c.y(), z}; }
  // A point in the rectangle's frame (x along its width, y towards its front).
  Vector2d inRect(const Rect2& r, double lx, double ly) const {
    const double cs = std::cos(r.yaw), sn = std::sin(r.yaw);
    return r.c + Vector2d(cs * lx - sn * ly, sn * lx + cs * ly);
  }

  void addItem(std::vector<GeneratedItem>& list, const std::string& name, const std::string& kind, const Vector3d& p,
               double temp, int room) {
    list.push_back({name, kind, p, temp, room});
  }

  // Tries a few placements of a w x d footprint; against a wall or free-standing.
  std::optional<Rect2> place(int room, double sx, double sy, bool wall, int tries = 30,
                             std::optional<int> which_wall = std::nullopt, double gap = 0.05) {
    const FloorRect& f = b_.rooms[room].floor;
    for (int i = 0; i < tries; ++i) {
      Rect2 r;
      if (wall) {
        r = againstWall(room, which_wall ? *which_wall : rng_.integer(0, 3), sx, sy, rng_.uniform(0, 1), 0.03);
      } else {
        r.half = {sx / 2, sy / 2};
        r.yaw = rng_.chance(0.5) ? rng_.uniform(-kPi, kPi) : rng_.integer(0, 3) * kPi / 2;
        const double m = r.radius();
        if (f.x1 - f.x0 < 2 * m || f.y1 - f.y0 < 2 * m) continue;
        r.c = {rng_.uniform(f.x0 + m, f.x1 - m), rng_.uniform(f.y0 + m, f.y1 - m)};
      }
      if (fits(r, room, gap)) return r;
    }
    return std::nullopt;
  }

  // ---- contents -------------------------------------------------------------------------------
  void materials() {
    const double a = cfg_.ambient_c;
    w_.material("wall rgb 0.80 0.78 0.74 temperature " + num(a) + " emissivity 0.92 reflectivity 0.70");
    w_.material("floor rgb 0.50 0.48 0.44 temperature " + num(a - 1) +
                " emissivity 0.94 reflectivity 0.35 texture checker rgb2 0.42 0.40 0.37 "
                "texture_size 0.3");
    w_.material("ceiling rgb 0.90 0.90 0.88 temperature " + num(a + 1) + " emissivity 0.90 reflectivity 0.80");
    w_.material("wood rgb 0.60 0.42 0.25 temperature " + num(a) + " emissivity 0.90 reflectivity 0.45");
    w_.material("steel_paint rgb 0.50 0.55 0.52 temperature " + num(a) + " emissivity 0.85 reflectivity 0.55");
    w_.material("cardboard rgb 0.65 0.50 0.32 temperature " + num(a) + " emissivity 0.90 reflectivity 0.50");
    w_.material("concrete rgb 0.62 0.61 0.58 temperature " + num(a - 1) + " emissivity 0.93 reflectivity 0.45");
    w_.material("fabric rgb 0.35 0.30 0.45 temperature " + num(a) + " emissivity 0.95 reflectivity 0.40");
    w_.material("plywood rgb 0.70 0.55 0.35 temperature " + num(a) + " emissivity 0.90 reflectivity 0.50");
    w_.material("glass rgb 0.55 0.65 0.70 temperature " + num(a - 3) + " emissivity 0.84 reflectivity 0.10");
  }

  void contents() {
    materials();
    victims();
    for (std::size_t i = 0; i < b_.rooms.size(); ++i) furnish(static_cast<int>(i));
  }

  // Warm-thing materials get their own names (each has its own temperature).
  std::string warmMaterial(const std::string& base, const std::string& rgb, double temp, double emissivity,
                           const std::string& extra = "") {
    const std::string name = w_.id(base + "_m");
    w_.material(name + " rgb " + rgb + " temperature " + num(temp) + " emissivity " + num(emissivity) +
                " reflectivity 0.40" + (extra.empty() ? "" : " " + extra));
    return name;
  }

  void victims() {
    const int n = rng_.integer(cfg_.min_victims, cfg_.max_victims);
    static const std::vector<std::string> postures = {"lying", "prone", "side", "curled", "sitting"};
    static const std::vector<std::string> covers = {"blanket", "debris", "furniture"};
    for (int i = 0; i < n; ++i) {
      GeneratedVictim v;
      v.name = "v" + std::to_string(i + 1);
      v.posture = rng_.pick(postures);
      v.body_length_m = rng_.uniform(cfg_.min_body_length_m, cfg_.max_body_length_m);
      v.skin_c = rng_.uniform(30.0, 35.0);
      v.clothes_c = rng_.uniform(24.0, std::min(32.0, v.skin_c - 1.0));
      v.legs_c = rng_.uniform(24.0, std::min(32.0, v.skin_c - 1.0));
      v.cover_kind = rng_.pick(covers);
      const double want = rng_.uniform(0.10, 0.60);
      v.against_wall = v.posture == "sitting" || rng_.chance(0.4);
      const BodyShape body = bodyShape(v.posture, v.body_length_m);
      // The cover hides the cells from one end (the feet; for sitting, the legs' end) up to the
      // wanted share of the plan; its box spans the body's width and rises above what it covers.
      std::vector<double> xs;
      for (const auto& p : body.plan) xs.push_back(p.x());
      std::sort(xs.begin(), xs.end());
      if (xs.empty()) continue;
      const bool from_max = v.posture == "sitting";
      const std::size_t k = std::min(xs.size() - 1, static_cast<std::size_t>(want * xs.size()));
      // The boundary lies between two distinct cell columns.
      double xb;
      if (!from_max) {
        std::size_t j = k;
        while (j + 1 < xs.size() && xs[j + 1] - xs[j] < 1e-9) ++j;
        xb = j + 1 < xs.size() ? 0.5 * (xs[j] + xs[j + 1]) : xs[j] + body.cell / 2;
      } else {
        std::size_t j = xs.size() - 1 - k;
        while (j > 0 && xs[j] - xs[j - 1] < 1e-9) --j;
        xb = j > 0 ? 0.5 * (xs[j] + xs[j - 1]) : xs[j] - body.cell / 2;
      }
      int covered = 0;
      double top = 0;
      for (const auto& p : body.plan)
        if (from_max ? p.x() > xb : p.x() < xb) {
          ++covered;
          top = std::max(top, p.z());
        }
      v.covered_fraction = static_cast<double>(covered) / body.plan.size();
      const double rise = v.cover_kind == "furniture" ? 0.12 : (v.cover_kind == "debris" ? 0.06 : 0.03);
      const double cx0 = from_max ? xb : body.bounds.min.x() - 0.04;
      const double cx1 = from_max ? body.bounds.max.x() + 0.04 : xb;
      const Vector3d cover_size(cx1 - cx0, body.bounds.max.y() - body.bounds.min.y() + 0.08, top + rise);
      const Vector3d cover_centre_body(0.5 * (cx0 + cx1), 0.5 * (body.bounds.min.y() + body.bounds.max.y()),
                                       0.004 + 0.5 * (top + rise));
      // Plan footprint of body and cover in the body frame.
      const double bx0 = std::min(body.bounds.min.x(), cx0), bx1 = std::max(body.bounds.max.x(), cx1);
      const double by0 = body.bounds.min.y() - 0.04, by1 = body.bounds.max.y() + 0.04;
      bool placed = false;
      for (int tries = 0; tries < 80 && !placed; ++tries) {
        const int room = rng_.integer(1, static_cast<int>(b_.rooms.size()) - 1);
        const FloorRect& f = b_.rooms[room].floor;
        double yaw;
        Vector2d origin;
        if (v.against_wall) {
          const int wall = rng_.integer(0, 3);
          // Sitting: back (body -x) to the wall. Lying: a long side (body +-y) to the wall.
          const double gap = 0.03;
          double base_yaw = 0;
          Vector2d normal_in;  // into the room
          switch (wall) {
            case 0:
              normal_in = {0, 1};
              break;
            case 1:
              normal_in = {0, -1};
              break;
            case 2:
              normal_in = {1, 0};
              break;
            default:
              normal_in = {-1, 0};
              break;
          }
          const double nang = std::atan2(normal_in.y(), normal_in.x());
          double back;  // body-frame extent behind the origin along the into-room direction
          if (v.posture == "sitting") {
            base_yaw = nang;
            back = -bx0;
          } else if (rng_.chance(0.5)) {
            base_yaw = nang - kPi / 2;  // body +y into the room: wall on the -y side
            back = -by0;
          } else {
            base_yaw = nang + kPi / 2;  // body -y into the room
            back = by1;
          }
          yaw = base_yaw;
          const double along = rng_.uniform(0, 1);
          Vector2d wall_pt;
          switch (wall) {
            case 0:
              wall_pt = {f.x0 + along * (f.x1 - f.x0), f.y0};
              break;
            case 1:
              wall_pt = {f.x0 + along * (f.x1 - f.x0), f.y1};
              break;
            case 2:
              wall_pt = {f.x0, f.y0 + along * (f.y1 - f.y0)};
              break;
            default:
              wall_pt = {f.x1, f.y0 + along * (f.y1 - f.y0)};
              break;
          }
          origin = wall_pt + normal_in * (gap + back);
        } else {
          yaw = rng_.uniform(-kPi, kPi);
          origin = {rng_.uniform(f.x0, f.x1), rng_.uniform(f.y0, f.y1)};
        }
        const double cs = std::cos(yaw), sn = std::sin(yaw);
        auto world = [&](double x, double y) {
          return Vector2d(origin.x() + cs * x - sn * y, origin.y() + sn * x + cs * y);
        };
        Rect2 r;
        r.c = world(0.5 * (bx0 + bx1), 0.5 * (by0 + by1));
        r.half = {0.5 * (bx1 - bx0), 0.5 * (by1 - by0)};
        r.yaw = yaw;
        if (!fits(r, room, 0.3, 0.02)) continue;
        placed = true;
        take(r);
        v.room = room;
        v.pose = {origin.x(), origin.y(), yaw};
        const Vector2d bc =
            world(0.5 * (body.bounds.min.x() + body.bounds.max.x()), 0.5 * (body.bounds.min.y() + body.bounds.max.y()));
        v.centre = bc;
        // Materials and the scene lines.
        const std::string skin = v.name + "_skin", clothes = v.name + "_clothes", legs = v.name + "_legs";
        w_.material(skin + " rgb 0.85 0.65 0.55 temperature " + num(v.skin_c) + " emissivity 0.98 reflectivity 0.45");
        w_.material(clothes + " rgb " + num(rng_.uniform(0.1, 0.7)) + " " + num(rng_.uniform(0.1, 0.7)) + " " +
                    num(rng_.uniform(0.1, 0.7)) + " temperature " + num(v.clothes_c) +
                    " emissivity 0.95 reflectivity 0.30");
        w_.material(legs + " rgb " + num(rng_.uniform(0.1, 0.5)) + " " + num(rng_.uniform(0.1, 0.5)) + " " +
                    num(rng_.uniform(0.2, 0.6)) + " temperature " + num(v.legs_c) +
                    " emissivity 0.95 reflectivity 0.30");
        w_.prims += "victim " + v.name + " pose " + num(origin.x()) + " " + num(origin.y()) + " 0 " + num(yaw) +
                    " posture " + v.posture + " height " + num(v.body_length_m) + " skin " + skin + " clothes " +
                    clothes + " legs " + legs + "\n";
        std::string cover_mat;
        double cover_temp;
        if (v.cover_kind == "blanket") {
          cover_temp = rng_.uniform(24.0, 29.0);  // warmed from below
          cover_mat = warmMaterial(
              "blanket",
              num(rng_.uniform(0.2, 0.8)) + " " + num(rng_.uniform(0.2, 0.8)) + " " + num(rng_.uniform(0.2, 0.8)),
              cover_temp, 0.95);
        } else if (v.cover_kind == "debris") {
          cover_temp = cfg_.ambient_c - 1;
          cover_mat = "concrete";
        } else {
          cover_temp = cfg_.ambient_c;
          cover_mat = "wood";
        }
        v.cover_name = v.name + "_cover";
        const Vector2d cc = world(cover_centre_body.x(), cover_centre_body.y());
        w_.box(v.cover_name, Vector3d(cc.x(), cc.y(), cover_centre_body.z()), cover_size, yaw, cover_mat);
        (void)cover_temp;
      }
      if (placed) b_.victims.push_back(v);
    }
  }

  void furnish(int room) {
    const std::string kind = b_.rooms[room].kind;
    const double a = cfg_.ambient_c;
    const FloorRect& f = b_.rooms[room].floor;
    const bool corridor = room == 0;
    // Windows on the outside wall: ordinary, sun-warmed or open (cold).
    if (!corridor) {
      const int wall = outerWall(room);
      const int nw = (f.x1 - f.x0) > 4.5 ? 2 : 1;
      for (int i = 0; i < nw; ++i) {
        const double ww = rng_.uniform(0.9, 1.5);
        const double cx = f.x0 + (i + 0.5) * (f.x1 - f.x0) / nw;
        const double y = wall == 1 ? f.y1 : f.y0;
        const double r = rng_.uniform(0, 1);
        std::string kindw = r < 0.35 ? "window_sun" : (r < 0.6 ? "window_open" : "window");
        const double temp = kindw == "window_sun"    ? rng_.uniform(28.0, 38.0)
                            : kindw == "window_open" ? rng_.uniform(2.0, 12.0)
                                                     : rng_.uniform(15.0, 18.0);
        const std::string mat = kindw == "window"
                                    ? warmMaterial("glass", "0.55 0.65 0.70", temp, 0.84)
                                    : warmMaterial(kindw, kindw == "window_open" ? "0.30 0.38 0.45" : "0.70 0.75 0.80",
                                                   temp, kindw == "window_open" ? 0.98 : 0.84);
        const std::string name = w_.id(kindw);
        const Vector3d c(cx, wall == 1 ? y + 0.005 : y - 0.005, 1.45);
        w_.box(name, c, Vector3d(ww, 0.03, 1.1), 0, mat);
        addItem(b_.distractors, name, kindw, c, temp, room);
        if (kindw == "window_sun") {
          // The sun's patch on the floor in front of it.
          const double dist = rng_.uniform(1.0, 1.8);
          const Vector3d p(cx + rng_.uniform(-0.4, 0.4), wall == 1 ? y - dist : y + dist, 0.0);
          if (f.contains(p.x(), p.y(), 0.3)) {
            const double tp = rng_.uniform(28.0, 36.0);
            const std::string hn = w_.id("floor_sun");
            w_.heat += "heat_source name " + hn + " on floor centre " + num3(p) + " temperature " + num(tp) +
                       " radii " + num(rng_.uniform(0.35, 0.6)) + " " + num(rng_.uniform(0.4, 0.8)) + " 0.05\n";
            addItem(b_.distractors, hn, "floor_sun", p, tp, room);
          }
        }
        // A radiator under (some) windows.
        if (rng_.chance(0.6)) {
          const double rw = std::min(ww, rng_.uniform(0.6, 1.4));
          Rect2 rr = againstWall(room, wall, rw, 0.10, 0, 0.04);
          rr.c.x() = cx;
          if (fits(rr, room, 0.05, 0.0)) {
            const double top = rng_.uniform(45.0, 60.0);
            const std::string mat =
                warmMaterial("radiator", "0.92 0.92 0.90", top - rng_.uniform(4.0, 8.0), 0.93,
                             "temperature_field gradient temperature2 " + num(top) +
                                 " gradient_origin 0 0 0.15 gradient_axis 0 0 1 gradient_length 0.6");
            const std::string name2 = w_.id("radiator");
            const Vector3d c2 = at(rr, 0.45);
            w_.box(name2, c2, Vector3d(rw, 0.10, 0.60), rr.yaw, mat);
            take(rr);
            addItem(b_.distractors, name2, "radiator", c2, top, room);
          }
        }
      }
    }
    // A warm pipe along a wall: low (an obstacle) or under the ceiling.
    if (rng_.chance(corridor ? 0.5 : 0.35) && (!corridor || f.y1 - f.y0 > 2.0)) {
      const double temp = rng_.uniform(40.0, 70.0);
      const bool low = rng_.chance(0.5);
      const int wall = rng_.integer(0, 1);
      const double len = (f.x1 - f.x0) * rng_.uniform(0.4, 0.9);
      Rect2 pr = againstWall(room, wall, len, 0.10, rng_.uniform(0, 1), 0.03);
      if (!low || fits(pr, room, 0.05, 0.0)) {
        const std::string mat = warmMaterial("pipe", "0.55 0.45 0.35", temp, 0.90);
        const std::string name = w_.id("pipe");
        const double z = low ? 0.12 : cfg_.wall_height_m - 0.25;
        const Vector3d base(pr.c.x() - len / 2, pr.c.y(), z);
        w_.cylinder(name, base, 0.04, len, Vector3d::UnitX(), mat);
        if (low) take(pr);
        addItem(b_.distractors, name, "pipe", Vector3d(pr.c.x(), pr.c.y(), z), temp, room);
      }
    }
    if (corridor) {
      // Boxes and a cabinet along the corridor walls if it is wide enough to pass them.
      // (A band of turnable cells must stay: at least two grid rows.)
      const double depth = (f.y1 - f.y0) / 2 - r_turn_ - 0.25;
      for (int i = 0; i < 3 && depth > 0.25; ++i) {
        const double s = std::min(depth, rng_.uniform(0.3, 0.5));
        if (auto r = place(room, s, s, true, 10, rng_.integer(0, 1))) {
          const std::string n = w_.id("box");
          w_.box(n, at(*r, s / 2), Vector3d(s, s, s), r->yaw, "cardboard");
          take(*r);
          addItem(b_.furniture, n, "box", at(*r, s / 2), a, room);
        }
      }
      return;
    }
    // Per kind.
    auto shelf = [&]() {
      const double w = rng_.uniform(0.8, 1.6), d = rng_.uniform(0.35, 0.6), h = rng_.uniform(1.4, 2.0);
      if (auto r = place(room, w, d, true)) {
        const std::string n = w_.id("shelf");
        w_.box(n, at(*r, h / 2), Vector3d(w, d, h), r->yaw, rng_.chance(0.5) ? "wood" : "steel_paint");
        take(*r);
        addItem(b_.furniture, n, "shelf", at(*r, h / 2), a, room);
      }
    };
    auto boxes = [&](int n) {
      for (int i = 0; i < n; ++i) {
        const double s = rng_.uniform(0.3, 0.6);
        if (auto r = place(room, s, s * rng_.uniform(0.7, 1.0), rng_.chance(0.5))) {
          const std::string nm = w_.id("box");
          const double h = s * rng_.uniform(0.6, 1.0);
          w_.box(nm, at(*r, h / 2), Vector3d(2 * r->half.x(), 2 * r->half.y(), h), r->yaw, "cardboard");
          take(*r);
          addItem(b_.furniture, nm, "box", at(*r, h / 2), a, room);
        }
      }
    };
    auto onTable = [&](const Rect2& r, double top_z, int items) {
      for (int i = 0; i < items; ++i) {
        const Vector2d p =
            inRect(r, rng_.uniform(-0.8, 0.8) * (r.half.x() - 0.12), rng_.uniform(-0.8, 0.8) * (r.half.y() - 0.10));
        const double u = rng_.uniform(0, 1);
        if (u < 0.35) {
          const double temp = rng_.uniform(55.0, 75.0);
          const std::string n = w_.id("cup_hot");
          w_.cylinder(n, Vector3d(p.x(), p.y(), top_z), 0.04, 0.10, Vector3d::UnitZ(),
                      warmMaterial("cup", "0.90 0.90 0.88", temp, 0.92));
          addItem(b_.distractors, n, "cup_hot", Vector3d(p.x(), p.y(), top_z + 0.05), temp, room);
        } else if (u < 0.6) {
          const double temp = rng_.uniform(4.0, 8.0);
          const std::string n = w_.id("drink_cold");
          w_.cylinder(n, Vector3d(p.x(), p.y(), top_z), 0.033, 0.12, Vector3d::UnitZ(),
                      warmMaterial("can", "0.75 0.10 0.10", temp, 0.90));
          addItem(b_.distractors, n, "drink_cold", Vector3d(p.x(), p.y(), top_z + 0.06), temp, room);
        } else {
          const double temp = rng_.uniform(30.0, 40.0);
          const std::string n = w_.id("laptop");
          const std::string mat = warmMaterial("laptop", "0.15 0.15 0.17", temp, 0.90);
          w_.box(n, Vector3d(p.x(), p.y(), top_z + 0.01), Vector3d(0.33, 0.23, 0.02), r.yaw, mat);
          // The screen, tilted back 20 deg from vertical at the base's rear edge.
          const Vector2d s = p + Vector2d(std::sin(r.yaw), -std::cos(r.yaw)) * 0.10;
          w_.boxRpy(n + "_screen", Vector3d(s.x(), s.y(), top_z + 0.13), Vector3d(0.33, 0.01, 0.23),
                    Vector3d(0.35, 0, r.yaw), warmMaterial("screen", "0.05 0.05 0.08", temp - 3, 0.90));
          addItem(b_.distractors, n, "laptop", Vector3d(p.x(), p.y(), top_z + 0.01), temp, room);
        }
      }
    };
    auto table = [&](bool wall, int items) {
      const double w = rng_.uniform(1.0, 1.6), d = rng_.uniform(0.6, 0.9), h = 0.74;
      if (auto r = place(room, w, d, wall)) {
        const std::string n = w_.id("table");
        w_.box(n, at(*r, h - 0.02), Vector3d(w, d, 0.04), r->yaw, "wood");
        for (int i = 0; i < 4; ++i) {
          const Vector2d l = inRect(*r, (i % 2 ? 1 : -1) * (w / 2 - 0.05), (i / 2 ? 1 : -1) * (d / 2 - 0.05));
          w_.cylinder(n + "_leg" + std::to_string(i + 1), Vector3d(l.x(), l.y(), 0), 0.025, h - 0.04, Vector3d::UnitZ(),
                      "steel_paint");
        }
        take(*r);
        addItem(b_.furniture, n, "table", at(*r, h), a, room);
        onTable(*r, h, items);
      }
    };
    auto chair = [&]() {
      const bool toppled = rng_.chance(0.3);
      if (toppled) {
        if (auto r = place(room, 0.45, 0.9, false)) {
          const std::string n = w_.id("chair");
          w_.box(n, at(*r, 0.225), Vector3d(0.45, 0.9, 0.45), r->yaw, "wood");
          take(*r);
          addItem(b_.furniture, n, "chair_toppled", at(*r, 0.225), a, room);
        }
        return;
      }
      if (auto r = place(room, 0.45, 0.45, false)) {
        const std::string n = w_.id("chair");
        w_.box(n, at(*r, 0.45), Vector3d(0.45, 0.45, 0.04), r->yaw, "wood");
        const Vector2d bk = inRect(*r, 0, -0.205);
        w_.box(n + "_back", Vector3d(bk.x(), bk.y(), 0.70), Vector3d(0.45, 0.04, 0.46), r->yaw, "wood");
        for (int i = 0; i < 4; ++i) {
          const Vector2d l = inRect(*r, (i % 2 ? 1 : -1) * 0.19, (i / 2 ? 1 : -1) * 0.19);
          w_.cylinder(n + "_leg" + std::to_string(i + 1), Vector3d(l.x(), l.y(), 0), 0.02, 0.43, Vector3d::UnitZ(),
                      "steel_paint");
        }
        take(*r);
        addItem(b_.furniture, n, "chair", at(*r, 0.45), a, room);
      }
    };
    auto lamp = [&]() {
      if (auto r = place(room, 0.36, 0.36, rng_.chance(0.6))) {
        const double temp = rng_.uniform(40.0, 60.0);
        const std::string n = w_.id("lamp");
        w_.cylinder(n + "_base", at(*r, 0), 0.15, 0.03, Vector3d::UnitZ(), "steel_paint");
        w_.cylinder(n + "_pole", at(*r, 0.03), 0.015, 1.35, Vector3d::UnitZ(), "steel_paint");
        w_.cylinder(n, at(*r, 1.38), 0.17, 0.25, Vector3d::UnitZ(),
                    warmMaterial("lampshade", "0.95 0.90 0.75", temp, 0.92));
        take(*r);
        addItem(b_.distractors, n, "lamp", at(*r, 1.5), temp, room);
      }
    };
    auto machine = [&]() {
      const double w = rng_.uniform(0.8, 1.4), d = rng_.uniform(0.5, 0.8), h = rng_.uniform(0.6, 1.2);
      if (auto r = place(room, w, d, rng_.chance(0.5))) {
        const double top = rng_.uniform(45.0, 60.0);
        const std::string mat =
            warmMaterial("machine", "0.20 0.45 0.25", rng_.uniform(30.0, 38.0), 0.90,
                         "temperature_field gradient temperature2 " + num(top) +
                             " gradient_origin 0 0 0 gradient_axis 0 0 1 gradient_length " + num(h));
        const std::string n = w_.id("machine");
        w_.box(n, at(*r, h / 2), Vector3d(w, d, h), r->yaw, mat);
        take(*r);
        addItem(b_.distractors, n, "machine", at(*r, h / 2), top, room);
        if (rng_.chance(0.6)) {
          const double et = rng_.uniform(55.0, 80.0);
          const std::string en = w_.id("exhaust");
          w_.cylinder(en, at(*r, h), 0.05, 0.4, Vector3d::UnitZ(), warmMaterial("exhaust", "0.30 0.30 0.32", et, 0.85));
          addItem(b_.distractors, en, "exhaust", at(*r, h + 0.2), et, room);
        }
      }
    };
    auto fridge = [&]() {
      if (auto r = place(room, 0.6, 0.65, true)) {
        const std::string n = w_.id("fridge");
        w_.box(n, at(*r, 0.9), Vector3d(0.6, 0.65, 1.8), r->yaw,
               warmMaterial("fridge", "0.92 0.92 0.92", a + rng_.uniform(1.0, 4.0), 0.90));
        take(*r);
        addItem(b_.distractors, n, "machine", at(*r, 0.9), a + 4, room);
      }
    };
    auto couch = [&](const std::string& what) {
      const double w = rng_.uniform(1.8, 2.1), d = rng_.uniform(0.8, 0.95), h = rng_.uniform(0.42, 0.55);
      if (auto r = place(room, w, d, true)) {
        const std::string n = w_.id(what);
        w_.box(n, at(*r, h / 2), Vector3d(w, d, h), r->yaw, "fabric");
        const Vector2d bk = inRect(*r, 0, -d / 2 + 0.08);
        w_.box(n + "_back", Vector3d(bk.x(), bk.y(), h + 0.2), Vector3d(w, 0.16, 0.4), r->yaw, "fabric");
        take(*r);
        addItem(b_.furniture, n, what, at(*r, h / 2), a, room);
      }
    };
    auto pet = [&]() {
      const double len = rng_.uniform(0.35, 0.6), rad = rng_.uniform(0.09, 0.14);
      if (auto r = place(room, len + 0.2, 2 * rad + 0.05, false)) {
        const std::string mat = warmMaterial("fur", "0.45 0.32 0.20", 38.0, 0.98);
        const std::string n = w_.id("pet");
        const double cs = std::cos(r->yaw), sn = std::sin(r->yaw);
        const Vector3d ax(cs, sn, 0);
        const Vector3d base = at(*r, rad) - ax * (len / 2 + 0.05);
        w_.cylinder(n, base, rad, len, ax, mat);
        w_.sphere(n + "_head", base + ax * (len + 0.06) + Vector3d(0, 0, 0.04), rad * 0.7, mat);
        take(*r);
        addItem(b_.distractors, n, "pet", at(*r, rad), 38.0, room);
      }
    };
    auto debris = [&](int n) {
      for (int i = 0; i < n; ++i) {
        const double sx = rng_.uniform(0.2, 0.5), sy = rng_.uniform(0.15, 0.4), sz = rng_.uniform(0.1, 0.3);
        if (auto r = place(room, sx, sy, false)) {
          const std::string nm = w_.id("debris");
          w_.box(nm, at(*r, sz / 2), Vector3d(sx, sy, sz), r->yaw, "concrete");
          take(*r);
          addItem(b_.furniture, nm, "debris", at(*r, sz / 2), a - 1, room);
        }
      }
    };
    if (kind == "office") {
      table(true, rng_.integer(1, 3));
      chair();
      shelf();
      boxes(rng_.integer(0, 2));
      if (rng_.chance(0.5)) lamp();
    } else if (kind == "living") {
      couch("sofa");
      table(false, rng_.integer(1, 3));
      lamp();
      if (rng_.chance(0.7)) pet();
      shelf();
    } else if (kind == "kitchen") {
      fridge();
      table(false, rng_.integer(1, 3));
      chair();
      chair();
      if (auto r = place(room, rng_.uniform(1.5, 2.4), 0.6, true)) {
        const std::string n = w_.id("counter");
        w_.box(n, at(*r, 0.45), Vector3d(2 * r->half.x(), 0.6, 0.9), r->yaw, "wood");
        take(*r);
        addItem(b_.furniture, n, "counter", at(*r, 0.9), a, room);
        onTable(*r, 0.9, rng_.integer(1, 2));
      }
    } else if (kind == "storage") {
      shelf();
      shelf();
      boxes(rng_.integer(2, 5));
    } else if (kind == "machine") {
      machine();
      if (rng_.chance(0.5)) machine();
      boxes(rng_.integer(0, 2));
    } else {  // bedroom
      couch("bed");
      shelf();
      if (rng_.chance(0.5)) lamp();
      if (rng_.chance(0.3)) pet();
    }
    debris(rng_.integer(0, 2));
  }

  // ---- clearance grid and tour ----------------------------------------------------------------
  double clearance(const Vector2d& p) const {
    double best = 1e9;
    for (const Footprint& f : foot_) {
      if (!f.obstacle) continue;
      if ((f.rect.c - p).norm() - f.rect.radius() > best) continue;
      best = std::min(best, f.rect.distance(p));
    }
    return best;
  }

  // Every point of the segment at least r from everything: the grid gives a lower bound
  // (clearance is 1-Lipschitz: d(p) >= d(cell centre) - |p - centre|), exact where it is not
  // enough. Samples every 4 cm, so the gap between samples costs at most 2 cm more; r_drive
  // keeps 12 cm of margin.
  bool segmentClear(const Vector2d& a, const Vector2d& b, double r) const {
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.04)));
    for (int i = 0; i <= n; ++i) {
      const Vector2d p = a + (b - a) * (static_cast<double>(i) / n);
      const auto [ci, cj] = cellOf(p);
      if (clear_[idx(ci, cj)] - (p - cellCentre(ci, cj)).norm() >= r) continue;
      if (clearance(p) < r) return false;
    }
    return true;
  }

  void buildGrid() {
    Aabb all;
    for (const Footprint& f : foot_)
      for (const Vector2d& c : f.rect.corners()) all.extend(Vector3d(c.x(), c.y(), 0));
    gx0_ = all.min.x();
    gy0_ = all.min.y();
    nx_ = static_cast<int>(std::ceil((all.max.x() - gx0_) / cell_)) + 1;
    ny_ = static_cast<int>(std::ceil((all.max.y() - gy0_) / cell_)) + 1;
    clear_.assign(static_cast<std::size_t>(nx_) * ny_, 0.0);
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) clear_[idx(i, j)] = clearance(cellCentre(i, j));
  }
  std::size_t idx(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }
  Vector2d cellCentre(int i, int j) const { return {gx0_ + (i + 0.5) * cell_, gy0_ + (j + 0.5) * cell_}; }
  std::pair<int, int> cellOf(const Vector2d& p) const {
    return {std::clamp(static_cast<int>(std::floor((p.x() - gx0_) / cell_)), 0, nx_ - 1),
            std::clamp(static_cast<int>(std::floor((p.y() - gy0_) / cell_)), 0, ny_ - 1)};
  }
  bool turnable(int i, int j) const { return clear_[idx(i, j)] >= r_turn_; }

  // A* over turnable cells; cost = length + a penalty for passing close to things.
  std::optional<std::vector<Vector2d>> astar(const Vector2d& from, const Vector2d& to) const {
    const auto [si, sj] = cellOf(from);
    const auto [ti, tj] = cellOf(to);
    if (!turnable(si, sj) || !turnable(ti, tj)) return std::nullopt;
    const std::size_t n = clear_.size();
    std::vector<double> g(n, std::numeric_limits<double>::infinity());
    std::vector<int> parent(n, -1);
    using Q = std::pair<double, int>;
    std::priority_queue<Q, std::vector<Q>, std::greater<Q>> open;
    const int s = static_cast<int>(idx(si, sj)), t = static_cast<int>(idx(ti, tj));
    g[s] = 0;
    auto h = [&](int k) {
      const int i = k % nx_, j = k / nx_;
      return cell_ * std::hypot(i - ti, j - tj);
    };
    open.push({h(s), s});
    while (!open.empty()) {
      const auto [f, k] = open.top();
      open.pop();
      if (k == t) break;
      if (f > g[k] + h(k) + 1e-9) continue;
      const int i = k % nx_, j = k / nx_;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj) continue;
          const int a = i + di, bb = j + dj;
          if (a < 0 || bb < 0 || a >= nx_ || bb >= ny_ || !turnable(a, bb)) continue;
          const int m = static_cast<int>(idx(a, bb));
          const double step = cell_ * std::hypot(di, dj) * (1.0 + 2.0 * std::max(0.0, 1.2 - clear_[m]));
          if (g[k] + step < g[m]) {
            g[m] = g[k] + step;
            parent[m] = k;
            open.push({g[m] + h(m), m});
          }
        }
    }
    if (parent[t] < 0 && s != t) return std::nullopt;
    std::vector<Vector2d> cells;
    for (int k = t; k != s; k = parent[k]) cells.push_back(cellCentre(k % nx_, k / nx_));
    std::reverse(cells.begin(), cells.end());
    // String pulling: from each vertex, the farthest later one in a clear straight line.
    std::vector<Vector2d> pts;
    pts.push_back(from);
    for (const Vector2d& c : cells) pts.push_back(c);
    pts.push_back(to);
    std::vector<Vector2d> out;
    std::size_t i = 0;
    while (i + 1 < pts.size()) {
      std::size_t j = i + 1;
      while (j + 1 < pts.size() && segmentClear(pts[i], pts[j + 1], r_drive_)) ++j;
      out.push_back(pts[j]);
      i = j;
    }
    return out;
  }

  // Turnable cells reachable from p (flood fill), as a mask.
  std::vector<char> component(const Vector2d& p) const {
    std::vector<char> seen(clear_.size(), 0);
    const auto [si, sj] = cellOf(p);
    if (!turnable(si, sj)) return seen;
    std::vector<int> stack{static_cast<int>(idx(si, sj))};
    seen[stack[0]] = 1;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const int i = k % nx_, j = k / nx_;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, bb = j + dj;
          if (a < 0 || bb < 0 || a >= nx_ || bb >= ny_ || !turnable(a, bb)) continue;
          const int m = static_cast<int>(idx(a, bb));
          if (!seen[m]) {
            seen[m] = 1;
            stack.push_back(m);
          }
        }
    }
    return seen;
  }

  // Viewpoints: a lattice over the room, each moved to the nearest turnable reachable cell.
  // In snake order (rows along x, alternating), from the row and the end nearest the door.
  std::vector<Vector2d> viewpoints(int room, const std::vector<char>& comp, const Vector2d& door) const {
    const FloorRect& f = b_.rooms[room].floor;
    const double s = cfg_.view_spacing_m;
    const int nx = std::max(1, static_cast<int>(std::round((f.x1 - f.x0) / s)));
    const int ny = std::max(1, static_cast<int>(std::round((f.y1 - f.y0) / s)));
    const bool rows_down = std::abs(door.y() - f.y1) < std::abs(door.y() - f.y0);
    const bool first_left = std::abs(door.x() - f.x0) < std::abs(door.x() - f.x1);
    std::vector<Vector2d> out;
    for (int jj = 0; jj < ny; ++jj)
      for (int ii = 0; ii < nx; ++ii) {
        const int j = rows_down ? ny - 1 - jj : jj;
        const int i = ((jj % 2 == 0) == first_left) ? ii : nx - 1 - ii;
        const Vector2d want(f.x0 + (i + 0.5) * (f.x1 - f.x0) / nx, f.y0 + (j + 0.5) * (f.y1 - f.y0) / ny);
        double best = 1e9;
        std::optional<Vector2d> got;
        // The nearest cell of the room the robot can reach and turn on.
        const auto [ai, aj] = cellOf(Vector2d(f.x0, f.y0));
        const auto [zi, zj] = cellOf(Vector2d(f.x1, f.y1));
        for (int bb = aj; bb <= zj; ++bb)
          for (int a = ai; a <= zi; ++a) {
            if (!comp[idx(a, bb)]) continue;
            const Vector2d c = cellCentre(a, bb);
            if (!f.contains(c.x(), c.y())) continue;
            const double d = (c - want).norm();
            if (d < best) {
              best = d;
              got = c;
            }
          }
        bool dup = false;
        for (const Vector2d& o : out) dup = dup || (got && (o - *got).norm() < 0.6);
        if (got && !dup) out.push_back(*got);
      }
    return out;
  }

  bool tour() {
    buildGrid();
    std::vector<Vector2d> wp;
    Vector2d here = b_.start.head<2>();
    auto go = [&](const Vector2d& to) -> bool {
      if ((to - here).norm() < 0.02) return true;
      const auto seg = astar(here, to);
      if (!seg) return false;
      for (const Vector2d& p : *seg) wp.push_back(p);
      here = to;
      return true;
    };
    // Rooms in the order their corridor doors come along the corridor.
    std::vector<const GeneratedDoor*> doors;
    for (const GeneratedDoor& d : b_.doors)
      if (d.room_a == 0) doors.push_back(&d);
    std::stable_sort(doors.begin(), doors.end(),
                     [](const auto* a, const auto* c) { return a->centre.x() < c->centre.x(); });
    room_marks_.clear();
    view_marks_.clear();
    for (const GeneratedDoor* d : doors) {
      if (!go(d->approach_a)) {
        why_ = "the corridor side of " + b_.rooms[d->room_b].name + "'s door is cut off";
        return false;
      }
      if (!segmentClear(d->approach_a, d->approach_b, r_drive_)) {
        why_ = b_.rooms[d->room_b].name + "'s door is blocked";
        return false;
      }
      wp.push_back(d->approach_b);
      here = d->approach_b;
      room_marks_.push_back({wp.size() - 1, d->room_b});
      const auto comp = component(d->approach_b);
      // Furniture or victims must not cut the room in two: more than 1 m2 of floor the robot
      // could turn on but not reach from the door, and the contents are drawn again.
      {
        const FloorRect& f = b_.rooms[d->room_b].floor;
        const auto [ai, aj] = cellOf(Vector2d(f.x0, f.y0));
        const auto [zi, zj] = cellOf(Vector2d(f.x1, f.y1));
        int cut_off = 0;
        for (int bb = aj; bb <= zj; ++bb)
          for (int a = ai; a <= zi; ++a)
            if (turnable(a, bb) && !comp[idx(a, bb)] && f.contains(cellCentre(a, bb).x(), cellCentre(a, bb).y()))
              ++cut_off;
        if (cut_off * cell_ * cell_ > 1.0) {
          why_ = b_.rooms[d->room_b].name + " is cut in two";
          return false;
        }
      }
      auto views = viewpoints(d->room_b, comp, d->approach_b);
      // Coverage: every bit of free floor within 3.9 m of a viewpoint (the tests ask 4 m of
      // the scene's floor), or the contents are drawn again.
      {
        const FloorRect& f = b_.rooms[d->room_b].floor;
        const auto [ai, aj] = cellOf(Vector2d(f.x0, f.y0));
        const auto [zi, zj] = cellOf(Vector2d(f.x1, f.y1));
        for (int bb = aj; bb <= zj; ++bb)
          for (int a = ai; a <= zi; ++a) {
            const Vector2d c = cellCentre(a, bb);
            if (!f.contains(c.x(), c.y()) || clear_[idx(a, bb)] < 0.05) continue;
            double best = (c - d->approach_b).norm();
            for (const Vector2d& v : views) best = std::min(best, (c - v).norm());
            if (best > 3.9) {
              why_ = b_.rooms[d->room_b].name + " is not covered";
              return false;
            }
          }
      }
      for (const Vector2d& v : views)  // one that cannot be reached is left out
        if (go(v) && !wp.empty() && (wp.back() - v).norm() < 0.02) view_marks_.push_back(wp.size() - 1);
      if (!go(d->approach_b)) {
        why_ = "no way back to " + b_.rooms[d->room_b].name + "'s door";
        return false;
      }
      wp.push_back(d->approach_a);
      here = d->approach_a;
    }
    const FloorRect& cor = b_.rooms[0].floor;
    if (!go(Vector2d(cor.x1 - 0.85, 0.0))) {
      why_ = "the corridor's end is cut off";
      return false;
    }
    // Drop repeats (a waypoint on the current position has no heading).
    std::vector<Vector2d> clean;
    Vector2d last = b_.start.head<2>();
    std::vector<std::size_t> remap(wp.size(), 0);
    for (std::size_t i = 0; i < wp.size(); ++i) {
      if ((wp[i] - last).norm() >= 0.02) {
        clean.push_back(wp[i]);
        last = wp[i];
      }
      remap[i] = clean.empty() ? 0 : clean.size() - 1;
    }
    for (auto& m : room_marks_) m.first = remap[m.first];
    for (auto& m : view_marks_) m = remap[m];
    // Merge a waypoint into the straight line through it (no turn there, no room marker), so
    // long straight runs stay one segment.
    std::vector<char> marked(clean.size(), 0);
    for (const auto& m : room_marks_) marked[m.first] = 1;
    std::vector<Vector2d> merged;
    std::vector<std::size_t> remap2(clean.size(), 0);
    Vector2d before = b_.start.head<2>();
    for (std::size_t i = 0; i < clean.size(); ++i) {
      if (i + 1 < clean.size() && !marked[i]) {
        const Vector2d d1 = clean[i] - before, d2 = clean[i + 1] - clean[i];
        const double cross = d1.x() * d2.y() - d1.y() * d2.x();
        if (d1.dot(d2) > 0 && std::abs(cross) < 0.01 * d1.norm() * d2.norm()) {
          remap2[i] = merged.size();  // the next kept waypoint
          continue;
        }
      }
      merged.push_back(clean[i]);
      remap2[i] = merged.size() - 1;
      before = clean[i];
    }
    for (auto& m : room_marks_) m.first = remap2[m.first];
    // A viewpoint merged into a straight line is no waypoint of its own: no stop there.
    std::vector<std::size_t> views_kept;
    for (const std::size_t m : view_marks_)
      if ((merged[remap2[m]] - clean[m]).norm() < 0.02) views_kept.push_back(remap2[m]);
    view_marks_ = views_kept;
    b_.waypoints = merged;
    return true;
  }

  // ---- climbables -----------------------------------------------------------------------------
  // False if there is nothing both to pitch and to roll on (the contents are drawn again).
  bool climbables() {
    if (climb_max_ < 0.03) return true;
    const auto& w = b_.waypoints;
    std::vector<std::pair<double, std::size_t>> segs;  // (length, index of its end waypoint)
    Vector2d prev = b_.start.head<2>();
    for (std::size_t i = 0; i < w.size(); ++i) {
      segs.push_back({(w[i] - prev).norm(), i});
      prev = w[i];
    }
    // Long segments first (deterministic order: length, then index).
    std::stable_sort(segs.begin(), segs.end(), [](const auto& a, const auto& c) { return a.first > c.first; });
    const int want = 2 + static_cast<int>(b_.rooms.size()) / 2;
    int placed = 0, pitch = 0, roll = 0;
    std::vector<Vector2d> centres;
    // First pass: 1.1 m from the segment's ends; second pass (only for what is still missing:
    // a pitch and a roll): just outside the circle the robot sweeps turning there.
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& [len, i] : segs) {
        if (placed >= want) break;
        if (pass == 1 && pitch > 0 && roll > 0) break;
        const double margin = pass == 0 ? 1.1 : r_turn_ + 0.02;
        if (len < 2 * margin + 0.3) break;
        const Vector2d a = i == 0 ? b_.start.head<2>() : w[i - 1], c = w[i];
        const Vector2d dir = (c - a) / len;
        const Vector2d left(-dir.y(), dir.x());
        const double yaw = std::atan2(dir.y(), dir.x());
        // Which kind: the first two make sure there is something to pitch on and to roll on.
        std::string kind;
        if (pass == 1 && pitch > 0)
          kind = "rubble";
        else if (pitch == 0)
          kind = rng_.chance(0.5) ? "step" : "ramp";
        else if (roll == 0)
          kind = "rubble";
        else
          kind = rng_.pick(std::vector<std::string>{"step", "ramp", "rubble"});
        double along_len;  // footprint length along the segment
        double h = rng_.uniform(0.06, climb_max_);
        const double slope = rng_.uniform(0.2, std::max(0.2, cfg_.max_ramp_slope_rad));
        const double top_len = rng_.uniform(0.5, 0.8);
        if (kind == "ramp") h = rng_.uniform(0.05, std::min(0.10, climb_max_));
        if (kind == "step")
          along_len = rng_.uniform(0.6, 1.0);
        else if (kind == "ramp")
          along_len = 2 * h / std::tan(slope) + top_len;
        else
          along_len = rng_.uniform(0.3, 0.45);
        if (kind == "rubble") h = rng_.uniform(0.04, std::min(0.10, climb_max_));
        const double s0 = margin, s1 = len - margin - along_len;
        if (s1 <= s0) continue;
        // A few positions along the segment, both sides for rubble, narrower steps if need be.
        std::optional<Rect2> got;
        Vector2d mid;
        for (int tries = 0; tries < 12 && !got; ++tries) {
          const double s = rng_.uniform(s0, s1);
          mid = a + dir * (s + along_len / 2);
          bool near = false;
          for (const Vector2d& p : centres) near = near || (p - mid).norm() < 2.0;
          if (near) continue;
          Rect2 r;
          r.c = mid;
          r.yaw = yaw;
          if (kind == "rubble") {
            const double side = tries % 2 ? 1.0 : -1.0;
            r.c = mid + left * side * 0.5 * cfg_.robot.axis_length_m;
            r.half = {along_len / 2, 0.11};
          } else {
            const double width = std::min(1.2, 2 * half_width_ + 0.5) - 0.05 * (tries / 3);
            r.half = {along_len / 2, width / 2};
          }
          // Clear of everything, and of the circles the robot sweeps turning on a waypoint.
          bool clear = true;
          for (const Footprint& f : foot_)
            if (overlaps(r, f.rect, 0.05)) clear = false;
          for (const Vector2d& p : w)
            if (r.distance(p) < r_turn_) clear = false;
          if (r.distance(b_.start.head<2>()) < r_turn_) clear = false;
          if (clear) got = r;
        }
        if (!got) continue;
        const Vector2d centre = got->c;
        const double width = 2 * got->half.y();
        const Rect2 r = *got;
        const std::string name = w_.id(kind);
        if (kind == "step") {
          w_.box(name, Vector3d(centre.x(), centre.y(), h / 2), Vector3d(along_len, width, h), yaw, "concrete");
          ++pitch;
        } else if (kind == "rubble") {
          w_.box(name, Vector3d(centre.x(), centre.y(), h / 2), Vector3d(along_len, width, h),
                 yaw + rng_.uniform(-0.1, 0.1), "concrete");
          ++roll;
        } else {
          // A prism: up slope, flat top, down slope; local x along the path.
          const double run = h / std::tan(slope);
          const double x0 = -along_len / 2, x1 = x0 + run, x2 = x1 + top_len, x3 = x2 + run;
          const double y = width / 2;
          w_.prims += "mesh name " + name + " material plywood pose " + num(centre.x()) + " " + num(centre.y()) +
                      " 0 0 0 " + num(yaw) + "\n";
          const double xs[4] = {x0, x1, x2, x3}, zs[4] = {0, h, h, 0};
          for (int sgn = -1; sgn <= 1; sgn += 2)
            for (int k = 0; k < 4; ++k) w_.prims += "  v " + num(xs[k]) + " " + num(sgn * y) + " " + num(zs[k]) + "\n";
          // Vertices 1-4 on the right (-y), 5-8 on the left (+y).
          w_.prims +=
              "  f 1 2 3 4\n  f 8 7 6 5\n  f 1 5 6 2\n  f 2 6 7 3\n  f 3 7 8 4\n  f 4 8 5 1\n"
              "end\n";
          ++pitch;
          (void)x3;
        }
        centres.push_back(mid);
        take(r, false);
        GeneratedItem it{name, kind, Vector3d(centre.x(), centre.y(), h), cfg_.ambient_c - 1, 0};
        for (std::size_t k = 0; k < b_.rooms.size(); ++k)
          if (b_.rooms[k].floor.contains(centre.x(), centre.y())) it.room = static_cast<int>(k);
        b_.climbables.push_back(it);
        ++placed;
      }
    if (pitch == 0 || roll == 0) {
      why_ = "no straight stretch takes a step or ramp and rubble";
      return false;
    }
    return true;
  }

  // ---- output ---------------------------------------------------------------------------------
  void write() {
    const double t = cfg_.wall_thickness_m;
    Aabb all;
    for (const GeneratedRoom& r : b_.rooms) {
      all.extend(Vector3d(r.floor.x0 - t, r.floor.y0 - t, 0));
      all.extend(Vector3d(r.floor.x1 + t, r.floor.y1 + t, 0));
    }
    const Vector3d c = 0.5 * (all.min + all.max), sz = all.max - all.min;
    std::string shell;
    shell += "box name floor centre " + num(c.x()) + " " + num(c.y()) + " -0.1 size " + num(sz.x()) + " " +
             num(sz.y()) + " 0.2 material floor\n";
    shell += "box name ceiling centre " + num(c.x()) + " " + num(c.y()) + " " + num(cfg_.wall_height_m + 0.1) +
             " size " + num(sz.x()) + " " + num(sz.y()) + " 0.2 material ceiling\n";
    std::string head;
    head += "# Generated by rc::sim::generateBuilding (tools/rc scene generate --seed " + std::to_string(cfg_.seed) +
            "); docs/scenes.md, \"Generated buildings\".\n";
    head += "# " + std::to_string(b_.rooms.size() - 1) + " rooms off a corridor, " + num(b_.floor_area_m2) +
            " m2 of floor, " + std::to_string(b_.victims.size()) + " victims, " +
            std::to_string(b_.distractors.size()) + " warm/cold distractors, " + std::to_string(b_.climbables.size()) +
            " climbables.\n";
    for (const GeneratedRoom& r : b_.rooms)
      head += "#   " + r.name + " (" + r.kind + ") x " + num(r.floor.x0) + ".." + num(r.floor.x1) + ", y " +
              num(r.floor.y0) + ".." + num(r.floor.y1) + "\n";
    for (const GeneratedVictim& v : b_.victims)
      head += "#   victim " + v.name + ": " + v.posture + ", " + num(v.body_length_m) + " m, in " +
              b_.rooms[v.room].name + ", skin " + num(v.skin_c) + " C, clothes " + num(v.clothes_c) + " C, legs " +
              num(v.legs_c) + " C, " + num(100 * v.covered_fraction) + " % under " + v.cover_kind +
              (v.against_wall ? ", against a wall" : "") + "\n";
    head += "scene " + b_.name + "\nversion 1\n\nenvironment ambient " + num(cfg_.ambient_c) + "\n\n";
    b_.scene_text = head + w_.materials + "\n" + shell + w_.prims + (w_.heat.empty() ? "" : "\n" + w_.heat);

    std::string p;
    p += "# Generated with " + b_.name + ".scene (seed " + std::to_string(cfg_.seed) +
         "): a tour of the corridor and every room for the " + cfg_.robot.name + ".\n";
    p += "version 1\npath " + b_.name + "\nscene " + b_.name + "\nrobot " + cfg_.robot.name + "\n";
    p += "start " + num(b_.start.x()) + " " + num(b_.start.y()) + " " + num(b_.start.z()) + "\n";
    p += "speed " + num(cfg_.drive_speed_m_s) + "\nturnrate " + num(cfg_.turn_rate_rad_s) + "\n\nscan start\n";
    std::size_t m = 0;
    std::vector<char> view(b_.waypoints.size(), 0);
    for (const std::size_t v : view_marks_) view[v] = 1;
    for (std::size_t i = 0; i < b_.waypoints.size(); ++i) {
      p += "waypoint " + num(b_.waypoints[i].x()) + " " + num(b_.waypoints[i].y()) + "\n";
      if (view[i] && cfg_.view_wait_s > 0) p += "wait " + num(cfg_.view_wait_s) + "\n";
      while (m < room_marks_.size() && room_marks_[m].first == i)
        p += "scan " + b_.rooms[room_marks_[m++].second].name + "\n";
    }
    b_.path_text = p;
  }

  BuildingConfig cfg_;
  Rng rng_;
  Building b_;
  Writer w_;
  std::vector<Footprint> foot_;
  std::vector<Circle> keep_out_;
  std::vector<std::pair<std::size_t, int>> room_marks_;  // waypoint index, room entered
  std::vector<std::size_t> view_marks_;                  // waypoint indices of the rooms' viewpoints
  int north_ = 0;
  std::string why_;  // why the last tour failed
  double door_h_ = 2.05;
  double r_turn_ = 0.6, r_drive_ = 0.33, half_width_ = 0.215, climb_max_ = 0.15;
  // Clearance grid.
  double cell_ = 0.1, gx0_ = 0, gy0_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<double> clear_;
};

}  // namespace

void BuildingConfig::validate() const {
  auto bad = [](const std::string& f, const std::string& why) {
    throw std::invalid_argument("BuildingConfig." + f + " " + why);
  };
  if (min_rooms < 1 || min_rooms > 8) bad("min_rooms", "must be in [1, 8]");
  if (max_rooms < min_rooms || max_rooms > 8) bad("max_rooms", "must be in [min_rooms, 8]");
  if (!(min_floor_area_m2 > 0)) bad("min_floor_area_m2", "must be > 0");
  if (!(max_floor_area_m2 >= min_floor_area_m2)) bad("max_floor_area_m2", "must be >= min_floor_area_m2");
  if (min_victims < 0) bad("min_victims", "must be >= 0");
  if (max_victims < min_victims || max_victims > 2 * max_rooms)
    bad("max_victims", "must be in [min_victims, 2 * max_rooms]");
  if (!(min_body_length_m >= 0.3 && min_body_length_m <= 2.5)) bad("min_body_length_m", "must be in [0.3, 2.5] m");
  if (!(max_body_length_m >= min_body_length_m && max_body_length_m <= 2.5))
    bad("max_body_length_m", "must be in [min_body_length_m, 2.5] m");
  if (!(wall_height_m >= 2.2 && wall_height_m <= 5)) bad("wall_height_m", "must be in [2.2, 5] m");
  if (!(wall_thickness_m > 0 && wall_thickness_m <= 0.5)) bad("wall_thickness_m", "must be in (0, 0.5] m");
  if (!(ambient_c > -50 && ambient_c < 60)) bad("ambient_c", "must be in (-50, 60) degC");
  robot.validate();
  if (!(drive_speed_m_s > 0 && drive_speed_m_s <= robot.max_advance_m_s))
    bad("drive_speed_m_s", "must be in (0, robot.max_advance_m_s]");
  if (!(turn_rate_rad_s > 0 && turn_rate_rad_s <= robot.max_rotation_rad_s))
    bad("turn_rate_rad_s", "must be in (0, robot.max_rotation_rad_s]");
  if (!(view_spacing_m > 0.5 && view_spacing_m < 100)) bad("view_spacing_m", "must be > 0.5 m");
  if (!(view_wait_s >= 0 && view_wait_s <= 600)) bad("view_wait_s", "must be in [0, 600] s");
  if (!(max_climb_height_m >= 0 && max_climb_height_m <= 0.5)) bad("max_climb_height_m", "must be in [0, 0.5] m");
  if (!(max_ramp_slope_rad > 0 && max_ramp_slope_rad <= 0.6)) bad("max_ramp_slope_rad", "must be in (0, 0.6] rad");
}

Building generateBuilding(const BuildingConfig& config, const std::string& name) {
  config.validate();
  if (name.empty() || name.find_first_of(" \t\"#") != std::string::npos)
    throw std::invalid_argument("building name must be one token without '#' or quotes");
  return Generator(config, name).run();
}

}  // namespace rc::sim
