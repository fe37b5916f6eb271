#include "camcalib/io/rig_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "camcalib/io/report.h"
#include "file_util.h"
#include "image_codecs.h"

namespace camcalib {

namespace {

const cv::Scalar kInk(40, 40, 40), kCamera(200, 90, 20), kBoard(60, 160, 60);

}  // namespace

cv::Mat draw_rig_from_above(const RigResult& result) {
  const int size = 800, margin = 60;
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
  cv::putText(image, "rig from above: X right, Z (reference depth) up; dots: board origins", cv::Point(10, 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1, cv::LINE_AA);
  return image;
}

cv::Mat draw_visibility(const RigObservations& rig, const RigResult& result) {
  const int frames = static_cast<int>(rig.frame_names.size());
  const int cameras = static_cast<int>(rig.cameras.size());
  const int cell = std::clamp(1200 / std::max(1, frames), 2, 24), label = 100, top = 30;
  cv::Mat image(top + cameras * 24 + 10, label + frames * cell + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int c = 0; c < cameras; ++c) {
    cv::putText(image, rig.cameras[static_cast<size_t>(c)].name, cv::Point(5, top + c * 24 + 17),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1, cv::LINE_AA);
    const RigCameraObservations& camera = rig.cameras[static_cast<size_t>(c)];
    for (size_t k = 0; k < camera.frames.size(); ++k) {
      const bool used = static_cast<size_t>(c) < result.cameras.size() &&
                        k < result.cameras[static_cast<size_t>(c)].calibration.views.size() &&
                        result.cameras[static_cast<size_t>(c)].calibration.views[k].used;
      const cv::Rect r(label + camera.frames[k] * cell, top + c * 24 + 2, std::max(1, cell - 1), 20);
      cv::rectangle(image, r, used ? cv::Scalar(60, 180, 60) : cv::Scalar(60, 60, 220), cv::FILLED);
    }
  }
  cv::putText(image, "frames (columns) seen by cameras (rows): green used, red skipped",
              cv::Point(5, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  return image;
}

IoStatus write_rig_report(const std::string& dir, const RigObservations& rig, const RigResult& result) {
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
  std::string html = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>camcalib rig report</title></head>\n<body>\n"
                     "<h1>Rig calibration</h1>\n<p>" + result.message + "</p>\n<table border=\"1\" cellpadding=\"4\">\n"
                     "<tr><th>camera</th><th>model</th><th>RMS px</th><th>rvec (deg)</th><th>t (board units)</th>"
                     "<th>std dev rot (deg) / t</th></tr>\n";
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const RigCameraResult& camera = result.cameras[c];
    char row[512];
    const Eigen::Vector3d r = camera.T_cam_ref.rvec() * (180.0 / M_PI), t = camera.T_cam_ref.translation();
    const Vector6d& sd = camera.T_cam_ref_std_dev;
    std::snprintf(row, sizeof row,
                  "<tr><td><a href=\"%s/index.html\">%s</a></td><td>%s</td><td>%.4f</td><td>%.4f %.4f %.4f</td>"
                  "<td>%.6g %.6g %.6g</td><td>%.3g %.3g %.3g / %.3g %.3g %.3g</td></tr>\n",
                  camera.name.c_str(), camera.name.c_str(), camera.calibration.camera.model_name(),
                  camera.rms_px, r.x(), r.y(), r.z(), t.x(), t.y(), t.z(), sd[0], sd[1], sd[2], sd[3], sd[4], sd[5]);
    html += row;
    std::vector<View> views = rig.cameras[c].views;
    const IoStatus s = write_report((tmp / camera.name).string(), views, camera.calibration);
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
