// select_model() (camcalib/model_selection.h): a pinhole model for pinhole data, a
// wide-angle model for a fisheye, on synthetic sets with truth and on OpenCV's sample.
#include "camcalib/model_selection.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "camcalib/io/corner_io.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

void print_table(const ModelSelection& s) {
  for (size_t i = 0; i < s.candidates.size(); ++i) {
    const ModelCandidate& c = s.candidates[i];
    std::printf("  %-34s %s cv %.4f px, fit %.4f px%s%s\n", c.name.c_str(), c.ok ? "ok" : "--",
                c.cv_rms_px, c.rms_px, static_cast<int>(i) == s.chosen ? "  <- chosen" : "",
                c.ok ? "" : ("  (" + c.problem + ")").c_str());
  }
}

CalibrationOptions sized(int w, int h) {
  CalibrationOptions options;
  options.image_width = w;
  options.image_height = h;
  return options;
}

TEST(ModelSelection, PinholeDataGetAPinholeModel) {
  testing::SyntheticOptions board;
  board.num_views = 15;
  board.noise_px = 0.3;
  board.distance = 1.5;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), board);
  const ModelSelection s = select_model(scene.views, default_model_candidates(sized(1280, 960)));
  print_table(s);
  ASSERT_TRUE(s.ok) << s.problem;
  EXPECT_EQ(s.candidates[s.chosen].options.model, CameraModel::kPinholeRadtan);
}

TEST(ModelSelection, AFisheyeGetsAWideAngleModel) {
  // An equidistant (kb4) fisheye with boards up to 80 degrees from the axis.
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kKb4).num_params);
  p[kFx] = p[kFy] = 360.0;
  p[kCx] = 639.5;
  p[kCy] = 479.5;
  p[kNumCommonParams] = 0.01;
  const Camera truth(CameraModel::kKb4, p, 1280, 960);
  testing::SyntheticOptions board;
  board.num_views = 15;
  board.noise_px = 0.3;
  board.rows = 6;
  board.cols = 8;
  board.distance = 1.2;
  const auto scene = testing::make_wide_scene(truth, board, 80.0 * M_PI / 180.0);
  const ModelSelection s = select_model(scene.views, default_model_candidates(sized(1280, 960)));
  print_table(s);
  ASSERT_TRUE(s.ok) << s.problem;
  const CameraModel chosen = s.candidates[s.chosen].options.model;
  EXPECT_TRUE(chosen == CameraModel::kKb4 || chosen == CameraModel::kDoubleSphere ||
              chosen == CameraModel::kEucm)
      << s.candidates[s.chosen].name;
}

TEST(ModelSelection, OpenCvSampleGetsAPinholeModel) {
  const CornerDirResult dir = read_corner_dir(CAMCALIB_SOURCE_DIR "/data/left", 25.0);
  ASSERT_TRUE(dir.ok());
  const ModelSelection s = select_model(dir.views, default_model_candidates(sized(640, 480)));
  print_table(s);
  ASSERT_TRUE(s.ok) << s.problem;
  EXPECT_EQ(s.candidates[s.chosen].options.model, CameraModel::kPinholeRadtan);
  // k1 alone fits the corners (RMS 0.2 px) but folds over at 48 degrees, before the image's
  // corners (the board never reaches them): no calibration of the image, not a candidate.
  // The chosen one unprojects the whole image.
  EXPECT_EQ(s.candidates[0].name, "pinhole-radtan k1");
  EXPECT_FALSE(s.candidates[0].ok);
  EXPECT_TRUE(s.candidates[0].excluded);
  EXPECT_FALSE(s.candidates[s.chosen].excluded);
  EXPECT_NE(s.candidates[0].problem.find("short of the image border"), std::string::npos)
      << s.candidates[0].problem;
  EXPECT_TRUE(calibrate(dir.views, s.candidates[s.chosen].options).camera.valid_region_covers_image());
  // Without the image size there is no border to check: k1 is scored, and chosen.
  const ModelSelection unsized = select_model(dir.views, default_model_candidates(CalibrationOptions{}));
  ASSERT_TRUE(unsized.ok) << unsized.problem;
  EXPECT_TRUE(unsized.candidates[0].ok) << unsized.candidates[0].problem;
  EXPECT_EQ(unsized.chosen, 0);
}

// The held-out views are scored over all their points: a gross outlier in one view counts
// (with outlier rejection it would be rejected and the score would be the noise alone).
TEST(ModelSelection, HeldOutViewsAreScoredOverAllPoints) {
  testing::SyntheticOptions board;
  board.num_views = 10;
  board.noise_px = 0.3;
  board.distance = 1.5;
  auto scene = testing::make_scene(testing::default_synthetic_camera(), board);
  scene.views[3].image_points[5] += Eigen::Vector2d(60.0, 0.0);
  std::vector<ModelCandidate> candidates = default_model_candidates(sized(1280, 960));
  candidates.resize(2);
  const ModelSelection s = select_model(scene.views, candidates);
  print_table(s);
  ASSERT_TRUE(s.ok) << s.problem;
  int points = 0;
  for (const View& v : scene.views) points += static_cast<int>(v.image_points.size());
  // The outlier alone adds about 60 / sqrt(points) to the RMS (less what the refit pose
  // absorbs): half that is still twice the noise.
  const double floor = 0.5 * 60.0 / std::sqrt(static_cast<double>(points));
  for (const ModelCandidate& c : s.candidates) {
    ASSERT_TRUE(c.ok) << c.name << ": " << c.problem;
    EXPECT_GT(c.cv_rms_px, floor) << c.name;
  }
}

// Between candidates with equally many coefficients, the lower score wins, not the first
// of the list.
TEST(ModelSelection, TiesOnCoefficientsGoToTheLowerScore) {
  testing::SyntheticOptions board;
  board.num_views = 10;
  board.noise_px = 0.3;
  board.distance = 1.5;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), board);
  std::vector<ModelCandidate> candidates = default_model_candidates(sized(1280, 960));
  candidates.resize(1);  // pinhole-radtan k1
  ModelCandidate p1 = candidates[0];
  p1.options.coefficients = std::vector<std::string>{"p1"};
  p1.name = "pinhole-radtan p1";
  candidates.insert(candidates.begin(), p1);  // the worse one first
  // A tolerance so loose that both are "not significantly worse than the best".
  const ModelSelection s = select_model(scene.views, candidates, 5, 1e6);
  print_table(s);
  ASSERT_TRUE(s.ok) << s.problem;
  ASSERT_TRUE(s.candidates[0].ok && s.candidates[1].ok);
  ASSERT_GT(s.candidates[0].cv_rms_px, s.candidates[1].cv_rms_px);
  EXPECT_EQ(s.chosen, 1);
}

TEST(ModelSelection, TooFewViewsSaySo) {
  testing::SyntheticOptions board;
  board.num_views = 3;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), board);
  const ModelSelection s = select_model(scene.views, default_model_candidates(sized(1280, 960)));
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.problem.find("at least 4 views"), std::string::npos);
}

}  // namespace
}  // namespace camcalib
