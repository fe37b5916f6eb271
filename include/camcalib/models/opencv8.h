// "opencv8": pinhole with optional skew and OpenCV's rational distortion
// (CALIB_RATIONAL_MODEL: radial k1..k6 as a ratio of cubics in r^2, tangential p1 p2; the
// formulas of the OpenCV "Camera Calibration and 3D Reconstruction" documentation and of
// cv::projectPoints, without the thin-prism and tilt terms):
//
//   x = X / Z,  y = Y / Z,  r2 = x^2 + y^2               (valid for Z > 0)
//   radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + skew y_d + cx,   v = fy y_d + cy
//
// Parameters fx fy cx cy skew k1 k2 k3 p1 p2 k4 k5 k6: the first ten are pinhole-radtan's
// (its linear initialisation applies; with k4 = k5 = k6 = 0 the two models give the same
// bits). OpenCV orders the vector k1 k2 p1 p2 k3 k4 k5 k6.
//
// Valid region: Z > 0 and r below the first radius where r * radial(r) stops increasing,
// i.e. where D^2 d/dr [r N / D] = N D + 2 r2 (N' D - N D') reaches 0 (N, D the numerator and
// denominator, ' = d / d r2), or where D reaches 0, whichever comes first, and at most
// kMaxRadius (85 degrees, as pinhole-radtan). max_angle = atan of that radius. As in
// pinhole-radtan, the tangential terms are not part of it: just inside a radial fold (for
// |p| ~ 2e-3, within ~0.5% of max_angle) they can fold the 2-D mapping first, and there a
// pixel has two rays in the region and unproject() returns one of them.
//
// Unprojection: the radial part inverted alone in r (safeguarded Newton on [0, r_max]) for a
// start, then Gauss-Newton with step halving on the full distortion (undistort_opencv8),
// and the result refused beyond r_max.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "camcalib/models/model.h"
#include "camcalib/models/pinhole_radtan.h"  // UndistortResult

namespace camcalib {

namespace detail {
/// Opencv8Model::max_radius(params), memoised per thread on the coefficients' values
/// (several entries: a rig's cameras alternate): project() tests every point against it,
/// and max_radius() scans the derivative.
double opencv8_valid_radius(const double* params);
}  // namespace detail

struct Opencv8Model {
  static constexpr CameraModel kId = CameraModel::kOpencv8;
  static constexpr const char* kName = "opencv8";
  enum Param : int { kK1 = kNumCommonParams, kK2, kK3, kP1, kP2, kK4, kK5, kK6, kCount };
  static constexpr int kNumParams = kCount;
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "p1", "p2", "k4", "k5", "k6"};
  static constexpr InitMethod kInit = InitMethod::kPinholeClosedForm;
  static constexpr std::array<const char*, 8> kOpencvOrder = {"k1", "k2", "p1", "p2",
                                                              "k3", "k4", "k5", "k6"};
  /// ROS's rational_polynomial: D = (k1, k2, p1, p2, k3, k4, k5, k6), OpenCV's order.
  /// With all of these free, numerator and denominator trade off (a common factor
  /// 1 + c r2 changes nothing) and the fit is (nearly) singular on ordinary data
  /// (docs/method.md): calibrate() warns, and says so when it fails.
  static constexpr std::array<const char*, 6> kJointlyRedundant = {"k1", "k2", "k3",
                                                                   "k4", "k5", "k6"};
  static constexpr const char* kJointlyRedundantNote =
      "with k1..k6 all free, opencv8's numerator and denominator trade off (a common factor "
      "1 + c r^2 changes nothing), so its coefficients are not determined and the fit may "
      "stop anywhere along that valley; hold k3 and k6 (--distortion k1,k2,p1,p2,k4,k5) or "
      "more unless the lens needs them";
  static constexpr const char* kRosDistortionModel = "rational_polynomial";
  /// Kalibr has no rational model.
  static constexpr const char* kKalibrCameraModel = nullptr;
  static constexpr const char* kKalibrDistortionModel = nullptr;
  static constexpr std::array<const char*, 0> kKalibrIntrinsics = {};
  static constexpr std::array<const char*, 0> kKalibrDistortion = {};

  /// Rays beyond this normalised radius (85 degrees) are not valid even without a fold.
  static constexpr double kMaxRadius = 11.43;

  /// Rational distortion of a normalised point; `params` laid out as above. The same
  /// operations as PinholeRadtanModel::distort when k4 = k5 = k6 = 0.
  template <typename T>
  static void distort(const T* params, const T& x, const T& y, T* x_d, T* y_d) {
    const T r2 = x * x + y * y;
    const T numerator = T(1.0) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
    const T denominator =
        T(1.0) + r2 * (params[kK4] + r2 * (params[kK5] + r2 * params[kK6]));
    const T radial = numerator / denominator;
    const T xy = x * y;
    *x_d = x * radial + T(2.0) * params[kP1] * xy + params[kP2] * (r2 + T(2.0) * x * x);
    *y_d = y * radial + params[kP1] * (r2 + T(2.0) * y * y) + T(2.0) * params[kP2] * xy;
  }

  template <typename T>
  static bool project(const T* params, const T* p_cam, T* pixel) {
    const double vx = value(p_cam[0]), vy = value(p_cam[1]), vz = value(p_cam[2]);
    if (!(std::isfinite(vx) && std::isfinite(vy) && std::isfinite(vz))) return false;
    if (!(vz > 0.0)) return false;
    const T x = p_cam[0] / p_cam[2];
    const T y = p_cam[1] / p_cam[2];
    double coefficients[kNumParams];
    for (int i = 0; i < kNumParams; ++i) coefficients[i] = value(params[i]);
    if (!inside(coefficients, value(x), value(y))) return false;
    T x_d, y_d, out[2];
    distort(params, x, y, &x_d, &y_d);
    detail::affine_to_pixel(params, x_d, y_d, out);
    if (!(std::isfinite(value(out[0])) && std::isfinite(value(out[1])))) return false;
    pixel[0] = out[0];
    pixel[1] = out[1];
    return true;
  }

  /// Distorts (x, y) -> (x_d, y_d) with d/d(x, y) (`J_xy`) and d/d(k1 k2 k3 p1 p2 k4 k5 k6)
  /// (`J_dist`, in parameter order), each written when not null.
  static Eigen::Vector2d distort_point(const double* params, const Eigen::Vector2d& xy,
                                       Eigen::Matrix2d* J_xy,
                                       Eigen::Matrix<double, 2, 8>* J_dist);

  static bool project(const double* params, const Eigen::Vector3d& p_cam,
                      Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, kNumParams>* J_params,
                      Eigen::Matrix<double, 2, 3>* J_point);

  static bool unproject(const double* params, const Eigen::Vector2d& pixel,
                        Eigen::Vector3d* bearing);

  static double max_angle(const double* params);

  /// The normalised radius where the valid region ends: tan(max_angle(params)).
  static double max_radius(const double* params);


  /// Whether the normalised point (x, y) is in the valid region: r2 <= max_radius^2 and
  /// the denominator positive.
  static bool inside(const double* params, double x, double y);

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

/// Inverts opencv8's distortion (params laid out as Opencv8Model's): finds (x, y) with
/// distort(x, y) = x_d. Starts from the inverse of the radial part alone on [0, `r_max`]
/// (the valid radius, Opencv8Model::max_radius) along x_d, then Gauss-Newton on the
/// analytic 2x2 Jacobian with step halving, until no step reduces the residual. Converged
/// when the residual is below `tolerance * max(1, |x_d|)` (normalised units). On failure
/// `*xy` holds the best point found.
UndistortResult undistort_opencv8(const double* params, const Eigen::Vector2d& xy_d,
                                  double r_max, Eigen::Vector2d* xy, int max_iterations = 50,
                                  double tolerance = 1e-12);

}  // namespace camcalib
