// Each class of bad file a hostile probe found (issue 18, part 3), refused the documented way:
// an InputError that names the file and the field and says what was expected, before anything
// large is allocated. More than the probe's one example per class, so that the class is mended.
#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/base/staged_output.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/geometry/mesh_io.h"
#include "decant/sensors/image_file.h"
#include "decant/sim/config.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// A PNG whose IHDR claims width x height; the pixel data is absent (a bomb needs none).
std::string PngHeader(std::uint32_t width, std::uint32_t height) {
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\0\0\0\x0dIHDR", 8);
  for (std::uint32_t v : {width, height})
    for (int s = 24; s >= 0; s -= 8)
      png += static_cast<char>((v >> s) & 0xFF);
  png += std::string("\x08\x00\x00\x00\x00", 5);
  return png;
}

// A valid recording's meta.json (written by SequenceWriter) with one field replaced.
nlohmann::json ValidMeta() {
  dataset::SequenceMeta m;
  m.container_id = "tan_mug";
  m.rgb.name = "rgb";
  m.depth.name = "depth";
  m.thermal.name = "thermal";
  m.rgb.intrinsics = {32, 24, 30.0, 30.0, 15.5, 11.5};
  m.depth.intrinsics = m.rgb.intrinsics;
  m.thermal.intrinsics = {32, 26, 35.0, 35.0, 15.5, 12.5};
  m.initial_volume_ml = 350;
  m.target_ml = 150;
  return m.ToJson();
}

void ExpectMetaRefused(const nlohmann::json& meta, const std::string& field,
                       const std::string& why = "") {
  SCOPED_TRACE(meta.dump().substr(0, 200));
  EXPECT_THROW_WITH(dataset::SequenceMeta::FromJson(meta, "sequence meta 'x/meta.json'"),
                    InputError, "x/meta.json", field.c_str(), why.c_str());
}

TEST(HostileInput, IntegersThatDoNotFitAreRefusedNotWrapped) {
  auto m = ValidMeta();
  m["format_version"] = 4294967297ull;  // 2^32 + 1: would read as 1
  ExpectMetaRefused(m, "format_version");
  m = ValidMeta();
  m["cameras"]["rgb"]["width"] = 4294967936ull;  // would read as 640
  ExpectMetaRefused(m, "width");
  m = ValidMeta();
  m["cameras"]["thermal"]["height"] = -4294966784ll;  // would read as 512
  ExpectMetaRefused(m, "height");
  for (const char* seed : {"-1", "18446744073709551616", "1.5"}) {
    m = ValidMeta();
    m["seed"] = nlohmann::json::parse(seed);
    ExpectMetaRefused(m, "seed");
  }
  // The same guard for every integer a JsonFields reads, and for JSON read outside it.
  const nlohmann::json j = {{"n", 2147483648ll}, {"k", -2147483649ll}};
  const JsonFields f(j, "test 'j.json'");
  EXPECT_THROW_WITH(f.Integer("n"), InputError, "j.json", "'n'", "2147483648");
  EXPECT_THROW_WITH(f.Integer("k"), InputError, "'k'");
  EXPECT_THROW_WITH(CheckedInt(j["n"], "model 'm.json'", "classes", 2, 1000), InputError,
                    "'classes'", "[2, 1000]");
  EXPECT_EQ(CheckedInt(nlohmann::json(100), "m", "classes", 2, 1000), 100);
}

TEST(HostileInput, ImplausibleNumbersAreRefusedWithTheirRange) {
  auto m = ValidMeta();
  m["cameras"]["thermal"]["kelvin_per_count"] = 1e308;
  ExpectMetaRefused(m, "kelvin_per_count", "(0, 10]");
  m = ValidMeta();
  m["initial_volume_ml"] = 1e308;
  ExpectMetaRefused(m, "initial_volume_ml", "10000");
  m = ValidMeta();
  m["cameras"]["depth"]["depth_unit_m"] = 5.0;
  ExpectMetaRefused(m, "depth_unit_m");
  m = ValidMeta();
  m["cameras"]["thermal"]["offset_kelvin"] = -1e6;
  ExpectMetaRefused(m, "offset_kelvin");
  // Camera poses: all zeros, a scaled rotation, a pose on the Moon.
  m = ValidMeta();
  m["cameras"]["rgb"]["X_WC"] = std::vector<double>(16, 0.0);
  ExpectMetaRefused(m, "cameras.rgb.X_WC");
  m = ValidMeta();
  m["cameras"]["depth"]["X_WC"] = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  ExpectMetaRefused(m, "cameras.depth.X_WC", "orthonormal");
  m = ValidMeta();
  m["cameras"]["thermal"]["X_WC"] = {1, 0, 0, 3.8e8, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  ExpectMetaRefused(m, "cameras.thermal.X_WC", "100 m");
  // A number beyond a double's range in the file itself.
  TempDir tmp;
  Write(tmp / "huge.json", R"({"x": 1e999})");
  EXPECT_THROW_WITH(ReadJsonFile(tmp / "huge.json", "test"), InputError, "huge.json",
                    "not valid JSON");
}

TEST(HostileInput, ASimConfigIsBoundedToWhatTheRigCouldBe) {
  TempDir tmp;
  auto refused = [&](const std::string& json, const std::string& why) {
    Write(tmp / "sim.json", json);
    EXPECT_THROW_WITH(sim::SimConfig::Load((tmp / "sim.json").string()), InputError, why.c_str());
  };
  refused(R"({"liquid": {"water_temperature_c": -300}})", "water_temperature_c");
  refused(R"({"thermal": {"room_temperature_c": 5000}})", "room_temperature_c");
  refused(R"({"rig": {"camera_eye_W": [0.1, 0.2, 0.3], "camera_look_at_W": [0.1, 0.2, 0.3]}})",
          "apart");
  refused(R"({"rig": {"rgb": {"width": 8192, "height": 8192, "fx": 500, "fy": 500,
                              "cx": 4096, "cy": 4096}}})",
          "2048");
  refused(R"({"rig": {"frame_rate_hz": 1e999}})", "not valid JSON");
}

TEST(HostileInput, ASequenceNamesOnlyFilesInsideItself) {
  for (const char* name : {"../../../../etc/passwd", "/etc", "calib/../../x.yaml"}) {
    auto m = ValidMeta();
    m["calibration"] = name;
    ExpectMetaRefused(m, "calibration", "outside the sequence");
    m = ValidMeta();
    m["truth"]["target_mesh"] = name;
    ExpectMetaRefused(m, "truth.target_mesh", "outside the sequence");
  }
  auto m = ValidMeta();
  m["calibration"] = "calibration.yaml";
  EXPECT_NO_THROW(dataset::SequenceMeta::FromJson(m, "meta"));
  EXPECT_THROW_WITH(dataset::FileInSequence("/data/seq", "../other/x.obj", "truth.target_mesh"),
                    InputError, "/data/seq", "truth.target_mesh");
  EXPECT_EQ(dataset::FileInSequence("/data/seq", "target_mesh.obj", "f"),
            fs::path("/data/seq/target_mesh.obj"));
}

TEST(HostileInput, ADirectoryWhereAFileShouldBeIsRefused) {
  TempDir tmp;
  fs::create_directories(tmp / "a" / "meta.json");
  EXPECT_THROW_WITH(dataset::SequenceReader(tmp / "a"), InputError, "meta.json", "not a file");
  Write(tmp / "b" / "meta.json", ValidMeta().dump());
  fs::create_directories(tmp / "b" / "frames.csv");
  EXPECT_THROW_WITH(dataset::SequenceReader(tmp / "b"), InputError, "frames.csv", "not a file");
  fs::create_directories(tmp / "c" / "container.json");
  EXPECT_THROW_WITH(geometry::ReadContainerDefinition(tmp / "c"), InputError, "container.json");
}

TEST(HostileInput, ResourceBombsAreRefusedBeforeTheyAreAllocated) {
  TempDir tmp;
  // A 20000 x 20000 PNG (1.2 GB decoded), and a JPEG that claims 60000 x 60000.
  Write(tmp / "bomb.png", PngHeader(20000, 20000));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW_WITH(sensors::ReadImage(tmp / "bomb.png", cv::IMREAD_UNCHANGED, "label"), InputError,
                    "bomb.png", "20000x20000");
  // SOI, SOF0 (length 17, 8-bit), height 0xEA60, width 0xEA60, 3 components.
  std::string jpeg("\xFF\xD8\xFF\xC0\x00\x11\x08\xEA\x60\xEA\x60\x03", 12);
  jpeg += std::string(16, '\0');
  Write(tmp / "bomb.jpg", jpeg);
  EXPECT_THROW_WITH(sensors::ReadImage(tmp / "bomb.jpg", cv::IMREAD_COLOR, "RGB view"), InputError,
                    "60000x60000");
  // The same file as a label in a sequence, and as a frame of one: refused by the same check.
  Write(tmp / "seq" / "labels" / "000000.png", PngHeader(20000, 20000));
  EXPECT_THROW_WITH(dataset::LabelLayer(tmp / "seq").Original(0), InputError, "20000x20000");
  // A 198-byte PLY whose header claims 10^9 vertices.
  Write(tmp / "bomb.ply",
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
        "vertex_indices\nend_header\n" +
            std::string(64, '\0'));
  EXPECT_THROW_WITH(geometry::LoadMesh(tmp / "bomb.ply"), InputError, "bomb.ply", "PLY header");
  // ... and an ASCII one that claims 10^7 faces after 3 vertices.
  Write(tmp / "faces.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 10000000\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_THROW_WITH(geometry::LoadMesh(tmp / "faces.ply"), InputError, "PLY header");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  // A mesh with more triangles than a container needs is refused with what to do about it.
  geometry::MeshLoadOptions few;
  few.max_triangles = 8;
  EXPECT_THROW_WITH(geometry::LoadMesh(testing::TestDataDir() / "ycb" / "mug.obj", few), InputError,
                    "more than 8 triangles", "decimate");
}

TEST(HostileInput, OneLabelCheckForEveryReader) {
  TempDir tmp;
  Write(tmp / "meta.json", ValidMeta().dump());  // 32 x 24 RGB
  const cv::Mat good(24, 32, CV_8UC1, cv::Scalar(255));
  fs::create_directories(tmp / "labels");
  sensors::WriteImage(tmp / "labels" / "000000.png", good);
  sensors::WriteImage(tmp / "labels" / "000001.png", cv::Mat(24, 32, CV_16UC1, cv::Scalar(0)));
  sensors::WriteImage(tmp / "labels" / "000002.png", cv::Mat(24, 32, CV_8UC3, cv::Scalar(0, 0, 0)));
  sensors::WriteImage(tmp / "labels" / "000003.png", cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)));
  const dataset::LabelLayer layer(tmp.path());
  EXPECT_EQ(layer.Original(0).size(), cv::Size(32, 24));
  EXPECT_THROW_WITH(layer.Original(1), InputError, "000001.png", "16-bit", "8-bit single-channel");
  EXPECT_THROW_WITH(layer.Original(2), InputError, "000002.png", "3 channel");
  EXPECT_THROW_WITH(layer.Original(3), InputError, "000003.png", "100x100", "expected 32x24");
  // The free function the groundtruth pipeline and the panels use says the same.
  EXPECT_THROW_WITH(dataset::ReadLabel(tmp / "labels" / "000003.png", {32, 24}), InputError,
                    "expected 32x24");
}

TEST(HostileInput, ImagesAreWrittenWholeInAFormatTheExtensionNames) {
  TempDir tmp;
  const cv::Mat img(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_THROW_WITH(sensors::WriteImage(tmp / "sheet.xyz", img), InputError, "sheet.xyz", ".png");
  EXPECT_THROW_WITH(sensors::WriteImage(tmp / "noext", img), InputError, "noext");
  EXPECT_FALSE(fs::exists(tmp / "sheet.xyz"));
  sensors::WriteImage(tmp / "ok.png", img);
  EXPECT_EQ(sensors::ReadImage(tmp / "ok.png", cv::IMREAD_COLOR, "ok").at<cv::Vec3b>(0, 0),
            cv::Vec3b(1, 2, 3));
}

TEST(HostileInput, StagedOutputsAppearWholeOrNotAtAll) {
  TempDir tmp;
  Write(tmp / "old" / "000000.png", "old");
  {
    StagedOutputs staged(/*overwrite=*/true);
    const fs::path dir = staged.Add(tmp / "old");
    const fs::path file = staged.Add(tmp / "volumes.csv");
    EXPECT_EQ(file.extension(), ".csv");  // writers choose the format by it
    Write(dir / "000001.png", "new");
    Write(file, "a,b\n");
    // A failure before Commit: nothing new appears, the old output is untouched.
  }
  EXPECT_TRUE(fs::exists(tmp / "old" / "000000.png"));
  EXPECT_FALSE(fs::exists(tmp / "old" / "000001.png"));
  EXPECT_FALSE(fs::exists(tmp / "volumes.csv"));
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);
  {
    StagedOutputs staged(true);
    Write(staged.Add(tmp / "old") / "000001.png", "new");
    staged.Commit();
  }
  EXPECT_FALSE(fs::exists(tmp / "old" / "000000.png"));  // replaced, never mixed
  EXPECT_TRUE(fs::exists(tmp / "old" / "000001.png"));
  StagedOutputs refuse(/*overwrite=*/false);
  EXPECT_THROW_WITH(refuse.Add(tmp / "old"), InputError, "already exists", "--overwrite");
}

TEST(HostileInput, AnchorsAreVolumesAPourCouldHave) {
  TempDir tmp;
  Write(tmp / "labels_edited" / "scale_anchors.csv", "index,scale_ml\n10,1e308\n");
  EXPECT_THROW_WITH(dataset::LabelLayer(tmp.path()).ScaleAnchors(), InputError, "scale_anchors.csv",
                    "row 2", "[0, 10000]");
  dataset::LabelLayer layer(tmp.path());
  EXPECT_THROW(layer.SaveScaleAnchors({{3, 2e4}}, "test"), InputError);
}

}  // namespace
}  // namespace decant
