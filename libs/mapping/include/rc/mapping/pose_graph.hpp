#pragma once
// A pose graph over robot poses T_world_node, optimised with Ceres 2.1 (unit quaternion on
// Ceres's EigenQuaternionManifold + translation per node).
//
// Edge i -> j measures Z_ij = T_world_i^-1 * T_world_j. Its residual is the 6-vector
//   e = (2 vec(q_err), t_err) of  E = Z_ij^-1 * T_world_i^-1 * T_world_j,
// i.e. the error expressed as a right perturbation Z_ij * Exp(e) in node j's frame, ordered
// (rx ry rz tx ty tz) like the registration Hessian. The cost is e^T * information * e; loop
// edges may take a Cauchy kernel so that a wrong closure cannot drag the whole graph.
#include <rc/mapping/sweep.hpp>

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace rc::mapping {

enum class EdgeKind { Odometry, Icp, Loop, Prior };
const char* edgeKindName(EdgeKind k);

struct PoseGraphEdge {
  int from = 0, to = 0;  // node ids
  Eigen::Isometry3d T_from_to = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();  // (rx ry rz tx ty tz), symmetric PSD
  EdgeKind kind = EdgeKind::Odometry;
  double robust_scale = 0.0;  // > 0: Cauchy kernel with this scale on the whitened error norm
};

struct PoseGraphSummary {
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  // Ceres's 1/2 sum of squared residuals
  bool converged = false;
  std::string message;
};

class PoseGraph {
 public:
  // Adds or replaces a node's estimate.
  void setNode(int id, const Eigen::Isometry3d& T_world_node);
  bool hasNode(int id) const { return nodes_.count(id) != 0; }
  const Eigen::Isometry3d& node(int id) const;  // throws std::out_of_range
  const std::map<int, Eigen::Isometry3d>& nodes() const { return nodes_; }
  // Held fixed by the optimiser (at least one node must be: the gauge). The first node added is
  // fixed unless setFixed says otherwise.
  void setFixed(int id, bool fixed);
  // Throws std::invalid_argument for unknown nodes, a non-finite or non-symmetric information.
  void addEdge(const PoseGraphEdge& e);
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  // Cost e^T I e summed over the edges at the current estimate (no kernel).
  double chi2() const;
  // Runs Levenberg-Marquardt; the estimates are updated in place.
  PoseGraphSummary optimize(int max_iterations = 50);
  void clear();

  // Error of one edge at the current estimate, ordered (rx ry rz tx ty tz).
  Vector6d edgeError(const PoseGraphEdge& e) const;

 private:
  std::map<int, Eigen::Isometry3d> nodes_;
  std::map<int, bool> fixed_;
  int first_ = -1;
  std::vector<PoseGraphEdge> edges_;
};

// Information (rx ry rz tx ty tz) from an odometry covariance over (x y z roll pitch yaw), both
// for the motion of the edge's own frame (small angles: roll/pitch/yaw ~ rotation vector).
// Variances are floored at min_variance so an unobserved axis (1e6) stays finite and a zero
// one stays invertible.
Matrix6d informationFromOdometryCovariance(const Matrix6d& cov_xyzrpy, double min_variance = 1e-10);

// The adjoint of T acting on (rotation, translation) twists: for a left perturbation
// Exp(a) * T = T * Exp(Ad(T^-1) a). Used to move an information from one frame to another:
// I_right = Ad(T)^T * I_left * Ad(T).
Matrix6d adjointRotTrans(const Eigen::Isometry3d& T);

}  // namespace rc::mapping
