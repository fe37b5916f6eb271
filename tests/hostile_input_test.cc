// Issue 5's "Hostile input" list, end to end on the built calib_app (CALIB_APP_PATH):
//
//   Each of these ends with a one-line error, a documented exit code (2, 3 or 4), no
//   output file, within a second, and never a crash, a hang or a NaN in a result.
//
// Every case runs calib_app under `timeout` (a hang fails, it does not block the suite)
// with --output into an empty directory, then checks: the exit code; stderr holds
// exactly the expected "calib_app: error: " line(s) (input errors as FILE:LINE:) and
// nothing but documented extra lines (the hint of a failed calibration, notes, warnings);
// every stderr line is short printable ASCII; stdout is empty; the output directory is
// still empty (no result, no temporary file); the wall time is under kTimeLimitSeconds
// (the target is 1 s; the limit is looser for loaded CI machines, and every measured
// time is printed at the end). The library-level tests at the bottom check that
// camcalib::calibrate() returns finite numbers in every field for each hostile view set
// that parses (and for views the parser would refuse).
//
// corner_io_test checks the parser's messages one by one and calib_app_test the exit
// codes on the formats document's list; this file adds the hostile list's cases those do
// not cover, the stricter whole-run checks above, and the degenerate view sets.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "camcalib/calibrate.h"
#include "camcalib/io/corner_io.h"
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using testing::RunResult;
using testing::TempDir;
using testing::write_text;

const std::string kApp = CALIB_APP_PATH;
// OpenCV's left*.jpg sample as corner files: 13 good views of 6 x 9 corners.
const std::string kData = std::string(CAMCALIB_SOURCE_DIR) + "/data/left";
const std::string kTimeout = "/usr/bin/timeout";
const std::string kSetpriv = "/usr/bin/setpriv";
// The issue asks for 1 s; CI machines are loaded, so the assertion is looser. Every
// measured time is printed (see TimesReport).
constexpr double kTimeLimitSeconds = 3.0;
// A hang is killed after this long (then SIGKILL 5 s later) and fails the case.
constexpr const char* kHangSeconds = "20";

// ---- measured times, printed once at the end -------------------------------------------

std::map<std::string, double>& measured_times() {
  static std::map<std::string, double> times;
  return times;
}

class TimesReport : public ::testing::Environment {
 public:
  void TearDown() override {
    if (measured_times().empty()) return;
    double worst = 0.0;
    std::string worst_name;
    std::cout << "\ncalib_app wall time per hostile case:\n";
    for (const auto& [name, seconds] : measured_times()) {
      std::cout << "  " << std::left << std::setw(58) << name << std::right << std::fixed
                << std::setprecision(3) << seconds << " s\n";
      if (seconds > worst) {
        worst = seconds;
        worst_name = name;
      }
    }
    std::cout << "  slowest: " << worst_name << " " << worst << " s (limit "
              << kTimeLimitSeconds << " s)\n";
  }
};
::testing::Environment* const kTimesReport =
    ::testing::AddGlobalTestEnvironment(new TimesReport);

// The case's label for a parameterised test, Suite.Test otherwise.
std::string current_test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (!info) return "?";
  const std::string name = info->name();
  const std::size_t slash = name.rfind('/');
  return slash != std::string::npos ? name.substr(slash + 1)
                                    : std::string(info->test_suite_name()) + "." + name;
}

// ---- running calib_app -------------------------------------------------------------------

struct TimedRun : RunResult {
  double seconds = 0.0;
};

// Runs `prefix... calib_app args...` under `timeout`, timed. `prefix` is e.g. setpriv.
TimedRun run_app(const TempDir& tmp, const std::vector<std::string>& args,
                 const std::vector<std::string>& prefix = {}) {
  std::vector<std::string> full = {"-k", "5", kHangSeconds};
  full.insert(full.end(), prefix.begin(), prefix.end());
  full.push_back(kApp);
  full.insert(full.end(), args.begin(), args.end());
  const auto start = std::chrono::steady_clock::now();
  TimedRun run;
  static_cast<RunResult&>(run) = testing::run_program(kTimeout, full, tmp.path().string());
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string key = current_test_name();
  for (int n = 2; measured_times().count(key); ++n) key = current_test_name() + " #" + std::to_string(n);
  measured_times()[key] = run.seconds;
  return run;
}

std::string regex_escape(const std::string& text) {
  static const std::string special = R"(\^$.|?*+()[]{})";
  std::string out;
  for (char c : text) {
    if (special.find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t pos = 0; (pos = text.find(from, pos)) != std::string::npos; pos += to.size()) {
    text.replace(pos, from.size(), to);
  }
  return text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) {
      lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return lines;
}

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// "nan", "inf", "infinity" as words, any case: what a printed non-finite double looks like.
bool has_non_finite_text(const std::string& text) {
  static const std::regex word(R"((^|[^A-Za-z_])(nan|inf|infinity)([^A-Za-z_]|$))",
                               std::regex::icase);
  return std::regex_search(text, word);
}

// What a failed run must look like.
struct Expected {
  int exit_code = 3;
  // ECMAScript regexes, one per expected "calib_app: error: " line (the text after that
  // prefix), in order. "{IN}" stands for the --corners path, regex-escaped.
  std::vector<std::string> errors;
  int notes = 0;     // "calib_app: note: " lines (files ignored), exactly.
  int warnings = 0;  // "calib_app: warning: " lines (views skipped); -1: any number.
};

// Checks everything a hostile input must end with; `in` is the --corners path, `out_dir`
// the directory of --output.
void expect_clean_failure(const TimedRun& run, const Expected& expected, const std::string& in,
                          const std::string& out_dir) {
  const char* meaning = run.exit_code == 124 ? " (timed out: a hang)"
                        : run.exit_code == -2 ? " (killed by a signal: a crash)"
                        : run.exit_code >= 128 ? " (killed by a signal: a crash)"
                                               : "";
  EXPECT_EQ(run.exit_code, expected.exit_code) << meaning << "\nstderr:\n" << run.err;
  EXPECT_LT(run.seconds, kTimeLimitSeconds) << "the run took " << run.seconds << " s";
  std::cout << "[   time   ] " << std::fixed << std::setprecision(3) << run.seconds
            << " s, exit " << run.exit_code << "\n";

  EXPECT_EQ(run.out, "") << "stdout must be empty on failure";
  EXPECT_FALSE(has_non_finite_text(run.out)) << run.out;

  ASSERT_TRUE(run.err.empty() || run.err.back() == '\n') << "stderr does not end in a newline";
  std::vector<std::string> errors;
  int hints = 0, notes = 0, warnings = 0, usage_tips = 0;
  for (const std::string& line : lines_of(run.err)) {
    EXPECT_LE(line.size(), 1000u) << "an overlong stderr line: " << line.substr(0, 200) << "...";
    EXPECT_TRUE(std::all_of(line.begin(), line.end(),
                            [](char c) { return c >= 0x20 && c < 0x7f; }))
        << "unprintable bytes on stderr: " << line.substr(0, 200);
    if (starts_with(line, "calib_app: error: ")) {
      errors.push_back(line.substr(18));
    } else if (starts_with(line, "calib_app: hint: ")) {
      ++hints;
      // A failed calibration's message and hint say what is wrong in words, never NaN.
      EXPECT_FALSE(has_non_finite_text(line)) << line;
    } else if (starts_with(line, "calib_app: note: ")) {
      ++notes;
    } else if (starts_with(line, "calib_app: warning: ")) {
      ++warnings;
    } else if (line == "Run 'calib_app --help' for the options.") {
      ++usage_tips;  // CLI11's parse errors add it (see the report on docs/calib_app.md).
    } else {
      ADD_FAILURE() << "unexpected stderr line: " << line;
    }
  }
  const std::string in_re = regex_escape(in);
  ASSERT_EQ(errors.size(), expected.errors.size()) << "error lines; stderr:\n" << run.err;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    const std::string pattern = replace_all(expected.errors[i], "{IN}", in_re);
    EXPECT_TRUE(std::regex_match(errors[i], std::regex(pattern)))
        << "error line " << i << ":\n  " << errors[i] << "\ndoes not match\n  " << pattern;
    if (expected.exit_code == 4) {
      EXPECT_FALSE(has_non_finite_text(errors[i])) << errors[i];
    }
  }
  // A failed calibration gives one hint (docs/calib_app.md); nothing else does.
  EXPECT_EQ(hints, expected.exit_code == 4 ? 1 : 0) << run.err;
  EXPECT_LE(usage_tips, expected.exit_code == 2 ? 1 : 0) << run.err;
  EXPECT_EQ(notes, expected.notes) << run.err;
  if (expected.warnings >= 0) {
    EXPECT_EQ(warnings, expected.warnings) << run.err;
  }

  // No result and no temporary file ("." + name + ".tmp-...") next to it.
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(out_dir)) {
    left.push_back(entry.path().filename().string());
  }
  EXPECT_TRUE(left.empty()) << "left in the output directory: " << ::testing::PrintToString(left);
}

// ---- writing views -------------------------------------------------------------------------

void copy_data(const std::string& dir) {
  for (const auto& entry : fs::directory_iterator(kData)) {
    if (entry.path().extension() == ".txt") {
      fs::copy_file(entry.path(), dir + "/" + entry.path().filename().string());
    }
  }
}

testing::SyntheticScene scene(int num_views, bool parallel, double noise_px, unsigned seed = 3) {
  testing::SyntheticOptions so;
  so.num_views = num_views;
  so.rows = 6;
  so.cols = 9;
  so.parallel = parallel;
  so.noise_px = noise_px;
  so.seed = seed;
  return testing::make_scene(testing::default_synthetic_camera(), so);
}

void write_views(const std::string& dir, const std::vector<View>& views, int rows = 6,
                 int cols = 9) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    write_text(dir + "/v" + std::to_string(i) + ".txt", testing::grid_text(views[i], rows, cols));
  }
}

// A point-format file of `view` (for board points that are not grid corners).
void write_point_views(const std::string& dir, const std::vector<View>& views) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    write_text(dir + "/p" + std::to_string(i) + ".txt", testing::point_text(views[i]));
  }
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string bytes(n, '\0');
  for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
  return bytes;
}

// A grid file of 4 good corners whose line 6 is `bad_line`.
std::string grid_with_line6(const std::string& bad_line) {
  return "6,9\n0,0,100,100\n0,1,110,100\n1,0,100,110\n1,1,110,110\n" + bad_line + "\n";
}

// Views whose image points are all on one line (a board seen edge-on, or junk).
std::vector<View> image_points_on_a_line(int num_views) {
  std::vector<View> views = scene(num_views, false, 0.0).views;
  for (View& v : views) {
    for (std::size_t k = 0; k < v.image_points.size(); ++k) {
      v.image_points[k] = Eigen::Vector2d(100.0 + 3.0 * k, 200.0 + 1.5 * k);
    }
  }
  return views;
}

std::vector<View> board_points_on_a_row(int num_views) {
  std::vector<View> views = scene(num_views, false, 0.2).views;
  for (View& v : views) {
    View row;
    row.name = v.name;
    for (std::size_t k = 0; k < v.board_points.size(); ++k) {
      if (v.board_points[k].y() == 0.0) {
        row.board_points.push_back(v.board_points[k]);
        row.image_points.push_back(v.image_points[k]);
      }
    }
    v = row;
  }
  return views;
}

// Fronto-parallel views that differ only by a rotation about the optical axis and a
// shift: parallel planes, degenerate for the focal length (docs/method.md, step 2).
std::vector<View> fronto_parallel_views(int num_views) {
  const Camera camera = testing::default_synthetic_camera();
  std::vector<View> views;
  for (int i = 0; i < num_views; ++i) {
    const SE3 T(so3_exp(Eigen::Vector3d(0, 0, 0.3 * i - 0.6)),
                Eigen::Vector3d(-4.0 + 0.3 * i, -2.5 + 0.2 * i, 14.0 + i));
    View v;
    v.name = "f" + std::to_string(i);
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 9; ++c) {
        Eigen::Vector2d pixel;
        if (!camera.project(T * Eigen::Vector3d(c, r, 0), &pixel)) continue;
        v.board_points.emplace_back(c, r);
        v.image_points.push_back(pixel);
      }
    }
    views.push_back(v);
  }
  return views;
}

// ---- the hostile list ---------------------------------------------------------------------

struct HostileCase {
  std::string label;
  // Writes the input under `root` (an empty directory) and returns the --corners path.
  std::function<std::string(const std::string& root)> make;
  std::vector<std::string> args;  // After --corners IN --output OUT.
  Expected expected;
};

void PrintTo(const HostileCase& c, std::ostream* os) { *os << c.label; }

// The input goes to root/views; most cases put their bad file among the 13 good views of
// the data set, so that the bad file alone is to blame.
std::string views_dir(const std::string& root) {
  const std::string dir = root + "/views";
  fs::create_directories(dir);
  return dir;
}

std::function<std::string(const std::string&)> good_views_plus(const std::string& name,
                                                                const std::string& text) {
  return [name, text](const std::string& root) {
    const std::string dir = views_dir(root);
    copy_data(dir);
    write_text(dir + "/" + name, text);
    return dir;
  };
}

std::function<std::string(const std::string&)> only(const std::vector<View>& views,
                                                    bool point_format = false) {
  return [views, point_format](const std::string& root) {
    const std::string dir = views_dir(root);
    point_format ? write_point_views(dir, views) : write_views(dir, views);
    return dir;
  };
}

Expected input_error(const std::string& error) { return Expected{3, {error}, 0, 0}; }

// A failed calibration: the core's status in the message, any number of warnings (one
// per view the core skipped).
Expected calibration_failure(const std::string& status) {
  return Expected{4, {"calibration failed \\(" + status + "\\): .*"}, 0, -1};
}

std::vector<HostileCase> empty_and_junk_cases() {
  std::vector<HostileCase> cases;
  cases.push_back({"EmptyDirectory", views_dir, {},
                   input_error("{IN}:0: no \\.txt or \\.csv corner files in the directory")});
  cases.push_back({"DirectoryOfOtherFilesOnly",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     write_text(dir + "/left01.jpg", random_bytes(1000, 1));
                     write_text(dir + "/README.md", "corners\n");
                     fs::create_directories(dir + "/sub.txt");  // A directory so named.
                     return dir;
                   },
                   {},
                   Expected{3, {"{IN}:0: no \\.txt or \\.csv corner files in the directory"}, 3, 0}});
  for (unsigned seed : {1u, 2u}) {
    cases.push_back({"BinaryJunkAmongGoodViews_seed" + std::to_string(seed),
                     good_views_plus("junk.txt", random_bytes(64 << 10, seed)),
                     {},
                     input_error("{IN}/junk\\.txt:[1-9][0-9]*: .+")});
  }
  cases.push_back({"BinaryJunkAlone", good_views_plus("junk.csv", random_bytes(1 << 20, 9)), {},
                   input_error("{IN}/junk\\.csv:[1-9][0-9]*: .+")});
  cases.push_back({"NulBytes", good_views_plus("nul.txt", std::string(4000, '\0')), {},
                   input_error("{IN}/nul\\.txt:1: the first data line has 1 field; .*")});
  cases.push_back({"Utf16Text",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     std::string text = "\xff\xfe";
                     for (char c : std::string("6,9\n0,0,1,1\n0,1,2,2\n1,0,3,3\n1,1,4,4\n")) {
                       text += c;
                       text += '\0';
                     }
                     write_text(dir + "/utf16.txt", text);
                     return dir;
                   },
                   {},
                   input_error("{IN}/utf16\\.txt:1: .*\\\\xff\\\\xfe.*")});
  cases.push_back({"ExecutableAsCornerFile",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     // Its first 4 MiB: a sanitizer build of calib_app is larger than the
                     // parser's 64 MiB file limit, which is a different case (below).
                     std::ifstream in(kApp, std::ios::binary);
                     std::string bytes(4u << 20, '\0');
                     in.read(&bytes[0], static_cast<std::streamsize>(bytes.size()));
                     bytes.resize(static_cast<size_t>(in.gcount()));
                     std::ofstream(dir + "/calib_app.txt", std::ios::binary) << bytes;
                     return dir;
                   },
                   {},
                   input_error("{IN}/calib_app\\.txt:[1-9][0-9]*: .+")});
  cases.push_back({"ZeroByteFileAmongGoodViews", good_views_plus("empty.txt", ""), {},
                   input_error("{IN}/empty\\.txt:0: empty file")});
  cases.push_back({"EveryFileZeroBytes",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     for (const char* name : {"a.txt", "b.csv", "c.txt"}) write_text(dir + "/" + name, "");
                     return dir;
                   },
                   {},
                   // One line per bad file (docs/calib_app.md).
                   Expected{3,
                            {"{IN}/a\\.txt:0: empty file", "{IN}/b\\.csv:0: empty file",
                             "{IN}/c\\.txt:0: empty file"},
                            0,
                            0}});
  cases.push_back({"EveryFileZeroBytesSkippingBadViews",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     for (const char* name : {"a.txt", "b.txt", "c.txt"}) write_text(dir + "/" + name, "");
                     return dir;
                   },
                   {"--skip-bad-views"},
                   Expected{4, {"calibration failed \\(too few views\\): .*"}, 0, 3}});
  return cases;
}

std::vector<HostileCase> number_cases() {
  std::vector<HostileCase> cases;
  struct Value {
    const char* label;
    const char* text;
    const char* message;
  };
  const std::vector<Value> values = {
      {"nan", "nan", "is not a finite number"},
      {"MinusNan", "-nan", "is not a finite number"},
      {"NanPayload", "nan(0x7ff)", "is not a finite number"},
      {"inf", "inf", "is not a finite number"},
      {"MinusInfinity", "-Infinity", "is not a finite number"},
      {"1e300", "1e300", "is larger in magnitude than the limit of 1e\\+12"},
      {"DblMax", "1.7976931348623157e308", "is larger in magnitude than the limit of 1e\\+12"},
      {"1e309", "1e309", "is out of the range of a double"},
      {"JustAboveTheLimit", "1000000000000.0001", "is larger in magnitude than the limit of 1e\\+12"},
  };
  for (const Value& v : values) {
    const std::string quoted = regex_escape(std::string("'") + v.text + "' ") + v.message;
    cases.push_back({std::string("GridU_") + v.label,
                     good_views_plus("bad.txt", grid_with_line6(std::string("1,2,") + v.text + ",120")),
                     {},
                     input_error("{IN}/bad\\.txt:6: u: " + quoted)});
    if (std::string(v.label) != "nan" && std::string(v.label) != "MinusInfinity" &&
        std::string(v.label) != "1e300") {
      continue;  // The point format's fields go through the same check: three suffice.
    }
    cases.push_back({std::string("PointY_") + v.label,
                     good_views_plus("bad.txt", "# X Y u v\n0 0 1 1\n1 0 2 2\n0 " +
                                                    std::string(v.text) + " 3 3\n1 1 4 4\n"),
                     {},
                     input_error("{IN}/bad\\.txt:4: Y: " + quoted)});
  }
  // A number where a count must be.
  for (const char* header : {"nan,9", "6,inf", "1e300,9", "6.0,9"}) {
    cases.push_back({std::string("GridHeader_") + replace_all(replace_all(header, ",", "_"), ".", "p"),
                     good_views_plus("bad.txt", std::string(header) + "\n0,0,1,1\n0,1,2,2\n1,0,3,3\n1,1,4,4\n"),
                     {},
                     input_error("{IN}/bad\\.txt:1: (rows|cols) '.*' is not a whole number .*")});
  }
  return cases;
}

std::vector<HostileCase> square_cases() {
  std::vector<HostileCase> cases;
  // --square: a usage error (exit 2) before any file is read.
  const std::vector<std::pair<const char*, const char*>> values = {
      {"Zero", "0"}, {"MinusZero", "-0"}, {"Negative", "-25"}, {"TinyNegative", "-1e-300"},
      {"NaN", "nan"}, {"Inf", "inf"}, {"1e300", "1e300"}, {"AboveTheLimit", "1e13"},
      {"Underflow", "1e-400"}, {"Empty", ""}, {"WithUnit", "25mm"}};
  // Not here: "0x19" and " 25" are accepted (strtod reads hex and leading white space),
  // unlike the corner files' numbers (docs/formats.md: no hex); reported, not encoded.
  for (const auto& [name, value] : values) {
    const std::string label = std::string("Square_") + name;
    cases.push_back({label,
                     [](const std::string& root) {
                       const std::string dir = views_dir(root);
                       copy_data(dir);
                       return dir;
                     },
                     {"--square", value},
                     Expected{2, {"--square: .*"}, 0, 0}});
  }
  return cases;
}

std::vector<HostileCase> header_and_corner_cases() {
  std::vector<HostileCase> cases;
  const std::string four = "0,0,1,1\n0,1,2,2\n1,0,3,3\n1,1,4,4\n";
  struct Header {
    const char* label;
    const char* text;
    const char* message;
  };
  const std::vector<Header> headers = {
      {"ZeroRows", "0,9", "rows and cols must be positive, got rows 0, cols 9"},
      {"NegativeRows", "-6,9", "rows and cols must be positive, got rows -6, cols 9"},
      {"ZeroCols", "6,0", "rows and cols must be positive, got rows 6, cols 0"},
      {"Int64MinRows", "-9223372036854775808,9",
       "rows and cols must be positive, got rows -9223372036854775808, cols 9"},
      {"Int64MinCols", "6,-9223372036854775808",
       "rows and cols must be positive, got rows 6, cols -9223372036854775808"},
      {"RowsOverflow", "99999999999999999999,9", "rows '99999999999999999999' is not a whole number .*"},
      {"RowsAboveLimit", "100001,9", "rows 100001, cols 9 exceed the limit of 100000"},
  };
  for (const Header& h : headers) {
    cases.push_back({std::string("Header_") + h.label,
                     good_views_plus("bad.txt", std::string(h.text) + "\n" + four), {},
                     input_error("{IN}/bad\\.txt:1: " + std::string(h.message))});
  }
  // The largest header allowed, with a few corners: parsed (sparse bookkeeping), then a
  // corner outside it.
  cases.push_back({"Header_LargestGridThenCornerOutside",
                   good_views_plus("bad.txt", "100000,100000\n" + four + "100000,0,5,5\n"), {},
                   input_error("{IN}/bad\\.txt:6: corner \\(row 100000, col 0\\) is outside the "
                               "100000 x 100000 grid of the header on line 1 .*")});

  struct Corner {
    const char* label;
    std::string line6;
    int line;
    const char* message;
  };
  const std::vector<Corner> corners = {
      {"DuplicateOfLine2", "0,0,120,120", 6, "corner \\(row 0, col 0\\) repeats line 2"},
      {"DuplicateWithPlusSigns", "+1,+1,120,120", 6, "corner \\(row 1, col 1\\) repeats line 5"},
      {"DuplicateWithLeadingZeros", "001,000,120,120", 6, "corner \\(row 1, col 0\\) repeats line 4"},
      {"RowEqualToRows", "6,0,120,120", 6, "corner \\(row 6, col 0\\) is outside the 6 x 9 grid .*"},
      {"ColEqualToCols", "0,9,120,120", 6, "corner \\(row 0, col 9\\) is outside the 6 x 9 grid .*"},
      {"Int64MaxRow", "9223372036854775807,0,1,1", 6,
       "corner \\(row 9223372036854775807, col 0\\) is outside .*"},
      {"Int64MinCol", "0,-9223372036854775808,1,1", 6,
       "corner \\(row 0, col -9223372036854775808\\) is outside .*"},
      {"RowOverflow", "99999999999999999999,0,1,1", 6, "row '99999999999999999999' is not a whole number"},
  };
  for (const Corner& c : corners) {
    cases.push_back({std::string("Corner_") + c.label, good_views_plus("bad.txt", grid_with_line6(c.line6)),
                     {},
                     input_error("{IN}/bad\\.txt:" + std::to_string(c.line) + ": " + c.message)});
  }
  // A duplicate at the end of a full 6 x 9 view, far from the first.
  cases.push_back({"Corner_DuplicateAtTheEndOfAFullView",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     std::string text = testing::read_text(kData + "/left01.txt");
                     text += "0,0,1,1\n";
                     write_text(dir + "/left01.txt", text);
                     return dir;
                   },
                   {},
                   input_error("{IN}/left01\\.txt:56: corner \\(row 0, col 0\\) repeats line 2")});
  return cases;
}

std::vector<HostileCase> too_few_points_cases() {
  std::vector<HostileCase> cases;
  // Every view has 3 points: one error line per file (exit 3), as for any bad file.
  auto three_point_views = [](const std::string& root) {
    const std::string dir = views_dir(root);
    for (const View& v : scene(5, false, 0.2).views) {
      View three = v;
      three.board_points.resize(3);
      three.image_points.resize(3);
      write_text(dir + "/" + v.name + ".txt", testing::grid_text(three, 6, 9));
    }
    return dir;
  };
  Expected every_file;
  every_file.exit_code = 3;
  for (int i = 0; i < 5; ++i) {
    every_file.errors.push_back("{IN}/view" + std::to_string(i) +
                                "\\.txt:4: only 3 points; a view needs at least 4");
  }
  cases.push_back({"FewerThanFourPointsInEveryView", three_point_views, {}, every_file});
  cases.push_back({"FewerThanFourPointsInEveryViewSkippingBadViews", three_point_views,
                   {"--skip-bad-views"},
                   Expected{4, {"calibration failed \\(too few views\\): 0 usable views of 0; .*"}, 0, 5}});
  cases.push_back({"HeaderOnly", good_views_plus("bad.txt", "6,9\n"), {},
                   input_error("{IN}/bad\\.txt:1: only 0 points; a view needs at least 4")});
  cases.push_back({"HeaderOnlyInEveryViewSkippingBadViews",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     for (int i = 0; i < 3; ++i) write_text(dir + "/" + std::to_string(i) + ".txt", "6,9\n");
                     return dir;
                   },
                   {"--skip-bad-views"},
                   Expected{4, {"calibration failed \\(too few views\\): .*"}, 0, 3}});
  return cases;
}

std::vector<HostileCase> degenerate_cases() {
  std::vector<HostileCase> cases;
  cases.push_back({"SingleView", only(scene(1, false, 0.2).views), {},
                   calibration_failure("too few views")});
  cases.push_back({"SingleViewWithSkew", only(scene(1, false, 0.2).views), {"--skew"},
                   calibration_failure("too few views")});
  cases.push_back({"TwoViewsWithSkew", only(scene(2, false, 0.2).views), {"--skew"},
                   calibration_failure("too few views")});
  for (int copies : {2, 20}) {
    cases.push_back({"IdenticalViews_x" + std::to_string(copies),
                     [copies](const std::string& root) {
                       const std::string dir = views_dir(root);
                       for (int i = 0; i < copies; ++i) {
                         fs::copy_file(kData + "/left01.txt", dir + "/copy" + std::to_string(i) + ".txt");
                       }
                       return dir;
                     },
                     {},
                     calibration_failure("degenerate views")});
  }
  cases.push_back({"IdenticalViewsInBothFormats",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     const View v = scene(1, false, 0.0).views[0];
                     write_text(dir + "/grid.txt", testing::grid_text(v, 6, 9));
                     write_text(dir + "/points.txt", testing::point_text(v));
                     return dir;
                   },
                   {},
                   calibration_failure("degenerate views")});
  cases.push_back({"ParallelViewsNoNoise", only(scene(8, true, 0.0).views), {},
                   calibration_failure("degenerate views")});
  cases.push_back({"ParallelViewsWithSkew", only(scene(8, true, 0.1).views), {"--skew"},
                   calibration_failure("degenerate views")});
  cases.push_back({"FrontoParallelViewsRotatedAboutTheAxis", only(fronto_parallel_views(6), true), {},
                   calibration_failure("degenerate views")});
  cases.push_back({"CollinearBoardPointsInEveryView", only(board_points_on_a_row(6)), {},
                   calibration_failure("collinear points")});
  cases.push_back({"CollinearImagePointsInEveryView", only(image_points_on_a_line(6)), {},
                   calibration_failure("collinear points")});
  cases.push_back({"AllImagePointsEqualInEveryView",
                   [](const std::string& root) {
                     std::vector<View> views = scene(4, false, 0.0).views;
                     for (View& v : views) {
                       for (auto& p : v.image_points) p = Eigen::Vector2d(320, 240);
                     }
                     const std::string dir = views_dir(root);
                     write_views(dir, views);
                     return dir;
                   },
                   {},
                   calibration_failure("collinear points")});
  cases.push_back({"AllBoardPointsEqualInEveryView",
                   [](const std::string& root) {
                     std::vector<View> views = scene(4, false, 0.2).views;
                     for (View& v : views) {
                       for (auto& p : v.board_points) p = Eigen::Vector2d(1, 1);
                     }
                     const std::string dir = views_dir(root);
                     write_point_views(dir, views);
                     return dir;
                   },
                   {},
                   calibration_failure("collinear points")});
  return cases;
}

std::vector<HostileCase> long_line_cases() {
  std::vector<HostileCase> cases;
  const std::string message = "line is 100000 characters long, more than the limit of 4096";
  struct Long {
    const char* label;
    std::string text;
    int line;
  };
  const std::string big(100000, '1');
  const std::vector<Long> longs = {
      {"Digits", "6,9\n0,0,1,1\n" + big + "\n", 3},
      {"Spaces", "6,9\n0,0,1,1\n" + std::string(100000, ' ') + "\n", 3},
      {"Comment", "# " + std::string(99998, 'x') + "\n6,9\n", 1},
      {"Commas", "6,9\n" + std::string(100000, ',') + "\n", 2},
      {"NoFinalNewline", "6,9\n0,0,1,1\n" + big, 3},
      {"CrLf", "6,9\r\n" + std::string(99999, '2') + "\r\n", 2},
  };
  for (const Long& l : longs) {
    cases.push_back({"LongLine_" + std::string(l.label), good_views_plus("long.txt", l.text), {},
                     input_error("{IN}/long\\.txt:" + std::to_string(l.line) + ": " + message)});
  }
  return cases;
}

// Files of 100 MB and around the 64 MiB limit, made sparse (no disk, no time).
std::function<std::string(const std::string&)> good_views_plus_sparse(const std::string& name,
                                                                       std::uintmax_t bytes) {
  return [name, bytes](const std::string& root) {
    const std::string dir = views_dir(root);
    copy_data(dir);
    write_text(dir + "/" + name, "6,9\n");
    fs::resize_file(dir + "/" + name, bytes);
    return dir;
  };
}

std::vector<HostileCase> big_file_cases() {
  std::vector<HostileCase> cases;
  const std::uintmax_t limit = 64u << 20;
  cases.push_back({"File100MB", good_views_plus_sparse("big.txt", 100u << 20), {},
                   input_error("{IN}/big\\.txt:0: file is 104857600 bytes, larger than the limit of "
                               "67108864 bytes")});
  cases.push_back({"FileOneByteOverTheLimit", good_views_plus_sparse("big.txt", limit + 1), {},
                   input_error("{IN}/big\\.txt:0: file is 67108865 bytes, larger than the limit of "
                               "67108864 bytes")});
  // At the limit the file is read: 64 MiB, one line of NUL bytes after the header.
  cases.push_back({"FileAtTheLimitIsReadAndRefusedByLine", good_views_plus_sparse("big.txt", limit),
                   {},
                   input_error("{IN}/big\\.txt:2: line is 67108860 characters long, more than "
                               "the limit of 4096")});
  // 64 MiB of empty lines: 67 million lines to scan, then "no data lines".
  cases.push_back({"FileAtTheLimitOfEmptyLines",
                   [limit](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     write_text(dir + "/big.txt", std::string(limit, '\n'));
                     return dir;
                   },
                   {},
                   input_error("{IN}/big\\.txt:67108864: no data lines, only comments")});
  return cases;
}

std::vector<HostileCase> unreadable_cases() {
  std::vector<HostileCase> cases;
  cases.push_back({"CornersIsARegularFile",
                   [](const std::string& root) {
                     write_text(root + "/file.txt", testing::read_text(kData + "/left01.txt"));
                     return root + "/file.txt";
                   },
                   {},
                   input_error("{IN}:0: not a directory")});
  cases.push_back({"CornersDoesNotExist", [](const std::string& root) { return root + "/missing"; },
                   {},
                   input_error("{IN}:0: cannot read directory: No such file or directory")});
  cases.push_back({"CornersUnderARegularFile",
                   [](const std::string& root) {
                     write_text(root + "/file", "x");
                     return root + "/file/views";
                   },
                   {},
                   input_error("{IN}:0: cannot read directory: .+")});
  cases.push_back({"CornersIsADanglingSymlink",
                   [](const std::string& root) {
                     fs::create_directory_symlink(root + "/nowhere", root + "/link");
                     return root + "/link";
                   },
                   {},
                   input_error("{IN}:0: cannot read directory: No such file or directory")});
  cases.push_back({"DanglingSymlinkCornerFile",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     fs::create_symlink(root + "/nowhere.txt", dir + "/link.txt");
                     return dir;
                   },
                   {},
                   input_error("{IN}/link\\.txt:0: cannot open: No such file or directory")});
  cases.push_back({"SymlinkLoopCornerFiles",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     copy_data(dir);
                     fs::create_symlink("b.txt", dir + "/a.txt");
                     fs::create_symlink("a.txt", dir + "/b.txt");
                     return dir;
                   },
                   {},
                   Expected{3,
                            {"{IN}/a\\.txt:0: cannot open: Too many levels of symbolic links",
                             "{IN}/b\\.txt:0: cannot open: Too many levels of symbolic links"},
                            0,
                            0}});
  // Entries that would block or never end if read: ignored with a note (then the
  // directory has no corner file).
  cases.push_back({"FifoAndDevicesNamedAsCornerFiles",
                   [](const std::string& root) {
                     const std::string dir = views_dir(root);
                     EXPECT_EQ(::mkfifo((dir + "/fifo.txt").c_str(), 0644), 0);
                     fs::create_symlink("/dev/zero", dir + "/zero.txt");
                     fs::create_symlink("/dev/urandom", dir + "/random.csv");
                     return dir;
                   },
                   {},
                   Expected{3, {"{IN}:0: no \\.txt or \\.csv corner files in the directory"}, 3, 0}});
  return cases;
}

std::vector<HostileCase> all_cases() {
  std::vector<HostileCase> all;
  for (auto part : {empty_and_junk_cases(), number_cases(), square_cases(),
                    header_and_corner_cases(), too_few_points_cases(), degenerate_cases(),
                    long_line_cases(), big_file_cases(), unreadable_cases()}) {
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

class HostileInput : public ::testing::TestWithParam<HostileCase> {};

TEST_P(HostileInput, EndsWithTheDocumentedExitCodeOneErrorLineAndNoOutput) {
  const HostileCase& c = GetParam();
  TempDir tmp;
  const std::string root = tmp.subdir("in");
  const std::string out_dir = tmp.subdir("out");
  const std::string in = c.make(root);
  std::vector<std::string> args = {"--corners", in, "--output", out_dir + "/camera.json"};
  args.insert(args.end(), c.args.begin(), c.args.end());
  const TimedRun run = run_app(tmp, args);
  expect_clean_failure(run, c.expected, in, out_dir);
}

INSTANTIATE_TEST_SUITE_P(IssueFive, HostileInput, ::testing::ValuesIn(all_cases()),
                         [](const auto& info) { return info.param.label; });

// ---- a directory (or file) that cannot be read -------------------------------------------
//
// Root reads anything, so as root the child runs as nobody (setpriv); without setpriv,
// as root, the case is skipped.
std::vector<std::string> unprivileged_prefix() {
  if (::geteuid() != 0) return {};
  return {kSetpriv, "--reuid=65534", "--regid=65534", "--clear-groups"};
}

bool can_drop_privileges() {
  if (::geteuid() != 0) return true;
  if (!fs::exists(kSetpriv)) return false;
  return std::system((kSetpriv + " --reuid=65534 --regid=65534 --clear-groups /bin/true").c_str()) == 0;
}

TEST(HostileInputPermissions, UnreadableDirectoryFileAndParentExitThree) {
  if (!can_drop_privileges()) {
    GTEST_SKIP() << "running as root without a working setpriv: root reads a mode-000 "
                    "directory, so this case cannot be made";
  }
  TempDir tmp;
  const std::string out_dir = tmp.subdir("out");
  fs::permissions(out_dir, fs::perms::all);  // Writable by nobody: a success would show.
  fs::permissions(tmp.path(), fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                  fs::perms::others_read | fs::perms::others_exec);
  const std::string root = tmp.subdir("in");

  const std::string locked = root + "/locked";
  fs::create_directories(locked);
  copy_data(locked);
  fs::permissions(locked, fs::perms::none);
  TimedRun run = run_app(tmp, {"--corners", locked, "--output", out_dir + "/camera.json"},
                         unprivileged_prefix());
  expect_clean_failure(run, input_error("{IN}:0: cannot read directory: Permission denied"), locked,
                       out_dir);

  // A directory below an unreadable (untraversable) one.
  fs::create_directories(root + "/closed/views");
  copy_data(root + "/closed/views");
  fs::permissions(root + "/closed", fs::perms::none);
  run = run_app(tmp, {"--corners", root + "/closed/views", "--output", out_dir + "/camera.json"},
                unprivileged_prefix());
  expect_clean_failure(run, input_error("{IN}:0: cannot read directory: Permission denied"),
                       root + "/closed/views", out_dir);

  // One unreadable corner file among good ones.
  const std::string dir = root + "/views";
  fs::create_directories(dir);
  copy_data(dir);
  fs::permissions(dir + "/left05.txt", fs::perms::none);
  run = run_app(tmp, {"--corners", dir, "--output", out_dir + "/camera.json"}, unprivileged_prefix());
  expect_clean_failure(run, input_error("{IN}/left05\\.txt:0: cannot open: Permission denied"), dir,
                       out_dir);

  // Restore, so that TempDir can remove everything.
  fs::permissions(locked, fs::perms::owner_all);
  fs::permissions(root + "/closed", fs::perms::owner_all);
}

// A failed write leaves no temporary file either: the output path is a directory.
TEST(HostileInputOutput, OutputPathThatIsADirectoryLeavesNoTemporaryFile) {
  TempDir tmp;
  const std::string out_dir = tmp.subdir("out");
  const std::string target = out_dir + "/camera.json";
  fs::create_directories(target + "/inside");
  const TimedRun run = run_app(tmp, {"--corners", kData, "--output", target, "--threads", "1", "--quiet"});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err.rfind("calib_app: error: " + target + ":0: cannot write: ", 0), 0u) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(out_dir)) left.push_back(entry.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"camera.json"});
  EXPECT_TRUE(fs::exists(target + "/inside"));
  EXPECT_LT(run.seconds, kTimeLimitSeconds);
}

// Was a bug (app): Ceres' glog messages ("Terminating: Residual and Jacobian evaluation
// failed.") reached calib_app's stderr before its own error line, with --initial-guess and
// corners that do not fit the guess (NOISE: 6 x 9 grid files of random pixels).
TEST(HostileInputGlog, InitialGuessWithJunkCornersPrintsOnlyCalibAppLines) {
  TempDir tmp;
  const std::string guess = tmp.file("left.json");
  ASSERT_EQ(run_app(tmp, {"--corners", kData, "--output", guess, "--quiet"}).exit_code, 0);
  const std::string dir = tmp.subdir("noise");
  std::vector<View> views = scene(6, false, 0.0).views;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 640);
  for (View& v : views) {
    for (auto& p : v.image_points) p = Eigen::Vector2d(u(rng), u(rng) * 0.75);
  }
  write_views(dir, views);
  const std::string out_dir = tmp.subdir("out");
  const TimedRun run = run_app(tmp, {"--corners", dir, "--initial-guess", guess, "--fix-focal",
                                     "--output", out_dir + "/camera.json"});
  expect_clean_failure(run, calibration_failure("no convergence"), dir, out_dir);
}

// ---- valid but extreme input: success with finite numbers, or a clean failure --------------

// A run that may succeed: if it does, the result file has no NaN or inf; if not, it fails
// cleanly with exit 4.
void expect_finite_success_or_clean_failure(const TempDir& tmp, const std::string& in,
                                            const std::vector<std::string>& extra) {
  const std::string out_dir = tmp.subdir("out");
  std::vector<std::string> args = {"--corners", in, "--output", out_dir + "/camera.json", "--threads", "1"};
  args.insert(args.end(), extra.begin(), extra.end());
  const TimedRun run = run_app(tmp, args);
  if (run.exit_code == 0) {
    EXPECT_LT(run.seconds, kTimeLimitSeconds);
    const std::string json = testing::read_text(out_dir + "/camera.json");
    EXPECT_FALSE(has_non_finite_text(json)) << json;
    EXPECT_FALSE(has_non_finite_text(run.out)) << run.out;
    fs::remove(out_dir + "/camera.json");
  } else {
    expect_clean_failure(run, Expected{4, {"calibration failed \\(.*\\): .*"}, 0, -1}, in, out_dir);
  }
}

TEST(HostileInputExtremes, TinyAndHugeSquareSizes) {
  for (const char* square : {"1e-300", "1e-12", "1e12"}) {
    SCOPED_TRACE(square);
    TempDir tmp;
    expect_finite_success_or_clean_failure(tmp, kData, {"--square", square});
  }
}

TEST(HostileInputExtremes, PixelsNearTheNumberLimit) {
  // The data set moved by 1e11 px (the parser's limit is 1e12), and scaled by 1e9.
  for (const double offset : {1e11, 0.0}) {
    const double scale = offset == 0.0 ? 1e9 : 1.0;
    SCOPED_TRACE(offset);
    TempDir tmp;
    const std::string dir = tmp.subdir("views");
    const CornerDirResult data = read_corner_dir(kData);
    ASSERT_TRUE(data.ok());
    for (const View& v : data.views) {
      View moved = v;
      for (auto& p : moved.image_points) p = p * scale + Eigen::Vector2d(offset, offset);
      write_text(dir + "/" + v.name, testing::grid_text(moved, 6, 9));
    }
    expect_finite_success_or_clean_failure(tmp, dir, {});
  }
}

// ---- library level: calibrate() never returns NaN --------------------------------------------

bool word_free_of_non_finite(const std::string& text) { return !has_non_finite_text(text); }

// Every number of the result is finite, whatever the status (calibrate.h).
void expect_all_finite(const CalibrationResult& r, std::size_t num_views) {
  SCOPED_TRACE(std::string(status_name(r.status)) + ": " + r.message);
  EXPECT_FALSE(r.message.empty());
  EXPECT_TRUE(word_free_of_non_finite(r.message)) << r.message;
  EXPECT_TRUE(r.camera.params().allFinite()) << r.camera.params().transpose();
  EXPECT_TRUE(r.std_dev.allFinite()) << r.std_dev.transpose();
  EXPECT_TRUE(r.covariance.allFinite());
  EXPECT_TRUE(std::isfinite(r.rms_px)) << r.rms_px;
  EXPECT_TRUE(std::isfinite(r.robust_sigma_px));
  EXPECT_TRUE(std::isfinite(r.initial_rms_px));
  EXPECT_TRUE(std::isfinite(r.seconds));
  for (const StageReport& s : r.stages) EXPECT_TRUE(std::isfinite(s.rms_px)) << s.name;
  EXPECT_EQ(r.views.size(), num_views);
  for (const ViewResult& v : r.views) {
    EXPECT_TRUE(std::isfinite(v.rms_px)) << v.name;
    EXPECT_TRUE(v.T_cam_board.quaternion().coeffs().allFinite()) << v.name;
    EXPECT_TRUE(v.T_cam_board.translation().allFinite()) << v.name;
    EXPECT_TRUE(v.T_cam_board.rvec().allFinite()) << v.name;
    for (const auto& residual : v.residuals) EXPECT_TRUE(residual.allFinite()) << v.name;
    EXPECT_TRUE(word_free_of_non_finite(v.problem)) << v.problem;
  }
  for (const std::string& w : r.warnings) EXPECT_TRUE(word_free_of_non_finite(w)) << w;
  if (r.ok()) {
    EXPECT_GE(r.rms_px, 0.0);
    EXPECT_GT(r.camera.intrinsics().fx, 0.0);
    EXPECT_GT(r.camera.intrinsics().fy, 0.0);
  }
}

// The option sets calib_app's flags lead to, each tried on each hostile view set.
std::vector<std::pair<std::string, CalibrationOptions>> option_sets() {
  std::vector<std::pair<std::string, CalibrationOptions>> sets;
  CalibrationOptions base;
  base.num_threads = 1;
  sets.push_back({"default", base});
  CalibrationOptions o = base;
  o.estimate_skew = true;
  sets.push_back({"skew", o});
  o = base;
  o.estimate_k1 = o.estimate_k2 = o.estimate_k3 = o.estimate_p1 = o.estimate_p2 = false;
  sets.push_back({"no distortion", o});
  o = base;
  o.fix_principal_point = true;
  o.fix_aspect_ratio = true;
  o.image_width = 1280;
  o.image_height = 960;
  sets.push_back({"fixed centre and aspect", o});
  o = base;
  o.reject_outliers = false;
  sets.push_back({"keep outliers", o});
  o = base;
  o.initial_guess = testing::default_synthetic_camera();
  o.fix_focal_length = true;
  sets.push_back({"guess, fixed focal", o});
  return sets;
}

struct ViewSet {
  std::string label;
  std::function<std::vector<View>()> make;
};

std::vector<View> identical(int copies) {
  const View v = scene(1, false, 0.3).views[0];
  return std::vector<View>(copies, v);
}

std::vector<ViewSet> hostile_view_sets() {
  return {
      {"no views", [] { return std::vector<View>{}; }},
      {"single view", [] { return scene(1, false, 0.2).views; }},
      {"identical views x2", [] { return identical(2); }},
      {"identical views x20", [] { return identical(20); }},
      {"parallel views", [] { return scene(8, true, 0.0).views; }},
      {"parallel noisy views", [] { return scene(8, true, 0.3).views; }},
      {"fronto-parallel rotated views", [] { return fronto_parallel_views(6); }},
      {"collinear board points", [] { return board_points_on_a_row(6); }},
      {"collinear image points", [] { return image_points_on_a_line(6); }},
      {"all image points equal",
       [] {
         std::vector<View> views = scene(4, false, 0.0).views;
         for (View& v : views) {
           for (auto& p : v.image_points) p = Eigen::Vector2d(320, 240);
         }
         return views;
       }},
      {"all board points equal",
       [] {
         std::vector<View> views = scene(4, false, 0.2).views;
         for (View& v : views) {
           for (auto& p : v.board_points) p = Eigen::Vector2d(1, 1);
         }
         return views;
       }},
      {"three points per view",
       [] {
         std::vector<View> views = scene(5, false, 0.2).views;
         for (View& v : views) {
           v.board_points.resize(3);
           v.image_points.resize(3);
         }
         return views;
       }},
      {"four points per view (a 2 x 2 square)",
       [] {
         std::vector<View> views = scene(10, false, 0.2).views;
         for (View& v : views) {
           View four;
           four.name = v.name;
           for (std::size_t k = 0; k < v.board_points.size(); ++k) {
             if (v.board_points[k].x() <= 1 && v.board_points[k].y() <= 1) {
               four.board_points.push_back(v.board_points[k]);
               four.image_points.push_back(v.image_points[k]);
             }
           }
           v = four;
         }
         return views;
       }},
      {"empty views", [] { return std::vector<View>(3); }},
      {"pixels moved by 1e11",
       [] {
         std::vector<View> views = scene(6, false, 0.2).views;
         for (View& v : views) {
           for (auto& p : v.image_points) p += Eigen::Vector2d(1e11, -1e11);
         }
         return views;
       }},
      {"board scaled by 1e-300",
       [] {
         std::vector<View> views = scene(6, false, 0.2).views;
         for (View& v : views) {
           for (auto& p : v.board_points) p *= 1e-300;
         }
         return views;
       }},
      {"board scaled by 1e24 (1e12 points, --square 1e12)",
       [] {
         std::vector<View> views = scene(6, false, 0.2).views;
         for (View& v : views) {
           for (auto& p : v.board_points) p *= 1e24;
         }
         return views;
       }},
      {"pure noise pixels",
       [] {
         std::vector<View> views = scene(6, false, 0.0).views;
         std::mt19937 rng(5);
         std::uniform_real_distribution<double> u(0, 1280);
         for (View& v : views) {
           for (auto& p : v.image_points) p = Eigen::Vector2d(u(rng), u(rng));
         }
         return views;
       }},
      {"mirrored views (board seen from behind)",
       [] {
         std::vector<View> views = scene(6, false, 0.2).views;
         for (View& v : views) {
           for (auto& p : v.board_points) p.x() = -p.x();
         }
         return views;
       }},
  };
}

// The case that once gave infinities (an initial guess the corners do not fit); it has
// its own test below as well.
bool guess_against_noise(const std::string& set, const std::string& options) {
  return set == "pure noise pixels" && options == "guess, fixed focal";
}

TEST(HostileInputLibrary, CalibrateReturnsFiniteNumbersForEveryHostileViewSet) {
  for (const ViewSet& set : hostile_view_sets()) {
    const std::vector<View> views = set.make();
    for (const auto& [name, options] : option_sets()) {
      SCOPED_TRACE(set.label + ", " + name);
      const CalibrationResult r = calibrate(views, options);
      expect_all_finite(r, views.size());
    }
  }
}

// Was a bug (core): with an initial guess and corners that do not fit it (pure noise),
// board points start behind the camera and the result held +inf RMS values. Now
// calibrate() stops before the refinement with a message, and every number is finite.
TEST(HostileInputLibrary, InitialGuessWithPureNoiseGivesFiniteNumbers) {
  for (const ViewSet& set : hostile_view_sets()) {
    if (set.label != "pure noise pixels") continue;
    const std::vector<View> views = set.make();
    for (const auto& [name, options] : option_sets()) {
      if (!guess_against_noise(set.label, name)) continue;
      const CalibrationResult r = calibrate(views, options);
      expect_all_finite(r, views.size());
    }
  }
}

// The degenerate sets calib_app must refuse are refused by the library as well, with the
// status the app's message names.
TEST(HostileInputLibrary, DegenerateSetsFailWithTheirStatus) {
  const std::vector<std::pair<std::string, Status>> expected = {
      {"no views", Status::kTooFewViews},
      {"single view", Status::kTooFewViews},
      {"identical views x2", Status::kDegenerateViews},
      {"identical views x20", Status::kDegenerateViews},
      {"parallel views", Status::kDegenerateViews},
      {"parallel noisy views", Status::kDegenerateViews},
      {"fronto-parallel rotated views", Status::kDegenerateViews},
      {"collinear board points", Status::kCollinearPoints},
      {"collinear image points", Status::kCollinearPoints},
      {"all image points equal", Status::kCollinearPoints},
      {"all board points equal", Status::kCollinearPoints},
      {"three points per view", Status::kTooFewPoints},
      {"empty views", Status::kTooFewPoints},
  };
  CalibrationOptions options;
  options.num_threads = 1;
  for (const ViewSet& set : hostile_view_sets()) {
    const auto it = std::find_if(expected.begin(), expected.end(),
                                 [&](const auto& e) { return e.first == set.label; });
    if (it == expected.end()) continue;
    SCOPED_TRACE(set.label);
    const CalibrationResult r = calibrate(set.make(), options);
    EXPECT_EQ(r.status, it->second) << status_name(r.status) << ": " << r.message;
  }
}

// What the parser refuses never reaches calib_app's calibrate(), but the library's
// callers can pass it directly: invalid input, finite numbers.
TEST(HostileInputLibrary, NonFiniteAndMismatchedViewsAreInvalidInput) {
  const std::vector<View> good = scene(4, false, 0.2).views;
  const double nan = std::nan("");
  const double inf = HUGE_VAL;
  std::vector<std::vector<View>> sets;
  for (const double bad : {nan, inf, -inf}) {
    std::vector<View> views = good;
    views[2].image_points[7].x() = bad;
    sets.push_back(views);
    views = good;
    views[1].board_points[3].y() = bad;
    sets.push_back(views);
  }
  std::vector<View> mismatched = good;
  mismatched[0].image_points.pop_back();
  sets.push_back(mismatched);
  for (const auto& views : sets) {
    for (const auto& [name, options] : option_sets()) {
      SCOPED_TRACE(name);
      const CalibrationResult r = calibrate(views, options);
      EXPECT_EQ(r.status, Status::kInvalidInput) << r.message;
      expect_all_finite(r, views.size());
    }
  }
}

// The same hostile files calib_app refuses with exit 4, read by the library's parser,
// give finite results (the path from file to result, without the app).
TEST(HostileInputLibrary, ParsedDegenerateFilesGiveFiniteResults) {
  for (const HostileCase& c : degenerate_cases()) {
    SCOPED_TRACE(c.label);
    TempDir tmp;
    const std::string in = c.make(tmp.subdir("in"));
    const CornerDirResult dir = read_corner_dir(in);
    ASSERT_TRUE(dir.ok()) << dir.errors.front().to_string();
    for (const auto& [name, options] : option_sets()) {
      SCOPED_TRACE(name);
      const CalibrationResult r = calibrate(dir.views, options);
      expect_all_finite(r, dir.views.size());
    }
  }
}

}  // namespace
}  // namespace camcalib
