// What every lens model shares, and the contract a lens model fulfils.
//
// A lens model is a small stateless struct (COLMAP's and basalt's shape) with
//
//   static constexpr CameraModel kId;          // its entry in CameraModel below
//   static constexpr const char* kName;        // "kb4": the name in files and on the command line
//   static constexpr int kNumParams;           // fx fy cx cy skew + its own coefficients
//   static constexpr std::array<const char*, kNumParams> kParamNames;
//   static constexpr InitMethod kInit;         // how calibrate() finds a first camera
//
//   // Camera-frame point -> pixel, templated so that ceres::Jet runs through it (the
//   // automatic-differentiation twin the analytic Jacobians are tested against). Returns
//   // false, writing nothing, where the point is outside the model's valid region.
//   template <typename T> static bool project(const T* params, const T* p_cam, T* pixel);
//
//   // The same with analytic Jacobians: J_params is 2 x kNumParams, J_point 2 x 3 (pixels
//   // per unit of p_cam); each written only when not null, and nothing when it returns false.
//   static bool project(const double* params, const Eigen::Vector3d& p_cam,
//                       Eigen::Vector2d* pixel,
//                       Eigen::Matrix<double, 2, kNumParams>* J_params,
//                       Eigen::Matrix<double, 2, 3>* J_point);
//
//   // Pixel -> unit bearing (any direction, also behind the image plane for wide models).
//   // False, `*bearing` untouched, outside the valid region or when no preimage is found.
//   static bool unproject(const double* params, const Eigen::Vector2d& pixel,
//                         Eigen::Vector3d* bearing);
//
//   // The largest angle between a ray and the optical axis (radians, in (0, pi]) up to
//   // which the model is valid and one-to-one for these parameters: where a radial
//   // mapping stops increasing, where the paper's validity condition ends. Camera refuses
//   // rays beyond it in project() and unproject().
//   static double max_angle(const double* params);
//
//   // Parameters that are valid for the model at all (e.g. alpha in [0, 1]); false makes
//   // calibrate() refuse an initial guess and the file readers a file.
//   static bool params_valid(const double* params);
//
//   // The coefficients (params[5..kNumParams)) a calibration starts from, before the data
//   // say anything: 0 for polynomial models, the paper's typical values otherwise.
//   static void initial_coefficients(double* params);
//
//   // How other tools name the model and order its coefficients (the file writers read
//   // these; nullptr / empty where the tool has no such model):
//   static constexpr std::array<const char*, N> kOpencvOrder;  // OpenCV's distortion vector
//   static constexpr const char* kRosDistortionModel;          // ROS camera_info
//   static constexpr const char* kKalibrCameraModel;           // Kalibr camchain.yaml
//   static constexpr const char* kKalibrDistortionModel;
//   static constexpr std::array<const char*, M> kKalibrIntrinsics;  // Kalibr's intrinsics
//   static constexpr std::array<const char*, K> kKalibrDistortion;  // distortion_coeffs
//
// Optional, for a model with a coefficient value at which the data never determine that
// coefficient to first order (d pixel / d coefficient is there a combination of the other
// parameters' columns, for any scene, so that J^T J is singular at a minimum that lies
// on it):
//   static constexpr int kFirstOrderNullCoefficient;     // its index
//   static constexpr double kFirstOrderNullValue;        // the value (ds: xi = 0)
//   static constexpr const char* kFirstOrderNullNote;    // why, for the warning
// calibrate() then reports such a minimum with the coefficient's standard deviation 0 and
// a warning, instead of refusing it as degenerate views.
//
// Optional, for coefficients whose valid range has an end (eucm's alpha in [0, 1]):
//   static constexpr std::array<ParamRange, N> kParamRanges;  // {index, lower, upper}
// the ends params_valid() enforces (+-infinity for none; open or closed alike). The
// solver cannot step beyond them, so a fit that ends at one is the model failing to fit
// the lens: calibrate() warns, naming the parameter and the bound.
//
// Optional, for coefficients that are redundant together (opencv8's k1..k6):
//   static constexpr std::array<const char*, N> kJointlyRedundant;
//   static constexpr const char* kJointlyRedundantNote;
// calibrate() warns when all of them are estimated, and adds the note to a failure.
//
// Parameter layout, the same for every model: params[0..4] = fx fy cx cy skew (pixels;
// u = fx x + skew y + cx, v = fy y + cy applied to the model's image-plane point (x, y)),
// then the model's own coefficients in kParamNames order.
//
// Adding a model: one header + source under models/ (and its test under tests/models/),
// one value in CameraModel below, one entry in the list of models.h. Nothing else in the
// pipeline, the file formats, the report or undistortion names a model.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace camcalib {

/// The lens models camcalib calibrates (the list: camcalib/models/models.h).
enum class CameraModel : std::uint8_t {
  kPinholeRadtan = 0,  ///< "pinhole-radtan": Brown-Conrady k1 k2 k3 p1 p2 (OpenCV's default)
  kOpencv8,            ///< "opencv8": rational radial k1..k6 and p1 p2 (CALIB_RATIONAL_MODEL)
  kKb4,                ///< "kb4": Kannala-Brandt k1..k4 on theta (cv::fisheye, equidistant)
  kDoubleSphere,       ///< "ds": double sphere xi alpha (Usenko et al. 2018)
  kEucm,               ///< "eucm": enhanced unified alpha beta (Khomutenko et al. 2016)
};

/// How calibrate() initialises a model: Zhang's pinhole closed form (then the linear
/// Brown-Conrady distortion of docs/method.md on params[5..9]), or a search over the focal
/// length with the model's own initial coefficients (docs/method.md, "Wide-angle
/// initialisation"), for models whose image of a board row is not a line.
enum class InitMethod : std::uint8_t { kPinholeClosedForm, kFocalSearch };

/// The valid range of one parameter (models/model.h, kParamRanges): params[index] in
/// [lower, upper], either end +-infinity when there is none.
struct ParamRange {
  int index = 0;
  double lower = -HUGE_VAL;
  double upper = HUGE_VAL;
};

/// Indices shared by every model's parameter vector.
enum CommonParam : int { kFx = 0, kFy, kCx, kCy, kSkew, kNumCommonParams };

/// The most parameters any model has (opencv8: 13).
constexpr int kMaxCameraParams = 16;

/// A model's parameters: as many as the model has, stored inline (no heap allocation).
using CameraParams =
    Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxCameraParams, 1>;
/// d pixel / d params: 2 x (the model's parameter count), stored inline.
using ParamJacobian =
    Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::ColMajor, 2, kMaxCameraParams>;

namespace detail {

/// u = fx x + s y + cx, v = fy y + cy: the affine part every model ends with.
template <typename T>
inline void affine_to_pixel(const T* params, const T& x, const T& y, T* pixel) {
  pixel[0] = params[kFx] * x + params[kSkew] * y + params[kCx];
  pixel[1] = params[kFy] * y + params[kCy];
}

/// Its inverse: pixel -> image-plane point. False when fx or fy is 0 or not finite.
inline bool pixel_to_plane(const double* params, const Eigen::Vector2d& pixel,
                           Eigen::Vector2d* xy) {
  const double fx = params[kFx], fy = params[kFy];
  if (!(fx != 0.0 && fy != 0.0 && std::isfinite(fx) && std::isfinite(fy))) return false;
  const double y = (pixel.y() - params[kCy]) / fy;
  const double x = (pixel.x() - params[kCx] - params[kSkew] * y) / fx;
  *xy = Eigen::Vector2d(x, y);
  return xy->allFinite();
}

/// Writes the common columns (fx fy cx cy skew) of d pixel / d params, for an
/// image-plane point (x, y), into the 2 x N matrix J.
template <typename Matrix>
inline void affine_param_jacobian(double x, double y, Matrix* J) {
  (*J)(0, kFx) = x;
  (*J)(0, kFy) = 0.0;
  (*J)(0, kCx) = 1.0;
  (*J)(0, kCy) = 0.0;
  (*J)(0, kSkew) = y;
  (*J)(1, kFx) = 0.0;
  (*J)(1, kFy) = y;
  (*J)(1, kCx) = 0.0;
  (*J)(1, kCy) = 1.0;
  (*J)(1, kSkew) = 0.0;
}

/// d pixel / d (x, y) of the affine part: [fx s; 0 fy].
inline Eigen::Matrix2d affine_point_jacobian(const double* params) {
  Eigen::Matrix2d J;
  J << params[kFx], params[kSkew], 0.0, params[kFy];
  return J;
}

}  // namespace detail
}  // namespace camcalib
