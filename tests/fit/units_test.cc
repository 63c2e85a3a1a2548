#include "fit/units.h"

#include <gtest/gtest.h>

#include <clocale>
#include <cstdlib>
#include <string>

#include "fit/error.h"
#include "fit/tolerance.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::ExpectThrowsWithMessage;

// A standing figure of `joints` joints in a column, `height` tall in all.
Skeleton Figure(int joints, double height) {
  Skeleton s;
  for (int j = 0; j < joints; ++j) {
    Joint joint;
    joint.name = "j" + std::to_string(j);
    joint.parent = j - 1;
    joint.offset = {0, j == 0 ? 0.0 : height / (joints - 1), 0};
    s.joints.push_back(joint);
  }
  return s;
}

TEST(UnitsTest, AHumanSkeletonTellsItsUnit) {
  EXPECT_EQ(InferLengthUnit(Figure(20, 1.75)).unit, LengthUnit::kMetre);
  EXPECT_EQ(InferLengthUnit(Figure(20, 175)).unit, LengthUnit::kCentimetre);
  EXPECT_EQ(InferLengthUnit(Figure(20, 1750)).unit, LengthUnit::kMillimetre);
  EXPECT_EQ(InferLengthUnit(Figure(20, 68.9)).unit, LengthUnit::kInch);
  const UnitGuess g = InferLengthUnit(Figure(20, 175));
  EXPECT_DOUBLE_EQ(g.extent, 175);
  EXPECT_EQ(g.reason,
            "20 joints, 175 units tall at rest: a human 1.75 m tall only if the unit is cm");
}

TEST(UnitsTest, ANonHumanSkeletonDoesNot) {
  const UnitGuess robot = InferLengthUnit(Figure(20, 26));  // 26 units: no unit makes a human
  EXPECT_EQ(robot.unit, LengthUnit::kUnknown);
  EXPECT_EQ(robot.reason,
            "20 joints, 26 units tall at rest: not a human's height (1.2 to 2.3 m) in m, cm, mm or "
            "in");
  const UnitGuess arm = InferLengthUnit(Figure(3, 170));  // too few joints to be a person
  EXPECT_EQ(arm.unit, LengthUnit::kUnknown);
  EXPECT_EQ(arm.reason,
            "a skeleton of 3 joints is not clearly human (8 or more are needed to "
            "infer the unit)");
}

TEST(UnitsTest, LengthsWithAndWithoutUnits) {
  EXPECT_EQ(ParseLength("1mm").unit, LengthUnit::kMillimetre);
  EXPECT_EQ(ParseLength("0.5cm").value, 0.5);
  EXPECT_EQ(ParseLength("0.002m").unit, LengthUnit::kMetre);
  EXPECT_EQ(ParseLength("2 in").unit, LengthUnit::kInch);
  EXPECT_EQ(ParseLength("0.1").unit, LengthUnit::kUnknown);
  EXPECT_DOUBLE_EQ(ToFileUnits(ParseLength("1mm"), LengthUnit::kCentimetre), 0.1);
  EXPECT_DOUBLE_EQ(ToFileUnits(ParseLength("0.5cm"), LengthUnit::kMetre), 0.005);
  EXPECT_DOUBLE_EQ(ToFileUnits(ParseLength("1in"), LengthUnit::kMillimetre), 25.4);
  EXPECT_EQ(ToFileUnits(ParseLength("0.3"), LengthUnit::kUnknown), 0.3);
  ExpectThrowsWithMessage<InvalidArgument>(
      [] { ToFileUnits(ParseLength("1mm"), LengthUnit::kUnknown); },
      "the file's length unit is unknown: give --units (m, cm, mm or in) to use a length in mm");
}

TEST(UnitsTest, BadLengthsSaySo) {
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseLength("0"); },
                                           "'0': a length must be greater than 0");
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseLength("-1mm"); },
                                           "'-1mm': a length must be greater than 0");
  ExpectThrowsWithMessage<InvalidArgument>(
      [] { ParseLength("1 furlong"); },
      "'1 furlong' is not a length: expected a number, then optionally mm, cm, m or in");
  ExpectThrowsWithMessage<InvalidArgument>(
      [] { ParseLength("parsec"); },
      "'parsec' is not a length: expected a number, then optionally mm, cm, m or in");
  LengthUnit u;
  EXPECT_FALSE(ParseLengthUnit("parsec", &u));
}

// A host program that sets LC_NUMERIC (a German locale writes 0,5) does not change how keyfit
// reads 0.5: lengths and tolerance overrides are parsed without the C locale. The locale is
// compiled here with Debian's localedef (libc-bin) into a directory of the test's own.
TEST(UnitsTest, NumbersReadTheSameInAnyCLocale) {
  const testing::TempDir dir;
  const std::string compile =
      "localedef -i de_DE -f UTF-8 " + dir.Path("de_DE.UTF-8") + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(compile.c_str()), 0) << "localedef could not make de_DE.UTF-8";
  setenv("LOCPATH", dir.Path("").c_str(), 1);
  ASSERT_NE(std::setlocale(LC_NUMERIC, "de_DE.UTF-8"), nullptr);
  ASSERT_EQ(std::string(std::localeconv()->decimal_point), ",");
  const Length l = ParseLength("0.5mm");
  const ToleranceOverride o = ParseToleranceOverride("*Hand*=0.25");
  std::setlocale(LC_NUMERIC, "C");
  unsetenv("LOCPATH");
  EXPECT_EQ(l.value, 0.5);
  EXPECT_EQ(l.unit, LengthUnit::kMillimetre);
  EXPECT_EQ(o.value, 0.25);
}

}  // namespace
}  // namespace keyfit
