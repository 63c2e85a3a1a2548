#include "fit/lower_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fit/fitter.h"
#include "test_util.h"

namespace keyfit {
namespace {

TEST(LowerBoundTest, OneCubicIsOneSpan) {
  const std::vector<double> t = testing::UniformTimes(200, 0.01);
  std::vector<double> y;
  for (double x : t) y.push_back(3 * x * x * x - 2 * x * x + x - 5);
  EXPECT_EQ(LowerBoundSpans(t.data(), y.data(), t.size(), 1e-9), 1u);
}

TEST(LowerBoundTest, CubicPiecesApartNeedOneSpanEach) {
  // Five cubics 40 samples long, each shifted far from the last: no cubic spans two of them, and
  // each fits one, so the fewest spans is 5.
  std::vector<double> t, y;
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 40; ++i) {
      const double x = 0.01 * (k * 40 + i);
      t.push_back(x);
      y.push_back(100.0 * k + std::pow(x - k, 3) - 4 * (x - k));
    }
  EXPECT_EQ(LowerBoundSpans(t.data(), y.data(), t.size(), 1e-6), 5u);
  // With keys on samples, the span after a piece starts on its last sample, which no cubic of
  // the next piece passes: a span of its own at each of the four cuts (the last sample of one
  // piece and the first three of the next, then the rest of that piece).
  EXPECT_EQ(LowerBoundSpans(t.data(), y.data(), t.size(), 1e-6, BoundSpans::kSharingEnds), 9u);
}

TEST(LowerBoundTest, NoiseFarAboveTheToleranceNeedsASpanForEveryFourSamples) {
  // Any four samples fit a cubic; random values 1e6 times the tolerance almost never let a fifth.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<double> t = testing::UniformTimes(103, 0.01);
  std::vector<double> y;
  for (std::size_t i = 0; i < t.size(); ++i) y.push_back(u(rng));
  EXPECT_EQ(LowerBoundSpans(t.data(), y.data(), t.size(), 1e-6), 26u);  // ceil(103 / 4)
  // Sharing their ends, spans of four samples add three each: ceil(102 / 3).
  EXPECT_EQ(LowerBoundSpans(t.data(), y.data(), t.size(), 1e-6, BoundSpans::kSharingEnds), 34u);
}

TEST(LowerBoundTest, ABandOfTwiceTheToleranceIsOneFlatKey) {
  const Samples s = testing::MakeClip({"a.x"}, {{0.0, 0.15, -0.04, 0.1, 0.0, 0.19}},
                                      testing::UniformTimes(6, 0.1), 0.1);
  EXPECT_EQ(LowerBoundSpans(s, 0, 0.1), 1u);
  EXPECT_GT(LowerBoundSpans(s, 0, 0.01), 1u);
}

TEST(LowerBoundTest, AFitNeverHasFewerSpansThanTheBound) {
  // The bound holds against the fitter on random smooth signals (fixed seed), and so does the
  // bound for keys on samples, which the fitter's keys are (no jump here); it is the larger.
  std::mt19937_64 rng(17);
  const std::vector<double> t = testing::UniformTimes(600, 1.0 / 120);
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> y = testing::SmoothSignal(t, rng, 30, 3);
    const Samples s = testing::MakeClip({"j.Xrotation"}, {y}, t, 1.0 / 120);
    const std::size_t bound = LowerBoundSpans(s, 0, 0.5);
    FitOptions o;
    o.tolerance.rotation_deg = 0.5;
    const Clip clip = FitClip(s, o);
    const std::size_t on_samples = LowerBoundSpans(s, 0, 0.5, BoundSpans::kSharingEnds);
    EXPECT_GE(clip.channels[0].size() - 1, on_samples);
    EXPECT_GE(on_samples, bound);
    EXPECT_GT(bound, 1u);
  }
}

}  // namespace
}  // namespace keyfit
