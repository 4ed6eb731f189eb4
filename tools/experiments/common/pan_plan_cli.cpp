// rc-pan-plan: the demo's tracking pan as the experiments compute it (pan_plan.hpp), as JSON, for
// tests/experiments/test_pan_plan.py to compare with tools/demo.py pan_plan.
// Usage: rc-pan-plan --rig FILE [--period S] [--q0 RAD] [--stamps S1,S2,...]
//   stamps: seconds after the laser table's start; each gives the simulated servo's angle
//   (trackingPanActuator) and the closed form's (steadyAngleAt).
#include "pan_plan.hpp"

#include <rc/io/json.hpp>

#include <iostream>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  try {
    std::string rig_file;
    double period = 5.0, q0 = 0;
    std::string stamps;
    for (int i = 1; i + 1 < argc; i += 2) {
      const std::string k = argv[i], v = argv[i + 1];
      if (k == "--rig") rig_file = v;
      else if (k == "--period") period = std::stod(v);
      else if (k == "--q0") q0 = std::stod(v);
      else if (k == "--stamps") stamps = v;
      else throw std::invalid_argument("unknown option " + k);
    }
    if (rig_file.empty()) throw std::invalid_argument("--rig FILE is required");
    auto keys = rc::geometry::PropertiesFile::load(rig_file);
    const auto table = rc::geometry::readRig(keys).actuator;
    const auto th = rc::geometry::readThermalMount(keys);
    const auto p = rc::experiments::trackingPan(th, table.max_accel_rad_s2, period, q0);
    const auto servo = rc::experiments::trackingPanActuator(p, th, 0);
    rc::io::Json angles = rc::io::Json::array();
    std::stringstream ss(stamps);
    for (std::string tok; std::getline(ss, tok, ',');) {
      if (tok.empty()) continue;
      const double t = std::stod(tok);
      angles.push(rc::io::Json::object().set("t_s", t).set("servo_rad", servo(std::llround(t * 1e6)))
                      .set("steady_rad", p.steadyAngleAt(t)));
    }
    rc::io::Json j = rc::io::Json::object();
    j.set("min_rad", p.lo_rad).set("max_rad", p.hi_rad).set("speed_rad_s", p.speed_rad_s).set("delay_s", p.delay_s)
        .set("settle_s", p.settle_s).set("period_s", p.period_s).set("angles", angles);
    std::cout << j.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-pan-plan: " << e.what() << "\n";
    return 1;
  }
}
