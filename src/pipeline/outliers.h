// The refinement with outlier rejection (docs/method.md, "Outliers"): least squares first;
// robust passes (IRLS, Huber weights) when outliers are many; then points beyond the
// threshold are rejected and the fit repeated on the inliers until the set of inliers no
// longer changes (a fixed point: every inlier is within the threshold of the final fit,
// every rejected point beyond it). Views that are mostly outliers are dropped.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"
#include "pipeline/covariance.h"
#include "pipeline/views.h"

namespace camcalib::detail {

/// Corner detectors are never better than this; it keeps noise-free data from having every
/// point rejected against a zero sigma.
constexpr double kMinRobustSigmaPx = 0.01;
/// The most rounds of reject-and-refit before the inlier set is taken as it is.
constexpr int kMaxRejectionRounds = 10;
/// Above this many usable views the refinement starts from a fit of a spread sample of
/// them (outliers.cc, docs/method.md "Many views: a sample first"). A variable only so that
/// tests can compare with the path without the sample; nothing else changes it.
inline size_t sample_start_above = 200;

struct RefinementOutcome {
  bool ok = false;
  Status status = Status::kSuccess;  ///< Why not, when !ok.
  std::string problem;
  /// The reduced system at the final point, when the last step computed it.
  std::optional<ReducedSystem> final_system;
};

/// Refines `camera` and the poses of `usable` (views dropped on the way are removed from
/// it), filling the result's solver fields, robust sigma, stages, warnings and the
/// dropped views' entries.
RefinementOutcome refine_with_outliers(const std::vector<View>& views,
                                       const CalibrationOptions& options,
                                       const Eigen::MatrixXd& basis, int needed_views,
                                       std::vector<UsableView>* usable, ModelParams* camera,
                                       CalibrationResult* result);

}  // namespace camcalib::detail
