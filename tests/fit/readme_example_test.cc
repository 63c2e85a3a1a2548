// The C++ example of README.md ("Using the channel model from C++"), compiled and checked here
// so the README stays true to the code. Keep the two in step.
#include <gtest/gtest.h>

#include "fit/channel.h"

namespace {

TEST(ReadmeExampleTest, BuildAndEvaluateAChannel) {
  // --- from README.md ---
  using namespace keyfit;
  Keyframe a{0.0, 0.0};  // time_s, value; both rules default to kSmooth
  Keyframe b{1.0, 10.0};
  Keyframe c{2.0, 5.0};
  c.in_rule = TangentRule::kFlat;          // broken tangents: flat into the key...
  c.out_rule = TangentRule::kLinear;       // ...linear out of it
  Keyframe d{3.0, 8.0};
  d.has_jump = true;                       // a cut: arrives at 6, leaves at 8
  d.in_value = 6.0;
  Channel channel({a, b, c, d}, Extrapolation::kConstant, Extrapolation::kCycleOffset);

  ChannelCursor cursor;                    // one per channel and playback stream
  for (double t = 0; t < 6; t += 1.0 / 30) {
    const double value = channel.Evaluate(t, cursor);         // O(1) when t moves forwards
    const double slope = channel.EvaluateDerivative(t, cursor);  // value per second
    (void)value, (void)slope;
  }
  const double at_cut = channel.Evaluate(3.0);  // 8: exactly on a key, the value leaving it
  // --- end ---
  EXPECT_EQ(at_cut, 8.0);
  EXPECT_NEAR(channel.Evaluate(3.0 - 1e-9), 6.0, 1e-6);
  EXPECT_DOUBLE_EQ(channel.keys()[1].in_slope_per_s, 2.5);  // Catmull-Rom: (5 - 0) / 2
  // After the last key, cycle with offset: one period later, 8 higher.
  EXPECT_NEAR(channel.Evaluate(4.5), channel.Evaluate(1.5) + 8.0, 1e-12);
}

}  // namespace
