#include <rc/fusion/pipeline.hpp>

#include "fuser_kernels.hpp"
#include "pipeline_detail.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

// Not under ThreadSanitizer (its resolver would run before libtsan is initialised: see fuser_kernels.cpp).
#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define RC_PIPELINE_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define RC_PIPELINE_CLONES
#endif

namespace rc::fusion {

namespace {

// One symmetric pair (the beams at +db on line A and -db on line B) added to the sums of beams
// [b0, b1) of a line: branch-free (masks, no selects of floats) so that GCC vectorises it, and
// cloned for AVX-512, AVX2 and baseline x86-64 as the fuser's kernels (fuser_kernels.cpp).
RC_PIPELINE_CLONES void addPair(
    const float* __restrict ra, const float* __restrict rb, const float* __restrict r,
    const float* __restrict jump, double* __restrict sum, int* __restrict cnt, int b0, int b1) {
  for (int b = b0; b < b1; ++b) {
    const float x = ra[b], y = rb[b], c = r[b], j = jump[b];
    const bool ok = (x > 0) & (x < INFINITY) & (y > 0) & (y < INFINITY) & (std::fabs(x - c) <= j) &
                    (std::fabs(y - c) <= j);
    const double add = double(x) + double(y);
    uint64_t bits;
    std::memcpy(&bits, &add, sizeof bits);
    bits &= uint64_t(0) - uint64_t(ok);  // +0.0 where the pair is left out
    double masked;
    std::memcpy(&masked, &bits, sizeof masked);
    sum[b] += masked;
    cnt[b] += int(ok) << 1;
  }
}

// Marks the beams of one line next to a depth edge: a 4-neighbour (on this line, the line before
// `up` or after `down`, either may be null) without a return or farther than the jump limit.
// Branch-free over the beams, so that it vectorises.
inline bool badNeighbour(float rn, float c, float jump) {
  return !((rn > 0) & (rn < INFINITY)) | (std::fabs(rn - c) > jump);
}

// Beams [b0, b1) of a line whose four neighbours are all inside the grid (branch-free).
RC_PIPELINE_CLONES void edgeInterior(const float* __restrict r, const float* __restrict up,
                                     const float* __restrict down, int b0, int b1, double max_jump_m,
                                     double max_jump_rel, uint8_t* __restrict edge) {
  for (int b = b0; b < b1; ++b) {
    const float c = r[b];
    const float jump = float(max_jump_m + max_jump_rel * c);
    edge[b] = uint8_t(badNeighbour(r[b + 1], c, jump) | badNeighbour(r[b - 1], c, jump) |
                      badNeighbour(up[b], c, jump) | badNeighbour(down[b], c, jump));
  }
}

void edgeLine(const float* r, const float* up, const float* down, int B, double max_jump_m, double max_jump_rel,
              uint8_t* edge) {
  auto one = [&](int b) {
    const float c = r[b];
    const float jump = float(max_jump_m + max_jump_rel * c);
    bool e = false;
    if (b + 1 < B) e |= badNeighbour(r[b + 1], c, jump);
    if (b > 0) e |= badNeighbour(r[b - 1], c, jump);
    if (up) e |= badNeighbour(up[b], c, jump);
    if (down) e |= badNeighbour(down[b], c, jump);
    edge[b] = uint8_t(e);
  };
  if (B < 3 || !up || !down) {
    for (int b = 0; b < B; ++b) one(b);
    return;
  }
  one(0);
  edgeInterior(r, up, down, 1, B - 1, max_jump_m, max_jump_rel, edge);
  one(B - 1);
}

}  // namespace

void smoothRanges(SweepData& s, const SmoothConfig& cfg) {
  if (!cfg.enabled || s.lines <= 0 || s.beams <= 0) return;
  if (cfg.half_beams < 0 || cfg.half_lines < 0 || !(cfg.max_jump_m > 0) || !(cfg.max_jump_rel >= 0))
    throw InvalidInput("smoothing: half widths must be >= 0 and max_jump_m > 0");
  const int L = s.lines, B = s.beams;
  const std::vector<float> r0 = s.ranges_m;
  // Line by line, each symmetric pair (dl, db) over the whole line at once (loops that vectorise
  // across beams). Every beam adds its pairs in the same order as one beam at a time would (dl
  // outer, db inner; a pair left out adds +0.0, which leaves the positive sum as it is), so the
  // result is bit for bit that of the per-beam loop.
  std::vector<double> sum(static_cast<size_t>(B));
  std::vector<int> cnt(static_cast<size_t>(B));
  std::vector<float> jump(static_cast<size_t>(B));
  // The AVX-512 kernel (fuser_kernels_avx512.cpp) takes a line's pairs as a list, in the order
  // below, and keeps their sums in registers.
  [[maybe_unused]] const bool avx512 = avx512KernelsAvailable();
  std::vector<const float*> pa, pb;
  std::vector<int> pd;
  for (int l = 0; l < L; ++l) {
    const float* r = r0.data() + size_t(l) * B;
    for (int b = 0; b < B; ++b) jump[b] = float(cfg.max_jump_m + cfg.max_jump_rel * r[b]);
#if defined(__x86_64__)
    if (avx512) {
      pa.clear(), pb.clear(), pd.clear();
      for (int dl = 0; dl <= cfg.half_lines; ++dl) {
        if (l + dl >= L || l - dl < 0) continue;
        for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
          if (dl == 0 && db <= 0) continue;
          pa.push_back(r0.data() + size_t(l + dl) * B);
          pb.push_back(r0.data() + size_t(l - dl) * B);
          pd.push_back(db);
        }
      }
      detail::avx512::smoothLine(r, B, pa.data(), pb.data(), pd.data(), int(pd.size()), jump.data(),
                                 s.ranges_m.data() + size_t(l) * B);
      continue;
    }
#endif
    for (int b = 0; b < B; ++b) {
      sum[b] = r[b];
      cnt[b] = 1;
    }
    for (int dl = 0; dl <= cfg.half_lines; ++dl) {
      if (l + dl >= L || l - dl < 0) continue;
      const float* ra_line = r0.data() + size_t(l + dl) * B;
      const float* rb_line = r0.data() + size_t(l - dl) * B;
      for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
        // Each symmetric pair once: (dl, db) with dl > 0, or dl == 0 and db > 0.
        if (dl == 0 && db <= 0) continue;
        const int ad = db < 0 ? -db : db;
        if (ad >= B) continue;
        // Beams b with b + db and b - db inside the line.
        addPair(ra_line + db, rb_line - db, r, jump.data(), sum.data(), cnt.data(), ad, B - ad);
      }
    }
    float* out = s.ranges_m.data() + size_t(l) * B;
    for (int b = 0; b < B; ++b)
      if (r[b] > 0 && r[b] < INFINITY) out[b] = float(sum[b] / cnt[b]);
  }
}

size_t flagPartialFootprints(FusedCloud& c, const SweepData& s, const FootprintConfig& cfg) {
  return detail::flagPartialFootprints(c, s, cfg, nullptr);
}

void detail::binariseSweep(FusedCloud& out, float hot_threshold_c, const HotThresholdConfig& hot) {
  try {
    binarise(out, hot_threshold_c, hot);
  } catch (const InvalidInput&) {
    // Too few temperatures for the automatic threshold: no point is hot.
  }
}

size_t detail::flagPartialFootprints(FusedCloud& c, const SweepData& s, const FootprintConfig& cfg,
                                     std::vector<std::pair<size_t, float>>* stripped) {
  if (!cfg.enabled || s.lines <= 0 || s.beams <= 0 || s.intensities.size() != s.ranges_m.size()) return 0;
  const int L = s.lines, B = s.beams;
  auto ok = [](float r) { return std::isfinite(r) && r > 0; };
  size_t flagged = 0;
  std::vector<float> ref;
  // Next to a depth edge? (every beam of the grid at once)
  std::vector<uint8_t> edge(size_t(L) * B);
  for (int l = 0; l < L; ++l) {
    const float* row = s.ranges_m.data() + size_t(l) * B;
    edgeLine(row, l > 0 ? row - B : nullptr, l + 1 < L ? row + B : nullptr, B, cfg.max_jump_m, cfg.max_jump_rel,
             edge.data() + size_t(l) * B);
  }
  const float* __restrict R = s.ranges_m.data();
  const float* __restrict I = s.intensities.data();
  const float ratio = float(cfg.ratio);
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i];
    if (g < 0 || g >= L * B || !edge[size_t(g)]) continue;
    const int l = g / B, b = g % B;
    const float r = R[size_t(g)], in = I[size_t(g)];
    if (!ok(r)) continue;
    const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
    // The reference: the median (element n/2 in order) of the same-surface neighbours'
    // intensities. in < ratio * median holds exactly when at least n - n/2 of them have
    // in < ratio * x (x -> ratio * x is monotone), so the median itself is only needed where a
    // neighbour's intensity is NaN (no order). Same surface: 0 < rn < inf and |rn - r| <= jump
    // (false for a NaN rn), counted without branches.
    const int l0 = std::max(0, l - cfg.half_lines), l1 = std::min(L - 1, l + cfg.half_lines);
    const int b0 = std::max(0, b - cfg.half_beams), b1 = std::min(B - 1, b + cfg.half_beams);
    uint32_t n = 0, above = 0, nan = 0;
    for (int ll = l0; ll <= l1; ++ll) {
      const float* rr = R + size_t(ll) * B;
      const float* ir = I + size_t(ll) * B;
      for (int bb = b0; bb <= b1; ++bb) {
        const float rn = rr[bb], x = ir[bb];
        const uint32_t same =
            uint32_t((rn > 0) & (rn < INFINITY) & (std::fabs(rn - r) <= jump)) & uint32_t((ll != l) | (bb != b));
        n += same;
        above += same & uint32_t(in < ratio * x);
        nan |= same & uint32_t(x != x);
      }
    }
    if (n < 3) continue;
    if (nan) {
      ref.clear();
      for (int ll = l0; ll <= l1; ++ll)
        for (int bb = b0; bb <= b1; ++bb) {
          if (ll == l && bb == b) continue;
          const float rn = R[size_t(ll) * B + bb];
          if (ok(rn) && std::fabs(rn - r) <= jump) ref.push_back(I[size_t(ll) * B + bb]);
        }
      std::nth_element(ref.begin(), ref.begin() + long(ref.size() / 2), ref.end());
      if (!(in < ratio * ref[ref.size() / 2])) continue;
    } else if (above < n - n / 2) {
      continue;
    }
    if (stripped && (c.flags[i] & FlagTemperature)) stripped->emplace_back(i, c.temperature_c[i]);
    c.flags[i] = uint8_t((c.flags[i] | FlagMixedEdge) & ~(FlagTemperature | FlagRgb | FlagHot));
    c.temperature_c[i] = NAN;
    c.thermal_frame_ids[i] = -1;
    for (int k = 0; k < 3; ++k) c.rgb[3 * i + k] = 0;
    ++flagged;
  }
  return flagged;
}

namespace {

// Appends points [p0, p1) of `c` to `out`, their grid indices moved by grid_offset.
void appendPoints(FusedCloud& out, const FusedCloud& c, size_t p0, size_t p1, int32_t grid_offset) {
  if (p1 <= p0) return;
  auto add = [&](auto& dst, const auto& src, size_t k) { dst.insert(dst.end(), src.begin() + long(k * p0), src.begin() + long(k * p1)); };
  add(out.xyz_world, c.xyz_world, 3);
  add(out.xyz_sensor, c.xyz_sensor, 3);
  add(out.rgb, c.rgb, 3);
  add(out.temperature_c, c.temperature_c, 1);
  add(out.intensity, c.intensity, 1);
  add(out.glancing_rad, c.glancing_rad, 1);
  add(out.stamps_us, c.stamps_us, 1);
  add(out.flags, c.flags, 1);
  add(out.thermal_frame_ids, c.thermal_frame_ids, 1);
  const size_t g0 = out.grid_index.size();
  add(out.grid_index, c.grid_index, 1);
  for (size_t k = g0; k < out.grid_index.size(); ++k) out.grid_index[k] += grid_offset;
}

}  // namespace

namespace {

// The chunked fusion with `fuse` (the sweep at once: chunk_s 0), `chunk` (one chunk's sub-sweep:
// appends the points of its lines [first_line, end_line) to the joined cloud, their grid indices
// moved by grid_offset, and gives its stats and start/end poses) and `fallback` (right after
// `chunk`, the thermal fallback with the farther frames: the points `chunk` appended from
// `appended` on without FlagTemperature or FlagMixedEdge take the temperature, frame and thermal
// flags a fusion of the same sub-sweep with those frames alone gives them, where it gives one).
template <class Whole, class Chunk, class Fallback>
FusedCloud chunkedWith(const Whole& fuse, const Chunk& chunk, const Fallback& fallback, const SweepData& sweep,
                       const PoseBuffer& poses,
                       const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                       const ChunkConfig& cfg, FusionStats* stats) {
  sweep.validate();
  if (!(cfg.chunk_s >= 0) || !(cfg.context_s >= 0) || !(cfg.image_margin_s >= 0) ||
      !(cfg.thermal_fallback_margin_s >= 0))
    throw InvalidInput("chunking: chunk_s, context_s, image_margin_s and thermal_fallback_margin_s must be >= 0");
  if (!(cfg.still_translation_m >= 0) || !(cfg.still_rotation_rad >= 0))
    throw InvalidInput("chunking: still_translation_m and still_rotation_rad must be >= 0");
  FusedCloud out;
  FusionStats total;
  const int L = sweep.lines, B = sweep.beams;
  const auto& st = sweep.line_stamps_us;
  const int64_t line_span = int64_t(std::llround(sweep.beam_time_s * 1e6 * (B - 1)));
  {
    if (cfg.chunk_s <= 0) {
      fuse(sweep, rgb, thermal, out, total);
    } else {
      out.sweep_id = sweep.sweep_id;
      out.lines = L;
      out.beams = B;
      const int64_t chunk_us = std::max<int64_t>(1, std::llround(cfg.chunk_s * 1e6));
      const int64_t ctx_us = std::llround(cfg.context_s * 1e6), margin_us = std::llround(cfg.image_margin_s * 1e6);
      const bool still_rule = cfg.still_translation_m > 0 && cfg.still_rotation_rad > 0;
      bool first = true;
      Isometry3d T_first = Isometry3d::Identity(), T_last = Isometry3d::Identity();
      // One chunk's sub-sweep, its memory reused from chunk to chunk.
      SweepData sub;
      std::vector<const RgbImage*> r;
      std::vector<const ThermalImage*> t, t_far;
      const size_t n_max = sweep.ranges_m.size();
      out.xyz_world.reserve(3 * n_max), out.xyz_sensor.reserve(3 * n_max), out.rgb.reserve(3 * n_max);
      out.temperature_c.reserve(n_max), out.intensity.reserve(n_max), out.glancing_rad.reserve(n_max);
      out.stamps_us.reserve(n_max), out.flags.reserve(n_max), out.thermal_frame_ids.reserve(n_max);
      out.grid_index.reserve(n_max);
      for (int i0 = 0; i0 < L;) {
        int i1 = i0 + 1;
        while (i1 < L && st[i1] < st[i0] + chunk_us) ++i1;
        // Standing still since the chunk's first line (the odometry's poses): grow the chunk while
        // the robot stays within the bounds (ChunkConfig::still_*).
        if (still_rule && i1 < L) {
          if (const auto p0 = poses.at(st[i0])) {
            auto still = [&](int line) {
              const auto p = poses.at(st[line] + line_span);
              if (!p) return false;
              const Eigen::Isometry3d d = p0->inverse() * *p;
              return d.translation().norm() <= cfg.still_translation_m &&
                     Eigen::AngleAxisd(d.linear()).angle() <= cfg.still_rotation_rad;
            };
            if (still(i1 - 1))
              while (i1 < L && still(i1)) ++i1;
          }
        }
        int j0 = i0, j1 = i1;
        while (j0 > 0 && st[j0 - 1] >= st[i0] - ctx_us) --j0;
        while (j1 < L && st[j1] <= st[i1 - 1] + ctx_us) ++j1;
        sub.sweep_id = sweep.sweep_id;
        sub.lines = j1 - j0;
        sub.beams = B;
        sub.beam_time_s = sweep.beam_time_s;
        sub.angle_min_rad = sweep.angle_min_rad;
        sub.angle_step_rad = sweep.angle_step_rad;
        sub.line_stamps_us.assign(st.begin() + j0, st.begin() + j1);
        auto slice = [&](const std::vector<float>& v, std::vector<float>& dst) {
          if (v.empty())
            dst.clear();
          else
            dst.assign(v.begin() + long(j0) * B, v.begin() + long(j1) * B);
        };
        slice(sweep.ranges_m, sub.ranges_m);
        slice(sweep.intensities, sub.intensities);
        slice(sweep.joint_rad, sub.joint_rad);
        if (sweep.echo_counts.empty())
          sub.echo_counts.clear();
        else
          sub.echo_counts.assign(sweep.echo_counts.begin() + long(j0) * B, sweep.echo_counts.begin() + long(j1) * B);
        const int64_t t0 = st[i0] - margin_us, t1 = st[i1 - 1] + line_span + margin_us;
        r.clear();
        t.clear();
        for (auto* im : rgb)
          if (im->stamp_us >= t0 && im->stamp_us <= t1) r.push_back(im);
        for (auto* im : thermal)
          if (im->stamp_us >= t0 && im->stamp_us <= t1) t.push_back(im);
        FusionStats ps;
        Isometry3d T_s, T_e;
        const size_t appended = out.size();
        chunk(sub, r, t, i0 - j0, i1 - j0, int32_t(j0) * B, out, ps, T_s, T_e);
        if (cfg.thermal_fallback_margin_s > cfg.image_margin_s) {
          // The chunk's own points without a temperature (just appended to out), from the
          // farther thermal frames: a second fusion of the chunk with those frames only.
          bool need = false;
          for (size_t p = appended; p < out.size() && !need; ++p)
            need = !(out.flags[p] & (FlagTemperature | FlagMixedEdge));
          const int64_t fb_us = std::llround(cfg.thermal_fallback_margin_s * 1e6);
          const int64_t f0 = st[i0] - fb_us, f1 = st[i1 - 1] + line_span + fb_us;
          t_far.clear();
          if (need)
            for (auto* im : thermal)
              if (im->stamp_us >= f0 && im->stamp_us <= f1 && (im->stamp_us < t0 || im->stamp_us > t1))
                t_far.push_back(im);
          if (!t_far.empty()) {
            FusionStats ps2;
            fallback(sub, t_far, i0 - j0, i1 - j0, int32_t(j0) * B, appended, out, ps2);
            total.thermal_images += t_far.size();
            total.projections += ps2.projections;
            total.seconds_images += ps2.seconds_images;
            total.seconds_total += ps2.seconds_total;
          }
        }
        total.beams += size_t(i1 - i0) * B;
        total.rgb_images += r.size();
        total.thermal_images += t.size();
        total.rgb_images_used = std::max(total.rgb_images_used, ps.rgb_images_used);
        total.thermal_images_used = std::max(total.thermal_images_used, ps.thermal_images_used);
        total.projections += ps.projections;
        total.seconds_geometry += ps.seconds_geometry;
        total.seconds_images += ps.seconds_images;
        total.seconds_total += ps.seconds_total;
        if (first) {
          T_first = T_s;
          first = false;
        }
        T_last = T_e;
        i0 = i1;
      }
      out.sweep_id = sweep.sweep_id;
      out.lines = L;
      out.beams = B;
      out.T_world_robot_start = T_first;
      out.T_world_robot_end = T_last;
      out.start_us = sweep.startUs();
      out.end_us = sweep.endUs();
      if (auto a = poses.at(out.start_us)) out.T_world_robot_start = *a;
      if (auto b = poses.at(out.end_us)) out.T_world_robot_end = *b;
    }
  }
  // Not binarised yet (binariseSweep: fuseChunked does it, fuseSweep after the footprints).
  out.hot_threshold_c = NAN;
  for (auto& f : out.flags) f = uint8_t(f & ~FlagHot);
  total.points = out.size();
  total.mixed_by_echo = 0;
  // Points on a beam with a second echo (flagged mixed unless the fuser's EchoMixedRule is Off:
  // the Fuser overload then zeroes the count).
  if (!sweep.echo_counts.empty())
    for (size_t i = 0; i < out.size(); ++i)
      if (out.grid_index[i] >= 0) total.mixed_by_echo += sweep.echo_counts[size_t(out.grid_index[i])] >= 2;
  // The flag counts in local counters (in `total` they stayed in memory, and the loop scalar).
  {
    const uint8_t* __restrict fl = out.flags.data();
    const size_t n = out.size();
    for (size_t i0 = 0; i0 < n; i0 += size_t(1) << 24) {  // 32-bit counters: blocks of 2^24 points
      const size_t i1 = std::min(n, i0 + (size_t(1) << 24));
      uint32_t m = 0, r = 0, t = 0, o = 0, g = 0, fa = 0, e = 0;
      for (size_t i = i0; i < i1; ++i) {
        const uint32_t f = fl[i];
        m += (f & FlagMixedEdge) != 0;
        r += (f & FlagRgb) != 0;
        t += (f & FlagTemperature) != 0;
        o += (f & FlagOccluded) != 0;
        g += (f & FlagGlancing) != 0;
        fa += (f & FlagTooFar) != 0;
        e += (f & FlagThermalEdge) != 0;
      }
      total.mixed += m, total.with_rgb += r, total.with_temperature += t, total.occluded += o;
      total.glancing += g, total.too_far += fa, total.thermal_edge += e;
    }
  }
  if (stats) *stats = total;
  return out;
}

}  // namespace

FusedCloud fuseChunked(const FuseFunction& fuse, const SweepData& sweep, const PoseBuffer& poses,
                       const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                       const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot,
                       FusionStats* stats) {
  return fuseChunked(fuse, ThermalAgainFunction(), sweep, poses, rgb, thermal, cfg, hot_threshold_c, hot, stats);
}

FusedCloud fuseChunked(const FuseFunction& fuse, const ThermalAgainFunction& again, const SweepData& sweep,
                       const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg, float hot_threshold_c,
                       const HotThresholdConfig& hot, FusionStats* stats) {
  FusedCloud out = detail::fuseChunkedUnbinarised(fuse, again, sweep, poses, rgb, thermal, cfg, stats);
  detail::binariseSweep(out, hot_threshold_c, hot);
  return out;
}

FusedCloud fuseChunked(Fuser& fuser, const SweepData& sweep, const PoseBuffer& poses,
                       const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                       const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot,
                       FusionStats* stats) {
  FusedCloud out = detail::fuseChunkedUnbinarised(fuser, sweep, poses, rgb, thermal, cfg, stats);
  detail::binariseSweep(out, hot_threshold_c, hot);
  return out;
}

FusedCloud detail::fuseChunkedUnbinarised(const FuseFunction& fuse, const ThermalAgainFunction& again,
                                          const SweepData& sweep, const PoseBuffer& poses,
                                          const std::vector<const RgbImage*>& rgb,
                                          const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg,
                                          FusionStats* stats) {
  // One chunk's fused part, its memory reused from chunk to chunk; its own lines (not its
  // context) appended to the joined cloud in runs of consecutive points.
  FusedCloud part, part_far;
  const std::vector<const RgbImage*> no_rgb;
  return chunkedWith(
      fuse,
      [&](const SweepData& s, const std::vector<const RgbImage*>& r, const std::vector<const ThermalImage*>& t,
          int first_line, int end_line, int32_t grid_offset, FusedCloud& out, FusionStats& st, Isometry3d& T_start,
          Isometry3d& T_end) {
        fuse(s, r, t, part, st);
        const int32_t g_lo = int32_t(first_line) * s.beams, g_hi = int32_t(end_line) * s.beams;
        for (size_t p = 0; p < part.size();) {
          if (part.grid_index[p] < g_lo || part.grid_index[p] >= g_hi) {
            ++p;
            continue;
          }
          size_t q = p + 1;
          while (q < part.size() && part.grid_index[q] >= g_lo && part.grid_index[q] < g_hi) ++q;
          appendPoints(out, part, p, q, grid_offset);
          p = q;
        }
        T_start = part.T_world_robot_start;
        T_end = part.T_world_robot_end;
      },
      [&](const SweepData& s, const std::vector<const ThermalImage*>& t_far, int first_line, int end_line,
          int32_t grid_offset, size_t appended, FusedCloud& out, FusionStats& st) {
        // The chunk fused again with the farther frames only (onto the last call's geometry where
        // `again` is given).
        if (again)
          again(t_far, first_line, end_line, part_far, st);
        else
          fuse(s, no_rgb, t_far, part_far, st);
        // The same geometry gives the same points in the same order: walk part_far's points of
        // the chunk's own lines beside the appended ones, matched by grid index.
        constexpr uint8_t kThermal = FlagTemperature | FlagGlancing | FlagTooFar | FlagThermalEdge | FlagOccluded;
        const int32_t c_lo = int32_t(first_line) * s.beams, c_hi = int32_t(end_line) * s.beams;
        size_t q = appended;
        for (size_t p = 0; p < part_far.size() && q < out.size(); ++p) {
          const int32_t g = part_far.grid_index[p];
          if (g < c_lo || g >= c_hi) continue;
          if (out.grid_index[q] != g + grid_offset) break;  // not the same points: leave the rest as they are
          if (!(out.flags[q] & (FlagTemperature | FlagMixedEdge)) && (part_far.flags[p] & FlagTemperature)) {
            out.temperature_c[q] = part_far.temperature_c[p];
            out.thermal_frame_ids[q] = part_far.thermal_frame_ids[p];
            out.flags[q] = uint8_t((out.flags[q] & ~kThermal) | (part_far.flags[p] & kThermal));
          }
          ++q;
        }
      },
      sweep, poses, rgb, thermal, cfg, stats);
}

FusedCloud detail::fuseChunkedUnbinarised(Fuser& fuser, const SweepData& sweep, const PoseBuffer& poses,
                                          const std::vector<const RgbImage*>& rgb,
                                          const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg,
                                          FusionStats* stats) {
  // Chunks binarise nothing (the threshold is the whole sweep's): fuseAppend leaves FlagHot
  // alone, and the whole sweep at once (chunk_s 0) runs with an unreachable fixed threshold.
  const FusionConfig saved = fuser.config();
  FusionConfig c = saved;
  c.hot_threshold_c = 1e30f;
  // The chunks pick their images themselves; the fuser's own margin must not drop the fallback's.
  if (cfg.chunk_s > 0) c.image_time_margin_s = std::max(c.image_time_margin_s, cfg.thermal_fallback_margin_s);
  fuser.setConfig(c);
  FusedCloud out;
  try {
    // Each chunk's points go straight into the joined cloud (Fuser::fuseAppend).
    out = chunkedWith(
        [&](const SweepData& s, const std::vector<const RgbImage*>& r, const std::vector<const ThermalImage*>& t,
            FusedCloud& part, FusionStats& st) {
          fuser.fuse(s, poses, r, t, part);
          st = fuser.lastStats();
        },
        [&](const SweepData& s, const std::vector<const RgbImage*>& r, const std::vector<const ThermalImage*>& t,
            int first_line, int end_line, int32_t grid_offset, FusedCloud& joined, FusionStats& st, Isometry3d& T_start,
            Isometry3d& T_end) {
          fuser.fuseAppend(s, poses, r, t, first_line, end_line, grid_offset, joined);
          st = fuser.lastStats();
          T_start = joined.T_world_robot_start;
          T_end = joined.T_world_robot_end;
        },
        // The fallback's frames onto the geometry fuseAppend just made (Fuser::fuseThermalFallback).
        [&](const SweepData&, const std::vector<const ThermalImage*>& t_far, int, int, int32_t, size_t,
            FusedCloud& joined, FusionStats& st) {
          fuser.fuseThermalFallback(poses, t_far, joined);
          st = fuser.lastStats();
        },
        sweep, poses, rgb, thermal, cfg, stats);
  } catch (...) {
    fuser.setConfig(saved);
    throw;
  }
  fuser.setConfig(saved);
  if (stats && saved.echo_mixed_rule == EchoMixedRule::Off) stats->mixed_by_echo = 0;
  return out;
}

}  // namespace rc::fusion
