// Step 1 of Zhang's method: the homography of each view, s [u v 1]^T = H [X Y 1]^T.
// Internal to camcalib (src/, not installed); users call calibrate() (camcalib/calibrate.h).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace camcalib {

struct HomographyResult {
  bool ok = false;
  std::string problem;            ///< Why it failed, when !ok.
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  ///< Normalised so that H(2,2) = 1 when possible, |H|_F otherwise.
  double rms_px = 0.0;            ///< Geometric RMS of the transfer error, per point.
};

/// Normalised DLT (Hartley: centroid at the origin, mean distance sqrt(2)) on at least 4
/// correspondences, then `refine_iterations` Gauss-Newton steps on the geometric error
/// in the image. Fails (ok == false) with fewer than 4 points, non-finite input, board
/// points or image points (nearly) on one line, or a rank-deficient system.
HomographyResult estimate_homography(const std::vector<Eigen::Vector2d>& board_points,
                                     const std::vector<Eigen::Vector2d>& image_points,
                                     int refine_iterations = 5);

/// True when the points are (nearly) collinear: the smaller eigenvalue of their 2x2
/// scatter matrix is below `relative_threshold` times the larger one.
bool points_are_collinear(const std::vector<Eigen::Vector2d>& points,
                          double relative_threshold = 1e-8);

}  // namespace camcalib
