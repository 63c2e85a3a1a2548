// The C++ example of docs/runtime.md ("Using the channel model from C++"), compiled and checked
// here so the docs stay true to the code. Keep the two in step.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "runtime/channel.h"  // <keyfit/runtime/channel.h> installed

namespace {

TEST(RuntimeDocExampleTest, BuildAndEvaluateAChannel) {
  // --- from docs/runtime.md ---
  using namespace keyfit;
  Keyframe a{0.0, 0.0};  // time_s, value; both rules default to kSmooth
  Keyframe b{1.0, 10.0};
  Keyframe c{2.0, 5.0};
  c.in_rule = TangentRule::kFlat;     // broken tangents: flat into the key...
  c.out_rule = TangentRule::kLinear;  // ...linear out of it
  Keyframe d{3.0, 8.0};
  d.has_jump = true;  // a cut: arrives at 6, leaves at 8
  d.in_value = 6.0;
  Channel channel;
  const std::string error =  // "" or what is wrong, naming the key; no exception
      Channel::Make({a, b, c, d}, Extrapolation::kConstant, Extrapolation::kCycleOffset, &channel);

  ChannelCursor cursor;  // one per channel and playback stream
  for (double t = 0; t < 6; t += 1.0 / 30) {
    const double value = channel.Evaluate(t, cursor);            // O(1) when t moves forwards
    const double slope = channel.EvaluateDerivative(t, cursor);  // value per second
    (void)value, (void)slope;
  }
  const double at_cut = channel.Evaluate(3.0);  // 8: exactly on a key, the value leaving it
  // --- end ---
  EXPECT_EQ(error, "");
  EXPECT_EQ(at_cut, 8.0);
  EXPECT_NEAR(channel.Evaluate(3.0 - 1e-9), 6.0, 1e-6);
  EXPECT_DOUBLE_EQ(channel.keys()[1].in_slope_per_s, 2.5);  // Catmull-Rom: (5 - 0) / 2
  // After the last key, cycle with offset: one period later, 8 higher.
  EXPECT_NEAR(channel.Evaluate(4.5), channel.Evaluate(1.5) + 8.0, 1e-12);
}

// docs/runtime.md shows exactly the code above (between the markers, one indent less).
TEST(RuntimeDocExampleTest, TheDocShowsThisCode) {
  auto read = [](const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string source = read(__FILE__);
  const std::string readme = read(std::string(KEYFIT_TESTDATA) + "/../docs/runtime.md");
  const std::string from = "// --- from docs/runtime.md ---\n", to = "  // --- end ---";
  const std::size_t begin = source.find(from), end = source.find(to);
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  std::stringstream body(source.substr(begin + from.size(), end - begin - from.size()));
  std::string snippet, line;
  while (std::getline(body, line))
    snippet += (line.rfind("  ", 0) == 0 ? line.substr(2) : line) + "\n";
  ASSERT_FALSE(readme.empty());
  EXPECT_NE(readme.find(snippet), std::string::npos) << "docs/runtime.md does not show:\n"
                                                     << snippet;
}

}  // namespace
