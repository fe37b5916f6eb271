// The reprojection cost: analytic Jacobians against automatic differentiation, and the
// whole cost through ceres::GradientChecker with the SE(3) manifold in place.
#include "pipeline/cost.h"

#include <random>

#include <ceres/gradient_checker.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

namespace camcalib {
namespace {

// Automatic-differentiation twin of ReprojectionCost: independent rotation code
// (ceres::QuaternionRotatePoint, which takes [w x y z] and normalises).
struct ReprojectionCostAutodiff {
  ReprojectionCostAutodiff(const Eigen::Vector2d& b, const Eigen::Vector2d& p) : b_(b), p_(p) {}
  template <typename T>
  bool operator()(const T* camera, const T* pose, T* residuals) const {
    const T q_wxyz[4] = {pose[3], pose[0], pose[1], pose[2]};
    const T p_board[3] = {T(b_.x()), T(b_.y()), T(0.0)};
    T p_cam[3];
    ceres::QuaternionRotatePoint(q_wxyz, p_board, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += pose[4 + i];
    T pixel[2];
    if (!PinholeRadtanModel::project(camera, p_cam, pixel)) return false;
    residuals[0] = pixel[0] - T(p_.x());
    residuals[1] = pixel[1] - T(p_.y());
    return true;
  }
  Eigen::Vector2d b_, p_;
};

struct Sample {
  CameraParams camera;
  std::vector<double> pose;
  Eigen::Vector2d board, pixel;
};

Sample random_sample(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sample s;
  s.camera.resize(PinholeRadtanModel::kNumParams);
  s.camera << 1000 + 100 * u(rng), 990 + 100 * u(rng), 640 + 30 * u(rng), 480 + 30 * u(rng),
      u(rng), -0.2 + 0.05 * u(rng), 0.05 * u(rng), 0.01 * u(rng), 0.001 * u(rng), 0.001 * u(rng);
  const SE3 T(so3_exp(Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), 3.0 * u(rng))),
              Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 2.0 + 0.5 * u(rng)));
  s.pose.resize(7);
  T.to_parameters(s.pose.data());
  // Far enough off-axis that every distortion derivative is well above rounding noise.
  s.board = Eigen::Vector2d(0.4 + 0.3 * u(rng), 0.4 + 0.3 * u(rng));
  s.pixel = Eigen::Vector2d(640 + 300 * u(rng), 480 + 200 * u(rng));
  return s;
}

TEST(ReprojectionCostTest, JacobiansMatchAutomaticDifferentiation) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 200; ++trial) {
    const Sample s = random_sample(rng);
    const ReprojectionCost analytic(CameraModel::kPinholeRadtan, s.board, s.pixel);
    ceres::AutoDiffCostFunction<ReprojectionCostAutodiff, 2, PinholeRadtanModel::kNumParams, 7> automatic(
        new ReprojectionCostAutodiff(s.board, s.pixel));
    const double* parameters[2] = {s.camera.data(), s.pose.data()};
    double r_a[2], r_b[2], J_camera_a[20], J_camera_b[20], J_pose_a[14], J_pose_b[14];
    double* jac_a[2] = {J_camera_a, J_pose_a};
    double* jac_b[2] = {J_camera_b, J_pose_b};
    ASSERT_TRUE(analytic.Evaluate(parameters, r_a, jac_a));
    ASSERT_TRUE(automatic.Evaluate(parameters, r_b, jac_b));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(r_a[i], r_b[i], 1e-9);
    for (int i = 0; i < 20; ++i) {
      EXPECT_NEAR(J_camera_a[i], J_camera_b[i], 1e-10 * std::max(1.0, std::abs(J_camera_b[i])));
    }
    // The analytic pose Jacobian is exact on the unit sphere; the autodiff twin
    // normalises q, so the two differ along q itself, which PlusJacobian removes.
    const SE3Manifold manifold;
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> plus;
    manifold.PlusJacobian(s.pose.data(), plus.data());
    const Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> A(J_pose_a), B(J_pose_b);
    const Eigen::Matrix<double, 2, 6> tangent_a = A * plus, tangent_b = B * plus;
    EXPECT_LT((tangent_a - tangent_b).norm(), 1e-10 * std::max(1.0, tangent_b.norm()));
  }
}

TEST(ReprojectionCostTest, TangentJacobianIsJPointTimesLeftPerturbation) {
  std::mt19937_64 rng(29);
  const Sample s = random_sample(rng);
  const ReprojectionCost cost(CameraModel::kPinholeRadtan, s.board, s.pixel);
  const double* parameters[2] = {s.camera.data(), s.pose.data()};
  double r[2], J_pose[14];
  double* jac[2] = {nullptr, J_pose};
  ASSERT_TRUE(cost.Evaluate(parameters, r, jac));
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> plus;
  SE3Manifold().PlusJacobian(s.pose.data(), plus.data());
  const Eigen::Matrix<double, 2, 6> tangent =
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>>(J_pose) * plus;

  const SE3 T = SE3::from_parameters(s.pose.data());
  const Eigen::Vector3d p_cam = T * Eigen::Vector3d(s.board.x(), s.board.y(), 0.0);
  Eigen::Vector2d pixel;
  Eigen::Matrix<double, 2, 3> J_point;
  ASSERT_TRUE(project_with_model(CameraModel::kPinholeRadtan, s.camera.data(), p_cam, &pixel, nullptr, &J_point));
  Eigen::Matrix<double, 3, 6> dP;
  dP << Eigen::Matrix3d::Identity(), -skew(p_cam);
  EXPECT_LT((tangent - J_point * dP).norm(), 1e-9 * tangent.norm());
}

TEST(ReprojectionCostTest, GradientCheckerWithManifolds) {
  std::mt19937_64 rng(31);
  const SE3Manifold se3;
  Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(10, 10);
  const LinearSubspaceManifold camera_manifold(basis);
  std::vector<const ceres::Manifold*> manifolds = {&camera_manifold, &se3};
  ceres::NumericDiffOptions numeric_options;
  for (int trial = 0; trial < 50; ++trial) {
    const Sample s = random_sample(rng);
    const ReprojectionCost cost(CameraModel::kPinholeRadtan, s.board, s.pixel);
    ceres::GradientChecker checker(&cost, &manifolds, numeric_options);
    ceres::GradientChecker::ProbeResults results;
    const double* parameters[2] = {s.camera.data(), s.pose.data()};
    // Central differences with Ceres' default step carry ~1e-7 relative rounding error
    // here; a wrong term (e.g. the design notes' truncated off-diagonals) gives 1e-2 or
    // more. The tight check is the Jet comparison above.
    EXPECT_TRUE(checker.Probe(parameters, 1e-6, &results)) << results.error_log;
  }
}

TEST(ViewReprojectionCostTest, StacksThePerPointCostWithWeights) {
  std::mt19937_64 rng(37);
  const Sample s = random_sample(rng);
  std::vector<Eigen::Vector2d> board, image;
  for (int i = 0; i < 5; ++i) {
    const Sample other = random_sample(rng);
    board.push_back(other.board);
    image.push_back(other.pixel);
  }
  ViewReprojectionCost view_cost(CameraModel::kPinholeRadtan, board, image);
  ASSERT_EQ(view_cost.num_residuals(), 10);
  view_cost.sqrt_weights()[3] = 0.5;
  view_cost.sqrt_weights()[4] = 0.0;
  const double* parameters[2] = {s.camera.data(), s.pose.data()};
  double r[10], J_camera[10 * 10], J_pose[10 * 7];
  double* jac[2] = {J_camera, J_pose};
  ASSERT_TRUE(view_cost.Evaluate(parameters, r, jac));
  for (int i = 0; i < 5; ++i) {
    const double w = view_cost.sqrt_weights()[i];
    const ReprojectionCost point_cost(CameraModel::kPinholeRadtan, board[i], image[i]);
    double r_point[2], J_camera_point[20], J_pose_point[14];
    double* jac_point[2] = {J_camera_point, J_pose_point};
    ASSERT_TRUE(point_cost.Evaluate(parameters, r_point, jac_point));
    for (int k = 0; k < 2; ++k) EXPECT_EQ(r[2 * i + k], w * r_point[k]);
    for (int k = 0; k < 20; ++k) EXPECT_DOUBLE_EQ(J_camera[20 * i + k], w * J_camera_point[k]);
    for (int k = 0; k < 14; ++k) EXPECT_DOUBLE_EQ(J_pose[14 * i + k], w * J_pose_point[k]);
  }
  // Through the gradient checker with the manifolds, as the solver uses it.
  const SE3Manifold se3;
  const LinearSubspaceManifold camera_manifold(Eigen::MatrixXd::Identity(10, 10));
  std::vector<const ceres::Manifold*> manifolds = {&camera_manifold, &se3};
  ceres::GradientChecker checker(&view_cost, &manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(parameters, 1e-6, &results)) << results.error_log;
}

TEST(ReprojectionCostTest, FailsBehindTheCamera) {
  CameraParams camera = CameraParams::Zero(PinholeRadtanModel::kNumParams);
  camera[kFx] = camera[kFy] = 1000.0;
  std::vector<double> pose(7);
  SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -1)).to_parameters(pose.data());
  const ReprojectionCost cost(CameraModel::kPinholeRadtan, Eigen::Vector2d(0.1, 0.1), Eigen::Vector2d(0, 0));
  const double* parameters[2] = {camera.data(), pose.data()};
  double r[2];
  EXPECT_FALSE(cost.Evaluate(parameters, r, nullptr));
}

}  // namespace
}  // namespace camcalib
