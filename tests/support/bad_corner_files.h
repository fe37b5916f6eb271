// Malformed corner files, one per error of docs/formats.md ("What is an error"), with
// the line the error must name: shared by corner_io_test and calib_app_test.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace camcalib::testing {

// One malformed file per error of the formats document, with the line it must name.
struct BadFile {
  const char* label;
  std::string text;
  int line;
  const char* message;  // A substring of the message.
};

// Names the case in test output (instead of gtest's byte dump of the struct).
inline void PrintTo(const BadFile& bad, std::ostream* os) { *os << bad.label; }

inline std::vector<BadFile> bad_corner_files() {
  const std::string four = "0,0,1,1\n0,1,2,2\n1,0,3,3\n1,1,4,4\n";
  return {
      {"GridLineWithThreeFields", "2,2\n0,0,1,1\n0,1,2\n", 3, "expected 4 fields"},
      {"GridLineWithFiveFields", "2,2\n0,0,1,1,9\n", 2, "expected 4 fields"},
      {"PointLineWithTwoFields", "0 0 1 1\n1 0\n", 2, "expected 4 fields"},
      {"FirstLineWithThreeFields", "# c\n1 2 3\n", 2, "first data line has 3 fields"},
      {"NotANumber", "2,2\n0,0,1,1\n0,1,abc,2\n", 3, "'abc' is not a number"},
      {"NumberWithJunkAfterIt", "0 0 1 1\n1 0 2.5x 2\n", 2, "'2.5x' is not a number"},
      {"NaN", "0 0 1 1\n1 0 nan 2\n", 2, "not a finite number"},
      {"Infinity", "0 0 1 1\n1 0 2 -inf\n", 2, "not a finite number"},
      {"HugeMagnitude", "0 0 1 1\n1 0 1e300 2\n", 2, "larger in magnitude"},
      {"OutOfDoubleRange", "0 0 1 1\n1e400 0 2 2\n", 2, "out of the range"},
      {"HexNumber", "0 0 1 1\n0x10 0 2 2\n", 2, "not a number"},
      {"RowOutsideGrid", "2,2\n0,0,1,1\n2,0,2,2\n", 3, "outside the 2 x 2 grid"},
      {"NegativeCol", "2,2\n0,-1,1,1\n", 2, "outside"},
      {"RepeatedCorner", "2,2\n0,0,1,1\n0,1,2,2\n0,0,3,3\n1,1,4,4\n", 4, "repeats line 2"},
      {"RowNotWhole", "2,2\n0.5,0,1,1\n", 2, "not a whole number"},
      {"ZeroRows", "0,9\n" + four, 1, "must be positive"},
      {"NegativeCols", "6,-9\n" + four, 1, "must be positive"},
      {"RowsNotANumber", "six,9\n" + four, 1, "not a whole number"},
      {"HugeGrid", "1000000,1000000\n" + four, 1, "exceed the limit"},
      {"FewerThanFourPoints", "2,2\n0,0,1,1\n0,1,2,2\n1,0,3,3\n# end\n", 5, "only 3 points"},
      {"PointFileWithOnePoint", "0 0 1 1\n", 1, "only 1 point;"},
      {"EmptyFile", "", 0, "empty file"},
      {"OnlyComments", "# nothing\n\n# here\n", 3, "no data lines"},
      {"TwoCommasInARow", "2,,2\n", 1, "empty field"},
      {"LeadingComma", ",0 0 1 1\n", 1, "empty field"},
      {"TrailingComma", "0 0 1 1,\n", 1, "empty field"},
      {"LineTooLong", "0 0 1 1\n" + std::string(100000, '1') + "\n", 2, "characters long"},
      {"BinaryJunk", std::string("0 0 1 1\n\x01\x02\xff\x00 1 2 3\n", 19), 2, "\\x01\\x02\\xff\\x00"},
  };
}

}  // namespace camcalib::testing
