#pragma once
// Between laser3d's library types and the Slice types (RoboComp's and the project's own).
#include <Laser3D.h>
#include <RcLaser.h>
#include <RcSimulator.h>

#include <rc/runtime/pose.hpp>
#include <rc/runtime/rig.hpp>
#include <rc/sensors/laser_types.hpp>

namespace rc::laser3d {

using rc::runtime::fromSlice;
using rc::runtime::toSlice;

rc::LaserInfo toSlice(const rc::sensors::LaserSpec& spec, const rc::runtime::Rig& rig, const std::string& driver);
rc::LaserLine toSlice(const rc::sensors::Line& line, const rc::sensors::LaserSpec& spec);
rc::Sweep toSlice(const rc::sensors::Sweep& sweep, const rc::sensors::LaserSpec& spec);

// RoboComp's view: range in mm (short), sweepAngle = the beam's angle in the laser's scan plane,
// tiltAngle = the actuator's angle, both rad; timeStamp = the first line's stamp in microseconds.
RoboCompLaser3D::TLaserData toRoboComp(const rc::sensors::Sweep& sweep, const rc::sensors::LaserSpec& spec);
RoboCompLaser3D::Laser3DConfData toRoboCompConf(const rc::sensors::LaserSpec& spec, const std::string& driver,
                                                const std::string& device);

rc::sensors::LaserSpec fromSlice(const rc::simhw::LaserSpec& s);
rc::sensors::RawScan fromSlice(rc::simhw::RawScan&& s);

}  // namespace rc::laser3d
