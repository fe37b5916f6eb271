// ChArUco boards (camcalib/io/charuco.h) on rendered images with known truth: detection of
// whole and partial views, calibration from them, and calib_app --target charuco end to
// end (corner files in the point format read back to the same calibration).
//
// The scene: a 1024 x 768 pinhole-radtan camera (fx 600, k1 -0.28, k2 0.09, p1 p2 small)
// and OpenCV's ChArUco board of 11 x 8 squares (DICT_5X5_100, marker 0.75 of the square)
// rendered by tests/support/render.h with the board picture of draw_charuco_board() as
// texture. Eight whole-board views fill the middle of the image; eight partial views put
// the board's centre near the image corners and edges, where about half of it leaves the
// image. The distortion error of a fit is the largest |project_fit(ray) - pixel| over the
// true rays of a 33 x 25 grid of pixels covering the whole image, corners included.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/charuco.h"
#include "camcalib/io/detect.h"
#include "support/io_test_util.h"
#include "support/render.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kWidth = 1024, kHeight = 768;
constexpr int kPx = 48;  // Texels per square.

CharucoBoard board_spec() {
  CharucoBoard board;
  board.squares_x = 11;
  board.squares_y = 8;
  board.marker = 0.75;
  board.dictionary = "DICT_5X5_100";
  return board;
}

// The render's chessboard geometry for the ChArUco board: (squares - 1) inner corners,
// whose corner (r, c) is OpenCV's corner id r * (squares_x - 1) + c at board point
// (c + 1, r + 1) in OpenCV's coordinates.
testing::Chessboard render_geometry(const CharucoBoard& b) {
  testing::Chessboard g;
  g.cols = b.squares_x - 1;
  g.rows = b.squares_y - 1;
  g.square = 1.0;
  g.margin_squares = 1.0;
  return g;
}

cv::Mat texture_of(const CharucoBoard& b, const testing::RenderOptions& o) {
  const cv::Mat picture = draw_charuco_board(b, kPx, kPx);  // Margin: one square.
  cv::Mat texture;
  picture.convertTo(texture, CV_32FC1, (o.light - o.dark) / 255.0, o.dark);
  return texture;
}

Camera truth_camera() {
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kPinholeRadtan).num_params);
  p[kFx] = 600.0;
  p[kFy] = 599.0;
  p[kCx] = 0.5 * (kWidth - 1) + 3.0;
  p[kCy] = 0.5 * (kHeight - 1) - 2.0;
  p[kNumCommonParams + 0] = -0.28;
  p[kNumCommonParams + 1] = 0.09;
  p[kNumCommonParams + 2] = 0.0006;
  p[kNumCommonParams + 3] = -0.0004;
  return Camera(CameraModel::kPinholeRadtan, p, kWidth, kHeight);
}

// The pose putting the board's centre on the ray through `pixel` at `distance`, tilted.
SE3 pose_at(const Camera& camera, const testing::Chessboard& g, Eigen::Vector2d pixel,
            double distance, double tilt_x_deg, double tilt_y_deg) {
  Eigen::Vector3d ray;
  EXPECT_TRUE(camera.unproject(pixel, &ray));
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(tilt_x_deg * M_PI / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(tilt_y_deg * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(0.5 * (g.cols - 1), 0.5 * (g.rows - 1), 0.0);
  return SE3(R, distance * ray.normalized() / ray.normalized().z() - R * centre);
}

// The scene's 16 board poses: 8 whole boards about the image centre, then 8 with their
// centre near the image's corners and edges (about half of each board outside).
std::vector<SE3> scene_poses(const Camera& camera, const testing::Chessboard& g) {
  const double tilts[8][2] = {{25, 0}, {-25, 0}, {0, 25}, {0, -25}, {15, 15}, {-15, 15}, {15, -15}, {-15, -15}};
  const Eigen::Vector2d mid(0.5 * kWidth, 0.5 * kHeight);
  const Eigen::Vector2d offsets[8] = {{-60, -40}, {60, 40}, {-60, 40}, {60, -40}, {0, 0}, {30, -30}, {-30, 30}, {0, 50}};
  const Eigen::Vector2d near[8] = {{40, 40}, {kWidth - 40.0, 40}, {40, kHeight - 40.0},
                                   {kWidth - 40.0, kHeight - 40.0}, {0.5 * kWidth, 20},
                                   {0.5 * kWidth, kHeight - 20.0}, {20, 0.5 * kHeight},
                                   {kWidth - 20.0, 0.5 * kHeight}};
  std::vector<SE3> poses;
  for (int v = 0; v < 8; ++v) poses.push_back(pose_at(camera, g, mid + offsets[v], 13.0, tilts[v][0], tilts[v][1]));
  for (int v = 0; v < 8; ++v) poses.push_back(pose_at(camera, g, near[v], 11.0, tilts[v][0], tilts[v][1]));
  return poses;
}

// The board rendered as truth_camera() sees it (0.8 px blur).
struct CharucoRender {
  CharucoBoard board = board_spec();
  testing::Chessboard g = render_geometry(board);
  testing::RenderOptions o = [] {
    testing::RenderOptions options;
    options.px_per_square = kPx;
    options.blur_sigma_px = 0.8;
    return options;
  }();
  cv::Mat texture = texture_of(board, o);
  testing::ChessboardRenderer renderer{truth_camera(), o};
  cv::Mat render(const SE3& T_cam_board, int seed) const { return renderer.render(T_cam_board, g, seed, &texture).image; }
};

struct Scene {
  std::vector<cv::Mat> whole, partial;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene out;
    const CharucoRender r;
    const std::vector<SE3> poses = scene_poses(truth_camera(), r.g);
    for (int v = 0; v < 8; ++v) out.whole.push_back(r.render(poses[static_cast<size_t>(v)], 1 + v));
    for (int v = 0; v < 8; ++v) out.partial.push_back(r.render(poses[static_cast<size_t>(8 + v)], 100 + v));
    return out;
  }();
  return s;
}

std::vector<View> detect_all(const std::vector<cv::Mat>& images, const std::string& prefix,
                             std::vector<int>* counts = nullptr) {
  std::vector<View> views;
  for (std::size_t i = 0; i < images.size(); ++i) {
    DetectedCorners found;
    found.name = prefix + std::to_string(i);
    if (!detect_charuco(images[i], board_spec(), &found)) continue;
    if (counts != nullptr) counts->push_back(static_cast<int>(found.pixels.size()));
    views.push_back(to_view(found, 1.0));
  }
  return views;
}

double distortion_error(const Camera& fit, const Camera& truth) {
  double worst = 0.0;
  for (int i = 0; i <= 24; ++i) {
    for (int j = 0; j <= 32; ++j) {
      const Eigen::Vector2d pixel(j * (kWidth - 1) / 32.0, i * (kHeight - 1) / 24.0);
      Eigen::Vector3d ray;
      Eigen::Vector2d back;
      if (!truth.unproject(pixel, &ray) || !fit.project(ray, &back)) return 1e9;
      worst = std::max(worst, (back - pixel).norm());
    }
  }
  return worst;
}

TEST(charuco, DictionariesAndBoardChecks) {
  EXPECT_EQ(aruco_dictionary_id("DICT_5X5_100"), 5);  // cv::aruco::DICT_5X5_100
  EXPECT_FALSE(aruco_dictionary_id("DICT_5X5_101").has_value());
  EXPECT_FALSE(check_charuco_board(board_spec()).has_value());
  CharucoBoard b = board_spec();
  b.marker = 1.2;
  EXPECT_THAT(*check_charuco_board(b), HasSubstr("marker must be smaller"));
  b = board_spec();
  b.dictionary = "DICT_4X4_50";
  b.squares_x = 12;
  b.squares_y = 12;
  EXPECT_THAT(*check_charuco_board(b), HasSubstr("needs 72 markers but DICT_4X4_50 holds 50"));
}

// The printed boards are found whole by their own detectors.
TEST(charuco, DrawnBoardsAreDetected) {
  const cv::Mat charuco = draw_charuco_board(board_spec(), 60, 60);
  ASSERT_FALSE(charuco.empty());
  EXPECT_EQ(charuco.cols, 11 * 60 + 120);
  DetectedCorners found;
  ASSERT_TRUE(detect_charuco(charuco, board_spec(), &found));
  EXPECT_EQ(found.pixels.size(), 70u);
  EXPECT_EQ(found.rows, 0);
  const cv::Mat chess = draw_chessboard(cv::Size(9, 6), 50, 50);
  EXPECT_EQ(chess.cols, 10 * 50 + 100);
  DetectedCorners board;
  ASSERT_TRUE(detect_chessboard(chess, cv::Size(9, 6), &board));
  EXPECT_FALSE(check_detection(board).has_value());
}

// Whole views give all 70 corners; partial ones fewer, each at its true pixel; the
// partial views near the image corners reduce the distortion error of the fit.
TEST(charuco, PartialViewsNearTheImageCornersImproveTheDistortion) {
  const Camera truth = truth_camera();
  std::vector<int> whole_counts, partial_counts;
  const std::vector<View> whole = detect_all(scene().whole, "whole", &whole_counts);
  const std::vector<View> partial = detect_all(scene().partial, "partial", &partial_counts);
  ASSERT_EQ(whole.size(), 8u);
  for (int n : whole_counts) EXPECT_EQ(n, 70);
  ASSERT_GE(partial.size(), 6u);
  for (int n : partial_counts) {
    EXPECT_LT(n, 70);
    EXPECT_GE(n, 6);
  }
  CalibrationOptions options;
  options.image_width = kWidth;
  options.image_height = kHeight;
  options.num_threads = 1;
  const CalibrationResult only_whole = calibrate(whole, options);
  ASSERT_TRUE(only_whole.ok()) << only_whole.message;
  std::vector<View> both = whole;
  both.insert(both.end(), partial.begin(), partial.end());
  const CalibrationResult with_partial = calibrate(both, options);
  ASSERT_TRUE(with_partial.ok()) << with_partial.message;
  const double e_whole = distortion_error(only_whole.camera, truth);
  const double e_both = distortion_error(with_partial.camera, truth);
  std::printf("distortion error over the image: whole boards only %.3f px, with partial views %.3f px\n",
              e_whole, e_both);
  // Measured: 3.19 px from the whole boards only, 1.25 px with the partial views (the
  // largest error is at the extreme image corners, which no view reaches).
  EXPECT_LT(e_both, 0.5 * e_whole);
}

// calib_app --target charuco: detection, corner files in the point format, and the same
// calibration from them.
TEST(charuco, CalibAppCalibratesAndItsCornerFilesReadBack) {
  testing::TempDir tmp;
  const std::string images = tmp.subdir("images");
  for (std::size_t i = 0; i < scene().whole.size(); ++i) {
    cv::imwrite(images + "/whole" + std::to_string(i) + ".png", scene().whole[i]);
    cv::imwrite(images + "/partial" + std::to_string(i) + ".png", scene().partial[i]);
  }
  const std::string saved = tmp.file("saved");
  testing::RunResult run = testing::run_program(
      CALIB_APP_PATH,
      {"--images", images, "--target", "charuco", "--pattern", "11x8", "--square", "0.028",
       "--marker", "0.021", "--dictionary", "DICT_5X5_100", "--threads", "1", "--save-corners",
       saved, "--output", tmp.file("a.json")},
      tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("Detection: ChArUco board of 11 x 8 squares (DICT_5X5_100) in"));
  const std::string text = testing::read_text(saved + "/partial0.txt");
  EXPECT_EQ(text.rfind("# X Y u v\n", 0), 0u);
  run = testing::run_program(CALIB_APP_PATH,
                             {"--corners", saved, "--square", "0.028", "--image-size", "1024x768",
                              "--threads", "1", "--output", tmp.file("b.json")},
                             tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  nlohmann::json a = nlohmann::json::parse(testing::read_text(tmp.file("a.json")));
  nlohmann::json b = nlohmann::json::parse(testing::read_text(tmp.file("b.json")));
  for (nlohmann::json* j : {&a, &b}) {
    (*j)["solver"].erase("seconds");
    for (nlohmann::json& v : (*j)["views"]) v.erase("name");
  }
  EXPECT_EQ(a, b);

  // Bad flags: usage errors.
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--images", images, "--target", "charuco", "--pattern", "11x8"},
           {"--images", images, "--target", "charuco", "--pattern", "11x8", "--marker", "2"},
           {"--images", images, "--pattern", "9x6", "--marker", "0.5"},
           {"--images", images, "--target", "charuco", "--pattern", "11x8", "--marker", "0.5",
            "--dictionary", "DICT_NONE"}}) {
    EXPECT_EQ(testing::run_program(CALIB_APP_PATH, args, tmp.path().string()).exit_code, 2);
  }
}

// calib_app rig on ChArUco images: a stereo pair 3 board units apart (the right camera
// turned 4 degrees about y), the same 16 board poses (half of them partial views at the
// left image's edges, where the right camera sees less or none of the board). The
// baseline comes back within 4 standard deviations; usage errors for the flags that do not
// fit the target.
TEST(charuco, CalibAppRigCalibratesAStereoPairFromPartialViews) {
  testing::TempDir tmp;
  const CharucoRender r;
  const SE3 T_right_left(Eigen::Quaterniond(Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitY())),
                         Eigen::Vector3d(-3.0, 0.0, 0.0));
  const std::vector<SE3> poses = scene_poses(truth_camera(), r.g);
  const std::string left = tmp.subdir("left"), right = tmp.subdir("right");
  for (size_t v = 0; v < poses.size(); ++v) {
    const std::string name = "/frame" + std::to_string(v) + ".png";
    cv::imwrite(left + name, r.render(poses[v], 200 + static_cast<int>(v)));
    cv::imwrite(right + name, r.render(T_right_left * poses[v], 300 + static_cast<int>(v)));
  }
  const std::string out = tmp.file("rig.json");
  const std::vector<std::string> base = {"rig", "--images", "left=" + left, "--images", "right=" + right,
                                         "--pattern", "11x8", "--square", "1"};
  std::vector<std::string> args = base;
  for (const char* a : {"--target", "charuco", "--marker", "0.75", "--threads", "1", "--output"}) args.push_back(a);
  args.push_back(out);
  const testing::RunResult run = testing::run_program(CALIB_APP_PATH, args, tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json rig = nlohmann::json::parse(testing::read_text(out));
  ASSERT_EQ(rig["cameras"].size(), 2u);
  const nlohmann::json& pose = rig["cameras"][1]["T_cam_ref"];
  const Eigen::Vector3d t(pose["tvec"][0].get<double>(), pose["tvec"][1].get<double>(),
                          pose["tvec"][2].get<double>());
  const double sd = pose["std_dev"]["translation"][0].get<double>();
  EXPECT_GT(sd, 0.0);
  EXPECT_NEAR(t.x(), -3.0, std::max(4.0 * sd, 1e-3)) << run.out;
  EXPECT_LT(rig["rms_px"].get<double>(), 0.5);
  // Some frames are seen by the left camera only (partial views the right one misses or
  // sees too little of); they still count.
  EXPECT_THAT(run.out, HasSubstr("calibrated 2 cameras"));

  for (const std::vector<std::string>& extra : std::vector<std::vector<std::string>>{
           {"--target", "charuco"},                                   // no --marker
           {"--target", "charuco", "--marker", "0.75", "--detector", "sb"},
           {"--marker", "0.75"},                                      // chessboard
           {"--target", "circles"},
           {"--target", "charuco", "--marker", "2"}}) {                // marker > square
    std::vector<std::string> bad = base;
    bad.insert(bad.end(), extra.begin(), extra.end());
    const testing::RunResult r = testing::run_program(CALIB_APP_PATH, bad, tmp.path().string());
    EXPECT_EQ(r.exit_code, 2) << extra[0] << " " << r.err;
    EXPECT_THAT(r.err, HasSubstr("calib_app: error: "));
  }
}

// calib_app board: a PNG to print, at the stated dpi (its pHYs chunk), found whole by
// the detectors; bad flags are usage errors.
TEST(charuco, CalibAppBoardWritesPrintablePictures) {
  testing::TempDir tmp;
  const std::string charuco = tmp.file("charuco.png"), chess = tmp.file("chess.png");
  testing::RunResult run = testing::run_program(
      CALIB_APP_PATH,
      {"board", "--target", "charuco", "--pattern", "11x8", "--square", "28", "--marker", "21",
       "--dictionary", "DICT_5X5_100", "--dpi", "150", "--out", charuco},
      tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // 28 mm at 150 dpi: 165 px per square = 27.94 mm, the size printed; 13 x 10 squares with
  // the margins.
  EXPECT_THAT(run.out, HasSubstr("squares of 27.94 mm (165 px at 150 dpi; 28 mm asked for: "
                                 "calibrate with --square 27.94 --marker 20.955, or measure the "
                                 "print), 2145 x 1650 px"));
  const std::string bytes = testing::read_text(charuco);
  const std::size_t phys = bytes.find("pHYs");
  ASSERT_NE(phys, std::string::npos);
  const auto u32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(bytes[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 3]));
  };
  EXPECT_EQ(u32(phys + 4), 5906u);  // 150 dpi in pixels per metre.
  DetectedCorners found;
  CharucoBoard b = board_spec();
  ASSERT_TRUE(detect_charuco(cv::imread(charuco, cv::IMREAD_GRAYSCALE), b, &found));
  EXPECT_EQ(found.pixels.size(), 70u);

  run = testing::run_program(CALIB_APP_PATH, {"board", "--pattern", "9x6", "--out", chess},
                             tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The default 30 mm at 300 dpi: 354 px = 29.972 mm.
  // 9x6 inner corners: 10 x 7 squares and a square's margin: 12 x 9 squares of 29.972 mm.
  EXPECT_THAT(run.out, HasSubstr(" = 359.7 x 269.7 mm, fits on A3 (larger than A4); print at 100%"));
  EXPECT_THAT(run.out, HasSubstr("squares of 29.972 mm (354 px at 300 dpi; 30 mm asked for: "
                                 "calibrate with --square 29.972, or measure the print)"));
  DetectedCorners board;
  ASSERT_TRUE(detect_chessboard(cv::imread(chess, cv::IMREAD_GRAYSCALE), cv::Size(9, 6), &board));
  // A size that is a whole number of pixels is printed as asked.
  run = testing::run_program(CALIB_APP_PATH,
                             {"board", "--pattern", "9x6", "--square", "25.4", "--out", chess},
                             tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("squares of 25.4 mm (300 px at 300 dpi), "));
  const std::string bad = tmp.file("bad.png");
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"board", "--pattern", "9x6"},
           {"board", "--target", "charuco", "--pattern", "11x8", "--out", bad},
           {"board", "--pattern", "2x6", "--out", bad},
           {"board", "--pattern", "9x6", "--marker", "3", "--out", bad},
           {"board", "--pattern", "9x6", "--dpi", "10", "--square", "5", "--out", bad},
           {"board", "--pattern", "9x6", "--out", tmp.file("bad.jpg")}}) {
    run = testing::run_program(CALIB_APP_PATH, args, tmp.path().string());
    EXPECT_EQ(run.exit_code, 2) << run.err;
    // One line saying what is wrong, then where the options are; nothing written.
    EXPECT_THAT(run.err, ::testing::StartsWith("calib_app: error: ")) << run.err;
    EXPECT_THAT(run.err, ::testing::EndsWith("Run 'calib_app board --help' for the options.\n"))
        << run.err;
    EXPECT_FALSE(std::filesystem::exists(bad)) << args[2];
  }
}

}  // namespace
}  // namespace camcalib
