// The version recorded in everything Decant writes is the project's (CMake's PROJECT_VERSION).
#include "decant/base/version.h"

#include <string>

#include <gtest/gtest.h>

namespace decant {
namespace {

TEST(SoftwareVersion, IsDecantAndTheProjectsVersion) {
  EXPECT_EQ(std::string(SoftwareVersion()), std::string("decant ") + DECANT_EXPECTED_VERSION);
  EXPECT_EQ(SoftwareVersion(), SoftwareVersion());  // one string, for the process's life
}

}  // namespace
}  // namespace decant
