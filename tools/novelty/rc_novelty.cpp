// rc-novelty REFERENCE CURRENT [--json FILE] [--ply FILE] [--png FILE] [--register] [--voxel M]
//             [--k K] [--no-disappeared] [--seed N]
// Detects what appeared in CURRENT and what disappeared from REFERENCE (PLY or PCD clouds in one
// frame, or registered first with --register), prints each novelty and writes the segmented
// points. Exit codes: 0 done, 1 failure (message on stderr), 2 bad usage.
#include <rc/cli/args.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/json.hpp>
#include <rc/io/pcd.hpp>
#include <rc/registration/registration.hpp>
#include <rc/novelty/detector.hpp>
#include <rc/novelty/render.hpp>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

using namespace rc::novelty;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: rc-novelty REFERENCE CURRENT [--json FILE] [--ply FILE] [--png FILE] [--register]\n"
               "                  [--voxel M] [--k K] [--no-disappeared] [--seed N]\n"
               "  REFERENCE, CURRENT  PLY or PCD clouds (x y z), metres, one frame\n"
               "  --json FILE         the report (docs/novelty.md)\n"
               "  --ply FILE          the segmented points (x y z novelty appeared)\n"
               "  --png FILE          a rendering with the superquadrics drawn\n"
               "  --register          align CURRENT onto REFERENCE first (point-to-plane ICP)\n"
               "  --voxel M           sampling scale, m (0.05)\n"
               "  --k K               the threshold knob, sigma (4)\n");
  return 2;
}

rc::io::Cloud readAny(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : ext) c = char(std::tolower(c));
  if (ext == "ply") return rc::io::readPly(path);
  if (ext == "pcd") return rc::io::readPcd(path);
  throw std::runtime_error(path + ": unknown extension (want .ply or .pcd)");
}

Points toPoints(const rc::io::Cloud& c) {
  Points p(c.size());
  for (size_t i = 0; i < c.size(); ++i) p[i] = Eigen::Vector3f(c.x[i], c.y[i], c.z[i]);
  return p;
}

// Figures to nine significant digits, as the report has always carried them.
rc::io::Json num(double v) { return rc::io::Json::sig(v, 9); }

rc::io::Json vec3(const Eigen::Vector3d& v) { return rc::io::Json::array({num(v.x()), num(v.y()), num(v.z())}); }

// The 3x4 [R | t], row-major.
rc::io::Json poseJson(const Eigen::Isometry3d& T) {
  rc::io::Json a = rc::io::Json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a.push(num(T.matrix()(r, c)));
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  std::string ref_path, cur_path, json_path, ply_path, png_path;
  bool do_register = false;
  DetectorConfig cfg;
  try {
    rc::cli::Args args(argc, argv);
    while (args.next()) {
      const std::string& a = args.arg();
      auto next = [&] { return args.value(); };
      if (a == "--json") json_path = next();
      else if (a == "--ply") ply_path = next();
      else if (a == "--png") png_path = next();
      else if (a == "--register") do_register = true;
      else if (a == "--voxel") cfg.voxel_m = std::stod(next());
      else if (a == "--k") cfg.mahalanobis_k = std::stod(next());
      else if (a == "--seed") cfg.seed = std::stoull(next());
      else if (a == "--no-disappeared") cfg.detect_disappeared = false;
      else if (a == "-h" || a == "--help") return usage();
      else if (!a.empty() && a[0] == '-') {
        std::fprintf(stderr, "rc-novelty: unknown option %s\n", a.c_str());
        return usage();
      } else if (ref_path.empty()) ref_path = a;
      else if (cur_path.empty()) cur_path = a;
      else return usage();
    }
    if (ref_path.empty() || cur_path.empty()) return usage();
    cfg.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-novelty: %s\n", e.what());
    return 2;
  }
  try {
    const rc::io::Cloud ref_cloud = readAny(ref_path), cur_cloud = readAny(cur_path);
    Points ref = toPoints(ref_cloud), cur = toPoints(cur_cloud);
    Eigen::Isometry3d T_reg = Eigen::Isometry3d::Identity();
    if (do_register) {
      rc::reg::Params p;
      p.method = rc::reg::Method::PointToPlane;
      p.threads = 2;
      p.rejection.max_distance = 0.3;
      p.kernel.type = rc::reg::Kernel::Huber;
      p.kernel.scale = 0.05;
      rc::reg::Registration reg(p);
      const auto target = rc::reg::voxelDownsample(rc::reg::fromIoCloud(ref_cloud), 0.05);
      const auto source = rc::reg::voxelDownsample(rc::reg::fromIoCloud(cur_cloud), 0.05);
      reg.setTarget(target);
      const auto r = reg.align(source);
      T_reg.matrix() = r.T_target_source;
      const Eigen::Isometry3f Tf = T_reg.cast<float>();
      for (auto& q : cur) q = Tf * q;
      std::printf("registered: fitness %.3f, inlier rmse %.4f m, %d iterations (%s)\n", r.fitness, r.inlier_rmse,
                  r.iterations, r.stop_reason.c_str());
    }
    const DetectionResult res = detectNovelty(ref, cur, cfg);
    std::printf("reference %zu points, current %zu points; mixtures %zu / %zu components; EMD %.4f m; "
                "noise %.4f m; %.3f s\n",
                ref.size(), cur.size(), res.reference_mixture.size(), res.current_mixture.size(), res.emd,
                res.noise_sigma_m, res.seconds);
    for (size_t i = 0; i < res.objects.size(); ++i) {
      const auto& o = res.objects[i];
      std::printf("novelty %zu: %s, %zu points, centroid (%.3f, %.3f, %.3f)", i, o.appeared ? "appeared" : "disappeared",
                  o.points.size(), o.centroid.x(), o.centroid.y(), o.centroid.z());
      if (o.has_shape) {
        const auto t = o.shape.T_world_object.translation();
        std::printf("; superquadric a = (%.3f, %.3f, %.3f) m, e = (%.2f, %.2f), centre (%.3f, %.3f, %.3f), "
                    "residual %.4f m",
                    o.shape.a.x(), o.shape.a.y(), o.shape.a.z(), o.shape.e1, o.shape.e2, t.x(), t.y(), t.z(),
                    o.shape.residual_m);
      }
      std::printf("\n");
    }
    if (res.objects.empty()) std::printf("no novelty\n");
    if (!json_path.empty()) {
      using rc::io::Json;
      Json j = Json::object();
      j.set("reference", ref_path)
          .set("current", cur_path)
          .set("reference_points", ref.size())
          .set("current_points", cur.size())
          .set("reference_components", res.reference_mixture.size())
          .set("current_components", res.current_mixture.size())
          .set("emd", num(res.emd))
          .set("noise_sigma_m", num(res.noise_sigma_m))
          .set("k", num(cfg.mahalanobis_k))
          .set("voxel_m", num(cfg.voxel_m))
          .set("T_reference_current", poseJson(res.T_reference_current * T_reg))
          .set("seconds", num(res.seconds));
      Json& novelties = j["novelties"] = Json::array();
      for (size_t i = 0; i < res.objects.size(); ++i) {
        const auto& ob = res.objects[i];
        Json n = Json::object();
        n.set("id", i).set("appeared", ob.appeared).set("points", ob.points.size()).set("centroid", vec3(ob.centroid));
        if (ob.has_shape)
          n.set("superquadric", Json::object()
                                    .set("a", vec3(ob.shape.a))
                                    .set("e1", num(ob.shape.e1))
                                    .set("e2", num(ob.shape.e2))
                                    .set("residual_m", num(ob.shape.residual_m))
                                    .set("world_from_object", poseJson(ob.shape.T_world_object)));
        novelties.push(std::move(n));
      }
      rc::io::writeJsonFile(json_path, j);
    }
    if (!ply_path.empty()) {
      rc::io::Cloud out;
      out.property("novelty");
      out.property("appeared");
      auto& id = out.property("novelty");  // both columns exist: references stay valid
      auto& app = out.property("appeared");
      for (size_t i = 0; i < res.objects.size(); ++i)
        for (const auto& q : res.objects[i].points) {
          out.x.push_back(q.x()), out.y.push_back(q.y()), out.z.push_back(q.z());
          id.push_back(float(i));
          app.push_back(res.objects[i].appeared ? 1.0f : 0.0f);
        }
      out.comment = "rc-novelty: segmented change of " + cur_path + " against " + ref_path;
      rc::io::writePly(ply_path, out);
    }
    if (!png_path.empty()) {
      Points shown = ref;
      renderScene(png_path, shown, res);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-novelty: %s\n", e.what());
    return 1;
  }
  return 0;
}
