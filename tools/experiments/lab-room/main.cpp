// rc-experiment-lab-room: the cost-efficient paper's lab-room runs (24 scans A -> B with small
// turns, 31 scans round the room with large ones) mapped in the four modes, against the
// simulator's truth. Writes the JSON given by --out and the top-view figure given by --png.
//
//   rc-experiment-lab-room --repo ROOT --out FILE.json --png FILE.png [--cache DIR] [--runs 24,31]
//                          [--modes icp,odometry,icp_odometry,icp_odometry_loop] [--quick] [--no-turn-test]
//   rc-experiment-lab-room generate --repo ROOT --run 24|31 --dir DIR [--max-scans N]
//                          [--stride N] [--sub-rays N] [--speed RAD_S]   (fused sweeps for tests)
#include "sim_sweeps.hpp"

#include <rc/cli/args.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/mapping/render.hpp>
#include <rc/io/json.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace rc::mapping;
using rc::experiments::SimSweepConfig;
using rc::experiments::SimSweeps;
using rc::io::Json;

namespace {

struct Args {
  std::map<std::string, std::string> kv;
  std::string get(const std::string& k, const std::string& d = "") const {
    auto it = kv.find(k);
    return it == kv.end() ? d : it->second;
  }
  bool has(const std::string& k) const { return kv.count(k) != 0; }
};

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, c);)
    if (!x.empty()) out.push_back(x);
  return out;
}

void progressBar(const std::string& what, int i, int n) {
  const int w = 30;
  const int f = n > 0 ? i * w / n : 0;
  std::fprintf(stderr, "\r%-28s [%.*s%*s] %d/%d", what.c_str(), f, "##############################", w - f, "", i, n);
  if (i >= n) std::fprintf(stderr, "\n");
}

SimSweepConfig sweepConfig(const std::string& repo, const std::string& run, const Args& a) {
  SimSweepConfig c;
  c.scene_file = repo + "/etc/scenes/lab-room.scene";
  c.path_file = repo + "/etc/scenes/lab-room-" + run + ".path";
  if (a.has("quick")) {
    c.beam_stride = 2;
    c.sub_rays = 1;
    c.tilt_speed_rad_s = 1.5;
  }
  if (a.has("stride")) c.beam_stride = std::stoi(a.get("stride"));
  if (a.has("sub-rays")) c.sub_rays = std::stoi(a.get("sub-rays"));
  if (a.has("speed")) c.tilt_speed_rad_s = std::stod(a.get("speed"));
  if (a.has("max-scans")) c.max_scans = std::stoi(a.get("max-scans"));
  if (a.has("seed")) c.seed = std::stoull(a.get("seed"));
  return c;
}

SimSweeps sweepsFor(const SimSweepConfig& c, const std::string& cache_dir, const std::string& label) {
  SimSweeps s;
  if (!cache_dir.empty() && rc::experiments::loadCached(cache_dir, c, s)) {
    std::fprintf(stderr, "%s: %zu cached sweeps from %s\n", label.c_str(), s.sweeps.size(), cache_dir.c_str());
    return s;
  }
  s = rc::experiments::simulateSweeps(c, [&](int i, int n) { progressBar(label + ": simulating", i, n); });
  if (!cache_dir.empty()) rc::experiments::saveSweeps(cache_dir, c, s);
  return s;
}

struct ModeResult {
  TrajectoryErrors err;
  double seconds = 0;
  int keyframes = 0, loops = 0, rejected = 0;
  std::vector<Eigen::Isometry3d> poses;
  MapPoints map;
  // Per step: true turn, and whether the relative pose matched the truth (1 deg, 3 cm).
  std::vector<std::pair<double, bool>> steps;
};

ModeResult runMode(const SimSweeps& s, MapperMode mode, const std::string& label, const std::vector<double>* yaw_seeds = nullptr) {
  MapperConfig cfg;
  cfg.mode = mode;
  if (yaw_seeds) cfg.icp_yaw_seeds_rad = *yaw_seeds;
  auto reg = mode == MapperMode::Odometry ? nullptr : makeRegistrar(cfg.registration);
  Mapper m(cfg, reg);
  ModeResult r;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < s.sweeps.size(); ++i) {
    const AddResult a = m.addSweep(s.sweeps[i]);
    if (!a.warning.empty()) ++r.rejected;
    if (!label.empty()) progressBar(label, int(i + 1), int(s.sweeps.size()));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& p : m.poses()) r.poses.push_back(p.T_world_robot);
  r.err = trajectoryErrors(r.poses, s.truth);
  r.keyframes = m.keyframes();
  r.loops = m.loopClosures();
  r.map = m.map();
  for (size_t i = 1; i < r.poses.size(); ++i) {
    const Eigen::Isometry3d de = r.poses[i - 1].inverse() * r.poses[i];
    const Eigen::Isometry3d dt = s.truth[i - 1].inverse() * s.truth[i];
    const Eigen::Isometry3d e = dt.inverse() * de;
    const bool held = e.translation().norm() <= 0.03 && Eigen::AngleAxisd(e.linear()).angle() <= M_PI / 180.0;
    r.steps.push_back({s.turn_rad[i], held});
  }
  return r;
}

cv::Mat toMat(const RgbImage& img) {
  cv::Mat m(img.height, img.width, CV_8UC3);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const uint8_t* p = &img.rgb[3 * (size_t(v) * img.width + u)];
      m.at<cv::Vec3b>(v, u) = cv::Vec3b(p[2], p[1], p[0]);
    }
  return m;
}

// Registration alone against turns in place: the Robex stands at s05 of lab-room-24 and turns by
// 0.1 rad steps up to 1.5 rad, a (coarse) sweep at each heading; each is registered to the
// first by mode icp without odometry, once from the no-motion guess only and once with the yaw
// fan. Held: within 1 deg and 3 cm of the truth.
rc::io::Json turnTest(const std::string& repo, const std::string& cache) {
  SimSweepConfig c;
  c.scene_file = repo + "/etc/scenes/lab-room.scene";
  c.path_file = "turn-test";
  c.beam_stride = 2;
  c.sub_rays = 1;
  c.tilt_speed_rad_s = 1.5;
  std::ostringstream p;
  p << "robot robex\nstart -1.070 0.637 0.35\nturnrate 0.3\nscan\nwait 6\n";
  for (int k = 1; k <= 15; ++k) p << "turnby 0.1\nscan\nwait 6\n";
  c.path_text = p.str();
  const SimSweeps s = sweepsFor(c, cache, "turn test");
  double held_plain = 0, held_fan = 0, fail_plain = INFINITY, fail_fan = INFINITY;
  Json turns = Json::array(), plain_list = Json::array(), fan_list = Json::array();
  for (size_t k = 1; k < s.sweeps.size(); ++k) {
    SimSweeps pair;
    pair.sweeps = {s.sweeps[0], s.sweeps[k]};
    pair.truth = {s.truth[0], s.truth[k]};
    pair.turn_rad = {0.0, Eigen::AngleAxisd(s.truth[0].linear().transpose() * s.truth[k].linear()).angle()};
    const std::vector<double> zero{0.0};
    const ModeResult plain = runMode(pair, MapperMode::Icp, "", &zero);
    const ModeResult fan = runMode(pair, MapperMode::Icp, "");
    const double turn = pair.turn_rad[1];
    const bool hp = plain.steps[0].second, hf = fan.steps[0].second;
    if (hp) held_plain = std::max(held_plain, turn); else fail_plain = std::min(fail_plain, turn);
    if (hf) held_fan = std::max(held_fan, turn); else fail_fan = std::min(fail_fan, turn);
    turns.push(Json::sig(turn, 6));
    plain_list.push(hp);
    fan_list.push(hf);
    progressBar("turn test: registering", int(k), int(s.sweeps.size() - 1));
  }
  Json j = Json::object();
  j.set("turns_rad", turns).set("held_no_yaw_search", plain_list).set("held_icp_mode", fan_list);
  j.set("max_turn_held_no_yaw_search_rad", Json::sig(held_plain, 6)).set("min_turn_failed_no_yaw_search_rad", Json::sig(fail_plain, 6));
  j.set("max_turn_held_icp_mode_rad", Json::sig(held_fan, 6)).set("min_turn_failed_icp_mode_rad", Json::sig(fail_fan, 6));
  return j;
}

int generate(const Args& a) {
  const std::string repo = a.get("repo", ".");
  const std::string run = a.get("run", "24");
  const std::string dir = a.get("dir");
  if (dir.empty()) throw std::invalid_argument("generate: --dir DIR is required");
  const SimSweepConfig c = sweepConfig(repo, run, a);
  SimSweeps s;
  if (!rc::experiments::loadCached(dir, c, s)) {
    s = rc::experiments::simulateSweeps(c, [&](int i, int n) { progressBar("simulating lab-room-" + run, i, n); });
    rc::experiments::saveSweeps(dir, c, s);
  }
  std::printf("%zu sweeps in %s\n", s.sweeps.size(), dir.c_str());
  return 0;
}

}  // namespace

const char* kUsage =
    "usage: rc-experiment-lab-room --repo ROOT --out FILE.json --png FILE.png [--cache DIR] [--runs 24,31]\n"
    "                              [--modes icp,odometry,icp_odometry,icp_odometry_loop] [--seed N] [--quick]\n"
    "                              [--no-turn-test]\n"
    "       rc-experiment-lab-room generate --repo ROOT --run 24|31 --dir DIR [--max-scans N]\n"
    "                              [--stride N] [--sub-rays N] [--speed RAD_S]   (fused sweeps for tests)\n"
    "The cost-efficient paper's lab-room runs mapped in the four modes, against the simulator's truth.\n";

int main(int argc, char** argv) {
  try {
    Args a;
    int first = 1;
    const bool gen = argc > 1 && std::string(argv[1]) == "generate";
    if (gen) first = 2;
    for (int i = first; i < argc; ++i) {
      std::string k = argv[i];
      if (k == "-h" || k == "--help") {
        std::fputs(kUsage, stdout);
        return 0;
      }
      if (k.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + k + "'");
      k = k.substr(2);
      static const char* const kKeys[] = {"cache", "dir", "max-scans", "modes", "out", "png", "repo", "run",
                                          "runs", "seed", "speed", "stride", "sub-rays", "quick", "no-turn-test"};
      if (std::find(std::begin(kKeys), std::end(kKeys), k) == std::end(kKeys))
        throw std::invalid_argument("unknown option '--" + k + "' (--help lists the options)");
      if (k == "quick" || k == "no-turn-test") {
        a.kv[k] = "1";
        continue;
      }
      if (i + 1 >= argc) throw std::invalid_argument("--" + k + " needs a value");
      a.kv[k] = argv[++i];
    }
    if (gen) return generate(a);
    const std::string repo = a.get("repo", ".");
    const std::string out = a.get("out", "out/experiments/lab-room.json");
    const std::string png = a.get("png", "out/experiments/lab-room_top.png");
    const std::string cache = a.get("cache", "out/experiments/lab-room-cache");
    const auto runs = split(a.get("runs", "24,31"), ',');
    const auto modes = split(a.get("modes", "icp,odometry,icp_odometry,icp_odometry_loop"), ',');
    Json js = Json::object();
    js.set("seed", int64_t(std::stoull(a.get("seed", "1"))));
    std::vector<cv::Mat> panels, tpanels;
    bool goal_drift = true;
    double icp_max_held = 0, icp_min_failed = INFINITY, loop_drift_max = 0;
    for (size_t ri = 0; ri < runs.size(); ++ri) {
      const std::string& run = runs[ri];
      const SimSweepConfig c = sweepConfig(repo, run, a);
      const SimSweeps s = sweepsFor(c, cache + "/" + run + (a.has("quick") ? "-quick" : ""), "lab-room-" + run);
      double max_turn = 0;
      for (double t : s.turn_rad) max_turn = std::max(max_turn, t);
      Json jr = Json::object();
      jr.set("scans", s.sweeps.size()).set("max_turn_rad", Json::sig(max_turn, 6));
      std::map<std::string, ModeResult> results;
      for (size_t mi = 0; mi < modes.size(); ++mi) {
        const MapperMode mode = parseMode(modes[mi]);
        ModeResult r = runMode(s, mode, "lab-room-" + run + " " + modes[mi]);
        Json jm = Json::object();
        jm.set("ate_rmse_m", Json::sig(r.err.ate_rmse_m, 6)).set("final_drift_m", Json::sig(r.err.final_drift_m, 6));
        jm.set("max_rotation_error_deg", Json::sig(r.err.max_rotation_error_deg, 6)).set("seconds", Json::sig(r.seconds, 4));
        jm.set("keyframes", r.keyframes).set("loop_closures", r.loops).set("rejected_registrations", r.rejected);
        if (mode == MapperMode::Icp) {
          double held = 0, failed = INFINITY;
          for (const auto& st : r.steps) {
            if (st.second) held = std::max(held, st.first);
            else failed = std::min(failed, st.first);
          }
          jm.set("max_turn_held_rad", Json::sig(held, 6)).set("min_turn_failed_rad", Json::sig(failed, 6));
          icp_max_held = std::max(icp_max_held, held);
          icp_min_failed = std::min(icp_min_failed, failed);
        }
        jr.set(modes[mi], jm);
        if (mode == MapperMode::IcpOdometryLoop) {
          loop_drift_max = std::max(loop_drift_max, r.err.final_drift_m);
          if (r.err.final_drift_m > 0.02) goal_drift = false;
        }
        results[modes[mi]] = std::move(r);
      }
      js.set("run" + run, jr);
      // Figure: the best mode's map by height with truth (black), odometry (blue) and estimate (red).
      const std::string shown = results.count("icp_odometry_loop") ? "icp_odometry_loop" : results.begin()->first;
      const ModeResult& best = results[shown];
      TopViewOptions o;
      o.metres_per_pixel = 0.03;  // the map's voxel: a solid floor
      RgbImage img = renderTopView(best.map, o);
      if (results.count("odometry")) drawTrajectory(img, results["odometry"].poses, 30, 60, 230, 2);
      drawTrajectory(img, s.truth, 0, 0, 0, 3);
      drawTrajectory(img, best.poses, 220, 20, 20, 2);
      cv::Mat body = toMat(img);
      // A white band above the map for the caption.
      cv::Mat m(body.rows + 34, body.cols, CV_8UC3, cv::Scalar(255, 255, 255));
      body.copyTo(m(cv::Rect(0, 34, body.cols, body.rows)));
      cv::putText(m, "lab-room-" + run + ": " + shown + " (red), odometry (blue), truth (black)", {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  {0, 0, 0}, 1, cv::LINE_AA);
      panels.push_back(m);
      o.colour = TopViewColour::Temperature;
      tpanels.push_back(toMat(renderTopView(best.map, o)));
    }
    if (!a.has("no-turn-test")) js.set("turn_test", turnTest(repo, cache + "/turn-test"));
    Json goals = Json::object();
    goals.set("icp_max_turn_held_rad", Json::sig(icp_max_held, 6)).set("icp_min_turn_failed_rad", Json::sig(icp_min_failed, 6));
    goals.set("icp_holds_0_6_rad", icp_max_held >= 0.6 && icp_min_failed > 0.6);
    goals.set("icp_odometry_loop_final_drift_le_0_02", goal_drift);
    js.set("goals", goals);
    // The worst loop-closure drift over the runs (mode icp_odometry_loop): the seed table's key.
    js.set("loop_final_drift_m", Json::sig(loop_drift_max, 6));
    rc::io::writeJsonFile(out, js);
    auto hcat = [](const std::vector<cv::Mat>& ps) {
      int h = 0;
      for (auto& p : ps) h = std::max(h, p.rows);
      std::vector<cv::Mat> padded;
      for (auto& p : ps) {
        cv::Mat q(h, p.cols, CV_8UC3, cv::Scalar(255, 255, 255));
        p.copyTo(q(cv::Rect(0, 0, p.cols, p.rows)));
        padded.push_back(q);
      }
      cv::Mat all;
      cv::hconcat(padded, all);
      return all;
    };
    if (!panels.empty()) {
      cv::imwrite(png, hcat(panels));
      std::string tpng = png;
      const auto dot = tpng.rfind(".png");
      tpng = (dot == std::string::npos ? tpng : tpng.substr(0, dot)) + "_temperature.png";
      cv::imwrite(tpng, hcat(tpanels));
    }
    std::cout << js.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-lab-room: %s\n", e.what());
    return 1;
  }
}
