#include "io/csv.h"

#include <gtest/gtest.h>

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

TEST(CsvTest, QuotedNamesCrlfAndATimeColumn) {
  const SampledClip s = ReadCsv(TestData("csv/quoted_crlf.csv"));
  ASSERT_EQ(s.channels(), 3u);
  EXPECT_EQ(s.infos[0].name, "Hips.Xposition");
  EXPECT_EQ(s.infos[1].unit, "deg");
  EXPECT_EQ(s.infos[2].name, "a \"quoted\", name");
  EXPECT_EQ(s.times_s, (std::vector<double>{0, 0.5, 1}));
  EXPECT_EQ(s.frame_time_s, 0.5);
  EXPECT_EQ(s.at(1, 1), -175);
}

TEST(CsvTest, NoTimeColumnUsesTheGivenFrameTime) {
  const SampledClip s = ReadCsv(TestData("csv/no_time.csv"), 0.25);
  EXPECT_EQ(s.times_s, (std::vector<double>{0, 0.25, 0.5, 0.75}));
  EXPECT_EQ(s.frame_time_s, 0.25);
  EXPECT_EQ(s.at(3, 1), 4);
}

TEST(CsvTest, NonUniformTimesHaveNoFrameTime) {
  const SampledClip s = ReadCsv(TestData("csv/nonuniform.csv"));
  EXPECT_EQ(s.frame_time_s, 0);
  EXPECT_EQ(s.times_s[2], 0.35);
}

TEST(CsvTest, WriteThenReadIsExact) {
  const SampledClip s = ReadCsv(TestData("csv/quoted_crlf.csv"));
  std::vector<std::string> names;
  for (const ChannelInfo& i : s.infos) names.push_back(i.name);
  const SampledClip back = ParseCsv(FormatCsv(names, s.times_s, s.values.data()), "back.csv");
  EXPECT_EQ(back.values, s.values);
  EXPECT_EQ(back.times_s, s.times_s);
  for (std::size_t c = 0; c < names.size(); ++c) EXPECT_EQ(back.infos[c].name, names[c]);
}

}  // namespace
}  // namespace keyfit
