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
#include "pipeline/calibrate_camera.h"
#include "pipeline/covariance.h"
#include "pipeline/diagnostics.h"
#include "pipeline/joint.h"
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
// A view's RMS over all its points beyond both this ratio to its solo RMS and this excess:
// a warning.
constexpr double kViewRmsRatio = 3.0;
constexpr double kViewRmsExcessPx = 1.0;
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
  SE3 T_cam_ref;
  CalibrationResult alone;  // calibrate() on its views alone.
  std::vector<std::vector<char>> inlier;  // Per view, per point.
};

// Each camera's noise variance sigma_c^2 from the residuals of the unweighted fit, unbiased
// when the cameras' noise differs. The residuals are r = (I - P) e, P = J H^-1 J^T, with
// e's covariance sum_d sigma_d^2 D_d (D_d: camera d's rows), so
//   E[SSR_c] = sum_d T_cd sigma_d^2,
//   T_cd = [c = d] (2 N_c - 2 tr(H^-1 H_c)) + tr(H^-1 H_d H^-1 H_c),
// H_c = J_c^T J_c the normal matrix of camera c's residuals in all the unknowns (frames
// too). With the frames eliminated, H^-1 = E S^-1 E^T + F (F the frames' blocks H_ff^-1), and
//   tr(H^-1 H_d H^-1 H_c) = tr(S^-1 R_d S^-1 R_c) + 2 sum_f tr(H_ff^-1 M_c,f S^-1 M_d,f^T)
//                           + sum_f tr(H_ff^-1 H_d,ff H_ff^-1 H_c,ff)
// (detail::joint_system's R_c, M_c,f and frame_pairs). Over d, T_cd adds up to 2 N_c - tr(H^-1 H_c),
// the per-camera shares of the degrees of freedom: equal noise gives SSR_c / dof_c back in
// expectation. False when the system is singular or a variance is not positive.
bool rig_noise_variances(const detail::JointSystem& system, const Eigen::MatrixXd& S_inv,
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
    // Without the diagnostics: they are made of the joint fit (below).
    state.alone = detail::calibrate_camera(rig.cameras[c].views, camera_options, false);
    RigCameraResult& out = result.cameras[c];
    out.calibration = state.alone;
    // The solo run's noise and mean-pcam block are not the rig's (and were computed on the
    // board points divided by the rig's unit): none until the joint solve sets them.
    out.calibration.camera_frame_covariance.resize(0, 0);
    out.calibration.pixel_noise_px = 0.0;
    // What the camera's own calibration said of its views (skipped, dropped) is the solo
    // run's, and says so.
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

  // --- The joint problem: one camera's (pipeline/joint.h) with every camera ---
  // Each frame's pose from the first camera that saw it; each camera at its own minimum
  // and pose, so Gauss-Newton first (detail::RefinementStart::kNearMinimum).
  detail::JointProblem problem;
  for (size_t c = 0; c < num_cameras; ++c) {
    const CalibrationOptions& camera_options = options.cameras[options.cameras.size() == 1 ? 0 : c];
    detail::JointCamera joint;
    joint.name = rig.cameras[c].name;
    joint.camera = {cameras[c].model, cameras[c].params};
    joint.basis = cameras[c].basis;
    joint.T_cam_ref = cameras[c].T_cam_ref;
    joint.reference = c == 0;
    joint.views = &rig.cameras[c].views;
    joint.outlier_threshold = camera_options.outlier_threshold;
    joint.huber_threshold = camera_options.huber_threshold;
    joint.max_outlier_fraction = camera_options.max_outlier_fraction;
    // As calibrate() counts them (calibrate.h): with the intrinsics held, one view places
    // the camera.
    const bool known_centre = camera_options.fix_principal_point && !camera_options.estimate_skew;
    joint.needed_views = options.fix_intrinsics || camera_options.initial_guess || known_centre
                             ? 1
                             : (camera_options.estimate_skew ? 3 : 2);
    problem.cameras.push_back(std::move(joint));
  }
  for (size_t f = 0; f < num_frames; ++f) {
    if (frame_observations[f].empty()) continue;
    detail::JointFrame frame;
    frame.id = static_cast<int>(f);
    frame.name = rig.frame_names[f];
    const Observation& first = frame_observations[f].front();
    const CameraState& camera = cameras[static_cast<size_t>(first.camera)];
    frame.T_ref_board = camera.T_cam_ref.inverse() *
                        camera.alone.views[static_cast<size_t>(first.view)].T_cam_board;
    for (const Observation& o : frame_observations[f]) {
      frame.observations.push_back(
          {o.camera, o.view, cameras[static_cast<size_t>(o.camera)].inlier[static_cast<size_t>(o.view)]});
    }
    problem.frames.push_back(std::move(frame));
  }
  detail::RefinementOutcome outcome =
      detail::refine_with_outliers(solver, detail::RefinementStart::kNearMinimum, &problem);
  result.iterations = outcome.iterations;
  result.converged = outcome.converged;
  const std::string solver_message = outcome.solver_message;
  for (std::string& warning : outcome.warnings) result.warnings.push_back(std::move(warning));
  for (const detail::DroppedView& d : outcome.dropped) {
    ViewResult& vr = result.cameras[static_cast<size_t>(d.camera)].calibration.views[static_cast<size_t>(d.view)];
    vr.used = false;
    vr.num_outliers = d.num_outliers;
    vr.outlier_indices = d.outlier_indices;
    vr.rms_all_px = d.rms_all_px;
    vr.residuals = d.residuals;
    vr.T_cam_board = d.T_cam_board;
    vr.problem = d.problem;
  }
  if (!outcome.ok) return fail(std::move(result), outcome.status, outcome.problem, start);
  // Back from the problem: cameras, their poses, the frames' poses and who saw them, flags.
  std::vector<SE3> T_ref_board(num_frames);
  for (auto& list : frame_observations) list.clear();
  for (size_t c = 0; c < num_cameras; ++c) {
    cameras[c].params = problem.cameras[c].camera.params;
    cameras[c].T_cam_ref = problem.cameras[c].T_cam_ref;
    if (outcome.robust_sigma_px[c] > 0.0) {
      result.cameras[c].calibration.robust_sigma_px = outcome.robust_sigma_px[c];
    }
  }
  for (const detail::JointFrame& frame : problem.frames) {
    const size_t f = static_cast<size_t>(frame.id);
    T_ref_board[f] = frame.T_ref_board;
    for (const detail::JointObservation& o : frame.observations) {
      frame_observations[f].push_back({o.camera, frame.id, o.view});
      cameras[static_cast<size_t>(o.camera)].inlier[static_cast<size_t>(o.view)] = o.inlier;
    }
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
      detail::view_ssr({cameras[c].model, cameras[c].params}, vr.T_cam_board, cameras[c].inlier[k],
                       rig.cameras[c].views[k], &vr.residuals);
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
  // A view that fits much worse jointly than alone, over all its points: the frame's pose
  // is the other cameras' too, and this view does not agree with it (the board or a camera
  // moved between the cameras' shots, a mis-detection its own pose absorbed). Rejection may
  // not drop it: the frame's pose can settle between its views, each with under half its
  // points beyond the threshold (docs/method.md, "Outliers").
  for (size_t c = 0; c < num_cameras; ++c) {
    std::vector<std::string> worse;
    const CalibrationResult& calibration = result.cameras[c].calibration;
    for (size_t k = 0; k < calibration.views.size(); ++k) {
      const ViewResult& joint = calibration.views[k];
      const ViewResult& alone = cameras[c].alone.views[k];
      if (!joint.used || !alone.used) continue;
      if (joint.rms_all_px > kViewRmsRatio * alone.rms_all_px &&
          joint.rms_all_px > alone.rms_all_px + kViewRmsExcessPx) {
        worse.push_back("frame " + rig.frame_names[static_cast<size_t>(rig.cameras[c].frames[k])] + " (" +
                        format_number(joint.rms_all_px) + " px jointly, " + format_number(alone.rms_all_px) +
                        " alone)");
      }
    }
    if (worse.empty()) continue;
    std::string list;
    for (size_t i = 0; i < std::min<size_t>(5, worse.size()); ++i) list += (i ? ", " : "") + worse[i];
    if (worse.size() > 5) list += " and " + std::to_string(worse.size() - 5) + " more";
    result.warnings.push_back("camera " + rig.cameras[c].name + ": " + std::to_string(worse.size()) +
                              (worse.size() == 1 ? " view fits" : " views fit") +
                              " the rig much worse than alone (RMS over all its points): " + list +
                              ": the board or a camera moved between the cameras' shots of the frame, or "
                              "the corners are mis-detected; check those images, or leave the views out");
  }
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
  const int threads = solver.num_threads;
  const detail::JointSystem full_system = detail::joint_system(problem, threads, true, true);
  const detail::JointCovariance cov = detail::joint_covariance(problem, full_system, threads, true);
  result.num_free_parameters = cov.layout.size + 6 * used_frames;  // J's rank (calibrate())
  if (!cov.ok) {
    std::string what = "the data do not determine the rig";
    if (cov.weakest.size() > 0) {
      int weakest = -1;
      cov.weakest.cwiseAbs().maxCoeff(&weakest);
      for (size_t c = 0; c < num_cameras; ++c) {
        const int k = static_cast<int>(cov.bases[c].cols());
        const int offset = cov.layout.offset[c], pose_offset = cov.layout.pose_offset[c];
        if (weakest >= offset && weakest < offset + k) {
          what += " (camera " + rig.cameras[c].name + "'s parameters are least determined)";
        } else if (pose_offset >= 0 && weakest >= pose_offset && weakest < pose_offset + 6) {
          what += " (the pose of camera " + rig.cameras[c].name + " is least determined)";
        }
      }
    }
    return fail(std::move(result), Status::kDegenerateViews,
                what + ": show the board to the cameras together from more directions", start);
  }
  for (size_t c = 0; c < num_cameras; ++c) {
    const int null = cov.held[c];
    if (null < 0) continue;
    const ModelInfo& info = model_info(cameras[c].model);
    result.warnings.push_back("camera " + rig.cameras[c].name + ": " +
                              info.param_names[static_cast<size_t>(null)] + " ended at " +
                              format_number(cameras[c].params[null]) + ": " +
                              info.first_order_null_note +
                              ", so the data do not determine it to first order (the "
                              "projection is determined: the same minimum); its standard "
                              "deviation is reported as 0 and the others' are those with it "
                              "held");
  }
  const detail::JointSystem& system = cov.held_system ? *cov.held_system : full_system;
  const Eigen::MatrixXd& inverse = cov.inverse;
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
  // tr(H^-1 H_c) = tr(S^-1 R_c) + sum_f tr(H_ff^-1 H_c,ff) (detail::joint_system). The fit is
  // unweighted least squares, as cv::stereoCalibrate's, so its covariance under per-camera
  // noise is the sandwich S^-1 (sum_c sigma_c^2 R_c) S^-1 (= sigma^2 S^-1 for equal sigmas).
  // A camera with no redundancy of its own (dof_c <= 0) falls back to the pooled sigma.
  const double sigma2 = dof > 0 ? ssr / dof : 0.0;
  // The system's size (less with a coefficient held above).
  const int covariance_size = cov.layout.size;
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
    const Eigen::MatrixXd& basis = cov.bases[c];
    const int k = static_cast<int>(basis.cols());
    const int offset = cov.layout.offset[c], pose_offset = cov.layout.pose_offset[c];
    calibration.covariance.setZero(n, n);
    if (k > 0) {
      calibration.covariance = basis * covariance.block(offset, offset, k, k) * basis.transpose();
    }
    calibration.std_dev = calibration.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    calibration.num_free_parameters = result.num_free_parameters;
    calibration.pixel_noise_px = std::sqrt(camera_sigma2[c]);
    // mrcal's mean-pcam block of this camera in the rig, per unit variance (the projection
    // uncertainty scales it by the camera's own pixel noise: exact for equal noise, the
    // unweighted fit's sandwich otherwise approximated so).
    calibration.camera_frame_covariance =
        dof > 0 ? detail::camera_frame_covariance(problem, system, inverse, cov.layout, basis, c) : Eigen::MatrixXd();
    if (pose_offset < 0) continue;
    // [rho; phi] (left perturbation) to [phi; dt]: dt = rho - [t]_x phi.
    const Eigen::Matrix<double, 6, 6> C_tangent = covariance.block<6, 6>(pose_offset, pose_offset);
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
    J.block<3, 3>(0, 3).setIdentity();
    J.block<3, 3>(3, 0).setIdentity();
    J.block<3, 3>(3, 3) = -skew(cameras[c].T_cam_ref.translation());
    RigCameraResult& out = result.cameras[c];
    out.T_cam_ref_covariance = J * C_tangent * J.transpose();
    const Vector6d sd = out.T_cam_ref_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    out.T_cam_ref_std_dev << sd.head<3>() * (180.0 / M_PI), sd.tail<3>();
  }
  // What looks wrong about each camera in the joint fit (docs/method.md, "Warnings"): the
  // diagnostics of one camera, its near-null directions from its marginal information,
  // the inverse of its block of the covariance per unit variance.
  for (size_t c = 0; c < num_cameras; ++c) {
    CalibrationResult& calibration = result.cameras[c].calibration;
    calibration.message = "calibrated in the rig from " + std::to_string(calibration.num_used_views) +
                          " views: " + std::to_string(calibration.num_points) + " inliers of " +
                          std::to_string(calibration.num_points_all) + " points, RMS " +
                          format_number(calibration.rms_px) + " px per point";
    const Eigen::MatrixXd& basis = cov.bases[c];
    const int k = static_cast<int>(basis.cols());
    Eigen::MatrixXd information = Eigen::MatrixXd::Zero(k, k);
    Eigen::VectorXd weakest;
    if (k > 0 && !detail::invert_jacobi_scaled(inverse.block(cov.layout.offset[c], cov.layout.offset[c], k, k),
                                               &information, &weakest)) {
      // Too ill-conditioned to invert back: the camera's own block of S, which shows the
      // same near-null direction (without the other unknowns' share).
      information = system.S.block(cov.layout.offset[c], cov.layout.offset[c], k, k);
    }
    const size_t solo = calibration.warnings.size();
    detail::add_diagnostics(rig.cameras[c].views, information, basis, &calibration);
    for (size_t w = solo; w < calibration.warnings.size(); ++w) {
      result.warnings.push_back("camera " + rig.cameras[c].name + ": " + calibration.warnings[w]);
    }
  }

  result.status = Status::kSuccess;
  int all_points = 0;
  for (const RigCameraResult& camera : result.cameras) all_points += camera.calibration.num_points_all;
  result.message = "calibrated " + std::to_string(num_cameras) + " cameras from " +
                   std::to_string(used_frames) + " frames: " + std::to_string(result.num_points) +
                   " inliers of " + std::to_string(all_points) + " points, RMS " +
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
    // The mean twist's translation rho scales with the unit (as calibrate() does).
    Eigen::MatrixXd& mean_pcam = camera.calibration.camera_frame_covariance;
    if (mean_pcam.rows() > 6) {
      const Eigen::Index n = mean_pcam.rows() - 6;
      mean_pcam.middleRows(n, 3) *= unit;
      mean_pcam.middleCols(n, 3) *= unit;
    }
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
