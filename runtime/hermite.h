// The cubic Hermite basis: the one place where the formula is written. Evaluation (through the
// power-form coefficients below), baking and the fitter's least-squares rows all use it.
#pragma once

#include <array>

namespace keyfit {

// Weights of the four Hermite controls at normalized time u in [0, 1]:
//   f(u) = h00 p0 + h10 m0 + h01 p1 + h11 m1
// where p0, p1 are the end values and m0, m1 the end slopes multiplied by the span length.
struct HermiteWeights {
  double h00, h10, h01, h11;
};

inline constexpr HermiteWeights HermiteBasis(double u) noexcept {
  const double u2 = u * u;
  const double u3 = u2 * u;
  return {2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2};
}

// The weights of one sample in a span of dt seconds on the controls (p0, m0, p1, m1) with the
// slopes m0, m1 per second: f(t) = row . (p0, m0, p1, m1). The row of every least-squares and
// minimax problem the fitter solves, since f is linear in the controls.
inline constexpr std::array<double, 4> HermiteRow(double u, double dt) noexcept {
  const HermiteWeights h = HermiteBasis(u);
  return {h.h00, h.h10 * dt, h.h01, h.h11 * dt};
}

// Derivatives of the weights with respect to u.
inline constexpr HermiteWeights HermiteBasisDerivative(double u) noexcept {
  const double u2 = u * u;
  return {6 * u2 - 6 * u, 3 * u2 - 4 * u + 1, -6 * u2 + 6 * u, 3 * u2 - 2 * u};
}

// Power form f(u) = ((a u + b) u + c) u + d of the same cubic: the rows of the Hermite matrix
// (the coefficients of u^3, u^2, u, 1 in h00, h10, h01, h11) applied to (p0, m0, p1, m1).
struct CubicCoefficients {
  double a, b, c, d;
};

inline constexpr CubicCoefficients HermiteToCubic(double p0, double m0, double p1,
                                                  double m1) noexcept {
  return {2 * p0 + m0 - 2 * p1 + m1, -3 * p0 - 2 * m0 + 3 * p1 - m1, m0, p0};
}

inline constexpr double EvaluateCubic(const CubicCoefficients& k, double u) noexcept {
  return ((k.a * u + k.b) * u + k.c) * u + k.d;
}

inline constexpr double EvaluateCubicDerivative(const CubicCoefficients& k, double u) noexcept {
  return (3 * k.a * u + 2 * k.b) * u + k.c;
}

}  // namespace keyfit
