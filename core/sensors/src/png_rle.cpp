#include "png_rle.h"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>

#include <libdeflate.h>

#include "png_codec.h"  // kSignature

namespace decant::sensors::png {
namespace {

// Deflate (RFC 1951) as this encoder writes it: dynamic-Huffman blocks of literals and matches at
// distance 1, the only kind a run-length search finds.
constexpr int kMaxCodeBits = 15;       // a literal/length code's longest
constexpr int kMaxCodeLengthBits = 7;  // the code-length code's longest
constexpr int kMinMatch = 3, kMaxMatch = 258;
constexpr int kEndOfBlock = 256;
constexpr int kLiteralLengthSymbols = 286;
constexpr int kCodeLengthSymbols = 19;
// Tokens (literals and matches) a block holds before its codes are rebuilt: twice zlib's 16384 at
// its default memory level. A block adapts its codes to its part of the image (a frame's top rows
// are not its bottom ones) and costs some 60 bytes of header and the time to build its codes.
// Measured on a ROS pour's noisy frames and a simulated pour's noise-free ones: against 16384,
// noisy frames 0.3-0.6 % smaller and 5-10 % faster, noise-free ones 0.2-1.5 % larger.
constexpr std::size_t kBlockTokens = 32768;

// A run of bytes each equal to the byte before the run: a match at distance 1.
struct Run {
  std::size_t at = 0;
  std::size_t length = 0;  // kMinMatch..kMaxMatch
};

struct LengthCode {
  std::uint16_t symbol = 0;  // 257..285
  std::uint8_t extra_bits = 0;
  std::uint8_t extra = 0;
};

// deflate's length symbols, for each match length 3..258.
const std::array<LengthCode, kMaxMatch + 1>& LengthCodes() {
  static const std::array<LengthCode, kMaxMatch + 1> table = [] {
    constexpr int kBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                               31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
    constexpr int kExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    std::array<LengthCode, kMaxMatch + 1> t{};
    for (int s = 0; s < 29; ++s) {
      // Symbol 284's five bits could say 258, which is symbol 285's alone.
      const int last =
          s == 28 ? kMaxMatch : std::min(kMaxMatch - 1, kBase[s] + (1 << kExtra[s]) - 1);
      for (int length = kBase[s]; length <= last; ++length) {
        t[length] = {static_cast<std::uint16_t>(257 + s), static_cast<std::uint8_t>(kExtra[s]),
                     static_cast<std::uint8_t>(length - kBase[s])};
      }
    }
    return t;
  }();
  return table;
}

// Huffman code lengths of at most `max_bits` for symbols of these frequencies (0: unused). At
// least two symbols get a code, as zlib gives them, so that every code is complete.
void CodeLengths(const std::uint32_t* freq, int n, int max_bits, std::uint8_t* lengths) {
  std::fill(lengths, lengths + n, std::uint8_t{0});
  std::array<int, kLiteralLengthSymbols> order{};
  int m = 0;
  for (int s = 0; s < n; ++s)
    if (freq[s] != 0) order[m++] = s;
  for (int s = 0; m < 2; ++s)
    if (freq[s] == 0) order[m++] = s;
  // Least frequent first; ties by symbol, so that the same counts give the same code.
  std::sort(order.begin(), order.begin() + m,
            [&](int a, int b) { return freq[a] != freq[b] ? freq[a] < freq[b] : a < b; });
  // Huffman's tree by two queues: the sorted leaves, and the joined nodes, which come in order.
  std::array<std::uint64_t, 2 * kLiteralLengthSymbols> weight{};
  std::array<int, 2 * kLiteralLengthSymbols> parent{};
  for (int k = 0; k < m; ++k)
    weight[k] = freq[order[k]];
  int leaf = 0, joined = m;
  for (int k = m; k < 2 * m - 1; ++k) {
    auto take = [&] {
      if (leaf < m && (joined >= k || weight[leaf] <= weight[joined])) return leaf++;
      return joined++;
    };
    const int a = take(), b = take();
    weight[k] = weight[a] + weight[b];
    parent[a] = parent[b] = k;
  }
  std::array<int, 2 * kLiteralLengthSymbols> depth{};
  std::array<int, 64> count{};
  for (int k = 2 * m - 3; k >= 0; --k) {
    depth[k] = depth[parent[k]] + 1;
    if (k < m) ++count[std::min(depth[k], max_bits + 1)];
  }
  // Too deep: every code past the limit goes to it, then, while the lengths claim more than the
  // whole code space, one code at the limit is dropped and a shorter one split in two (the
  // total falls by one each time and the number of codes stays the same).
  for (int len = max_bits + 1; len < 64; ++len) {
    count[max_bits] += count[len];
    count[len] = 0;
  }
  std::uint64_t space = 0;
  for (int len = 1; len <= max_bits; ++len)
    space += static_cast<std::uint64_t>(count[len]) << (max_bits - len);
  while (space > (std::uint64_t{1} << max_bits)) {
    --count[max_bits];
    for (int len = max_bits - 1; len > 0; --len) {
      if (count[len] != 0) {
        --count[len];
        count[len + 1] += 2;
        break;
      }
    }
    --space;
  }
  // The longest codes to the least frequent symbols.
  int k = 0;
  for (int len = max_bits; len > 0; --len)
    for (int c = 0; c < count[len]; ++c)
      lengths[order[k++]] = static_cast<std::uint8_t>(len);
}

// Each byte's bits in the other order.
constexpr std::array<std::uint8_t, 256> kReversed = [] {
  std::array<std::uint8_t, 256> t{};
  for (int v = 0; v < 256; ++v) {
    int r = 0;
    for (int b = 0; b < 8; ++b)
      r |= ((v >> b) & 1) << (7 - b);
    t[v] = static_cast<std::uint8_t>(r);
  }
  return t;
}();

// The canonical codes for these lengths, bit-reversed, as deflate sends them (first bit lowest).
void Codes(const std::uint8_t* lengths, int n, std::uint16_t* codes) {
  std::array<int, kMaxCodeBits + 2> count{};
  for (int s = 0; s < n; ++s)
    ++count[lengths[s]];
  count[0] = 0;
  std::array<std::uint32_t, kMaxCodeBits + 2> next{};
  std::uint32_t code = 0;
  for (int len = 1; len <= kMaxCodeBits; ++len) {
    code = (code + static_cast<std::uint32_t>(count[len - 1])) << 1;
    next[len] = code;
  }
  for (int s = 0; s < n; ++s) {
    const int len = lengths[s];
    if (len == 0) continue;
    const std::uint32_t c = next[len]++;
    const std::uint32_t reversed = (std::uint32_t{kReversed[c & 0xFF]} << 8) | kReversed[c >> 8];
    codes[s] = static_cast<std::uint16_t>(reversed >> (16 - len));
  }
}

// Bits out, first bit lowest, through a 64-bit buffer: codes are added (at most 56 bits between
// two flushes), and a flush stores all eight bytes and moves on by the whole ones. The output
// needs eight bytes to spare past its end.
class BitWriter {
 public:
  explicit BitWriter(unsigned char* out) : out_(out) {}
  void Add(std::uint64_t value, int bits) {
    buffer_ |= value << count_;
    count_ += bits;
  }
  void Flush() {
    const std::uint64_t bytes =
        std::endian::native == std::endian::little ? buffer_ : __builtin_bswap64(buffer_);
    std::memcpy(out_, &bytes, 8);
    out_ += count_ >> 3;
    buffer_ >>= count_ & ~7;
    count_ &= 7;
  }
  void Put(std::uint64_t value, int bits) {
    Add(value, bits);
    Flush();
  }
  // Flushed to the last whole byte; returns the end.
  unsigned char* Finish() {
    Flush();
    return out_ + (count_ > 0 ? 1 : 0);
  }

 private:
  unsigned char* out_;
  std::uint64_t buffer_ = 0;
  int count_ = 0;
};

// One dynamic-Huffman block of data[begin, end), whose runs are runs[first, last): the bytes
// between them literals.
void WriteBlock(const unsigned char* data, std::size_t begin, std::size_t end,
                const std::vector<Run>& runs, std::size_t first, std::size_t last, bool final,
                BitWriter& out) {
  // A copy whose address is never taken stays in registers: the stores through its byte pointer
  // cannot touch it.
  BitWriter bits = out;
  const auto& length_codes = LengthCodes();
  // The literals counted (four tables, so that equal bytes in a row do not wait on each other).
  std::array<std::array<std::uint32_t, 256>, 4> counts{};
  auto count = [&](std::size_t from, std::size_t to) {
    for (; from + 4 <= to; from += 4) {
      ++counts[0][data[from]];
      ++counts[1][data[from + 1]];
      ++counts[2][data[from + 2]];
      ++counts[3][data[from + 3]];
    }
    for (; from < to; ++from)
      ++counts[0][data[from]];
  };
  std::array<std::uint32_t, kLiteralLengthSymbols> freq{};
  std::size_t at = begin;
  for (std::size_t r = first; r < last; ++r) {
    count(at, runs[r].at);
    ++freq[length_codes[runs[r].length].symbol];
    at = runs[r].at + runs[r].length;
  }
  count(at, end);
  for (int v = 0; v < 256; ++v)
    freq[v] = counts[0][v] + counts[1][v] + counts[2][v] + counts[3][v];
  freq[kEndOfBlock] = 1;
  std::array<std::uint8_t, kLiteralLengthSymbols> lengths{};
  CodeLengths(freq.data(), kLiteralLengthSymbols, kMaxCodeBits, lengths.data());
  std::array<std::uint16_t, kLiteralLengthSymbols> codes{};
  Codes(lengths.data(), kLiteralLengthSymbols, codes.data());
  int literal_count = kLiteralLengthSymbols;
  while (lengths[literal_count - 1] == 0)
    --literal_count;  // at least 257: the end is coded
  // Distance 1 is code 0; code 1 is there to make the distance code complete (1 bit each).
  constexpr int kDistanceCount = 2;
  // The code lengths of both codes in one run, shortened by deflate's repeat symbols: 16 (the last
  // length 3-6 times), 17 (3-10 zeros), 18 (11-138 zeros).
  std::array<std::uint8_t, kLiteralLengthSymbols + kDistanceCount> all{};
  std::copy(lengths.begin(), lengths.begin() + literal_count, all.begin());
  const int total = literal_count + kDistanceCount;
  all[literal_count] = all[literal_count + 1] = 1;
  struct Repeat {
    std::uint8_t symbol, extra;
  };
  std::array<Repeat, kLiteralLengthSymbols + kDistanceCount> lengths_coded{};
  int coded_count = 0;
  for (int i = 0; i < total;) {
    const std::uint8_t v = all[i];
    int run = 1;
    while (i + run < total && all[i + run] == v)
      ++run;
    i += run;
    int left = run;
    if (v == 0) {
      for (; left >= 11; left -= std::min(left, 138))
        lengths_coded[coded_count++] = {18, static_cast<std::uint8_t>(std::min(left, 138) - 11)};
      if (left >= 3) {
        lengths_coded[coded_count++] = {17, static_cast<std::uint8_t>(left - 3)};
        left = 0;
      }
    } else {
      lengths_coded[coded_count++] = {v, 0};
      for (--left; left >= 3; left -= std::min(left, 6))
        lengths_coded[coded_count++] = {16, static_cast<std::uint8_t>(std::min(left, 6) - 3)};
    }
    for (; left > 0; --left)
      lengths_coded[coded_count++] = {v, 0};
  }
  std::array<std::uint32_t, kCodeLengthSymbols> cl_freq{};
  for (int r = 0; r < coded_count; ++r)
    ++cl_freq[lengths_coded[r].symbol];
  std::array<std::uint8_t, kCodeLengthSymbols> cl_lengths{};
  CodeLengths(cl_freq.data(), kCodeLengthSymbols, kMaxCodeLengthBits, cl_lengths.data());
  std::array<std::uint16_t, kCodeLengthSymbols> cl_codes{};
  Codes(cl_lengths.data(), kCodeLengthSymbols, cl_codes.data());
  static constexpr int kOrder[kCodeLengthSymbols] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                     11, 4,  12, 3, 13, 2, 14, 1, 15};
  int cl_count = kCodeLengthSymbols;
  while (cl_count > 4 && cl_lengths[kOrder[cl_count - 1]] == 0)
    --cl_count;

  bits.Put(final ? 1 : 0, 1);
  bits.Put(2, 2);  // dynamic Huffman codes
  bits.Put(static_cast<std::uint64_t>(literal_count - 257), 5);
  bits.Put(kDistanceCount - 1, 5);
  bits.Put(static_cast<std::uint64_t>(cl_count - 4), 4);
  for (int i = 0; i < cl_count; ++i)
    bits.Put(cl_lengths[kOrder[i]], 3);
  static constexpr int kRepeatBits[kCodeLengthSymbols] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                                          0, 0, 0, 0, 0, 0, 2, 3, 7};
  for (int r = 0; r < coded_count; ++r) {
    const Repeat& x = lengths_coded[r];
    bits.Put(cl_codes[x.symbol] | (std::uint64_t{x.extra} << cl_lengths[x.symbol]),
             cl_lengths[x.symbol] + kRepeatBits[x.symbol]);
  }
  // Literals three to a flush (15 bits at most each); a match as its length symbol, the length's
  // extra bits, then distance code 0 (one bit, 0).
  auto literals = [&](std::size_t from, std::size_t to) {
    for (; from + 3 <= to; from += 3) {
      bits.Add(codes[data[from]], lengths[data[from]]);
      bits.Add(codes[data[from + 1]], lengths[data[from + 1]]);
      bits.Add(codes[data[from + 2]], lengths[data[from + 2]]);
      bits.Flush();
    }
    for (; from < to; ++from)
      bits.Put(codes[data[from]], lengths[data[from]]);
  };
  at = begin;
  for (std::size_t r = first; r < last; ++r) {
    literals(at, runs[r].at);
    const LengthCode& l = length_codes[runs[r].length];
    bits.Put(codes[l.symbol] | (std::uint64_t{l.extra} << lengths[l.symbol]),
             lengths[l.symbol] + l.extra_bits + 1);
    at = runs[r].at + runs[r].length;
  }
  literals(at, end);
  bits.Put(codes[kEndOfBlock], lengths[kEndOfBlock]);
  out = bits;
}

// Rows in PNG's byte order, each after its filter byte (1, SUB): every byte less the byte one
// pixel to its left (modulo 256). A row is first put in PNG's order (RGB(A) from OpenCV's BGR(A),
// 16-bit samples big-endian), then differenced; both loops vectorise.
void FilterRows(const cv::Mat& image, unsigned char* out) {
  const int channels = image.channels();
  const std::size_t bpp = image.elemSize();
  const std::size_t row_bytes = image.cols * bpp;
  std::vector<unsigned char> ordered(row_bytes);
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* row = image.ptr<unsigned char>(y);
    if (image.depth() == CV_16U) {
      const std::uint16_t* in = image.ptr<std::uint16_t>(y);
      for (int x = 0; x < image.cols; ++x) {
        ordered[2 * x] = static_cast<unsigned char>(in[x] >> 8);
        ordered[2 * x + 1] = static_cast<unsigned char>(in[x]);
      }
      row = ordered.data();
    } else if (channels >= 3) {
      for (std::size_t x = 0; x < row_bytes; x += bpp) {
        ordered[x] = row[x + 2];
        ordered[x + 1] = row[x + 1];
        ordered[x + 2] = row[x];
        if (channels == 4) ordered[x + 3] = row[x + 3];
      }
      row = ordered.data();
    }
    *out++ = 1;
    for (std::size_t i = 0; i < bpp; ++i)
      out[i] = row[i];
    for (std::size_t i = bpp; i < row_bytes; ++i)
      out[i] = static_cast<unsigned char>(row[i] - row[i - bpp]);
    out += row_bytes;
  }
}

std::uint64_t Load64(const unsigned char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// The runs in data[0, n) as zlib's Z_RLE finds them, greedily from the front: at each byte, a run
// of at least kMinMatch bytes equal to the one before it is a match, up to kMaxMatch long; else
// the byte is a literal. Looked for six bytes at a time: a run starts at byte k of a word when
// bytes k, k+1 and k+2 each equal the byte before them.
std::vector<Run> FindRuns(const unsigned char* data, std::size_t n) {
  // Byte k of a loaded word is its bits 8k..8k+7 (the shifts and the count of trailing zeros
  // below).
  static_assert(std::endian::native == std::endian::little, "FindRuns reads words little-endian");
  constexpr std::uint64_t kLow7 = 0x7F7F7F7F7F7F7F7FULL, kHigh = 0x8080808080808080ULL;
  std::vector<Run> runs;
  std::size_t i = 1;
  while (i + kMinMatch <= n) {
#ifdef __SSE2__
    // Fourteen bytes at a time where sixteen are there: bit k of `equal` says byte k equals the
    // byte before it (the same test, on a wider word).
    if (i + 16 <= n) {
      const __m128i here = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i));
      const __m128i before = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i - 1));
      const auto equal = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(here, before)));
      const unsigned starts = equal & (equal >> 1) & (equal >> 2) & 0x3FFFu;
      if (starts == 0) {
        i += 14;
        continue;
      }
      i += static_cast<std::size_t>(__builtin_ctz(starts));
    } else
#endif
        if (i + 8 <= n) {
      const std::uint64_t differ = Load64(data + i) ^ Load64(data + i - 1);
      const std::uint64_t equal = ~(((differ & kLow7) + kLow7) | differ) & kHigh;
      const std::uint64_t starts = equal & (equal >> 8) & (equal >> 16);
      if (starts == 0) {
        i += 6;
        continue;
      }
      i += static_cast<std::size_t>(__builtin_ctzll(starts)) / 8;
    } else if (data[i] != data[i - 1] || data[i + 1] != data[i - 1] || data[i + 2] != data[i - 1]) {
      ++i;
      continue;
    }
    const unsigned char v = data[i - 1];
    const std::size_t limit = std::min<std::size_t>(kMaxMatch, n - i);
    std::size_t length = 0;
    const std::uint64_t word = v * 0x0101010101010101ULL;
    // Eight bytes at a time while they last, the first that differs found from the word's
    // difference (its lowest nonzero byte on a little-endian machine, its highest on another).
    while (length < limit) {
#ifdef __SSE2__
      if (i + length + 16 <= n) {
        const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i + length));
        const auto same = static_cast<unsigned>(
            _mm_movemask_epi8(_mm_cmpeq_epi8(bytes, _mm_set1_epi8(static_cast<char>(v)))));
        if (same != 0xFFFFu) {
          length = std::min(limit, length + static_cast<std::size_t>(__builtin_ctz(~same)));
          break;
        }
        length = std::min(limit, length + 16);
        continue;
      }
#endif
      if (i + length + 8 > n) {
        while (length < limit && data[i + length] == v)
          ++length;
        break;
      }
      const std::uint64_t differ = Load64(data + i + length) ^ word;
      if (differ != 0) {
        const int same = (std::endian::native == std::endian::little ? __builtin_ctzll(differ)
                                                                     : __builtin_clzll(differ)) /
                         8;
        length = std::min(limit, length + static_cast<std::size_t>(same));
        break;
      }
      length = std::min(limit, length + 8);
    }
    runs.push_back({i, length});
    i += length;
  }
  return runs;
}

void PutBe32(unsigned char* p, std::uint32_t v) {
  p[0] = static_cast<unsigned char>(v >> 24);
  p[1] = static_cast<unsigned char>(v >> 16);
  p[2] = static_cast<unsigned char>(v >> 8);
  p[3] = static_cast<unsigned char>(v);
}

}  // namespace

std::optional<std::vector<unsigned char>> EncodeRunLength(const cv::Mat& image) {
  const int type = image.type();
  if (image.dims != 2 || image.empty() ||
      (type != CV_8UC1 && type != CV_8UC3 && type != CV_8UC4 && type != CV_16UC1))
    return std::nullopt;
  const int bits = image.depth() == CV_16U ? 16 : 8;
  const std::size_t row_bytes = std::size_t(image.cols) * image.channels() * (bits / 8);
  const std::size_t raw_size = std::size_t(image.rows) * (row_bytes + 1);
  // Neither buffer is zeroed first: every byte of both is written before it is read.
  std::unique_ptr<unsigned char[]> raw(new unsigned char[raw_size]);
  FilterRows(image, raw.get());

  // Signature, header, then one IDAT chunk holding the zlib stream, then the end.
  constexpr std::size_t kIdatData = 8 + 25 + 8;  // where the IDAT's data begins
  // Deflate's worst case here: a 15-bit code for every byte, and a header for every block.
  const std::size_t bound =
      kIdatData + 2 + raw_size * 15 / 8 + (raw_size / kBlockTokens + 1) * 320 + 4 + 4 + 12 + 16;
  std::unique_ptr<unsigned char[]> buffer(new unsigned char[bound]);
  unsigned char* p = buffer.get();
  std::memcpy(p, kSignature, 8);
  PutBe32(p + 8, 13);
  std::memcpy(p + 12, "IHDR", 4);
  PutBe32(p + 16, static_cast<std::uint32_t>(image.cols));
  PutBe32(p + 20, static_cast<std::uint32_t>(image.rows));
  p[24] = static_cast<unsigned char>(bits);
  p[25] = static_cast<unsigned char>(image.channels() == 1 ? 0 : image.channels() == 3 ? 2 : 6);
  p[26] = p[27] = p[28] = 0;  // deflate, adaptive filtering, no interlace
  PutBe32(p + 29, libdeflate_crc32(0, p + 12, 17));
  std::memcpy(p + 37, "IDAT", 4);
  p[kIdatData] = 0x78;      // deflate with a 32 KB window
  p[kIdatData + 1] = 0x01;  // the fastest level, no dictionary; (0x7801 % 31) == 0

  const std::vector<Run> runs = FindRuns(raw.get(), raw_size);
  BitWriter bitstream(p + kIdatData + 2);
  // Blocks of kBlockTokens tokens: the literals up to the next run, then the run, and so on.
  std::size_t begin = 0, first = 0;
  while (begin < raw_size) {
    std::size_t end = begin, last = first, tokens = 0;
    while (tokens < kBlockTokens && end < raw_size) {
      const std::size_t next = last < runs.size() ? runs[last].at : raw_size;
      const std::size_t literal_count = std::min(next - end, kBlockTokens - tokens);
      end += literal_count;
      tokens += literal_count;
      if (tokens < kBlockTokens && end == next && last < runs.size()) {
        end += runs[last++].length;
        ++tokens;
      }
    }
    WriteBlock(raw.get(), begin, end, runs, first, last, end == raw_size, bitstream);
    begin = end;
    first = last;
  }
  unsigned char* end = bitstream.Finish();
  PutBe32(end, libdeflate_adler32(1, raw.get(), raw_size));
  end += 4;
  const std::size_t idat_length = static_cast<std::size_t>(end - (p + kIdatData));
  // A PNG chunk holds at most 2^31 - 1 bytes: an image whose data would not fit in one (a gigabyte
  // of noise) is the caller's to encode another way.
  if (idat_length > 0x7FFFFFFFu) return std::nullopt;
  PutBe32(p + 33, static_cast<std::uint32_t>(idat_length));
  PutBe32(end, libdeflate_crc32(0, p + 37, idat_length + 4));
  end += 4;
  static constexpr unsigned char kEnd[12] = {0,   0,   0,    0,    'I',  'E',
                                             'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  std::memcpy(end, kEnd, 12);
  end += 12;
  return std::vector<unsigned char>(p, end);
}

}  // namespace decant::sensors::png
