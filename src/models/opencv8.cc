#include "camcalib/models/opencv8.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include "models/first_fold.h"
#include "models/coefficient_cache.h"

namespace camcalib {

namespace {
using M = Opencv8Model;

double numerator_of(const double* params, double r2) {
  return 1.0 + r2 * (params[M::kK1] + r2 * (params[M::kK2] + r2 * params[M::kK3]));
}

double denominator_of(const double* params, double r2) {
  return 1.0 + r2 * (params[M::kK4] + r2 * (params[M::kK5] + r2 * params[M::kK6]));
}

// D^2 d/dr [r N / D] = N D + 2 r2 (N' D - N D'), whose sign is that of the slope of the
// radial mapping; -1 where D <= 0 (the region ends at a root of the denominator too).
double radial_slope_sign(const double* params, double r2) {
  const double D = denominator_of(params, r2);
  if (!(D > 0.0)) return -1.0;
  const double N = numerator_of(params, r2);
  const double dN = params[M::kK1] + r2 * (2.0 * params[M::kK2] + r2 * 3.0 * params[M::kK3]);
  const double dD = params[M::kK4] + r2 * (2.0 * params[M::kK5] + r2 * 3.0 * params[M::kK6]);
  return N * D + 2.0 * r2 * (dN * D - N * dD);
}

// r N(r^2) - rho D(r^2): 0 where the radial mapping F(r) = r N / D equals rho (D > 0),
// without F's pole at a root of D; and its derivative in r.
double radial_residual(const double* params, double r, double rho, double* slope) {
  const double r2 = r * r;
  const double N = numerator_of(params, r2), D = denominator_of(params, r2);
  if (slope != nullptr) {
    const double dN = params[M::kK1] + r2 * (2.0 * params[M::kK2] + r2 * 3.0 * params[M::kK3]);
    const double dD = params[M::kK4] + r2 * (2.0 * params[M::kK5] + r2 * 3.0 * params[M::kK6]);
    *slope = N + 2.0 * r2 * dN - 2.0 * rho * r * dD;
  }
  return r * N - rho * D;
}
}  // namespace

Eigen::Vector2d Opencv8Model::distort_point(const double* params, const Eigen::Vector2d& xy,
                                            Eigen::Matrix2d* J_xy,
                                            Eigen::Matrix<double, 2, 8>* J_dist) {
  // The operations of PinholeRadtanModel::distort_point where the models agree, so that
  // k4 = k5 = k6 = 0 (denominator exactly 1, its derivative exactly 0) gives its bits.
  const double x = xy.x(), y = xy.y();
  const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3];
  const double k4 = params[kK4], k5 = params[kK5], k6 = params[kK6];
  const double p1 = params[kP1], p2 = params[kP2];
  const double r2 = x * x + y * y;
  const double r4 = r2 * r2;
  const double numerator = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double denominator = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
  const double radial = numerator / denominator;
  const double xy2 = 2.0 * x * y;
  const Eigen::Vector2d xy_d(x * radial + p1 * xy2 + p2 * (r2 + 2.0 * x * x),
                             y * radial + p1 * (r2 + 2.0 * y * y) + p2 * xy2);
  if (J_xy != nullptr) {
    // d radial / d r2 = (N' D - N D') / D^2.
    const double dN = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4;
    const double dD = k4 + 2.0 * k5 * r2 + 3.0 * k6 * r4;
    const double D = (dN * denominator - numerator * dD) / (denominator * denominator);
    const double off = xy2 * D + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J_xy)(0, 0) = radial + 2.0 * x * x * D + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J_xy)(0, 1) = off;
    (*J_xy)(1, 0) = off;
    (*J_xy)(1, 1) = radial + 2.0 * y * y * D + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  if (J_dist != nullptr) {
    // d radial / d k1..k3 = r2^i / D, d radial / d k4..k6 = -radial r2^i / D.
    const double r6 = r4 * r2;
    const double a2 = radial * r2 / denominator, a4 = radial * r4 / denominator,
                 a6 = radial * r6 / denominator;
    *J_dist << x * r2 / denominator, x * r4 / denominator, x * r6 / denominator, xy2,
        r2 + 2.0 * x * x, -x * a2, -x * a4, -x * a6,  //
        y * r2 / denominator, y * r4 / denominator, y * r6 / denominator, r2 + 2.0 * y * y,
        xy2, -y * a2, -y * a4, -y * a6;
  }
  return xy_d;
}

bool Opencv8Model::project(const double* params, const Eigen::Vector3d& p_cam,
                           Eigen::Vector2d* pixel,
                           Eigen::Matrix<double, 2, kNumParams>* J_params,
                           Eigen::Matrix<double, 2, 3>* J_point) {
  const double Z = p_cam.z();
  if (!(Z > 0.0) || !p_cam.allFinite()) return false;
  const double inv_z = 1.0 / Z;
  const Eigen::Vector2d xy(p_cam.x() * inv_z, p_cam.y() * inv_z);
  if (!inside(params, xy.x(), xy.y())) return false;
  Eigen::Matrix2d J_xy;
  Eigen::Matrix<double, 2, 8> J_dist;
  const Eigen::Vector2d xy_d =
      distort_point(params, xy, J_point ? &J_xy : nullptr, J_params ? &J_dist : nullptr);
  const double fx = params[kFx], fy = params[kFy], s = params[kSkew];
  const Eigen::Vector2d out(fx * xy_d.x() + s * xy_d.y() + params[kCx],
                            fy * xy_d.y() + params[kCy]);
  if (!out.allFinite()) return false;

  Eigen::Matrix<double, 2, kNumParams> Jp;
  if (J_params != nullptr) {
    detail::affine_param_jacobian(xy_d.x(), xy_d.y(), &Jp);
    // d(u, v)/d(k) = [fx s; 0 fy] d(x_d, y_d)/d(k); k1..k6, p1, p2 are params[5..12].
    Jp.block<1, 8>(0, kK1) = fx * J_dist.row(0) + s * J_dist.row(1);
    Jp.block<1, 8>(1, kK1) = fy * J_dist.row(1);
    if (!Jp.allFinite()) return false;
  }
  // Zeroed: GCC 12 cannot see that Jq is read only when J_point != nullptr, where it was
  // written (-Wmaybe-uninitialized); six stores, not measurable.
  Eigen::Matrix<double, 2, 3> Jq = Eigen::Matrix<double, 2, 3>::Zero();
  if (J_point != nullptr) {
    Eigen::Matrix<double, 2, 3> J_xy_p;
    J_xy_p << inv_z, 0.0, -xy.x() * inv_z, 0.0, inv_z, -xy.y() * inv_z;
    Jq = detail::affine_point_jacobian(params) * J_xy * J_xy_p;
    if (!Jq.allFinite()) return false;
  }
  *pixel = out;
  if (J_params != nullptr) *J_params = Jp;
  if (J_point != nullptr) *J_point = Jq;
  return true;
}

UndistortResult undistort_opencv8(const double* params, const Eigen::Vector2d& xy_d,
                                  double r_max, Eigen::Vector2d* xy, int max_iterations,
                                  double tolerance) {
  UndistortResult result;
  *xy = xy_d;
  if (!xy_d.allFinite() || !(r_max > 0.0)) {
    result.residual = std::numeric_limits<double>::infinity();
    return result;
  }
  // Start: r with F(r) = |x_d| for the radial mapping F = r N / D (increasing on
  // [0, r_max]), by Newton on r N - |x_d| D kept inside the bracket that holds the root
  // (bisection when it leaves it).
  const double rho_d = xy_d.norm();
  if (rho_d > 0.0) {
    double r;
    if (!(radial_residual(params, r_max, rho_d, nullptr) > 0.0)) {
      r = r_max;
    } else {
      double lo = 0.0, hi = r_max;
      r = std::min(rho_d, r_max);
      for (int it = 0; it < 100; ++it) {
        double slope;
        const double e = radial_residual(params, r, rho_d, &slope);
        if (e == 0.0) break;
        if (e > 0.0) hi = r; else lo = r;
        double next = r - e / slope;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        const double step = std::abs(next - r);
        r = next;
        if (step <= 2.0 * std::numeric_limits<double>::epsilon() * r || !(hi > lo)) break;
      }
    }
    *xy = xy_d * (r / rho_d);
  }
  // Gauss-Newton with step halving on the full distortion (the tangential terms), as
  // undistort_radtan, but on until no step reduces the residual: near a fold the angle
  // error is the residual divided by a small slope.
  Eigen::Matrix2d J;
  Eigen::Vector2d error = M::distort_point(params, *xy, &J, nullptr) - xy_d;
  double norm = error.norm();
  if (!std::isfinite(norm)) {
    *xy = xy_d;
    error = M::distort_point(params, *xy, &J, nullptr) - xy_d;
    norm = error.norm();
  }
  const double tol = tolerance * std::max(1.0, xy_d.norm());
  for (int it = 0; it < max_iterations && norm > 0.0; ++it) {
    result.iterations = it + 1;
    const double det = J.determinant();
    if (!std::isfinite(det) || det == 0.0) break;
    const Eigen::Vector2d step = J.inverse() * error;
    double alpha = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
      const Eigen::Vector2d candidate = *xy - alpha * step;
      Eigen::Matrix2d J_candidate;
      const Eigen::Vector2d e =
          M::distort_point(params, candidate, &J_candidate, nullptr) - xy_d;
      const double n = e.norm();
      if (std::isfinite(n) && n < norm) {
        *xy = candidate;
        error = e;
        norm = n;
        J = J_candidate;
        improved = true;
        break;
      }
      if (norm <= tol) break;  // converged already: one full step was the last try
    }
    if (!improved) break;
  }
  result.residual = norm;
  result.converged = norm <= tol;
  return result;
}

bool Opencv8Model::unproject(const double* params, const Eigen::Vector2d& pixel,
                             Eigen::Vector3d* bearing) {
  Eigen::Vector2d xy_d, xy;
  if (!detail::pixel_to_plane(params, pixel, &xy_d)) return false;
  if (!undistort_opencv8(params, xy_d, detail::opencv8_valid_radius(params), &xy).converged) return false;
  if (!inside(params, xy.x(), xy.y())) return false;
  const Eigen::Vector3d b = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  if (!b.allFinite()) return false;
  *bearing = b;
  return true;
}

double Opencv8Model::max_radius(const double* params) {
  const double r = detail::first_fold_radius(
      [&](double r2) { return radial_slope_sign(params, r2); }, kMaxRadius);
  return std::min(r, kMaxRadius);
}

double Opencv8Model::max_angle(const double* params) { return std::atan(max_radius(params)); }

namespace detail {

double opencv8_valid_radius(const double* params) {
  // k1 k2 k3 p1 p2 k4 k5 k6: the tangential ones in the key too (contiguous; harmless).
  thread_local CoefficientCache<8> cache;
  return cache.get(params + Opencv8Model::kK1, [&] { return Opencv8Model::max_radius(params); });
}

}  // namespace detail

bool Opencv8Model::inside(const double* params, double x, double y) {
  const double r2 = x * x + y * y;
  const double r_max = detail::opencv8_valid_radius(params);
  return r2 <= r_max * r_max && denominator_of(params, r2) > 0.0;
}

bool Opencv8Model::params_valid(const double* params) {
  for (int i = 0; i < kNumParams; ++i) {
    if (!std::isfinite(params[i])) return false;
  }
  // The denominator is 1 at r = 0: nothing more to ask of k4..k6.
  return params[kFx] != 0.0 && params[kFy] != 0.0;
}

}  // namespace camcalib
