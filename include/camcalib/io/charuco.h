// ChArUco boards (OpenCV's cv::aruco, from libopencv-contrib-dev): detection of partial
// views and pictures of the board to print.
//
//   camcalib::CharucoBoard board;              // 11 x 8 squares, DICT_5X5_100
//   board.marker = 0.75;                       // marker side / square side
//   camcalib::DetectedCorners found;
//   if (camcalib::detect_charuco(gray, board, &found)) views.push_back(to_view(found, 28.0));
//
// The board is OpenCV's cv::aruco::CharucoBoard::create(squares_x, squares_y, 1, marker,
// dictionary): `squares_x` x `squares_y` squares (not inner corners), markers in the white
// squares, corner ids and board coordinates as OpenCV defines them (corner id i is
// chessboardCorners[i], in squares). A view holds the corners whose neighbouring markers
// were found: a board partly outside the image gives a partial view, each corner with its
// board point, so that views near the image corners, where distortion matters most, can be
// used.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/io/detect.h"
#include "camcalib/io/io_error.h"

namespace camcalib {

// CharucoBoard (the board's description) is in detect.h, for DetectOptions::charuco.

/// The cv::aruco::PREDEFINED_DICTIONARY_NAME of "DICT_5X5_100" etc.; nullopt if unknown.
std::optional<int> aruco_dictionary_id(const std::string& name);

/// "DICT_4X4_50, DICT_4X4_100, ...": the names aruco_dictionary_id() knows.
std::string aruco_dictionary_names();

/// Why `board` cannot be used (too few squares, marker out of (0, 1), unknown dictionary,
/// more markers than the dictionary holds); nullopt when it can.
std::optional<std::string> check_charuco_board(const CharucoBoard& board);

/// Detects the markers, then the chessboard corners between them
/// (cv::aruco::interpolateCornersCharuco, which refines them with cv::cornerSubPix), in
/// `image` (8-bit, 1, 3 or 4 channels). On success `*out` holds the found corners: `pixels`,
/// `ids` and `board_points` (in squares) of each, rows = cols = 0 (no grid), detector
/// kAuto. False, `*out` untouched, when fewer than `board.min_corners` corners are found or
/// the board is invalid. `out->name` is kept.
bool detect_charuco(const cv::Mat& image, const CharucoBoard& board, DetectedCorners* out);

/// A picture of the board to print: `px_per_square` pixels per square, a white margin of
/// `margin_px` on each side, 8-bit grey. Empty when the board is invalid.
cv::Mat draw_charuco_board(const CharucoBoard& board, int px_per_square, int margin_px);

/// A chessboard of `pattern` = (cols, rows) inner corners to print, square (0, 0) dark as
/// detect.h expects: (cols + 1) x (rows + 1) squares of `px_per_square`, margin `margin_px`.
cv::Mat draw_chessboard(cv::Size pattern, int px_per_square, int margin_px);

/// Writes an 8-bit grey picture as a PNG whose pHYs chunk says `dpi` dots per inch, so
/// that it prints at its intended size (px / dpi inches), atomically. The way to print a
/// board: `calib_app board` (docs/calib_app.md).
IoStatus write_board_png(const std::string& path, const cv::Mat& picture, double dpi);

}  // namespace camcalib
