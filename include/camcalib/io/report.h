// The calibration report: PNG pictures of what the calibration found and an index.html
// that shows them with the parameter table (docs/calib_app.md, "The report").
//
//   camcalib::ReportOptions options;
//   options.image_files = found.files;     // from detect_corners_in_dir(): the worst view
//   camcalib::IoStatus status = camcalib::write_report("report/", views, result, options);
//
// Each picture has its own function returning a cv::Mat (8-bit BGR), so that it can be
// looked at or tested alone; write_report() only calls them and writes the files. Where
// the result's camera has no image size (corner files without --image-size), the frame is
// estimated from the corners and the principal point, and the pictures say so.
//
// Outliers (the points calibrate() rejected) are drawn as crosses everywhere, never as
// the dots of the inliers, and counted per view.
//
// Nothing here throws; OpenCV failures come back as IoStatus errors.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/camera.h"
#include "camcalib/compare.h"
#include "camcalib/io/io_error.h"

namespace camcalib {

struct ReportOptions {
  std::string title = "Camera calibration";
  /// Lines shown under the title, e.g. the input and the command line.
  std::vector<std::string> notes;
  /// The image of each view (parallel to the views); empty: no worst-view picture.
  std::vector<std::string> image_files;
  /// Grid of the coverage picture: cells that no corner reached are shaded.
  int coverage_cols = 16;
  int coverage_rows = 12;
};

/// The picture files write_report() writes, in the order index.html shows them
/// ("uncertainty.png" and "uncertainty_distance.png" only when the result has a projection
/// uncertainty; the last, "worst_view.png", only with image files).
const std::vector<std::string>& report_picture_names();

/// The frame the pictures are drawn in: the camera's image size, or where that is 0, the
/// smallest frame holding every corner and centred on the principal point.
cv::Size report_image_size(const std::vector<View>& views, const CalibrationResult& result);

/// A piece of text drawn on a picture and its bounding box in the picture's pixels.
struct ReportLabel {
  std::string text;
  cv::Rect box;
};

/// What a picture says in text: every label it drew (titles, ticks, legends, arrow
/// labels, board numbers, contour and colour-bar labels), none overlapping another, and
/// its legend's lines. Labels that found no free place are left out, and the picture
/// says how many.
struct PictureText {
  std::vector<ReportLabel> labels;
  std::vector<std::string> legend;
};

/// Indices of the views the pictures tell apart by colour: every view when there are at
/// most 9, else the 8 used views of largest RMS over all their points (rms_all_px: a view
/// with outliers counts them), in view order; the others are drawn
/// grey, and the legends say how many they are.
std::vector<int> highlighted_views(const CalibrationResult& result);

/// Indices of the views whose RMS is above twice the median of the used views (those the
/// summary marks with '!'); none with fewer than 3 used views.
std::vector<int> flagged_views(const CalibrationResult& result);

/// Index of the used view with the largest RMS over all its points, outliers included (the
/// summary's "<- worst" and the report's worst_view.png); -1 when no view is used.
int worst_view(const CalibrationResult& result);

/// "702 points in 13 views: 690 inliers, 12 outliers rejected": the counts of
/// calibrate.h in the words the summary, the report and its pictures all use.
std::string point_counts_text(const CalibrationResult& result);

/// "Pixel noise 0.131 px per axis (inliers); robust sigma 0.123 px (outlier threshold
/// unit)":
/// CalibrationResult::pixel_noise_px and robust_sigma_px, as the summary and the report say them.
std::string noise_text(const CalibrationResult& result);

/// Every residual vector as a point coloured by view (outliers as crosses, those beyond
/// the axes as arrows at the border, labelled with their length where there is room),
/// with the circle of pixel_noise_px and the legend of highlighted_views().
cv::Mat draw_residuals(const CalibrationResult& result, PictureText* text = nullptr);

/// Per-view RMS as horizontal bars with the outliers counted per view; flagged views
/// (flagged_views()) in red, skipped views grey, the median as a dashed line.
cv::Mat draw_view_rms(const CalibrationResult& result, PictureText* text = nullptr);

/// Cells of a `cols` x `rows` grid over `image_size` that no corner of any view reached
/// (outliers included: they were seen), row-major, true = not reached.
std::vector<bool> uncovered_cells(const std::vector<View>& views, cv::Size image_size, int cols,
                                  int rows);

/// Every detected corner over the image frame, the cells no corner reached shaded.
cv::Mat draw_coverage(const std::vector<View>& views, const CalibrationResult& result,
                      cv::Size image_size, int cols = 16, int rows = 12,
                      PictureText* text = nullptr);

/// For each pixel p of the image, how far from p (in pixels) the pinhole camera the lens is
/// at its centre sees the ray that this camera sees at p: K() with the focal lengths of the
/// projection's derivative on the optical axis (K() for every model but ds, whose centre
/// has fx / (1 + xi)); |undistort_pixel(p) - p| where that is K(). CV_64FC1 of
/// `image_size`; 1e6 where the ray cannot be undistorted (outside the model's valid
/// region, or 90 degrees and more from the optical axis).
cv::Mat distortion_displacement(const Camera& camera, cv::Size image_size);

/// The displacement as a colour map with contour lines at 0.5, 1, 2, 5, 10, 20, 50, ... px
/// and a colour bar.
/// With `views`, the pixels beyond the convex hull of their corners (where the model is
/// extrapolated) are pale, the hull is dashed, and the title says the largest
/// displacement inside the hull apart from the one beyond it.
cv::Mat draw_distortion(const Camera& camera, cv::Size image_size,
                        const std::vector<View>& views = {}, PictureText* text = nullptr);

/// The boards in the camera frame seen from above: X to the right, Z (depth) up, in board
/// units, with the camera's field of view; each board numbered on a free spot near its
/// centre (those that find none are counted in the picture).
cv::Mat draw_board_poses(const std::vector<View>& views, const CalibrationResult& result,
                         PictureText* text = nullptr);

/// The region of `image` (any 8-bit, 1 to 4 channels) that holds the view's corners,
/// enlarged up to 4 times to about 900 x 700 px, with the detected corners (green
/// circles), reprojected corners (red crosses), residuals magnified, outliers ringed in
/// magenta.
cv::Mat draw_view_corners(const cv::Mat& image, const View& view, const ViewResult& view_result,
                          const Camera& camera, PictureText* text = nullptr);

/// The index.html text for the pictures `pictures` (file names relative to it).
std::string report_html(const std::vector<View>& views, const CalibrationResult& result,
                        const ReportOptions& options, const std::vector<std::string>& pictures);

/// Fails when `dir` cannot become the report directory: it is an existing non-directory,
/// or its parent cannot be created or written. Creates the missing parents; leaves `dir`
/// itself alone. For a check before hours of work.
IoStatus check_report_dir(const std::string& dir);

/// Writes the pictures and index.html into `dir` (created; an existing report there is
/// replaced). Everything goes into a temporary directory next to `dir` that is renamed at
/// the end, so that a failure leaves the old directory, or none, never a partial report.
/// `views` are parallel to `result.views`. Needs a successful result.
IoStatus write_report(const std::string& dir, const std::vector<View>& views,
                      const CalibrationResult& result, const ReportOptions& options = {});

/// The difference map of `calib_app compare` (compare_cameras()) over the width x height
/// image: a log colour scale with contours in px, their labels where they overlap no other
/// text (`text`: PictureText above), and what the fit used in the subtitle. Empty when the
/// difference is not ok.
cv::Mat draw_difference_map(const CameraDifference& difference, int width, int height,
                            const std::string& title, PictureText* text = nullptr);

/// draw_difference_map() as a PNG at `path`. Fails (path, no line) when the difference is
/// not ok or the file cannot be written.
IoStatus write_difference_map(const std::string& path, const CameraDifference& difference,
                              int width, int height, const std::string& title);

}  // namespace camcalib
