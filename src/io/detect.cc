// Chessboard detection with OpenCV; see camcalib/io/detect.h for the conventions.
#include "camcalib/io/detect.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>

#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>  // The IMREAD_* flags; the functions via image_codecs.h.

#include "camcalib/io/charuco.h"
#include "camcalib/io/circles.h"
#include "file_util.h"
#include "image_codecs.h"
#include "image_read.h"
#include <opencv2/imgproc.hpp>

namespace camcalib {
namespace {

namespace fs = std::filesystem;

// Brighter-minus-darker mean grey level below which the two square colours are taken to
// be indistinguishable (glare, a washed-out print) and the origin is left alone.
constexpr double kMinSquareContrast = 10.0;

// Flags of the sector-based detector: without EXHAUSTIVE it misses two of OpenCV's own
// left*.jpg samples; ACCURACY refines the corners (it needs no cornerSubPix after it).
constexpr int kSectorBasedFlags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
// OpenCV's calibration sample, minus FAST_CHECK, which rejects some blurred boards.
constexpr int kClassicFlags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;

std::string pattern_text(cv::Size pattern) {
  return std::to_string(pattern.width) + " x " + std::to_string(pattern.height);
}

// "asymmetric circle grid of 4 x 11 circles".
std::string circle_grid_text(const CircleGrid& grid) {
  return std::string(grid.asymmetric ? "asymmetric" : "symmetric") + " circle grid of " +
         pattern_text(cv::Size(grid.cols, grid.rows)) + " circles";
}

// 8-bit grey view of `image` (no copy when it already is one). False if unsupported.
bool to_gray8(const cv::Mat& image, cv::Mat* gray) {
  if (image.empty() || image.dims != 2) return false;
  cv::Mat depth8;
  switch (image.depth()) {
    case CV_8U: depth8 = image; break;
    case CV_16U: image.convertTo(depth8, CV_8U, 1.0 / 256.0); break;
    default: return false;
  }
  switch (depth8.channels()) {
    case 1: *gray = depth8; return true;
    case 3: cv::cvtColor(depth8, *gray, cv::COLOR_BGR2GRAY); return true;
    case 4: cv::cvtColor(depth8, *gray, cv::COLOR_BGRA2GRAY); return true;
    default: return false;
  }
}

// Mean grey level of a 3 x 3 patch around `p` (clamped to the image).
double sample_gray(const cv::Mat& gray, const Eigen::Vector2d& p) {
  const int u0 = static_cast<int>(std::lround(p.x()));
  const int v0 = static_cast<int>(std::lround(p.y()));
  double sum = 0.0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int u = std::clamp(u0 + du, 0, gray.cols - 1);
      const int v = std::clamp(v0 + dv, 0, gray.rows - 1);
      sum += gray.at<unsigned char>(v, u);
    }
  }
  return sum / 9.0;
}

void reverse_rows(DetectedCorners* c) {
  for (int r = 0; r < c->rows / 2; ++r) {
    std::swap_ranges(c->pixels.begin() + r * c->cols, c->pixels.begin() + (r + 1) * c->cols,
                     c->pixels.begin() + (c->rows - 1 - r) * c->cols);
  }
}

// Renumbers the grid to the canonical orientation of detect.h: handedness first (columns
// clockwise from rows as displayed, which is what a board seen from its printed side
// gives), then the origin by the colour of square (0, 0), the only thing that tells a
// board from itself turned by 180 degrees.
void normalise_orientation(const cv::Mat& gray, DetectedCorners* c) {
  const auto at = [c](int row, int col) { return c->pixels[row * c->cols + col]; };
  const Eigen::Vector2d along_row = at(0, c->cols - 1) - at(0, 0);
  const Eigen::Vector2d along_col = at(c->rows - 1, 0) - at(0, 0);
  if (along_row.x() * along_col.y() - along_row.y() * along_col.x() < 0.0) {
    reverse_rows(c);
    c->reoriented = true;
  }
  c->origin_fixed = false;
  // With rows + cols even, the 180-degree turn maps square (0, 0) to one of the same
  // colour: the colours cannot tell the two numberings apart.
  if ((c->rows + c->cols) % 2 == 0) return;
  double sum[2] = {0.0, 0.0};
  int count[2] = {0, 0};
  for (int r = 0; r + 1 < c->rows; ++r) {
    for (int k = 0; k + 1 < c->cols; ++k) {
      const Eigen::Vector2d centre = 0.25 * (at(r, k) + at(r, k + 1) + at(r + 1, k) + at(r + 1, k + 1));
      const int parity = (r + k) % 2;
      sum[parity] += sample_gray(gray, centre);
      ++count[parity];
    }
  }
  const double even = sum[0] / count[0];
  const double odd = sum[1] / count[1];
  if (std::abs(even - odd) < kMinSquareContrast) return;
  c->origin_fixed = true;
  if (even > odd) {  // square (0, 0) is light: turn the numbering by 180 degrees
    std::reverse(c->pixels.begin(), c->pixels.end());
    c->reoriented = true;
  }
}

// The homography (3 x 3, up to scale) of the DLT fitted to board points -> pixels, with
// both sides centred and scaled (Hartley's normalisation). False when degenerate.
bool fit_homography(const std::vector<Eigen::Vector2d>& board, const std::vector<Eigen::Vector2d>& pixels,
                    Eigen::Matrix3d* H) {
  const std::size_t n = board.size();
  if (n < 4) return false;
  const auto normaliser = [n](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : p) mean += q;
    mean /= static_cast<double>(n);
    double spread = 0.0;
    for (const auto& q : p) spread += (q - mean).norm();
    spread = spread > 0.0 ? spread / static_cast<double>(n) : 1.0;
    Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
    T(0, 0) = T(1, 1) = std::sqrt(2.0) / spread;
    T.block<2, 1>(0, 2) = -T(0, 0) * mean;
    return T;
  };
  const Eigen::Matrix3d Tb = normaliser(board), Tp = normaliser(pixels);
  // The smallest eigenvector of A^T A (9 x 9) rather than an SVD of A (2n x 9): the
  // normalisation keeps it well conditioned, and it is ten times faster.
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d X = Tb * board[i].homogeneous();
    const Eigen::Vector3d u = Tp * pixels[i].homogeneous();
    Eigen::Matrix<double, 9, 1> a, b;
    a << X, Eigen::Vector3d::Zero(), -u.x() * X;
    b << Eigen::Vector3d::Zero(), X, -u.y() * X;
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(a);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(b);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eigen(AtA);
  if (eigen.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 9, 1> h = eigen.eigenvectors().col(0);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  *H = Tp.inverse() * Hn * Tb;
  return H->allFinite();
}

// DetectOptions::check_larger_pattern: whether the chessboard of `c` (a full grid) goes
// on beyond one of its sides, a row or column of squares further out alternating dark and
// light as the board's own squares do. Past the detected corners of a board of exactly the
// pattern lie its outer squares and then its white margin; past those of a larger board,
// the outer squares and then another row of squares. So along each side, the ring of
// cells between one and two squares beyond the outermost corners is sampled (its cell
// centres placed by the homography of the three rows or columns of corners nearest that
// side) and compared with the board's squares: a side extends when at least 3 of its cells
// lie in the image, 80% of them are on the side of the board's mid grey that their place
// in the checkerboard calls for, and its light and dark cells differ by half the board's
// contrast at least. The board's pattern then has one more corner row or
// column per such side, and one more for each further ring that alternates (up to 4 per
// side). nullopt when no side extends or the squares cannot be told apart.
constexpr int kMaxExtraRings = 4;

std::optional<cv::Size> larger_board_in_gray(const cv::Mat& gray, const DetectedCorners& c) {
  const int rows = c.rows, cols = c.cols;
  if (rows < 3 || cols < 3 || c.pixels.size() != static_cast<std::size_t>(rows) * cols) return std::nullopt;
  const auto at = [&](int r, int k) -> const Eigen::Vector2d& { return c.pixels[r * cols + k]; };
  // The board's squares: mean grey of each checkerboard parity over the interior cells.
  double sum[2] = {0.0, 0.0};
  int count[2] = {0, 0};
  for (int r = 0; r + 1 < rows; ++r) {
    for (int k = 0; k + 1 < cols; ++k) {
      const Eigen::Vector2d centre = 0.25 * (at(r, k) + at(r, k + 1) + at(r + 1, k) + at(r + 1, k + 1));
      sum[(r + k) % 2] += sample_gray(gray, centre);
      ++count[(r + k) % 2];
    }
  }
  const double even = sum[0] / count[0], odd = sum[1] / count[1];
  if (std::abs(even - odd) < kMinSquareContrast) return std::nullopt;
  const double mid = 0.5 * (even + odd);
  const bool even_is_light = even > odd;

  // Side s: 0 top (row -1.5), 1 bottom (row rows + 0.5), 2 left (col -1.5), 3 right.
  int extra_rows = 0, extra_cols = 0;
  for (int side = 0; side < 4; ++side) {
    const bool along_rows = side < 2;  // the ring runs along a row of cells
    const int n = along_rows ? rows : cols;
    const int first = (side % 2 == 0) ? 0 : n - 3;  // the 3 rows / columns nearest the side
    std::vector<Eigen::Vector2d> board, pixels;
    for (int i = first; i < first + 3; ++i) {
      for (int j = 0; j < (along_rows ? cols : rows); ++j) {
        const int r = along_rows ? i : j, k = along_rows ? j : i;
        board.emplace_back(k, r);
        pixels.push_back(at(r, k));
      }
    }
    Eigen::Matrix3d H;
    if (!fit_homography(board, pixels, &H)) continue;
    // The rings of cells beyond row -1 (or rows, col -1, cols): the first one square
    // further out, each next one a square further; each that alternates is one more row or
    // column of corners (up to kMaxExtraRings).
    const int cells = (along_rows ? cols : rows) - 1;
    for (int extra = 0; extra < kMaxExtraRings; ++extra) {
      const double ring = (side % 2 == 0) ? -1.5 - extra : n + 0.5 + extra;
      int inside = 0, agree = 0;
      double ring_sum[2] = {0.0, 0.0};  // grey of the cells expected light, dark
      int ring_count[2] = {0, 0};
      for (int j = 0; j < cells; ++j) {
        const double x = along_rows ? j + 0.5 : ring, y = along_rows ? ring : j + 0.5;
        const Eigen::Vector3d q = H * Eigen::Vector3d(x, y, 1.0);
        if (!(q.z() > 1e-12 || q.z() < -1e-12)) continue;
        const Eigen::Vector2d p = q.hnormalized();
        if (!(p.x() >= 1.0 && p.y() >= 1.0 && p.x() <= gray.cols - 2.0 && p.y() <= gray.rows - 2.0)) continue;
        ++inside;
        // Cell (floor y, floor x) of the checkerboard continued: parity of its indices.
        const long parity = ((static_cast<long>(std::floor(x)) + static_cast<long>(std::floor(y))) % 2 + 2) % 2;
        const bool light = (parity == 0) == even_is_light;
        const double grey = sample_gray(gray, p);
        agree += (grey > mid) == light;
        ring_sum[light ? 0 : 1] += grey;
        ++ring_count[light ? 0 : 1];
      }
      // Most cells on the right side of the board's mid grey, and light and dark apart by
      // half the board's contrast at least (a white margin with a square or two of the
      // board's edge in it is neither).
      if (!(inside >= 3 && agree >= 0.8 * inside && ring_count[0] > 0 && ring_count[1] > 0)) break;
      const double ring_contrast = ring_sum[0] / ring_count[0] - ring_sum[1] / ring_count[1];
      if (!(ring_contrast >= 0.5 * std::abs(even - odd))) break;
      if (along_rows) ++extra_rows; else ++extra_cols;
    }
  }
  if (extra_rows == 0 && extra_cols == 0) return std::nullopt;
  return cv::Size(cols + extra_cols, rows + extra_rows);
}

// What happened to one image of a directory.
struct ImageOutcome {
  enum State { kUnreadable, kNoBoard, kRejected, kFound } state = kUnreadable;
  std::string error;  // Why it is unreadable, or why the detection was rejected.
  int width = 0;
  int height = 0;
  DetectedCorners corners;
  // The board seems larger than the pattern: this one (DetectOptions::check_larger_pattern).
  std::optional<cv::Size> larger_pattern;
};

ImageOutcome process_image(const std::string& path, const std::string& name, cv::Size pattern,
                           const DetectOptions& options) {
  ImageOutcome outcome;
  // Calibration is of the sensor's pixel grid: an EXIF rotation would turn some views
  // into portrait ones of another size.
  detail::ImageReadLimits limits;
  limits.max_pixels = options.max_pixels;
  detail::ImageReadResult read = detail::read_image_file(
      path, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION, limits);
  if (!read.ok()) {
    outcome.error = *read.error;
    return outcome;
  }
  cv::Mat gray = std::move(read.image);
  outcome.width = gray.cols;
  outcome.height = gray.rows;
  outcome.state = ImageOutcome::kNoBoard;
  if (options.charuco) {
    if (detect_charuco(gray, *options.charuco, &outcome.corners)) {
      outcome.corners.name = name;
      outcome.state = ImageOutcome::kFound;
    }
    return outcome;
  }
  const bool found = options.circles ? detect_circle_grid(gray, *options.circles, &outcome.corners)
                                     : detect_chessboard(gray, pattern, &outcome.corners, options);
  if (found) {
    outcome.corners.name = name;
    outcome.state = ImageOutcome::kFound;
    if (options.check_larger_pattern && !options.circles) {
      outcome.larger_pattern = larger_board_in_gray(gray, outcome.corners);
    }
    if (options.verify) {
      std::optional<std::string> why = check_detection(
          outcome.corners, options.verify_tolerance_px, options.verify_tolerance_squares);
      if (why) {
        outcome.state = ImageOutcome::kRejected;
        outcome.error = std::move(*why);
      }
    }
  }
  return outcome;
}

// Runs process_image() over all images on up to `num_threads` threads. Results land in
// their own slot, so the output order never depends on scheduling; `progress` runs on
// this thread as images finish.
std::vector<ImageOutcome> process_all(const std::vector<std::string>& paths,
                                      const std::vector<std::string>& names, cv::Size pattern,
                                      const DetectOptions& options,
                                      std::chrono::steady_clock::time_point start) {
  const std::size_t n = paths.size();
  std::vector<ImageOutcome> outcomes(n);
  const auto report = [&](std::size_t index, int done) {
    if (!options.progress) return;
    DetectProgress p;
    p.done = done;
    p.total = static_cast<int>(n);
    p.name = names[index];
    p.found = outcomes[index].state == ImageOutcome::kFound;
    p.elapsed_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    p.eta_seconds = p.elapsed_seconds / done * static_cast<double>(p.total - done);
    options.progress(p);
  };

  unsigned wanted = options.num_threads > 0 ? static_cast<unsigned>(options.num_threads)
                                            : std::thread::hardware_concurrency();
  wanted = std::max(1u, std::min<unsigned>(wanted, static_cast<unsigned>(n)));

  std::atomic<std::size_t> next{0};
  std::atomic<bool> cancelled{false};
  std::mutex mutex;
  std::condition_variable finished_cv;
  std::deque<std::size_t> finished;
  const auto work = [&] {
    for (;;) {
      if (cancelled.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      outcomes[i] = process_image(paths[i], names[i], pattern, options);
      {
        std::lock_guard<std::mutex> lock(mutex);
        finished.push_back(i);
      }
      finished_cv.notify_one();
    }
  };

  std::vector<std::thread> threads;
  if (wanted > 1) {
    try {
      for (unsigned t = 0; t < wanted; ++t) threads.emplace_back(work);
    } catch (const std::system_error&) {
      // Fewer threads than asked for (resource limits): the ones we have do all the work;
      // with none, the loop below does it on this thread.
    }
  }
  if (threads.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      outcomes[i] = process_image(paths[i], names[i], pattern, options);
      report(i, static_cast<int>(i + 1));
    }
    return outcomes;
  }

  std::exception_ptr callback_error;
  for (std::size_t done = 0; done < n; ++done) {
    std::size_t index;
    {
      std::unique_lock<std::mutex> lock(mutex);
      finished_cv.wait(lock, [&] { return !finished.empty(); });
      index = finished.front();
      finished.pop_front();
    }
    try {
      report(index, static_cast<int>(done + 1));
    } catch (...) {
      // The callback's own exception: stop the workers before letting it go on.
      callback_error = std::current_exception();
      cancelled.store(true);
      break;
    }
  }
  for (std::thread& t : threads) t.join();
  if (callback_error) std::rethrow_exception(callback_error);
  return outcomes;
}

}  // namespace

const char* detector_name(ChessboardDetector detector) {
  switch (detector) {
    case ChessboardDetector::kAuto: return "auto";
    case ChessboardDetector::kSectorBased: return "sb";
    case ChessboardDetector::kClassic: return "classic";
  }
  return "unknown";
}

std::optional<cv::Size> larger_board_pattern(const cv::Mat& image, const DetectedCorners& corners) {
  try {
    cv::Mat gray;
    if (!to_gray8(image, &gray)) return std::nullopt;
    return larger_board_in_gray(gray, corners);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool pattern_is_ambiguous(cv::Size pattern) { return (pattern.width + pattern.height) % 2 == 0; }

std::optional<std::string> check_detection(const DetectedCorners& c, double tolerance_px,
                                           double tolerance_squares) {
  const int rows = c.rows, cols = c.cols;
  if (rows < 3 || cols < 3 || c.pixels.size() != static_cast<std::size_t>(rows) * cols) {
    return std::string("the detection does not hold rows x cols corners");
  }
  const auto at = [&](int r, int k) -> const Eigen::Vector2d& { return c.pixels[r * cols + k]; };
  const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  // A circle grid's points are circles; an asymmetric one's board points are its own.
  const std::string point = c.circles ? "circle" : "corner";
  const bool own_board_points = c.board_points.size() == c.pixels.size();
  const auto board_at = [&](int r, int k) -> Eigen::Vector2d {
    return own_board_points ? c.board_points[static_cast<std::size_t>(r) * cols + k]
                            : Eigen::Vector2d(k, r);
  };
  for (const Eigen::Vector2d& p : c.pixels) {
    if (!p.allFinite()) return "a " + point + " is not a finite pixel";
  }
  // Grid order: every cell convex and turning as cell (0, 0) does.
  double sense = 0.0;
  for (int r = 0; r + 1 < rows; ++r) {
    for (int k = 0; k + 1 < cols; ++k) {
      const Eigen::Vector2d q[4] = {at(r, k), at(r, k + 1), at(r + 1, k + 1), at(r + 1, k)};
      for (int e = 0; e < 4; ++e) {
        const double turn = cross(q[(e + 1) % 4] - q[e], q[(e + 2) % 4] - q[(e + 1) % 4]);
        if (sense == 0.0) sense = turn > 0.0 ? 1.0 : -1.0;
        if (!(turn * sense > 0.0)) {
          return "the " + point + "s are not in grid order: the cell between " + point + "s (row " +
                 std::to_string(r) + ", col " + std::to_string(k) + ") and (row " +
                 std::to_string(r + 1) + ", col " + std::to_string(k + 1) +
                 ") is folded or not convex";
        }
      }
    }
  }
  // Smoothness: each corner against the homography of its neighbours.
  double worst_excess = 0.0;
  std::string worst;
  std::vector<Eigen::Vector2d> board, pixels;
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < cols; ++k) {
      board.clear();
      pixels.clear();
      // The 3 x 3 window around the corner, shifted inward on the board's border so that
      // it always holds 8 neighbours: small enough that a fisheye's curvature over it is
      // a fraction of a pixel (a 5 x 5 window was not, at 150 to 190 degrees).
      const int r0 = std::clamp(r - 1, 0, rows - 3), k0 = std::clamp(k - 1, 0, cols - 3);
      for (int rr = r0; rr < r0 + 3; ++rr) {
        for (int kk = k0; kk < k0 + 3; ++kk) {
          if (rr == r && kk == k) continue;
          board.push_back(board_at(rr, kk) - board_at(r, k));
          pixels.push_back(at(rr, kk));
        }
      }
      Eigen::Matrix3d H;
      if (board.size() < 5 || !fit_homography(board, pixels, &H)) continue;
      const Eigen::Vector3d predicted = H * Eigen::Vector3d(0.0, 0.0, 1.0);
      if (!(std::abs(predicted.z()) > 1e-12)) continue;
      const double distance = (predicted.hnormalized() - at(r, k)).norm();
      double spacing = 0.0;
      int neighbours = 0;
      for (const auto& [dr, dk] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        if (r + dr < 0 || r + dr >= rows || k + dk < 0 || k + dk >= cols) continue;
        spacing += (at(r + dr, k + dk) - at(r, k)).norm();
        ++neighbours;
      }
      spacing /= std::max(1, neighbours);
      const double tolerance = tolerance_px + tolerance_squares * spacing;
      if (!(distance <= tolerance) && distance - tolerance > worst_excess) {
        worst_excess = distance - tolerance;
        char text[160];
        std::snprintf(text, sizeof text,
                      "%s (row %d, col %d) is %.2g px from where its neighbours put it "
                      "(tolerance %.2g px)",
                      point.c_str(), r, k, distance, tolerance);
        worst = text;
      }
    }
  }
  if (!worst.empty()) return worst;
  return std::nullopt;
}

View to_view(const DetectedCorners& corners, double square) {
  View view;
  view.name = corners.name;
  if (!corners.board_points.empty()) {
    for (std::size_t i = 0; i < corners.board_points.size() && i < corners.pixels.size(); ++i) {
      view.board_points.push_back(corners.board_points[i] * square);
      view.image_points.push_back(corners.pixels[i]);
    }
    return view;
  }
  view.board_points.reserve(corners.pixels.size());
  view.image_points.reserve(corners.pixels.size());
  for (int row = 0; row < corners.rows; ++row) {
    for (int col = 0; col < corners.cols; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * corners.cols + col;
      if (i >= corners.pixels.size()) return view;
      view.board_points.emplace_back(col * square, row * square);
      view.image_points.push_back(corners.pixels[i]);
    }
  }
  return view;
}

std::vector<GridCorner> to_grid_corners(const DetectedCorners& corners) {
  std::vector<GridCorner> grid;
  grid.reserve(corners.pixels.size());
  for (int row = 0; row < corners.rows; ++row) {
    for (int col = 0; col < corners.cols; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * corners.cols + col;
      if (i >= corners.pixels.size()) return grid;
      grid.push_back(GridCorner{row, col, corners.pixels[i]});
    }
  }
  return grid;
}

namespace {

// The longest image side the auto detector searches at: larger images are reduced by a
// power of two to at most this, searched, and their corners refined at full resolution.
constexpr int kMaxSearchSide = 1280;
// The sector-based fallback runs on the search image halved first when the search image's
// shorter side is at least this (px): OpenCV's 640 x 480 samples are halved to 320 x 240.
constexpr int kMinSideToHalve = 400;

bool run_classic(const cv::Mat& gray, cv::Size pattern, const DetectOptions& options,
                 std::vector<cv::Point2f>* points) {
  points->clear();
  if (!cv::findChessboardCorners(gray, pattern, *points, kClassicFlags)) return false;
  const int w = options.subpix_half_window;
  // cornerSubPix needs the window inside the image; a smaller image keeps the
  // detector's own (pixel-accurate) corners rather than failing.
  if (w > 0 && gray.cols >= 2 * w + 5 && gray.rows >= 2 * w + 5) {
    cv::cornerSubPix(gray, *points, cv::Size(w, w), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                      options.subpix_max_iterations, options.subpix_epsilon));
  }
  return true;
}

DetectedCorners to_corners(const std::vector<cv::Point2f>& points, cv::Size pattern,
                           ChessboardDetector used) {
  DetectedCorners result;
  result.rows = pattern.height;
  result.cols = pattern.width;
  result.detector = used;
  result.pixels.reserve(points.size());
  for (const cv::Point2f& p : points) result.pixels.emplace_back(p.x, p.y);
  return result;
}

bool all_finite(const std::vector<cv::Point2f>& points, std::size_t expected) {
  if (points.size() != expected) return false;
  for (const cv::Point2f& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  }
  return true;
}

// The auto detector (detect.h): the classic detector on the image reduced to at most
// kMaxSearchSide (a power-of-two factor), the sector-based one where that finds no board
// or one that fails check_detection() (on that image halved first, then on it whole); then,
// wherever the corners were found on a reduced image, every corner refined at full
// resolution by cv::cornerSubPix with a half window of refine_window_fraction (0.3) of the
// smallest corner spacing (no neighbouring corner inside it).
bool detect_auto(const cv::Mat& gray, cv::Size pattern, const DetectOptions& options,
                 std::vector<cv::Point2f>* points, ChessboardDetector* used) {
  int factor = 1;
  while (std::max(gray.cols, gray.rows) / factor > kMaxSearchSide) factor *= 2;
  cv::Mat search = gray;
  if (factor > 1) {
    cv::resize(gray, search, cv::Size(gray.cols / factor, gray.rows / factor), 0, 0, cv::INTER_AREA);
  }
  const std::size_t expected = static_cast<std::size_t>(pattern.width) * pattern.height;
  const auto passes = [&](const std::vector<cv::Point2f>& p, ChessboardDetector d) {
    return all_finite(p, expected) &&
           !check_detection(to_corners(p, pattern, d), options.verify_tolerance_px,
                            options.verify_tolerance_squares);
  };
  // Corners found on a reduced image of size `from` to full resolution: pixel centres are
  // integers, so reduced pixel i covers full pixels [i s, (i + 1) s), s the ratio of the
  // sizes on that axis (not quite the power of two when a side was odd: cv::resize
  // truncates); then each corner refined by cv::cornerSubPix with a half window of
  // refine_window_fraction of the smallest corner spacing (no neighbouring corner inside
  // it, whatever the board's turn: that would take more than 0.707 of the spacing).
  const auto refine_at_full_resolution = [&](cv::Size from) {
    if (from == gray.size()) return;
    const double sx = static_cast<double>(gray.cols) / from.width;
    const double sy = static_cast<double>(gray.rows) / from.height;
    double spacing = std::numeric_limits<double>::infinity();
    for (int r = 0; r < pattern.height; ++r) {
      for (int k = 0; k < pattern.width; ++k) {
        const cv::Point2f& p = (*points)[r * pattern.width + k];
        if (k + 1 < pattern.width) spacing = std::min<double>(spacing, cv::norm(p - (*points)[r * pattern.width + k + 1]));
        if (r + 1 < pattern.height) spacing = std::min<double>(spacing, cv::norm(p - (*points)[(r + 1) * pattern.width + k]));
      }
    }
    for (cv::Point2f& p : *points) {
      p.x = static_cast<float>((p.x + 0.5) * sx - 0.5);
      p.y = static_cast<float>((p.y + 0.5) * sy - 0.5);
    }
    const int half = std::clamp(static_cast<int>(options.refine_window_fraction * spacing * std::min(sx, sy)), 2, 100);
    if (gray.cols >= 2 * half + 5 && gray.rows >= 2 * half + 5) {
      cv::cornerSubPix(gray, *points, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                        options.subpix_max_iterations, options.subpix_epsilon));
    }
  };
  bool found = run_classic(search, pattern, options, points) &&
               passes(*points, ChessboardDetector::kClassic);
  *used = ChessboardDetector::kClassic;
  if (found) {
    refine_at_full_resolution(search.size());
    return true;
  }
  *used = ChessboardDetector::kSectorBased;
  // The sector-based detector on the search image halved first: its time grows with the
  // area (on OpenCV's left02.jpg, 640 x 480, whose classic board fails the check: 0.07 s
  // halved against 0.63 s), and the corners are refined at full resolution as above. Kept
  // when they pass the check; else the search image itself.
  if (std::min(search.cols, search.rows) >= kMinSideToHalve) {
    cv::Mat halved;
    cv::resize(search, halved, cv::Size(search.cols / 2, search.rows / 2), 0, 0, cv::INTER_AREA);
    points->clear();
    if (cv::findChessboardCornersSB(halved, pattern, *points, kSectorBasedFlags) &&
        all_finite(*points, expected)) {
      refine_at_full_resolution(halved.size());
      if (passes(*points, ChessboardDetector::kSectorBased)) return true;
    }
  }
  points->clear();
  found = cv::findChessboardCornersSB(search, pattern, *points, kSectorBasedFlags) &&
          all_finite(*points, expected);
  if (!found) return false;
  refine_at_full_resolution(search.size());
  return true;
}

}  // namespace

bool detect_chessboard(const cv::Mat& image, cv::Size pattern, DetectedCorners* out,
                       const DetectOptions& options) {
  // OpenCV asserts on patterns below 3 x 3; refuse them here instead.
  if (out == nullptr || pattern.width < 3 || pattern.height < 3) return false;
  try {
    cv::Mat gray;
    if (!to_gray8(image, &gray)) return false;
    const std::size_t expected = static_cast<std::size_t>(pattern.width) * pattern.height;

    std::vector<cv::Point2f> points;
    bool found = false;
    ChessboardDetector used = options.detector;
    switch (options.detector) {
      case ChessboardDetector::kAuto:
        found = detect_auto(gray, pattern, options, &points, &used);
        break;
      case ChessboardDetector::kSectorBased:
        found = cv::findChessboardCornersSB(gray, pattern, points, kSectorBasedFlags);
        break;
      case ChessboardDetector::kClassic:
        found = run_classic(gray, pattern, options, &points);
        break;
    }
    if (!found || !all_finite(points, expected)) return false;

    DetectedCorners result = to_corners(points, pattern, used);
    if (options.normalise_orientation) normalise_orientation(gray, &result);
    result.name = std::move(out->name);
    *out = std::move(result);
    return true;
  } catch (const std::exception&) {
    // cv::Exception from a malformed image or options; an allocation failure.
    return false;
  }
}

namespace {

// What detect_corners_in_dir() and detect_corners_in_files() share: the checks of the
// arguments, then the detection in `paths` (their file names `names`). `source` names
// the set of images in errors about all of them.
class DetectRun {
 public:
  DetectRun() : start_(std::chrono::steady_clock::now()) {}

  DetectDirResult& result() { return result_; }

  bool check_arguments(const std::string& source, cv::Size pattern, double square,
                       const DetectOptions& options) {
    if (options.circles && options.charuco) {
      result_.errors.push_back({source, 0, "both a circle grid and a ChArUco board are given: "
                                           "choose one target"});
      return false;
    }
    if (options.circles) {
      if (const std::optional<std::string> why = check_circle_grid(*options.circles)) {
        result_.errors.push_back({source, 0, *why});
        return false;
      }
      if (pattern != cv::Size(options.circles->cols, options.circles->rows)) {
        result_.errors.push_back({source, 0, "the pattern " + pattern_text(pattern) +
                                                 " is not the circle grid's " +
                                                 pattern_text(cv::Size(options.circles->cols,
                                                                       options.circles->rows))});
        return false;
      }
    }
    if (pattern.width < 3 || pattern.height < 3) {
      result_.errors.push_back({source, 0, "the pattern " + pattern_text(pattern) +
                                               " is too small: a chessboard needs at least 3 "
                                               "x 3 inner corners"});
      return false;
    }
    if (!std::isfinite(square) || square <= 0.0) {
      result_.errors.push_back({source, 0, "the square size must be a positive number"});
      return false;
    }
    return true;
  }

  DetectDirResult finish() {
    if (!result_.errors.empty()) {
      result_.views.clear();
      result_.corners.clear();
      result_.files.clear();
    }
    result_.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return std::move(result_);
  }

  DetectDirResult detect(const std::string& source, const std::vector<std::string>& paths,
                         const std::vector<std::string>& names, cv::Size pattern, double square,
                         const DetectOptions& options) {
    DetectDirResult& result = result_;
    result.num_images = static_cast<int>(names.size());
    std::vector<ImageOutcome> outcomes = process_all(paths, names, pattern, options, start_);

    // Everything below walks the images in their order, so messages are deterministic.
    // The reference size is the one most readable images share (on a tie, the first
    // image's among them), so that one odd image is named, not the good ones.
    std::map<std::pair<int, int>, int> size_count;
    for (const ImageOutcome& o : outcomes) {
      if (o.state != ImageOutcome::kUnreadable) ++size_count[{o.width, o.height}];
    }
    int readable = 0;
    std::pair<int, int> reference{0, 0};
    int reference_count = 0;
    for (const ImageOutcome& o : outcomes) {
      if (o.state == ImageOutcome::kUnreadable) continue;
      ++readable;
      const int count = size_count[{o.width, o.height}];
      if (count > reference_count) {
        reference = {o.width, o.height};
        reference_count = count;
      }
    }
    result.image_width = reference.first;
    result.image_height = reference.second;
    // The first image whose board goes on beyond the pattern, and the board's pattern.
    std::string larger_pattern_image;
    cv::Size larger_pattern;
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      ImageOutcome& o = outcomes[i];
      if (o.state == ImageOutcome::kUnreadable) {
        result.warnings.push_back({paths[i], 0, o.error + "; skipped"});
        continue;
      }
      if (o.width != result.image_width || o.height != result.image_height) {
        result.warnings.push_back(
            {paths[i], 0,
             "the image is " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                 " pixels but " + std::to_string(reference_count) + " of the " +
                 std::to_string(readable) + " readable images are " +
                 std::to_string(result.image_width) + " x " + std::to_string(result.image_height) +
                 " (one camera at one resolution); skipped"});
        ++result.num_other_size;
        continue;
      }
      if (o.state == ImageOutcome::kRejected) {
        ++result.num_rejected;
        result.warnings.push_back(
            {paths[i], 0,
             (options.circles ? std::string("the circle grid fails the check: ")
                              : "the " + std::string(detector_name(o.corners.detector)) +
                                    " detector's board fails the check: ") +
                 o.error + "; skipped"});
        continue;
      }
      if (o.state == ImageOutcome::kNoBoard) {
        ++result.num_without_board;
        std::string why;
        if (options.charuco) {
          why = "no corners of the ChArUco board of " + pattern_text(pattern) +
                " squares found (at least " + std::to_string(options.charuco->min_corners) + ")";
        } else if (options.circles) {
          why = "no complete " + circle_grid_text(*options.circles) + " found";
        } else {
          why = "no complete chessboard of " + pattern_text(pattern) + " inner corners found";
        }
        result.warnings.push_back({paths[i], 0, why + "; skipped"});
        continue;
      }
      if (o.larger_pattern && larger_pattern_image.empty()) {
        larger_pattern_image = paths[i];
        larger_pattern = *o.larger_pattern;
      }
      result.views.push_back(to_view(o.corners, square));
      result.corners.push_back(std::move(o.corners));
      result.files.push_back(paths[i]);
    }
    if (!larger_pattern_image.empty()) {
      // A board of a x b inner corners is found by either pattern, a x b or b x a, and the
      // detection may run either way along it: say the larger board the way the pattern
      // was given (the longer side first if the pattern's is).
      cv::Size larger = larger_pattern;
      if ((pattern.width >= pattern.height) != (larger.width >= larger.height) &&
          larger.width != larger.height) {
        std::swap(larger.width, larger.height);
      }
      const std::string given = std::to_string(pattern.width) + "x" + std::to_string(pattern.height);
      result.pattern_warning = IoError{
          larger_pattern_image, 0,
          "the chessboard goes on past the " + pattern_text(pattern) +
              " inner corners found (squares alternate beyond them): it has at least " +
              pattern_text(larger) + " inner corners (" + std::to_string(larger.width + 1) +
              " x " + std::to_string(larger.height + 1) + " squares), so --pattern " + given +
              " finds only part of it; check --pattern"};
    }
    if (readable == 0) {
      std::string why;
      if (!detail::image_codecs_available(&why)) why = " (" + why + ")";
      result.errors.push_back({source, 0,
                               "none of the " + std::to_string(names.size()) +
                                   " image files can be read" + why});
      result.image_width = result.image_height = 0;
    } else if (result.errors.empty() && result.views.empty() && options.charuco) {
      result.errors.push_back({source, 0,
                               "no image holds corners of the ChArUco board of " +
                                   pattern_text(pattern) + " squares (" +
                                   options.charuco->dictionary + "): check --pattern, "
                                   "--marker and --dictionary"});
    } else if (result.errors.empty() && result.views.empty() && options.circles) {
      result.errors.push_back(
          {source, 0,
           "no image holds a complete " + circle_grid_text(*options.circles) +
               (result.num_rejected > 0 ? " that passes the check" : "") +
               ": check --pattern (circles per row x rows, as cv::findCirclesGrid counts "
               "them: OpenCV's asymmetric sample is 4x11) and --target (circles: symmetric, "
               "acircles: asymmetric)"});
    } else if (result.errors.empty() && result.views.empty()) {
      result.errors.push_back(
          {source, 0,
           "no image holds a complete chessboard of " + pattern_text(pattern) +
               " inner corners (cols x rows); the pattern counts inner corners, one fewer "
               "than the squares along each side"});
    }
    return finish();
  }

 private:
  std::chrono::steady_clock::time_point start_;
  DetectDirResult result_;
};

}  // namespace

bool is_image_file_name(const std::string& name) { return detail::is_image_file_name(name); }

DetectDirResult detect_corners_in_dir(const std::string& dir, cv::Size pattern, double square,
                                      const DetectOptions& options) {
  DetectRun run;
  DetectDirResult& result = run.result();
  if (!run.check_arguments(dir, pattern, square, options)) return run.finish();

  // List the directory; filesystem errors come back as codes, never exceptions.
  std::vector<std::string> names;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    result.errors.push_back({dir, 0, "cannot read the directory: " + ec.message()});
    return run.finish();
  }
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    std::error_code status_ec;
    if (!it->is_regular_file(status_ec)) {
      // A directory, FIFO, socket, dangling link or symlink loop named like an image is
      // read like one, to be skipped with a warning that says what it is (read_image_file
      // never blocks on a FIFO); other non-files are not images.
      if (detail::is_image_file_name(name)) names.push_back(name);
      continue;
    }
    if (detail::is_image_file_name(name)) {
      names.push_back(name);
    } else {
      result.notes.push_back(name + ": not an image file by its extension; not read");
    }
  }
  if (ec) {
    result.errors.push_back({dir, 0, "cannot read the directory: " + ec.message()});
    return run.finish();
  }
  std::sort(names.begin(), names.end(), natural_less);
  std::sort(result.notes.begin(), result.notes.end(), natural_less);
  if (names.empty()) {
    result.errors.push_back({dir, 0,
                             "no image files (.jpg, .png, .bmp, .tif, .pgm, ...)" +
                                 detail::subdirectories_hint(dir, detail::is_image_file_name)});
    return run.finish();
  }
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names) paths.push_back((fs::path(dir) / name).string());
  return run.detect(dir, paths, names, pattern, square, options);
}

DetectDirResult detect_corners_in_files(const std::vector<std::string>& paths,
                                        const std::string& source, cv::Size pattern,
                                        double square, const DetectOptions& options) {
  DetectRun run;
  DetectDirResult& result = run.result();
  if (!run.check_arguments(source, pattern, square, options)) return run.finish();
  if (paths.empty()) {
    result.errors.push_back({source, 0, "no image files given"});
    return run.finish();
  }
  // Files the caller named: one that is not there, or is a directory, is an error (the
  // images would silently be fewer than asked for); an unreadable one is skipped, as in
  // a directory.
  std::vector<std::string> names;
  names.reserve(paths.size());
  for (const std::string& path : paths) {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (ec || !fs::exists(status)) {
      result.errors.push_back({path, 0, "cannot read: " + (ec ? ec.message() : std::string("no such file"))});
    } else if (fs::is_directory(status)) {
      result.errors.push_back(
          {path, 0, "is a directory: give one directory alone, or image files"});
    } else if (!fs::is_regular_file(status)) {
      result.errors.push_back({path, 0, "not a regular file"});
    }
    names.push_back(fs::path(path).filename().string());
  }
  if (!result.errors.empty()) return run.finish();
  return run.detect(source, paths, names, pattern, square, options);
}

std::string corner_file_name(const std::string& image_name) {
  return fs::path(image_name).stem().string() + ".txt";
}

std::vector<IoError> write_corner_files(const std::string& out_dir,
                                        const std::vector<DetectedCorners>& corners) {
  std::vector<IoError> errors;
  std::map<std::string, std::string> image_of_file;
  for (const DetectedCorners& c : corners) {
    const std::string file = corner_file_name(c.name);
    const auto [it, inserted] = image_of_file.emplace(file, c.name);
    if (!inserted) {
      errors.push_back({(fs::path(out_dir) / file).string(), 0,
                        "both " + it->second + " and " + c.name +
                            " would be written here; rename one of the images"});
    }
  }
  if (!errors.empty()) return errors;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    errors.push_back({out_dir, 0, "cannot create the directory: " + ec.message()});
    return errors;
  }
  for (const DetectedCorners& c : corners) {
    const std::string path = (fs::path(out_dir) / corner_file_name(c.name)).string();
    IoStatus status = c.board_points.empty()
                          ? write_grid_corner_file(path, c.rows, c.cols, to_grid_corners(c))
                          : write_point_corner_file(path, to_view(c, 1.0));
    if (!status.ok()) errors.push_back(*status.error);
  }
  return errors;
}

}  // namespace camcalib
