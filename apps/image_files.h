// The images --images names, for calib_app's commands: one directory, or files given one
// by one or as a glob pattern that calib_app expands.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "camcalib/io/corner_io.h"

namespace camcalib::app {

/// One directory (read by detect_corners_in_dir()), or files, given one by one or as a glob
/// pattern that calib_app expands (quoted, so that the shell leaves it, as OpenCV's
/// calibration sample takes 'left*.jpg').
struct ImageFiles {
  bool directory = false;            ///< images[0] is a directory to read.
  std::vector<std::string> paths;    ///< Otherwise: the files, in order.
  std::vector<std::string> notes;    ///< Glob matches that are not images (full paths).
  std::optional<IoError> error;
};

/// A glob pattern (one argument with * ? or [ that names no file) expands to its matches in
/// natural order, image files only; a single other name that is not an image file is a
/// directory; otherwise the files as given.
ImageFiles resolve_images(const std::vector<std::string>& images);

}  // namespace camcalib::app
