#include "pipeline/joint.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "camcalib/models/models.h"
#include "pipeline/covariance.h"

namespace camcalib::detail {

JointLayout joint_layout(const JointProblem& problem) {
  JointLayout layout;
  const size_t num_cameras = problem.cameras.size();
  layout.offset.assign(num_cameras, 0);
  layout.pose_offset.assign(num_cameras, -1);
  for (size_t c = 0; c < num_cameras; ++c) {
    layout.offset[c] = layout.size;
    layout.size += static_cast<int>(problem.cameras[c].basis.cols());
  }
  for (size_t c = 0; c < num_cameras; ++c) {
    if (problem.cameras[c].reference) continue;
    layout.pose_offset[c] = layout.size;
    layout.size += 6;
  }
  return layout;
}

const View& observed_view(const JointProblem& problem, const JointObservation& o) {
  return (*problem.cameras[static_cast<size_t>(o.camera)].views)[static_cast<size_t>(o.view)];
}

SE3 observation_pose(const JointProblem& problem, const JointFrame& frame,
                     const JointObservation& o) {
  const JointCamera& camera = problem.cameras[static_cast<size_t>(o.camera)];
  return camera.reference ? frame.T_ref_board : camera.T_cam_ref * frame.T_ref_board;
}

std::string observation_label(const JointProblem& problem, const JointFrame& frame,
                              const JointObservation& o) {
  const JointCamera& camera = problem.cameras[static_cast<size_t>(o.camera)];
  if (camera.name.empty()) return view_label(observed_view(problem, o), static_cast<size_t>(o.view));
  return "camera " + camera.name + ", frame " + frame.name;
}

double observation_ssr(const JointProblem& problem, const JointFrame& frame,
                       const JointObservation& o, std::vector<Eigen::Vector2d>* residuals) {
  return view_ssr(problem.cameras[static_cast<size_t>(o.camera)].camera,
                  observation_pose(problem, frame, o), o.inlier, observed_view(problem, o),
                  residuals);
}

double joint_ssr(const JointProblem& problem, int num_threads) {
  std::vector<double> ssr(problem.frames.size(), 0.0);
  parallel_over_views(problem.frames.size(), num_threads, [&](int, size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      for (const JointObservation& o : problem.frames[f].observations) {
        ssr[f] += observation_ssr(problem, problem.frames[f], o);
      }
    }
  });
  double sum = 0.0;
  for (double s : ssr) sum += s;
  return sum;
}

int joint_inliers(const JointProblem& problem) {
  int n = 0;
  for (const JointFrame& frame : problem.frames) {
    for (const JointObservation& o : frame.observations) {
      n += static_cast<int>(std::count(o.inlier.begin(), o.inlier.end(), 1));
    }
  }
  return n;
}

int joint_views(const JointProblem& problem, int camera) {
  int n = 0;
  for (const JointFrame& frame : problem.frames) {
    for (const JointObservation& o : frame.observations) n += o.camera == camera ? 1 : 0;
  }
  return n;
}

JointSystem joint_system(const JointProblem& problem, int num_threads, bool keep_frames,
                         bool per_camera) {
  const JointLayout layout = joint_layout(problem);
  const int size = layout.size;
  const size_t num_cameras = problem.cameras.size();
  const size_t num_frames = problem.frames.size();
  JointSystem system;
  if (keep_frames) system.frames.resize(num_frames);
  if (per_camera) {
    system.frame_inverse.resize(num_frames);
    system.frame_cameras.resize(num_frames);
  }
  struct Partial {
    Eigen::MatrixXd S;
    Eigen::VectorXd b;
    double ssr = 0.0;
    bool ok = true;
    std::vector<Eigen::MatrixXd> R;
    std::vector<double> frame_leverage;
    Eigen::MatrixXd frame_pairs;
  };
  std::vector<Partial> partials((num_frames + kViewsPerChunk - 1) / kViewsPerChunk);
  using Local = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCameraParams + 6,
                              kMaxCameraParams + 6>;
  using LocalFrame = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxCameraParams + 6, 6>;
  using LocalVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCameraParams + 6, 1>;
  using LocalJacobian = Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxCameraParams + 6>;
  using Basis = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCameraParams,
                              kMaxCameraParams>;
  std::vector<Basis> bases(num_cameras);
  for (size_t c = 0; c < num_cameras; ++c) bases[c] = problem.cameras[c].basis;
  // One camera's blocks in one frame (local rows: its free directions, then its pose), kept
  // with per_camera until the frame is eliminated.
  struct ObservationBlocks {
    size_t camera = 0;
    std::array<int, kMaxCameraParams + 6> rows{};  // Local row -> row of x.
    Local H_ll;
    LocalFrame H_lf;
    Eigen::Matrix<double, 6, 6> H_ff;
  };
  // The sums, a chunk's (Partial) or the whole system's, set to zero.
  const auto zero = [&](auto* sums) {
    sums->S.setZero(size, size);
    sums->b.setZero(size);
    if (!per_camera) return;
    sums->R.assign(num_cameras, Eigen::MatrixXd::Zero(size, size));
    sums->frame_leverage.assign(num_cameras, 0.0);
    sums->frame_pairs.setZero(static_cast<Eigen::Index>(num_cameras), static_cast<Eigen::Index>(num_cameras));
  };
  parallel_over_views(num_frames, num_threads, [&](int chunk, size_t begin, size_t end) {
    Partial& partial = partials[static_cast<size_t>(chunk)];
    zero(&partial);
    Eigen::MatrixXd H_xf(size, 6);
    Eigen::Matrix<double, 6, Eigen::Dynamic> H_ff_inv_H_fx(6, size);
    Eigen::MatrixXd H_lf_G;
    std::vector<ObservationBlocks> observation_blocks;
    for (size_t f = begin; f < end; ++f) {
      const JointFrame& frame = problem.frames[f];
      H_xf.setZero();
      Eigen::Matrix<double, 6, 6> H_ff = Eigen::Matrix<double, 6, 6>::Zero();
      Vector6d g_f = Vector6d::Zero();
      const Eigen::Matrix3d R_ref_board = frame.T_ref_board.rotation();
      const Eigen::Vector3d t_ref_board = frame.T_ref_board.translation();
      observation_blocks.clear();
      for (const JointObservation& o : frame.observations) {
        const size_t c = static_cast<size_t>(o.camera);
        const JointCamera& camera = problem.cameras[c];
        const View& view = observed_view(problem, o);
        const Basis& basis = bases[c];
        const int k = static_cast<int>(basis.cols());
        const bool has_pose = !camera.reference;
        const int local = k + (has_pose ? 6 : 0);
        Local H_ll = Local::Zero(local, local);
        LocalFrame H_lf = LocalFrame::Zero(local, 6);
        Eigen::Matrix<double, 6, 6> H_ff_o = Eigen::Matrix<double, 6, 6>::Zero();
        LocalVector g_l = LocalVector::Zero(local);
        const Eigen::Matrix3d R_cam_ref = camera.T_cam_ref.rotation();
        const Eigen::Vector3d t_cam_ref = camera.T_cam_ref.translation();
        LocalJacobian J_l(2, local);
        ParamJacobian J_params;
        Eigen::Matrix<double, 2, 3> J_point;
        for (size_t i = 0; i < view.board_points.size(); ++i) {
          if (!o.inlier[i]) continue;
          const Eigen::Vector2d& b = view.board_points[i];
          const Eigen::Vector3d p_ref = R_ref_board * Eigen::Vector3d(b.x(), b.y(), 0.0) + t_ref_board;
          const Eigen::Vector3d p_cam = has_pose ? Eigen::Vector3d(R_cam_ref * p_ref + t_cam_ref) : p_ref;
          Eigen::Vector2d pixel;
          if (!project_with_model(camera.camera.model, camera.camera.params.data(), p_cam, &pixel,
                                  &J_params, &J_point)) {
            partial.ok = false;
            return;
          }
          const Eigen::Vector2d r = pixel - view.image_points[i];
          // Coefficient-wise (lazy) products: these matrices are at most 2 x 22, where
          // Eigen's blocked product for dynamic sizes costs more than the arithmetic.
          if (k > 0) J_l.leftCols(k).noalias() = J_params.lazyProduct(basis);
          Eigen::Matrix<double, 2, 6> J_f;
          if (has_pose) {
            // d P_cam / d delta = [I, -[P_cam]_x] for the left perturbation of T_cam_ref.
            J_l.block<2, 3>(0, k) = J_point;
            J_l.block<2, 3>(0, k + 3) = -J_point * skew(p_cam);
            const Eigen::Matrix<double, 2, 3> J_ref = J_point * R_cam_ref;
            J_f.leftCols<3>() = J_ref;
            J_f.rightCols<3>() = -J_ref * skew(p_ref);
          } else {
            J_f.leftCols<3>() = J_point;
            J_f.rightCols<3>() = -J_point * skew(p_ref);
          }
          // The upper triangle only (the lower one is copied after the view's points).
          for (int a = 0; a < local; ++a) {
            for (int d = a; d < local; ++d) H_ll(a, d) += J_l(0, a) * J_l(0, d) + J_l(1, a) * J_l(1, d);
          }
          H_lf.noalias() += J_l.transpose().lazyProduct(J_f);
          H_ff_o.noalias() += J_f.transpose() * J_f;
          g_l.noalias() += J_l.transpose().lazyProduct(r);
          g_f.noalias() += J_f.transpose() * r;
          partial.ssr += r.squaredNorm();
        }
        for (int a = 1; a < local; ++a) {
          for (int d = 0; d < a; ++d) H_ll(a, d) = H_ll(d, a);
        }
        // Scatter the local blocks into the camera's and its pose's rows.
        const int offset = layout.offset[c], pose_offset = layout.pose_offset[c];
        const auto row = [&](int l) { return l < k ? offset + l : pose_offset + (l - k); };
        for (int a = 0; a < local; ++a) {
          H_xf.row(row(a)) += H_lf.row(a);
          partial.b[row(a)] += g_l[a];
          for (int d = 0; d < local; ++d) partial.S(row(a), row(d)) += H_ll(a, d);
        }
        H_ff += H_ff_o;
        if (per_camera) {
          ObservationBlocks blocks;
          blocks.camera = c;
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
      // (With nothing but frame poses to estimate, x is empty: no solve on zero columns,
      // whose data pointer is null.)
      if (size > 0) H_ff_inv_H_fx = ldlt.solve(H_xf.transpose());
      partial.S.noalias() -= H_xf * H_ff_inv_H_fx;
      partial.b.noalias() -= H_ff_inv_H_fx.transpose() * g_f;
      if (keep_frames) system.frames[f] = {ldlt, H_xf, g_f};
      if (!per_camera) continue;
      // E^T H_o E = H_xx - H_xf G - G^T H_fx + G^T H_ff G, G = H_ff^-1 H_fx (this frame's),
      // H_xx and H_xf nonzero only in the observation's local rows.
      for (const ObservationBlocks& blocks : observation_blocks) {
        Eigen::MatrixXd& R = partial.R[blocks.camera];
        const int local = static_cast<int>(blocks.H_ll.rows());
        H_lf_G.noalias() = blocks.H_lf * H_ff_inv_H_fx;  // local x size
        for (int a = 0; a < local; ++a) {
          const int r = blocks.rows[static_cast<size_t>(a)];
          R.row(r) -= H_lf_G.row(a);
          R.col(r) -= H_lf_G.row(a).transpose();
          for (int d = 0; d < local; ++d) R(r, blocks.rows[static_cast<size_t>(d)]) += blocks.H_ll(a, d);
        }
        R.noalias() += H_ff_inv_H_fx.transpose() * (blocks.H_ff * H_ff_inv_H_fx);
        partial.frame_leverage[blocks.camera] += ldlt.solve(blocks.H_ff).trace();
      }
      std::vector<JointSystem::FrameCamera>& out = system.frame_cameras[f];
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
  });
  zero(&system);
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

JointUnknowns joint_unknowns(const JointProblem& problem) {
  JointUnknowns unknowns;
  for (const JointCamera& camera : problem.cameras) {
    unknowns.params.push_back(camera.camera.params);
    unknowns.T_cam_ref.push_back(camera.T_cam_ref);
  }
  for (const JointFrame& frame : problem.frames) unknowns.T_ref_board.push_back(frame.T_ref_board);
  return unknowns;
}

void restore_unknowns(const JointUnknowns& unknowns, JointProblem* problem) {
  for (size_t c = 0; c < problem->cameras.size(); ++c) {
    problem->cameras[c].camera.params = unknowns.params[c];
    problem->cameras[c].T_cam_ref = unknowns.T_cam_ref[c];
  }
  for (size_t f = 0; f < problem->frames.size(); ++f) {
    problem->frames[f].T_ref_board = unknowns.T_ref_board[f];
  }
}

void joint_step(const JointSystem& system, const Eigen::VectorXd& dx, bool with_gradient,
                JointProblem* problem) {
  const JointLayout layout = joint_layout(*problem);
  for (size_t c = 0; c < problem->cameras.size(); ++c) {
    JointCamera& camera = problem->cameras[c];
    const int k = static_cast<int>(camera.basis.cols());
    if (k > 0) camera.camera.params += camera.basis * dx.segment(layout.offset[c], k);
    if (layout.pose_offset[c] >= 0) {
      camera.T_cam_ref = SE3::exp(dx.segment<6>(layout.pose_offset[c])) * camera.T_cam_ref;
    }
  }
  for (size_t f = 0; f < problem->frames.size(); ++f) {
    const JointFrameBlocks& blocks = system.frames[f];
    Vector6d rhs = with_gradient ? blocks.g_f : Vector6d::Zero();
    if (layout.size > 0) rhs += blocks.H_xf.transpose() * dx;
    problem->frames[f].T_ref_board = SE3::exp(Vector6d(-blocks.H_ff.solve(rhs))) * problem->frames[f].T_ref_board;
  }
}

bool joint_gauss_newton(const CalibrationOptions& solver, JointProblem* problem,
                        std::optional<JointSystem>* final_system, int* iterations) {
  const JointLayout layout = joint_layout(*problem);
  const int size = layout.size;
  // The last point whose cost was evaluated and did not rise: where giving up returns to.
  JointUnknowns kept = joint_unknowns(*problem);
  int kept_steps = 0;
  const auto give_up = [&] {
    restore_unknowns(kept, problem);
    *iterations = kept_steps;
    return false;
  };
  double previous_ssr = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < solver.max_iterations; ++iteration) {
    *iterations = iteration;
    JointSystem system = joint_system(*problem, solver.num_threads, true);
    if (!system.ok || !(system.ssr <= previous_ssr * (1.0 + 1e-12))) return give_up();
    if (iteration > 0) {  // The cost did not rise: the point to come back to.
      kept = joint_unknowns(*problem);
      kept_steps = iteration;
    }
    Eigen::MatrixXd inverse;
    Eigen::VectorXd weakest;
    if (size > 0 && !invert_jacobi_scaled(system.S, &inverse, &weakest)) return give_up();
    const Eigen::VectorXd dx = size > 0 ? Eigen::VectorXd(-inverse * system.b) : Eigen::VectorXd();
    // g^T H^-1 g by blocks: the reduced part plus each frame's.
    double predicted_decrease = size > 0 ? -dx.dot(system.b) : 0.0;
    double step_norm = 0.0;
    for (size_t c = 0; c < problem->cameras.size(); ++c) {
      const JointCamera& camera = problem->cameras[c];
      const int k = static_cast<int>(camera.basis.cols());
      if (k > 0) {
        const CameraParams step = camera.basis * dx.segment(layout.offset[c], k);
        step_norm = std::max(
            step_norm, step.cwiseQuotient(camera.camera.params.cwiseAbs().cwiseMax(1.0)).norm());
      }
      if (layout.pose_offset[c] >= 0) {
        step_norm = std::max(step_norm, dx.segment<6>(layout.pose_offset[c]).norm());
      }
    }
    for (const JointFrameBlocks& blocks : system.frames) {
      const Vector6d frame_step = -blocks.H_ff.solve(
          size > 0 ? Vector6d(blocks.g_f + blocks.H_xf.transpose() * dx) : blocks.g_f);
      step_norm = std::max(step_norm, frame_step.norm());
      predicted_decrease += blocks.g_f.dot(blocks.H_ff.solve(blocks.g_f));
    }
    if (!std::isfinite(step_norm) || !std::isfinite(predicted_decrease)) return give_up();
    if (step_norm < solver.parameter_tolerance) {  // At the minimum, to the tolerance.
      *final_system = std::move(system);
      return true;
    }
    joint_step(system, dx, true, problem);
    *iterations = iteration + 1;
    if (predicted_decrease <= solver.function_tolerance * system.ssr) {
      *final_system = std::move(system);
      return true;
    }
    previous_ssr = system.ssr;
  }
  return give_up();
}

JointRefinement::JointRefinement(const CalibrationOptions& solver, JointProblem* problem)
    : problem_(problem), ceres_problem_([] {
        ceres::Problem::Options o;
        o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        return o;
      }()) {
  const size_t num_cameras = problem->cameras.size();
  const size_t num_frames = problem->frames.size();
  subspaces_.resize(num_cameras);
  camera_blocks_.resize(num_cameras);
  pose_blocks_.resize(num_cameras);
  frame_blocks_.assign(7 * num_frames, 0.0);
  weights_.resize(num_frames);
  load();
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t f = 0; f < num_frames; ++f) {
    double* frame_block = &frame_blocks_[7 * f];
    for (const JointObservation& o : problem->frames[f].observations) {
      const size_t c = static_cast<size_t>(o.camera);
      const JointCamera& camera = problem->cameras[c];
      const View& view = observed_view(*problem, o);
      if (camera.reference) {
        reference_costs_.emplace_back(camera.camera.model, view.board_points, view.image_points);
        ceres_problem_.AddResidualBlock(&reference_costs_.back(), nullptr,
                                        camera_blocks_[c].data(), frame_block);
        weights_[f].push_back(&reference_costs_.back().sqrt_weights());
      } else {
        rig_costs_.emplace_back(camera.camera.model, view.board_points, view.image_points);
        ceres_problem_.AddResidualBlock(&rig_costs_.back(), nullptr, camera_blocks_[c].data(),
                                        pose_blocks_[c].data(), frame_block);
        weights_[f].push_back(&rig_costs_.back().sqrt_weights());
      }
    }
    ceres_problem_.SetManifold(frame_block, &se3_manifold_);
    ordering->AddElementToGroup(frame_block, 0);
  }
  weights_from_inliers();
  for (size_t c = 0; c < num_cameras; ++c) {
    double* block = camera_blocks_[c].data();
    if (!ceres_problem_.HasParameterBlock(block)) continue;  // A camera with no views.
    const JointCamera& camera = problem->cameras[c];
    const int n = static_cast<int>(camera_blocks_[c].size());
    const int k = static_cast<int>(camera.basis.cols());
    if (k == 0) {
      ceres_problem_.SetParameterBlockConstant(block);
    } else if (k < n) {
      subspaces_[c] = std::make_unique<LinearSubspaceManifold>(camera.basis);
      ceres_problem_.SetManifold(block, subspaces_[c].get());
    }
    ordering->AddElementToGroup(block, 1);
    if (!camera.reference) {
      ceres_problem_.SetManifold(pose_blocks_[c].data(), &se3_manifold_);
      ordering->AddElementToGroup(pose_blocks_[c].data(), 1);
    }
  }
  solver_options_.linear_solver_ordering = ordering;
  solver_options_.minimizer_type = ceres::TRUST_REGION;
  solver_options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The reduced system (cameras and their poses) is small: dense.
  solver_options_.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options_.max_num_iterations = solver.max_iterations;
  // The closed form (or the previous pass) starts close to the minimum: begin with
  // nearly Gauss-Newton steps instead of Ceres' cautious 1e4.
  solver_options_.initial_trust_region_radius = 1e8;
  // Ceres sums the Schur complement in thread order: bit-reproducible only on one thread.
  // So by default (num_threads 0) Ceres runs on one and camcalib's own passes over the
  // frames (fixed chunks, the same bits for any thread count) on all cores; an explicit
  // num_threads > 1 gives Ceres that many too.
  solver_options_.num_threads = std::max(1, solver.num_threads);
  solver_options_.logging_type = ceres::SILENT;
  solver_options_.minimizer_progress_to_stdout = false;
  tight_ = {solver.function_tolerance, solver.gradient_tolerance, solver.parameter_tolerance};
}

void JointRefinement::weights_from_inliers() {
  for (size_t f = 0; f < weights_.size(); ++f) {
    const std::vector<JointObservation>& observations = problem_->frames[f].observations;
    for (size_t o = 0; o < weights_[f].size(); ++o) {
      std::vector<double>& w = *weights_[f][o];
      for (size_t i = 0; i < w.size(); ++i) w[i] = observations[o].inlier[i] ? 1.0 : 0.0;
    }
  }
}

void JointRefinement::load() {
  for (size_t c = 0; c < problem_->cameras.size(); ++c) {
    camera_blocks_[c] = problem_->cameras[c].camera.params;
    problem_->cameras[c].T_cam_ref.to_parameters(pose_blocks_[c].data());
  }
  for (size_t f = 0; f < problem_->frames.size(); ++f) {
    problem_->frames[f].T_ref_board.to_parameters(&frame_blocks_[7 * f]);
  }
}

void JointRefinement::store() {
  for (size_t c = 0; c < problem_->cameras.size(); ++c) {
    problem_->cameras[c].camera.params = camera_blocks_[c];
    if (!problem_->cameras[c].reference) {
      problem_->cameras[c].T_cam_ref = SE3::from_parameters(pose_blocks_[c].data());
    }
  }
  for (size_t f = 0; f < problem_->frames.size(); ++f) {
    problem_->frames[f].T_ref_board = SE3::from_parameters(&frame_blocks_[7 * f]);
  }
}

ceres::Solver::Summary JointRefinement::solve(bool tight) {
  // Loose solves take non-monotonic steps (a step that raises the cost a little is taken,
  // the best point kept): in the curved valley of ds, where xi, alpha and the focal length
  // trade off, the monotonic trust region shrinks at every bend and crawls (36 iterations
  // on calib_bench's 300 views, 11 this way). Tight ones do not: near a minimum with a
  // singular J^T J (ds on xi = 0) non-monotonic steps wander and never meet tolerances of
  // 1e-15.
  solver_options_.use_nonmonotonic_steps = !tight;
  solver_options_.function_tolerance = tight ? tight_[0] : 1e-8;
  solver_options_.gradient_tolerance = tight ? tight_[1] : 1e-10;
  solver_options_.parameter_tolerance = tight ? tight_[2] : 1e-8;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options_, &ceres_problem_, &summary);
  store();
  return summary;
}

JointProblem single_camera_problem(const ModelParams& camera, const Eigen::MatrixXd& basis,
                                   const std::vector<View>& views,
                                   const std::vector<UsableView>& usable) {
  JointProblem problem;
  JointCamera joint_camera;
  joint_camera.camera = camera;
  joint_camera.basis = basis;
  joint_camera.views = &views;
  problem.cameras.push_back(std::move(joint_camera));
  problem.frames.reserve(usable.size());
  for (size_t v = 0; v < usable.size(); ++v) {
    JointFrame frame;
    frame.id = static_cast<int>(v);
    frame.T_ref_board = usable[v].T_cam_board;
    frame.observations.push_back({0, usable[v].index, usable[v].inlier});
    problem.frames.push_back(std::move(frame));
  }
  return problem;
}

}  // namespace camcalib::detail
