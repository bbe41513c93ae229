// The helpers tests lean on: a CSV read by its header's names, and a working directory and an
// environment variable put back however a test leaves, a failure included.
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <gtest/gtest.h>

#include "support/csv_table.h"
#include "support/test_support.h"

namespace decant::testing {
namespace {

namespace fs = std::filesystem;

TEST(CsvTable, ReadsCellsByColumnName) {
  const CsvTable t = CsvTable::Parse("frame,time_s,phase,note\n0,0.5,pouring,\n\n1,1.5,done,x\n");
  EXPECT_EQ(t.header(), (std::vector<std::string>{"frame", "time_s", "phase", "note"}));
  ASSERT_EQ(t.size(), 2u);  // the empty line skipped
  EXPECT_EQ(t.At(0, "phase"), "pouring");
  EXPECT_EQ(t.At(0, "note"), "");  // a trailing empty cell is a cell
  EXPECT_DOUBLE_EQ(t.Number(1, "time_s"), 1.5);
  EXPECT_EQ(t.Last("phase"), "done");
  EXPECT_DOUBLE_EQ(t.LastNumber("frame"), 1.0);
  EXPECT_EQ(t.Numbers("time_s"), (std::vector<double>{0.5, 1.5}));
  EXPECT_TRUE(t.Has("phase"));
  EXPECT_FALSE(t.Has("tilt_rad"));
}

TEST(CsvTable, SaysWhichColumnRowOrCellItCouldNotRead) {
  const CsvTable t = CsvTable::Parse("a,b\n1,x\n2\n", "csv 'c.csv'");
  EXPECT_THROW_WITH(t.At(0, "c"), std::runtime_error, "csv 'c.csv'", "no column 'c'", "'a,b'");
  EXPECT_THROW_WITH(t.Number(0, "b"), std::runtime_error, "'x' is not a number");
  EXPECT_THROW_WITH(t.At(1, "b"), std::runtime_error, "data row 1 has 1 cells");
  EXPECT_THROW_WITH(t.At(5, "a"), std::runtime_error, "no data row 5");
  EXPECT_THROW_WITH(CsvTable::Parse(""), std::runtime_error, "no header");
  EXPECT_THROW_WITH(CsvTable::Read("/nonexistent/x.csv"), std::runtime_error, "x.csv",
                    "cannot open");
  EXPECT_THROW(CsvTable::Parse("a\n").Last("a"), std::runtime_error);
}

TEST(ScopedCurrentPath, PutsTheDirectoryBackEvenWhenTheTestFails) {
  const fs::path before = fs::current_path();
  TempDir tmp;
  try {
    const ScopedCurrentPath in_tmp(tmp.path());
    EXPECT_EQ(fs::current_path(), fs::canonical(tmp.path()));
    throw std::runtime_error("a failure half-way");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(fs::current_path(), before);
}

TEST(ScopedEnv, SetsOrUnsetsAndPutsBackWhatWasThere) {
  setenv("DECANT_SUPPORT_TEST", "old", 1);
  {
    const ScopedEnv set("DECANT_SUPPORT_TEST", "new");
    EXPECT_STREQ(std::getenv("DECANT_SUPPORT_TEST"), "new");
    {
      const ScopedEnv unset("DECANT_SUPPORT_TEST", nullptr);
      EXPECT_EQ(std::getenv("DECANT_SUPPORT_TEST"), nullptr);
    }
    EXPECT_STREQ(std::getenv("DECANT_SUPPORT_TEST"), "new");
  }
  EXPECT_STREQ(std::getenv("DECANT_SUPPORT_TEST"), "old");
  unsetenv("DECANT_SUPPORT_TEST");
  { const ScopedEnv set("DECANT_SUPPORT_TEST", "x"); }
  EXPECT_EQ(std::getenv("DECANT_SUPPORT_TEST"), nullptr);
}

}  // namespace
}  // namespace decant::testing
