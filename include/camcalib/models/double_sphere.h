// "ds": the double sphere model (Usenko, Demmel, Cremers, "The Double Sphere Camera Model",
// 3DV 2018; basalt's and Kalibr's `ds`), with camcalib's skew. Equation numbers are the
// paper's. A point is projected onto the unit sphere, moved by xi along Z onto a second unit
// sphere, and imaged by a pinhole alpha / (1 - alpha) behind that sphere's centre:
//
//   d1 = sqrt(x^2 + y^2 + z^2)                                         (41)
//   d2 = sqrt(x^2 + y^2 + (xi d1 + z)^2)                               (42)
//   m = alpha d2 + (1 - alpha) (xi d1 + z),   (mx, my) = (x, y) / m    (40)
//   u = fx mx + skew my + cx,   v = fy my + cy
//
// Valid projection: the unified model's condition (the last step's) on the point as seen
// from the second sphere's centre,
//   xi d1 + z > -w1 d2,   w1 = alpha / (1 - alpha) if alpha <= 0.5,
//                              (1 - alpha) / alpha if alpha > 0.5            (45)
// i.e. field angle below max_angle = acos(c),
//   c = -xi (1 - w1^2) - w1 sqrt(1 - xi^2 (1 - w1^2)),   in (0, pi] for valid parameters.
// Inside, the image radius increases with the angle: for alpha <= 0.5 without bound (the
// condition is m > 0), for alpha > 0.5 up to the fold on the boundary, where it is
// 1 / sqrt(2 alpha - 1) in (mx, my) and would decrease beyond: the image of the region is
// what unprojection (51) accepts. (For xi = 1 the boundary is the back pole, max_angle = pi,
// and the radius there 1 / alpha: see the unprojection.)
// The paper's (43)-(44), z > -w2 d1 with w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1)
// (basalt's check), is this region only for xi = 0 or alpha = 0.5: -w2 is the cosine of
// the second sphere's point on the boundary ray, not of the first sphere's point on that
// ray. Elsewhere it refuses rays whose pixels (51) accepts (xi = 0.6, alpha = 0.6: 149.5
// degrees, the fold is at 158.4) or accepts rays beyond the fold (xi = -0.6, alpha = 0.9:
// 63.8 degrees, the fold is at 59.8), so it is not used.
//
// Evaluation, for the same values without cancellation towards the back (where the naive
// forms lose all digits as the ray nears pi, at alpha = 0.5 or xi = 1): k = xi d1 + z as
// (xi^2 (x^2 + y^2) - (1 - xi^2) z^2) / (xi d1 - z) when xi z < 0; for k < 0 the condition
// as (1 - w1^2) k^2 < w1^2 (x^2 + y^2) and m as
// (alpha^2 (x^2 + y^2) + (2 alpha - 1) k^2) / (alpha d2 - (1 - alpha) k); for k >= 0, m as
// k + alpha (x^2 + y^2) / (d2 + k) (d2 - k written without its cancellation near the axis,
// so that dm/dalpha = d2 - k keeps its digits there, also through ceres::Jet).
//
// Unprojection (46)-(50), from (mx, my) = the pixel through the inverse affine part:
//   r2 = mx^2 + my^2                                                   (49)
//   mz = (1 - alpha^2 r2) / (alpha sqrt(1 - (2 alpha - 1) r2) + 1 - alpha)        (50)
//   bearing = s (mx, my, mz) - (0, 0, xi),                             (46)
//   s = (mz xi + sqrt(mz^2 + (1 - xi^2) r2)) / (mz^2 + r2)
//     = (1 - xi^2) / (sqrt(mz^2 + (1 - xi^2) r2) - mz xi)   (used when mz xi < 0)
// (a unit vector; normalised once more against rounding). Valid (51): every pixel for
// alpha <= 0.5, r2 < 1 / (2 alpha - 1) for alpha > 0.5. The paper closes that disc
// (r2 <= ...); its rim is the image of the ray at max_angle, which projection refuses, and
// at alpha = 1 (50) is 0 / 0 on it, so unproject() refuses the rim too (as basalt does).
// For xi = 1 also s > 0, i.e. mz > 0 (r2 < 1 / alpha^2): the second centre is then the
// back pole of the first sphere, and rays from it at 90 degrees or more meet the sphere
// there only.
//
// Parameters: alpha in [0, 1], xi in (-1, 1] (at xi = -1 the optical axis meets the second
// sphere's centre: m = 0 on the axis); project() refuses any point for coefficients
// outside these ranges. alpha = 0 is the unified model (Mei's, with xi).
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "camcalib/models/model.h"

namespace camcalib {

struct DoubleSphereModel {
  static constexpr CameraModel kId = CameraModel::kDoubleSphere;
  static constexpr const char* kName = "ds";
  enum Param : int { kXi = kNumCommonParams, kAlpha, kCount };
  static constexpr int kNumParams = kCount;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "skew", "xi", "alpha"};
  static constexpr InitMethod kInit = InitMethod::kFocalSearch;
  /// OpenCV and ROS camera_info have no double sphere model.
  static constexpr std::array<const char*, 0> kOpencvOrder = {};
  static constexpr const char* kRosDistortionModel = nullptr;
  /// Kalibr's `ds` with distortion `none`: intrinsics [xi, alpha, fu, fv, pu, pv]. Kalibr
  /// has no skew: a camera with skew != 0 cannot be written for it.
  static constexpr const char* kKalibrCameraModel = "ds";
  static constexpr const char* kKalibrDistortionModel = "none";
  static constexpr std::array<const char*, 6> kKalibrIntrinsics = {"xi", "alpha", "fx",
                                                                   "fy", "cx",    "cy"};
  static constexpr std::array<const char*, 0> kKalibrDistortion = {};
  /// At xi = 0 (d2 = d1 = d, k = z): m = alpha d + (1 - alpha) z, dm/dalpha = d - z and
  /// dm/dxi = alpha z + (1 - alpha) d lie in the span of d and z, as do m itself (the
  /// direction of a change of fx and fy together: d pixel / d f = -(pixel - c) dm / m for
  /// dm = -m df / f). So d pixel / d xi is a combination of d pixel / d (fx, fy, alpha)
  /// for every scene; xi = 0 is a stationary point of the cost over xi with the others
  /// refitted, and a minimum there has a singular J^T J.
  static constexpr int kFirstOrderNullCoefficient = kXi;
  static constexpr double kFirstOrderNullValue = 0.0;
  static constexpr const char* kFirstOrderNullNote =
      "at xi = 0 the ds model is eucm with beta = 1, and a change of xi is to first order "
      "a change of alpha and the focal length";

  /// w1 of (45): projection is valid for xi d1 + z > -w1 d2 (in [0, 1] for alpha in [0, 1]).
  template <typename T>
  static T validity_w1(const T& alpha) {
    return alpha > T(0.5) ? (T(1.0) - alpha) / alpha : alpha / (T(1.0) - alpha);
  }

  template <typename T>
  static bool project(const T* params, const T* p_cam, T* pixel) {
    using std::isfinite;
    using std::sqrt;
    const T& x = p_cam[0];
    const T& y = p_cam[1];
    const T& z = p_cam[2];
    const T& xi = params[kXi];
    const T& alpha = params[kAlpha];
    if (!(isfinite(x) && isfinite(y) && isfinite(z))) return false;
    if (!(alpha >= T(0.0) && alpha <= T(1.0) && xi > T(-1.0) && xi <= T(1.0))) return false;
    const T r2 = x * x + y * y;
    const T d1 = sqrt(r2 + z * z);
    const T k = xi * z < T(0.0) ? (xi * xi * r2 - (T(1.0) - xi) * (T(1.0) + xi) * z * z) /
                                      (xi * d1 - z)
                                : xi * d1 + z;
    const T w1 = validity_w1(alpha);
    if (!(k > T(0.0) || (T(1.0) - w1 * w1) * k * k < w1 * w1 * r2)) return false;
    const T d2 = sqrt(r2 + k * k);
    const T m = k < T(0.0) ? (alpha * alpha * r2 + (T(2.0) * alpha - T(1.0)) * k * k) /
                                 (alpha * d2 - (T(1.0) - alpha) * k)
                           : k + alpha * r2 / (d2 + k);
    if (!(m > T(0.0) && isfinite(m))) return false;
    T out[2];
    detail::affine_to_pixel(params, x / m, y / m, out);
    if (!(isfinite(out[0]) && isfinite(out[1]))) return false;
    pixel[0] = out[0];
    pixel[1] = out[1];
    return true;
  }

  /// Also false when a requested Jacobian is not finite (only where |J| overflows: within
  /// about 1e-150 of the boundary of validity for alpha <= 0.5).
  static bool project(const double* params, const Eigen::Vector3d& p_cam,
                      Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumParams>* J_params,
                      Eigen::Matrix<double, 2, 3>* J_point);

  static bool unproject(const double* params, const Eigen::Vector2d& pixel,
                        Eigen::Vector3d* bearing);

  /// acos(c) above; 0 when xi or alpha is outside its range (no ray is valid).
  static double max_angle(const double* params);

  static bool params_valid(const double* params);
  /// The ends params_valid() enforces: xi in (-1, 1], alpha in [0, 1].
  static constexpr std::array<ParamRange, 2> kParamRanges{
      {{kXi, -1.0, 1.0}, {kAlpha, 0.0, 1.0}}};

  /// basalt's start, xi = 0 and alpha = 0.5: then d2 = d1 and m = (d1 + z) / 2, so a ray
  /// at angle theta from the axis lands at radius r = f 2 sin(theta) / (1 + cos(theta))
  /// = 2 f tan(theta / 2), the stereographic projection (r ~ f theta near the axis; valid
  /// up to pi, every pixel has a preimage). The same camera as eucm's start.
  static void initial_coefficients(double* params) {
    params[kXi] = 0.0;
    params[kAlpha] = 0.5;
  }
};

}  // namespace camcalib
