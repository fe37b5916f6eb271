// extract_corners: detects a chessboard in every image of a directory and writes one
// grid-format corner file per image that holds one (docs/formats.md). This is how
// data/left/ was made (data/README.md):
//
//   extract_corners --images third_party/opencv-samples --pattern 9x6
//                   --detector classic --output data/left        (one command line)
//
// Only flags to library calls and results to text: the work is camcalib_io's
// detect_corners_in_dir() and write_corner_files().
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "camcalib/io/detect.h"

namespace {

// "9x6" -> (9, 6); false on anything else.
bool parse_pattern(const std::string& text, cv::Size* pattern) {
  int cols = 0, rows = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3) return false;
  if (x != 'x' && x != 'X') return false;
  *pattern = cv::Size(cols, rows);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Detect chessboard corners in a directory of images and write grid corner files"};
  std::string images_dir, output_dir, pattern_text = "9x6", detector_text = "auto";
  int threads = 0;
  bool quiet = false;
  app.add_option("--images", images_dir, "Directory of images")->required();
  app.add_option("--output", output_dir, "Directory for the corner files (created)")->required();
  app.add_option("--pattern", pattern_text, "Inner corners, COLSxROWS")->capture_default_str();
  app.add_option("--detector", detector_text, "auto (classic on a reduced image, SB where its board fails the check), sb or classic")
      ->check(CLI::IsMember({"auto", "sb", "classic"}))
      ->capture_default_str();
  app.add_option("--threads", threads, "Worker threads, 0: all cores")->capture_default_str();
  app.add_flag("--quiet,-q", quiet, "Print errors only");
  CLI11_PARSE(app, argc, argv);

  cv::Size pattern;
  if (!parse_pattern(pattern_text, &pattern)) {
    std::cerr << "extract_corners: --pattern must be COLSxROWS, e.g. 9x6, not '" << pattern_text
              << "'\n";
    return 2;
  }
  camcalib::DetectOptions options;
  options.detector = detector_text == "sb"        ? camcalib::ChessboardDetector::kSectorBased
                     : detector_text == "classic" ? camcalib::ChessboardDetector::kClassic
                                                  : camcalib::ChessboardDetector::kAuto;
  options.num_threads = threads;

  const camcalib::DetectDirResult found =
      camcalib::detect_corners_in_dir(images_dir, pattern, 1.0, options);
  if (!quiet) {
    for (const auto& note : found.notes) std::cout << "note: " << note << "\n";
  }
  for (const auto& w : found.warnings) std::cerr << "warning: " << w.to_string() << "\n";
  for (const auto& e : found.errors) std::cerr << "error: " << e.to_string() << "\n";
  if (!found.ok()) return 1;

  const auto write_errors = camcalib::write_corner_files(output_dir, found.corners);
  for (const auto& e : write_errors) std::cerr << "error: " << e.to_string() << "\n";
  if (!write_errors.empty()) return 1;
  if (!quiet) {
    for (const auto& c : found.corners) {
      std::cout << c.name << " -> " << camcalib::corner_file_name(c.name) << " ("
                << c.pixels.size() << " corners, " << camcalib::detector_name(c.detector)
                << (c.reoriented ? ", renumbered" : "") << ")\n";
    }
    std::cout << found.corners.size() << " of " << found.num_images << " images hold a "
              << pattern.width << " x " << pattern.height << " board; " << found.image_width
              << " x " << found.image_height << " pixels; " << found.seconds << " s\n";
  }
  return 0;
}
