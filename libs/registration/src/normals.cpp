#include <rc/registration/registration.hpp>

#include <Eigen/Eigenvalues>

#include "parallel.hpp"

namespace rc::reg {

void estimateNormals(PointCloud& cloud, int k, int threads, const Eigen::Vector3f& viewpoint, std::vector<float>* curvature) {
  if (k < 3) throw RegistrationError("estimateNormals: k must be >= 3");
  cloud.validate();
  const size_t n = cloud.size();
  cloud.normals.assign(n, Eigen::Vector3f(0, 0, 1));
  if (curvature) curvature->assign(n, 0.0f);
  if (n < 3) return;
  KdTree tree(cloud.points);
  const int kk = int(std::min<size_t>(size_t(k), n));
  detail::parallelChunks(n, threads, [&](size_t b, size_t e, int) {
    std::vector<int> idx(static_cast<size_t>(kk));
    std::vector<float> d2(static_cast<size_t>(kk));
    for (size_t i = b; i < e; ++i) {
      const int m = tree.knn(cloud.points[i], kk, idx.data(), d2.data());
      if (m < 3) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      const Eigen::Vector3f& c0 = cloud.points[i];
      for (int j = 0; j < m; ++j) mean += (cloud.points[size_t(idx[j])] - c0).cast<double>();
      mean /= m;
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (int j = 0; j < m; ++j) {
        const Eigen::Vector3d d = (cloud.points[size_t(idx[j])] - c0).cast<double>() - mean;
        C += d * d.transpose();
      }
      C /= m;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(C);
      Eigen::Vector3f nn = es.eigenvectors().col(0).cast<float>();
      if (nn.dot(viewpoint - c0) < 0) nn = -nn;
      cloud.normals[i] = nn.normalized();
      if (curvature) {
        const double s = es.eigenvalues().sum();
        (*curvature)[i] = s > 0 ? float(std::max(0.0, es.eigenvalues()(0)) / s) : 0.0f;
      }
    }
  });
}

}  // namespace rc::reg
