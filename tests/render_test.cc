// The chessboard renderer (support/render.h): the image has the board where the camera
// sees it (square centres of the right colour), and OpenCV's detector finds its corners
// within 0.1 px RMS of the truth.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "camcalib/io/detect.h"
#include "support/render.h"

namespace camcalib {
namespace {

using testing::Chessboard;
using testing::RenderedView;

Camera pinhole(int width, int height) {
  Intrinsics K;
  K.fx = 800.0;
  K.fy = 798.0;
  K.cx = 0.5 * (width - 1) + 3.2;
  K.cy = 0.5 * (height - 1) - 2.7;
  return Camera(K, Distortion(), width, height);
}

// Board poses: the board centre straight ahead or off to a side, turned about the optical
// axis and tilted by up to 35 degrees; board z away from the camera (its front seen).
std::vector<SE3> poses(const Chessboard& board) {
  const Eigen::Vector3d centre(0.5 * (board.cols - 1) * board.square,
                               0.5 * (board.rows - 1) * board.square, 0.0);
  const double tilts[][3] = {{0.0, 0.0, 0.0},  {0.4, 0.0, 0.3},   {0.0, -0.5, -0.2},
                             {0.35, 0.45, 1.2}, {-0.6, 0.2, 2.0}, {0.1, -0.3, -1.0}};
  const double offsets[][3] = {{0.0, 0.0, 24.0}, {-5.0, 2.5, 22.0}, {6.0, -3.0, 26.0},
                               {3.0, 4.0, 28.0}, {-6.0, -3.0, 30.0}, {1.0, 1.0, 20.0}};
  std::vector<SE3> out;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Quaterniond q = so3_exp(Eigen::Vector3d(0, 0, tilts[i][2])) *
                                 so3_exp(Eigen::Vector3d(tilts[i][0], tilts[i][1], 0.0));
    const Eigen::Vector3d offset(offsets[i][0], offsets[i][1], offsets[i][2]);
    out.emplace_back(q, offset - q * centre);
  }
  return out;
}

// Square centres, projected, are dark or light as the texture says; the background far
// from the board is grey.
TEST(RenderTest, SquaresWhereTheCameraSeesThem) {
  const Camera camera = pinhole(800, 600);
  const Chessboard board;
  testing::RenderOptions options;
  const testing::ChessboardRenderer renderer(camera, options);
  for (const SE3& T : poses(board)) {
    const RenderedView view = renderer.render(T, board, 1);
    ASSERT_EQ(view.image.type(), CV_8UC1);
    ASSERT_EQ(view.image.cols, 800);
    ASSERT_EQ(view.image.rows, 600);
    EXPECT_TRUE(view.all_corners_inside);
    for (int b = -1; b < board.rows; ++b) {
      for (int a = -1; a < board.cols; ++a) {
        Eigen::Vector2d pixel;
        ASSERT_TRUE(camera.project(T * Eigen::Vector3d(a + 0.5, b + 0.5, 0.0), &pixel));
        const int u = static_cast<int>(std::lround(pixel.x()));
        const int v = static_cast<int>(std::lround(pixel.y()));
        if (u < 0 || v < 0 || u >= 800 || v >= 600) continue;
        const double value = view.image.at<unsigned char>(v, u);
        const bool dark = ((a + 1) + (b + 1)) % 2 == 0;  // square (0, 0) is dark
        EXPECT_NEAR(value, dark ? options.dark : options.light, 10.0)
            << "square " << a << ", " << b << " at " << u << ", " << v;
      }
    }
  }
  // A pose with the board behind the camera: nothing but background and noise.
  const SE3 behind(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-4.0, -2.5, -10.0));
  const RenderedView empty = renderer.render(behind, board, 2);
  cv::Scalar mean, sd;
  cv::meanStdDev(empty.image, mean, sd);
  EXPECT_NEAR(mean[0], options.background, 0.1);
  EXPECT_NEAR(sd[0], options.noise_sigma, 0.2);
  EXPECT_FALSE(empty.all_corners_inside);
}

// Detects every view with `detector` and returns the corners' RMS distance from the truth
// (pixels per corner), after checking that the detector found each board, in the truth's
// numbering (detect.h's orientation normalisation agrees with the texture), and each view
// within 0.1 px RMS.
double detection_rms(ChessboardDetector detector, int num_views) {
  const Camera camera = pinhole(800, 600);
  const Chessboard board;
  const testing::ChessboardRenderer renderer(camera);
  double worst = 0.0, ssr = 0.0, detect_s = 0.0;
  int count = 0;
  std::vector<SE3> all = poses(board);
  all.resize(static_cast<size_t>(num_views));
  for (const SE3& T : all) {
    const RenderedView view = renderer.render(T, board, static_cast<unsigned>(count + 1));
    DetectOptions options;
    options.detector = detector;
    DetectedCorners found;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_TRUE(detect_chessboard(view.image, cv::Size(board.cols, board.rows), &found, options))
        << "view " << count;
    detect_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<Eigen::Vector2d> aligned;
    const double rms = testing::align_to_truth(found.pixels, view.corners, board.rows,
                                               board.cols, &aligned);
    EXPECT_LT(rms, 0.1) << "view " << count;
    EXPECT_EQ(aligned, found.pixels) << "view " << count << ": numbered differently";
    // The board is exactly the pattern: nothing past it (detect.h, larger_board_pattern).
    EXPECT_FALSE(larger_board_pattern(view.image, found).has_value()) << "view " << count;
    for (size_t i = 0; i < aligned.size(); ++i) {
      ssr += (aligned[i] - view.corners[i]).squaredNorm();
    }
    worst = std::max(worst, rms);
    ++count;
  }
  const double rms = std::sqrt(ssr / (count * board.rows * board.cols));
  std::printf("pinhole 800 x 600, %s detector, %d views: corners %.3f px RMS from the truth "
              "(worst view %.3f), %.0f ms per view\n",
              detector_name(detector), count, rms, worst, 1e3 * detect_s / count);
  return rms;
}

// cv::findChessboardCornersSB with CALIB_CB_ACCURACY takes about a second per image here:
// four views.
TEST(RenderTest, SectorBasedDetectorFindsTheTrueCorners) {
  EXPECT_LT(detection_rms(ChessboardDetector::kSectorBased, 4), 0.1);
}

TEST(RenderTest, ClassicDetectorFindsTheTrueCorners) {
  EXPECT_LT(detection_rms(ChessboardDetector::kClassic, 6), 0.1);
}

}  // namespace
}  // namespace camcalib
