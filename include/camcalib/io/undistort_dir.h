// Undistortion of every image of a directory (calib_app undistort, docs/calib_app.md):
//
//   camcalib::CalibrationFile file = camcalib::read_calibration("camera.json");
//   camcalib::UndistortDirOptions options;
//   options.undistort.alpha = camcalib::kKeepAllPixels;
//   camcalib::UndistortDirResult done =
//       camcalib::undistort_images_in_dir(file.camera, "images/", "undistorted/", options);
//
// The maps are built once (build_undistort_maps()) and applied on several threads. Each
// output file has the input's name and format (by its extension) and is replaced
// atomically. Beside the images go the camera they were rendered for (a pinhole camera
// without distortion, of the new intrinsics and size), as kUndistortedCameraJson and
// kUndistortedCameraYaml, also replaced atomically, so that read_calibration() gives the
// camera of the copies. Nothing here throws.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/camera.h"
#include "camcalib/io/detect.h"
#include "camcalib/io/io_error.h"
#include "camcalib/io/undistort.h"

namespace camcalib {

/// The image files of `dir` by extension (those detect_corners_in_dir() reads), in
/// natural order, as file names. Other regular files go to `*ignored` if not null.
/// False, with `*error` set, when the directory cannot be listed.
bool list_image_files(const std::string& dir, std::vector<std::string>* names,
                      std::vector<std::string>* ignored, IoError* error);

/// File names of the undistorted images' camera, in the output directory: camcalib JSON
/// and OpenCV YAML (result_io.h, format_pinhole_camera()).
constexpr const char* kUndistortedCameraJson = "undistorted_camera.json";
constexpr const char* kUndistortedCameraYaml = "undistorted_camera.yaml";

struct UndistortDirOptions {
  /// alpha or fov_deg, square_pixels, interpolation, map type; new_size must be empty.
  UndistortOptions undistort;
  int num_threads = 0;         ///< 0: one per hardware thread.
  /// Write kUndistortedCameraJson and kUndistortedCameraYaml into the output directory
  /// once at least one image was written.
  bool write_camera_files = true;
  /// Called once per image as it finishes, on the calling thread; `found` means written.
  std::function<void(const DetectProgress&)> progress;
};

struct UndistortDirResult {
  std::vector<std::string> written;  ///< Output paths, in natural order of the names.
  std::vector<std::string> camera_files;  ///< The camera files written (JSON, YAML).
  /// The directory is unusable: it cannot be listed or holds no image, no image can be
  /// read or none has the calibration's size, the output cannot be created or is the
  /// input directory, the maps cannot be built; or a camera file cannot be written.
  std::vector<IoError> errors;
  /// Images skipped: unreadable, of another size, or their output could not be written.
  std::vector<IoError> warnings;
  /// Files that are not images by their extension: "PATH: not an image file ...".
  std::vector<std::string> notes;
  Intrinsics intrinsics;           ///< Of the undistorted images (no distortion, no skew).
  cv::Rect valid_roi;              ///< Their region of valid pixels.
  double fov_deg = 0.0;            ///< Their horizontal field of view, 2 atan(width / (2 fx)).
  cv::Size image_size;             ///< Of the images (and their undistorted copies).
  int num_images = 0;
  double seconds = 0.0;

  bool ok() const { return errors.empty(); }
};

/// Writes an undistorted copy of every image of `in_dir` into `out_dir` (created). When
/// the camera has no image size, the first readable image sets it; images of another size
/// are skipped with a warning, since a calibration holds for one resolution.
UndistortDirResult undistort_images_in_dir(const Camera& camera, const std::string& in_dir,
                                           const std::string& out_dir,
                                           const UndistortDirOptions& options = {});

/// The same for the image files `in_paths` (from a list or a glob pattern), in their
/// order; `source` names them in the messages about all of them (e.g. the pattern). Each
/// copy takes its image's file name: two images of one name are an error, as is an image
/// in `out_dir`.
UndistortDirResult undistort_image_files(const Camera& camera, const std::vector<std::string>& in_paths,
                                         const std::string& source, const std::string& out_dir,
                                         const UndistortDirOptions& options = {});

}  // namespace camcalib
