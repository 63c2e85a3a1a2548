#include "convert/tolerances.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace keyfit {
namespace {

// Markers of unknown unit and no skeleton: the position tolerance is 0.06% of the motion's
// extent, which a marker missing at the first frame (a gap) takes part in as much as any.
TEST(PrepareFileTest, AMarkerMissingAtTheFirstFrameCountsInTheExtent) {
  SampledFile file;
  file.format = SampleFormat::kCsv;
  file.path = "markers.csv";
  file.samples = testing::MakeClip({"a.x", "b.x"}, {{0, 1, 2, 3}, {NAN, 0, 500, 1000}},
                                   testing::UniformTimes(4, 0.01), 0.01);
  const PreparedFile p = PrepareFile(ToleranceArgs(), file, false);
  EXPECT_DOUBLE_EQ(p.tolerance.position, 0.0006 * 1000);  // b's range, not a's 3
}

}  // namespace
}  // namespace keyfit
