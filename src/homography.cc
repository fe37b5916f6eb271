#include "homography.h"

#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

namespace camcalib {
namespace {

// Hartley normalisation: a similarity taking the centroid to the origin and the mean
// distance from it to sqrt(2) (Hartley & Zisserman, section 4.4.4).
Eigen::Matrix3d normalising_transform(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const auto& p : points) mean_distance += (p - centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  const double scale = mean_distance > 0.0 ? std::sqrt(2.0) / mean_distance : 1.0;
  Eigen::Matrix3d T;
  T << scale, 0.0, -scale * centroid.x(), 0.0, scale, -scale * centroid.y(), 0.0, 0.0, 1.0;
  return T;
}

Eigen::Vector2d apply(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.hnormalized();
}

double sum_squared_transfer_error(const Eigen::Matrix3d& H,
                                  const std::vector<Eigen::Vector2d>& from,
                                  const std::vector<Eigen::Vector2d>& to) {
  double sum = 0.0;
  for (size_t i = 0; i < from.size(); ++i) sum += (apply(H, from[i]) - to[i]).squaredNorm();
  return sum;
}

// Levenberg-Marquardt on the geometric transfer error, H(2,2) held at 1, in the
// normalised frames (a similarity there scales the error uniformly, so the minimiser is
// the pixel-space one).
void refine_geometric(const std::vector<Eigen::Vector2d>& from,
                      const std::vector<Eigen::Vector2d>& to, int iterations,
                      Eigen::Matrix3d* H) {
  if (std::abs((*H)(2, 2)) < 1e-8 * H->norm()) return;
  *H /= (*H)(2, 2);
  double cost = sum_squared_transfer_error(*H, from, to);
  double lambda = 1e-6;
  for (int it = 0; it < iterations && cost > 0.0; ++it) {
    Eigen::Matrix<double, 8, 8> JtJ = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> Jtr = Eigen::Matrix<double, 8, 1>::Zero();
    for (size_t i = 0; i < from.size(); ++i) {
      const double X = from[i].x(), Y = from[i].y();
      const Eigen::Vector3d q = (*H) * Eigen::Vector3d(X, Y, 1.0);
      const double inv_w = 1.0 / q.z();
      const double u = q.x() * inv_w, v = q.y() * inv_w;
      Eigen::Matrix<double, 2, 8> J;
      J << X * inv_w, Y * inv_w, inv_w, 0, 0, 0, -u * X * inv_w, -u * Y * inv_w,  //
          0, 0, 0, X * inv_w, Y * inv_w, inv_w, -v * X * inv_w, -v * Y * inv_w;
      const Eigen::Vector2d r(u - to[i].x(), v - to[i].y());
      JtJ.noalias() += J.transpose() * J;
      Jtr.noalias() += J.transpose() * r;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 8, 8> A = JtJ;
      A.diagonal() *= (1.0 + lambda);
      const Eigen::Matrix<double, 8, 1> step = A.ldlt().solve(-Jtr);
      if (!step.allFinite()) break;
      Eigen::Matrix3d candidate = *H;
      for (int k = 0; k < 8; ++k) candidate(k / 3, k % 3) += step[k];
      const double candidate_cost = sum_squared_transfer_error(candidate, from, to);
      if (std::isfinite(candidate_cost) && candidate_cost < cost) {
        *H = candidate;
        const bool converged = cost - candidate_cost < 1e-15 * cost;
        cost = candidate_cost;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = true;
        if (converged) return;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) return;
  }
}

}  // namespace

bool points_are_collinear(const std::vector<Eigen::Vector2d>& points,
                          double relative_threshold) {
  if (points.size() < 3) return true;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : points) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::Vector2d eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter, Eigen::EigenvaluesOnly)
          .eigenvalues();
  if (!(eigenvalues[1] > 0.0)) return true;
  return eigenvalues[0] <= relative_threshold * eigenvalues[1];
}

HomographyResult estimate_homography(const std::vector<Eigen::Vector2d>& board_points,
                                     const std::vector<Eigen::Vector2d>& image_points,
                                     int refine_iterations) {
  HomographyResult result;
  const size_t n = board_points.size();
  if (n != image_points.size()) {
    result.problem = "board and image point counts differ";
    return result;
  }
  if (n < 4) {
    result.problem = "has " + std::to_string(n) + " points, a homography needs at least 4";
    return result;
  }
  for (size_t i = 0; i < n; ++i) {
    if (!board_points[i].allFinite() || !image_points[i].allFinite()) {
      result.problem = "point " + std::to_string(i) + " is not finite";
      return result;
    }
  }
  if (points_are_collinear(board_points)) {
    result.problem = "its board points lie on one line";
    return result;
  }
  if (points_are_collinear(image_points)) {
    result.problem = "its image points lie on one line (board seen edge-on)";
    return result;
  }

  const Eigen::Matrix3d T_board = normalising_transform(board_points);
  const Eigen::Matrix3d T_image = normalising_transform(image_points);
  std::vector<Eigen::Vector2d> from(n), to(n);
  for (size_t i = 0; i < n; ++i) {
    from[i] = apply(T_board, board_points[i]);
    to[i] = apply(T_image, image_points[i]);
  }

  // DLT: two rows per correspondence, h = right singular vector of the smallest
  // singular value (Zhang 2000, Appendix A), found as the eigenvector of the smallest
  // eigenvalue of the 9x9 A^T A: after Hartley normalisation A is well conditioned, so
  // squaring it costs no accuracy the geometric refinement does not restore, and it is
  // far cheaper than an SVD of the 2n x 9 matrix.
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (size_t i = 0; i < n; ++i) {
    const double X = from[i].x(), Y = from[i].y(), u = to[i].x(), v = to[i].y();
    Eigen::Matrix<double, 9, 1> r1, r2;
    r1 << X, Y, 1.0, 0.0, 0.0, 0.0, -u * X, -u * Y, -u;
    r2 << 0.0, 0.0, 0.0, X, Y, 1.0, -v * X, -v * Y, -v;
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r1);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r2);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eigen(
      AtA.selfadjointView<Eigen::Lower>());
  const Eigen::Matrix<double, 9, 1>& lambda = eigen.eigenvalues();  // Ascending.
  // The null space must be one-dimensional: the second smallest singular value well
  // above zero (1e-7 of the largest; squared here).
  if (eigen.info() != Eigen::Success || !(lambda[1] > 1e-14 * lambda[8])) {
    result.problem = "its points do not determine a homography (degenerate configuration)";
    return result;
  }
  const Eigen::Matrix<double, 9, 1> h = eigen.eigenvectors().col(0);
  Eigen::Matrix3d H_normalised;
  H_normalised << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  if (refine_iterations > 0) refine_geometric(from, to, refine_iterations, &H_normalised);

  Eigen::Matrix3d H = T_image.inverse() * H_normalised * T_board;
  if (std::abs(H(2, 2)) > 1e-12 * H.norm()) {
    H /= H(2, 2);
  } else {
    H /= H.norm();
  }
  if (!H.allFinite()) {
    result.problem = "its homography is not finite";
    return result;
  }
  result.H = H;
  result.rms_px = std::sqrt(sum_squared_transfer_error(H, board_points, image_points) /
                            static_cast<double>(n));
  result.ok = std::isfinite(result.rms_px);
  if (!result.ok) result.problem = "its homography maps a board point to infinity";
  return result;
}

}  // namespace camcalib
