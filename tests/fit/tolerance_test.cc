#include "fit/tolerance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fit/error.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::ExpectThrowsWithMessage;

TEST(ToleranceTest, RejectsMalformedOverrides) {
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseToleranceOverride("*Hand*"); },
                                           "expected PATTERN=VALUE, got '*Hand*'");
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseToleranceOverride("=0.2"); },
                                           "expected PATTERN=VALUE, got '=0.2'");
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseToleranceOverride("*=zero"); },
                                           "tolerance in '*=zero' must be a positive number");
  ExpectThrowsWithMessage<InvalidArgument>([] { ParseToleranceOverride("*=-1"); },
                                           "tolerance in '*=-1' must be a positive number");
  ToleranceOptions t;
  t.rotation_deg = 0;
  ExpectThrowsWithMessage<InvalidArgument>([&] { t.Validate(); },
                                           "rotation tolerance must be a number greater than 0");
  t.rotation_deg = 0.5;
  t.position = std::nan("");
  ExpectThrowsWithMessage<InvalidArgument>([&] { t.Validate(); },
                                           "position tolerance must be a number greater than 0");
  t.position = 0.1;
  t.overrides.push_back({"*", -1});
  ExpectThrowsWithMessage<InvalidArgument>([&] { t.Validate(); },
                                           "tolerance for '*' must be a number greater than 0");
}

TEST(ToleranceTest, GlobMatches) {
  EXPECT_TRUE(GlobMatch("*Hand*.?rotation", "LeftHand.Xrotation"));
  EXPECT_TRUE(GlobMatch("*Hand*.?rotation", "RightHandThumb1.Zrotation"));
  EXPECT_FALSE(GlobMatch("*Hand*.?rotation", "LeftHand.Xposition"));
  EXPECT_TRUE(GlobMatch("*", ""));
  EXPECT_TRUE(GlobMatch("a*b*c", "aXXbYYc"));
  EXPECT_FALSE(GlobMatch("a*b*c", "aXXbYY"));
  EXPECT_TRUE(GlobMatch("Hips.?position", "Hips.Yposition"));
}

ChannelInfo Info(const std::string& name, Dof dof, const std::string& unit) {
  ChannelInfo info;
  info.name = name;
  info.dof = dof;
  info.unit = unit;
  return info;
}

TEST(ToleranceTest, KindDefaultsAndLastMatchWins) {
  ToleranceOptions t;
  t.overrides.push_back(ParseToleranceOverride("*Hand*.?rotation=0.2"));
  t.overrides.push_back(ParseToleranceOverride("LeftHand.*=0.05"));
  EXPECT_EQ(t.For(Info("Hips.Xrotation", Dof::kXRotation, "deg")), 0.5);
  EXPECT_EQ(t.For(Info("Hips.Xposition", Dof::kXPosition, "units")), 0.1);
  EXPECT_EQ(t.For(Info("RightHand.Zrotation", Dof::kZRotation, "deg")), 0.2);
  EXPECT_EQ(t.For(Info("LeftHand.Zrotation", Dof::kZRotation, "deg")), 0.05);
  // An angle by its unit alone (a CSV column "...rotation") takes the rotation tolerance.
  EXPECT_EQ(t.For(Info("elbow_rotation", Dof::kOther, "deg")), 0.5);
  EXPECT_EQ(t.For(Info("elbow_angle", Dof::kOther, "units")), 0.1);
}

}  // namespace
}  // namespace keyfit
