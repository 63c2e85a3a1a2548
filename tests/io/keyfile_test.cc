#include "io/keyfile.h"

#include <gtest/gtest.h>

#include <random>

#include "io/bvh.h"
#include "io/csv.h"
#include "io/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::TestData;

KeyFile RandomKeyFile(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), gap(1e-3, 0.5);
  std::uniform_int_distribution<int> rule(0, 5), mode(0, 4), count(0, 30);
  KeyFile f;
  f.source.file = "clip.bvh";
  f.source.frame_time_s = 1.0 / 120;
  f.source.frame_count = 99;
  f.source.start_time_s = 0.25;
  f.source.skeleton = ReadBvh(TestData("bvh/multiroot_orders.bvh")).skeleton;
  for (int c = 0; c < 12; ++c) {
    std::vector<Keyframe> keys(static_cast<std::size_t>(count(rng)));
    double t = u(rng) * 10;
    for (Keyframe& k : keys) {
      k.time_s = t += gap(rng);
      k.value = u(rng) * std::pow(10.0, 6 * u(rng));  // many magnitudes
      k.in_slope_per_s = u(rng) * 1e3;
      k.out_slope_per_s = u(rng) * 1e-3;
      k.in_rule = TangentRule::kFixed;                   // keeps the stored slopes...
      k.out_rule = static_cast<TangentRule>(rule(rng));  // ...or not: either must round-trip
      if (u(rng) > 0.7) {
        k.has_jump = true;
        k.in_value = u(rng) * 100;
      }
    }
    f.clip.infos.push_back(CsvChannelInfo("joint" + std::to_string(c) + ".Zrotation"));
    if (c % 3 == 1)  // some channels with gaps in the source
      f.clip.infos.back().gaps = {{0.125, 0.25}, {1.0 / 3, 1.0 / 3}, {2, 7.25}};
    f.clip.channels.emplace_back(keys, static_cast<Extrapolation>(mode(rng)),
                                 static_cast<Extrapolation>(mode(rng)));
  }
  return f;
}

TEST(KeyFileTest, WriteThenReadIsTheIdentity) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const KeyFile f = RandomKeyFile(seed);
    const std::string text = FormatKeyFile(f);
    const KeyFile back = ParseKeyFile(text, "k.json");
    EXPECT_EQ(FormatKeyFile(back), text);
    ASSERT_EQ(back.clip.size(), f.clip.size());
    for (std::size_t c = 0; c < f.clip.size(); ++c) {
      const auto& a = f.clip.channels[c];
      const auto& b = back.clip.channels[c];
      EXPECT_EQ(back.clip.infos[c].name, f.clip.infos[c].name);
      ASSERT_EQ(back.clip.infos[c].gaps.size(), f.clip.infos[c].gaps.size());
      for (std::size_t g = 0; g < f.clip.infos[c].gaps.size(); ++g) {
        EXPECT_EQ(back.clip.infos[c].gaps[g].from_s, f.clip.infos[c].gaps[g].from_s);
        EXPECT_EQ(back.clip.infos[c].gaps[g].to_s, f.clip.infos[c].gaps[g].to_s);
      }
      EXPECT_EQ(b.pre(), a.pre());
      EXPECT_EQ(b.post(), a.post());
      ASSERT_EQ(b.size(), a.size());
      for (std::size_t k = 0; k < a.size(); ++k) {
        const Keyframe& x = a.keys()[k];
        const Keyframe& y = b.keys()[k];
        EXPECT_EQ(x.time_s, y.time_s);  // identical doubles
        EXPECT_EQ(x.value, y.value);
        EXPECT_EQ(x.in_slope_per_s, y.in_slope_per_s);
        EXPECT_EQ(x.out_slope_per_s, y.out_slope_per_s);
        EXPECT_EQ(x.in_rule, y.in_rule);
        EXPECT_EQ(x.out_rule, y.out_rule);
        EXPECT_EQ(x.has_jump, y.has_jump);
        if (x.has_jump) {
          EXPECT_EQ(x.in_value, y.in_value);
        }
      }
      for (double t = -12; t < 30; t += 0.173) EXPECT_EQ(a.Evaluate(t), b.Evaluate(t));
    }
    EXPECT_EQ(back.source.frame_time_s, f.source.frame_time_s);
    EXPECT_EQ(back.source.frame_count, 99u);
    testing::ExpectSameSkeleton(f.source.skeleton, back.source.skeleton);
  }
}

// The complete example in docs/formats.md ("The keyframe file") is a file keyfit reads as
// described.
TEST(KeyFileTest, TheDocumentedExampleReads) {
  const std::string readme =
      testing::ReadText(std::string(KEYFIT_TESTDATA) + "/../docs/formats.md");
  const std::size_t section = readme.find("## The keyframe file");
  ASSERT_NE(section, std::string::npos);
  const std::size_t begin = readme.find("```json\n", section);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = readme.find("```", begin + 8);
  const KeyFile f = ParseKeyFile(readme.substr(begin + 8, end - begin - 8), "docs/formats.md");
  ASSERT_EQ(f.clip.size(), 2u);
  EXPECT_EQ(f.source.frame_count, 4u);
  EXPECT_EQ(f.clip.infos[0].unit, "deg");
  const Channel& root = f.clip.channels[1];
  EXPECT_EQ(root.pre(), Extrapolation::kLinear);
  EXPECT_EQ(root.post(), Extrapolation::kCycle);
  // Flat out of (0, 1); into the arriving 2.5 the smooth rule falls back to linear (a last key
  // with a jump): slope 3. Half way: (1 + 2.5) / 2 + (0 - 3 * 0.5) / 8.
  EXPECT_DOUBLE_EQ(root.Evaluate(0.25), 1.5625);
  EXPECT_EQ(root.Evaluate(0.5), 4.0);                           // the value leaving the jump key
  EXPECT_NEAR(f.clip.channels[0].Evaluate(0.75), 15.0, 1e-12);  // linear: slopes 20 both ends
}

TEST(KeyFileTest, UnknownMembersAreIgnored) {
  const std::string text =
      R"({"format":"keyfit","version":1,"generator":{"name":"other"},
          "source":{"file":"a.csv","format":"csv","frame_time_s":0.1,"frame_count":2,"x":1},
          "channels":[{"name":"a","color":"red","keys":[{"t":0,"v":1,"in":0,"out":0,
          "in_rule":"flat","out_rule":"flat","note":"hi"}]}]})";
  const KeyFile f = ParseKeyFile(text, "x.json");
  ASSERT_EQ(f.clip.size(), 1u);
  EXPECT_EQ(f.clip.channels[0].Evaluate(3), 1);
}

TEST(KeyFileTest, GapsMustBeOrderedPairs) {
  const std::string head =
      R"({"format":"keyfit","version":1,"source":{"file":"m.c3d","format":"c3d",)"
      R"("frame_time_s":0.01,"frame_count":3},"channels":[{"name":"M.x","keys":[)"
      R"({"t":0,"v":1,"in":0,"out":0,"in_rule":"fixed","out_rule":"fixed"}],"gaps":)";
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseKeyFile(head + "[[0.5, 0.2]]}]}", "g.json"); },
      "g.json: channels[0].gaps[0]: gaps must be finite, from <= to, in time order and apart");
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseKeyFile(head + "[[0.1, 0.2], [0.2, 0.3]]}]}", "g.json"); },
      "g.json: channels[0].gaps[1]: gaps must be finite, from <= to, in time order and apart");
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseKeyFile(head + "[0.5]}]}", "g.json"); },
      "g.json: channels[0].gaps[0]: expected [from, to]: two times in seconds");
  const KeyFile ok = ParseKeyFile(head + "[[0.01, 0.02]]}]}", "g.json");
  EXPECT_EQ(ok.source.format, SampleFormat::kC3d);
  EXPECT_TRUE(ok.clip.infos[0].InGap(0.015));
  EXPECT_FALSE(ok.clip.infos[0].InGap(0.025));
}

TEST(KeyFileTest, EveryErrorHasItsExactMessage) {
  struct Case {
    const char* file;
    std::size_t line, column;
    const char* message;
  };
  const Case cases[] = {
      {"invalid_json.keys.json", 4, 16,
       "invalid JSON: syntax error while parsing value - unexpected ','; expected '[', '{', or a "
       "literal"},
      {"missing_member.keys.json", 0, 0, "channels[0].keys[1]: missing member 'v'"},
      {"unsorted_keys.keys.json", 0, 0,
       "channels[0] 'a': key 1: time 0.5 s is not after key 0's time 1 s (key times must "
       "increase strictly)"},
      {"future_version.keys.json", 0, 0,
       "version: version 2 is not supported (this keyfit reads 1)"},
      {"not_keyfit.keys.json", 0, 0, "format: expected \"keyfit\""},
      {"frame_time_overflow.keys.json", 2, 57,
       "number overflow parsing '1e999' (beyond the range of a double)"},
      {"value_overflow.keys.json", 2, 14,
       "number overflow parsing '1e400' (beyond the range of a double)"},
  };
  for (const Case& c : cases) {
    const std::string path = TestData(std::string("bad/") + c.file);
    try {
      ReadKeyFile(path);
      ADD_FAILURE() << c.file;
    } catch (const ParseError& e) {
      EXPECT_EQ(e.message(), c.message) << c.file;
      EXPECT_EQ(e.line(), c.line) << c.file;
      EXPECT_EQ(e.column(), c.column) << c.file;
      if (c.line == 0) {
        EXPECT_EQ(std::string(e.what()), path + ": " + c.message);
      }
    }
  }
}

// simdjson reads keyframe files; what it refuses nlohmann's parser reads again to name the place.
// What only simdjson refuses (an integer beyond 64 bits) is unsupported, naming the file.
TEST(KeyFileTest, WhatOnlySimdjsonRefusesIsUnsupported) {
  const std::string good =
      R"({"format":"keyfit","version":1,"source":{"file":"a.csv","format":"csv",)"
      R"("frame_time_s":0.1,"frame_count":2},"channels":[]})";
  EXPECT_EQ(ParseKeyFile(good, "x.json").clip.size(), 0u);
  std::string big = good;
  big.replace(big.find("\"frame_count\":2"), 15, "\"frame_count\":123456789012345678901234567890");
  try {
    ParseKeyFile(big, "x.json");
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("x.json: unsupported JSON: ", 0), 0u) << e.what();
  }
  // An empty text (a null pointer in a string_view) is refused with nlohmann's message.
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseKeyFile(std::string_view(), "x.json"); },
      "x.json:1:1: invalid JSON: syntax error while parsing value - unexpected end of input; "
      "expected '[', '{', or a literal");
  // nlohmann's message with the line and column, for what both refuse.
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseKeyFile(good.substr(0, 20), "x.json"); },
      "x.json:1:21: invalid JSON: syntax error while parsing object key - invalid string: "
      "missing closing quote; last read: '\"'; expected string literal");
}

// Whatever the JSON holds, what escapes is keyfit's ParseError naming the file, never an
// exception of the JSON library.
TEST(KeyFileTest, NoJsonLibraryExceptionEscapes) {
  const char* texts[] = {
      R"({"format":"keyfit","version":1,"source":{"file":"a","format":"csv","frame_time_s":-1e999,"frame_count":1},"channels":[]})",
      R"({"format":"keyfit","version":1.5,"source":{},"channels":[]})",
      R"({"format":"keyfit","version":1,"source":{"file":"a","format":"csv","frame_time_s":0.1,"frame_count":1,"skeleton":{"joints":[{"name":"r","parent":-1,"offset":[0,0,"x"],"channels":[]}]}},"channels":[]})",
      R"({"format":"keyfit","version":1,"source":{"file":"a","format":"csv","frame_time_s":0.1,"frame_count":1,"times_s":[0,"x"]},"channels":[]})",
      R"({"format":"keyfit","version":1,"source":{"file":"a","format":"csv","frame_time_s":0.1,"frame_count":1,"skeleton":{"joints":[{"name":"r","parent":-1,"offset":[0,0,0],"end_site":"yes"}]}},"channels":[]})",
      "[1, 2, 3]",
      "\xff\xfe",
  };
  for (const char* text : texts) {
    try {
      ParseKeyFile(text, "x.json");
      ADD_FAILURE() << text;
    } catch (const ParseError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("x.json:", 0), 0u) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ParseError: " << e.what() << " for " << text;
    }
  }
}

}  // namespace
}  // namespace keyfit
