#include "pipeline/rig_cost.h"

#include <Eigen/Dense>

#include "camcalib/se3.h"
#include "pipeline/cost.h"

namespace camcalib {

RigViewCost::RigViewCost(CameraModel model, const std::vector<Eigen::Vector2d>& board_points,
                         const std::vector<Eigen::Vector2d>& image_points)
    : model_(model), num_params_(model_info(model).num_params) {
  points_.reserve(board_points.size());
  for (size_t i = 0; i < board_points.size(); ++i) {
    points_.emplace_back(board_points[i].x(), board_points[i].y(), image_points[i].x(),
                         image_points[i].y());
  }
  sqrt_weights_.assign(points_.size(), 1.0);
  set_num_residuals(static_cast<int>(2 * points_.size()));
  mutable_parameter_block_sizes()->push_back(num_params_);
  mutable_parameter_block_sizes()->push_back(7);
  mutable_parameter_block_sizes()->push_back(7);
}

bool RigViewCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  const double* params = parameters[0];
  const SE3 T_cam_ref = SE3::from_parameters(parameters[1]);
  const SE3 T_ref_board = SE3::from_parameters(parameters[2]);
  const Eigen::Matrix3d R_cam_ref = T_cam_ref.rotation();
  double* J_camera = jacobians ? jacobians[0] : nullptr;
  double* J_cam_ref = jacobians ? jacobians[1] : nullptr;
  double* J_ref_board = jacobians ? jacobians[2] : nullptr;
  using Minus = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;
  Minus minus_cam_ref, minus_ref_board;
  const SE3Manifold manifold;
  if (J_cam_ref) manifold.MinusJacobian(parameters[1], minus_cam_ref.data());
  if (J_ref_board) manifold.MinusJacobian(parameters[2], minus_ref_board.data());
  ParamJacobian J_params;
  Eigen::Matrix<double, 2, 3> J_point;
  const bool need_point = J_cam_ref != nullptr || J_ref_board != nullptr;
  for (size_t i = 0; i < points_.size(); ++i) {
    const Eigen::Vector4d& p = points_[i];
    const double weight = sqrt_weights_[i];
    const Eigen::Vector3d p_ref = T_ref_board * Eigen::Vector3d(p[0], p[1], 0.0);
    const Eigen::Vector3d p_cam = R_cam_ref * p_ref + T_cam_ref.translation();
    Eigen::Vector2d pixel;
    if (!project_with_model(model_, params, p_cam, &pixel, J_camera ? &J_params : nullptr,
                            need_point ? &J_point : nullptr)) {
      return false;  // Outside the valid region: the board is rigid, the step is wrong.
    }
    residuals[2 * i] = weight * (pixel.x() - p[2]);
    residuals[2 * i + 1] = weight * (pixel.y() - p[3]);
    if (J_camera) {
      Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> J(
          J_camera + 2 * i * num_params_, 2, num_params_);
      J = weight * J_params;
    }
    if (J_cam_ref) {
      Eigen::Matrix<double, 2, 6> J_delta;
      J_delta.leftCols<3>() = J_point;
      J_delta.rightCols<3>() = -J_point * skew(p_cam);
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(J_cam_ref + 14 * i);
      J.noalias() = weight * J_delta * minus_cam_ref;
    }
    if (J_ref_board) {
      const Eigen::Matrix<double, 2, 3> J_ref = J_point * R_cam_ref;
      Eigen::Matrix<double, 2, 6> J_delta;
      J_delta.leftCols<3>() = J_ref;
      J_delta.rightCols<3>() = -J_ref * skew(p_ref);
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(J_ref_board + 14 * i);
      J.noalias() = weight * J_delta * minus_ref_board;
    }
  }
  return true;
}

}  // namespace camcalib
