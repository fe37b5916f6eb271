#include "pipeline/covariance.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "camcalib/models/models.h"

namespace camcalib::detail {

ReducedSystem reduced_system(const ModelParams& camera, const std::vector<UsableView>& usable,
                             const std::vector<View>& views, const Eigen::MatrixXd& basis,
                             int num_threads) {
  const int n = static_cast<int>(camera.params.size());
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxCameraParams, 1>;
  // What one chunk of views adds to the camera block.
  struct Partial {
    CameraMatrix S;
    Vector g_c;
    double ssr = 0.0;
    bool ok = true;
  };
  ReducedSystem system;
  system.H_pp.resize(usable.size());
  system.H_pc.resize(usable.size());
  system.g_p.resize(usable.size());
  std::vector<Partial> partials((usable.size() + kViewsPerChunk - 1) / kViewsPerChunk);
  for (Partial& p : partials) {
    p.S.setZero(n, n);
    p.g_c.setZero(n);
  }
  parallel_over_views(usable.size(), num_threads, [&](int chunk, size_t begin, size_t end) {
    Partial& partial = partials[static_cast<size_t>(chunk)];
    ParamJacobian J_c;
    for (size_t v = begin; v < end; ++v) {
      const UsableView& u = usable[v];
      const View& view = views[u.index];
      Eigen::Matrix<double, 6, 6> H_pp = Eigen::Matrix<double, 6, 6>::Zero();
      PoseCameraMatrix H_pc = PoseCameraMatrix::Zero(6, n);
      Vector6d g_p = Vector6d::Zero();
      for (size_t i = 0; i < view.board_points.size(); ++i) {
        if (!u.inlier[i]) continue;
        const Eigen::Vector2d& board = view.board_points[i];
        const Eigen::Vector3d p_cam = u.T_cam_board * Eigen::Vector3d(board.x(), board.y(), 0.0);
        Eigen::Vector2d pixel;
        Eigen::Matrix<double, 2, 3> J_point;
        if (!project_with_model(camera.model, camera.params.data(), p_cam, &pixel, &J_c,
                                &J_point)) {
          partial.ok = false;
          return;
        }
        const Eigen::Vector2d r = pixel - view.image_points[i];
        // d P_cam / d delta = [I, -[P_cam]_x] for the left perturbation.
        Eigen::Matrix<double, 2, 6> J_p;
        J_p.leftCols<3>() = J_point;
        J_p.rightCols<3>() = -J_point * skew(p_cam);
        H_pp.noalias() += J_p.transpose() * J_p;
        H_pc.noalias() += J_p.transpose() * J_c;
        g_p.noalias() += J_p.transpose() * r;
        partial.S.noalias() += J_c.transpose() * J_c;
        partial.g_c.noalias() += J_c.transpose() * r;
        partial.ssr += r.squaredNorm();
      }
      auto& ldlt = system.H_pp[v];
      ldlt.compute(H_pp);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
        partial.ok = false;
        return;
      }
      const PoseCameraMatrix H_pp_inv_H_pc = ldlt.solve(H_pc);
      partial.S.noalias() -= H_pc.transpose() * H_pp_inv_H_pc;
      partial.g_c.noalias() -= H_pp_inv_H_pc.transpose() * g_p;
      system.H_pc[v] = H_pc;
      system.g_p[v] = g_p;
    }
  });
  CameraMatrix S = CameraMatrix::Zero(n, n);
  Vector g_c = Vector::Zero(n);
  for (const Partial& partial : partials) {
    if (!partial.ok) return system;
    S += partial.S;
    g_c += partial.g_c;
    system.ssr += partial.ssr;
  }
  system.S = basis.transpose() * S * basis;
  system.b = basis.transpose() * g_c;
  system.ok = system.S.allFinite() && system.b.allFinite() && std::isfinite(system.ssr);
  return system;
}

CovarianceResult invert_reduced(const ReducedSystem& system, const Eigen::MatrixXd& basis) {
  CovarianceResult result;
  const int k = static_cast<int>(basis.cols());
  if (!system.ok) return result;
  if (k == 0) {
    result.ok = true;
    return result;
  }
  Eigen::VectorXd weakest_direction;
  if (!invert_jacobi_scaled(system.S, &result.covariance_tangent, &weakest_direction)) {
    if (weakest_direction.size() == k) {
      int weakest = 0;
      (basis * weakest_direction).cwiseAbs().maxCoeff(&weakest);
      result.weakest_parameter = weakest;
    }
    result.covariance_tangent.resize(0, 0);
    return result;
  }
  result.ok = true;
  return result;
}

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

Eigen::MatrixXd camera_frame_covariance(const ReducedSystem& system,
                                        const CovarianceResult& inverse,
                                        const Eigen::MatrixXd& basis) {
  const size_t num_views = system.H_pp.size();
  if (!system.ok || !inverse.ok || num_views == 0) return {};
  const int n = static_cast<int>(basis.rows());
  const int k = static_cast<int>(basis.cols());
  const double per_view = 1.0 / static_cast<double>(num_views);  // L_i = I / N
  // sum_i D_i^-1 (6 x 6) and sum_i B_i D_i^-1 (n x 6); the sums go in view order, so the
  // bits do not depend on threads.
  Eigen::Matrix<double, 6, 6> sum_D_inv = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::MatrixXd sum_B_D_inv = Eigen::MatrixXd::Zero(n, 6);
  const Eigen::Matrix<double, 6, 6> identity = Eigen::Matrix<double, 6, 6>::Identity();
  for (size_t v = 0; v < num_views; ++v) {
    const Eigen::Matrix<double, 6, 6> D_inv = system.H_pp[v].solve(identity);
    sum_D_inv += D_inv;
    sum_B_D_inv.noalias() += system.H_pc[v].transpose() * D_inv;
  }
  Eigen::MatrixXd result = Eigen::MatrixXd::Zero(n + 6, n + 6);
  Eigen::Matrix<double, 6, 6> cov_t = per_view * per_view * sum_D_inv;
  if (k > 0) {
    const Eigen::MatrixXd& S_inv = inverse.covariance_tangent;       // k x k
    const Eigen::MatrixXd M = per_view * basis.transpose() * sum_B_D_inv;  // k x 6
    const Eigen::MatrixXd S_inv_M = S_inv * M;
    result.topLeftCorner(n, n) = basis * S_inv * basis.transpose();
    result.topRightCorner(n, 6) = -basis * S_inv_M;
    result.bottomLeftCorner(6, n) = result.topRightCorner(n, 6).transpose();
    cov_t += M.transpose() * S_inv_M;
  }
  result.bottomRightCorner<6, 6>() = 0.5 * (cov_t + cov_t.transpose());
  if (!result.allFinite()) return {};
  return result;
}

bool gauss_newton_polish(const std::vector<View>& views, const Eigen::MatrixXd& basis,
                         int num_threads, double function_tolerance,
                         double parameter_tolerance, int max_iterations,
                         std::vector<UsableView>* usable, ModelParams* camera,
                         std::optional<ReducedSystem>* final_system, int* iterations) {
  const int k = static_cast<int>(basis.cols());
  const ModelParams start_camera = *camera;
  std::vector<SE3> start_poses;
  for (const auto& u : *usable) start_poses.push_back(u.T_cam_board);
  const auto give_up = [&] {
    *camera = start_camera;
    for (size_t v = 0; v < usable->size(); ++v) (*usable)[v].T_cam_board = start_poses[v];
    return false;
  };
  double previous_ssr = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    *iterations = iteration;
    ReducedSystem system = reduced_system(*camera, *usable, views, basis, num_threads);
    if (!system.ok || !(system.ssr <= previous_ssr * (1.0 + 1e-12))) return give_up();
    const CovarianceResult inverse = invert_reduced(system, basis);
    if (!inverse.ok) return give_up();
    const Eigen::VectorXd dc = k > 0 ? Eigen::VectorXd(-inverse.covariance_tangent * system.b)
                                     : Eigen::VectorXd();
    const CameraParams camera_step =
        k > 0 ? CameraParams(basis * dc) : CameraParams(CameraParams::Zero(camera->params.size()));
    std::vector<Vector6d> pose_steps(usable->size());
    double step_norm =
        camera_step.cwiseQuotient(camera->params.cwiseAbs().cwiseMax(1.0)).norm();
    // g^T H^-1 g by blocks: the reduced camera part plus each view's pose part.
    double predicted_decrease = k > 0 ? -dc.dot(system.b) : 0.0;
    for (size_t v = 0; v < usable->size(); ++v) {
      pose_steps[v] = -system.H_pp[v].solve(system.g_p[v] + system.H_pc[v] * camera_step);
      step_norm = std::max(step_norm, pose_steps[v].norm());
      predicted_decrease += system.g_p[v].dot(system.H_pp[v].solve(system.g_p[v]));
    }
    if (!std::isfinite(step_norm) || !std::isfinite(predicted_decrease)) return give_up();
    if (step_norm < parameter_tolerance) {  // At the minimum, to the tolerance.
      *final_system = std::move(system);
      return true;
    }
    camera->params += camera_step;
    for (size_t v = 0; v < usable->size(); ++v) {
      (*usable)[v].T_cam_board = SE3::exp(pose_steps[v]) * (*usable)[v].T_cam_board;
    }
    *iterations = iteration + 1;
    if (predicted_decrease <= function_tolerance * system.ssr) {
      *final_system = std::move(system);
      return true;
    }
    previous_ssr = system.ssr;
  }
  return give_up();
}

}  // namespace camcalib::detail
