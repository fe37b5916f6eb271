// mc_study: per lens model, each estimated parameter's reported standard deviation against
// the spread of its estimates over many noise draws (tests/support/monte_carlo.h: 12 views
// of a 6 x 8 board, 0.3 px noise, init_study's camera in the middle of the model's range of
// fields of view). The target: within 10%. Exits 1 if a ratio is outside.
//
//   mc_study [--draws N] [--model NAME]
//
// Not a test (tests/wide_calibration_test.cc checks 200 draws to a tolerance for that
// sample size): bench/README.md quotes its output.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "support/monte_carlo.h"

using namespace camcalib;

int main(int argc, char** argv) {
  int draws = 1000;
  std::vector<CameraModel> models;
  for (const ModelInfo& info : all_models()) models.push_back(info.id);
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--draws") && i + 1 < argc) {
      draws = std::max(10, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--model") && i + 1 < argc) {
      const auto id = model_from_name(argv[++i]);
      if (!id) {
        std::fprintf(stderr, "mc_study: unknown model %s\n", argv[i]);
        return 2;
      }
      models = {*id};
    } else {
      std::fprintf(stderr, "usage: mc_study [--draws N] [--model NAME]\n");
      return 2;
    }
  }
  // The ratio's own sampling error: about 1 / sqrt(2 draws).
  std::printf("%d draws per model (the ratio's sampling error is about %.1f%%)\n\n", draws,
              100.0 / std::sqrt(2.0 * draws));
  std::printf("| model | parameter | reported std | Monte Carlo std | ratio |\n|---|---|---:|---:|---:|\n");
  bool all_within = true;
  for (CameraModel id : models) {
    const testing::SpreadResult r = testing::monte_carlo_spread(id, draws, 1);
    for (const testing::SpreadRow& row : r.rows) {
      const double ratio = row.reported / row.empirical;
      const bool within = std::abs(ratio - 1.0) <= 0.10;
      all_within = all_within && within;
      std::printf("| %s | %s | %.4g | %.4g | %.3f%s |\n", model_info(id).name.c_str(),
                  row.name.c_str(), row.reported, row.empirical, ratio, within ? "" : " (!)");
    }
    if (r.failures > 0) {
      std::printf("| %s | (%d of %d draws failed) | | | |\n", model_info(id).name.c_str(),
                  r.failures, draws);
    }
  }
  return all_within ? 0 : 1;
}
