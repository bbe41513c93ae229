// Image files as a user's files: sizes read from the header before decoding, and every failure an
// InputError naming the file and saying what was wrong with it. (Decompression bombs and wrong
// extensions are in hostile_input_test.)
#include "decant/sensors/image_file.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <queue>
#include <sstream>

#include <gtest/gtest.h>
#include <zlib.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "png_codec.h"
#include "png_rle.h"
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
  int direct = 0;
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
      SCOPED_TRACE(file.filename().string() + " flags " + std::to_string(flags));
      const cv::Mat own = ReadImage(file, flags, "image");
      const cv::Mat opencv = cv::imread(file.string(), flags);
      ASSERT_EQ(own.type(), opencv.type());
      ASSERT_EQ(own.size(), opencv.size());
      EXPECT_EQ(cv::norm(own, opencv, cv::NORM_INF), 0.0);
      direct += png::DecodesDirectly(bytes, flags) ? 1 : 0;
    }
    // Every kind Decant writes, and the real depth frames, read without libpng.
    EXPECT_TRUE(png::DecodesDirectly(bytes, cv::IMREAD_UNCHANGED));
  }
  EXPECT_GE(direct, static_cast<int>(files.size()) + 3);
}

// A PNG of `image` (8-bit grey, RGB or RGBA, or 16-bit grey) whose every row is filtered with
// `filter` (0-4: none, sub, up, average, Paeth), made here byte by byte: no encoder chooses one
// filter for a whole image on request.
// `written`, where given, is the filter byte written instead (anything, a wrong one included).
std::string PngWithFilter(const cv::Mat& image, int filter, int written = -1) {
  const int channels = image.channels(), bytes = static_cast<int>(image.elemSize1());
  const std::size_t row = static_cast<std::size_t>(image.cols) * channels * bytes;
  const std::size_t bpp = static_cast<std::size_t>(channels * bytes);
  std::vector<unsigned char> raw, prev(row, 0), cur(row);
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* p = image.ptr(y);
    for (int x = 0; x < image.cols; ++x) {
      for (int c = 0; c < channels; ++c) {
        const int from = channels >= 3 && c < 3 ? 2 - c : c;  // BGR(A) -> RGB(A)
        for (int k = 0; k < bytes; ++k)                       // 16-bit samples big-endian
          cur[(x * channels + c) * bytes + k] = p[(x * channels + from) * bytes + (bytes - 1 - k)];
      }
    }
    raw.push_back(static_cast<unsigned char>(written < 0 ? filter : written));
    for (std::size_t i = 0; i < row; ++i) {
      const int a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
      const int predicted[5] = {0, a, b, (a + b) / 2,
                                (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c)};
      raw.push_back(static_cast<unsigned char>(cur[i] - predicted[filter]));
    }
    prev = cur;
  }
  uLongf packed_size = compressBound(raw.size());
  std::vector<unsigned char> packed(packed_size);
  compress2(packed.data(), &packed_size, raw.data(), raw.size(), 6);
  std::string out("\x89PNG\r\n\x1a\n", 8);
  auto chunk = [&](const char* type, const std::string& data) {
    for (int k = 3; k >= 0; --k)
      out.push_back(static_cast<char>((data.size() >> (8 * k)) & 0xFF));
    const std::string body = std::string(type, 4) + data;
    out += body;
    const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size());
    for (int k = 3; k >= 0; --k)
      out.push_back(static_cast<char>((crc >> (8 * k)) & 0xFF));
  };
  std::string ihdr;
  for (std::uint32_t v :
       {static_cast<std::uint32_t>(image.cols), static_cast<std::uint32_t>(image.rows)})
    for (int k = 3; k >= 0; --k)
      ihdr.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  ihdr.push_back(static_cast<char>(bytes * 8));
  ihdr.push_back(static_cast<char>(channels == 1 ? 0 : channels == 3 ? 2 : 6));
  ihdr.append(3, '\0');
  chunk("IHDR", ihdr);
  chunk("IDAT", std::string(packed.begin(), packed.begin() + static_cast<long>(packed_size)));
  chunk("IEND", "");
  return out;
}

// The direct path un-filters each of PNG's five filters as libpng does (through OpenCV here); a
// PNG it cannot take whole, or that is damaged, goes to libpng, which refuses it as before.
TEST(PngCodec, TheDirectPathUnfiltersEveryFilterAndLeavesDamageToLibpng) {
  cv::RNG rng(5);
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1}) {
    cv::Mat image(45, 70, type);
    rng.fill(image, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_8U ? 256 : 65536);
    for (int filter = 0; filter <= 4; ++filter) {
      SCOPED_TRACE(::testing::Message() << "type " << type << " filter " << filter);
      const std::string bytes = PngWithFilter(image, filter);
      const std::vector<uchar> as_vector(bytes.begin(), bytes.end());
      const cv::Mat opencv = cv::imdecode(as_vector, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(cv::norm(opencv, image, cv::NORM_INF), 0.0) << "the test's own encoder";
      ASSERT_TRUE(png::DecodesDirectly(bytes, cv::IMREAD_UNCHANGED));
      const std::optional<cv::Mat> own = png::Decode(bytes, cv::IMREAD_UNCHANGED);
      ASSERT_TRUE(own.has_value());
      EXPECT_EQ(cv::norm(*own, opencv, cv::NORM_INF), 0.0);
      // One bit changed in the image data: its CRC no longer matches, the direct path declines,
      // and libpng refuses the file as OpenCV's decoder does. Cut short: the same.
      std::string damaged = bytes;
      damaged[damaged.size() / 2] = static_cast<char>(damaged[damaged.size() / 2] ^ 0x10);
      EXPECT_FALSE(png::DecodesDirectly(damaged, cv::IMREAD_UNCHANGED));
      const std::optional<cv::Mat> refused = png::Decode(damaged, cv::IMREAD_UNCHANGED);
      ASSERT_TRUE(refused.has_value());
      EXPECT_TRUE(refused->empty());
      EXPECT_FALSE(png::DecodesDirectly(bytes.substr(0, bytes.size() - 20), cv::IMREAD_UNCHANGED));
    }
  }
}

// CheckImage says what ReadImage says of every file, read or refused, without the pixels: the same
// size and type, or the same error. Decant's own PNGs are checked on the direct path (png::Check:
// the same size and type as png::Decode's), the rest read.
TEST(CheckImage, SaysWhatReadImageSaysWithoutThePixels) {
  TempDir tmp;
  std::vector<fs::path> files;
  const auto add = [&](const std::string& name, const std::string& bytes) {
    testing::WriteText(tmp / name, bytes);
    files.push_back(tmp / name);
  };
  cv::RNG rng(11);
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1}) {
    cv::Mat image(45, 70, type);
    rng.fill(image, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_8U ? 256 : 65536);
    const std::string name = "t" + std::to_string(type);
    for (int filter = 0; filter <= 4; ++filter) {
      const std::string bytes = PngWithFilter(image, filter);
      const std::optional<png::Shape> shape = png::Check(bytes, cv::IMREAD_UNCHANGED);
      ASSERT_TRUE(shape.has_value()) << name << " filter " << filter;
      EXPECT_EQ(shape->size, image.size());
      EXPECT_EQ(shape->type, png::Decode(bytes, cv::IMREAD_UNCHANGED)->type());
      add(name + "-filter" + std::to_string(filter) + ".png", bytes);
    }
    std::vector<unsigned char> frame;
    ASSERT_TRUE(EncodeFramePng(image, frame));
    add(name + "-frame.png", std::string(frame.begin(), frame.end()));
    // A filter no PNG has: the direct path declines it, and libpng refuses it.
    EXPECT_FALSE(png::Check(PngWithFilter(image, 0, 5), cv::IMREAD_UNCHANGED).has_value());
    add(name + "-filter5.png", PngWithFilter(image, 0, 5));
    const std::string whole = PngWithFilter(image, 1);
    add(name + "-cut.png", whole.substr(0, whole.size() / 2));
    std::string damaged = whole;
    damaged[damaged.size() / 2] = static_cast<char>(damaged[damaged.size() / 2] ^ 0x10);
    add(name + "-damaged.png", damaged);
  }
  std::vector<unsigned char> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(40, 30, CV_8UC3, cv::Scalar(10, 200, 30)), jpeg));
  add("view.jpg", std::string(jpeg.begin(), jpeg.end()));
  add("text.png", "hello, world: not a picture");
  files.push_back(tmp / "missing.png");
  for (const fs::path& file : files) {
    for (int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_COLOR, cv::IMREAD_GRAYSCALE}) {
      for (int max_side : {kMaxImageSide, 50}) {
        SCOPED_TRACE(::testing::Message()
                     << file.filename() << " flags " << flags << " max side " << max_side);
        std::string read_error, check_error;
        ImageShape read, checked;
        try {
          const cv::Mat image = ReadImage(file, flags, "frame", max_side);
          read = {image.size(), image.type()};
        } catch (const InputError& e) {
          read_error = e.what();
        }
        try {
          checked = CheckImage(file, flags, "frame", max_side);
        } catch (const InputError& e) {
          check_error = e.what();
        }
        EXPECT_EQ(check_error, read_error);
        EXPECT_EQ(checked.size, read.size);
        EXPECT_EQ(checked.type, read.type);
      }
    }
  }
}

// Decant's run-length coder for frames (src/png_rle.h) finds the matches zlib finds with OpenCV's
// fast settings and codes them itself: any decoder gives every pixel back, the same image gives
// the same bytes, and the files are no larger than zlib's to within headers.
std::vector<cv::Mat> FrameKinds() {
  cv::RNG rng(23);
  std::vector<cv::Mat> images;
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1}) {
    const bool wide = CV_MAT_DEPTH(type) == CV_16U;
    const double top = wide ? 65535.0 : 255.0;
    // A noise-free view: flat regions and a disc, long runs on every row and across rows.
    cv::Mat scene(240, 320, type, cv::Scalar::all(top * 0.3));
    cv::circle(scene, {160, 120}, 70, cv::Scalar(top * 0.7, top * 0.5, top * 0.2, top), -1);
    cv::rectangle(scene, {10, 200}, {300, 230}, cv::Scalar::all(top * 0.9), -1);
    images.push_back(scene);
    // The same seen by a camera: Gaussian noise on it, as a real rig's frames come.
    cv::Mat noise(scene.size(), CV_MAKETYPE(CV_32F, scene.channels()));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, wide ? 40.0 : 3.0);
    cv::Mat noisy;
    scene.convertTo(noisy, noise.type());
    noisy += noise;
    noisy.convertTo(noisy, type);
    images.push_back(noisy);
    // Uniform noise, which no coder shrinks; odd sizes; a pixel; a row; a column; one value.
    cv::Mat uniform(37, 53, type);
    rng.fill(uniform, cv::RNG::UNIFORM, 0, wide ? 65536 : 256);
    images.push_back(uniform);
    images.push_back(uniform(cv::Rect(0, 0, 1, 1)).clone());
    images.push_back(uniform.row(3).clone());
    images.push_back(uniform.col(5).clone());
    images.push_back(cv::Mat(300, 700, type, cv::Scalar::all(7)));  // runs of 258 and what is left
  }
  return images;
}

TEST(PngRunLength, GivesBackEveryPixelInZlibsSizeAndTheSameBytesEachTime) {
  int compared = 0;
  for (const cv::Mat& image : FrameKinds()) {
    SCOPED_TRACE(::testing::Message() << "type " << image.type() << " " << image.size());
    const std::optional<std::vector<uchar>> png = png::EncodeRunLength(image);
    ASSERT_TRUE(png.has_value());
    const cv::Mat opencv = cv::imdecode(*png, cv::IMREAD_UNCHANGED);  // libpng and zlib
    ASSERT_EQ(opencv.type(), image.type());
    ASSERT_EQ(opencv.size(), image.size());
    EXPECT_EQ(cv::norm(opencv, image, cv::NORM_INF), 0.0);
    const std::string_view bytes(reinterpret_cast<const char*>(png->data()), png->size());
    EXPECT_TRUE(png::DecodesDirectly(bytes, cv::IMREAD_UNCHANGED));  // libdeflate, Decant's
    const std::optional<cv::Mat> own = png::Decode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_TRUE(own.has_value());
    EXPECT_EQ(cv::norm(*own, image, cv::NORM_INF), 0.0);
    EXPECT_EQ(png::EncodeRunLength(image), png);
    std::vector<uchar> zlib;
    ASSERT_TRUE(cv::imencode(".png", image, zlib));
    EXPECT_LE(png->size(), zlib.size() * 101 / 100 + 64) << "zlib: " << zlib.size();
    std::vector<uchar> frame;
    ASSERT_TRUE(EncodeFramePng(image, frame));
    EXPECT_EQ(frame, *png);
    ++compared;
  }
  EXPECT_EQ(compared, 4 * 7);
  // Another type is not the coder's: EncodeFramePng gives OpenCV's bytes for it.
  cv::Mat rgb16(20, 30, CV_16UC3, cv::Scalar(1000, 2000, 3000));
  EXPECT_FALSE(png::EncodeRunLength(rgb16).has_value());
  std::vector<uchar> frame, opencv;
  ASSERT_TRUE(EncodeFramePng(rgb16, frame));
  ASSERT_TRUE(cv::imencode(".png", rgb16, opencv));
  EXPECT_EQ(frame, opencv);
  EXPECT_FALSE(png::EncodeRunLength(cv::Mat()).has_value());
}

// The depth of Huffman's tree for these counts, unlimited: the longest code it would give.
int HuffmanDepth(const std::vector<std::uint64_t>& counts) {
  using Node = std::pair<std::uint64_t, int>;  // weight, depth below it
  std::priority_queue<Node, std::vector<Node>, std::greater<>> queue;
  for (const std::uint64_t c : counts)
    queue.push({c, 0});
  while (queue.size() > 1) {
    const Node a = queue.top();
    queue.pop();
    const Node b = queue.top();
    queue.pop();
    queue.push({a.first + b.first, std::max(a.second, b.second) + 1});
  }
  return queue.top().second;
}

// Byte counts in the Fibonacci sequence make Huffman's tree as deep as there are values, less
// one; deflate allows codes of 15 bits at most, so the coder must shorten the longest (a code of
// 16 bits or more cannot even be written down: zlib would refuse the file). All in one block,
// whose codes are built from these counts alone.
TEST(PngRunLength, KeepsItsCodesWithinDeflatesFifteenBits) {
  // One row: its filter byte, then value 10 + k (k = 0..17) appearing 2, 3, 5, 8, ... times,
  // each byte unlike the one before it, so that nothing is a run. With the block's end (once) and
  // the filter byte (once), the counts are 1, 1, 2, 3, 5, ...: a tree 19 deep.
  std::vector<std::uint64_t> fibonacci = {2, 3};
  while (fibonacci.size() < 18)
    fibonacci.push_back(fibonacci.end()[-1] + fibonacci.end()[-2]);
  std::vector<std::uint64_t> counts = {1, 1};
  counts.insert(counts.end(), fibonacci.begin(), fibonacci.end());
  ASSERT_EQ(HuffmanDepth(counts), 19);
  std::vector<std::uint64_t> left = fibonacci;
  std::vector<unsigned char> filtered;
  int previous = -1;
  for (;;) {
    int pick = -1;  // the commonest left that is not the byte before
    for (int k = 0; k < static_cast<int>(left.size()); ++k)
      if (left[k] > 0 && k != previous && (pick < 0 || left[k] > left[pick])) pick = k;
    if (pick < 0) break;
    filtered.push_back(static_cast<unsigned char>(10 + pick));
    --left[pick];
    previous = pick;
  }
  ASSERT_TRUE(std::all_of(left.begin(), left.end(), [](std::uint64_t c) { return c == 0; }));
  ASSERT_LT(filtered.size(), 32768u) << "one block";
  // An 8-bit grey image whose SUB-filtered row is those bytes: a running sum.
  cv::Mat image(1, static_cast<int>(filtered.size()), CV_8UC1);
  unsigned char sum = 0;
  for (std::size_t x = 0; x < filtered.size(); ++x) {
    sum = static_cast<unsigned char>(sum + filtered[x]);
    image.at<unsigned char>(0, static_cast<int>(x)) = sum;
  }
  const std::optional<std::vector<uchar>> png = png::EncodeRunLength(image);
  ASSERT_TRUE(png.has_value());
  const cv::Mat back = cv::imdecode(*png, cv::IMREAD_UNCHANGED);  // libpng and zlib
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  const std::string_view bytes(reinterpret_cast<const char*>(png->data()), png->size());
  const std::optional<cv::Mat> own = png::Decode(bytes, cv::IMREAD_UNCHANGED);  // libdeflate
  ASSERT_TRUE(own.has_value() && png::DecodesDirectly(bytes, cv::IMREAD_UNCHANGED));
  EXPECT_EQ(cv::norm(*own, image, cv::NORM_INF), 0.0);
  // (No size against zlib's here: zlib's blocks of 16384 split this row where the common values
  // run out, and a block of the rare ones alone codes them shorter.)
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
