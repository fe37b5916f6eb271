// Running mrcal 2.2 (Debian's python3-mrcal, /usr/bin/python3) on camcalib's problems, for
// the tests that check camcalib against it (uncertainty_test, compare_test). The scripts
// are under tests/mrcal/.
#pragma once

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "camcalib/calibrate.h"
#include "support/synthetic.h"

namespace camcalib::testing {

inline const char* kMrcalPython = "/usr/bin/python3";  // Debian's python3-mrcal lives there.

inline bool have_mrcal() {
  const std::string command = std::string(kMrcalPython) + " -c 'import mrcal' > /dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

// In a test body: skip without mrcal, except where CI requires it (.ci/run sets
// CAMCALIB_REQUIRE_MRCAL=1 and scripts/install_deps.sh installs python3-mrcal).
#define CAMCALIB_REQUIRE_MRCAL_OR_SKIP()                                                     \
  do {                                                                                       \
    if (!::camcalib::testing::have_mrcal()) {                                                \
      const char* required = std::getenv("CAMCALIB_REQUIRE_MRCAL");                          \
      if (required != nullptr && std::string(required) == "1") {                             \
        FAIL() << "python3-mrcal is not installed but CAMCALIB_REQUIRE_MRCAL=1";             \
      }                                                                                      \
      GTEST_SKIP() << "python3-mrcal is not installed (scripts/install_deps.sh installs it): " \
                      "the comparison with mrcal is skipped";                                \
    }                                                                                        \
  } while (false)

// mrcal's intrinsics vector (fx fy cx cy, then its distortion order) of our camera and its
// lens model's name: LENSMODEL_OPENCV5 (pinhole-radtan without skew) or LENSMODEL_OPENCV8.
inline std::vector<double> mrcal_intrinsics(const Camera& camera, std::string* lensmodel) {
  const CameraParams& p = camera.params();
  std::vector<double> out{p[kFx], p[kFy], p[kCx], p[kCy]};
  const auto at = [&](const char* name) { return p[camera.param_index(name)]; };
  for (const char* name : {"k1", "k2", "p1", "p2", "k3"}) out.push_back(at(name));
  if (camera.model() == CameraModel::kOpencv8) {
    for (const char* name : {"k4", "k5", "k6"}) out.push_back(at(name));
    *lensmodel = "LENSMODEL_OPENCV8";
  } else {
    *lensmodel = "LENSMODEL_OPENCV5";
  }
  return out;
}

// camcalib's solution of a synthetic chessboard problem (every corner seen in every view,
// no outlier rejected) as mrcal's optimization inputs, read by tests/mrcal/mrcal_problem.py:
// lensmodel, intrinsics, image_size, the board, each frame's T_cam_board as rt, the
// observations, and camcalib's pixel noise as "sigma".
inline nlohmann::json mrcal_problem(const CalibrationResult& result, const SyntheticOptions& board,
                                    const std::vector<View>& views) {
  nlohmann::json spec;
  std::string lensmodel;
  spec["intrinsics"] = mrcal_intrinsics(result.camera, &lensmodel);
  spec["lensmodel"] = lensmodel;
  spec["image_size"] = {result.camera.image_width(), result.camera.image_height()};
  spec["spacing"] = board.square;
  spec["board_width"] = board.cols;
  spec["board_height"] = board.rows;
  spec["sigma"] = result.pixel_noise_px;
  for (size_t v = 0; v < views.size(); ++v) {
    const SE3& T = result.views[v].T_cam_board;
    const Eigen::Vector3d r = T.rvec(), t = T.translation();
    spec["frames_rt"].push_back({r.x(), r.y(), r.z(), t.x(), t.y(), t.z()});
    nlohmann::json points = nlohmann::json::array();
    for (const auto& q : views[v].image_points) points.push_back({q.x(), q.y()});
    spec["observations"].push_back(points);
  }
  return spec;
}

// Runs tests/mrcal/<script> on `spec` and returns what it wrote. The files are named after
// the running test: ctest runs the tests of one file in parallel.
inline nlohmann::json run_mrcal_script(const std::string& script, const nlohmann::json& spec) {
  const std::string dir = ::testing::TempDir();
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string in = dir + "/mrcal_in_" + script + "_" + test + ".json";
  const std::string out = dir + "/mrcal_out_" + script + "_" + test + ".json";
  std::ofstream(in) << spec.dump();
  const std::string command =
      std::string(kMrcalPython) + " " CAMCALIB_SOURCE_DIR "/tests/mrcal/" + script + " " + in + " " + out;
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream file(out);
  return nlohmann::json::parse(file, nullptr, false);
}

}  // namespace camcalib::testing
