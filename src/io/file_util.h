// Internals of camcalib::io shared by the readers and writers: atomic file replacement,
// exact number formatting, bounded file reading, and quoting of untrusted text.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "camcalib/io/io_error.h"

namespace camcalib {
class Camera;
}

namespace camcalib::detail {

/// When `camera` has a non-zero skew: appends to `warnings` (if not null) that the
/// `format` ("OpenCV", "ROS", "OpenCV stereo") file holds it but OpenCV's functions and
/// ROS ignore it.
void add_skew_warning(const Camera& camera, const char* format, std::vector<std::string>* warnings);

/// Writes `contents` to a new temporary file next to `path`, then renames it over `path`,
/// so that readers see the old file or the whole new one, and a failure (disk full, no
/// such directory) leaves no partial output. The temporary is removed on failure.
IoStatus write_file_atomically(const std::string& path, const std::string& contents);

/// Reads a whole file into `*text`, refusing files larger than `max_bytes` before
/// allocating for them. Errors have line 0.
IoStatus read_file_bounded(const std::string& path, std::uint64_t max_bytes, std::string* text);

/// For a directory that holds none of the files wanted: ", but its subdirectories A, B
/// do: pass one of them" when some of its subdirectories (one level down) hold a regular
/// file whose name `wanted` accepts, else "". At most 5 names are listed ("A, B, C, D, E
/// and 3 more"), in natural order; at most 1000 subdirectories and 10000 entries in each
/// are looked at, so that a huge tree costs a bounded time.
std::string subdirectories_hint(const std::string& dir,
                                const std::function<bool(const std::string&)>& wanted);

/// The shortest decimal that reads back (strtod, std::from_chars, cv::FileStorage) to
/// exactly `value`; "nan" / "inf" / "-inf" for non-finite values.
std::string format_double(double value);

/// `text` made safe for a one-line message: non-printable bytes become \xNN and long
/// text is cut to `max_chars` with "..." (hostile input must not garble stderr).
std::string printable(std::string_view text, std::size_t max_chars = 40);

/// The lower-case extension of `path` including the dot (".json"), or "".
std::string lower_extension(const std::string& path);

}  // namespace camcalib::detail
