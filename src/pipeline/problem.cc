#include "pipeline/problem.h"

#include <algorithm>

namespace camcalib::detail {

Eigen::MatrixXd free_parameter_basis(const CalibrationOptions& options, int num_params,
                                     const std::vector<int>& coefficients, double aspect_ratio,
                                     std::array<bool, kMaxCameraParams>* estimated) {
  std::vector<Eigen::VectorXd> columns;
  const auto unit = [num_params](int i) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(num_params);
    e[i] = 1.0;
    return e;
  };
  estimated->fill(false);
  if (!options.fix_focal_length) {
    if (options.fix_aspect_ratio) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(num_params);
      e[kFx] = aspect_ratio;
      e[kFy] = 1.0;
      columns.push_back(e.normalized());
    } else {
      columns.push_back(unit(kFx));
      columns.push_back(unit(kFy));
    }
    (*estimated)[kFx] = (*estimated)[kFy] = true;
  }
  if (!options.fix_principal_point) {
    columns.push_back(unit(kCx));
    columns.push_back(unit(kCy));
    (*estimated)[kCx] = (*estimated)[kCy] = true;
  }
  if (options.estimate_skew) {
    columns.push_back(unit(kSkew));
    (*estimated)[kSkew] = true;
  }
  for (int i : coefficients) {
    columns.push_back(unit(i));
    (*estimated)[static_cast<size_t>(i)] = true;
  }
  Eigen::MatrixXd basis(num_params, static_cast<int>(columns.size()));
  for (size_t c = 0; c < columns.size(); ++c) basis.col(static_cast<int>(c)) = columns[c];
  return basis;
}

}  // namespace camcalib::detail
