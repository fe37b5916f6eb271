// Internals of rig_report.cc that its tests reach (not installed).
#pragma once

#include <vector>

namespace camcalib::detail {
/// The tick values of an axis over [lo, hi]: the multiples of a step of 1, 2 or 5 x 10^k
/// that gives about `target` intervals, in increasing order (empty unless lo < hi).
std::vector<double> axis_ticks(double lo, double hi, int target);
}  // namespace camcalib::detail
