// Helpers shared by Decant's tests: test-data paths, temporary directories, and matching the
// message of an expected exception.
#pragma once

#include <filesystem>
#include <optional>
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
// The file's bytes ("" when it cannot be read).
std::string ReadBytes(const std::filesystem::path& path);

// Makes `dir` the working directory and restores the one before when it goes, however the test
// leaves its scope (a failed ASSERT or QVERIFY returns early; an exception unwinds).
class ScopedCurrentPath {
 public:
  explicit ScopedCurrentPath(const std::filesystem::path& dir);
  ~ScopedCurrentPath();
  ScopedCurrentPath(const ScopedCurrentPath&) = delete;
  ScopedCurrentPath& operator=(const ScopedCurrentPath&) = delete;

 private:
  std::filesystem::path previous_;
};

// Sets (or, with nullptr, unsets) the environment variable `name` and restores what it was when
// it goes.
class ScopedEnv {
 public:
  ScopedEnv(std::string name, const char* value);
  ~ScopedEnv();
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> previous_;
};

}  // namespace decant::testing

// Expects `statement` to throw `exception_type` with a message containing every one of the
// following strings.
#define EXPECT_THROW_WITH(statement, exception_type, ...)                               \
  do {                                                                                  \
    try {                                                                               \
      statement;                                                                        \
      ADD_FAILURE() << "expected " #statement " to throw " #exception_type;             \
    } catch (const exception_type& e) {                                                 \
      for (const std::string& part : std::initializer_list<std::string>{__VA_ARGS__}) { \
        EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr(part)) << #statement;   \
      }                                                                                 \
    }                                                                                   \
  } while (false)

#include "decant/geometry/container.h"

namespace decant::testing {

// A built-in container by id (from resources/containers), built once per process.
const geometry::Container& BuiltinContainer(const std::string& id);
// Every built-in container, in the catalogue's order (what the GUI loads).
std::vector<geometry::Container> BuiltinContainers();

}  // namespace decant::testing
