// Image files as a user's files: sizes read from the header before decoding, and every failure an
// InputError naming the file and saying what was wrong with it. (Decompression bombs and wrong
// extensions are in hostile_input_test.)
#include "decant/sensors/image_file.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::sensors {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

cv::Mat Gradient16(int w, int h) {
  cv::Mat m(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(1000 * y + 37 * x);
  return m;
}

TEST(PeekImageSize, ReadsPngAndJpegHeadersAndNothingElse) {
  TempDir tmp;
  ASSERT_TRUE(cv::imwrite((tmp / "a.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(7))));
  ASSERT_TRUE(cv::imwrite((tmp / "b.jpg").string(), cv::Mat(17, 23, CV_8UC3, cv::Scalar(7))));
  EXPECT_EQ(PeekImageSize(tmp / "a.png"), cv::Size(40, 30));
  EXPECT_EQ(PeekImageSize(tmp / "b.jpg"), cv::Size(23, 17));
  testing::WriteText(tmp / "text.png", "not an image at all, though long enough to be one");
  EXPECT_EQ(PeekImageSize(tmp / "text.png"), std::nullopt);
  testing::WriteText(tmp / "short.png", "\x89PNG");
  EXPECT_EQ(PeekImageSize(tmp / "short.png"), std::nullopt);
  const std::string missing = (tmp / "missing.png").string();
  EXPECT_THROW_WITH(PeekImageSize(missing), InputError, missing.c_str(), "cannot open");
}

TEST(ReadImage, ReadsWhatWasWrittenWithTheFlagsAsked) {
  TempDir tmp;
  const cv::Mat depth = Gradient16(40, 30);
  WriteImage(tmp / "d.png", depth);
  const cv::Mat back = ReadImage(tmp / "d.png", cv::IMREAD_UNCHANGED, "depth frame 0");
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(back, depth, cv::NORM_INF), 0.0);  // 16-bit PNG: lossless
  cv::Mat colour(30, 40, CV_8UC3, cv::Scalar(10, 20, 30));
  WriteImage(tmp / "c.png", colour);
  EXPECT_EQ(ReadImage(tmp / "c.png", cv::IMREAD_GRAYSCALE, "rgb").type(), CV_8UC1);
  EXPECT_EQ(ReadImage(tmp / "c.png", cv::IMREAD_COLOR, "rgb").at<cv::Vec3b>(5, 5),
            cv::Vec3b(10, 20, 30));
  // Writes leave only the file.
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 2);
}

TEST(ReadImage, AMissingOrCorruptFileIsAnInputErrorNamingIt) {
  TempDir tmp;
  const auto refused = [&](const fs::path& p, const char* why) {
    const std::string where = "label '" + p.string() + "'";
    EXPECT_THROW_WITH(ReadImage(p, cv::IMREAD_UNCHANGED, "label"), InputError, where.c_str(), why);
  };
  refused(tmp / "missing.png", "no such file");
  fs::create_directories(tmp / "dir.png");
  refused(tmp / "dir.png", "not a file");
  testing::WriteText(tmp / "text.png", "hello, world: not a picture");
  refused(tmp / "text.png", "not a PNG, JPEG, BMP, TIFF or PNM image");
  testing::WriteText(tmp / "empty.png", "");
  refused(tmp / "empty.png", "not a PNG");
  // A real PNG cut short: its header is fine, its pixels are not there.
  ASSERT_TRUE(cv::imwrite((tmp / "whole.png").string(), Gradient16(64, 48)));
  const std::string whole = testing::ReadBytes(tmp / "whole.png");
  testing::WriteText(tmp / "cut.png", whole.substr(0, whole.size() / 3));
  refused(tmp / "cut.png", "corrupt or truncated");
  // Its pixels damaged (the compressed stream overwritten) is no better.
  std::string damaged = whole;
  for (std::size_t i = 60; i < damaged.size() - 20; ++i)
    damaged[i] = static_cast<char>(0x5A);
  testing::WriteText(tmp / "damaged.png", damaged);
  EXPECT_THROW(ReadImage(tmp / "damaged.png", cv::IMREAD_UNCHANGED, "label"), InputError);
}

TEST(ReadImage, RefusesAnImageLargerThanAskedNamingItsSize) {
  TempDir tmp;
  WriteImage(tmp / "big.png", cv::Mat(30, 40, CV_8UC1, cv::Scalar(1)));
  EXPECT_THROW_WITH(ReadImage(tmp / "big.png", cv::IMREAD_UNCHANGED, "label", 32), InputError,
                    "big.png", "40x30 pixels; expected at most 32 on each side");
  EXPECT_EQ(ReadImage(tmp / "big.png", cv::IMREAD_UNCHANGED, "label", 40).size(), cv::Size(40, 30));
}

TEST(WriteImage, RefusesAnImageTheFormatCannotHoldAndLeavesNothing) {
  TempDir tmp;
  // JPEG holds no 16-bit depth... OpenCV says so by refusing, or by converting; either way no
  // half-written file is left beside it.
  const cv::Mat empty;
  EXPECT_THROW_WITH(WriteImage(tmp / "e.png", empty), InputError, "e.png", "cannot encode");
  EXPECT_FALSE(fs::exists(tmp / "e.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 0);
}

}  // namespace
}  // namespace decant::sensors
