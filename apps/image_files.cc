#include "image_files.h"

#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "camcalib/io/detect.h"

namespace camcalib::app {

namespace {

bool has_glob_characters(const std::string& text) {
  return text.find_first_of("*?[") != std::string::npos;
}

}  // namespace

ImageFiles resolve_images(const std::vector<std::string>& images) {
  ImageFiles files;
  std::error_code ec;
  if (images.size() == 1 && std::filesystem::is_directory(images[0], ec)) {
    files.directory = true;
    return files;
  }
  if (images.size() == 1 && has_glob_characters(images[0]) &&
      !std::filesystem::exists(images[0], ec)) {
    const std::string& pattern = images[0];
    glob_t matches{};
    const int status = ::glob(pattern.c_str(), 0, nullptr, &matches);
    std::vector<std::string> paths;
    for (std::size_t i = 0; status == 0 && i < matches.gl_pathc; ++i) paths.emplace_back(matches.gl_pathv[i]);
    ::globfree(&matches);
    if (status == GLOB_NOMATCH || (status == 0 && paths.empty())) {
      files.error = IoError{pattern, 0, "no file matches the pattern"};
      return files;
    }
    if (status != 0) {
      files.error = IoError{pattern, 0, "cannot expand the pattern (a directory cannot be read)"};
      return files;
    }
    std::sort(paths.begin(), paths.end(), natural_less);
    for (const std::string& path : paths) {
      std::error_code status_ec;
      if (!std::filesystem::is_regular_file(path, status_ec)) continue;  // As in a directory.
      if (is_image_file_name(path)) {
        files.paths.push_back(path);
      } else {
        files.notes.push_back(path + ": not an image file by its extension; not read");
      }
    }
    if (files.paths.empty()) {
      files.error = IoError{pattern, 0, "no image file (.jpg, .png, .bmp, .tif, .pgm, ...) matches the pattern"};
    }
    return files;
  }
  // A single name that is not an image file is meant as a directory: say what is wrong
  // with it as such ("cannot read the directory: No such file or directory").
  if (images.size() == 1 && !is_image_file_name(images[0])) {
    files.directory = true;
    return files;
  }
  files.paths = images;
  return files;
}

}  // namespace camcalib::app
