// Images with known truth: a chessboard seen by any camcalib::Camera at a known pose.
//
//   testing::Chessboard board;                      // 9 x 6 inner corners
//   testing::RenderedView view = testing::render_chessboard(camera, T_cam_board, board);
//   // view.image: 8-bit grey, camera.image_width() x camera.image_height()
//   // view.corners[r * cols + c]: the true pixel of board corner (c * square, r * square)
//
// For each sample (supersample x supersample per output pixel, at the centres of the
// pixel's sub-squares) the pixel is unprojected (Camera::unproject), the ray intersected
// with the board plane (either side of the board), and the board texture looked up with
// cv::remap (INTER_LINEAR); samples whose pixel has no ray, whose ray misses the plane
// (parallel, or the plane behind) or which land outside the texture are background grey.
// The samples of a pixel are averaged (INTER_AREA), then the image is blurred
// (Gaussian, blur_sigma_px) and noise added (Gaussian, noise_sigma grey levels, fixed
// seed), and rounded to 8 bits. The true corners are the projections of the board
// corners (Camera::project).
//
// The texture is the board's (cols + 1) x (rows + 1) squares inside a white margin, at
// px_per_square texels per square; the square between corners (0, 0) and (1, 1) is dark,
// as detect.h's orientation normalisation expects. Pixel centres are integers (OpenCV's
// and camcalib's convention).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/camera.h"
#include "camcalib/se3.h"

namespace camcalib::testing {

/// A chessboard of rows x cols inner corners; corner (r, c) is the board point
/// (c * square, r * square) in the plane Z = 0 (detect.h's numbering).
struct Chessboard {
  int rows = 6;
  int cols = 9;
  double square = 1.0;
  /// White border around the outer squares, in squares.
  double margin_squares = 1.0;
};

struct RenderOptions {
  int px_per_square = 64;   ///< Texture resolution, texels per square.
  int supersample = 2;      ///< Samples per output pixel along each axis (1: none).
  double blur_sigma_px = 0.7;
  double noise_sigma = 2.0;  ///< Grey levels; 0: none.
  unsigned seed = 1;
  float dark = 40.0f;
  float light = 215.0f;
  float background = 128.0f;
};

struct RenderedView {
  cv::Mat image;  ///< CV_8UC1, the camera's image size.
  /// rows * cols true pixels, row-major; NaN for a corner that does not project.
  std::vector<Eigen::Vector2d> corners;
  /// Every corner projects and lies inside the image.
  bool all_corners_inside = false;
};

/// The board texture (CV_32FC1): texel (i, j) covers board x in
/// [x0 + j s / n, x0 + (j + 1) s / n) with x0 = -(1 + margin) s, n = px_per_square, and the
/// same for y with i.
inline cv::Mat make_chessboard_texture(const Chessboard& board, const RenderOptions& options) {
  const int n = options.px_per_square;
  const double margin = board.margin_squares;
  const int width = static_cast<int>(std::lround((board.cols + 1 + 2 * margin) * n));
  const int height = static_cast<int>(std::lround((board.rows + 1 + 2 * margin) * n));
  cv::Mat texture(height, width, CV_32FC1);
  for (int i = 0; i < height; ++i) {
    float* row = texture.ptr<float>(i);
    // Board coordinates in squares of the texel centre.
    const double y = -(1.0 + margin) + (i + 0.5) / n;
    for (int j = 0; j < width; ++j) {
      const double x = -(1.0 + margin) + (j + 0.5) / n;
      const bool inside = x > -1.0 && x < board.cols && y > -1.0 && y < board.rows;
      if (!inside) {
        row[j] = options.light;
        continue;
      }
      // Square (a, b) = (floor x, floor y): (0, 0) is between corners (0, 0) and (1, 1).
      const long a = static_cast<long>(std::floor(x)), b = static_cast<long>(std::floor(y));
      row[j] = ((a + b) % 2 == 0) ? options.dark : options.light;
    }
  }
  return texture;
}

/// The true pixels of the board corners (NaN where a corner does not project).
inline std::vector<Eigen::Vector2d> project_corners(const Camera& camera, const SE3& T_cam_board,
                                                    const Chessboard& board) {
  std::vector<Eigen::Vector2d> corners;
  corners.reserve(static_cast<size_t>(board.rows * board.cols));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      Eigen::Vector2d pixel(nan, nan);
      camera.project(T_cam_board * Eigen::Vector3d(c * board.square, r * board.square, 0.0),
                     &pixel);
      corners.push_back(pixel);
    }
  }
  return corners;
}

/// Renders chessboards as one camera sees them. The rays of every sample of the image are
/// computed once, on construction (Camera::unproject, about 4 million calls for 1024 x 768
/// with 2 x 2 samples); each render() then intersects those near the board with its plane.
class ChessboardRenderer {
 public:
  explicit ChessboardRenderer(const Camera& camera, const RenderOptions& options = {})
      : camera_(camera), options_(options), samples_(std::max(1, options.supersample)) {
    width_ = camera.image_width();
    height_ = camera.image_height();
    const int w = width_ * samples_, h = height_ * samples_;
    bearings_.assign(static_cast<size_t>(w) * static_cast<size_t>(h),
                     Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    for (int i = 0; i < h; ++i) {
      const double v = sample_coordinate(i);
      for (int j = 0; j < w; ++j) {
        Eigen::Vector3d bearing;
        if (camera.unproject(Eigen::Vector2d(sample_coordinate(j), v), &bearing)) {
          bearings_[static_cast<size_t>(i) * static_cast<size_t>(w) + static_cast<size_t>(j)] =
              bearing.cast<float>();
        }
      }
    }
  }

  const Camera& camera() const { return camera_; }

  /// `board` at `T_cam_board`, with noise of seed `seed` (see the file comment).
  /// `texture` (CV_32FC1), when given, replaces the chessboard's: it must cover the same
  /// area at the same px_per_square (a ChArUco board of (cols + 1) x (rows + 1) squares
  /// drawn with a margin of margin_squares squares, for example).
  RenderedView render(const SE3& T_cam_board, const Chessboard& board, unsigned seed,
                      const cv::Mat* texture_override = nullptr) const {
    const int s = samples_;
    const double n = options_.px_per_square;
    const double margin = board.margin_squares;
    // The texture's smallest x and y.
    const double x0 = -(1.0 + margin) * board.square;
    const cv::Mat texture =
        texture_override != nullptr ? *texture_override : make_chessboard_texture(board, options_);

    // Only the samples near the board's image need intersecting: the bounding box of the
    // projections of a dense grid over the textured area, grown by the largest step
    // between neighbouring grid points.
    const int kGrid = 120;
    const double extent_x = (board.cols + 1 + 2 * margin) * board.square;
    const double extent_y = (board.rows + 1 + 2 * margin) * board.square;
    double lo_u = std::numeric_limits<double>::infinity(), lo_v = lo_u;
    double hi_u = -lo_u, hi_v = -lo_u;
    double step = 0.0;
    std::vector<Eigen::Vector2d> previous_row(kGrid + 1);
    std::vector<bool> previous_ok(kGrid + 1, false);
    for (int i = 0; i <= kGrid; ++i) {
      Eigen::Vector2d left;
      bool left_ok = false;
      for (int j = 0; j <= kGrid; ++j) {
        const Eigen::Vector3d p(x0 + extent_x * j / kGrid, x0 + extent_y * i / kGrid, 0.0);
        Eigen::Vector2d pixel;
        const bool ok = camera_.project(T_cam_board * p, &pixel);
        const size_t k = static_cast<size_t>(j);
        if (ok) {
          lo_u = std::min(lo_u, pixel.x());
          hi_u = std::max(hi_u, pixel.x());
          lo_v = std::min(lo_v, pixel.y());
          hi_v = std::max(hi_v, pixel.y());
          if (left_ok) step = std::max(step, (pixel - left).norm());
          if (previous_ok[k]) step = std::max(step, (pixel - previous_row[k]).norm());
        }
        left = pixel;
        left_ok = ok;
        previous_row[k] = pixel;
        previous_ok[k] = ok;
      }
    }
    const double pad = step + 2.0;
    const int u0 = std::max(0, static_cast<int>(std::floor(lo_u - pad)));
    const int v0 = std::max(0, static_cast<int>(std::floor(lo_v - pad)));
    const int u1 = std::min(width_, static_cast<int>(std::ceil(hi_u + pad)) + 1);
    const int v1 = std::min(height_, static_cast<int>(std::ceil(hi_v + pad)) + 1);

    cv::Mat image(height_, width_, CV_32FC1, cv::Scalar(options_.background));
    if (u1 > u0 && v1 > v0) {
      const int w = (u1 - u0) * s, h = (v1 - v0) * s;
      cv::Mat map_x(h, w, CV_32FC1), map_y(h, w, CV_32FC1);
      const Eigen::Matrix3d R = T_cam_board.rotation();
      const Eigen::Vector3d t = T_cam_board.translation();
      const Eigen::Vector3d normal = R.col(2);
      const double plane = normal.dot(t);  // the board plane: normal . p = plane
      const size_t stride = static_cast<size_t>(width_ * s);
      for (int i = 0; i < h; ++i) {
        float* mx = map_x.ptr<float>(i);
        float* my = map_y.ptr<float>(i);
        const Eigen::Vector3f* row =
            bearings_.data() + static_cast<size_t>(v0 * s + i) * stride + u0 * s;
        for (int j = 0; j < w; ++j) {
          mx[j] = my[j] = -1e6f;  // outside the texture: background
          const Eigen::Vector3d bearing = row[j].cast<double>();
          if (!bearing.allFinite()) continue;
          const double along = normal.dot(bearing);
          if (!(std::abs(along) > 1e-12)) continue;
          const double depth = plane / along;
          if (!(depth > 0.0)) continue;
          const Eigen::Vector3d q = R.transpose() * (depth * bearing - t);
          mx[j] = static_cast<float>((q.x() - x0) / board.square * n - 0.5);
          my[j] = static_cast<float>((q.y() - x0) / board.square * n - 0.5);
        }
      }
      cv::Mat samples;
      cv::remap(texture, samples, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                cv::Scalar(options_.background));
      cv::Mat pixels;
      if (s > 1) {
        cv::resize(samples, pixels, cv::Size(u1 - u0, v1 - v0), 0, 0, cv::INTER_AREA);
      } else {
        pixels = samples;
      }
      pixels.copyTo(image(cv::Rect(u0, v0, u1 - u0, v1 - v0)));
    }
    if (options_.blur_sigma_px > 0.0) {
      cv::GaussianBlur(image, image, cv::Size(0, 0), options_.blur_sigma_px,
                       options_.blur_sigma_px, cv::BORDER_REPLICATE);
    }
    if (options_.noise_sigma > 0.0) {
      cv::Mat noise(height_, width_, CV_32FC1);
      cv::RNG rng(seed);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
      image += noise;
    }
    RenderedView out;
    image.convertTo(out.image, CV_8UC1);  // rounds and saturates
    out.corners = project_corners(camera_, T_cam_board, board);
    out.all_corners_inside = true;
    for (const Eigen::Vector2d& c : out.corners) {
      if (!(c.x() >= 0.0 && c.y() >= 0.0 && c.x() <= width_ - 1 && c.y() <= height_ - 1)) {
        out.all_corners_inside = false;
      }
    }
    return out;
  }

 private:
  // Sample k of the supersampled grid, in output pixels: the centre of its sub-square.
  double sample_coordinate(int k) const { return (k + 0.5) / samples_ - 0.5; }

  Camera camera_;
  RenderOptions options_;
  int samples_ = 1;
  int width_ = 0;
  int height_ = 0;
  std::vector<Eigen::Vector3f> bearings_;  // NaN where a sample has no ray
};

/// One image: `board` at `T_cam_board` as `camera` sees it, noise of options.seed. (For
/// several views of one camera, a ChessboardRenderer computes the rays once.)
inline RenderedView render_chessboard(const Camera& camera, const SE3& T_cam_board,
                                      const Chessboard& board,
                                      const RenderOptions& options = {}) {
  return ChessboardRenderer(camera, options).render(T_cam_board, board, options.seed);
}

/// The detected corners renumbered to the truth's numbering: of the labelings a detector
/// may give a rows x cols grid (either end of the rows, of the columns, and transposed for
/// a square pattern), the one closest to `truth`. Returns the RMS distance (pixels per
/// corner) and writes the renumbered corners; infinity when the sizes differ.
inline double align_to_truth(const std::vector<Eigen::Vector2d>& detected,
                             const std::vector<Eigen::Vector2d>& truth, int rows, int cols,
                             std::vector<Eigen::Vector2d>* aligned) {
  const size_t count = static_cast<size_t>(rows * cols);
  if (detected.size() != count || truth.size() != count) {
    return std::numeric_limits<double>::infinity();
  }
  double best = std::numeric_limits<double>::infinity();
  for (int transpose = 0; transpose < (rows == cols ? 2 : 1); ++transpose) {
    for (int flip = 0; flip < 4; ++flip) {
      std::vector<Eigen::Vector2d> candidate(count);
      double ssr = 0.0;
      for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
          int rr = (flip & 1) ? rows - 1 - r : r;
          int cc = (flip & 2) ? cols - 1 - c : c;
          if (transpose) std::swap(rr, cc);
          const Eigen::Vector2d& p = detected[static_cast<size_t>(rr * cols + cc)];
          candidate[static_cast<size_t>(r * cols + c)] = p;
          ssr += (p - truth[static_cast<size_t>(r * cols + c)]).squaredNorm();
        }
      }
      const double rms = std::sqrt(ssr / static_cast<double>(count));
      if (rms < best) {
        best = rms;
        if (aligned != nullptr) *aligned = std::move(candidate);
      }
    }
  }
  return best;
}

}  // namespace camcalib::testing
