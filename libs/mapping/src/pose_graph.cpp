#include <rc/mapping/pose_graph.hpp>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <stdexcept>

namespace rc::mapping {

const char* edgeKindName(EdgeKind k) {
  switch (k) {
    case EdgeKind::Odometry: return "odometry";
    case EdgeKind::Icp: return "icp";
    case EdgeKind::Loop: return "loop";
    case EdgeKind::Prior: return "prior";
  }
  return "?";
}

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Residual of one edge; parameters: q_i (x y z w), t_i, q_j, t_j.
struct RelativePoseCost {
  RelativePoseCost(const Eigen::Isometry3d& Z, const Matrix6d& sqrt_info)
      : q_z(Eigen::Quaterniond(Z.linear()).normalized()), t_z(Z.translation()), L(sqrt_info) {}

  template <typename T>
  bool operator()(const T* qi_p, const T* ti_p, const T* qj_p, const T* tj_p, T* res) const {
    Eigen::Map<const Eigen::Quaternion<T>> qi(qi_p), qj(qj_p);
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> ti(ti_p), tj(tj_p);
    const Eigen::Quaternion<T> qi_inv = qi.conjugate();
    const Eigen::Quaternion<T> q_ij = qi_inv * qj;
    const Eigen::Matrix<T, 3, 1> t_ij = qi_inv * (tj - ti);
    const Eigen::Quaternion<T> qz_inv = q_z.cast<T>().conjugate();
    Eigen::Quaternion<T> q_err = qz_inv * q_ij;
    const Eigen::Matrix<T, 3, 1> t_err = qz_inv * (t_ij - t_z.cast<T>());
    // The shorter way round: q and -q are the same rotation.
    const T sign = q_err.w() < T(0) ? T(-1) : T(1);
    Eigen::Matrix<T, 6, 1> e;
    e << T(2) * sign * q_err.x(), T(2) * sign * q_err.y(), T(2) * sign * q_err.z(), t_err;
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(res);
    r = L.cast<T>() * e;
    return true;
  }

  Eigen::Quaterniond q_z;
  Eigen::Vector3d t_z;
  Matrix6d L;
};

Matrix6d sqrtInformation(const Matrix6d& info) {
  // info = L L^T  ->  e^T info e = |L^T e|^2.
  Eigen::LLT<Matrix6d> llt(info);
  if (llt.info() == Eigen::Success) return llt.matrixL().transpose();
  // Semi-definite (a degenerate ICP Hessian): use the eigen-decomposition.
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(info);
  const Vector6d ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

void PoseGraph::setNode(int id, const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) throw std::invalid_argument("pose graph: node " + std::to_string(id) + " is not finite");
  if (nodes_.empty() && first_ < 0) first_ = id;
  nodes_[id] = T;
}

const Eigen::Isometry3d& PoseGraph::node(int id) const { return nodes_.at(id); }

void PoseGraph::setFixed(int id, bool fixed) { fixed_[id] = fixed; }

void PoseGraph::addEdge(const PoseGraphEdge& e) {
  if (!hasNode(e.from) || !hasNode(e.to))
    throw std::invalid_argument("pose graph: edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) + " names an unknown node");
  if (!e.information.allFinite() || !e.T_from_to.matrix().allFinite())
    throw std::invalid_argument("pose graph: edge information or measurement is not finite");
  if ((e.information - e.information.transpose()).norm() > 1e-6 * (1.0 + e.information.norm()))
    throw std::invalid_argument("pose graph: edge information is not symmetric");
  edges_.push_back(e);
}

void PoseGraph::clear() {
  nodes_.clear();
  fixed_.clear();
  edges_.clear();
  first_ = -1;
}

Vector6d PoseGraph::edgeError(const PoseGraphEdge& e) const {
  const Eigen::Isometry3d E = e.T_from_to.inverse() * node(e.from).inverse() * node(e.to);
  Eigen::Quaterniond q(E.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  Vector6d v;
  v << 2 * q.vec(), E.translation();
  return v;
}

double PoseGraph::chi2() const {
  double s = 0;
  for (const auto& e : edges_) {
    const Vector6d r = edgeError(e);
    s += r.dot(e.information * r);
  }
  return s;
}

PoseGraphSummary PoseGraph::optimize(int max_iterations) {
  PoseGraphSummary out;
  if (edges_.empty() || nodes_.size() < 2) {
    out.converged = true;
    out.message = "nothing to optimise";
    return out;
  }
  // Parameter blocks: 4 (quaternion x y z w) + 3 per node.
  std::map<int, std::array<double, 7>> params;
  for (const auto& [id, T] : nodes_) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(T.linear()).normalized();
    params[id] = {q.x(), q.y(), q.z(), q.w(), T.translation().x(), T.translation().y(), T.translation().z()};
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold quaternion_manifold;
  for (const auto& e : edges_) {
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 4, 3, 4, 3>(
        new RelativePoseCost(e.T_from_to, sqrtInformation(e.information)));
    ceres::LossFunction* loss = e.robust_scale > 0 ? new ceres::CauchyLoss(e.robust_scale) : nullptr;
    auto& pi = params[e.from];
    auto& pj = params[e.to];
    problem.AddResidualBlock(cost, loss, pi.data(), pi.data() + 4, pj.data(), pj.data() + 4);
  }
  bool any_fixed = false;
  for (auto& [id, p] : params) {
    if (!problem.HasParameterBlock(p.data())) continue;
    problem.SetManifold(p.data(), &quaternion_manifold);
    const auto f = fixed_.find(id);
    const bool fixed = f != fixed_.end() ? f->second : id == first_;
    if (fixed) {
      problem.SetParameterBlockConstant(p.data());
      problem.SetParameterBlockConstant(p.data() + 4);
      any_fixed = true;
    }
  }
  if (!any_fixed) {
    // Gauge freedom: hold the lowest node used by an edge.
    for (auto& [id, p] : params)
      if (problem.HasParameterBlock(p.data())) {
        problem.SetParameterBlockConstant(p.data());
        problem.SetParameterBlockConstant(p.data() + 4);
        break;
      }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;  // deterministic
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (auto& [id, p] : params) {
    Eigen::Quaterniond q(p[3], p[0], p[1], p[2]);
    q.normalize();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.toRotationMatrix();
    T.translation() << p[4], p[5], p[6];
    nodes_[id] = T;
  }
  out.iterations = int(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.message = summary.BriefReport();
  return out;
}

Matrix6d informationFromOdometryCovariance(const Matrix6d& c, double min_variance) {
  // Reorder (x y z r p y) -> (rx ry rz tx ty tz).
  Eigen::PermutationMatrix<6> P;
  P.indices() << 3, 4, 5, 0, 1, 2;  // new index of each old one
  Matrix6d C = P * c * P.transpose();
  C = 0.5 * (C + C.transpose());
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(C);
  const Vector6d ev = es.eigenvalues().cwiseMax(min_variance);
  Matrix6d info = es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  return 0.5 * (info + info.transpose());
}

Matrix6d adjointRotTrans(const Eigen::Isometry3d& T) {
  // Twist (w, v): Exp(a) T = T Exp(Ad(T^-1) a), with Ad(T) = [[R, 0], [t^ R, R]].
  Matrix6d A = Matrix6d::Zero();
  const Eigen::Matrix3d R = T.linear();
  A.topLeftCorner<3, 3>() = R;
  A.bottomRightCorner<3, 3>() = R;
  A.bottomLeftCorner<3, 3>() = skew(T.translation()) * R;
  return A;
}

}  // namespace rc::mapping
