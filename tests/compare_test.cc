// compare_cameras() (camcalib/compare.h): mrcal 2.2's projection_diff on the same two
// models, a calibration against itself, the two halves of one data set against a
// different camera.
#include "camcalib/compare.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/uncertainty.h"
#include "support/mrcal.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

nlohmann::json mrcal_model(const Camera& camera) {
  const CameraParams& p = camera.params();
  std::vector<double> intrinsics{p[kFx], p[kFy], p[kCx], p[kCy]};
  for (const char* name : {"k1", "k2", "p1", "p2", "k3"}) intrinsics.push_back(p[camera.param_index(name)]);
  return {{"lensmodel", "LENSMODEL_OPENCV5"},
          {"intrinsics", intrinsics},
          {"image_size", {camera.image_width(), camera.image_height()}}};
}

// A calibration of one synthetic camera from one noise draw, with its views (every
// corner in every view).
struct Calibration {
  testing::SyntheticOptions board;
  std::vector<View> views;
  CalibrationResult result;
};

Calibration calibration(unsigned seed, bool reject_outliers = true) {
  const Camera truth = testing::default_synthetic_camera();
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  options.reject_outliers = reject_outliers;
  Calibration out;
  out.board.num_views = 12;
  out.board.noise_px = 0.5;
  out.board.seed = seed;
  out.views = testing::make_scene(truth, out.board).views;
  out.result = calibrate(out.views, options);
  EXPECT_TRUE(out.result.ok()) << out.result.message;
  return out;
}

// Two calibrations of one synthetic camera from independent noise draws.
std::pair<Camera, Camera> two_calibrations() {
  return {calibration(21u).result.camera, calibration(22u).result.camera};
}

TEST(CompareCameras, ACalibrationAgainstItselfIsZero) {
  const Camera a = two_calibrations().first;
  for (const double distance : {kInfinity, 2.0}) {
    CompareOptions options;
    options.distance = distance;
    const CameraDifference d = compare_cameras(a, a, options);
    ASSERT_TRUE(d.ok) << d.problem;
    EXPECT_LT(d.max_px, 1e-9);
    EXPECT_EQ(d.columns, 60);
    EXPECT_EQ(d.rows, 45);
  }
}

// mrcal's objective of the implied transformation (implied_Rt10__from_unprojections):
// sum over the grid pixels of the focus region of huber((w 2 (1 - cos th))^2), th the angle
// between B's ray and the transformed point of A, w the pixel's weight (`weight`, 1 when
// empty; mrcal's focus region is then the whole image), written here from mrcal's
// definition.
double mrcal_objective(const Camera& a, const Camera& b, const Eigen::Matrix3d& R,
                       const Eigen::Vector3d& t, double distance, int columns, int rows,
                       const std::function<double(const Eigen::Vector2d&)>& weight = nullptr) {
  const int width = a.image_width(), height = a.image_height();
  const Eigen::Vector2d centre(0.5 * (width - 1), 0.5 * (height - 1));
  const double focus = weight ? 1e100 : std::min(width, height) / 6.0;
  const double scale = std::pow(5.0 * M_PI / 180.0, 2);  // mrcal's f_scale
  double sum = 0.0;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < columns; ++j) {
      const Eigen::Vector2d q(j * (width - 1.0) / (columns - 1), i * (height - 1.0) / (rows - 1));
      Eigen::Vector3d v_a, v_b;
      if ((q - centre).norm() >= focus || !a.unproject(q, &v_a) || !b.unproject(q, &v_b)) continue;
      const Eigen::Vector3d p = std::isinf(distance) ? Eigen::Vector3d(R * v_a)
                                                     : Eigen::Vector3d(R * (distance * v_a) + t);
      const double th2 = (weight ? weight(q) : 1.0) * 2.0 * (1.0 - p.dot(v_b) / p.norm());
      const double s = th2 * th2;  // scipy's huber: rho(s) = s if s <= 1 else 2 sqrt(s) - 1
      sum += s <= scale * scale ? s : scale * scale * (2.0 * std::sqrt(s) / scale - 1.0);
    }
  }
  return sum;
}

TEST(CompareCameras, SameAsMrcalProjectionDiff) {
  CAMCALIB_REQUIRE_MRCAL_OR_SKIP();
  const auto [a, b] = two_calibrations();
  const std::vector<double> distances = {kInfinity, 2.0};
  nlohmann::json spec;
  spec["models"] = {mrcal_model(a), mrcal_model(b)};
  spec["gridn_width"] = 60;
  for (const double distance : distances) {
    spec["distances"].push_back(std::isinf(distance) ? nlohmann::json(nullptr) : nlohmann::json(distance));
  }
  const nlohmann::json answers = testing::run_mrcal_script("mrcal_projection_diff.py", spec);
  ASSERT_TRUE(answers.is_object() && answers["runs"].size() == distances.size());
  for (size_t run = 0; run < distances.size(); ++run) {
    const double distance = distances[run];
    const nlohmann::json& answer = answers["runs"][run];
    CompareOptions options;
    options.distance = distance;
    const CameraDifference d = compare_cameras(a, b, options);
    ASSERT_TRUE(d.ok) << d.problem;
    ASSERT_EQ(answer["rows"].get<int>(), d.rows);
    ASSERT_EQ(answer["columns"].get<int>(), d.columns);
    // mrcal's transformation (Rt10: R rows, then t).
    Eigen::Matrix3d R_mrcal;
    Eigen::Vector3d t_mrcal;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_mrcal(r, c) = answer["Rt10"][r][c].get<double>();
      t_mrcal(r) = answer["Rt10"][3][r].get<double>();
    }
    const Eigen::Vector2d centre(0.5 * (a.image_width() - 1), 0.5 * (a.image_height() - 1));
    const double focus = std::min(a.image_width(), a.image_height()) / 6.0;
    double worst = 0.0, worst_focus = 0.0, worst_given_rt = 0.0;
    for (int i = 0; i < d.rows; ++i) {
      for (int j = 0; j < d.columns; ++j) {
        const size_t k = static_cast<size_t>(i * d.columns + j);
        const double theirs = answer["difference_px"][k].get<double>();
        ASSERT_GE(d.difference_px[k], 0.0) << k;
        const Eigen::Vector2d q(j * (a.image_width() - 1.0) / (d.columns - 1),
                                i * (a.image_height() - 1.0) / (d.rows - 1));
        worst = std::max(worst, std::abs(d.difference_px[k] - theirs));
        if ((q - centre).norm() < focus) {
          worst_focus = std::max(worst_focus, std::abs(d.difference_px[k] - theirs));
        }
        // Through mrcal's transformation, the difference is mrcal's to rounding.
        Eigen::Vector3d v_a;
        Eigen::Vector2d q_b;
        ASSERT_TRUE(a.unproject(q, &v_a));
        const Eigen::Vector3d p = std::isinf(distance) ? v_a : Eigen::Vector3d(distance * v_a);
        ASSERT_TRUE(b.project(R_mrcal * p + t_mrcal, &q_b));
        worst_given_rt = std::max(worst_given_rt, std::abs((q_b - q).norm() - theirs));
      }
    }
    EXPECT_LT(worst_given_rt, 1e-6) << "distance " << distance;
    // The fitted transformation is at least as good as mrcal's under mrcal's objective.
    const double ours = mrcal_objective(a, b, d.R_b_a, d.t_b_a, distance, d.columns, d.rows);
    const double theirs = mrcal_objective(a, b, R_mrcal, t_mrcal, distance, d.columns, d.rows);
    EXPECT_LE(ours, theirs * (1.0 + 1e-3)) << "distance " << distance;
    if (std::isinf(distance)) {
      // The rotation alone is well held: the whole grid agrees within 0.01 px.
      EXPECT_LT(worst, 0.01);
    } else {
      // At a finite distance rotation and translation trade off along a flat valley of the
      // objective: mrcal's solver (scipy's dogbox from a random start, seeded in the
      // script) stops somewhere along it, and extrapolated to the image corners (100 px
      // differences there) two stopping points differ by up to 0.5 px (seed 2: mrcal's
      // objective 4.5% above ours, 0.43 px apart at a corner, 0.008 px in the focus
      // region). The focus region, which the fit holds, agrees within 0.01 px.
      EXPECT_LT(worst_focus, 0.01);
    }
    std::printf("distance %g: median %.4f px, max %.4f px, largest difference to mrcal %.2g px "
                "(%.2g px in the focus region), objective %.6g (mrcal %.6g)\n",
                distance, d.median_px, d.max_px, worst, worst_focus, ours, theirs);
  }
}

// Weighted by the two uncertainties: mrcal's projection_diff(use_uncertainties=True) on
// the same two calibrations, each given to mrcal as a cameramodel with its optimization
// inputs (camcalib's solution, tests/mrcal/mrcal_problem.py), so that mrcal computes the
// uncertainties itself (with camcalib's pixel noise). Both fit the whole image.
TEST(CompareCameras, WeightedSameAsMrcalProjectionDiffWithUncertainties) {
  CAMCALIB_REQUIRE_MRCAL_OR_SKIP();
  // mrcal's problem has every corner: no outlier rejection.
  const Calibration a = calibration(21u, false), b = calibration(22u, false);
  ASSERT_TRUE(a.result.ok() && b.result.ok());
  const std::vector<double> distances = {kInfinity, 2.0};
  nlohmann::json spec;
  spec["models"] = {testing::mrcal_problem(a.result, a.board, a.views),
                    testing::mrcal_problem(b.result, b.board, b.views)};
  spec["gridn_width"] = 60;
  spec["use_uncertainties"] = true;
  for (const double distance : distances) {
    spec["distances"].push_back(std::isinf(distance) ? nlohmann::json(nullptr) : nlohmann::json(distance));
  }
  const nlohmann::json answers = testing::run_mrcal_script("mrcal_projection_diff.py", spec);
  ASSERT_TRUE(answers.is_object() && answers["runs"].size() == distances.size());
  for (size_t run = 0; run < distances.size(); ++run) {
    const double distance = distances[run];
    const nlohmann::json& answer = answers["runs"][run];
    ASSERT_TRUE(answer.contains("uncertainties_px"));
    CompareOptions options;
    options.distance = distance;
    const CameraDifference d = compare_calibrations(a.result, b.result, options);
    ASSERT_TRUE(d.ok) << d.problem;
    EXPECT_TRUE(d.weighted);
    EXPECT_GT(d.focus_radius_px, 1e5);  // the whole image
    EXPECT_EQ(d.fitted_points, d.columns * d.rows);
    ASSERT_EQ(answer["rows"].get<int>(), d.rows);
    ASSERT_EQ(answer["columns"].get<int>(), d.columns);
    Eigen::Matrix3d R_mrcal;
    Eigen::Vector3d t_mrcal;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_mrcal(r, c) = answer["Rt10"][r][c].get<double>();
      t_mrcal(r) = answer["Rt10"][3][r].get<double>();
    }
    const auto pixel = [&](int i, int j) {
      return Eigen::Vector2d(j * (a.result.camera.image_width() - 1.0) / (d.columns - 1),
                             i * (a.result.camera.image_height() - 1.0) / (d.rows - 1));
    };
    // The same weights: mrcal's uncertainties at the grid pixels are ours.
    double worst_sigma = 0.0;
    for (int which = 0; which < 2; ++which) {
      const CalibrationResult& r = which == 0 ? a.result : b.result;
      for (int i = 0; i < d.rows; ++i) {
        for (int j = 0; j < d.columns; ++j) {
          const nlohmann::json& theirs = answer["uncertainties_px"][which][i * d.columns + j];
          const ProjectionUncertainty ours = projection_uncertainty(r, pixel(i, j), distance);
          ASSERT_TRUE(ours.ok && theirs.is_number());
          worst_sigma = std::max(worst_sigma, std::abs(ours.worst_sigma_px - theirs.get<double>()) /
                                                  theirs.get<double>());
        }
      }
    }
    EXPECT_LT(worst_sigma, 1e-6) << "distance " << distance;
    // Our objective with mrcal's weights, w = 1 / (sigma_A sigma_B)^2.
    const auto weight = [&](const Eigen::Vector2d& q) {
      const double product = projection_uncertainty(a.result, q, distance).worst_sigma_px *
                             projection_uncertainty(b.result, q, distance).worst_sigma_px;
      return 1.0 / (product * product);
    };
    const Camera& ca = a.result.camera;
    const Camera& cb = b.result.camera;
    const double ours = mrcal_objective(ca, cb, d.R_b_a, d.t_b_a, distance, d.columns, d.rows, weight);
    const double theirs = mrcal_objective(ca, cb, R_mrcal, t_mrcal, distance, d.columns, d.rows, weight);
    EXPECT_LE(ours, theirs * (1.0 + 1e-3)) << "distance " << distance;
    // The differences. At infinity the rotation is well held: the whole grid agrees. At a
    // finite distance rotation and translation trade off along a flat valley (both fits
    // end at the same objective to 1e-5, see above) and the uncertainties are large (7 to
    // 55 px at distance 2): the grids agree within 1% of sqrt(sigma_A sigma_B) everywhere
    // (0.001 of it seen), and within 0.01 px over the best-determined third of the grid
    // (0.007 px seen; 0.065 px at the worst-determined corner). At distance 20 mrcal's
    // solver (scipy's dogbox from its random start) stops at 600 times our objective, so
    // there is nothing to compare with.
    std::vector<double> combined;  // sqrt(sigma_A sigma_B)
    for (int i = 0; i < d.rows; ++i) {
      for (int j = 0; j < d.columns; ++j) combined.push_back(std::pow(weight(pixel(i, j)), -0.25));
    }
    std::vector<double> sorted = combined;
    std::sort(sorted.begin(), sorted.end());
    const double best_third = sorted[sorted.size() / 3];
    double worst = 0.0, worst_held = 0.0, worst_relative = 0.0;
    for (size_t k = 0; k < d.difference_px.size(); ++k) {
      const double delta = std::abs(d.difference_px[k] - answer["difference_px"][k].get<double>());
      worst = std::max(worst, delta);
      worst_relative = std::max(worst_relative, delta / combined[k]);
      if (combined[k] <= best_third) worst_held = std::max(worst_held, delta);
    }
    if (std::isinf(distance)) {
      EXPECT_LT(worst, 0.01);
    } else {
      EXPECT_LT(worst_relative, 0.01);
      EXPECT_LT(worst_held, 0.01);
    }
    std::printf("weighted, distance %g: median %.4f px, max %.4f px, largest difference to mrcal "
                "%.2g px (%.2g px over the best-determined third, %.2g of sqrt(sigma_A sigma_B)), "
                "largest relative difference of the uncertainties %.2g, objective %.6g (mrcal "
                "%.6g)\n", distance, d.median_px, d.max_px, worst, worst_held, worst_relative,
                worst_sigma, ours, theirs);
  }
}

TEST(CompareCameras, HalvesOfOneDataSetDifferLittleAnotherCameraMuch) {
  const CornerDirResult dir = read_corner_dir(CAMCALIB_SOURCE_DIR "/data/left", 25.0);
  ASSERT_TRUE(dir.ok());
  std::vector<View> odd, even;
  for (size_t i = 0; i < dir.views.size(); ++i) (i % 2 ? odd : even).push_back(dir.views[i]);
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  const CalibrationResult a = calibrate(odd, options);
  const CalibrationResult b = calibrate(even, options);
  ASSERT_TRUE(a.ok() && b.ok());
  const CameraDifference halves = compare_cameras(a.camera, b.camera);
  ASSERT_TRUE(halves.ok) << halves.problem;
  // About the sum of their uncertainties (medians over the image).
  const double sum = projection_uncertainty_grid(a).median_px + projection_uncertainty_grid(b).median_px;
  std::printf("halves: median %.3f px; sum of the median uncertainties %.3f px\n",
              halves.median_px, sum);
  EXPECT_LT(halves.median_px, 2.0 * sum);
  EXPECT_GT(halves.median_px, 0.2 * sum);
  // Weighted by the two uncertainties, the same.
  const CameraDifference weighted = compare_calibrations(a, b);
  ASSERT_TRUE(weighted.ok && weighted.weighted) << weighted.problem;
  std::printf("halves, weighted: median %.3f px\n", weighted.median_px);
  EXPECT_LT(weighted.median_px, 2.0 * sum);
  EXPECT_GT(weighted.median_px, 0.2 * sum);
  // A different camera: 3% longer focal length, other distortion.
  Camera other = a.camera;
  other.set_param(kFx, 1.03 * other.params()[kFx]);
  other.set_param(kFy, 1.03 * other.params()[kFy]);
  other.set_param(kK1, 0.5 * other.params()[kK1]);
  const CameraDifference different = compare_cameras(a.camera, other);
  ASSERT_TRUE(different.ok) << different.problem;
  std::printf("another camera: median %.3f px\n", different.median_px);
  EXPECT_GT(different.median_px, 10.0 * halves.median_px);
}

// calib_app compare weights with the grids the files carry (projection_uncertainty_grid(),
// 40 columns), interpolated to the compare grid: on the halves of data/left the
// differences are those of the exact weights (projection_uncertainty() at every compare
// pixel, compare_calibrations()) to a small fraction of the differences themselves.
TEST(CompareCameras, InterpolatedGridWeightsAgreeWithExactWeights) {
  const CornerDirResult dir = read_corner_dir(CAMCALIB_SOURCE_DIR "/data/left", 25.0);
  ASSERT_TRUE(dir.ok());
  std::vector<View> odd, even;
  for (size_t i = 0; i < dir.views.size(); ++i) (i % 2 ? odd : even).push_back(dir.views[i]);
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  const CalibrationResult a = calibrate(odd, options);
  const CalibrationResult b = calibrate(even, options);
  ASSERT_TRUE(a.ok() && b.ok());
  const CameraDifference exact = compare_calibrations(a, b);
  ASSERT_TRUE(exact.ok && exact.weighted) << exact.problem;
  const UncertaintyGrid grid_a = projection_uncertainty_grid(a), grid_b = projection_uncertainty_grid(b);
  CompareOptions interpolated;
  interpolated.uncertainty_a = [&](const Eigen::Vector2d& q) { return uncertainty_at(grid_a, q); };
  interpolated.uncertainty_b = [&](const Eigen::Vector2d& q) { return uncertainty_at(grid_b, q); };
  const CameraDifference from_grids = compare_cameras(a.camera, b.camera, interpolated);
  ASSERT_TRUE(from_grids.ok && from_grids.weighted) << from_grids.problem;
  double worst = 0.0;
  for (size_t k = 0; k < exact.difference_px.size(); ++k) {
    worst = std::max(worst, std::abs(exact.difference_px[k] - from_grids.difference_px[k]));
  }
  const CameraDifference central = compare_cameras(a.camera, b.camera);
  ASSERT_TRUE(central.ok);
  std::printf("halves of data/left: median %.4f px weighted exactly, %.4f px with the grids "
              "(largest difference %.2g px), %.4f px over the central region\n",
              exact.median_px, from_grids.median_px, worst, central.median_px);
  EXPECT_LT(std::abs(exact.median_px - from_grids.median_px), 0.02 * exact.median_px);
  EXPECT_LT(worst, 0.05 * exact.max_px);
}

TEST(CompareCameras, FailuresSayWhy) {
  Camera a = testing::default_synthetic_camera();
  Camera b = a;
  b.set_image_size(640, 480);
  EXPECT_FALSE(compare_cameras(a, b).ok);
  EXPECT_NE(compare_cameras(a, b).problem.find("image sizes differ"), std::string::npos);
  Camera unsized = a;
  unsized.set_image_size(0, 0);
  EXPECT_NE(compare_cameras(unsized, unsized).problem.find("unknown"), std::string::npos);
  CompareOptions bad;
  bad.distance = -1.0;
  EXPECT_FALSE(compare_cameras(a, a, bad).ok);
  // Weighted, but no pixel has a known uncertainty.
  CompareOptions unknown;
  unknown.uncertainty_a = [](const Eigen::Vector2d&) { return -1.0; };
  unknown.uncertainty_b = [](const Eigen::Vector2d&) { return 0.1; };
  const CameraDifference none = compare_cameras(a, a, unknown);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.problem.find("known uncertainty"), std::string::npos) << none.problem;
}

// With a free translation, |project_B(R d v + t) - q| = |project_B(R v + t / d) - q|: the
// fitted difference is the same at every finite distance, whatever its units (the fit
// once stopped short of the minimum at d = 500: median 1.12 px against 0.07 at d = 200).
TEST(CompareCameras, EveryFiniteDistanceGivesTheSameDifference) {
  const auto [a, b] = two_calibrations();
  CompareOptions options;
  options.distance = 2.0;
  const CameraDifference reference = compare_cameras(a, b, options);
  ASSERT_TRUE(reference.ok) << reference.problem;
  for (const double distance : {0.05, 20.0, 500.0, 5000.0}) {
    options.distance = distance;
    const CameraDifference d = compare_cameras(a, b, options);
    ASSERT_TRUE(d.ok) << d.problem;
    EXPECT_TRUE(d.converged) << distance;
    EXPECT_NEAR(d.median_px, reference.median_px, 1e-4) << distance;
    EXPECT_NEAR(d.max_px, reference.max_px, 1e-3) << distance;
    // The translation is the flattest direction of the fit's objective: a relative 1e-3 of
    // it moves the median by 6e-5 px (two calibrations a rounding apart gave 1.4e-6 here).
    EXPECT_NEAR((d.t_b_a / distance - reference.t_b_a / 2.0).norm(), 0.0,
                1e-3 * (reference.t_b_a / 2.0).norm())
        << distance << ": " << d.t_b_a.transpose() / distance << " against "
        << reference.t_b_a.transpose() / 2.0 << ", median " << d.median_px << " against " << reference.median_px;
  }
}

// A fit that stops at its iteration limit says so (CameraDifference::converged); one that
// converges says that too.
TEST(CompareCameras, AFitStoppedAtItsIterationLimitIsNotConverged) {
  const auto [a, b] = two_calibrations();
  for (const double distance : {kInfinity, 2.0}) {
    CompareOptions options;
    options.distance = distance;
    const CameraDifference full = compare_cameras(a, b, options);
    ASSERT_TRUE(full.ok) << full.problem;
    EXPECT_TRUE(full.converged) << distance;
    options.max_iterations = 1;
    const CameraDifference cut = compare_cameras(a, b, options);
    ASSERT_TRUE(cut.ok) << cut.problem;
    EXPECT_FALSE(cut.converged) << distance;
  }
}

// The weights decide the fit: uniform weights fit the whole image (not the central
// region), weights that keep only the centre give the central fit, and a calibration
// without an uncertainty (no estimate of the pixel noise) falls back on the central region.
TEST(CompareCameras, WeightsDecideTheFit) {
  const Calibration a = calibration(21u), b = calibration(22u);
  const CameraDifference central = compare_cameras(a.result.camera, b.result.camera);
  ASSERT_TRUE(central.ok) << central.problem;
  EXPECT_FALSE(central.weighted);
  EXPECT_DOUBLE_EQ(central.focus_radius_px, 960.0 / 6.0);
  CompareOptions uniform;
  uniform.uncertainty_a = uniform.uncertainty_b = [](const Eigen::Vector2d&) { return 0.1; };
  const CameraDifference whole = compare_cameras(a.result.camera, b.result.camera, uniform);
  ASSERT_TRUE(whole.ok) << whole.problem;
  EXPECT_TRUE(whole.weighted);
  EXPECT_EQ(whole.fitted_points, whole.columns * whole.rows);
  EXPECT_GT((whole.R_b_a - central.R_b_a).norm(), 1e-7);
  // Only the central region known: the same pixels as the unweighted fit, equal weights.
  const Eigen::Vector2d centre(639.5, 479.5);
  CompareOptions centre_only;
  centre_only.uncertainty_a = centre_only.uncertainty_b = [&](const Eigen::Vector2d& q) {
    return (q - centre).norm() < 160.0 ? 1.0 : -1.0;
  };
  const CameraDifference same = compare_cameras(a.result.camera, b.result.camera, centre_only);
  ASSERT_TRUE(same.ok) << same.problem;
  EXPECT_EQ(same.fitted_points, central.fitted_points);
  EXPECT_LT((same.R_b_a - central.R_b_a).norm(), 1e-9);
  // From the results: weighted when both have an uncertainty.
  const CameraDifference from_results = compare_calibrations(a.result, b.result);
  ASSERT_TRUE(from_results.ok) << from_results.problem;
  EXPECT_TRUE(from_results.weighted);
  CalibrationResult no_noise = b.result;
  no_noise.pixel_noise_px = 0.0;
  const CameraDifference fallback = compare_calibrations(a.result, no_noise);
  ASSERT_TRUE(fallback.ok) << fallback.problem;
  EXPECT_FALSE(fallback.weighted);
  EXPECT_EQ(fallback.fitted_points, central.fitted_points);
  // A calibration against itself, weighted: 0.
  const CameraDifference itself = compare_calibrations(a.result, a.result);
  ASSERT_TRUE(itself.ok && itself.weighted);
  EXPECT_LT(itself.max_px, 1e-9);
}

// uncertainty_at(): the grid's values at its nodes, bilinear between them, the edge's value
// beyond the last column and row, -1 next to a pixel without a value.
TEST(CompareCameras, UncertaintyAtInterpolatesTheGrid) {
  UncertaintyGrid grid;
  grid.step_px = 10;
  grid.columns = 3;
  grid.rows = 2;
  grid.values_px = {1.0, 2.0, 4.0,
                    3.0, 4.0, -1.0};
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {0.0, 0.0}), 1.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {10.0, 0.0}), 2.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {10.0, 10.0}), 4.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {5.0, 5.0}), 2.5);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {2.0, 0.0}), 1.2);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {0.0, 13.0}), 3.0);   // below the last row
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {-4.0, 0.0}), 1.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {15.0, 0.0}), 3.0);   // 2 and 4, the row above -1
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {15.0, 5.0}), -1.0);  // next to the -1
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {25.0, 0.0}), 4.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(grid, {std::nan(""), 0.0}), -1.0);
  EXPECT_DOUBLE_EQ(uncertainty_at(UncertaintyGrid{}, {1.0, 1.0}), -1.0);
}

}  // namespace
}  // namespace camcalib
