// opencv8 (OpenCV's rational model): analytic Jacobians against ceres::Jet, a long-double
// transcription of the equations, the same bits as pinhole-radtan without k4..k6,
// project/unproject round trips, max_angle (fold, denominator root, 85-degree cap) and the
// validity edge, non-finite input. cv::projectPoints agreement is in models_opencv_test.cc.
#include "camcalib/models/opencv8.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "camcalib/models/pinhole_radtan.h"
#include "models/model_checks.h"

namespace camcalib {
namespace {

using M = Opencv8Model;
using R = PinholeRadtanModel;
using model_checks::angle_between;
using model_checks::ray;
using Params = std::array<double, M::kNumParams>;

struct Coefficients {
  const char* name;
  double k[8];  // k1 k2 k3 p1 p2 k4 k5 k6: camcalib's order
};

const Coefficients kSets[] = {
    {"pinhole", {0, 0, 0, 0, 0, 0, 0, 0}},
    // A Brown-Conrady lens (the OpenCV sample's left camera, rounded), no rational terms.
    {"radtan", {-0.28, 0.07, -0.005, 1e-4, -2e-4, 0, 0, 0}},
    // Rational fits as OpenCV returns them for wide lenses: numerator and denominator of
    // similar size (max_angle the 85-degree cap).
    {"rational", {3.2, 1.1, 0.05, 3e-4, -1e-4, 3.5, 2.0, 0.3}},
    {"rational_wide", {22.4, 8.3, 0.2, 1e-4, 2e-4, 22.8, 15.1, 1.6}},
    // The region ends at the root of the denominator 1 - 0.5 r^2 (r = sqrt 2, 54.7 deg).
    {"pole", {0, 0, 0, 0, 0, -0.5, 0, 0}},
    // The region ends at the fold of r (1 - 0.3 r^2): r = sqrt(1 / 0.9) (46.5 deg).
    {"fold", {-0.3, 0, 0, 0, 0, 0, 0, 0}},
    {"mixed_fold", {0.1, -0.05, 0.01, 1e-4, -1e-4, 0.2, -0.1, 0.02}},
};

Params make_params(const Coefficients& c, double skew = 0.7) {
  Params p = {812.0, 809.5, 640.3, 479.6, skew};
  for (int i = 0; i < 8; ++i) p[kNumCommonParams + i] = c.k[i];
  return p;
}

// Near the axis (r = 0 exactly, 1e-9) and near the edge of the region.
std::vector<Eigen::Vector3d> special_points(const double* params) {
  const double a = M::max_angle(params);
  std::vector<Eigen::Vector3d> points = {{0.0, 0.0, 1.0}, {0.0, 0.0, 4.2}, {1e-9, 0.0, 1.0},
                                         {-7e-10, 7e-10, 1.0}, {0.0, 1e-9, 0.3}};
  for (double f : {1e-2, 1e-4, 1e-6}) {
    for (double phi : {0.3, 2.0, 4.4}) points.push_back(ray(a * (1.0 - f), phi, 1.7));
  }
  return points;
}

// The equations of opencv8.h in long double.
Eigen::Vector2d reference_pixel(const double* p, const Eigen::Vector3d& q) {
  const long double x = static_cast<long double>(q.x()) / q.z();
  const long double y = static_cast<long double>(q.y()) / q.z();
  const long double r2 = x * x + y * y;
  const long double k1 = p[5], k2 = p[6], k3 = p[7], p1 = p[8], p2 = p[9], k4 = p[10],
                    k5 = p[11], k6 = p[12];
  const long double radial = (1.0L + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2) /
                             (1.0L + k4 * r2 + k5 * r2 * r2 + k6 * r2 * r2 * r2);
  const long double xd = x * radial + 2.0L * p1 * x * y + p2 * (r2 + 2.0L * x * x);
  const long double yd = y * radial + p1 * (r2 + 2.0L * y * y) + 2.0L * p2 * x * y;
  return Eigen::Vector2d(static_cast<double>(p[0] * xd + p[4] * yd + p[2]),
                         static_cast<double>(p[1] * yd + p[3]));
}

TEST(Opencv8Test, Constants) {
  EXPECT_EQ(M::kId, CameraModel::kOpencv8);
  EXPECT_STREQ(M::kName, "opencv8");
  EXPECT_EQ(M::kNumParams, 13);
  const char* names[] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2",
                         "k3", "p1", "p2", "k4", "k5", "k6"};
  for (int i = 0; i < M::kNumParams; ++i) EXPECT_STREQ(M::kParamNames[i], names[i]);
  // pinhole-radtan's parameters first, in its order: its linear initialisation applies.
  for (int i = 0; i < R::kNumParams; ++i) EXPECT_STREQ(M::kParamNames[i], R::kParamNames[i]);
  EXPECT_EQ(M::kInit, InitMethod::kPinholeClosedForm);
  // OpenCV's (and ROS rational_polynomial's) order: k1 k2 p1 p2 k3 k4 k5 k6.
  const char* opencv[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  for (int i = 0; i < 8; ++i) EXPECT_STREQ(M::kOpencvOrder[i], opencv[i]);
  EXPECT_STREQ(M::kRosDistortionModel, "rational_polynomial");
  EXPECT_EQ(M::kKalibrCameraModel, nullptr);
  EXPECT_EQ(M::kKalibrDistortionModel, nullptr);
  EXPECT_EQ(M::kKalibrIntrinsics.size(), 0u);
  EXPECT_EQ(M::kKalibrDistortion.size(), 0u);
  Params p = make_params(kSets[3]);
  M::initial_coefficients(p.data());
  for (int i = kNumCommonParams; i < M::kNumParams; ++i) EXPECT_EQ(p[i], 0.0);
}

TEST(Opencv8Test, MatchesLongDoubleTranscription) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points = model_checks::sample_valid_points<M>(p.data(), 2000, 5);
    for (const Eigen::Vector3d& q : special_points(p.data())) points.push_back(q);
    for (const Eigen::Vector3d& q : points) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(M::project(p.data(), q, &pixel, nullptr, nullptr)) << c.name;
      const Eigen::Vector2d expected = reference_pixel(p.data(), q);
      // Relative to the size of the image-plane point: near the pole it is 1e6 and more,
      // and its rounding there is the denominator's (1e-16 / 1e-6 relative).
      const double tol = c.k[5] < 0.0 ? 1e-9 : 1e-12;
      EXPECT_LE((pixel - expected).cwiseAbs().maxCoeff(),
                tol * std::max(1.0, expected.cwiseAbs().maxCoeff()))
          << c.name << ": " << model_checks::describe_point(q);
    }
  }
}

// k4 = k5 = k6 = 0: pinhole-radtan's pixels, Jacobians and bearings, to the bit.
TEST(Opencv8Test, IsPinholeRadtanWithoutRationalTerms) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double radtan[R::kNumParams] = {
        800 + 100 * u(rng),  800 + 100 * u(rng), 640 + 30 * u(rng), 480 + 30 * u(rng),
        u(rng),              -0.3 + 0.1 * u(rng), 0.1 * u(rng),     0.02 * u(rng),
        0.002 * u(rng),      0.002 * u(rng)};
    Params p{};
    std::copy(radtan, radtan + R::kNumParams, p.begin());
    EXPECT_NEAR(M::max_angle(p.data()), R::max_angle(radtan), 1e-12);
    // Not within 2% of a fold: there the tangential terms fold the mapping before the
    // radial part does (opencv8.h), and a bearing need not be the ray's.
    const double top = std::min(M::max_angle(p.data()), R::max_angle(radtan)) * 0.98;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d q = ray(top * 0.5 * (1.0 + u(rng)), M_PI * u(rng), 2.0 + u(rng));
      Eigen::Vector2d pm, pr;
      Eigen::Matrix<double, 2, M::kNumParams> Jm;
      Eigen::Matrix<double, 2, R::kNumParams> Jr;
      Eigen::Matrix<double, 2, 3> Qm, Qr;
      ASSERT_TRUE(M::project(p.data(), q, &pm, &Jm, &Qm));
      ASSERT_TRUE(R::project(radtan, q, &pr, &Jr, &Qr));
      EXPECT_EQ(pm, pr);
      EXPECT_EQ(Jm.leftCols<R::kNumParams>(), Jr);
      EXPECT_EQ(Qm, Qr);
      double tm[2], tr[2];
      ASSERT_TRUE(M::project(p.data(), q.data(), tm));
      ASSERT_TRUE(R::project(radtan, q.data(), tr));
      EXPECT_EQ(tm[0], tr[0]);
      EXPECT_EQ(tm[1], tr[1]);
      // The bearings: pinhole-radtan's unproject stops at a residual of 1e-12 (and can miss
      // near its fold, starting from x_d), opencv8's iterates to the rounding floor.
      Eigen::Vector3d bm;
      ASSERT_TRUE(M::unproject(p.data(), pm, &bm));
      EXPECT_LE(angle_between(bm, q), 1e-10);
    }
  }
}

TEST(Opencv8Test, JacobiansMatchJets) {
  double worst = 0.0;
  for (const Coefficients& c : kSets) {
    for (double skew : {0.0, 0.7}) {
      const Params p = make_params(c, skew);
      std::vector<Eigen::Vector3d> points =
          model_checks::sample_valid_points<M>(p.data(), 3000, 11);
      for (const Eigen::Vector3d& q : special_points(p.data())) points.push_back(q);
      double set_worst = 0.0;
      for (const Eigen::Vector3d& q : points) {
        set_worst =
            std::max(set_worst, model_checks::expect_jacobians_match_jets<M>(p.data(), q, 1e-10));
      }
      std::printf("  opencv8 %-13s skew %.1f: max Jacobian error %.2e over %zu points\n",
                  c.name, skew, set_worst, points.size());
      worst = std::max(worst, set_worst);
    }
  }
  std::printf("  opencv8: max Jacobian error %.2e\n", worst);
  EXPECT_LE(worst, 1e-10);
}

TEST(Opencv8Test, TemplatedAndAnalyticProjectionsAgree) {
  for (const Coefficients& c : kSets) {
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points = model_checks::sample_valid_points<M>(p.data(), 2000, 13);
    for (const Eigen::Vector3d& q : special_points(p.data())) points.push_back(q);
    // x = X / Z in the templated project, X * (1 / Z) in the analytic one (pinhole-radtan's
    // operations, each): an ulp of x apart; near the pole that ulp is amplified.
    const double tol = c.k[5] < 0.0 ? 1e-9 : 1e-13;
    for (const Eigen::Vector3d& q : points) {
      model_checks::expect_projections_agree<M>(p.data(), q, tol);
    }
  }
}

TEST(Opencv8Test, RoundTrips) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    std::vector<Eigen::Vector3d> points = model_checks::sample_valid_points<M>(p.data(), 3000, 17);
    for (const Eigen::Vector3d& q : special_points(p.data())) {
      // Not within 1e-4 of a fold: there an angle error is a residual over a slope near 0.
      if (angle_between(q, Eigen::Vector3d::UnitZ()) < M::max_angle(p.data()) * (1.0 - 1e-3)) {
        points.push_back(q);
      }
    }
    for (const Eigen::Vector3d& q : points) model_checks::expect_round_trip<M>(p.data(), q, 1e-10);
  }
}

TEST(Opencv8Test, MaxAngle) {
  const double cap = std::atan(M::kMaxRadius);
  EXPECT_EQ(M::max_angle(make_params(kSets[0]).data()), cap);
  EXPECT_EQ(M::max_angle(make_params(kSets[2]).data()), cap);
  EXPECT_EQ(M::max_angle(make_params(kSets[3]).data()), cap);
  EXPECT_NEAR(M::max_radius(make_params(kSets[4]).data()), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(M::max_radius(make_params(kSets[5]).data()), std::sqrt(1.0 / 0.9), 1e-12);
  // A pole before the fold ends the region at the pole, and a fold before the pole at
  // the fold: k1 = -0.3 folds at 1.054; 1 - r^2 has its root at 1, 1 - 0.25 r^2 at 2.
  Params p = make_params(kSets[5]);
  p[M::kK4] = -1.0;
  EXPECT_NEAR(M::max_radius(p.data()), 1.0, 1e-12);
  p[M::kK4] = -0.25;
  const double r = M::max_radius(p.data());
  EXPECT_LT(r, 2.0);
  // There d/dr [r N / D] = (N D + 2 r2 (N' D - N D')) / D^2 = 0.
  const double r2 = r * r, N = 1 - 0.3 * r2, D = 1 - 0.25 * r2;
  EXPECT_NEAR(N * D + 2 * r2 * (-0.3 * D + 0.25 * N), 0.0, 1e-12);
  for (const Coefficients& c : kSets) {
    const Params q = make_params(c);
    EXPECT_EQ(detail::opencv8_valid_radius(q.data()), M::max_radius(q.data())) << c.name;
    EXPECT_DOUBLE_EQ(M::max_angle(q.data()), std::atan(M::max_radius(q.data())));
  }
  // The cache follows the coefficients.
  EXPECT_NEAR(detail::opencv8_valid_radius(p.data()), r, 0.0);
  p[M::kK4] = -1.0;
  EXPECT_NEAR(detail::opencv8_valid_radius(p.data()), 1.0, 1e-12);
  // Alternating between the sets (a rig's cameras: issue 11), more than the memo holds.
  for (int round = 0; round < 3; ++round) {
    for (const Coefficients& c : kSets) {
      const Params q = make_params(c);
      EXPECT_EQ(detail::opencv8_valid_radius(q.data()), M::max_radius(q.data())) << c.name;
      EXPECT_NEAR(detail::opencv8_valid_radius(p.data()), 1.0, 1e-12);
    }
  }
}

TEST(Opencv8Test, ValidityEdge) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    model_checks::expect_validity_edge<M>(make_params(c).data(), 1e-3, 1e-10);
  }
}

TEST(Opencv8Test, RefusesPointsBeyondTheRegion) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    const double a = M::max_angle(p.data());
    for (double phi = 0.1; phi < 2.0 * M_PI; phi += 0.7) {
      for (double theta = a + 1e-9; theta < M_PI; theta += 0.07) {
        model_checks::expect_project_refuses<M>(p.data(), ray(theta, phi, 1.5));
      }
    }
    for (const Eigen::Vector3d& q :
         {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, 0.0, 0.0),
          Eigen::Vector3d(0.0, 0.0, -1.0), Eigen::Vector3d(0.1, 0.1, -1.0),
          Eigen::Vector3d(0.1, 0.1, -0.0)}) {
      model_checks::expect_project_refuses<M>(p.data(), q);
    }
  }
  // Beyond the pole the denominator is negative: refused, not mirrored through it.
  const Params pole = make_params(kSets[4]);
  for (double r : {std::sqrt(2.0) * (1 + 1e-12), 1.5, 3.0, 10.0}) {
    model_checks::expect_project_refuses<M>(pole.data(), Eigen::Vector3d(r, 0.0, 1.0));
  }
  // Pixels beyond the image of the fold have no preimage in the region.
  const Params fold = make_params(kSets[5]);
  const double r_max = M::max_radius(fold.data());
  const double edge = r_max * (1.0 - 0.3 * r_max * r_max);
  for (double f : {1.0 + 1e-9, 1.01, 2.0}) {
    model_checks::expect_unproject_refuses<M>(
        fold.data(), Eigen::Vector2d(fold[kCx] + fold[kFx] * edge * f, fold[kCy]));
  }
}

TEST(Opencv8Test, NonFiniteInputIsRefused) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    const Params p = make_params(c);
    model_checks::expect_nonfinite_refused<M>(p.data());
    model_checks::expect_params_valid_rejects<M>(p.data());
  }
  Params p = make_params(kSets[2]);
  p[M::kK5] = std::numeric_limits<double>::quiet_NaN();
  model_checks::expect_project_refuses<M>(p.data(), Eigen::Vector3d(0.3, 0.2, 1.0));
  Eigen::Vector3d b = Eigen::Vector3d::Constant(7.0);
  EXPECT_FALSE(M::unproject(p.data(), Eigen::Vector2d(700.0, 500.0), &b));
  EXPECT_EQ(b, Eigen::Vector3d::Constant(7.0));
  // x / Z overflows: refused, no inf.
  model_checks::expect_project_refuses<M>(make_params(kSets[1]).data(),
                                          Eigen::Vector3d(1e300, 0.0, 1e-300));
}

TEST(Opencv8Test, UndistortFromFarStart) {
  // A strong rational barrel lens: x_d is far inside x; the radial start puts Gauss-Newton
  // next to the answer.
  const Params p = make_params(kSets[3]);
  for (double deg : {30.0, 60.0, 80.0, 84.9}) {
    const double theta = deg * M_PI / 180.0;
    const Eigen::Vector2d xy(std::tan(theta) * 0.6, std::tan(theta) * 0.8);
    const Eigen::Vector2d xy_d = M::distort_point(p.data(), xy, nullptr, nullptr);
    Eigen::Vector2d back;
    const UndistortResult r = undistort_opencv8(p.data(), xy_d, M::max_radius(p.data()), &back);
    EXPECT_TRUE(r.converged) << deg;
    EXPECT_LE((back - xy).norm(), 1e-12 * xy.norm()) << deg;
  }
  Eigen::Vector2d back;
  EXPECT_FALSE(undistort_opencv8(p.data(), Eigen::Vector2d(NAN, 0.0), 1.0, &back).converged);
}

template <class Model>
class GenericModelChecks : public ::testing::Test {};
using Models = ::testing::Types<Opencv8Model>;
TYPED_TEST_SUITE(GenericModelChecks, Models);

TYPED_TEST(GenericModelChecks, AllChecks) {
  for (const Coefficients& c : kSets) {
    SCOPED_TRACE(c.name);
    model_checks::expect_generic_checks<TypeParam>(make_params(c).data(), 19, 1000);
  }
}

}  // namespace
}  // namespace camcalib
