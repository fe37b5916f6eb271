// Pinhole camera with optional skew and Brown-Conrady distortion (k1 k2 k3 p1 p2).
//
// Conventions (docs/method.md): pixels follow OpenCV, the centre of the top-left
// pixel is (0, 0), u grows to the right and v downwards. A camera-frame point is
// P_cam = (X, Y, Z) with Z along the optical axis, in front of the camera when Z > 0.
//
//   x = X / Z,  y = Y / Z,  r2 = x^2 + y^2
//   radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + skew y_d + cx,   v = fy y_d + cy
//
// The ten parameters are stored in one vector in the order of CameraParam below; this
// is the parameter block the refinement optimises.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace camcalib {

/// Index of each camera parameter in the 10-vector `CameraParams`.
enum CameraParam : int {
  kFx = 0,
  kFy,
  kCx,
  kCy,
  kSkew,
  kK1,
  kK2,
  kK3,
  kP1,
  kP2,
  kNumCameraParams
};

/// The parameter names, indexed by CameraParam ("fx", "fy", "cx", "cy", "skew", "k1", ...).
const std::array<std::string, kNumCameraParams>& camera_param_names();

using CameraParams = Eigen::Matrix<double, kNumCameraParams, 1>;

/// Pinhole intrinsics, in pixels.
struct Intrinsics {
  double fx = 1.0;
  double fy = 1.0;
  double cx = 0.0;
  double cy = 0.0;
  double skew = 0.0;  ///< Zhang's gamma; 0 unless skew is estimated.
};

/// Brown-Conrady coefficients (dimensionless, on normalised coordinates).
/// OpenCV and ROS write them as the vector (k1, k2, p1, p2, k3).
struct Distortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double k3 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
};

namespace detail {

/// Distortion of a normalised point, templated so that ceres::Jet can run through it
/// (the automatic-differentiation twin the analytic Jacobians are tested against).
/// `params` is a 10-vector laid out as CameraParam.
template <typename T>
inline void distort_normalised(const T* params, const T& x, const T& y, T* x_d, T* y_d) {
  const T r2 = x * x + y * y;
  const T radial =
      T(1.0) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
  const T xy = x * y;
  *x_d = x * radial + T(2.0) * params[kP1] * xy + params[kP2] * (r2 + T(2.0) * x * x);
  *y_d = y * radial + params[kP1] * (r2 + T(2.0) * y * y) + T(2.0) * params[kP2] * xy;
}

/// Camera-frame point to pixel, templated twin of project_point(). No test on Z.
template <typename T>
inline void project_templated(const T* params, const T* p_cam, T* pixel) {
  const T x = p_cam[0] / p_cam[2];
  const T y = p_cam[1] / p_cam[2];
  T x_d, y_d;
  distort_normalised(params, x, y, &x_d, &y_d);
  pixel[0] = params[kFx] * x_d + params[kSkew] * y_d + params[kCx];
  pixel[1] = params[kFy] * y_d + params[kCy];
}

}  // namespace detail

/// Distorts a normalised point (x, y) -> (x_d, y_d). `J_xy`, if not null, receives
/// d(x_d, y_d)/d(x, y); `J_dist`, if not null, d(x_d, y_d)/d(k1, k2, k3, p1, p2).
Eigen::Vector2d distort_point(const CameraParams& params, const Eigen::Vector2d& xy,
                              Eigen::Matrix2d* J_xy = nullptr,
                              Eigen::Matrix<double, 2, 5>* J_dist = nullptr);

/// Projects a camera-frame point (any length unit) to a pixel, with analytic Jacobians.
/// Returns false, and leaves every output untouched, when the point is not in front of
/// the camera (Z <= 0) or is not finite. `J_params` (2x10, its columns in CameraParam
/// order) and `J_point` (2x3, pixels per unit of P_cam) are written only when not null.
/// Note the order: here J_params comes before J_point; Camera::project() takes J_point
/// first, since SLAM code asks for it far more often.
bool project_point(const CameraParams& params, const Eigen::Vector3d& p_cam,
                   Eigen::Vector2d* pixel,
                   Eigen::Matrix<double, 2, kNumCameraParams>* J_params = nullptr,
                   Eigen::Matrix<double, 2, 3>* J_point = nullptr);

/// Outcome of iterative undistortion.
struct UndistortResult {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  ///< |distort(x) - x_d| at the returned x, normalised units.
};

/// Inverts the distortion: finds (x, y) with distort(x, y) = x_d by Gauss-Newton on the
/// analytic 2x2 Jacobian, with step halving, starting from x_d. Converged when the
/// residual is below `tolerance * max(1, |x_d|)` (normalised units; 1e-12 by default,
/// about 1e-9 px for f = 1000). On failure (`converged == false`: non-finite input,
/// singular Jacobian or no progress in `max_iterations`), `*xy` holds the best point found,
/// which is finite unless x_d was not. Beyond the radius where the radial polynomial
/// folds over (strong barrel distortion far outside the image) a distorted point can have
/// two preimages; the one found is the one Gauss-Newton reaches from x_d.
UndistortResult undistort_point(const CameraParams& params, const Eigen::Vector2d& xy_d,
                                Eigen::Vector2d* xy, int max_iterations = 50,
                                double tolerance = 1e-12);

/// A calibrated camera: pinhole + skew + Brown-Conrady, with the image size when known.
/// Cheap to copy (10 doubles and two ints), never allocates, and every const method is
/// safe to call from several threads at once (mutable_params() and set_image_size() are
/// not: do not call them while other threads read). A default-constructed Camera is a
/// placeholder with fx = fy = 1 and everything else 0.
/// Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
class Camera {
 public:
  Camera() { params_.setZero(); params_[kFx] = params_[kFy] = 1.0; }
  Camera(const Intrinsics& intrinsics, const Distortion& distortion, int image_width = 0,
         int image_height = 0);
  explicit Camera(const CameraParams& params, int image_width = 0, int image_height = 0)
      : params_(params), image_width_(image_width), image_height_(image_height) {}

  Intrinsics intrinsics() const;
  Distortion distortion() const;
  const CameraParams& params() const { return params_; }
  CameraParams& mutable_params() { return params_; }
  /// 3x3 camera matrix [fx skew cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  /// Image size in pixels; 0 where unknown.
  int image_width() const { return image_width_; }
  int image_height() const { return image_height_; }
  void set_image_size(int width, int height) { image_width_ = width; image_height_ = height; }

  /// Camera-frame point -> pixel; see project_point(). False, outputs untouched, when
  /// Z <= 0 or the point is not finite. J_point is 2x3, J_params 2x10 (CameraParam order).
  bool project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* pixel,
               Eigen::Matrix<double, 2, 3>* J_point = nullptr,
               Eigen::Matrix<double, 2, kNumCameraParams>* J_params = nullptr) const {
    return project_point(params_, p_cam, pixel, J_params, J_point);
  }
  /// Pixel -> unit bearing in the camera frame (Z > 0). False, `*bearing` untouched, when
  /// undistortion fails (fx or fy zero, non-finite pixel, no preimage).
  bool unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* bearing) const;
  /// Pixel -> normalised undistorted coordinates (x, y) = (X/Z, Y/Z). False on failure,
  /// with `*xy` then holding undistort_point()'s best guess (or untouched if fx, fy = 0).
  bool pixel_to_normalised(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const;
  /// Distorted pixel -> the pixel an ideal (distortion-free) camera with the same
  /// intrinsics would see. False on failure.
  bool undistort_pixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) const;
  /// Ideal pixel -> distorted pixel (inverse of undistort_pixel()). Needs fx, fy != 0
  /// (a calibrated camera); with fx or fy zero the result is not finite.
  Eigen::Vector2d distort_pixel(const Eigen::Vector2d& undistorted) const;

 private:
  CameraParams params_;
  int image_width_ = 0;
  int image_height_ = 0;
};

}  // namespace camcalib
