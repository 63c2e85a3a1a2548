#include "runtime/channel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fit/checked_channel.h"  // header-only: MakeChannel
#include "runtime/hermite.h"

namespace keyfit {
namespace {

Keyframe Key(double t, double v, TangentRule rule = TangentRule::kSmooth) {
  Keyframe k;
  k.time_s = t;
  k.value = v;
  k.in_rule = k.out_rule = rule;
  return k;
}

// --- errors first ---------------------------------------------------------------------------

// Errors as values (the runtime throws nothing): Make says what is wrong and leaves the channel
// as it was; the constructor makes an empty channel; SetKeys keeps the old keys.
TEST(ChannelTest, RejectsKeysOutOfOrderNamingTheKey) {
  Channel c({Key(0, 0), Key(1, 7)});
  const std::string error = Channel::Make({Key(0, 0), Key(1, 1), Key(0.5, 2)},
                                          Extrapolation::kConstant, Extrapolation::kConstant, &c);
  EXPECT_EQ(error,
            "key 2: time 0.5 s is not after key 1's time 1 s (key times must increase strictly)");
  EXPECT_EQ(c.size(), 2u);
  EXPECT_EQ(c.Evaluate(1), 7);
  EXPECT_TRUE(Channel({Key(0, 0), Key(1, 1), Key(0.5, 2)}).empty());
  EXPECT_FALSE(c.SetKeys({Key(0, 0), Key(0, 1)}));
  EXPECT_EQ(c.Evaluate(1), 7);
  // Offline code's MakeChannel throws the same words.
  try {
    MakeChannel({Key(0, 0), Key(1, 1), Key(0.5, 2)});
    FAIL() << "no error";
  } catch (const ChannelError& e) {
    EXPECT_EQ(std::string(e.what()), error);
  }
}

TEST(ChannelTest, RejectsEqualTimesAndNonFiniteValues) {
  EXPECT_NE(CheckKeys({Key(0, 0), Key(0, 1)}), "");
  EXPECT_EQ(CheckKeys({Key(0, NAN)}), "key 0: value is not finite");
  EXPECT_EQ(CheckKeys({Key(INFINITY, 0)}), "key 0: time is not finite");
  Keyframe k = Key(0, 0, TangentRule::kFixed);
  k.in_slope_per_s = NAN;
  EXPECT_EQ(CheckKeys({k}), "key 0: slope is not finite");
  EXPECT_THROW(MakeChannel({k}), ChannelError);
  EXPECT_EQ(CheckKeys({Key(0, 0), Key(1, 1)}), "");
}

// --- the Hermite basis ----------------------------------------------------------------------

TEST(HermiteTest, ReproducesEndValuesAndSlopes) {
  const double p0 = 1.5, m0 = -2.0, p1 = 4.0, m1 = 0.75;
  const CubicCoefficients c = HermiteToCubic(p0, m0, p1, m1);
  EXPECT_DOUBLE_EQ(EvaluateCubic(c, 0), p0);
  EXPECT_DOUBLE_EQ(EvaluateCubic(c, 1), p1);
  EXPECT_DOUBLE_EQ(EvaluateCubicDerivative(c, 0), m0);
  EXPECT_DOUBLE_EQ(EvaluateCubicDerivative(c, 1), m1);
  for (double u : {0.0, 0.1, 0.37, 0.5, 0.9, 1.0}) {
    const HermiteWeights h = HermiteBasis(u);
    EXPECT_NEAR(h.h00 * p0 + h.h10 * m0 + h.h01 * p1 + h.h11 * m1, EvaluateCubic(c, u), 1e-14);
    const HermiteWeights d = HermiteBasisDerivative(u);
    EXPECT_NEAR(d.h00 * p0 + d.h10 * m0 + d.h01 * p1 + d.h11 * m1, EvaluateCubicDerivative(c, u),
                1e-13);
  }
  // The basis is a partition of unity on the values.
  const HermiteWeights h = HermiteBasis(0.3);
  EXPECT_NEAR(h.h00 + h.h01, 1.0, 1e-15);
}

// --- tangent rules, against slopes computed by hand -------------------------------------------

TEST(TangentRuleTest, EachRuleGivesItsSlope) {
  // Keys (0, 0), (1, 2), (3, 3): secants 2 and 0.5; Catmull-Rom at key 1: (3 - 0) / 3 = 1.
  auto slopes = [](TangentRule rule) {
    Channel c({Key(0, 0, rule), Key(1, 2, rule), Key(3, 3, rule)});
    return c.keys();
  };
  auto flat = slopes(TangentRule::kFlat);
  for (const Keyframe& k : flat) {
    EXPECT_EQ(k.in_slope_per_s, 0);
    EXPECT_EQ(k.out_slope_per_s, 0);
  }

  auto linear = slopes(TangentRule::kLinear);
  EXPECT_DOUBLE_EQ(linear[0].out_slope_per_s, 2.0);
  EXPECT_DOUBLE_EQ(linear[1].in_slope_per_s, 2.0);
  EXPECT_DOUBLE_EQ(linear[1].out_slope_per_s, 0.5);
  EXPECT_DOUBLE_EQ(linear[2].in_slope_per_s, 0.5);

  auto smooth = slopes(TangentRule::kSmooth);
  EXPECT_DOUBLE_EQ(smooth[1].in_slope_per_s, 1.0);
  EXPECT_DOUBLE_EQ(smooth[1].out_slope_per_s, 1.0);
  EXPECT_DOUBLE_EQ(smooth[0].out_slope_per_s, 2.0);  // linear at the ends
  EXPECT_DOUBLE_EQ(smooth[2].in_slope_per_s, 0.5);

  // Clamped: 1 is within 3x of both secants (2 and 0.5 -> limit 1.5), so Catmull-Rom stands.
  auto clamped = slopes(TangentRule::kClamped);
  EXPECT_DOUBLE_EQ(clamped[1].out_slope_per_s, 1.0);
}

TEST(TangentRuleTest, FixedKeepsTheStoredSlopeAndRulesMayDiffer) {
  Keyframe a = Key(0, 0, TangentRule::kFixed);
  a.out_slope_per_s = 7;
  Keyframe b = Key(1, 1);
  b.in_rule = TangentRule::kFlat;
  b.out_rule = TangentRule::kLinear;
  Keyframe c = Key(2, 3);
  Channel ch({a, b, c});
  EXPECT_EQ(ch.keys()[0].out_slope_per_s, 7);
  EXPECT_EQ(ch.keys()[1].in_slope_per_s, 0);
  EXPECT_DOUBLE_EQ(ch.keys()[1].out_slope_per_s, 2);  // towards (2, 3)
  EXPECT_NEAR(ch.EvaluateDerivative(0), 7, 1e-12);
  EXPECT_NEAR(ch.EvaluateDerivative(std::nextafter(1.0, 0.0)), 0, 1e-6);
  EXPECT_NEAR(ch.EvaluateDerivative(1), 2, 1e-12);
}

TEST(TangentRuleTest, ClampedIsFlatAtExtremaAndNeverOvershoots) {
  // Key 1 is a maximum: flat. Key 3 sits between a steep and a shallow side: limited.
  Channel c({Key(0, 0, TangentRule::kClamped), Key(1, 5, TangentRule::kClamped),
             Key(2, 1, TangentRule::kClamped), Key(3, 1.2, TangentRule::kClamped),
             Key(4, 10, TangentRule::kClamped), Key(5, 10.1, TangentRule::kClamped)});
  EXPECT_EQ(c.keys()[1].out_slope_per_s, 0.0);
  EXPECT_EQ(c.keys()[2].out_slope_per_s, 0.0);  // a minimum
  // Catmull-Rom at key 3 would be (10 - 1) / 2 = 4.5; the limit is 3 * 0.2 = 0.6.
  EXPECT_DOUBLE_EQ(c.keys()[3].out_slope_per_s, 0.6);
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    const double lo = std::min(c.keys()[k].value, c.keys()[k + 1].value);
    const double hi = std::max(c.keys()[k].value, c.keys()[k + 1].value);
    for (int i = 0; i <= 100; ++i) {
      const double v = c.Evaluate(c.keys()[k].time_s + i / 100.0);
      EXPECT_GE(v, lo - 1e-12);
      EXPECT_LE(v, hi + 1e-12);
    }
  }
  // Smooth does overshoot here, which is what clamped is for.
  Channel s({Key(0, 0), Key(1, 5), Key(2, 1), Key(3, 1.2), Key(4, 10), Key(5, 10.1)});
  double lowest = 1e9;
  for (int i = 0; i <= 100; ++i) lowest = std::min(lowest, s.Evaluate(2 + i / 100.0));
  EXPECT_LT(lowest, 1.0 - 1e-3);
}

TEST(TangentRuleTest, StepHoldsUntilTheNextKey) {
  Keyframe a = Key(0, 1);
  a.out_rule = TangentRule::kStep;
  Channel c({a, Key(1, 5), Key(2, 6)});
  EXPECT_EQ(c.Evaluate(0), 1);
  EXPECT_EQ(c.Evaluate(0.999), 1);
  EXPECT_EQ(c.Evaluate(1), 5);
  // The in side of the next key makes the span a step too.
  Keyframe b = Key(1, 5);
  b.in_rule = TangentRule::kStep;
  Channel d({Key(0, 1), b});
  EXPECT_EQ(d.Evaluate(0.5), 1);
}

TEST(ChannelTest, PrecomputeFollowsEveryEdit) {
  Channel c({Key(0, 0, TangentRule::kLinear), Key(1, 1, TangentRule::kLinear)});
  EXPECT_DOUBLE_EQ(c.Evaluate(0.5), 0.5);
  c.SetKeys({Key(0, 0, TangentRule::kLinear), Key(1, 3, TangentRule::kLinear)});
  EXPECT_DOUBLE_EQ(c.Evaluate(0.5), 1.5);
  EXPECT_DOUBLE_EQ(c.keys()[0].out_slope_per_s, 3);
}

// --- evaluation: the four cases --------------------------------------------------------------

TEST(ChannelTest, EmptyOneAndTwoKeyChannels) {
  Channel empty;
  EXPECT_EQ(empty.Evaluate(3), 0);
  EXPECT_EQ(empty.EvaluateDerivative(3), 0);

  Channel one({Key(2, 7)});
  for (double t : {-5.0, 2.0, 9.0}) EXPECT_EQ(one.Evaluate(t), 7);
  Channel one_cycle({Key(2, 7)}, Extrapolation::kCycle, Extrapolation::kBounce);
  EXPECT_EQ(one_cycle.Evaluate(-100), 7);
  EXPECT_EQ(one_cycle.Evaluate(100), 7);
  Keyframe sloped = Key(2, 7, TangentRule::kFixed);
  sloped.in_slope_per_s = 1;
  sloped.out_slope_per_s = 2;
  Channel one_linear({sloped}, Extrapolation::kLinear, Extrapolation::kLinear);
  EXPECT_DOUBLE_EQ(one_linear.Evaluate(0), 5);
  EXPECT_DOUBLE_EQ(one_linear.Evaluate(3), 9);

  Channel two({Key(0, 0, TangentRule::kLinear), Key(2, 4, TangentRule::kLinear)});
  EXPECT_DOUBLE_EQ(two.Evaluate(1), 2);
  EXPECT_DOUBLE_EQ(two.EvaluateDerivative(1), 2);
}

TEST(ChannelTest, ExactlyOnKeysGivesTheKeyValue) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-10, 10);
  std::vector<Keyframe> keys;
  for (int k = 0; k < 20; ++k) keys.push_back(Key(k * 0.25, u(rng)));
  Channel c(keys);
  ChannelCursor cursor;
  for (const Keyframe& k : c.keys()) {
    EXPECT_EQ(c.Evaluate(k.time_s), k.value);
    EXPECT_EQ(c.Evaluate(k.time_s, cursor), k.value);
  }
}

TEST(ChannelTest, JumpKeyReturnsTheLeavingValueAndApproachesTheArrivingOne) {
  Keyframe jump = Key(1, 10, TangentRule::kLinear);
  jump.has_jump = true;
  jump.in_value = 2;
  Channel c({Key(0, 0, TangentRule::kLinear), jump, Key(2, 11, TangentRule::kLinear)});
  EXPECT_EQ(c.Evaluate(1), 10);
  EXPECT_NEAR(c.Evaluate(1 - 1e-9), 2, 1e-6);
  EXPECT_NEAR(c.Evaluate(0.5), 1, 1e-12);
  EXPECT_NEAR(c.Evaluate(1.5), 10.5, 1e-12);
  // Linear rules use the value on their own side of the jump.
  EXPECT_DOUBLE_EQ(c.keys()[1].in_slope_per_s, 2);
  EXPECT_DOUBLE_EQ(c.keys()[1].out_slope_per_s, 1);
  // Constant extrapolation before a first key with a jump holds the arriving value.
  Channel first({jump, Key(2, 11)});
  EXPECT_EQ(first.Evaluate(0), 2);
}

// --- extrapolation, several periods either side, negative times included ----------------------

class ExtrapolationTest : public ::testing::Test {
 protected:
  // Keys (1, 0), (2, 3), (3, 1): period 2 s, value change 1 per period.
  std::vector<Keyframe> keys_ = {Key(1, 0), Key(2, 3), Key(3, 1)};
  Channel Make(Extrapolation pre, Extrapolation post) { return Channel(keys_, pre, post); }
};

TEST_F(ExtrapolationTest, Constant) {
  Channel c = Make(Extrapolation::kConstant, Extrapolation::kConstant);
  for (double t : {-7.3, -1.0, 0.5}) EXPECT_EQ(c.Evaluate(t), 0);
  for (double t : {3.5, 10.0, 100.25}) EXPECT_EQ(c.Evaluate(t), 1);
  EXPECT_EQ(c.EvaluateDerivative(-3), 0);
}

TEST_F(ExtrapolationTest, LinearContinuesAlongTheEndSlopes) {
  Channel c = Make(Extrapolation::kLinear, Extrapolation::kLinear);
  const double s0 = c.keys()[0].in_slope_per_s, s1 = c.keys()[2].out_slope_per_s;
  EXPECT_DOUBLE_EQ(s0, 3.0);   // linear at the first key: towards (2, 3)
  EXPECT_DOUBLE_EQ(s1, -2.0);  // towards the last key from (2, 3)
  for (double t : {-7.5, -1.0, 0.25}) EXPECT_NEAR(c.Evaluate(t), 0 + s0 * (t - 1), 1e-12);
  for (double t : {3.5, 12.0}) EXPECT_NEAR(c.Evaluate(t), 1 + s1 * (t - 3), 1e-12);
  EXPECT_DOUBLE_EQ(c.EvaluateDerivative(-4), s0);
  EXPECT_DOUBLE_EQ(c.EvaluateDerivative(40), s1);
}

TEST_F(ExtrapolationTest, CycleRepeatsTheWholeChannel) {
  Channel c = Make(Extrapolation::kCycle, Extrapolation::kCycle);
  // Exactly on the last key the channel gives that key's value (1), like any key; every
  // repetition of that instant gives the first key's (0).
  EXPECT_EQ(c.Evaluate(3), 1);
  EXPECT_EQ(c.Evaluate(5), 0);
  EXPECT_EQ(c.Evaluate(-1), 0);
  for (int period = -4; period <= 4; ++period) {
    for (double r : {0.0, 0.3, 1.0, 1.7}) {
      const double t = 1 + r + 2.0 * period;
      if (t == 3) continue;
      EXPECT_NEAR(c.Evaluate(t), c.Evaluate(1 + r), 1e-9) << "t = " << t;
      EXPECT_NEAR(c.EvaluateDerivative(t), c.EvaluateDerivative(1 + r), 1e-7) << "t = " << t;
    }
  }
}

TEST_F(ExtrapolationTest, CycleWithOffsetShiftsByTheValueChangeOfAPeriod) {
  Channel c = Make(Extrapolation::kCycleOffset, Extrapolation::kCycleOffset);
  for (int period = -4; period <= 4; ++period) {
    for (double r : {0.0, 0.3, 1.0, 1.7}) {
      const double t = 1 + r + 2.0 * period;
      EXPECT_NEAR(c.Evaluate(t), c.Evaluate(1 + r) + period * 1.0, 1e-9) << "t = " << t;
    }
  }
  // Continuous across the period boundary.
  EXPECT_NEAR(c.Evaluate(3 + 1e-9), c.Evaluate(3), 1e-6);
}

TEST_F(ExtrapolationTest, BounceAlternatesForwardsAndBackwards) {
  Channel c = Make(Extrapolation::kBounce, Extrapolation::kBounce);
  for (int period = -4; period <= 4; ++period) {
    for (double r : {0.0, 0.3, 1.0, 1.7}) {
      const double t = 1 + r + 2.0 * period;
      const bool backwards = period % 2 != 0;
      const double expected = backwards ? c.Evaluate(3 - r) : c.Evaluate(1 + r);
      EXPECT_NEAR(c.Evaluate(t), expected, 1e-9) << "t = " << t;
      const double slope = backwards ? -c.EvaluateDerivative(3 - r) : c.EvaluateDerivative(1 + r);
      if (r != 0) {
        EXPECT_NEAR(c.EvaluateDerivative(t), slope, 1e-7) << "t = " << t;
      }
    }
  }
}

TEST_F(ExtrapolationTest, BeforeAndAfterAreIndependent) {
  Channel c = Make(Extrapolation::kConstant, Extrapolation::kCycle);
  EXPECT_EQ(c.Evaluate(-5), 0);
  EXPECT_NEAR(c.Evaluate(5.5), c.Evaluate(1.5), 1e-12);
}

TEST(ChannelTest, DerivativeMatchesFiniteDifferences) {
  Channel c({Key(0, 0), Key(0.5, 2), Key(1.25, -1), Key(2, 0.5)});
  for (double t = 0.01; t < 1.99; t += 0.037) {
    const double h = 1e-6;
    const double fd = (c.Evaluate(t + h) - c.Evaluate(t - h)) / (2 * h);
    EXPECT_NEAR(c.EvaluateDerivative(t), fd, 1e-5) << t;
  }
}

// --- the cursor ------------------------------------------------------------------------------

Channel RandomChannel(std::mt19937_64& rng, int keys) {
  std::uniform_real_distribution<double> dt(0.01, 0.5), v(-100, 100);
  std::vector<Keyframe> k;
  double t = -3;
  for (int i = 0; i < keys; ++i) k.push_back(Key(t += dt(rng), v(rng)));
  return Channel(k, Extrapolation::kCycle, Extrapolation::kBounce);
}

TEST(CursorTest, AgreesExactlyWithBinarySearchOnRandomTimes) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    Channel c = RandomChannel(rng, 200);
    std::uniform_real_distribution<double> t(c.start_time_s() - 20, c.end_time_s() + 20);
    ChannelCursor cursor;
    for (int i = 0; i < 5000; ++i) {
      const double x = t(rng);
      EXPECT_EQ(c.Evaluate(x, cursor), c.Evaluate(x)) << "seed " << seed << " t " << x;
      EXPECT_EQ(c.EvaluateDerivative(x, cursor), c.EvaluateDerivative(x));
    }
  }
}

TEST(CursorTest, AgreesExactlyWithBinarySearchOnSequentialTimes) {
  for (std::uint64_t seed : {4u, 5u}) {
    std::mt19937_64 rng(seed);
    Channel c = RandomChannel(rng, 300);
    ChannelCursor cursor;
    // Forwards at two rates, then backwards.
    for (double step : {1.0 / 120, 0.37}) {
      for (double x = c.start_time_s() - 1; x < c.end_time_s() + 1; x += step)
        ASSERT_EQ(c.Evaluate(x, cursor), c.Evaluate(x)) << x;
    }
    for (double x = c.end_time_s() + 1; x > c.start_time_s() - 1; x -= 1.0 / 60)
      ASSERT_EQ(c.Evaluate(x, cursor), c.Evaluate(x)) << x;
  }
}

TEST(CursorTest, FindSpanIsTheBinarySearchSpan) {
  std::mt19937_64 rng(9);
  Channel c = RandomChannel(rng, 50);
  ChannelCursor cursor;
  for (double x = c.start_time_s(); x < c.end_time_s(); x += 0.01) {
    const std::size_t k = c.FindSpan(x, cursor);
    EXPECT_EQ(k, c.FindSpanBinary(x));
    EXPECT_LE(c.times()[k], x);
    EXPECT_GT(c.times()[k + 1], x);
  }
}

TEST(ChannelTest, NamesRoundTrip) {
  for (TangentRule r : {TangentRule::kFlat, TangentRule::kLinear, TangentRule::kSmooth,
                        TangentRule::kFixed, TangentRule::kClamped, TangentRule::kStep}) {
    TangentRule back;
    ASSERT_TRUE(ParseTangentRule(ToString(r), &back));
    EXPECT_EQ(back, r);
  }
  for (Extrapolation m : {Extrapolation::kConstant, Extrapolation::kLinear, Extrapolation::kCycle,
                          Extrapolation::kCycleOffset, Extrapolation::kBounce}) {
    Extrapolation back;
    ASSERT_TRUE(ParseExtrapolation(ToString(m), &back));
    EXPECT_EQ(back, m);
  }
  TangentRule r;
  EXPECT_FALSE(ParseTangentRule("auto", &r));
}

}  // namespace
}  // namespace keyfit
