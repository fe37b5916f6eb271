// OpenCV's image codecs, loaded on first use.
//
// libopencv_imgcodecs pulls in about 115 further shared libraries on Debian 12 (GDAL,
// HDF5, Poppler, DICOM and video codecs, ...). Linked normally, the dynamic loader maps
// and relocates all of them at every start of calib_app, about 0.2 s, even when it only
// reads corner files. The few entry points camcalib uses are therefore looked up with
// dlopen()/dlsym() the first time an image is read or written.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace camcalib::detail {

/// True when `name` ends in an image extension camcalib reads (.jpg .jpeg .png .bmp .tif
/// .tiff .pgm .ppm .pbm .pnm .webp .jp2, any case): the files of an image directory.
bool is_image_file_name(const std::string& name);

/// True when the codecs could be loaded; otherwise `*error` (if given) says why.
bool image_codecs_available(std::string* error = nullptr);

/// cv::imread; an empty Mat when the file cannot be read or the codecs cannot be loaded.
cv::Mat imread(const std::string& path, int flags);
/// cv::imdecode of the encoded file `bytes` (a 1 x N CV_8U row); an empty Mat when they
/// cannot be decoded or the codecs cannot be loaded. See image_read.h for the checks
/// to make first.
cv::Mat imdecode(const cv::Mat& bytes, int flags);
/// cv::imwrite; false on failure (also when the codecs cannot be loaded).
bool imwrite(const std::string& path, const cv::Mat& image,
             const std::vector<int>& params = {});
/// cv::imencode; false on failure (also when the codecs cannot be loaded).
bool imencode(const std::string& extension, const cv::Mat& image, std::vector<uchar>* bytes,
              const std::vector<int>& params = {});

}  // namespace camcalib::detail
