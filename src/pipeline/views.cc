#include "pipeline/views.h"

#include <cmath>
#include <limits>

#include "camcalib/models/models.h"

namespace camcalib::detail {

double view_ssr(const ModelParams& camera, const UsableView& usable, const View& view,
                std::vector<Eigen::Vector2d>* residuals) {
  return view_ssr(camera, usable.T_cam_board, usable.inlier, view, residuals);
}

double view_ssr(const ModelParams& camera, const SE3& T_cam_board, const std::vector<char>& inlier,
                const View& view, std::vector<Eigen::Vector2d>* residuals) {
  double ssr = 0.0;
  if (residuals) residuals->resize(view.board_points.size());
  for (size_t i = 0; i < view.board_points.size(); ++i) {
    const Eigen::Vector2d& b = view.board_points[i];
    Eigen::Vector2d pixel;
    if (!project_with_model(camera.model, camera.params.data(),
                            T_cam_board * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel)) {
      // Outside the valid region: this point's residual is infinite, the others stand.
      if (residuals) (*residuals)[i].setConstant(std::numeric_limits<double>::infinity());
      ssr = std::numeric_limits<double>::infinity();
      continue;
    }
    const Eigen::Vector2d r = view.image_points[i] - pixel;
    if (residuals) (*residuals)[i] = r;
    if (inlier[i]) ssr += r.squaredNorm();
  }
  return ssr;
}

double total_rms(const ModelParams& camera, const std::vector<UsableView>& usable,
                 const std::vector<View>& views) {
  double ssr = 0.0;
  int inliers = 0;
  for (const auto& u : usable) {
    ssr += view_ssr(camera, u, views[u.index]);
    inliers += static_cast<int>(std::count(u.inlier.begin(), u.inlier.end(), 1));
  }
  return std::sqrt(ssr / std::max(1, inliers));
}

double robust_sigma_of_norms(std::vector<double>* norms) {
  if (norms->empty()) return 0.0;
  auto middle = norms->begin() + static_cast<std::ptrdiff_t>(norms->size() / 2);
  std::nth_element(norms->begin(), middle, norms->end());
  return *middle / std::sqrt(2.0 * std::log(2.0));
}

std::vector<size_t> spread_sample(size_t n, size_t count) {
  std::vector<size_t> sample;
  if (count == 0) return sample;
  const size_t m = std::min(n, count);
  for (size_t i = 0; i < m; ++i) {
    sample.push_back(i * n / m);  // i < m <= n: no overflow for any set of views.
  }
  return sample;
}

std::string view_label(const View& view, size_t index) {
  return view.name.empty() ? "view " + std::to_string(index) : "view " + view.name;
}

}  // namespace camcalib::detail
