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

// Values given at the samples' times measure as a clip holding them: errors, their times, the RMS,
// the missing samples and the angles modulo 360 the same, keys and spans left to the caller.
TEST(MeasureTest, FittedValuesMeasureAsTheClipOfThemWouldExceptKeys) {
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-400, 400);
  const std::size_t frames = 50;
  std::vector<std::vector<double>> columns(3, std::vector<double>(frames));
  std::vector<double> times(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    times[f] = 0.01 * static_cast<double>(f * f);  // not uniform
    for (auto& c : columns) c[f] = u(rng);
  }
  Samples s = testing::MakeClip({"j.Zrotation", "j.Xposition", "j.qw"}, columns, times, 0);
  s.values[7 * 3 + 1] = NAN;
  std::vector<double> fitted = s.values;
  for (double& v : fitted) v = std::isnan(v) ? 0 : v + u(rng) * 0.01;
  fitted[3 * 3] += 720;  // the same angle
  Clip clip;
  clip.infos = s.infos;
  for (std::size_t c = 0; c < 3; ++c) {
    std::vector<Keyframe> keys;
    for (std::size_t f = 0; f < frames; ++f) keys.push_back({times[f], fitted[f * 3 + c]});
    clip.channels.emplace_back(keys);
  }
  const std::vector<double> tol{1, 2, 3};
  const FitReport a = MeasureFit(clip, s, tol), b = MeasureFit(fitted, s, tol);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.duration_s, b.duration_s);
  ASSERT_EQ(b.channels.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    SCOPED_TRACE(c);
    EXPECT_EQ(a.channels[c].name, b.channels[c].name);
    EXPECT_EQ(a.channels[c].samples, b.channels[c].samples);
    EXPECT_EQ(a.channels[c].missing, b.channels[c].missing);
    EXPECT_EQ(a.channels[c].max_error, b.channels[c].max_error);
    EXPECT_EQ(a.channels[c].max_error_time_s, b.channels[c].max_error_time_s);
    EXPECT_EQ(a.channels[c].rms_error, b.channels[c].rms_error);
    EXPECT_EQ(a.channels[c].tolerance, b.channels[c].tolerance);
    EXPECT_EQ(a.channels[c].rotation, b.channels[c].rotation);
    EXPECT_GT(b.channels[c].max_error, 0.005);
    EXPECT_EQ(b.channels[c].keys, 0u);
  }
  EXPECT_EQ(b.channels[1].missing, 1u);
  EXPECT_TRUE(b.channels[0].rotation);
  fitted.pop_back();
  testing::ExpectThrowsWithMessage<InvalidArgument>([&] { MeasureFit(fitted, s, tol); },
                                                    "one fitted value per sample expected");
}

}  // namespace
}  // namespace keyfit
