// "kb4": the Kannala-Brandt model with four coefficients on the field angle (Kannala,
// Brandt, "A Generic Camera Model and Calibration Method for Conventional, Wide-Angle, and
// Fish-Eye Lenses", IEEE TPAMI 28(8), 2006, eq. (6) with k1..k4), with camcalib's skew. The
// same model as OpenCV's cv::fisheye, Kalibr's `pinhole-equi`, basalt's `kb4` and ORB-SLAM3's
// KannalaBrandt8:
//
//   r = sqrt(X^2 + Y^2),   theta = atan2(r, Z)                (any Z: theta in [0, pi])
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   x = theta_d X / r,   y = theta_d Y / r                    (-> X / Z, Y / Z as r -> 0)
//   u = fx x + skew y + cx,   v = fy y + cy
//
// cv::fisheye writes the skew as alpha: u = fx (x + alpha y) + cx, i.e. skew = fx alpha.
//
// Valid region: r > 0 or Z > 0 (the ray straight behind the camera has no azimuth), and
// theta <= max_angle(params): the first theta where d theta_d / d theta =
// 1 + 3 k1 theta^2 + 5 k2 theta^4 + 7 k3 theta^6 + 9 k4 theta^8 stops being positive (beyond
// that fold two rays share a pixel), pi when it stays positive. Points behind the image
// plane (Z < 0, theta > pi / 2) project where the lens sees them.
//
// Near the optical axis theta_d / r is evaluated without r: for (r / Z)^2 = w below
// kSeriesLimit (Z > 0), theta / r = S(w) / Z with S(w) = atan(sqrt w) / sqrt w =
// 1 - w/3 + w^2/5 - w^3/7 + w^4/9 (truncation below 1e-20) and theta^2 = w S(w)^2, so the
// projection and its Jets are exact on the axis (r = 0) and have no cancellation near it.
//
// Unprojection: theta_d = |(x, y)|, theta from theta_d by Newton safeguarded by bisection on
// [0, max_angle] (theta_d beyond theta_d(max_angle) is refused), and
// bearing = (sin theta x / theta_d, sin theta y / theta_d, cos theta).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>

#include "camcalib/models/model.h"

namespace camcalib {

namespace detail {
/// theta <= Kb4Model::max_angle(params), the test project() makes for every point. Cheap
/// where a bound proves it: d theta_d / d theta = 1 + 3 k1 t + 5 k2 t^2 + 7 k3 t^3 +
/// 9 k4 t^4 (t = theta^2) is at least 1 + sum (2i + 1) min(0, k_i) T^i for t in [0, T],
/// so where that is positive at T = theta^2 the mapping has not folded before theta.
/// Elsewhere max_angle() (a scan of the derivative), memoised per thread on the
/// coefficients' values (kb4.cc).
bool kb4_within_valid_angle(const double* params, double theta);
/// max_angle(params) through that memo.
double kb4_valid_angle(const double* params);
}  // namespace detail

struct Kb4Model {
  static constexpr CameraModel kId = CameraModel::kKb4;
  static constexpr const char* kName = "kb4";
  enum Param : int { kK1 = kNumCommonParams, kK2, kK3, kK4, kCount };
  static constexpr int kNumParams = kCount;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "k4"};
  static constexpr InitMethod kInit = InitMethod::kFocalSearch;
  /// cv::fisheye's D = (k1, k2, k3, k4).
  static constexpr std::array<const char*, 4> kOpencvOrder = {"k1", "k2", "k3", "k4"};
  static constexpr const char* kRosDistortionModel = "equidistant";
  static constexpr const char* kKalibrCameraModel = "pinhole";
  static constexpr const char* kKalibrDistortionModel = "equidistant";
  static constexpr std::array<const char*, 4> kKalibrIntrinsics = {"fx", "fy", "cx", "cy"};
  static constexpr std::array<const char*, 4> kKalibrDistortion = {"k1", "k2", "k3", "k4"};

  /// Below this (r / Z)^2 (Z > 0, theta < 0.01 rad) theta / r comes from its series.
  static constexpr double kSeriesLimit = 1e-4;

  /// S(w) = atan(sqrt w) / sqrt w, for 0 <= w <= kSeriesLimit.
  template <typename T>
  static T atan_ratio_series(const T& w) {
    return T(1.0) +
           w * (T(-1.0 / 3.0) + w * (T(1.0 / 5.0) + w * (T(-1.0 / 7.0) + w * T(1.0 / 9.0))));
  }

  /// theta_d / theta = 1 + k1 t2 + k2 t2^2 + k3 t2^3 + k4 t2^4, t2 = theta^2.
  template <typename T>
  static T radial(const T* params, const T& t2) {
    return T(1.0) +
           t2 * (params[kK1] + t2 * (params[kK2] + t2 * (params[kK3] + t2 * params[kK4])));
  }

  template <typename T>
  static bool project(const T* params, const T* p_cam, T* pixel) {
    using std::atan2;
    using std::sqrt;
    const double vx = value(p_cam[0]), vy = value(p_cam[1]), vz = value(p_cam[2]);
    if (!(std::isfinite(vx) && std::isfinite(vy) && std::isfinite(vz))) return false;
    // The projection depends on the direction only: scale by a power of two (exact) so that
    // the largest coordinate is in [1, 2) and squares neither overflow nor underflow. A
    // point all of whose coordinates are subnormal is refused (the scale, and d pixel /
    // d p_cam, overflow).
    const double largest = std::max(std::abs(vx), std::max(std::abs(vy), std::abs(vz)));
    if (!(largest > 0.0)) return false;
    const double scale = std::ldexp(1.0, -std::ilogb(largest));
    if (!std::isfinite(scale)) return false;
    const T X = p_cam[0] * scale, Y = p_cam[1] * scale, Z = p_cam[2] * scale;
    const T r2 = X * X + Y * Y;
    T theta2, theta_over_r;
    double theta;  // its value, for the validity test
    if (value(Z) > 0.0 && value(r2) <= kSeriesLimit * (value(Z) * value(Z))) {
      const T inv_z = T(1.0) / Z;
      const T w = r2 * inv_z * inv_z;
      const T s = atan_ratio_series(w);
      theta2 = w * (s * s);
      theta_over_r = s * inv_z;
      theta = std::sqrt(value(w)) * value(s);
    } else {
      if (!(value(r2) > 0.0)) return false;  // on the optical axis, behind the camera
      const T r = sqrt(r2);
      const T th = atan2(r, Z);
      theta2 = th * th;
      theta_over_r = th / r;
      theta = value(th);
    }
    double coefficients[kNumParams];
    for (int i = 0; i < kNumParams; ++i) coefficients[i] = value(params[i]);
    if (!detail::kb4_within_valid_angle(coefficients, theta)) return false;
    const T f = theta_over_r * radial(params, theta2);  // theta_d / r
    T out[2];
    detail::affine_to_pixel(params, f * X, f * Y, out);
    if (!(std::isfinite(value(out[0])) && std::isfinite(value(out[1])))) return false;
    pixel[0] = out[0];
    pixel[1] = out[1];
    return true;
  }

  static bool project(const double* params, const Eigen::Vector3d& p_cam,
                      Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumParams>* J_params,
                      Eigen::Matrix<double, 2, 3>* J_point);

  static bool unproject(const double* params, const Eigen::Vector2d& pixel,
                        Eigen::Vector3d* bearing);

  static double max_angle(const double* params);

  /// theta_d(theta) and, when not null, d theta_d / d theta.
  static double distort_angle(const double* params, double theta, double* derivative);

  static bool params_valid(const double* params);

  static void initial_coefficients(double* params) {
    for (int i = kNumCommonParams; i < kNumParams; ++i) params[i] = 0.0;
  }

  /// The value of a double or of a ceres::Jet (its `a`).
  static double value(double x) { return x; }
  template <typename Jet>
  static double value(const Jet& x) {
    return x.a;
  }
};

}  // namespace camcalib
