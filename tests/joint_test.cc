// The joint problem of one camera and of a rig (src/pipeline/joint.h), which calibrate() and
// calibrate_rig() both solve: its reduced system against the full normal equations of a
// numerically differentiated Jacobian with the frame poses eliminated densely, each
// camera's part of it, and Gauss-Newton against Ceres at the minimum.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "camcalib/models/models.h"
#include "pipeline/covariance.h"
#include "pipeline/joint.h"
#include "pipeline/problem.h"
#include "support/synthetic.h"
#include "support/synthetic_rig.h"

namespace camcalib {
namespace {

using detail::JointProblem;

// The free directions of `camera` as calibrate() takes them, with fx / fy held in ratio
// when `fixed_ratio` (a basis column that is not a unit vector).
Eigen::MatrixXd basis_of(const Camera& camera, bool fixed_ratio) {
  CalibrationOptions options;
  options.fix_aspect_ratio = fixed_ratio;
  std::vector<int> coefficients;
  for (int i = kNumCommonParams; i < camera.num_params(); ++i) coefficients.push_back(i);
  std::array<bool, kMaxCameraParams> estimated{};
  return detail::free_parameter_basis(options, camera.num_params(), coefficients,
                                      camera.params()[kFx] / camera.params()[kFy], &estimated);
}

// A rig's noisy views as a joint problem at the truth moved off it by `offset` (so that the
// gradient is not zero), a few points of each view marked outliers. With `one_camera`,
// camera 0 alone, every view its own frame.
struct Fixture {
  testing::SyntheticRig rig;
  JointProblem problem;
};

Fixture make_fixture(bool one_camera) {
  Fixture fixture;
  testing::SyntheticRigOptions so;
  so.num_frames = 9;
  so.noise_px = 0.3;
  so.seed = 4;
  const std::vector<Camera> cameras = {testing::rig_camera(0), testing::rig_camera(2)};
  const std::vector<SE3> T_cam_ref = {
      SE3(), testing::yawed(-35.0, Eigen::Vector3d(6.0, 0.2, -0.3)).inverse()};
  fixture.rig = testing::make_rig(cameras, T_cam_ref, so);
  const size_t num_cameras = one_camera ? 1 : cameras.size();
  JointProblem& problem = fixture.problem;
  for (size_t c = 0; c < num_cameras; ++c) {
    detail::JointCamera camera;
    camera.name = one_camera ? "" : fixture.rig.noisy.cameras[c].name;
    camera.camera = {cameras[c].model(), cameras[c].params()};
    camera.camera.params[kFx] *= 1.001;
    camera.camera.params[kCx] += 0.7;
    camera.basis = basis_of(cameras[c], c == 0);
    camera.reference = c == 0;
    camera.T_cam_ref = c == 0 ? SE3() : SE3::exp((Vector6d() << 0.01, -0.02, 0.005, 0.002, 0.001, -0.003).finished()) * T_cam_ref[c];
    camera.views = &fixture.rig.noisy.cameras[c].views;
    problem.cameras.push_back(camera);
  }
  const size_t num_frames = fixture.rig.T_ref_board.size();
  for (size_t f = 0; f < num_frames; ++f) {
    detail::JointFrame frame;
    frame.id = static_cast<int>(f);
    frame.T_ref_board = SE3::exp(Vector6d::Constant(0.002 * (1.0 + static_cast<double>(f % 3)))) *
                        fixture.rig.T_ref_board[f];
    for (size_t c = 0; c < num_cameras; ++c) {
      const std::vector<int>& frames = fixture.rig.noisy.cameras[c].frames;
      const auto it = std::find(frames.begin(), frames.end(), static_cast<int>(f));
      if (it == frames.end()) continue;
      detail::JointObservation o;
      o.camera = static_cast<int>(c);
      o.view = static_cast<int>(it - frames.begin());
      o.inlier.assign(fixture.rig.noisy.cameras[c].views[static_cast<size_t>(o.view)].board_points.size(), 1);
      o.inlier[f % o.inlier.size()] = 0;
      o.inlier[(5 * f + 3) % o.inlier.size()] = 0;
      if (one_camera) {
        detail::JointFrame own = frame;
        own.id = static_cast<int>(problem.frames.size());
        own.T_ref_board = frame.T_ref_board;
        own.observations.push_back(o);
        problem.frames.push_back(own);
      } else {
        frame.observations.push_back(o);
      }
    }
    if (!one_camera && !frame.observations.empty()) problem.frames.push_back(frame);
  }
  return fixture;
}

// Every inlier's residual (projected - observed) with the unknowns moved by z = [x; each
// frame's tangent], as the problem defines them: params + B dx, exp(delta) T.
Eigen::VectorXd residuals_at(const JointProblem& problem, const Eigen::VectorXd& z) {
  const detail::JointLayout layout = detail::joint_layout(problem);
  JointProblem moved = problem;
  for (size_t c = 0; c < moved.cameras.size(); ++c) {
    detail::JointCamera& camera = moved.cameras[c];
    const int k = static_cast<int>(camera.basis.cols());
    camera.camera.params += camera.basis * z.segment(layout.offset[c], k);
    if (layout.pose_offset[c] >= 0) {
      camera.T_cam_ref = SE3::exp(z.segment<6>(layout.pose_offset[c])) * camera.T_cam_ref;
    }
  }
  for (size_t f = 0; f < moved.frames.size(); ++f) {
    moved.frames[f].T_ref_board =
        SE3::exp(z.segment<6>(layout.size + 6 * static_cast<int>(f))) * moved.frames[f].T_ref_board;
  }
  std::vector<double> r;
  std::vector<Eigen::Vector2d> per_point;
  for (const detail::JointFrame& frame : moved.frames) {
    for (const detail::JointObservation& o : frame.observations) {
      detail::observation_ssr(moved, frame, o, &per_point);
      for (size_t i = 0; i < per_point.size(); ++i) {
        if (!o.inlier[i]) continue;
        r.push_back(-per_point[i].x());  // observation_ssr gives observed - projected
        r.push_back(-per_point[i].y());
      }
    }
  }
  return Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

// The full Jacobian by central differences, a step per unknown of 1e-6 of its scale.
Eigen::MatrixXd numeric_jacobian(const JointProblem& problem, int num_unknowns) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(num_unknowns);
  const Eigen::VectorXd r0 = residuals_at(problem, zero);
  Eigen::MatrixXd J(r0.size(), num_unknowns);
  const detail::JointLayout layout = detail::joint_layout(problem);
  for (int j = 0; j < num_unknowns; ++j) {
    double scale = 1.0;
    for (size_t c = 0; c < problem.cameras.size(); ++c) {
      const int k = static_cast<int>(problem.cameras[c].basis.cols());
      if (j >= layout.offset[c] && j < layout.offset[c] + k) {
        const Eigen::VectorXd column = problem.cameras[c].basis.col(j - layout.offset[c]);
        scale = std::max(1e-3, (column.cwiseAbs().array() *
                                problem.cameras[c].camera.params.cwiseAbs().array()).maxCoeff());
      }
    }
    const double h = 1e-6 * scale;
    Eigen::VectorXd plus = zero, minus = zero;
    plus[j] = h;
    minus[j] = -h;
    J.col(j) = (residuals_at(problem, plus) - residuals_at(problem, minus)) / (2.0 * h);
  }
  return J;
}

void expect_schur_complement(const JointProblem& problem) {
  const detail::JointLayout layout = detail::joint_layout(problem);
  const int size = layout.size;
  const int frames = static_cast<int>(problem.frames.size());
  const int unknowns = size + 6 * frames;
  const Eigen::VectorXd r = residuals_at(problem, Eigen::VectorXd::Zero(unknowns));
  const Eigen::MatrixXd J = numeric_jacobian(problem, unknowns);
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * r;
  const Eigen::MatrixXd H_ff = H.bottomRightCorner(6 * frames, 6 * frames);
  const Eigen::MatrixXd H_xf = H.topRightCorner(size, 6 * frames);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_ff);
  const Eigen::MatrixXd S = H.topLeftCorner(size, size) - H_xf * ldlt.solve(H_xf.transpose());
  const Eigen::VectorXd b = g.head(size) - H_xf * ldlt.solve(g.tail(6 * frames));

  const detail::JointSystem system = detail::joint_system(problem, 1, true, true);
  ASSERT_TRUE(system.ok);
  EXPECT_NEAR(system.ssr, r.squaredNorm(), 1e-12 * system.ssr);
  // Jacobi-scaled: the parameters differ in scale by 1e6.
  const Eigen::VectorXd d = S.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled_difference = d.asDiagonal() * (system.S - S) * d.asDiagonal();
  EXPECT_LT(scaled_difference.cwiseAbs().maxCoeff(), 1e-6) << "S\n" << scaled_difference;
  EXPECT_LT((d.asDiagonal() * (system.b - b)).norm(), 1e-6 * (d.asDiagonal() * b).norm());
  // Each camera's part: sum_c R_c = S, and the frames' degrees of freedom shared out.
  Eigen::MatrixXd sum_R = Eigen::MatrixXd::Zero(size, size);
  double leverage = 0.0;
  for (size_t c = 0; c < problem.cameras.size(); ++c) {
    sum_R += system.R[c];
    leverage += system.frame_leverage[c];
  }
  EXPECT_LT((d.asDiagonal() * (sum_R - system.S) * d.asDiagonal()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(leverage, 6.0 * frames, 1e-9 * frames);
  // The frames' blocks, for the back-substitution.
  ASSERT_EQ(system.frames.size(), problem.frames.size());
  for (int f = 0; f < frames; ++f) {
    const Eigen::Matrix<double, 6, 6> block = H_ff.block<6, 6>(6 * f, 6 * f);
    const Eigen::Matrix<double, 6, 6> reconstructed = system.frames[f].H_ff.reconstructedMatrix();
    EXPECT_LT((reconstructed - block).cwiseAbs().maxCoeff(), 1e-6 * block.cwiseAbs().maxCoeff()) << f;
    const Eigen::MatrixXd difference = system.frames[f].H_xf - H_xf.middleCols(6 * f, 6);
    EXPECT_LT(difference.cwiseAbs().maxCoeff(), 1e-6 * H_xf.middleCols(6 * f, 6).cwiseAbs().maxCoeff()) << f;
  }
}

TEST(JointTest, OneCamerasReducedSystemIsTheSchurComplementOfTheNormalEquations) {
  const Fixture fixture = make_fixture(true);
  ASSERT_EQ(fixture.problem.cameras.size(), 1u);
  ASSERT_GE(fixture.problem.frames.size(), 5u);
  expect_schur_complement(fixture.problem);
}

TEST(JointTest, ARigsReducedSystemIsTheSchurComplementOfTheNormalEquations) {
  const Fixture fixture = make_fixture(false);
  ASSERT_EQ(fixture.problem.cameras.size(), 2u);
  size_t shared = 0, alone = 0;
  for (const detail::JointFrame& frame : fixture.problem.frames) {
    (frame.observations.size() == 2 ? shared : alone) += 1;
  }
  ASSERT_GT(shared, 0u);
  ASSERT_GT(alone, 0u) << "partial overlap: some frames seen by one camera only";
  expect_schur_complement(fixture.problem);
}

// mrcal's mean-pcam block of each camera (covariance.h: camera_frame_covariance) against
// the dense (J^T J)^-1 carried through the map from the unknowns to [the camera's
// parameters; the mean over its views of the perturbation of T_cam_board], for the one
// camera and for both cameras of a rig (the second with a T_cam_ref of its own).
TEST(JointTest, MeanPcamBlockIsTheDenseCovarianceOfTheCamerasMeanBoardPose) {
  for (const bool one_camera : {true, false}) {
    SCOPED_TRACE(one_camera ? "one camera" : "two cameras");
    const Fixture fixture = make_fixture(one_camera);
    const JointProblem& problem = fixture.problem;
    const detail::JointLayout layout = detail::joint_layout(problem);
    const int size = layout.size;
    const int frames = static_cast<int>(problem.frames.size());
    const int unknowns = size + 6 * frames;
    const Eigen::MatrixXd J = numeric_jacobian(problem, unknowns);
    const Eigen::MatrixXd H_inv = (J.transpose() * J).inverse();
    const detail::JointSystem system = detail::joint_system(problem, 1, true);
    ASSERT_TRUE(system.ok);
    const Eigen::MatrixXd S_inv = system.S.inverse();
    for (size_t c = 0; c < problem.cameras.size(); ++c) {
      SCOPED_TRACE(c);
      const detail::JointCamera& camera = problem.cameras[c];
      const int n = static_cast<int>(camera.basis.rows()), k = static_cast<int>(camera.basis.cols());
      // The map A: z -> [params (B x_c); t = P x + sum_f Ad delta_f / N_c].
      Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Identity();
      if (!camera.reference) {
        const Eigen::Matrix3d R = camera.T_cam_ref.rotation();
        Ad.setZero();
        Ad.topLeftCorner<3, 3>() = R;
        Ad.topRightCorner<3, 3>() = skew(camera.T_cam_ref.translation()) * R;
        Ad.bottomRightCorner<3, 3>() = R;
      }
      std::vector<int> seen;
      for (int f = 0; f < frames; ++f) {
        for (const detail::JointObservation& o : problem.frames[static_cast<size_t>(f)].observations) {
          if (o.camera == static_cast<int>(c)) seen.push_back(f);
        }
      }
      ASSERT_FALSE(seen.empty());
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 6, unknowns);
      A.block(0, layout.offset[c], n, k) = camera.basis;
      if (layout.pose_offset[c] >= 0) A.block<6, 6>(n, layout.pose_offset[c]).setIdentity();
      for (int f : seen) A.block<6, 6>(n, size + 6 * f) += Ad / static_cast<double>(seen.size());
      const Eigen::MatrixXd dense = A * H_inv * A.transpose();
      const Eigen::MatrixXd block = detail::camera_frame_covariance(problem, system, S_inv, layout, camera.basis, c);
      ASSERT_EQ(block.rows(), n + 6);
      // Relative to each entry's scale sqrt(C_ii C_jj).
      double worst = 0.0;
      for (int i = 0; i < n + 6; ++i) {
        for (int j = 0; j < n + 6; ++j) {
          const double scale = std::sqrt(dense(i, i) * dense(j, j));
          if (scale > 0.0) worst = std::max(worst, std::abs(block(i, j) - dense(i, j)) / scale);
        }
      }
      // The dense inverse of the numeric J^T J is good to about 5e-5 here (the second
      // camera's pose entries); Ad's translation term with the wrong sign gives 0.79.
      EXPECT_LT(worst, 2e-4);
    }
  }
}

// From the same start, Gauss-Newton on the reduced system and Ceres' Levenberg-Marquardt
// on the same problem end at the same minimum, for one camera and for two.
TEST(JointTest, GaussNewtonAndCeresEndAtTheSameMinimum) {
  for (const bool one_camera : {true, false}) {
    SCOPED_TRACE(one_camera ? "one camera" : "two cameras");
    Fixture fixture = make_fixture(one_camera);
    CalibrationOptions solver;
    solver.num_threads = 1;
    JointProblem by_gauss_newton = fixture.problem;
    std::optional<detail::JointSystem> final_system;
    int iterations = 0;
    ASSERT_TRUE(detail::joint_gauss_newton(solver, &by_gauss_newton, &final_system, &iterations));
    EXPECT_GT(iterations, 1);
    ASSERT_TRUE(final_system.has_value());
    JointProblem by_ceres = fixture.problem;
    {
      detail::JointRefinement refinement(solver, &by_ceres);
      const ceres::Solver::Summary summary = refinement.solve(true);
      ASSERT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
    }
    const double ssr_gn = detail::joint_ssr(by_gauss_newton), ssr_ceres = detail::joint_ssr(by_ceres);
    EXPECT_NEAR(ssr_gn, ssr_ceres, 1e-10 * ssr_ceres);
    // Every unknown within 1e-4 of its standard deviation (sigma^2 S^-1, sigma from the SSR).
    const detail::JointSystem system = detail::joint_system(by_gauss_newton, 1, true);
    const Eigen::MatrixXd covariance = system.S.inverse();
    const double dof = 2.0 * detail::joint_inliers(by_gauss_newton) - system.S.rows() -
                       6.0 * static_cast<double>(by_gauss_newton.frames.size());
    const Eigen::VectorXd sd = (covariance.diagonal() * (ssr_gn / dof)).cwiseSqrt();
    const detail::JointLayout layout = detail::joint_layout(by_gauss_newton);
    for (size_t c = 0; c < by_gauss_newton.cameras.size(); ++c) {
      const detail::JointCamera& a = by_gauss_newton.cameras[c];
      const detail::JointCamera& b = by_ceres.cameras[c];
      const Eigen::VectorXd dx = a.basis.transpose() * (a.camera.params - b.camera.params);
      for (int i = 0; i < dx.size(); ++i) {
        EXPECT_LT(std::abs(dx[i]), 1e-4 * sd[layout.offset[c] + i]) << "camera " << c << " direction " << i;
      }
      if (layout.pose_offset[c] >= 0) {
        const Vector6d d = (a.T_cam_ref * b.T_cam_ref.inverse()).log();
        for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(d[i]), 1e-4 * sd[layout.pose_offset[c] + i]);
      }
    }
  }
}

}  // namespace
}  // namespace camcalib
