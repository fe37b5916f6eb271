// The reprojection cost of one camera's view of one frame in a rig: the board point P
// seen by camera c in frame f is project_c(T_cam_ref * T_ref_board * P) (docs/method.md,
// "Rigs"). It is the single camera's cost (ViewReprojectionCost) at the composed pose
// T_cam_board = T_cam_ref * T_ref_board, with the chain rule through the composition:
// one projection cost for one camera and for a rig. Internal (src/), not part of the
// installed interface.
#pragma once

#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "camcalib/models/models.h"
#include "pipeline/cost.h"

namespace camcalib {

/// T_a_c = T_a_b * T_b_c on the 7-vectors [qx qy qz qw tx ty tz] of SE3Manifold, in the
/// arithmetic of ReprojectionCost's rotation (R(q) p = p + 2 w (v x p) + 2 v x (v x p),
/// q = (w, v)): q_ac = q_ab q_bc (not renormalised: unit to rounding for unit inputs),
/// t_ac = R(q_ab) t_bc + t_ab. `J_ab` and `J_bc`, if not null, receive the 7 x 7 row-major
/// Jacobians of T_a_c's 7-vector w.r.t. each input's. Along the manifold (unit
/// quaternions) the composition is exact, so (d cost / d T_a_c) J_ab PlusJacobian(T_a_b) is
/// the cost's derivative w.r.t. T_a_b's tangent.
void compose_pose_parameters(const double* T_ab, const double* T_bc, double* T_ac, double* J_ab,
                             double* J_bc);

/// Parameters: the camera's (model's count), T_cam_ref and T_ref_board as 7-vectors.
/// Residuals: 2 per point, projected minus observed, each scaled by its sqrt weight, exactly
/// ViewReprojectionCost's at T_cam_board = T_cam_ref * T_ref_board; the pose Jacobians are
/// its pose Jacobian times those of the composition (ambient, as Ceres multiplies them by
/// SE3Manifold::PlusJacobian). The reference camera's views use ViewReprojectionCost itself
/// (T_cam_ref is the identity, not a parameter).
class RigViewCost final : public ceres::CostFunction {
 public:
  RigViewCost(CameraModel model, const std::vector<Eigen::Vector2d>& board_points,
              const std::vector<Eigen::Vector2d>& image_points);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  /// sqrt(w_i) per point, those of the single camera's cost.
  std::vector<double>& sqrt_weights() { return view_.sqrt_weights(); }

 private:
  ViewReprojectionCost view_;
  int num_points_;
};

}  // namespace camcalib
