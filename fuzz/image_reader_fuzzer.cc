// libFuzzer target for the image reader (src/io/image_read.h): header parsing, the
// truncation checks and the libjpeg / libpng decoders behind them, on arbitrary bytes.
// The pixel limit is 4 megapixels so that a header declaring a huge image is refused, as
// calib_app refuses one over --max-pixels, rather than decoded.
#include <cstddef>
#include <cstdint>

#include <opencv2/imgcodecs.hpp>

#include "image_codecs.h"
#include "image_read.h"

// OpenCV's codecs (dlopen of about 115 libraries) are loaded once here, not inside the
// first input's time limit.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  camcalib::detail::image_codecs_available();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  camcalib::detail::ImageReadLimits limits;
  limits.max_pixels = 4'000'000;
  const camcalib::detail::ImageReadResult r = camcalib::detail::decode_image_bytes(
      data, size, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION, limits);
  if (r.ok() && (r.image.empty() || r.image.type() != CV_8UC1)) __builtin_trap();
  return 0;
}
