// Gross outliers: a robust first solve, rejection at a multiple of the robust sigma,
// then plain least squares on the inliers (issue acceptance numbers, fixed seeds).
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "camcalib/calibrate.h"
#include "pipeline/outliers.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

// Single-threaded, so that every number here is the same from run to run (Ceres'
// threaded sums vary in the last bits).
CalibrationResult calibrate_1(const std::vector<View>& views, CalibrationOptions options = {}) {
  options.num_threads = 1;
  return calibrate(views, options);
}

struct Contaminated {
  testing::SyntheticScene scene;
  std::vector<View> views;                  // scene.views with outliers planted
  std::vector<std::set<int>> planted;       // per view, indices moved
  int num_planted = 0;
};

// 30 views of an 8x11 board, 0.3 px noise, `fraction` of the corners moved 5-40 px.
Contaminated contaminate(unsigned seed, double fraction = 0.03) {
  Contaminated c;
  testing::SyntheticOptions so;
  so.num_views = 30;
  so.noise_px = 0.3;
  so.seed = seed;
  c.scene = testing::make_scene(testing::default_synthetic_camera(), so);
  c.views = c.scene.views;
  c.planted.resize(c.views.size());
  std::mt19937_64 rng(seed * 7919 + 1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (size_t v = 0; v < c.views.size(); ++v) {
    for (size_t i = 0; i < c.views[v].image_points.size(); ++i) {
      if (uniform(rng) >= fraction) continue;
      const double length = 5.0 + 35.0 * uniform(rng);
      const double angle = 2.0 * M_PI * uniform(rng);
      c.views[v].image_points[i] += length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      c.planted[v].insert(static_cast<int>(i));
      ++c.num_planted;
    }
  }
  return c;
}

TEST(OutliersTest, AcceptanceOnThirtyViewsWithThreePercentOutliers) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Contaminated c = contaminate(seed);
    ASSERT_GT(c.num_planted, 50);
    const CalibrationResult clean = calibrate_1(c.scene.views);
    const CalibrationResult robust = calibrate_1(c.views);
    ASSERT_TRUE(clean.ok() && robust.ok()) << robust.message;

    const CameraParams& truth = c.scene.camera.params();
    double clean_error = 0.0, robust_error = 0.0;
    for (int p : {kFx, kFy, kCx, kCy}) {
      const double e_clean = std::abs(clean.camera.params()[p] - truth[p]);
      const double e_robust = std::abs(robust.camera.params()[p] - truth[p]);
      // Per parameter, against the clean error or a tenth of its standard deviation,
      // whichever is larger (a clean error can be near 0 by chance).
      EXPECT_LE(e_robust, 1.5 * std::max(e_clean, 0.1 * clean.std_dev[p]))
          << Camera().param_name(p) << " seed " << seed;
      clean_error += e_clean * e_clean;
      robust_error += e_robust * e_robust;
    }
    EXPECT_LE(std::sqrt(robust_error), 1.5 * std::sqrt(clean_error)) << "seed " << seed;
    EXPECT_NEAR(robust.rms_px, clean.rms_px, 0.05 * clean.rms_px) << "seed " << seed;

    int found = 0, false_alarms = 0;
    for (size_t v = 0; v < c.views.size(); ++v) {
      for (int i : robust.views[v].outlier_indices) {
        if (c.planted[v].count(i)) {
          ++found;
        } else {
          ++false_alarms;
        }
      }
    }
    std::printf("seed %u: planted %d, found %d, false %d; |d(fx fy cx cy)| clean %.4f robust "
                "%.4f px; rms clean %.4f robust %.4f px\n",
                seed, c.num_planted, found, false_alarms, std::sqrt(clean_error),
                std::sqrt(robust_error), clean.rms_px, robust.rms_px);
    EXPECT_GE(found, 0.9 * c.num_planted) << "seed " << seed;
    EXPECT_LE(false_alarms, 0.002 * (30 * 88)) << "seed " << seed;
    EXPECT_EQ(robust.num_outliers, found + false_alarms);
    EXPECT_EQ(robust.num_points + robust.num_outliers, 30 * 88);
  }
}

TEST(OutliersTest, WithoutRejectionTheOutliersPullThePrincipalPoint) {
  const Contaminated c = contaminate(1);
  CalibrationOptions options;
  options.reject_outliers = false;
  const CalibrationResult plain = calibrate_1(c.views, options);
  const CalibrationResult robust = calibrate_1(c.views);
  ASSERT_TRUE(plain.ok() && robust.ok());
  const CameraParams& truth = c.scene.camera.params();
  const double plain_error = std::hypot(plain.camera.params()[kCx] - truth[kCx],
                                        plain.camera.params()[kCy] - truth[kCy]);
  const double robust_error = std::hypot(robust.camera.params()[kCx] - truth[kCx],
                                         robust.camera.params()[kCy] - truth[kCy]);
  std::printf("principal point error: without rejection %.2f px, with %.3f px\n", plain_error,
              robust_error);
  EXPECT_GT(plain_error, 3.0 * robust_error);
  EXPECT_EQ(plain.num_outliers, 0);
  EXPECT_GT(plain.rms_px, 2.0 * robust.rms_px);
}

TEST(OutliersTest, CleanGaussianDataLosesUnderOneInAThousand) {
  int rejected = 0, total = 0;
  for (unsigned seed = 10; seed < 20; ++seed) {
    testing::SyntheticOptions so;
    so.num_views = 30;
    so.noise_px = 0.3;
    so.seed = seed;
    const auto scene = testing::make_scene(testing::default_synthetic_camera(), so);
    const CalibrationResult result = calibrate_1(scene.views);
    ASSERT_TRUE(result.ok()) << result.message;
    rejected += result.num_outliers;
    total += result.num_points + result.num_outliers;
    EXPECT_NEAR(result.robust_sigma_px, 0.3, 0.03);
  }
  std::printf("clean data: %d of %d points rejected\n", rejected, total);
  EXPECT_LT(rejected, 0.001 * total) << rejected << " of " << total;
}

TEST(OutliersTest, OnCleanDataTheResultIsTheLeastSquaresOne) {
  testing::SyntheticOptions so;
  so.num_views = 15;
  so.noise_px = 0.3;
  const auto scene = testing::make_scene(testing::default_synthetic_camera(), so);
  // One thread: Ceres' multi-threaded sums differ in the last bits from run to run, and a
  // poorly determined k3 can then stop 1e-7 apart; with one thread the runs are the same.
  CalibrationOptions plain;
  plain.reject_outliers = false;
  plain.num_threads = 1;
  CalibrationOptions robust;
  robust.num_threads = 1;
  const CalibrationResult a = calibrate_1(scene.views, plain);
  const CalibrationResult b = calibrate_1(scene.views, robust);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(b.num_outliers, 0);
  for (int i = 0; i < static_cast<int>(PinholeRadtanModel::kNumParams); ++i) {
    EXPECT_EQ(a.camera.params()[i], b.camera.params()[i]) << Camera().param_name(i);
  }
  EXPECT_EQ(a.rms_px, b.rms_px);
}

TEST(OutliersTest, AFewOutliersGiveTheLeastSquaresFitOfTheInliers) {
  // Two outliers (4 px, over 10 sigma) in 2640 points: under 0.1%, so no robust passes;
  // they are removed from the least-squares fit, which is then polished (Gauss-Newton).
  // It must be the least-squares fit of the inliers, as a plain solve without them gives.
  Contaminated c = contaminate(6, 0.0);
  c.views[3].image_points[10] += Eigen::Vector2d(4.0, -1.0);
  c.views[17].image_points[40] += Eigen::Vector2d(-3.0, 3.0);
  const CalibrationResult robust = calibrate_1(c.views);
  ASSERT_TRUE(robust.ok()) << robust.message;
  EXPECT_EQ(robust.num_outliers, 2);
  EXPECT_EQ(robust.views[3].outlier_indices, std::vector<int>{10});
  EXPECT_EQ(robust.views[17].outlier_indices, std::vector<int>{40});
  std::vector<std::string> stages;
  for (const auto& stage : robust.stages) stages.push_back(stage.name);
  EXPECT_EQ(stages, (std::vector<std::string>{"homographies", "closed form", "distortion",
                                               "least squares", "inliers (Gauss-Newton polish)",
                                               "refinement"}));

  std::vector<View> inliers = c.views;
  for (auto [v, i] : {std::pair<int, int>{3, 10}, {17, 40}}) {
    inliers[v].board_points.erase(inliers[v].board_points.begin() + i);
    inliers[v].image_points.erase(inliers[v].image_points.begin() + i);
  }
  CalibrationOptions plain;
  plain.reject_outliers = false;
  const CalibrationResult reference = calibrate_1(inliers, plain);
  ASSERT_TRUE(reference.ok());
  for (int p = 0; p < static_cast<int>(PinholeRadtanModel::kNumParams); ++p) {
    EXPECT_NEAR(robust.camera.params()[p], reference.camera.params()[p],
                1e-8 * std::max(1.0, std::abs(reference.camera.params()[p])))
        << Camera().param_name(p);
    EXPECT_NEAR(robust.std_dev[p], reference.std_dev[p], 1e-6 * reference.std_dev[p] + 1e-15);
  }
  EXPECT_NEAR(robust.rms_px, reference.rms_px, 1e-12);
}

TEST(OutliersTest, AViewThatIsMostlyOutliersIsDroppedWithAWarning) {
  Contaminated c = contaminate(4, 0.0);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  View& bad = c.views[5];
  for (size_t i = 0; i < bad.image_points.size(); i += 3) {
    bad.image_points[i] += Eigen::Vector2d(u(rng), u(rng)).normalized() * 20.0;
  }
  for (size_t i = 1; i < bad.image_points.size(); i += 3) {
    bad.image_points[i] += Eigen::Vector2d(u(rng), u(rng)).normalized() * 25.0;
  }
  const CalibrationResult result = calibrate_1(c.views);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_FALSE(result.views[5].used);
  EXPECT_NE(result.views[5].problem.find("outliers"), std::string::npos);
  EXPECT_EQ(result.num_used_views, 29);
  bool warned = false;
  for (const auto& w : result.warnings) warned |= w.find("view5") != std::string::npos;
  EXPECT_TRUE(warned);
  // The rest is still calibrated well.
  const CameraParams& truth = c.scene.camera.params();
  EXPECT_NEAR(result.camera.params()[kFx], truth[kFx], 5 * result.std_dev[kFx]);
}

// The last round of rejection only classifies: a view found mostly outliers there stays
// (flagged, not dropped), with the warning that the rounds did not settle. Reached here by
// allowing no rounds at all (outliers.h: max_rejection_rounds).
TEST(OutliersTest, TheLastRoundDropsNoView) {
  Contaminated c = contaminate(5, 0.03);
  View& bad = c.views[7];
  for (size_t i = 0; i < bad.image_points.size(); ++i) {
    if (i % 5 != 0) bad.image_points[i] += Eigen::Vector2d(25.0, -10.0 * static_cast<double>(i % 3));
  }
  const int saved = detail::max_rejection_rounds;
  detail::max_rejection_rounds = 0;
  const CalibrationResult result = calibrate_1(c.views);
  detail::max_rejection_rounds = saved;
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_TRUE(result.views[7].used);
  // It keeps the flags it was fitted with (enough inliers for its pose), and is named.
  EXPECT_GE(static_cast<int>(bad.image_points.size()) - result.views[7].num_outliers, 4);
  bool unsettled = false;
  for (const auto& w : result.warnings) {
    unsettled |= w.find("did not settle") != std::string::npos &&
                 w.find("kept with the flags it was fitted with: view") != std::string::npos;
  }
  EXPECT_TRUE(unsettled);
  // With the rounds, the view is dropped.
  const CalibrationResult rounds = calibrate_1(c.views);
  ASSERT_TRUE(rounds.ok()) << rounds.message;
  EXPECT_FALSE(rounds.views[7].used);
}

}  // namespace
}  // namespace camcalib
