#include "camcalib/models/pinhole_radtan.h"

#include "camcalib/models/opencv8.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include "models/first_fold.h"

namespace camcalib {

namespace {
using M = PinholeRadtanModel;
// Rays beyond this normalised radius (85 degrees) are not taken as valid even without a
// fold: a pinhole image of them needs an unbounded sensor.
constexpr double kMaxRadius = 11.43;
}  // namespace

Eigen::Vector2d PinholeRadtanModel::distort_point(const double* params,
                                                  const Eigen::Vector2d& xy,
                                                  Eigen::Matrix2d* J_xy,
                                                  Eigen::Matrix<double, 2, 5>* J_dist) {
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

bool PinholeRadtanModel::project(const double* params, const Eigen::Vector3d& p_cam,
                                 Eigen::Vector2d* pixel,
                                 Eigen::Matrix<double, 2, kNumParams>* J_params,
                                 Eigen::Matrix<double, 2, 3>* J_point) {
  const double Z = p_cam.z();
  if (!(Z > 0.0) || !p_cam.allFinite()) return false;
  const double inv_z = 1.0 / Z;
  const Eigen::Vector2d xy(p_cam.x() * inv_z, p_cam.y() * inv_z);
  Eigen::Matrix2d J_xy;
  Eigen::Matrix<double, 2, 5> J_dist;
  const Eigen::Vector2d xy_d =
      distort_point(params, xy, J_point ? &J_xy : nullptr, J_params ? &J_dist : nullptr);
  const double fx = params[kFx], fy = params[kFy], s = params[kSkew];
  (*pixel) << fx * xy_d.x() + s * xy_d.y() + params[kCx], fy * xy_d.y() + params[kCy];

  if (J_params != nullptr) {
    auto& J = *J_params;
    detail::affine_param_jacobian(xy_d.x(), xy_d.y(), &J);
    // d(u, v)/d(k) = [fx s; 0 fy] d(x_d, y_d)/d(k).
    J.block<1, 5>(0, kK1) = fx * J_dist.row(0) + s * J_dist.row(1);
    J.block<1, 5>(1, kK1) = fy * J_dist.row(1);
  }
  if (J_point != nullptr) {
    Eigen::Matrix<double, 2, 3> J_xy_p;
    J_xy_p << inv_z, 0.0, -xy.x() * inv_z, 0.0, inv_z, -xy.y() * inv_z;
    *J_point = detail::affine_point_jacobian(params) * J_xy * J_xy_p;
  }
  return true;
}

UndistortResult undistort_radtan(const double* params, const Eigen::Vector2d& xy_d,
                                 Eigen::Vector2d* xy, int max_iterations, double tolerance) {
  UndistortResult result;
  *xy = xy_d;
  if (!xy_d.allFinite()) {
    result.residual = std::numeric_limits<double>::infinity();
    return result;
  }
  Eigen::Matrix2d J;
  Eigen::Vector2d error = M::distort_point(params, *xy, &J, nullptr) - xy_d;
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
      const Eigen::Vector2d e = M::distort_point(params, candidate, &J_candidate, nullptr) - xy_d;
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

bool PinholeRadtanModel::unproject(const double* params, const Eigen::Vector2d& pixel,
                                   Eigen::Vector3d* bearing) {
  // opencv8 with k4 = k5 = k6 = 0 is this model (its first ten parameters are these), and
  // its unprojection first inverts the radial part alone, inside the valid radius, which
  // finds the ray near the edge of the valid region where Gauss-Newton from x_d misses it
  // or lands beyond the fold.
  double rational[Opencv8Model::kNumParams] = {};
  std::copy(params, params + kNumParams, rational);
  return Opencv8Model::unproject(rational, pixel, bearing);
}

double PinholeRadtanModel::max_angle(const double* params) {
  const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3];
  const double r = detail::first_fold_radius(
      [&](double r2) { return 1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + r2 * 7.0 * k3)); },
      kMaxRadius);
  return std::atan(std::min(r, kMaxRadius));
}

bool PinholeRadtanModel::params_valid(const double* params) {
  for (int i = 0; i < kNumParams; ++i) {
    if (!std::isfinite(params[i])) return false;
  }
  return params[kFx] != 0.0 && params[kFy] != 0.0;
}

}  // namespace camcalib
