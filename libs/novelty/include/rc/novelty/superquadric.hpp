#pragma once
// Superquadric fitting (Solina & Bajcsy's inside-outside function)
//   F(q) = ( |qx/a1|^(2/e2) + |qy/a2|^(2/e2) )^(e2/e1) + |qz/a3|^(2/e1),  q = R^T (p - t)
// minimised over (a1 a2 a3 e1 e2 t R) by Levenberg-Marquardt (Eigen) on the radial distance
//   d(p) = |q| |1 - F(q)^(-e1/2)|
// (a metric residual, so the noise level sets the robust scale), with a robust, outlier-aware
// weighting learnt from EMS (Liu et al. 2022): each point is an inlier of the surface (Gaussian of
// the noise sigma) or an outlier (uniform over the object's box); the posterior inlier probability
// weights the LM step (IRLS), so stray points do not pull the surface. Starts: the PCA frame and
// the frame rotated 45 deg about each axis, box-like (0.2) and round (1.0) exponents; the best
// final cost wins. Partial (single-view) data: the centre starts at the middle of the extents
// along the PCA axes (not at the centroid, which lies on the seen side).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <rc/novelty/voxel.hpp>
#include <vector>

namespace rc::novelty {

struct SuperquadricParams {
  Eigen::Vector3d a = Eigen::Vector3d::Constant(0.1);  // semi-axes, m
  double e1 = 1, e2 = 1;                               // shape exponents (0.1 .. 1.9)
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  double residual_m = 0;   // RMS radial distance of the inliers, m
  double inlier_fraction = 0;
  int iterations = 0;
  bool on_plane = false;   // fitted standing on a SupportPlane (fitSuperquadricOnPlane)
};

struct SuperquadricSettings {
  double noise_sigma_m = 0.01;  // expected surface noise (robust scale)
  // Prior outlier probability: even odds, so the data decide. A laser map has mixed returns at the
  // silhouette of a face seen at a grazing angle, in the face's plane beyond its edge; with a
  // prior of 0.1 the fit of some boxes stretched 2-3 cm over them (tuning seeds 101-110).
  double outlier_ratio = 0.5;
  int max_iterations = 60;
  int max_points = 1000;        // subsampled (deterministically) above this
};

// Inside-outside function and radial distance of a world point.
double insideOutside(const SuperquadricParams& sq, const Eigen::Vector3d& p_world);
double radialDistance(const SuperquadricParams& sq, const Eigen::Vector3d& p_world);
// A point on the surface for angles eta (latitude, -pi/2..pi/2) and omega (-pi..pi).
Eigen::Vector3d surfacePoint(const SuperquadricParams& sq, double eta, double omega);

// Throws NoveltyError with fewer than 10 points.
SuperquadricParams fitSuperquadric(const std::vector<Eigen::Vector3d>& points,
                                   const SuperquadricSettings& s = {});

// A plane an object stands on: the points x with normal . x = offset_m (normal a unit vector,
// pointing from the plane towards the object).
struct SupportPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0;
};

// The same fit for an object standing on `plane`: one of its axes along the plane's normal and
// its lowest point on the plane (the centre at offset + a_k along the normal), free in yaw about
// the normal, in position along the plane, in size and shape (8 parameters). For a laser map the
// band of an object within a few noise sigma of its support cannot be told from the support, so
// its points stop short of the plane; constrained this way the fit still spans the whole object.
// Starts: each object axis along the normal, the principal direction in the plane and 45 deg from
// it, both start exponents. Throws NoveltyError with fewer than 10 points or a bad plane.
SuperquadricParams fitSuperquadricOnPlane(const std::vector<Eigen::Vector3d>& points, const SupportPlane& plane,
                                          const SuperquadricSettings& s = {});

// The shape of a segmented object: the free fit and, given a support plane, the fit on it. The fit
// on the plane is taken unless it explains the points clearly worse than the free one (an
// inlier fraction lower by more than 0.05, or an RMS residual larger by more than half the noise
// sigma): an object standing tilted, or not on that plane, keeps its free fit.
SuperquadricParams fitObjectShape(const std::vector<Eigen::Vector3d>& points, const SupportPlane* plane,
                                  const SuperquadricSettings& s = {});

// Error of a fit against a true superquadric after resolving its symmetries: axes paired by
// size, signs chosen to minimise the angle. rotation_deg compares the axes that are defined (for
// a1 = a2 only the third; for a sphere none: 0).
struct ShapeError {
  double size_pct = 0;     // mean |a_fit - a_true| / a_true * 100 over the sorted axes
  double position_m = 0;   // |t_fit - t_true|
  double rotation_deg = 0;
};
ShapeError shapeError(const SuperquadricParams& fit, const SuperquadricParams& truth);

}  // namespace rc::novelty
