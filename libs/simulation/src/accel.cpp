#include "accel.hpp"

#include <numeric>

namespace rc::sim::detail {

namespace {

constexpr int kLeafMax = 2;     // items per leaf when a split pays
constexpr int kForcedLeaf = 8;  // above this, split even if SAH says a leaf is cheaper
constexpr int kBins = 16;
constexpr int kSahDepthLimit = 40;  // beyond this depth split at the median (bounded depth)
constexpr int kStackSize = 128;     // > kSahDepthLimit + log2(2^32)

double area(const Aabb& b) {
  if (b.empty()) return 0.0;
  const Vector3d e = b.max - b.min;
  return 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
}

struct BuildItem {
  Item item;
  Aabb box;
  Vector3d centroid;
};

class Builder {
 public:
  Builder(std::vector<BuildItem>& items, std::vector<Node>& nodes) : items_(items), nodes_(nodes) {}

  void build(std::size_t begin, std::size_t end, int depth) {
    const std::size_t node_index = nodes_.size();
    nodes_.push_back(Node{});
    Aabb box, cbox;
    for (std::size_t i = begin; i < end; ++i) {
      box.extend(items_[i].box);
      cbox.extend(items_[i].centroid);
    }
    setBounds(node_index, box);
    const std::size_t n = end - begin;
    if (n <= static_cast<std::size_t>(kLeafMax)) return makeLeaf(node_index, begin, n);

    std::size_t mid = begin;
    const Vector3d extent = cbox.max - cbox.min;
    int axis = 0;
    extent.maxCoeff(&axis);
    if (extent[axis] <= 0.0) {
      // All centroids coincide: no spatial split exists, split the list in half.
      if (n <= static_cast<std::size_t>(kForcedLeaf)) return makeLeaf(node_index, begin, n);
      mid = begin + n / 2;
    } else if (depth >= kSahDepthLimit) {
      mid = begin + n / 2;
      std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                       [axis](const BuildItem& a, const BuildItem& b) {
                         return a.centroid[axis] < b.centroid[axis];
                       });
    } else {
      // Binned SAH over all three axes.
      double best_cost = kInf;
      int best_axis = -1, best_split = -1;
      for (int ax = 0; ax < 3; ++ax) {
        if (extent[ax] <= 0.0) continue;
        Aabb bins[kBins];
        int counts[kBins] = {};
        const double scale = kBins / extent[ax];
        for (std::size_t i = begin; i < end; ++i) {
          const int b = binOf(items_[i].centroid[ax], cbox.min[ax], scale);
          bins[b].extend(items_[i].box);
          ++counts[b];
        }
        Aabb left_boxes[kBins];
        int left_counts[kBins];
        Aabb acc;
        int cnt = 0;
        for (int b = 0; b < kBins; ++b) {
          acc.extend(bins[b]);
          cnt += counts[b];
          left_boxes[b] = acc;
          left_counts[b] = cnt;
        }
        acc = Aabb{};
        cnt = 0;
        for (int b = kBins - 1; b > 0; --b) {
          acc.extend(bins[b]);
          cnt += counts[b];
          const int nl = left_counts[b - 1];
          if (nl == 0 || cnt == 0) continue;
          const double cost = area(left_boxes[b - 1]) * nl + area(acc) * cnt;
          if (cost < best_cost) {
            best_cost = cost;
            best_axis = ax;
            best_split = b;
          }
        }
      }
      const double leaf_cost = area(box) * static_cast<double>(n);
      if (best_axis < 0 ||
          (best_cost + area(box) >= leaf_cost && n <= static_cast<std::size_t>(kForcedLeaf))) {
        if (best_axis < 0 && n > static_cast<std::size_t>(kForcedLeaf)) {
          mid = begin + n / 2;
        } else {
          return makeLeaf(node_index, begin, n);
        }
      } else {
        const double scale = kBins / extent[best_axis];
        const double lo = cbox.min[best_axis];
        auto it =
            std::partition(items_.begin() + begin, items_.begin() + end, [&](const BuildItem& a) {
              return binOf(a.centroid[best_axis], lo, scale) < best_split;
            });
        mid = static_cast<std::size_t>(it - items_.begin());
        if (mid == begin || mid == end) mid = begin + n / 2;
      }
    }
    build(begin, mid, depth + 1);
    nodes_[node_index].first = static_cast<std::uint32_t>(nodes_.size());
    nodes_[node_index].count = 0;
    build(mid, end, depth + 1);
  }

 private:
  static int binOf(double c, double lo, double scale) {
    const int b = static_cast<int>((c - lo) * scale);
    return std::clamp(b, 0, kBins - 1);
  }
  void setBounds(std::size_t node, const Aabb& b) {
    for (int i = 0; i < 3; ++i) {
      nodes_[node].lo[i] = b.min[i];
      nodes_[node].hi[i] = b.max[i];
    }
  }
  void makeLeaf(std::size_t node, std::size_t begin, std::size_t n) {
    nodes_[node].first = static_cast<std::uint32_t>(begin);
    nodes_[node].count = static_cast<std::uint32_t>(n);
  }

  std::vector<BuildItem>& items_;
  std::vector<Node>& nodes_;
};

// Grows a box by a relative margin so that rounding in the slab test never loses a hit.
Aabb padded(Aabb b) {
  for (int i = 0; i < 3; ++i) {
    const double m = 1e-9 * (1.0 + std::max(std::abs(b.min[i]), std::abs(b.max[i])));
    b.min[i] -= m;
    b.max[i] += m;
  }
  return b;
}

}  // namespace

Aabb Accel::itemBounds(const Item& it) const {
  Aabb b;
  switch (it.kind) {
    case kBox: {
      const BoxItem& x = boxes[it.index];
      const Vector3d e = x.R_box_world.transpose().cwiseAbs() * x.half;
      b.extend(x.centre - e);
      b.extend(x.centre + e);
      break;
    }
    case kSphere: {
      const SphereItem& x = spheres[it.index];
      b.extend(x.centre - Vector3d::Constant(x.radius));
      b.extend(x.centre + Vector3d::Constant(x.radius));
      break;
    }
    case kCylinder: {
      const CylinderItem& x = cylinders[it.index];
      // A disc of radius r with unit normal a spans r*sqrt(1 - a_i^2) along axis i.
      const Vector3d e =
          x.radius * (Vector3d::Ones() - x.axis.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
      const Vector3d top = x.base + x.height * x.axis;
      b.extend(x.base - e);
      b.extend(x.base + e);
      b.extend(top - e);
      b.extend(top + e);
      break;
    }
    default: {
      const TriangleItem& x = triangles[it.index];
      b.extend(x.v0);
      b.extend(x.v0 + x.e1);
      b.extend(x.v0 + x.e2);
    }
  }
  return b;
}

void Accel::build(const std::vector<Primitive>& primitives) {
  for (std::size_t pi = 0; pi < primitives.size(); ++pi) {
    const Primitive& p = primitives[pi];
    const int prim = static_cast<int>(pi), mat = p.material;
    if (const auto* s = std::get_if<Plane>(&p.shape)) {
      planes.push_back({s->normal, s->normal.dot(s->point), prim, mat});
    } else if (const auto* s = std::get_if<Box>(&p.shape)) {
      const bool aligned = s->R_world_box.isIdentity(0.0);
      boxes.push_back({s->centre, 0.5 * s->size, s->R_world_box.transpose(), aligned, prim, mat});
    } else if (const auto* s = std::get_if<Cylinder>(&p.shape)) {
      cylinders.push_back({s->base, s->axis, s->radius, s->height, prim, mat});
    } else if (const auto* s = std::get_if<Sphere>(&p.shape)) {
      spheres.push_back({s->centre, s->radius, prim, mat});
    } else if (const auto* s = std::get_if<Mesh>(&p.shape)) {
      for (const auto& tri : s->triangles) {
        const Vector3d& a = s->vertices[tri[0]];
        const Vector3d e1 = s->vertices[tri[1]] - a, e2 = s->vertices[tri[2]] - a;
        const Vector3d n = e1.cross(e2);
        if (!(n.norm() > 0)) continue;  // degenerate: cannot be hit, has no normal
        triangles.push_back({a, e1, e2, n.normalized(), prim, mat});
      }
    }
  }
  std::vector<BuildItem> work;
  auto add = [&](std::uint32_t kind, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      BuildItem b;
      b.item = {kind, static_cast<std::uint32_t>(i)};
      b.box = itemBounds(b.item);
      bounds.extend(b.box);
      b.box = padded(b.box);
      b.centroid = 0.5 * (b.box.min + b.box.max);
      work.push_back(b);
    }
  };
  add(kBox, boxes.size());
  add(kSphere, spheres.size());
  add(kCylinder, cylinders.size());
  add(kTriangle, triangles.size());
  if (!work.empty()) {
    nodes.reserve(2 * work.size());
    Builder(work, nodes).build(0, work.size(), 0);
  }
  items.reserve(work.size());
  for (const auto& w : work) items.push_back(w.item);
}

bool Accel::closest(const Vector3d& o, const Vector3d& d, double t_max, HitRecord& rec) const {
  Ray r{o, d, d.cwiseInverse()};
  // A hit at exactly t_max is kept (t in (0, t_max]): search slightly past it.
  rec = {std::nextafter(t_max, kInf), 0, 0, -1};
  bool found = false;
  for (std::size_t i = 0; i < planes.size(); ++i)
    found |= intersectPlane(planes[i], r, rec, static_cast<std::uint32_t>(i));
  if (nodes.empty()) return found && rec.t <= t_max;
  std::uint32_t stack[kStackSize];
  int sp = 0;
  std::uint32_t ni = 0;
  if (slab(nodes[0], r, rec.t) == kInf) return found;
  for (;;) {
    const Node& n = nodes[ni];
    if (n.count > 0) {
      for (std::uint32_t k = n.first; k < n.first + n.count; ++k)
        found |= intersectItem(items[k], r, rec);
    } else {
      const std::uint32_t l = ni + 1, rr = n.first;
      const double tl = slab(nodes[l], r, rec.t), tr = slab(nodes[rr], r, rec.t);
      if (tl != kInf && tr != kInf) {
        if (tl <= tr) {
          stack[sp++] = rr;
          ni = l;
        } else {
          stack[sp++] = l;
          ni = rr;
        }
        continue;
      }
      if (tl != kInf) {
        ni = l;
        continue;
      }
      if (tr != kInf) {
        ni = rr;
        continue;
      }
    }
    // Pop, skipping nodes that are now farther than the best hit.
    bool next = false;
    while (sp > 0) {
      const std::uint32_t c = stack[--sp];
      if (slab(nodes[c], r, rec.t) != kInf) {
        ni = c;
        next = true;
        break;
      }
    }
    if (!next) break;
  }
  return found && rec.t <= t_max;
}

bool Accel::closestBrute(const Vector3d& o, const Vector3d& d, double t_max, HitRecord& rec) const {
  Ray r{o, d, d.cwiseInverse()};
  rec = {std::nextafter(t_max, kInf), 0, 0, -1};
  bool found = false;
  for (std::size_t i = 0; i < planes.size(); ++i)
    found |= intersectPlane(planes[i], r, rec, static_cast<std::uint32_t>(i));
  for (const Item& it : items) found |= intersectItem(it, r, rec);
  return found && rec.t <= t_max;
}

Hit Accel::makeHit(const Vector3d& o, const Vector3d& d, const HitRecord& rec) const {
  Hit h;
  h.distance = rec.t;
  h.point = o + rec.t * d;
  switch (rec.kind) {
    case kBox: {
      const BoxItem& b = boxes[rec.index];
      Vector3d n_box = Vector3d::Zero();
      n_box[rec.sub / 2] = (rec.sub % 2) ? 1.0 : -1.0;
      h.normal = b.R_box_world.transpose() * n_box;
      h.primitive = b.primitive;
      h.material = b.material;
      break;
    }
    case kSphere: {
      const SphereItem& s = spheres[rec.index];
      h.normal = (h.point - s.centre).normalized();
      h.primitive = s.primitive;
      h.material = s.material;
      break;
    }
    case kCylinder: {
      const CylinderItem& c = cylinders[rec.index];
      if (rec.sub == 0) {
        const Vector3d v = h.point - c.base;
        h.normal = (v - v.dot(c.axis) * c.axis).normalized();
      } else {
        h.normal = rec.sub == 1 ? Vector3d(-c.axis) : c.axis;
      }
      h.primitive = c.primitive;
      h.material = c.material;
      break;
    }
    case kTriangle: {
      const TriangleItem& t = triangles[rec.index];
      h.normal = t.normal;
      h.primitive = t.primitive;
      h.material = t.material;
      break;
    }
    default: {
      const PlaneItem& p = planes[rec.index];
      h.normal = p.normal;
      h.primitive = p.primitive;
      h.material = p.material;
    }
  }
  if (h.normal.dot(d) > 0) h.normal = -h.normal;
  return h;
}

double distanceToBox(const BoxItem& b, const Vector3d& p) {
  const Vector3d q =
      (b.aligned ? Vector3d(p - b.centre) : Vector3d(b.R_box_world * (p - b.centre))).cwiseAbs() -
      b.half;
  if ((q.array() > 0).any()) return q.cwiseMax(0.0).norm();  // outside
  return -q.maxCoeff();                                      // inside: nearest face
}

double distanceToSphere(const SphereItem& s, const Vector3d& p) {
  return std::abs((p - s.centre).norm() - s.radius);
}

double distanceToCylinder(const CylinderItem& c, const Vector3d& p) {
  const Vector3d v = p - c.base;
  const double z = v.dot(c.axis);
  const double rho = (v - z * c.axis).norm();
  const double dr = rho - c.radius;                                 // > 0 outside the side
  const double dz = std::abs(z - 0.5 * c.height) - 0.5 * c.height;  // > 0 beyond a cap
  if (dr > 0 || dz > 0) return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
  return std::min(-dr, -dz);
}

// Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5).
double distanceToTriangle(const TriangleItem& t, const Vector3d& p) {
  const Vector3d& a = t.v0;
  const Vector3d b = a + t.e1, c = a + t.e2;
  const Vector3d ab = t.e1, ac = t.e2, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  return std::abs(t.normal.dot(ap));  // inside the face region
}

double Accel::itemDistance(const Item& it, const Vector3d& p) const {
  switch (it.kind) {
    case kBox:
      return distanceToBox(boxes[it.index], p);
    case kSphere:
      return distanceToSphere(spheres[it.index], p);
    case kCylinder:
      return distanceToCylinder(cylinders[it.index], p);
    default:
      return distanceToTriangle(triangles[it.index], p);
  }
}

double Accel::distance(const Vector3d& p) const {
  double best = kInf;
  for (const PlaneItem& pl : planes) best = std::min(best, std::abs(pl.normal.dot(p) - pl.offset));
  if (nodes.empty()) return best;
  auto boxDist2 = [&p](const Node& n) {
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const double e = std::max({n.lo[i] - p[i], 0.0, p[i] - n.hi[i]});
      s += e * e;
    }
    return s;
  };
  struct Entry {
    std::uint32_t node;
    double d2;
  };
  Entry stack[kStackSize];
  int sp = 0;
  stack[sp++] = {0, boxDist2(nodes[0])};
  while (sp > 0) {
    const Entry e = stack[--sp];
    if (e.d2 >= best * best) continue;
    const Node& n = nodes[e.node];
    if (n.count > 0) {
      for (std::uint32_t k = n.first; k < n.first + n.count; ++k)
        best = std::min(best, itemDistance(items[k], p));
      continue;
    }
    const std::uint32_t l = e.node + 1, r = n.first;
    const double dl = boxDist2(nodes[l]), dr = boxDist2(nodes[r]);
    // Push the farther child first so the nearer one is visited first.
    if (dl <= dr) {
      stack[sp++] = {r, dr};
      stack[sp++] = {l, dl};
    } else {
      stack[sp++] = {l, dl};
      stack[sp++] = {r, dr};
    }
  }
  return best;
}

}  // namespace rc::sim::detail
