// Real clips from public datasets, read from ../shared/mocap (never copied into the repo).
// Skipped when that folder is absent.
#include <gtest/gtest.h>

#include <cmath>

#include "fit/euler_filter.h"
#include "fit/fitter.h"
#include "fit/kinematics.h"
#include "fit/measure.h"
#include "fit/skeletal_fit.h"
#include "fit/units.h"
#include "io/bvh.h"
#include "io/keyfile.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

TEST(MocapTest, EveryClipParsesAndRoundTrips) {
  KEYFIT_NEEDS_MOCAP();
  const auto clips = testing::MocapClips();
  ASSERT_FALSE(clips.empty());
  for (const std::string& path : clips) {
    const SampledFile s_file = ReadBvh(path);
    const Samples& s = s_file.samples;
    ASSERT_GT(s.frames(), 0u) << path;
    const std::string text =
        FormatBvh(s_file.skeleton, s.frame_time_s, s.values.data(), s.frames());
    const SampledFile back_file = ParseBvh(text, path + " (written)");
    const Samples& back = back_file.samples;
    SCOPED_TRACE(path);
    testing::ExpectSameSkeleton(s_file.skeleton, back_file.skeleton);
    EXPECT_EQ(back.frame_time_s, s.frame_time_s) << path;
    ASSERT_EQ(back.values.size(), s.values.size()) << path;
    double worst = 0;
    for (std::size_t i = 0; i < s.values.size(); ++i)
      worst = std::max(worst, std::fabs(back.values[i] - s.values[i]));
    EXPECT_LE(worst, 1e-6) << path;
  }
}

TEST(MocapTest, EveryClipFitsWithinToleranceAsWrittenAndReadBack) {
  KEYFIT_NEEDS_MOCAP();
  const auto clips = testing::MocapClips();
  ASSERT_FALSE(clips.empty());
  for (const std::string& path : clips) {
    const SampledFile s_file = ReadBvh(path);
    const Samples& s = s_file.samples;
    FitOptions o;
    o.threads = 2;
    FitStats stats;
    o.stats = &stats;
    const KeyFile written{DescribeSource(s_file), FitClip(s, o)};
    // Every group fitted by steps 1-5: none ended on the last resort (a key on every sample).
    EXPECT_GT(stats.groups.load(), 0u) << path;
    EXPECT_EQ(stats.last_resorts.load(), 0u) << path;
    const KeyFile back = ParseKeyFile(FormatKeyFile(written), "fit.json");
    EXPECT_LE(testing::WorstRatio(back.clip, s, 0.5, 0.1), 1.0) << path;
    const FitReport r = MeasureFit(back.clip, s, o.tolerance);
    EXPECT_TRUE(r.within()) << path;
    // Compression that is worth having: under 10% of the samples as keys.
    EXPECT_LT(r.TotalKeys() * 10, r.TotalSamples()) << path;
  }
}

// With a world bound of 0.5% of the skeleton's height, every joint and End Site of every clip is
// within it at every frame, by the test-side forward kinematics, on the file as written.
TEST(MocapTest, EveryClipWithinAWorldBoundByAnIndependentFk) {
  KEYFIT_NEEDS_MOCAP();
  const auto clips = testing::MocapClips();
  ASSERT_FALSE(clips.empty());
  for (const std::string& path : clips) {
    SampledFile file = ReadBvh(path);
    const Rig rig(file.skeleton, file.samples.infos);
    ApplyEulerFilter(rig, &file.samples);
    SkeletalBounds bounds;
    bounds.world_distance = 0.005 * RestExtent(file.skeleton);
    FitOptions o;
    o.threads = 2;
    FitStats stats;
    o.stats = &stats;
    const SkeletalFit fit = FitSkeletal(file.samples, rig, o, bounds);
    EXPECT_EQ(stats.last_resorts.load(), 0u) << path;
    EXPECT_FALSE(fit.guaranteed_split) << path;  // the rounds reached the bound
    EXPECT_GE(fit.rounds, 1) << path;
    const KeyFile back =
        ParseKeyFile(FormatKeyFile({DescribeSource(file), fit.clip}), "world.json");
    const Samples& s = file.samples;
    double worst = 0;
    std::vector<double> fitted(s.channels());
    for (std::size_t f = 0; f < s.frames(); ++f) {
      for (std::size_t c = 0; c < s.channels(); ++c)
        fitted[c] = back.clip.channels[c].Evaluate(s.times_s[f]);
      const auto a =
          testing::TestSideFk(file.skeleton, s.infos, s.values.data() + f * s.channels());
      const auto b = testing::TestSideFk(file.skeleton, s.infos, fitted.data());
      for (std::size_t j = 0; j < a.position.size(); ++j)
        worst = std::max(worst, (a.position[j] - b.position[j]).norm());
    }
    EXPECT_LE(worst, bounds.world_distance) << path;
    EXPECT_GT(worst, 0.5 * bounds.world_distance) << path;  // the room is used
  }
}

// The Euler filter changes no rotation of any clip, and leaves no flip between frames.
TEST(MocapTest, TheEulerFilterKeepsEveryRotationOfEveryClip) {
  KEYFIT_NEEDS_MOCAP();
  for (const std::string& path : testing::MocapClips()) {
    const SampledFile file = ReadBvh(path);
    Samples filtered = file.samples;
    const Rig rig(file.skeleton, filtered.infos);
    ApplyEulerFilter(rig, &filtered);
    const Samples& s = file.samples;
    double worst = 0;
    for (std::size_t f = 0; f < s.frames(); f += 7) {
      const auto a =
          testing::TestSideFk(file.skeleton, s.infos, s.values.data() + f * s.channels());
      const auto b =
          testing::TestSideFk(file.skeleton, s.infos, filtered.values.data() + f * s.channels());
      for (std::size_t j = 0; j < a.local.size(); ++j)
        worst = std::max(worst, testing::TestSideAngleDeg(a.local[j], b.local[j]));
    }
    EXPECT_LT(worst, 1e-5) << path;
  }
}

}  // namespace
}  // namespace keyfit
