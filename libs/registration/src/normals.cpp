// Local shape from the k nearest neighbours: normals (PCA) and GICP's regularised covariances, one
// pass shared by both.
#include <rc/registration/registration.hpp>

#include <Eigen/Eigenvalues>

#include "parallel.hpp"

namespace rc::reg {

namespace {

struct ShapeOut {
  std::vector<Eigen::Vector3f>* normals = nullptr;
  std::vector<Eigen::Matrix3f>* covariances = nullptr;
  std::vector<float>* curvature = nullptr;
  double epsilon = 1e-3;
};

void localShape(const PointCloud& cloud, int k, int threads, const Eigen::Vector3f& viewpoint, const KdTree* tree_in,
                const ShapeOut& out) {
  const size_t n = cloud.size();
  std::unique_ptr<KdTree> own;
  if (!tree_in || tree_in->size() != n || tree_in->dims() != 3) {
    own = std::make_unique<KdTree>(cloud.points);
    tree_in = own.get();
  }
  const KdTree& tree = *tree_in;
  const int kk = int(std::min<size_t>(size_t(k), n));
  const Eigen::Vector3d reg(out.epsilon, 1, 1);
  detail::parallelChunks(n, threads, [&](size_t b, size_t e, int) {
    std::vector<int> idx(static_cast<size_t>(kk));
    std::vector<float> d2(static_cast<size_t>(kk));
    for (size_t i = b; i < e; ++i) {
      const int m = kk >= 3 ? tree.knn(cloud.points[i], kk, idx.data(), d2.data()) : 0;
      if (m < 3) continue;  // keeps the defaults set by the caller
      // Moments relative to the query point (well conditioned far from the origin).
      const Eigen::Vector3f& c0 = cloud.points[i];
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      for (int j = 0; j < m; ++j) {
        const Eigen::Vector3d d = (cloud.points[size_t(idx[j])] - c0).cast<double>();
        s += d;
        S.noalias() += d * d.transpose();
      }
      const Eigen::Vector3d mean = s / m;
      const Eigen::Matrix3d C = S / m - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(C);
      const Eigen::Matrix3d U = es.eigenvectors();  // columns, eigenvalues ascending
      if (out.normals) {
        Eigen::Vector3f nn = U.col(0).cast<float>();
        if (nn.dot(viewpoint - c0) < 0) nn = -nn;
        (*out.normals)[i] = nn.normalized();
      }
      if (out.covariances) (*out.covariances)[i] = (U * reg.asDiagonal() * U.transpose()).cast<float>();
      if (out.curvature) {
        const double sum = es.eigenvalues().sum();
        (*out.curvature)[i] = sum > 0 ? float(std::max(0.0, es.eigenvalues()(0)) / sum) : 0.0f;
      }
    }
  });
}

}  // namespace

void estimateNormals(PointCloud& cloud, int k, int threads, const Eigen::Vector3f& viewpoint, std::vector<float>* curvature,
                     const KdTree* tree) {
  if (k < 3) throw RegistrationError("estimateNormals: k must be >= 3");
  cloud.validate();
  const size_t n = cloud.size();
  cloud.normals.assign(n, Eigen::Vector3f(0, 0, 1));
  if (curvature) curvature->assign(n, 0.0f);
  if (n < 3) return;
  ShapeOut o;
  o.normals = &cloud.normals;
  o.curvature = curvature;
  localShape(cloud, k, threads, viewpoint, tree, o);
}

void estimateCovariances(PointCloud& cloud, int k, int threads, double epsilon, const KdTree* tree, const Eigen::Vector3f& viewpoint) {
  if (k < 3) throw RegistrationError("estimateCovariances: k must be >= 3");
  if (!(epsilon > 0) || !(epsilon <= 1)) throw RegistrationError("estimateCovariances: epsilon must be in (0, 1]");
  cloud.validate();
  const size_t n = cloud.size();
  cloud.covariances.assign(n, Eigen::Matrix3f::Identity());
  const bool want_normals = !cloud.hasNormals();
  if (want_normals) cloud.normals.assign(n, Eigen::Vector3f(0, 0, 1));
  if (n < 3) return;
  ShapeOut o;
  o.normals = want_normals ? &cloud.normals : nullptr;
  o.covariances = &cloud.covariances;
  o.epsilon = epsilon;
  localShape(cloud, k, threads, viewpoint, tree, o);
}

}  // namespace rc::reg
