#include "camcalib/uncertainty.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "camcalib/se3.h"

namespace camcalib {

ProjectionUncertainty projection_uncertainty(const CalibrationResult& result,
                                             const Eigen::Vector2d& pixel, double distance) {
  ProjectionUncertainty out;
  const Camera& camera = result.camera;
  const int n = camera.num_params();
  const Eigen::MatrixXd& C = result.camera_frame_covariance;
  // Without redundancy (2 x points <= free parameters) there is no estimate of the pixel
  // noise (pixel_noise_px = 0): the uncertainty is unknown, not 0.
  const double sigma = result.pixel_noise_px;
  if (!result.ok() || C.rows() != n + 6 || C.cols() != n + 6 || !pixel.allFinite() ||
      !(distance > 0.0) || !(sigma > 0.0) || !std::isfinite(sigma)) {
    return out;
  }
  Eigen::Vector3d bearing;
  if (!camera.unproject(pixel, &bearing)) return out;
  const bool at_infinity = std::isinf(distance);
  // At infinity only the direction matters (the poses' translations drop out), so the
  // unit bearing stands for the point.
  const Eigen::Vector3d p_cam = at_infinity ? bearing : Eigen::Vector3d(distance * bearing);
  Eigen::Vector2d projected;
  Eigen::Matrix<double, 2, 3> J_point;
  ParamJacobian J_params;
  if (!camera.project(p_cam, &projected, &J_point, &J_params)) return out;
  // The point moves with the mean twist t = [rho; phi] of the boards:
  // p' = p + rho + phi x p, d p' / d t = [I, -[p]_x] (the rho part drops at infinity).
  Eigen::MatrixXd J(2, n + 6);
  J.leftCols(n) = J_params;
  J.block<2, 3>(0, n) = at_infinity ? Eigen::Matrix<double, 2, 3>::Zero()
                                    : Eigen::Matrix<double, 2, 3>(J_point);
  J.block<2, 3>(0, n + 3) = -J_point * skew(p_cam);
  const double sigma2 = sigma * sigma;
  out.covariance = sigma2 * J * C * J.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  if (!out.covariance.allFinite()) return ProjectionUncertainty{};
  const double a = out.covariance(0, 0), b = out.covariance(0, 1), c = out.covariance(1, 1);
  const double largest = 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  out.worst_sigma_px = std::sqrt(std::max(0.0, largest));
  out.ok = true;
  return out;
}

UncertaintyGrid projection_uncertainty_grid(const CalibrationResult& result, double distance,
                                            int target_columns) {
  UncertaintyGrid grid;
  grid.distance = distance;
  const int width = result.camera.image_width();
  const int height = result.camera.image_height();
  if (width <= 0 || height <= 0 || target_columns < 2) return grid;
  grid.step_px = std::max(1, (width - 1) / (target_columns - 1));
  grid.columns = (width - 1) / grid.step_px + 1;
  grid.rows = (height - 1) / grid.step_px + 1;
  grid.values_px.assign(static_cast<size_t>(grid.columns) * static_cast<size_t>(grid.rows), -1.0);
  std::vector<double> valid;
  for (int i = 0; i < grid.rows; ++i) {
    for (int j = 0; j < grid.columns; ++j) {
      const ProjectionUncertainty u = projection_uncertainty(
          result, Eigen::Vector2d(j * grid.step_px, i * grid.step_px), distance);
      if (!u.ok) continue;
      grid.values_px[static_cast<size_t>(i * grid.columns + j)] = u.worst_sigma_px;
      valid.push_back(u.worst_sigma_px);
    }
  }
  const ProjectionUncertainty centre = projection_uncertainty(
      result, Eigen::Vector2d(0.5 * (width - 1), 0.5 * (height - 1)), distance);
  if (centre.ok) grid.centre_px = centre.worst_sigma_px;
  // Not one pixel has an uncertainty (e.g. no estimate of the pixel noise): no grid, so
  // that the JSON file says null rather than a grid of nulls.
  if (valid.empty()) {
    grid.values_px.clear();
    grid.columns = grid.rows = 0;
  } else {
    grid.max_px = *std::max_element(valid.begin(), valid.end());
    const size_t mid = valid.size() / 2;
    std::nth_element(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(mid), valid.end());
    grid.median_px = valid[mid];
    if (valid.size() % 2 == 0) {
      grid.median_px =
          0.5 * (grid.median_px + *std::max_element(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(mid)));
    }
  }
  return grid;
}

}  // namespace camcalib
