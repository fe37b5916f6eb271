// A program with its own corner detector links only camcalib::camcalib (Eigen, Ceres; no
// OpenCV): it builds a camera from parameters, makes the views its detector would have
// found (here: synthetic ones, with 0.1 px noise), calibrates, and uses the result.
// Exits 1 when the calibration does not recover the camera.
#include <camcalib/calibrate.h>
#include <camcalib/camera.h>
#include <camcalib/se3.h>
#include <camcalib/version.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

int main() {
  // The camera to recover: 640 x 480, barrel distortion; pixels, OpenCV's convention.
  camcalib::Intrinsics K;
  K.fx = 530.0;
  K.fy = 528.0;
  K.cx = 322.0;
  K.cy = 241.0;
  camcalib::Distortion d;
  d.k1 = -0.25;
  d.k2 = 0.08;
  d.p1 = 0.001;
  d.p2 = -0.0005;
  const camcalib::Camera truth(K, d, 640, 480);

  // A 9 x 6 inner-corner chessboard with 25 mm squares, seen in 12 poses T_cam_board.
  std::mt19937 rng(42);
  std::normal_distribution<double> noise_px(0.0, 0.1);
  std::vector<camcalib::View> views;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.5 * std::sin(1.7 * i), b = 0.5 * std::cos(2.3 * i);
    const Eigen::Vector3d rvec(a, b, 0.1 * std::sin(i));         // radians
    const Eigen::Vector3d tvec(-100.0 + 10.0 * std::cos(i), -60.0 + 10.0 * std::sin(i),
                               420.0 + 40.0 * std::sin(0.7 * i));  // millimetres
    const camcalib::SE3 T_cam_board = camcalib::SE3::from_rvec_tvec(rvec, tvec);
    camcalib::View view;
    view.name = "view" + std::to_string(i);
    for (int row = 0; row < 6; ++row) {
      for (int col = 0; col < 9; ++col) {
        const Eigen::Vector2d board(25.0 * col, 25.0 * row);
        Eigen::Vector2d pixel;
        if (!truth.project(T_cam_board * Eigen::Vector3d(board.x(), board.y(), 0.0), &pixel))
          continue;
        view.board_points.push_back(board);
        view.image_points.push_back(pixel + Eigen::Vector2d(noise_px(rng), noise_px(rng)));
      }
    }
    views.push_back(view);
  }

  camcalib::CalibrationOptions options;  // zero skew, k1 k2 k3 p1 p2
  options.image_width = 640;
  options.image_height = 480;
  const camcalib::CalibrationResult result = camcalib::calibrate(views, options);
  std::printf("camcalib %s: %s: %s\n", camcalib::kVersion,
              camcalib::status_name(result.status), result.message.c_str());
  if (!result.ok()) return 1;

  const camcalib::Intrinsics found = result.camera.intrinsics();
  std::printf("fx %.2f +- %.2f (true %.2f), fy %.2f (true %.2f), cx %.2f, cy %.2f, "
              "k1 %.4f (true %.4f), rms %.3f px over %d points\n",
              found.fx, result.std_dev[camcalib::kFx], K.fx, found.fy, K.fy, found.cx,
              found.cy, result.camera.distortion().k1, d.k1, result.rms_px, result.num_points);

  // Use the calibrated camera: the pixel of the optical axis is the principal point.
  Eigen::Vector3d bearing;
  if (!result.camera.unproject(Eigen::Vector2d(found.cx, found.cy), &bearing)) return 1;
  std::printf("bearing of the principal point: (%.3g, %.3g, %.3g)\n", bearing.x(),
              bearing.y(), bearing.z());

  const bool ok = std::abs(found.fx - K.fx) < 0.01 * K.fx &&
                  std::abs(found.fy - K.fy) < 0.01 * K.fy && result.rms_px < 0.2 &&
                  std::abs(bearing.z() - 1.0) < 1e-12;
  std::printf("%s\n", ok ? "calibration recovered the camera" : "FAILED");
  return ok ? 0 : 1;
}
