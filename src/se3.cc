#include "camcalib/se3.h"

#include <cmath>

namespace camcalib {
namespace {

// Below this angle the closed forms lose precision; their Taylor series take over.
constexpr double kSmallAngle = 1e-5;
// Below this angle V(phi) and its inverse use series (truncation error below 1e-17).
constexpr double kSeriesAngle = 1e-2;

// V(phi) of exp (se3.h), with `Phi` = [phi]_x. 1 - cos a is written 2 sin^2(a/2), and
// the coefficients that cancel badly for small a use their Taylor series there.
Eigen::Matrix3d left_jacobian_so3(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  const double a = std::sqrt(a2);
  const Eigen::Matrix3d Phi = skew(phi);
  double c1, c2;  // (1 - cos a)/a^2, (a - sin a)/a^3
  if (a < kSeriesAngle) {
    c1 = 0.5 - a2 / 24.0 + a2 * a2 / 720.0;
    c2 = 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0;
  } else {
    const double s = std::sin(0.5 * a);
    c1 = 2.0 * s * s / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  return Eigen::Matrix3d::Identity() + c1 * Phi + c2 * Phi * Phi;
}

Eigen::Matrix3d left_jacobian_so3_inverse(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  const double a = std::sqrt(a2);
  const Eigen::Matrix3d Phi = skew(phi);
  double c;  // (1 - (a/2) cot(a/2)) / a^2
  if (a < kSeriesAngle) {
    c = 1.0 / 12.0 + a2 / 720.0 + a2 * a2 / 30240.0;
  } else {
    const double half = 0.5 * a;
    c = (1.0 - half * std::cos(half) / std::sin(half)) / a2;
  }
  return Eigen::Matrix3d::Identity() - 0.5 * Phi + c * Phi * Phi;
}

}  // namespace

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond so3_exp(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  const double a = std::sqrt(a2);
  double imag_factor, real;  // sin(a/2)/a, cos(a/2)
  if (a < kSmallAngle) {
    imag_factor = 0.5 - a2 / 48.0;
    real = 1.0 - a2 / 8.0;
  } else {
    imag_factor = std::sin(0.5 * a) / a;
    real = std::cos(0.5 * a);
  }
  Eigen::Quaterniond q(real, imag_factor * phi.x(), imag_factor * phi.y(),
                       imag_factor * phi.z());
  return q.normalized();
}

Eigen::Vector3d so3_log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  // q and -q are the same rotation; w >= 0 gives the angle in [0, pi].
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double n = v.norm();
  const double w = q.w();
  double factor;  // angle / n, angle = 2 atan2(n, w)
  if (n < kSmallAngle) {
    // 2 atan(n/w)/n = (2/w) (1 - n^2 / (3 w^2) + ...), w ~ 1 here.
    factor = 2.0 / w - 2.0 * n * n / (3.0 * w * w * w);
  } else {
    factor = 2.0 * std::atan2(n, w) / n;
  }
  return factor * v;
}

SE3 SE3::from_parameters(const double* parameters) {
  const Eigen::Quaterniond q(parameters[3], parameters[0], parameters[1], parameters[2]);
  return SE3(q, Eigen::Vector3d(parameters[4], parameters[5], parameters[6]));
}

void SE3::to_parameters(double* parameters) const {
  parameters[0] = q_.x();
  parameters[1] = q_.y();
  parameters[2] = q_.z();
  parameters[3] = q_.w();
  parameters[4] = t_.x();
  parameters[5] = t_.y();
  parameters[6] = t_.z();
}

SE3 SE3::exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  return SE3(so3_exp(phi), left_jacobian_so3(phi) * rho);
}

Vector6d SE3::log() const {
  const Eigen::Vector3d phi = so3_log(q_);
  Vector6d xi;
  xi.head<3>() = left_jacobian_so3_inverse(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Eigen::Matrix4d SE3::hat(const Vector6d& xi) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<3, 3>() = skew(xi.tail<3>());
  m.topRightCorner<3, 1>() = xi.head<3>();
  return m;
}

Eigen::Matrix4d SE3::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation();
  m.topRightCorner<3, 1>() = t_;
  return m;
}

}  // namespace camcalib
