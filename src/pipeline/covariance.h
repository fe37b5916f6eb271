// The covariance of the joint problem (joint.h), from its reduced (Schur) system: the
// Gauss-Newton normal equations with the frame poses eliminated.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "camcalib/calibrate.h"
#include "pipeline/joint.h"
#include "pipeline/views.h"

namespace camcalib::detail {

/// The eigen decomposition of a symmetric S (k x k) after Jacobi scaling: D S D with
/// D = diag(1 / sqrt(S_ii)) (0 where S_ii <= 0), the parameters' scales made alike (they
/// differ by 1e6). Its condition number says how well the data determine the parameters'
/// least determined combination, scale.cwiseProduct(eigenvector 0) in S's coordinates.
struct JacobiScaledEigen {
  Eigen::VectorXd scale;  ///< The diagonal of D.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen;
};
JacobiScaledEigen jacobi_scaled_eigen(const Eigen::MatrixXd& S);

/// The inverse of a symmetric positive definite S (k x k) after Jacobi scaling: false when S is
/// (nearly) singular (smallest eigenvalue of the scaled S below 1e-12 of the largest, or a
/// diagonal entry not positive), with `*weakest` the scaled S's eigenvector of its smallest
/// eigenvalue (empty if the eigen solver failed). An empty S inverts to an empty matrix.
bool invert_jacobi_scaled(const Eigen::MatrixXd& S, Eigen::MatrixXd* inverse,
                          Eigen::VectorXd* weakest);

/// The covariance of the joint problem's unknowns x (joint.h) per unit pixel variance,
/// S^-1 of its reduced system, the frame poses eliminated. A camera whose minimum is on its
/// model's first-order null value of a coefficient (ds: xi = 0, models/model.h; within 1e-3
/// of it) leaves S singular whatever the views: the projection is determined there, the
/// coefficient is not to first order. The covariance is then the one with that coefficient
/// held (its row of the camera's covariance 0), when that system inverts.
struct JointCovariance {
  bool ok = false;
  /// The system with coefficients held, when any are.
  std::optional<JointSystem> held_system;
  Eigen::MatrixXd inverse;             ///< S^-1 (size x size of `system`).
  std::vector<Eigen::MatrixXd> bases;  ///< Per camera: the directions `inverse` is in.
  JointLayout layout;                  ///< Of `inverse`.
  std::vector<int> held;               ///< Per camera: the coefficient held, or -1.
  /// When !ok: the scaled S's eigenvector of its smallest eigenvalue (x coordinates of the
  /// system given), empty if the eigen solver failed.
  Eigen::VectorXd weakest;
};
/// `system`: the problem's system at its point (with per_camera if the caller needs R_c);
/// a system with held coefficients is computed the same way.
JointCovariance joint_covariance(const JointProblem& problem, const JointSystem& system,
                                 int num_threads, bool per_camera);

/// The covariance, per unit pixel variance, of camera `camera`'s parameters jointly with
/// the mean twist of its board poses (mrcal 2.2's "mean-pcam", docs/method.md, "Projection
/// uncertainty"): (n + 6) x (n + 6), the camera's parameters first (zero rows for held
/// ones), then t, the mean over the camera's views of the perturbation [rho; phi] of
/// T_cam_board = T_cam_ref T_ref_board (left, translation in the board units of `system`):
///   t = P x + sum_f L_f delta_f,  L_f = Ad(T_cam_ref) / N_c,
/// P picking the camera's T_cam_ref tangent from x (zero for the reference), delta_f frame
/// f's tangent, N_c the camera's views. With S^-1 = `inverse` (in `layout`, the camera's
/// free directions `basis`), G_f = H_ff^-1 H_fx and D_f = H_ff^-1, the blocks of
/// (J^T J)^-1 with the frames eliminated give, for M = P - sum_f L_f G_f:
///   Cov(x, t) = S^-1 M^T,   Cov(t) = M S^-1 M^T + sum_f L_f D_f L_f^T
/// (one camera: P = 0, Ad = I). Linear in the frames. `system` needs its frames' blocks
/// (keep_frames). Empty when the system failed or the camera has no view.
Eigen::MatrixXd camera_frame_covariance(const JointProblem& problem, const JointSystem& system,
                                        const Eigen::MatrixXd& inverse, const JointLayout& layout,
                                        const Eigen::MatrixXd& basis, size_t camera);

}  // namespace camcalib::detail
