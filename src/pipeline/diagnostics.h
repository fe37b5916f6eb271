// Saying when something is wrong with a calibration that succeeded: warnings about the
// outliers, distortion that folds inside the image, parameters the data do not
// determine, and the coverage of the image and of the tilts (docs/method.md, "Warnings").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"

namespace camcalib::detail {

/// Appends one line per problem found to result->warnings. `reduced_S`: the reduced
/// system of the final fit (k x k, the free directions `basis`), for its near-null
/// directions. Each check is a separate function below, testable alone.
void add_diagnostics(const std::vector<View>& views, const Eigen::MatrixXd& reduced_S,
                     const Eigen::MatrixXd& basis, CalibrationResult* result);

/// Estimated parameters at (within a thousandth of the range of) a bound of their model's
/// valid range (ModelInfo::param_ranges): one line each, naming the parameter and the bound
/// and suggesting the other models.
std::vector<std::string> bound_warnings(const CalibrationResult& result);
/// Rejection that looks like misfit or bad detection; empty when it does not. With
/// `model_at_bound` (bound_warnings() said something) the rejection concentrated in a few
/// views is put down to the model, not to the detections.
std::string outlier_warning(const std::vector<View>& views, const CalibrationResult& result,
                            bool model_at_bound = false);
/// Distortion that folds inside the image (needs the image size); empty when it does not.
std::string folding_warning(const Camera& camera);
/// Parameters not determined by the data.
std::vector<std::string> determination_warnings(const CalibrationResult& result,
                                                const Eigen::MatrixXd& reduced_S,
                                                const Eigen::MatrixXd& basis);
/// Standard deviations the linearisation does not describe: the cost one standard
/// deviation away along the least determined direction of the covariance (its correlation
/// matrix's largest eigenvector), measured on at most kLinearityViews of the views,
/// against what the quadratic model of the reduced system predicts (docs/method.md,
/// "Warnings"). Empty when the two agree within a factor of 1.5 on both sides.
std::string linearity_warning(const std::vector<View>& views, const CalibrationResult& result,
                              const Eigen::MatrixXd& basis);
/// The views linearity_warning measures on (spread over the used views).
constexpr size_t kLinearityViews = 20;
/// Coverage of the image by the corners, and of the tilts by the views.
std::vector<std::string> coverage_warnings(const std::vector<View>& views,
                                           const CalibrationResult& result);

}  // namespace camcalib::detail
