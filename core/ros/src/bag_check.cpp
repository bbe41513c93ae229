#include "bag_check.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include "decant/base/error.h"
#include "decant/base/json_file.h"

// The rosbag 2.0 format (wiki.ros.org/Bags/Format/2.0): after the 13-byte magic line, records of
// [header length][header: fields of [length]name=value][data length][data], little-endian. The
// record's "op" field says what it is; chunks hold message and connection records, compressed.
namespace decant::ros_backend {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 30;

enum Op : std::uint8_t {
  kMessageData = 0x02,
  kBagHeader = 0x03,
  kIndexData = 0x04,
  kChunk = 0x05,
  kChunkInfo = 0x06,
  kConnection = 0x07,
};

// Bounded little-endian reads from bytes that start at `base` in the file (or the chunk).
class Cursor {
 public:
  Cursor(std::string_view bytes, std::string where, std::uint64_t base = 0)
      : bytes_(bytes), where_(std::move(where)), base_(base) {}

  bool done() const { return pos_ >= bytes_.size(); }
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return bytes_.size() - pos_; }

  std::string_view Take(std::uint64_t n, const char* what) {
    if (n > left())
      Fail(std::string(what) + " of " + std::to_string(n) + " bytes runs past the end (" +
           std::to_string(left()) + " left)");
    const std::string_view s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::uint32_t U32(const char* what) {
    std::uint32_t v = 0;
    std::memcpy(&v, Take(4, what).data(), 4);  // little-endian, as the format and x86
    return v;
  }
  std::uint8_t U8(const char* what) { return static_cast<std::uint8_t>(Take(1, what)[0]); }

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(where_ + " at byte " + std::to_string(base_ + pos_) + ": " + message);
  }

 private:
  std::string_view bytes_;
  std::string where_;
  std::uint64_t base_ = 0;  // where `bytes_` starts in the file (or the chunk)
  std::size_t pos_ = 0;
};

using Fields = std::map<std::string, std::string_view, std::less<>>;

Fields ReadFields(std::string_view header, const std::string& where) {
  Cursor c(header, where);
  Fields fields;
  while (!c.done()) {
    const std::string_view field = c.Take(c.U32("a field's length"), "a field");
    const auto eq = field.find('=');
    if (eq == std::string_view::npos) c.Fail("a header field without '='");
    fields.emplace(std::string(field.substr(0, eq)), field.substr(eq + 1));
  }
  return fields;
}

template <typename T>
T FixedField(const Fields& fields, std::string_view name, const std::string& where) {
  const auto it = fields.find(name);
  if (it == fields.end() || it->second.size() != sizeof(T))
    throw InputError(where + ": expected a " + std::to_string(sizeof(T)) + "-byte field '" +
                     std::string(name) + "'");
  T v{};
  std::memcpy(&v, it->second.data(), sizeof(T));
  return v;
}

struct Record {
  std::uint64_t start = 0;  // byte offset in the file or chunk
  std::uint8_t op = 0;
  Fields fields;
  std::string_view data;
};

Record ReadRecord(Cursor& c, std::uint64_t base, const std::string& where) {
  Record r;
  r.start = base + c.pos();
  const std::string here = where + " (record at byte " + std::to_string(r.start) + ")";
  r.fields = ReadFields(c.Take(c.U32("a record's header length"), "a record's header"), here);
  r.op = FixedField<std::uint8_t>(r.fields, "op", here);
  r.data = c.Take(c.U32("a record's data length"), "a record's data");
  return r;
}

// A chunk's records, uncompressed; returns the offsets of its message records.
std::set<std::uint32_t> CheckChunk(const Record& chunk, const std::string& where) {
  const std::string here = where + " (chunk at byte " + std::to_string(chunk.start) + ")";
  const auto size = FixedField<std::uint32_t>(chunk.fields, "size", here);
  const auto compression = chunk.fields.find("compression");
  if (compression == chunk.fields.end()) throw InputError(here + ": no 'compression' field");
  if (size > kMaxChunkBytes)
    throw InputError(here + ": " + std::to_string(size) + " bytes uncompressed; at most " +
                     std::to_string(kMaxChunkBytes));
  std::string_view records;
  std::unique_ptr<char[]> buffer;
  if (compression->second == "none") {
    if (size != chunk.data.size())
      throw InputError(here + ": says " + std::to_string(size) + " bytes but holds " +
                       std::to_string(chunk.data.size()));
    records = chunk.data;
  } else {
    buffer.reset(new char[size]);  // uninitialised: the decompressor fills it
    unsigned int out = size;
    std::string input(chunk.data);
    int ok = 0;
    if (compression->second == "bz2") {
      ok = BZ2_bzBuffToBuffDecompress(buffer.get(), &out, input.data(),
                                      static_cast<unsigned>(input.size()), 0, 0) == BZ_OK;
    } else if (compression->second == "lz4") {
      ok = roslz4_buffToBuffDecompress(input.data(), static_cast<unsigned>(input.size()),
                                       buffer.get(), &out) == ROSLZ4_OK;
    } else {
      throw InputError(here + ": compression '" + std::string(compression->second) +
                       "'; expected none, bz2 or lz4");
    }
    if (!ok || out != size)
      throw InputError(here + ": its " + std::string(compression->second) +
                       " data does not decompress to the " + std::to_string(size) +
                       " bytes it says");
    records = std::string_view(buffer.get(), size);
  }
  std::set<std::uint32_t> messages;
  Cursor c(records, here);
  while (!c.done()) {
    const Record r = ReadRecord(c, 0, here);
    if (r.op == kMessageData) {
      messages.insert(static_cast<std::uint32_t>(r.start));
    } else if (r.op == kConnection) {
      (void)ReadFields(r.data, here);
    } else {
      throw InputError(here + ": a record of op " + std::to_string(r.op) +
                       " inside a chunk; expected message data (2) or a connection (7)");
    }
  }
  return messages;
}

}  // namespace

void CheckBagStructure(const fs::path& path) {
  const std::string where = "bag '" + path.string() + "'";
  const std::optional<std::string> read = ReadWholeFile(path);
  if (!read) throw InputError(where + ": cannot read");
  const std::string& bytes = *read;
  if (std::string_view(bytes).substr(0, kMagic.size()) != kMagic)
    throw InputError(where + ": not a rosbag 2.0 file (its first line is not '#ROSBAG V2.0')");
  const std::uint64_t base = kMagic.size();
  Cursor c(std::string_view(bytes).substr(kMagic.size()), where, base);
  std::vector<Record> records;
  std::map<std::uint64_t, std::size_t> index_after_chunk;  // chunk start -> index records after it
  std::set<std::uint32_t> chunk_messages;                  // of the chunk before
  std::uint64_t last_chunk = 0;
  while (!c.done()) {
    Record r = ReadRecord(c, base, where);
    const std::string here = where + " (record at byte " + std::to_string(r.start) + ")";
    if (records.empty() && r.op != kBagHeader)
      throw InputError(here + ": the first record is not the bag header (op 3)");
    switch (r.op) {
      case kBagHeader:
        if (!records.empty()) throw InputError(here + ": a second bag header");
        if (r.fields.count("encryptor"))
          throw InputError(here + ": an encrypted bag; decrypt it first (rosbag decrypt)");
        break;
      case kChunk:
        chunk_messages = CheckChunk(r, where);
        last_chunk = r.start;
        index_after_chunk[r.start] = 0;
        break;
      case kIndexData: {
        if (FixedField<std::uint32_t>(r.fields, "ver", here) != 1)
          throw InputError(here + ": index version; expected 1");
        (void)FixedField<std::uint32_t>(r.fields, "conn", here);
        const auto count = FixedField<std::uint32_t>(r.fields, "count", here);
        if (index_after_chunk.empty()) throw InputError(here + ": an index before any chunk");
        if (std::uint64_t{count} * 12 != r.data.size())
          throw InputError(here + ": " + std::to_string(count) + " entries need " +
                           std::to_string(std::uint64_t{count} * 12) + " bytes; it holds " +
                           std::to_string(r.data.size()));
        for (std::uint32_t k = 0; k < count; ++k) {
          std::uint32_t offset = 0;
          std::memcpy(&offset, r.data.data() + 12 * k + 8, 4);
          if (!chunk_messages.count(offset))
            throw InputError(here + ": entry " + std::to_string(k) + " points at byte " +
                             std::to_string(offset) + " of its chunk, where no message starts");
        }
        ++index_after_chunk[last_chunk];
        break;
      }
      case kChunkInfo:
      case kConnection:
        break;  // checked against the bag header below
      default:
        throw InputError(here + ": op " + std::to_string(r.op) + "; expected 3 to 7");
    }
    records.push_back(std::move(r));
  }
  if (records.empty()) throw InputError(where + ": no bag header record");
  // The index: conn_count connection records from index_pos, then chunk_count chunk infos, each
  // naming a chunk that is followed by as many index records as the connections it counts.
  const Record& header = records.front();
  const std::string here = where + " (bag header)";
  const auto index_pos = FixedField<std::uint64_t>(header.fields, "index_pos", here);
  const auto conn_count = FixedField<std::uint32_t>(header.fields, "conn_count", here);
  const auto chunk_count = FixedField<std::uint32_t>(header.fields, "chunk_count", here);
  if (index_pos == 0) throw InputError(here + ": not indexed; run 'rosbag reindex' on it first");
  std::size_t k = 0;
  while (k < records.size() && records[k].start != index_pos)
    ++k;
  if (k == records.size())
    throw InputError(here + ": its index_pos " + std::to_string(index_pos) +
                     " is not the start of a record");
  if (records.size() - k < std::uint64_t{conn_count} + chunk_count)
    throw InputError(here + ": says " + std::to_string(conn_count) + " connections and " +
                     std::to_string(chunk_count) + " chunks; its index holds " +
                     std::to_string(records.size() - k) + " records");
  for (std::uint32_t i = 0; i < conn_count; ++i, ++k) {
    const Record& r = records[k];
    const std::string at = where + " (record at byte " + std::to_string(r.start) + ")";
    if (r.op != kConnection) throw InputError(at + ": expected connection " + std::to_string(i));
    (void)FixedField<std::uint32_t>(r.fields, "conn", at);
    const Fields info = ReadFields(r.data, at);
    for (const char* name : {"type", "md5sum", "message_definition"})
      if (!info.count(name)) throw InputError(at + ": the connection has no '" + name + "'");
  }
  for (std::uint32_t i = 0; i < chunk_count; ++i, ++k) {
    const Record& r = records[k];
    const std::string at = where + " (record at byte " + std::to_string(r.start) + ")";
    if (r.op != kChunkInfo) throw InputError(at + ": expected chunk info " + std::to_string(i));
    if (FixedField<std::uint32_t>(r.fields, "ver", at) != 1)
      throw InputError(at + ": chunk info version; expected 1");
    const auto chunk = index_after_chunk.find(FixedField<std::uint64_t>(r.fields, "chunk_pos", at));
    if (chunk == index_after_chunk.end())
      throw InputError(at + ": its chunk_pos is not the start of a chunk");
    const auto count = FixedField<std::uint32_t>(r.fields, "count", at);
    if (std::uint64_t{count} * 8 != r.data.size() || count > chunk->second)
      throw InputError(at + ": counts " + std::to_string(count) + " connections in " +
                       std::to_string(r.data.size()) + " bytes; its chunk has " +
                       std::to_string(chunk->second) + " index records after it");
  }
}

namespace {

// One message's bytes, in ROS's serialisation: fixed fields, and strings and arrays as a 32-bit
// count then their elements.
class Message {
 public:
  Message(std::string_view bytes, const std::string& where) : c_(bytes, where) {}
  void Skip(std::size_t n) { (void)c_.Take(n, "a field"); }
  void String() { (void)c_.Take(c_.U32("a string's length"), "a string"); }
  void Array(std::size_t element_bytes) {
    (void)c_.Take(std::uint64_t{c_.U32("an array's length")} * element_bytes, "an array");
  }
  void StringArray() {
    const std::uint32_t n = c_.U32("an array's length");
    if (n > c_.left() / 4) c_.Fail(std::to_string(n) + " strings cannot fit in what is left");
    for (std::uint32_t i = 0; i < n; ++i)
      String();
  }
  void Header() {
    Skip(12);  // seq, stamp
    String();  // frame_id
  }

 private:
  Cursor c_;
};

}  // namespace

void CheckSerialisedMessage(std::string_view type, std::string_view bytes,
                            const std::string& where) {
  Message m(bytes, where + " (a " + std::string(type) + ")");
  if (type == "sensor_msgs/Image") {
    m.Header();
    m.Skip(8);  // height, width
    m.String();
    m.Skip(5);  // is_bigendian, step
    m.Array(1);
  } else if (type == "sensor_msgs/JointState") {
    m.Header();
    m.StringArray();
    for (int i = 0; i < 3; ++i)  // position, velocity, effort
      m.Array(8);
  } else if (type == "std_msgs/Float64") {
    m.Skip(8);
  } else if (type == "std_msgs/String") {
    m.String();
  }
}

}  // namespace decant::ros_backend
