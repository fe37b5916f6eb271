#include "pipeline/covariance.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "camcalib/models/models.h"

namespace camcalib::detail {

JacobiScaledEigen jacobi_scaled_eigen(const Eigen::MatrixXd& S) {
  const int k = static_cast<int>(S.rows());
  JacobiScaledEigen result;
  result.scale.resize(k);
  for (int i = 0; i < k; ++i) result.scale[i] = S(i, i) > 0.0 ? 1.0 / std::sqrt(S(i, i)) : 0.0;
  result.eigen.compute(result.scale.asDiagonal() * S * result.scale.asDiagonal());
  return result;
}

bool invert_jacobi_scaled(const Eigen::MatrixXd& S, Eigen::MatrixXd* inverse,
                          Eigen::VectorXd* weakest) {
  const int k = static_cast<int>(S.rows());
  weakest->resize(0);
  if (k == 0) {
    inverse->resize(0, 0);
    return true;
  }
  const JacobiScaledEigen scaled = jacobi_scaled_eigen(S);
  const Eigen::VectorXd& scale = scaled.scale;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& eigen = scaled.eigen;
  if (eigen.info() != Eigen::Success) return false;
  const double min_eig = eigen.eigenvalues()[0];
  const double max_eig = eigen.eigenvalues()[k - 1];
  if (!(scale.minCoeff() > 0.0) || !(min_eig > 1e-12 * max_eig)) {
    *weakest = eigen.eigenvectors().col(0);
    return false;
  }
  const Eigen::MatrixXd S_scaled_inverse = eigen.eigenvectors() *
                                           eigen.eigenvalues().cwiseInverse().asDiagonal() *
                                           eigen.eigenvectors().transpose();
  *inverse = scale.asDiagonal() * S_scaled_inverse * scale.asDiagonal();
  return inverse->allFinite();
}

JointCovariance joint_covariance(const JointProblem& problem, const JointSystem& system,
                                 int num_threads, bool per_camera) {
  JointCovariance result;
  result.held.assign(problem.cameras.size(), -1);
  for (const JointCamera& camera : problem.cameras) result.bases.push_back(camera.basis);
  result.layout = joint_layout(problem);
  if (!system.ok) return result;
  if (invert_jacobi_scaled(system.S, &result.inverse, &result.weakest)) {
    result.ok = true;
    return result;
  }
  JointProblem held = problem;
  bool any = false;
  for (size_t c = 0; c < held.cameras.size(); ++c) {
    JointCamera& camera = held.cameras[c];
    const ModelInfo& info = model_info(camera.camera.model);
    const int null = info.first_order_null_coefficient;
    if (null < 0 || null >= camera.basis.rows() || camera.basis.row(null).isZero() ||
        !(std::abs(camera.camera.params[null] - info.first_order_null_value) < 1e-3)) {
      continue;
    }
    std::vector<int> kept;
    for (int column = 0; column < camera.basis.cols(); ++column) {
      if (camera.basis(null, column) == 0.0) kept.push_back(column);
    }
    Eigen::MatrixXd basis(camera.basis.rows(), static_cast<int>(kept.size()));
    for (size_t column = 0; column < kept.size(); ++column) {
      basis.col(static_cast<int>(column)) = camera.basis.col(kept[column]);
    }
    camera.basis = basis;
    result.held[c] = null;
    any = true;
  }
  if (!any) return result;
  JointSystem held_system = joint_system(held, num_threads, true, per_camera);
  Eigen::MatrixXd inverse;
  Eigen::VectorXd weakest;
  if (!held_system.ok || !invert_jacobi_scaled(held_system.S, &inverse, &weakest)) {
    std::fill(result.held.begin(), result.held.end(), -1);
    return result;
  }
  result.ok = true;
  result.held_system = std::move(held_system);
  result.inverse = std::move(inverse);
  result.weakest.resize(0);
  for (size_t c = 0; c < held.cameras.size(); ++c) result.bases[c] = held.cameras[c].basis;
  result.layout = joint_layout(held);
  return result;
}

Eigen::MatrixXd camera_frame_covariance(const JointProblem& problem, const JointSystem& system,
                                        const Eigen::MatrixXd& inverse, const JointLayout& layout,
                                        const Eigen::MatrixXd& basis, size_t camera) {
  if (!system.ok || system.frames.size() != problem.frames.size()) return {};
  const JointCamera& joint = problem.cameras[camera];
  const int n = static_cast<int>(basis.rows());
  const int k = static_cast<int>(basis.cols());
  const int size = layout.size;
  int views = 0;
  for (const JointFrame& frame : problem.frames) {
    for (const JointObservation& o : frame.observations) views += o.camera == static_cast<int>(camera) ? 1 : 0;
  }
  if (views == 0) return {};
  // Ad(T) for left perturbations [rho; phi]: exp(Ad xi) T = T exp(xi).
  Eigen::Matrix<double, 6, 6> L = Eigen::Matrix<double, 6, 6>::Identity();
  if (!joint.reference) {
    const Eigen::Matrix3d R = joint.T_cam_ref.rotation();
    L.setZero();
    L.topLeftCorner<3, 3>() = R;
    L.topRightCorner<3, 3>() = skew(joint.T_cam_ref.translation()) * R;
    L.bottomRightCorner<3, 3>() = R;
  }
  L /= static_cast<double>(views);
  // M = P - sum_f L G_f (6 x size) and sum_f L D_f L^T, in frame order: the same bits for
  // any number of threads.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(6, size);
  if (layout.pose_offset[camera] >= 0) M.middleCols<6>(layout.pose_offset[camera]).setIdentity();
  Eigen::Matrix<double, 6, 6> frame_part = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix<double, 6, 6> identity = Eigen::Matrix<double, 6, 6>::Identity();
  for (size_t f = 0; f < problem.frames.size(); ++f) {
    bool seen = false;
    for (const JointObservation& o : problem.frames[f].observations) seen = seen || o.camera == static_cast<int>(camera);
    if (!seen) continue;
    const JointFrameBlocks& blocks = system.frames[f];
    const Eigen::Matrix<double, 6, 6> D = blocks.H_ff.solve(identity);
    frame_part.noalias() += L * D * L.transpose();
    if (size > 0) M.noalias() -= L * (D * blocks.H_xf.transpose());
  }
  Eigen::MatrixXd result = Eigen::MatrixXd::Zero(n + 6, n + 6);
  Eigen::Matrix<double, 6, 6> cov_t = frame_part;
  if (size > 0) {
    const Eigen::MatrixXd S_inv_Mt = inverse * M.transpose();  // size x 6
    cov_t += M * S_inv_Mt;
    if (k > 0) {
      const int offset = layout.offset[camera];
      result.topLeftCorner(n, n) = basis * inverse.block(offset, offset, k, k) * basis.transpose();
      result.topRightCorner(n, 6) = basis * S_inv_Mt.middleRows(offset, k);
      result.bottomLeftCorner(6, n) = result.topRightCorner(n, 6).transpose();
    }
  }
  result.bottomRightCorner<6, 6>() = 0.5 * (cov_t + cov_t.transpose());
  if (!result.allFinite()) return {};
  return result;
}

}  // namespace camcalib::detail
