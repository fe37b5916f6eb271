// The warnings of a calibration that succeeded but should not be trusted blindly
// (src/pipeline/diagnostics.h): each is raised where it should be, and none on a good
// calibration.
#include "pipeline/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/data_left.h"
#include "support/monte_carlo.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::make_scene;
using testing::SyntheticOptions;

CalibrationOptions sized_options() {
  CalibrationOptions options;
  options.image_width = 1280;
  options.image_height = 960;
  return options;
}

std::string all_warnings(const CalibrationResult& result) {
  std::string out;
  for (const std::string& w : result.warnings) out += w + "\n";
  return out;
}

// Boards that fill the image, tilted: nothing to say.
SyntheticOptions good_board() {
  SyntheticOptions board;
  board.num_views = 20;
  board.noise_px = 0.3;
  board.distance = 1.3;
  board.max_tilt = 0.7;
  board.seed = 7;
  return board;
}

TEST(Diagnostics, NoneOnAGoodCalibration) {
  const auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  CalibrationOptions options = sized_options();
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_TRUE(result.warnings.empty()) << all_warnings(result);
}

TEST(Diagnostics, OutliersInAFewViewsNameThemAndSuggestTheDetection) {
  auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  for (const int v : {4, 11}) {  // Every third corner of two views is 6 px off.
    for (size_t i = 0; i < scene.views[v].image_points.size(); i += 3) {
      scene.views[v].image_points[i] += Eigen::Vector2d(6.0, -4.0);
    }
  }
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_THAT(all_warnings(result),
              AllOf(HasSubstr("were rejected as outliers"), HasSubstr("view view4"),
                    HasSubstr("view view11"), HasSubstr("another detector")));
}

TEST(Diagnostics, OutliersAtLargeRadiusSuggestAnotherModel) {
  auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  const Eigen::Vector2d centre(640.5, 478.2);
  for (View& view : scene.views) {  // The corners beyond 560 px from the centre, pushed out.
    for (Eigen::Vector2d& p : view.image_points) {
      if ((p - centre).norm() > 560.0) p += 5.0 * (p - centre).normalized();
    }
  }
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_THAT(all_warnings(result), AllOf(HasSubstr("outer fifth of the image radius"),
                                          HasSubstr("wide-angle model")));
}

TEST(Diagnostics, MoreThanTwoPercentSpreadOutIsStillSaid) {
  auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  int k = 0;
  for (View& view : scene.views) {  // 1 corner in 25, everywhere.
    for (size_t i = (k++ % 25); i < view.image_points.size(); i += 25) {
      view.image_points[i] += Eigen::Vector2d(-5.0, 5.0);
    }
  }
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_GT(result.num_outliers, 0.02 * 20 * 88);
  EXPECT_THAT(all_warnings(result), HasSubstr("were rejected as outliers"));
}

TEST(Diagnostics, FoldingDistortionIsSaid) {
  const Camera good = testing::default_synthetic_camera();
  EXPECT_EQ(detail::folding_warning(good), "");
  Camera folding = good;
  folding.set_param(kP1, 0.2);  // tangential strong enough to fold inside the image
  EXPECT_THAT(detail::folding_warning(folding), HasSubstr("folds inside the image"));
  Camera no_size = folding;
  no_size.set_image_size(0, 0);
  EXPECT_EQ(detail::folding_warning(no_size), "");
}

TEST(Diagnostics, RationalDenominatorRootInsideTheImageIsSaid) {
  CameraParams params = CameraParams::Zero(model_info(CameraModel::kOpencv8).num_params);
  params[kFx] = params[kFy] = 500.0;
  params[kCx] = 639.5;
  params[kCy] = 479.5;
  Camera camera(CameraModel::kOpencv8, params, 1280, 960);
  EXPECT_EQ(detail::folding_warning(camera), "");
  camera.set_param(camera.param_index("k4"), -1.0);  // 1 - r^2: a root at r = 1 < 1.6
  EXPECT_THAT(detail::folding_warning(camera), HasSubstr("rational denominator"));
}

TEST(Diagnostics, SmallCentredBoardsLeaveCoefficientsUndeterminedAndBordersUncovered) {
  SyntheticOptions board;
  board.num_views = 12;
  board.noise_px = 0.3;
  board.distance = 5.0;  // a small board in the middle of the image
  const auto scene = make_scene(testing::default_synthetic_camera(), board);
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok()) << result.message;
  const std::string warnings = all_warnings(result);
  EXPECT_THAT(warnings, AllOf(HasSubstr("parameters not determined by the data"), HasSubstr("k3")));
  EXPECT_THAT(warnings, AllOf(HasSubstr("no corner was detected near the left border"),
                              HasSubstr("the bottom-right corner")));
  EXPECT_THAT(warnings, HasSubstr("correlation above 0.99"));
}

TEST(Diagnostics, NearNullDirectionOfTheReducedSystemIsNamed) {
  const auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok());
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(result.camera.num_params(), 2);
  basis(kFx, 0) = 1.0;
  basis(kCx, 1) = 1.0;
  Eigen::MatrixXd S(2, 2);
  S << 4.0, 2.0 * (1.0 - 1e-10), 2.0 * (1.0 - 1e-10), 1.0;
  const auto lines = detail::determination_warnings(result, S, basis);
  ASSERT_FALSE(lines.empty());
  EXPECT_THAT(lines.back(), AllOf(HasSubstr("barely determine a combination of fx and cx"),
                                  HasSubstr("condition number")));
}

TEST(Diagnostics, FewViewsAndNoTiltAreSaid) {
  SyntheticOptions board = good_board();
  board.num_views = 4;
  board.max_tilt = 0.15;
  const auto scene = make_scene(testing::default_synthetic_camera(), board);
  CalibrationOptions options = sized_options();
  options.coefficients = std::vector<std::string>{"k1", "k2"};
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_THAT(all_warnings(result), AllOf(HasSubstr("only 4 views were used"),
                                          HasSubstr("no board is tilted more than")));
}

// One draw of bench/mc_study's scene for `id` (tests/support/monte_carlo.h: 12 views of a
// 6 x 8 board, 0.3 px noise, started at the truth).
CalibrationResult monte_carlo_draw(CameraModel id, unsigned seed) {
  const testing::InitSet set = testing::make_init_set(id, 50, 101);
  SyntheticOptions so;
  so.num_views = 12;
  so.rows = 6;
  so.cols = 8;
  so.distance = 1.2;
  so.noise_px = 0.3;
  so.seed = seed;
  const double half = 0.5 * set.fov_deg * M_PI / 180.0;
  const auto scene =
      testing::make_wide_scene(set.truth, so, 0.95 * std::min(half, set.truth.max_angle()));
  CalibrationOptions options = sized_options();
  options.model = id;
  options.coefficients = testing::spread_coefficients(id);
  options.initial_guess = set.truth;
  options.reject_outliers = false;
  return calibrate(scene.views, options);
}

// opencv8 with k1 k2 p1 p2 k4 on 105-degree data: k1 and k4 trade off along a lopsided
// valley, and the reported standard deviations are half the Monte Carlo spread
// (docs/method.md, "pinhole-radtan and opencv8"): said. On kb4's and eucm's cameras of the
// same study (within 10% of the spread) nothing is said.
TEST(Diagnostics, StandardDeviationsTheLinearisationDoesNotDescribeAreSaid) {
  for (unsigned seed : {1u, 2u}) {
    const CalibrationResult rational = monte_carlo_draw(CameraModel::kOpencv8, seed);
    ASSERT_TRUE(rational.ok()) << rational.message;
    EXPECT_THAT(all_warnings(rational),
                AllOf(HasSubstr("are a linearisation that does not hold here"), HasSubstr("k1"),
                      HasSubstr("k4")))
        << "seed " << seed;
    for (CameraModel id : {CameraModel::kKb4, CameraModel::kEucm, CameraModel::kPinholeRadtan}) {
      const CalibrationResult fine = monte_carlo_draw(id, seed);
      ASSERT_TRUE(fine.ok()) << fine.message;
      EXPECT_THAT(all_warnings(fine),
                  ::testing::Not(HasSubstr("linearisation that does not hold")))
          << model_info(id).name << " seed " << seed;
    }
  }
}

// A parameter at the end of its model's valid range (ModelInfo::param_ranges) is said, by
// name and bound, whatever the model; not when it is inside, or not estimated.
TEST(Diagnostics, ParameterAtTheBoundOfItsRangeIsSaid) {
  for (const ModelInfo& info : all_models()) {
    for (const ParamRange& range : info.param_ranges) {
      CameraParams params = CameraParams::Zero(info.num_params);
      params[kFx] = params[kFy] = 500.0;
      params[kCx] = 639.5;
      params[kCy] = 479.5;
      // Every other ranged parameter in the middle of its range.
      const auto inside = [](const ParamRange& r) {
        return std::isfinite(r.upper) ? 0.5 * (r.lower + r.upper) : r.lower + 1.0;
      };
      for (const ParamRange& other : info.param_ranges) params[other.index] = inside(other);
      CalibrationResult result;
      result.camera = Camera(info.id, params, 1280, 960);
      result.estimated.fill(true);
      EXPECT_TRUE(detail::bound_warnings(result).empty()) << info.name;
      for (const double end : {range.lower, range.upper}) {
        if (!std::isfinite(end)) continue;
        // At the end, and a ten-thousandth of the range inside it.
        const double width = std::isfinite(range.upper) && std::isfinite(range.lower)
                                 ? range.upper - range.lower : 1.0;
        for (const double value : {end, end + (end == range.lower ? 1e-4 : -1e-4) * width}) {
          result.camera.set_param(range.index, value);
          const std::vector<std::string> lines = detail::bound_warnings(result);
          ASSERT_EQ(lines.size(), 1u) << info.name << " " << info.param_names[range.index];
          EXPECT_THAT(lines[0], AllOf(HasSubstr(info.param_names[range.index] + " = "),
                                      HasSubstr(end == range.lower ? "lower bound" : "upper bound"),
                                      HasSubstr("try another lens model")));
          EXPECT_THAT(lines[0], Not(HasSubstr("(" + info.name)));  // the others, not itself
        }
        // Not estimated (held by the user): nothing to say.
        result.estimated[static_cast<size_t>(range.index)] = false;
        EXPECT_TRUE(detail::bound_warnings(result).empty());
        result.estimated[static_cast<size_t>(range.index)] = true;
        result.camera.set_param(range.index, inside(range));
      }
    }
  }
  // eucm's alpha at 1, exactly the line a user reads.
  const ModelInfo& eucm = model_info(CameraModel::kEucm);
  ASSERT_FALSE(eucm.param_ranges.empty());
  CameraParams params = CameraParams::Zero(eucm.num_params);
  params << 500.0, 500.0, 639.5, 479.5, 0.0, 1.0, 1.2;
  CalibrationResult result;
  result.camera = Camera(CameraModel::kEucm, params, 1280, 960);
  result.estimated.fill(true);
  const std::vector<std::string> lines = detail::bound_warnings(result);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], HasSubstr("the eucm model's alpha = 1 is at the upper bound 1 of its valid range [0, 1]"));
}

// With a parameter at its bound, rejection in a few views is put down to the model.
TEST(Diagnostics, OutliersWithTheModelAtItsBoundDoNotBlameTheDetections) {
  auto scene = make_scene(testing::default_synthetic_camera(), good_board());
  for (const int v : {4, 11}) {
    for (size_t i = 0; i < scene.views[v].image_points.size(); i += 3) {
      scene.views[v].image_points[i] += Eigen::Vector2d(6.0, -4.0);
    }
  }
  const CalibrationResult result = calibrate(scene.views, sized_options());
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_THAT(detail::outlier_warning(scene.views, result, false), HasSubstr("the detections there look wrong"));
  const std::string line = detail::outlier_warning(scene.views, result, true);
  EXPECT_THAT(line, AllOf(HasSubstr("view view4"), HasSubstr("at the bound of its range"),
                          Not(HasSubstr("detections there look wrong"))));
}

// OpenCV's sample with eucm: the fit pins alpha at 1 and rejects corners of left02; the
// warnings say alpha is at its bound and do not blame left02's detections.
TEST(Diagnostics, EucmOnTheLeftSampleSaysAlphaIsAtItsBound) {
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  options.model = CameraModel::kEucm;
  const CalibrationResult result = calibrate(testing::left_sample_views(25.0), options);
  ASSERT_TRUE(result.ok()) << result.message;
  const std::string warnings = all_warnings(result);
  EXPECT_THAT(warnings, HasSubstr("the eucm model's alpha = "));
  EXPECT_THAT(warnings, HasSubstr("at the upper bound 1 of its valid range [0, 1]"));
  EXPECT_THAT(warnings, Not(HasSubstr("the detections there look wrong")));
  // The bound's warning says the standard deviations do not hold; no linearity warning
  // with numbers from a profile across the bound.
  EXPECT_THAT(warnings, HasSubstr("the standard deviations (a linearisation about a minimum "
                                  "inside the range) do not hold"));
  EXPECT_THAT(warnings, Not(HasSubstr("linearisation that does not hold")));
  std::printf("alpha %.9f, %d outliers\n%s", result.camera.params()[result.camera.param_index("alpha")],
              result.num_outliers, warnings.c_str());
}

// A valid region that stops short of the image border is a warning whose remedy fits the
// case: on OpenCV's sample (whose boards never reach the image corners) k1 alone folds at
// 48 degrees and needs k2 to bend back; kb4's four coefficients fold at 41, and the higher
// ones are the cause; k1, k2 reach the border and say nothing.
TEST(Diagnostics, AValidRegionShortOfTheImageSaysWhatToEstimate) {
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  const std::vector<View> views = testing::left_sample_views(25.0);
  options.coefficients = std::vector<std::string>{"k1"};
  CalibrationResult r = calibrate(views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_FALSE(r.camera.valid_region_covers_image());
  EXPECT_THAT(all_warnings(r), AllOf(HasSubstr("pinhole-radtan model is valid only up to 4"),
                                     HasSubstr("estimate more coefficients (--distortion k1,k2), "
                                               "or use a wide-angle model")));
  options.coefficients = std::vector<std::string>{"k1", "k2"};
  r = calibrate(views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.camera.valid_region_covers_image());
  EXPECT_THAT(all_warnings(r), Not(HasSubstr("valid only up to")));
  options.coefficients.reset();
  options.model = CameraModel::kKb4;
  r = calibrate(views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_THAT(all_warnings(r), AllOf(HasSubstr("kb4 model is valid only up to 4"),
                                     HasSubstr("estimate fewer coefficients (--distortion k1,k2): "
                                               "the corners do not reach the image border")));
  EXPECT_THAT(all_warnings(r), Not(HasSubstr("wide-angle model")));
}

}  // namespace
}  // namespace camcalib
