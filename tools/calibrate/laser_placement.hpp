#pragma once
// rc-calibrate laser-placement: the laser head's rigid placement on the robot by hand-eye
// calibration from a recording of a drive (docs/calibration.md, "The laser's placement on the
// robot"). Returns the exit status: 0 written, 2 bad input (a missing or unreadable file, an
// option, too few motions), 3 refused (the drive does not constrain the rotation: Degenerate),
// 1 anything else. Errors are one line on stderr.
namespace rc::calibrate_tool {

extern const char* kLaserPlacementUsage;
int laserPlacement(int argc, char** argv);

}  // namespace rc::calibrate_tool
