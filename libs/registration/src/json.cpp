#include <rc/registration/registration.hpp>

namespace rc::reg {

namespace {
// Ten significant digits: T_target_source to well below a micrometre or a microradian.
rc::io::Json num(double v) { return rc::io::Json::sig(v, 10); }
template <class V>
rc::io::Json arr(const V& v, int n) {
  rc::io::Json a = rc::io::Json::array();
  for (int i = 0; i < n; ++i) a.push(num(v(i)));
  return a;
}
}  // namespace

rc::io::Json toJson(const Result& r, const std::string& method) {
  using rc::io::Json;
  Eigen::Matrix<double, 16, 1> T;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) T(i * 4 + j) = r.T_target_source(i, j);
  Eigen::Matrix<double, 36, 1> H;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) H(i * 6 + j) = r.hessian(i, j);
  const auto& d = r.degeneracy;
  Json directions = Json::array();
  for (const auto& x : d.directions)
    directions.push(Json::object()
                        .set("kind", x.is_translation ? "translation" : "rotation")
                        .set("translation", arr(x.translation, 3))
                        .set("rotation", arr(x.rotation, 3))
                        .set("relative", num(x.relative)));
  Json j = Json::object();
  j.set("method", method)
      .set("T_target_source", arr(T, 16))
      .set("converged", r.converged)
      .set("iterations", r.iterations)
      .set("fitness", num(r.fitness))
      .set("inlier_rmse", num(r.inlier_rmse))
      .set("inliers", r.inliers)
      .set("seconds", num(r.seconds))
      .set("K", num(r.K))
      .set("final_gate_m", num(r.final_gate_m))
      .set("stop_reason", r.stop_reason)
      .set("hessian", arr(H, 36))
      .set("degeneracy", Json::object()
                             .set("degenerate", d.degenerate)
                             .set("eigenvalues", arr(d.eigenvalues, 6))
                             .set("condition", num(d.condition))
                             .set("scale_m", num(d.scale_m))
                             .set("directions", std::move(directions)));
  return j;
}

}  // namespace rc::reg
