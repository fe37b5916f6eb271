#include "camcalib/rig.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "pipeline/cost.h"
#include "pipeline/covariance.h"
#include "pipeline/outliers.h"
#include "pipeline/problem.h"
#include "pipeline/rig_cost.h"
#include "pipeline/views.h"

namespace camcalib {

namespace {

using Clock = std::chrono::steady_clock;

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

RigResult fail(RigResult result, Status status, std::string message, Clock::time_point start) {
  result.status = status;
  result.message = std::move(message);
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (RigCameraResult& camera : result.cameras) {
    if (!camera.T_cam_ref.matrix().allFinite()) camera.T_cam_ref = SE3();
    if (!camera.T_cam_ref_covariance.allFinite()) camera.T_cam_ref_covariance.setZero();
    if (!camera.T_cam_ref_std_dev.allFinite()) camera.T_cam_ref_std_dev.setZero();
    if (!std::isfinite(camera.rms_px)) camera.rms_px = 0.0;
  }
  for (RigFrameResult& frame : result.frames) {
    if (!frame.T_ref_board.matrix().allFinite()) frame.T_ref_board = SE3();
    if (!std::isfinite(frame.rms_px)) frame.rms_px = 0.0;
  }
  if (!std::isfinite(result.rms_px)) result.rms_px = 0.0;
  return result;
}

// The power of two nearest the largest board coordinate, as calibrate() takes it (the
// problem's numbers near 1 whatever the board's unit).
double board_unit(const RigObservations& rig) {
  double largest = 0.0;
  for (const RigCameraObservations& camera : rig.cameras) {
    for (const View& view : camera.views) {
      for (const Eigen::Vector2d& b : view.board_points) {
        if (b.allFinite()) largest = std::max(largest, b.cwiseAbs().maxCoeff());
      }
    }
  }
  if (!(largest > 0.0) || !std::isfinite(largest)) return 1.0;
  int exponent = 0;
  std::frexp(largest * (4.0 / 3.0), &exponent);
  return std::ldexp(1.0, exponent - 1);
}

// A robust average of rigid transforms (each camera's pose from one shared frame): the
// geometric median of the rotations on SO(3) and of the translations, by Weiszfeld's
// iteration (Hartley, Aftab, Trumpf, "L1 rotation averaging using the Weiszfeld
// algorithm", CVPR 2011), each started from the sample nearest all others. One bad frame
// (a mis-detected board) moves it little, unlike the mean or the first frame.
SE3 robust_average(const std::vector<SE3>& samples) {
  const size_t n = samples.size();
  if (n == 1) return samples[0];
  // The medoid: least sum of rotation angles plus translation distances (relative), among
  // at most kCandidates samples spread over the list (a start for Weiszfeld's iteration,
  // which goes to the median whatever the start; every sample of a 1,000-frame rig would
  // cost a million rotation logarithms).
  constexpr size_t kCandidates = 32;
  double scale = 0.0;
  for (const SE3& s : samples) scale = std::max(scale, s.translation().norm());
  scale = scale > 0.0 ? scale : 1.0;
  size_t medoid = 0;
  double best = std::numeric_limits<double>::infinity();
  const size_t stride = (n + kCandidates - 1) / kCandidates;
  for (size_t i = 0; i < n; i += stride) {
    double sum = 0.0;
    for (size_t j = 0; j < n; ++j) {
      sum += so3_log(samples[i].quaternion().conjugate() * samples[j].quaternion()).norm() +
             (samples[i].translation() - samples[j].translation()).norm() / scale;
    }
    if (sum < best) {
      best = sum;
      medoid = i;
    }
  }
  Eigen::Quaterniond q = samples[medoid].quaternion();
  Eigen::Vector3d t = samples[medoid].translation();
  constexpr double kTiny = 1e-15;
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Vector3d numerator = Eigen::Vector3d::Zero();
    double denominator = 0.0;
    for (const SE3& s : samples) {
      const Eigen::Vector3d v = so3_log(q.conjugate() * s.quaternion());
      const double norm = v.norm();
      if (norm < kTiny) continue;
      numerator += v / norm;
      denominator += 1.0 / norm;
    }
    if (denominator == 0.0) break;
    const Eigen::Vector3d step = numerator / denominator;
    q = (q * so3_exp(step)).normalized();
    if (step.norm() < 1e-14) break;
  }
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Vector3d numerator = Eigen::Vector3d::Zero();
    double denominator = 0.0;
    for (const SE3& s : samples) {
      const double norm = (s.translation() - t).norm();
      if (norm < kTiny * scale) continue;
      numerator += s.translation() / norm;
      denominator += 1.0 / norm;
    }
    if (denominator == 0.0) break;
    const Eigen::Vector3d next = numerator / denominator;
    const double moved = (next - t).norm();
    t = next;
    if (moved < 1e-14 * scale) break;
  }
  return SE3(q, t);
}

// Board poses (in the reference camera) that agree: rotations within kAgreeDegrees,
// translations within kAgreeFraction of their distance. A board numbered from the other end
// is 180 degrees off; solo poses are good to a degree or so.
constexpr double kAgreeDegrees = 10.0;
// Joint RMS beyond both this ratio to the solo RMS and this excess over it: a warning.
constexpr double kJointRmsRatio = 2.0;
constexpr double kJointRmsExcessPx = 0.5;
constexpr double kAgreeFraction = 0.25;
bool poses_agree(const SE3& a, const SE3& b) {
  const double angle = so3_log(a.quaternion().conjugate() * b.quaternion()).norm();
  const double distance = std::max(a.translation().norm(), b.translation().norm());
  return angle <= kAgreeDegrees * M_PI / 180.0 &&
         (a.translation() - b.translation()).norm() <= kAgreeFraction * distance;
}

// The numbering of `board` turned 180 degrees about the centre of its bounding box: point
// i's pixel becomes that of point permutation[i], whose board point is i's turned; `turn`
// maps board points to turned ones (T_cam_board * turn is the pose in the new numbering).
// False unless the set of board points maps onto itself.
bool turned_numbering(const std::vector<Eigen::Vector2d>& board, std::vector<int>* permutation,
                      SE3* turn) {
  if (board.empty()) return false;
  Eigen::Vector2d low = board[0], high = board[0];
  for (const Eigen::Vector2d& b : board) {
    low = low.cwiseMin(b);
    high = high.cwiseMax(b);
  }
  const Eigen::Vector2d twice_centre = low + high;
  const double tolerance = 1e-6 * std::max(1e-12, (high - low).maxCoeff());
  permutation->assign(board.size(), -1);
  std::vector<char> taken(board.size(), 0);
  for (size_t i = 0; i < board.size(); ++i) {
    const Eigen::Vector2d turned = twice_centre - board[i];
    for (size_t j = 0; j < board.size(); ++j) {
      if (!taken[j] && (board[j] - turned).cwiseAbs().maxCoeff() <= tolerance) {
        (*permutation)[i] = static_cast<int>(j);
        taken[j] = 1;
        break;
      }
    }
    if ((*permutation)[i] < 0) return false;
  }
  // p -> Rz(180) p + (2 cx, 2 cy, 0).
  *turn = SE3(Eigen::Quaterniond(0.0, 0.0, 0.0, 1.0),
              Eigen::Vector3d(twice_centre.x(), twice_centre.y(), 0.0));
  return true;
}

// One camera's view of one frame in the joint problem.
struct Observation {
  int camera = 0;
  int frame = 0;
  int view = 0;  // Into the camera's views.
};

struct CameraState {
  CameraModel model = CameraModel::kPinholeRadtan;
  CameraParams params;
  Eigen::MatrixXd basis;  // n x k: the free directions of its parameters.
  int offset = 0;         // Of its k parameters in the reduced system.
  int pose_offset = -1;   // Of its T_cam_ref tangent (-1: the reference).
  SE3 T_cam_ref;
  CalibrationResult alone;  // calibrate() on its views alone.
  std::vector<std::vector<char>> inlier;  // Per view, per point.
};

// r = observed - projected for one camera's view of a frame; false outside the valid
// region.
bool view_residuals(const CameraState& camera, const SE3& T_ref_board, const View& view,
                    std::vector<Eigen::Vector2d>* residuals) {
  const SE3 T_cam_board = camera.T_cam_ref * T_ref_board;
  residuals->resize(view.board_points.size());
  bool ok = true;
  for (size_t i = 0; i < view.board_points.size(); ++i) {
    const Eigen::Vector2d& b = view.board_points[i];
    Eigen::Vector2d pixel;
    if (!project_with_model(camera.model, camera.params.data(),
                            T_cam_board * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel)) {
      (*residuals)[i].setConstant(std::numeric_limits<double>::infinity());
      ok = false;
      continue;
    }
    (*residuals)[i] = view.image_points[i] - pixel;
  }
  return ok;
}

// The Gauss-Newton normal equations of the joint problem at the current point with the
// frame poses eliminated (the Schur complement; docs/method.md, "Rigs"), over the
// parameters x = [each camera's free directions; each non-reference T_cam_ref tangent]:
//   S = H_xx - sum_f H_xf H_ff^-1 H_fx,   b = g_x - sum_f H_xf H_ff^-1 g_f
// for r = projected - observed over the inliers, the tangents [rho; phi] of left
// perturbations. One pass over the frames (linear in their number), shared out in fixed
// chunks of frames whose sums are added in chunk order: the same bits on any number of
// threads. With `keep_frames`, each frame's blocks stay for the back-substitution of a
// Gauss-Newton step. With `per_camera`, each camera's part of S with the frames
// eliminated, R_c = sum_f E_f^T H_c,f E_f, E_f = [I; -H_ff^-1 H_fx] (the normal matrix of
// its residuals after the frame poses are profiled out: sum_c R_c = S), and its share of
// the frames' degrees of freedom, sum_f tr(H_ff^-1 H_c,ff) (sum over cameras: 6 per frame),
// for the per-camera noise of the covariance (see the covariance below).
struct RigFrameBlocks {
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> H_ff;
  Eigen::MatrixXd H_xf;  // size x 6
  Vector6d g_f = Vector6d::Zero();
};

struct RigSystem {
  bool ok = false;
  Eigen::MatrixXd S;
  Eigen::VectorXd b;
  double ssr = 0.0;
  std::vector<RigFrameBlocks> frames;  // Per frame, with keep_frames (empty for unused ones).
  std::vector<Eigen::MatrixXd> R;      // Per camera, with per_camera: size x size.
  std::vector<double> frame_leverage;  // Per camera, with per_camera.
  // With per_camera, for the expected SSR of each camera (rig_noise_variances()): per frame,
  // H_ff^-1 and each camera's M_c = H_c,fx - H_c,ff G (6 x size, G = H_ff^-1 H_fx: its rows
  // of the full Hessian carried through the elimination E); and per camera pair
  // sum_f tr(H_ff^-1 H_c,ff H_ff^-1 H_d,ff).
  struct FrameCamera {
    size_t camera = 0;
    Eigen::Matrix<double, 6, Eigen::Dynamic> M;
  };
  std::vector<Eigen::Matrix<double, 6, 6>> frame_inverse;
  std::vector<std::vector<FrameCamera>> frame_cameras;
  Eigen::MatrixXd frame_pairs;  // num_cameras x num_cameras.
};

RigSystem rig_system(const std::vector<CameraState>& cameras,
                     const std::vector<std::vector<Observation>>& frame_observations,
                     const std::vector<SE3>& T_ref_board, const RigObservations& rig, int size,
                     int num_threads, bool keep_frames, bool per_camera = false) {
  RigSystem system;
  if (keep_frames) system.frames.resize(frame_observations.size());
  if (per_camera) {
    system.frame_inverse.resize(frame_observations.size());
    system.frame_cameras.resize(frame_observations.size());
  }
  const size_t num_cameras = cameras.size();
  struct Partial {
    Eigen::MatrixXd S;
    Eigen::VectorXd b;
    double ssr = 0.0;
    bool ok = true;
    std::vector<Eigen::MatrixXd> R;
    std::vector<double> frame_leverage;
    Eigen::MatrixXd frame_pairs;
  };
  const size_t num_frames = frame_observations.size();
  std::vector<Partial> partials((num_frames + detail::kViewsPerChunk - 1) / detail::kViewsPerChunk);
  using Local = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCameraParams + 6,
                              kMaxCameraParams + 6>;
  using LocalFrame = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxCameraParams + 6, 6>;
  using LocalVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCameraParams + 6, 1>;
  // One camera's blocks in one frame (local rows: its free directions, then its pose), kept
  // with per_camera until the frame is eliminated.
  struct ObservationBlocks {
    size_t camera = 0;
    std::array<int, kMaxCameraParams + 6> rows{};  // Local row -> row of x.
    Local H_ll;
    LocalFrame H_lf;
    Eigen::Matrix<double, 6, 6> H_ff;
  };
  detail::parallel_over_views(num_frames, num_threads, [&](int chunk, size_t begin, size_t end) {
    Partial& partial = partials[static_cast<size_t>(chunk)];
    partial.S.setZero(size, size);
    partial.b.setZero(size);
    if (per_camera) {
      partial.R.assign(num_cameras, Eigen::MatrixXd::Zero(size, size));
      partial.frame_leverage.assign(num_cameras, 0.0);
      partial.frame_pairs.setZero(static_cast<Eigen::Index>(num_cameras),
                                  static_cast<Eigen::Index>(num_cameras));
    }
    Eigen::MatrixXd H_xf(size, 6);
    Eigen::Matrix<double, 6, Eigen::Dynamic> H_ff_inv_H_fx(6, size);
    Eigen::MatrixXd H_lf_G;
    std::vector<ObservationBlocks> observation_blocks;
    for (size_t f = begin; f < end; ++f) {
      if (frame_observations[f].empty()) continue;
      H_xf.setZero();
      Eigen::Matrix<double, 6, 6> H_ff = Eigen::Matrix<double, 6, 6>::Zero();
      Vector6d g_f = Vector6d::Zero();
      const Eigen::Matrix3d R_ref_board = T_ref_board[f].rotation();
      observation_blocks.clear();
      for (const Observation& o : frame_observations[f]) {
        const CameraState& camera = cameras[static_cast<size_t>(o.camera)];
        const View& view = rig.cameras[static_cast<size_t>(o.camera)].views[static_cast<size_t>(o.view)];
        const std::vector<char>& inlier = camera.inlier[static_cast<size_t>(o.view)];
        const int k = static_cast<int>(camera.basis.cols());
        const bool has_pose = camera.pose_offset >= 0;
        const int local = k + (has_pose ? 6 : 0);
        Local H_ll = Local::Zero(local, local);
        LocalFrame H_lf = LocalFrame::Zero(local, 6);
        Eigen::Matrix<double, 6, 6> H_ff_o = Eigen::Matrix<double, 6, 6>::Zero();
        LocalVector g_l = LocalVector::Zero(local);
        const Eigen::Matrix3d R_cam_ref = camera.T_cam_ref.rotation();
        Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxCameraParams + 6> J_l(2, local);
        ParamJacobian J_params;
        Eigen::Matrix<double, 2, 3> J_point;
        for (size_t i = 0; i < view.board_points.size(); ++i) {
          if (!inlier[i]) continue;
          const Eigen::Vector2d& b = view.board_points[i];
          const Eigen::Vector3d p_ref = R_ref_board * Eigen::Vector3d(b.x(), b.y(), 0.0) +
                                        T_ref_board[f].translation();
          const Eigen::Vector3d p_cam = R_cam_ref * p_ref + camera.T_cam_ref.translation();
          Eigen::Vector2d pixel;
          if (!project_with_model(camera.model, camera.params.data(), p_cam, &pixel, &J_params,
                                  &J_point)) {
            partial.ok = false;
            return;
          }
          const Eigen::Vector2d r = pixel - view.image_points[i];
          // Coefficient-wise (lazy) products: these matrices are at most 2 x 22, where
          // Eigen's blocked product for dynamic sizes costs more than the arithmetic.
          if (k > 0) J_l.leftCols(k).noalias() = J_params.lazyProduct(camera.basis);
          if (has_pose) {
            J_l.block<2, 3>(0, k) = J_point;
            J_l.block<2, 3>(0, k + 3) = -J_point * skew(p_cam);
          }
          const Eigen::Matrix<double, 2, 3> J_ref = J_point * R_cam_ref;
          Eigen::Matrix<double, 2, 6> J_f;
          J_f.leftCols<3>() = J_ref;
          J_f.rightCols<3>() = -J_ref * skew(p_ref);
          // The upper triangle only (the lower one is copied after the view's points).
          for (int a = 0; a < local; ++a) {
            for (int c = a; c < local; ++c) H_ll(a, c) += J_l(0, a) * J_l(0, c) + J_l(1, a) * J_l(1, c);
          }
          H_lf.noalias() += J_l.transpose().lazyProduct(J_f);
          H_ff_o.noalias() += J_f.transpose() * J_f;
          g_l.noalias() += J_l.transpose().lazyProduct(r);
          g_f.noalias() += J_f.transpose() * r;
          partial.ssr += r.squaredNorm();
        }
        for (int a = 1; a < local; ++a) {
          for (int c = 0; c < a; ++c) H_ll(a, c) = H_ll(c, a);
        }
        // Scatter the local blocks into the camera's and its pose's rows.
        const auto row = [&](int l) { return l < k ? camera.offset + l : camera.pose_offset + (l - k); };
        for (int a = 0; a < local; ++a) {
          H_xf.row(row(a)) += H_lf.row(a);
          partial.b[row(a)] += g_l[a];
          for (int c = 0; c < local; ++c) partial.S(row(a), row(c)) += H_ll(a, c);
        }
        H_ff += H_ff_o;
        if (per_camera) {
          ObservationBlocks blocks;
          blocks.camera = static_cast<size_t>(o.camera);
          for (int a = 0; a < local; ++a) blocks.rows[static_cast<size_t>(a)] = row(a);
          blocks.H_ll = H_ll;
          blocks.H_lf = H_lf;
          blocks.H_ff = H_ff_o;
          observation_blocks.push_back(blocks);
        }
      }
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H_ff);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
        partial.ok = false;
        return;
      }
      H_ff_inv_H_fx = ldlt.solve(H_xf.transpose());
      partial.S.noalias() -= H_xf * H_ff_inv_H_fx;
      partial.b.noalias() -= H_ff_inv_H_fx.transpose() * g_f;
      if (keep_frames) system.frames[f] = {ldlt, H_xf, g_f};
      // E^T H_o E = H_xx - H_xf G - G^T H_fx + G^T H_ff G, G = H_ff^-1 H_fx (this frame's),
      // H_xx and H_xf nonzero only in the observation's local rows.
      for (const ObservationBlocks& blocks : observation_blocks) {
        Eigen::MatrixXd& R = partial.R[blocks.camera];
        const int local = static_cast<int>(blocks.H_ll.rows());
        H_lf_G.noalias() = blocks.H_lf * H_ff_inv_H_fx;  // local x size
        for (int a = 0; a < local; ++a) {
          const int row = blocks.rows[static_cast<size_t>(a)];
          R.row(row) -= H_lf_G.row(a);
          R.col(row) -= H_lf_G.row(a).transpose();
          for (int c = 0; c < local; ++c) R(row, blocks.rows[static_cast<size_t>(c)]) += blocks.H_ll(a, c);
        }
        R.noalias() += H_ff_inv_H_fx.transpose() * (blocks.H_ff * H_ff_inv_H_fx);
        partial.frame_leverage[blocks.camera] += ldlt.solve(blocks.H_ff).trace();
      }
      if (per_camera) {
        std::vector<RigSystem::FrameCamera>& out = system.frame_cameras[f];
        std::vector<Eigen::Matrix<double, 6, 6>> camera_H_ff;
        for (const ObservationBlocks& blocks : observation_blocks) {
          size_t i = 0;
          while (i < out.size() && out[i].camera != blocks.camera) ++i;
          if (i == out.size()) {
            out.push_back({blocks.camera, Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, size)});
            camera_H_ff.push_back(Eigen::Matrix<double, 6, 6>::Zero());
          }
          out[i].M.noalias() -= blocks.H_ff * H_ff_inv_H_fx;
          for (int a = 0; a < static_cast<int>(blocks.H_ll.rows()); ++a) {
            out[i].M.col(blocks.rows[static_cast<size_t>(a)]) += blocks.H_lf.row(a).transpose();
          }
          camera_H_ff[i] += blocks.H_ff;
        }
        const Eigen::Matrix<double, 6, 6> H_ff_inv = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
        system.frame_inverse[f] = H_ff_inv;
        for (size_t i = 0; i < out.size(); ++i) {
          const Eigen::Matrix<double, 6, 6> A = H_ff_inv * camera_H_ff[i];
          for (size_t j = 0; j < out.size(); ++j) {
            partial.frame_pairs(static_cast<Eigen::Index>(out[i].camera),
                                static_cast<Eigen::Index>(out[j].camera)) +=
                (A * H_ff_inv * camera_H_ff[j]).trace();
          }
        }
      }
    }
  });
  system.S.setZero(size, size);
  system.b.setZero(size);
  if (per_camera) {
    system.R.assign(num_cameras, Eigen::MatrixXd::Zero(size, size));
    system.frame_leverage.assign(num_cameras, 0.0);
    system.frame_pairs.setZero(static_cast<Eigen::Index>(num_cameras),
                               static_cast<Eigen::Index>(num_cameras));
  }
  for (const Partial& partial : partials) {
    if (!partial.ok) return system;
    system.S += partial.S;
    system.b += partial.b;
    system.ssr += partial.ssr;
    for (size_t c = 0; c < system.R.size(); ++c) {
      system.R[c] += partial.R[c];
      system.frame_leverage[c] += partial.frame_leverage[c];
    }
    if (per_camera && partial.frame_pairs.size() > 0) system.frame_pairs += partial.frame_pairs;
  }
  system.ok = system.S.allFinite() && system.b.allFinite() && std::isfinite(system.ssr);
  return system;
}

// Each camera's noise variance sigma_c^2 from the residuals of the unweighted fit, unbiased
// when the cameras' noise differs. The residuals are r = (I - P) e, P = J H^-1 J^T, with
// e's covariance sum_d sigma_d^2 D_d (D_d: camera d's rows), so
//   E[SSR_c] = sum_d T_cd sigma_d^2,
//   T_cd = [c = d] (2 N_c - 2 tr(H^-1 H_c)) + tr(H^-1 H_d H^-1 H_c),
// H_c = J_c^T J_c the normal matrix of camera c's residuals in all the unknowns (frames
// too). With the frames eliminated, H^-1 = E S^-1 E^T + F (F the frames' blocks H_ff^-1), and
//   tr(H^-1 H_d H^-1 H_c) = tr(S^-1 R_d S^-1 R_c) + 2 sum_f tr(H_ff^-1 M_c,f S^-1 M_d,f^T)
//                           + sum_f tr(H_ff^-1 H_d,ff H_ff^-1 H_c,ff)
// (rig_system's R_c, M_c,f and frame_pairs). Over d, T_cd adds up to 2 N_c - tr(H^-1 H_c),
// the per-camera shares of the degrees of freedom: equal noise gives SSR_c / dof_c back in
// expectation. False when the system is singular or a variance is not positive.
bool rig_noise_variances(const RigSystem& system, const Eigen::MatrixXd& S_inv,
                         const std::vector<double>& leverage, const std::vector<int>& points,
                         const std::vector<double>& ssr, std::vector<double>* variances) {
  const Eigen::Index C = static_cast<Eigen::Index>(points.size());
  if (system.frame_pairs.rows() != C || system.R.size() != points.size()) return false;
  Eigen::MatrixXd T = system.frame_pairs;
  const Eigen::Index size = S_inv.rows();
  std::vector<Eigen::MatrixXd> S_inv_R(points.size());
  for (Eigen::Index c = 0; c < C; ++c) {
    T(c, c) += 2.0 * points[static_cast<size_t>(c)] - 2.0 * leverage[static_cast<size_t>(c)];
    if (size > 0) S_inv_R[static_cast<size_t>(c)] = S_inv * system.R[static_cast<size_t>(c)];
  }
  if (size > 0) {
    for (Eigen::Index c = 0; c < C; ++c) {
      for (Eigen::Index d = 0; d < C; ++d) {
        // tr(A B) = sum(A .* B^T).
        T(c, d) += S_inv_R[static_cast<size_t>(d)]
                       .cwiseProduct(S_inv_R[static_cast<size_t>(c)].transpose())
                       .sum();
      }
    }
    Eigen::Matrix<double, Eigen::Dynamic, 6> S_inv_Mt;
    for (size_t f = 0; f < system.frame_cameras.size(); ++f) {
      const auto& entries = system.frame_cameras[f];
      for (size_t j = 0; j < entries.size(); ++j) {
        S_inv_Mt.noalias() = S_inv * entries[j].M.transpose();  // size x 6
        for (size_t i = 0; i < entries.size(); ++i) {
          const Eigen::Matrix<double, 6, 6> MSM = entries[i].M * S_inv_Mt;
          T(static_cast<Eigen::Index>(entries[i].camera), static_cast<Eigen::Index>(entries[j].camera)) +=
              2.0 * (system.frame_inverse[f] * MSM).trace();
        }
      }
    }
  }
  Eigen::VectorXd b(C);
  for (Eigen::Index c = 0; c < C; ++c) b[c] = ssr[static_cast<size_t>(c)];
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(T);
  if (!T.allFinite() || !lu.isInvertible()) return false;
  const Eigen::VectorXd x = lu.solve(b);
  for (Eigen::Index c = 0; c < C; ++c) {
    if (!(x[c] > 0.0) || !std::isfinite(x[c])) return false;
  }
  variances->assign(x.data(), x.data() + C);
  return true;
}

// S^-1 after Jacobi scaling, as for one camera (detail::invert_jacobi_scaled); false when S
// is (nearly) singular, with `*weakest` the index of the least determined direction.
bool invert(const Eigen::MatrixXd& S, Eigen::MatrixXd* inverse, int* weakest) {
  Eigen::VectorXd direction;
  if (detail::invert_jacobi_scaled(S, inverse, &direction)) return true;
  if (direction.size() > 0) direction.cwiseAbs().maxCoeff(weakest);
  return false;
}

// Gauss-Newton on the joint problem from a point near its minimum, without Ceres, as
// detail::gauss_newton_polish does for one camera: each step solves the reduced system and
// back-substitutes the frame poses. Stops at the minimum as the tolerances define it (a
// relative step below `parameter_tolerance`, or a predicted decrease of the sum of squares
// below `function_tolerance` of it) and returns true, with `*iterations` the steps taken;
// false if a step fails to lower the cost, the system is singular (Ceres' damped steps are
// the way on from there) or `max_iterations` do not reach the minimum, with every camera,
// pose and frame at the last point evaluated whose cost did not rise (a step that raised
// it, or one not evaluated, undone) and `*iterations` the steps that led there.
bool rig_gauss_newton(const std::vector<std::vector<Observation>>& frame_observations,
                      const RigObservations& rig, int size, const CalibrationOptions& solver,
                      std::vector<CameraState>* cameras, std::vector<SE3>* T_ref_board,
                      int* iterations) {
  // The last point whose cost was evaluated and did not rise: where giving up returns to,
  // so that Ceres goes on from the lowest cost reached, not from the start.
  std::vector<CameraParams> kept_params;
  std::vector<SE3> kept_T_cam_ref;
  std::vector<SE3> kept_T_ref_board;
  int kept_steps = 0;
  const auto keep = [&] {
    kept_params.clear();
    kept_T_cam_ref.clear();
    for (const CameraState& camera : *cameras) {
      kept_params.push_back(camera.params);
      kept_T_cam_ref.push_back(camera.T_cam_ref);
    }
    kept_T_ref_board = *T_ref_board;
  };
  keep();
  const auto give_up = [&] {
    for (size_t c = 0; c < cameras->size(); ++c) {
      (*cameras)[c].params = kept_params[c];
      (*cameras)[c].T_cam_ref = kept_T_cam_ref[c];
    }
    *T_ref_board = kept_T_ref_board;
    *iterations = kept_steps;
    return false;
  };
  double previous_ssr = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < solver.max_iterations; ++iteration) {
    *iterations = iteration;
    RigSystem system = rig_system(*cameras, frame_observations, *T_ref_board, rig, size,
                                  solver.num_threads, true);
    if (!system.ok || !(system.ssr <= previous_ssr * (1.0 + 1e-12))) return give_up();
    keep();  // The cost did not rise: the point to come back to.
    kept_steps = iteration;
    Eigen::MatrixXd inverse;
    int weakest = -1;
    if (!invert(system.S, &inverse, &weakest)) return give_up();
    const Eigen::VectorXd dx = size > 0 ? Eigen::VectorXd(-inverse * system.b) : Eigen::VectorXd();
    // g^T H^-1 g by blocks: the reduced part plus each frame's.
    double predicted_decrease = size > 0 ? -dx.dot(system.b) : 0.0;
    double step_norm = 0.0;
    std::vector<CameraParams> camera_steps(cameras->size());
    for (size_t c = 0; c < cameras->size(); ++c) {
      const CameraState& camera = (*cameras)[c];
      const int k = static_cast<int>(camera.basis.cols());
      camera_steps[c] = k > 0 ? CameraParams(camera.basis * dx.segment(camera.offset, k))
                              : CameraParams(CameraParams::Zero(camera.params.size()));
      step_norm = std::max(
          step_norm, camera_steps[c].cwiseQuotient(camera.params.cwiseAbs().cwiseMax(1.0)).norm());
      if (camera.pose_offset >= 0) {
        step_norm = std::max(step_norm, dx.segment<6>(camera.pose_offset).norm());
      }
    }
    std::vector<Vector6d> frame_steps(T_ref_board->size(), Vector6d::Zero());
    for (size_t f = 0; f < frame_observations.size(); ++f) {
      if (frame_observations[f].empty()) continue;
      const RigFrameBlocks& blocks = system.frames[f];
      frame_steps[f] = -blocks.H_ff.solve(
          size > 0 ? Vector6d(blocks.g_f + blocks.H_xf.transpose() * dx) : blocks.g_f);
      step_norm = std::max(step_norm, frame_steps[f].norm());
      predicted_decrease += blocks.g_f.dot(blocks.H_ff.solve(blocks.g_f));
    }
    if (!std::isfinite(step_norm) || !std::isfinite(predicted_decrease)) return give_up();
    if (step_norm < solver.parameter_tolerance) return true;  // At the minimum, to the tolerance.
    for (size_t c = 0; c < cameras->size(); ++c) {
      CameraState& camera = (*cameras)[c];
      camera.params += camera_steps[c];
      if (camera.pose_offset >= 0) {
        camera.T_cam_ref = SE3::exp(dx.segment<6>(camera.pose_offset)) * camera.T_cam_ref;
      }
    }
    for (size_t f = 0; f < frame_observations.size(); ++f) {
      if (!frame_observations[f].empty()) (*T_ref_board)[f] = SE3::exp(frame_steps[f]) * (*T_ref_board)[f];
    }
    *iterations = iteration + 1;
    if (predicted_decrease <= solver.function_tolerance * system.ssr) return true;
    previous_ssr = system.ssr;
  }
  return give_up();
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : (i + 1 == names.size() ? " and " : ", ")) + names[i];
  }
  return out;
}

RigResult calibrate_rig_in_board_units(RigObservations rig, const RigOptions& options) {
  const auto start = Clock::now();
  RigResult result;
  const size_t num_cameras = rig.cameras.size();
  const size_t num_frames = rig.frame_names.size();
  result.cameras.resize(num_cameras);
  result.frames.resize(num_frames);
  for (size_t f = 0; f < num_frames; ++f) result.frames[f].name = rig.frame_names[f];
  for (size_t c = 0; c < num_cameras; ++c) {
    result.cameras[c].name = rig.cameras[c].name;
    result.cameras[c].frames = rig.cameras[c].frames;
  }

  // --- Input ---
  if (num_cameras == 0) return fail(std::move(result), Status::kInvalidInput, "the rig has no camera", start);
  if (options.cameras.size() != 1 && options.cameras.size() != num_cameras) {
    return fail(std::move(result), Status::kInvalidInput,
                "RigOptions::cameras has " + std::to_string(options.cameras.size()) +
                    " entries for " + std::to_string(num_cameras) + " cameras (give 1 or one each)",
                start);
  }
  std::set<std::string> names;
  for (size_t c = 0; c < num_cameras; ++c) {
    const RigCameraObservations& camera = rig.cameras[c];
    if (!names.insert(camera.name).second) {
      return fail(std::move(result), Status::kInvalidInput,
                  "camera '" + camera.name + "' is given twice", start);
    }
    if (camera.frames.size() != camera.views.size()) {
      return fail(std::move(result), Status::kInvalidInput,
                  "camera " + camera.name + " has " + std::to_string(camera.views.size()) +
                      " views but " + std::to_string(camera.frames.size()) + " frame indices",
                  start);
    }
    std::vector<int> seen(num_frames, -1);
    for (size_t k = 0; k < camera.frames.size(); ++k) {
      const int f = camera.frames[k];
      if (f < 0 || static_cast<size_t>(f) >= num_frames) {
        return fail(std::move(result), Status::kInvalidInput,
                    "camera " + camera.name + ": view " + std::to_string(k) + " has frame " +
                        std::to_string(f) + ", outside the " + std::to_string(num_frames) +
                        " frames",
                    start);
      }
      if (seen[static_cast<size_t>(f)] >= 0) {
        return fail(std::move(result), Status::kInvalidInput,
                    "camera " + camera.name + " has two views of frame " + rig.frame_names[static_cast<size_t>(f)] +
                        " (views " + std::to_string(seen[static_cast<size_t>(f)]) + " and " +
                        std::to_string(k) + ")",
                    start);
      }
      seen[static_cast<size_t>(f)] = static_cast<int>(k);
    }
  }
  const CalibrationOptions& solver = options.cameras[0];

  // --- Each camera alone ---
  std::vector<CameraState> cameras(num_cameras);
  for (size_t c = 0; c < num_cameras; ++c) {
    CalibrationOptions camera_options = options.cameras[options.cameras.size() == 1 ? 0 : c];
    if (options.fix_intrinsics) {
      if (!camera_options.initial_guess) {
        return fail(std::move(result), Status::kInvalidInput,
                    "fix_intrinsics needs an initial guess of every camera; camera " +
                        rig.cameras[c].name + " has none",
                    start);
      }
      camera_options.fix_focal_length = camera_options.fix_principal_point = true;
      camera_options.fix_aspect_ratio = camera_options.estimate_skew = false;
      camera_options.coefficients = std::vector<std::string>{};
    }
    CameraState& state = cameras[c];
    state.alone = calibrate(rig.cameras[c].views, camera_options);
    RigCameraResult& out = result.cameras[c];
    out.calibration = state.alone;
    // The solo run's noise and mean-pcam block are not the rig's (and were computed on the
    // board points divided by the rig's unit): none until the joint solve sets the noise.
    out.calibration.camera_frame_covariance.resize(0, 0);
    out.calibration.pixel_noise_px = 0.0;
    // The diagnostics (src/pipeline/diagnostics.cc) ran on the camera alone, before the
    // joint solve moved its parameters: their numbers are the solo run's, and say so.
    for (std::string& w : out.calibration.warnings) w = "calibrated alone: " + w;
    for (const std::string& w : out.calibration.warnings) {
      result.warnings.push_back("camera " + rig.cameras[c].name + ", " + w);
    }
    if (!state.alone.ok()) {
      return fail(std::move(result), state.alone.status,
                  "camera " + rig.cameras[c].name + ": " + state.alone.message, start);
    }
    state.model = state.alone.camera.model();
    state.params = state.alone.camera.params();
    const int n = state.alone.camera.num_params();
    std::vector<int> coefficients;
    for (int i = kNumCommonParams; i < n; ++i) {
      if (state.alone.estimated[static_cast<size_t>(i)]) coefficients.push_back(i);
    }
    std::array<bool, kMaxCameraParams> estimated{};
    state.basis = detail::free_parameter_basis(camera_options, n, coefficients,
                                               state.params[kFx] / state.params[kFy], &estimated);
    const std::vector<View>& views = rig.cameras[c].views;
    state.inlier.resize(views.size());
    for (size_t k = 0; k < views.size(); ++k) {
      state.inlier[k].assign(views[k].board_points.size(), 1);
      for (int i : state.alone.views[k].outlier_indices) state.inlier[k][static_cast<size_t>(i)] = 0;
    }
  }

  // --- The frames each camera saw (with a view calibrate() used) ---
  std::vector<std::vector<Observation>> frame_observations(num_frames);
  for (size_t c = 0; c < num_cameras; ++c) {
    for (size_t k = 0; k < rig.cameras[c].views.size(); ++k) {
      if (!cameras[c].alone.views[k].used) continue;
      frame_observations[static_cast<size_t>(rig.cameras[c].frames[k])].push_back(
          {static_cast<int>(c), rig.cameras[c].frames[k], static_cast<int>(k)});
    }
  }
  // Lookup: view of camera c in frame f (-1: none used).
  std::vector<std::vector<int>> view_of(num_cameras, std::vector<int>(num_frames, -1));
  for (const auto& list : frame_observations) {
    for (const Observation& o : list) view_of[static_cast<size_t>(o.camera)][static_cast<size_t>(o.frame)] = o.view;
  }

  // --- Camera poses: breadth-first from the reference over shared frames ---
  std::vector<char> placed;
  const auto place_cameras = [&] {
    placed.assign(num_cameras, 0);
    placed[0] = 1;
    cameras[0].T_cam_ref = SE3();
    std::deque<size_t> queue = {0};
    while (!queue.empty()) {
      const size_t p = queue.front();
      queue.pop_front();
      for (size_t c = 0; c < num_cameras; ++c) {
        if (placed[c]) continue;
        // Every frame camera c shares with a placed camera: T_c_ref = T_c_board T_p_board^-1 T_p_ref.
        std::vector<SE3> samples;
        bool shares_with_p = false;
        for (size_t f = 0; f < num_frames; ++f) {
          const int vc = view_of[c][f];
          if (vc < 0) continue;
          for (size_t q = 0; q < num_cameras; ++q) {
            const int vq = view_of[q][f];
            if (!placed[q] || vq < 0) continue;
            if (q == p) shares_with_p = true;
            samples.push_back(cameras[c].alone.views[static_cast<size_t>(vc)].T_cam_board *
                              cameras[q].alone.views[static_cast<size_t>(vq)].T_cam_board.inverse() *
                              cameras[q].T_cam_ref);
          }
        }
        if (!shares_with_p) continue;
        cameras[c].T_cam_ref = robust_average(samples);
        placed[c] = 1;
        queue.push_back(c);
      }
    }
    std::vector<std::string> cut_off, connected;
    for (size_t c = 0; c < num_cameras; ++c) {
      (placed[c] ? connected : cut_off).push_back(rig.cameras[c].name);
    }
    if (cut_off.empty()) return std::string();
    return std::string(cut_off.size() == 1 ? "camera " : "cameras ") + join(cut_off) +
           (cut_off.size() == 1 ? " shares" : " share") +
           " no used frame, directly or through other cameras, with " + join(connected) +
           ": the cameras are not connected through mutual observations; take frames "
           "in which both see the whole board";
  };
  std::string disconnected = place_cameras();
  if (!disconnected.empty()) {
    return fail(std::move(result), Status::kDisconnectedCameras, disconnected, start);
  }

  // --- Corner numbering consistent across the cameras of each frame ---
  // A board that looks the same turned 180 degrees about its centre (a chessboard whose
  // inner-corner counts are both even or both odd) may be numbered from opposite ends by
  // two cameras. Each camera's solo pose of the board, carried into the reference camera,
  // should agree with the other cameras' in the same frame; where one does not, the turned
  // numbering is tried (only when the board points map onto themselves under the turn) and
  // kept if it agrees, else that camera's view of the frame is dropped.
  bool repaired_or_dropped = false;
  for (size_t f = 0; f < num_frames; ++f) {
    std::vector<Observation>& list = frame_observations[f];
    if (list.size() < 2) continue;
    std::vector<SE3> board_in_ref(list.size());
    for (size_t a = 0; a < list.size(); ++a) {
      const CameraState& camera = cameras[static_cast<size_t>(list[a].camera)];
      board_in_ref[a] = camera.T_cam_ref.inverse() *
                        camera.alone.views[static_cast<size_t>(list[a].view)].T_cam_board;
    }
    // The anchor: the camera agreeing with the most others (ties: the earliest camera).
    std::vector<int> agreements(list.size(), 0);
    for (size_t a = 0; a < list.size(); ++a) {
      for (size_t b = 0; b < list.size(); ++b) {
        if (a != b && poses_agree(board_in_ref[a], board_in_ref[b])) ++agreements[a];
      }
    }
    const size_t anchor = static_cast<size_t>(
        std::max_element(agreements.begin(), agreements.end()) - agreements.begin());
    std::vector<Observation> kept;
    for (size_t a = 0; a < list.size(); ++a) {
      if (a == anchor || poses_agree(board_in_ref[a], board_in_ref[anchor])) {
        kept.push_back(list[a]);
        continue;
      }
      const size_t c = static_cast<size_t>(list[a].camera);
      const size_t k = static_cast<size_t>(list[a].view);
      View& view = rig.cameras[c].views[k];
      const std::string where = "camera " + rig.cameras[c].name + ", frame " + rig.frame_names[f];
      repaired_or_dropped = true;
      SE3 turn;
      std::vector<int> permutation;
      if (turned_numbering(view.board_points, &permutation, &turn) &&
          poses_agree(board_in_ref[a] * turn, board_in_ref[anchor])) {
        const View original = view;
        std::vector<char>& inlier = cameras[c].inlier[k];
        const std::vector<char> original_inlier = inlier;
        for (size_t i = 0; i < permutation.size(); ++i) {
          const size_t from = static_cast<size_t>(permutation[i]);
          view.image_points[i] = original.image_points[from];
          inlier[i] = original_inlier[from];
        }
        cameras[c].alone.views[k].T_cam_board = cameras[c].alone.views[k].T_cam_board * turn;
        result.warnings.push_back(where + ": the corners were numbered from the other end of the "
                                  "board than the other cameras'; renumbered (board turned 180 "
                                  "degrees)");
        kept.push_back(list[a]);
        continue;
      }
      ViewResult& vr = result.cameras[c].calibration.views[k];
      vr.used = false;
      vr.problem = "its board pose disagrees with the other cameras' in the same frame; dropped";
      cameras[c].alone.views[k].used = false;
      result.warnings.push_back(where + ": the board pose disagrees with the other cameras' in "
                                "this frame (a mis-detected or mis-numbered board); view dropped");
    }
    list = kept;
  }
  if (repaired_or_dropped) {
    for (auto& row : view_of) std::fill(row.begin(), row.end(), -1);
    for (const auto& list : frame_observations) {
      for (const Observation& o : list) view_of[static_cast<size_t>(o.camera)][static_cast<size_t>(o.frame)] = o.view;
    }
    disconnected = place_cameras();
    if (!disconnected.empty()) {
      return fail(std::move(result), Status::kDisconnectedCameras, disconnected, start);
    }
  }

  // --- Frame poses from the first camera that saw each ---
  std::vector<SE3> T_ref_board(num_frames);
  std::vector<double> frame_blocks(7 * num_frames, 0.0);
  for (size_t f = 0; f < num_frames; ++f) {
    if (frame_observations[f].empty()) continue;
    const Observation& o = frame_observations[f].front();
    const CameraState& camera = cameras[static_cast<size_t>(o.camera)];
    T_ref_board[f] = camera.T_cam_ref.inverse() * camera.alone.views[static_cast<size_t>(o.view)].T_cam_board;
  }

  // --- The joint problem ---
  int size = 0;
  for (CameraState& camera : cameras) {
    camera.offset = size;
    size += static_cast<int>(camera.basis.cols());
  }
  for (size_t c = 1; c < num_cameras; ++c) {
    cameras[c].pose_offset = size;
    size += 6;
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  SE3Manifold se3_manifold;
  std::vector<std::unique_ptr<LinearSubspaceManifold>> subspaces(num_cameras);
  std::vector<CameraParams> camera_blocks(num_cameras);
  std::vector<std::array<double, 7>> pose_blocks(num_cameras);
  std::deque<ViewReprojectionCost> reference_costs;
  std::deque<RigViewCost> rig_costs;
  struct Block {
    Observation o;
    std::vector<double>* sqrt_weights;
    bool dropped = false;  // Mostly outliers in the joint solve: weights 0, not judged again.
  };
  std::vector<Block> blocks;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t c = 0; c < num_cameras; ++c) {
    camera_blocks[c] = cameras[c].params;
    cameras[c].T_cam_ref.to_parameters(pose_blocks[c].data());
  }
  for (size_t f = 0; f < num_frames; ++f) {
    if (frame_observations[f].empty()) continue;
    double* frame_block = &frame_blocks[7 * f];
    T_ref_board[f].to_parameters(frame_block);
    for (const Observation& o : frame_observations[f]) {
      const size_t c = static_cast<size_t>(o.camera);
      const View& view = rig.cameras[c].views[static_cast<size_t>(o.view)];
      std::vector<double>* weights = nullptr;
      if (c == 0) {
        reference_costs.emplace_back(cameras[c].model, view.board_points, view.image_points);
        problem.AddResidualBlock(&reference_costs.back(), nullptr, camera_blocks[c].data(),
                                 frame_block);
        weights = &reference_costs.back().sqrt_weights();
      } else {
        rig_costs.emplace_back(cameras[c].model, view.board_points, view.image_points);
        problem.AddResidualBlock(&rig_costs.back(), nullptr, camera_blocks[c].data(),
                                 pose_blocks[c].data(), frame_block);
        weights = &rig_costs.back().sqrt_weights();
      }
      const std::vector<char>& inlier = cameras[c].inlier[static_cast<size_t>(o.view)];
      for (size_t i = 0; i < inlier.size(); ++i) (*weights)[i] = inlier[i] ? 1.0 : 0.0;
      blocks.push_back({o, weights, false});
    }
    problem.SetManifold(frame_block, &se3_manifold);
    ordering->AddElementToGroup(frame_block, 0);
  }
  for (size_t c = 0; c < num_cameras; ++c) {
    double* block = camera_blocks[c].data();
    const int n = static_cast<int>(camera_blocks[c].size());
    const int k = static_cast<int>(cameras[c].basis.cols());
    if (k == 0) {
      problem.SetParameterBlockConstant(block);
    } else if (k < n) {
      subspaces[c] = std::make_unique<LinearSubspaceManifold>(cameras[c].basis);
      problem.SetManifold(block, subspaces[c].get());
    }
    ordering->AddElementToGroup(block, 1);
    if (c > 0) {
      problem.SetManifold(pose_blocks[c].data(), &se3_manifold);
      ordering->AddElementToGroup(pose_blocks[c].data(), 1);
    }
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_ordering = ordering;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;  // Reduced system: cameras + poses.
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.max_num_iterations = solver.max_iterations;
  solver_options.initial_trust_region_radius = 1e8;
  solver_options.num_threads = std::max(1, solver.num_threads);
  solver_options.logging_type = ceres::SILENT;
  solver_options.function_tolerance = solver.function_tolerance;
  solver_options.gradient_tolerance = solver.gradient_tolerance;
  solver_options.parameter_tolerance = solver.parameter_tolerance;
  const auto read_back = [&] {
    for (size_t c = 0; c < num_cameras; ++c) {
      cameras[c].params = camera_blocks[c];
      if (c > 0) cameras[c].T_cam_ref = SE3::from_parameters(pose_blocks[c].data());
    }
    for (size_t f = 0; f < num_frames; ++f) {
      if (!frame_observations[f].empty()) T_ref_board[f] = SE3::from_parameters(&frame_blocks[7 * f]);
    }
  };
  const auto load_blocks = [&] {
    for (size_t c = 0; c < num_cameras; ++c) {
      camera_blocks[c] = cameras[c].params;
      cameras[c].T_cam_ref.to_parameters(pose_blocks[c].data());
    }
    for (size_t f = 0; f < num_frames; ++f) {
      if (!frame_observations[f].empty()) T_ref_board[f].to_parameters(&frame_blocks[7 * f]);
    }
  };
  // The joint least-squares fit on the current inliers. The start (each camera alone, the
  // poses averaged) is next to the minimum: Gauss-Newton on the reduced system reaches it
  // in a few steps, each one pass over the frames.
  // Ceres (Levenberg-Marquardt, damped) where Gauss-Newton fails (a step that does not lower
  // the cost, or a singular system such as a ds camera at xi = 0), from the last point whose
  // cost did not rise (its steps counted in the iterations).
  std::string solver_message;
  const auto solve = [&] {
    int gauss_newton_iterations = 0;
    if (rig_gauss_newton(frame_observations, rig, size, solver, &cameras, &T_ref_board,
                         &gauss_newton_iterations)) {
      result.iterations += gauss_newton_iterations;
      result.converged = true;
      solver_message = "Gauss-Newton on the reduced system: converged in " +
                       std::to_string(gauss_newton_iterations) + " steps";
      return;
    }
    result.iterations += gauss_newton_iterations;
    load_blocks();
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    read_back();
    result.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    result.converged = summary.termination_type == ceres::CONVERGENCE;
    solver_message = summary.message;
  };
  solve();

  // --- Outliers, per camera: each camera's own robust sigma, to a fixed point ---
  std::vector<Eigen::Vector2d> residuals;
  bool settled = !solver.reject_outliers;
  for (int round = 0; solver.reject_outliers && round < detail::kMaxRejectionRounds; ++round) {
    std::vector<std::vector<double>> norms(num_cameras);
    for (const Block& block : blocks) {
      if (block.dropped) continue;
      const size_t c = static_cast<size_t>(block.o.camera);
      view_residuals(cameras[c], T_ref_board[static_cast<size_t>(block.o.frame)],
                     rig.cameras[c].views[static_cast<size_t>(block.o.view)], &residuals);
      const std::vector<char>& inlier = cameras[c].inlier[static_cast<size_t>(block.o.view)];
      for (size_t i = 0; i < residuals.size(); ++i) {
        if (inlier[i]) norms[c].push_back(residuals[i].norm());
      }
    }
    std::vector<double> threshold(num_cameras, 0.0);
    for (size_t c = 0; c < num_cameras; ++c) {
      const double sigma = std::max(detail::robust_sigma_of_norms(&norms[c]), detail::kMinRobustSigmaPx);
      threshold[c] = options.cameras[options.cameras.size() == 1 ? 0 : c].outlier_threshold * sigma;
    }
    bool changed = false;
    for (Block& block : blocks) {
      if (block.dropped) continue;
      const size_t c = static_cast<size_t>(block.o.camera);
      view_residuals(cameras[c], T_ref_board[static_cast<size_t>(block.o.frame)],
                     rig.cameras[c].views[static_cast<size_t>(block.o.view)], &residuals);
      std::vector<char>& inlier = cameras[c].inlier[static_cast<size_t>(block.o.view)];
      int outliers = 0;
      for (size_t i = 0; i < residuals.size(); ++i) {
        const char in = residuals[i].norm() <= threshold[c] ? 1 : 0;
        if (in != inlier[i]) changed = true;
        inlier[i] = in;
        if (!in) ++outliers;
        (*block.sqrt_weights)[i] = in ? 1.0 : 0.0;
      }
      // As calibrate() does: a view that is mostly outliers is dropped.
      const double max_fraction = options.cameras[options.cameras.size() == 1 ? 0 : c].max_outlier_fraction;
      const int inliers = static_cast<int>(residuals.size()) - outliers;
      if (outliers > max_fraction * static_cast<double>(residuals.size()) || inliers < 4) {
        block.dropped = true;
        changed = true;
        std::fill(block.sqrt_weights->begin(), block.sqrt_weights->end(), 0.0);
        const size_t f = static_cast<size_t>(block.o.frame);
        ViewResult& vr = result.cameras[c].calibration.views[static_cast<size_t>(block.o.view)];
        vr.used = false;
        vr.num_outliers = outliers;
        vr.problem = std::to_string(outliers) + " of its " + std::to_string(residuals.size()) +
                     " points are outliers in the joint solve (residual above " +
                     format_number(threshold[c]) + " px); dropped";
        result.warnings.push_back("camera " + rig.cameras[c].name + ", frame " +
                                  rig.frame_names[f] + " dropped: " + vr.problem);
        std::vector<Observation>& list = frame_observations[f];
        list.erase(std::remove_if(list.begin(), list.end(),
                                  [&](const Observation& o) { return o.camera == block.o.camera; }),
                   list.end());
      }
    }
    if (!changed) {
      settled = true;
      break;
    }
    solve();
  }
  if (!settled) {
    result.warnings.push_back("outlier rejection in the joint solve did not settle in " +
                              std::to_string(detail::kMaxRejectionRounds) + " rounds");
  }

  // --- Residuals per camera, view and frame ---
  double ssr = 0.0;
  std::vector<double> camera_ssr(num_cameras, 0.0), frame_ssr(num_frames, 0.0);
  std::vector<int> camera_points(num_cameras, 0), frame_points(num_frames, 0);
  for (size_t c = 0; c < num_cameras; ++c) {
    CalibrationResult& calibration = result.cameras[c].calibration;
    calibration.camera = Camera(cameras[c].model, cameras[c].params, calibration.camera.image_width(),
                                calibration.camera.image_height());
    calibration.num_points = calibration.num_outliers = 0;
    double all_ssr = 0.0;
    int all_points = 0;
    for (size_t k = 0; k < rig.cameras[c].views.size(); ++k) {
      ViewResult& vr = calibration.views[k];
      if (!vr.used) continue;  // Its points are in no count (calibrate.h).
      const size_t f = static_cast<size_t>(rig.cameras[c].frames[k]);
      vr.T_cam_board = cameras[c].T_cam_ref * T_ref_board[f];
      view_residuals(cameras[c], T_ref_board[f], rig.cameras[c].views[k], &vr.residuals);
      const std::vector<char>& inlier = cameras[c].inlier[k];
      double view_sum = 0.0, view_all = 0.0;
      int inliers = 0;
      vr.outlier_indices.clear();
      for (size_t i = 0; i < inlier.size(); ++i) {
        const double r2 = vr.residuals[i].squaredNorm();
        view_all += r2;
        if (inlier[i]) {
          view_sum += r2;
          ++inliers;
        } else {
          vr.outlier_indices.push_back(static_cast<int>(i));
        }
      }
      vr.num_outliers = static_cast<int>(inlier.size()) - inliers;
      vr.rms_px = std::sqrt(view_sum / std::max(1, inliers));
      vr.rms_all_px = std::sqrt(view_all / std::max<size_t>(1, inlier.size()));
      camera_ssr[c] += view_sum;
      camera_points[c] += inliers;
      frame_ssr[f] += view_sum;
      frame_points[f] += inliers;
      all_ssr += view_all;
      all_points += static_cast<int>(inlier.size());
      calibration.num_outliers += vr.num_outliers;
    }
    calibration.num_points = camera_points[c];
    calibration.num_points_all = calibration.num_points + calibration.num_outliers;
    calibration.num_used_views = static_cast<int>(
        std::count_if(calibration.views.begin(), calibration.views.end(),
                      [](const ViewResult& v) { return v.used; }));
    calibration.rms_px = std::sqrt(camera_ssr[c] / std::max(1, camera_points[c]));
    calibration.rms_all_px = std::sqrt(all_ssr / std::max(1, all_points));
    calibration.stages.push_back({"rig", calibration.rms_px});
    calibration.iterations = result.iterations;
    calibration.converged = result.converged;
    calibration.solver_message = solver_message;
    result.cameras[c].rms_px = calibration.rms_px;
    result.cameras[c].T_cam_ref = cameras[c].T_cam_ref;
    ssr += camera_ssr[c];
    result.num_points += camera_points[c];
  }
  int used_frames = 0;
  for (size_t f = 0; f < num_frames; ++f) {
    RigFrameResult& frame = result.frames[f];
    frame.num_cameras = static_cast<int>(frame_observations[f].size());
    frame.used = frame.num_cameras > 0;
    if (!frame.used) continue;
    ++used_frames;
    frame.T_ref_board = T_ref_board[f];
    frame.rms_px = std::sqrt(frame_ssr[f] / std::max(1, frame_points[f]));
  }
  result.rms_px = std::sqrt(ssr / std::max(1, result.num_points));
  // A camera that fits much worse jointly than alone: the rig does not explain its views
  // (a view of the wrong frame, a moved board, a camera that moved between frames).
  for (size_t c = 0; c < num_cameras; ++c) {
    const double joint = result.cameras[c].rms_px, alone = cameras[c].alone.rms_px;
    if (joint > kJointRmsRatio * alone && joint > alone + kJointRmsExcessPx) {
      result.warnings.push_back("WARNING: camera " + rig.cameras[c].name + " fits the rig much worse "
                                "than alone (RMS " + format_number(joint) + " px jointly, " +
                                format_number(alone) + " px alone): the rig does not explain its "
                                "views; check that the frames are matched and the rig did not move");
    }
  }
  if (!std::isfinite(result.rms_px)) {
    return fail(std::move(result), Status::kNoConvergence,
                "the joint solve diverged (a point left a camera's valid region)", start);
  }
  if (!result.converged) {
    return fail(std::move(result), Status::kNoConvergence,
                "the joint solve did not converge in " + std::to_string(result.iterations) +
                    " iterations (" + solver_message + ")",
                start);
  }

  // --- Covariance, the frame poses eliminated, each camera with its own pixel noise ---
  result.num_free_parameters = size + 6 * used_frames;
  const int threads = solver.num_threads;
  RigSystem system =
      rig_system(cameras, frame_observations, T_ref_board, rig, size, threads, false, true);
  Eigen::MatrixXd inverse;
  int weakest = -1;
  bool inverted = system.ok && invert(system.S, &inverse, &weakest);
  if (!inverted) {
    // As calibrate() does: a camera whose minimum is on its model's first-order null value
    // of a coefficient (ds: xi = 0) leaves S singular whatever the views; the covariance is
    // then the one with that coefficient held, its standard deviation 0, said in a warning.
    std::vector<std::string> held_names;
    std::vector<CameraState> held = cameras;
    for (size_t c = 0; c < num_cameras; ++c) {
      const ModelInfo& info = model_info(cameras[c].model);
      const int null = info.first_order_null_coefficient;
      const Eigen::MatrixXd& basis = cameras[c].basis;
      if (null < 0 || null >= basis.rows() ||
          std::abs(cameras[c].params[null] - info.first_order_null_value) >= 1e-3) {
        continue;
      }
      std::vector<int> kept;
      for (int column = 0; column < basis.cols(); ++column) {
        if (basis(null, column) == 0.0) kept.push_back(column);
      }
      if (kept.size() == static_cast<size_t>(basis.cols())) continue;
      Eigen::MatrixXd reduced(basis.rows(), static_cast<int>(kept.size()));
      for (size_t column = 0; column < kept.size(); ++column) {
        reduced.col(static_cast<int>(column)) = basis.col(kept[column]);
      }
      held[c].basis = reduced;
      held_names.push_back("camera " + rig.cameras[c].name + ": " +
                           info.param_names[static_cast<size_t>(null)] + " ended at " +
                           format_number(cameras[c].params[null]) + ": " + info.first_order_null_note);
    }
    if (!held_names.empty()) {
      int held_size = 0;
      for (CameraState& camera : held) {
        camera.offset = held_size;
        held_size += static_cast<int>(camera.basis.cols());
      }
      for (size_t c = 1; c < num_cameras; ++c) {
        held[c].pose_offset = held_size;
        held_size += 6;
      }
      RigSystem held_system =
          rig_system(held, frame_observations, T_ref_board, rig, held_size, threads, false, true);
      int held_weakest = -1;
      if (held_system.ok && invert(held_system.S, &inverse, &held_weakest)) {
        inverted = true;
        system = std::move(held_system);
        result.num_free_parameters = held_size + 6 * used_frames;  // J's rank (calibrate())
        for (size_t c = 0; c < num_cameras; ++c) {
          cameras[c].basis = held[c].basis;
          cameras[c].offset = held[c].offset;
          cameras[c].pose_offset = held[c].pose_offset;
        }
        for (const std::string& name : held_names) {
          result.warnings.push_back(name + ", so the data do not determine it to first order "
                                    "(the projection is determined: the same minimum); its "
                                    "standard deviation is reported as 0 and the others' are "
                                    "those with it held");
        }
      }
    }
  }
  if (!inverted) {
    std::string what = "the data do not determine the rig";
    for (size_t c = 0; c < num_cameras && weakest >= 0; ++c) {
      const int k = static_cast<int>(cameras[c].basis.cols());
      if (weakest >= cameras[c].offset && weakest < cameras[c].offset + k) {
        what += " (camera " + rig.cameras[c].name + "'s parameters are least determined)";
      } else if (cameras[c].pose_offset >= 0 && weakest >= cameras[c].pose_offset &&
                 weakest < cameras[c].pose_offset + 6) {
        what += " (the pose of camera " + rig.cameras[c].name + " is least determined)";
      }
    }
    return fail(std::move(result), Status::kDegenerateViews,
                what + ": show the board to the cameras together from more directions", start);
  }
  const int dof = 2 * result.num_points - result.num_free_parameters;
  if (dof <= 0) {
    result.warnings.push_back("no redundancy (2 x points <= free parameters): standard "
                              "deviations cannot be estimated and are reported as 0");
  }
  // The cameras' pixel noise differs (other sensors, lenses, detections): each camera's
  // sigma_c^2 from the expected SSRs (rig_noise_variances(); first SSR_c / dof_c, exact
  // for equal noise), dof_c = 2 N_c - tr(H^-1 H_c) its share
  // of the degrees of freedom (the leverage of its residuals; the shares add up to 2N - p,
  // and with equal sigmas this is the pooled SSR / (2N - p)). With the frames eliminated,
  // tr(H^-1 H_c) = tr(S^-1 R_c) + sum_f tr(H_ff^-1 H_c,ff) (rig_system). The fit is
  // unweighted least squares, as cv::stereoCalibrate's, so its covariance under per-camera
  // noise is the sandwich S^-1 (sum_c sigma_c^2 R_c) S^-1 (= sigma^2 S^-1 for equal sigmas).
  // A camera with no redundancy of its own (dof_c <= 0) falls back to the pooled sigma.
  const double sigma2 = dof > 0 ? ssr / dof : 0.0;
  // The system's size: `size`, or less with a coefficient held above.
  const int covariance_size = static_cast<int>(system.S.rows());
  std::vector<double> camera_sigma2(num_cameras, sigma2);
  if (dof > 0) {
    bool own = true;
    std::vector<double> leverage(num_cameras, 0.0);
    for (size_t c = 0; c < num_cameras && own; ++c) {
      leverage[c] =
          (covariance_size > 0 ? inverse.cwiseProduct(system.R[c].transpose()).sum() : 0.0) +
          system.frame_leverage[c];
      const double camera_dof = 2.0 * camera_points[c] - leverage[c];
      own = camera_dof > 0.0 && std::isfinite(camera_dof);
      if (own) camera_sigma2[c] = camera_ssr[c] / camera_dof;
    }
    if (!own) std::fill(camera_sigma2.begin(), camera_sigma2.end(), sigma2);
    // SSR_c / dof_c is unbiased only when the noise is the same in every camera: the fit is
    // unweighted, so a noisier camera's errors pull the shared parameters (frame poses,
    // T_cam_ref) and leave residuals in the others. The unbiased estimate solves
    // E[SSR_c] = sum_d T_cd sigma_d^2 (rig_noise_variances()); it is taken when every
    // variance comes out positive (else the per-camera shares above stand).
    if (own && num_cameras > 1) {
      std::vector<double> solved;
      if (rig_noise_variances(system, inverse, leverage, camera_points, camera_ssr, &solved)) {
        camera_sigma2 = solved;
      }
    }
  }
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(covariance_size, covariance_size);
  if (covariance_size > 0) {
    Eigen::MatrixXd noise = Eigen::MatrixXd::Zero(covariance_size, covariance_size);
    for (size_t c = 0; c < num_cameras; ++c) noise += camera_sigma2[c] * system.R[c];
    covariance = inverse * noise * inverse;
    covariance = 0.5 * (covariance + covariance.transpose()).eval();
  }
  for (size_t c = 0; c < num_cameras; ++c) {
    CalibrationResult& calibration = result.cameras[c].calibration;
    const int n = calibration.camera.num_params();
    const int k = static_cast<int>(cameras[c].basis.cols());
    calibration.covariance.setZero(n, n);
    if (k > 0) {
      calibration.covariance = cameras[c].basis *
                               covariance.block(cameras[c].offset, cameras[c].offset, k, k) *
                               cameras[c].basis.transpose();
    }
    calibration.std_dev = calibration.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    calibration.num_free_parameters = result.num_free_parameters;
    calibration.pixel_noise_px = std::sqrt(camera_sigma2[c]);
    if (cameras[c].pose_offset < 0) continue;
    // [rho; phi] (left perturbation) to [phi; dt]: dt = rho - [t]_x phi.
    const Eigen::Matrix<double, 6, 6> C_tangent =
        covariance.block<6, 6>(cameras[c].pose_offset, cameras[c].pose_offset);
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
    J.block<3, 3>(0, 3).setIdentity();
    J.block<3, 3>(3, 0).setIdentity();
    J.block<3, 3>(3, 3) = -skew(cameras[c].T_cam_ref.translation());
    RigCameraResult& out = result.cameras[c];
    out.T_cam_ref_covariance = J * C_tangent * J.transpose();
    const Vector6d sd = out.T_cam_ref_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    out.T_cam_ref_std_dev << sd.head<3>() * (180.0 / M_PI), sd.tail<3>();
  }

  result.status = Status::kSuccess;
  result.message = "calibrated " + std::to_string(num_cameras) + " cameras from " +
                   std::to_string(used_frames) + " frames and " +
                   std::to_string(result.num_points) + " points, RMS " +
                   format_number(result.rms_px) + " px per point";
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

RigResult calibrate_rig(const RigObservations& rig, const RigOptions& options) {
  const auto start = Clock::now();
  // A rig of one camera is calibrate(), bit for bit.
  if (rig.cameras.size() == 1 && !options.fix_intrinsics && options.cameras.size() == 1 &&
      rig.cameras[0].frames.size() == rig.cameras[0].views.size()) {
    RigResult result;
    RigCameraResult camera;
    camera.name = rig.cameras[0].name;
    camera.frames = rig.cameras[0].frames;
    camera.calibration = calibrate(rig.cameras[0].views, options.cameras[0]);
    camera.rms_px = camera.calibration.rms_px;
    result.status = camera.calibration.status;
    result.message = camera.calibration.message;
    result.warnings = camera.calibration.warnings;
    result.rms_px = camera.calibration.rms_px;
    result.num_points = camera.calibration.num_points;
    result.num_free_parameters = camera.calibration.num_free_parameters;
    result.iterations = camera.calibration.iterations;
    result.converged = camera.calibration.converged;
    result.frames.resize(rig.frame_names.size());
    for (size_t f = 0; f < rig.frame_names.size(); ++f) result.frames[f].name = rig.frame_names[f];
    for (size_t k = 0; k < rig.cameras[0].frames.size(); ++k) {
      const int f = rig.cameras[0].frames[k];
      const ViewResult& vr = camera.calibration.views[k];
      if (f < 0 || static_cast<size_t>(f) >= result.frames.size() || !vr.used) continue;
      result.frames[static_cast<size_t>(f)] = {rig.frame_names[static_cast<size_t>(f)], true,
                                               vr.T_cam_board, 1, vr.rms_px};
    }
    result.cameras.push_back(std::move(camera));
    result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }
  const double unit = board_unit(rig);
  if (unit == 1.0) return calibrate_rig_in_board_units(rig, options);
  RigObservations scaled = rig;
  for (RigCameraObservations& camera : scaled.cameras) {
    for (View& view : camera.views) {
      for (Eigen::Vector2d& b : view.board_points) b /= unit;
    }
  }
  RigResult result = calibrate_rig_in_board_units(scaled, options);
  const auto rescale = [unit](const SE3& T) { return SE3(T.quaternion(), unit * T.translation()); };
  for (RigCameraResult& camera : result.cameras) {
    camera.T_cam_ref = rescale(camera.T_cam_ref);
    camera.T_cam_ref_covariance.block<3, 6>(3, 0) *= unit;
    camera.T_cam_ref_covariance.block<6, 3>(0, 3) *= unit;
    camera.T_cam_ref_std_dev.tail<3>() *= unit;
    for (ViewResult& view : camera.calibration.views) view.T_cam_board = rescale(view.T_cam_board);
  }
  for (RigFrameResult& frame : result.frames) frame.T_ref_board = rescale(frame.T_ref_board);
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace camcalib
