#include "fit/detail/window_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "runtime/channel.h"
#include "test_util.h"

namespace keyfit {
namespace {

using detail::WindowKey;
using detail::WindowSolver;

// Samples of a channel of fixed keys, evaluated by Channel (independent of the solver's rows).
std::vector<double> SampleKeys(const std::vector<Keyframe>& keys, const std::vector<double>& t) {
  const Channel channel(keys);
  std::vector<double> y;
  for (double x : t) y.push_back(channel.Evaluate(x));
  return y;
}

Keyframe Key(double t, double v, double in, double out) {
  Keyframe k{t, v};
  k.in_slope_per_s = in;
  k.out_slope_per_s = out;
  k.in_rule = k.out_rule = TangentRule::kFixed;
  return k;
}

// A window key with a rough start, and the data's value and slope as its prior.
WindowKey Start(double time, double prior_v, double prior_m) {
  return {time, prior_v, prior_m, prior_m, prior_v, prior_m};
}

TEST(WindowSolverTest, RecoversTheKeysOfAHermiteCurve) {
  const auto t = testing::UniformTimes(61, 0.01);  // 0 .. 0.6 s
  const std::vector<Keyframe> truth = {Key(0, 2, 0, 30), Key(0.25, -1, -10, 5), Key(0.6, 4, 12, 0)};
  const std::vector<double> y = SampleKeys(truth, t);
  WindowSolver solver;
  WindowKey w[3] = {Start(0, 0, 0), Start(0.25, 0, 0), Start(0.6, 0, 0)};
  // Broken tangents, nothing fixed, a negligible pull: the least-squares solution is the curve.
  ASSERT_TRUE(
      solver.Solve(t.data(), y.data(), 0, 60, w, 3, false, false, true, 1e-12, 0.01, 1e-6, 8));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(w[k].v, truth[k].value, 1e-6) << k;
    if (k > 0) {
      EXPECT_NEAR(w[k].in, truth[k].in_slope_per_s, 1e-4) << k;
    }
    if (k < 2) {
      EXPECT_NEAR(w[k].out, truth[k].out_slope_per_s, 1e-4) << k;
    }
  }
}

// A NaN among the samples makes every residual NaN: the worst residual is NaN (a maximum that
// passed NaNs over said 0, within any tolerance), and the solve says it failed.
TEST(WindowSolverTest, ANaNSampleIsAFailureNotAFit) {
  const auto t = testing::UniformTimes(61, 0.01);
  const std::vector<Keyframe> truth = {Key(0, 2, 0, 30), Key(0.25, -1, -10, 5), Key(0.6, 4, 12, 0)};
  std::vector<double> y = SampleKeys(truth, t);
  y[30] = std::nan("");
  WindowSolver solver;
  WindowKey w[3] = {Start(0, 0, 0), Start(0.25, 0, 0), Start(0.6, 0, 0)};
  EXPECT_FALSE(
      solver.Solve(t.data(), y.data(), 0, 60, w, 3, false, false, true, 1e-12, 0.01, 1e-6, 8));
}

TEST(WindowSolverTest, HoldsFixedKeysAndSolvesTheRest) {
  const auto t = testing::UniformTimes(41, 0.01);
  const std::vector<Keyframe> truth = {Key(0, 1, 0, -8), Key(0.2, 3, 6, 6), Key(0.4, 0, -2, 0)};
  const std::vector<double> y = SampleKeys(truth, t);
  WindowSolver solver;
  WindowKey w[3] = {{0, 1, 0, -8, 1, -8}, Start(0.2, 0, 0), {0.4, 0, -2, -2, 0, -2}};
  ASSERT_TRUE(
      solver.Solve(t.data(), y.data(), 0, 40, w, 3, true, true, false, 1e-12, 0.01, 1e-6, 8));
  EXPECT_EQ(w[0].v, 1);  // untouched
  EXPECT_EQ(w[0].out, -8);
  EXPECT_EQ(w[2].v, 0);
  EXPECT_NEAR(w[1].v, 3, 1e-6);
  EXPECT_NEAR(w[1].in, 6, 1e-4);
  EXPECT_EQ(w[1].in, w[1].out);  // one slope
}

TEST(WindowSolverTest, RefusesAWindowItCannotBringWithinAndLeavesTheKeys) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 5);
  const auto t = testing::UniformTimes(50, 0.01);
  std::vector<double> y(t.size());
  for (double& v : y) v = noise(rng);
  WindowSolver solver;
  WindowKey w[2] = {Start(0, 0, 0), Start(t.back(), 0, 0)};
  EXPECT_FALSE(
      solver.Solve(t.data(), y.data(), 0, 49, w, 2, false, false, true, 0.01, 0.01, 0.1, 8));
  EXPECT_EQ(w[0].v, 0);
  EXPECT_EQ(w[1].out, 0);
}

// Lawson's reweighting reaches tolerances that plain least squares cannot: the smallest tolerance
// a window meets with 8 rounds is well under the one it meets with a single round.
TEST(WindowSolverTest, ReweightingMovesLeastSquaresTowardsMinimax) {
  const auto t = testing::UniformTimes(101, 0.01);
  std::vector<double> y(t.size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::fabs(t[i] - 0.37) * 10;  // a kink
  auto smallest = [&](int iterations) {
    double lo = 1e-3, hi = 10;
    for (int step = 0; step < 40; ++step) {
      const double mid = std::sqrt(lo * hi);
      WindowSolver solver;
      WindowKey w[2] = {Start(0, y[0], -10), Start(1, y[100], 10)};
      const bool ok = solver.Solve(t.data(), y.data(), 0, 100, w, 2, false, false, true, 0.01, 0.01,
                                   mid, iterations);
      (ok ? hi : lo) = mid;
    }
    return hi;
  };
  const double least_squares = smallest(1), minimax = smallest(8);
  EXPECT_LT(minimax, 0.9 * least_squares) << minimax << " vs " << least_squares;
}

}  // namespace
}  // namespace keyfit
