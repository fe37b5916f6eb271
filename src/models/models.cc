#include "camcalib/models/models.h"

#include <type_traits>

namespace camcalib {

namespace {
template <typename Model, typename = void>
struct HasFirstOrderNull : std::false_type {};
template <typename Model>
struct HasFirstOrderNull<Model, std::void_t<decltype(Model::kFirstOrderNullCoefficient)>>
    : std::true_type {};

template <typename Model, typename = void>
struct HasJointlyRedundant : std::false_type {};
template <typename Model>
struct HasJointlyRedundant<Model, std::void_t<decltype(Model::kJointlyRedundant)>>
    : std::true_type {};

template <typename Model, typename = void>
struct HasParamRanges : std::false_type {};
template <typename Model>
struct HasParamRanges<Model, std::void_t<decltype(Model::kParamRanges)>> : std::true_type {};

template <typename... Models>
std::vector<ModelInfo> make_infos(ModelList<Models...>) {
  std::vector<ModelInfo> infos;
  const auto add = [&](auto model) {
    using Model = decltype(model);
    ModelInfo info;
    info.id = Model::kId;
    info.name = Model::kName;
    info.param_names.assign(Model::kParamNames.begin(), Model::kParamNames.end());
    info.num_params = Model::kNumParams;
    info.init = Model::kInit;
    const auto strings = [](const auto& names) {
      return std::vector<std::string>(names.begin(), names.end());
    };
    const auto text = [](const char* name) { return std::string(name ? name : ""); };
    info.opencv_order = strings(Model::kOpencvOrder);
    info.ros_distortion_model = text(Model::kRosDistortionModel);
    info.kalibr_camera_model = text(Model::kKalibrCameraModel);
    info.kalibr_distortion_model = text(Model::kKalibrDistortionModel);
    info.kalibr_intrinsics = strings(Model::kKalibrIntrinsics);
    info.kalibr_distortion = strings(Model::kKalibrDistortion);
    if constexpr (HasFirstOrderNull<Model>::value) {
      info.first_order_null_coefficient = Model::kFirstOrderNullCoefficient;
      info.first_order_null_value = Model::kFirstOrderNullValue;
      info.first_order_null_note = Model::kFirstOrderNullNote;
    }
    if constexpr (HasParamRanges<Model>::value) {
      info.param_ranges.assign(Model::kParamRanges.begin(), Model::kParamRanges.end());
    }
    if constexpr (HasJointlyRedundant<Model>::value) {
      info.jointly_redundant = strings(Model::kJointlyRedundant);
      info.jointly_redundant_note = Model::kJointlyRedundantNote;
    }
    infos.push_back(std::move(info));
  };
  (add(Models{}), ...);
  return infos;
}
}  // namespace

std::vector<int> ModelInfo::display_order() const {
  std::vector<int> order = {kFx, kFy, kCx, kCy, kSkew};
  if (!opencv_order.empty()) {
    for (const std::string& name : opencv_order) order.push_back(index_of(name));
  } else {
    for (int p = kNumCommonParams; p < num_params; ++p) order.push_back(p);
  }
  return order;
}

int ModelInfo::index_of(std::string_view param) const {
  for (size_t i = 0; i < param_names.size(); ++i) {
    if (param_names[i] == param) return static_cast<int>(i);
  }
  return -1;
}

const std::vector<ModelInfo>& all_models() {
  static const std::vector<ModelInfo> infos = make_infos(AllModels{});
  return infos;
}

const ModelInfo& model_info(CameraModel id) { return all_models()[static_cast<size_t>(id)]; }

std::optional<CameraModel> model_from_name(std::string_view name) {
  for (const ModelInfo& info : all_models()) {
    if (info.name == name) return info.id;
  }
  return std::nullopt;
}

std::string model_names() {
  std::string names;
  for (const ModelInfo& info : all_models()) {
    if (!names.empty()) names += ", ";
    names += info.name;
  }
  return names;
}

}  // namespace camcalib

namespace camcalib {

bool project_with_model(CameraModel model, const double* params, const Eigen::Vector3d& p_cam,
                        Eigen::Vector2d* pixel, ParamJacobian* J_params,
                        Eigen::Matrix<double, 2, 3>* J_point) {
  return visit_model(model, [&](auto m) {
    using Model = decltype(m);
    if (J_params == nullptr) return Model::project(params, p_cam, pixel, nullptr, J_point);
    Eigen::Matrix<double, 2, Model::kNumParams> J;
    if (!Model::project(params, p_cam, pixel, &J, J_point)) return false;
    *J_params = J;
    return true;
  });
}

}  // namespace camcalib
