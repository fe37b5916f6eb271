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
    double worst = 0.0;
    for (size_t k = 0; k < d.difference_px.size(); ++k) {
      const double theirs = answer["difference_px"][k].get<double>();
      ASSERT_GE(d.difference_px[k], 0.0) << k;
      worst = std::max(worst, std::abs(d.difference_px[k] - theirs));
    }
    // At infinity within mrcal's 0.01 px; at a finite distance the translation is weakly
    // held by the central region and the two solvers stop 0.012 px apart at worst
    // (measured), so 0.02 px there.
    EXPECT_LT(worst, std::isinf(distance) ? 0.01 : 0.02) << "distance " << distance;
    std::printf("distance %g: median %.4f px, max %.4f px, largest difference to mrcal %.2g px\n",
                distance, d.median_px, d.max_px, worst);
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
