#include "pipeline/rig_cost.h"

#include <Eigen/Dense>

#include "camcalib/se3.h"

namespace camcalib {

void compose_pose_parameters(const double* T_ab, const double* T_bc, double* T_ac, double* J_ab,
                             double* J_bc) {
  const Eigen::Vector3d v1(T_ab[0], T_ab[1], T_ab[2]), t1(T_ab[4], T_ab[5], T_ab[6]);
  const Eigen::Vector3d v2(T_bc[0], T_bc[1], T_bc[2]), t2(T_bc[4], T_bc[5], T_bc[6]);
  const double w1 = T_ab[3], w2 = T_bc[3];
  // Hamilton product (w1, v1)(w2, v2) and R(q1) t2 + t1 in ReprojectionCost's form.
  const Eigen::Vector3d v = w1 * v2 + w2 * v1 + v1.cross(v2);
  const double w = w1 * w2 - v1.dot(v2);
  const Eigen::Vector3d v1_cross_t2 = v1.cross(t2);
  const Eigen::Vector3d t = t2 + 2.0 * w1 * v1_cross_t2 + 2.0 * v1.cross(v1_cross_t2) + t1;
  T_ac[0] = v.x();
  T_ac[1] = v.y();
  T_ac[2] = v.z();
  T_ac[3] = w;
  T_ac[4] = t.x();
  T_ac[5] = t.y();
  T_ac[6] = t.z();
  using Jacobian = Eigen::Matrix<double, 7, 7, Eigen::RowMajor>;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  if (J_ab != nullptr) {
    Eigen::Map<Jacobian> J(J_ab);
    J.setZero();
    J.block<3, 3>(0, 0) = w2 * I - skew(v2);  // d(v1 x v2)/d v1 = -[v2]_x
    J.block<3, 1>(0, 3) = v2;
    J.block<1, 3>(3, 0) = -v2.transpose();
    J(3, 3) = w2;
    // d(R(q1) t2)/d q1, as ReprojectionCost differentiates R(q) p.
    J.block<3, 3>(4, 0) = -2.0 * w1 * skew(t2) +
                          2.0 * (v1.dot(t2) * I + v1 * t2.transpose() - 2.0 * t2 * v1.transpose());
    J.block<3, 1>(4, 3) = 2.0 * v1_cross_t2;
    J.block<3, 3>(4, 4).setIdentity();
  }
  if (J_bc != nullptr) {
    Eigen::Map<Jacobian> J(J_bc);
    J.setZero();
    J.block<3, 3>(0, 0) = w1 * I + skew(v1);
    J.block<3, 1>(0, 3) = v1;
    J.block<1, 3>(3, 0) = -v1.transpose();
    J(3, 3) = w1;
    // R(q1) as the form above is linear in t2.
    J.block<3, 3>(4, 4) = I + 2.0 * w1 * skew(v1) + 2.0 * skew(v1) * skew(v1);
  }
}

RigViewCost::RigViewCost(CameraModel model, const std::vector<Eigen::Vector2d>& board_points,
                         const std::vector<Eigen::Vector2d>& image_points)
    : view_(model, board_points, image_points), num_points_(static_cast<int>(board_points.size())) {
  set_num_residuals(2 * num_points_);
  mutable_parameter_block_sizes()->push_back(model_info(model).num_params);
  mutable_parameter_block_sizes()->push_back(7);
  mutable_parameter_block_sizes()->push_back(7);
}

bool RigViewCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  double* J_camera = jacobians ? jacobians[0] : nullptr;
  double* J_cam_ref = jacobians ? jacobians[1] : nullptr;
  double* J_ref_board = jacobians ? jacobians[2] : nullptr;
  using Jacobian = Eigen::Matrix<double, 7, 7, Eigen::RowMajor>;
  Jacobian C_cam_ref, C_ref_board;
  double T_cam_board[7];
  compose_pose_parameters(parameters[1], parameters[2], T_cam_board,
                          J_cam_ref ? C_cam_ref.data() : nullptr,
                          J_ref_board ? C_ref_board.data() : nullptr);
  // The single camera's pose Jacobian (2N x 7) goes into one of the output blocks of the
  // same shape, then is carried through the composition row by row, in place.
  double* J_pose = J_ref_board ? J_ref_board : J_cam_ref;
  const double* view_parameters[] = {parameters[0], T_cam_board};
  double* view_jacobians[] = {J_camera, J_pose};
  if (!view_.Evaluate(view_parameters, residuals, jacobians ? view_jacobians : nullptr)) {
    return false;
  }
  if (J_pose == nullptr) return true;
  using Row = Eigen::Matrix<double, 1, 7>;
  for (int row = 0; row < 2 * num_points_; ++row) {
    const Row d_cam_board = Eigen::Map<const Row>(J_pose + 7 * row);
    if (J_cam_ref) Eigen::Map<Row>(J_cam_ref + 7 * row).noalias() = d_cam_board * C_cam_ref;
    if (J_ref_board) Eigen::Map<Row>(J_ref_board + 7 * row).noalias() = d_cam_board * C_ref_board;
  }
  return true;
}

}  // namespace camcalib
