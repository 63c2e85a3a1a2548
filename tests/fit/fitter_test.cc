#include "fit/fitter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#if KEYFIT_HAVE_CERES
#include "fit/detail/ceres_polish.h"
#endif
#include "fit/detail/fit_group.h"
#include "fit/detail/segment_fitter.h"
#include "fit/error.h"
#include "fit/measure.h"
#include "least_squares_oracle.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::MakeClip;
using testing::SmoothSignal;
using testing::UniformTimes;
using testing::WorstRatio;

FitOptions Options(double rot = 0.5, double pos = 0.1) {
  FitOptions o;
  o.tolerance.rotation_deg = rot;
  o.tolerance.position = pos;
  o.threads = 1;
  return o;
}

// --- errors first ---------------------------------------------------------------------------

using testing::ExpectThrowsWithMessage;

TEST(FitterTest, RejectsEmptyInputAndBadOptions) {
  const Samples empty = MakeClip({"a"}, {{}}, {}, 0.1);
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(empty, Options()); }, "no frames to fit");
  Samples none;
  none.times_s = {0.0};
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(none, Options()); }, "no channels to fit");
  const Samples one = MakeClip({"a"}, {{1.0}}, {0.0}, 0.1);
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(one, Options(0.5, 0)); },
                                           "position tolerance must be a number greater than 0");
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(one, Options(-1, 0.1)); },
                                           "rotation tolerance must be a number greater than 0");
  FitOptions threads = Options();
  threads.threads = -1;
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(one, threads); },
                                           "threads must be 0 (all cores) or more");
  // Every keyfit exception is a keyfit::Error.
  EXPECT_THROW(FitClip(empty, Options()), Error);
  // Step 5 asked of a keyfit built without Ceres is refused, not skipped.
  FitOptions polish = Options();
  polish.polish = true;
  if (KEYFIT_HAVE_CERES) {
    EXPECT_NO_THROW(FitClip(one, polish));
  } else {
    ExpectThrowsWithMessage<InvalidArgument>(
        [&] { FitClip(one, polish); },
        "polish (step 5) needs Ceres: this keyfit was built without it (KEYFIT_WITH_CERES=OFF)");
  }
}

TEST(FitterTest, RejectsSamplesItCannotFitNamingFrameAndChannel) {
  Samples s = MakeClip({"a", "b"}, {{0, 1, 2}, {0, 1, 2}}, {0, 0.1, 0.2}, 0.1);
  s.values[3] = INFINITY;  // frame 1, channel b (NaN would be a missing sample)
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(s, Options()); },
                                           "frame 1, channel 'b': the sample is infinite");
  const Samples back = MakeClip({"a"}, {{0, 1, 2}}, {0, 0.2, 0.1}, 0);
  ExpectThrowsWithMessage<InvalidArgument>(
      [&] { FitClip(back, Options()); },
      "frame 2: sample times must be finite and increase strictly");
  Samples ragged = MakeClip({"a"}, {{0, 1, 2}}, {0, 0.1, 0.2}, 0.1);
  ragged.values.pop_back();
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(ragged, Options()); },
                                           "2 values for 3 frames of 1 channels");
  Samples rate = MakeClip({"a"}, {{0, 1}}, {0, 0.1}, -0.1);
  ExpectThrowsWithMessage<InvalidArgument>(
      [&] { FitClip(rate, Options()); },
      "the frame time must be a finite number of seconds, 0 or more");
}

TEST(SamplesTest, SelectKeepsTheFramesAndTheChannelsGivenInTheirOrder) {
  const Samples s =
      MakeClip({"a", "b", "c"}, {{0, 1, 2}, {10, 11, 12}, {20, 21, 22}}, {0, 0.1, 0.2}, 0.1);
  const Samples part = s.Select({2, 0});
  ASSERT_EQ(part.channels(), 2u);
  EXPECT_EQ(part.infos[0].name, "c");
  EXPECT_EQ(part.infos[1].name, "a");
  EXPECT_EQ(part.times_s, s.times_s);
  EXPECT_EQ(part.frame_time_s, 0.1);
  EXPECT_EQ(part.values, (std::vector<double>{20, 0, 21, 1, 22, 2}));
  EXPECT_NO_THROW(part.Validate());
}

TEST(FitterTest, RefitChannelsRefitsTheMarkedAndWithPerJointKeysTheirJoint) {
  const auto t = UniformTimes(120, 1.0 / 60);
  std::vector<std::vector<double>> v(3, std::vector<double>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i)
    v[0][i] = std::sin(3 * t[i]), v[1][i] = std::cos(2 * t[i]), v[2][i] = t[i] * t[i];
  Samples s = MakeClip({"a.x", "a.y", "b.z"}, v, t, 1.0 / 60);
  s.infos[0].joint = s.infos[1].joint = "a";
  s.infos[2].joint = "b";
  FitOptions o = Options();
  o.tolerance.position = 0.01;
  const std::vector<double> tight(3, 1e-4);
  for (KeyMode mode : {KeyMode::kPerChannel, KeyMode::kPerJoint}) {
    o.keys = mode;
    Clip clip = FitClip(s, o);
    const auto redone = RefitChannels(s, o, tight, {true, false, false}, &clip);
    const std::vector<std::size_t> want =
        mode == KeyMode::kPerJoint ? std::vector<std::size_t>{0, 1} : std::vector<std::size_t>{0};
    EXPECT_EQ(redone, want);
    const Clip before = FitClip(s, o);
    for (std::size_t c : redone) {
      EXPECT_LE(MeasureChannel(clip.channels[c], s, c, 1e-4).max_error, 1e-4) << c;
      EXPECT_GT(clip.channels[c].size(), before.channels[c].size()) << c;  // tighter: more keys
    }
    EXPECT_EQ(clip.channels[2].keys().size(), before.channels[2].keys().size());  // untouched
    EXPECT_EQ(clip.channels[2].Evaluate(0.5), before.channels[2].Evaluate(0.5));
  }
  Clip clip = FitClip(s, o);
  EXPECT_THROW(RefitChannels(s, o, {1e-4}, {true, false, false}, &clip), InvalidArgument);
}

// --- the simplest cases ---------------------------------------------------------------------

TEST(FitterTest, ConstantAndBandLimitedChannelsBecomeOneKey) {
  const auto t = UniformTimes(200, 1.0 / 60);
  std::vector<double> constant(200, 4.25), band(200);
  for (std::size_t i = 0; i < band.size(); ++i) band[i] = 3 + 0.09 * std::sin(i * 0.7);
  const Samples s = MakeClip({"c", "band"}, {constant, band}, t, 1.0 / 60);
  const Clip clip = FitClip(s, Options());
  EXPECT_EQ(clip.channels[0].size(), 1u);
  EXPECT_EQ(clip.channels[1].size(), 1u);
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
}

TEST(FitterTest, RampIsTwoKeysAndOneOrTwoSamplesFit) {
  const auto t = UniformTimes(300, 0.01);
  std::vector<double> ramp(300);
  for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = 5 * t[i] - 2;
  const Samples s = MakeClip({"ramp"}, {ramp}, t, 0.01);
  const Clip clip = FitClip(s, Options());
  EXPECT_EQ(clip.channels[0].size(), 2u);
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);

  const Samples one = MakeClip({"x"}, {{3.0}}, {0.5}, 0.1);
  const Clip c1 = FitClip(one, Options());
  ASSERT_EQ(c1.channels[0].size(), 1u);
  EXPECT_EQ(c1.channels[0].Evaluate(0.5), 3.0);

  const Samples two = MakeClip({"x"}, {{0.0, 10.0}}, {0.0, 0.1}, 0.1);
  const Clip c2 = FitClip(two, Options());
  EXPECT_LE(WorstRatio(c2, two, 0.5, 0.1), 1.0);
  EXPECT_LE(c2.channels[0].size(), 2u);
}

// --- property tests over fixed seeds ----------------------------------------------------------

struct Case {
  const char* kind;
  std::size_t frames;
};

Samples MakeSignal(const Case& c, std::uint64_t seed, bool nonuniform) {
  std::mt19937_64 rng(seed);
  std::vector<double> t;
  if (nonuniform) {
    std::uniform_real_distribution<double> dt(0.002, 0.03);
    double x = 0;
    for (std::size_t i = 0; i < c.frames; ++i) t.push_back(x += dt(rng));
  } else {
    t = UniformTimes(c.frames, 1.0 / 120);
  }
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<double> rot(c.frames), pos(c.frames);
  const std::string kind = c.kind;
  if (kind == "smooth") {
    rot = SmoothSignal(t, rng, 60, 2);
    pos = SmoothSignal(t, rng, 10, 1);
  } else if (kind == "sine") {
    for (std::size_t i = 0; i < c.frames; ++i)
      rot[i] = 90 * std::sin(3 * t[i]), pos[i] = std::cos(t[i]);
  } else if (kind == "steps") {
    for (std::size_t i = 0; i < c.frames; ++i)
      rot[i] = 30.0 * static_cast<double>(i * 5 / c.frames), pos[i] = i < c.frames / 2 ? 0 : 50;
  } else if (kind == "ramp") {
    for (std::size_t i = 0; i < c.frames; ++i) rot[i] = 100 * t[i], pos[i] = -3 * t[i];
  } else if (kind == "wrapping") {  // a spin written wrapped into [-180, 180)
    for (std::size_t i = 0; i < c.frames; ++i)
      rot[i] = std::remainder(400 * t[i] + 20 * std::sin(5 * t[i]), 360.0), pos[i] = 0;
  }
  for (std::size_t i = 0; i < c.frames; ++i) rot[i] += 3 * noise(rng), pos[i] += noise(rng);
  return MakeClip({"j.Zrotation", "j.Xposition"}, {rot, pos}, t, nonuniform ? 0 : 1.0 / 120);
}

TEST(FitterPropertyTest, EverySampleWithinToleranceOnManySignals) {
  const Case cases[] = {{"smooth", 600},   {"sine", 400},    {"steps", 500}, {"ramp", 300},
                        {"wrapping", 700}, {"smooth", 5000}, {"smooth", 3},  {"sine", 5}};
  for (const Case& c : cases) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      for (bool nonuniform : {false, true}) {
        const Samples s = MakeSignal(c, seed, nonuniform);
        for (TangentMode mode : {TangentMode::kBroken, TangentMode::kSmooth}) {
          FitOptions o = Options(0.5, 0.1);
          o.tangents = mode;
          const Clip clip = FitClip(s, o);
          EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0)
              << c.kind << " " << c.frames << " seed " << seed << " nonuniform " << nonuniform;
          // Far fewer keys than samples, except for the tiny channels.
          if (c.frames >= 300 && std::string(c.kind) != "steps") {
            EXPECT_LT(clip.KeyCount(), 2 * c.frames / 4) << c.kind;
          }
        }
      }
    }
  }
}

TEST(FitterPropertyTest, AKeyStrideKeepsKeysOnEveryKthSampleAndEverySampleWithin) {
  // Frames with 3 points inside each span (key_stride 4): keys go on the frames (the first and
  // the last sample too) but where no frame after a key can take the next one, which then goes
  // before that frame; every sample stays within tolerance, and the keys are about as few.
  for (const Case& c : {Case{"smooth", 601}, Case{"sine", 401}, Case{"ramp", 301}}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Samples s = MakeSignal(c, seed, false);
      for (TangentMode mode : {TangentMode::kBroken, TangentMode::kSmooth}) {
        FitOptions o = Options(0.5, 0.1);
        o.tangents = mode;
        const Clip every = FitClip(s, o);
        o.key_stride = 4;
        const Clip frames = FitClip(s, o);
        EXPECT_LE(WorstRatio(frames, s, 0.5, 0.1), 1.0) << c.kind << " seed " << seed;
        EXPECT_LE(frames.KeyCount(), every.KeyCount() * 5 / 4 + 2) << c.kind << " seed " << seed;
        // Where step 3 put them (step 4 then drops some, which leaves the next further on).
        o.remove_keys = false;
        const Clip placed = FitClip(s, o);
        EXPECT_LE(WorstRatio(placed, s, 0.5, 0.1), 1.0) << c.kind << " seed " << seed;
        std::size_t off = 0, keys = 0;
        for (const Channel& ch : placed.channels) {
          std::size_t previous = 0;
          for (const Keyframe& k : ch.keys()) {
            const auto at = std::find(s.times_s.begin(), s.times_s.end(), k.time_s);
            ASSERT_NE(at, s.times_s.end()) << c.kind << ": a key off the samples at " << k.time_s;
            const std::size_t i = static_cast<std::size_t>(at - s.times_s.begin());
            ++keys;
            if (i % 4 != 0) {
              ++off;
              EXPECT_LE(i / 4 * 4, previous) << c.kind << ": a key at " << i << " past the frame "
                                             << "after the key at " << previous;
            }
            previous = i;
          }
        }
        EXPECT_LE(off * 5, keys) << c.kind << " seed " << seed;  // most keys on frames
      }
    }
  }
  FitOptions zero = Options();
  zero.key_stride = 0;
  ExpectThrowsWithMessage<InvalidArgument>(
      [&] {
        FitClip(MakeSignal({"sine", 20}, 1, false), zero);
      },
      "key_stride must be 1 (every sample) or more");
}

TEST(FitterPropertyTest, TighterToleranceNeverNeedsFewerKeys) {
  const Samples s = MakeSignal({"smooth", 1200}, 7, false);
  std::size_t previous = 0;
  for (double tol : {2.0, 1.0, 0.5, 0.25, 0.1}) {
    const Clip clip = FitClip(s, Options(tol, tol / 5));
    EXPECT_LE(WorstRatio(clip, s, tol, tol / 5), 1.0);
    EXPECT_GE(clip.KeyCount() + 2, previous) << tol;  // allow greedy noise of a key or two
    previous = clip.KeyCount();
  }
}

// A curve made of K Hermite keys, sampled, comes back with at most K keys.
TEST(FitterPropertyTest, RefitsACurveOfKKeysWithAtMostKKeys) {
  for (std::uint64_t seed : {11u, 12u, 13u, 14u, 15u}) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> v(-40, 40), m(-80, 80), gap(0.3, 0.8);
    for (TangentMode mode : {TangentMode::kBroken, TangentMode::kSmooth}) {
      std::vector<Keyframe> keys;
      double t = 0;
      const std::size_t K = 4 + seed % 5;
      for (std::size_t k = 0; k < K; ++k) {
        Keyframe key;
        key.time_s = std::round(t * 120) / 120;  // on the sample grid
        key.value = v(rng);
        key.in_slope_per_s = m(rng);
        key.out_slope_per_s = mode == TangentMode::kBroken ? m(rng) : key.in_slope_per_s;
        key.in_rule = key.out_rule = TangentRule::kFixed;
        keys.push_back(key);
        t += gap(rng);
      }
      const Channel truth(keys);
      const std::size_t n = static_cast<std::size_t>(std::round(keys.back().time_s * 120)) + 1;
      const auto times = UniformTimes(n, 1.0 / 120);
      std::vector<double> y(n);
      for (std::size_t i = 0; i < n; ++i) y[i] = truth.Evaluate(times[i]);
      const Samples s = MakeClip({"x"}, {y}, times, 1.0 / 120);
      FitOptions o = Options(0.5, 0.01);
      o.tangents = mode;
      const Clip clip = FitClip(s, o);
      EXPECT_LE(WorstRatio(clip, s, 0.5, 0.01), 1.0);
      // Broken tangents (the default) find the curve's own keys or fewer. One slope per key is
      // harder for the forward placement: it is held to twice K.
      const std::size_t bound = mode == TangentMode::kBroken ? K : 2 * K;
      EXPECT_LE(clip.channels[0].size(), bound)
          << "seed " << seed << (mode == TangentMode::kBroken ? " broken" : " smooth");
    }
  }
}

// Step 6's last resort, forced by a check that rejects the first fit: the group is fitted again
// with a key on every sample, which reproduces the samples exactly and, between them, is the
// Hermite curve with finite-difference slopes (exact for a quadratic on interior spans).
TEST(FitterTest, TheLastResortReproducesEverySampleAndTheCurveBetween) {
  const auto t = UniformTimes(120, 1.0 / 60);
  std::vector<double> quadratic(t.size()), teleport(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    quadratic[i] = 3 * t[i] * t[i] - 2 * t[i] + 1;
    teleport[i] = 2 * t[i] + (i >= 70 ? 50.0 : 0.0);  // a jump the normal fit would keep
  }
  const Samples s = MakeClip({"j.Xposition", "j.Yposition"}, {quadratic, teleport}, t, 1.0 / 60);
  int checks = 0;
  const detail::ChannelCheck reject_first = [&](std::size_t, const Channel&) {
    return ++checks > 1;
  };
  const std::vector<Channel> dense = detail::FitGroupChecked(s, {0, 1}, Options(), reject_first);
  ASSERT_EQ(dense.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    ASSERT_EQ(dense[c].size(), t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_EQ(dense[c].keys()[i].time_s, t[i]);
      EXPECT_EQ(dense[c].Evaluate(t[i]), s.at(i, c)) << c << " " << i;
      EXPECT_FALSE(dense[c].keys()[i].has_jump);
    }
  }
  for (std::size_t i = 1; i + 2 < t.size(); ++i) {
    const double mid = 0.5 * (t[i] + t[i + 1]);
    EXPECT_NEAR(dense[0].Evaluate(mid), 3 * mid * mid - 2 * mid + 1, 1e-9) << i;
  }
  // With a check that accepts, the same group keeps its compact keys and its jump.
  const std::vector<Channel> fitted = detail::FitGroupChecked(
      s, {0, 1}, Options(), [](std::size_t, const Channel&) { return true; });
  EXPECT_LT(fitted[0].size(), 10u);
  int jumps = 0;
  for (const Keyframe& k : fitted[1].keys()) jumps += k.has_jump;
  EXPECT_EQ(jumps, 1);
}

// The dense mode of the segment fitter alone: a key on every sample.
TEST(FitterTest, DenseSegmentHasAKeyOnEverySample) {
  std::mt19937_64 rng(31);
  const auto t = UniformTimes(250, 1.0 / 60);
  std::vector<double> y = SmoothSignal(t, rng, 30, 4);
  std::normal_distribution<double> noise(0, 2.0);
  for (double& x : y) x += noise(rng);
  detail::GroupSamples g;
  g.t = t.data();
  g.y = {y.data()};
  g.tol = {1e-12};
  detail::SegmentFitOptions o;
  o.dense = true;
  const detail::SegmentKeys keys = detail::FitSegment(g, 0, t.size() - 1, t[0], t.back(), o);
  EXPECT_EQ(keys.time.size(), t.size());
  EXPECT_EQ(detail::SegmentMaxRatio(g, 0, 0, t.size() - 1, keys), 0.0);
}

// --- the optimizer --------------------------------------------------------------------------

#if KEYFIT_HAVE_CERES  // step 5 (a build without Ceres has none)
// The least-squares problem of samples (t, y) on keys at key_times, all samples, as the fitter
// poses it.
detail::CeresFitProblem CeresProblem(const std::vector<double>& t, const std::vector<double>& y,
                                     const std::vector<double>& key_times, bool broken) {
  detail::CeresFitProblem p;  // the defaults are the fitter's
  p.t = t.data();
  p.y = y.data();
  p.first = 0;
  p.last = t.size() - 1;
  p.key_times = key_times;
  p.tol = 0.5;
  p.broken_tangents = broken;
  return p;
}

TEST(CeresTest, LeastSquaresTangentsEqualTheClosedForm) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    const auto t = UniformTimes(400, 1.0 / 100);
    std::vector<double> y = SmoothSignal(t, rng, 20, 3);
    std::normal_distribution<double> noise(0, 0.3);
    for (double& x : y) x += noise(rng);
    const std::vector<double> key_times = {0, 0.7, 1.3, 2.0, 2.9, t.back()};
    std::vector<double> v_eigen, m_eigen;
    testing::SolveLeastSquaresClosedForm(t.data(), y.data(), 0, t.size() - 1, key_times, &v_eigen,
                                         &m_eigen);
    detail::CeresFitProblem p = CeresProblem(t, y, key_times, false);
    p.max_iterations = detail::SegmentFitOptions().polish_iterations;  // as the fitter runs it
    std::vector<double> v(key_times.size(), 0), in(key_times.size(), 0), out(key_times.size(), 0);
    ASSERT_TRUE(detail::OptimizeWithCeres(p, &v, &in, &out));
    for (std::size_t k = 0; k < key_times.size(); ++k) {
      EXPECT_NEAR(v[k], v_eigen[k], 1e-6 * (1 + std::fabs(v_eigen[k]))) << "key " << k;
      EXPECT_NEAR(in[k], m_eigen[k], 1e-6 * (1 + std::fabs(m_eigen[k]))) << "key " << k;
      EXPECT_EQ(in[k], out[k]);
    }
  }
}

// Ceres's keys against least squares built from Channel::Evaluate alone (no Hermite row of the
// fitter is involved), from keys of 0.
void ExpectCeresEqualsTheOracle(const std::vector<double>& t, const std::vector<double>& y,
                                const std::vector<double>& key_times, bool broken) {
  std::vector<double> v0, in0, out0;
  testing::SolveLeastSquaresByEvaluation(t.data(), y.data(), 0, t.size() - 1, key_times, broken,
                                         &v0, &in0, &out0);
  std::vector<double> v(key_times.size(), 0), in(key_times.size(), 0), out(key_times.size(), 0);
  ASSERT_TRUE(detail::OptimizeWithCeres(CeresProblem(t, y, key_times, broken), &v, &in, &out));
  for (std::size_t k = 0; k < key_times.size(); ++k) {
    SCOPED_TRACE(::testing::Message() << "broken " << broken << " key " << k);
    EXPECT_NEAR(v[k], v0[k], 1e-6 * (1 + std::fabs(v0[k])));
    if (broken && k == 0) {
      EXPECT_EQ(in[k], 0);  // held: no sample sees it
    } else {
      EXPECT_NEAR(in[k], in0[k], 1e-6 * (1 + std::fabs(in0[k])));
    }
    if (broken && k + 1 == key_times.size()) {
      EXPECT_EQ(out[k], 0);
    } else {
      EXPECT_NEAR(out[k], out0[k], 1e-6 * (1 + std::fabs(out0[k])));
    }
  }
}

// The default path (broken tangents) and one slope per key.
TEST(CeresTest, LeastSquaresEqualsAnIndependentOracleInBothTangentModes) {
  for (std::uint64_t seed : {4u, 5u, 6u}) {
    for (bool broken : {true, false}) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed);
      std::mt19937_64 rng(seed);
      const auto t = UniformTimes(300, 1.0 / 120);
      std::vector<double> y = SmoothSignal(t, rng, 30, 4);
      std::normal_distribution<double> noise(0, 0.5);
      for (double& x : y) x += noise(rng);
      ExpectCeresEqualsTheOracle(t, y, {0, 0.3, 0.75, 1.2, 1.9, t.back()}, broken);
    }
  }
}

// Ceres sees a span of more than four samples as the four rows of its QR factor: spans of 5, 4,
// 6 and 5 samples (either side of that), then long ones, against the same oracle.
TEST(CeresTest, ShortAndLongSpansEqualTheOracle) {
  for (bool broken : {true, false}) {
    std::mt19937_64 rng(7);
    const auto t = UniformTimes(240, 1.0 / 120);
    std::vector<double> y = SmoothSignal(t, rng, 30, 4);
    std::normal_distribution<double> noise(0, 0.5);
    for (double& x : y) x += noise(rng);
    ExpectCeresEqualsTheOracle(
        t, y, {0, 4.5 / 120, 8.5 / 120, 14.5 / 120, 19.5 / 120, 0.5, 1.0, t.back()}, broken);
  }
}

// --- features -------------------------------------------------------------------------------

#endif  // KEYFIT_HAVE_CERES

TEST(FitterTest, ATeleportBecomesOneJumpKey) {
  const auto t = UniformTimes(400, 1.0 / 100);
  std::vector<double> y(400);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(t[i]) + (i >= 250 ? 80.0 : 0.0);
  const Samples s = MakeClip({"root.Xposition"}, {y}, t, 0.01);
  const Clip clip = FitClip(s, Options());
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
  int jumps = 0;
  for (const Keyframe& k : clip.channels[0].keys()) {
    if (!k.has_jump) continue;
    ++jumps;
    EXPECT_DOUBLE_EQ(k.time_s, t[250]);
    EXPECT_NEAR(k.value - k.in_value, 80, 1.0);
  }
  EXPECT_EQ(jumps, 1);
  EXPECT_LE(clip.channels[0].size(), 6u);
}

TEST(FitterTest, RotationsAreUnwrappedAndMatchModulo360) {
  const auto t = UniformTimes(600, 1.0 / 120);
  std::vector<double> wrapped(600);
  for (std::size_t i = 0; i < wrapped.size(); ++i)
    wrapped[i] = std::remainder(170 + 60 * t[i], 360.0);  // crosses +180 at t = 1/6 s
  const Samples s = MakeClip({"j.Yrotation"}, {wrapped}, t, 1.0 / 120);
  const Clip clip = FitClip(s, Options());
  EXPECT_EQ(clip.channels[0].size(), 2u);  // a ramp, not a jump
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
  EXPECT_NEAR(clip.channels[0].Evaluate(t.back()), 170 + 60 * t.back(), 0.5);
  const std::vector<double> back = UnwrapDegrees({170, -170, -150, 179, -179});
  EXPECT_EQ(back, (std::vector<double>{170, 190, 210, 179, 181}));
  // A step of exactly 180 degrees is kept (it is no shorter the other way), one of 540 becomes 180.
  EXPECT_EQ(UnwrapDegrees({0, 180}), (std::vector<double>{0, 180}));
  EXPECT_EQ(UnwrapDegrees({0, -180}), (std::vector<double>{0, -180}));
  EXPECT_EQ(UnwrapDegrees({0, 181}), (std::vector<double>{0, -179}));
  EXPECT_EQ(UnwrapDegrees({10, 730}), (std::vector<double>{10, 10}));
}

TEST(FitterTest, PerJointModeSharesKeyTimes) {
  const auto t = UniformTimes(500, 1.0 / 120);
  std::mt19937_64 rng(3);
  const std::vector<std::vector<double>> v = {
      SmoothSignal(t, rng, 40, 2), SmoothSignal(t, rng, 20, 1), SmoothSignal(t, rng, 5, 3),
      SmoothSignal(t, rng, 30, 2)};
  const Samples s =
      MakeClip({"A.Xrotation", "A.Yrotation", "A.Zrotation", "B.Xrotation"}, v, t, 1.0 / 120);
  FitOptions o = Options();
  o.keys = KeyMode::kPerJoint;
  const Clip clip = FitClip(s, o);
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
  for (int c = 1; c < 3; ++c) {
    ASSERT_EQ(clip.channels[c].size(), clip.channels[0].size());
    for (std::size_t k = 0; k < clip.channels[0].size(); ++k)
      EXPECT_EQ(clip.channels[c].keys()[k].time_s, clip.channels[0].keys()[k].time_s);
  }
  const Clip alone = FitClip(s, Options());
  EXPECT_GE(clip.channels[0].size(), alone.channels[0].size());
}

TEST(FitterTest, SmoothModeHasOneSlopePerKey) {
  const Samples s = MakeSignal({"smooth", 800}, 4, false);
  FitOptions o = Options();
  o.tangents = TangentMode::kSmooth;
  const Clip clip = FitClip(s, o);
  EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
  for (const Channel& c : clip.channels)
    for (const Keyframe& k : c.keys()) EXPECT_EQ(k.in_slope_per_s, k.out_slope_per_s);
}

TEST(FitterTest, SameOutputWithOneAndTwoThreads) {
  const auto t = UniformTimes(700, 1.0 / 120);
  std::mt19937_64 rng(17);
  std::vector<std::vector<double>> v;
  std::vector<std::string> names;
  for (int c = 0; c < 24; ++c) {
    v.push_back(SmoothSignal(t, rng, 45, 2.5));
    names.push_back("j" + std::to_string(c / 3) + (c % 3 == 0 ? ".Xposition" : ".Zrotation"));
  }
  Samples s = MakeClip(names, v, t, 1.0 / 120);
  FitOptions one = Options();
  one.threads = 1;
  const Clip reference = FitClip(s, one);
  for (int threads : {2, 2, 1}) {
    FitOptions o = Options();
    o.threads = threads;
    const Clip clip = FitClip(s, o);
    ASSERT_EQ(clip.size(), reference.size());
    for (std::size_t c = 0; c < clip.size(); ++c) {
      const auto& a = clip.channels[c].keys();
      const auto& b = reference.channels[c].keys();
      ASSERT_EQ(a.size(), b.size()) << c;
      for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].time_s, b[k].time_s);
        EXPECT_EQ(a[k].value, b[k].value);
        EXPECT_EQ(a[k].in_slope_per_s, b[k].in_slope_per_s);
        EXPECT_EQ(a[k].out_slope_per_s, b[k].out_slope_per_s);
      }
    }
  }
}

#if KEYFIT_HAVE_CERES
TEST(FitterTest, PolishChannelsGivesWhatAFitWithThePolishGives) {
  // Step 5 alone on an unpolished fit, the keys left where they are: bit for bit the fit with
  // step 5, for both tangent modes, per-channel and per-joint keys, and around jumps (a teleport
  // of the root, a turn of the arm, each between two samples, and the hand's into the last).
  const auto t = UniformTimes(600, 1.0 / 120);
  std::mt19937_64 rng(29);
  std::vector<std::vector<double>> v;
  std::vector<std::string> names;
  for (int c = 0; c < 9; ++c) {
    v.push_back(SmoothSignal(t, rng, c < 3 ? 20 : 45, 2.5));
    names.push_back(
        std::string(c < 3   ? "root"
                    : c < 6 ? "arm"
                            : "hand") +
        "." +
        (c < 3 ? "XYZ"[c] + std::string("position") : "ZXY"[c % 3] + std::string("rotation")));
  }
  for (std::size_t i = 400; i < t.size(); ++i) v[1][i] += 60, v[4][i] -= 90;
  v[7].back() += 120;  // and a jump into the last sample: a last segment of one key
  Samples s = MakeClip(names, v, t, 1.0 / 120);
  for (std::size_t c = 0; c < s.channels(); ++c)
    s.infos[c].joint = names[c].substr(0, names[c].find('.'));
  std::vector<double> tolerances;
  for (std::size_t c = 0; c < s.channels(); ++c) tolerances.push_back(c % 2 ? 0.2 : 0.05);
  std::size_t moved = 0, jumps = 0;
  for (TangentMode tangents : {TangentMode::kBroken, TangentMode::kSmooth})
    for (KeyMode keys : {KeyMode::kPerChannel, KeyMode::kPerJoint}) {
      FitOptions o = Options();
      o.tangents = tangents;
      o.keys = keys;
      o.channel_tolerances = tolerances;
      const Clip want = FitClip(s, o);
      o.polish = false;
      Clip got = FitClip(s, o);
      const Clip unpolished = got;
      o.polish = true;
      PolishChannels(s, o, tolerances, &got);
      for (std::size_t c = 0; c < s.channels(); ++c) {
        const auto& a = got.channels[c].keys();
        const auto& b = want.channels[c].keys();
        ASSERT_EQ(a.size(), b.size()) << c;
        for (std::size_t k = 0; k < a.size(); ++k) {
          SCOPED_TRACE(::testing::Message() << names[c] << " key " << k);
          EXPECT_EQ(a[k].time_s, b[k].time_s);
          EXPECT_EQ(a[k].value, b[k].value);
          EXPECT_EQ(a[k].in_slope_per_s, b[k].in_slope_per_s);
          EXPECT_EQ(a[k].out_slope_per_s, b[k].out_slope_per_s);
          EXPECT_EQ(a[k].has_jump, b[k].has_jump);
          if (a[k].has_jump) {
            EXPECT_EQ(a[k].in_value, b[k].in_value);
          }
          jumps += a[k].has_jump;
          moved += a[k].value != unpolished.channels[c].keys()[k].value;
        }
      }
    }
  EXPECT_GT(moved, 100u);  // the pass did something
  EXPECT_GE(jumps, 12u);   // three jumps in each of the four fits
  Clip clip = FitClip(s, Options());
  EXPECT_THROW(PolishChannels(s, Options(), {0.1}, &clip), InvalidArgument);
}
#endif

TEST(FitterTest, OptionalPassesKeepThePromise) {
  const Samples s = MakeSignal({"smooth", 900}, 9, false);
  for (bool polish : {false, static_cast<bool>(KEYFIT_HAVE_CERES)}) {
    for (bool remove : {false, true}) {
      FitOptions o = Options();
      o.polish = polish;
      o.remove_keys = remove;
      EXPECT_LE(WorstRatio(FitClip(s, o), s, 0.5, 0.1), 1.0);
    }
  }
}

// --- gaps (missing samples) -----------------------------------------------------------------

// A marker out of sight for 50 frames: fitted around the gap (keys bridge it), every seen sample
// within tolerance, the gap kept in the channels' infos, and nothing measured inside it. Its
// x, y, z share key times per joint; a channel beside it without gaps is fitted as before.
TEST(FitterTest, AMarkerHiddenFor50FramesIsFittedAroundTheGap) {
  std::mt19937_64 rng(13);
  const auto t = UniformTimes(300, 1.0 / 100);
  std::vector<std::vector<double>> v;
  for (int c = 0; c < 4; ++c) v.push_back(SmoothSignal(t, rng, 200, 1.5));
  Samples s = MakeClip({"M.x", "M.y", "M.z", "other"}, v, t, 1.0 / 100);
  for (int c = 0; c < 3; ++c) s.infos[c].joint = "M";
  for (std::size_t f = 120; f < 170; ++f)
    for (int c = 0; c < 3; ++c) s.values[f * 4 + c] = NAN;
  for (const KeyMode mode : {KeyMode::kPerChannel, KeyMode::kPerJoint}) {
    FitOptions o = Options();
    o.keys = mode;
    const Clip clip = FitClip(s, o);
    EXPECT_LE(WorstRatio(clip, s, 0.5, 0.1), 1.0);
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(clip.infos[c].gaps.size(), 1u);
      EXPECT_EQ(clip.infos[c].gaps[0].from_s, t[120]);
      EXPECT_EQ(clip.infos[c].gaps[0].to_s, t[169]);
      EXPECT_TRUE(clip.infos[c].InGap(t[140]));
      EXPECT_FALSE(clip.infos[c].InGap(t[119]));
      EXPECT_FALSE(clip.infos[c].InGap(t[170]));
      // No key inside the gap: nothing there to place one on.
      for (const Keyframe& k : clip.channels[c].keys())
        EXPECT_FALSE(k.time_s > t[119] && k.time_s < t[170]) << k.time_s;
      const ChannelReport r = MeasureChannel(clip.channels[c], s, c, 0.1);
      EXPECT_EQ(r.missing, 50u);
      EXPECT_EQ(r.samples, 250u);
      EXPECT_TRUE(r.within());
    }
    EXPECT_TRUE(clip.infos[3].gaps.empty());
    if (mode == KeyMode::kPerJoint) {
      for (int c = 1; c < 3; ++c) EXPECT_EQ(clip.channels[c].size(), clip.channels[0].size());
    }
  }
  // A channel never seen: one key, the whole clip its gap.
  Samples unseen = MakeClip({"a", "b"}, {{NAN, NAN, NAN}, {1, 2, 3}}, {0, 0.1, 0.2}, 0.1);
  const Clip u = FitClip(unseen, Options());
  EXPECT_EQ(u.channels[0].size(), 1u);
  ASSERT_EQ(u.infos[0].gaps.size(), 1u);
  EXPECT_EQ(u.infos[0].gaps[0].to_s, 0.2);
  EXPECT_EQ(MeasureChannel(u.channels[0], unseen, 0, 0.1).samples, 0u);
}

// --- vectors (FitOptions::vectors) -----------------------------------------------------------

// A joint of four vector components (a quaternion's, here any smooth signals) and a fifth
// channel of its own tolerance sharing their key times; tolerances 0.01 and 0.05.
struct VectorJoint {
  Samples s;
  FitOptions o;
  explicit VectorJoint(std::uint64_t seed, std::size_t frames = 600) {
    const auto t = UniformTimes(frames, 1.0 / 120);
    std::mt19937_64 rng(seed);
    std::vector<std::vector<double>> v;
    for (int c = 0; c < 5; ++c) v.push_back(SmoothSignal(t, rng, c < 4 ? 0.5 : 2.0, 1.5));
    s = MakeClip({"J.w", "J.x", "J.y", "J.z", "J.Xposition"}, v, t, 1.0 / 120);
    for (ChannelInfo& info : s.infos) info.joint = "J";
    o = Options();
    o.keys = KeyMode::kPerJoint;
    o.channel_tolerances = {0.01, 0.01, 0.01, 0.01, 0.05};
    o.vectors = {0, 0, 0, 0, -1};
  }
};

// The longest error vector of channels 0-3 over the samples (the tests' own evaluator), and the
// fifth channel's largest error; NaN samples left out.
void VectorErrors(const Clip& clip, const Samples& s, double* length, double* fifth) {
  *length = *fifth = 0;
  for (std::size_t f = 0; f < s.frames(); ++f) {
    if (std::isnan(s.at(f, 0))) continue;
    double sq = 0;
    for (std::size_t c = 0; c < 4; ++c) {
      const double e = testing::EvaluateKeys(clip.channels[c], s.times_s[f]) - s.at(f, c);
      sq += e * e;
    }
    *length = std::max(*length, std::sqrt(sq));
    *fifth = std::max(
        *fifth, std::fabs(testing::EvaluateKeys(clip.channels[4], s.times_s[f]) - s.at(f, 4)));
  }
}

std::size_t Keys(const Clip& clip, std::size_t from, std::size_t to) {
  std::size_t k = 0;
  for (std::size_t c = from; c < to; ++c) k += clip.channels[c].size();
  return k;
}

TEST(FitterTest, AVectorKeepsTheLengthOfItsErrorsWithinItsTolerance) {
  // Every tangent mode, with and without step 5: at every sample the four components' error
  // vector is within 0.01 (and reaches 0.009), the fifth channel within its own 0.05, and the
  // vector needs fewer keys than its components fitted apart at 0.005 each (what bounds the
  // length by 0.01 without a vector; 7 to 20% fewer here) and no fewer than apart at 0.01 each
  // (which bounds each component only).
  for (std::uint64_t seed : {1u, 2u}) {
    const VectorJoint j(seed);
    for (TangentMode tangents : {TangentMode::kBroken, TangentMode::kSmooth, TangentMode::kLinear})
      for (bool polish : {false, static_cast<bool>(KEYFIT_HAVE_CERES)}) {
        SCOPED_TRACE(::testing::Message() << seed << " " << static_cast<int>(tangents) << polish);
        FitOptions o = j.o;
        o.tangents = tangents;
        o.polish = polish;
        const Clip clip = FitClip(j.s, o);
        double length, fifth;
        VectorErrors(clip, j.s, &length, &fifth);
        EXPECT_LE(length, 0.01);
        EXPECT_GT(length, 0.009);
        EXPECT_LE(fifth, 0.05);
        FitOptions box = o;
        box.vectors.clear();
        box.channel_tolerances = {0.005, 0.005, 0.005, 0.005, 0.05};
        const std::size_t vector_keys = Keys(clip, 0, 4), box_keys = Keys(FitClip(j.s, box), 0, 4);
        EXPECT_LT(vector_keys, 0.95 * box_keys) << vector_keys << " vs " << box_keys;
        box.channel_tolerances = {0.01, 0.01, 0.01, 0.01, 0.05};
        EXPECT_LE(Keys(FitClip(j.s, box), 0, 4), vector_keys);
      }
  }
}

TEST(FitterTest, AVectorIsOneKeyOnlyWhereItsLengthAllows) {
  // Two components each within a band of 2 tol (one flat key each on its own) make one key
  // only where their error vector from the bands' middles stays within tol too.
  const auto t = UniformTimes(200, 1.0 / 120);
  for (double range : {1.9, 1.2}) {  // ends off the middle by (0.95, 0.95) and (0.6, 0.6) tol
    std::vector<std::vector<double>> v(2, std::vector<double>(t.size()));
    for (std::size_t i = 0; i < t.size(); ++i)
      v[0][i] = v[1][i] = range * 0.01 * (static_cast<double>(i) / (t.size() - 1.0) - 0.5);
    Samples s = MakeClip({"J.a", "J.b"}, v, t, 1.0 / 120);
    for (ChannelInfo& info : s.infos) info.joint = "J";
    FitOptions o = Options();
    o.keys = KeyMode::kPerJoint;
    o.channel_tolerances = {0.01, 0.01};
    EXPECT_EQ(FitClip(s, o).channels[0].size(), 1u);
    o.vectors = {3, 3};
    const Clip clip = FitClip(s, o);
    EXPECT_EQ(clip.channels[0].size() == 1, range < 1.4) << range;
    for (std::size_t f = 0; f < s.frames(); ++f) {
      const double a = testing::EvaluateKeys(clip.channels[0], t[f]) - v[0][f];
      const double b = testing::EvaluateKeys(clip.channels[1], t[f]) - v[1][f];
      EXPECT_LE(std::hypot(a, b), 0.01) << f;
    }
  }
}

TEST(FitterTest, AVectorWithAGapIsFittedAroundIt) {
  VectorJoint j(3, 400);
  for (std::size_t f = 150; f < 200; ++f)
    for (std::size_t c = 0; c < 4; ++c) j.s.values[f * 5 + c] = NAN;
  const Clip clip = FitClip(j.s, j.o);  // the group splits: the fifth channel has no gap
  double length, fifth;
  VectorErrors(clip, j.s, &length, &fifth);
  EXPECT_LE(length, 0.01);
  EXPECT_LE(fifth, 0.05);
}

TEST(FitterTest, RejectsVectorsThatCannotShareKeyTimesOrAreTooLong) {
  VectorJoint j(4, 100);
  FitOptions o = j.o;
  o.keys = KeyMode::kPerChannel;
  ExpectThrowsWithMessage<InvalidArgument>(
      [&] { FitClip(j.s, o); },
      "vector 0: its channels must share key times (--keys per-joint, one joint)");
  o = j.o;
  o.vectors = {0, 0, 0, 0, 0};
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(j.s, o); },
                                           "vector 0: more than 4 channels");
  o.vectors = {0, 0, 1, 1, -1};
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(j.s, o); },
                                           "vectors: channels of two vectors share key times");
  o.vectors = {0, 0};
  ExpectThrowsWithMessage<InvalidArgument>([&] { FitClip(j.s, o); }, "2 vector ids for 5 channels");
  Clip clip = FitClip(j.s, j.o);
  EXPECT_THROW(RefitChannels(j.s, o, j.o.channel_tolerances, std::vector<bool>(5, true), &clip),
               InvalidArgument);
  EXPECT_THROW(PolishChannels(j.s, o, j.o.channel_tolerances, &clip), InvalidArgument);
}

#if KEYFIT_HAVE_CERES
TEST(FitterTest, PolishChannelsGivesWhatAFitWithThePolishGivesForAVector) {
  for (std::uint64_t seed : {5u, 6u}) {
    const VectorJoint j(seed);
    for (TangentMode tangents : {TangentMode::kBroken, TangentMode::kSmooth}) {
      FitOptions o = j.o;
      o.tangents = tangents;
      const Clip want = FitClip(j.s, o);
      o.polish = false;
      Clip got = FitClip(j.s, o);
      const Clip unpolished = got;
      o.polish = true;
      PolishChannels(j.s, o, o.channel_tolerances, &got);
      std::size_t moved = 0;
      for (std::size_t c = 0; c < 5; ++c) {
        const auto& a = got.channels[c].keys();
        const auto& b = want.channels[c].keys();
        ASSERT_EQ(a.size(), b.size()) << c;
        for (std::size_t k = 0; k < a.size(); ++k) {
          EXPECT_EQ(a[k].value, b[k].value) << c << " " << k;
          EXPECT_EQ(a[k].in_slope_per_s, b[k].in_slope_per_s) << c << " " << k;
          EXPECT_EQ(a[k].out_slope_per_s, b[k].out_slope_per_s) << c << " " << k;
          moved += c < 4 && a[k].value != unpolished.channels[c].keys()[k].value;
        }
      }
      EXPECT_GT(moved, 20u);  // the vector's pass did something
      double length, fifth;
      VectorErrors(got, j.s, &length, &fifth);
      EXPECT_LE(length, 0.01);
    }
  }
}
#endif

}  // namespace
}  // namespace keyfit
