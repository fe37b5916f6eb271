// Runs the built calib_app (CALIB_APP_PATH) and checks exit codes, messages, and that
// its files say exactly what the library computes.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/io/result_io.h"
#include "camcalib/version.h"
#include "support/bad_corner_files.h"
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
using testing::RunResult;
using testing::TempDir;
using testing::read_text;
using testing::write_text;
using Json = nlohmann::json;

const std::string kApp = CALIB_APP_PATH;
// OpenCV's left*.jpg sample as corner files: 13 views of 6 x 9 corners, 25 mm squares.
const std::string kData = std::string(CAMCALIB_SOURCE_DIR) + "/data/left";

RunResult run_app(const TempDir& tmp, const std::vector<std::string>& args) {
  return testing::run_program(kApp, args, tmp.path().string());
}

// The options calib_app derives from "--square 25 --image-size 640x480 --threads 1";
// one thread because Ceres' multi-threaded sums are not bit-reproducible.
CalibrationOptions data_options() {
  CalibrationOptions options;
  options.image_width = 640;
  options.image_height = 480;
  options.num_threads = 1;
  return options;
}

const std::vector<std::string> kDataArgs = {"--square", "25", "--image-size", "640x480",
                                            "--threads", "1"};

std::vector<std::string> args_with(std::vector<std::string> args,
                                   const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// Copies the data set into `dir`, optionally renaming each file.
void copy_data(const std::string& dir) {
  for (const auto& entry : fs::directory_iterator(kData)) {
    if (entry.path().extension() == ".txt") fs::copy_file(entry.path(), dir + "/" + entry.path().filename().string());
  }
}

double number(const Json& j) { return j.get<double>(); }

// Every number the JSON holds about the camera and the views equals the library's.
void expect_json_equals_result(const Json& j, const CalibrationResult& r) {
  const Intrinsics K = r.camera.intrinsics();
  const Distortion d = r.camera.distortion();
  EXPECT_EQ(number(j["intrinsics"]["fx"]), K.fx);
  EXPECT_EQ(number(j["intrinsics"]["fy"]), K.fy);
  EXPECT_EQ(number(j["intrinsics"]["cx"]), K.cx);
  EXPECT_EQ(number(j["intrinsics"]["cy"]), K.cy);
  EXPECT_EQ(number(j["intrinsics"]["skew"]), K.skew);
  EXPECT_EQ(number(j["distortion"]["k1"]), d.k1);
  EXPECT_EQ(number(j["distortion"]["k2"]), d.k2);
  EXPECT_EQ(number(j["distortion"]["k3"]), d.k3);
  EXPECT_EQ(number(j["distortion"]["p1"]), d.p1);
  EXPECT_EQ(number(j["distortion"]["p2"]), d.p2);
  const std::vector<std::string> estimated = j["estimated"];
  ASSERT_EQ(estimated.size(), r.estimated_names().size());
  for (int p = 0; p < kNumCameraParams; ++p) {
    const std::string& name = camera_param_names()[p];
    ASSERT_EQ(j["std_dev"].contains(name), r.estimated[p]) << name;
    if (r.estimated[p]) {
      EXPECT_EQ(number(j["std_dev"][name]), r.std_dev[p]) << name;
    }
  }
  EXPECT_EQ(number(j["rms_px"]), r.rms_px);
  // "points" counts the outliers too, as each view's "points" does.
  EXPECT_EQ(j["points"].get<int>() - j["outliers"].get<int>(), r.num_points);
  EXPECT_EQ(j["outliers"].get<int>(), r.num_outliers);
  ASSERT_EQ(j["views"].size(), r.views.size());
  for (std::size_t i = 0; i < r.views.size(); ++i) {
    const Json& v = j["views"][i];
    EXPECT_EQ(v["name"], r.views[i].name);
    EXPECT_EQ(v["points"].get<int>(), r.views[i].num_points);
    EXPECT_EQ(v["outliers"].get<int>(), r.views[i].num_outliers);
    EXPECT_EQ(number(v["rms_px"]), r.views[i].rms_px);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(number(v["rvec"][k]), r.views[i].T_cam_board.rvec()[k]);
      EXPECT_EQ(number(v["tvec"][k]), r.views[i].T_cam_board.translation()[k]);
    }
  }
  EXPECT_EQ(j["solver"]["iterations"].get<int>(), r.iterations);
  EXPECT_EQ(j["solver"]["converged"].get<bool>(), r.converged);
  EXPECT_EQ(number(j["solver"]["initial_rms_px"]), r.initial_rms_px);
}

TEST(CalibApp, JsonOnTheDataSetHasTheLibrarysNumbers) {
  TempDir tmp;
  const std::string out = tmp.file("camera.json");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--output", out}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json j = Json::parse(read_text(out));

  const CornerDirResult dir = read_corner_dir(kData, 25.0);
  ASSERT_TRUE(dir.ok());
  const CalibrationResult r = calibrate(dir.views, data_options());
  ASSERT_TRUE(r.ok()) << r.message;
  expect_json_equals_result(j, r);
  EXPECT_EQ(j["image_width"], 640);
  EXPECT_EQ(j["camcalib_version"], kVersion);
  EXPECT_GT(r.num_outliers, 0);  // left02's corner (5, 0) at least (data/README.md).

  // The summary: every parameter with its standard deviation, the RMS, the views, the solver.
  for (const char* text : {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3",
                           "std dev", "(held)", "RMS reprojection error", "left14.txt",
                           "<- worst", "iterations", "converged", "Wrote"}) {
    EXPECT_THAT(run.out, HasSubstr(text));
  }
  EXPECT_THAT(run.out, Not(HasSubstr("Stages")));
}

// Without outlier rejection the fit is cv::calibrateCamera's (data/README.md's reference
// values), and left02, with its misplaced corner, is the worst view.
TEST(CalibApp, KeepOutliersFitsEveryPointLikeOpenCv) {
  TempDir tmp;
  const std::string out = tmp.file("camera.json");
  const RunResult run = run_app(
      tmp, args_with({"--corners", kData, "--no-outlier-rejection", "--output", out}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json j = Json::parse(read_text(out));
  EXPECT_EQ(j["points"], 702);
  EXPECT_EQ(j["outliers"], 0);
  EXPECT_NEAR(number(j["intrinsics"]["fx"]), 536.07, 0.01);
  EXPECT_NEAR(number(j["intrinsics"]["cy"]), 235.54, 0.01);
  EXPECT_NEAR(number(j["rms_px"]), 0.4087, 1e-4);
  EXPECT_THAT(run.out, HasSubstr("left02.txt      54         0    1.2198  <- worst"));
  CalibrationOptions options = data_options();
  options.reject_outliers = false;
  expect_json_equals_result(j, calibrate(read_corner_dir(kData, 25.0).views, options));
}

TEST(CalibApp, VerboseReportsEachStageAndQuietNothing) {
  TempDir tmp;
  const RunResult verbose = run_app(tmp, args_with({"--corners", kData, "--verbose"}, kDataArgs));
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  const CornerDirResult dir = read_corner_dir(kData, 25.0);
  const CalibrationResult r = calibrate(dir.views, data_options());
  ASSERT_FALSE(r.stages.empty());
  for (const StageReport& stage : r.stages) EXPECT_THAT(verbose.out, HasSubstr("  " + stage.name + " "));
  EXPECT_THAT(verbose.out, HasSubstr("Stages"));

  const RunResult quiet = run_app(tmp, args_with({"--corners", kData, "--quiet"}, kDataArgs));
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.out, "");
  EXPECT_EQ(quiet.err, "");
}

TEST(CalibApp, OpenCvYamlAndXmlReadBackToTheSameCamera) {
  TempDir tmp;
  const RunResult json_run =
      run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs));
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const Json j = Json::parse(read_text(tmp.file("c.json")));
  for (const char* name : {"c.yaml", "c.yml", "c.xml"}) {
    const RunResult run =
        run_app(tmp, args_with({"--corners", kData, "--output", tmp.file(name)}, kDataArgs));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    cv::FileStorage fs(tmp.file(name), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat K, D, extrinsics;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    fs["extrinsic_parameters"] >> extrinsics;
    ASSERT_EQ(K.rows, 3);
    ASSERT_EQ(D.total(), 5u);
    EXPECT_EQ(K.at<double>(0, 0), number(j["intrinsics"]["fx"])) << name;
    EXPECT_EQ(K.at<double>(1, 1), number(j["intrinsics"]["fy"])) << name;
    EXPECT_EQ(K.at<double>(0, 2), number(j["intrinsics"]["cx"])) << name;
    EXPECT_EQ(K.at<double>(1, 2), number(j["intrinsics"]["cy"])) << name;
    EXPECT_EQ(K.at<double>(2, 2), 1.0);
    const char* order[5] = {"k1", "k2", "p1", "p2", "k3"};
    for (int i = 0; i < 5; ++i) EXPECT_EQ(D.at<double>(i), number(j["distortion"][order[i]]));
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
    EXPECT_EQ(static_cast<int>(fs["nr_of_frames"]), 13);
    EXPECT_EQ(extrinsics.rows, 13);
    EXPECT_EQ(static_cast<double>(fs["avg_reprojection_error"]), number(j["rms_px"]));
  }
}

TEST(CalibApp, RosFileHasEveryRequiredField) {
  TempDir tmp;
  const std::string out = tmp.file("camera_info.yaml");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--format", "ros", "--output",
                                                out, "--camera-name", "left"},
                                               kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string text = read_text(out);
  for (const char* key : {"image_width: 640\n", "image_height: 480\n", "camera_name: left\n",
                          "camera_matrix:\n", "distortion_model: plumb_bob\n",
                          "distortion_coefficients:\n  rows: 1\n  cols: 5\n",
                          "rectification_matrix:\n", "projection_matrix:\n  rows: 3\n  cols: 4\n"}) {
    EXPECT_THAT(text, HasSubstr(key));
  }
  const CalibrationFile back = read_calibration(out);
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.format, ResultFormat::kRos);
  const CalibrationResult r = calibrate(read_corner_dir(kData, 25.0).views, data_options());
  EXPECT_EQ(back.camera.params(), r.camera.params());
}

TEST(CalibApp, PointFormatWithCommentsAndMixedSeparatorsGivesTheSameCalibration) {
  TempDir tmp;
  const std::string dir = tmp.subdir("points");
  const CornerDirResult grid = read_corner_dir(kData, 1.0);
  ASSERT_TRUE(grid.ok());
  for (std::size_t i = 0; i < grid.views.size(); ++i) {
    const View& v = grid.views[i];
    std::string text = "# converted from " + v.name + "\n\n";
    for (std::size_t k = 0; k < v.image_points.size(); ++k) {
      // Alternate separators: "X, Y\tu ,v" and "X Y u v # comment", CRLF on some lines.
      const std::string X = testing::exact(v.board_points[k].x());
      const std::string Y = testing::exact(v.board_points[k].y());
      const std::string u = testing::exact(v.image_points[k].x());
      const std::string w = testing::exact(v.image_points[k].y());
      text += k % 2 ? X + ", " + Y + "\t" + u + " ," + w + "\r\n"
                    : "  " + X + " " + Y + " " + u + " " + w + "   # corner " + std::to_string(k) + "\n";
    }
    write_text(dir + "/" + v.name, text);
  }
  const RunResult a =
      run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("grid.json")}, kDataArgs));
  const RunResult b =
      run_app(tmp, args_with({"--corners", dir, "--output", tmp.file("points.json")}, kDataArgs));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  Json ja = Json::parse(read_text(tmp.file("grid.json")));
  Json jb = Json::parse(read_text(tmp.file("points.json")));
  ja["solver"].erase("seconds");
  jb["solver"].erase("seconds");
  EXPECT_EQ(ja, jb);
}

TEST(CalibApp, ViewsAreInNaturalOrder) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  const CornerDirResult data = read_corner_dir(kData, 1.0);
  ASSERT_TRUE(data.ok());
  // 1.txt .. 13.txt: in byte order 10.txt would come right after 1.txt.
  for (std::size_t i = 0; i < data.files.size(); ++i) {
    fs::copy_file(data.files[i], dir + "/" + std::to_string(i + 1) + ".txt");
  }
  write_text(dir + "/notes.md", "not a view");
  const RunResult run =
      run_app(tmp, args_with({"--corners", dir, "--output", tmp.file("c.json")}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("note: " + dir + "/notes.md: not a .txt or .csv file"));
  const Json j = Json::parse(read_text(tmp.file("c.json")));
  ASSERT_EQ(j["views"].size(), 13u);
  for (std::size_t i = 0; i < 13; ++i) {
    EXPECT_EQ(j["views"][i]["name"], std::to_string(i + 1) + ".txt");
  }
  // Same order, same views, same numbers as the original names.
  const CalibrationResult r = calibrate(read_corner_dir(kData, 25.0).views, data_options());
  EXPECT_EQ(number(j["intrinsics"]["fx"]), r.camera.intrinsics().fx);
}

using testing::BadFile;

class CalibAppInputError : public ::testing::TestWithParam<BadFile> {};

// Each error of the formats document: exit 3, one line "calib_app: error: FILE:LINE: ...",
// nothing on stdout, no output file.
TEST_P(CalibAppInputError, ExitsThreeNamingFileAndLineAndWritesNothing) {
  const BadFile& bad = GetParam();
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  copy_data(dir);
  write_text(dir + "/bad.txt", bad.text);
  const std::string out = tmp.file("camera.json");
  const RunResult run = run_app(tmp, args_with({"--corners", dir, "--output", out}, kDataArgs));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  const std::string expected =
      "calib_app: error: " + dir + "/bad.txt:" + std::to_string(bad.line) + ": ";
  EXPECT_THAT(run.err, StartsWith(expected));
  EXPECT_THAT(run.err, HasSubstr(bad.message));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(run.out, "");
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(FormatsDocumentErrors, CalibAppInputError,
                         ::testing::ValuesIn(testing::bad_corner_files()),
                         [](const auto& info) { return std::string(info.param.label); });

TEST(CalibApp, UnreadableInputsExitThree) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  copy_data(dir);
  fs::create_symlink(tmp.file("nowhere.txt"), dir + "/link.txt");
  const std::string out = tmp.file("camera.json");
  RunResult run = run_app(tmp, args_with({"--corners", dir, "--output", out}, kDataArgs));
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + dir + "/link.txt:0: cannot open"));
  EXPECT_FALSE(fs::exists(out));

  run = run_app(tmp, {"--corners", tmp.file("missing"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + tmp.file("missing") + ":0: "));
  run = run_app(tmp, {"--corners", tmp.subdir("empty"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, HasSubstr("no .txt or .csv corner files"));
  run = run_app(tmp, {"--corners", kData, "--initial-guess", tmp.file("none.json"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, HasSubstr("none.json:0: cannot open"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibApp, SkipBadViewsWarnsAndCalibratesFromTheRest) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  copy_data(dir);
  write_text(dir + "/bad.txt", "0 0 1 1\n");
  const RunResult run = run_app(
      tmp, args_with({"--corners", dir, "--skip-bad-views", "--output", tmp.file("c.json")}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("warning: " + dir + "/bad.txt:1: only 1 point"));
  EXPECT_EQ(Json::parse(read_text(tmp.file("c.json")))["views"].size(), 13u);
}

TEST(CalibApp, UnwritableOutputExitsThree) {
  TempDir tmp;
  const std::string out = tmp.file("no/such/dir/c.json");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--output", out}, kDataArgs));
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + out + ":0: "));
}

TEST(CalibApp, HelpAndVersionExitZero) {
  TempDir tmp;
  const RunResult help = run_app(tmp, {"--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* text : {"--corners", "--square", "--image-size", "--skew", "--distortion",
                           "--fix-principal-point", "--fix-aspect-ratio", "--fix-focal",
                           "--output", "--format", "--verbose", "--quiet", "--version",
                           "Exit codes", "  4  calibration failed"}) {
    EXPECT_THAT(help.out, HasSubstr(text));
  }
  const RunResult version = run_app(tmp, {"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out, std::string("calib_app ") + kVersion + "\n");
}

TEST(CalibApp, UsageErrorsExitTwoAndWriteNothing) {
  TempDir tmp;
  const std::string out = tmp.file("c.json");
  const std::vector<std::vector<std::string>> cases = {
      {},                                                         // No input.
      {"--corners", kData, "--bogus"},                            // Unknown flag.
      {"--corners"},                                              // Missing value.
      {"--corners", kData, "extra"},                              // Stray argument.
      {"--corners", kData, "--square", "0"},
      {"--corners", kData, "--square", "abc"},
      {"--corners", kData, "--image-size", "640"},
      {"--corners", kData, "--image-size", "-640x480"},
      {"--corners", kData, "--distortion", "k1,k4"},
      {"--corners", kData, "--distortion", "k1,,k2"},
      {"--corners", kData, "--distortion", "none,k1"},
      {"--corners", kData, "--format", "png", "--output", out},
      {"--corners", kData, "--format", "json"},                   // --format needs --output.
      {"--corners", kData, "--output", tmp.file("c.txt")},        // Unknown extension.
      {"--corners", kData, "--format", "ros", "--output", out},   // ROS needs the size.
      {"--corners", kData, "--fix-focal", "--output", out},       // Needs a guess.
      {"--corners", kData, "--fix-principal-point", "--output", out},  // Needs the size.
      {"--corners", kData, "--verbose", "--quiet"},
      {"--corners", kData, "--threads", "-1"},
  };
  for (const auto& args : cases) {
    const RunResult run = run_app(tmp, args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(run.exit_code, 2) << joined << "\n" << run.err;
    EXPECT_THAT(run.err, StartsWith("calib_app: error: ")) << joined;
    EXPECT_EQ(run.out, "") << joined;
    EXPECT_FALSE(fs::exists(out)) << joined;
    EXPECT_FALSE(fs::exists(tmp.file("c.txt"))) << joined;
  }
}

TEST(CalibApp, ParallelViewsExitFourWithAHint) {
  testing::SyntheticOptions so;
  so.num_views = 8;
  so.parallel = true;
  so.noise_px = 0.1;
  const testing::SyntheticScene scene = testing::make_scene(testing::default_synthetic_camera(), so);
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    write_text(dir + "/v" + std::to_string(i) + ".txt", testing::grid_text(scene.views[i], so.rows, so.cols));
  }
  const std::string out = tmp.file("c.json");
  const RunResult run = run_app(tmp, {"--corners", dir, "--image-size", "1280x960", "--output", out});
  EXPECT_EQ(run.exit_code, 4) << run.err;
  EXPECT_THAT(run.err, StartsWith("calib_app: error: calibration failed ("));
  EXPECT_THAT(run.err, HasSubstr("hint: "));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run.out, "");
}

TEST(CalibApp, OneViewIsTooFewAndExitsFour) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  fs::copy_file(kData + "/left01.txt", dir + "/left01.txt");
  const RunResult run = run_app(tmp, {"--corners", dir});
  EXPECT_EQ(run.exit_code, 4) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calibration failed"));
}

TEST(CalibApp, DistortionListAndInitialGuessWithFixedFocal) {
  TempDir tmp;
  RunResult run = run_app(tmp, args_with({"--corners", kData, "--distortion", "k1,k2", "--output",
                                          tmp.file("k1k2.json")},
                                         kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json k1k2 = Json::parse(read_text(tmp.file("k1k2.json")));
  EXPECT_EQ(k1k2["estimated"], Json::parse(R"(["fx", "fy", "cx", "cy", "k1", "k2"])"));
  EXPECT_EQ(number(k1k2["distortion"]["k3"]), 0.0);

  run = run_app(tmp, args_with({"--corners", kData, "--distortion", "none", "--skew", "--output",
                                tmp.file("none.json")},
                               kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(Json::parse(read_text(tmp.file("none.json")))["estimated"],
            Json::parse(R"(["fx", "fy", "cx", "cy", "skew"])"));

  // Hold the focal length of the first run: it comes back unchanged.
  run = run_app(tmp, args_with({"--corners", kData, "--initial-guess", tmp.file("k1k2.json"),
                                "--fix-focal", "--output", tmp.file("fixed.json")},
                               kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json fixed = Json::parse(read_text(tmp.file("fixed.json")));
  EXPECT_EQ(number(fixed["intrinsics"]["fx"]), number(k1k2["intrinsics"]["fx"]));
  EXPECT_EQ(number(fixed["intrinsics"]["fy"]), number(k1k2["intrinsics"]["fy"]));
  EXPECT_FALSE(fixed["std_dev"].contains("fx"));
}

}  // namespace
}  // namespace camcalib
