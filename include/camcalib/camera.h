// A calibrated camera: a lens model (camcalib/models/), its parameters and the image size.
//
// Conventions (docs/method.md): pixels follow OpenCV, the centre of the top-left pixel is
// (0, 0), u grows to the right and v downwards. A camera-frame point is P_cam = (X, Y, Z)
// with Z along the optical axis. Pinhole models see only Z > 0; wide-angle models (kb4,
// ds, eucm) also see points behind the image plane, up to the model's valid angle.
//
// Every model's parameters start with fx fy cx cy skew (CommonParam, models/model.h),
// then the model's own coefficients by name (Camera::param_name()).
#pragma once

#include <array>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "camcalib/models/model.h"

namespace camcalib {

/// The Brown-Conrady indices of pinhole-radtan (and of opencv8, whose first ten
/// parameters are pinhole-radtan's): params[kK1] is k1, ...
enum BrownConradyParam : int { kK1 = kNumCommonParams, kK2, kK3, kP1, kP2 };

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

/// A camera of any lens model, with the image size when known. Cheap to copy (about 170
/// bytes), never allocates, and every const method is safe to call from several threads at
/// once (set_params() and set_image_size() are not: do not call them while other threads
/// read). A default-constructed Camera is a pinhole-radtan placeholder with fx = fy = 1 and
/// everything else 0. Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).
class Camera {
 public:
  Camera();
  /// pinhole-radtan from named values.
  Camera(const Intrinsics& intrinsics, const Distortion& distortion, int image_width = 0,
         int image_height = 0);
  /// Any model; `params` has the model's parameter count. Coefficients beyond the given
  /// entries take the model's initial values (`initial_coefficients`: 0 for the polynomial
  /// models, ds's xi 0 and alpha 0.5, eucm's alpha 0.5 and beta 1), missing fx fy cx cy
  /// skew are 0; extra entries are ignored.
  Camera(CameraModel model, const CameraParams& params, int image_width = 0,
         int image_height = 0);

  CameraModel model() const { return model_; }
  /// "pinhole-radtan", "kb4", ... (models/models.h).
  const char* model_name() const;
  int num_params() const { return static_cast<int>(params_.size()); }
  /// Name of parameter i ("fx", ..., "k1", "xi", ...); i < num_params().
  const char* param_name(int i) const;
  /// Index of the parameter called `name`, -1 when the model has none.
  int param_index(std::string_view name) const;

  const CameraParams& params() const { return params_; }
  /// Replaces the parameters (same count as the model's) and recomputes the valid region.
  void set_params(const CameraParams& params);
  /// Sets parameter i (< num_params()) and recomputes the valid region.
  void set_param(int i, double value);

  Intrinsics intrinsics() const;
  /// The Brown-Conrady coefficients k1 k2 k3 p1 p2 of pinhole-radtan (and of opencv8, whose
  /// k4 k5 k6 this leaves out); all 0 for the other models, whose coefficients mean
  /// something else (kb4's k1..k4 are on theta): use params() and param_name() there.
  Distortion distortion() const;
  /// 3x3 camera matrix [fx skew cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  /// Image size in pixels; 0 where unknown.
  int image_width() const { return image_width_; }
  int image_height() const { return image_height_; }
  void set_image_size(int width, int height) { image_width_ = width; image_height_ = height; }

  /// The valid region: rays up to this angle from the optical axis (radians) project,
  /// one to one; beyond it the model folds over or its validity condition fails. For a
  /// radial polynomial this is where the radial mapping stops increasing.
  double max_angle() const { return max_angle_; }
  /// 2 * max_angle() in degrees: the widest field of view the model can represent.
  double max_field_of_view_deg() const;
  /// True when every pixel of the image border (the image size must be known)
  /// unprojects inside the valid region.
  bool valid_region_covers_image() const;

  /// Camera-frame point -> pixel. False, and every output untouched, when the point is
  /// outside the valid region (behind a pinhole camera, beyond max_angle(), the model's
  /// own condition) or not finite. J_point is 2x3 (pixels per unit of P_cam), J_params
  /// 2 x num_params() (columns in param_name() order).
  bool project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* pixel,
               Eigen::Matrix<double, 2, 3>* J_point = nullptr,
               ParamJacobian* J_params = nullptr) const;
  /// Pixel -> unit bearing in the camera frame. False, `*bearing` untouched, when the
  /// pixel is outside the image of the valid region or has no preimage. J_pixel, when
  /// not null, receives d bearing / d pixel (3x2, tangent to the unit sphere).
  bool unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* bearing,
                 Eigen::Matrix<double, 3, 2>* J_pixel = nullptr) const;
  /// Pixel -> normalised pinhole coordinates (x, y) = (X/Z, Y/Z) of its ray. False when
  /// unproject() fails or the ray is not in front of the image plane (Z <= 0).
  bool pixel_to_normalised(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const;
  /// Distorted pixel -> the pixel an ideal pinhole camera with K() would see.
  bool undistort_pixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) const;
  /// Ideal pinhole pixel (of K()) -> the camera's pixel (inverse of undistort_pixel()).
  bool distort_pixel(const Eigen::Vector2d& undistorted, Eigen::Vector2d* pixel) const;

 private:
  CameraParams params_;
  double max_angle_ = 0.0;
  int image_width_ = 0;
  int image_height_ = 0;
  CameraModel model_ = CameraModel::kPinholeRadtan;
};

}  // namespace camcalib
