// groundtruth.csv's volumes, one per frame, as training and evaluation read them; a file that is
// missing or a row without a volume is refused by name.
#include "decant/eval/ground_truth_file.h"

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::eval {
namespace {

using testing::TempDir;
using testing::WriteText;

TEST(ReadGroundTruthVolumes, ReadsTheVolumeOfEveryFrame) {
  TempDir tmp;
  WriteText(tmp / "groundtruth.csv",
            "index,time_s,viterbi_ml,volume_ml\n0,0,0,0.5\n1,0.0333,20,21.25\n2,0.0667,40,-1e-3\n");
  EXPECT_EQ(ReadGroundTruthVolumes(tmp.path()), (std::vector<double>{0.5, 21.25, -1e-3}));
  WriteText(tmp / "groundtruth.csv", "index,time_s,viterbi_ml,volume_ml\n");
  EXPECT_TRUE(ReadGroundTruthVolumes(tmp.path()).empty());
}

TEST(ReadGroundTruthVolumes, RefusesAMissingFileOrARowWithoutAVolume) {
  TempDir tmp;
  EXPECT_THROW_WITH(ReadGroundTruthVolumes(tmp.path()), InputError, "groundtruth.csv",
                    "run `decant-cli groundtruth` first");
  for (const char* row : {"1,0.03,20,", "1,0.03,20,abc", "1,0.03,20,nan", "1,0.03,20,inf", ""}) {
    WriteText(tmp / "groundtruth.csv",
              std::string("index,time_s,viterbi_ml,volume_ml\n0,0,0,1\n") + row + "\n2,0,0,3\n");
    const std::string quoted = std::string("row '") + row + "'";
    EXPECT_THROW_WITH(ReadGroundTruthVolumes(tmp.path()), InputError, "groundtruth.csv",
                      quoted.c_str(), "volume_ml");
  }
}

}  // namespace
}  // namespace decant::eval
