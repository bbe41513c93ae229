#include "decant/sensors/image_file.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/base/json_file.h"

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

}  // namespace

std::optional<cv::Size> PeekImageSize(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("image '" + path.string() + "': cannot open");
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  const std::streamsize got = in.gcount();
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (got >= 24 && std::equal(kPng, kPng + 8, head.begin())) {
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
bool KnownImageFormat(const fs::path& path) {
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
  return png || jpeg || bmp || tiff || pnm;
}

}  // namespace

cv::Mat ReadImage(const fs::path& path, int flags, const std::string& what, int max_side) {
  const std::string where = what + " '" + path.string() + "'";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(where + (fs::exists(path, ec) ? ": not a file" : ": no such file"));
  }
  if (!KnownImageFormat(path))
    throw InputError(where + ": not a PNG, JPEG, BMP, TIFF or PNM image");
  const auto size = PeekImageSize(path);
  if (size && (size->width > max_side || size->height > max_side)) {
    throw InputError(where + ": " + std::to_string(size->width) + "x" +
                     std::to_string(size->height) + " pixels; expected at most " +
                     std::to_string(max_side) + " on each side");
  }
  cv::Mat image;
  try {
    image = cv::imread(path.string(), flags);
  } catch (const cv::Exception& e) {
    throw InputError(where + ": cannot decode: " + e.what());
  }
  if (image.empty()) throw InputError(where + ": not a readable image (corrupt or truncated)");
  if (image.cols > max_side || image.rows > max_side) {
    throw InputError(where + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " pixels; expected at most " + std::to_string(max_side) + " on each side");
  }
  return image;
}

void WriteImage(const fs::path& path, const cv::Mat& image, const std::vector<int>& params) {
  const std::string ext = path.extension().string();
  if (ext.empty() || !cv::haveImageWriter(path.string())) {
    throw InputError("image '" + path.string() + "': cannot write a '" + ext +
                     "' file; expected .png (or .jpg, .bmp, .tiff)");
  }
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(ext, image, bytes, params);
  } catch (const cv::Exception& e) {
    throw InputError("image '" + path.string() + "': cannot encode: " + e.what());
  }
  if (!ok) throw InputError("image '" + path.string() + "': cannot encode");
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace decant::sensors
