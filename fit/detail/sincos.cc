#include "fit/detail/sincos.h"

#include <cmath>

#include "runtime/detail/portable.h"

namespace keyfit::detail {

KEYFIT_CLONES_AVX2 void SinCosHalfDegrees(const double* KEYFIT_RESTRICT deg,
                                          double* KEYFIT_RESTRICT s, double* KEYFIT_RESTRICT c,
                                          std::size_t n) noexcept {
  constexpr double kRadiansPerHalfDegree = 3.14159265358979323846 / 360.0;
  // Adding and subtracting 1.5 * 2^52 rounds to the nearest whole number (for |x| < 2^51) in
  // plain arithmetic, which vectorizes where nearbyint would be a call.
  constexpr double kRound = 6755399441055744.0;
  for (std::size_t i = 0; i < n; ++i) {
    // The half angle is r + k pi/2 with r = (deg - 180 k) / 2 in radians, |r| <= pi/4; the
    // subtraction is exact (both are within a factor of two, or k = 0).
    const double k = (deg[i] * (1.0 / 180.0) + kRound) - kRound;
    const double r = (deg[i] - 180.0 * k) * kRadiansPerHalfDegree;
    const double r2 = r * r;
    // Taylor series in Horner form: sin to r^15, cos to r^16.
    const double sr =
        r * (1 + r2 * (-1.0 / 6 +
                       r2 * (1.0 / 120 + r2 * (-1.0 / 5040 +
                                               r2 * (1.0 / 362880 +
                                                     r2 * (-1.0 / 39916800 +
                                                           r2 * (1.0 / 6227020800 +
                                                                 r2 * (-1.0 / 1307674368000))))))));
    const double cr =
        1 + r2 * (-0.5 +
                  r2 * (1.0 / 24 + r2 * (-1.0 / 720 +
                                         r2 * (1.0 / 40320 +
                                               r2 * (-1.0 / 3628800 +
                                                     r2 * (1.0 / 479001600 +
                                                           r2 * (-1.0 / 87178291200 +
                                                                 r2 * (1.0 / 20922789888000))))))));
    // Quadrant q = k mod 4: (sin, cos) = (sr, cr), (cr, -sr), (-sr, -cr), (-cr, sr). In
    // arithmetic alone (h = q >= 2, w = q odd, both 0 or 1), so the loop has no branch.
    const double q = k - 4.0 * (((k - 1.5) * 0.25 + kRound) - kRound);  // floor(k / 4) for whole k
    const double h = ((q - 0.5) * 0.5 + kRound) - kRound;
    const double w = q - 2.0 * h;
    const double sin_sign = 1.0 - 2.0 * h;
    const double cos_sign = 1.0 - 2.0 * (h + w - 2.0 * h * w);
    s[i] = sin_sign * (w * cr + (1.0 - w) * sr);
    c[i] = cos_sign * (w * sr + (1.0 - w) * cr);
  }
}

}  // namespace keyfit::detail
