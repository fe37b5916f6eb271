// The reprojection cost of one camera's view of one frame in a rig: the board point P
// seen by camera c in frame f is project_c(T_cam_ref * T_ref_board * P) (docs/method.md,
// "Rigs"). Internal (src/), not part of the installed interface.
#pragma once

#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "camcalib/models/models.h"

namespace camcalib {

/// Parameters: the camera's (model's count), T_cam_ref and T_ref_board as 7-vectors
/// [qx qy qz qw tx ty tz]. Residuals: 2 per point, projected minus observed, each scaled by
/// its sqrt weight. The pose Jacobians are d r / d delta (left perturbations, as for
/// SE3Manifold) times SE3Manifold::MinusJacobian, a left inverse of its PlusJacobian, so
/// that Ceres' product with PlusJacobian is exactly d r / d delta:
///   d P_cam / d delta_cam_ref   = [ I, -[P_cam]_x ]
///   d P_cam / d delta_ref_board = R_cam_ref [ I, -[P_ref]_x ]
/// The reference camera's views use ViewReprojectionCost (T_cam_ref is the identity).
class RigViewCost final : public ceres::CostFunction {
 public:
  RigViewCost(CameraModel model, const std::vector<Eigen::Vector2d>& board_points,
              const std::vector<Eigen::Vector2d>& image_points);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  std::vector<double>& sqrt_weights() { return sqrt_weights_; }

 private:
  CameraModel model_;
  int num_params_;
  std::vector<Eigen::Vector4d> points_;  // (X, Y, u, v)
  std::vector<double> sqrt_weights_;
};

}  // namespace camcalib
