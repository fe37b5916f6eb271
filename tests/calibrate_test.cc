#include <algorithm>
// The whole calibration: exact recovery on noise-free views, the options, and every
// failure status from a crafted input.
#include "camcalib/calibrate.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "support/data_left.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

void expect_params_near(const CameraParams& actual, const CameraParams& expected,
                        double relative) {
  for (int i = 0; i < static_cast<int>(PinholeRadtanModel::kNumParams); ++i) {
    // Relative to the parameter's own size, or to a scale typical of its kind.
    const double scale = std::max(std::abs(expected[i]), i < kSkew ? 1.0 : 1e-3);
    EXPECT_NEAR(actual[i], expected[i], relative * scale) << Camera().param_name(i);
  }
}

void expect_finite(const CalibrationResult& result) {
  EXPECT_TRUE(result.camera.params().allFinite());
  EXPECT_TRUE(std::isfinite(result.rms_px));
  EXPECT_TRUE(result.std_dev.allFinite());
  EXPECT_FALSE(result.message.empty());
}

testing::SyntheticScene scene_with(int num_views, bool skew = false, double noise = 0.0,
                                   unsigned seed = 1) {
  testing::SyntheticOptions options;
  options.num_views = num_views;
  options.noise_px = noise;
  options.seed = seed;
  return testing::make_scene(testing::default_synthetic_camera(skew), options);
}

TEST(CalibrateTest, ExactRecoveryFromNoiseFreeViews) {
  const auto scene = scene_with(12);
  const CalibrationResult result = calibrate(scene.views);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_params_near(result.camera.params(), scene.camera.params(), 1e-8);
  EXPECT_LT(result.rms_px, 1e-8);
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.num_used_views, 12);
  EXPECT_EQ(result.num_points, 12 * 88);
  for (size_t v = 0; v < scene.views.size(); ++v) {
    EXPECT_TRUE(result.views[v].used);
    EXPECT_LT((result.views[v].T_cam_board.matrix() - scene.T_cam_board[v].matrix()).norm(),
              1e-8);
    EXPECT_EQ(result.views[v].residuals.size(), 88u);
  }
  EXPECT_EQ(result.estimated_names(),
            (std::vector<std::string>{"fx", "fy", "cx", "cy", "k1", "k2", "k3", "p1", "p2"}));
  ASSERT_EQ(result.stages.size(), 5u);  // homographies .. least squares, refinement
  EXPECT_EQ(result.stages.back().name, "refinement");
  EXPECT_EQ(result.camera.image_width(), 0);
}

// The unit of the board does not matter: the same views with the board in units 1e-300
// to 1e12 times as large give the same camera, the same residuals and standard
// deviations, and translations in the new unit. Powers of two give identical numbers
// (calibrate() divides by one, exactly). Other factors round differently, so they agree
// to the solver's stopping point: within 1e-5 of each parameter's standard deviation
// (the poorly determined k3 moves most, about 1e-6 of its value).
TEST(CalibrateTest, ResultDoesNotDependOnTheBoardUnit) {
  const auto scene = scene_with(12, false, 0.3, 4);
  CalibrationOptions options;
  options.num_threads = 1;
  const CalibrationResult reference = calibrate(scene.views, options);
  ASSERT_TRUE(reference.ok()) << reference.message;
  for (const double unit : {0x1p-40, 0x1p30, 1e-300, 1e-12, 1e-3, 25.0, 1e9, 1e12}) {
    SCOPED_TRACE(unit);
    std::vector<View> views = scene.views;
    for (View& view : views) {
      for (auto& b : view.board_points) b *= unit;
    }
    const CalibrationResult result = calibrate(views, options);
    ASSERT_TRUE(result.ok()) << result.message;
    int exponent = 0;
    const bool power_of_two = std::frexp(unit, &exponent) == 0.5;
    const double tolerance = power_of_two ? 0.0 : 1e-6;
    for (int i = 0; i < static_cast<int>(PinholeRadtanModel::kNumParams); ++i) {
      EXPECT_NEAR(result.camera.params()[i], reference.camera.params()[i],
                  power_of_two ? 0.0 : 1e-5 * reference.std_dev[i])
          << Camera().param_name(i);
    }
    expect_params_near(result.std_dev, reference.std_dev, tolerance);
    EXPECT_NEAR(result.rms_px, reference.rms_px, tolerance * reference.rms_px);
    for (size_t v = 0; v < views.size(); ++v) {
      const SE3& T = result.views[v].T_cam_board;
      const SE3& T_ref = reference.views[v].T_cam_board;
      EXPECT_LE((T.translation() / unit - T_ref.translation()).norm(),
                tolerance * T_ref.translation().norm());
      EXPECT_LE((T.rotation() - T_ref.rotation()).norm(), tolerance);
    }
  }
}

// Where the board's origin is does not matter: data/left with the board coordinates
// shifted by 30 squares (the origin far outside the board, behind the camera plane in
// the tilted views) calibrates to the same camera, with the poses of the shifted board.
// Before the sign of lambda was taken from the view's points, the origin decided it and
// the shifted views failed ("some board points lie behind the camera").
TEST(CalibrateTest, ResultDoesNotDependOnWhereTheBoardOriginIs) {
  constexpr double kSquare = 25.0;
  const std::vector<View> views = testing::left_sample_views(kSquare);
  ASSERT_EQ(views.size(), 13u);
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  options.num_threads = 1;
  const CalibrationResult reference = calibrate(views, options);
  ASSERT_TRUE(reference.ok()) << reference.message;
  for (const Eigen::Vector2d& squares : {Eigen::Vector2d(30, 0), Eigen::Vector2d(0, 30),
                                        Eigen::Vector2d(30, 30), Eigen::Vector2d(-30, -30)}) {
    SCOPED_TRACE(::testing::Message() << "shift " << squares.transpose() << " squares");
    const Eigen::Vector2d shift = kSquare * squares;
    std::vector<View> shifted = views;
    for (View& view : shifted) {
      for (auto& b : view.board_points) b += shift;
    }
    const CalibrationResult result = calibrate(shifted, options);
    ASSERT_TRUE(result.ok()) << result.message;
    // The same minimum, to the solver's stopping point: the intrinsics and k1 to 1e-9
    // relative; the weakly determined k2, k3, p1, p2 move more (k3 by 7e-9 relative, p2,
    // of value 2e-6, by 6e-12), all within 1e-7 of their standard deviations (checked to
    // 1e-6), also with tighter Ceres tolerances: the floor of double precision here.
    for (const int p : {int(kFx), int(kFy), int(kCx), int(kCy), int(kK1)}) {
      EXPECT_NEAR(result.camera.params()[p], reference.camera.params()[p],
                  1e-9 * std::abs(reference.camera.params()[p]))
          << result.camera.param_name(p);
    }
    for (int i = 0; i < reference.camera.num_params(); ++i) {
      EXPECT_NEAR(result.camera.params()[i], reference.camera.params()[i],
                  1e-6 * reference.std_dev[i])
          << result.camera.param_name(i);
    }
    EXPECT_EQ(result.num_outliers, reference.num_outliers);
    EXPECT_NEAR(result.rms_px, reference.rms_px, 1e-9 * reference.rms_px);
    for (size_t v = 0; v < views.size(); ++v) {
      const SE3& T = result.views[v].T_cam_board;
      const SE3& T_ref = reference.views[v].T_cam_board;
      const Eigen::Vector3d t = T_ref.translation() - T_ref.rotation() * Eigen::Vector3d(shift.x(), shift.y(), 0.0);
      EXPECT_LT((T.rotation() - T_ref.rotation()).norm(), 1e-7) << "view " << v;
      EXPECT_LT((T.translation() - t).norm(), 1e-7 * t.norm()) << "view " << v;
    }
  }
}

TEST(CalibrateTest, ExactRecoveryWithFreeSkew) {
  const auto scene = scene_with(12, /*skew=*/true);
  CalibrationOptions options;
  options.estimate_skew = true;
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_params_near(result.camera.params(), scene.camera.params(), 1e-8);
  EXPECT_TRUE(result.estimated[kSkew]);
}

TEST(CalibrateTest, HeldParametersStayAndTheOthersRecover) {
  const auto scene = scene_with(12);
  const CameraParams truth = scene.camera.params();
  CalibrationOptions options;
  options.fix_principal_point = true;
  options.fix_aspect_ratio = true;
  options.coefficients = std::vector<std::string>{"k1", "k2"};
  // A guess with the true principal point and ratio; distortion terms held at its values.
  Camera guess = scene.camera;
  guess.set_param(kFx, guess.params()[kFx] * 1.05);
  guess.set_param(kFy, guess.params()[kFy] * 1.05);
  guess.set_param(kK1, 0.0);
  guess.set_param(kK2, 0.0);
  options.initial_guess = guess;
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_params_near(result.camera.params(), truth, 1e-8);
  EXPECT_EQ(result.camera.params()[kCx], truth[kCx]);
  EXPECT_EQ(result.camera.params()[kP1], truth[kP1]);
  EXPECT_NEAR(result.camera.params()[kFx] / result.camera.params()[kFy], truth[kFx] / truth[kFy],
              1e-14);
  EXPECT_FALSE(result.estimated[kCx]);
  EXPECT_FALSE(result.estimated[kK3]);
  EXPECT_EQ(result.std_dev[kCx], 0.0);
}

TEST(CalibrateTest, FixedFocalLengthFromGuess) {
  const auto scene = scene_with(8);
  CalibrationOptions options;
  options.fix_focal_length = true;
  options.initial_guess = scene.camera;
  options.initial_guess->set_param(kCx, options.initial_guess->params()[kCx] + 10);
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.camera.params()[kFx], scene.camera.params()[kFx]);
  EXPECT_NEAR(result.camera.params()[kCx], scene.camera.params()[kCx], 1e-6);
}

TEST(CalibrateTest, FixedPrincipalPointAtImageCentreWithoutGuess) {
  Camera camera = testing::default_synthetic_camera();
  camera.set_param(kCx, 639.5);
  camera.set_param(kCy, 479.5);
  testing::SyntheticOptions so;
  so.num_views = 6;
  const auto scene = testing::make_scene(camera, so);
  CalibrationOptions options;
  options.fix_principal_point = true;
  options.image_width = 1280;
  options.image_height = 960;
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_params_near(result.camera.params(), camera.params(), 1e-8);
  EXPECT_EQ(result.camera.image_width(), 1280);
}

TEST(CalibrateTest, NoDistortionModel) {
  Camera camera = testing::default_synthetic_camera();
  for (int i = kK1; i <= kP2; ++i) camera.set_param(i, 0.0);
  testing::SyntheticOptions so;
  so.num_views = 5;
  const auto scene = testing::make_scene(camera, so);
  CalibrationOptions options;
  options.coefficients = std::vector<std::string>{};
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  expect_params_near(result.camera.params(), camera.params(), 1e-8);
  EXPECT_EQ(result.estimated_names(), (std::vector<std::string>{"fx", "fy", "cx", "cy"}));
}

// --- Failures: each status from a crafted input, never NaN, never an abort ---

TEST(CalibrateFailureTest, NoViewsAndASingleView) {
  CalibrationResult result = calibrate({});
  EXPECT_EQ(result.status, Status::kTooFewViews);
  expect_finite(result);
  const auto scene = scene_with(1);
  result = calibrate(scene.views);
  EXPECT_EQ(result.status, Status::kTooFewViews);
  EXPECT_NE(result.message.find("at least 2"), std::string::npos) << result.message;
  expect_finite(result);
}

TEST(CalibrateFailureTest, FreeSkewWithTwoViews) {
  const auto scene = scene_with(2);
  CalibrationOptions options;
  options.estimate_skew = true;
  const CalibrationResult result = calibrate(scene.views, options);
  EXPECT_EQ(result.status, Status::kTooFewViews);
  EXPECT_NE(result.message.find("at least 3"), std::string::npos);
}

TEST(CalibrateFailureTest, TooFewPointsInEveryView) {
  auto scene = scene_with(5);
  for (auto& view : scene.views) {
    view.board_points.resize(3);
    view.image_points.resize(3);
  }
  const CalibrationResult result = calibrate(scene.views);
  EXPECT_EQ(result.status, Status::kTooFewPoints);
  EXPECT_NE(result.message.find("fewer than 4"), std::string::npos) << result.message;
  EXPECT_EQ(result.warnings.size(), 5u);
  expect_finite(result);
}

TEST(CalibrateFailureTest, ViewWithTooFewPointsIsSkippedWithAWarning) {
  auto scene = scene_with(6);
  scene.views[2].board_points.resize(3);
  scene.views[2].image_points.resize(3);
  const CalibrationResult result = calibrate(scene.views);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_FALSE(result.views[2].used);
  EXPECT_EQ(result.num_used_views, 5);
  // The skipped view's line first; then what the diagnostics say about 5 views.
  ASSERT_GE(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("view2"), std::string::npos);
  EXPECT_EQ(std::count_if(result.warnings.begin(), result.warnings.end(),
                          [](const std::string& w) { return w.find("skipped") != std::string::npos; }),
            1);
}

TEST(CalibrateFailureTest, CollinearPoints) {
  auto scene = scene_with(4);
  for (auto& view : scene.views) {
    // Keep only the first row of the board: 11 collinear points.
    view.board_points.resize(11);
    view.image_points.resize(11);
  }
  const CalibrationResult result = calibrate(scene.views);
  EXPECT_EQ(result.status, Status::kCollinearPoints);
  EXPECT_NE(result.message.find("line"), std::string::npos) << result.message;
  expect_finite(result);
}

TEST(CalibrateFailureTest, ParallelViews) {
  testing::SyntheticOptions so;
  so.num_views = 8;
  so.parallel = true;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), so);
  const CalibrationResult result = calibrate(scene.views);
  EXPECT_EQ(result.status, Status::kDegenerateViews);
  EXPECT_NE(result.message.find("parallel"), std::string::npos) << result.message;
  expect_finite(result);
}

TEST(CalibrateFailureTest, NoisyParallelViews) {
  testing::SyntheticOptions so;
  so.num_views = 8;
  so.parallel = true;
  so.noise_px = 0.3;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), so);
  const CalibrationResult result = calibrate(scene.views);
  EXPECT_EQ(result.status, Status::kDegenerateViews) << result.message;
  expect_finite(result);
}

TEST(CalibrateFailureTest, IdenticalViews) {
  auto scene = scene_with(1);
  std::vector<View> views(5, scene.views[0]);
  const CalibrationResult result = calibrate(views);
  EXPECT_EQ(result.status, Status::kDegenerateViews) << result.message;
  expect_finite(result);
}

TEST(CalibrateFailureTest, NoConvergence) {
  const auto scene = scene_with(10, false, 0.5);
  CalibrationOptions options;
  options.max_iterations = 1;
  const CalibrationResult result = calibrate(scene.views, options);
  EXPECT_EQ(result.status, Status::kNoConvergence);
  EXPECT_NE(result.message.find("did not converge"), std::string::npos) << result.message;
  EXPECT_FALSE(result.converged);
  expect_finite(result);
}

TEST(CalibrateFailureTest, NonFiniteAndMismatchedInput) {
  auto scene = scene_with(4);
  auto views = scene.views;
  views[1].image_points[5].x() = std::numeric_limits<double>::quiet_NaN();
  CalibrationResult result = calibrate(views);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_NE(result.message.find("view1"), std::string::npos);
  EXPECT_NE(result.message.find("point 5"), std::string::npos);
  expect_finite(result);

  views = scene.views;
  views[0].board_points[0].y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(calibrate(views).status, Status::kInvalidInput);

  views = scene.views;
  views[3].image_points.pop_back();
  result = calibrate(views);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_NE(result.message.find("image points"), std::string::npos);
}

TEST(CalibrateFailureTest, HugeCoordinatesNeverGiveNaN) {
  auto scene = scene_with(4);
  for (auto& view : scene.views) {
    for (auto& p : view.image_points) p *= 1e300;
  }
  const CalibrationResult result = calibrate(scene.views);
  EXPECT_FALSE(result.ok());
  expect_finite(result);
}

TEST(CalibrateFailureTest, BadOptions) {
  const auto scene = scene_with(4);
  CalibrationOptions options;
  options.fix_focal_length = true;
  CalibrationResult result = calibrate(scene.views, options);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_NE(result.message.find("initial guess"), std::string::npos);

  options = {};
  options.fix_principal_point = true;
  result = calibrate(scene.views, options);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_NE(result.message.find("image size"), std::string::npos);

  options = {};
  options.fix_aspect_ratio = true;
  options.aspect_ratio = -1.0;
  EXPECT_EQ(calibrate(scene.views, options).status, Status::kInvalidInput);

  options = {};
  options.initial_guess = Camera(Intrinsics{-5, 5, 0, 0, 0}, Distortion{});
  EXPECT_EQ(calibrate(scene.views, options).status, Status::kInvalidInput);

  options = {};
  options.max_iterations = 0;
  EXPECT_EQ(calibrate(scene.views, options).status, Status::kInvalidInput);
}

TEST(CalibrateTest, StatusNames) {
  EXPECT_STREQ(status_name(Status::kSuccess), "success");
  EXPECT_STREQ(status_name(Status::kDegenerateViews), "degenerate views");
  EXPECT_STREQ(status_name(Status::kNoConvergence), "no convergence");
}

}  // namespace
}  // namespace camcalib
