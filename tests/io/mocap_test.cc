// Real clips from public datasets, read from ../shared/mocap (never copied into the repo).
// Skipped when that folder is absent.
#include <gtest/gtest.h>

#include <cmath>

#include "fit/fitter.h"
#include "fit/measure.h"
#include "io/bvh.h"
#include "io/keyfile.h"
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
    const KeyFile written{DescribeSource(s_file), FitClip(s, o)};
    const KeyFile back = ParseKeyFile(FormatKeyFile(written), "fit.json");
    EXPECT_LE(testing::WorstRatio(back.clip, s, 0.5, 0.1), 1.0) << path;
    const FitReport r = MeasureFit(back.clip, s, o.tolerance);
    EXPECT_TRUE(r.within()) << path;
    // Compression that is worth having: under 10% of the samples as keys.
    EXPECT_LT(r.TotalKeys() * 10, r.TotalSamples()) << path;
  }
}

}  // namespace
}  // namespace keyfit
