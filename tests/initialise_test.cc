// The wide-angle initialisation's pose of a view (pipeline/initialise.h,
// pose_from_bearings): exact on noise-free bearings, also when the board's origin is behind
// the image plane (a view at the edge of a field wider than 180 degrees); and a sample of
// bench/init_study's random cameras, calibrated from the data alone.
#include "pipeline/initialise.h"

#include <cmath>

#include <gtest/gtest.h>

#include "support/init_sets.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

// The views an initialisation scores: spread over the whole set, not its first ones (23
// views sampled 12 at a time reach view 21, where a stride of 23 / 12 = 1 stopped at 11).
TEST(SpreadSample, CoversTheWholeRange) {
  EXPECT_EQ(detail::spread_sample(23, 12),
            (std::vector<size_t>{0, 1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21}));
  EXPECT_EQ(detail::spread_sample(5, 12), (std::vector<size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(detail::spread_sample(40, 4), (std::vector<size_t>{0, 10, 20, 30}));
  EXPECT_TRUE(detail::spread_sample(0, 12).empty());
  EXPECT_TRUE(detail::spread_sample(7, 0).empty());
}

// A ds camera valid to 125 degrees from the axis, on 1024 x 768 (render_calibration_test's
// 190-degree camera).
Camera wide_camera() {
  CameraParams p(7);
  p << 266.77, 266.24, 513.8, 381.8, 0.0, -0.15, 0.6;
  return Camera(CameraModel::kDoubleSphere, p, 1024, 768);
}

TEST(InitialiseTest, PoseFromBearingsIsExactWhereverTheBoardOriginIs) {
  const Camera camera = wide_camera();
  testing::SyntheticOptions so;
  so.num_views = 400;
  so.rows = 6;
  so.cols = 9;
  so.distance = 1.0;
  const auto scene = testing::make_wide_scene(camera, so, 110.0 * M_PI / 180.0);
  detail::ModelParams model{camera.model(), camera.params()};
  int behind = 0, posed = 0;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const SE3& truth = scene.T_cam_board[v];
    SE3 T;
    if (!detail::pose_from_bearings(model, scene.views_clean[v], &T)) continue;
    ++posed;
    const bool origin_behind = truth.translation().z() < 0.0;
    if (origin_behind) ++behind;
    EXPECT_LT((T.translation() - truth.translation()).norm(), 1e-6 * truth.translation().norm())
        << "view " << v << (origin_behind ? ", board origin behind the image plane" : "");
    EXPECT_LT(so3_log(T.quaternion().conjugate() * truth.quaternion()).norm(), 1e-6)
        << "view " << v;
  }
  EXPECT_GT(posed, 300);
  EXPECT_GT(behind, 10) << "too few views with the board origin behind the image plane";
  std::printf("%d views posed, %d with the board origin behind the image plane\n", posed, behind);
}


// Every tenth of init_study's 100 random sets per model (fields of view 90-190 degrees for
// kb4, ds, eucm, 90-120 for pinhole-radtan), plus ds sets whose minimum lies on xi = 0:
// calibrate() from the data alone reaches the minimum the refinement from the true camera
// reaches. bench/init_study runs all 100 (bench/README.md quotes its output).
TEST(InitialiseTest, RandomCamerasReachTheMinimumFromTheTruth) {
  for (CameraModel id : {CameraModel::kKb4, CameraModel::kDoubleSphere, CameraModel::kEucm,
                         CameraModel::kPinholeRadtan}) {
    std::vector<int> seeds = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 99};
    if (id == CameraModel::kDoubleSphere) seeds.insert(seeds.end(), {7, 59, 98});
    for (int s : seeds) {
      const testing::InitSet set = testing::make_init_set(id, s, 100);
      CalibrationOptions options;
      options.model = id;
      options.image_width = 1280;
      options.image_height = 960;
      const CalibrationResult from_data = calibrate(set.views, options);
      options.initial_guess = set.truth;
      const CalibrationResult from_truth = calibrate(set.views, options);
      EXPECT_EQ(testing::classify_init(id, from_data, from_truth), testing::InitOutcome::kReached)
          << model_info(id).name << " set " << s << " (" << set.fov_deg << " degrees): "
          << from_data.message << " rms " << from_data.rms_px << " vs " << from_truth.rms_px;
      EXPECT_TRUE(from_data.ok()) << model_info(id).name << " set " << s << ": " << from_data.message;
    }
  }
}

// ds set 7: the minimum is at xi = 0, where d pixel / d xi is a combination of the columns
// of fx, fy and alpha (models/double_sphere.h), so J^T J is singular for any views. Not
// "degenerate views": the camera is reported, xi's standard deviation 0, with a warning
// that says why; the truth-started refinement ends at the same camera.
TEST(InitialiseTest, DoubleSphereMinimumOnXiZeroIsReportedWithAWarning) {
  const testing::InitSet set = testing::make_init_set(CameraModel::kDoubleSphere, 7, 100);
  CalibrationOptions options;
  options.model = CameraModel::kDoubleSphere;
  options.image_width = 1280;
  options.image_height = 960;
  const CalibrationResult r = calibrate(set.views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  const int xi = DoubleSphereModel::kXi;
  EXPECT_LT(std::abs(r.camera.params()[xi]), 1e-3);
  EXPECT_EQ(r.std_dev[xi], 0.0);
  for (int i : {int{kFx}, int{kFy}, int{kCx}, int{kCy}, int{DoubleSphereModel::kAlpha}}) {
    EXPECT_GT(r.std_dev[i], 0.0) << i;
  }
  bool warned = false;
  for (const std::string& w : r.warnings) {
    warned = warned || (w.find("xi ended at") != std::string::npos &&
                        w.find("eucm with beta = 1") != std::string::npos);
  }
  EXPECT_TRUE(warned);
  // Holding xi at 0 gives the same camera, and the same standard deviations for the others.
  options.coefficients = std::vector<std::string>{"alpha"};
  CameraParams start = r.camera.params();
  start[xi] = 0.0;
  options.initial_guess = Camera(CameraModel::kDoubleSphere, start, 1280, 960);
  const CalibrationResult held = calibrate(set.views, options);
  ASSERT_TRUE(held.ok()) << held.message;
  EXPECT_NEAR(held.rms_px, r.rms_px, 1e-6 * r.rms_px);
  // J's rank is the held problem's: the same free parameters in the degrees of freedom.
  EXPECT_EQ(r.num_free_parameters, held.num_free_parameters);
  EXPECT_EQ(r.num_used_views, held.num_used_views);
  for (int i : {int{kFx}, int{kFy}, int{kCx}, int{kCy}, int{DoubleSphereModel::kAlpha}}) {
    EXPECT_NEAR(held.std_dev[i], r.std_dev[i], 0.02 * r.std_dev[i]) << i;
  }
}

// ds set 59 from the true camera: the loose solve ends within 0.01 of xi = 0, where the
// minimum is; the refinement settles there (the fit with xi held, kept because the cost
// rises to second order along the null direction: src/pipeline/outliers.cc) instead of
// crawling towards it, so xi is 0 exactly and the cost is that of the fit with xi held.
TEST(InitialiseTest, DoubleSphereSettlesOnXiZeroExactly) {
  const testing::InitSet set = testing::make_init_set(CameraModel::kDoubleSphere, 59, 100);
  CalibrationOptions options;
  options.model = CameraModel::kDoubleSphere;
  options.image_width = 1280;
  options.image_height = 960;
  options.initial_guess = set.truth;
  const CalibrationResult r = calibrate(set.views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.camera.params()[DoubleSphereModel::kXi], 0.0);
  options.coefficients = std::vector<std::string>{"alpha"};
  CameraParams start = r.camera.params();
  options.initial_guess = Camera(CameraModel::kDoubleSphere, start, 1280, 960);
  const CalibrationResult held = calibrate(set.views, options);
  ASSERT_TRUE(held.ok()) << held.message;
  EXPECT_NEAR(held.rms_px, r.rms_px, 1e-12 * r.rms_px);
}

}  // namespace
}  // namespace camcalib
