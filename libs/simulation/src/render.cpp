// Simulated RGB and thermal cameras (render.hpp): rasterised visibility, exact per-ray shading.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <rc/simulation/render.hpp>
#include <stdexcept>

#include "appearance_eval.hpp"
#include "render_raster.hpp"
#include "thermal_noise.hpp"

namespace rc::sim {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3f;
using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;
constexpr int kEpsN = 128;        // directional emissivity table intervals over cos(theta)
constexpr int kSkyN = 256;        // sky radiance table intervals over sin(elevation)
constexpr double kBMin = -100.0;  // radiance table range, °C
constexpr double kBMax = 600.0;
constexpr double kBStep = 0.1;      // K; linear interpolation error < 1e-4 K
constexpr float kTMin = 1e-4f;      // nearest accepted hit of a curved primitive, m (z units)
constexpr double kPlaneHalf = 1e4;  // infinite planes are drawn as squares this large, m
constexpr int kSphereLon = 24, kSphereLat = 12, kCylSegments = 24;

enum FaceKind : int { kPlanar = 0, kSphereFace = 1, kCylinderFace = 2 };

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Face {
  int prim = -1, material = 0, kind = kPlanar, part = -1, map = detail::kMapTiled;
  int curved = -1;  // index into spheres / cylinders
  float part_w = 0, part_h = 0;
  // Planar: n.x = d (world), uv = (eu.(x - a), ev.(x - a)).
  Vector3d n = Vector3d::UnitZ(), eu = Vector3d::UnitX(), ev = Vector3d::UnitY(),
           a = Vector3d::Zero();
  double d = 0;
  // Per frame, relative to the camera centre.
  Vector3f nf = Vector3f::Zero(), euf = Vector3f::Zero(), evf = Vector3f::Zero();
  float d_rel = 0, cu = 0, cv = 0;
};

struct SphereData {
  Vector3d c;
  double r;
  Vector3f c_rel;
};

struct CylinderData {
  Vector3d base, axis, e1, e2;
  double r, h;
  Vector3f base_rel = Vector3f::Zero(), axisf = Vector3f::Zero(), e1f = Vector3f::Zero(),
           e2f = Vector3f::Zero();
};

struct Tri {
  int v[3];
  int face, prim;
  Vector3d n;  // outward for solids
  double d;
};

struct PrimData {
  bool solid = false;  // closed convex solid: back faces hidden when the camera is outside
  int tri_begin = 0, tri_end = 0;
  int plane_face = -1;
  bool outside = true;       // per frame
  std::vector<int> sources;  // heat sources that may reach it
};

struct MatData {
  const Material* m = nullptr;
  int field = 0;  // TemperatureFieldKind
  bool smooth = true;
  float t1 = 0, t2 = 0;
  float b1 = 0, b2 = 0;  // radiance of t1, t2
  float eps[2][kEpsN + 1];
  Vector3f axis = Vector3f::UnitZ();
  float k = 0, inv_len = 1;  // per frame (gradient)
  // Whether shading reads the surface coordinates u, v: the colour (a texture) and the
  // temperature (a checker or grid field). A curved face's u, v (atan2, asin) are skipped otherwise.
  bool uv_rgb = true, uv_thermal = true;
};

struct HeatData {
  Vector3d c;
  Vector3f c_rel, inv_hw;
  float t;
};

struct LightData {
  bool point;
  Vector3d pos;
  Vector3f v;  // direction towards the light, or its position relative to the camera
  float intensity;
};

// Everything a shader needs about one ray's hit.
struct Sample {
  int prim, mat, part, map;
  float pw, ph;
  Vector3f p, n;  // relative to the camera centre (world axes); n unit, either orientation
  float u, v;
  float z;  // depth along the optical axis
};

// How the samples of one camera model sit on the raster.
struct Grid {
  CameraModel model;
  int n = 0;
  bool identity = true;  // undistorted: samples are exactly the raster's pixel centres
  detail::RasterTarget target;
  std::vector<float> sxy;           // distorted: normalised coordinates per sample (pixel-major)
  std::vector<float> cxy;           // distorted: per pixel centre
  std::vector<std::int32_t> cell;   // distorted: raster index of the sample's 2x2 block, -1 out
  std::vector<std::int32_t> ccell;  // distorted: same for pixel centres
};

float interp(const float* tab, int n, float x) {  // x in [0, 1]
  const float s = std::clamp(x, 0.0f, 1.0f) * static_cast<float>(n);
  const int i = std::min(static_cast<int>(s), n - 1);
  return tab[i] + (s - static_cast<float>(i)) * (tab[i + 1] - tab[i]);
}

}  // namespace

void RgbOptions::validate() const {
  if (samples_per_axis < 1 || samples_per_axis > 8)
    throw std::invalid_argument("RgbOptions.samples_per_axis must be in 1..8");
  if (!(exposure > 0 && exposure < 1e6))
    throw std::invalid_argument("RgbOptions.exposure must be > 0");
}

struct Renderer::Impl {
  std::shared_ptr<const Scene> scene;
  std::vector<Face> faces;
  std::vector<SphereData> spheres;
  std::vector<CylinderData> cylinders;
  std::vector<Vector3d> verts_w, verts_c;
  std::vector<Tri> tris;
  std::vector<PrimData> prims;
  std::vector<MatData> mats;
  std::vector<HeatData> heat;
  std::vector<LightData> lights;
  float ambient_light = 0.35f;
  Vector3f background;
  // Thermal tables (for the radiometry they were built with).
  double table_wavelength = -1;
  std::vector<float> b_table;
  float sky_tab[kSkyN + 1];
  bool sky = false;
  float l_amb = 0;
  float srgb[4097];
  // Frame.
  Vector3d o;
  Matrix3d R_wc;
  Vector3f col0, col1, col2;  // camera axes in the world
  RenderStats stats;
  std::vector<Grid> grids;
  std::vector<float> radiance_buf;
  std::vector<float> xs, ys;  // undistorted grids: normalised coordinates of raster columns, rows
  enum class Shading { Depth, Rgb, Thermal } shading = Shading::Rgb;  // the frame being rendered

  explicit Impl(std::shared_ptr<const Scene> s) : scene(std::move(s)) {
    tessellate();
    for (int i = 0; i <= 4096; ++i) {
      const double c = i / 4096.0;
      const double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      srgb[i] = static_cast<float>(e * 255.0);
    }
    const Environment& env = scene->environment();
    ambient_light = static_cast<float>(env.ambient_light);
    background = env.background_rgb;
    std::vector<Light> ls = env.lights;
    if (ls.empty()) ls.push_back(Light{});
    for (const Light& l : ls)
      lights.push_back({l.kind == Light::Kind::Point, l.vector, l.vector.cast<float>().normalized(),
                        static_cast<float>(l.intensity)});
  }

  // --- scene preparation ----------------------------------------------------------------

  int addVertex(const Vector3d& v) {
    verts_w.push_back(v);
    return static_cast<int>(verts_w.size()) - 1;
  }

  void addTri(int a, int b, int c, int face, int prim, const Vector3d& inside) {
    Tri t{{a, b, c}, face, prim, Vector3d::Zero(), 0};
    Vector3d n = (verts_w[b] - verts_w[a]).cross(verts_w[c] - verts_w[a]);
    if (!(n.norm() > 0)) return;
    n.normalize();
    if (n.dot(verts_w[a] - inside) < 0) n = -n;
    t.n = n;
    t.d = n.dot(verts_w[a]);
    tris.push_back(t);
  }

  void tessellate() {
    const auto& P = scene->primitives();
    prims.resize(P.size());
    for (std::size_t pi = 0; pi < P.size(); ++pi) {
      const int prim = static_cast<int>(pi);
      const Primitive& p = P[pi];
      PrimData& pd = prims[pi];
      pd.tri_begin = static_cast<int>(tris.size());
      if (const auto* b = std::get_if<Box>(&p.shape)) {
        pd.solid = true;
        const Vector3d h = 0.5 * b->size;
        for (int f = 0; f < 6; ++f) {
          const int ax = f / 2;
          const double sign = (f % 2) ? 1.0 : -1.0;
          const detail::FaceAxes fa = detail::boxFaceAxes(f);
          Face F;
          F.prim = prim;
          F.material = p.material;
          F.part = f;
          F.map = detail::kMapBoxFace;
          F.n = sign * b->R_world_box.col(ax);
          F.eu = fa.u_sign * b->R_world_box.col(fa.u_axis);
          F.ev = fa.v_sign * b->R_world_box.col(fa.v_axis);
          const Vector3d fc = b->centre + h[ax] * F.n;
          F.d = F.n.dot(fc);
          F.a = fc - h[fa.u_axis] * F.eu - h[fa.v_axis] * F.ev;
          F.part_w = static_cast<float>(b->size[fa.u_axis]);
          F.part_h = static_cast<float>(b->size[fa.v_axis]);
          const int fi = static_cast<int>(faces.size());
          faces.push_back(F);
          const Vector3d du = h[fa.u_axis] * F.eu, dv = h[fa.v_axis] * F.ev;
          const int v0 = addVertex(fc - du - dv), v1 = addVertex(fc + du - dv),
                    v2 = addVertex(fc + du + dv), v3 = addVertex(fc - du + dv);
          addTri(v0, v1, v2, fi, prim, b->centre);
          addTri(v0, v2, v3, fi, prim, b->centre);
        }
      } else if (const auto* pl = std::get_if<Plane>(&p.shape)) {
        Face F;
        F.prim = prim;
        F.material = p.material;
        F.map = detail::kMapPlane;
        F.n = pl->normal;
        F.d = pl->normal.dot(pl->point);
        detail::orthoBasis(pl->normal, F.eu, F.ev);
        F.a = pl->point;
        pd.plane_face = static_cast<int>(faces.size());
        faces.push_back(F);
      } else if (const auto* s = std::get_if<Sphere>(&p.shape)) {
        pd.solid = true;
        Face F;
        F.prim = prim;
        F.material = p.material;
        F.kind = kSphereFace;
        F.curved = static_cast<int>(spheres.size());
        spheres.push_back({s->centre, s->radius, Vector3f::Zero()});
        const int fi = static_cast<int>(faces.size());
        faces.push_back(F);
        // A UV sphere, then scaled so that its facets lie outside the true sphere.
        const int first = static_cast<int>(verts_w.size());
        const int south = addVertex(Vector3d(0, 0, -1));
        for (int k = 1; k < kSphereLat; ++k) {
          const double lat = -kPi / 2 + kPi * k / kSphereLat;
          for (int j = 0; j < kSphereLon; ++j) {
            const double lon = 2 * kPi * j / kSphereLon;
            addVertex(Vector3d(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                               std::sin(lat)));
          }
        }
        const int north = addVertex(Vector3d(0, 0, 1));
        auto ring = [&](int k, int j) {
          return south + 1 + (k - 1) * kSphereLon + (j % kSphereLon);
        };
        const int t0 = static_cast<int>(tris.size());
        const Vector3d zero = Vector3d::Zero();
        for (int j = 0; j < kSphereLon; ++j) {
          addTri(south, ring(1, j + 1), ring(1, j), fi, prim, zero);
          for (int k = 1; k + 1 < kSphereLat; ++k) {
            addTri(ring(k, j), ring(k, j + 1), ring(k + 1, j + 1), fi, prim, zero);
            addTri(ring(k, j), ring(k + 1, j + 1), ring(k + 1, j), fi, prim, zero);
          }
          addTri(north, ring(kSphereLat - 1, j), ring(kSphereLat - 1, j + 1), fi, prim, zero);
        }
        double dmin = 1.0;
        for (std::size_t t = t0; t < tris.size(); ++t) dmin = std::min(dmin, tris[t].d);
        const double scale = s->radius / dmin * (1.0 + 1e-6);
        for (int v = first; v <= north; ++v) verts_w[v] = s->centre + scale * verts_w[v];
        for (std::size_t t = t0; t < tris.size(); ++t)
          tris[t].d = tris[t].n.dot(verts_w[tris[t].v[0]]);
      } else if (const auto* c = std::get_if<Cylinder>(&p.shape)) {
        pd.solid = true;
        Face F;
        F.prim = prim;
        F.material = p.material;
        F.kind = kCylinderFace;
        F.curved = static_cast<int>(cylinders.size());
        CylinderData cd;
        cd.base = c->base;
        cd.axis = c->axis;
        cd.r = c->radius;
        cd.h = c->height;
        detail::orthoBasis(c->axis, cd.e1, cd.e2);
        cylinders.push_back(cd);
        const int fi = static_cast<int>(faces.size());
        faces.push_back(F);
        const double R = c->radius / std::cos(kPi / kCylSegments) * (1.0 + 1e-6);
        const Vector3d top = c->base + c->height * c->axis;
        const Vector3d mid = c->base + 0.5 * c->height * c->axis;
        const int cb = addVertex(c->base), ct = addVertex(top);
        const int ring0 = static_cast<int>(verts_w.size());
        for (int j = 0; j < kCylSegments; ++j) {
          const double a = 2 * kPi * j / kCylSegments;
          const Vector3d r = R * (std::cos(a) * cd.e1 + std::sin(a) * cd.e2);
          addVertex(c->base + r);
          addVertex(top + r);
        }
        for (int j = 0; j < kCylSegments; ++j) {
          const int b0 = ring0 + 2 * j, t0 = b0 + 1;
          const int b1 = ring0 + 2 * ((j + 1) % kCylSegments), t1 = b1 + 1;
          addTri(b0, b1, t1, fi, prim, mid);
          addTri(b0, t1, t0, fi, prim, mid);
          addTri(cb, b1, b0, fi, prim, mid);
          addTri(ct, t0, t1, fi, prim, mid);
        }
      } else if (const auto* m = std::get_if<Mesh>(&p.shape)) {
        const int base = static_cast<int>(verts_w.size());
        for (const Vector3d& v : m->vertices) addVertex(v);
        for (const auto& t : m->triangles) {
          Face F;
          F.prim = prim;
          F.material = p.material;
          const Vector3d& a = m->vertices[t[0]];
          Vector3d n = (m->vertices[t[1]] - a).cross(m->vertices[t[2]] - a);
          if (!(n.norm() > 0)) continue;
          F.n = n.normalized();
          F.d = F.n.dot(a);
          int axis = 0;
          F.n.cwiseAbs().maxCoeff(&axis);
          F.eu = axis == 0 ? Vector3d::UnitY() : Vector3d::UnitX();
          F.ev = axis == 2 ? Vector3d::UnitY() : Vector3d::UnitZ();
          F.a.setZero();
          const int fi = static_cast<int>(faces.size());
          faces.push_back(F);
          Tri tr{{base + t[0], base + t[1], base + t[2]}, fi, prim, F.n, F.d};
          tris.push_back(tr);
        }
      }
      pd.tri_end = static_cast<int>(tris.size());
    }
    verts_c.resize(verts_w.size());

    // Materials and heat sources.
    for (const Material& m : scene->materials()) {
      MatData md;
      md.m = &m;
      md.field = static_cast<int>(m.temperature_field);
      md.smooth = m.temperature_field == TemperatureFieldKind::Uniform ||
                  m.temperature_field == TemperatureFieldKind::Gradient;
      md.t1 = static_cast<float>(m.temperature_c);
      md.t2 = static_cast<float>(m.temperature2());
      md.axis = m.gradient_axis.cast<float>();
      md.inv_len = static_cast<float>(1.0 / m.gradient_length_m);
      md.uv_rgb = m.texture != TextureKind::Solid;
      md.uv_thermal = !md.smooth;
      for (int k = 0; k <= kEpsN; ++k) {
        md.eps[0][k] = static_cast<float>(directionalEmissivity(m.emissivity, double(k) / kEpsN));
        md.eps[1][k] =
            static_cast<float>(directionalEmissivity(m.emissivityOdd(), double(k) / kEpsN));
      }
      mats.push_back(md);
    }
    const auto& H = scene->heatSources();
    for (std::size_t h = 0; h < H.size(); ++h) {
      heat.push_back({H[h].centre, Vector3f::Zero(), H[h].half_width_m.cwiseInverse().cast<float>(),
                      static_cast<float>(H[h].temperature_c)});
      for (std::size_t pi = 0; pi < prims.size(); ++pi) {
        if (H[h].primitive >= 0) {
          if (static_cast<int>(pi) == H[h].primitive) prims[pi].sources.push_back(int(h));
          continue;
        }
        bool reach = true;
        if (prims[pi].tri_end > prims[pi].tri_begin) {
          Aabb box;
          for (int t = prims[pi].tri_begin; t < prims[pi].tri_end; ++t)
            for (int v : tris[t].v) box.extend(verts_w[v]);
          double q = 0;
          for (int i = 0; i < 3; ++i) {
            const double gap =
                std::max({0.0, box.min[i] - H[h].centre[i], H[h].centre[i] - box.max[i]});
            q += std::pow(gap / H[h].half_width_m[i], 2);
          }
          reach = q <= 13.3;
        }
        if (reach) prims[pi].sources.push_back(int(h));
      }
    }
  }

  void thermalTables(const Radiometry& r) {
    if (r.wavelength_um == table_wavelength) return;
    table_wavelength = r.wavelength_um;
    const int n = static_cast<int>(std::lround((kBMax - kBMin) / kBStep));
    b_table.resize(n + 1);
    for (int i = 0; i <= n; ++i) b_table[i] = static_cast<float>(r.radiance(kBMin + i * kBStep));
    for (MatData& md : mats) {
      md.b1 = static_cast<float>(r.radiance(md.t1));
      md.b2 = static_cast<float>(r.radiance(md.t2));
    }
    const Environment& env = scene->environment();
    sky = env.sky_c.has_value();
    l_amb = static_cast<float>(r.radiance(env.ambient_c));
    for (int i = 0; i <= kSkyN; ++i) {
      const double s = double(i) / kSkyN;
      sky_tab[i] = static_cast<float>(
          environmentRadiance(env, r, Vector3d(std::sqrt(std::max(0.0, 1 - s * s)), 0, s)));
    }
  }

  float radianceOf(float t_c) const {
    const float x = (t_c - static_cast<float>(kBMin)) * static_cast<float>(1.0 / kBStep);
    const int i = static_cast<int>(x);
    if (x < 0 || i >= static_cast<int>(b_table.size()) - 1)
      return static_cast<float>(Radiometry{table_wavelength}.radiance(t_c));
    return b_table[i] + (x - static_cast<float>(i)) * (b_table[i + 1] - b_table[i]);
  }

  // --- per frame -----------------------------------------------------------------------

  void setupFrame(const rc::geometry::Isometry3d& T) {
    o = T.translation();
    R_wc = T.linear();
    const Matrix3d R_cw = R_wc.transpose();
    col0 = R_wc.col(0).cast<float>();
    col1 = R_wc.col(1).cast<float>();
    col2 = R_wc.col(2).cast<float>();
    for (std::size_t i = 0; i < verts_w.size(); ++i) verts_c[i] = R_cw * (verts_w[i] - o);
    for (PrimData& pd : prims) {
      if (!pd.solid) continue;
      pd.outside = false;
      for (int t = pd.tri_begin; t < pd.tri_end && !pd.outside; ++t)
        pd.outside = tris[t].n.dot(o) - tris[t].d > 0;
    }
    for (Face& F : faces) {
      if (F.kind != kPlanar) continue;
      F.nf = F.n.cast<float>();
      F.euf = F.eu.cast<float>();
      F.evf = F.ev.cast<float>();
      F.d_rel = static_cast<float>(F.d - F.n.dot(o));
      F.cu = static_cast<float>(F.eu.dot(o - F.a));
      F.cv = static_cast<float>(F.ev.dot(o - F.a));
    }
    for (SphereData& s : spheres) s.c_rel = (s.c - o).cast<float>();
    for (CylinderData& c : cylinders) {
      c.base_rel = (c.base - o).cast<float>();
      c.axisf = c.axis.cast<float>();
      c.e1f = c.e1.cast<float>();
      c.e2f = c.e2.cast<float>();
    }
    for (MatData& md : mats)
      md.k = static_cast<float>(md.m->gradient_axis.dot(o - md.m->gradient_origin));
    for (HeatData& h : heat) h.c_rel = (h.c - o).cast<float>();
    for (LightData& l : lights)
      if (l.point) l.v = (l.pos - o).cast<float>();
  }

  void raster(detail::RasterTarget& target) {
    target.clear();
    detail::Rasteriser r(target);
    const Matrix3d R_cw = R_wc.transpose();
    for (const Tri& t : tris) {
      const PrimData& pd = prims[t.prim];
      if (pd.solid && pd.outside && t.n.dot(o) - t.d <= 0) continue;  // back face of a solid
      r.draw(verts_c[t.v[0]], verts_c[t.v[1]], verts_c[t.v[2]], t.face);
    }
    for (const PrimData& pd : prims) {
      if (pd.plane_face < 0) continue;
      const Face& F = faces[pd.plane_face];
      const Vector3d foot = o - (F.n.dot(o) - F.d) * F.n;
      Vector3d q[4];
      for (int i = 0; i < 4; ++i) {
        const double su = (i == 1 || i == 2) ? 1 : -1, sv = i >= 2 ? 1 : -1;
        q[i] = R_cw * (foot + kPlaneHalf * (su * F.eu + sv * F.ev) - o);
      }
      r.draw(q[0], q[1], q[2], pd.plane_face);
      r.draw(q[0], q[2], q[3], pd.plane_face);
    }
    stats.triangles = r.drawn();
  }

  Grid& grid(const CameraModel& model, int n) {
    for (Grid& g : grids)
      if (g.n == n && g.model == model) return g;
    if (grids.size() >= 4) grids.erase(grids.begin());
    grids.emplace_back();
    Grid& g = grids.back();
    g.model = model;
    g.n = n;
    g.identity = !model.distorted();
    detail::RasterTarget& t = g.target;
    if (g.identity) {
      t.fx = n * model.fx;
      t.fy = n * model.fy;
      t.cx = n * (model.cx + 0.5) - 0.5;
      t.cy = n * (model.cy + 0.5) - 0.5;
      t.resize(n * model.width, n * model.height);
      return g;
    }
    const std::size_t pixels = static_cast<std::size_t>(model.width) * model.height;
    g.sxy.resize(pixels * n * n * 2);
    g.cxy.resize(pixels * 2);
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    auto put = [&](float* out, double u, double v) {
      const Eigen::Vector2d xy = model.normalised({u, v});
      out[0] = static_cast<float>(xy.x());
      out[1] = static_cast<float>(xy.y());
      xmin = std::min(xmin, xy.x());
      xmax = std::max(xmax, xy.x());
      ymin = std::min(ymin, xy.y());
      ymax = std::max(ymax, xy.y());
    };
    for (int py = 0; py < model.height; ++py)
      for (int px = 0; px < model.width; ++px) {
        const std::size_t p = static_cast<std::size_t>(py) * model.width + px;
        put(&g.cxy[2 * p], px, py);
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i)
            put(&g.sxy[2 * (p * n * n + j * n + i)], px - 0.5 + (i + 0.5) / n,
                py - 0.5 + (j + 0.5) / n);
      }
    // An ideal raster covering every sample at the samples' density (capped).
    double fx = n * model.fx, fy = n * model.fy;
    const double cap_w = 3.0 * n * model.width, cap_h = 3.0 * n * model.height;
    fx = std::min(fx, cap_w / (xmax - xmin));
    fy = std::min(fy, cap_h / (ymax - ymin));
    t.fx = fx;
    t.fy = fy;
    t.cx = 1.0 - xmin * fx;
    t.cy = 1.0 - ymin * fy;
    t.resize(static_cast<int>(std::ceil((xmax - xmin) * fx)) + 4,
             static_cast<int>(std::ceil((ymax - ymin) * fy)) + 4);
    auto cellOf = [&](const float* xy) -> std::int32_t {
      const double X = t.fx * xy[0] + t.cx, Y = t.fy * xy[1] + t.cy;
      const int i = static_cast<int>(std::floor(X)), j = static_cast<int>(std::floor(Y));
      if (i < 0 || j < 0 || i + 1 >= t.width || j + 1 >= t.height) return -1;
      return j * t.width + i;
    };
    g.cell.resize(pixels * n * n);
    g.ccell.resize(pixels);
    for (std::size_t s = 0; s < g.cell.size(); ++s) g.cell[s] = cellOf(&g.sxy[2 * s]);
    for (std::size_t p = 0; p < pixels; ++p) g.ccell[p] = cellOf(&g.cxy[2 * p]);
    return g;
  }

  // Face seen by a distorted sample: the raster's 2x2 block around it if uniform, -1 if that
  // block sees nothing, -2 if it is mixed (the caller casts the ray).
  static std::int32_t blockFace(const detail::RasterTarget& t, std::int32_t cell) {
    if (cell < 0) return -2;
    const std::int32_t* f = t.face.data() + cell;
    const std::int32_t a = f[0];
    return (f[1] == a && f[t.width] == a && f[t.width + 1] == a) ? a : -2;
  }

  Vector3f rayOf(float x, float y) const { return col0 * x + col1 * y + col2; }

  void axesOf(const detail::RasterTarget& t) {
    xs.resize(t.width);
    ys.resize(t.height);
    for (int u = 0; u < t.width; ++u) xs[u] = static_cast<float>((u - t.cx) / t.fx);
    for (int v = 0; v < t.height; ++v) ys[v] = static_cast<float>((v - t.cy) / t.fy);
  }

  // Exact intersection of ray d (from the camera centre, world axes, optical-axis component 1)
  // with face f.
  bool hitFace(int f, const Vector3f& d, Sample& s) const {
    const Face& F = faces[f];
    const bool uv = shading == Shading::Rgb       ? mats[F.material].uv_rgb
                    : shading == Shading::Thermal ? mats[F.material].uv_thermal
                                                  : false;
    s.prim = F.prim;
    s.mat = F.material;
    s.map = F.map;
    s.part = F.part;
    s.pw = F.part_w;
    s.ph = F.part_h;
    if (F.kind == kPlanar) {
      const float nd = F.nf.dot(d);
      const float t = F.d_rel / nd;
      if (!(t > 0) || !std::isfinite(t)) return false;
      s.z = t;
      s.p = t * d;
      s.n = F.nf;
      s.u = F.euf.dot(s.p) + F.cu;
      s.v = F.evf.dot(s.p) + F.cv;
      return true;
    }
    if (F.kind == kSphereFace) {
      const SphereData& S = spheres[F.curved];
      const float r = static_cast<float>(S.r);
      const float a = d.squaredNorm(), b = d.dot(S.c_rel);
      const float c = S.c_rel.squaredNorm() - r * r;
      const float disc = b * b - a * c;
      if (!(disc >= 0)) return false;
      const float sq = std::sqrt(disc);
      float t = (b - sq) / a;
      if (!(t > kTMin)) t = (b + sq) / a;
      if (!(t > kTMin)) return false;
      s.z = t;
      s.p = t * d;
      const Vector3f q = s.p - S.c_rel;
      s.n = q / r;
      if (uv) {
        s.u = r * std::atan2(q.y(), q.x());
        s.v = r * std::asin(std::clamp(q.z() / r, -1.0f, 1.0f));
      }
      s.map = detail::kMapTiled;
      return true;
    }
    const CylinderData& C = cylinders[F.curved];
    const float r = static_cast<float>(C.r), h = static_cast<float>(C.h);
    const Vector3f oc = -C.base_rel;
    const float da = d.dot(C.axisf), oa = oc.dot(C.axisf);
    const Vector3f dp = d - da * C.axisf, op = oc - oa * C.axisf;
    const float A = dp.squaredNorm(), B = op.dot(dp), Cc = op.squaredNorm() - r * r;
    float best = INFINITY;
    int part = -1;
    if (A > 1e-20f) {
      const float disc = B * B - A * Cc;
      if (disc >= 0) {
        const float sq = std::sqrt(disc);
        for (float t : {(-B - sq) / A, (-B + sq) / A}) {
          if (t > kTMin && t < best) {
            const float z = oa + t * da;
            if (z >= 0 && z <= h) {
              best = t;
              part = 0;
              break;
            }
          }
        }
      }
    }
    if (std::abs(da) > 1e-20f) {
      for (int cap = 0; cap < 2; ++cap) {
        const float t = ((cap ? h : 0.0f) - oa) / da;
        if (t > kTMin && t < best && (op + t * dp).squaredNorm() <= r * r) {
          best = t;
          part = 1 + cap;
        }
      }
    }
    if (part < 0) return false;
    s.z = best;
    s.p = best * d;
    const Vector3f q = s.p - C.base_rel;
    const float hq = q.dot(C.axisf);
    const Vector3f radial = q - hq * C.axisf;
    s.part = part;
    s.map = detail::kMapTiled;
    if (part == 0) {
      s.n = radial / r;
      if (uv) s.u = r * std::atan2(radial.dot(C.e2f), radial.dot(C.e1f));
      s.v = hq;
    } else {
      s.n = part == 1 ? Vector3f(-C.axisf) : C.axisf;
      s.u = radial.dot(C.e1f);
      s.v = radial.dot(C.e2f);
    }
    return true;
  }

  bool hitCast(const Vector3f& d, Sample& s) {
    ++stats.fallback_rays;
    const Vector3d dir = d.cast<double>().normalized();
    const auto hit = scene->cast(o, dir, 1e6);
    if (!hit) return false;
    const Primitive& prim = scene->primitives()[hit->primitive];
    const SurfacePoint sp = surfacePoint(prim, hit->point, hit->normal);
    s.prim = hit->primitive;
    s.mat = hit->material;
    s.part = sp.part;
    s.pw = static_cast<float>(sp.part_size.x());
    s.ph = static_cast<float>(sp.part_size.y());
    s.map = std::holds_alternative<Box>(prim.shape)     ? detail::kMapBoxFace
            : std::holds_alternative<Plane>(prim.shape) ? detail::kMapPlane
                                                        : detail::kMapTiled;
    s.p = (hit->point - o).cast<float>();
    s.n = hit->normal.cast<float>();
    s.u = static_cast<float>(sp.uv.x());
    s.v = static_cast<float>(sp.uv.y());
    s.z = static_cast<float>((hit->point - o).dot(R_wc.col(2)));
    return true;
  }

  // face: >= 0 from the raster, -1 nothing, -2 unknown.
  bool resolve(std::int32_t face, const Vector3f& d, Sample& s) {
    ++stats.samples;
    if (face == -1) return false;
    if (face >= 0 && hitFace(face, d, s)) return true;
    return hitCast(d, s);
  }

  Vector3f colour(const Sample& s, const Vector3f& d) const {
    const Material& m = *mats[s.mat].m;
    const Vector3f albedo = m.texture == TextureKind::Solid
                                ? m.rgb
                                : detail::albedoAt<float>(m, s.map, s.part, s.pw, s.ph, s.u, s.v);
    const Vector3f n = s.n.dot(d) < 0 ? s.n : Vector3f(-s.n);
    float shade = ambient_light;
    for (const LightData& l : lights) {
      const Vector3f dir = l.point ? Vector3f((l.v - s.p).normalized()) : l.v;
      shade += l.intensity * std::max(0.0f, n.dot(dir));
    }
    return albedo * shade;
  }

  float environment(const Vector3f& d) const {
    if (!sky) return l_amb;
    const float sz = d.z() / d.norm();
    return sz > 0 ? interp(sky_tab, kSkyN, sz) : l_amb;
  }

  float radiance(const Sample& s, const Vector3f& d) const {
    const MatData& md = mats[s.mat];
    float t = md.t1, b = md.b1;
    int odd = 0;
    if (md.field == static_cast<int>(TemperatureFieldKind::Gradient)) {
      const float g = std::clamp((md.axis.dot(s.p) + md.k) * md.inv_len, 0.0f, 1.0f);
      t = md.t1 + (md.t2 - md.t1) * g;
      b = radianceOf(t);
    } else if (!md.smooth) {
      const Material& m = *md.m;
      const float cell = static_cast<float>(m.texture_size_m);
      if (detail::patternOdd(md.field == static_cast<int>(TemperatureFieldKind::Grid), s.u, s.v,
                             1.0f / cell, cell, static_cast<float>(m.line_width_m))) {
        odd = 1;
        t = md.t2;
        b = md.b2;
      }
    }
    const std::vector<int>& src = prims[s.prim].sources;
    if (!src.empty()) {
      bool changed = false;
      for (int k : src) {
        const HeatData& h = heat[k];
        const float w = detail::heatWeight((s.p - h.c_rel).cwiseProduct(h.inv_hw).squaredNorm());
        if (w > 0) {
          t += (h.t - t) * w;
          changed = true;
        }
      }
      if (changed) b = radianceOf(t);
    }
    const float inv_len = 1.0f / d.norm();
    const float nd = s.n.dot(d) * inv_len;
    const float eps = interp(md.eps[odd], kEpsN, std::abs(nd));
    float lr = l_amb;
    if (sky) {
      const float rz = d.z() * inv_len - 2.0f * nd * s.n.z();  // mirror direction, vertical
      if (rz > 0) lr = interp(sky_tab, kSkyN, rz);
    }
    return eps * b + (1.0f - eps) * lr;
  }

  // --- frames --------------------------------------------------------------------------

  void rgb(const rc::geometry::Isometry3d& T, const CameraModel& model, std::uint8_t* out,
           const RgbOptions& opt) {
    model.validate();
    opt.validate();
    stats = RenderStats{};
    shading = Shading::Rgb;
    const auto t0 = Clock::now();
    setupFrame(T);
    Grid& g = grid(model, opt.samples_per_axis);
    raster(g.target);
    const auto t1 = Clock::now();
    const int n = g.n, nn = n * n;
    const float gain = static_cast<float>(opt.exposure / nn);
    const detail::RasterTarget& tg = g.target;
    if (g.identity) axesOf(tg);
    Sample s;
    for (int py = 0; py < model.height; ++py) {
      for (int px = 0; px < model.width; ++px) {
        const std::size_t p = static_cast<std::size_t>(py) * model.width + px;
        Vector3f acc = Vector3f::Zero();
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            std::int32_t face;
            Vector3f d;
            if (g.identity) {
              const int U = n * px + i, V = n * py + j;
              face = tg.face[static_cast<std::size_t>(V) * tg.width + U];
              d = rayOf(xs[U], ys[V]);
            } else {
              const std::size_t k = p * nn + j * n + i;
              face = blockFace(tg, g.cell[k]);
              d = rayOf(g.sxy[2 * k], g.sxy[2 * k + 1]);
            }
            acc += resolve(face, d, s) ? colour(s, d) : background;
          }
        }
        acc *= gain;
        std::uint8_t* o8 = out + 3 * p;
        for (int c = 0; c < 3; ++c) {
          const float v = std::clamp(acc[2 - c], 0.0f, 1.0f);
          o8[c] = static_cast<std::uint8_t>(srgb[static_cast<int>(v * 4096.0f + 0.5f)] + 0.5f);
        }
      }
    }
    stats.raster_ms = ms(t0, t1);
    stats.shade_ms = ms(t1, Clock::now());
  }

  void thermal(const rc::geometry::Isometry3d& T, const CameraModel& model,
               const ThermalSensor& sensor, std::int64_t stamp_us, float* out) {
    model.validate();
    sensor.validate();
    stats = RenderStats{};
    shading = Shading::Thermal;
    const auto t0 = Clock::now();
    thermalTables(sensor.radiometry);
    setupFrame(T);
    Grid& g = grid(model, sensor.samples_per_axis);
    raster(g.target);
    const auto t1 = Clock::now();
    const int n = g.n, nn = n * n;
    const detail::RasterTarget& tg = g.target;
    if (g.identity) axesOf(tg);
    const float cx = static_cast<float>(model.cx), cy = static_cast<float>(model.cy);
    const float ifx = static_cast<float>(1.0 / model.fx), ify = static_cast<float>(1.0 / model.fy);
    std::int32_t ids[64];
    Sample s;
    const std::size_t pixels = static_cast<std::size_t>(model.width) * model.height;
    radiance_buf.resize(pixels);
    auto sampleRay = [&](int px, int py, std::size_t p, int k) {
      if (g.identity) return rayOf(xs[n * px + k % n], ys[n * py + k / n]);
      const std::size_t q = p * nn + k;
      return rayOf(g.sxy[2 * q], g.sxy[2 * q + 1]);
    };
    for (int py = 0; py < model.height; ++py) {
      for (int px = 0; px < model.width; ++px) {
        const std::size_t p = static_cast<std::size_t>(py) * model.width + px;
        bool uniform = true;
        if (g.identity) {
          const std::int32_t* row =
              tg.face.data() + static_cast<std::size_t>(n * py) * tg.width + n * px;
          for (int j = 0; j < n; ++j, row += tg.width)
            for (int i = 0; i < n; ++i) {
              ids[j * n + i] = row[i];
              uniform = uniform && row[i] == ids[0];
            }
        } else {
          for (int k = 0; k < nn; ++k) {
            ids[k] = blockFace(tg, g.cell[p * nn + k]);
            uniform = uniform && ids[k] == ids[0];
          }
        }
        // A pixel inside one planar face with a smooth temperature field: the footprint mean
        // equals the value at the centre ray (to second order), so shade that one ray.
        // Likewise a pixel that sees only sky.
        float sum = 0;
        bool done = false;
        if (uniform && (ids[0] == -1 || (ids[0] >= 0 && faces[ids[0]].kind == kPlanar &&
                                         mats[faces[ids[0]].material].smooth))) {
          const Vector3f d = g.identity ? rayOf((px - cx) * ifx, (py - cy) * ify)
                                        : rayOf(g.cxy[2 * p], g.cxy[2 * p + 1]);
          ++stats.samples;
          if (ids[0] == -1) {
            sum = nn * environment(d);
            done = true;
          } else if (hitFace(ids[0], d, s)) {
            sum = nn * radiance(s, d);
            done = true;
          }
        }
        if (!done)
          for (int k = 0; k < nn; ++k) {
            const Vector3f d = sampleRay(px, py, p, k);
            sum += resolve(ids[k], d, s) ? radiance(s, d) : environment(d);
          }
        radiance_buf[p] = sum / nn;
      }
    }
    // Radiance -> reading: the camera's emissivity compensation, offset and noise.
    const Radiometry& rad = sensor.radiometry;
    const double eps_set = sensor.assumed_emissivity;
    const double l_refl_set =
        rad.radiance(sensor.assumed_reflected_c.value_or(scene->environment().ambient_c));
    const double offset = sensor.offsetC() + sensor.driftC(stamp_us);
    const float* fixed = sensor.nonUniform() ? fixedPattern(sensor, model) : nullptr;
    for (std::size_t p = 0; p < pixels; p += 2) {
      double g0 = 0, g1 = 0;
      if (sensor.netd_c > 0)
        detail::gaussianPair(sensor.seed, static_cast<std::uint64_t>(stamp_us), p, g0, g1);
      for (std::size_t q = p; q < std::min(p + 2, pixels); ++q) {
        double l = radiance_buf[q];
        if (eps_set < 1.0) l = std::max(1e-30, (l - (1.0 - eps_set) * l_refl_set) / eps_set);
        const double fixed_c = fixed ? fixed[q] : 0.0;
        out[q] = static_cast<float>(rad.temperatureC(l) + offset + fixed_c +
                                    sensor.netd_c * (q == p ? g0 : g1));
      }
    }
    stats.raster_ms = ms(t0, t1);
    stats.shade_ms = ms(t1, Clock::now());
  }

  // The sensor's vignetting and fixed pattern per pixel, computed once per sensor and image.
  const float* fixedPattern(const ThermalSensor& sensor, const CameraModel& model) {
    const std::array<double, 7> key{double(sensor.seed), sensor.vignetting_c, sensor.fixed_pattern_sigma_c,
                                    double(model.width), double(model.height), model.cx, model.cy};
    if (key != fixed_key || fixed_c.empty()) {
      fixed_key = key;
      fixed_c.resize(static_cast<std::size_t>(model.width) * model.height);
      for (int py = 0; py < model.height; ++py)
        for (int px = 0; px < model.width; ++px)
          fixed_c[static_cast<std::size_t>(py) * model.width + px] = static_cast<float>(
              sensor.fixedPatternC(px, py, model.width, model.height, model.cx, model.cy));
    }
    return fixed_c.data();
  }
  std::array<double, 7> fixed_key{};
  std::vector<float> fixed_c;

  void depth(const rc::geometry::Isometry3d& T, const CameraModel& model, float* depth_m,
             std::int32_t* primitive) {
    model.validate();
    stats = RenderStats{};
    shading = Shading::Depth;
    const auto t0 = Clock::now();
    setupFrame(T);
    Grid& g = grid(model, 1);
    raster(g.target);
    const auto t1 = Clock::now();
    const detail::RasterTarget& tg = g.target;
    if (g.identity) axesOf(tg);
    Sample s;
    for (int py = 0; py < model.height; ++py)
      for (int px = 0; px < model.width; ++px) {
        const std::size_t p = static_cast<std::size_t>(py) * model.width + px;
        std::int32_t face;
        Vector3f d;
        if (g.identity) {
          face = tg.face[p];
          d = rayOf(xs[px], ys[py]);
        } else {
          face = blockFace(tg, g.ccell[p]);
          d = rayOf(g.cxy[2 * p], g.cxy[2 * p + 1]);
        }
        const bool hit = resolve(face, d, s);
        if (depth_m) depth_m[p] = hit ? s.z : 0.0f;
        if (primitive) primitive[p] = hit ? s.prim : -1;
      }
    stats.raster_ms = ms(t0, t1);
    stats.shade_ms = ms(t1, Clock::now());
  }
};

Renderer::Renderer(std::shared_ptr<const Scene> scene) {
  if (!scene) throw std::invalid_argument("Renderer: scene is null");
  impl_ = std::make_unique<Impl>(std::move(scene));
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const Scene& Renderer::scene() const { return *impl_->scene; }
const RenderStats& Renderer::stats() const { return impl_->stats; }

void Renderer::renderRgb(const rc::geometry::Isometry3d& T, const CameraModel& model,
                         std::uint8_t* bgr, const RgbOptions& options) {
  impl_->rgb(T, model, bgr, options);
}

void Renderer::renderThermal(const rc::geometry::Isometry3d& T, const CameraModel& model,
                             const ThermalSensor& sensor, std::int64_t stamp_us, float* celsius) {
  impl_->thermal(T, model, sensor, stamp_us, celsius);
}

void Renderer::renderDepth(const rc::geometry::Isometry3d& T, const CameraModel& model,
                           float* depth_m, std::int32_t* primitive) {
  impl_->depth(T, model, depth_m, primitive);
}

namespace {
std::shared_ptr<const Scene> borrowed(const Scene& scene) {
  return std::shared_ptr<const Scene>(std::shared_ptr<const Scene>(), &scene);
}
}  // namespace

void renderRgb(const Scene& scene, const rc::geometry::Isometry3d& T, const CameraModel& model,
               std::vector<std::uint8_t>& bgr, const RgbOptions& options) {
  model.validate();
  bgr.resize(static_cast<std::size_t>(model.width) * model.height * 3);
  Renderer(borrowed(scene)).renderRgb(T, model, bgr.data(), options);
}

void renderThermal(const Scene& scene, const rc::geometry::Isometry3d& T, const CameraModel& model,
                   std::vector<float>& celsius, const ThermalSensor& sensor,
                   std::int64_t stamp_us) {
  model.validate();
  celsius.resize(static_cast<std::size_t>(model.width) * model.height);
  Renderer(borrowed(scene)).renderThermal(T, model, sensor, stamp_us, celsius.data());
}

}  // namespace rc::sim
