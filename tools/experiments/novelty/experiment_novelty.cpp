// The novelty experiment: reference and current maps from independent simulated runs, each
// built by the desktop's mapper (rc::mapping::Mapper, etc/mapper.conf's defaults: icp_odometry_loop)
// from estimated poses, scored against the simulator's scenes. Six cases: the empty room against
// a box, a cylinder, a sphere; a box removed, a box moved; no change.
//
// One run: the Robex (rc_lab_room_sweeps: wheel odometry with the Robex's typical slip and radius
// errors, the nodding UTM-30LX of etc/rigs/nodding.conf with its quantised encoder, 1 cm range
// noise, 7 sub-rays) drives the three stops of etc/scenes/novelty-*.path, each stop moved by up
// to 0.2 m and turned by up to 15 deg and the run started after a wait of up to 2 s, all drawn
// from the run's seed; a nodding sweep at each stop. The sweeps are placed by the odometry and
// registered by the mapper; its global map (3 cm voxels) is the run's map. Seed N: the current
// run uses seed N, the reference run seed 1000 + N (other noise, stops, stamps). Each run's
// odometry frame starts at its true start pose; the current map is further moved by a rigid
// error of 0.2-0.5 deg and 1-2 cm (the start pose given to the robot is known to that much).
//
// Truth per map point (the map is the mapper's estimate, not the truth): on a novel primitive of
// its own scene when that primitive's surface is its nearest (within 5 cm), and changed when it
// is more than 3 cm from every surface of the other scene (1 cm noise and the map's own error
// make nearer points indistinguishable: don't care); else unchanged.
//
// The detector runs with the visibility test (rc::novelty::Viewpoints: the laser head at every
// sweep of each run, by the mapper's poses and the rig file's head mount): what one run never saw
// is not a change; --no-visibility for the detector without it (diagnostic).
//
//   experiment_novelty --scenes DIR --cache DIR --seed N --out JSON [--png PNG] [--case NAME]
//                      [--k K] [--export DIR] [--rig etc/rigs/nodding.conf] [--no-visibility]
// RC_NOVELTY_DUMP=DIR (diagnostic): per matched object a text file of its points (O), its own map
// within 1 m (M), its map's viewpoints (V), the noise (S) and the true shape (T: a, e1, e2, centre,
// rotation column-major).
#include "sim_sweeps.hpp"

#include <rc/cli/args.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/json.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/novelty/detector.hpp>
#include <rc/novelty/render.hpp>
#include <rc/simulation/scene.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace rc::novelty;
using rc::io::Json;

namespace {

struct Case {
  std::string name, ref_scene, cur_scene;
};

struct Counts {
  double tp = 0, fp = 0, fn = 0;
  void add(const Counts& o) { tp += o.tp, fp += o.fp, fn += o.fn; }
  double precision() const { return tp + fp > 0 ? tp / (tp + fp) : 1.0; }
  double recall() const { return tp + fn > 0 ? tp / (tp + fn) : 1.0; }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
};

bool isNovel(const rc::sim::Scene& s, int prim) {
  return prim >= 0 && s.primitives()[prim].name.rfind("novel_", 0) == 0;
}


Counts score(const std::vector<int8_t>& truth, const std::vector<uint8_t>& pred) {
  Counts c;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] < 0) continue;
    if (pred[i] && truth[i]) ++c.tp;
    else if (pred[i]) ++c.fp;
    else if (truth[i]) ++c.fn;
  }
  return c;
}

SuperquadricParams truthShape(const rc::sim::Primitive& p) {
  SuperquadricParams s;
  if (const auto* b = std::get_if<rc::sim::Box>(&p.shape)) {
    s.a = b->size / 2;
    s.e1 = s.e2 = 0.1;
    s.T_world_object.linear() = b->R_world_box;
    s.T_world_object.translation() = b->centre;
  } else if (const auto* c = std::get_if<rc::sim::Cylinder>(&p.shape)) {
    s.a = Eigen::Vector3d(c->radius, c->radius, c->height / 2);
    s.e1 = 0.1, s.e2 = 1;
    const Eigen::Vector3d z = c->axis.normalized();
    const Eigen::Vector3d x = z.unitOrthogonal(), y = z.cross(x);
    s.T_world_object.linear() << x, y, z;
    s.T_world_object.translation() = c->base + z * c->height / 2;
  } else if (const auto* sp = std::get_if<rc::sim::Sphere>(&p.shape)) {
    s.a = Eigen::Vector3d::Constant(sp->radius);
    s.e1 = s.e2 = 1;
    s.T_world_object.translation() = sp->centre;
  }
  return s;
}

struct ShapeStats {
  std::vector<double> size_pct, pos_m, rot_deg;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}


// A rigid error like a start pose known to a few cm: rotation in [rot_min, rot_max] deg about a
// random axis, translation of [t_min, t_max] m in a random direction.
Eigen::Isometry3d startPoseError(uint64_t seed, double rot_min_deg, double rot_max_deg, double t_min_m, double t_max_m) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 7);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng)), dir(n(rng), n(rng), n(rng));
  axis.normalize(), dir.normalize();
  const double ang = (rot_min_deg + (rot_max_deg - rot_min_deg) * u(rng)) * M_PI / 180;
  const double t = t_min_m + (t_max_m - t_min_m) * u(rng);
  Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
  E.linear() = Eigen::AngleAxisd(ang, axis).toRotationMatrix();
  E.translation() = t * dir;
  return E;
}

// The path of one run: the three stops of etc/scenes/novelty-*.path, moved and turned by the seed.
std::string runPath(uint64_t seed) {
  std::mt19937_64 rng(seed * 7919 + 11);
  std::uniform_real_distribution<double> d(-0.2, 0.2), turn(-15, 15), wait(0, 2);
  const double stops[3][2] = {{-1.5, -1.0}, {0.0, -1.0}, {1.0, -1.4}};
  std::ostringstream p;
  p.precision(6);
  p << std::fixed;
  p << "version 1\npath novelty-run\nrobot robex\n";
  p << "start " << stops[0][0] + d(rng) << " " << stops[0][1] + d(rng) << " " << turn(rng) << "deg\n";
  p << "speed 0.15\nwait " << wait(rng) << "\nscan n1\nwait 10\n";
  for (int k = 1; k < 3; ++k) {
    p << "waypoint " << stops[k][0] + d(rng) << " " << stops[k][1] + d(rng) << "\n";
    p << "turnby " << turn(rng) << "deg\nscan n" << k + 1 << "\nwait 10\n";
  }
  return p.str();
}

struct RunMap {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> viewpoints;  // the laser head at every sweep, by the mapper's poses
  double ate_rmse_m = 0, final_drift_m = 0;  // the mapper's trajectory against the truth
  int keyframes = 0, loops = 0, rejected = 0;
};

RunMap mapRun(const std::string& scene_file, const std::string& cache_root, uint64_t seed, const Eigen::Isometry3d& T_robot_head) {
  rc::experiments::SimSweepConfig c;
  c.scene_file = scene_file;
  c.path_file = "novelty-run";
  c.path_text = runPath(seed);
  c.seed = seed;
  rc::experiments::SimSweeps s;
  const std::string dir = cache_root + "/" + std::filesystem::path(scene_file).stem().string() + "-seed" + std::to_string(seed);
  if (!rc::experiments::loadCached(dir, c, s)) {
    s = rc::experiments::simulateSweeps(c);
    rc::experiments::saveSweeps(dir, c, s);
  }
  rc::mapping::MapperConfig mc;  // etc/mapper.conf's defaults
  rc::mapping::Mapper mapper(mc, rc::mapping::makeRegistrar(mc.registration));
  RunMap r;
  for (const auto& sw : s.sweeps) {
    const auto a = mapper.addSweep(sw);
    if (!a.warning.empty()) ++r.rejected;
  }
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& p : mapper.poses()) {
    poses.push_back(p.T_world_robot);
    r.viewpoints.push_back((p.T_world_robot * T_robot_head).translation().cast<float>());
  }
  const auto e = rc::mapping::trajectoryErrors(poses, s.truth);
  r.ate_rmse_m = e.ate_rmse_m;
  r.final_drift_m = e.final_drift_m;
  r.keyframes = mapper.keyframes();
  r.loops = mapper.loopClosures();
  r.points = mapper.map().xyz;
  return r;
}

// The scene's novel primitives, each as a scene of its own (for the distance to it alone).
std::map<int, rc::sim::Scene> novelScenes(const std::string& scene_file, const rc::sim::Scene& own) {
  std::ifstream f(scene_file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  auto isPrimitive = [](const std::string& l) {
    for (const char* k : {"box ", "cylinder ", "sphere ", "plane ", "mesh "})
      if (l.rfind(k, 0) == 0) return true;
    return false;
  };
  std::map<int, rc::sim::Scene> out;
  for (size_t pi = 0; pi < own.primitives().size(); ++pi) {
    if (!isNovel(own, int(pi))) continue;
    const std::string tag = "name " + own.primitives()[pi].name + " ";
    std::string text;
    for (const auto& l : lines)
      if (!isPrimitive(l) || l.find(tag) != std::string::npos) text += l + "\n";
    out.emplace(int(pi), rc::sim::Scene::parse(text, own.primitives()[pi].name,
                                               std::filesystem::path(scene_file).parent_path().string()));
  }
  return out;
}

struct Labels {
  std::vector<int8_t> truth;   // 1 changed, 0 unchanged, -1 don't care
  std::vector<int> primitive;  // novel primitive of the own scene the point lies on, -1 none
};

Labels label(const std::vector<Eigen::Vector3f>& pts, const rc::sim::Scene& room, const std::map<int, rc::sim::Scene>& novel,
             const rc::sim::Scene& other) {
  Labels L;
  L.truth.assign(pts.size(), 0);
  L.primitive.assign(pts.size(), -1);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i].cast<double>();
    const double d_room = room.distanceToSurface(p);
    for (const auto& [pi, sc] : novel) {
      const double d = sc.distanceToSurface(p);
      if (d < 0.05 && d < d_room) {
        L.primitive[i] = pi;
        L.truth[i] = other.distanceToSurface(p) > 0.03 ? 1 : -1;
      }
    }
  }
  return L;
}

}  // namespace

const char* const kUsage =
    "usage: experiment_novelty [--scenes DIR] [--cache DIR] [--seed N] [--out JSON] [--png PNG] [--case NAME]\n"
    "                          [--k K] [--export DIR] [--rig etc/rigs/nodding.conf] [--no-visibility]\n"
    "The novelty experiment for one seed (the header of experiment_novelty.cpp says what it measures):\n"
    "  --scenes DIR     the scenes (default etc/scenes); --cache DIR: the maps' cache\n"
    "                   (default out/experiments/novelty_cache)\n"
    "  --seed N         the current run's seed; the reference run's is 1000 + N (default 1)\n"
    "  --out JSON       the figures (default out/experiments/novelty.json); --png PNG: a picture\n"
    "  --case NAME      one case only: box, cylinder, sphere, removed, moved, no_change\n"
    "  --k K            the detector's Mahalanobis threshold (default DetectorConfig's)\n"
    "  --export DIR     the maps as files; --rig FILE: the rig (the laser head on the robot)\n"
    "  --no-visibility  the detector without the visibility test (diagnostic)\n"
    "tests/experiments/experiment_novelty.py runs it over --seeds A..B.\n";

int main(int argc, char** argv) {
  std::string scenes = "etc/scenes", cache = "out/experiments/novelty_cache", out = "out/experiments/novelty.json", png, only,
              export_dir;
  uint64_t seed = 1;
  std::string rig_file = "etc/rigs/nodding.conf";
  bool visibility = true;
  double k_default = DetectorConfig{}.mahalanobis_k;
  try {
    rc::cli::Args args(argc, argv, kUsage);  // -h, --help: the usage on stdout, exit 0
    while (args.next()) {
      const std::string& a = args.arg();
      auto next = [&] { return args.value(); };
      if (a == "--scenes") scenes = next();
      else if (a == "--cache") cache = next();
      else if (a == "--out") out = next();
      else if (a == "--png") png = next();
      else if (a == "--seed") seed = std::stoull(next());
      else if (a == "--case") only = next();
      else if (a == "--k") k_default = std::stod(next());
      else if (a == "--export") export_dir = next();
      else if (a == "--rig") rig_file = next();
      else if (a == "--no-visibility") visibility = false;
      else throw std::invalid_argument("unknown option " + a);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "experiment_novelty: %s\n%s", e.what(), kUsage);
    return 2;
  }
  try {
    const std::vector<Case> cases = {
        {"box", "novelty-empty", "novelty-box"},       {"cylinder", "novelty-empty", "novelty-cylinder"},
        {"sphere", "novelty-empty", "novelty-sphere"}, {"removed", "novelty-box", "novelty-empty"},
        {"moved", "novelty-box", "novelty-moved"},     {"no_change", "novelty-empty", "novelty-empty"},
    };
    const rc::sim::Scene room = rc::sim::Scene::load(scenes + "/novelty-empty.scene");
    // The laser head on the robot, from the rig file (etc/rigs/nodding.conf, the Robex's).
    auto rig_keys = rc::geometry::PropertiesFile::load(rig_file);
    const Eigen::Isometry3d T_robot_head = rc::geometry::readRig(rig_keys).T_robot_head;
    std::map<std::string, std::shared_ptr<rc::sim::Scene>> scene_of;
    std::map<std::string, std::map<int, rc::sim::Scene>> novel_of;
    for (const auto& c : cases)
      for (const auto& s : {c.ref_scene, c.cur_scene})
        if (!scene_of.count(s)) {
          scene_of[s] = std::make_shared<rc::sim::Scene>(rc::sim::Scene::load(scenes + "/" + s + ".scene"));
          novel_of[s] = novelScenes(scenes + "/" + s + ".scene", *scene_of[s]);
        }
    const uint64_t ref_seed = 1000 + seed, cur_seed = seed;
    std::map<std::string, RunMap> runs;  // "scene/seed"
    auto run = [&](const std::string& sc, uint64_t sd) -> const RunMap& {
      const std::string key = sc + "/" + std::to_string(sd);
      if (!runs.count(key)) {
        runs[key] = mapRun(scenes + "/" + sc + ".scene", cache, sd, T_robot_head);
        std::fprintf(stderr, "novelty: mapped %s seed %llu: %zu map points, ATE %.3f m, drift %.3f m\n", sc.c_str(),
                     (unsigned long long)sd, runs[key].points.size(), runs[key].ate_rmse_m, runs[key].final_drift_m);
      }
      return runs[key];
    };
    Counts all;
    std::vector<double> size_pct, pos_m, rot_deg;
    int false_alarms = 0, removed_total = 0, removed_found = 0, missed_objects = 0;
    double seconds = 0, map_ate_max = 0, map_drift_max = 0;
    Json per_case = Json::object();
    for (const auto& c : cases) {
      if (!only.empty() && c.name != only) continue;
      const RunMap& RA = run(c.ref_scene, ref_seed);
      const RunMap& RB = run(c.cur_scene, cur_seed);
      for (const RunMap* r : {&RA, &RB}) map_ate_max = std::max(map_ate_max, r->ate_rmse_m), map_drift_max = std::max(map_drift_max, r->final_drift_m);
      const std::vector<Eigen::Vector3f>& A = RA.points;
      std::vector<Eigen::Vector3f> B = RB.points;
      const auto& SA = *scene_of[c.ref_scene];
      const auto& SB = *scene_of[c.cur_scene];
      // Truth before the start-pose error (the labels belong to the map as the mapper made it).
      const Labels LA = label(A, room, novel_of[c.ref_scene], SB), LB = label(B, room, novel_of[c.cur_scene], SA);
      const Eigen::Isometry3f E = startPoseError(seed * 31 + c.name.size(), 0.2, 0.5, 0.01, 0.02).cast<float>();
      for (auto& p : B) p = E * p;
      if (!export_dir.empty()) {
        for (int side = 0; side < 2; ++side) {
          rc::io::Cloud cl;
          for (const auto& p : side ? B : A) cl.x.push_back(p.x()), cl.y.push_back(p.y()), cl.z.push_back(p.z());
          rc::io::writePly(export_dir + "/" + c.name + (side ? "_current.ply" : "_reference.ply"), cl);
        }
      }
      DetectorConfig cfg;
      cfg.mahalanobis_k = k_default;
      cfg.seed = seed;
      Viewpoints views;
      views.reference = RA.viewpoints;
      for (const auto& o : RB.viewpoints) views.current.push_back(E * o);
      const DetectionResult r = visibility ? detectNovelty(A, B, cfg, views) : detectNovelty(A, B, cfg);
      if (std::getenv("RC_NOVELTY_DEBUG")) {
        for (int side = 0; side < 2; ++side) {
          const auto& P = side ? B : A;
          const auto& T = side ? LB.truth : LA.truth;
          const auto& C = side ? r.changed_current : r.changed_reference;
          for (size_t i = 0; i < P.size(); ++i)
            if (C[i] && T[i] == 0) std::fprintf(stderr, "FP %s %d %.3f %.3f %.3f\n", c.name.c_str(), side, P[i].x(), P[i].y(), P[i].z());
        }
        for (const auto& o : views.reference) std::fprintf(stderr, "VIEW 0 %.3f %.3f %.3f\n", o.x(), o.y(), o.z());
        for (const auto& o : views.current) std::fprintf(stderr, "VIEW 1 %.3f %.3f %.3f\n", o.x(), o.y(), o.z());
        for (const auto& o : r.objects)
          std::fprintf(stderr, "OBJ %d n %zu c %.2f %.2f %.2f\n", int(o.appeared), o.indices.size(), o.centroid.x(), o.centroid.y(), o.centroid.z());
      }
      Counts cnt = score(LB.truth, r.changed_current);
      cnt.add(score(LA.truth, r.changed_reference));
      all.add(cnt);
      seconds += r.seconds;
      if (c.name == "no_change") false_alarms += int(r.objects.size());
      Json shapes = Json::array();
      // Objects against the true primitives.
      for (int side = 0; side < 2; ++side) {
        const bool appeared = side == 0;
        const auto& S = appeared ? SB : SA;
        const Labels& L = appeared ? LB : LA;
        for (size_t pi = 0; pi < S.primitives().size(); ++pi) {
          if (!isNovel(S, int(pi))) continue;
          bool present = false;  // does the truth have changed points of this primitive?
          for (size_t i = 0; i < L.primitive.size() && !present; ++i) present = L.primitive[i] == int(pi) && L.truth[i] == 1;
          if (!present) continue;
          const bool removed = c.name == "removed" && !appeared;
          removed_total += removed;
          const NoveltyObject* best = nullptr;
          double best_frac = 0;
          for (const auto& o : r.objects) {
            if (o.appeared != appeared) continue;
            int on = 0;
            for (int i : o.indices) on += L.primitive[size_t(i)] == int(pi);
            const double frac = double(on) / double(o.indices.size());
            if (frac > best_frac) best_frac = frac, best = &o;
          }
          if (!best || best_frac < 0.5) {
            ++missed_objects;
            continue;
          }
          removed_found += removed;
          if (!best->has_shape) continue;
          const ShapeError e = shapeError(best->shape, truthShape(S.primitives()[pi]));
          if (const char* dump = std::getenv("RC_NOVELTY_DUMP")) {
            // Diagnostic: the object's points, its own map around it (reference frame) and the truth.
            const std::string fn = std::string(dump) + "/seed" + std::to_string(seed) + "_" + c.name + "_" +
                                   (appeared ? "app" : "dis") + ".txt";
            std::ofstream d(fn);
            const SuperquadricParams ts = truthShape(S.primitives()[pi]);
            d << "T " << ts.a.transpose() << " " << ts.e1 << " " << ts.e2 << " " << ts.T_world_object.translation().transpose()
              << " " << Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Eigen::Matrix3d(ts.T_world_object.linear()).data()).transpose() << "\n";
            d << "S " << r.noise_sigma_m << "\n";
            for (const auto& q : best->points) d << "O " << q.transpose() << "\n";
            const auto& P = appeared ? B : A;
            const Eigen::Isometry3f Tm = appeared ? r.T_reference_current.cast<float>() : Eigen::Isometry3f::Identity();
            for (const auto& q0 : P) {
              const Eigen::Vector3f q = Tm * q0;
              if ((q.head<2>().cast<double>() - best->centroid.head<2>()).norm() < 1.0 && q.z() < 1.0) d << "M " << q.transpose() << "\n";
            }
            for (const auto& o : (appeared ? views.current : views.reference)) d << "V " << (Tm * o).transpose() << "\n";
          }
          size_pct.push_back(e.size_pct);
          pos_m.push_back(e.position_m);
          rot_deg.push_back(e.rotation_deg);
          Json sh = Json::object();
          sh.set("primitive", S.primitives()[pi].name).set("appeared", appeared);
          sh.set("size_error_pct", Json::fixed(e.size_pct, 3)).set("position_error_m", Json::fixed(e.position_m, 4));
          sh.set("rotation_error_deg", Json::fixed(e.rotation_deg, 3));
          shapes.push(sh);
        }
      }
      if (c.name == "box" && !png.empty()) {
        RenderSettings rs;
        rs.title = "novelty-empty vs novelty-box (mapped runs): appeared points red, superquadric wireframe";
        rs.eye = Eigen::Vector3d(-0.3, -1.6, 1.7);
        rs.target = Eigen::Vector3d(1.5, 0.8, 0.15);
        rs.hfov_deg = 60;
        Points moved(B.size());
        for (size_t i = 0; i < B.size(); ++i) moved[i] = r.T_reference_current.cast<float>() * B[i];
        renderScene(png, moved, r, rs);
      }
      Json jc = Json::object();
      jc.set("reference_points", A.size()).set("current_points", B.size()).set("objects", r.objects.size());
      jc.set("tp", cnt.tp).set("fp", cnt.fp).set("fn", cnt.fn);
      jc.set("precision", Json::fixed(cnt.precision(), 4)).set("recall", Json::fixed(cnt.recall(), 4)).set("f1", Json::fixed(cnt.f1(), 4));
      jc.set("shapes", shapes);
      jc.set("reference_map_ate_m", Json::fixed(RA.ate_rmse_m, 4)).set("current_map_ate_m", Json::fixed(RB.ate_rmse_m, 4));
      jc.set("noise_sigma_m", Json::fixed(r.noise_sigma_m, 4)).set("seconds", Json::fixed(r.seconds, 3));
      per_case.set(c.name, jc);
      std::fprintf(stderr, "novelty seed %llu %s: objects %zu tp %.0f fp %.0f fn %.0f f1 %.4f\n", (unsigned long long)seed,
                   c.name.c_str(), r.objects.size(), cnt.tp, cnt.fp, cnt.fn, cnt.f1());
    }
    auto maxOf = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    Json j = Json::object();
    j.set("seed", int64_t(seed)).set("reference_seed", int64_t(ref_seed)).set("current_seed", int64_t(cur_seed));
    j.set("precision", Json::fixed(all.precision(), 4)).set("recall", Json::fixed(all.recall(), 4)).set("f1", Json::fixed(all.f1(), 4));
    j.set("false_alarm_clusters_no_change", false_alarms);
    j.set("removed_detected", Json::fixed(removed_total ? double(removed_found) / removed_total : 0.0, 4));
    j.set("missed_objects", missed_objects);
    j.set("sq_size_error_pct", Json::fixed(mean(size_pct), 3)).set("sq_position_error_m", Json::fixed(mean(pos_m), 4));
    j.set("sq_rotation_error_deg", Json::fixed(mean(rot_deg), 3));
    j.set("sq_size_error_pct_max", Json::fixed(maxOf(size_pct), 3)).set("sq_position_error_m_max", Json::fixed(maxOf(pos_m), 4));
    j.set("shapes", size_pct.size());
    j.set("map_ate_rmse_m_max", Json::fixed(map_ate_max, 4)).set("map_final_drift_m_max", Json::fixed(map_drift_max, 4));
    j.set("visibility_test", visibility);
    j.set("threshold_knob", "mahalanobis_k").set("threshold_default", k_default);
    j.set("seconds_detection", Json::fixed(seconds, 3));
    j.set("start_pose_error", Json::object().set("rotation_deg", Json::array({0.2, 0.5})).set("translation_m", Json::array({0.01, 0.02})));
    j.set("per_case", per_case);
    rc::io::writeJsonFile(out, j);
    std::printf("%s\n", j.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "experiment_novelty: error: %s\n", e.what());
    return 1;
  }
}
