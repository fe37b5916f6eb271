// How different two calibrations of one camera are where it matters, as mrcal 2.2's
// projection_diff: a grid of pixels is unprojected through A, the rotation (at infinity;
// a full transform at a finite distance) that best maps A's rays onto B's is fitted in a
// central region with mrcal's robust cost, and the difference is
// |project_B(R p_A + t) - q| at every grid pixel (docs/method.md, "Comparing calibrations").
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/camera.h"

namespace camcalib {

struct CompareOptions {
  /// Grid columns over the image (mrcal's gridn_width); rows keep the pixels square-ish:
  /// round(height / width * columns).
  int grid_columns = 60;
  /// Distance of the points along A's rays (A's units); infinity: directions, rotation only.
  double distance = std::numeric_limits<double>::infinity();
  /// The fit uses the grid pixels within this radius of the image centre; <= 0: mrcal's
  /// default without uncertainties, min(width, height) / 6.
  double focus_radius_px = 0.0;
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
  int fitted_points = 0;  ///< Grid pixels in the focus region used by the fit.
};

/// A and B must have the same, known, image size.
CameraDifference compare_cameras(const Camera& a, const Camera& b, const CompareOptions& options = {});

}  // namespace camcalib
