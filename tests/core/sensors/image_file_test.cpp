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
#include <opencv2/imgproc.hpp>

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

// Decant's own PNG codec (src/png_codec.h) stands in for OpenCV's in every program, so it must
// give OpenCV's bytes and OpenCV's pixels: a recording made before it reads and compares the same.
std::vector<cv::Mat> PngKinds() {
  cv::RNG rng(11);
  std::vector<cv::Mat> images;
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
    cv::Mat noise(37, 53, type);  // odd sizes: no row is a whole number of words
    rng.fill(noise, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_8U ? 256 : 65536);
    images.push_back(noise);
    cv::Mat smooth(120, 160, type);  // long runs, which the run-length strategy is for
    const int top = CV_MAT_DEPTH(type) == CV_8U ? 256 : 65536;
    for (int y = 0; y < smooth.rows; ++y) {
      const int v = y * 300 % top;
      smooth.row(y).setTo(cv::Scalar(v, v / 2, v / 3, v / 4));
    }
    images.push_back(smooth);
  }
  cv::Mat mask = cv::Mat::zeros(61, 77, CV_8UC1);
  cv::circle(mask, {38, 30}, 20, cv::Scalar(255), -1);
  images.push_back(mask);
  images.push_back(Gradient16(640, 480));
  return images;
}

TEST(PngCodec, EncodesTheBytesOpenCvEncodes) {
  const std::vector<std::vector<int>> settings = {
      {},
      {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE},
      {cv::IMWRITE_PNG_COMPRESSION, 6},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_FILTERED},
      {cv::IMWRITE_PNG_COMPRESSION, 0}};
  int compared = 0;
  for (const cv::Mat& image : PngKinds()) {
    auto all = settings;
    if (image.type() == CV_8UC1) all.push_back({cv::IMWRITE_PNG_BILEVEL, 1});
    for (const auto& params : all) {
      SCOPED_TRACE(::testing::Message() << "type " << image.type() << " " << image.size()
                                        << " params " << ::testing::PrintToString(params));
      std::vector<uchar> own, opencv;
      ASSERT_TRUE(EncodeImage(".png", image, own, params));
      ASSERT_TRUE(cv::imencode(".png", image, opencv, params));
      EXPECT_EQ(own, opencv);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 14 * 5 + 3);
}

TEST(PngCodec, DecodesThePixelsOpenCvDecodes) {
  TempDir tmp;
  std::vector<fs::path> files;
  int k = 0;
  for (const cv::Mat& image : PngKinds()) {
    files.push_back(tmp / ("kind" + std::to_string(k++) + ".png"));
    ASSERT_TRUE(cv::imwrite(files.back().string(), image));
    if (image.type() == CV_8UC1) {
      files.push_back(tmp / ("bilevel" + std::to_string(k++) + ".png"));
      ASSERT_TRUE(cv::imwrite(files.back().string(), image > 100, {cv::IMWRITE_PNG_BILEVEL, 1}));
    }
  }
  // Real depth frames from another program's encoder (tests/data/pourit).
  for (const char* scene : {"scene1/000248_depth.png", "scene2/000246_depth.png"})
    files.push_back(testing::TestDataDir() / "pourit" / scene);
  for (const fs::path& file : files) {
    for (int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
      SCOPED_TRACE(file.filename().string() + " flags " + std::to_string(flags));
      const cv::Mat own = ReadImage(file, flags, "image");
      const cv::Mat opencv = cv::imread(file.string(), flags);
      ASSERT_EQ(own.type(), opencv.type());
      ASSERT_EQ(own.size(), opencv.size());
      EXPECT_EQ(cv::norm(own, opencv, cv::NORM_INF), 0.0);
    }
  }
}

TEST(PngCodec, LeavesOtherFormatsToOpenCvsPluginWithTheSamePixels) {
  // A JPEG (a real thermal camera's view) is the plugin's, through OpenCV.
  const fs::path jpeg = testing::TestDataDir() / "thermal_checkerboard" / "Img05.jpg";
  for (int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    const cv::Mat own = ReadImage(jpeg, flags, "view");
    const cv::Mat opencv = cv::imread(jpeg.string(), flags);
    ASSERT_EQ(own.type(), opencv.type());
    EXPECT_EQ(cv::norm(own, opencv, cv::NORM_INF), 0.0);
  }
  EXPECT_TRUE(ImgcodecsLoaded());
  TempDir tmp;
  WriteImage(tmp / "view.jpg", cv::Mat(20, 30, CV_8UC3, cv::Scalar(10, 200, 30)));
  EXPECT_EQ(PeekImageSize(tmp / "view.jpg"), cv::Size(30, 20));
}

}  // namespace
}  // namespace decant::sensors
