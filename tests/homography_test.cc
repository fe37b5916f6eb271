// Step 1: the homography of a view, exact on noise-free data, and its failures.
#include "homography.h"

#include <gtest/gtest.h>

#include "support/synthetic.h"

namespace camcalib {
namespace {

// The homography of an undistorted camera: K [r1 r2 t].
Eigen::Matrix3d true_homography(const Camera& camera, const SE3& T) {
  Eigen::Matrix3d M;
  const Eigen::Matrix3d R = T.rotation();
  M << R.col(0), R.col(1), T.translation();
  Eigen::Matrix3d H = camera.K() * M;
  return H / H(2, 2);
}

Camera pinhole_camera() {
  Camera camera = testing::default_synthetic_camera();
  for (int i = kK1; i <= kP2; ++i) camera.set_param(i, 0.0);
  return camera;
}

TEST(HomographyTest, ExactRecoveryFromNoiseFreeViews) {
  testing::SyntheticOptions options;
  options.num_views = 10;
  const auto scene = testing::make_scene(pinhole_camera(), options);
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const HomographyResult h =
        estimate_homography(scene.views[v].board_points, scene.views[v].image_points);
    ASSERT_TRUE(h.ok) << h.problem;
    const Eigen::Matrix3d expected = true_homography(scene.camera, scene.T_cam_board[v]);
    EXPECT_LT((h.H - expected).norm() / expected.norm(), 1e-10);
    EXPECT_LT(h.rms_px, 1e-8);
  }
}

TEST(HomographyTest, ExactRecoveryWithPixelCoordinatesInTheThousands) {
  // A 4000 x 3000 phone image: the unnormalised DLT is badly conditioned here.
  Camera camera(Intrinsics{3200, 3200, 2000, 1500, 0}, Distortion{}, 4000, 3000);
  testing::SyntheticOptions options;
  options.num_views = 5;
  const auto scene = testing::make_scene(camera, options);
  ASSERT_EQ(scene.views.size(), 5u);
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const HomographyResult h =
        estimate_homography(scene.views[v].board_points, scene.views[v].image_points);
    ASSERT_TRUE(h.ok);
    const Eigen::Matrix3d expected = true_homography(camera, scene.T_cam_board[v]);
    EXPECT_LT((h.H - expected).norm() / expected.norm(), 1e-10);
  }
}

TEST(HomographyTest, RefinementReducesTheGeometricErrorOnNoisyData) {
  testing::SyntheticOptions options;
  options.num_views = 5;
  options.noise_px = 1.0;
  const auto scene = testing::make_scene(pinhole_camera(), options);
  for (const auto& view : scene.views) {
    const HomographyResult dlt = estimate_homography(view.board_points, view.image_points, 0);
    const HomographyResult refined = estimate_homography(view.board_points, view.image_points, 5);
    ASSERT_TRUE(dlt.ok && refined.ok);
    EXPECT_LE(refined.rms_px, dlt.rms_px + 1e-12);
    // 1 px per axis: about sqrt(2) px per point, less the 8 degrees of freedom fitted.
    EXPECT_NEAR(refined.rms_px, std::sqrt(2.0), 0.3);
  }
}

TEST(HomographyTest, FailsOnTooFewCollinearOrNonFinitePoints) {
  std::vector<Eigen::Vector2d> board = {{0, 0}, {1, 0}, {0, 1}};
  std::vector<Eigen::Vector2d> image = {{10, 10}, {20, 10}, {10, 20}};
  HomographyResult h = estimate_homography(board, image);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.problem.find("at least 4"), std::string::npos);

  board = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}};
  image = {{0, 0}, {10, 1}, {20, 2}, {30, 3}, {40, 4}};
  h = estimate_homography(board, image);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.problem.find("line"), std::string::npos);

  board = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  image = {{0, 0}, {10, 0}, {0, 10}, {std::numeric_limits<double>::infinity(), 10}};
  h = estimate_homography(board, image);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.problem.find("not finite"), std::string::npos);

  image = {{0, 0}, {10, 0}, {0, 10}};
  EXPECT_FALSE(estimate_homography(board, image).ok);  // Count mismatch.

  // Image points on one line: board seen edge-on.
  image = {{0, 0}, {10, 0}, {20, 0}, {30, 0}};
  h = estimate_homography(board, image);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.problem.find("line"), std::string::npos);
}

TEST(HomographyTest, CollinearityTest) {
  EXPECT_TRUE(points_are_collinear({{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
  EXPECT_TRUE(points_are_collinear({{0, 0}, {1, 1}}));
  EXPECT_TRUE(points_are_collinear({{5, 5}, {5, 5}, {5, 5}}));
  EXPECT_FALSE(points_are_collinear({{0, 0}, {1, 0}, {0, 1}}));
}

}  // namespace
}  // namespace camcalib
