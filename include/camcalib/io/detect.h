// Chessboard detection: images in, grid corners (and camcalib::View) out.
//
//   camcalib::DetectOptions options;                  // SB detector, classic fallback
//   camcalib::DetectDirResult found =
//       camcalib::detect_corners_in_dir("images/", cv::Size(9, 6), 25.0, options);
//   for (const auto& w : found.warnings) std::cerr << w.to_string() << "\n";
//   if (found.ok()) calibrate(found.views, calibration_options);
//
// The pattern is given as OpenCV gives it: cv::Size(cols, rows), the number of *inner*
// corners per row and per column (a board of 10 x 7 squares is 9 x 6). The corner in grid
// row `row` and column `col` is the board point (col * square, row * square), as in the
// grid corner-file format (docs/formats.md).
//
// Grid orientation. A detector may number the same physical board from either end, so
// that (0, 0) is a different corner in different images. By default every detection is
// normalised (see DetectOptions::normalise_orientation) so that, seen in the image,
// columns run from the row direction clockwise (like u and v) and the square between
// corners (0, 0), (0, 1), (1, 0), (1, 1) is a dark one. On a board with an odd number of
// rows + cols (e.g. 9 x 6) this fixes the physical origin in every view; where rows + cols
// is even the board looks the same turned by 180 degrees and only the handedness is
// fixed; square patterns (rows == cols) keep a 90-degree ambiguity. cv::calibrateCamera
// and camcalib::calibrate() accept any of these labelings view by view (each is a valid
// planar grid); only the poses depend on it.
//
// Nothing here throws; OpenCV exceptions on bad images are caught and become warnings.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/io/io_error.h"

namespace camcalib {

enum class ChessboardDetector {
  /// Fast and accurate at any resolution: the image reduced by a power of two to at most
  /// 1280 pixels on its longer side (not at all up to that), the classic detector on it,
  /// cv::findChessboardCornersSB where that finds no board or one that fails
  /// check_detection() (on that image halved first, its corners kept when they pass the
  /// check; else on it whole); corners found on a reduced image are then refined at full
  /// resolution by cv::cornerSubPix with a half window of
  /// DetectOptions::refine_window_fraction (0.3) of the smallest corner spacing
  /// (bench/README.md: accuracy and time against the other two).
  kAuto,
  /// cv::findChessboardCornersSB (CALIB_CB_EXHAUSTIVE | CALIB_CB_ACCURACY) only.
  kSectorBased,
  /// cv::findChessboardCorners (CALIB_CB_ADAPTIVE_THRESH | CALIB_CB_NORMALIZE_IMAGE)
  /// followed by cv::cornerSubPix, as OpenCV's calibration sample does.
  kClassic,
};

/// "auto", "sb", "classic".
const char* detector_name(ChessboardDetector detector);

/// What one image is doing in detect_corners_in_dir(), for a progress display.
struct DetectProgress {
  int done = 0;                  ///< Images finished so far, this one included.
  int total = 0;                 ///< Images to process.
  std::string name;              ///< File name (no directory) of the image just finished.
  bool found = false;            ///< Whether it held a board.
  double elapsed_seconds = 0.0;  ///< Since detect_corners_in_dir() started.
  /// Estimated seconds until the last image is done (elapsed / done * remaining).
  double eta_seconds = 0.0;
};

/// A ChArUco board as cv::aruco::CharucoBoard::create() makes it (charuco.h).
struct CharucoBoard {
  int squares_x = 11;  ///< Squares along the board's x axis (OpenCV's squaresX).
  int squares_y = 8;   ///< Squares along y.
  double marker = 0.75;  ///< Marker side as a fraction of the square side, in (0, 1).
  std::string dictionary = "DICT_5X5_100";  ///< A cv::aruco predefined dictionary.
  /// Views with fewer corners are taken as holding no board.
  int min_corners = 6;
};

/// A grid of circles as OpenCV's calibration sample and cv::findCirclesGrid define it
/// (circles.h): `cols` x `rows` circles (OpenCV's patternSize), dark on white. Symmetric:
/// circle (row i, col j) at board point (j, i) spacings; asymmetric (OpenCV's
/// "acircles"): at (2 j + i % 2, i), every other row shifted by one spacing, so that the
/// circles of a row are two spacings apart.
struct CircleGrid {
  int cols = 4;
  int rows = 11;
  bool asymmetric = true;
  /// The circles' radius in spacings, for draw_circle_grid() only (the detector does not
  /// need it): 0.2, as OpenCV's pattern generator (doc/pattern_tools/gen_pattern.py,
  /// radius_rate 5) draws them.
  double radius = 0.2;
};

struct DetectOptions {
  /// Detect this circle grid (circles.h: detect_circle_grid()) instead of a chessboard;
  /// the pattern of detect_corners_in_dir() must then be its (cols, rows). Verified by
  /// check_detection() as chessboards are.
  std::optional<CircleGrid> circles;
  /// Detect this ChArUco board (charuco.h: detect_charuco(), partial views) instead of a
  /// chessboard; the pattern of detect_corners_in_dir() is then its squares, and the
  /// views are not checked by check_detection() (they have no full grid).
  std::optional<CharucoBoard> charuco;  ///< At most one of `circles` and `charuco`.
  ChessboardDetector detector = ChessboardDetector::kAuto;
  /// cornerSubPix of the classic detector: winSize is the *half* side of the search
  /// window (11 -> 23 x 23 pixels, OpenCV's sample value); zeroZone is (-1, -1); stop
  /// after `subpix_max_iterations` or when a step is below `subpix_epsilon` pixels.
  int subpix_half_window = 11;
  int subpix_max_iterations = 30;
  double subpix_epsilon = 0.001;
  /// The auto detector's refinement at full resolution (images reduced for the search):
  /// cv::cornerSubPix's half window as a fraction of the smallest corner spacing: 0.3, the
  /// most accurate of 0.1 to 0.4 at 1920 x 1440 and more accurate than the sector-based
  /// detector at 12 megapixels (bench/README.md, detect_bench --sweep-window).
  double refine_window_fraction = 0.3;
  /// Renumber each detection to the canonical orientation described in the file comment.
  bool normalise_orientation = true;
  /// Images of more pixels are skipped with a warning, refused from their header before
  /// anything is decoded (a small PNG can declare 20000 x 20000 pixels).
  std::uint64_t max_pixels = 100'000'000;
  /// Check every detection of detect_corners_in_dir() with check_detection() and skip,
  /// with a warning saying why, the views that fail.
  bool verify = true;
  /// check_detection()'s tolerance: a corner may be this many pixels plus this fraction
  /// of the local square size from where its neighbours put it.
  double verify_tolerance_px = 1.0;
  double verify_tolerance_squares = 0.12;
  /// detect_corners_in_dir() on chessboards: look past each side of every board found for
  /// another row of squares alternating as the board's do, i.e. a board larger than the
  /// pattern (DetectDirResult::pattern_warning). cv::findChessboardCorners finds a smaller
  /// pattern inside a larger board, so a --pattern short of the board would otherwise
  /// calibrate silently from a part of it (a different part in different views). Costs a
  /// few hundred grey-level samples per board.
  bool check_larger_pattern = true;
  /// Worker threads for detect_corners_in_dir(); 0: one per hardware thread.
  int num_threads = 0;
  /// Called once per image as it finishes, in the order they finish, always on the
  /// thread that called detect_corners_in_dir() (never concurrently). May be empty.
  std::function<void(const DetectProgress&)> progress;
};

/// One detected board.
struct DetectedCorners {
  std::string name;  ///< The image's file name without directory; empty if not from a file.
  int rows = 0;      ///< Inner-corner rows (the pattern's height).
  int cols = 0;      ///< Inner-corner columns (the pattern's width).
  /// rows * cols pixels (u, v), row-major: corner (row, col) is pixels[row * cols + col].
  std::vector<Eigen::Vector2d> pixels;
  /// The detector that found the board: kSectorBased or kClassic (never kAuto).
  ChessboardDetector detector = ChessboardDetector::kClassic;
  /// True when normalisation renumbered the detector's output.
  bool reoriented = false;
  /// False when the squares' colours could not be told apart, so that the 180-degree
  /// ambiguity was left as the detector returned it.
  bool origin_fixed = false;
  /// A target without a full grid (ChArUco, charuco.h): rows = cols = 0, and each pixel
  /// has its corner id and board point (in squares) here, parallel to `pixels`. Empty for
  /// a chessboard, whose board points follow from rows and cols.
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> board_points;
  /// A circle grid (circles.h): `pixels` are the circles' centres, in grid order as for a
  /// chessboard. An asymmetric grid also fills `board_points` (in spacings), whose
  /// geometry is not (col, row), so that its corner files are in the point format.
  bool circles = false;
};

/// True when a chessboard of `pattern` = (cols, rows) inner corners looks the same turned
/// by 180 degrees in its plane: both counts even or both odd (rows + cols even). Its
/// detections can number the corners from either end (detect.h's normalisation cannot fix
/// the origin): harmless for one camera, but two cameras of a rig may then number one
/// frame's corners differently, so a rig must resolve the turn across its cameras or skip
/// the frame. A square pattern (rows == cols) is also ambiguous by 90 degrees.
bool pattern_is_ambiguous(cv::Size pattern);

/// Checks that a detection is a chessboard (or a circle grid) seen through a smooth lens,
/// in grid order:
///   - every cell (r, c)-(r, c+1)-(r+1, c+1)-(r+1, c) is a convex quadrilateral turning the
///     same way as cell (0, 0): the numbering runs along the rows and columns, unfolded;
///   - every corner lies within `tolerance_px` + `tolerance_squares` x the local square
///     size (its mean distance to its grid neighbours) of where the homography fitted to
///     its 8 neighbours in the 3 x 3 window around it (shifted inward on the board's
///     border) puts it (the neighbours at their board points: (col, row), or `board_points`
///     where a detection has them for its rows x cols grid, an asymmetric circle grid).
///     Any smooth distortion is locally a homography plus a small
///     curvature, so this accepts radial, tangential and fisheye distortion alike
///     (tests/render_calibration_test.cc: every view up to 190 degrees passes) and
///     rejects a corner that is off its neighbours' grid by more than a fraction of a
///     square (a detector that locked onto the wrong edge, or a mis-numbered grid).
/// nullopt when the detection passes; else why not, e.g. "corner (row 3, col 5) is 2.4
/// px from where its neighbours put it (tolerance 1.2 px)".
std::optional<std::string> check_detection(const DetectedCorners& corners,
                                           double tolerance_px = 1.0,
                                           double tolerance_squares = 0.12);

/// Whether the chessboard of `corners` (a full rows x cols grid found in `image`, 8-bit, 1,
/// 3 or 4 channels) goes on past the corners found, i.e. the board is larger than the
/// pattern: the inner-corner counts (cols, rows) of the larger board seen, in the
/// detection's numbering; nullopt when it is not (or the squares cannot be told apart).
/// Along each side, the ring of cells between one and two squares beyond the outermost
/// corners is sampled at its cell centres (placed by the homography of the three rows or
/// columns of corners nearest that side): past a board of exactly the pattern lies its
/// white margin, past a larger one another row of squares. A side whose ring alternates as
/// the board's squares do (at least 3 cells in the image, 80% of them on the side of the
/// board's mid grey their place calls for, light and dark apart by half the board's
/// contrast) adds a corner row or column, and each further ring that alternates one more
/// (up to 4 per side). DetectOptions::check_larger_pattern runs it on every board.
std::optional<cv::Size> larger_board_pattern(const cv::Mat& image, const DetectedCorners& corners);

/// The board points (col * square, row * square) and pixels of a detection.
View to_view(const DetectedCorners& corners, double square = 1.0);

/// The detection as (row, col, pixel) triples for write_grid_corner_file().
std::vector<GridCorner> to_grid_corners(const DetectedCorners& corners);

/// Finds a chessboard of `pattern` = (cols, rows) inner corners in `image` (8-bit, 1, 3
/// or 4 channels; colour is converted to grey). Returns false, leaving `*out` untouched,
/// when there is no complete board, the image is empty or unsupported, or the pattern is
/// smaller than 3 x 3. `out->name` is left as it was.
bool detect_chessboard(const cv::Mat& image, cv::Size pattern, DetectedCorners* out,
                       const DetectOptions& options = {});

/// The boards found in the images of a directory.
struct DetectDirResult {
  /// One per image holding a board, in natural order of the file names; board points
  /// scaled by `square`; `name` is the image's file name. Empty when there are errors.
  std::vector<View> views;
  std::vector<DetectedCorners> corners;  ///< Parallel to `views`.
  std::vector<std::string> files;        ///< The path of each view, parallel to `views`.
  /// What makes the directory unusable: it cannot be listed, holds no image, no image
  /// can be read, no image holds a board, bad arguments.
  std::vector<IoError> errors;
  /// Images that are skipped, one warning each: files that cannot be read as images (not
  /// a regular file, empty, not an image, truncated, damaged, over max_pixels), images of
  /// another size than the reference, images without a complete board.
  std::vector<IoError> warnings;
  /// Entries that are not images by their extension and were not read.
  std::vector<std::string> notes;
  /// Set when a chessboard found goes on past the pattern's corners on one or more sides
  /// (DetectOptions::check_larger_pattern): the board is probably larger than the pattern,
  /// by one corner row or column per such side. Names the first such image (in the views'
  /// order) and the likely pattern; the views are kept (a warning, not an error).
  std::optional<IoError> pattern_warning;
  /// The reference size: the one most readable images share (on a tie, the first such
  /// image's); images of other sizes are skipped with a warning. 0 when none is readable.
  int image_width = 0;
  int image_height = 0;
  int num_images = 0;    ///< Image files looked at.
  /// Readable images without a complete board of the pattern (a wrong pattern when most
  /// images are such).
  int num_without_board = 0;
  int num_other_size = 0;  ///< Readable images of another size than the reference.
  int num_rejected = 0;    ///< Detections that failed check_detection() (skipped).
  double seconds = 0.0;  ///< Wall time.

  bool ok() const { return errors.empty(); }
};

/// Detects `pattern` = (cols, rows) inner corners in every image file of `dir` (by
/// extension: .jpg .jpeg .png .bmp .tif .tiff .pgm .ppm .pbm .pnm .webp .jp2, any case;
/// not recursive), on `options.num_threads` threads. The output order is the natural
/// order of the file names whatever the threads do. `square` (> 0) scales the views.
DetectDirResult detect_corners_in_dir(const std::string& dir, cv::Size pattern,
                                      double square = 1.0, const DetectOptions& options = {});

/// Detects `pattern` in each of `paths`, image files read whatever their names, in the
/// order given (the views and messages keep it); otherwise as detect_corners_in_dir():
/// unreadable images and images without a board are warnings, `name` is each file's
/// name without directory. A path that does not exist, is a directory or is not a
/// regular file is an error. `source` names the set in errors about all of them (no
/// image can be read, none holds a board), e.g. the glob pattern the paths came from.
DetectDirResult detect_corners_in_files(const std::vector<std::string>& paths,
                                        const std::string& source, cv::Size pattern,
                                        double square = 1.0, const DetectOptions& options = {});

/// True when `name` has one of the extensions detect_corners_in_dir() reads (any case).
bool is_image_file_name(const std::string& name);

/// The corner-file name of an image: its name with the extension replaced by ".txt"
/// ("left01.jpg" -> "left01.txt").
std::string corner_file_name(const std::string& image_name);

/// Writes one corner file per detection into `out_dir` (created if missing), named by
/// corner_file_name(): the grid format for a chessboard, the point format (X Y u v, in
/// squares) for a detection with board_points (ChArUco). Returns one error per file that could not be written, and an
/// error (writing nothing) when two images would share a corner-file name.
std::vector<IoError> write_corner_files(const std::string& out_dir,
                                        const std::vector<DetectedCorners>& corners);

}  // namespace camcalib
