// Projection uncertainty (camcalib/uncertainty.h): the same covariance as mrcal 2.2's
// projection_uncertainty on the same problem, the spread of a Monte Carlo over noise
// draws, and the failures.
#include "camcalib/uncertainty.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/mrcal.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

using testing::make_scene;
using testing::SyntheticOptions;
using testing::SyntheticScene;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Query {
  Eigen::Vector2d pixel;
  double distance;
};

// Runs tests/mrcal/mrcal_uncertainty.py on camcalib's solution; the covariances, one per
// query, and mrcal's RMS of the residuals.
std::vector<Eigen::Matrix2d> mrcal_covariances(const CalibrationResult& result,
                                               const SyntheticOptions& board,
                                               const std::vector<View>& views,
                                               const std::vector<Query>& queries,
                                               double* mrcal_rms) {
  nlohmann::json spec = testing::mrcal_problem(result, board, views);
  for (const Query& q : queries) {
    nlohmann::json query;
    query["pixel"] = {q.pixel.x(), q.pixel.y()};
    query["distance"] = std::isinf(q.distance) ? nlohmann::json(nullptr) : nlohmann::json(q.distance);
    spec["queries"].push_back(query);
  }
  const nlohmann::json answer = testing::run_mrcal_script("mrcal_uncertainty.py", spec);
  *mrcal_rms = answer.at("rms_px").get<double>();
  std::vector<Eigen::Matrix2d> covariances;
  for (const auto& c : answer.at("covariances")) {
    Eigen::Matrix2d m;
    m << c[0].get<double>(), c[1].get<double>(), c[2].get<double>(), c[3].get<double>();
    covariances.push_back(m);
  }
  return covariances;
}

void expect_same_as_mrcal(const Camera& truth, const CalibrationOptions& options_in,
                          int num_views, int rows, int cols, double wide_angle = 0.0) {
  CAMCALIB_REQUIRE_MRCAL_OR_SKIP();
  SyntheticOptions board;
  board.num_views = num_views;
  board.rows = rows;
  board.cols = cols;
  board.square = 0.04;
  board.noise_px = 0.3;
  board.seed = 5;
  const SyntheticScene scene =
      wide_angle > 0.0 ? testing::make_wide_scene(truth, board, wide_angle) : make_scene(truth, board);
  ASSERT_EQ(scene.views.size(), static_cast<size_t>(num_views));
  CalibrationOptions options = options_in;
  options.reject_outliers = false;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_GT(result.pixel_noise_px, 0.1);
  const double w = truth.image_width(), h = truth.image_height();
  std::vector<Query> queries;
  for (const double distance : {kInfinity, 0.3, 1.0, 5.0}) {
    for (const Eigen::Vector2d& pixel :
         {Eigen::Vector2d(0.5 * (w - 1), 0.5 * (h - 1)), Eigen::Vector2d(40.0, 30.0),
          Eigen::Vector2d(w - 60.0, 0.7 * h), Eigen::Vector2d(0.3 * w, h - 20.0)}) {
      queries.push_back({pixel, distance});
    }
  }
  double mrcal_rms = 0.0;
  const std::vector<Eigen::Matrix2d> expected =
      mrcal_covariances(result, board, scene.views, queries, &mrcal_rms);
  ASSERT_EQ(expected.size(), queries.size());
  // The same residuals: mrcal reads the problem as camcalib does.
  EXPECT_NEAR(mrcal_rms, result.rms_px, 1e-9 * result.rms_px);
  double worst = 0.0;
  for (size_t i = 0; i < queries.size(); ++i) {
    const ProjectionUncertainty u =
        projection_uncertainty(result, queries[i].pixel, queries[i].distance);
    // The rational fit's valid region need not reach the image corners (the boards do
    // not); every other pixel has an answer.
    if (!u.ok && result.camera.model() == CameraModel::kOpencv8 && i % 4 == 1) continue;
    ASSERT_TRUE(u.ok) << "pixel " << queries[i].pixel.transpose();
    const double relative = (u.covariance - expected[i]).norm() / expected[i].norm();
    worst = std::max(worst, relative);
    EXPECT_LT(relative, 1e-6) << "pixel " << queries[i].pixel.transpose() << " distance "
                              << queries[i].distance << "\nours\n" << u.covariance
                              << "\nmrcal\n" << expected[i];
  }
  std::printf("largest relative difference to mrcal's covariance: %.2g\n", worst);
}

TEST(ProjectionUncertainty, SameAsMrcalForPinholeRadtan) {
  // mrcal's LENSMODEL_OPENCV5 is pinhole-radtan without skew.
  expect_same_as_mrcal(testing::default_synthetic_camera(), {}, 12, 6, 8);
}

TEST(ProjectionUncertainty, SameAsMrcalForOpencv8) {
  // mrcal's LENSMODEL_OPENCV8 is opencv8 without skew; a strongly rational lens (the
  // opencv8 tests' coefficients), boards up to 50 degrees from the axis.
  CameraParams params(13);
  params << 812.0, 0.997 * 812.0, 640.3, 479.6, 0.0, 22.4, 8.3, 0.2, 1e-4, 2e-4, 22.8, 15.1, 1.6;
  const Camera truth(CameraModel::kOpencv8, params, 1280, 960);
  CalibrationOptions options;
  options.model = CameraModel::kOpencv8;
  expect_same_as_mrcal(truth, options, 20, 8, 11, 50.0 * M_PI / 180.0);
}

// The board unit does not change the uncertainty (the translation part scales with it).
TEST(ProjectionUncertainty, IndependentOfTheBoardUnit) {
  SyntheticOptions board;
  board.num_views = 10;
  board.noise_px = 0.3;
  const Camera truth = testing::default_synthetic_camera();
  const SyntheticScene scene = make_scene(truth, board);
  std::vector<View> scaled = scene.views;
  for (View& v : scaled) {
    for (auto& b : v.board_points) b *= 1000.0;
  }
  CalibrationOptions options;
  options.reject_outliers = false;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  const CalibrationResult a = calibrate(scene.views, options);
  const CalibrationResult b = calibrate(scaled, options);
  ASSERT_TRUE(a.ok() && b.ok());
  const Eigen::Vector2d pixel(300.0, 200.0);
  const ProjectionUncertainty ua = projection_uncertainty(a, pixel, 20.0);
  const ProjectionUncertainty ub = projection_uncertainty(b, pixel, 20000.0);
  ASSERT_TRUE(ua.ok && ub.ok);
  EXPECT_NEAR(ua.worst_sigma_px, ub.worst_sigma_px, 1e-6 * ua.worst_sigma_px);
}

// A Monte Carlo over noise draws: re-solve, then project the ray seen at the pixel with
// each solution, its camera frame aligned as mean-pcam defines it (the mean over views of
// T_cam_board' T_cam_board^-1). Its spread is the predicted one within 10%.
TEST(ProjectionUncertainty, MatchesMonteCarloSpread) {
  SyntheticOptions board;
  board.num_views = 8;
  board.rows = 6;
  board.cols = 8;
  board.noise_px = 0.0;
  board.seed = 3;
  const Camera truth = testing::default_synthetic_camera();
  const SyntheticScene scene = make_scene(truth, board);
  CalibrationOptions options;
  options.reject_outliers = false;
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  options.num_threads = 1;
  CalibrationResult reference = calibrate(scene.views_clean, options);
  ASSERT_TRUE(reference.ok()) << reference.message;
  const double sigma = 0.5;
  reference.pixel_noise_px = sigma;  // the noise of the draws below
  options.initial_guess = reference.camera;

  const std::vector<Query> queries = {{{639.5, 479.5}, kInfinity},
                                      {{100.0, 80.0}, kInfinity},
                                      {{639.5, 479.5}, 3.0 * 7.0},
                                      {{1100.0, 850.0}, 2.0 * 7.0}};
  std::vector<Eigen::Vector3d> bearings;
  for (const Query& q : queries) {
    Eigen::Vector3d b;
    ASSERT_TRUE(reference.camera.unproject(q.pixel, &b));
    bearings.push_back(b);
  }
  const int draws = 300;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0.0, sigma);
  std::vector<std::vector<Eigen::Vector2d>> projected(queries.size());
  for (int d = 0; d < draws; ++d) {
    std::vector<View> noisy = scene.views_clean;
    for (View& v : noisy) {
      for (auto& p : v.image_points) p += Eigen::Vector2d(gauss(rng), gauss(rng));
    }
    const CalibrationResult solved = calibrate(noisy, options);
    ASSERT_TRUE(solved.ok()) << solved.message;
    for (size_t q = 0; q < queries.size(); ++q) {
      const bool at_infinity = std::isinf(queries[q].distance);
      const Eigen::Vector3d p = at_infinity ? bearings[q] : Eigen::Vector3d(queries[q].distance * bearings[q]);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t v = 0; v < noisy.size(); ++v) {
        const SE3 moved = solved.views[v].T_cam_board * reference.views[v].T_cam_board.inverse();
        mean += at_infinity ? Eigen::Vector3d(moved.rotation() * p) : Eigen::Vector3d(moved * p);
      }
      mean /= static_cast<double>(noisy.size());
      Eigen::Vector2d pixel;
      ASSERT_TRUE(solved.camera.project(mean, &pixel));
      projected[q].push_back(pixel);
    }
  }
  for (size_t q = 0; q < queries.size(); ++q) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : projected[q]) mean += p;
    mean /= draws;
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    for (const auto& p : projected[q]) covariance += (p - mean) * (p - mean).transpose();
    covariance /= draws - 1;
    const double observed = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance)
                                          .eigenvalues()[1]);
    const ProjectionUncertainty predicted =
        projection_uncertainty(reference, queries[q].pixel, queries[q].distance);
    ASSERT_TRUE(predicted.ok);
    EXPECT_NEAR(observed, predicted.worst_sigma_px, 0.1 * predicted.worst_sigma_px)
        << "query " << q;
    std::printf("query %zu: Monte Carlo %.4f px, predicted %.4f px\n", q, observed,
                predicted.worst_sigma_px);
  }
}

TEST(ProjectionUncertainty, GridCoversTheImage) {
  SyntheticOptions board;
  board.num_views = 10;
  board.noise_px = 0.3;
  const Camera truth = testing::default_synthetic_camera();
  const SyntheticScene scene = make_scene(truth, board);
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok());
  const UncertaintyGrid grid = projection_uncertainty_grid(result, kInfinity, 40);
  EXPECT_EQ(grid.step_px, 1279 / 39);
  EXPECT_EQ(grid.columns, 1279 / grid.step_px + 1);
  EXPECT_EQ(grid.rows, 959 / grid.step_px + 1);
  ASSERT_EQ(grid.values_px.size(), static_cast<size_t>(grid.columns * grid.rows));
  const ProjectionUncertainty corner = projection_uncertainty(
      result, Eigen::Vector2d(grid.step_px * 2.0, grid.step_px * 1.0), kInfinity);
  EXPECT_DOUBLE_EQ(grid.values_px[static_cast<size_t>(1 * grid.columns + 2)], corner.worst_sigma_px);
  EXPECT_GT(grid.centre_px, 0.0);
  EXPECT_LE(grid.centre_px, grid.max_px);
  EXPECT_LE(grid.median_px, grid.max_px);
  // The centre is better determined than the corners of the image.
  EXPECT_LT(grid.centre_px, grid.values_px.front());
}

TEST(ProjectionUncertainty, NotOkWithoutAnAnswer) {
  CalibrationResult failed;  // never calibrated
  EXPECT_FALSE(projection_uncertainty(failed, {1.0, 2.0}).ok);
  SyntheticOptions board;
  board.num_views = 6;
  board.noise_px = 0.3;
  const SyntheticScene scene = make_scene(testing::default_synthetic_camera(), board);
  const CalibrationResult result = calibrate(scene.views);
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(projection_uncertainty(result, {600.0, 400.0}).ok);
  EXPECT_FALSE(projection_uncertainty(result, {600.0, 400.0}, 0.0).ok);
  EXPECT_FALSE(projection_uncertainty(result, {600.0, 400.0}, -1.0).ok);
  EXPECT_FALSE(projection_uncertainty(result, {600.0, 400.0}, std::nan("")).ok);
  EXPECT_FALSE(projection_uncertainty(result, {std::nan(""), 400.0}).ok);
  // No image size: no grid.
  EXPECT_TRUE(projection_uncertainty_grid(result).values_px.empty());
}

// Without redundancy (2 x points <= free parameters) calibrate() leaves pixel_noise_px at 0:
// the uncertainty is then unknown, not a valid 0 px.
TEST(ProjectionUncertainty, NotOkWithoutAnEstimateOfThePixelNoise) {
  SyntheticOptions board;
  board.num_views = 6;
  board.noise_px = 0.3;
  const Camera truth = testing::default_synthetic_camera();
  const SyntheticScene scene = make_scene(truth, board);
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok());
  ASSERT_TRUE(projection_uncertainty(result, {600.0, 400.0}).ok);
  ASSERT_FALSE(projection_uncertainty_grid(result).values_px.empty());
  for (const double sigma : {0.0, -1.0, std::nan(""), kInfinity}) {
    result.pixel_noise_px = sigma;
    EXPECT_FALSE(projection_uncertainty(result, {600.0, 400.0}).ok) << sigma;
    EXPECT_FALSE(projection_uncertainty(result, {600.0, 400.0}, 2.0).ok) << sigma;
    const UncertaintyGrid grid = projection_uncertainty_grid(result);
    EXPECT_TRUE(grid.values_px.empty()) << sigma;
    EXPECT_LT(grid.centre_px, 0.0) << sigma;
  }
}

}  // namespace
}  // namespace camcalib
