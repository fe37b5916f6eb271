// Corner files: one file per view of a planar target, a directory per camera.
//
// The formats are specified in docs/formats.md; in short, a file is either
//
//   grid format                        point format
//   6,9            <- rows,cols        # X Y u v
//   0,0,475.3,263.1  <- row,col,u,v    0 0 475.3 263.1
//   0,1,...                            1 0 ...
//
// recognised from its first data line (2 fields: grid, 4 fields: points). Empty lines and
// everything from a '#' to the end of a line are ignored; fields are separated by commas
// and/or white space. The grid corner (row, col) is the board point
// (col * square, row * square); a point-format (X, Y) is (X * square, Y * square).
//
// The parser treats its input as hostile (a later issue fuzzes it): no exceptions, no
// unbounded allocation, every number checked. Limits (CornerReadLimits) keep a 100 MB
// file or a 100,000-character line from being taken for data.
//
//   camcalib::CornerDirResult dir = camcalib::read_corner_dir("data/left", 25.0);
//   for (const auto& e : dir.errors) std::cerr << e.to_string() << "\n";
//   if (dir.ok()) calibrate(dir.views, options);
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"
#include "camcalib/io/io_error.h"

namespace camcalib {

/// Bounds on what the corner parser accepts; beyond them a file is an error, not data.
struct CornerReadLimits {
  /// Largest file; a corner file of a million points is about 30 MB.
  std::uint64_t max_file_bytes = 64u << 20;
  /// Longest line, without its newline; a data line is at most a few dozen characters.
  std::size_t max_line_length = 4096;
  /// Largest |value| of any number (pixels, board units, before `square`); beyond it a
  /// number is a mistake (a unit slip, 1e300 from junk), not a position.
  double max_abs_value = 1e12;
  /// Largest `rows` or `cols` of a grid header.
  int max_grid_dimension = 100000;
  /// The size of the image the corners were found in, 0 x 0 when unknown. When given, a
  /// corner outside the image is an error on its line: every corner must satisfy
  /// -0.5 <= u <= image_width - 0.5 and -0.5 <= v <= image_height - 0.5 (the pixels'
  /// area in OpenCV's convention, where (0, 0) is the centre of the top-left pixel).
  int image_width = 0;
  int image_height = 0;
};

enum class CornerFormat { kGrid, kPoints };

/// The outcome of reading one corner file.
struct CornerFileResult {
  View view;  ///< name = the file name without directory; points scaled by `square`.
  CornerFormat format = CornerFormat::kGrid;
  int rows = 0;  ///< Grid format: the header's rows and cols; 0 for the point format.
  int cols = 0;
  std::optional<IoError> error;  ///< Set when the file is not a valid view.

  bool ok() const { return !error.has_value(); }
};

/// Reads one corner file. `square` (> 0, finite) scales the board points. A file with
/// fewer than 4 points is an error (reported on the last line of the file).
CornerFileResult read_corner_file(const std::string& path, double square = 1.0,
                                  const CornerReadLimits& limits = {});

/// Parses the contents of a corner file already in memory (`file_name` is used in the
/// view name and in errors). read_corner_file() reads the file and calls this.
CornerFileResult parse_corner_text(const std::string& file_name, const std::string& text,
                                   double square = 1.0, const CornerReadLimits& limits = {});

struct CornerDirOptions {
  CornerReadLimits limits;
  /// When true, a file that is not a valid view becomes a warning and is skipped (the
  /// formats document's "unless the user asks to skip bad views"); otherwise it is an
  /// error and the directory yields no views.
  bool skip_bad_views = false;
};

/// The views of a directory, in natural order of their file names.
struct CornerDirResult {
  std::vector<View> views;          ///< Empty when there are errors.
  std::vector<std::string> files;   ///< The path of each view, parallel to `views`.
  /// The grid header (rows, cols) of every view's file: the board's inner corners per
  /// column and per row. 0 when a view is in the point format, the headers differ, or
  /// there are no views.
  int rows = 0;
  int cols = 0;
  std::vector<IoError> errors;      ///< One per bad file (its first problem), in order.
  std::vector<IoError> warnings;    ///< Bad files skipped under `skip_bad_views`.
  /// The first grid file whose header differs from the first file's (the views are kept:
  /// their board points follow each file's rows and columns; the grid size is unknown).
  std::optional<IoError> grid_mismatch;
  /// Entries that are not corner files and were ignored ("notes.md: not a .txt or .csv
  /// file"), for the user to see that they were not read.
  std::vector<std::string> notes;

  bool ok() const { return errors.empty(); }
};

/// Reads every `.txt` / `.csv` entry of `dir` (not recursively) in natural order
/// ("2.txt" before "10.txt"). A directory that cannot be read or holds no corner file is
/// an error with line 0.
CornerDirResult read_corner_dir(const std::string& dir, double square = 1.0,
                                const CornerDirOptions& options = {});

/// True when `a` comes before `b` in natural order: runs of digits compare as numbers
/// ("img2" < "img10"), everything else byte by byte; a strict weak ordering that is total
/// on distinct strings ("01" and "1" are ordered by their text).
bool natural_less(const std::string& a, const std::string& b);

/// One detected chessboard corner for write_grid_corner_file().
struct GridCorner {
  int row = 0;  ///< Inner-corner row, 0 <= row < rows.
  int col = 0;  ///< Inner-corner column, 0 <= col < cols.
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< (u, v), OpenCV pixel convention.
};

/// Writes a grid-format corner file (header "rows,cols", then "row,col,u,v" lines with
/// the shortest decimal that reads back to the same double). The file is replaced
/// atomically: on failure nothing is left at `path`. Checks what read_corner_file()
/// would reject (ranges, duplicates, non-finite pixels) and refuses to write it.
IoStatus write_grid_corner_file(const std::string& path, int rows, int cols,
                                const std::vector<GridCorner>& corners);

/// Writes a point-format corner file ("# X Y u v" then one "X Y u v" line per point, each
/// number the shortest decimal that reads back to the same double), atomically. Refuses
/// non-finite or absurd numbers and mismatched sizes.
IoStatus write_point_corner_file(const std::string& path, const View& view);

}  // namespace camcalib
