// bench_novelty: the whole detection (sampling, EM, EMD, segmentation, clustering; superquadrics
// timed separately) on pairs of 1e4, 1e5 and 1e6 points, on one thread and on all threads, and
// PCL's octree change detector at the same resolution on the same pairs (single-threaded: its
// octree has no OpenMP or TBB; at its best: warm, the cheaper of its two ways to set the octree's
// bounds by CPU time): times (wall and CPU) and F1 against the simulator's labels, written with rc::io::Json.
#include "sim.hpp"

#include <rc/io/json.hpp>
#include <rc/novelty/detector.hpp>

#include <pcl/common/common.h>
#include <pcl/octree/octree_pointcloud_changedetector.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <sys/resource.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <cstdio>
#include <string>
#include <vector>

using namespace rc::novelty;
using namespace rc::novelty_exp;

namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Pair {
  LabelledCloud ref, cur;
  std::vector<int8_t> truth;  // current: 1 changed, 0 not, -1 don't care
};

double f1Of(const std::vector<int8_t>& truth, const std::vector<uint8_t>& pred, double* p_out = nullptr,
            double* r_out = nullptr) {
  double tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] < 0) continue;
    tp += pred[i] && truth[i];
    fp += pred[i] && !truth[i];
    fn += !pred[i] && truth[i];
  }
  const double p = tp + fp > 0 ? tp / (tp + fp) : 1, r = tp + fn > 0 ? tp / (tp + fn) : 1;
  if (p_out) *p_out = p;
  if (r_out) *r_out = r;
  return p + r > 0 ? 2 * p * r / (p + r) : 0;
}

Pair subsample(const Pair& full, size_t n) {
  Pair p;
  auto take = [&](const LabelledCloud& c, LabelledCloud& out, std::vector<int8_t>* t, const std::vector<int8_t>* tf) {
    const double step = double(c.points.size()) / double(n);
    for (size_t i = 0; i < n; ++i) {
      const size_t j = std::min(c.points.size() - 1, size_t(i * step));
      out.points.push_back(c.points[j]);
      out.primitive.push_back(c.primitive[j]);
      if (t) t->push_back((*tf)[j]);
    }
  };
  take(full.ref, p.ref, nullptr, nullptr);
  take(full.cur, p.cur, &p.truth, &full.truth);
  return p;
}

// FNV-1a over the segmentation and the mixtures' parameters (to check that a faster
// implementation gives the same result bit for bit).
uint64_t fingerprint(const DetectionResult& r) {
  uint64_t h = 1469598103934665603ULL;
  auto bytes = [&](const void* p, size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  };
  bytes(r.changed_current.data(), r.changed_current.size());
  bytes(r.changed_reference.data(), r.changed_reference.size());
  for (const Mixture* m : {&r.reference_mixture, &r.current_mixture})
    for (const auto& g : m->components) {
      bytes(&g.weight, sizeof(double));
      bytes(g.mean.data(), 3 * sizeof(double));
      bytes(g.cov.data(), 9 * sizeof(double));
    }
  return h;
}

struct PclRun {
  double seconds = 0, cpu = 0, f1 = 0, precision = 0, recall = 0;
};

// One timed run of PCL's change detector the way its documentation uses it: build the octree
// on the reference, switch buffers, add the current, read the new voxels' points. bounds: the
// octree's box defined first from both clouds (getMinMax3D, timed too), so that adding points
// never grows the tree; otherwise PCL grows it as points arrive (its default).
PclRun runPclOnce(const pcl::PointCloud<pcl::PointXYZ>::Ptr& a, const pcl::PointCloud<pcl::PointXYZ>::Ptr& b,
                  const Pair& p, double resolution, bool bounds) {
  PclRun r;
  std::vector<int> idx;
  const double t0 = now(), c0 = cpuSeconds();
  pcl::octree::OctreePointCloudChangeDetector<pcl::PointXYZ> oct(resolution);
  if (bounds) {
    pcl::PointXYZ lo_a, hi_a, lo_b, hi_b;
    pcl::getMinMax3D(*a, lo_a, hi_a);
    pcl::getMinMax3D(*b, lo_b, hi_b);
    oct.defineBoundingBox(std::min(lo_a.x, lo_b.x), std::min(lo_a.y, lo_b.y), std::min(lo_a.z, lo_b.z),
                          std::max(hi_a.x, hi_b.x), std::max(hi_a.y, hi_b.y), std::max(hi_a.z, hi_b.z));
  }
  oct.setInputCloud(a);
  oct.addPointsFromInputCloud();
  oct.switchBuffers();
  oct.setInputCloud(b);
  oct.addPointsFromInputCloud();
  oct.getPointIndicesFromNewVoxels(idx);
  r.seconds = now() - t0;
  r.cpu = cpuSeconds() - c0;
  std::vector<uint8_t> pred(p.cur.points.size(), 0);
  for (int i : idx) pred[i] = 1;
  r.f1 = f1Of(p.truth, pred, &r.precision, &r.recall);
  return r;
}

// PCL at its best: warm (one untimed run first), the median of `repeats` timed runs, like ours.
PclRun runPcl(const Pair& p, double resolution, int repeats, bool bounds) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr a(new pcl::PointCloud<pcl::PointXYZ>), b(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& q : p.ref.points) a->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  for (const auto& q : p.cur.points) b->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  runPclOnce(a, b, p, resolution, bounds);
  std::vector<PclRun> runs;
  for (int r = 0; r < std::max(1, repeats); ++r) runs.push_back(runPclOnce(a, b, p, resolution, bounds));
  // The median wall time and, apart, the median CPU time (on a loaded machine a single-threaded
  // run's CPU time is the better estimate of its wall time on an idle core).
  std::vector<double> cpu;
  for (const auto& r : runs) cpu.push_back(r.cpu);
  std::sort(cpu.begin(), cpu.end());
  std::sort(runs.begin(), runs.end(), [](const PclRun& x, const PclRun& y) { return x.seconds < y.seconds; });
  PclRun m = runs[runs.size() / 2];
  m.cpu = cpu[cpu.size() / 2];
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenes = "etc/scenes", cache = "out/bench/novelty_cache", out = "out/bench/novelty.json";
  int repeats = 3;
  std::string only;  // e.g. "1e6": that size only (profiling)
  int threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--scenes") scenes = argv[i + 1];
    else if (a == "--cache") cache = argv[i + 1];
    else if (a == "--out") out = argv[i + 1];
    else if (a == "--repeats") repeats = std::stoi(argv[i + 1]);
    else if (a == "--only") only = argv[i + 1];
    else if (a == "--threads") threads = std::stoi(argv[i + 1]);
  }
  // --threads N: at most N worker threads (profiling; the default is all cores).
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  // 308 lines per stop x 3 stops x 1081 beams ~ 1.0e6 points per map.
  SweepSettings sa, sb;
  sa.lines_per_stop = sb.lines_per_stop = 308;
  sa.seed = 1, sb.seed = 2;
  Pair full;
  full.ref = cachedMap(scenes + "/novelty-empty.scene", cache, sa);
  full.cur = cachedMap(scenes + "/novelty-box.scene", cache, sb);
  const auto empty = rc::sim::Scene::load(scenes + "/novelty-empty.scene");
  const auto boxs = rc::sim::Scene::load(scenes + "/novelty-box.scene");
  const int novel = boxs.findPrimitive("novel_box");
  for (size_t i = 0; i < full.cur.points.size(); ++i) {
    int8_t t = 0;
    if (full.cur.primitive[i] == novel) t = empty.distanceToSurface(full.cur.points[i].cast<double>()) > 0.02 ? 1 : -1;
    full.truth.push_back(t);
  }
  Pair full_err = full;
  const Eigen::Isometry3f E = registrationError(77, 0.2, 0.5, 0.01, 0.02).cast<float>();
  for (auto& q : full_err.cur.points) q = E * q;
  rc::io::Json js = rc::io::Json::object();
  // PCL's octree at the detector's own level-0 voxel, so both sides work at one resolution.
  const double cfg_voxel_m = DetectorConfig{}.voxel_m;
  const size_t sizes[3] = {10000, 100000, 1000000};
  const char* names[3] = {"1e4", "1e5", "1e6"};
  for (int s = 0; s < 3; ++s) {
    if (!only.empty() && only != names[s]) continue;
    const Pair p = subsample(full_err, std::min(sizes[s], full_err.cur.points.size()));
    const Pair p0 = subsample(full, std::min(sizes[s], full.cur.points.size()));
    std::vector<double> wall, cpu, wall_sq;
    double f1 = 0, prec = 0, rec = 0;
    for (int r = 0; r < repeats; ++r) {
      DetectorConfig cfg;
      cfg.fit_superquadrics = false;
      const double t0 = now(), c0 = cpuSeconds();
      const DetectionResult res = detectNovelty(p.ref.points, p.cur.points, cfg);
      wall.push_back(now() - t0);
      cpu.push_back(cpuSeconds() - c0);
      f1 = f1Of(p.truth, res.changed_current, &prec, &rec);
      if (r == 0 && std::getenv("RC_NOVELTY_FINGERPRINT"))
        std::fprintf(stderr, "%s: fingerprint %016llx K %zu/%zu changed %ld/%ld objects %zu\n", names[s],
                     (unsigned long long)fingerprint(res), res.reference_mixture.size(), res.current_mixture.size(),
                     long(std::count(res.changed_current.begin(), res.changed_current.end(), 1)),
                     long(std::count(res.changed_reference.begin(), res.changed_reference.end(), 1)), res.objects.size());
      cfg.fit_superquadrics = true;
      const double t1 = now();
      detectNovelty(p.ref.points, p.cur.points, cfg);
      wall_sq.push_back(now() - t1);
    }
    // The same detection on one thread (TBB limited to one worker), as many timed runs.
    std::vector<double> wall_one, cpu_one;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      for (int r = 0; r < repeats; ++r) {
        DetectorConfig cfg;
        cfg.fit_superquadrics = false;
        const double t0 = now(), c0 = cpuSeconds();
        detectNovelty(p.ref.points, p.cur.points, cfg);
        wall_one.push_back(now() - t0);
        cpu_one.push_back(cpuSeconds() - c0);
      }
    }
    const PclRun pcl_grow = runPcl(p, cfg_voxel_m, repeats, false);
    const PclRun pcl_box = runPcl(p, cfg_voxel_m, repeats, true);
    const bool box_best = pcl_box.cpu < pcl_grow.cpu;  // by CPU time (see runPcl)
    const PclRun& pcl = box_best ? pcl_box : pcl_grow;
    const PclRun pcl0 = runPcl(p0, cfg_voxel_m, repeats, box_best);
    const std::string n = names[s];
    using rc::io::Json;
    auto t4 = [](double x) { return Json::fixed(x, 4); };
    // Ours: TBB on all cores, and limited to one worker.
    js.set("seconds_one_thread_" + n, t4(median(wall_one)));
    js.set("cpu_seconds_one_thread_" + n, t4(median(cpu_one)));
    js.set("seconds_all_threads_" + n, t4(median(wall)));
    js.set("cpu_seconds_all_threads_" + n, t4(median(cpu)));
    js.set("seconds_min_all_threads_" + n, t4(*std::min_element(wall.begin(), wall.end())));
    js.set("seconds_min_one_thread_" + n, t4(*std::min_element(wall_one.begin(), wall_one.end())));
    js.set("seconds_all_threads_with_superquadrics_" + n, t4(median(wall_sq)));
    js.set("f1_" + n, t4(f1)).set("precision_" + n, t4(prec)).set("recall_" + n, t4(rec));
    // PCL: single-threaded whatever the cores (its one-thread time is its all-threads time).
    js.set("pcl_seconds_one_thread_" + n, t4(pcl.seconds));
    js.set("pcl_cpu_seconds_one_thread_" + n, t4(pcl.cpu));
    js.set("pcl_seconds_one_thread_grown_bounds_" + n, t4(pcl_grow.seconds));
    js.set("pcl_seconds_one_thread_defined_bounds_" + n, t4(pcl_box.seconds));
    js.set("pcl_bounds_" + n, box_best ? "defined" : "grown");
    // The bounds move the voxel grid's origin, so the two ways split the points differently.
    js.set("pcl_f1_grown_bounds_" + n, t4(pcl_grow.f1)).set("pcl_f1_defined_bounds_" + n, t4(pcl_box.f1));
    js.set("pcl_f1_" + n, t4(pcl.f1)).set("pcl_precision_" + n, t4(pcl.precision)).set("pcl_recall_" + n, t4(pcl.recall));
    js.set("pcl_f1_no_registration_error_" + n, t4(pcl0.f1));
    js.set("pcl_cpu_seconds_one_thread_grown_bounds_" + n, t4(pcl_grow.cpu));
    js.set("pcl_cpu_seconds_one_thread_defined_bounds_" + n, t4(pcl_box.cpu));
    js.set("ours_over_pcl_seconds_one_thread_" + n, Json::fixed(median(wall_one) / pcl.seconds, 2));
    js.set("ours_over_pcl_cpu_seconds_one_thread_" + n, Json::fixed(median(cpu_one) / pcl.cpu, 2));
    std::fprintf(stderr,
                 "%s: ours %.3f s one thread (cpu %.3f), %.3f s all threads, f1 %.3f | pcl %.3f s one thread (%s bounds), "
                 "f1 %.3f (no reg. error %.3f)\n",
                 names[s], median(wall_one), median(cpu_one), median(wall), f1, pcl.seconds,
                 box_best ? "defined" : "grown", pcl.f1, pcl0.f1);
  }
  js.set("goal_seconds_one_thread_1e6", 1.0);
  js.set("points_reference_1e6", full.ref.points.size()).set("points_current_1e6", full.cur.points.size());
  js.set("resolution_m", cfg_voxel_m);
  js.set("threads_all", tbb::this_task_arena::max_concurrency());
  js.set("pcl_threads", 1);
  js.set("timing",
         "wall seconds, median of `repeats` runs each; ours on all threads (TBB, seconds_all_threads_*) and on one "
         "TBB worker (seconds_one_thread_*); PCL's OctreePointCloudChangeDetector (single-threaded) after one untimed "
         "warm-up, the one of its grown and defined octree bounds (pcl_bounds_*) with less CPU time, with the "
         "process's LD_PRELOAD; cpu_seconds_*: CPU time of the process, the better figure on a loaded machine");
  js.set("registration_error", "0.2-0.5 deg, 1-2 cm (seed 77)").set("repeats", repeats);
  rc::io::writeJsonFile(out, js);
  return 0;
}
