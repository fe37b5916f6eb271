// The joint maximum-likelihood problem of one camera or of a rig of cameras: the same code
// for both (docs/method.md, "Rigs"). A single camera is a rig of one: its only camera is
// the reference (T_cam_ref the identity, not estimated) and every view is a frame of its
// own. Unknowns: each camera's free parameter directions, T_cam_ref of every camera but the
// reference, T_ref_board of every frame. The board point P seen by camera c in frame f is
// project_c(T_cam_ref * T_ref_board * P).
//
// Here: the problem, its Gauss-Newton normal equations with the frame poses eliminated
// (the Schur complement, one pass over the frames: linear in their number), Gauss-Newton
// on them, and the same problem for Ceres (Levenberg-Marquardt). The outlier loop that
// drives them is in outliers.h, the covariance in covariance.h.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "camcalib/calibrate.h"
#include "pipeline/cost.h"
#include "pipeline/rig_cost.h"
#include "pipeline/views.h"

namespace camcalib::detail {

/// One camera of the joint problem.
struct JointCamera {
  /// For messages: empty for a single camera (its views are named as calibrate() names
  /// them), the camera's name in a rig.
  std::string name;
  ModelParams camera;
  Eigen::MatrixXd basis;  ///< n x k (orthonormal columns): the free directions.
  SE3 T_cam_ref;          ///< The identity for the reference camera.
  bool reference = true;  ///< Camera 0: T_cam_ref held at the identity.
  const std::vector<View>* views = nullptr;  ///< This camera's views.
  /// Outlier rejection of this camera's points (CalibrationOptions of the same names).
  double outlier_threshold = 5.0;
  double huber_threshold = 1.5;
  double max_outlier_fraction = 0.5;
  /// Fewer views than this left after dropping views of outliers: the solve fails.
  int needed_views = 1;
};

/// One camera's view of one frame.
struct JointObservation {
  int camera = 0;
  int view = 0;  ///< Into the camera's views.
  std::vector<char> inlier;  ///< Per point; all 1 until outliers are rejected.
};

/// A position of the board, seen by one or more cameras.
struct JointFrame {
  int id = 0;        ///< The caller's index (the usable view, the rig's frame).
  std::string name;  ///< For messages in a rig.
  SE3 T_ref_board;
  std::vector<JointObservation> observations;  ///< Never empty.
};

struct JointProblem {
  std::vector<JointCamera> cameras;
  std::vector<JointFrame> frames;
};

/// Where each camera's unknowns sit in x = [each camera's free directions; each
/// non-reference camera's T_cam_ref tangent [rho; phi]].
struct JointLayout {
  std::vector<int> offset;       ///< Of camera c's k parameters.
  std::vector<int> pose_offset;  ///< Of camera c's pose tangent, -1 for the reference.
  int size = 0;
};
JointLayout joint_layout(const JointProblem& problem);

/// The view of observation `o`, and its pose T_cam_board = T_cam_ref * T_ref_board.
const View& observed_view(const JointProblem& problem, const JointObservation& o);
SE3 observation_pose(const JointProblem& problem, const JointFrame& frame,
                     const JointObservation& o);
/// "view NAME" for a single camera, "camera NAME, frame F" in a rig.
std::string observation_label(const JointProblem& problem, const JointFrame& frame,
                              const JointObservation& o);

/// Sum of squared residuals over the inliers of one observation (infinity if a point
/// leaves the model's valid region); `residuals`, if given, receives every point's
/// observed-minus-projected residual.
double observation_ssr(const JointProblem& problem, const JointFrame& frame,
                       const JointObservation& o, std::vector<Eigen::Vector2d>* residuals = nullptr);
/// Over every observation, and the number of inliers.
double joint_ssr(const JointProblem& problem, int num_threads = 1);
int joint_inliers(const JointProblem& problem);
int joint_views(const JointProblem& problem, int camera);

/// J^T J dx = -J^T r over the inliers (r = projected - observed, the tangents of left
/// perturbations), with the frame poses eliminated:
///   S = H_xx - sum_f H_xf H_ff^-1 H_fx,   b = g_x - sum_f H_xf H_ff^-1 g_f.
/// One pass over the frames in fixed chunks whose sums are added in chunk order: the same
/// bits on any number of threads.
struct JointFrameBlocks {
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> H_ff;
  Eigen::MatrixXd H_xf;  ///< size x 6
  Vector6d g_f = Vector6d::Zero();
};
struct JointSystem {
  bool ok = false;
  Eigen::MatrixXd S;  ///< size x size
  Eigen::VectorXd b;  ///< size
  double ssr = 0.0;
  std::vector<JointFrameBlocks> frames;  ///< Per frame (with keep_frames).
  /// With per_camera (for each camera's noise, covariance.h): camera c's part of S with the
  /// frames eliminated, R_c = sum_f E_f^T H_c,f E_f, E_f = [I; -H_ff^-1 H_fx] (sum_c R_c =
  /// S), and its share of the frames' degrees of freedom, sum_f tr(H_ff^-1 H_c,ff).
  std::vector<Eigen::MatrixXd> R;
  std::vector<double> frame_leverage;
  /// With per_camera: per frame, H_ff^-1 and each camera's M_c = H_c,fx - H_c,ff G (6 x size,
  /// G = H_ff^-1 H_fx); per camera pair, sum_f tr(H_ff^-1 H_c,ff H_ff^-1 H_d,ff).
  struct FrameCamera {
    size_t camera = 0;
    Eigen::Matrix<double, 6, Eigen::Dynamic> M;
  };
  std::vector<Eigen::Matrix<double, 6, 6>> frame_inverse;
  std::vector<std::vector<FrameCamera>> frame_cameras;
  Eigen::MatrixXd frame_pairs;  ///< num_cameras x num_cameras
};
JointSystem joint_system(const JointProblem& problem, int num_threads, bool keep_frames = true,
                         bool per_camera = false);

/// The unknowns of a problem (every camera's parameters and T_cam_ref, every frame's pose),
/// to come back to.
struct JointUnknowns {
  std::vector<CameraParams> params;
  std::vector<SE3> T_cam_ref;
  std::vector<SE3> T_ref_board;
};
JointUnknowns joint_unknowns(const JointProblem& problem);
/// Back to `unknowns`, taken from a problem with the same cameras and frames.
void restore_unknowns(const JointUnknowns& unknowns, JointProblem* problem);

/// Moves the problem by the step dx of x (size; empty for size 0), every frame's pose
/// following: dp_f = -H_ff^-1 (g_f + H_fx dx) with `with_gradient` (the Gauss-Newton step),
/// -H_ff^-1 H_fx dx without (the poses re-fitted to first order). Needs keep_frames.
void joint_step(const JointSystem& system, const Eigen::VectorXd& dx, bool with_gradient,
                JointProblem* problem);

/// Gauss-Newton from a point next to the least-squares minimum, without Ceres. Stops at the
/// minimum as the tolerances define it (a relative step below `parameter_tolerance`, or a
/// predicted decrease of the sum of squares below `function_tolerance` of it) and returns
/// true, with `*final_system` the system of the last step's start and `*iterations` the
/// steps taken. False if a step fails to lower the cost, the system is singular or
/// `max_iterations` do not reach the minimum, with the problem at the last point evaluated
/// whose cost did not rise and `*iterations` the steps that led there.
bool joint_gauss_newton(const CalibrationOptions& solver, JointProblem* problem,
                        std::optional<JointSystem>* final_system, int* iterations);

/// The same problem for Ceres: one residual block per observation (ViewReprojectionCost
/// for the reference camera, RigViewCost for the others), an SE(3) manifold per pose, each
/// camera's free directions as a linear subspace, the frame poses eliminated first
/// (DENSE_SCHUR). Per-point weights change between solves: Huber weights for the robust
/// passes (iteratively reweighted least squares), 1 / 0 for inliers / outliers. Holds
/// copies of the unknowns; solve() writes them back into the problem, whose frames and
/// observations must not change while the refinement lives.
class JointRefinement {
 public:
  JointRefinement(const CalibrationOptions& solver, JointProblem* problem);
  /// sqrt weights of observation `o` of frame `f`.
  std::vector<double>& sqrt_weights(size_t f, size_t o) { return *weights_[f][o]; }
  /// Weights 1 / 0 from the inlier flags.
  void weights_from_inliers();
  /// The problem's unknowns into the blocks (after they were changed outside).
  void load();
  /// `tight`: the caller's tolerances; otherwise loose ones, enough for the robust passes,
  /// which only have to tell outliers from inliers.
  ceres::Solver::Summary solve(bool tight);

 private:
  void store();

  JointProblem* problem_;
  SE3Manifold se3_manifold_;
  std::vector<std::unique_ptr<LinearSubspaceManifold>> subspaces_;
  std::deque<ViewReprojectionCost> reference_costs_;  // A deque never moves its elements.
  std::deque<RigViewCost> rig_costs_;
  std::vector<std::vector<std::vector<double>*>> weights_;
  std::vector<CameraParams> camera_blocks_;
  std::vector<std::array<double, 7>> pose_blocks_;
  std::vector<double> frame_blocks_;
  ceres::Problem ceres_problem_;
  ceres::Solver::Options solver_options_;
  std::array<double, 3> tight_{};
};

/// The problem of one camera: every usable view a frame, their poses the frames'.
JointProblem single_camera_problem(const ModelParams& camera, const Eigen::MatrixXd& basis,
                                   const std::vector<View>& views,
                                   const std::vector<UsableView>& usable);

}  // namespace camcalib::detail
