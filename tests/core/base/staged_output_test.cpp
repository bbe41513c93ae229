// Where staged outputs are made (beside their final paths, the extension kept), and what Commit
// and a failure do with them. (Whole-or-nothing and the overwrite refusal are in
// hostile_input_test.)
#include "decant/base/staged_output.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

TEST(StagedOutputs, StagesBesideTheFinalPathKeepingTheExtension) {
  TempDir tmp;
  StagedOutputs staged(/*overwrite=*/false);
  EXPECT_EQ(staged.Add(tmp / "out" / "volumes.csv"), tmp / "out" / "volumes.partial.csv");
  EXPECT_EQ(staged.Add(tmp / "out" / "labels"), tmp / "out" / "labels.partial");
  // A folder named with a trailing slash is the same folder.
  EXPECT_EQ(staged.Add(tmp / "out" / "masks/"), tmp / "out" / "masks.partial");
  EXPECT_EQ(staged.Add(tmp / "out" / "plot.v2.png"), tmp / "out" / "plot.v2.partial.png");
  EXPECT_TRUE(fs::is_directory(tmp / "out")) << "the parent is made, so the writer can write";
  EXPECT_THROW_WITH(staged.Add(""), InputError, "empty");
}

TEST(StagedOutputs, RemovesAStaleTemporaryAndCommitsWhatWasMade) {
  TempDir tmp;
  fs::create_directories(tmp / "labels.partial");
  WriteText(tmp / "labels.partial" / "000040.png", "from a run that was killed");
  WriteText(tmp / "volumes.csv", "old");
  {
    StagedOutputs staged(/*overwrite=*/true);
    const fs::path labels = staged.Add(tmp / "labels");
    EXPECT_FALSE(fs::exists(labels)) << "a killed run's temporary is not carried into this one";
    fs::create_directories(labels);
    WriteText(labels / "000000.png", "new");
    WriteText(staged.Add(tmp / "volumes.csv"), "new");
    (void)staged.Add(tmp / "not_made.json");  // chosen not to be made: Commit skips it
    staged.Commit();
  }
  EXPECT_TRUE(fs::exists(tmp / "labels" / "000000.png"));
  EXPECT_FALSE(fs::exists(tmp / "labels" / "000040.png"));
  std::ifstream in(tmp / "volumes.csv");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "new");  // a file replaced by its new version
  EXPECT_FALSE(fs::exists(tmp / "not_made.json"));
  EXPECT_FALSE(fs::exists(tmp / "volumes.partial.csv"));
  EXPECT_FALSE(fs::exists(tmp / "labels.partial"));
}

TEST(StagedOutputs, ACommitThatCannotPutAPathInPlaceNamesItAndLeavesNoTemporary) {
  TempDir tmp;
  fs::create_directories(tmp / "report.json" / "inside");  // a folder where the file should go
  const std::string report = (tmp / "report.json").string();
  const std::string named = "cannot put '" + report + "' in place";
  {
    StagedOutputs staged(/*overwrite=*/true);
    WriteText(staged.Add(report), "{}");
    EXPECT_THROW_WITH(staged.Commit(), InputError, named.c_str());
  }
  EXPECT_FALSE(fs::exists(tmp / "report.partial.json"));
  EXPECT_TRUE(fs::exists(tmp / "report.json" / "inside"));
}

}  // namespace
}  // namespace decant
