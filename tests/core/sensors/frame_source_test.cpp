// FrameSource's public Next checks its timeout before a backend sees it (Drake's pattern: the
// public method validates, the protected virtual does the work), and the camera double keeps the
// contract every source keeps (backend_conformance.h).
#include "decant/sensors/frame_source.h"

#include <cmath>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/backend_conformance.h"
#include "support/backend_doubles.h"
#include "support/test_support.h"

namespace decant::sensors {
namespace {

using testing::FakeFrameSource;
using testing::FakeFrameSourceOptions;
using testing::ManualClock;

TEST(FrameSource, RefusesABadTimeoutBeforeTheBackendSeesIt) {
  ManualClock clock;
  FakeFrameSource source(clock);
  EXPECT_THROW_WITH(source.Next(-1.0), InputError, "frame source 'fake camera'", "timeout",
                    "finite value >= 0");
  EXPECT_THROW(source.Next(std::nan("")), InputError);
  EXPECT_THROW(source.Next(INFINITY), InputError);
  EXPECT_EQ(source.frames_sent(), 0);
  EXPECT_EQ(clock.Now(), 0.0) << "a refused wait let time pass";
  ASSERT_TRUE(source.Next(0.0).has_value());  // zero: a poll, allowed
  EXPECT_EQ(source.frames_sent(), 1);
}

TEST(FakeFrameSource, KeepsTheFrameSourceContract) {
  ManualClock clock;
  FakeFrameSource endless(clock);
  testing::ExpectFrameSourceConforms(endless);
  ManualClock clock2;
  FakeFrameSourceOptions colour_only;
  colour_only.has_thermal = false;
  colour_only.frames = 5;
  colour_only.source = "sim";
  FakeFrameSource finite(clock2, colour_only);
  testing::FrameSourceConformance ends;
  ends.frames = 5;
  ends.finite = true;
  testing::ExpectFrameSourceConforms(finite, ends);
}

TEST(FakeFrameSource, ASilentSourceLetsTheTimeoutPassAndSaysWhy) {
  ManualClock clock;
  FakeFrameSourceOptions o;
  o.silent_from_s = 0.09;
  FakeFrameSource source(clock, o);
  int frames = 0;
  while (source.Next(0.5))
    ++frames;
  EXPECT_EQ(frames, 3);  // 0, 1/30 and 2/30 s; 3/30 s is past 0.09 s
  EXPECT_NEAR(clock.Now(), 2.0 / 30.0 + 0.5, 1e-9);
  EXPECT_FALSE(source.finished()) << "silence is not the end";
  EXPECT_THAT(source.StallReport(), ::testing::HasSubstr("silent"));
  testing::FrameSourceConformance silent;
  silent.frames = 2;
  silent.timeout_s = 0.2;
  silent.sends = false;
  testing::ExpectFrameSourceConforms(source, silent);
}

}  // namespace
}  // namespace decant::sensors
