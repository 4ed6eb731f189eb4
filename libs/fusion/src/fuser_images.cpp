// The fuser's image pass: for every image its camera pose and frustum, a depth buffer splatted
// from the sweep (pass 1), then per point the occlusion test, the validity rules and the
// best-view comparison (pass 2), and the sampling of the best views with the flags that explain
// a missing value. docs/fusion-algorithms.md ("Per-point work", steps 4-10) explains the choices.
#include "fuser_impl.hpp"

#include "thermal_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

namespace rc::fusion {

using namespace detail;

namespace {

constexpr size_t kAhead = 8;  // finishChunk: prefetch the pixels of the point this far ahead

ModelInfo modelInfo(const CameraModel& m) {
  ModelInfo info{m, 1e30f, -1e30f, 1e30f, -1e30f};
  const int n = 32;
  for (int k = 0; k <= n; ++k) {
    const double a = double(k) / n;
    const Eigen::Vector2d border[4] = {{-0.5 + a * m.width, -0.5},
                                       {-0.5 + a * m.width, m.height - 0.5},
                                       {-0.5, -0.5 + a * m.height},
                                       {m.width - 0.5, -0.5 + a * m.height}};
    for (const auto& px : border) {
      const Eigen::Vector2d xy = m.normalised(px);
      info.xmin = std::min(info.xmin, float(xy.x()));
      info.xmax = std::max(info.xmax, float(xy.x()));
      info.ymin = std::min(info.ymin, float(xy.y()));
      info.ymax = std::max(info.ymax, float(xy.y()));
    }
  }
  // A little margin: the border between samples may bulge out. Points projecting outside the
  // image are dropped by the pixel test anyway; the box only keeps the forward distortion
  // polynomial away from where it folds back.
  const float mx = 0.02f * (info.xmax - info.xmin), my = 0.02f * (info.ymax - info.ymin);
  info.xmin -= mx;
  info.xmax += mx;
  info.ymin -= my;
  info.ymax += my;
  return info;
}

void prepare(PreparedCamera& pc, const ModelInfo& mi, const Isometry3d& T_world_camera) {
  const CameraModel& m = mi.model;
  const Isometry3d T_cw = T_world_camera.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pc.R[3 * r + c] = float(T_cw.linear()(r, c));
    pc.t[r] = float(T_cw.translation()(r));
    pc.c[r] = float(T_world_camera.translation()(r));
  }
  pc.fx = float(m.fx);
  pc.fy = float(m.fy);
  pc.cx = float(m.cx);
  pc.cy = float(m.cy);
  pc.k1 = float(m.k1);
  pc.k2 = float(m.k2);
  pc.p1 = float(m.p1);
  pc.p2 = float(m.p2);
  pc.k3 = float(m.k3);
  pc.xmin = mi.xmin;
  pc.xmax = mi.xmax;
  pc.ymin = mi.ymin;
  pc.ymax = mi.ymax;
  pc.width = m.width;
  pc.height = m.height;
  pc.umax = float(m.width - 0.5);
  pc.vmax = float(m.height - 0.5);
  pc.zmin = 0.05f;
}

// Prefetches both rows of the 2 x 2 neighbourhood of (u, v) in an image of Px bytes per pixel.
template <size_t Px>
__attribute__((always_inline)) inline void prefetchPixel(const ImageRef& r, float u, float v) {
  const int qu = std::clamp(int(u), 0, r.W - 1), qv = std::clamp(int(v), 0, r.H - 2);
  const char* row = static_cast<const char*>(r.data) + Px * (size_t(qv) * r.W + qu);
  __builtin_prefetch(row);
  __builtin_prefetch(row + Px * size_t(r.W));
}

}  // namespace

const ModelInfo& ModelCache::get(const CameraModel& m, const char* who) {
  for (const auto& mi : models)
    if (mi.model == m) return mi;
  try {
    m.validate();
  } catch (const std::exception& e) {
    throw InvalidInput(std::string(who) + ": camera model: " + e.what());
  }
  if (models.size() > 16) models.erase(models.begin());
  models.push_back(modelInfo(m));
  return models.back();
}

bool Fuser::Impl::cameraPose(int64_t stamp, const Isometry3d& T_robot_camera,
                             const std::optional<Isometry3d>& T_world_camera, const PoseBuffer& poses,
                             const FusedCloud& out, Isometry3d& T) const {
  const int64_t margin = int64_t(cfg.image_time_margin_s * 1e6);
  if (stamp < out.start_us - margin || stamp > out.end_us + margin) return false;
  if (T_world_camera) {
    T = *T_world_camera;
    return true;
  }
  if (!cfg.motion_compensation) {
    T = out.T_world_robot_start * T_robot_camera;
    return true;
  }
  const auto Tr = poses.at(stamp);
  if (!Tr) return false;
  T = *Tr * T_robot_camera;
  return true;
}

// True (and the image is to be skipped) if pruning is on and an image of the same kind and model
// kept before lies within the translation and rotation limits; else records it as kept.
bool Fuser::Impl::duplicate(const Isometry3d& T, const CameraModel* m, bool thermal) {
  if (!(cfg.frame_prune_translation_m > 0)) return false;
  const double dmax = cfg.frame_prune_translation_m;
  // Rotation angle from the trace: cos(th) = (tr(Ra^T Rb) - 1) / 2.
  const double cmin = std::cos(cfg.frame_prune_rotation_rad);
  for (const KeptImage& k : img.kept) {
    if (k.thermal != thermal || !(*k.model == *m)) continue;
    if ((k.T.translation() - T.translation()).norm() > dmax) continue;
    const double c = 0.5 * ((k.T.linear().transpose() * T.linear()).trace() - 1.0);
    if (c >= cmin) return true;
  }
  img.kept.push_back({T, m, thermal});
  return false;
}

int Fuser::Impl::cellPx(const PreparedCamera& pc) const {
  if (cfg.zbuffer_cell_px > 0) return cfg.zbuffer_cell_px;
  const double f = std::max(pc.fx, pc.fy);
  const int cell = int(std::ceil(2.0 * pts.spacing_rad * f));
  return std::clamp(cell, 2, std::max(2, std::min(pc.width, pc.height) / 4));
}

// Every image: the depth buffer from all its candidates (pass 1), then per candidate the occlusion
// test, the validity rules and the best-view comparison (pass 2). Both passes go chunk by chunk of
// points and, within a chunk, image by image, so that a chunk's points and state stay in cache
// while every image sees them (image by image over the whole sweep, the loops were bound by
// memory traffic). A point meets the images in the same order either way, so the result is the
// same. Sampling waits until a chunk's pairs are all scored (finishChunk: one sample per point,
// from its best image), except the thermal edge test of ThermalEdgeMode::Reject, which decides
// whether a view counts.
void Fuser::Impl::images(const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                         const std::vector<const ThermalImage*>& thermal, FusedCloud& out, size_t score_lo,
                         size_t score_hi) {
  const size_t n = pts.x.size();  // the geometry pass's points (out's from ob on)
  img.jobs.clear();
  img.kept.clear();
  collectJobs(thermal, true, stats.thermal_images_pruned, "ThermalImage", poses, out);
  collectJobs(rgb, false, stats.rgb_images_pruned, "RgbImage", poses, out);
  size_t ztotal = 0;
  for (ImageJob& j : img.jobs) {
    j.zoff = ztotal;
    ztotal += size_t(j.A.grid.dummy) + kScratch;
  }
  img.zbufs.assign(ztotal, std::numeric_limits<float>::infinity());
  for (ImageJob& j : img.jobs) j.A.zbuf = img.zbufs.data() + j.zoff;
  const size_t blocks = spheres.nblocks;
  img.job_words = (blocks + 63) / 64;  // chunks start on a word (kChunkBlocks % 64 == 0)
  img.any.assign(img.jobs.size() * img.job_words, 0);
  const size_t chunks = (blocks + kChunkBlocks - 1) / kChunkBlocks;
  depthBuffers(n, chunks);
  if (cfg.thermal_edge_mode == ThermalEdgeMode::Reject) edgeMaps();
  for (const ImageJob& j : img.jobs) stats.projections += j.inside;
  scoreAndSample(n, chunks, rgb, thermal, out, score_lo, std::min(score_hi, n));
  for (const ImageJob& j : img.jobs) {
    if (!j.used) continue;
    if (j.thermal)
      ++stats.thermal_images_used;
    else
      ++stats.rgb_images_used;
  }
}

// The images to use (in time, pose known, not pruned): projection set-up and scoring constants.
template <class Image>
void Fuser::Impl::collectJobs(const std::vector<const Image*>& ims, bool is_thermal, size_t& pruned, const char* what,
                              const PoseBuffer& poses, const FusedCloud& out) {
  for (size_t i = 0; i < ims.size(); ++i) {
    const Image* im = ims[i];
    Isometry3d T;
    if (!cameraPose(im->stamp_us, im->T_robot_camera, im->T_world_camera, poses, out, T)) continue;
    if (duplicate(T, &im->model, is_thermal)) {
      ++pruned;
      continue;
    }
    ImageJob j;
    prepare(j.pc, models.get(im->model, what), T);
    j.image = int(i);
    j.thermal = is_thermal;
    j.temperature = nullptr;
    if constexpr (std::is_same_v<Image, ThermalImage>) j.temperature = im->temperature_c.data();
    const int cell = cellPx(j.pc);
    const int gw = (j.pc.width + cell - 1) / cell + 1, gh = (j.pc.height + cell - 1) / cell + 1;
    ScoreArgs& A = j.A;
    A.grid = DepthGrid{1.0f / float(cell), gw, gw * gh};
    A.abs_tol = float(cfg.occlusion_abs_m);
    A.rel_tol = float(cfg.occlusion_rel);
    A.cell_rad = float(cell) / std::max(j.pc.fx, j.pc.fy);
    A.tie = float(cfg.frontal_tie_rad);
    A.cos_max_g = float(std::cos(is_thermal ? cfg.max_glancing_rad : cfg.rgb_max_glancing_rad));
    A.max_d = float(is_thermal ? cfg.thermal_max_distance_m : cfg.rgb_max_distance_m);
    A.stamp_f = float(im->stamp_us - out.start_us);
    A.image = int32_t(i);
    A.in_view = is_thermal ? kThInView : kRgbInView;
    A.visible = is_thermal ? kThVisible : kRgbVisible;
    A.width = j.pc.width;
    A.umax_i = float(j.pc.width - 1);
    A.vmax_i = float(j.pc.height - 1);
    A.zbuf = nullptr;
    A.edge = nullptr;
    j.zoff = j.eoff = 0;
    j.inside = 0;
    j.used = false;
    img.jobs.push_back(j);
  }
}

// Pass 1: each chunk's bounding sphere against every image, then chunk by chunk and image by
// image the depth buffers; records the (chunk, image) pairs with a point to test, chunk-major.
void Fuser::Impl::depthBuffers(size_t n, size_t chunks) {
  const size_t nj = img.jobs.size();
  enclose(spheres.blocks, kChunkBlocks, spheres.chunks);
  img.chunk_mask.resize(nj * chunks);
  for (size_t k = 0; k < nj; ++k) {
    const PreparedCamera& pc = img.jobs[k].pc;
    kernels->cullSpheres(pc, frustumOf(pc), spheres.chunks.at(0), chunks, img.chunk_mask.data() + k * chunks);
  }
  const PointsView all = pts.view(0);
  img.pairs.clear();
  for (size_t c = 0; c < chunks; ++c) {
    const size_t b0 = c * kChunkBlocks;
    for (size_t k = 0; k < nj; ++k) {
      if (!img.chunk_mask[k * chunks + c]) continue;
      ImageJob& j = img.jobs[k];
      cull(j.pc, n, b0);
      if (img.runs.empty()) continue;
      int marked = 0;
      j.inside += kernels->splatRuns(j.pc, all, img.runs.data(), img.runs.size(), j.A.grid, img.zbufs.data() + j.zoff,
                                     img.any.data() + k * img.job_words, marked);
      if (marked) img.pairs.push_back({uint32_t(c), uint32_t(k)});
    }
  }
}

// The runs of points of blocks [b0, b0 + kChunkBlocks) whose culling spheres may be in view
// (sphere vs the frustum's side planes): groups, then the blocks of the groups in view, then runs
// of consecutive visible blocks.
void Fuser::Impl::cull(const PreparedCamera& pc, size_t n, size_t b0) {
  img.runs.clear();
  const Frustum f = frustumOf(pc);
  kernels->cullChunk(pc, f, spheres.groups.at(b0 / kGroup), spheres.blocks.at(b0), img.block_bits.data());
  stats.projected += bitRuns(img.block_bits.data(), img.block_bits.size(), b0, n, 0, size_t(kRun), img.runs);
}

// The thermal edge maps (ThermalEdgeMode::Reject) of the images some point fell into.
void Fuser::Impl::edgeMaps() {
  size_t etotal = 0;
  for (ImageJob& j : img.jobs)
    if (j.thermal && j.inside > 0) {
      j.eoff = etotal;
      etotal += (size_t(j.pc.width) * j.pc.height + 31) / 32;
    }
  img.edges.resize(etotal);
  for (ImageJob& j : img.jobs)
    if (j.thermal && j.inside > 0) {
      img.edge_row.resize(size_t(j.pc.width));
      kernels->edgeMap(j.temperature, j.pc.width, j.pc.height, float(cfg.thermal_edge_step_c),
                       img.edges.data() + j.eoff, img.edge_row.data());
      j.A.edge = img.edges.data() + j.eoff;
    }
}

// Pass 2 and the final sampling, chunk by chunk: the (chunk, image) pairs of a chunk are
// consecutive (pass 1 made them in chunk-major order), so once they are scored the chunk's best
// views are final and its points are sampled at once, while their state is in cache. The state
// lives in chunk-sized arrays, indexed from the chunk's first point.
void Fuser::Impl::scoreAndSample(size_t n, size_t chunks, const std::vector<const RgbImage*>& rgb,
                                 const std::vector<const ThermalImage*>& thermal, FusedCloud& out, size_t lo,
                                 size_t hi) {
  if (!img.chunk) img.chunk = std::make_unique<ChunkState>();
  ChunkState& S = *img.chunk;
  img.rgb_refs.clear();
  img.th_refs.clear();
  for (const RgbImage* im : rgb) img.rgb_refs.push_back({im->bgr.data(), im->model.width, im->model.height, 0});
  for (const ThermalImage* im : thermal)
    img.th_refs.push_back({im->temperature_c.data(), im->model.width, im->model.height, int32_t(im->frame_id)});
  const size_t blocks = spheres.nblocks;
  size_t next = 0;
  for (size_t c = 0; c < chunks; ++c) {
    const size_t a0 = c * kChunkPts, m = std::min(n, a0 + kChunkPts) - a0;
    if (a0 + m <= lo || a0 >= hi) {  // no point to score: its pairs skipped
      while (next < img.pairs.size() && img.pairs[next].first == c) ++next;
      continue;
    }
    // The points of [lo, hi) in this chunk, relative to a0 (runs without one are not scored).
    const size_t r_lo = lo > a0 ? lo - a0 : 0, r_hi = std::min(m, hi - a0);
    std::fill_n(S.state, m, 0);
    std::fill_n(S.min_g, m, kNaN);
    for (ChunkState::View* b : {&S.th, &S.rgb}) {
      std::fill_n(b->g, m, std::numeric_limits<float>::infinity());
      std::fill_n(b->dt, m, 0.0f);
      std::fill_n(b->image, m, -1);
    }
    const PointsView cpts = pts.view(a0);
    for (; next < img.pairs.size() && img.pairs[next].first == c; ++next) {
      const size_t k = img.pairs[next].second;
      ImageJob& j = img.jobs[k];
      const size_t b0 = c * kChunkBlocks, b1 = std::min(blocks, b0 + kChunkBlocks);
      img.runs.clear();
      bitRuns(img.any.data() + k * img.job_words + b0 / 64, (b1 - b0 + 63) / 64, b0, n, a0, 0, img.runs);
      if (r_lo > 0 || r_hi < m) {
        // Runs wholly outside dropped, the others kept whole: a run cut elsewhere would move
        // points between the vectorised loop's body and its remainder, whose roundings differ.
        size_t w = 0;
        for (const Run& run : img.runs)
          if (run.e > r_lo && run.a < r_hi) img.runs[w++] = run;
        img.runs.resize(w);
      }
      const float* tfc = pts.tf.data() + a0;
      const int used = j.thermal ? kernels->scoreThermal(j.pc, cpts, img.runs.data(), img.runs.size(), j.A, tfc, &S)
                                 : kernels->scoreRgb(j.pc, cpts, img.runs.data(), img.runs.size(), j.A, tfc, &S);
      j.used = j.used || used != 0;
    }
    finishChunk(out, a0, m);
  }
}

// The points [a0, a0 + m) of one chunk, once their best views are known (state and best views in
// the chunk arrays): temperature and colour sampled from the best image, the frame used, the
// glancing angle, and the flags that explain a missing temperature or colour.
void Fuser::Impl::finishChunk(FusedCloud& out, size_t a0, size_t m) {
  const bool nearest = cfg.thermal_edge_mode == ThermalEdgeMode::Nearest;
  const bool mixed = cfg.thermal_edge_mode == ThermalEdgeMode::Mixed;
  const float band = float(cfg.thermal_mixed_band);
  const float edge_step = float(cfg.thermal_edge_step_c);
  // Local pointers: the uint8_t stores below may alias anything, which would make the compiler
  // reload every vector's data pointer after each of them.
  uint8_t* __restrict flags = out.flags.data() + ob + a0;
  uint8_t* __restrict rgb_out = out.rgb.data() + 3 * (ob + a0);
  float* __restrict temp_out = out.temperature_c.data() + ob + a0;
  float* __restrict glancing_out = out.glancing_rad.data() + ob + a0;
  int32_t* __restrict frame_out = out.thermal_frame_ids.data() + ob + a0;
  ChunkState& S = *img.chunk;
  const int32_t* __restrict st = S.state;
  const int32_t* __restrict th_image = S.th.image;
  const float* __restrict th_u = S.th.u;
  const float* __restrict th_v = S.th.v;
  const float* __restrict th_g = S.th.g;
  const int32_t* __restrict rgb_image = S.rgb.image;
  const float* __restrict rgb_u = S.rgb.u;
  const float* __restrict rgb_v = S.rgb.v;
  const float* __restrict min_g = S.min_g;
  const ImageRef* __restrict th_ref = img.th_refs.data();
  const ImageRef* __restrict rgb_ref = img.rgb_refs.data();
  // Defaults (no view), then the points with a best view, listed first so that the pixels a few
  // points ahead can be prefetched: the images are mostly not in cache.
  for (size_t i = 0; i < m; ++i) {
    temp_out[i] = kNaN;
    frame_out[i] = -1;
  }
  std::memset(rgb_out, 0, 3 * m);
  uint32_t* __restrict list = S.list;
  size_t cnt = kernels->withView(th_image, m, list);
  for (size_t k = 0; k < cnt; ++k) {
    const size_t i = list[k];
    if (k + kAhead < cnt) {
      const size_t q = list[k + kAhead];
      prefetchPixel<sizeof(float)>(th_ref[th_image[q]], th_u[q], th_v[q]);
    }
    const ImageRef& im = th_ref[th_image[i]];
    const int W = im.W, H = im.H;
    const float* T = static_cast<const float*>(im.data);
    const float u = th_u[i], v = th_v[i];
    const detail::Corners q = detail::corners(T, W, H, u, v);
    float t = q.bilinear();
    if (nearest) {
      const float lo = std::min(std::min(q.t00, q.t10), std::min(q.t01, q.t11));
      const float hi = std::max(std::max(q.t00, q.t10), std::max(q.t01, q.t11));
      if (hi - lo > edge_step) t = q.fu < 0.5f ? (q.fv < 0.5f ? q.t00 : q.t01) : (q.fv < 0.5f ? q.t10 : q.t11);
    }
    bool is_mixed = false;
    if (mixed && t == t) {
      float lo = t, hi = t;
      detail::widenBy3x3(T, W, H, u, v, lo, hi);
      is_mixed = detail::isMixedSample(t, lo, hi, edge_step, band);
    }
    if (is_mixed) {
      flags[i] |= FlagThermalEdge;  // before this only FlagMixedEdge is set: this marks the mixed sample
      glancing_out[i] = th_g[i];
    } else if (t == t) {
      temp_out[i] = t;
      frame_out[i] = im.frame_id;
      glancing_out[i] = th_g[i];
      flags[i] |= FlagTemperature;
    }
  }
  cnt = kernels->withView(rgb_image, m, list);
  for (size_t k = 0; k < cnt; ++k) {
    const size_t i = list[k];
    if (k + kAhead < cnt) {
      const size_t q = list[k + kAhead];
      prefetchPixel<3>(rgb_ref[rgb_image[q]], rgb_u[q], rgb_v[q]);
    }
    const ImageRef& im = rgb_ref[rgb_image[i]];
    const int W = im.W, H = im.H;
    const uint8_t* I = static_cast<const uint8_t*>(im.data);
    const float u = rgb_u[i], v = rgb_v[i];
    const float uf = std::floor(u), vf = std::floor(v), fu = u - uf, fv = v - vf;
    const int u0 = std::max(0, int(uf)), v0 = std::max(0, int(vf));
    const int u1 = std::min(W - 1, int(uf) + 1), v1 = std::min(H - 1, int(vf) + 1);
    const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
    const uint8_t *a00 = I + 3 * (v0 * W + u0), *a10 = I + 3 * (v0 * W + u1), *a01 = I + 3 * (v1 * W + u0),
                  *a11 = I + 3 * (v1 * W + u1);
    for (int ch = 0; ch < 3; ++ch) {
      const float val = w00 * a00[ch] + w10 * a10[ch] + w01 * a01[ch] + w11 * a11[ch];
      rgb_out[3 * i + (2 - ch)] = uint8_t(std::min(255.0f, val + 0.5f));
    }
    flags[i] |= FlagRgb;
  }
  // The flags that explain a missing temperature or colour, branch-free.
  FlagCounts c;
  kernels->explainFlags(m, st, min_g, flags, glancing_out, c);
  stats.with_rgb += size_t(c.rgb);
  stats.with_temperature += size_t(c.temperature);
  stats.occluded += size_t(c.occluded);
  stats.glancing += size_t(c.glancing);
  stats.too_far += size_t(c.too_far);
  stats.thermal_edge += size_t(c.edge);
}

}  // namespace rc::fusion
