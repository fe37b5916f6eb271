// How different two calibrations of one camera are where it matters, as mrcal 2.2's
// projection_diff: a grid of pixels is unprojected through A, the rotation (at infinity;
// a full transform at a finite distance) that best maps A's rays onto B's is fitted with
// mrcal's robust cost, weighted by the two projection uncertainties when both are known
// (over the whole image) or else in a central region, and the difference is
// |project_B(R p_A + t) - q| at every grid pixel (docs/method.md, "Comparing calibrations").
//
//   camcalib::CameraDifference d = camcalib::compare_calibrations(result_a, result_b);
//   if (d.ok) std::cout << d.median_px << " px (" << (d.weighted ? "weighted" : "central") << ")\n";
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"
#include "camcalib/camera.h"
#include "camcalib/uncertainty.h"

namespace camcalib {

/// The worst-direction 1-sigma projection uncertainty (px) of one camera at a pixel, for
/// points at the comparison's distance (ProjectionUncertainty::worst_sigma_px). A value
/// that is not positive and finite means "unknown there": that pixel gets weight 0.
using UncertaintyAt = std::function<double(const Eigen::Vector2d& pixel)>;

struct CompareOptions {
  /// Grid columns over the image (mrcal's gridn_width); rows keep the pixels square-ish:
  /// round(height / width * columns).
  int grid_columns = 60;
  /// Distance of the points along A's rays (A's units); infinity: directions, rotation only.
  double distance = std::numeric_limits<double>::infinity();
  /// The fit uses the grid pixels within this radius of the image centre; <= 0: mrcal's
  /// default, min(width, height) / 6 without uncertainties, the whole image with them.
  double focus_radius_px = 0.0;
  /// When both are set, the fit is weighted as mrcal's projection_diff(use_uncertainties=
  /// True): each grid pixel's residual (2 (1 - cos th), before the robust loss) is
  /// multiplied by w = 1 / (sigma_A sigma_B)^2, the two uncertainties at that pixel. mrcal
  /// squares its weight 1 / (sigma_A sigma_B) "to discount the uncertain regions even
  /// more"; the weight scales the residual, so the loss sees w^2 th^4. Both must be at
  /// `distance`. When either is empty, the fit is over the central region, unweighted.
  UncertaintyAt uncertainty_a;
  UncertaintyAt uncertainty_b;
  /// Iterations of the fit before it gives up (CameraDifference::converged is then false).
  int max_iterations = 200;
};

struct CameraDifference {
  bool ok = false;
  std::string problem;  ///< Why not ok.
  /// The fitted transform from A's camera frame to B's (p_B = R p_A + t; t = 0 at infinity).
  Eigen::Matrix3d R_b_a = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_b_a = Eigen::Vector3d::Zero();
  int columns = 0;
  int rows = 0;
  /// The grid pixel (j, i) is (j * (width - 1) / (columns - 1), i * (height - 1) / (rows - 1)).
  /// Row-major |project_B(R p_A + t) - q| (px), -1 where A or B cannot (un)project.
  std::vector<double> difference_px;
  double median_px = 0.0;  ///< Over the grid pixels with a value.
  double p95_px = 0.0;
  double max_px = 0.0;
  int fitted_points = 0;  ///< Grid pixels in the focus region used by the fit (weight > 0).
  /// The fit was weighted by the two uncertainties (else: unweighted, central region).
  bool weighted = false;
  /// Radius about the image centre of the grid pixels the fit used (px); infinity for the
  /// whole image (weighted without an explicit radius; mrcal's max(width, height) * 100).
  double focus_radius_px = 0.0;
  /// False when the fit stopped at CompareOptions::max_iterations before converging: the
  /// differences are then those of where it stopped (an upper bound of the converged ones
  /// only approximately), and calib_app compare warns.
  bool converged = true;
};

/// A and B must have the same, known, image size.
CameraDifference compare_cameras(const Camera& a, const Camera& b, const CompareOptions& options = {});

/// compare_cameras(a.camera, b.camera) weighted by both results' projection uncertainty
/// (projection_uncertainty() at each grid pixel, at options.distance) when both have one
/// (a covariance and an estimate of the pixel noise), else over the central region.
/// Uncertainties already in `options` are replaced.
CameraDifference compare_calibrations(const CalibrationResult& a, const CalibrationResult& b,
                                      CompareOptions options = {});

/// The uncertainty of a grid (UncertaintyGrid, e.g. read from a calibration file) at any
/// pixel: bilinear between its four neighbours (pixels beyond the last grid column or row
/// take the edge's value); -1 where a neighbour has none or the grid is empty.
double uncertainty_at(const UncertaintyGrid& grid, const Eigen::Vector2d& pixel);

}  // namespace camcalib
