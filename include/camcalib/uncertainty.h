// How far off a projected pixel may be: the projection uncertainty of a calibration,
// propagated from the noise of all corners through the solution as mrcal 2.2 does
// (mrcal.projection_uncertainty, "mean-pcam"; docs/method.md, "Projection uncertainty").
//
//   camcalib::CalibrationResult result = camcalib::calibrate(views, options);
//   camcalib::ProjectionUncertainty u =
//       camcalib::projection_uncertainty(result, {320.0, 240.0});   // at infinity
//   if (u.ok) std::cout << u.worst_sigma_px << " px\n";
#pragma once

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"

namespace camcalib {

/// Where the ray observed at a pixel projects, under the noise of the calibration.
struct ProjectionUncertainty {
  bool ok = false;  ///< False when the pixel does not unproject or the result has no covariance.
  /// 2x2 covariance of the projected pixel (px^2).
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  /// sqrt of its largest eigenvalue: the worst-direction 1-sigma (px).
  double worst_sigma_px = 0.0;
};

/// The uncertainty of re-projecting the point seen at `pixel` at `distance` from the
/// camera centre (along the ray, in the board's units; infinity: the direction only):
/// sigma^2 J C J^T with C = result.camera_frame_covariance, sigma = result.pixel_noise_px
/// and J the derivative of the pixel with respect to the camera parameters and the mean
/// twist of the board poses (the camera frame moves with the boards). Not ok for a
/// failed result, a pixel outside the valid region, or a distance that is not positive.
ProjectionUncertainty projection_uncertainty(
    const CalibrationResult& result, const Eigen::Vector2d& pixel,
    double distance = std::numeric_limits<double>::infinity());

/// Worst-direction 1-sigma on the grid of pixels (j * step_px, i * step_px), j < columns,
/// i < rows, covering the image.
struct UncertaintyGrid {
  double distance = std::numeric_limits<double>::infinity();
  int step_px = 0;
  int columns = 0;
  int rows = 0;
  /// Row-major, rows x columns; -1 where the pixel does not unproject.
  std::vector<double> values_px;
  double centre_px = -1.0;  ///< At the image centre ((w - 1) / 2, (h - 1) / 2); -1 if none.
  double median_px = -1.0;  ///< Over the grid points that have a value; -1 if none.
  double max_px = -1.0;
};

/// The grid over the result's image (its size must be known; empty grid otherwise), with
/// about `target_columns` columns (the step is a whole number of pixels, at least 1).
UncertaintyGrid projection_uncertainty_grid(
    const CalibrationResult& result, double distance = std::numeric_limits<double>::infinity(),
    int target_columns = 40);

}  // namespace camcalib
