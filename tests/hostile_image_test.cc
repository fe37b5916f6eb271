// Issue 12's "Hostile images", end to end on the built calib_app (CALIB_APP_PATH):
//
//   an image over a pixel limit (default 100 megapixels, --max-pixels) refused from its
//   header before decoding; truncated and corrupt JPEG/PNG files, zero-byte files, a
//   text file named .png, directories and FIFOs named like images, unreadable files,
//   symlink loops; 16-bit, grey and alpha images calibrated as usual. The size most
//   images share is the reference, each odd image is named once, in one line. Image
//   errors never abort the images already done unless nothing usable is left.
//
// Each hostile file is skipped with one warning line "calib_app: warning: FILE: why;
// skipped" (no line number), and the good images are calibrated (exit 0); with nothing
// usable left the run is an input error (exit 3) with no output. Every run is under
// `timeout`, so that a hang (a FIFO opened for reading) fails instead of blocking; how
// long they take is measured by hand (bench/README.md), not asserted.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/io_test_util.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::RunResult;
using testing::TempDir;
using testing::read_text;
using testing::write_text;
using Json = nlohmann::json;

const std::string kApp = CALIB_APP_PATH;
const std::string kImages = std::string(CAMCALIB_SOURCE_DIR) + "/third_party/opencv-samples";
const std::string kTimeout = "/usr/bin/timeout";
const std::string kSetpriv = "/usr/bin/setpriv";
const std::vector<std::string> kArgs = {"--pattern", "9x6", "--square", "25", "--threads", "1",
                                        "--detector", "classic"};

RunResult run_app(const TempDir& tmp, std::vector<std::string> args,
                  const std::vector<std::string>& prefix = {}) {
  std::vector<std::string> full = {"-k", "5", "60"};
  full.insert(full.end(), prefix.begin(), prefix.end());
  full.push_back(kApp);
  full.insert(full.end(), args.begin(), args.end());
  full.insert(full.end(), kArgs.begin(), kArgs.end());
  return testing::run_program(kTimeout, full, tmp.path().string());
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return lines;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::uint32_t crc32(const unsigned char* data, std::size_t n) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// A valid small PNG whose IHDR (with a correct CRC) declares width x height pixels: a
// decompression bomb as far as any header check can tell.
std::string png_declaring(std::uint32_t width, std::uint32_t height) {
  std::vector<uchar> png;
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(128)), png);
  const auto put32 = [&](std::size_t at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) png[at + k] = static_cast<uchar>(v >> (24 - 8 * k));
  };
  put32(16, width);
  put32(20, height);
  put32(29, crc32(png.data() + 12, 17));
  return std::string(png.begin(), png.end());
}

// Four of OpenCV's left*.jpg sample images: enough for a calibration. (Not left02.jpg,
// whose classic detection fails the check of detections, rightly: 6 of its corners were
// outliers of the calibration.)
std::string good_images(const TempDir& tmp, const std::string& name = "images") {
  const std::string dir = tmp.subdir(name);
  for (const char* image : {"left01.jpg", "left03.jpg", "left04.jpg", "left05.jpg"}) {
    fs::copy_file(kImages + "/" + image, dir + "/" + image);
  }
  return dir;
}

struct Hostile {
  std::string name;     // In the image directory.
  std::string message;  // What its warning says after "FILE: ".
};

// Writes every hostile file of the list into `dir` (all but the unreadable one,
// which needs another user: see below) and returns what each warning must say.
std::vector<Hostile> add_hostile_files(const std::string& dir) {
  const std::string jpg = bytes_of(kImages + "/left07.jpg");
  std::vector<uchar> png_bytes;
  cv::imencode(".png", cv::imread(kImages + "/left06.jpg"), png_bytes);
  const std::string png(png_bytes.begin(), png_bytes.end());

  write_bytes(dir + "/bomb.png", png_declaring(20000, 20000));
  write_bytes(dir + "/truncated.jpg", jpg.substr(0, jpg.size() / 2));
  write_bytes(dir + "/truncated.png", png.substr(0, png.size() / 2));
  write_bytes(dir + "/header_only.jpg", jpg.substr(0, 20));
  std::string corrupt_png = png;  // A flipped byte in the image data: a CRC error.
  corrupt_png[png.size() / 2] = static_cast<char>(corrupt_png[png.size() / 2] ^ 0x55);
  write_bytes(dir + "/corrupt.png", corrupt_png);
  write_bytes(dir + "/empty.png", "");
  write_bytes(dir + "/text.png", "This is a text file, not a PNG image.\n");
  fs::create_directory(dir + "/folder.jpg");
  EXPECT_EQ(::mkfifo((dir + "/fifo.png").c_str(), 0644), 0);
  fs::create_symlink("loop.jpg", dir + "/loop.jpg");
  fs::create_symlink("missing.jpg", dir + "/dangling.jpg");
  cv::imwrite(dir + "/small.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(200)));
  return {
      {"bomb.png", "the image is 20000 x 20000 pixels (400 megapixels), more than the limit of "
                   "100 megapixels; not decoded; skipped"},
      {"corrupt.png", "cannot decode the PNG image (IDAT: CRC error); skipped"},
      {"dangling.jpg", "cannot open: No such file or directory; skipped"},
      {"empty.png", "the file is empty; skipped"},
      {"fifo.png", "is not a regular file (a FIFO, socket or device), not an image file; skipped"},
      {"folder.jpg", "is a directory, not an image file; skipped"},
      {"header_only.jpg", "the JPEG file is truncated or damaged (no frame header); skipped"},
      {"loop.jpg", "cannot open: Too many levels of symbolic links; skipped"},
      {"small.png", "the image is 320 x 240 pixels but 4 of the 5 readable images are 640 x 480 "
                    "(one camera at one resolution); skipped"},
      {"text.png", "not an image: the content is no PNG, JPEG, BMP, TIFF, PNM, WebP or JPEG "
                   "2000 file; skipped"},
      {"truncated.jpg", "the JPEG file is truncated (it ends before its end-of-image marker); "
                        "skipped"},
      {"truncated.png", "the PNG file is truncated (no IEND chunk at its end); skipped"},
  };
}

// Every stderr line is calib_app's own (no decoder chatter), and each hostile file has
// exactly one warning, the expected one.
void expect_one_warning_each(const RunResult& run, const std::string& dir,
                             const std::vector<Hostile>& hostile) {
  for (const std::string& line : lines_of(run.err)) {
    EXPECT_EQ(line.rfind("calib_app: ", 0), 0u) << "not calib_app's: " << line;
    EXPECT_THAT(line, Not(HasSubstr(":0:")));
  }
  for (const Hostile& h : hostile) {
    const std::string expected = "calib_app: warning: " + dir + "/" + h.name + ": " + h.message;
    EXPECT_THAT(run.err, HasSubstr(expected + "\n")) << h.name;
    const std::string named = dir + "/" + h.name + ":";
    EXPECT_EQ(run.err.find(named), run.err.rfind(named)) << h.name << " named more than once";
  }
}

TEST(HostileImages, EachBadFileIsSkippedWithOneWarningAndTheGoodImagesCalibrate) {
  TempDir tmp;
  const std::string dir = good_images(tmp);
  const std::vector<Hostile> hostile = add_hostile_files(dir);
  const std::string out = tmp.file("camera.json");
  const RunResult run = run_app(tmp, {"--images", dir, "--output", out});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  expect_one_warning_each(run, dir, hostile);
  EXPECT_THAT(run.out, HasSubstr("in 4 of 16 images"));
  // The good images alone give the same camera.
  const std::string alone = good_images(tmp, "alone");
  const RunResult reference = run_app(tmp, {"--images", alone, "--output", tmp.file("c.json")});
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  Json a = Json::parse(read_text(out)), b = Json::parse(read_text(tmp.file("c.json")));
  EXPECT_EQ(a["intrinsics"], b["intrinsics"]);
  EXPECT_EQ(a["distortion"], b["distortion"]);
}

// Nothing usable left: an input error, each file still named once, no output.
TEST(HostileImages, OnlyBadFilesIsAnInputErrorWithNoOutput) {
  TempDir tmp;
  const std::string dir = tmp.subdir("images");
  std::vector<Hostile> hostile = add_hostile_files(dir);
  // small.png is now the only readable image: the reference, holding no board.
  hostile.erase(std::remove_if(hostile.begin(), hostile.end(),
                               [](const Hostile& h) { return h.name == "small.png"; }),
                hostile.end());
  const std::string out = tmp.file("camera.json");
  const RunResult run = run_app(tmp, {"--images", dir, "--output", out});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  expect_one_warning_each(run, dir, hostile);
  EXPECT_THAT(run.err, HasSubstr("calib_app: error: " + dir + ": no image holds a complete "
                                 "chessboard of 9 x 6 inner corners"));
  EXPECT_FALSE(fs::exists(out));

  fs::remove(dir + "/small.png");
  const RunResult none = run_app(tmp, {"--images", dir, "--output", out});
  EXPECT_EQ(none.exit_code, 3) << none.err;
  EXPECT_THAT(none.err, HasSubstr("calib_app: error: " + dir + ": none of the 11 image files "
                                  "can be read\n"));
  EXPECT_FALSE(fs::exists(out));
}

// The size most images share is the reference, whatever the order: a big image first
// is the one named, not the good ones after it.
TEST(HostileImages, TheMajoritySizeIsTheReferenceAndTheOddImageIsNamedOnce) {
  TempDir tmp;
  const std::string dir = good_images(tmp);
  cv::Mat big;
  cv::resize(cv::imread(kImages + "/left07.jpg"), big, cv::Size(1280, 960));
  cv::imwrite(dir + "/a_big.png", big);
  const RunResult run = run_app(tmp, {"--images", dir, "--output", tmp.file("c.json")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: warning: " + dir + "/a_big.png: the image is 1280 x "
                                 "960 pixels but 4 of the 5 readable images are 640 x 480"));
  int warnings = 0;
  for (const std::string& line : lines_of(run.err)) warnings += line.find(": warning: " + dir) != std::string::npos;
  EXPECT_EQ(warnings, 1) << run.err;
  EXPECT_EQ(Json::parse(read_text(tmp.file("c.json")))["image_width"], 640);
}

// --max-pixels: the limit is the caller's; images of exactly the limit are read.
TEST(HostileImages, MaxPixelsIsTheLimit) {
  TempDir tmp;
  const std::string dir = good_images(tmp);
  RunResult run = run_app(tmp, {"--images", dir, "--max-pixels", "307200", "--output", tmp.file("a.json")});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, Not(HasSubstr("warning: " + dir)));
  run = run_app(tmp, {"--images", dir, "--max-pixels", "307199", "--output", tmp.file("b.json")});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_THAT(run.err, HasSubstr(dir + "/left01.jpg: the image is 640 x 480 pixels (0.3 megapixels), "
                                 "more than the limit of 0.3 megapixels; not decoded; skipped"));
  EXPECT_FALSE(fs::exists(tmp.file("b.json")));
  run = testing::run_program(kApp, {"--corners", dir, "--max-pixels", "10"}, tmp.path().string());
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_THAT(run.err, HasSubstr("--max-pixels goes with --images"));
}

// A FIFO among explicitly named files is refused without opening it for reading (which
// would wait for a writer forever).
TEST(HostileImages, AFifoNamedOnTheCommandLineDoesNotHang) {
  TempDir tmp;
  const std::string dir = good_images(tmp);
  ASSERT_EQ(::mkfifo((dir + "/fifo.jpg").c_str(), 0644), 0);
  const RunResult run = run_app(tmp, {"--images", dir + "/left01.jpg", dir + "/fifo.jpg",
                                      "--output", tmp.file("c.json")});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err, "calib_app: error: " + dir + "/fifo.jpg: not a regular file\n");
}

bool can_drop_privileges() {
  if (::geteuid() != 0) return true;
  if (!fs::exists(kSetpriv)) return false;
  return std::system((kSetpriv + " --reuid=65534 --regid=65534 --clear-groups /bin/true").c_str()) == 0;
}

TEST(HostileImages, AnUnreadableImageIsSkipped) {
  if (!can_drop_privileges()) GTEST_SKIP() << "root without a working setpriv reads mode-000 files";
  TempDir tmp;
  const std::string dir = good_images(tmp);
  fs::copy_file(kImages + "/left07.jpg", dir + "/locked.jpg");
  fs::permissions(dir + "/locked.jpg", fs::perms::none);
  fs::permissions(tmp.path(), fs::perms::all);  // nobody writes the output and .stdout there.
  std::vector<std::string> prefix;
  if (::geteuid() == 0) prefix = {kSetpriv, "--reuid=65534", "--regid=65534", "--clear-groups"};
  const RunResult run = run_app(tmp, {"--images", dir, "--output", tmp.file("c.json")}, prefix);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("calib_app: warning: " + dir +
                                 "/locked.jpg: cannot open: Permission denied; skipped\n"));
  EXPECT_THAT(run.out, HasSubstr("in 4 of 5 images"));
  fs::permissions(dir + "/locked.jpg", fs::perms::owner_all);
}

// 16-bit, grey and grey-plus-alpha PNGs of the same grey pixels calibrate exactly as the
// 8-bit grey images do: the reader converts them to the same 8-bit grey image.
TEST(HostileImages, SixteenBitGreyAndAlphaImagesCalibrateAsUsual) {
  TempDir tmp;
  const std::string grey = tmp.subdir("grey"), deep = tmp.subdir("deep"), alpha = tmp.subdir("alpha");
  for (const char* image : {"left01.jpg", "left03.jpg", "left04.jpg", "left05.jpg", "left06.jpg"}) {
    const cv::Mat g = cv::imread(kImages + "/" + image, cv::IMREAD_GRAYSCALE);
    const std::string png = fs::path(image).stem().string() + ".png";
    cv::imwrite(grey + "/" + png, g);
    cv::Mat g16;
    g.convertTo(g16, CV_16U, 257.0);
    cv::imwrite(deep + "/" + png, g16);
    cv::Mat bgra;
    cv::cvtColor(g, bgra, cv::COLOR_GRAY2BGRA);
    cv::imwrite(alpha + "/" + png, bgra);
  }
  const auto calibrate = [&](const std::string& dir) {
    const RunResult run = run_app(tmp, {"--images", dir, "--output", dir + ".json"});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr("in 5 of 5 images"));
    Json j = Json::parse(read_text(dir + ".json"));
    j["solver"].erase("seconds");
    return j;
  };
  const Json reference = calibrate(grey);
  EXPECT_EQ(calibrate(deep), reference);
  EXPECT_EQ(calibrate(alpha), reference);
}

// Bytes between two markers ("N extraneous bytes before marker", a libjpeg warning that
// cameras' and editors' files often raise) do not touch the pixels: such a JPEG decodes
// to the same image and the same calibration, without a warning.
TEST(HostileImages, AJpegWithExtraneousBytesBeforeAMarkerDecodes) {
  TempDir tmp;
  const std::string good = good_images(tmp, "good");
  const std::string padded = tmp.subdir("padded");
  for (const char* image : {"left01.jpg", "left03.jpg", "left04.jpg", "left05.jpg"}) {
    std::string jpg = bytes_of(kImages + "/" + image);
    const size_t dqt = jpg.find("\xFF\xDB", 2);  // The first quantisation table's marker.
    ASSERT_NE(dqt, std::string::npos) << image;
    jpg.insert(dqt, std::string("\x00\x01\x02\x03", 4));
    write_bytes(padded + "/" + image, jpg);
    const cv::Mat decoded = cv::imread(padded + "/" + image, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(decoded.empty()) << image;  // OpenCV reads it too (with the warning on stderr).
  }
  const auto calibrate = [&](const std::string& dir) {
    const RunResult run = run_app(tmp, {"--images", dir, "--output", dir + ".json"});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr("in 4 of 4 images"));
    EXPECT_THAT(run.err, Not(HasSubstr("JPEG"))) << run.err;
    const Json j = Json::parse(read_text(dir + ".json"));
    return Json{j["intrinsics"], j["distortion"], j["rms_px"], j["points"]};
  };
  EXPECT_EQ(calibrate(padded), calibrate(good));
}

}  // namespace
}  // namespace camcalib
