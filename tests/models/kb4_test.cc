// kb4 (Kannala-Brandt): analytic Jacobians against ceres::Jet (on and near the optical
// axis, near the fold, behind the image plane), a long-double transcription of the
// equations, project/unproject round trips, max_angle and the validity edge, non-finite
// input. OpenCV's cv::fisheye agreement is in models_opencv_test.cc.
#include "camcalib/models/kb4.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "models/model_checks.h"

namespace camcalib {
namespace {

using M = Kb4Model;
using model_checks::angle_between;
using model_checks::ray;
using Params = std::array<double, M::kNumParams>;

constexpr double kDeg = M_PI / 180.0;

struct Coefficients {
  const char* name;
  double k[4];
};

// Realistic cv::fisheye coefficients (max_angle = pi for all three: the slope stays
// positive) and two with a fold, one beyond 90 degrees and one below.
const Coefficients kSets[] = {
    {"equidistant", {0.0, 0.0, 0.0, 0.0}},
    {"fisheye", {-0.01, 0.005, -0.002, 0.0005}},
    // TUM-VI cam0, Kalibr pinhole-equi (the values of ORB-SLAM3's TUM-VI.yaml).
    {"tum_vi", {0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202,
                0.00020293673591811182}},
    {"fold_105deg", {-0.1, 0.0, 0.0, 0.0}},  // slope 1 - 0.3 t^2: fold at sqrt(1 / 0.3)
    {"fold_81deg", {-0.2, 0.01, 0.0, 0.0}},
};

Params make_params(const Coefficients& c, double fx = 400.0, double fy = 402.5,
                   double cx = 640.3, double cy = 479.6, double skew = 0.7) {
  return {fx, fy, cx, cy, skew, c.k[0], c.k[1], c.k[2], c.k[3]};
}

// Points a test runs over beyond model_checks::sample_valid_points: the optical axis
// exactly, r = 1e-9, both sides of the series limit, 150 to 185 degrees of field of view
// (theta 75 to 92.5 degrees, Z < 0 beyond 90), Z = 0, and up to the fold.
std::vector<Eigen::Vector3d> special_points(const double* params, std::uint64_t seed) {
  const double a = M::max_angle(params);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> points = {
      {0.0, 0.0, 1.0}, {0.0, 0.0, 3.7}, {0.0, 0.0, 1e-3}, {1e-9, 0.0, 1.0}, {0.0, -1e-9, 1.0},
      {7e-10, -7e-10, 1.0}, {1e-9, 2e-9, 0.5}};
  const double q = std::sqrt(M::kSeriesLimit);
  for (double f : {1.0 - 1e-9, 1.0 + 1e-9, 0.5, 2.0}) {
    const double phi = 2.0 * M_PI * u(rng);
    points.push_back(Eigen::Vector3d(q * f * std::cos(phi), q * f * std::sin(phi), 1.0));
  }
  for (int i = 0; i < 200; ++i) {
    const double theta = (75.0 + 17.5 * u(rng)) * kDeg;
    if (theta < a) points.push_back(ray(theta, 2.0 * M_PI * u(rng), 0.2 + 5.0 * u(rng)));
  }
  if (a > M_PI / 2.0) points.push_back(ray(M_PI / 2.0, 0.4));  // Z = 0
  for (double f : {1e-2, 1e-4, 1e-6}) points.push_back(ray(a * (1.0 - f), 1.1, 2.0));
  return points;
}

// The equations of kb4.h in long double, straight: r = hypot, theta = atan2.
Eigen::Vector2d reference_pixel(const double* params, const Eigen::Vector3d& p) {
  const long double X = p.x(), Y = p.y(), Z = p.z();
  const long double r = std::hypot(X, Y);
  const long double theta = std::atan2(r, Z);
  const long double t2 = theta * theta;
  const long double theta_d =
      theta * (1.0L + params[5] * t2 + params[6] * t2 * t2 + params[7] * t2 * t2 * t2 +
               params[8] * t2 * t2 * t2 * t2);
  const long double f = r > 0.0L ? theta_d / r : 1.0L / Z;
  const long double x = f * X, y = f * Y;
  return Eigen::Vector2d(static_cast<double>(params[0] * x + params[4] * y + params[2]),
                         static_cast<double>(params[1] * y + params[3]));
}

TEST(Kb4Test, Constants) {
  EXPECT_EQ(M::kId, CameraModel::kKb4);
  EXPECT_STREQ(M::kName, "kb4");
  EXPECT_EQ(M::kNumParams, 9);
  const char* names[] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "k3", "k4"};
  for (int i = 0; i < M::kNumParams; ++i) EXPECT_STREQ(M::kParamNames[i], names[i]);
  EXPECT_EQ(M::kInit, InitMethod::kFocalSearch);
  EXPECT_STREQ(M::kRosDistortionModel, "equidistant");
  EXPECT_STREQ(M::kKalibrCameraModel, "pinhole");
  EXPECT_STREQ(M::kKalibrDistortionModel, "equidistant");
  for (int i = 0; i < 4; ++i) {
    EXPECT_STREQ(M::kOpencvOrder[i], names[M::kK1 + i]);
    EXPECT_STREQ(M::kKalibrDistortion[i], names[M::kK1 + i]);
    EXPECT_STREQ(M::kKalibrIntrinsics[i], names[i]);
  }
  Params p = make_params(kSets[1]);
  M::initial_coefficients(p.data());
  for (int i = kNumCommonParams; i < M::kNumParams; ++i) EXPECT_EQ(p[i], 0.0);
  EXPECT_EQ(p[kFx], 400.0);
}

// With k = 0 the image radius is f theta, in the ray's azimuth, also behind the camera.
TEST(Kb4Test, EquidistantImageRadiusIsFocalTimesAngle) {
  const Params p = make_params(kSets[0], 350.0, 350.0, 500.0, 400.0, 0.0);
  for (double deg : {0.0, 1e-7, 10.0, 45.0, 89.9, 90.0, 90.1, 120.0, 170.0, 179.999}) {
    for (double phi : {0.0, 0.7, 2.0, -2.9}) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(M::project(p.data(), ray(deg * kDeg, phi, 3.0), &pixel, nullptr, nullptr))
          << deg;
      const Eigen::Vector2d expected =
          Eigen::Vector2d(500.0, 400.0) + 350.0 * deg * kDeg * Eigen::Vector2d(std::cos(phi),
                                                                               std::sin(phi));
      EXPECT_NEAR((pixel - expected).norm(), 0.0, 1e-10) << deg << " deg, phi " << phi;
    }
  }
}

TEST(Kb4Test, MatchesLongDoubleTranscription) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points =
        model_checks::sample_valid_points<M>(p.data(), 2000, 21);
    for (const Eigen::Vector3d& q : special_points(p.data(), 22)) points.push_back(q);
    for (const Eigen::Vector3d& q : points) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(M::project(p.data(), q, &pixel, nullptr, nullptr)) << c.name;
      const Eigen::Vector2d expected = reference_pixel(p.data(), q);
      EXPECT_LE((pixel - expected).cwiseAbs().maxCoeff(),
                1e-12 * std::max(1.0, expected.cwiseAbs().maxCoeff()))
          << c.name << ": " << model_checks::describe_point(q);
    }
  }
}

TEST(Kb4Test, JacobiansMatchJets) {
  double worst = 0.0;
  for (const Coefficients& c : kSets) {
    for (double skew : {0.0, 0.7}) {
      const Params p = make_params(c, 400.0, 402.5, 640.3, 479.6, skew);
      std::vector<Eigen::Vector3d> points =
          model_checks::sample_valid_points<M>(p.data(), 3000, 31);
      for (const Eigen::Vector3d& q : special_points(p.data(), 32)) points.push_back(q);
      double set_worst = 0.0;
      for (const Eigen::Vector3d& q : points) {
        set_worst =
            std::max(set_worst, model_checks::expect_jacobians_match_jets<M>(p.data(), q, 1e-10));
      }
      std::printf("  kb4 %-12s skew %.1f: max Jacobian error %.2e over %zu points\n", c.name,
                  skew, set_worst, points.size());
      worst = std::max(worst, set_worst);
    }
  }
  std::printf("  kb4: max Jacobian error %.2e\n", worst);
  EXPECT_LE(worst, 1e-10);
}

// On the axis the Jets are exact: d pixel / d X = fx / Z, d pixel / d k = 0.
TEST(Kb4Test, JacobiansOnTheAxisAreThePinholes) {
  const Params p = make_params(kSets[1]);
  const double Z = 2.5;
  Eigen::Vector2d pixel;
  Eigen::Matrix<double, 2, M::kNumParams> J_params;
  Eigen::Matrix<double, 2, 3> J_point;
  ASSERT_TRUE(M::project(p.data(), Eigen::Vector3d(0.0, 0.0, Z), &pixel, &J_params, &J_point));
  EXPECT_EQ(pixel, Eigen::Vector2d(p[kCx], p[kCy]));
  Eigen::Matrix<double, 2, 3> expected;
  expected << p[kFx] / Z, p[kSkew] / Z, 0.0, 0.0, p[kFy] / Z, 0.0;
  EXPECT_LE((J_point - expected).cwiseAbs().maxCoeff(), 1e-15 * p[kFx]);
  EXPECT_TRUE((J_params.rightCols<4>().array() == 0.0).all());
  const auto jets = model_checks::project_with_jets<M>(p.data(), Eigen::Vector3d(0.0, 0.0, Z));
  ASSERT_TRUE(jets.ok);
  EXPECT_TRUE(jets.J_params.allFinite() && jets.J_point.allFinite());
  EXPECT_LE((jets.J_point - expected).cwiseAbs().maxCoeff(), 1e-15 * p[kFx]);
}

// The closed form and the series give the same pixel and Jacobians on either side of
// kSeriesLimit.
TEST(Kb4Test, SeriesAndClosedFormMeetAtTheLimit) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    const double q = std::sqrt(M::kSeriesLimit);
    for (double phi : {0.2, 1.9, 4.0}) {
      const double lo = q * (1.0 - 1e-12), hi = q * (1.0 + 1e-12);
      const Eigen::Vector3d below(lo * std::cos(phi), lo * std::sin(phi), 1.0);
      const Eigen::Vector3d above(hi * std::cos(phi), hi * std::sin(phi), 1.0);
      Eigen::Vector2d pb, pa;
      Eigen::Matrix<double, 2, M::kNumParams> Jb, Ja;
      Eigen::Matrix<double, 2, 3> Pb, Pa;
      ASSERT_TRUE(M::project(p.data(), below, &pb, &Jb, &Pb));
      ASSERT_TRUE(M::project(p.data(), above, &pa, &Ja, &Pa));
      EXPECT_LE((pa - pb).norm(), 1e-9);
      EXPECT_LE((Pa - Pb).cwiseAbs().maxCoeff(), 1e-12 * Pb.cwiseAbs().maxCoeff()) << c.name;
      EXPECT_LE((Ja - Jb).cwiseAbs().maxCoeff(), 1e-12 * Jb.cwiseAbs().maxCoeff()) << c.name;
    }
  }
}

TEST(Kb4Test, TemplatedAndAnalyticProjectionsAgree) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points = model_checks::sample_valid_points<M>(p.data(), 2000, 41);
    for (const Eigen::Vector3d& q : special_points(p.data(), 42)) points.push_back(q);
    for (const Eigen::Vector3d& q : points) {
      // The same operations: the same bits, or an ulp or two where a compiler fuses
      // multiply-adds differently in the two (-ffp-contract).
      model_checks::expect_projections_agree<M>(p.data(), q, 1e-15);
    }
  }
}

TEST(Kb4Test, RoundTrips) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points = model_checks::sample_valid_points<M>(p.data(), 3000, 51);
    for (const Eigen::Vector3d& q : special_points(p.data(), 52)) {
      // The last special points are within 1e-4 and 1e-6 of a fold, where an angle error
      // is a pixel error divided by a slope near 0.
      if (angle_between(q, Eigen::Vector3d::UnitZ()) < M::max_angle(p.data()) * (1.0 - 1e-3)) {
        points.push_back(q);
      }
    }
    for (const Eigen::Vector3d& q : points) model_checks::expect_round_trip<M>(p.data(), q, 1e-10);
  }
}

TEST(Kb4Test, UnprojectsThePrincipalPointToTheAxis) {
  const Params p = make_params(kSets[2]);
  Eigen::Vector3d b;
  ASSERT_TRUE(M::unproject(p.data(), Eigen::Vector2d(p[kCx], p[kCy]), &b));
  EXPECT_EQ(b, Eigen::Vector3d::UnitZ());
  for (const Eigen::Vector2d& d : {Eigen::Vector2d(1e-7, 0.0), Eigen::Vector2d(-3e-9, 2e-9)}) {
    ASSERT_TRUE(M::unproject(p.data(), Eigen::Vector2d(p[kCx], p[kCy]) + d, &b));
    Eigen::Vector2d back;
    ASSERT_TRUE(M::project(p.data(), b, &back, nullptr, nullptr));
    EXPECT_LE((back - Eigen::Vector2d(p[kCx], p[kCy]) - d).norm(), 1e-12);
  }
}

TEST(Kb4Test, MaxAngle) {
  EXPECT_EQ(M::max_angle(make_params(kSets[0]).data()), M_PI);
  EXPECT_EQ(M::max_angle(make_params(kSets[1]).data()), M_PI);
  EXPECT_EQ(M::max_angle(make_params(kSets[2]).data()), M_PI);
  EXPECT_NEAR(M::max_angle(make_params(kSets[3]).data()), std::sqrt(1.0 / 0.3), 1e-12);
  // Fold where 1 - 0.6 t^2 + 0.05 t^4 = 0 first: t^2 = (0.6 - sqrt(0.36 - 0.2)) / 0.1.
  EXPECT_NEAR(M::max_angle(make_params(kSets[4]).data()), std::sqrt(6.0 - std::sqrt(16.0)),
              1e-12);
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    EXPECT_EQ(detail::kb4_valid_angle(p.data()), M::max_angle(p.data()));
    double slope;
    const double a = M::max_angle(p.data());
    M::distort_angle(p.data(), a * (1.0 - 1e-9), &slope);
    EXPECT_GT(slope, 0.0) << c.name;
  }
  // The cache follows the coefficients.
  Params p = make_params(kSets[3]);
  const double a1 = detail::kb4_valid_angle(p.data());
  p[M::kK1] = -0.2;
  EXPECT_NEAR(detail::kb4_valid_angle(p.data()), std::sqrt(1.0 / 0.6), 1e-12);
  p[M::kK1] = -0.1;
  EXPECT_EQ(detail::kb4_valid_angle(p.data()), a1);
}

// The cheap bound in front of the memo decides as max_angle() does, and the memo answers
// right for cameras that alternate (a rig's: issue 11), more of them than it holds too.
TEST(Kb4Test, ValidAngleTestAgreesWithMaxAngleForAlternatingCameras) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Params> cameras;
  for (int c = 0; c < 12; ++c) {
    Params p = make_params(kSets[0]);
    p[M::kK1] = 0.3 * u(rng);
    p[M::kK2] = 0.1 * u(rng);
    p[M::kK3] = 0.03 * u(rng);
    p[M::kK4] = 0.01 * u(rng);
    cameras.push_back(p);
  }
  int folded = 0;
  for (int i = 0; i < 20000; ++i) {
    const Params& p = cameras[static_cast<size_t>(i) % (i < 10000 ? 2 : cameras.size())];
    const double theta = M_PI * 0.5 * (u(rng) + 1.0);
    const double max_angle = M::max_angle(p.data());
    ASSERT_EQ(detail::kb4_within_valid_angle(p.data(), theta), theta <= max_angle)
        << "theta " << theta << " max_angle " << max_angle;
    ASSERT_EQ(detail::kb4_valid_angle(p.data()), max_angle);
    if (max_angle < M_PI) ++folded;
  }
  EXPECT_GT(folded, 1000);  // the fallback path is exercised, not only the bound
}

TEST(Kb4Test, ValidityEdge) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    model_checks::expect_validity_edge<M>(p.data(), 1e-3, 1e-10);
  }
}

TEST(Kb4Test, RefusesRaysAndPixelsBeyondTheFold) {
  for (int s : {3, 4}) {
    SCOPED_TRACE(kSets[s].name);
    const Params p = make_params(kSets[s]);
    const double a = M::max_angle(p.data());
    const double edge = M::distort_angle(p.data(), a, nullptr);  // theta_d at the fold
    for (double phi = 0.1; phi < 2.0 * M_PI; phi += 0.5) {
      for (double theta = a + 1e-9; theta < M_PI; theta += 0.05) {
        model_checks::expect_project_refuses<M>(p.data(), ray(theta, phi, 1.5));
      }
      const Eigen::Vector2d dir(std::cos(phi), std::sin(phi));
      const auto pixel_at = [&](double theta_d) {
        const Eigen::Vector2d xy = theta_d * dir;
        return Eigen::Vector2d(p[kFx] * xy.x() + p[kSkew] * xy.y() + p[kCx],
                               p[kFy] * xy.y() + p[kCy]);
      };
      for (double f : {1.0 + 1e-9, 1.001, 1.5, 10.0}) {
        model_checks::expect_unproject_refuses<M>(p.data(), pixel_at(edge * f));
      }
      Eigen::Vector3d b;
      ASSERT_TRUE(M::unproject(p.data(), pixel_at(edge * (1.0 - 1e-9)), &b));
      EXPECT_LE(angle_between(b, Eigen::Vector3d::UnitZ()), a);
    }
  }
}

TEST(Kb4Test, BehindTheCamera) {
  const Params p = make_params(kSets[1]);
  // The axis behind the camera, and the centre, have no image.
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d(0.0, 0.0, -1.0));
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d(0.0, 0.0, -1e-300));
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d::Zero());
  // Just off it they do (max_angle = pi), at the rim of the image circle.
  const double rim = M::distort_angle(p.data(), M_PI, nullptr);
  for (double phi : {0.0, 1.0, 2.5}) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(M::project(p.data(), ray(M_PI - 1e-12, phi), &pixel, nullptr, nullptr));
    const double y = (pixel.y() - p[kCy]) / p[kFy];
    const double x = (pixel.x() - p[kCx] - p[kSkew] * y) / p[kFx];
    EXPECT_NEAR(std::hypot(x, y), rim, 1e-9);
    model_checks::expect_jacobians_match_jets<M>(p.data(), ray(M_PI - 1e-9, phi), 1e-10);
  }
  // Pixels beyond the rim have no preimage.
  Eigen::Vector2d beyond(p[kCx] + p[kFx] * rim * 1.0001, p[kCy]);
  model_checks::expect_unproject_refuses<M>(p.data(), beyond);
}

// Near the axis behind the camera the tangential stretch theta_d / r (~1e9) dwarfs the
// radial one d theta_d / d r; in the plane Y = 0, d x / d X is the radial one alone,
// Q Z / (X^2 + Z^2), and the analytic Jacobian keeps it to the bit's precision (f + 2 X^2
// f_r2, as the Jets compute it, would leave 1e-16 of f).
TEST(Kb4Test, RadialStretchBehindTheCameraIsExact) {
  const Params p = make_params(kSets[1]);
  for (double X : {1e-9, 1e-6, 1e-3}) {
    const double Z = -1.0;
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(M::project(p.data(), Eigen::Vector3d(X, 0.0, Z), &pixel, nullptr, &J));
    const double theta = std::atan2(X, Z);
    double Q;
    M::distort_angle(p.data(), theta, &Q);
    const double expected = p[kFx] * Q * Z / (X * X + Z * Z);
    EXPECT_NEAR(J(0, 0), expected, 1e-13 * std::abs(expected)) << X;
    EXPECT_EQ(J(1, 0), 0.0);
  }
}

TEST(Kb4Test, NonFiniteInputIsRefused) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    model_checks::expect_nonfinite_refused<M>(p.data());
    model_checks::expect_params_valid_rejects<M>(p.data());
  }
  // Non-finite parameters give no NaN pixel: project refuses.
  Params p = make_params(kSets[1]);
  p[M::kK3] = std::numeric_limits<double>::quiet_NaN();
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d(0.3, 0.2, 1.0));
  Eigen::Vector3d b = Eigen::Vector3d::Constant(7.0);
  EXPECT_FALSE(M::unproject(p.data(), Eigen::Vector2d(700.0, 500.0), &b));
  EXPECT_EQ(b, Eigen::Vector3d::Constant(7.0));
  p = make_params(kSets[1]);
  p[kFx] = std::numeric_limits<double>::infinity();
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d(0.3, 0.2, 1.0));
}

// The projection depends on the direction only, at any scale that is finite and normal: no
// overflow of X^2 at 1e200, no underflow at 1e-200; d pixel / d p_cam scales as 1 / scale.
TEST(Kb4Test, AnyFiniteScale) {
  const Params p = make_params(kSets[2]);
  for (const Eigen::Vector3d& d :
       {Eigen::Vector3d(0.3, -0.2, 1.0), Eigen::Vector3d(1.0, 0.5, -0.3),
        Eigen::Vector3d(1e-6, 0.0, 1.0)}) {
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(M::project(p.data(), d, &pixel, nullptr, &J));
    for (double s : {1e-200, 1e-100, 1e100, 1e200, 1e300}) {
      Eigen::Vector2d scaled;
      Eigen::Matrix<double, 2, 3> Js;
      ASSERT_TRUE(M::project(p.data(), s * d, &scaled, nullptr, &Js)) << s;
      EXPECT_LE((scaled - pixel).norm(), 1e-10) << s;
      EXPECT_LE((Js * s - J).cwiseAbs().maxCoeff(), 1e-12 * J.cwiseAbs().maxCoeff()) << s;
    }
    // All coordinates subnormal: refused (d pixel / d p_cam, ~1e310, would overflow).
    model_checks::expect_project_refuses<M>(p.data(), 1e-310 * d);
  }
}

// model_checks.h on a type list, as a test over every model does.
template <class Model>
class GenericModelChecks : public ::testing::Test {};
using Models = ::testing::Types<Kb4Model>;
TYPED_TEST_SUITE(GenericModelChecks, Models);

TYPED_TEST(GenericModelChecks, AllChecks) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    model_checks::expect_generic_checks<TypeParam>(p.data(), 61, 1000);
  }
}

}  // namespace
}  // namespace camcalib
