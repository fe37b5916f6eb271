// calib_app rig: the cameras of a rig and the poses between them (docs/calib_app.md, "rig").
#pragma once

namespace camcalib::app {

/// Runs `calib_app rig ARGS...`; argv[0] is "rig". Returns the exit code.
int run_rig(int argc, char** argv);

}  // namespace camcalib::app
