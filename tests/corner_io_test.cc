// Tests of the corner file parser (camcalib/io/corner_io.h, docs/formats.md).
#include "camcalib/io/corner_io.h"


#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/bad_corner_files.h"
#include "support/io_test_util.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;
using testing::write_text;

TEST(CornerIo, ReadsGridFileAndScalesBySquare) {
  TempDir tmp;
  write_text(tmp.file("v.txt"), "2,3\n0,0,10.5,20.25\n0,2,30,40\n1,1,50,60\n1,2,-7e-3,8e2\n");
  const CornerFileResult r = read_corner_file(tmp.file("v.txt"), 25.0);
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  EXPECT_EQ(r.format, CornerFormat::kGrid);
  EXPECT_EQ(r.rows, 2);
  EXPECT_EQ(r.cols, 3);
  EXPECT_EQ(r.view.name, "v.txt");
  ASSERT_EQ(r.view.board_points.size(), 4u);
  ASSERT_EQ(r.view.image_points.size(), 4u);
  // Board point of (row, col) is (col * square, row * square).
  EXPECT_EQ(r.view.board_points[1], Eigen::Vector2d(50.0, 0.0));
  EXPECT_EQ(r.view.board_points[2], Eigen::Vector2d(25.0, 25.0));
  EXPECT_EQ(r.view.image_points[0], Eigen::Vector2d(10.5, 20.25));
  EXPECT_EQ(r.view.image_points[3], Eigen::Vector2d(-7e-3, 8e2));
}

TEST(CornerIo, ReadsPointFileAndScalesBySquare) {
  TempDir tmp;
  write_text(tmp.file("p.csv"), "# X Y u v\n0 -0.5 63.439 405.577\n0.5 -0.5 92.463 407.456\n"
                                "1 1 1 1\n2 0 5 5\n");
  const CornerFileResult r = read_corner_file(tmp.file("p.csv"), 2.0);
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  EXPECT_EQ(r.format, CornerFormat::kPoints);
  ASSERT_EQ(r.view.board_points.size(), 4u);
  EXPECT_EQ(r.view.board_points[0], Eigen::Vector2d(0.0, -1.0));
  EXPECT_EQ(r.view.board_points[1], Eigen::Vector2d(1.0, -1.0));
  EXPECT_EQ(r.view.image_points[1], Eigen::Vector2d(92.463, 407.456));
}

TEST(CornerIo, AcceptsCommentsMixedSeparatorsCrlfAndBlankLines) {
  // The same four corners written in every accepted spelling.
  const std::string text =
      "# detected by hand\r\n"
      "\r\n"
      "   # indented comment\n"
      "2 , 2   # rows, cols\n"
      "0,0,1,2\n"
      "0 1 3 4\r\n"
      "\t1,\t0 ,5\t6\n"
      "\n"
      "1 ,1,  +7,8.0e0   \n";
  const CornerFileResult r = parse_corner_text("mixed.txt", text);
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  ASSERT_EQ(r.view.image_points.size(), 4u);
  EXPECT_EQ(r.view.image_points[0], Eigen::Vector2d(1, 2));
  EXPECT_EQ(r.view.image_points[1], Eigen::Vector2d(3, 4));
  EXPECT_EQ(r.view.image_points[2], Eigen::Vector2d(5, 6));
  EXPECT_EQ(r.view.image_points[3], Eigen::Vector2d(7, 8));
  EXPECT_EQ(r.view.board_points[2], Eigen::Vector2d(0, 1));
}

TEST(CornerIo, SkipsAUtf8ByteOrderMark) {
  const CornerFileResult r = parse_corner_text("bom.txt", "\xEF\xBB\xBF" "2,2\n0,0,1,1\n0,1,2,2\n"
                                                          "1,0,3,3\n1,1,4,4\n");
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  EXPECT_EQ(r.rows, 2);
  // Only at the start of the file: elsewhere it is junk.
  EXPECT_FALSE(parse_corner_text("bom.txt", "2,2\n\xEF\xBB\xBF" "0,0,1,1\n").ok());
}

TEST(CornerIo, MissingCornersAreAllowed) {
  const CornerFileResult r =
      parse_corner_text("partial.txt", "6,9\n0,0,1,1\n5,8,2,2\n3,4,3,3\n2,7,4,4\n");
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  EXPECT_EQ(r.view.image_points.size(), 4u);
  EXPECT_EQ(r.view.board_points[1], Eigen::Vector2d(8, 5));
}

using testing::BadFile;
using testing::bad_corner_files;

class CornerIoBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(CornerIoBadFile, IsAnErrorNamingFileAndLine) {
  const BadFile& bad = GetParam();
  TempDir tmp;
  const std::string path = tmp.file("bad.txt");
  write_text(path, bad.text);
  const CornerFileResult r = read_corner_file(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error->file, path);
  EXPECT_EQ(r.error->line, bad.line) << r.error->to_string();
  EXPECT_THAT(r.error->message, HasSubstr(bad.message));
  EXPECT_EQ(r.error->message.find('\n'), std::string::npos);
  EXPECT_TRUE(r.view.image_points.empty());
  // "FILE:LINE: what", or "FILE: what" for the file as a whole (there is no line 0).
  EXPECT_EQ(r.error->to_string(),
            path + (bad.line > 0 ? ":" + std::to_string(bad.line) : std::string()) + ": " +
                r.error->message);
}

INSTANTIATE_TEST_SUITE_P(FormatsDocumentErrors, CornerIoBadFile, ::testing::ValuesIn(bad_corner_files()),
                         [](const auto& info) { return std::string(info.param.label); });

TEST(CornerIo, UnreadableFileIsAnErrorOnLineZero) {
  TempDir tmp;
  const CornerFileResult missing = read_corner_file(tmp.file("none.txt"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error->line, 0);
  EXPECT_THAT(missing.error->message, HasSubstr("cannot open"));
  // No line number where there is none: "FILE: what", not "FILE:0: what".
  EXPECT_EQ(missing.error->to_string(), tmp.file("none.txt") + ": " + missing.error->message);
  std::filesystem::create_directory(tmp.file("dir.txt"));
  const CornerFileResult dir = read_corner_file(tmp.file("dir.txt"));
  ASSERT_FALSE(dir.ok());
  EXPECT_THAT(dir.error->message, HasSubstr("directory"));
}

// With the image size given, corners must lie on the image: -0.5 <= u <= width - 0.5 and
// -0.5 <= v <= height - 0.5, the edges included; one beyond is an error on its line.
TEST(CornerIo, CornersOutsideTheStatedImageAreAnErrorOnTheirLine) {
  CornerReadLimits limits;
  limits.image_width = 640;
  limits.image_height = 480;
  const std::string inside = "2,2\n0,0,-0.5,-0.5\n0,1,639.5,-0.5\n1,0,-0.5,479.5\n1,1,639.5,479.5\n";
  const CornerFileResult edges = parse_corner_text("edges.txt", inside, 1.0, limits);
  EXPECT_TRUE(edges.ok()) << edges.error->to_string();
  EXPECT_TRUE(parse_corner_text("edges.txt", inside).ok());  // No size, no check.
  const struct {
    const char* text;
    int line;
    const char* message;
  } cases[] = {
      {"2,2\n0,0,1,1\n0,1,639.5000001,1\n1,0,1,2\n1,1,2,2\n", 3,
       "corner (u, v) = (639.5000001, 1) is outside the image of 640 x 480 pixels "
       "(-0.5 <= u <= 639.5, -0.5 <= v <= 479.5)"},
      {"2,2\n0,0,1,1\n0,1,2,1\n# comment\n1,0,-0.50001,2\n1,1,2,2\n", 5, "(-0.50001, 2)"},
      {"0 0 1 1\n1 0 2 1\n0 1 1 480\n1 1 2 2\n", 3, "(1, 480) is outside the image"},
      {"0 0 1 1\n1 0 2 1\n0 1 1 -1\n1 1 2 2\n", 3, "(1, -1) is outside the image"},
  };
  for (const auto& c : cases) {
    const CornerFileResult r = parse_corner_text("v.txt", c.text, 1.0, limits);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.error->line, c.line) << c.text;
    EXPECT_THAT(r.error->message, HasSubstr(c.message));
    EXPECT_TRUE(r.view.image_points.empty());
    EXPECT_TRUE(parse_corner_text("v.txt", c.text).ok()) << c.text;  // Fine without a size.
  }
}

TEST(CornerIo, RefusesAHugeFileBeforeReadingIt) {
  TempDir tmp;
  const std::string path = tmp.file("huge.txt");
  write_text(path, "");
  std::filesystem::resize_file(path, 100u << 20);  // Sparse: 100 MB of zero bytes.
  const CornerFileResult r = read_corner_file(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error->line, 0);
  // The size in the message comes from fstat: refused before reading any of it.
  EXPECT_THAT(r.error->message, HasSubstr("file is 104857600 bytes, larger than the limit"));

  CornerReadLimits small;
  small.max_file_bytes = 10;
  write_text(tmp.file("small.txt"), "0 0 1 1\n1 0 2 2\n");
  EXPECT_FALSE(read_corner_file(tmp.file("small.txt"), 1.0, small).ok());
}

TEST(CornerIo, RejectsBadSquare) {
  for (const double square : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    const CornerFileResult r = parse_corner_text("s.txt", "0 0 1 1\n1 0 2 2\n0 1 3 3\n1 1 4 4\n",
                                                 square);
    EXPECT_FALSE(r.ok()) << square;
  }
}

TEST(CornerIo, GridAndPointFormatsGiveTheSameViewsAndCalibration) {
  testing::SyntheticOptions so;
  so.num_views = 6;
  so.noise_px = 0.3;
  so.square = 0.5;
  const testing::SyntheticScene scene =
      testing::make_scene(testing::default_synthetic_camera(), so);
  TempDir tmp;
  const std::string grid_dir = tmp.subdir("grid");
  const std::string point_dir = tmp.subdir("points");
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    const std::string name = "view" + std::to_string(i) + ".txt";
    write_text(grid_dir + "/" + name, testing::grid_text(scene.views[i], so.rows, so.cols, 0.5));
    write_text(point_dir + "/" + name, testing::point_text(scene.views[i], 0.5));
  }
  const CornerDirResult grid = read_corner_dir(grid_dir, 0.5);
  const CornerDirResult points = read_corner_dir(point_dir, 0.5);
  ASSERT_TRUE(grid.ok()) << grid.errors[0].to_string();
  ASSERT_TRUE(points.ok()) << points.errors[0].to_string();
  ASSERT_EQ(grid.views.size(), scene.views.size());
  ASSERT_EQ(points.views.size(), scene.views.size());
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    // Exactly the synthetic view: the writer's decimals read back to the same doubles.
    EXPECT_EQ(grid.views[i].board_points, scene.views[i].board_points);
    EXPECT_EQ(grid.views[i].image_points, scene.views[i].image_points);
    EXPECT_EQ(points.views[i].board_points, grid.views[i].board_points);
    EXPECT_EQ(points.views[i].image_points, grid.views[i].image_points);
  }
  CalibrationOptions options;
  options.num_threads = 1;
  const CalibrationResult a = calibrate(grid.views, options);
  const CalibrationResult b = calibrate(points.views, options);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_EQ(a.camera.params(), b.camera.params());
  EXPECT_EQ(a.rms_px, b.rms_px);
}

TEST(CornerIo, NaturalLess) {
  EXPECT_TRUE(natural_less("2.txt", "10.txt"));
  EXPECT_FALSE(natural_less("10.txt", "2.txt"));
  EXPECT_TRUE(natural_less("left9.txt", "left10.txt"));
  EXPECT_TRUE(natural_less("a.txt", "b.txt"));
  EXPECT_TRUE(natural_less("img2_3.txt", "img2_10.txt"));
  EXPECT_TRUE(natural_less("x.txt", "x1.txt"));
  EXPECT_TRUE(natural_less("99999999999999999999999.txt", "100000000000000000000000.txt"));
  // Equal as numbers: still a strict order, decided by the text.
  EXPECT_NE(natural_less("01.txt", "1.txt"), natural_less("1.txt", "01.txt"));
  EXPECT_FALSE(natural_less("5.txt", "5.txt"));
}

TEST(CornerIo, DirectoryIsReadInNaturalOrderAndOtherFilesAreNoted) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  const std::string four = "0 0 1 1\n1 0 2 2\n0 1 3 3\n1 1 4 4\n";
  for (const char* name : {"10.txt", "2.csv", "1.txt", "view20.txt", "view3.txt"}) {
    write_text(dir + "/" + name, four);
  }
  write_text(dir + "/readme.md", "not a view");
  write_text(dir + "/image.png", "");
  std::filesystem::create_directory(dir + "/sub.txt");
  const CornerDirResult r = read_corner_dir(dir);
  ASSERT_TRUE(r.ok()) << r.errors[0].to_string();
  std::vector<std::string> names;
  for (const View& v : r.views) names.push_back(v.name);
  EXPECT_EQ(names, (std::vector<std::string>{"1.txt", "2.csv", "10.txt", "view3.txt",
                                              "view20.txt"}));
  EXPECT_EQ(r.files[0], dir + "/1.txt");
  ASSERT_EQ(r.notes.size(), 3u);
  EXPECT_THAT(r.notes[0], HasSubstr("image.png"));
  EXPECT_THAT(r.notes[1], HasSubstr("readme.md"));
  EXPECT_THAT(r.notes[2], HasSubstr("sub.txt: not a regular file"));
}

TEST(CornerIo, DirectoryWithABadFileYieldsNoViewsUnlessSkipping) {
  TempDir tmp;
  const std::string dir = tmp.subdir("views");
  const std::string four = "0 0 1 1\n1 0 2 2\n0 1 3 3\n1 1 4 4\n";
  write_text(dir + "/a1.txt", four);
  write_text(dir + "/a2.txt", "0 0 1 1\n");
  write_text(dir + "/a3.txt", "0 0 nan 1\n");
  write_text(dir + "/a4.txt", four);
  std::filesystem::create_symlink(tmp.file("nowhere"), dir + "/a5.txt");
  const CornerDirResult strict = read_corner_dir(dir);
  ASSERT_EQ(strict.errors.size(), 3u);
  EXPECT_EQ(strict.errors[0].file, dir + "/a2.txt");
  EXPECT_EQ(strict.errors[1].file, dir + "/a3.txt");
  EXPECT_EQ(strict.errors[2].file, dir + "/a5.txt");  // A dangling link cannot be read.
  EXPECT_TRUE(strict.views.empty());

  CornerDirOptions skip;
  skip.skip_bad_views = true;
  const CornerDirResult lenient = read_corner_dir(dir, 1.0, skip);
  EXPECT_TRUE(lenient.ok());
  EXPECT_EQ(lenient.warnings.size(), 3u);
  ASSERT_EQ(lenient.views.size(), 2u);
  EXPECT_EQ(lenient.views[1].name, "a4.txt");
}

// The board's grid size, for the result files: the header every file shares, 0 when the
// headers differ or a file is in the point format.
TEST(CornerIo, DirectoryReportsTheGridAllItsFilesShare) {
  TempDir tmp;
  const std::string grid = "2,3\n0,0,1,1\n0,1,2,1\n1,0,1,2\n1,2,3,2\n";
  const std::string four = "0 0 1 1\n1 0 2 2\n0 1 3 3\n1 1 4 4\n";
  const std::string same = tmp.subdir("same");
  write_text(same + "/a.txt", grid);
  write_text(same + "/b.txt", grid);
  const CornerDirResult r = read_corner_dir(same);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.rows, 2);
  EXPECT_EQ(r.cols, 3);
  const std::string differ = tmp.subdir("differ");
  write_text(differ + "/a.txt", grid);
  write_text(differ + "/b.txt", "3,3\n0,0,1,1\n0,1,2,1\n1,0,1,2\n1,2,3,2\n");
  EXPECT_EQ(read_corner_dir(differ).rows, 0);
  EXPECT_EQ(read_corner_dir(differ).cols, 0);
  // Said, naming the first file that differs and its header's line, not taken for files in
  // the point format.
  const CornerDirResult differing = read_corner_dir(differ);
  ASSERT_TRUE(differing.ok());
  ASSERT_TRUE(differing.grid_mismatch.has_value());
  EXPECT_EQ(differing.grid_mismatch->to_string(),
            differ + "/b.txt:1: its grid header says 3,3 (rows,cols) but a.txt's says 2,3: the files "
                     "are of different boards, or a header is wrong");
  EXPECT_FALSE(r.grid_mismatch.has_value());
  const std::string mixed = tmp.subdir("mixed");
  write_text(mixed + "/a.txt", grid);
  write_text(mixed + "/b.txt", four);
  EXPECT_EQ(read_corner_dir(mixed).cols, 0);
  EXPECT_FALSE(read_corner_dir(mixed).grid_mismatch.has_value());
  const std::string points = tmp.subdir("points");
  write_text(points + "/a.txt", four);
  EXPECT_EQ(read_corner_dir(points).cols, 0);
  // A skipped bad file does not count.
  write_text(same + "/c.txt", "9,9\n0,0,1,1\n");
  CornerDirOptions skip;
  skip.skip_bad_views = true;
  const CornerDirResult skipped = read_corner_dir(same, 1.0, skip);
  ASSERT_EQ(skipped.warnings.size(), 1u);
  EXPECT_EQ(skipped.cols, 3);
  EXPECT_EQ(read_corner_dir(same).cols, 0);  // Not skipping: no views, no grid.
}

TEST(CornerIo, DirectoryErrors) {
  TempDir tmp;
  const CornerDirResult missing = read_corner_dir(tmp.file("nope"));
  ASSERT_EQ(missing.errors.size(), 1u);
  EXPECT_EQ(missing.errors[0].line, 0);
  EXPECT_THAT(missing.errors[0].message, HasSubstr("cannot read directory"));
  write_text(tmp.file("file.txt"), "x");
  EXPECT_THAT(read_corner_dir(tmp.file("file.txt")).errors.at(0).message,
              HasSubstr("not a directory"));
  const CornerDirResult empty = read_corner_dir(tmp.subdir("empty"));
  ASSERT_EQ(empty.errors.size(), 1u);
  EXPECT_THAT(empty.errors[0].message, HasSubstr("no .txt or .csv"));
}

TEST(CornerIo, GridWriterRoundTripsExactly) {
  TempDir tmp;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pixel(-5.0, 4000.0);
  std::vector<GridCorner> corners;
  for (int row = 0; row < 6; ++row) {
    for (int col = 0; col < 9; ++col) {
      if ((row + col) % 7 == 3) continue;  // Some corners missing.
      corners.push_back({row, col, Eigen::Vector2d(pixel(rng), pixel(rng))});
    }
  }
  corners.push_back({0, 3, Eigen::Vector2d(0.1 + 0.2, 1.0 / 3.0)});  // (0, 3) was skipped above.
  const std::string path = tmp.file("left01.txt");
  ASSERT_TRUE(write_grid_corner_file(path, 6, 9, corners).ok());
  const CornerFileResult r = read_corner_file(path, 2.0);
  ASSERT_TRUE(r.ok()) << r.error->to_string();
  EXPECT_EQ(r.rows, 6);
  EXPECT_EQ(r.cols, 9);
  ASSERT_EQ(r.view.image_points.size(), corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    EXPECT_EQ(r.view.image_points[i], corners[i].pixel) << i;  // Bit-exact.
    EXPECT_EQ(r.view.board_points[i], Eigen::Vector2d(2.0 * corners[i].col, 2.0 * corners[i].row));
  }
  // Nothing but the file itself: the temporary was renamed.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path()),
                          std::filesystem::directory_iterator()),
            1);
}

TEST(CornerIo, GridWriterRefusesWhatTheReaderWouldRejectAndWritesNothing) {
  TempDir tmp;
  const std::string path = tmp.file("c.txt");
  const Eigen::Vector2d p(1, 2);
  EXPECT_FALSE(write_grid_corner_file(path, 0, 9, {}).ok());
  EXPECT_FALSE(write_grid_corner_file(path, 6, 9, {{6, 0, p}}).ok());
  EXPECT_FALSE(write_grid_corner_file(path, 6, 9, {{0, 0, p}, {0, 0, p}}).ok());
  EXPECT_FALSE(write_grid_corner_file(path, 6, 9, {{0, 0, Eigen::Vector2d(NAN, 1)}}).ok());
  EXPECT_FALSE(std::filesystem::exists(path));
  const IoStatus no_dir = write_grid_corner_file(tmp.file("no/such/dir.txt"), 6, 9, {{0, 0, p}});
  ASSERT_FALSE(no_dir.ok());
  EXPECT_THAT(no_dir.error->message, HasSubstr("No such file or directory"));
}

// Random damage to a valid file must give a result or an error, never a crash or a hang;
// and a file that parses must hold only finite, bounded numbers.
TEST(CornerIo, SurvivesRandomlyDamagedInput) {
  const std::string valid = "# view\n6,9\n0,0,244.4052734375,94.13685607910156\n"
                            "0,1,274.39471435546875,92.2105712890625\n1,0,3e2,4.5\n1,1,5,6\n";
  std::mt19937 rng(42);
  const std::string alphabet = std::string("0123456789,.-+eE#xnaif \t\r\n", 26) + '\0' + '\xff';
  int parsed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = valid;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % (text.size() + 1);
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0: text.insert(text.begin() + at, c); break;
        case 1: if (at < text.size()) text.erase(at, 1); break;
        default: if (at < text.size()) text[at] = c; break;
      }
    }
    const CornerFileResult r = parse_corner_text("fuzz.txt", text);
    if (!r.ok()) {
      EXPECT_GE(r.error->line, 0);
      EXPECT_EQ(r.error->message.find('\n'), std::string::npos);
      continue;
    }
    ++parsed;
    EXPECT_GE(r.view.image_points.size(), 4u);
    for (const auto& p : r.view.image_points) {
      EXPECT_TRUE(p.allFinite());
      EXPECT_LE(p.cwiseAbs().maxCoeff(), 1e12);
    }
  }
  EXPECT_GT(parsed, 0);  // The damage is mild enough that some files still parse.
}

// 10,000 corner files of a 6 x 9 board are all read, in natural order. How long that
// takes is measured by bench/input_bench.cc (a speed target is never a timed test).
TEST(CornerIo, ReadsTenThousandFiles) {
  TempDir tmp;
  const std::string dir = tmp.subdir("many");
  std::string text = "6,9\n";
  for (int row = 0; row < 6; ++row) {
    for (int col = 0; col < 9; ++col) {
      text += std::to_string(row) + "," + std::to_string(col) + "," +
              testing::exact(100.0 + col * 31.123456789 + row * 0.1) + "," +
              testing::exact(50.0 + row * 29.98765432 - col * 0.2) + "\n";
    }
  }
  constexpr int kFiles = 10000;
  for (int i = 0; i < kFiles; ++i) {
    std::ofstream(dir + "/view" + std::to_string(i) + ".txt") << text;
  }
  const CornerDirResult r = read_corner_dir(dir, 25.0);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.views.size(), static_cast<std::size_t>(kFiles));
  EXPECT_EQ(r.views[9].name, "view9.txt");
  EXPECT_EQ(r.views[10].name, "view10.txt");
}

}  // namespace
}  // namespace camcalib
