// The report of a rig calibration (calib_app rig --report DIR): the rig seen from above
// with every camera and board, the frame-camera visibility matrix, and each camera's own
// report (report.h: residuals, per-view RMS, coverage, distortion, ...) in DIR/NAME/.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/io/io_error.h"
#include "camcalib/rig.h"

namespace camcalib {

/// The reference frame seen from above (X to the right, Z, the reference camera's depth,
/// up), one scale for both, with axes, grid and tick values in board units (the unit of
/// the board points): each camera's centre and viewing direction, named, and each frame's
/// board origin.
cv::Mat draw_rig_from_above(const RigResult& result);
/// Frames (columns, in natural order of their names, named below) by cameras (rows):
/// green where the camera's view of the frame was used, red where it was skipped or
/// dropped, white where the camera did not see the frame. As wide as the legend and the
/// longest camera name need, however few the frames.
cv::Mat draw_visibility(const RigObservations& rig, const RigResult& result);

/// Writes rig.png, visibility.png, index.html and DIR/NAME/ per camera, all into a
/// temporary directory renamed to `dir` at the end (an existing report there is replaced;
/// a failure leaves none). Needs a successful result. `image_files`: per camera, the image
/// of each of its views (parallel to its views), for its worst-view picture; empty: none.
IoStatus write_rig_report(const std::string& dir, const RigObservations& rig, const RigResult& result,
                          const std::vector<std::vector<std::string>>& image_files = {});

}  // namespace camcalib
