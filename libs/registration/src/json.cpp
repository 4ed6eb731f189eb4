#include <rc/registration/registration.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace rc::reg {

namespace {
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
template <class V>
std::string arr(const V& v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + num(v(i));
  return s + "]";
}
}  // namespace

std::string toJson(const Result& r, const std::string& method) {
  std::ostringstream o;
  Eigen::Matrix<double, 16, 1> T;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) T(i * 4 + j) = r.T_target_source(i, j);
  Eigen::Matrix<double, 36, 1> H;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) H(i * 6 + j) = r.hessian(i, j);
  o << "{\n  \"method\": \"" << method << "\",\n";
  o << "  \"T_target_source\": " << arr(T, 16) << ",\n";
  o << "  \"converged\": " << (r.converged ? "true" : "false") << ",\n";
  o << "  \"iterations\": " << r.iterations << ",\n";
  o << "  \"fitness\": " << num(r.fitness) << ",\n";
  o << "  \"inlier_rmse\": " << num(r.inlier_rmse) << ",\n";
  o << "  \"inliers\": " << r.inliers << ",\n";
  o << "  \"seconds\": " << num(r.seconds) << ",\n";
  o << "  \"K\": " << num(r.K) << ",\n";
  o << "  \"final_gate_m\": " << num(r.final_gate_m) << ",\n";
  o << "  \"stop_reason\": \"" << r.stop_reason << "\",\n";
  o << "  \"hessian\": " << arr(H, 36) << ",\n";
  const auto& d = r.degeneracy;
  o << "  \"degeneracy\": {\n    \"degenerate\": " << (d.degenerate ? "true" : "false") << ",\n";
  o << "    \"eigenvalues\": " << arr(d.eigenvalues, 6) << ",\n";
  o << "    \"condition\": " << num(d.condition) << ",\n    \"scale_m\": " << num(d.scale_m) << ",\n";
  o << "    \"directions\": [";
  for (size_t i = 0; i < d.directions.size(); ++i) {
    const auto& x = d.directions[i];
    o << (i ? "," : "") << "\n      {\"kind\": \"" << (x.is_translation ? "translation" : "rotation")
      << "\", \"translation\": " << arr(x.translation, 3) << ", \"rotation\": " << arr(x.rotation, 3)
      << ", \"relative\": " << num(x.relative) << "}";
  }
  o << (d.directions.empty() ? "]" : "\n    ]") << "\n  }\n}\n";
  return o.str();
}

}  // namespace rc::reg
