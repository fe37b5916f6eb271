#include "camcalib/camera.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "camcalib/models/models.h"

namespace camcalib {

namespace {

// Angle between a ray and the optical axis.
double ray_angle(const Eigen::Vector3d& p) { return std::atan2(p.head<2>().norm(), p.z()); }

// Rays within this much of max_angle() still count as inside (rounding of a round trip).
constexpr double kAngleTolerance = 1e-12;

}  // namespace

Camera::Camera() {
  params_.setZero(PinholeRadtanModel::kNumParams);
  params_[kFx] = params_[kFy] = 1.0;
  max_angle_ = PinholeRadtanModel::max_angle(params_.data());
}

Camera::Camera(const Intrinsics& intrinsics, const Distortion& distortion, int image_width,
               int image_height)
    : image_width_(image_width), image_height_(image_height) {
  params_.resize(PinholeRadtanModel::kNumParams);
  params_ << intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.skew,
      distortion.k1, distortion.k2, distortion.k3, distortion.p1, distortion.p2;
  max_angle_ = PinholeRadtanModel::max_angle(params_.data());
}

Camera::Camera(CameraModel model, const CameraParams& params, int image_width,
               int image_height)
    : image_width_(image_width), image_height_(image_height), model_(model) {
  set_params(params);
}

void Camera::set_params(const CameraParams& params) {
  const int n = model_info(model_).num_params;
  params_.setZero(n);
  // Coefficients not given take the model's initial values (ds's alpha 0.5, eucm's beta 1:
  // a 0 there is a different camera, or none), the given ones replace them.
  visit_model(model_, [&](auto model) { decltype(model)::initial_coefficients(params_.data()); });
  const int given = std::min(n, static_cast<int>(params.size()));
  params_.head(given) = params.head(given);
  const double angle =
      visit_model(model_, [&](auto model) { return decltype(model)::max_angle(params_.data()); });
  max_angle_ = std::isfinite(angle) ? angle : 0.0;
}

void Camera::set_param(int i, double value) {
  CameraParams params = params_;
  params[i] = value;
  set_params(params);
}

const char* Camera::model_name() const { return model_info(model_).name.c_str(); }

const char* Camera::param_name(int i) const {
  return model_info(model_).param_names[static_cast<size_t>(i)].c_str();
}

int Camera::param_index(std::string_view name) const { return model_info(model_).index_of(name); }

Intrinsics Camera::intrinsics() const {
  Intrinsics K;
  K.fx = params_[kFx];
  K.fy = params_[kFy];
  K.cx = params_[kCx];
  K.cy = params_[kCy];
  K.skew = params_[kSkew];
  return K;
}

Distortion Camera::distortion() const {
  // Only where params[5..9] are Brown-Conrady's k1 k2 k3 p1 p2 (pinhole-radtan, and the
  // first ten parameters of opencv8): kb4's k1..k4 on theta are not Brown-Conrady's.
  static const char* const kNames[] = {"k1", "k2", "k3", "p1", "p2"};
  bool brown_conrady = num_params() > kP2;
  for (int i = 0; i < 5 && brown_conrady; ++i) {
    brown_conrady = std::string_view(param_name(kK1 + i)) == kNames[i];
  }
  const auto get = [&](const char* name) {
    const int i = param_index(name);
    return brown_conrady && i >= 0 ? params_[i] : 0.0;
  };
  Distortion d;
  d.k1 = get("k1");
  d.k2 = get("k2");
  d.k3 = get("k3");
  d.p1 = get("p1");
  d.p2 = get("p2");
  return d;
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d K;
  K << params_[kFx], params_[kSkew], params_[kCx], 0.0, params_[kFy], params_[kCy], 0.0, 0.0,
      1.0;
  return K;
}

double Camera::max_field_of_view_deg() const { return 2.0 * max_angle_ * 180.0 / M_PI; }

bool Camera::project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* pixel,
                     Eigen::Matrix<double, 2, 3>* J_point, ParamJacobian* J_params) const {
  if (!p_cam.allFinite() || !(ray_angle(p_cam) <= max_angle_ + kAngleTolerance)) return false;
  return visit_model(model_, [&](auto model) {
    using Model = decltype(model);
    Eigen::Matrix<double, 2, Model::kNumParams> J;
    Eigen::Vector2d out;
    Eigen::Matrix<double, 2, 3> J_p;
    if (!Model::project(params_.data(), p_cam, &out, J_params ? &J : nullptr,
                        J_point ? &J_p : nullptr) ||
        !out.allFinite()) {
      return false;
    }
    *pixel = out;
    if (J_point) *J_point = J_p;
    if (J_params) *J_params = J;
    return true;
  });
}

bool Camera::unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* bearing,
                       Eigen::Matrix<double, 3, 2>* J_pixel) const {
  if (!pixel.allFinite()) return false;
  Eigen::Vector3d b;
  const bool ok = visit_model(model_, [&](auto model) {
    return decltype(model)::unproject(params_.data(), pixel, &b);
  });
  if (!ok || !b.allFinite() || !(b.norm() > 0.0)) return false;
  b.normalize();
  if (!(ray_angle(b) <= max_angle_ + kAngleTolerance)) return false;
  if (J_pixel != nullptr) {
    // The projection does not change along the ray (J_point * b = 0), so on the tangent
    // plane of the sphere at b, spanned by T (3x2, orthonormal), d pixel = (J_point T) d t
    // and d bearing / d pixel = T (J_point T)^-1.
    Eigen::Vector2d reprojected;
    Eigen::Matrix<double, 2, 3> J_point;
    if (!project(b, &reprojected, &J_point)) return false;
    Eigen::Vector3d t1 = b.unitOrthogonal();
    Eigen::Matrix<double, 3, 2> T;
    T.col(0) = t1;
    T.col(1) = b.cross(t1);
    const Eigen::Matrix2d A = J_point * T;
    const double det = A.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-300) return false;
    *J_pixel = T * A.inverse();
  }
  *bearing = b;
  return true;
}

bool Camera::pixel_to_normalised(const Eigen::Vector2d& pixel, Eigen::Vector2d* xy) const {
  Eigen::Vector3d b;
  if (!unproject(pixel, &b) || !(b.z() > 0.0)) return false;
  *xy = b.head<2>() / b.z();
  return xy->allFinite();
}

bool Camera::undistort_pixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) const {
  Eigen::Vector2d xy;
  if (!pixel_to_normalised(pixel, &xy)) return false;
  *undistorted << params_[kFx] * xy.x() + params_[kSkew] * xy.y() + params_[kCx],
      params_[kFy] * xy.y() + params_[kCy];
  return true;
}

bool Camera::distort_pixel(const Eigen::Vector2d& undistorted, Eigen::Vector2d* pixel) const {
  Eigen::Vector2d xy;
  if (!detail::pixel_to_plane(params_.data(), undistorted, &xy)) return false;
  return project(Eigen::Vector3d(xy.x(), xy.y(), 1.0), pixel);
}

bool Camera::valid_region_covers_image() const {
  if (image_width_ <= 0 || image_height_ <= 0) return false;
  const double w = image_width_ - 1.0, h = image_height_ - 1.0;
  constexpr int kSamples = 64;  // per side
  Eigen::Vector3d b;
  for (int i = 0; i <= kSamples; ++i) {
    const double s = static_cast<double>(i) / kSamples;
    const Eigen::Vector2d border[4] = {{s * w, 0.0}, {s * w, h}, {0.0, s * h}, {w, s * h}};
    for (const Eigen::Vector2d& pixel : border) {
      if (!unproject(pixel, &b)) return false;
    }
  }
  return true;
}

}  // namespace camcalib
