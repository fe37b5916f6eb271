// calib_app rig: flags -> frames matched by file name -> calibrate_rig() -> the rig file
// and the summary. Exit codes as for one camera: 2 usage, 3 input, 4 calibration failed.
#include "rig_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "camcalib/io/charuco.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/io/detect.h"
#include "camcalib/io/rectify.h"
#include "camcalib/io/result_io.h"
#include "camcalib/io/rig_io.h"
#include "camcalib/io/rig_report.h"
#include "camcalib/io/report.h"
#include "camcalib/rig.h"
#include "camcalib/uncertainty.h"
#include "camcalib/version.h"
#include "image_files.h"
#include "positive.h"

namespace camcalib::app {

namespace {

enum ExitCode : int { kExitSuccess = 0, kExitUsage = 2, kExitInput = 3, kExitCalibration = 4 };

void print_error(const std::string& message) { std::cerr << "calib_app: error: " << message << "\n"; }

std::string fmt(const char* f, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, f, v);
  return buffer;
}

// NAME=VALUE, or VALUE alone (for every camera) when `allow_all`.
struct Assignment {
  std::string name;  // Empty: every camera.
  std::string value;
};
std::optional<Assignment> split_assignment(const std::string& text, bool allow_all) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos) {
    if (!allow_all) return std::nullopt;
    return Assignment{"", text};
  }
  if (eq == 0 || eq + 1 == text.size()) return std::nullopt;
  return Assignment{text.substr(0, eq), text.substr(eq + 1)};
}

bool parse_size(const std::string& text, int* w, int* h) {
  int a = 0, b = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X') ||
      a <= 0 || b <= 0) {
    return false;
  }
  *w = a;
  *h = b;
  return true;
}

struct RigAppOptions {
  std::vector<std::string> corners, images, models, sizes, guesses;
  std::string pattern, match = "name", output, format, distortion, report;
  std::string target = "chessboard", dictionary = "DICT_5X5_100", detector;
  double square = 1.0, marker = 0.0;
  bool fix_intrinsics = false, keep_outliers = false, quiet = false, verbose = false;
  int threads = 0;
};

struct CameraInput {
  std::string name, dir;
  std::vector<View> views;
  std::vector<std::string> files;
  int rows = 0, cols = 0;
  int image_width = 0, image_height = 0;
  int num_images = 0;  ///< With --images: the images looked at.
};

}  // namespace

int run_rig(int argc, char** argv, const std::string& docs) {
  CLI::App app{"Calibrates a rig of cameras (stereo or more, partial overlap): every camera's\n"
               "intrinsics and each camera's pose relative to the first (the reference).",
               "calib_app rig"};
  RigAppOptions o;
  app.add_option("--corners", o.corners, "NAME=DIR: a camera's corner files (reference first)");
  app.add_option("--images", o.images,
                 "NAME=DIR or NAME='PATTERN': a camera's images, a directory or a quoted glob "
                 "pattern ('img/left*.jpg'; reference first)");
  app.add_option("--pattern", o.pattern,
                 "COLSxROWS, with --images: a chessboard's inner corners, a ChArUco board's squares");
  app.add_option("--target", o.target,
                 "With --images: the board, chessboard or charuco (an OpenCV ChArUco board: "
                 "needs --marker; partial views are used); circle grids are refused")
      ->check(CLI::IsMember({"chessboard", "charuco", "circles", "acircles"}));
  app.add_option("--marker", o.marker, "With --target charuco: the side of a marker, in the unit of --square")
      ->check(positive_number());
  app.add_option("--dictionary", o.dictionary, "With --target charuco: the markers' cv::aruco dictionary");
  app.add_option("--detector", o.detector, "With --images and a chessboard: auto (default), sb or classic")
      ->check(CLI::IsMember({"auto", "sb", "classic"}));
  app.add_option("--square", o.square, "Side of a board square (the unit of the translations)")
      ->check(positive_number());
  app.add_option("--model", o.models, "[NAME=]MODEL: lens model per camera, or one for all");
  app.add_option("--image-size", o.sizes, "[NAME=]WxH: image size per camera, or one for all");
  app.add_option("--distortion", o.distortion, "Coefficients to estimate, comma-separated (all cameras)");
  app.add_option("--match", o.match, "How views are matched into frames: name (default) or order")
      ->check(CLI::IsMember({"name", "order"}));
  app.add_option("--output,-o", o.output, "The rig file (.json, .yaml: OpenCV stereo)");
  app.add_option("--format", o.format, "json, kalibr, opencv (two cameras), ros (two cameras)")
      ->check(CLI::IsMember({"json", "kalibr", "opencv", "ros"}));
  app.add_flag("--fix-intrinsics", o.fix_intrinsics,
               "Hold every camera at its --initial-guess; estimate the poses only");
  app.add_option("--initial-guess", o.guesses, "NAME=FILE: a camera's calibration to start from");
  app.add_flag("--keep-outliers,--no-outlier-rejection", o.keep_outliers, "Do not reject outliers");
  app.add_option("--report", o.report, "Directory for the report (rig from above, visibility, per camera)");
  app.add_option("--threads", o.threads, "Threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("--quiet,-q", o.quiet, "Only errors");
  app.add_flag("--verbose,-v", o.verbose, "Every frame in the summary");
  app.footer("Exit codes: 0 success, 2 usage error, 3 input error (a file unreadable or\n"
             "malformed, views that cannot be matched into frames, different boards), 4\n"
             "calibration failed (a camera cannot be calibrated, cameras not connected by\n"
             "shared frames).\n\n" + docs);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    print_error(e.what());
    std::cerr << "Run 'calib_app rig --help' for the options.\n";
    return kExitUsage;
  }

  // --- Cameras, in order ---
  if (o.corners.empty() == o.images.empty()) {
    print_error(o.corners.empty() ? "no cameras: give --corners NAME=DIR (or --images NAME=DIR) per camera"
                                  : "--corners and --images are two sources of the views: give one");
    return kExitUsage;
  }
  const bool from_images = !o.images.empty();
  if (from_images && o.pattern.empty()) {
    print_error("--images needs --pattern COLSxROWS: a chessboard's inner corners, a ChArUco board's squares");
    return kExitUsage;
  }
  int pattern_cols = 0, pattern_rows = 0;
  if (from_images && !parse_size(o.pattern, &pattern_cols, &pattern_rows)) {
    print_error("--pattern " + o.pattern + ": expected COLSxROWS, e.g. 9x6");
    return kExitUsage;
  }
  const auto given = [&](const char* flag) { return app.get_option(flag)->count() > 0; };
  if (o.target == "circles" || o.target == "acircles") {
    print_error("--target " + o.target + ": calib_app rig takes chessboards and ChArUco boards, not circle "
                "grids (corner files of circle centres, from calib_app --images ... --target " + o.target +
                " --save-corners DIR, can be given with --corners, but the rig does not correct the "
                "centres for the shift of a blob's centroid as one camera's --circle-radius does)");
    return kExitUsage;
  }
  if (!from_images) {
    for (const char* flag : {"--target", "--marker", "--dictionary", "--detector"}) {
      if (given(flag)) {
        print_error(std::string(flag) + " goes with --images (corner files hold the corners found)");
        return kExitUsage;
      }
    }
  }
  std::optional<CharucoBoard> charuco;
  if (o.target == "charuco") {
    if (!given("--marker")) {
      print_error("--target charuco needs --marker SIZE, the side of a marker in the unit of --square");
      return kExitUsage;
    }
    if (given("--detector")) {
      print_error("--detector goes with --target chessboard");
      return kExitUsage;
    }
    CharucoBoard board;
    board.squares_x = pattern_cols;
    board.squares_y = pattern_rows;
    board.marker = o.marker / o.square;
    board.dictionary = o.dictionary;
    if (const std::optional<std::string> why = check_charuco_board(board)) {
      print_error("--target charuco: " + *why);
      return kExitUsage;
    }
    charuco = board;
  } else {
    for (const char* flag : {"--marker", "--dictionary"}) {
      if (given(flag)) {
        print_error(std::string(flag) + " goes with --target charuco");
        return kExitUsage;
      }
    }
  }
  std::vector<CameraInput> cameras;
  std::map<std::string, size_t> index;
  for (const std::string& text : from_images ? o.images : o.corners) {
    const std::optional<Assignment> a = split_assignment(text, false);
    if (!a) {
      print_error(std::string(from_images ? "--images " : "--corners ") + text + ": expected NAME=DIR");
      return kExitUsage;
    }
    if (index.count(a->name)) {
      print_error("camera " + a->name + " is listed twice (" + cameras[index[a->name]].dir + " and " +
                  a->value + ")");
      return kExitUsage;
    }
    index[a->name] = cameras.size();
    CameraInput camera;
    camera.name = a->name;
    camera.dir = a->value;
    cameras.push_back(camera);
  }
  // Per-camera values: NAME=VALUE for one camera, VALUE for all.
  const auto assign = [&](const std::vector<std::string>& items, const char* flag,
                          std::vector<std::string>* out) -> bool {
    out->assign(cameras.size(), "");
    for (const std::string& text : items) {
      const std::optional<Assignment> a = split_assignment(text, true);
      if (!a) {
        print_error(std::string(flag) + " " + text + ": expected NAME=VALUE or VALUE");
        return false;
      }
      if (a->name.empty()) {
        for (std::string& v : *out) if (v.empty()) v = a->value;
      } else if (!index.count(a->name)) {
        print_error(std::string(flag) + " " + text + ": no camera is named " + a->name);
        return false;
      } else {
        (*out)[index[a->name]] = a->value;
      }
    }
    return true;
  };
  std::vector<std::string> models, sizes, guesses;
  if (!assign(o.models, "--model", &models) || !assign(o.sizes, "--image-size", &sizes) ||
      !assign(o.guesses, "--initial-guess", &guesses)) {
    return kExitUsage;
  }
  RigOptions rig_options;
  rig_options.cameras.assign(cameras.size(), CalibrationOptions{});
  rig_options.fix_intrinsics = o.fix_intrinsics;
  for (size_t c = 0; c < cameras.size(); ++c) {
    CalibrationOptions& co = rig_options.cameras[c];
    co.reject_outliers = !o.keep_outliers;
    co.num_threads = o.threads;
    if (!models[c].empty()) {
      const std::optional<CameraModel> model = model_from_name(models[c]);
      if (!model) {
        print_error("--model " + models[c] + ": not a lens model; the models are " + model_names());
        return kExitUsage;
      }
      co.model = *model;
    }
    if (!o.distortion.empty()) {
      std::vector<std::string> names;
      if (o.distortion != "none") {
        size_t start = 0;
        while (start <= o.distortion.size()) {
          const size_t comma = o.distortion.find(',', start);
          names.push_back(o.distortion.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
          if (comma == std::string::npos) break;
          start = comma + 1;
        }
      }
      co.coefficients = names;
    }
    if (!sizes[c].empty() && !parse_size(sizes[c], &cameras[c].image_width, &cameras[c].image_height)) {
      print_error("--image-size " + sizes[c] + ": expected WxH, e.g. 1280x720");
      return kExitUsage;
    }
  }
  if (o.fix_intrinsics) {
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (guesses[c].empty()) {
        print_error("--fix-intrinsics holds every camera at its guess: give --initial-guess " +
                    cameras[c].name + "=FILE");
        return kExitUsage;
      }
    }
  }
  ResultFormat format = ResultFormat::kJson;
  if (!o.format.empty() && o.output.empty()) {
    print_error("--format " + o.format + " requires --output FILE");
    return kExitUsage;
  }
  if (!o.output.empty()) {
    if (!o.format.empty()) {
      format = *parse_result_format(o.format);
    } else if (const std::optional<ResultFormat> f = result_format_from_path(o.output)) {
      format = *f;
    } else {
      print_error("--output " + o.output + ": cannot tell the format from the extension; use .json, "
                  ".yaml, or --format json|kalibr|opencv|ros");
      return kExitUsage;
    }
    if ((format == ResultFormat::kOpenCv || format == ResultFormat::kRos) && cameras.size() != 2) {
      print_error(std::string("--format ") + result_format_name(format) + " holds a stereo pair; the rig has " +
                  std::to_string(cameras.size()) + " cameras: use --format json or kalibr");
      return kExitUsage;
    }
    // A coefficient Kalibr has no place for (k3 of radtan, skew): refused before the solve,
    // as for one camera (a camera whose model comes from its guess is checked on writing).
    if (format == ResultFormat::kKalibr) {
      for (size_t c = 0; c < cameras.size(); ++c) {
        if (c < guesses.size() && !guesses[c].empty()) continue;
        if (const std::string problem = check_result_format(format, rig_options.cameras[c]);
            !problem.empty()) {
          print_error("--format kalibr: camera " + cameras[c].name + ": " + problem);
          return kExitUsage;
        }
      }
    }
  }

  if (!o.report.empty()) {
    if (const IoStatus usable = check_report_dir(o.report); !usable.ok()) {
      print_error(usable.error->to_string());
      return kExitInput;
    }
  }

  // --- Guesses ---
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (guesses[c].empty()) continue;
    const CalibrationFile guess = read_calibration(guesses[c]);
    if (!guess.ok()) {
      print_error(guess.error->to_string());
      return kExitInput;
    }
    CalibrationOptions& co = rig_options.cameras[c];
    if (!models[c].empty() && guess.camera.model() != co.model) {
      print_error(guesses[c] + ": the guess is a " + guess.camera.model_name() + " camera, but --model is " +
                  model_info(co.model).name);
      return kExitUsage;
    }
    co.model = guess.camera.model();
    co.initial_guess = guess.camera;
    if (cameras[c].image_width == 0) {
      cameras[c].image_width = guess.camera.image_width();
      cameras[c].image_height = guess.camera.image_height();
    }
  }

  // Rectification (OpenCV, ROS) and Kalibr's resolution need every image size: from the
  // images, else --image-size or the guess; refused before the work, as for one camera.
  if (!o.output.empty() && !from_images &&
      (format == ResultFormat::kOpenCv || result_format_needs_image_size(format))) {
    for (const CameraInput& camera : cameras) {
      if (camera.image_width > 0) continue;
      const std::string what = o.format.empty() ? "--output " + o.output + " (" + result_format_name(format) + ")"
                                                : "--format " + o.format;
      print_error(what + " needs every camera's image size: give --image-size " + camera.name +
                  "=WxH (or one --image-size WxH for all)");
      return kExitUsage;
    }
  }

  // One directory given for two cameras: refused before any work (the files two cameras
  // share, through patterns or links, are checked once they are listed, below).
  for (size_t a = 0; a < cameras.size(); ++a) {
    for (size_t b = a + 1; b < cameras.size(); ++b) {
      std::error_code ea, eb;
      const std::filesystem::path pa = std::filesystem::weakly_canonical(cameras[a].dir, ea);
      const std::filesystem::path pb = std::filesystem::weakly_canonical(cameras[b].dir, eb);
      if (ea || eb || pa != pb) continue;
      print_error(cameras[b].dir + ": the views of camera " + cameras[a].name + " and of camera " +
                  cameras[b].name + ": each camera needs its own views (one directory given for two cameras)");
      return kExitUsage;
    }
  }
  // Kalibr and ROS read translations in metres; --square sets the unit of the file's.
  if (!o.quiet && !o.output.empty() && (format == ResultFormat::kKalibr || format == ResultFormat::kRos) &&
      o.square > 0.5) {
    std::cerr << "calib_app: warning: the translations are in the unit of --square (" << o.square
              << " per square), but " << result_format_name(format)
              << " files are read in metres: give --square in metres (0.025 for 25 mm squares)\n";
  }

  // --- Views per camera ---
  std::vector<IoError> errors;
  for (CameraInput& camera : cameras) {
    if (!from_images) {
      CornerDirOptions dir_options;
      dir_options.limits.image_width = camera.image_width;
      dir_options.limits.image_height = camera.image_height;
      CornerDirResult dir = read_corner_dir(camera.dir, o.square, dir_options);
      for (IoError& e : dir.errors) errors.push_back(std::move(e));
      camera.views = std::move(dir.views);
      camera.files = std::move(dir.files);
      camera.rows = dir.rows;
      camera.cols = dir.cols;
    } else {
      DetectOptions detect_options;
      detect_options.num_threads = o.threads;
      detect_options.charuco = charuco;
      detect_options.detector = o.detector == "sb"        ? ChessboardDetector::kSectorBased
                                : o.detector == "classic" ? ChessboardDetector::kClassic
                                                          : ChessboardDetector::kAuto;
      // NAME=DIR, or NAME='PATTERN' (a quoted glob, as for one camera's --images).
      const ImageFiles files = resolve_images({camera.dir});
      if (files.error) {
        errors.push_back(*files.error);
        continue;
      }
      if (!o.quiet) {
        for (const std::string& note : files.notes) std::cerr << "calib_app: note: " << note << "\n";
      }
      const cv::Size pattern(pattern_cols, pattern_rows);
      DetectDirResult found =
          files.directory ? detect_corners_in_dir(camera.dir, pattern, o.square, detect_options)
                          : detect_corners_in_files(files.paths, camera.dir, pattern, o.square, detect_options);
      for (IoError& e : found.errors) errors.push_back(std::move(e));
      if (!o.quiet) {
        for (const IoError& w : found.warnings) std::cerr << "calib_app: warning: " << w.to_string() << "\n";
        // Most images without the board: most often a wrong --pattern.
        if (!charuco && found.num_without_board > 0 && 2 * found.num_without_board >= found.num_images) {
          std::cerr << "calib_app: warning: camera " << camera.name << ": " << found.num_without_board << " of "
                    << found.num_images << " images hold no chessboard of " << pattern_cols << " x "
                    << pattern_rows << " inner corners: check --pattern " << o.pattern
                    << " (the inner corners per row and per column, one fewer than the squares)\n";
        }
        // A board larger than --pattern (each view a different part of it): as for one camera.
        if (found.pattern_warning) {
          std::cerr << "calib_app: warning: camera " << camera.name << ": "
                    << found.pattern_warning->to_string() << "\n";
        }
      }
      camera.views = std::move(found.views);
      camera.files = std::move(found.files);
      camera.num_images = found.num_images;
      // A ChArUco board's views are partial, in the point format: no grid.
      camera.rows = charuco ? 0 : pattern_rows;
      camera.cols = charuco ? 0 : pattern_cols;
      if (camera.image_width > 0 && found.image_width > 0 &&
          (camera.image_width != found.image_width || camera.image_height != found.image_height)) {
        errors.push_back({camera.dir, 0, "the images are " + std::to_string(found.image_width) + " x " +
                                             std::to_string(found.image_height) + " pixels but --image-size says " +
                                             std::to_string(camera.image_width) + " x " +
                                             std::to_string(camera.image_height)});
      }
      if (camera.image_width == 0) {
        camera.image_width = found.image_width;
        camera.image_height = found.image_height;
      }
    }
  }
  if (errors.empty()) {
    // One board for all: the grid headers agree.
    for (size_t c = 1; c < cameras.size(); ++c) {
      if (cameras[c].cols > 0 && cameras[0].cols > 0 &&
          (cameras[c].cols != cameras[0].cols || cameras[c].rows != cameras[0].rows)) {
        errors.push_back({cameras[c].files.empty() ? cameras[c].dir : cameras[c].files.front(), 0,
                          "camera " + cameras[c].name + "'s corner files are of a board of " +
                              std::to_string(cameras[c].cols) + " x " + std::to_string(cameras[c].rows) +
                              " inner corners, camera " + cameras[0].name + "'s (" +
                              (cameras[0].files.empty() ? cameras[0].dir : cameras[0].files.front()) + ") of " +
                              std::to_string(cameras[0].cols) + " x " + std::to_string(cameras[0].rows) +
                              ": the cameras must see one board"});
      }
    }
  }
  FrameMatch match;
  if (errors.empty()) {
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> files;
    for (const CameraInput& camera : cameras) {
      names.push_back(camera.name);
      files.push_back(camera.files);
    }
    match = match_frames(names, files, o.match == "order" ? FrameMatching::kOrder : FrameMatching::kName);
    for (IoError& e : match.errors) errors.push_back(std::move(e));
    // Only the images holding the board are views to match: say how many those were.
    if (!match.errors.empty() && from_images) {
      for (const CameraInput& camera : cameras) {
        if (static_cast<int>(camera.views.size()) == camera.num_images) continue;
        std::cerr << "calib_app: warning: camera " << camera.name << ": the board was found in "
                  << camera.views.size() << " of its " << camera.num_images
                  << " images, and only those are matched into frames\n";
      }
    }
  }
  if (!errors.empty()) {
    // As for one camera: past five, the first five show what is wrong (--verbose: all).
    const size_t shown = o.verbose ? errors.size() : std::min<size_t>(5, errors.size());
    for (size_t i = 0; i < shown; ++i) print_error(errors[i].to_string());
    if (shown < errors.size()) {
      print_error("... and " + std::to_string(errors.size() - shown) +
                  " more errors (--verbose lists them)");
    }
    return kExitInput;
  }
  // A camera listed twice under two names (the same directory, or patterns matching the
  // same files) would calibrate a rig of one camera with a zero baseline.
  {
    std::map<std::string, size_t> owner;
    for (size_t c = 0; c < cameras.size(); ++c) {
      for (const std::string& file : cameras[c].files) {
        std::error_code ec;
        std::filesystem::path key = std::filesystem::weakly_canonical(file, ec);
        if (ec) key = std::filesystem::absolute(file, ec);
        const auto [it, inserted] = owner.emplace(key.string(), c);
        if (inserted || it->second == c) continue;
        print_error(file + ": a view of camera " + cameras[it->second].name + " and of camera " +
                    cameras[c].name + ": each camera needs its own views (the same " +
                    (from_images ? "images" : "corner files") + " given for two cameras)");
        return kExitUsage;
      }
    }
  }
  RigObservations rig;
  rig.frame_names = match.frame_names;
  for (size_t c = 0; c < cameras.size(); ++c) {
    rig.cameras.push_back({cameras[c].name, match.frames[c], cameras[c].views});
    rig_options.cameras[c].image_width = cameras[c].image_width;
    rig_options.cameras[c].image_height = cameras[c].image_height;
  }

  // --- The solve ---
  const RigResult result = calibrate_rig(rig, rig_options);
  if (!o.quiet) {
    for (const std::string& w : result.warnings) std::cerr << "calib_app: warning: " << w << "\n";
  }
  if (!result.ok()) {
    print_error(std::string("rig calibration failed (") + status_name(result.status) + "): " + result.message);
    return kExitCalibration;
  }

  // --- The file ---
  std::vector<std::string> written;
  if (!o.output.empty()) {
    RigFileOptions file_options;
    BoardInfo board;
    board.cols = cameras[0].cols;
    board.rows = cameras[0].rows;
    board.square = o.square;
    file_options.board = board;
    file_options.calibration = rig_options.cameras;
    const IoStatus status = write_rig_result(o.output, format, result, file_options, &written);
    if (!status.ok()) {
      print_error(status.error->to_string());
      return kExitInput;
    }
  }
  if (!o.report.empty()) {
    std::vector<std::vector<std::string>> image_files;
    if (from_images) {
      for (const CameraInput& camera : cameras) image_files.push_back(camera.files);
    }
    const IoStatus status = write_rig_report(o.report, rig, result, image_files);
    if (!status.ok()) {
      print_error(status.error->to_string());
      return kExitInput;
    }
  }
  if (o.quiet) return kExitSuccess;

  // --- The summary ---
  std::ostream& out = std::cout;
  out << "calib_app " << kVersion << ": " << result.message << "\n";
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const RigCameraResult& rc = result.cameras[c];
    const CalibrationResult& cr = rc.calibration;
    out << "\nCamera " << rc.name << (c == 0 ? " (reference)" : "") << ": " << cr.camera.model_name()
        << ", "
        << (cr.camera.image_width() > 0
                ? std::to_string(cr.camera.image_width()) + " x " + std::to_string(cr.camera.image_height()) + " px"
                : std::string("image size unknown (--image-size)"))
        << ", " << cr.num_used_views << " views, RMS " << fmt("%.6g", rc.rms_px) << " px";
    if (cr.num_outliers > 0) out << ", " << cr.num_outliers << " outliers rejected";
    // Its own noise, which scales its standard deviations (docs/method.md, "Rigs").
    if (cr.pixel_noise_px > 0.0) out << ", pixel noise " << fmt("%.3g", cr.pixel_noise_px) << " px per axis";
    // How far off a projected pixel may be, in the rig (docs/method.md, "Rigs").
    const UncertaintyGrid uncertainty = projection_uncertainty_grid(cr);
    if (uncertainty.centre_px >= 0.0) {
      out << "\n  Projection uncertainty at infinity (worst-direction 1-sigma): " << fmt("%.3g", uncertainty.centre_px)
          << " px at the image centre, median " << fmt("%.3g", uncertainty.median_px) << " px, max "
          << fmt("%.3g", uncertainty.max_px) << " px over the image";
    }
    out << "\n  Parameter          value        std dev\n";
    for (const int p : model_info(cr.camera.model()).display_order()) {
      const std::string name = cr.camera.param_name(p);
      out << "    " << name << std::string(name.size() < 6 ? 6 - name.size() : 1, ' ')
          << fmt("%16.8g", cr.camera.params()[p])
          << (cr.estimated[static_cast<size_t>(p)] ? fmt("   %12.4g", cr.std_dev[p]) : std::string("   (held)"))
          << "\n";
    }
    if (c == 0) continue;
    const Eigen::Vector3d rvec = rc.T_cam_ref.rvec() * (180.0 / M_PI);
    const Eigen::Vector3d t = rc.T_cam_ref.translation();
    const Vector6d& sd = rc.T_cam_ref_std_dev;
    // The rotation's standard deviations are those of dphi in R -> exp(dphi) R (a small
    // rotation about the camera frame's axes), not of the components of rvec.
    out << "  T_" << rc.name << "_" << result.cameras[0].name << ":\n";
    out << "    rotation (axis-angle, deg)  " << fmt("%11.6f", rvec.x()) << fmt(" %11.6f", rvec.y())
        << fmt(" %11.6f", rvec.z()) << "   std dev of a small rotation about the camera's x y z (deg) "
        << fmt("%.3g", sd[0]) << fmt(" %.3g", sd[1])
        << fmt(" %.3g", sd[2]) << "\n";
    out << "    translation (board units)   " << fmt("%11.6g", t.x()) << fmt(" %11.6g", t.y())
        << fmt(" %11.6g", t.z()) << "   std dev " << fmt("%.3g", sd[3]) << fmt(" %.3g", sd[4])
        << fmt(" %.3g", sd[5]) << "\n";
    // The baseline: the distance between the camera centres.
    const Eigen::Matrix3d C = rc.T_cam_ref_covariance.block<3, 3>(3, 3);
    const Eigen::Vector3d u = t.normalized();
    out << "    baseline " << fmt("%.6g", t.norm()) << " +- " << fmt("%.3g", std::sqrt(std::max(0.0, u.dot(C * u))))
        << " board units, rotation " << fmt("%.4f", rvec.norm()) << " deg\n";
  }
  // Frames: the worst by RMS, and (--verbose) every one.
  std::vector<size_t> order;
  for (size_t f = 0; f < result.frames.size(); ++f) {
    if (result.frames[f].used) order.push_back(f);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return result.frames[a].rms_px > result.frames[b].rms_px; });
  out << "\nRMS reprojection error: " << fmt("%.6g", result.rms_px) << " px per point (" << result.num_points
      << " inliers, " << order.size() << " frames)\n";
  out << (o.verbose ? "Frames (worst first):\n" : "Worst frames:\n") << "  frame            cameras    rms_px\n";
  const size_t shown = o.verbose ? order.size() : std::min<size_t>(5, order.size());
  for (size_t i = 0; i < shown; ++i) {
    const RigFrameResult& frame = result.frames[order[i]];
    std::string name = frame.name;
    if (name.size() < 16) name += std::string(16 - name.size(), ' ');
    out << "  " << name << " " << fmt("%7.0f", frame.num_cameras) << fmt("  %8.4f", frame.rms_px) << "\n";
  }
  out << "\nSolver: " << result.iterations << " iterations, " << (result.converged ? "converged" : "not converged")
      << ", " << fmt("%.3f", result.seconds) << " s\n";
  for (const std::string& file : written) out << "Wrote " << file << " (" << result_format_name(format) << ")\n";
  if (!o.report.empty()) out << "Wrote the report " << (std::filesystem::path(o.report) / "index.html").string() << "\n";
  return kExitSuccess;
}

// Above this RMS disparity across the baseline, rectify warns (see there).
constexpr double kLargeRectificationErrorPx = 2.0;

int run_rectify(int argc, char** argv, const std::string& docs) {
  CLI::App app{"Rectifies the image pairs of a stereo rig (cv::stereoRectify, zero disparity) and\n"
               "measures the rectification error: the disparity across the baseline of the\n"
               "chessboard corners after rectification (0 for a perfect calibration).",
               "calib_app rectify"};
  std::string calibration, out, pattern, match = "name";
  std::vector<std::string> images;
  app.add_option("--calibration", calibration, "The rig file: camcalib rig JSON or OpenCV stereo YAML")->required();
  app.add_option("--images", images, "NAME=DIR, twice: camera 1's (the reference's) images, then camera 2's")->required();
  app.add_option("--out", out, "Directory for the rectified images (OUT/NAME/ per camera)")->required();
  app.add_option("--pattern", pattern, "COLSxROWS inner corners: measure the rectification error");
  app.add_option("--match", match, "How images are paired: name (default) or order")
      ->check(CLI::IsMember({"name", "order"}));
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "Print nothing but warnings and errors");
  app.footer("Exit codes: 0 success, 2 usage error, 3 input error (the calibration cannot be\n"
             "read, the images cannot be paired, --out cannot be written).\n\n" + docs);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    print_error(e.what());
    std::cerr << "Run 'calib_app rectify --help' for the options.\n";
    return kExitUsage;
  }
  std::vector<Assignment> cameras;
  for (const std::string& text : images) {
    const std::optional<Assignment> a = split_assignment(text, false);
    if (!a) {
      print_error("--images " + text + ": expected NAME=DIR");
      return kExitUsage;
    }
    cameras.push_back(*a);
  }
  if (cameras.size() != 2 || cameras[0].name == cameras[1].name) {
    print_error("calib_app rectify takes a stereo pair: give --images NAME=DIR twice, with two names");
    return kExitUsage;
  }
  RectifyOptions options;
  options.match = match == "order" ? FrameMatching::kOrder : FrameMatching::kName;
  if (!pattern.empty()) {
    int cols = 0, rows = 0;
    if (!parse_size(pattern, &cols, &rows)) {
      print_error("--pattern " + pattern + ": expected COLSxROWS, e.g. 9x6");
      return kExitUsage;
    }
    options.pattern = cv::Size(cols, rows);
  }
  const StereoFile stereo = read_stereo_calibration(calibration);
  if (!stereo.ok()) {
    print_error(stereo.error->to_string());
    return kExitInput;
  }
  if (!stereo.names.empty() && (stereo.names[0] != cameras[0].name || stereo.names[1] != cameras[1].name)) {
    print_error(calibration + ": the rig's cameras are " + stereo.names[0] + " and " + stereo.names[1] +
                ", but --images names " + cameras[0].name + " and " + cameras[1].name + " (in this order)");
    return kExitUsage;
  }
  const RectifyResult result =
      rectify_stereo_dirs(stereo, cameras[0].name, cameras[0].value, cameras[1].name, cameras[1].value, out, options);
  for (const IoError& w : result.warnings) std::cerr << "calib_app: warning: " << w.to_string() << "\n";
  if (!result.ok()) {
    for (const IoError& e : result.errors) print_error(e.file.empty() ? calibration + ": " + e.message : e.to_string());
    return kExitInput;
  }
  if (quiet) return kExitSuccess;
  std::cout << "calib_app " << kVersion << ": rectified " << result.num_pairs << " pairs into " << out << " ("
            << (result.rectification.vertical ? "vertical" : "horizontal") << " rig)\n";
  if (options.pattern) {
    const char* across = result.rectification.vertical ? "horizontal" : "vertical";
    std::cout << "Rectification error: " << across << " disparity of " << result.num_points << " corners in "
              << result.measured_pairs << " pairs: mean |d| " << fmt("%.4f", result.mean_abs_px) << " px, RMS "
              << fmt("%.4f", result.rms_px) << " px, max " << fmt("%.4f", result.max_abs_px) << " px";
    if (!result.worst_pair.empty()) {
      std::cout << " (" << result.worst_pair << ", corner " << result.worst_point << ")";
    }
    std::cout << "\n";
  }
  // A calibration of this rig leaves a fraction of a pixel (the sample: 0.17 px RMS); tens
  // of pixels are images swapped or from another rig.
  if (options.pattern && result.measured_pairs > 0 && result.rms_px > kLargeRectificationErrorPx) {
    std::cerr << "calib_app: warning: the rectification error is large (RMS " << fmt("%.3g", result.rms_px)
              << " px across the baseline): check that the first --images are camera " << cameras[0].name
              << "'s (the reference's), the second camera " << cameras[1].name
              << "'s, and that the calibration is of this rig\n";
  }
  return kExitSuccess;
}

}  // namespace camcalib::app
