// calibrate_rig() on synthetic rigs with truth: exact recovery without noise (stereo, a
// chain of three cameras of different models and image sizes), the truth within 3
// standard deviations with noise, the reported standard deviations of T_cam_ref against
// the spread over repeated noise draws, a rig of one camera is calibrate(), and the
// failures (cameras not connected, malformed input).
#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <random>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "camcalib/rig.h"
#include "camcalib/uncertainty.h"
#include "pipeline/cost.h"
#include "pipeline/rig_cost.h"
#include "support/synthetic.h"
#include "support/synthetic_rig.h"

namespace camcalib {
namespace {

using testing::make_rig;
using testing::rig_camera;
using testing::SyntheticRig;
using testing::SyntheticRigOptions;

// T_cam_ref of a camera centred at `centre` (reference frame), turned by `yaw` degrees.
SE3 camera_at(const Eigen::Vector3d& centre, double yaw) {
  return testing::yawed(yaw, centre).inverse();
}

RigOptions rig_options(const SyntheticRig& rig) {
  RigOptions options;
  options.cameras.clear();
  for (const Camera& camera : rig.cameras) {
    CalibrationOptions o;
    o.model = camera.model();
    o.image_width = camera.image_width();
    o.image_height = camera.image_height();
    o.num_threads = 1;
    if (camera.model() == CameraModel::kKb4) o.coefficients = std::vector<std::string>{"k1", "k2"};
    options.cameras.push_back(o);
  }
  return options;
}

SyntheticRig stereo(const SyntheticRigOptions& so) {
  return make_rig({rig_camera(0), rig_camera(1)},
                  {SE3(), camera_at(Eigen::Vector3d(5.0, 0.1, -0.2), -28.0)}, so);
}

double pose_error(const SE3& a, const SE3& b) {
  const SE3 d = a * b.inverse();
  return std::max(d.log().norm(), (a.translation() - b.translation()).norm());
}

void expect_exact(const SyntheticRig& rig, const RigResult& result) {
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.cameras.size(), rig.cameras.size());
  EXPECT_LT(result.rms_px, 1e-6);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& fitted = result.cameras[c].calibration.camera;
    const CameraParams& truth = rig.cameras[c].params();
    for (int i = 0; i < fitted.num_params(); ++i) {
      EXPECT_NEAR(fitted.params()[i], truth[i], 1e-7 * std::max(1.0, std::abs(truth[i])))
          << "camera " << c << " " << fitted.param_name(i);
    }
    EXPECT_LT(pose_error(result.cameras[c].T_cam_ref, rig.T_cam_ref[c]), 1e-8) << "camera " << c;
  }
  for (size_t f = 0; f < rig.T_ref_board.size(); ++f) {
    ASSERT_TRUE(result.frames[f].used);
    EXPECT_LT(pose_error(result.frames[f].T_ref_board, rig.T_ref_board[f]), 1e-7) << "frame " << f;
  }
}

TEST(RigCostTest, JacobiansMatchNumericDifferentiation) {
  const Camera camera = rig_camera(2);  // kb4: every parameter matters
  const std::vector<Eigen::Vector2d> board = {{0.0, 0.0}, {1.0, 0.5}, {-0.7, 1.2}};
  const std::vector<Eigen::Vector2d> image = {{500.0, 500.0}, {530.0, 520.0}, {480.0, 560.0}};
  const RigViewCost cost(camera.model(), board, image);
  std::vector<double> params(camera.params().data(), camera.params().data() + camera.num_params());
  std::array<double, 7> T_cam_ref{}, T_ref_board{};
  SE3(so3_exp(Eigen::Vector3d(0.1, -0.2, 0.05)), Eigen::Vector3d(-0.4, 0.1, 0.2))
      .to_parameters(T_cam_ref.data());
  SE3(so3_exp(Eigen::Vector3d(0.3, 0.2, -0.1)), Eigen::Vector3d(0.2, -0.3, 6.0))
      .to_parameters(T_ref_board.data());
  const SE3Manifold se3;
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, &se3, &se3};
  ceres::NumericDiffOptions numeric;
  ceres::GradientChecker checker(&cost, &manifolds, numeric);
  const double* parameters[] = {params.data(), T_cam_ref.data(), T_ref_board.data()};
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(parameters, 1e-5, &results)) << results.error_log;
}

// The rig's cost is the single camera's at T_cam_board = T_cam_ref * T_ref_board: the same
// residuals, bit for bit, and the composition's Jacobians against central differences.
TEST(RigCostTest, IsTheSingleCameraCostAtTheComposedPose) {
  const Camera camera = rig_camera(1);
  const std::vector<Eigen::Vector2d> board = {{0.0, 0.0}, {1.0, 0.5}, {-0.7, 1.2}};
  const std::vector<Eigen::Vector2d> image = {{500.0, 500.0}, {530.0, 520.0}, {480.0, 560.0}};
  const SE3 T_cam_ref(so3_exp(Eigen::Vector3d(0.1, -0.2, 0.05)), Eigen::Vector3d(-0.4, 0.1, 0.2));
  const SE3 T_ref_board(so3_exp(Eigen::Vector3d(0.3, 0.2, -0.1)), Eigen::Vector3d(0.2, -0.3, 6.0));
  std::array<double, 7> a{}, b{}, composed{}, expected{};
  T_cam_ref.to_parameters(a.data());
  T_ref_board.to_parameters(b.data());
  Eigen::Matrix<double, 7, 7, Eigen::RowMajor> J_a, J_b;
  compose_pose_parameters(a.data(), b.data(), composed.data(), J_a.data(), J_b.data());
  (T_cam_ref * T_ref_board).to_parameters(expected.data());
  const double sign = composed[3] * expected[3] < 0.0 ? -1.0 : 1.0;  // q and -q
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(composed[i], (i < 4 ? sign : 1.0) * expected[i], 1e-14) << i;
  }
  // The composition is a polynomial in the 7-vectors: central differences are exact to
  // rounding, off the unit sphere too.
  const double h = 1e-6;
  for (int j = 0; j < 7; ++j) {
    for (int which = 0; which < 2; ++which) {
      std::array<double, 7> plus_a = a, minus_a = a, plus_b = b, minus_b = b;
      (which == 0 ? plus_a : plus_b)[j] += h;
      (which == 0 ? minus_a : minus_b)[j] -= h;
      std::array<double, 7> plus{}, minus{};
      compose_pose_parameters(plus_a.data(), plus_b.data(), plus.data(), nullptr, nullptr);
      compose_pose_parameters(minus_a.data(), minus_b.data(), minus.data(), nullptr, nullptr);
      for (int i = 0; i < 7; ++i) {
        EXPECT_NEAR((which == 0 ? J_a : J_b)(i, j), (plus[i] - minus[i]) / (2.0 * h), 1e-8)
            << (which == 0 ? "T_ab" : "T_bc") << " d" << i << "/d" << j;
      }
    }
  }
  const RigViewCost rig_cost(camera.model(), board, image);
  const ViewReprojectionCost view_cost(camera.model(), board, image);
  const double* rig_parameters[] = {camera.params().data(), a.data(), b.data()};
  const double* view_parameters[] = {camera.params().data(), composed.data()};
  std::vector<double> rig_residuals(6), view_residuals(6);
  ASSERT_TRUE(rig_cost.Evaluate(rig_parameters, rig_residuals.data(), nullptr));
  ASSERT_TRUE(view_cost.Evaluate(view_parameters, view_residuals.data(), nullptr));
  EXPECT_EQ(rig_residuals, view_residuals);
}

TEST(RigTest, StereoExactRecoveryWithoutNoise) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  const SyntheticRig rig = stereo(so);
  // Partial overlap: some frames are seen by one camera only.
  ASSERT_LT(rig.clean.cameras[1].frames.size(), rig.T_ref_board.size());
  ASSERT_LT(rig.clean.cameras[0].frames.size(), rig.T_ref_board.size());
  expect_exact(rig, calibrate_rig(rig.clean, rig_options(rig)));
}

TEST(RigTest, CornersNumberedFromTheOtherEndAreRenumberedAndAMismatchedViewDropped) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  const SyntheticRig rig = stereo(so);
  RigObservations data = rig.clean;
  // Camera 1's views of frames camera 0 also saw.
  std::vector<size_t> shared;
  for (size_t k = 0; k < data.cameras[1].frames.size(); ++k) {
    const int f = data.cameras[1].frames[k];
    const auto& frames0 = data.cameras[0].frames;
    if (std::find(frames0.begin(), frames0.end(), f) != frames0.end() &&
        data.cameras[1].views[k].board_points.size() == static_cast<size_t>(so.rows * so.cols)) {
      shared.push_back(k);
    }
  }
  ASSERT_GE(shared.size(), 8u);
  // Two views numbered from the other end (the 8 x 11 grid turned 180 degrees maps onto
  // itself: reversing a full grid's order is the turn) ...
  for (size_t k : {shared[1], shared[4]}) {
    std::reverse(data.cameras[1].views[k].image_points.begin(),
                 data.cameras[1].views[k].image_points.end());
  }
  // ... and one whose pixels are those of another of its views: a consistent view of the
  // board, but not where the rig puts it.
  data.cameras[1].views[shared[6]].image_points = data.cameras[1].views[shared[2]].image_points;
  const RigResult result = calibrate_rig(data, rig_options(rig));
  expect_exact(rig, result);
  const auto has = [&](const std::string& needle) {
    for (const std::string& w : result.warnings) {
      if (w.find(needle) != std::string::npos) return true;
    }
    return false;
  };
  for (size_t k : {shared[1], shared[4]}) {
    const std::string frame = data.frame_names[static_cast<size_t>(data.cameras[1].frames[k])];
    EXPECT_TRUE(has("camera " + data.cameras[1].name + ", frame " + frame + ": the corners were numbered"))
        << frame;
    EXPECT_TRUE(result.cameras[1].calibration.views[k].used);
  }
  const std::string dropped = data.frame_names[static_cast<size_t>(data.cameras[1].frames[shared[6]])];
  EXPECT_TRUE(has("camera " + data.cameras[1].name + ", frame " + dropped + ": the board pose disagrees"));
  EXPECT_FALSE(result.cameras[1].calibration.views[shared[6]].used);
  // The solo runs' warnings (coverage) as on the clean data, plus these three.
  EXPECT_EQ(result.warnings.size(), calibrate_rig(rig.clean, rig_options(rig)).warnings.size() + 3);
}

// A view the solo calibration drops (most of its points off) keeps its points out of the
// camera's counts: num_points_all = num_points + num_outliers over the used views.
TEST(RigTest, DroppedViewsAreInNoPointCount) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  so.noise_px = 0.3;
  const SyntheticRig rig = stereo(so);
  RigObservations data = rig.noisy;
  std::vector<Eigen::Vector2d>& image = data.cameras[1].views[3].image_points;
  for (size_t i = 0; i < image.size() * 7 / 10; ++i) image[i] += Eigen::Vector2d(40.0 + i, -30.0);
  const RigResult result = calibrate_rig(data, rig_options(rig));
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_FALSE(result.cameras[1].calibration.views[3].used);
  ASSERT_GT(result.cameras[1].calibration.views[3].num_outliers, 0);
  int total = 0;
  for (const RigCameraResult& camera : result.cameras) {
    const CalibrationResult& c = camera.calibration;
    int points = 0, outliers = 0, used = 0;
    for (const ViewResult& v : c.views) {
      if (!v.used) continue;
      ++used;
      points += static_cast<int>(v.residuals.size());
      outliers += v.num_outliers;
    }
    EXPECT_EQ(c.num_outliers, outliers) << camera.name;
    EXPECT_EQ(c.num_points_all, points) << camera.name;
    EXPECT_EQ(c.num_points_all, c.num_points + c.num_outliers) << camera.name;
    EXPECT_EQ(c.num_used_views, used) << camera.name;
    total += c.num_points;
  }
  EXPECT_EQ(result.num_points, total);
}

// The joint solve (Gauss-Newton on the reduced system) stops at the minimum Ceres finds:
// a Ceres problem of the same costs, started at calibrate_rig()'s answer and solved to
// tight tolerances, moves no parameter by more than 1e-6 of its standard deviation.
TEST(RigTest, JointSolveEndsAtTheLeastSquaresMinimum) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  so.noise_px = 0.3;
  const SyntheticRig rig = stereo(so);
  RigOptions options = rig_options(rig);
  for (CalibrationOptions& o : options.cameras) o.reject_outliers = false;
  const RigResult result = calibrate_rig(rig.noisy, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_NE(result.cameras[1].calibration.solver_message.find("Gauss-Newton"), std::string::npos)
      << result.cameras[1].calibration.solver_message;

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  SE3Manifold se3;
  std::vector<CameraParams> params;
  for (const RigCameraResult& c : result.cameras) params.push_back(c.calibration.camera.params());
  std::array<double, 7> T_cam_ref{};
  result.cameras[1].T_cam_ref.to_parameters(T_cam_ref.data());
  std::vector<std::array<double, 7>> frames(result.frames.size());
  std::deque<ViewReprojectionCost> reference_costs;
  std::deque<RigViewCost> rig_costs;
  for (size_t c = 0; c < 2; ++c) {
    const RigCameraObservations& camera = rig.noisy.cameras[c];
    for (size_t k = 0; k < camera.views.size(); ++k) {
      const size_t f = static_cast<size_t>(camera.frames[k]);
      ASSERT_TRUE(result.frames[f].used);
      result.frames[f].T_ref_board.to_parameters(frames[f].data());
      const View& view = camera.views[k];
      if (c == 0) {
        reference_costs.emplace_back(rig.cameras[c].model(), view.board_points, view.image_points);
        problem.AddResidualBlock(&reference_costs.back(), nullptr, params[c].data(), frames[f].data());
      } else {
        rig_costs.emplace_back(rig.cameras[c].model(), view.board_points, view.image_points);
        problem.AddResidualBlock(&rig_costs.back(), nullptr, params[c].data(), T_cam_ref.data(),
                                 frames[f].data());
      }
      problem.SetManifold(frames[f].data(), &se3);
    }
  }
  problem.SetManifold(T_cam_ref.data(), &se3);
  std::vector<std::unique_ptr<ceres::SubsetManifold>> no_skew;
  for (size_t c = 0; c < 2; ++c) {
    no_skew.push_back(std::make_unique<ceres::SubsetManifold>(static_cast<int>(params[c].size()),
                                                              std::vector<int>{kSkew}));
    problem.SetManifold(params[c].data(), no_skew.back().get());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.function_tolerance = 1e-15;
  solver.gradient_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-12;
  solver.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  for (size_t c = 0; c < 2; ++c) {
    const CalibrationResult& cal = result.cameras[c].calibration;
    for (int i = 0; i < cal.camera.num_params(); ++i) {
      if (!cal.estimated[static_cast<size_t>(i)]) continue;
      EXPECT_LT(std::abs(params[c][i] - cal.camera.params()[i]), 1e-6 * cal.std_dev[i])
          << "camera " << c << " " << cal.camera.param_name(i);
    }
  }
  const SE3 moved = SE3::from_parameters(T_cam_ref.data());
  const Eigen::Vector3d dphi =
      so3_log(moved.quaternion() * result.cameras[1].T_cam_ref.quaternion().conjugate());
  const Eigen::Vector3d dt = moved.translation() - result.cameras[1].T_cam_ref.translation();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(dphi[i]) * 180.0 / M_PI, 1e-6 * result.cameras[1].T_cam_ref_std_dev[i]) << i;
    EXPECT_LT(std::abs(dt[i]), 1e-6 * result.cameras[1].T_cam_ref_std_dev[3 + i]) << i;
  }
}

// The joint solve's passes over the frames run in fixed chunks of frames on all cores
// (num_threads 0; Ceres then stays on one): the same bits as on one thread.
TEST(RigTest, SameBitsOnAnyNumberOfThreads) {
  SyntheticRigOptions so;
  so.num_frames = 70;  // Three chunks of frames.
  so.rows = 5;
  so.cols = 7;
  so.noise_px = 0.3;
  const SyntheticRig rig = stereo(so);
  RigOptions one = rig_options(rig), all = one;
  for (CalibrationOptions& o : all.cameras) o.num_threads = 0;
  const RigResult a = calibrate_rig(rig.noisy, one);
  const RigResult b = calibrate_rig(rig.noisy, all);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(b.ok()) << b.message;
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(a.cameras[c].calibration.camera.params(), b.cameras[c].calibration.camera.params());
    EXPECT_EQ(a.cameras[c].calibration.std_dev, b.cameras[c].calibration.std_dev);
    EXPECT_EQ(a.cameras[c].T_cam_ref.matrix(), b.cameras[c].T_cam_ref.matrix());
    EXPECT_EQ(a.cameras[c].T_cam_ref_covariance, b.cameras[c].T_cam_ref_covariance);
  }
  EXPECT_EQ(a.rms_px, b.rms_px);
}

// Each camera's result carries the rig's noise, not its solo run's, and no mean-pcam block
// (the solo one was of other board units and another fit): projection_uncertainty() says
// not available.
TEST(RigTest, CamerasCarryTheRigsNoiseAndUncertainty) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  so.noise_px = 0.3;
  so.square = 25.0;  // A board unit that is not 1.
  const SyntheticRig rig = stereo(so);
  const RigResult result = calibrate_rig(rig.noisy, rig_options(rig));
  ASSERT_TRUE(result.ok()) << result.message;
  // Each camera's sigma_c^2 from the joint solve. The expected SSRs add up to
  // sum_c sigma_c^2 dof_c, the dof_c adding up to 2 N - p: the pooled SSR / (2N - p) is a
  // weighted mean of the sigma_c^2, between the smallest and the largest.
  double ssr = 0.0, low = 1e300, high = 0.0;
  for (const RigCameraResult& camera : result.cameras) {
    const CalibrationResult& c = camera.calibration;
    EXPECT_GT(c.pixel_noise_px, 0.2) << camera.name;
    EXPECT_LT(c.pixel_noise_px, 0.4) << camera.name;
    // Each camera's mean-pcam block in the rig, for its projection uncertainty.
    ASSERT_EQ(c.camera_frame_covariance.rows(), c.camera.num_params() + 6) << camera.name;
    const ProjectionUncertainty u =
        projection_uncertainty(c, Eigen::Vector2d(c.camera.params()[kCx], c.camera.params()[kCy]), 1000.0);
    EXPECT_TRUE(u.ok) << camera.name;
    EXPECT_GT(u.worst_sigma_px, 0.0) << camera.name;
    EXPECT_LT(u.worst_sigma_px, 1.0) << camera.name;
    ssr += c.rms_px * c.rms_px * c.num_points;
    low = std::min(low, c.pixel_noise_px * c.pixel_noise_px);
    high = std::max(high, c.pixel_noise_px * c.pixel_noise_px);
  }
  const double pooled = ssr / (2.0 * result.num_points - result.num_free_parameters);
  EXPECT_GE(pooled, low * (1.0 - 1e-9));
  EXPECT_LE(pooled, high * (1.0 + 1e-9));
  const CalibrationResult alone = calibrate(rig.noisy.cameras[1].views, rig_options(rig).cameras[1]);
  ASSERT_TRUE(alone.ok());
  EXPECT_GT(alone.camera_frame_covariance.size(), 0);
  EXPECT_NE(result.cameras[1].calibration.pixel_noise_px, alone.pixel_noise_px);
}

// A double-sphere camera whose minimum is at xi = 0 (the truth here): S is singular
// whatever the views (calibrate() holds xi for the covariance); the rig does the same
// instead of failing: xi's standard deviation 0, a warning naming the camera.
TEST(RigTest, DoubleSphereAtXiZeroHoldsXiForTheCovariance) {
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kDoubleSphere).num_params);
  p[kFx] = 500.0;
  p[kFy] = 498.0;
  p[kCx] = 512.0;
  p[kCy] = 500.0;
  p[DoubleSphereModel::kXi] = 0.0;
  p[DoubleSphereModel::kAlpha] = 0.58;
  SyntheticRigOptions so;
  so.num_frames = 24;
  const SyntheticRig rig = make_rig({rig_camera(0), Camera(CameraModel::kDoubleSphere, p, 1024, 1000)},
                                    {SE3(), camera_at(Eigen::Vector3d(5.0, 0.1, -0.2), -28.0)}, so);
  const RigResult result = calibrate_rig(rig.clean, rig_options(rig));
  ASSERT_TRUE(result.ok()) << result.message;
  const CalibrationResult& ds = result.cameras[1].calibration;
  EXPECT_LT(std::abs(ds.camera.params()[DoubleSphereModel::kXi]), 1e-3);
  EXPECT_EQ(ds.std_dev[DoubleSphereModel::kXi], 0.0);
  bool warned = false;
  for (const std::string& w : result.warnings) {
    warned = warned || w.find("camera " + rig.clean.cameras[1].name + ": xi ended at") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  EXPECT_LT(pose_error(result.cameras[1].T_cam_ref, rig.T_cam_ref[1]), 1e-6);
  // S is singular at xi = 0. Without noise the fit with xi held (outliers.cc, the settle)
  // cannot show the cost rising (its second differences are at rounding level) and is
  // refused; Gauss-Newton gives up on the singular S and Ceres' damped steps reach the
  // minimum. (With noise, the settle takes it.)
  EXPECT_EQ(ds.solver_message.find("Gauss-Newton"), std::string::npos) << ds.solver_message;
}

// Camera 1's first view of a frame camera 0 also saw (its views' count if none).
size_t first_shared_view(const RigObservations& data) {
  size_t k = 0;
  for (; k < data.cameras[1].frames.size(); ++k) {
    const auto& frames0 = data.cameras[0].frames;
    if (std::find(frames0.begin(), frames0.end(), data.cameras[1].frames[k]) != frames0.end()) break;
  }
  return k;
}

// A view the solo fit explains (its pose absorbs a 4 px shift of every corner) but the
// rig does not (the frame's pose is the other camera's): mostly outliers in the joint
// solve, dropped as calibrate() drops one, with a warning naming camera and frame.
TEST(RigTest, ViewMostlyOutliersInTheJointSolveIsDropped) {
  // At 0.3 px the shifted view pulls the shared frame's pose and so both cameras' first
  // sigma: the threshold is taken again from the first fit on the inliers (outliers.cc).
  // (Seed 2 at 0.3 px is not dropped: the frame's pose settles between the two views, each
  // with under half its points beyond the threshold; it is warned about, below.)
  for (const auto& [noise, seed] : std::vector<std::pair<double, unsigned>>{{0.2, 1u}, {0.3, 1u}, {0.3, 3u}}) {
    SCOPED_TRACE(::testing::Message() << noise << " px, seed " << seed);
    SyntheticRigOptions so;
    so.num_frames = 24;
    so.noise_px = noise;
    so.seed = seed;
    const SyntheticRig rig = stereo(so);
    RigObservations data = rig.noisy;
    const size_t k = first_shared_view(data);
    ASSERT_LT(k, data.cameras[1].frames.size());
    for (Eigen::Vector2d& p : data.cameras[1].views[k].image_points) p += Eigen::Vector2d(4.0, 0.0);
    const RigResult result = calibrate_rig(data, rig_options(rig));
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_FALSE(result.cameras[1].calibration.views[k].used);
    const std::string needle = "camera " + data.cameras[1].name + ", frame " +
                               data.frame_names[static_cast<size_t>(data.cameras[1].frames[k])] + " dropped: ";
    bool warned = false;
    for (const std::string& w : result.warnings) warned = warned || w.find(needle) != std::string::npos;
    EXPECT_TRUE(warned) << needle;
    const CalibrationResult& c = result.cameras[1].calibration;
    EXPECT_EQ(c.num_points_all, c.num_points + c.num_outliers);
    // No false outliers in the other camera, and the rig where it is.
    EXPECT_LT(result.cameras[0].calibration.num_outliers, 5);
    EXPECT_LT(pose_error(result.cameras[1].T_cam_ref, rig.T_cam_ref[1]), 0.05);
  }
}

// The shifted view that rejection does not drop (seed 2 above): the view fits the rig much
// worse than alone over all its points, and a warning names its camera and frame.
TEST(RigTest, AViewThatFitsTheRigMuchWorseThanAloneIsWarnedAbout) {
  SyntheticRigOptions so;
  so.num_frames = 24;
  so.noise_px = 0.3;
  so.seed = 2;
  const SyntheticRig rig = stereo(so);
  RigObservations data = rig.noisy;
  const size_t k = first_shared_view(data);
  ASSERT_LT(k, data.cameras[1].frames.size());
  const std::string frame = data.frame_names[static_cast<size_t>(data.cameras[1].frames[k])];
  // Without the shift: no such warning.
  const RigResult clean = calibrate_rig(data, rig_options(rig));
  ASSERT_TRUE(clean.ok()) << clean.message;
  for (const std::string& w : clean.warnings) EXPECT_EQ(w.find("much worse than alone"), std::string::npos) << w;
  for (Eigen::Vector2d& p : data.cameras[1].views[k].image_points) p += Eigen::Vector2d(4.0, 0.0);
  const RigResult result = calibrate_rig(data, rig_options(rig));
  ASSERT_TRUE(result.ok()) << result.message;
  bool warned = false;
  for (const std::string& w : result.warnings) {
    warned = warned || (w.find("much worse than alone") != std::string::npos &&
                        w.find("frame " + frame + " (") != std::string::npos);
  }
  EXPECT_TRUE(result.cameras[1].calibration.views[k].used);
  EXPECT_TRUE(warned) << "frame " << frame;
}

TEST(RigTest, ChainOfDifferentModelsExactRecoveryWithoutNoise) {
  SyntheticRigOptions so;
  so.num_frames = 36;
  so.chain = true;
  const SyntheticRig rig =
      make_rig({rig_camera(0), rig_camera(1), rig_camera(2)},
               {SE3(), camera_at(Eigen::Vector3d(4.0, 0.0, 0.0), -10.0),
                camera_at(Eigen::Vector3d(9.0, -0.5, -1.0), -25.0)},
               so);
  // Camera 2 shares frames with camera 1 only.
  for (int f : rig.clean.cameras[2].frames) {
    for (int g : rig.clean.cameras[0].frames) ASSERT_NE(f, g);
  }
  ASSERT_GE(rig.clean.cameras[2].frames.size(), 8u);
  expect_exact(rig, calibrate_rig(rig.clean, rig_options(rig)));
}

SyntheticRig four_cameras(const SyntheticRigOptions& so) {
  return make_rig({rig_camera(0), rig_camera(1), rig_camera(0), rig_camera(1)},
                  {SE3(), camera_at(Eigen::Vector3d(4.0, 0.0, 0.0), -6.0),
                   camera_at(Eigen::Vector3d(0.0, 4.0, 0.0), 4.0),
                   camera_at(Eigen::Vector3d(4.0, 4.0, 0.5), -12.0)},
                  so);
}

TEST(RigTest, FourCamerasTruthWithinThreeStandardDeviations) {
  for (unsigned seed : {1u, 2u, 3u}) {
    SyntheticRigOptions so;
    so.num_frames = 40;
    so.noise_px = 0.3;
    so.seed = seed;
    const SyntheticRig rig = four_cameras(so);
    const RigResult result = calibrate_rig(rig.noisy, rig_options(rig));
    ASSERT_TRUE(result.ok()) << result.message;
    for (size_t c = 1; c < rig.cameras.size(); ++c) {
      const RigCameraResult& camera = result.cameras[c];
      // The error as [dphi; dt], as the covariance is.
      const Eigen::Vector3d dphi =
          so3_log(camera.T_cam_ref.quaternion() * rig.T_cam_ref[c].quaternion().conjugate());
      const Eigen::Vector3d dt = camera.T_cam_ref.translation() - rig.T_cam_ref[c].translation();
      for (int i = 0; i < 3; ++i) {
        const double sd_phi = std::sqrt(camera.T_cam_ref_covariance(i, i));
        const double sd_t = std::sqrt(camera.T_cam_ref_covariance(3 + i, 3 + i));
        ASSERT_GT(sd_phi, 0.0);
        ASSERT_GT(sd_t, 0.0);
        EXPECT_NEAR(sd_phi * 180.0 / M_PI, camera.T_cam_ref_std_dev[i], 1e-12);
        EXPECT_LT(std::abs(dphi[i]) / sd_phi, 3.0) << "seed " << seed << " camera " << c;
        EXPECT_LT(std::abs(dt[i]) / sd_t, 3.0) << "seed " << seed << " camera " << c;
      }
      for (int i = 0; i < camera.calibration.camera.num_params(); ++i) {
        if (!camera.calibration.estimated[static_cast<size_t>(i)]) continue;
        const double z = (camera.calibration.camera.params()[i] - rig.cameras[c].params()[i]) /
                         camera.calibration.std_dev[i];
        EXPECT_LT(std::abs(z), 4.5) << "seed " << seed << " camera " << c;
      }
    }
  }
}

// `clean` with Gaussian noise of noise_px[c] px per axis on every point of camera c (the
// draws in camera, view, point order, from `gauss` and `rng`, which carry on across calls).
RigObservations with_noise(const RigObservations& clean, const double* noise_px,
                           std::normal_distribution<double>* gauss, std::mt19937_64* rng) {
  RigObservations noisy = clean;
  for (size_t c = 0; c < noisy.cameras.size(); ++c) {
    for (auto& view : noisy.cameras[c].views) {
      for (auto& p : view.image_points) p += noise_px[c] * Eigen::Vector2d((*gauss)(*rng), (*gauss)(*rng));
    }
  }
  return noisy;
}

// Over repeated noise draws on one geometry, the spread of T_cam_ref's error against the
// standard deviation calibrate_rig() reports: within 10% pooled over the six components,
// 20% each (200 draws: the spread itself is known to about 5%). The two cameras' noise
// differs (0.25 and 0.6 px): each camera's intrinsics' standard deviations follow its own
// noise (fx, fy, cx, cy of each against their spread, the same tolerances), where one
// pooled sigma would overstate the first camera's by 1.7 and understate the second's.
TEST(RigTest, ExtrinsicStandardDeviationsMatchMonteCarloSpread) {
  SyntheticRigOptions so;
  so.num_frames = 12;
  so.rows = 6;
  so.cols = 8;
  const SyntheticRig rig = stereo(so);
  const RigOptions options = rig_options(rig);
  const int draws = 200;
  std::mt19937_64 rng(777);
  const double noise_px[] = {0.25, 0.6};
  std::normal_distribution<double> gauss(0.0, 1.0);
  Vector6d sum = Vector6d::Zero(), sum_sq = Vector6d::Zero(), reported = Vector6d::Zero();
  // fx fy cx cy of camera 0, then of camera 1.
  Eigen::Matrix<double, 8, 1> in_sum = Eigen::Matrix<double, 8, 1>::Zero(), in_sum_sq = in_sum,
                              in_reported = in_sum;
  for (int draw = 0; draw < draws; ++draw) {
    const RigObservations noisy = with_noise(rig.clean, noise_px, &gauss, &rng);
    const RigResult result = calibrate_rig(noisy, options);
    ASSERT_TRUE(result.ok()) << result.message;
    for (size_t c = 0; c < 2; ++c) {
      const CalibrationResult& cal = result.cameras[c].calibration;
      for (int i = 0; i < 4; ++i) {
        const double e = cal.camera.params()[i] - rig.cameras[c].params()[i];
        in_sum[4 * static_cast<int>(c) + i] += e;
        in_sum_sq[4 * static_cast<int>(c) + i] += e * e;
        in_reported[4 * static_cast<int>(c) + i] += cal.std_dev[i] / draws;
      }
    }
    const RigCameraResult& camera = result.cameras[1];
    Vector6d e;
    e << so3_log(camera.T_cam_ref.quaternion() * rig.T_cam_ref[1].quaternion().conjugate()),
        camera.T_cam_ref.translation() - rig.T_cam_ref[1].translation();
    sum += e;
    sum_sq += e.cwiseProduct(e);
    reported += camera.T_cam_ref_covariance.diagonal().cwiseSqrt() / draws;
  }
  double pooled = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double mean = sum[i] / draws;
    const double empirical = std::sqrt((sum_sq[i] - draws * mean * mean) / (draws - 1));
    const double ratio = empirical / reported[i];
    EXPECT_NEAR(ratio, 1.0, 0.2) << "component " << i << ": empirical " << empirical
                                  << ", reported " << reported[i];
    pooled += ratio / 6.0;
  }
  EXPECT_NEAR(pooled, 1.0, 0.1);
  for (int c = 0; c < 2; ++c) {
    double camera_pooled = 0.0;
    for (int i = 0; i < 4; ++i) {
      const int j = 4 * c + i;
      const double mean = in_sum[j] / draws;
      const double empirical = std::sqrt((in_sum_sq[j] - draws * mean * mean) / (draws - 1));
      const double ratio = empirical / in_reported[j];
      EXPECT_NEAR(ratio, 1.0, 0.2) << "camera " << c << " parameter " << i << ": empirical "
                                    << empirical << ", reported " << in_reported[j];
      camera_pooled += ratio / 4.0;
    }
    EXPECT_NEAR(camera_pooled, 1.0, 0.1) << "camera " << c;
  }
}

// Each camera's pixel_noise_px^2 is an unbiased estimate of its noise variance also when
// the noise differs: 0.2 and 1 px, small boards and few frames (where the noisier camera's
// pull on the shared frame poses shows most). Over 300 draws the mean of sigma_c^2 is within
// 4% of the truth (its spread is 12% a draw for camera 0, 0.7% for the mean of 300). The
// simpler SSR_c / dof_c put camera 0's at 1.35 times its truth here.
TEST(RigTest, UnequalNoiseIsEstimatedWithoutBias) {
  SyntheticRigOptions so;
  so.num_frames = 8;
  so.rows = 5;
  so.cols = 6;
  const SyntheticRig rig = stereo(so);
  RigOptions options = rig_options(rig);
  for (auto& camera : options.cameras) camera.reject_outliers = false;
  const int draws = 300;
  std::mt19937_64 rng(4242);
  const double noise_px[] = {0.2, 1.0};
  std::normal_distribution<double> gauss(0.0, 1.0);
  double mean_variance[2] = {0.0, 0.0};
  for (int draw = 0; draw < draws; ++draw) {
    const RigObservations noisy = with_noise(rig.clean, noise_px, &gauss, &rng);
    const RigResult result = calibrate_rig(noisy, options);
    ASSERT_TRUE(result.ok()) << result.message;
    for (size_t c = 0; c < 2; ++c) {
      const double s = result.cameras[c].calibration.pixel_noise_px;
      mean_variance[c] += s * s / draws;
    }
  }
  for (int c = 0; c < 2; ++c) {
    const double truth = noise_px[c] * noise_px[c];
    EXPECT_NEAR(mean_variance[c] / truth, 1.0, 0.04)
        << "camera " << c << ": mean sigma^2 " << mean_variance[c] << ", truth " << truth;
  }
}

TEST(RigTest, RigOfOneIsCalibrate) {
  testing::SyntheticOptions so;
  so.noise_px = 0.3;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), so);
  RigObservations rig;
  rig.cameras.push_back({"only", {}, scene.views});
  for (size_t k = 0; k < scene.views.size(); ++k) {
    rig.frame_names.push_back(scene.views[k].name);
    rig.cameras[0].frames.push_back(static_cast<int>(k));
  }
  RigOptions options;
  options.cameras[0].num_threads = 1;
  const RigResult result = calibrate_rig(rig, options);
  const CalibrationResult single = calibrate(scene.views, options.cameras[0]);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result.cameras[0].calibration.camera.params(), single.camera.params());
  EXPECT_EQ(result.cameras[0].calibration.std_dev, single.std_dev);
  EXPECT_EQ(result.rms_px, single.rms_px);
  EXPECT_TRUE(result.cameras[0].T_cam_ref.matrix().isIdentity(0.0));
}

TEST(RigTest, FixIntrinsicsHoldsTheGuesses) {
  SyntheticRigOptions so;
  so.noise_px = 0.2;
  const SyntheticRig rig = stereo(so);
  RigOptions options = rig_options(rig);
  options.fix_intrinsics = true;
  for (size_t c = 0; c < rig.cameras.size(); ++c) options.cameras[c].initial_guess = rig.cameras[c];
  const RigResult result = calibrate_rig(rig.noisy, options);
  ASSERT_TRUE(result.ok()) << result.message;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    EXPECT_EQ(result.cameras[c].calibration.camera.params(), rig.cameras[c].params());
    EXPECT_EQ(result.cameras[c].calibration.std_dev.norm(), 0.0);
  }
  EXPECT_LT(pose_error(result.cameras[1].T_cam_ref, rig.T_cam_ref[1]), 0.01);
  EXPECT_GT(result.cameras[1].T_cam_ref_std_dev.norm(), 0.0);
  // Without guesses: an input error naming the camera.
  options.cameras[1].initial_guess.reset();
  const RigResult missing = calibrate_rig(rig.noisy, options);
  EXPECT_EQ(missing.status, Status::kInvalidInput);
  EXPECT_NE(missing.message.find("cam1"), std::string::npos) << missing.message;
}

TEST(RigTest, BoardUnitsScaleTheTranslations) {
  SyntheticRigOptions so;
  so.square = 0.025;
  const SyntheticRig rig = make_rig({rig_camera(0), rig_camera(1)},
                                    {SE3(), camera_at(Eigen::Vector3d(0.1, 0.0, 0.0), -8.0)}, so);
  const RigResult result = calibrate_rig(rig.clean, rig_options(rig));
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_LT(pose_error(result.cameras[1].T_cam_ref, rig.T_cam_ref[1]), 1e-9);
}

TEST(RigTest, DisconnectedCameraIsNamed) {
  SyntheticRigOptions so;
  so.num_frames = 36;
  so.chain = true;
  SyntheticRig rig = make_rig({rig_camera(0), rig_camera(1), rig_camera(2)},
                              {SE3(), camera_at(Eigen::Vector3d(4.0, 0.0, 0.0), -10.0),
                               camera_at(Eigen::Vector3d(9.0, -0.5, -1.0), -25.0)},
                              so);
  // Camera 1 loses its views of the frames camera 2 sees: camera 2 is cut off.
  RigCameraObservations& cam1 = rig.clean.cameras[1];
  RigCameraObservations kept{cam1.name, {}, {}};
  for (size_t k = 0; k < cam1.frames.size(); ++k) {
    const auto& two = rig.clean.cameras[2].frames;
    if (std::find(two.begin(), two.end(), cam1.frames[k]) != two.end()) continue;
    kept.frames.push_back(cam1.frames[k]);
    kept.views.push_back(cam1.views[k]);
  }
  cam1 = kept;
  const RigResult result = calibrate_rig(rig.clean, rig_options(rig));
  EXPECT_EQ(result.status, Status::kDisconnectedCameras);
  EXPECT_EQ(result.message.rfind("camera cam2 shares no used frame", 0), 0u) << result.message;
  EXPECT_NE(result.message.find("cam0 and cam1"), std::string::npos) << result.message;
}

TEST(RigTest, MalformedInput) {
  SyntheticRigOptions so;
  const SyntheticRig rig = stereo(so);
  {
    RigObservations twice = rig.clean;
    twice.cameras[1].name = "cam0";
    const RigResult r = calibrate_rig(twice, rig_options(rig));
    EXPECT_EQ(r.status, Status::kInvalidInput);
    EXPECT_EQ(r.message, "camera 'cam0' is given twice");
  }
  {
    RigObservations repeated = rig.clean;
    repeated.cameras[0].frames[1] = repeated.cameras[0].frames[0];
    const RigResult r = calibrate_rig(repeated, rig_options(rig));
    EXPECT_EQ(r.status, Status::kInvalidInput);
    EXPECT_NE(r.message.find("two views of frame"), std::string::npos) << r.message;
  }
  {
    RigObservations outside = rig.clean;
    outside.cameras[1].frames[0] = 1000;
    EXPECT_EQ(calibrate_rig(outside, rig_options(rig)).status, Status::kInvalidInput);
  }
  {
    RigObservations none;
    EXPECT_EQ(calibrate_rig(none).status, Status::kInvalidInput);
  }
  {
    RigOptions three = rig_options(rig);
    three.cameras.push_back(three.cameras[0]);
    EXPECT_EQ(calibrate_rig(rig.clean, three).status, Status::kInvalidInput);
  }
  {
    // One camera's views cannot be calibrated: its failure, naming it.
    RigObservations few = rig.clean;
    few.cameras[1].views.resize(1);
    few.cameras[1].frames.resize(1);
    const RigResult r = calibrate_rig(few, rig_options(rig));
    EXPECT_EQ(r.status, Status::kTooFewViews);
    EXPECT_EQ(r.message.rfind("camera cam1: ", 0), 0u) << r.message;
  }
}

}  // namespace
}  // namespace camcalib
