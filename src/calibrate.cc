#include "camcalib/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <thread>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "camcalib/distortion_init.h"
#include "camcalib/extrinsics.h"
#include "camcalib/homography.h"
#include "camcalib/refine.h"
#include "camcalib/zhang.h"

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
  }
  return "unknown";
}

std::vector<std::string> CalibrationResult::estimated_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < kNumCameraParams; ++i) {
    if (estimated[i]) names.push_back(camera_param_names()[i]);
  }
  return names;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string format_px(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

// A view that passed the checks, with its initial homography and pose.
struct UsableView {
  int index = 0;  // Into the input views.
  Eigen::Matrix3d H;
  SE3 T_cam_board;
};

// Basis of the directions in which the ten camera parameters may move (orthonormal
// columns), from the options: this is how parameters are held fixed, and how fx / fy
// moves with a held ratio.
Eigen::MatrixXd free_parameter_basis(const CalibrationOptions& options, double aspect_ratio,
                                     std::array<bool, kNumCameraParams>* estimated) {
  std::vector<Eigen::Matrix<double, kNumCameraParams, 1>> columns;
  auto unit = [](int i) {
    Eigen::Matrix<double, kNumCameraParams, 1> e = Eigen::Matrix<double, kNumCameraParams, 1>::Zero();
    e[i] = 1.0;
    return e;
  };
  estimated->fill(false);
  if (!options.fix_focal_length) {
    if (options.fix_aspect_ratio) {
      Eigen::Matrix<double, kNumCameraParams, 1> e = Eigen::Matrix<double, kNumCameraParams, 1>::Zero();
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
  const std::array<std::pair<bool, int>, 6> optional = {{{options.estimate_skew, kSkew},
                                                         {options.estimate_k1, kK1},
                                                         {options.estimate_k2, kK2},
                                                         {options.estimate_k3, kK3},
                                                         {options.estimate_p1, kP1},
                                                         {options.estimate_p2, kP2}}};
  for (const auto& [on, index] : optional) {
    if (on) {
      columns.push_back(unit(index));
      (*estimated)[index] = true;
    }
  }
  Eigen::MatrixXd basis(kNumCameraParams, static_cast<int>(columns.size()));
  for (size_t c = 0; c < columns.size(); ++c) basis.col(static_cast<int>(c)) = columns[c];
  return basis;
}

// Sum of squared reprojection errors of one view; infinity if a point is behind the camera.
double view_ssr(const CameraParams& params, const SE3& T_cam_board, const View& view,
                std::vector<Eigen::Vector2d>* residuals = nullptr) {
  double ssr = 0.0;
  if (residuals) residuals->resize(view.board_points.size());
  for (size_t i = 0; i < view.board_points.size(); ++i) {
    const Eigen::Vector2d& b = view.board_points[i];
    Eigen::Vector2d pixel;
    if (!project_point(params, T_cam_board * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel)) {
      return std::numeric_limits<double>::infinity();
    }
    const Eigen::Vector2d r = view.image_points[i] - pixel;
    if (residuals) (*residuals)[i] = r;
    ssr += r.squaredNorm();
  }
  return ssr;
}

double total_rms(const CameraParams& params, const std::vector<UsableView>& usable,
                 const std::vector<View>& views, int num_points) {
  double ssr = 0.0;
  for (const auto& u : usable) ssr += view_ssr(params, u.T_cam_board, views[u.index]);
  return std::sqrt(ssr / std::max(1, num_points));
}

// The covariance of the camera parameters with the poses eliminated (Schur complement
// of J^T J in the tangent space of the poses), linear in the number of views.
struct CovarianceResult {
  bool ok = false;
  int weakest_parameter = -1;  // Ambient index of the least determined direction.
  Eigen::MatrixXd covariance_tangent;  // (J^T J)^-1 restricted to the camera, unscaled.
};

CovarianceResult camera_covariance(const CameraParams& params,
                                   const std::vector<UsableView>& usable,
                                   const std::vector<View>& views, const Eigen::MatrixXd& basis) {
  CovarianceResult result;
  const int k = static_cast<int>(basis.cols());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(k, k);
  Eigen::MatrixXd H_pc(6, k);
  Eigen::Matrix<double, 2, Eigen::Dynamic> J_c(2, k);
  for (const auto& u : usable) {
    const View& view = views[u.index];
    Eigen::Matrix<double, 6, 6> H_pp = Eigen::Matrix<double, 6, 6>::Zero();
    H_pc.setZero();
    for (size_t i = 0; i < view.board_points.size(); ++i) {
      const Eigen::Vector2d& b = view.board_points[i];
      const Eigen::Vector3d p_cam = u.T_cam_board * Eigen::Vector3d(b.x(), b.y(), 0.0);
      Eigen::Vector2d pixel;
      Eigen::Matrix<double, 2, kNumCameraParams> J_params;
      Eigen::Matrix<double, 2, 3> J_point;
      if (!project_point(params, p_cam, &pixel, &J_params, &J_point)) return result;
      // d P_cam / d delta = [I, -[P_cam]_x] for the left perturbation.
      Eigen::Matrix<double, 2, 6> J_p;
      J_p.leftCols<3>() = J_point;
      J_p.rightCols<3>() = -J_point * skew(p_cam);
      J_c.noalias() = J_params * basis;
      H_pp.noalias() += J_p.transpose() * J_p;
      H_pc.noalias() += J_p.transpose() * J_c;
      S.noalias() += J_c.transpose() * J_c;
    }
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> H_pp_ldlt(H_pp);
    if (H_pp_ldlt.info() != Eigen::Success || !H_pp_ldlt.isPositive()) return result;
    S.noalias() -= H_pc.transpose() * H_pp_ldlt.solve(H_pc);
  }
  if (k == 0) {
    result.ok = true;
    result.covariance_tangent.resize(0, 0);
    return result;
  }
  // Jacobi scaling before judging the conditioning: parameters differ in scale by 1e6.
  Eigen::VectorXd scale(k);
  for (int i = 0; i < k; ++i) scale[i] = S(i, i) > 0.0 ? 1.0 / std::sqrt(S(i, i)) : 0.0;
  const Eigen::MatrixXd S_scaled = scale.asDiagonal() * S * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(S_scaled);
  if (eigen.info() != Eigen::Success) return result;
  const double min_eig = eigen.eigenvalues()[0];
  const double max_eig = eigen.eigenvalues()[k - 1];
  if (!(scale.minCoeff() > 0.0) || !(min_eig > 1e-12 * max_eig)) {
    int weakest = 0;
    (basis * eigen.eigenvectors().col(0)).cwiseAbs().maxCoeff(&weakest);
    result.weakest_parameter = weakest;
    return result;
  }
  const Eigen::MatrixXd S_scaled_inverse =
      eigen.eigenvectors() * eigen.eigenvalues().cwiseInverse().asDiagonal() *
      eigen.eigenvectors().transpose();
  result.covariance_tangent = scale.asDiagonal() * S_scaled_inverse * scale.asDiagonal();
  result.ok = result.covariance_tangent.allFinite();
  return result;
}

CalibrationResult fail(CalibrationResult result, Status status, std::string message,
                       Clock::time_point start) {
  result.status = status;
  result.message = std::move(message);
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

std::string view_label(const View& view, size_t index) {
  return view.name.empty() ? "view " + std::to_string(index) : "view " + view.name;
}

}  // namespace

CalibrationResult calibrate(const std::vector<View>& views, const CalibrationOptions& options) {
  const auto start = Clock::now();
  CalibrationResult result;
  result.camera.set_image_size(options.image_width, options.image_height);
  result.views.resize(views.size());

  // --- Options ---
  if (options.fix_focal_length && !options.initial_guess) {
    return fail(std::move(result), Status::kInvalidInput,
                "fix_focal_length needs an initial guess of the camera (initial_guess)", start);
  }
  if (options.fix_aspect_ratio && !options.initial_guess &&
      !(std::isfinite(options.aspect_ratio) && options.aspect_ratio > 0.0)) {
    return fail(std::move(result), Status::kInvalidInput,
                "aspect_ratio must be a positive finite number", start);
  }
  if (options.fix_principal_point && !options.initial_guess &&
      (options.image_width <= 0 || options.image_height <= 0)) {
    return fail(std::move(result), Status::kInvalidInput,
                "fix_principal_point needs the image size (to put it at the centre) or an "
                "initial guess", start);
  }
  if (options.initial_guess) {
    const CameraParams& g = options.initial_guess->params();
    if (!g.allFinite() || !(g[kFx] > 0.0) || !(g[kFy] > 0.0)) {
      return fail(std::move(result), Status::kInvalidInput,
                  "the initial guess must have finite parameters and positive fx, fy", start);
    }
  }
  if (options.max_iterations < 1) {
    return fail(std::move(result), Status::kInvalidInput, "max_iterations must be at least 1",
                start);
  }
  if (options.image_width < 0 || options.image_height < 0) {
    return fail(std::move(result), Status::kInvalidInput, "the image size must not be negative",
                start);
  }

  // --- Step 1: homographies; views that cannot give one are set aside ---
  std::vector<UsableView> usable;
  int too_few = 0, collinear = 0;
  std::vector<Eigen::Matrix3d> homographies;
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
    } else if (points_are_collinear(view.board_points) ||
               points_are_collinear(view.image_points)) {
      vr.problem = "its points lie on one line";
      ++collinear;
    } else {
      const HomographyResult h = estimate_homography(view.board_points, view.image_points);
      if (!h.ok) {
        vr.problem = h.problem;
        ++collinear;
      } else {
        UsableView u;
        u.index = static_cast<int>(i);
        u.H = h.H;
        usable.push_back(u);
        homographies.push_back(h.H);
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
  if (static_cast<int>(usable.size()) < needed_views) {
    std::string what = std::to_string(usable.size()) + " usable view" +
                       (usable.size() == 1 ? "" : "s") + " of " + std::to_string(views.size()) +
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
  }

  // --- Step 2: intrinsics ---
  Eigen::Matrix3d K;
  double aspect_ratio = options.aspect_ratio;
  if (options.initial_guess) {
    K = options.initial_guess->K();
    aspect_ratio = K(0, 0) / K(1, 1);
  } else {
    Eigen::Vector2d centre(0.5 * (options.image_width - 1), 0.5 * (options.image_height - 1));
    const double scale = std::max(options.image_width, options.image_height);
    const IntrinsicsInitResult init = intrinsics_closed_form(
        homographies, options.estimate_skew, known_centre ? &centre : nullptr, scale);
    if (!init.ok) {
      return fail(std::move(result), Status::kDegenerateViews, init.problem, start);
    }
    K = init.K;
    if (options.fix_principal_point) {
      K(0, 2) = centre.x();
      K(1, 2) = centre.y();
    }
    if (options.fix_aspect_ratio) {
      const double fy = 0.5 * (K(0, 0) / aspect_ratio + K(1, 1));
      K(1, 1) = fy;
      K(0, 0) = aspect_ratio * fy;
    }
  }
  if (!options.estimate_skew) K(0, 1) = options.initial_guess ? options.initial_guess->params()[kSkew] : 0.0;

  // --- Step 3: poses ---
  for (auto& u : usable) u.T_cam_board = pose_from_homography(K, u.H);

  CameraParams params;
  params << K(0, 0), K(1, 1), K(0, 2), K(1, 2), K(0, 1), 0, 0, 0, 0, 0;
  if (options.initial_guess) {
    params.tail<5>() = options.initial_guess->params().tail<5>();
  }
  result.stages.push_back({"closed form", total_rms(params, usable, views, result.num_points)});

  // --- Step 4: distortion, linear (from the closed form; a guess is kept as given) ---
  if (!options.initial_guess) {
    const std::array<bool, 5> estimate = {options.estimate_k1, options.estimate_k2,
                                          options.estimate_k3, options.estimate_p1,
                                          options.estimate_p2};
    std::vector<DistortionInitView> dviews;
    dviews.reserve(usable.size());
    for (const auto& u : usable) {
      dviews.push_back({&views[u.index].board_points, &views[u.index].image_points, u.T_cam_board});
    }
    Distortion d;
    if (distortion_linear(K, dviews, estimate, &d)) {
      CameraParams with_distortion = params;
      with_distortion.tail<5>() << d.k1, d.k2, d.k3, d.p1, d.p2;
      // Keep it only if it helps: with poor poses the linear fit can overshoot.
      if (total_rms(with_distortion, usable, views, result.num_points) <=
          result.stages.back().rms_px) {
        params = with_distortion;
      }
    }
  }
  result.stages.push_back({"distortion", total_rms(params, usable, views, result.num_points)});
  result.initial_rms_px = result.stages.back().rms_px;

  // --- Step 5: joint refinement ---
  const Eigen::MatrixXd basis = free_parameter_basis(options, aspect_ratio, &result.estimated);
  const int k = static_cast<int>(basis.cols());

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  SE3Manifold se3_manifold;
  std::unique_ptr<LinearSubspaceManifold> camera_manifold;
  std::vector<double> pose_blocks(7 * usable.size());
  for (size_t v = 0; v < usable.size(); ++v) {
    usable[v].T_cam_board.to_parameters(&pose_blocks[7 * v]);
  }
  double* camera_block = params.data();
  for (size_t v = 0; v < usable.size(); ++v) {
    const View& view = views[usable[v].index];
    double* pose_block = &pose_blocks[7 * v];
    for (size_t i = 0; i < view.board_points.size(); ++i) {
      problem.AddResidualBlock(new ReprojectionCost(view.board_points[i], view.image_points[i]),
                               nullptr, camera_block, pose_block);
    }
    problem.SetManifold(pose_block, &se3_manifold);
  }
  if (k == 0) {
    problem.SetParameterBlockConstant(camera_block);
  } else if (k < kNumCameraParams) {
    camera_manifold = std::make_unique<LinearSubspaceManifold>(basis);
    problem.SetManifold(camera_block, camera_manifold.get());
  }

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t v = 0; v < usable.size(); ++v) ordering->AddElementToGroup(&pose_blocks[7 * v], 0);
  ordering->AddElementToGroup(camera_block, 1);
  solver_options.linear_solver_ordering = ordering;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads =
      options.num_threads > 0 ? options.num_threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.converged = summary.termination_type == ceres::CONVERGENCE;

  for (size_t v = 0; v < usable.size(); ++v) {
    usable[v].T_cam_board = SE3::from_parameters(&pose_blocks[7 * v]);
  }
  result.camera = Camera(params, options.image_width, options.image_height);

  // --- Residuals and RMS ---
  double ssr = 0.0;
  for (const auto& u : usable) {
    ViewResult& vr = result.views[u.index];
    vr.used = true;
    vr.T_cam_board = u.T_cam_board;
    const double view_sum = view_ssr(params, u.T_cam_board, views[u.index], &vr.residuals);
    vr.rms_px = std::sqrt(view_sum / std::max(1, vr.num_points));
    ssr += view_sum;
  }
  result.rms_px = std::sqrt(ssr / std::max(1, result.num_points));
  result.stages.push_back({"refinement", result.rms_px});

  if (!params.allFinite() || !std::isfinite(result.rms_px)) {
    return fail(std::move(result), Status::kNoConvergence,
                "the refinement diverged (a parameter is not finite); check that the board "
                "points match the detected corners", start);
  }
  if (!result.converged) {
    return fail(std::move(result), Status::kNoConvergence,
                "the refinement did not converge in " + std::to_string(result.iterations) +
                    " iterations (" + summary.message +
                    "); allow more iterations or check the corners for gross errors",
                start);
  }

  // --- Covariance: sigma^2 (J^T J)^-1 with sigma^2 = SSR / (2N - p) ---
  result.num_free_parameters = k + 6 * result.num_used_views;
  const CovarianceResult cov = camera_covariance(params, usable, views, basis);
  if (!cov.ok) {
    std::string what = "the data do not determine the camera";
    if (cov.weakest_parameter >= 0) {
      what += " (" + camera_param_names()[cov.weakest_parameter] + " is least determined)";
    }
    return fail(std::move(result), Status::kDegenerateViews,
                what + ": the views are (nearly) parallel or too few; tilt the board in "
                       "different directions, or estimate fewer parameters",
                start);
  }
  const int dof = 2 * result.num_points - result.num_free_parameters;
  if (dof > 0 && k > 0) {
    const double sigma2 = ssr / dof;
    result.covariance = sigma2 * basis * cov.covariance_tangent * basis.transpose();
    result.std_dev = result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  } else if (k > 0) {
    result.warnings.push_back("no redundancy (2 x points <= free parameters): standard "
                              "deviations cannot be estimated and are reported as 0");
  }

  result.status = Status::kSuccess;
  result.message = "calibrated from " + std::to_string(result.num_used_views) + " views and " +
                   std::to_string(result.num_points) + " points, RMS " +
                   format_px(result.rms_px) + " px per point";
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace camcalib
