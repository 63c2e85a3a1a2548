#include "fit/tolerance.h"

#include <gtest/gtest.h>

namespace keyfit {
namespace {

TEST(ToleranceTest, RejectsMalformedOverrides) {
  EXPECT_THROW(ParseToleranceOverride("*Hand*"), std::invalid_argument);
  EXPECT_THROW(ParseToleranceOverride("=0.2"), std::invalid_argument);
  EXPECT_THROW(ParseToleranceOverride("*=zero"), std::invalid_argument);
  EXPECT_THROW(ParseToleranceOverride("*=-1"), std::invalid_argument);
  try {
    ParseToleranceOverride("*Hand*");
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "expected PATTERN=VALUE, got '*Hand*'");
  }
  ToleranceOptions t;
  t.rotation_deg = 0;
  EXPECT_THROW(t.Validate(), std::invalid_argument);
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

TEST(ToleranceTest, KindDefaultsAndLastMatchWins) {
  ToleranceOptions t;
  t.overrides.push_back(ParseToleranceOverride("*Hand*.?rotation=0.2"));
  t.overrides.push_back(ParseToleranceOverride("LeftHand.*=0.05"));
  EXPECT_EQ(t.For(InfoFromName("Hips.Xrotation")), 0.5);
  EXPECT_EQ(t.For(InfoFromName("Hips.Xposition")), 0.1);
  EXPECT_EQ(t.For(InfoFromName("RightHand.Zrotation")), 0.2);
  EXPECT_EQ(t.For(InfoFromName("LeftHand.Zrotation")), 0.05);
}

}  // namespace
}  // namespace keyfit
