#include "fit/clip.h"

#include <gtest/gtest.h>

#include <random>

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

Clip RandomClip(std::uint64_t seed, int channels) {
  std::mt19937_64 rng(seed);
  const Extrapolation modes[] = {Extrapolation::kConstant, Extrapolation::kLinear,
                                 Extrapolation::kCycle, Extrapolation::kCycleOffset,
                                 Extrapolation::kBounce};
  Clip clip;
  for (int c = 0; c < channels; ++c) {
    clip.infos.push_back(InfoFromName("j" + std::to_string(c) + ".Xrotation"));
    const int keys = c % 7 == 0 ? 1 : 2 + c % 20;
    clip.channels.push_back(RandomChannel(rng, keys, modes[c % 5], modes[(c / 5) % 5]));
  }
  clip.channels.push_back(Channel());  // an empty channel too
  clip.infos.push_back(InfoFromName("empty"));
  return clip;
}

TEST(ClipSamplerTest, EqualsChannelEvaluateValueForValue) {
  const Clip clip = RandomClip(21, 40);
  ClipSampler sampler(clip);
  Pose pose;
  // Sequential playback from before the keys to well after them, then random access.
  for (double t = -3; t < clip.end_time_s() + 5; t += 1.0 / 90) {
    sampler.Evaluate(t, pose);
    for (std::size_t c = 0; c < clip.size(); ++c)
      ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(t)) << "channel " << c << " t " << t;
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, clip.end_time_s() + 10);
  for (int i = 0; i < 2000; ++i) {
    const double t = u(rng);
    sampler.Evaluate(t, pose);
    for (std::size_t c = 0; c < clip.size(); ++c)
      ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(t)) << "channel " << c << " t " << t;
  }
  // Exactly on every key.
  for (const Channel& ch : clip.channels) {
    for (const Keyframe& k : ch.keys()) {
      sampler.Evaluate(k.time_s, pose);
      for (std::size_t c = 0; c < clip.size(); ++c)
        ASSERT_EQ(pose.values[c], clip.channels[c].Evaluate(k.time_s));
    }
  }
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

TEST(ClipTest, DensePosesToKeyframesAndBackIsExactOnFrames) {
  PoseArray poses(20, 3, 0.1, 1.0);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> v(-1, 1);
  for (double& x : poses.values()) x = v(rng);
  const std::vector<ChannelInfo> infos = {InfoFromName("a"), InfoFromName("b"), InfoFromName("c")};
  const Clip clip = ToKeyframes(poses, infos);
  EXPECT_EQ(clip.KeyCount(), 60u);
  const PoseArray back = Bake(clip, 0.1, 20, 1.0);
  EXPECT_EQ(back.values(), poses.values());
  Pose pose;
  pose.values.resize(3);
  poses.CopyFrame(7, pose);
  EXPECT_EQ(pose.values[1], poses.at(7, 1));
}

TEST(ClipTest, InfoFromName) {
  ChannelInfo a = InfoFromName("mixamorig:Hips.Zrotation");
  EXPECT_EQ(a.joint, "mixamorig:Hips");
  EXPECT_EQ(a.dof, Dof::kZRotation);
  EXPECT_EQ(a.unit, "deg");
  ChannelInfo b = InfoFromName("Hips.Xposition");
  EXPECT_EQ(b.dof, Dof::kXPosition);
  EXPECT_EQ(b.unit, "units");
  ChannelInfo c = InfoFromName("elbow_rotation");  // ends in "rotation": degrees
  EXPECT_EQ(c.unit, "deg");
  EXPECT_EQ(c.joint, "");
  EXPECT_EQ(InfoFromName("x").unit, "units");
}

}  // namespace
}  // namespace keyfit
