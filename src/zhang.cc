#include "zhang.h"

#include <cmath>

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace camcalib {
namespace {

// v_ij of Zhang 2000, eq. (8), for b = [B11, B12, B22, B13, B23, B33].
Eigen::Matrix<double, 1, 6> v_ij(const Eigen::Matrix3d& H, int i, int j) {
  const Eigen::Vector3d hi = H.col(i), hj = H.col(j);
  Eigen::Matrix<double, 1, 6> v;
  v << hi[0] * hj[0], hi[0] * hj[1] + hi[1] * hj[0], hi[1] * hj[1],
      hi[2] * hj[0] + hi[0] * hj[2], hi[2] * hj[1] + hi[1] * hj[2], hi[2] * hj[2];
  return v;
}

}  // namespace

IntrinsicsInitResult intrinsics_closed_form(const std::vector<Eigen::Matrix3d>& homographies,
                                            bool estimate_skew,
                                            const Eigen::Vector2d* principal_point,
                                            double pixel_scale) {
  IntrinsicsInitResult result;
  const bool known_centre = principal_point != nullptr && !estimate_skew;
  const size_t needed = known_centre ? 1 : (estimate_skew ? 3 : 2);
  if (homographies.size() < needed) {
    result.problem = "the closed form needs at least " + std::to_string(needed) +
                     " views" + (estimate_skew ? " with free skew" : "") + ", got " +
                     std::to_string(homographies.size());
    return result;
  }

  // Condition the system: work with H' = N H, N = diag(1/s, 1/s, 1) (after moving a
  // known principal point to the origin). N K stays upper triangular, so the closed form
  // gives N K, and K = N^-1 (N K). Without this the columns of V differ by up to s^4.
  double scale = pixel_scale;
  if (!(scale > 0.0)) {
    scale = 0.0;
    for (const auto& H : homographies) scale += H.col(2).hnormalized().norm();
    scale /= static_cast<double>(homographies.size());
    if (!(scale > 0.0) || !std::isfinite(scale)) scale = 1.0;
  }
  Eigen::Matrix3d N = Eigen::Matrix3d::Identity();
  N(0, 0) = N(1, 1) = 1.0 / scale;
  if (known_centre) {
    N(0, 2) = -principal_point->x() / scale;
    N(1, 2) = -principal_point->y() / scale;
  }

  // Unknowns of b used: all six with skew; B12 = 0 without; with a known centre also
  // B13 = B23 = 0.
  std::vector<int> columns;
  if (known_centre) {
    columns = {0, 2, 5};
  } else if (estimate_skew) {
    columns = {0, 1, 2, 3, 4, 5};
  } else {
    columns = {0, 2, 3, 4, 5};
  }
  const int k = static_cast<int>(columns.size());
  Eigen::MatrixXd V(2 * homographies.size(), k);
  for (size_t view = 0; view < homographies.size(); ++view) {
    Eigen::Matrix3d H = N * homographies[view];
    H /= H.norm();
    const Eigen::Matrix<double, 1, 6> v12 = v_ij(H, 0, 1);
    const Eigen::Matrix<double, 1, 6> d = v_ij(H, 0, 0) - v_ij(H, 1, 1);
    for (int c = 0; c < k; ++c) {
      V(2 * view, c) = v12[columns[c]];
      V(2 * view + 1, c) = d[columns[c]];
    }
  }
  if (!V.allFinite()) {
    result.problem = "a homography is not finite";
    return result;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(V, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const char* parallel_message =
      "the views do not determine the intrinsics: the board planes are (nearly) parallel "
      "to each other, or differ only by a rotation about the optical axis; tilt the board "
      "in different directions (left/right and up/down) between views";
  // The null space of V must be one-dimensional (V has at least k - 1 rows).
  if (V.rows() < k - 1 || (k >= 2 && !(sv[k - 2] > 1e-9 * sv[0]))) {
    result.problem = parallel_message;
    return result;
  }
  const Eigen::VectorXd solution = svd.matrixV().col(k - 1);
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (int c = 0; c < k; ++c) b[columns[c]] = solution[c];
  if (b[0] < 0.0) b = -b;
  const double B11 = b[0], B12 = b[1], B22 = b[2], B13 = b[3], B23 = b[4], B33 = b[5];

  // Zhang 2000, Appendix B.
  const double den = B11 * B22 - B12 * B12;
  if (!(B11 > 0.0) || !(den > 0.0)) {
    result.problem = parallel_message;
    return result;
  }
  const double v0 = (B12 * B13 - B11 * B23) / den;
  const double lambda = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11;
  const double alpha2 = lambda / B11;
  const double beta2 = lambda * B11 / den;
  if (!(alpha2 > 0.0) || !(beta2 > 0.0)) {
    result.problem = parallel_message;
    return result;
  }
  const double alpha = std::sqrt(alpha2);
  const double beta = std::sqrt(beta2);
  const double gamma = -B12 * alpha2 * beta / lambda;
  const double u0 = gamma * v0 / beta - B13 * alpha2 / lambda;

  Eigen::Matrix3d K_conditioned;
  K_conditioned << alpha, gamma, u0, 0.0, beta, v0, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d K = N.inverse() * K_conditioned;
  if (!K.allFinite()) {
    result.problem = parallel_message;
    return result;
  }
  result.K = K;
  result.ok = true;
  return result;
}

}  // namespace camcalib
