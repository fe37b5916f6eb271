#include "camcalib/compare.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

namespace camcalib {
namespace {

// mrcal's implied_Rt10__from_unprojections residual: w th^2 ~ w 2 (1 - cos th) between
// the transformed ray of A and B's ray (a fourth power of the angle in the sum of squares,
// under a Huber loss at (5 degrees)^2), w the pixel's weight (1 without uncertainties).
struct RayResidual {
  RayResidual(const Eigen::Vector3d& p_a, const Eigen::Vector3d& v_b, bool at_infinity, double weight)
      : p_a(p_a), v_b(v_b), at_infinity(at_infinity), weight(weight) {}
  template <typename T>
  bool operator()(const T* rt, T* residual) const {
    const T p[3] = {T(p_a.x()), T(p_a.y()), T(p_a.z())};
    T q[3];
    ceres::AngleAxisRotatePoint(rt, p, q);
    if (!at_infinity) {
      for (int k = 0; k < 3; ++k) q[k] += rt[3 + k];
    }
    const T inner = q[0] * v_b.x() + q[1] * v_b.y() + q[2] * v_b.z();
    const T norm = ceres::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    residual[0] = T(2.0 * weight) * (T(1.0) - inner / norm);
    return true;
  }
  Eigen::Vector3d p_a, v_b;
  bool at_infinity;
  double weight;
};

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  // Linear interpolation between order statistics (numpy's default).
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(values.size() - 1, below + 1);
  return values[below] + (position - below) * (values[above] - values[below]);
}

}  // namespace

CameraDifference compare_cameras(const Camera& a, const Camera& b, const CompareOptions& options) {
  CameraDifference out;
  const int width = a.image_width(), height = a.image_height();
  if (width <= 1 || height <= 1) {
    out.problem = "the image size of the first calibration is unknown";
    return out;
  }
  if (b.image_width() != width || b.image_height() != height) {
    out.problem = "the image sizes differ (" + std::to_string(width) + "x" + std::to_string(height) +
                  " and " + std::to_string(b.image_width()) + "x" + std::to_string(b.image_height()) + ")";
    return out;
  }
  if (options.grid_columns < 2 || !(options.distance > 0.0)) {
    out.problem = "the grid needs at least 2 columns and the distance must be positive";
    return out;
  }
  const bool at_infinity = std::isinf(options.distance);
  out.weighted = options.uncertainty_a && options.uncertainty_b;
  out.columns = options.grid_columns;
  out.rows = std::max(2, static_cast<int>(std::lround(static_cast<double>(height) / width * out.columns)));
  const Eigen::Vector2d centre(0.5 * (width - 1), 0.5 * (height - 1));
  // mrcal's defaults: with uncertainties the whole imager (max(W, H) * 100), else a
  // sixth of the smaller side.
  const double focus = options.focus_radius_px > 0.0 ? options.focus_radius_px
                       : out.weighted                ? std::max(width, height) * 100.0
                                                     : std::min(width, height) / 6.0;
  out.focus_radius_px = out.weighted && options.focus_radius_px <= 0.0
                            ? std::numeric_limits<double>::infinity()
                            : focus;
  const auto pixel_of = [&](int i, int j) {
    return Eigen::Vector2d(j * (width - 1.0) / (out.columns - 1), i * (height - 1.0) / (out.rows - 1));
  };
  const size_t count = static_cast<size_t>(out.columns) * static_cast<size_t>(out.rows);
  std::vector<Eigen::Vector3d> p_a(count);
  std::vector<char> valid(count, 0);
  ceres::Problem problem;
  double rt[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < out.rows; ++i) {
    for (int j = 0; j < out.columns; ++j) {
      const size_t k = static_cast<size_t>(i * out.columns + j);
      const Eigen::Vector2d q = pixel_of(i, j);
      Eigen::Vector3d v_a, v_b;
      if (!a.unproject(q, &v_a)) continue;
      valid[k] = 1;
      p_a[k] = at_infinity ? v_a : Eigen::Vector3d(options.distance * v_a);
      if ((q - centre).norm() >= focus || !b.unproject(q, &v_b)) continue;
      double weight = 1.0;
      if (out.weighted) {
        // mrcal: w = (1 / (sigma_A sigma_B))^2; an unknown (inf, nan) weight is 0, which
        // leaves the pixel out.
        const double sigma_a = options.uncertainty_a(q), sigma_b = options.uncertainty_b(q);
        weight = 1.0 / (sigma_a * sigma_b * sigma_a * sigma_b);
        if (!(sigma_a > 0.0) || !(sigma_b > 0.0) || !std::isfinite(weight)) continue;
      }
      problem.AddResidualBlock(
          // The residual depends only on the direction of R p + t: the fit runs on p / d
          // and t / d (the same minimum), so that the translation is on the rotation's
          // scale whatever the distance's units (at d = 500 mm the unscaled fit stopped
          // 1 px from the minimum at the image centre).
          new ceres::AutoDiffCostFunction<RayResidual, 1, 6>(new RayResidual(
              at_infinity ? p_a[k] : Eigen::Vector3d(p_a[k] / options.distance), v_b, at_infinity,
              weight)),
          new ceres::HuberLoss(std::pow(5.0 * M_PI / 180.0, 2)), rt);
      ++out.fitted_points;
    }
  }
  if (out.fitted_points < 3) {
    out.problem = out.weighted
                      ? "fewer than 3 grid pixels unproject through both cameras with a known uncertainty"
                      : "fewer than 3 grid pixels in the focus region unproject through both cameras";
    return out;
  }
  if (at_infinity) {
    problem.SetManifold(rt, new ceres::SubsetManifold(6, {3, 4, 5}));
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = std::max(1, options.max_iterations);
  solver.function_tolerance = 1e-16;
  solver.gradient_tolerance = 1e-20;
  solver.parameter_tolerance = 1e-14;
  solver.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    out.problem = "the fit of the rotation failed: " + summary.message;
    return out;
  }
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  double R[9];
  ceres::AngleAxisToRotationMatrix(rt, ceres::ColumnMajorAdapter3x3(R));
  out.R_b_a = Eigen::Map<const Eigen::Matrix3d>(R);
  out.t_b_a = at_infinity ? Eigen::Vector3d::Zero()
                          : Eigen::Vector3d(options.distance * Eigen::Vector3d(rt[3], rt[4], rt[5]));
  out.difference_px.assign(count, -1.0);
  std::vector<double> values;
  for (int i = 0; i < out.rows; ++i) {
    for (int j = 0; j < out.columns; ++j) {
      const size_t k = static_cast<size_t>(i * out.columns + j);
      if (!valid[k]) continue;
      Eigen::Vector2d q_b;
      if (!b.project(out.R_b_a * p_a[k] + out.t_b_a, &q_b)) continue;
      const double d = (q_b - pixel_of(i, j)).norm();
      if (!std::isfinite(d)) continue;
      out.difference_px[k] = d;
      values.push_back(d);
    }
  }
  if (values.empty()) {
    out.problem = "no grid pixel projects through both cameras";
    return out;
  }
  out.median_px = quantile(values, 0.5);
  out.p95_px = quantile(values, 0.95);
  out.max_px = *std::max_element(values.begin(), values.end());
  out.ok = true;
  return out;
}

CameraDifference compare_calibrations(const CalibrationResult& a, const CalibrationResult& b,
                                      CompareOptions options) {
  options.uncertainty_a = nullptr;
  options.uncertainty_b = nullptr;
  const double distance = options.distance;
  // Known when the pixel noise is estimated and the covariance is there (probed at the
  // image centre, which every model unprojects).
  const auto known = [&](const CalibrationResult& r) {
    const Eigen::Vector2d centre(0.5 * (r.camera.image_width() - 1), 0.5 * (r.camera.image_height() - 1));
    return projection_uncertainty(r, centre, distance).ok;
  };
  if (known(a) && known(b)) {
    // (By pointer: a and b outlive the comparison below, which alone calls these.)
    const auto sigma = [distance](const CalibrationResult* r) {
      return [r, distance](const Eigen::Vector2d& q) {
        const ProjectionUncertainty u = projection_uncertainty(*r, q, distance);
        return u.ok ? u.worst_sigma_px : -1.0;
      };
    };
    options.uncertainty_a = sigma(&a);
    options.uncertainty_b = sigma(&b);
  }
  return compare_cameras(a.camera, b.camera, options);
}

double uncertainty_at(const UncertaintyGrid& grid, const Eigen::Vector2d& pixel) {
  if (grid.columns < 1 || grid.rows < 1 || grid.step_px < 1 || !pixel.allFinite() ||
      grid.values_px.size() != static_cast<size_t>(grid.columns) * static_cast<size_t>(grid.rows)) {
    return -1.0;
  }
  // Grid coordinates, clamped to the grid (the last column or row may end short of the
  // image's edge).
  const double x = std::clamp(pixel.x() / grid.step_px, 0.0, grid.columns - 1.0);
  const double y = std::clamp(pixel.y() / grid.step_px, 0.0, grid.rows - 1.0);
  const int j0 = std::min(static_cast<int>(std::floor(x)), std::max(0, grid.columns - 2));
  const int i0 = std::min(static_cast<int>(std::floor(y)), std::max(0, grid.rows - 2));
  const int j1 = std::min(j0 + 1, grid.columns - 1), i1 = std::min(i0 + 1, grid.rows - 1);
  const double fx = x - j0, fy = y - i0;
  const int is[4] = {i0, i0, i1, i1}, js[4] = {j0, j1, j0, j1};
  const double weights[4] = {(1.0 - fy) * (1.0 - fx), (1.0 - fy) * fx, fy * (1.0 - fx), fy * fx};
  double sum = 0.0;
  for (int n = 0; n < 4; ++n) {
    if (weights[n] == 0.0) continue;  // on a node or an edge: that neighbour does not count
    const double v = grid.values_px[static_cast<size_t>(is[n] * grid.columns + js[n])];
    if (!(v > 0.0) || !std::isfinite(v)) return -1.0;
    sum += weights[n] * v;
  }
  return sum;
}

}  // namespace camcalib
