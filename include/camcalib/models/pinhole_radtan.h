// "pinhole-radtan": pinhole with optional skew and Brown-Conrady distortion
// (k1 k2 k3 p1 p2). The same model as OpenCV's default, ROS `plumb_bob` and Kalibr
// `pinhole-radtan` (OpenCV and ROS write the coefficients as k1 k2 p1 p2 k3).
//
//   x = X / Z,  y = Y / Z,  r2 = x^2 + y^2               (valid for Z > 0)
//   radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + skew y_d + cx,   v = fy y_d + cy
//
// Valid region: Z > 0 and r below the first radius where r * radial(r) stops increasing
// (d/dr = 1 + 3 k1 r2 + 5 k2 r2^2 + 7 k3 r2^3 = 0): beyond that fold two rays share a pixel.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "camcalib/models/model.h"

namespace camcalib {

struct PinholeRadtanModel {
  static constexpr CameraModel kId = CameraModel::kPinholeRadtan;
  static constexpr const char* kName = "pinhole-radtan";
  enum Param : int { kK1 = kNumCommonParams, kK2, kK3, kP1, kP2, kCount };
  static constexpr int kNumParams = kCount;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "p1", "p2"};
  static constexpr InitMethod kInit = InitMethod::kPinholeClosedForm;
  static constexpr std::array<const char*, 5> kOpencvOrder = {"k1", "k2", "p1", "p2", "k3"};
  static constexpr const char* kRosDistortionModel = "plumb_bob";
  static constexpr const char* kKalibrCameraModel = "pinhole";
  static constexpr const char* kKalibrDistortionModel = "radtan";
  static constexpr std::array<const char*, 4> kKalibrIntrinsics = {"fx", "fy", "cx", "cy"};
  /// Kalibr's radtan has no k3: a camera with k3 != 0 cannot be written for it.
  static constexpr std::array<const char*, 4> kKalibrDistortion = {"k1", "k2", "p1", "p2"};

  /// Brown-Conrady distortion of a normalised point; `params` laid out as above.
  template <typename T>
  static void distort(const T* params, const T& x, const T& y, T* x_d, T* y_d) {
    const T r2 = x * x + y * y;
    const T radial = T(1.0) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
    const T xy = x * y;
    *x_d = x * radial + T(2.0) * params[kP1] * xy + params[kP2] * (r2 + T(2.0) * x * x);
    *y_d = y * radial + params[kP1] * (r2 + T(2.0) * y * y) + T(2.0) * params[kP2] * xy;
  }

  template <typename T>
  static bool project(const T* params, const T* p_cam, T* pixel) {
    if (!(p_cam[2] > T(0.0))) return false;
    const T x = p_cam[0] / p_cam[2];
    const T y = p_cam[1] / p_cam[2];
    T x_d, y_d;
    distort(params, x, y, &x_d, &y_d);
    detail::affine_to_pixel(params, x_d, y_d, pixel);
    return true;
  }

  /// Distorts (x, y) -> (x_d, y_d) with d/d(x, y) (`J_xy`) and d/d(k1 k2 k3 p1 p2)
  /// (`J_dist`), each written when not null.
  static Eigen::Vector2d distort_point(const double* params, const Eigen::Vector2d& xy,
                                       Eigen::Matrix2d* J_xy,
                                       Eigen::Matrix<double, 2, 5>* J_dist);

  static bool project(const double* params, const Eigen::Vector3d& p_cam,
                      Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumParams>* J_params,
                      Eigen::Matrix<double, 2, 3>* J_point);

  static bool unproject(const double* params, const Eigen::Vector2d& pixel,
                        Eigen::Vector3d* bearing);

  static double max_angle(const double* params);

  static bool params_valid(const double* params);

  static void initial_coefficients(double* params) {
    for (int i = kNumCommonParams; i < kNumParams; ++i) params[i] = 0.0;
  }
};

/// Outcome of iterative undistortion.
struct UndistortResult {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  ///< |distort(x) - x_d| at the returned x, normalised units.
};

/// Inverts pinhole-radtan's distortion (params[5..9] = k1 k2 k3 p1 p2): finds (x, y) with
/// distort(x, y) = x_d by Gauss-Newton on the analytic 2x2 Jacobian, with step halving,
/// starting from x_d. Converged when the residual is below `tolerance * max(1, |x_d|)`
/// (normalised units; 1e-12 by default, about 1e-9 px for f = 1000). On failure
/// (`converged == false`: non-finite input, singular Jacobian or no progress in
/// `max_iterations`), `*xy` holds the best point found, finite unless x_d was not.
UndistortResult undistort_radtan(const double* params, const Eigen::Vector2d& xy_d,
                                 Eigen::Vector2d* xy, int max_iterations = 50,
                                 double tolerance = 1e-12);


}  // namespace camcalib
