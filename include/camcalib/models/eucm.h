// "eucm": the enhanced unified camera model (Khomutenko, Garcia, Martinet, "An Enhanced
// Unified Camera Model", RA-L 2016; basalt's and Kalibr's `eucm`), with camcalib's skew,
// written as in Usenko et al., "The Double Sphere Camera Model" (3DV 2018), whose equation
// numbers are given. A point is projected onto the ellipsoid beta (x^2 + y^2) + z^2 = 1
// and imaged by a pinhole alpha / (1 - alpha) behind its centre:
//
//   d = sqrt(beta (x^2 + y^2) + z^2)                                   (17)
//   m = alpha d + (1 - alpha) z,   (mx, my) = (x, y) / m               (16)
//   u = fx mx + skew my + cx,   v = fy my + cy
//
// Valid projection (basalt's condition, the unified model's with eucm's d):
//   z > -w d,   w = alpha / (1 - alpha) if alpha <= 0.5,  (1 - alpha) / alpha if alpha > 0.5.
// For a ray at angle theta the image radius is sin(theta) / m, whose derivative has the
// sign of (1 - alpha) + alpha z / d: inside the region the radius increases with the angle,
// for alpha <= 0.5 without bound (m -> 0 on the boundary), for alpha > 0.5 up to the fold
// on the boundary, where the derivative is 0 and the radius 1 / sqrt(beta (2 alpha - 1)) in
// (mx, my) is largest (beyond, it would decrease). On the boundary cos(theta) < 0 and
// cos^2(theta) (1 - w^2) = w^2 beta sin^2(theta), so
//   max_angle = pi / 2 + atan2(w sqrt(beta), sqrt(1 - w^2)),   in [pi / 2, pi].
//
// Evaluation: for z < 0 the condition is evaluated as (1 - w^2) z^2 < w^2 beta (x^2 + y^2)
// and m as (alpha^2 beta (x^2 + y^2) + (2 alpha - 1) z^2) / (alpha d - (1 - alpha) z), for
// z >= 0 m as z + alpha beta (x^2 + y^2) / (d + z): the same values without the
// cancellation of d against -z (at alpha = 0.5 the naive m loses all digits as the ray
// nears pi) or of d against z near the axis (where dm/dalpha = d - z would, also through
// ceres::Jet).
//
// Unprojection (18)-(22), from (mx, my) = the pixel through the inverse affine part:
//   r2 = mx^2 + my^2                                                   (21)
//   mz = (1 - beta alpha^2 r2) / (alpha sqrt(1 - (2 alpha - 1) beta r2) + 1 - alpha)  (22)
//   bearing = (mx, my, mz) / |(mx, my, mz)|                            (18)
// Valid: every pixel for alpha <= 0.5, r2 < 1 / (beta (2 alpha - 1)) for alpha > 0.5 (the
// open disc, as basalt: its rim is the image of the ray at max_angle, which projection
// refuses, and at alpha = 1 (22) is 0 / 0 on it).
//
// Parameters: alpha in [0, 1], beta > 0; project() refuses any point for coefficients
// outside these ranges. alpha = 0 is the pinhole (m = z); beta = 1 the unified model (Mei's,
// with xi = alpha / (1 - alpha) and focal length f / (1 - alpha)), and the same camera as ds
// with xi = 0 and the same alpha.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "camcalib/models/model.h"

namespace camcalib {

struct EucmModel {
  static constexpr CameraModel kId = CameraModel::kEucm;
  static constexpr const char* kName = "eucm";
  enum Param : int { kAlpha = kNumCommonParams, kBeta, kCount };
  static constexpr int kNumParams = kCount;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "skew", "alpha", "beta"};
  static constexpr InitMethod kInit = InitMethod::kFocalSearch;
  /// OpenCV and ROS camera_info have no enhanced unified model.
  static constexpr std::array<const char*, 0> kOpencvOrder = {};
  static constexpr const char* kRosDistortionModel = nullptr;
  /// Kalibr's `eucm` with distortion `none`: intrinsics [alpha, beta, fu, fv, pu, pv]. Kalibr
  /// has no skew: a camera with skew != 0 cannot be written for it.
  static constexpr const char* kKalibrCameraModel = "eucm";
  static constexpr const char* kKalibrDistortionModel = "none";
  static constexpr std::array<const char*, 6> kKalibrIntrinsics = {"alpha", "beta", "fx",
                                                                   "fy",    "cx",   "cy"};
  static constexpr std::array<const char*, 0> kKalibrDistortion = {};

  /// w of the validity condition: projection is valid for z > -w d (in [0, 1]).
  template <typename T>
  static T validity_w(const T& alpha) {
    return alpha > T(0.5) ? (T(1.0) - alpha) / alpha : alpha / (T(1.0) - alpha);
  }

  template <typename T>
  static bool project(const T* params, const T* p_cam, T* pixel) {
    using std::isfinite;
    using std::sqrt;
    const T& x = p_cam[0];
    const T& y = p_cam[1];
    const T& z = p_cam[2];
    const T& alpha = params[kAlpha];
    const T& beta = params[kBeta];
    if (!(isfinite(x) && isfinite(y) && isfinite(z))) return false;
    if (!(alpha >= T(0.0) && alpha <= T(1.0) && beta > T(0.0) && isfinite(beta))) return false;
    const T br2 = beta * (x * x + y * y);
    const T w = validity_w(alpha);
    if (!(z > T(0.0) || (T(1.0) - w * w) * z * z < w * w * br2)) return false;
    const T d = sqrt(br2 + z * z);
    const T m = z < T(0.0) ? (alpha * alpha * br2 + (T(2.0) * alpha - T(1.0)) * z * z) /
                                 (alpha * d - (T(1.0) - alpha) * z)
                           : z + alpha * br2 / (d + z);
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

  /// pi / 2 + atan2(w sqrt(beta), sqrt(1 - w^2)); 0 when alpha or beta is outside its
  /// range (no ray is valid).
  static double max_angle(const double* params);

  static bool params_valid(const double* params);
  /// The ends params_valid() enforces: alpha in [0, 1], beta > 0.
  static constexpr std::array<ParamRange, 2> kParamRanges{
      {{kAlpha, 0.0, 1.0}, {kBeta, 0.0, HUGE_VAL}}};

  /// basalt's start, alpha = 0.5 and beta = 1: then d = |p| and m = (|p| + z) / 2, so a
  /// ray at angle theta from the axis lands at radius r = 2 f tan(theta / 2), the
  /// stereographic projection (r ~ f theta near the axis; valid up to pi, every pixel has a
  /// preimage). The same camera as ds's start.
  static void initial_coefficients(double* params) {
    params[kAlpha] = 0.5;
    params[kBeta] = 1.0;
  }
};

}  // namespace camcalib
