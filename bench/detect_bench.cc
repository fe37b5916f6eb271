// detect_bench: the chessboard detectors (auto, sb, classic) on rendered images with known
// corners, per resolution: boards found, time per image on one core, and the corners' RMS
// error, bias (the length of the mean error vector) and largest error against the truth.
//
//   detect_bench [--sb-12mp] [--sweep-window] [--blur PX] [--write DIR] [--mrgingham] [--circles]
//                                (--sweep-window: the auto detector with refinement
//                                 windows of 0.1 to 0.4 of the corner spacing;
//                                 --sb-12mp: also the sector-based detector at 12
//                                 megapixels, minutes; DIR: the rendered images as PNG, DIR/WxH/viewN.png, and
//                                 the true corners as point files, for calib_app and
//                                 mrgingham on the same images;
//                                 --mrgingham: a board of 10 x 10 inner corners, which
//                                 mrgingham needs, and mrgingham (Debian's mrgingham,
//                                 on PATH) run on the PNGs beside the other detectors;
//                                 --circles: circle grids instead, run_circles() below)
//
// The camera: pinhole-radtan, fx = fy = 0.9 x width (58 degrees across), k1 = -0.25,
// k2 = 0.08, the principal point at the centre; a board of 9 x 6 inner corners filling
// about half the image width in 4 poses tilted by up to 25 degrees; rendered by
// tests/support/render.h (2 x 2 supersampling below 4 megapixels, none above; Gaussian
// blur of 1 px, noise of 2 grey levels). One OpenCV thread.
//
// mrgingham reads its images from files: its time is that of one `mrgingham --jobs 1
// --gridn 10` process over the 4 PNGs of a resolution (wall clock, divided by 4), so it
// includes starting the process and decoding the PNGs, which the other detectors' times do
// not; the "decode" row gives cv::imread's time per PNG for comparison. Its corners are in
// mrcal's convention (the centre of the top-left pixel at (0, 0), as OpenCV's and
// camcalib's) and come in its own order, renumbered to the truth's as for the others.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camcalib/camera.h"
#include "camcalib/io/circles.h"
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

void add(Stats* stats, const std::vector<Eigen::Vector2d>& detected,
         const testing::RenderedView& view, const testing::Chessboard& board) {
  ++stats->found;
  std::vector<Eigen::Vector2d> aligned;
  testing::align_to_truth(detected, view.corners, board.rows, board.cols, &aligned);
  for (std::size_t k = 0; k < aligned.size(); ++k) {
    const Eigen::Vector2d e = aligned[k] - view.corners[k];
    stats->ssr += e.squaredNorm();
    stats->sum += e;
    stats->worst = std::max(stats->worst, e.norm());
    ++stats->corners;
  }
}

// `extra`: more columns, already formatted ("| 0.0123 ").
void print_row(cv::Size size, const std::string& name, const Stats& stats,
               const std::string& extra = "") {
  const double n = std::max(1, stats.corners);
  std::printf("| %d x %d | %s | %d of %d | %.3f | %.4f | %.4f | %.3f %s|\n", size.width,
              size.height, name.c_str(), stats.found, stats.tried,
              stats.seconds / std::max(1, stats.tried), std::sqrt(stats.ssr / n),
              (stats.sum / n).norm(), stats.worst, extra.c_str());
  std::fflush(stdout);
}

// Runs `mrgingham --jobs 1 --gridn N` on `files` and reads its corners: one list per file
// (empty where it found no board), in its order. False when it cannot be run.
bool run_mrgingham(const std::vector<std::string>& files, int gridn,
                   std::vector<std::vector<Eigen::Vector2d>>* corners, double* seconds,
                   std::map<int, int>* levels) {
  std::string command = "mrgingham --jobs 1 --gridn " + std::to_string(gridn);
  for (const std::string& f : files) command += " '" + f + "'";
  const auto start = std::chrono::steady_clock::now();
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return false;
  std::map<std::string, std::vector<Eigen::Vector2d>> by_file;
  char line[4096];
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    if (line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name, x, y;
    int level = -1;
    if (!(fields >> name >> x >> y) || x == "-") continue;
    by_file[name].emplace_back(std::stod(x), std::stod(y));
    if (fields >> level) ++(*levels)[level];
  }
  const int status = ::pclose(pipe);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (status != 0) return false;
  corners->clear();
  for (const std::string& f : files) corners->push_back(by_file[f]);
  return true;
}

// --circles: OpenCV's asymmetric grid of 4 x 11 circles and a symmetric one of 7 x 5
// (drawn by draw_circle_grid(), radius 0.2 spacings, as the texture of the renderer), in
// the chessboard's 4 poses at each resolution; detect_circle_grid() and check_detection()
// against the projections of the circles' centres.
int run_circles(const std::vector<cv::Size>& sizes) {
  std::printf("| resolution | grid | grids | s per image | RMS px | bias px | max px | corrected RMS px | corrected max px |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const cv::Size& size : sizes) {
    testing::RenderOptions render_options;
    render_options.supersample = size.area() > 4'000'000 ? 1 : 2;
    render_options.blur_sigma_px = 1.0;
    render_options.px_per_square = 128;
    const Camera camera = make_camera(size.width, size.height);
    const testing::ChessboardRenderer renderer(camera, render_options);
    for (const bool asymmetric : {true, false}) {
      CircleGrid grid;
      grid.asymmetric = asymmetric;
      grid.cols = asymmetric ? 4 : 7;
      grid.rows = asymmetric ? 11 : 5;
      // The render geometry whose texture is the circle picture (tests/circles_test.cc):
      // one "corner" per spacing over the circles' extent, margin 0.5 spacings.
      testing::Chessboard geometry;
      geometry.cols = (asymmetric ? 2 * (grid.cols - 1) + 1 : grid.cols - 1) + 1;
      geometry.rows = grid.rows;
      geometry.margin_squares = 0.5;
      const int n = render_options.px_per_square;
      const cv::Mat picture = draw_circle_grid(grid, n, static_cast<int>(1.5 * n));
      cv::Mat texture;
      picture.convertTo(texture, CV_32FC1, (render_options.light - render_options.dark) / 255.0,
                        render_options.dark);
      Stats stats;
      // The centres less their centroid offsets at the true camera and pose: what
      // calibrate_circle_grid() converges to, with the detector's own error left.
      double corrected_ssr = 0.0, corrected_worst = 0.0;
      bool warm = false;
      for (const SE3& T : make_poses(geometry)) {
        const cv::Mat image = renderer.render(T, geometry, 1, &texture).image;
        if (!warm) {  // OpenCV's first call allocates
          DetectedCorners ignored;
          detect_circle_grid(image, grid, &ignored);
          warm = true;
        }
        ++stats.tried;
        DetectedCorners found;
        const auto start = std::chrono::steady_clock::now();
        const bool ok = detect_circle_grid(image, grid, &found) && !check_detection(found);
        stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!ok) continue;
        ++stats.found;
        // The truth in grid order; a symmetric grid may come back turned by 180 degrees.
        std::vector<Eigen::Vector2d> truth;
        for (int r = 0; r < grid.rows; ++r) {
          for (int k = 0; k < grid.cols; ++k) {
            const Eigen::Vector2d b = circle_grid_point(grid, r, k);
            Eigen::Vector2d pixel;
            camera.project(T * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel);
            truth.push_back(pixel);
          }
        }
        std::vector<Eigen::Vector2d> pixels = found.pixels;
        const std::vector<Eigen::Vector2d> turned(pixels.rbegin(), pixels.rend());
        double d = 0.0, d_turned = 0.0;
        for (std::size_t k = 0; k < pixels.size(); ++k) {
          d += (pixels[k] - truth[k]).squaredNorm();
          d_turned += (turned[k] - truth[k]).squaredNorm();
        }
        if (!asymmetric && d_turned < d) pixels = turned;
        for (std::size_t k = 0; k < pixels.size(); ++k) {
          const Eigen::Vector2d e = pixels[k] - truth[k];
          stats.ssr += e.squaredNorm();
          stats.sum += e;
          stats.worst = std::max(stats.worst, e.norm());
          ++stats.corners;
          const int r = static_cast<int>(k) / grid.cols, col = static_cast<int>(k) % grid.cols;
          Eigen::Vector2d offset = Eigen::Vector2d::Zero();
          circle_centroid_offset(camera, T, circle_grid_point(grid, r, col), grid.radius, &offset);
          const double c = (e - offset).norm();
          corrected_ssr += c * c;
          corrected_worst = std::max(corrected_worst, c);
        }
      }
      char extra[64];
      std::snprintf(extra, sizeof extra, "| %.4f | %.3f ",
                    std::sqrt(corrected_ssr / std::max(1, stats.corners)), corrected_worst);
      print_row(size, std::string(circle_grid_name(grid)) + " " + std::to_string(grid.cols) + "x" +
                          std::to_string(grid.rows), stats, extra);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string write_dir;
  bool full_sb = false;
  bool mrgingham = false;
  bool circles = false;
  bool temporary_dir = false;  // write_dir made here for mrgingham, removed at the end
  std::vector<double> fractions = {DetectOptions().refine_window_fraction};  // The default.
  double blur_px = 1.0;  // --blur PX: the renderer's Gaussian blur (sigma, px).
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--blur" && i + 1 < argc) blur_px = std::atof(argv[++i]);
    if (std::string(argv[i]) == "--write" && i + 1 < argc) write_dir = argv[++i];
    if (std::string(argv[i]) == "--sb-12mp") full_sb = true;
    if (std::string(argv[i]) == "--sweep-window") fractions = {0.1, 0.2, 0.3, 0.4};
    if (std::string(argv[i]) == "--mrgingham") mrgingham = true;
    if (std::string(argv[i]) == "--circles") circles = true;
  }
  cv::setNumThreads(1);
  if (circles) return run_circles({{640, 480}, {1920, 1440}, {4000, 3000}});
  testing::Chessboard board;  // 9 x 6 inner corners, square 1
  if (mrgingham) {
    // mrgingham finds square boards only (--gridn, 10 by default).
    board.rows = board.cols = 10;
    if (write_dir.empty()) {
      char dir[] = "/tmp/detect_bench_XXXXXX";
      if (::mkdtemp(dir) == nullptr) {
        std::fprintf(stderr, "detect_bench: cannot create a temporary directory\n");
        return 1;
      }
      write_dir = dir;
      temporary_dir = true;
    }
  }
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
    render_options.blur_sigma_px = blur_px;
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
    for (const double fraction : fractions)
    for (const ChessboardDetector detector : detectors) {
      if (fraction != fractions.back() && detector != ChessboardDetector::kAuto) continue;
      DetectOptions options;
      options.detector = detector;
      options.refine_window_fraction = fraction;
      if (detector == ChessboardDetector::kSectorBased && size.area() > 4'000'000 && !full_sb) {
        std::printf("| %d x %d | sb | (--sb-12mp: about 40 s per image) | | | | |\n", size.width, size.height);
        continue;
      }
      {  // Warm-up: OpenCV's first call allocates.
        DetectedCorners warm;
        detect_chessboard(views[0].image, pattern, &warm, options);
      }
      Stats stats;
      for (const testing::RenderedView& view : views) {
        ++stats.tried;
        DetectedCorners found;
        const auto start = std::chrono::steady_clock::now();
        const bool ok = detect_chessboard(view.image, pattern, &found, options);
        stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (ok) add(&stats, found.pixels, view, board);
      }
      std::string name = detector_name(detector);
      if (fractions.size() > 1 && detector == ChessboardDetector::kAuto) name += " (window " + std::to_string(fraction).substr(0, 3) + ")";
      print_row(size, name, stats);
    }
    if (mrgingham) {
      const std::string dir =
          write_dir + "/" + std::to_string(size.width) + "x" + std::to_string(size.height);
      std::vector<std::string> files;
      Stats decode;
      for (std::size_t v = 0; v < views.size(); ++v) {
        files.push_back(dir + "/view" + std::to_string(v) + ".png");
        const auto start = std::chrono::steady_clock::now();
        const cv::Mat read = cv::imread(files.back(), cv::IMREAD_GRAYSCALE);
        decode.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        ++decode.tried;
        if (!read.empty()) ++decode.found;
      }
      std::printf("| %d x %d | (decode: cv::imread of the PNG) | %d of %d | %.3f | | | |\n",
                  size.width, size.height, decode.found, decode.tried,
                  decode.seconds / decode.tried);
      std::vector<std::vector<Eigen::Vector2d>> corners;
      Stats stats;
      std::map<int, int> levels;  // mrgingham's decimation level of each corner: count
      if (!run_mrgingham(files, board.cols, &corners, &stats.seconds, &levels)) {
        std::fprintf(stderr, "detect_bench: mrgingham failed or is not installed (Debian: apt-get install mrgingham)\n");
        return 1;
      }
      for (std::size_t v = 0; v < views.size(); ++v) {
        ++stats.tried;
        if (corners[v].size() == static_cast<std::size_t>(board.rows * board.cols)) {
          add(&stats, corners[v], views[v], board);
        }
      }
      std::string name = "mrgingham (process, with decoding; corners at level";
      for (const auto& [level, count] : levels) name += " " + std::to_string(level) + ": " + std::to_string(count);
      print_row(size, name + ")", stats);
    }
  }
  if (temporary_dir) std::filesystem::remove_all(write_dir);
  return 0;
}
