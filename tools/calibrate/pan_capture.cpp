#include "pan_capture.hpp"

#include <rc/io/cloud.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace rc::pan_capture {

namespace fs = std::filesystem;
namespace cal = rc::calibration;

std::string Capture::path(const std::string& relative) const {
  return fs::path(relative).is_absolute() ? relative : (fs::path(dir) / relative).string();
}

namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

double number(const std::string& where, const std::string& what, const std::string& v) {
  size_t used = 0;
  double d = 0;
  try {
    d = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || !std::isfinite(d)) throw CaptureError(where + ": " + what + " '" + v + "' is not a number");
  return d;
}

std::int64_t integer(const std::string& where, const std::string& what, const std::string& v) {
  size_t used = 0;
  long long i = 0;
  try {
    i = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty()) throw CaptureError(where + ": " + what + " '" + v + "' is not an integer");
  return i;
}

std::pair<double, double> pairOf(const std::string& where, const std::string& what, const std::string& v) {
  const auto x = v.find_first_of("xX");
  if (x == std::string::npos) throw CaptureError(where + ": " + what + " '" + v + "' is not AxB");
  return {number(where, what, v.substr(0, x)), number(where, what, v.substr(x + 1))};
}

}  // namespace

Capture readCapture(const std::string& dir) {
  Capture c;
  c.dir = dir;
  const std::string index = (fs::path(dir) / "capture.txt").string();
  if (!fs::is_directory(dir)) throw CaptureError("no capture folder '" + dir + "'");
  std::ifstream f(index);
  if (!f) throw CaptureError("cannot read '" + index + "' (not a pan-bundle capture)");
  std::string text;
  int n = 0;
  bool have_format = false, have_board = false;
  std::set<int> ids;
  while (std::getline(f, text)) {
    ++n;
    const std::string where = index + ":" + std::to_string(n);
    const auto hash = text.find('#');
    if (hash != std::string::npos) text.resize(hash);
    std::istringstream ss(text);
    std::vector<std::string> w;
    for (std::string t; ss >> t;) w.push_back(t);
    if (w.empty()) continue;
    auto need = [&](size_t count, const char* form) {
      if (w.size() != count) throw CaptureError(where + ": expected '" + std::string(form) + "'");
    };
    if (w[0] == "format") {
      need(3, "format rc-pan-capture 1");
      if (w[1] != "rc-pan-capture") throw CaptureError(where + ": not an rc-pan-capture index ('" + w[1] + "')");
      if (w[2] != "1") throw CaptureError(where + ": version " + w[2] + " of the format is not known (1 is)");
      have_format = true;
    } else if (w[0] == "board") {
      need(5, "board COLSxROWS SQUARE_M MARGIN_M WIDTHxHEIGHT_M");
      const auto inner = pairOf(where, "board inner corners", w[1]);
      if (inner.first != std::floor(inner.first) || inner.second != std::floor(inner.second) || inner.first < 2 ||
          inner.second < 2 || inner.first > 1000 || inner.second > 1000)
        throw CaptureError(where + ": board inner corners '" + w[1] + "' must be whole numbers >= 2");
      c.board = cal::Board{cv::Size(int(inner.first), int(inner.second)), number(where, "square", w[2])};
      c.margin_m = number(where, "margin", w[3]);
      const auto size = pairOf(where, "board size", w[4]);
      c.rect.width = size.first;
      c.rect.height = size.second;
      if (!(c.board.square > 0) || !(c.margin_m >= 0) || !(c.rect.width > 0) || !(c.rect.height > 0))
        throw CaptureError(where + ": board square and size must be > 0, margin >= 0");
      have_board = true;
    } else if (w[0] == "intrinsics") {
      need(2, "intrinsics FILE");
      c.intrinsics = w[1];
    } else if (w[0] == "placement") {
      need(5, "placement ID SWEEP.ply START_US END_US");
      Placement p;
      p.id = int(integer(where, "placement id", w[1]));
      p.sweep = w[2];
      p.start_us = integer(where, "start stamp", w[3]);
      p.end_us = integer(where, "end stamp", w[4]);
      if (!ids.insert(p.id).second) throw CaptureError(where + ": placement " + w[1] + " given twice");
      c.placements.push_back(p);
    } else if (w[0] == "view") {
      need(5, "view ID IMAGE.png PAN_RAD STAMP_US");
      View v;
      v.placement = int(integer(where, "placement id", w[1]));
      v.image = w[2];
      v.pan_rad = number(where, "pan reading", w[3]);
      v.stamp_us = integer(where, "stamp", w[4]);
      if (!ids.count(v.placement)) throw CaptureError(where + ": view of placement " + w[1] + ", which no earlier line gives");
      c.views.push_back(v);
    } else {
      throw CaptureError(where + ": unknown record '" + w[0] + "' (format, board, intrinsics, placement, view)");
    }
  }
  if (!have_format) throw CaptureError(index + ": no 'format rc-pan-capture 1' line (not a pan-bundle capture)");
  if (!have_board) throw CaptureError(index + ": no 'board ...' line");
  if (c.placements.empty()) throw CaptureError(index + ": no placements");
  return c;
}

cal::LaserGrid readSweep(const std::string& path) {
  rc::io::Cloud cloud;
  try {
    cloud = rc::io::readPly(path);
  } catch (const rc::io::CloudError& e) {
    throw CaptureError(e.what());
  }
  const auto* line = cloud.find("line");
  const auto* beam = cloud.find("beam");
  if (!line || !beam) throw CaptureError("'" + path + "' has no float 'line' and 'beam' properties (the scan grid)");
  cal::LaserGrid g;
  for (size_t k = 0; k < cloud.size(); ++k) {
    if (!((*line)[k] >= 0 && (*beam)[k] >= 0 && (*line)[k] < 1e5 && (*beam)[k] < 1e5) ||
        (*line)[k] != std::floor((*line)[k]) || (*beam)[k] != std::floor((*beam)[k]))
      throw CaptureError("'" + path + "': bad line/beam index at vertex " + std::to_string(k));
    g.lines = std::max(g.lines, int((*line)[k]) + 1);
    g.beams = std::max(g.beams, int((*beam)[k]) + 1);
  }
  if (g.lines == 0) throw CaptureError("'" + path + "' has no points");
  g.points.assign(size_t(g.lines) * size_t(g.beams), Eigen::Vector3f::Constant(std::nanf("")));
  const auto* intensity = cloud.find("intensity");  // optional: the returns' intensities
  if (intensity) g.intensities.assign(g.points.size(), 0.0f);
  for (size_t k = 0; k < cloud.size(); ++k) {
    const size_t i = size_t((*line)[k]) * size_t(g.beams) + size_t((*beam)[k]);
    g.points[i] = Eigen::Vector3f(cloud.x[k], cloud.y[k], cloud.z[k]);
    if (intensity) g.intensities[i] = (*intensity)[k];
  }
  return g;
}

void writeSweep(const std::string& path, const cal::LaserGrid& g) {
  rc::io::Cloud c;
  const bool with_intensity = g.intensities.size() == g.points.size() && !g.points.empty();
  c.property("line");
  c.property("beam");  // every column first: property() may move the earlier ones
  if (with_intensity) c.property("intensity");
  auto& line = c.property("line");
  auto& beam = c.property("beam");
  std::vector<float>* intensity = with_intensity ? &c.property("intensity") : nullptr;
  for (int l = 0; l < g.lines; ++l)
    for (int b = 0; b < g.beams; ++b) {
      const auto& p = g.at(l, b);
      if (!p.allFinite()) continue;
      c.x.push_back(p.x());
      c.y.push_back(p.y());
      c.z.push_back(p.z());
      line.push_back(float(l));
      beam.push_back(float(b));
      if (intensity) intensity->push_back(g.intensities[size_t(l) * size_t(g.beams) + size_t(b)]);
    }
  c.comment = with_intensity ? "rc pan-bundle capture: a board placement's sweep, laser head frame (m), scan grid line/beam, intensity"
                             : "rc pan-bundle capture: a board placement's sweep, laser head frame (m), scan grid line/beam";
  rc::io::writePly(path, c);
}

cv::Mat readThermal(const std::string& path) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw CaptureError("cannot read image '" + path + "'");
  if (img.depth() == CV_8U) return img;
  return cal::normaliseTo8Bit(img);
}

Writer::Writer(const std::string& dir, const cal::Board& board, double margin_m, const cal::RectBoard& rect) {
  cap_.dir = dir;
  cap_.board = board;
  cap_.margin_m = margin_m;
  cap_.rect = rect;
  fs::create_directories(fs::path(dir) / "sweeps");
  fs::create_directories(fs::path(dir) / "thermal");
}

void Writer::setIntrinsics(const cal::Result& thermal) {
  cap_.intrinsics = "thermal.yml";
  cal::writeYaml(cap_.path(cap_.intrinsics), thermal);
}

void Writer::addComment(const std::string& line) { comments_.push_back(line); }

int Writer::addPlacement(const cal::LaserGrid& sweep, std::int64_t start_us, std::int64_t end_us) {
  Placement p;
  p.id = int(cap_.placements.size());
  char name[64];
  std::snprintf(name, sizeof name, "sweeps/placement%02d.ply", p.id);
  p.sweep = name;
  p.start_us = start_us;
  p.end_us = end_us;
  writeSweep(cap_.path(p.sweep), sweep);
  cap_.placements.push_back(p);
  return p.id;
}

void Writer::addView(int placement, const cv::Mat& image, double pan_rad, std::int64_t stamp_us) {
  if (placement < 0 || placement >= int(cap_.placements.size()))
    throw std::invalid_argument("pan_capture::Writer::addView: no placement " + std::to_string(placement));
  int k = 0;
  for (const auto& v : cap_.views) k += v.placement == placement;
  View v;
  v.placement = placement;
  char name[64];
  std::snprintf(name, sizeof name, "thermal/placement%02d_view%d.png", placement, k);
  v.image = name;
  v.pan_rad = pan_rad;
  v.stamp_us = stamp_us;
  if (!cv::imwrite(cap_.path(v.image), image)) throw std::runtime_error("cannot write '" + cap_.path(v.image) + "'");
  cap_.views.push_back(v);
}

void Writer::finish() {
  std::ostringstream o;
  o << "# rc pan-bundle capture (docs/calibration.md, \"Pan-bundle capture format\")\n";
  for (const auto& l : comments_) o << "# " << l << "\n";
  o << "format rc-pan-capture 1\n";
  o << "board " << cap_.board.inner.width << "x" << cap_.board.inner.height << " " << fmt("%.12g", cap_.board.square) << " "
    << fmt("%.12g", cap_.margin_m) << " " << fmt("%.12g", cap_.rect.width) << "x" << fmt("%.12g", cap_.rect.height) << "\n";
  if (!cap_.intrinsics.empty()) o << "intrinsics " << cap_.intrinsics << "\n";
  o << "# placement ID SWEEP.ply START_US END_US; view ID IMAGE.png PAN_RAD STAMP_US\n";
  std::ostringstream csv;
  for (const auto& p : cap_.placements) {
    o << "placement " << p.id << " " << p.sweep << " " << p.start_us << " " << p.end_us << "\n";
    for (const auto& v : cap_.views)
      if (v.placement == p.id) {
        o << "view " << v.placement << " " << v.image << " " << fmt("%.17g", v.pan_rad) << " " << v.stamp_us << "\n";
        csv << v.image << "," << fmt("%.17g", v.pan_rad) << "," << v.placement << "\n";
      }
  }
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f(cap_.path(name), std::ios::trunc);
    if (!(f << text) || !f.flush()) throw std::runtime_error("cannot write '" + cap_.path(name) + "'");
  };
  write("capture.txt", o.str());
  write("pan_views.csv", csv.str());
}

}  // namespace rc::pan_capture
