#include <rc/calibration/pan_bundle.hpp>

#include <rc/geometry/pose.hpp>

#include <cmath>
#include <string>

namespace rc::calibration {

using rc::geometry::Isometry3d;
using Eigen::Vector3d;

std::vector<double> PanBundleOptions::defaultSigmaPans() {
  std::vector<double> q;
  for (double d = -70; d <= 70; d += 10) q.push_back(d * (M_PI / 180.0));  // as the experiment's q * kDeg
  return q;
}

void PanBundleOptions::validate() const {
  auto bad = [](const std::string& what) { throw CalibrationError(CalibrationError::Kind::InvalidInput, "PanBundleOptions." + what); };
  if (!(joint.corner_sigma_px > 0)) bad("joint.corner_sigma_px must be > 0");
  if (!(joint.plane_sigma_m > 0)) bad("joint.plane_sigma_m must be > 0");
  if (!(prior_tilt_sigma_rad >= 0)) bad("prior_tilt_sigma_rad must be >= 0");
  if (!(prior_shift_sigma_m >= 0)) bad("prior_shift_sigma_m must be >= 0");
  if (!(outline_sigma_m > 0) || !(outline_sigma_rad > 0)) bad("outline_sigma_* must be > 0");
  if (bundle_points < 0) bad("bundle_points must be >= 0");
  if (!(pan_reading_sigma_rad >= 0) || !std::isfinite(pan_reading_sigma_rad)) bad("pan_reading_sigma_rad must be finite and >= 0");
  if (view_points < 1) bad("view_points must be >= 1");
  if (!(inset_m >= 0) || !(max_off_m > 0)) bad("inset_m must be >= 0 and max_off_m > 0");
  if (!(max_sigma_m > 0) || !(max_sigma_rad > 0)) bad("max_sigma_* must be > 0");
  if (min_placements < 2) bad("min_placements must be >= 2");
  for (double q : sigma_pan_rad)
    if (!std::isfinite(q)) bad("sigma_pan_rad must be finite");
}

PanBundleResult calibratePanBundle(const rc::geometry::CameraModel& camera, const Board& board, double margin,
                                   const Isometry3d& T_robot_head, const Isometry3d& T_robot_pan,
                                   const Isometry3d& nominal_T_pan_camera,
                                   const std::vector<PanBundlePlacement>& placements, const PanBundleOptions& opt) {
  opt.validate();
  board.validate();
  for (size_t p = 0; p < placements.size(); ++p)
    if (placements[p].views.size() < 2)
      throw CalibrationError(CalibrationError::Kind::InvalidInput,
                             "pan bundle: placement " + std::to_string(p) + " has " +
                                 std::to_string(placements[p].views.size()) + " views, 2 needed");
  PanBundleResult out;
  const Isometry3d T_head_base0 = T_robot_head.inverse() * T_robot_pan;
  const Isometry3d T_base_head = T_robot_pan.inverse() * T_robot_head;
  out.T_pan_camera = nominal_T_pan_camera;
  out.T_head_base = T_head_base0;
  out.T_robot_pan = T_robot_pan;
  out.placements = int(placements.size());

  // The data as the three fits take it.
  std::vector<PanView> views;
  std::vector<BoardPose> known;                      // per placement: the laser's board in the drawn base frame
  std::vector<ImageBoard> view_boards;               // per view
  std::vector<PlaneConstraint> view_planes;          // per view: the laser's board points in the pan head frame
  std::vector<std::vector<Vector3d>> placement_points;  // per placement: the laser's board points (head frame)
  std::vector<PanBoardOutline> placement_outlines;      // per placement: the laser's rectangle (head frame)
  for (size_t p = 0; p < placements.size(); ++p) {
    const LaserBoard& b = placements[p].laser;
    BoardPose bp = b.pose;
    bp.T_sensor_board = T_base_head * b.pose.T_sensor_board;
    known.push_back(bp);
    placement_points.push_back(interiorPoints(b, opt.inset_m, opt.max_off_m, size_t(opt.bundle_points)));
    PanBoardOutline o;
    o.valid = true;
    o.centre_laser = b.pose.T_sensor_board.translation();
    o.axis_laser = b.pose.T_sensor_board.linear().col(0);
    o.normal_laser = b.pose.T_sensor_board.linear().col(2);
    placement_outlines.push_back(o);
    const auto interior = interiorPoints(b, opt.inset_m, opt.max_off_m, size_t(opt.view_points));
    for (const auto& v : placements[p].views) {
      // The pan head's frame at this view: p_head_frame = Rz(-q) * p_base.
      Isometry3d R = Isometry3d::Identity();
      R.linear() = rc::geometry::Rz(-v.pan_rad);
      PlaneConstraint pc;
      pc.normal_camera = v.board.pose.T_sensor_board.linear().col(2);
      pc.d_camera = pc.normal_camera.dot(v.board.pose.T_sensor_board.translation());
      for (const auto& x : interior) pc.laser_points.push_back(R * T_base_head * x);
      view_planes.push_back(std::move(pc));
      view_boards.push_back(v.board);
      PanView pv;
      pv.pan_rad = v.pan_rad;
      pv.placement = int(p);
      pv.corners = v.board.corners;
      views.push_back(std::move(pv));
    }
  }
  out.views = int(views.size());

  // 1, 2. calibratePan with the laser's boards as known poses starts the joint fit.
  try {
    if (out.placements < opt.min_placements)
      throw CalibrationError(CalibrationError::Kind::TooFewPoints,
                             "thermal pan mount: " + std::to_string(out.placements) +
                                 " board placements found by both the camera and the laser, " +
                                 std::to_string(opt.min_placements) + " needed");
    PanOptions po;
    po.nominal_T_pan_camera = nominal_T_pan_camera;
    po.known_boards = known;
    const auto r = calibratePan(camera, board, margin, views, po);
    out.start_rms_px = r.rms_px;
    const auto joint = refineExtrinsicsJoint(camera, r.T_pan_camera.inverse(), jointBoards(board, view_boards, view_planes),
                                             opt.joint);
    out.joint_sigma_m = std::sqrt(joint.covariance.bottomRightCorner<3, 3>().trace());
    out.joint_sigma_rad = std::sqrt(joint.covariance.topLeftCorner<3, 3>().trace());
    if (out.joint_sigma_m > opt.max_sigma_m || out.joint_sigma_rad > opt.max_sigma_rad)
      throw CalibrationError(CalibrationError::Kind::Degenerate,
                             "thermal pan mount: the joint fit's camera 1 sigma " + std::to_string(out.joint_sigma_m * 1e3) +
                                 " mm, " + std::to_string(out.joint_sigma_rad * 1e3) + " mrad exceeds its bound");
    out.T_pan_camera = joint.T_camera_laser.inverse();
    out.joint_rms_px = joint.rms_px;
    out.joint_rms_plane_m = joint.rms_plane_m;
    out.joint_iterations = joint.iterations;
    out.pan_status = "fitted";
    out.pan_fitted = true;
  } catch (const CalibrationError& e) {
    out.pan_status = std::string("refused (") + kindName(e.kind()) + "): " + e.what() + "; the drawing's mount kept";
    if (opt.axis) out.axis_status = "refused (the pan mount was refused)";
    return out;
  }
  if (!opt.axis) return out;

  // 3. The pan table's axis against the laser, started from the joint fit.
  const auto jb = jointBoards(board, view_boards, view_planes);
  std::vector<PanJointView> pv;
  for (size_t k = 0; k < jb.size(); ++k) {
    PanJointView v;
    v.placement = views[k].placement;
    v.pan_rad = views[k].pan_rad;
    v.object_points = jb[k].object_points;
    v.pixels = jb[k].pixels;
    v.T_camera_object = jb[k].T_camera_board;
    pv.push_back(std::move(v));
  }
  PanAxisOptions pao;
  pao.joint = opt.joint;
  pao.prior_tilt_sigma_rad = opt.prior_tilt_sigma_rad;
  pao.prior_shift_sigma_m = opt.prior_shift_sigma_m;
  pao.sigma_pan_rad = opt.sigma_pan_rad;
  pao.pan_reading_sigma_rad = opt.pan_reading_sigma_rad;
  if (opt.outlines) {
    // The laser's rectangle's centre and direction (its size is the conical beam's, not the
    // board's): the corner grid is centred on the board, x along its width.
    pao.outlines = placement_outlines;
    Vector3d c = Vector3d::Zero();
    for (const auto& x : pv.front().object_points) c += x;
    pao.T_object_outline.translation() = c / double(pv.front().object_points.size());
    pao.outline_sigma_m = opt.outline_sigma_m;
    pao.outline_sigma_rad = opt.outline_sigma_rad;
  }
  try {
    const auto pj = refinePanAxisJoint(camera, T_head_base0, out.T_pan_camera, pv, placement_points, pao);
    out.axis = pj;
    if (pj.camera_sigma_m > opt.max_sigma_m || pj.camera_sigma_rad > opt.max_sigma_rad)
      throw CalibrationError(CalibrationError::Kind::Degenerate,
                             "pan axis bundle: the camera's 1 sigma " + std::to_string(pj.camera_sigma_m * 1e3) + " mm, " +
                                 std::to_string(pj.camera_sigma_rad * 1e3) + " mrad exceeds its bound");
    out.T_head_base = pj.T_laser_base;
    out.T_robot_pan = T_robot_head * pj.T_laser_base;
    out.T_pan_camera = pj.T_pan_camera;
    out.axis_status = "fitted";
    out.axis_fitted = true;
  } catch (const CalibrationError& e) {
    out.axis_status = std::string("refused (") + kindName(e.kind()) + "): " + e.what();
  }
  return out;
}

}  // namespace rc::calibration
