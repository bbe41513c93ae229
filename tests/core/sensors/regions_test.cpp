// The region codes are a file format (the simulator's truth_regions.png, the locator's maps):
// pinned, and distinct.
#include "decant/sensors/regions.h"

#include <gtest/gtest.h>

namespace decant::sensors {
namespace {

TEST(Regions, CodesAreThePublishedOnesAndDistinct) {
  EXPECT_EQ(kRegionInner, 255);
  EXPECT_EQ(kRegionOuter, 128);
  EXPECT_EQ(kRegionNone, 0);
  EXPECT_NE(kRegionInner, kRegionOuter);
  EXPECT_NE(kRegionOuter, kRegionNone);
  // Inner is what a mask test (non-zero, or > 128) takes as "sees into the container".
  EXPECT_GT(kRegionInner, kRegionOuter);
  EXPECT_GT(kRegionOuter, kRegionNone);
}

}  // namespace
}  // namespace decant::sensors
