#include "pipeline/outliers.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "camcalib/models/models.h"
#include "pipeline/initialise.h"

namespace camcalib::detail {

namespace {

std::string format_px(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

void record(const ceres::Solver::Summary& summary, RefinementOutcome* outcome) {
  outcome->iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
  outcome->converged = summary.termination_type == ceres::CONVERGENCE;
  outcome->solver_message = summary.message;
}

// Each camera's robust sigma (views.h: robust_sigma_of_norms) over its inliers, at least
// kMinRobustSigmaPx.
std::vector<double> camera_sigmas(const JointProblem& problem) {
  std::vector<std::vector<double>> norms(problem.cameras.size());
  std::vector<Eigen::Vector2d> residuals;
  for (const JointFrame& frame : problem.frames) {
    for (const JointObservation& o : frame.observations) {
      observation_ssr(problem, frame, o, &residuals);
      for (size_t i = 0; i < residuals.size(); ++i) {
        if (o.inlier[i]) norms[static_cast<size_t>(o.camera)].push_back(residuals[i].norm());
      }
    }
  }
  std::vector<double> sigma(problem.cameras.size());
  for (size_t c = 0; c < sigma.size(); ++c) {
    sigma[c] = std::max(robust_sigma_of_norms(&norms[c]), kMinRobustSigmaPx);
  }
  return sigma;
}

// Inlier points whose residual norm exceeds their camera's threshold (or is not finite).
int count_above(const JointProblem& problem, const std::vector<double>& threshold) {
  int n = 0;
  std::vector<Eigen::Vector2d> residuals;
  for (const JointFrame& frame : problem.frames) {
    for (const JointObservation& o : frame.observations) {
      observation_ssr(problem, frame, o, &residuals);
      for (size_t i = 0; i < residuals.size(); ++i) {
        if (o.inlier[i] && !(residuals[i].norm() <= threshold[static_cast<size_t>(o.camera)])) ++n;
      }
    }
  }
  return n;
}

// Huber weights for iteratively reweighted least squares: 1 inside `width` px (per
// camera), width / |r| outside (Huber 1964); sqrt of them scales each point's residual.
void set_huber_weights(const JointProblem& problem, const std::vector<double>& width,
                       JointRefinement* refinement) {
  std::vector<Eigen::Vector2d> residuals;
  for (size_t f = 0; f < problem.frames.size(); ++f) {
    const JointFrame& frame = problem.frames[f];
    for (size_t o = 0; o < frame.observations.size(); ++o) {
      const JointObservation& observation = frame.observations[o];
      observation_ssr(problem, frame, observation, &residuals);
      const double h = width[static_cast<size_t>(observation.camera)];
      std::vector<double>& w = refinement->sqrt_weights(f, o);
      for (size_t i = 0; i < residuals.size(); ++i) {
        const double norm = residuals[i].norm();
        w[i] = std::isfinite(norm) && norm > h ? std::sqrt(h / norm) : 1.0;
      }
    }
  }
}

// The camera's null coefficient (-1 if none, or held).
int free_null_coefficient(const JointCamera& camera) {
  const int c = model_info(camera.camera.model).first_order_null_coefficient;
  return c < 0 || c >= camera.basis.rows() || camera.basis.row(c).isZero() ? -1 : c;
}

// The basis without the columns that move coefficient `c`, and the (one) column that does.
Eigen::MatrixXd basis_without(const Eigen::MatrixXd& basis, int c, int* column) {
  std::vector<int> kept;
  *column = -1;
  for (int col = 0; col < basis.cols(); ++col) {
    if (basis(c, col) == 0.0) {
      kept.push_back(col);
    } else {
      *column = col;
    }
  }
  Eigen::MatrixXd held(basis.rows(), static_cast<int>(kept.size()));
  for (size_t col = 0; col < kept.size(); ++col) held.col(static_cast<int>(col)) = basis.col(kept[col]);
  return held;
}

// A minimum on a coefficient's first-order null value (ds: xi = 0, models/model.h): there
// d pixel / d coefficient is a combination of the other parameters' columns, J^T J is
// singular, and Gauss-Newton or Levenberg-Marquardt approach the point only linearly (22
// iterations after the loose solve on calib_bench's 3,000 ds views, whose minimum is
// there; 119 from the true camera). The null value is a stationary point of the cost with
// the other parameters refitted, whatever the data; where the data barely determine the
// coefficient (ds on a narrow lens) the valley around it is flat and a solver crawls along
// it. When the solve ends within kNearNull of the value (in any camera), the fit with the
// coefficient held there (a regular problem) is tried. The gradient along the coefficient
// is then 0 (the null property), and the point is taken when its cost is not above the
// solve's and it is a minimum: for each held coefficient, the cost rises to second order
// along its profile, the coefficient moved by h and every other unknown re-fitted to first
// order (the frame poses following): c(h) = c0 + a h^2 + ..., a from second differences at
// two steps (Richardson). True with the problem there and `*final_system` the full system
// at it; false with everything as it was.
constexpr double kNearNull = 0.01;

bool settle_on_null_value(const CalibrationOptions& solver, JointProblem* problem,
                          std::optional<JointSystem>* final_system, int* iterations) {
  struct Held {
    size_t camera;
    int coefficient;
    int column;
  };
  std::vector<Held> held;
  for (size_t c = 0; c < problem->cameras.size(); ++c) {
    const JointCamera& camera = problem->cameras[c];
    const int coefficient = free_null_coefficient(camera);
    if (coefficient < 0) continue;
    const ModelInfo& info = model_info(camera.camera.model);
    if (std::abs(camera.camera.params[coefficient] - info.first_order_null_value) > kNearNull) continue;
    held.push_back({c, coefficient, -1});
  }
  if (held.empty()) return false;
  JointProblem held_problem = *problem;
  for (Held& h : held) {
    JointCamera& camera = held_problem.cameras[h.camera];
    camera.basis = basis_without(camera.basis, h.coefficient, &h.column);
    camera.camera.params[h.coefficient] = model_info(camera.camera.model).first_order_null_value;
  }
  const double start_ssr = joint_ssr(*problem, solver.num_threads);
  const JointUnknowns start = joint_unknowns(*problem);
  const auto give_up = [&] {
    restore_unknowns(start, problem);
    return false;
  };
  std::optional<JointSystem> held_system;
  int held_iterations = 0;
  if (!joint_gauss_newton(solver, &held_problem, &held_system, &held_iterations)) return give_up();
  restore_unknowns(joint_unknowns(held_problem), problem);
  JointSystem full = joint_system(*problem, solver.num_threads, true);
  // (The two sums add the same terms in different orders: a relative 1e-12 apart.)
  if (!full.ok || !(full.ssr <= start_ssr * (1.0 + 1e-12))) return give_up();
  const JointLayout layout = joint_layout(*problem);
  std::vector<char> is_held(static_cast<size_t>(layout.size), 0);
  for (const Held& h : held) is_held[static_cast<size_t>(layout.offset[h.camera] + h.column)] = 1;
  std::vector<int> kept;
  for (int i = 0; i < layout.size; ++i) {
    if (!is_held[static_cast<size_t>(i)]) kept.push_back(i);
  }
  Eigen::MatrixXd S_kept(kept.size(), kept.size());
  for (size_t a = 0; a < kept.size(); ++a) {
    for (size_t b = 0; b < kept.size(); ++b) S_kept(a, b) = full.S(kept[a], kept[b]);
  }
  Eigen::MatrixXd S_kept_inverse;
  Eigen::VectorXd weakest;
  if (!invert_jacobi_scaled(S_kept, &S_kept_inverse, &weakest)) return give_up();
  const JointUnknowns at = joint_unknowns(*problem);
  for (const Held& h : held) {
    const int j = layout.offset[h.camera] + h.column;
    Eigen::VectorXd S_kept_j(kept.size());
    for (size_t a = 0; a < kept.size(); ++a) S_kept_j[a] = full.S(kept[a], j);
    const Eigen::VectorXd refit = -S_kept_inverse * S_kept_j;
    // The profile direction, scaled so that the coefficient moves by 1.
    Eigen::VectorXd v = Eigen::VectorXd::Zero(layout.size);
    v[j] = 1.0 / problem->cameras[h.camera].basis(h.coefficient, h.column);
    for (size_t a = 0; a < kept.size(); ++a) v[kept[a]] = v[j] * refit[a];
    const auto ssr_along = [&](double step) {
      joint_step(full, step * v, false, problem);
      const double ssr = joint_ssr(*problem, solver.num_threads);
      restore_unknowns(at, problem);
      return ssr;
    };
    constexpr double step = 1e-3;
    const double d1 = (ssr_along(step) + ssr_along(-step) - 2.0 * full.ssr) / (step * step);
    const double d2 = (ssr_along(2 * step) + ssr_along(-2 * step) - 2.0 * full.ssr) / (4 * step * step);
    const double curvature = (4.0 * d1 - d2) / 3.0;
    if (!(curvature > 0.0)) return give_up();
  }
  *final_system = std::move(full);
  *iterations = held_iterations;
  return true;
}

// Whether the data barely determine coefficient `coefficient` of camera `c` at the fit's
// point: it is within 3 standard deviations of `value`, or its standard deviation exceeds
// kUndeterminedSigma (a flat valley: ds on a 65-degree lens, xi = -0.198 +- 0.066 from 40
// views, where a 150-degree lens gives -0.201 +- 0.003), or it cannot be computed.
constexpr double kUndeterminedSigma = 0.02;

bool barely_determined(const JointProblem& problem, const JointSystem& system,
                       const Eigen::MatrixXd& inverse, size_t c, int coefficient, double value) {
  const JointLayout layout = joint_layout(problem);
  const double dof = 2.0 * joint_inliers(problem) - static_cast<double>(layout.size) -
                     6.0 * static_cast<double>(problem.frames.size());
  if (!(dof > 0.0)) return true;
  const JointCamera& camera = problem.cameras[c];
  const int k = static_cast<int>(camera.basis.cols());
  const Eigen::RowVectorXd row = camera.basis.row(coefficient);
  const double variance = system.ssr / dof *
                          (row * inverse.block(layout.offset[c], layout.offset[c], k, k) *
                           row.transpose())(0, 0);
  const double sigma = std::sqrt(std::max(variance, 0.0));
  return !std::isfinite(sigma) || sigma > kUndeterminedSigma ||
         std::abs(camera.camera.params[coefficient] - value) <= 3.0 * sigma;
}

// Above sample_start_above frames (outliers.h) the loose solve starts from a fit of a
// spread sample of kSampleViews of them: the cameras then start next to their minimum, and
// the iterations over every frame (each a pass over all the points) are those of the poses
// and the last digits (docs/method.md, "Many views: a sample first").
constexpr size_t kSampleViews = 40;
constexpr int kSampleMaxIterations = 30;

// The loose fit of the cameras on a spread sample of the frames, then every frame's pose
// from the bearings of its first view under that fit (or its own, where that costs less).
// True with the problem moved when the sample's fit converged within
// kSampleMaxIterations, determines the cameras (its covariance exists, the scaled system's
// condition number is below 1e8, and no null coefficient is barely determined near its
// null value: otherwise the cost is a flat valley, and wherever the sample's solve stopped
// in it is no better a start than the initial one), and the start it gives costs less
// over every frame than the initial one; false with everything as it was. `*iterations`:
// the sample fit's; `*rms_px`: the start's RMS over every frame.
bool fit_sample_first(const CalibrationOptions& solver, JointProblem* problem, int* iterations,
                      double* rms_px) {
  if (problem->frames.size() <= sample_start_above || joint_layout(*problem).size == 0) return false;
  JointProblem sample;
  sample.cameras = problem->cameras;
  for (size_t f : spread_sample(problem->frames.size(), kSampleViews)) {
    sample.frames.push_back(problem->frames[f]);
  }
  {
    CalibrationOptions sample_options = solver;
    sample_options.max_iterations = std::min(solver.max_iterations, kSampleMaxIterations);
    JointRefinement refinement(sample_options, &sample);
    const ceres::Solver::Summary summary = refinement.solve(false);
    *iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    if (summary.termination_type != ceres::CONVERGENCE) return false;
    for (const JointCamera& camera : sample.cameras) {
      if (!camera.camera.params.allFinite()) return false;
    }
  }
  const JointSystem system = joint_system(sample, solver.num_threads, false);
  Eigen::MatrixXd inverse;
  Eigen::VectorXd weakest;
  if (!system.ok || !invert_jacobi_scaled(system.S, &inverse, &weakest)) return false;
  // A combination of the parameters the sample barely determines (condition number of the
  // Jacobi-scaled system above 1e8, as the warning of diagnostics.cc says it: opencv8 with
  // k1..k6 free) is a flat valley too, wherever the sample stopped in it.
  const JacobiScaledEigen scaled = jacobi_scaled_eigen(system.S);
  const Eigen::VectorXd& eigenvalues = scaled.eigen.eigenvalues();
  if (scaled.eigen.info() != Eigen::Success ||
      !(eigenvalues[0] >= 1e-8 * eigenvalues[eigenvalues.size() - 1])) {
    return false;
  }
  for (size_t c = 0; c < sample.cameras.size(); ++c) {
    const int coefficient = free_null_coefficient(sample.cameras[c]);
    if (coefficient >= 0 &&
        barely_determined(sample, system, inverse, c, coefficient,
                          model_info(sample.cameras[c].camera.model).first_order_null_value)) {
      return false;
    }
  }
  // Every frame's cost before and after: the fitted cameras, and the cheaper of the frame's
  // own pose and the one from its first view's bearings.
  JointProblem posed = *problem;
  for (size_t c = 0; c < posed.cameras.size(); ++c) {
    posed.cameras[c].camera = sample.cameras[c].camera;
    posed.cameras[c].T_cam_ref = sample.cameras[c].T_cam_ref;
  }
  const size_t num_frames = posed.frames.size();
  std::vector<double> before(num_frames, 0.0), after(num_frames, 0.0);
  parallel_over_views(num_frames, solver.num_threads, [&](int, size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      JointFrame& frame = posed.frames[f];
      for (const JointObservation& o : frame.observations) {
        before[f] += observation_ssr(*problem, problem->frames[f], o);
        after[f] += observation_ssr(posed, frame, o);
      }
      const JointObservation& first = frame.observations.front();
      const JointCamera& camera = posed.cameras[static_cast<size_t>(first.camera)];
      SE3 T_cam_board;
      if (!pose_from_bearings(camera.camera, observed_view(posed, first), &T_cam_board)) continue;
      JointFrame moved = frame;
      moved.T_ref_board = camera.reference ? T_cam_board : camera.T_cam_ref.inverse() * T_cam_board;
      double cost = 0.0;
      for (const JointObservation& o : moved.observations) cost += observation_ssr(posed, moved, o);
      if (cost < after[f] || !std::isfinite(after[f])) {
        frame.T_ref_board = moved.T_ref_board;
        after[f] = cost;
      }
    }
  });
  double cost_before = 0.0, cost_after = 0.0;
  for (size_t f = 0; f < num_frames; ++f) {
    cost_before += before[f];
    cost_after += after[f];
  }
  if (!std::isfinite(cost_after) || !(cost_after < cost_before)) return false;
  restore_unknowns(joint_unknowns(posed), problem);
  *rms_px = std::sqrt(cost_after / std::max(1, joint_inliers(*problem)));
  return true;
}

}  // namespace

double joint_rms(const JointProblem& problem, int num_threads) {
  return std::sqrt(joint_ssr(problem, num_threads) / std::max(1, joint_inliers(problem)));
}

RefinementOutcome refine_with_outliers(const CalibrationOptions& solver, RefinementStart start,
                                       JointProblem* problem) {
  RefinementOutcome outcome;
  const size_t num_cameras = problem->cameras.size();
  outcome.robust_sigma_px.assign(num_cameras, 0.0);
  int sample_iterations = 0;
  double sample_rms = 0.0;
  if (start == RefinementStart::kInitialised &&
      fit_sample_first(solver, problem, &sample_iterations, &sample_rms)) {
    outcome.stages.push_back({"sample of " + std::to_string(kSampleViews) + " views (" +
                                  std::to_string(sample_iterations) + " iterations)",
                              sample_rms});
  }
  auto refinement = std::make_unique<JointRefinement>(solver, problem);
  // Gauss-Newton to the tight tolerances from a point next to the minimum, whose last
  // system is the covariance's; at a coefficient's null value the fit with it held.
  const auto polish = [&](int* iterations) {
    if (!settle_on_null_value(solver, problem, &outcome.final_system, iterations) &&
        !joint_gauss_newton(solver, problem, &outcome.final_system, iterations)) {
      return false;
    }
    outcome.solver_message = "Gauss-Newton on the reduced system: converged in " +
                             std::to_string(*iterations) + " steps";
    return true;
  };
  if (start == RefinementStart::kNearMinimum) {
    // The start is each camera at its own minimum: Gauss-Newton reaches the joint one in a
    // few steps, each one pass over the frames. Ceres (damped) where it fails, from the
    // last point whose cost did not rise.
    int iterations = 0;
    if (polish(&iterations)) {
      outcome.iterations = iterations;
      outcome.converged = true;
    } else {
      outcome.final_system.reset();
      outcome.iterations = iterations;
      refinement->load();
      record(refinement->solve(true), &outcome);
    }
  } else {
    // Least squares first: on data without outliers (the common case) its result is the
    // answer, and every further solve costs a Ceres preprocessing pass. Ceres to loose
    // tolerances (non-monotonic steps, JointRefinement::solve), then Gauss-Newton to the
    // tight ones; Ceres to the tight ones where that fails (a step that does not lower the
    // cost, or a singular system).
    record(refinement->solve(false), &outcome);
    int iterations = 0;
    if (outcome.converged && polish(&iterations)) {
      outcome.iterations += iterations;
    } else {
      outcome.final_system.reset();
      outcome.iterations += iterations;
      refinement->load();
      record(refinement->solve(true), &outcome);
    }
  }
  outcome.stages.push_back({"least squares", joint_rms(*problem, solver.num_threads)});
  outcome.ok = true;
  if (!solver.reject_outliers) return outcome;

  std::vector<double> sigma = camera_sigmas(*problem);
  const auto thresholds = [&](bool huber) {
    std::vector<double> t(num_cameras);
    for (size_t c = 0; c < num_cameras; ++c) {
      const JointCamera& camera = problem->cameras[c];
      t[c] = (huber ? camera.huber_threshold : camera.outlier_threshold) * sigma[c];
    }
    return t;
  };
  int above = count_above(*problem, thresholds(false));
  // Many outliers may have pulled the least-squares fit (and hidden among the inliers):
  // robust passes (IRLS with Huber weights, each scale from the previous pass) then
  // separate them. A few (Gaussian noise alone puts 3.7e-6 of the points beyond 5 sigma)
  // are simply removed below.
  constexpr double kRobustPassesAboveFraction = 1e-3;
  const bool robust = above > kRobustPassesAboveFraction * joint_inliers(*problem);
  if (robust) {
    outcome.final_system.reset();  // Of the point before the robust passes.
    refinement->load();  // The polish may have moved the problem since the last solve.
    for (int pass = 0; pass < 3; ++pass) {
      set_huber_weights(*problem, thresholds(true), refinement.get());
      refinement->solve(false);
      sigma = camera_sigmas(*problem);
    }
    above = count_above(*problem, thresholds(false));
    outcome.stages.push_back({"robust passes", joint_rms(*problem, solver.num_threads)});
  }
  outcome.robust_sigma_px = sigma;
  // With no point beyond the threshold after plain least squares, that fit is final.
  if (above == 0 && !robust) return outcome;

  // The thresholds: from the least-squares (or robust) fit, then once more from the first
  // fit on the inliers and after a round that dropped a view, the fits whose residuals no
  // longer hold the points rejected; otherwise held, so that the rounds reach a fixed point.
  // In a rig, a view that fits alone but not with the other cameras pulls the shared
  // frame's pose and every camera's first sigma; only the refit shows its camera's own.
  std::vector<double> threshold = thresholds(false);
  bool reestimate = true;
  std::vector<Eigen::Vector2d> residuals;
  bool weights_are_huber = robust;
  bool settled = false;
  std::vector<std::string> kept_in_last_round;
  for (int round = 0; round < max_rejection_rounds + 1; ++round) {
    // Classify every point against the current fit; the last round only classifies (against
    // the last fit: the flags then describe it) and drops nothing.
    const bool last = round == max_rejection_rounds;
    bool changed = false;
    int dropped = 0;
    for (JointFrame& frame : problem->frames) {
      std::vector<JointObservation> kept;
      for (JointObservation& o : frame.observations) {
        const double t = threshold[static_cast<size_t>(o.camera)];
        observation_ssr(*problem, frame, o, &residuals);
        const std::vector<char> fitted = last ? o.inlier : std::vector<char>();
        int outliers = 0;
        for (size_t i = 0; i < residuals.size(); ++i) {
          // A NaN residual (never expected) counts as an outlier, not as an inlier.
          const char inlier = residuals[i].norm() <= t ? 1 : 0;
          if (inlier != o.inlier[i]) changed = true;
          o.inlier[i] = inlier;
          if (!inlier) ++outliers;
        }
        const int inliers = static_cast<int>(residuals.size()) - outliers;
        const JointCamera& camera = problem->cameras[static_cast<size_t>(o.camera)];
        if (!last && (outliers > camera.max_outlier_fraction * static_cast<double>(residuals.size()) ||
                      inliers < 4)) {
          DroppedView d;
          d.camera = o.camera;
          d.view = o.view;
          d.frame_id = frame.id;
          d.problem = std::to_string(outliers) + " of its " + std::to_string(residuals.size()) +
                      " points are outliers" + (num_cameras > 1 ? " in the joint solve" : "") +
                      " (residual above " + format_px(t) + " px); dropped";
          d.num_outliers = outliers;
          double all = 0.0;
          for (size_t i = 0; i < o.inlier.size(); ++i) {
            if (!o.inlier[i]) d.outlier_indices.push_back(static_cast<int>(i));
            all += residuals[i].squaredNorm();
          }
          d.rms_all_px = std::isfinite(all) ? std::sqrt(all / std::max<size_t>(1, residuals.size())) : 0.0;
          d.residuals = residuals;
          d.T_cam_board = observation_pose(*problem, frame, o);
          outcome.warnings.push_back(observation_label(*problem, frame, o) + " dropped: " + d.problem);
          outcome.dropped.push_back(std::move(d));
          ++dropped;
        } else {
          // In the last round a view the rule would drop keeps the flags it was fitted with
          // (it may have too few inliers left for its pose), and is named below.
          if (last && (outliers > camera.max_outlier_fraction * static_cast<double>(residuals.size()) ||
                       inliers < 4)) {
            o.inlier = fitted;
            kept_in_last_round.push_back(observation_label(*problem, frame, o));
          }
          kept.push_back(std::move(o));
        }
      }
      frame.observations = std::move(kept);
    }
    if (!changed && !weights_are_huber && dropped == 0) {  // A fixed point.
      settled = true;
      break;
    }
    if (last) break;
    if (dropped > 0) {
      problem->frames.erase(std::remove_if(problem->frames.begin(), problem->frames.end(),
                                           [](const JointFrame& f) { return f.observations.empty(); }),
                            problem->frames.end());
      for (size_t c = 0; c < num_cameras; ++c) {
        const JointCamera& camera = problem->cameras[c];
        const int remaining = joint_views(*problem, static_cast<int>(c));
        if (remaining >= camera.needed_views) continue;
        outcome.ok = false;
        outcome.status = Status::kTooFewViews;
        outcome.problem = (camera.name.empty() ? std::string() : "camera " + camera.name + ": ") +
                          std::to_string(remaining) +
                          " views remain after dropping views whose points are mostly "
                          "outliers; this model needs at least " +
                          std::to_string(camera.needed_views) +
                          ". Check the corner files, or turn outlier rejection off.";
        return outcome;
      }
      // The problem's blocks follow the frames and views: build it anew.
      refinement = std::make_unique<JointRefinement>(solver, problem);
    }
    // The plain least-squares fit on the inliers. After a converged fit that lost a few
    // points (or views), Gauss-Newton reaches it in a step or two; otherwise Ceres, warm,
    // from where Gauss-Newton stopped.
    int iterations = 0;
    const bool polished = !weights_are_huber && outcome.converged && polish(&iterations);
    outcome.iterations += iterations;
    if (polished) {
      outcome.converged = true;
    } else {
      outcome.final_system.reset();
      refinement->load();
      refinement->weights_from_inliers();
      record(refinement->solve(true), &outcome);
    }
    weights_are_huber = false;
    outcome.stages.push_back({polished ? "inliers (Gauss-Newton polish)" : "inliers (refinement)",
                              joint_rms(*problem, solver.num_threads)});
    if (reestimate || dropped > 0) {
      sigma = camera_sigmas(*problem);
      threshold = thresholds(false);
      outcome.robust_sigma_px = sigma;
      reestimate = false;
    }
  }
  if (!settled) {
    std::string limits;
    for (size_t c = 0; c < num_cameras; ++c) {
      limits += (c == 0 ? "" : ", ") + format_px(threshold[c]) + " px" +
                (problem->cameras[c].name.empty() ? "" : " (camera " + problem->cameras[c].name + ")");
    }
    outcome.warnings.push_back(
        "outlier rejection did not settle in " + std::to_string(max_rejection_rounds) +
        " rounds (points near the threshold of " + limits +
        " move in and out); the flags describe the last fit, whose inlier set differs from "
        "the one it was fitted to" +
        (kept_in_last_round.empty()
             ? std::string()
             : "; mostly outliers in the last fit but kept with the flags it was fitted with: " +
                   [&] {
                     std::string list;
                     for (size_t i = 0; i < kept_in_last_round.size(); ++i) {
                       list += (i == 0 ? "" : ", ") + kept_in_last_round[i];
                     }
                     return list;
                   }()));
  }
  return outcome;
}

}  // namespace camcalib::detail
