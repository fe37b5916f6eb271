// The calibration entry point: views of a planar target in, a calibrated camera out.
//
//   std::vector<camcalib::View> views = ...;     // board points + detected pixels
//   camcalib::CalibrationOptions options;         // defaults: zero skew, k1 k2 k3 p1 p2
//   camcalib::CalibrationResult result = camcalib::calibrate(views, options);
//   if (!result.ok()) { std::cerr << result.message << "\n"; }
//
// The pipeline is Zhang's (TPAMI 2000): a homography per view, the intrinsics in closed
// form, a pose per view, the distortion by linear least squares, then a joint
// maximum-likelihood refinement with Ceres (docs/method.md). Nothing here prints, reads
// files or throws on bad input: every failure comes back as a Status and a message.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/camera.h"
#include "camcalib/models/models.h"
#include "camcalib/se3.h"

namespace camcalib {

/// One image of the planar target. The board is the plane Z = 0 of the board frame.
struct View {
  std::string name;                          ///< For messages, e.g. the file name.
  std::vector<Eigen::Vector2d> board_points;  ///< (X, Y) on the board, any unit.
  std::vector<Eigen::Vector2d> image_points;  ///< (u, v) pixels, same order and size.
};

/// Which parameters are estimated and how; the flags mirror cv::calibrateCamera's.
/// Views needed: 2 (zero skew), 3 (free skew), 1 with a known principal point
/// (fix_principal_point, zero skew) or an initial guess.
struct CalibrationOptions {
  /// The lens model (camcalib/models/models.h); pinhole-radtan unless told otherwise.
  CameraModel model = CameraModel::kPinholeRadtan;
  bool estimate_skew = false;  ///< Free skew needs 3 views (zero skew: 2).
  /// The model's coefficients to estimate, by name ("k1", "p2", "xi", ...: the model's
  /// parameter names after skew); the others stay 0 (or at the guess's value, or at the
  /// model's initial value). Not set: all of them. A name the model does not have is
  /// kInvalidInput.
  std::optional<std::vector<std::string>> coefficients;
  /// Hold (cx, cy): at the guess if given, else at the image centre
  /// ((width - 1) / 2, (height - 1) / 2), which needs the image size.
  bool fix_principal_point = false;
  /// Hold fx / fy: at the guess's ratio if given, else at `aspect_ratio`.
  bool fix_aspect_ratio = false;
  double aspect_ratio = 1.0;  ///< fx / fy (dimensionless) for fix_aspect_ratio.
  /// Hold fx and fy at the guess's values (needs `initial_guess`).
  bool fix_focal_length = false;
  /// Start the refinement from this camera instead of the closed form (like
  /// CALIB_USE_INTRINSIC_GUESS); poses still come from the closed form given it (above 200
  /// views the refinement first fits a sample of them from it: docs/method.md). Its model
  /// must be `model`.
  std::optional<Camera> initial_guess;
  /// Image size in pixels, 0 when unknown; copied into the result's camera.
  int image_width = 0;
  int image_height = 0;

  /// Outliers (docs/method.md, "Outliers"): robust first solves (Huber weights at
  /// `huber_threshold` robust sigmas), then every point whose residual norm exceeds
  /// `outlier_threshold` robust sigmas is rejected, and a plain least-squares solve on the
  /// inliers gives the result, so that on clean data it is the maximum-likelihood one.
  /// The robust sigma is the per-axis noise estimated from the median residual norm
  /// (median |r| / sqrt(2 ln 2) for Gaussian noise), never below 0.01 px.
  bool reject_outliers = true;
  double outlier_threshold = 5.0;  ///< In robust sigmas.
  double huber_threshold = 3.0;    ///< In robust sigmas.
  /// A view is dropped (with a warning) when more than this fraction of its points
  /// are outliers.
  double max_outlier_fraction = 0.5;

  // Solver.
  int max_iterations = 100;
  /// 0 (the default): camcalib's passes over the views on all cores and Ceres' solver on
  /// one, so that the same input gives the same bits on any machine. N > 0: N threads for
  /// both; with N > 1 Ceres sums in thread order and results may differ between runs in the
  /// last digits (about 1e-12 relative).
  int num_threads = 0;
  /// Ceres' relative tolerances; tight enough that two correct solvers agree to 1e-6.
  double function_tolerance = 1e-15;
  double gradient_tolerance = 1e-14;
  double parameter_tolerance = 1e-12;
};

/// The outcome of calibrate(); every failure comes with a message saying what to change.
enum class Status {
  kSuccess = 0,        ///< Calibrated; every field of the result is valid.
  kInvalidInput,       ///< Non-finite or mismatched points, bad options.
  kTooFewViews,        ///< Fewer usable views than the model needs.
  kTooFewPoints,       ///< Views with fewer than 4 points (too few usable views remain).
  kCollinearPoints,    ///< Views whose points lie on a line (too few usable views remain).
  kDegenerateViews,    ///< Views all parallel, or intrinsics not determined by the data.
  kNoConvergence,      ///< The refinement did not converge.
  /// Rig cameras not connected to the reference through shared frames (camcalib/rig.h).
  kDisconnectedCameras,
};

/// "success", "invalid input", "too few views", ...
const char* status_name(Status status);

/// An intermediate stage of the pipeline and the RMS it reaches, for verbose output.
struct StageReport {
  /// "homographies", "closed form", "distortion", "least squares", then with outliers
  /// "robust passes" (when many) and "inliers (...)", and last "refinement" (the result).
  std::string name;
  double rms_px = 0.0;
};

struct ViewResult {
  std::string name;
  bool used = false;        ///< False when the view was rejected (see `problem`).
  std::string problem;      ///< Why the view was rejected, empty when used.
  /// Board to camera, translation in board units (those of View::board_points); valid
  /// when used.
  SE3 T_cam_board;
  int num_points = 0;        ///< All points of the view, outliers included.
  int num_outliers = 0;      ///< Points rejected as outliers.
  double rms_px = 0.0;       ///< Per point, over this view's inliers.
  /// Per point, over all of this view's points, outliers included (what the view's
  /// corners look like before anything was removed).
  double rms_all_px = 0.0;
  /// Observed minus projected pixel, one per point of the view, outliers included
  /// (empty when the view was not used).
  std::vector<Eigen::Vector2d> residuals;
  /// Indices (into the view's points) of the outliers, ascending.
  std::vector<int> outlier_indices;
};

/// What calibrate() found. On failure, `status`, `message`, `warnings` and the per-view
/// `name`/`problem` are valid; the numbers hold whatever stage was reached (always finite).
struct CalibrationResult {
  Status status = Status::kInvalidInput;
  /// What went wrong and what to change; a summary on success.
  std::string message;
  /// Non-fatal problems, e.g. views that were skipped.
  std::vector<std::string> warnings;

  Camera camera;
  std::vector<ViewResult> views;  ///< One per input view, in input order.

  /// sqrt(sum |r|^2 / points) over the inliers: the value cv::calibrateCamera returns.
  double rms_px = 0.0;
  /// The same over every point of the used views, outliers included.
  double rms_all_px = 0.0;
  /// The points of the used views: num_points_all = num_points + num_outliers (those of
  /// skipped views are in no count; their ViewResult keeps its own). The summary, the JSON
  /// ("points", "inliers", "outliers") and the report show these three numbers.
  int num_points_all = 0;    ///< Every point of the used views, outliers included.
  int num_points = 0;        ///< Inlier points of the used views (those in the final fit).
  int num_outliers = 0;      ///< Points of the used views rejected as outliers.
  int num_used_views = 0;
  /// Robust per-axis noise estimate (px) from the robust solve, the unit of
  /// outlier_threshold; 0 without rejection. Not pixel_noise_px: it comes from the median
  /// residual of the robust fit, before the outliers were removed.
  double robust_sigma_px = 0.0;

  /// Which of the camera's parameters (camera.param_name(i)) were estimated.
  std::array<bool, kMaxCameraParams> estimated{};
  /// Standard deviation of each camera parameter from the covariance
  /// sigma^2 (J^T J)^-1 with sigma^2 = SSR / (2 N - p); 0 for held parameters; as many as
  /// the camera has. Units: pixels for fx, fy, cx, cy, skew; the coefficients' own.
  CameraParams std_dev;
  /// Covariance of the camera parameters (poses eliminated), zero rows for held ones.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxCameraParams,
                kMaxCameraParams>
      covariance;
  /// p: estimated camera parameters + 6 per used view (without a coefficient that ended on
  /// its first-order null value, which J^T J does not see: the warning says so).
  int num_free_parameters = 0;
  /// The per-axis pixel noise sigma = sqrt(SSR / (2 N - p)) (px) that scales `covariance`
  /// and projection_uncertainty() (camcalib/uncertainty.h); 0 without redundancy.
  double pixel_noise_px = 0.0;
  /// Covariance per unit pixel variance of the camera parameters (first num_params()
  /// rows, zero for held ones) jointly with the mean twist [rho; phi] of the board poses
  /// (left perturbation of T_cam_board, rho in board units): (n + 6) x (n + 6), the input
  /// of projection_uncertainty() ("mean-pcam", docs/method.md). Empty on failure.
  Eigen::MatrixXd camera_frame_covariance;

  std::vector<StageReport> stages;
  /// Of every solve over all the views (Ceres' and Gauss-Newton's, outlier rounds
  /// included; the sample's fit is in `stages`).
  int iterations = 0;
  bool converged = false;
  /// How the last solve ended: Ceres' termination message, or Gauss-Newton's.
  std::string solver_message;
  double initial_rms_px = 0.0;  ///< Before the refinement.
  double seconds = 0.0;         ///< Wall time of calibrate().

  bool ok() const { return status == Status::kSuccess; }
  /// Names of the estimated parameters, in the camera's parameter order.
  std::vector<std::string> estimated_names() const;
};

/// Calibrates one camera from views of a planar target. Never throws on bad data and never
/// returns NaN. Reentrant: calls from several threads on different data are independent.
CalibrationResult calibrate(const std::vector<View>& views,
                            const CalibrationOptions& options = {});

}  // namespace camcalib
