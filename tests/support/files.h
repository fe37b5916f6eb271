// Helpers without GoogleTest, shared by the tests and the benchmark programs: whole-file
// reading and writing, corner-file text from views, and running a program with its
// output captured.
#pragma once

#include <pty.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"

extern char** environ;

namespace camcalib::testing {

/// Writes `text` to `path`; throws std::runtime_error if it cannot (a test reports an
/// exception as a failure).
inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.good()) throw std::runtime_error("cannot write " + path);
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Shortest decimal that reads back to the same double.
inline std::string exact(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

/// A view whose board points are (col * square, row * square) on a `cols`-wide grid,
/// as grid-format text ("rows,cols" then "row,col,u,v").
inline std::string grid_text(const View& view, int rows, int cols, double square = 1.0) {
  std::string text = std::to_string(rows) + "," + std::to_string(cols) + "\n";
  for (std::size_t i = 0; i < view.image_points.size(); ++i) {
    const long col = std::lround(view.board_points[i].x() / square);
    const long row = std::lround(view.board_points[i].y() / square);
    text += std::to_string(row) + "," + std::to_string(col) + "," +
            exact(view.image_points[i].x()) + "," + exact(view.image_points[i].y()) + "\n";
  }
  return text;
}

/// The same view in the point format ("X Y u v", board units divided by `square`).
inline std::string point_text(const View& view, double square = 1.0) {
  std::string text = "# X Y u v\n";
  for (std::size_t i = 0; i < view.image_points.size(); ++i) {
    text += exact(view.board_points[i].x() / square) + " " +
            exact(view.board_points[i].y() / square) + " " + exact(view.image_points[i].x()) +
            " " + exact(view.image_points[i].y()) + "\n";
  }
  return text;
}

/// Exit code and captured output of a program run.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// program, args...: the argument vector of a spawned program.
inline std::vector<std::string> argv_of(const std::string& program,
                                        const std::vector<std::string>& args) {
  std::vector<std::string> argv = {program};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

/// Runs `program` with `args` (no shell), stdout and stderr captured through files in
/// `scratch_dir`.
inline RunResult run_program(const std::string& program, const std::vector<std::string>& args,
                             const std::string& scratch_dir) {
  const std::string out_path = scratch_dir + "/.stdout";
  const std::string err_path = scratch_dir + "/.stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<std::string> argv_strings = argv_of(program, args);
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  RunResult result;
  pid_t pid = 0;
  if (posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ) == 0) {
    int status = 0;
    if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) {
      result.exit_code = WEXITSTATUS(status);
    } else {
      result.exit_code = -2;  // Killed by a signal: a crash.
    }
  }
  posix_spawn_file_actions_destroy(&actions);
  result.out = read_text(out_path);
  result.err = read_text(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return result;
}

/// Runs `program` with `args` (no shell) with its stderr on a pseudo-terminal, as when a
/// user runs it in a terminal; stdout is captured through a file in `scratch_dir`.
/// `err` is what the terminal received (the terminal turns "\n" into "\r\n").
/// `exit_code` is kNoTerminal when the system has no pseudo-terminal to give.
constexpr int kNoTerminal = -3;
inline RunResult run_program_on_terminal(const std::string& program,
                                         const std::vector<std::string>& args,
                                         const std::string& scratch_dir) {
  RunResult result;
  int master = -1, slave = -1;
  if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) {
    result.exit_code = kNoTerminal;
    return result;
  }
  const std::string out_path = scratch_dir + "/.stdout";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, slave, 2);
  posix_spawn_file_actions_addclose(&actions, master);
  std::vector<std::string> argv_strings = argv_of(program, args);
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const bool spawned =
      posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  ::close(slave);  // The child holds the only slave end: reads end (EIO) when it exits.
  if (spawned) {
    char buffer[4096];
    while (true) {
      const ssize_t n = ::read(master, buffer, sizeof buffer);
      if (n > 0) {
        result.err.append(buffer, static_cast<std::size_t>(n));
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        break;
      }
    }
    int status = 0;
    if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) {
      result.exit_code = WEXITSTATUS(status);
    } else {
      result.exit_code = -2;
    }
  }
  ::close(master);
  result.out = read_text(out_path);
  std::filesystem::remove(out_path);
  return result;
}

}  // namespace camcalib::testing
