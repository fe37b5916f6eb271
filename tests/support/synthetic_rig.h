// Synthetic rigs with known truth: cameras at known T_cam_ref, a board posed in front of
// one camera after another (so that frames are seen by some cameras, not all), optional
// Gaussian pixel noise, fixed seeds.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "camcalib/camera.h"
#include "camcalib/rig.h"
#include "camcalib/se3.h"

namespace camcalib::testing {

struct SyntheticRig {
  std::vector<Camera> cameras;
  std::vector<SE3> T_cam_ref;
  std::vector<SE3> T_ref_board;  ///< Per frame.
  RigObservations clean;
  RigObservations noisy;
};

struct SyntheticRigOptions {
  int num_frames = 30;
  int rows = 8;
  int cols = 11;
  double square = 1.0;
  double noise_px = 0.0;
  unsigned seed = 1;
  double max_tilt = 0.6;
  double distance = 2.2;  ///< In board widths, from the frame's anchor camera.
  /// Camera 2 never sees a frame that camera 0 sees: it is connected to the reference only
  /// through camera 1.
  bool chain = false;
};

/// A rotation about the camera's y axis (yaw) by `degrees`, then `t`.
inline SE3 yawed(double degrees, const Eigen::Vector3d& t) {
  return SE3(so3_exp(Eigen::Vector3d(0.0, degrees * M_PI / 180.0, 0.0)), t);
}

inline SyntheticRig make_rig(const std::vector<Camera>& cameras, const std::vector<SE3>& T_cam_ref,
                             const SyntheticRigOptions& options) {
  SyntheticRig rig;
  rig.cameras = cameras;
  rig.T_cam_ref = T_cam_ref;
  rig.clean.cameras.resize(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) rig.clean.cameras[c].name = "cam" + std::to_string(c);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double board_w = (options.cols - 1) * options.square;
  const double board_h = (options.rows - 1) * options.square;
  const Eigen::Vector3d centre(board_w / 2, board_h / 2, 0.0);
  rig.noisy = rig.clean;
  int attempts = 0;
  while (static_cast<int>(rig.T_ref_board.size()) < options.num_frames && attempts < 100000) {
    ++attempts;
    const size_t anchor = rig.T_ref_board.size() % cameras.size();
    const Eigen::Vector3d tilt(uniform(rng) * options.max_tilt, uniform(rng) * options.max_tilt, 0.0);
    const double roll = uniform(rng) * 0.4;
    const Eigen::Quaterniond q = so3_exp(Eigen::Vector3d(0, 0, roll)) * so3_exp(tilt);
    const double depth = options.distance * board_w * (1.0 + 0.25 * uniform(rng));
    const Eigen::Vector3d offset(uniform(rng) * 0.45 * board_w, uniform(rng) * 0.35 * board_h, depth);
    const SE3 T_anchor_board(q, offset - q * centre);
    const SE3 T_ref_board = T_cam_ref[anchor].inverse() * T_anchor_board;
    std::vector<View> seen(cameras.size());
    std::vector<char> visible(cameras.size(), 0);
    for (size_t c = 0; c < cameras.size(); ++c) {
      const SE3 T = T_cam_ref[c] * T_ref_board;
      const double width = cameras[c].image_width(), height = cameras[c].image_height();
      bool inside = true;
      for (int r = 0; r < options.rows && inside; ++r) {
        for (int k = 0; k < options.cols && inside; ++k) {
          const Eigen::Vector2d board(k * options.square, r * options.square);
          const Eigen::Vector3d p = T * Eigen::Vector3d(board.x(), board.y(), 0.0);
          Eigen::Vector2d pixel;
          inside = p.z() > 0.0 && cameras[c].project(p, &pixel) && pixel.x() >= 0 &&
                   pixel.y() >= 0 && pixel.x() <= width - 1 && pixel.y() <= height - 1;
          seen[c].board_points.push_back(board);
          seen[c].image_points.push_back(pixel);
        }
      }
      visible[c] = inside;
    }
    if (!visible[anchor]) continue;
    if (options.chain && cameras.size() > 2 && visible[0] && visible[2]) {
      visible[anchor == 2 ? 0 : 2] = 0;
    }
    const int frame = static_cast<int>(rig.T_ref_board.size());
    const std::string name = "frame" + std::to_string(frame);
    rig.T_ref_board.push_back(T_ref_board);
    rig.clean.frame_names.push_back(name);
    rig.noisy.frame_names.push_back(name);
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (!visible[c]) continue;
      seen[c].name = rig.clean.cameras[c].name + "_" + name;
      View noisy = seen[c];
      for (auto& p : noisy.image_points) p += options.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
      rig.clean.cameras[c].frames.push_back(frame);
      rig.clean.cameras[c].views.push_back(seen[c]);
      rig.noisy.cameras[c].frames.push_back(frame);
      rig.noisy.cameras[c].views.push_back(std::move(noisy));
    }
  }
  return rig;
}

/// Cameras of differing models and image sizes: the default pinhole-radtan 1280x960, a
/// 1024x768 pinhole-radtan, a 1024x1024 kb4 (its k1 k2 only).
inline Camera rig_camera(int index) {
  if (index == 0) {
    Intrinsics K{1000.0, 995.0, 640.5, 478.2, 0.0};
    Distortion d{-0.21, 0.09, -0.012, 0.0012, -0.0008};
    return Camera(K, d, 1280, 960);
  }
  if (index == 1) {
    Intrinsics K{820.0, 818.0, 515.0, 380.0, 0.0};
    Distortion d{-0.15, 0.04, 0.0, -0.0005, 0.0007};
    return Camera(K, d, 1024, 768);
  }
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kKb4).num_params);
  p[kFx] = 610.0;
  p[kFy] = 612.0;
  p[kCx] = 511.0;
  p[kCy] = 514.0;
  p[kNumCommonParams] = 0.03;
  p[kNumCommonParams + 1] = -0.01;
  return Camera(CameraModel::kKb4, p, 1024, 1024);
}

}  // namespace camcalib::testing
