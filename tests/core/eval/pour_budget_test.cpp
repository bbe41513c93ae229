// A pour's error budget from its recording, against one worked by hand. Six frames of a 300 ml
// pour, asked for G = 100 ml (truth: source S, in the air F, target T, table P):
//
//   frame  S    F   T    P   control phase  estimate
//     0    300  0   0    0   pre-tilt         0
//     1    250  10  40   0   pouring         60
//     2    200  12  86   2   returning      104     <- the stop: first not pre-tilt or pouring
//     3    190  5   101  4   done           104     <- upright
//     4    188  1   106  5   done
//     5    187  0   108  5   done                    <- end
//
//   error            = T(end) - G             = 108 - 100        =   8
//   estimate_bias    = T(stop) - E(stop)      = 86 - 104         = -18
//   stop_rule        = E(stop) - G            = 104 - 100        =   4
//   in_air           = F(stop)                                   =  12
//   turning_upright  = S(stop) - S(upright)   = 200 - 190        =  10
//   dripped_after    = S(upright) - S(end) - F(end) = 190 - 187 - 0 = 3
//   spilled          = -(P(end) - P(stop))    = -(5 - 2)         =  -3
//   and -18 + 4 + 12 + 10 + 3 - 3 = 8.
#include "decant/eval/pour_budget.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::eval {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

fs::path Pour(const fs::path& dir) {
  testing::TinySequence s;
  s.frames = 6;
  s.initial_ml = 300;
  s.target_ml = 100;
  s.truth = {{300, 0, 0, 0},   {250, 10, 40, 0}, {200, 12, 86, 2},
             {190, 5, 101, 4}, {188, 1, 106, 5}, {187, 0, 108, 5}};
  return testing::WriteTinySequence(dir, s);
}

const char* kControl =
    "frame,time_s,has_frame,phase,target_ml,estimate_ml,stop_reason\n"
    "0,0,1,pre-tilt,100,0,\n"
    "1,0.0333,1,pouring,100,60,\n"
    "2,0.0667,1,returning,100,104,target reached\n"
    "3,0.1,1,done,100,104,target reached\n"
    "4,0.1333,1,done,100,104,target reached\n"
    "5,0.1667,1,done,100,104,target reached\n";

TEST(PourBudget, MatchesTheBudgetWorkedByHand) {
  TempDir tmp;
  const fs::path seq = Pour(tmp / "pour");
  WriteText(seq / "control.csv", kControl);
  const auto b = ComputePourBudget(seq);
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->target_ml, 100.0);
  EXPECT_DOUBLE_EQ(b->final_ml, 108.0);
  EXPECT_DOUBLE_EQ(b->error_ml, 8.0);
  EXPECT_DOUBLE_EQ(b->stop_time_s, 0.0667);
  EXPECT_DOUBLE_EQ(b->upright_time_s, 0.1);
  EXPECT_DOUBLE_EQ(b->estimate_at_stop_ml, 104.0);
  EXPECT_DOUBLE_EQ(b->truth_at_stop_ml, 86.0);
  EXPECT_EQ(b->stop_reason, "target reached");
  EXPECT_DOUBLE_EQ(b->estimate_bias_ml, -18.0);
  EXPECT_DOUBLE_EQ(b->stop_rule_ml, 4.0);
  EXPECT_DOUBLE_EQ(b->in_air_ml, 12.0);
  EXPECT_DOUBLE_EQ(b->turning_upright_ml, 10.0);
  EXPECT_DOUBLE_EQ(b->dripped_after_ml, 3.0);
  EXPECT_DOUBLE_EQ(b->spilled_ml, -3.0);
  EXPECT_DOUBLE_EQ(b->Sum(), b->error_ml);
}

TEST(PourBudget, ReadsControlColumnsByNameAndDropsAHalfWrittenLastRow) {
  TempDir tmp;
  const fs::path seq = Pour(tmp / "pour");
  // The columns in another order, one more the reader does not know, no stop_reason, and the
  // engine killed mid-row at the end.
  WriteText(seq / "control.csv",
            "estimate_ml,phase,extra,time_s,target_ml,frame\n"
            "0,pre-tilt,x,0,100,0\n"
            "60,pouring,x,0.0333,100,1\n"
            "104,returning,x,0.0667,100,2\n"
            "104,done,x,0.1,100,3\n"
            "104,done,x,0.1");
  const auto b = ComputePourBudget(seq);
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->estimate_bias_ml, -18.0);
  EXPECT_DOUBLE_EQ(b->turning_upright_ml, 10.0);
  EXPECT_EQ(b->stop_reason, "");
  EXPECT_DOUBLE_EQ(b->Sum(), b->error_ml);
}

TEST(PourBudget, NeverCameUprightMeansTheLastControlPeriod) {
  TempDir tmp;
  const fs::path seq = Pour(tmp / "pour");
  WriteText(seq / "control.csv",
            "frame,time_s,phase,target_ml,estimate_ml\n"
            "0,0,pre-tilt,100,0\n"
            "2,0.0667,returning,100,104\n"
            "-1,0.5,returning,100,104\n");  // frames stopped: no frame in this period
  const auto b = ComputePourBudget(seq);
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->upright_time_s, 0.5);
  // Upright is then the recording's last frame: S(upright) = S(end), nothing dripped after.
  EXPECT_DOUBLE_EQ(b->turning_upright_ml, 200.0 - 187.0);
  EXPECT_DOUBLE_EQ(b->dripped_after_ml, 0.0);
  EXPECT_DOUBLE_EQ(b->Sum(), b->error_ml);
}

TEST(PourBudget, NoTruthOrNoStopIsNoBudget) {
  TempDir tmp;
  const fs::path real = testing::WriteTinySequence(tmp / "real", {});  // no truth columns
  WriteText(real / "control.csv", kControl);
  EXPECT_FALSE(ComputePourBudget(real).has_value());
  const fs::path seq = Pour(tmp / "pour");
  WriteText(seq / "control.csv",
            "frame,time_s,phase,target_ml,estimate_ml\n0,0,pre-tilt,100,0\n1,0.03,pouring,100,9\n");
  EXPECT_FALSE(ComputePourBudget(seq).has_value()) << "a pour that never stopped";
}

TEST(PourBudget, RefusesAMalformedControlFileNamingTheFileLineAndField) {
  TempDir tmp;
  const fs::path seq = Pour(tmp / "pour");
  const auto refused = [&](const std::string& control, const char* why) {
    WriteText(seq / "control.csv", control);
    EXPECT_THROW_WITH(ComputePourBudget(seq), InputError, "control.csv", why);
  };
  refused("frame,time_s,target_ml,estimate_ml\n2,0,100,104\n", "no column 'phase'");
  refused("frame,time_s,phase,target_ml,estimate_ml\n2,0,returning,100,lots\n3,0,done,1,1\n",
          "line 2, estimate_ml 'lots': expected a number");
  refused("frame,time_s,phase,target_ml,estimate_ml\n2.5,0,returning,100,104\n3,0,done,1,1\n",
          "frame '2.5': expected a frame index");
  refused("frame,time_s,phase,target_ml,estimate_ml\n9,0,returning,100,104\n",
          "frame 9 is not in frames.csv (6 frames)");
  refused("frame,time_s,phase,target_ml,estimate_ml\n2,0,returning\n3,0,done,1,1\n",
          "line 2: 3 cells; expected 5");
  refused("", "empty");
  fs::remove(seq / "control.csv");
  EXPECT_THROW_WITH(ComputePourBudget(seq), InputError, "control.csv", "cannot read");
}

TEST(PourBudget, PartsAreNamedInOrderAndInTheJson) {
  int count = 0;
  const BudgetPart* parts = BudgetParts(&count);
  ASSERT_EQ(count, 6);
  PourBudget b;
  b.estimate_bias_ml = 1;
  b.stop_rule_ml = 2;
  b.in_air_ml = 3;
  b.turning_upright_ml = 4;
  b.dripped_after_ml = 5;
  b.spilled_ml = 6;
  b.error_ml = 21;
  const char* keys[] = {"estimate_bias_ml",   "stop_rule_ml",     "in_air_ml",
                        "turning_upright_ml", "dripped_after_ml", "spilled_ml"};
  const nlohmann::json j = b.ToJson();
  for (int i = 0; i < count; ++i) {
    EXPECT_STREQ(parts[i].key, keys[i]);
    EXPECT_EQ(b.*parts[i].value, i + 1.0) << parts[i].key;
    EXPECT_EQ(j[parts[i].key], i + 1.0) << parts[i].key;
    EXPECT_NE(std::string(parts[i].label), "");
  }
  EXPECT_EQ(b.Sum(), 21.0);
  for (const char* key : {"target_ml", "final_ml", "error_ml", "stop_time_s", "upright_time_s",
                          "estimate_at_stop_ml", "truth_at_stop_ml", "stop_reason"})
    EXPECT_TRUE(j.contains(key)) << key;
}

}  // namespace
}  // namespace decant::eval
