// The free directions of the camera parameters that the options leave (the Ceres problem
// of the joint refinement is in joint.h).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camcalib/calibrate.h"

namespace camcalib::detail {

/// Basis (n x k, orthonormal columns) of the directions in which the model's n parameters
/// may move under `options`: how parameters are held, and how fx / fy move together with a
/// held ratio. `estimated[i]` says whether parameter i moves. `coefficients` are the
/// indices of the model's coefficients to estimate.
Eigen::MatrixXd free_parameter_basis(const CalibrationOptions& options, int num_params,
                                     const std::vector<int>& coefficients, double aspect_ratio,
                                     std::array<bool, kMaxCameraParams>* estimated);

}  // namespace camcalib::detail
