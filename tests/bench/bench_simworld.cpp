// The simulator alone, unpaced: simulated seconds per wall second with the laser scanning the
// scene at 40 Hz while the actuator nods. Usage: bench_simworld SCENE RIG(nodding|rotating) SECONDS
#include <rc/simulation/world.hpp>

#include <rc/io/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

int main(int argc, char* argv[]) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: bench_simworld SCENE nodding|rotating SIM_SECONDS\n");
    return 2;
  }
  rc::simulator::WorldConfig cfg;
  cfg.scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(argv[1]));
  const std::string rig = argv[2];
  const double seconds = std::atof(argv[3]);
  if (rig == "rotating") {
    cfg.actuator = rc::sim::ActuatorConfig::rotating();
    cfg.chain = rc::geometry::KinematicChain::rotating(60 * M_PI / 180, 0.05);
  } else {
    cfg.actuator = rc::sim::ActuatorConfig::nodding();
    cfg.actuator.min_angle_rad = -1.6;
    cfg.actuator.max_angle_rad = 1.6;
    cfg.actuator.max_speed_rad_s = 2.0;
    cfg.actuator.max_accel_rad_s2 = 10.0;
    cfg.chain = rc::geometry::KinematicChain::nodding();
  }
  cfg.T_robot_head = rc::geometry::fromXyzRpy(0.1, 0, 0.45, 0, 0, 0);
  rc::simulator::World w(cfg);
  if (rig == "rotating")
    w.spin(cfg.start_us, 6 * 2 * M_PI / 60);
  else
    w.sweep(cfg.start_us, -1.0, 1.0, 0.4);
  timespec c0{}, c1{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t end = cfg.start_us + int64_t(seconds * 1e6);
  int64_t scans = 0;
  for (int64_t t = cfg.start_us; t <= end; t += 5000) {
    scans += w.advanceTo(t);
    w.readingsAfter(t - 5000);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  const double cpu = (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec);
  using rc::io::Json;
  Json j = Json::object();
  j.set("sim_seconds", Json::fixed(seconds, 3))
      .set("wall_seconds", Json::fixed(wall, 3))
      .set("cpu_seconds", Json::fixed(cpu, 3))
      .set("scans", scans)
      .set("sim_realtime_factor", Json::fixed(seconds / wall, 2))
      .set("scans_per_cpu_second", Json::fixed(scans / cpu, 1));
  std::printf("%s\n", j.dump(-1).c_str());
  return 0;
}
