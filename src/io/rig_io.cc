#include "camcalib/io/rig_io.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include "file_util.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/version.h"

namespace camcalib {

namespace {

using OrderedJson = nlohmann::ordered_json;

std::string stem(const std::string& file) { return std::filesystem::path(file).stem().string(); }
std::string base(const std::string& file) { return std::filesystem::path(file).filename().string(); }

// The last run of digits in a file's stem, as a number; nothing when it has none.
std::optional<long> number_in(const std::string& file) {
  const std::string s = stem(file);
  size_t end = s.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(s[end - 1]))) --end;
  if (end == 0) return std::nullopt;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(s[begin - 1]))) --begin;
  if (end - begin > 9) return std::nullopt;
  return std::stol(s.substr(begin, end - begin));
}

}  // namespace

FrameMatch match_frames(const std::vector<std::string>& camera_names,
                        const std::vector<std::vector<std::string>>& files, FrameMatching mode) {
  FrameMatch match;
  const size_t n = files.size();
  match.frames.assign(n, {});
  if (n == 0) return match;
  if (mode == FrameMatching::kOrder) {
    for (size_t c = 1; c < n; ++c) {
      if (files[c].size() != files[0].size()) {
        match.errors.push_back({camera_names[c], 0,
                                "--match order pairs the files by position, but camera " +
                                    camera_names[c] + " has " + std::to_string(files[c].size()) +
                                    " files and " + camera_names[0] + " has " +
                                    std::to_string(files[0].size())});
      }
    }
    if (!match.errors.empty()) return match;
    for (size_t k = 0; k < files[0].size(); ++k) match.frame_names.push_back(stem(files[0][k]));
    for (size_t c = 0; c < n; ++c) {
      for (size_t k = 0; k < files[c].size(); ++k) match.frames[c].push_back(static_cast<int>(k));
    }
    return match;
  }
  // Identical stems in every camera's list?
  bool identical = true;
  std::set<std::string> reference;
  for (const std::string& f : files[0]) reference.insert(stem(f));
  for (size_t c = 1; c < n && identical; ++c) {
    for (const std::string& f : files[c]) identical = identical && reference.count(stem(f)) > 0;
  }
  std::vector<std::vector<std::string>> keys(n);
  // One camera (a rig of one) needs no matching: its frames are its files.
  identical = identical || n == 1;
  if (identical) {
    for (size_t c = 0; c < n; ++c) {
      for (const std::string& f : files[c]) keys[c].push_back(stem(f));
    }
  } else {
    for (size_t c = 0; c < n; ++c) {
      std::map<long, std::string> seen;
      for (const std::string& f : files[c]) {
        const std::optional<long> number = number_in(f);
        if (!number) {
          match.errors.push_back({f, 0, "the file name has no frame number to match it with the "
                                        "other cameras' files (name them alike, e.g. left01 and "
                                        "right01, or use --match order)"});
          continue;
        }
        if (const auto it = seen.find(*number); it != seen.end()) {
          match.errors.push_back({f, 0, "frame number " + std::to_string(*number) +
                                            " is used by " + base(it->second) + " too (camera " +
                                            camera_names[c] + ")"});
          continue;
        }
        seen[*number] = f;
        keys[c].push_back(std::to_string(*number));
      }
    }
    if (!match.errors.empty()) return match;
  }
  // Frames in order of first appearance, the reference's first.
  std::map<std::string, int> index;
  for (size_t c = 0; c < n; ++c) {
    for (size_t k = 0; k < keys[c].size(); ++k) {
      auto [it, inserted] = index.emplace(keys[c][k], static_cast<int>(match.frame_names.size()));
      if (inserted) match.frame_names.push_back(identical ? keys[c][k] : stem(files[c][k]));
      match.frames[c].push_back(it->second);
    }
  }
  // Every camera shares some frame with another.
  std::vector<int> count(match.frame_names.size(), 0);
  for (size_t c = 0; c < n; ++c) {
    for (int f : match.frames[c]) ++count[static_cast<size_t>(f)];
  }
  // Two cameras without a frame in common: one error naming both.
  if (n == 2 && std::none_of(count.begin(), count.end(), [](int k) { return k > 1; })) {
    const auto example = [&](size_t c) {
      return files[c].empty() ? std::string("(no files)") : base(files[c].front());
    };
    match.errors.push_back({camera_names[0], 0,
                            "no frame in common with " + camera_names[1] + " (their files, e.g. " +
                                example(0) + " and " + example(1) +
                                ", match by neither name nor number; --match order pairs them by position)"});
    return match;
  }
  for (size_t c = 0; c < n && n > 1; ++c) {
    const bool shares = std::any_of(match.frames[c].begin(), match.frames[c].end(),
                                    [&](int f) { return count[static_cast<size_t>(f)] > 1; });
    if (!shares) {
      std::string example = files[c].empty() ? std::string("(no files)") : base(files[c].front());
      match.errors.push_back({camera_names[c], 0,
                              "no frame in common with any other camera (its files, e.g. " +
                                  example + ", match none of theirs by name or number)"});
    }
  }
  return match;
}

namespace {

cv::Mat camera_matrix(const Camera& camera) {
  cv::Mat K(3, 3, CV_64F);
  const Eigen::Matrix3d K_eigen = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = K_eigen(r, c);
  }
  return K;
}

cv::Mat distortion_vector(const Camera& camera) {
  const ModelInfo& info = model_info(camera.model());
  cv::Mat D(static_cast<int>(info.opencv_order.size()), 1, CV_64F);
  for (size_t i = 0; i < info.opencv_order.size(); ++i) {
    D.at<double>(static_cast<int>(i), 0) = camera.params()[camera.param_index(info.opencv_order[i])];
  }
  return D;
}

std::string yaml_list(const std::vector<double>& values) {
  std::string out = "[";
  for (size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + detail::format_double(values[i]);
  return out + "]";
}

OrderedJson vector3(const Eigen::Vector3d& v) { return OrderedJson::array({v.x(), v.y(), v.z()}); }

std::vector<std::vector<int>> overlaps(const RigResult& result) {
  const size_t n = result.cameras.size();
  std::vector<std::set<int>> seen(n);
  for (size_t c = 0; c < n; ++c) {
    for (size_t k = 0; k < result.cameras[c].frames.size(); ++k) {
      if (k < result.cameras[c].calibration.views.size() && result.cameras[c].calibration.views[k].used) {
        seen[c].insert(result.cameras[c].frames[k]);
      }
    }
  }
  std::vector<std::vector<int>> out(n);
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      const bool shared = std::any_of(seen[a].begin(), seen[a].end(), [&](int f) { return seen[b].count(f) > 0; });
      if (shared) out[a].push_back(static_cast<int>(b));
    }
  }
  return out;
}

ResultFileOptions camera_file_options(const RigResult& result, const RigFileOptions& options, size_t c) {
  ResultFileOptions file;
  file.camera_name = result.cameras[c].name;
  file.board = options.board;
  if (!options.calibration.empty()) {
    file.calibration = options.calibration[options.calibration.size() == 1 ? 0 : std::min(c, options.calibration.size() - 1)];
  }
  return file;
}

IoStatus json_text(const RigResult& result, const RigFileOptions& options, std::string* text) {
  OrderedJson j;
  j["camcalib_version"] = kVersion;
  j["reference"] = result.cameras.empty() ? "" : result.cameras[0].name;
  j["rms_px"] = result.rms_px;
  // As each camera's (and a single camera's file): points = inliers + outliers.
  int all_points = 0;
  for (const RigCameraResult& camera : result.cameras) all_points += camera.calibration.num_points_all;
  j["points"] = all_points;
  j["inliers"] = result.num_points;
  j["outliers"] = all_points - result.num_points;
  OrderedJson cameras = OrderedJson::array();
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const RigCameraResult& camera = result.cameras[c];
    std::string single;
    const IoStatus status = format_result(ResultFormat::kJson, camera.calibration,
                                          camera_file_options(result, options, c), &single);
    if (!status.ok()) return status;
    OrderedJson object;
    object["name"] = camera.name;
    const OrderedJson parsed = OrderedJson::parse(single);
    for (const auto& [key, value] : parsed.items()) {
      if (key != "camcalib_version") object[key] = value;
    }
    OrderedJson pose;
    pose["rvec"] = vector3(camera.T_cam_ref.rvec());
    pose["tvec"] = vector3(camera.T_cam_ref.translation());
    pose["std_dev"] = {{"rotation_deg", vector3(camera.T_cam_ref_std_dev.head<3>())},
                       {"translation", vector3(camera.T_cam_ref_std_dev.tail<3>())}};
    OrderedJson views = object["views"];
    for (size_t k = 0; k < views.size() && k < camera.frames.size(); ++k) {
      views[k]["frame"] = camera.frames[k];
    }
    object["views"] = views;
    object["T_cam_ref"] = pose;
    cameras.push_back(std::move(object));
  }
  j["cameras"] = std::move(cameras);
  OrderedJson frames = OrderedJson::array();
  for (const RigFrameResult& frame : result.frames) {
    OrderedJson f;
    f["name"] = frame.name;
    f["cameras"] = frame.num_cameras;
    if (frame.used) {
      f["rms_px"] = frame.rms_px;
      f["rvec"] = vector3(frame.T_ref_board.rvec());
      f["tvec"] = vector3(frame.T_ref_board.translation());
    } else {
      f["used"] = false;
    }
    frames.push_back(std::move(f));
  }
  j["frames"] = std::move(frames);
  j["solver"] = {{"iterations", result.iterations}, {"converged", result.converged},
                 {"seconds", result.seconds}};
  *text = j.dump(2) + "\n";
  return IoStatus::success();
}

IoStatus kalibr_text(const RigResult& result, const RigFileOptions& options, std::string* text) {
  std::string out = "%YAML 1.1\n---\n# camcalib " + std::string(kVersion) + ": Kalibr camchain, " +
                    std::to_string(result.cameras.size()) + " cameras\n";
  const std::vector<std::vector<int>> overlap = overlaps(result);
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    std::string single;
    const IoStatus status = format_result(ResultFormat::kKalibr, result.cameras[c].calibration,
                                          camera_file_options(result, options, c), &single);
    if (!status.ok()) {
      return IoStatus::failure("", 0, "camera " + result.cameras[c].name + ": " + status.error->message);
    }
    const size_t at = single.find("\ncam0:\n");
    if (at == std::string::npos) return IoStatus::failure("", 0, "internal: no cam0 in Kalibr's text");
    std::string body = single.substr(at + 7);
    // The single-camera text's overlaps are empty; the rig's follow.
    const size_t line = body.find("  cam_overlaps: []\n");
    if (line != std::string::npos) body.erase(line, std::string("  cam_overlaps: []\n").size());
    out += "cam" + std::to_string(c) + ":\n";
    if (c > 0) {
      // T_cn_cnm1 = T_cn_ref * T_ref_cnm1: camera n-1 to camera n.
      const Eigen::Matrix4d T = (result.cameras[c].T_cam_ref * result.cameras[c - 1].T_cam_ref.inverse()).matrix();
      out += "  T_cn_cnm1:\n";
      for (int r = 0; r < 4; ++r) {
        // Indented below the key: YAML either way, and cv::FileStorage accepts only this.
        out += "    - " + yaml_list({T(r, 0), T(r, 1), T(r, 2), T(r, 3)}) + "\n";
      }
    }
    std::vector<double> ov(overlap[c].begin(), overlap[c].end());
    std::string list = "[";
    for (size_t i = 0; i < overlap[c].size(); ++i) list += (i ? ", " : "") + std::to_string(overlap[c][i]);
    out += "  cam_overlaps: " + list + "]\n";
    out += body;
  }
  *text = std::move(out);
  return IoStatus::success();
}

IoStatus opencv_text(const StereoRectification& s, const RigResult& result, bool xml, std::string* text) {
  try {
    cv::FileStorage fs(xml ? ".xml" : ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs.writeComment("Stereo calibration written by camcalib " + std::string(kVersion) + " (" +
                    result.cameras[0].name + " = camera 1, " + result.cameras[1].name +
                    " = camera 2): M1 D1 M2 D2 as OpenCV's intrinsics.yml, R T E F from camera 1 "
                    "to camera 2, R1 R2 P1 P2 Q from cv::stereoRectify (CALIB_ZERO_DISPARITY, "
                    "alpha -1)");
    fs << "image_width" << s.image_size.width << "image_height" << s.image_size.height;
    fs << "M1" << s.M1 << "D1" << s.D1 << "M2" << s.M2 << "D2" << s.D2;
    fs << "R" << s.R << "T" << s.T << "E" << s.E << "F" << s.F;
    fs << "R1" << s.R1 << "R2" << s.R2 << "P1" << s.P1 << "P2" << s.P2 << "Q" << s.Q;
    fs << "rms_px" << result.rms_px;
    *text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return IoStatus::failure("", 0, std::string("OpenCV could not write the file: ") + e.what());
  }
  return IoStatus::success();
}

std::vector<double> values(const cv::Mat& m) {
  std::vector<double> out;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) out.push_back(m.at<double>(r, c));
  }
  return out;
}

std::string ros_matrix(const char* name, int rows, int cols, const std::vector<double>& data) {
  return std::string(name) + ":\n  rows: " + std::to_string(rows) + "\n  cols: " + std::to_string(cols) +
         "\n  data: " + yaml_list(data) + "\n";
}

std::string ros_text(const StereoRectification& s, const RigResult& result, int c) {
  const Camera& camera = result.cameras[static_cast<size_t>(c)].calibration.camera;
  const ModelInfo& info = model_info(camera.model());
  // Short comment lines: cv::FileStorage refuses a file whose first line is long.
  std::string out = "# camcalib " + std::string(kVersion) + ": ROS camera_info, camera " +
                    std::to_string(c + 1) + " of a stereo pair\n# (" + result.cameras[0].name +
                    ", " + result.cameras[1].name + "), rectified as cv::stereoRectify with "
                    "zero disparity\n";
  out += "image_width: " + std::to_string(s.image_size.width) + "\n";
  out += "image_height: " + std::to_string(s.image_size.height) + "\n";
  out += "camera_name: \"" + result.cameras[static_cast<size_t>(c)].name + "\"\n";
  out += ros_matrix("camera_matrix", 3, 3, values(c == 0 ? s.M1 : s.M2));
  out += "distortion_model: " + info.ros_distortion_model + "\n";
  const cv::Mat& D = c == 0 ? s.D1 : s.D2;
  out += ros_matrix("distortion_coefficients", 1, D.rows, values(D));
  out += ros_matrix("rectification_matrix", 3, 3, values(c == 0 ? s.R1 : s.R2));
  out += ros_matrix("projection_matrix", 3, 4, values(c == 0 ? s.P1 : s.P2));
  return out;
}

std::string ros_path(const std::string& path, const std::string& name) {
  const std::filesystem::path p(path);
  // camera_info files are YAML whatever the extension given.
  std::string ext = p.extension().string();
  if (ext != ".yaml" && ext != ".yml") ext = ".yaml";
  return (p.parent_path() / (p.stem().string() + "-" + name + ext)).string();
}

}  // namespace

IoStatus stereo_rectification(const Camera& camera1, const Camera& camera2, const SE3& T_2_1,
                              StereoRectification* out) {
  for (const Camera* camera : {&camera1, &camera2}) {
    const ModelInfo& info = model_info(camera->model());
    if (info.opencv_order.empty() || info.ros_distortion_model == "equidistant") {
      return IoStatus::failure("", 0, "OpenCV's stereo calibration has no " + info.name +
                                          " model (only pinhole-radtan and opencv8)");
    }
    if (camera->image_width() <= 0 || camera->image_height() <= 0) {
      return IoStatus::failure("", 0, "stereo rectification needs the image size (--image-size WxH)");
    }
  }
  if (camera1.image_width() != camera2.image_width() || camera1.image_height() != camera2.image_height()) {
    return IoStatus::failure("", 0, "OpenCV's stereo rectification needs both cameras' images of one size; they are " +
                                        std::to_string(camera1.image_width()) + "x" + std::to_string(camera1.image_height()) +
                                        " and " + std::to_string(camera2.image_width()) + "x" +
                                        std::to_string(camera2.image_height()));
  }
  StereoRectification& s = *out;
  s.image_size = cv::Size(camera1.image_width(), camera1.image_height());
  s.M1 = camera_matrix(camera1);
  s.D1 = distortion_vector(camera1);
  s.M2 = camera_matrix(camera2);
  s.D2 = distortion_vector(camera2);
  s.R = cv::Mat(3, 3, CV_64F);
  s.T = cv::Mat(3, 1, CV_64F);
  const Eigen::Matrix3d R = T_2_1.rotation();
  const Eigen::Vector3d t = T_2_1.translation();
  for (int r = 0; r < 3; ++r) {
    s.T.at<double>(r, 0) = t[r];
    for (int c = 0; c < 3; ++c) s.R.at<double>(r, c) = R(r, c);
  }
  // E = [T]_x R, F = M2^-T E M1^-1 scaled to F(2,2) = 1, as cv::stereoCalibrate returns
  // them. When F(2,2) is (near) 0 (e.g. a purely vertical or forward baseline through the
  // principal points) that scale does not exist: F is then scaled to unit Frobenius norm.
  const Eigen::Matrix3d E = skew(t) * R;
  Eigen::Matrix3d F = camera2.K().inverse().transpose() * E * camera1.K().inverse();
  const double F_norm = F.norm();
  if (F_norm > 0.0) {
    if (std::abs(F(2, 2)) > 1e-12 * F_norm) {
      F /= F(2, 2);
    } else {
      F /= F_norm;
    }
  }
  // OpenCV's stereo functions (stereoRectify, the M1 M2 of the file) ignore skew.
  s.warnings.clear();
  detail::add_skew_warning(camera1, "OpenCV stereo (M1)", &s.warnings);
  detail::add_skew_warning(camera2, "OpenCV stereo (M2)", &s.warnings);
  s.E = cv::Mat(3, 3, CV_64F);
  s.F = cv::Mat(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      s.E.at<double>(r, c) = E(r, c);
      s.F.at<double>(r, c) = F(r, c);
    }
  }
  try {
    cv::stereoRectify(s.M1, s.D1, s.M2, s.D2, s.image_size, s.R, s.T, s.R1, s.R2, s.P1, s.P2, s.Q,
                      cv::CALIB_ZERO_DISPARITY, -1, s.image_size);
  } catch (const cv::Exception& e) {
    return IoStatus::failure("", 0, std::string("cv::stereoRectify failed: ") + e.what());
  }
  if (!cv::checkRange(s.P1) || !cv::checkRange(s.P2) || !cv::checkRange(s.Q)) {
    return IoStatus::failure("", 0, "cv::stereoRectify gave non-finite matrices for this pair");
  }
  s.vertical = std::abs(s.P2.at<double>(1, 3)) > std::abs(s.P2.at<double>(0, 3));
  return IoStatus::success();
}

IoStatus format_rig_result(ResultFormat format, const RigResult& result, const RigFileOptions& options,
                           std::string* text, int ros_camera, std::vector<std::string>* warnings) {
  if (result.cameras.empty()) return IoStatus::failure("", 0, "the rig has no camera");
  switch (format) {
    case ResultFormat::kJson: return json_text(result, options, text);
    case ResultFormat::kKalibr: return kalibr_text(result, options, text);
    case ResultFormat::kOpenCv:
    case ResultFormat::kRos: {
      if (result.cameras.size() != 2) {
        return IoStatus::failure("", 0, std::string(format == ResultFormat::kRos ? "ROS stereo camera_info files"
                                                                                 : "OpenCV's stereo YAML") +
                                            " hold two cameras, the rig has " +
                                            std::to_string(result.cameras.size()) + " (use --format json or kalibr)");
      }
      StereoRectification s;
      const IoStatus status = stereo_rectification(result.cameras[0].calibration.camera,
                                                   result.cameras[1].calibration.camera,
                                                   result.cameras[1].T_cam_ref * result.cameras[0].T_cam_ref.inverse(), &s);
      if (!status.ok()) return status;
      if (warnings != nullptr) {
        for (const std::string& w : s.warnings) {
          if (std::find(warnings->begin(), warnings->end(), w) == warnings->end()) warnings->push_back(w);
        }
      }
      if (format == ResultFormat::kOpenCv) return opencv_text(s, result, options.xml, text);
      *text = ros_text(s, result, ros_camera);
      return IoStatus::success();
    }
  }
  return IoStatus::failure("", 0, "unknown format");
}

IoStatus write_rig_result(const std::string& path, ResultFormat format, const RigResult& result,
                          const RigFileOptions& options, std::vector<std::string>* written,
                          std::vector<std::string>* warnings) {
  std::vector<std::pair<std::string, std::string>> files;
  RigFileOptions file_options = options;
  file_options.xml = detail::lower_extension(path) == ".xml";
  const int count = format == ResultFormat::kRos ? static_cast<int>(result.cameras.size()) : 1;
  for (int c = 0; c < count; ++c) {
    std::string text;
    IoStatus status = format_rig_result(format, result, file_options, &text, c, warnings);
    if (!status.ok()) {
      status.error->file = path;
      return status;
    }
    files.emplace_back(format == ResultFormat::kRos ? ros_path(path, result.cameras[static_cast<size_t>(c)].name) : path,
                       std::move(text));
  }
  for (const auto& [file, text] : files) {
    const IoStatus status = detail::write_file_atomically(file, text);
    if (!status.ok()) return status;
    if (written) written->push_back(file);
  }
  return IoStatus::success();
}

}  // namespace camcalib
