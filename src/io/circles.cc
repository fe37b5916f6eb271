// Circle-grid detection and pictures; see camcalib/io/circles.h.
#include "camcalib/io/circles.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <utility>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace camcalib {
namespace {

bool to_gray(const cv::Mat& image, cv::Mat* gray) {
  if (image.empty() || image.dims != 2 || image.depth() != CV_8U) return false;
  switch (image.channels()) {
    case 1: *gray = image; return true;
    case 3: cv::cvtColor(image, *gray, cv::COLOR_BGR2GRAY); return true;
    case 4: cv::cvtColor(image, *gray, cv::COLOR_BGRA2GRAY); return true;
    default: return false;
  }
}

// OpenCV's default largest blob, in pixels: enough for circles of up to 40 px radius.
constexpr double kDefaultMaxBlobArea = 5000.0;

// The spacing of neighbouring blobs cv::findCirclesGrid is given (see detect_circle_grid).
constexpr double kFinderSpacing = 30.0;

// The factor that brings the median distance of each candidate to its nearest neighbour
// to kFinderSpacing; 1 when it is no more than that (the finder works there already).
// Measured on at most 500 of the candidates (evenly spread in their order), so that an
// image of thousands of blobs costs no more than a few million distances.
double finder_scale(const std::vector<cv::Point2f>& points) {
  std::vector<double> nearest;
  const std::size_t step = std::max<std::size_t>(1, points.size() / 500);
  for (std::size_t i = 0; i < points.size(); i += step) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < points.size(); ++j) {
      if (j != i) best = std::min(best, static_cast<double>(cv::norm(points[i] - points[j])));
    }
    nearest.push_back(best);
  }
  if (nearest.empty()) return 1.0;
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  const double median = nearest[nearest.size() / 2];
  return std::isfinite(median) && median > kFinderSpacing ? kFinderSpacing / median : 1.0;
}

void reverse_rows(DetectedCorners* c) {
  for (int r = 0; r < c->rows / 2; ++r) {
    std::swap_ranges(c->pixels.begin() + r * c->cols, c->pixels.begin() + (r + 1) * c->cols,
                     c->pixels.begin() + (c->rows - 1 - r) * c->cols);
  }
}

}  // namespace

const char* circle_grid_name(const CircleGrid& grid) {
  return grid.asymmetric ? "acircles" : "circles";
}

std::optional<std::string> check_circle_grid(const CircleGrid& grid) {
  if (grid.cols < 3 || grid.rows < 3 || grid.cols > 200 || grid.rows > 200) {
    return "a circle grid needs 3 to 200 circles along each side, not " +
           std::to_string(grid.cols) + " x " + std::to_string(grid.rows);
  }
  if (!(grid.radius > 0.0 && grid.radius < 0.5)) {
    return std::string("the circles' radius must be between 0 and half the spacing");
  }
  return std::nullopt;
}

Eigen::Vector2d circle_grid_point(const CircleGrid& grid, int row, int col) {
  // OpenCV's samples/cpp/calibration.cpp, calcBoardCornerPositions().
  return grid.asymmetric ? Eigen::Vector2d(2 * col + row % 2, row) : Eigen::Vector2d(col, row);
}

bool detect_circle_grid(const cv::Mat& image, const CircleGrid& grid, DetectedCorners* out) {
  if (out == nullptr || check_circle_grid(grid)) return false;
  try {
    cv::Mat gray;
    if (!to_gray(image, &gray)) return false;
    cv::SimpleBlobDetector::Params params;  // OpenCV's defaults: dark, convex, round blobs
    // A circle takes at most the image's area shared among the circles (a grid filling the
    // whole image with circles touching).
    params.maxArea = static_cast<float>(std::max(
        kDefaultMaxBlobArea, static_cast<double>(gray.total()) / (grid.cols * grid.rows)));
    const cv::Ptr<cv::SimpleBlobDetector> blobs = cv::SimpleBlobDetector::create(params);
    std::vector<cv::KeyPoint> keypoints;
    blobs->detect(gray, keypoints);
    const std::size_t count = static_cast<std::size_t>(grid.cols) * grid.rows;
    if (keypoints.size() < count) return false;
    // OpenCV's grid finder works in pixels with fixed neighbourhoods (tens of pixels): it
    // finds the asymmetric grid at 640 x 480 but not when the circles are 100 px apart, at
    // 1920 x 1440. So it is given the blobs' centres (cv::findCirclesGrid takes candidates
    // instead of an image when there is no blob detector) scaled so that neighbouring
    // blobs are about kFinderSpacing apart, and its grid is scaled back: the centres
    // returned are the blobs' own, at full resolution (to float rounding).
    std::vector<cv::Point2f> candidates;
    for (const cv::KeyPoint& k : keypoints) candidates.push_back(k.pt);
    const double scale = finder_scale(candidates);
    const int flags = grid.asymmetric ? cv::CALIB_CB_ASYMMETRIC_GRID : cv::CALIB_CB_SYMMETRIC_GRID;
    for (cv::Point2f& p : candidates) p *= static_cast<float>(scale);
    const auto find = [&](cv::Size pattern, std::vector<cv::Point2f>* found) {
      if (!cv::findCirclesGrid(candidates, pattern, *found, flags, cv::Ptr<cv::FeatureDetector>())) {
        return false;
      }
      for (cv::Point2f& p : *found) p *= static_cast<float>(1.0 / scale);
      return true;
    };
    std::vector<cv::Point2f> centres;
    if (!find(cv::Size(grid.cols, grid.rows), &centres)) {
      // OpenCV's symmetric finder looks for the pattern's rows along the image's longer
      // extent of the grid, and misses a grid turned by about 90 degrees (7 x 5 circles
      // seen 5 wide and 7 tall). A symmetric grid of cols x rows is one of rows x cols
      // turned: find that, and transpose its numbering back.
      std::vector<cv::Point2f> transposed;
      if (grid.asymmetric || grid.cols == grid.rows ||
          !find(cv::Size(grid.rows, grid.cols), &transposed) ||
          transposed.size() != count) {
        return false;
      }
      centres.resize(count);
      for (int r = 0; r < grid.rows; ++r) {
        for (int k = 0; k < grid.cols; ++k) centres[r * grid.cols + k] = transposed[k * grid.rows + r];
      }
    }
    if (centres.size() != count) return false;
    DetectedCorners result;
    result.rows = grid.rows;
    result.cols = grid.cols;
    result.circles = true;
    result.detector = ChessboardDetector::kAuto;
    for (const cv::Point2f& p : centres) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
      result.pixels.emplace_back(p.x, p.y);
    }
    // Handedness (columns clockwise from rows in the image), where turning the numbering
    // over is a symmetry of the grid: always for a symmetric one, for an asymmetric one
    // when its rows are odd (row i and row rows - 1 - i are then shifted alike).
    const auto at = [&result](int row, int col) { return result.pixels[row * result.cols + col]; };
    const Eigen::Vector2d along_row = at(0, grid.cols - 1) - at(0, 0);
    const Eigen::Vector2d along_col = at(grid.rows - 1, 0) - at(0, 0);
    const bool left_handed = along_row.x() * along_col.y() - along_row.y() * along_col.x() < 0.0;
    if (left_handed && (!grid.asymmetric || grid.rows % 2 == 1)) {
      reverse_rows(&result);
      result.reoriented = true;
    }
    result.origin_fixed = grid.asymmetric && grid.rows % 2 == 1;
    if (grid.asymmetric) {
      for (int r = 0; r < grid.rows; ++r) {
        for (int k = 0; k < grid.cols; ++k) result.board_points.push_back(circle_grid_point(grid, r, k));
      }
    }
    result.name = std::move(out->name);
    *out = std::move(result);
    return true;
  } catch (const std::exception&) {
    // cv::Exception from a malformed image; an allocation failure.
    return false;
  }
}

cv::Mat draw_circle_grid(const CircleGrid& grid, int px_per_spacing, int margin_px) {
  if (check_circle_grid(grid) || px_per_spacing < 4 || px_per_spacing > 100000) return cv::Mat();
  const double px = px_per_spacing;
  const double radius = grid.radius * px;
  if (margin_px < radius || margin_px > 1000000) return cv::Mat();
  const int extent_x = grid.asymmetric ? 2 * (grid.cols - 1) + 1 : grid.cols - 1;
  const double width = static_cast<double>(extent_x) * px + 2.0 * margin_px;
  const double height = static_cast<double>(grid.rows - 1) * px + 2.0 * margin_px;
  if (width * height > 1e9) return cv::Mat();
  cv::Mat picture(static_cast<int>(height), static_cast<int>(width), CV_8UC1, cv::Scalar(255));
  // Each circle darkens the pixels it covers, by area: pixels wholly inside are black,
  // those on its edge take the fraction of 8 x 8 samples inside.
  constexpr int kSamples = 8;
  for (int r = 0; r < grid.rows; ++r) {
    for (int k = 0; k < grid.cols; ++k) {
      const Eigen::Vector2d centre =
          Eigen::Vector2d::Constant(margin_px) + px * circle_grid_point(grid, r, k);
      const int u0 = std::max(0, static_cast<int>(std::floor(centre.x() - radius)) - 1);
      const int u1 = std::min(picture.cols - 1, static_cast<int>(std::ceil(centre.x() + radius)) + 1);
      const int v0 = std::max(0, static_cast<int>(std::floor(centre.y() - radius)) - 1);
      const int v1 = std::min(picture.rows - 1, static_cast<int>(std::ceil(centre.y() + radius)) + 1);
      for (int v = v0; v <= v1; ++v) {
        unsigned char* row = picture.ptr<unsigned char>(v);
        for (int u = u0; u <= u1; ++u) {
          // The pixel's centre, and its distance from the circle's edge.
          const double du = u + 0.5 - centre.x(), dv = v + 0.5 - centre.y();
          const double d = std::hypot(du, dv);
          if (d <= radius - 0.75) {
            row[u] = 0;
            continue;
          }
          if (d >= radius + 0.75) continue;
          int inside = 0;
          for (int i = 0; i < kSamples; ++i) {
            for (int j = 0; j < kSamples; ++j) {
              const double su = du - 0.5 + (j + 0.5) / kSamples;
              const double sv = dv - 0.5 + (i + 0.5) / kSamples;
              inside += su * su + sv * sv <= radius * radius;
            }
          }
          row[u] = static_cast<unsigned char>(
              std::lround(255.0 * (1.0 - static_cast<double>(inside) / (kSamples * kSamples))));
        }
      }
    }
  }
  return picture;
}

bool circle_centroid_offset(const Camera& camera, const SE3& T_cam_board,
                            const Eigen::Vector2d& centre, double radius,
                            Eigen::Vector2d* offset) {
  if (!(radius > 0.0) || !std::isfinite(radius)) return false;
  const Eigen::Matrix3d R = T_cam_board.rotation();
  Eigen::Vector2d centre_pixel;
  if (!camera.project(T_cam_board * Eigen::Vector3d(centre.x(), centre.y(), 0.0), &centre_pixel)) {
    return false;
  }
  // The integral in polar coordinates about the centre: dA = rho d rho d theta, each
  // sample weighted by the magnification |det(J_point R[:, 0:2])| of its board point.
  constexpr int kRadii = 12, kAngles = 36;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0.0;
  Eigen::Vector2d pixel;
  Eigen::Matrix<double, 2, 3> J;
  for (int i = 0; i < kRadii; ++i) {
    const double rho = radius * (i + 0.5) / kRadii;
    for (int j = 0; j < kAngles; ++j) {
      const double theta = 2.0 * M_PI * (j + 0.5) / kAngles;
      const Eigen::Vector3d board(centre.x() + rho * std::cos(theta),
                                  centre.y() + rho * std::sin(theta), 0.0);
      if (!camera.project(T_cam_board * board, &pixel, &J)) return false;
      const Eigen::Matrix2d J_board = J * R.leftCols<2>();
      const double w = std::abs(J_board.determinant()) * rho;
      sum += w * (pixel - centre_pixel);
      weight += w;
    }
  }
  if (!(weight > 0.0) || !sum.allFinite()) return false;
  *offset = sum / weight;
  return true;
}

CircleCalibration calibrate_circle_grid(const std::vector<View>& views,
                                        const CalibrationOptions& options, double radius,
                                        int rounds) {
  CircleCalibration out;
  out.views = views;
  out.result = calibrate(views, options);
  if (!out.result.ok()) return out;
  for (int round = 0; round < rounds; ++round) {
    std::vector<View> moved = views;
    double ssq = 0.0, largest = 0.0;
    int count = 0;
    for (size_t v = 0; v < moved.size() && v < out.result.views.size(); ++v) {
      const ViewResult& fitted = out.result.views[v];
      if (!fitted.used) continue;
      for (size_t k = 0; k < moved[v].image_points.size() && k < moved[v].board_points.size(); ++k) {
        Eigen::Vector2d offset;
        if (!circle_centroid_offset(out.result.camera, fitted.T_cam_board, moved[v].board_points[k],
                                    radius, &offset)) {
          continue;
        }
        moved[v].image_points[k] -= offset;
        ssq += offset.squaredNorm();
        largest = std::max(largest, offset.norm());
        ++count;
      }
    }
    CalibrationResult next = calibrate(moved, options);
    if (!next.ok()) break;
    out.result = std::move(next);
    out.views = std::move(moved);
    out.rounds = round + 1;
    out.rms_offset_px = count > 0 ? std::sqrt(ssq / count) : 0.0;
    out.max_offset_px = largest;
  }
  return out;
}

}  // namespace camcalib
