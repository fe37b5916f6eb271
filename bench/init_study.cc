// init_study: the wide-angle initialisation (docs/method.md) on 100 random cameras per wide
// model (kb4, ds, eucm), fields of view 90 to 190 degrees across the image diagonal, 20
// views of a 6 x 8 board, 0.2 px noise, and on pinhole-radtan / opencv8 cameras of 90 to
// 120 degrees. A set counts as reached when calibrate() from the data alone ends where a
// refinement started at the true camera ends (the same RMS to 1e-6 relative; ds 3e-4,
// whose valley of equal cost stops the solver at slightly different places). A set whose
// calibration fails is counted by its status (exit 4 in calib_app); a wrong answer
// reported as success ("other") makes the program exit 1.
//
//   init_study [--model NAME] [--sets N] [--verbose]
//
// Not a test (tests/initialise_test.cc runs a few seeds of the same): bench/README.md
// quotes its output.
#include <cstdio>
#include <cstring>
#include <optional>
#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "support/init_sets.h"

using namespace camcalib;

int main(int argc, char** argv) {
  std::vector<CameraModel> models = {CameraModel::kKb4, CameraModel::kDoubleSphere,
                                     CameraModel::kEucm, CameraModel::kPinholeRadtan,
                                     CameraModel::kOpencv8};
  int n = 100;
  bool verbose = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--model") && i + 1 < argc) {
      const std::optional<CameraModel> named = model_from_name(argv[++i]);
      if (!named) {
        std::fprintf(stderr, "init_study: unknown model %s\n", argv[i]);
        return 2;
      }
      models = {*named};
    } else if (!std::strcmp(argv[i], "--sets") && i + 1 < argc) {
      n = std::max(2, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--verbose")) {
      verbose = true;
    } else {
      std::fprintf(stderr, "usage: init_study [--model NAME] [--sets N] [--verbose]\n");
      return 2;
    }
  }
  int all_wrong = 0;
  for (CameraModel id : models) {
    const ModelInfo& info = model_info(id);
    int reached = 0, failed = 0, wrong = 0, iterations = 0;
    for (int s = 0; s < n; ++s) {
      const testing::InitSet set = testing::make_init_set(id, s, n);
      CalibrationOptions o;
      o.model = id;
      o.image_width = set.truth.image_width();
      o.image_height = set.truth.image_height();
      const CalibrationResult r = calibrate(set.views, o);
      o.initial_guess = set.truth;
      const CalibrationResult t = calibrate(set.views, o);
      iterations += r.iterations;
      const testing::InitOutcome outcome = testing::classify_init(id, r, t);
      if (outcome == testing::InitOutcome::kReached) ++reached;
      else if (outcome == testing::InitOutcome::kFailed) ++failed;
      else ++wrong;
      if (verbose || outcome == testing::InitOutcome::kWrong) {
        std::printf("  %s set %d fov %.0f: %s, %d iterations, rms %.5f vs %.5f from the truth%s%s\n",
                    info.name.c_str(), s, set.fov_deg, status_name(r.status), r.iterations,
                    r.rms_px, t.rms_px, r.ok() ? "" : ": ", r.ok() ? "" : r.message.c_str());
      }
    }
    std::printf("%s (fov %.0f-%.0f): %d of %d reached the minimum, %d failed (exit 4), "
                "%d other; %.1f iterations on average\n",
                info.name.c_str(), testing::init_fov_range(id).first,
                testing::init_fov_range(id).second, reached, n, failed, wrong,
                static_cast<double>(iterations) / n);
    all_wrong += wrong;
  }
  return all_wrong == 0 ? 0 : 1;
}
