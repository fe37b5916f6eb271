#include "camcalib/camera.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

namespace camcalib {

const std::array<std::string, kNumCameraParams>& camera_param_names() {
  static const std::array<std::string, kNumCameraParams> names = {
      "fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "p1", "p2"};
  return names;
}

Eigen::Vector2d distort_point(const CameraParams& params, const Eigen::Vector2d& xy,
                              Eigen::Matrix2d* J_xy, Eigen::Matrix<double, 2, 5>* J_dist) {
  const double x = xy.x(), y = xy.y();
  const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3];
  const double p1 = params[kP1], p2 = params[kP2];
  const double r2 = x * x + y * y;
  const double r4 = r2 * r2;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xy2 = 2.0 * x * y;
  const Eigen::Vector2d xy_d(x * radial + p1 * xy2 + p2 * (r2 + 2.0 * x * x),
                             y * radial + p1 * (r2 + 2.0 * y * y) + p2 * xy2);
  if (J_xy != nullptr) {
    // docs/method.md: the full off-diagonal terms (the design notes truncate them).
    const double D = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4;
    const double off = xy2 * D + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J_xy)(0, 0) = radial + 2.0 * x * x * D + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J_xy)(0, 1) = off;
    (*J_xy)(1, 0) = off;
    (*J_xy)(1, 1) = radial + 2.0 * y * y * D + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  if (J_dist != nullptr) {
    const double r6 = r4 * r2;
    *J_dist << x * r2, x * r4, x * r6, xy2, r2 + 2.0 * x * x,  //
        y * r2, y * r4, y * r6, r2 + 2.0 * y * y, xy2;
  }
  return xy_d;
}

bool project_point(const CameraParams& params, const Eigen::Vector3d& p_cam,
                   Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumCameraParams>* J_params,
                   Eigen::Matrix<double, 2, 3>* J_point) {
  const double Z = p_cam.z();
  if (!(Z > 0.0) || !p_cam.allFinite()) return false;
  const double inv_z = 1.0 / Z;
  const Eigen::Vector2d xy(p_cam.x() * inv_z, p_cam.y() * inv_z);
  Eigen::Matrix2d J_xy;
  Eigen::Matrix<double, 2, 5> J_dist;
  const Eigen::Vector2d xy_d = distort_point(params, xy, J_point ? &J_xy : nullptr,
                                             J_params ? &J_dist : nullptr);
  const double fx = params[kFx], fy = params[kFy], s = params[kSkew];
  (*pixel) << fx * xy_d.x() + s * xy_d.y() + params[kCx], fy * xy_d.y() + params[kCy];

  if (J_params != nullptr) {
    auto& J = *J_params;
    J(0, kFx) = xy_d.x();
    J(0, kFy) = 0.0;
    J(0, kCx) = 1.0;
    J(0, kCy) = 0.0;
    J(0, kSkew) = xy_d.y();
    J(1, kFx) = 0.0;
    J(1, kFy) = xy_d.y();
    J(1, kCx) = 0.0;
    J(1, kCy) = 1.0;
    J(1, kSkew) = 0.0;
    // d(u, v)/d(k) = [fx s; 0 fy] d(x_d, y_d)/d(k).
    J.block<1, 5>(0, kK1) = fx * J_dist.row(0) + s * J_dist.row(1);
    J.block<1, 5>(1, kK1) = fy * J_dist.row(1);
  }
  if (J_point != nullptr) {
    Eigen::Matrix2d J_pix_xyd;
    J_pix_xyd << fx, s, 0.0, fy;
    Eigen::Matrix<double, 2, 3> J_xy_p;
    J_xy_p << inv_z, 0.0, -xy.x() * inv_z, 0.0, inv_z, -xy.y() * inv_z;
    *J_point = J_pix_xyd * J_xy * J_xy_p;
  }
  return true;
}

UndistortResult undistort_point(const CameraParams& params, const Eigen::Vector2d& xy_d,
                                Eigen::Vector2d* xy, int max_iterations, double tolerance) {
  UndistortResult result;
  *xy = xy_d;
  if (!xy_d.allFinite()) {
    result.residual = std::numeric_limits<double>::infinity();
    return result;
  }
  Eigen::Matrix2d J;
  Eigen::Vector2d error = distort_point(params, *xy, &J) - xy_d;
  double norm = error.norm();
  // Scale-aware tolerance: |x_d| can be large far outside the image.
  const double tol = tolerance * std::max(1.0, xy_d.norm());
  for (int it = 0; it < max_iterations && norm > tol; ++it) {
    result.iterations = it + 1;
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) break;
    const Eigen::Vector2d step = J.inverse() * error;
    // Gauss-Newton with step halving: accept the first step that reduces the error.
    double alpha = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
      const Eigen::Vector2d candidate = *xy - alpha * step;
      Eigen::Matrix2d J_candidate;
      const Eigen::Vector2d e = distort_point(params, candidate, &J_candidate) - xy_d;
      const double n = e.norm();
      if (std::isfinite(n) && n < norm) {
        *xy = candidate;
        error = e;
        norm = n;
        J = J_candidate;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  result.residual = norm;
  result.converged = norm <= tol;
  return result;
}

Camera::Camera(const Intrinsics& intrinsics, const Distortion& distortion, int image_width,
               int image_height)
    : image_width_(image_width), image_height_(image_height) {
  params_ << intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.skew,
      distortion.k1, distortion.k2, distortion.k3, distortion.p1, distortion.p2;
}

Intrinsics Camera::intrinsics() const {
  Intrinsics K;
  K.fx = params_[kFx];
  K.fy = params_[kFy];
  K.cx = params_[kCx];
  K.cy = params_[kCy];
  K.skew = params_[kSkew];
  return K;
}

Distortion Camera::distortion() const {
  Distortion d;
  d.k1 = params_[kK1];
  d.k2 = params_[kK2];
  d.k3 = params_[kK3];
  d.p1 = params_[kP1];
  d.p2 = params_[kP2];
  return d;
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d K;
  K << params_[kFx], params_[kSkew], params_[kCx], 0.0, params_[kFy], params_[kCy], 0.0, 0.0,
      1.0;
  return K;
}

bool Camera::pixel_to_normalised(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const {
  const double fx = params_[kFx], fy = params_[kFy];
  if (!(std::abs(fx) > 0.0) || !(std::abs(fy) > 0.0)) return false;
  // Invert u = fx x_d + s y_d + cx, v = fy y_d + cy.
  const double y_d = (pixel.y() - params_[kCy]) / fy;
  const double x_d = (pixel.x() - params_[kCx] - params_[kSkew] * y_d) / fx;
  return undistort_point(params_, Eigen::Vector2d(x_d, y_d), xy).converged;
}

bool Camera::unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* bearing) const {
  Eigen::Vector2d xy;
  if (!pixel_to_normalised(pixel, &xy)) return false;
  *bearing = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  return true;
}

bool Camera::undistort_pixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) const {
  Eigen::Vector2d xy;
  if (!pixel_to_normalised(pixel, &xy)) return false;
  *undistorted << params_[kFx] * xy.x() + params_[kSkew] * xy.y() + params_[kCx],
      params_[kFy] * xy.y() + params_[kCy];
  return true;
}

Eigen::Vector2d Camera::distort_pixel(const Eigen::Vector2d& undistorted) const {
  const double y = (undistorted.y() - params_[kCy]) / params_[kFy];
  const double x = (undistorted.x() - params_[kCx] - params_[kSkew] * y) / params_[kFx];
  const Eigen::Vector2d xy_d = distort_point(params_, Eigen::Vector2d(x, y));
  return Eigen::Vector2d(params_[kFx] * xy_d.x() + params_[kSkew] * xy_d.y() + params_[kCx],
                         params_[kFy] * xy_d.y() + params_[kCy]);
}

}  // namespace camcalib
