#include "fit/between_frames.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fit/error.h"
#include "test_kinematics.h"

namespace keyfit {
namespace {

using testing::TestPose;
using testing::TestSideAngleDeg;
using testing::TestSideBetween;
using testing::TestSideFk;

// Root (3 positions, Z X Y rotations) > Arm (Z X Y) > Hand (Z X: two rotations) > End Site.
Skeleton Arm() {
  Skeleton s;
  s.joints.push_back({"Root",
                      -1,
                      {0, 0, 0},
                      {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition, Dof::kZRotation,
                       Dof::kXRotation, Dof::kYRotation}});
  s.joints.push_back({"Arm", 0, {0, 10, 0}, {Dof::kZRotation, Dof::kXRotation, Dof::kYRotation}});
  s.joints.push_back({"Hand", 1, {0, 20, 0}, {Dof::kZRotation, Dof::kXRotation}});
  Joint end;
  end.name = "End Site";
  end.parent = 2;
  end.offset = {0, 5, 0};
  end.end_site = true;
  s.joints.push_back(end);
  return s;
}

std::vector<ChannelInfo> Infos(const Skeleton& s) {
  std::vector<ChannelInfo> infos;
  for (const Joint& j : s.joints)
    for (Dof d : j.channels)
      infos.push_back({j.name + "." + std::to_string(static_cast<int>(d)), j.name, d,
                       IsRotation(d) ? "deg" : "units"});
  return infos;
}

// Two frames 1/30 s apart; the arm turns far in one frame, and across 180 degrees about Z.
Samples TwoFrames(const Skeleton& s) {
  Samples m;
  m.infos = Infos(s);
  m.times_s = {0, 1.0 / 30};
  m.frame_time_s = 1.0 / 30;
  m.values = {
      // Root x y z, Z X Y; Arm Z X Y; Hand Z X
      1, 2, 3, 10, 0,  0, 170, 20,  -10, 0,  0,  //
      3, 2, 1, 40, 30, 5, 200, -25, 35,  40, -20,
  };
  return m;
}

TEST(BetweenFramesTest, RotationsAreSlerpedAndWrittenAsTheTripleNearestTheStraightLine) {
  const Skeleton sk = Arm();
  const Samples frames = TwoFrames(sk);
  const Rig rig(sk, frames.infos);
  const Samples b = BetweenFrames(rig, frames, 3);
  ASSERT_EQ(b.frames(), 5u);
  ASSERT_EQ(b.channels(), frames.channels());
  EXPECT_DOUBLE_EQ(b.frame_time_s, frames.frame_time_s / 4);
  const std::size_t C = frames.channels();
  // The frames themselves, unchanged.
  for (std::size_t c = 0; c < C; ++c) {
    EXPECT_EQ(b.at(0, c), frames.at(0, c));
    EXPECT_EQ(b.at(4, c), frames.at(1, c));
  }
  const TestPose a = TestSideFk(sk, frames.infos, frames.values.data());
  const TestPose z = TestSideFk(sk, frames.infos, frames.values.data() + C);
  for (std::size_t k = 1; k <= 3; ++k) {
    const double u = k / 4.0;
    EXPECT_NEAR(b.times_s[k], u / 30, 1e-15);
    const TestPose want = TestSideBetween(sk, a, z, u);
    const TestPose got = TestSideFk(sk, b.infos, b.values.data() + k * C);
    // The root and the arm (three distinct axes) turn as the slerp does.
    for (std::size_t j : {0u, 1u}) EXPECT_LT(TestSideAngleDeg(got.local[j], want.local[j]), 1e-5);
    // Positions and the hand's two angles, straight between the frames.
    for (std::size_t c : {0u, 1u, 2u, 9u, 10u})
      EXPECT_NEAR(b.at(k, c), frames.at(0, c) + u * (frames.at(1, c) - frames.at(0, c)), 1e-12);
    // Each triple the equivalent nearest the straight line: the arm's Z between 170 and 200, not
    // wrapped to -160.
    for (std::size_t c : {3u, 4u, 5u, 6u, 7u, 8u})
      EXPECT_LT(std::fabs(b.at(k, c) - (frames.at(0, c) + u * (frames.at(1, c) - frames.at(0, c)))),
                30)
          << c;
    EXPECT_GT(b.at(k, 6), 170);
    EXPECT_LT(b.at(k, 6), 200);
  }
  // Not the straight line itself: the slerp differs from it this far in one frame.
  double off = 0;
  for (std::size_t c : {6u, 7u, 8u})
    off = std::max(off, std::fabs(b.at(2, c) - 0.5 * (frames.at(0, c) + frames.at(1, c))));
  EXPECT_GT(off, 0.1);
}

TEST(BetweenFramesTest, AGapAtEitherFrameIsAGapBetweenThemAndCurvesAreTakenAsTheyAre) {
  const Skeleton sk = Arm();
  Samples frames = TwoFrames(sk);
  frames.times_s.push_back(2.0 / 30);
  const std::size_t C = frames.channels();
  for (std::size_t c = 0; c < C; ++c) frames.values.push_back(frames.values[C + c]);
  frames.values[2 * C + 0] = std::numeric_limits<double>::quiet_NaN();  // Root x, third frame
  frames.values[2 * C + 7] = std::numeric_limits<double>::quiet_NaN();  // Arm X, third frame
  const Rig rig(sk, frames.infos);
  const Samples b = BetweenFrames(rig, frames, 1);
  ASSERT_EQ(b.frames(), 5u);
  EXPECT_TRUE(std::isnan(b.at(3, 0)));
  for (std::size_t c : {6u, 7u, 8u}) EXPECT_TRUE(std::isnan(b.at(3, c))) << c;  // the arm's three
  EXPECT_FALSE(std::isnan(b.at(3, 3)));  // the root's rotation is there
  EXPECT_FALSE(std::isnan(b.at(1, 0)));

  // With the source's own curves between the frames: their values there, a triple of the other
  // family made the one nearest the straight line (the same rotation).
  Samples curves = b;
  curves.times_s.push_back(3.0 / 30);  // a sample past the last frame is left out
  for (std::size_t c = 0; c < C; ++c) curves.values.push_back(0);
  const double a0 = 100, a1 = 10, a2 = -20;  // the arm's Z X Y in the middle of the first span
  curves.values[1 * C + 6] = a0 + 180, curves.values[1 * C + 7] = 180 - a1,
                        curves.values[1 * C + 8] = a2 + 180;
  curves.values[1 * C + 0] = 7;
  const Samples c = BetweenFrames(rig, frames, 1, &curves);
  ASSERT_EQ(c.frames(), 5u);
  EXPECT_EQ(c.at(1, 0), 7);
  EXPECT_NEAR(c.at(1, 6), a0, 1e-9);
  EXPECT_NEAR(c.at(1, 7), a1, 1e-9);
  EXPECT_NEAR(c.at(1, 8), a2, 1e-9);
  EXPECT_EQ(c.at(2, 3), frames.at(1, 3));  // a frame is the frame's

  Samples short_curves = curves;
  short_curves.times_s.resize(3);
  short_curves.values.resize(3 * C);
  EXPECT_THROW(BetweenFrames(rig, frames, 1, &short_curves), InvalidArgument);
  Samples off_frame = curves;
  off_frame.times_s[2] += 0.001;
  EXPECT_THROW(BetweenFrames(rig, frames, 1, &off_frame), InvalidArgument);
}

// A channel of linear keys.
Channel Linear(const std::vector<std::pair<double, double>>& keys) {
  std::vector<Keyframe> k;
  for (const auto& [t, v] : keys) {
    Keyframe key;
    key.time_s = t;
    key.value = v;
    key.in_rule = key.out_rule = TangentRule::kLinear;
    k.push_back(key);
  }
  return Channel(std::move(k));
}

TEST(BetweenFramesTest, SlerpedBetweenKeysTurnsEachJointAsAPlayerThatSlerpsItsKeys) {
  const Skeleton sk = Arm();
  Samples at = TwoFrames(sk);  // the channels; the times: every 1/10 s of a second
  at.times_s.clear();
  for (int i = 0; i <= 10; ++i) at.times_s.push_back(i / 10.0);
  at.values.assign(at.times_s.size() * at.channels(), 0);
  const Rig rig(sk, at.infos);
  // Keys at 0, 0.5 and 1 s on the root (shared: slerped); the arm's Y has its own times (as the
  // curves are); positions and the hand straight.
  Clip clip;
  clip.infos = at.infos;
  const std::vector<double> a = {1, 2, 3, 10, 0, 0, 170, 20, -10, 0, 0};
  const std::vector<double> m = {2, 2, 2, 60, 40, -30, 200, -25, 35, 40, -20};
  const std::vector<double> z = {3, 2, 1, 20, 10, 5, 190, 0, 0, 10, 10};
  for (std::size_t c = 0; c < at.channels(); ++c)
    clip.channels.push_back(c == 8 ? Linear({{0, a[c]}, {0.7, m[c]}, {1, z[c]}})
                                   : Linear({{0, a[c]}, {0.5, m[c]}, {1, z[c]}}));
  const std::vector<double> v = SlerpedBetweenKeys(clip, rig, at);
  ASSERT_EQ(v.size(), at.values.size());
  const std::size_t C = at.channels();
  for (std::size_t f = 0; f < at.frames(); ++f) {
    const double t = at.times_s[f];
    // The root's rotation: the slerp of its keys' rotations, by the tests' own kinematics.
    const bool first = t <= 0.5;
    const double u = first ? t / 0.5 : (t - 0.5) / 0.5;
    const TestPose from = TestSideFk(sk, at.infos, (first ? a : m).data());
    const TestPose to = TestSideFk(sk, at.infos, (first ? m : z).data());
    const TestPose want = TestSideBetween(sk, from, to, u);
    const TestPose got = TestSideFk(sk, at.infos, v.data() + f * C);
    EXPECT_LT(TestSideAngleDeg(got.local[0], want.local[0]), 1e-5) << t;
    // Everything else as the curves evaluate.
    for (std::size_t c : {0u, 1u, 2u, 6u, 7u, 8u, 9u, 10u})
      EXPECT_NEAR(v[f * C + c], clip.channels[c].Evaluate(t), 1e-9) << t << " " << c;
  }
  // Not the curves: the root's slerp differs from its straight Euler lines between keys.
  double off = 0;
  for (std::size_t c : {3u, 4u, 5u})
    off = std::max(off, std::fabs(v[2 * C + c] - clip.channels[c].Evaluate(0.2)));
  EXPECT_GT(off, 0.1);
  Clip fewer = clip;
  fewer.channels.pop_back();
  fewer.infos.pop_back();
  EXPECT_THROW(SlerpedBetweenKeys(fewer, rig, at), InvalidArgument);
}

TEST(BetweenFramesTest, CountFramesCountsTheSourcesFrames) {
  const Skeleton sk = Arm();
  Samples frames = TwoFrames(sk);
  const Rig rig(sk, frames.infos);
  const Samples b = BetweenFrames(rig, frames, 3);
  FitReport report;
  report.frames = b.frames();
  report.channels.resize(b.channels());
  for (ChannelReport& r : report.channels) r.samples = b.frames();
  CountFrames(b, 3, &report);
  EXPECT_EQ(report.frames, 2u);
  for (const ChannelReport& r : report.channels) {
    EXPECT_EQ(r.samples, 2u);
    EXPECT_EQ(r.missing, 0u);
  }
}

}  // namespace
}  // namespace keyfit
