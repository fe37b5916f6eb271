#include "pipeline/outliers.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "camcalib/models/models.h"
#include "pipeline/initialise.h"
#include "pipeline/problem.h"

namespace camcalib::detail {

namespace {

std::string format_px(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

// Huber weights for iteratively reweighted least squares: 1 inside `width` px,
// width / |r| outside (Huber 1964); sqrt of them scales each point's residual.
void set_huber_weights(const ModelParams& camera, const std::vector<UsableView>& usable,
                       const std::vector<View>& views, double width, Refinement* refinement) {
  std::vector<Eigen::Vector2d> residuals;
  for (size_t v = 0; v < usable.size(); ++v) {
    view_ssr(camera, usable[v], views[usable[v].index], &residuals);
    std::vector<double>& w = refinement->sqrt_weights(v);
    for (size_t i = 0; i < residuals.size(); ++i) {
      const double norm = residuals[i].norm();
      w[i] = std::isfinite(norm) && norm > width ? std::sqrt(width / norm) : 1.0;
    }
  }
}

void record(const ceres::Solver::Summary& summary, CalibrationResult* result) {
  result->iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result->converged = summary.termination_type == ceres::CONVERGENCE;
  result->solver_message = summary.message;
}


// A minimum on a coefficient's first-order null value (ds: xi = 0, models/model.h): there
// d pixel / d coefficient is a combination of the other parameters' columns, J^T J is
// singular, and Gauss-Newton or Levenberg-Marquardt approach the point only linearly (22
// iterations after the loose solve on calib_bench's 3,000 ds views, whose minimum is
// there; 119 from the true camera). The null value is a stationary point of the cost with
// the other parameters refitted, whatever the data; where the data barely determine the
// coefficient (ds on a narrow lens) the valley around it is flat and a solver crawls along
// it. When the loose solve ends within kNearNull of the value, the fit with the coefficient
// held there (a regular problem) is tried. The gradient along the coefficient is then 0 (the
// null property), and the point is taken when its cost is not above the loose solve's and
// it is a minimum: the cost rises to second order along the null direction v of the full
// reduced system (the poses following it): c(t) = c0 + a t^2 + ..., a from second
// differences at two steps (Richardson). True with the camera and poses there and
// `*final_system` the full system at it; false with everything as it was.
constexpr double kNearNull = 0.01;

// Whether the data barely determine the coefficient c at the fit's point: it is within 3
// standard deviations of `value`, or its standard deviation exceeds kUndeterminedSigma (a
// flat valley: ds on a 65-degree lens, xi = -0.198 +- 0.066 from 40 views, where a
// 150-degree lens gives -0.201 +- 0.003), or the standard deviation cannot be computed.
constexpr double kUndeterminedSigma = 0.02;

bool barely_determined(const ReducedSystem& system, const CovarianceResult& cov,
                       const Eigen::MatrixXd& basis, const std::vector<UsableView>& usable,
                       const ModelParams& camera, int c, double value) {
  if (!system.ok || !cov.ok) return true;
  const double dof = 2.0 * count_inliers(usable) - static_cast<double>(basis.cols()) -
                     6.0 * static_cast<double>(usable.size());
  if (!(dof > 0.0)) return true;
  const double variance =
      system.ssr / dof * (basis.row(c) * cov.covariance_tangent * basis.row(c).transpose())(0, 0);
  const double sigma = std::sqrt(std::max(variance, 0.0));
  return sigma > kUndeterminedSigma || std::abs(camera.params[c] - value) <= 3.0 * sigma;
}

// The camera's null coefficient (-1 if none, or held).
int free_null_coefficient(const ModelParams& camera, const Eigen::MatrixXd& basis) {
  const int c = model_info(camera.model).first_order_null_coefficient;
  return c < 0 || c >= basis.rows() || basis.row(c).isZero() ? -1 : c;
}

bool settle_on_null_value(const std::vector<View>& views, const CalibrationOptions& options,
                          const Eigen::MatrixXd& basis, std::vector<UsableView>* usable,
                          ModelParams* camera, std::optional<ReducedSystem>* final_system,
                          int* iterations) {
  const ModelInfo& info = model_info(camera->model);
  const int c = free_null_coefficient(*camera, basis);
  if (c < 0 || std::abs(camera->params[c] - info.first_order_null_value) > kNearNull) return false;
  std::vector<int> kept;
  for (int col = 0; col < basis.cols(); ++col) {
    if (basis(c, col) == 0.0) kept.push_back(col);
  }
  if (kept.size() == static_cast<size_t>(basis.cols())) return false;  // held already
  Eigen::MatrixXd held(basis.rows(), static_cast<int>(kept.size()));
  for (size_t col = 0; col < kept.size(); ++col) held.col(static_cast<int>(col)) = basis.col(kept[col]);
  const ModelParams start_camera = *camera;
  const std::vector<UsableView> start_usable = *usable;
  double start_ssr = 0.0;
  for (const UsableView& u : *usable) start_ssr += view_ssr(*camera, u, views[u.index]);
  const auto give_up = [&] {
    *camera = start_camera;
    *usable = start_usable;
    return false;
  };
  camera->params[c] = info.first_order_null_value;
  std::optional<ReducedSystem> held_system;
  int held_iterations = 0;
  if (!gauss_newton_polish(views, held, options.num_threads, options.function_tolerance,
                           options.parameter_tolerance, options.max_iterations, usable, camera,
                           &held_system, &held_iterations)) {
    return give_up();
  }
  ReducedSystem full = reduced_system(*camera, *usable, views, basis, options.num_threads);
  // (The two sums add the same terms in different orders: a relative 1e-12 apart.)
  if (!full.ok || !(full.ssr <= start_ssr * (1.0 + 1e-12))) return give_up();
  const JacobiScaledEigen scaled = jacobi_scaled_eigen(full.S);
  if (scaled.eigen.info() != Eigen::Success) return give_up();
  const CameraParams v_unit = basis * scaled.scale.cwiseProduct(scaled.eigen.eigenvectors().col(0));
  if (!(std::abs(v_unit[c]) > 0.0)) return give_up();
  const auto ssr_along = [&](double h) {  // h: the coefficient's change
    const CameraParams step = (h / v_unit[c]) * v_unit;
    ModelParams moved{camera->model, camera->params + step};
    double ssr = 0.0;
    for (size_t v = 0; v < usable->size(); ++v) {
      UsableView u = (*usable)[v];
      u.T_cam_board = SE3::exp(Vector6d(-full.H_pp[v].solve(full.H_pc[v] * step))) * u.T_cam_board;
      ssr += view_ssr(moved, u, views[u.index]);
    }
    return ssr;
  };
  constexpr double h = 1e-3;
  const double d1 = (ssr_along(h) + ssr_along(-h) - 2.0 * full.ssr) / (h * h);
  const double d2 = (ssr_along(2 * h) + ssr_along(-2 * h) - 2.0 * full.ssr) / (4 * h * h);
  const double curvature = (4.0 * d1 - d2) / 3.0;
  if (!(curvature > 0.0)) return give_up();
  *final_system = std::move(full);
  *iterations = held_iterations;
  return true;
}

// Above sample_start_above views (outliers.h) the loose solve starts from a fit of a spread
// sample of kSampleViews of them: the camera then starts next to its minimum, and the
// iterations over every view (each a pass over all the points) are those of the poses and
// the last digits (docs/method.md, "Many views: a sample first").
constexpr size_t kSampleViews = 40;
constexpr int kSampleMaxIterations = 30;

// The loose fit of the camera on a spread sample of the views, then every view's pose from
// its bearings under that camera (or its own, where that costs less under it). True with
// `*camera` and the poses moved when the sample's fit converged within
// kSampleMaxIterations, determines the camera (its covariance exists, the scaled system's
// condition number is below 1e8, and a null coefficient is not barely determined near its
// null value: otherwise the cost is a flat valley, and wherever the sample's solve stopped
// in it is no better a start than the initial camera), and the start it gives costs less
// over every view than the initial one; false with everything as it was. `*iterations`:
// the sample fit's; `*rms_px`: the start's RMS over every view.
bool fit_sample_first(const std::vector<View>& views, const CalibrationOptions& options,
                      const Eigen::MatrixXd& basis, std::vector<UsableView>* usable,
                      ModelParams* camera, int* iterations, double* rms_px) {
  if (usable->size() <= sample_start_above || basis.cols() == 0) return false;
  std::vector<UsableView> sample;
  for (size_t v : spread_sample(usable->size(), kSampleViews)) sample.push_back((*usable)[v]);
  ModelParams fitted = *camera;
  {
    CalibrationOptions sample_options = options;
    sample_options.max_iterations = std::min(options.max_iterations, kSampleMaxIterations);
    Refinement refinement(views, basis, sample_options, &sample, &fitted);
    const ceres::Solver::Summary summary = refinement.solve(false);
    *iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    if (summary.termination_type != ceres::CONVERGENCE || !fitted.params.allFinite()) return false;
  }
  const ReducedSystem system = reduced_system(fitted, sample, views, basis, options.num_threads);
  const CovarianceResult cov = invert_reduced(system, basis);
  if (!system.ok || !cov.ok) return false;
  // A combination of the parameters the sample barely determines (condition number of the
  // Jacobi-scaled system above 1e8, as the warning of diagnostics.cc says it: opencv8 with
  // k1..k6 free) is a flat valley too, wherever the sample stopped in it.
  const JacobiScaledEigen scaled = jacobi_scaled_eigen(system.S);
  const Eigen::VectorXd& eigenvalues = scaled.eigen.eigenvalues();
  if (scaled.eigen.info() != Eigen::Success || !(eigenvalues[0] >= 1e-8 * eigenvalues[eigenvalues.size() - 1])) {
    return false;
  }
  const int c = free_null_coefficient(fitted, basis);
  if (c >= 0 && barely_determined(system, cov, basis, sample, fitted, c,
                                  model_info(fitted.model).first_order_null_value)) {
    return false;
  }
  std::vector<UsableView> posed = *usable;
  std::vector<double> before(posed.size(), 0.0), after(posed.size(), 0.0);
  parallel_over_views(posed.size(), options.num_threads, [&](int, size_t begin, size_t end) {
    for (size_t v = begin; v < end; ++v) {
      UsableView& u = posed[v];
      before[v] = view_ssr(*camera, u, views[u.index]);
      // The cheaper under the sample's camera of the pose from bearings and its own.
      after[v] = view_ssr(fitted, u, views[u.index]);
      SE3 pose;
      if (pose_from_bearings(fitted, views[u.index], &pose)) {
        UsableView moved = u;
        moved.T_cam_board = pose;
        const double cost = view_ssr(fitted, moved, views[u.index]);
        if (cost < after[v] || !std::isfinite(after[v])) {
          u.T_cam_board = pose;
          after[v] = cost;
        }
      }
    }
  });
  double cost_before = 0.0, cost_after = 0.0;
  for (size_t v = 0; v < posed.size(); ++v) {
    cost_before += before[v];
    cost_after += after[v];
  }
  if (!std::isfinite(cost_after) || !(cost_after < cost_before)) return false;
  *camera = fitted;
  *usable = std::move(posed);
  *rms_px = std::sqrt(cost_after / std::max(1, count_inliers(*usable)));
  return true;
}

}  // namespace

RefinementOutcome refine_with_outliers(const std::vector<View>& views,
                                       const CalibrationOptions& options,
                                       const Eigen::MatrixXd& basis, int needed_views,
                                       std::vector<UsableView>* usable, ModelParams* camera,
                                       CalibrationResult* result) {
  RefinementOutcome outcome;
  int sample_iterations = 0;
  double sample_rms = 0.0;
  if (fit_sample_first(views, options, basis, usable, camera, &sample_iterations, &sample_rms)) {
    result->stages.push_back({"sample of " + std::to_string(kSampleViews) + " views (" +
                                  std::to_string(sample_iterations) + " iterations)",
                              sample_rms});
  }
  auto refinement = std::make_unique<Refinement>(views, basis, options, usable, camera);
  // Least squares first: on data without outliers (the common case) its result is the
  // answer, and every further solve costs a Ceres preprocessing pass. Ceres to loose
  // tolerances (non-monotonic steps, Refinement::solve), then Gauss-Newton to the tight
  // ones, whose last system is the covariance's; Ceres to the tight ones where that fails
  // (a step that does not lower the cost, or a singular system).
  record(refinement->solve(false), result);
  {
    const int loose_iterations = result->iterations;
    int polish_iterations = 0;
    const bool polished =
        result->converged &&
        (settle_on_null_value(views, options, basis, usable, camera, &outcome.final_system,
                              &polish_iterations) ||
         gauss_newton_polish(views, basis, options.num_threads, options.function_tolerance,
                             options.parameter_tolerance, options.max_iterations, usable, camera,
                             &outcome.final_system, &polish_iterations));
    if (polished) {
      result->iterations = loose_iterations + polish_iterations;
    } else {
      outcome.final_system.reset();
      refinement->load_poses();
      record(refinement->solve(true), result);
      result->iterations += loose_iterations;
    }
  }
  result->stages.push_back({"least squares", total_rms(*camera, *usable, views)});
  outcome.ok = true;
  if (!options.reject_outliers) return outcome;

  double sigma = std::max(robust_sigma(*camera, *usable, views), kMinRobustSigmaPx);
  int above = count_above(*camera, *usable, views, options.outlier_threshold * sigma);
  // Many outliers may have pulled the least-squares fit (and hidden among the inliers):
  // robust passes (IRLS with Huber weights, each scale from the previous pass) then
  // separate them. A few (Gaussian noise alone puts 3.7e-6 of the points beyond 5 sigma)
  // are simply removed below.
  constexpr double kRobustPassesAboveFraction = 1e-3;
  const bool robust = above > kRobustPassesAboveFraction * count_inliers(*usable);
  if (robust) {
    for (int pass = 0; pass < 3; ++pass) {
      set_huber_weights(*camera, *usable, views, options.huber_threshold * sigma,
                        refinement.get());
      refinement->solve(false);
      sigma = std::max(robust_sigma(*camera, *usable, views), kMinRobustSigmaPx);
    }
    above = count_above(*camera, *usable, views, options.outlier_threshold * sigma);
    result->stages.push_back({"robust passes", total_rms(*camera, *usable, views)});
  }
  result->robust_sigma_px = sigma;
  // With no point beyond the threshold after plain least squares, that fit is final.
  if (above == 0 && !robust) return outcome;

  const double threshold = options.outlier_threshold * sigma;
  std::vector<Eigen::Vector2d> residuals;
  bool weights_are_huber = robust;
  bool settled = false;
  for (int round = 0; round < kMaxRejectionRounds + 1; ++round) {
    // Classify every point against the current fit.
    bool changed = false;
    std::vector<char> keep(usable->size(), 1);
    int dropped = 0;
    for (size_t v = 0; v < usable->size(); ++v) {
      UsableView& u = (*usable)[v];
      const View& view = views[u.index];
      view_ssr(*camera, u, view, &residuals);
      int outliers = 0;
      for (size_t i = 0; i < residuals.size(); ++i) {
        // A NaN residual (never expected) counts as an outlier, not as an inlier.
        const char inlier = residuals[i].norm() <= threshold ? 1 : 0;
        if (inlier != u.inlier[i]) changed = true;
        u.inlier[i] = inlier;
        if (!inlier) ++outliers;
      }
      const int inliers = static_cast<int>(residuals.size()) - outliers;
      if (outliers > options.max_outlier_fraction * static_cast<double>(residuals.size()) ||
          inliers < 4) {
        ViewResult& vr = result->views[u.index];
        vr.problem = std::to_string(outliers) + " of its " + std::to_string(residuals.size()) +
                     " points are outliers (residual above " + format_px(threshold) +
                     " px); dropped";
        vr.num_outliers = outliers;
        vr.outlier_indices.clear();
        double all = 0.0;
        for (size_t i = 0; i < u.inlier.size(); ++i) {
          if (!u.inlier[i]) vr.outlier_indices.push_back(static_cast<int>(i));
          all += residuals[i].squaredNorm();
        }
        vr.rms_all_px = std::isfinite(all) ? std::sqrt(all / std::max<size_t>(1, residuals.size())) : 0.0;
        vr.residuals = residuals;
        vr.T_cam_board = u.T_cam_board;
        result->warnings.push_back(view_label(view, u.index) + " dropped: " + vr.problem);
        keep[v] = 0;
        ++dropped;
      }
    }
    if (!changed && !weights_are_huber && dropped == 0) {  // A fixed point.
      settled = true;
      break;
    }
    // The last round only classifies (against the last fit): the flags then describe it.
    if (round == kMaxRejectionRounds) break;
    if (dropped > 0) {
      std::vector<UsableView> kept;
      for (size_t v = 0; v < usable->size(); ++v) {
        if (keep[v]) kept.push_back(std::move((*usable)[v]));
      }
      *usable = std::move(kept);
      if (static_cast<int>(usable->size()) < needed_views) {
        outcome.ok = false;
        outcome.status = Status::kTooFewViews;
        outcome.problem = std::to_string(usable->size()) +
                          " views remain after dropping views whose points are mostly "
                          "outliers; this model needs at least " + std::to_string(needed_views) +
                          ". Check the corner files, or turn outlier rejection off.";
        return outcome;
      }
      // The problem's blocks follow the list of views: build it anew.
      refinement = std::make_unique<Refinement>(views, basis, options, usable, camera);
    }
    // The plain least-squares fit on the inliers. After a converged fit that lost only a
    // few points, Gauss-Newton reaches it in a step or two; otherwise Ceres, warm.
    int polish_iterations = 0;
    const bool polished =
        !weights_are_huber && result->converged && dropped == 0 &&
        (settle_on_null_value(views, options, basis, usable, camera, &outcome.final_system,
                              &polish_iterations) ||
         gauss_newton_polish(views, basis, options.num_threads, options.function_tolerance,
                             options.parameter_tolerance, options.max_iterations, usable, camera,
                             &outcome.final_system, &polish_iterations));
    if (polished) {
      result->iterations += polish_iterations;
      result->converged = true;
    } else {
      outcome.final_system.reset();
      refinement->load_poses();
      for (size_t v = 0; v < usable->size(); ++v) {
        std::vector<double>& w = refinement->sqrt_weights(v);
        for (size_t i = 0; i < w.size(); ++i) w[i] = (*usable)[v].inlier[i] ? 1.0 : 0.0;
      }
      record(refinement->solve(true), result);
    }
    weights_are_huber = false;
    result->stages.push_back({polished ? "inliers (Gauss-Newton polish)" : "inliers (refinement)",
                              total_rms(*camera, *usable, views)});
  }
  if (!settled) {
    result->warnings.push_back(
        "outlier rejection did not settle in " + std::to_string(kMaxRejectionRounds) +
        " rounds (points near the threshold of " + format_px(threshold) +
        " px move in and out); the flags describe the last fit, whose inlier set differs from "
        "the one it was fitted to");
  }
  return outcome;
}

}  // namespace camcalib::detail
