#include "png_codec.h"

#include <libdeflate.h>
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <csetjmp>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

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
  try {
    out->insert(out->end(), data, data + length);
  } catch (const std::bad_alloc&) {
    png_error(p, "out of memory");  // no exception through libpng's C frames
  }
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
  if (info == nullptr) {
    png_destroy_write_struct(&p, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(p))) {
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

// The OpenCV type a plain PNG of these bits and colour decodes to under `flags`, or -1 where the
// case is OpenCV's (png_codec.h).
int PlainType(int bits, int colour, int flags) {
  if (colour == PNG_COLOR_TYPE_GRAY && (flags == cv::IMREAD_UNCHANGED || bits <= 8) &&
      (flags == cv::IMREAD_UNCHANGED || flags == cv::IMREAD_GRAYSCALE))
    return bits == 16 ? CV_16UC1 : CV_8UC1;
  if (colour == PNG_COLOR_TYPE_RGB &&
      (flags == cv::IMREAD_UNCHANGED || (flags == cv::IMREAD_COLOR && bits == 8)))
    return bits == 16 ? CV_16UC3 : CV_8UC3;
  if (colour == PNG_COLOR_TYPE_RGB_ALPHA && flags == cv::IMREAD_UNCHANGED)
    return bits == 16 ? CV_16UC4 : CV_8UC4;
  return -1;
}

// The direct path: the kinds of PNG Decant writes itself (grey of 1, 8 or 16 bits, RGB and RGBA
// of 8 or 16, no palette, transparency, Exif or interlacing), read without libpng: libdeflate
// inflates 7-15 times faster than zlib, and each row is un-filtered with the bytes of the pixel to
// its left kept in registers (libpng's generic loop, which is what 16-bit grey gets, waits on a
// store for every byte). Anything else, and anything the least bit wrong (a CRC, a length, an
// unknown critical chunk, a stream that does not fill the image exactly), is left to libpng, which
// then decides as it always has.
// A fuzzing build checks no checksum here, so that the fuzzer reaches the un-filtering (libpng
// does the same under this macro).
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
constexpr bool kFuzzing = true;
#else
constexpr bool kFuzzing = false;
#endif

std::uint32_t Be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

// Lane by lane: each byte of a pixel is its own running sum, held in a register (over a row of at
// most a few kilobytes, which stays in the cache for the next lane).
template <int kBpp>
void UnfilterSub(unsigned char* row, std::size_t n) {
  for (int k = 0; k < kBpp; ++k) {
    unsigned char sum = row[k];
    for (std::size_t i = static_cast<std::size_t>(k) + kBpp; i < n; i += kBpp) {
      sum = static_cast<unsigned char>(sum + row[i]);
      row[i] = sum;
    }
  }
}

bool Unfilter(int filter, unsigned char* row, const unsigned char* prev, std::size_t n,
              std::size_t bpp) {
  switch (filter) {
    case 0:
      return true;
    case 1: {
      // By the bytes a pixel has: 1, 2, 3, 4, 6 or 8.
      using Sub = void (*)(unsigned char*, std::size_t);
      static constexpr Sub kSub[9] = {nullptr,        UnfilterSub<1>, UnfilterSub<2>,
                                      UnfilterSub<3>, UnfilterSub<4>, nullptr,
                                      UnfilterSub<6>, nullptr,        UnfilterSub<8>};
      if (bpp > 8 || kSub[bpp] == nullptr) return false;
      kSub[bpp](row, n);
      return true;
    }
    case 2:
      for (std::size_t i = 0; i < n; ++i)
        row[i] = static_cast<unsigned char>(row[i] + prev[i]);
      return true;
    case 3:
      for (std::size_t i = 0; i < n; ++i) {
        const int left = i >= bpp ? row[i - bpp] : 0;
        row[i] = static_cast<unsigned char>(row[i] + ((left + prev[i]) >> 1));
      }
      return true;
    case 4:
      for (std::size_t i = 0; i < n; ++i) {
        const int a = i >= bpp ? row[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
        const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
        const int predicted = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
        row[i] = static_cast<unsigned char>(row[i] + predicted);
      }
      return true;
    default:
      return false;
  }
}

template <int kChannels>
void StoreBytes(const unsigned char* in, unsigned char* out, int width) {
  for (int x = 0; x < width; ++x, in += kChannels, out += kChannels) {
    if constexpr (kChannels == 1) {
      out[0] = in[0];
    } else {
      out[0] = in[2];
      out[1] = in[1];
      out[2] = in[0];
      if constexpr (kChannels == 4) out[3] = in[3];
    }
  }
}

template <int kChannels>
void StoreWords(const unsigned char* in, unsigned char* out, int width) {
  auto word = [](const unsigned char* p) {
    return static_cast<std::uint16_t>((p[0] << 8) | p[1]);  // PNG's order is big-endian
  };
  auto* to = reinterpret_cast<std::uint16_t*>(out);  // a cv::Mat row of 16-bit samples
  for (int x = 0; x < width; ++x, in += 2 * kChannels, to += kChannels) {
    if constexpr (kChannels == 1) {
      to[0] = word(in);
    } else {
      to[0] = word(in + 4);
      to[1] = word(in + 2);
      to[2] = word(in);
      if constexpr (kChannels == 4) to[3] = word(in + 6);
    }
  }
}

// One un-filtered row of `channels` samples of `bits` into an OpenCV row: 16-bit samples to the
// machine's order, colour to BGR(A), 1-bit grey to 0 and 255 (eight pixels a byte, from a table).
void Store(const unsigned char* in, unsigned char* out, int width, int channels, int bits) {
  if (bits == 1) {
    static const auto kExpand = [] {
      std::array<std::array<unsigned char, 8>, 256> table{};
      for (int v = 0; v < 256; ++v)
        for (int k = 0; k < 8; ++k)
          table[v][k] = (v >> (7 - k)) & 1 ? 255 : 0;
      return table;
    }();
    int x = 0;
    for (; x + 8 <= width; x += 8)
      std::memcpy(out + x, kExpand[in[x >> 3]].data(), 8);
    for (; x < width; ++x)
      out[x] = kExpand[in[x >> 3]][x & 7];
    return;
  }
  if (bits == 8) {
    if (channels == 1) std::memcpy(out, in, static_cast<std::size_t>(width));
    if (channels == 3) StoreBytes<3>(in, out, width);
    if (channels == 4) StoreBytes<4>(in, out, width);
    return;
  }
  if (channels == 1) StoreWords<1>(in, out, width);
  if (channels == 3) StoreWords<3>(in, out, width);
  if (channels == 4) StoreWords<4>(in, out, width);
}

struct Inflater {
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  ~Inflater() { libdeflate_free_decompressor(d); }
};

// A PNG of the direct path, inflated: its rows, each after its filter byte, not yet un-filtered.
struct Inflated {
  std::uint32_t width = 0, height = 0;
  int bits = 0, channels = 0, type = -1;
  std::size_t row_bytes = 0, bpp = 0;
  std::unique_ptr<unsigned char[]> raw;
};

std::optional<Inflated> InflateDirect(std::string_view bytes, int flags) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  if (n < 8 || std::memcmp(b, kSignature, 8) != 0) return std::nullopt;
  std::uint32_t width = 0, height = 0;
  int bits = 0, colour = -1;
  bool ended = false, idat_over = false;
  std::vector<unsigned char> idat;
  for (std::size_t at = 8; at + 12 <= n;) {
    const std::uint32_t length = Be32(b + at);
    if (length > n - at - 12) return std::nullopt;
    const unsigned char* type = b + at + 4;
    const unsigned char* data = type + 4;
    if (!kFuzzing && libdeflate_crc32(0, type, length + 4) != Be32(data + length))
      return std::nullopt;
    const std::string_view name(reinterpret_cast<const char*>(type), 4);
    if (!std::all_of(type, type + 4, [](unsigned char c) { return std::isalpha(c) != 0; }))
      return std::nullopt;  // libpng: "invalid chunk type"
    if (!idat.empty() && name != "IDAT") idat_over = true;
    if (at == 8) {
      // IHDR first: size, bits, colour, then compression, filter and interlace all zero.
      if (name != "IHDR" || length != 13 || data[10] != 0 || data[11] != 0 || data[12] != 0)
        return std::nullopt;
      width = Be32(data);
      height = Be32(data + 4);
      bits = data[8];
      colour = data[9];
    } else if (name == "IDAT") {
      if (idat_over) return std::nullopt;  // the image data in pieces: libpng's to refuse
      idat.insert(idat.end(), data, data + length);
    } else if (name == "IEND") {
      ended = true;
      break;
    } else if (name == "IHDR" || name == "PLTE" || name == "tRNS" || name == "eXIf" ||
               (type[0] & 0x20) == 0) {
      return std::nullopt;  // a second header, a palette, transparency, Exif, or unknown critical
    }
    at += 12 + length;
  }
  if (!ended || idat.empty() || width == 0 || height == 0) return std::nullopt;
  const int channels = colour == PNG_COLOR_TYPE_GRAY        ? 1
                       : colour == PNG_COLOR_TYPE_RGB       ? 3
                       : colour == PNG_COLOR_TYPE_RGB_ALPHA ? 4
                                                            : 0;
  if (channels == 0 || !(bits == 8 || bits == 16 || (bits == 1 && channels == 1)))
    return std::nullopt;
  const int type = PlainType(bits, colour, flags);
  static_assert(sizeof(std::size_t) >= 8, "the sizes below need 64 bits");
  if (type < 0 || std::uint64_t{width} * height > (std::uint64_t{1} << 30)) return std::nullopt;
  const std::size_t row_bytes = (std::size_t{width} * channels * bits + 7) / 8;
  const std::size_t bpp = std::max<std::size_t>(1, static_cast<std::size_t>(channels * bits / 8));
  const std::size_t raw_size = std::size_t{height} * (row_bytes + 1);
  // The zlib stream: its header (deflate, no preset dictionary), the deflate data filling the
  // image exactly, then the Adler-32 of what it gives and nothing after it. Deflate expands at
  // most 1032 times, so a header claiming more than the data can hold allocates nothing. A window
  // declared smaller than 32 KB is taken only where it covers the whole image (zlib refuses a
  // match reaching past it; libdeflate does not look).
  const int window_log = (idat.size() >= 2 ? idat[0] >> 4 : 0) + 8;
  if (idat.size() < 6 || (idat[0] & 0x0F) != 8 || window_log > 15 ||
      ((idat[0] << 8) | idat[1]) % 31 != 0 || (idat[1] & 0x20) != 0 ||
      raw_size > 1032 * idat.size() + 64 ||
      (window_log < 15 && raw_size > (std::size_t{1} << window_log)))
    return std::nullopt;
  std::unique_ptr<unsigned char[]> raw_buffer(new (std::nothrow) unsigned char[raw_size]);
  if (!raw_buffer) return std::nullopt;
  unsigned char* const raw = raw_buffer.get();
  thread_local Inflater inflater;
  std::size_t used = 0;
  if (inflater.d == nullptr ||
      libdeflate_deflate_decompress_ex(inflater.d, idat.data() + 2, idat.size() - 2, raw, raw_size,
                                       &used, nullptr) != LIBDEFLATE_SUCCESS ||
      used + 4 != idat.size() - 2)
    return std::nullopt;
  if (!kFuzzing && libdeflate_adler32(1, raw, raw_size) != Be32(idat.data() + 2 + used))
    return std::nullopt;
  Inflated out;
  out.width = width;
  out.height = height;
  out.bits = bits;
  out.channels = channels;
  out.type = type;
  out.row_bytes = row_bytes;
  out.bpp = bpp;
  out.raw = std::move(raw_buffer);
  return out;
}

std::optional<cv::Mat> DecodeDirect(std::string_view bytes, int flags) {
  std::optional<Inflated> in = InflateDirect(bytes, flags);
  if (!in) return std::nullopt;
  cv::Mat image(static_cast<int>(in->height), static_cast<int>(in->width), in->type);
  const std::vector<unsigned char> zeros(in->row_bytes, 0);
  const unsigned char* prev = zeros.data();
  for (std::uint32_t y = 0; y < in->height; ++y) {
    unsigned char* row = in->raw.get() + std::size_t{y} * (in->row_bytes + 1);
    if (!Unfilter(row[0], row + 1, prev, in->row_bytes, in->bpp)) return std::nullopt;
    Store(row + 1, image.ptr(static_cast<int>(y)), static_cast<int>(in->width), in->channels,
          in->bits);
    prev = row + 1;
  }
  return image;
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
  if (info == nullptr) {
    png_destroy_read_struct(&p, nullptr, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(p))) {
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
  const int type = special ? -1 : PlainType(bits, colour, job.flags);
  if (type < 0) {
    job.plain = false;
    png_destroy_read_struct(&p, &info, nullptr);
    return false;
  }
  if (colour == PNG_COLOR_TYPE_GRAY && bits < 8) png_set_expand_gray_1_2_4_to_8(p);
  if (colour != PNG_COLOR_TYPE_GRAY) png_set_bgr(p);
  if (bits == 16 && std::endian::native == std::endian::little) png_set_swap(p);
  png_read_update_info(p, info);
  if (std::uint64_t{width} * height > (std::uint64_t{1} << 30)) {  // OpenCV's limit too
    png_destroy_read_struct(&p, &info, nullptr);
    return false;
  }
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
  if (image.empty() || image.dims != 2 || (image.depth() != CV_8U && image.depth() != CV_16U))
    return std::nullopt;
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

bool DecodesDirectly(std::string_view bytes, int flags) {
  return DecodeDirect(bytes, flags).has_value();
}

std::optional<Shape> Check(std::string_view bytes, int flags) {
  const std::optional<Inflated> in = InflateDirect(bytes, flags);
  if (!in) return std::nullopt;
  // Un-filtering fails only on a filter it does not know (none, sub, up, average, Paeth: every
  // bytes-per-pixel of a plain PNG has its sub filter).
  constexpr int kLastFilter = 4;
  for (std::uint32_t y = 0; y < in->height; ++y) {
    if (in->raw[std::size_t{y} * (in->row_bytes + 1)] > kLastFilter) return std::nullopt;
  }
  return Shape{cv::Size(static_cast<int>(in->width), static_cast<int>(in->height)), in->type};
}

std::optional<cv::Mat> Decode(std::string_view bytes, int flags) {
  if (auto direct = DecodeDirect(bytes, flags)) return direct;
  DecodeJob job;
  job.source.bytes = bytes;
  job.flags = flags;
  if (RunDecode(job)) return std::move(job.image);
  if (!job.plain) return std::nullopt;
  return cv::Mat();
}

}  // namespace decant::sensors::png
