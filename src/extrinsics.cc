#include "extrinsics.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace camcalib {

SE3 pose_from_homography(const Eigen::Matrix3d& K, const Eigen::Matrix3d& H,
                         const std::vector<Eigen::Vector2d>& board_points) {
  const Eigen::Matrix3d K_inv = K.inverse();
  const Eigen::Vector3d a1 = K_inv * H.col(0);
  const Eigen::Vector3d a2 = K_inv * H.col(1);
  const Eigen::Vector3d a3 = K_inv * H.col(2);
  // The mean of 1/|K^-1 h1| and 1/|K^-1 h2| (docs/method.md, step 3: the design notes'
  // "2/|.| + 2/|.|" is a typo for this mean).
  double lambda = 0.5 * (1.0 / a1.norm() + 1.0 / a2.norm());
  // The board is in front of the camera where it was seen: the depth of the centroid of
  // the view's own points is positive. The depth is affine in (X, Y), so this is the sign
  // of the mean depth of the points, and it does not depend on where the board's origin
  // is (the origin itself may lie behind the camera plane on a tilted view). Without
  // points, the origin stands in for them (t_z > 0).
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : board_points) centroid += p;
  if (!board_points.empty()) centroid /= static_cast<double>(board_points.size());
  const double depth = centroid.x() * a1.z() + centroid.y() * a2.z() + a3.z();
  if (lambda * depth < 0.0) lambda = -lambda;
  const Eigen::Vector3d r1 = lambda * a1;
  const Eigen::Vector3d r2 = lambda * a2;
  const Eigen::Vector3d t = lambda * a3;
  Eigen::Matrix3d Q;
  Q.col(0) = r1;
  Q.col(1) = r2;
  Q.col(2) = r1.cross(r2);
  // Nearest rotation in the Frobenius norm (Zhang 2000, Appendix C).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Q, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  Eigen::Matrix3d R = U * svd.matrixV().transpose();
  if (R.determinant() < 0.0) {
    U.col(2) = -U.col(2);
    R = U * svd.matrixV().transpose();
  }
  return SE3(R, t);
}

}  // namespace camcalib
