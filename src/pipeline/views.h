// What the stages of calibrate() share: the views that passed the checks, their residuals
// under a camera, and the loop that shares views out among threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"
#include "camcalib/camera.h"
#include "camcalib/se3.h"

namespace camcalib::detail {

/// A view that passed the checks, with its homography and current pose.
struct UsableView {
  int index = 0;  ///< Into the input views.
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  SE3 T_cam_board;
  std::vector<char> inlier;  ///< Per point of the view; all 1 until outliers are rejected.
};

/// The camera being estimated: its model and current parameters.
struct ModelParams {
  CameraModel model = CameraModel::kPinholeRadtan;
  CameraParams params;
};

/// Sum of squared reprojection errors over the inliers of one view (infinity if a point
/// leaves the model's valid region); `residuals`, if given, receives every point's
/// observed-minus-projected residual.
double view_ssr(const ModelParams& camera, const UsableView& usable, const View& view,
                std::vector<Eigen::Vector2d>* residuals = nullptr);
/// The same for a view at pose `T_cam_board` with the inlier flags `inlier`.
double view_ssr(const ModelParams& camera, const SE3& T_cam_board, const std::vector<char>& inlier,
                const View& view, std::vector<Eigen::Vector2d>* residuals = nullptr);
/// RMS per point over the inliers of every usable view.
double total_rms(const ModelParams& camera, const std::vector<UsableView>& usable,
                 const std::vector<View>& views);
/// Robust per-axis noise from the median residual norm of the inliers (reorders `*norms`;
/// 0 for none): for isotropic Gaussian noise |r| is Rayleigh-distributed with median
/// sigma sqrt(2 ln 2).
double robust_sigma_of_norms(std::vector<double>* norms);
/// "view NAME" or "view 3".
std::string view_label(const View& view, size_t index);

/// m = min(n, count) indices of [0, n), increasing and spread over the whole range:
/// floor(i n / m) for i < m (all of them when n <= count).
std::vector<size_t> spread_sample(size_t n, size_t count);

/// Views are shared out among threads in chunks of this many, fixed whatever the number of
/// threads: sums kept per chunk and added in chunk order give the same bits with any
/// number of threads.
constexpr size_t kViewsPerChunk = 32;

/// Runs body(chunk, begin, end) for every chunk [begin, end) of [0, num_views), on up to
/// `num_threads` threads (0: all cores). If a thread cannot be started the remaining
/// chunks run on the threads that could (never throws for that reason).
template <typename Body>
void parallel_over_views(size_t num_views, int num_threads, const Body& body) {
  const int num_chunks = static_cast<int>((num_views + kViewsPerChunk - 1) / kViewsPerChunk);
  const auto run = [&](int c) {
    const size_t begin = static_cast<size_t>(c) * kViewsPerChunk;
    body(c, begin, std::min(num_views, begin + kViewsPerChunk));
  };
  int threads = num_threads > 0
                    ? num_threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, num_chunks);
  if (threads <= 1) {
    for (int c = 0; c < num_chunks; ++c) run(c);
    return;
  }
  std::atomic<int> next{0};
  const auto worker = [&] {
    for (int c = next.fetch_add(1); c < num_chunks; c = next.fetch_add(1)) run(c);
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;  // Fewer threads: the same chunks, the same sums.
    }
  }
  worker();
  for (std::thread& t : pool) t.join();
}

}  // namespace camcalib::detail
