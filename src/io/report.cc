// The calibration report (report.h). Each picture is one short function over a few drawing
// helpers (text, axes, view colours); write_report() writes them into a temporary
// directory and renames it into place.
#include "camcalib/io/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>  // The IMREAD_* flags; the functions via image_codecs.h.

#include "image_codecs.h"
#include <opencv2/imgproc.hpp>

#include "camcalib/version.h"
#include "file_util.h"
#include "report_uncertainty.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrey(160, 160, 160);
const cv::Scalar kLightGrey(225, 225, 225);
const cv::Scalar kRed(40, 40, 220);
const cv::Scalar kGreen(60, 180, 60);
const cv::Scalar kMagenta(200, 40, 200);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// Matplotlib's "tab10" in BGR: ten colours that stay apart on white; views beyond ten
// repeat them, which the legend's names disambiguate.
cv::Scalar view_colour(std::size_t view) {
  static const cv::Scalar kPalette[] = {
      {180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},   {189, 103, 148},
      {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  return kPalette[view % 10];
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45,
          const cv::Scalar& colour = kBlack, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, colour, thickness, cv::LINE_AA);
}

int text_width(const std::string& s, double scale = 0.45) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, 1, &baseline).width;
}

// Text on a filled box, readable over any colour map or photograph.
void label(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &baseline);
  cv::rectangle(img, cv::Rect(at.x - 2, at.y - size.height - 3, size.width + 4, size.height + baseline + 5),
                kWhite, cv::FILLED);
  text(img, s, at, scale);
}

void cross(cv::Mat& img, cv::Point2d p, int half, const cv::Scalar& colour, int thickness = 1) {
  cv::line(img, p + cv::Point2d(-half, -half), p + cv::Point2d(half, half), colour, thickness, cv::LINE_AA);
  cv::line(img, p + cv::Point2d(-half, half), p + cv::Point2d(half, -half), colour, thickness, cv::LINE_AA);
}

void dashed_line(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& colour) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  for (double s = 0; s < length; s += 10) {
    const double e = std::min(length, s + 5);
    cv::line(img, a + (b - a) * (s / length), a + (b - a) * (e / length), colour, 1, cv::LINE_AA);
  }
}

// A step of 1, 2 or 5 times a power of ten giving about `ticks` ticks over `range`.
double nice_step(double range, int ticks = 5) {
  const double raw = range / std::max(1, ticks);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

// A rectangle of the picture showing data coordinates [x0, x1] x [y0, y1], y up.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;

  cv::Point2d to_px(double x, double y) const {
    return {area.x + (x - x0) / (x1 - x0) * area.width,
            area.y + area.height - (y - y0) / (y1 - y0) * area.height};
  }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// Frame, grid lines and tick labels at nice steps, axis names.
void draw_axes(cv::Mat& img, const Axes& a, const std::string& x_name, const std::string& y_name,
               bool y_ticks = true) {
  const double sx = nice_step(a.x1 - a.x0), sy = nice_step(a.y1 - a.y0);
  for (double x = std::ceil(a.x0 / sx) * sx; x <= a.x1 + 1e-9 * sx; x += sx) {
    const cv::Point2d p = a.to_px(x, a.y0);
    cv::line(img, cv::Point2d(p.x, a.area.y), p, kLightGrey, 1);
    const std::string s = fmt("%g", std::abs(x) < 1e-9 * sx ? 0.0 : x);
    text(img, s, cv::Point(int(p.x) - text_width(s, 0.4) / 2, int(p.y) + 16), 0.4);
  }
  for (double y = std::ceil(a.y0 / sy) * sy; y_ticks && y <= a.y1 + 1e-9 * sy; y += sy) {
    const cv::Point2d p = a.to_px(a.x0, y);
    cv::line(img, p, cv::Point2d(a.area.x + a.area.width, p.y), kLightGrey, 1);
    const std::string s = fmt("%g", std::abs(y) < 1e-9 * sy ? 0.0 : y);
    text(img, s, cv::Point(int(p.x) - text_width(s, 0.4) - 5, int(p.y) + 4), 0.4);
  }
  cv::rectangle(img, a.area, kBlack, 1);
  text(img, x_name, cv::Point(a.area.x + a.area.width / 2 - text_width(x_name) / 2,
                              a.area.y + a.area.height + 36));
  text(img, y_name, cv::Point(a.area.x - 10, a.area.y - 10));
}

bool is_outlier(const ViewResult& v, int k) {
  return std::binary_search(v.outlier_indices.begin(), v.outlier_indices.end(), k);
}

// The frame scale of pictures drawn over the image: at most ~900 pixels on the long side.
double frame_scale(cv::Size size) {
  return std::min(1.0, 900.0 / std::max(1, std::max(size.width, size.height)));
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

int worst_view(const CalibrationResult& result) {
  int worst = -1;
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    if (result.views[i].used && (worst < 0 || result.views[i].rms_px > result.views[worst].rms_px)) {
      worst = static_cast<int>(i);
    }
  }
  return worst;
}

}  // namespace

const std::vector<std::string>& report_picture_names() {
  static const std::vector<std::string> names = {"residuals.png", "view_rms.png", "coverage.png",
                                                 "distortion.png", "poses.png", "uncertainty.png",
                                                 "uncertainty_distance.png", "worst_view.png"};
  return names;
}

cv::Size report_image_size(const std::vector<View>& views, const CalibrationResult& result) {
  if (result.camera.image_width() > 0 && result.camera.image_height() > 0) {
    return {result.camera.image_width(), result.camera.image_height()};
  }
  // Centred on the principal point, as a sensor's image nearly is, and holding every corner.
  const Intrinsics K = result.camera.intrinsics();
  double half_w = std::max(K.cx, 0.0) + 0.5, half_h = std::max(K.cy, 0.0) + 0.5;
  for (const View& v : views) {
    for (const Eigen::Vector2d& p : v.image_points) {
      half_w = std::max(half_w, std::abs(p.x() - K.cx) + 1.0);
      half_h = std::max(half_h, std::abs(p.y() - K.cy) + 1.0);
    }
  }
  const auto side = [](double half) { return static_cast<int>(std::clamp(std::ceil(2 * half), 16.0, 20000.0)); };
  return {side(half_w), side(half_h)};
}

double residual_sigma_px(const CalibrationResult& result) {
  double ssr = 0.0;
  int n = 0;
  for (const ViewResult& v : result.views) {
    if (!v.used) continue;
    for (std::size_t k = 0; k < v.residuals.size(); ++k) {
      if (is_outlier(v, static_cast<int>(k))) continue;
      ssr += v.residuals[k].squaredNorm();
      ++n;
    }
  }
  const int dof = 2 * n - result.num_free_parameters;
  return dof > 0 ? std::sqrt(ssr / dof) : 0.0;
}

std::vector<int> flagged_views(const CalibrationResult& result) {
  std::vector<double> rms;
  for (const ViewResult& v : result.views) {
    if (v.used) rms.push_back(v.rms_px);
  }
  std::vector<int> flagged;
  if (rms.size() < 3) return flagged;
  std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
  const double median = rms[rms.size() / 2];  // The summary's definition (calib_app).
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    if (result.views[i].used && result.views[i].rms_px > 2.0 * median) flagged.push_back(int(i));
  }
  return flagged;
}

cv::Mat draw_residuals(const CalibrationResult& result) {
  cv::Mat img(720, 940, CV_8UC3, kWhite);
  const double sigma = residual_sigma_px(result);
  // The axes hold every inlier (and at least 4 sigma); outliers beyond them become arrows
  // at the border, so that one wild point does not squash the cloud to a dot.
  double range = std::max(4.0 * sigma, 0.05);
  int outliers = 0, points = 0;
  for (const ViewResult& v : result.views) {
    for (std::size_t k = 0; k < v.residuals.size(); ++k) {
      ++points;
      if (is_outlier(v, int(k))) {
        ++outliers;
      } else {
        range = std::max(range, v.residuals[k].cwiseAbs().maxCoeff());
      }
    }
  }
  range = std::ceil(range * 1.1 / nice_step(range)) * nice_step(range);
  const Axes axes{cv::Rect(80, 60, 600, 600), -range, range, -range, range};
  draw_axes(img, axes, "du (px)", "dv (px), observed - projected");
  text(img, "Residuals: " + std::to_string(points) + " points, " + std::to_string(outliers) +
                " outliers (x); circle: 1 sigma = " + fmt("%.3g px", sigma),
       cv::Point(80, 28), 0.55);

  const double px_per_unit = axes.area.width / (2 * range);
  cv::circle(img, axes.to_px(0, 0), int(std::lround(sigma * px_per_unit)), kBlack, 1, cv::LINE_AA);
  cv::line(img, axes.to_px(-range, 0), axes.to_px(range, 0), kGrey, 1);
  cv::line(img, axes.to_px(0, -range), axes.to_px(0, range), kGrey, 1);
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    const ViewResult& v = result.views[i];
    for (std::size_t k = 0; k < v.residuals.size(); ++k) {
      // Image v grows downwards; the plot keeps that sense (dv > 0 drawn down) so that
      // the cloud has the orientation of the image.
      const double du = v.residuals[k].x(), dv = -v.residuals[k].y();
      if (!is_outlier(v, int(k))) {
        cv::circle(img, axes.to_px(du, dv), 2, view_colour(i), cv::FILLED, cv::LINE_AA);
      } else if (axes.contains(du, dv)) {
        cross(img, axes.to_px(du, dv), 5, view_colour(i), 2);
      } else {
        // Arrow from inside the border towards the point.
        const double s = range / std::max(std::abs(du), std::abs(dv));
        const cv::Point2d tip = axes.to_px(du * s, dv * s);
        const cv::Point2d tail = axes.to_px(du * s * 0.9, dv * s * 0.9);
        cv::arrowedLine(img, tail, tip, view_colour(i), 2, cv::LINE_AA, 0, 0.4);
        label(img, fmt("%.1f px", v.residuals[k].norm()), tail + cv::Point2d(4, -4), 0.35);
      }
    }
  }
  // Legend: one line per view with its outlier count.
  int y = 70;
  text(img, "view (outliers)", cv::Point(700, y - 16), 0.45);
  for (std::size_t i = 0; i < result.views.size() && y < 700; ++i, y += 17) {
    const ViewResult& v = result.views[i];
    cv::circle(img, cv::Point(706, y - 4), 4, view_colour(i), cv::FILLED, cv::LINE_AA);
    std::string name = v.name.size() > 22 ? v.name.substr(0, 21) + "~" : v.name;
    if (!v.used) name += " (skipped)";
    else if (v.num_outliers > 0) name += " (" + std::to_string(v.num_outliers) + ")";
    text(img, name, cv::Point(716, y), 0.4);
  }
  return img;
}

cv::Mat draw_view_rms(const CalibrationResult& result) {
  const int n = static_cast<int>(result.views.size());
  const int row = 22, top = 50, left = 200, width = 480;
  cv::Mat img(top + row * std::max(n, 1) + 50, left + width + 130, CV_8UC3, kWhite);
  const std::vector<int> flagged = flagged_views(result);
  std::vector<double> used_rms;
  for (const ViewResult& v : result.views) {
    if (v.used) used_rms.push_back(v.rms_px);
  }
  double median = 0.0, max_rms = 1e-3;
  if (!used_rms.empty()) {
    std::vector<double> sorted = used_rms;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    median = sorted[sorted.size() / 2];
    max_rms = std::max(max_rms, *std::max_element(used_rms.begin(), used_rms.end()));
  }
  const double x1 = std::ceil(std::max(max_rms, 2.0 * median) * 1.05 / nice_step(max_rms)) *
                    nice_step(max_rms);
  const Axes axes{cv::Rect(left, top, width, row * std::max(n, 1)), 0.0, x1, 0.0, double(std::max(n, 1))};
  text(img, "RMS per view (px); red: above twice the median; (k x): k outliers", cv::Point(10, 25), 0.5);
  draw_axes(img, axes, "RMS (px per point)", "", false);
  for (int i = 0; i < n; ++i) {
    const ViewResult& v = result.views[i];
    const int y = top + i * row;
    std::string name = std::to_string(i + 1) + " " + v.name;
    if (name.size() > 26) name = name.substr(0, 25) + "~";
    text(img, name, cv::Point(left - 8 - text_width(name, 0.4), y + 15), 0.4);
    if (!v.used) {
      text(img, "skipped", cv::Point(left + 6, y + 15), 0.4, kGrey);
      continue;
    }
    const bool bad = std::find(flagged.begin(), flagged.end(), i) != flagged.end();
    const cv::Point2d end = axes.to_px(v.rms_px, 0);
    cv::rectangle(img, cv::Point(left, y + 4), cv::Point(int(end.x), y + row - 4),
                  bad ? kRed : view_colour(i), cv::FILLED);
    std::string value = fmt("%.3f", v.rms_px);
    if (v.num_outliers > 0) value += " (" + std::to_string(v.num_outliers) + " x)";
    if (bad) value += " !";
    text(img, value, cv::Point(int(end.x) + 5, y + 15), 0.4, bad ? kRed : kBlack);
  }
  if (median > 0) {
    dashed_line(img, cv::Point(int(axes.to_px(median, 0).x), top),
                cv::Point(int(axes.to_px(median, 0).x), top + axes.area.height), kBlack);
    text(img, "median", cv::Point(int(axes.to_px(median, 0).x) - 20, top - 5), 0.4);
    const int x2 = int(axes.to_px(2.0 * median, 0).x);
    dashed_line(img, cv::Point(x2, top), cv::Point(x2, top + axes.area.height), kRed);
    text(img, "2 x median", cv::Point(x2 - 30, top - 5), 0.4, kRed);
  }
  return img;
}

std::vector<bool> uncovered_cells(const std::vector<View>& views, cv::Size image_size, int cols,
                                  int rows) {
  std::vector<bool> empty(static_cast<std::size_t>(std::max(cols, 0) * std::max(rows, 0)), true);
  if (cols <= 0 || rows <= 0 || image_size.width <= 0 || image_size.height <= 0) return empty;
  for (const View& v : views) {
    for (const Eigen::Vector2d& p : v.image_points) {
      // Pixel centres run from 0 to size - 1; the pixel's area from -0.5 to size - 0.5.
      const int c = static_cast<int>(std::floor((p.x() + 0.5) * cols / image_size.width));
      const int r = static_cast<int>(std::floor((p.y() + 0.5) * rows / image_size.height));
      if (c >= 0 && c < cols && r >= 0 && r < rows) empty[std::size_t(r) * cols + c] = false;
    }
  }
  return empty;
}

cv::Mat draw_coverage(const std::vector<View>& views, const CalibrationResult& result,
                      cv::Size image_size, int cols, int rows) {
  const double s = frame_scale(image_size);
  const cv::Rect frame(20, 50, int(image_size.width * s), int(image_size.height * s));
  cv::Mat img(frame.y + frame.height + 40, frame.x + frame.width + 20, CV_8UC3, kWhite);
  const std::vector<bool> empty = uncovered_cells(views, image_size, cols, rows);
  const auto cell = [&](int r, int c) {
    return cv::Rect(cv::Point(frame.x + frame.width * c / cols, frame.y + frame.height * r / rows),
                    cv::Point(frame.x + frame.width * (c + 1) / cols, frame.y + frame.height * (r + 1) / rows));
  };
  int missing = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Rect box = cell(r, c);
      if (empty[std::size_t(r) * cols + c]) {
        ++missing;
        cv::rectangle(img, box, cv::Scalar(200, 200, 255), cv::FILLED);
        // Hatching, so that the shading survives a grey-scale print.
        for (int d = 0; d < box.width + box.height; d += 8) {
          cv::line(img, box.tl() + cv::Point(std::min(d, box.width), std::max(0, d - box.width)),
                   box.tl() + cv::Point(std::max(0, d - box.height), std::min(d, box.height)),
                   cv::Scalar(150, 150, 235), 1);
        }
      }
      cv::rectangle(img, box, kLightGrey, 1);
    }
  }
  cv::rectangle(img, frame, kBlack, 1);
  int corners = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ViewResult* vr = i < result.views.size() ? &result.views[i] : nullptr;
    for (std::size_t k = 0; k < views[i].image_points.size(); ++k, ++corners) {
      const cv::Point2d p(frame.x + (views[i].image_points[k].x() + 0.5) * s,
                          frame.y + (views[i].image_points[k].y() + 0.5) * s);
      if (vr && is_outlier(*vr, int(k))) {
        cross(img, p, 5, kRed, 2);
      } else {
        cv::circle(img, p, 2, view_colour(i), cv::FILLED, cv::LINE_AA);
      }
    }
  }
  const bool estimated = result.camera.image_width() <= 0;
  text(img, "Coverage: " + std::to_string(corners) + " corners of " + std::to_string(views.size()) +
                " views; " + std::to_string(missing) + " of " + std::to_string(cols * rows) +
                " cells not reached (shaded)",
       cv::Point(20, 22), 0.5);
  text(img, std::to_string(image_size.width) + " x " + std::to_string(image_size.height) + " px" +
                (estimated ? " (image size unknown: frame estimated from the corners)" : "") +
                "; red x: outliers; the distortion is poorly known where no corner was",
       cv::Point(20, 42), 0.4);
  return img;
}

cv::Mat distortion_displacement(const Camera& camera, cv::Size image_size) {
  cv::Mat d(image_size, CV_64FC1);
  for (int y = 0; y < image_size.height; ++y) {
    double* row = d.ptr<double>(y);
    for (int x = 0; x < image_size.width; ++x) {
      const Eigen::Vector2d p(x, y);
      Eigen::Vector2d ideal;
      const double m = camera.undistort_pixel(p, &ideal) ? (ideal - p).norm()
                                                         : std::numeric_limits<double>::infinity();
      // Far beyond a fold-over the polynomial explodes; a large finite value keeps the
      // colour scale and the contours meaningful.
      row[x] = std::isfinite(m) ? std::min(m, 1e6) : 1e6;
    }
  }
  return d;
}

cv::Mat draw_distortion(const Camera& camera, cv::Size image_size) {
  const double s = frame_scale(image_size);
  const cv::Size shown(std::max(1, int(image_size.width * s)), std::max(1, int(image_size.height * s)));
  // Computed at the shown resolution (pixel centres mapped back to the image).
  cv::Mat d(shown, CV_64FC1);
  for (int y = 0; y < shown.height; ++y) {
    for (int x = 0; x < shown.width; ++x) {
      const Eigen::Vector2d p((x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5);
      Eigen::Vector2d ideal;
      const double m = camera.undistort_pixel(p, &ideal) ? (ideal - p).norm()
                                                         : std::numeric_limits<double>::infinity();
      d.at<double>(y, x) = std::isfinite(m) ? std::min(m, 1e6) : 1e6;
    }
  }
  // Pixels whose ray the model cannot undistort (1e6, outside the valid region) are grey
  // and stay out of the colour scale and the contours.
  const cv::Mat valid = d < 1e6;
  double max_d = 0.0;
  if (cv::countNonZero(valid) > 0) cv::minMaxLoc(d, nullptr, &max_d, nullptr, nullptr, valid);
  const double top = std::max(max_d, 1e-3);
  cv::Mat scaled, colours;
  d.convertTo(scaled, CV_8UC1, 255.0 / top);
  cv::applyColorMap(scaled, colours, cv::COLORMAP_VIRIDIS);
  colours.setTo(cv::Scalar(190, 190, 190), ~valid);

  const cv::Rect frame(20, 50, shown.width, shown.height);
  cv::Mat img(frame.y + frame.height + 20, std::max(760, frame.x + frame.width + 110), CV_8UC3, kWhite);
  colours.copyTo(img(frame));
  cv::Mat view = img(frame);
  const Intrinsics K = camera.intrinsics();
  static const double kLevels[] = {0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
  std::vector<double> drawn;
  for (const double level : kLevels) {
    if (level >= max_d) break;
    cv::Mat above = (d >= level) & valid;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(above, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
    // The region's outline runs along the frame where the region meets it; only the
    // inner part is the iso-line.
    const auto inside = [&](cv::Point p) {
      return p.x > 0 && p.y > 0 && p.x < shown.width - 1 && p.y < shown.height - 1;
    };
    // The label goes where the iso-line crosses a ray from the principal point to the
    // upper right, so that the labels of the levels line up and do not collide.
    const cv::Point2d centre((K.cx + 0.5) * s, (K.cy + 0.5) * s);
    const cv::Point2d ray(0.8, -0.6);
    double best = 0.97;
    cv::Point at(-1, -1);
    for (const std::vector<cv::Point>& c : contours) {
      for (std::size_t k = 0; k < c.size(); ++k) {
        const cv::Point a = c[k], b = c[(k + 1) % c.size()];
        if (inside(a) && inside(b)) cv::line(view, a, b, kWhite, 1, cv::LINE_AA);
        const cv::Point2d r = cv::Point2d(a) - centre;
        const double cosine = r.dot(ray) / std::max(1e-9, std::hypot(r.x, r.y));
        if (inside(a) && cosine > best) {
          best = cosine;
          at = a;
        }
      }
    }
    if (at.x >= 0) label(view, fmt("%g", level), at + cv::Point(3, -3), 0.38);
    drawn.push_back(level);
  }
  cross(img, cv::Point2d(frame.x + (K.cx + 0.5) * s, frame.y + (K.cy + 0.5) * s), 6, kWhite, 2);

  // Colour bar with the contour levels as ticks.
  const cv::Rect bar(frame.x + frame.width + 20, frame.y, 20, frame.height);
  for (int y = 0; y < bar.height; ++y) {
    cv::Mat one(1, 1, CV_8UC1, cv::Scalar(255.0 * (bar.height - 1 - y) / std::max(1, bar.height - 1)));
    cv::Mat c;
    cv::applyColorMap(one, c, cv::COLORMAP_VIRIDIS);
    const cv::Vec3b v = c.at<cv::Vec3b>(0, 0);
    cv::line(img, cv::Point(bar.x, bar.y + y), cv::Point(bar.x + bar.width - 1, bar.y + y),
             cv::Scalar(v[0], v[1], v[2]));
  }
  cv::rectangle(img, bar, kBlack, 1);
  int last_tick = -100;  // Ticks closer than a line of text would overprint each other.
  const auto tick = [&](double value) {
    const int y = bar.y + int(std::lround((1.0 - value / top) * (bar.height - 1)));
    if (std::abs(y - last_tick) < 12) return;
    last_tick = y;
    cv::line(img, cv::Point(bar.x + bar.width, y), cv::Point(bar.x + bar.width + 4, y), kBlack);
    text(img, fmt("%g", value), cv::Point(bar.x + bar.width + 7, y + 4), 0.38);
  };
  tick(std::round(top * 10) / 10);
  for (auto level = drawn.rbegin(); level != drawn.rend(); ++level) tick(*level);
  tick(0.0);
  text(img, "px", cv::Point(bar.x, bar.y - 8), 0.4);
  text(img, "Distortion: |distorted - ideal pixel|, up to " + fmt("%.3g", max_d) + " px",
       cv::Point(20, 22), 0.5);
  text(img, "over the " + std::to_string(image_size.width) + " x " +
                std::to_string(image_size.height) +
                " image; white lines: contours in px; x: principal point",
       cv::Point(20, 42), 0.4);
  return img;
}

cv::Mat draw_board_poses(const std::vector<View>& views, const CalibrationResult& result) {
  // Each board's outline in the camera frame, projected on the X-Z plane.
  std::vector<std::vector<Eigen::Vector2d>> outlines(result.views.size());
  double x_min = 0, x_max = 0, z_max = 0;
  for (std::size_t i = 0; i < result.views.size() && i < views.size(); ++i) {
    if (!result.views[i].used || views[i].board_points.empty()) continue;
    Eigen::Vector2d lo = views[i].board_points[0], hi = lo;
    for (const Eigen::Vector2d& b : views[i].board_points) {
      lo = lo.cwiseMin(b);
      hi = hi.cwiseMax(b);
    }
    for (const Eigen::Vector2d& c : {lo, Eigen::Vector2d(hi.x(), lo.y()), hi, Eigen::Vector2d(lo.x(), hi.y())}) {
      const Eigen::Vector3d p = result.views[i].T_cam_board * Eigen::Vector3d(c.x(), c.y(), 0.0);
      outlines[i].emplace_back(p.x(), p.z());
      x_min = std::min(x_min, p.x());
      x_max = std::max(x_max, p.x());
      z_max = std::max(z_max, p.z());
    }
  }
  z_max = std::max(z_max, 1e-9) * 1.1;
  // The field of view in X at depth z_max, when the image width is known.
  const Intrinsics K = result.camera.intrinsics();
  const int width = result.camera.image_width();
  double fov_left = 0, fov_right = 0;
  if (width > 0 && K.fx > 0) {
    fov_left = -(K.cx + 0.5) / K.fx * z_max;
    fov_right = (width - 0.5 - K.cx) / K.fx * z_max;
    x_min = std::min(x_min, fov_left);
    x_max = std::max(x_max, fov_right);
  }
  const double pad = 0.05 * std::max(x_max - x_min, z_max);
  x_min -= pad;
  x_max += pad;
  // Equal scales on both axes: this is a map, angles must look like angles.
  const double px_per_unit = std::min(700.0 / (x_max - x_min), 600.0 / (z_max + pad));
  const Axes axes{cv::Rect(80, 60, int((x_max - x_min) * px_per_unit), int((z_max + pad) * px_per_unit)),
                  x_min, x_max, -pad, z_max};
  cv::Mat img(axes.area.y + axes.area.height + 60, axes.area.x + axes.area.width + 30, CV_8UC3, kWhite);
  draw_axes(img, axes, "X (board units, right of the camera)", "Z (depth, board units)");
  text(img, "Board poses seen from above (camera at the bottom, looking up)", cv::Point(80, 22), 0.5);

  const cv::Point2d camera = axes.to_px(0, 0);
  if (width > 0 && K.fx > 0) {
    dashed_line(img, camera, axes.to_px(fov_left, z_max), kGrey);
    dashed_line(img, camera, axes.to_px(fov_right, z_max), kGrey);
  }
  cv::circle(img, camera, 5, kBlack, cv::FILLED, cv::LINE_AA);
  for (std::size_t i = 0; i < outlines.size(); ++i) {
    if (outlines[i].empty()) continue;
    std::vector<cv::Point> poly;
    cv::Point2d centre(0, 0);
    for (const Eigen::Vector2d& p : outlines[i]) {
      const cv::Point2d q = axes.to_px(p.x(), p.y());
      poly.emplace_back(int(std::lround(q.x)), int(std::lround(q.y)));
      centre += q * 0.25;
    }
    cv::Mat overlay = img.clone();
    cv::fillConvexPoly(overlay, poly, view_colour(i), cv::LINE_AA);
    cv::addWeighted(overlay, 0.35, img, 0.65, 0, img);
    cv::polylines(img, poly, true, view_colour(i), 2, cv::LINE_AA);
    label(img, std::to_string(i + 1), cv::Point(int(centre.x) - 4, int(centre.y) + 5), 0.4);
  }
  return img;
}

cv::Mat draw_view_corners(const cv::Mat& image, const View& view, const ViewResult& view_result,
                          const Camera& camera) {
  cv::Mat colour;
  if (image.channels() == 1) {
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, colour, cv::COLOR_BGRA2BGR);
  } else {
    colour = image.clone();
  }
  if (colour.depth() != CV_8U) colour.convertTo(colour, CV_8U);
  const int bar = 44;
  cv::Mat img(colour.rows + bar, colour.cols, CV_8UC3, kWhite);
  colour.copyTo(img(cv::Rect(0, bar, colour.cols, colour.rows)));
  constexpr double kMagnify = 10.0;  // Residuals of a tenth of a pixel become visible.
  for (std::size_t k = 0; k < view.image_points.size(); ++k) {
    const cv::Point2d seen(view.image_points[k].x(), view.image_points[k].y() + bar);
    cv::circle(img, seen, 4, kGreen, 1, cv::LINE_AA);
    const Eigen::Vector3d p = view_result.T_cam_board *
                              Eigen::Vector3d(view.board_points[k].x(), view.board_points[k].y(), 0.0);
    Eigen::Vector2d projected;
    if (!camera.project(p, &projected)) continue;
    const cv::Point2d proj(projected.x(), projected.y() + bar);
    cross(img, proj, 3, kRed, 1);
    cv::line(img, proj, proj + (seen - proj) * kMagnify, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
    if (is_outlier(view_result, int(k))) cv::circle(img, seen, 10, kMagenta, 2, cv::LINE_AA);
  }
  text(img, "Worst view: " + view.name + ", RMS " + fmt("%.3f px", view_result.rms_px) + ", " +
                std::to_string(view_result.num_outliers) + " outliers",
       cv::Point(8, 18), 0.5);
  text(img, "green o: detected; red +: reprojected; yellow: residual x10; magenta ring: outlier",
       cv::Point(8, 37), 0.4);
  return img;
}

std::string report_html(const std::vector<View>& views, const CalibrationResult& result,
                        const ReportOptions& options, const std::vector<std::string>& pictures) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << html_escape(options.title) << "</title>\n"
    << "<style>body{font-family:sans-serif;margin:2em;max-width:1100px}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 8px;"
       "text-align:right}th{background:#eee}td.l,th.l{text-align:left}tr.bad td{color:#c00}"
       "figure{margin:2em 0}img{max-width:100%;border:1px solid #ddd}</style>\n</head>\n<body>\n";
  h << "<h1>" << html_escape(options.title) << "</h1>\n";
  for (const std::string& note : options.notes) h << "<p>" << html_escape(note) << "</p>\n";
  h << "<p>camcalib " << kVersion << ": " << html_escape(result.message) << "</p>\n";

  h << "<h2>Parameters (lens model " << html_escape(result.camera.model_name()) << ")</h2>\n";
  for (const std::string& warning : result.warnings) {
    h << "<p class=\"warning\">Warning: " << html_escape(warning) << "</p>\n";
  }
  h << "<table>\n<tr><th class=\"l\">parameter</th><th>value</th>"
       "<th>std dev</th></tr>\n";
  for (int p = 0; p < result.camera.num_params(); ++p) {
    h << "<tr><td class=\"l\">" << result.camera.param_name(p) << "</td><td>"
      << fmt("%.8g", result.camera.params()[p]) << "</td><td>"
      << (result.estimated[p] ? "&plusmn; " + fmt("%.4g", result.std_dev[p]) : std::string("held"))
      << "</td></tr>\n";
  }
  h << "</table>\n";
  const cv::Size size = report_image_size(views, result);
  h << "<p>Image: " << size.width << " x " << size.height << " px"
    << (result.camera.image_width() > 0 ? "" : " (not given: estimated from the corners)") << ".<br>\n"
    << "RMS reprojection error: " << fmt("%.6g", result.rms_px) << " px per point ("
    << result.num_points << " inlier points in " << result.num_used_views << " views).<br>\n"
    << "Outliers: " << result.num_outliers << " points rejected";
  if (result.robust_sigma_px > 0) h << " (robust sigma " << fmt("%.3g", result.robust_sigma_px) << " px)";
  h << ".<br>\nSolver: " << result.iterations << " iterations, "
    << (result.converged ? "converged" : "not converged") << ", initial RMS "
    << fmt("%.6g", result.initial_rms_px) << " px.</p>\n";

  const std::vector<int> flagged = flagged_views(result);
  const int worst = worst_view(result);
  h << "<h2>Views</h2>\n<table>\n<tr><th>#</th><th class=\"l\">name</th><th>points</th>"
       "<th>outliers</th><th>RMS (px)</th><th class=\"l\"></th></tr>\n";
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    const ViewResult& v = result.views[i];
    const bool bad = std::find(flagged.begin(), flagged.end(), int(i)) != flagged.end();
    h << "<tr" << (bad ? " class=\"bad\"" : "") << "><td>" << i + 1 << "</td><td class=\"l\">"
      << html_escape(v.name) << "</td><td>" << v.num_points << "</td><td>" << v.num_outliers
      << "</td><td>" << (v.used ? fmt("%.4f", v.rms_px) : std::string("-")) << "</td><td class=\"l\">";
    if (!v.used) h << "skipped: " << html_escape(v.problem);
    if (int(i) == worst) h << "worst ";
    if (bad) h << "! above twice the median";
    h << "</td></tr>\n";
  }
  h << "</table>\n";

  static const std::pair<const char*, const char*> kCaptions[] = {
      {"residuals.png", "Every residual (observed minus projected pixel) as a point, coloured by "
                        "view; outliers as crosses, or arrows when beyond the axes. The circle is "
                        "one standard deviation of the per-axis noise."},
      {"view_rms.png", "RMS per view; red bars are views above twice the median RMS, the number "
                       "in brackets counts the outliers of the view."},
      {"coverage.png", "Every detected corner over the image frame. Shaded cells were reached "
                       "by no corner: the distortion there is extrapolated, so add views with "
                       "the board near those parts of the image."},
      {"distortion.png", "How far the model moves each pixel (colour, with contours in pixels)."},
      {"poses.png", "The boards in the camera frame seen from above, numbered as in the table."},
      {"uncertainty.png", "How far off the projection of a point at infinity may be: the "
                          "worst-direction standard deviation of where the ray seen at each pixel "
                          "projects, propagated from the corner noise through the solution "
                          "(mrcal's mean-pcam; docs/method.md). Grey: outside the valid region."},
      {"uncertainty_distance.png", "The same at the image centre against the distance of the point."},
      {"worst_view.png", "The view with the largest RMS: detected and reprojected corners, "
                         "residuals magnified ten times, outliers ringed."},
  };
  h << "<h2>Pictures</h2>\n";
  for (const std::string& picture : pictures) {
    h << "<figure><img src=\"" << html_escape(picture) << "\" alt=\"" << html_escape(picture)
      << "\"><figcaption>";
    for (const auto& [name, caption] : kCaptions) {
      if (picture == name) h << caption;
    }
    h << "</figcaption></figure>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

IoStatus check_report_dir(const std::string& dir) {
  if (dir.empty()) return IoStatus::failure(dir, 0, "empty report directory name");
  std::error_code ec;
  const fs::path target = fs::absolute(fs::path(dir), ec);
  if (ec) return IoStatus::failure(dir, 0, "bad report directory: " + ec.message());
  if (fs::exists(target, ec) && !fs::is_directory(target, ec)) {
    return IoStatus::failure(dir, 0, "exists and is not a directory; the report is a directory");
  }
  const fs::path parent = target.lexically_normal().parent_path();
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent)) {
    return IoStatus::failure(dir, 0, "cannot create the report directory: " +
                                         (ec ? ec.message() : std::string("not a directory")));
  }
  if (::access(parent.c_str(), W_OK | X_OK) != 0) {
    return IoStatus::failure(dir, 0, "cannot create the report directory: " + parent.string() +
                                         " is not writable");
  }
  return IoStatus::success();
}

IoStatus write_report(const std::string& dir, const std::vector<View>& views,
                      const CalibrationResult& result, const ReportOptions& options) {
  if (!result.ok()) return IoStatus::failure(dir, 0, "no report of a failed calibration");
  if (views.size() != result.views.size()) {
    return IoStatus::failure(dir, 0, "the views do not match the result's views");
  }
  if (IoStatus ok = check_report_dir(dir); !ok.ok()) return ok;
  // "report/" normalises to a path with an empty file name: use its parent "report".
  fs::path target = fs::absolute(fs::path(dir)).lexically_normal();
  if (!target.has_filename()) target = target.parent_path();
  const fs::path& base = target;
  const std::string stem = "." + base.filename().string();
  const std::string suffix = "-" + std::to_string(::getpid());
  const fs::path temp = base.parent_path() / (stem + ".tmp" + suffix);
  const fs::path old = base.parent_path() / (stem + ".old" + suffix);
  std::error_code ec;
  fs::remove_all(temp, ec);
  if (!fs::create_directory(temp, ec)) {
    return IoStatus::failure(dir, 0, "cannot create the report directory: " + ec.message());
  }
  const auto fail = [&](const std::string& message) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);
    return IoStatus::failure(dir, 0, message);
  };

  try {
    const cv::Size size = report_image_size(views, result);
    std::vector<std::pair<std::string, cv::Mat>> pictures = {
        {"residuals.png", draw_residuals(result)},
        {"view_rms.png", draw_view_rms(result)},
        {"coverage.png", draw_coverage(views, result, size, options.coverage_cols, options.coverage_rows)},
        {"distortion.png", draw_distortion(result.camera, size)},
        {"poses.png", draw_board_poses(views, result)},
    };
    // The projection uncertainty, when the result has one (report_uncertainty.h).
    if (cv::Mat map = detail::draw_uncertainty_map(result, size); !map.empty()) {
      pictures.emplace_back("uncertainty.png", std::move(map));
      cv::Mat curve = detail::draw_uncertainty_vs_distance(result, size);
      if (!curve.empty()) pictures.emplace_back("uncertainty_distance.png", std::move(curve));
    }
    const int worst = worst_view(result);
    if (worst >= 0 && std::size_t(worst) < options.image_files.size()) {
      const cv::Mat image = detail::imread(options.image_files[worst], cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
      if (image.empty()) return fail("cannot read " + options.image_files[worst] + " for the worst view");
      pictures.emplace_back("worst_view.png",
                            draw_view_corners(image, views[worst], result.views[worst], result.camera));
    }
    std::vector<std::string> names;
    for (const auto& [name, picture] : pictures) {
      if (!detail::imwrite((temp / name).string(), picture)) return fail("cannot write " + name);
      names.push_back(name);
    }
    std::ofstream html(temp / "index.html", std::ios::binary);
    html << report_html(views, result, options, names);
    html.close();
    if (!html) return fail("cannot write index.html");
  } catch (const std::exception& e) {  // cv::Exception, std::bad_alloc
    return fail(std::string("cannot draw the report: ") + e.what());
  }

  // Replace an existing report: move it aside, move the new one in, then delete the old.
  const bool had_old = fs::exists(target, ec);
  if (had_old) {
    fs::remove_all(old, ec);
    fs::rename(target, old, ec);
    if (ec) return fail("cannot replace the existing report: " + ec.message());
  }
  fs::rename(temp, target, ec);
  if (ec) {
    std::error_code ignored;
    if (had_old) fs::rename(old, target, ignored);
    return fail("cannot move the report into place: " + ec.message());
  }
  if (had_old) fs::remove_all(old, ec);
  return IoStatus::success();
}

}  // namespace camcalib
