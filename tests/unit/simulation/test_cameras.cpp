// The simulated cameras under the paced clock: with the wall clock racing far ahead (a machine
// much slower than the time scale asks), the clock holds for the laser and the camera, so every
// frame is rendered at its stamp, none is skipped, and a client reading in order gets them all.
#include <rc/simulation/cameras.hpp>
#include <rc/simulation/clock.hpp>
#include <rc/simulation/world.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace {

using namespace std::chrono_literals;
using rc::simulator::CameraSim;
using rc::simulator::PacedClock;
using rc::simulator::World;

TEST(SimCameras, PacedClockLosesNoFrameAndClientsReadInOrder) {
  rc::simulator::WorldConfig cfg;
  cfg.scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::parse(
      "material w rgb 0.8 0.4 0.2 temperature 25\nplane point 3 0 0 normal -1 0 0 material w\n", "t.scene"));
  cfg.actuator = rc::sim::ActuatorConfig::nodding();
  cfg.chain = rc::geometry::KinematicChain::nodding();
  World world(cfg);
  CameraSim::Config cc;
  cc.model = rc::sim::CameraModel::fromFov(32, 24, 1.0, 0.75);
  cc.fps = 10;
  std::atomic<bool> stop{false};
  // A slow camera thread: it looks at the clock only every 30 ms of wall time.
  CameraSim cam(world, cc, [] { return 1.0; }, [&](double) {
    std::this_thread::sleep_for(30ms);
    return stop.load();
  });
  // A fake wall clock 100x ahead of what the laser and camera can keep up with.
  PacedClock::WallClock::time_point wall{};
  std::mutex wall_mutex;
  PacedClock clock(cfg.start_us, 1.0, [&] {
    std::lock_guard<std::mutex> l(wall_mutex);
    return wall;
  });
  clock.addProducer([&] { return world.nextScanUs(); }, world.scanSlackUs());
  clock.addProducer([&] { return cam.nextFrameUs(); }, cam.periodUs());
  cam.start();
  const int64_t end_us = cfg.start_us + 3'000'000;  // 3 s simulated: 30 frames, more than the 2 s kept
  while (world.now() < end_us) {
    {
      std::lock_guard<std::mutex> l(wall_mutex);
      wall += 100ms;  // 0.1 s of wall per step: 10x faster than real time...
    }
    world.advanceTo(std::min(clock.now(), end_us));
    std::this_thread::sleep_for(1ms);  // ...while rendering gets only ~1 ms
  }
  while (cam.nextFrameUs() <= end_us - cam.periodUs()) std::this_thread::sleep_for(1ms);
  stop = true;
  cam.stop();
  EXPECT_EQ(cam.framesSkipped(), 0);
  EXPECT_GT(clock.heldUs(), 0);  // it did have to wait
  const int64_t rendered = cam.framesRendered();
  EXPECT_GE(rendered, 29);
  // The newest for a new client; in order from an id; the oldest kept for a client that fell behind.
  const auto newest = cam.frameAfter(-1, 0);
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->id, rendered - 1);
  const int kept = int(std::ceil(CameraSim::kKeepS * cc.fps));
  auto f = cam.frameAfter(rendered - kept, 0);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->id, rendered - kept + 1);
  for (int64_t id = f->id; id < rendered - 1; ++id) {
    auto g = cam.frameAfter(id, 0);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->id, id + 1);
    EXPECT_EQ(g->stamp_us, cfg.start_us + (id + 2) * cam.periodUs());  // every frame at its own stamp
  }
  EXPECT_EQ(cam.framesExpired(), 0) << "read in order: nothing lost";
  auto oldest = cam.frameAfter(0, 0);
  ASSERT_TRUE(oldest);
  EXPECT_EQ(oldest->id, rendered - kept);
  // Frames 1 .. rendered - kept - 1 left the history before this client asked: lost unread.
  EXPECT_EQ(cam.framesExpired(), rendered - kept - 1);
  EXPECT_FALSE(cam.frameAfter(rendered - 1, 0));
}

TEST(SimCameras, PanSweepSwingsBetweenItsEndsInSimulatedTime) {
  rc::simulator::WorldConfig cfg;
  cfg.scene = std::make_shared<const rc::sim::Scene>(
      rc::sim::Scene::parse("material w temperature 25\nplane point 3 0 0 normal -1 0 0 material w\n", "t.scene"));
  cfg.actuator = rc::sim::ActuatorConfig::nodding();
  cfg.chain = rc::geometry::KinematicChain::nodding();
  World world(cfg);
  CameraSim::Config cc;
  cc.thermal = true;
  cc.model = rc::sim::CameraModel::fromFov(16, 12, 0.87, 0.65);
  cc.fps = 8;
  cc.pan = rc::sim::ActuatorConfig::nodding();
  cc.pan.min_angle_rad = -1.5;
  cc.pan.max_angle_rad = 1.5;
  cc.pan.max_speed_rad_s = 2;
  cc.pan.max_accel_rad_s2 = 8;
  std::atomic<bool> stop{false};
  CameraSim cam(world, cc, [] { return 1.0; }, [&](double) {
    std::this_thread::sleep_for(1ms);
    return stop.load();
  });
  cam.sweepPan(-0.5, 0.5, 1.0);
  EXPECT_THROW(cam.sweepPan(-0.5, 2.5, 1.0), std::invalid_argument);  // beyond the table
  // Sample the table as the frames see it over 6 s (three legs of 1 rad at 1 rad/s).
  double lo = 1e9, hi = -1e9;
  int turns = 0;
  double prev = 0, dir = 0;
  for (int64_t t = cfg.start_us; t <= cfg.start_us + 6'000'000; t += 50'000) {
    // With no mount offsets the optical frame is the pan head's: its x axis is (cos pan, sin pan, 0).
    const double a = cam.T_world_optical(t).linear().col(0).y();
    lo = std::min(lo, a);
    hi = std::max(hi, a);
    if (t > cfg.start_us) {
      const double d = a - prev;
      if (std::abs(d) > 1e-6) {
        if (dir != 0 && (d > 0) != (dir > 0)) ++turns;
        dir = d;
      }
    }
    prev = a;
  }
  stop = true;
  // The table swings between sin(-0.5) and sin(0.5) of the optical axis (mount without tilt), and
  // turns at each end.
  EXPECT_NEAR(lo, -std::sin(0.5), 0.02);
  EXPECT_NEAR(hi, std::sin(0.5), 0.02);
  EXPECT_GE(turns, 4);
}

}  // namespace
