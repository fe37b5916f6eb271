// detect_bench: the chessboard detectors (auto, sb, classic) on rendered images with known
// corners, per resolution: boards found, time per image on one core, and the corners' RMS
// error, bias (the length of the mean error vector) and largest error against the truth.
//
//   detect_bench [--write DIR]   (DIR: the rendered images as PNG, DIR/WxH/viewN.png, and
//                                 the true corners as point files, for calib_app and
//                                 mrgingham on the same images)
//
// The camera: pinhole-radtan, fx = fy = 0.9 x width (58 degrees across), k1 = -0.25,
// k2 = 0.08, the principal point at the centre; a board of 9 x 6 inner corners filling
// about half the image width in 4 poses tilted by up to 25 degrees; rendered by
// tests/support/render.h (2 x 2 supersampling below 4 megapixels, none above; Gaussian
// blur of 1 px, noise of 2 grey levels). One OpenCV thread.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camcalib/camera.h"
#include "camcalib/io/detect.h"
#include "support/render.h"

namespace {

using namespace camcalib;

struct Stats {
  int found = 0;
  int tried = 0;
  double seconds = 0.0;
  double ssr = 0.0;
  int corners = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double worst = 0.0;
};

Camera make_camera(int width, int height) {
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kPinholeRadtan).num_params);
  p[kFx] = p[kFy] = 0.9 * width;
  p[kCx] = 0.5 * (width - 1);
  p[kCy] = 0.5 * (height - 1);
  p[kNumCommonParams + 0] = -0.25;
  p[kNumCommonParams + 1] = 0.08;
  return Camera(CameraModel::kPinholeRadtan, p, width, height);
}

std::vector<SE3> make_poses(const testing::Chessboard& board) {
  const Eigen::Vector3d centre(0.5 * (board.cols - 1), 0.5 * (board.rows - 1), 0.0);
  const double tilts[4][2] = {{20, 0}, {0, 25}, {-15, 15}, {10, -20}};
  const double offsets[4][2] = {{0.0, 0.0}, {1.0, -0.5}, {-1.0, 0.5}, {0.5, 1.0}};
  std::vector<SE3> poses;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(tilts[i][0] * M_PI / 180, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(tilts[i][1] * M_PI / 180, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector3d at(offsets[i][0], offsets[i][1], 17.0);
    poses.emplace_back(R, at - R * centre);
  }
  return poses;
}

}  // namespace

int main(int argc, char** argv) {
  std::string write_dir;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--write" && i + 1 < argc) write_dir = argv[++i];
  }
  cv::setNumThreads(1);
  const testing::Chessboard board;  // 9 x 6 inner corners, square 1
  const cv::Size pattern(board.cols, board.rows);
  const std::vector<SE3> poses = make_poses(board);
  const std::vector<cv::Size> sizes = {{640, 480}, {1920, 1440}, {4000, 3000}};
  const ChessboardDetector detectors[] = {ChessboardDetector::kAuto, ChessboardDetector::kClassic,
                                          ChessboardDetector::kSectorBased};
  std::printf("| resolution | detector | boards | s per image | RMS px | bias px | max px |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const cv::Size& size : sizes) {
    testing::RenderOptions render_options;
    render_options.supersample = size.area() > 4'000'000 ? 1 : 2;
    render_options.blur_sigma_px = 1.0;
    const Camera camera = make_camera(size.width, size.height);
    std::vector<testing::RenderedView> views;
    {
      const testing::ChessboardRenderer renderer(camera, render_options);
      for (std::size_t v = 0; v < poses.size(); ++v) {
        views.push_back(renderer.render(poses[v], board, static_cast<unsigned>(v + 1)));
        if (!views.back().all_corners_inside) std::fprintf(stderr, "view %zu not inside\n", v);
      }
    }
    if (!write_dir.empty()) {
      const std::string dir =
          write_dir + "/" + std::to_string(size.width) + "x" + std::to_string(size.height);
      std::filesystem::create_directories(dir + "/truth");
      for (std::size_t v = 0; v < views.size(); ++v) {
        cv::imwrite(dir + "/view" + std::to_string(v) + ".png", views[v].image);
        std::ofstream truth(dir + "/truth/view" + std::to_string(v) + ".txt");
        truth.precision(17);
        for (int r = 0; r < board.rows; ++r) {
          for (int c = 0; c < board.cols; ++c) {
            const Eigen::Vector2d& p = views[v].corners[r * board.cols + c];
            truth << c << " " << r << " " << p.x() << " " << p.y() << "\n";
          }
        }
      }
    }
    for (const ChessboardDetector detector : detectors) {
      DetectOptions options;
      options.detector = detector;
      Stats stats;
      for (const testing::RenderedView& view : views) {
        ++stats.tried;
        DetectedCorners found;
        const auto start = std::chrono::steady_clock::now();
        const bool ok = detect_chessboard(view.image, pattern, &found, options);
        stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!ok) continue;
        ++stats.found;
        std::vector<Eigen::Vector2d> aligned;
        testing::align_to_truth(found.pixels, view.corners, board.rows, board.cols, &aligned);
        for (std::size_t k = 0; k < aligned.size(); ++k) {
          const Eigen::Vector2d e = aligned[k] - view.corners[k];
          stats.ssr += e.squaredNorm();
          stats.sum += e;
          stats.worst = std::max(stats.worst, e.norm());
          ++stats.corners;
        }
      }
      const double n = std::max(1, stats.corners);
      std::printf("| %d x %d | %s | %d of %d | %.3f | %.4f | %.4f | %.3f |\n", size.width,
                  size.height, detector_name(detector), stats.found, stats.tried,
                  stats.seconds / stats.tried, std::sqrt(stats.ssr / n), (stats.sum / n).norm(),
                  stats.worst);
      std::fflush(stdout);
    }
  }
  return 0;
}
