#include <rc/novelty/render.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace rc::novelty {
namespace {

struct Camera {
  Eigen::Matrix3d R_cam_world;  // rows: right, down, forward
  Eigen::Vector3d eye;
  double f, cx, cy;
  bool project(const Eigen::Vector3d& p, cv::Point2d& uv, double& depth) const {
    const Eigen::Vector3d c = R_cam_world * (p - eye);
    if (c.z() < 0.05) return false;
    uv = {cx + f * c.x() / c.z(), cy + f * c.y() / c.z()};
    depth = c.z();
    return true;
  }
};

}  // namespace

void renderScene(const std::string& path, const Points& cloud, const DetectionResult& result,
                 const RenderSettings& s) {
  Camera cam;
  cam.eye = s.eye;
  const Eigen::Vector3d fwd = (s.target - s.eye).normalized();
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = fwd.cross(right);
  cam.R_cam_world.row(0) = right;
  cam.R_cam_world.row(1) = down;
  cam.R_cam_world.row(2) = fwd;
  cam.f = 0.5 * s.width / std::tan(0.5 * s.hfov_deg * M_PI / 180.0);
  cam.cx = 0.5 * s.width, cam.cy = 0.5 * s.height;
  cv::Mat img(s.height, s.width, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::Mat zbuf(s.height, s.width, CV_32F, cv::Scalar(1e9f));
  auto splat = [&](const Eigen::Vector3d& p, const cv::Vec3b& col, int rad) {
    cv::Point2d uv;
    double d;
    if (!cam.project(p, uv, d)) return;
    const int u0 = int(std::lround(uv.x)), v0 = int(std::lround(uv.y));
    for (int dv = -rad; dv <= rad; ++dv)
      for (int du = -rad; du <= rad; ++du) {
        const int u = u0 + du, v = v0 + dv;
        if (u < 0 || v < 0 || u >= s.width || v >= s.height) continue;
        if (zbuf.at<float>(v, u) <= d) continue;
        zbuf.at<float>(v, u) = float(d);
        img.at<cv::Vec3b>(v, u) = col;
      }
  };
  for (const auto& q : cloud) {
    if (!q.allFinite() || q.z() > s.clip_z_above_m) continue;
    const double t = std::clamp(q.z() / 2.5, 0.0, 1.0);
    const cv::Vec3b col(uchar(90 + 120 * (1 - t)), uchar(90 + 100 * t), uchar(80 + 60 * t));
    splat(q.cast<double>(), col, 1);
  }
  for (const auto& o : result.objects)
    for (const auto& q : o.points)
      splat(q.cast<double>(), o.appeared ? cv::Vec3b(40, 40, 235) : cv::Vec3b(235, 140, 40), 2);
  // Superquadrics as wireframes (drawn over the points).
  for (const auto& o : result.objects) {
    if (!o.has_shape) continue;
    const cv::Scalar col = o.appeared ? cv::Scalar(60, 255, 255) : cv::Scalar(255, 255, 60);
    const int n = 48;
    for (int a = 0; a <= 12; ++a) {
      const double eta = -M_PI / 2 + M_PI * a / 12.0;
      cv::Point2d prev;
      double d;
      bool ok_prev = false;
      for (int b = 0; b <= n; ++b) {
        cv::Point2d uv;
        const bool ok = cam.project(surfacePoint(o.shape, eta, -M_PI + 2 * M_PI * b / n), uv, d);
        if (ok && ok_prev) cv::line(img, prev, uv, col, 1, cv::LINE_AA);
        prev = uv, ok_prev = ok;
      }
    }
    for (int b = 0; b < 16; ++b) {
      const double om = -M_PI + 2 * M_PI * b / 16.0;
      cv::Point2d prev;
      double d;
      bool ok_prev = false;
      for (int a = 0; a <= n; ++a) {
        cv::Point2d uv;
        const bool ok = cam.project(surfacePoint(o.shape, -M_PI / 2 + M_PI * a / n, om), uv, d);
        if (ok && ok_prev) cv::line(img, prev, uv, col, 1, cv::LINE_AA);
        prev = uv, ok_prev = ok;
      }
    }
    cv::Point2d uv;
    double d;
    if (cam.project(o.centroid + Eigen::Vector3d(0, 0, o.shape.a.maxCoeff() + 0.15), uv, d)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s %.2fx%.2fx%.2f m e=%.2f,%.2f", o.appeared ? "appeared" : "disappeared",
                    2 * o.shape.a.x(), 2 * o.shape.a.y(), 2 * o.shape.a.z(), o.shape.e1, o.shape.e2);
      cv::putText(img, buf, uv + cv::Point2d(-120, 0), cv::FONT_HERSHEY_SIMPLEX, 0.55, col, 1, cv::LINE_AA);
    }
  }
  if (!s.title.empty())
    cv::putText(img, s.title, {16, 32}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(240, 240, 240), 2, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw NoveltyError("render: cannot write " + path);
}

}  // namespace rc::novelty
