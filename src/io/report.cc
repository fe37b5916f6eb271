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
#include "picture.h"
#include "report_uncertainty.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrey(160, 160, 160);
const cv::Scalar kLightGrey(225, 225, 225);
const cv::Scalar kRed(40, 40, 220);
const cv::Scalar kBarBlue(190, 140, 90);  // BGR: a steel blue, for bars that are not flagged
const cv::Scalar kGreen(60, 180, 60);
const cv::Scalar kMagenta(200, 40, 200);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// Matplotlib's "tab10" in BGR without its grey, which marks the "other" views.
constexpr int kPaletteSize = 9;
const cv::Scalar kPalette[kPaletteSize] = {
    {180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},  {189, 103, 148},
    {75, 86, 140},  {194, 119, 227}, {34, 189, 188}, {207, 190, 23}};
const cv::Scalar kOtherViews(170, 170, 170);

int text_width(const std::string& s, double scale = 0.45) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, 1, &baseline).width;
}

// The canvas that records its text (picture.h), shared with report_uncertainty.cc.
using detail::Canvas;

// Baseline-left points that put a label of `size` around `p`: beside it first, then on
// rings of growing radius (up to `max_radius` px), so that a crowded spot still gets it
// close by.
std::vector<cv::Point> around(cv::Point2d p, cv::Size size, int max_radius) {
  std::vector<cv::Point> at;
  const cv::Point centred(int(p.x) - size.width / 2, int(p.y) + size.height / 2);
  at.push_back(centred);
  for (int r = 8; r <= max_radius; r += 8) {
    for (int k = 0; k < 12; ++k) {
      const double a = 2 * M_PI * k / 12;
      at.push_back(centred + cv::Point(int(std::lround(r * std::cos(a) * 1.6)), int(std::lround(r * std::sin(a)))));
    }
  }
  return at;
}

cv::Size text_size(const std::string& s, double scale) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, 1, &baseline);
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

// Frame, grid lines and tick labels at nice steps, axis names. A tick label that would
// touch its neighbour is left out.
void draw_axes(Canvas& c, const Axes& a, const std::string& x_name, const std::string& y_name,
               bool y_ticks = true) {
  const double sx = nice_step(a.x1 - a.x0), sy = nice_step(a.y1 - a.y0);
  for (double x = std::ceil(a.x0 / sx) * sx; x <= a.x1 + 1e-9 * sx; x += sx) {
    const cv::Point2d p = a.to_px(x, a.y0);
    cv::line(c.img, cv::Point2d(p.x, a.area.y), p, kLightGrey, 1);
    const std::string s = fmt("%g", std::abs(x) < 1e-9 * sx ? 0.0 : x);
    const cv::Point at(int(p.x) - text_width(s, 0.4) / 2, int(p.y) + 16);
    if (c.free(Canvas::box_of(s, at, 0.4, false))) c.text(s, at, 0.4);
  }
  for (double y = std::ceil(a.y0 / sy) * sy; y_ticks && y <= a.y1 + 1e-9 * sy; y += sy) {
    const cv::Point2d p = a.to_px(a.x0, y);
    cv::line(c.img, p, cv::Point2d(a.area.x + a.area.width, p.y), kLightGrey, 1);
    const std::string s = fmt("%g", std::abs(y) < 1e-9 * sy ? 0.0 : y);
    const cv::Point at(int(p.x) - text_width(s, 0.4) - 5, int(p.y) + 4);
    if (c.free(Canvas::box_of(s, at, 0.4, false))) c.text(s, at, 0.4);
  }
  cv::rectangle(c.img, a.area, kBlack, 1);
  c.text(x_name, cv::Point(a.area.x + a.area.width / 2 - text_width(x_name) / 2,
                           a.area.y + a.area.height + 36));
  if (!y_name.empty()) c.text(y_name, cv::Point(a.area.x - 10, a.area.y - 10));
}

// `s` cut to at most `width` pixels at `scale`, with "~" where it was cut.
std::string fit_text(const std::string& s, int width, double scale) {
  if (text_width(s, scale) <= width) return s;
  std::string cut = s;
  while (!cut.empty() && text_width(cut + "~", scale) > width) cut.pop_back();
  return cut + "~";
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


// The colour of each view: its own for the highlighted views (highlighted_views()),
// grey for the others.
std::vector<cv::Scalar> view_colours(const CalibrationResult& result) {
  std::vector<cv::Scalar> colours(result.views.size(), kOtherViews);
  const std::vector<int> shown = highlighted_views(result);
  for (std::size_t k = 0; k < shown.size(); ++k) colours[shown[k]] = kPalette[k % kPaletteSize];
  return colours;
}

// The legend's line for view i: number, name (cut to `width` px), outliers or "skipped".
std::string legend_entry(const CalibrationResult& result, int i, int width, double scale) {
  const ViewResult& v = result.views[i];
  std::string tail;
  if (!v.used) tail = " (skipped)";
  else if (v.num_outliers > 0) tail = " (" + std::to_string(v.num_outliers) + ")";
  const std::string head = std::to_string(i + 1) + " ";
  return head + fit_text(v.name, width - text_width(head + tail, scale), scale) + tail;
}

// Draws the legend of the view colours from `top` down in the column at `x`: one line per
// highlighted view, then how many other views are drawn grey. Returns the y below it.
int draw_view_legend(Canvas& c, const CalibrationResult& result, int x, int top, int width,
                     const std::string& heading) {
  const std::vector<int> shown = highlighted_views(result);
  const std::vector<cv::Scalar> colours = view_colours(result);
  const double scale = 0.4;
  c.text(heading, cv::Point(x, top), 0.45);
  int y = top + 20;
  for (const int i : shown) {
    cv::circle(c.img, cv::Point(x + 6, y - 4), 4, colours[i], cv::FILLED, cv::LINE_AA);
    const std::string entry = legend_entry(result, i, width - 16, scale);
    c.text(entry, cv::Point(x + 16, y), scale);
    c.legend(entry);
    y += 17;
  }
  const int others = static_cast<int>(result.views.size() - shown.size());
  if (others > 0) {
    cv::circle(c.img, cv::Point(x + 6, y - 4), 4, kOtherViews, cv::FILLED, cv::LINE_AA);
    const std::string entry = std::to_string(others) + " other views (grey)";
    c.text(entry, cv::Point(x + 16, y), scale);
    c.legend(entry);
    y += 17;
  }
  return y;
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

std::vector<int> highlighted_views(const CalibrationResult& result) {
  std::vector<int> shown;
  const int n = static_cast<int>(result.views.size());
  if (n <= kPaletteSize) {
    for (int i = 0; i < n; ++i) shown.push_back(i);
    return shown;
  }
  // The used views with the largest RMS over all their points, outliers included (the
  // ones worth telling apart: a view with a bad corner too), in view order.
  std::vector<int> used;
  for (int i = 0; i < n; ++i) {
    if (result.views[i].used) used.push_back(i);
  }
  std::stable_sort(used.begin(), used.end(), [&](int x, int y) {
    return result.views[x].rms_all_px > result.views[y].rms_all_px;
  });
  used.resize(std::min<std::size_t>(used.size(), kPaletteSize - 1));
  std::sort(used.begin(), used.end());
  return used;
}

std::string point_counts_text(const CalibrationResult& result) {
  return std::to_string(result.num_points_all) + " points in " +
         std::to_string(result.num_used_views) + " views: " + std::to_string(result.num_points) +
         " inliers, " + std::to_string(result.num_outliers) + " outliers rejected";
}

std::string noise_text(const CalibrationResult& result) {
  std::string s = "Pixel noise " + fmt("%.3g", result.pixel_noise_px) + " px per axis (inliers)";
  if (result.robust_sigma_px > 0) {
    s += "; robust sigma " + fmt("%.3g", result.robust_sigma_px) + " px (outlier threshold unit)";
  }
  return s;
}

int worst_view(const CalibrationResult& result) {
  int worst = -1;
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    // Over all the view's points, outliers included: the view whose detections or fit went
    // worst, with its rejected corners to see (the inlier RMS would pick a clean view).
    if (result.views[i].used && (worst < 0 || result.views[i].rms_all_px > result.views[worst].rms_all_px)) {
      worst = static_cast<int>(i);
    }
  }
  return worst;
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

cv::Mat draw_residuals(const CalibrationResult& result, PictureText* text_out) {
  Canvas c(740, 960, text_out);
  const double sigma = result.pixel_noise_px;
  // The axes hold every inlier (and at least 4 sigma); outliers beyond them become arrows
  // at the border, so that one wild point does not squash the cloud to a dot.
  double range = std::max(4.0 * sigma, 0.05);
  for (const ViewResult& v : result.views) {
    for (std::size_t k = 0; k < v.residuals.size(); ++k) {
      if (!is_outlier(v, int(k))) range = std::max(range, v.residuals[k].cwiseAbs().maxCoeff());
    }
  }
  range = std::ceil(range * 1.1 / nice_step(range)) * nice_step(range);
  const Axes axes{cv::Rect(80, 70, 600, 600), -range, range, -range, range};
  c.text("Residuals: " + point_counts_text(result) + " (x)", cv::Point(20, 22), 0.5);
  c.text("circle: pixel noise " + fmt("%.3g px", sigma) + " per axis (inliers)", cv::Point(20, 42), 0.45);
  draw_axes(c, axes, "du (px)", "dv (px), observed - projected");
  // The legend first: the arrow labels go where they do not cover it.
  draw_view_legend(c, result, 710, 80, 240, "view (outliers)");

  const std::vector<cv::Scalar> colours = view_colours(result);
  const double px_per_unit = axes.area.width / (2 * range);
  cv::line(c.img, axes.to_px(-range, 0), axes.to_px(range, 0), kGrey, 1);
  cv::line(c.img, axes.to_px(0, -range), axes.to_px(0, range), kGrey, 1);
  // Grey views first, so that the highlighted ones stay on top.
  std::vector<std::size_t> order(result.views.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_partition(order.begin(), order.end(), [&](std::size_t i) { return colours[i] == kOtherViews; });
  struct Arrow {
    cv::Point2d tail;
    double length;
  };
  std::vector<Arrow> arrows;
  for (const std::size_t i : order) {
    const ViewResult& v = result.views[i];
    for (std::size_t k = 0; k < v.residuals.size(); ++k) {
      // Image v grows downwards; the plot keeps that sense (dv > 0 drawn down) so that
      // the cloud has the orientation of the image.
      const double du = v.residuals[k].x(), dv = -v.residuals[k].y();
      if (!is_outlier(v, int(k))) {
        cv::circle(c.img, axes.to_px(du, dv), 2, colours[i], cv::FILLED, cv::LINE_AA);
      } else if (axes.contains(du, dv)) {
        cross(c.img, axes.to_px(du, dv), 5, colours[i], 2);
      } else {
        // Arrow from inside the border towards the point.
        const double s = range / std::max(std::abs(du), std::abs(dv));
        const cv::Point2d tip = axes.to_px(du * s, dv * s);
        const cv::Point2d tail = axes.to_px(du * s * 0.9, dv * s * 0.9);
        cv::arrowedLine(c.img, tail, tip, colours[i], 2, cv::LINE_AA, 0, 0.4);
        arrows.push_back({tail, v.residuals[k].norm()});
      }
    }
  }
  // Over the points, so that a dense cloud does not hide it.
  cv::circle(c.img, axes.to_px(0, 0), int(std::lround(sigma * px_per_unit)), kBlack, 2, cv::LINE_AA);
  // The longest arrows get their labels first; a label that finds no free place near its
  // arrow is left out, and counted.
  std::stable_sort(arrows.begin(), arrows.end(), [](const Arrow& x, const Arrow& y) { return x.length > y.length; });
  int unlabelled = 0;
  for (const Arrow& arrow : arrows) {
    const std::string s = fmt("%.1f px", arrow.length);
    if (!c.place(s, around(arrow.tail, text_size(s, 0.35), 24), 0.35)) ++unlabelled;
  }
  if (unlabelled > 0) {
    c.text(std::to_string(unlabelled) + " of " + std::to_string(arrows.size()) +
               " arrows unlabelled (no room)",
           cv::Point(710, 730), 0.4);
  }
  return c.img;
}

cv::Mat draw_view_rms(const CalibrationResult& result, PictureText* text_out) {
  const int n = static_cast<int>(result.views.size());
  const int row = 22, top = 70, left = 200, width = 480;
  Canvas c(top + row * std::max(n, 1) + 50, left + width + 140, text_out);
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
  c.text("RMS per view over its inliers (px); red: above 2 x median; (k x): k outliers",
         cv::Point(10, 22), 0.5);
  if (median > 0) {
    // Above the axes, on a line of their own so that they never cover each other.
    const int xm = int(axes.to_px(median, 0).x), x2 = int(axes.to_px(2.0 * median, 0).x);
    dashed_line(c.img, cv::Point(xm, top), cv::Point(xm, top + axes.area.height), kBlack);
    dashed_line(c.img, cv::Point(x2, top), cv::Point(x2, top + axes.area.height), kRed);
    const std::string m = "median " + fmt("%.3g", median), m2 = "2 x median";
    const cv::Rect mb = c.text(m, cv::Point(xm - text_width(m, 0.4) / 2, top - 24), 0.4);
    const cv::Point at2(std::max(x2 - text_width(m2, 0.4) / 2, mb.x + mb.width + 6), top - 24);
    if (c.free(Canvas::box_of(m2, at2, 0.4, false))) {
      c.text(m2, at2, 0.4, kRed);
    } else {
      c.text(m2, cv::Point(x2 - text_width(m2, 0.4) / 2, top - 6), 0.4, kRed);
    }
  }
  draw_axes(c, axes, "RMS (px per inlier)", "", false);
  for (int i = 0; i < n; ++i) {
    const ViewResult& v = result.views[i];
    const int y = top + i * row;
    const std::string name = fit_text(std::to_string(i + 1) + " " + v.name, left - 14, 0.4);
    c.text(name, cv::Point(left - 8 - text_width(name, 0.4), y + 15), 0.4);
    if (!v.used) {
      c.text("skipped", cv::Point(left + 6, y + 15), 0.4, kGrey);
      continue;
    }
    const bool bad = std::find(flagged.begin(), flagged.end(), i) != flagged.end();
    const cv::Point2d end = axes.to_px(v.rms_px, 0);
    // Red only for the flagged views, as the title says: the views' own colours (other
    // pictures' legends) include reds, so the other bars are one neutral blue.
    cv::rectangle(c.img, cv::Point(left, y + 4), cv::Point(int(end.x), y + row - 4),
                  bad ? kRed : kBarBlue, cv::FILLED);
    std::string value = fmt("%.3f", v.rms_px);
    if (v.num_outliers > 0) value += " (" + std::to_string(v.num_outliers) + " x)";
    if (bad) value += " !";
    // On white: the dashed median lines pass behind the value, not through it.
    const cv::Point at(int(end.x) + 5, y + 15);
    const cv::Rect box = Canvas::box_of(value, at, 0.4, false);
    cv::rectangle(c.img, cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2), kWhite, cv::FILLED);
    c.text(value, at, 0.4, bad ? kRed : kBlack);
  }
  return c.img;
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
                      cv::Size image_size, int cols, int rows, PictureText* text_out) {
  const double s = frame_scale(image_size);
  const cv::Rect frame(20, 72, int(image_size.width * s), int(image_size.height * s));
  Canvas c(std::max(frame.y + frame.height + 20, 300), std::max(900, frame.x + frame.width + 270), text_out);
  const std::vector<bool> empty = uncovered_cells(views, image_size, cols, rows);
  const auto cell = [&](int r, int col) {
    return cv::Rect(cv::Point(frame.x + frame.width * col / cols, frame.y + frame.height * r / rows),
                    cv::Point(frame.x + frame.width * (col + 1) / cols, frame.y + frame.height * (r + 1) / rows));
  };
  int missing = 0;
  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      const cv::Rect box = cell(r, col);
      if (empty[std::size_t(r) * cols + col]) {
        ++missing;
        cv::rectangle(c.img, box, cv::Scalar(200, 200, 255), cv::FILLED);
        // Hatching, so that the shading survives a grey-scale print.
        for (int d = 0; d < box.width + box.height; d += 8) {
          cv::line(c.img, box.tl() + cv::Point(std::min(d, box.width), std::max(0, d - box.width)),
                   box.tl() + cv::Point(std::max(0, d - box.height), std::min(d, box.height)),
                   cv::Scalar(150, 150, 235), 1);
        }
      }
      cv::rectangle(c.img, box, kLightGrey, 1);
    }
  }
  cv::rectangle(c.img, frame, kBlack, 1);
  const std::vector<cv::Scalar> colours = view_colours(result);
  int skipped_corners = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ViewResult* vr = i < result.views.size() ? &result.views[i] : nullptr;
    const bool used = vr && vr->used;
    for (std::size_t k = 0; k < views[i].image_points.size(); ++k) {
      const cv::Point2d p(frame.x + (views[i].image_points[k].x() + 0.5) * s,
                          frame.y + (views[i].image_points[k].y() + 0.5) * s);
      if (!used) {
        ++skipped_corners;
        cv::circle(c.img, p, 2, kGrey, 1, cv::LINE_AA);
      } else if (is_outlier(*vr, int(k))) {
        cross(c.img, p, 5, kRed, 2);
      } else {
        cv::circle(c.img, p, 2, i < colours.size() ? colours[i] : kOtherViews, cv::FILLED, cv::LINE_AA);
      }
    }
  }
  const bool estimated = result.camera.image_width() <= 0;
  c.text("Coverage: " + std::to_string(missing) + " of " + std::to_string(cols * rows) +
             " cells reached by no corner (shaded)",
         cv::Point(20, 20), 0.5);
  c.text(point_counts_text(result) + " (red x)", cv::Point(20, 40), 0.4);
  c.text(std::to_string(image_size.width) + " x " + std::to_string(image_size.height) + " px" +
             (estimated ? " (image size unknown: frame estimated from the corners)" : "") +
             (skipped_corners > 0 ? "; " + std::to_string(skipped_corners) + " corners of skipped views (grey o)"
                                  : std::string()) +
             "; the distortion is poorly known where no corner was",
         cv::Point(20, 58), 0.4);
  draw_view_legend(c, result, frame.x + frame.width + 15, frame.y + 12, 240, "view (outliers)");
  return c.img;
}

namespace {

// The pinhole camera the lens is at its centre: K() with the focal lengths (and skew) of
// the projection's derivative on the optical axis. That is K() itself for every model whose
// coefficients vanish to first order there; ds's is fx / (1 + xi), and a map against K()
// would show a ring of zero displacement instead of the lens's distortion.
Intrinsics central_pinhole(const Camera& camera) {
  Intrinsics K = camera.intrinsics();
  Eigen::Vector2d pixel;
  Eigen::Matrix<double, 2, 3> J;
  if (camera.project(Eigen::Vector3d(0.0, 0.0, 1.0), &pixel, &J) && J(0, 0) > 0.0 && J(1, 1) > 0.0) {
    K.fx = J(0, 0);
    K.fy = J(1, 1);
    K.skew = J(0, 1);
  }
  return K;
}

// How far from p the central pinhole sees the ray the camera sees at p; 1e6 where there is
// no such ray (outside the valid region, 90 degrees and more from the axis). Far beyond a
// fold-over the polynomial explodes; a large finite value keeps the colour scale and the
// contours meaningful.
double displacement(const Camera& camera, const Intrinsics& K, const Eigen::Vector2d& p) {
  Eigen::Vector3d bearing;
  if (!camera.unproject(p, &bearing) || !(bearing.z() > 0.0)) return 1e6;
  const double x = bearing.x() / bearing.z(), y = bearing.y() / bearing.z();
  const double m = (Eigen::Vector2d(K.fx * x + K.skew * y + K.cx, K.fy * y + K.cy) - p).norm();
  return std::isfinite(m) ? std::min(m, 1e6) : 1e6;
}

}  // namespace

cv::Mat distortion_displacement(const Camera& camera, cv::Size image_size) {
  const Intrinsics K = central_pinhole(camera);
  cv::Mat d(image_size, CV_64FC1);
  for (int y = 0; y < image_size.height; ++y) {
    double* row = d.ptr<double>(y);
    for (int x = 0; x < image_size.width; ++x) row[x] = displacement(camera, K, Eigen::Vector2d(x, y));
  }
  return d;
}

cv::Mat draw_distortion(const Camera& camera, cv::Size image_size, const std::vector<View>& views,
                        PictureText* text_out) {
  const double s = frame_scale(image_size);
  const cv::Size shown(std::max(1, int(image_size.width * s)), std::max(1, int(image_size.height * s)));
  // Computed at the shown resolution (pixel centres mapped back to the image).
  const Intrinsics K0 = central_pinhole(camera);
  cv::Mat d(shown, CV_64FC1);
  for (int y = 0; y < shown.height; ++y) {
    for (int x = 0; x < shown.width; ++x) {
      d.at<double>(y, x) = displacement(camera, K0, Eigen::Vector2d((x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5));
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
  // Outside the convex hull of the corners the model is extrapolated: shown paler, and
  // the largest displacement inside the hull said apart from the one beyond it.
  std::vector<cv::Point> corners, hull;
  for (const View& v : views) {
    for (const Eigen::Vector2d& p : v.image_points) {
      corners.emplace_back(int(std::lround((p.x() + 0.5) * s - 0.5)), int(std::lround((p.y() + 0.5) * s - 0.5)));
    }
  }
  if (corners.size() >= 3) cv::convexHull(corners, hull);
  cv::Mat measured(shown, CV_8UC1, cv::Scalar(hull.size() >= 3 ? 0 : 255));
  if (hull.size() >= 3) cv::fillConvexPoly(measured, hull, cv::Scalar(255));
  const cv::Mat extrapolated = valid & ~measured;
  double max_measured = 0.0;
  if (cv::countNonZero(valid & measured) > 0) {
    cv::minMaxLoc(d, nullptr, &max_measured, nullptr, nullptr, valid & measured);
  }
  const bool has_extrapolated = hull.size() >= 3 && cv::countNonZero(extrapolated) > 0;
  if (has_extrapolated) {
    cv::Mat pale;
    cv::addWeighted(colours, 0.45, cv::Mat(colours.size(), colours.type(), kWhite), 0.55, 0, pale);
    pale.copyTo(colours, extrapolated);
  }

  const cv::Rect frame(20, 66, shown.width, shown.height);
  Canvas c(frame.y + frame.height + 40, std::max(760, frame.x + frame.width + 110), text_out);
  cv::Mat& img = c.img;
  colours.copyTo(img(frame));
  cv::Mat view = img(frame);
  const cv::Point origin = frame.tl();
  // The titles first: the contour labels and the ticks go where they leave them free.
  c.text("Distortion: |distorted - ideal pixel|, up to " + fmt("%.3g", max_measured) +
             " px where corners were",
         cv::Point(20, 20), 0.5);
  c.text(std::string(has_extrapolated ? fmt("%.3g", max_d) + " px extrapolated (pale, beyond the dashed hull "
                                                           "of the corners)"
                                      : std::string("no pixel beyond the corners' hull")) +
             (cv::countNonZero(~valid) > 0 ? "; grey: outside the valid region" : ""),
         cv::Point(20, 40), 0.4);
  c.text("over the " + std::to_string(image_size.width) + " x " +
             std::to_string(image_size.height) +
             " image; white lines: contours in px; x: principal point" +
             (std::abs(K0.fx - camera.intrinsics().fx) > 1e-9 * camera.intrinsics().fx
                  ? "; ideal: the pinhole of the lens's centre, f " + fmt("%.1f", K0.fx) + ", " + fmt("%.1f", K0.fy)
                  : std::string()),
         cv::Point(20, 57), 0.4);
  if (has_extrapolated) {
    for (std::size_t k = 0; k < hull.size(); ++k) {
      dashed_line(view, hull[k], hull[(k + 1) % hull.size()], kBlack);
    }
  }
  const Intrinsics K = camera.intrinsics();
  static const double kLevels[] = {0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
  std::vector<double> drawn;
  for (const double level : kLevels) {
    if (level >= max_d) break;
    // Pixels outside the valid region (1e6) count as above every level: the outline of
    // the grey region is no iso-line (with `& valid` it was one for every level, and the
    // labels of the small levels went to a grey image corner, beside the colour bar's
    // top, where they read as its ticks: kb4, ds and eucm, whose valid region ends
    // inside the image corners).
    cv::Mat above = d >= level;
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
    if (at.x >= 0) {
      const std::string s = fmt("%g", level);
      const cv::Point p = origin + at + cv::Point(3, -3);
      c.place(s, {p, p + cv::Point(-text_width(s, 0.38) - 6, 0), p + cv::Point(0, 14),
                  p + cv::Point(-text_width(s, 0.38) - 6, 14)}, 0.38);
    }
    drawn.push_back(level);
  }
  cross(img, cv::Point2d(frame.x + (K.cx + 0.5) * s, frame.y + (K.cy + 0.5) * s), 6, kWhite, 2);

  // Colour bar with the contour levels as ticks (the top and 0 first; a tick whose label
  // would touch an earlier one is left out).
  std::vector<double> ticks = {std::round(top * 10) / 10, 0.0};
  ticks.insert(ticks.end(), drawn.rbegin(), drawn.rend());
  detail::draw_colour_bar(c, cv::Rect(frame.x + frame.width + 20, frame.y, 20, frame.height),
                          [top](double value) { return value / top; }, ticks, "px");
  return c.img;
}

cv::Mat draw_board_poses(const std::vector<View>& views, const CalibrationResult& result,
                         PictureText* text_out) {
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
  // The field of view's edges in X-Z, when the image width is known: the bearings of the
  // left and right borders of the principal row, through the lens model (a fisheye's reach
  // 90 degrees and beyond). An edge within 70 degrees of the axis widens the picture to
  // its reach at depth z_max; a wider one is drawn to the picture's border.
  const Intrinsics K = result.camera.intrinsics();
  const int width = result.camera.image_width();
  std::vector<Eigen::Vector2d> edges;
  for (const double u : {-0.5, width - 0.5}) {
    Eigen::Vector3d bearing;
    if (width <= 0 || !result.camera.unproject(Eigen::Vector2d(u, K.cy), &bearing)) continue;
    const Eigen::Vector2d direction(bearing.x(), bearing.z());
    if (!(direction.norm() > 0.0)) continue;
    edges.push_back(direction.normalized());
    if (edges.back().y() > std::cos(70.0 * M_PI / 180.0)) {
      const double x = edges.back().x() / edges.back().y() * z_max;
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
    }
  }
  const double pad = 0.05 * std::max(x_max - x_min, z_max);
  x_min -= pad;
  x_max += pad;
  // Equal scales on both axes: this is a map, angles must look like angles.
  const double px_per_unit = std::min(700.0 / (x_max - x_min), 600.0 / (z_max + pad));
  const Axes axes{cv::Rect(80, 60, int((x_max - x_min) * px_per_unit), int((z_max + pad) * px_per_unit)),
                  x_min, x_max, -pad, z_max};
  Canvas c(axes.area.y + axes.area.height + 80, std::max(760, axes.area.x + axes.area.width + 30), text_out);
  cv::Mat& img = c.img;
  c.text("Board poses seen from above (camera at the bottom, looking up)", cv::Point(20, 22), 0.5);
  draw_axes(c, axes, "X (board units, right of the camera)", "Z (depth, board units)");

  const cv::Point2d camera = axes.to_px(0, 0);
  for (const Eigen::Vector2d& d : edges) {  // Each edge to where it leaves the picture.
    double t = std::numeric_limits<double>::infinity();
    if (d.y() > 0.0) t = std::min(t, z_max / d.y());
    if (d.y() < 0.0) t = std::min(t, pad / -d.y());
    if (d.x() > 0.0) t = std::min(t, x_max / d.x());
    if (d.x() < 0.0) t = std::min(t, x_min / d.x());
    if (std::isfinite(t)) dashed_line(img, camera, axes.to_px(t * d.x(), t * d.y()), kGrey);
  }
  cv::circle(img, camera, 5, kBlack, cv::FILLED, cv::LINE_AA);
  const std::vector<cv::Scalar> colours = view_colours(result);
  std::vector<cv::Point2d> centres(outlines.size());
  int drawn = 0;
  // Grey boards first, so that the highlighted ones stay on top.
  std::vector<std::size_t> order(outlines.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_partition(order.begin(), order.end(), [&](std::size_t i) { return colours[i] == kOtherViews; });
  for (const std::size_t i : order) {
    if (outlines[i].empty()) continue;
    ++drawn;
    std::vector<cv::Point> poly;
    cv::Point2d centre(0, 0);
    for (const Eigen::Vector2d& p : outlines[i]) {
      const cv::Point2d q = axes.to_px(p.x(), p.y());
      poly.emplace_back(int(std::lround(q.x)), int(std::lround(q.y)));
      centre += q * 0.25;
    }
    centres[i] = centre;
    cv::Mat overlay = img.clone();
    cv::fillConvexPoly(overlay, poly, colours[i], cv::LINE_AA);
    cv::addWeighted(overlay, 0.35, img, 0.65, 0, img);
    cv::polylines(img, poly, true, colours[i], 2, cv::LINE_AA);
  }
  // The numbers after every board, each on a free spot near its board's centre (a thin
  // line to the centre when it had to move); those that find none are counted.
  int unnumbered = 0;
  for (std::size_t i = 0; i < outlines.size(); ++i) {
    if (outlines[i].empty()) continue;
    const std::string s = std::to_string(i + 1);
    std::vector<cv::Point> candidates = around(centres[i], text_size(s, 0.4), 40);
    // Inside the axes only: tick labels and names are outside.
    candidates.erase(std::remove_if(candidates.begin(), candidates.end(), [&](cv::Point at) {
                       const cv::Rect box = Canvas::box_of(s, at, 0.4, true);
                       return (box & axes.area) != box;
                     }), candidates.end());
    cv::Point at;
    if (!c.place(s, candidates, 0.4, &at)) {
      ++unnumbered;
      continue;
    }
    const cv::Rect box = Canvas::box_of(s, at, 0.4, true);
    if (!box.contains(cv::Point(int(centres[i].x), int(centres[i].y)))) {
      const cv::Point2d mid(box.x + box.width / 2.0, box.y + box.height / 2.0);
      const cv::Point2d d = centres[i] - mid;
      // From the box's edge (where the line leaves it) to the centre.
      const double t = std::min(box.width / 2.0 / std::max(1e-9, std::abs(d.x)),
                                box.height / 2.0 / std::max(1e-9, std::abs(d.y)));
      cv::line(img, mid + d * std::min(1.0, t), centres[i], kBlack, 1, cv::LINE_AA);
    }
  }
  const int bottom = axes.area.y + axes.area.height + 62;
  c.text(std::to_string(drawn) + " boards of the " + std::to_string(result.num_used_views) +
             " used views, numbered as in the table" +
             (unnumbered > 0 ? "; " + std::to_string(unnumbered) + (unnumbered == 1 ? " number" : " numbers") + std::string(" left out (no room)")
                             : std::string()),
         cv::Point(20, bottom), 0.4);
  return img;
}

cv::Mat draw_view_corners(const cv::Mat& image, const View& view, const ViewResult& view_result,
                          const Camera& camera, PictureText* text_out) {
  cv::Mat colour;
  if (image.channels() == 1) {
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, colour, cv::COLOR_BGRA2BGR);
  } else {
    colour = image.clone();
  }
  if (colour.depth() != CV_8U) colour.convertTo(colour, CV_8U);
  // The board's region (its corners with a margin), enlarged: at 640 x 480 a board's
  // markers and magnified residuals are a blob otherwise.
  const cv::Rect whole(0, 0, colour.cols, colour.rows);
  cv::Rect region = whole;
  if (!view.image_points.empty()) {
    double x0 = view.image_points[0].x(), x1 = x0, y0 = view.image_points[0].y(), y1 = y0;
    for (const Eigen::Vector2d& p : view.image_points) {
      x0 = std::min(x0, p.x());
      x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y());
      y1 = std::max(y1, p.y());
    }
    const double margin = std::max(20.0, 0.1 * std::max(x1 - x0, y1 - y0));
    region = cv::Rect(cv::Point(int(std::floor(x0 - margin)), int(std::floor(y0 - margin))),
                      cv::Point(int(std::ceil(x1 + margin)) + 1, int(std::ceil(y1 + margin)) + 1)) &
             whole;
    if (region.area() <= 0) region = whole;
  }
  const double scale = std::clamp(std::min(900.0 / std::max(1, region.width), 700.0 / std::max(1, region.height)),
                                  std::min(1.0, 900.0 / std::max(1, std::max(colour.cols, colour.rows))), 4.0);
  cv::Mat shown;
  cv::resize(colour(region), shown, cv::Size(), scale, scale, scale > 1 ? cv::INTER_CUBIC : cv::INTER_AREA);
  const int bar = 64;
  Canvas c(shown.rows + bar, std::max(shown.cols, 760), text_out);
  cv::Mat& img = c.img;
  shown.copyTo(img(cv::Rect(0, bar, shown.cols, shown.rows)));
  // Pixel centres: image pixel p is at (p - region corner + 0.5) * scale - 0.5 in `shown`.
  const auto to_shown = [&](const Eigen::Vector2d& p) {
    return cv::Point2d((p.x() - region.x + 0.5) * scale - 0.5, (p.y() - region.y + 0.5) * scale - 0.5 + bar);
  };
  constexpr double kMagnify = 10.0;  // Residuals of a tenth of a pixel become visible.
  const int mark = int(std::lround(std::clamp(3.0 * scale, 4.0, 10.0)));
  const int thickness = scale >= 1.5 ? 2 : 1;
  for (std::size_t k = 0; k < view.image_points.size(); ++k) {
    const cv::Point2d seen = to_shown(view.image_points[k]);
    cv::circle(img, seen, mark, kGreen, thickness, cv::LINE_AA);
    const Eigen::Vector3d p = view_result.T_cam_board *
                              Eigen::Vector3d(view.board_points[k].x(), view.board_points[k].y(), 0.0);
    Eigen::Vector2d projected;
    if (!camera.project(p, &projected)) continue;
    const cv::Point2d proj = to_shown(projected);
    cross(img, proj, mark - 1, kRed, thickness);
    cv::line(img, proj, proj + (seen - proj) * kMagnify, cv::Scalar(0, 220, 255), thickness, cv::LINE_AA);
    if (is_outlier(view_result, int(k))) cv::circle(img, seen, 2 * mark + 2, kMagenta, 2, cv::LINE_AA);
  }
  c.text(fit_text("Worst view: " + view.name + ", RMS " + fmt("%.3f px", view_result.rms_px) +
                      " over its inliers, " + fmt("%.3f px", view_result.rms_all_px) + " over all " +
                      std::to_string(view_result.num_points) + " points, " +
                      std::to_string(view_result.num_outliers) + " outliers",
                  img.cols - 16, 0.5),
         cv::Point(8, 18), 0.5);
  c.text("green o: detected; red +: reprojected; yellow: residual x10; magenta ring: outlier",
         cv::Point(8, 37), 0.4);
  c.text(region == whole && scale == 1.0
             ? std::string("the whole image")
             : "the board's region (" + std::to_string(region.x) + ", " + std::to_string(region.y) +
                   ") to (" + std::to_string(region.x + region.width) + ", " +
                   std::to_string(region.y + region.height) + ") of the " +
                   std::to_string(colour.cols) + " x " + std::to_string(colour.rows) +
                   " image, shown " + fmt("%.2g", scale) + " times",
         cv::Point(8, 56), 0.4);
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

  // A short table of contents: the page is long with many views.
  static const std::pair<const char*, const char*> kPictureTitles[] = {
      {"residuals.png", "Residuals"},   {"view_rms.png", "RMS per view"},
      {"coverage.png", "Coverage"},     {"distortion.png", "Distortion"},
      {"poses.png", "Board poses"},     {"uncertainty.png", "Projection uncertainty"},
      {"uncertainty_distance.png", "Uncertainty against distance"},
      {"worst_view.png", "Worst view"}};
  const auto picture_id = [](const std::string& picture) {
    return "picture-" + picture.substr(0, picture.find('.'));
  };
  h << "<nav><ul>\n<li><a href=\"#parameters\">Parameters</a></li>\n"
       "<li><a href=\"#numbers\">Residuals and outliers</a></li>\n"
       "<li><a href=\"#views\">Views</a></li>\n<li><a href=\"#pictures\">Pictures</a>: ";
  for (std::size_t i = 0; i < pictures.size(); ++i) {
    std::string title = pictures[i];
    for (const auto& [name, t] : kPictureTitles) {
      if (pictures[i] == name) title = t;
    }
    h << (i ? ", " : "") << "<a href=\"#" << html_escape(picture_id(pictures[i])) << "\">"
      << html_escape(title) << "</a>";
  }
  h << "</li>\n</ul></nav>\n";

  h << "<h2 id=\"parameters\">Parameters (lens model " << html_escape(result.camera.model_name())
    << ")</h2>\n";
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
    << (result.camera.image_width() > 0 ? "" : " (not given: estimated from the corners)")
    << ".</p>\n";
  // The same numbers and words as the summary on stdout and the JSON file ("points",
  // "inliers", "outliers", "pixel_noise_px", "robust_sigma_px").
  h << "<h2 id=\"numbers\">Residuals and outliers</h2>\n<p>"
    << "RMS reprojection error: " << fmt("%.6g", result.rms_px) << " px per point ("
    << html_escape(point_counts_text(result)) << ").<br>\n"
    << "RMS over all points, outliers included: " << fmt("%.6g", result.rms_all_px) << " px.<br>\n"
    << html_escape(noise_text(result)) << ".<br>\n"
    << "Solver: " << result.iterations << " iterations, "
    << (result.converged ? "converged" : "not converged") << ", initial RMS "
    << fmt("%.6g", result.initial_rms_px) << " px.</p>\n";

  const std::vector<int> flagged = flagged_views(result);
  const int worst = worst_view(result);
  h << "<h2 id=\"views\">Views</h2>\n<table>\n<tr><th>#</th><th class=\"l\">name</th><th>points</th>"
       "<th>inliers</th><th>outliers</th><th>RMS (px)</th><th>all RMS (px)</th><th class=\"l\"></th></tr>\n";
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    const ViewResult& v = result.views[i];
    const bool bad = std::find(flagged.begin(), flagged.end(), int(i)) != flagged.end();
    h << "<tr" << (bad ? " class=\"bad\"" : "") << "><td>" << i + 1 << "</td><td class=\"l\">"
      << html_escape(v.name) << "</td><td>" << v.num_points << "</td><td>"
      << v.num_points - v.num_outliers << "</td><td>" << v.num_outliers << "</td><td>"
      << (v.used ? fmt("%.4f", v.rms_px) : std::string("-")) << "</td><td>"
      << (v.used ? fmt("%.4f", v.rms_all_px) : std::string("-")) << "</td><td class=\"l\">";
    if (!v.used) h << "skipped: " << html_escape(v.problem);
    if (int(i) == worst) h << "worst ";
    if (bad) h << "! above twice the median";
    h << "</td></tr>\n";
  }
  h << "</table>\n";

  static const std::pair<const char*, const char*> kCaptions[] = {
      {"residuals.png", "Every residual (observed minus projected pixel) as a point, coloured by "
                        "view (with more than nine views, the eight of largest RMS; the others "
                        "grey); outliers as crosses, or arrows when beyond the axes. The circle is "
                        "the pixel noise, the per-axis sigma of the inliers."},
      {"view_rms.png", "RMS per view; red bars are views above twice the median RMS, the number "
                       "in brackets counts the outliers of the view."},
      {"coverage.png", "Every detected corner over the image frame. Shaded cells were reached "
                       "by no corner: the distortion there is extrapolated, so add views with "
                       "the board near those parts of the image."},
      {"distortion.png", "How far the model moves each pixel (colour, with contours in pixels); "
                         "pale beyond the convex hull of the corners, where it is extrapolated; "
                         "grey where the model is not valid."},
      {"poses.png", "The boards in the camera frame seen from above, numbered as in the table."},
      {"uncertainty.png", "How far off the projection of a point at infinity may be: the "
                          "worst-direction standard deviation of where the ray seen at each pixel "
                          "projects, propagated from the corner noise through the solution "
                          "(mrcal's mean-pcam; docs/method.md). Grey: outside the valid region."},
      {"uncertainty_distance.png", "The same at the image centre against the distance of the point."},
      {"worst_view.png", "The view with the largest RMS over all its points (outliers "
                         "included), its board's region enlarged: detected "
                         "and reprojected corners, residuals magnified ten times, outliers ringed."},

  };
  h << "<h2 id=\"pictures\">Pictures</h2>\n";
  for (const std::string& picture : pictures) {
    h << "<figure id=\"" << html_escape(picture_id(picture)) << "\"><img src=\"" << html_escape(picture) << "\" alt=\"" << html_escape(picture)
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
        {"distortion.png", draw_distortion(result.camera, size, views)},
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
