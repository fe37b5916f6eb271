// model_bench: the time of one projection with both Jacobians, per lens model, through the
// model's struct (what the refinement's cost functions call), for points of one camera and
// for points alternating between two cameras of the same model (what a rig's cost
// evaluation does: issue 11). Not a test: bench/README.md quotes its output.
//
//   model_bench [--points N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "camcalib/models/models.h"

namespace {

using namespace camcalib;

// A camera of each model about 65 degrees across a 1280 x 960 image (calib_bench's), and
// a second one with slightly different coefficients.
CameraParams bench_params(const ModelInfo& info, double perturbation) {
  CameraParams p = CameraParams::Zero(info.num_params);
  p.head<5>() << 1000.0, 995.0, 640.5, 478.2, 0.0;
  const std::vector<std::pair<const char*, double>> typical = {
      {"k1", -0.21}, {"k2", 0.09}, {"k3", -0.012}, {"p1", 0.0012}, {"p2", -0.0008},
      {"k4", 0.05},  {"k5", 0.0},  {"k6", 0.0},    {"xi", 0.1},    {"alpha", 0.58},
      {"beta", 1.05}};
  for (const auto& [name, value] : typical) {
    if (info.index_of(name) >= 0) p[info.index_of(name)] = value * (1.0 + perturbation);
  }
  if (info.id == CameraModel::kKb4) {  // kb4's own typical values
    p.segment<4>(kNumCommonParams) << 0.01, -0.004, 0.001, -0.0002;
    p.segment<4>(kNumCommonParams) *= 1.0 + perturbation;
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  int num_points = 2000000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--points") && i + 1 < argc) {
      num_points = std::max(1000, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: model_bench [--points N]\n");
      return 2;
    }
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Eigen::Vector3d> points(4096);
  for (auto& p : points) p = Eigen::Vector3d(u(rng), u(rng), 1.0);
  std::printf("| model | one camera, ns per projection | two cameras alternating | ratio |\n");
  std::printf("|---|---:|---:|---:|\n");
  for (const ModelInfo& info : all_models()) {
    const CameraParams a = bench_params(info, 0.0), b = bench_params(info, 0.01);
    double ns[2] = {0.0, 0.0};
    double checksum = 0.0;
    for (int alternate = 0; alternate < 2; ++alternate) {
      visit_model(info.id, [&](auto model) {
        using Model = decltype(model);
        Eigen::Vector2d pixel;
        Eigen::Matrix<double, 2, Model::kNumParams> J_params;
        Eigen::Matrix<double, 2, 3> J_point;
        const auto start = std::chrono::steady_clock::now();
        for (int i = 0; i < num_points; ++i) {
          const double* params = (alternate && (i & 1)) ? b.data() : a.data();
          if (Model::project(params, points[static_cast<size_t>(i) & 4095], &pixel, &J_params,
                             &J_point)) {
            checksum += pixel.x() + J_params(0, 0) + J_point(0, 0);
          }
        }
        ns[alternate] = std::chrono::duration<double, std::nano>(
                            std::chrono::steady_clock::now() - start).count() / num_points;
      });
    }
    std::printf("| %s | %.0f | %.0f | %.1fx |\n", info.name.c_str(), ns[0], ns[1], ns[1] / ns[0]);
    if (!(checksum != 0.0)) return 1;
  }
  return 0;
}
