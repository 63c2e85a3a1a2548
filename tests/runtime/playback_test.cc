#include "runtime/playback.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <type_traits>

namespace keyfit {
namespace {

const TangentRule kRules[] = {TangentRule::kFlat,  TangentRule::kLinear,  TangentRule::kSmooth,
                              TangentRule::kFixed, TangentRule::kClamped, TangentRule::kStep};
const Extrapolation kModes[] = {Extrapolation::kConstant, Extrapolation::kLinear,
                                Extrapolation::kCycle, Extrapolation::kCycleOffset,
                                Extrapolation::kBounce};

// Channels of 0 to 30 keys with every tangent rule, jumps, and every extrapolation mode on either
// side; fixed seed.
Clip RandomClip(std::uint64_t seed, std::size_t channels) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dt(0.01, 0.5), v(-50, 50), m(-100, 100), u(0, 1);
  Clip clip;
  for (std::size_t c = 0; c < channels; ++c) {
    const std::size_t keys = c % 11 == 0 ? c % 3 : 1 + rng() % 30;  // 0, 1 or 2 keys sometimes
    std::vector<Keyframe> k(keys);
    double t = v(rng) / 10;
    for (Keyframe& key : k) {
      key.time_s = t += dt(rng);
      key.value = v(rng);
      key.in_slope_per_s = m(rng);
      key.out_slope_per_s = m(rng);
      key.in_rule = kRules[rng() % 6];
      key.out_rule = kRules[rng() % 6];
      if (u(rng) < 0.1) key.has_jump = true, key.in_value = v(rng);
    }
    clip.infos.push_back({"c" + std::to_string(c), "", Dof::kOther, "units"});
    clip.channels.emplace_back(k, kModes[rng() % 5], kModes[rng() % 5]);
  }
  return clip;
}

void ExpectExact(const Clip& clip, PlaybackContext& ctx, double t, std::vector<double>& out) {
  ASSERT_TRUE(ctx.Evaluate(t, out.data(), out.size()));
  for (std::size_t c = 0; c < clip.size(); ++c)
    ASSERT_EQ(out[c], clip.channels[c].Evaluate(t)) << "channel " << c << " t " << t;
}

static_assert(!std::is_constructible_v<PlaybackContext, PlaybackClip&&>);

TEST(PlaybackTest, EqualsChannelEvaluateForwardBackwardAndSeeking) {
  const Clip clip = RandomClip(3, 60);
  const PlaybackClip form(clip);
  PlaybackContext ctx(form);
  EXPECT_TRUE(ctx.is_bound_to(form));
  std::vector<double> out(clip.size());
  const double end = clip.end_time_s() + 3;
  for (double t = clip.start_time_s() - 3; t < end; t += 1.0 / 120) ExpectExact(clip, ctx, t, out);
  for (double t = end; t > clip.start_time_s() - 3; t -= 1.0 / 90) ExpectExact(clip, ctx, t, out);
  // Long jumps back and forth (a channel steps back, or searches, or loads many records).
  for (int i = 0; i < 200; ++i) {
    ExpectExact(clip, ctx, end - 0.05 * i, out);
    ExpectExact(clip, ctx, clip.start_time_s() + 0.07 * i, out);
  }
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(clip.start_time_s() - 10, end + 10);
  for (int i = 0; i < 3000; ++i) ExpectExact(clip, ctx, u(rng), out);
  // Exactly on every key, forwards and in random order.
  std::vector<double> keys;
  for (const Channel& ch : clip.channels)
    for (const Keyframe& k : ch.keys()) keys.push_back(k.time_s);
  std::sort(keys.begin(), keys.end());
  ctx.Seek(-1e9);
  for (double t : keys) ExpectExact(clip, ctx, t, out);
  std::shuffle(keys.begin(), keys.end(), rng);
  for (double t : keys) ExpectExact(clip, ctx, t, out);
}

// --- the float32 path ------------------------------------------------------------------------

// The documented bound at t for channel ch, from its own spans (test-side): the span holding t
// (the larger of the two at a key), or its end outside the keys; 0 where it cycles (played by
// Channel::Evaluate).
double Bound(const Channel& ch, double t) {
  if (ch.empty()) return 0;
  const std::vector<Keyframe>& k = ch.keys();
  const bool before = t<k.front().time_s, after = t> k.back().time_s;
  if (before || after) {
    Extrapolation mode = before ? ch.pre() : ch.post();
    if (ch.size() < 2 && mode != Extrapolation::kLinear) mode = Extrapolation::kConstant;
    const Keyframe& end = before ? k.front() : k.back();
    const double v = before ? end.ArrivingValue() : end.value;
    if (mode == Extrapolation::kConstant) return 0x1p-24 * std::fabs(v);
    if (mode == Extrapolation::kLinear)
      return FloatPlaybackBoundLinear(v, before ? end.in_slope_per_s : end.out_slope_per_s,
                                      t - end.time_s);
    return 0;
  }
  double bound = 0x1p-24 * std::fabs(k.back().value);  // the last key's record holds its value
  for (std::size_t s = 0; s < ch.span_count(); ++s) {
    const Channel::Span& span = ch.span(s);
    if (t >= k[s].time_s && t <= k[s + 1].time_s)
      bound = std::max(bound, FloatPlaybackBound(span.q.a, span.q.b, span.q.c, span.q.d,
                                                 k[s + 1].time_s - k[s].time_s));
  }
  return bound;
}

// Returns the largest error / bound seen over the times.
double ExpectWithinFloatBound(const Clip& clip, PlaybackContext& ctx,
                              const std::vector<double>& times) {
  std::vector<double> out(clip.size());
  double worst = 0;
  for (double t : times) {
    EXPECT_TRUE(ctx.Evaluate(t, out.data(), out.size()));
    for (std::size_t c = 0; c < clip.size(); ++c) {
      const double exact = clip.channels[c].Evaluate(t), e = std::fabs(out[c] - exact);
      const double b = Bound(clip.channels[c], t);
      if (!(e <= b)) {
        ADD_FAILURE() << "channel " << c << " t " << t << ": " << out[c] << " against " << exact
                      << ", error " << e << " > bound " << b;
        return INFINITY;
      }
      if (b > 0) worst = std::max(worst, e / b);
    }
  }
  return worst;
}

TEST(PlaybackTest, FloatIsWithinItsBoundForwardBackwardAndSeeking) {
  const Clip clip = RandomClip(3, 60);
  const PlaybackClip form(clip);
  PlaybackContext ctx(form, PlaybackPrecision::kFloat);
  ASSERT_EQ(ctx.precision(), PlaybackPrecision::kFloat);
  std::vector<double> forward, backward, jumps, random, keys;
  const double end = clip.end_time_s() + 3;
  for (double t = clip.start_time_s() - 3; t < end; t += 1.0 / 120) forward.push_back(t);
  for (double t = end; t > clip.start_time_s() - 3; t -= 1.0 / 90) backward.push_back(t);
  for (int i = 0; i < 200; ++i) jumps.push_back(end - 0.05 * i), jumps.push_back(0.07 * i);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(clip.start_time_s() - 10, end + 10);
  for (int i = 0; i < 3000; ++i) random.push_back(u(rng));
  for (const Channel& ch : clip.channels)
    for (const Keyframe& k : ch.keys()) keys.push_back(k.time_s);
  std::sort(keys.begin(), keys.end());
  double worst = 0;
  for (const auto* times : {&forward, &backward, &jumps, &random, &keys})
    worst = std::max(worst, ExpectWithinFloatBound(clip, ctx, *times));
  // It is float: not exact, and the bound not loose by orders of magnitude (a held value is a
  // float's rounding of it, so its bound, 2^-24 of it, is met almost exactly).
  EXPECT_GT(worst, 0.01);
  std::printf("float playback: worst error %.3f of its bound\n", worst);
}

// Long clips: times far from 0 (rebased each second of playback) and a value of a metre in mm.
TEST(PlaybackTest, FloatStaysWithinItsBoundOnAnHourLongClip) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> v(-1000, 1000), m(-500, 500);
  Clip clip;
  for (int c = 0; c < 8; ++c) {
    std::vector<Keyframe> k;
    for (double t = 0; t <= 3600; t += c == 0 ? 600 : 0.05 + 0.4 * (c % 3)) {
      Keyframe key;
      key.time_s = t;
      key.value = v(rng);
      key.in_slope_per_s = key.out_slope_per_s = m(rng);
      key.in_rule = key.out_rule = TangentRule::kFixed;
      k.push_back(key);
    }
    clip.infos.push_back({"c" + std::to_string(c), "", Dof::kOther, "units"});
    clip.channels.emplace_back(k, Extrapolation::kLinear, Extrapolation::kLinear);
  }
  const PlaybackClip form(clip);
  PlaybackContext ctx(form, PlaybackPrecision::kFloat);
  std::vector<double> times;
  for (double t = 3590; t < 3610; t += 1.0 / 120) times.push_back(t);  // across the last key
  for (double t = 1800; t > 1790; t -= 1.0 / 60) times.push_back(t);   // backwards
  EXPECT_GT(ExpectWithinFloatBound(clip, ctx, times), 0.01);
}

TEST(PlaybackTest, FloatPlaysExactlyWhenTheNumbersDoNotFitAFloat) {
  Clip clip = RandomClip(5, 3);
  std::vector<Keyframe> k(2);
  k[0].time_s = 0, k[1].time_s = 1, k[1].value = 1e35;
  clip.channels.emplace_back(k);
  clip.infos.push_back({"big", "", Dof::kOther, "units"});
  const PlaybackClip form(clip);
  EXPECT_FALSE(form.float_ok());
  PlaybackContext ctx(form, PlaybackPrecision::kFloat);
  EXPECT_EQ(ctx.precision(), PlaybackPrecision::kExact);
  std::vector<double> out(clip.size());
  for (double t = -1; t < 3; t += 0.01) ExpectExact(clip, ctx, t, out);
}

TEST(PlaybackTest, OneChannelAndAThousand) {
  for (std::size_t n : {std::size_t{1}, std::size_t{1000}}) {
    const Clip clip = RandomClip(n, n);
    const PlaybackClip form(clip);
    PlaybackContext ctx(form);
    std::vector<double> out(n);
    for (double t = -2; t < 20; t += 0.0173) ExpectExact(clip, ctx, t, out);
    // The float path on the same clip, forwards then backwards.
    PlaybackContext fctx(form, PlaybackPrecision::kFloat);
    ASSERT_EQ(fctx.precision(), PlaybackPrecision::kFloat);
    std::vector<double> times;
    for (double t = -2; t < 20; t += 0.0173) times.push_back(t);
    for (double t = 20; t > -2; t -= 0.031) times.push_back(t);
    EXPECT_LE(ExpectWithinFloatBound(clip, fctx, times), 1.0);
  }
}

TEST(PlaybackTest, RefusesWrongSizesAndUnboundUse) {
  const Clip clip = RandomClip(4, 5);
  const PlaybackClip form(clip);
  PlaybackContext ctx;
  double out[5] = {7, 7, 7, 7, 7};
  EXPECT_FALSE(ctx.Evaluate(0, out, 5));
  ctx.Bind(form);
  EXPECT_FALSE(ctx.Evaluate(0, out, 4));
  EXPECT_EQ(out[0], 7);
  EXPECT_TRUE(ctx.Evaluate(0, out, 5));
  ctx.Unbind();
  EXPECT_FALSE(ctx.Evaluate(0, out, 5));
  EXPECT_EQ(form.channels(), 5u);
}

}  // namespace
}  // namespace keyfit
