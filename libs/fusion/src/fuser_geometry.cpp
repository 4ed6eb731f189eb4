// The fuser's geometry pass: every beam with a return becomes a point, in the robot frame at the
// beam's own stamp and in the world frame through the pose at that stamp; then mixed returns,
// normals, the sweep's angular spacing and the culling spheres. docs/fusion-algorithms.md
// ("Per-point work", steps 1-4) explains the choices.
#include "fuser_impl.hpp"

#include <algorithm>
#include <cmath>

namespace rc::fusion {

using namespace detail;

void Fuser::Impl::beamTable(const SweepData& s) {
  BeamTable& t = beam_table;
  if (t.beams == s.beams && t.angle_min_rad == s.angle_min_rad && t.angle_step_rad == s.angle_step_rad) return;
  const int n = s.beams;
  for (auto* v : {&t.vx, &t.vy, &t.vz, &t.avx, &t.avy, &t.avz, &t.adv}) v->resize(n);
  const Eigen::Matrix3d R = rig.chain.T_joint_laser.linear();
  const Eigen::Vector3d a = rig.chain.axis;
  for (int b = 0; b < n; ++b) {
    const double ang = s.angle_min_rad + b * s.angle_step_rad;
    const Eigen::Vector3d v = R * Eigen::Vector3d(std::cos(ang), std::sin(ang), 0.0);
    const Eigen::Vector3d axv = a.cross(v);
    t.vx[b] = float(v.x());
    t.vy[b] = float(v.y());
    t.vz[b] = float(v.z());
    t.avx[b] = float(axv.x());
    t.avy[b] = float(axv.y());
    t.avz[b] = float(axv.z());
    t.adv[b] = float(a.dot(v));
  }
  t.beams = n;
  t.angle_min_rad = s.angle_min_rad;
  t.angle_step_rad = s.angle_step_rad;
}

size_t Fuser::Impl::returns(const SweepData& s, size_t k0, size_t k1) const {
  // Branch-free, in blocks with 32-bit counts (the loop vectorises).
  const double rmin = rig.range_min_m, rmax = rig.range_max_m;
  const float* __restrict r = s.ranges_m.data();
  size_t n = 0;
  for (size_t a = k0; a < k1; a += size_t(1) << 24) {
    const size_t e = std::min(k1, a + (size_t(1) << 24));
    uint32_t c = 0;
    for (size_t k = a; k < e; ++k) c += uint32_t((double(r[k]) >= rmin) & (double(r[k]) <= rmax) & (r[k] > 0));
    n += c;
  }
  return n;
}

void Fuser::Impl::geometry(const SweepData& s, const PoseBuffer& poses, FusedCloud& out) {
  s.validate();
  out.sweep_id = s.sweep_id;
  out.start_us = out.end_us = 0;
  out.T_world_robot_start = out.T_world_robot_end = Isometry3d::Identity();
  out.hot_threshold_c = kNaN;
  out.lines = s.lines;
  out.beams = s.beams;
  stats = FusionStats{};
  stats.beams = size_t(s.lines) * s.beams;
  if (s.lines == 0) {
    out.resize(ob);
    pts.x.clear();
    pts.normals3.clear();
    pts.nx.clear();
    pts.normals3_ready = true;
    return;
  }
  out.start_us = s.startUs();
  out.end_us = s.endUs();
  const Isometry3d T_start = poses.require(out.start_us);
  if (cfg.motion_compensation && !poses.covers(out.start_us, out.end_us))
    poses.require(out.end_us);  // throws OutOfRange with the range
  out.T_world_robot_start = T_start;
  out.T_world_robot_end = cfg.motion_compensation ? poses.require(out.end_us) : T_start;
  beamTable(s);

  const size_t cells = size_t(s.lines) * s.beams;
  const size_t n = returns(s, 0, cells);
  // Columns the loop below writes fully are only resized (their memory is reused across sweeps);
  // the points go to out from point ob on (fuseAppend; else ob = 0).
  const size_t e = ob + n, e3 = 3 * e;
  out.xyz_world.resize(e3);
  out.xyz_sensor.resize(e3);
  out.stamps_us.resize(e);
  out.intensity.resize(e);
  out.grid_index.resize(e);
  // Written for every point by images() (or set to "no view" by Fuser::geometry).
  out.rgb.resize(e3);
  out.temperature_c.resize(e);
  out.glancing_rad.resize(e);
  out.thermal_frame_ids.resize(e);
  out.flags.resize(e);
  std::fill(out.flags.begin() + long(ob), out.flags.end(), uint8_t(0));
  pts.x.resize(n);
  pts.y.resize(n);
  pts.z.resize(n);
  pts.tf.resize(n);
  for (auto* v : {&grid.x, &grid.y, &grid.z, &grid.r}) v->resize(cells);

  // Robot-from-joint and the joint's fixed offset (T_joint_laser translation) in Rodrigues form:
  // the parts of every segment's BeamArgs that do not change over the sweep.
  const Isometry3d T_robot_joint = rig.T_robot_head * rig.chain.T_head_joint;
  const Eigen::Matrix3d M = T_robot_joint.linear();
  const Eigen::Vector3d a = rig.chain.axis, tl = rig.chain.T_joint_laser.translation();
  const Eigen::Vector3d axt = a.cross(tl);
  const Eigen::Vector3d tr = T_robot_joint.translation();
  BeamArgs joint;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) joint.m[3 * r + c] = float(M(r, c));
    joint.tr[r] = float(tr(r));
    joint.tl[r] = float(tl(r));
    joint.axt[r] = float(axt(r));
    joint.a[r] = float(a(r));
  }
  joint.adt = float(a.dot(tl));

  const double bt_us = s.beam_time_s * 1e6;
  const double rmax = rig.range_max_m + T_robot_joint.translation().norm() + tl.norm();
  // Max rotation per linear segment: the chord of a rotation by th shortens a vector by
  // 1 - cos(th / 2) ~ th^2 / 8 at its middle; keep that below the tolerance at rmax.
  const double max_seg_rad = std::sqrt(8.0 * cfg.pose_tolerance_m / rmax);

  line.cq.resize(s.beams);
  line.sq.resize(s.beams);
  for (auto* v : {&line.rx, &line.ry, &line.rz}) v->resize(s.beams);
  line.beam_offset_us.resize(s.beams);
  for (int b = 0; b < s.beams; ++b) line.beam_offset_us[b] = int64_t(std::llround(b * bt_us));
  size_t p = 0;
  for (int l = 0; l < s.lines; ++l) {
    lineTrig(&s.joint_rad[size_t(l) * s.beams], s.beams);
    lineKnots(s, poses, l, T_start, max_seg_rad, bt_us);
    linePoints(s, l, joint, bt_us);
    p = compactLine(s, l, p, out);
  }
  stats.points = n;
  edgesAndNormals(s, out);
  spacingAndBlocks(s, out);
}

// Joint angle sines and cosines of one line: around the line's middle angle by series (the joint
// moves little within a line), exactly otherwise.
void Fuser::Impl::lineTrig(const float* q, int beams) {
  const double qm = q[beams / 2];
  // Four partial maxima: one would be a chain of dependent maxsd.
  double m4[4] = {0, 0, 0, 0};
  int b = 0;
  for (; b + 4 <= beams; b += 4)
    for (int t = 0; t < 4; ++t) m4[t] = std::max(m4[t], std::fabs(double(q[b + t]) - qm));
  for (; b < beams; ++b) m4[0] = std::max(m4[0], std::fabs(double(q[b]) - qm));
  const double dmax = std::max(std::max(m4[0], m4[1]), std::max(m4[2], m4[3]));
  if (dmax <= 0.2) {
    kernels->jointSeries(q, beams, qm, std::cos(qm), std::sin(qm), line.cq.data(), line.sq.data());
  } else {
    for (int k = 0; k < beams; ++k) {
      line.cq[k] = float(std::cos(double(q[k])));
      line.sq[k] = float(std::sin(double(q[k])));
    }
  }
}

// The segments of line l over which the pose is linear within tolerance: breaks at odometry
// samples (the buffer's translation is piecewise linear between them) and where the rotation over
// a segment would exceed max_seg_rad. line.knots: at least two.
void Fuser::Impl::lineKnots(const SweepData& s, const PoseBuffer& poses, int l, const Isometry3d& T_start,
                            double max_seg_rad, double bt_us) {
  const int64_t t0 = s.line_stamps_us[l];
  const int64_t t1 = t0 + int64_t(std::llround((s.beams - 1) * bt_us));
  auto& breaks = line.breaks;
  auto& knots = line.knots;
  breaks.assign(1, t0);
  if (cfg.motion_compensation) {
    const auto& samples = poses.samples();
    auto it = std::upper_bound(samples.begin(), samples.end(), t0,
                               [](int64_t v, const PoseBuffer::Sample& smp) { return v < smp.stamp_us; });
    for (; it != samples.end() && it->stamp_us < t1; ++it) breaks.push_back(it->stamp_us);
  }
  breaks.push_back(t1);
  knots.clear();
  knots.emplace_back(t0, cfg.motion_compensation ? poses.require(t0) : T_start);
  for (size_t k = 1; k < breaks.size(); ++k) {
    if (breaks[k] <= knots.back().first) continue;
    const Isometry3d Tk = cfg.motion_compensation ? poses.require(breaks[k]) : T_start;
    const double th = rc::geometry::rotationAngle(knots.back().second, Tk);
    const int sub = th > max_seg_rad ? int(std::ceil(th / max_seg_rad)) : 1;
    const int64_t ta = knots.back().first;
    for (int j = 1; j < sub; ++j) {
      const int64_t tj = ta + (breaks[k] - ta) * j / sub;
      if (tj > knots.back().first) knots.emplace_back(tj, poses.require(tj));
    }
    knots.emplace_back(breaks[k], Tk);
  }
  if (knots.size() == 1) knots.push_back(knots.front());
}

// Every beam's robot and world point of line l (into line.r* and the grid), segment by segment
// (the beams whose stamps a segment spans) with the pose blended linearly over it.
void Fuser::Impl::linePoints(const SweepData& s, int l, const BeamArgs& joint, double bt_us) {
  const size_t base = size_t(l) * s.beams;
  const int64_t t0 = s.line_stamps_us[l];
  const auto& knots = line.knots;
  const BeamTable& t = beam_table;
  const float* rr = &s.ranges_m[base];
  size_t seg = 0;
  int lo = 0;
  while (lo < s.beams) {
    int hi = lo;
    // Beam b belongs to segment seg while its stamp is <= the segment's end (the last takes the rest).
    if (seg + 2 >= knots.size())
      hi = s.beams;
    else
      while (hi < s.beams && double(t0) + hi * bt_us <= double(knots[seg + 1].first)) ++hi;
    if (hi > lo) {
      const Isometry3d& A = knots[seg].second;
      const Isometry3d& Bk = knots[seg + 1].second;
      BeamArgs g = joint;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          g.Ra[3 * r + c] = float(A.linear()(r, c));
          g.Rd[3 * r + c] = float(Bk.linear()(r, c) - A.linear()(r, c));
        }
        g.ta[r] = float(A.translation()(r));
        g.td[r] = float(Bk.translation()(r) - A.translation()(r));
      }
      const double seg_t0 = double(knots[seg].first);
      const double span = double(knots[seg + 1].first - knots[seg].first);
      const double seg_inv = span > 0 ? 1.0 / span : 0.0;
      g.u0 = float((double(t0) - seg_t0) * seg_inv);
      g.du = float(bt_us * seg_inv);
      kernels->beamPoints(g, lo, hi, rr, line.cq.data(), line.sq.data(), t.vx.data(), t.vy.data(), t.vz.data(),
                          t.avx.data(), t.avy.data(), t.avz.data(), t.adv.data(), line.rx.data(), line.ry.data(),
                          line.rz.data(), grid.x.data() + base, grid.y.data() + base, grid.z.data() + base);
    }
    lo = hi;
    if (seg + 2 < knots.size()) ++seg;
  }
}

// Line l's ranges into the grid (NaN without a return), and its beams with a return, run by run,
// to the points from p on. Returns the next point.
size_t Fuser::Impl::compactLine(const SweepData& s, int l, size_t p, FusedCloud& out) {
  const size_t base = size_t(l) * s.beams;
  const int64_t t0 = s.line_stamps_us[l];
  const float* rr = &s.ranges_m[base];
  const float rmin = float(rig.range_min_m), rmaxf = float(rig.range_max_m);
  float* __restrict grl = grid.r.data() + base;
  for (int b = 0; b < s.beams; ++b) {
    const float r = rr[b];
    grl[b] = (r >= rmin && r <= rmaxf && r > 0) ? r : kNaN;
  }
  const RunOut o{out.xyz_sensor.data() + 3 * ob, out.xyz_world.data() + 3 * ob, pts.x.data(),
                 pts.y.data(),
                 pts.z.data(),
                 pts.tf.data(),
                 out.intensity.data() + ob,
                 out.stamps_us.data() + ob,
                 out.grid_index.data() + ob};
  const float* in = s.intensities.empty() ? nullptr : s.intensities.data() + base;
  for (int b = 0; b < s.beams;) {
    while (b < s.beams && !(grl[b] == grl[b])) ++b;
    int e = b;
    while (e < s.beams && grl[e] == grl[e]) ++e;
    if (e > b) {
      kernels->copyRun(b, e, p, o, line.rx.data(), line.ry.data(), line.rz.data(), grid.x.data() + base,
                       grid.y.data() + base, grid.z.data() + base, in, line.beam_offset_us.data(), t0, out.start_us,
                       int32_t(base));
      p += size_t(e - b);
    }
    b = e;
  }
  return p;
}

// Mixed returns and normals over the grid (gridLine), then per point.
void Fuser::Impl::edgesAndNormals(const SweepData& s, FusedCloud& out) {
  const size_t n = out.size() - ob;
  const int L = s.lines, B = s.beams;
  GridLineArgs G;
  G.ja = float(cfg.mixed_jump_m);
  G.jr = float(cfg.mixed_jump_rel);
  G.dmax2 = float(cfg.normal_max_neighbour_m * cfg.normal_max_neighbour_m);
  G.none_jump = cfg.mixed_no_return_is_jump ? 1 : 0;
  G.any_jump = cfg.mixed_edge_rule == MixedEdgeRule::AnyJump ? 1 : 0;
  pts.nx.resize(n);
  pts.ny.resize(n);
  pts.nz.resize(n);
  pts.mixed.resize(n);
  const float *gx = grid.x.data(), *gy = grid.y.data(), *gz = grid.z.data(), *gr = grid.r.data();
  // Line by line, the runs of beams with a return (in point order, as geometry() numbered them):
  // gridLine reads the grid and writes straight into the point arrays.
  size_t p = 0;
  for (int l = 0; l < L; ++l) {
    const size_t base = size_t(l) * B;
    const size_t pb = l > 0 ? base - B : base, nbase = l + 1 < L ? base + B : base;
    G.ep = l > 0 ? 1 : 0;
    G.en = l + 1 < L ? 1 : 0;
    const float* grl = gr + base;
    auto run = [&](int lo, int hi, int el, int er, size_t p_lo) {
      if (hi <= lo) return;
      GridLineArgs g = G;
      g.el = el;
      g.er = er;
      // Outputs indexed by beam: shifted so that beam lo lands on point p_lo.
      const ptrdiff_t off = ptrdiff_t(p_lo) - lo;
      kernels->gridLine(g, lo, hi, gx + base, gy + base, gz + base, gr + base, gx + pb, gy + pb, gz + pb, gr + pb,
                        gx + nbase, gy + nbase, gz + nbase, gr + nbase, pts.mixed.data() + off,
                        pts.nx.data() + off, pts.ny.data() + off, pts.nz.data() + off);
    };
    for (int b = 0; b < B;) {
      while (b < B && !(grl[b] == grl[b])) ++b;
      int e = b;
      while (e < B && grl[e] == grl[e]) ++e;
      if (e > b) {
        if (B == 1) {
          run(0, 1, 0, 0, p);
        } else {
          // The grid's first and last beams have one neighbour in the line.
          const int lo = std::max(b, 1), hi = std::min(e, B - 1);
          if (b == 0) run(0, 1, 0, 1, p);
          run(lo, std::max(lo, hi), 1, 1, p + size_t(lo - b));
          if (e == B) run(B - 1, B, 1, 0, p + size_t(B - 1 - b));
        }
        p += size_t(e - b);
      }
      b = e;
    }
  }
  if (cfg.normal_half_beams > 1 || cfg.normal_half_lines > 1) wideNormals(s);
  const uint8_t mixed_on = cfg.mixed_edge_rule != MixedEdgeRule::Off ? 1 : 0;
  uint8_t* __restrict flags = out.flags.data() + ob;
  const uint8_t* __restrict pm = pts.mixed.data();
  pts.pid.resize(n);
  int32_t* __restrict pi = pts.pid.data();
  size_t mixed = 0, by_echo = 0;
  if (s.echo_counts.empty() || cfg.echo_mixed_rule == EchoMixedRule::Off) {
    for (size_t q = 0; q < n; ++q) {
      const uint8_t m = pm[q] & mixed_on;
      flags[q] |= uint8_t(m * FlagMixedEdge);
      mixed += m;
      pi[q] = m ? -int32_t(q) - 1 : int32_t(q);
    }
  } else {
    // Echo information: a second echo is a straddled edge; Replace keeps the neighbour rule only
    // for beams without echo information (no echo counted).
    const uint8_t* __restrict ec = s.echo_counts.data();
    const int32_t* __restrict gi = out.grid_index.data() + ob;
    const bool add = cfg.echo_mixed_rule == EchoMixedRule::Add;
    for (size_t q = 0; q < n; ++q) {
      const uint8_t c = ec[gi[q]];
      const uint8_t e = c >= 2 ? 1 : 0;
      const uint8_t neighbours_on = (add || c == 0) ? mixed_on : 0;
      const uint8_t m = uint8_t((pm[q] & neighbours_on) | e);
      flags[q] |= uint8_t(m * FlagMixedEdge);
      mixed += m;
      by_echo += e;
      pi[q] = m ? -int32_t(q) - 1 : int32_t(q);
    }
  }
  stats.mixed += mixed;
  stats.mixed_by_echo += by_echo;
}

// Point normals over a wider baseline (FusionConfig::normal_half_beams, normal_half_lines; docs/
// fusion.md, "Point normals at the 45 deg limit"), replacing gridLine's: in each grid direction
// the tangent is the difference of the points K either side where both are usable neighbours (a
// return, no range jump, within normal_max_neighbour_m) and the two halves turn by no more than
// normal_crease_rad; else that of the direct neighbours (b -/+ 1 or l -/+ 1, the point itself for
// an unusable one), as gridLine. No usable direct neighbour in a direction: no normal (NaN), as
// gridLine. One scalar loop, the same for both kernel sets (so they stay
// byte-identical).
void Fuser::Impl::wideNormals(const SweepData& s) {
  const int L = s.lines, B = s.beams, Kb = cfg.normal_half_beams, Kl = cfg.normal_half_lines;
  const float ja = float(cfg.mixed_jump_m), jr = float(cfg.mixed_jump_rel);
  const float dmax2 = float(cfg.normal_max_neighbour_m * cfg.normal_max_neighbour_m);
  const float cos_crease = float(std::cos(cfg.normal_crease_rad));
  const float *gx = grid.x.data(), *gy = grid.y.data(), *gz = grid.z.data(), *gr = grid.r.data();
  float* __restrict nx = pts.nx.data();
  float* __restrict ny = pts.ny.data();
  float* __restrict nz = pts.nz.data();
  // Cell of the usable neighbour (l, b) of cell kp, or -1.
  auto usable = [&](size_t kp, int l, int b) -> int64_t {
    if (l < 0 || l >= L || b < 0 || b >= B) return -1;
    const size_t k = size_t(l) * B + size_t(b);
    const float rp = gr[kp], rq = gr[k];
    if (!(rq == rq)) return -1;
    if (std::fabs(rp - rq) > ja + jr * std::min(rp, rq)) return -1;
    const float dx = gx[k] - gx[kp], dy = gy[k] - gy[kp], dz = gz[k] - gz[kp];
    return dx * dx + dy * dy + dz * dz <= dmax2 ? int64_t(k) : -1;
  };
  // The tangent of cell kp at (l, b) along (dl, db) with half baseline K: t = (after - before);
  // false where neither direct neighbour is usable.
  auto tangent = [&](size_t kp, int l, int b, int dl, int db, int K, float t[3]) -> bool {
    const int64_t a = usable(kp, l + dl, b + db), c = usable(kp, l - dl, b - db);
    if (a < 0 && c < 0) return false;
    if (K > 1) {
      const int64_t fa = usable(kp, l + K * dl, b + K * db), fc = usable(kp, l - K * dl, b - K * db);
      if (fa >= 0 && fc >= 0) {
        const float h1[3] = {gx[kp] - gx[fc], gy[kp] - gy[fc], gz[kp] - gz[fc]};
        const float h2[3] = {gx[fa] - gx[kp], gy[fa] - gy[kp], gz[fa] - gz[kp]};
        const float d = h1[0] * h2[0] + h1[1] * h2[1] + h1[2] * h2[2];
        const float n1 = h1[0] * h1[0] + h1[1] * h1[1] + h1[2] * h1[2];
        const float n2 = h2[0] * h2[0] + h2[1] * h2[1] + h2[2] * h2[2];
        if (d > 0 && d * d >= cos_crease * cos_crease * n1 * n2) {
          t[0] = gx[fa] - gx[fc], t[1] = gy[fa] - gy[fc], t[2] = gz[fa] - gz[fc];
          return true;
        }
      }
    }
    const size_t ia = a >= 0 ? size_t(a) : kp, ic = c >= 0 ? size_t(c) : kp;
    t[0] = gx[ia] - gx[ic], t[1] = gy[ia] - gy[ic], t[2] = gz[ia] - gz[ic];
    return true;
  };
  size_t p = 0;
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const size_t kp = size_t(l) * B + size_t(b);
      if (!(gr[kp] == gr[kp])) continue;
      float u[3], v[3];
      const bool ou = tangent(kp, l, b, 0, 1, Kb, u);
      const bool ov = tangent(kp, l, b, 1, 0, Kl, v);
      const float cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
      const float len = std::sqrt(cx * cx + cy * cy + cz * cz);
      const bool ok = ou && ov && len > 0;
      nx[p] = ok ? cx / len : kNaN;
      ny[p] = ok ? cy / len : kNaN;
      nz[p] = ok ? cz / len : kNaN;
      ++p;
    }
}

// The sweep's angular point spacing (for the depth buffers' cell size) and the culling spheres.
void Fuser::Impl::spacingAndBlocks(const SweepData& s, FusedCloud& out) {
  const size_t n = out.size() - ob;
  const int L = s.lines, B = s.beams;
  const float dmax2 = float(cfg.normal_max_neighbour_m * cfg.normal_max_neighbour_m);
  const float ja = float(cfg.mixed_jump_m), jr = float(cfg.mixed_jump_rel);
  const std::vector<float>&gx = grid.x, &gy = grid.y, &gz = grid.z, &gr = grid.r;
  // A usable neighbour of point p (grid cell kp) in the grid: has a return, no range jump, within
  // normal_max_neighbour_m. Returns its cell, or -1.
  auto nb = [&](size_t kp, int l, int b) -> int64_t {
    if (l < 0 || l >= L || b < 0 || b >= B) return -1;
    const size_t k = size_t(l) * B + b;
    const float rp = gr[kp], rq = gr[k];
    if (!(rq == rq)) return -1;
    if (std::fabs(rp - rq) > ja + jr * std::min(rp, rq)) return -1;
    const float dx = gx[k] - gx[kp], dy = gy[k] - gy[kp], dz = gz[k] - gz[kp];
    return dx * dx + dy * dy + dz * dz <= dmax2 ? int64_t(k) : -1;
  };
  // Angular spacing across lines (a sample of points with a normal).
  double spacing_sum = 0;
  size_t spacing_n = 0;
  for (size_t p = 0; p < n; p += 64) {
    if (!(pts.nx[p] == pts.nx[p])) continue;
    const size_t kp = size_t(out.grid_index[ob + p]);
    const int l = int(kp / B), b = int(kp % B);
    const int64_t c1 = nb(kp, l + 1, b);
    if (c1 < 0) continue;
    const float dx = gx[c1] - gx[kp], dy = gy[c1] - gy[kp], dz = gz[c1] - gz[kp];
    spacing_sum += std::sqrt(dx * dx + dy * dy + dz * dz) / std::max(gr[kp], 0.05f);
    ++spacing_n;
  }
  const double across = spacing_n ? spacing_sum / double(spacing_n) : std::fabs(s.angle_step_rad);
  pts.spacing_rad = std::max(std::fabs(s.angle_step_rad), across);
  pts.normals3_ready = false;  // interleaved on demand by normals()
  // Culling blocks: bounding spheres of kBlock consecutive points, padded to whole chunks with
  // spheres that are never in view (radius -1e30), so that culling works on fixed-size groups.
  SphereArrays& bs = spheres.blocks;
  const size_t nb_blocks = (n + kBlock - 1) / kBlock;
  spheres.nblocks = nb_blocks;
  const size_t padded = (nb_blocks + kChunkBlocks - 1) / kChunkBlocks * kChunkBlocks;
  bs.x.assign(padded, 0.0f);
  bs.y.assign(padded, 0.0f);
  bs.z.assign(padded, 0.0f);
  bs.r.assign(padded, -1e30f);
  kernels->blockSpheres(pts.x.data(), pts.y.data(), pts.z.data(), n, bs.x.data(), bs.y.data(), bs.z.data(),
                        bs.r.data());
  // Group spheres (kGroup blocks), each holding its blocks' spheres: culled first.
  enclose(bs, kGroup, spheres.groups);
}

}  // namespace rc::fusion
