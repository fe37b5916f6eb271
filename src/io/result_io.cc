// Result files (docs/formats.md, "Calibration result"). JSON through nlohmann-json,
// OpenCV through cv::FileStorage, ROS camera_info and Kalibr camchain by hand (fixed, flat
// layouts for yaml-cpp and PyYAML that cv::FileStorage does not write); every YAML is
// read back through cv::FileStorage.
//
// Nothing here names a lens model: the names and orders come from ModelInfo
// (camcalib/models/models.h), so that a new model is written and read by adding it there.
#include "camcalib/io/result_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "camcalib/models/models.h"
#include "camcalib/uncertainty.h"
#include "camcalib/version.h"
#include "file_util.h"

namespace camcalib {
namespace {

using OrderedJson = nlohmann::ordered_json;

// A calibration file is a few kilobytes; anything this large is not one.
constexpr std::uint64_t kMaxCalibrationFileBytes = 16u << 20;

// OpenCV's standard distortion vector (cv::projectPoints, cv::undistort,
// cv::calibrateCamera) with every optional part; a file holds its first 4, 5, 8, 12 or 14.
constexpr std::array<const char*, 14> kStandardVector = {
    "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tauX", "tauY"};
constexpr std::array<std::size_t, 5> kStandardLengths = {4, 5, 8, 12, 14};

// The ROS distortion_model that ROS' image_geometry handles with cv::fisheye (the others
// with OpenCV's standard functions).
constexpr std::string_view kRosFisheyeModel = "equidistant";

bool is_standard_length(std::size_t n) {
  return std::find(kStandardLengths.begin(), kStandardLengths.end(), n) != kStandardLengths.end();
}

// True when the model's OpenCV order is the start of the standard vector (a
// cv::projectPoints vector); false for cv::fisheye's and for models OpenCV does not have.
bool uses_standard_vector(const ModelInfo& info) {
  if (info.opencv_order.empty() || info.opencv_order.size() > kStandardVector.size()) return false;
  for (std::size_t i = 0; i < info.opencv_order.size(); ++i) {
    if (info.opencv_order[i] != kStandardVector[i]) return false;
  }
  return true;
}

// The model's coefficient indices in the order its files list them: OpenCV's order where
// OpenCV has the model, else the model's own (ModelInfo::display_order()).
std::vector<int> coefficient_order(const ModelInfo& info) {
  std::vector<int> order = info.display_order();
  order.erase(order.begin(), order.begin() + kNumCommonParams);
  return order;
}

std::string join(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i > 0 ? separator : "") + items[i];
  return out;
}

std::string param_name(const ModelInfo& info, int p) {
  return info.param_names[static_cast<std::size_t>(p)];
}

// "k1 k2 p1 p2 k3": the model's coefficients in file order.
std::string coefficient_list(const ModelInfo& info) {
  std::vector<std::string> names;
  for (const int p : coefficient_order(info)) names.push_back(param_name(info, p));
  return names.empty() ? "none" : join(names, " ");
}

bool has_image_size(const Camera& camera) {
  return camera.image_width() > 0 && camera.image_height() > 0;
}

// ---- what the files record beyond the camera -------------------------------------------

// JSON "board": cols, rows (null when unknown), square and its unit when known; a square
// that was not given is 1 in "squares".
OrderedJson board_json(const std::optional<BoardInfo>& board) {
  if (!board) return nullptr;
  OrderedJson b;
  b["cols"] = board->cols > 0 ? OrderedJson(board->cols) : OrderedJson(nullptr);
  b["rows"] = board->rows > 0 ? OrderedJson(board->rows) : OrderedJson(nullptr);
  b["square"] = board->square.value_or(1.0);
  if (!board->square) {
    b["unit"] = "squares";
  } else if (!board->unit.empty()) {
    b["unit"] = board->unit;
  }
  if (board->circle_radius) b["circle_radius"] = *board->circle_radius;
  return b;
}

// JSON "options": the model and the coefficients asked for, then (when the caller gave
// them) the other options of calibrate() that change the result.
OrderedJson options_json(const CalibrationResult& result, const ResultFileOptions& options) {
  const ModelInfo& info = model_info(result.camera.model());
  const std::optional<CalibrationOptions>& given = options.calibration;
  OrderedJson o;
  o["model"] = info.name;
  OrderedJson coefficients = OrderedJson::array();
  for (const int p : coefficient_order(info)) {
    const std::string name = param_name(info, p);
    const bool asked =
        given ? (!given->coefficients ||
                 std::find(given->coefficients->begin(), given->coefficients->end(), name) !=
                     given->coefficients->end())
              : result.estimated[static_cast<std::size_t>(p)];
    if (asked) coefficients.push_back(name);
  }
  o["coefficients"] = coefficients;
  if (!given) return o;
  o["estimate_skew"] = given->estimate_skew;
  o["fix_principal_point"] = given->fix_principal_point;
  o["fix_aspect_ratio"] = given->fix_aspect_ratio;
  if (given->fix_aspect_ratio && !given->initial_guess) o["aspect_ratio"] = given->aspect_ratio;
  o["fix_focal_length"] = given->fix_focal_length;
  o["initial_guess"] = given->initial_guess.has_value();
  o["reject_outliers"] = given->reject_outliers;
  if (given->reject_outliers) {
    o["outlier_threshold"] = given->outlier_threshold;
    o["huber_threshold"] = given->huber_threshold;
    o["max_outlier_fraction"] = given->max_outlier_fraction;
  }
  return o;
}

// "9 x 6 inner corners, square 25 mm" / "square 1 (squares: not given)", for comments.
std::string board_text(const std::optional<BoardInfo>& board) {
  if (!board) return "unknown";
  std::string out = board->cols > 0 && board->rows > 0
                        ? std::to_string(board->cols) + " x " + std::to_string(board->rows) +
                              " inner corners, "
                        : "grid size unknown, ";
  if (!board->square) return out + "square 1 (squares: the square size was not given)";
  out += "square " + detail::format_double(*board->square);
  return board->unit.empty() ? out : out + " " + board->unit;
}

// "model kb4; coefficients k1 k2 k3 k4; estimate_skew false; ...", for comments.
std::string options_text(const OrderedJson& o) {
  std::vector<std::string> items;
  for (const auto& [key, value] : o.items()) {
    std::string text;
    if (value.is_string()) {
      text = value.get<std::string>();
    } else if (value.is_array()) {
      std::vector<std::string> names;
      for (const auto& v : value) names.push_back(v.is_string() ? v.get<std::string>() : v.dump());
      text = names.empty() ? "none" : join(names, " ");
    } else {
      text = value.dump();
    }
    items.push_back(key + " " + text);
  }
  return join(items, "; ");
}

// Writes a JSON value (bool as 0/1, numbers, strings, arrays, objects) after a key.
void write_storage_value(cv::FileStorage& fs, const OrderedJson& value) {
  if (value.is_boolean()) {
    fs << (value.get<bool>() ? 1 : 0);
  } else if (value.is_number_integer()) {
    fs << value.get<int>();
  } else if (value.is_number()) {
    fs << value.get<double>();
  } else if (value.is_string()) {
    fs << value.get<std::string>();
  } else if (value.is_array()) {
    fs << "[";
    for (const auto& v : value) write_storage_value(fs, v);
    fs << "]";
  } else if (value.is_object()) {
    fs << "{";
    for (const auto& [key, v] : value.items()) {
      fs << key;
      write_storage_value(fs, v);
    }
    fs << "}";
  }
}

}  // namespace

namespace detail {
// What OpenCV's and ROS' tools will not see in a file: a non-zero skew, which they take
// as 0 (cv::projectPoints and cv::undistort read fx fy cx cy only; cv::fisheye takes its
// skew as a separate argument).
void add_skew_warning(const Camera& camera, const char* format, std::vector<std::string>* warnings) {
  const double skew = camera.params()[kSkew];
  if (skew != 0.0 && warnings != nullptr) {
    warnings->push_back(std::string(format) + " file: skew " + detail::format_double(skew) +
                        " px is written in camera_matrix, but OpenCV's functions and ROS "
                        "ignore it (they use fx fy cx cy only)");
  }
}
}  // namespace detail

namespace {
using detail::add_skew_warning;

// ---- JSON ---------------------------------------------------------------------------------

OrderedJson json_number_or_null(double value) {
  return std::isfinite(value) ? OrderedJson(value) : OrderedJson(nullptr);
}

OrderedJson json_vector3(const Eigen::Vector3d& v) {
  return OrderedJson::array({v.x(), v.y(), v.z()});
}

std::string json_text(const CalibrationResult& result, const ResultFileOptions& options) {
  const Camera& camera = result.camera;
  const ModelInfo& info = model_info(camera.model());
  OrderedJson j;
  j["camcalib_version"] = kVersion;
  j["model"] = info.name;
  j["image_width"] = has_image_size(camera) ? OrderedJson(camera.image_width()) : nullptr;
  j["image_height"] = has_image_size(camera) ? OrderedJson(camera.image_height()) : nullptr;
  // The parameters by name: fx fy cx cy skew, then the model's coefficients in OpenCV's
  // order where OpenCV has the model (display_order()).
  const std::vector<int> order = info.display_order();
  OrderedJson intrinsics = OrderedJson::object();
  OrderedJson distortion = OrderedJson::object();
  for (const int p : order) {
    (p < kNumCommonParams ? intrinsics : distortion)[param_name(info, p)] = camera.params()[p];
  }
  j["intrinsics"] = intrinsics;
  j["distortion"] = distortion;
  // estimated and std_dev in the same order.
  OrderedJson estimated = OrderedJson::array();
  OrderedJson std_dev = OrderedJson::object();
  for (const int p : order) {
    if (!result.estimated[static_cast<size_t>(p)]) continue;
    const std::string name = param_name(info, p);
    estimated.push_back(name);
    std_dev[name] = json_number_or_null(p < result.std_dev.size() ? result.std_dev[p] : 0.0);
  }
  j["estimated"] = estimated;
  j["std_dev"] = std_dev;
  // The three counts of calibrate.h, named as the summary and the report name them:
  // "points" every point of the used views, "inliers" those in the final fit, "outliers"
  // those rejected (points = inliers + outliers); rms_px is over the inliers.
  j["rms_px"] = json_number_or_null(result.rms_px);
  j["rms_all_px"] = json_number_or_null(result.rms_all_px);
  j["pixel_noise_px"] = json_number_or_null(result.pixel_noise_px);
  j["robust_sigma_px"] = json_number_or_null(result.robust_sigma_px);
  j["points"] = result.num_points_all;
  j["inliers"] = result.num_points;
  j["outliers"] = result.num_outliers;
  j["board"] = board_json(options.board);
  j["options"] = options_json(result, options);
  OrderedJson views = OrderedJson::array();
  for (const ViewResult& view : result.views) {
    OrderedJson v;
    v["name"] = view.name;
    v["points"] = view.num_points;
    v["inliers"] = view.num_points - view.num_outliers;
    v["outliers"] = view.num_outliers;
    if (view.used) {
      v["rms_px"] = json_number_or_null(view.rms_px);
      v["rms_all_px"] = json_number_or_null(view.rms_all_px);
      v["rvec"] = json_vector3(view.T_cam_board.rvec());
      v["tvec"] = json_vector3(view.T_cam_board.translation());
    } else {
      // Beyond the formats document: a view the core rejected keeps its place, says why,
      // and has no pose.
      v["used"] = false;
      v["problem"] = view.problem;
      v["rms_px"] = nullptr;
      v["rvec"] = nullptr;
      v["tvec"] = nullptr;
    }
    views.push_back(std::move(v));
  }
  j["views"] = std::move(views);
  j["solver"] = {{"iterations", result.iterations},
                 {"converged", result.converged},
                 {"initial_rms_px", json_number_or_null(result.initial_rms_px)},
                 {"seconds", json_number_or_null(result.seconds)}};
  // The worst-direction 1-sigma at infinity over the image (needs its size).
  const UncertaintyGrid grid = projection_uncertainty_grid(result);
  if (grid.values_px.empty()) {
    j["projection_uncertainty"] = nullptr;
  } else {
    OrderedJson values = OrderedJson::array();
    for (const double v : grid.values_px) values.push_back(v >= 0.0 ? json_number_or_null(v) : nullptr);
    j["projection_uncertainty"] = {{"distance", nullptr},
                                   {"step_px", grid.step_px},
                                   {"columns", grid.columns},
                                   {"rows", grid.rows},
                                   {"values_px", std::move(values)}};
  }
  j["warnings"] = result.warnings;
  if (!options.model_selection.empty()) {
    OrderedJson candidates = OrderedJson::array();
    for (const ModelCandidate& c : options.model_selection) {
      OrderedJson e;
      e["model"] = c.name;
      e["cv_rms_px"] = c.ok ? json_number_or_null(c.cv_rms_px) : OrderedJson(nullptr);
      e["rms_px"] = c.ok ? json_number_or_null(c.rms_px) : OrderedJson(nullptr);
      e["coefficients"] = c.num_coefficients;
      e["chosen"] = c.options.model == camera.model() &&
                    c.options.coefficients == options.calibration.value_or(CalibrationOptions{}).coefficients;
      if (!c.ok) e["problem"] = c.problem;
      candidates.push_back(std::move(e));
    }
    j["model_selection"] = std::move(candidates);
  }
  // nlohmann writes the shortest decimal that reads back to the same double.
  return j.dump(2) + "\n";
}

// ---- OpenCV YAML / XML ----------------------------------------------------------------

cv::Mat camera_matrix(const Camera& camera) {
  cv::Mat K(3, 3, CV_64F);
  const Eigen::Matrix3d K_eigen = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = K_eigen(r, c);
  }
  return K;
}

// The coefficients in file order (coefficient_order()), as an N x 1 matrix.
cv::Mat distortion_vector(const Camera& camera) {
  const std::vector<int> order = coefficient_order(model_info(camera.model()));
  cv::Mat D(static_cast<int>(order.size()), 1, CV_64F);
  for (std::size_t i = 0; i < order.size(); ++i) {
    D.at<double>(static_cast<int>(i), 0) = camera.params()[order[i]];
  }
  return D;
}

std::string opencv_text(const CalibrationResult& result, const ResultFileOptions& options,
                        bool xml, std::vector<std::string>* warnings) {
  const Camera& camera = result.camera;
  const ModelInfo& info = model_info(camera.model());
  int used = 0;
  for (const ViewResult& view : result.views) used += view.used ? 1 : 0;

  // MEMORY: FileStorage renders to a string, which is then written atomically like the
  // other formats. It writes doubles as "%.16e" (17 significant digits), which reads back
  // to the same double (result_io_test checks this).
  cv::FileStorage fs(xml ? ".xml" : ".yml",
                     cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                         (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
  fs.writeComment(std::string("camcalib ") + kVersion + ", model " + info.name);
  fs << "nr_of_frames" << used;
  if (has_image_size(camera)) {
    fs << "image_width" << camera.image_width();
    fs << "image_height" << camera.image_height();
  } else {
    fs.writeComment("image size unknown (calib_app --image-size WxH); readers see 0");
  }
  // The board as OpenCV's calibration sample writes it (board_width, board_height,
  // square_size), then the options of the calibration.
  if (options.board) {
    const OrderedJson board = board_json(options.board);
    if (options.board->cols > 0) fs << "board_width" << options.board->cols;
    if (options.board->rows > 0) fs << "board_height" << options.board->rows;
    fs << "square_size" << board["square"].get<double>();
    if (board.contains("unit")) fs << "square_unit" << board["unit"].get<std::string>();
    if (!options.board->square) {
      fs.writeComment("square_size 1: the square size was not given; the board points and "
                      "every tvec are in squares");
    }
  } else {
    fs.writeComment("board unknown");
  }
  fs << "options";
  write_storage_value(fs, options_json(result, options));

  fs << "camera_matrix" << camera_matrix(camera);
  fs << "distortion_model" << info.name;
  fs.writeComment("distortion_coefficients: " + coefficient_list(info) +
                  (info.opencv_order.empty() ? " (camcalib's order: OpenCV has no such model)"
                                             : " (OpenCV's order)"));
  fs << "distortion_coefficients" << distortion_vector(camera);
  fs << "avg_reprojection_error" << result.rms_px;
  if (used > 0) {
    // As OpenCV's calibration sample: per view RMS (N x 1), then rvec | tvec (N x 6); the
    // names of the rows' views follow, since views the calibration dropped have no row.
    cv::Mat per_view(used, 1, CV_64F);
    cv::Mat extrinsics(used, 6, CV_64F);
    int row = 0;
    for (const ViewResult& view : result.views) {
      if (!view.used) continue;
      per_view.at<double>(row, 0) = view.rms_px;
      const Eigen::Vector3d rvec = view.T_cam_board.rvec();
      const Eigen::Vector3d& tvec = view.T_cam_board.translation();
      for (int i = 0; i < 3; ++i) {
        extrinsics.at<double>(row, i) = rvec[i];
        extrinsics.at<double>(row, 3 + i) = tvec[i];
      }
      ++row;
    }
    fs << "per_view_reprojection_errors" << per_view;
    fs << "extrinsic_parameters" << extrinsics;
    fs << "view_names" << "[";
    for (const ViewResult& view : result.views) {
      // Printable text: FileStorage has no escape for every byte a file name may hold.
      if (view.used) fs << detail::printable(view.name, 1000);
    }
    fs << "]";
  }
  add_skew_warning(camera, "OpenCV", warnings);
  return fs.releaseAndGetString();
}

// ---- which format has a place for which model -----------------------------------------

// Kalibr's name of the model, "pinhole + radtan".
std::string kalibr_name(const ModelInfo& info) {
  return info.kalibr_camera_model + " + " + info.kalibr_distortion_model;
}

// The camcalib models Kalibr has, for messages: "pinhole-radtan (pinhole + radtan), ...".
std::string kalibr_models() {
  std::vector<std::string> names;
  for (const ModelInfo& info : all_models()) {
    if (!info.kalibr_camera_model.empty()) names.push_back(info.name + " (" + kalibr_name(info) + ")");
  }
  return join(names, ", ");
}

// The ROS distortion models and their camcalib models, for messages.
std::string ros_models() {
  std::vector<std::string> names;
  for (const ModelInfo& info : all_models()) {
    if (!info.ros_distortion_model.empty()) names.push_back(info.ros_distortion_model + " (" + info.name + ")");
  }
  return join(names, ", ");
}

// True when Kalibr's model has a place for parameter p (its intrinsics or coefficients).
bool kalibr_has(const ModelInfo& info, int p) {
  const std::string& name = info.param_names[static_cast<std::size_t>(p)];
  return std::find(info.kalibr_intrinsics.begin(), info.kalibr_intrinsics.end(), name) !=
             info.kalibr_intrinsics.end() ||
         std::find(info.kalibr_distortion.begin(), info.kalibr_distortion.end(), name) !=
             info.kalibr_distortion.end();
}

// Empty when `format` has a place for the model, else what is wrong.
std::string model_problem(ResultFormat format, const ModelInfo& info) {
  if (format == ResultFormat::kRos && info.ros_distortion_model.empty()) {
    return "ROS camera_info has no distortion_model for the " + info.name +
           " model (ROS has " + ros_models() + ")" +
           (info.kalibr_camera_model.empty() ? std::string()
                                             : "; --format kalibr or json write it");
  }
  if (format == ResultFormat::kKalibr && info.kalibr_camera_model.empty()) {
    return "Kalibr has no " + info.name + " model (Kalibr has " + kalibr_models() + ")";
  }
  return "";
}

// ---- ROS camera_info and Kalibr ---------------------------------------------------------

// A YAML scalar for a name: plain when it is a simple word, else double-quoted with JSON
// escapes (which YAML's double-quoted style accepts).
std::string yaml_string(const std::string& text) {
  bool plain = !text.empty();
  for (const char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == '/';
    plain = plain && ok;
  }
  if (plain && !(text[0] >= '0' && text[0] <= '9') && text[0] != '-' && text[0] != '.') {
    return text;
  }
  return OrderedJson(text).dump();
}

// The shortest round-trip decimal, always with a '.' ("1.0e-05", "640.0"): PyYAML (Kalibr,
// ROS' Python tools) reads "1e-05" as a string and only a number with a '.' as a float.
// yaml-cpp and cv::FileStorage read either.
std::string yaml_double(double value) {
  std::string text = detail::format_double(value);
  if (!std::isfinite(value)) return value != value ? ".nan" : (value > 0 ? ".inf" : "-.inf");
  if (text.find('.') != std::string::npos) return text;
  const std::size_t e = text.find('e');
  return e == std::string::npos ? text + ".0" : text.insert(e, ".0");
}

std::string yaml_list(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ", ";
    out += yaml_double(values[i]);
  }
  return out + "]";
}

std::string ros_matrix(const char* name, int rows, int cols, const std::vector<double>& data) {
  return std::string(name) + ":\n  rows: " + std::to_string(rows) +
         "\n  cols: " + std::to_string(cols) + "\n  data: " + yaml_list(data) + "\n";
}

// The comment lines every hand-written YAML starts with.
std::string yaml_header(const char* what, const CalibrationResult& result,
                        const ResultFileOptions& options) {
  return std::string("# camcalib ") + kVersion + ": " + what + ", model " +
         model_info(result.camera.model()).name + "\n# board: " + board_text(options.board) +
         "\n# options: " + options_text(options_json(result, options)) + "\n";
}

std::vector<double> row_major(const cv::Mat& m) {
  std::vector<double> values;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) values.push_back(m.at<double>(r, c));
  }
  return values;
}

// ROS' projection matrix of a monocular camera: the camera matrix ROS' camera_calibration
// writes for its default alpha 0, cv::getOptimalNewCameraMatrix (cv::fisheye's
// estimateNewCameraMatrixForUndistortRectify with balance 0 for the equidistant model),
// then a zero fourth column.
bool ros_projection(const Camera& camera, const ModelInfo& info, std::vector<double>* P) {
  const cv::Mat K = camera_matrix(camera);
  const cv::Mat D = distortion_vector(camera);
  const cv::Size size(camera.image_width(), camera.image_height());
  cv::Mat new_K;
  if (info.ros_distortion_model == kRosFisheyeModel) {
    cv::fisheye::estimateNewCameraMatrixForUndistortRectify(K, D, size, cv::Matx33d::eye(), new_K,
                                                            0.0);
  } else {
    new_K = cv::getOptimalNewCameraMatrix(K, D, size, 0.0);
  }
  new_K.convertTo(new_K, CV_64F);
  if (new_K.rows != 3 || new_K.cols != 3 || !cv::checkRange(new_K)) return false;
  P->clear();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) P->push_back(new_K.at<double>(r, c));
    P->push_back(0.0);
  }
  return true;
}

IoStatus ros_text(const CalibrationResult& result, const ResultFileOptions& options,
                  std::string* text, std::vector<std::string>* warnings) {
  const Camera& camera = result.camera;
  const ModelInfo& info = model_info(camera.model());
  if (const std::string problem = model_problem(ResultFormat::kRos, info); !problem.empty()) {
    return IoStatus::failure("", 0, problem);
  }
  if (!has_image_size(camera)) {
    return IoStatus::failure("", 0, "ROS camera_info needs the image size (--image-size WxH)");
  }
  std::vector<double> P;
  if (!ros_projection(camera, info, &P)) {
    return IoStatus::failure("", 0, "cannot compute ROS' projection_matrix: OpenCV's new camera "
                                    "matrix is not finite for this camera");
  }
  const std::vector<double> K = row_major(camera_matrix(camera));
  const std::vector<double> D = row_major(distortion_vector(camera));
  std::string out = yaml_header("ROS camera_info", result, options);
  out += "image_width: " + std::to_string(camera.image_width()) + "\n";
  out += "image_height: " + std::to_string(camera.image_height()) + "\n";
  out += "camera_name: " + yaml_string(options.camera_name) + "\n";
  out += ros_matrix("camera_matrix", 3, 3, K);
  out += "distortion_model: " + info.ros_distortion_model + "\n";
  out += ros_matrix("distortion_coefficients", 1, static_cast<int>(D.size()), D);
  out += ros_matrix("rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  out += ros_matrix("projection_matrix", 3, 4, P);
  add_skew_warning(camera, "ROS", warnings);
  *text = std::move(out);
  return IoStatus::success();
}

std::vector<double> kalibr_values(const Camera& camera, const std::vector<std::string>& names) {
  std::vector<double> values;
  for (const std::string& name : names) values.push_back(camera.params()[camera.param_index(name)]);
  return values;
}

// How calib_app calibrates without parameter p, which Kalibr's model has no place for.
std::string kalibr_hint(const ModelInfo& info, int p) {
  if (p == kSkew) return "without --skew";
  std::vector<std::string> kept;
  for (const int q : coefficient_order(info)) {
    if (kalibr_has(info, q)) kept.push_back(param_name(info, q));
  }
  return kept.empty() ? "--distortion none" : "--distortion " + join(kept, ",");
}

IoStatus kalibr_text(const CalibrationResult& result, const ResultFileOptions& options,
                     std::string* text) {
  const Camera& camera = result.camera;
  const ModelInfo& info = model_info(camera.model());
  if (const std::string problem = model_problem(ResultFormat::kKalibr, info); !problem.empty()) {
    return IoStatus::failure("", 0, problem);
  }
  for (int p = 0; p < camera.num_params(); ++p) {
    if (!kalibr_has(info, p) && camera.params()[p] != 0.0) {
      return IoStatus::failure("", 0, "Kalibr's " + kalibr_name(info) + " model has no " +
                                          param_name(info, p) + ", which is " +
                                          detail::format_double(camera.params()[p]) +
                                          " in this camera: calibrate without it (" +
                                          kalibr_hint(info, p) + ")");
    }
  }
  if (!has_image_size(camera)) {
    return IoStatus::failure("", 0, "a Kalibr camchain needs the image size (--image-size WxH)");
  }
  // "%YAML 1.1" is the directive both PyYAML (Kalibr) and cv::FileStorage accept.
  std::string out = "%YAML 1.1\n---\n" + yaml_header("Kalibr camchain", result, options);
  out += "cam0:\n";
  out += "  camera_model: " + info.kalibr_camera_model + "\n";
  out += "  intrinsics: " + yaml_list(kalibr_values(camera, info.kalibr_intrinsics)) + "\n";
  out += "  distortion_model: " + info.kalibr_distortion_model + "\n";
  out += "  distortion_coeffs: " + yaml_list(kalibr_values(camera, info.kalibr_distortion)) + "\n";
  out += "  resolution: [" + std::to_string(camera.image_width()) + ", " +
         std::to_string(camera.image_height()) + "]\n";
  out += "  cam_overlaps: []\n";
  out += "  rostopic: " + yaml_string("/" + options.camera_name + "/image_raw") + "\n";
  *text = std::move(out);
  return IoStatus::success();
}

bool wants_xml(const std::string& path) { return detail::lower_extension(path) == ".xml"; }

// ---- reading -----------------------------------------------------------------------

// 1-based line of byte `offset` in `text`.
int line_of_offset(const std::string& text, std::size_t offset) {
  int line = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

// 1-based line of the key at `path` (object keys from the top) in the JSON `text`, 0 when
// it is not there. `text` has been parsed already: this only tracks strings and nesting.
int json_key_line(const std::string& text, const std::vector<std::string>& path) {
  if (path.empty()) return 0;
  struct Frame {
    bool object;
    bool expect_key;
    std::string key;
  };
  std::vector<Frame> stack;
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
    } else if (c == '{' || c == '[') {
      stack.push_back({c == '{', c == '{', {}});
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      if (!stack.empty() && stack.back().object) stack.back().expect_key = true;
    } else if (c == '"') {
      std::size_t end = i + 1;
      while (end < text.size() && text[end] != '"') end += text[end] == '\\' ? 2 : 1;
      if (end >= text.size()) return 0;
      if (!stack.empty() && stack.back().object && stack.back().expect_key) {
        std::string key = text.substr(i + 1, end - i - 1);
        if (key.find('\\') != std::string::npos) {
          try {
            key = nlohmann::json::parse("\"" + key + "\"").get<std::string>();
          } catch (const std::exception&) {
          }
        }
        stack.back().key = std::move(key);
        stack.back().expect_key = false;
        if (stack.size() == path.size()) {
          bool match = true;
          for (std::size_t d = 0; d < stack.size(); ++d) {
            match = match && stack[d].object && stack[d].key == path[d];
          }
          if (match) return line;
        }
      }
      i = end;
    }
  }
  return 0;
}

bool params_valid(CameraModel model, const CameraParams& params) {
  return visit_model(model, [&](auto m) { return decltype(m)::params_valid(params.data()); });
}

// What is wrong with the camera a file describes; empty when nothing. `*param` is the
// parameter the problem is about (-1: the image size).
std::string camera_problem(CameraModel model, const CameraParams& params, int width, int height,
                           int* param) {
  const ModelInfo& info = model_info(model);
  *param = -1;
  for (int p = 0; p < info.num_params; ++p) {
    *param = p;
    if (!std::isfinite(params[p])) return param_name(info, p) + " is not a finite number";
  }
  for (const int p : {kFx, kFy}) {
    *param = p;
    if (!(params[p] > 0)) {
      return param_name(info, p) + " = " + detail::format_double(params[p]) + " is not positive";
    }
  }
  *param = -1;
  if (width < 0 || height < 0 || width > 1000000 || height > 1000000) {
    return "the image size " + std::to_string(width) + " x " + std::to_string(height) +
           " is not a pixel count";
  }
  if (params_valid(model, params)) return "";
  // The coefficient that makes the camera invalid: the one whose replacement by the
  // model's initial value makes it valid.
  CameraParams initial = params;
  visit_model(model, [&](auto m) { decltype(m)::initial_coefficients(initial.data()); });
  for (const int p : coefficient_order(info)) {
    CameraParams trial = params;
    trial[p] = initial[p];
    if (params_valid(model, trial)) {
      *param = p;
      return param_name(info, p) + " = " + detail::format_double(params[p]) +
             " is not valid for the " + info.name + " model";
    }
  }
  *param = -1;
  std::vector<std::string> values;
  for (const int p : coefficient_order(info)) {
    values.push_back(param_name(info, p) + " = " + detail::format_double(params[p]));
  }
  return "the coefficients (" + join(values, ", ") + ") are not valid for the " + info.name +
         " model";
}

// camcalib JSON; errors name the key and set `*line` to its line (0: the file as a whole).
// "projection_uncertainty" of camcalib JSON (docs/formats.md): null or absent is no grid;
// otherwise {distance (null: infinity, else > 0), step_px >= 1, columns >= 1, rows >= 1,
// values_px: columns x rows numbers or nulls}.
bool uncertainty_grid_from_json(const nlohmann::json& j, const std::string& text,
                                std::optional<UncertaintyGrid>* grid, std::string* error, int* line) {
  const auto found = j.find("projection_uncertainty");
  if (found == j.end() || found->is_null()) return true;
  const auto fail = [&](const std::vector<std::string>& at, const std::string& message) {
    *error = "\"projection_uncertainty\": " + message;
    *line = json_key_line(text, at);
    return false;
  };
  const nlohmann::json& u = *found;
  if (!u.is_object()) return fail({"projection_uncertainty"}, "is not an object or null");
  UncertaintyGrid out;
  const auto distance = u.find("distance");
  if (distance == u.end()) return fail({"projection_uncertainty"}, "missing \"distance\"");
  if (!distance->is_null()) {
    if (!distance->is_number() || !(distance->get<double>() > 0.0) ||
        !std::isfinite(distance->get<double>())) {
      return fail({"projection_uncertainty", "distance"}, "\"distance\" is not a positive number or null");
    }
    out.distance = distance->get<double>();
  }
  for (const auto& [key, field] : {std::pair<const char*, int*>{"step_px", &out.step_px},
                                   {"columns", &out.columns}, {"rows", &out.rows}}) {
    const auto value = u.find(key);
    if (value == u.end() || !value->is_number_integer() || value->get<long long>() < 1 ||
        value->get<long long>() > 100000) {
      // (A missing key: the line of "projection_uncertainty".)
      return fail(value == u.end() ? std::vector<std::string>{"projection_uncertainty"}
                                   : std::vector<std::string>{"projection_uncertainty", key},
                  std::string("\"") + key + "\" is not a whole number from 1 to 100000");
    }
    *field = value->get<int>();
  }
  const auto values = u.find("values_px");
  const size_t count = static_cast<size_t>(out.columns) * static_cast<size_t>(out.rows);
  if (values == u.end() || !values->is_array() || values->size() != count) {
    return fail(values == u.end() ? std::vector<std::string>{"projection_uncertainty"}
                                  : std::vector<std::string>{"projection_uncertainty", "values_px"},
                "\"values_px\" is not an array of columns x rows = " + std::to_string(count) + " values");
  }
  out.values_px.reserve(count);
  for (const auto& v : *values) {
    if (v.is_null()) {
      out.values_px.push_back(-1.0);
    } else if (v.is_number() && v.get<double>() >= 0.0 && std::isfinite(v.get<double>())) {
      out.values_px.push_back(v.get<double>());
    } else {
      return fail({"projection_uncertainty", "values_px"}, "\"values_px\" holds a value that is not a number >= 0 or null");
    }
  }
  *grid = std::move(out);
  return true;
}

bool camera_from_json(const nlohmann::json& j, const std::string& text, Camera* camera,
                      std::string* error, int* line) {
  const auto fail = [&](const std::vector<std::string>& at, std::string message) {
    *error = std::move(message);
    *line = json_key_line(text, at);
    return false;
  };
  if (!j.is_object()) return fail({}, "not a JSON object");
  const auto model = j.find("model");
  if (model == j.end() && j.contains("cameras") && j["cameras"].is_array()) {
    return fail({"cameras"}, "a rig calibration (\"cameras\", calib_app rig's JSON), not one "
                             "camera's: give a camera's own file (calib_app rig --format ros "
                             "writes one per camera)");
  }
  if (model == j.end()) return fail({}, "missing \"model\" (one of " + model_names() + ")");
  const std::optional<CameraModel> model_id =
      model->is_string() ? model_from_name(model->get<std::string>()) : std::nullopt;
  if (!model_id) {
    return fail({"model"}, "\"model\": " + detail::printable(model->dump()) + " is not one of " +
                               model_names());
  }
  const ModelInfo& info = model_info(*model_id);
  CameraParams params = CameraParams::Zero(info.num_params);
  // "intrinsics" holds fx fy cx cy skew, "distortion" the model's coefficients: every one
  // of them, and nothing else.
  for (const char* group : {"intrinsics", "distortion"}) {
    const bool common = std::string_view(group) == "intrinsics";
    const int first = common ? 0 : kNumCommonParams;
    const int last = common ? kNumCommonParams : info.num_params;
    std::vector<std::string> names(info.param_names.begin() + first, info.param_names.begin() + last);
    const auto object = j.find(group);
    if (object == j.end()) {
      if (names.empty()) continue;
      return fail({}, std::string("missing object \"") + group + "\" (" + join(names, ", ") + ")");
    }
    if (!object->is_object()) {
      return fail({group}, std::string("\"") + group + "\" is not an object");
    }
    for (const auto& [key, value] : object->items()) {
      if (std::find(names.begin(), names.end(), key) != names.end()) continue;
      const std::string what = "\"" + std::string(group) + "." + detail::printable(key) + "\"";
      return fail({group, key},
                  common ? what + " is not one of " + join(names, ", ")
                         : what + " is not a coefficient of the " + info.name + " model (" +
                               (names.empty() ? "it has none" : "its coefficients: " + join(names, ", ")) +
                               ")");
    }
    for (int p = first; p < last; ++p) {
      const std::string& name = info.param_names[static_cast<std::size_t>(p)];
      const auto it = object->find(name);
      if (it == object->end()) {
        return fail({group}, "missing \"" + std::string(group) + "." + name + "\"");
      }
      if (!it->is_number() || !std::isfinite(it->get<double>())) {
        return fail({group, name}, "\"" + std::string(group) + "." + name + "\" is not a finite number");
      }
      params[p] = it->get<double>();
    }
  }
  int size[2] = {0, 0};
  const char* size_keys[2] = {"image_width", "image_height"};
  for (int i = 0; i < 2; ++i) {
    const auto it = j.find(size_keys[i]);
    if (it == j.end() || it->is_null()) continue;
    if (!it->is_number_integer() || it->get<long long>() < 0 || it->get<long long>() > 1000000) {
      return fail({size_keys[i]}, std::string("\"") + size_keys[i] + "\" is not null or a pixel count");
    }
    size[i] = static_cast<int>(it->get<long long>());
  }
  int bad = -1;
  if (std::string problem = camera_problem(*model_id, params, size[0], size[1], &bad);
      !problem.empty()) {
    if (bad < 0) return fail({}, problem);
    // "alpha = 1.5 is not valid ..." -> "\"distortion.alpha\" = 1.5 is not valid ...".
    const char* group = bad < kNumCommonParams ? "intrinsics" : "distortion";
    const std::string name = param_name(info, bad);
    return fail({group, name}, "\"" + std::string(group) + "." + name + "\"" +
                                   problem.substr(name.size()));
  }
  *camera = Camera(*model_id, params, size[0], size[1]);
  return true;
}

// The numbers of a sequence node; false when an element is not a number.
bool number_values(const cv::FileNode& node, std::vector<double>* values) {
  values->clear();
  if (!node.isSeq()) return false;
  for (const cv::FileNode& element : node) {
    if (!element.isReal() && !element.isInt()) return false;
    values->push_back(static_cast<double>(element));
  }
  return true;
}

// The numbers of a matrix node, either an OpenCV `!!opencv-matrix` or a ROS
// {rows, cols, data} map (or a plain sequence). False when it is something else.
bool matrix_values(const cv::FileNode& node, std::vector<double>* values) {
  values->clear();
  if (node.empty() || node.isNone()) return true;
  if (node.isMap() && !node["dt"].empty()) {
    cv::Mat m;
    node >> m;
    if (m.empty()) return true;
    m.convertTo(m, CV_64F);
    m = m.reshape(1, 1);
    values->assign(m.begin<double>(), m.end<double>());
    return true;
  }
  if (node.isMap()) return number_values(node["data"], values);
  return number_values(node, values);
}

// A string entry; false (with a message) when present but not a string.
bool string_entry(const cv::FileNode& node, const std::string& key, std::string* value,
                  std::string* error) {
  value->clear();
  if (node.empty() || node.isNone()) return true;
  if (!node.isString()) {
    *error = key + " is not a string";
    return false;
  }
  *value = static_cast<std::string>(node);
  return true;
}

// The model a distortion_model entry names: a camcalib model name, or a ROS one.
std::optional<CameraModel> model_of_distortion_model(const std::string& name) {
  if (const std::optional<CameraModel> id = model_from_name(name)) return id;
  for (const ModelInfo& info : all_models()) {
    if (!info.ros_distortion_model.empty() && info.ros_distortion_model == name) return info.id;
  }
  return std::nullopt;
}

// For a file without distortion_model: OpenCV's standard vector, read by the model with
// the shortest standard order that holds all its non-zero values (pinhole-radtan, or
// opencv8 when k4..k6 are not all zero).
bool model_of_standard_vector(const std::vector<double>& dist, CameraModel* model,
                              std::string* error) {
  if (!dist.empty() && !is_standard_length(dist.size())) {
    *error = "distortion_coefficients has " + std::to_string(dist.size()) +
             " elements, expected 4, 5, 8, 12 or 14 (OpenCV's vector; or give distortion_model)";
    return false;
  }
  std::size_t needed = 0;
  for (std::size_t i = 0; i < dist.size(); ++i) {
    if (dist[i] != 0.0) needed = i + 1;
  }
  const ModelInfo* best = nullptr;
  for (const ModelInfo& info : all_models()) {
    if (uses_standard_vector(info) &&
        (best == nullptr || info.opencv_order.size() < best->opencv_order.size()) &&
        info.opencv_order.size() >= needed) {
      best = &info;
    }
  }
  if (best == nullptr) {
    *error = "distortion coefficient " + std::to_string(needed - 1) + " (" +
             kStandardVector[needed - 1] + ") is not zero: no camcalib model has it";
    return false;
  }
  *model = best->id;
  return true;
}

// The coefficients of `info` from a distortion vector in file order (coefficient_order()):
// a model of OpenCV's standard vector takes any of its lengths (values beyond the model's
// order must be zero, missing ones are zero); any other model exactly its own count.
bool coefficients_from_vector(const ModelInfo& info, const std::vector<double>& dist,
                              const std::string& named_by, CameraParams* params,
                              std::string* error) {
  const std::vector<int> order = coefficient_order(info);
  const std::string model = "the " + info.name + " model" +
                            (named_by.empty() || named_by == info.name
                                 ? std::string()
                                 : " (distortion_model " + named_by + ")");
  if (uses_standard_vector(info)) {
    if (!dist.empty() && !is_standard_length(dist.size())) {
      *error = "distortion_coefficients has " + std::to_string(dist.size()) +
               " elements, expected 4, 5, 8, 12 or 14 for " + model;
      return false;
    }
    for (std::size_t i = order.size(); i < dist.size(); ++i) {
      if (dist[i] != 0.0) {
        *error = "distortion coefficient " + std::to_string(i) + " (" + kStandardVector[i] +
                 ") is not zero, but " + model + " has no " + kStandardVector[i];
        return false;
      }
    }
  } else if (dist.size() != order.size()) {
    *error = "distortion_coefficients has " + std::to_string(dist.size()) + " elements, but " +
             model + " has " + std::to_string(order.size()) + " (" + coefficient_list(info) + ")";
    return false;
  }
  for (std::size_t i = 0; i < order.size() && i < dist.size(); ++i) {
    if (!std::isfinite(dist[i])) {
      *error = "distortion_coefficients has a non-finite element";
      return false;
    }
    (*params)[order[i]] = dist[i];
  }
  return true;
}

// OpenCV YAML/XML/JSON or ROS camera_info, from the FileStorage root.
bool camera_from_opencv(const cv::FileStorage& fs, Camera* camera, ResultFormat* format,
                        std::string* error) {
  const cv::FileNode K_node = fs["camera_matrix"];
  if (K_node.empty()) {
    *error = "no camera_matrix";
    return false;
  }
  // ROS writes {rows, cols, data} maps, OpenCV its opencv-matrix (with "dt").
  *format = K_node.isMap() && K_node["dt"].empty() ? ResultFormat::kRos : ResultFormat::kOpenCv;
  std::vector<double> K, dist;
  if (!matrix_values(K_node, &K)) {
    *error = "camera_matrix is not a matrix of numbers";
    return false;
  }
  if (!matrix_values(fs["distortion_coefficients"], &dist)) {
    *error = "distortion_coefficients is not a matrix of numbers";
    return false;
  }
  if (K.size() != 9) {
    *error = "camera_matrix has " + std::to_string(K.size()) + " elements, expected 9 (3x3)";
    return false;
  }
  for (const double v : K) {
    if (!std::isfinite(v)) {
      *error = "camera_matrix has a non-finite element";
      return false;
    }
  }
  if (K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1 || !(K[0] > 0) || !(K[4] > 0)) {
    *error = "camera_matrix is not [fx skew cx; 0 fy cy; 0 0 1] with fx, fy > 0";
    return false;
  }
  std::string named_by;
  if (!string_entry(fs["distortion_model"], "distortion_model", &named_by, error)) return false;
  CameraModel model = CameraModel::kPinholeRadtan;
  if (!named_by.empty()) {
    const std::optional<CameraModel> id = model_of_distortion_model(named_by);
    if (!id) {
      *error = "distortion_model '" + detail::printable(named_by) + "' is not a camcalib model (" +
               model_names() + ") or a ROS one (" + ros_models() + ")";
      return false;
    }
    model = *id;
  } else if (!model_of_standard_vector(dist, &model, error)) {
    return false;
  }
  const ModelInfo& info = model_info(model);
  CameraParams params = CameraParams::Zero(info.num_params);
  params[kFx] = K[0];
  params[kSkew] = K[1];
  params[kCx] = K[2];
  params[kFy] = K[4];
  params[kCy] = K[5];
  if (!coefficients_from_vector(info, dist, named_by, &params, error)) return false;
  int width = 0, height = 0;
  for (const auto& [key, value] : {std::pair<const char*, int*>{"image_width", &width},
                                   {"image_height", &height}}) {
    const cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) continue;
    if (!node.isInt()) {
      *error = std::string(key) + " is not a whole number";
      return false;
    }
    *value = static_cast<int>(node);
  }
  int bad = -1;
  if (std::string problem = camera_problem(model, params, width, height, &bad); !problem.empty()) {
    *error = problem;
    return false;
  }
  *camera = Camera(model, params, width, height);
  return true;
}

// A Kalibr camchain's cam0.
bool camera_from_kalibr(const cv::FileNode& cam, Camera* camera, std::string* error) {
  std::string camera_model, distortion_model;
  if (!string_entry(cam["camera_model"], "cam0.camera_model", &camera_model, error) ||
      !string_entry(cam["distortion_model"], "cam0.distortion_model", &distortion_model, error)) {
    return false;
  }
  const ModelInfo* found = nullptr;
  for (const ModelInfo& info : all_models()) {
    if (!info.kalibr_camera_model.empty() && info.kalibr_camera_model == camera_model &&
        info.kalibr_distortion_model == distortion_model) {
      found = &info;
    }
  }
  if (found == nullptr) {
    *error = "cam0: camera_model '" + detail::printable(camera_model) + "' with distortion_model '" +
             detail::printable(distortion_model) + "' is not a camcalib model; camcalib reads " +
             kalibr_models();
    return false;
  }
  const ModelInfo& info = *found;
  CameraParams params = CameraParams::Zero(info.num_params);
  for (const auto& [key, names] :
       {std::pair<const char*, const std::vector<std::string>*>{"intrinsics", &info.kalibr_intrinsics},
        {"distortion_coeffs", &info.kalibr_distortion}}) {
    const cv::FileNode node = cam[key];
    std::vector<double> values;
    if (!(node.empty() && names->empty()) && !number_values(node, &values)) {
      *error = std::string("cam0.") + key + " is " + (node.empty() ? "missing" : "not a list of numbers");
      return false;
    }
    if (values.size() != names->size()) {
      *error = std::string("cam0.") + key + " has " + std::to_string(values.size()) +
               " values, but Kalibr's " + kalibr_name(info) + " has " +
               std::to_string(names->size()) + " (" + join(*names, " ") + ")";
      return false;
    }
    for (std::size_t i = 0; i < names->size(); ++i) params[info.index_of((*names)[i])] = values[i];
  }
  int size[2] = {0, 0};
  const cv::FileNode resolution = cam["resolution"];
  if (!resolution.empty()) {
    std::vector<double> values;
    if (!number_values(resolution, &values) || values.size() != 2 ||
        values[0] != std::floor(values[0]) || values[1] != std::floor(values[1]) ||
        !(values[0] >= 0 && values[0] <= 1e6 && values[1] >= 0 && values[1] <= 1e6)) {
      *error = "cam0.resolution is not [width, height] in pixels";
      return false;
    }
    size[0] = static_cast<int>(values[0]);
    size[1] = static_cast<int>(values[1]);
  }
  int bad = -1;
  if (std::string problem = camera_problem(info.id, params, size[0], size[1], &bad);
      !problem.empty()) {
    *error = "cam0: " + problem;
    return false;
  }
  *camera = Camera(info.id, params, size[0], size[1]);
  return true;
}

}  // namespace

IoStatus format_pinhole_camera(ResultFormat format, const Intrinsics& intrinsics, int image_width,
                               int image_height, const std::string& note, std::string* text,
                               bool xml) {
  const Camera camera(intrinsics, Distortion{}, image_width, image_height);
  const ModelInfo& info = model_info(camera.model());
  try {
    switch (format) {
      case ResultFormat::kJson: {
        OrderedJson j;
        j["camcalib_version"] = kVersion;
        j["model"] = info.name;
        j["image_width"] = has_image_size(camera) ? OrderedJson(image_width) : nullptr;
        j["image_height"] = has_image_size(camera) ? OrderedJson(image_height) : nullptr;
        OrderedJson K = OrderedJson::object(), d = OrderedJson::object();
        for (const int p : info.display_order()) {
          (p < kNumCommonParams ? K : d)[info.param_names[static_cast<size_t>(p)]] =
              camera.params()[p];
        }
        j["intrinsics"] = K;
        j["distortion"] = d;
        if (!note.empty()) j["note"] = note;
        *text = j.dump(2) + "\n";
        return IoStatus::success();
      }
      case ResultFormat::kOpenCv: {
        cv::FileStorage fs(xml ? ".xml" : ".yml",
                           cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                               (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
        fs.writeComment(std::string("camcalib ") + kVersion + ", model " + info.name);
        if (!note.empty()) fs.writeComment(note);
        if (has_image_size(camera)) {
          fs << "image_width" << camera.image_width();
          fs << "image_height" << camera.image_height();
        }
        cv::Mat K(3, 3, CV_64F);
        const Eigen::Matrix3d K_eigen = camera.K();
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) K.at<double>(r, c) = K_eigen(r, c);
        }
        fs << "camera_matrix" << K;
        fs << "distortion_model" << info.name;
        fs << "distortion_coefficients" << cv::Mat(cv::Mat::zeros(5, 1, CV_64F));
        *text = fs.releaseAndGetString();
        return IoStatus::success();
      }
      default:
        break;
    }
  } catch (const std::exception& e) {
    return IoStatus::failure("", 0, std::string("cannot format the camera: ") + e.what());
  }
  return IoStatus::failure("", 0, "a camera alone is written as JSON or OpenCV YAML/XML only");
}

const char* result_format_name(ResultFormat format) {
  switch (format) {
    case ResultFormat::kJson:
      return "json";
    case ResultFormat::kOpenCv:
      return "opencv";
    case ResultFormat::kRos:
      return "ros";
    case ResultFormat::kKalibr:
      return "kalibr";
  }
  return "json";
}

std::optional<ResultFormat> parse_result_format(const std::string& name) {
  for (const ResultFormat format :
       {ResultFormat::kJson, ResultFormat::kOpenCv, ResultFormat::kRos, ResultFormat::kKalibr}) {
    if (name == result_format_name(format)) return format;
  }
  return std::nullopt;
}

std::optional<ResultFormat> result_format_from_path(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == ".json") return ResultFormat::kJson;
  if (ext == ".yaml" || ext == ".yml" || ext == ".xml") return ResultFormat::kOpenCv;
  return std::nullopt;
}

bool result_format_needs_image_size(ResultFormat format) {
  return format == ResultFormat::kRos || format == ResultFormat::kKalibr;
}

std::string check_result_format(ResultFormat format, const CalibrationOptions& options) {
  const ModelInfo& info = model_info(options.model);
  if (std::string problem = model_problem(format, info); !problem.empty()) return problem;
  if (format != ResultFormat::kKalibr) return "";
  // The parameters calibrate() estimates and Kalibr's model has no place for.
  std::vector<std::string> missing;
  if (options.estimate_skew && !kalibr_has(info, kSkew)) missing.push_back(param_name(info, kSkew));
  std::vector<std::string> holdable;
  for (const int p : coefficient_order(info)) {
    const std::string name = param_name(info, p);
    const bool estimated =
        !options.coefficients ||
        std::find(options.coefficients->begin(), options.coefficients->end(), name) !=
            options.coefficients->end();
    if (!kalibr_has(info, p) && estimated) missing.push_back(name);
    if (kalibr_has(info, p) && estimated) holdable.push_back(name);
  }
  if (missing.empty()) return "";
  const bool skew_missing = options.estimate_skew && !kalibr_has(info, kSkew);
  const bool coefficients_missing = missing.size() > (skew_missing ? 1u : 0u);
  std::string how;
  if (coefficients_missing) {
    how = holdable.empty() ? "--distortion none" : "--distortion " + join(holdable, ",");
  }
  if (skew_missing) how += std::string(how.empty() ? "" : ", ") + "without --skew";
  return "Kalibr's " + kalibr_name(info) + " model has no " + join(missing, ", ") +
         ": calibrate without " + (missing.size() > 1 ? "them" : "it") + " (" + how + ")";
}

IoStatus format_result(ResultFormat format, const CalibrationResult& result,
                       const ResultFileOptions& options, std::string* text, bool xml,
                       std::vector<std::string>* warnings) {
  if (warnings != nullptr) warnings->clear();
  // nlohmann and OpenCV report failures by exceptions; none may leave this library.
  try {
    switch (format) {
      case ResultFormat::kJson:
        *text = json_text(result, options);
        return IoStatus::success();
      case ResultFormat::kOpenCv:
        *text = opencv_text(result, options, xml, warnings);
        return IoStatus::success();
      case ResultFormat::kRos:
        return ros_text(result, options, text, warnings);
      case ResultFormat::kKalibr:
        return kalibr_text(result, options, text);
    }
  } catch (const std::exception& e) {
    std::string message = e.what();
    for (char& c : message) c = (c == '\n' || c == '\r') ? ' ' : c;
    return IoStatus::failure("", 0, "cannot format the result: " + message);
  }
  return IoStatus::failure("", 0, "unknown result format");
}


IoStatus write_result(const std::string& path, ResultFormat format,
                      const CalibrationResult& result, const ResultFileOptions& options,
                      std::vector<std::string>* warnings) {
  std::string text;
  IoStatus status = format_result(format, result, options, &text, wants_xml(path), warnings);
  if (!status.ok()) {
    status.error->file = path;
    return status;
  }
  return detail::write_file_atomically(path, text);
}

IoStatus write_comparison_json(const std::string& path, const std::vector<std::string>& files,
                               double distance, const std::vector<CameraDifference>& differences) {
  OrderedJson j;
  j["camcalib_version"] = kVersion;
  j["reference"] = files.empty() ? std::string() : files[0];
  j["distance"] = std::isfinite(distance) ? OrderedJson(distance) : OrderedJson(nullptr);
  OrderedJson list = OrderedJson::array();
  for (size_t i = 0; i < differences.size(); ++i) {
    const CameraDifference& d = differences[i];
    OrderedJson c;
    c["file"] = i + 1 < files.size() ? files[i + 1] : std::string();
    c["median_px"] = json_number_or_null(d.median_px);
    c["p95_px"] = json_number_or_null(d.p95_px);
    c["max_px"] = json_number_or_null(d.max_px);
    c["rotation_rvec"] = json_vector3(Eigen::AngleAxisd(d.R_b_a).angle() *
                                      Eigen::AngleAxisd(d.R_b_a).axis());
    c["translation"] = json_vector3(d.t_b_a);
    // What the fit used: "uncertainties" (weighted by both files' projection uncertainty,
    // focus_radius_px null: the whole image) or "central" (the pixels within
    // focus_radius_px of the centre, unweighted).
    c["fit"] = d.weighted ? "uncertainties" : "central";
    c["converged"] = d.converged;
    c["focus_radius_px"] = json_number_or_null(d.focus_radius_px);
    c["fitted_points"] = d.fitted_points;
    c["columns"] = d.columns;
    c["rows"] = d.rows;
    OrderedJson values = OrderedJson::array();
    for (const double v : d.difference_px) values.push_back(v >= 0.0 ? json_number_or_null(v) : nullptr);
    c["values_px"] = std::move(values);
    list.push_back(std::move(c));
  }
  if (!differences.empty()) {
    j["median_px"] = json_number_or_null(differences[0].median_px);
    j["p95_px"] = json_number_or_null(differences[0].p95_px);
    j["max_px"] = json_number_or_null(differences[0].max_px);
  }
  j["comparisons"] = std::move(list);
  return detail::write_file_atomically(path, j.dump(2) + "\n");
}

IoStatus write_json(const std::string& path, const CalibrationResult& result,
                    const ResultFileOptions& options) {
  return write_result(path, ResultFormat::kJson, result, options);
}

IoStatus write_opencv_yaml(const std::string& path, const CalibrationResult& result,
                           const ResultFileOptions& options, std::vector<std::string>* warnings) {
  return write_result(path, ResultFormat::kOpenCv, result, options, warnings);
}

IoStatus write_ros_yaml(const std::string& path, const CalibrationResult& result,
                        const ResultFileOptions& options, std::vector<std::string>* warnings) {
  return write_result(path, ResultFormat::kRos, result, options, warnings);
}

IoStatus write_kalibr_yaml(const std::string& path, const CalibrationResult& result,
                           const ResultFileOptions& options) {
  return write_result(path, ResultFormat::kKalibr, result, options);
}

CalibrationFile read_calibration(const std::string& path) {
  CalibrationFile out;
  auto fail = [&](int line, std::string message) {
    out.error = IoError{path, line, std::move(message)};
    return out;
  };
  std::string text;
  if (IoStatus status = detail::read_file_bounded(path, kMaxCalibrationFileBytes, &text);
      !status.ok()) {
    out.error = std::move(status.error);
    return out;
  }
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return fail(0, "empty file");

  std::string error;
  if (text[first] == '{') {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      return fail(line_of_offset(text, e.byte > 0 ? e.byte - 1 : 0),
                  std::string("invalid JSON: ") + e.what());
    } catch (const std::exception& e) {
      return fail(0, std::string("invalid JSON: ") + e.what());
    }
    // An OpenCV FileStorage JSON has camera_matrix instead: let OpenCV read it below.
    if (!(j.is_object() && j.contains("camera_matrix") && !j.contains("intrinsics"))) {
      out.format = ResultFormat::kJson;
      int line = 0;
      if (!camera_from_json(j, text, &out.camera, &error, &line)) return fail(line, error);
      if (!uncertainty_grid_from_json(j, text, &out.projection_uncertainty, &error, &line)) {
        return fail(line, error);
      }
      return out;
    }
  }

  // cv::FileStorage reads YAML only after a "%YAML" directive, which ROS camera_info files
  // (written for yaml-cpp) and Kalibr's (PyYAML) do not have.
  if (text.compare(first, 5, "%YAML") != 0 && text.compare(first, 5, "<?xml") != 0 &&
      text[first] != '{') {
    text = "%YAML:1.0\n---\n" + text;
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) return fail(0, "not a YAML, XML or JSON calibration file");
    if (const cv::FileNode cam0 = fs["cam0"]; cam0.isMap()) {
      out.format = ResultFormat::kKalibr;
      if (!camera_from_kalibr(cam0, &out.camera, &error)) return fail(0, error);
      return out;
    }
    if (!camera_from_opencv(fs, &out.camera, &out.format, &error)) return fail(0, error);
  } catch (const std::exception& e) {
    // cv::Exception's what() spans lines; keep the one-line promise of IoError.
    std::string message = e.what();
    for (char& c : message) c = (c == '\n' || c == '\r') ? ' ' : c;
    return fail(0, "cannot parse: " + message);
  }
  return out;
}

}  // namespace camcalib
