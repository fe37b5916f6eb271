// Steps 2-4: closed-form intrinsics (zero and free skew), extrinsics and linear
// distortion, exact on noise-free synthetic views; degenerate inputs fail cleanly.
#include "zhang.h"

#include <gtest/gtest.h>

#include "distortion_init.h"
#include "extrinsics.h"
#include "homography.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

std::vector<Eigen::Matrix3d> homographies_of(const testing::SyntheticScene& scene) {
  std::vector<Eigen::Matrix3d> hs;
  for (const auto& view : scene.views) {
    const HomographyResult h = estimate_homography(view.board_points, view.image_points);
    EXPECT_TRUE(h.ok) << h.problem;
    hs.push_back(h.H);
  }
  return hs;
}

Camera pinhole(bool skew) {
  Camera camera = testing::default_synthetic_camera(skew);
  for (int i = kK1; i <= kP2; ++i) camera.set_param(i, 0.0);
  return camera;
}

double relative_error(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).norm() / b.norm();
}

TEST(ZhangTest, ZeroSkewExactRecovery) {
  testing::SyntheticOptions options;
  options.num_views = 2;
  const auto scene = testing::make_scene(pinhole(false), options);
  const IntrinsicsInitResult init = intrinsics_closed_form(homographies_of(scene), false);
  ASSERT_TRUE(init.ok) << init.problem;
  EXPECT_LT(relative_error(init.K, scene.camera.K()), 1e-8);
  EXPECT_EQ(init.K(0, 1), 0.0);
}

TEST(ZhangTest, FreeSkewExactRecovery) {
  testing::SyntheticOptions options;
  options.num_views = 3;
  const auto scene = testing::make_scene(pinhole(true), options);
  const IntrinsicsInitResult init = intrinsics_closed_form(homographies_of(scene), true);
  ASSERT_TRUE(init.ok) << init.problem;
  EXPECT_LT(relative_error(init.K, scene.camera.K()), 1e-8);
  EXPECT_NEAR(init.K(0, 1), 1.5, 1e-6);
}

TEST(ZhangTest, KnownPrincipalPointNeedsOneView) {
  testing::SyntheticOptions options;
  options.num_views = 1;
  const auto scene = testing::make_scene(pinhole(false), options);
  const Eigen::Vector2d centre(scene.camera.params()[kCx], scene.camera.params()[kCy]);
  const IntrinsicsInitResult init = intrinsics_closed_form(homographies_of(scene), false, &centre);
  ASSERT_TRUE(init.ok) << init.problem;
  EXPECT_LT(relative_error(init.K, scene.camera.K()), 1e-8);
}

TEST(ZhangTest, TooFewViewsFail) {
  testing::SyntheticOptions options;
  options.num_views = 2;
  const auto scene = testing::make_scene(pinhole(true), options);
  const auto hs = homographies_of(scene);
  IntrinsicsInitResult init = intrinsics_closed_form(hs, true);
  EXPECT_FALSE(init.ok);
  EXPECT_NE(init.problem.find("at least 3"), std::string::npos);
  init = intrinsics_closed_form({hs[0]}, false);
  EXPECT_FALSE(init.ok);
  EXPECT_NE(init.problem.find("at least 2"), std::string::npos);
}

TEST(ZhangTest, ParallelViewsFail) {
  testing::SyntheticOptions options;
  options.num_views = 6;
  options.parallel = true;
  const auto scene = testing::make_scene(pinhole(false), options);
  const IntrinsicsInitResult init = intrinsics_closed_form(homographies_of(scene), false);
  EXPECT_FALSE(init.ok);
  EXPECT_NE(init.problem.find("parallel"), std::string::npos);
  EXPECT_TRUE(init.K.allFinite());
}

TEST(ZhangTest, GarbageHomographiesFailWithoutNaN) {
  std::vector<Eigen::Matrix3d> hs(4, Eigen::Matrix3d::Identity());
  IntrinsicsInitResult init = intrinsics_closed_form(hs, false);
  EXPECT_FALSE(init.ok);
  hs[0](0, 0) = std::numeric_limits<double>::quiet_NaN();
  init = intrinsics_closed_form(hs, false);
  EXPECT_FALSE(init.ok);
  EXPECT_TRUE(init.K.allFinite());
}

TEST(ExtrinsicsTest, ExactRecoveryWithBoardInFront) {
  testing::SyntheticOptions options;
  options.num_views = 10;
  const auto scene = testing::make_scene(pinhole(false), options);
  const auto hs = homographies_of(scene);
  for (size_t v = 0; v < hs.size(); ++v) {
    // Either sign of H gives the same pose: the one with the board in front.
    for (double sign : {1.0, -1.0}) {
      const SE3 T = pose_from_homography(scene.camera.K(), sign * hs[v], scene.views[v].board_points);
      EXPECT_GT(T.translation().z(), 0.0);
      EXPECT_LT((T.matrix() - scene.T_cam_board[v].matrix()).norm(), 1e-8);
    }
  }
}

// The sign of lambda comes from the view's own points, not from the board origin: with
// the board coordinates shifted by 100 squares the origin lies behind the camera plane
// in tilted views, and the pose is still the true one (the shifted board's).
TEST(ExtrinsicsTest, PoseDoesNotDependOnWhereTheBoardOriginIs) {
  testing::SyntheticOptions options;
  options.num_views = 10;
  const auto scene = testing::make_scene(pinhole(false), options);
  const Eigen::Vector2d shift(100.0, 100.0);
  int origin_behind = 0;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    std::vector<Eigen::Vector2d> board = scene.views[v].board_points;
    for (auto& p : board) p += shift;
    const HomographyResult h = estimate_homography(board, scene.views[v].image_points);
    ASSERT_TRUE(h.ok) << h.problem;
    // Board point P + shift is where P was: R is the same, t moves by -R (shift, 0).
    const Eigen::Matrix3d R = scene.T_cam_board[v].rotation();
    const Eigen::Vector3d t = scene.T_cam_board[v].translation() - R * Eigen::Vector3d(shift.x(), shift.y(), 0.0);
    origin_behind += t.z() < 0.0;
    for (double sign : {1.0, -1.0}) {
      const SE3 T = pose_from_homography(scene.camera.K(), sign * h.H, board);
      EXPECT_LT((T.rotation() - R).norm(), 1e-8) << "view " << v;
      EXPECT_LT((T.translation() - t).norm(), 1e-8 * t.norm()) << "view " << v;
      for (const auto& p : board) {
        EXPECT_GT((T * Eigen::Vector3d(p.x(), p.y(), 0.0)).z(), 0.0) << "view " << v;
      }
    }
  }
  EXPECT_GT(origin_behind, 0) << "no view tests the case: the shift is too small";
}

TEST(DistortionInitTest, ExactRecoveryWithTruePosesAndIntrinsics) {
  testing::SyntheticOptions options;
  options.num_views = 10;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), options);
  std::vector<DistortionInitView> views;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    views.push_back({&scene.views[v].board_points, &scene.views[v].image_points,
                     scene.T_cam_board[v]});
  }
  Distortion d;
  ASSERT_TRUE(distortion_linear(scene.camera.K(), views, {true, true, true, true, true}, &d));
  const Distortion truth = scene.camera.distortion();
  EXPECT_NEAR(d.k1, truth.k1, 1e-8 * std::abs(truth.k1));
  EXPECT_NEAR(d.k2, truth.k2, 1e-8 * std::abs(truth.k2));
  EXPECT_NEAR(d.k3, truth.k3, 1e-7 * std::abs(truth.k3));
  EXPECT_NEAR(d.p1, truth.p1, 1e-8 * std::abs(truth.p1));
  EXPECT_NEAR(d.p2, truth.p2, 1e-8 * std::abs(truth.p2));
}

TEST(DistortionInitTest, OnlyTheEstimatedCoefficientsEnter) {
  Camera camera = testing::default_synthetic_camera();
  camera.set_param(kK2, 0.0);
  camera.set_param(kK3, 0.0);
  camera.set_param(kP1, 0.0);
  camera.set_param(kP2, 0.0);
  testing::SyntheticOptions options;
  options.num_views = 5;
  const auto scene = testing::make_scene(camera, options);
  std::vector<DistortionInitView> views;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    views.push_back({&scene.views[v].board_points, &scene.views[v].image_points,
                     scene.T_cam_board[v]});
  }
  Distortion d;
  ASSERT_TRUE(distortion_linear(camera.K(), views, {true, false, false, false, false}, &d));
  EXPECT_NEAR(d.k1, camera.params()[kK1], 1e-10);
  EXPECT_EQ(d.k2, 0.0);
  EXPECT_EQ(d.k3, 0.0);
  EXPECT_EQ(d.p1, 0.0);
  EXPECT_EQ(d.p2, 0.0);
  // Nothing estimated: zeros, success.
  ASSERT_TRUE(distortion_linear(camera.K(), views, {false, false, false, false, false}, &d));
  EXPECT_EQ(d.k1, 0.0);
  // No points: rank-deficient, false.
  EXPECT_FALSE(distortion_linear(camera.K(), {}, {true, false, false, false, false}, &d));
}

}  // namespace
}  // namespace camcalib
