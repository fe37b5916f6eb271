// Synthetic views of a planar chessboard for tests and benchmarks: a known camera, poses
// that tilt the board in varied directions, optional Gaussian pixel noise, fixed seeds.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "camcalib/calibrate.h"
#include "camcalib/camera.h"
#include "camcalib/models/models.h"
#include "camcalib/se3.h"

namespace camcalib::testing {

struct SyntheticScene {
  Camera camera;
  std::vector<SE3> T_cam_board;
  std::vector<View> views;          ///< Noisy observations.
  std::vector<View> views_clean;    ///< The same without noise.
};

struct SyntheticOptions {
  int num_views = 20;
  int rows = 8;          ///< Inner-corner rows.
  int cols = 11;         ///< Inner-corner columns.
  double square = 1.0;   ///< Board units per square.
  double noise_px = 0.0;
  unsigned seed = 1;
  /// Largest tilt of the board away from fronto-parallel, radians.
  double max_tilt = 0.6;
  /// Distance of the board from the camera, in board widths.
  double distance = 2.2;
  /// When true every view has the same tilt (all board planes parallel).
  bool parallel = false;
};

/// A 1280x960 camera with realistic distortion (barrel, small tangential).
inline Camera default_synthetic_camera(bool with_skew = false) {
  Intrinsics K;
  K.fx = 1000.0;
  K.fy = 995.0;
  K.cx = 640.5;
  K.cy = 478.2;
  K.skew = with_skew ? 1.5 : 0.0;
  Distortion d;
  d.k1 = -0.21;
  d.k2 = 0.09;
  d.k3 = -0.012;
  d.p1 = 0.0012;
  d.p2 = -0.0008;
  return Camera(K, d, 1280, 960);
}

/// Makes `options.num_views` views of a rows x cols board seen by `camera`. Every
/// corner projects inside the image; views are spread over the image.
inline SyntheticScene make_scene(const Camera& camera, const SyntheticOptions& options) {
  SyntheticScene scene;
  scene.camera = camera;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);

  const double board_w = (options.cols - 1) * options.square;
  const double board_h = (options.rows - 1) * options.square;
  const Eigen::Vector3d centre(board_w / 2, board_h / 2, 0.0);
  const double width = camera.image_width() > 0 ? camera.image_width() : 1280;
  const double height = camera.image_height() > 0 ? camera.image_height() : 960;

  const double fixed_tilt_x = 0.35, fixed_tilt_y = -0.25;
  int attempts = 0;
  while (static_cast<int>(scene.views.size()) < options.num_views && attempts < 100000) {
    ++attempts;
    Eigen::Vector3d tilt;
    if (options.parallel) {
      tilt = Eigen::Vector3d(fixed_tilt_x, fixed_tilt_y, 0.0);
    } else {
      tilt = Eigen::Vector3d(uniform(rng) * options.max_tilt, uniform(rng) * options.max_tilt,
                             0.0);
    }
    const double roll = uniform(rng) * 0.4;
    // Board rotation: tilt about x/y and a small roll, about the optical axis, or, for
    // parallel views, about the board's own normal (so that every normal is the same).
    const Eigen::Quaterniond q =
        options.parallel ? so3_exp(tilt) * so3_exp(Eigen::Vector3d(0, 0, roll))
                         : so3_exp(Eigen::Vector3d(0, 0, roll)) * so3_exp(tilt);
    const double depth = options.distance * board_w * (1.0 + 0.25 * uniform(rng));
    const Eigen::Vector3d offset(uniform(rng) * 0.45 * board_w, uniform(rng) * 0.35 * board_h,
                                 depth);
    // t places the board centre at `offset`.
    const Eigen::Vector3d t = offset - (q * centre);
    const SE3 T(q, t);

    View clean, noisy;
    clean.name = noisy.name = "view" + std::to_string(scene.views.size());
    bool inside = true;
    for (int r = 0; r < options.rows && inside; ++r) {
      for (int c = 0; c < options.cols; ++c) {
        const Eigen::Vector2d board(c * options.square, r * options.square);
        Eigen::Vector2d pixel;
        if (!camera.project(T * Eigen::Vector3d(board.x(), board.y(), 0.0), &pixel) ||
            pixel.x() < 0 || pixel.y() < 0 || pixel.x() > width - 1 || pixel.y() > height - 1) {
          inside = false;
          break;
        }
        clean.board_points.push_back(board);
        clean.image_points.push_back(pixel);
      }
    }
    if (!inside) continue;
    noisy = clean;
    for (auto& p : noisy.image_points) {
      p += options.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
    }
    scene.T_cam_board.push_back(T);
    scene.views.push_back(std::move(noisy));
    scene.views_clean.push_back(std::move(clean));
  }
  return scene;
}

/// A 1280 x 960 camera of a wide model (kb4, ds, eucm) whose diagonal field of view is
/// `fov_deg`, with coefficients typical of such lenses (ds and eucm near what basalt fits to
/// the TUM-VI and EuRoC fisheyes): the focal length puts the ray at half the field of view on
/// the image corner, fx 0.5% above fy.
inline Camera wide_camera(CameraModel model, double fov_deg) {
  const ModelInfo& info = model_info(model);
  CameraParams p = CameraParams::Zero(info.num_params);
  p[kCx] = 640.5;
  p[kCy] = 478.2;
  const std::pair<const char*, double> typical[] = {{"k1", 0.02}, {"k2", -0.005}, {"k3", 0.001},
                                                    {"k4", -0.0002}, {"xi", -0.2}, {"alpha", 0.6},
                                                    {"beta", 1.1}};
  for (const auto& [name, value] : typical) {
    if (info.index_of(name) >= 0) p[info.index_of(name)] = value;
  }
  p[kFx] = p[kFy] = 1.0;
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  Eigen::Vector2d pixel;
  if (!Camera(model, p).project(Eigen::Vector3d(std::sin(half), 0.0, std::cos(half)), &pixel)) {
    return Camera();  // Beyond the model's reach: callers check the views they get.
  }
  const double f = std::hypot(639.5, 479.5) / (pixel.x() - p[kCx]);
  p[kFx] = 1.005 * f;
  p[kFy] = f;
  return Camera(model, p, 1280, 960);
}

/// Views of a board spread over a wide field of view: each board centre lies in a random
/// direction up to `max_angle` (radians) from the optical axis, the board facing the camera
/// with a random tilt; a view is kept when every corner projects (valid region) inside the
/// image and, when `image_circle_radius` > 0, inside that circle about the image centre.
/// Deterministic for a seed.
inline SyntheticScene make_wide_scene(const Camera& camera, const SyntheticOptions& options,
                                      double max_angle, double image_circle_radius = 0.0) {
  SyntheticScene scene;
  scene.camera = camera;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double board_w = (options.cols - 1) * options.square;
  const double board_h = (options.rows - 1) * options.square;
  const Eigen::Vector3d centre(board_w / 2, board_h / 2, 0.0);
  const double width = camera.image_width() > 0 ? camera.image_width() : 1280;
  const double height = camera.image_height() > 0 ? camera.image_height() : 960;
  const Eigen::Vector2d image_centre(0.5 * (width - 1), 0.5 * (height - 1));
  int attempts = 0;
  while (static_cast<int>(scene.views.size()) < options.num_views && attempts < 200000) {
    ++attempts;
    // Direction of the board centre: angle from the axis uniform in [0, max_angle] (so
    // that the periphery is as well observed as the centre), azimuth uniform.
    const double theta = max_angle * std::sqrt(0.5 * (uniform(rng) + 1.0));
    const double phi = M_PI * uniform(rng);
    const Eigen::Vector3d direction(std::sin(theta) * std::cos(phi),
                                    std::sin(theta) * std::sin(phi), std::cos(theta));
    const double depth = options.distance * board_w * (1.0 + 0.3 * uniform(rng));
    // The board faces the camera (its normal along -direction), then tilts and rolls.
    const Eigen::Quaterniond facing =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), direction);
    const Eigen::Vector3d tilt(uniform(rng) * options.max_tilt, uniform(rng) * options.max_tilt,
                               uniform(rng) * M_PI);
    const Eigen::Quaterniond q = facing * so3_exp(tilt);
    const Eigen::Vector3d t = depth * direction - q * centre;
    const SE3 T(q, t);
    View clean;
    clean.name = "view" + std::to_string(scene.views.size());
    bool inside = true;
    for (int r = 0; r < options.rows && inside; ++r) {
      for (int c = 0; c < options.cols; ++c) {
        const Eigen::Vector2d board(c * options.square, r * options.square);
        const Eigen::Vector3d p = T * Eigen::Vector3d(board.x(), board.y(), 0.0);
        Eigen::Vector2d pixel;
        // Not seen at a grazing angle (a detector would not find such a board).
        const Eigen::Vector3d normal = q * Eigen::Vector3d::UnitZ();
        if (!(std::abs(normal.dot(p.normalized())) > 0.26) || !camera.project(p, &pixel) || pixel.x() < 0 ||
            pixel.y() < 0 || pixel.x() > width - 1 || pixel.y() > height - 1 ||
            (image_circle_radius > 0 && (pixel - image_centre).norm() > image_circle_radius)) {
          inside = false;
          break;
        }
        clean.board_points.push_back(board);
        clean.image_points.push_back(pixel);
      }
    }
    if (!inside) continue;
    View noisy = clean;
    for (auto& p : noisy.image_points) {
      p += options.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
    }
    scene.T_cam_board.push_back(T);
    scene.views.push_back(std::move(noisy));
    scene.views_clean.push_back(std::move(clean));
  }
  return scene;
}

}  // namespace camcalib::testing
