// calib_bench: times camcalib::calibrate (initialisation, refinement, standard
// deviations, residuals) and cv::calibrateCamera on identical synthetic observations of an
// 8x11 board, and prints one Markdown table (bench/README.md).
//
// Every measurement runs in its own forked child: the child makes the scene (same seed,
// so the same observations for both libraries), calibrates, and sends its numbers back
// through a pipe; the parent reads the child's peak resident memory from wait4(), so
// that one size's memory does not pollute the next one's.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "camcalib/rig.h"
#include "support/synthetic.h"
#include "support/synthetic_rig.h"

namespace {

using Clock = std::chrono::steady_clock;

struct BenchOptions {
  std::vector<int> sizes = {20, 100, 300, 1000, 3000, 10000};
  int max_opencv_views = 300;
  bool opencv_default = true;  // Also run OpenCV with its default TermCriteria.
  int threads = 0;             // camcalib's num_threads; 0 = all hardware threads.
  int repeat = 3;              // Best of; OpenCV repeats only below 100 views.
  unsigned seed = 6;
  double noise_px = 0.3;
  bool fork_children = true;
  std::string write_corners_dir;  // Write grid corner files instead of timing.
  int write_corners_views = 150;
  camcalib::CameraModel model = camcalib::CameraModel::kPinholeRadtan;
  bool rig = false;  // --rig: calibrate_rig() on 4 cameras against calibrate() on as many views.
  double fov_deg = 0.0;  // --fov: a wide model's camera of this diagonal field of view.
};

// The scene's camera: the default pinhole-radtan one, or for another model a camera of
// that model with the same focal length, principal point and image (about 65 degrees
// across), typical coefficients.
camcalib::Camera scene_camera(camcalib::CameraModel model) {
  const camcalib::Camera pinhole = camcalib::testing::default_synthetic_camera();
  if (model == camcalib::CameraModel::kPinholeRadtan) return pinhole;
  const camcalib::ModelInfo& info = camcalib::model_info(model);
  camcalib::CameraParams p = camcalib::CameraParams::Zero(info.num_params);
  p.head<5>() = pinhole.params().head<5>();
  const std::vector<std::pair<const char*, double>> typical = {
      {"k1", 0.01}, {"k2", -0.004}, {"k3", 0.001}, {"k4", -0.0002}, {"p1", 0.0005},
      {"p2", -0.0004}, {"k5", 0.0}, {"k6", 0.0}, {"xi", 0.1}, {"alpha", 0.58}, {"beta", 1.05}};
  for (const auto& [name, value] : typical) {
    if (info.index_of(name) >= 0) p[info.index_of(name)] = value;
  }
  if (model == camcalib::CameraModel::kOpencv8) {  // Brown-Conrady-like, a small denominator
    p.segment<5>(camcalib::kK1) = pinhole.params().segment<5>(camcalib::kK1);
    p[info.index_of("k4")] = 0.05;
  }
  return camcalib::Camera(model, p, pinhole.image_width(), pinhole.image_height());
}

enum class Solver { kCamcalib, kOpenCvTight, kOpenCvDefault };

const char* solver_name(Solver solver) {
  switch (solver) {
    case Solver::kCamcalib: return "camcalib";
    case Solver::kOpenCvTight: return "OpenCV (tight criteria)";
    case Solver::kOpenCvDefault: return "OpenCV (default criteria)";
  }
  return "?";
}

// What a child sends back: plain old data, written to the pipe in one piece.
struct Measurement {
  bool ran = false;
  bool ok = false;
  int views = 0;          // Views make_scene produced.
  int corners = 0;
  double seconds = 0.0;   // Best of the repeats (wall time).
  double cpu_seconds = 0.0;  // CPU time (all threads, user + system) of that best run.
  double scene_seconds = 0.0;
  double rms_px = 0.0;
  int iterations = 0;
  int outliers = 0;       // Points camcalib rejected as outliers.
  double params[9] = {};  // fx fy cx cy k1 k2 k3 p1 p2.
  long peak_rss_kb = 0;   // Filled in by the parent.
  char message[240] = {};
};

// CPU time of this process so far, all threads, user + system.
double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Float-rounded observations: OpenCV takes float points, so both get the same values.
std::vector<camcalib::View> make_views(const BenchOptions& options, int num_views) {
  camcalib::testing::SyntheticOptions so;
  so.num_views = num_views;
  so.rows = 8;
  so.cols = 11;
  so.noise_px = options.noise_px;
  so.seed = options.seed;
  camcalib::testing::SyntheticScene scene;
  if (options.fov_deg > 0.0) {
    // Boards spread over the field of view, about one board width away.
    const camcalib::Camera camera = camcalib::testing::wide_camera(options.model, options.fov_deg);
    so.distance = 1.2;
    scene = camcalib::testing::make_wide_scene(
        camera, so, 0.95 * std::min(0.5 * options.fov_deg * M_PI / 180.0, camera.max_angle()));
  } else {
    scene = camcalib::testing::make_scene(scene_camera(options.model), so);
  }
  std::vector<camcalib::View> views = std::move(scene.views);
  for (auto& view : views) {
    for (auto& p : view.board_points) p = p.cast<float>().cast<double>();
    for (auto& p : view.image_points) p = p.cast<float>().cast<double>();
  }
  return views;
}

void set_message(Measurement* m, const std::string& text) {
  std::snprintf(m->message, sizeof(m->message), "%s", text.c_str());
}

Measurement run_camcalib(const BenchOptions& options, const std::vector<camcalib::View>& views) {
  Measurement m;
  camcalib::CalibrationOptions co;
  co.model = options.model;
  co.image_width = 1280;
  co.image_height = 960;
  co.num_threads = options.threads;
  m.seconds = std::numeric_limits<double>::infinity();
  for (int r = 0; r < std::max(1, options.repeat); ++r) {
    const double cpu_start = process_cpu_seconds();
    const auto start = Clock::now();
    const camcalib::CalibrationResult result = camcalib::calibrate(views, co);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (seconds < m.seconds) {
      m.seconds = seconds;
      m.cpu_seconds = process_cpu_seconds() - cpu_start;
    }
    m.ok = result.ok();
    m.rms_px = result.rms_px;
    m.iterations = result.iterations;
    m.outliers = result.num_outliers;
    const camcalib::CameraParams& p = result.camera.params();
    const int index[9] = {camcalib::kFx, camcalib::kFy, camcalib::kCx, camcalib::kCy,
                          camcalib::kK1, camcalib::kK2, camcalib::kK3, camcalib::kP1,
                          camcalib::kP2};
    if (p.size() >= camcalib::kP2 + 1) {
      for (int i = 0; i < 9; ++i) m.params[i] = p[index[i]];
    }
    if (!m.ok) {
      set_message(&m, result.message);
      break;
    }
  }
  return m;
}

Measurement run_opencv(const BenchOptions& options, const std::vector<camcalib::View>& views,
                       bool tight) {
  Measurement m;
  std::vector<std::vector<cv::Point3f>> object(views.size());
  std::vector<std::vector<cv::Point2f>> image(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t k = 0; k < views[v].board_points.size(); ++k) {
      object[v].emplace_back(static_cast<float>(views[v].board_points[k].x()),
                             static_cast<float>(views[v].board_points[k].y()), 0.0f);
      image[v].emplace_back(static_cast<float>(views[v].image_points[k].x()),
                            static_cast<float>(views[v].image_points[k].y()));
    }
  }
  // Default flags (0). The default criteria are calibrateCamera's own
  // (COUNT + EPS, 30, DBL_EPSILON); the tight ones let LM run to convergence.
  const cv::TermCriteria criteria =
      tight ? cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1000, DBL_EPSILON)
            : cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, DBL_EPSILON);
  const int repeat = views.size() < 100 ? std::max(1, options.repeat) : 1;
  m.seconds = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeat; ++r) {
    cv::Mat K, dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const double cpu_start = process_cpu_seconds();
    const auto start = Clock::now();
    try {
      m.rms_px = cv::calibrateCamera(object, image, cv::Size(1280, 960), K, dist, rvecs, tvecs,
                                     0, criteria);
    } catch (const cv::Exception& e) {
      set_message(&m, e.what());
      return m;
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (seconds < m.seconds) {
      m.seconds = seconds;
      m.cpu_seconds = process_cpu_seconds() - cpu_start;
    }
    const double p[9] = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                         K.at<double>(1, 2), dist.at<double>(0), dist.at<double>(1),
                         dist.at<double>(4), dist.at<double>(2), dist.at<double>(3)};
    std::copy(p, p + 9, m.params);
    m.ok = std::isfinite(m.rms_px);
  }
  return m;
}

Measurement measure_here(const BenchOptions& options, int num_views, Solver solver) {
  const auto scene_start = Clock::now();
  const std::vector<camcalib::View> views = make_views(options, num_views);
  const double scene_seconds =
      std::chrono::duration<double>(Clock::now() - scene_start).count();
  Measurement m = solver == Solver::kCamcalib
                      ? run_camcalib(options, views)
                      : run_opencv(options, views, solver == Solver::kOpenCvTight);
  m.ran = true;
  m.scene_seconds = scene_seconds;
  m.views = static_cast<int>(views.size());
  for (const auto& view : views) m.corners += static_cast<int>(view.board_points.size());
  return m;
}

// Runs one measurement in a forked child and returns it with the child's peak RSS.
Measurement measure(const BenchOptions& options, int num_views, Solver solver) {
  if (!options.fork_children) {
    Measurement m = measure_here(options, num_views, solver);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    m.peak_rss_kb = usage.ru_maxrss;  // Of the whole process so far.
    return m;
  }
  int fds[2];
  if (pipe(fds) != 0) {
    std::perror("pipe");
    std::exit(1);
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(1);
  }
  if (pid == 0) {
    close(fds[0]);
    const Measurement m = measure_here(options, num_views, solver);
    const char* bytes = reinterpret_cast<const char*>(&m);
    size_t written = 0;
    while (written < sizeof(m)) {
      const ssize_t n = write(fds[1], bytes + written, sizeof(m) - written);
      if (n <= 0) _exit(2);
      written += static_cast<size_t>(n);
    }
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  Measurement m;
  char* bytes = reinterpret_cast<char*>(&m);
  size_t received = 0;
  while (received < sizeof(m)) {
    const ssize_t n = read(fds[0], bytes + received, sizeof(m) - received);
    if (n <= 0) break;
    received += static_cast<size_t>(n);
  }
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  if (received != sizeof(m) || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    m = Measurement{};
    m.ran = true;
    set_message(&m, "the child process failed (status " + std::to_string(status) + ")");
  }
  m.peak_rss_kb = usage.ru_maxrss;  // Linux: kilobytes.
  return m;
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

std::string seconds_text(double s) {
  if (s < 0.01) return fixed(s * 1000.0, 2) + " ms";
  if (s < 1.0) return fixed(s * 1000.0, 0) + " ms";
  if (s < 100.0) return fixed(s, 2) + " s";
  return fixed(s, 0) + " s";
}

std::string mb_text(long kb) { return fixed(static_cast<double>(kb) / 1024.0, 0); }

std::string sci(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.1e", value);
  return buffer;
}

double max_relative_difference(const Measurement& a, const Measurement& b) {
  double worst = 0.0;
  for (int i = 0; i < 9; ++i) {
    const double scale = std::max(std::abs(b.params[i]), 1e-12);
    worst = std::max(worst, std::abs(a.params[i] - b.params[i]) / scale);
  }
  return worst;
}

// Writes the views as grid-format corner files (docs/formats.md: "rows,cols", then
// "row,col,u,v"), 4 decimals as a detector would write them, for timing calib_app.
int write_corner_files(const BenchOptions& options) {
  const std::vector<camcalib::View> views = make_views(options, options.write_corners_views);
  for (size_t v = 0; v < views.size(); ++v) {
    char path[4096];
    std::snprintf(path, sizeof(path), "%s/view%05zu.txt", options.write_corners_dir.c_str(), v);
    std::FILE* out = std::fopen(path, "w");
    if (out == nullptr) {
      std::fprintf(stderr, "calib_bench: cannot write %s\n", path);
      return 1;
    }
    std::fprintf(out, "8,11\n");
    for (size_t k = 0; k < views[v].board_points.size(); ++k) {
      // Board points are (col, row) in squares (square = 1).
      std::fprintf(out, "%d,%d,%.4f,%.4f\n", static_cast<int>(views[v].board_points[k].y()),
                   static_cast<int>(views[v].board_points[k].x()), views[v].image_points[k].x(),
                   views[v].image_points[k].y());
    }
    std::fclose(out);
  }
  std::fprintf(stderr, "wrote %zu corner files to %s\n", views.size(),
               options.write_corners_dir.c_str());
  return 0;
}

std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> sizes;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    const int n = std::atoi(item.c_str());
    if (n < 3) {
      std::fprintf(stderr, "calib_bench: bad size '%s' (need at least 3 views)\n", item.c_str());
      std::exit(2);
    }
    sizes.push_back(n);
  }
  return sizes;
}

void usage() {
  std::printf(
      "Usage: calib_bench [options]\n"
      "  --sizes LIST             view counts, default 20,100,300,1000,3000,10000\n"
      "  --max-opencv-views N     run cv::calibrateCamera only up to N views (default 300;\n"
      "                           0 = never)\n"
      "  --no-opencv-default      skip the run with OpenCV's default 30-iteration criteria\n"
      "  --quick                  sizes 20,100,1000, OpenCV up to 100 views, 1 repeat\n"
      "  --threads N              camcalib's num_threads (default 0 = all cores)\n"
      "  --model NAME             lens model of the scene and the fit (default\n"
      "                           pinhole-radtan; others: no OpenCV runs)\n"
      "  --repeat N               best of N runs (default 3; OpenCV only below 100 views)\n"
      "  --seed S                 scene seed (default 6)\n"
      "  --rig                    calibrate_rig() on 4 cameras x --sizes frames (each seen\n"
      "                           by 2-4 cameras) against calibrate() on as many views\n"
      "  --noise PX               pixel noise sigma (default 0.3)\n"
      "  --fov DEG                for kb4, ds or eucm: a camera of that diagonal field of\n"
      "                           view (typical coefficients), boards spread across it\n"
      "  --no-fork                run in this process (for profilers); memory is cumulative\n"
      "  --write-corners DIR N    write N views as grid corner files to DIR (existing) and\n"
      "                           exit, to time calib_app --corners DIR\n");
}

}  // namespace

// --rig: 4 cameras (2 x 2, 2 board units apart, turned a little), every frame seen by 2 to
// 4 of them (observations dropped at random from the cameras that see it), against
// calibrate() on one camera with as many views: the rig solve's cost per view, and how it
// grows with the number of frames. In-process, best of `repeat`.
int run_rig_bench(const BenchOptions& options) {
  using namespace camcalib;
  std::printf("| frames | views | rig | per view | one camera, same views | ratio | rig CPU | one camera CPU "
              "| CPU ratio | rig RMS px | iterations |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  const std::vector<SE3> T_cam_ref = {SE3(), testing::yawed(-3.0, Eigen::Vector3d(2.0, 0.0, 0.0)).inverse(),
                                      testing::yawed(2.0, Eigen::Vector3d(0.0, 2.0, 0.0)).inverse(),
                                      testing::yawed(-1.0, Eigen::Vector3d(2.0, 2.0, 0.2)).inverse()};
  const std::vector<Camera> cameras = {testing::rig_camera(0), testing::rig_camera(1), testing::rig_camera(0),
                                       testing::rig_camera(1)};
  for (const int frames : options.sizes) {
    testing::SyntheticRigOptions so;
    so.num_frames = frames;
    so.noise_px = options.noise_px;
    so.seed = options.seed;
    const testing::SyntheticRig scene = testing::make_rig(cameras, T_cam_ref, so);
    // Per frame, the cameras that see it; keep 2..4 of them.
    std::vector<std::vector<std::pair<int, int>>> seen(scene.T_ref_board.size());
    for (size_t c = 0; c < cameras.size(); ++c) {
      for (size_t k = 0; k < scene.noisy.cameras[c].frames.size(); ++k) {
        seen[static_cast<size_t>(scene.noisy.cameras[c].frames[k])].push_back({static_cast<int>(c), static_cast<int>(k)});
      }
    }
    std::mt19937_64 rng(options.seed + 1);
    RigObservations rig;
    rig.cameras.resize(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c) rig.cameras[c].name = scene.noisy.cameras[c].name;
    int views = 0;
    for (auto& list : seen) {
      if (list.size() < 2) continue;
      std::shuffle(list.begin(), list.end(), rng);
      const size_t keep = std::min(list.size(), static_cast<size_t>(2 + rng() % 3));
      const int frame = static_cast<int>(rig.frame_names.size());
      rig.frame_names.push_back("frame" + std::to_string(frame));
      for (size_t i = 0; i < keep; ++i) {
        const auto [c, k] = list[i];
        rig.cameras[static_cast<size_t>(c)].frames.push_back(frame);
        rig.cameras[static_cast<size_t>(c)].views.push_back(scene.noisy.cameras[static_cast<size_t>(c)].views[static_cast<size_t>(k)]);
        ++views;
      }
    }
    RigOptions rig_options;
    rig_options.cameras.clear();
    for (const Camera& camera : cameras) {
      CalibrationOptions o;
      o.image_width = camera.image_width();
      o.image_height = camera.image_height();
      o.num_threads = options.threads;
      rig_options.cameras.push_back(o);
    }
    // Wall and CPU (all threads) time of the fastest run.
    double rig_seconds = std::numeric_limits<double>::infinity(), single_seconds = rig_seconds;
    double rig_cpu = 0.0, single_cpu = 0.0;
    RigResult result;
    for (int r = 0; r < std::max(1, options.repeat); ++r) {
      const auto start = Clock::now();
      const double cpu_start = process_cpu_seconds();
      result = calibrate_rig(rig, rig_options);
      const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
      if (seconds < rig_seconds) {
        rig_seconds = seconds;
        rig_cpu = process_cpu_seconds() - cpu_start;
      }
    }
    if (!result.ok()) {
      std::fprintf(stderr, "calib_bench: rig of %d frames failed: %s\n", frames, result.message.c_str());
      return 1;
    }
    testing::SyntheticOptions single;
    single.num_views = views;
    single.noise_px = options.noise_px;
    single.seed = options.seed;
    const testing::SyntheticScene one = testing::make_scene(testing::default_synthetic_camera(), single);
    CalibrationOptions o;
    o.num_threads = options.threads;
    for (int r = 0; r < std::max(1, options.repeat); ++r) {
      const auto start = Clock::now();
      const double cpu_start = process_cpu_seconds();
      const CalibrationResult c = calibrate(one.views, o);
      const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
      if (seconds < single_seconds) {
        single_seconds = seconds;
        single_cpu = process_cpu_seconds() - cpu_start;
      }
      if (!c.ok()) return 1;
    }
    std::printf("| %d | %d | %.3f s | %.3f ms | %.3f s | %.2f | %.3f s | %.3f s | %.2f | %.6f | %d |\n",
                static_cast<int>(rig.frame_names.size()), views, rig_seconds, 1e3 * rig_seconds / views,
                single_seconds, rig_seconds / single_seconds, rig_cpu, single_cpu, rig_cpu / single_cpu,
                result.rms_px, result.iterations);
    std::fflush(stdout);
  }
  std::printf("\nrig: calibrate_rig() on 4 cameras (2 pinhole-radtan 1280x960, 2 1024x768), each frame seen by 2-4 "
              "of them, 8x11 board, noise %.2f px, seed %u, %d thread(s) (0: all); one camera: calibrate() on as "
              "many views of the 1280x960 camera; best of %d.\n",
              options.noise_px, options.seed, options.threads, std::max(1, options.repeat));
  return 0;
}

int main(int argc, char** argv) {
  BenchOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "calib_bench: %s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--sizes") {
      options.sizes = parse_sizes(value());
    } else if (arg == "--max-opencv-views") {
      options.max_opencv_views = std::atoi(value().c_str());
    } else if (arg == "--no-opencv-default") {
      options.opencv_default = false;
    } else if (arg == "--quick") {
      options.sizes = {20, 100, 1000};
      options.max_opencv_views = 100;
      options.repeat = 1;
    } else if (arg == "--model") {
      const std::string name = value();
      const std::optional<camcalib::CameraModel> model = camcalib::model_from_name(name);
      if (!model) {
        std::fprintf(stderr, "calib_bench: unknown model %s (%s)\n", name.c_str(),
                     camcalib::model_names().c_str());
        return 2;
      }
      options.model = *model;
    } else if (arg == "--threads") {
      options.threads = std::atoi(value().c_str());
    } else if (arg == "--repeat") {
      options.repeat = std::atoi(value().c_str());
    } else if (arg == "--seed") {
      options.seed = static_cast<unsigned>(std::strtoul(value().c_str(), nullptr, 10));
    } else if (arg == "--noise") {
      options.noise_px = std::atof(value().c_str());
    } else if (arg == "--fov") {
      options.fov_deg = std::atof(value().c_str());
    } else if (arg == "--rig") {
      options.rig = true;
    } else if (arg == "--no-fork") {
      options.fork_children = false;
    } else if (arg == "--write-corners") {
      options.write_corners_dir = value();
      options.write_corners_views = std::atoi(value().c_str());
    } else if (arg == "--help" || arg == "-h") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "calib_bench: unknown option %s\n", arg.c_str());
      usage();
      return 2;
    }
  }

  if (!options.write_corners_dir.empty()) return write_corner_files(options);
  if (options.rig) return run_rig_bench(options);
  if (options.model != camcalib::CameraModel::kPinholeRadtan) options.max_opencv_views = 0;
  if (options.fov_deg != 0.0 &&
      (camcalib::model_info(options.model).init != camcalib::InitMethod::kFocalSearch ||
       !(options.fov_deg >= 60.0 && options.fov_deg <= 200.0))) {
    std::fprintf(stderr, "calib_bench: --fov takes 60 to 200 degrees, with --model kb4, ds or eucm\n");
    return 2;
  }

  struct Row {
    int requested = 0;
    Measurement ours, tight, loose;
  };
  std::vector<Row> rows;
  bool all_ok = true;
  for (const int n : options.sizes) {
    Row row;
    row.requested = n;
    std::vector<Solver> solvers = {Solver::kCamcalib};
    if (n <= options.max_opencv_views) {
      solvers.push_back(Solver::kOpenCvTight);
      if (options.opencv_default) solvers.push_back(Solver::kOpenCvDefault);
    }
    for (const Solver solver : solvers) {
      std::fprintf(stderr, "%6d views: %s ...", n, solver_name(solver));
      const Measurement m = measure(options, n, solver);
      std::fprintf(stderr, " %s, %d iterations, RMS %.9f px, %ld MB peak (scene %.2f s)%s%s\n",
                   seconds_text(m.seconds).c_str(), m.iterations, m.rms_px, m.peak_rss_kb / 1024,
                   m.scene_seconds, m.ok ? "" : " FAILED: ", m.message);
      if (!m.ok) all_ok = false;
      if (m.views != n) {
        std::fprintf(stderr, "  warning: make_scene produced %d of %d views\n", m.views, n);
      }
      (solver == Solver::kCamcalib ? row.ours
                                   : solver == Solver::kOpenCvTight ? row.tight : row.loose) = m;
    }
    rows.push_back(row);
  }

  const bool any_loose = std::any_of(rows.begin(), rows.end(),
                                     [](const Row& r) { return r.loose.ran; });
  std::string header =
      "| views | corners | camcalib | camcalib CPU | per view | OpenCV | OpenCV CPU | speed-up "
      "| speed-up CPU | camcalib RMS px | OpenCV RMS px | RMS diff px | max rel. param diff "
      "| outliers |";
  std::string rule = "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|";
  if (any_loose) {
    header += " OpenCV 30 it. | RMS px 30 it. |";
    rule += "---:|---:|";
  }
  header += " camcalib peak MB | OpenCV peak MB |";
  rule += "---:|---:|";
  std::printf("\n%s\n%s\n", header.c_str(), rule.c_str());
  for (const Row& r : rows) {
    const Measurement& o = r.ours;
    const Measurement& t = r.tight;
    const bool cv = t.ran && t.ok;
    auto or_dash = [](bool have, const std::string& text) { return have ? text : "-"; };
    std::string line = "| " + std::to_string(o.views) + " | " + std::to_string(o.corners) +
                       " | " + seconds_text(o.seconds) + " | " + seconds_text(o.cpu_seconds) +
                       " | " + seconds_text(o.seconds / std::max(1, o.views)) + " | " +
                       or_dash(cv, seconds_text(t.seconds)) + " | " +
                       or_dash(cv, seconds_text(t.cpu_seconds)) + " | " +
                       or_dash(cv, fixed(t.seconds / o.seconds, 0) + "x") + " | " +
                       or_dash(cv, fixed(t.cpu_seconds / o.cpu_seconds, 0) + "x") + " | " +
                       fixed(o.rms_px, 9) + " | " + or_dash(cv, fixed(t.rms_px, 9)) + " | " +
                       or_dash(cv, sci(std::abs(o.rms_px - t.rms_px))) + " | " +
                       or_dash(cv, sci(max_relative_difference(o, t))) + " | " +
                       std::to_string(o.outliers) + " |";
    if (any_loose) {
      const bool lo = r.loose.ran && r.loose.ok;
      line += " " + or_dash(lo, seconds_text(r.loose.seconds)) + " | " +
              or_dash(lo, fixed(r.loose.rms_px, 9)) + " |";
    }
    line += " " + mb_text(o.peak_rss_kb) + " | " +
            or_dash(t.ran, mb_text(std::max(t.peak_rss_kb, r.loose.peak_rss_kb))) + " |";
    std::printf("%s\n", line.c_str());
  }
  std::printf(
      "\ncamcalib: calibrate() with model %s, default options (all its coefficients, zero"
      " skew, outlier rejection on), %s thread(s), including initialisation, refinement, standard deviations"
      " and residuals; best of %d. OpenCV %s: cv::calibrateCamera, flags 0,"
      " TermCriteria(COUNT+EPS, 1000, DBL_EPSILON); \"30 it.\": its default"
      " TermCriteria(COUNT+EPS, 30, DBL_EPSILON). CPU: user + system time of all threads."
      "%s 8x11 board, noise %.2f px, seed %u, float-rounded observations given to both. Peak MB:"
      " the child process's peak RSS (scene included). Outliers: points camcalib rejected.\n",
      camcalib::model_info(options.model).name.c_str(),
      options.threads > 0 ? std::to_string(options.threads).c_str() : "all", options.repeat,
      CV_VERSION,
      options.fov_deg > 0.0
          ? (" A " + fixed(options.fov_deg, 0) + "-degree camera (diagonal), boards across its field of view;").c_str()
          : "",
      options.noise_px, options.seed);
  return all_ok ? 0 : 1;
}
