#include "report_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "camcalib/io/report.h"
#include "camcalib/uncertainty.h"
#include "image_codecs.h"
#include "picture.h"

namespace camcalib::detail {
namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kLightGrey(225, 225, 225);
const cv::Scalar kBlue(200, 90, 30);

std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, 1, cv::LINE_AA);
}

int text_width(const std::string& s, double scale = 0.45) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width;
}

// Levels 1, 2, 5 x 10^k between the smallest and largest value.
std::vector<double> contour_levels(double low, double high) {
  std::vector<double> levels;
  if (!(high > 0.0)) return levels;
  const double start = std::pow(10.0, std::floor(std::log10(std::max(low, high * 1e-3))));
  for (double power = start; power <= high; power *= 10.0) {
    for (const double m : {1.0, 2.0, 5.0}) {
      if (m * power > low && m * power < high) levels.push_back(m * power);
    }
  }
  return levels;
}

}  // namespace

cv::Mat draw_heat_map(const cv::Mat& coarse, const cv::Mat& coarse_valid, cv::Size image_size,
                      const std::string& title, const std::string& subtitle, PictureText* text_out) {
  double low = std::numeric_limits<double>::infinity(), high = 0.0;
  double low_positive = std::numeric_limits<double>::infinity();
  for (int i = 0; i < coarse.rows; ++i) {
    for (int j = 0; j < coarse.cols; ++j) {
      if (!coarse_valid.at<unsigned char>(i, j)) continue;
      const double v = coarse.at<double>(i, j);
      low = std::min(low, v);
      high = std::max(high, v);
      if (v > 0.0) low_positive = std::min(low_positive, v);
    }
  }
  if (!std::isfinite(low)) low = 0.0;
  // A log colour scale over at most four decades below the largest value: the differences
  // of two calibrations run from hundredths of a pixel at the centre to tens at the
  // extrapolated corners, where a linear scale shows one colour. Below its bottom, one
  // colour; all 0 (a calibration against itself): the bottom colour.
  const double top = high > 0.0 ? high : 1e-3;
  double bottom = std::max(std::isfinite(low_positive) ? low_positive : top, top * 1e-4);
  if (!(bottom < top)) bottom = top / 10.0;  // one value everywhere: a decade below it
  const double log_bottom = std::log10(bottom), log_range = std::log10(top) - log_bottom;
  const auto fraction = [=](double v) {
    return v > 0.0 ? std::clamp((std::log10(v) - log_bottom) / log_range, 0.0, 1.0) : 0.0;
  };
  const double scale = std::min(1.0, 640.0 / image_size.width);
  const cv::Size shown(std::max(2, int(image_size.width * scale)), std::max(2, int(image_size.height * scale)));
  cv::Mat values, valid;
  cv::resize(coarse, values, shown, 0, 0, cv::INTER_LINEAR);
  cv::resize(coarse_valid, valid, shown, 0, 0, cv::INTER_NEAREST);
  cv::Mat scaled(shown, CV_8UC1), colours;
  for (int y = 0; y < shown.height; ++y) {
    for (int x = 0; x < shown.width; ++x) {
      scaled.at<unsigned char>(y, x) =
          cv::saturate_cast<unsigned char>(255.0 * fraction(values.at<double>(y, x)));
    }
  }
  cv::applyColorMap(scaled, colours, cv::COLORMAP_VIRIDIS);
  colours.setTo(cv::Scalar(190, 190, 190), ~valid);

  const cv::Rect frame(20, 50, shown.width, shown.height);
  Canvas c(frame.y + frame.height + 30, std::max(760, frame.x + frame.width + 110), text_out);
  colours.copyTo(c.img(frame));
  cv::Mat view = c.img(frame);
  // The titles first: the contour labels and the ticks go where they leave room.
  c.text(title + ", " + fmt("%.3g", low) + " to " + fmt("%.3g", high) + " px", cv::Point(20, 22), 0.5);
  c.text(subtitle, cv::Point(20, 42), 0.4);
  const std::vector<double> levels = contour_levels(std::max(low, bottom), high);
  const auto inside = [&](cv::Point p) {
    return p.x > 0 && p.y > 0 && p.x < shown.width - 1 && p.y < shown.height - 1;
  };
  for (const double level : levels) {
    cv::Mat above = (values >= level) & valid;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(above, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
    // The label goes beside a point of the iso-line: the topmost first, then others
    // along it, at the first place where it touches no earlier text (boxed on white).
    std::vector<cv::Point> points;
    for (const auto& contour : contours) {
      for (std::size_t k = 0; k < contour.size(); ++k) {
        const cv::Point a = contour[k], b = contour[(k + 1) % contour.size()];
        if (!inside(a) || !inside(b)) continue;
        cv::line(view, a, b, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        if (k % 6 == 0) points.push_back(a);
      }
    }
    std::stable_sort(points.begin(), points.end(), [](cv::Point a, cv::Point b) { return a.y < b.y; });
    const std::string s = fmt("%g", level);
    std::vector<cv::Point> candidates;
    for (const cv::Point& p : points) {
      const cv::Point at = frame.tl() + p + cv::Point(3, 12);
      // Inside the map only.
      const cv::Rect box = Canvas::box_of(s, at, 0.38, true);
      if ((box & frame) == box) candidates.push_back(at);
    }
    c.place(s, candidates, 0.38);
  }
  // Colour bar: the top, the bottom of the scale and the contour levels as ticks.
  std::vector<double> ticks = {high > 0.0 ? high : 0.0, bottom};
  ticks.insert(ticks.end(), levels.rbegin(), levels.rend());
  std::vector<double> rounded;
  for (const double t : ticks) rounded.push_back(std::stod(fmt("%.3g", t)));
  draw_colour_bar(c, cv::Rect(frame.x + frame.width + 20, frame.y, 20, frame.height), fraction,
                  rounded, "px (log)");
  return c.img;
}

cv::Mat draw_uncertainty_map(const CalibrationResult& result, cv::Size image_size,
                             PictureText* text_out) {
  if (image_size.width <= 1 || image_size.height <= 1) return {};
  // The uncertainty varies smoothly: computed on a grid of about 48 columns, then
  // interpolated to the shown size.
  const double step = std::max(1.0, (image_size.width - 1) / 47.0);
  const int columns = int(std::ceil((image_size.width - 1) / step)) + 1;
  const int rows = int(std::ceil((image_size.height - 1) / step)) + 1;
  cv::Mat coarse(rows, columns, CV_64FC1);
  cv::Mat coarse_valid(rows, columns, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < columns; ++j) {
      const Eigen::Vector2d pixel(std::min(j * step, image_size.width - 1.0),
                                  std::min(i * step, image_size.height - 1.0));
      const ProjectionUncertainty u = projection_uncertainty(result, pixel);
      coarse.at<double>(i, j) = u.ok ? u.worst_sigma_px : 0.0;
      if (u.ok) coarse_valid.at<unsigned char>(i, j) = 255;
    }
  }
  // No pixel with an uncertainty (no estimate of the pixel noise): no picture.
  if (cv::countNonZero(coarse_valid) == 0) return {};
  return draw_heat_map(coarse, coarse_valid, image_size,
                       "Projection uncertainty at infinity: worst-direction 1-sigma",
                       "pixel noise " + fmt("%.3g", result.pixel_noise_px) +
                           " px; white lines: contours in px; log colour scale",
                       text_out);
}

cv::Mat draw_uncertainty_vs_distance(const CalibrationResult& result, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) return {};
  const Eigen::Vector2d centre(0.5 * (image_size.width - 1), 0.5 * (image_size.height - 1));
  const ProjectionUncertainty at_infinity = projection_uncertainty(result, centre);
  if (!at_infinity.ok) return {};
  // From a tenth of the nearest board to a hundred times the farthest.
  double nearest = std::numeric_limits<double>::infinity(), farthest = 0.0;
  for (const ViewResult& v : result.views) {
    if (!v.used) continue;
    const double d = v.T_cam_board.translation().norm();
    nearest = std::min(nearest, d);
    farthest = std::max(farthest, d);
  }
  if (!(farthest > 0.0) || !std::isfinite(nearest)) return {};
  const double x0 = std::log10(0.1 * std::max(nearest, 1e-9 * farthest));
  const double x1 = std::log10(100.0 * farthest);
  std::vector<cv::Point2d> curve;
  double y1 = at_infinity.worst_sigma_px;
  const int samples = 120;
  std::vector<double> values;
  for (int k = 0; k <= samples; ++k) {
    const double x = x0 + (x1 - x0) * k / samples;
    const ProjectionUncertainty u = projection_uncertainty(result, centre, std::pow(10.0, x));
    values.push_back(u.ok ? u.worst_sigma_px : -1.0);
    if (u.ok) y1 = std::max(y1, u.worst_sigma_px);
  }
  y1 *= 1.1;
  const cv::Rect area(80, 50, 640, 300);
  cv::Mat img(area.y + area.height + 60, 760, CV_8UC3, kWhite);
  const auto to_px = [&](double x, double y) {
    return cv::Point2d(area.x + (x - x0) / (x1 - x0) * area.width,
                       area.y + area.height - y / y1 * area.height);
  };
  for (double e = std::ceil(x0); e <= x1; e += 1.0) {
    const cv::Point2d p = to_px(e, 0.0);
    cv::line(img, cv::Point2d(p.x, area.y), p, kLightGrey, 1);
    const std::string s = fmt("%g", std::pow(10.0, e));
    text(img, s, cv::Point(int(p.x) - text_width(s, 0.4) / 2, int(p.y) + 16), 0.4);
  }
  const double raw = y1 / 5.0;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double sy = 10.0 * power;
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) { sy = m * power; break; }
  }
  for (double y = 0.0; y <= y1; y += sy) {
    const cv::Point2d p = to_px(x0, y);
    cv::line(img, p, cv::Point2d(area.x + area.width, p.y), kLightGrey, 1);
    const std::string s = fmt("%g", y);
    text(img, s, cv::Point(int(p.x) - text_width(s, 0.4) - 5, int(p.y) + 4), 0.4);
  }
  cv::rectangle(img, area, kBlack, 1);
  // The value at infinity, dashed.
  const double y_inf = to_px(x0, at_infinity.worst_sigma_px).y;
  for (int x = area.x; x < area.x + area.width; x += 12) {
    cv::line(img, cv::Point(x, int(y_inf)), cv::Point(std::min(x + 6, area.x + area.width), int(y_inf)),
             kBlack, 1);
  }
  for (int k = 0; k < samples; ++k) {
    if (values[k] < 0.0 || values[k + 1] < 0.0) continue;
    cv::line(img, to_px(x0 + (x1 - x0) * k / samples, values[k]),
             to_px(x0 + (x1 - x0) * (k + 1) / samples, values[k + 1]), kBlue, 2, cv::LINE_AA);
  }
  // The range of the boards, shaded along the axis.
  cv::rectangle(img, cv::Point2d(to_px(std::log10(nearest), 0.0).x, area.y + area.height - 6),
                cv::Point2d(to_px(std::log10(farthest), 0.0).x, area.y + area.height), kBlue, cv::FILLED);
  text(img, "distance of the point from the camera (board units, log scale)",
       cv::Point(area.x + area.width / 2 - 230, area.y + area.height + 40));
  text(img, "Projection uncertainty at the image centre against distance: worst-direction 1-sigma (px)",
       cv::Point(20, 22), 0.5);
  text(img, "dashed: at infinity (" + fmt("%.3g", at_infinity.worst_sigma_px) +
                " px); bar on the axis: distances of the boards",
       cv::Point(20, 42), 0.4);
  return img;
}

}  // namespace camcalib::detail

namespace camcalib {

IoStatus write_difference_map(const std::string& path, const CameraDifference& difference,
                              int width, int height, const std::string& title) {
  if (!difference.ok || difference.rows < 2 || difference.columns < 2) {
    return IoStatus::failure(path, 0, "no difference to draw: " + difference.problem);
  }
  try {
    const cv::Mat img = draw_difference_map(difference, width, height, title);
    if (img.empty() || !detail::imwrite(path, img)) return IoStatus::failure(path, 0, "cannot write the picture");
  } catch (const std::exception& e) {
    return IoStatus::failure(path, 0, std::string("cannot draw the picture: ") + e.what());
  }
  return IoStatus{};
}

cv::Mat draw_difference_map(const CameraDifference& difference, int width, int height,
                            const std::string& title, PictureText* text) {
  if (!difference.ok || difference.rows < 2 || difference.columns < 2 || width <= 1 || height <= 1 ||
      difference.difference_px.size() != static_cast<size_t>(difference.rows) * static_cast<size_t>(difference.columns)) {
    return {};
  }
  cv::Mat coarse(difference.rows, difference.columns, CV_64FC1);
  cv::Mat valid(difference.rows, difference.columns, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < difference.rows; ++i) {
    for (int j = 0; j < difference.columns; ++j) {
      const double d = difference.difference_px[static_cast<size_t>(i * difference.columns + j)];
      coarse.at<double>(i, j) = d >= 0.0 ? d : 0.0;
      if (d >= 0.0) valid.at<unsigned char>(i, j) = 255;
    }
  }
  char subtitle[200];
  std::snprintf(subtitle, sizeof subtitle,
                "median %.3g px, 95%% %.3g px, max %.3g px; fit %s; contours in px, log scale",
                difference.median_px, difference.p95_px, difference.max_px,
                difference.weighted ? "weighted by the uncertainties" : "in the central region");
  return detail::draw_heat_map(coarse, valid, cv::Size(width, height), title, subtitle, text);
}

}  // namespace camcalib
