// The refinement with outlier rejection of the joint problem (joint.h: one camera, or a rig
// of them; docs/method.md, "Outliers"): least squares first; robust passes (IRLS, Huber
// weights) when outliers are many; then points beyond the threshold are rejected and the
// fit repeated on the inliers until the set of inliers no longer changes (a fixed point:
// every inlier is within the threshold of the final fit, every rejected point beyond it).
// Each camera has its own robust sigma and threshold. Views that are mostly outliers are
// dropped.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"
#include "pipeline/covariance.h"
#include "pipeline/joint.h"

namespace camcalib::detail {

/// Corner detectors are never better than this; it keeps noise-free data from having every
/// point rejected against a zero sigma.
constexpr double kMinRobustSigmaPx = 0.01;
/// The most rounds of reject-and-refit before the inlier set is taken as it is. A variable
/// only so that tests can reach the last round; nothing else changes it.
inline int max_rejection_rounds = 10;
/// Above this many frames the refinement may start from a fit of a spread sample of them
/// (outliers.cc, docs/method.md "Many views: a sample first"). A variable only so that
/// tests can compare with the path without the sample; nothing else changes it.
inline size_t sample_start_above = 200;

/// How the refinement starts.
enum class RefinementStart {
  /// From an initialisation (the closed form, a focal search): the loose Ceres solve first,
  /// above sample_start_above frames from a fit of a sample of them.
  kInitialised,
  /// From a point next to the minimum (a rig's cameras each at their own minimum):
  /// Gauss-Newton first, Ceres only where it fails.
  kNearMinimum,
};

/// A view dropped because most of its points are outliers.
struct DroppedView {
  int camera = 0;
  int view = 0;  ///< Into the camera's views.
  int frame_id = 0;
  std::string problem;
  int num_outliers = 0;
  std::vector<int> outlier_indices;
  double rms_all_px = 0.0;
  std::vector<Eigen::Vector2d> residuals;
  SE3 T_cam_board;
};

struct RefinementOutcome {
  bool ok = false;
  Status status = Status::kSuccess;  ///< Why not, when !ok.
  std::string problem;
  /// The reduced system at the final point, when the last step computed it.
  std::optional<JointSystem> final_system;
  int iterations = 0;
  bool converged = false;
  std::string solver_message;
  std::vector<StageReport> stages;
  std::vector<std::string> warnings;
  std::vector<double> robust_sigma_px;  ///< Per camera; 0 where rejection did not run.
  std::vector<DroppedView> dropped;
};

/// Refines the problem's cameras, camera poses and frame poses; views dropped on the way
/// are removed from it (and frames left without a view). `solver`: the tolerances,
/// iterations, threads and whether to reject outliers.
RefinementOutcome refine_with_outliers(const CalibrationOptions& solver, RefinementStart start,
                                       JointProblem* problem);

/// RMS per point over the problem's inliers.
double joint_rms(const JointProblem& problem, int num_threads = 1);

}  // namespace camcalib::detail
