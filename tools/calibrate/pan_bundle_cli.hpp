#pragma once
// rc-calibrate pan-bundle: the thermal camera on its pan table against the laser (the pan base's
// tilt and shift, Rig.Thermal.RobotFromPan, and the camera on the pan head,
// Rig.Thermal.PanFromCamera) from a pan-bundle capture (pan_capture.hpp), by the fits the
// calibration in the loop runs (rc::calibration::calibratePanBundle). Returns the exit status:
// 0 written, 2 bad input (one line on stderr, nothing written), 3 refused (the fit cannot be
// trusted: too few placements, a camera 1 sigma beyond its bound; nothing written), 1 other errors.
namespace rc::calibrate_tool {

extern const char* kPanBundleUsage;
int panBundle(int argc, char** argv);

}  // namespace rc::calibrate_tool
