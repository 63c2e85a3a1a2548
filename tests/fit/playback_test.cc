#include "fit/playback.h"

#include <gtest/gtest.h>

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

TEST(PlaybackTest, OneChannelAndAThousand) {
  for (std::size_t n : {std::size_t{1}, std::size_t{1000}}) {
    const Clip clip = RandomClip(n, n);
    const PlaybackClip form(clip);
    PlaybackContext ctx(form);
    std::vector<double> out(n);
    for (double t = -2; t < 20; t += 0.0173) ExpectExact(clip, ctx, t, out);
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
