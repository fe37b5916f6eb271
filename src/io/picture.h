// Drawing helpers the report's pictures share (report.cc, report_uncertainty.cc): a
// canvas that records every piece of text it draws (PictureText, report.h) so that labels
// never overlap, and the colour bar of the colour-mapped pictures. Internal to camcalib::io.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "camcalib/io/report.h"

namespace camcalib::detail {

constexpr int kPictureFont = cv::FONT_HERSHEY_SIMPLEX;

// A picture and the text it holds. Every piece of text goes through text() or place(),
// which record its bounding box, so that the tests can check that no two overlap
// (PictureText, report.h); place() draws a label only where it overlaps no earlier one.
struct Canvas {
  cv::Mat img;
  PictureText* out = nullptr;
  std::vector<cv::Rect> boxes;

  Canvas(int rows, int cols, PictureText* text_out)
      : img(rows, cols, CV_8UC3, cv::Scalar(255, 255, 255)), out(text_out) {
    if (out) *out = PictureText{};
  }

  // The box of `s` drawn with its baseline starting at `at` (boxed: with a margin).
  static cv::Rect box_of(const std::string& s, cv::Point at, double scale, bool boxed) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(s, kPictureFont, scale, 1, &baseline);
    const int m = boxed ? 2 : 0;
    return {at.x - m, at.y - size.height - m, size.width + 2 * m, size.height + baseline + 2 * m};
  }
  bool free(const cv::Rect& box) const {
    if (box.x < 0 || box.y < 0 || box.x + box.width > img.cols || box.y + box.height > img.rows) {
      return false;
    }
    for (const cv::Rect& b : boxes) {
      if ((b & box).area() > 0) return false;
    }
    return true;
  }
  void record(const std::string& s, const cv::Rect& box) {
    boxes.push_back(box);
    if (out) out->labels.push_back({s, box});
  }
  // Text at a fixed place (titles, ticks, legends); a box on white under `boxed` text.
  cv::Rect text(const std::string& s, cv::Point at, double scale = 0.45,
                const cv::Scalar& colour = cv::Scalar(0, 0, 0), int thickness = 1,
                bool boxed = false) {
    const cv::Rect box = box_of(s, at, scale, boxed);
    if (boxed) cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(img, s, at, kPictureFont, scale, colour, thickness, cv::LINE_AA);
    record(s, box);
    return box;
  }
  // A boxed label at the first of `candidates` (baseline-left points) where it overlaps no
  // earlier text; false (nothing drawn) when there is none.
  bool place(const std::string& s, const std::vector<cv::Point>& candidates, double scale,
             cv::Point* where = nullptr) {
    for (const cv::Point& at : candidates) {
      if (!free(box_of(s, at, scale, true))) continue;
      text(s, at, scale, cv::Scalar(0, 0, 0), 1, true);
      if (where) *where = at;
      return true;
    }
    return false;
  }
  void legend(const std::string& s) {
    if (out) out->legend.push_back(s);
  }
};

// OpenCV's VIRIDIS at `fraction` in [0, 1] (clamped).
inline cv::Scalar viridis(double fraction) {
  const double f = std::clamp(fraction, 0.0, 1.0);
  cv::Mat one(1, 1, CV_8UC1, cv::Scalar(255.0 * f));
  cv::Mat c;
  cv::applyColorMap(one, c, cv::COLORMAP_VIRIDIS);
  const cv::Vec3b v = c.at<cv::Vec3b>(0, 0);
  return cv::Scalar(v[0], v[1], v[2]);
}

// The colour bar of a VIRIDIS picture in `bar` (fraction 1 at the top), framed, with a tick
// and its label for each of `ticks` (values; `fraction(value)` their height in [0, 1]), in
// the order given, each only where its label touches no earlier text; `unit` below it.
inline void draw_colour_bar(Canvas& c, const cv::Rect& bar, const std::function<double(double)>& fraction,
                            const std::vector<double>& ticks, const std::string& unit) {
  for (int y = 0; y < bar.height; ++y) {
    cv::line(c.img, cv::Point(bar.x, bar.y + y), cv::Point(bar.x + bar.width - 1, bar.y + y),
             viridis(double(bar.height - 1 - y) / std::max(1, bar.height - 1)));
  }
  cv::rectangle(c.img, bar, cv::Scalar(0, 0, 0), 1);
  for (const double value : ticks) {
    const double f = fraction(value);
    // (A rounded top may end a little above the bar.)
    if (!(f >= -0.02 && f <= 1.02)) continue;
    const int y = bar.y + int(std::lround((1.0 - std::clamp(f, 0.0, 1.0)) * (bar.height - 1)));
    char label[32];
    std::snprintf(label, sizeof label, "%g", value);
    const cv::Point at(bar.x + bar.width + 7, y + 4);
    if (!c.free(Canvas::box_of(label, at, 0.38, false))) continue;
    cv::line(c.img, cv::Point(bar.x + bar.width, y), cv::Point(bar.x + bar.width + 4, y), cv::Scalar(0, 0, 0));
    c.text(label, at, 0.38);
  }
  c.text(unit, cv::Point(bar.x, bar.y + bar.height + 16), 0.4);
}

}  // namespace camcalib::detail
