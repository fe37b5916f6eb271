// calibrate() with or without its diagnostics (pipeline/diagnostics.h): a rig calibrates
// each camera alone first and says what looks wrong about the joint fit, not the solo one.
#pragma once

#include <vector>

#include "camcalib/calibrate.h"

namespace camcalib::detail {

/// calibrate(views, options), with add_diagnostics() only when `diagnose`.
CalibrationResult calibrate_camera(const std::vector<View>& views,
                                   const CalibrationOptions& options, bool diagnose);

}  // namespace camcalib::detail
