// rc-map: maps a directory of fused-sweep PLYs (or any input a SweepSource factory recognises)
// with the mapper's pipeline, printing progress on stderr, and writes into --out:
// map.ply (and map.pcd), poses.json, top_height.png, top_temperature.png.
#include <rc/cli/args.hpp>
#include <rc/mapping/map_io.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/mapping/render.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

namespace fs = std::filesystem;
using namespace rc::mapping;

namespace {

const char* kUsage =
    "usage: rc-map INPUT [--out DIR] [--mode icp|odometry|icp_odometry|icp_odometry_loop]\n"
    "              [--method p2p|p2plane|gicp|thermo] [--voxel M] [--map-voxel M] [--max-range M]\n"
    "              [--z-cut M] [--threads N] [--deskew 0|1] [--pcd]\n"
    "  INPUT: a directory of fused-sweep PLYs (sweep_NNNNNN.ply, docs/mapping.md).\n"
    "  Writes DIR/map.ply, DIR/poses.json, DIR/top_height.png, DIR/top_temperature.png\n"
    "  (and DIR/map.pcd with --pcd); DIR defaults to out/map. --deskew 0: keep each sweep's shape\n"
    "  (no correction of the motion within a sweep; docs/mapping.md).\n";

void writePng(const std::string& path, const RgbImage& img) {
  cv::Mat m(img.height, img.width, CV_8UC3);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = &img.rgb[3 * (size_t(v) * img.width + u)];
      m.at<cv::Vec3b>(v, u) = cv::Vec3b(p[2], p[1], p[0]);
    }
  if (!cv::imwrite(path, m)) throw MappingError("cannot write '" + path + "'");
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, out_dir = "out/map";
  MapperConfig cfg;
  bool pcd = false;
  TopViewOptions top;
  try {
    rc::cli::Args args(argc, argv, kUsage);
    while (args.next()) {
      const std::string& a = args.arg();
      if (a == "--out") out_dir = args.value();
      else if (a == "--mode") cfg.mode = parseMode(args.value());
      else if (a == "--method") cfg.registration.method = args.value();
      else if (a == "--voxel") cfg.registration.voxel_m = args.number();
      else if (a == "--map-voxel") cfg.map_voxel_m = args.number();
      else if (a == "--max-range") cfg.max_range_m = args.number();
      else if (a == "--z-cut") top.z_cut_m = args.number();
      else if (a == "--threads") cfg.registration.threads = int(args.number());
      else if (a == "--deskew") cfg.deskew.enabled = args.number() != 0;
      else if (a == "--pcd") pcd = true;
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option '" + a + "'");
      else if (input.empty()) input = a;
      else throw std::invalid_argument("more than one input ('" + input + "', '" + a + "')");
    }
    if (input.empty()) throw std::invalid_argument("no input given");
    cfg.validate();
    top.metres_per_pixel = cfg.map_voxel_m;  // one pixel per map voxel: solid surfaces
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-map: %s\n%s", e.what(), kUsage);
    return 2;
  }
  try {
    auto source = openSweepSource(input);
    auto reg = cfg.mode == MapperMode::Odometry ? nullptr : makeRegistrar(cfg.registration);
    Mapper mapper(cfg, reg);
    const int n = source->count();
    int done = 0, warnings = 0;
    const auto t0 = std::chrono::steady_clock::now();
    while (auto sweep = source->next()) {
      const AddResult r = mapper.addSweep(*sweep);
      ++done;
      if (!r.warning.empty()) {
        ++warnings;
        std::fprintf(stderr, "\n%s\n", r.warning.c_str());
      }
      const int w = 30, f = n > 0 ? done * w / n : w;
      std::fprintf(stderr, "\rmapping [%.*s%*s] %d/%d sweeps, %d keyframes, %d loops", f, "##############################", w - f, "", done,
                   n, mapper.keyframes(), mapper.loopClosures());
    }
    std::fprintf(stderr, "\n");
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fs::create_directories(out_dir);
    const MapPoints& map = mapper.map();
    saveMap(out_dir + "/map.ply", map);
    if (pcd) saveMap(out_dir + "/map.pcd", map);
    rc::io::writeJsonFile(out_dir + "/poses.json",
                          posesJson(mapper.poses(), modeName(cfg.mode), mapper.keyframes(), mapper.loopClosures()));
    top.colour = TopViewColour::Height;
    RgbImage h = renderTopView(map, top);
    std::vector<Eigen::Isometry3d> traj;
    for (const auto& p : mapper.poses()) traj.push_back(p.T_world_robot);
    drawTrajectory(h, traj, 220, 20, 20, 2);
    writePng(out_dir + "/top_height.png", h);
    top.colour = TopViewColour::Temperature;
    writePng(out_dir + "/top_temperature.png", renderTopView(map, top));
    std::printf("%d sweeps, %d keyframes, %d loop closures, %zu map points, %d rejected registrations, %.1f s -> %s\n", done,
                mapper.keyframes(), mapper.loopClosures(), map.size(), warnings, secs, out_dir.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nrc-map: %s\n", e.what());
    return 1;
  }
}
