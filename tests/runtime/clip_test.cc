#include "runtime/clip.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <type_traits>

namespace keyfit {
namespace {

Channel RandomChannel(std::mt19937_64& rng, int keys, Extrapolation pre, Extrapolation post) {
  std::uniform_real_distribution<double> dt(0.02, 0.4), v(-50, 50);
  std::vector<Keyframe> k(keys);
  double t = 0;
  for (Keyframe& key : k) {
    key.time_s = t += dt(rng);
    key.value = v(rng);
    key.in_rule = key.out_rule = TangentRule::kSmooth;
  }
  return Channel(k, pre, post);
}

ChannelInfo Info(const std::string& name) {
  ChannelInfo info;
  info.name = name;
  info.unit = "units";
  return info;
}

Clip RandomClip(std::uint64_t seed, int channels) {
  std::mt19937_64 rng(seed);
  const Extrapolation modes[] = {Extrapolation::kConstant, Extrapolation::kLinear,
                                 Extrapolation::kCycle, Extrapolation::kCycleOffset,
                                 Extrapolation::kBounce};
  Clip clip;
  for (int c = 0; c < channels; ++c) {
    clip.infos.push_back(Info("j" + std::to_string(c) + ".Xrotation"));
    const int keys = c % 7 == 0 ? 1 : 2 + c % 20;
    clip.channels.push_back(RandomChannel(rng, keys, modes[c % 5], modes[(c / 5) % 5]));
  }
  clip.channels.push_back(Channel());  // an empty channel too
  clip.infos.push_back(Info("empty"));
  return clip;
}

// Evaluates with the sampler into a pose of the clip's size; fails the test if it refuses.
void Sample(ClipSampler& sampler, double t, Pose& pose) {
  ASSERT_TRUE(sampler.Evaluate(t, pose.values.data(), pose.values.size())) << "t " << t;
}

TEST(ClipSamplerTest, EqualsChannelEvaluateValueForValue) {
  const Clip clip = RandomClip(21, 40);
  ClipSampler sampler(clip);
  EXPECT_TRUE(sampler.is_bound_to(clip));
  Pose pose;
  pose.values.resize(clip.size());
  // Sequential playback from before the keys to well after them, then random access.
  for (double t = -3; t < clip.end_time_s() + 5; t += 1.0 / 90) {
    Sample(sampler, t, pose);
    for (std::size_t c = 0; c < clip.size(); ++c)
      ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(t)) << "channel " << c << " t " << t;
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, clip.end_time_s() + 10);
  for (int i = 0; i < 2000; ++i) {
    const double t = u(rng);
    Sample(sampler, t, pose);
    for (std::size_t c = 0; c < clip.size(); ++c)
      ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(t)) << "channel " << c << " t " << t;
  }
  // Exactly on every key.
  for (const Channel& ch : clip.channels) {
    for (const Keyframe& k : ch.keys()) {
      Sample(sampler, k.time_s, pose);
      for (std::size_t c = 0; c < clip.size(); ++c)
        ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(k.time_s));
    }
  }
}

// A sampling context cannot be bound to a temporary, which would not outlive it.
static_assert(!std::is_constructible_v<ClipSampler, Clip&&>);
static_assert(std::is_constructible_v<ClipSampler, const Clip&>);

// Invalidation is explicit (no process-wide revision counter): an edited channel is served
// from the cache until the sampler is told, then read again.
TEST(ClipSamplerTest, AnEditedChannelIsReadAgainOnceInvalidated) {
  Clip clip;
  clip.infos = {Info("a"), Info("b")};
  Keyframe k0{0.0, 0.0}, k1{1.0, 10.0};
  k0.in_rule = k0.out_rule = k1.in_rule = k1.out_rule = TangentRule::kLinear;
  clip.channels = {Channel({k0, k1}), Channel({k0, k1})};
  ClipSampler sampler(clip);
  double out[2];
  ASSERT_TRUE(sampler.Evaluate(0.6, out, 2));
  EXPECT_DOUBLE_EQ(out[0], 6);
  k1.value = 100;  // within the span the sampler has cached
  ASSERT_TRUE(clip.channels[0].SetKeys({k0, k1}));
  ASSERT_TRUE(sampler.Evaluate(0.6, out, 2));
  EXPECT_DOUBLE_EQ(out[0], 6);  // the cached span: not told
  ASSERT_TRUE(sampler.Invalidate(0));
  ASSERT_TRUE(sampler.Evaluate(0.6, out, 2));
  EXPECT_EQ(out[0], clip.channels[0].Evaluate(0.6));
  EXPECT_DOUBLE_EQ(out[0], 60);
  EXPECT_DOUBLE_EQ(out[1], 6);
  EXPECT_FALSE(sampler.Invalidate(2));  // no such channel
  // Extrapolation changes count too: hold, then continue along the end slope.
  ASSERT_TRUE(sampler.Evaluate(2.0, out, 2));
  EXPECT_DOUBLE_EQ(out[1], 10);
  clip.channels[1].SetExtrapolation(Extrapolation::kConstant, Extrapolation::kLinear);
  sampler.Invalidate(1);
  ASSERT_TRUE(sampler.Evaluate(2.0, out, 2));
  EXPECT_DOUBLE_EQ(out[1], 20);
  // A whole channel replaced by assignment; Invalidate() forgets every channel.
  clip.channels[1] = Channel({Keyframe{0.0, -5.0}});
  sampler.Invalidate();
  ASSERT_TRUE(sampler.Evaluate(2.0, out, 2));
  EXPECT_EQ(out[1], -5);
}

TEST(ClipSamplerTest, RefusesWhatItCannotWriteAndIsRebound) {
  ClipSampler unbound;
  double out[3] = {7, 7, 7};
  EXPECT_FALSE(unbound.is_bound());
  EXPECT_FALSE(unbound.Evaluate(0, out, 0));
  Clip clip = RandomClip(2, 2);  // 3 channels with the empty one
  ClipSampler sampler(clip);
  EXPECT_FALSE(sampler.Evaluate(0.5, out, 2));  // too small
  EXPECT_EQ(out[0], 7);                         // nothing written
  EXPECT_TRUE(sampler.Evaluate(0.5, out, 3));
  // A channel added: the count it was bound with no longer holds; Bind again.
  clip.channels.push_back(Channel({Keyframe{0.0, 4.0}}));
  clip.infos.push_back(Info("d"));
  double four[4];
  EXPECT_FALSE(sampler.Evaluate(0.5, four, 3));
  EXPECT_FALSE(sampler.Evaluate(0.5, four, 4));
  sampler.Bind(clip);
  ASSERT_TRUE(sampler.Evaluate(0.5, four, 4));
  EXPECT_EQ(four[3], 4);
  // Bound to another clip, it plays that one.
  const Clip other = RandomClip(9, 5);
  sampler.Bind(other);
  EXPECT_TRUE(sampler.is_bound_to(other));
  EXPECT_FALSE(sampler.is_bound_to(clip));
  std::vector<double> values(other.size());
  ASSERT_TRUE(sampler.Evaluate(0.3, values.data(), values.size()));
  for (std::size_t c = 0; c < other.size(); ++c)
    EXPECT_EQ(values[c], other.channels[c].Evaluate(0.3));
  sampler.Invalidate();
  ASSERT_TRUE(sampler.Evaluate(0.3, values.data(), values.size()));
  EXPECT_EQ(values[1], other.channels[1].Evaluate(0.3));
  sampler.Unbind();
  EXPECT_FALSE(sampler.Evaluate(0.3, values.data(), values.size()));
}

TEST(ClipTest, EvaluateFillsOneValuePerChannel) {
  const Clip clip = RandomClip(4, 12);
  Pose pose;
  for (double t : {-2.0, 0.0, 0.37, 1.5, 9.0}) {
    clip.Evaluate(t, pose);
    ASSERT_EQ(pose.values.size(), clip.size());
    for (std::size_t c = 0; c < clip.size(); ++c)
      EXPECT_EQ(pose.values[c], clip.channels[c].Evaluate(t));
  }
}

TEST(ClipTest, BakeGivesFramesAtTheFrameTimes) {
  const Clip clip = RandomClip(3, 10);
  const PoseArray poses = Bake(clip, 1.0 / 30, 50, -0.5);
  ASSERT_EQ(poses.frames(), 50u);
  ASSERT_EQ(poses.channels(), clip.size());
  EXPECT_DOUBLE_EQ(poses.FrameTime(49), -0.5 + 49 / 30.0);
  for (std::size_t f = 0; f < poses.frames(); ++f)
    for (std::size_t c = 0; c < clip.size(); ++c)
      EXPECT_EQ(poses.at(f, c), clip.channels[c].Evaluate(poses.FrameTime(f)));
}

TEST(ClipTest, BakeAtGivenTimesUniformOrNot) {
  const Clip clip = RandomClip(6, 8);
  const std::vector<double> times = {-1.0, 0.0, 0.013, 0.5, 0.51, 2.75, 40.0};
  const PoseArray poses = Bake(clip, times);
  ASSERT_EQ(poses.frames(), times.size());
  EXPECT_EQ(poses.frame_time_s(), 0.0);
  for (std::size_t f = 0; f < times.size(); ++f) {
    EXPECT_EQ(poses.FrameTime(f), times[f]);
    for (std::size_t c = 0; c < clip.size(); ++c)
      EXPECT_EQ(poses.at(f, c), clip.channels[c].Evaluate(times[f])) << f << " " << c;
  }
}

TEST(ClipTest, DensePosesToKeyframesAndBack) {
  PoseArray poses(20, 3, 0.1, 1.0);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> v(-1, 1);
  for (double& x : poses.values()) x = v(rng);
  const Clip clip = ToKeyframes(poses, {Info("a"), Info("b"), Info("c")});
  EXPECT_EQ(clip.KeyCount(), 60u);
  const PoseArray back = Bake(clip, 0.1, 20, 1.0);
  EXPECT_EQ(back.values(), poses.values());
  // Between frames the channels are linear: at a quarter of the way, a quarter of the step.
  for (std::size_t f = 0; f + 1 < poses.frames(); ++f) {
    const double t = poses.FrameTime(f) + 0.25 * 0.1;
    for (std::size_t c = 0; c < 3; ++c) {
      const double expected = 0.75 * poses.at(f, c) + 0.25 * poses.at(f + 1, c);
      EXPECT_NEAR(clip.channels[c].Evaluate(t), expected, 1e-12) << f << " " << c;
    }
  }
  double pose[3];
  ASSERT_TRUE(poses.CopyFrame(7, pose, 3));
  EXPECT_EQ(pose[1], poses.at(7, 1));
  EXPECT_FALSE(poses.CopyFrame(20, pose, 3));  // no such frame
  EXPECT_FALSE(poses.CopyFrame(0, pose, 2));   // wrong size
}

}  // namespace
}  // namespace keyfit
