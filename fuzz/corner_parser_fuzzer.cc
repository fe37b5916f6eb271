// libFuzzer entry point for the corner-file parser: any bytes in, never a crash, a hang,
// an unbounded allocation, or a "valid" view that breaks the parser's own promises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "camcalib/io/corner_io.h"

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  camcalib::CornerReadLimits limits;
  limits.max_line_length = 4096;
  for (double square : {1.0, 25.0}) {
    const camcalib::CornerFileResult result =
        camcalib::parse_corner_text("fuzz.txt", text, square, limits);
    if (!result.ok()) {
      // An error names the file and a line within the text, in one line of words.
      require(result.error->file == "fuzz.txt");
      require(result.error->line >= 0);
      require(static_cast<size_t>(result.error->line) <= size + 1);
      require(!result.error->message.empty());
      require(result.error->message.find('\n') == std::string::npos);
      continue;
    }
    const camcalib::View& view = result.view;
    require(view.board_points.size() == view.image_points.size());
    require(view.board_points.size() >= 4);
    for (size_t i = 0; i < view.board_points.size(); ++i) {
      require(view.board_points[i].allFinite() && view.image_points[i].allFinite());
      require(std::abs(view.image_points[i].x()) <= limits.max_abs_value);
      require(std::abs(view.image_points[i].y()) <= limits.max_abs_value);
    }
    if (result.format == camcalib::CornerFormat::kGrid) {
      require(result.rows > 0 && result.cols > 0);
      require(view.board_points.size() <=
              static_cast<size_t>(result.rows) * static_cast<size_t>(result.cols));
    }
  }
  return 0;
}
