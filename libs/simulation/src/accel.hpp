#pragma once
// Internal: the ray-casting structure behind rc::sim::Scene. Primitives are flattened into
// per-type arrays (no virtual calls); bounded ones are indexed by a BVH (binned SAH, flattened in
// depth-first order), infinite planes are tested separately.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <rc/simulation/scene.hpp>
#include <vector>

namespace rc::sim::detail {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Hits closer than this are ignored so that a ray leaving a surface does not hit it again.
constexpr double kTMin = 1e-9;

enum ItemKind : std::uint32_t { kBox = 0, kSphere = 1, kCylinder = 2, kTriangle = 3 };

struct BoxItem {
  Vector3d centre, half;
  Matrix3d R_box_world;  // transposed orientation
  bool aligned;          // R is the identity: skip the rotation
  int primitive, material;
};
struct SphereItem {
  Vector3d centre;
  double radius;
  int primitive, material;
};
struct CylinderItem {
  Vector3d base, axis;
  double radius, height;
  int primitive, material;
};
struct TriangleItem {
  Vector3d v0, e1, e2, normal;
  int primitive, material;
};
struct PlaneItem {
  Vector3d normal;  // unit; plane: normal·x = offset
  double offset;
  int primitive, material;
};

struct Item {
  std::uint32_t kind;
  std::uint32_t index;
};

// count == 0: interior node, left child is the next node, right child is `first`.
struct Node {
  double lo[3], hi[3];
  std::uint32_t first;
  std::uint32_t count;
};

struct Ray {
  Vector3d o, d, inv;
};

// The closest hit found so far; sub identifies the face for the normal.
struct HitRecord {
  double t;
  std::uint32_t kind;  // ItemKind, or 4 for a plane
  std::uint32_t index;
  int sub;
};

constexpr std::uint32_t kPlaneKind = 4;

struct Accel {
  std::vector<BoxItem> boxes;
  std::vector<SphereItem> spheres;
  std::vector<CylinderItem> cylinders;
  std::vector<TriangleItem> triangles;
  std::vector<PlaneItem> planes;
  std::vector<Item> items;  // BVH leaf order
  std::vector<Node> nodes;
  Aabb bounds;

  void build(const std::vector<Primitive>& primitives);
  bool closest(const Vector3d& o, const Vector3d& d, double t_max, HitRecord& rec) const;
  bool closestBrute(const Vector3d& o, const Vector3d& d, double t_max, HitRecord& rec) const;
  double distance(const Vector3d& p) const;
  Hit makeHit(const Vector3d& o, const Vector3d& d, const HitRecord& rec) const;

  Aabb itemBounds(const Item& it) const;
  double itemDistance(const Item& it, const Vector3d& p) const;
  inline bool intersectItem(const Item& it, const Ray& r, HitRecord& rec) const;
};

// --- intersection routines; each updates rec if it finds a hit in (kTMin, rec.t) -------------

inline bool intersectBox(const BoxItem& b, const Ray& r, HitRecord& rec, std::uint32_t index) {
  Vector3d o, d;
  if (b.aligned) {
    o = r.o - b.centre;
    d = r.d;
  } else {
    o = b.R_box_world * (r.o - b.centre);
    d = b.R_box_world * r.d;
  }
  double tn = -kInf, tf = kInf;
  int face_n = -1, face_f = -1;  // axis*2 + (1 if the outward normal is +axis)
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-300) {
      if (std::abs(o[i]) > b.half[i]) return false;
      continue;
    }
    // An aligned box has the ray's own direction: its reciprocal is the ray's (the same division).
    const double inv = b.aligned ? r.inv[i] : 1.0 / d[i];
    double t0 = (-b.half[i] - o[i]) * inv, t1 = (b.half[i] - o[i]) * inv;
    int f0 = 2 * i, f1 = 2 * i + 1;  // entering through -h when moving in +i
    if (inv < 0) {
      std::swap(t0, t1);
      std::swap(f0, f1);
    }
    if (t0 > tn) {
      tn = t0;
      face_n = f0;
    }
    if (t1 < tf) {
      tf = t1;
      face_f = f1;
    }
  }
  if (tn > tf) return false;
  if (tn > kTMin && tn < rec.t) {
    rec = {tn, kBox, index, face_n};
    return true;
  }
  if (tf > kTMin && tf < rec.t) {
    rec = {tf, kBox, index, face_f};
    return true;
  }
  return false;
}

inline bool intersectSphere(const SphereItem& s, const Ray& r, HitRecord& rec,
                            std::uint32_t index) {
  const Vector3d oc = r.o - s.centre;
  const double b = oc.dot(r.d);
  const double c = oc.squaredNorm() - s.radius * s.radius;
  const double disc = b * b - c;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  double t = -b - sq;
  if (t <= kTMin) t = -b + sq;
  if (t > kTMin && t < rec.t) {
    rec = {t, kSphere, index, 0};
    return true;
  }
  return false;
}

inline bool intersectCylinder(const CylinderItem& c, const Ray& r, HitRecord& rec,
                              std::uint32_t index) {
  const Vector3d oc = r.o - c.base;
  const double da = r.d.dot(c.axis), oa = oc.dot(c.axis);
  const Vector3d dp = r.d - da * c.axis, op = oc - oa * c.axis;
  const double A = dp.squaredNorm(), B = op.dot(dp), C = op.squaredNorm() - c.radius * c.radius;
  double best = rec.t;
  int sub = -1;
  if (A > 1e-24) {
    const double disc = B * B - A * C;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      // Stable roots: q = -(B + sign(B) sq); t = q / A and C / q.
      const double q = -(B + (B >= 0 ? sq : -sq));
      double t1 = q / A, t2 = q != 0 ? C / q : t1;
      if (t1 > t2) std::swap(t1, t2);
      for (double t : {t1, t2}) {
        if (t > kTMin && t < best) {
          const double z = oa + t * da;
          if (z >= 0 && z <= c.height) {
            best = t;
            sub = 0;
            break;
          }
        }
      }
    }
  }
  if (std::abs(da) > 1e-300) {
    for (int cap = 0; cap < 2; ++cap) {
      const double t = ((cap ? c.height : 0.0) - oa) / da;
      if (t > kTMin && t < best) {
        const Vector3d qv = op + t * dp;
        if (qv.squaredNorm() <= c.radius * c.radius) {
          best = t;
          sub = 1 + cap;
        }
      }
    }
  }
  if (sub < 0) return false;
  rec = {best, kCylinder, index, sub};
  return true;
}

inline bool intersectTriangle(const TriangleItem& tr, const Ray& r, HitRecord& rec,
                              std::uint32_t index) {
  const Vector3d p = r.d.cross(tr.e2);
  const double det = tr.e1.dot(p);
  if (std::abs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const Vector3d s = r.o - tr.v0;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Vector3d q = s.cross(tr.e1);
  const double v = r.d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = tr.e2.dot(q) * inv;
  if (t > kTMin && t < rec.t) {
    rec = {t, kTriangle, index, 0};
    return true;
  }
  return false;
}

inline bool intersectPlane(const PlaneItem& pl, const Ray& r, HitRecord& rec, std::uint32_t index) {
  const double denom = pl.normal.dot(r.d);
  if (std::abs(denom) < 1e-300) return false;
  const double t = (pl.offset - pl.normal.dot(r.o)) / denom;
  if (t > kTMin && t < rec.t) {
    rec = {t, kPlaneKind, index, 0};
    return true;
  }
  return false;
}

inline bool Accel::intersectItem(const Item& it, const Ray& r, HitRecord& rec) const {
  switch (it.kind) {
    case kBox:
      return intersectBox(boxes[it.index], r, rec, it.index);
    case kSphere:
      return intersectSphere(spheres[it.index], r, rec, it.index);
    case kCylinder:
      return intersectCylinder(cylinders[it.index], r, rec, it.index);
    default:
      return intersectTriangle(triangles[it.index], r, rec, it.index);
  }
}

// Entry distance of the ray into a node's box, or +inf if it misses within [0, t_max].
inline double slab(const Node& n, const Ray& r, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int i = 0; i < 3; ++i) {
    double a = (n.lo[i] - r.o[i]) * r.inv[i];
    double b = (n.hi[i] - r.o[i]) * r.inv[i];
    if (a > b) std::swap(a, b);
    t0 = a > t0 ? a : t0;
    t1 = b < t1 ? b : t1;
  }
  return t0 <= t1 ? t0 : kInf;
}

// --- distances ----------------------------------------------------------------------------

double distanceToBox(const BoxItem& b, const Vector3d& p);
double distanceToSphere(const SphereItem& s, const Vector3d& p);
double distanceToCylinder(const CylinderItem& c, const Vector3d& p);
double distanceToTriangle(const TriangleItem& t, const Vector3d& p);

}  // namespace rc::sim::detail
