// Step 4 of Zhang's method: the distortion by linear least squares, K and poses fixed.
// Internal to camcalib (src/, not installed); users call calibrate() (camcalib/calibrate.h).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "camcalib/camera.h"
#include "camcalib/se3.h"

namespace camcalib {

/// One view's data for the linear distortion solve; the pointers must outlive the call.
struct DistortionInitView {
  const std::vector<Eigen::Vector2d>* board_points = nullptr;
  const std::vector<Eigen::Vector2d>* image_points = nullptr;
  SE3 T_cam_board;
};

/// Solves for the coefficients flagged in `estimate` (order k1 k2 k3 p1 p2); the others
/// are 0. Every residual (observed normalised point minus ideal one) is linear in them
/// (docs/method.md, step 4). Returns false, and zeros, when the system is rank-deficient.
bool distortion_linear(const Eigen::Matrix3d& K, const std::vector<DistortionInitView>& views,
                       const std::array<bool, 5>& estimate, Distortion* distortion);

}  // namespace camcalib
