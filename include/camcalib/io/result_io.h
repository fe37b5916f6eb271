// Calibration result files (docs/formats.md, "Calibration result"): camcalib's JSON,
// OpenCV's YAML/XML (what cv::FileStorage writes and OpenCV's calibration sample
// reads), ROS camera_info YAML and a single-camera Kalibr camchain.yaml; and reading a
// camera back from any of them, e.g. for a SLAM system:
//
//   camcalib::CalibrationFile file = camcalib::read_calibration("camera.yaml");
//   if (!file.ok()) { std::cerr << file.error->to_string() << "\n"; return; }
//   const camcalib::Camera& camera = file.camera;   // image size 0 where unknown
//
// Every lens model (camcalib/models/models.h) is written the same way: the file code
// takes the names and orders from ModelInfo (opencv_order, ros_distortion_model,
// kalibr_*), never from a model's name. A format that has no place for a model (ROS for
// ds, Kalibr for opencv8) refuses it with a message; check_result_format() tells before
// a calibration is run.
//
// Every number is written so that it reads back to the same double (shortest
// round-trip decimal for JSON, ROS and Kalibr; cv::FileStorage's "%.16e", 17 significant
// digits, for OpenCV), and every file is replaced atomically: a failed write leaves
// nothing behind at the path. No function here throws.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"
#include "camcalib/compare.h"
#include "camcalib/uncertainty.h"
#include "camcalib/model_selection.h"
#include "camcalib/camera.h"
#include "camcalib/io/io_error.h"

namespace camcalib {

enum class ResultFormat {
  kJson,    ///< camcalib's own, everything in CalibrationResult.
  kOpenCv,  ///< cv::FileStorage YAML (or XML when the path ends in .xml).
  kRos,     ///< ROS camera_info YAML (needs the image size).
  kKalibr,  ///< Kalibr camchain.yaml with one camera, cam0 (needs the image size).
};

/// "json", "opencv", "ros", "kalibr".
const char* result_format_name(ResultFormat format);
/// The inverse of result_format_name(); nothing for other names.
std::optional<ResultFormat> parse_result_format(const std::string& name);
/// From the extension: .json -> kJson; .yaml, .yml, .xml -> kOpenCv; else nothing (ROS
/// and Kalibr files are .yaml too: they are chosen by name).
std::optional<ResultFormat> result_format_from_path(const std::string& path);
/// True for the formats that cannot be written without the image size (ROS, Kalibr).
bool result_format_needs_image_size(ResultFormat format);

/// Empty when `format` can hold a camera calibrated with `options` (its model, and the
/// parameters it estimates: skew, the coefficients); otherwise what is wrong, in words a
/// user can act on. ROS has no distortion model for ds and eucm; Kalibr has no opencv8,
/// no skew, and its radtan no k3. A held parameter that ends up non-zero (from an initial
/// guess) is only found when writing.
std::string check_result_format(ResultFormat format, const CalibrationOptions& options);

/// The calibration target, as the files record it (OpenCV's calibration sample writes
/// board_width, board_height and square_size).
struct BoardInfo {
  int cols = 0;  ///< Inner corners per row (OpenCV's board_width); 0 when unknown.
  int rows = 0;  ///< Inner corners per column (board_height); 0 when unknown.
  /// The side of a square, in the unit of the board points and of every tvec. Nothing
  /// when it was not given: the board points are then in squares, and the files say
  /// "1 (squares)".
  std::optional<double> square;
  std::string unit;  ///< The unit of `square` ("mm") when known; empty otherwise.
  /// A grid of circles whose centres were corrected for the centroid bias
  /// (calibrate_circle_grid()): their radius in spacings (`square`). Nothing otherwise.
  std::optional<double> circle_radius;
};

/// What a result file says beyond the CalibrationResult itself.
struct ResultFileOptions {
  std::string camera_name = "camera";  ///< ROS `camera_name`; Kalibr's rostopic.
  /// The board the views show; nothing: unknown (written as null / left out).
  std::optional<BoardInfo> board;
  /// The options calibrate() was run with, recorded in the file (JSON "options", OpenCV
  /// `options`, a comment in ROS and Kalibr files). Nothing: only what the result tells
  /// (the model and the estimated coefficients).
  std::optional<CalibrationOptions> calibration;
  /// --model auto's candidates and scores (JSON "model_selection"); empty: not written.
  std::vector<ModelCandidate> model_selection;
};

/// camcalib JSON. Image size `null` when the result's camera has none.
IoStatus write_json(const std::string& path, const CalibrationResult& result,
                    const ResultFileOptions& options = {});
/// OpenCV FileStorage YAML, or XML for a path ending in ".xml". Without an image size,
/// image_width / image_height are left out (OpenCV's readers then see 0) and a comment
/// says so. `warnings`, when not null, receives what OpenCV's functions will not see (a
/// non-zero skew).
IoStatus write_opencv_yaml(const std::string& path, const CalibrationResult& result,
                           const ResultFileOptions& options = {},
                           std::vector<std::string>* warnings = nullptr);
/// ROS camera_info YAML. Fails when the result has no image size or ROS has no
/// distortion model for the camera's model; warns (as write_opencv_yaml()) on skew.
IoStatus write_ros_yaml(const std::string& path, const CalibrationResult& result,
                        const ResultFileOptions& options = {},
                        std::vector<std::string>* warnings = nullptr);
/// Kalibr camchain.yaml with one camera. Fails without an image size, for a model
/// Kalibr does not have, and for a camera with a non-zero parameter Kalibr's model has no
/// place for (skew; k3 of pinhole-radtan).
IoStatus write_kalibr_yaml(const std::string& path, const CalibrationResult& result,
                           const ResultFileOptions& options = {});
/// One of the four by `format`.
IoStatus write_result(const std::string& path, ResultFormat format,
                      const CalibrationResult& result, const ResultFileOptions& options = {},
                      std::vector<std::string>* warnings = nullptr);

/// The text the writers above would write; for `kOpenCv`, `xml` selects XML. Fails for
/// what the writers refuse (ROS or Kalibr without an image size or for a model they do
/// not have), or if OpenCV throws. `*text` is set on success; `warnings`, when not
/// null, receives the warnings (replacing what it held).
IoStatus format_result(ResultFormat format, const CalibrationResult& result,
                       const ResultFileOptions& options, std::string* text, bool xml = false,
                       std::vector<std::string>* warnings = nullptr);

/// A distortion-free pinhole camera alone, with no calibration behind it (the camera of
/// undistorted images): camcalib JSON with camcalib_version, model "pinhole-radtan",
/// image_width, image_height (null when 0), intrinsics and zero distortion; or OpenCV
/// YAML (XML with `xml`) with image_width, image_height (left out when 0), camera_matrix
/// and zero distortion_coefficients (5x1). read_calibration() reads both back to the same
/// numbers. `note`, if not empty, is the JSON's "note" and a comment of OpenCV's file.
/// kRos is refused. `*text` is set on success.
IoStatus format_pinhole_camera(ResultFormat format, const Intrinsics& intrinsics, int image_width,
                               int image_height, const std::string& note, std::string* text,
                               bool xml = false);

/// A camera read from a calibration file.
struct CalibrationFile {
  Camera camera;                   ///< Image size 0 x 0 when the file has none.
  ResultFormat format = ResultFormat::kJson;
  /// camcalib JSON's "projection_uncertainty" grid (distance, step_px, columns, rows,
  /// values_px; null values read as -1), when the file has one (not null).
  std::optional<UncertaintyGrid> projection_uncertainty;
  std::optional<IoError> error;

  bool ok() const { return !error.has_value(); }
};

/// Reads the camera from camcalib JSON (by a leading '{'), or through cv::FileStorage
/// from OpenCV YAML/XML/JSON, ROS camera_info YAML or a Kalibr camchain.yaml (its cam0).
/// OpenCV and ROS files: `distortion_model` (a camcalib model name, or a ROS one) decides
/// the model; without it the distortion vector is OpenCV's standard one (4, 5, 8, 12 or
/// 14 values: pinhole-radtan, or opencv8 when k4..k6 are not all zero; thin-prism and
/// tilt coefficients must be zero). Errors name the key, with its line for JSON; a
/// "projection_uncertainty" that is present but malformed is an error too.
CalibrationFile read_calibration(const std::string& path);

/// The JSON of `calib_app compare` (docs/formats.md): the reference file, the distance
/// (null: infinity) and one entry per other file with "median_px", "p95_px", "max_px", the
/// fitted "rotation_rvec" (A to B, radians) and "translation", what the fit used ("fit":
/// "uncertainties" or "central", "focus_radius_px": null for the whole image), and the grid of differences;
/// the first comparison's median_px, p95_px and max_px also at the top level. Written
/// atomically.
IoStatus write_comparison_json(const std::string& path, const std::vector<std::string>& files,
                               double distance, const std::vector<CameraDifference>& differences);

}  // namespace camcalib
