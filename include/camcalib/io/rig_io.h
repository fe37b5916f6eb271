// Rig files (docs/formats.md, "Rig calibration"): matching the cameras' views into frames
// by file name, and writing a RigResult as camcalib JSON ("cameras": one object per
// camera in the single-camera layout plus "name" and "T_cam_ref"), a Kalibr
// camchain.yaml with every camera, OpenCV's stereo YAML (two cameras: M1 D1 M2 D2 R T E F
// R1 R2 P1 P2 Q, as OpenCV's stereo_calib.cpp writes them) and one ROS camera_info per
// camera of a stereo pair. Files are replaced atomically; nothing here throws.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/io/io_error.h"
#include "camcalib/io/result_io.h"
#include "camcalib/rig.h"

namespace camcalib {

enum class FrameMatching {
  kName,   ///< Identical file names (without extension), else the number in the name.
  kOrder,  ///< By position, each camera's files in natural order.
};

/// The frames of a rig from each camera's file names: frame names, and per camera the
/// frame of each of its files (parallel to `files[c]`).
struct FrameMatch {
  std::vector<std::string> frame_names;
  std::vector<std::vector<int>> frames;
  std::vector<IoError> errors;  ///< Any: nothing matched.
};

/// By name: when every camera's files have the same stems as the reference's ("01.txt"
/// in every directory), those; otherwise the last number in each stem ("left01" =
/// "right01", "left_7" = "right_07"). A number used by two files of one camera, a file
/// without a number, or a camera sharing no frame with any other is an error naming the
/// files. By order: the i-th file of every camera; the cameras must have as many files.
FrameMatch match_frames(const std::vector<std::string>& camera_names,
                        const std::vector<std::vector<std::string>>& files, FrameMatching mode);

/// What a rig file records besides the result.
struct RigFileOptions {
  std::optional<BoardInfo> board;
  /// Per camera, as calibrate_rig() was given them (may be one for all).
  std::vector<CalibrationOptions> calibration;
  /// kOpenCv as XML instead of YAML (write_rig_result() sets it for a path ending in .xml).
  bool xml = false;
};

/// OpenCV's rectification of a stereo pair (cv::stereoRectify with CALIB_ZERO_DISPARITY
/// and alpha -1): R T from camera 1 (the reference) to camera 2, E F, R1 R2 P1 P2 Q.
struct StereoRectification {
  cv::Mat M1, D1, M2, D2, R, T, E, F, R1, R2, P1, P2, Q;
  cv::Size image_size;
  bool vertical = false;  ///< The cameras are one above the other (P2(1,3) holds the baseline).
  /// What OpenCV will not see: a non-zero skew of either camera (OpenCV's stereo
  /// functions ignore it, so M1 M2 and the rectification are wrong for such a camera).
  std::vector<std::string> warnings;
};
/// F is scaled to F(2,2) = 1 as cv::stereoCalibrate returns it (to unit norm when F(2,2)
/// is 0). Fails for a model OpenCV's stereo functions do not have (only the Brown-Conrady
/// models), cameras of different image sizes, or without an image size.
IoStatus stereo_rectification(const Camera& camera1, const Camera& camera2, const SE3& T_2_1,
                              StereoRectification* out);

/// Writes `result` at `path` in `format`: kJson, kKalibr, kOpenCv (two cameras; XML for a
/// path ending in .xml), kRos (two cameras: PATH_STEM-NAME.yaml per camera, e.g.
/// rig-left.yaml, .yml kept; `written` lists the files).
/// `warnings` (if not null) gets what the file's readers will not see (StereoRectification::warnings).
IoStatus write_rig_result(const std::string& path, ResultFormat format, const RigResult& result,
                          const RigFileOptions& options, std::vector<std::string>* written,
                          std::vector<std::string>* warnings = nullptr);

/// The text of one rig file (for kRos: camera `ros_camera`'s).
IoStatus format_rig_result(ResultFormat format, const RigResult& result,
                           const RigFileOptions& options, std::string* text, int ros_camera = 0,
                           std::vector<std::string>* warnings = nullptr);

}  // namespace camcalib
