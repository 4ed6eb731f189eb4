// rc-experiment-victims: one generated building (rc::sim::generateBuilding, docs/scenes.md), the
// shipped victim pipeline in one process, scored against the building's truth.
//
// The pipeline is the demo's (tools/rc demo), without Ice: the simulated robot of libs/simulation (World) on
// the building's path (Kenaf, gyro-based 3D odometry), the rotating laser at 6 rpm cut into sweeps
// of a half turn (laser3d's `sweep(0, pi, 0.628 rad/s)`: 5 s), the thermal camera at 8 fps on the
// demo's tracking pan (tools/demo.py pan_plan: rest-to-rest legs over -90..90 deg lasting one
// sweep, started so that the legs up run with the laser's front crossing; the pan table simulated
// by rc::sim::ActuatorModel with the rig's speed and acceleration, as the simulator component
// does), the robot of etc/rigs/rotating.conf as assembled for --rig-seed (common/sim_rig.hpp: one
// robot for every building, seed 1 by default) and the pipeline's rig as the project's calibration
// estimates it from simulated board captures of that robot (common/sim_calibration.hpp, cached in
// the work folder as calibration-rigN.txt and for the build in BUILD/cache/victims/), rc::fusion::StreamFusion with
// the library defaults (= etc/fusion.conf), and the desktop's mapper (rc::mapping::Mapper,
// icp_odometry_loop, etc/mapper.conf's defaults). The reported victims are the fusion's tracker
// (rc::fusion::VictimTracker, StreamFusion's configuration) run over every sweep's victim evidence,
// each sweep first moved by its own mapper correction (rc::fusion::trackVictimsPlaced with
// mapCorrections of the mapper's pose of every sweep: the fusion component's getVictimsPlaced, as
// tools/demo.py places them). The former placement (the live tracker's victims in the odometry
// frame, StreamFusion's own tracker giving the same with --core-tracker 1, moved by the mapper's
// correction of the keyframe nearest in time to the median sweep that saw each) is scored as the
// diagnostic `keyframe_placement`.
//
// Truth, per victim (the scene's primitives vN/...): its surface sampled every --sample-m (parts'
// faces inside another part and faces resting on the floor left out), and per sample
//  - thermal-seen: inside a thermal frame (the true lens and pose) at <= 8 m, <= 45 deg incidence,
//    with a clear line of sight; checked on every --frame-step-th frame;
//  - visible: a clear line of sight from the thermal camera's centre within 8 m at < 85 deg
//    incidence at some time (the laser turns all around near it); checked once a second.
// A victim is detectable when the seen samples hold >= 20 % of its surface area. The position
// truth is the centre of the visible samples' box in x, y, and z = half the visible top above the
// floor under the body (the detector's own definition of a body centre, docs/victims.md).
// The report time of a victim: the simulated time at which the live tracker (odometry frame, as the
// fusion component runs it) first held one within match_m (plane) of the reported victim, each of
// its victims placed by the correction of its median sweep (the end of the run if it never held
// one: reported_by_live_tracker false); the first thermal frame that saw it: the first checked
// frame with >= 2 % of its surface seen.
//
// Usage: rc-experiment-victims --root REPO --seed N --out FILE.json [--sheet PNG] [--work DIR]
//        [--scene FILE --path FILE] (a given scene instead of a generated one) [--max-s S]
//        [--match-m M] [--sample-m M] [--frame-step N] [--thermal-samples N (3)] [--core-tracker 0|1 (0)]
//        [--rig estimated|nominal] [--rig-seed N (1)] [--pan track|swing] [--calibrate-only] [--pipeline 0|1 (1)]
// Diagnostics, not the experiment: --rig nominal (the drawn rig simulated and fused: an exact
// calibration, as the demo's simulator and components run), --pan swing (the demo's former free
// swing, -1.2..1.2 rad at 1 rad/s).
// With --work DIR a simulated run also writes DIR/replay-N.txt, DIR/evidence-N/ (each sweep's
// victim evidence, rc::fusion::victimEvidence) and DIR/map-N.bin (the sheet's points);
// `--replay DIR --seed N` scores that run again without simulating (the same tracker over the
// same evidence: identical victims for the same settings; for studies of the victim rules:
// [--min-mean-c C] [--max-mean-c C] [--max-peak-c C] [--min-hot-c C] [--min-points N] [--min-extent M]
// [--cluster-radius M] [--body-cold-margin C] [--body-grow M] [--body-top-margin M]
// [--complete 0|1] [--cold-front 0|1] [--cold-front-footprint 0|1] [--warm-is-body 0|1] [--background-floor 0|1] [--warm-columns 0|1]
// [--cover-trim 0|1] [--cover-wide 0|1] [--warm-regrow 0|1] [--short-regrow 0|1] [--require-body 0|1] [--tracker-hold 0|1] [--tracker-keep 0|1] [--tracker-shared 0|1] [--tracker-fold 0|1] [--merge-m M] [--evidence-sweeps N] [--min-sightings N] [--min-confidence C] [--refine 0|1] [--min-hot-p90 M] [--min-hot-consistency S]). --rejections adds per true
// victim the clusters near it the detector dropped and the rule that dropped them. --error-terms adds the position error's
// terms (the run's true, odometry and mapper poses per sweep: the detector in the true frame, the
// keyframe correction's error; docs/victims.md) to each true victim and the building.
#include "pan_plan.hpp"
#include "sim_calibration.hpp"
#include "sim_capture.hpp"
#include "sim_fusion.hpp"
#include "turbo.hpp"
#include "sim_rig.hpp"

#include <rc/cli/args.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_coverage.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/fused_schema.hpp>
#include <rc/io/json.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/simulation/actuator.hpp>
#include <rc/simulation/building_generator.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/terrain.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <variant>

#include <sys/resource.h>
#include <unistd.h>
#include <time.h>

namespace fu = rc::fusion;
namespace ex = rc::experiments;
namespace sim = rc::sim;
using rc::fusion::StreamFusion;
using rc::io::Json;

namespace {

bool has(int argc, char** argv, const std::string& key) {
  for (int i = 1; i < argc; ++i)
    if (argv[i] == key) return true;
  return false;
}

std::string arg(int argc, char** argv, const std::string& key, const std::string& def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == key) return argv[i + 1];
  return def;
}

// Wall and CPU time (the calling thread's) spent on a piece of work: diag.wall_*_s, diag.cpu_*_s.
struct Spent {
  double wall_s = 0, cpu_s = 0;
  Spent& operator+=(const Spent& o) {
    wall_s += o.wall_s;
    cpu_s += o.cpu_s;
    return *this;
  }
  Spent operator-(const Spent& o) const { return {wall_s - o.wall_s, cpu_s - o.cpu_s}; }
  Spent operator+(const Spent& o) const { return {wall_s + o.wall_s, cpu_s + o.cpu_s}; }
};
double threadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
struct Mark {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  double cpu = threadCpuS();
  Spent since() const {
    return {std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count(), threadCpuS() - cpu};
  }
};

constexpr double kDetectRangeM = 8.0;      // issue 15: a thermal frame sees a victim at <= 8 m
                                           // and <= 45 deg incidence (rc::io::kThermalMaxGlancingRad)
constexpr double kDetectableShare = 0.20;   // >= 20 % of the surface ever seen: detectable
constexpr double kFirstSeenShare = 0.02;    // a frame with >= 2 % of it seen "saw" it
constexpr double kVisibleIncidenceDeg = 85;

struct Sample {
  Eigen::Vector3d p, n;
  double area = 0;
  bool seen = false, visible = false;
};

struct TrueVictim {
  std::string name, posture, cover_kind;
  double length_m = NAN, covered = NAN;
  bool against_wall = false;
  sim::Aabb full;
  std::vector<Sample> samples;
  double area = 0;
  int64_t first_seen_us = -1;  // exposure of the first frame that saw >= kFirstSeenShare
  double seenShare() const {
    double a = 0;
    for (const auto& s : samples) a += s.seen ? s.area : 0;
    return area > 0 ? a / area : 0;
  }
  double visibleShare() const {
    double a = 0;
    for (const auto& s : samples) a += s.visible ? s.area : 0;
    return area > 0 ? a / area : 0;
  }
  // The visible samples' box (the full body's when nothing was visible).
  sim::Aabb visibleBox() const {
    sim::Aabb b{Eigen::Vector3d::Constant(1e9), Eigen::Vector3d::Constant(-1e9)};
    int n = 0;
    for (const auto& s : samples)
      if (s.visible) {
        b.min = b.min.cwiseMin(s.p);
        b.max = b.max.cwiseMax(s.p);
        ++n;
      }
    return n < 3 ? full : b;
  }
  // The visible body's centre (the full body's when nothing was visible).
  Eigen::Vector3d visibleCentre() const {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
    int n = 0;
    for (const auto& s : samples)
      if (s.visible) {
        lo = lo.cwiseMin(s.p);
        hi = hi.cwiseMax(s.p);
        ++n;
      }
    if (n < 3) return 0.5 * (full.min + full.max);
    const double floor_z = full.min.z();
    return {0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), floor_z + 0.5 * (hi.z() - floor_z)};
  }
};

bool insideShape(const sim::Shape& s, const Eigen::Vector3d& p, double eps) {
  if (const auto* b = std::get_if<sim::Box>(&s)) {
    const Eigen::Vector3d q = b->R_world_box.transpose() * (p - b->centre);
    return (q.cwiseAbs().array() < (0.5 * b->size.array() - eps)).all();
  }
  if (const auto* c = std::get_if<sim::Sphere>(&s)) return (p - c->centre).norm() < c->radius - eps;
  if (const auto* c = std::get_if<sim::Cylinder>(&s)) {
    const Eigen::Vector3d q = p - c->base;
    const double h = q.dot(c->axis);
    return h > eps && h < c->height - eps && (q - h * c->axis).norm() < c->radius - eps;
  }
  return false;
}

// Samples on one primitive's surface, about `h` apart: (point, outward normal, area).
void sampleShape(const sim::Shape& s, double h, std::vector<Sample>& out) {
  if (const auto* b = std::get_if<sim::Box>(&s)) {
    for (int k = 0; k < 3; ++k)
      for (int sg = -1; sg <= 1; sg += 2) {
        const int a = (k + 1) % 3, c = (k + 2) % 3;
        const int na = std::max(1, int(std::ceil(b->size[a] / h))), nc = std::max(1, int(std::ceil(b->size[c] / h)));
        const double da = b->size[a] / na, dc = b->size[c] / nc;
        Eigen::Vector3d nl = Eigen::Vector3d::Zero();
        nl[k] = sg;
        for (int i = 0; i < na; ++i)
          for (int j = 0; j < nc; ++j) {
            Eigen::Vector3d q = Eigen::Vector3d::Zero();
            q[k] = sg * 0.5 * b->size[k];
            q[a] = -0.5 * b->size[a] + (i + 0.5) * da;
            q[c] = -0.5 * b->size[c] + (j + 0.5) * dc;
            out.push_back({b->centre + b->R_world_box * q, b->R_world_box * nl, da * dc});
          }
      }
  } else if (const auto* sp = std::get_if<sim::Sphere>(&s)) {
    const double A = 4 * M_PI * sp->radius * sp->radius;
    const int n = std::max(8, int(std::ceil(A / (h * h))));
    const double ga = M_PI * (3 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
      const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), t = ga * i;
      const Eigen::Vector3d d(r * std::cos(t), r * std::sin(t), z);
      out.push_back({sp->centre + sp->radius * d, d, A / n});
    }
  } else if (const auto* c = std::get_if<sim::Cylinder>(&s)) {
    const Eigen::Vector3d ax = c->axis;
    const Eigen::Vector3d u = (std::abs(ax.z()) < 0.9 ? ax.cross(Eigen::Vector3d::UnitZ()) : ax.cross(Eigen::Vector3d::UnitX())).normalized();
    const Eigen::Vector3d v = ax.cross(u);
    const int na = std::max(6, int(std::ceil(2 * M_PI * c->radius / h))), nh = std::max(1, int(std::ceil(c->height / h)));
    for (int i = 0; i < na; ++i)
      for (int j = 0; j < nh; ++j) {
        const double t = 2 * M_PI * (i + 0.5) / na;
        const Eigen::Vector3d d = std::cos(t) * u + std::sin(t) * v;
        out.push_back({c->base + (j + 0.5) * c->height / nh * ax + c->radius * d, d,
                       2 * M_PI * c->radius / na * c->height / nh});
      }
    const int nr = std::max(1, int(std::ceil(c->radius / h)));
    for (int cap = 0; cap < 2; ++cap)
      for (int k = 0; k < nr; ++k) {
        const double rk = (k + 0.5) * c->radius / nr;
        const int m = std::max(3, int(std::ceil(2 * M_PI * rk / h)));
        for (int i = 0; i < m; ++i) {
          const double t = 2 * M_PI * (i + 0.5) / m;
          out.push_back({c->base + (cap ? c->height : 0.0) * ax + rk * (std::cos(t) * u + std::sin(t) * v),
                         cap ? ax : Eigen::Vector3d(-ax), 2 * M_PI * rk * (c->radius / nr) / m});
        }
      }
  }
}

std::vector<TrueVictim> trueVictims(const sim::Scene& scene, const sim::Building* b, double h) {
  std::vector<TrueVictim> out;
  for (const auto& nb : scene.namedBounds()) {
    if (!nb.parts) continue;
    TrueVictim v;
    v.name = nb.name;
    v.full = nb.bounds;
    if (b)
      for (const auto& g : b->victims)
        if (g.name == v.name) {
          v.posture = g.posture;
          v.length_m = g.body_length_m;
          v.covered = g.covered_fraction;
          v.cover_kind = g.cover_kind;
          v.against_wall = g.against_wall;
        }
    std::vector<const sim::Primitive*> parts;
    for (const auto& p : scene.primitives())
      if (p.name.rfind(v.name + "/", 0) == 0) parts.push_back(&p);
    for (const auto* p : parts) {
      std::vector<Sample> s;
      sampleShape(p->shape, h, s);
      for (const auto& q : s) {
        bool inside = false;
        for (const auto* o : parts)
          if (o != p && insideShape(o->shape, q.p, 1e-3)) inside = true;
        // Faces resting on the floor are no surface anyone sees.
        if (inside || (q.n.z() < -0.7 && q.p.z() < v.full.min.z() + 0.02)) continue;
        v.samples.push_back(q);
        v.area += q.area;
      }
    }
    out.push_back(std::move(v));
  }
  return out;
}

bool lineOfSight(const sim::Scene& scene, const Eigen::Vector3d& eye, const Sample& s, double d) {
  const Eigen::Vector3d dir = (s.p - eye) / d;
  const auto hit = scene.cast(eye, dir, d + 0.05);
  return !hit || hit->distance > d - 0.012;
}

// A true victim as scored: what was placed and what the thermal camera could see of it.
struct TruthRow {
  std::string name, posture = "-", cover_kind = "-";
  double length_m = NAN, covered = NAN;
  bool against_wall = false;
  Eigen::Vector3d full_min = Eigen::Vector3d::Zero(), full_max = Eigen::Vector3d::Zero();
  Eigen::Vector3d visible_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d visible_min = Eigen::Vector3d::Constant(NAN), visible_max = Eigen::Vector3d::Constant(NAN);
  double surface_m2 = 0, seen_share = 0, visible_share = 0;
  int64_t first_seen_us = -1;
  bool detectable() const { return seen_share >= kDetectableShare; }
};

struct KeyframeRow {
  int64_t stamp_us = 0;
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity(), T_world_robot_odometry = Eigen::Isometry3d::Identity();
};

// Diagnostics of the position error (docs/victims.md, "Where the position error comes from"): per
// fused sweep (the mapper's poses) the odometry's and the mapper's pose at its start and the true
// one (nearest recorded true pose, 20 ms apart).
struct PoseRow {
  int64_t stamp_us = 0;
  bool keyframe = false;
  Eigen::Isometry3d T_true = Eigen::Isometry3d::Identity(), T_odom = Eigen::Isometry3d::Identity(),
                    T_mapped = Eigen::Isometry3d::Identity();
};

struct SweepRow {
  std::shared_ptr<const fu::FusedCloud> evidence;
  int64_t fused_at_us = 0;  // simulated time at which the pipeline had fused it
};

struct RunFacts {
  double floor_area_m2 = NAN, simulated_s = 0, hot_median_c = NAN;
  int rooms = 0, sweeps_fused = 0, keyframes = 0, loops = 0;
  long points = 0, points_with_t = 0;
  std::string rig = "-", pan = "-";  // the run's rig (estimated | nominal) and pan (track | swing)
  // Thermal coverage (rc::fusion::thermalCoverage over the sheet's map and the true path).
  double coverage_points = NAN, coverage_reachable = NAN;
  long coverage_reachable_cells = 0, coverage_cells = 0;
};

struct Found {
  fu::TrackedVictim v;
  Eigen::Vector3d centre_map, min_map, max_map;
  int64_t reported_us = -1;
  bool live_held = false;  // the live tracker held it (else reported at the end of the run)
  int match = -1;
};

void writeIso(std::ostream& o, const Eigen::Isometry3d& T) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) o << ' ' << T.matrix()(r, c);
}
Eigen::Isometry3d readIso(std::istream& i) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) i >> T.matrix()(r, c);
  return T;
}

// The replay file: what scoring needs from a simulated run (docs/victims.md, "Tuning").
void writeReplay(const std::string& dir, uint64_t seed, const RunFacts& f, const std::vector<TruthRow>& truth,
                 const std::vector<KeyframeRow>& kf, const std::vector<SweepRow>& sweeps, const std::vector<PoseRow>& poses) {
  const std::string ev = dir + "/evidence-" + std::to_string(seed);
  std::filesystem::create_directories(ev);
  std::ofstream o(dir + "/replay-" + std::to_string(seed) + ".txt");
  o.precision(17);
  o << "run " << f.floor_area_m2 << ' ' << f.rooms << ' ' << f.simulated_s << ' ' << f.sweeps_fused << ' ' << f.points << ' '
    << f.points_with_t << ' ' << f.keyframes << ' ' << f.loops << ' ' << f.hot_median_c << '\n';
  o << "setup " << f.rig << ' ' << f.pan << '\n';
  o << "coverage " << f.coverage_points << ' ' << f.coverage_reachable << ' ' << f.coverage_reachable_cells << ' '
    << f.coverage_cells << '\n';
  for (const auto& t : truth) {
    o << "truth " << t.name << ' ' << t.posture << ' ' << t.cover_kind << ' ' << t.length_m << ' ' << t.covered << ' '
      << t.against_wall;
    for (const auto* v : {&t.full_min, &t.full_max, &t.visible_centre}) o << ' ' << v->x() << ' ' << v->y() << ' ' << v->z();
    o << ' ' << t.surface_m2 << ' ' << t.seen_share << ' ' << t.visible_share << ' ' << t.first_seen_us;
    for (const auto* v : {&t.visible_min, &t.visible_max}) o << ' ' << v->x() << ' ' << v->y() << ' ' << v->z();
    o << '\n';
  }
  for (const auto& k : kf) {
    o << "keyframe " << k.stamp_us;
    writeIso(o, k.T_world_robot);
    writeIso(o, k.T_world_robot_odometry);
    o << '\n';
  }
  for (const auto& p : poses) {
    o << "pose " << p.stamp_us << ' ' << p.keyframe;
    for (const auto* T : {&p.T_true, &p.T_odom, &p.T_mapped}) writeIso(o, *T);
    o << '\n';
  }
  for (size_t i = 0; i < sweeps.size(); ++i) {
    o << "sweep " << i << ' ' << sweeps[i].fused_at_us << '\n';
    fu::writeFusedPly(ev + "/sweep-" + std::to_string(i) + ".ply", *sweeps[i].evidence);
  }
}

// A number that may be written as "nan" (a given scene's run has no floor area, victim length or
// cover): std::istream's >> refuses "nan" and stops the line, so read the token and convert it.
struct MaybeNan {
  double& v;
};
std::istream& operator>>(std::istream& is, MaybeNan m) {
  std::string tok;
  if (is >> tok) {
    char* end = nullptr;
    m.v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') is.setstate(std::ios::failbit);
  }
  return is;
}

void readReplay(const std::string& dir, uint64_t seed, RunFacts& f, std::vector<TruthRow>& truth, std::vector<KeyframeRow>& kf,
                std::vector<SweepRow>& sweeps, std::vector<PoseRow>& poses) {
  const std::string path = dir + "/replay-" + std::to_string(seed) + ".txt";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    std::string kind;
    is >> kind;
    if (kind == "run") {
      is >> MaybeNan{f.floor_area_m2} >> f.rooms >> f.simulated_s >> f.sweeps_fused >> f.points >> f.points_with_t >> f.keyframes >> f.loops >> f.hot_median_c;
    } else if (kind == "setup") {
      is >> f.rig >> f.pan;
    } else if (kind == "coverage") {
      is >> f.coverage_points >> f.coverage_reachable >> f.coverage_reachable_cells >> f.coverage_cells;
    } else if (kind == "truth") {
      TruthRow t;
      is >> t.name >> t.posture >> t.cover_kind >> MaybeNan{t.length_m} >> MaybeNan{t.covered} >> t.against_wall;
      for (auto* v : {&t.full_min, &t.full_max, &t.visible_centre}) is >> v->x() >> v->y() >> v->z();
      is >> t.surface_m2 >> t.seen_share >> t.visible_share >> t.first_seen_us;
      Eigen::Vector3d a, b;  // the visible box (files written before it had none)
      if (is >> a.x() >> a.y() >> a.z() >> b.x() >> b.y() >> b.z()) {
        t.visible_min = a;
        t.visible_max = b;
      }
      truth.push_back(t);
    } else if (kind == "keyframe") {
      KeyframeRow k;
      is >> k.stamp_us;
      k.T_world_robot = readIso(is);
      k.T_world_robot_odometry = readIso(is);
      kf.push_back(k);
    } else if (kind == "pose") {
      PoseRow p;
      is >> p.stamp_us >> p.keyframe;
      p.T_true = readIso(is);
      p.T_odom = readIso(is);
      p.T_mapped = readIso(is);
      poses.push_back(p);
    } else if (kind == "sweep") {
      int i = 0;
      SweepRow s;
      is >> i >> s.fused_at_us;
      auto c = std::make_shared<fu::FusedCloud>(
          fu::fromIoCloud(rc::io::readPly(dir + "/evidence-" + std::to_string(seed) + "/sweep-" + std::to_string(i) + ".ply")));
      s.evidence = c;
      sweeps.push_back(s);
    }
  }
}

double pct(std::vector<double> x, double q) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const double k = q * double(x.size() - 1);
  const size_t a = size_t(std::floor(k)), b = std::min(x.size() - 1, a + 1);
  return x[a] + (k - double(a)) * (x[b] - x[a]);
}

Json vec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
// A tracked victim's hot-point heights and consistency (docs/victims.md, "victims.json") added to o.
Json withHotEvidence(Json o, const fu::TrackedVictim& t) {
  return o.set("hot_height_p50_m", t.hot.height_p50_m).set("hot_height_p90_m", t.hot.height_p90_m)
      .set("hot_raised_share", t.hot.raised_share).set("hot_consistency", t.hot.consistency)
      .set("hot_observations", t.hot.observations);
}

// The calibration's estimate kept between runs (one robot, calibrated once: every building of a
// run uses the same --rig-seed). Text, 17 significant digits: the same doubles back. The file names
// the binary that wrote it (size and modification time of /proc/self/exe; the libraries are linked
// in statically, so a change to the calibration code relinks it): a cache from another build is
// not read, and the rig is calibrated again.
std::string binaryStamp() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "unknown";
  const auto size = std::filesystem::file_size(exe, ec);
  if (ec) return "unknown";
  const auto mtime = std::filesystem::last_write_time(exe, ec);
  if (ec) return "unknown";
  return std::to_string(size) + ":" + std::to_string(mtime.time_since_epoch().count());
}
// What the calibration's estimate depends on besides the binary: the rig file and the board scene
// (read at run time, so they can change without a rebuild), as an FNV-1a hash of their bytes.
std::string calibrationInputs(const std::vector<std::string>& files) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + f);
    for (char c; in.get(c);) h = (h ^ std::uint8_t(c)) * 1099511628211ULL;
    h = (h ^ 0xffULL) * 1099511628211ULL;  // file boundary
  }
  std::ostringstream o;
  o << std::hex << h;
  return o.str();
}
// The calibration cache shared by every work folder of one build (the binary's build tree:
// BUILD/cache/victims/), one file per rig seed and inputs: the same binary, rig file, board scene
// and rig seed estimate the same rig (the calibration is deterministic), so a building in a new work
// folder need not calibrate again.
std::string sharedCalibrationFile(uint64_t rig_seed, const std::string& inputs) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  return (exe.parent_path().parent_path() / "cache" / "victims" /
          ("calibration-rig" + std::to_string(rig_seed) + "-" + inputs + ".txt")).string();
}
void writeCalibration(const std::string& file, const ex::SimCalibration& c, const std::string& inputs) {
  std::ofstream o(file);
  o.precision(17);
  const ex::SimRig& r = c.rig;
  auto iso = [&](const Eigen::Isometry3d& T) { writeIso(o, T); o << '\n'; };
  auto lens = [&](const rc::geometry::CameraModel& m) {
    o << m.width << ' ' << m.height << ' ' << m.fx << ' ' << m.fy << ' ' << m.cx << ' ' << m.cy << ' ' << m.k1 << ' ' << m.k2
      << ' ' << m.p1 << ' ' << m.p2 << ' ' << m.k3 << '\n';
  };
  o << "rc-victims-calibration 3 " << binaryStamp() << ' ' << inputs << '\n' << r.kind << ' ' << r.chain.kind << '\n';
  iso(r.chain.T_head_joint);
  o << r.chain.axis.x() << ' ' << r.chain.axis.y() << ' ' << r.chain.axis.z() << '\n';
  iso(r.chain.T_joint_laser);
  iso(r.T_robot_head);
  iso(r.T_robot_rgb);
  lens(r.rgb_model);
  iso(r.T_robot_pan);
  iso(r.T_pan_thermal);
  lens(r.thermal_model);
  o << r.encoder_resolution_rad << ' ' << r.pan_resolution_rad << '\n';
  o << c.thermal_reprojection_px << ' ' << c.thermal_views_found << ' ' << c.pan_views << ' ' << c.pan_rms_px << '\n';
  if (!o) throw std::runtime_error("cannot write " + file);
}
std::optional<ex::SimCalibration> readCalibration(const std::string& file, const std::string& inputs) {
  std::ifstream in(file);
  std::string magic;
  int version = 0;
  std::string stamp, read_inputs;
  if (!(in >> magic >> version >> stamp >> read_inputs) || magic != "rc-victims-calibration" || version != 3) return std::nullopt;
  if (stamp != binaryStamp() || stamp == "unknown" || read_inputs != inputs) {
    std::cerr << "victims: " << file << " was written by another build of rc-experiment-victims or for another rig file "
              << "or board scene: not used\n";
    return std::nullopt;
  }
  ex::SimCalibration c;
  ex::SimRig& r = c.rig;
  auto lens = [&](rc::geometry::CameraModel& m) {
    in >> m.width >> m.height >> m.fx >> m.fy >> m.cx >> m.cy >> m.k1 >> m.k2 >> m.p1 >> m.p2 >> m.k3;
  };
  in >> r.kind >> r.chain.kind;
  r.chain.T_head_joint = readIso(in);
  in >> r.chain.axis.x() >> r.chain.axis.y() >> r.chain.axis.z();
  r.chain.T_joint_laser = readIso(in);
  r.T_robot_head = readIso(in);
  r.T_robot_rgb = readIso(in);
  lens(r.rgb_model);
  r.T_robot_pan = readIso(in);
  r.T_pan_thermal = readIso(in);
  lens(r.thermal_model);
  in >> r.encoder_resolution_rad >> r.pan_resolution_rad;
  in >> c.thermal_reprojection_px >> c.thermal_views_found >> c.pan_views >> c.pan_rms_px;
  if (!in) throw std::runtime_error(file + ": a damaged calibration file (delete it to calibrate again)");
  return c;
}

// rc-thermal-coverage's configuration from a rig file.
fu::ThermalCoverageConfig coverageConfig(const rc::geometry::ThermalMount& mount) {
  fu::ThermalCoverageConfig cfg;
  fu::setThermalCamera(cfg, mount);
  return cfg;
}

// Generated postures as the classifier names them (prone is lying on the belly).
std::string postureClass(const std::string& p) { return p == "prone" ? "lying" : p; }

// The shipped victim pipeline over the sweeps' evidence (the fusion component's VictimTracker, as
// StreamFusion runs it), placed as tools/demo.py places the component's victims, and scored.
struct Evaluation {
  Json js;
  Json diag = Json::object();  // the error terms' run-level figures (with the run's poses)
  std::vector<Found> found;       // reported: placed by every sweep's own mapper correction
  std::vector<int> truth_match;
  std::vector<Found> keyframe_found;  // diagnostic: the live tracker's, moved by one keyframe correction
  std::vector<int> keyframe_match;
  std::vector<fu::TrackedVictim> live;  // the live tracker's (odometry frame), as StreamFusion's
  std::vector<fu::TrackedVictim> candidates;  // placed, not confirmed (VictimTrackerConfig::min_sightings, min_confidence): not reported
  size_t sweeps_without_mapper_pose = 0;
};

// The tracker over the sweeps' evidence, each sweep moved first by move(i) (the library's
// trackVictimsPlaced, as the reported victims are placed).
std::vector<fu::TrackedVictim> trackOver(const std::vector<SweepRow>& sweeps, const fu::VictimTrackerConfig& tcfg,
                                         const std::function<Eigen::Isometry3d(size_t)>& move) {
  std::vector<std::shared_ptr<const fu::FusedCloud>> ev;
  std::vector<Eigen::Isometry3d> T;
  for (size_t i = 0; i < sweeps.size(); ++i) {
    ev.push_back(sweeps[i].evidence);
    T.push_back(move(i));
  }
  return fu::trackVictimsPlaced(ev, T, tcfg);
}

// Why a true victim gave no victim (--rejections, with the run's poses): every sweep's evidence
// moved by its true correction (the detector alone, as true_frame_m), the tracker's evidence
// windows (the last evidence_sweeps non-empty ones) detected again with the library's rejection
// list; per true victim: the windows with its hot points (within 0.3 m of its visible box in the
// plane) and the most of them in one window, the windows where a victim was reported within
// match_m, and the clusters near it that were dropped, counted per rule, with the largest one.
std::vector<Json> rejectionDiag(const std::vector<SweepRow>& sweeps, const fu::VictimTrackerConfig& tcfg,
                                const std::vector<TruthRow>& truth, const std::vector<PoseRow>& poses, double match_m) {
  auto trueCorr = [&](int64_t stamp) {
    size_t best = 0;
    for (size_t k = 1; k < poses.size(); ++k)
      if (std::llabs(poses[k].stamp_us - stamp) < std::llabs(poses[best].stamp_us - stamp)) best = k;
    return Eigen::Isometry3d(poses[best].T_true * poses[best].T_odom.inverse());
  };
  std::vector<std::shared_ptr<fu::FusedCloud>> moved;
  for (const auto& w : sweeps) {
    if (w.evidence->size() == 0) continue;
    auto m = std::make_shared<fu::FusedCloud>(*w.evidence);
    fu::transformWorld(*m, trueCorr(m->start_us));
    moved.push_back(m);
  }
  struct Acc {
    int windows_hot = 0, max_hot = 0, windows_found = 0;
    std::map<std::string, int> rules;
    std::optional<fu::VictimRejection> largest;
  };
  std::vector<Acc> acc(truth.size());
  auto nearBox = [&](const TruthRow& t, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double margin) {
    const Eigen::Vector3d a = std::isfinite(t.visible_min.x()) ? t.visible_min : t.full_min;
    const Eigen::Vector3d b = std::isfinite(t.visible_max.x()) ? t.visible_max : t.full_max;
    return lo.x() <= b.x() + margin && hi.x() >= a.x() - margin && lo.y() <= b.y() + margin && hi.y() >= a.y() - margin;
  };
  const size_t n_win = std::max<size_t>(1, tcfg.evidence_sweeps);
  for (size_t i = 0; i < moved.size(); ++i) {
    std::vector<const fu::FusedCloud*> win;
    for (size_t k = i + 1 > n_win ? i + 1 - n_win : 0; k <= i; ++k) win.push_back(moved[k].get());
    std::vector<fu::VictimRejection> rej;
    std::vector<fu::Victim> found;
    try {
      found = fu::detectVictims(win, tcfg.detection, &rej);
    } catch (const std::exception&) {
      continue;
    }
    for (size_t j = 0; j < truth.size(); ++j) {
      const TruthRow& t = truth[j];
      int hot = 0;
      for (const auto* c : win)
        for (size_t q = 0; q < c->size(); ++q)
          if ((c->flags[q] & fu::FlagHot) && (c->flags[q] & fu::FlagTemperature)) {
            const Eigen::Vector3d p(c->xyz_world[3 * q], c->xyz_world[3 * q + 1], c->xyz_world[3 * q + 2]);
            hot += nearBox(t, p, p, 0.3);
          }
      Acc& a = acc[j];
      if (hot > 0) ++a.windows_hot;
      a.max_hot = std::max(a.max_hot, hot);
      bool f = false;
      for (const auto& v : found) f |= (v.centre_world - t.visible_centre).head<2>().norm() < match_m;
      a.windows_found += f;
      for (const auto& r : rej) {
        if (!nearBox(t, r.hot_min, r.hot_max, 0.3)) continue;
        ++a.rules[r.rule];
        if (!a.largest || r.v.points > a.largest->v.points) a.largest = r;
      }
    }
  }
  std::vector<Json> out;
  for (const auto& a : acc) {
    Json rules = Json::object();
    for (const auto& [k, n] : a.rules) rules.set(k, n);
    Json o = Json::object();
    o.set("windows", moved.size()).set("windows_with_hot_points", a.windows_hot).set("max_hot_points_in_a_window", a.max_hot)
        .set("windows_reported", a.windows_found).set("rejected_clusters_by_rule", rules);
    if (a.largest) {
      const auto& r = *a.largest;
      o.set("largest_rejected", Json::object()
                                    .set("rule", r.rule).set("points", r.v.points).set("hot_box_min", vec3(r.hot_min))
                                    .set("hot_box_max", vec3(r.hot_max)).set("mean_c", r.v.mean_c).set("peak_c", r.v.peak_c)
                                    .set("body_estimated", r.v.body_estimated).set("body_min", vec3(r.v.body_min))
                                    .set("body_max", vec3(r.v.body_max))
                                    .set("body_extent_m", Json::array({r.v.length_m, r.v.width_m, r.v.height_m}))
                                    .set("hot_bottom_m", r.v.hot_bottom_m).set("wall_share", r.v.wall_share));
    }
    out.push_back(o);
  }
  return out;
}

// Nearest pairs first, within match_m in the plane, against the visible body: per true victim the
// index of its found one (-1: missed); sets Found::match.
std::vector<int> matchTruth(std::vector<Found>& found, const std::vector<TruthRow>& truth, double match_m) {
  std::vector<std::tuple<double, int, int>> pairs;
  for (size_t j = 0; j < found.size(); ++j)
    for (size_t i = 0; i < truth.size(); ++i) {
      const double d = (found[j].centre_map - truth[i].visible_centre).head<2>().norm();
      if (d < match_m) pairs.emplace_back(d, int(i), int(j));
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> m(truth.size(), -1);
  for (const auto& [d, i, j] : pairs)
    if (m[size_t(i)] < 0 && found[size_t(j)].match < 0) {
      m[size_t(i)] = j;
      found[size_t(j)].match = i;
    }
  return m;
}

Evaluation evaluate(uint64_t seed, const RunFacts& facts, const std::vector<TruthRow>& truth, const std::vector<KeyframeRow>& kf,
                    const std::vector<SweepRow>& sweeps, const fu::VictimTrackerConfig& tcfg, double match_m,
                    const std::vector<sim::GeneratedItem>& items, const std::vector<PoseRow>& mapped,
                    const std::vector<PoseRow>& poses, const std::vector<PoseRow>& rejection_poses = {}) {
  // Every sweep's own mapper correction (the mapper's pose of it; a non-keyframe sweep's moves with
  // its keyframe): the reported victims are the tracker over each sweep's evidence placed by it.
  std::vector<std::shared_ptr<const fu::FusedCloud>> evidence;
  for (const auto& s : sweeps) evidence.push_back(s.evidence);
  std::vector<fu::SweepPlacement> placements;
  for (const auto& p : mapped) placements.push_back({p.stamp_us, p.T_odom, p.T_mapped});
  if (!evidence.empty() && placements.empty())
    throw std::runtime_error("the run has no mapper poses per sweep (pose rows): the victims cannot be placed in the map");
  size_t unplaced = 0;
  const std::vector<Eigen::Isometry3d> corr = fu::mapCorrections(evidence, placements, &unplaced);
  Evaluation ev;
  const std::vector<fu::TrackedVictim> placed = fu::trackVictimsPlaced(evidence, corr, tcfg, &ev.candidates);
  std::map<int64_t, size_t> sweep_of_stamp;
  for (size_t i = 0; i < sweeps.size(); ++i) sweep_of_stamp.emplace(sweeps[i].evidence->start_us, i);
  auto corrAtSeen = [&](int64_t stamp) {
    const auto it = sweep_of_stamp.find(stamp);
    return it == sweep_of_stamp.end() ? Eigen::Isometry3d::Identity() : corr[it->second];
  };
  // The live tracker (odometry frame), as the fusion component runs it: after each sweep, where
  // each of its victims lies once placed by the correction of its median sweep (for the report time).
  fu::VictimTracker tracker(tcfg);
  std::map<int, int64_t> first_report;  // the live tracker's ids
  std::vector<std::pair<int64_t, std::vector<Eigen::Vector3d>>> live_at;
  for (const auto& s : sweeps) {
    const auto step = tracker.prepare(*s.evidence, {tracker.evidence().begin(), tracker.evidence().end()});
    tracker.apply(step, *s.evidence);
    std::vector<Eigen::Vector3d> at;
    for (const auto& v : tracker.victims()) {
      if (!first_report.count(v.id)) first_report[v.id] = s.fused_at_us;
      const int64_t med = v.seen_stamps_us.empty() ? 0 : v.seen_stamps_us[v.seen_stamps_us.size() / 2];
      at.push_back(corrAtSeen(med) * v.centroid);
    }
    live_at.emplace_back(s.fused_at_us, std::move(at));
  }
  auto correctionAt = [&](int64_t stamp) {
    Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
    int64_t best = INT64_MAX;
    for (const auto& k : kf)
      if (std::llabs(k.stamp_us - stamp) < best) {
        best = std::llabs(k.stamp_us - stamp);
        C = k.T_world_robot * k.T_world_robot_odometry.inverse();
      }
    return C;
  };
  ev.live = tracker.victims();
  const int64_t end_us = sweeps.empty() ? 0 : sweeps.back().fused_at_us;
  for (const auto& v : placed) {
    Found f;
    f.v = v;
    f.centre_map = v.centroid;
    f.min_map = v.min;
    f.max_map = v.max;
    // Reported when the live tracker first held a victim within match_m (plane) of it; one it never
    // held is reported when the victims are placed, at the end of the run.
    f.reported_us = end_us;
    for (const auto& [t, at] : live_at) {
      bool held = false;
      for (const auto& c : at) held |= (c - v.centroid).head<2>().norm() < match_m;
      if (held) {
        f.reported_us = t;
        f.live_held = true;
        break;
      }
    }
    ev.found.push_back(f);
  }
  // The former placement, kept as a diagnostic: the live tracker's victims (odometry frame) each
  // moved by the mapper's correction of the keyframe nearest in time to the median sweep that saw it.
  for (const auto& v : ev.live) {
    Found f;
    f.v = v;
    const int64_t med = v.seen_stamps_us.empty() ? 0 : v.seen_stamps_us[v.seen_stamps_us.size() / 2];
    const Eigen::Isometry3d C = correctionAt(med);
    f.centre_map = C * v.centroid;
    const Eigen::Vector3d half = 0.5 * (v.max - v.min);
    f.min_map = f.centre_map - half;
    f.max_map = f.centre_map + half;
    f.reported_us = first_report[v.id];
    f.live_held = true;
    ev.keyframe_found.push_back(f);
  }
  ev.truth_match = matchTruth(ev.found, truth, match_m);
  ev.keyframe_match = matchTruth(ev.keyframe_found, truth, match_m);
  ev.sweeps_without_mapper_pose = unplaced;
  // Diagnostics (with the run's poses): the position error's terms per matched true victim
  //  - odometry_frame_m: the fusion's victim (odometry frame) against the truth: no correction;
  //  - true_correction_m: moved by the true correction (T_true T_odom^-1) of the median sweep that
  //    saw it instead of the mapper's keyframe correction: the detector plus the drift's change
  //    while the victim was in view;
  //  - keyframe_correction_error_m: the mapper's keyframe correction against that true one at
  //    the victim;
  //  - true_frame_m: the same tracker over every sweep's evidence moved by its own true
  //    correction: the detector alone (its notion of the centre, partial views); its body box
  //    minus the visible box (min, max) says which side is off;
  // These terms are of the keyframe placement (Evaluation::keyframe_found, the former reported
  // one); the reported error (every sweep moved by its own mapper correction) is error_m.
  std::vector<Json> diag_truth;
  if (!poses.empty()) {
    auto poseAt = [&](int64_t stamp) -> const PoseRow& {
      size_t best = 0;
      for (size_t k = 1; k < poses.size(); ++k)
        if (std::llabs(poses[k].stamp_us - stamp) < std::llabs(poses[best].stamp_us - stamp)) best = k;
      return poses[best];
    };
    auto trueCorr = [&](int64_t stamp) {
      const PoseRow& p = poseAt(stamp);
      return Eigen::Isometry3d(p.T_true * p.T_odom.inverse());
    };
    const auto in_true = trackOver(sweeps, tcfg, [&](size_t i) { return trueCorr(sweeps[i].evidence->start_us); });
    const auto& in_mapped = placed;
    // One detection over every sweep's evidence (no window), in the true frame and in the
    // odometry frame (then moved by the keyframe correction as the reported ones).
    auto detectAll = [&](bool true_frame) {
      std::vector<fu::FusedCloud> moved;
      moved.reserve(sweeps.size());
      for (const auto& w : sweeps) {
        moved.push_back(*w.evidence);
        if (true_frame) fu::transformWorld(moved.back(), trueCorr(w.evidence->start_us));
      }
      std::vector<const fu::FusedCloud*> ptrs;
      for (const auto& m : moved) ptrs.push_back(&m);
      std::vector<fu::TrackedVictim> out;
      for (const auto& v : fu::detectVictims(ptrs, tcfg.detection)) {
        fu::TrackedVictim t;
        t.centroid = v.centre_world;
        t.min = v.body_min;
        t.max = v.body_max;
        t.seen_stamps_us = v.seen_stamps_us;
        t.length_m = v.length_m;
        t.width_m = v.width_m;
        t.height_m = v.height_m;
        t.body_points = v.body_points;
        t.body_estimated = v.body_estimated;
        if (!true_frame && !t.seen_stamps_us.empty()) {
          const Eigen::Isometry3d C = correctionAt(t.seen_stamps_us[t.seen_stamps_us.size() / 2]);
          t.centroid = C * t.centroid;
        }
        out.push_back(t);
      }
      return out;
    };
    const auto all_true = detectAll(true), all_odom = detectAll(false);
    auto nearest = [&](const std::vector<fu::TrackedVictim>& vs, const Eigen::Vector3d& c) -> const fu::TrackedVictim* {
      const fu::TrackedVictim* b = nullptr;
      double bd = match_m;
      for (const auto& v : vs) {
        const double d = (v.centroid - c).head<2>().norm();
        if (d < bd) {
          bd = d;
          b = &v;
        }
      }
      return b;
    };
    for (size_t i = 0; i < truth.size(); ++i) {
      const auto& t = truth[i];
      Json o = Json::object();
      if (ev.keyframe_match[i] >= 0) {
        const auto& f = ev.keyframe_found[size_t(ev.keyframe_match[i])];
        const int64_t med = f.v.seen_stamps_us.empty() ? 0 : f.v.seen_stamps_us[f.v.seen_stamps_us.size() / 2];
        const Eigen::Vector3d ct = trueCorr(med) * f.v.centroid;
        o.set("odometry_frame_m", (f.v.centroid - t.visible_centre).norm())
            .set("true_correction_m", (ct - t.visible_centre).norm())
            .set("true_correction_xy_m", (ct - t.visible_centre).head<2>().norm())
            .set("keyframe_correction_error_m", (f.centre_map - ct).norm())
            .set("sweeps_seen", f.v.seen_stamps_us.size())
            .set("seen_span_s", f.v.seen_stamps_us.empty() ? 0.0 : (f.v.seen_stamps_us.back() - f.v.seen_stamps_us.front()) * 1e-6);
      }
      if (const auto* v = nearest(in_true, t.visible_centre)) {
        o.set("true_frame_m", (v->centroid - t.visible_centre).norm())
            .set("true_frame_xy_m", (v->centroid - t.visible_centre).head<2>().norm())
            .set("true_frame_centre", vec3(v->centroid)).set("true_frame_box_min", vec3(v->min)).set("true_frame_box_max", vec3(v->max))
            .set("true_frame_body_points", v->body_points).set("true_frame_body_estimated", v->body_estimated)
            .set("true_frame_extent", Json::array({v->length_m, v->width_m, v->height_m}));
        if (std::isfinite(t.visible_min.x()))
          o.set("true_frame_box_min_minus_visible", vec3(v->min - t.visible_min))
              .set("true_frame_box_max_minus_visible", vec3(v->max - t.visible_max));
      }
      if (const auto* v = nearest(in_mapped, t.visible_centre)) o.set("mapped_sweeps_m", (v->centroid - t.visible_centre).norm());
      if (const auto* v = nearest(all_true, t.visible_centre))
        o.set("true_frame_all_evidence_m", (v->centroid - t.visible_centre).norm())
            .set("true_frame_all_evidence_xy_m", (v->centroid - t.visible_centre).head<2>().norm())
            .set("true_frame_all_box_min", vec3(v->min)).set("true_frame_all_box_max", vec3(v->max))
            .set("true_frame_all_extent", Json::array({v->length_m, v->width_m, v->height_m}));
      if (const auto* v = nearest(all_odom, t.visible_centre)) o.set("all_evidence_keyframe_m", (v->centroid - t.visible_centre).norm());
      if (std::isfinite(t.visible_min.x())) o.set("visible_box_min", vec3(t.visible_min)).set("visible_box_max", vec3(t.visible_max));
      diag_truth.push_back(o);
    }
    int fp_true = 0, fp_mapped = 0;
    int fp_all_true = 0, fp_all_odom = 0;
    for (const auto* vs : {&in_true, &in_mapped, &all_true, &all_odom})
      for (const auto& v : *vs) {
        bool near = false;
        for (const auto& t : truth) near |= (v.centroid - t.visible_centre).head<2>().norm() < match_m;
        (vs == &in_true ? fp_true : vs == &in_mapped ? fp_mapped : vs == &all_true ? fp_all_true : fp_all_odom) += !near;
      }
    ev.diag = Json::object().set("true_frame_reported", in_true.size()).set("true_frame_false", fp_true)
                  .set("mapped_sweeps_reported", in_mapped.size()).set("mapped_sweeps_false", fp_mapped)
                  .set("true_frame_all_evidence_reported", all_true.size()).set("true_frame_all_evidence_false", fp_all_true)
                  .set("all_evidence_keyframe_reported", all_odom.size()).set("all_evidence_keyframe_false", fp_all_odom);
  }
  const std::vector<Json> rejections =
      rejection_poses.empty() ? std::vector<Json>{} : rejectionDiag(sweeps, tcfg, truth, rejection_poses, match_m);
  int detectable = 0, detectable_found = 0, nondet_found = 0, fp = 0, posture_right = 0, posture_scored = 0;
  std::vector<double> errors, latencies;
  std::vector<double> kf_errors;  // the keyframe placement's (diagnostic)
  int kf_detectable_found = 0, kf_fp = 0;
  Json tj = Json::array(), fj = Json::array();
  for (size_t i = 0; i < truth.size(); ++i) {
    const auto& t = truth[i];
    detectable += t.detectable();
    const Eigen::Vector3d fc = 0.5 * (t.full_min + t.full_max);
    Json o = Json::object();
    o.set("name", t.name).set("posture", t.posture).set("body_length_m", t.length_m).set("covered_fraction", t.covered)
        .set("cover", t.cover_kind).set("against_wall", t.against_wall).set("visible_centre", vec3(t.visible_centre))
        .set("body_centre", vec3(fc)).set("surface_m2", t.surface_m2).set("thermal_seen_share", t.seen_share)
        .set("visible_share", t.visible_share).set("detectable", t.detectable()).set("found", ev.truth_match[i] >= 0);
    if (t.first_seen_us >= 0) o.set("first_seen_s", (t.first_seen_us - ex::kWorldStartUs) * 1e-6);
    if (ev.truth_match[i] >= 0) {
      const auto& f = ev.found[size_t(ev.truth_match[i])];
      const double e = (f.centre_map - t.visible_centre).norm();
      o.set("found_id", f.v.id).set("error_m", e).set("error_xy_m", (f.centre_map - t.visible_centre).head<2>().norm())
          .set("error_to_body_centre_m", (f.centre_map - fc).norm()).set("posture_found", fu::postureName(f.v.posture));
      if (t.posture != "-") {  // known for generated buildings only
        ++posture_scored;
        posture_right += postureClass(t.posture) == fu::postureName(f.v.posture);
      }
      if (t.detectable()) {
        ++detectable_found;
        errors.push_back(e);
      } else {
        ++nondet_found;
      }
      if (t.first_seen_us >= 0) {
        const double lat = (f.reported_us - t.first_seen_us) * 1e-6;
        o.set("report_s", (f.reported_us - ex::kWorldStartUs) * 1e-6).set("latency_s", lat);
        if (t.detectable()) latencies.push_back(lat);
      }
    }
    if (ev.keyframe_match[i] >= 0) {
      const auto& f = ev.keyframe_found[size_t(ev.keyframe_match[i])];
      const double e = (f.centre_map - t.visible_centre).norm();
      o.set("error_keyframe_placement_m", e).set("error_keyframe_placement_xy_m", (f.centre_map - t.visible_centre).head<2>().norm());
      if (t.detectable()) {
        ++kf_detectable_found;
        kf_errors.push_back(e);
      }
    }
    if (!diag_truth.empty()) o.set("error_terms", diag_truth[i]);
    if (!rejections.empty()) o.set("rejections", rejections[i]);
    tj.push(o);
  }
  // What a reported victim lies near (the causes of false alarms): the nearest generated warm or
  // cold thing (map frame ~ world frame) and the nearest true victim's visible centre, in the plane.
  auto nearJson = [&](const Eigen::Vector3d& c) {
    Json o = Json::object();
    const sim::GeneratedItem* best = nullptr;
    double bd = 1e9;
    for (const auto& it : items) {
      const double d = (it.position - c).head<2>().norm();
      if (d < bd) {
        bd = d;
        best = &it;
      }
    }
    if (best)
      o.set("item", best->name).set("item_kind", best->kind).set("item_temperature_c", best->temperature_c)
          .set("item_distance_m", bd).set("item_z_m", best->position.z());
    double vd = 1e9;
    std::string vn;
    for (const auto& t : truth) {
      const double d = (t.visible_centre - c).head<2>().norm();
      if (d < vd) {
        vd = d;
        vn = t.name;
      }
    }
    if (!vn.empty()) o.set("victim", vn).set("victim_distance_m", vd);
    return o;
  };
  for (const auto& f : ev.found) {
    fp += f.match < 0;
    Json stamps = Json::array(), frames = Json::array();
    for (auto s : f.v.seen_stamps_us) stamps.push(s);
    for (auto s : f.v.thermal_frame_ids) frames.push(s);
    fj.push(Json::object()
                .set("id", f.v.id).set("position_m", vec3(f.centre_map))
                .set("box_min_m", vec3(f.min_map)).set("box_max_m", vec3(f.max_map))
                .set("extent_m", vec3(f.max_map - f.min_map))
                .set("body_extent_m", Json::array({f.v.length_m, f.v.width_m, f.v.height_m}))
                .set("posture", fu::postureName(f.v.posture)).set("peak_c", f.v.peak_c).set("mean_c", f.v.mean_c)
                .set("confidence", Json::object().set("value", f.v.confidence.value).set("temperature", f.v.confidence.temperature)
                                       .set("shape", f.v.confidence.shape).set("evidence", f.v.confidence.evidence))
                .set("seen_stamps_us", stamps)
                .set("evidence", withHotEvidence(Json::object().set("sweeps", f.v.seen_stamps_us.size()).set("thermal_frame_ids", frames)
                                                     .set("hot_points", f.v.points).set("body_points", f.v.body_points), f.v))
                .set("reported_s", (f.reported_us - ex::kWorldStartUs) * 1e-6).set("reported_by_live_tracker", f.live_held)
                .set("matches_truth", f.match >= 0 ? Json(truth[size_t(f.match)].name) : Json(nullptr))
                .set("near", nearJson(f.centre_map)));
  }
  // The candidates the tracker did not confirm (not reported, not scored): where they lay.
  Json cj = Json::array();
  for (const auto& c : ev.candidates)
    cj.push(withHotEvidence(Json::object().set("id", c.id).set("position_m", vec3(c.centroid)).set("extent_m", vec3(c.max - c.min))
                                .set("peak_c", c.peak_c).set("mean_c", c.mean_c).set("confidence", c.confidence.value)
                                .set("sweeps", c.seen_stamps_us.size()).set("hot_points", c.points)
                                .set("body_points", c.body_points).set("posture", fu::postureName(c.posture))
                                .set("body_extent_m", Json::array({c.length_m, c.width_m, c.height_m})), c)
                .set("near", nearJson(c.centroid)));
  // The keyframe placement (the former reported one), scored the same way: a diagnostic.
  Json kfj = Json::array(), kf_errs = Json::array();
  for (const auto& f : ev.keyframe_found) {
    kf_fp += f.match < 0;
    kfj.push(Json::object().set("live_id", f.v.id).set("position_m", vec3(f.centre_map)).set("position_odometry_frame_m", vec3(f.v.centroid))
                 .set("reported_s", (f.reported_us - ex::kWorldStartUs) * 1e-6)
                 .set("matches_truth", f.match >= 0 ? Json(truth[size_t(f.match)].name) : Json(nullptr)));
  }
  for (double e : kf_errors) kf_errs.push(e);
  Json errs = Json::array(), lats = Json::array();
  for (double e : errors) errs.push(e);
  for (double l : latencies) lats.push(l);
  auto orNull = [](bool ok, double v) { return ok ? Json(v) : Json(nullptr); };
  Json& js = ev.js;
  js = Json::object();
  js.set("seed", seed).set("victims_true", truth.size()).set("victims_detectable", detectable)
      .set("victims_found", detectable_found + nondet_found).set("detectable_found", detectable_found)
      .set("nondetectable_found", nondet_found).set("reported", ev.found.size()).set("false_positives", fp)
      .set("recall", orNull(detectable > 0, double(detectable_found) / std::max(1, detectable)))
      .set("precision", orNull(!ev.found.empty(), double(ev.found.size() - size_t(fp)) / std::max<size_t>(1, ev.found.size())))
      .set("position_error_median_m", orNull(!errors.empty(), pct(errors, 0.5)))
      .set("position_error_p95_m", orNull(!errors.empty(), pct(errors, 0.95)))
      .set("position_error_max_m", orNull(!errors.empty(), pct(errors, 1.0)))
      .set("position_errors_m", errs).set("latencies_s", lats)
      .set("latency_median_s", orNull(!latencies.empty(), pct(latencies, 0.5)))
      .set("latency_max_s", orNull(!latencies.empty(), pct(latencies, 1.0)))
      .set("posture_right", posture_right).set("posture_scored", posture_scored)
      .set("sweeps_fused", facts.sweeps_fused).set("points", facts.points).set("points_with_temperature", facts.points_with_t)
      .set("simulated_s", facts.simulated_s).set("mapper_keyframes", facts.keyframes).set("mapper_loop_closures", facts.loops)
      .set("floor_area_m2", facts.floor_area_m2).set("rooms", facts.rooms).set("hot_threshold_c_median", facts.hot_median_c)
      .set("rig", facts.rig).set("pan", facts.pan)
      .set("thermal_coverage", Json::object()
                                   .set("points_with_temperature", facts.coverage_points)
                                   .set("reachable_surface_seen", facts.coverage_reachable)
                                   .set("reachable_cells", facts.coverage_reachable_cells)
                                   .set("cells", facts.coverage_cells))
      .set("truth", tj).set("found", fj).set("candidates", cj).set("error_terms", ev.diag)
      .set("sweeps_without_mapper_pose", ev.sweeps_without_mapper_pose)
      .set("keyframe_placement",
           Json::object()
               .set("what", "diagnostic: the live tracker's victims (odometry frame) each moved by the mapper correction of the "
                            "keyframe nearest in time to the median sweep that saw it (the placement before every sweep's own)")
               .set("reported", ev.keyframe_found.size()).set("detectable_found", kf_detectable_found).set("false_positives", kf_fp)
               .set("recall", orNull(detectable > 0, double(kf_detectable_found) / std::max(1, detectable)))
               .set("position_error_median_m", orNull(!kf_errors.empty(), pct(kf_errors, 0.5)))
               .set("position_error_p95_m", orNull(!kf_errors.empty(), pct(kf_errors, 0.95)))
               .set("position_error_max_m", orNull(!kf_errors.empty(), pct(kf_errors, 1.0)))
               .set("position_errors_m", kf_errs).set("found", kfj));
  return ev;
}

// Text with a dark outline, readable on its own ring or box and on any part of the map.
void outlinedText(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& col) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 4, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, col, 1, cv::LINE_AA);
}

// The picture sheet: a top view of the map (z < 1.8 m; points x y z t, map frame) by temperature,
// the true victims (green: detectable, grey: not; the cross at the visible body's centre, the box
// the full body), the reported ones (yellow ring and box, "V<id>"; red when false), and a zoom on
// each true victim with what it was and whether it was found.
void drawSheet(const std::string& png, const std::string& title, const std::vector<float>& map4, const sim::Aabb& bb,
               const std::vector<TruthRow>& truth, const Evaluation& ev) {
  const double res = 0.02, x0 = bb.min.x() - 0.5, y0 = bb.min.y() - 0.5;
  const int W = int((bb.max.x() + 0.5 - x0) / res) + 1, H = int((bb.max.y() + 0.5 - y0) / res) + 1;
  std::vector<float> zb(size_t(W) * H, -1e9f), tb(size_t(W) * H, NAN);
  for (size_t i = 0; i + 3 < map4.size(); i += 4) {
    if (map4[i + 2] > 1.8f) continue;
    const int u = int((map4[i] - x0) / res), vv = int((map4[i + 1] - y0) / res);
    if (u < 0 || vv < 0 || u >= W || vv >= H) continue;
    const size_t q = size_t(H - 1 - vv) * W + u;
    if (map4[i + 2] > zb[q]) {
      zb[q] = map4[i + 2];
      tb[q] = map4[i + 3];
    }
  }
  auto px = [&](double x, double y) { return cv::Point(int((x - x0) / res), H - 1 - int((y - y0) / res)); };
  cv::Mat top(H, W, CV_8UC3, cv::Scalar(25, 25, 25));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t q = size_t(v) * W + u;
      if (zb[q] < -1e8f) continue;
      if (std::isfinite(tb[q])) {
        top.at<cv::Vec3b>(v, u) = ex::turbo((tb[q] - 15) / 25);
      } else {
        const uchar g = uchar(std::clamp(80 + 60 * zb[q], 60.0f, 200.0f));
        top.at<cv::Vec3b>(v, u) = cv::Vec3b(g, g, g);
      }
    }
  for (const auto& t : truth) {
    const cv::Scalar col = t.detectable() ? cv::Scalar(60, 230, 60) : cv::Scalar(170, 170, 170);
    cv::rectangle(top, px(t.full_min.x(), t.full_min.y()), px(t.full_max.x(), t.full_max.y()), col, 1);
    cv::drawMarker(top, px(t.visible_centre.x(), t.visible_centre.y()), col, cv::MARKER_CROSS, 18, 2);
    outlinedText(top, t.name + (t.detectable() ? "" : " (not detectable)"), px(t.full_max.x() + 0.1, t.full_max.y() + 0.1),
                 0.5, col);
  }
  for (const auto& f : ev.found) {
    const cv::Scalar col = f.match >= 0 ? cv::Scalar(0, 220, 255) : cv::Scalar(40, 40, 255);
    cv::circle(top, px(f.centre_map.x(), f.centre_map.y()), int(0.5 / res), col, 2);
    cv::rectangle(top, px(f.min_map.x(), f.min_map.y()), px(f.max_map.x(), f.max_map.y()), col, 1);
    char txt[80];
    std::snprintf(txt, sizeof txt, "V%d %.1fC %.2f%s", f.v.id, f.v.peak_c, f.v.confidence.value, f.match >= 0 ? "" : " FALSE");
    outlinedText(top, txt, px(f.centre_map.x() + 0.5, f.centre_map.y() - 0.3), 0.5, col);
  }
  std::vector<cv::Mat> zooms;
  for (size_t i = 0; i < truth.size(); ++i) {
    const cv::Point c = px(truth[i].visible_centre.x(), truth[i].visible_centre.y());
    const int half = int(1.5 / res);
    cv::Rect r(c.x - half, c.y - half, 2 * half, 2 * half);
    r &= cv::Rect(0, 0, W, H);
    if (r.area() <= 0) continue;
    cv::Mat z;
    cv::resize(top(r), z, cv::Size(), 2, 2, cv::INTER_NEAREST);
    // The caption in two lines on a dark band, so it fits the crop and reads on any background.
    char line1[120], line2[120];
    const auto& t = truth[i];
    if (std::isfinite(t.length_m) && std::isfinite(t.covered)) {
      std::snprintf(line1, sizeof line1, "%s %s %.2fm%s", t.name.c_str(), t.posture.c_str(), t.length_m,
                    ev.truth_match[i] >= 0 ? "" : " MISSED");
      std::snprintf(line2, sizeof line2, "%s %.0f%%, seen %.0f%%", t.cover_kind.c_str(), 100 * t.covered, 100 * t.seen_share);
    } else {  // a given scene's victim: no generator facts (length, cover)
      std::snprintf(line1, sizeof line1, "%s %s%s", t.name.c_str(), t.posture.c_str(), ev.truth_match[i] >= 0 ? "" : " MISSED");
      std::snprintf(line2, sizeof line2, "seen %.0f%%", 100 * t.seen_share);
    }
    cv::Mat band = z(cv::Rect(0, 0, z.cols, std::min(z.rows, 40)));
    band *= 0.35;
    cv::putText(z, line1, cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
    cv::putText(z, line2, cv::Point(6, 34), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
    zooms.push_back(z);
  }
  const int head_h = 30;
  int zw = 0, zh = 0;
  for (const auto& z : zooms) {
    zw += z.cols + 4;
    zh = std::max(zh, z.rows);
  }
  cv::Mat sheet(head_h + top.rows + (zh ? zh + 4 : 0), std::max(top.cols, zw), CV_8UC3, cv::Scalar(0, 0, 0));
  top.copyTo(sheet(cv::Rect(0, head_h, top.cols, top.rows)));
  int x = 0;
  for (const auto& z : zooms) {
    z.copyTo(sheet(cv::Rect(x, head_h + top.rows + 4, z.cols, z.rows)));
    x += z.cols + 4;
  }
  int det = 0, found = 0, fp = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    det += truth[i].detectable();
    found += ev.truth_match[i] >= 0;
  }
  for (const auto& f : ev.found) fp += f.match < 0;
  char head[200];
  std::snprintf(head, sizeof head, "%s: %d victims, %d detectable, %d found, %d false; temperature 15-40 C, grey: none",
                title.c_str(), int(truth.size()), det, found, fp);
  cv::putText(sheet, head, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1);
  cv::imwrite(png, sheet);
}

// Study overrides of the victim configuration (the defaults are the shipped ones).
void applyStudyArgs(int argc, char** argv, fu::VictimTrackerConfig& t) {
  auto num = [&](const std::string& k, double def) { return std::stod(arg(argc, argv, k, std::to_string(def))); };
  auto& d = t.detection;
  d.min_mean_c = num("--min-mean-c", d.min_mean_c);
  d.max_mean_c = num("--max-mean-c", d.max_mean_c);
  d.max_peak_c = num("--max-peak-c", d.max_peak_c);
  d.min_hot_c = num("--min-hot-c", d.min_hot_c);
  d.min_points = int(num("--min-points", d.min_points));
  d.min_extent_m = num("--min-extent", d.min_extent_m);
  d.cluster_radius_m = num("--cluster-radius", d.cluster_radius_m);
  d.body.cold_margin_c = num("--body-cold-margin", d.body.cold_margin_c);
  d.body.grow_radius_m = num("--body-grow", d.body.grow_radius_m);
  d.body.top_margin_m = num("--body-top-margin", d.body.top_margin_m);
  d.body.model.complete = num("--complete", d.body.model.complete) != 0;
  d.body.cold_front = num("--cold-front", d.body.cold_front) != 0;
  d.body.cold_front_footprint = num("--cold-front-footprint", d.body.cold_front_footprint) != 0;
  d.body.warm_is_body = num("--warm-is-body", d.body.warm_is_body) != 0;
  d.body.warm_columns = num("--warm-columns", d.body.warm_columns) != 0;
  d.body.cover_trim = num("--cover-trim", d.body.cover_trim) != 0;
  d.body.cover_wide = num("--cover-wide", d.body.cover_wide) != 0;
  d.body.warm_regrow = num("--warm-regrow", d.body.warm_regrow) != 0;
  d.body.short_regrow = num("--short-regrow", d.body.short_regrow) != 0;
  d.body.model.require_body = num("--require-body", d.body.model.require_body) != 0;
  d.body.model.min_hot_p90_m = num("--min-hot-p90", d.body.model.min_hot_p90_m);
  d.min_hot_consistency = num("--min-hot-consistency", d.min_hot_consistency);
  t.hold_without_new_sighting = num("--tracker-hold", t.hold_without_new_sighting) != 0;
  t.keep_until_seen_again = num("--tracker-keep", t.keep_until_seen_again) != 0;
  t.match_shared_sightings = num("--tracker-shared", t.match_shared_sightings) != 0;
  t.fold_contained = num("--tracker-fold", t.fold_contained) != 0;
  d.body.background_floor = num("--background-floor", d.body.background_floor) != 0;
  t.merge_m = num("--merge-m", t.merge_m);
  t.min_sightings = size_t(num("--min-sightings", double(t.min_sightings)));
  t.min_confidence = num("--min-confidence", t.min_confidence);
  t.refine_from_all_sightings = num("--refine", t.refine_from_all_sightings) != 0;
  t.evidence_sweeps = size_t(num("--evidence-sweeps", double(t.evidence_sweeps)));
}

const char* kUsage =
    "usage: rc-experiment-victims --root REPO --seed N --out FILE.json [--sheet PNG] [--work DIR]\n"
    "         [--scene FILE --path FILE] [--max-s S] [--match-m M (1.0)] [--sample-m M (0.04)]\n"
    "         [--frame-step N (2)] [--thermal-samples N (3)] [--core-tracker 0|1 (0)]\n"
    "         [--rig estimated|nominal] [--rig-seed N (1)] [--pan track|swing] [--calibrate-only]\n"
    "       rc-experiment-victims --replay DIR --seed N [--out FILE.json] [--sheet PNG] [study options]\n"
    "One generated building (rc::sim::generateBuilding, seed N) or a given scene and path, the shipped\n"
    "victim pipeline in one process, scored against the building's truth (docs/victims.md).\n"
    "  --root REPO        the project (etc/rigs/rotating.conf, etc/scenes/calib-board.scene)\n"
    "  --work DIR         the building's scene and path, the cached calibration, and the run's\n"
    "                     replay file, evidence and map (for --replay)\n"
    "  --max-s S          stop after S simulated seconds (default: the path's end + 10 s)\n"
    "  --rig nominal      diagnostic: the drawn rig simulated and fused (an exact calibration)\n"
    "  --pan swing        diagnostic: the demo's former free swing instead of the tracking pan\n"
    "  --coverage-dump F  write the thermal coverage's inputs (map points, temperatures, viewpoints) to F\n"
    "                     (rc-pan-coverage --map F analyses them; docs/thermal-coverage.md)\n"
    "  --sweeps-dump DIR  diagnostic: every fused sweep as the mapper took it (DIR/sweep-ID.ply), the\n"
    "                     mapper's poses (DIR/poses.txt) and the true path every 20 ms (DIR/track.txt)\n"
    "                     (docs/mapping.md, \"Map points off the surface\")\n"
    "  --core-tracker 1   also run the fusion's own victim tracker during the run and check that\n"
    "                     this tool's replay of it gives the same victims (diag.replay_equals_core)\n"
    "  --calibrate-only   fill the work folder's calibration cache and stop (the build's own cache,\n"
    "                     BUILD/cache/victims/, gives it when this binary calibrated that rig before)\n"
    "  --pipeline 0|1     1 (default): simulate on a second thread ahead of the pipeline (same results)\n"
    "Study options (the shipped victim rules by default): --min-mean-c C --max-mean-c C --max-peak-c C\n"
    "  --min-hot-c C --min-points N --min-extent M --cluster-radius M --body-cold-margin C --body-grow M\n"
    "  --body-top-margin M --complete 0|1 --cold-front 0|1 --cold-front-footprint 0|1 --warm-is-body 0|1\n"
    "  --warm-columns 0|1 --cover-trim 0|1 --cover-wide 0|1 --warm-regrow 0|1 --short-regrow 0|1\n"
    "  --require-body 0|1 --tracker-hold 0|1 --tracker-keep 0|1 --tracker-shared 0|1 --tracker-fold 0|1\n"
    "  --background-floor 0|1 --min-hot-p90 M --min-hot-consistency S --merge-m M --evidence-sweeps N\n"
    "  --min-sightings N --min-confidence C --refine 0|1\n"
    "  --error-terms      with --replay: the position error's terms per true victim (docs/victims.md)\n"
    "  --rejections       with --replay: per true victim the clusters near it the detector dropped, by\n"
    "                     rule (truth[].rejections; docs/victims.md)\n";

}  // namespace

int main(int argc, char** argv) {
  try {
    rc::cli::checkOptions(argc, argv, kUsage,
                          {"--root", "--out", "--sheet", "--replay", "--seed", "--match-m", "--sample-m", "--frame-step",
                           "--work", "--scene", "--path", "--max-s", "--thermal-samples", "--core-tracker", "--pipeline", "--rig",
                           "--rig-seed", "--pan", "--min-mean-c", "--max-mean-c", "--max-peak-c", "--min-hot-c", "--min-points",
                           "--min-extent", "--cluster-radius", "--body-cold-margin", "--body-grow", "--body-top-margin",
                           "--complete", "--cold-front", "--cold-front-footprint", "--warm-is-body", "--warm-columns", "--cover-trim", "--cover-wide",
                           "--warm-regrow", "--short-regrow", "--require-body", "--tracker-hold", "--tracker-keep", "--tracker-shared", "--tracker-fold", "--background-floor", "--merge-m", "--evidence-sweeps",
                           "--min-sightings", "--min-confidence", "--refine", "--min-hot-p90", "--min-hot-consistency",
                           "--coverage-dump", "--sweeps-dump"},
                          {"--calibrate-only", "--error-terms", "--rejections"});
    const auto wall0 = std::chrono::steady_clock::now();
    const std::string root = arg(argc, argv, "--root", ".");
    const std::string out_path = arg(argc, argv, "--out", "");
    const std::string sheet_png = arg(argc, argv, "--sheet", "");
    const std::string replay_dir = arg(argc, argv, "--replay", "");
    const uint64_t seed = std::stoull(arg(argc, argv, "--seed", "1"));
    const double match_m = std::stod(arg(argc, argv, "--match-m", "1.0"));
    const double sample_m = std::stod(arg(argc, argv, "--sample-m", "0.04"));
    const int frame_step = std::stoi(arg(argc, argv, "--frame-step", "2"));
    // --pipeline 1 (default): the simulation runs on a second thread ahead of the pipeline (the
    // same steps in the same order: the same results; less wall time on an idle second core).
    const bool pipeline = arg(argc, argv, "--pipeline", "1") != "0";
    std::string work = arg(argc, argv, "--work", "");
    std::string scene_file = arg(argc, argv, "--scene", ""), path_file = arg(argc, argv, "--path", "");
    // The sheet's title: a given scene by its file name, a generated building by its seed.
    const std::string sheet_title =
        scene_file.empty() ? "building " + std::to_string(seed) : std::filesystem::path(scene_file).filename().string();
    fu::StreamFusionConfig shipped;  // the library's defaults = etc/fusion.conf
    fu::VictimTrackerConfig tcfg = shipped.victims;
    applyStudyArgs(argc, argv, tcfg);

    RunFacts facts;
    std::vector<TruthRow> truth_rows;
    std::vector<KeyframeRow> keyframes;
    std::vector<SweepRow> sweeps;
    std::vector<PoseRow> pose_rows;  // per sweep: true, odometry and mapped poses (diagnostics)
    std::vector<float> map4;  // x y z t per point, map frame (the sheet)
    sim::Aabb scene_bounds;
    Json diag = Json::object();
    std::optional<Evaluation> evaluated;
    std::vector<sim::GeneratedItem> items;  // the building's warm and cold things (none for a given scene)
    if (!replay_dir.empty()) {
      readReplay(replay_dir, seed, facts, truth_rows, keyframes, sweeps, pose_rows);
      if (scene_file.empty()) {
        sim::BuildingConfig bc;
        bc.seed = seed;
        items = sim::generateBuilding(bc, "building-" + std::to_string(seed)).distractors;
      }
      std::ifstream m(replay_dir + "/map-" + std::to_string(seed) + ".bin", std::ios::binary);
      float b[6];
      if (m.read(reinterpret_cast<char*>(b), sizeof b)) {
        scene_bounds.min = Eigen::Vector3d(b[0], b[1], b[2]);
        scene_bounds.max = Eigen::Vector3d(b[3], b[4], b[5]);
        float q[4];
        while (m.read(reinterpret_cast<char*>(q), sizeof q)) map4.insert(map4.end(), q, q + 4);
      }
    } else {
      std::optional<sim::Building> building;
      if (scene_file.empty()) {
        if (work.empty()) work = std::filesystem::temp_directory_path().string();
        std::filesystem::create_directories(work);
        sim::BuildingConfig bc;
        bc.seed = seed;
        const std::string name = "building-" + std::to_string(seed);
        building = sim::generateBuilding(bc, name);
        items = building->distractors;
        scene_file = work + "/" + name + ".scene";
        path_file = work + "/" + name + ".path";
        std::ofstream(scene_file) << building->scene_text;
        std::ofstream(path_file) << building->path_text;
        facts.floor_area_m2 = building->floor_area_m2;
        facts.rooms = int(building->rooms.size()) - 1;
      }
      auto scene = std::make_shared<const sim::Scene>(sim::Scene::load(scene_file));
      scene_bounds = scene->bounds();
      std::vector<TrueVictim> truth = trueVictims(*scene, building ? &*building : nullptr, sample_m);

      ex::CaptureConfig cc;
      cc.scene_file = scene_file;
      cc.path_file = path_file;
      cc.rig_file = root + "/etc/rigs/rotating.conf";
      cc.seed = seed;
      cc.rgb_fps = 0;  // colour plays no part in finding victims
      cc.scan_marks = false;  // unused here (the run's end comes from its own dry run below)
      // Rays per thermal pixel per axis (the sensor's footprint; the simulator component's is 3).
      cc.thermal_samples_per_axis = std::stoi(arg(argc, argv, "--thermal-samples", "3"));
      auto rig_keys = rc::geometry::PropertiesFile::load(cc.rig_file);
      const auto thermal_mount = rc::geometry::readThermalMount(rig_keys);
      const auto laser_rig = rc::geometry::readRig(rig_keys);
      // The pan: the demo's tracking pan (default), or --pan swing: its former free swing
      // (sweepPan(-1.2, 1.2, 1.0 rad/s), a 4.8 s triangle), a diagnostic.
      facts.pan = arg(argc, argv, "--pan", "track");
      if (facts.pan == "track") {
        // The demo's tracking pan (common/pan_plan.hpp) on the simulated pan servo from rest.
        const ex::TrackingPan pp = ex::trackingPan(thermal_mount, laser_rig.actuator.max_accel_rad_s2, M_PI / cc.table_speed_rad_s);
        cc.pan_at_us = ex::trackingPanActuator(pp, thermal_mount, ex::kWorldStartUs);
        diag.set("pan_speed_rad_s", pp.speed_rad_s).set("pan_delay_s", pp.delay_s);
      } else if (facts.pan == "swing") {
        cc.pan_rad = 0;
        cc.pan_sweep_rad = 1.2;
        cc.pan_sweep_period_s = 4 * 1.2;
      } else {
        throw std::runtime_error("--pan must be track or swing");
      }
      // The rig: the robot as assembled for --rig-seed (default: the building's seed) and the
      // pipeline's rig as the project's calibration estimates it from simulated board captures
      // of that robot (common/sim_calibration.hpp, as wide-area and board use it); or --rig
      // nominal: the drawn rig both simulated and fused (an exact calibration: a diagnostic).
      facts.rig = arg(argc, argv, "--rig", "estimated");
      ex::SimRig prig = ex::nominalRig(cc.rig_file);
      if (facts.rig == "estimated") {
        const uint64_t rig_seed = std::stoull(arg(argc, argv, "--rig-seed", "1"));
        cc.rig_truth = ex::assembleRig(prig, rig_seed);
        const std::string cache = (work.empty() ? std::filesystem::temp_directory_path().string() : work) + "/calibration-rig" + std::to_string(rig_seed) + ".txt";
        ex::SimCalibrationConfig calcfg;
        calcfg.scene_file = root + "/etc/scenes/calib-board.scene";
        calcfg.rgb = false;  // temperatures only
        const std::string inputs = calibrationInputs({cc.rig_file, calcfg.scene_file});
        const std::string shared = sharedCalibrationFile(rig_seed, inputs);
        // Written to a temporary file and renamed: buildings run at once never read half a file.
        auto store = [&](const std::string& file, const ex::SimCalibration& c) {
          std::filesystem::create_directories(std::filesystem::path(file).parent_path());
          const std::string tmp = file + ".tmp" + std::to_string(seed) + "-" + std::to_string(::getpid());
          writeCalibration(tmp, c, inputs);
          std::filesystem::rename(tmp, file);
        };
        std::optional<ex::SimCalibration> cached = readCalibration(cache, inputs);
        const auto c0 = std::chrono::steady_clock::now();
        if (!cached && !shared.empty()) {
          cached = readCalibration(shared, inputs);
          if (cached) store(cache, *cached);
        }
        if (!cached) {
          std::cerr << "victims: seed " << seed << ": calibrating the simulated rig (rig seed " << rig_seed << ")\n";
          cached = ex::calibrateSimulatedRig(prig, *cc.rig_truth, rig_seed, calcfg);
          store(cache, *cached);
          if (!shared.empty()) store(shared, *cached);
          diag.set("calibration_cached", false);
        } else {
          diag.set("calibration_cached", true);
        }
        const ex::SimCalibration& calib = *cached;
        diag.set("calibration_wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
        diag.set("calibration", ex::calibrationJson(calib, ex::calibrationErrors(calib.rig, cc.rig_truth->rig)))
            .set("rig_seed", rig_seed);
        prig = calib.rig;
        if (has(argc, argv, "--calibrate-only")) return 0;  // the driver's first step: the cache filled
      } else if (facts.rig != "nominal") {
        throw std::runtime_error("--rig must be estimated or nominal");
      }
      {  // the run: until the path ends (a dry run of the robot) plus two sweeps, as the demo ends
        auto path = sim::Path::load(cc.path_file);
        sim::RobotSim robot = sim::RobotSim::fromPath(sim::RobotConfig::kenaf(), sim::Terrain::fromScene(scene), path, ex::kWorldStartUs);
        // Only as far as --max-s can use: a path finishing after max_s - 10 s ends the run at max_s
        // either way (t_end = min(finish + 10 s, max_s)).
        const double max_s = std::stod(arg(argc, argv, "--max-s", "1e9"));
        const int64_t max_us = ex::kWorldStartUs + int64_t(max_s * 1e6), two_hours_us = ex::kWorldStartUs + 7'200'000'000LL;
        const int64_t limit_us = std::min(two_hours_us, max_us - 10'000'000);
        const auto done = robot.runPath(limit_us);
        if (!done && limit_us == two_hours_us) throw std::runtime_error("the path does not finish within two hours");
        cc.t_end_us = done ? std::min<int64_t>(*done + 10'000'000, max_us) : max_us;
      }
      cc.t_begin_us = ex::kWorldStartUs;
      facts.simulated_s = (cc.t_end_us - ex::kWorldStartUs) * 1e-6;
      const int64_t sweep_us = 5'000'000;  // a half turn of the table at 6 rpm

      std::unique_ptr<StreamFusion> core;
      rc::mapping::MapperConfig mcfg;
      // Never destroyed: the process ends after this run, and freeing the mapper's voxel maps node
      // by node (millions of hash-map nodes, submaps) cost whole CPU seconds at the end of a
      // building (glibc's free and consolidation) for nothing; the OS takes the pages back at once.
      // Held by a static pointer, so it stays reachable (LeakSanitizer does not report it).
      static rc::mapping::Mapper* kept_mapper = nullptr;
      kept_mapper = new rc::mapping::Mapper(mcfg, rc::mapping::makeRegistrar(mcfg.registration));
      rc::mapping::Mapper& mapper = *kept_mapper;
      int frames = 0;
      ex::SweepCursor cursor;
      // The sweeps laser3d makes (rc::sensors::SweepAssembler): one per half turn of the table,
      // cut where its angle crosses a multiple of pi, the first partial revolution not a sweep. The
      // table starts from rest at the world start (max_accel), so the first cut after it is one
      // half turn plus v / (2 a) later; a partial sweep at the end is not fused (below).
      cursor.t0_us = ex::kWorldStartUs + sweep_us +
                     std::llround(1e6 * cc.table_speed_rad_s / (2 * laser_rig.actuator.max_accel_rad_s2));
      cursor.sweep_us = sweep_us;
      int64_t now_us = 0;
      struct MapSample {
        int64_t start_us;
        std::vector<float> xyz, t;
      };
      std::vector<MapSample> map_samples;
      std::vector<float> thresholds;
      // Where the time goes (diag.wall_*_s, and this thread's CPU time diag.cpu_*_s): the truth's visibility checks, fusion (feeding
      // StreamFusion, its processing), the victim evidence and the tracker, the mapper; the
      // capture (the simulated robot, the laser and the thermal rendering) is the rest.
      Spent spent_truth, spent_fusion, spent_mapper, spent_victims;
      std::vector<Eigen::Isometry3d> path_true;  // the true robot pose every 0.25 s (thermal coverage)
      std::vector<std::pair<int64_t, Eigen::Isometry3d>> track_true;  // every 20 ms (diagnostics)
      int64_t next_pose_us = INT64_MIN;
      const std::string sweeps_dump = arg(argc, argv, "--sweeps-dump", "");
      if (!sweeps_dump.empty()) std::filesystem::create_directories(sweeps_dump);
      auto on_fused = [&](const fu::FusedCloud& c) {
        if (!sweeps_dump.empty()) fu::writeFusedPly(sweeps_dump + "/sweep-" + std::to_string(c.sweep_id) + ".ply", c);
        const Mark tv;
        ++facts.sweeps_fused;
        facts.points += long(c.size());
        thresholds.push_back(c.hot_threshold_c);
        sweeps.push_back({std::make_shared<fu::FusedCloud>(fu::victimEvidence(c, tcfg.detection)), now_us});
        MapSample ms{c.start_us, {}, {}};
        for (size_t i = 0; i < c.size(); ++i) {
          const bool has_t = c.flags[i] & fu::FlagTemperature;
          facts.points_with_t += has_t;
          if ((i % 3 && !(c.flags[i] & fu::FlagHot)) || (c.flags[i] & fu::FlagMixedEdge)) continue;
          ms.xyz.insert(ms.xyz.end(), {c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]});
          ms.t.push_back(has_t ? c.temperature_c[i] : NAN);
        }
        map_samples.push_back(std::move(ms));
        spent_victims += tv.since();
        const Mark tm;
        mapper.addSweep(ex::mappingSweep(c));
        spent_mapper += tm.since();
      };
      const double cos_det = std::cos(rc::io::kThermalMaxGlancingRad), cos_vis = std::cos(kVisibleIncidenceDeg * M_PI / 180);
      auto step = [&](ex::Capture& cap, int64_t t) {
        now_us = t;
        if (!core) {
          const fu::LaserRig rig = ex::fusionLaserRig(prig, cap.spec);
          fu::StreamFusionConfig cfg = shipped;
          cfg.victims = tcfg;
          // --core-tracker 0 (default): the component's own tracker off (per-sweep detection without the
          // body, cheap); this tool's replay of the same tracker gives the victims either way.
          if (arg(argc, argv, "--core-tracker", "0") == "0") {
            cfg.victims.evidence_sweeps = 0;
            cfg.victims.detection.body.enabled = false;
          }
          ex::setInProcessAssembly(cfg.assembly, prig);
          core = std::make_unique<StreamFusion>(rig, cfg);
        }
        for (const auto& o : cap.odom)
          if (o.stamp_us >= next_pose_us) {
            path_true.push_back(o.T_world_robot_true);
            next_pose_us = o.stamp_us + 250'000;
          }
        for (const auto& o : cap.odom)
          if (track_true.empty() || o.stamp_us >= track_true.back().first + 20'000) track_true.emplace_back(o.stamp_us, o.T_world_robot_true);
        const Mark t_truth0;
        // Truth: what each thermal frame saw of each victim.
        for (const auto& f : cap.thermal) {
          const int fi = frames++;
          const bool th_check = fi % frame_step == 0, vis_check = fi % 8 == 0;
          if (!th_check && !vis_check) continue;
          const Eigen::Isometry3d T_cw = f.T_world_optical_true.inverse();
          const Eigen::Vector3d eye = f.T_world_optical_true.translation();
          for (auto& v : truth) {
            const Eigen::Vector3d c = 0.5 * (v.full.min + v.full.max);
            if ((c - eye).norm() > kDetectRangeM + 1.5) continue;
            double seen_now = 0;
            const bool need_share = v.first_seen_us < 0;
            for (auto& s : v.samples) {
              if (s.seen && !need_share) continue;  // seen (and visible) already
              const Eigen::Vector3d r = s.p - eye;
              const double d = r.norm();
              if (d > kDetectRangeM || d < 0.05) continue;
              const double cosi = -s.n.dot(r) / d;
              if (vis_check && !s.visible && cosi > cos_vis && lineOfSight(*scene, eye, s, d)) s.visible = true;
              if (!th_check || cosi < cos_det) continue;
              const Eigen::Vector3d pc = T_cw * s.p;
              if (pc.z() <= 0) continue;
              const auto pxl = cap.thermal_model.project(pc);
              if (!pxl || !cap.thermal_model.inImage(*pxl)) continue;
              if (!lineOfSight(*scene, eye, s, d)) continue;
              s.seen = s.visible = true;
              seen_now += s.area;
            }
            if (v.first_seen_us < 0 && v.area > 0 && seen_now / v.area >= kFirstSeenShare) v.first_seen_us = f.exposure_us;
          }
        }
        spent_truth += t_truth0.since();
        const Mark t_fuse0;
        const Spent inner0 = spent_mapper + spent_victims;
        ex::feedStreamFusion(*core, cap, prig.thermal_model, cursor, false, on_fused);
        spent_fusion += t_fuse0.since() - (spent_mapper + spent_victims - inner0);
      };
      const Mark t_capture0;
      std::atomic<int> sweeps_done{0};  // facts.sweeps_fused, for the progress lines
      auto progress = [&](int64_t t) {
        std::cerr << "victims: seed " << seed << ": t = " << (t - ex::kWorldStartUs) * 1e-6 << " / " << facts.simulated_s << " s, "
                  << sweeps_done.load() << " sweeps\n";
      };
      auto counted_step = [&](ex::Capture& cap, int64_t t) {
        step(cap, t);
        sweeps_done = facts.sweeps_fused;
      };
      Spent spent_capture_thread;  // --pipeline 1: the simulation's own thread
      if (pipeline) {
        // The simulation (robot, laser, thermal rendering) on a thread of its own, a few steps
        // ahead; this thread takes its steps in order and does the rest exactly as without.
        struct Chunk {
          int64_t t = 0;
          std::vector<ex::OdomSample> odom;
          std::vector<ex::ThermalShot> thermal;
          std::vector<rc::sensors::Line> lines;
        };
        std::mutex m;
        std::condition_variable cv;
        std::deque<Chunk> queue;
        bool finished = false, stop = false;
        std::exception_ptr failure;
        ex::Capture local;  // this thread's view of the capture: its constant fields, then each step's streams
        bool have_local = false;
        constexpr size_t kAhead = 20;  // steps of 0.1 s the simulation may run ahead
        std::thread producer([&] {
          const Mark t0;
          try {
            ex::capture(cc, progress, [&](ex::Capture& cap, int64_t t) {
              Chunk c;
              c.t = t;
              c.odom = std::move(cap.odom);
              c.thermal = std::move(cap.thermal);
              c.lines = std::move(cap.lines);
              cap.odom.clear();
              cap.thermal.clear();
              cap.lines.clear();
              cap.rgb.clear();
              std::unique_lock<std::mutex> lock(m);
              if (!have_local) {
                local.scene = cap.scene;
                local.spec = cap.spec;
                local.chain = cap.chain;
                local.T_robot_head = cap.T_robot_head;
                local.T_robot_rgb = cap.T_robot_rgb;
                local.T_robot_pan = cap.T_robot_pan;
                local.T_pan_thermal = cap.T_pan_thermal;
                local.rgb_model = cap.rgb_model;
                local.thermal_model = cap.thermal_model;
                local.T_world_odom = cap.T_world_odom;
                have_local = true;
              }
              cv.wait(lock, [&] { return queue.size() < kAhead || stop; });
              if (stop) throw std::runtime_error("stopped");
              queue.push_back(std::move(c));
              cv.notify_all();
            });
          } catch (...) {
            std::lock_guard<std::mutex> lock(m);
            if (!stop) failure = std::current_exception();
          }
          std::lock_guard<std::mutex> lock(m);
          spent_capture_thread = t0.since();
          finished = true;
          cv.notify_all();
        });
        try {
          for (;;) {
            Chunk c;
            {
              std::unique_lock<std::mutex> lock(m);
              cv.wait(lock, [&] { return !queue.empty() || finished; });
              if (queue.empty()) break;
              c = std::move(queue.front());
              queue.pop_front();
              cv.notify_all();
            }
            local.odom = std::move(c.odom);
            local.thermal = std::move(c.thermal);
            local.lines = std::move(c.lines);
            counted_step(local, c.t);
          }
        } catch (...) {
          {
            std::lock_guard<std::mutex> lock(m);
            stop = true;
            cv.notify_all();
          }
          producer.join();
          throw;
        }
        producer.join();
        if (failure) std::rethrow_exception(failure);
      } else {
        ex::capture(cc, progress, counted_step);
      }
      now_us = cc.t_end_us;
      // No finishSweeps(): laser3d never completes the half turn the run ends in, so the demo does
      // not fuse it either (docs/victims.md, "In process and over Ice").
      core->process(StreamFusion::Clock::now() + std::chrono::hours(2), on_fused);
      const Spent spent_loop = t_capture0.since();
      for (const auto& k : mapper.keyframePoses()) keyframes.push_back({k.stamp_us, k.T_world_robot, k.T_world_robot_odometry});
      for (const auto& p : mapper.poses()) {
        PoseRow r;
        r.stamp_us = p.stamp_us;
        r.keyframe = p.keyframe;
        r.T_odom = p.T_world_robot_odometry;
        r.T_mapped = p.T_world_robot;
        if (!track_true.empty()) {  // the nearest recorded true pose
          auto it = std::lower_bound(track_true.begin(), track_true.end(), p.stamp_us,
                                     [](const auto& a, int64_t t) { return a.first < t; });
          if (it == track_true.end() || (it != track_true.begin() && p.stamp_us - std::prev(it)->first < it->first - p.stamp_us)) --it;
          r.T_true = it->second;
        }
        pose_rows.push_back(r);
      }
      if (!sweeps_dump.empty()) {  // diagnostic: which sweep placed a map point where (--sweeps-dump)
        std::ofstream po(sweeps_dump + "/poses.txt"), tr(sweeps_dump + "/track.txt");
        po.precision(17);
        tr.precision(17);
        for (const auto& p : mapper.poses()) {
          po << p.sweep_id << ' ' << p.stamp_us << ' ' << p.keyframe;
          writeIso(po, p.T_world_robot);
          writeIso(po, p.T_world_robot_odometry);
          po << '\n';
        }
        for (const auto& [t, T] : track_true) {
          tr << t;
          writeIso(tr, T);
          tr << '\n';
        }
      }
      facts.keyframes = mapper.keyframes();
      facts.loops = mapper.loopClosures();
      if (!thresholds.empty()) {
        std::sort(thresholds.begin(), thresholds.end());
        facts.hot_median_c = thresholds[thresholds.size() / 2];
      }
      for (const auto& v : truth) {
        TruthRow r;
        r.name = v.name;
        if (!v.posture.empty()) r.posture = v.posture;
        if (!v.cover_kind.empty()) r.cover_kind = v.cover_kind;
        r.length_m = v.length_m;
        r.covered = v.covered;
        r.against_wall = v.against_wall;
        r.full_min = v.full.min;
        r.full_max = v.full.max;
        r.visible_centre = v.visibleCentre();
        r.visible_min = v.visibleBox().min;
        r.visible_max = v.visibleBox().max;
        r.surface_m2 = v.area;
        r.seen_share = v.seenShare();
        r.visible_share = v.visibleShare();
        r.first_seen_us = v.first_seen_us;
        truth_rows.push_back(r);
      }
      // The map for the sheet: each sweep's points moved by its mapper correction.
      std::map<int64_t, Eigen::Isometry3d> corr;
      for (const auto& p : mapper.poses()) corr[p.stamp_us] = p.T_world_robot * p.T_world_robot_odometry.inverse();
      for (const auto& ms : map_samples) {
        const auto it = corr.find(ms.start_us);
        const Eigen::Isometry3d C = it == corr.end() ? Eigen::Isometry3d::Identity() : it->second;
        for (size_t i = 0; i < ms.t.size(); ++i) {
          const Eigen::Vector3d p = C * Eigen::Vector3d(ms.xyz[3 * i], ms.xyz[3 * i + 1], ms.xyz[3 * i + 2]);
          map4.insert(map4.end(), {float(p.x()), float(p.y()), float(p.z()), ms.t[i]});
        }
      }
      {  // Thermal coverage of the mapper's map (what the demo measures: its map.ply is getMap)
        const Mark t_cov0;
        const auto& mm = mapper.map();
        std::vector<float> xyz, temp(mm.temperature_c.begin(), mm.temperature_c.end());
        xyz.reserve(3 * mm.size());
        for (const auto& q : mm.xyz) xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
        std::vector<Eigen::Isometry3d> views;
        for (const auto& T : path_true) views.push_back(T * thermal_mount.T_robot_pan);
        const auto r = fu::thermalCoverage(xyz, temp, views, coverageConfig(thermal_mount));
        if (const std::string dump = arg(argc, argv, "--coverage-dump", ""); !dump.empty()) {
          // The measure's inputs (rc-pan-coverage --map): points, temperature, viewpoints.
          std::ofstream d(dump, std::ios::binary);
          const uint64_t n = temp.size(), nv = views.size();
          d.write(reinterpret_cast<const char*>(&n), sizeof n);
          d.write(reinterpret_cast<const char*>(xyz.data()), std::streamsize(xyz.size() * sizeof(float)));
          d.write(reinterpret_cast<const char*>(temp.data()), std::streamsize(temp.size() * sizeof(float)));
          d.write(reinterpret_cast<const char*>(&nv), sizeof nv);
          for (const auto& T : views) d.write(reinterpret_cast<const char*>(T.matrix().data()), 16 * sizeof(double));
        }
        facts.coverage_points = r.points_fraction();
        facts.coverage_reachable = r.reachable_fraction();
        facts.coverage_reachable_cells = long(r.reachable_cells);
        facts.coverage_cells = long(r.cells);
        diag.set("map_points", r.points);  // the mapper's map (the demo's map.ply: getMap), to compare
        {  // The same measure on the voxels' own temperatures only (without the map's surface rule)
          std::vector<float> own(temp);
          for (size_t i = 0; i < own.size() && i < mm.temperature_from_surface.size(); ++i)
            if (mm.temperature_from_surface[i]) own[i] = NAN;
          const auto ro = fu::thermalCoverage(xyz, own, views, coverageConfig(thermal_mount));
          diag.set("coverage_surface_rule_voxels", mm.surfaceTemperatures())
              .set("coverage_own_points_with_temperature", ro.points_fraction())
              .set("coverage_own_reachable_surface_seen", ro.reachable_fraction());
        }
        const Spent c = t_cov0.since();
        diag.set("wall_coverage_s", c.wall_s).set("cpu_coverage_s", c.cpu_s);
      }
      // The capture: the rest of this thread's loop, or the simulation thread's own time.
      const Spent spent_capture = pipeline ? spent_capture_thread : spent_loop - spent_truth - spent_fusion - spent_mapper - spent_victims;
      diag.set("wall_loop_s", spent_loop.wall_s).set("wall_truth_s", spent_truth.wall_s).set("wall_fusion_s", spent_fusion.wall_s)
          .set("wall_mapper_s", spent_mapper.wall_s).set("wall_victim_evidence_s", spent_victims.wall_s)
          .set("wall_capture_s", spent_capture.wall_s);
      diag.set("cpu_loop_s", spent_loop.cpu_s).set("cpu_truth_s", spent_truth.cpu_s).set("cpu_fusion_s", spent_fusion.cpu_s)
          .set("cpu_mapper_s", spent_mapper.cpu_s).set("cpu_victim_evidence_s", spent_victims.cpu_s)
          .set("cpu_capture_s", spent_capture.cpu_s);
      // The component's own victims (StreamFusion::victims) against this tool's tracker replay.
      const auto core_victims = core->victims();
      diag.set("core_victims", core_victims.size()).set("last_error", core->status().last_error);
      if (!work.empty()) {
        writeReplay(work, seed, facts, truth_rows, keyframes, sweeps, pose_rows);
        std::ofstream m(work + "/map-" + std::to_string(seed) + ".bin", std::ios::binary);
        const float b[6] = {float(scene_bounds.min.x()), float(scene_bounds.min.y()), float(scene_bounds.min.z()),
                            float(scene_bounds.max.x()), float(scene_bounds.max.y()), float(scene_bounds.max.z())};
        m.write(reinterpret_cast<const char*>(b), sizeof b);
        m.write(reinterpret_cast<const char*>(map4.data()), std::streamsize(map4.size() * sizeof(float)));
      }
      const std::vector<PoseRow> error_poses = has(argc, argv, "--error-terms") ? pose_rows : std::vector<PoseRow>{};
      const Evaluation& check =
          evaluated.emplace(evaluate(seed, facts, truth_rows, keyframes, sweeps, tcfg, match_m, items, pose_rows, error_poses));
      double worst = 0;
      bool same = check.live.size() == core_victims.size();
      for (size_t i = 0; same && i < core_victims.size(); ++i) {
        same = core_victims[i].id == check.live[i].id;
        worst = std::max(worst, (core_victims[i].centroid - check.live[i].centroid).norm());
      }
      if (arg(argc, argv, "--core-tracker", "0") != "0")
        diag.set("replay_equals_core", same && worst < 1e-6).set("replay_vs_core_max_m", worst);
    }
    const std::vector<PoseRow> error_poses = has(argc, argv, "--error-terms") ? pose_rows : std::vector<PoseRow>{};
    const std::vector<PoseRow> rejection_poses = has(argc, argv, "--rejections") ? pose_rows : std::vector<PoseRow>{};
    Evaluation ev = evaluated ? std::move(*evaluated)
                              : evaluate(seed, facts, truth_rows, keyframes, sweeps, tcfg, match_m, items, pose_rows, error_poses,
                                         rejection_poses);
    Json& js = ev.js;
    // What the run cost: the process's CPU time (every thread, getrusage), its peak memory.
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double cpu_user = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec);
    const double cpu_sys = double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
    js.set("diag", diag).set("mode", replay_dir.empty() ? "simulated" : "replayed")
        .set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count())
        .set("cpu_s", cpu_user + cpu_sys).set("cpu_user_s", cpu_user).set("cpu_system_s", cpu_sys)
        .set("cpu_s_per_simulated_s", facts.simulated_s > 0 ? Json(double(cpu_user + cpu_sys) / facts.simulated_s) : Json(nullptr))
        .set("max_rss_mb", double(ru.ru_maxrss) / 1024.0);
    if (!sheet_png.empty() && !map4.empty()) drawSheet(sheet_png, sheet_title, map4, scene_bounds, truth_rows, ev);
    if (!out_path.empty()) rc::io::writeJsonFile(out_path, js);
    std::cout << js.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-experiment-victims: " << e.what() << "\n";
    return 1;
  }
}
