// decant-cli calibrate, locate and label, as a user runs them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "support/cli_runner.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

TEST(PerceptionCli, CalibrateOnSimulatedPairs) {
  testing::TempDir dir;
  ASSERT_EQ(RunCli("sim calibration --views 6 --seed 2 --out " + (dir / "cal").string()).status, 0);
  const auto r = RunCli("calibrate --pairs " + (dir / "cal").string() + " --out " +
                        (dir / "cal.yaml").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"], "affine");
  EXPECT_GE(j["views_used"].get<int>(), 3);
  EXPECT_EQ(j["views_used"].get<int>() + j["views_rejected"].get<int>(), 6);
  EXPECT_LE(j["rms_px"].get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(dir / "cal.yaml"));
  EXPECT_EQ(RunCli("calibrate --pairs /nonexistent --out " + (dir / "x.yaml").string()).status, 3);
  EXPECT_EQ(RunCli("calibrate --out " + (dir / "x.yaml").string()).status, 2);
}

TEST(PerceptionCli, IntrinsicsOnOpenCVsSample) {
  testing::TempDir dir;
  const auto r = RunCli("calibrate intrinsics --images " +
                        (testing::TestDataDir() / "opencv_stereo_left").string() +
                        " --board 9x6 --square-m 0.025 --fix-aspect --out " +
                        (dir / "left.yaml").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"views_used", "rms_px", "fx", "fy", "cx", "cy"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(j["fx"].get<double>(), 535.916, 5.36);
  EXPECT_NEAR(j["rms_px"].get<double>(), 0.3926, 0.1);
}

TEST(PerceptionCli, DetectReportsRealThermalFrames) {
  const auto r =
      RunCli("calibrate detect --images " +
             (testing::TestDataDir() / "thermal_checkerboard").string() + " --board 6x5 --json");
  ASSERT_EQ(r.status, 0);
  EXPECT_GE(nlohmann::json::parse(r.out)["found"].get<int>(), 10);
}

TEST(PerceptionCli, LocateAndLabelASimulatedPour) {
  testing::TempDir dir;
  const auto seq = (dir / "pour").string();
  ASSERT_EQ(RunCli("sim record --container small_bowl --initial-ml 400 --target-ml 250 --seconds 8 "
                   "--seed 3 --out " +
                   seq)
                .status,
            0);
  const auto loc = RunCli("locate " + seq + " --json");
  ASSERT_EQ(loc.status, 0) << loc.out;
  const auto l = nlohmann::json::parse(loc.out);
  for (const char* key :
       {"position_m", "yaw_rad", "fit_rmse_m", "position_error_m", "yaw_error_rad"}) {
    EXPECT_TRUE(l.contains(key)) << key;
  }
  EXPECT_LE(l["position_error_m"].get<double>(), 0.005);
  EXPECT_GE(l["inner_region_iou"].get<double>(), 0.9);
  EXPECT_TRUE(l["yaw_error_rad"].is_null());  // a bowl's yaw does not matter
  const auto lab = RunCli("label " + seq + " --json");
  ASSERT_EQ(lab.status, 0) << lab.out;
  const auto j = nlohmann::json::parse(lab.out);
  EXPECT_EQ(j["frames"].get<int>(), 240);
  EXPECT_GT(j["frames_with_liquid"].get<int>(), 50);
  EXPECT_GE(j["mean_iou"].get<double>(), 0.8);
  EXPECT_TRUE(fs::exists(dir / "pour" / "labels" / "000100.png"));
  EXPECT_TRUE(fs::exists(dir / "pour" / "labels" / "labels.json"));
  // The originals are untouched: the sequence still checks.
  EXPECT_EQ(RunCli("dataset check " + seq).status, 0);
}

// OpenCV's imgcodecs (with GDAL, GDCM and ~110 more libraries) lives in a plugin that only an
// image other than a plain PNG loads: recording, labelling and estimating a pour load neither it
// nor the plugin (the dynamic loader's own account, LD_DEBUG=files, says which libraries a
// process opened); a calibration on a JPEG view (one real thermal frame: the detector's work on
// all thirteen is DetectReportsRealThermalFrames') loads both. A plugin that is not there is an
// error naming the file, and only for what needs it.
TEST(ImagePlugin, OnlyAnImageOtherThanAPlainPngLoadsOpenCvsImgcodecs) {
  testing::TempDir dir;
  const std::string seq = (dir / "seq").string();
  fs::create_directories(dir / "views");
  fs::copy_file(testing::TestDataDir() / "thermal_checkerboard" / "Img05.jpg",
                dir / "views" / "Img05.jpg");
  const std::string views =
      "calibrate detect --images " + (dir / "views").string() + " --board 6x5 --json";
  {
    const testing::ScopedEnv debug("LD_DEBUG", "files");
    for (const std::string& command :
         {"sim record --container tan_mug --initial-ml 350 --target-ml 150 --seconds 1 --seed 3 "
          "--out " +
              seq + " --json",
          "label " + seq + " --json", "estimate " + seq + " --method model-based-thermal --json"}) {
      SCOPED_TRACE(command);
      const auto r = RunCli(command + " 2>&1 | cat");
      EXPECT_THAT(r.out, ::testing::HasSubstr("\"frames\""));
      EXPECT_THAT(r.out, ::testing::HasSubstr("libopencv_core"));  // the account is there
      EXPECT_THAT(r.out, ::testing::Not(::testing::HasSubstr("libopencv_imgcodecs")));
      EXPECT_THAT(r.out, ::testing::Not(::testing::HasSubstr("libdecant_imgcodecs")));
    }
    const auto jpeg = RunCli(views + " 2>&1 | cat");
    EXPECT_THAT(jpeg.out, ::testing::HasSubstr("\"found\":1"));
    EXPECT_THAT(jpeg.out, ::testing::HasSubstr("libdecant_imgcodecs.so"));
    EXPECT_THAT(jpeg.out, ::testing::HasSubstr("libopencv_imgcodecs"));
  }
  const testing::ScopedEnv missing("DECANT_IMGCODECS_PLUGIN", (dir / "no-such-plugin.so").c_str());
  EXPECT_THAT(RunCli(views + " 2>&1 | cat").out,
              ::testing::HasSubstr("no-such-plugin.so' is not there"));
  EXPECT_EQ(RunCli(views).status, 3);
  EXPECT_EQ(RunCli("label " + seq + " --json").status, 0) << "a PNG needs no plugin";
}

// The locator's PCL code lives in a plugin that only a command that locates a container loads:
// recording a pour, and estimating one whose container the labeller located (read back from its
// cache), load neither it nor PCL (the dynamic loader's account, LD_DEBUG=files); locating loads
// both. A plugin that is not there is an error naming the file, and only for what locates.
TEST(LocatorPlugin, OnlyACommandThatLocatesLoadsPcl) {
  testing::TempDir dir;
  const std::string seq = (dir / "seq").string();
  const std::string record =
      "sim record --container tan_mug --initial-ml 350 --target-ml 150 --seconds 1 --seed 3 "
      "--out " +
      seq + " --json";
  ASSERT_EQ(RunCli(record).status, 0);
  ASSERT_EQ(RunCli("label " + seq + " --json").status, 0);  // locates, and caches where
  {
    const testing::ScopedEnv debug("LD_DEBUG", "files");
    for (const std::string& command :
         {"estimate " + seq + " --method model-based-thermal --json", "dataset check " + seq}) {
      SCOPED_TRACE(command);
      const auto r = RunCli(command + " 2>&1 | cat");
      EXPECT_THAT(r.out, ::testing::HasSubstr("libopencv_core"));  // the account is there
      EXPECT_THAT(r.out, ::testing::Not(::testing::HasSubstr("libpcl_")));
      EXPECT_THAT(r.out, ::testing::Not(::testing::HasSubstr("libdecant_locator_pcl")));
    }
    const auto located = RunCli("locate " + seq + " --json 2>&1 | cat");
    EXPECT_THAT(located.out, ::testing::HasSubstr("\"fit_rmse_m\""));
    EXPECT_THAT(located.out, ::testing::HasSubstr("libdecant_locator_pcl.so"));
    EXPECT_THAT(located.out, ::testing::HasSubstr("libpcl_segmentation"));
  }
  const testing::ScopedEnv missing("DECANT_LOCATOR_PLUGIN", (dir / "no-such-plugin.so").c_str());
  EXPECT_THAT(RunCli("locate " + seq + " --json 2>&1 | cat").out,
              ::testing::HasSubstr("no-such-plugin.so' is not there"));
  EXPECT_EQ(RunCli("locate " + seq + " --json").status, 3);
  EXPECT_EQ(RunCli("estimate " + seq + " --method model-based-thermal --json").status, 0)
      << "a located container read back needs no plugin";
  // A plugin that is another library is refused by name too.
  const testing::ScopedEnv other("DECANT_LOCATOR_PLUGIN", OTHER_LIBRARY_PATH);
  EXPECT_THAT(RunCli("locate " + seq + " --json 2>&1 | cat").out,
              ::testing::HasSubstr("has no decant_locator_plugin"));
  EXPECT_EQ(RunCli("locate " + seq + " --json").status, 3);
}

}  // namespace
}  // namespace decant
