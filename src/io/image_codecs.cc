#include "image_codecs.h"

#include "file_util.h"

#include <dlfcn.h>

#include <mutex>

#include <opencv2/core/version.hpp>

namespace camcalib::detail {
namespace {

// The signatures of the entry points, as declared in opencv2/imgcodecs.hpp (4.x).
using ImreadFn = cv::Mat (*)(const std::string&, int);
using ImwriteFn = bool (*)(const std::string&, cv::InputArray, const std::vector<int>&);
using ImencodeFn = bool (*)(const std::string&, cv::InputArray, std::vector<uchar>&,
                            const std::vector<int>&);
using ImdecodeFn = cv::Mat (*)(cv::InputArray, int);

struct Codecs {
  ImreadFn imread = nullptr;
  ImwriteFn imwrite = nullptr;
  ImencodeFn imencode = nullptr;
  ImdecodeFn imdecode = nullptr;
  std::string error;
};

// "libopencv_imgcodecs.so.406" for OpenCV 4.6: the library this build was compiled against.
std::string library_name() {
  const int minor = CV_VERSION_MINOR;
  return "libopencv_imgcodecs.so." + std::to_string(CV_VERSION_MAJOR) + (minor < 10 ? "0" : "") +
         std::to_string(minor);
}

const Codecs& codecs() {
  static Codecs loaded;
  static std::once_flag once;
  std::call_once(once, [] {
    const std::string name = library_name();
    void* handle = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      loaded.error = "cannot load OpenCV's image codecs (" + name + "): " + (why ? why : "");
      return;
    }
    // Itanium C++ ABI names (GCC and clang on Linux) of the functions above.
    loaded.imread = reinterpret_cast<ImreadFn>(
        dlsym(handle, "_ZN2cv6imreadERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEEi"));
    loaded.imwrite = reinterpret_cast<ImwriteFn>(dlsym(
        handle,
        "_ZN2cv7imwriteERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_11_"
        "InputArrayERKSt6vectorIiSaIiEE"));
    loaded.imencode = reinterpret_cast<ImencodeFn>(dlsym(
        handle,
        "_ZN2cv8imencodeERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_11_"
        "InputArrayERSt6vectorIhSaIhEERKSB_IiSaIiEE"));
    loaded.imdecode = reinterpret_cast<ImdecodeFn>(dlsym(handle, "_ZN2cv8imdecodeERKNS_11_InputArrayEi"));
    if (!loaded.imread || !loaded.imwrite || !loaded.imencode || !loaded.imdecode) {
      loaded.error = "OpenCV's image codecs (" + name + ") lack imread/imwrite/imencode/imdecode";
      loaded.imread = nullptr;
      loaded.imwrite = nullptr;
      loaded.imencode = nullptr;
      loaded.imdecode = nullptr;
    }
    // The handle stays open for the life of the process.
  });
  return loaded;
}

}  // namespace

bool is_image_file_name(const std::string& name) {
  static const char* const kExtensions[] = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff",
                                            ".pgm", ".ppm",  ".pbm", ".pnm", ".webp", ".jp2"};
  const std::string ext = lower_extension(name);
  for (const char* e : kExtensions) {
    if (ext == e) return true;
  }
  return false;
}

bool image_codecs_available(std::string* error) {
  const Codecs& c = codecs();
  if (error != nullptr) *error = c.error;
  return c.imread != nullptr;
}

cv::Mat imread(const std::string& path, int flags) {
  const Codecs& c = codecs();
  if (c.imread == nullptr) return cv::Mat();
  try {
    return c.imread(path, flags);
  } catch (const std::exception&) {  // cv::Exception is one; decoders may throw on junk
    return cv::Mat();
  }
}

cv::Mat imdecode(const cv::Mat& bytes, int flags) {
  const Codecs& c = codecs();
  if (c.imdecode == nullptr) return cv::Mat();
  try {
    return c.imdecode(bytes, flags);
  } catch (const std::exception&) {  // cv::Exception is one; decoders may throw on junk
    return cv::Mat();
  }
}

bool imwrite(const std::string& path, const cv::Mat& image, const std::vector<int>& params) {
  const Codecs& c = codecs();
  if (c.imwrite == nullptr) return false;
  try {
    return c.imwrite(path, image, params);
  } catch (const std::exception&) {  // cv::Exception is one; decoders may throw on junk
    return false;
  }
}

bool imencode(const std::string& extension, const cv::Mat& image, std::vector<uchar>* bytes,
              const std::vector<int>& params) {
  const Codecs& c = codecs();
  if (c.imencode == nullptr) return false;
  try {
    return c.imencode(extension, image, *bytes, params);
  } catch (const std::exception&) {  // cv::Exception is one; decoders may throw on junk
    return false;
  }
}

}  // namespace camcalib::detail
