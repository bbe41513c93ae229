#include "png_codec.h"

#include <png.h>
#include <zlib.h>

#include <bit>
#include <csetjmp>
#include <cstring>

#include <opencv2/imgcodecs.hpp>  // the IMREAD_ and IMWRITE_ constants only: nothing is linked

namespace decant::sensors::png {
namespace {

// libpng reports an error by calling this, which must not return: back to the setjmp of the
// call under way, which then fails. Warnings (an unknown chunk, a CRC on an ancillary one) are
// libpng's to shrug off, as OpenCV's decoder does.
[[noreturn]] void OnError(png_structp p, png_const_charp) {
  png_longjmp(p, 1);
}
void OnWarning(png_structp, png_const_charp) {}

void Append(png_structp p, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(p));
  out->insert(out->end(), data, data + length);
}
void Flush(png_structp) {}

struct Source {
  std::string_view bytes;
  std::size_t at = 0;
};
void Take(png_structp p, png_bytep data, png_size_t length) {
  auto* in = static_cast<Source*>(png_get_io_ptr(p));
  if (length > in->bytes.size() - in->at) png_error(p, "truncated");
  std::memcpy(data, in->bytes.data() + in->at, length);
  in->at += length;
}

struct EncodeJob {
  const cv::Mat* image;
  int level = -1;                               // none: OpenCV's fast settings, below
  int strategy = cv::IMWRITE_PNG_STRATEGY_RLE;  // OpenCV's when no level is given
  bool bilevel = false;
  std::vector<png_bytep> rows;
  std::vector<unsigned char>* out;
};

// Only plain data lives here, set before setjmp: a longjmp back skips no destructor.
bool RunEncode(EncodeJob& job) {
  png_structp p = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, OnError, OnWarning);
  if (p == nullptr) return false;
  png_infop info = png_create_info_struct(p);
  if (info == nullptr || setjmp(png_jmpbuf(p))) {
    png_destroy_write_struct(&p, &info);
    return false;
  }
  const cv::Mat& image = *job.image;
  png_set_write_fn(p, job.out, Append, Flush);
  if (job.level >= 0) {
    png_set_compression_level(p, job.level);
  } else {
    // Each row filtered by its left neighbour alone and deflated at the fastest level.
    png_set_filter(p, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_level(p, Z_BEST_SPEED);
  }
  png_set_compression_strategy(p, job.strategy);
  const int channels = image.channels();
  const int colour = channels == 1   ? PNG_COLOR_TYPE_GRAY
                     : channels == 3 ? PNG_COLOR_TYPE_RGB
                                     : PNG_COLOR_TYPE_RGB_ALPHA;
  const int bits = image.depth() == CV_8U ? (job.bilevel ? 1 : 8) : 16;
  png_set_IHDR(p, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows),
               bits, colour, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(p, info);
  if (job.bilevel) png_set_packing(p);  // a byte a pixel in, its nonzero-ness stored
  png_set_bgr(p);
  if constexpr (std::endian::native == std::endian::little) png_set_swap(p);
  png_write_image(p, job.rows.data());
  png_write_end(p, info);
  png_destroy_write_struct(&p, &info);
  return true;
}

struct DecodeJob {
  Source source;
  int flags = cv::IMREAD_UNCHANGED;
  bool plain = true;  // false: a case left to OpenCV, found in the header
  cv::Mat image;
  std::vector<png_bytep> rows;
};

bool RunDecode(DecodeJob& job) {
  png_structp p = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, OnError, OnWarning);
  if (p == nullptr) return false;
  png_infop info = png_create_info_struct(p);
  if (info == nullptr || setjmp(png_jmpbuf(p))) {
    png_destroy_read_struct(&p, &info, nullptr);
    return false;
  }
  png_set_read_fn(p, &job.source, Take);
  png_read_info(p, info);
  png_uint_32 width = 0, height = 0;
  int bits = 0, colour = 0, interlace = 0;
  png_get_IHDR(p, info, &width, &height, &bits, &colour, &interlace, nullptr, nullptr);
  const bool special = interlace != PNG_INTERLACE_NONE || png_get_valid(p, info, PNG_INFO_tRNS) ||
                       png_get_valid(p, info, PNG_INFO_eXIf);
  int type = -1;
  if (!special) {
    if (colour == PNG_COLOR_TYPE_GRAY && (job.flags == cv::IMREAD_UNCHANGED || bits <= 8) &&
        (job.flags == cv::IMREAD_UNCHANGED || job.flags == cv::IMREAD_GRAYSCALE)) {
      type = bits == 16 ? CV_16UC1 : CV_8UC1;
    } else if (colour == PNG_COLOR_TYPE_RGB && (job.flags == cv::IMREAD_UNCHANGED ||
                                                (job.flags == cv::IMREAD_COLOR && bits == 8))) {
      type = bits == 16 ? CV_16UC3 : CV_8UC3;
    } else if (colour == PNG_COLOR_TYPE_RGB_ALPHA && job.flags == cv::IMREAD_UNCHANGED) {
      type = bits == 16 ? CV_16UC4 : CV_8UC4;
    }
  }
  if (type < 0) {
    job.plain = false;
    png_destroy_read_struct(&p, &info, nullptr);
    return false;
  }
  if (colour == PNG_COLOR_TYPE_GRAY && bits < 8) png_set_expand_gray_1_2_4_to_8(p);
  if (colour != PNG_COLOR_TYPE_GRAY) png_set_bgr(p);
  if (bits == 16 && std::endian::native == std::endian::little) png_set_swap(p);
  png_read_update_info(p, info);
  job.image.create(static_cast<int>(height), static_cast<int>(width), type);
  job.rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y)
    job.rows[y] = job.image.ptr(static_cast<int>(y));
  png_read_image(p, job.rows.data());
  png_read_end(p, nullptr);
  png_destroy_read_struct(&p, &info, nullptr);
  return true;
}

}  // namespace

std::optional<std::vector<unsigned char>> Encode(const cv::Mat& image,
                                                 const std::vector<int>& params) {
  if (image.empty() || (image.depth() != CV_8U && image.depth() != CV_16U)) return std::nullopt;
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4) return std::nullopt;
  EncodeJob job;
  job.image = &image;
  // The parameters in order, as OpenCV reads them: a level puts the strategy back to zlib's
  // default, so a strategy meant with it comes after it.
  for (std::size_t i = 0; i + 1 < params.size(); i += 2) {
    const int value = params[i + 1];
    if (params[i] == cv::IMWRITE_PNG_COMPRESSION) {
      job.strategy = cv::IMWRITE_PNG_STRATEGY_DEFAULT;
      job.level = std::min(std::max(value, 0), Z_BEST_COMPRESSION);
    } else if (params[i] == cv::IMWRITE_PNG_STRATEGY) {
      job.strategy = value;
    } else if (params[i] == cv::IMWRITE_PNG_BILEVEL) {
      job.bilevel = value != 0;
    } else {
      return std::nullopt;
    }
  }
  if (params.size() % 2 != 0) return std::nullopt;
  if (job.strategy < cv::IMWRITE_PNG_STRATEGY_DEFAULT ||
      job.strategy > cv::IMWRITE_PNG_STRATEGY_FIXED)
    return std::nullopt;
  if (job.bilevel && (image.depth() != CV_8U || image.channels() != 1)) return std::nullopt;
  job.rows.resize(static_cast<std::size_t>(image.rows));
  for (int y = 0; y < image.rows; ++y)
    job.rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(image.ptr(y));
  std::vector<unsigned char> out;
  out.reserve(image.total() * image.elemSize() / 2 + 1024);
  job.out = &out;
  if (!RunEncode(job)) return std::nullopt;
  return out;
}

std::optional<cv::Mat> Decode(std::string_view bytes, int flags) {
  DecodeJob job;
  job.source.bytes = bytes;
  job.flags = flags;
  if (RunDecode(job)) return std::move(job.image);
  if (!job.plain) return std::nullopt;
  return cv::Mat();
}

}  // namespace decant::sensors::png
