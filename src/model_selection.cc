#include "camcalib/model_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "camcalib/models/models.h"

namespace camcalib {

std::vector<ModelCandidate> default_model_candidates(const CalibrationOptions& base) {
  std::vector<ModelCandidate> out;
  const std::vector<std::vector<std::string>> subsets = {
      {"k1"}, {"k1", "k2"}, {"k1", "k2", "p1", "p2"}, {"k1", "k2", "p1", "p2", "k3"}};
  for (const auto& subset : subsets) {
    ModelCandidate c;
    c.options = base;
    c.options.model = CameraModel::kPinholeRadtan;
    c.options.coefficients = subset;
    c.options.initial_guess.reset();
    std::string list;
    for (const auto& name : subset) list += (list.empty() ? "" : ",") + name;
    c.name = "pinhole-radtan " + list;
    c.num_coefficients = static_cast<int>(subset.size());
    out.push_back(std::move(c));
  }
  for (const CameraModel model : {CameraModel::kOpencv8, CameraModel::kKb4,
                                  CameraModel::kDoubleSphere, CameraModel::kEucm}) {
    ModelCandidate c;
    c.options = base;
    c.options.model = model;
    c.options.coefficients.reset();
    c.options.initial_guess.reset();
    c.name = model_info(model).name;
    c.num_coefficients = static_cast<int>(model_info(model).coefficient_names().size());
    out.push_back(std::move(c));
  }
  return out;
}

namespace {

// The held-out view with the trained camera held: only its pose is fitted.
bool score_view(const View& view, const Camera& trained, const CalibrationOptions& base,
                double* ssr, int* points) {
  CalibrationOptions options = base;
  options.model = trained.model();
  options.initial_guess = trained;
  options.fix_focal_length = true;
  options.fix_principal_point = true;
  options.estimate_skew = false;
  options.coefficients = std::vector<std::string>{};
  // Every point of the held-out view counts: with outlier rejection a model that misfits
  // the periphery would have exactly those corners rejected, and look better than it is.
  options.reject_outliers = false;
  const CalibrationResult r = calibrate({view}, options);
  if (!r.ok()) return false;
  *ssr += r.rms_px * r.rms_px * r.num_points;
  *points += r.num_points;
  return true;
}

}  // namespace

ModelSelection select_model(const std::vector<View>& views, std::vector<ModelCandidate> candidates,
                            int folds, double tolerance) {
  ModelSelection selection;
  selection.candidates = std::move(candidates);
  selection.folds = std::min<int>(folds, static_cast<int>(views.size()));
  if (selection.folds < 2 || views.size() < 4) {
    selection.problem = "cross-validation needs at least 4 views";
    return selection;
  }
  for (ModelCandidate& c : selection.candidates) {
    const CalibrationResult all = calibrate(views, c.options);
    if (!all.ok()) {
      c.problem = all.message;
      continue;
    }
    c.rms_px = all.rms_px;
    // A model that cannot unproject the whole image is no calibration of it, however well
    // it fits the corners (a lone k1 folding over between the corners and the image's
    // corners): not a candidate when the image size says where the border is.
    if (all.camera.image_width() > 0 && all.camera.image_height() > 0 &&
        !all.camera.valid_region_covers_image()) {
      c.excluded = true;
      c.problem = "valid only up to " +
                  std::to_string(static_cast<int>(std::floor(all.camera.max_angle() * 180.0 / M_PI))) +
                  " degrees from the axis, short of the image border";
      continue;
    }
    double ssr = 0.0;
    int points = 0;
    bool ok = true;
    for (int fold = 0; fold < selection.folds && ok; ++fold) {
      std::vector<View> train;
      std::vector<const View*> test;
      for (size_t i = 0; i < views.size(); ++i) {
        if (static_cast<int>(i % selection.folds) == fold) {
          test.push_back(&views[i]);
        } else {
          train.push_back(views[i]);
        }
      }
      const CalibrationResult trained = calibrate(train, c.options);
      if (!trained.ok()) {
        c.problem = "fold " + std::to_string(fold + 1) + ": " + trained.message;
        ok = false;
        break;
      }
      for (const View* view : test) {
        // A held-out view the trained camera cannot fit (points outside its valid
        // region) counts against the model only as a failure of the candidate.
        if (!score_view(*view, trained.camera, c.options, &ssr, &points)) {
          c.problem = "fold " + std::to_string(fold + 1) + ": a held-out view cannot be fitted";
          ok = false;
          break;
        }
      }
    }
    if (!ok || points == 0) continue;
    c.cv_rms_px = std::sqrt(ssr / points);
    c.ok = std::isfinite(c.cv_rms_px);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const ModelCandidate& c : selection.candidates) {
    if (c.ok) best = std::min(best, c.cv_rms_px);
  }
  if (!std::isfinite(best)) {
    selection.problem = "no candidate model could be calibrated and cross-validated";
    return selection;
  }
  size_t num_points = 0;
  for (const View& view : views) num_points += view.image_points.size();
  const double noise = 1.0 / std::sqrt(2.0 * static_cast<double>(std::max<size_t>(num_points, 1)));
  for (size_t i = 0; i < selection.candidates.size(); ++i) {
    const ModelCandidate& c = selection.candidates[i];
    if (!c.ok || c.cv_rms_px > best * (1.0 + tolerance)) continue;
    // The fewest coefficients; between equally many, the significantly lower
    // cross-validation score: lower by more than the relative standard error of an RMS
    // over the held-out points, 1 / sqrt(2 N). A smaller difference is noise, and the
    // order of the list (the pinhole family first) decides.
    if (selection.chosen < 0) {
      selection.chosen = static_cast<int>(i);
      continue;
    }
    const ModelCandidate& chosen = selection.candidates[static_cast<size_t>(selection.chosen)];
    if (c.num_coefficients < chosen.num_coefficients ||
        (c.num_coefficients == chosen.num_coefficients &&
         c.cv_rms_px < chosen.cv_rms_px * (1.0 - noise))) {
      selection.chosen = static_cast<int>(i);
    }
  }
  selection.ok = selection.chosen >= 0;
  return selection;
}

}  // namespace camcalib
