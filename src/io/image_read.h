// Reading image files that may be hostile: what calib_app does with --images.
//
// cv::imread opens the path itself (it blocks forever on a FIFO), decodes before any
// size check of ours (a 20000 x 20000 PNG of a few kilobytes takes 45 s and gigabytes),
// and returns an empty Mat for every kind of failure. read_image_file() instead:
//   1. opens the path without blocking (O_NONBLOCK: a FIFO opens at once) and refuses,
//      by fstat(), anything but a non-empty regular file (directories, FIFOs, sockets,
//      devices); open()'s own errors (permission, a symlink loop, a dangling link)
//      become messages;
//   2. reads the file into memory, refusing one larger than max_file_bytes first;
//   3. tells the format by its content, not its name, and reads the image size from the
//      header itself (PNG IHDR, JPEG SOFn, BMP, TIFF IFD 0, PNM, WebP VP8/VP8L/VP8X;
//      JPEG 2000 is left to OpenCV's own limit), refusing images over max_pixels
//      before anything is decoded;
//   4. refuses files that end early (a JPEG without its end-of-image marker after the
//      scan, a PNG without its IEND chunk), which the decoders would return with the
//      missing part filled in grey;
//   5. decodes with cv::imdecode and checks the size against the header's.
// Every failure is a message that names no file (the caller adds it) and starts in
// lower case: "the file is empty", "is a directory", ...
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace camcalib::detail {

/// The size an image file's header declares, and its format ("PNG", "JPEG", ...).
struct ImageHeader {
  std::string format;
  int width = 0;
  int height = 0;
};

/// Parses the header of an encoded image (the first bytes of the file, or all of them).
/// nullopt and `*error` when the content is no image camcalib knows, or the header is
/// damaged. For JPEG 2000 the size is left 0 (unknown).
std::optional<ImageHeader> read_image_header(const unsigned char* data, std::size_t size,
                                             std::string* error);

struct ImageReadLimits {
  /// Images of more pixels are refused from their header (issue 12: 100 megapixels).
  std::uint64_t max_pixels = 100'000'000;
  /// Files larger than this are refused before they are read.
  std::uint64_t max_file_bytes = std::uint64_t{2} << 30;
};

struct ImageReadResult {
  cv::Mat image;                ///< Empty when `error` is set.
  std::optional<std::string> error;
  int width = 0;                ///< From the header (or the decoded image), when known.
  int height = 0;
  bool ok() const { return !error.has_value(); }
};

/// Reads and decodes `path` with cv::imdecode `flags`, with the checks of the file
/// comment. Never throws, never blocks on a FIFO.
ImageReadResult read_image_file(const std::string& path, int flags,
                                const ImageReadLimits& limits = {});

}  // namespace camcalib::detail
