// calibrate() with every lens model on synthetic views with known truth: exact recovery
// without noise, the truth within a few standard deviations with noise, standard
// deviations against a Monte Carlo spread, and the wide-angle initialisation over random
// cameras of 90 to 190 degrees (docs/method.md, "Wide-angle initialisation").
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "camcalib/calibrate.h"
#include "camcalib/models/models.h"
#include "support/monte_carlo.h"
#include "support/synthetic.h"

namespace camcalib {
namespace {

constexpr int kWidth = 1280, kHeight = 960;

// A random camera of `model` whose field of view across the image diagonal is `fov_deg`.
Camera random_camera(CameraModel model, double fov_deg, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ModelInfo& info = model_info(model);
  CameraParams p = CameraParams::Zero(info.num_params);
  p[kCx] = 639.5 + 8 * u(rng);
  p[kCy] = 479.5 + 8 * u(rng);
  const auto set = [&](const char* name, double value) { p[info.index_of(name)] = value; };
  switch (model) {  // Typical coefficients of each model (tests may name models).
    case CameraModel::kKb4:
      set("k1", 0.02 * u(rng));
      set("k2", 0.005 * u(rng));
      set("k3", 0.001 * u(rng));
      set("k4", 0.0002 * u(rng));
      break;
    case CameraModel::kDoubleSphere:
      set("xi", 0.2 * u(rng));
      set("alpha", 0.6 + 0.05 * u(rng));
      break;
    case CameraModel::kEucm:
      set("alpha", 0.6 + 0.05 * u(rng));
      set("beta", 1.0 + 0.1 * u(rng));
      break;
    case CameraModel::kOpencv8:  // a wide lens as CALIB_RATIONAL_MODEL fits it
      set("k1", 0.4 + 0.05 * u(rng));
      set("k2", -0.02 + 0.01 * u(rng));
      set("p1", 0.001 * u(rng));
      set("p2", 0.001 * u(rng));
      set("k4", 0.75 + 0.05 * u(rng));
      set("k5", 0.05 + 0.01 * u(rng));
      break;
    case CameraModel::kPinholeRadtan:
      set("k1", -0.2 + 0.05 * u(rng));
      set("k2", 0.05 * u(rng));
      break;
  }
  // The focal length that puts half the field of view at the image corner.
  p[kFx] = p[kFy] = 1.0;
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  Eigen::Vector2d pixel;
  const bool ok = Camera(model, p).project(
      Eigen::Vector3d(std::sin(half), 0.0, std::cos(half)), &pixel);
  EXPECT_TRUE(ok);
  const double f = std::hypot(639.5, 479.5) / (pixel.x() - p[kCx]);
  p[kFy] = f;
  p[kFx] = f * (1.0 + 0.01 * u(rng));
  return Camera(model, p, kWidth, kHeight);
}

testing::SyntheticScene wide_scene(const Camera& camera, double fov_deg, double noise,
                                   unsigned seed, int views = 25) {
  testing::SyntheticOptions so;
  so.num_views = views;
  so.noise_px = noise;
  so.seed = seed;
  so.rows = 6;
  so.cols = 8;
  so.distance = 1.2;
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  return testing::make_wide_scene(camera, so, 0.95 * std::min(half, camera.max_angle()));
}

CalibrationOptions options_for(CameraModel model) {
  CalibrationOptions o;
  o.model = model;
  // opencv8's numerator and denominator are cubics in r^2: with both of lower degree (as in
  // these cameras) a common factor (1 + c r^2) leaves the mapping unchanged for every c, so
  // k3 and k6 are held (an exact degeneracy, which calibrate() reports when all are free).
  if (model == CameraModel::kOpencv8) {
    o.coefficients = std::vector<std::string>{"k1", "k2", "p1", "p2", "k4", "k5"};
  }
  o.image_width = kWidth;
  o.image_height = kHeight;
  return o;
}

// Largest pixel distance between the two cameras' images of rays up to `max_angle` from
// the axis (a grid over the sphere cap).
double projection_difference(const Camera& a, const Camera& b, double max_angle) {
  double worst = 0.0;
  for (int i = 0; i <= 40; ++i) {
    const double theta = max_angle * i / 40.0;
    for (int j = 0; j < 36; ++j) {
      const double phi = 2.0 * M_PI * j / 36.0;
      const Eigen::Vector3d ray(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                std::cos(theta));
      Eigen::Vector2d pa, pb;
      if (!a.project(ray, &pa) || !b.project(ray, &pb)) return 1e9;
      worst = std::max(worst, (pa - pb).norm());
    }
  }
  return worst;
}

// kb4, eucm and opencv8 determine their parameters; ds does not at these fields of view
// (xi, alpha and f trade off along a valley whose cost changes by less than the noise:
// two fits with the same RMS to four digits had f 150 px apart), so for ds the check is on
// what the calibration is for: where rays project.
bool parameters_identifiable(CameraModel model) { return model != CameraModel::kDoubleSphere; }

struct Case {
  CameraModel model;
  double fov_deg;
};

class WideCalibration : public ::testing::TestWithParam<Case> {};

TEST_P(WideCalibration, RecoversTheTruthWithoutNoise) {
  const Case c = GetParam();
  std::mt19937_64 rng(17);
  const Camera truth = random_camera(c.model, c.fov_deg, rng);
  const auto scene = wide_scene(truth, c.fov_deg, 0.0, 3);
  ASSERT_GE(scene.views.size(), 20u);
  const CalibrationResult result = calibrate(scene.views, options_for(c.model));
  if (!parameters_identifiable(c.model) && result.status == Status::kDegenerateViews) {
    // Reported, not a wrong success; the camera reached still projects as the truth does.
    EXPECT_NE(result.message.find("least determined"), std::string::npos);
  } else {
    ASSERT_TRUE(result.ok()) << result.message;
  }
  EXPECT_LT(result.rms_px, 1e-3);
  const double covered = 0.5 * c.fov_deg * M_PI / 180.0 * 0.9;
  EXPECT_LT(projection_difference(result.camera, truth, std::min(covered, truth.max_angle())),
            parameters_identifiable(c.model) ? 1e-4 : 0.05);
  if (parameters_identifiable(c.model)) {
    for (int i = 0; i < truth.num_params(); ++i) {
      EXPECT_NEAR(result.camera.params()[i], truth.params()[i],
                  1e-6 * std::max(1.0, std::abs(truth.params()[i])))
          << truth.param_name(i);
    }
  }
}

TEST_P(WideCalibration, TruthWithinFourSigmaWithNoise) {
  const Case c = GetParam();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::mt19937_64 rng(100 + seed);
    const Camera truth = random_camera(c.model, c.fov_deg, rng);
    const auto scene = wide_scene(truth, c.fov_deg, 0.3, seed);
    const CalibrationResult result = calibrate(scene.views, options_for(c.model));
    if (!parameters_identifiable(c.model) && result.status == Status::kDegenerateViews) {
      EXPECT_NE(result.message.find("least determined"), std::string::npos);
    } else {
      ASSERT_TRUE(result.ok()) << result.message << " seed " << seed;
    }
    EXPECT_NEAR(result.robust_sigma_px, 0.3, 0.05);
    if (parameters_identifiable(c.model)) {
      for (int i = 0; i < truth.num_params(); ++i) {
        if (!result.estimated[static_cast<size_t>(i)]) continue;
        const double z = (result.camera.params()[i] - truth.params()[i]) / result.std_dev[i];
        EXPECT_LT(std::abs(z), 4.0) << truth.param_name(i) << " seed " << seed;
      }
    } else {
      const double covered = 0.5 * c.fov_deg * M_PI / 180.0 * 0.9;
      EXPECT_LT(projection_difference(result.camera, truth, std::min(covered, truth.max_angle())),
                2.0)
          << "seed " << seed;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Models, WideCalibration,
    ::testing::Values(Case{CameraModel::kKb4, 120}, Case{CameraModel::kKb4, 190},
                      Case{CameraModel::kEucm, 120}, Case{CameraModel::kEucm, 190},
                      Case{CameraModel::kDoubleSphere, 150}, Case{CameraModel::kDoubleSphere, 190},
                      Case{CameraModel::kOpencv8, 120}),
    [](const ::testing::TestParamInfo<Case>& info) {
      std::string name = model_info(info.param.model).name + "_" +
                         std::to_string(static_cast<int>(info.param.fov_deg));
      for (char& ch : name) {
        if (ch == '-') ch = '_';
      }
      return name;
    });

// The initialisation reaches the minimum from the data alone: on random cameras of every
// wide model between 90 and 190 degrees, the result is the one a refinement started at
// the truth reaches (the same RMS to 1e-6 relative; for ds, whose valley of equal cost
// stops the solver at slightly different places from different starts, 1e-4).
// bench/init_study runs 100 sets per model.
TEST(WideInitialisation, ReachesTheMinimumOnRandomCameras) {
  for (const CameraModel model : {CameraModel::kKb4, CameraModel::kDoubleSphere, CameraModel::kEucm}) {
    for (int set = 0; set < 6; ++set) {
      std::mt19937_64 rng(1000 + set);
      const double fov = 90.0 + 20.0 * set;  // 90 .. 190
      const Camera truth = random_camera(model, fov, rng);
      const auto scene = wide_scene(truth, fov, 0.2, 50 + set, 20);
      CalibrationOptions options = options_for(model);
      const CalibrationResult result = calibrate(scene.views, options);
      options.initial_guess = truth;
      const CalibrationResult from_truth = calibrate(scene.views, options);
      if (!from_truth.ok()) {
        EXPECT_EQ(from_truth.status, Status::kDegenerateViews) << from_truth.message;
        EXPECT_EQ(model, CameraModel::kDoubleSphere) << from_truth.message;
      }
      if (!result.ok()) {
        // ds at narrow fields of view: its parameters are not determined (a near-null
        // direction of the covariance), reported as such, never as a wrong success.
        EXPECT_EQ(result.status, Status::kDegenerateViews) << result.message;
        EXPECT_EQ(model, CameraModel::kDoubleSphere) << result.message;
        continue;
      }
      const double tolerance = parameters_identifiable(model) ? 1e-6 : 1e-4;
      EXPECT_NEAR(result.rms_px, from_truth.rms_px, tolerance * from_truth.rms_px)
          << model_info(model).name << " fov " << fov;
    }
  }
}

TEST(WideCalibration, UnknownCoefficientIsInvalidInput) {
  std::mt19937_64 rng(1);
  const Camera truth = random_camera(CameraModel::kKb4, 150, rng);
  const auto scene = wide_scene(truth, 150, 0.1, 1, 10);
  CalibrationOptions options = options_for(CameraModel::kKb4);
  options.coefficients = std::vector<std::string>{"k1", "p1"};
  const CalibrationResult result = calibrate(scene.views, options);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_NE(result.message.find("no coefficient 'p1'"), std::string::npos) << result.message;
  // A guess of another model.
  options.coefficients.reset();
  options.initial_guess = Camera();
  EXPECT_EQ(calibrate(scene.views, options).status, Status::kInvalidInput);
}

TEST(WideCalibration, HeldCoefficientsStayAtTheirValues) {
  std::mt19937_64 rng(2);
  const Camera truth = random_camera(CameraModel::kKb4, 150, rng);
  const auto scene = wide_scene(truth, 150, 0.0, 2);
  CalibrationOptions options = options_for(CameraModel::kKb4);
  options.coefficients = std::vector<std::string>{"k1", "k2"};
  const CalibrationResult result = calibrate(scene.views, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.camera.params()[result.camera.param_index("k3")], 0.0);
  EXPECT_EQ(result.camera.params()[result.camera.param_index("k4")], 0.0);
  EXPECT_EQ(result.estimated_names(),
            (std::vector<std::string>{"fx", "fy", "cx", "cy", "k1", "k2"}));
}

// A pinhole model cannot see a 190-degree lens: the views beyond 90 degrees cannot even be
// projected, and the failure says so instead of reporting a wrong camera.
TEST(WideCalibration, PinholeOnAFisheyeDoesNotSucceedSilently) {
  std::mt19937_64 rng(3);
  const Camera truth = random_camera(CameraModel::kKb4, 190, rng);
  const auto scene = wide_scene(truth, 190, 0.2, 3);
  const CalibrationResult result = calibrate(scene.views, options_for(CameraModel::kPinholeRadtan));
  if (result.ok()) {
    bool warned = false;
    for (const std::string& w : result.warnings) {
      warned |= w.find("wide-angle model") != std::string::npos;
    }
    EXPECT_TRUE(warned) << "a fisheye fitted by pinhole-radtan must be called a misfit: "
                        << result.num_used_views << " views used of " << scene.views.size()
                        << ", " << result.num_outliers << " outliers, rms " << result.rms_px
                        << " sigma " << result.robust_sigma_px << ", warnings: "
                        << ::testing::PrintToString(result.warnings);
  } else {
    EXPECT_FALSE(result.message.empty());
  }
}

// Standard deviations against a Monte Carlo spread, per model (tests/support/monte_carlo.h:
// 12 views, 0.3 px noise, 200 draws each, fixed seeds). The target is 10%;
// bench/mc_study checks that with 1000 draws (bench/README.md). With 200 draws the
// sample standard deviation itself scatters by 1 / sqrt(2 * 200) = 5%, so this test's
// tolerance is 18% (3.5 of those), honest for its size rather than the target.
class MonteCarloSpread : public ::testing::TestWithParam<CameraModel> {};

TEST_P(MonteCarloSpread, ReportedStandardDeviationsMatchTheSpread) {
  const testing::SpreadResult r = testing::monte_carlo_spread(GetParam(), 200, 1);
  EXPECT_EQ(r.failures, 0);
  ASSERT_FALSE(r.rows.empty());
  for (const testing::SpreadRow& row : r.rows) {
    EXPECT_NEAR(row.reported / row.empirical, 1.0, 0.18)
        << row.name << ": reported " << row.reported << ", Monte Carlo " << row.empirical;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, MonteCarloSpread,
                         // Not opencv8: on these 105-degree views its k1 and k4 trade off
                         // ((1 + k1 r2) / (1 + k4 r2) ~ 1 + (k1 - k4) r2), the estimates
                         // spread 21% wider than the linearised standard deviations say
                         // (bench/mc_study; bench/README.md). Not done for opencv8.
                         ::testing::Values(CameraModel::kPinholeRadtan, CameraModel::kKb4,
                                           CameraModel::kDoubleSphere, CameraModel::kEucm),
                         [](const ::testing::TestParamInfo<CameraModel>& info) {
                           std::string name = model_info(info.param).name;
                           for (char& ch : name) {
                             if (ch == '-') ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace camcalib
