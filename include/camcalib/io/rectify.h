// Rectification of a stereo pair's images (calib_app rectify): both cameras' images
// remapped so that corresponding points share a row (a vertical rig: a column), as
// cv::stereoRectify with zero disparity, and the measured rectification error: the
// chessboard corners found in both images of a pair, rectified, and their disparity across
// the baseline (should be 0), mean / RMS / max over every corner.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/camera.h"
#include "camcalib/io/io_error.h"
#include "camcalib/io/rig_io.h"
#include "camcalib/se3.h"

namespace camcalib {

/// A stereo pair read from a rig file: camcalib rig JSON (its first two cameras) or
/// OpenCV's stereo YAML (M1 D1 M2 D2 R T, image_width, image_height).
struct StereoFile {
  std::vector<std::string> names;  ///< From the JSON; empty for OpenCV's YAML.
  Camera camera1, camera2;
  SE3 T_2_1;  ///< Camera 1 (the reference) to camera 2.
  std::optional<IoError> error;
  bool ok() const { return !error.has_value(); }
};
StereoFile read_stereo_calibration(const std::string& path);

struct RectifyOptions {
  /// The chessboard's (cols, rows) inner corners: when set, the error is measured.
  std::optional<cv::Size> pattern;
  FrameMatching match = FrameMatching::kName;
};

struct RectifyResult {
  StereoRectification rectification;
  std::vector<std::string> written;  ///< Rectified images, camera 1's then camera 2's per pair.
  std::vector<IoError> errors;       ///< Any: nothing written.
  std::vector<IoError> warnings;     ///< Pairs skipped (unreadable, other size, no board).
  int num_pairs = 0;
  int measured_pairs = 0;  ///< Pairs with the board found in both images.
  int num_points = 0;
  /// Disparity across the baseline of the rectified corners (v2 - v1, or u2 - u1 for a
  /// vertical rig), pixels.
  double mean_abs_px = 0.0, rms_px = 0.0, max_abs_px = 0.0;
  std::string worst_pair;  ///< Camera 1's image of the pair with the largest |disparity|.
  int worst_point = -1;    ///< Its corner (row-major index).
  bool ok() const { return errors.empty(); }
};

/// Rectifies every pair of images of `dir1` and `dir2` (matched as calib_app rig matches
/// frames) into `out_dir`/`name1`/ and `out_dir`/`name2`/ (same file names).
RectifyResult rectify_stereo_dirs(const StereoFile& stereo, const std::string& name1,
                                  const std::string& dir1, const std::string& name2,
                                  const std::string& dir2, const std::string& out_dir,
                                  const RectifyOptions& options = {});

namespace detail {
/// Pairs two images' rectified corners of one board for the disparity: the counts must be
/// equal and the first-to-last corner directions agree (positive dot product); when they
/// do not and the pattern looks the same turned 180 degrees (`ambiguous`), `second` is
/// reversed if that makes them agree. False, with `problem` set, when the pair cannot be
/// measured.
bool pair_rectified_corners(const std::vector<cv::Point2d>& first, std::vector<cv::Point2d>* second,
                            bool ambiguous, std::string* problem);
}  // namespace detail

}  // namespace camcalib
