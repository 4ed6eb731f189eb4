#include <rc/registration/registration.hpp>

#include <nanoflann.hpp>

#include <limits>

namespace rc::reg {

namespace {

template <int D>
struct Store {
  std::vector<float> xyz;  // D floats per point
  size_t kdtree_get_point_count() const { return xyz.size() / D; }
  float kdtree_get_pt(size_t i, size_t d) const { return xyz[i * D + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};

template <int D>
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Store<D>, float, uint32_t>, Store<D>, D, uint32_t>;

// Nearest within a radius: nanoflann only calls addPoint for points closer than worstDist().
struct Nearest {
  float best;
  uint32_t idx = 0;
  bool found = false;
  explicit Nearest(float max_sq) : best(max_sq) {}
  bool full() const { return true; }
  float worstDist() const { return best; }
  bool addPoint(float d, uint32_t i) {
    if (d < best || (d == best && found && i < idx)) best = d, idx = i, found = true;
    return true;
  }
};

}  // namespace

struct KdTree::Impl {
  int dims = 3;
  Store<3> s3;
  Store<4> s4;
  std::unique_ptr<Tree<3>> t3;
  std::unique_ptr<Tree<4>> t4;
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& pts, int leaf) : impl_(std::make_unique<Impl>()) {
  impl_->dims = 3;
  impl_->s3.xyz.resize(pts.size() * 3);
  for (size_t i = 0; i < pts.size(); ++i)
    for (int d = 0; d < 3; ++d) impl_->s3.xyz[i * 3 + d] = pts[i][d];
  impl_->t3 = std::make_unique<Tree<3>>(3, impl_->s3, nanoflann::KDTreeSingleIndexAdaptorParams(size_t(std::max(1, leaf))));
}

KdTree::KdTree(const std::vector<Eigen::Vector3f>& pts, const std::vector<float>& w, int leaf) : impl_(std::make_unique<Impl>()) {
  if (w.size() != pts.size()) throw RegistrationError("KdTree: the fourth coordinate has the wrong length");
  impl_->dims = 4;
  impl_->s4.xyz.resize(pts.size() * 4);
  for (size_t i = 0; i < pts.size(); ++i) {
    for (int d = 0; d < 3; ++d) impl_->s4.xyz[i * 4 + d] = pts[i][d];
    impl_->s4.xyz[i * 4 + 3] = w[i];
  }
  impl_->t4 = std::make_unique<Tree<4>>(4, impl_->s4, nanoflann::KDTreeSingleIndexAdaptorParams(size_t(std::max(1, leaf))));
}

KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;
int KdTree::dims() const { return impl_->dims; }
size_t KdTree::size() const { return impl_->dims == 3 ? impl_->s3.kdtree_get_point_count() : impl_->s4.kdtree_get_point_count(); }

int KdTree::nearest(const Eigen::Vector3f& q, float max_sq, float* sq) const {
  if (impl_->dims != 3) throw RegistrationError("KdTree::nearest on a 4-D tree");
  if (size() == 0) return -1;
  Nearest r(max_sq);
  impl_->t3->findNeighbors(r, q.data(), nanoflann::SearchParams());
  if (!r.found) return -1;
  if (sq) *sq = r.best;
  return int(r.idx);
}

int KdTree::nearest4(const Eigen::Vector3f& q, float w, float max_sq, float* sq) const {
  if (impl_->dims != 4) throw RegistrationError("KdTree::nearest4 on a 3-D tree");
  if (size() == 0) return -1;
  const float v[4] = {q.x(), q.y(), q.z(), w};
  Nearest r(max_sq);
  impl_->t4->findNeighbors(r, v, nanoflann::SearchParams());
  if (!r.found) return -1;
  if (sq) *sq = r.best;
  return int(r.idx);
}

int KdTree::knn(const Eigen::Vector3f& q, int k, int* indices, float* sq_dists) const {
  if (impl_->dims != 3) throw RegistrationError("KdTree::knn on a 4-D tree");
  if (k <= 0 || size() == 0) return 0;
  // int and uint32_t share size and representation for indices < 2^31.
  static_assert(sizeof(int) == sizeof(uint32_t), "index size");
  uint32_t* idx = reinterpret_cast<uint32_t*>(indices);
  nanoflann::KNNResultSet<float, uint32_t> rs{size_t(k)};
  rs.init(idx, sq_dists);
  impl_->t3->findNeighbors(rs, q.data(), nanoflann::SearchParams());
  const int n = int(rs.size());
  return n;
}

}  // namespace rc::reg
