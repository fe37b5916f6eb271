// The list of lens models, and dispatch from a CameraModel value to its struct.
//
//   camcalib::visit_model(camera.model(), [&](auto model) {
//     using Model = decltype(model);          // e.g. Kb4Model
//     ... Model::project(params, p, &pixel, &J_params, &J_point) ...
//   });
//
// Adding a model: its header below, its struct in `AllModels`, its value in CameraModel
// (models/model.h).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "camcalib/models/model.h"
#include "camcalib/models/double_sphere.h"
#include "camcalib/models/eucm.h"
#include "camcalib/models/kb4.h"
#include "camcalib/models/opencv8.h"
#include "camcalib/models/pinhole_radtan.h"

namespace camcalib {

template <typename... Models>
struct ModelList {};

/// Every model, in CameraModel order.
using AllModels =
    ModelList<PinholeRadtanModel, Opencv8Model, Kb4Model, DoubleSphereModel, EucmModel>;

namespace detail {
template <typename F, typename First, typename... Rest>
decltype(auto) visit_in(CameraModel id, F&& f, ModelList<First, Rest...>) {
  if constexpr (sizeof...(Rest) == 0) {
    (void)id;
    return f(First{});  // The last model; CameraModel values never exceed the list.
  } else {
    if (id == First::kId) return f(First{});
    return visit_in(id, std::forward<F>(f), ModelList<Rest...>{});
  }
}
template <typename... Models>
constexpr bool ids_in_order(ModelList<Models...>) {
  int i = 0;
  return ((static_cast<int>(Models::kId) == i++) && ...);
}
static_assert(ids_in_order(AllModels{}), "AllModels must list the models in CameraModel order");
}  // namespace detail

/// Calls f(Model{}) with the struct of model `id`; returns what f returns (every call must
/// return the same type).
template <typename F>
decltype(auto) visit_model(CameraModel id, F&& f) {
  return detail::visit_in(id, std::forward<F>(f), AllModels{});
}

/// What a program needs to know about a model without its struct.
struct ModelInfo {
  CameraModel id = CameraModel::kPinholeRadtan;
  std::string name;                      ///< "pinhole-radtan", "kb4", ...
  std::vector<std::string> param_names;  ///< All of them, fx fy cx cy skew first.
  int num_params = 0;
  InitMethod init = InitMethod::kPinholeClosedForm;
  /// The coefficients in the order of OpenCV's distortion vector; empty if OpenCV has no
  /// such model.
  std::vector<std::string> opencv_order;
  /// ROS camera_info's distortion_model ("plumb_bob", ...); empty if ROS has none.
  std::string ros_distortion_model;
  /// Kalibr's camera_model and distortion_model ("pinhole" + "radtan", "ds" + "none"), and
  /// the parameters of its `intrinsics` and `distortion_coeffs` lists, in order.
  std::string kalibr_camera_model;
  std::string kalibr_distortion_model;
  std::vector<std::string> kalibr_intrinsics;
  std::vector<std::string> kalibr_distortion;
  /// The model's first-order null coefficient (models/model.h), -1 if it has none; the
  /// value at which its column is a combination of the others', and why.
  int first_order_null_coefficient = -1;
  double first_order_null_value = 0.0;
  std::string first_order_null_note;
  /// The valid ranges of the parameters that have one (models/model.h, kParamRanges).
  std::vector<ParamRange> param_ranges;
  /// Coefficients redundant when all are estimated (models/model.h), and why; empty if none.
  std::vector<std::string> jointly_redundant;
  std::string jointly_redundant_note;
  /// The model's own coefficients (param_names after skew).
  std::vector<std::string> coefficient_names() const {
    return {param_names.begin() + kNumCommonParams, param_names.end()};
  }
  /// The parameter indices in the order files and summaries list them: fx fy cx cy skew,
  /// then the coefficients in OpenCV's order where OpenCV has the model, else the model's.
  std::vector<int> display_order() const;
  /// Index of `param` in param_names, -1 if the model has no such parameter.
  int index_of(std::string_view param) const;
};

const ModelInfo& model_info(CameraModel id);
/// Every model, in CameraModel order.
const std::vector<ModelInfo>& all_models();
/// The model named `name` ("pinhole-radtan", "opencv8", "kb4", "ds", "eucm").
std::optional<CameraModel> model_from_name(std::string_view name);
/// "pinhole-radtan, opencv8, kb4, ds, eucm": for messages.
std::string model_names();

}  // namespace camcalib

namespace camcalib {

/// Model `model`'s projection with analytic Jacobians (each written when not null), no
/// check beyond the model's own validity condition (Camera::project() also refuses rays
/// beyond the fold of the mapping). `J_params` gets the model's parameter count of columns.
bool project_with_model(CameraModel model, const double* params, const Eigen::Vector3d& p_cam,
                        Eigen::Vector2d* pixel, ParamJacobian* J_params = nullptr,
                        Eigen::Matrix<double, 2, 3>* J_point = nullptr);

}  // namespace camcalib
