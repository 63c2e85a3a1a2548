#include "fit/measure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fit/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

Channel Constant(double value) { return Channel({Keyframe{0.0, value}}); }

TEST(MeasureTest, LargestAndRmsErrorAndWhen) {
  const Samples s =
      testing::MakeClip({"a.Xposition"}, {{0, 0.3, -0.7, 0.2}}, {0, 0.1, 0.2, 0.3}, 0.1);
  const ChannelReport r = MeasureChannel(Constant(0), s, 0, 0.5);
  EXPECT_EQ(r.name, "a.Xposition");
  EXPECT_EQ(r.samples, 4u);
  EXPECT_EQ(r.keys, 1u);
  EXPECT_DOUBLE_EQ(r.max_error, 0.7);
  EXPECT_EQ(r.max_error_time_s, 0.2);
  EXPECT_DOUBLE_EQ(r.rms_error, std::sqrt((0.09 + 0.49 + 0.04) / 4));
  EXPECT_FALSE(r.rotation);
  EXPECT_FALSE(r.within());
  EXPECT_TRUE(MeasureChannel(Constant(0), s, 0, 0.7).within());  // the bound itself is within
}

TEST(MeasureTest, AnglesCompareModulo360AndOtherChannelsDoNot) {
  const Samples s =
      testing::MakeClip({"j.Zrotation", "j.Zposition"}, {{-1, 1}, {-1, 1}}, {0, 1}, 1);
  const ChannelReport angle = MeasureChannel(Constant(359), s, 0, 0.5);
  EXPECT_TRUE(angle.rotation);
  EXPECT_DOUBLE_EQ(angle.max_error, 2);  // 359 is -1: 0 then 2
  EXPECT_EQ(angle.max_error_time_s, 1);
  const ChannelReport length = MeasureChannel(Constant(359), s, 1, 0.5);
  EXPECT_DOUBLE_EQ(length.max_error, 360);
  EXPECT_EQ(RotationDifferenceDeg(190, -170), 0);
  EXPECT_EQ(RotationDifferenceDeg(10, 350), 20);
}

TEST(MeasureTest, RotationDifferenceIsTheRemainderModulo360EverywhereBitForBit) {
  // The short path (|d| <= 180) must give what std::remainder gives, edges included.
  auto expect_same = [](double a, double b) {
    const double want = std::remainder(a - b, 360.0), got = RotationDifferenceDeg(a, b);
    EXPECT_EQ(std::signbit(got), std::signbit(want)) << a << " - " << b;
    EXPECT_EQ(got, want) << a << " - " << b;
  };
  for (double d : {180.0, -180.0, std::nextafter(180.0, 0.0), std::nextafter(180.0, 400.0), 540.0,
                   -540.0, 0.0, -0.0, 360.0, 1e-300})
    expect_same(d, 0.0);
  expect_same(0.0, 0.0);
  expect_same(-0.0, 0.0);
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> wide(-2000, 2000);
  for (int i = 0; i < 100000; ++i) expect_same(wide(rng), wide(rng));
}

TEST(MeasureTest, AMissingSampleIsCountedAndNeverMeasured) {
  Samples s = testing::MakeClip({"a"}, {{0, 5, 2}}, {0, 1, 2}, 1);
  s.values[1] = NAN;  // the 5 is out of sight
  const ChannelReport r = MeasureChannel(Constant(0), s, 0, 2);
  EXPECT_EQ(r.samples, 2u);
  EXPECT_EQ(r.missing, 1u);
  EXPECT_EQ(r.max_error, 2);
  EXPECT_EQ(r.max_error_time_s, 2);
  EXPECT_DOUBLE_EQ(r.rms_error, std::sqrt(2.0));
  EXPECT_TRUE(r.within());
}

TEST(MeasureTest, FitMatchesChannelsByNameAndNamesAMissingOne) {
  const Samples s = testing::MakeClip({"b", "a"}, {{1, 1}, {0, 3}}, {0, 1}, 1);
  Clip clip;
  clip.infos = {s.infos[1], s.infos[0]};  // the other order
  clip.channels = {Constant(0), Constant(1)};
  ToleranceOptions tol;
  tol.position = 1;
  const FitReport r = MeasureFit(clip, s, tol);
  ASSERT_EQ(r.channels.size(), 2u);
  EXPECT_EQ(r.channels[0].name, "b");
  EXPECT_EQ(r.channels[0].max_error, 0);
  EXPECT_EQ(r.channels[1].max_error, 3);
  EXPECT_EQ(r.ChannelsOutside(), 1u);
  EXPECT_FALSE(r.within());
  EXPECT_EQ(r.WorstFirst(), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(r.TotalSamples(), 4u);
  EXPECT_EQ(r.TotalKeys(), 2u);
  EXPECT_EQ(r.duration_s, 1);
  clip.infos[0].name = "c";
  testing::ExpectThrowsWithMessage<InvalidArgument>([&] { MeasureFit(clip, s, tol); },
                                                    "the keyframes have no channel 'a'");
}

}  // namespace
}  // namespace keyfit
