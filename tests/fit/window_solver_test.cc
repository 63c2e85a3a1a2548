#include "fit/detail/window_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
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

// --- vectors --------------------------------------------------------------------------------

// The length of the vector of the components' errors at each sample of [0, n), the keys of each
// component evaluated by Channel (not by the solver's rows).
std::vector<double> ErrorLengths(const std::vector<std::vector<WindowKey>>& keys,
                                 const std::vector<std::vector<double>>& y,
                                 const std::vector<double>& t) {
  std::vector<double> sq(t.size(), 0.0);
  for (std::size_t g = 0; g < keys.size(); ++g) {
    std::vector<Keyframe> k;
    for (const WindowKey& w : keys[g]) k.push_back(Key(w.time, w.v, w.in, w.out));
    const std::vector<double> f = SampleKeys(k, t);
    for (std::size_t i = 0; i < t.size(); ++i) sq[i] += (f[i] - y[g][i]) * (f[i] - y[g][i]);
  }
  for (double& e : sq) e = std::sqrt(e);
  return sq;
}

// Three smooth components over 0.6 s, and windows of three keys (0, 0.3, 0.6 s) for each.
struct VectorWindow {
  std::vector<double> t = testing::UniformTimes(61, 0.01);
  std::vector<std::vector<double>> y;
  std::vector<std::vector<WindowKey>> keys;
  explicit VectorWindow(std::uint64_t seed, std::size_t G = 3) {
    std::mt19937_64 rng(seed);
    for (std::size_t g = 0; g < G; ++g) {
      y.push_back(testing::SmoothSignal(t, rng, 1.0, 1.5));
      keys.push_back({Start(0, y[g][0], 0), Start(0.3, y[g][30], 0), Start(0.6, y[g][60], 0)});
    }
  }
  bool Solve(double tol, bool fixed_first = false) {
    std::vector<const double*> ys;
    std::vector<WindowKey*> ws;
    for (std::size_t g = 0; g < y.size(); ++g)
      ys.push_back(y[g].data()), ws.push_back(keys[g].data());
    WindowSolver solver;
    return solver.SolveVector(t.data(), ys.data(), y.size(), 0, 60, ws.data(), 3, fixed_first,
                              false, true, 0.01, 0.01, tol, 16);
  }
};

// The smallest tolerance a window meets (bisection), solved by `meets`.
template <class F>
double Smallest(F meets) {
  double lo = 1e-7, hi = 1.0;
  for (int step = 0; step < 40; ++step) {
    const double mid = std::sqrt(lo * hi);
    (meets(mid) ? hi : lo) = mid;
  }
  return hi;
}

TEST(WindowSolverTest, AVectorKeepsTheLengthOfItsErrorsWithinTolerance) {
  // At the smallest tolerance the vector meets, every sample's error vector is within it as
  // Channel evaluates the keys, and reaches it (the solve does not stop short). That tolerance is
  // near the largest of the components' own smallest tolerances (one component's error
  // dominates the length), far below what fitting each component to tol / sqrt(3) (which also
  // bounds the length by tol) needs: sqrt(3) times theirs.
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    SCOPED_TRACE(seed);
    const double tol = Smallest([&](double x) { return VectorWindow(seed).Solve(x); });
    VectorWindow v(seed);
    ASSERT_TRUE(v.Solve(tol));
    const std::vector<double> lengths = ErrorLengths(v.keys, v.y, v.t);
    const double longest = *std::max_element(lengths.begin(), lengths.end());
    EXPECT_LE(longest, tol * (1 + 1e-12));
    EXPECT_GT(longest, 0.95 * tol);
    double apart = 0;
    for (std::size_t g = 0; g < v.y.size(); ++g)
      apart = std::max(apart, Smallest([&](double x) {
                         VectorWindow w(seed);
                         WindowSolver solver;
                         return solver.Solve(w.t.data(), w.y[g].data(), 0, 60, w.keys[g].data(), 3,
                                             false, false, true, 0.01, 0.01, x, 16);
                       }));
    EXPECT_LE(tol, 1.3 * apart);
    EXPECT_GE(tol, 0.95 * apart);
  }
}

TEST(WindowSolverTest, AVectorOfOneIsOneChannelAndFixedKeysStay) {
  // One component: the same window as Solve's, to rounding; a fixed first key stays as it is in
  // every component; a window no keys can bring within is refused with the keys unchanged.
  VectorWindow v(4, 1);
  ASSERT_TRUE(v.Solve(0.05));
  VectorWindow w(4, 1);
  WindowSolver solver;
  ASSERT_TRUE(solver.Solve(w.t.data(), w.y[0].data(), 0, 60, w.keys[0].data(), 3, false, false,
                           true, 0.01, 0.01, 0.05, 16));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(v.keys[0][k].v, w.keys[0][k].v, 1e-9);
    EXPECT_NEAR(v.keys[0][k].out, w.keys[0][k].out, 1e-7);
  }
  VectorWindow f(5, 4);
  std::vector<double> slope;
  for (std::size_t g = 0; g < 4; ++g) {
    slope.push_back((f.y[g][1] - f.y[g][0]) / 0.01);
    f.keys[g][0] = {0, f.y[g][0], 0.5, slope[g], 0, 0};
  }
  ASSERT_TRUE(f.Solve(0.05, /*fixed_first=*/true));
  for (std::size_t g = 0; g < 4; ++g) {
    EXPECT_EQ(f.keys[g][0].v, f.y[g][0]);
    EXPECT_EQ(f.keys[g][0].out, slope[g]);
    EXPECT_NE(f.keys[g][1].v, f.y[g][30]);  // the free keys solved for
  }
  const std::vector<double> lengths = ErrorLengths(f.keys, f.y, f.t);
  EXPECT_LE(*std::max_element(lengths.begin(), lengths.end()), 0.05);
  VectorWindow tight(6, 4);
  const auto before = tight.keys;
  EXPECT_FALSE(tight.Solve(1e-6));
  for (std::size_t g = 0; g < 4; ++g)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(tight.keys[g][k].v, before[g][k].v);
}

}  // namespace
}  // namespace keyfit
