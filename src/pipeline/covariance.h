// The reduced (Schur) system of the refinement: the Gauss-Newton normal equations with the
// poses eliminated, in one pass over the points (linear in the number of views). It gives
// the covariance of the camera parameters and the Gauss-Newton polish after a few outliers
// are removed from a converged fit.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "camcalib/calibrate.h"
#include "pipeline/views.h"

namespace camcalib::detail {

/// n x n and 6 x n matrices for n camera parameters, stored inline.
using CameraMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                   kMaxCameraParams, kMaxCameraParams>;
using PoseCameraMatrix =
    Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxCameraParams>;

/// J^T J dx = -J^T r over the inliers, with the poses (tangent [rho; phi], left
/// perturbation) eliminated: S = B^T (H_cc - sum H_cp H_pp^-1 H_pc) B for the free
/// directions B of the camera parameters.
struct ReducedSystem {
  bool ok = false;
  Eigen::MatrixXd S;  ///< k x k
  Eigen::VectorXd b;  ///< k: B^T (g_c - sum H_cp H_pp^-1 g_p)
  double ssr = 0.0;
  std::vector<Eigen::LDLT<Eigen::Matrix<double, 6, 6>>> H_pp;  ///< per view
  std::vector<PoseCameraMatrix> H_pc;                           ///< per view, all parameters
  std::vector<Vector6d> g_p;                                    ///< per view
};

/// The reduced system at (camera, poses of `usable`), on up to `num_threads` threads with
/// the same bits for any number. `basis`: n x k, the free directions.
ReducedSystem reduced_system(const ModelParams& camera, const std::vector<UsableView>& usable,
                             const std::vector<View>& views, const Eigen::MatrixXd& basis,
                             int num_threads);

/// S^-1 after Jacobi scaling (the parameters differ in scale by 1e6), or the ambient index
/// of the least determined direction when S is (nearly) singular.
struct CovarianceResult {
  bool ok = false;
  int weakest_parameter = -1;
  Eigen::MatrixXd covariance_tangent;  ///< S^-1, unscaled by sigma^2.
};
CovarianceResult invert_reduced(const ReducedSystem& system, const Eigen::MatrixXd& basis);

/// The eigen decomposition of a symmetric S (k x k) after Jacobi scaling: D S D with
/// D = diag(1 / sqrt(S_ii)) (0 where S_ii <= 0), the parameters' scales made alike (they
/// differ by 1e6). Its condition number says how well the data determine the parameters'
/// least determined combination, scale.cwiseProduct(eigenvector 0) in S's coordinates.
struct JacobiScaledEigen {
  Eigen::VectorXd scale;  ///< The diagonal of D.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen;
};
JacobiScaledEigen jacobi_scaled_eigen(const Eigen::MatrixXd& S);

/// The inverse of a symmetric positive definite S (k x k) after Jacobi scaling, as
/// invert_reduced() takes it (one camera's reduced system, and a rig's): false when S is
/// (nearly) singular (smallest eigenvalue of the scaled S below 1e-12 of the largest, or a
/// diagonal entry not positive), with `*weakest` the scaled S's eigenvector of its smallest
/// eigenvalue (empty if the eigen solver failed). An empty S inverts to an empty matrix.
bool invert_jacobi_scaled(const Eigen::MatrixXd& S, Eigen::MatrixXd* inverse,
                          Eigen::VectorXd* weakest);

/// The covariance, per unit pixel variance, of the camera parameters jointly with the mean
/// twist of the board poses (mrcal 2.2's "mean-pcam", docs/method.md, "Projection
/// uncertainty"): (n + 6) x (n + 6), camera parameters first (zero rows for held ones),
/// then the mean of the views' pose perturbations [rho; phi] (left perturbation of
/// T_cam_board, translation in the board units of `system`). With S^-1 the reduced
/// covariance (`inverse`), D_i the pose blocks, B_i = H_cp,i and L_i = I / N:
///   Cov(c) = S^-1,  Cov(c, t) = -S^-1 M,  Cov(t) = sum L_i D_i^-1 L_i^T + M^T S^-1 M,
///   M = sum B_i D_i^-1 L_i^T
/// (the blocks of (J^T J)^-1 with the poses eliminated; linear in the views). Empty when
/// the system or its inverse failed.
Eigen::MatrixXd camera_frame_covariance(const ReducedSystem& system,
                                        const CovarianceResult& inverse,
                                        const Eigen::MatrixXd& basis);

/// Gauss-Newton from a point next to the least-squares minimum, without Ceres. Stops at
/// the minimum as the tolerances define it (a relative step below `parameter_tolerance`,
/// or a predicted decrease of the sum of squares below `function_tolerance` of it) and
/// returns true, with `*final_system` the system of the last step's start and
/// `*iterations` the steps taken; false, with everything as it was, if a step fails to
/// lower the cost or `max_iterations` do not reach the minimum.
bool gauss_newton_polish(const std::vector<View>& views, const Eigen::MatrixXd& basis,
                         int num_threads, double function_tolerance,
                         double parameter_tolerance, int max_iterations,
                         std::vector<UsableView>* usable, ModelParams* camera,
                         std::optional<ReducedSystem>* final_system, int* iterations);

}  // namespace camcalib::detail
