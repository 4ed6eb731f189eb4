// SweepAssembler: when a streamed sweep is complete and ready to fuse, driven in simulated time
// (explicit time points, no wall clock). Known answers: the rules of sweep_assembler.hpp.
#include <gtest/gtest.h>
#include <rc/fusion/sweep_assembler.hpp>

#include <chrono>
#include <string>
#include <vector>

using namespace rc::fusion;
using Clock = SweepAssembler::Clock;
using std::chrono::milliseconds;

namespace {

constexpr int kBeams = 11;
constexpr double kBeamTimeS = 1e-4;  // a line spans 10 * 0.1 ms = 1 ms

LaserLineData line(int sweep, int64_t seq, int64_t stamp_us) {
  LaserLineData l;
  l.stamp_us = stamp_us;
  l.seq = seq;
  l.sweep_id = sweep;
  l.beam_time_s = kBeamTimeS;
  l.angle_min_rad = -0.5;
  l.angle_step_rad = 0.1;
  l.ranges_m.assign(kBeams, 2.0f);
  l.joint_rad.assign(kBeams, 0.0f);
  return l;
}

ThermalImage thermal(int64_t stamp_us) {
  ThermalImage im;
  im.stamp_us = stamp_us;
  im.frame_id = stamp_us;
  im.model = rc::geometry::CameraModel::fromFov(32, 24, 0.8, 0.6);
  im.temperature_c.assign(32 * 24, 20.0f);
  return im;
}

struct Fixture {
  std::vector<std::string> reports;
  SweepAssemblyConfig cfg;
  Clock::time_point t0 = Clock::time_point{} + std::chrono::hours(1);
  std::unique_ptr<SweepAssembler> a;
  explicit Fixture(double margin_s = 0.0) { make(margin_s); }
  void make(double margin_s) {
    a = std::make_unique<SweepAssembler>(cfg, margin_s, [this](const std::string& r) { reports.push_back(r); });
  }
  // Odometry (identity poses) every 10 ms over [from_us, to_us].
  void odometry(int64_t from_us, int64_t to_us, const std::string& source = "wheel") {
    for (int64_t t = from_us; t <= to_us; t += 10'000) a->addOdometry(t, Isometry3d::Identity(), source);
  }
};

}  // namespace

TEST(SweepAssembler, LineOfTheNextSweepAndOdometryPastTheEndMakeItReady) {
  Fixture f;
  for (int k = 0; k < 5; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.odometry(900'000, 1'050'000);
  EXPECT_FALSE(f.a->take(f.t0)) << "sweep 0 is not complete yet";
  f.a->addLine(line(1, 5, 1'125'000), f.t0);  // a line of sweep 1 completes sweep 0
  // Sweep 0 ends at 1'100'000 + 10 beams * 100 us = 1'101'000 us: odometry only to 1'050'000.
  EXPECT_FALSE(f.a->take(f.t0));
  f.odometry(1'060'000, 1'110'000);
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 0);
  EXPECT_EQ(s->lines.size(), 5u);
  // The odometry handed out brackets the sweep: one sample before its start and one after its end.
  EXPECT_EQ(s->poses.earliestUs(), 990'000);
  EXPECT_EQ(s->poses.latestUs(), 1'110'000);
  EXPECT_TRUE(s->poses.covers(1'000'000, 1'101'000));
  EXPECT_FALSE(f.a->take(f.t0)) << "sweep 1 is pending, not complete";
  EXPECT_EQ(f.a->counts().lines, 6);
  EXPECT_EQ(f.a->counts().odometry, 16 + 6);
  EXPECT_TRUE(f.reports.empty());
}

TEST(SweepAssembler, AnnouncedLineCountCompletesAndAThermalStreamIsWaitedFor) {
  Fixture f(0.1);  // images within 0.1 s of the sweep still count
  f.a->addThermal(thermal(950'000), 0.0);
  f.a->sweepReady(0, 3, f.t0);
  for (int k = 0; k < 3; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.odometry(900'000, 1'200'000);
  // The thermal stream delivered, so it must pass the end (1'051'000) plus the margin (100'000).
  EXPECT_FALSE(f.a->take(f.t0));
  f.a->addThermal(thermal(1'100'000), 0.0);
  EXPECT_FALSE(f.a->take(f.t0)) << "1'100'000 < 1'151'000";
  f.a->addThermal(thermal(1'160'000), 0.0);  // past the end + margin: the sweep is ready
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  // Handed out: the frames within [start - margin, end + margin] = [900'000, 1'151'000].
  ASSERT_EQ(s->thermal.size(), 2u);
  EXPECT_EQ(s->thermal.front()->stamp_us, 950'000);
  EXPECT_EQ(s->thermal.back()->stamp_us, 1'100'000);
}

TEST(SweepAssembler, TimeoutFusesWithoutTheMissingStreamOrDropsWithoutOdometry) {
  Fixture f;
  f.cfg.wait_timeout_s = 3.0;
  f.make(0.0);
  f.a->addThermal(thermal(500'000), 0.0);  // a thermal stream that stops before the sweep
  for (int k = 0; k < 3; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.a->sweepReady(0, 3, f.t0);
  f.odometry(900'000, 1'200'000);
  EXPECT_FALSE(f.a->take(f.t0 + milliseconds(2999)));
  auto s = f.a->take(f.t0 + milliseconds(3001));
  ASSERT_TRUE(s) << "timed out: fused with what there is";
  EXPECT_TRUE(s->thermal.empty());
  ASSERT_EQ(f.reports.size(), 1u);
  EXPECT_EQ(f.reports[0], "sweep 0 fused after the timeout: the streams fell silent before they passed 1051000 us");
  EXPECT_EQ(f.a->drops().sweeps_timed_out, 1);
  f.reports.clear();

  // Sweep 1: no odometry covers it; after the timeout it is dropped and reported.
  const auto t1 = f.t0 + std::chrono::seconds(10);
  for (int k = 0; k < 3; ++k) f.a->addLine(line(1, 3 + k, 2'000'000 + k * 25'000), t1);
  f.a->sweepReady(1, 3, t1);
  EXPECT_FALSE(f.a->take(t1 + milliseconds(2999)));
  ASSERT_TRUE(f.reports.empty());
  EXPECT_FALSE(f.a->take(t1 + milliseconds(3001)).has_value());
  ASSERT_EQ(f.reports.size(), 1u);
  EXPECT_NE(f.reports[0].find("sweep 1 dropped: odometry does not cover [2000000, 2051000] us"), std::string::npos)
      << f.reports[0];
}

TEST(SweepAssembler, LateLinesRestartsAndTooManyPendingSweeps) {
  Fixture f;
  f.cfg.max_pending_sweeps = 2;
  f.make(0.0);
  f.odometry(0, 5'000'000);
  for (int k = 0; k < 2; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.a->sweepReady(0, 2, f.t0);
  ASSERT_TRUE(f.a->take(f.t0));
  f.a->markFused(0);
  f.a->addLine(line(0, 2, 1'060'000), f.t0);  // late: sweep 0 is fused
  f.a->sweepReady(0, 3, f.t0);
  EXPECT_FALSE(f.a->take(f.t0));
  // Sweeps 1, 2, 3 pending with room for two: the oldest is dropped and reported.
  f.a->addLine(line(1, 3, 2'000'000), f.t0);
  f.a->addLine(line(2, 4, 2'100'000), f.t0);
  f.a->addLine(line(3, 5, 2'200'000), f.t0);
  ASSERT_EQ(f.reports.size(), 1u);
  EXPECT_EQ(f.reports[0], "dropped sweep 1: its frames or odometry never arrived");
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 2);
  // laser3d restarts: its line counter goes back; pending sweeps are dropped, sweep 0 is new again.
  EXPECT_TRUE(f.a->addLine(line(0, 0, 3'000'000), f.t0));
  ASSERT_EQ(f.reports.size(), 2u);
  EXPECT_NE(f.reports[1].find("laser3d restarted (line 0 after 5)"), std::string::npos);
  f.a->sweepReady(0, 1, f.t0);
  s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 0);
  EXPECT_EQ(s->lines.front().stamp_us, 3'000'000);
}

TEST(SweepAssembler, RestartSeenBySweepIdWhenTheLineCounterGoesOn) {
  // A simulated (or hardware) line counter survives a restart of laser3d alone; its sweep ids
  // start again from 0. The new sweep 0 must be fused, not taken for a late line of the old one.
  Fixture f;
  f.odometry(0, 5'000'000);
  int64_t seq = 0;
  for (int sweep = 0; sweep < 3; ++sweep) {
    for (int k = 0; k < 2; ++k, ++seq) f.a->addLine(line(sweep, seq, 1'000'000 + seq * 25'000), f.t0);
    f.a->sweepReady(sweep, 2, f.t0);
    auto s = f.a->take(f.t0);
    ASSERT_TRUE(s);
    f.a->markFused(s->id);
  }
  EXPECT_TRUE(f.a->addLine(line(0, seq, 3'000'000), f.t0));
  ASSERT_EQ(f.reports.size(), 1u);
  EXPECT_EQ(f.reports[0], "laser3d restarted (sweep 0 after sweep 2): sweep ids start again");
  EXPECT_FALSE(f.a->addLine(line(0, seq + 1, 3'025'000), f.t0));
  f.a->sweepReady(0, 2, f.t0);
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 0);
  EXPECT_EQ(s->lines.size(), 2u);
  EXPECT_EQ(s->lines.front().stamp_us, 3'000'000);
}

TEST(SweepAssembler, OdometrySourceAutoSwitchesToGyroForGood) {
  Fixture f;
  f.odometry(0, 100'000, "wheel");
  f.a->addOdometry(200'000, Isometry3d::Identity(), "gyro3d");
  f.a->addOdometry(210'000, Isometry3d::Identity(), "wheel");  // ignored from now on
  f.a->addOdometry(220'000, Isometry3d::Identity(), "gyro3d");
  f.a->addLine(line(0, 0, 205'000), f.t0);
  f.a->sweepReady(0, 1, f.t0);
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  ASSERT_EQ(s->poses.size(), 2u) << "only the gyro3d samples, the wheel ones were cleared";
  EXPECT_EQ(s->poses.earliestUs(), 200'000);
  EXPECT_EQ(s->poses.latestUs(), 220'000);
}

TEST(SweepAssembler, MalformedInputAndConfigThrowNamingTheField) {
  Fixture f;
  LaserLineData bad = line(0, 0, 0);
  bad.joint_rad.pop_back();
  EXPECT_THROW(f.a->addLine(bad, f.t0), InvalidInput);
  EXPECT_EQ(f.a->counts().lines, 0);
  EXPECT_THROW(f.a->addThermal(thermal(0), NAN), InvalidInput);
  SweepAssemblyConfig c;
  c.wait_timeout_s = -1;
  try {
    SweepAssembler x(c, 0.0, {});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("wait_timeout_s"), std::string::npos);
  }
}

TEST(SweepAssembler, AStreamThatStillDeliversLateIsWaitedForByStamp) {
  Fixture f(0.1);
  f.cfg.wait_timeout_s = 3.0;
  f.make(0.1);
  int64_t id = 0;
  const auto frame = [&](int64_t stamp_us) {  // consecutive frame ids: nothing missed
    ThermalImage im = thermal(stamp_us);
    im.frame_id = id++;
    return im;
  };
  f.odometry(900'000, 1'500'000);
  f.a->addThermal(frame(950'000), 0.0);
  for (int k = 0; k < 3; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.a->sweepReady(0, 3, f.t0);  // ends at 1'051'000 us: thermal frames up to 1'151'000 count
  // The thermal stream lags (a frame a second of wall time) but delivers: waited for, long past
  // the timeout, until a frame past the end + margin arrives.
  for (int s = 1; s <= 6; ++s) {
    const auto now = f.t0 + std::chrono::seconds(s);
    EXPECT_FALSE(f.a->take(now)) << s << " s";
    f.a->addThermal(frame(950'000 + s * 30'000), 0.0);  // up to 1'130'000: not past 1'151'000
  }
  EXPECT_FALSE(f.a->take(f.t0 + std::chrono::milliseconds(6500)));
  f.a->addThermal(frame(1'160'000), 0.0);
  auto s = f.a->take(f.t0 + std::chrono::milliseconds(6600));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->thermal.size(), 7u) << "every frame of [900'000, 1'151'000]";
  EXPECT_EQ(f.a->drops().sweeps_timed_out, 0);
  EXPECT_EQ(f.a->drops().total(), 0);

  // Sweep 1: the thermal stream falls silent; after 3 s of silence the sweep goes on without it.
  for (int k = 0; k < 3; ++k) f.a->addLine(line(1, 3 + k, 1'200'000 + k * 25'000), f.t0 + std::chrono::seconds(7));
  f.a->sweepReady(1, 3, f.t0 + std::chrono::seconds(7));
  EXPECT_FALSE(f.a->take(f.t0 + std::chrono::milliseconds(9500)));
  s = f.a->take(f.t0 + std::chrono::milliseconds(10100));
  ASSERT_TRUE(s) << "the thermal stream was silent from 6.6 s, the sweep complete from 7 s";
  EXPECT_EQ(f.a->drops().sweeps_timed_out, 1);
  // A frame of that window arriving now is late for it (kept for later sweeps).
  f.a->addThermal(frame(1'200'000), 0.0);
  EXPECT_EQ(f.a->drops().thermal_late, 1);
  EXPECT_EQ(f.a->drops().total(), 2);
}

TEST(SweepAssembler, OdometryMustPassTheEndPlusTheImageMargin) {
  // The frames in the margin after the sweep need the robot's pose at their stamps.
  Fixture f(0.1);
  for (int k = 0; k < 3; ++k) f.a->addLine(line(0, k, 1'000'000 + k * 25'000), f.t0);
  f.a->sweepReady(0, 3, f.t0);  // ends at 1'051'000
  f.odometry(900'000, 1'140'000);
  EXPECT_FALSE(f.a->take(f.t0)) << "odometry to 1'140'000 < 1'151'000";
  f.odometry(1'150'000, 1'160'000);
  auto s = f.a->take(f.t0);
  ASSERT_TRUE(s);
  EXPECT_GE(s->poses.latestUs(), 1'151'000);
}

TEST(SweepAssembler, DropsAreCountedByCause) {
  Fixture f;
  f.cfg.max_lines_per_sweep = 4;
  f.make(0.0);
  for (int64_t k = 0; k < 10; ++k)
    if (k != 4 && k != 5) f.a->addOdometry(900'000 + k * 20'000, Isometry3d::Identity(), "wheel", k);  // 4, 5 missed
  f.a->addLine(line(0, 0, 1'000'000), f.t0);
  f.a->addLine(line(0, 1, 1'025'000), f.t0);
  f.a->addLine(line(0, 1, 1'025'000), f.t0);  // a duplicate
  f.a->addLine(line(0, 4, 1'100'000), f.t0);  // lines 2 and 3 missed
  f.a->addLine(line(0, 5, 1'125'000), f.t0);
  f.a->addLine(line(0, 6, 1'150'000), f.t0);  // a fifth line: over max_lines_per_sweep
  f.a->sweepReady(0, 4, f.t0);
  ThermalImage a = thermal(900'000), b = thermal(1'200'000), c = thermal(1'190'000);
  a.frame_id = 10;
  b.frame_id = 13;  // 11, 12 missed
  c.frame_id = 14;  // stamped before the last one kept
  f.a->addThermal(a, 0.0);
  f.a->addThermal(b, 0.0);
  f.a->addThermal(c, 0.0);
  f.odometry(1'100'000, 1'200'000);
  ASSERT_TRUE(f.a->take(f.t0));
  f.a->markFused(0);
  f.a->addLine(line(0, 7, 1'175'000), f.t0);  // its sweep is fused: late
  const AssemblyDrops& d = f.a->drops();
  EXPECT_EQ(d.lines_missed, 2);
  EXPECT_EQ(d.lines_out_of_order, 1);
  EXPECT_EQ(d.lines_overflow, 1);
  EXPECT_EQ(d.lines_late, 1);
  EXPECT_EQ(d.thermal_missed, 2);
  EXPECT_EQ(d.thermal_out_of_order, 1);
  EXPECT_EQ(d.odometry_missed, 2);
  EXPECT_EQ(d.sweeps_timed_out, 0);
  EXPECT_EQ(d.total(), 10);
}
