// The first fold of a radial mapping: shared by the radial models' max_angle()
// (pinhole-radtan, opencv8, kb4). Internal to the library.
#pragma once

#include <limits>

namespace camcalib {
namespace detail {
/// The smallest r > 0 where d/dr [r * radial(r)] = 1 + 3 a r^2 + 5 b r^4 + 7 c r^6 +
/// (further terms) reaches 0, for the polynomial `derivative(r2)` given as a callable of
/// r^2; infinity when it stays positive up to r = `r_limit`. Shared by the radial models.
template <typename F>
double first_fold_radius(const F& derivative, double r_limit) {
  // Scan in r (fine near 0, where folds of strong barrel lenses happen), then bisect.
  constexpr int kSteps = 4000;
  double previous_r = 0.0;
  for (int i = 1; i <= kSteps; ++i) {
    const double t = static_cast<double>(i) / kSteps;
    const double r = r_limit * t * t;
    const double d = derivative(r * r);
    if (!(d > 0.0)) {
      double lo = previous_r, hi = r;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (derivative(mid * mid) > 0.0) lo = mid; else hi = mid;
      }
      return lo;
    }
    previous_r = r;
  }
  return std::numeric_limits<double>::infinity();
}
}  // namespace detail

}  // namespace camcalib
