// From images to parameters, for every wide model and pinhole-radtan: chessboard images
// rendered with known truth (support/render.h), corners found by camcalib's detector,
// calibrate(), and the result compared with the truth.
//
// Each case: a 1024 x 768 camera whose horizontal field of view is the case's (90 degrees
// for pinhole-radtan, 150 and 190 for kb4, ds and eucm), boards placed as make_wide_scene()
// places them (directions up to 15 degrees beyond the half field of view, so that the image
// corners, which see further, get boards too) at a distance giving squares of about 37 px
// near the axis; a view is used when its whole board, squares and a quarter square of
// white around them, lies in the image (2 px margin). Of 16 views, up to 5 reach within 5
// degrees of the half field of view (beyond 90 degrees at 190: behind the image plane).
//
// The detector is camcalib's with its defaults except that it uses the classic detector
// only (cv::findChessboardCorners, then cv::cornerSubPix with a half window of 11 px): 2 ms
// per image, corners 0.03 to 0.05 px RMS from the truth. On these images
// cv::findChessboardCornersSB (with CALIB_CB_ACCURACY, which the default detector, kAuto,
// tries first) took 0.7 to 1.3 s per image, its corners were 0.03 px (pinhole-radtan) to
// 0.07 px (150 degrees) and 0.14 to 0.44 px (190 degrees; 1.7 px in the worst view) RMS
// from the truth, 9 to 42 of about 860 were rejected as outliers in each fisheye case, and
// this test fails with it (cx 4.6 sigma from the truth for ds at 150 degrees, ds's
// projections 0.31 and 0.38 px off, the corner checks at 190 degrees). Views the detector
// does not find are skipped and counted (none here).
//
// Checks: the detected corners within 0.1 px RMS of the truth (0.15 px in each view);
// every estimated parameter within 4 standard deviations of the truth; and calibrate()
// started from the true camera reaches the same minimum. For ds also its projections:
// max |project_fit(ray) - project_truth(ray)| over the true rays of the detected corners
// below 0.25 px. (ds's xi, alpha and focal length were thought nearly non-identifiable at
// wide fields of view: two fits with the same RMS to 4 digits and focal lengths 150 px
// apart. Here, at 190 degrees, the fit stopped in another minimum, fx 378 px for a true
// 267, xi 0.20 for -0.15, alpha 0.70 for 0.60, RMS 0.032 px against 0.028, hundreds of
// standard deviations away but with projections within 0.16 px of the truth's, until the
// initial pose of a view whose board origin is behind the image plane was no longer
// mirrored (pipeline/initialise.cc, pose_from_bearings); now it is within 1.5 sigma at
// both fields of view, and its projections within 0.08 px.)
#include <algorithm>
#include <optional>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "camcalib/calibrate.h"
#include "camcalib/io/detect.h"
#include "support/render.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

constexpr int kWidth = 1024;
constexpr int kHeight = 768;
constexpr int kViews = 16;
constexpr int kPeripheralViews = 5;
constexpr double kDeg = M_PI / 180.0;

struct Case {
  const char* name;
  CameraModel model;
  std::vector<double> coefficients;  ///< After skew, in the model's order.
  double fov_deg;                    ///< Horizontal field of view.
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string name = info.param.name;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The case's camera: the focal length that puts the ray at half the field of view (in the
// plane v = cy) at the image's left and right edge, fy = 0.998 fx, the principal point a
// few pixels off the image centre.
Camera make_camera(const Case& c) {
  CameraParams p = CameraParams::Zero(model_info(c.model).num_params);
  p[kFx] = p[kFy] = 1.0;
  for (size_t i = 0; i < c.coefficients.size(); ++i) {
    p[kNumCommonParams + static_cast<int>(i)] = c.coefficients[i];
  }
  const double half = 0.5 * c.fov_deg * kDeg;
  Eigen::Vector2d edge;
  EXPECT_TRUE(Camera(c.model, p).project(Eigen::Vector3d(std::sin(half), 0, std::cos(half)), &edge))
      << c.name << ": the model does not see " << c.fov_deg << " degrees";
  const double f = 0.5 * (kWidth - 1) / edge.x();
  p[kFx] = f;
  p[kFy] = 0.998 * f;
  p[kCx] = 0.5 * (kWidth - 1) + 2.3;
  p[kCy] = 0.5 * (kHeight - 1) - 1.7;
  return Camera(c.model, p, kWidth, kHeight);
}

// The board's squares and `quiet` squares of white around them project, inside the image
// by `margin_px` (the outline sampled every 1/24 of a side: its image is curved).
bool fully_visible(const Camera& camera, const SE3& T, const testing::Chessboard& board,
                   double quiet, double margin_px) {
  const double x0 = -1.0 - quiet, x1 = board.cols + quiet;
  const double y0 = -1.0 - quiet, y1 = board.rows + quiet;
  const int k = 24;
  for (int i = 0; i <= k; ++i) {
    const double s = static_cast<double>(i) / k;
    const Eigen::Vector2d outline[4] = {{x0 + s * (x1 - x0), y0},
                                        {x0 + s * (x1 - x0), y1},
                                        {x0, y0 + s * (y1 - y0)},
                                        {x1, y0 + s * (y1 - y0)}};
    for (const Eigen::Vector2d& q : outline) {
      Eigen::Vector2d pixel;
      if (!camera.project(T * Eigen::Vector3d(q.x() * board.square, q.y() * board.square, 0.0),
                          &pixel) ||
          pixel.x() < margin_px || pixel.y() < margin_px ||
          pixel.x() > camera.image_width() - 1 - margin_px ||
          pixel.y() > camera.image_height() - 1 - margin_px) {
        return false;
      }
    }
  }
  return true;
}

// The largest angle from the optical axis of the board's corners.
double widest_corner(const SE3& T, const testing::Chessboard& board) {
  double widest = 0.0;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      const Eigen::Vector3d p = T * Eigen::Vector3d(c * board.square, r * board.square, 0.0);
      widest = std::max(widest, std::acos(std::clamp(p.normalized().z(), -1.0, 1.0)));
    }
  }
  return widest;
}

// kViews fully visible poses, up to kPeripheralViews of them with a corner within 5 degrees
// of the half field of view, the others in make_wide_scene's (random) order.
std::vector<SE3> choose_poses(const Camera& camera, const Case& c,
                              const testing::Chessboard& board) {
  testing::SyntheticOptions so;
  so.num_views = 4000;
  so.rows = board.rows;
  so.cols = board.cols;
  so.square = board.square;
  so.seed = 5;
  so.distance = camera.params()[kFx] / ((board.cols - 1) * 37.0);
  const double half = 0.5 * c.fov_deg * kDeg;
  const testing::SyntheticScene scene = testing::make_wide_scene(camera, so, half + 15.0 * kDeg);
  std::vector<SE3> peripheral, others;
  for (const SE3& T : scene.T_cam_board) {
    if (peripheral.size() + others.size() >= static_cast<size_t>(kViews) &&
        peripheral.size() >= static_cast<size_t>(kPeripheralViews)) {
      break;
    }
    if (!fully_visible(camera, T, board, 0.25, 2.0)) continue;
    if (widest_corner(T, board) > half - 5.0 * kDeg) {
      if (peripheral.size() < static_cast<size_t>(kPeripheralViews)) peripheral.push_back(T);
    } else {
      others.push_back(T);
    }
  }
  std::vector<SE3> poses = peripheral;
  for (const SE3& T : others) {
    if (poses.size() >= static_cast<size_t>(kViews)) break;
    poses.push_back(T);
  }
  return poses;
}

// The views of a case, detected, and calibrate()'s result.
struct Outcome {
  Camera truth;
  std::vector<View> views;
  std::vector<Eigen::Vector3d> rays;  ///< The true rays of the detected corners.
  int skipped = 0;                    ///< Views the detector did not find.
  int beyond_90 = 0;                  ///< Detected corners behind the image plane.
  double widest = 0.0;                ///< Largest angle of a detected corner, radians.
  double detection_rms = 0.0;         ///< Detected corners vs the truth, px per corner.
  double worst_view_rms = 0.0;
  CalibrationOptions options;
  CalibrationResult fit;
};

Outcome run_case(const Case& c) {
  Outcome out;
  out.truth = make_camera(c);
  const testing::Chessboard board;  // 9 x 6 inner corners
  const std::vector<SE3> poses = choose_poses(out.truth, c, board);
  EXPECT_EQ(poses.size(), static_cast<size_t>(kViews)) << "too few fully visible poses";
  const testing::ChessboardRenderer renderer(out.truth);
  DetectOptions detect_options;  // the defaults, but the classic detector only
  detect_options.detector = ChessboardDetector::kClassic;
  double ssr = 0.0;
  for (size_t v = 0; v < poses.size(); ++v) {
    const testing::RenderedView rendered =
        renderer.render(poses[v], board, static_cast<unsigned>(v + 1));
    DetectedCorners found;
    found.name = "view" + std::to_string(v);
    if (!detect_chessboard(rendered.image, cv::Size(board.cols, board.rows), &found,
                           detect_options)) {
      ++out.skipped;
      continue;
    }
    // The check of detections (detect.h) accepts every view, fisheye at 190 degrees too.
    const std::optional<std::string> why = check_detection(found);
    EXPECT_FALSE(why.has_value()) << c.name << " view " << v << ": " << *why;
    // Nothing past the board of exactly the pattern (detect.h, larger_board_pattern),
    // however bent by the lens.
    const std::optional<cv::Size> larger = larger_board_pattern(rendered.image, found);
    EXPECT_FALSE(larger.has_value()) << c.name << " view " << v << ": " << larger->width << " x " << larger->height;
    std::vector<Eigen::Vector2d> aligned;
    const double rms = testing::align_to_truth(found.pixels, rendered.corners, board.rows,
                                               board.cols, &aligned);
    ssr += rms * rms * static_cast<double>(aligned.size());
    out.worst_view_rms = std::max(out.worst_view_rms, rms);
    out.views.push_back(to_view(found, board.square));
    out.views.back().name = found.name;
    for (int r = 0; r < board.rows; ++r) {
      for (int col = 0; col < board.cols; ++col) {
        const Eigen::Vector3d p =
            poses[v] * Eigen::Vector3d(col * board.square, r * board.square, 0.0);
        out.rays.push_back(p.normalized());
        out.widest = std::max(out.widest, std::acos(std::clamp(p.normalized().z(), -1.0, 1.0)));
        if (p.z() < 0.0) ++out.beyond_90;
      }
    }
  }
  out.detection_rms = std::sqrt(ssr / static_cast<double>(std::max<size_t>(1, out.rays.size())));
  out.options.model = c.model;
  out.options.image_width = kWidth;
  out.options.image_height = kHeight;
  out.options.num_threads = 1;
  out.fit = calibrate(out.views, out.options);
  return out;
}

class RenderCalibrationTest : public ::testing::TestWithParam<Case> {};

TEST_P(RenderCalibrationTest, DetectedCornersCalibrateToTheTruth) {
  const Case& c = GetParam();
  const auto start = std::chrono::steady_clock::now();
  const Outcome out = run_case(c);
  const Camera& truth = out.truth;
  const CalibrationResult& fit = out.fit;
  EXPECT_LE(out.skipped, 4) << "views the detector did not find";
  EXPECT_LT(out.detection_rms, 0.1) << "detected corners vs the truth, px RMS";
  EXPECT_LT(out.worst_view_rms, 0.15) << "detected corners vs the truth, worst view";
  if (c.fov_deg > 180.0) {
    EXPECT_GT(out.beyond_90, 0) << "no corner behind the image plane";
  }
  ASSERT_TRUE(fit.ok()) << fit.message;

  double projection_error = 0.0;  // max over the rays, px
  for (const Eigen::Vector3d& ray : out.rays) {
    Eigen::Vector2d a, b;
    ASSERT_TRUE(truth.project(ray, &a));
    ASSERT_TRUE(fit.camera.project(ray, &b)) << "the fit does not see a ray the truth sees";
    projection_error = std::max(projection_error, (a - b).norm());
  }
  std::string sigmas;
  for (int i = 0; i < truth.num_params(); ++i) {
    if (!fit.estimated[static_cast<size_t>(i)]) continue;
    char item[64];
    std::snprintf(item, sizeof item, " %s %+.2f", truth.param_name(i),
                  (fit.camera.params()[i] - truth.params()[i]) / fit.std_dev[i]);
    sigmas += item;
  }
  std::printf("%s: %zu of %d views (%d skipped), corners to %.1f deg (%d beyond 90), "
              "detected %.3f px RMS from the truth (worst view %.3f), fit RMS %.3f px, %d "
              "outliers; fit - truth in sigmas:%s; projections differ by up to %.3f px; "
              "%.1f s\n",
              c.name, out.views.size(), kViews, out.skipped, out.widest / kDeg, out.beyond_90,
              out.detection_rms, out.worst_view_rms, fit.rms_px, fit.num_outliers,
              sigmas.c_str(), projection_error, seconds_since(start));

  if (c.model == CameraModel::kDoubleSphere) {
    // The projections too (see the file comment). Measured: 0.03 px at 150 degrees, 0.08 px
    // at 190; the other models' fits differ from their truths by up to 0.05 to 0.09 px
    // (fisheye) and 0.21 px (pinhole-radtan, at the image corners).
    EXPECT_LT(projection_error, 0.25);
  }
  for (int i = 0; i < truth.num_params(); ++i) {
    const double d = std::abs(fit.camera.params()[i] - truth.params()[i]);
    if (!fit.estimated[static_cast<size_t>(i)]) {
      EXPECT_EQ(d, 0.0) << truth.param_name(i);
      continue;
    }
    EXPECT_LE(d, 4.0 * fit.std_dev[i])
        << truth.param_name(i) << ": fit " << fit.camera.params()[i] << ", truth "
        << truth.params()[i] << ", " << d / fit.std_dev[i] << " sigma";
  }
}

// The first camera (focal search, or the closed form for pinhole-radtan) leads to the
// minimum that starting from the true camera reaches: the same RMS and parameters.
class StartFromTruthTest : public RenderCalibrationTest {};

TEST_P(StartFromTruthTest, ReachesTheSameMinimum) {
  const Outcome out = run_case(GetParam());
  ASSERT_TRUE(out.fit.ok()) << out.fit.message;
  CalibrationOptions options = out.options;
  options.initial_guess = out.truth;
  const CalibrationResult from_truth = calibrate(out.views, options);
  ASSERT_TRUE(from_truth.ok()) << from_truth.message;
  EXPECT_NEAR(from_truth.rms_px, out.fit.rms_px, 1e-9 * out.fit.rms_px);
  for (int i = 0; i < out.truth.num_params(); ++i) {
    EXPECT_NEAR(from_truth.camera.params()[i], out.fit.camera.params()[i],
                1e-3 * out.fit.std_dev[i])
        << out.truth.param_name(i);
  }
}

const Case kPinholeRadtan90{"pinhole-radtan 90", CameraModel::kPinholeRadtan,
                            {-0.25, 0.08, -0.01, 0.0008, -0.0005}, 90.0};
const Case kKb4_150{"kb4 150", CameraModel::kKb4, {0.012, -0.004, 0.0015, -0.0002}, 150.0};
const Case kKb4_190{"kb4 190", CameraModel::kKb4, {0.012, -0.004, 0.0015, -0.0002}, 190.0};
const Case kDs150{"ds 150", CameraModel::kDoubleSphere, {-0.15, 0.6}, 150.0};
const Case kDs190{"ds 190", CameraModel::kDoubleSphere, {-0.15, 0.6}, 190.0};
const Case kEucm150{"eucm 150", CameraModel::kEucm, {0.6, 1.1}, 150.0};
const Case kEucm190{"eucm 190", CameraModel::kEucm, {0.6, 1.1}, 190.0};

INSTANTIATE_TEST_SUITE_P(Models, RenderCalibrationTest,
                         ::testing::Values(kPinholeRadtan90, kKb4_150, kKb4_190, kDs150, kDs190,
                                           kEucm150, kEucm190),
                         case_name);

// Before pose_from_bearings centred the board points, ds at 190 degrees refused to start
// from the truth ("cannot start the refinement: with the initial guess, some board points
// lie behind the camera or outside the ds model's valid region"): in view 0 the board's
// origin is 91 degrees from the axis, and the pose with the origin in front is the mirror
// image, which put corners 165 degrees from the axis, beyond the true camera's valid
// region (125 degrees).
INSTANTIATE_TEST_SUITE_P(Models, StartFromTruthTest,
                         ::testing::Values(kPinholeRadtan90, kKb4_150, kKb4_190, kDs150, kDs190,
                                           kEucm150, kEucm190),
                         case_name);
}  // namespace
}  // namespace camcalib
