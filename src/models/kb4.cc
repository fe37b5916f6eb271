#include "camcalib/models/kb4.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "models/coefficient_cache.h"
#include "models/first_fold.h"

namespace camcalib {

namespace {
using M = Kb4Model;
constexpr double kPi = 3.14159265358979323846;

// T(w) = (1 / (1 + w) - S(w)) / w = sum_{n >= 1} (-1)^n 2n / (2n + 1) w^(n - 1), for
// w <= kSeriesLimit (truncation below 1e-20): with S(w) = theta / r * Z, the part of
// d(theta_d / r) / d(r^2) that cancels in closed form near the axis.
double atan_ratio_slope_series(double w) {
  return -2.0 / 3.0 +
         w * (4.0 / 5.0 + w * (-6.0 / 7.0 + w * (8.0 / 9.0 + w * (-10.0 / 11.0))));
}

// d theta_d / d theta = 1 + 3 k1 t2 + 5 k2 t2^2 + 7 k3 t2^3 + 9 k4 t2^4, t2 = theta^2.
double angle_slope(const double* params, double t2) {
  return 1.0 + t2 * (3.0 * params[M::kK1] +
                     t2 * (5.0 * params[M::kK2] +
                           t2 * (7.0 * params[M::kK3] + t2 * 9.0 * params[M::kK4])));
}
}  // namespace

bool Kb4Model::project(const double* params, const Eigen::Vector3d& p_cam,
                       Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumParams>* J_params,
                       Eigen::Matrix<double, 2, 3>* J_point) {
  if (!p_cam.allFinite()) return false;
  // As in the templated project: the largest coordinate scaled into [1, 2), exactly.
  const double largest = p_cam.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) return false;
  const double scale = std::ldexp(1.0, -std::ilogb(largest));
  if (!std::isfinite(scale)) return false;  // subnormal
  const double X = p_cam.x() * scale, Y = p_cam.y() * scale, Z = p_cam.z() * scale;
  const double r2 = X * X + Y * Y;
  const bool series = Z > 0.0 && r2 <= kSeriesLimit * (Z * Z);
  double theta2, theta_over_r, theta, w = 0.0, s = 0.0;
  if (series) {
    const double inv_z = 1.0 / Z;
    w = r2 * inv_z * inv_z;
    s = atan_ratio_series(w);
    theta2 = w * (s * s);
    theta_over_r = s * inv_z;
    theta = std::sqrt(w) * s;
  } else {
    if (!(r2 > 0.0)) return false;  // on the optical axis, behind the camera
    const double r = std::sqrt(r2);
    theta = std::atan2(r, Z);
    theta2 = theta * theta;
    theta_over_r = theta / r;
  }
  if (!detail::kb4_within_valid_angle(params, theta)) return false;
  const double P = radial(params, theta2);
  const double f = theta_over_r * P;  // theta_d / r
  const double x = f * X, y = f * Y;
  const double fx = params[kFx], fy = params[kFy], skew = params[kSkew];
  const Eigen::Vector2d out(fx * x + skew * y + params[kCx], fy * y + params[kCy]);
  if (!out.allFinite()) return false;

  Eigen::Matrix<double, 2, kNumParams> Jp;
  if (J_params != nullptr) {
    detail::affine_param_jacobian(x, y, &Jp);
    // d(x, y) / d k_i = (X, Y) theta / r theta^(2 i).
    double t = theta_over_r;
    for (int i = 0; i < 4; ++i) {
      t *= theta2;
      const double dx = X * t, dy = Y * t;
      Jp(0, kK1 + i) = fx * dx + skew * dy;
      Jp(1, kK1 + i) = fy * dy;
    }
    if (!Jp.allFinite()) return false;
  }
  Eigen::Matrix<double, 2, 3> Jq = Eigen::Matrix<double, 2, 3>::Zero();  // (GCC 12 warns otherwise)
  if (J_point != nullptr) {
    // (x, y) = f(r^2, Z) (X, Y), with Q = d theta_d / d theta, c = Q Z / (r^2 + Z^2) (the
    // radial stretch d theta_d / d r) and f (the tangential one):
    //   d f / d Z = -Q / (r^2 + Z^2)
    //   d (x, y) / d (X, Y) = f I + 2 f_r2 (X, Y) (X, Y)^T,  f_r2 = d f / d r^2 = (c - f) / (2 r^2)
    //                       = (f (Y^2, -XY; -XY, X^2) + c (X^2, XY; XY, Y^2)) / r^2.
    // Near the axis f ~ c, and f_r2 = (P T(w) + S(w)^2 R / (1 + w)) / (2 Z^3) (w = r^2 / Z^2,
    // P = theta_d / theta, R = 2 k1 + 4 k2 t2 + 6 k3 t2^2 + 8 k4 t2^3, so that Q - P = t2 R)
    // has no cancellation and no division by r. Elsewhere the split into f and c has none
    // (behind the camera f >> c: 2 X^2 f_r2 would cancel f).
    const double Q = angle_slope(params, theta2);
    const double rho2 = r2 + Z * Z;
    const double f_z = -Q / rho2;
    Eigen::Matrix<double, 2, 3> J_xy;
    if (series) {
      const double R =
          2.0 * params[kK1] +
          theta2 * (4.0 * params[kK2] + theta2 * (6.0 * params[kK3] + theta2 * 8.0 * params[kK4]));
      const double inv_z = 1.0 / Z;
      const double f_r2 = (P * atan_ratio_slope_series(w) + s * s * R / (1.0 + w)) *
                          (0.5 * inv_z * inv_z * inv_z);
      const double xy_r2 = 2.0 * X * Y * f_r2;
      J_xy << f + 2.0 * X * X * f_r2, xy_r2, X * f_z,  //
          xy_r2, f + 2.0 * Y * Y * f_r2, Y * f_z;
    } else {
      const double c = Q * Z / rho2;
      const double inv_r2 = 1.0 / r2;
      const double xy_r2 = X * Y * (c - f) * inv_r2;
      J_xy << (Y * Y * f + X * X * c) * inv_r2, xy_r2, X * f_z,  //
          xy_r2, (X * X * f + Y * Y * c) * inv_r2, Y * f_z;
    }
    // d (X, Y, Z)_scaled / d p_cam = scale.
    Jq = detail::affine_point_jacobian(params) * J_xy * scale;
    if (!Jq.allFinite()) return false;
  }
  *pixel = out;
  if (J_params != nullptr) *J_params = Jp;
  if (J_point != nullptr) *J_point = Jq;
  return true;
}

double Kb4Model::distort_angle(const double* params, double theta, double* derivative) {
  const double t2 = theta * theta;
  if (derivative != nullptr) *derivative = angle_slope(params, t2);
  return theta * radial(params, t2);
}

bool Kb4Model::unproject(const double* params, const Eigen::Vector2d& pixel,
                         Eigen::Vector3d* bearing) {
  Eigen::Vector2d xy;
  if (!detail::pixel_to_plane(params, pixel, &xy)) return false;
  const double theta_d = xy.norm();
  if (!std::isfinite(theta_d)) return false;
  if (theta_d == 0.0) {
    *bearing = Eigen::Vector3d::UnitZ();
    return true;
  }
  const double a = detail::kb4_valid_angle(params);
  // theta_d increases on [0, a]: beyond its value at a there is no valid preimage.
  if (!(a > 0.0) || !(theta_d <= distort_angle(params, a, nullptr))) return false;
  // Newton on theta_d(theta) = theta_d, kept inside the bracket [lo, hi] that holds the
  // root (bisection when a step leaves it), from theta = theta_d (exact for k = 0).
  double lo = 0.0, hi = a;
  double theta = std::min(theta_d, a);
  for (int it = 0; it < 100; ++it) {
    double slope;
    const double e = distort_angle(params, theta, &slope) - theta_d;
    if (e == 0.0) break;
    if (e > 0.0) hi = theta; else lo = theta;
    double next = theta - e / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - theta);
    theta = next;
    if (step <= 2.0 * std::numeric_limits<double>::epsilon() * theta || !(hi > lo)) break;
  }
  const double residual = std::abs(distort_angle(params, theta, nullptr) - theta_d);
  if (!(theta >= 0.0 && theta <= a) || !(residual <= 1e-12 * std::max(1.0, theta_d))) {
    return false;
  }
  const double s = std::sin(theta) / theta_d;
  const Eigen::Vector3d b(s * xy.x(), s * xy.y(), std::cos(theta));
  if (!b.allFinite()) return false;
  *bearing = b;
  return true;
}

double Kb4Model::max_angle(const double* params) {
  const double theta = detail::first_fold_radius(
      [&](double t2) { return angle_slope(params, t2); }, kPi);
  return std::min(theta, kPi);
}

namespace detail {

double kb4_valid_angle(const double* params) {
  thread_local CoefficientCache<4> cache;
  return cache.get(params + Kb4Model::kK1, [&] { return Kb4Model::max_angle(params); });
}

bool kb4_within_valid_angle(const double* params, double theta) {
  if (!(theta <= kPi)) return false;
  const double t = theta * theta;
  const double k1 = std::min(0.0, params[Kb4Model::kK1]), k2 = std::min(0.0, params[Kb4Model::kK2]),
               k3 = std::min(0.0, params[Kb4Model::kK3]), k4 = std::min(0.0, params[Kb4Model::kK4]);
  const double lower_bound = 1.0 + t * (3.0 * k1 + t * (5.0 * k2 + t * (7.0 * k3 + t * 9.0 * k4)));
  if (lower_bound > 0.0) return true;
  return theta <= kb4_valid_angle(params);
}

}  // namespace detail

bool Kb4Model::params_valid(const double* params) {
  for (int i = 0; i < kNumParams; ++i) {
    if (!std::isfinite(params[i])) return false;
  }
  return params[kFx] != 0.0 && params[kFy] != 0.0;
}

}  // namespace camcalib
