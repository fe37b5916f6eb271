#include "camcalib/io/rig_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "camcalib/io/corner_io.h"
#include "camcalib/io/report.h"
#include "rig_report_detail.h"
#include "file_util.h"
#include "image_codecs.h"

namespace camcalib {

namespace {

const cv::Scalar kInk(40, 40, 40), kCamera(200, 90, 20), kBoard(60, 160, 60), kGrid(225, 225, 225);

std::string format_tick(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

}  // namespace

namespace detail {

std::vector<double> axis_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * magnitude;
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  }
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k += 1.0) {
    const double tick = k * step;
    ticks.push_back(std::abs(tick) < 1e-12 * step ? 0.0 : tick);
  }
  return ticks;
}

}  // namespace detail

cv::Mat draw_rig_from_above(const RigResult& result) {
  const int size = 800, margin = 80;
  cv::Mat image(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  // Everything in the reference frame, (x, z).
  std::vector<Eigen::Vector3d> centres, axes;
  for (const RigCameraResult& camera : result.cameras) {
    const SE3 T_ref_cam = camera.T_cam_ref.inverse();
    centres.push_back(T_ref_cam.translation());
    axes.push_back(T_ref_cam.rotation().col(2));
  }
  std::vector<std::array<Eigen::Vector3d, 2>> boards;
  double lo_x = 0, hi_x = 0, lo_z = 0, hi_z = 0;
  const auto extend = [&](const Eigen::Vector3d& p) {
    lo_x = std::min(lo_x, p.x());
    hi_x = std::max(hi_x, p.x());
    lo_z = std::min(lo_z, p.z());
    hi_z = std::max(hi_z, p.z());
  };
  for (const Eigen::Vector3d& c : centres) extend(c);
  for (size_t f = 0; f < result.frames.size(); ++f) {
    if (!result.frames[f].used) continue;
    // The board's origin (its corner (0, 0)); its extent is not part of the result.
    const Eigen::Vector3d a = result.frames[f].T_ref_board.translation();
    boards.push_back({a, a});
    extend(a);
  }
  const double span = std::max({hi_x - lo_x, hi_z - lo_z, 1e-9});
  const double scale = (size - 2 * margin) / span;
  const auto to_pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point(static_cast<int>(std::lround(margin + (p.x() - lo_x) * scale)),
                     static_cast<int>(std::lround(size - margin - (p.z() - lo_z) * scale)));
  };
  // Axes in board units (the unit of the board points: that of --square), one scale for
  // both: a grid line, a tick and its value at every step of 1, 2 or 5 x 10^k.
  const int plot_lo = margin - 20, plot_hi = size - margin + 20;
  const double pad = 20.0 / scale;
  cv::rectangle(image, cv::Point(plot_lo, plot_lo), cv::Point(plot_hi, plot_hi), kInk, 1);
  for (const double x : detail::axis_ticks(lo_x - pad, lo_x + span + pad, 6)) {
    const int u = to_pixel(Eigen::Vector3d(x, 0.0, lo_z)).x;
    cv::line(image, cv::Point(u, plot_lo + 1), cv::Point(u, plot_hi - 1), kGrid, 1);
    cv::line(image, cv::Point(u, plot_hi), cv::Point(u, plot_hi + 5), kInk, 1);
    const std::string label = format_tick(x);
    const cv::Size text = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, nullptr);
    cv::putText(image, label, cv::Point(u - text.width / 2, plot_hi + 8 + text.height),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  }
  for (const double z : detail::axis_ticks(lo_z - pad, lo_z + span + pad, 6)) {
    const int v = to_pixel(Eigen::Vector3d(lo_x, 0.0, z)).y;
    cv::line(image, cv::Point(plot_lo + 1, v), cv::Point(plot_hi - 1, v), kGrid, 1);
    cv::line(image, cv::Point(plot_lo - 5, v), cv::Point(plot_lo, v), kInk, 1);
    const std::string label = format_tick(z);
    const cv::Size text = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, nullptr);
    cv::putText(image, label, cv::Point(plot_lo - 8 - text.width, v + text.height / 2),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  }
  {
    const std::string x_title = "X (board units)";
    const cv::Size text = cv::getTextSize(x_title, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr);
    cv::putText(image, x_title, cv::Point((size - text.width) / 2, size - 12), cv::FONT_HERSHEY_SIMPLEX,
                0.5, kInk, 1, cv::LINE_AA);
    cv::putText(image, "Z (board units)", cv::Point(8, plot_lo - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk,
                1, cv::LINE_AA);
  }
  for (const auto& board : boards) {
    cv::circle(image, to_pixel(board[0]), 3, kBoard, cv::FILLED, cv::LINE_AA);
  }
  for (size_t c = 0; c < centres.size(); ++c) {
    const cv::Point p = to_pixel(centres[c]);
    const cv::Point q = to_pixel(centres[c] + axes[c] * (0.08 * span));
    cv::arrowedLine(image, p, q, kCamera, 2, cv::LINE_AA);
    cv::circle(image, p, 6, kCamera, cv::FILLED, cv::LINE_AA);
    cv::putText(image, result.cameras[c].name, p + cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1,
                cv::LINE_AA);
  }
  cv::putText(image, "rig from above, reference camera frame: X right, Z (its depth) up; dots: board origins",
              cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  return image;
}

cv::Mat draw_visibility(const RigObservations& rig, const RigResult& result) {
  const int frames = static_cast<int>(rig.frame_names.size());
  const int cameras = static_cast<int>(rig.cameras.size());
  const int cell = std::clamp(1200 / std::max(1, frames), 2, 24), top = 48;
  // Columns in natural order of the frame names (frames are numbered in order of first
  // appearance, the reference camera's first).
  std::vector<int> column_of(static_cast<size_t>(frames)), order(static_cast<size_t>(frames));
  for (int f = 0; f < frames; ++f) order[static_cast<size_t>(f)] = f;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    return natural_less(rig.frame_names[static_cast<size_t>(x)], rig.frame_names[static_cast<size_t>(y)]);
  });
  for (int i = 0; i < frames; ++i) column_of[static_cast<size_t>(order[static_cast<size_t>(i)])] = i;
  const std::string legend = "frames (columns, in name order) by cameras (rows): green used, red given but not used "
                             "(skipped or dropped), white no view";
  // Wide enough for the longest camera name and for the whole legend, however few frames.
  int label = 100;
  for (const RigCameraObservations& camera : rig.cameras) {
    label = std::max(label, cv::getTextSize(camera.name, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr).width + 15);
  }
  const int legend_width = cv::getTextSize(legend, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, nullptr).width + 10;
  // Frame names under the columns, as many as fit side by side.
  int name_width = 1;
  for (const std::string& name : rig.frame_names) {
    name_width = std::max(name_width, cv::getTextSize(name, cv::FONT_HERSHEY_SIMPLEX, 0.35, 1, nullptr).width + 6);
  }
  const int every = std::max(1, (name_width + cell - 1) / cell);
  cv::Mat image(top + cameras * 24 + 30, std::max(label + frames * cell + name_width, legend_width), CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (int c = 0; c < cameras; ++c) {
    cv::putText(image, rig.cameras[static_cast<size_t>(c)].name, cv::Point(5, top + c * 24 + 17),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1, cv::LINE_AA);
    cv::rectangle(image, cv::Rect(label, top + c * 24 + 2, frames * cell, 20), cv::Scalar(220, 220, 220), 1);
    const RigCameraObservations& camera = rig.cameras[static_cast<size_t>(c)];
    for (size_t k = 0; k < camera.frames.size(); ++k) {
      const bool used = static_cast<size_t>(c) < result.cameras.size() &&
                        k < result.cameras[static_cast<size_t>(c)].calibration.views.size() &&
                        result.cameras[static_cast<size_t>(c)].calibration.views[k].used;
      const int column = column_of[static_cast<size_t>(camera.frames[k])];
      const cv::Rect r(label + column * cell, top + c * 24 + 2, std::max(1, cell - 1), 20);
      cv::rectangle(image, r, used ? cv::Scalar(60, 180, 60) : cv::Scalar(60, 60, 220), cv::FILLED);
    }
  }
  for (int i = 0; i < frames; i += every) {
    cv::putText(image, rig.frame_names[static_cast<size_t>(order[static_cast<size_t>(i)])],
                cv::Point(label + i * cell, top + cameras * 24 + 18), cv::FONT_HERSHEY_SIMPLEX, 0.35, kInk, 1,
                cv::LINE_AA);
  }
  cv::putText(image, legend, cv::Point(5, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  cv::putText(image, "(a frame in which no camera found the board is not a column)", cv::Point(5, 36),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  return image;
}

IoStatus write_rig_report(const std::string& dir, const RigObservations& rig, const RigResult& result,
                          const std::vector<std::vector<std::string>>& image_files) {
  if (!result.ok()) return IoStatus::failure(dir, 0, "the rig calibration failed: no report");
  if (IoStatus s = check_report_dir(dir); !s.ok()) return s;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target(dir);
  const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) return IoStatus::failure(dir, 0, "cannot create the report directory: " + ec.message());
  const auto give_up = [&](IoStatus status) {
    fs::remove_all(tmp, ec);
    return status;
  };
  if (!detail::imwrite((tmp / "rig.png").string(), draw_rig_from_above(result)) ||
      !detail::imwrite((tmp / "visibility.png").string(), draw_visibility(rig, result))) {
    return give_up(IoStatus::failure(dir, 0, "cannot write the report's pictures"));
  }
  const std::string& reference = result.cameras[0].name;
  std::string html = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>camcalib rig report</title>\n"
                     "<style>body{font-family:sans-serif;margin:2em;max-width:75em}table{border-collapse:collapse}"
                     "td,th{border:1px solid #999;padding:4px 8px;text-align:right}th{background:#eee}"
                     "td:first-child,td:nth-child(2){text-align:left}</style></head>\n<body>\n"
                     "<h1>Rig calibration</h1>\n<p>" + result.message + "</p>\n"
                     "<p>Each camera's pose is T_cam_" + reference + " (a point in " + reference +
                     "'s frame, the reference, mapped into the camera's): rvec its rotation, t its "
                     "translation; the camera's centre in " + reference + "'s frame is -R<sup>T</sup> t "
                     "(the picture below). Standard deviations: a small rotation about the camera's "
                     "x y z, and t's components.</p>\n<table>\n"
                     "<tr><th>camera</th><th>model</th><th>RMS px</th><th>fx, fy</th><th>rvec (deg)</th>"
                     "<th>t (board units)</th><th>baseline</th><th>std dev rot (deg) / t</th></tr>\n";
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const RigCameraResult& camera = result.cameras[c];
    char row[1024];
    const Eigen::Vector3d r = camera.T_cam_ref.rvec() * (180.0 / M_PI), t = camera.T_cam_ref.translation();
    const Vector6d& sd = camera.T_cam_ref_std_dev;
    const CameraParams& p = camera.calibration.camera.params();
    if (c == 0) {
      std::snprintf(row, sizeof row,
                    "<tr><td><a href=\"%s/index.html\">%s</a></td><td>%s</td><td>%.4f</td><td>%.6g, %.6g</td>"
                    "<td colspan=\"4\" style=\"text-align:center\">the reference</td></tr>\n",
                    camera.name.c_str(), camera.name.c_str(), camera.calibration.camera.model_name(),
                    camera.rms_px, p[kFx], p[kFy]);
    } else {
      std::snprintf(row, sizeof row,
                    "<tr><td><a href=\"%s/index.html\">%s</a></td><td>%s</td><td>%.4f</td><td>%.6g, %.6g</td>"
                    "<td>%.4f %.4f %.4f</td><td>%.6g %.6g %.6g</td><td>%.6g</td>"
                    "<td>%.3g %.3g %.3g / %.3g %.3g %.3g</td></tr>\n",
                    camera.name.c_str(), camera.name.c_str(), camera.calibration.camera.model_name(),
                    camera.rms_px, p[kFx], p[kFy], r.x(), r.y(), r.z(), t.x(), t.y(), t.z(), t.norm(), sd[0],
                    sd[1], sd[2], sd[3], sd[4], sd[5]);
    }
    html += row;
    std::vector<View> views = rig.cameras[c].views;
    ReportOptions camera_options;
    camera_options.title = "Camera " + camera.name + (c == 0 ? " (the reference)" : "") + " of the rig";
    camera_options.notes.push_back("Its parameters, residuals and warnings in the joint fit of the rig (the rig's "
                                   "page: ../index.html).");
    if (c < image_files.size() && image_files[c].size() == views.size()) camera_options.image_files = image_files[c];
    const IoStatus s = write_report((tmp / camera.name).string(), views, camera.calibration, camera_options);
    if (!s.ok()) return give_up(s);
  }
  html += "</table>\n<h2>The rig from above</h2>\n<img src=\"rig.png\">\n<h2>Visibility</h2>\n<img src=\"visibility.png\">\n"
          "<p>Each camera's own report (residuals, coverage, distortion): follow its name.</p>\n</body></html>\n";
  if (IoStatus s = detail::write_file_atomically((tmp / "index.html").string(), html); !s.ok()) return give_up(s);
  fs::remove_all(target, ec);
  fs::rename(tmp, target, ec);
  if (ec) return give_up(IoStatus::failure(dir, 0, "cannot move the report into place: " + ec.message()));
  return IoStatus::success();
}

}  // namespace camcalib
