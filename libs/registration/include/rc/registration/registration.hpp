#pragma once
// rc::reg — scan registration: voxel down-sampling (voxel chosen from the data on request),
// normals and GICP covariances from one k-nearest-neighbour pass, k-d trees (nanoflann),
// correspondence rejection with an adaptive gate (shrinks from the expected initial error to the
// residuals' spread), robust kernels, point-to-point ICP (closed form, Umeyama), point-to-plane ICP
// (Gauss-Newton, 6x6 normal equations), GICP (Segal et al.: plane-to-plane, per-point regularised
// covariances) and Thermo-ICP (correspondences in (x, y, z, sqrt(K) h), temperature-gradient term,
// K from the data), with a degeneracy report from the eigen-analysis of the geometric 6x6 Hessian.
// Pure C++ (Eigen, nanoflann, std::thread). See docs/registration.md.
//
// Conventions: T_target_source maps source points into the target frame (p_t = T * p_s).
// Pose increments are twists d = [rx ry rz tx ty tz] (rad, m), applied on the left in the target
// frame: T <- Exp(d) * T. The Hessian (J^T W J of the geometric term, units m^2 per m^2 / rad^2)
// uses that order and frame (about the target origin).
#include <rc/io/fused_schema.hpp>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <rc/io/json.hpp>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::io {
struct Cloud;
}

namespace rc::reg {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// Bad input (empty cloud, columns of different length, bad parameters, ...).
struct RegistrationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The registration input: points, optional normals, optional temperatures with validity.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;   // empty or one per point (unit)
  std::vector<float> temperature;         // empty or one per point (degC); NaN = unobserved
  std::vector<uint8_t> temperature_valid; // empty (valid = finite temperature) or one per point
  std::vector<Eigen::Vector3f> colour;    // empty or one per point (0..255), kept by voxelDownsample
  // Empty or one per point: GICP's regularised covariance (m^2, see estimateCovariances). Rotated
  // by transformed(); voxelDownsample drops them (they describe the neighbourhood at one density).
  std::vector<Eigen::Matrix3f> covariances;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool hasNormals() const { return !normals.empty() && normals.size() == points.size(); }
  bool hasTemperature() const { return !temperature.empty() && temperature.size() == points.size(); }
  bool hasColour() const { return !colour.empty() && colour.size() == points.size(); }
  bool hasCovariances() const { return !covariances.empty() && covariances.size() == points.size(); }
  // Usable temperature at i: present, finite and (if given) flagged valid.
  bool temperatureValid(size_t i) const;
  size_t validTemperatureCount() const;
  // Throws RegistrationError if optional columns have the wrong length or points are not finite.
  void validate() const;
};

// Conversion from rc::io::Cloud (PLY/PCD, fused sweeps).
struct ImportOptions {
  bool temperature_from_intensity = false;  // use "intensity" when there is no "temperature"
  // Validity rules for temperatures (fused sweeps): a "flags" column with FlagTemperature (2)
  // must have it set; a "glancing" column (rad) must be <= max_glancing_rad; the range (from
  // "xs ys zs" if present, else from the point itself) must be <= max_range_m (<= 0: no limit).
  double max_glancing_rad = rc::io::kThermalMaxGlancingRad;  // 45 deg, as the fusion
  double max_range_m = 0;
  bool read_normals = true;  // "normal_x normal_y normal_z" (or "nx ny nz") when present
  bool drop_non_finite = true;  // drop points with NaN/inf coordinates (else RegistrationError)
};
PointCloud fromIoCloud(const rc::io::Cloud& cloud, const ImportOptions& options = {});
// x y z, red green blue (if colour), normal_x.. (if normals), temperature (if present).
rc::io::Cloud toIoCloud(const PointCloud& cloud);

// Rigidly moves points, normals and covariances: returns T * cloud.
PointCloud transformed(const PointCloud& cloud, const Eigen::Isometry3d& T);

// Voxel grid: one point per occupied voxel at the mean of its points; normals averaged and
// re-normalised, colour averaged, temperature averaged over the valid temperatures only (NaN and
// invalid when none). Deterministic (output ordered by voxel key). Throws on voxel <= 0.
PointCloud voxelDownsample(const PointCloud& cloud, double voxel_m);

// A voxel size chosen from the data: the smallest of voxel_min_m * 2^(k/4) that leaves at most
// max_points occupied voxels (the registration's cost grows with the points, its accuracy
// saturates once the surfaces are sampled a few times per neighbourhood). Returns 0 when the
// cloud already has <= max_points points. Throws on max_points == 0 or voxel_min_m <= 0.
struct AutoVoxel {
  size_t max_points = 16384;  // points left after down-sampling (at most)
  double voxel_min_m = 0.01;  // m: the smallest voxel tried
  double voxel_max_m = 5.0;   // m: the largest voxel tried (returned if even it leaves more)
};
double chooseVoxel(const PointCloud& cloud, const AutoVoxel& rule = {});
// Occupied voxels of a grid of size voxel_m (what voxelDownsample would return, counted only).
size_t countVoxels(const PointCloud& cloud, double voxel_m);

class KdTree;

// Normals by PCA over the k nearest neighbours (k >= 3), oriented towards viewpoint. Also
// returns (if asked) the surface variation lambda_min / sum(lambda) per point. tree: a k-d tree
// over cloud.points to reuse (built here when null).
void estimateNormals(PointCloud& cloud, int k = 12, int threads = 1,
                     const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero(),
                     std::vector<float>* curvature = nullptr, const KdTree* tree = nullptr);

// GICP covariances (Segal et al. 2009) from the same k-nearest-neighbour PCA as the normals: per
// point the neighbourhood's eigenvectors with the eigenvalues replaced by (epsilon, 1, 1), i.e. a
// plane (unit variance along it, epsilon across it), which keeps the plane-to-plane metric well
// conditioned on noisy and degenerate neighbourhoods. Fills cloud.covariances, and cloud.normals
// (the eigenvector of the smallest eigenvalue, towards viewpoint) when the cloud has none.
// Points with fewer than 3 neighbours get an isotropic (1, 1, 1) covariance.
void estimateCovariances(PointCloud& cloud, int k = 10, int threads = 1, double epsilon = 1e-3,
                         const KdTree* tree = nullptr,
                         const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());

// A static k-d tree over 3-D (or 4-D: x y z, w) points, nanoflann underneath.
class KdTree {
 public:
  explicit KdTree(const std::vector<Eigen::Vector3f>& points, int leaf_size = 12);
  // 4-D tree: (x, y, z, w_i) with w given per point (e.g. sqrt(K) * temperature).
  KdTree(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& w, int leaf_size = 12);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  int dims() const;
  size_t size() const;
  // Nearest neighbour within sqrt(max_sq_dist); returns the index (into the points given) or -1.
  int nearest(const Eigen::Vector3f& q, float max_sq_dist, float* sq_dist = nullptr) const;
  int nearest4(const Eigen::Vector3f& q, float w, float max_sq_dist, float* sq_dist = nullptr) const;
  // k nearest (sorted by distance); returns how many were found.
  int knn(const Eigen::Vector3f& q, int k, int* indices, float* sq_dists) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Robust kernels: weight w(r) for IRLS on a residual r (m).
// The default is Cauchy with an adaptive scale: a third of the current correspondence gate, so
// pairs near the gate weigh a tenth of the ones that fit (p2p: on the 3-D distance; p2plane,
// thermo: on the plane residual). GICP: on sqrt(2 epsilon e^T M e), the distance across the
// planes, with the gate itself as the adaptive scale.
enum class Kernel { None, Huber, Tukey, Cauchy };
struct RobustKernel {
  Kernel type = Kernel::Cauchy;
  double scale = 0;  // m (Huber k, Tukey c, Cauchy c); <= 0: adaptive, the current gate / 3
  double weight(double r) const;
  double rho(double r) const;  // the loss itself (for reporting)
  // The same kernel with an adaptive scale resolved for a gate of gate_m.
  RobustKernel at(double gate_m) const { return {type, scale > 0 ? scale : gate_m / 3}; }
};

enum class Method { PointToPoint, PointToPlane, Thermo, Gicp };
Method methodFromName(const std::string& name);  // "p2p", "p2plane", "thermo", "gicp"; throws otherwise
std::string methodName(Method m);

// Correspondence gate. With adaptive (the default) max_distance is only the first gate, the
// largest initial error expected; after every iteration the gate becomes
//   min(gate, max(min_distance, sigma_factor * 1.4826 * median of the pair distances)),
// so it shrinks from the expected motion to the residuals' own spread (the outliers, far in the
// tail, drop out) and never grows back. Without adaptive, max_distance is the fixed gate.
struct RejectionParams {
  double max_distance = 1.0;           // m: pairs farther apart are dropped (3-D distance); the first gate
  bool adaptive = true;                // shrink the gate from the residuals (above)
  // m: floor of the adaptive gate; <= 0: 3 x the target's median nearest-neighbour spacing (the
  // distance at which correctly aligned but differently sampled surfaces still pair up); for GICP
  // at least 1 m, the in-plane standard deviation of its regularised covariances.
  double min_distance = 0;
  double sigma_factor = 3.0;           // gate = sigma_factor * robust sigma of the pair distances
  double max_normal_angle_rad = 1.0472;  // 60 deg between source and target normals (if both have normals); <= 0 off
  double trim_fraction = 0.0;          // drop this fraction of the worst pairs (0..0.9)
};

// Point-to-plane weighting by normal agreement: a pair counts as much as GICP's plane-to-plane
// metric (covariances with eigenvalues (epsilon, 1, 1)) counts it along its normal, relative to two
// coplanar patches: w = epsilon / (epsilon cos^2(a/2) + sin^2(a/2)), a the angle between the source's
// and the target's normal (half weight at a = 3.6 deg for epsilon = 1e-3). A neighbourhood that does
// not fix a normal (one LiDAR ring: a line; sparse points at range) gives a normal that its partner
// in the other scan does not share, so its pairs weigh little. Source normals are estimated (k as the
// target's) when the source has none. With it on, the adaptive gate's floor and the kernel's scale
// are GICP's (at least 1 m; the gate itself): the pairs' 3-D distances include their offsets along
// the planes, which grow with the point spacing at range, and are no outlier test for them.
struct PlaneParams {
  double agreement_epsilon = 1e-3;  // <= 0: off (plain point-to-plane, floor 3 x spacing, kernel gate / 3)
};

struct GicpParams {
  int k = 10;             // neighbours for the covariances (when a cloud has none; small_gicp's usual 10)
  double epsilon = 1e-3;  // regularised eigenvalue across the local plane (in-plane ones are 1)
};

struct ConvergenceParams {
  int max_iterations = 50;
  double translation_eps = 1e-5;  // m: stop when the update is below both
  double rotation_eps = 1e-5;     // rad
  double relative_rmse_eps = 0;   // stop when |rmse_k - rmse_k-1| / rmse_k-1 below (0: off)
};

struct ThermoParams {
  // K in m^2/degC^2 for the 4-D search (x, y, z, sqrt(K) h). <= 0: chosen from the data as
  // K = (sigma_geom / sigma_temp)^2 (noise estimates below, or from the clouds when <= 0).
  double K = 0;
  double sigma_geom = 0;  // m; <= 0: point-to-plane residual spread of the target's neighbours
  double sigma_temp = 0;  // degC; <= 0: robust spread of local temperature differences
  double k_scale = 1.0;   // multiplies the data-chosen K
  // Temperature-gradient term (as coloured ICP): weight on (h_s - h_t - grad_t . e)^2 in
  // units of the geometric term: residual / sigma_temp vs residual / sigma_geom. 0: off.
  double gradient_weight = 1.0;
  int gradient_k = 12;  // neighbours for the target's temperature gradients
  // Point-to-point term kept along directions the planes leave free (weight relative to the
  // point-to-plane term); applied only in the subspace flagged degenerate.
  double point_weight = 1.0;
};

struct DegeneracyParams {
  // A direction is degenerate when its eigenvalue, after scaling rotations by the cloud radius,
  // is below relative_threshold times the largest eigenvalue.
  double relative_threshold = 0.02;
};

// Optional prior on the pose (e.g. odometry), used as information in the solve; it matters mostly
// along degenerate directions.
struct PosePrior {
  bool enabled = false;
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();  // in the twist order/frame above
};

struct Params {
  Method method = Method::PointToPlane;
  RejectionParams rejection;
  RobustKernel kernel;
  ConvergenceParams convergence;
  ThermoParams thermo;
  GicpParams gicp;
  PlaneParams plane;
  DegeneracyParams degeneracy;
  PosePrior prior;
  int threads = 1;           // worker threads (results identical for a given count)
  // Neighbours for the normals when they are needed and missing; <= 0: the method's own, gicp.k
  // (10) for p2plane and GICP (the same neighbourhoods for both), 12 for thermo and p2p's report.
  int normal_k = 0;
  // Fitness/RMSE are computed with this inlier distance (<= 0: the final gate).
  double inlier_distance = 0;
  // Estimate target normals (if missing) and the point-to-plane Hessian for the degeneracy report
  // also for point-to-point (costs a normal estimation); p2plane/thermo always report.
  bool report_degeneracy = true;
};

struct DegenerateDirection {
  Vector6d twist;               // unit eigenvector (scaled space; rotation part first)
  Eigen::Vector3d translation;  // unit translation part (zero if none)
  Eigen::Vector3d rotation;     // unit rotation axis part (zero if none)
  bool is_translation = true;   // which part dominates
  double eigenvalue = 0;        // scaled
  double relative = 0;          // eigenvalue / largest
};

struct DegeneracyReport {
  bool degenerate = false;
  Vector6d eigenvalues = Vector6d::Zero();  // ascending, scaled space
  Matrix6d eigenvectors = Matrix6d::Identity();  // columns, scaled space
  double scale_m = 1;                       // radius used to scale rotations
  double condition = 0;                     // largest / smallest
  std::vector<DegenerateDirection> directions;
  std::string describe() const;             // one line per direction
};

// The method-dependent rules behind the defaults, shared by registerClouds and by what rc-register
// --help says (tools/register). The plane metric: GICP, or point-to-plane weighted by normal
// agreement (PlaneParams::agreement_epsilon > 0, the default).
bool usesPlaneMetric(const Params& p);
// Floor of the adaptive gate when RejectionParams::min_distance <= 0: kGateFloorSpacings x the
// target's median nearest-neighbour spacing, with the plane metric at least kPlaneMetricGateFloorM;
// never above the first gate (max_distance).
constexpr double kGateFloorSpacings = 3.0;
constexpr double kPlaneMetricGateFloorM = 1.0;  // m
double defaultGateFloor(const Params& p, double target_spacing_m);
// An adaptive kernel's scale (RobustKernel::scale <= 0) for the current gate: the gate itself with
// the plane metric, a third of it otherwise (p2p, thermo, plain point-to-plane).
double adaptiveKernelScale(const Params& p, double gate_m);
// Neighbours for normals: Params::normal_k, or gicp.k for p2plane and GICP, kOtherNormalK otherwise.
constexpr int kOtherNormalK = 12;
int normalNeighbours(const Params& p);

struct Result {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  bool converged = false;
  int iterations = 0;
  double fitness = 0;      // fraction of source points with an inlier partner
  double inlier_rmse = 0;  // m, over inliers (3-D point distance)
  size_t inliers = 0;
  Matrix6d hessian = Matrix6d::Zero();  // geometric term at the final pose (see header note)
  DegeneracyReport degeneracy;
  double K = 0;            // Thermo-ICP: K used (m^2/degC^2)
  double final_gate_m = 0;  // m: the correspondence gate of the last iteration (adaptive)
  double seconds = 0;      // wall time of the alignment (including tree and normals)
  std::string stop_reason;
};

// One target, many sources: the target's trees (3-D, 4-D), normals, covariances and gradients are
// built once. A source without covariances gets them (GICP) on each align call.
class Registration {
 public:
  explicit Registration(Params params = {});
  ~Registration();
  Registration(Registration&&) noexcept;
  Registration& operator=(Registration&&) noexcept;
  const Params& params() const;
  void setParams(const Params& params);
  // Throws RegistrationError on an empty or invalid cloud.
  void setTarget(const PointCloud& target);
  Result align(const PointCloud& source, const Eigen::Matrix4d& init = Eigen::Matrix4d::Identity());

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Convenience: setTarget + align.
Result registerClouds(const PointCloud& source, const PointCloud& target, const Params& params,
                      const Eigen::Matrix4d& init = Eigen::Matrix4d::Identity());

// Degeneracy analysis of a 6x6 Hessian (twist order above), rotations scaled by scale_m.
DegeneracyReport analyseDegeneracy(const Matrix6d& hessian, double scale_m, const DegeneracyParams& p = {});

// Closed-form rigid transform (Umeyama, no scale) minimising sum w |dst - (R src + t)|^2.
Eigen::Isometry3d umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                          const std::vector<double>* weights = nullptr);

// Twist exponential (rotation first) and the pose error helpers used by tests and experiments.
Eigen::Isometry3d expTwist(const Vector6d& d);
double rotationErrorDeg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B);
double translationError(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B);

// Result as JSON (T_target_source as 16 row-major numbers, converged, iterations, fitness,
// inlier_rmse, inliers, seconds, K, final_gate_m, hessian (36), degeneracy {degenerate, eigenvalues,
// directions [{translation, rotation, is_translation, relative}]}).
rc::io::Json toJson(const Result& r, const std::string& method);

}  // namespace rc::reg
