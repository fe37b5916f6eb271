// The random cameras of the initialisation study (bench/init_study.cc, and a few of its
// seeds in tests/initialise_test.cc): set s of n is a camera of model `id` whose field of
// view across the image diagonal is spread evenly over the model's range (90-190 degrees
// for kb4, ds and eucm, 90-120 for pinhole-radtan and opencv8), with random coefficients,
// principal point and aspect, seen in 20 views of a 6 x 8 board with 0.2 px noise.
// Deterministic for (id, s, n).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "support/synthetic.h"

namespace camcalib::testing {

struct InitSet {
  Camera truth;
  double fov_deg = 0.0;
  std::vector<View> views;
};

/// The diagonal fields of view (degrees) the study spreads a model's sets over.
inline std::pair<double, double> init_fov_range(CameraModel id) {
  return model_info(id).init == InitMethod::kFocalSearch ? std::pair{90.0, 190.0}
                                                         : std::pair{90.0, 120.0};
}

inline InitSet make_init_set(CameraModel id, int s, int n) {
  std::mt19937_64 rng(5000 + s);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto [lo, hi] = init_fov_range(id);
  const double fov = lo + (hi - lo) * s / std::max(1, n - 1);
  const double half = fov / 2 * M_PI / 180;
  const ModelInfo& info = model_info(id);
  CameraParams p = CameraParams::Zero(info.num_params);
  p[kCx] = 639.5 + 8 * u(rng);
  p[kCy] = 479.5 + 8 * u(rng);
  auto set = [&](const char* name, double v) { p[info.index_of(name)] = v; };
  switch (id) {
    case CameraModel::kKb4:
      set("k1", 0.02 * u(rng));
      set("k2", 0.005 * u(rng));
      set("k3", 0.001 * u(rng));
      set("k4", 0.0002 * u(rng));
      break;
    case CameraModel::kDoubleSphere:
      set("xi", 0.2 * u(rng));
      set("alpha", 0.6 + 0.05 * u(rng));
      break;
    case CameraModel::kEucm:
      set("alpha", 0.6 + 0.05 * u(rng));
      set("beta", 1.0 + 0.1 * u(rng));
      break;
    case CameraModel::kPinholeRadtan:
      set("k1", -0.05 + 0.03 * u(rng));
      set("k2", 0.01 * u(rng));
      set("p1", 0.0005 * u(rng));
      set("p2", 0.0005 * u(rng));
      break;
    case CameraModel::kOpencv8:
      set("k1", -0.05 + 0.03 * u(rng));
      set("k2", 0.01 * u(rng));
      set("k4", 0.02 * u(rng));
      set("p1", 0.0005 * u(rng));
      set("p2", 0.0005 * u(rng));
      break;
  }
  // The focal length that puts the ray at half the field of view on the image corner.
  p[kFx] = p[kFy] = 1;
  Eigen::Vector2d px;
  Camera(id, p).project(Eigen::Vector3d(std::sin(half), 0, std::cos(half)), &px);
  const double f = std::hypot(639.5, 479.5) / (px.x() - p[kCx]);
  p[kFy] = f;
  p[kFx] = f * (1 + 0.01 * u(rng));
  InitSet result;
  result.truth = Camera(id, p, 1280, 960);
  result.fov_deg = fov;
  SyntheticOptions so;
  so.num_views = 20;
  so.noise_px = 0.2;
  so.seed = 77 + static_cast<unsigned>(s);
  so.rows = 6;
  so.cols = 8;
  so.distance = 1.2;
  result.views =
      make_wide_scene(result.truth, so, 0.95 * std::min(half, result.truth.max_angle())).views;
  return result;
}

enum class InitOutcome {
  kReached,  ///< calibrate() from the data ends where the refinement from the truth ends.
  kFailed,   ///< calibrate() failed (exit 4): honest, but not the target.
  kWrong,    ///< calibrate() reported success somewhere else: never acceptable.
};

/// `from_data`: calibrate() alone; `from_truth`: the same data with the true camera as the
/// initial guess. The same minimum: the same RMS to 1e-6 relative (ds 3e-4: its valley of
/// nearly equal cost stops the solver at slightly different places).
inline InitOutcome classify_init(CameraModel id, const CalibrationResult& from_data,
                                 const CalibrationResult& from_truth) {
  const double tol = id == CameraModel::kDoubleSphere ? 3e-4 : 1e-6;
  if (!from_data.ok()) return InitOutcome::kFailed;
  if (!from_truth.ok()) return InitOutcome::kReached;  // the truth-started fit is the odd one
  return std::abs(from_data.rms_px - from_truth.rms_px) <= tol * from_truth.rms_px
             ? InitOutcome::kReached
             : InitOutcome::kWrong;
}

}  // namespace camcalib::testing
