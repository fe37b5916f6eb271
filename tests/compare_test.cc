// compare_cameras() (camcalib/compare.h): mrcal 2.2's projection_diff on the same two
// models, a calibration against itself, the two halves of one data set against a
// different camera.
#include "camcalib/compare.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/uncertainty.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
const char* kPython = "/usr/bin/python3";  // Debian's python3-mrcal lives there.

bool have_mrcal() {
  return std::system((std::string(kPython) + " -c 'import mrcal' > /dev/null 2>&1").c_str()) == 0;
}

nlohmann::json mrcal_model(const Camera& camera) {
  const CameraParams& p = camera.params();
  std::vector<double> intrinsics{p[kFx], p[kFy], p[kCx], p[kCy]};
  for (const char* name : {"k1", "k2", "p1", "p2", "k3"}) intrinsics.push_back(p[camera.param_index(name)]);
  return {{"lensmodel", "LENSMODEL_OPENCV5"},
          {"intrinsics", intrinsics},
          {"image_size", {camera.image_width(), camera.image_height()}}};
}

// Two calibrations of one synthetic camera from independent noise draws.
std::pair<Camera, Camera> two_calibrations() {
  const Camera truth = testing::default_synthetic_camera();
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  std::pair<Camera, Camera> out;
  for (const unsigned seed : {21u, 22u}) {
    testing::SyntheticOptions board;
    board.num_views = 12;
    board.noise_px = 0.5;
    board.seed = seed;
    const CalibrationResult r = calibrate(testing::make_scene(truth, board).views, options);
    EXPECT_TRUE(r.ok()) << r.message;
    (seed == 21u ? out.first : out.second) = r.camera;
  }
  return out;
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
// sum over the grid pixels of the focus region of huber((2 (1 - cos th))^2), th the angle
// between B's ray and the transformed point of A, written here from mrcal's definition.
double mrcal_objective(const Camera& a, const Camera& b, const Eigen::Matrix3d& R,
                       const Eigen::Vector3d& t, double distance, int columns, int rows) {
  const int width = a.image_width(), height = a.image_height();
  const Eigen::Vector2d centre(0.5 * (width - 1), 0.5 * (height - 1));
  const double focus = std::min(width, height) / 6.0;
  const double scale = std::pow(5.0 * M_PI / 180.0, 2);  // mrcal's f_scale
  double sum = 0.0;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < columns; ++j) {
      const Eigen::Vector2d q(j * (width - 1.0) / (columns - 1), i * (height - 1.0) / (rows - 1));
      Eigen::Vector3d v_a, v_b;
      if ((q - centre).norm() >= focus || !a.unproject(q, &v_a) || !b.unproject(q, &v_b)) continue;
      const Eigen::Vector3d p = std::isinf(distance) ? Eigen::Vector3d(R * v_a)
                                                     : Eigen::Vector3d(R * (distance * v_a) + t);
      const double th2 = 2.0 * (1.0 - p.dot(v_b) / p.norm());
      const double s = th2 * th2;  // scipy's huber: rho(s) = s if s <= 1 else 2 sqrt(s) - 1
      sum += s <= scale * scale ? s : scale * scale * (2.0 * std::sqrt(s) / scale - 1.0);
    }
  }
  return sum;
}

TEST(CompareCameras, SameAsMrcalProjectionDiff) {
  if (!have_mrcal()) {
    // CI installs python3-mrcal (scripts/install_deps.sh) and sets CAMCALIB_REQUIRE_MRCAL=1
    // (.ci/run): there the comparison must run.
    const char* required = std::getenv("CAMCALIB_REQUIRE_MRCAL");
    if (required != nullptr && std::string(required) == "1") {
      FAIL() << "python3-mrcal is not installed but CAMCALIB_REQUIRE_MRCAL=1";
    }
    GTEST_SKIP() << "python3-mrcal is not installed (scripts/install_deps.sh installs it): "
                    "the comparison with mrcal is skipped";
  }
  const auto [a, b] = two_calibrations();
  for (const double distance : {kInfinity, 2.0}) {
    nlohmann::json spec;
    spec["models"] = {mrcal_model(a), mrcal_model(b)};
    spec["gridn_width"] = 60;
    spec["distance"] = std::isinf(distance) ? nlohmann::json(nullptr) : nlohmann::json(distance);
    // Files of this test's own: ctest runs the tests in parallel.
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    const std::string in = ::testing::TempDir() + "/mrcal_diff_in_" + test + ".json";
    const std::string out = ::testing::TempDir() + "/mrcal_diff_out_" + test + ".json";
    std::ofstream(in) << spec.dump();
    const std::string command = std::string(kPython) + " " CAMCALIB_SOURCE_DIR
                                "/tests/mrcal/mrcal_projection_diff.py " + in + " " + out;
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream file(out);
    const nlohmann::json answer = nlohmann::json::parse(file);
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
}

}  // namespace
}  // namespace camcalib
