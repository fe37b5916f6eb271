// Runs the built calib_app (CALIB_APP_PATH) and checks exit codes, messages, and that
// its files say exactly what the library computes.
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/io/report.h"
#include "camcalib/io/result_io.h"
#include "camcalib/io/undistort.h"
#include "camcalib/models/models.h"
#include "camcalib/uncertainty.h"
#include "camcalib/version.h"
#include "support/bad_corner_files.h"
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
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
// The images themselves (scripts/install_deps.sh): missing images fail the tests that
// use them (detection reports an error, exit 3), they are never skipped.
const std::string kImages = std::string(CAMCALIB_SOURCE_DIR) + "/third_party/opencv-samples";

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

// stderr without calibrate()'s "calib_app: warning: ..." lines (docs/method.md, "Warnings"),
// which the sample's calibration has (uncovered borders, outliers).
std::string without_warnings(const std::string& err) {
  std::istringstream in(err);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.rfind("calib_app: warning: ", 0) != 0) out += line + "\n";
  }
  return out;
}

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
  for (int p = 0; p < r.camera.num_params(); ++p) {
    const std::string name = r.camera.param_name(p);
    ASSERT_EQ(j["std_dev"].contains(name), r.estimated[p]) << name;
    if (r.estimated[p]) {
      EXPECT_EQ(number(j["std_dev"][name]), r.std_dev[p]) << name;
    }
  }
  EXPECT_EQ(number(j["rms_px"]), r.rms_px);
  // "points" counts the outliers too, as each view's "points" does: all = inliers + outliers.
  EXPECT_EQ(j["points"].get<int>(), r.num_points_all);
  EXPECT_EQ(j["inliers"].get<int>(), r.num_points);
  EXPECT_EQ(j["outliers"].get<int>(), r.num_outliers);
  EXPECT_EQ(r.num_points_all, r.num_points + r.num_outliers);
  EXPECT_EQ(number(j["pixel_noise_px"]), r.pixel_noise_px);
  EXPECT_EQ(number(j["robust_sigma_px"]), r.robust_sigma_px);
  ASSERT_EQ(j["views"].size(), r.views.size());
  for (std::size_t i = 0; i < r.views.size(); ++i) {
    const Json& v = j["views"][i];
    EXPECT_EQ(v["name"], r.views[i].name);
    EXPECT_EQ(v["points"].get<int>(), r.views[i].num_points);
    EXPECT_EQ(v["outliers"].get<int>(), r.views[i].num_outliers);
    EXPECT_EQ(v["inliers"].get<int>(), r.views[i].num_points - r.views[i].num_outliers);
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

std::string format_g3(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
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

  // The projection uncertainty: the sigma used and the grid at infinity, as the library's.
  EXPECT_EQ(number(j["pixel_noise_px"]), r.pixel_noise_px);
  CalibrationResult sized = r;
  sized.camera.set_image_size(640, 480);
  const UncertaintyGrid grid = projection_uncertainty_grid(sized);
  const Json& u = j["projection_uncertainty"];
  EXPECT_TRUE(u["distance"].is_null());
  EXPECT_EQ(u["step_px"].get<int>(), grid.step_px);
  EXPECT_EQ(u["columns"].get<int>(), grid.columns);
  EXPECT_EQ(u["rows"].get<int>(), grid.rows);
  ASSERT_EQ(u["values_px"].size(), grid.values_px.size());
  for (std::size_t i = 0; i < grid.values_px.size(); ++i) {
    EXPECT_EQ(number(u["values_px"][i]), grid.values_px[i]) << i;
  }
  EXPECT_THAT(run.out, HasSubstr("Projection uncertainty at infinity (worst-direction 1-sigma, "
                                 "pixel noise " + format_g3(r.pixel_noise_px) + " px): " +
                                 format_g3(grid.centre_px) + " px at the image centre, median " +
                                 format_g3(grid.median_px) + " px, max " +
                                 format_g3(grid.max_px) + " px over the image"));
  EXPECT_TRUE(j["warnings"].is_array());
}

// Without --image-size a corner directory still calibrates, but there is no image to put
// the uncertainty grid on: the summary says that, not that the noise is unknown.
TEST(CalibApp, WithoutAnImageSizeTheUncertaintyLineSaysSo) {
  TempDir tmp;
  const RunResult run = run_app(tmp, {"--corners", kData, "--square", "25"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("Projection uncertainty: unavailable (the image size is unknown: "
                                 "give --image-size WxH)"));
  EXPECT_THAT(run.out, Not(HasSubstr("2 x points <= free parameters")));
}

// One set of numbers: the summary, the JSON file and the report say the same counts
// (all points, inliers, outliers) and the same two sigmas, in the same words.
TEST(CalibApp, SummaryJsonAndReportSayTheSameCountsAndSigmas) {
  TempDir tmp;
  const std::string out = tmp.file("camera.json"), report = tmp.file("report");
  const RunResult run = run_app(
      tmp, args_with({"--corners", kData, "--output", out, "--report", report}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json j = Json::parse(read_text(out));
  const CalibrationResult r = calibrate(read_corner_dir(kData, 25.0).views, data_options());
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_GT(r.num_outliers, 0);
  const std::string counts = std::to_string(j["points"].get<int>()) + " points in 13 views: " +
                             std::to_string(j["inliers"].get<int>()) + " inliers, " +
                             std::to_string(j["outliers"].get<int>()) + " outliers rejected";
  EXPECT_EQ(counts, point_counts_text(r));
  EXPECT_EQ(j["points"], 702);
  EXPECT_THAT(run.out, HasSubstr("(" + counts + ")"));
  const std::string html = read_text(report + "/index.html");
  EXPECT_THAT(html, HasSubstr("(" + counts + ")"));
  char sigmas[96];
  std::snprintf(sigmas, sizeof sigmas, "Pixel noise %.3g px per axis (inliers); robust sigma %.3g px",
                number(j["pixel_noise_px"]), number(j["robust_sigma_px"]));
  EXPECT_THAT(run.out, HasSubstr(sigmas));
  EXPECT_THAT(html, HasSubstr(sigmas));
  EXPECT_EQ(noise_text(r).rfind(sigmas, 0), 0u) << noise_text(r);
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
  EXPECT_THAT(run.out, HasSubstr("left02.txt      54       54         0    1.2198      1.2198  <- worst"));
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
  // Only the grid files know the board's grid.
  EXPECT_EQ(ja["board"], Json::parse(R"({"cols": 9, "rows": 6, "square": 25.0})"));
  EXPECT_EQ(jb["board"], Json::parse(R"({"cols": null, "rows": null, "square": 25.0})"));
  EXPECT_THAT(b.out, HasSubstr("Board: grid size unknown (point-format corner files), square 25\n"));
  ja.erase("board");
  jb.erase("board");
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
      "calib_app: error: " + dir + "/bad.txt" +
      (bad.line > 0 ? ":" + std::to_string(bad.line) : std::string()) + ": ";
  EXPECT_THAT(run.err, StartsWith(expected));
  EXPECT_THAT(run.err, HasSubstr(bad.message));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(run.out, "");
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(FormatsDocumentErrors, CalibAppInputError,
                         ::testing::ValuesIn(testing::bad_corner_files()),
                         [](const auto& info) { return std::string(info.param.label); });

// A swapped --image-size (480x640 for 640 x 480 images) puts corners outside the stated
// image: an input error naming the file and the line of the first such corner.
TEST(CalibApp, CornersOutsideTheImageSizeExitThreeNamingFileAndLine) {
  TempDir tmp;
  const std::string out = tmp.file("c.json");
  const RunResult run = run_app(tmp, {"--corners", kData, "--square", "25", "--image-size",
                                      "480x640", "--output", out});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  // left01.txt's first corner with u > 479.5, and its line.
  const std::string text = read_text(kData + "/left01.txt");
  int line = 0, bad_line = 0;
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) {
    ++line;
    int row = 0, col = 0;
    double u = 0, v = 0;
    if (std::sscanf(l.c_str(), "%d,%d,%lf,%lf", &row, &col, &u, &v) == 4 && u > 479.5) {
      bad_line = line;
      break;
    }
  }
  ASSERT_GT(bad_line, 0);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + kData + "/left01.txt:" +
                                  std::to_string(bad_line) + ": corner (u, v) = ("));
  EXPECT_THAT(run.err, HasSubstr("is outside the image of 480 x 640 pixels (-0.5 <= u <= 479.5, "
                                 "-0.5 <= v <= 639.5)"));
  EXPECT_EQ(run.out, "");
  EXPECT_FALSE(fs::exists(out));
  // Every file is bad: five lines show it, then how many more (--verbose: all of them).
  const RunResult small = run_app(tmp, {"--corners", kData, "--image-size", "320x240"});
  EXPECT_EQ(small.exit_code, 3);
  EXPECT_EQ(std::count(small.err.begin(), small.err.end(), '\n'), 6) << small.err;
  EXPECT_THAT(small.err, HasSubstr("calib_app: error: ... and 8 more files with errors (--verbose lists them)\n"));
  const RunResult all = run_app(tmp, {"--corners", kData, "--image-size", "320x240", "--verbose"});
  EXPECT_EQ(std::count(all.err.begin(), all.err.end(), '\n'), 13) << all.err;
  // The right size calibrates.
  EXPECT_EQ(run_app(tmp, {"--corners", kData, "--image-size", "640x480", "--quiet"}).exit_code, 0);
}

TEST(CalibApp, UnreadableInputsExitThree) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  copy_data(dir);
  fs::create_symlink(tmp.file("nowhere.txt"), dir + "/link.txt");
  const std::string out = tmp.file("camera.json");
  RunResult run = run_app(tmp, args_with({"--corners", dir, "--output", out}, kDataArgs));
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + dir + "/link.txt: cannot open"));
  EXPECT_FALSE(fs::exists(out));

  run = run_app(tmp, {"--corners", tmp.file("missing"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, StartsWith("calib_app: error: " + tmp.file("missing") + ": "));
  run = run_app(tmp, {"--corners", tmp.subdir("empty"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, HasSubstr("no .txt or .csv corner files"));
  run = run_app(tmp, {"--corners", kData, "--initial-guess", tmp.file("none.json"), "--output", out});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, HasSubstr("none.json: cannot open"));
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
  EXPECT_THAT(without_warnings(run.err), StartsWith("calib_app: error: " + out + ": "));
}

TEST(CalibApp, HelpAndVersionExitZero) {
  TempDir tmp;
  const RunResult help = run_app(tmp, {"--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* text : {"--corners", "--square", "--image-size", "--skew", "--distortion",
                           "--fix-principal-point", "--fix-aspect-ratio", "--fix-focal",
                           "--output", "--format", "--verbose", "--quiet", "--version",
                           "--images", "--pattern", "--detector", "--save-corners", "--report",
                           "undistort",
                           "Exit codes", "  4  calibration failed"}) {
    EXPECT_THAT(help.out, HasSubstr(text));
  }
  const RunResult version = run_app(tmp, {"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out, std::string("calib_app ") + kVersion + "\n");
}

// Each command has its own --help with its exit codes, free of CLI11's raw decorations
// (":{auto,sb,classic}", ":FLOAT in [0 - 1]", "Needs:", "Excludes:").
TEST(CalibApp, EachSubCommandHasItsOwnHelpWithItsExitCodes) {
  TempDir tmp;
  const RunResult main_help = run_app(tmp, {"--help"});
  const RunResult calibrate_help = run_app(tmp, {"calibrate", "--help"});
  const RunResult undistort_help = run_app(tmp, {"undistort", "--help"});
  for (const RunResult* help : {&main_help, &calibrate_help, &undistort_help}) {
    EXPECT_EQ(help->exit_code, 0);
    EXPECT_EQ(help->err, "");
    EXPECT_THAT(help->out, HasSubstr("Exit codes:\n  0  success"));
    EXPECT_THAT(help->out, HasSubstr("  2  usage error"));
    EXPECT_THAT(help->out, HasSubstr("  3  input error"));
    for (const char* noise : {":{", "FLOAT", "Needs:", "Excludes:", "REQUIRED", "[Option Group"}) {
      EXPECT_THAT(help->out, Not(HasSubstr(noise))) << help->out;
    }
    std::istringstream lines(help->out);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("  /", 0) == 0) continue;  // The docs' directory, as long as it is.
      EXPECT_LE(line.size(), 80u) << line;
    }
  }
  EXPECT_THAT(main_help.out, HasSubstr("Usage: calib_app [OPTIONS] [SUBCOMMAND]"));
  // Every command is listed, also those with their own parser (rig, rectify, compare,
  // board); one of them after another flag is a usage error saying it comes first.
  for (const char* command : {"calibrate", "undistort", "rig", "rectify", "compare", "board"}) {
    EXPECT_THAT(main_help.out, HasSubstr("\n  " + std::string(command) + " ")) << command;
  }
  const RunResult misplaced = run_app(tmp, {"--quiet", "rig", "--corners", "a=b"});
  EXPECT_EQ(misplaced.exit_code, 2);
  EXPECT_EQ(misplaced.err, "calib_app: error: 'rig' must come first, with its own flags after it: "
                           "calib_app rig [OPTIONS]\nRun 'calib_app rig --help' for the options.\n");
  EXPECT_THAT(main_help.out, HasSubstr("calib_app calibrate --help,\ncalib_app undistort --help"));
  EXPECT_THAT(calibrate_help.out, HasSubstr("Usage: calib_app calibrate [OPTIONS]"));
  EXPECT_THAT(undistort_help.out, HasSubstr("Usage: calib_app undistort [OPTIONS]"));
  for (const RunResult* help : {&main_help, &calibrate_help}) {
    for (const char* text : {"--corners DIR", "--detector auto|sb|classic", "--pattern COLSxROWS",
                             "  4  calibration failed"}) {
      EXPECT_THAT(help->out, HasSubstr(text));
    }
  }
  EXPECT_THAT(undistort_help.out, HasSubstr("--alpha A"));
  EXPECT_THAT(undistort_help.out, HasSubstr("--out DIR"));
  EXPECT_THAT(undistort_help.out, Not(HasSubstr("  4  ")));  // It does not calibrate.
  EXPECT_THAT(undistort_help.out, Not(HasSubstr("--corners")));

  // "calib_app calibrate" is calib_app itself.
  const RunResult a = run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("a.json")}, kDataArgs));
  const RunResult b = run_app(tmp, args_with({"calibrate", "--corners", kData, "--output", tmp.file("b.json")},
                                             kDataArgs));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  Json ja = Json::parse(read_text(tmp.file("a.json")));
  Json jb = Json::parse(read_text(tmp.file("b.json")));
  ja["solver"].erase("seconds");
  jb["solver"].erase("seconds");
  EXPECT_EQ(ja, jb);
}

// A typo names the unknown flag first, with the nearest valid one (CLI11 said "The
// following arguments were not expected: 9x6 --pattren").
TEST(CalibApp, UnknownFlagsAreNamedWithTheNearestValidOne) {
  TempDir tmp;
  const std::string out = tmp.file("c.json");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--corners", kData, "--pattren", "9x6"}, "unknown option --pattren; did you mean --pattern?"},
      {{"--corners", kData, "--pattren=9x6"}, "unknown option --pattren; did you mean --pattern?"},
      {{"--corner", kData}, "unknown option --corner; did you mean --corners?"},
      {{"--corners", kData, "--ouptut", out}, "unknown option --ouptut; did you mean --output?"},
      {{"--corners", kData, "--fix-princ"}, "unknown option --fix-princ; did you mean --fix-principal-point?"},
      {{"calibrate", "--corners", kData, "--imagesize", "640x480"},
       "unknown option --imagesize; did you mean --image-size?"},
      {{"--corners", kData, "--bogus"}, "unknown option --bogus"},
      {{"--corners", kData, "extra"}, "unexpected argument 'extra' (every value follows its flag)"},
      {{"undistrot", "--calibration", out}, "unexpected argument 'undistrot'; did you mean the sub-command 'undistort'?"},
      {{"undistort", "--calibration", out, "--imagse", kImages},
       "unknown option --imagse; did you mean --images?"},
      {{"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"), "--pattern", "9x6"},
       "--pattern is not a flag of 'calib_app undistort' but of 'calib_app' (calib_app --help)"},
      {{"--corners", kData, "--alpha", "1"},
       "--alpha is not a flag of 'calib_app' but of 'calib_app undistort' (calib_app undistort --help)"},
  };
  for (const auto& [args, message] : cases) {
    const RunResult run = run_app(tmp, args);
    EXPECT_EQ(run.exit_code, 2) << message << "\n" << run.err;
    const std::string first_line = run.err.substr(0, run.err.find('\n'));
    EXPECT_EQ(first_line, "calib_app: error: " + message);
    EXPECT_THAT(run.err, HasSubstr("\nRun 'calib_app"));
    EXPECT_EQ(run.out, "");
  }
}

// A run without --output says on stderr, in one line, that the calibration was not saved.
TEST(CalibApp, WithoutOutputANoteSaysNothingWasSaved) {
  TempDir tmp;
  const std::string note = "calib_app: note: no --output given, so the calibration was not written to a file\n";
  const RunResult run = run_app(tmp, args_with({"--corners", kData}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(without_warnings(run.err), note);
  EXPECT_THAT(run.out, HasSubstr("RMS reprojection error"));
  const RunResult with_output = run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs));
  ASSERT_EQ(with_output.exit_code, 0) << with_output.err;
  EXPECT_EQ(without_warnings(with_output.err), "");
  const RunResult quiet = run_app(tmp, args_with({"--corners", kData, "--quiet"}, kDataArgs));
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
}

// `cmake --install` puts docs/*.md where --help says they are: the installed calib_app
// names its share/doc/camcalib, the build tree's the source's docs/ and the configured
// install directory.
TEST(CalibApp, InstallPutsTheDocsWhereHelpSaysTheyAre) {
  if (fs::path(CAMCALIB_INSTALL_DOCDIR).is_absolute() || fs::path(CAMCALIB_INSTALL_BINDIR).is_absolute()) {
    GTEST_SKIP() << "absolute install directories: the docs are not found relative to the program";
  }
  TempDir tmp;
  const std::string prefix = tmp.subdir("prefix");
  const RunResult install = testing::run_program(
      CAMCALIB_CMAKE_COMMAND, {"--install", CAMCALIB_BINARY_DIR, "--prefix", prefix, "--component", "docs"},
      tmp.path().string());
  ASSERT_EQ(install.exit_code, 0) << install.out << install.err;
  const std::string docs = prefix + "/" + CAMCALIB_INSTALL_DOCDIR;
  for (const auto& entry : fs::directory_iterator(std::string(CAMCALIB_SOURCE_DIR) + "/docs")) {
    if (entry.path().extension() != ".md") continue;
    const std::string installed = docs + "/" + entry.path().filename().string();
    ASSERT_TRUE(fs::exists(installed)) << installed;
    EXPECT_EQ(read_text(installed), read_text(entry.path().string())) << installed;
  }
  // The program as installed beside them.
  fs::create_directories(prefix + "/" + CAMCALIB_INSTALL_BINDIR);
  const std::string app = prefix + "/" + CAMCALIB_INSTALL_BINDIR + "/calib_app";
  fs::copy_file(kApp, app);
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--help"},
                                               {"calibrate", "--help"}, {"undistort", "--help"}}) {
    const RunResult help = testing::run_program(app, args, tmp.path().string());
    EXPECT_EQ(help.exit_code, 0);
    EXPECT_THAT(help.out, HasSubstr("calib_app.md"));
    EXPECT_THAT(help.out, HasSubstr("\n  " + fs::weakly_canonical(docs).string() + "/\n")) << help.out;
  }
  // The build tree's program: the source's docs/, and where they would be installed.
  const RunResult help = run_app(tmp, {"--help"});
  EXPECT_THAT(help.out, HasSubstr("docs/calib_app.md"));
  EXPECT_THAT(help.out, HasSubstr("cmake --install puts in\n  " + std::string(CAMCALIB_INSTALL_FULL_DOCDIR) + "/\n"));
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
      {"--corners", kData, "--format", "kalibr", "--output", out},  // So does Kalibr.
      {"--corners", kData, "--format", "ros", "--model", "ds", "--image-size", "640x480",
       "--output", out},                                          // ROS has no ds.
      {"--corners", kData, "--format", "kalibr", "--image-size", "640x480", "--output", out},  // k3.
      {"--corners", kData, "--format", "kalibr", "--model", "opencv8", "--image-size",
       "640x480", "--output", out},
      {"--corners", kData, "--fix-focal", "--output", out},       // Needs a guess.
      {"--corners", kData, "--fix-principal-point", "--output", out},  // Needs the size.
      {"--corners", kData, "--verbose", "--quiet"},
      {"--corners", kData, "--threads", "-1"},
      {"--images", kImages},                                      // Needs --pattern.
      {"--images", kImages, "--pattern", "2x6"},                  // Too small.
      {"--images", kImages, "--pattern", "9x6", "--detector", "fast"},
      {"--images", kImages, "--pattern", "9x6", "--corners", kData},  // Two sources.
      {"--corners", kData, "--pattern", "9x6"},                   // Goes with --images.
      {"--corners", kData, "--save-corners", tmp.file("saved")},
      {"undistort", "--calibration", out, "--images", kImages},   // Needs --out.
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--alpha", "1.5"},
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--alpha", "0", "--fov", "120"},                           // One or the other.
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--fov", "180"},
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--fov", "0"},
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--fov", "nan"},
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--fov", "90deg"},
      {"undistort", "--calibration", out, "--images", kImages, "--out", tmp.file("u"),
       "--square-pixels", "--fov"},                               // Needs a value.
      {"--corners", kData, "undistort", "--calibration", out, "--images", kImages, "--out",
       tmp.file("u")},
  };
  for (const auto& args : cases) {
    const RunResult run = run_app(tmp, args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(run.exit_code, 2) << joined << "\n" << run.err;
    EXPECT_THAT(run.err, StartsWith("calib_app: error: ")) << joined;
    // The error, then where the options are: the parser's and the app's own checks alike.
    EXPECT_THAT(run.err, ::testing::EndsWith(" --help' for the options.\n")) << joined;
    EXPECT_EQ(run.out, "") << joined;
    EXPECT_FALSE(fs::exists(out)) << joined;
    EXPECT_FALSE(fs::exists(tmp.file("c.txt"))) << joined;
    EXPECT_FALSE(fs::exists(tmp.file("saved"))) << joined;
    EXPECT_FALSE(fs::exists(tmp.file("u"))) << joined;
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

// ---- formats for every model, the board and the options (issues 10 and 14) --------------

// A format without a place for the model is refused before anything is read or
// calibrated (exit 2), naming what to change.
TEST(CalibAppFormats, WhatAFormatCannotHoldIsAUsageError) {
  TempDir tmp;
  const std::string out = tmp.file("c.yaml");
  RunResult run = run_app(tmp, {"--corners", tmp.file("missing"), "--format", "ros", "--model",
                                "eucm", "--image-size", "640x480", "--output", out});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_EQ(run.err, "calib_app: error: --format ros: ROS camera_info has no distortion_model for "
                     "the eucm model (ROS has plumb_bob (pinhole-radtan), rational_polynomial "
                     "(opencv8), equidistant (kb4)); --format kalibr or json write it\nRun "
                     "'calib_app --help' for the options.\n");
  run = run_app(tmp, {"--corners", tmp.file("missing"), "--format", "kalibr", "--image-size",
                      "640x480", "--output", out});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("--format kalibr: Kalibr's pinhole + radtan model has no k3: "
                                 "calibrate without it (--distortion k1,k2,p1,p2)"));
  run = run_app(tmp, {"--corners", tmp.file("missing"), "--format", "kalibr", "--model", "ds",
                      "--skew", "--image-size", "640x480", "--output", out});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("has no skew"));
  EXPECT_FALSE(fs::exists(out));

  // The model of a guess is checked once the guess is read, before calibrating.
  CalibrationResult guess;
  CameraParams params(7);
  params << 400, 400, 320, 240, 0, -0.1, 0.6;
  guess.camera = Camera(CameraModel::kDoubleSphere, params, 640, 480);
  ASSERT_TRUE(write_json(tmp.file("ds.json"), guess).ok());
  run = run_app(tmp, {"--corners", kData, "--initial-guess", tmp.file("ds.json"), "--format", "ros",
                      "--output", out});
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_THAT(run.err, HasSubstr("--format ros: ROS camera_info has no distortion_model for the ds "
                                 "model"));
  EXPECT_EQ(run.out, "");
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibAppFormats, KalibrCamchainReadsBackToTheLibrarysCamera) {
  TempDir tmp;
  const std::string out = tmp.file("camchain.yaml");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--format", "kalibr",
                                                "--distortion", "k1,k2,p1,p2", "--camera-name",
                                                "cam_left", "--output", out},
                                               kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("Wrote " + out + " (kalibr)"));
  const std::string text = read_text(out);
  EXPECT_THAT(text, HasSubstr("\ncam0:\n  camera_model: pinhole\n  intrinsics: ["));
  EXPECT_THAT(text, HasSubstr("\n  distortion_model: radtan\n"));
  EXPECT_THAT(text, HasSubstr("\n  resolution: [640, 480]\n"));
  EXPECT_THAT(text, HasSubstr("\n  rostopic: /cam_left/image_raw\n"));
  const CalibrationFile back = read_calibration(out);
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.format, ResultFormat::kKalibr);
  CalibrationOptions options = data_options();
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  const CalibrationResult r = calibrate(read_corner_dir(kData, 25.0).views, options);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(back.camera.params(), r.camera.params());
}

TEST(CalibAppFormats, FilesRecordTheBoardAndTheOptions) {
  TempDir tmp;
  RunResult run = run_app(tmp, args_with({"--corners", kData, "--fix-aspect-ratio",
                                          "--no-outlier-rejection", "--distortion", "k1,k2,p1,p2",
                                          "--output", tmp.file("c.json")},
                                         kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("\nBoard: 9 x 6 inner corners, square 25\n"));
  Json j = Json::parse(read_text(tmp.file("c.json")));
  EXPECT_EQ(j["board"], Json::parse(R"({"cols": 9, "rows": 6, "square": 25.0})"));
  EXPECT_EQ(j["options"], Json::parse(R"({"model": "pinhole-radtan",
      "coefficients": ["k1", "k2", "p1", "p2"], "estimate_skew": false,
      "fix_principal_point": false, "fix_aspect_ratio": true, "aspect_ratio": 1.0,
      "fix_focal_length": false, "initial_guess": false, "reject_outliers": false})"));

  // Without --square the board points are in squares, and the files and the summary say so.
  run = run_app(tmp, {"--corners", kData, "--image-size", "640x480", "--output", tmp.file("c.yaml")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("\nBoard: 9 x 6 inner corners, square 1 (squares: --square not "
                                 "given, so tvec is in squares)\n"));
  cv::FileStorage fs(tmp.file("c.yaml"), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(fs["board_width"]), 9);
  EXPECT_EQ(static_cast<int>(fs["board_height"]), 6);
  EXPECT_EQ(static_cast<double>(fs["square_size"]), 1.0);
  EXPECT_EQ(static_cast<std::string>(fs["square_unit"]), "squares");
  EXPECT_EQ(static_cast<int>(fs["options"]["reject_outliers"]), 1);
  std::vector<std::string> names;
  fs["view_names"] >> names;
  ASSERT_EQ(names.size(), 13u);
  EXPECT_EQ(names[0], "left01.txt");
}

// OpenCV's and ROS' tools ignore skew: writing one is a warning on stderr.
TEST(CalibAppFormats, SkewInAnOpenCvFileIsAWarning) {
  TempDir tmp;
  RunResult run = run_app(tmp, args_with({"--corners", kData, "--skew", "--output", tmp.file("c.yaml")}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: warning: OpenCV file: skew "));
  EXPECT_THAT(run.err, HasSubstr("but OpenCV's functions and ROS ignore it"));
  run = run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c2.yaml")}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, Not(HasSubstr("skew")));
  run = run_app(tmp, args_with({"--corners", kData, "--skew", "--quiet", "--output", tmp.file("c3.yaml")}, kDataArgs));
  EXPECT_EQ(run.err, "");
}

// ---- images, report, undistort (issue 4) ------------------------------------------------

const std::vector<std::string> kImageArgs = {"--pattern", "9x6", "--square", "25", "--threads", "1"};

// The JSON without what may differ between two sources of the same views: the view
// names (left01.jpg / left01.txt) and the timing.
Json numbers_of(Json j) {
  j["solver"].erase("seconds");
  j.erase("warnings");  // They name the views (left01.jpg / left01.txt).
  for (Json& v : j["views"]) v.erase("name");
  return j;
}

// Detection with the default detector (SB, classic fallback) finds all 13 boards, and the
// saved corner files read back to bit-identical views: the same calibration exactly.
TEST(CalibAppImages, EveryBoardFoundAndSavedCornersGiveTheSameCalibration) {
  TempDir tmp;
  const std::string saved = tmp.file("corners");
  // left*.jpg: the directory also holds right*.jpg, for the rig.
  const RunResult a = run_app(tmp, args_with({"--images", kImages + "/left*.jpg", "--save-corners", saved,
                                              "--output", tmp.file("images.json")},
                                             kImageArgs));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_THAT(a.out, HasSubstr("in 13 of 13 images"));
  EXPECT_THAT(a.out, HasSubstr("Wrote 13 corner files to " + saved));
  // No image skipped (the calibration's own warnings name views, not images).
  EXPECT_THAT(a.err, Not(HasSubstr("warning: " + kImages)));
  const Json from_images = Json::parse(read_text(tmp.file("images.json")));
  EXPECT_EQ(from_images["views"].size(), 13u);
  EXPECT_EQ(from_images["image_width"], 640);
  EXPECT_EQ(from_images["image_height"], 480);
  EXPECT_EQ(from_images["views"][0]["name"], "left01.jpg");
  ASSERT_TRUE(fs::exists(saved + "/left01.txt"));
  ASSERT_TRUE(fs::exists(saved + "/left14.txt"));

  const RunResult b = run_app(tmp, args_with({"--corners", saved, "--output", tmp.file("corners.json")},
                                             kDataArgs));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const Json from_corners = Json::parse(read_text(tmp.file("corners.json")));
  EXPECT_EQ(from_corners["views"][0]["name"], "left01.txt");
  EXPECT_EQ(numbers_of(from_images), numbers_of(from_corners));
}

// --pattern 8x6 on the samples' 9 x 6 board: OpenCV finds 8 x 6 inside it and the
// calibration succeeds, but one warning names the first image whose board goes on past the
// corners found, with the board's size; the right pattern gives no such warning.
TEST(CalibAppImages, PatternSmallerThanTheBoardIsWarnedAboutOnce) {
  TempDir tmp;
  const std::string dir = tmp.subdir("images");
  for (const char* name : {"left02.jpg", "left03.jpg", "left04.jpg", "left05.jpg"}) {
    fs::copy_file(kImages + "/" + name, dir + "/" + name);
  }
  RunResult run = run_app(tmp, {"--images", dir, "--pattern", "8x6", "--detector", "classic",
                                "--threads", "1", "--output", tmp.file("c.json")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string warning =
      "calib_app: warning: " + dir + "/left02.jpg: the chessboard goes on past the 8 x 6 inner "
      "corners found (squares alternate beyond them): it has at least 9 x 6 inner corners (10 x "
      "7 squares), so --pattern 8x6 finds only part of it; check --pattern\n";
  EXPECT_THAT(run.err, HasSubstr(warning));
  const std::size_t first = run.err.find("goes on past");
  EXPECT_EQ(run.err.find("goes on past", first + 1), std::string::npos) << run.err;
  // The summary says it too (the warning is easily lost among stderr's lines).
  EXPECT_THAT(run.out, HasSubstr("  warning: " + dir + "/left02.jpg: the chessboard goes on past"));
  run = run_app(tmp, {"--images", dir, "--pattern", "9x6", "--detector", "classic", "--threads",
                      "1", "--output", tmp.file("c.json")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, Not(HasSubstr("goes on past")));
  // --quiet: no warnings at all.
  run = run_app(tmp, {"--images", dir, "--pattern", "8x6", "--detector", "classic", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err, "");
}

cv::Mat blank_image(int width = 640, int height = 480) {
  return cv::Mat(height, width, CV_8UC3, cv::Scalar(128, 128, 128));
}

// A directory of 4 sample images, a file that is no image and a board-less image.
std::string mixed_image_dir(const TempDir& tmp) {
  const std::string dir = tmp.subdir("images");
  for (const char* name : {"left01.jpg", "left02.jpg", "left03.jpg", "left04.jpg"}) {
    fs::copy_file(kImages + "/" + name, dir + "/" + name);
  }
  write_text(dir + "/broken.jpg", "not a JPEG at all");
  cv::imwrite(dir + "/blank.png", blank_image());
  return dir;
}

TEST(CalibAppImages, UnreadableAndBoardlessImagesAreNamedAndSkipped) {
  TempDir tmp;
  const std::string dir = mixed_image_dir(tmp);
  const RunResult run = run_app(tmp, args_with({"--images", dir, "--detector", "classic",
                                                "--output", tmp.file("c.json")},
                                               kImageArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("warning: " + dir + "/broken.jpg: not an image: the content is no PNG"));
  EXPECT_THAT(run.err, HasSubstr("warning: " + dir + "/blank.png: no complete chessboard"));
  // The classic detector's board of left02.jpg fails the check of detections (detect_test).
  EXPECT_THAT(run.err, HasSubstr("warning: " + dir + "/left02.jpg: the classic detector's board "
                                 "fails the check: corner (row 5, col 0) is"));
  EXPECT_THAT(run.out, HasSubstr("in 3 of 6 images"));
  EXPECT_THAT(run.out, HasSubstr("skipped broken.jpg: not an image"));
  EXPECT_THAT(run.out, HasSubstr("skipped blank.png: no complete chessboard"));
  EXPECT_EQ(Json::parse(read_text(tmp.file("c.json")))["views"].size(), 3u);
}

// The images give the image size: --format ros and --fix-principal-point need no
// --image-size with --images (they are checked once the images are read).
TEST(CalibAppImages, ImagesGiveTheSizeForRosAndAFixedPrincipalPoint) {
  TempDir tmp;
  const std::string ros = tmp.file("left_info.yaml");
  RunResult run = run_app(tmp, args_with({"--images", kImages, "--detector", "classic", "--format",
                                          "ros", "--output", ros},
                                         kImageArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CalibrationFile file = read_calibration(ros);
  ASSERT_TRUE(file.ok()) << file.error->to_string();
  EXPECT_EQ(file.camera.image_width(), 640);
  EXPECT_EQ(file.camera.image_height(), 480);

  const std::string fixed = tmp.file("fixed.json");
  run = run_app(tmp, args_with({"--images", kImages, "--detector", "classic",
                                "--fix-principal-point", "--output", fixed},
                               kImageArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Json j = Json::parse(read_text(fixed));
  EXPECT_EQ(number(j["intrinsics"]["cx"]), 319.5);
  EXPECT_EQ(number(j["intrinsics"]["cy"]), 239.5);
  EXPECT_FALSE(j["std_dev"].contains("cx"));
}

// A white 640 x 480 image with a chessboard of `cols` x `rows` inner corners (squares of
// `square` px) in its middle.
cv::Mat board_image(int cols, int rows, int square = 50) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(255, 255, 255));
  const int x0 = (640 - (cols + 1) * square) / 2, y0 = (480 - (rows + 1) * square) / 2;
  for (int r = 0; r <= rows; ++r) {
    for (int c = 0; c <= cols; ++c) {
      if ((r + c) % 2 != 0) continue;
      cv::rectangle(image, cv::Rect(x0 + c * square, y0 + r * square, square, square),
                    cv::Scalar(0, 0, 0), cv::FILLED);
    }
  }
  return image;
}

// A wrong --pattern that finds one (false) board: the failure says how many images held
// no board of that pattern and to check --pattern, not only "add more views".
TEST(CalibAppImages, AWrongPatternIsNamedWhenTooFewBoardsAreFound) {
  TempDir tmp;
  const std::string dir = tmp.subdir("images");
  for (const char* name : {"left02.jpg", "left03.jpg", "left04.jpg"}) {
    fs::copy_file(kImages + "/" + name, dir + "/" + name);
  }
  cv::imwrite(dir + "/other.png", board_image(4, 3));
  const RunResult run = run_app(tmp, {"--images", dir, "--pattern", "4x3", "--detector",
                                      "classic", "--threads", "1", "--output", tmp.file("c.json")});
  EXPECT_EQ(run.exit_code, 4) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: error: calibration failed (too few views)"));
  EXPECT_THAT(run.err, HasSubstr("calib_app: hint: 3 of 4 images hold no chessboard of 4 x 3 "
                                 "inner corners: check --pattern 4x3"));
  EXPECT_EQ(run.err.find("calib_app: hint:"), run.err.rfind("calib_app: hint:"));  // One hint.
  EXPECT_FALSE(fs::exists(tmp.file("c.json")));
  // From corner files (or with every image holding a board) the hint stays as it was.
  const std::string one = tmp.subdir("one");
  fs::copy_file(kData + "/left01.txt", one + "/left01.txt");
  const RunResult corners = run_app(tmp, {"--corners", one});
  EXPECT_EQ(corners.exit_code, 4);
  EXPECT_THAT(corners.err, HasSubstr("hint: add more views"));
  EXPECT_THAT(corners.err, Not(HasSubstr("--pattern")));
}

// A directory that holds no image (or corner) files but subdirectories that do says so,
// and names them.
TEST(CalibAppImages, ADirectoryOfSubdirectoriesNamesThem) {
  TempDir tmp;
  const std::string top = tmp.subdir("cameras");
  for (const char* cam : {"cam1", "cam0"}) {
    const std::string dir = tmp.subdir(std::string("cameras/") + cam);
    fs::copy_file(kImages + "/left01.jpg", dir + "/left01.jpg");
  }
  tmp.subdir("cameras/notes");  // Holds no image: not named.
  RunResult run = run_app(tmp, args_with({"--images", top}, kImageArgs));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err, "calib_app: error: " + top +
                         ": no image files (.jpg, .png, .bmp, .tif, .pgm, ...), but its "
                         "subdirectories cam0, cam1 do: pass one of them\n");

  const std::string corners = tmp.subdir("corners");
  fs::create_directory(corners + "/left");
  copy_data(corners + "/left");
  run = run_app(tmp, {"--corners", corners, "--quiet"});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err, "calib_app: error: " + corners +
                         ": no .txt or .csv corner files in the directory, but its subdirectory "
                         "left does: pass it\n");

  const std::string calibration = tmp.file("left.json");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", calibration}, kDataArgs)).exit_code, 0);
  run = run_app(tmp, {"undistort", "--calibration", calibration, "--images", top, "--out",
                      tmp.file("undistorted"), "--quiet"});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr(top + ": no image files (.jpg, .png, .bmp, .tif, .pgm, ...), but its "
                                       "subdirectories cam0, cam1 do: pass one of them\n"));
}

// --images also takes image files, or a quoted glob pattern that calib_app expands (as
// OpenCV's calibration sample takes 'left*.jpg'): the same calibration as a directory of
// the same images. A list keeps its order; a pattern's matches are in natural order.
TEST(CalibAppImages, ImageFilesAndAGlobPatternCalibrateAsADirectoryDoes) {
  TempDir tmp;
  const std::string dir = tmp.subdir("nine");
  std::vector<std::string> files;
  for (int i = 1; i <= 9; ++i) {
    const std::string name = "left0" + std::to_string(i) + ".jpg";
    fs::copy_file(kImages + "/" + name, dir + "/" + name);
    files.push_back(kImages + "/" + name);
  }
  const auto calibrate_from = [&](std::vector<std::string> images, const std::string& out) {
    std::vector<std::string> args = {"--images"};
    args.insert(args.end(), images.begin(), images.end());
    const RunResult run = run_app(tmp, args_with(args_with(args, {"--detector", "classic", "--output", out}),
                                                 kImageArgs));
    EXPECT_EQ(run.exit_code, 0) << run.err;
    Json j = Json::parse(read_text(out));
    j["solver"].erase("seconds");
    return j;
  };
  const Json from_dir = calibrate_from({dir}, tmp.file("dir.json"));
  EXPECT_EQ(from_dir["views"].size(), 8u);  // The classic board of left02.jpg fails the check.
  EXPECT_EQ(calibrate_from({kImages + "/left0*.jpg"}, tmp.file("glob.json")), from_dir);
  EXPECT_EQ(calibrate_from(files, tmp.file("files.json")), from_dir);
  const Json reordered =
      calibrate_from({kImages + "/left03.jpg", kImages + "/left01.jpg", kImages + "/left04.jpg"},
                     tmp.file("three.json"));
  ASSERT_EQ(reordered["views"].size(), 3u);
  EXPECT_EQ(reordered["views"][0]["name"], "left03.jpg");
  EXPECT_EQ(reordered["views"][1]["name"], "left01.jpg");

  // A pattern that matches nothing, a file that is not there, a directory among files.
  const std::pair<std::vector<std::string>, std::string> bad[] = {
      {{kImages + "/nothing*.jpg"}, kImages + "/nothing*.jpg: no file matches the pattern"},
      {{files[0], kImages + "/none.jpg"}, kImages + "/none.jpg: cannot read: No such file or directory"},
      {{files[0], dir}, dir + ": is a directory: give one directory alone, or image files"},
  };
  for (const auto& [images, message] : bad) {
    std::vector<std::string> args = {"--images"};
    args.insert(args.end(), images.begin(), images.end());
    const RunResult run = run_app(tmp, args_with(args_with(args, {"--output", tmp.file("bad.json")}), kImageArgs));
    EXPECT_EQ(run.exit_code, 3) << message << "\n" << run.err;
    EXPECT_THAT(run.err, HasSubstr("calib_app: error: " + message + "\n"));
    EXPECT_FALSE(fs::exists(tmp.file("bad.json")));
  }
}

TEST(CalibAppImages, NoReadableImageNoBoardOrMixedSizesExitThree) {
  TempDir tmp;
  const std::string unreadable = tmp.subdir("unreadable");
  write_text(unreadable + "/a.jpg", "junk");
  write_text(unreadable + "/b.png", "");
  const std::string boardless = tmp.subdir("boardless");
  cv::imwrite(boardless + "/a.png", blank_image());
  cv::imwrite(boardless + "/b.png", blank_image());
  // Two images of 320 x 240 and one of 640 x 480: the odd one is left01.jpg, skipped
  // (named in a warning), and the two others hold no board.
  const std::string mixed = tmp.subdir("mixed");
  fs::copy_file(kImages + "/left01.jpg", mixed + "/left01.jpg");
  cv::imwrite(mixed + "/small.png", blank_image(320, 240));
  cv::imwrite(mixed + "/small2.png", blank_image(320, 240));
  const std::string empty = tmp.subdir("empty");
  const std::pair<std::string, std::string> cases[] = {
      {unreadable, "none of the 2 image files can be read"},
      {boardless, "no image holds a complete chessboard"},
      {mixed, "warning: " + mixed + "/left01.jpg: the image is 640 x 480 pixels but 2 of the 3 "
              "readable images are 320 x 240"},
      {empty, "no image files"},
  };
  for (const auto& [dir, message] : cases) {
    const std::string out = tmp.file("c.json");
    const RunResult run = run_app(tmp, args_with({"--images", dir, "--detector", "classic",
                                                  "--output", out, "--save-corners",
                                                  tmp.file("saved"), "--report", tmp.file("report")},
                                                 kImageArgs));
    EXPECT_EQ(run.exit_code, 3) << dir << "\n" << run.err;
    EXPECT_THAT(run.err, HasSubstr("calib_app: error: ")) << dir;
    EXPECT_THAT(run.err, HasSubstr(message)) << dir;
    EXPECT_EQ(run.out, "") << dir;
    EXPECT_FALSE(fs::exists(out)) << dir;
    EXPECT_FALSE(fs::exists(tmp.file("saved"))) << dir;
    EXPECT_FALSE(fs::exists(tmp.file("report"))) << dir;
  }
  // --image-size that contradicts the images.
  const RunResult run = run_app(tmp, args_with({"--images", kImages, "--detector", "classic",
                                                "--image-size", "800x600"},
                                               kImageArgs));
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_THAT(run.err, HasSubstr("the images are 640 x 480 pixels but --image-size says 800 x 600"));
}

// Off a terminal (the tests' stderr is a file) the progress is one plain line per image;
// --quiet prints nothing at all.
TEST(CalibAppImages, ProgressIsPlainLinesOffATerminalAndNothingWhenQuiet) {
  TempDir tmp;
  const std::string dir = mixed_image_dir(tmp);
  const RunResult run = run_app(tmp, args_with({"--images", dir, "--detector", "classic"}, kImageArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* line : {"calib_app: detect 1/6 ", "calib_app: detect 6/6 ", "left01.jpg: board found\n",
                           "blank.png: no board\n"}) {
    EXPECT_THAT(run.err, HasSubstr(line));
  }
  EXPECT_THAT(run.err, Not(HasSubstr("\r")));
  const RunResult quiet =
      run_app(tmp, args_with({"--images", dir, "--detector", "classic", "--quiet"}, kImageArgs));
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.out, "");
  EXPECT_EQ(quiet.err, "");
}

// On a terminal the progress is one bar, redrawn in place ("\r") with the count and the
// ETA, and cleared before the messages after it; --quiet prints nothing there either.
TEST(CalibAppImages, ProgressIsABarOnATerminal) {
  TempDir tmp;
  const std::string dir = mixed_image_dir(tmp);
  const RunResult run = testing::run_program_on_terminal(
      kApp, args_with({"--images", dir, "--detector", "classic"}, kImageArgs), tmp.path().string());
  if (run.exit_code == testing::kNoTerminal) GTEST_SKIP() << "no pseudo-terminal (openpty failed)";
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The last redraw is always drawn: the full bar with 6/6.
  EXPECT_THAT(run.err, HasSubstr("\rdetect [##############################] 6/6  ETA 0s"));
  EXPECT_THAT(run.err, HasSubstr("\r" + std::string(78, ' ') + "\r"));  // Cleared.
  EXPECT_THAT(run.err, Not(HasSubstr("calib_app: detect ")));           // No plain lines.
  EXPECT_THAT(run.err, HasSubstr("blank.png"));  // Named as the image without a board.
  EXPECT_THAT(run.out, HasSubstr("fx"));         // The summary still goes to stdout.
  const RunResult quiet = testing::run_program_on_terminal(
      kApp, args_with({"--images", dir, "--detector", "classic", "--quiet"}, kImageArgs),
      tmp.path().string());
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.out, "");
  EXPECT_EQ(quiet.err, "");
}

bool is_png_file(const std::string& path) {
  const std::string bytes = read_text(path);
  return bytes.size() > 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

// Not blank: a picture with axes, dots and text has many pixels that differ from its
// background, and some spread of values.
void expect_not_blank(const std::string& path) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty()) << path;
  EXPECT_GE(image.cols, 200) << path;
  EXPECT_GE(image.rows, 200) << path;
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0], 10.0) << path;
  const int background = image.at<uchar>(image.rows - 1, image.cols - 1);
  cv::Mat difference;
  cv::absdiff(image, cv::Scalar(background), difference);
  EXPECT_GT(cv::countNonZero(difference > 30), int(image.total() / 50)) << path;
}

TEST(CalibAppReport, FilesArePngsNotBlankAndIndexRefersToEach) {
  TempDir tmp;
  const std::string report = tmp.file("report");
  const RunResult run = run_app(tmp, args_with({"--images", kImages, "--detector", "classic",
                                                "--report", report},
                                               kImageArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("Wrote the report " + report + "/index.html"));
  const std::string html = read_text(report + "/index.html");
  ASSERT_EQ(report_picture_names().size(), 8u);
  for (const std::string& name : report_picture_names()) {
    const std::string path = report + "/" + name;
    ASSERT_TRUE(fs::exists(path)) << name;
    EXPECT_TRUE(is_png_file(path)) << name;
    expect_not_blank(path);
    EXPECT_THAT(html, HasSubstr("<img src=\"" + name + "\"")) << name;
  }
  // The table: every parameter with its std dev, the RMS, the outliers, every view.
  for (const char* text : {"<table>", ">fx<", ">k3<", "&plusmn;", "held", "RMS reprojection error",
                           "outliers rejected", "left14.jpg", "<th>inliers</th>", "<th>outliers</th>"}) {
    EXPECT_THAT(html, HasSubstr(text));
  }
  // Self-contained: nothing fetched from elsewhere.
  EXPECT_THAT(html, Not(HasSubstr("http")));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
}

// From corner files there is no image for the worst view; a second report replaces the
// first as a whole, and nothing temporary stays beside it.
TEST(CalibAppReport, FromCornerFilesWithoutWorstViewAndReplacedAsAWhole) {
  TempDir tmp;
  const std::string report = tmp.file("report");
  fs::create_directories(report);
  write_text(report + "/stale.png", "from an older run");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--report", report}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_FALSE(fs::exists(report + "/stale.png"));
  EXPECT_FALSE(fs::exists(report + "/worst_view.png"));
  const std::string html = read_text(report + "/index.html");
  EXPECT_THAT(html, Not(HasSubstr("worst_view.png")));
  for (std::size_t i = 0; i + 1 < report_picture_names().size(); ++i) {
    const std::string path = report + "/" + report_picture_names()[i];
    EXPECT_TRUE(is_png_file(path)) << path;
    expect_not_blank(path);
  }
  for (const auto& entry : fs::directory_iterator(tmp.path())) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
  // Outliers are counted per view in the table (left02's misplaced corner, data/README.md).
  EXPECT_THAT(html, HasSubstr("left02.txt</td><td>54</td><td>"));
}

TEST(CalibAppReport, UncreatableReportDirExitsThreeBeforeAnyWork) {
  TempDir tmp;
  write_text(tmp.file("a_file"), "x");
  for (const std::string& report : {tmp.file("a_file"), tmp.file("a_file/report")}) {
    const std::string out = tmp.file("c.json");
    const RunResult run =
        run_app(tmp, args_with({"--corners", kData, "--report", report, "--output", out}, kDataArgs));
    EXPECT_EQ(run.exit_code, 3) << report;
    EXPECT_THAT(run.err, StartsWith("calib_app: error: " + report + ": ")) << report;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(run.out, "");
    EXPECT_FALSE(fs::exists(out));
  }
  EXPECT_EQ(read_text(tmp.file("a_file")), "x");
}

// Two sample images as PNG (lossless), so that the copies can be compared exactly with
// the library's undistort_image().
std::string png_image_dir(const TempDir& tmp) {
  const std::string dir = tmp.subdir("png");
  for (const char* stem : {"left01", "left12"}) {
    const cv::Mat image = cv::imread(kImages + "/" + stem + ".jpg", cv::IMREAD_COLOR);
    EXPECT_FALSE(image.empty()) << stem;
    cv::imwrite(dir + "/" + stem + ".png", image);
  }
  return dir;
}

// The camera files beside undistorted copies (undistorted_camera.json and .yaml) read
// back to exactly the intrinsics and size of `maps`, with zero distortion; nothing else
// (no temporary file) is left in `out` but images.
void expect_camera_files(const std::string& out, const UndistortMaps& maps) {
  ASSERT_TRUE(maps.ok()) << maps.message;
  for (const char* name : {"undistorted_camera.json", "undistorted_camera.yaml"}) {
    const CalibrationFile file = read_calibration(out + "/" + name);
    ASSERT_TRUE(file.ok()) << name << ": " << file.error->to_string();
    EXPECT_EQ(file.format, std::string(name).back() == 'n' ? ResultFormat::kJson : ResultFormat::kOpenCv);
    EXPECT_EQ(file.camera.model(), CameraModel::kPinholeRadtan) << name;
    const Intrinsics k = file.camera.intrinsics();
    EXPECT_EQ(k.fx, maps.intrinsics.fx) << name;
    EXPECT_EQ(k.fy, maps.intrinsics.fy) << name;
    EXPECT_EQ(k.cx, maps.intrinsics.cx) << name;
    EXPECT_EQ(k.cy, maps.intrinsics.cy) << name;
    EXPECT_EQ(k.skew, 0.0) << name;
    for (int i = kNumCommonParams; i < file.camera.num_params(); ++i) {
      EXPECT_EQ(file.camera.params()[i], 0.0) << name << " " << file.camera.param_name(i);
    }
    EXPECT_EQ(file.camera.image_width(), maps.size.width) << name;
    EXPECT_EQ(file.camera.image_height(), maps.size.height) << name;
  }
  const Json j = Json::parse(read_text(out + "/undistorted_camera.json"));
  EXPECT_EQ(j["model"], "pinhole-radtan");
  EXPECT_EQ(j["distortion"].size(), 5u);
  EXPECT_THAT(j["note"].get<std::string>(), HasSubstr("the camera of images undistorted from a"));
  const std::string yaml = read_text(out + "/undistorted_camera.yaml");
  EXPECT_THAT(yaml, StartsWith("%YAML:1.0"));
  EXPECT_THAT(yaml, HasSubstr("camera_matrix: !!opencv-matrix"));
  EXPECT_THAT(yaml, HasSubstr("distortion_coefficients: !!opencv-matrix"));
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
}

TEST(CalibAppUndistort, CopiesFromJsonAndYamlEqualTheLibrarys) {
  TempDir tmp;
  const std::string images = png_image_dir(tmp);
  for (const char* name : {"c.json", "c.yaml"}) {
    const RunResult run =
        run_app(tmp, args_with({"--corners", kData, "--output", tmp.file(name)}, kDataArgs));
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  const CalibrationFile camera = read_calibration(tmp.file("c.json"));
  ASSERT_TRUE(camera.ok());
  for (const char* name : {"c.json", "c.yaml"}) {
    for (const double alpha : {0.0, 1.0}) {
      const std::string out = tmp.file(std::string("out_") + name + std::to_string(int(alpha)));
      const RunResult run = run_app(tmp, {"undistort", "--calibration", tmp.file(name), "--images",
                                          images, "--out", out, "--alpha", std::to_string(alpha)});
      ASSERT_EQ(run.exit_code, 0) << run.err;
      EXPECT_THAT(run.out, HasSubstr("undistorted 2 of 2 images"));
      for (const char* stem : {"left01", "left12"}) {
        const cv::Mat source = cv::imread(images + "/" + stem + ".png", cv::IMREAD_UNCHANGED);
        const cv::Mat written = cv::imread(out + "/" + stem + ".png", cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(written.empty()) << out << " " << stem;
        UndistortOptions options;
        options.alpha = alpha;
        cv::Mat expected;
        ASSERT_TRUE(undistort_image(source, camera.camera, &expected, options));
        ASSERT_EQ(written.size(), expected.size());
        EXPECT_EQ(cv::norm(written, expected, cv::NORM_INF), 0.0) << name << " " << stem;
        // alpha 1 keeps every source pixel, so the corners of the copy lie outside the
        // source and are black; alpha 0 keeps only valid pixels.
        const cv::Vec3b corner = written.at<cv::Vec3b>(0, 0);
        if (alpha == 1.0) {
          EXPECT_EQ(corner, cv::Vec3b(0, 0, 0)) << stem;
        } else {
          EXPECT_NE(corner, cv::Vec3b(0, 0, 0)) << stem;
        }
      }
      UndistortOptions options;
      options.alpha = alpha;
      expect_camera_files(out, build_undistort_maps(camera.camera, cv::Size(640, 480), options));
    }
  }
}

// --images takes image files or a glob pattern as calibrate's --images does: the copies
// are those of the directory.
TEST(CalibAppUndistort, ImageFilesAndAGlobGiveTheCopiesOfTheDirectory) {
  TempDir tmp;
  const std::string images = png_image_dir(tmp);
  write_text(images + "/notes.txt", "not an image");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs))
                .exit_code,
            0);
  const auto undistort = [&](std::vector<std::string> images_args, const std::string& out) {
    std::vector<std::string> args = {"undistort", "--calibration", tmp.file("c.json"), "--images"};
    args.insert(args.end(), images_args.begin(), images_args.end());
    args.insert(args.end(), {"--out", out});
    return run_app(tmp, args);
  };
  const RunResult from_dir = undistort({images}, tmp.file("from_dir"));
  ASSERT_EQ(from_dir.exit_code, 0) << from_dir.err;
  const RunResult from_glob = undistort({images + "/*"}, tmp.file("from_glob"));
  ASSERT_EQ(from_glob.exit_code, 0) << from_glob.err;
  EXPECT_THAT(from_glob.out, HasSubstr("undistorted 2 of 2 images"));
  EXPECT_THAT(from_glob.err, HasSubstr("note: " + images + "/notes.txt: not an image file"));
  const RunResult from_files = undistort({images + "/left12.png"}, tmp.file("from_files"));
  ASSERT_EQ(from_files.exit_code, 0) << from_files.err;
  EXPECT_THAT(from_files.out, HasSubstr("undistorted 1 of 1 images"));
  for (const char* name : {"left01.png", "left12.png", "undistorted_camera.json"}) {
    const std::string expected = read_text(tmp.file("from_dir") + "/" + name);
    ASSERT_FALSE(expected.empty()) << name;
    EXPECT_EQ(read_text(tmp.file("from_glob") + "/" + name), expected) << name;
  }
  EXPECT_EQ(read_text(tmp.file("from_files") + "/left12.png"),
            read_text(tmp.file("from_dir") + "/left12.png"));
  EXPECT_FALSE(fs::exists(tmp.file("from_files") + "/left01.png"));

  // A pattern that matches nothing, a missing file, and two images of one name (their
  // copies would overwrite each other) exit 3 and write nothing.
  const std::string other = tmp.subdir("other");
  fs::copy_file(images + "/left01.png", other + "/left01.png");
  struct Case {
    std::vector<std::string> images;
    std::string message;
  };
  const Case cases[] = {
      {{images + "/*.bmp"}, images + "/*.bmp: no file matches the pattern"},
      {{images + "/left01.png", images + "/missing.png"}, images + "/missing.png: cannot read: "},
      {{images + "/left01.png", other}, other + ": is a directory"},
      {{images + "/left01.png", other + "/left01.png"}, "has the file name of " + images + "/left01.png"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string out = tmp.file("refused" + std::to_string(k++));
    const RunResult run = undistort(c.images, out);
    EXPECT_EQ(run.exit_code, 3) << c.message << "\n" << run.err;
    EXPECT_THAT(run.err, HasSubstr(c.message));
    EXPECT_THAT(run.err, Not(HasSubstr(":0:")));
    EXPECT_FALSE(fs::exists(out)) << c.message;
  }
}

TEST(CalibAppUndistort, InputErrorsExitThree) {
  TempDir tmp;
  const std::string images = png_image_dir(tmp);
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs)).exit_code, 0);
  const std::string unreadable = tmp.subdir("unreadable");
  write_text(unreadable + "/a.png", "junk");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--calibration", tmp.file("none.json"), "--images", images, "--out", tmp.file("u")},
       "none.json: cannot open"},
      {{"--calibration", tmp.file("c.json"), "--images", images, "--out", images},
       "is the input directory"},
      {{"--calibration", tmp.file("c.json"), "--images", unreadable, "--out", tmp.file("u")},
       "none of the 1 image files can be read"},
  };
  for (const auto& [args, message] : cases) {
    std::vector<std::string> full = {"undistort"};
    full.insert(full.end(), args.begin(), args.end());
    const RunResult run = run_app(tmp, full);
    EXPECT_EQ(run.exit_code, 3) << message << "\n" << run.err;
    EXPECT_THAT(run.err, HasSubstr(message));
  }
  // An image of another size than the calibration's is skipped with a warning.
  cv::imwrite(images + "/small.png", blank_image(320, 240));
  const RunResult run = run_app(tmp, {"undistort", "--calibration", tmp.file("c.json"), "--images",
                                      images, "--out", tmp.file("u2")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("small.png: the image is 320 x 240 pixels but the calibration is for 640 x 480"));
  EXPECT_FALSE(fs::exists(tmp.file("u2/small.png")));
  EXPECT_TRUE(fs::exists(tmp.file("u2/left01.png")));
}

TEST(CalibAppUndistort, SquarePixelsGiveFxEqualFy) {
  TempDir tmp;
  const std::string images = png_image_dir(tmp);
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs)).exit_code, 0);
  const CalibrationFile camera = read_calibration(tmp.file("c.json"));
  ASSERT_TRUE(camera.ok());
  for (const char* alpha : {"0", "1"}) {
    const std::string out = tmp.file(std::string("square") + alpha);
    const RunResult run = run_app(tmp, {"undistort", "--calibration", tmp.file("c.json"), "--images",
                                        images, "--out", out, "--alpha", alpha, "--square-pixels"});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr("alpha " + std::string(alpha) + ", square pixels) into"));
    UndistortOptions options;
    options.alpha = std::stod(alpha);
    options.square_pixels = true;
    const UndistortMaps maps = build_undistort_maps(camera.camera, cv::Size(640, 480), options);
    expect_camera_files(out, maps);
    const CalibrationFile written = read_calibration(out + "/undistorted_camera.json");
    ASSERT_TRUE(written.ok());
    EXPECT_EQ(written.camera.intrinsics().fx, written.camera.intrinsics().fy);  // exactly
    const cv::Mat source = cv::imread(images + "/left01.png", cv::IMREAD_UNCHANGED);
    cv::Mat expected;
    ASSERT_TRUE(undistort_image(source, camera.camera, &expected, options));
    EXPECT_EQ(cv::norm(cv::imread(out + "/left01.png", cv::IMREAD_UNCHANGED), expected, cv::NORM_INF), 0.0);
  }
  // Without the flag the calibration's own aspect ratio shows.
  const RunResult run = run_app(tmp, {"undistort", "--calibration", tmp.file("c.json"), "--images",
                                      images, "--out", tmp.file("plain")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CalibrationFile plain = read_calibration(tmp.file("plain/undistorted_camera.json"));
  ASSERT_TRUE(plain.ok());
  EXPECT_NE(plain.camera.intrinsics().fx, plain.camera.intrinsics().fy);
}

// A fisheye of about 200 degrees across (as in undistort_test), as a calibration file.
Camera wide_camera(CameraModel model) {
  CameraParams p(model_info(model).num_params);
  switch (model) {
    case CameraModel::kKb4:
      p << 300.0, 300.0, 641.3, 478.2, 0.0, 0.02, -0.005, 0.001, -0.0001;
      break;
    case CameraModel::kDoubleSphere:
      p << 350.0, 350.0, 639.5, 479.5, 0.0, 0.1, 0.6;
      break;
    default:
      p << 352.0, 349.0, 637.0, 481.0, 0.0, 0.6, 1.0;  // eucm
      break;
  }
  return Camera(model, p, 1280, 960);
}

// Two 1280 x 960 images with structure everywhere (PNG, lossless).
std::string wide_image_dir(const TempDir& tmp) {
  const std::string dir = tmp.subdir("wide");
  for (int i = 0; i < 2; ++i) {
    cv::Mat image(960, 1280, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
    cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5 + i);
    cv::imwrite(dir + "/view" + std::to_string(i) + ".png", image);
  }
  return dir;
}

TEST(CalibAppUndistort, FisheyeNeedsAFieldOfViewAndGetsIt) {
  TempDir tmp;
  const std::string images = wide_image_dir(tmp);
  for (const CameraModel model : {CameraModel::kKb4, CameraModel::kDoubleSphere, CameraModel::kEucm}) {
    const std::string name = model_info(model).name;
    CalibrationResult result;
    result.camera = wide_camera(model);
    const std::string calibration = tmp.file(name + ".json");
    ASSERT_TRUE(write_json(calibration, result).ok());

    // alpha (the default, or given) cannot show rays beyond 90 degrees: exit 3, nothing
    // written, and the message says what to do instead.
    for (const std::vector<std::string>& alpha : {std::vector<std::string>{},
                                                  std::vector<std::string>{"--alpha", "1"}}) {
      const std::string out = tmp.file(name + "_alpha");
      std::vector<std::string> args = {"undistort", "--calibration", calibration, "--images", images,
                                       "--out", out};
      args.insert(args.end(), alpha.begin(), alpha.end());
      const RunResult run = run_app(tmp, args);
      EXPECT_EQ(run.exit_code, 3) << name << "\n" << run.err;
      EXPECT_THAT(run.err, StartsWith("calib_app: error: " + images + ": cannot undistort: "
                                      "alpha cannot be used: "));
      EXPECT_THAT(run.err, HasSubstr("field of view instead (fov_deg, calib_app undistort --fov "
                                     "DEG) of less than 170 degrees\n"));
      EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
      EXPECT_EQ(run.out, "");
      EXPECT_FALSE(fs::exists(out)) << name;
    }

    // --fov 120: what the library renders, with its camera beside the copies.
    const std::string out = tmp.file(name + "_fov");
    const RunResult run = run_app(tmp, {"undistort", "--calibration", calibration, "--images", images,
                                        "--out", out, "--fov", "120", "--square-pixels"});
    ASSERT_EQ(run.exit_code, 0) << name << "\n" << run.err;
    EXPECT_THAT(run.out, HasSubstr("undistorted 2 of 2 images (1280 x 960 px, 120 degree field of "
                                   "view) into"));
    EXPECT_THAT(run.out, HasSubstr("(120.0 degrees across); valid pixels x 0..1279, y 0..959\n"));
    EXPECT_THAT(run.out, HasSubstr("Written with the camera of the copies: " + out +
                                   "/undistorted_camera.json " + out + "/undistorted_camera.yaml\n"));
    UndistortOptions options;
    options.fov_deg = 120.0;
    const CalibrationFile read_back = read_calibration(calibration);
    ASSERT_TRUE(read_back.ok());
    const UndistortMaps maps = build_undistort_maps(read_back.camera, cv::Size(1280, 960), options);
    expect_camera_files(out, maps);
    EXPECT_EQ(maps.intrinsics.fx, 640.0 / std::tan(60.0 * M_PI / 180.0));
    for (int i = 0; i < 2; ++i) {
      const std::string file = "/view" + std::to_string(i) + ".png";
      const cv::Mat source = cv::imread(images + file, cv::IMREAD_UNCHANGED);
      const cv::Mat written = cv::imread(out + file, cv::IMREAD_UNCHANGED);
      cv::Mat expected;
      ASSERT_TRUE(undistort_image(source, read_back.camera, &expected, options));
      ASSERT_EQ(written.size(), cv::Size(1280, 960));
      EXPECT_EQ(cv::norm(written, expected, cv::NORM_INF), 0.0) << name << file;
    }
  }
}

TEST(CalibAppUndistort, CameraFileThatCannotBeWrittenExitsThree) {
  TempDir tmp;
  const std::string images = png_image_dir(tmp);
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", tmp.file("c.json")}, kDataArgs)).exit_code, 0);
  // A directory where the JSON file should go: the rename over it fails.
  const std::string out = tmp.subdir("u");
  fs::create_directories(out + "/undistorted_camera.json/x");
  const RunResult run = run_app(tmp, {"undistort", "--calibration", tmp.file("c.json"), "--images",
                                      images, "--out", out});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: error: " + out + "/undistorted_camera.json: cannot "
                                 "write the camera of the undistorted images: cannot write: "));
  EXPECT_EQ(run.out, "");
  // The YAML is written all the same, and no temporary file is left behind.
  EXPECT_TRUE(read_calibration(out + "/undistorted_camera.yaml").ok());
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
}

}  // namespace
}  // namespace camcalib

namespace camcalib {
namespace {

// calib_app compare: a calibration against itself is 0 everywhere; the JSON and the map;
// every error path with its exit code.
TEST(CalibAppCompare, AgainstItselfIsZeroWithJsonAndMap) {
  TempDir tmp;
  const std::string a = tmp.file("a.json");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", a, "--quiet"}, kDataArgs)).exit_code, 0);
  const std::string out = tmp.file("diff.json");
  const std::string report = tmp.file("maps");
  const RunResult run = run_app(tmp, {"compare", a, a, "--output", out, "--report", report});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("median 0 px"));
  const Json j = Json::parse(read_text(out));
  EXPECT_LT(number(j["median_px"]), 1e-9);
  EXPECT_LT(number(j["max_px"]), 1e-9);
  ASSERT_EQ(j["comparisons"].size(), 1u);
  EXPECT_EQ(j["comparisons"][0]["columns"].get<int>(), 60);
  EXPECT_EQ(j["comparisons"][0]["rows"].get<int>(), 45);
  EXPECT_EQ(j["comparisons"][0]["values_px"].size(), 60u * 45u);
  EXPECT_TRUE(j["distance"].is_null());
  EXPECT_TRUE(is_png_file(report + "/difference_1.png"));

  // At a finite distance, and against a second, different calibration.
  const std::string b = tmp.file("b.json");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", b, "--quiet", "--distortion",
                                    "k1,k2"}, kDataArgs)).exit_code, 0);
  const RunResult two = run_app(tmp, {"compare", a, a, b, "--distance", "500", "--output", out});
  ASSERT_EQ(two.exit_code, 0) << two.err;
  const Json k = Json::parse(read_text(out));
  ASSERT_EQ(k["comparisons"].size(), 2u);
  EXPECT_EQ(number(k["distance"]), 500.0);
  // The fitted transform's translation is printed at a finite distance (none at infinity).
  EXPECT_THAT(two.out, HasSubstr("deg, translation "));
  EXPECT_THAT(two.out, HasSubstr(" board units (scales with --distance); fit within"));
  EXPECT_THAT(run.out, Not(HasSubstr("translation")));
  EXPECT_GT(number(k["comparisons"][1]["max_px"]), 0.01);
}

// Both camcalib JSON files carry "projection_uncertainty" at infinity: the fit is weighted
// by both (and says so); at another distance, or against a file without the grid (OpenCV
// YAML), it is the central one, with the reason. A malformed grid is unreadable (exit 3).
TEST(CalibAppCompare, WeightedByBothUncertaintiesWhenBothFilesCarryThem) {
  TempDir tmp;
  const std::string a = tmp.file("a.json"), b = tmp.file("b.json"), yaml = tmp.file("b.yaml");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", a, "--quiet"}, kDataArgs)).exit_code, 0);
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", b, "--quiet", "--distortion",
                                    "k1,k2"}, kDataArgs)).exit_code, 0);
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", yaml, "--quiet", "--distortion",
                                    "k1,k2"}, kDataArgs)).exit_code, 0);
  const std::string out = tmp.file("diff.json");
  const RunResult weighted = run_app(tmp, {"compare", a, b, yaml, "--output", out});
  ASSERT_EQ(weighted.exit_code, 0) << weighted.err;
  EXPECT_THAT(weighted.out, HasSubstr("b.json: median"));
  EXPECT_THAT(weighted.out, HasSubstr("fit weighted by both projection uncertainties"));
  EXPECT_THAT(weighted.out, HasSubstr("fit within 80 px of the centre (" + yaml +
                                      " has no projection uncertainty)"));
  const Json j = Json::parse(read_text(out));
  ASSERT_EQ(j["comparisons"].size(), 2u);
  EXPECT_EQ(j["comparisons"][0]["fit"], "uncertainties");
  EXPECT_TRUE(j["comparisons"][0]["focus_radius_px"].is_null());
  EXPECT_EQ(j["comparisons"][0]["fitted_points"].get<int>(), 60 * 45);
  EXPECT_EQ(j["comparisons"][1]["fit"], "central");
  EXPECT_EQ(number(j["comparisons"][1]["focus_radius_px"]), 80.0);
  // The same two models, weighted or not, differ (the weights decide the rotation).
  EXPECT_NE(number(j["comparisons"][0]["median_px"]), number(j["comparisons"][1]["median_px"]));
  // At a distance the files' grids (at infinity) do not hold: the central region.
  const RunResult near = run_app(tmp, {"compare", a, b, "--distance", "500"});
  ASSERT_EQ(near.exit_code, 0) << near.err;
  EXPECT_THAT(near.out, HasSubstr("fit within 80 px of the centre (" + a + "'s projection "
                                  "uncertainty is at infinity, not at distance 500)"));
  // A malformed grid: the file cannot be read, nothing is written.
  Json broken = Json::parse(read_text(b));
  broken["projection_uncertainty"]["values_px"] = Json::array({1.0, 2.0});
  const std::string bad = tmp.file("bad.json");
  std::ofstream(bad) << broken.dump(2);
  const std::string none = tmp.file("none.json");
  const RunResult unreadable = run_app(tmp, {"compare", a, bad, "--output", none});
  EXPECT_EQ(unreadable.exit_code, 3);
  EXPECT_THAT(unreadable.err, HasSubstr("\"projection_uncertainty\": \"values_px\" is not an array"));
  EXPECT_EQ(unreadable.out, "");
  EXPECT_FALSE(fs::exists(none));
}

TEST(CalibAppCompare, ErrorsExitWithTheirCodes) {
  TempDir tmp;
  const std::string a = tmp.file("a.json");
  ASSERT_EQ(run_app(tmp, args_with({"--corners", kData, "--output", a, "--quiet"}, kDataArgs)).exit_code, 0);
  EXPECT_EQ(run_app(tmp, {"compare", a}).exit_code, 2);  // one file
  EXPECT_EQ(run_app(tmp, {"compare", a, a, "--distance", "-1"}).exit_code, 2);
  for (const char* distance : {"0", "-5", "nan", "inf", "2m"}) {
    const RunResult bad_distance = run_app(tmp, {"compare", a, a, "--distance", distance});
    EXPECT_EQ(bad_distance.exit_code, 2) << distance;
    EXPECT_THAT(bad_distance.err, HasSubstr(std::string("--distance: must be a positive number, not ") +
                                            distance)) << distance;
    EXPECT_THAT(bad_distance.err, Not(HasSubstr("179769"))) << distance;
  }
  const RunResult missing = run_app(tmp, {"compare", a, tmp.file("none.json")});
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_THAT(missing.err, HasSubstr("calib_app: error: " + tmp.file("none.json")));
  // Another image size: the cameras cannot be compared.
  const std::string small = tmp.file("small.json");
  ASSERT_EQ(run_app(tmp, {"--corners", kData, "--square", "25", "--image-size", "800x600",
                          "--output", small, "--quiet"}).exit_code, 0);
  const RunResult sizes = run_app(tmp, {"compare", a, small});
  EXPECT_EQ(sizes.exit_code, 4);
  EXPECT_THAT(sizes.err, HasSubstr("image sizes differ"));
  // No image size.
  const std::string unsized = tmp.file("unsized.json");
  ASSERT_EQ(run_app(tmp, {"--corners", kData, "--square", "25", "--output", unsized, "--quiet"}).exit_code, 0);
  const RunResult none = run_app(tmp, {"compare", unsized, a});
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_THAT(none.err, HasSubstr("has no image size"));
}

}  // namespace
}  // namespace camcalib

namespace camcalib {
namespace {

// --model auto on OpenCV's sample: the table, a pinhole model, the JSON "model_selection".
TEST(CalibAppModelAuto, ChoosesAPinholeModelForTheSampleAndWritesTheTable) {
  TempDir tmp;
  const std::string out = tmp.file("auto.json");
  const RunResult run = run_app(tmp, args_with({"--corners", kData, "--model", "auto", "--output", out}, kDataArgs));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("Model selection (5-fold cross-validation"));
  EXPECT_THAT(run.out, HasSubstr("<- chosen"));
  const Json j = Json::parse(read_text(out));
  EXPECT_EQ(j["model"], "pinhole-radtan");
  ASSERT_EQ(j["model_selection"].size(), 8u);
  int chosen = 0;
  for (const Json& c : j["model_selection"]) {
    chosen += c["chosen"].get<bool>() ? 1 : 0;
    EXPECT_TRUE(c.contains("cv_rms_px"));
  }
  EXPECT_EQ(chosen, 1);
  EXPECT_EQ(run_app(tmp, args_with({"--corners", kData, "--model", "auto", "--distortion", "k1"}, kDataArgs)).exit_code, 2);
  // An unknown model's message lists auto with the models.
  const RunResult unknown = run_app(tmp, {"--corners", kData, "--model", "nonsense"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, AllOf(HasSubstr("'nonsense' is not a lens model"), HasSubstr("kb4"),
                                 HasSubstr("or auto")));
}

}  // namespace
}  // namespace camcalib
