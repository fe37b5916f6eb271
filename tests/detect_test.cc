// Tests of camcalib/io/detect.h on OpenCV's left*.jpg sample (unpacked into
// third_party/opencv-samples by scripts/install_deps.sh; missing images are a failure,
// not a skip) and on small hostile directories written into a temporary directory.
// The suite is called `detect` (lower case) so that `ctest -R detect` selects it.
#include "camcalib/io/detect.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camcalib/io/corner_io.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;

const cv::Size kPattern(9, 6);  // cols x rows of inner corners
const std::string kSamplesDir = std::string(CAMCALIB_SOURCE_DIR) + "/third_party/opencv-samples";
const std::string kDataDir = std::string(CAMCALIB_SOURCE_DIR) + "/data/left";
// OpenCV's sample has no left10.jpg.
const std::vector<std::string> kSampleNames = {
    "left01", "left02", "left03", "left04", "left05", "left06", "left07",
    "left08", "left09", "left11", "left12", "left13", "left14"};

std::string sample_path(const std::string& stem) { return kSamplesDir + "/" + stem + ".jpg"; }

// The directory of the 13 left*.jpg images alone (links into kSamplesDir, made once):
// kSamplesDir also holds right*.jpg, for the rig.
struct LeftSamples {
  fs::path dir;
  LeftSamples() : dir(fs::temp_directory_path() / ("camcalib_left_samples_" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const std::string& name : kSampleNames) fs::create_symlink(sample_path(name), dir / (name + ".jpg"));
  }
  ~LeftSamples() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::string left_samples_dir() {
  static const LeftSamples samples;
  return samples.dir.string();
}

// Fails (not skips) the calling test when the sample images are missing.
::testing::AssertionResult samples_present() {
  for (const std::string& stem : kSampleNames) {
    if (!fs::is_regular_file(sample_path(stem))) {
      return ::testing::AssertionFailure()
             << sample_path(stem) << " is missing: run scripts/install_deps.sh";
    }
  }
  return ::testing::AssertionSuccess();
}

// A fresh directory under the system's temporary directory, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("camcalib_detect_test_" + std::string(info->name()) + "_" + tag + "_" +
             std::to_string(static_cast<long>(::getpid())));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

void copy_sample(const std::string& stem, const TempDir& dir, const std::string& name) {
  fs::copy_file(sample_path(stem), dir.file(name), fs::copy_options::overwrite_existing);
}

cv::Mat read_gray(const std::string& stem) {
  return cv::imread(sample_path(stem), cv::IMREAD_GRAYSCALE);
}

DetectOptions classic_options() {
  DetectOptions options;
  options.detector = ChessboardDetector::kClassic;
  // The classic detection of left02 fails check_detection() (see
  // ChecksRejectTheBadClassicBoardOfLeft02): these tests are of the detector's output.
  options.verify = false;
  return options;
}

TEST(detect, FindsEveryBoardOfTheOpenCvSample) {
  ASSERT_TRUE(samples_present());
  const DetectDirResult found =
      detect_corners_in_dir(left_samples_dir(), kPattern, 25.0, classic_options());
  for (const auto& e : found.errors) ADD_FAILURE() << e.to_string();
  EXPECT_TRUE(found.warnings.empty());
  ASSERT_EQ(found.views.size(), kSampleNames.size());
  ASSERT_EQ(found.corners.size(), kSampleNames.size());
  ASSERT_EQ(found.files.size(), kSampleNames.size());
  EXPECT_EQ(found.image_width, 640);
  EXPECT_EQ(found.image_height, 480);
  for (std::size_t i = 0; i < kSampleNames.size(); ++i) {
    const DetectedCorners& c = found.corners[i];
    EXPECT_EQ(c.name, kSampleNames[i] + ".jpg");
    EXPECT_EQ(found.views[i].name, c.name);
    EXPECT_EQ(c.rows, 6);
    EXPECT_EQ(c.cols, 9);
    EXPECT_EQ(c.pixels.size(), 54u);
    EXPECT_EQ(c.detector, ChessboardDetector::kClassic);
    EXPECT_TRUE(c.origin_fixed) << c.name;
    // OpenCV already numbers all 13 boards from the same corner (data/README.md).
    EXPECT_FALSE(c.reoriented) << c.name;
    ASSERT_EQ(found.views[i].board_points.size(), 54u);
    // Corner (row, col) is the board point (col * square, row * square).
    EXPECT_EQ(found.views[i].board_points[0], Eigen::Vector2d(0.0, 0.0));
    EXPECT_EQ(found.views[i].board_points[1], Eigen::Vector2d(25.0, 0.0));
    EXPECT_EQ(found.views[i].board_points[9], Eigen::Vector2d(0.0, 25.0));
    EXPECT_EQ(found.views[i].board_points[53], Eigen::Vector2d(200.0, 125.0));
  }
}

TEST(detect, AgreesWithTheCommittedCornerFiles) {
  ASSERT_TRUE(samples_present());
  const DetectDirResult found =
      detect_corners_in_dir(left_samples_dir(), kPattern, 1.0, classic_options());
  ASSERT_TRUE(found.ok());
  const CornerDirResult committed = read_corner_dir(kDataDir, 1.0);
  for (const auto& e : committed.errors) ADD_FAILURE() << e.to_string();
  ASSERT_EQ(committed.views.size(), found.views.size());
  for (std::size_t i = 0; i < found.views.size(); ++i) {
    const View& file_view = committed.views[i];
    const View& detected = found.views[i];
    EXPECT_EQ(file_view.name, corner_file_name(detected.name));
    ASSERT_EQ(file_view.image_points.size(), detected.image_points.size()) << file_view.name;
    double max_error = 0.0;
    for (std::size_t k = 0; k < detected.image_points.size(); ++k) {
      EXPECT_EQ(file_view.board_points[k], detected.board_points[k]) << file_view.name;
      max_error = std::max(max_error,
                           (file_view.image_points[k] - detected.image_points[k]).norm());
    }
    EXPECT_LE(max_error, 1e-9) << file_view.name;
  }
}

TEST(detect, SectorBasedDetectorIsNumberedLikeTheClassicOne) {
  ASSERT_TRUE(samples_present());
  DetectOptions sb;
  sb.detector = ChessboardDetector::kSectorBased;
  // findChessboardCornersSB numbers these boards from the opposite corner; normalisation
  // must bring them to the classic numbering, corner for corner.
  for (const std::string stem : {"left01", "left03"}) {
    const cv::Mat gray = read_gray(stem);
    DetectedCorners classic, sector;
    ASSERT_TRUE(detect_chessboard(gray, kPattern, &classic, classic_options()));
    ASSERT_TRUE(detect_chessboard(gray, kPattern, &sector, sb)) << stem;
    EXPECT_EQ(sector.detector, ChessboardDetector::kSectorBased);
    EXPECT_TRUE(sector.reoriented);
    ASSERT_EQ(sector.pixels.size(), classic.pixels.size());
    for (std::size_t k = 0; k < classic.pixels.size(); ++k) {
      EXPECT_LT((sector.pixels[k] - classic.pixels[k]).norm(), 1.5) << stem << " corner " << k;
    }
  }
}

TEST(detect, AutoFallsBackToTheClassicDetector) {
  ASSERT_TRUE(samples_present());
  // The SB detector finds no board in left05.jpg; kAuto must still find it.
  DetectedCorners corners;
  ASSERT_TRUE(detect_chessboard(read_gray("left05"), kPattern, &corners));
  EXPECT_EQ(corners.detector, ChessboardDetector::kClassic);
  EXPECT_EQ(corners.pixels.size(), 54u);
}

// Turning the image must not change which physical corner is (0, 0).
TEST(detect, OriginIsTheSamePhysicalCornerInTurnedImages) {
  ASSERT_TRUE(samples_present());
  // left03: the SB detector finds its board at every turn (not so for all samples).
  const cv::Mat gray = read_gray("left03");
  DetectedCorners upright;
  ASSERT_TRUE(detect_chessboard(gray, kPattern, &upright, classic_options()));
  const double w = gray.cols, h = gray.rows;
  struct Turn {
    int code;
    std::function<Eigen::Vector2d(const Eigen::Vector2d&)> map;  // upright -> turned pixel
  };
  const std::vector<Turn> turns = {
      {cv::ROTATE_180, [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(w - 1 - p.x(), h - 1 - p.y()); }},
      {cv::ROTATE_90_CLOCKWISE, [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(h - 1 - p.y(), p.x()); }},
      {cv::ROTATE_90_COUNTERCLOCKWISE, [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(p.y(), w - 1 - p.x()); }},
  };
  for (const Turn& turn : turns) {
    cv::Mat turned;
    cv::rotate(gray, turned, turn.code);
    for (ChessboardDetector detector : {ChessboardDetector::kClassic, ChessboardDetector::kSectorBased}) {
      DetectOptions options;
      options.detector = detector;
      DetectedCorners corners;
      ASSERT_TRUE(detect_chessboard(turned, kPattern, &corners, options))
          << "turn " << turn.code << " " << detector_name(detector);
      ASSERT_EQ(corners.pixels.size(), upright.pixels.size());
      for (std::size_t k = 0; k < corners.pixels.size(); ++k) {
        EXPECT_LT((corners.pixels[k] - turn.map(upright.pixels[k])).norm(), 1.5)
            << "turn " << turn.code << " " << detector_name(detector) << " corner " << k;
      }
    }
  }
}

TEST(detect, UnreadableAndBoardlessImagesAreReportedAndSkipped) {
  ASSERT_TRUE(samples_present());
  TempDir dir("mixed");
  copy_sample("left01", dir, "img2.jpg");
  copy_sample("left02", dir, "img10.jpg");
  write_bytes(dir.file("img3.jpg"), "this is not a JPEG file at all\n");
  // A JPEG signature followed by junk reaches libjpeg's error path.
  write_bytes(dir.file("img4.jpg"), std::string("\xFF\xD8\xFF\xE0", 4) + std::string(200, 'x'));
  write_bytes(dir.file("img5.png"), "");
  cv::imwrite(dir.file("img6.png"), cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)));
  write_bytes(dir.file("notes.md"), "not an image\n");

  std::vector<std::string> progress_names;
  DetectOptions options;
  options.num_threads = 2;
  options.progress = [&](const DetectProgress& p) { progress_names.push_back(p.name); };
  const DetectDirResult found = detect_corners_in_dir(dir.str(), kPattern, 1.0, options);
  for (const auto& e : found.errors) ADD_FAILURE() << e.to_string();
  EXPECT_EQ(found.num_images, 6);
  EXPECT_EQ(progress_names.size(), 6u);
  ASSERT_EQ(found.views.size(), 2u);
  // Natural order: img2 before img10.
  EXPECT_EQ(found.views[0].name, "img2.jpg");
  EXPECT_EQ(found.views[1].name, "img10.jpg");
  EXPECT_EQ(found.files[0], dir.file("img2.jpg"));
  ASSERT_EQ(found.warnings.size(), 4u);
  EXPECT_EQ(found.warnings[0].file, dir.file("img3.jpg"));
  EXPECT_THAT(found.warnings[0].message, HasSubstr("not an image: the content is no PNG, JPEG"));
  EXPECT_EQ(found.warnings[1].file, dir.file("img4.jpg"));
  EXPECT_THAT(found.warnings[1].message, HasSubstr("the JPEG file is"));
  EXPECT_EQ(found.warnings[2].file, dir.file("img5.png"));
  EXPECT_THAT(found.warnings[2].message, HasSubstr("the file is empty"));
  EXPECT_EQ(found.warnings[3].file, dir.file("img6.png"));
  EXPECT_THAT(found.warnings[3].message, HasSubstr("no complete chessboard of 9 x 6"));
  ASSERT_EQ(found.notes.size(), 1u);
  EXPECT_THAT(found.notes[0], HasSubstr("notes.md"));
}

// The reference size is the one most images share (on a tie, the first image's); an
// image of another size is skipped with a warning naming it, the others are used.
TEST(detect, ImagesOfAnotherSizeThanMostAreSkipped) {
  ASSERT_TRUE(samples_present());
  TempDir dir("sizes");
  copy_sample("left01", dir, "a1.jpg");
  cv::Mat small;
  cv::resize(read_gray("left03"), small, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  cv::imwrite(dir.file("a0.png"), small);
  DetectDirResult found = detect_corners_in_dir(dir.str(), kPattern, 1.0, classic_options());
  // One of each: the first image's size, 320 x 240, is the reference.
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(found.image_width, 320);
  ASSERT_EQ(found.warnings.size(), 1u);
  EXPECT_EQ(found.warnings[0].file, dir.file("a1.jpg"));
  copy_sample("left04", dir, "a2.jpg");
  found = detect_corners_in_dir(dir.str(), kPattern, 1.0, classic_options());
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(found.image_width, 640);
  EXPECT_EQ(found.image_height, 480);
  EXPECT_EQ(found.num_other_size, 1);
  ASSERT_EQ(found.warnings.size(), 1u);
  EXPECT_EQ(found.warnings[0].file, dir.file("a0.png"));
  EXPECT_EQ(found.warnings[0].message,
            "the image is 320 x 240 pixels but 2 of the 3 readable images are 640 x 480 (one "
            "camera at one resolution); skipped");
  ASSERT_EQ(found.views.size(), 2u);
  EXPECT_EQ(found.views[0].name, "a1.jpg");
}

// check_detection(): the classic detector's board in left02.jpg has corners off their
// neighbours' grid (6 of them were outliers of the calibration); the sector-based
// detector's passes, as do the classic boards of the other 12 images. A corner moved by
// a few pixels, or two corners swapped, fail.
TEST(detect, ChecksRejectTheBadClassicBoardOfLeft02) {
  ASSERT_TRUE(samples_present());
  for (const std::string& name : kSampleNames) {
    DetectedCorners c;
    ASSERT_TRUE(detect_chessboard(read_gray(name), kPattern, &c, classic_options())) << name;
    const std::optional<std::string> why = check_detection(c);
    if (name == "left02") {
      ASSERT_TRUE(why.has_value());
      EXPECT_THAT(*why, HasSubstr("corner (row 5, col 0) is"));
    } else {
      EXPECT_FALSE(why.has_value()) << name << ": " << *why;
    }
    if (name != "left01") continue;
    DetectedCorners moved = c;
    moved.pixels[20] += Eigen::Vector2d(6.0, 4.5);  // 7.5 px: a quarter of a square
    ASSERT_TRUE(check_detection(moved).has_value());
    EXPECT_THAT(*check_detection(moved), HasSubstr("corner (row 2, col 2) is "));
    DetectedCorners swapped = c;
    std::swap(swapped.pixels[20], swapped.pixels[21]);
    ASSERT_TRUE(check_detection(swapped).has_value());
    EXPECT_THAT(*check_detection(swapped), HasSubstr("not in grid order"));
  }
  DetectOptions sb;
  sb.detector = ChessboardDetector::kSectorBased;
  DetectedCorners c;
  ASSERT_TRUE(detect_chessboard(read_gray("left02"), kPattern, &c, sb));
  EXPECT_FALSE(check_detection(c).has_value());
}

TEST(detect, AmbiguousPatterns) {
  EXPECT_FALSE(pattern_is_ambiguous(cv::Size(9, 6)));
  EXPECT_TRUE(pattern_is_ambiguous(cv::Size(8, 6)));
  EXPECT_TRUE(pattern_is_ambiguous(cv::Size(9, 7)));
  EXPECT_TRUE(pattern_is_ambiguous(cv::Size(7, 7)));
  EXPECT_FALSE(pattern_is_ambiguous(cv::Size(10, 7)));
}

// A pattern short of the board: OpenCV finds the smaller board inside the larger one (in
// 11 of the 13 samples for 8x6 or 7x6, with the classic detector; not in left01), so the
// views are kept, but one warning names the first image whose board goes on past the
// corners found, and the board's size. The right pattern (or the board turned: 6x9) gives
// none.
TEST(detect, PatternSmallerThanTheBoardIsWarnedAbout) {
  ASSERT_TRUE(samples_present());
  const std::vector<std::string> files = {sample_path("left02"), sample_path("left03")};
  DetectOptions options;
  options.num_threads = 1;
  options.detector = ChessboardDetector::kClassic;  // quick to find nothing
  DetectDirResult found = detect_corners_in_files(files, "samples", cv::Size(8, 6), 1.0, options);
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(found.views.size(), 2u);
  ASSERT_TRUE(found.pattern_warning.has_value());
  EXPECT_EQ(found.pattern_warning->to_string(),
            sample_path("left02") +
                ": the chessboard goes on past the 8 x 6 inner corners found (squares alternate "
                "beyond them): it has at least 9 x 6 inner corners (10 x 7 squares), so "
                "--pattern 8x6 finds only part of it; check --pattern");
  // More than one short: a larger board (as much of it as the rings past the corners found
  // show), said the way the pattern was given.
  const std::pair<cv::Size, const char*> shorter[] = {
      {cv::Size(7, 6), "it has at least 8 x 6"},
      {cv::Size(6, 7), "it has at least 6 x 8"},
      {cv::Size(6, 5), "it has at least 7 x 6"}};
  for (const auto& [pattern, larger] : shorter) {
    found = detect_corners_in_files(files, "samples", pattern, 1.0, options);
    ASSERT_TRUE(found.ok());
    ASSERT_TRUE(found.pattern_warning.has_value()) << pattern;
    const std::string given = std::to_string(pattern.width) + "x" + std::to_string(pattern.height);
    EXPECT_THAT(found.pattern_warning->message, HasSubstr("so --pattern " + given + " finds only part of it"));
    EXPECT_THAT(found.pattern_warning->message, HasSubstr(larger));
  }
  for (const cv::Size pattern : {cv::Size(9, 6), cv::Size(6, 9)}) {
    found = detect_corners_in_files(files, "samples", pattern, 1.0, options);
    ASSERT_TRUE(found.ok());
    EXPECT_GE(found.views.size(), 1u);  // left02's classic 9 x 6 board fails the check
    EXPECT_FALSE(found.pattern_warning.has_value()) << found.pattern_warning->to_string();
  }
  options.check_larger_pattern = false;
  EXPECT_FALSE(detect_corners_in_files(files, "samples", cv::Size(8, 6), 1.0, options).pattern_warning);
}

TEST(detect, DirectoriesWithNothingToUseAreErrors) {
  {
    TempDir dir("empty");
    const DetectDirResult found = detect_corners_in_dir(dir.str(), kPattern);
    ASSERT_EQ(found.errors.size(), 1u);
    EXPECT_THAT(found.errors[0].message, HasSubstr("no image files"));
  }
  {
    TempDir dir("junk");
    write_bytes(dir.file("x.jpg"), "junk");
    const DetectDirResult found = detect_corners_in_dir(dir.str(), kPattern);
    ASSERT_EQ(found.errors.size(), 1u);
    EXPECT_THAT(found.errors[0].message, HasSubstr("none of the 1 image files can be read"));
    EXPECT_EQ(found.warnings.size(), 1u);
  }
  {
    TempDir dir("blank");
    cv::imwrite(dir.file("blank.png"), cv::Mat(100, 120, CV_8UC1, cv::Scalar(128)));
    const DetectDirResult found = detect_corners_in_dir(dir.str(), kPattern);
    ASSERT_EQ(found.errors.size(), 1u);
    EXPECT_THAT(found.errors[0].message, HasSubstr("no image holds a complete chessboard"));
    EXPECT_EQ(found.image_width, 120);
  }
  {
    const DetectDirResult found =
        detect_corners_in_dir("/nonexistent/camcalib/dir", kPattern);
    ASSERT_EQ(found.errors.size(), 1u);
    EXPECT_THAT(found.errors[0].message, HasSubstr("cannot read the directory"));
  }
  {
    TempDir dir("args");
    EXPECT_FALSE(detect_corners_in_dir(dir.str(), cv::Size(2, 6)).ok());
    EXPECT_FALSE(detect_corners_in_dir(dir.str(), kPattern, 0.0).ok());
    EXPECT_FALSE(detect_corners_in_dir(dir.str(), kPattern, std::nan("")).ok());
  }
}

TEST(detect, OutputDoesNotDependOnThreadsAndProgressRunsOnTheCaller) {
  ASSERT_TRUE(samples_present());
  DetectOptions one = classic_options();
  one.num_threads = 1;
  DetectOptions two = classic_options();
  two.num_threads = 2;
  std::vector<int> done;
  int total = 0;
  std::atomic<bool> other_thread{false};
  const auto caller = std::this_thread::get_id();
  two.progress = [&](const DetectProgress& p) {
    done.push_back(p.done);
    total = p.total;
    if (std::this_thread::get_id() != caller) other_thread = true;
    EXPECT_GE(p.eta_seconds, 0.0);
    EXPECT_GE(p.elapsed_seconds, 0.0);
  };
  const DetectDirResult a = detect_corners_in_dir(left_samples_dir(), kPattern, 1.0, one);
  const DetectDirResult b = detect_corners_in_dir(left_samples_dir(), kPattern, 1.0, two);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a.corners.size(), b.corners.size());
  for (std::size_t i = 0; i < a.corners.size(); ++i) {
    EXPECT_EQ(a.corners[i].name, b.corners[i].name);
    EXPECT_EQ(a.corners[i].pixels, b.corners[i].pixels);
  }
  EXPECT_FALSE(other_thread.load());
  EXPECT_EQ(total, static_cast<int>(kSampleNames.size()));
  ASSERT_EQ(done.size(), kSampleNames.size());
  for (std::size_t i = 0; i < done.size(); ++i) EXPECT_EQ(done[i], static_cast<int>(i + 1));
}

TEST(detect, BadImagesNeverCrash) {
  DetectedCorners corners;
  corners.name = "kept";
  EXPECT_FALSE(detect_chessboard(cv::Mat(), kPattern, &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)), kPattern, &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(40, 40, CV_32FC1, cv::Scalar(0.5)), kPattern, &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(40, 40, CV_8UC2, cv::Scalar(0)), kPattern, &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(480, 640, CV_8UC3, cv::Scalar(9, 9, 9)), kPattern, &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(480, 640, CV_8UC1), cv::Size(2, 2), &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(480, 640, CV_8UC1), cv::Size(-3, 5), &corners));
  EXPECT_FALSE(detect_chessboard(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), kPattern, nullptr));
  EXPECT_EQ(corners.name, "kept");
  EXPECT_TRUE(corners.pixels.empty());
}

TEST(detect, ColourAndSixteenBitImagesAreConverted) {
  ASSERT_TRUE(samples_present());
  const cv::Mat colour = cv::imread(sample_path("left03"), cv::IMREAD_COLOR);
  cv::Mat gray, gray16;
  cv::cvtColor(colour, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray16, CV_16U, 256.0);
  DetectedCorners from_colour, from_gray, from_16;
  ASSERT_TRUE(detect_chessboard(colour, kPattern, &from_colour, classic_options()));
  ASSERT_TRUE(detect_chessboard(gray, kPattern, &from_gray, classic_options()));
  ASSERT_TRUE(detect_chessboard(gray16, kPattern, &from_16, classic_options()));
  EXPECT_EQ(from_colour.pixels, from_gray.pixels);
  EXPECT_EQ(from_16.pixels, from_gray.pixels);
}

TEST(detect, CornerFilesReadBackExactly) {
  ASSERT_TRUE(samples_present());
  DetectedCorners corners;
  ASSERT_TRUE(detect_chessboard(read_gray("left04"), kPattern, &corners, classic_options()));
  corners.name = "left04.jpg";
  TempDir dir("write");
  const std::string out = dir.file("corners");  // created by write_corner_files()
  const std::vector<IoError> errors = write_corner_files(out, {corners});
  for (const auto& e : errors) ADD_FAILURE() << e.to_string();
  const CornerFileResult back = read_corner_file(out + "/left04.txt", 2.0);
  ASSERT_TRUE(back.ok()) << back.error->to_string();
  EXPECT_EQ(back.rows, 6);
  EXPECT_EQ(back.cols, 9);
  const View view = to_view(corners, 2.0);
  EXPECT_EQ(back.view.image_points, view.image_points);
  EXPECT_EQ(back.view.board_points, view.board_points);

  DetectedCorners twin = corners;
  twin.name = "left04.png";
  const std::vector<IoError> clash = write_corner_files(dir.file("clash"), {corners, twin});
  ASSERT_EQ(clash.size(), 1u);
  EXPECT_THAT(clash[0].message, HasSubstr("left04.jpg and left04.png"));
  EXPECT_FALSE(fs::exists(dir.file("clash/left04.txt")));
}

TEST(detect, NamesAndConversions) {
  EXPECT_EQ(corner_file_name("left01.jpg"), "left01.txt");
  EXPECT_EQ(corner_file_name("a.b.PNG"), "a.b.txt");
  EXPECT_STREQ(detector_name(ChessboardDetector::kAuto), "auto");
  EXPECT_STREQ(detector_name(ChessboardDetector::kSectorBased), "sb");
  EXPECT_STREQ(detector_name(ChessboardDetector::kClassic), "classic");
  DetectedCorners c;
  c.name = "x.png";
  c.rows = 2;
  c.cols = 3;
  for (int i = 0; i < 6; ++i) c.pixels.emplace_back(10.0 * i, 1.0 * i);
  const View view = to_view(c, 0.5);
  EXPECT_EQ(view.name, "x.png");
  ASSERT_EQ(view.board_points.size(), 6u);
  EXPECT_EQ(view.board_points[4], Eigen::Vector2d(0.5, 0.5));  // row 1, col 1
  EXPECT_EQ(view.image_points[4], Eigen::Vector2d(40.0, 4.0));
  const std::vector<GridCorner> grid = to_grid_corners(c);
  ASSERT_EQ(grid.size(), 6u);
  EXPECT_EQ(grid[5].row, 1);
  EXPECT_EQ(grid[5].col, 2);
  EXPECT_EQ(grid[5].pixel, Eigen::Vector2d(50.0, 5.0));
}

}  // namespace
}  // namespace camcalib
