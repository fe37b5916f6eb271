// Standard deviations against a Monte Carlo spread (tests/wide_calibration_test.cc with a
// few hundred draws, bench/mc_study.cc with thousands): one camera per model, fixed views
// without noise, then `draws` calibrations each on a fresh draw of Gaussian pixel noise;
// per estimated parameter, the spread of the estimates against the mean of the reported
// standard deviations. Deterministic for (model, draws, seed).
#pragma once

#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "support/init_sets.h"
#include "support/synthetic.h"

namespace camcalib::testing {

struct SpreadRow {
  std::string name;
  double empirical = 0.0;  ///< Sample standard deviation of the estimates.
  double reported = 0.0;   ///< Mean of the reported standard deviations.
};

struct SpreadResult {
  Camera truth;
  int failures = 0;  ///< Draws whose calibration failed (counted, not used).
  std::vector<SpreadRow> rows;
};

/// The coefficients the study estimates: all of the model's, but for opencv8 k1 k2 p1 p2
/// k4 (with all six radial ones free its numerator and denominator trade off on ordinary
/// data: docs/method.md, "opencv8").
inline std::optional<std::vector<std::string>> spread_coefficients(CameraModel id) {
  if (id == CameraModel::kOpencv8) return std::vector<std::string>{"k1", "k2", "p1", "p2", "k4"};
  return std::nullopt;
}

inline SpreadResult monte_carlo_spread(CameraModel id, int draws, unsigned seed,
                                       double noise_px = 0.3) {
  SpreadResult out;
  // init_study's camera in the middle of the model's range of fields of view.
  const InitSet set = make_init_set(id, 50, 101);
  out.truth = set.truth;
  SyntheticOptions so;
  so.num_views = 12;
  so.rows = 6;
  so.cols = 8;
  so.distance = 1.2;
  so.seed = seed;
  const double half = 0.5 * set.fov_deg * M_PI / 180.0;
  const SyntheticScene scene =
      make_wide_scene(out.truth, so, 0.95 * std::min(half, out.truth.max_angle()));
  CalibrationOptions options;
  options.model = id;
  options.image_width = out.truth.image_width();
  options.image_height = out.truth.image_height();
  options.num_threads = 1;
  options.coefficients = spread_coefficients(id);
  options.initial_guess = out.truth;  // the spread of the minimum, not of the initialisation
  options.reject_outliers = false;    // Gaussian noise only
  const int n = out.truth.num_params();
  std::vector<double> sum(static_cast<size_t>(n), 0.0), sum_sq(sum), reported(sum);
  std::vector<char> estimated(static_cast<size_t>(n), 0);
  std::mt19937_64 rng(seed * 7919u + 1u);
  std::normal_distribution<double> gauss(0.0, noise_px);
  int used = 0;
  for (int draw = 0; draw < draws; ++draw) {
    std::vector<View> views = scene.views_clean;
    for (View& view : views) {
      for (Eigen::Vector2d& p : view.image_points) p += Eigen::Vector2d(gauss(rng), gauss(rng));
    }
    const CalibrationResult r = calibrate(views, options);
    if (!r.ok()) {
      ++out.failures;
      continue;
    }
    ++used;
    for (int i = 0; i < n; ++i) {
      const size_t k = static_cast<size_t>(i);
      if (!r.estimated[k]) continue;
      estimated[k] = 1;
      const double e = r.camera.params()[i] - out.truth.params()[i];
      sum[k] += e;
      sum_sq[k] += e * e;
      reported[k] += r.std_dev[i];
    }
  }
  for (int i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i);
    if (!estimated[k] || used < 2) continue;
    const double mean = sum[k] / used;
    SpreadRow row;
    row.name = out.truth.param_name(i);
    row.empirical = std::sqrt(std::max(0.0, (sum_sq[k] - used * mean * mean) / (used - 1)));
    row.reported = reported[k] / used;
    out.rows.push_back(row);
  }
  return out;
}

}  // namespace camcalib::testing
