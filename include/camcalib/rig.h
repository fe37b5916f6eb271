// Calibration of a rig of cameras: every camera's intrinsics, the pose of every camera
// relative to the reference camera (the first), in one maximum-likelihood solve.
//
//   camcalib::RigObservations rig;
//   rig.frame_names = {"01", "02", ...};           // one per moment the board was still
//   rig.cameras.push_back({"left", {0, 1, ...}, left_views});    // reference first
//   rig.cameras.push_back({"right", {0, 2, ...}, right_views});
//   camcalib::RigOptions options;                  // options.cameras: one for all, or one each
//   camcalib::RigResult result = camcalib::calibrate_rig(rig, options);
//
// Frames: camera c's view k was taken in frame rig.cameras[c].frames[k]; the board stood
// still between the cameras' views of one frame. Frames seen by only some cameras count.
// The unknowns (docs/method.md, "Rigs"): each camera's parameters, T_cam_ref for every
// camera but the reference (whose T_cam_ref is the identity, not a parameter), and
// T_ref_board for every frame in which some camera saw the board; camera c sees board
// point P of frame f at project_c(T_cam_ref(c) * T_ref_board(f) * P).
//
// Initialisation: each camera alone (calibrate(), with its outlier rejection), then each
// camera's pose from the frames it shares with an already placed camera (a robust average
// over those frames, breadth-first over the cameras' connectivity), then a check of every
// frame: a camera whose board pose (carried into the reference camera) is more than 10
// degrees or 25% of the distance off the other cameras' is tried with the corners numbered
// from the other end (the board turned 180 degrees about its centre, when the board points
// map onto themselves under that turn: a chessboard with both inner-corner counts even or
// both odd) and renumbered if that agrees, else its view of the frame is dropped, each
// with a warning naming camera and frame; then the joint solve, the same code as
// calibrate()'s refinement (a single camera is a rig of one: docs/method.md, "Rigs"), with
// outliers rejected per camera (each its own robust sigma; a view mostly outliers, beyond
// its camera's max_outlier_fraction, dropped), the frame poses eliminated (Schur
// complement) so that every step is linear in the number of frames: Gauss-Newton on that
// reduced system, Ceres' Levenberg-Marquardt where a step fails. The covariance takes each
// camera's residuals with that camera's own pixel noise, and gives each camera mrcal's
// mean-pcam block (its projection uncertainty, as one camera's). A camera whose joint RMS is more
// than twice and 0.5 px above its solo RMS gets a warning, and so does a view whose RMS
// over all its points is more than 3 times and 1 px above its solo one (a board or camera
// that moved between the cameras' shots). A rig of one camera is
// calibrate().
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"
#include "camcalib/se3.h"

namespace camcalib {

/// What one camera of the rig saw.
struct RigCameraObservations {
  std::string name;              ///< For messages and outputs ("left", "cam0").
  std::vector<int> frames;       ///< Frame index (into RigObservations::frame_names) per view.
  std::vector<View> views;       ///< Its views, as for calibrate().
};

struct RigObservations {
  std::vector<std::string> frame_names;          ///< One per frame, for messages.
  std::vector<RigCameraObservations> cameras;    ///< The reference camera first.
};

struct RigOptions {
  /// Per camera, as for calibrate() (model, image size, flags, initial guess); one entry
  /// applies to every camera. In the joint solve each camera's points are judged by its
  /// own entry's outlier_threshold (against its own robust sigma); whether outliers are
  /// rejected at all, the tolerances, iterations and threads are the first entry's.
  std::vector<CalibrationOptions> cameras = {CalibrationOptions{}};
  /// Hold every camera's parameters at its initial guess (every camera needs one) and
  /// estimate only the poses: cv::stereoCalibrate's CALIB_FIX_INTRINSIC.
  bool fix_intrinsics = false;
};

struct RigCameraResult {
  std::string name;
  /// The frame of each of its views (RigCameraObservations::frames).
  std::vector<int> frames;
  /// The camera as calibrate() reports one, from the joint solve: parameters, their
  /// standard deviations and covariance (the frame poses and the other cameras' parameters
  /// eliminated), per-view residuals and RMS, views' T_cam_board = T_cam_ref * T_ref_board,
  /// pixel_noise_px this camera's own sigma in the joint solve (unbiased also when the
  /// cameras' noise differs: the expected SSR of each camera solved for every sigma, when
  /// every solved variance is positive; else SSR_c / dof_c, its share of the degrees of
  /// freedom; the
  /// covariance takes each camera's residuals with its own sigma, docs/method.md "Rigs").
  /// camera_frame_covariance is
  /// empty: projection_uncertainty() is not available for a rig camera (not ok).
  CalibrationResult calibration;
  /// Reference camera to this camera: p_cam = T_cam_ref * p_ref; translation in board units.
  SE3 T_cam_ref;
  /// Covariance of the error of T_cam_ref as [dphi (rad, rotation vector, left); dt
  /// (board units)]; zero for the reference camera.
  Eigen::Matrix<double, 6, 6> T_cam_ref_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  /// Standard deviations [rotation x y z in degrees; translation x y z in board units].
  Vector6d T_cam_ref_std_dev = Vector6d::Zero();
  double rms_px = 0.0;   ///< Over this camera's inliers in the joint solve.
};

struct RigFrameResult {
  std::string name;
  bool used = false;         ///< Seen (with a used view) by at least one camera.
  SE3 T_ref_board;           ///< Board to reference camera, when used.
  int num_cameras = 0;       ///< Cameras whose view of the frame was used.
  double rms_px = 0.0;       ///< Over the inliers of every camera in this frame.
};

struct RigResult {
  Status status = Status::kInvalidInput;
  std::string message;
  std::vector<std::string> warnings;
  std::vector<RigCameraResult> cameras;  ///< In input order.
  std::vector<RigFrameResult> frames;    ///< In input order.
  double rms_px = 0.0;   ///< Over every camera's inliers.
  int num_points = 0;    ///< Inliers in the joint solve.
  int num_free_parameters = 0;
  int iterations = 0;
  bool converged = false;
  double seconds = 0.0;
  bool ok() const { return status == Status::kSuccess; }
};

/// Calibrates the rig. Never throws on bad data and never returns NaN. Cameras not
/// connected to the reference through shared frames: Status::kDisconnectedCameras, naming
/// them and the cameras they are cut off from.
RigResult calibrate_rig(const RigObservations& observations, const RigOptions& options = {});

}  // namespace camcalib
