// Circle grids (cv::findCirclesGrid), symmetric and asymmetric, as OpenCV's calibration
// sample offers them: detection and pictures of the grid to print.
//
//   camcalib::CircleGrid grid;                 // 4 x 11 circles, asymmetric ("acircles")
//   camcalib::DetectedCorners found;
//   if (camcalib::detect_circle_grid(gray, grid, &found) && !camcalib::check_detection(found))
//     views.push_back(to_view(found, 20.0));   // spacing 20 mm
//
// The geometry is that of OpenCV's calibration sample (samples/cpp/calibration.cpp,
// calcBoardCornerPositions) and pattern generator (doc/pattern_tools/gen_pattern.py):
// `cols` x `rows` is cv::findCirclesGrid's patternSize (circles per row, rows); circle
// (row i, col j) is at board point (j s, i s) in a symmetric grid and ((2 j + i % 2) s, i s)
// in an asymmetric one, s the spacing (--square). Detections come back in that grid order,
// row-major, like a chessboard's corners (detect.h), and are checked by check_detection().
//
// Orientation. Unlike a chessboard's squares, circles carry no colour to tell the grid
// from itself turned, so the numbering is fixed only as far as the grid's symmetry allows:
// a symmetric grid is numbered with columns clockwise from rows as seen in the image (as
// detect.h numbers chessboards) and keeps a 180-degree ambiguity (and 90 degrees when
// square). An asymmetric grid of an odd number of rows has no such ambiguity (the origin
// is fixed: the numbering with columns clockwise from rows); one of an even number of rows
// looks the same turned by 180 degrees and is numbered as cv::findCirclesGrid numbers it.
// Every numbering is a valid planar target for calibrate(); only the poses depend on it.
//
// Accuracy. A circle's centre is the centroid of a thresholded blob (cv::SimpleBlobDetector,
// averaged over thresholds), and the image of a circle's centre is not the centre of the
// circle's image: under perspective and distortion the blob's centroid is biased towards
// the nearer or more magnified side, by an amount that grows with the circle's radius
// squared (bench/README.md, tests/circles_test.cc: measured against rendered images).
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/camera.h"
#include "camcalib/io/detect.h"
#include "camcalib/se3.h"

namespace camcalib {

// CircleGrid (the grid's description) is in detect.h, for DetectOptions::circles.

/// "circles" or "acircles", as OpenCV's calibration sample names them.
const char* circle_grid_name(const CircleGrid& grid);

/// Why `grid` cannot be used (fewer than 3 circles along a side, more than 200, a radius
/// outside (0, 0.5) of the spacing, which would make neighbouring circles touch in a
/// symmetric grid); nullopt when it can.
std::optional<std::string> check_circle_grid(const CircleGrid& grid);

/// The board point of circle (row, col), in spacings (see the file comment).
Eigen::Vector2d circle_grid_point(const CircleGrid& grid, int row, int col);

/// Finds the circle grid in `image` (8-bit, 1, 3 or 4 channels): the blobs of a
/// cv::SimpleBlobDetector whose largest blob scales with the image (OpenCV's default of
/// 5000 pixels misses the circles of a close board at camera resolutions), at full
/// resolution, then cv::findCirclesGrid with CALIB_CB_SYMMETRIC_GRID or
/// CALIB_CB_ASYMMETRIC_GRID on their centres scaled to about 30 px apart (its grid finder
/// works with fixed neighbourhoods of tens of pixels and misses grids of circles 100 px
/// apart), the grid scaled back; a symmetric grid missed is looked for with rows and
/// columns swapped (OpenCV misses one turned by about 90 degrees) and renumbered. On
/// success `*out` holds rows x cols centres in
/// grid order (renumbered as the file comment says), `circles` set, `board_points` (in
/// spacings) for an asymmetric grid, detector kAuto. False, `*out` untouched, when no
/// complete grid is found or `grid` is invalid. `out->name` is kept. Not checked: call
/// check_detection() (detect_corners_in_dir() does).
bool detect_circle_grid(const cv::Mat& image, const CircleGrid& grid, DetectedCorners* out);

/// A picture of the grid to print, 8-bit grey: black circles of radius `grid.radius`
/// spacings on white, the centre of board point (X, Y) spacings at picture coordinates
/// (margin_px + X px_per_spacing, margin_px + Y px_per_spacing), where pixel (u, v) covers
/// [u, u + 1) x [v, v + 1) (in OpenCV's convention of integer pixel centres, half a pixel
/// less); edges anti-aliased by each pixel's covered area (8 x 8 samples). The
/// picture is (extent_x px + 2 margin_px) x ((rows - 1) px + 2 margin_px), extent_x =
/// cols - 1 spacings (symmetric) or 2 (cols - 1) + 1 (asymmetric). Empty when the grid is
/// invalid, px_per_spacing < 4 or the margin is smaller than a circle's radius.
cv::Mat draw_circle_grid(const CircleGrid& grid, int px_per_spacing, int margin_px);

/// The centroid bias of a circle's image through `camera` at pose `T_cam_board`: the
/// centroid of the image of the disc of `radius` (board units) around board point
/// (centre.x, centre.y, 0), which is what a blob detector measures, minus the projection of
/// the centre. The centroid is the integral of the pixel over the disc's image, taken over
/// the disc with the area magnification |det d pixel / d board| as weight (a midpoint rule
/// of 12 radii by 36 angles, exact to about 1e-4 of the offset for circles of tens of
/// pixels). False, `*offset` untouched, when a point of the disc does not project.
bool circle_centroid_offset(const Camera& camera, const SE3& T_cam_board,
                            const Eigen::Vector2d& centre, double radius,
                            Eigen::Vector2d* offset);

struct CircleCalibration {
  CalibrationResult result;  ///< Of the corrected centres (the last round).
  std::vector<View> views;   ///< The views with their centres corrected.
  int rounds = 0;            ///< Corrections applied.
  /// Of the correction of the last round, over the corrected points: RMS and largest
  /// |offset|, px.
  double rms_offset_px = 0.0;
  double max_offset_px = 0.0;
};

/// calibrate() from circle-grid detections with the centroid bias taken out: calibrate the
/// views as detected, then `rounds` times move every centre of a used view by minus its
/// circle_centroid_offset() at the fitted camera and pose (circles of `radius` board units)
/// and calibrate again from the moved centres (the offsets are computed from the detections
/// each round, so the rounds converge to detections = centroid of the fitted disc images).
/// Views not used (or points whose disc does not project) keep their detections. When a
/// round's calibration fails, the last result that did not is returned with the rounds
/// before it; `result.ok()` is false only when the first calibration fails.
CircleCalibration calibrate_circle_grid(const std::vector<View>& views,
                                        const CalibrationOptions& options, double radius,
                                        int rounds = 2);

}  // namespace camcalib
