#include "camcalib/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "homography.h"
#include "pipeline/calibrate_camera.h"
#include "pipeline/covariance.h"
#include "pipeline/diagnostics.h"
#include "pipeline/initialise.h"
#include "pipeline/joint.h"
#include "pipeline/outliers.h"
#include "pipeline/problem.h"
#include "pipeline/views.h"

namespace camcalib {

const char* status_name(Status status) {
  switch (status) {
    case Status::kSuccess: return "success";
    case Status::kInvalidInput: return "invalid input";
    case Status::kTooFewViews: return "too few views";
    case Status::kTooFewPoints: return "too few points";
    case Status::kCollinearPoints: return "collinear points";
    case Status::kDegenerateViews: return "degenerate views";
    case Status::kNoConvergence: return "no convergence";
    case Status::kDisconnectedCameras: return "disconnected cameras";
  }
  return "unknown";
}

std::vector<std::string> CalibrationResult::estimated_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < camera.num_params(); ++i) {
    if (estimated[static_cast<size_t>(i)]) names.push_back(camera.param_name(i));
  }
  return names;
}

namespace {

using Clock = std::chrono::steady_clock;
using detail::ModelParams;
using detail::UsableView;
using detail::view_label;

std::string format_px(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

// A failed result: whatever stage was reached, with every number made finite (a stage
// that met a point outside the model's valid region has an infinite RMS), so that no
// caller ever sees a NaN or an infinity.
CalibrationResult fail(CalibrationResult result, Status status, std::string message,
                       Clock::time_point start) {
  auto finite = [](double& x) {
    if (!std::isfinite(x)) x = 0.0;
  };
  result.status = status;
  result.message = std::move(message);
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  finite(result.rms_px);
  finite(result.rms_all_px);
  finite(result.initial_rms_px);
  finite(result.robust_sigma_px);
  for (auto& stage : result.stages) finite(stage.rms_px);
  if (!result.camera.params().allFinite()) {
    result.camera = Camera(result.camera.model(),
                           CameraParams(result.camera.params().unaryExpr(
                               [](double x) { return std::isfinite(x) ? x : 0.0; })),
                           result.camera.image_width(), result.camera.image_height());
  }
  if (result.std_dev.size() != result.camera.num_params() || !result.std_dev.allFinite() ||
      !result.covariance.allFinite()) {
    result.std_dev.setZero(result.camera.num_params());
    result.covariance.setZero(result.camera.num_params(), result.camera.num_params());
  }
  result.camera_frame_covariance.resize(0, 0);
  result.pixel_noise_px = 0.0;
  for (auto& view : result.views) {
    finite(view.rms_px);
    finite(view.rms_all_px);
    for (auto& r : view.residuals) {
      if (!r.allFinite()) r.setZero();
    }
    if (!view.T_cam_board.matrix().allFinite()) view.T_cam_board = SE3();
  }
  return result;
}

bool finite_non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

// Checks of the options that need no data; an empty string when they are fine.
std::string check_options(const CalibrationOptions& options, const ModelInfo& info,
                          std::vector<int>* coefficients) {
  if (options.fix_focal_length && !options.initial_guess) {
    return "fix_focal_length needs an initial guess of the camera (initial_guess)";
  }
  if (options.fix_aspect_ratio && !options.initial_guess &&
      !(std::isfinite(options.aspect_ratio) && options.aspect_ratio > 0.0)) {
    return "aspect_ratio must be a positive finite number";
  }
  if (options.fix_principal_point && !options.initial_guess &&
      (options.image_width <= 0 || options.image_height <= 0)) {
    return "fix_principal_point needs the image size (to put it at the centre) or an initial "
           "guess";
  }
  if (options.initial_guess) {
    const Camera& guess = *options.initial_guess;
    if (guess.model() != options.model) {
      return std::string("the initial guess is a ") + guess.model_name() +
             " camera, but the model to calibrate is " + info.name;
    }
    const CameraParams& g = guess.params();
    const bool valid = visit_model(options.model, [&](auto model) {
      return decltype(model)::params_valid(g.data());
    });
    if (!g.allFinite() || !(g[kFx] > 0.0) || !(g[kFy] > 0.0) || !valid) {
      return std::string("the initial guess must have finite parameters, positive fx, fy and "
                         "coefficients valid for the ") + info.name + " model";
    }
  }
  if (options.max_iterations < 1) return "max_iterations must be at least 1";
  if (options.image_width < 0 || options.image_height < 0) {
    return "the image size must not be negative";
  }
  if (!(std::isfinite(options.outlier_threshold) && options.outlier_threshold > 0.0)) {
    return "outlier_threshold must be a positive finite number of robust sigmas";
  }
  if (!(std::isfinite(options.huber_threshold) && options.huber_threshold > 0.0)) {
    return "huber_threshold must be a positive finite number of robust sigmas";
  }
  if (!(finite_non_negative(options.max_outlier_fraction) && options.max_outlier_fraction <= 1.0)) {
    return "max_outlier_fraction must be a number in [0, 1]";
  }
  if (!finite_non_negative(options.function_tolerance) ||
      !finite_non_negative(options.gradient_tolerance) ||
      !finite_non_negative(options.parameter_tolerance)) {
    return "the solver tolerances must be finite and not negative";
  }
  if (options.num_threads < 0) return "num_threads must be 0 (all cores) or positive";
  coefficients->clear();
  const std::vector<std::string> names = info.coefficient_names();
  if (!options.coefficients) {
    for (size_t i = 0; i < names.size(); ++i) {
      coefficients->push_back(kNumCommonParams + static_cast<int>(i));
    }
  } else {
    for (const std::string& name : *options.coefficients) {
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : " ") + n;
        return "the " + info.name + " model has no coefficient '" + name + "' (its coefficients: " +
               (list.empty() ? "none" : list) + ")";
      }
      const int index = kNumCommonParams + static_cast<int>(it - names.begin());
      if (std::find(coefficients->begin(), coefficients->end(), index) == coefficients->end()) {
        coefficients->push_back(index);
      }
    }
    std::sort(coefficients->begin(), coefficients->end());
  }
  return {};
}

// calibrate() on board points in units whose size is of order 1 (see calibrate()).
CalibrationResult calibrate_in_board_units(const std::vector<View>& views,
                                           const CalibrationOptions& options, bool diagnose) {
  const auto start = Clock::now();
  const ModelInfo& info = model_info(options.model);
  CalibrationResult result;
  result.camera = Camera(options.model,
                         CameraParams(CameraParams::Zero(info.num_params)),
                         options.image_width, options.image_height);
  result.std_dev.setZero(info.num_params);
  result.covariance.setZero(info.num_params, info.num_params);
  result.views.resize(views.size());

  // --- Options ---
  std::vector<int> coefficients;
  if (std::string problem = check_options(options, info, &coefficients); !problem.empty()) {
    return fail(std::move(result), Status::kInvalidInput, problem, start);
  }

  // --- Step 1: homographies; views that cannot give one are set aside ---
  // Estimated for every well-formed view on all cores (independent views, fixed chunks),
  // then taken in view order below, where malformed input stops everything.
  struct HomographyEstimate {
    bool collinear = false;
    std::optional<HomographyResult> h;
  };
  std::vector<HomographyEstimate> estimates(views.size());
  detail::parallel_over_views(views.size(), options.num_threads, [&](int, size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const View& view = views[i];
      if (view.board_points.size() != view.image_points.size() || view.board_points.size() < 4) {
        continue;
      }
      bool finite = true;
      for (size_t j = 0; j < view.board_points.size() && finite; ++j) {
        finite = view.board_points[j].allFinite() && view.image_points[j].allFinite();
      }
      if (!finite) continue;
      estimates[i].collinear =
          points_are_collinear(view.board_points) || points_are_collinear(view.image_points);
      if (!estimates[i].collinear) {
        estimates[i].h = estimate_homography(view.board_points, view.image_points);
      }
    }
  });
  std::vector<UsableView> usable;
  int too_few = 0, collinear = 0;
  double homography_ssr = 0.0;
  for (size_t i = 0; i < views.size(); ++i) {
    const View& view = views[i];
    ViewResult& vr = result.views[i];
    vr.name = view.name;
    vr.num_points = static_cast<int>(view.board_points.size());
    if (view.board_points.size() != view.image_points.size()) {
      return fail(std::move(result), Status::kInvalidInput,
                  view_label(view, i) + " has " + std::to_string(view.board_points.size()) +
                      " board points but " + std::to_string(view.image_points.size()) +
                      " image points", start);
    }
    for (size_t j = 0; j < view.board_points.size(); ++j) {
      if (!view.board_points[j].allFinite() || !view.image_points[j].allFinite()) {
        return fail(std::move(result), Status::kInvalidInput,
                    view_label(view, i) + ": point " + std::to_string(j) + " is not finite",
                    start);
      }
    }
    if (view.board_points.size() < 4) {
      vr.problem = "has " + std::to_string(view.board_points.size()) +
                   " points, at least 4 are needed";
      ++too_few;
    } else if (estimates[i].collinear) {
      vr.problem = "its points lie on one line";
      ++collinear;
    } else {
      const HomographyResult& h = *estimates[i].h;
      if (!h.ok) {
        vr.problem = h.problem;
        ++collinear;
      } else {
        UsableView u;
        u.index = static_cast<int>(i);
        u.H = h.H;
        u.inlier.assign(view.board_points.size(), 1);
        usable.push_back(u);
        homography_ssr += h.rms_px * h.rms_px * static_cast<double>(view.board_points.size());
        result.num_points += static_cast<int>(view.board_points.size());
        continue;
      }
    }
    result.warnings.push_back(view_label(view, i) + " skipped: " + vr.problem);
  }
  result.num_used_views = static_cast<int>(usable.size());
  result.stages.push_back({"homographies", std::sqrt(homography_ssr / std::max(1, result.num_points))});

  const bool known_centre = options.fix_principal_point && !options.estimate_skew;
  const int needed_views =
      options.initial_guess ? 1 : (known_centre ? 1 : (options.estimate_skew ? 3 : 2));
  const auto too_few_views = [&](size_t have, int too_few, int collinear) {
    std::string what = std::to_string(have) + " usable view" + (have == 1 ? "" : "s") +
                       " of " + std::to_string(views.size()) +
                       "; this model needs at least " + std::to_string(needed_views) +
                       (options.estimate_skew ? " (free skew)" : "");
    Status status = Status::kTooFewViews;
    if (too_few > 0 && too_few >= collinear) {
      status = Status::kTooFewPoints;
      what += ": " + std::to_string(too_few) + " view(s) have fewer than 4 points";
    } else if (collinear > 0) {
      status = Status::kCollinearPoints;
      what += ": " + std::to_string(collinear) +
              " view(s) have all their points on one line or in a degenerate configuration";
    }
    return fail(std::move(result), status,
                what + ". Add views of the whole board from different angles.", start);
  };
  if (static_cast<int>(usable.size()) < needed_views) {
    return too_few_views(usable.size(), too_few, collinear);
  }

  // --- Steps 2-4: the first camera and poses ---
  detail::InitialCamera init = detail::initialise(views, options, coefficients, &usable);
  if (!init.ok) return fail(std::move(result), init.status, init.problem, start);
  for (auto& stage : init.stages) result.stages.push_back(stage);
  if (!init.failed_views.empty()) {
    std::vector<char> failed(usable.size(), 0);
    for (size_t k = 0; k < init.failed_views.size(); ++k) {
      const UsableView& u = usable[init.failed_views[k]];
      failed[init.failed_views[k]] = 1;
      result.views[u.index].problem = init.view_problems[k];
      result.warnings.push_back(view_label(views[u.index], u.index) + " skipped: " +
                                init.view_problems[k]);
    }
    std::vector<UsableView> kept;
    for (size_t v = 0; v < usable.size(); ++v) {
      if (!failed[v]) kept.push_back(std::move(usable[v]));
    }
    usable = std::move(kept);
    result.num_used_views = static_cast<int>(usable.size());
    if (static_cast<int>(usable.size()) < needed_views) {
      return too_few_views(usable.size(), 0, 0);
    }
    result.stages.push_back({"usable poses", detail::total_rms(init.camera, usable, views)});
  }
  ModelParams camera = init.camera;
  result.camera = Camera(camera.model, camera.params, options.image_width, options.image_height);
  result.initial_rms_px = result.stages.back().rms_px;
  if (!std::isfinite(result.initial_rms_px)) {
    // Some board point is outside the valid region at the start: the refinement cannot
    // begin (Ceres would reject the first evaluation).
    return fail(std::move(result), Status::kNoConvergence,
                std::string("cannot start the refinement: with the ") +
                    (options.initial_guess ? "initial guess" : "initial camera") +
                    ", some board points lie behind the camera or outside the " + info.name +
                    " model's valid region; check that the corners belong to the board points" +
                    (options.initial_guess ? " and that the guess is for this camera"
                                           : " and that the lens model fits the lens"),
                start);
  }

  // --- Step 5: joint refinement, outliers rejected to a fixed point ---
  const Eigen::MatrixXd basis = detail::free_parameter_basis(
      options, info.num_params, coefficients, init.aspect_ratio, &result.estimated);
  const int k = static_cast<int>(basis.cols());
  // Coefficients the model says are redundant together (opencv8's k1..k6), all estimated.
  std::string redundancy;
  if (!info.jointly_redundant.empty()) {
    bool all_free = true;
    for (const std::string& name : info.jointly_redundant) {
      const int index = info.index_of(name);
      all_free = all_free && index >= 0 && result.estimated[static_cast<size_t>(index)];
    }
    if (all_free) redundancy = info.jointly_redundant_note;
  }
  const auto with_redundancy = [&](std::string message) {
    return redundancy.empty() ? message : message + " (" + redundancy + ")";
  };
  // A single camera is a rig of one (pipeline/joint.h): the same joint problem, refinement,
  // outlier rejection and covariance as a rig's, with one camera and a frame per view.
  detail::JointProblem problem = detail::single_camera_problem(camera, basis, views, usable);
  {
    detail::JointCamera& joint = problem.cameras[0];
    joint.outlier_threshold = options.outlier_threshold;
    joint.huber_threshold = options.huber_threshold;
    joint.max_outlier_fraction = options.max_outlier_fraction;
    joint.needed_views = needed_views;
  }
  detail::RefinementOutcome outcome =
      detail::refine_with_outliers(options, detail::RefinementStart::kInitialised, &problem);
  result.iterations = outcome.iterations;
  result.converged = outcome.converged;
  result.solver_message = outcome.solver_message;
  result.robust_sigma_px = outcome.robust_sigma_px[0];
  for (StageReport& stage : outcome.stages) result.stages.push_back(std::move(stage));
  for (std::string& warning : outcome.warnings) result.warnings.push_back(std::move(warning));
  for (detail::DroppedView& d : outcome.dropped) {
    ViewResult& vr = result.views[static_cast<size_t>(d.view)];
    vr.problem = d.problem;
    vr.num_outliers = d.num_outliers;
    vr.outlier_indices = d.outlier_indices;
    vr.rms_all_px = d.rms_all_px;
    vr.residuals = std::move(d.residuals);
    vr.T_cam_board = d.T_cam_board;
  }
  if (!outcome.ok) return fail(std::move(result), outcome.status, outcome.problem, start);
  camera = problem.cameras[0].camera;
  {
    std::vector<UsableView> refined;
    refined.reserve(problem.frames.size());
    for (detail::JointFrame& frame : problem.frames) {
      UsableView u = std::move(usable[static_cast<size_t>(frame.id)]);
      u.T_cam_board = frame.T_ref_board;
      u.inlier = std::move(frame.observations.front().inlier);
      refined.push_back(std::move(u));
    }
    usable = std::move(refined);
    problem = detail::single_camera_problem(camera, basis, views, usable);
  }
  result.num_used_views = static_cast<int>(usable.size());
  result.camera = Camera(camera.model, camera.params, options.image_width, options.image_height);

  // --- Residuals and RMS, over the inliers and over all points ---
  double ssr = 0.0, ssr_all = 0.0;
  int all_points = 0;
  result.num_points = 0;
  result.num_outliers = 0;
  for (const auto& u : usable) {
    ViewResult& vr = result.views[u.index];
    vr.used = true;
    vr.T_cam_board = u.T_cam_board;
    const double view_sum = detail::view_ssr(camera, u, views[u.index], &vr.residuals);
    const int inliers = static_cast<int>(std::count(u.inlier.begin(), u.inlier.end(), 1));
    vr.num_outliers = vr.num_points - inliers;
    vr.outlier_indices.clear();
    double view_all = 0.0;
    for (size_t i = 0; i < u.inlier.size(); ++i) {
      if (!u.inlier[i]) vr.outlier_indices.push_back(static_cast<int>(i));
      view_all += vr.residuals[i].squaredNorm();
    }
    vr.rms_px = std::sqrt(view_sum / std::max(1, inliers));
    vr.rms_all_px = std::sqrt(view_all / std::max<size_t>(1, u.inlier.size()));
    ssr += view_sum;
    ssr_all += view_all;
    all_points += static_cast<int>(u.inlier.size());
    result.num_points += inliers;
    result.num_outliers += vr.num_outliers;
  }
  result.num_points_all = all_points;
  result.rms_px = std::sqrt(ssr / std::max(1, result.num_points));
  result.rms_all_px = std::sqrt(ssr_all / std::max(1, all_points));
  result.stages.push_back({"refinement", result.rms_px});

  if (!camera.params.allFinite() || !std::isfinite(result.rms_px)) {
    return fail(std::move(result), Status::kNoConvergence,
                "the refinement diverged (a parameter is not finite or a point left the "
                "model's valid region); check that the board points match the detected "
                "corners and that the lens model fits the lens", start);
  }
  if (!result.converged) {
    return fail(std::move(result), Status::kNoConvergence,
                with_redundancy("the refinement did not converge in " +
                                std::to_string(result.iterations) + " iterations (" +
                                result.solver_message +
                                "); allow more iterations, check the corners for gross "
                                "errors, or try another lens model"),
                start);
  }

  // --- Covariance: sigma^2 (J^T J)^-1 with sigma^2 = SSR / (2N - p) ---
  result.num_free_parameters = k + 6 * result.num_used_views;
  std::optional<detail::JointSystem>& final_system = outcome.final_system;
  if (!final_system) final_system = detail::joint_system(problem, options.num_threads, true);
  const detail::JointCovariance cov =
      detail::joint_covariance(problem, *final_system, options.num_threads, false);
  const Eigen::MatrixXd& cov_basis = cov.bases[0];
  const int null_coefficient = cov.held[0];
  if (cov.ok && null_coefficient >= 0) {
    // J has the rank of the held problem: p, and the degrees of freedom 2N - p, count the
    // directions the data determine.
    result.num_free_parameters = static_cast<int>(cov_basis.cols()) + 6 * result.num_used_views;
    const std::string& name = info.param_names[static_cast<size_t>(null_coefficient)];
    result.warnings.push_back(
        name + " ended at " + format_px(camera.params[null_coefficient]) + ": " +
        info.first_order_null_note + ", so these data do not determine " + name +
        " to first order (the projection is determined: the same minimum). Its standard "
        "deviation is reported as 0 and the others' are those with " + name +
        " held, smaller than its freedom allows; hold " + name +
        " (--distortion without it) or use a model without it for standard deviations "
        "that mean what they say");
  }
  if (!cov.ok) {
    std::string what = "the data do not determine the camera";
    if (cov.weakest.size() == k && k > 0) {
      int weakest = 0;
      (basis * cov.weakest).cwiseAbs().maxCoeff(&weakest);
      what += std::string(" (") + result.camera.param_name(weakest) + " is least determined)";
    }
    return fail(std::move(result), Status::kDegenerateViews,
                with_redundancy(what + ": the views are (nearly) parallel or too few; tilt "
                                       "the board in different directions, or estimate "
                                       "fewer parameters"),
                start);
  }
  result.camera_frame_covariance = detail::camera_frame_covariance(
      problem, cov.held_system ? *cov.held_system : *final_system, cov.inverse, cov.layout, cov_basis, 0);
  const int dof = 2 * result.num_points - result.num_free_parameters;
  // Also with every parameter held (k = 0): the noise of the residuals, for the summary.
  if (dof > 0) result.pixel_noise_px = std::sqrt(ssr / dof);
  if (dof > 0 && k > 0) {
    const double sigma2 = ssr / dof;
    result.covariance = sigma2 * cov_basis * cov.inverse * cov_basis.transpose();
    result.std_dev = result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  } else if (k > 0) {
    result.warnings.push_back("no redundancy (2 x points <= free parameters): standard "
                              "deviations cannot be estimated and are reported as 0");
  }

  // --- The valid region against the image ---
  if (options.image_width > 0 && options.image_height > 0 &&
      !result.camera.valid_region_covers_image()) {
    // One coefficient cannot be "fewer": a lone k1 strong enough to fold over inside the
    // image needs k2 to bend back. More than one: the highest ones, not held by data where
    // the corners do not reach, are the likely cause.
    const std::vector<std::string> names = info.coefficient_names();
    const auto first = [&](size_t count) {
      std::string list;
      for (size_t i = 0; i < std::min(count, names.size()); ++i) list += (i ? "," : "") + names[i];
      return list;
    };
    std::string remedy;
    if (coefficients.size() <= 1) {
      remedy = "estimate more coefficients (--distortion " + first(2) + ")";
    } else {
      remedy = "estimate fewer coefficients (--distortion " + first(coefficients.size() > 2 ? 2 : 1) +
               ")" +
               (info.init == InitMethod::kPinholeClosedForm
                    ? std::string("")
                    : std::string(": the corners do not reach the image border, and the "
                                  "higher coefficients are not held there by data"));
    }
    if (info.init == InitMethod::kPinholeClosedForm) remedy += ", or use a wide-angle model (kb4, ds, eucm)";
    result.warnings.push_back(
        std::string("the fitted ") + info.name + " model is valid only up to " +
        format_px(result.camera.max_angle() * 180.0 / M_PI) +
        " degrees from the optical axis, which does not reach the image border: pixels "
        "beyond it cannot be unprojected or undistorted; " + remedy);
  }

  if (!redundancy.empty()) result.warnings.push_back(redundancy);
  // --- What looks wrong (docs/method.md, "Warnings") ---
  if (diagnose) detail::add_diagnostics(views, final_system->S, basis, &result);

  result.status = Status::kSuccess;
  // The counts in the words of the summary, the JSON file and the report (calibrate.h).
  result.message = "calibrated from " + std::to_string(result.num_used_views) + " views: " +
                   std::to_string(result.num_points) + " inliers of " +
                   std::to_string(result.num_points_all) + " points, RMS " +
                   format_px(result.rms_px) + " px per point";
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

// The power of two nearest the largest finite board coordinate (1 if there is none):
// dividing by it is exact, and leaves the board points within [-1.5, 1.5].
double board_unit(const std::vector<View>& views) {
  double largest = 0.0;
  for (const View& view : views) {
    for (const Eigen::Vector2d& b : view.board_points) {
      if (b.allFinite()) largest = std::max(largest, b.cwiseAbs().maxCoeff());
    }
  }
  if (!(largest > 0.0) || !std::isfinite(largest)) return 1.0;
  int exponent = 0;
  std::frexp(largest * (4.0 / 3.0), &exponent);  // largest * 4/3 in [2^(e-1), 2^e).
  return std::ldexp(1.0, exponent - 1);
}

}  // namespace

// The problem is the same in any unit of the board (a pose's translation scales with it,
// nothing else does), but its numbers are not: squares of 1e-12 or 1e12 units put the
// homographies and the translations far from 1 and the solver's tolerances out of
// reach. So the board points are divided by a power of two near their size (exact in
// floating point, and a no-op for boards of about one unit) and the translations
// multiplied back: the result does not depend on the unit.
CalibrationResult calibrate(const std::vector<View>& views, const CalibrationOptions& options) {
  return detail::calibrate_camera(views, options, true);
}

CalibrationResult detail::calibrate_camera(const std::vector<View>& views,
                                           const CalibrationOptions& options, bool diagnose) {
  const auto start = Clock::now();
  const double unit = board_unit(views);
  if (unit == 1.0) return calibrate_in_board_units(views, options, diagnose);
  std::vector<View> scaled = views;
  for (View& view : scaled) {
    for (Eigen::Vector2d& b : view.board_points) b /= unit;
  }
  CalibrationResult result = calibrate_in_board_units(scaled, options, diagnose);
  for (ViewResult& view : result.views) {
    view.T_cam_board = SE3(view.T_cam_board.quaternion(), unit * view.T_cam_board.translation());
  }
  // The mean twist's translation rho scales with the unit too.
  if (result.camera_frame_covariance.rows() > 6) {
    const Eigen::Index n = result.camera_frame_covariance.rows() - 6;
    result.camera_frame_covariance.middleRows(n, 3) *= unit;
    result.camera_frame_covariance.middleCols(n, 3) *= unit;
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace camcalib
