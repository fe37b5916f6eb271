// camcalib_io's report pictures and their numbers (report.h), on synthetic views.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camcalib/io/report.h"
#include "camcalib/io/result_io.h"
#include "report_uncertainty.h"  // src/io: the uncertainty map
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

TEST(Report, UncoveredCellsAreThoseNoCornerReached) {
  View view;
  view.image_points = {{0.0, 0.0}, {639.0, 479.0}, {320.0, 240.0}};
  view.board_points.resize(3);
  const std::vector<bool> empty = uncovered_cells({view}, cv::Size(640, 480), 16, 12);
  ASSERT_EQ(empty.size(), 192u);
  EXPECT_FALSE(empty[0]);            // (0, 0): the first cell.
  EXPECT_FALSE(empty[191]);          // The last pixel: the last cell.
  EXPECT_FALSE(empty[6 * 16 + 8]);   // The centre: row 6, column 8.
  EXPECT_EQ(std::count(empty.begin(), empty.end(), true), 189);
}

// ds's centre is the pinhole of focal length fx / (1 + xi), not of fx: measured against
// K() the map would show 25% of the radius at the centre (xi = -0.2) and a ring of zero
// displacement. Against the lens's own centre it is 0 there and grows outwards.
TEST(Report, DisplacementOfADoubleSphereLensIsMeasuredFromItsCentre) {
  const Camera ds = testing::wide_camera(CameraModel::kDoubleSphere, 150.0);
  const cv::Mat d = distortion_displacement(ds, cv::Size(1280, 960));
  const int cx = 640, cy = 478;
  EXPECT_LT(d.at<double>(cy, cx + 5), 1e-3);
  double previous = d.at<double>(cy, cx + 20);
  for (int x = cx + 60; x < 1280; x += 40) {
    EXPECT_GT(d.at<double>(cy, x), previous) << x;
    previous = d.at<double>(cy, x);
  }
}

TEST(Report, DisplacementIsZeroWithoutDistortionAndGrowsOutwards) {
  Intrinsics K;
  K.fx = K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  const cv::Mat none = distortion_displacement(Camera(K, Distortion{}), cv::Size(640, 480));
  double max_none = 1.0;
  cv::minMaxLoc(none, nullptr, &max_none);
  EXPECT_LT(max_none, 1e-9);  // rounding of unproject -> normalise -> divide

  Distortion barrel;
  barrel.k1 = -0.2;
  const Camera camera(K, barrel);
  const cv::Mat d = distortion_displacement(camera, cv::Size(640, 480));
  // Pixel (639, 240) is r_d = 319.5 px from the centre (0.5 px off the row); the pinhole
  // sees that ray at r_u with r_u (1 - 0.2 (r_u / f)^2) = r_d: solve by bisection.
  const double r_d = 319.5;
  double lo = r_d, hi = 2 * r_d;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid * (1.0 - 0.2 * mid * mid / (500.0 * 500.0)) < r_d ? lo : hi) = mid;
  }
  EXPECT_NEAR(d.at<double>(240, 639), lo - r_d, 0.05);
  EXPECT_LT(d.at<double>(240, 320), 1e-3);
  EXPECT_GT(d.at<double>(0, 0), d.at<double>(240, 639));
}

CalibrationResult calibrated(const testing::SyntheticScene& scene, int width, int height,
                             bool reject_outliers = true) {
  CalibrationOptions options;
  options.reject_outliers = reject_outliers;
  options.image_width = width;
  options.image_height = height;
  options.num_threads = 1;
  return calibrate(scene.views, options);
}

TEST(Report, WritesEveryPictureAndReplacesAnOldReport) {
  testing::SyntheticOptions so;
  so.num_views = 6;
  so.noise_px = 0.2;
  const testing::SyntheticScene scene = testing::make_scene(testing::default_synthetic_camera(), so);
  const CalibrationResult result = calibrated(scene, 1280, 960);
  ASSERT_TRUE(result.ok()) << result.message;

  TempDir tmp;
  const std::string dir = tmp.file("report");
  ASSERT_TRUE(write_report(dir, scene.views, result).ok());
  ASSERT_TRUE(write_report(dir, scene.views, result).ok());  // Over the first one.
  for (std::size_t i = 0; i + 1 < report_picture_names().size(); ++i) {
    const cv::Mat picture = cv::imread(dir + "/" + report_picture_names()[i]);
    EXPECT_FALSE(picture.empty()) << report_picture_names()[i];
  }
  EXPECT_FALSE(fs::exists(dir + "/worst_view.png"));  // No image files given.
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(entry.path().filename(), "report");
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // No temporary or old directory left beside it.

  CalibrationResult failed = result;
  failed.status = Status::kDegenerateViews;
  EXPECT_FALSE(write_report(tmp.file("failed"), scene.views, failed).ok());
  EXPECT_FALSE(fs::exists(tmp.file("failed")));
}

TEST(Report, HtmlEscapesNamesAndFlagsViews) {
  testing::SyntheticOptions so;
  so.num_views = 5;
  so.noise_px = 0.1;
  testing::SyntheticScene scene = testing::make_scene(testing::default_synthetic_camera(), so);
  scene.views[0].name = "<b>&\"one\".txt";
  // One view much noisier than the others: above twice the median RMS (kept whole, not
  // rejected as outliers).
  std::vector<Eigen::Vector2d>& noisy = scene.views[2].image_points;
  for (std::size_t k = 0; k < noisy.size(); ++k) noisy[k] += Eigen::Vector2d(0.8, -0.8) * (k % 2 ? 1.0 : -1.0);
  const CalibrationResult result = calibrated(scene, 1280, 960, false);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(flagged_views(result), std::vector<int>{2});
  // view_rms.png: the flagged view's bar is red, as its title says, and no other bar is
  // (bars from x = 200, 22 px a row from y = 70, the middle of the row 11 px down).
  const cv::Mat bars = draw_view_rms(result);
  for (int i = 0; i < 5; ++i) {
    const cv::Vec3b pixel = bars.at<cv::Vec3b>(70 + 22 * i + 11, 202);
    EXPECT_EQ(pixel == cv::Vec3b(40, 40, 220), i == 2) << "view " << i << ": " << pixel;
  }
  const std::string html = report_html(scene.views, result, ReportOptions{}, {"residuals.png"});
  EXPECT_NE(html.find("&lt;b&gt;&amp;&quot;one&quot;.txt"), std::string::npos);
  EXPECT_EQ(html.find("<b>&"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"bad\"><td>3</td>"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"residuals.png\""), std::string::npos);
}

using ::testing::HasSubstr;

// No two labels of a picture overlap, and each lies inside the picture.
void expect_readable(const cv::Mat& picture, const PictureText& text, const std::string& what) {
  ASSERT_FALSE(text.labels.empty()) << what;
  const cv::Rect frame(0, 0, picture.cols, picture.rows);
  for (std::size_t a = 0; a < text.labels.size(); ++a) {
    const ReportLabel& la = text.labels[a];
    EXPECT_EQ(la.box & frame, la.box) << what << ": \"" << la.text << "\" leaves the picture";
    for (std::size_t b = a + 1; b < text.labels.size(); ++b) {
      const ReportLabel& lb = text.labels[b];
      EXPECT_EQ((la.box & lb.box).area(), 0)
          << what << ": \"" << la.text << "\" and \"" << lb.text << "\" overlap";
    }
  }
}

bool has_label(const PictureText& text, const std::string& part) {
  for (const ReportLabel& l : text.labels) {
    if (l.text.find(part) != std::string::npos) return true;
  }
  return false;
}

// 100 views, some with gross outliers far beyond the residual axes (arrows) and some
// noisier than the rest: the pictures the issue found unreadable at 29 and 49 views.
struct HundredViews {
  testing::SyntheticScene scene;
  CalibrationResult result;
};

const HundredViews& hundred_views() {
  static const HundredViews data = [] {
    HundredViews d;
    testing::SyntheticOptions so;
    so.num_views = 100;
    so.rows = 6;
    so.cols = 9;
    so.noise_px = 0.2;
    so.seed = 14;
    d.scene = testing::make_scene(testing::default_synthetic_camera(), so);
    for (int i = 0; i < 100; i += 4) {
      // Two corners of every fourth view 6 to 40 px off, in varied directions.
      for (int k : {7, 30}) {
        const double a = 0.7 * i + k, length = 6.0 + (i * 7 + k) % 35;
        d.scene.views[i].image_points[k] += length * Eigen::Vector2d(std::cos(a), std::sin(a));
      }
    }
    for (int i = 1; i < 100; i += 10) {
      for (Eigen::Vector2d& p : d.scene.views[i].image_points) p += Eigen::Vector2d(0.3, -0.3);
    }
    d.scene.views[3].name = "a_very_long_file_name_of_a_view_that_needs_cutting.png";
    d.result = calibrated(d.scene, 1280, 960);
    return d;
  }();
  return data;
}

TEST(Report, EveryPictureIsReadableAtAHundredViews) {
  const HundredViews& d = hundred_views();
  const CalibrationResult& r = d.result;
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.views.size(), 100u);
  ASSERT_GT(r.num_outliers, 40);  // The arrows of the residual picture.

  const cv::Size size = report_image_size(d.scene.views, r);
  PictureText residuals, view_rms, coverage, distortion, poses;
  const cv::Mat pictures[] = {draw_residuals(r, &residuals), draw_view_rms(r, &view_rms),
                              draw_coverage(d.scene.views, r, size, 16, 12, &coverage),
                              draw_distortion(r.camera, size, d.scene.views, &distortion),
                              draw_board_poses(d.scene.views, r, &poses)};
  const PictureText* texts[] = {&residuals, &view_rms, &coverage, &distortion, &poses};
  const char* names[] = {"residuals", "view_rms", "coverage", "distortion", "poses"};
  for (int p = 0; p < 5; ++p) expect_readable(pictures[p], *texts[p], names[p]);

  // The legends: the eight views of largest RMS (over all their points) by name, the
  // other 92 counted.
  const std::vector<int> shown = highlighted_views(r);
  ASSERT_EQ(shown.size(), 8u);
  for (const PictureText* legend : {&residuals, &coverage}) {
    ASSERT_EQ(legend->legend.size(), 9u);
    for (std::size_t k = 0; k < shown.size(); ++k) {
      EXPECT_THAT(legend->legend[k], HasSubstr(r.views[shown[k]].name.substr(0, 10)));
    }
    EXPECT_EQ(legend->legend.back(), "92 other views (grey)");
  }
  double eighth = 1e9;
  for (const int i : shown) eighth = std::min(eighth, r.views[i].rms_all_px);
  for (std::size_t i = 0; i < r.views.size(); ++i) {
    if (std::find(shown.begin(), shown.end(), int(i)) == shown.end()) {
      EXPECT_LE(r.views[i].rms_all_px, eighth) << i;  // None of the others is worse.
    }
  }
  // The bars name every view.
  for (std::size_t i = 0; i < r.views.size(); ++i) {
    EXPECT_TRUE(has_label(view_rms, std::to_string(i + 1) + " " + r.views[i].name.substr(0, 10))) << i;
  }
  // Every board of the poses picture is numbered (on a free spot), or the picture says
  // how many are not.
  int numbered = 0;
  for (std::size_t i = 0; i < r.views.size(); ++i) numbered += has_label(poses, std::to_string(i + 1));
  EXPECT_TRUE(numbered == 100 || has_label(poses, "numbers left out")) << numbered;
  EXPECT_GE(numbered, 60);

  // One set of numbers: the residual and coverage pictures, the page, the summary's
  // words and the JSON file say the same counts and sigmas.
  const std::string counts = point_counts_text(r);
  EXPECT_EQ(counts, std::to_string(r.num_points_all) + " points in 100 views: " +
                        std::to_string(r.num_points) + " inliers, " + std::to_string(r.num_outliers) +
                        " outliers rejected");
  EXPECT_EQ(r.num_points_all, r.num_points + r.num_outliers);
  EXPECT_EQ(r.num_points_all, 100 * 54);
  EXPECT_TRUE(has_label(residuals, counts));
  EXPECT_TRUE(has_label(coverage, counts));
  // The distortion beyond the corners is marked as extrapolated (the issue's "52 px where
  // no corner ever was").
  EXPECT_TRUE(has_label(distortion, "px where corners were"));
  EXPECT_TRUE(has_label(distortion, "px extrapolated"));
  char sigma[32];
  std::snprintf(sigma, sizeof sigma, "%.3g px", r.pixel_noise_px);
  EXPECT_TRUE(has_label(residuals, std::string("pixel noise ") + sigma));
  EXPECT_THAT(noise_text(r), HasSubstr(std::string("Pixel noise ") + sigma));
  const std::string html = report_html(d.scene.views, r, ReportOptions{}, report_picture_names());
  EXPECT_THAT(html, HasSubstr(counts));
  EXPECT_THAT(html, HasSubstr(noise_text(r)));

  TempDir tmp;
  ASSERT_TRUE(write_json(tmp.file("camera.json"), r).ok());
  const nlohmann::json j = nlohmann::json::parse(testing::read_text(tmp.file("camera.json")));
  EXPECT_EQ(j["points"], r.num_points_all);
  EXPECT_EQ(j["inliers"], r.num_points);
  EXPECT_EQ(j["outliers"], r.num_outliers);
  EXPECT_EQ(j["pixel_noise_px"].get<double>(), r.pixel_noise_px);
  EXPECT_EQ(j["robust_sigma_px"].get<double>(), r.robust_sigma_px);
  int points = 0, inliers = 0, outliers = 0;
  for (const nlohmann::json& v : j["views"]) {
    points += v["points"].get<int>();
    inliers += v["inliers"].get<int>();
    outliers += v["outliers"].get<int>();
  }
  EXPECT_EQ(points, r.num_points_all);
  EXPECT_EQ(inliers, r.num_points);
  EXPECT_EQ(outliers, r.num_outliers);
  // The sigma of the picture's circle is the covariance's: sqrt(SSR / (2 N - p)).
  double ssr = 0.0;
  for (const ViewResult& v : r.views) ssr += v.rms_px * v.rms_px * (v.num_points - v.num_outliers);
  EXPECT_NEAR(r.pixel_noise_px, std::sqrt(ssr / (2 * r.num_points - r.num_free_parameters)), 1e-9);

  // Set CAMCALIB_REPORT_KEEP=DIR to look at the pictures.
  if (const char* keep = std::getenv("CAMCALIB_REPORT_KEEP")) {
    ASSERT_TRUE(write_report(keep, d.scene.views, r).ok());
  }
}

TEST(Report, FewViewsAreEachInTheLegend) {
  testing::SyntheticOptions so;
  so.num_views = 6;
  so.noise_px = 0.2;
  const testing::SyntheticScene scene = testing::make_scene(testing::default_synthetic_camera(), so);
  const CalibrationResult r = calibrated(scene, 1280, 960);
  ASSERT_TRUE(r.ok()) << r.message;
  PictureText residuals;
  const cv::Mat picture = draw_residuals(r, &residuals);
  expect_readable(picture, residuals, "residuals");
  ASSERT_EQ(residuals.legend.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_THAT(residuals.legend[i], HasSubstr(r.views[i].name));
  // In a small frame too (640 x 480: the titles are as long, the pictures narrower).
  for (const cv::Size size : {cv::Size(640, 480), cv::Size(320, 240)}) {
    PictureText coverage, distortion;
    expect_readable(draw_coverage(scene.views, r, size, 16, 12, &coverage), coverage, "coverage");
    expect_readable(draw_distortion(r.camera, size, scene.views, &distortion), distortion, "distortion");
  }
}

TEST(Report, PageHasATableOfContents) {
  const HundredViews& d = hundred_views();
  const std::string html = report_html(d.scene.views, d.result, ReportOptions{}, report_picture_names());
  EXPECT_THAT(html, HasSubstr("<nav>"));
  for (const char* id : {"parameters", "numbers", "views", "picture-residuals", "picture-view_rms",
                         "picture-coverage", "picture-distortion", "picture-poses",
                         "picture-worst_view"}) {
    EXPECT_THAT(html, HasSubstr(std::string("href=\"#") + id + "\"")) << id;
    EXPECT_THAT(html, HasSubstr(std::string("id=\"") + id + "\"")) << id;
  }
  EXPECT_LT(html.find("<nav>"), html.find("<h2"));
}

// At 640 x 480 the board's corners are shown enlarged, not as a blob of markers.
TEST(Report, WorstViewShowsTheBoardRegionEnlarged) {
  Intrinsics K;
  K.fx = K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  const Camera camera(K, Distortion{}, 640, 480);
  View view;
  ViewResult vr;
  vr.T_cam_board = SE3::from_rvec_tvec(Eigen::Vector3d(0.1, -0.1, 0.0), Eigen::Vector3d(-1.0, -0.5, 20.0));
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 9; ++x) {
      view.board_points.emplace_back(x * 0.25, y * 0.25);
      Eigen::Vector2d pixel;
      ASSERT_TRUE(camera.project(vr.T_cam_board * Eigen::Vector3d(x * 0.25, y * 0.25, 0.0), &pixel));
      view.image_points.push_back(pixel + Eigen::Vector2d(0.1, 0.0));
    }
  }
  view.name = "small.png";
  vr.num_points = 54;
  vr.rms_px = 0.1;
  double x0 = 1e9, x1 = -1e9;
  for (const Eigen::Vector2d& p : view.image_points) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
  }
  ASSERT_LT(x1 - x0, 150);  // A small board in a 640 x 480 image.
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(128));
  PictureText text;
  const cv::Mat picture = draw_view_corners(image, view, vr, camera, &text);
  expect_readable(picture, text, "worst view");
  EXPECT_TRUE(has_label(text, "shown 4 times"));
  EXPECT_TRUE(has_label(text, "of the 640 x 480 image"));
  // The board spans about 4 times its width in the picture: count the green of the
  // detected-corner circles along the picture's width.
  cv::Mat green;
  cv::inRange(picture, cv::Scalar(40, 160, 40), cv::Scalar(80, 200, 80), green);
  cv::Mat columns;
  cv::reduce(green, columns, 0, cv::REDUCE_MAX);
  int first = -1, last = -1;
  for (int x = 0; x < columns.cols; ++x) {
    if (columns.at<uchar>(0, x) > 0) {
      if (first < 0) first = x;
      last = x;
    }
  }
  EXPECT_GT(last - first, 3.5 * (x1 - x0));
}

// A kb4 camera of 115 degrees to the image corners, beyond 90 degrees of which no pinhole
// pixel exists (the corners grey, as calib_app --report drew for calib_bench's kb4 scene):
// the grey corners' outline is no iso-line, so the labels of the small contour levels sit
// on their circles about the principal point, not in the top-right grey corner beside the
// colour bar's top tick (where they read as the bar's labels).
TEST(Report, DistortionContourLabelsAvoidTheInvalidCorners) {
  CameraParams p = CameraParams::Zero(9);
  p << 400.0, 400.0, 640.5, 478.2, 0.0, 0.01, -0.004, 0.001, -0.0002;
  const Camera camera(CameraModel::kKb4, p, 1280, 960);
  const cv::Size size(1280, 960);
  PictureText text;
  const cv::Mat picture = draw_distortion(camera, size, {}, &text);
  ASSERT_FALSE(picture.empty());
  const double s = std::min(1.0, 900.0 / 1280.0);  // report.cc's frame_scale
  const cv::Point2d principal(20 + (640.5 + 0.5) * s, 66 + (478.2 + 0.5) * s);
  int small_levels = 0;
  for (const ReportLabel& label : text.labels) {
    if (label.text != "0.5" && label.text != "1" && label.text != "2") continue;
    if (label.box.x > 20 + 1280 * s) continue;  // a tick of the colour bar, right of the frame
    ++small_levels;
    const cv::Point2d centre(label.box.x + 0.5 * label.box.width, label.box.y + 0.5 * label.box.height);
    // Those iso-lines are within about 150 px of the principal point at this scale.
    EXPECT_LT(cv::norm(centre - principal), 200.0) << label.text << " at " << centre;
  }
  EXPECT_GE(small_levels, 1);
}

}  // namespace
}  // namespace camcalib

namespace camcalib {
namespace {

// The compare map (draw_difference_map): a log colour scale, so that a difference from
// hundredths of a pixel at the centre to tens at the corners shows more than one colour,
// and contour labels that overlap neither each other nor the titles and ticks.
TEST(DifferenceMap, LogScaleAndLabelsThatDoNotOverlap) {
  CameraDifference d;
  d.ok = true;
  d.columns = 60;
  d.rows = 45;
  // 0.01 px at the centre growing as r^4 to about 60 px at the corners (what two
  // calibrations extrapolated beyond their boards look like).
  for (int i = 0; i < d.rows; ++i) {
    for (int j = 0; j < d.columns; ++j) {
      const double x = (j - 29.5) / 29.5, y = (i - 22.0) / 22.0;
      const double r2 = x * x + y * y;
      d.difference_px.push_back(0.01 + 15.0 * r2 * r2);
    }
  }
  d.median_px = 1.0;
  d.p95_px = 20.0;
  d.max_px = 60.0;
  PictureText text;
  const cv::Mat picture = draw_difference_map(d, 1280, 960, "Projection difference a vs b", &text);
  ASSERT_FALSE(picture.empty());
  expect_readable(picture, text, "difference map");
  // Contour labels and colour-bar ticks over the decades.
  for (const std::string level : {"0.1", "1", "10"}) {
    EXPECT_TRUE(std::any_of(text.labels.begin(), text.labels.end(),
                            [&](const ReportLabel& l) { return l.text == level; })) << level;
  }
  int contour_labels = 0;  // inside the map (20, 50, 640 x 480)
  for (const ReportLabel& l : text.labels) contour_labels += (l.box.x < 660 && l.box.y > 50) ? 1 : 0;
  EXPECT_GE(contour_labels, 5);
  // Halfway from the centre to the left border (about 0.95 px): the middle of the log
  // scale (viridis 0.55, green about 160), where a linear scale to 60 px would be its
  // darkest purple (green below 40).
  const cv::Scalar mean = cv::mean(picture(cv::Rect(20 + 160 - 3, 50 + 240 - 3, 7, 7)));
  EXPECT_GT(mean[1], 100.0);
}

// The uncertainty map (report_uncertainty.h) draws through the same heat map: its
// contour labels and colour-bar ticks overlap nothing.
TEST(DifferenceMap, UncertaintyMapLabelsDoNotOverlap) {
  testing::SyntheticOptions board;
  board.num_views = 10;
  board.noise_px = 0.3;
  const Camera truth = testing::default_synthetic_camera();
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  const CalibrationResult result = calibrate(testing::make_scene(truth, board).views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  PictureText text;
  const cv::Mat picture = detail::draw_uncertainty_map(result, cv::Size(1280, 960), &text);
  ASSERT_FALSE(picture.empty());
  expect_readable(picture, text, "uncertainty map");
  int contour_labels = 0;  // inside the map (20, 50, 640 x 480)
  for (const ReportLabel& l : text.labels) contour_labels += (l.box.x < 660 && l.box.y > 50) ? 1 : 0;
  EXPECT_GE(contour_labels, 2);
}

}  // namespace
}  // namespace camcalib
