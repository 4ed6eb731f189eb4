#include <rc/fusion/pipeline.hpp>

#include <algorithm>
#include <cmath>

namespace rc::fusion {

void smoothRanges(SweepData& s, const SmoothConfig& cfg) {
  if (!cfg.enabled || s.lines <= 0 || s.beams <= 0) return;
  if (cfg.half_beams < 0 || cfg.half_lines < 0 || !(cfg.max_jump_m > 0) || !(cfg.max_jump_rel >= 0))
    throw InvalidInput("smoothing: half widths must be >= 0 and max_jump_m > 0");
  const int L = s.lines, B = s.beams;
  const std::vector<float> r0 = s.ranges_m;
  auto ok = [](float r) { return std::isfinite(r) && r > 0; };
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const float r = r0[size_t(l) * B + b];
      if (!ok(r)) continue;
      const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
      double sum = r;
      int n = 1;
      for (int dl = 0; dl <= cfg.half_lines; ++dl)
        for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
          // Each symmetric pair once: (dl, db) with dl > 0, or dl == 0 and db > 0.
          if (dl == 0 && db <= 0) continue;
          const int la = l + dl, ba = b + db, lb = l - dl, bb = b - db;
          if (la >= L || lb < 0 || ba < 0 || ba >= B || bb < 0 || bb >= B) continue;
          const float ra = r0[size_t(la) * B + ba], rb = r0[size_t(lb) * B + bb];
          if (!ok(ra) || !ok(rb) || std::fabs(ra - r) > jump || std::fabs(rb - r) > jump) continue;
          sum += double(ra) + rb;
          n += 2;
        }
      s.ranges_m[size_t(l) * B + b] = float(sum / n);
    }
}

size_t flagPartialFootprints(FusedCloud& c, const SweepData& s, const FootprintConfig& cfg) {
  if (!cfg.enabled || s.lines <= 0 || s.beams <= 0 || s.intensities.size() != s.ranges_m.size()) return 0;
  const int L = s.lines, B = s.beams;
  auto ok = [](float r) { return std::isfinite(r) && r > 0; };
  size_t flagged = 0;
  std::vector<float> ref;
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i];
    if (g < 0 || g >= L * B) continue;
    const int l = g / B, b = g % B;
    const float r = s.ranges_m[size_t(g)], in = s.intensities[size_t(g)];
    if (!ok(r)) continue;
    const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
    // Next to a depth edge?
    bool edge = false;
    const int n4[4][2] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
    for (const auto& d : n4) {
      const int ll = l + d[0], bb = b + d[1];
      if (ll < 0 || ll >= L || bb < 0 || bb >= B) continue;
      const float rn = s.ranges_m[size_t(ll) * B + bb];
      if (!ok(rn) || std::fabs(rn - r) > jump) edge = true;
    }
    if (!edge) continue;
    ref.clear();
    for (int dl = -cfg.half_lines; dl <= cfg.half_lines; ++dl)
      for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
        const int ll = l + dl, bb = b + db;
        if ((dl == 0 && db == 0) || ll < 0 || ll >= L || bb < 0 || bb >= B) continue;
        const float rn = s.ranges_m[size_t(ll) * B + bb];
        if (ok(rn) && std::fabs(rn - r) <= jump) ref.push_back(s.intensities[size_t(ll) * B + bb]);
      }
    if (ref.size() < 3) continue;
    std::nth_element(ref.begin(), ref.begin() + long(ref.size() / 2), ref.end());
    const float med = ref[ref.size() / 2];
    if (!(in < float(cfg.ratio) * med)) continue;
    c.flags[i] = uint8_t((c.flags[i] | FlagMixedEdge) & ~(FlagTemperature | FlagRgb | FlagHot));
    c.temperature_c[i] = NAN;
    c.thermal_frame_ids[i] = -1;
    for (int k = 0; k < 3; ++k) c.rgb[3 * i + k] = 0;
    ++flagged;
  }
  return flagged;
}

namespace {

void appendPoint(FusedCloud& out, const FusedCloud& c, size_t i, int32_t grid) {
  for (int k = 0; k < 3; ++k) {
    out.xyz_world.push_back(c.xyz_world[3 * i + k]);
    out.xyz_sensor.push_back(c.xyz_sensor[3 * i + k]);
    out.rgb.push_back(c.rgb[3 * i + k]);
  }
  out.temperature_c.push_back(c.temperature_c[i]);
  out.intensity.push_back(c.intensity[i]);
  out.glancing_rad.push_back(c.glancing_rad[i]);
  out.stamps_us.push_back(c.stamps_us[i]);
  out.flags.push_back(c.flags[i]);
  out.thermal_frame_ids.push_back(c.thermal_frame_ids[i]);
  out.grid_index.push_back(grid);
}

}  // namespace

FusedCloud fuseChunked(Fuser& fuser, const SweepData& sweep, const PoseBuffer& poses,
                           const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                           const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot,
                           FusionStats* stats) {
  sweep.validate();
  if (!(cfg.chunk_s >= 0) || !(cfg.context_s >= 0) || !(cfg.image_margin_s >= 0))
    throw InvalidInput("chunking: chunk_s, context_s and image_margin_s must be >= 0");
  // Chunks binarise nothing (the threshold is the whole sweep's): an unreachable fixed threshold.
  const FusionConfig saved = fuser.config();
  FusionConfig c = saved;
  c.hot_threshold_c = 1e30f;
  fuser.setConfig(c);
  FusedCloud out;
  FusionStats total;
  const int L = sweep.lines, B = sweep.beams;
  const auto& st = sweep.line_stamps_us;
  const int64_t line_span = int64_t(std::llround(sweep.beam_time_s * 1e6 * (B - 1)));
  try {
    if (cfg.chunk_s <= 0) {
      out = fuser.fuse(sweep, poses, rgb, thermal);
      total = fuser.lastStats();
    } else {
      out.sweep_id = sweep.sweep_id;
      out.lines = L;
      out.beams = B;
      const int64_t chunk_us = std::max<int64_t>(1, std::llround(cfg.chunk_s * 1e6));
      const int64_t ctx_us = std::llround(cfg.context_s * 1e6), margin_us = std::llround(cfg.image_margin_s * 1e6);
      bool first = true;
      for (int i0 = 0; i0 < L;) {
        int i1 = i0 + 1;
        while (i1 < L && st[i1] < st[i0] + chunk_us) ++i1;
        int j0 = i0, j1 = i1;
        while (j0 > 0 && st[j0 - 1] >= st[i0] - ctx_us) --j0;
        while (j1 < L && st[j1] <= st[i1 - 1] + ctx_us) ++j1;
        SweepData sub;
        sub.sweep_id = sweep.sweep_id;
        sub.lines = j1 - j0;
        sub.beams = B;
        sub.beam_time_s = sweep.beam_time_s;
        sub.angle_min_rad = sweep.angle_min_rad;
        sub.angle_step_rad = sweep.angle_step_rad;
        sub.line_stamps_us.assign(st.begin() + j0, st.begin() + j1);
        auto slice = [&](const std::vector<float>& v) {
          return v.empty() ? std::vector<float>{}
                           : std::vector<float>(v.begin() + long(j0) * B, v.begin() + long(j1) * B);
        };
        sub.ranges_m = slice(sweep.ranges_m);
        sub.intensities = slice(sweep.intensities);
        sub.joint_rad = slice(sweep.joint_rad);
        if (!sweep.echo_counts.empty())
          sub.echo_counts.assign(sweep.echo_counts.begin() + long(j0) * B, sweep.echo_counts.begin() + long(j1) * B);
        const int64_t t0 = st[i0] - margin_us, t1 = st[i1 - 1] + line_span + margin_us;
        std::vector<const RgbImage*> r;
        std::vector<const ThermalImage*> t;
        for (auto* im : rgb)
          if (im->stamp_us >= t0 && im->stamp_us <= t1) r.push_back(im);
        for (auto* im : thermal)
          if (im->stamp_us >= t0 && im->stamp_us <= t1) t.push_back(im);
        const FusedCloud part = fuser.fuse(sub, poses, r, t);
        const auto& ps = fuser.lastStats();
        total.beams += size_t(i1 - i0) * B;
        total.rgb_images += r.size();
        total.thermal_images += t.size();
        total.rgb_images_used = std::max(total.rgb_images_used, ps.rgb_images_used);
        total.thermal_images_used = std::max(total.thermal_images_used, ps.thermal_images_used);
        total.projections += ps.projections;
        total.seconds_geometry += ps.seconds_geometry;
        total.seconds_images += ps.seconds_images;
        total.seconds_total += ps.seconds_total;
        for (size_t p = 0; p < part.size(); ++p) {
          const int g = part.grid_index[p];
          const int l = j0 + g / B;
          if (l < i0 || l >= i1) continue;
          appendPoint(out, part, p, int32_t(l * B + g % B));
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
  } catch (...) {
    fuser.setConfig(saved);
    throw;
  }
  fuser.setConfig(saved);
  out.hot_threshold_c = NAN;
  for (auto& f : out.flags) f = uint8_t(f & ~FlagHot);
  try {
    binarise(out, hot_threshold_c, hot);
  } catch (const InvalidInput&) {
    // Too few temperatures for the automatic threshold: no point is hot.
  }
  total.points = out.size();
  total.mixed_by_echo = 0;
  const bool echoes = !sweep.echo_counts.empty() && saved.echo_mixed_rule != EchoMixedRule::Off;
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
