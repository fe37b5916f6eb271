// Saying when something is wrong with a calibration that succeeded: warnings about the
// outliers, distortion that folds inside the image, parameters the data do not
// determine, and the coverage of the image and of the tilts (docs/method.md, "Warnings").
#pragma once

#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"

namespace camcalib::detail {

/// Appends one line per problem found to result->warnings. `reduced_S`: the reduced
/// system of the final fit (k x k, the free directions `basis`), for its near-null
/// directions. Each check is a separate function below, testable alone.
void add_diagnostics(const std::vector<View>& views, const Eigen::MatrixXd& reduced_S,
                     const Eigen::MatrixXd& basis, CalibrationResult* result);

/// Rejection that looks like misfit or bad detection; empty when it does not.
std::string outlier_warning(const std::vector<View>& views, const CalibrationResult& result);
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
