#include "decant/calibration/board.h"

#include <algorithm>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "decant/calibration/intrinsics.h"
#include "support/test_support.h"

namespace decant::calibration {
namespace {

TEST(Board, ParsesColsByRows) {
  const BoardSpec b = ParseBoard("9x6", 0.025);
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  EXPECT_EQ(b.ObjectPoints().size(), 54u);
  EXPECT_FLOAT_EQ(b.ObjectPoints()[10].x, 0.025f);
  EXPECT_FLOAT_EQ(b.ObjectPoints()[10].y, 0.025f);
  EXPECT_THROW_WITH(ParseBoard("9by6", 0.025), InputError, "'9by6'", "COLSxROWS");
  EXPECT_THROW_WITH(ParseBoard("9x6x2", 0.025), InputError, "COLSxROWS");
  EXPECT_THROW_WITH(ParseBoard("1x6", 0.025), InputError, "3..50");
  // OpenCV's corner finder asserts on a board with two corners a side (it aborted the GUI).
  EXPECT_THROW_WITH(ParseBoard("2x2", 0.025), InputError, "3..50");
  EXPECT_THROW_WITH(ParseBoard("9x6", -1.0), InputError, "square");
}

TEST(Board, BadImagesAreRefusedNotCrashed) {
  const BoardSpec b = ParseBoard("9x6", 0.025);
  EXPECT_THROW_WITH(FindBoard(cv::Mat(), b), InputError, "empty");
  EXPECT_THROW_WITH(FindBoard(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0)), b), InputError,
                    "8- or 16-bit");
  const BoardDetection none = FindBoard(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), b);
  EXPECT_FALSE(none.found);
  EXPECT_NE(none.reason.find("9x6"), std::string::npos);
}

TEST(Board, FindsTheBoardInRealThermalFrames) {
  // Real heated-board frames: blurred, noisy background; the issue asks for 10 of 12.
  int found = 0, total = 0;
  for (const auto& img : LoadImages(testing::TestDataDir() / "thermal_checkerboard")) {
    ++total;
    found += FindBoard(img.image, ParseBoard("6x5", 0.1)).found ? 1 : 0;
  }
  EXPECT_EQ(total, 12);
  EXPECT_GE(found, 10);
}

TEST(Intrinsics, ReproducesOpenCVsOwnCalibrationOfItsSample) {
  IntrinsicsOptions o;
  o.board = ParseBoard("9x6", 0.025);
  o.fix_aspect = true;
  const IntrinsicsResult r =
      CalibrateIntrinsics(LoadImages(testing::TestDataDir() / "opencv_stereo_left"), o);
  EXPECT_EQ(r.used.size(), 13u);
  // left_intrinsics.yml: fx = fy = 535.916, average reprojection error 0.3926 px.
  EXPECT_NEAR(r.K(0, 0), 535.916, 0.01 * 535.916);
  EXPECT_DOUBLE_EQ(r.K(0, 0), r.K(1, 1));
  EXPECT_NEAR(r.rms_px, 0.3926, 0.1);
  EXPECT_NEAR(r.K(0, 2), 342.28, 5.0);
  EXPECT_NEAR(r.K(1, 2), 235.57, 5.0);

  testing::TempDir dir;
  WriteCameraInfoYaml(dir / "left.yaml", "left", r);
  // ROS's camera_info layout (camera_calibration_parsers), key by key.
  std::ifstream in(dir / "left.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key :
       {"image_width: 640", "image_height: 480", "camera_name: left",
        "camera_matrix:", "distortion_model: plumb_bob", "distortion_coefficients:",
        "rectification_matrix:", "projection_matrix:", "  rows: 3", "  cols: 4"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  char fx[64];
  std::snprintf(fx, sizeof fx, "data: [%.10g, 0, ", r.K(0, 0));
  EXPECT_NE(text.find(fx), std::string::npos) << text;
}

TEST(Intrinsics, AnExcludedViewIsLeftOutAndSaidSo) {
  IntrinsicsOptions o;
  o.board = ParseBoard("9x6", 0.025);
  o.fix_aspect = true;
  const auto views =
      DetectIntrinsicsViews(LoadImages(testing::TestDataDir() / "opencv_stereo_left"), o);
  const IntrinsicsResult all = SolveIntrinsics(views, {}, o);
  const std::string out = all.used.front();
  const IntrinsicsResult less = SolveIntrinsics(views, {out}, o);
  EXPECT_EQ(less.used.size(), all.used.size() - 1);
  EXPECT_EQ(less.per_view_rms_px.size(), less.used.size());
  const auto it = std::find_if(less.rejected.begin(), less.rejected.end(),
                               [&](const auto& r) { return r.first == out; });
  ASSERT_NE(it, less.rejected.end());
  EXPECT_EQ(it->second, "excluded by the user");
  EXPECT_NE(less.K(0, 0), all.K(0, 0));  // the fit really changed
}

TEST(Intrinsics, TooFewViewsSaysWhichFailed) {
  IntrinsicsOptions o;
  o.board = ParseBoard("9x6", 0.025);
  std::vector<NamedImage> blank{{"a.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(200))},
                                {"b.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(30))}};
  EXPECT_THROW_WITH(CalibrateIntrinsics(blank, o), InputError, "found in 0 image(s)", "a.png",
                    "b.png");
  EXPECT_THROW_WITH(LoadImages("/nonexistent"), InputError, "not a directory");
}

}  // namespace
}  // namespace decant::calibration
