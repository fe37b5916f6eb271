#include "pipeline/initialise.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "distortion_init.h"
#include "extrinsics.h"
#include "homography.h"
#include "camcalib/models/models.h"
#include "zhang.h"

namespace camcalib::detail {

namespace {

// Bearings further than this from the optical axis do not enter the pose initialisation:
// their normalised coordinates (tan of the angle) grow without bound.
constexpr double kMaxInitAngleCos = 0.2588;  // cos 75 degrees

// The focal-length search: kCoarseCandidates from kMinFocal to kMaxFocal times the image
// radius in geometric steps (8% apart), then kFineCandidates between the best one's
// neighbours (1% apart). The coarse candidates are scored on at most kCoarseScoredViews
// views, the fine ones (and the best coarse one again) on at most kScoredViews, so that
// the search costs the same for 300 views as for 10,000. A coarser scan (16 steps, 28%
// apart) started eucm at 190 degrees in the basin of another minimum
// (render_calibration_test, StartFromTruthTest eucm_190).
constexpr double kMinFocal = 0.12;
constexpr double kMaxFocal = 5.0;
constexpr int kCoarseCandidates = 48;
constexpr int kFineCandidates = 7;
constexpr size_t kCoarseScoredViews = 12;
constexpr size_t kScoredViews = 40;

bool has_brown_conrady_layout(const ModelInfo& info) {
  static const char* const names[] = {"k1", "k2", "k3", "p1", "p2"};
  if (info.num_params < kP2 + 1) return false;
  for (int i = 0; i < 5; ++i) {
    if (info.param_names[static_cast<size_t>(kK1 + i)] != names[i]) return false;
  }
  return true;
}

// The image centre, or the centre of the corners' bounding box when the size is unknown.
Eigen::Vector2d image_centre(const std::vector<View>& views,
                             const std::vector<UsableView>& usable,
                             const CalibrationOptions& options) {
  if (options.image_width > 0 && options.image_height > 0) {
    return {0.5 * (options.image_width - 1), 0.5 * (options.image_height - 1)};
  }
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const auto& u : usable) {
    for (const auto& p : views[u.index].image_points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  return 0.5 * (lo + hi);
}

// The largest distance of a corner (or of an image corner, when the size is known) from c.
double image_radius(const std::vector<View>& views, const std::vector<UsableView>& usable,
                    const CalibrationOptions& options, const Eigen::Vector2d& c) {
  double radius = 0.0;
  if (options.image_width > 0 && options.image_height > 0) {
    radius = std::hypot(std::max(c.x(), options.image_width - 1 - c.x()),
                        std::max(c.y(), options.image_height - 1 - c.y()));
  }
  for (const auto& u : usable) {
    for (const auto& p : views[u.index].image_points) radius = std::max(radius, (p - c).norm());
  }
  return std::max(radius, 1.0);
}

InitialCamera pinhole_closed_form(const std::vector<View>& views,
                                  const CalibrationOptions& options,
                                  const std::vector<int>& coefficients,
                                  std::vector<UsableView>* usable) {
  InitialCamera init;
  const ModelInfo& info = model_info(options.model);
  const bool known_centre = options.fix_principal_point && !options.estimate_skew;
  Eigen::Matrix3d K;
  init.aspect_ratio = options.aspect_ratio;
  if (options.initial_guess) {
    K = options.initial_guess->K();
    init.aspect_ratio = K(0, 0) / K(1, 1);
  } else {
    const Eigen::Vector2d centre(0.5 * (options.image_width - 1), 0.5 * (options.image_height - 1));
    const double scale = std::max(options.image_width, options.image_height);
    std::vector<Eigen::Matrix3d> homographies;
    for (const auto& u : *usable) homographies.push_back(u.H);
    const IntrinsicsInitResult closed = intrinsics_closed_form(
        homographies, options.estimate_skew, known_centre ? &centre : nullptr, scale);
    if (!closed.ok) {
      init.status = Status::kDegenerateViews;
      init.problem = closed.problem;
      return init;
    }
    K = closed.K;
    if (options.fix_principal_point) {
      K(0, 2) = centre.x();
      K(1, 2) = centre.y();
    }
    if (options.fix_aspect_ratio) {
      const double fy = 0.5 * (K(0, 0) / init.aspect_ratio + K(1, 1));
      K(1, 1) = fy;
      K(0, 0) = init.aspect_ratio * fy;
    }
  }
  if (!options.estimate_skew) {
    K(0, 1) = options.initial_guess ? options.initial_guess->params()[kSkew] : 0.0;
  }
  for (auto& u : *usable) {
    u.T_cam_board = pose_from_homography(K, u.H, views[u.index].board_points);
  }

  ModelParams& camera = init.camera;
  camera.model = options.model;
  camera.params.setZero(info.num_params);
  camera.params.head<5>() << K(0, 0), K(1, 1), K(0, 2), K(1, 2), K(0, 1);
  visit_model(options.model, [&](auto model) {
    decltype(model)::initial_coefficients(camera.params.data());
  });
  if (options.initial_guess) camera.params = options.initial_guess->params();
  init.stages.push_back({"closed form", total_rms(camera, *usable, views)});

  // Step 4: the Brown-Conrady coefficients, linear (from the closed form; a guess is kept).
  if (!options.initial_guess && has_brown_conrady_layout(info)) {
    std::array<bool, 5> estimate{};
    for (int i : coefficients) {
      if (i >= kK1 && i <= kP2) estimate[static_cast<size_t>(i - kK1)] = true;
    }
    std::vector<DistortionInitView> dviews;
    dviews.reserve(usable->size());
    for (const auto& u : *usable) {
      dviews.push_back({&views[u.index].board_points, &views[u.index].image_points, u.T_cam_board});
    }
    Distortion d;
    if (distortion_linear(K, dviews, estimate, &d)) {
      ModelParams with_distortion = camera;
      with_distortion.params.segment<5>(kK1) << d.k1, d.k2, d.k3, d.p1, d.p2;
      // Keep it only if it helps: with poor poses the linear fit can overshoot.
      if (total_rms(with_distortion, *usable, views) <= init.stages.back().rms_px) {
        camera = with_distortion;
      }
    }
    init.stages.push_back({"distortion", total_rms(camera, *usable, views)});
  }
  init.ok = true;
  return init;
}

// The RMS of one view under `camera`, its pose from its bearings (infinity when the pose
// fails).
double view_focal_rms(const ModelParams& camera, const View& view, UsableView u) {
  if (!pose_from_bearings(camera, view, &u.T_cam_board)) {
    return std::numeric_limits<double>::infinity();
  }
  const double ssr = view_ssr(camera, u, view);
  return std::sqrt(ssr / static_cast<double>(std::max<size_t>(1, view.board_points.size())));
}

// Median over `sample` (indices into `usable`) of each view's RMS under `camera` with fy =
// focals[j] (fx = ratio fy), for every j: the (candidate, view) pairs shared out among
// threads, each pair's number independent of the others, so the same for any number.
std::vector<double> focal_scores(ModelParams camera, double ratio,
                                 const std::vector<double>& focals,
                                 const std::vector<View>& views,
                                 const std::vector<UsableView>& usable,
                                 const std::vector<size_t>& sample, int num_threads) {
  const size_t m = sample.size();
  std::vector<double> rms(focals.size() * m);
  parallel_over_views(rms.size(), num_threads, [&](int, size_t begin, size_t end) {
    ModelParams candidate = camera;
    for (size_t i = begin; i < end; ++i) {
      candidate.params[kFy] = focals[i / m];
      candidate.params[kFx] = ratio * focals[i / m];
      const UsableView& u = usable[sample[i % m]];
      rms[i] = view_focal_rms(candidate, views[u.index], u);
    }
  });
  std::vector<double> scores(focals.size());
  for (size_t j = 0; j < focals.size(); ++j) {
    const auto first = rms.begin() + static_cast<std::ptrdiff_t>(j * m);
    const auto middle = first + static_cast<std::ptrdiff_t>(m / 2);
    std::nth_element(first, middle, first + static_cast<std::ptrdiff_t>(m));
    scores[j] = *middle;
  }
  return scores;
}


InitialCamera focal_search(const std::vector<View>& views, const CalibrationOptions& options,
                           std::vector<UsableView>* usable) {
  InitialCamera init;
  const ModelInfo& info = model_info(options.model);
  ModelParams& camera = init.camera;
  camera.model = options.model;
  init.aspect_ratio = options.aspect_ratio;
  if (options.initial_guess) {
    camera.params = options.initial_guess->params();
    init.aspect_ratio = camera.params[kFx] / camera.params[kFy];
  } else {
    camera.params.setZero(info.num_params);
    visit_model(options.model, [&](auto model) {
      decltype(model)::initial_coefficients(camera.params.data());
    });
    const Eigen::Vector2d c = image_centre(views, *usable, options);
    const double radius = image_radius(views, *usable, options, c);
    camera.params[kCx] = c.x();
    camera.params[kCy] = c.y();
    const double ratio = options.fix_aspect_ratio ? options.aspect_ratio : 1.0;
    // The coarse scan on a few views, the fine one between the best coarse candidate's
    // neighbours on more: what the search costs does not grow with the number of views.
    const double coarse_step = std::pow(kMaxFocal / kMinFocal, 1.0 / (kCoarseCandidates - 1));
    std::vector<double> coarse(kCoarseCandidates);
    for (int j = 0; j < kCoarseCandidates; ++j) {
      coarse[static_cast<size_t>(j)] = radius * kMinFocal * std::pow(coarse_step, j);
    }
    const std::vector<double> coarse_scores =
        focal_scores(camera, ratio, coarse, views, *usable,
                     spread_sample(usable->size(), kCoarseScoredViews), options.num_threads);
    double best_score = std::numeric_limits<double>::infinity();
    double best_focal = 0.0;
    for (size_t j = 0; j < coarse.size(); ++j) {
      if (coarse_scores[j] < best_score) {
        best_score = coarse_scores[j];
        best_focal = coarse[j];
      }
    }
    if (std::isfinite(best_score)) {
      // The best coarse candidate and fine ones between its neighbours, on more views.
      std::vector<double> fine = {best_focal};
      for (int j = 1; j <= kFineCandidates; ++j) {
        if (2 * j == kFineCandidates + 1) continue;
        const double t = 2.0 * j / (kFineCandidates + 1) - 1.0;  // in (-1, 1), 0 excluded
        fine.push_back(best_focal * std::pow(coarse_step, t));
      }
      const std::vector<double> fine_scores =
          focal_scores(camera, ratio, fine, views, *usable,
                       spread_sample(usable->size(), kScoredViews), options.num_threads);
      best_score = std::numeric_limits<double>::infinity();
      for (size_t j = 0; j < fine.size(); ++j) {
        if (fine_scores[j] < best_score) {
          best_score = fine_scores[j];
          best_focal = fine[j];
        }
      }
    }
    if (!std::isfinite(best_score)) {
      init.status = Status::kDegenerateViews;
      init.problem = std::string("no focal length fits the views under the ") + info.name +
                     " model (no view has 4 corners within 75 degrees of the optical axis "
                     "for any focal length tried)";
      return init;
    }
    camera.params[kFy] = best_focal;
    camera.params[kFx] = ratio * best_focal;
  }
  // Every view's pose on all cores; the failures listed in view order.
  std::vector<char> posed(usable->size(), 0);
  parallel_over_views(usable->size(), options.num_threads, [&](int, size_t begin, size_t end) {
    for (size_t v = begin; v < end; ++v) {
      UsableView& u = (*usable)[v];
      posed[v] = pose_from_bearings(camera, views[u.index], &u.T_cam_board) ? 1 : 0;
    }
  });
  for (size_t v = 0; v < usable->size(); ++v) {
    if (!posed[v]) {
      init.failed_views.push_back(v);
      init.view_problems.push_back(
          "too few of its corners lie within 75 degrees of the optical axis to initialise its "
          "pose");
    }
  }
  init.stages.push_back({"focal search", total_rms(camera, *usable, views)});
  init.ok = true;
  return init;
}

}  // namespace

bool pose_from_bearings(const ModelParams& camera, const View& view, SE3* T_cam_board) {
  std::vector<Eigen::Vector2d> board, normalised;
  board.reserve(view.board_points.size());
  normalised.reserve(view.board_points.size());
  visit_model(camera.model, [&](auto model) {
    using Model = decltype(model);
    Eigen::Vector3d b;
    for (size_t i = 0; i < view.image_points.size(); ++i) {
      if (!Model::unproject(camera.params.data(), view.image_points[i], &b)) continue;
      b.normalize();
      if (!(b.z() > kMaxInitAngleCos)) continue;
      board.push_back(view.board_points[i]);
      normalised.emplace_back(b.x() / b.z(), b.y() / b.z());
    }
  });
  if (board.size() < 4 || points_are_collinear(board) || points_are_collinear(normalised)) {
    return false;
  }
  // The homography from board points about the centroid of those used: pose_from_homography
  // puts the board frame's origin in front of the camera, which holds for the centroid of
  // points seen within 75 degrees of the axis but not for the board's own origin, behind
  // the image plane in a view at the edge of a field wider than 180 degrees (where the
  // mirrored pose would result).
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : board) centroid += p;
  centroid /= static_cast<double>(board.size());
  for (Eigen::Vector2d& p : board) p -= centroid;
  const HomographyResult h = estimate_homography(board, normalised, 0);
  if (!h.ok) return false;
  const SE3 T_centred = pose_from_homography(Eigen::Matrix3d::Identity(), h.H, board);
  // p_cam = R (X - c) + t = R X + (t - R c).
  const SE3 T(T_centred.quaternion(),
              T_centred.translation() -
                  T_centred.quaternion() * Eigen::Vector3d(centroid.x(), centroid.y(), 0.0));
  if (!T.matrix().allFinite()) return false;
  *T_cam_board = T;
  return true;
}

InitialCamera initialise(const std::vector<View>& views, const CalibrationOptions& options,
                         const std::vector<int>& coefficients, std::vector<UsableView>* usable) {
  return model_info(options.model).init == InitMethod::kPinholeClosedForm
             ? pinhole_closed_form(views, options, coefficients, usable)
             : focal_search(views, options, usable);
}

}  // namespace camcalib::detail
