// The mapper's registration on rc_registration: prepared clouds are down-sampled with normals (or
// GICP covariances) and keep their own target structures (k-d trees) for every alignment against
// them; an alignment runs with rc::reg's adaptive gate (or coarse-to-fine fixed stages).
#include <rc/mapping/pose_graph.hpp>
#include <rc/mapping/registrar.hpp>
#include <rc/registration/registration.hpp>

#include <chrono>
#include <cmath>
#include <mutex>

namespace rc::mapping {

namespace {

struct RegPrepared : PreparedCloud {
  rc::reg::PointCloud cloud;
  mutable std::mutex mutex;                         // guards target (its align is stateful)
  mutable std::unique_ptr<rc::reg::Registration> target;
  size_t size() const override { return cloud.size(); }
};

class RegRegistrar : public Registrar {
 public:
  explicit RegRegistrar(RegistrationSettings s) : s_(std::move(s)) {
    s_.validate();
    method_ = rc::reg::methodFromName(s_.method);
    if (s_.adaptive_gate) {
      stages_.push_back(s_.coarse_correspondence_m);  // one alignment, the gate adapts
    } else {
      // Distances from coarse to fine, halving.
      for (double d = s_.coarse_correspondence_m; d > s_.max_correspondence_m * 1.0001; d *= 0.5) stages_.push_back(d);
      stages_.push_back(s_.max_correspondence_m);
    }
  }

  std::shared_ptr<const PreparedCloud> prepare(const RegistrationCloud& c) const override {
    rc::reg::PointCloud pc;
    pc.points = c.xyz;
    if (c.temperature_c.size() == c.xyz.size()) pc.temperature = c.temperature_c;
    auto out = std::make_shared<RegPrepared>();
    out->cloud = rc::reg::voxelDownsample(pc, s_.voxel_m);
    if (out->cloud.size() >= 6) {
      // GICP: covariances and normals from one neighbour search (the tree is the cloud's own).
      if (method_ == rc::reg::Method::Gicp) {
        const rc::reg::GicpParams g;
        rc::reg::estimateCovariances(out->cloud, g.k, s_.threads, g.epsilon);
      } else {
        rc::reg::estimateNormals(out->cloud, 12, s_.threads);
      }
    }
    return out;
  }

  RegistrationOutcome align(const PreparedCloud& source, const PreparedCloud& target, const Eigen::Isometry3d& guess) const override {
    const auto& src = dynamic_cast<const RegPrepared&>(source);
    const auto& tgt = dynamic_cast<const RegPrepared&>(target);
    RegistrationOutcome out;
    out.method = s_.method;
    out.T_target_source = guess;
    if (src.size() < 6 || tgt.size() < 6) return out;  // not converged: nothing to align
    const auto t0 = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(tgt.mutex);
    rc::reg::Params p;
    p.method = method_;
    p.threads = s_.threads;
    p.convergence.max_iterations = s_.max_iterations;
    p.rejection.max_normal_angle_rad = 0;  // submap normals face several viewpoints
    // Plain point-to-plane: the normal-agreement weights (rc::reg::PlaneParams) are for two
    // scans of the same surfaces; against a submap merged from several keyframes they took the
    // demo (seed 1) from 704,804 map points and 0.09 m to 856,138 points and 0.22 m.
    p.plane.agreement_epsilon = 0;
    p.inlier_distance = s_.inlier_distance_m;
    p.report_degeneracy = true;
    if (!tgt.target) {
      tgt.target = std::make_unique<rc::reg::Registration>(p);
      tgt.target->setTarget(tgt.cloud);
    }
    Eigen::Matrix4d T = guess.matrix();
    rc::reg::Result r;
    for (size_t k = 0; k < stages_.size(); ++k) {
      p.rejection.max_distance = stages_[k];
      if (s_.adaptive_gate) {
        p.rejection.adaptive = true;
        p.rejection.min_distance = s_.max_correspondence_m;  // 0: 3 x the point spacing
        p.rejection.sigma_factor = 3;
        p.kernel = {rc::reg::Kernel::Cauchy, 0};             // a third of the gate
      } else {
        p.rejection.adaptive = false;
        const bool last = k + 1 == stages_.size();
        // Far guesses: a soft kernel over the wide gate; then Huber near the noise level.
        p.kernel.type = last ? rc::reg::Kernel::Huber : rc::reg::Kernel::Cauchy;
        p.kernel.scale = last ? std::max(0.02, 0.5 * s_.voxel_m) : 0.5 * stages_[k];
      }
      tgt.target->setParams(p);
      r = tgt.target->align(src.cloud, T);
      if (!r.T_target_source.allFinite()) break;
      T = r.T_target_source;
    }
    out.converged = r.converged && r.T_target_source.allFinite();
    out.iterations = r.iterations;
    out.fitness = r.fitness;
    out.inlier_rmse_m = r.inlier_rmse;
    Eigen::Isometry3d Tr = Eigen::Isometry3d::Identity();
    if (r.T_target_source.allFinite()) {
      Tr.matrix() = r.T_target_source;
      Eigen::Quaterniond q(Tr.linear());
      Tr.linear() = q.normalized().toRotationMatrix();
    } else {
      Tr = guess;
    }
    out.T_target_source = Tr;
    // rc::reg's Hessian is over a left twist in the target frame; the pose graph wants a right
    // twist in the source frame: d_left = Ad(T) d_right.
    const Matrix6d A = adjointRotTrans(Tr);
    out.hessian = A.transpose() * r.hessian * A;
    out.hessian = 0.5 * (out.hessian + out.hessian.transpose());
    out.degenerate = r.degeneracy.degenerate;
    for (const auto& d : r.degeneracy.directions) out.degenerate_directions.push_back(d.twist.normalized());
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

 private:
  RegistrationSettings s_;
  rc::reg::Method method_;
  std::vector<double> stages_;
};

}  // namespace

std::shared_ptr<Registrar> makeRegistrar(const RegistrationSettings& settings) { return std::make_shared<RegRegistrar>(settings); }

}  // namespace rc::mapping
