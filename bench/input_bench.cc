// input_bench: the input-handling speed targets, measured (bench/README.md). Not a test.
//
//   1. Issue 5: every hostile input of tests/support/hostile_cases.h ends "within a
//      second". Each case's input is written once to a scratch directory, then calib_app
//      runs on it --repeat times; the table gives the best and the worst wall time of the
//      whole process (start, parse, fail, exit) and whether the exit code is the one the
//      test suite expects.
//   2. Issue 6: the parser reads 10,000 corner files without becoming the bottleneck:
//      read_corner_dir() on 10,000 grid files of a 6 x 9 board, wall and CPU time.
//
// Exit code: 0, or 1 if a case's exit code is not the expected one (then the hostile
// test fails too), or if the parser refuses the 10,000 files. Times are reported, never
// judged: the 1 s target is read off the table.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "camcalib/io/corner_io.h"
#include "support/files.h"
#include "support/hostile_cases.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using camcalib::testing::hostile::HostileCase;

struct Options {
  int repeat = 5;
  bool hostile = true;
  bool parser = true;
  int parser_files = 10000;
  std::string filter;  // Only the hostile cases whose label contains it.
};

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// A scratch directory under the system's temporary directory, removed at the end.
class Scratch {
 public:
  explicit Scratch(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("camcalib_input_bench_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string path() const { return path_.string(); }
  std::string sub(const std::string& name) const {
    fs::create_directories(path_ / name);
    return (path_ / name).string();
  }

 private:
  fs::path path_;
};

struct CaseTiming {
  std::string label;
  double best = 0.0;
  double worst = 0.0;
  int exit_code = -1;
  int expected_exit_code = -1;
};

// Runs every hostile case; returns false if an exit code differs from the expected one.
bool bench_hostile(const Options& options) {
  std::vector<CaseTiming> timings;
  bool all_as_expected = true;
  for (const HostileCase& c : camcalib::testing::hostile::all_cases()) {
    if (!options.filter.empty() && c.label.find(options.filter) == std::string::npos) continue;
    std::fprintf(stderr, "  %s\n", c.label.c_str());
    Scratch scratch("hostile");
    CaseTiming t;
    t.label = c.label;
    t.expected_exit_code = c.expected.exit_code;
    std::string in;
    try {
      in = c.make(scratch.sub("in"));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "input_bench: error: cannot make case %s: %s\n", c.label.c_str(),
                   e.what());
      all_as_expected = false;
      continue;
    }
    const std::string out_dir = scratch.sub("out");
    std::vector<std::string> args = {"--corners", in, "--output", out_dir + "/camera.json"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    t.best = 1e300;
    for (int run = 0; run < options.repeat; ++run) {
      const Clock::time_point start = Clock::now();
      const camcalib::testing::RunResult r =
          camcalib::testing::run_program(camcalib::testing::hostile::kApp, args, scratch.path());
      const double s = seconds_since(start);
      t.best = std::min(t.best, s);
      t.worst = std::max(t.worst, s);
      t.exit_code = r.exit_code;
      if (r.exit_code != c.expected.exit_code) all_as_expected = false;
    }
    timings.push_back(t);
  }

  std::printf("## Hostile input: calib_app wall time per case (best / worst of %d)\n\n",
              options.repeat);
  std::printf("| case | exit | expected | best | worst |\n|:---|---:|---:|---:|---:|\n");
  for (const CaseTiming& t : timings) {
    std::printf("| %s | %d | %d | %.3f s | %.3f s |\n", t.label.c_str(), t.exit_code,
                t.expected_exit_code, t.best, t.worst);
  }
  if (!timings.empty()) {
    const auto slowest = std::max_element(
        timings.begin(), timings.end(),
        [](const CaseTiming& a, const CaseTiming& b) { return a.worst < b.worst; });
    const auto over = std::count_if(timings.begin(), timings.end(),
                                    [](const CaseTiming& t) { return t.worst >= 1.0; });
    std::printf("\n%zu cases; slowest (worst run): %s, %.3f s; cases with a run of 1 s or "
                "more: %td\n\n",
                timings.size(), slowest->label.c_str(), slowest->worst, over);
  }
  return all_as_expected;
}

// Times read_corner_dir() on `files` grid files of a 6 x 9 board.
bool bench_parser(const Options& options) {
  Scratch scratch("parser");
  const std::string dir = scratch.sub("many");
  std::string text = "6,9\n";
  for (int row = 0; row < 6; ++row) {
    for (int col = 0; col < 9; ++col) {
      text += std::to_string(row) + "," + std::to_string(col) + "," +
              camcalib::testing::exact(100.0 + col * 31.123456789 + row * 0.1) + "," +
              camcalib::testing::exact(50.0 + row * 29.98765432 - col * 0.2) + "\n";
    }
  }
  std::fprintf(stderr, "  writing %d corner files\n", options.parser_files);
  for (int i = 0; i < options.parser_files; ++i) {
    camcalib::testing::write_text(dir + "/view" + std::to_string(i) + ".txt", text);
  }
  double best_wall = 1e300, best_cpu = 1e300;
  std::size_t views = 0;
  for (int run = 0; run < options.repeat; ++run) {
    const double cpu_start = cpu_seconds();
    const Clock::time_point start = Clock::now();
    const camcalib::CornerDirResult r = camcalib::read_corner_dir(dir, 25.0);
    best_wall = std::min(best_wall, seconds_since(start));
    best_cpu = std::min(best_cpu, cpu_seconds() - cpu_start);
    if (!r.ok()) {
      std::fprintf(stderr, "input_bench: error: the parser refused the files: %s\n",
                   r.errors.front().to_string().c_str());
      return false;
    }
    views = r.views.size();
  }
  std::printf("## Parser: read_corner_dir() on %d grid files of 6 x 9 corners (best of %d)\n\n",
              options.parser_files, options.repeat);
  std::printf("| files | points | wall | CPU | per file |\n|---:|---:|---:|---:|---:|\n");
  std::printf("| %zu | %zu | %.3f s | %.3f s | %.1f us |\n\n", views, views * 54, best_wall,
              best_cpu, 1e6 * best_wall / static_cast<double>(std::max<std::size_t>(views, 1)));
  return true;
}

int usage(const char* message) {
  std::fprintf(stderr,
               "input_bench: %s\n"
               "usage: input_bench [--repeat N] [--only hostile|parser] [--filter TEXT]\n"
               "                   [--files N]\n",
               message);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--help" || arg == "-h") {
      usage("times calib_app on every hostile input and the corner-file parser");
      return 0;
    } else if (arg == "--repeat" && has_value) {
      options.repeat = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--only" && has_value) {
      const std::string which = argv[++i];
      if (which != "hostile" && which != "parser") return usage("--only: hostile or parser");
      options.hostile = which == "hostile";
      options.parser = which == "parser";
    } else if (arg == "--filter" && has_value) {
      options.filter = argv[++i];
    } else if (arg == "--files" && has_value) {
      options.parser_files = std::max(1, std::atoi(argv[++i]));
    } else {
      return usage(("unknown or incomplete option: " + arg).c_str());
    }
  }
  bool ok = true;
  try {
    if (options.hostile) ok = bench_hostile(options) && ok;
    if (options.parser) ok = bench_parser(options) && ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "input_bench: error: %s\n", e.what());
    return 1;
  }
  return ok ? 0 : 1;
}
