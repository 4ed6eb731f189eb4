// rc-grab-sweep: asks laser3d for one sweep, waits for it with a progress line, and writes its
// points as a PLY file (x y z in the sensor-head frame, or the robot frame with --robot-from-head).
#include <RcLaser.h>

#include <rc/geometry/pose.hpp>
#include <rc/runtime/pose.hpp>
#include <rc/io/cloud.hpp>
#include <rc/sensors/laser_conversions.hpp>

#include <Ice/Ice.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <thread>

namespace {

using rc::runtime::fromSlice;

void usage() {
  std::cerr << "usage: rc-grab-sweep --proxy PROXY --out FILE.ply [--min RAD] [--max RAD] [--speed RAD_S]\n"
               "                     [--robot-from-head 'x y z roll pitch yaw'] [--timeout S]\n"
               "  PROXY: laser3d's Laser3DExt, e.g. 'laser3dext:tcp -h 127.0.0.1 -p 10004'\n";
}

}  // namespace

int main(int argc, char* argv[]) {
  std::string proxy, out, robot_from_head;
  double lo = -1.0, hi = 1.0, speed = 0.4, timeout = 60;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "rc-grab-sweep: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--proxy") proxy = next();
      else if (a == "--out") out = next();
      else if (a == "--min") lo = std::stod(next());
      else if (a == "--max") hi = std::stod(next());
      else if (a == "--speed") speed = std::stod(next());
      else if (a == "--timeout") timeout = std::stod(next());
      else if (a == "--robot-from-head") robot_from_head = next();
      else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::cerr << "rc-grab-sweep: unknown argument '" << a << "'\n";
        usage();
        return 2;
      }
    } catch (const std::exception&) {
      std::cerr << "rc-grab-sweep: " << a << " needs a number\n";
      return 2;
    }
  }
  if (proxy.empty() || out.empty()) {
    usage();
    return 2;
  }
  try {
    Ice::InitializationData init;
    init.properties = Ice::createProperties();
    init.properties->setProperty("Ice.MessageSizeMax", "65536");
    Ice::CommunicatorHolder ich(init);
    auto laser = Ice::checkedCast<rc::Laser3DExtPrx>(ich->stringToProxy(proxy)->ice_timeout(10000));
    if (!laser) throw std::runtime_error("'" + proxy + "' is not a Laser3DExt");
    const rc::LaserInfo info = laser->getInfo();
    const rc::Laser3DStatus before = laser->getStatus();
    float period = 0;
    laser->sweep(float(lo), float(hi), float(speed), true, 1, period);
    std::cerr << "rc-grab-sweep: sweeping " << lo << " .. " << hi << " rad at " << speed << " rad/s (" << period
              << " s per sweep)\n";
    const auto t0 = std::chrono::steady_clock::now();
    rc::Laser3DStatus st;
    for (;;) {
      st = laser->getStatus();
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << "\rrc-grab-sweep: joint " << std::fixed << std::setprecision(3) << st.jointRad << " rad, "
                << (st.linesReceived - before.linesReceived) << " lines, " << std::setprecision(1) << el << " s   "
                << std::flush;
      if (st.sweepsDone >= 1 && !st.sweeping) break;
      if (el > timeout) throw std::runtime_error("no complete sweep after " + std::to_string(int(timeout)) + " s");
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    std::cerr << "\n";
    const rc::Sweep sw = laser->getLastSweep();

    rc::sensors::Sweep s;
    s.sweep_id = sw.sweepId;
    s.lines = sw.lines;
    s.beams = sw.beams;
    s.ranges_m = sw.rangesM;
    s.intensities = sw.intensities;
    s.joint_rad = sw.jointRad;
    rc::sensors::LaserSpec spec;
    spec.beams = sw.beams;
    spec.angle_min_rad = sw.angleMinRad;
    spec.angle_step_rad = sw.angleStepRad;
    rc::geometry::KinematicChain chain;
    chain.kind = info.kinematics.kind;
    chain.T_head_joint = fromSlice(info.kinematics.headFromJoint);
    chain.axis = Eigen::Vector3d(info.kinematics.axisX, info.kinematics.axisY, info.kinematics.axisZ);
    chain.T_joint_laser = fromSlice(info.kinematics.jointFromLaser);
    auto pts = rc::sensors::sweepToPoints(s, spec, chain);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (!robot_from_head.empty()) T = rc::geometry::parseXyzRpy(robot_from_head);

    rc::io::Cloud cloud;
    cloud.comment = "rc3d sweep " + std::to_string(sw.sweepId) + " (" + info.model + ", " + info.kinematics.kind + "), " +
                    (robot_from_head.empty() ? "head frame" : "robot frame") + ", metres";
    auto& inten = cloud.property("intensity");
    for (auto& p : pts) {
      const Eigen::Vector3d q = T * Eigen::Vector3d(p.x, p.y, p.z);
      cloud.x.push_back(float(q.x()));
      cloud.y.push_back(float(q.y()));
      cloud.z.push_back(float(q.z()));
      inten.push_back(p.intensity);
    }
    rc::io::writePly(out, cloud);
    std::cout << out << ": " << pts.size() << " points, sweep " << sw.sweepId << ", " << sw.lines << " lines x "
              << sw.beams << " beams\n";
    return 0;
  } catch (const rc::InvalidArgument& e) {
    std::cerr << "rc-grab-sweep: laser3d refused the sweep: " << e.argument << ": " << e.reason << "\n";
  } catch (const rc::HardwareFailed& e) {
    std::cerr << "rc-grab-sweep: laser3d reports a hardware failure: " << e.reason << "\n";
  } catch (const Ice::Exception& e) {
    std::cerr << "\nrc-grab-sweep: cannot talk to laser3d at '" << proxy << "': " << e.ice_id() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "\nrc-grab-sweep: " << e.what() << "\n";
  }
  return 1;
}
