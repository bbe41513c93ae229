// Decant's two kinds of failure: an InputError carries its message as it was given; a broken
// invariant (DECANT_DEMAND) aborts, naming the condition, the file and the line.
#include "decant/base/error.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace decant {
namespace {

TEST(InputError, IsARuntimeErrorWithItsMessage) {
  try {
    throw InputError("mesh 'cup.obj': extent 120.0 m along z");
  } catch (const std::runtime_error& e) {  // front ends catch it as one
    EXPECT_STREQ(e.what(), "mesh 'cup.obj': extent 120.0 m along z");
    EXPECT_NE(dynamic_cast<const InputError*>(&e), nullptr);
  }
}

TEST(DecantDemand, PassesSilentlyAndEvaluatesItsConditionOnce) {
  int evaluated = 0;
  DECANT_DEMAND(++evaluated == 1);
  EXPECT_EQ(evaluated, 1);
  // A statement of its own: safe in an unbraced if/else.
  if (evaluated == 0)
    DECANT_DEMAND(false);
  else
    ++evaluated;
  EXPECT_EQ(evaluated, 2);
}

TEST(DecantDemandDeathTest, AbortsNamingTheConditionFileAndLine) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const int line = __LINE__ + 1;
  EXPECT_DEATH(DECANT_DEMAND(1 + 1 == 3),
               "internal error: DECANT_DEMAND\\(1 \\+ 1 == 3\\) failed at .*error_test\\.cpp:" +
                   std::to_string(line));
}

}  // namespace
}  // namespace decant
