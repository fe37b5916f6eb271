// Circle grids (camcalib/io/circles.h) on rendered images with known truth: detection
// accuracy and numbering, the check of detections, calibration from them, calib_app
// --target circles / acircles end to end and calib_app board's pictures.
//
// The scene: a 640 x 480 pinhole-radtan camera (fx 520, k1 -0.25, k2 0.08, p1 p2 small)
// and two grids drawn by draw_circle_grid() (circles of 0.2 spacings radius, as OpenCV's
// pattern generator draws them) used as the texture of tests/support/render.h: OpenCV's
// asymmetric sample grid of 4 x 11 circles and a symmetric one of 7 x 5, each in 8 poses
// tilted by up to 30 degrees and turned in its plane, at distances putting the grid's
// longer extent over about half the image height (spacings of about 26 px and circles of
// about 10 px across for the asymmetric grid, 44 px and 18 px for the symmetric one),
// Gaussian blur 0.7 px, noise 2 grey levels, 2 x 2 supersampling.
//
// The truth of a circle is the projection of its centre. The detector measures the centroid
// of the circle's image (a blob), which under perspective and distortion is not that
// projection: the test also computes the centroid of the true image of each circle (the
// disc's area in the image, by projecting a fine grid of the disc weighted by the local
// area magnification) to tell this geometric bias from the detector's own error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/calibrate.h"
#include "camcalib/io/charuco.h"  // draw_chessboard()
#include "camcalib/io/circles.h"
#include "camcalib/io/detect.h"
#include "support/io_test_util.h"
#include "support/render.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr int kWidth = 640, kHeight = 480;
constexpr int kPx = 64;            // Texels per spacing.
constexpr double kMargin = 0.5;    // The render geometry's margin, in spacings.
constexpr int kViews = 8;

CircleGrid asymmetric_grid() {
  CircleGrid g;
  g.cols = 4;
  g.rows = 11;
  g.asymmetric = true;
  return g;
}

CircleGrid symmetric_grid() {
  CircleGrid g;
  g.cols = 7;
  g.rows = 5;
  g.asymmetric = false;
  return g;
}

// The extent of the circles' centres, in spacings.
Eigen::Vector2d extent(const CircleGrid& g) {
  return {g.asymmetric ? 2.0 * (g.cols - 1) + 1.0 : g.cols - 1.0, g.rows - 1.0};
}

// The render's chessboard geometry whose texture area is the circle picture's: "inner
// corners" over the circles' extent (one per spacing), so that the texture spans one
// spacing plus kMargin beyond the outer circles' centres on every side.
testing::Chessboard render_geometry(const CircleGrid& g) {
  testing::Chessboard b;
  b.cols = static_cast<int>(extent(g).x()) + 1;
  b.rows = g.rows;
  b.square = 1.0;
  b.margin_squares = kMargin;
  return b;
}

cv::Mat texture_of(const CircleGrid& g, const testing::RenderOptions& o) {
  const cv::Mat picture = draw_circle_grid(g, kPx, static_cast<int>((1.0 + kMargin) * kPx));
  cv::Mat texture;
  picture.convertTo(texture, CV_32FC1, (o.light - o.dark) / 255.0, o.dark);
  return texture;
}

Camera truth_camera() {
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kPinholeRadtan).num_params);
  p[kFx] = 520.0;
  p[kFy] = 519.0;
  p[kCx] = 0.5 * (kWidth - 1) + 2.5;
  p[kCy] = 0.5 * (kHeight - 1) - 1.5;
  p[kNumCommonParams + 0] = -0.25;
  p[kNumCommonParams + 1] = 0.08;
  p[kNumCommonParams + 2] = 0.0005;
  p[kNumCommonParams + 3] = -0.0003;
  return Camera(CameraModel::kPinholeRadtan, p, kWidth, kHeight);
}

// The pose putting the grid's centre on the ray through `pixel` at `distance` (spacings),
// tilted about x then y, and turned by `roll_deg` in the board's plane.
SE3 pose_at(const Camera& camera, const CircleGrid& g, Eigen::Vector2d pixel, double distance,
            double tilt_x_deg, double tilt_y_deg, double roll_deg) {
  Eigen::Vector3d ray;
  EXPECT_TRUE(camera.unproject(pixel, &ray));
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(tilt_x_deg * M_PI / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(tilt_y_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(0.5 * extent(g).x(), 0.5 * extent(g).y(), 0.0);
  return SE3(R, distance * ray.normalized() / ray.normalized().z() - R * centre);
}

struct RenderedGrid {
  cv::Mat image;
  SE3 T;  // The grid's pose (board units: spacings).
  std::vector<Eigen::Vector2d> centres;    // Projections of the circles' centres, grid order.
  std::vector<Eigen::Vector2d> centroids;  // Centroids of the circles' true images.
};

// The centroid of the image of the disc of `radius` around board point `c`: the disc
// sampled on a 24 x 24 grid, each sample's projection weighted by the local area
// magnification |det d pixel / d board| (central differences).
Eigen::Vector2d image_centroid(const Camera& camera, const SE3& T, const Eigen::Vector2d& c,
                               double radius) {
  const auto project = [&](const Eigen::Vector2d& b) {
    Eigen::Vector2d pixel;
    EXPECT_TRUE(camera.project(T * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel));
    return pixel;
  };
  const int n = 24;
  const double h = 1e-4;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d d(radius * (2.0 * (j + 0.5) / n - 1.0), radius * (2.0 * (i + 0.5) / n - 1.0));
      if (d.squaredNorm() > radius * radius) continue;
      const Eigen::Vector2d b = c + d;
      const Eigen::Vector2d du = (project(b + Eigen::Vector2d(h, 0)) - project(b - Eigen::Vector2d(h, 0))) / (2 * h);
      const Eigen::Vector2d dv = (project(b + Eigen::Vector2d(0, h)) - project(b - Eigen::Vector2d(0, h))) / (2 * h);
      const double w = std::abs(du.x() * dv.y() - du.y() * dv.x());
      sum += w * project(b);
      weight += w;
    }
  }
  return sum / weight;
}

// kViews views of `g`: tilted by up to 30 degrees, some turned in the board's plane (by 90
// and 180 degrees, to test the numbering), the grid's longer extent over about 55% of the
// image height.
testing::RenderOptions render_options() {
  testing::RenderOptions o;
  o.px_per_square = kPx;
  return o;
}

// One renderer for every view (its rays are the slow part).
const testing::ChessboardRenderer& renderer() {
  static const testing::ChessboardRenderer r(truth_camera(), render_options());
  return r;
}

std::vector<RenderedGrid> render_views(const CircleGrid& g, unsigned seed) {
  const Camera camera = truth_camera();
  const cv::Mat texture = texture_of(g, render_options());
  const testing::Chessboard geometry = render_geometry(g);
  // Distance in spacings: the grid's larger extent over about 55% of the image height.
  const double distance = 520.0 * std::max(extent(g).x(), extent(g).y()) / (0.55 * kHeight);
  const double tilts[kViews][3] = {{30, 0, 0},   {-30, 0, 180}, {0, 30, 0},    {0, -30, 90},
                                   {20, 20, 45},  {-20, 20, -90}, {20, -20, 180}, {-20, -20, -30}};
  const Eigen::Vector2d offsets[kViews] = {{-60, -40}, {60, 40}, {-70, 40}, {70, -40},
                                           {0, 0},     {40, -30}, {-40, 30}, {0, 40}};
  const Eigen::Vector2d mid(0.5 * kWidth, 0.5 * kHeight);
  std::vector<RenderedGrid> views;
  for (int v = 0; v < kViews; ++v) {
    const SE3 T = pose_at(camera, g, mid + offsets[v], distance * (0.9 + 0.05 * (v % 4)),
                          tilts[v][0], tilts[v][1], tilts[v][2]);
    RenderedGrid view;
    view.image = renderer().render(T, geometry, seed + static_cast<unsigned>(v), &texture).image;
    view.T = T;
    for (int r = 0; r < g.rows; ++r) {
      for (int k = 0; k < g.cols; ++k) {
        const Eigen::Vector2d b = circle_grid_point(g, r, k);
        Eigen::Vector2d pixel;
        EXPECT_TRUE(camera.project(T * Eigen::Vector3d(b.x(), b.y(), 0.0), &pixel));
        view.centres.push_back(pixel);
        view.centroids.push_back(image_centroid(camera, T, b, g.radius));
      }
    }
    views.push_back(std::move(view));
  }
  return views;
}

const std::vector<RenderedGrid>& asymmetric_views() {
  static const std::vector<RenderedGrid> views = render_views(asymmetric_grid(), 1);
  return views;
}

const std::vector<RenderedGrid>& symmetric_views() {
  static const std::vector<RenderedGrid> views = render_views(symmetric_grid(), 101);
  return views;
}

struct Accuracy {
  double rms = 0.0;                 // Detected against the projected centres.
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();  // Their mean error vector.
  double worst = 0.0;
  double geometric_rms = 0.0;       // The true images' centroids against the projected centres.
  double geometric_worst = 0.0;
  double centroid_rms = 0.0;        // Detected against the true images' centroids.
};

void PrintTo(const Accuracy& a, std::ostream* os) {
  *os << "rms " << a.rms << " px, bias (" << a.bias.x() << ", " << a.bias.y() << ") px, max "
      << a.worst << " px; centroid - centre rms " << a.geometric_rms << " max "
      << a.geometric_worst << " px; detected - centroid rms " << a.centroid_rms << " px";
}

// Detects every view with detect_circle_grid() and check_detection(), and measures the
// centres against the truth in the truth's numbering.
Accuracy measure(const CircleGrid& g, const std::vector<RenderedGrid>& views,
                 std::vector<View>* detected_views = nullptr) {
  Accuracy a;
  double ssr = 0.0, geometric_ssr = 0.0, centroid_ssr = 0.0;
  int n = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    DetectedCorners found;
    found.name = "view" + std::to_string(v);
    EXPECT_TRUE(detect_circle_grid(views[v].image, g, &found)) << "view " << v;
    if (found.pixels.empty()) continue;
    EXPECT_TRUE(found.circles);
    EXPECT_FALSE(check_detection(found).has_value()) << *check_detection(found);
    std::vector<Eigen::Vector2d> pixels = found.pixels;
    if (g.asymmetric) {
      // An asymmetric grid of odd rows has one numbering: the truth's.
      EXPECT_TRUE(found.origin_fixed);
      EXPECT_EQ(found.board_points.size(), pixels.size());
    } else {
      // A symmetric one: the truth's, or it turned by 180 degrees (never mirrored).
      std::vector<Eigen::Vector2d> turned(pixels.rbegin(), pixels.rend());
      double d = 0.0, d_turned = 0.0;
      for (std::size_t k = 0; k < pixels.size(); ++k) {
        d = std::max(d, (pixels[k] - views[v].centres[k]).norm());
        d_turned = std::max(d_turned, (turned[k] - views[v].centres[k]).norm());
      }
      if (d_turned < d) pixels = turned;
      EXPECT_TRUE(found.board_points.empty());
    }
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const Eigen::Vector2d e = pixels[k] - views[v].centres[k];
      const Eigen::Vector2d geometric = views[v].centroids[k] - views[v].centres[k];
      ssr += e.squaredNorm();
      a.bias += e;
      a.worst = std::max(a.worst, e.norm());
      geometric_ssr += geometric.squaredNorm();
      a.geometric_worst = std::max(a.geometric_worst, geometric.norm());
      centroid_ssr += (pixels[k] - views[v].centroids[k]).squaredNorm();
      ++n;
    }
    if (detected_views != nullptr) {
      found.pixels = pixels;
      detected_views->push_back(to_view(found, 1.0));
    }
  }
  n = std::max(n, 1);
  a.rms = std::sqrt(ssr / n);
  a.bias /= n;
  a.geometric_rms = std::sqrt(geometric_ssr / n);
  a.centroid_rms = std::sqrt(centroid_ssr / n);
  return a;
}

TEST(circles, GridGeometryIsOpenCvSamples) {
  // samples/cpp/calibration.cpp: ((2 j + i % 2) s, i s) and (j s, i s).
  EXPECT_EQ(circle_grid_point(asymmetric_grid(), 0, 1), Eigen::Vector2d(2, 0));
  EXPECT_EQ(circle_grid_point(asymmetric_grid(), 3, 2), Eigen::Vector2d(5, 3));
  EXPECT_EQ(circle_grid_point(symmetric_grid(), 3, 2), Eigen::Vector2d(2, 3));
  EXPECT_STREQ(circle_grid_name(asymmetric_grid()), "acircles");
  EXPECT_STREQ(circle_grid_name(symmetric_grid()), "circles");
  CircleGrid bad = symmetric_grid();
  bad.cols = 2;
  EXPECT_THAT(*check_circle_grid(bad), HasSubstr("3 to 200 circles"));
  bad = symmetric_grid();
  bad.radius = 0.5;
  EXPECT_TRUE(check_circle_grid(bad).has_value());
  EXPECT_TRUE(draw_circle_grid(bad, 40, 40).empty());
  EXPECT_TRUE(draw_circle_grid(symmetric_grid(), 40, 5).empty());  // margin below a radius
}

// The picture is found by its own detector, each centre where the picture put it.
TEST(circles, DrawnGridsAreDetectedWhereDrawn) {
  for (const CircleGrid& g : {asymmetric_grid(), symmetric_grid()}) {
    const int px = 40, margin = 60;
    const cv::Mat picture = draw_circle_grid(g, px, margin);
    ASSERT_FALSE(picture.empty());
    EXPECT_EQ(picture.cols, static_cast<int>(extent(g).x()) * px + 2 * margin);
    EXPECT_EQ(picture.rows, (g.rows - 1) * px + 2 * margin);
    DetectedCorners found;
    ASSERT_TRUE(detect_circle_grid(picture, g, &found)) << circle_grid_name(g);
    EXPECT_FALSE(check_detection(found).has_value());
    double worst = 0.0;
    for (int r = 0; r < g.rows; ++r) {
      for (int k = 0; k < g.cols; ++k) {
        // Picture coordinates are pixel edges; OpenCV's pixel centres are half a pixel in.
        const Eigen::Vector2d expected =
            Eigen::Vector2d::Constant(margin - 0.5) + px * circle_grid_point(g, r, k);
        const Eigen::Vector2d& got = found.pixels[static_cast<std::size_t>(r * g.cols + k)];
        // A symmetric grid seen square-on may come back turned by 180 degrees.
        const Eigen::Vector2d& turned =
            found.pixels[found.pixels.size() - 1 - static_cast<std::size_t>(r * g.cols + k)];
        const Eigen::Vector2d& best =
            g.asymmetric || (got - expected).norm() < (turned - expected).norm() ? got : turned;
        worst = std::max(worst, (best - expected).norm());
      }
    }
    std::printf("%s: drawn centres found within %.4f px\n", circle_grid_name(g), worst);
    // Measured: 0.000 px (the centroid of an anti-aliased disc, exactly in the plane).
    EXPECT_LT(worst, 0.02) << circle_grid_name(g);
  }
}

// Detection against the truth on rendered views. The detector's error is mostly the
// geometric bias of a blob's centroid, which grows with the circles' size in the image and
// their tilt: measured here (the scene of the file comment) as printed below and noted at
// the tolerances, the detector itself within 0.02 px RMS of the true images' centroids.
TEST(circles, CentresAreAccurateAndTheirBiasIsTheCentroids) {
  for (const bool asymmetric : {true, false}) {
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    const Accuracy a = measure(g, asymmetric ? asymmetric_views() : symmetric_views());
    std::printf("%s: ", circle_grid_name(g));
    std::printf("detected - centre: RMS %.4f px, mean (%.4f, %.4f) px, max %.3f px; "
                "true centroid - centre: RMS %.4f px, max %.3f px; detected - true centroid: "
                "RMS %.4f px\n",
                a.rms, a.bias.x(), a.bias.y(), a.worst, a.geometric_rms, a.geometric_worst,
                a.centroid_rms);
    // Measured: acircles 0.028 px RMS (max 0.056), of which the geometric bias is 0.023 px
    // RMS (max 0.027), the detector 0.016 px RMS from the true centroids; circles (larger
    // circles in the image: spacings of about 44 px) 0.066 px RMS (max 0.10), the geometric
    // bias 0.063 px RMS (max 0.076), the detector 0.012 px from the true centroids.
    EXPECT_LT(a.rms, asymmetric ? 0.05 : 0.1) << ::testing::PrintToString(a);
    EXPECT_LT(a.worst, asymmetric ? 0.12 : 0.2) << ::testing::PrintToString(a);
    EXPECT_LT(a.centroid_rms, 0.03) << ::testing::PrintToString(a);
    // The error is the centroid's bias, not the detector's: on the larger circles it is
    // most of the error.
    if (!asymmetric) {
      EXPECT_LT(a.centroid_rms, 0.5 * a.rms) << ::testing::PrintToString(a);
    }
  }
}

// calibrate()'s options for the rendered scene: its image size, one thread.
CalibrationOptions scene_options() {
  CalibrationOptions options;
  options.image_width = kWidth;
  options.image_height = kHeight;
  options.num_threads = 1;
  return options;
}

// circle_centroid_offset() is the centroid of the disc's image: against this test's own
// integration (a 24 x 24 grid with central differences) on every rendered circle, and
// zero where symmetry says so (a disc facing a distortion-free pinhole camera, centred on
// its axis, images as a circle about the centre's projection).
TEST(circles, CentroidOffsetIsTheDiscImagesCentroid) {
  const Camera truth = truth_camera();
  double worst = 0.0, largest = 0.0;
  for (const bool asymmetric : {true, false}) {
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    const std::vector<RenderedGrid>& views = asymmetric ? asymmetric_views() : symmetric_views();
    for (const RenderedGrid& view : views) {
      for (int r = 0; r < g.rows; ++r) {
        for (int k = 0; k < g.cols; ++k) {
          const size_t i = static_cast<size_t>(r * g.cols + k);
          Eigen::Vector2d offset;
          ASSERT_TRUE(circle_centroid_offset(truth, view.T, circle_grid_point(g, r, k), g.radius, &offset));
          const Eigen::Vector2d expected = view.centroids[i] - view.centres[i];
          worst = std::max(worst, (offset - expected).norm());
          largest = std::max(largest, expected.norm());
        }
      }
    }
  }
  std::printf("offsets up to %.4f px; largest disagreement with the test's integration %.2g px\n",
              largest, worst);
  EXPECT_GT(largest, 0.05);  // The bias is there to be corrected...
  EXPECT_LT(worst, 2e-3);    // ...and both integrations agree on it (the grid's own error).
  CameraParams pinhole = truth.params();
  pinhole.tail(pinhole.size() - kNumCommonParams).setZero();
  const Camera ideal(truth.model(), pinhole, kWidth, kHeight);
  Eigen::Vector2d offset;
  ASSERT_TRUE(circle_centroid_offset(ideal, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 10)),
                                     Eigen::Vector2d::Zero(), 0.3, &offset));
  EXPECT_LT(offset.norm(), 1e-12);
  // Off the axis and tilted it is not zero; a disc that reaches behind the camera fails.
  const SE3 tilted(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY())), Eigen::Vector3d(1, 0, 5));
  ASSERT_TRUE(circle_centroid_offset(ideal, tilted, Eigen::Vector2d::Zero(), 0.3, &offset));
  EXPECT_GT(offset.norm(), 1e-3);
  const Eigen::Vector2d untouched(7.0, 7.0);
  offset = untouched;
  // Turned by 80 degrees at 0.1 from the camera: the disc's edge reaches 0.2 behind it.
  const SE3 edge_on(Eigen::Quaterniond(Eigen::AngleAxisd(80.0 * M_PI / 180.0, Eigen::Vector3d::UnitY())),
                    Eigen::Vector3d(0, 0, 0.1));
  EXPECT_FALSE(circle_centroid_offset(ideal, edge_on, Eigen::Vector2d::Zero(), 0.3, &offset));
  EXPECT_FALSE(circle_centroid_offset(ideal, tilted, Eigen::Vector2d::Zero(), -1.0, &offset));
  EXPECT_EQ(offset, untouched);
}

// With the bias taken out by calibrate_circle_grid(), the centres are as close to the
// projections of the circles' centres as the detector is to the true centroids (0.016 and
// 0.012 px RMS above), against 0.028 and 0.066 px as detected, and every parameter is
// within 3 standard deviations of the truth. (Here the camera as detected is as close: the
// smooth bias is mostly absorbed by the distortion and the poses, the sums of the squared
// errors in standard deviations 9.4 and 9.1 as detected, 9.2 and 11 corrected, all as
// noise of 9 parameters would give.)
TEST(circles, CorrectedCentresAreTheCircleCentres) {
  const Camera truth = truth_camera();
  for (const bool asymmetric : {true, false}) {
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    const std::vector<RenderedGrid>& rendered = asymmetric ? asymmetric_views() : symmetric_views();
    std::vector<View> views;
    const Accuracy detected = measure(g, rendered, &views);
    ASSERT_EQ(views.size(), static_cast<std::size_t>(kViews));
    const CalibrationOptions options = scene_options();
    const CalibrationResult plain = calibrate(views, options);
    const CircleCalibration corrected = calibrate_circle_grid(views, options, g.radius);
    ASSERT_TRUE(plain.ok() && corrected.result.ok()) << corrected.result.message;
    EXPECT_EQ(corrected.rounds, 2);
    double ssr = 0.0;
    int n = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      for (size_t k = 0; k < views[v].image_points.size(); ++k) {
        ssr += (corrected.views[v].image_points[k] - rendered[v].centres[k]).squaredNorm();
        ++n;
      }
    }
    const double rms = std::sqrt(ssr / n);
    double plain_chi2 = 0.0, corrected_chi2 = 0.0;
    const CalibrationResult& fit = corrected.result;
    for (int i = 0; i < fit.camera.params().size(); ++i) {
      if (!(fit.std_dev[i] > 0.0)) continue;
      const double e = (fit.camera.params()[i] - truth.params()[i]) / fit.std_dev[i];
      const double e_plain = (plain.camera.params()[i] - truth.params()[i]) / plain.std_dev[i];
      corrected_chi2 += e * e;
      plain_chi2 += e_plain * e_plain;
      EXPECT_LE(std::abs(e), 3.0) << circle_grid_name(g) << " parameter " << i;
    }
    std::printf("%s: corrected - centre RMS %.4f px (detected %.4f, detector alone %.4f); "
                "offsets RMS %.4f max %.4f px; sum of squared errors in sigmas %.2f (as "
                "detected %.2f)\n",
                circle_grid_name(g), rms, detected.rms, detected.centroid_rms,
                corrected.rms_offset_px, corrected.max_offset_px, corrected_chi2, plain_chi2);
    EXPECT_LT(rms, detected.centroid_rms * 1.25) << circle_grid_name(g);
    EXPECT_LT(rms, 0.7 * detected.rms) << circle_grid_name(g);
  }
}

// From the detected centres to the camera: every estimated parameter within 4 standard
// deviations of the truth, for each grid alone.
TEST(circles, CalibrationFromDetectedCentresMatchesTheTruth) {
  const Camera truth = truth_camera();
  for (const bool asymmetric : {true, false}) {
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    std::vector<View> views;
    measure(g, asymmetric ? asymmetric_views() : symmetric_views(), &views);
    ASSERT_EQ(views.size(), static_cast<std::size_t>(kViews));
    const CalibrationOptions options = scene_options();
    const CalibrationResult fit = calibrate(views, options);
    ASSERT_TRUE(fit.ok()) << fit.message;
    std::string sigmas;
    for (int i = 0; i < fit.camera.params().size(); ++i) {
      if (!(fit.std_dev[i] > 0.0)) continue;
      char item[64];
      std::snprintf(item, sizeof item, " %.2f", (fit.camera.params()[i] - truth.params()[i]) / fit.std_dev[i]);
      sigmas += item;
    }
    std::printf("%s: RMS %.4f px; fit - truth in sigmas (fx fy cx cy k1 k2 p1 p2 k3):%s\n",
                circle_grid_name(g), fit.rms_px, sigmas.c_str());
    for (int i = 0; i < fit.camera.params().size(); ++i) {
      if (!(fit.std_dev[i] > 0.0)) continue;
      EXPECT_LE(std::abs(fit.camera.params()[i] - truth.params()[i]), 4.0 * fit.std_dev[i])
          << circle_grid_name(g) << " parameter " << i << ": " << fit.camera.params()[i]
          << " against " << truth.params()[i];
    }
  }
}

// The views of `views` as PNGs in `dir`, named prefix0.png, prefix1.png, ...
void write_images(const std::vector<RenderedGrid>& views, const std::string& dir,
                  const std::string& prefix) {
  for (std::size_t v = 0; v < views.size(); ++v) {
    ASSERT_TRUE(cv::imwrite(dir + "/" + prefix + std::to_string(v) + ".png", views[v].image));
  }
}

nlohmann::json without_run_details(nlohmann::json j) {
  j["solver"].erase("seconds");
  for (nlohmann::json& v : j["views"]) v.erase("name");
  return j;
}

// calib_app --target acircles / circles: detection, corner files (the point format for
// the asymmetric grid, the grid format for the symmetric one) and the same calibration
// from them.
TEST(circles, CalibAppCalibratesAndItsCornerFilesReadBack) {
  for (const bool asymmetric : {true, false}) {
    testing::TempDir tmp;
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    const std::string target = circle_grid_name(g);
    const std::string pattern = std::to_string(g.cols) + "x" + std::to_string(g.rows);
    const std::string images = tmp.subdir("images");
    write_images(asymmetric ? asymmetric_views() : symmetric_views(), images, "view");
    const std::string saved = tmp.file("saved");
    testing::RunResult run = testing::run_program(
        CALIB_APP_PATH,
        {"--images", images, "--target", target, "--pattern", pattern, "--square", "0.02",
         "--threads", "1", "--save-corners", saved, "--output", tmp.file("a.json")},
        tmp.path().string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr(std::string("Detection: ") +
                                   (asymmetric ? "asymmetric" : "symmetric") +
                                   " circle grids of " + (asymmetric ? "4 x 11" : "7 x 5") +
                                   " circles in 8 of 8 images, "));
    EXPECT_THAT(run.out, HasSubstr(std::string("Board: ") + (asymmetric ? "asymmetric" : "symmetric") +
                                   " circle grid of " + (asymmetric ? "4 x 11" : "7 x 5") +
                                   " circles, spacing 0.02\n"));
    const std::string text = testing::read_text(saved + "/view0.txt");
    if (asymmetric) {
      // Circle (row 0, col 1) is at board point (2, 0) spacings: the point format.
      EXPECT_EQ(text.rfind("# X Y u v\n", 0), 0u) << text;
      EXPECT_THAT(text, HasSubstr("\n2 0 "));
    } else {
      EXPECT_EQ(text.rfind("5,7\n", 0), 0u) << text;
    }
    // The centres were corrected for the centroid bias (by default: circles of 0.2
    // spacings, as these are drawn), and the files say so; the corner files hold them as
    // detected, and read back with --circle-radius to the same calibration.
    EXPECT_THAT(run.out, HasSubstr("Circle centres: corrected for the shift of the blobs' "
                                   "centroids from the centres (circles of radius 0.2 spacings, "
                                   "2 rounds): by "));
    EXPECT_THAT(run.out, Not(HasSubstr("not corrected")));
    run = testing::run_program(CALIB_APP_PATH,
                               {"--corners", saved, "--square", "0.02", "--image-size", "640x480",
                                "--threads", "1", "--circle-radius", "0.2", "--output", tmp.file("b.json")},
                               tmp.path().string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const nlohmann::json a = nlohmann::json::parse(testing::read_text(tmp.file("a.json")));
    const nlohmann::json b = nlohmann::json::parse(testing::read_text(tmp.file("b.json")));
    EXPECT_EQ(without_run_details(a), without_run_details(b));
    EXPECT_EQ(a["board"]["circle_radius"].get<double>(), 0.2);
    EXPECT_NEAR(a["intrinsics"]["fx"].get<double>(), 520.0, 1.0);
    // --circle-radius 0: as detected, said in the detection line, not in the file; a
    // different calibration (the residuals are the uncorrected centres').
    run = testing::run_program(
        CALIB_APP_PATH,
        {"--images", images, "--target", target, "--pattern", pattern, "--square", "0.02",
         "--threads", "1", "--circle-radius", "0", "--output", tmp.file("c.json")},
        tmp.path().string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr("not corrected, --circle-radius 0"));
    EXPECT_THAT(run.out, Not(HasSubstr("Circle centres: corrected")));
    const nlohmann::json c = nlohmann::json::parse(testing::read_text(tmp.file("c.json")));
    EXPECT_FALSE(c["board"].contains("circle_radius"));
    EXPECT_NE(a["intrinsics"]["fx"].get<double>(), c["intrinsics"]["fx"].get<double>());
  }
}

// What goes wrong: an image without the grid among good ones is skipped with a warning
// naming it; a wrong pattern, the other kind of grid, or chessboard images find nothing
// (exit 3, one line naming the images, nothing written); flags that do not fit are usage
// errors (exit 2).
TEST(circles, CalibAppErrorPaths) {
  testing::TempDir tmp;
  const std::string images = tmp.subdir("images");
  write_images(asymmetric_views(), images, "view");
  const std::string blank = images + "/blank.png";
  ASSERT_TRUE(cv::imwrite(blank, cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(128))));
  const std::string out = tmp.file("c.json");
  testing::RunResult run = testing::run_program(
      CALIB_APP_PATH,
      {"--images", images, "--target", "acircles", "--pattern", "4x11", "--threads", "1",
       "--output", out},
      tmp.path().string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: warning: " + blank +
                                 ": no complete asymmetric circle grid of 4 x 11 circles found; "
                                 "skipped\n"));
  EXPECT_THAT(run.out, HasSubstr("circles in 8 of 9 images"));
  EXPECT_THAT(run.out, HasSubstr("  skipped blank.png: no complete asymmetric circle grid"));
  ASSERT_TRUE(fs::remove(out));

  // Two images are enough to find nothing in.
  const std::string two = tmp.subdir("two");
  for (const char* name : {"view0.png", "view4.png"}) {
    fs::copy_file(images + "/" + name, two + "/" + name);
  }
  const std::string chess = tmp.subdir("chess");
  ASSERT_TRUE(cv::imwrite(chess + "/board.png", draw_chessboard(cv::Size(9, 6), 40, 40)));
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--images", two, "--target", "acircles", "--pattern", "4x10"},
       "calib_app: error: " + two +
           ": no image holds a complete asymmetric circle grid of 4 x 10 circles: check "
           "--pattern (circles per row x rows, as cv::findCirclesGrid counts them: OpenCV's "
           "asymmetric sample is 4x11) and --target (circles: symmetric, acircles: "
           "asymmetric)\n"},
      {{"--images", two, "--target", "acircles", "--pattern", "11x4"},
       "asymmetric circle grid of 11 x 4 circles: check --pattern"},
      {{"--images", two, "--target", "circles", "--pattern", "4x11"},
       "no image holds a complete symmetric circle grid of 4 x 11 circles"},
      {{"--images", chess, "--target", "circles", "--pattern", "9x6"},
       "no image holds a complete symmetric circle grid of 9 x 6 circles"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    for (const char* a : {"--threads", "1", "--quiet", "--output"}) args.push_back(a);
    args.push_back(out);
    run = testing::run_program(CALIB_APP_PATH, args, tmp.path().string());
    EXPECT_EQ(run.exit_code, 3) << run.err;
    EXPECT_THAT(run.err, HasSubstr(c.message));
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(run.out, "");
    EXPECT_FALSE(fs::exists(out));
  }
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--images", images, "--target", "acircles", "--pattern", "4x11", "--marker", "0.5"},
           {"--images", images, "--target", "acircles", "--pattern", "4x11", "--detector", "sb"},
           {"--images", images, "--target", "acircles", "--pattern", "4x11", "--circle-radius", "0.5"},
           {"--images", images, "--target", "acircles", "--pattern", "4x11", "--circle-radius", "-0.1"},
           {"--images", images, "--pattern", "9x6", "--circle-radius", "0.2"},  // a chessboard
           {"--images", images, "--target", "acircles", "--pattern", "2x11"},
           {"--images", images, "--target", "acircle", "--pattern", "4x11"},
           {"--corners", images, "--target", "acircles"}}) {
    run = testing::run_program(CALIB_APP_PATH, args, tmp.path().string());
    EXPECT_EQ(run.exit_code, 2) << run.err;
    EXPECT_EQ(run.out, "");
  }
}

// calib_app board --target circles / acircles: a PNG at the stated size whose grid the
// detector finds, each centre where the spacing and margin put it.
TEST(circles, CalibAppBoardIsFoundByTheDetector) {
  testing::TempDir tmp;
  for (const bool asymmetric : {true, false}) {
    const CircleGrid g = asymmetric ? asymmetric_grid() : symmetric_grid();
    const std::string png = tmp.file(std::string(circle_grid_name(g)) + ".png");
    const std::string pattern = std::to_string(g.cols) + "x" + std::to_string(g.rows);
    const testing::RunResult run = testing::run_program(
        CALIB_APP_PATH,
        {"board", "--target", circle_grid_name(g), "--pattern", pattern, "--square", "20",
         "--dpi", "127", "--out", png},
        tmp.path().string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    // 20 mm at 127 dpi: 100 px per spacing; margins of 2 spacings (1 + --margin 1).
    const int px = 100;
    const int width = static_cast<int>(extent(g).x() + 4) * px, height = (g.rows - 1 + 4) * px;
    EXPECT_THAT(run.out, HasSubstr(std::string(asymmetric ? "asymmetric" : "symmetric") +
                                   " circle grid of " + (asymmetric ? "4 x 11" : "7 x 5") +
                                   " circles (--target " + circle_grid_name(g) +
                                   "), circles of 8 mm across, spacing 20 mm (100 px at 127 "
                                   "dpi), " + std::to_string(width) + " x " +
                                   std::to_string(height) + " px"));
    const cv::Mat picture = cv::imread(png, cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(picture.cols, width);
    ASSERT_EQ(picture.rows, height);
    DetectedCorners found;
    ASSERT_TRUE(detect_circle_grid(picture, g, &found));
    EXPECT_FALSE(check_detection(found).has_value());
    const Eigen::Vector2d first = Eigen::Vector2d::Constant(2 * px - 0.5);
    const Eigen::Vector2d last = first + px * circle_grid_point(g, g.rows - 1, g.cols - 1);
    // Either end for the symmetric grid (turned by 180 degrees, it looks the same).
    const double d = std::min((found.pixels.front() - first).norm() + (found.pixels.back() - last).norm(),
                              (found.pixels.front() - last).norm() + (found.pixels.back() - first).norm());
    EXPECT_LT(d, 0.05);
    if (asymmetric) {
      EXPECT_LT((found.pixels.front() - first).norm(), 0.05);
    }
  }
  const std::string png = tmp.file("x.png");
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"board", "--target", "circles", "--pattern", "2x5", "--out", png},
           {"board", "--target", "acircles", "--pattern", "4x11", "--marker", "3", "--out", png}}) {
    const testing::RunResult run = testing::run_program(CALIB_APP_PATH, args, tmp.path().string());
    EXPECT_EQ(run.exit_code, 2) << run.err;
    EXPECT_FALSE(fs::exists(png));
  }
}

// The check of detections works on circle grids: a centre moved by a third of a spacing,
// or two swapped, is rejected (in the asymmetric grid's own geometry, which a check in
// (col, row) would reject whole).
TEST(circles, ChecksRejectMovedAndSwappedCentres) {
  DetectedCorners found;
  ASSERT_TRUE(detect_circle_grid(asymmetric_views()[4].image, asymmetric_grid(), &found));
  ASSERT_FALSE(check_detection(found).has_value());
  const double spacing = (found.pixels[1] - found.pixels[0]).norm() / 2.0;
  DetectedCorners moved = found;
  moved.pixels[5 * 4 + 2] += Eigen::Vector2d(spacing / 3.0, 0.0);
  ASSERT_TRUE(check_detection(moved).has_value());
  EXPECT_THAT(*check_detection(moved), HasSubstr("circle (row 5, col 2) is "));
  std::printf("moved by %.1f px: %s\n", spacing / 3.0, check_detection(moved)->c_str());
  DetectedCorners swapped = found;
  std::swap(swapped.pixels[13], swapped.pixels[14]);
  ASSERT_TRUE(check_detection(swapped).has_value());
  EXPECT_THAT(*check_detection(swapped), HasSubstr("circles are not in grid order"));
  // Without its board points, the asymmetric grid is not a (col, row) grid.
  DetectedCorners as_grid = found;
  as_grid.board_points.clear();
  EXPECT_TRUE(check_detection(as_grid).has_value());
}

// Circles far apart in pixels (a camera-resolution image): OpenCV's grid finder alone
// misses the asymmetric grid when its circles are about 80 px apart; detect_circle_grid()
// gives it the blobs' centres scaled down and finds it, each centre where the 640 x 480
// view's was, three times as far out.
TEST(circles, GridsOfWidelySpacedCirclesAreFound) {
  const RenderedGrid& view = asymmetric_views()[0];
  cv::Mat large;
  cv::resize(view.image, large, cv::Size(3 * kWidth, 3 * kHeight), 0, 0, cv::INTER_CUBIC);
  DetectedCorners small, found;
  ASSERT_TRUE(detect_circle_grid(view.image, asymmetric_grid(), &small));
  ASSERT_TRUE(detect_circle_grid(large, asymmetric_grid(), &found));
  EXPECT_FALSE(check_detection(found).has_value());
  double worst = 0.0;
  for (std::size_t k = 0; k < found.pixels.size(); ++k) {
    // Pixel centres are integers: small pixel u is large pixel 3 u + 1.
    worst = std::max(worst, (found.pixels[k] - (3.0 * small.pixels[k] + Eigen::Vector2d(1, 1))).norm());
  }
  EXPECT_LT(worst, 0.3) << "px in the large image";
}

}  // namespace
}  // namespace camcalib
