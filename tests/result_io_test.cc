// Tests of the result files (camcalib/io/result_io.h, docs/formats.md).
#include "camcalib/io/result_io.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "camcalib/models/models.h"
#include "camcalib/version.h"
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::TempDir;
using testing::read_text;
using testing::write_text;

// A result with awkward doubles (not short decimals) in every field that is written, so
// that any loss of precision shows.
CalibrationResult sample_result(bool with_size = true) {
  Intrinsics K;
  K.fx = 536.07343653981752;
  K.fy = 536.01635181832581;
  K.cx = 342.37038342928702;
  K.cy = 235.53685342671116;
  K.skew = 0.1 + 0.2;
  Distortion d;
  d.k1 = -0.26509010616533541;
  d.k2 = -0.046743570400036585;
  d.k3 = 0.25231509578829997;
  d.p1 = 0.0018330092561864714;
  d.p2 = -1.0 / 3.0 * 1e-3;
  CalibrationResult r;
  r.status = Status::kSuccess;
  r.message = "calibrated";
  r.camera = with_size ? Camera(K, d, 640, 480) : Camera(K, d);
  r.rms_px = 0.40869560853726931;
  r.num_points_all = 108;  // The used views' points.
  r.num_points = 106;      // Inliers of the used views.
  r.num_outliers = 2;
  r.pixel_noise_px = 0.41234567890123456;
  r.robust_sigma_px = 0.39876543210987654;
  r.num_used_views = 2;
  r.estimated.fill(false);
  for (int i = 0; i < r.camera.num_params(); ++i) r.estimated[i] = true;
  r.estimated[kSkew] = false;
  r.std_dev.setZero(r.camera.num_params());
  for (int i = 0; i < r.camera.num_params(); ++i) r.std_dev[i] = r.estimated[i] ? 1.0 / (i + 3) : 0.0;
  for (int i = 0; i < 3; ++i) {
    ViewResult v;
    v.name = "left0" + std::to_string(i + 1) + ".txt";
    v.used = i != 1;
    v.problem = v.used ? "" : "collinear points";
    v.num_points = 54;
    v.num_outliers = i;  // Views 0 and 2 are used: 2 outliers in all.
    v.rms_px = 0.19337045960480068 * (i + 1);
    v.T_cam_board = SE3::from_rvec_tvec(Eigen::Vector3d(0.1685356756372956, 0.27575314776035537,
                                                        0.013468068402486372 * (i + 1)),
                                        Eigen::Vector3d(-75.27963252274057, -108.93916699192638,
                                                        399.82182752772985 + i));
    r.views.push_back(v);
  }
  r.iterations = 10;
  r.converged = true;
  r.initial_rms_px = 2.7020712345678;
  r.seconds = 0.0123;
  return r;
}

// A camera of `model` with awkward doubles and values valid for it (fisheye-sized
// coefficients for kb4, the papers' ranges for ds and eucm), skew 0 unless asked.
Camera sample_camera(CameraModel model, double skew = 0.0, bool with_size = true) {
  const ModelInfo& info = model_info(model);
  CameraParams p = CameraParams::Zero(info.num_params);
  p[kFx] = 536.07343653981752;
  p[kFy] = 536.01635181832581;
  p[kCx] = 342.37038342928702;
  p[kCy] = 235.53685342671116;
  p[kSkew] = skew;
  // Per model (a test may name them; the library may not).
  const std::map<std::string, std::map<std::string, double>> coefficients = {
      {"pinhole-radtan",
       {{"k1", -0.26509010616533541}, {"k2", -0.046743570400036585}, {"k3", 0.25231509578829997},
        {"p1", 0.0018330092561864714}, {"p2", -1.0 / 3.0 * 1e-3}}},
      {"opencv8",
       {{"k1", -0.26509010616533541}, {"k2", -0.046743570400036585}, {"k3", 0.025231509578829997},
        {"p1", 0.0018330092561864714}, {"p2", -1.0 / 3.0 * 1e-3}, {"k4", 1.0 / 7.0 * 1e-2},
        {"k5", -1.0 / 11.0 * 1e-2}, {"k6", 1.0 / 13.0 * 1e-3}}},
      {"kb4",
       {{"k1", 0.012345678901234567}, {"k2", -0.0049876543210987654}, {"k3", 0.00087654321},
        {"k4", -1.0 / 3.0 * 1e-4}}},
      {"ds", {{"xi", -0.27318716212345678}, {"alpha", 0.56573291837465}}},
      {"eucm", {{"alpha", 0.59876543210987654}, {"beta", 1.0471975511965976}}},
  };
  for (const auto& [name, value] : coefficients.at(info.name)) p[info.index_of(name)] = value;
  return with_size ? Camera(model, p, 640, 480) : Camera(model, p);
}

// sample_result() with another camera (every parameter estimated, skew when non-zero).
CalibrationResult sample_result_with(const Camera& camera) {
  CalibrationResult r = sample_result();
  r.camera = camera;
  r.estimated.fill(false);
  for (int i = 0; i < camera.num_params(); ++i) r.estimated[i] = i != kSkew || camera.params()[kSkew] != 0;
  r.std_dev.setZero(camera.num_params());
  for (int i = 0; i < camera.num_params(); ++i) r.std_dev[i] = r.estimated[i] ? 1.0 / (i + 3) : 0.0;
  return r;
}

// The coefficient names of a model in the order its files list them: OpenCV's where
// OpenCV has the model, else the model's own.
std::vector<std::string> file_order(const ModelInfo& info) {
  return info.opencv_order.empty() ? info.coefficient_names() : info.opencv_order;
}

cv::Mat storage_matrix(const std::string& text, const char* key) {
  cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Mat m;
  fs[key] >> m;
  return m;
}

// Camera-frame points within 45 degrees of the axis, on three depths, for projections.
std::vector<cv::Point3d> test_points() {
  std::vector<cv::Point3d> points;
  for (double z : {0.5, 1.0, 3.0}) {
    for (double x = -0.9; x <= 0.9; x += 0.3) {
      for (double y = -0.6; y <= 0.6; y += 0.3) points.emplace_back(x * z, y * z, z);
    }
  }
  return points;
}

// python3 with PyYAML (Kalibr's reader), or "" when there is none.
std::string python_with_yaml() {
  for (const char* python : {"/usr/bin/python3", "/usr/local/bin/python3"}) {
    if (!std::filesystem::exists(python)) continue;
    if (std::system((std::string(python) + " -c 'import yaml' 2>/dev/null").c_str()) == 0) {
      return python;
    }
  }
  return "";
}

TEST(ResultIo, FormatFromPathAndName) {
  EXPECT_EQ(result_format_from_path("a/b.json"), ResultFormat::kJson);
  EXPECT_EQ(result_format_from_path("c.YAML"), ResultFormat::kOpenCv);
  EXPECT_EQ(result_format_from_path("c.yml"), ResultFormat::kOpenCv);
  EXPECT_EQ(result_format_from_path("c.xml"), ResultFormat::kOpenCv);
  EXPECT_FALSE(result_format_from_path("c.txt").has_value());
  EXPECT_FALSE(result_format_from_path("json").has_value());
  EXPECT_EQ(parse_result_format("ros"), ResultFormat::kRos);
  EXPECT_EQ(parse_result_format("kalibr"), ResultFormat::kKalibr);
  EXPECT_STREQ(result_format_name(ResultFormat::kKalibr), "kalibr");
  EXPECT_TRUE(result_format_needs_image_size(ResultFormat::kKalibr));
  EXPECT_TRUE(result_format_needs_image_size(ResultFormat::kRos));
  EXPECT_FALSE(result_format_needs_image_size(ResultFormat::kOpenCv));
  EXPECT_FALSE(parse_result_format("ROS").has_value());
  EXPECT_STREQ(result_format_name(ResultFormat::kOpenCv), "opencv");
}

TEST(ResultIo, JsonHasTheFieldsOfTheFormatsDocument) {
  TempDir tmp;
  const CalibrationResult r = sample_result();
  ASSERT_TRUE(write_json(tmp.file("c.json"), r).ok());
  const nlohmann::json j = nlohmann::json::parse(read_text(tmp.file("c.json")));
  EXPECT_EQ(j["camcalib_version"], kVersion);
  EXPECT_EQ(j["model"], "pinhole-radtan");
  EXPECT_EQ(j["image_width"], 640);
  EXPECT_EQ(j["image_height"], 480);
  EXPECT_EQ(j["intrinsics"]["fx"].get<double>(), r.camera.intrinsics().fx);
  EXPECT_EQ(j["intrinsics"]["skew"].get<double>(), 0.1 + 0.2);
  EXPECT_EQ(j["distortion"]["p2"].get<double>(), -1.0 / 3.0 * 1e-3);
  EXPECT_EQ(j["distortion"]["k3"].get<double>(), r.camera.distortion().k3);
  EXPECT_EQ(j["estimated"], nlohmann::json::parse(
                                R"(["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"])"));
  ASSERT_EQ(j["std_dev"].size(), 9u);  // One per estimated parameter.
  EXPECT_FALSE(j["std_dev"].contains("skew"));
  EXPECT_EQ(j["std_dev"]["k3"].get<double>(), r.std_dev[kK3]);
  EXPECT_EQ(j["rms_px"].get<double>(), r.rms_px);
  EXPECT_EQ(j["points"], 108);  // Of the used views, outliers included.
  EXPECT_EQ(j["inliers"], 106);
  EXPECT_EQ(j["outliers"], 2);
  EXPECT_EQ(j["pixel_noise_px"].get<double>(), r.pixel_noise_px);
  EXPECT_EQ(j["robust_sigma_px"].get<double>(), r.robust_sigma_px);
  ASSERT_EQ(j["views"].size(), 3u);
  const nlohmann::json& v0 = j["views"][0];
  EXPECT_EQ(v0["name"], "left01.txt");
  EXPECT_EQ(v0["points"], 54);
  EXPECT_EQ(v0["outliers"], 0);
  EXPECT_EQ(v0["inliers"], 54);
  EXPECT_EQ(j["views"][2]["outliers"], 2);
  EXPECT_EQ(j["views"][2]["inliers"], 52);
  EXPECT_EQ(v0["rms_px"].get<double>(), r.views[0].rms_px);
  ASSERT_EQ(v0["rvec"].size(), 3u);
  ASSERT_EQ(v0["tvec"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(v0["rvec"][i].get<double>(), r.views[0].T_cam_board.rvec()[i]);
    EXPECT_EQ(v0["tvec"][i].get<double>(), r.views[0].T_cam_board.translation()[i]);
  }
  EXPECT_FALSE(v0.contains("used"));
  // A rejected view keeps its place, says why and has no pose.
  EXPECT_EQ(j["views"][1]["used"], false);
  EXPECT_EQ(j["views"][1]["problem"], "collinear points");
  EXPECT_TRUE(j["views"][1]["rvec"].is_null());
  EXPECT_EQ(j["solver"]["iterations"], 10);
  EXPECT_EQ(j["solver"]["converged"], true);
  EXPECT_EQ(j["solver"]["initial_rms_px"].get<double>(), r.initial_rms_px);
  EXPECT_EQ(j["solver"]["seconds"].get<double>(), 0.0123);
}

TEST(ResultIo, JsonWritesNullForAnUnknownImageSize) {
  TempDir tmp;
  ASSERT_TRUE(write_json(tmp.file("c.json"), sample_result(false)).ok());
  const nlohmann::json j = nlohmann::json::parse(read_text(tmp.file("c.json")));
  EXPECT_TRUE(j["image_width"].is_null());
  EXPECT_TRUE(j["image_height"].is_null());
  const CalibrationFile back = read_calibration(tmp.file("c.json"));
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.camera.image_width(), 0);
}

TEST(ResultIo, JsonRoundTripsBitExactly) {
  TempDir tmp;
  const CalibrationResult r = sample_result();
  ASSERT_TRUE(write_json(tmp.file("c.json"), r).ok());
  const CalibrationFile back = read_calibration(tmp.file("c.json"));
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.format, ResultFormat::kJson);
  EXPECT_EQ(back.camera.params(), r.camera.params());
  EXPECT_EQ(back.camera.image_width(), 640);
  EXPECT_EQ(back.camera.image_height(), 480);
}

// "projection_uncertainty" reads back as the grid that was written (calib_app compare
// weights with it); null or absent is no grid; a malformed one is an error naming the key.
TEST(ResultIo, ProjectionUncertaintyGridReadsBackAndMalformedOnesAreErrors) {
  testing::SyntheticOptions board;
  board.num_views = 8;
  board.noise_px = 0.3;
  const Camera truth = testing::default_synthetic_camera();
  CalibrationOptions options;
  options.image_width = truth.image_width();
  options.image_height = truth.image_height();
  const CalibrationResult r = calibrate(testing::make_scene(truth, board).views, options);
  ASSERT_TRUE(r.ok()) << r.message;
  TempDir tmp;
  ASSERT_TRUE(write_json(tmp.file("c.json"), r).ok());
  const CalibrationFile back = read_calibration(tmp.file("c.json"));
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  ASSERT_TRUE(back.projection_uncertainty.has_value());
  const UncertaintyGrid written = projection_uncertainty_grid(r);
  EXPECT_TRUE(std::isinf(back.projection_uncertainty->distance));
  EXPECT_EQ(back.projection_uncertainty->step_px, written.step_px);
  EXPECT_EQ(back.projection_uncertainty->columns, written.columns);
  EXPECT_EQ(back.projection_uncertainty->rows, written.rows);
  EXPECT_EQ(back.projection_uncertainty->values_px, written.values_px);
  const nlohmann::json good = nlohmann::json::parse(read_text(tmp.file("c.json")));
  const auto read_with = [&](const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json j = good;
    change(j);
    write_text(tmp.file("d.json"), j.dump(2));
    return read_calibration(tmp.file("d.json"));
  };
  for (const bool remove : {false, true}) {  // null, or no key: no grid, the camera all the same
    const CalibrationFile none = read_with([&](nlohmann::json& j) {
      if (remove) j.erase("projection_uncertainty"); else j["projection_uncertainty"] = nullptr;
    });
    ASSERT_TRUE(none.ok()) << none.error->to_string();
    EXPECT_FALSE(none.projection_uncertainty.has_value());
    EXPECT_EQ(none.camera.params(), back.camera.params());
  }
  const CalibrationFile at = read_with([](nlohmann::json& j) { j["projection_uncertainty"]["distance"] = 2.5; });
  ASSERT_TRUE(at.ok());
  EXPECT_EQ(at.projection_uncertainty->distance, 2.5);
  const CalibrationFile with_null = read_with([](nlohmann::json& j) { j["projection_uncertainty"]["values_px"][3] = nullptr; });
  ASSERT_TRUE(with_null.ok());
  EXPECT_EQ(with_null.projection_uncertainty->values_px[3], -1.0);
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> bad = {
      {[](nlohmann::json& j) { j["projection_uncertainty"] = 3; }, "is not an object or null"},
      {[](nlohmann::json& j) { j["projection_uncertainty"].erase("distance"); }, "missing \"distance\""},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["distance"] = -1.0; }, "\"distance\" is not a positive number"},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["step_px"] = 0; }, "\"step_px\" is not a whole number"},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["columns"] = 2.5; }, "\"columns\" is not a whole number"},
      {[](nlohmann::json& j) { j["projection_uncertainty"].erase("rows"); }, "\"rows\" is not a whole number"},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["values_px"].erase(0); }, "\"values_px\" is not an array of columns x rows"},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["values_px"][0] = -0.5; }, "\"values_px\" holds a value that is not a number >= 0"},
      {[](nlohmann::json& j) { j["projection_uncertainty"]["values_px"][0] = "0.1"; }, "\"values_px\" holds a value that is not a number >= 0"},
  };
  for (const auto& [change, message] : bad) {
    const CalibrationFile broken = read_with(change);
    ASSERT_FALSE(broken.ok()) << message;
    EXPECT_NE(broken.error->message.find("\"projection_uncertainty\": " + message), std::string::npos)
        << broken.error->to_string();
    EXPECT_GT(broken.error->line, 0) << broken.error->to_string();
    EXPECT_EQ(broken.error->to_string().find('\n'), std::string::npos);
  }
}

TEST(ResultIo, OpenCvYamlReadsBackWithFileStorage) {
  TempDir tmp;
  const CalibrationResult r = sample_result();
  for (const char* name : {"c.yaml", "c.yml", "c.xml"}) {
    const std::string path = tmp.file(name);
    ASSERT_TRUE(write_opencv_yaml(path, r).ok()) << name;
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << name;
    cv::Mat K, D, per_view, extrinsics;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    fs["per_view_reprojection_errors"] >> per_view;
    fs["extrinsic_parameters"] >> extrinsics;
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
    EXPECT_EQ(static_cast<int>(fs["image_height"]), 480);
    EXPECT_EQ(static_cast<int>(fs["nr_of_frames"]), 2);  // The used views.
    EXPECT_EQ(static_cast<double>(fs["avg_reprojection_error"]), r.rms_px);
    ASSERT_EQ(K.rows, 3);
    ASSERT_EQ(K.cols, 3);
    ASSERT_EQ(K.type(), CV_64F);
    const Eigen::Matrix3d K_expected = r.camera.K();
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(K.at<double>(i, k), K_expected(i, k)) << name;
    }
    ASSERT_EQ(D.total(), 5u);
    const Distortion d = r.camera.distortion();
    const double expected[5] = {d.k1, d.k2, d.p1, d.p2, d.k3};  // OpenCV's order.
    for (int i = 0; i < 5; ++i) EXPECT_EQ(D.at<double>(i), expected[i]) << name << " " << i;
    ASSERT_EQ(per_view.rows, 2);
    EXPECT_EQ(per_view.at<double>(1), r.views[2].rms_px);
    ASSERT_EQ(extrinsics.rows, 2);
    ASSERT_EQ(extrinsics.cols, 6);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(extrinsics.at<double>(1, i), r.views[2].T_cam_board.rvec()[i]);
      EXPECT_EQ(extrinsics.at<double>(1, 3 + i), r.views[2].T_cam_board.translation()[i]);
    }
    const CalibrationFile back = read_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error->to_string();
    EXPECT_EQ(back.format, ResultFormat::kOpenCv);
    EXPECT_EQ(back.camera.params(), r.camera.params()) << name;
    EXPECT_EQ(back.camera.image_width(), 640);
  }
  EXPECT_THAT(read_text(tmp.file("c.xml")), HasSubstr("<?xml"));
  EXPECT_THAT(read_text(tmp.file("c.yaml")), HasSubstr("%YAML:1.0"));
}

TEST(ResultIo, OpenCvYamlWithoutImageSizeLeavesItOut) {
  TempDir tmp;
  ASSERT_TRUE(write_opencv_yaml(tmp.file("c.yaml"), sample_result(false)).ok());
  const std::string text = read_text(tmp.file("c.yaml"));
  EXPECT_THAT(text, Not(HasSubstr("image_width:")));
  EXPECT_THAT(text, HasSubstr("# image size unknown"));
  cv::FileStorage fs(tmp.file("c.yaml"), cv::FileStorage::READ);
  EXPECT_TRUE(fs["image_width"].empty());
  const CalibrationFile back = read_calibration(tmp.file("c.yaml"));
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.camera.image_width(), 0);
}

// The precision the OpenCV writer relies on: cv::FileStorage writes doubles with 17
// significant digits, which read back to the same bits. Random bit patterns cover every
// exponent; a few special values too. (-0.0 is written as "0." and reads back as +0.0,
// equal under ==, which is what a camera parameter needs.)
TEST(ResultIo, FileStorageWritesDoublesThatReadBackExactly) {
  std::mt19937_64 rng(3);
  std::vector<double> values = {0.1 + 0.2, 1.0 / 3.0, 5e-324, 2.2250738585072014e-308,
                                1.7976931348623157e308, 536.0, -1e-17, 2147483648.5, 1e16};
  while (values.size() < 5000) {
    const std::uint64_t bits = rng();
    double value;
    std::memcpy(&value, &bits, sizeof value);
    if (std::isfinite(value)) values.push_back(value);
  }
  for (const bool xml : {false, true}) {
    cv::FileStorage out(xml ? ".xml" : ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    cv::Mat m(static_cast<int>(values.size()), 1, CV_64F, values.data());
    out << "m" << m;
    out << "scalar" << values[0];
    const std::string text = out.releaseAndGetString();
    cv::FileStorage in(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    cv::Mat back;
    in["m"] >> back;
    ASSERT_EQ(back.rows, m.rows);
    int mismatches = 0;
    for (int i = 0; i < m.rows; ++i) {
      mismatches += std::memcmp(&back.at<double>(i), &values[i], sizeof(double)) != 0;
    }
    EXPECT_EQ(mismatches, 0) << (xml ? "xml" : "yaml");
    EXPECT_EQ(static_cast<double>(in["scalar"]), values[0]);
  }
}

TEST(ResultIo, RosYamlHasEveryRequiredField) {
  TempDir tmp;
  const CalibrationResult r = sample_result();
  ResultFileOptions options;
  options.camera_name = "left_camera";
  ASSERT_TRUE(write_ros_yaml(tmp.file("ros.yaml"), r, options).ok());
  const std::string text = read_text(tmp.file("ros.yaml"));
  // Plain YAML as the ROS camera_calibration_parsers write it, no OpenCV directive; the
  // comments first.
  EXPECT_EQ(text.rfind("# camcalib ", 0), 0u);
  EXPECT_THAT(text, Not(HasSubstr("%YAML")));
  for (const char* line :
       {"\nimage_width: 640\n", "\nimage_height: 480\n", "\ncamera_name: left_camera\n", "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [",
        "\ndistortion_model: plumb_bob\n", "\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [",
        "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n",
        "\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: ["}) {
    EXPECT_THAT(text, HasSubstr(line));
  }
  // The numbers, read with a YAML reader (FileStorage, given the directive it wants).
  cv::FileStorage fs("%YAML:1.0\n---\n" + text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  std::vector<double> K, D, R, P;
  fs["camera_matrix"]["data"] >> K;
  fs["distortion_coefficients"]["data"] >> D;
  fs["rectification_matrix"]["data"] >> R;
  fs["projection_matrix"]["data"] >> P;
  ASSERT_EQ(K.size(), 9u);
  ASSERT_EQ(D.size(), 5u);
  ASSERT_EQ(R.size(), 9u);
  ASSERT_EQ(P.size(), 12u);
  const Intrinsics I = r.camera.intrinsics();
  EXPECT_EQ(K, (std::vector<double>{I.fx, I.skew, I.cx, 0, I.fy, I.cy, 0, 0, 1}));
  const Distortion d = r.camera.distortion();
  EXPECT_EQ(D, (std::vector<double>{d.k1, d.k2, d.p1, d.p2, d.k3}));
  const CalibrationFile back = read_calibration(tmp.file("ros.yaml"));
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.format, ResultFormat::kRos);
  EXPECT_EQ(back.camera.params(), r.camera.params());
  EXPECT_EQ(back.camera.image_height(), 480);
}

TEST(ResultIo, RosCameraNameIsQuotedWhenItIsNotAPlainWord) {
  TempDir tmp;
  ResultFileOptions options;
  options.camera_name = "my cam: \"left\"";
  ASSERT_TRUE(write_ros_yaml(tmp.file("ros.yaml"), sample_result(), options).ok());
  EXPECT_THAT(read_text(tmp.file("ros.yaml")), HasSubstr("camera_name: \"my cam: \\\"left\\\"\"\n"));
}

TEST(ResultIo, RosNeedsTheImageSizeAndWritesNothingWithout) {
  TempDir tmp;
  const IoStatus status = write_ros_yaml(tmp.file("ros.yaml"), sample_result(false));
  ASSERT_FALSE(status.ok());
  EXPECT_THAT(status.error->message, HasSubstr("image size"));
  EXPECT_EQ(status.error->file, tmp.file("ros.yaml"));
  EXPECT_FALSE(std::filesystem::exists(tmp.file("ros.yaml")));
}

TEST(ResultIo, WritesReplaceAtomicallyAndFailuresLeaveNothing) {
  TempDir tmp;
  const std::string path = tmp.file("c.json");
  write_text(path, "old contents");
  ASSERT_TRUE(write_json(path, sample_result()).ok());
  EXPECT_THAT(read_text(path), HasSubstr("pinhole-radtan"));
  // Only the result itself is left: no temporary files.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path()),
                          std::filesystem::directory_iterator()),
            1);
  const IoStatus no_dir = write_json(tmp.file("missing/c.json"), sample_result());
  ASSERT_FALSE(no_dir.ok());
  EXPECT_EQ(no_dir.error->file, tmp.file("missing/c.json"));
  // A directory in the way: the rename fails and the temporary is removed.
  std::filesystem::create_directory(tmp.file("taken.yaml"));
  EXPECT_FALSE(write_opencv_yaml(tmp.file("taken.yaml"), sample_result()).ok());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path()),
                          std::filesystem::directory_iterator()),
            2);
}

TEST(ResultIo, ReadCalibrationReportsBadFilesWithoutThrowing) {
  TempDir tmp;
  struct Case {
    const char* name;
    std::string text;
    const char* message;
    int line;
  };
  const std::vector<Case> cases = {
      {"missing.json", "", "cannot open", 0},
      {"empty.json", "  \n", "empty file", 0},
      {"broken.json", "{\n  \"intrinsics\": {\n    \"fx\": 1,,\n", "invalid JSON", 3},
      {"nofx.json", R"({"model": "kb4", "intrinsics": {"fy": 1, "cx": 0, "cy": 0}})",
       "missing \"intrinsics.fx\"", 1},
      {"text.json", "{\"model\": \"kb4\",\n \"intrinsics\": {\"fx\": \"500\", \"fy\": 1}}",
       "\"intrinsics.fx\" is not a finite number", 2},
      {"model.json", R"({"model": "fisheye", "intrinsics": {}})", "pinhole-radtan", 1},
      {"junk.yaml", "\x01\x02: [[[\n{{{", "cannot parse", 0},
      {"nok.yaml", "%YAML:1.0\n---\nimage_width: 3\n", "no camera_matrix", 0},
      {"badk.yaml",
       "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
       "   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 2. ]\n",
       "not [fx skew cx", 0},
      {"prism.yaml",
       "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
       "   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
       "distortion_coefficients: !!opencv-matrix\n   rows: 12\n   cols: 1\n   dt: d\n"
       "   data: [ 0., 0., 0., 0., 0., 0.5, 0., 0., 0., 0.25, 0., 0. ]\n",
       "distortion coefficient 9 (s2) is not zero: no camcalib model has it", 0},
  };
  for (const Case& c : cases) {
    const std::string path = tmp.file(c.name);
    if (std::string(c.name) != "missing.json") write_text(path, c.text);
    const CalibrationFile file = read_calibration(path);
    ASSERT_FALSE(file.ok()) << c.name;
    EXPECT_EQ(file.error->file, path);
    EXPECT_EQ(file.error->line, c.line) << c.name << ": " << file.error->message;
    EXPECT_THAT(file.error->message, HasSubstr(c.message)) << c.name;
    EXPECT_EQ(file.error->message.find('\n'), std::string::npos) << c.name;
  }
}

TEST(ResultIo, ReadsOpenCvFilesWithFourAndEightCoefficients) {
  TempDir tmp;
  const std::string path = tmp.file("cv.yaml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 960;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 1000, 0.5, 640, 0, 995, 478, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 8) << -0.2, 0.1, 0.001, -0.002, 0.03, 0, 0, 0);
  }
  const CalibrationFile eight = read_calibration(path);
  ASSERT_TRUE(eight.ok()) << eight.error->to_string();
  EXPECT_EQ(eight.camera.intrinsics().skew, 0.5);
  EXPECT_EQ(eight.camera.distortion().p2, -0.002);
  EXPECT_EQ(eight.camera.distortion().k3, 0.03);
  EXPECT_EQ(eight.camera.image_width(), 1280);
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 1000, 0, 640, 0, 995, 478, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(4, 1) << -0.2, 0.1, 0.001, -0.002);
  }
  const CalibrationFile four = read_calibration(path);
  ASSERT_TRUE(four.ok()) << four.error->to_string();
  EXPECT_EQ(four.camera.distortion().k3, 0.0);
  EXPECT_EQ(four.camera.distortion().k2, 0.1);
  EXPECT_EQ(four.camera.image_width(), 0);
}


// ---- every model in every format ---------------------------------------------------------

TEST(ResultIoModels, JsonNamesEveryParameterAndRoundTripsBitExactlyForEveryModel) {
  TempDir tmp;
  ASSERT_EQ(all_models().size(), 5u);  // A new model gets its sample_camera() entry.
  for (const ModelInfo& info : all_models()) {
    SCOPED_TRACE(info.name);
    const CalibrationResult r = sample_result_with(sample_camera(info.id, 0.1 + 0.2));
    const std::string path = tmp.file(info.name + ".json");
    ASSERT_TRUE(write_json(path, r).ok());
    // ordered_json: in the order of the file.
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(read_text(path));
    EXPECT_EQ(j["model"], info.name);
    std::vector<std::string> intrinsics, distortion, std_dev;
    for (const auto& [key, value] : j["intrinsics"].items()) intrinsics.push_back(key);
    for (const auto& [key, value] : j["distortion"].items()) distortion.push_back(key);
    for (const auto& [key, value] : j["std_dev"].items()) std_dev.push_back(key);
    EXPECT_EQ(intrinsics, (std::vector<std::string>{"fx", "fy", "cx", "cy", "skew"}));
    EXPECT_EQ(distortion, file_order(info));
    for (const std::string& name : distortion) {
      EXPECT_EQ(j["distortion"][name].get<double>(), r.camera.params()[info.index_of(name)]);
    }
    EXPECT_EQ(std_dev, j["estimated"].get<std::vector<std::string>>());
    EXPECT_EQ(std_dev.size(), static_cast<std::size_t>(info.num_params));

    const CalibrationFile back = read_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error->to_string();
    EXPECT_EQ(back.camera.model(), info.id);
    EXPECT_EQ(back.camera.params(), r.camera.params());
    EXPECT_EQ(back.camera.image_width(), 640);
  }
}

TEST(ResultIoModels, JsonErrorsNameTheKeyAndItsLine) {
  TempDir tmp;
  struct Case {
    const char* name;
    std::string text;
    std::string message;
    int line;
  };
  const std::string intrinsics = "  \"intrinsics\": {\"fx\": 500, \"fy\": 500, \"cx\": 320, \"cy\": 240, \"skew\": 0},\n";
  const std::vector<Case> cases = {
      {"no_model", "{\n" + intrinsics + "  \"distortion\": {}\n}\n", "missing \"model\" (one of pinhole-radtan, opencv8, kb4, ds, eucm)", 0},
      {"rig", "{\n  \"cameras\": [\n    {\"name\": \"left\"}\n  ]\n}\n",
       "a rig calibration (\"cameras\", calib_app rig's JSON), not one camera's: give a "
       "camera's own file (calib_app rig --format ros writes one per camera)", 2},
      {"unknown_model", "{\n  \"model\": \"fisheye\",\n" + intrinsics + "  \"distortion\": {}\n}\n",
       "\"model\": \"fisheye\" is not one of pinhole-radtan, opencv8, kb4, ds, eucm", 2},
      {"foreign_coefficient",
       "{\n  \"model\": \"kb4\",\n" + intrinsics +
           "  \"distortion\": {\n    \"k1\": 0, \"k2\": 0,\n    \"p1\": 0, \"k3\": 0, \"k4\": 0}\n}\n",
       "\"distortion.p1\" is not a coefficient of the kb4 model (its coefficients: k1, k2, k3, k4)", 6},
      {"missing_coefficient",
       "{\n  \"model\": \"eucm\",\n" + intrinsics + "  \"distortion\": {\"alpha\": 0.5}\n}\n",
       "missing \"distortion.beta\"", 4},
      {"invalid_coefficient",
       "{\n  \"model\": \"ds\",\n" + intrinsics + "  \"distortion\": {\n    \"xi\": 0.1,\n    \"alpha\": 1.5\n  }\n}\n",
       "\"distortion.alpha\" = 1.5 is not valid for the ds model", 6},
      {"invalid_eucm",
       "{\n  \"model\": \"eucm\",\n" + intrinsics + "  \"distortion\": {\"alpha\": 0.5,\n \"beta\": -1}\n}\n",
       "\"distortion.beta\" = -1 is not valid for the eucm model", 5},
      {"no_distortion", "{\n  \"model\": \"pinhole-radtan\",\n" + intrinsics + "  \"rms_px\": 1\n}\n",
       "missing object \"distortion\" (k1, k2, k3, p1, p2)", 0},
      {"unknown_intrinsic",
       "{\n  \"model\": \"kb4\",\n  \"intrinsics\": {\"fx\": 1, \"fy\": 1,\n \"fu\": 1}\n}\n",
       "\"intrinsics.fu\" is not one of fx, fy, cx, cy, skew", 4},
      {"negative_fy",
       "{\n  \"model\": \"ds\",\n  \"intrinsics\": {\"fx\": 500,\n \"fy\": -500, \"cx\": 320, "
       "\"cy\": 240, \"skew\": 0},\n  \"distortion\": {\"xi\": 0, \"alpha\": 0.5}\n}\n",
       "\"intrinsics.fy\" = -500 is not positive", 4},
      {"missing_skew",
       "{\n  \"model\": \"ds\",\n  \"intrinsics\": {\"fx\": 500, \"fy\": 500, \"cx\": 320, "
       "\"cy\": 240},\n  \"distortion\": {\"xi\": 0, \"alpha\": 0.5}\n}\n",
       "missing \"intrinsics.skew\"", 3},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = tmp.file(std::string(c.name) + ".json");
    write_text(path, c.text);
    const CalibrationFile file = read_calibration(path);
    ASSERT_FALSE(file.ok());
    EXPECT_EQ(file.error->message, c.message);
    EXPECT_EQ(file.error->line, c.line);
    EXPECT_EQ(file.error->file, path);
  }
}

TEST(ResultIoModels, OpenCvFilesHoldEachModelInItsOpenCvOrderAndReadBack) {
  TempDir tmp;
  for (const ModelInfo& info : all_models()) {
    SCOPED_TRACE(info.name);
    const CalibrationResult r = sample_result_with(sample_camera(info.id));
    for (const char* ext : {".yaml", ".xml"}) {
      const std::string path = tmp.file(info.name + ext);
      std::vector<std::string> warnings = {"stale"};
      ASSERT_TRUE(write_opencv_yaml(path, r, {}, &warnings).ok());
      EXPECT_TRUE(warnings.empty());  // Skew 0: nothing OpenCV would not see.
      cv::FileStorage fs(path, cv::FileStorage::READ);
      ASSERT_TRUE(fs.isOpened());
      EXPECT_EQ(static_cast<std::string>(fs["distortion_model"]), info.name);
      cv::Mat D;
      fs["distortion_coefficients"] >> D;
      const std::vector<std::string> order = file_order(info);
      ASSERT_EQ(D.total(), order.size());
      for (std::size_t i = 0; i < order.size(); ++i) {
        EXPECT_EQ(D.at<double>(static_cast<int>(i)), r.camera.params()[info.index_of(order[i])])
            << order[i];
      }
      const CalibrationFile back = read_calibration(path);
      ASSERT_TRUE(back.ok()) << back.error->to_string();
      EXPECT_EQ(back.format, ResultFormat::kOpenCv);
      EXPECT_EQ(back.camera.model(), info.id);
      EXPECT_EQ(back.camera.params(), r.camera.params());
    }
  }
  // The counts OpenCV's functions take: 5 (plumb_bob), 8 (CALIB_RATIONAL_MODEL), 4
  // (cv::fisheye).
  EXPECT_EQ(storage_matrix(read_text(tmp.file("pinhole-radtan.yaml")), "distortion_coefficients").total(), 5u);
  EXPECT_EQ(storage_matrix(read_text(tmp.file("opencv8.yaml")), "distortion_coefficients").total(), 8u);
  EXPECT_EQ(storage_matrix(read_text(tmp.file("kb4.yaml")), "distortion_coefficients").total(), 4u);
}

// What a program that knows only OpenCV gets from the file: K and D, given to OpenCV's
// own projection (cv::projectPoints for the standard vector, cv::fisheye::projectPoints
// for kb4), give camcalib's pixels.
TEST(ResultIoModels, OpenCvsFunctionsTakeTheFilesNumbers) {
  TempDir tmp;
  for (const CameraModel model : {CameraModel::kPinholeRadtan, CameraModel::kOpencv8, CameraModel::kKb4}) {
    const Camera camera = sample_camera(model);
    SCOPED_TRACE(camera.model_name());
    const std::string path = tmp.file("c.yaml");
    ASSERT_TRUE(write_opencv_yaml(path, sample_result_with(camera)).ok());
    cv::FileStorage fs(path, cv::FileStorage::READ);
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    const std::vector<cv::Point3d> points = test_points();
    std::vector<cv::Point2d> pixels;
    const cv::Vec3d zero(0, 0, 0);
    if (model == CameraModel::kKb4) {
      cv::fisheye::projectPoints(points, pixels, zero, zero, K, D);
    } else {
      cv::projectPoints(points, zero, zero, K, D, pixels);
    }
    ASSERT_EQ(pixels.size(), points.size());
    int compared = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d ours;
      if (!camera.project(Eigen::Vector3d(points[i].x, points[i].y, points[i].z), &ours)) continue;
      ++compared;
      EXPECT_NEAR(pixels[i].x, ours.x(), 1e-9);
      EXPECT_NEAR(pixels[i].y, ours.y(), 1e-9);
    }
    EXPECT_GT(compared, 100);
  }
}

TEST(ResultIoModels, OpenCvFilesWithoutDistortionModelAreTheStandardVector) {
  TempDir tmp;
  const std::string path = tmp.file("cv.yaml");
  const auto write = [&](std::vector<double> d) {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 1000, 0, 640, 0, 995, 478, 0, 0, 1);
    fs << "distortion_coefficients" << cv::Mat(d, true);
  };
  // 8 with k4..k6 zero, 12 and 14 with the rest zero: pinhole-radtan.
  for (std::size_t n : {4u, 5u, 8u, 12u, 14u}) {
    std::vector<double> d(n, 0.0);
    d[0] = -0.2;
    d[3] = 0.002;
    if (n > 4) d[4] = 0.03;
    write(d);
    const CalibrationFile file = read_calibration(path);
    ASSERT_TRUE(file.ok()) << n << ": " << file.error->to_string();
    EXPECT_EQ(file.camera.model(), CameraModel::kPinholeRadtan) << n;
    EXPECT_EQ(file.camera.distortion().p2, 0.002);
    EXPECT_EQ(file.camera.distortion().k3, n > 4 ? 0.03 : 0.0);
  }
  // A non-zero k4, k5 or k6: opencv8, in OpenCV's order.
  for (std::size_t n : {8u, 12u, 14u}) {
    std::vector<double> d(n, 0.0);
    d[0] = -0.2;
    d[4] = 0.03;
    d[7] = 0.007;  // k6
    write(d);
    const CalibrationFile file = read_calibration(path);
    ASSERT_TRUE(file.ok()) << n << ": " << file.error->to_string();
    EXPECT_EQ(file.camera.model(), CameraModel::kOpencv8) << n;
    EXPECT_EQ(file.camera.params()[file.camera.param_index("k6")], 0.007);
    EXPECT_EQ(file.camera.params()[file.camera.param_index("k3")], 0.03);
  }
  write({0.1, 0.2, 0.3, 0.4, 0.5, 0.6});
  EXPECT_THAT(read_calibration(path).error->message, HasSubstr("has 6 elements, expected 4, 5, 8, 12 or 14"));
  std::vector<double> tilt(14, 0.0);
  tilt[13] = 0.01;
  write(tilt);
  EXPECT_THAT(read_calibration(path).error->message,
              HasSubstr("distortion coefficient 13 (tauY) is not zero: no camcalib model has it"));
}

TEST(ResultIoModels, DistortionModelDecidesAndItsCountIsChecked) {
  TempDir tmp;
  const auto file = [&](const std::string& model, const std::string& data, int n) {
    const std::string path = tmp.file("m.yaml");
    write_text(path, "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                     "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
                     "distortion_model: " + model + "\n"
                     "distortion_coefficients: !!opencv-matrix\n   rows: " + std::to_string(n) +
                     "\n   cols: 1\n   dt: d\n   data: [ " + data + " ]\n");
    return read_calibration(path);
  };
  // Four numbers are kb4's k1..k4 when distortion_model says so, k1 k2 p1 p2 otherwise.
  const CalibrationFile kb4 = file("kb4", "0.1, 0.2, 0.3, 0.4", 4);
  ASSERT_TRUE(kb4.ok()) << kb4.error->to_string();
  EXPECT_EQ(kb4.camera.model(), CameraModel::kKb4);
  EXPECT_EQ(kb4.camera.params()[kb4.camera.param_index("k3")], 0.3);
  const CalibrationFile equidistant = file("equidistant", "0.1, 0.2, 0.3, 0.4", 4);  // ROS' name.
  ASSERT_TRUE(equidistant.ok());
  EXPECT_EQ(equidistant.camera.params(), kb4.camera.params());
  const CalibrationFile radtan = file("pinhole-radtan", "0.1, 0.2, 0.3, 0.4", 4);
  ASSERT_TRUE(radtan.ok());
  EXPECT_EQ(radtan.camera.distortion().p1, 0.3);
  const CalibrationFile ds = file("ds", "-0.2, 0.6", 2);
  ASSERT_TRUE(ds.ok()) << ds.error->to_string();
  EXPECT_EQ(ds.camera.params()[ds.camera.param_index("alpha")], 0.6);

  EXPECT_EQ(file("kb4", "0.1, 0.2, 0.3, 0.4, 0.5", 5).error->message,
            "distortion_coefficients has 5 elements, but the kb4 model has 4 (k1 k2 k3 k4)");
  EXPECT_EQ(file("plumb_bob", "0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0., 0.", 8).error->message,
            "distortion coefficient 5 (k4) is not zero, but the pinhole-radtan model "
            "(distortion_model plumb_bob) has no k4");
  EXPECT_THAT(file("fisheye", "0.1, 0.2, 0.3, 0.4", 4).error->message,
              HasSubstr("distortion_model 'fisheye' is not a camcalib model (pinhole-radtan, "
                        "opencv8, kb4, ds, eucm) or a ROS one (plumb_bob (pinhole-radtan), "
                        "rational_polynomial (opencv8), equidistant (kb4))"));
  EXPECT_EQ(file("ds", "0.1, 1.5", 2).error->message, "alpha = 1.5 is not valid for the ds model");
}

TEST(ResultIoModels, RosFilesForEveryModelROSHas) {
  TempDir tmp;
  for (const ModelInfo& info : all_models()) {
    SCOPED_TRACE(info.name);
    const CalibrationResult r = sample_result_with(sample_camera(info.id));
    const std::string path = tmp.file(info.name + "_info.yaml");
    const IoStatus status = write_ros_yaml(path, r);
    if (info.ros_distortion_model.empty()) {
      ASSERT_FALSE(status.ok());
      EXPECT_EQ(status.error->message, "ROS camera_info has no distortion_model for the " + info.name +
                                           " model (ROS has plumb_bob (pinhole-radtan), "
                                           "rational_polynomial (opencv8), equidistant (kb4)); "
                                           "--format kalibr or json write it");
      EXPECT_FALSE(std::filesystem::exists(path));
      continue;
    }
    ASSERT_TRUE(status.ok()) << status.error->to_string();
    const std::string text = read_text(path);
    EXPECT_THAT(text, HasSubstr("\ndistortion_model: " + info.ros_distortion_model + "\n"));
    EXPECT_THAT(text, HasSubstr("distortion_coefficients:\n  rows: 1\n  cols: " +
                                std::to_string(info.opencv_order.size()) + "\n"));
    const CalibrationFile back = read_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error->to_string();
    EXPECT_EQ(back.format, ResultFormat::kRos);
    EXPECT_EQ(back.camera.model(), info.id);
    EXPECT_EQ(back.camera.params(), r.camera.params());
  }
}

// Issue 14: P is the new camera matrix ROS' camera_calibration writes (alpha 0), not
// [K | 0]; for the fisheye model cv::fisheye's estimate with balance 0.
TEST(ResultIoModels, RosProjectionMatrixIsOpenCvsNewCameraMatrix) {
  TempDir tmp;
  for (const CameraModel model : {CameraModel::kPinholeRadtan, CameraModel::kOpencv8, CameraModel::kKb4}) {
    const Camera camera = sample_camera(model);
    SCOPED_TRACE(camera.model_name());
    const std::string path = tmp.file("info.yaml");
    ASSERT_TRUE(write_ros_yaml(path, sample_result_with(camera)).ok());
    cv::FileStorage fs("%YAML:1.0\n---\n" + read_text(path), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    std::vector<double> K, D, P;
    fs["camera_matrix"]["data"] >> K;
    fs["distortion_coefficients"]["data"] >> D;
    fs["projection_matrix"]["data"] >> P;
    ASSERT_EQ(P.size(), 12u);
    const cv::Mat K_mat = cv::Mat(K, true).reshape(1, 3);
    const cv::Size size(640, 480);
    cv::Mat expected;
    if (model == CameraModel::kKb4) {
      cv::fisheye::estimateNewCameraMatrixForUndistortRectify(K_mat, cv::Mat(D, true), size,
                                                              cv::Matx33d::eye(), expected, 0.0);
    } else {
      expected = cv::getOptimalNewCameraMatrix(K_mat, cv::Mat(D, true), size, 0.0);
    }
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) EXPECT_EQ(P[row * 4 + col], expected.at<double>(row, col));
      EXPECT_EQ(P[row * 4 + 3], 0.0);
    }
    // Not [K | 0]: the distortion changes the focal length of the undistorted image.
    EXPECT_NE(P[0], K[0]);
  }
}

TEST(ResultIoModels, SkewInOpenCvAndRosFilesIsAWarning) {
  TempDir tmp;
  const CalibrationResult r = sample_result();  // skew 0.3
  std::vector<std::string> warnings;
  ASSERT_TRUE(write_opencv_yaml(tmp.file("c.yaml"), r, {}, &warnings).ok());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "OpenCV file: skew 0.30000000000000004 px is written in camera_matrix, "
                         "but OpenCV's functions and ROS ignore it (they use fx fy cx cy only)");
  ASSERT_TRUE(write_ros_yaml(tmp.file("r.yaml"), r, {}, &warnings).ok());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("ROS file: skew 0.30000000000000004 px"));
  ASSERT_TRUE(write_result(tmp.file("c.json"), ResultFormat::kJson, r, {}, &warnings).ok());
  EXPECT_TRUE(warnings.empty());
  ASSERT_TRUE(write_ros_yaml(tmp.file("r.yaml"), sample_result_with(sample_camera(CameraModel::kKb4)),
                             {}, &warnings).ok());
  EXPECT_TRUE(warnings.empty());
}

// PyYAML (Kalibr, ROS' Python tools) reads "1e-05" as a string: every number of the
// hand-written YAML files has a '.'.
TEST(ResultIoModels, RosAndKalibrNumbersAreFloatsForPyYaml) {
  TempDir tmp;
  CalibrationResult r = sample_result_with(sample_camera(CameraModel::kKb4));
  CameraParams p = r.camera.params();
  p[r.camera.param_index("k4")] = 1e-05;
  p[kFx] = 500;
  r.camera.set_params(p);
  std::string ros, kalibr;
  ASSERT_TRUE(format_result(ResultFormat::kRos, r, {}, &ros).ok());
  ASSERT_TRUE(format_result(ResultFormat::kKalibr, r, {}, &kalibr).ok());
  EXPECT_THAT(ros, HasSubstr("1.0e-05]"));
  EXPECT_THAT(kalibr, HasSubstr("intrinsics: [500.0, "));
  const std::regex list(R"(\[([^\]]*)\])");
  for (const std::string& text : {ros, kalibr}) {
    for (auto it = std::sregex_iterator(text.begin(), text.end(), list); it != std::sregex_iterator(); ++it) {
      const std::string items = (*it)[1];
      const std::size_t at = static_cast<std::size_t>(it->position());
      if (items.empty() || text.compare(at - 12, 12, "resolution: ") == 0) continue;
      std::stringstream stream(items);
      std::string item;
      while (std::getline(stream, item, ',')) {
        EXPECT_NE(item.find('.'), std::string::npos) << item << " in [" << items << "]";
      }
    }
  }
}

// ---- Kalibr ------------------------------------------------------------------------------

TEST(ResultIoKalibr, CamchainForEveryModelKalibrHasReadsBack) {
  TempDir tmp;
  for (const ModelInfo& info : all_models()) {
    if (info.kalibr_camera_model.empty()) continue;
    SCOPED_TRACE(info.name);
    Camera camera = sample_camera(info.id);
    if (info.index_of("k3") >= 0 && std::find(info.kalibr_distortion.begin(), info.kalibr_distortion.end(), "k3") == info.kalibr_distortion.end()) {
      camera.set_param(info.index_of("k3"), 0.0);  // Kalibr's radtan has no k3.
    }
    const CalibrationResult r = sample_result_with(camera);
    ResultFileOptions options;
    options.camera_name = "left";
    const std::string path = tmp.file(info.name + "_camchain.yaml");
    ASSERT_TRUE(write_kalibr_yaml(path, r, options).ok());
    const std::string text = read_text(path);
    EXPECT_THAT(text, HasSubstr("\ncam0:\n  camera_model: " + info.kalibr_camera_model + "\n"));
    EXPECT_THAT(text, HasSubstr("\n  distortion_model: " + info.kalibr_distortion_model + "\n"));
    EXPECT_THAT(text, HasSubstr("\n  resolution: [640, 480]\n"));
    EXPECT_THAT(text, HasSubstr("\n  rostopic: /left/image_raw\n"));

    // cv::FileStorage reads the file as it is (from its path).
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    const cv::FileNode cam0 = fs["cam0"];
    EXPECT_EQ(static_cast<std::string>(cam0["camera_model"]), info.kalibr_camera_model);
    std::vector<double> intrinsics, coeffs;
    std::vector<int> resolution;
    cam0["intrinsics"] >> intrinsics;
    cam0["distortion_coeffs"] >> coeffs;
    cam0["resolution"] >> resolution;
    ASSERT_EQ(intrinsics.size(), info.kalibr_intrinsics.size());
    ASSERT_EQ(coeffs.size(), info.kalibr_distortion.size());
    for (std::size_t i = 0; i < intrinsics.size(); ++i) {
      EXPECT_EQ(intrinsics[i], camera.params()[info.index_of(info.kalibr_intrinsics[i])]);
    }
    for (std::size_t i = 0; i < coeffs.size(); ++i) {
      EXPECT_EQ(coeffs[i], camera.params()[info.index_of(info.kalibr_distortion[i])]);
    }
    EXPECT_EQ(resolution, (std::vector<int>{640, 480}));

    const CalibrationFile back = read_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error->to_string();
    EXPECT_EQ(back.format, ResultFormat::kKalibr);
    EXPECT_EQ(back.camera.model(), info.id);
    EXPECT_EQ(back.camera.params(), camera.params());
    EXPECT_EQ(back.camera.image_width(), 640);
  }
}

// Kalibr reads its files with PyYAML: the same numbers, as floats (a number PyYAML took
// for a string would stop Kalibr).
TEST(ResultIoKalibr, PyYamlReadsTheSameNumbers) {
  const std::string python = python_with_yaml();
  if (python.empty()) GTEST_SKIP() << "no python3 with PyYAML (import yaml) on this machine";
  TempDir tmp;
  for (const CameraModel model : {CameraModel::kKb4, CameraModel::kDoubleSphere, CameraModel::kEucm}) {
    const Camera camera = sample_camera(model);
    const ModelInfo& info = model_info(model);
    SCOPED_TRACE(info.name);
    const std::string path = tmp.file("camchain.yaml");
    ASSERT_TRUE(write_kalibr_yaml(path, sample_result_with(camera)).ok());
    // One line per list: the values as Python's repr (shortest round trip), or an error.
    const std::string script = tmp.file("read.py");
    write_text(script,
               "import sys, yaml\n"
               "cam = yaml.safe_load(open(sys.argv[1]))['cam0']\n"
               "for key in ('intrinsics', 'distortion_coeffs'):\n"
               "    assert all(type(v) is float for v in cam[key]), (key, cam[key])\n"
               "    print(' '.join(repr(v) for v in cam[key]))\n"
               "assert cam['resolution'] == [640, 480]\n"
               "print(cam['camera_model'], cam['distortion_model'])\n");
    const testing::RunResult run = testing::run_program(python, {script, path}, tmp.path().string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    std::stringstream lines(run.out);
    for (const std::vector<std::string>* names : {&info.kalibr_intrinsics, &info.kalibr_distortion}) {
      std::string line;
      std::getline(lines, line);
      std::stringstream values(line);
      for (const std::string& name : *names) {
        std::string value;
        values >> value;
        EXPECT_EQ(std::strtod(value.c_str(), nullptr), camera.params()[info.index_of(name)]) << name;
      }
    }
    std::string names;
    std::getline(lines, names);
    EXPECT_EQ(names, info.kalibr_camera_model + " " + info.kalibr_distortion_model);
  }
}

TEST(ResultIoKalibr, WhatKalibrCannotHoldIsAClearError) {
  TempDir tmp;
  const std::string path = tmp.file("camchain.yaml");
  const auto error = [&](const CalibrationResult& r) {
    const IoStatus status = write_kalibr_yaml(path, r);
    EXPECT_FALSE(std::filesystem::exists(path));
    return status.ok() ? std::string("(written)") : status.error->message;
  };
  EXPECT_EQ(error(sample_result_with(sample_camera(CameraModel::kOpencv8))),
            "Kalibr has no opencv8 model (Kalibr has pinhole-radtan (pinhole + radtan), kb4 "
            "(pinhole + equidistant), ds (ds + none), eucm (eucm + none))");
  EXPECT_EQ(error(sample_result_with(sample_camera(CameraModel::kPinholeRadtan))),
            "Kalibr's pinhole + radtan model has no k3, which is 0.25231509578829997 in this "
            "camera: calibrate without it (--distortion k1,k2,p1,p2)");
  EXPECT_EQ(error(sample_result_with(sample_camera(CameraModel::kDoubleSphere, 0.5))),
            "Kalibr's ds + none model has no skew, which is 0.5 in this camera: calibrate without it "
            "(without --skew)");
  EXPECT_THAT(error(sample_result_with(sample_camera(CameraModel::kEucm, 0.0, false))),
              HasSubstr("needs the image size"));
}

TEST(ResultIoKalibr, ReadingChecksTheModelAndTheCounts) {
  TempDir tmp;
  const auto read = [&](const std::string& cam0) {
    write_text(tmp.file("c.yaml"), "cam0:\n" + cam0);
    return read_calibration(tmp.file("c.yaml"));
  };
  // As Kalibr writes it (no directive, radtan with four coefficients, keys in any order).
  const CalibrationFile kalibr = read(
      "  cam_overlaps: []\n  camera_model: pinhole\n"
      "  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n"
      "  distortion_model: radtan\n  intrinsics: [458.654, 457.296, 367.215, 248.375]\n"
      "  resolution: [752, 480]\n  rostopic: /cam0/image_raw\n");
  ASSERT_TRUE(kalibr.ok()) << kalibr.error->to_string();
  EXPECT_EQ(kalibr.format, ResultFormat::kKalibr);
  EXPECT_EQ(kalibr.camera.model(), CameraModel::kPinholeRadtan);
  EXPECT_EQ(kalibr.camera.intrinsics().fx, 458.654);
  EXPECT_EQ(kalibr.camera.distortion().p2, 1.76187114e-05);
  EXPECT_EQ(kalibr.camera.distortion().k3, 0.0);
  EXPECT_EQ(kalibr.camera.image_width(), 752);
  EXPECT_THAT(read("  camera_model: omni\n  distortion_model: radtan\n  intrinsics: [1, 2, 3, 4, 5]\n").error->message,
              HasSubstr("cam0: camera_model 'omni' with distortion_model 'radtan' is not a camcalib model"));
  EXPECT_EQ(read("  camera_model: ds\n  distortion_model: none\n  intrinsics: [0.1, 0.5, 400, 400, 320]\n").error->message,
            "cam0.intrinsics has 5 values, but Kalibr's ds + none has 6 (xi alpha fx fy cx cy)");
  EXPECT_EQ(read("  camera_model: pinhole\n  distortion_model: equidistant\n  intrinsics: [400, 400, 320, 240]\n").error->message,
            "cam0.distortion_coeffs is missing");
  EXPECT_EQ(read("  camera_model: eucm\n  distortion_model: none\n  intrinsics: [0.5, -1, 400, 400, 320, 240]\n").error->message,
            "cam0: beta = -1 is not valid for the eucm model");
  const CalibrationFile ds =
      read("  camera_model: ds\n  distortion_model: none\n  distortion_coeffs: []\n"
           "  intrinsics: [-0.2, 0.6, 400, 401, 320, 240]\n");
  ASSERT_TRUE(ds.ok()) << ds.error->to_string();
  EXPECT_EQ(ds.camera.params()[kFy], 401.0);
  EXPECT_EQ(ds.camera.image_width(), 0);
}

// The checks calib_app makes before calibrating.
TEST(ResultIoKalibr, CheckResultFormatRefusesWhatTheFormatCannotHold) {
  CalibrationOptions options;
  EXPECT_EQ(check_result_format(ResultFormat::kOpenCv, options), "");
  EXPECT_EQ(check_result_format(ResultFormat::kRos, options), "");
  EXPECT_EQ(check_result_format(ResultFormat::kKalibr, options),
            "Kalibr's pinhole + radtan model has no k3: calibrate without it (--distortion "
            "k1,k2,p1,p2)");
  options.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2"};
  EXPECT_EQ(check_result_format(ResultFormat::kKalibr, options), "");
  options.estimate_skew = true;
  EXPECT_THAT(check_result_format(ResultFormat::kKalibr, options), HasSubstr("has no skew"));
  for (const ModelInfo& info : all_models()) {
    CalibrationOptions model;
    model.model = info.id;
    EXPECT_EQ(check_result_format(ResultFormat::kRos, model).empty(), !info.ros_distortion_model.empty());
    EXPECT_EQ(check_result_format(ResultFormat::kJson, model), "");
    EXPECT_EQ(check_result_format(ResultFormat::kOpenCv, model), "");
  }
  options = {};
  options.model = CameraModel::kDoubleSphere;
  EXPECT_THAT(check_result_format(ResultFormat::kRos, options),
              HasSubstr("ROS camera_info has no distortion_model for the ds model"));
  EXPECT_EQ(check_result_format(ResultFormat::kKalibr, options), "");
  options.model = CameraModel::kOpencv8;
  EXPECT_THAT(check_result_format(ResultFormat::kKalibr, options), HasSubstr("Kalibr has no opencv8 model"));
}

// ---- the board and the options, in every file (issue 14) ----------------------------------

ResultFileOptions board_and_options(bool square_given) {
  ResultFileOptions options;
  BoardInfo board;
  board.cols = 9;
  board.rows = 6;
  if (square_given) {
    board.square = 25.0;
    board.unit = "mm";
  }
  options.board = board;
  CalibrationOptions calibration;
  calibration.model = CameraModel::kKb4;
  calibration.coefficients = std::vector<std::string>{"k2", "k1"};
  calibration.fix_aspect_ratio = true;
  calibration.outlier_threshold = 4.5;
  options.calibration = calibration;
  return options;
}

TEST(ResultIoBoard, JsonRecordsTheBoardAndTheOptions) {
  const CalibrationResult r = sample_result_with(sample_camera(CameraModel::kKb4));
  std::string text;
  ASSERT_TRUE(format_result(ResultFormat::kJson, r, board_and_options(true), &text).ok());
  nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["board"], nlohmann::json::parse(R"({"cols": 9, "rows": 6, "square": 25.0, "unit": "mm"})"));
  EXPECT_EQ(j["options"], nlohmann::json::parse(R"({"model": "kb4", "coefficients": ["k1", "k2"],
      "estimate_skew": false, "fix_principal_point": false, "fix_aspect_ratio": true,
      "aspect_ratio": 1.0, "fix_focal_length": false, "initial_guess": false,
      "reject_outliers": true, "outlier_threshold": 4.5, "huber_threshold": 3.0,
      "max_outlier_fraction": 0.5})"));
  // Not given: 1 (squares).
  ASSERT_TRUE(format_result(ResultFormat::kJson, r, board_and_options(false), &text).ok());
  j = nlohmann::json::parse(text);
  EXPECT_EQ(j["board"], nlohmann::json::parse(R"({"cols": 9, "rows": 6, "square": 1.0, "unit": "squares"})"));
  // A square without a unit has none; an unknown grid is null.
  ResultFileOptions options;
  options.board = BoardInfo{};
  options.board->square = 0.025;
  ASSERT_TRUE(format_result(ResultFormat::kJson, r, options, &text).ok());
  j = nlohmann::json::parse(text);
  EXPECT_EQ(j["board"], nlohmann::json::parse(R"({"cols": null, "rows": null, "square": 0.025})"));
  // Nothing known: the board is null, the options what the result says.
  ASSERT_TRUE(format_result(ResultFormat::kJson, r, {}, &text).ok());
  j = nlohmann::json::parse(text);
  EXPECT_TRUE(j["board"].is_null());
  EXPECT_EQ(j["options"], nlohmann::json::parse(R"({"model": "kb4", "coefficients": ["k1", "k2", "k3", "k4"]})"));
}

TEST(ResultIoBoard, OpenCvRecordsTheBoardAsOpenCvsSampleDoesAndTheOptions) {
  const CalibrationResult r = sample_result_with(sample_camera(CameraModel::kKb4));
  for (const bool xml : {false, true}) {
    std::string text;
    ASSERT_TRUE(format_result(ResultFormat::kOpenCv, r, board_and_options(false), &text, xml).ok());
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    EXPECT_EQ(static_cast<int>(fs["board_width"]), 9);
    EXPECT_EQ(static_cast<int>(fs["board_height"]), 6);
    EXPECT_EQ(static_cast<double>(fs["square_size"]), 1.0);
    EXPECT_EQ(static_cast<std::string>(fs["square_unit"]), "squares");
    const cv::FileNode options = fs["options"];
    EXPECT_EQ(static_cast<std::string>(options["model"]), "kb4");
    std::vector<std::string> coefficients;
    options["coefficients"] >> coefficients;
    EXPECT_EQ(coefficients, (std::vector<std::string>{"k1", "k2"}));
    EXPECT_EQ(static_cast<int>(options["fix_aspect_ratio"]), 1);
    EXPECT_EQ(static_cast<int>(options["fix_principal_point"]), 0);
    EXPECT_EQ(static_cast<double>(options["outlier_threshold"]), 4.5);
    if (!xml) {
      EXPECT_THAT(text, HasSubstr("# square_size 1: the square size was not given"));
    }
  }
}

TEST(ResultIoBoard, RosAndKalibrRecordTheBoardAndTheOptionsInComments) {
  const CalibrationResult r = sample_result_with(sample_camera(CameraModel::kKb4));
  for (const ResultFormat format : {ResultFormat::kRos, ResultFormat::kKalibr}) {
    std::string text;
    ASSERT_TRUE(format_result(format, r, board_and_options(true), &text).ok());
    EXPECT_THAT(text, HasSubstr("\n# board: 9 x 6 inner corners, square 25 mm\n"));
    EXPECT_THAT(text, HasSubstr("\n# options: model kb4; coefficients k1 k2; estimate_skew false; "
                                "fix_principal_point false; fix_aspect_ratio true; aspect_ratio 1.0; "
                                "fix_focal_length false; initial_guess false; reject_outliers true; "
                                "outlier_threshold 4.5; huber_threshold 3.0; max_outlier_fraction 0.5\n"));
    ASSERT_TRUE(format_result(format, r, board_and_options(false), &text).ok());
    EXPECT_THAT(text, HasSubstr("\n# board: 9 x 6 inner corners, square 1 (squares: the square size was not given)\n"));
  }
}

// Issue 14: the rows of extrinsic_parameters are the used views; their names say which.
TEST(ResultIoBoard, OpenCvViewNamesMapTheExtrinsicRowsToTheirViews) {
  CalibrationResult r = sample_result();  // View 1 (left02.txt) was not used.
  r.views[2].name = "odd name: \"x\"\t.txt";
  for (const bool xml : {false, true}) {
    std::string text;
    ASSERT_TRUE(format_result(ResultFormat::kOpenCv, r, {}, &text, xml).ok());
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    std::vector<std::string> names;
    fs["view_names"] >> names;
    EXPECT_EQ(names, (std::vector<std::string>{"left01.txt", "odd name: \"x\"\\x09.txt"}));
    EXPECT_EQ(storage_matrix(text, "extrinsic_parameters").rows, 2);
  }
}

}  // namespace
}  // namespace camcalib
