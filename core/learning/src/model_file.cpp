#include "model_file.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/learning/detector_net.h"
#include "decant/learning/volume_net.h"

namespace decant::learning {

namespace fs = std::filesystem;

nlohmann::json ReadModelJson(const fs::path& dir, const std::string& kind) {
  const fs::path meta = dir / "model.json";
  if (!fs::is_regular_file(meta))
    throw InputError("model '" + dir.string() + "': no model.json (not a model directory)");
  nlohmann::json j = ReadJsonFile(meta, kind + " model");
  if (!j.is_object()) throw InputError("'" + meta.string() + "': expected a JSON object");
  const JsonFields fields(j, "'" + meta.string() + "'");
  if (fields.String("kind", "") != kind)
    throw InputError("'" + meta.string() + "': field 'kind' is not \"" + kind + "\"");
  const int version = fields.Integer("format_version", 0);
  if (version != kModelFormatVersion)
    throw InputError("'" + meta.string() + "': format_version " + std::to_string(version) +
                     "; this Decant reads version " + std::to_string(kModelFormatVersion));
  return j;
}

const char* ToString(DetectorArch arch) {
  switch (arch) {
    case DetectorArch::kLstm:
      return "lstm";
    case DetectorArch::kCnn:
      return "cnn";
    case DetectorArch::kMultiFrame:
      return "mf";
  }
  return "?";
}

DetectorArch DetectorArchFromString(const std::string& name) {
  for (DetectorArch a : {DetectorArch::kLstm, DetectorArch::kCnn, DetectorArch::kMultiFrame})
    if (name == ToString(a)) return a;
  throw InputError("detector architecture '" + name + "': expected lstm, cnn or mf");
}

void DetectorConfig::Validate() const {
  if (input_size_px < 32 || input_size_px > 512 || input_size_px % 8 != 0)
    throw InputError("input_size_px = " + std::to_string(input_size_px) +
                     ": expected a multiple of 8 in [32, 512]");
  if (window < 2 || window > 32)
    throw InputError("window = " + std::to_string(window) + ": expected [2, 32]");
}

nlohmann::json DetectorConfig::ToJson() const {
  return {{"arch", ToString(arch)}, {"input_size_px", input_size_px}, {"window", window}};
}

DetectorConfig DetectorConfig::FromJson(const nlohmann::json& j, const std::string& where) {
  DetectorConfig c;
  try {
    c.arch = DetectorArchFromString(j.at("arch").get<std::string>());
    c.input_size_px = CheckedInt(j.at("input_size_px"), where, "input_size_px");
    if (j.contains("window")) c.window = CheckedInt(j["window"], where, "window");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  try {
    c.Validate();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return c;
}

const char* ToString(VolumeArch arch) {
  switch (arch) {
    case VolumeArch::kCnn:
      return "cnn";
    case VolumeArch::kMultiFrame:
      return "mf";
    case VolumeArch::kLstm:
      return "lstm";
  }
  return "?";
}

VolumeArch VolumeArchFromString(const std::string& name) {
  for (VolumeArch a : {VolumeArch::kCnn, VolumeArch::kMultiFrame, VolumeArch::kLstm})
    if (name == ToString(a)) return a;
  throw InputError("volume network architecture '" + name + "': expected cnn, mf or lstm");
}

const char* ToString(VolumeInputs inputs) {
  switch (inputs) {
    case VolumeInputs::kDetection:
      return "det";
    case VolumeInputs::kDetectionRgb:
      return "rgb";
    case VolumeInputs::kDetectionDepth:
      return "depth";
  }
  return "?";
}

VolumeInputs VolumeInputsFromString(const std::string& name) {
  // The spellings ("det+rgb") and the short ones in the variants' names.
  if (name == "det") return VolumeInputs::kDetection;
  if (name == "rgb" || name == "det+rgb") return VolumeInputs::kDetectionRgb;
  if (name == "depth" || name == "det+depth") return VolumeInputs::kDetectionDepth;
  throw InputError("volume network inputs '" + name + "': expected det, det+rgb or det+depth");
}

int Channels(VolumeInputs inputs) {
  switch (inputs) {
    case VolumeInputs::kDetection:
      return 1;
    case VolumeInputs::kDetectionRgb:
      return 4;
    case VolumeInputs::kDetectionDepth:
      return 2;
  }
  return 1;
}

std::string VolumeNetConfig::Name() const {
  return std::string(ToString(arch)) + "-" + ToString(inputs);
}

int VolumeNetConfig::ClassOf(double volume_ml) const {
  if (!std::isfinite(volume_ml)) return 0;
  return std::clamp(static_cast<int>(std::floor(volume_ml / class_width_ml())), 0, classes - 1);
}

void VolumeNetConfig::Validate() const {
  if (input_size_px < 32 || input_size_px > 256 || input_size_px % 8 != 0)
    throw InputError("input_size_px = " + std::to_string(input_size_px) +
                     ": expected a multiple of 8 in [32, 256]");
  if (window < 2 || window > 32)
    throw InputError("window = " + std::to_string(window) + ": expected [2, 32]");
  if (window_stride < 1 || window_stride > 16)
    throw InputError("window_stride = " + std::to_string(window_stride) + ": expected [1, 16]");
  if (classes < 10 || classes > 400)
    throw InputError("classes = " + std::to_string(classes) + ": expected [10, 400]");
  if (!(max_ml > 0.0 && max_ml <= 5000.0))
    throw InputError("max_ml = " + std::to_string(max_ml) + ": expected (0, 5000]");
}

nlohmann::json VolumeNetConfig::ToJson() const {
  nlohmann::json j = {{"arch", ToString(arch)},
                      {"inputs", ToString(inputs)},
                      {"input_size_px", input_size_px},
                      {"classes", classes},
                      {"max_ml", max_ml}};
  if (arch == VolumeArch::kMultiFrame) {
    j["window"] = window;
    j["window_stride"] = window_stride;
  }
  return j;
}

VolumeNetConfig VolumeNetConfig::FromJson(const nlohmann::json& j, const std::string& where) {
  VolumeNetConfig c;
  try {
    c.arch = VolumeArchFromString(j.at("arch").get<std::string>());
    c.inputs = VolumeInputsFromString(j.at("inputs").get<std::string>());
    c.input_size_px = CheckedInt(j.at("input_size_px"), where, "input_size_px");
    c.classes = CheckedInt(j.at("classes"), where, "classes");
    c.max_ml = j.at("max_ml").get<double>();
    if (j.contains("window")) c.window = CheckedInt(j["window"], where, "window");
    if (j.contains("window_stride"))
      c.window_stride = CheckedInt(j["window_stride"], where, "window_stride");
    c.Validate();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return c;
}

std::vector<std::vector<double>> ReadConfusion(const nlohmann::json& j, int classes,
                                               const std::string& where) {
  std::vector<std::vector<double>> confusion;
  if (!j.contains("confusion")) return confusion;
  try {
    confusion = j.at("confusion").get<std::vector<std::vector<double>>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": field 'confusion': " + e.what());
  }
  const auto k = static_cast<std::size_t>(classes);
  bool ok = confusion.size() == k;
  for (const auto& row : confusion) {
    ok = ok && row.size() == k;
    for (double v : row)
      ok = ok && std::isfinite(v) && v >= 0.0;
  }
  if (!ok)
    throw InputError(where + ": field 'confusion': expected " + std::to_string(k) + "x" +
                     std::to_string(k) + " finite, non-negative counts");
  return confusion;
}

namespace {

// Little-endian fields of a zip archive (APPNOTE.TXT), read within the file's bytes.
class ZipBytes {
 public:
  ZipBytes(const std::string& bytes, std::string where) : b_(bytes), where_(std::move(where)) {}
  std::uint64_t Get(std::uint64_t at, int width, const char* what) const {
    if (at > b_.size() || width > static_cast<int>(b_.size() - at)) Fail(what, at, "past the end");
    std::uint64_t v = 0;
    for (int k = width - 1; k >= 0; --k)
      v = (v << 8) | static_cast<unsigned char>(b_[at + k]);
    return v;
  }
  void Expect(bool ok, const char* what, std::uint64_t at, const std::string& why) const {
    if (!ok) Fail(what, at, why);
  }
  [[noreturn]] void Fail(const char* what, std::uint64_t at, const std::string& why) const {
    throw InputError(where_ + ": not a whole weights archive (" + what + " at byte " +
                     std::to_string(at) + ": " + why +
                     "); the file is damaged or cut short: copy or train the model again");
  }
  std::size_t size() const { return b_.size(); }
  const char* data() const { return b_.data(); }

 private:
  const std::string& b_;
  std::string where_;
};

constexpr std::uint64_t kMaxWeightsBytes = std::uint64_t{2} << 30;

// The CRC-32 of a deflated entry's bytes once inflated (torch::save deflates its TorchScript
// source files); fails unless they inflate to exactly `usize` bytes.
std::uint64_t InflatedCrc(const ZipBytes& z, std::uint64_t data, std::uint64_t csize,
                          std::uint64_t usize) {
  std::string out(usize, '\0');
  z_stream s{};
  if (inflateInit2(&s, -MAX_WBITS) != Z_OK) z.Fail("entry data", data, "zlib would not start");
  s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(z.data() + data));
  s.avail_in = static_cast<uInt>(csize);
  s.next_out = reinterpret_cast<Bytef*>(out.data());
  s.avail_out = static_cast<uInt>(usize);
  const int rc = inflate(&s, Z_FINISH);
  const auto produced = s.total_out;
  inflateEnd(&s);
  z.Expect(rc == Z_STREAM_END && produced == usize, "entry data", data,
           "its deflated bytes do not inflate to the " + std::to_string(usize) + " recorded");
  return crc32(0L, reinterpret_cast<const Bytef*>(out.data()), static_cast<uInt>(usize));
}

}  // namespace

std::string ReadWeightsArchive(const std::filesystem::path& path) {
  const std::string where = "'" + path.string() + "'";
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(where + ": cannot read: " + ec.message());
  if (file_size > kMaxWeightsBytes)
    throw InputError(where + ": " + std::to_string(file_size) + " bytes; at most 2 GiB");
  const std::string bytes = ReadWholeFile(path).value_or(std::string());
  if (bytes.size() != file_size) throw InputError(where + ": cannot read it whole");
  const ZipBytes z(bytes, where);
  // The end-of-central-directory record: the last 22 bytes, with no comment (torch::save).
  z.Expect(z.size() >= 22, "the archive", 0, "shorter than a zip's end record");
  const std::uint64_t eocd = z.size() - 22;
  z.Expect(z.Get(eocd, 4, "end record") == 0x06054b50, "end record", eocd, "no zip end record");
  const std::uint64_t entries = z.Get(eocd + 10, 2, "entry count");
  const std::uint64_t cd_size = z.Get(eocd + 12, 4, "central directory size");
  const std::uint64_t cd_offset = z.Get(eocd + 16, 4, "central directory offset");
  z.Expect(entries > 0 && entries == z.Get(eocd + 8, 2, "entry count"), "end record", eocd,
           "entry counts disagree");
  z.Expect(cd_offset + cd_size <= eocd, "central directory", cd_offset, "runs past its end");
  // torch::save also writes a zip64 end record and its locator before it: they must agree.
  if (cd_offset + cd_size + 76 == eocd) {
    const std::uint64_t z64 = cd_offset + cd_size;
    z.Expect(z.Get(z64, 4, "zip64 end record") == 0x06064b50 &&
                 z.Get(z64 + 32, 8, "zip64 entry count") == entries &&
                 z.Get(z64 + 40, 8, "zip64 central directory size") == cd_size &&
                 z.Get(z64 + 48, 8, "zip64 central directory offset") == cd_offset,
             "zip64 end record", z64, "disagrees with the end record");
    z.Expect(z.Get(z64 + 56, 4, "zip64 locator") == 0x07064b50 &&
                 z.Get(z64 + 64, 8, "zip64 locator") == z64,
             "zip64 locator", z64 + 56, "does not point at the zip64 end record");
  } else {
    z.Expect(cd_offset + cd_size == eocd, "central directory", cd_offset,
             "does not end where the end record begins");
  }
  std::uint64_t at = cd_offset;
  for (std::uint64_t k = 0; k < entries; ++k) {
    z.Expect(z.Get(at, 4, "central entry") == 0x02014b50, "central entry", at, "no signature");
    const auto method = z.Get(at + 10, 2, "central entry");
    const auto crc = z.Get(at + 16, 4, "central entry");
    const auto csize = z.Get(at + 20, 4, "central entry");
    const auto usize = z.Get(at + 24, 4, "central entry");
    const auto name_len = z.Get(at + 28, 2, "central entry");
    const auto extra_len = z.Get(at + 30, 2, "central entry");
    const auto comment_len = z.Get(at + 32, 2, "central entry");
    const auto local = z.Get(at + 42, 4, "central entry");
    // Stored: its two sizes agree. Deflated (torch::save's code files, a few KB): deflate grows
    // at most 1032-fold, and such an entry is never near 256 MiB; a larger size is a damaged field.
    z.Expect(
        method == 0 || method == 8, "central entry", at,
        "compression method " + std::to_string(method) + "; expected stored (0) or deflate (8)");
    z.Expect(method == 8 ? usize <= std::min<std::uint64_t>(csize * 1032 + 64, 256u << 20)
                         : csize == usize,
             "central entry", at,
             "sizes " + std::to_string(csize) + " and " + std::to_string(usize) + " do not agree");
    const std::uint64_t name_at = at + 46;
    z.Expect(name_at + name_len <= cd_offset + cd_size, "central entry", at,
             "its name runs past the directory");
    // Its local header, then its data, all before the central directory.
    z.Expect(z.Get(local, 4, "local header") == 0x04034b50, "local header", local,
             "no signature where the directory says");
    const auto local_name_len = z.Get(local + 26, 2, "local header");
    const auto local_extra_len = z.Get(local + 28, 2, "local header");
    z.Expect(local_name_len == name_len && local + 30 + name_len <= z.size() &&
                 std::memcmp(z.data() + local + 30, z.data() + name_at, name_len) == 0,
             "local header", local, "its name differs from the directory's");
    const std::uint64_t data = local + 30 + local_name_len + local_extra_len;
    z.Expect(data + csize <= cd_offset, "entry data", data, "runs into the central directory");
    const auto actual = method == 0 ? crc32(0L, reinterpret_cast<const Bytef*>(z.data() + data),
                                            static_cast<uInt>(csize))
                                    : InflatedCrc(z, data, csize, usize);
    z.Expect(actual == crc, "entry data", data,
             "CRC-32 " + std::to_string(actual) + "; the directory records " + std::to_string(crc));
    at = name_at + name_len + extra_len + comment_len;
  }
  z.Expect(at == cd_offset + cd_size, "central directory", at, "holds more than its entries");
  return bytes;
}

}  // namespace decant::learning
