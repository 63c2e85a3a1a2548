#include "fit/detail/sincos.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace keyfit {
namespace {

// Against std::sin and std::cos over every quadrant, negative angles, exact multiples of 90
// degrees, and angles of many turns (fixed seed).
TEST(SinCosTest, HalfAnglesInDegreesMatchTheStandardLibrary) {
  std::vector<double> deg;
  for (int k = -12; k <= 12; ++k) deg.push_back(90.0 * k);  // quadrant edges
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> small(-720, 720), large(-1e6, 1e6);
  for (int i = 0; i < 5000; ++i) deg.push_back(small(rng));
  for (int i = 0; i < 1000; ++i) deg.push_back(large(rng));
  deg.push_back(1e-300);
  deg.push_back(-0.0);
  std::vector<double> s(deg.size()), c(deg.size());
  detail::SinCosHalfDegrees(deg.data(), s.data(), c.data(), deg.size());
  const double pi = 3.14159265358979323846;
  for (std::size_t i = 0; i < deg.size(); ++i) {
    // The reference halves the angle in radians; its own reduction of many turns errs by about
    // |deg| * 1e-16, so the bound grows with the angle.
    const double h = deg[i] * pi / 360;
    const double tol = 2e-16 * (1 + std::fabs(deg[i]));
    EXPECT_NEAR(s[i], std::sin(h), tol) << deg[i];
    EXPECT_NEAR(c[i], std::cos(h), tol) << deg[i];
  }
  // Exact where the answer is: a half turn of the half angle is (sin, cos) = (0, -1) for 360.
  EXPECT_EQ(s[16], 0.0);  // 360 degrees
  EXPECT_EQ(c[16], -1.0);
  EXPECT_EQ(s[12], 0.0);  // 0 degrees
  EXPECT_EQ(c[12], 1.0);
}

}  // namespace
}  // namespace keyfit
