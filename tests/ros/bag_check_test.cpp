// import-bag's checks before rosbag reads a bag (ros/src/bag_check.h): real bags, plain and
// compressed, still import; a bag whose lengths or index lie is refused by name, never read.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "decant/base/error.h"
#include "decant/dataset/sequence.h"
#include "decant/ros/bag_io.h"
#include "support/test_support.h"

namespace decant::ros_backend {
namespace {

namespace fs = std::filesystem;
using testing::TestDataDir;

// The fuzz target's seeds: a 3-frame simulated pour at 32x24, exported, then compressed.
fs::path Seed(const std::string& name) {
  return TestDataDir().parent_path() / "fuzz" / "corpus" / "rosbag" / name;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void Write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

TEST(BagCheck, BagsPlainAndCompressedImportWhole) {
  for (const char* name : {"plain.bag", "bz2.bag", "lz4.bag"}) {
    testing::TempDir tmp;
    const auto r = ImportBag(Seed(name), tmp / "seq");
    EXPECT_EQ(r.frames, 3) << name;
    EXPECT_EQ(r.unmatched, 0) << name;
    EXPECT_EQ(dataset::SequenceReader(tmp / "seq").frame_count(), 3) << name;
  }
}

TEST(BagCheck, ABagWhoseLengthsOrIndexLieIsRefusedByNameAndWritesNothing) {
  testing::TempDir tmp;
  const std::string plain = Read(Seed("plain.bag"));
  ASSERT_GT(plain.size(), 4096u);
  auto refused = [&](const std::string& bytes, const char* expected) {
    const fs::path bag = tmp / "bad.bag";
    Write(bag, bytes);
    EXPECT_THROW_WITH(ImportBag(bag, tmp / "seq"), InputError, "bad.bag", expected);
    EXPECT_FALSE(fs::exists(tmp / "seq")) << expected;
  };
  // The fuzzer's find (rosbag allocated the 4 GB a connection record's header claimed); it was
  // crossed over from the bz2 seed, whose first chunk it also broke, which is what is found first.
  EXPECT_THROW_WITH(
      ImportBag(TestDataDir() / "fuzz" / "rosbag" / "oom-connection-header.bag", tmp / "seq"),
      InputError, "(chunk at byte 4117)", "does not decompress");
  refused("#ROSBAG V1.2\n" + plain.substr(13), "not a rosbag 2.0 file");
  refused(plain.substr(0, plain.size() / 2), "runs past the end");
  refused(plain.substr(0, 13), "no bag header record");
  // The bag header's index_pos, moved one byte off the index's first record.
  {
    std::string b = plain;
    const auto field = b.find("index_pos=");
    ASSERT_NE(field, std::string::npos);
    std::uint64_t pos = 0;
    std::memcpy(&pos, b.data() + field + 10, 8);
    ++pos;
    std::memcpy(b.data() + field + 10, &pos, 8);
    refused(b, "is not the start of a record");
  }
  // The first RGB image's data length, raised to 4 GB - 256: ROS would resize the array first.
  {
    std::string b = plain;
    // step (32 px x 3) then the data's length (32 x 24 x 3), little-endian
    const std::string lengths("\x60\x00\x00\x00\x00\x09\x00\x00", 8);
    const auto at = b.find(lengths);
    ASSERT_NE(at, std::string::npos);
    std::memcpy(b.data() + at + 4, "\x00\xff\xff\xff", 4);
    refused(b, "sensor_msgs/Image");
  }
}

}  // namespace
}  // namespace decant::ros_backend
