// Step 3 of Zhang's method: the pose of the board in each view from its homography.
// Internal to camcalib (src/, not installed); users call calibrate() (camcalib/calibrate.h).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "camcalib/se3.h"

namespace camcalib {

/// T_cam_board from H = lambda K [r1 r2 t]: lambda is the mean of 1/|K^-1 h1| and
/// 1/|K^-1 h2|, its sign puts the view's board points in front of the camera (the
/// centroid of `board_points`, the points H was estimated from, has positive depth; the
/// board origin may be far from them and behind the camera), and R is the rotation
/// nearest [r1 r2 r1 x r2] in the Frobenius norm (SVD, det = +1). The result does not
/// depend on where the board's origin is. With no `board_points`, the origin decides
/// (t_z > 0). K must be invertible and H a homography of a visible board (as from
/// estimate_homography); for a degenerate H the result is meaningless (and may be
/// non-finite): calibrate() checks.
SE3 pose_from_homography(const Eigen::Matrix3d& K, const Eigen::Matrix3d& H,
                         const std::vector<Eigen::Vector2d>& board_points);

}  // namespace camcalib
