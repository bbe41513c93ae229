// Finding the shipped resources: $DECANT_RESOURCES first, refused by name when it is not a
// directory; otherwise a tree that has the containers in it.
#include "decant/base/resources.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;

TEST(FindResourceDir, TakesTheEnvironmentsDirectoryFirst) {
  testing::TempDir tmp;
  const testing::ScopedEnv env("DECANT_RESOURCES", tmp.path().c_str());
  EXPECT_EQ(FindResourceDir(), tmp.path());
}

TEST(FindResourceDir, RefusesAnEnvironmentThatIsNotADirectoryByName) {
  testing::TempDir tmp;
  testing::WriteText(tmp / "file", "x");
  for (const fs::path& bad : {tmp / "missing", tmp / "file"}) {
    const testing::ScopedEnv env("DECANT_RESOURCES", bad.c_str());
    const std::string quoted = "DECANT_RESOURCES='" + bad.string() + "' is not a directory";
    EXPECT_THROW_WITH(FindResourceDir(), InputError, quoted.c_str());
  }
}

TEST(FindResourceDir, WithoutTheEnvironmentFindsTheShippedContainers) {
  for (const char* unset : {static_cast<const char*>(nullptr), ""}) {  // empty counts as unset
    const testing::ScopedEnv env("DECANT_RESOURCES", unset);
    const fs::path dir = FindResourceDir();
    EXPECT_TRUE(fs::is_directory(dir / "containers")) << dir;
    EXPECT_TRUE(fs::exists(dir / "containers" / "tan_mug" / "container.json")) << dir;
  }
}

}  // namespace
}  // namespace decant
