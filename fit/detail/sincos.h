// sin and cos of half an angle given in degrees, for many angles at once: what forward
// kinematics spends most of its time on. Private to fit/.
#pragma once

#include <cstddef>

namespace keyfit::detail {

// s[i] = sin(deg[i] / 2 in radians), c[i] = cos(...), for i < n, within a few ulp of std::sin and
// std::cos for |deg| < 2^51 degrees (further out, the reduction loses whole turns). The angle is
// reduced exactly in degrees (deg - 180 k, k the nearest whole number of half turns of the half
// angle), then the Taylor series to x^15 / x^16 on [-pi/4, pi/4] (error below 1e-16); branch-free,
// so the loop vectorizes (an AVX2 version is chosen at run time).
void SinCosHalfDegrees(const double* deg, double* s, double* c, std::size_t n) noexcept;

}  // namespace keyfit::detail
