#include "pipeline/outliers.h"

#include <cmath>
#include <memory>
#include <sstream>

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

}  // namespace

RefinementOutcome refine_with_outliers(const std::vector<View>& views,
                                       const CalibrationOptions& options,
                                       const Eigen::MatrixXd& basis, int needed_views,
                                       std::vector<UsableView>* usable, ModelParams* camera,
                                       CalibrationResult* result) {
  RefinementOutcome outcome;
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
        gauss_newton_polish(views, basis, options.num_threads, options.function_tolerance,
                            options.parameter_tolerance, options.max_iterations, usable, camera,
                            &outcome.final_system, &polish_iterations);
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
        gauss_newton_polish(views, basis, options.num_threads, options.function_tolerance,
                            options.parameter_tolerance, options.max_iterations, usable, camera,
                            &outcome.final_system, &polish_iterations);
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
