#include "io/csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::TestData;

using BadCase = testing::BadFileCase;

TEST(CsvTest, EveryErrorHasItsExactMessage) {
  const BadCase cases[] = {
      {"ragged.csv", 3, 1, "expected 3 values, got 2"},
      {"not_a_number.csv", 3, 7, "'two' is not a finite number"},
      {"time_backwards.csv", 4, 1, "time 0.1 is not after the previous row's 0.2"},
      {"no_rows.csv", 1, 1, "no data rows after the header"},
      {"no_time_column.csv", 1, 1, "no 'time' column: give the frame time (--frame-time SECONDS)"},
  };
  for (const BadCase& c : cases) {
    try {
      ReadCsv(TestData(std::string("bad/") + c.file));
      ADD_FAILURE() << c.file << " parsed";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.message(), c.message) << c.file;
      EXPECT_EQ(e.line(), c.line) << c.file;
      EXPECT_EQ(e.column(), c.column) << c.file;
    }
  }
  EXPECT_THROW(ParseCsv("", "e.csv"), ParseError);
  EXPECT_THROW(ParseCsv("time,a,a\n0,1,2\n", "dup.csv"), ParseError);
  EXPECT_THROW(ParseCsv("time,\"a\n0,1\n", "quote.csv"), ParseError);
}

// An empty cell is a missing sample (a gap), and a missing sample is written as an empty cell;
// the time column is never empty.
TEST(CsvTest, EmptyCellsAreMissingSamplesBothWays) {
  const SampledFile f = ParseCsv("time,a,b\n0,1,\n0.1,,2\n0.2,3,4\n", "g.csv");
  ASSERT_EQ(f.samples.values.size(), 6u);
  EXPECT_TRUE(std::isnan(f.samples.at(0, 1)));
  EXPECT_TRUE(std::isnan(f.samples.at(1, 0)));
  EXPECT_EQ(f.samples.at(2, 1), 4);
  EXPECT_EQ(f.samples.Missing(0), 1u);
  EXPECT_EQ(FormatCsv({"a", "b"}, f.samples.times_s, f.samples.values.data()),
            "time,a,b\n0,1,\n0.1,,2\n0.2,3,4\n");
  testing::ExpectThrowsWithMessage<ParseError>([] { ParseCsv("time,a\n0,1\n,2\n", "t.csv"); },
                                               "t.csv:3:1: '' is not a finite number");
}

TEST(CsvTest, QuotedNamesCrlfAndATimeColumn) {
  const SampledFile s_file = ReadCsv(TestData("csv/quoted_crlf.csv"));
  const Samples& s = s_file.samples;
  ASSERT_EQ(s.channels(), 3u);
  EXPECT_EQ(s.infos[0].name, "Hips.Xposition");
  EXPECT_EQ(s.infos[1].unit, "deg");
  EXPECT_EQ(s.infos[2].name, "a \"quoted\", name");
  EXPECT_EQ(s.times_s, (std::vector<double>{0, 0.5, 1}));
  EXPECT_EQ(s.frame_time_s, 0.5);
  EXPECT_EQ(s.at(1, 1), -175);
}

TEST(CsvTest, NoTimeColumnUsesTheGivenFrameTime) {
  const SampledFile s_file = ReadCsv(TestData("csv/no_time.csv"), 0.25);
  const Samples& s = s_file.samples;
  EXPECT_EQ(s.times_s, (std::vector<double>{0, 0.25, 0.5, 0.75}));
  EXPECT_EQ(s.frame_time_s, 0.25);
  EXPECT_EQ(s.at(3, 1), 4);
}

TEST(CsvTest, NonUniformTimesHaveNoFrameTime) {
  const SampledFile s_file = ReadCsv(TestData("csv/nonuniform.csv"));
  const Samples& s = s_file.samples;
  EXPECT_EQ(s.frame_time_s, 0);
  EXPECT_EQ(s.times_s[2], 0.35);
}

TEST(CsvTest, WriteThenReadIsExact) {
  const SampledFile s_file = ReadCsv(TestData("csv/quoted_crlf.csv"));
  const Samples& s = s_file.samples;
  std::vector<std::string> names;
  for (const ChannelInfo& i : s.infos) names.push_back(i.name);
  const SampledFile back_file = ParseCsv(FormatCsv(names, s.times_s, s.values.data()), "back.csv");
  const Samples& back = back_file.samples;
  EXPECT_EQ(back.values, s.values);
  EXPECT_EQ(back.times_s, s.times_s);
  for (std::size_t c = 0; c < names.size(); ++c) EXPECT_EQ(back.infos[c].name, names[c]);
}

TEST(CsvTest, RandomWriteThenReadIsExact) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> count(1, 12), frames(1, 60), exponent(-30, 30);
    std::uniform_real_distribution<double> u(-1, 1), step(1e-4, 0.5);
    const int channels = count(rng);
    std::vector<std::string> names;
    for (int c = 0; c < channels; ++c)
      names.push_back((c % 3 ? "j" : "a, \"b\" ") + std::to_string(c) +
                      (c % 2 ? ".Xrotation" : ""));
    const int n = frames(rng);
    std::vector<double> times(n), values(static_cast<std::size_t>(n * channels));
    double t = u(rng);
    for (double& x : times) x = t += step(rng);
    for (double& v : values) v = u(rng) * std::pow(10.0, exponent(rng));
    const SampledFile back = ParseCsv(FormatCsv(names, times, values.data()), "random.csv");
    SCOPED_TRACE(seed);
    EXPECT_EQ(back.samples.times_s, times);
    EXPECT_EQ(back.samples.values, values);
    ASSERT_EQ(back.samples.channels(), names.size());
    for (std::size_t c = 0; c < names.size(); ++c) {
      EXPECT_EQ(back.samples.infos[c].name, names[c]);
      EXPECT_EQ(back.samples.infos[c].is_angle(), c % 2 == 1);
    }
  }
}

TEST(CsvTest, ChannelInfoFromAColumnName) {
  const ChannelInfo a = CsvChannelInfo("mixamorig:Hips.Zrotation");
  EXPECT_EQ(a.joint, "mixamorig:Hips");
  EXPECT_EQ(a.dof, Dof::kZRotation);
  EXPECT_EQ(a.unit, "deg");
  const ChannelInfo b = CsvChannelInfo("Hips.Xposition");
  EXPECT_EQ(b.dof, Dof::kXPosition);
  EXPECT_EQ(b.unit, "units");
  EXPECT_FALSE(b.is_angle());
  const ChannelInfo c = CsvChannelInfo("elbow_ROTATION");  // ends in "rotation": degrees
  EXPECT_EQ(c.unit, "deg");
  EXPECT_EQ(c.dof, Dof::kOther);
  EXPECT_TRUE(c.is_angle());
  EXPECT_EQ(c.joint, "");
  EXPECT_EQ(CsvChannelInfo("x").unit, "units");
  EXPECT_EQ(CsvChannelInfo("a.b.Yrotation").joint, "a.b");
}

}  // namespace
}  // namespace keyfit
