// The refinement of many views (src/pipeline/outliers.cc): above 200 views it starts from
// a fit of a spread sample of 40 of them, every pose then found anew under that camera. The
// start must not change the end: the truth without noise, and with noise the minimum over
// every view (a Gauss-Newton step from the result predicts no decrease).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "pipeline/covariance.h"
#include "pipeline/outliers.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

// 300 views of an 8 x 11 board: the default pinhole camera (about 65 degrees across) for
// pinhole-radtan, else a 150-degree camera of the model with boards across its field.
testing::SyntheticScene scene(CameraModel model, double fov_deg, double noise_px,
                              int num_views = 300) {
  testing::SyntheticOptions so;
  so.num_views = num_views;
  so.noise_px = noise_px;
  so.seed = 11;
  if (fov_deg == 0.0) return testing::make_scene(testing::default_synthetic_camera(), so);
  so.distance = 1.2;
  const Camera camera = testing::wide_camera(model, fov_deg);
  return testing::make_wide_scene(camera, so,
                                  0.95 * std::min(0.5 * fov_deg * M_PI / 180.0, camera.max_angle()));
}

CalibrationOptions options_for(CameraModel model) {
  CalibrationOptions options;
  options.model = model;
  options.image_width = 1280;
  options.image_height = 960;
  return options;
}

// "sample of 40 views (N iterations)".
bool has_sample_stage(const CalibrationResult& result) {
  for (const StageReport& stage : result.stages) {
    if (stage.name.rfind("sample of 40 views (", 0) == 0) return true;
  }
  return false;
}

// calibrate() without the sample start (outliers.h: sample_start_above).
CalibrationResult calibrate_without_sample(const std::vector<View>& views, const CalibrationOptions& options) {
  const size_t saved = detail::sample_start_above;
  detail::sample_start_above = std::numeric_limits<size_t>::max();
  CalibrationResult result = calibrate(views, options);
  detail::sample_start_above = saved;
  return result;
}

// The same minimum: the same RMS to 1e-10 and every parameter within 1e-3 of its standard
// deviation.
void expect_same_minimum(const CalibrationResult& a, const CalibrationResult& b) {
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
  EXPECT_NEAR(a.rms_px, b.rms_px, 1e-10 * b.rms_px);
  for (int i = 0; i < a.camera.num_params(); ++i) {
    EXPECT_NEAR(a.camera.params()[i], b.camera.params()[i],
                1e-3 * b.std_dev[i] + 1e-9 * std::abs(b.camera.params()[i]))
        << a.camera.param_name(i);
  }
}

struct Case {
  CameraModel model;
  double fov_deg;
};
const Case kCases[] = {{CameraModel::kPinholeRadtan, 0.0},
                       {CameraModel::kKb4, 150.0},
                       {CameraModel::kDoubleSphere, 150.0},
                       {CameraModel::kEucm, 150.0}};

TEST(RefinementTest, ManyViewsStartFromASampleAndRecoverTheTruthExactly) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(model_info(c.model).name);
    const testing::SyntheticScene s = scene(c.model, c.fov_deg, 0.0);
    ASSERT_EQ(s.views.size(), 300u);
    const CalibrationResult result = calibrate(s.views, options_for(c.model));
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_TRUE(has_sample_stage(result));
    EXPECT_LT(result.rms_px, 1e-6);
    for (int i = 0; i < result.camera.num_params(); ++i) {
      const double truth = s.camera.params()[i];
      EXPECT_NEAR(result.camera.params()[i], truth, 1e-7 * std::max(1.0, std::abs(truth)))
          << result.camera.param_name(i);
    }
  }
}

// The Newton decrement of the full system at the result, b^T S^-1 b of the reduced system
// plus each pose's g_f^T H_ff^-1 g_f: the decrease of the sum of squares a Gauss-Newton
// step predicts. The loose solve leaves 1e-14 to 1e-11 of the sum (from the sample's
// start), the tight one below 1e-19; the result must be below 1e-16. And the same minimum
// as without the sample.
TEST(RefinementTest, ManyNoisyViewsEndAtTheMinimumOfAllOfThem) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(model_info(c.model).name);
    const testing::SyntheticScene s = scene(c.model, c.fov_deg, 0.3);
    const CalibrationResult result = calibrate(s.views, options_for(c.model));
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_TRUE(has_sample_stage(result));
    std::vector<detail::UsableView> usable;
    for (size_t v = 0; v < result.views.size(); ++v) {
      const ViewResult& vr = result.views[v];
      if (!vr.used) continue;
      detail::UsableView u;
      u.index = static_cast<int>(v);
      u.T_cam_board = vr.T_cam_board;
      u.inlier.assign(s.views[v].board_points.size(), 1);
      for (int i : vr.outlier_indices) u.inlier[static_cast<size_t>(i)] = 0;
      usable.push_back(u);
    }
    const int n = result.camera.num_params();
    std::vector<int> free;
    for (int i = 0; i < n; ++i) {
      if (result.estimated[static_cast<size_t>(i)]) free.push_back(i);
    }
    Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(n, static_cast<int>(free.size()));
    for (size_t j = 0; j < free.size(); ++j) basis(free[j], static_cast<int>(j)) = 1.0;
    const detail::ModelParams camera{c.model, result.camera.params()};
    const detail::JointSystem system =
        detail::joint_system(detail::single_camera_problem(camera, basis, s.views, usable), 1);
    ASSERT_TRUE(system.ok);
    EXPECT_NEAR(system.ssr / result.num_points, result.rms_px * result.rms_px, 1e-12);
    double decrement = system.b.dot(system.S.ldlt().solve(system.b));
    for (const detail::JointFrameBlocks& frame : system.frames) {
      decrement += frame.g_f.dot(frame.H_ff.solve(frame.g_f));
    }
    EXPECT_LT(decrement, 1e-16 * system.ssr) << "the result is not the minimum over all views";
    expect_same_minimum(result, calibrate_without_sample(s.views, options_for(c.model)));
  }
}

// ds on a narrow lens (65 degrees) barely determines xi (models/double_sphere.h): a flat
// valley, where a sample of 40 views gives xi = -0.198 +- 0.066 and its fit is no better a
// start than the initial camera; the sample is not used.
TEST(RefinementTest, ASampleThatCannotTellTheNullCoefficientIsNotTheStart) {
  testing::SyntheticOptions so;
  so.num_views = 300;
  so.noise_px = 0.3;
  so.seed = 6;
  const Camera pinhole = testing::default_synthetic_camera();
  CameraParams p = CameraParams::Zero(DoubleSphereModel::kNumParams);
  p.head<5>() = pinhole.params().head<5>();
  p[DoubleSphereModel::kXi] = 0.1;
  p[DoubleSphereModel::kAlpha] = 0.58;
  const testing::SyntheticScene s =
      testing::make_scene(Camera(CameraModel::kDoubleSphere, p, 1280, 960), so);
  const CalibrationResult result = calibrate(s.views, options_for(CameraModel::kDoubleSphere));
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_FALSE(has_sample_stage(result));
  EXPECT_NEAR(result.rms_px, 0.3 * std::sqrt(2.0), 0.02);  // per point: two axes
}

// ds on a narrow lens with xi = 0.3 (the expert review's seeds): 40 views of it leave a
// flat valley along xi, whose fit stopped at xi = 0.63; started there the full solve ended
// at the bound xi = 1 (seed 23), at another minimum (24), or after 82 iterations instead of
// 9 (29). The sample is not the start there: the result is the one without it.
TEST(RefinementTest, AFlatValleyGivesTheSameMinimumAsWithoutTheSample) {
  const Camera pinhole = testing::default_synthetic_camera();
  CameraParams p = CameraParams::Zero(DoubleSphereModel::kNumParams);
  p.head<5>() = pinhole.params().head<5>();
  p[DoubleSphereModel::kXi] = 0.3;
  p[DoubleSphereModel::kAlpha] = 0.58;
  const Camera truth(CameraModel::kDoubleSphere, p, 1280, 960);
  for (unsigned seed : {23u, 24u, 29u}) {
    SCOPED_TRACE(seed);
    testing::SyntheticOptions so;
    so.num_views = 300;
    so.noise_px = 0.3;
    so.seed = seed;
    const testing::SyntheticScene s = testing::make_scene(truth, so);
    const CalibrationOptions options = options_for(CameraModel::kDoubleSphere);
    const CalibrationResult with = calibrate(s.views, options);
    expect_same_minimum(with, calibrate_without_sample(s.views, options));
    EXPECT_LT(with.camera.params()[DoubleSphereModel::kXi], 0.9);
    EXPECT_FALSE(has_sample_stage(with));  // (the same end after 82 iterations, seed 29)
  }
}

// opencv8 with k1..k6 free on a 65-degree lens: its numerator and denominator trade off
// (condition number 4e9, a warning says so), a flat valley of another kind; there the
// sample (40 views, the valley's far end) is not the start either: the expert review saw
// 97 iterations over all views from it against 85 without.
TEST(RefinementTest, AnIllConditionedSampleIsNotTheStart) {
  const Camera pinhole = testing::default_synthetic_camera();
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kOpencv8).num_params);
  p.head<kNumCommonParams>() = pinhole.params().head<kNumCommonParams>();
  p.segment<5>(kK1) = pinhole.params().segment<5>(kK1);
  p[model_info(CameraModel::kOpencv8).index_of("k4")] = 0.05;
  const Camera truth(CameraModel::kOpencv8, p, 1280, 960);
  testing::SyntheticOptions so;
  so.num_views = 300;
  so.noise_px = 0.3;
  so.seed = 2;
  testing::SyntheticScene s = testing::make_scene(truth, so);
  for (View& view : s.views) {  // As calib_bench gives them (float-rounded)
    for (Eigen::Vector2d& q : view.image_points) q = q.cast<float>().cast<double>();
  }
  CalibrationOptions options;  // No image size, as calib_app --corners without one.
  options.model = CameraModel::kOpencv8;
  const CalibrationResult with = calibrate(s.views, options);
  ASSERT_TRUE(with.ok()) << with.message;
  EXPECT_FALSE(has_sample_stage(with));
  expect_same_minimum(with, calibrate_without_sample(s.views, options));
}

}  // namespace
}  // namespace camcalib
