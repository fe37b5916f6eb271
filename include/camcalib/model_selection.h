// Choosing the lens model: each candidate is calibrated and scored by k-fold
// cross-validation over whole views (docs/method.md, "Choosing the model"), and the
// simplest candidate not significantly worse than the best is chosen.
//
//   camcalib::ModelSelection s = camcalib::select_model(views, options);
//   if (s.ok) options = s.candidates[s.chosen].options;
#pragma once

#include <string>
#include <vector>

#include "camcalib/calibrate.h"

namespace camcalib {

struct ModelCandidate {
  std::string name;             ///< "pinhole-radtan k1,k2", "kb4", ...
  CalibrationOptions options;   ///< The base options with the model and coefficients set.
  int num_coefficients = 0;     ///< The model's estimated coefficients (simplicity order).
  bool ok = false;              ///< Every fold calibrated and scored.
  std::string problem;          ///< Why not ok.
  /// Calibrated (and rms_px set) but out: its valid region does not reach the image border.
  bool excluded = false;
  /// RMS per point of the held-out views (all points: no outlier rejection), each refitted
  /// with its pose only, over all folds.
  double cv_rms_px = 0.0;
  double rms_px = 0.0;          ///< Of the fit on all views.
};

struct ModelSelection {
  bool ok = false;
  std::string problem;
  std::vector<ModelCandidate> candidates;
  int chosen = -1;  ///< Index into candidates.
  int folds = 0;
};

/// The candidates: pinhole-radtan with k1; k1 k2; k1 k2 p1 p2; k1 k2 p1 p2 k3; then
/// opencv8, kb4, ds and eucm with all their coefficients; `base`'s other options kept.
std::vector<ModelCandidate> default_model_candidates(const CalibrationOptions& base);

/// Scores each candidate by `folds`-fold cross-validation over the views (view i in fold
/// i mod folds; at least 2 folds and 2 views per fold's training set) and picks the
/// candidate with the fewest coefficients whose cv_rms_px is within `tolerance` (relative)
/// of the best (between equally many coefficients, the lower cv_rms_px when lower by more
/// than 1 / sqrt(2 x points), the noise of an RMS; else the first in the list). The held-out views
/// are scored over all their points, without outlier rejection. When the options give the
/// image size, a candidate whose valid region (fitted on all views) does not cover the image
/// is not ok (Camera::valid_region_covers_image()). Not ok when no candidate could be scored.
ModelSelection select_model(const std::vector<View>& views, std::vector<ModelCandidate> candidates,
                            int folds = 5, double tolerance = 0.05);

}  // namespace camcalib
