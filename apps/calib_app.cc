// calib_app: calibrates one camera from corner files or chessboard images, writes a
// report, and undistorts images (docs/calib_app.md).
//
// This file only maps flags to library calls and results to output: the parsing is
// camcalib::io's, the calibration camcalib::calibrate()'s. Its shape:
//
//   parse_command_line()   flags -> AppOptions               (usage errors: exit 2)
//                          (calib_app [calibrate] and calib_app undistort, each with its
//                          own --help; a typo gets the nearest valid flag)
//   load_views()           AppOptions -> views + image size  (input errors: exit 3)
//   calibrate()            views -> CalibrationResult        (failure: exit 4)
//   write_result()         the --output file, atomically     (write errors: exit 3)
//   write_report()         the --report directory, atomically (write errors: exit 3)
//   print_summary()        the readable report on stdout
//
//   calib_app undistort    run_undistort(): undistorted copies of a directory of images
//
// To add an input source: add its flags to the "Input" group in
// add_calibrate_options(), write a loader like load_corner_views() or load_image_views()
// that fills an InputViews, and dispatch to it in load_views().
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "camcalib/io/charuco.h"
#include "camcalib/io/circles.h"
#include "camcalib/io/detect.h"
#include "camcalib/io/report.h"
#include "camcalib/io/result_io.h"
#include "camcalib/compare.h"
#include "camcalib/model_selection.h"
#include "camcalib/io/undistort_dir.h"
#include "camcalib/uncertainty.h"
#include "camcalib/version.h"
#include "positive.h"
#include "image_files.h"
#include "rig_command.h"

namespace {

using namespace camcalib;
using app::ImageFiles;
using app::resolve_images;

// Exit codes, documented in --help and docs/calib_app.md.
enum ExitCode : int {
  kExitSuccess = 0,
  kExitUsage = 2,        // Bad or inconsistent flags.
  kExitInput = 3,        // A file could not be read or written, or is not valid.
  kExitCalibration = 4,  // The data do not determine the camera (or no convergence).
};

constexpr const char* kProgram = "calib_app";

const char* kExitCodeHelp =
    "Exit codes:\n"
    "  0  success\n"
    "  2  usage error (unknown or inconsistent flags)\n"
    "  3  input error (a corner or guess file is unreadable or malformed, or a\n"
    "     corner lies outside the --image-size image; reported as FILE:LINE: what is\n"
    "     wrong; no image can be read or none holds a board; images of different\n"
    "     sizes), or the output file or report cannot be written\n"
    "  4  calibration failed (too few or degenerate views, no convergence)\n";

const char* kUndistortExitCodeHelp =
    "Exit codes:\n"
    "  0  success (images that cannot be read or have another size are skipped with a\n"
    "     warning)\n"
    "  2  usage error (unknown or missing flags, calibration flags)\n"
    "  3  input error (the calibration cannot be read; the directory holds no\n"
    "     readable image of the calibration's size; --out cannot be created or is\n"
    "     the input directory)\n";

// The directory of the installed documentation (docs/*.md), found from this program's
// own path (bin/calib_app -> share/doc/camcalib), or "" when it is not there (a build
// tree, or a copy elsewhere).
std::string installed_docs_dir() {
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0 || std::string(CAMCALIB_DOC_FROM_BIN).empty()) return "";
  const std::filesystem::path dir =
      std::filesystem::path(std::string(exe, static_cast<std::size_t>(n))).parent_path() /
      CAMCALIB_DOC_FROM_BIN;
  std::error_code ec;
  const std::filesystem::path docs = std::filesystem::weakly_canonical(dir, ec);
  if (ec || !std::filesystem::is_regular_file(docs / "calib_app.md", ec)) return "";
  return docs.string();
}

// Where --help sends the reader for everything else: the installed files, or the
// source's docs/ and where `cmake --install` puts them.
std::string docs_help() {
  const std::string installed = installed_docs_dir();
  if (!installed.empty()) {
    return "Documentation: calib_app.md (this program), formats.md (the corner and result\n"
           "files) and method.md (the method) in\n  " + installed + "/\n";
  }
  return "Documentation: docs/calib_app.md (this program), docs/formats.md (the corner and\n"
         "result files) and docs/method.md (the method) of the source, which\n"
         "cmake --install puts in\n  " CAMCALIB_INSTALL_DOCDIR "/\n";
}

// Everything the flags say, already checked for consistency.
struct AppOptions {
  std::string corners_dir;
  // --images: one directory, image files, or a glob pattern (quoted, for calib_app to
  // expand); images_source names them in messages (the directory, the pattern, or "the N
  // files of --images").
  std::vector<std::string> images;
  std::string images_source;
  bool from_images() const { return !images.empty(); }
  cv::Size pattern;  // (cols, rows) inner corners, with --images.
  ChessboardDetector detector = ChessboardDetector::kAuto;
  std::uint64_t max_pixels = 100'000'000;  // --max-pixels.
  // --target charuco: the board (--pattern in squares, --marker, --dictionary).
  std::optional<CharucoBoard> charuco;
  // --target circles / acircles: the grid (--pattern circles per row x rows).
  std::optional<CircleGrid> circles;
  // --circle-radius (spacings): given, and its value. With a circle grid (or given with
  // --corners), the centres are corrected for the centroid bias of circles of this radius
  // (circle_correction, 0: not corrected).
  double circle_radius = 0.2;
  double circle_correction = 0.0;
  std::string save_corners_dir;
  std::string report_dir;
  double square = 1.0;
  bool square_given = false;  // --square on the command line (else the board is in squares).
  int image_width = 0;  // 0: unknown.
  int image_height = 0;
  bool skew = false;
  CameraModel model = CameraModel::kPinholeRadtan;
  bool model_auto = false;   // --model auto: chosen by cross-validation (select_model()).
  bool model_given = false;  // --model on the command line (else a guess's model counts).
  std::string distortion;  // Empty: every coefficient of the model.
  bool fix_principal_point = false;
  bool fix_aspect_ratio = false;
  bool fix_focal = false;
  bool keep_outliers = false;
  std::string initial_guess;
  std::string output;
  std::optional<ResultFormat> format;  // Resolved from --format or the extension.
  std::string camera_name = "camera";
  bool skip_bad_views = false;
  int threads = 0;
  bool verbose = false;
  bool quiet = false;
};

// The flags of "calib_app undistort".
struct UndistortAppOptions {
  std::string calibration;
  // --images: one directory, image files, or a glob pattern, as calibrate's --images.
  std::vector<std::string> images;
  std::string out_dir;
  double alpha = kKeepValidPixels;
  double fov_deg = 0.0;  // 0: by alpha.
  bool square_pixels = false;
  int threads = 0;
  bool quiet = false;
};

void print_error(const std::string& message) {
  std::cerr << kProgram << ": error: " << message << "\n";
}

// ---- flags ---------------------------------------------------------------------------

bool parse_int(const std::string& text, int* value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

// "640x480" -> (640, 480); false for anything else.
bool parse_image_size(const std::string& text, int* width, int* height) {
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return false;
  return parse_int(text.substr(0, x), width) && parse_int(text.substr(x + 1), height) &&
         *width > 0 && *height > 0 && *width <= 1000000 && *height <= 1000000;
}

// "9x6" -> cv::Size(9, 6), the inner corners per row and per column; at least 3 x 3.
bool parse_pattern(const std::string& text, cv::Size* pattern) {
  int cols = 0, rows = 0;
  if (!parse_image_size(text, &cols, &rows) || cols < 3 || rows < 3 || cols > 1000 || rows > 1000) {
    return false;
  }
  *pattern = cv::Size(cols, rows);
  return true;
}

std::string check_thread_count(const std::string& text) {
  int n = -1;
  return parse_int(text, &n) && n >= 0 && n <= 1024
             ? std::string()
             : "'" + text + "' is not a thread count in 0..1024";
}

// Splits "k1,k2" into its names; empty names are kept so that the check can refuse them.
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  if (!text.empty() && text.back() == ',') items.emplace_back();
  return items;
}

// The names of --distortion against the model's coefficients; a message when one is not.
std::string check_distortion_list(const std::string& text, const ModelInfo& model) {
  if (text.empty() || text == "none") return "";
  std::string names;
  for (const std::string& name : model.coefficient_names()) names += (names.empty() ? "" : ", ") + name;
  const std::vector<std::string> items = split_list(text);
  for (const std::string& item : items) {
    if (model.index_of(item) < kNumCommonParams) {
      return "--distortion: '" + item + "' is not a coefficient of the " + model.name +
             " model (" + (names.empty() ? "it has none" : "its coefficients: " + names) +
             ", or 'none')";
    }
  }
  return "";
}

// --help without CLI11's decorations: the type name as given (no ":{auto,sb,classic}"
// or ":FLOAT in [0 - 1]" from the checks, no "Needs:"/"Excludes:"; the choices and the
// rules are in the descriptions), and descriptions wrapped to 80 columns.
class HelpFormatter : public CLI::Formatter {
 public:
  HelpFormatter() { column_width(32); }

  std::string make_option_opts(const CLI::Option* opt) const override {
    std::string out;
    if (opt->get_type_size() != 0) {
      std::string type = opt->get_type_name();
      type = type.substr(0, type.find(':'));  // The checks' descriptions follow a ':'.
      if (!type.empty()) out += " " + type;
      if (opt->get_expected_max() == CLI::detail::expected_max_vector_size) out += " ...";
      if (opt->get_required()) out += " (required)";
    }
    return out;
  }

  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string text = opt->get_description();
    if (opt->get_type_size() != 0 && !opt->get_default_str().empty()) {
      text += " (default " + opt->get_default_str() + ")";
    }
    return wrap(text, 80 - column_width_);
  }

 private:
  // Lines of at most `width` characters, broken at spaces.
  static std::string wrap(const std::string& text, std::size_t width) {
    std::string out, line;
    std::istringstream words(text);
    for (std::string word; words >> word;) {
      if (!line.empty() && line.size() + 1 + word.size() > width) {
        out += line + "\n";
        line.clear();
      }
      line += (line.empty() ? "" : " ") + word;
    }
    return out + line;
  }
};

// What each command says at the end of its --help.
std::string calibrate_footer() {
  return std::string("\n") + kExitCodeHelp + "\n" + docs_help();
}

CalibrationOptions calibration_options(const AppOptions& options);

// The texts of the calibration flags that are interpreted after parsing, and the options
// whose presence matters; filled once per command that takes them (calib_app and
// calib_app calibrate).
struct CalibrateFlags {
  std::string pattern;
  std::string target = "chessboard";
  double marker = 0.0;
  std::string dictionary = "DICT_5X5_100";
  std::string detector;  // Empty: not given (auto).
  std::string image_size;
  std::string format;
  std::string model;  // Empty: not given (pinhole-radtan, or an initial guess's model).
  std::vector<CLI::Option*> options;  // Every calibration option, of every command.
};

// --target, --marker, --dictionary (with --images and --pattern parsed): the ChArUco board
// of --target charuco; an error message for flags that do not fit together.
template <typename Given>
std::optional<std::string> parse_target(const CalibrateFlags& flags, const Given& given,
                                        AppOptions* options) {
  if (flags.target == "circles" || flags.target == "acircles") {
    for (const char* flag : {"--marker", "--dictionary"}) {
      if (given(flag)) return std::string(flag) + " goes with --target charuco";
    }
    if (given("--detector")) return std::string("--detector goes with --target chessboard");
    CircleGrid grid;
    grid.cols = options->pattern.width;
    grid.rows = options->pattern.height;
    grid.asymmetric = flags.target == "acircles";
    if (const std::optional<std::string> why = check_circle_grid(grid)) {
      return "--target " + flags.target + ": " + *why;
    }
    options->circles = grid;
    options->circle_correction = options->circle_radius;
    return std::nullopt;
  }
  if (given("--circle-radius")) {
    return std::string("--circle-radius goes with --target circles or acircles (or with "
                       "--corners holding circle centres)");
  }
  if (flags.target != "charuco") {
    for (const char* flag : {"--marker", "--dictionary"}) {
      if (given(flag)) return std::string(flag) + " goes with --target charuco";
    }
    return std::nullopt;
  }
  if (!given("--marker")) {
    return std::string("--target charuco needs --marker SIZE, the side of a marker in the unit "
                       "of --square");
  }
  if (options->detector != ChessboardDetector::kAuto && given("--detector")) {
    return std::string("--detector goes with --target chessboard");
  }
  CharucoBoard board;
  board.squares_x = options->pattern.width;
  board.squares_y = options->pattern.height;
  board.marker = flags.marker / options->square;
  board.dictionary = flags.dictionary;
  if (const std::optional<std::string> why = check_charuco_board(board)) return "--target charuco: " + *why;
  options->charuco = board;
  return std::nullopt;
}

// The calibration flags, on `app` (calib_app itself and calib_app calibrate).
void add_calibrate_options(CLI::App* app, AppOptions* options, CalibrateFlags* flags) {
  // Groups make the help readable; they do not change the parsing.
  const std::vector<CLI::Option*> before = app->get_options();
  const char* input = "Input (the views, from one source, and their units)";
  const char* model = "Model (what is estimated and how)";
  const char* output_group = "Output";
  const char* messages = "Messages";
  app->add_option("--corners", options->corners_dir,
                  "Directory of corner files, one view per .txt/.csv file, in natural order "
                  "(grid 'rows,cols' + 'row,col,u,v' lines, or 'X Y u v' lines)")
      ->type_name("DIR")
      ->group(input);
  app->add_option("--images", options->images,
                  "Chessboard images: a directory (.jpg .png .bmp .tif .pgm ... in it), "
                  "image files, or a quoted glob pattern ('photos/left*.jpg'); detect the "
                  "corners (needs --pattern)")
      ->type_name("DIR|FILE|GLOB")
      ->group(input);
  app->add_option("--pattern", flags->pattern,
                  "With --images: inner corners of the chessboard per row and per column (a "
                  "board of 10 x 7 squares is 9x6), each at least 3; squares with --target "
                  "charuco, circles with circles and acircles")
      ->type_name("COLSxROWS")
      ->group(input)
      ->check([](const std::string& text) {
        cv::Size pattern;
        return parse_pattern(text, &pattern)
                   ? std::string()
                   : "'" + text + "' is not COLSxROWS inner corners, each at least 3";
      });
  app->add_option("--detector", flags->detector,
                  "With --images: auto (the default: the classic detector on the image "
                  "reduced to at most 1280 px, findChessboardCornersSB where that finds "
                  "nothing or fails the check, corners refined at full resolution), sb, or "
                  "classic (at full resolution)")
      ->type_name("auto|sb|classic")
      ->group(input)
      ->check([](const std::string& text) {
        return text == "auto" || text == "sb" || text == "classic"
                   ? std::string()
                   : "'" + text + "' is not auto, sb or classic";
      });
  app->add_option("--target", flags->target,
                  "With --images: the board, a chessboard (--pattern counts inner corners), "
                  "an OpenCV ChArUco board (--pattern counts squares, as "
                  "cv::aruco::CharucoBoard does; needs --marker; partial views are used), or "
                  "a grid of circles as OpenCV's calibration sample (cv::findCirclesGrid; "
                  "--pattern counts circles per row and rows, --square is the spacing): "
                  "circles (symmetric) or acircles (asymmetric, 4x11 in OpenCV's sample)")
      ->type_name("chessboard|charuco|circles|acircles")
      ->capture_default_str()
      ->group(input)
      ->check(CLI::IsMember({"chessboard", "charuco", "circles", "acircles"}));
  app->add_option("--marker", flags->marker,
                  "With --target charuco: the side of a marker, in the unit of --square "
                  "(smaller than it)")
      ->type_name("SIZE")
      ->group(input);
  app->add_option("--circle-radius", options->circle_radius,
                  "With --target circles or acircles: the circles' radius in spacings (0.2, "
                  "as OpenCV's pattern generator and calib_app board draw them); the centres "
                  "are corrected for the shift of a blob's centroid under perspective and "
                  "distortion; 0 keeps them as detected. With --corners, only when given: "
                  "the corner files hold the centres of circles of this radius, to be "
                  "corrected")
      ->type_name("SPACINGS")
      ->capture_default_str()
      ->group(input)
      ->check(CLI::Range(0.0, 0.49));
  app->add_option("--dictionary", flags->dictionary,
                  "With --target charuco: the markers' cv::aruco dictionary")
      ->type_name("DICT_...")
      ->capture_default_str()
      ->group(input);
  app->add_option("--max-pixels", options->max_pixels,
                  "With --images: skip (with a warning) images of more pixels than this "
                  "(width x height), refused from the file's header before they are decoded")
      ->type_name("PIXELS")
      ->capture_default_str()
      ->group(input)
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000'000}));
  app->add_option("--save-corners", options->save_corners_dir,
                  "With --images: write one grid corner file per image with a board into DIR "
                  "(created), for --corners")
      ->type_name("DIR")
      ->group(input);
  // No require_option(1) for the sources: CLI11 checks requirements before unknown
  // flags, and a typo ("--corner") should be reported as such. The check is below.
  app->add_option("--square", options->square,
                  "Size of a board square, the unit of the board points and of tvec: a "
                  "positive decimal number of at most 1e12")
      ->type_name("SIZE")
      ->capture_default_str()
      ->group(input)
      ->check([](const std::string& text) {
        // A number as the corner files write them (docs/formats.md: decimal, optional
        // sign and exponent; no hex, no white space), with the parser's bound on any
        // number (CornerReadLimits::max_abs_value).
        const char* first = text.data();
        const char* last = first + text.size();
        if (first != last && *first == '+') ++first;
        double value = 0.0;
        const auto [end, ec] = std::from_chars(first, last, value);
        return ec == std::errc() && end == last && std::isfinite(value) && value > 0 &&
                       value <= 1e12
                   ? std::string()
                   : "'" + text + "' is not a positive decimal number of at most 1e12";
      });
  app->add_option("--image-size", flags->image_size,
                  "Image size in pixels, e.g. 640x480; every corner must lie on it")
      ->type_name("WxH")
      ->group(input)
      ->check([](const std::string& text) {
        int w = 0, h = 0;
        return parse_image_size(text, &w, &h)
                   ? std::string()
                   : "'" + text + "' is not WIDTHxHEIGHT with positive whole numbers";
      });
  app->add_flag("--skip-bad-views", options->skip_bad_views,
                "Skip corner files that are not valid views (with a warning) instead of "
                "stopping")
      ->group(input);
  app->add_option("--initial-guess", options->initial_guess,
                  "Start from (and with --fix-* hold) the camera in this JSON or OpenCV/ROS "
                  "YAML file")
      ->type_name("FILE")
      ->group(model);
  app->add_flag("--skew", options->skew, "Estimate the skew (needs 3 views)")->group(model);
  app->add_option("--model", flags->model,
                  "Lens model: pinhole-radtan (the default; k1 k2 k3 p1 p2), opencv8 (k1..k6 "
                  "p1 p2), kb4 (fisheye, k1..k4), ds (double sphere, xi alpha), eucm (alpha "
                  "beta), or auto (chosen by cross-validation over the views: the simplest "
                  "model not worse than the best by 5%); docs/method.md")
      ->type_name("NAME")
      ->group(model);
  app->add_option("--distortion", options->distortion,
                  "The model's coefficients to estimate, a comma list (e.g. k1,k2,p1,p2 for "
                  "pinhole-radtan), or 'none'; by default all of them")
      ->type_name("LIST")
      ->group(model);
  app->add_flag("--fix-principal-point", options->fix_principal_point,
                "Hold (cx, cy) at the guess, or at the image centre (needs the image size: "
                "--images, --image-size or a guess)")
      ->group(model);
  app->add_flag("--fix-aspect-ratio", options->fix_aspect_ratio,
                "Hold fx/fy at the guess's ratio, or at 1")
      ->group(model);
  app->add_flag("--fix-focal", options->fix_focal,
                "Hold fx and fy at the guess's values (needs --initial-guess)")
      ->group(model);
  app->add_flag("--no-outlier-rejection,--keep-outliers", options->keep_outliers,
                "Fit every point; by default points beyond 5 robust sigmas of the fit are "
                "rejected (docs/method.md)")
      ->group(model);
  app->add_option("--threads", options->threads,
                  "Detection and solver threads, 0 for all cores (1: bit-repeatable)")
      ->type_name("N")
      ->capture_default_str()
      ->group(model)
      ->check(check_thread_count);

  CLI::Option* output =
      app->add_option("--output", options->output,
                      "Write the calibration here; the format follows the extension: .json, "
                      "or .yaml/.yml/.xml for OpenCV. Without it nothing is saved")
          ->type_name("FILE")
          ->group(output_group);
  app->add_option("--format", flags->format,
                  "Output format, overriding the extension: json, opencv, ros or kalibr "
                  "(needs --output; ros and kalibr need the image size)")
      ->type_name("json|opencv|ros|kalibr")
      ->group(output_group)
      ->check([](const std::string& name) {
        return parse_result_format(name) ? std::string()
                                         : "'" + name + "' is not json, opencv, ros or kalibr";
      })
      ->needs(output);
  app->add_option("--camera-name", options->camera_name, "camera_name of the ROS file")
      ->type_name("NAME")
      ->capture_default_str()
      ->group(output_group);
  app->add_option("--report", options->report_dir,
                  "Write PNG pictures and an index.html about the calibration into DIR "
                  "(replaced as a whole)")
      ->type_name("DIR")
      ->group(output_group);
  CLI::Option* verbose = app->add_flag("--verbose,-v", options->verbose,
                                       "Also report each stage and every file (not with "
                                       "--quiet)")
                             ->group(messages);
  app->add_flag("--quiet,-q", options->quiet, "Print nothing but errors")
      ->group(messages)
      ->excludes(verbose);
  for (CLI::Option* option : app->get_options()) {
    if (std::find(before.begin(), before.end(), option) == before.end()) {
      flags->options.push_back(option);
    }
  }
}

// The "undistort" sub-command's flags.
CLI::App* add_undistort_command(CLI::App* app, UndistortAppOptions* options) {
  CLI::App* cmd = app->add_subcommand(
      "undistort", "Write undistorted copies of images");
  cmd->footer(std::string("\n") + kUndistortExitCodeHelp + "\n" + docs_help());
  // Required, but not ->required(): CLI11 checks requirements before unknown flags, and
  // a typo should be reported as such. parse_command_line() checks them.
  cmd->add_option("--calibration", options->calibration,
                  "Required: the camera, a camcalib JSON, OpenCV YAML/XML or ROS camera_info "
                  "YAML file")
      ->type_name("FILE");
  cmd->add_option("--images", options->images,
                  "Required: the images to undistort, as calibrate takes them: a directory, "
                  "image files, or a quoted glob pattern ('photos/left*.jpg')")
      ->type_name("DIR|FILE|GLOB");
  cmd->add_option("--out", options->out_dir,
                  "Required: the directory for the copies (created, not the input directory), "
                  "same names and formats")
      ->type_name("DIR");
  CLI::Option* alpha = cmd->add_option("--alpha", options->alpha,
                  "0: keep only valid pixels (no black border), 1: keep all pixels, or a "
                  "number between; needs every border ray below 90 degrees (not a fisheye)")
      ->type_name("A")
      ->capture_default_str()
      ->check([](const std::string& text) {
        double alpha = -1.0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), alpha);
        return ec == std::errc() && end == text.data() + text.size() && alpha >= 0.0 &&
                       alpha <= 1.0
                   ? std::string()
                   : "'" + text + "' is not a number from 0 to 1";
      });
  cmd->add_option("--fov", options->fov_deg,
                  "Instead of --alpha: a pinhole view of this horizontal field of view in "
                  "degrees (more than 0, less than 180), centred on the optical axis; for "
                  "fisheye lenses")
      ->type_name("DEG")
      ->check([](const std::string& text) {
        double value = 0.0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        return ec == std::errc() && ptr == end && value > 0.0 && value < 180.0
                   ? std::string()
                   : "'" + text + "' is not a field of view in degrees, more than 0 and less "
                     "than 180";
      })
      ->excludes(alpha);
  cmd->add_flag("--square-pixels", options->square_pixels,
                "With --alpha: equal focal lengths (fx = fy); --fov always has them");
  cmd->add_option("--threads", options->threads, "Worker threads, 0 for all cores")
      ->type_name("N")
      ->capture_default_str()
      ->check(check_thread_count);
  cmd->add_flag("--quiet,-q", options->quiet, "Print nothing but errors");
  return cmd;
}

// Edit distance with adjacent transpositions (optimal string alignment): "--pattren" is
// one edit from "--pattern".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

// The candidate nearest `word`, if it is near enough to be the one meant: at most two
// edits and fewer than half the word's letters, or the only candidate it is a prefix of.
std::optional<std::string> nearest(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string bare = word.substr(word.find_first_not_of('-') == std::string::npos
                                           ? word.size()
                                           : word.find_first_not_of('-'));
  std::optional<std::string> best;
  std::size_t best_distance = 0;
  std::vector<std::string> extensions;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = edit_distance(word, candidate);
    if (!best || distance < best_distance) {
      best = candidate;
      best_distance = distance;
    }
    if (bare.size() >= 3 && candidate.compare(0, word.size(), word) == 0) extensions.push_back(candidate);
  }
  if (best && best_distance <= 2 && 2 * best_distance < bare.size()) return best;
  if (extensions.size() == 1) return extensions[0];
  return std::nullopt;
}

// The flags of `app` as typed ("--pattern", "-v").
std::vector<std::string> flag_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
    for (const std::string& name : option->get_snames()) names.push_back("-" + name);
  }
  return names;
}

bool looks_like_a_number(const std::string& text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

// The message for arguments no flag took (CLI11's ExtrasError, "The following arguments
// were not expected: 9x6 --pattren"): the first unknown flag, with the nearest valid one,
// or the first stray word. `command` is the (sub-)command that was parsing them, `other`
// the flags of the other commands, to say where a flag belongs.
std::string unexpected_arguments_message(const std::vector<std::string>& extras,
                                         const CLI::App& command, const std::string& command_name,
                                         const std::vector<std::pair<std::string, std::vector<std::string>>>& other) {
  std::vector<std::string> subcommands;
  for (const CLI::App* sub : command.get_subcommands({})) {
    if (!sub->get_name().empty()) subcommands.push_back(sub->get_name());
  }
  // A misspelt sub-command comes first: the flags after it belong to it.
  const auto misspelt_subcommand = [&](const std::string& word) -> std::optional<std::string> {
    const std::optional<std::string> meant = nearest(word, subcommands);
    if (!meant) return std::nullopt;
    return "unexpected argument '" + word + "'; did you mean the sub-command '" + *meant + "'?";
  };
  if (!extras.empty() && extras.front()[0] != '-') {
    if (const std::optional<std::string> message = misspelt_subcommand(extras.front())) return *message;
  }
  for (const std::string& arg : extras) {
    if (arg.size() < 2 || arg[0] != '-' || looks_like_a_number(arg)) continue;
    const std::string flag = arg.substr(0, arg.find('='));
    for (const auto& [name, flags] : other) {
      if (std::find(flags.begin(), flags.end(), flag) != flags.end()) {
        return flag + " is not a flag of '" + command_name + "' but of '" + name + "' (" + name +
               " --help)";
      }
    }
    std::string message = "unknown option " + flag;
    if (const std::optional<std::string> meant = nearest(flag, flag_names(command))) {
      message += "; did you mean " + *meant + "?";
    }
    return message;
  }
  const std::string word = extras.empty() ? std::string() : extras.front();
  return "unexpected argument '" + word + "' (every value follows its flag)";
}

// Parses argv into *options (or, for "calib_app undistort", *undistort_options with
// *undistort set). Returns an exit code when the program should stop here (help, version,
// usage error), nothing when it should go on.
std::optional<int> parse_command_line(int argc, char** argv, AppOptions* options,
                                      UndistortAppOptions* undistort_options, bool* undistort) {
  CLI::App app{"Calibrates a camera (lens models pinhole-radtan, opencv8, kb4, ds, eucm) from\n"
               "views of a planar target, following Zhang (2000) and a Ceres refinement.\n"
               "Without a sub-command it calibrates, as 'calib_app calibrate' does.",
               kProgram};
  app.formatter(std::make_shared<HelpFormatter>());  // Before the sub-commands: they inherit it.
  app.set_version_flag("--version", std::string(kProgram) + " " + kVersion);
  app.footer(calibrate_footer() +
             "Each sub-command has its own --help: calib_app calibrate --help,\n"
             "calib_app undistort --help, calib_app rig --help (a rig of cameras),\n"
             "calib_app rectify --help (a stereo pair's images), calib_app compare --help\n"
             "(compare A B [C ...]: how different calibrations of one camera are, as\n"
             "mrcal's projection_diff), calib_app board --help (a target to print).\n");
  CalibrateFlags flags;
  add_calibrate_options(&app, options, &flags);
  CLI::App* calibrate_cmd = app.add_subcommand(
      "calibrate", "Calibrate the camera (the default command)");
  calibrate_cmd->footer(calibrate_footer());
  add_calibrate_options(calibrate_cmd, options, &flags);
  CLI::App* undistort_cmd = add_undistort_command(&app, undistort_options);
  // The commands run() dispatches before this parser (their own flags), listed in the help
  // with the others; reached here only when something comes before them.
  std::vector<CLI::App*> dispatched;
  for (const auto& [name, what] : std::vector<std::pair<const char*, const char*>>{
           {"rig", "Calibrate a rig of cameras and their poses"},
           {"rectify", "Rectify a stereo pair's images"},
           {"compare", "Compare calibrations of one camera"},
           {"board", "Write a calibration target to print"}}) {
    CLI::App* cmd = app.add_subcommand(name, what);
    cmd->prefix_command();
    cmd->allow_extras();
    dispatched.push_back(cmd);
  }
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ExtrasError&) {
    const bool in_undistort = undistort_cmd->parsed();
    const CLI::App& command = in_undistort ? *undistort_cmd : calibrate_cmd->parsed() ? *calibrate_cmd : app;
    const std::string name = in_undistort ? "calib_app undistort" : calibrate_cmd->parsed() ? "calib_app calibrate" : kProgram;
    const std::string calibrate_name = calibrate_cmd->parsed() ? "calib_app calibrate" : kProgram;
    std::vector<std::pair<std::string, std::vector<std::string>>> other;
    if (in_undistort) {
      other.emplace_back(calibrate_name, flag_names(app));
    } else {
      other.emplace_back("calib_app undistort", flag_names(*undistort_cmd));
    }
    print_error(unexpected_arguments_message(app.remaining(true), command, name, other));
    std::cerr << "Run '" << name << " --help' for the options.\n";
    return kExitUsage;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version: on stdout.
    print_error(e.what());
    const std::string name = undistort_cmd->parsed()   ? "calib_app undistort"
                             : calibrate_cmd->parsed() ? "calib_app calibrate"
                                                       : kProgram;
    std::cerr << "Run '" << name << " --help' for the options.\n";
    return kExitUsage;
  }

  for (const CLI::App* cmd : dispatched) {
    if (cmd->parsed()) {
      print_error("'" + cmd->get_name() + "' must come first, with its own flags after it: calib_app " +
                  cmd->get_name() + " [OPTIONS]");
      std::cerr << "Run 'calib_app " << cmd->get_name() << " --help' for the options.\n";
      return kExitUsage;
    }
  }

  // Checks that involve several flags, before any file is read: one line saying what is
  // wrong, then where the options are, as for the parser's own errors.
  const std::string help_name = undistort_cmd->parsed()   ? "calib_app undistort"
                                : calibrate_cmd->parsed() ? "calib_app calibrate"
                                                          : kProgram;
  auto usage_error = [&help_name](const std::string& message) {
    print_error(message);
    std::cerr << "Run '" << help_name << " --help' for the options.\n";
    return kExitUsage;
  };
  if (undistort_cmd->parsed()) {
    // The calibration flags mean nothing to it; refuse them rather than ignore them.
    for (const CLI::Option* option : flags.options) {
      if (option->count() > 0) {
        return usage_error(option->get_name() + " is not a flag of 'calib_app undistort'; "
                           "give only its flags (calib_app undistort --help)");
      }
    }
    const std::string images = undistort_options->images.empty() ? "" : "given";
    for (const auto& [flag, value] : {std::pair<const char*, const std::string*>{"--calibration FILE", &undistort_options->calibration},
                                      {"--images DIR", &images},
                                      {"--out DIR", &undistort_options->out_dir}}) {
      if (value->empty()) {
        return usage_error("calib_app undistort needs --calibration FILE, --images DIR and --out "
                           "DIR: give " + std::string(flag));
      }
    }
    *undistort = true;
    return std::nullopt;
  }
  const auto given = [&](const char* name) {
    return app.count(name) + calibrate_cmd->count(name) > 0;
  };
  if (options->corners_dir.empty() && !options->from_images()) {
    return usage_error("no input: give the views with --corners DIR or --images DIR");
  }
  if (!options->corners_dir.empty() && options->from_images()) {
    return usage_error("--corners and --images are two sources of the views: give one");
  }
  if (!options->from_images()) {
    for (const char* flag : {"--pattern", "--detector", "--save-corners", "--max-pixels", "--target",
                             "--marker", "--dictionary"}) {
      if (given(flag)) return usage_error(std::string(flag) + " goes with --images DIR");
    }
    if (given("--circle-radius")) options->circle_correction = options->circle_radius;
  } else if (flags.pattern.empty()) {
    return usage_error("--images needs the chessboard's inner corners: give --pattern COLSxROWS "
                       "(e.g. 9x6 for a board of 10 x 7 squares)");
  } else {
    parse_pattern(flags.pattern, &options->pattern);
    if (const std::optional<std::string> error = parse_target(flags, given, options)) {
      return usage_error(*error);
    }
    options->detector = flags.detector == "sb"        ? ChessboardDetector::kSectorBased
                        : flags.detector == "classic" ? ChessboardDetector::kClassic
                                                      : ChessboardDetector::kAuto;
  }
  if (options->from_images()) {
    options->images_source = options->images.size() == 1
                                 ? options->images[0]
                                 : "the " + std::to_string(options->images.size()) +
                                       " files of --images";
  }
  options->square_given = given("--square");
  if (!flags.image_size.empty()) {
    parse_image_size(flags.image_size, &options->image_width, &options->image_height);
  }
  if (flags.model == "auto") {
    if (!options->distortion.empty()) {
      return usage_error("--model auto chooses the coefficients too: leave out --distortion");
    }
    if (!options->initial_guess.empty()) {
      return usage_error("--model auto does not take an --initial-guess (its model would decide)");
    }
    options->model_auto = true;
    options->model_given = true;
  } else if (const std::optional<CameraModel> model =
          model_from_name(flags.model.empty() ? "pinhole-radtan" : flags.model)) {
    options->model = *model;
    options->model_given = !flags.model.empty();
  } else {
    return usage_error("--model: '" + flags.model + "' is not a lens model; the models are " +
                       model_names() + ", or auto (the one cross-validation chooses)");
  }
  if (std::string problem = check_distortion_list(options->distortion, model_info(options->model));
      !problem.empty()) {
    return usage_error(problem);
  }
  if (options->fix_focal && options->initial_guess.empty()) {
    return usage_error("--fix-focal holds fx and fy at a guess: give --initial-guess FILE");
  }
  // The images give the image size, but only once they are read: with --images these
  // two checks wait until then (run()).
  const bool size_from_images = options->from_images();
  if (options->fix_principal_point && options->initial_guess.empty() &&
      options->image_width == 0 && !size_from_images) {
    return usage_error(
        "--fix-principal-point holds (cx, cy) at the image centre: give --image-size WxH "
        "(or --initial-guess FILE)");
  }
  if (!options->output.empty()) {
    options->format = flags.format.empty() ? result_format_from_path(options->output)
                                           : parse_result_format(flags.format);
    if (!options->format) {
      return usage_error("--output " + options->output +
                         ": cannot tell the format from the extension; use .json, "
                         ".yaml/.yml/.xml, or --format json|opencv|ros|kalibr");
    }
    const std::string name = result_format_name(*options->format);
    if (result_format_needs_image_size(*options->format) && options->image_width == 0 &&
        options->initial_guess.empty() && !size_from_images) {
      return usage_error("--format " + name + ": a " + (name == "ros" ? "ROS camera_info" : "Kalibr camchain") +
                         " file needs the image size; give --image-size WxH");
    }
    // A model or parameter the format has no place for: refused before any file is read
    // (run() checks a guess's model, which --model does not override).
    const bool model_from_guess = !options->model_given && !options->initial_guess.empty();
    if (const std::string problem =
            model_from_guess ? std::string()
                             : check_result_format(*options->format, calibration_options(*options));
        !problem.empty()) {
      return usage_error("--format " + name + ": " + problem);
    }
  }
  return std::nullopt;
}

std::string format(const char* fmt, double value);

// ---- progress ------------------------------------------------------------------------

// Progress of a loop over images on stderr: on a terminal one bar with the count and the
// ETA, redrawn at most ten times a second (a redraw per image would flood a slow
// terminal); otherwise, for logs, one plain line per image; nothing with --quiet.
class ProgressDisplay {
 public:
  ProgressDisplay(std::string verb, bool enabled)
      : verb_(std::move(verb)), enabled_(enabled), terminal_(::isatty(2) == 1) {}
  ~ProgressDisplay() { finish(); }

  // `outcome` says what happened to the image, for the plain lines.
  void update(const DetectProgress& p, const char* outcome) {
    if (!enabled_) return;
    if (!terminal_) {
      std::cerr << kProgram << ": " << verb_ << " " << p.done << "/" << p.total << " " << p.name
                << ": " << outcome << "\n";
      return;
    }
    if (p.done < p.total && p.elapsed_seconds - last_draw_ < 0.1) return;
    last_draw_ = p.elapsed_seconds;
    constexpr int kWidth = 30;
    const int filled = p.total > 0 ? kWidth * p.done / p.total : kWidth;
    std::string line = verb_ + " [" + std::string(filled, '#') + std::string(kWidth - filled, '.') +
                       "] " + std::to_string(p.done) + "/" + std::to_string(p.total) + "  ETA " +
                       duration(p.eta_seconds) + "  " + p.name;
    if (line.size() > 78) line.resize(78);
    std::cerr << "\r" << line << std::string(78 - line.size(), ' ') << std::flush;
    drawn_ = true;
  }

  // Clears the bar, so that the messages after it start on a clean line.
  void finish() {
    if (drawn_) std::cerr << "\r" << std::string(78, ' ') << "\r" << std::flush;
    drawn_ = false;
  }

 private:
  static std::string duration(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    if (s < 60) return std::to_string(s) + "s";
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%ldm%02lds", s / 60, s % 60);
    return buffer;
  }

  std::string verb_;
  bool enabled_;
  bool terminal_;
  bool drawn_ = false;
  double last_draw_ = -1.0;
};

// ---- input ---------------------------------------------------------------------------

// What an input source produces: the views, the image size if it knows it, and what to
// tell the user.
struct InputViews {
  std::vector<View> views;
  int image_width = 0;  // 0 when the source does not know it.
  int image_height = 0;
  std::vector<IoError> errors;    // Any error: exit 3, nothing calibrated.
  std::vector<IoError> warnings;  // Views skipped.
  std::vector<std::string> notes;  // Files ignored.
  // From --images: the board looks larger than --pattern (DetectDirResult::pattern_warning).
  std::optional<IoError> pattern_warning;
  // From --corners: grid headers that differ (CornerDirResult::grid_mismatch).
  std::optional<IoError> grid_mismatch;
  // From --images only.
  std::vector<DetectedCorners> corners;  // Parallel to views.
  std::vector<std::string> image_files;  // Parallel to views.
  std::string detection;                 // One line for the summary.
  std::string correction;                // One line: a circle grid's centres corrected.
  int num_images = 0;                    // Images looked at.
  int num_without_board = 0;             // Readable images without a board of the pattern.
  // The board's inner corners per row and per column; 0 when unknown (point-format files).
  int board_cols = 0;
  int board_rows = 0;
};

InputViews load_corner_views(const AppOptions& options) {
  CornerDirOptions dir_options;
  dir_options.skip_bad_views = options.skip_bad_views;
  // Corners outside the stated image are an input error (a swapped --image-size).
  dir_options.limits.image_width = options.image_width;
  dir_options.limits.image_height = options.image_height;
  CornerDirResult dir = read_corner_dir(options.corners_dir, options.square, dir_options);
  InputViews input;
  input.views = std::move(dir.views);
  input.board_cols = dir.cols;
  input.board_rows = dir.rows;
  input.errors = std::move(dir.errors);
  input.warnings = std::move(dir.warnings);
  input.grid_mismatch = std::move(dir.grid_mismatch);
  for (const std::string& note : dir.notes) {
    // Notes are "name: why"; show them with the directory, as the errors are.
    input.notes.push_back((std::filesystem::path(options.corners_dir) / note).string());
  }
  return input;
}

InputViews load_image_views(const AppOptions& options) {
  InputViews input;
  ImageFiles files = resolve_images(options.images);
  if (files.error) {
    input.errors.push_back(*files.error);
    return input;
  }
  DetectOptions detect_options;
  detect_options.detector = options.detector;
  detect_options.num_threads = options.threads;
  detect_options.max_pixels = options.max_pixels;
  detect_options.charuco = options.charuco;
  detect_options.circles = options.circles;
  ProgressDisplay progress("detect", !options.quiet);
  detect_options.progress = [&](const DetectProgress& p) {
    progress.update(p, p.found ? "board found" : "no board");
  };
  DetectDirResult found =
      files.directory
          ? detect_corners_in_dir(options.images[0], options.pattern, options.square, detect_options)
          : detect_corners_in_files(files.paths, options.images_source, options.pattern,
                                    options.square, detect_options);
  progress.finish();

  input.views = std::move(found.views);
  input.corners = std::move(found.corners);
  input.image_files = std::move(found.files);
  input.image_width = found.image_width;
  input.image_height = found.image_height;
  // A ChArUco board's views are partial, in the point format: no grid; nor is an
  // asymmetric circle grid's (its corner files are in the point format too, and read back
  // without one).
  const bool point_format = options.charuco || (options.circles && options.circles->asymmetric);
  input.board_cols = point_format ? 0 : options.pattern.width;
  input.board_rows = point_format ? 0 : options.pattern.height;
  input.errors = std::move(found.errors);
  input.warnings = std::move(found.warnings);
  input.pattern_warning = std::move(found.pattern_warning);
  input.num_images = found.num_images;
  input.num_without_board = found.num_without_board;
  for (const std::string& note : found.notes) {
    input.notes.push_back((std::filesystem::path(options.images[0]) / note).string());
  }
  for (std::string& note : files.notes) input.notes.push_back(std::move(note));
  int classic = 0;
  for (const DetectedCorners& c : input.corners) classic += c.detector == ChessboardDetector::kClassic;
  std::ostringstream line;
  if (options.charuco) {
    std::size_t corners = 0;
    for (const DetectedCorners& c : input.corners) corners += c.pixels.size();
    line << "Detection: ChArUco board of " << options.pattern.width << " x " << options.pattern.height
         << " squares (" << options.charuco->dictionary << ") in " << input.corners.size() << " of "
         << found.num_images << " images, " << corners << " corners, " << format("%.2f s", found.seconds);
    input.detection = line.str();
    return input;
  }
  if (options.circles) {
    line << "Detection: " << (options.circles->asymmetric ? "asymmetric" : "symmetric")
         << " circle grids of " << options.pattern.width << " x " << options.pattern.height
         << " circles in " << input.corners.size() << " of " << found.num_images << " images, "
         << format("%.2f s", found.seconds)
         << (options.circle_correction > 0.0
                 ? std::string("")
                 : std::string(" (centres are the blobs' centroids, which perspective and "
                               "distortion shift from the circles' centres, by more the larger "
                               "the circles; not corrected, --circle-radius 0: the standard "
                               "deviations do not include that bias: docs/calib_app.md, "
                               "\"Circle grids\")"));
    input.detection = line.str();
    return input;
  }
  line << "Detection: boards of " << options.pattern.width << " x " << options.pattern.height
       << " inner corners in " << input.corners.size() << " of " << found.num_images
       << " images (" << input.corners.size() - classic << " sb, " << classic << " classic; "
       << "--detector " << detector_name(options.detector) << "), "
       << format("%.2f s", found.seconds);
  input.detection = line.str();
  return input;
}

InputViews load_views(const AppOptions& options) {
  // parse_command_line() lets exactly one source through.
  return !options.from_images() ? load_corner_views(options) : load_image_views(options);
}

// ---- output --------------------------------------------------------------------------

std::string format(const char* fmt, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, fmt, value);
  return buffer;
}

// What to change, per failure; the core's message says what it found.
const char* hint_for(Status status) {
  switch (status) {
    case Status::kTooFewViews:
      return "add more views of the board, each from a different angle";
    case Status::kTooFewPoints:
      return "each view needs at least 4 corners: check the corner files";
    case Status::kCollinearPoints:
      return "show more of the board in each view (its corners must not lie on a line)";
    case Status::kDegenerateViews:
      return "tilt the board in different directions between views (parallel views do not "
             "determine the focal length), or estimate less (--fix-aspect-ratio, "
             "--fix-principal-point, --distortion k1,k2)";
    case Status::kNoConvergence:
      return "check the corner files for mismatched points, or estimate less "
             "(--distortion k1,k2)";
    case Status::kDisconnectedCameras:
      return "take frames in which the cut-off cameras and a connected one see the board at "
             "once";
    case Status::kInvalidInput:
      return "check the corner files and the options";
    case Status::kSuccess:
      break;
  }
  return "";
}

// The hint for a failed calibration. From images, too few views (or a degenerate set of
// them) with images that hold no board of the pattern most often means a wrong --pattern:
// it finds nothing in most images, or a false board in a few.
std::string hint_for(const AppOptions& options, const InputViews& input, Status status) {
  const bool pattern_suspect =
      input.num_without_board > 0 &&
      (status == Status::kTooFewViews || status == Status::kTooFewPoints ||
       status == Status::kCollinearPoints || status == Status::kDegenerateViews);
  if (!options.from_images() || !pattern_suspect) return hint_for(status);
  const std::string pattern =
      std::to_string(options.pattern.width) + "x" + std::to_string(options.pattern.height);
  if (options.circles) {
    return std::to_string(input.num_without_board) + " of " + std::to_string(input.num_images) +
           " images hold no " + (options.circles->asymmetric ? "asymmetric" : "symmetric") +
           " circle grid of " + std::to_string(options.pattern.width) + " x " +
           std::to_string(options.pattern.height) + " circles: check --pattern " + pattern +
           " (circles per row x rows) and --target; otherwise " + hint_for(status);
  }
  return std::to_string(input.num_without_board) + " of " + std::to_string(input.num_images) +
         " images hold no chessboard of " + std::to_string(options.pattern.width) + " x " +
         std::to_string(options.pattern.height) + " inner corners: check --pattern " + pattern +
         " (the inner corners per row and per column, one fewer than the squares: 9x6 for a "
         "board of 10 x 7 squares); otherwise " + hint_for(status);
}

// `input.views` are parallel to result.views.
void print_summary(const AppOptions& options, const InputViews& input,
                   const CalibrationResult& result) {
  const std::vector<View>& views = input.views;
  std::ostream& out = std::cout;
  out << kProgram << " " << kVersion << ": " << result.message << "\n";
  if (!input.detection.empty()) {
    out << input.detection << "\n";
    // The images left out, by name, so that they can be retaken.
    for (const IoError& w : input.warnings) {
      // Detection's warnings end in "; skipped", which the line already says.
      std::string why = w.message;
      const std::string tail = "; skipped";
      if (why.size() > tail.size() && why.compare(why.size() - tail.size(), tail.size(), tail) == 0) {
        why.resize(why.size() - tail.size());
      }
      out << "  skipped " << std::filesystem::path(w.file).filename().string() << ": " << why
          << "\n";
    }
  }
  // A board larger than --pattern: in the summary too, not only on stderr.
  if (input.pattern_warning) out << "  warning: " << input.pattern_warning->to_string() << "\n";
  if (!input.correction.empty()) out << input.correction << "\n";
  out << "Board: "
      << (options.circles ? std::string(options.circles->asymmetric ? "asymmetric" : "symmetric") +
                                " circle grid of " + std::to_string(options.pattern.width) +
                                " x " + std::to_string(options.pattern.height) + " circles"
          : input.board_cols > 0 ? std::to_string(input.board_cols) + " x " +
                                       std::to_string(input.board_rows) + " inner corners"
          : input.grid_mismatch  ? std::string("grid size unknown (the corner files' grid headers differ)")
                                 : std::string("grid size unknown (point-format corner files)"))
      << (options.circles ? ", spacing " : ", square ")
      << (options.square_given ? format("%g", options.square)
                               : std::string("1 (squares: --square not given, so tvec is in squares)"))
      << "\n";
  if (options.verbose) {
    out << "\nStages (RMS reprojection error per point):\n";
    for (const StageReport& stage : result.stages) {
      out << "  " << stage.name << std::string(std::max<int>(1, 16 - int(stage.name.size())), ' ')
          << format("%.6g px", stage.rms_px) << "\n";
    }
  }

  out << "\nParameter          value        std dev\n";
  const CameraParams& params = result.camera.params();
  for (const int p : model_info(result.camera.model()).display_order()) {
    const std::string name = result.camera.param_name(p);
    out << "  " << name << std::string(name.size() < 6 ? 6 - name.size() : 1, ' ')
        << format("%16.8g", params[p]);
    out << (result.estimated[static_cast<std::size_t>(p)] ? format("   %12.4g", result.std_dev[p])
                                                          : "   (held)");
    out << "\n";
  }
  if (result.camera.image_width() > 0) {
    out << "  image  " << result.camera.image_width() << " x " << result.camera.image_height()
        << " px\n";
  }
  // The words and numbers of the report and the JSON file (report.h, point_counts_text).
  out << "\nRMS reprojection error: " << format("%.6g", result.rms_px) << " px per point ("
      << point_counts_text(result) << ")\n";
  if (result.num_outliers > 0) {
    out << "RMS over all points, outliers included: " << format("%.6g", result.rms_all_px)
        << " px per point\n";
  }
  out << noise_text(result) << "\n";
  // How far off a projected pixel may be (docs/method.md, "Projection uncertainty").
  const UncertaintyGrid uncertainty = projection_uncertainty_grid(result);
  if (uncertainty.centre_px >= 0.0) {
    out << "Projection uncertainty at infinity (worst-direction 1-sigma, pixel noise "
        << format("%.3g", result.pixel_noise_px) << " px): " << format("%.3g", uncertainty.centre_px)
        << " px at the image centre, median " << format("%.3g", uncertainty.median_px)
        << " px, max " << format("%.3g", uncertainty.max_px) << " px over the image\n";
  } else if (result.ok()) {
    // Say the reason that holds: the grid needs the image, the propagation the noise.
    if (result.camera.image_width() <= 0 || result.camera.image_height() <= 0) {
      out << "Projection uncertainty: unavailable (the image size is unknown: give "
             "--image-size WxH)\n";
    } else if (!(result.pixel_noise_px > 0.0)) {
      out << "Projection uncertainty: unavailable (no estimate of the pixel noise: "
             "2 x points <= free parameters)\n";
    } else {
      out << "Projection uncertainty: unavailable (the image centre does not unproject "
             "through the camera, or the covariance is not available)\n";
    }
  }

  // Views whose RMS stands out from the median are worth a look (a bad detection, a
  // blurred image): flagged as in the report (flagged_views()), and the worst view is the
  // report's (worst_view(): by the RMS over all its points, outliers included).
  std::vector<double> rms;
  for (const ViewResult& view : result.views) {
    if (view.used) rms.push_back(view.rms_px);
  }
  double median = 0.0;
  if (!rms.empty()) {
    std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
    median = rms[rms.size() / 2];
  }
  const int worst = worst_view(result);
  const std::vector<int> flagged_list = flagged_views(result);
  std::size_t name_width = 4;
  for (const ViewResult& view : result.views) name_width = std::max(name_width, view.name.size());
  out << "\nViews:\n    #  name" << std::string(name_width - 4, ' ')
      << "  points  inliers  outliers    rms_px  all_rms_px\n";
  int flagged = 0;
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    const ViewResult& view = result.views[i];
    char index[24];
    std::snprintf(index, sizeof index, "%5zu", i + 1);
    out << index << "  " << view.name << std::string(name_width - view.name.size(), ' ')
        << format("  %6.0f", view.num_points) << format("  %7.0f", view.num_points - view.num_outliers)
        << format("  %8.0f", view.num_outliers);
    if (!view.used) {
      out << "   skipped: " << view.problem << "\n";
      continue;
    }
    out << format("  %8.4f", view.rms_px) << format("  %10.4f", view.rms_all_px);
    if (static_cast<int>(i) == worst && rms.size() > 1) out << "  <- worst";
    if (std::find(flagged_list.begin(), flagged_list.end(), static_cast<int>(i)) != flagged_list.end()) {
      out << "  ! > 2x median";
      ++flagged;
    }
    out << "\n";
    if (options.verbose) {
      // Where each rejected point is, so that the user can look at it in the image.
      for (const int k : view.outlier_indices) {
        if (k < 0 || static_cast<std::size_t>(k) >= view.residuals.size()) continue;
        out << "         outlier: point " << k;
        if (i < views.size() && static_cast<std::size_t>(k) < views[i].board_points.size()) {
          const Eigen::Vector2d& board = views[i].board_points[k];
          out << " at board (" << format("%g", board.x()) << ", " << format("%g", board.y())
              << ")";
        }
        out << ", residual " << format("%.3g px", view.residuals[k].norm()) << "\n";
      }
    }
  }
  if (flagged > 0) {
    out << "  " << flagged << " view(s) above twice the median RMS ("
        << format("%.3g", median) << " px): check their corners\n";
  }
  out << "\nSolver: " << result.iterations << " iterations, "
      << (result.converged ? "converged" : "not converged") << ", initial RMS "
      << format("%.6g", result.initial_rms_px) << " px, " << format("%.3f", result.seconds)
      << " s\n";
  if (!result.converged || options.verbose) out << "  Last solve: " << result.solver_message << "\n";
  if (!options.output.empty()) {
    out << "Wrote " << options.output << " (" << result_format_name(*options.format) << ")\n";
  }
  if (!options.save_corners_dir.empty()) {
    out << "Wrote " << input.corners.size() << " corner files to " << options.save_corners_dir << "\n";
  }
  if (!options.report_dir.empty()) {
    out << "Wrote the report " << (std::filesystem::path(options.report_dir) / "index.html").string()
        << "\n";
  }
}

CalibrationOptions calibration_options(const AppOptions& options) {
  CalibrationOptions co;
  co.estimate_skew = options.skew;
  co.model = options.model;
  if (options.distortion == "none") {
    co.coefficients = std::vector<std::string>{};
  } else if (!options.distortion.empty()) {
    co.coefficients = split_list(options.distortion);
  }
  co.fix_principal_point = options.fix_principal_point;
  co.fix_aspect_ratio = options.fix_aspect_ratio;
  co.fix_focal_length = options.fix_focal;
  co.image_width = options.image_width;
  co.image_height = options.image_height;
  co.reject_outliers = !options.keep_outliers;
  co.num_threads = options.threads;
  return co;
}

// calib_app undistort: the calibration's camera applied to every image of a directory.
int run_undistort(const UndistortAppOptions& options) {
  const CalibrationFile file = read_calibration(options.calibration);
  if (!file.ok()) {
    print_error(file.error->to_string());
    return kExitInput;
  }
  UndistortDirOptions dir_options;
  dir_options.undistort.alpha = options.alpha;
  dir_options.undistort.fov_deg = options.fov_deg;
  dir_options.undistort.square_pixels = options.square_pixels;
  dir_options.num_threads = options.threads;
  ProgressDisplay progress("undistort", !options.quiet);
  dir_options.progress = [&](const DetectProgress& p) {
    progress.update(p, p.found ? "written" : "skipped");
  };
  const ImageFiles files = resolve_images(options.images);
  if (files.error) {
    print_error(files.error->to_string());
    return kExitInput;
  }
  const std::string source = options.images.size() == 1
                                 ? options.images[0]
                                 : "the " + std::to_string(options.images.size()) + " files of --images";
  UndistortDirResult done =
      files.directory
          ? undistort_images_in_dir(file.camera, options.images[0], options.out_dir, dir_options)
          : undistort_image_files(file.camera, files.paths, source, options.out_dir, dir_options);
  progress.finish();
  done.notes.insert(done.notes.begin(), files.notes.begin(), files.notes.end());
  if (!options.quiet) {
    for (const std::string& note : done.notes) std::cerr << kProgram << ": note: " << note << "\n";
    for (const IoError& w : done.warnings) std::cerr << kProgram << ": warning: " << w.to_string() << "\n";
  }
  if (!done.ok()) {
    for (const IoError& e : done.errors) print_error(e.to_string());
    return kExitInput;
  }
  if (!options.quiet) {
    const Intrinsics& K = done.intrinsics;
    const std::string how =
        options.fov_deg != 0.0
            ? format("%g", options.fov_deg) + " degree field of view"
            : "alpha " + format("%g", options.alpha) + (options.square_pixels ? ", square pixels" : "");
    std::cout << kProgram << " " << kVersion << ": undistorted " << done.written.size() << " of "
              << done.num_images << " images (" << done.image_size.width << " x "
              << done.image_size.height << " px, " << how << ") into "
              << options.out_dir << " in " << format("%.2f s", done.seconds) << "\n"
              << "Undistorted camera: fx " << format("%.6g", K.fx) << ", fy " << format("%.6g", K.fy)
              << ", cx " << format("%.6g", K.cx) << ", cy " << format("%.6g", K.cy)
              << ", no distortion (" << format("%.1f", done.fov_deg) << " degrees across); ";
    if (done.valid_roi.empty()) {
      std::cout << "no rectangle of valid pixels\n";
    } else {
      std::cout << "valid pixels x " << done.valid_roi.x << ".."
                << done.valid_roi.x + done.valid_roi.width - 1 << ", y " << done.valid_roi.y << ".."
                << done.valid_roi.y + done.valid_roi.height - 1 << "\n";
    }
    std::cout << "Written with the camera of the copies:";
    for (const std::string& path : done.camera_files) std::cout << " " << path;
    std::cout << "\n";
  }
  return kExitSuccess;
}

// ---- calib_app board ---------------------------------------------------------------

// The smallest ISO 216 A sheet (A4 to A0) the picture fits on, either way round: ", fits
// on A4" or ", larger than A0".
std::string paper_size(double width_mm, double height_mm) {
  const double small = std::min(width_mm, height_mm), large = std::max(width_mm, height_mm);
  const struct { const char* name; double short_side, long_side; } sheets[] = {
      {"A4", 210, 297}, {"A3", 297, 420}, {"A2", 420, 594}, {"A1", 594, 841}, {"A0", 841, 1189}};
  for (const auto& sheet : sheets) {
    if (small <= sheet.short_side && large <= sheet.long_side) {
      return std::string(", fits on ") + sheet.name + (sheet.name[1] == '4' ? "" : " (larger than A4)");
    }
  }
  return ", larger than A0";
}

// "calib_app board": a PNG of a target to print, at a stated size (docs/calib_app.md).
// Parsed on its own, before the other commands: it shares no flag with them.
int run_board(int argc, char** argv) {
  CLI::App app{"Writes a picture of a calibration target to print: a PNG whose pixels are\n"
               "--dpi per inch (its pHYs chunk says so), so that printed at 100% the squares\n"
               "are --square millimetres.",
               "calib_app board"};
  app.formatter(std::make_shared<HelpFormatter>());
  std::string target = "chessboard", pattern_text, dictionary = "DICT_5X5_100", out;
  double square_mm = 30.0, marker_mm = 0.0, margin_squares = 1.0, dpi = 300.0;
  app.add_option("--target", target,
                 "chessboard, charuco, circles (a symmetric grid of circles) or acircles "
                 "(asymmetric), as calib_app --target")
      ->capture_default_str()
      ->check(CLI::IsMember({"chessboard", "charuco", "circles", "acircles"}));
  app.add_option("--pattern", pattern_text,
                 "Required. chessboard: inner corners COLSxROWS (9x6: 10 x 7 squares); "
                 "charuco: squares COLSxROWS (11x8), as cv::aruco::CharucoBoard counts them; "
                 "circles, acircles: circles per row x rows (OpenCV's acircles sample: 4x11)")
      ->required();
  app.add_option("--square", square_mm,
                 "Side of a square, millimetres; circles, acircles: the spacing (the distance "
                 "between rows; circles of a row are 1 (circles) or 2 (acircles) spacings "
                 "apart), circles of 0.4 spacings across")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--marker", marker_mm, "charuco: side of a marker, millimetres (required)");
  app.add_option("--dictionary", dictionary, "charuco: the markers' cv::aruco dictionary")->capture_default_str();
  app.add_option("--margin", margin_squares, "White margin on each side, in squares")->capture_default_str()->check(CLI::Range(0.0, 10.0));
  app.add_option("--dpi", dpi, "Pixels per inch of the PNG")->capture_default_str()->check(CLI::Range(10.0, 2400.0));
  app.add_option("--out", out, "Required: the PNG file to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    print_error(e.what());
    std::cerr << "Run 'calib_app board --help' for the options.\n";
    return kExitUsage;
  }
  // A usage error after parsing: its line, then where the options are.
  const auto board_usage = [](const std::string& message) {
    print_error(message);
    std::cerr << "Run 'calib_app board --help' for the options.\n";
    return kExitUsage;
  };
  cv::Size pattern;
  if (!parse_pattern(pattern_text, &pattern)) {
    return board_usage("--pattern '" + pattern_text + "' is not COLSxROWS, each at least 3");
  }
  {
    std::string extension = std::filesystem::path(out).extension().string();
    for (char& ch : extension) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (extension != ".png") {
      return board_usage("--out " + out + ": the board is written as a PNG: name it FILE.png");
    }
  }
  const int px = static_cast<int>(std::lround(square_mm / 25.4 * dpi));
  const int margin = static_cast<int>(std::lround(margin_squares * px));
  cv::Mat picture;
  std::string what;
  if (target == "charuco") {
    if (!(marker_mm > 0.0)) {
      return board_usage("--target charuco needs --marker MM, the side of a marker");
    }
    CharucoBoard board;
    board.squares_x = pattern.width;
    board.squares_y = pattern.height;
    board.marker = marker_mm / square_mm;
    board.dictionary = dictionary;
    if (const std::optional<std::string> why = check_charuco_board(board)) {
      return board_usage("--target charuco: " + *why);
    }
    picture = draw_charuco_board(board, px, margin);
    what = "ChArUco board of " + std::to_string(pattern.width) + " x " + std::to_string(pattern.height) +
           " squares (" + dictionary + ")";
  } else if (target == "circles" || target == "acircles") {
    if (marker_mm != 0.0) {
      return board_usage("--marker goes with --target charuco");
    }
    CircleGrid grid;
    grid.cols = pattern.width;
    grid.rows = pattern.height;
    grid.asymmetric = target == "acircles";
    if (const std::optional<std::string> why = check_circle_grid(grid)) {
      return board_usage("--target " + target + ": " + *why);
    }
    // The outer circles' centres lie 1 + --margin spacings inside the picture's edge, as a
    // chessboard's outer corners lie one square and the margin inside it.
    picture = draw_circle_grid(grid, px, static_cast<int>(std::lround((1.0 + margin_squares) * px)));
    what = std::string(grid.asymmetric ? "asymmetric" : "symmetric") + " circle grid of " +
           std::to_string(pattern.width) + " x " + std::to_string(pattern.height) +
           " circles (--target " + target + ")";
  } else {
    if (marker_mm != 0.0) {
      return board_usage("--marker goes with --target charuco");
    }
    picture = draw_chessboard(pattern, px, margin);
    what = "chessboard of " + std::to_string(pattern.width) + " x " + std::to_string(pattern.height) +
           " inner corners";
  }
  if (picture.empty() || px < 8) {
    return board_usage("the board cannot be drawn at " + format("%g", dpi) + " dpi (squares of " +
                       std::to_string(px) + " px; at least 8)");
  }
  const IoStatus status = write_board_png(out, picture, dpi);
  if (!status.ok()) {
    print_error(status.error->to_string());
    return kExitInput;
  }
  // The squares are a whole number of pixels: the printed square is px / dpi inches, not
  // quite --square (30 mm at 300 dpi: 354 px = 29.972 mm). That is the size to calibrate with.
  const double printed_mm = px / dpi * 25.4;
  const std::string printed = format("%.6g", printed_mm);
  std::string asked;
  if (std::abs(printed_mm - square_mm) > 1e-9 * square_mm) {
    asked = "; " + format("%g", square_mm) + " mm asked for: calibrate with --square " + printed;
    if (target == "charuco") {
      asked += " --marker " + format("%.6g", marker_mm * printed_mm / square_mm);
    }
    asked += ", or measure the print";
  }
  const bool circles = target == "circles" || target == "acircles";
  if (circles) {
    // The spacing, and the circles' diameter, as printed.
    what += ", circles of " + format("%.6g", 2.0 * CircleGrid().radius * printed_mm) + " mm across";
  }
  std::cout << "Wrote " << out << ": " << what << (circles ? ", spacing " : ", squares of ")
            << printed << " mm (" << px
            << " px at " << format("%g", dpi) << " dpi" << asked << "), " << picture.cols << " x "
            << picture.rows << " px = " << format("%.1f", picture.cols / dpi * 25.4) << " x "
            << format("%.1f", picture.rows / dpi * 25.4) << " mm"
            << paper_size(picture.cols / dpi * 25.4, picture.rows / dpi * 25.4)
            << "; print at 100% (no scaling)\n";
  return kExitSuccess;
}

// "calib_app compare A B [C ...]": how different the calibrations are where it matters
// (compare_cameras(), as mrcal's projection_diff), A against each of the others.
int run_compare(int argc, char** argv) {
  CLI::App app{"Compare calibrations of one camera: the pixel difference of projecting the same "
               "rays through A and B after fitting the rotation between their frames (at "
               "infinity; a full transform at --distance), as mrcal's projection_diff; the fit "
               "is weighted by the two projection uncertainties when both camcalib JSON files "
               "carry them at that distance, else made over a central region",
               "calib_app compare"};
  app.formatter(std::make_shared<HelpFormatter>());
  std::vector<std::string> files;
  double distance = std::numeric_limits<double>::infinity();
  std::string output, report_dir;
  int grid = 60;
  app.add_option("files", files, "Calibration files (camcalib JSON, OpenCV or ROS YAML), the "
                                 "first compared with each of the others")
      ->required()
      ->expected(2, 1000)
      ->type_name("FILE");
  app.add_option("--distance", distance, "Points at this distance along the rays (the files' "
                                         "board units) instead of at infinity")
      ->type_name("D")
      ->check(camcalib::app::positive_number());
  app.add_option("--output", output, "Write the differences as JSON (docs/formats.md)")->type_name("FILE");
  app.add_option("--report", report_dir, "Write a PNG map of each difference into this directory")
      ->type_name("DIR");
  app.add_option("--grid", grid, "Grid columns over the image")->type_name("N")->check(CLI::Range(2, 1000));
  app.footer(std::string("\nExit codes: 0 compared, 2 usage error, 3 a file cannot be read or "
                         "written or has no image size, 4 the cameras cannot be compared (e.g. "
                         "different image sizes).\n") + docs_help());
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    print_error(e.what());
    std::cerr << "Run 'calib_app compare --help' for the options.\n";
    return kExitUsage;
  }
  std::vector<Camera> cameras;
  std::vector<std::optional<UncertaintyGrid>> grids;  // each file's "projection_uncertainty"
  for (const std::string& file : files) {
    const CalibrationFile read = read_calibration(file);
    if (!read.ok()) {
      print_error(read.error->to_string());
      return kExitInput;
    }
    if (read.camera.image_width() <= 0 || read.camera.image_height() <= 0) {
      print_error(file + ": has no image size; compare needs it (calibrate with --image-size)");
      return kExitInput;
    }
    cameras.push_back(read.camera);
    grids.push_back(read.projection_uncertainty);
  }
  // The fit is weighted by the two uncertainties when both files carry the grid at the
  // distance compared at (interpolated to the compare grid), else over the central region;
  // `fits[i]` says which, and why not.
  const auto grid_distance = [](double d) {
    return std::isinf(d) ? std::string("infinity") : format("distance %g", d);
  };
  std::vector<std::string> fits;
  std::vector<CameraDifference> differences;
  for (std::size_t i = 1; i < cameras.size(); ++i) {
    CompareOptions compare;
    compare.distance = distance;
    compare.grid_columns = grid;
    std::string why_not;
    for (const std::size_t f : {std::size_t{0}, i}) {
      if (!why_not.empty()) break;
      if (!grids[f]) {
        why_not = files[f] + " has no projection uncertainty";
      } else if (!(grids[f]->distance == distance)) {  // both infinite, or equal
        why_not = files[f] + "'s projection uncertainty is at " + grid_distance(grids[f]->distance) +
                  ", not at " + grid_distance(distance);
      }
    }
    if (why_not.empty()) {
      const UncertaintyGrid& grid_a = *grids[0];
      const UncertaintyGrid& grid_b = *grids[i];
      compare.uncertainty_a = [&grid_a](const Eigen::Vector2d& q) { return uncertainty_at(grid_a, q); };
      compare.uncertainty_b = [&grid_b](const Eigen::Vector2d& q) { return uncertainty_at(grid_b, q); };
    }
    CameraDifference d = compare_cameras(cameras[0], cameras[i], compare);
    if (!d.ok) {
      print_error(files[0] + " and " + files[i] + " cannot be compared: " + d.problem);
      return kExitCalibration;
    }
    if (!d.converged) {
      std::cerr << kProgram << ": warning: " << files[0] << " and " << files[i] << ": the fit of the "
                << (std::isinf(distance) ? "rotation" : "transform") << " stopped after "
                << compare.max_iterations
                << " iterations before converging; the differences are from where it stopped\n";
    }
    fits.push_back(d.weighted ? std::string("fit weighted by both projection uncertainties")
                              : "fit within " + format("%.0f", d.focus_radius_px) +
                                    " px of the centre (" + why_not + ")");
    differences.push_back(std::move(d));
  }
  if (!report_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(report_dir, ec);
    for (std::size_t i = 0; i < differences.size(); ++i) {
      const std::string path = report_dir + "/difference_" + std::to_string(i + 1) + ".png";
      const IoStatus written = write_difference_map(
          path, differences[i], cameras[0].image_width(), cameras[0].image_height(),
          "Projection difference " + std::filesystem::path(files[0]).filename().string() + " vs " +
              std::filesystem::path(files[i + 1]).filename().string());
      if (!written.ok()) {
        print_error(written.error->to_string());
        return kExitInput;
      }
    }
  }
  if (!output.empty()) {
    const IoStatus written = write_comparison_json(output, files, distance, differences);
    if (!written.ok()) {
      print_error(written.error->to_string());
      return kExitInput;
    }
  }
  std::cout << "Projection difference from " << files[0] << " ("
            << (std::isinf(distance) ? std::string("at infinity, rotation fitted")
                                     : format("at distance %g, transform fitted", distance))
            << "):\n";
  for (std::size_t i = 0; i < differences.size(); ++i) {
    const CameraDifference& d = differences[i];
    std::cout << "  " << files[i + 1] << ": median " << format("%.3g", d.median_px) << " px, 95% "
              << format("%.3g", d.p95_px) << " px, max " << format("%.3g", d.max_px)
              << " px; rotation " << format("%.3g", Eigen::AngleAxisd(d.R_b_a).angle() * 180.0 / M_PI)
              << " deg";
    // At a finite distance the fitted transform has a translation too (board units; at
    // infinity it has none: a translation does not move a point at infinity). Unweighted,
    // the fit sees only t / d, so t grows with the distance: a by-product of the fit, not
    // an offset between the cameras.
    if (!std::isinf(distance)) {
      std::cout << ", translation " << format("%.3g", d.t_b_a.x()) << " " << format("%.3g", d.t_b_a.y())
                << " " << format("%.3g", d.t_b_a.z()) << " board units"
                << (d.weighted ? "" : " (scales with --distance)");
    }
    std::cout << "; " << fits[i] << "\n";
  }
  if (!output.empty()) std::cout << "Wrote " << output << "\n";
  if (!report_dir.empty()) std::cout << "Wrote the maps into " << report_dir << "\n";
  return kExitSuccess;
}

int run(int argc, char** argv) {
  // calib_app rig and calib_app compare have their own flags (rig_command.cc, run_compare()).
  if (argc > 1 && std::string(argv[1]) == "rig") return camcalib::app::run_rig(argc - 1, argv + 1, docs_help());
  if (argc > 1 && std::string(argv[1]) == "rectify") {
    return camcalib::app::run_rectify(argc - 1, argv + 1, docs_help());
  }
  // calib_app board: a target to print (run_board above).
  if (argc > 1 && std::string(argv[1]) == "board") return run_board(argc - 1, argv + 1);
  if (argc > 1 && std::string(argv[1]) == "compare") return run_compare(argc - 1, argv + 1);
  AppOptions options;
  UndistortAppOptions undistort_options;
  bool undistort = false;
  if (const std::optional<int> exit_code =
          parse_command_line(argc, argv, &options, &undistort_options, &undistort)) {
    return *exit_code;
  }
  if (undistort) return run_undistort(undistort_options);
  CalibrationOptions calibration = calibration_options(options);

  // Before the detection and the solve, which may take long: a report that cannot be
  // written should stop the run now, not after it.
  if (!options.report_dir.empty()) {
    const IoStatus usable = check_report_dir(options.report_dir);
    if (!usable.ok()) {
      print_error(usable.error->to_string());
      return kExitInput;
    }
  }

  if (!options.initial_guess.empty()) {
    CalibrationFile guess = read_calibration(options.initial_guess);
    if (!guess.ok()) {
      print_error(guess.error->to_string());
      return kExitInput;
    }
    if (!options.model_given) {
      calibration.model = guess.camera.model();
      // The format was checked with --model's default; the guess may have another model.
      if (options.format) {
        if (const std::string problem = check_result_format(*options.format, calibration);
            !problem.empty()) {
          print_error("--format " + std::string(result_format_name(*options.format)) + ": " +
                      problem + " (the model of " + options.initial_guess + ")");
          return kExitUsage;
        }
      }
    } else if (guess.camera.model() != calibration.model) {
      print_error(options.initial_guess + ": the guess is a " + guess.camera.model_name() +
                  " camera, but --model is " + model_info(calibration.model).name);
      return kExitUsage;
    }
    calibration.initial_guess = guess.camera;
    if (calibration.image_width == 0) {
      calibration.image_width = guess.camera.image_width();
      calibration.image_height = guess.camera.image_height();
    }
  }

  InputViews input = load_views(options);
  if (!options.quiet) {
    // A directory of images beside the corner files would print a note per image; a few
    // are enough to show what was ignored.
    const std::size_t shown = options.verbose ? input.notes.size() : std::min<std::size_t>(5, input.notes.size());
    for (std::size_t i = 0; i < shown; ++i) std::cerr << kProgram << ": note: " << input.notes[i] << "\n";
    if (shown < input.notes.size()) {
      std::cerr << kProgram << ": note: ... and " << input.notes.size() - shown
                << " more files ignored (--verbose lists them)\n";
    }
    for (const IoError& w : input.warnings) {
      // Detection's warnings already end in "skipped".
      std::cerr << kProgram << ": warning: " << w.to_string()
                << (!options.from_images() ? " (view skipped)" : "") << "\n";
    }
    if (input.pattern_warning) {
      std::cerr << kProgram << ": warning: " << input.pattern_warning->to_string() << "\n";
    }
    if (input.grid_mismatch) {
      std::cerr << kProgram << ": warning: " << input.grid_mismatch->to_string() << "\n";
    }
  }
  if (!input.errors.empty()) {
    // One line per bad file; past five (a wrong --image-size makes every file bad) the
    // first five show what is wrong, and --verbose lists them all.
    const std::size_t shown = options.verbose ? input.errors.size() : std::min<std::size_t>(5, input.errors.size());
    for (std::size_t i = 0; i < shown; ++i) print_error(input.errors[i].to_string());
    if (shown < input.errors.size()) {
      print_error("... and " + std::to_string(input.errors.size() - shown) +
                  " more files with errors (--verbose lists them)");
    }
    return kExitInput;
  }
  if (input.image_width > 0 && options.image_width > 0 &&
      (input.image_width != options.image_width || input.image_height != options.image_height)) {
    print_error(options.images_source + ": the images are " + std::to_string(input.image_width) +
                " x " + std::to_string(input.image_height) + " pixels but --image-size says " +
                std::to_string(options.image_width) + " x " + std::to_string(options.image_height));
    return kExitInput;
  }
  if (calibration.image_width == 0 && input.image_width > 0) {
    calibration.image_width = input.image_width;
    calibration.image_height = input.image_height;
  }
  if (!options.save_corners_dir.empty()) {
    // Written before the solve: the corners are the detection's result whatever the
    // calibration makes of them, and a failed calibration can be retried from them
    // with other options without detecting again.
    const std::vector<IoError> errors = write_corner_files(options.save_corners_dir, input.corners);
    if (!errors.empty()) {
      for (const IoError& e : errors) print_error(e.to_string());
      return kExitInput;
    }
  }
  if (options.format && result_format_needs_image_size(*options.format) &&
      calibration.image_width == 0) {
    print_error(std::string("--format ") + result_format_name(*options.format) +
                ": the file needs the image size; give --image-size WxH");
    return kExitUsage;
  }
  if (options.fix_principal_point && !calibration.initial_guess && calibration.image_width == 0) {
    print_error("--fix-principal-point holds (cx, cy) at the image centre: give --image-size WxH "
                "(or --initial-guess FILE)");
    return kExitUsage;
  }

  // --model auto: every candidate scored by cross-validation, the chosen one calibrated.
  std::vector<ModelCandidate> model_selection;
  if (options.model_auto) {
    const ModelSelection selection =
        select_model(input.views, default_model_candidates(calibration));
    if (!selection.ok) {
      print_error("--model auto: " + selection.problem);
      return kExitCalibration;
    }
    if (!options.quiet) {
      std::cout << "Model selection (" << selection.folds
                << "-fold cross-validation over the views: RMS per point of held-out views, "
                   "their poses refitted):\n";
      for (std::size_t i = 0; i < selection.candidates.size(); ++i) {
        const ModelCandidate& c = selection.candidates[i];
        std::cout << "  " << c.name << std::string(c.name.size() < 34 ? 34 - c.name.size() : 1, ' ');
        if (c.ok) {
          std::cout << format("cv %8.4f px", c.cv_rms_px) << format("   fit %8.4f px", c.rms_px);
        } else {
          std::cout << (c.excluded ? "out: " : "failed: ") << c.problem;
        }
        if (static_cast<int>(i) == selection.chosen) std::cout << "   <- chosen";
        std::cout << "\n";
      }
      std::cout << "\n";
    }
    calibration = selection.candidates[static_cast<std::size_t>(selection.chosen)].options;
    model_selection = selection.candidates;
    for (std::size_t i = 0; i < model_selection.size(); ++i) {
      model_selection[i].options.initial_guess.reset();
    }
  }

  // A circle grid's centres corrected for the centroid bias (calibrate_circle_grid()): the
  // residuals, the summary and the report are of the corrected centres, the corner files
  // (--save-corners, written above) of the detected ones.
  CalibrationResult result;
  if (options.circle_correction > 0.0) {
    CircleCalibration corrected =
        calibrate_circle_grid(input.views, calibration, options.circle_correction * options.square);
    result = std::move(corrected.result);
    if (corrected.rounds > 0) {
      input.views = std::move(corrected.views);
      input.correction =
          "Circle centres: corrected for the shift of the blobs' centroids from the centres "
          "(circles of radius " + format("%g", options.circle_correction) + " spacings, " +
          std::to_string(corrected.rounds) + " rounds): by " +
          format("%.3f", corrected.rms_offset_px) + " px RMS, at most " +
          format("%.3f", corrected.max_offset_px) + " px (--circle-radius 0 keeps them as detected)";
    }
  } else {
    result = calibrate(input.views, calibration);
  }
  if (!options.quiet) {
    for (const std::string& w : result.warnings) std::cerr << kProgram << ": warning: " << w << "\n";
  }
  if (!result.ok()) {
    print_error(std::string("calibration failed (") + status_name(result.status) +
                "): " + result.message);
    std::cerr << kProgram << ": hint: " << hint_for(options, input, result.status) << "\n";
    return kExitCalibration;
  }

  if (!options.output.empty()) {
    ResultFileOptions file_options;
    file_options.camera_name = options.camera_name;
    BoardInfo board;
    board.cols = input.board_cols;
    board.rows = input.board_rows;
    if (options.square_given) board.square = options.square;
    if (!input.correction.empty()) board.circle_radius = options.circle_correction;
    file_options.board = board;
    file_options.calibration = calibration;
    file_options.model_selection = model_selection;
    std::vector<std::string> warnings;
    const IoStatus written =
        write_result(options.output, *options.format, result, file_options, &warnings);
    if (!written.ok()) {
      print_error(written.error->to_string());
      return kExitInput;
    }
    if (!options.quiet) {
      for (const std::string& w : warnings) std::cerr << kProgram << ": warning: " << w << "\n";
    }
  }
  if (!options.report_dir.empty()) {
    ReportOptions report;
    report.image_files = input.image_files;
    report.notes.push_back("Views from " +
                           (!options.from_images() ? "the corner files in " + options.corners_dir
                                                       : "the images in " + options.images_source) +
                           ", board squares of " + format("%g", options.square) + " units.");
    if (!input.detection.empty()) report.notes.push_back(input.detection);
    if (!input.correction.empty()) report.notes.push_back(input.correction);
    for (const IoError& w : input.warnings) report.notes.push_back("Skipped: " + w.to_string());
    if (input.pattern_warning) report.notes.push_back("Warning: " + input.pattern_warning->to_string());
    const IoStatus written = write_report(options.report_dir, input.views, result, report);
    if (!written.ok()) {
      print_error(written.error->to_string());
      return kExitInput;
    }
  }
  if (!options.quiet) {
    print_summary(options, input, result);
    // The summary is all there is of the calibration: say so, once.
    if (options.output.empty()) {
      std::cerr << kProgram << ": note: no --output given, so the calibration was not written "
                                "to a file\n";
    }
  }
  return kExitSuccess;
}

}  // namespace

int main(int argc, char** argv) {
  // Ceres logs through glog; every failure reaches the user as calib_app's own one-line
  // message, so glog's lines ("Terminating: ...") would only be noise on stderr.
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_FATAL;
  google::InitGoogleLogging(argv[0]);
  // The libraries report failures as values; this is the last line of defence against
  // an exception from the standard library (e.g. std::bad_alloc on a huge input).
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    print_error(std::string("unexpected failure: ") + e.what());
    return kExitInput;
  }
}
