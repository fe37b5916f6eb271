// Step 2 of Zhang's method: the intrinsics in closed form from the homographies
// Internal to camcalib (src/, not installed); users call calibrate() (camcalib/calibrate.h).
// (Zhang 2000, section 3.1 and Appendix B; docs/method.md for the corrected B = A^-T A^-1).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace camcalib {

struct IntrinsicsInitResult {
  bool ok = false;
  std::string problem;  ///< Why the data do not determine the camera, when !ok.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
};

/// Closed-form intrinsics. Zero skew needs at least 2 homographies, free skew 3. With a
/// known principal point (`principal_point` not null; zero skew only) one view suffices.
/// `pixel_scale` (e.g. the image width; 0: from the homographies) conditions the system.
/// Fails, never returns NaN, when the views are all parallel (or differ only by a
/// rotation about the optical axis) or the solution is not a real camera.
IntrinsicsInitResult intrinsics_closed_form(const std::vector<Eigen::Matrix3d>& homographies,
                                            bool estimate_skew,
                                            const Eigen::Vector2d* principal_point = nullptr,
                                            double pixel_scale = 0.0);

}  // namespace camcalib
