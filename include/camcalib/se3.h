// Rigid transforms SE(3) with Eigen (Sophus is not packaged for Debian 12).
//
// A transform T_a_b maps coordinates in frame b to frame a: p_a = T_a_b * p_b =
// R p_b + t. The tangent vector is xi = [rho; phi] (translation part first, as in the
// design notes), and
//
//   hat(xi) = [ [phi]_x  rho ]      exp(xi) = ( Exp(phi), V(phi) rho )
//             [ 0 0 0     0  ]      V(phi)  = I + (1 - cos a)/a^2 [phi]_x
//                                              + (a - sin a)/a^3 [phi]_x^2,  a = |phi|
//
// (Barfoot, "State Estimation for Robotics", section 7.1.) The parameter block that
// the refinement optimises is the 7-vector [qx qy qz qw tx ty tz] (Sophus' layout).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace camcalib {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// [v]_x, the cross-product matrix: skew(v) * w = v x w.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

/// SO(3) exponential of a rotation vector (angle-axis), as a unit quaternion.
Eigen::Quaterniond so3_exp(const Eigen::Vector3d& phi);
/// SO(3) logarithm: rotation vector with angle in [0, pi].
Eigen::Vector3d so3_log(const Eigen::Quaterniond& q);

class SE3 {
 public:
  static constexpr int kNumParameters = 7;  ///< [qx qy qz qw tx ty tz]
  static constexpr int kTangentSize = 6;    ///< [rho; phi]

  SE3() : q_(Eigen::Quaterniond::Identity()), t_(Eigen::Vector3d::Zero()) {}
  /// `q` is normalised.
  SE3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
  /// `R` must be a rotation matrix (orthonormal, det +1); otherwise the result is undefined.
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) : q_(R), t_(t) { q_.normalize(); }

  /// From an OpenCV rvec (angle-axis, radians) and tvec.
  static SE3 from_rvec_tvec(const Eigen::Vector3d& rvec, const Eigen::Vector3d& tvec) {
    return SE3(so3_exp(rvec), tvec);
  }
  /// From the 7-vector parameter block [qx qy qz qw tx ty tz] (7 doubles; q is
  /// normalised, and must not be zero).
  static SE3 from_parameters(const double* parameters);
  /// Writes the 7-vector parameter block [qx qy qz qw tx ty tz].
  void to_parameters(double* parameters) const;

  static SE3 exp(const Vector6d& xi);
  Vector6d log() const;
  static Eigen::Matrix4d hat(const Vector6d& xi);

  /// Composition: (T_a_b * T_b_c) = T_a_c.
  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, q_ * other.t_ + t_); }
  /// Action on a point: p_a = T_a_b * p_b.
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }
  SE3 inverse() const {
    const Eigen::Quaterniond q_inv = q_.conjugate();
    return SE3(q_inv, -(q_inv * t_));
  }

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotation() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  /// Rotation as an OpenCV rvec (angle-axis, radians, angle in [0, pi]).
  Eigen::Vector3d rvec() const { return so3_log(q_); }
  /// The homogeneous 4x4 matrix [R t; 0 1].
  Eigen::Matrix4d matrix() const;

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
};

}  // namespace camcalib
