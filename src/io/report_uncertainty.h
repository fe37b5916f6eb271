// The report's pictures of the projection uncertainty (camcalib/uncertainty.h): a heat
// map over the image with contours, and the uncertainty at the image centre against the
// distance of the point. Internal to camcalib::io (report.cc).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/report.h"

namespace camcalib::detail {

/// A map of values (px) over an image of `image_size` from a coarse grid `coarse` (CV_64FC1
/// covering the image corner to corner) and its mask `coarse_valid` (CV_8UC1, 0: no value,
/// grey), with contours and a colour bar.
/// The colour scale is logarithmic over at most four decades below the largest value;
/// contour labels and colour-bar ticks go where they overlap no other text (`text`, when
/// not null, receives them: PictureText, report.h).
cv::Mat draw_heat_map(const cv::Mat& coarse, const cv::Mat& coarse_valid, cv::Size image_size,
                      const std::string& title, const std::string& subtitle,
                      PictureText* text = nullptr);

/// Worst-direction 1-sigma at infinity over an image of `image_size`, with contours and
/// a colour bar; an empty Mat when the result has no uncertainty.
cv::Mat draw_uncertainty_map(const CalibrationResult& result, cv::Size image_size,
                             PictureText* text = nullptr);

/// Worst-direction 1-sigma at the image centre against the distance of the point (board
/// units, log scale), with the value at infinity as a dashed line; empty Mat as above.
cv::Mat draw_uncertainty_vs_distance(const CalibrationResult& result, cv::Size image_size);

}  // namespace camcalib::detail
