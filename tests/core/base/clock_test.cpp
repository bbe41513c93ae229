// The steady clock starts at zero when made and only goes forward, in seconds.
#include "decant/base/clock.h"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace decant {
namespace {

TEST(SteadyClock, StartsNearZeroAndGoesForwardInSeconds) {
  const SteadyClock clock;
  const double t0 = clock.Now();
  EXPECT_GE(t0, 0.0);
  EXPECT_LT(t0, 0.5);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double t1 = clock.Now();
  EXPECT_GE(t1 - t0, 0.019);  // seconds, not milliseconds
  EXPECT_LT(t1 - t0, 2.0);
  double last = t1;
  for (int i = 0; i < 1000; ++i) {
    const double t = clock.Now();
    ASSERT_GE(t, last);
    last = t;
  }
  // Through the interface, as the backends share it.
  const Clock& as_clock = clock;
  EXPECT_GE(as_clock.Now(), last);
}

}  // namespace
}  // namespace decant
