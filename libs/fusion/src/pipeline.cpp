#include <rc/fusion/pipeline.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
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
  for (int l = 0; l < L; ++l) {
    const float* r = r0.data() + size_t(l) * B;
    for (int b = 0; b < B; ++b) {
      sum[b] = r[b];
      cnt[b] = 1;
      jump[b] = float(cfg.max_jump_m + cfg.max_jump_rel * r[b]);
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
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i];
    if (g < 0 || g >= L * B || !edge[size_t(g)]) continue;
    const int l = g / B, b = g % B;
    const float r = s.ranges_m[size_t(g)], in = s.intensities[size_t(g)];
    if (!ok(r)) continue;
    const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
    // The reference: the median (element n/2 in order) of the same-surface neighbours'
    // intensities. in < ratio * median holds exactly when at least n - n/2 of them have
    // in < ratio * x (x -> ratio * x is monotone), so the median itself is only needed where a
    // neighbour's intensity is NaN (no order).
    ref.clear();
    size_t above = 0;
    bool nan = false;
    const float ratio = float(cfg.ratio);
    for (int dl = -cfg.half_lines; dl <= cfg.half_lines; ++dl)
      for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
        const int ll = l + dl, bb = b + db;
        if ((dl == 0 && db == 0) || ll < 0 || ll >= L || bb < 0 || bb >= B) continue;
        const float rn = s.ranges_m[size_t(ll) * B + bb];
        if (ok(rn) && std::fabs(rn - r) <= jump) {
          const float x = s.intensities[size_t(ll) * B + bb];
          ref.push_back(x);
          above += in < ratio * x;
          nan |= x != x;
        }
      }
    if (ref.size() < 3) continue;
    if (nan) {
      std::nth_element(ref.begin(), ref.begin() + long(ref.size() / 2), ref.end());
      if (!(in < ratio * ref[ref.size() / 2])) continue;
    } else if (above < ref.size() - ref.size() / 2) {
      continue;
    }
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

FusedCloud fuseChunked(Fuser& fuser, const SweepData& sweep, const PoseBuffer& poses,
                           const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                           const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot,
                           FusionStats* stats) {
  // (The sweep and cfg are checked by the overload below.)
  // Chunks binarise nothing (the threshold is the whole sweep's): an unreachable fixed threshold.
  const FusionConfig saved = fuser.config();
  FusionConfig c = saved;
  c.hot_threshold_c = 1e30f;
  fuser.setConfig(c);
  FusedCloud out;
  try {
    out = fuseChunked(
        [&fuser, &poses](const SweepData& s, const std::vector<const RgbImage*>& r,
                         const std::vector<const ThermalImage*>& t, FusedCloud& part, FusionStats& st) {
          fuser.fuse(s, poses, r, t, part);
          st = fuser.lastStats();
        },
        sweep, poses, rgb, thermal, cfg, hot_threshold_c, hot, stats);
  } catch (...) {
    fuser.setConfig(saved);
    throw;
  }
  fuser.setConfig(saved);
  if (stats && saved.echo_mixed_rule == EchoMixedRule::Off) stats->mixed_by_echo = 0;
  return out;
}

FusedCloud fuseChunked(const FuseFunction& fuse, const SweepData& sweep, const PoseBuffer& poses,
                       const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                       const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot,
                       FusionStats* stats) {
  sweep.validate();
  if (!(cfg.chunk_s >= 0) || !(cfg.context_s >= 0) || !(cfg.image_margin_s >= 0))
    throw InvalidInput("chunking: chunk_s, context_s and image_margin_s must be >= 0");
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
      // One chunk's sub-sweep and fused part, their memory reused from chunk to chunk.
      SweepData sub;
      FusedCloud part;
      std::vector<const RgbImage*> r;
      std::vector<const ThermalImage*> t;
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
        fuse(sub, r, t, part, ps);
        total.beams += size_t(i1 - i0) * B;
        total.rgb_images += r.size();
        total.thermal_images += t.size();
        total.rgb_images_used = std::max(total.rgb_images_used, ps.rgb_images_used);
        total.thermal_images_used = std::max(total.thermal_images_used, ps.thermal_images_used);
        total.projections += ps.projections;
        total.seconds_geometry += ps.seconds_geometry;
        total.seconds_images += ps.seconds_images;
        total.seconds_total += ps.seconds_total;
        // The chunk's own lines (not its context), in runs of consecutive points.
        const int32_t g_lo = int32_t(i0 - j0) * B, g_hi = int32_t(i1 - j0) * B;
        for (size_t p = 0; p < part.size();) {
          if (part.grid_index[p] < g_lo || part.grid_index[p] >= g_hi) {
            ++p;
            continue;
          }
          size_t q = p + 1;
          while (q < part.size() && part.grid_index[q] >= g_lo && part.grid_index[q] < g_hi) ++q;
          appendPoints(out, part, p, q, int32_t(j0) * B);
          p = q;
        }
        if (first) {
          out.T_world_robot_start = part.T_world_robot_start;
          first = false;
        }
        out.T_world_robot_end = part.T_world_robot_end;
        i0 = i1;
      }
      out.start_us = sweep.startUs();
      out.end_us = sweep.endUs();
      if (auto a = poses.at(out.start_us)) out.T_world_robot_start = *a;
      if (auto b = poses.at(out.end_us)) out.T_world_robot_end = *b;
    }
  }
  out.hot_threshold_c = NAN;
  for (auto& f : out.flags) f = uint8_t(f & ~FlagHot);
  try {
    binarise(out, hot_threshold_c, hot);
  } catch (const InvalidInput&) {
    // Too few temperatures for the automatic threshold: no point is hot.
  }
  total.points = out.size();
  total.mixed_by_echo = 0;
  // Points on a beam with a second echo (flagged mixed unless the fuser's EchoMixedRule is Off:
  // the Fuser overload then zeroes the count).
  const bool echoes = !sweep.echo_counts.empty();
  for (size_t i = 0; i < out.size(); ++i) {
    const uint8_t f = out.flags[i];
    total.mixed += (f & FlagMixedEdge) != 0;
    if (echoes && out.grid_index[i] >= 0)
      total.mixed_by_echo += sweep.echo_counts[size_t(out.grid_index[i])] >= 2;
    total.with_rgb += (f & FlagRgb) != 0;
    total.with_temperature += (f & FlagTemperature) != 0;
    total.occluded += (f & FlagOccluded) != 0;
    total.glancing += (f & FlagGlancing) != 0;
    total.too_far += (f & FlagTooFar) != 0;
    total.thermal_edge += (f & FlagThermalEdge) != 0;
  }
  if (stats) *stats = total;
  return out;
}

}  // namespace rc::fusion
