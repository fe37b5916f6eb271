#include "camcalib/io/rectify.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>  // The flags only: the codecs are loaded at run time.
#include <opencv2/imgproc.hpp>

#include "camcalib/io/detect.h"
#include "camcalib/io/undistort_dir.h"
#include "file_util.h"
#include "image_codecs.h"

namespace camcalib {

namespace {

// A camera from one object of camcalib JSON ("model", "intrinsics", "distortion",
// "image_width", "image_height"); false with `*problem` set when something is missing.
bool camera_from_object(const nlohmann::json& j, Camera* camera, std::string* problem) {
  if (!j.is_object() || !j.contains("model") || !j["model"].is_string()) {
    *problem = "a camera has no \"model\"";
    return false;
  }
  const std::optional<CameraModel> model = model_from_name(j["model"].get<std::string>());
  if (!model) {
    *problem = "\"model\" " + j["model"].get<std::string>() + " is not a lens model";
    return false;
  }
  const ModelInfo& info = model_info(*model);
  CameraParams params = CameraParams::Zero(info.num_params);
  for (int p = 0; p < info.num_params; ++p) {
    const std::string& name = info.param_names[static_cast<size_t>(p)];
    const char* group = p < kNumCommonParams ? "intrinsics" : "distortion";
    if (!j.contains(group) || !j[group].is_object() || !j[group].contains(name) ||
        !j[group][name].is_number()) {
      *problem = std::string("a camera has no number \"") + group + "\": {\"" + name + "\"}";
      return false;
    }
    params[p] = j[group][name].get<double>();
  }
  int width = 0, height = 0;
  if (j.contains("image_width") && j["image_width"].is_number_integer()) width = j["image_width"].get<int>();
  if (j.contains("image_height") && j["image_height"].is_number_integer()) height = j["image_height"].get<int>();
  *camera = Camera(*model, params, width, height);
  return true;
}

bool vector3(const nlohmann::json& j, Eigen::Vector3d* v) {
  if (!j.is_array() || j.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    if (!j[static_cast<size_t>(i)].is_number()) return false;
    (*v)[i] = j[static_cast<size_t>(i)].get<double>();
  }
  return true;
}

}  // namespace

StereoFile read_stereo_calibration(const std::string& path) {
  StereoFile file;
  std::string text;
  if (IoStatus read = detail::read_file_bounded(path, 64u << 20, &text); !read.ok()) {
    file.error = read.error;
    return file;
  }
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') {
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded()) {
      file.error = IoError{path, 0, "not valid JSON"};
      return file;
    }
    if (!j.contains("cameras") || !j["cameras"].is_array() || j["cameras"].size() < 2) {
      file.error = IoError{path, 0, "not a rig file: no \"cameras\" array of two or more cameras"};
      return file;
    }
    Camera* cameras[] = {&file.camera1, &file.camera2};
    SE3 T_cam_ref[2];
    for (size_t c = 0; c < 2; ++c) {
      const nlohmann::json& object = j["cameras"][c];
      std::string problem;
      if (!camera_from_object(object, cameras[c], &problem)) {
        file.error = IoError{path, 0, "camera " + std::to_string(c) + ": " + problem};
        return file;
      }
      file.names.push_back(object.contains("name") && object["name"].is_string() ? object["name"].get<std::string>()
                                                                                 : "cam" + std::to_string(c));
      Eigen::Vector3d rvec, tvec;
      if (!object.contains("T_cam_ref") || !vector3(object["T_cam_ref"]["rvec"], &rvec) ||
          !vector3(object["T_cam_ref"]["tvec"], &tvec)) {
        file.error = IoError{path, 0, "camera " + file.names.back() + " has no \"T_cam_ref\" {\"rvec\", \"tvec\"}"};
        return file;
      }
      T_cam_ref[c] = SE3::from_rvec_tvec(rvec, tvec);
    }
    file.T_2_1 = T_cam_ref[1] * T_cam_ref[0].inverse();
    return file;
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    cv::Mat M1, D1, M2, D2, R, T;
    fs["M1"] >> M1;
    fs["D1"] >> D1;
    fs["M2"] >> M2;
    fs["D2"] >> D2;
    fs["R"] >> R;
    fs["T"] >> T;
    int width = 0, height = 0;
    fs["image_width"] >> width;
    fs["image_height"] >> height;
    for (const auto& [name, m, rows, cols] :
         std::vector<std::tuple<const char*, cv::Mat*, int, int>>{
             {"M1", &M1, 3, 3}, {"M2", &M2, 3, 3}, {"R", &R, 3, 3}, {"T", &T, 3, 1}}) {
      if (m->rows * m->cols != rows * cols) {
        file.error = IoError{path, 0, std::string("no ") + std::to_string(rows) + "x" + std::to_string(cols) + " matrix " +
                                          name + " (an OpenCV stereo file has M1 D1 M2 D2 R T)"};
        return file;
      }
      m->convertTo(*m, CV_64F);
    }
    Camera* cameras[] = {&file.camera1, &file.camera2};
    cv::Mat* Ms[] = {&M1, &M2};
    cv::Mat* Ds[] = {&D1, &D2};
    for (int c = 0; c < 2; ++c) {
      cv::Mat D;
      Ds[c]->convertTo(D, CV_64F);
      const int n = static_cast<int>(D.total());
      if (n != 4 && n != 5 && n != 8) {
        file.error = IoError{path, 0, std::string(c == 0 ? "D1" : "D2") + " has " + std::to_string(n) +
                                          " coefficients; 4, 5 or 8 are read"};
        return file;
      }
      const CameraModel model = n == 8 ? CameraModel::kOpencv8 : CameraModel::kPinholeRadtan;
      const ModelInfo& info = model_info(model);
      CameraParams params = CameraParams::Zero(info.num_params);
      const cv::Mat& M = *Ms[c];
      params[kFx] = M.at<double>(0, 0);
      params[kFy] = M.at<double>(1, 1);
      params[kCx] = M.at<double>(0, 2);
      params[kCy] = M.at<double>(1, 2);
      params[kSkew] = M.at<double>(0, 1);
      for (int i = 0; i < n && i < static_cast<int>(info.opencv_order.size()); ++i) {
        params[info.index_of(info.opencv_order[static_cast<size_t>(i)])] = D.at<double>(i);
      }
      *cameras[c] = Camera(model, params, width, height);
    }
    Eigen::Matrix3d R_e;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
      t[r] = T.at<double>(r);
      for (int c = 0; c < 3; ++c) R_e(r, c) = R.at<double>(r, c);
    }
    file.T_2_1 = SE3(R_e, t);
  } catch (const cv::Exception& e) {
    file.error = IoError{path, 0, std::string("not a camcalib rig JSON or an OpenCV stereo YAML (") + e.what() + ")"};
  }
  return file;
}

RectifyResult rectify_stereo_dirs(const StereoFile& stereo, const std::string& name1, const std::string& dir1,
                                  const std::string& name2, const std::string& dir2,
                                  const std::string& out_dir, const RectifyOptions& options) {
  RectifyResult result;
  if (IoStatus s = stereo_rectification(stereo.camera1, stereo.camera2, stereo.T_2_1, &result.rectification);
      !s.ok()) {
    result.errors.push_back({"", 0, s.error->message});
    return result;
  }
  const StereoRectification& rect = result.rectification;
  std::vector<std::string> names[2];
  const std::string dirs[2] = {dir1, dir2};
  for (int c = 0; c < 2; ++c) {
    IoError error;
    if (!list_image_files(dirs[c], &names[c], nullptr, &error)) {
      result.errors.push_back(error);
    } else if (names[c].empty()) {
      result.errors.push_back({dirs[c], 0, "holds no image file"});
    }
  }
  std::error_code ec;
  for (const std::string& dir : dirs) {
    if (std::filesystem::exists(out_dir, ec) && std::filesystem::equivalent(dir, out_dir, ec)) {
      result.errors.push_back({out_dir, 0, "--out is an input directory"});
    }
  }
  if (!result.errors.empty()) return result;
  const FrameMatch match = match_frames({name1, name2}, {names[0], names[1]}, options.match);
  if (!match.errors.empty()) {
    for (const IoError& e : match.errors) {
      result.errors.push_back({(e.file == name1 ? dir1 : e.file == name2 ? dir2 : e.file), e.line, e.message});
    }
    return result;
  }
  std::vector<int> of_frame[2];
  for (int c = 0; c < 2; ++c) {
    of_frame[c].assign(match.frame_names.size(), -1);
    for (size_t k = 0; k < match.frames[static_cast<size_t>(c)].size(); ++k) {
      of_frame[c][static_cast<size_t>(match.frames[static_cast<size_t>(c)][k])] = static_cast<int>(k);
    }
  }
  cv::Mat maps[2][2];
  cv::initUndistortRectifyMap(rect.M1, rect.D1, rect.R1, rect.P1, rect.image_size, CV_32FC1, maps[0][0], maps[0][1]);
  cv::initUndistortRectifyMap(rect.M2, rect.D2, rect.R2, rect.P2, rect.image_size, CV_32FC1, maps[1][0], maps[1][1]);
  const std::string out_names[2] = {name1, name2};
  for (const std::string& name : out_names) {
    std::filesystem::create_directories(std::filesystem::path(out_dir) / name, ec);
    if (ec) {
      result.errors.push_back({(std::filesystem::path(out_dir) / name).string(), 0, "cannot create the directory: " + ec.message()});
      return result;
    }
  }
  double sum_abs = 0.0, sum_sq = 0.0;
  for (size_t f = 0; f < match.frame_names.size(); ++f) {
    if (of_frame[0][f] < 0 || of_frame[1][f] < 0) continue;
    cv::Mat images[2];
    std::string paths[2];
    bool usable = true;
    for (int c = 0; c < 2; ++c) {
      paths[c] = (std::filesystem::path(dirs[c]) / names[c][static_cast<size_t>(of_frame[c][f])]).string();
      images[c] = detail::imread(paths[c], cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
      if (images[c].empty() || images[c].size() != rect.image_size) {
        result.warnings.push_back({paths[c], 0, images[c].empty() ? "cannot be read; pair skipped"
                                                                   : "is not of the calibration's image size; pair skipped"});
        usable = false;
      }
    }
    if (!usable) continue;
    ++result.num_pairs;
    for (int c = 0; c < 2; ++c) {
      cv::Mat rectified;
      cv::remap(images[c], rectified, maps[c][0], maps[c][1], cv::INTER_LINEAR);
      const std::string out = (std::filesystem::path(out_dir) / out_names[c] /
                               names[c][static_cast<size_t>(of_frame[c][f])]).string();
      if (!detail::imwrite(out, rectified)) {
        result.errors.push_back({out, 0, "cannot write the rectified image"});
        return result;
      }
      result.written.push_back(out);
    }
    if (!options.pattern) continue;
    DetectedCorners corners[2];
    bool found = true;
    for (int c = 0; c < 2 && found; ++c) {
      cv::Mat gray = images[c];
      if (gray.channels() == 3) cv::cvtColor(images[c], gray, cv::COLOR_BGR2GRAY);
      if (gray.channels() == 4) cv::cvtColor(images[c], gray, cv::COLOR_BGRA2GRAY);
      // A 5-pixel half window for the classic detector's cornerSubPix (OpenCV's sample
      // uses 11): the large window pulls corners next to a shadow off the corner by
      // several pixels (data/README.md, left02), which would measure the detector, not
      // the rectification.
      DetectOptions detect;
      detect.subpix_half_window = 5;
      found = detect_chessboard(gray, *options.pattern, &corners[c], detect);
    }
    if (!found) {
      result.warnings.push_back({paths[0], 0, "no board in both images of the pair; not measured"});
      continue;
    }
    std::vector<cv::Point2d> pixels[2], rectified[2];
    for (int c = 0; c < 2; ++c) {
      for (const Eigen::Vector2d& p : corners[c].pixels) pixels[c].emplace_back(p.x(), p.y());
      cv::undistortPoints(pixels[c], rectified[c], c == 0 ? rect.M1 : rect.M2, c == 0 ? rect.D1 : rect.D2,
                          c == 0 ? rect.R1 : rect.R2, c == 0 ? rect.P1 : rect.P2);
    }
    std::string problem;
    if (!detail::pair_rectified_corners(rectified[0], &rectified[1],
                                        pattern_is_ambiguous(*options.pattern), &problem)) {
      result.warnings.push_back({paths[0], 0, problem + "; not measured"});
      continue;
    }
    ++result.measured_pairs;
    for (size_t i = 0; i < rectified[0].size(); ++i) {
      const double d = rect.vertical ? rectified[1][i].x - rectified[0][i].x : rectified[1][i].y - rectified[0][i].y;
      sum_abs += std::abs(d);
      sum_sq += d * d;
      if (std::abs(d) > result.max_abs_px) {
        result.max_abs_px = std::abs(d);
        result.worst_pair = names[0][static_cast<size_t>(of_frame[0][f])];
        result.worst_point = static_cast<int>(i);
      }
      ++result.num_points;
    }
  }
  if (result.num_points > 0) {
    result.mean_abs_px = sum_abs / result.num_points;
    result.rms_px = std::sqrt(sum_sq / result.num_points);
  }
  if (result.num_pairs == 0) result.errors.push_back({dir1, 0, "no pair of images could be rectified"});
  return result;
}

namespace detail {

bool pair_rectified_corners(const std::vector<cv::Point2d>& first, std::vector<cv::Point2d>* second,
                            bool ambiguous, std::string* problem) {
  if (first.size() != second->size() || first.size() < 2) {
    *problem = "the boards of the pair have " + std::to_string(first.size()) + " and " +
               std::to_string(second->size()) + " corners";
    return false;
  }
  const auto agree = [&] { return (first.back() - first.front()).dot(second->back() - second->front()) > 0.0; };
  if (agree()) return true;
  if (ambiguous) {
    std::reverse(second->begin(), second->end());
    if (agree()) return true;
    std::reverse(second->begin(), second->end());
  }
  *problem = "the corners of the pair's boards run in opposite directions (numbered from "
             "different ends)";
  return false;
}

}  // namespace detail

}  // namespace camcalib
