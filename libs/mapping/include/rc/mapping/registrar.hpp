#pragma once
// What the mapper needs from a scan registration: prepare a cloud once (down-sampling, normals,
// k-d tree) and align a prepared source to a prepared target from an initial guess. The default
// implementation (makeRegistrar) is rc_registration's ICP; tests may plug in others.
#include <rc/mapping/sweep.hpp>

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace rc::mapping {

struct RegistrationCloud {
  std::vector<Eigen::Vector3f> xyz;  // m, the cloud's own frame
  std::vector<float> temperature_c;  // empty or one per point, NaN = invalid
};

// An opaque cloud made ready for registration.
struct PreparedCloud {
  virtual ~PreparedCloud() = default;
  virtual size_t size() const = 0;
};

struct RegistrationOutcome {
  std::string method;  // "p2p", "p2plane", "gicp", "thermo"
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  int iterations = 0;
  double fitness = 0;          // share of source points with an inlier pair
  double inlier_rmse_m = 0;
  // Information of the estimate: Hessian of the summed squared residuals (m^2) over a right
  // perturbation T_target_source * Exp(d), d = (rx ry rz tx ty tz) in the source frame.
  Matrix6d hessian = Matrix6d::Zero();
  bool degenerate = false;
  std::vector<Vector6d> degenerate_directions;  // unit, (rx ry rz tx ty tz)
  double seconds = 0;
};

struct RegistrationSettings {
  std::string method = "p2plane";       // p2p | p2plane | gicp | thermo
  double voxel_m = 0.05;                // down-sampling of prepared clouds, > 0
  // Correspondence gate. Adaptive (the default): the first gate is coarse_correspondence_m (the
  // largest error of a guess expected), then it shrinks with the residuals (rc::reg's adaptive
  // gate, Cauchy kernel at a third of the gate), never below max_correspondence_m (0: 3 x the
  // local map's point spacing). Staged (adaptive_gate false): fixed gates from coarse to
  // max_correspondence_m (> 0), halving, Cauchy on the wide ones and Huber on the last.
  bool adaptive_gate = true;
  double max_correspondence_m = 0;      // m: floor of the adaptive gate (0: from the data), or the last stage
  double coarse_correspondence_m = 1.0; // m: first gate (>= max_correspondence_m): from far guesses
  double inlier_distance_m = 0.10;      // pairs closer than this count for fitness and RMSE
  int max_iterations = 40;              // per stage (adaptive: for the whole alignment)
  int threads = 1;
  void validate() const;  // throws std::invalid_argument naming the field
};

class Registrar {
 public:
  virtual ~Registrar() = default;
  virtual std::shared_ptr<const PreparedCloud> prepare(const RegistrationCloud& cloud) const = 0;
  virtual RegistrationOutcome align(const PreparedCloud& source, const PreparedCloud& target,
                                    const Eigen::Isometry3d& T_target_source_guess) const = 0;
};

// rc_registration's ICP with these settings. Throws std::invalid_argument on bad settings.
std::shared_ptr<Registrar> makeRegistrar(const RegistrationSettings& settings);

}  // namespace rc::mapping
