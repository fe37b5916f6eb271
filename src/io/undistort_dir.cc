// Undistortion of a directory of images (undistort_dir.h): one set of maps, images on a
// few worker threads, progress reported on the calling thread.
#include "camcalib/io/undistort_dir.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>  // The IMREAD_* flags; the functions via image_codecs.h.

#include "image_codecs.h"

#include "camcalib/io/corner_io.h"
#include "camcalib/io/result_io.h"
#include "file_util.h"

namespace camcalib {
namespace {

namespace fs = std::filesystem;

cv::Mat read_image(const std::string& path) {
  try {
    // IMREAD_UNCHANGED keeps 16-bit and grey images as they are; no EXIF rotation, as in
    // detection, since the calibration is of the sensor's pixel grid.
    return detail::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const std::exception&) {
    return cv::Mat();
  }
}

enum class Outcome { kUnreadable, kWrongSize, kWriteFailed, kWritten };

struct ImageJob {
  Outcome outcome = Outcome::kUnreadable;
  cv::Size size;
  std::string message;  // For kWriteFailed.
};

ImageJob undistort_one(const std::string& in_path, const std::string& out_path,
                       const UndistortMaps& maps, const cv::Mat& preloaded) {
  ImageJob job;
  const cv::Mat image = preloaded.empty() ? read_image(in_path) : preloaded;
  if (image.empty()) return job;
  job.size = image.size();
  if (job.size != maps.source_size) {
    job.outcome = Outcome::kWrongSize;
    return job;
  }
  cv::Mat undistorted;
  std::vector<uchar> bytes;
  try {
    if (!remap_image(image, maps, &undistorted, &job.message)) {
      job.outcome = Outcome::kWriteFailed;
      return job;
    }
    std::vector<int> params;
    const std::string ext = detail::lower_extension(out_path);
    if (ext == ".jpg" || ext == ".jpeg") params = {cv::IMWRITE_JPEG_QUALITY, 95};
    if (!detail::imencode(ext, undistorted, &bytes, params)) {
      job.outcome = Outcome::kWriteFailed;
      job.message = "cannot encode the image as " + ext;
      return job;
    }
  } catch (const std::exception& e) {  // cv::Exception: an encoder refusing the depth
    job.outcome = Outcome::kWriteFailed;
    job.message = e.what();
    return job;
  }
  const IoStatus status =
      detail::write_file_atomically(out_path, std::string(bytes.begin(), bytes.end()));
  if (!status.ok()) {
    job.outcome = Outcome::kWriteFailed;
    job.message = status.error->message;
    return job;
  }
  job.outcome = Outcome::kWritten;
  return job;
}

// What the camera files say about where they come from.
std::string camera_note(const Camera& camera, const UndistortOptions& options) {
  std::ostringstream note;
  note << "the camera of images undistorted from a " << camera.model_name() << " camera";
  if (options.fov_deg != 0.0) {
    note << ", pinhole view of a " << options.fov_deg << " degree horizontal field of view";
  } else {
    note << ", new camera matrix by alpha " << options.alpha
         << (options.square_pixels ? " with square pixels" : "");
  }
  return note.str();
}

// Writes the camera of the undistorted images as JSON and YAML into `out_dir`.
void write_camera_files(const Camera& camera, const UndistortOptions& options, cv::Size size,
                        const std::string& out_dir, UndistortDirResult* result) {
  const std::string note = camera_note(camera, options);
  for (const auto& [name, format] : {std::pair{kUndistortedCameraJson, ResultFormat::kJson},
                                     std::pair{kUndistortedCameraYaml, ResultFormat::kOpenCv}}) {
    const std::string path = (fs::path(out_dir) / name).string();
    std::string text;
    IoStatus status = format_pinhole_camera(format, result->intrinsics, size.width,
                                            size.height, note, &text);
    if (status.ok()) status = detail::write_file_atomically(path, text);
    if (!status.ok()) {
      result->errors.push_back({path, 0, "cannot write the camera of the undistorted images: " +
                                             status.error->message});
      continue;
    }
    result->camera_files.push_back(path);
  }
}

}  // namespace

bool list_image_files(const std::string& dir, std::vector<std::string>* names,
                      std::vector<std::string>* ignored, IoError* error) {
  names->clear();
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  for (const fs::directory_iterator end; !ec && it != end; it.increment(ec)) {
    std::error_code status_ec;
    if (!it->is_regular_file(status_ec)) continue;
    const std::string name = it->path().filename().string();
    // The same images detect_corners_in_dir() reads, so that the copies are of the images
    // that were calibrated from.
    if (detail::is_image_file_name(name)) {
      names->push_back(name);
    } else if (ignored) {
      ignored->push_back(name);
    }
  }
  if (ec) {
    *error = {dir, 0, "cannot read the directory: " + ec.message()};
    return false;
  }
  std::sort(names->begin(), names->end(), natural_less);
  if (ignored) std::sort(ignored->begin(), ignored->end(), natural_less);
  return true;
}

UndistortDirResult undistort_images_in_dir(const Camera& camera, const std::string& in_dir,
                                           const std::string& out_dir,
                                           const UndistortDirOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> names, ignored;
  IoError error;
  UndistortDirResult result;
  if (!list_image_files(in_dir, &names, &ignored, &error)) {
    result.errors.push_back(error);
  } else if (names.empty()) {
    result.errors.push_back({in_dir, 0,
                             "no image files (.jpg, .png, .bmp, .tif, .pgm, ...)" +
                                 detail::subdirectories_hint(in_dir, detail::is_image_file_name)});
  }
  if (!result.errors.empty()) {
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  }
  std::vector<std::string> paths;
  for (const std::string& name : names) paths.push_back((fs::path(in_dir) / name).string());
  result = undistort_image_files(camera, paths, in_dir, out_dir, options);
  for (const std::string& name : ignored) {
    result.notes.push_back((fs::path(in_dir) / name).string() + ": not an image file by its extension; not read");
  }
  return result;
}

UndistortDirResult undistort_image_files(const Camera& camera, const std::vector<std::string>& in_paths,
                                         const std::string& source, const std::string& out_dir,
                                         const UndistortDirOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  UndistortDirResult result;
  const auto finish = [&]() -> UndistortDirResult {
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return std::move(result);
  };
  const std::string& in_dir = source;  // What the messages about all the images name.
  if (in_paths.empty()) {
    result.errors.push_back({source, 0, "no image files to undistort"});
    return finish();
  }
  // Files the caller named: one that is not there, or is a directory, is an error (the
  // copies would silently be fewer than asked for, as detect_corners_in_files() says); an
  // unreadable one is skipped, as in a directory.
  for (const std::string& path : in_paths) {
    std::error_code status_ec;
    const fs::file_status status = fs::status(path, status_ec);
    if (status_ec || !fs::exists(status)) {
      result.errors.push_back({path, 0, "cannot read: " + (status_ec ? status_ec.message() : std::string("no such file"))});
    } else if (fs::is_directory(status)) {
      result.errors.push_back({path, 0, "is a directory: give one directory alone, or image files"});
    } else if (!fs::is_regular_file(status)) {
      result.errors.push_back({path, 0, "not a regular file"});
    }
  }
  if (!result.errors.empty()) return finish();
  // Each copy takes its image's file name: two images of one name would overwrite each
  // other's copy.
  std::vector<std::string> names, out_paths;
  for (const std::string& path : in_paths) {
    const std::string name = fs::path(path).filename().string();
    const auto same = std::find(names.begin(), names.end(), name);
    if (same != names.end()) {
      result.errors.push_back({path, 0, "has the file name of " + in_paths[same - names.begin()] +
                                            ": their undistorted copies in " + out_dir +
                                            " would have one name; undistort them into two --out "
                                            "directories"});
      return finish();
    }
    names.push_back(name);
    out_paths.push_back((fs::path(out_dir) / name).string());
  }
  result.num_images = static_cast<int>(names.size());

  // The size the maps are for: the calibration's, or the first readable image's (which
  // is then not read twice).
  cv::Mat first;
  std::size_t first_index = names.size();
  cv::Size size(camera.image_width(), camera.image_height());
  if (size.width <= 0 || size.height <= 0) {
    for (std::size_t i = 0; i < names.size() && first.empty(); ++i) {
      first = read_image(in_paths[i]);
      first_index = i;
    }
    if (first.empty()) {
      result.errors.push_back({in_dir, 0, "none of the " + std::to_string(names.size()) +
                                              " image files can be read"});
      return finish();
    }
    size = first.size();
  }
  result.image_size = size;
  const UndistortMaps maps = build_undistort_maps(camera, size, options.undistort);
  if (!maps.ok()) {
    result.errors.push_back({in_dir, 0, "cannot undistort: " + maps.message});
    return finish();
  }
  // Only now, so that a camera that cannot be undistorted as asked leaves no directory.
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) {
    result.errors.push_back({out_dir, 0, "cannot create the output directory" +
                                             (ec ? ": " + ec.message() : std::string())});
    return finish();
  }
  for (const std::string& path : in_paths) {
    const fs::path parent = fs::path(path).parent_path();
    if (fs::equivalent(parent.empty() ? fs::path(".") : parent, out_dir, ec)) {
      result.errors.push_back({out_dir, 0, "is the input directory: the undistorted copies would "
                                           "replace the images; give another --out"});
      return finish();
    }
  }
  result.intrinsics = maps.intrinsics;
  result.valid_roi = maps.valid_roi;
  result.fov_deg = 2.0 * std::atan(0.5 * maps.size.width / maps.intrinsics.fx) * 180.0 / M_PI;

  // Workers take images in turn; each result lands in its own slot, and the calling thread
  // reports them as they finish.
  const std::size_t n = names.size();
  std::vector<ImageJob> jobs(n);
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::condition_variable cv_done;
  std::deque<std::size_t> done_queue;
  const auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) {
      jobs[i] = undistort_one(in_paths[i], out_paths[i], maps, i == first_index ? first : cv::Mat());
      {
        std::lock_guard<std::mutex> lock(mutex);
        done_queue.push_back(i);
      }
      cv_done.notify_one();
    }
  };
  unsigned wanted = options.num_threads > 0 ? unsigned(options.num_threads)
                                            : std::max(1u, std::thread::hardware_concurrency());
  wanted = std::min<unsigned>(wanted, unsigned(n));
  std::vector<std::thread> threads;
  try {
    for (unsigned t = 0; t < wanted; ++t) threads.emplace_back(work);
  } catch (const std::system_error&) {
    // Fewer threads than asked: those started do the work, or this thread below.
  }
  if (threads.empty()) work();
  for (std::size_t count = 1; count <= n; ++count) {
    std::size_t i;
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv_done.wait(lock, [&] { return !done_queue.empty(); });
      i = done_queue.front();
      done_queue.pop_front();
    }
    if (options.progress) {
      DetectProgress p;
      p.done = int(count);
      p.total = int(n);
      p.name = names[i];
      p.found = jobs[i].outcome == Outcome::kWritten;
      p.elapsed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      p.eta_seconds = p.elapsed_seconds / double(count) * double(n - count);
      options.progress(p);
    }
  }
  for (std::thread& t : threads) t.join();

  int readable = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const ImageJob& job = jobs[i];
    switch (job.outcome) {
      case Outcome::kUnreadable:
        result.warnings.push_back({in_paths[i], 0, "cannot read the image (not an image, or damaged); skipped"});
        break;
      case Outcome::kWrongSize:
        ++readable;
        result.warnings.push_back(
            {in_paths[i], 0, "the image is " + std::to_string(job.size.width) + " x " +
                                 std::to_string(job.size.height) + " pixels but the calibration is for " +
                                 std::to_string(size.width) + " x " + std::to_string(size.height) +
                                 "; skipped"});
        break;
      case Outcome::kWriteFailed:
        ++readable;
        result.warnings.push_back({out_paths[i], 0, "cannot write the undistorted image: " + job.message});
        break;
      case Outcome::kWritten:
        ++readable;
        result.written.push_back(out_paths[i]);
        break;
    }
  }
  if (readable == 0) {
    result.errors.push_back({in_dir, 0, "none of the " + std::to_string(n) + " image files can be read"});
  } else if (result.written.empty()) {
    result.errors.push_back({in_dir, 0, "no image was undistorted (see the warnings)"});
  } else if (options.write_camera_files) {
    write_camera_files(camera, options.undistort, maps.size, out_dir, &result);
  }
  return finish();
}

}  // namespace camcalib
