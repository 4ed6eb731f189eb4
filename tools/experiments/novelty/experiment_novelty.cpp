// The novelty experiment: simulated map pairs (empty room vs a box, a cylinder, a sphere, a removed
// and a moved box, and no change), 20 seeds each with range noise and a registration error, scored
// against the simulator's labels. Writes one JSON (see docs/novelty.md) and a rendering.
#include "sim.hpp"

#include <rc/io/cloud.hpp>
#include <rc/novelty/detector.hpp>
#include <rc/novelty/render.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

using namespace rc::novelty;
using namespace rc::novelty_exp;

namespace {

struct Case {
  std::string name, ref_scene, cur_scene;
  bool ref_alt_seed = false, cur_alt_seed = false;  // use the second noise realisation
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

// Truth per point: 1 changed, 0 unchanged, -1 don't care (on the new object but within 2 cm of
// the other scene's surfaces: indistinguishable at 1 cm noise).
std::vector<int8_t> truthOf(const LabelledCloud& c, const rc::sim::Scene& own, const rc::sim::Scene& other) {
  std::vector<int8_t> t(c.points.size(), 0);
  for (size_t i = 0; i < c.points.size(); ++i) {
    if (!isNovel(own, c.primitive[i])) continue;
    t[i] = other.distanceToSurface(c.points[i].cast<double>()) > 0.02 ? 1 : -1;
  }
  return t;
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
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenes = "etc/scenes", cache = "out/experiments/novelty_cache", out = "out/experiments/novelty.json",
              png = "out/experiments/novelty_box.png", only;
  int seeds = 20;
  std::string export_dir;  // writes the pairs of seed 1 as PLY (reference/current per case)
  double k_default = DetectorConfig{}.mahalanobis_k;
  bool sweep = true;
  int sweep_seeds = 5;  // the knob at 0.5x and 1.5x on the first seeds of every case
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--scenes") scenes = next();
    else if (a == "--cache") cache = next();
    else if (a == "--out") out = next();
    else if (a == "--png") png = next();
    else if (a == "--seeds") seeds = std::stoi(next());
    else if (a == "--case") only = next();
    else if (a == "--k") k_default = std::stod(next());
    else if (a == "--no-sweep") sweep = false;
    else if (a == "--sweep-seeds") sweep_seeds = std::stoi(next());
    else if (a == "--export") export_dir = next();
    else {
      std::fprintf(stderr, "usage: experiment_novelty [--scenes DIR] [--cache DIR] [--out JSON] [--png PNG] "
                           "[--seeds N] [--case NAME] [--k K] [--no-sweep]\n");
      return 2;
    }
  }
  const std::vector<Case> cases = {
      {"box", "novelty-empty", "novelty-box"},           {"cylinder", "novelty-empty", "novelty-cylinder"},
      {"sphere", "novelty-empty", "novelty-sphere"},     {"removed", "novelty-box", "novelty-empty", false, true},
      {"moved", "novelty-box", "novelty-moved"},         {"no_change", "novelty-empty", "novelty-empty", false, true},
  };
  std::map<std::string, std::shared_ptr<rc::sim::Scene>> scene_of;
  for (const auto& c : cases)
    for (const auto& s : {c.ref_scene, c.cur_scene})
      if (!scene_of.count(s))
        scene_of[s] = std::make_shared<rc::sim::Scene>(rc::sim::Scene::load(scenes + "/" + s + ".scene"));
  const std::vector<double> factors = sweep ? std::vector<double>{1.0, 0.5, 1.5} : std::vector<double>{1.0};
  std::map<double, Counts> total;  // on the sweep seeds, per knob factor
  Counts all_default;               // every seed at the default
  std::map<std::string, Counts> per_case;
  ShapeStats shapes;
  std::map<std::string, ShapeStats> shapes_case;
  int false_alarms = 0, removed_total = 0, removed_found = 0, pairs = 0;
  double seconds = 0;
  std::string per_pair_json;
  for (const auto& c : cases) {
    if (!only.empty() && c.name != only) continue;
    for (int seed = 1; seed <= seeds; ++seed) {
      SweepSettings sr, sc;
      sr.seed = c.ref_alt_seed ? 1000 + seed : seed;
      sc.seed = c.cur_alt_seed ? 1000 + seed : seed;
      const LabelledCloud A = cachedMap(scenes + "/" + c.ref_scene + ".scene", cache, sr);
      LabelledCloud B = cachedMap(scenes + "/" + c.cur_scene + ".scene", cache, sc);
      const auto& SA = *scene_of[c.ref_scene];
      const auto& SB = *scene_of[c.cur_scene];
      const auto tA = truthOf(A, SA, SB), tB = truthOf(B, SB, SA);
      const Eigen::Isometry3f E = registrationError(uint64_t(seed) * 31 + c.name.size(), 0.2, 0.5, 0.01, 0.02).cast<float>();
      for (auto& p : B.points) p = E * p;
      if (!export_dir.empty() && seed == 1) {
        for (int side = 0; side < 2; ++side) {
          rc::io::Cloud cl;
          for (const auto& p : side ? B.points : A.points) cl.x.push_back(p.x()), cl.y.push_back(p.y()), cl.z.push_back(p.z());
          rc::io::writePly(export_dir + "/" + c.name + (side ? "_current.ply" : "_reference.ply"), cl);
        }
      }
      for (double f : factors) {
        if (f != 1.0 && seed > sweep_seeds) continue;
        DetectorConfig cfg;
        cfg.mahalanobis_k = k_default * f;
        cfg.fit_superquadrics = f == 1.0;
        cfg.seed = uint64_t(seed);
        const DetectionResult r = detectNovelty(A.points, B.points, cfg);
        Counts cnt = score(tB, r.changed_current);
        cnt.add(score(tA, r.changed_reference));
        if (seed <= sweep_seeds) total[f].add(cnt);
        if (f == 1.0) all_default.add(cnt);
        if (f != 1.0) continue;
        ++pairs;
        seconds += r.seconds;
        per_case[c.name].add(cnt);
        if (c.name == "no_change") false_alarms += int(r.objects.size());
        // Objects against the true primitives.
        for (int side = 0; side < 2; ++side) {
          const bool appeared = side == 0;
          const auto& S = appeared ? SB : SA;
          const auto& L = appeared ? B : A;
          for (size_t pi = 0; pi < S.primitives().size(); ++pi) {
            if (!isNovel(S, int(pi))) continue;
            bool present = false;  // does the truth have changed points of this primitive?
            for (size_t i = 0; i < L.primitive.size() && !present; ++i)
              present = L.primitive[i] == int(pi) && (appeared ? tB : tA)[i] == 1;
            if (!present) continue;
            const bool removed = c.name == "removed" && !appeared;
            removed_total += removed;
            const NoveltyObject* best = nullptr;
            double best_frac = 0;
            for (const auto& o : r.objects) {
              if (o.appeared != appeared) continue;
              int on = 0;
              for (int i : o.indices) on += L.primitive[i] == int(pi);
              const double frac = double(on) / double(o.indices.size());
              if (frac > best_frac) best_frac = frac, best = &o;
            }
            if (!best || best_frac < 0.5) continue;
            removed_found += removed;
            if (!best->has_shape) continue;
            const ShapeError e = shapeError(best->shape, truthShape(S.primitives()[pi]));
            for (auto* st : {&shapes, &shapes_case[c.name]}) {
              st->size_pct.push_back(e.size_pct);
              st->pos_m.push_back(e.position_m);
              st->rot_deg.push_back(e.rotation_deg);
            }
          }
        }
        if (c.name == "box" && seed == 1 && !png.empty()) {
          Points all = A.points;
          RenderSettings rs;
          rs.title = "novelty-empty vs novelty-box: appeared points red, superquadric wireframe";
          rs.eye = Eigen::Vector3d(-0.3, -1.6, 1.7);
          rs.target = Eigen::Vector3d(1.5, 0.8, 0.15);
          rs.hfov_deg = 60;
          Points moved(B.points.size());
          for (size_t i = 0; i < B.points.size(); ++i) moved[i] = r.T_reference_current.cast<float>() * B.points[i];
          renderScene(png, moved, r, rs);
        }
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "%s    {\"case\": \"%s\", \"seed\": %d, \"reference_points\": %zu, \"current_points\": %zu, "
                      "\"objects\": %zu, \"tp\": %.0f, \"fp\": %.0f, \"fn\": %.0f, \"k_ref\": %zu, \"k_cur\": %zu, "
                      "\"noise_sigma_m\": %.4f, \"seconds\": %.3f}",
                      per_pair_json.empty() ? "" : ",\n", c.name.c_str(), seed, A.points.size(), B.points.size(),
                      r.objects.size(), cnt.tp, cnt.fp, cnt.fn, r.reference_mixture.size(), r.current_mixture.size(),
                      r.noise_sigma_m, r.seconds);
        per_pair_json += buf;
        std::fprintf(stderr, "%s seed %d: objects %zu tp %.0f fp %.0f fn %.0f K %zu/%zu sigma %.4f %.2f s\n", c.name.c_str(),
                     seed, r.objects.size(), cnt.tp, cnt.fp, cnt.fn, r.reference_mixture.size(),
                     r.current_mixture.size(), r.noise_sigma_m, r.seconds);
      }
    }
  }
  double f1_min = total[1.0].f1();
  for (auto& [f, c] : total) f1_min = std::min(f1_min, c.f1());
  FILE* fo = std::fopen(out.c_str(), "w");
  if (!fo) {
    std::fprintf(stderr, "cannot write %s\n", out.c_str());
    return 1;
  }
  const Counts& T = all_default;
  std::fprintf(fo, "{\n  \"precision\": %.4f,\n  \"recall\": %.4f,\n  \"f1\": %.4f,\n", T.precision(), T.recall(), T.f1());
  std::fprintf(fo, "  \"false_alarm_clusters_no_change\": %d,\n", false_alarms);
  std::fprintf(fo, "  \"removed_detected\": %.4f,\n", removed_total ? double(removed_found) / removed_total : 0.0);
  std::fprintf(fo, "  \"sq_size_error_pct\": %.3f,\n  \"sq_position_error_m\": %.4f,\n  \"sq_rotation_error_deg\": %.3f,\n",
               mean(shapes.size_pct), mean(shapes.pos_m), mean(shapes.rot_deg));
  std::fprintf(fo, "  \"sq_size_error_pct_median\": %.3f,\n  \"sq_position_error_m_median\": %.4f,\n  \"sq_rotation_error_deg_median\": %.3f,\n",
               median(shapes.size_pct), median(shapes.pos_m), median(shapes.rot_deg));
  std::fprintf(fo, "  \"threshold_f1_min\": %.4f,\n", sweep ? f1_min : T.f1());
  std::fprintf(fo, "  \"threshold_sweep_seeds\": %d,\n", sweep_seeds);
  std::fprintf(fo, "  \"threshold_knob\": \"mahalanobis_k\",\n  \"threshold_default\": %.3f,\n", k_default);
  std::fprintf(fo, "  \"threshold_f1\": {");
  bool first = true;
  for (auto& [f, c] : total) {
    std::fprintf(fo, "%s\"%.3f\": %.4f", first ? "" : ", ", k_default * f, c.f1());
    first = false;
  }
  std::fprintf(fo, "},\n  \"seconds_per_pair\": %.3f,\n  \"pairs\": %d,\n  \"seeds\": %d,\n", pairs ? seconds / pairs : 0.0,
               pairs, seeds);
  std::fprintf(fo, "  \"registration_error\": {\"rotation_deg\": [0.2, 0.5], \"translation_m\": [0.01, 0.02]},\n");
  std::fprintf(fo, "  \"range_noise_sigma_m\": 0.01,\n  \"per_case\": {");
  first = true;
  for (auto& [name, c] : per_case) {
    const auto& sh = shapes_case[name];
    std::fprintf(fo, "%s\n    \"%s\": {\"precision\": %.4f, \"recall\": %.4f, \"f1\": %.4f, \"sq_size_error_pct\": %.3f, "
                     "\"sq_position_error_m\": %.4f, \"sq_rotation_error_deg\": %.3f, \"shapes\": %zu}",
                 first ? "" : ",", name.c_str(), c.precision(), c.recall(), c.f1(), mean(sh.size_pct), mean(sh.pos_m),
                 mean(sh.rot_deg), sh.size_pct.size());
    first = false;
  }
  std::fprintf(fo, "\n  },\n  \"pairs_detail\": [\n%s\n  ]\n}\n", per_pair_json.c_str());
  std::fclose(fo);
  std::printf("f1 %.4f precision %.4f recall %.4f false alarms %d removed %d/%d f1_min %.4f size %.2f%% pos %.4f m rot %.2f deg\n",
              T.f1(), T.precision(), T.recall(), false_alarms, removed_found, removed_total, f1_min, mean(shapes.size_pct),
              mean(shapes.pos_m), mean(shapes.rot_deg));
  return 0;
}
