// Helpers shared by Decant's tests: test-data paths, temporary directories, and matching the
// message of an expected exception.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace decant::testing {

// tests/data in the source tree.
std::filesystem::path TestDataDir();
// resources/ in the source tree.
std::filesystem::path ResourceDir();

// A fresh, empty directory for one test, removed when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Writes `text` to `path`.
void WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace decant::testing

// Expects `statement` to throw `exception_type` with a message containing every one of the
// following strings.
#define EXPECT_THROW_WITH(statement, exception_type, ...)                             \
  do {                                                                                \
    try {                                                                             \
      statement;                                                                      \
      ADD_FAILURE() << "expected " #statement " to throw " #exception_type;           \
    } catch (const exception_type& e) {                                               \
      for (const char* part : {__VA_ARGS__}) {                                        \
        EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr(part)) << #statement; \
      }                                                                               \
    }                                                                                 \
  } while (false)

#include "decant/geometry/container.h"

namespace decant::testing {

// A built-in container by id (from resources/containers), built once per process.
const geometry::Container& BuiltinContainer(const std::string& id);
// Every built-in container, in the catalogue's order (what the GUI loads).
std::vector<geometry::Container> BuiltinContainers();

}  // namespace decant::testing
