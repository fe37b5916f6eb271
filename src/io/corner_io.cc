// Corner file parser (docs/formats.md, "Corner files"). Hostile input is expected: the
// text is scanned once with string_views (no per-number streams, no per-line
// allocation), numbers go through std::from_chars with every outcome checked, and all
// sizes are bounded by CornerReadLimits.
#include "camcalib/io/corner_io.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <unordered_map>

#include "file_util.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;

constexpr int kMinPointsPerView = 4;
// A data line has at most 4 fields; we count a few more only to say how many there were.
constexpr int kMaxFieldsKept = 8;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The fields of one line. `error` is set for a malformed separator sequence.
struct Fields {
  std::array<std::string_view, kMaxFieldsKept> field;
  int count = 0;  // May exceed kMaxFieldsKept; only the first ones are stored.
  const char* error = nullptr;
};

// Splits a line (comment already removed) at commas and/or white space. A comma may have
// white space around it; two commas in a row, or one at either end, leave a field empty,
// which is an error rather than a silent zero.
Fields split_fields(std::string_view line) {
  Fields out;
  std::size_t i = 0;
  const std::size_t n = line.size();
  auto skip_space = [&] {
    while (i < n && is_space(line[i])) ++i;
  };
  skip_space();
  if (i == n) return out;  // Blank line.
  while (true) {
    if (line[i] == ',') {
      out.error = "empty field (a comma with nothing before it)";
      return out;
    }
    const std::size_t start = i;
    while (i < n && !is_space(line[i]) && line[i] != ',') ++i;
    if (out.count < kMaxFieldsKept) out.field[out.count] = line.substr(start, i - start);
    ++out.count;
    skip_space();
    if (i == n) return out;
    if (line[i] == ',') {
      ++i;
      skip_space();
      if (i == n) {
        out.error = "empty field (a comma at the end of the line)";
        return out;
      }
    }
  }
}

// What a field holds, as an error message or nothing.
struct NumberCheck {
  double value = 0.0;
  std::string error;  // Empty when the field is a usable number.
};

NumberCheck parse_real(std::string_view text, const CornerReadLimits& limits) {
  NumberCheck out;
  const char* first = text.data();
  const char* last = first + text.size();
  // from_chars rejects a leading '+', which hand-written files do contain.
  if (first != last && *first == '+') ++first;
  const auto [end, ec] = std::from_chars(first, last, out.value);
  const bool good = ec == std::errc() && end == last && std::isfinite(out.value) &&
                    std::fabs(out.value) <= limits.max_abs_value;
  if (good) return out;  // The common case: no message to build.
  const std::string shown = "'" + detail::printable(text) + "'";
  if (ec == std::errc::invalid_argument || end != last) {
    out.error = shown + " is not a number";
  } else if (ec == std::errc::result_out_of_range) {
    out.error = shown + " is out of the range of a double";
  } else if (!std::isfinite(out.value)) {
    out.error = shown + " is not a finite number";
  } else if (std::fabs(out.value) > limits.max_abs_value) {
    out.error = shown + " is larger in magnitude than the limit of " +
                detail::format_double(limits.max_abs_value);
  }
  return out;
}

// A whole number for rows, cols, row or col; `what` names it in the message.
bool parse_count(std::string_view text, const char* what, long long* value, std::string* error) {
  const char* first = text.data();
  const char* last = first + text.size();
  if (first != last && *first == '+') ++first;
  const auto [end, ec] = std::from_chars(first, last, *value);
  if (ec != std::errc() || end != last) {
    *error = std::string(what) + " '" + detail::printable(text) + "' is not a whole number";
    return false;
  }
  return true;
}

std::string plural(long long n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

// Remembers on which line each (row, col) was given, to report repeats. A flat table for
// real boards; a hash map when a (possibly hostile) header announces a huge grid, so that
// "100000,100000" does not allocate 40 GB.
class SeenCorners {
 public:
  SeenCorners(long long rows, long long cols) : cols_(cols) {
    const long long cells = rows * cols;
    if (cells <= kFlatLimit) flat_.assign(static_cast<std::size_t>(cells), 0);
  }
  // Returns the line the corner was first given on, or 0 if new (and records `line`).
  int insert(long long row, long long col, int line) {
    const long long key = row * cols_ + col;
    if (!flat_.empty()) {
      int& slot = flat_[static_cast<std::size_t>(key)];
      if (slot != 0) return slot;
      slot = line;
      return 0;
    }
    const auto [it, inserted] = sparse_.emplace(key, line);
    return inserted ? 0 : it->second;
  }

 private:
  static constexpr long long kFlatLimit = 1 << 16;
  long long cols_;
  std::vector<int> flat_;
  std::unordered_map<long long, int> sparse_;
};

}  // namespace

CornerFileResult parse_corner_text(const std::string& file_name, const std::string& text,
                                   double square, const CornerReadLimits& limits) {
  CornerFileResult result;
  result.view.name = fs::path(file_name).filename().string();
  auto fail = [&](int line, std::string message) {
    result.error = IoError{file_name, line, std::move(message)};
    result.view.board_points.clear();
    result.view.image_points.clear();
    return result;
  };
  if (!(square > 0.0) || !std::isfinite(square) || square > limits.max_abs_value) {
    return fail(0, "square size " + detail::format_double(square) +
                       " must be positive and finite");
  }

  bool have_format = false;
  long long rows = 0, cols = 0;
  int header_line = 0;
  std::optional<SeenCorners> seen;

  // One allocation for a typical view instead of a doubling series; capped so that a
  // file of empty lines cannot make it reserve gigabytes.
  const std::size_t expected_points =
      std::min<std::size_t>(std::count(text.begin(), text.end(), '\n') + 1, 1 << 16);
  result.view.board_points.reserve(expected_points);
  result.view.image_points.reserve(expected_points);

  int line_number = 0;
  std::size_t pos = 0;
  const std::size_t size = text.size();
  // A UTF-8 byte order mark, which Windows editors put at the start of text files.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) pos = 3;
  while (pos < size) {
    // A run of empty lines (a file of nothing but newlines is 64 MiB of them at most)
    // costs one comparison per line.
    while (pos < size && text[pos] == '\n') {
      ++pos;
      ++line_number;
    }
    if (pos == size) break;
    const char* begin = text.data() + pos;
    const void* newline = std::memchr(begin, '\n', size - pos);
    const std::size_t length =
        newline ? static_cast<std::size_t>(static_cast<const char*>(newline) - begin) : size - pos;
    pos += length + 1;
    ++line_number;
    std::string_view line(begin, length);
    if (line.size() > limits.max_line_length) {
      return fail(line_number, "line is " + std::to_string(line.size()) +
                                   " characters long, more than the limit of " +
                                   std::to_string(limits.max_line_length));
    }
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    const Fields f = split_fields(line);
    if (f.error) return fail(line_number, f.error);
    if (f.count == 0) continue;

    if (!have_format) {
      have_format = true;
      if (f.count == 2) {
        result.format = CornerFormat::kGrid;
        std::string error;
        if (!parse_count(f.field[0], "rows", &rows, &error) ||
            !parse_count(f.field[1], "cols", &cols, &error)) {
          return fail(line_number, error + " (the grid header is 'rows,cols')");
        }
        if (rows <= 0 || cols <= 0) {
          return fail(line_number, "rows and cols must be positive, got rows " +
                                       std::to_string(rows) + ", cols " + std::to_string(cols));
        }
        if (rows > limits.max_grid_dimension || cols > limits.max_grid_dimension) {
          return fail(line_number, "rows " + std::to_string(rows) + ", cols " +
                                       std::to_string(cols) + " exceed the limit of " +
                                       std::to_string(limits.max_grid_dimension));
        }
        result.rows = static_cast<int>(rows);
        result.cols = static_cast<int>(cols);
        header_line = line_number;
        seen.emplace(rows, cols);
        continue;
      }
      if (f.count == 4) {
        result.format = CornerFormat::kPoints;
      } else {
        return fail(line_number, "the first data line has " + plural(f.count, "field") +
                                     "; expected 2 (a grid header 'rows,cols') or 4 (a point "
                                     "'X Y u v')");
      }
    }

    if (f.count != 4) {
      return fail(line_number,
                  std::string("expected 4 fields (") +
                      (result.format == CornerFormat::kGrid ? "row,col,u,v" : "X Y u v") +
                      "), got " + std::to_string(f.count));
    }

    Eigen::Vector2d board;
    if (result.format == CornerFormat::kGrid) {
      long long row = 0, col = 0;
      std::string error;
      if (!parse_count(f.field[0], "row", &row, &error) ||
          !parse_count(f.field[1], "col", &col, &error)) {
        return fail(line_number, error);
      }
      if (row < 0 || row >= rows || col < 0 || col >= cols) {
        return fail(line_number, "corner (row " + std::to_string(row) + ", col " +
                                     std::to_string(col) + ") is outside the " +
                                     std::to_string(rows) + " x " + std::to_string(cols) +
                                     " grid of the header on line " +
                                     std::to_string(header_line) +
                                     " (0 <= row < rows, 0 <= col < cols)");
      }
      if (const int first = seen->insert(row, col, line_number); first != 0) {
        return fail(line_number, "corner (row " + std::to_string(row) + ", col " +
                                     std::to_string(col) + ") repeats line " +
                                     std::to_string(first));
      }
      board = Eigen::Vector2d(static_cast<double>(col) * square,
                              static_cast<double>(row) * square);
    } else {
      const NumberCheck X = parse_real(f.field[0], limits);
      if (!X.error.empty()) return fail(line_number, "X: " + X.error);
      const NumberCheck Y = parse_real(f.field[1], limits);
      if (!Y.error.empty()) return fail(line_number, "Y: " + Y.error);
      board = Eigen::Vector2d(X.value * square, Y.value * square);
    }
    const NumberCheck u = parse_real(f.field[2], limits);
    if (!u.error.empty()) return fail(line_number, "u: " + u.error);
    const NumberCheck v = parse_real(f.field[3], limits);
    if (!v.error.empty()) return fail(line_number, "v: " + v.error);
    if (limits.image_width > 0 && limits.image_height > 0) {
      const double u_max = limits.image_width - 0.5, v_max = limits.image_height - 0.5;
      if (!(u.value >= -0.5 && u.value <= u_max && v.value >= -0.5 && v.value <= v_max)) {
        return fail(line_number,
                    "corner (u, v) = (" + detail::format_double(u.value) + ", " +
                        detail::format_double(v.value) + ") is outside the image of " +
                        std::to_string(limits.image_width) + " x " +
                        std::to_string(limits.image_height) + " pixels (-0.5 <= u <= " +
                        detail::format_double(u_max) + ", -0.5 <= v <= " +
                        detail::format_double(v_max) +
                        "): is the image size right (width x height)?");
      }
    }
    result.view.board_points.push_back(board);
    result.view.image_points.emplace_back(u.value, v.value);
  }

  // Problems of the file as a whole are found at its end: report its last line.
  if (!have_format) {
    return fail(line_number, line_number == 0 ? "empty file" : "no data lines, only comments");
  }
  const int num_points = static_cast<int>(result.view.image_points.size());
  if (num_points < kMinPointsPerView) {
    return fail(line_number, "only " + plural(num_points, "point") + "; a view needs at least " +
                                 std::to_string(kMinPointsPerView));
  }
  return result;
}

CornerFileResult read_corner_file(const std::string& path, double square,
                                  const CornerReadLimits& limits) {
  std::string text;
  if (IoStatus status = detail::read_file_bounded(path, limits.max_file_bytes, &text);
      !status.ok()) {
    CornerFileResult result;
    result.view.name = fs::path(path).filename().string();
    result.error = std::move(status.error);
    return result;
  }
  return parse_corner_text(path, text, square, limits);
}

bool natural_less(const std::string& a, const std::string& b) {
  auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (is_digit(a[i]) && is_digit(b[j])) {
      // Compare the digit runs as numbers of any length: skip leading zeros, then the
      // longer run is larger, then the first differing digit decides.
      std::size_t ia = i, jb = j;
      while (ia < a.size() && a[ia] == '0') ++ia;
      while (jb < b.size() && b[jb] == '0') ++jb;
      std::size_t ea = ia, eb = jb;
      while (ea < a.size() && is_digit(a[ea])) ++ea;
      while (eb < b.size() && is_digit(b[eb])) ++eb;
      if (ea - ia != eb - jb) return ea - ia < eb - jb;
      const int cmp = a.compare(ia, ea - ia, b, jb, eb - jb);
      if (cmp != 0) return cmp < 0;
      i = ea;
      j = eb;
      continue;
    }
    if (a[i] != b[j]) {
      return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
    }
    ++i;
    ++j;
  }
  if (i != a.size() || j != b.size()) return a.size() - i < b.size() - j;
  return a < b;  // Equal as numbers ("01" vs "1"): the text decides, so the order is total.
}

namespace {

bool is_corner_file_name(const std::string& name) {
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::strlen(suffix);
    return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
  };
  return ends_with(".txt") || ends_with(".csv");
}

}  // namespace

CornerDirResult read_corner_dir(const std::string& dir, double square,
                                const CornerDirOptions& options) {
  CornerDirResult result;
  std::error_code ec;
  const fs::file_status dir_status = fs::status(dir, ec);
  if (ec || !fs::exists(dir_status)) {
    result.errors.push_back({dir, 0, "cannot read directory: " +
                                         (ec ? ec.message() : std::string("it does not exist"))});
    return result;
  }
  if (!fs::is_directory(dir_status)) {
    result.errors.push_back({dir, 0, "not a directory"});
    return result;
  }

  std::vector<std::string> names;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    result.errors.push_back({dir, 0, "cannot read directory: " + ec.message()});
    return result;
  }
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    if (!is_corner_file_name(name)) {
      result.notes.push_back(name + ": not a .txt or .csv file, ignored");
      continue;
    }
    // status() follows symbolic links; a dangling link is read and reported as an error
    // (the user meant it as a view), while directories, FIFOs (reading one would block),
    // sockets and devices are not views at all.
    std::error_code status_ec;
    const fs::file_status status = it->status(status_ec);
    if (!status_ec && fs::exists(status) && !fs::is_regular_file(status)) {
      result.notes.push_back(name + ": not a regular file, ignored");
      continue;
    }
    names.push_back(name);
  }
  if (ec) {
    result.errors.push_back({dir, 0, "cannot list directory: " + ec.message()});
    return result;
  }
  std::sort(names.begin(), names.end(), natural_less);
  std::sort(result.notes.begin(), result.notes.end(), natural_less);
  if (names.empty()) {
    result.errors.push_back({dir, 0,
                             "no .txt or .csv corner files in the directory" +
                                 detail::subdirectories_hint(dir, is_corner_file_name)});
    return result;
  }

  result.views.reserve(names.size());
  result.files.reserve(names.size());
  bool same_grid = true;  // Every view read so far has the grid header of the first.
  for (const std::string& name : names) {
    const std::string path = (fs::path(dir) / name).string();
    CornerFileResult file = read_corner_file(path, square, options.limits);
    if (!file.ok()) {
      (options.skip_bad_views ? result.warnings : result.errors).push_back(*file.error);
      continue;
    }
    if (result.views.empty()) {
      result.rows = file.rows;
      result.cols = file.cols;
    }
    const bool grid = file.format == CornerFormat::kGrid;
    if (grid && result.rows > 0 && (file.rows != result.rows || file.cols != result.cols) &&
        !result.grid_mismatch) {
      result.grid_mismatch = IoError{
          path, 1, "its grid header says " + std::to_string(file.rows) + "," + std::to_string(file.cols) +
                       " (rows,cols) but " + fs::path(result.files.front()).filename().string() +
                       "'s says " + std::to_string(result.rows) + "," + std::to_string(result.cols) +
                       ": the files are of different boards, or a header is wrong"};
    }
    same_grid = same_grid && grid && file.rows == result.rows && file.cols == result.cols;
    result.views.push_back(std::move(file.view));
    result.files.push_back(path);
  }
  if (!same_grid || !result.errors.empty()) {
    result.rows = 0;
    result.cols = 0;
  }
  if (!result.errors.empty()) {
    result.views.clear();
    result.files.clear();
  }
  return result;
}

IoStatus write_grid_corner_file(const std::string& path, int rows, int cols,
                                const std::vector<GridCorner>& corners) {
  const CornerReadLimits limits;
  if (rows <= 0 || cols <= 0 || rows > limits.max_grid_dimension ||
      cols > limits.max_grid_dimension) {
    return IoStatus::failure(path, 0, "rows and cols must be in 1.." +
                                          std::to_string(limits.max_grid_dimension) + ", got " +
                                          std::to_string(rows) + " x " + std::to_string(cols));
  }
  SeenCorners seen(rows, cols);
  std::string text;
  text.reserve(32 + corners.size() * 40);
  text += std::to_string(rows) + "," + std::to_string(cols) + "\n";
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const GridCorner& c = corners[i];
    const std::string which = "corner " + std::to_string(i) + " (row " + std::to_string(c.row) +
                              ", col " + std::to_string(c.col) + ")";
    if (c.row < 0 || c.row >= rows || c.col < 0 || c.col >= cols) {
      return IoStatus::failure(path, 0, which + " is outside the grid");
    }
    if (seen.insert(c.row, c.col, static_cast<int>(i) + 1) != 0) {
      return IoStatus::failure(path, 0, which + " is given twice");
    }
    if (!c.pixel.allFinite() || c.pixel.cwiseAbs().maxCoeff() > limits.max_abs_value) {
      return IoStatus::failure(path, 0, which + " has a non-finite or absurd pixel");
    }
    text += std::to_string(c.row);
    text += ',';
    text += std::to_string(c.col);
    text += ',';
    text += detail::format_double(c.pixel.x());
    text += ',';
    text += detail::format_double(c.pixel.y());
    text += '\n';
  }
  return detail::write_file_atomically(path, text);
}

IoStatus write_point_corner_file(const std::string& path, const View& view) {
  const CornerReadLimits limits;
  if (view.board_points.size() != view.image_points.size()) {
    return IoStatus::failure(path, 0, "the view has " + std::to_string(view.board_points.size()) +
                                          " board points but " +
                                          std::to_string(view.image_points.size()) + " pixels");
  }
  std::string text = "# X Y u v\n";
  for (std::size_t i = 0; i < view.board_points.size(); ++i) {
    const Eigen::Vector2d& X = view.board_points[i];
    const Eigen::Vector2d& u = view.image_points[i];
    if (!X.allFinite() || !u.allFinite() || X.cwiseAbs().maxCoeff() > limits.max_abs_value ||
        u.cwiseAbs().maxCoeff() > limits.max_abs_value) {
      return IoStatus::failure(path, 0, "point " + std::to_string(i) + " is not finite or absurd");
    }
    text += detail::format_double(X.x()) + ' ' + detail::format_double(X.y()) + ' ' +
            detail::format_double(u.x()) + ' ' + detail::format_double(u.y()) + '\n';
  }
  return detail::write_file_atomically(path, text);
}

}  // namespace camcalib
