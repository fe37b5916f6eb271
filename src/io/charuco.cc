// ChArUco detection and board pictures; see camcalib/io/charuco.h.
#include "camcalib/io/charuco.h"

#include <csetjmp>

#include <cmath>
#include <exception>
#include <utility>

#include <png.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "file_util.h"

namespace camcalib {
namespace {

struct NamedDictionary {
  const char* name;
  int id;
};

const NamedDictionary kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},       {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},     {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},       {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},     {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},       {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},     {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},       {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},     {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
};

cv::Ptr<cv::aruco::CharucoBoard> make_board(const CharucoBoard& board) {
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(*aruco_dictionary_id(board.dictionary));
  return cv::aruco::CharucoBoard::create(board.squares_x, board.squares_y, 1.0f,
                                         static_cast<float>(board.marker), dictionary);
}

bool to_gray(const cv::Mat& image, cv::Mat* gray) {
  if (image.empty() || image.dims != 2 || image.depth() != CV_8U) return false;
  switch (image.channels()) {
    case 1: *gray = image; return true;
    case 3: cv::cvtColor(image, *gray, cv::COLOR_BGR2GRAY); return true;
    case 4: cv::cvtColor(image, *gray, cv::COLOR_BGRA2GRAY); return true;
    default: return false;
  }
}

struct PngWriteState {
  std::jmp_buf jump;
  std::string* bytes;
};

void png_write_error(png_structp png, png_const_charp) {
  std::longjmp(static_cast<PngWriteState*>(png_get_error_ptr(png))->jump, 1);
}
void png_write_warning(png_structp, png_const_charp) {}
void png_write_bytes(png_structp png, png_bytep data, png_size_t n) {
  static_cast<PngWriteState*>(png_get_io_ptr(png))->bytes->append(reinterpret_cast<const char*>(data), n);
}
void png_flush(png_structp) {}

// Encodes `gray` (CV_8UC1, continuous rows) into `*bytes` with a pHYs chunk of `dpi`.
bool encode_png(const cv::Mat& gray, double dpi, std::string* bytes) {
  PngWriteState state;
  state.bytes = bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, png_write_error, png_write_warning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(state.jump) != 0) {
    png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
    return false;
  }
  png_set_write_fn(png, &state, png_write_bytes, png_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(gray.cols), static_cast<png_uint_32>(gray.rows), 8,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  const png_uint_32 per_metre = static_cast<png_uint_32>(std::lround(dpi / 0.0254));
  png_set_pHYs(png, info, per_metre, per_metre, PNG_RESOLUTION_METER);
  png_write_info(png, info);
  for (int r = 0; r < gray.rows; ++r) png_write_row(png, gray.ptr<unsigned char>(r));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

IoStatus write_board_png(const std::string& path, const cv::Mat& picture, double dpi) {
  if (picture.empty() || picture.type() != CV_8UC1 || !(dpi > 0.0 && dpi < 1e5)) {
    return IoStatus::failure(path, 0, "no picture to write (an invalid board or dpi)");
  }
  std::string bytes;
  if (!encode_png(picture, dpi, &bytes)) return IoStatus::failure(path, 0, "cannot encode the PNG");
  return detail::write_file_atomically(path, bytes);
}

std::optional<int> aruco_dictionary_id(const std::string& name) {
  for (const NamedDictionary& d : kDictionaries) {
    if (name == d.name) return d.id;
  }
  return std::nullopt;
}

std::string aruco_dictionary_names() {
  std::string names;
  for (const NamedDictionary& d : kDictionaries) names += (names.empty() ? "" : ", ") + std::string(d.name);
  return names;
}

std::optional<std::string> check_charuco_board(const CharucoBoard& board) {
  if (board.squares_x < 3 || board.squares_y < 3 || board.squares_x > 200 || board.squares_y > 200) {
    return "a ChArUco board needs 3 to 200 squares along each side, not " +
           std::to_string(board.squares_x) + " x " + std::to_string(board.squares_y);
  }
  if (!(board.marker > 0.0 && board.marker < 1.0)) {
    return std::string("the marker must be smaller than the square (--marker below --square)");
  }
  const std::optional<int> id = aruco_dictionary_id(board.dictionary);
  if (!id) return "unknown dictionary '" + board.dictionary + "' (" + aruco_dictionary_names() + ")";
  const int markers = (board.squares_x * board.squares_y) / 2;
  const int size = cv::aruco::getPredefinedDictionary(*id)->bytesList.rows;
  if (markers > size) {
    return "a board of " + std::to_string(board.squares_x) + " x " + std::to_string(board.squares_y) +
           " squares needs " + std::to_string(markers) + " markers but " + board.dictionary +
           " holds " + std::to_string(size);
  }
  return std::nullopt;
}

bool detect_charuco(const cv::Mat& image, const CharucoBoard& board, DetectedCorners* out) {
  const int min_corners = board.min_corners;
  if (out == nullptr || check_charuco_board(board)) return false;
  try {
    cv::Mat gray;
    if (!to_gray(image, &gray)) return false;
    const cv::Ptr<cv::aruco::CharucoBoard> charuco = make_board(board);
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(gray, charuco->dictionary, marker_corners, marker_ids);
    if (marker_ids.empty()) return false;
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, charuco, corners, ids);
    if (static_cast<int>(ids.size()) < std::max(1, min_corners) || ids.size() != corners.size()) {
      return false;
    }
    DetectedCorners result;
    result.detector = ChessboardDetector::kAuto;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (!std::isfinite(corners[i].x) || !std::isfinite(corners[i].y) || ids[i] < 0 ||
          ids[i] >= static_cast<int>(charuco->chessboardCorners.size())) {
        return false;
      }
      const cv::Point3f& X = charuco->chessboardCorners[static_cast<std::size_t>(ids[i])];
      result.ids.push_back(ids[i]);
      result.board_points.emplace_back(X.x, X.y);
      result.pixels.emplace_back(corners[i].x, corners[i].y);
    }
    result.name = std::move(out->name);
    *out = std::move(result);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

cv::Mat draw_charuco_board(const CharucoBoard& board, int px_per_square, int margin_px) {
  if (check_charuco_board(board) || px_per_square < 8 || margin_px < 0) return cv::Mat();
  cv::Mat picture;
  try {
    make_board(board)->draw(cv::Size(board.squares_x * px_per_square + 2 * margin_px,
                                     board.squares_y * px_per_square + 2 * margin_px),
                            picture, margin_px, 1);
  } catch (const std::exception&) {
    return cv::Mat();
  }
  return picture;
}

cv::Mat draw_chessboard(cv::Size pattern, int px_per_square, int margin_px) {
  if (pattern.width < 3 || pattern.height < 3 || px_per_square < 4 || margin_px < 0) return cv::Mat();
  const int cols = pattern.width + 1, rows = pattern.height + 1;
  cv::Mat picture(rows * px_per_square + 2 * margin_px, cols * px_per_square + 2 * margin_px, CV_8UC1,
                  cv::Scalar(255));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if ((r + c) % 2 != 0) continue;
      cv::rectangle(picture,
                    cv::Rect(margin_px + c * px_per_square, margin_px + r * px_per_square,
                             px_per_square, px_per_square),
                    cv::Scalar(0), cv::FILLED);
    }
  }
  return picture;
}

}  // namespace camcalib
