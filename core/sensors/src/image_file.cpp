#include "decant/sensors/image_file.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>

#include <opencv2/imgcodecs.hpp>  // the IMREAD_ and IMWRITE_ constants only: nothing is linked

#include "decant/base/error.h"
#include "decant/base/json_file.h"
#include "decant/base/plugin.h"
#include "imgcodecs_plugin.h"
#include "png_codec.h"
#include "png_rle.h"

namespace decant::sensors {
namespace fs = std::filesystem;

namespace {

std::uint32_t BigEndian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v = (v << 8) | p[i];
  return v;
}

// A JPEG's frame header: the first SOFn marker's height and width.
std::optional<cv::Size> JpegSize(std::ifstream& in) {
  unsigned char b[8];
  while (in.read(reinterpret_cast<char*>(b), 4)) {
    if (b[0] != 0xFF) return std::nullopt;
    const int marker = b[1];
    const std::uint32_t length = BigEndian(b + 2, 2);
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (!in.read(reinterpret_cast<char*>(b), 5)) return std::nullopt;
      return cv::Size(static_cast<int>(BigEndian(b + 3, 2)), static_cast<int>(BigEndian(b + 1, 2)));
    }
    if (length < 2) return std::nullopt;
    in.seekg(length - 2, std::ios::cur);
  }
  return std::nullopt;
}

constexpr PluginSpec kPlugin{"the image codecs' plugin", "libdecant_imgcodecs.so",
                             "DECANT_IMGCODECS_PLUGIN", kImgcodecsSymbol, DECANT_IMGCODECS_ID};

std::mutex plugin_mutex;
const ImgcodecsPlugin* plugin = nullptr;  // guarded by plugin_mutex until set, then never changed

// OpenCV's imgcodecs, loaded on first use (a failed load is tried again by the next call).
const ImgcodecsPlugin& Imgcodecs() {
  std::lock_guard lock(plugin_mutex);
  if (plugin == nullptr) plugin = &LoadBuiltPlugin<ImgcodecsPlugin>(kPlugin);
  return *plugin;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

bool ImgcodecsLoaded() {
  std::lock_guard lock(plugin_mutex);
  return plugin != nullptr;
}

namespace {

// A PNG by Decant's own codec where it can; otherwise, and for the other formats, by OpenCV's.
bool Encode(const std::string& ext, const cv::Mat& image, const std::vector<int>& params,
            std::vector<unsigned char>& out, std::string& error) {
  if (Lower(ext) == ".png") {
    if (auto bytes = png::Encode(image, params)) {
      out = std::move(*bytes);
      return true;
    }
  }
  return Imgcodecs().encode(ext, image, params, out, error);
}

}  // namespace

bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>& out,
                 const std::vector<int>& params) {
  std::string error;
  return Encode(ext, image, params, out, error);
}

bool EncodeFramePng(const cv::Mat& image, std::vector<unsigned char>& out) {
  if (auto png = png::EncodeRunLength(image)) {
    out = std::move(*png);
    return true;
  }
  return EncodeImage(".png", image, out);
}

std::optional<cv::Size> PeekImageSize(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("image '" + path.string() + "': cannot open");
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  const std::streamsize got = in.gcount();
  if (got >= 24 && std::equal(png::kSignature, png::kSignature + 8, head.begin())) {
    // IHDR is the first chunk: length, "IHDR", width, height (big-endian).
    const std::uint32_t w = BigEndian(head.data() + 16, 4), h = BigEndian(head.data() + 20, 4);
    const std::uint32_t cap = 1u << 30;
    return cv::Size(static_cast<int>(std::min(w, cap)), static_cast<int>(std::min(h, cap)));
  }
  if (got >= 2 && head[0] == 0xFF && head[1] == 0xD8) {
    in.clear();
    in.seekg(2);
    return JpegSize(in);
  }
  return std::nullopt;
}

namespace {

// Only the formats Decant reads, by their whole signatures, as OpenCV's own decoders check them:
// OpenCV gives a file to the first decoder whose signature matches, and one that no wanted decoder
// claims goes on to GDAL and GDCM, which Debian builds with assertions on. GDCM aborted the
// process on a truncated DICOM file, and again on one whose PNG signature was cut after 6 bytes
// (fuzz_label_png: a check of 4 bytes passed it; OpenCV's PNG decoder, which checks 8, did not).
enum class ImageKind { kUnknown, kPng, kOther };
ImageKind KnownImageFormat(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 8> h{};
  in.read(reinterpret_cast<char*>(h.data()), h.size());
  const auto n = static_cast<std::size_t>(in.gcount());
  auto starts = [&](std::initializer_list<unsigned char> sign) {
    return n >= sign.size() && std::equal(sign.begin(), sign.end(), h.begin());
  };
  const bool png = starts({0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'});
  const bool jpeg = starts({0xFF, 0xD8, 0xFF});
  const bool bmp = starts({'B', 'M'});
  const bool tiff = starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42});
  const bool pnm = n >= 3 && h[0] == 'P' && h[1] >= '1' && h[1] <= '6' && std::isspace(h[2]);
  return png ? ImageKind::kPng
             : (jpeg || bmp || tiff || pnm ? ImageKind::kOther : ImageKind::kUnknown);
}

}  // namespace

cv::Mat ReadImage(const fs::path& path, int flags, const std::string& what, int max_side) {
  const std::string where = what + " '" + path.string() + "'";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(where + (fs::exists(path, ec) ? ": not a file" : ": no such file"));
  }
  const ImageKind kind = KnownImageFormat(path);
  if (kind == ImageKind::kUnknown)
    throw InputError(where + ": not a PNG, JPEG, BMP, TIFF or PNM image");
  const auto size = PeekImageSize(path);
  if (size && (size->width > max_side || size->height > max_side)) {
    throw InputError(where + ": " + std::to_string(size->width) + "x" +
                     std::to_string(size->height) + " pixels; expected at most " +
                     std::to_string(max_side) + " on each side");
  }
  cv::Mat image;
  std::optional<cv::Mat> decoded;
  if (kind == ImageKind::kPng) {  // the other formats are read by OpenCV, from the file
    const std::string bytes = ReadWholeFile(path).value_or(std::string());
    try {
      decoded = png::Decode(bytes, flags);
    } catch (const std::exception& e) {  // out of memory for the image, as OpenCV's would be
      throw InputError(where + ": cannot decode: " + e.what());
    }
  }
  if (decoded) {
    image = std::move(*decoded);
  } else {
    std::string error;
    if (!Imgcodecs().read(path.string(), flags, image, error))
      throw InputError(where + ": cannot decode: " + error);
  }
  if (image.empty()) throw InputError(where + ": not a readable image (corrupt or truncated)");
  if (image.cols > max_side || image.rows > max_side) {
    throw InputError(where + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " pixels; expected at most " + std::to_string(max_side) + " on each side");
  }
  return image;
}

ImageShape CheckImage(const fs::path& path, int flags, const std::string& what, int max_side) {
  std::error_code ec;
  // The header's size first, as ReadImage checks it: a bomb is refused (by ReadImage, below)
  // before anything is inflated.
  const auto within = [&](cv::Size size) {
    return size.width <= max_side && size.height <= max_side;
  };
  if (fs::is_regular_file(path, ec) && KnownImageFormat(path) == ImageKind::kPng &&
      within(PeekImageSize(path).value_or(cv::Size()))) {
    const std::string bytes = ReadWholeFile(path).value_or(std::string());
    const std::optional<png::Shape> shape = png::Check(bytes, flags);
    if (shape && within(shape->size)) return {shape->size, shape->type};
  }
  // Anything else, and every refusal with ReadImage's own words.
  const cv::Mat image = ReadImage(path, flags, what, max_side);
  return {image.size(), image.type()};
}

void WriteImage(const fs::path& path, const cv::Mat& image, const std::vector<int>& params) {
  const std::string ext = path.extension().string();
  const bool is_png = Lower(ext) == ".png";
  if (ext.empty() || (!is_png && !Imgcodecs().have_writer(path.string()))) {
    throw InputError("image '" + path.string() + "': cannot write a '" + ext +
                     "' file; expected .png (or .jpg, .bmp, .tiff)");
  }
  std::vector<uchar> bytes;
  std::string error;
  if (!Encode(ext, image, params, bytes, error))
    throw InputError("image '" + path.string() + "': cannot encode: " + error);
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace decant::sensors
