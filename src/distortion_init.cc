#include "distortion_init.h"

#include "camcalib/models/pinhole_radtan.h"

#include <cmath>

#include <Eigen/Dense>

namespace camcalib {

bool distortion_linear(const Eigen::Matrix3d& K, const std::vector<DistortionInitView>& views,
                       const std::array<bool, 5>& estimate, Distortion* distortion) {
  *distortion = Distortion{};
  std::array<int, 5> columns{};
  int k = 0;
  for (int i = 0; i < 5; ++i) {
    if (estimate[i]) columns[k++] = i;
  }
  if (k == 0) return true;

  const double fx = K(0, 0), skew = K(0, 1), cx = K(0, 2), fy = K(1, 1), cy = K(1, 2);
  const CameraParams zero = CameraParams::Zero(PinholeRadtanModel::kNumParams);
  // Normal equations of the stacked linear system (docs/method.md, step 4): the observed
  // point mapped through K^-1 minus the ideal normalised point is J_dist * d.
  Eigen::Matrix<double, 5, 5> AtA = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 1> Atb = Eigen::Matrix<double, 5, 1>::Zero();
  for (const auto& view : views) {
    const auto& board = *view.board_points;
    const auto& image = *view.image_points;
    for (size_t i = 0; i < board.size(); ++i) {
      const Eigen::Vector3d p_cam =
          view.T_cam_board * Eigen::Vector3d(board[i].x(), board[i].y(), 0.0);
      if (!(p_cam.z() > 0.0)) continue;
      const Eigen::Vector2d xy = p_cam.head<2>() / p_cam.z();
      const double y_d = (image[i].y() - cy) / fy;
      const double x_d = (image[i].x() - cx - skew * y_d) / fx;
      Eigen::Matrix<double, 2, 5> J_dist;
      PinholeRadtanModel::distort_point(zero.data(), xy, nullptr, &J_dist);
      const Eigen::Vector2d rhs(x_d - xy.x(), y_d - xy.y());
      AtA.noalias() += J_dist.transpose() * J_dist;
      Atb.noalias() += J_dist.transpose() * rhs;
    }
  }
  Eigen::MatrixXd A(k, k);
  Eigen::VectorXd b(k);
  for (int r = 0; r < k; ++r) {
    b[r] = Atb[columns[r]];
    for (int c = 0; c < k; ++c) A(r, c) = AtA(columns[r], columns[c]);
  }
  // Jacobi scaling: the columns r2, r2^2, r2^3 differ by orders of magnitude.
  Eigen::VectorXd scale(k);
  for (int r = 0; r < k; ++r) {
    if (!(A(r, r) > 0.0)) return false;
    scale[r] = 1.0 / std::sqrt(A(r, r));
  }
  const Eigen::MatrixXd A_scaled = scale.asDiagonal() * A * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(A_scaled);
  if (eigen.info() != Eigen::Success || !(eigen.eigenvalues()[0] > 1e-14 * eigen.eigenvalues()[k - 1])) {
    return false;
  }
  const Eigen::VectorXd solution =
      scale.asDiagonal() * A_scaled.ldlt().solve(scale.asDiagonal() * b);
  if (!solution.allFinite()) return false;
  std::array<double, 5> d{};
  for (int r = 0; r < k; ++r) d[columns[r]] = solution[r];
  distortion->k1 = d[0];
  distortion->k2 = d[1];
  distortion->k3 = d[2];
  distortion->p1 = d[3];
  distortion->p2 = d[4];
  return true;
}

}  // namespace camcalib
