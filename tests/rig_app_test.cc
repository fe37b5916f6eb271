// calib_app rig run as a program on OpenCV's stereo sample (data/left, data/right): the
// JSON, Kalibr, OpenCV and ROS files read back (nlohmann-json, cv::FileStorage), the
// summary, --fix-intrinsics; and every bad input: exit code, one-line message, nothing
// written.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/io/rectify.h"
#include "support/io_test_util.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
using testing::RunResult;
using testing::TempDir;
using Json = nlohmann::json;

const std::string kApp = CALIB_APP_PATH;
const std::string kLeft = std::string(CAMCALIB_SOURCE_DIR) + "/data/left";
const std::string kRight = std::string(CAMCALIB_SOURCE_DIR) + "/data/right";

RunResult run_app(const TempDir& tmp, std::vector<std::string> args) {
  return testing::run_program(kApp, args, tmp.path().string());
}

std::vector<std::string> stereo_args(const std::string& left, const std::string& right,
                                     std::vector<std::string> more) {
  std::vector<std::string> args = {"rig", "--corners", "left=" + left, "--corners", "right=" + right,
                                   "--square", "25", "--image-size", "640x480", "--threads", "1"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// Copies a corner directory, renaming each file by `rename` (empty: skip it).
void copy_dir(const std::string& from, const std::string& to,
              const std::function<std::string(const std::string&)>& rename) {
  fs::create_directories(to);
  for (const auto& entry : fs::directory_iterator(from)) {
    const std::string name = rename(entry.path().filename().string());
    if (!name.empty()) fs::copy_file(entry.path(), to + "/" + name);
  }
}

// The number in "left07.txt".
int number_of(const std::string& name) { return std::stoi(name.substr(name.find_first_of("0123456789"))); }

TEST(RigAppTest, StereoSampleJsonAndSummary) {
  TempDir tmp;
  const std::string out = tmp.file("rig.json");
  const RunResult r = run_app(tmp, stereo_args(kLeft, kRight, {"-o", out}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("calibrated 2 cameras from 13 frames"));
  EXPECT_THAT(r.out, HasSubstr("T_right_left:"));
  EXPECT_THAT(r.out, HasSubstr("baseline 83.1"));
  // The rotation's standard deviations are of a small rotation about the axes, not of rvec.
  EXPECT_THAT(r.out, HasSubstr("std dev of a small rotation about the camera's x y z (deg) "));
  EXPECT_THAT(r.out, HasSubstr("Worst frames:"));
  EXPECT_THAT(r.out, HasSubstr("calibrated 2 cameras from 13 frames: 1375 inliers of 1404 points"));
  // What looks wrong is said of the joint fit, per camera (the left camera's k2 and k3 are
  // poorly determined by these views), not of each camera calibrated alone.
  EXPECT_THAT(r.err, HasSubstr("calib_app: warning: camera left: parameters not determined by the data"));
  EXPECT_THAT(r.err, Not(HasSubstr("calibrated alone: parameters not determined")));
  const Json j = Json::parse(testing::read_text(out));
  ASSERT_EQ(j["cameras"].size(), 2u);
  EXPECT_EQ(j["reference"], "left");
  // The counts mean what each camera's mean: points = inliers + outliers, summed.
  EXPECT_EQ(j["points"].get<int>(), j["cameras"][0]["points"].get<int>() + j["cameras"][1]["points"].get<int>());
  EXPECT_EQ(j["inliers"].get<int>(), j["cameras"][0]["inliers"].get<int>() + j["cameras"][1]["inliers"].get<int>());
  EXPECT_EQ(j["points"].get<int>(), j["inliers"].get<int>() + j["outliers"].get<int>());
  EXPECT_GT(j["outliers"].get<int>(), 0);
  EXPECT_EQ(j["cameras"][0]["name"], "left");
  EXPECT_EQ(j["cameras"][1]["name"], "right");
  // Each camera in the single-camera layout.
  for (const char* key : {"model", "intrinsics", "distortion", "std_dev", "rms_px", "views"}) {
    EXPECT_TRUE(j["cameras"][1].contains(key)) << key;
  }
  const Json& pose = j["cameras"][1]["T_cam_ref"];
  EXPECT_NEAR(pose["tvec"][0].get<double>(), -83.19, 0.1);
  EXPECT_GT(pose["std_dev"]["translation"][0].get<double>(), 0.0);
  EXPECT_EQ(j["cameras"][0]["T_cam_ref"]["tvec"], Json::array({0.0, 0.0, 0.0}));
  EXPECT_EQ(j["frames"].size(), 13u);
  EXPECT_EQ(j["frames"][0]["cameras"], 2);
}

TEST(RigAppTest, Report) {
  TempDir tmp;
  const std::string report = tmp.file("report");
  const RunResult r = run_app(tmp, stereo_args(kLeft, kRight, {"--report", report}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* file : {"index.html", "rig.png", "visibility.png", "left/index.html", "right/index.html",
                           "right/residuals.png"}) {
    EXPECT_TRUE(fs::exists(report + "/" + file)) << file;
  }
  EXPECT_THAT(testing::read_text(report + "/index.html"), HasSubstr("<a href=\"right/index.html\">right</a>"));
  const cv::Mat visibility = cv::imread(report + "/visibility.png");
  EXPECT_FALSE(visibility.empty());
}

TEST(RigAppTest, OpenCvStereoYamlAndRosPair) {
  TempDir tmp;
  const std::string json = tmp.file("rig.json"), yaml = tmp.file("stereo.yaml"), ros = tmp.file("ros.yaml");
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", json, "-q"})).exit_code, 0);
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", yaml, "-q"})).exit_code, 0);
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", ros, "--format", "ros", "-q"})).exit_code, 0);
  const Json j = Json::parse(testing::read_text(json));
  cv::FileStorage fs(yaml, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat M1, D1, M2, D2, R, T, E, F, R1, R2, P1, P2, Q;
  for (auto [name, m] : std::vector<std::pair<const char*, cv::Mat*>>{
           {"M1", &M1}, {"D1", &D1}, {"M2", &M2}, {"D2", &D2}, {"R", &R}, {"T", &T}, {"E", &E},
           {"F", &F}, {"R1", &R1}, {"R2", &R2}, {"P1", &P1}, {"P2", &P2}, {"Q", &Q}}) {
    fs[name] >> *m;
    EXPECT_FALSE(m->empty()) << name;
  }
  EXPECT_EQ(M2.at<double>(0, 0), j["cameras"][1]["intrinsics"]["fx"].get<double>());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(T.at<double>(i), j["cameras"][1]["T_cam_ref"]["tvec"][i].get<double>());
  // E = [T]_x R.
  const cv::Mat Tx = (cv::Mat_<double>(3, 3) << 0, -T.at<double>(2), T.at<double>(1), T.at<double>(2), 0,
                      -T.at<double>(0), -T.at<double>(1), T.at<double>(0), 0);
  EXPECT_LT(cv::norm(E - Tx * R), 1e-9);
  // A horizontal pair with zero disparity: P2's Tx = -fx' * baseline, P1's 0.
  const double baseline = cv::norm(T);
  EXPECT_EQ(P1.at<double>(0, 3), 0.0);
  EXPECT_NEAR(P2.at<double>(0, 3), -P2.at<double>(0, 0) * baseline, 1e-9 * baseline * P2.at<double>(0, 0));
  EXPECT_EQ(P1.at<double>(0, 2), P2.at<double>(0, 2));
  // ROS: one camera_info per camera with the same rectification.
  const std::string ros_left = tmp.file("ros-left.yaml"), ros_right = tmp.file("ros-right.yaml");
  ASSERT_TRUE(fs::exists(ros_left) && fs::exists(ros_right));
  // ROS files have no YAML directive, which cv::FileStorage wants (read_calibration() adds
  // it the same way).
  const auto ros_storage = [](const std::string& path) {
    return cv::FileStorage("%YAML:1.0\n" + testing::read_text(path), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  };
  cv::FileStorage left = ros_storage(ros_left), right = ros_storage(ros_right);
  std::vector<double> P_left, P_right;
  left["projection_matrix"]["data"] >> P_left;
  right["projection_matrix"]["data"] >> P_right;
  ASSERT_EQ(P_right.size(), 12u);
  EXPECT_EQ(P_left[3], 0.0);
  EXPECT_LT(P_right[3], 0.0);
  EXPECT_NEAR(P_right[3], P2.at<double>(0, 3), 1e-12 * baseline * P2.at<double>(0, 0));
  EXPECT_EQ(static_cast<std::string>(right["distortion_model"]), "plumb_bob");
}

TEST(RigAppTest, KalibrCamchainReadsBack) {
  TempDir tmp;
  const std::string json = tmp.file("rig.json"), kalibr = tmp.file("camchain.yaml");
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"--distortion", "k1,k2,p1,p2", "-o", json, "-q"})).exit_code, 0);
  const RunResult r = run_app(tmp, stereo_args(kLeft, kRight, {"--distortion", "k1,k2,p1,p2", "-o", kalibr,
                                                               "--format", "kalibr", "-q"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(testing::read_text(json));
  cv::FileStorage fs(kalibr, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  for (const char* cam : {"cam0", "cam1"}) {
    EXPECT_EQ(static_cast<std::string>(fs[cam]["camera_model"]), "pinhole");
    EXPECT_EQ(static_cast<std::string>(fs[cam]["distortion_model"]), "radtan");
  }
  std::vector<double> intrinsics;
  fs["cam1"]["intrinsics"] >> intrinsics;
  ASSERT_EQ(intrinsics.size(), 4u);
  EXPECT_EQ(intrinsics[0], j["cameras"][1]["intrinsics"]["fx"].get<double>());
  std::vector<int> overlaps;
  fs["cam1"]["cam_overlaps"] >> overlaps;
  EXPECT_EQ(overlaps, std::vector<int>{0});
  // T_cn_cnm1: a 4 x 4 list of rows; its translation in metres of the board's unit.
  const cv::FileNode T = fs["cam1"]["T_cn_cnm1"];
  ASSERT_EQ(T.size(), 4u);
  for (int r = 0; r < 3; ++r) {
    std::vector<double> row;
    T[r] >> row;
    ASSERT_EQ(row.size(), 4u);
    EXPECT_EQ(row[3], j["cameras"][1]["T_cam_ref"]["tvec"][r].get<double>());
  }
  EXPECT_TRUE(fs["cam0"]["T_cn_cnm1"].empty());
}

TEST(RigAppTest, FixIntrinsicsHoldsTheGuesses) {
  TempDir tmp;
  const std::string left = tmp.file("left.json"), right = tmp.file("right.json"), rig = tmp.file("rig.json");
  ASSERT_EQ(run_app(tmp, {"--corners", kLeft, "--square", "25", "--image-size", "640x480", "--output", left, "-q"}).exit_code, 0);
  ASSERT_EQ(run_app(tmp, {"--corners", kRight, "--square", "25", "--image-size", "640x480", "--output", right, "-q"}).exit_code, 0);
  const RunResult r = run_app(tmp, stereo_args(kLeft, kRight, {"--fix-intrinsics", "--initial-guess", "left=" + left,
                                                               "--initial-guess", "right=" + right, "-o", rig}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("(held)"));
  const Json j = Json::parse(testing::read_text(rig));
  EXPECT_EQ(j["cameras"][1]["intrinsics"], Json::parse(testing::read_text(right))["intrinsics"]);
  EXPECT_EQ(j["cameras"][0]["intrinsics"], Json::parse(testing::read_text(left))["intrinsics"]);
  // Without a guess for every camera: a usage error.
  const RunResult missing = run_app(tmp, stereo_args(kLeft, kRight, {"--fix-intrinsics", "--initial-guess", "left=" + left}));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, StartsWith("calib_app: error: --fix-intrinsics"));
}

TEST(RigAppTest, FramesMatchedByNumberAndByOrder) {
  TempDir tmp;
  // right_7.txt = left07.txt; and by order, files named unlike the left ones.
  const std::string by_number = tmp.file("number"), by_order = tmp.file("order");
  copy_dir(kRight, by_number, [](const std::string& n) { return "cam_" + std::to_string(number_of(n)) + ".txt"; });
  copy_dir(kRight, by_order, [](const std::string& n) {
    return std::string(1, static_cast<char>('a' + number_of(n))) + ".txt";
  });
  const std::string a = tmp.file("a.json"), b = tmp.file("b.json"), c = tmp.file("c.json");
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", a, "-q"})).exit_code, 0);
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, by_number, {"-o", b, "-q"})).exit_code, 0);
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, by_order, {"--match", "order", "-o", c, "-q"})).exit_code, 0);
  const Json ja = Json::parse(testing::read_text(a)), jb = Json::parse(testing::read_text(b)),
             jc = Json::parse(testing::read_text(c));
  EXPECT_EQ(ja["cameras"][1]["T_cam_ref"], jb["cameras"][1]["T_cam_ref"]);
  EXPECT_EQ(ja["cameras"][1]["T_cam_ref"], jc["cameras"][1]["T_cam_ref"]);
}

// A bad input: the exit code, a one-line message starting as given, and no output file.
void expect_failure(const TempDir& tmp, const std::vector<std::string>& args, int code,
                    const std::string& message) {
  const std::string out = tmp.file("never.json");
  std::vector<std::string> with_output = args;
  with_output.insert(with_output.end(), {"-o", out});
  const RunResult r = run_app(tmp, with_output);
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_THAT(r.err, HasSubstr(message));
  // Warnings (calib_app: warning: ...) may come first; the error is one line, the last.
  EXPECT_THAT(r.err, StartsWith("calib_app: "));
  const size_t last = r.err.rfind('\n', r.err.size() - 2);
  EXPECT_THAT(r.err.substr(last == std::string::npos ? 0 : last + 1), StartsWith("calib_app: error: "));
  EXPECT_EQ(r.err.find(":0:"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(RigAppTest, NoFrameInCommon) {
  TempDir tmp;
  const std::string right = tmp.file("right");
  copy_dir(kRight, right, [](const std::string& n) { return "right" + std::to_string(50 + number_of(n)) + ".txt"; });
  expect_failure(tmp, stereo_args(kLeft, right, {}), 3,
                 "left: no frame in common with right (their files, e.g. left01.txt and right51.txt, "
                 "match by neither name nor number");
  // One line for the pair.
  const RunResult r = run_app(tmp, stereo_args(kLeft, right, {}));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// The same views given for two cameras (one directory twice, or patterns matching the same
// files) would be a rig of one camera with a zero baseline: a usage error, nothing written.
TEST(RigAppTest, TheSameViewsForTwoCamerasAreRefused) {
  TempDir tmp;
  expect_failure(tmp, stereo_args(kLeft, kLeft, {}), 2,
                 "the views of camera left and of camera right: each camera needs its own views (one "
                 "directory given for two cameras)");
  // The same directory through another path.
  expect_failure(tmp, stereo_args(kLeft, kLeft + "/../left", {}), 2, "each camera needs its own views");
  // Files shared through a link: found once the files are listed.
  const std::string linked = tmp.subdir("linked");
  for (const auto& entry : fs::directory_iterator(kLeft)) {
    fs::create_symlink(entry.path(), linked + "/" + entry.path().filename().string());
  }
  expect_failure(tmp, stereo_args(kLeft, linked, {}), 2, "a view of camera left and of camera right");
}

// The output's needs checked before the work: --format needs --output, and the stereo and
// Kalibr files the image sizes (from the images, --image-size or the guesses).
TEST(RigAppTest, FormatProblemsAreUsageErrorsBeforeTheSolve) {
  TempDir tmp;
  const RunResult no_output = run_app(tmp, {"rig", "--corners", "left=" + kLeft, "--corners", "right=" + kRight,
                                            "--square", "25", "--format", "opencv"});
  EXPECT_EQ(no_output.exit_code, 2);
  EXPECT_THAT(no_output.err, HasSubstr("--format opencv requires --output FILE"));
  expect_failure(tmp, {"rig", "--corners", "left=" + kLeft, "--corners", "right=" + kRight, "--square", "25",
                       "--format", "ros"},
                 2, "--format ros needs every camera's image size: give --image-size left=WxH");
  EXPECT_FALSE(fs::exists(tmp.file("never-left.yaml")));
  EXPECT_FALSE(fs::exists(tmp.file("never-right.yaml")));
}

// An OpenCV stereo file named .xml is XML (cv::FileStorage reads both); ROS camera_info
// files are .yaml whatever --output's extension.
TEST(RigAppTest, OpenCvXmlAndRosExtensions) {
  TempDir tmp;
  const std::string xml = tmp.file("rig.xml");
  const RunResult r = run_app(tmp, stereo_args(kLeft, kRight, {"-o", xml}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(testing::read_text(xml), StartsWith("<?xml"));
  cv::FileStorage fs(xml, cv::FileStorage::READ);
  cv::Mat T;
  fs["T"] >> T;
  ASSERT_EQ(T.rows, 3);
  EXPECT_NEAR(T.at<double>(0, 0), -83.19, 0.05);
  const std::string json = tmp.file("ros.json");
  const RunResult ros = run_app(tmp, stereo_args(kLeft, kRight, {"-o", json, "--format", "ros"}));
  ASSERT_EQ(ros.exit_code, 0) << ros.err;
  EXPECT_TRUE(fs::exists(tmp.file("ros-left.yaml")));
  EXPECT_TRUE(fs::exists(tmp.file("ros-right.yaml")));
  EXPECT_FALSE(fs::exists(tmp.file("ros-left.json")));
}

TEST(RigAppTest, DuplicateFrameNumbers) {
  TempDir tmp;
  const std::string right = tmp.file("right");
  copy_dir(kRight, right, [](const std::string& n) { return n; });
  fs::copy_file(kRight + "/right03.txt", right + "/right_3.txt");
  expect_failure(tmp, stereo_args(kLeft, right, {}), 3, "right_3.txt: frame number 3 is used by right03.txt too");
}

TEST(RigAppTest, CameraListedTwice) {
  TempDir tmp;
  expect_failure(tmp, {"rig", "--corners", "left=" + kLeft, "--corners", "left=" + kRight}, 2,
                 "camera left is listed twice");
}

TEST(RigAppTest, MismatchedPatterns) {
  TempDir tmp;
  // The right camera's files of a 9 x 4 board (its first four rows).
  const std::string right = tmp.subdir("right");
  for (const auto& entry : fs::directory_iterator(kRight)) {
    std::istringstream in(testing::read_text(entry.path().string()));
    std::string line, text = "4,9\n";
    std::getline(in, line);
    while (std::getline(in, line)) {
      if (line[0] - '0' < 4) text += line + "\n";
    }
    testing::write_text(right + "/" + entry.path().filename().string(), text);
  }
  expect_failure(tmp, stereo_args(kLeft, right, {}), 3, "the cameras must see one board");
}

TEST(RigAppTest, OneCamerasFileMalformed) {
  TempDir tmp;
  const std::string right = tmp.file("right");
  copy_dir(kRight, right, [](const std::string& n) { return n; });
  testing::write_text(right + "/right05.txt", "6,9\n0,0,1.0,nonsense\n");
  expect_failure(tmp, stereo_args(kLeft, right, {}), 3, "right05.txt:2:");
}

TEST(RigAppTest, MatchOrderNeedsEqualCounts) {
  TempDir tmp;
  const std::string right = tmp.file("right");
  copy_dir(kRight, right, [](const std::string& n) { return n == "right14.txt" ? std::string() : n; });
  expect_failure(tmp, stereo_args(kLeft, right, {"--match", "order"}), 3, "has 12 files and left has 13");
}

TEST(RigAppTest, DisconnectedCamerasFailWithExitFour) {
  TempDir tmp;
  // a, b share frames 1-6; c, d share frames 7-14; nothing links the pairs.
  const auto keep = [](bool first) {
    return [first](const std::string& n) { return (number_of(n) <= 6) == first ? n : std::string(); };
  };
  const std::string a = tmp.file("a"), b = tmp.file("b"), c = tmp.file("c"), d = tmp.file("d");
  copy_dir(kLeft, a, keep(true));
  copy_dir(kRight, b, keep(true));
  copy_dir(kLeft, c, keep(false));
  copy_dir(kRight, d, keep(false));
  expect_failure(tmp,
                 {"rig", "--corners", "a=" + a, "--corners", "b=" + b, "--corners", "c=" + c, "--corners",
                  "d=" + d, "--square", "25", "--image-size", "640x480"},
                 4, "cameras c and d share no used frame, directly or through other cameras, with a and b");
}

TEST(RigAppTest, StereoFormatsNeedTwoCameras) {
  TempDir tmp;
  expect_failure(tmp, {"rig", "--corners", "a=" + kLeft, "--corners", "b=" + kRight, "--corners", "c=" + kLeft,
                       "--format", "opencv"},
                 2, "--format opencv holds a stereo pair");
}

// A coefficient Kalibr cannot hold (radtan's k3, estimated by default) is a usage error
// before the solve, as for one camera, not an input error after it.
TEST(RigAppTest, KalibrWithK3IsAUsageErrorBeforeTheSolve) {
  TempDir tmp;
  expect_failure(tmp, {"rig", "--corners", "left=" + kLeft, "--corners", "right=" + kRight,
                       "--square", "25", "--image-size", "640x480", "--format", "kalibr"},
                 2, "--format kalibr: camera left: Kalibr's pinhole + radtan model has no k3");
}

// scripts/install_deps.sh: left*.jpg in opencv-samples/, right*.jpg in opencv-stereo/.
const std::string kLeftImages = std::string(CAMCALIB_SOURCE_DIR) + "/third_party/opencv-samples";
const std::string kRightImages = std::string(CAMCALIB_SOURCE_DIR) + "/third_party/opencv-stereo";

// The sample's left*.jpg or right*.jpg copied into a directory, turned 90 degrees clockwise when `turned` (the pair then one above the other).
std::string sample_images(const TempDir& tmp, const std::string& side, bool turned) {
  const std::string dir = tmp.subdir(side + (turned ? "_turned" : "_images"));
  for (const auto& entry : fs::directory_iterator(side == "left" ? kLeftImages : kRightImages)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(side, 0) != 0 || entry.path().extension() != ".jpg") continue;
    if (!turned) {
      fs::copy_file(entry.path(), dir + "/" + name);
      continue;
    }
    cv::Mat image = cv::imread(entry.path().string(), cv::IMREAD_UNCHANGED), out;
    cv::rotate(image, out, cv::ROTATE_90_CLOCKWISE);
    EXPECT_TRUE(cv::imwrite(dir + "/" + name, out));
  }
  return dir;
}

// From images with a --pattern smaller than the board: each camera's detection warns, as
// for one camera, naming the camera (each view would be another part of the board).
TEST(RigAppTest, APatternSmallerThanTheBoardIsWarnedAboutPerCamera) {
  TempDir tmp;
  const std::string left = sample_images(tmp, "left", false), right = sample_images(tmp, "right", false);
  const RunResult r = run_app(tmp, {"rig", "--images", "left=" + left, "--images", "right=" + right,
                                    "--pattern", "8x6", "--square", "25", "--threads", "1"});
  EXPECT_THAT(r.err, HasSubstr("calib_app: warning: camera left: "));
  EXPECT_THAT(r.err, HasSubstr("goes on past the 8 x 6 inner corners found"));
  const RunResult right_pattern = run_app(tmp, {"rig", "--images", "left=" + left, "--images", "right=" + right,
                                                "--pattern", "9x6", "--square", "25", "--threads", "1"});
  ASSERT_EQ(right_pattern.exit_code, 0) << right_pattern.err;
  EXPECT_THAT(right_pattern.err, Not(HasSubstr("goes on past")));
}

// NAME='PATTERN': a quoted glob, as one camera's --images takes; the same rig as from the
// directories. A pattern that matches nothing is an input error naming it, nothing written.
TEST(RigAppTest, ImagesMayBeGivenAsGlobPatterns) {
  TempDir tmp;
  const std::string left = sample_images(tmp, "left", false), right = sample_images(tmp, "right", false);
  const std::string from_dirs = tmp.file("dirs.json"), from_globs = tmp.file("globs.json");
  const RunResult dirs = run_app(tmp, {"rig", "--images", "left=" + left, "--images", "right=" + right,
                                       "--pattern", "9x6", "--square", "25", "--threads", "1",
                                       "--output", from_dirs});
  ASSERT_EQ(dirs.exit_code, 0) << dirs.err;
  const RunResult globs = run_app(tmp, {"rig", "--images", "left=" + kLeftImages + "/left*.jpg", "--images",
                                        "right=" + kRightImages + "/right*.jpg", "--pattern", "9x6",
                                        "--square", "25", "--threads", "1", "--output", from_globs});
  ASSERT_EQ(globs.exit_code, 0) << globs.err;
  const auto summary_line = [](const std::string& out, const std::string& start) {
    const size_t at = out.find(start);
    return at == std::string::npos ? std::string("(none)") : out.substr(at, out.find('\n', at) - at);
  };
  for (const char* start : {"    baseline", "RMS reprojection error", "    translation"}) {
    EXPECT_EQ(summary_line(globs.out, start), summary_line(dirs.out, start)) << start;
    EXPECT_NE(summary_line(globs.out, start), "(none)") << start;
  }
  const std::string none = tmp.file("none.json");
  const RunResult nothing = run_app(tmp, {"rig", "--images", "left=" + left + "/nothing*.jpg", "--images",
                                          "right=" + right, "--pattern", "9x6", "--output", none});
  EXPECT_EQ(nothing.exit_code, 3) << nothing.err;
  EXPECT_THAT(nothing.err, HasSubstr("nothing*.jpg: no file matches the pattern"));
  EXPECT_FALSE(fs::exists(none));
}

// Corner files turned as the images are: (u, v) of a W x H image -> (H - 1 - v, u).
std::string turned_corners(const TempDir& tmp, const std::string& from, const std::string& side) {
  const std::string dir = tmp.subdir(side + "_corners");
  for (const auto& entry : fs::directory_iterator(from)) {
    std::istringstream in(testing::read_text(entry.path().string()));
    std::string line, text;
    std::getline(in, line);
    text = line + "\n";
    while (std::getline(in, line)) {
      int row = 0, col = 0;
      double u = 0, v = 0;
      EXPECT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%lf", &row, &col, &u, &v), 4);
      text += std::to_string(row) + "," + std::to_string(col) + "," + testing::exact(479.0 - v) + "," +
              testing::exact(u) + "\n";
    }
    testing::write_text(dir + "/" + entry.path().filename().string(), text);
  }
  return dir;
}

// "RMS 0.1234 px" of the summary's rectification error line.
double rectification_rms(const std::string& out) {
  const size_t at = out.find("RMS ", out.find("Rectification error"));
  return at == std::string::npos ? 1e9 : std::stod(out.substr(at + 4));
}

TEST(RigAppTest, RectifiesTheStereoSampleBelowHalfAPixel) {
  TempDir tmp;
  const std::string rig = tmp.file("rig.json"), yaml = tmp.file("stereo.yaml");
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", rig, "-q"})).exit_code, 0);
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", yaml, "-q"})).exit_code, 0);
  const std::string left = sample_images(tmp, "left", false), right = sample_images(tmp, "right", false);
  for (const std::string& calibration : {rig, yaml}) {
    const std::string out = tmp.file("rectified");
    const RunResult r = run_app(tmp, {"rectify", "--calibration", calibration, "--images", "left=" + left,
                                      "--images", "right=" + right, "--out", out, "--pattern", "9x6"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("rectified 13 pairs"));
    EXPECT_THAT(r.out, HasSubstr("(horizontal rig)"));
    EXPECT_THAT(r.out, HasSubstr("vertical disparity of 702 corners in 13 pairs"));
    EXPECT_LT(rectification_rms(r.out), 0.5) << r.out;
    EXPECT_TRUE(fs::exists(out + "/left/left01.jpg"));
    EXPECT_TRUE(fs::exists(out + "/right/right14.jpg"));
    fs::remove_all(out);
  }
  // -q: the same copies, nothing on stdout.
  const std::string out = tmp.file("quiet");
  const RunResult q = run_app(tmp, {"rectify", "--calibration", rig, "--images", "left=" + left, "--images",
                                    "right=" + right, "--out", out, "-q"});
  ASSERT_EQ(q.exit_code, 0) << q.err;
  EXPECT_EQ(q.out, "");
  EXPECT_TRUE(fs::exists(out + "/right/right14.jpg"));
}

TEST(RigAppTest, RectifiesAVerticalRig) {
  TempDir tmp;
  const std::string rig = tmp.file("rig.json");
  const std::string top = turned_corners(tmp, kLeft, "left"), bottom = turned_corners(tmp, kRight, "right");
  const RunResult calibrated = run_app(tmp, {"rig", "--corners", "left=" + top, "--corners", "right=" + bottom,
                                             "--square", "25", "--image-size", "480x640", "-o", rig, "-q"});
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.err;
  const std::string left = sample_images(tmp, "left", true), right = sample_images(tmp, "right", true);
  const RunResult r = run_app(tmp, {"rectify", "--calibration", rig, "--images", "left=" + left, "--images",
                                    "right=" + right, "--out", tmp.file("out"), "--pattern", "6x9"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("(vertical rig)"));
  EXPECT_THAT(r.out, HasSubstr("horizontal disparity of"));
  EXPECT_LT(rectification_rms(r.out), 0.5) << r.out;
}

TEST(RigAppTest, RectifyBadInput) {
  TempDir tmp;
  const std::string rig = tmp.file("rig.json");
  ASSERT_EQ(run_app(tmp, stereo_args(kLeft, kRight, {"-o", rig, "-q"})).exit_code, 0);
  const std::string left = sample_images(tmp, "left", false), right = sample_images(tmp, "right", false);
  const std::string out = tmp.file("out");
  // The names of the rig's cameras, in order.
  RunResult r = run_app(tmp, {"rectify", "--calibration", rig, "--images", "right=" + right, "--images",
                              "left=" + left, "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, StartsWith("calib_app: error: " + rig + ": the rig's cameras are left and right"));
  // A calibration that is not a rig.
  testing::write_text(tmp.file("bad.json"), "{\"model\": \"kb4\"}");
  r = run_app(tmp, {"rectify", "--calibration", tmp.file("bad.json"), "--images", "left=" + left, "--images",
                    "right=" + right, "--out", out});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, StartsWith("calib_app: error: " + tmp.file("bad.json") + ": not a rig file"));
  // One camera only.
  r = run_app(tmp, {"rectify", "--calibration", rig, "--images", "left=" + left, "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace camcalib

namespace camcalib {
namespace {

// The rectified corners of a pair are compared by index only when they are the same board
// numbered the same way: equal counts, first-to-last directions agreeing; a pattern that
// looks the same turned 180 degrees is renumbered, any other is skipped.
TEST(RigAppTest, RectifiedCornersArePairedOnlyWhenNumberedAlike) {
  const std::vector<cv::Point2d> left = {{10, 20}, {20, 20}, {30, 20}, {10, 30}, {20, 30}, {30, 30}};
  std::vector<cv::Point2d> right = left;
  for (cv::Point2d& p : right) p.x -= 5.0;
  const std::vector<cv::Point2d> right_in_order = right;
  std::string problem;
  std::vector<cv::Point2d> r = right;
  EXPECT_TRUE(detail::pair_rectified_corners(left, &r, false, &problem));
  EXPECT_EQ(r, right_in_order);
  std::vector<cv::Point2d> reversed(right.rbegin(), right.rend());
  r = reversed;
  EXPECT_TRUE(detail::pair_rectified_corners(left, &r, true, &problem));
  EXPECT_EQ(r, right_in_order);
  r = reversed;
  EXPECT_FALSE(detail::pair_rectified_corners(left, &r, false, &problem));
  EXPECT_THAT(problem, ::testing::HasSubstr("opposite directions"));
  r = right;
  r.pop_back();
  EXPECT_FALSE(detail::pair_rectified_corners(left, &r, true, &problem));
  EXPECT_THAT(problem, ::testing::HasSubstr("6 and 5 corners"));
}

}  // namespace
}  // namespace camcalib
