#pragma once
// Slice messages <-> the recording's plain messages (libs/recording/messages.hpp), both ways:
// the recorder converts what it receives, the replay converts back what it publishes.
#include <RcCamera.h>
#include <RcLaser.h>
#include <RcOdometry.h>

#include <rc/recording/messages.hpp>
#include <rc/runtime/pose.hpp>  // poses: rc::runtime::toRowMajor34 / toSlice (rec::Pose34 is RowMajor34)

namespace rc::recorder {

namespace rec = rc::recording;

rec::LaserLineMsg toRecord(const rc::LaserLine& m);
rec::RgbFrameMsg toRecord(const rc::RgbFrame& m);
rec::ThermalFrameMsg toRecord(const rc::ThermalFrame& m);
rec::OdometryMsg toRecord(const rc::Odometry& m);
rec::LaserInfoMsg toRecord(const rc::LaserInfo& m, int64_t stamp_us);

rc::LaserLine toSlice(const rec::LaserLineMsg& m);
rc::RgbFrame toSlice(const rec::RgbFrameMsg& m);
rc::ThermalFrame toSlice(const rec::ThermalFrameMsg& m);
rc::Odometry toSlice(const rec::OdometryMsg& m);
rc::LaserInfo toSlice(const rec::LaserInfoMsg& m);

}  // namespace rc::recorder
