#include "pipeline/problem.h"

#include <algorithm>

namespace camcalib::detail {

Eigen::MatrixXd free_parameter_basis(const CalibrationOptions& options, int num_params,
                                     const std::vector<int>& coefficients, double aspect_ratio,
                                     std::array<bool, kMaxCameraParams>* estimated) {
  std::vector<Eigen::VectorXd> columns;
  const auto unit = [num_params](int i) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(num_params);
    e[i] = 1.0;
    return e;
  };
  estimated->fill(false);
  if (!options.fix_focal_length) {
    if (options.fix_aspect_ratio) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(num_params);
      e[kFx] = aspect_ratio;
      e[kFy] = 1.0;
      columns.push_back(e.normalized());
    } else {
      columns.push_back(unit(kFx));
      columns.push_back(unit(kFy));
    }
    (*estimated)[kFx] = (*estimated)[kFy] = true;
  }
  if (!options.fix_principal_point) {
    columns.push_back(unit(kCx));
    columns.push_back(unit(kCy));
    (*estimated)[kCx] = (*estimated)[kCy] = true;
  }
  if (options.estimate_skew) {
    columns.push_back(unit(kSkew));
    (*estimated)[kSkew] = true;
  }
  for (int i : coefficients) {
    columns.push_back(unit(i));
    (*estimated)[static_cast<size_t>(i)] = true;
  }
  Eigen::MatrixXd basis(num_params, static_cast<int>(columns.size()));
  for (size_t c = 0; c < columns.size(); ++c) basis.col(static_cast<int>(c)) = columns[c];
  return basis;
}

Refinement::Refinement(const std::vector<View>& views, const Eigen::MatrixXd& basis,
                       const CalibrationOptions& options, std::vector<UsableView>* usable,
                       ModelParams* camera)
    : usable_(usable), problem_(problem_options()), pose_blocks_(7 * usable->size()) {
  double* camera_block = camera->params.data();
  for (size_t v = 0; v < usable->size(); ++v) {
    const UsableView& u = (*usable)[v];
    const View& view = views[u.index];
    double* pose_block = &pose_blocks_[7 * v];
    u.T_cam_board.to_parameters(pose_block);
    costs_.emplace_back(camera->model, view.board_points, view.image_points);
    for (size_t i = 0; i < u.inlier.size(); ++i) {
      costs_.back().sqrt_weights()[i] = u.inlier[i] ? 1.0 : 0.0;
    }
    problem_.AddResidualBlock(&costs_.back(), nullptr, camera_block, pose_block);
    problem_.SetManifold(pose_block, &se3_manifold_);
  }
  const int n = static_cast<int>(camera->params.size());
  const int k = static_cast<int>(basis.cols());
  if (k == 0) {
    problem_.SetParameterBlockConstant(camera_block);
  } else if (k < n) {
    camera_manifold_ = std::make_unique<LinearSubspaceManifold>(basis);
    problem_.SetManifold(camera_block, camera_manifold_.get());
  }
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t v = 0; v < usable->size(); ++v) {
    ordering->AddElementToGroup(&pose_blocks_[7 * v], 0);
  }
  ordering->AddElementToGroup(camera_block, 1);
  solver_options_.linear_solver_ordering = ordering;
  solver_options_.minimizer_type = ceres::TRUST_REGION;
  solver_options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The reduced camera system is 16 x 16 at most: dense.
  solver_options_.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options_.max_num_iterations = options.max_iterations;
  // The closed form (or the previous pass) starts close to the minimum: begin with
  // nearly Gauss-Newton steps instead of Ceres' cautious 1e4.
  solver_options_.initial_trust_region_radius = 1e8;
  // Ceres sums the Schur complement in thread order: bit-reproducible only on one thread.
  // So by default (num_threads 0) Ceres runs on one and camcalib's own passes over the
  // views (fixed chunks, the same bits for any thread count) on all cores; an explicit
  // num_threads > 1 gives Ceres that many too.
  solver_options_.num_threads = std::max(1, options.num_threads);
  solver_options_.logging_type = ceres::SILENT;
  solver_options_.minimizer_progress_to_stdout = false;
  tight_ = {options.function_tolerance, options.gradient_tolerance, options.parameter_tolerance};
}

void Refinement::drop_view(size_t v) {
  std::fill(costs_[v].sqrt_weights().begin(), costs_[v].sqrt_weights().end(), 0.0);
  problem_.SetParameterBlockConstant(&pose_blocks_[7 * v]);
}

void Refinement::load_poses() {
  for (size_t v = 0; v < usable_->size(); ++v) {
    (*usable_)[v].T_cam_board.to_parameters(&pose_blocks_[7 * v]);
  }
}

ceres::Solver::Summary Refinement::solve(bool tight) {
  // Loose solves take non-monotonic steps (a step that raises the cost a little is taken,
  // the best point kept): in the curved valley of ds, where xi, alpha and the focal length
  // trade off, the monotonic trust region shrinks at every bend and crawls (36 iterations
  // on calib_bench's 300 views, 11 this way). Tight ones do not: near a minimum with a
  // singular J^T J (ds on xi = 0) non-monotonic steps wander and never meet tolerances of
  // 1e-15.
  solver_options_.use_nonmonotonic_steps = !tight;
  solver_options_.function_tolerance = tight ? tight_[0] : 1e-8;
  solver_options_.gradient_tolerance = tight ? tight_[1] : 1e-10;
  solver_options_.parameter_tolerance = tight ? tight_[2] : 1e-8;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options_, &problem_, &summary);
  for (size_t v = 0; v < usable_->size(); ++v) {
    (*usable_)[v].T_cam_board = SE3::from_parameters(&pose_blocks_[7 * v]);
  }
  return summary;
}

ceres::Problem::Options Refinement::problem_options() {
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

}  // namespace camcalib::detail
