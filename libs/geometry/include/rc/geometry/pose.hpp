#pragma once
// Rigid transforms named by frames (T_to_from), built from x y z roll pitch yaw.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>

namespace rc::geometry {

using Isometry3d = Eigen::Isometry3d;
using Vector3d = Eigen::Vector3d;

// Rotation about a principal axis, angle in rad.
Eigen::Matrix3d Rx(double a);
Eigen::Matrix3d Ry(double a);
Eigen::Matrix3d Rz(double a);

// T = Trans(x, y, z) * Rz(yaw) * Ry(pitch) * Rx(roll); metres and radians.
Isometry3d fromXyzRpy(double x, double y, double z, double roll, double pitch, double yaw);
// The inverse of fromXyzRpy: {x, y, z, roll, pitch, yaw}.
std::array<double, 6> toXyzRpy(const Isometry3d& T);

// Parses "x y z roll pitch yaw" (six numbers, metres and radians); throws std::invalid_argument.
Isometry3d parseXyzRpy(const std::string& text);

// Interpolates between two poses: translation linearly, rotation by slerp; s in [0, 1].
Isometry3d interpolate(const Isometry3d& a, const Isometry3d& b, double s);

// Angle of the rotation between two transforms, rad.
double rotationAngle(const Isometry3d& a, const Isometry3d& b);

}  // namespace rc::geometry
