// Helpers shared by the tests: fixed-seed signals, sampled clips built in memory, temp folders.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "fit/samples.h"
#include "fit/skeleton.h"
#include "runtime/clip.h"

namespace keyfit::testing {

std::string TestData(const std::string& relative);  // a path under testdata/

// Expects f() to throw an E whose what() is exactly `message` (a gtest failure otherwise).
template <class E, class F>
void ExpectThrowsWithMessage(F&& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected \"" << message << "\"";
  } catch (const E& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

// A malformed file in testdata/bad/ and the error it must give.
struct BadFileCase {
  const char* file;
  std::size_t line, column;
  const char* message;
};

inline void PrintTo(const BadFileCase& c, std::ostream* os) { *os << c.file; }  // for gtest

// Expects the same joints: names, parents, offsets, channels, end sites (gtest failures).
void ExpectSameSkeleton(const Skeleton& expected, const Skeleton& actual);
std::string MocapDir();  // ../shared/mocap (may not exist)
bool HaveMocap();
// Whether the environment says the mocap clips must be there (KEYFIT_REQUIRE_MOCAP=1, set by CI).
bool MocapRequired();

// At the top of a test that reads ../shared/mocap: skips it when the folder is absent, or fails
// it when KEYFIT_REQUIRE_MOCAP is set, so that CI cannot pass by skipping.
#define KEYFIT_NEEDS_MOCAP()                                                            \
  do {                                                                                  \
    if (!::keyfit::testing::HaveMocap()) {                                              \
      if (::keyfit::testing::MocapRequired())                                           \
        FAIL() << ::keyfit::testing::MocapDir() << " is absent (KEYFIT_REQUIRE_MOCAP)"; \
      GTEST_SKIP() << ::keyfit::testing::MocapDir() << " is absent";                    \
    }                                                                                   \
  } while (0)
std::vector<std::string> MocapClips();  // *.bvh there, sorted

// A fresh, empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  std::string Path(const std::string& name) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string ReadText(const std::string& path);
void WriteText(const std::string& path, const std::string& text);

// A smooth random signal: a sum of a few sines of random frequency, amplitude and phase.
std::vector<double> SmoothSignal(const std::vector<double>& times, std::mt19937_64& rng,
                                 double amplitude, double max_hz);
std::vector<double> UniformTimes(std::size_t n, double frame_time_s, double start_s = 0);

// Samples of one frame time, channels named as given (angles when the name ends in "rotation",
// as a CSV says), values[channel][frame].
Samples MakeClip(const std::vector<std::string>& names,
                 const std::vector<std::vector<double>>& values, const std::vector<double>& times,
                 double frame_time_s);

// A channel's value at t from its keys alone (times, values, the slopes they hold, step rules),
// by the cubic Hermite basis written here: the tests' own evaluator, independent of
// Channel::Evaluate and its precomputed spans. Constant extrapolation only (infinity else).
double EvaluateKeys(const Channel& channel, double t);

// The largest |error| / tolerance over every sample, computed with EvaluateKeys: an independent
// check of the fitter's promise. Rotations compare modulo 360; a missing sample (NaN) is skipped.
double WorstRatio(const Clip& clip, const Samples& samples, double rotation_tol,
                  double position_tol);

}  // namespace keyfit::testing
