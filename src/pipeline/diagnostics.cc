#include "pipeline/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "camcalib/models/models.h"
#include "pipeline/covariance.h"
#include "pipeline/joint.h"
#include "pipeline/views.h"

namespace camcalib::detail {
namespace {

std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    out += (i == 0 ? "" : (i + 1 == items.size() ? " and " : ", ")) + items[i];
  }
  return out;
}

bool has_image(const Camera& camera) {
  return camera.image_width() > 1 && camera.image_height() > 1;
}

}  // namespace

std::vector<std::string> bound_warnings(const CalibrationResult& result) {
  std::vector<std::string> out;
  const Camera& camera = result.camera;
  const ModelInfo& info = model_info(camera.model());
  for (const ParamRange& range : info.param_ranges) {
    const int p = range.index;
    if (p < 0 || p >= camera.num_params() || static_cast<size_t>(p) >= result.estimated.size() ||
        !result.estimated[static_cast<size_t>(p)]) {
      continue;
    }
    const double value = camera.params()[p];
    // Within a thousandth of the range (of the bound's size, or of 1, for a half-open one)
    // of an end: the solver stopped there because the model cannot go further.
    const bool finite = std::isfinite(range.lower) && std::isfinite(range.upper);
    const auto margin = [&](double bound) {
      return 1e-3 * (finite ? range.upper - range.lower : std::max(1.0, std::abs(bound)));
    };
    double bound = 0.0;
    const char* side = nullptr;
    if (std::isfinite(range.lower) && value - range.lower <= margin(range.lower)) {
      bound = range.lower;
      side = "lower";
    } else if (std::isfinite(range.upper) && range.upper - value <= margin(range.upper)) {
      bound = range.upper;
      side = "upper";
    }
    if (side == nullptr) continue;
    std::vector<std::string> others;
    for (const ModelInfo& m : all_models()) {
      if (m.id != camera.model()) others.push_back(m.name);
    }
    const auto end = [](double v) { return std::isfinite(v) ? fmt("%g", v) : std::string(v < 0 ? "-inf" : "inf"); };
    out.push_back("the " + info.name + " model's " + camera.param_name(p) + " = " + fmt("%.6g", value) +
                  " is at the " + side + " bound " + fmt("%g", bound) + " of its valid range [" +
                  end(range.lower) + ", " + end(range.upper) + "]: the model cannot bend further "
                  "to fit this lens, so the fit (and any outliers it rejects) reflects the model, "
                  "not the data, and the standard deviations (a linearisation about a minimum "
                  "inside the range) do not hold; try another lens model (" + join(others) + ")");
  }
  return out;
}

std::string outlier_warning(const std::vector<View>& views, const CalibrationResult& result,
                            bool model_at_bound) {
  int rejected = 0, total = 0;
  std::vector<std::pair<int, size_t>> per_view;  // (outliers, view index)
  std::vector<double> all_radius, rejected_radius;
  const Camera& camera = result.camera;
  const Eigen::Vector2d centre(camera.params()[kCx], camera.params()[kCy]);
  for (size_t v = 0; v < result.views.size() && v < views.size(); ++v) {
    const ViewResult& vr = result.views[v];
    if (!vr.used && vr.num_outliers == 0) continue;  // skipped before the fit
    total += vr.num_points;
    rejected += vr.num_outliers;
    if (vr.num_outliers > 0) per_view.emplace_back(vr.num_outliers, v);
    for (const Eigen::Vector2d& p : views[v].image_points) all_radius.push_back((p - centre).norm());
    for (const int k : vr.outlier_indices) {
      if (k >= 0 && static_cast<size_t>(k) < views[v].image_points.size()) {
        rejected_radius.push_back((views[v].image_points[k] - centre).norm());
      }
    }
  }
  if (rejected == 0 || total == 0) return {};
  const double fraction = static_cast<double>(rejected) / total;
  // At large radius: the outer fifth of the corners' radii holds most of the outliers.
  std::vector<double> sorted = all_radius;
  std::sort(sorted.begin(), sorted.end());
  const double outer = sorted[static_cast<size_t>(0.8 * static_cast<double>(sorted.size() - 1))];
  const double outer_share =
      rejected_radius.empty()
          ? 0.0
          : static_cast<double>(std::count_if(rejected_radius.begin(), rejected_radius.end(),
                                              [&](double r) { return r > outer; })) /
                static_cast<double>(rejected_radius.size());
  // In a few views: the fewest views that hold 80% of the outliers are a fifth of the
  // views or fewer.
  std::sort(per_view.begin(), per_view.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  int views_with_data = 0;
  for (const ViewResult& vr : result.views) views_with_data += (vr.used || vr.num_outliers > 0) ? 1 : 0;
  size_t few = 0;
  for (int held = 0; few < per_view.size() && held < 0.8 * rejected; ++few) held += per_view[few].first;
  const bool radial = rejected >= 5 && outer_share >= 0.6;
  const bool concentrated = rejected >= 5 && views_with_data >= 5 &&
                            static_cast<double>(few) <= 0.2 * views_with_data;
  if (fraction <= 0.02 && !radial && !concentrated) return {};
  std::string line = std::to_string(rejected) + " of " + std::to_string(total) + " corners (" +
                     fmt("%.1f", 100.0 * fraction) + "%) were rejected as outliers";
  if (radial) {
    line += ", " + fmt("%.0f", 100.0 * outer_share) +
            "% of them in the outer fifth of the image radius: the lens model does not fit the "
            "lens there; try a wide-angle model (kb4, ds, eucm) or more distortion coefficients";
  }
  if (concentrated || (!radial && fraction > 0.02)) {
    std::vector<std::string> names;
    for (size_t i = 0; i < std::min<size_t>(std::max<size_t>(few, 1), 8); ++i) {
      const size_t v = per_view[i].second;
      names.push_back(view_label(views[v], v) + " (" + std::to_string(per_view[i].first) + ")");
    }
    line += std::string(radial ? "; " : ", ") + "most of them in " + join(names);
    // With a parameter pinned at its bound the model misfits: that, not the detections, may
    // be what the rejection shows.
    line += model_at_bound
                ? ": a lens model parameter is at the bound of its range (see that warning), so "
                  "the model may not fit the lens there; try another model before doubting "
                  "the detections"
                : ": the detections there look wrong; check those images, try another "
                  "detector, or re-shoot those views";
  }
  return line;
}

std::string folding_warning(const Camera& camera) {
  if (!has_image(camera)) return {};
  const CameraParams& p = camera.params();
  const double w = camera.image_width() - 1.0, h = camera.image_height() - 1.0;
  constexpr int kSamples = 40;
  // The rays tried: those of a grid of pixels, and (for the pinhole models, which fold
  // where unprojection may not reach) a grid of the normalised plane 1.5 times as wide as
  // the image seen through an ideal pinhole of the same K.
  std::vector<Eigen::Vector3d> rays;
  double max_radius = 0.0;  // the normalised radius the image reaches
  for (int i = 0; i <= kSamples; ++i) {
    for (int j = 0; j <= kSamples; ++j) {
      const Eigen::Vector2d pixel(w * j / kSamples, h * i / kSamples);
      const Eigen::Vector2d xy((pixel.x() - p[kCx]) / p[kFx], (pixel.y() - p[kCy]) / p[kFy]);
      max_radius = std::max(max_radius, xy.norm());
      rays.emplace_back(1.5 * xy.x(), 1.5 * xy.y(), 1.0);
      Eigen::Vector3d b;
      if (!camera.unproject(pixel, &b)) continue;  // the valid-region warning says it
      if (b.z() > 1e-9) max_radius = std::max(max_radius, b.head<2>().norm() / b.z());
      rays.push_back(b);
    }
  }
  for (const Eigen::Vector3d& ray : rays) {
    const Eigen::Vector3d b = ray.normalized();
    Eigen::Vector2d q;
    Eigen::Matrix<double, 2, 3> J;
    if (!camera.project(b, &q, &J)) continue;
    if (q.x() < 0.0 || q.y() < 0.0 || q.x() > w || q.y() > h) continue;
    // d pixel / d (two tangent directions of the ray): a fold makes it singular or
    // flips its sign.
    Eigen::Vector3d e1 = Eigen::Vector3d(0.0, 1.0, 0.0).cross(b);
    if (e1.norm() < 1e-6) continue;
    e1.normalize();
    const Eigen::Vector3d e2 = b.cross(e1);
    Eigen::Matrix2d D;
    D.col(0) = J * e1;
    D.col(1) = J * e2;
    if (!(D.determinant() > 0.0)) {
      return std::string("the fitted distortion folds inside the image: its Jacobian is "
                         "singular or flips near pixel (") + fmt("%.0f", q.x()) + ", " +
             fmt("%.0f", q.y()) + "), so two rays meet one pixel there; estimate fewer "
             "coefficients or add views with corners near that part of the image";
    }
  }
  if (camera.model() == CameraModel::kOpencv8 && max_radius > 0.0) {
    // 1 + k4 r^2 + k5 r^4 + k6 r^6 = 0 for some r the image reaches.
    const double k4 = p[camera.param_index("k4")], k5 = p[camera.param_index("k5")],
                 k6 = p[camera.param_index("k6")];
    const double r_max = 1.05 * max_radius;
    constexpr int kSteps = 2000;
    for (int s = 0; s <= kSteps; ++s) {
      const double r2 = r_max * r_max * s / kSteps;
      if (!(1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)) > 0.0)) {
        return "the rational denominator 1 + k4 r^2 + k5 r^4 + k6 r^6 of the fitted opencv8 "
               "model reaches 0 at radius " + fmt("%.3g", std::sqrt(r2)) +
               " (normalised), inside the image: projection is undefined there; estimate "
               "fewer coefficients or use a wide-angle model";
      }
    }
  }
  return {};
}

std::vector<std::string> determination_warnings(const CalibrationResult& result,
                                                const Eigen::MatrixXd& reduced_S,
                                                const Eigen::MatrixXd& basis) {
  std::vector<std::string> out;
  const Camera& camera = result.camera;
  const int n = camera.num_params();
  if (result.covariance.rows() != n || result.std_dev.size() != n) return out;
  // How far one standard deviation moves the farthest corner of the image (or the
  // principal point plus a focal length without an image size).
  // (The corner or, outside the valid region, the farthest pixel towards the centre that
  // unprojects.)
  const Eigen::Vector2d principal(camera.params()[kCx], camera.params()[kCy]);
  Eigen::Vector2d far_pixel = principal + Eigen::Vector2d(camera.params()[kFx], 0.0);
  if (has_image(camera)) far_pixel = Eigen::Vector2d(0.0, 0.0);
  Eigen::Vector3d bearing;
  ParamJacobian J;
  Eigen::Vector2d q;
  bool have_J = false;
  int reached = 0;
  for (int t = 20; t > 0 && !have_J; --t) {
    const Eigen::Vector2d pixel = principal + (t / 20.0) * (far_pixel - principal);
    have_J = camera.unproject(pixel, &bearing) && camera.project(bearing, &q, nullptr, &J);
    reached = t;
  }
  const std::string where = !has_image(camera) ? "a pixel one focal length from the principal point"
                            : reached == 20    ? "the image corner"
                                               : "the valid pixel nearest the image corner";
  std::vector<std::string> weak;
  for (int p = 0; p < n; ++p) {
    if (!result.estimated[static_cast<size_t>(p)]) continue;
    const double value = camera.params()[p], sd = result.std_dev[p];
    if (!(sd >= 0.5 * std::abs(value))) continue;
    const double moves = have_J ? (J.col(p) * sd).norm() : 0.0;
    if (moves > 0.5) {
      weak.push_back(std::string(camera.param_name(p)) + " = " + fmt("%.3g", value) + " +- " +
                     fmt("%.2g", sd) + " (1 sigma moves " + where + " " + fmt("%.2g", moves) + " px)");
    }
  }
  if (!weak.empty()) {
    out.push_back("parameters not determined by the data: " + join(weak) +
                  "; add views that fill the image, or estimate fewer coefficients");
  }
  std::vector<std::string> pairs;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!result.estimated[static_cast<size_t>(a)] || !result.estimated[static_cast<size_t>(b)]) continue;
      const double denominator = std::sqrt(result.covariance(a, a) * result.covariance(b, b));
      if (!(denominator > 0.0)) continue;
      const double rho = result.covariance(a, b) / denominator;
      if (std::abs(rho) > 0.99) {
        pairs.push_back(std::string(camera.param_name(a)) + "/" + camera.param_name(b) + " " +
                        fmt("%.4f", rho));
      }
    }
  }
  if (!pairs.empty()) {
    out.push_back("parameters the data do not separate (correlation above 0.99): " + join(pairs) +
                  "; their values trade off against each other (the projection may still be "
                  "well determined: see the projection uncertainty)");
  }
  // A near-null direction of the Jacobi-scaled reduced system.
  const int k = static_cast<int>(reduced_S.rows());
  if (k > 1 && reduced_S.cols() == k && basis.cols() == k) {
    const JacobiScaledEigen scaled = jacobi_scaled_eigen(reduced_S);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& eigen = scaled.eigen;
    if (eigen.info() == Eigen::Success && eigen.eigenvalues()[k - 1] > 0.0) {
      const double ratio = eigen.eigenvalues()[0] / eigen.eigenvalues()[k - 1];
      if (ratio < 1e-8) {
        const Eigen::VectorXd direction = basis * eigen.eigenvectors().col(0);
        std::vector<std::string> names;
        for (int p = 0; p < n; ++p) {
          if (std::abs(direction[p]) > 0.3 * direction.cwiseAbs().maxCoeff()) names.push_back(camera.param_name(p));
        }
        out.push_back("the data barely determine a combination of " + join(names) +
                      " (condition number " + fmt("%.2g", 1.0 / ratio) +
                      " of the reduced system): tilt the board in more directions, or estimate "
                      "fewer parameters");
      }
    }
  }
  return out;
}

std::vector<std::string> coverage_warnings(const std::vector<View>& views,
                                           const CalibrationResult& result) {
  std::vector<std::string> out;
  const Camera& camera = result.camera;
  if (result.num_used_views < 6) {
    out.push_back("only " + std::to_string(result.num_used_views) +
                  " views were used: with fewer than about 10 views the camera is poorly "
                  "determined; add views from different angles and distances");
  }
  // Tilt of each board from fronto-parallel: the angle of its normal to the optical axis.
  double max_tilt = 0.0;
  for (const ViewResult& vr : result.views) {
    if (!vr.used) continue;
    const Eigen::Vector3d normal = vr.T_cam_board.rotation().col(2);
    max_tilt = std::max(max_tilt, std::acos(std::min(1.0, std::abs(normal.z()))));
  }
  const double max_tilt_deg = max_tilt * 180.0 / M_PI;
  if (result.num_used_views > 0 && max_tilt_deg < 20.0 && result.estimated[kFx]) {
    out.push_back("no board is tilted more than " + fmt("%.0f", max_tilt_deg) +
                  " degrees from facing the camera: the focal length is then poorly separated "
                  "from the distance (fx +- " + fmt("%.2g", result.std_dev[kFx]) +
                  " px); add views with the board tilted 30 to 45 degrees");
  }
  if (!has_image(camera)) return out;
  const double w = camera.image_width(), h = camera.image_height();
  bool left = false, right = false, top = false, bottom = false;
  bool corner[4] = {false, false, false, false};  // top-left, top-right, bottom-left, bottom-right
  for (size_t v = 0; v < views.size() && v < result.views.size(); ++v) {
    if (!result.views[v].used) continue;
    for (const Eigen::Vector2d& p : views[v].image_points) {
      const double x = p.x() / w, y = p.y() / h;
      left |= x < 0.1;
      right |= x > 0.9;
      top |= y < 0.1;
      bottom |= y > 0.9;
      if (y < 0.2 && x < 0.2) corner[0] = true;
      if (y < 0.2 && x > 0.8) corner[1] = true;
      if (y > 0.8 && x < 0.2) corner[2] = true;
      if (y > 0.8 && x > 0.8) corner[3] = true;
    }
  }
  std::vector<std::string> missing;
  if (!left) missing.push_back("the left border");
  if (!right) missing.push_back("the right border");
  if (!top) missing.push_back("the top border");
  if (!bottom) missing.push_back("the bottom border");
  static const char* kCorners[] = {"the top-left corner", "the top-right corner",
                                   "the bottom-left corner", "the bottom-right corner"};
  for (int c = 0; c < 4; ++c) {
    if (!corner[c]) missing.push_back(kCorners[c]);
  }
  if (!missing.empty()) {
    out.push_back("no corner was detected near " + join(missing) +
                  " of the image (within 10% of a border, 20% of a corner): the distortion is "
                  "extrapolated there; add views with the board in those parts of the image");
  }
  return out;
}

std::string linearity_warning(const std::vector<View>& views, const CalibrationResult& result,
                              const Eigen::MatrixXd& basis) {
  const Camera& camera = result.camera;
  const int n = camera.num_params();
  const int k = static_cast<int>(basis.cols());
  if (k < 1 || basis.rows() != n || result.covariance.rows() != n ||
      !(result.pixel_noise_px > 0.0)) {
    return {};
  }
  // The correlation matrix of the estimated parameters and its largest eigenvector u: the
  // 1-sigma step along it is dc = D^1/2 u sqrt(lambda) (dc^T C^-1 dc = 1).
  std::vector<int> free;
  for (int p = 0; p < n; ++p) {
    if (result.estimated[static_cast<size_t>(p)] && result.covariance(p, p) > 0.0) free.push_back(p);
  }
  const int m = static_cast<int>(free.size());
  if (m < 2) return {};
  Eigen::MatrixXd R(m, m);
  Eigen::VectorXd sd(m);
  for (int a = 0; a < m; ++a) sd[a] = std::sqrt(result.covariance(free[a], free[a]));
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) R(a, b) = result.covariance(free[a], free[b]) / (sd[a] * sd[b]);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(R);
  if (eigen.info() != Eigen::Success || !(eigen.eigenvalues()[m - 1] > 0.0)) return {};
  const Eigen::VectorXd u = eigen.eigenvectors().col(m - 1);
  CameraParams step = CameraParams::Zero(n);
  for (int a = 0; a < m; ++a) step[free[a]] = sd[a] * u[a] * std::sqrt(eigen.eigenvalues()[m - 1]);
  // The views measured on, with their final poses and inlier flags.
  std::vector<size_t> used;
  for (size_t v = 0; v < result.views.size() && v < views.size(); ++v) {
    if (result.views[v].used) used.push_back(v);
  }
  if (used.empty()) return {};
  std::vector<UsableView> sample;
  for (const size_t i : spread_sample(used.size(), kLinearityViews)) {
    const size_t v = used[i];
    UsableView u_view;
    u_view.index = static_cast<int>(v);
    u_view.T_cam_board = result.views[v].T_cam_board;
    u_view.inlier.assign(views[v].board_points.size(), 1);
    for (const int o : result.views[v].outlier_indices) {
      if (o >= 0 && static_cast<size_t>(o) < u_view.inlier.size()) u_view.inlier[static_cast<size_t>(o)] = 0;
    }
    sample.push_back(std::move(u_view));
  }
  // The free directions the covariance moves in (without a coefficient held at its
  // first-order null value: models/model.h).
  std::vector<int> columns;
  for (int c = 0; c < k; ++c) {
    bool moves = true;
    for (int p = 0; p < n; ++p) {
      if (basis(p, c) != 0.0 && !(result.covariance(p, p) > 0.0)) moves = false;
    }
    if (moves) columns.push_back(c);
  }
  if (columns.empty()) return {};
  Eigen::MatrixXd moving(n, static_cast<int>(columns.size()));
  for (size_t c = 0; c < columns.size(); ++c) moving.col(static_cast<int>(c)) = basis.col(columns[c]);
  const ModelParams at{camera.model(), camera.params()};
  const JointProblem problem_at = single_camera_problem(at, moving, views, sample);
  const JointSystem system = joint_system(problem_at, 1, true);
  if (!system.ok) return {};
  // The quadratic model on these views: ssr(+-t) = ssr0 +- t l + t^2 q, the poses following
  // the camera linearly (dp = -H_ff^-1 H_fx dc, as in the Schur complement).
  const Eigen::VectorXd step_free = moving.transpose() * step;
  const double q = step_free.dot(system.S * step_free);
  const double l = 2.0 * step_free.dot(system.b);
  if (!(q > 0.0)) return {};
  // At each side, the camera re-fitted (one Gauss-Newton step of the moved point's reduced
  // system) with its coordinate along the step held: the profile of the cost along the
  // step, which a curved valley leaves unchanged but a lopsided one does not. The sample's
  // own gradient at the minimum (nonzero: only the full sum vanishes) is taken out.
  const Eigen::VectorXd w = system.S * step_free;
  double ratio[2] = {0.0, 0.0};
  for (int side = 0; side < 2; ++side) {
    const double t = side == 0 ? 1.0 : -1.0;
    ModelParams moved{camera.model(), camera.params() + t * step};
    const bool valid = visit_model(moved.model, [&](auto model) {
      return decltype(model)::params_valid(moved.params.data());
    });
    ratio[side] = std::numeric_limits<double>::infinity();
    if (!valid) continue;
    JointProblem moved_problem = problem_at;
    joint_step(system, Eigen::VectorXd(t * step_free), false, &moved_problem);
    moved_problem.cameras[0].camera = moved;
    const JointSystem at_moved = joint_system(moved_problem, 1, false);
    if (!at_moved.ok) continue;
    const Eigen::VectorXd g = at_moved.b - system.b;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(at_moved.S);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::VectorXd S_inv_g = ldlt.solve(g), S_inv_w = ldlt.solve(w);
    const double mu = w.dot(S_inv_g) / w.dot(S_inv_w);
    const Eigen::VectorXd d = -(S_inv_g - mu * S_inv_w);
    const double refit = -(2.0 * g.dot(d) + d.dot(at_moved.S * d));
    const double rise = at_moved.ssr - system.ssr - t * l - std::max(0.0, refit);
    // A rise that is not a number (the moved point's system singular: a rig's camera
    // determined only with the others) measures nothing: no warning from it.
    if (!std::isfinite(rise)) return {};
    ratio[side] = rise / q;
  }
  const double low = std::min(ratio[0], ratio[1]), high = std::max(ratio[0], ratio[1]);
  // pinhole-radtan, kb4 and eucm on bench/mc_study's cameras: 0.99 to 1.2.
  if (low >= 1.0 / 1.5 && high <= 1.5) return {};
  std::vector<std::string> names;
  for (int a = 0; a < m; ++a) {
    if (std::abs(u[a]) > 0.3 * u.cwiseAbs().maxCoeff()) names.push_back(camera.param_name(free[a]));
  }
  // Each side in words: a multiple of the predicted rise, none at all (the cost falls: the
  // one-step re-fit found lower ground), or no bound (the model's valid region ends there).
  const auto side_words = [](double r) -> std::string {
    if (!std::isfinite(r)) return "without bound";
    if (!(r > 0.0)) return "not at all";
    return fmt("%.2g times what the linearisation predicts", r);
  };
  const std::string sides =
      low > 0.0 && std::isfinite(high)
          ? "by " + fmt("%.2g", low) + " and " + fmt("%.2g", high) +
                " times what the linearisation predicts on its two sides"
          : "on one side " + side_words(low) + " and on the other " + side_words(high);
  return "the standard deviations of " + join(names) +
         " are a linearisation that does not hold here: one standard deviation along their "
         "least determined combination raises the cost " + sides +
         " (a curved or lopsided valley of the cost), so their actual "
         "uncertainty is not the one reported and can be much larger on one side; estimate "
         "fewer coefficients for standard deviations that mean what they say";
}

void add_diagnostics(const std::vector<View>& views, const Eigen::MatrixXd& reduced_S,
                     const Eigen::MatrixXd& basis, CalibrationResult* result) {
  // A parameter at its bound first: it explains the rest (outliers, misfit).
  const std::vector<std::string> bounds = bound_warnings(*result);
  for (const std::string& line : bounds) result->warnings.push_back(line);
  if (std::string line = outlier_warning(views, *result, !bounds.empty()); !line.empty()) {
    result->warnings.push_back(std::move(line));
  }
  if (std::string line = folding_warning(result->camera); !line.empty()) {
    result->warnings.push_back(std::move(line));
  }
  for (std::string& line : determination_warnings(*result, reduced_S, basis)) {
    result->warnings.push_back(std::move(line));
  }
  // At a bound the minimum is no stationary point: the bound's warning says the standard
  // deviations do not hold, and a profile of the cost there (flat on one side, leaving the
  // valid range on the other) would only say it again in numbers that mislead.
  if (bounds.empty()) {
    if (std::string line = linearity_warning(views, *result, basis); !line.empty()) {
      result->warnings.push_back(std::move(line));
    }
  }
  for (std::string& line : coverage_warnings(views, *result)) {
    result->warnings.push_back(std::move(line));
  }
}

}  // namespace camcalib::detail
