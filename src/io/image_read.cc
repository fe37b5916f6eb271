// Hostile-proof image reading; see image_read.h.
#include "image_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csetjmp>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <vector>

#include "image_codecs.h"

#include <jpeglib.h>
#include <jerror.h>  // The JWRN_* message codes.
#include <png.h>
#include <opencv2/imgcodecs.hpp>  // The IMREAD_* flags; the functions via image_codecs.h.

namespace camcalib::detail {
namespace {

// libjpeg's error manager, made to record instead of print: the default one writes
// "Corrupt JPEG data: ..." to stderr and carries on with grey blocks; OpenCV's decoder
// keeps that default. A warning that data are missing or corrupt (a damaged or truncated
// scan: bad Huffman code, premature end, resync) fails the decode here; the harmless ones
// (jpeg_warning_is_harmless) are ignored.
struct JpegErrors {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool warned;
};

void jpeg_error_exit(j_common_ptr info) {
  JpegErrors* errors = reinterpret_cast<JpegErrors*>(info->err);
  (*info->err->format_message)(info, errors->message);
  std::longjmp(errors->jump, 1);
}

// Warnings that say nothing about the pixels: bytes between markers that libjpeg skips
// ("N extraneous bytes before marker", common in files from cameras and editors) and an
// unknown JFIF revision. Every other warning (jerror.h's JWRN_*: corrupt data, premature
// end of the data or the file, a marker where data were expected) means missing pixels.
bool jpeg_warning_is_harmless(int code) {
  return code == JWRN_EXTRANEOUS_DATA || code == JWRN_JFIF_MAJOR;
}

void jpeg_emit_message(j_common_ptr info, int level) {
  JpegErrors* errors = reinterpret_cast<JpegErrors*>(info->err);
  // A warning; levels >= 0 are traces.
  if (level < 0 && !errors->warned && !jpeg_warning_is_harmless(info->err->msg_code)) {
    (*info->err->format_message)(info, errors->message);
    errors->warned = true;
  }
}

// Decodes a JPEG to 8-bit grey with libjpeg, into `*image` (allocated here with the
// header's size before the decompression starts). False and `*error` on any error or
// warning. No C++ object with a destructor lives between setjmp and longjmp.
bool decode_jpeg_gray(const unsigned char* data, std::size_t size, cv::Mat* image,
                      std::string* error) {
  jpeg_decompress_struct info;
  JpegErrors errors;
  info.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = jpeg_error_exit;
  errors.manager.emit_message = jpeg_emit_message;
  errors.warned = false;
  errors.message[0] = '\0';
  if (setjmp(errors.jump) != 0) {
    jpeg_destroy_decompress(&info);
    *error = std::string("cannot decode the JPEG image (") + errors.message + ")";
    return false;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, data, static_cast<unsigned long>(size));
  jpeg_read_header(&info, TRUE);
  info.out_color_space = JCS_GRAYSCALE;  // As OpenCV's IMREAD_GRAYSCALE does.
  jpeg_start_decompress(&info);
  image->create(static_cast<int>(info.output_height), static_cast<int>(info.output_width), CV_8UC1);
  while (info.output_scanline < info.output_height && !errors.warned) {
    JSAMPROW row = image->ptr<unsigned char>(static_cast<int>(info.output_scanline));
    jpeg_read_scanlines(&info, &row, 1);
  }
  if (!errors.warned) jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  if (errors.warned) {
    *error = std::string("the JPEG data are damaged (") + errors.message + ")";
    return false;
  }
  return true;
}

std::uint32_t be16(const unsigned char* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
std::uint32_t le16(const unsigned char* p) { return (std::uint32_t{p[1]} << 8) | p[0]; }
std::uint32_t le24(const unsigned char* p) {
  return (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[1]} << 8) | p[0];
}
std::uint32_t le32(const unsigned char* p) {
  return (std::uint32_t{p[3]} << 24) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[1]} << 8) | p[0];
}

bool starts_with(const unsigned char* data, std::size_t size, const char* magic, std::size_t n) {
  return size >= n && std::memcmp(data, magic, n) == 0;
}

std::optional<ImageHeader> fail(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
  return std::nullopt;
}

std::optional<ImageHeader> sized(const char* format, std::uint64_t width, std::uint64_t height,
                                 std::string* error) {
  if (width == 0 || height == 0 || width > 0x7fffffff || height > 0x7fffffff) {
    return fail(error, std::string("the ") + format + " header gives a size of " +
                           std::to_string(width) + " x " + std::to_string(height) +
                           " pixels: the file is damaged");
  }
  return ImageHeader{format, static_cast<int>(width), static_cast<int>(height)};
}

// JPEG: markers from SOI up to the first frame header (SOF0..SOF15 but DHT, JPG, DAC).
// `*scan_start` gets the offset of the first start-of-scan marker when one is found.
std::optional<ImageHeader> jpeg_header(const unsigned char* d, std::size_t n, std::string* error,
                                       std::size_t* scan_start) {
  std::size_t i = 2;
  std::optional<ImageHeader> header;
  while (i + 4 <= n) {
    // Bytes before a marker are skipped, as libjpeg does (its warning "N extraneous bytes
    // before marker", harmless: jpeg_warning_is_harmless).
    while (i < n && d[i] != 0xFF) ++i;
    while (i < n && d[i] == 0xFF) ++i;  // Fill bytes.
    if (i >= n) break;
    const unsigned marker = d[i++];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // No length.
    if (marker == 0xD9) break;  // EOI before any scan.
    if (i + 2 > n) break;
    const std::size_t length = be16(d + i);
    if (length < 2) return fail(error, "the JPEG file is damaged (a segment of length < 2)");
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (i + 7 > n) break;
      header = sized("JPEG", be16(d + i + 5), be16(d + i + 3), error);
      if (!header) return header;
    }
    if (marker == 0xDA) {
      if (!header) return fail(error, "the JPEG file is damaged (a scan before the frame header)");
      *scan_start = i + length;
      return header;
    }
    i += length;
  }
  if (header) return header;  // The caller finds the scan missing.
  return fail(error, "the JPEG file is truncated or damaged (no frame header)");
}

std::optional<ImageHeader> tiff_header(const unsigned char* d, std::size_t n, std::string* error) {
  const bool little = d[0] == 'I';
  const auto u16 = [&](std::size_t at) { return little ? le16(d + at) : be16(d + at); };
  const auto u32 = [&](std::size_t at) { return little ? le32(d + at) : be32(d + at); };
  const std::uint64_t ifd = u32(4);
  if (ifd + 2 > n) return fail(error, "the TIFF file is truncated or damaged (no image directory)");
  const std::uint32_t count = u16(ifd);
  std::uint64_t width = 0, height = 0;
  for (std::uint32_t k = 0; k < count; ++k) {
    const std::uint64_t at = ifd + 2 + 12 * std::uint64_t{k};
    if (at + 12 > n) return fail(error, "the TIFF file is truncated or damaged (a short image directory)");
    const std::uint32_t tag = u16(at);
    const std::uint32_t type = u16(at + 2);
    if (tag != 256 && tag != 257) continue;
    const std::uint64_t value = type == 3 ? u16(at + 8) : type == 4 ? u32(at + 8) : 0;
    (tag == 256 ? width : height) = value;
  }
  return sized("TIFF", width, height, error);
}

// PNM (P1..P6): magic, then width and height as decimal text, with # comments.
std::optional<ImageHeader> pnm_header(const unsigned char* d, std::size_t n, std::string* error) {
  std::size_t i = 2;
  std::uint64_t values[2] = {0, 0};
  for (std::uint64_t& value : values) {
    for (;;) {
      while (i < n && std::strchr(" \t\r\n\v\f", d[i]) != nullptr && d[i] != 0) ++i;
      if (i < n && d[i] == '#') {
        while (i < n && d[i] != '\n') ++i;
        continue;
      }
      break;
    }
    if (i >= n || d[i] < '0' || d[i] > '9') return fail(error, "the PNM header is damaged (no size)");
    while (i < n && d[i] >= '0' && d[i] <= '9' && value < (std::uint64_t{1} << 40)) value = value * 10 + (d[i++] - '0');
  }
  return sized("PNM", values[0], values[1], error);
}

std::optional<ImageHeader> webp_header(const unsigned char* d, std::size_t n, std::string* error) {
  if (n < 30) return fail(error, "the WebP file is truncated");
  if (std::memcmp(d + 12, "VP8 ", 4) == 0) {
    if (d[23] != 0x9d || d[24] != 0x01 || d[25] != 0x2a) return fail(error, "the WebP file is damaged");
    return sized("WebP", le16(d + 26) & 0x3fff, le16(d + 28) & 0x3fff, error);
  }
  if (std::memcmp(d + 12, "VP8L", 4) == 0) {
    if (d[20] != 0x2f) return fail(error, "the WebP file is damaged");
    const std::uint32_t bits = le32(d + 21);
    return sized("WebP", (bits & 0x3fff) + 1, ((bits >> 14) & 0x3fff) + 1, error);
  }
  if (std::memcmp(d + 12, "VP8X", 4) == 0) {
    return sized("WebP", std::uint64_t{le24(d + 24)} + 1, std::uint64_t{le24(d + 27)} + 1, error);
  }
  return fail(error, "the WebP file is damaged (an unknown first chunk)");
}

std::string errno_message(int code) { return std::error_code(code, std::generic_category()).message(); }

std::string megapixels(std::uint64_t pixels) {
  const std::uint64_t tenths = (pixels + 50'000) / 100'000;
  return std::to_string(tenths / 10) + (tenths % 10 != 0 ? "." + std::to_string(tenths % 10) : "");
}

// libpng's errors and warnings, recorded instead of printed ("libpng error: IDAT: CRC
// error" on stderr otherwise; "libpng warning: iCCP: ..." for many good files).
struct PngErrors {
  std::jmp_buf jump;
  char message[200];
};

void png_error_fn(png_structp png, png_const_charp text) {
  PngErrors* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", text != nullptr ? text : "");
  std::longjmp(errors->jump, 1);
}

void png_warning_fn(png_structp, png_const_charp) {}  // Ancillary trouble: decode anyway.

struct PngSource {
  const unsigned char* data;
  std::size_t size;
  std::size_t at;
};

void png_read_fn(png_structp png, png_bytep out, png_size_t n) {
  PngSource* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > source->size - source->at) png_error(png, "the file ends early");
  std::memcpy(out, source->data + source->at, n);
  source->at += n;
}

// Decodes a PNG to 8-bit grey with libpng, with the transformations OpenCV's decoder
// applies for IMREAD_GRAYSCALE (16 bits stripped to the high byte, alpha dropped, palette
// and low bit depths expanded, colour to grey with 0.299 / 0.587 / 0.114), so that the
// pixels are the ones cv::imread gave. False and `*error` on any libpng error.
bool decode_png_gray(const unsigned char* data, std::size_t size, cv::Mat* image,
                     std::string* error) {
  PngErrors errors;
  errors.message[0] = '\0';
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, png_error_fn, png_warning_fn);
  if (png == nullptr) {
    *error = "cannot decode the PNG image (out of memory)";
    return false;
  }
  png_infop info = png_create_info_struct(png);
  PngSource source{data, size, 0};
  std::vector<png_bytep>* rows = new std::vector<png_bytep>();  // Freed on both paths.
  if (info == nullptr || setjmp(errors.jump) != 0) {
    png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
    delete rows;
    image->release();
    *error = std::string("cannot decode the PNG image (") + errors.message + ")";
    return false;
  }
  png_set_read_fn(png, &source, png_read_fn);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  if (png_get_bit_depth(png, info) == 16) png_set_strip_16(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8) {
    png_set_expand_gray_1_2_4_to_8(png);
  }
  png_set_strip_alpha(png);
  if (color_type & PNG_COLOR_MASK_COLOR || color_type == PNG_COLOR_TYPE_PALETTE) {
    png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  image->create(static_cast<int>(height), static_cast<int>(width), CV_8UC1);
  rows->resize(height);
  for (png_uint_32 r = 0; r < height; ++r) (*rows)[r] = image->ptr<unsigned char>(static_cast<int>(r));
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  delete rows;
  return true;
}

}  // namespace

std::optional<ImageHeader> read_image_header(const unsigned char* d, std::size_t n,
                                             std::string* error) {
  if (n == 0) return fail(error, "the file is empty");
  if (starts_with(d, n, "\x89PNG\r\n\x1a\n", 8)) {
    if (n < 24 || std::memcmp(d + 12, "IHDR", 4) != 0) {
      return fail(error, "the PNG file is truncated or damaged (no IHDR chunk)");
    }
    return sized("PNG", be32(d + 16), be32(d + 20), error);
  }
  if (starts_with(d, n, "\xff\xd8\xff", 3)) {
    std::size_t scan = 0;
    return jpeg_header(d, n, error, &scan);
  }
  if (starts_with(d, n, "BM", 2)) {
    if (n < 26) return fail(error, "the BMP file is truncated");
    if (le32(d + 14) == 12) return sized("BMP", le16(d + 18), le16(d + 20), error);
    const auto height = static_cast<std::int32_t>(le32(d + 22));
    const std::uint64_t abs_height =
        height < 0 ? std::uint64_t{0} - static_cast<std::uint64_t>(static_cast<std::int64_t>(height))
                   : static_cast<std::uint64_t>(height);
    return sized("BMP", static_cast<std::int32_t>(le32(d + 18)) < 0 ? 0 : le32(d + 18), abs_height, error);
  }
  if (starts_with(d, n, "II*\0", 4) || starts_with(d, n, "MM\0*", 4)) {
    if (n < 8) return fail(error, "the TIFF file is truncated");
    return tiff_header(d, n, error);
  }
  if (n >= 2 && d[0] == 'P' && d[1] >= '1' && d[1] <= '6') return pnm_header(d, n, error);
  if (starts_with(d, n, "RIFF", 4) && n >= 12 && std::memcmp(d + 8, "WEBP", 4) == 0) {
    return webp_header(d, n, error);
  }
  if (starts_with(d, n, "\0\0\0\x0cjP  \r\n\x87\n", 12) || starts_with(d, n, "\xff\x4f\xff\x51", 4)) {
    return ImageHeader{"JPEG 2000", 0, 0};
  }
  return fail(error,
              "not an image: the content is no PNG, JPEG, BMP, TIFF, PNM, WebP or JPEG 2000 file");
}

ImageReadResult decode_image_bytes(const unsigned char* data, std::size_t size, int flags,
                                   const ImageReadLimits& limits) {
  ImageReadResult result;
  const auto failed = [&result](std::string message) {
    result.image.release();
    result.error = std::move(message);
    return std::move(result);
  };
  // The decoders take a mutable view; nothing writes through it.
  struct Bytes {
    const unsigned char* p;
    std::size_t n;
    const unsigned char* data() const { return p; }
    unsigned char* mutable_data() const { return const_cast<unsigned char*>(p); }
    std::size_t size() const { return n; }
    unsigned char operator[](std::size_t i) const { return p[i]; }
  } bytes{data, size};
  std::string why;
  const std::optional<ImageHeader> header = read_image_header(bytes.data(), bytes.size(), &why);
  if (!header) return failed(why);
  result.width = header->width;
  result.height = header->height;
  const std::uint64_t pixels = std::uint64_t(header->width) * std::uint64_t(header->height);
  if (pixels > limits.max_pixels) {
    return failed("the image is " + std::to_string(header->width) + " x " +
                  std::to_string(header->height) + " pixels (" + megapixels(pixels) +
                  " megapixels), more than the limit of " + megapixels(limits.max_pixels) +
                  " megapixels; not decoded");
  }
  if (header->format == "JPEG") {
    // After the scan, a JPEG ends in FF D9; in entropy-coded data FF is always followed by
    // 00 or a restart marker, so an FF D9 past the scan start is the end of the image.
    std::size_t scan = 0;
    jpeg_header(bytes.data(), bytes.size(), nullptr, &scan);
    bool ended = false;
    for (std::size_t i = bytes.size(); scan > 0 && i >= scan + 2; --i) {
      if (bytes[i - 2] == 0xFF && bytes[i - 1] == 0xD9) {
        ended = true;
        break;
      }
    }
    if (!ended) return failed("the JPEG file is truncated (it ends before its end-of-image marker)");
  } else if (header->format == "PNG") {
    static const unsigned char kIend[] = {'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    const std::size_t from = bytes.size() > 4096 ? bytes.size() - 4096 : 0;
    bool ended = false;
    for (std::size_t i = from; i + sizeof kIend <= bytes.size() && !ended; ++i) {
      ended = std::memcmp(bytes.data() + i, kIend, sizeof kIend) == 0;
    }
    if (!ended) return failed("the PNG file is truncated (no IEND chunk at its end)");
  }

  const bool gray8 = (flags & ~cv::IMREAD_IGNORE_ORIENTATION) == cv::IMREAD_GRAYSCALE;
  if (gray8 && (header->format == "JPEG" || header->format == "PNG")) {
    // Grey is what detection reads: libjpeg and libpng directly, so that damage is an
    // error, not a line on stderr (and, for JPEG, a grey patch in the image).
    cv::Mat gray;
    std::string why_not;
    const bool decoded = header->format == "JPEG"
                             ? decode_jpeg_gray(bytes.data(), bytes.size(), &gray, &why_not)
                             : decode_png_gray(bytes.data(), bytes.size(), &gray, &why_not);
    if (!decoded) return failed(why_not);
    result.image = std::move(gray);
  }
  std::string codecs_error;
  if (result.image.empty() && !image_codecs_available(&codecs_error)) return failed(codecs_error);
  const cv::Mat encoded(1, static_cast<int>(std::min<std::size_t>(bytes.size(), 0x7fffffff)), CV_8U,
                        bytes.mutable_data());
  if (result.image.empty()) result.image = imdecode(encoded, flags);
  if (result.image.empty()) return failed("cannot decode the " + header->format + " image (damaged)");
  if (result.image.dims != 2) return failed("cannot decode the " + header->format + " image (not two-dimensional)");
  if (header->width > 0 &&
      (result.image.cols != header->width || result.image.rows != header->height)) {
    return failed("decoded to " + std::to_string(result.image.cols) + " x " +
                  std::to_string(result.image.rows) + " pixels but the header says " +
                  std::to_string(header->width) + " x " + std::to_string(header->height) +
                  ": the file is damaged");
  }
  result.width = result.image.cols;
  result.height = result.image.rows;
  return result;
}

ImageReadResult read_image_file(const std::string& path, int flags, const ImageReadLimits& limits) {
  ImageReadResult result;
  const auto failed = [&result](std::string message) {
    result.image.release();
    result.error = std::move(message);
    return std::move(result);
  };
  // O_NONBLOCK: opening a FIFO for reading returns at once instead of waiting for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return failed("cannot open: " + errno_message(errno));
  std::vector<unsigned char> bytes;
  {
    struct stat st {};
    std::string problem;
    if (::fstat(fd, &st) != 0) {
      problem = "cannot read: " + errno_message(errno);
    } else if (S_ISDIR(st.st_mode)) {
      problem = "is a directory, not an image file";
    } else if (!S_ISREG(st.st_mode)) {
      problem = "is not a regular file (a FIFO, socket or device), not an image file";
    } else if (st.st_size == 0) {
      problem = "the file is empty";
    } else if (static_cast<std::uint64_t>(st.st_size) > limits.max_file_bytes) {
      problem = "the file is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                std::to_string(limits.max_file_bytes);
    } else {
      try {
        bytes.resize(static_cast<std::size_t>(st.st_size));
      } catch (const std::bad_alloc&) {
        problem = "not enough memory to read the file";
      }
      std::size_t got = 0;
      while (problem.empty() && got < bytes.size()) {
        const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) problem = "cannot read: " + errno_message(errno);
        if (r <= 0) break;  // The file shrank while being read: use what is there.
        got += static_cast<std::size_t>(r);
      }
      bytes.resize(got);
    }
    ::close(fd);
    if (!problem.empty()) return failed(problem);
  }

  return decode_image_bytes(bytes.data(), bytes.size(), flags, limits);
}

}  // namespace camcalib::detail
