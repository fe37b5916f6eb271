// calibrate_rig() against cv::stereoCalibrate on OpenCV's stereo sample (data/left and
// data/right: the corners of left*.jpg / right*.jpg, the 13 pairs stereo_calib.xml lists,
// every board seen by both), on identical observations: flags 0 (every intrinsic and the
// pose estimated), and CALIB_FIX_INTRINSIC (cameras held at cv::calibrateCamera's).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/io/corner_io.h"
#include "camcalib/io/rig_io.h"
#include "camcalib/io/rig_report.h"
#include "camcalib/rig.h"
#include "io/rig_report_detail.h"

namespace camcalib {
namespace {

const std::string kSource = CAMCALIB_SOURCE_DIR;

struct StereoSample {
  RigObservations rig;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
};

StereoSample load() {
  StereoSample s;
  const CornerDirResult left = read_corner_dir(kSource + "/data/left", 25.0);
  const CornerDirResult right = read_corner_dir(kSource + "/data/right", 25.0);
  EXPECT_TRUE(left.errors.empty() && right.errors.empty());
  EXPECT_EQ(left.views.size(), 13u);
  EXPECT_EQ(right.views.size(), 13u);
  s.rig.cameras = {{"left", {}, left.views}, {"right", {}, right.views}};
  for (size_t k = 0; k < left.views.size(); ++k) {
    s.rig.frame_names.push_back(left.views[k].name);
    s.rig.cameras[0].frames.push_back(static_cast<int>(k));
    s.rig.cameras[1].frames.push_back(static_cast<int>(k));
    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> l, r;
    for (size_t i = 0; i < left.views[k].board_points.size(); ++i) {
      // The same board point in both files: the grid's (col, row) times the square.
      EXPECT_EQ(left.views[k].board_points[i], right.views[k].board_points[i]);
      object.emplace_back(static_cast<float>(left.views[k].board_points[i].x()),
                          static_cast<float>(left.views[k].board_points[i].y()), 0.0f);
      // The corner files hold OpenCV's float corners exactly.
      l.emplace_back(static_cast<float>(left.views[k].image_points[i].x()),
                     static_cast<float>(left.views[k].image_points[i].y()));
      r.emplace_back(static_cast<float>(right.views[k].image_points[i].x()),
                     static_cast<float>(right.views[k].image_points[i].y()));
    }
    s.object.push_back(object);
    s.left.push_back(l);
    s.right.push_back(r);
  }
  return s;
}

RigOptions options() {
  RigOptions o;
  o.cameras[0].image_width = 640;
  o.cameras[0].image_height = 480;
  o.cameras[0].reject_outliers = false;  // cv::stereoCalibrate has no outliers.
  o.cameras[0].num_threads = 1;
  return o;
}

const cv::TermCriteria kTight(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 10000, 1e-16);

// Every parameter's difference in units of camcalib's standard deviation.
void expect_agreement(const RigResult& result, const cv::Mat& K1, const cv::Mat& D1,
                      const cv::Mat& K2, const cv::Mat& D2, const cv::Mat& R, const cv::Mat& T,
                      double tolerance, bool intrinsics) {
  ASSERT_TRUE(result.ok()) << result.message;
  if (intrinsics) {
    const cv::Mat* K[] = {&K1, &K2};
    const cv::Mat* D[] = {&D1, &D2};
    for (int c = 0; c < 2; ++c) {
      const CalibrationResult& cal = result.cameras[static_cast<size_t>(c)].calibration;
      const CameraParams& p = cal.camera.params();
      const double opencv[] = {K[c]->at<double>(0, 0), K[c]->at<double>(1, 1), K[c]->at<double>(0, 2),
                               K[c]->at<double>(1, 2), D[c]->at<double>(0), D[c]->at<double>(1),
                               D[c]->at<double>(4), D[c]->at<double>(2), D[c]->at<double>(3)};
      const int index[] = {kFx, kFy, kCx, kCy, kK1, kK2, kK3, kP1, kP2};
      for (int i = 0; i < 9; ++i) {
        const double z = (p[index[i]] - opencv[i]) / cal.std_dev[index[i]];
        EXPECT_LT(std::abs(z), tolerance) << "camera " << c << " " << cal.camera.param_name(index[i])
                                          << ": camcalib " << p[index[i]] << ", OpenCV " << opencv[i];
      }
    }
  }
  Eigen::Matrix3d R_cv;
  Eigen::Vector3d T_cv;
  for (int r = 0; r < 3; ++r) {
    T_cv[r] = T.at<double>(r);
    for (int c = 0; c < 3; ++c) R_cv(r, c) = R.at<double>(r, c);
  }
  const RigCameraResult& right = result.cameras[1];
  const Eigen::Vector3d dphi = so3_log(right.T_cam_ref.quaternion() * Eigen::Quaterniond(R_cv).conjugate());
  const Eigen::Vector3d dt = right.T_cam_ref.translation() - T_cv;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(dphi[i] * 180.0 / M_PI) / right.T_cam_ref_std_dev[i], tolerance) << "rotation " << i;
    EXPECT_LT(std::abs(dt[i]) / right.T_cam_ref_std_dev[3 + i], tolerance)
        << "translation " << i << ": camcalib " << right.T_cam_ref.translation()[i] << ", OpenCV " << T_cv[i];
  }
}

TEST(RigOpenCvTest, AgreesWithStereoCalibrate) {
  const StereoSample s = load();
  cv::Mat K1, D1, K2, D2, R, T, E, F;
  const double rms = cv::stereoCalibrate(s.object, s.left, s.right, K1, D1, K2, D2, cv::Size(640, 480),
                                         R, T, E, F, 0, kTight);
  const RigResult result = calibrate_rig(s.rig, options());
  expect_agreement(result, K1, D1, K2, D2, R, T, 1e-3, true);
  // OpenCV's RMS is over both cameras' points: the same sum of squares.
  EXPECT_NEAR(result.rms_px, rms, 1e-6);
}

TEST(RigOpenCvTest, FixIntrinsicAgreesWithStereoCalibrate) {
  const StereoSample s = load();
  cv::Mat K1, D1, K2, D2, rvecs, tvecs;
  cv::calibrateCamera(s.object, s.left, cv::Size(640, 480), K1, D1, rvecs, tvecs, 0, kTight);
  cv::calibrateCamera(s.object, s.right, cv::Size(640, 480), K2, D2, rvecs, tvecs, 0, kTight);
  cv::Mat R, T, E, F;
  cv::stereoCalibrate(s.object, s.left, s.right, K1, D1, K2, D2, cv::Size(640, 480), R, T, E, F,
                      cv::CALIB_FIX_INTRINSIC, kTight);
  RigOptions o = options();
  o.fix_intrinsics = true;
  o.cameras.push_back(o.cameras[0]);
  const cv::Mat* K[] = {&K1, &K2};
  const cv::Mat* D[] = {&D1, &D2};
  for (int c = 0; c < 2; ++c) {
    Intrinsics in{K[c]->at<double>(0, 0), K[c]->at<double>(1, 1), K[c]->at<double>(0, 2),
                  K[c]->at<double>(1, 2), 0.0};
    Distortion d{D[c]->at<double>(0), D[c]->at<double>(1), D[c]->at<double>(4), D[c]->at<double>(2),
                 D[c]->at<double>(3)};
    o.cameras[static_cast<size_t>(c)].initial_guess = Camera(in, d, 640, 480);
  }
  const RigResult result = calibrate_rig(s.rig, o);
  ASSERT_TRUE(result.ok()) << result.message;
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(result.cameras[static_cast<size_t>(c)].calibration.camera.params(),
              o.cameras[static_cast<size_t>(c)].initial_guess->params());
  }
  expect_agreement(result, K1, D1, K2, D2, R, T, 1e-3, false);
}

Camera pinhole(double skew) {
  CameraParams p = CameraParams::Zero(model_info(CameraModel::kPinholeRadtan).num_params);
  p[kFx] = 800.0;
  p[kFy] = 790.0;
  p[kCx] = 330.0;
  p[kCy] = 245.0;
  p[kSkew] = skew;
  p[kNumCommonParams] = -0.1;
  return Camera(CameraModel::kPinholeRadtan, p, 640, 480);
}

// F as cv::stereoCalibrate returns it: scaled to F(2,2) = 1, and x2^T F x1 = 0 for the two
// (undistorted) pixels of one point.
TEST(StereoRectificationTest, FundamentalMatrixScaledAsOpenCv) {
  const Camera camera = pinhole(0.0);
  const SE3 T_2_1 = SE3::from_rvec_tvec(Eigen::Vector3d(0.02, -0.05, 0.01), Eigen::Vector3d(-0.1, 0.004, 0.002));
  StereoRectification s;
  ASSERT_TRUE(stereo_rectification(camera, camera, T_2_1, &s).ok());
  EXPECT_DOUBLE_EQ(s.F.at<double>(2, 2), 1.0);
  EXPECT_TRUE(s.warnings.empty());
  Eigen::Matrix3d F;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) F(r, c) = s.F.at<double>(r, c);
  }
  const Eigen::Vector3d p1(0.2, -0.1, 1.5);
  const Eigen::Vector3d p2 = T_2_1 * p1;
  const Eigen::Vector3d x1 = camera.K() * (p1 / p1.z());
  const Eigen::Vector3d x2 = camera.K() * (p2 / p2.z());
  EXPECT_NEAR(x2.dot(F * x1), 0.0, 1e-9);
  // Identical cameras and no rotation: F(2,2) = 0, so F is scaled to unit norm instead.
  ASSERT_TRUE(stereo_rectification(camera, camera, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0)), &s).ok());
  Eigen::Matrix3d F0;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) F0(r, c) = s.F.at<double>(r, c);
  }
  EXPECT_TRUE(F0.allFinite());
  EXPECT_NEAR(F0.norm(), 1.0, 1e-12);
}

// OpenCV's stereo functions ignore skew: exporting a camera with one says so.
TEST(StereoRectificationTest, SkewIsWarnedAbout) {
  StereoRectification s;
  const SE3 T_2_1(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0));
  ASSERT_TRUE(stereo_rectification(pinhole(0.0), pinhole(0.7), T_2_1, &s).ok());
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("M2"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("skew 0.7 px"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("ignore it"), std::string::npos) << s.warnings[0];
}

// The right camera numbers the corners from the other end of the board (the 9 x 6 grid
// looks the same turned 180 degrees) in 3 of the 13 frames: calibrate_rig() renumbers them,
// says so naming each, and finds the rig of the consistent numbering.
TEST(RigOpenCvTest, RepairsCornersNumberedFromTheOtherEnd) {
  const StereoSample s = load();
  RigObservations flipped = s.rig;
  const size_t frames[] = {2, 6, 10};
  for (size_t f : frames) {
    std::vector<Eigen::Vector2d>& image = flipped.cameras[1].views[f].image_points;
    std::reverse(image.begin(), image.end());
  }
  for (bool reject : {false, true}) {
    RigOptions o = options();
    o.cameras[0].reject_outliers = reject;
    const RigResult reference = calibrate_rig(s.rig, o);
    ASSERT_TRUE(reference.ok()) << reference.message;
    const RigResult result = calibrate_rig(flipped, o);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_NEAR(result.rms_px, reference.rms_px, 0.05) << "reject " << reject;
    const Eigen::Vector3d dt = result.cameras[1].T_cam_ref.translation() -
                               reference.cameras[1].T_cam_ref.translation();
    EXPECT_LT(dt.norm(), 0.5) << "reject " << reject << ": t = "
                              << result.cameras[1].T_cam_ref.translation().transpose();
    EXPECT_LT(so3_log(result.cameras[1].T_cam_ref.quaternion() *
                      reference.cameras[1].T_cam_ref.quaternion().conjugate())
                  .norm(),
              1e-3);
    for (size_t f : frames) {
      const std::string needle = "camera right, frame " + s.rig.frame_names[f] + ": the corners were numbered";
      bool found = false;
      for (const std::string& w : result.warnings) found = found || w.find(needle) != std::string::npos;
      EXPECT_TRUE(found) << needle;
      EXPECT_TRUE(result.cameras[1].calibration.views[f].used);
    }
    EXPECT_EQ(result.warnings.size(), reference.warnings.size() + 3) << "reject " << reject;
  }
}

// The report's pictures: the from-above view's axes tick at 1, 2 or 5 x 10^k board units;
// the visibility matrix is as wide as its legend and its longest camera name need.
TEST(RigReportTest, AxisTicksAreRoundSteps) {
  EXPECT_EQ(detail::axis_ticks(-0.3, 2.7, 6), (std::vector<double>{0.0, 0.5, 1.0, 1.5, 2.0, 2.5}));
  EXPECT_EQ(detail::axis_ticks(0.0, 1000.0, 6), (std::vector<double>{0.0, 200.0, 400.0, 600.0, 800.0, 1000.0}));
  EXPECT_EQ(detail::axis_ticks(-45.0, 12.0, 6), (std::vector<double>{-40.0, -30.0, -20.0, -10.0, 0.0, 10.0}));
  EXPECT_TRUE(detail::axis_ticks(1.0, 1.0, 6).empty());
}

TEST(RigReportTest, VisibilityLegendAndNamesFit) {
  RigObservations rig;
  rig.frame_names = {"1", "2", "3"};
  rig.cameras.push_back({"left", {0, 1, 2}, std::vector<View>(3)});
  rig.cameras.push_back({"a_camera_with_a_rather_long_name", {1, 2}, std::vector<View>(2)});
  RigResult result;
  result.cameras.resize(2);
  result.cameras[0].calibration.views.resize(3);
  result.cameras[1].calibration.views.resize(2);
  for (auto& camera : result.cameras) {
    for (ViewResult& view : camera.calibration.views) view.used = true;
  }
  const cv::Mat image = draw_visibility(rig, result);
  const int legend = cv::getTextSize("frames (columns) seen by cameras (rows): green used, red skipped",
                                     cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, nullptr).width;
  EXPECT_GT(image.cols, legend + 5);
  const int name = cv::getTextSize(rig.cameras[1].name, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr).width;
  // The last frame's cell of the long-named camera is green and right of its name.
  const int row = 30 + 24 + 12;
  int first_green = -1;
  for (int u = 0; u < image.cols && first_green < 0; ++u) {
    const cv::Vec3b p = image.at<cv::Vec3b>(row, u);
    if (p[1] == 180 && p[0] == 60 && p[2] == 60) first_green = u;
  }
  EXPECT_GT(first_green, name + 5);
}

}  // namespace
}  // namespace camcalib
