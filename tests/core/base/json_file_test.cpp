// Whole files, written through a temporary and a rename: the file holds the new bytes or the old
// ones, never part of either, and no temporary stays behind; every refusal names the file.
#include "decant/base/json_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

int Entries(const fs::path& dir) {
  return static_cast<int>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(WriteFileAtomically, WritesAndReplacesWholeAndLeavesNoTemporary) {
  TempDir tmp;
  const std::string binary("a\0b\xff\n", 5);
  WriteFileAtomically(tmp / "f.bin", binary);
  EXPECT_EQ(testing::ReadBytes(tmp / "f.bin"), binary);
  WriteFileAtomically(tmp / "f.bin", "second");
  EXPECT_EQ(testing::ReadBytes(tmp / "f.bin"), "second");
  WriteFileAtomically(tmp / "empty", "");
  EXPECT_TRUE(fs::exists(tmp / "empty"));
  EXPECT_EQ(fs::file_size(tmp / "empty"), 0u);
  EXPECT_EQ(Entries(tmp.path()), 2);  // f.bin and empty; no .partial
}

TEST(WriteFileAtomically, AFailedWriteNamesTheFileAndKeepsWhatItHeld) {
  TempDir tmp;
  // No such folder.
  const std::string nowhere = (tmp / "no" / "such" / "f.json").string();
  const std::string no_entry = std::strerror(ENOENT);
  EXPECT_THROW_WITH(WriteFileAtomically(nowhere, "x"), InputError, "cannot write", nowhere.c_str(),
                    no_entry.c_str());
  // The temporary cannot be made (a folder is in its way): the old file stays as it was.
  const std::string keep = (tmp / "keep.json").string();
  WriteFileAtomically(keep, "old");
  fs::create_directories(tmp / "keep.json.partial");
  EXPECT_THROW_WITH(WriteFileAtomically(keep, "new"), InputError, "cannot write", keep.c_str());
  EXPECT_EQ(testing::ReadBytes(tmp / "keep.json"), "old");
  fs::remove(tmp / "keep.json.partial");
  // The rename fails (a folder with something in it is where the file should go): the
  // temporary is removed.
  const std::string dir = (tmp / "dir.json").string();
  fs::create_directories(tmp / "dir.json" / "inside");
  EXPECT_THROW_WITH(WriteFileAtomically(dir, "x"), InputError, "cannot write", dir.c_str());
  EXPECT_FALSE(fs::exists(tmp / "dir.json.partial"));
  EXPECT_TRUE(fs::is_directory(tmp / "dir.json" / "inside"));
}

// A whole file, byte for byte at any size (nothing, one byte, a read's worth, a megabyte and a
// few, NULs and all), and one whose size says nothing (a /proc file); nothing where there is no
// file to read.
TEST(ReadWholeFile, ReadsEveryByteOrSaysItCannot) {
  TempDir tmp;
  for (const std::size_t size :
       {std::size_t{0}, std::size_t{1}, std::size_t{65536}, std::size_t{(1 << 20) + 3}}) {
    std::string bytes(size, '\0');
    for (std::size_t i = 0; i < size; ++i)
      bytes[i] = static_cast<char>((i * 131 + i / 7) & 0xFF);
    const fs::path file = tmp / ("f" + std::to_string(size));
    WriteFileAtomically(file, bytes);
    const std::optional<std::string> read = ReadWholeFile(file);
    ASSERT_TRUE(read.has_value()) << size;
    EXPECT_EQ(*read, bytes) << size;
  }
  const std::optional<std::string> status = ReadWholeFile("/proc/self/status");
  ASSERT_TRUE(status.has_value());
  EXPECT_NE(status->find("Name:"), std::string::npos);
  EXPECT_FALSE(ReadWholeFile(tmp / "missing").has_value());
  EXPECT_FALSE(ReadWholeFile(tmp.path()).has_value()) << "a directory";
}

TEST(WriteErrorText, SaysDiskFullPlainlyAndOtherwiseWhatErrnoSays) {
  for (int e : {ENOSPC, EDQUOT, EFBIG}) {
    EXPECT_EQ(WriteErrorText(e), std::string("disk full (") + std::strerror(e) + ")") << e;
  }
  EXPECT_EQ(WriteErrorText(EACCES), std::strerror(EACCES));
  EXPECT_EQ(WriteErrorText(EIO).find("disk full"), std::string::npos);
}

TEST(JsonFile, WritesIndentedByOneAndReadsBack) {
  TempDir tmp;
  const nlohmann::json j = {{"a", 1}, {"b", {true, nullptr, "x"}}};
  WriteJsonFile(tmp / "j.json", j);
  EXPECT_EQ(testing::ReadBytes(tmp / "j.json"), j.dump(1) + "\n");
  EXPECT_EQ(testing::ReadBytes(tmp / "j.json").substr(0, 3), "{\n ");
  EXPECT_EQ(ReadJsonFile(tmp / "j.json", "test"), j);
}

TEST(JsonFile, RefusesWhatItCannotReadNamingWhatAndWhere) {
  TempDir tmp;
  const fs::path missing = tmp / "missing.json";
  try {
    (void)ReadJsonFile(missing, "calibration");
    ADD_FAILURE() << "read a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "calibration '" + missing.string() + "': cannot open (no such file)");
  }
  const std::string dir = (tmp / "dir.json").string();
  fs::create_directories(dir);
  const std::string named = "meta '" + dir + "': cannot open (not a file)";
  EXPECT_THROW_WITH(ReadJsonFile(dir, "meta"), InputError, named.c_str());
  testing::WriteText(tmp / "bad.json", "{\"a\": 1,");
  EXPECT_THROW_WITH(ReadJsonFile(tmp / "bad.json", "sequence meta"), InputError, "sequence meta '",
                    "bad.json", "not valid JSON");
  testing::WriteText(tmp / "empty.json", "");
  EXPECT_THROW_WITH(ReadJsonFile(tmp / "empty.json", "meta"), InputError, "not valid JSON");
}

}  // namespace
}  // namespace decant
