// calib_app rig: the cameras of a rig and the poses between them; calib_app rectify: a
// stereo pair's images rectified (docs/calib_app.md, "rig", "rectify").
#pragma once

#include <string>

namespace camcalib::app {

/// Runs `calib_app rig ARGS...`; argv[0] is "rig". Returns the exit code. `docs`: where
/// --help sends the reader for the documentation.
int run_rig(int argc, char** argv, const std::string& docs);
/// Runs `calib_app rectify ARGS...`; argv[0] is "rectify". Returns the exit code.
int run_rectify(int argc, char** argv, const std::string& docs);

}  // namespace camcalib::app
