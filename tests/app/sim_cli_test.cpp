// decant-cli sim and dataset, as a user runs them.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <map>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/dataset/sequence.h"
#include "decant/geometry/mesh_io.h"
#include "decant/sensors/image_file.h"
#include "support/cli_runner.h"
#include "support/test_support.h"

namespace decant {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

TEST(SimCli, RecordWritesAValidSequenceWithTruth) {
  testing::TempDir dir;
  const auto out = dir / "pour";
  const auto r = RunCli(
      "sim record --container redgray_mug --initial-ml 350 --target-ml 150 --seconds 1 --seed 4 "
      "--out " +
      out.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"].get<int>(), 30);
  for (const char* key : {"frames", "final_target_ml", "spilled_ml", "seconds_wall"})
    EXPECT_TRUE(j.contains(key)) << key;
  const auto info = nlohmann::json::parse(RunCli("dataset info " + out.string() + " --json").out);
  EXPECT_EQ(info["frames"].get<int>(), 30);
  EXPECT_EQ(info["source"], "sim");
  EXPECT_EQ(info["container"], "redgray_mug");
  EXPECT_TRUE(info["has_truth"].get<bool>());
  EXPECT_NEAR(info["seconds"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(RunCli("dataset check " + out.string()).status, 0);
  // Volume is conserved in every recorded row.
  const dataset::SequenceReader reader(out);
  EXPECT_EQ(reader.meta().software_version.rfind("decant ", 0), 0u);
  EXPECT_FALSE(reader.meta().container_mesh_hash.empty());
  for (const auto& rec : reader.records()) {
    ASSERT_TRUE(rec.truth.has_value());
    const auto& t = *rec.truth;
    EXPECT_NEAR(t.source_ml + t.in_flight_ml + t.target_ml + t.spilled_ml, 350.0, 0.1);
  }
}

TEST(SimCli, SameSeedSameBytes) {
  testing::TempDir dir;
  const std::string common =
      "sim record --container small_bowl --initial-ml 400 --target-ml 200 --seconds 0.5 --out ";
  ASSERT_EQ(RunCli(common + (dir / "a").string() + " --seed 9").status, 0);
  ASSERT_EQ(RunCli(common + (dir / "b").string() + " --seed 9").status, 0);
  ASSERT_EQ(RunCli(common + (dir / "c").string() + " --seed 10").status, 0);
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "a")) {
    if (!entry.is_regular_file()) continue;
    const auto rel = fs::relative(entry.path(), dir / "a");
    ASSERT_EQ(testing::ReadBytes(entry.path()), testing::ReadBytes(dir / "b" / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 60);
  EXPECT_NE(testing::ReadBytes(dir / "a" / "rgb" / "000010.png"),
            testing::ReadBytes(dir / "c" / "rgb" / "000010.png"));
}

TEST(SimCli, KilledRecordingStaysReadable) {
  testing::TempDir dir;
  const auto out = dir / "killed";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string cli = DECANT_CLI_PATH;
    freopen("/dev/null", "w", stderr);
    execl(cli.c_str(), cli.c_str(), "sim", "record", "--container", "tan_mug", "--initial-ml",
          "350", "--target-ml", "150", "--seconds", "20", "--seed", "2", "--out", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it mid-recording, once some frames are down.
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fs::exists(out / "frames.csv") && fs::file_size(out / "frames.csv") > 600) break;
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto check = RunCli("dataset check " + out.string() + " --json");
  ASSERT_EQ(check.status, 0) << check.out;
  const int frames = nlohmann::json::parse(check.out)["frames"].get<int>();
  EXPECT_GT(frames, 3);
  EXPECT_LT(frames, 600);
}

// Noise-free storage (the default) and noisy storage read back the same frames, bit for bit, and
// the noise-free one is much smaller.
TEST(SimCli, NoiseFreeAndNoisyStorageReadTheSame) {
  testing::TempDir dir;
  const std::string common =
      "sim record --container tan_mug --initial-ml 350 --target-ml 150 --seconds 0.5 --seed 12 "
      "--json --out ";
  const auto clean = RunCli(common + (dir / "clean").string());
  const auto noisy = RunCli(common + (dir / "noisy").string() + " --store-noise");
  ASSERT_EQ(clean.status, 0);
  ASSERT_EQ(noisy.status, 0);
  const dataset::SequenceReader a(dir / "clean"), b(dir / "noisy");
  ASSERT_TRUE(a.meta().sensor_noise.has_value());
  ASSERT_FALSE(b.meta().sensor_noise.has_value());
  ASSERT_EQ(a.frame_count(), 15);
  ASSERT_EQ(b.frame_count(), 15);
  for (int i = 0; i < a.frame_count(); ++i) {
    const sensors::Frame fa = a.ReadFrame(i), fb = b.ReadFrame(i);
    ASSERT_EQ(cv::norm(fa.rgb, fb.rgb, cv::NORM_INF), 0.0) << i;
    ASSERT_EQ(cv::norm(fa.depth_mm, fb.depth_mm, cv::NORM_INF), 0.0) << i;
    ASSERT_EQ(cv::norm(fa.thermal, fb.thermal, cv::NORM_INF), 0.0) << i;
    ASSERT_EQ(cv::norm(fa.truth_mask, fb.truth_mask, cv::NORM_INF), 0.0) << i;
  }
  // The noise is there: the stored noise-free image differs from what is read.
  const cv::Mat stored =
      sensors::ReadImage(dir / "clean" / "rgb" / "000007.png", cv::IMREAD_COLOR, "rgb");
  EXPECT_GT(cv::norm(stored, a.ReadFrame(7).rgb, cv::NORM_L1) / stored.total(), 1.0);
  const auto bytes_clean = nlohmann::json::parse(clean.out)["bytes"].get<double>();
  const auto bytes_noisy = nlohmann::json::parse(noisy.out)["bytes"].get<double>();
  EXPECT_LT(bytes_clean * 3.0, bytes_noisy);
}

// The paper's preset, killed mid-run and run again: the finished sequences are kept (not
// rewritten), the unfinished one is made again, and the result is what an uninterrupted run makes.
TEST(SimCli, PaperDatasetResumesAfterAKill) {
  testing::TempDir dir;
  const auto killed = dir / "killed";
  const std::string cli = DECANT_CLI_PATH;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    freopen("/dev/null", "w", stderr);
    execl(cli.c_str(), cli.c_str(), "sim", "dataset", "--preset", "paper", "--sequences", "4",
          "--seconds", "1.5", "--seed", "3", "--out", killed.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once the first sequence is listed and the second is under way.
  auto listed = [&] {
    try {
      std::ifstream in(killed / "dataset.json");
      return nlohmann::json::parse(in)["sequences"].size();
    } catch (...) {
      return std::size_t{0};
    }
  };
  for (int i = 0; i < 600 && !(listed() >= 1 && fs::exists(killed / "seq_0001" / "frames.csv"));
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "finished before it could be killed";
  const std::size_t kept = listed();
  ASSERT_GE(kept, 1u);
  ASSERT_LT(kept, 4u);
  // The finished ones (two are made at once, so not always the first) and when they were written.
  std::map<std::string, fs::file_time_type> written;
  {
    std::ifstream in(killed / "dataset.json");
    for (const auto& e : nlohmann::json::parse(in)["sequences"]) {
      const std::string name = e["sequence"];
      written[name] = fs::last_write_time(killed / name / "meta.json");
    }
  }

  const std::string args = " --preset paper --sequences 4 --seconds 1.5 --seed 3 --json --out ";
  const auto resumed = RunCli("sim dataset" + args + killed.string());
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  const auto j = nlohmann::json::parse(resumed.out);
  EXPECT_EQ(j["sequences"].get<int>(), 4);
  EXPECT_EQ(j["resumed"].get<std::size_t>(), kept);
  EXPECT_EQ(j["frames"].get<int>(), 4 * 45);
  EXPECT_GT(j["bytes"].get<double>(), 0.0);
  for (const auto& [name, when] : written)
    EXPECT_EQ(fs::last_write_time(killed / name / "meta.json"), when) << name << " was made again";

  const auto whole = dir / "whole";
  ASSERT_EQ(RunCli("sim dataset" + args + whole.string()).status, 0);
  std::ifstream a_in(killed / "dataset.json"), b_in(whole / "dataset.json");
  const auto a = nlohmann::json::parse(a_in), b = nlohmann::json::parse(b_in);
  EXPECT_TRUE(a["complete"].get<bool>());
  EXPECT_EQ(a["recipe"], b["recipe"]);
  EXPECT_EQ(a["sequences"], b["sequences"]);
  EXPECT_EQ(a["recipe"]["target_ml"].get<double>(), 250.0);
  EXPECT_EQ(a["test"].size(), 1u);  // a quarter of 4
  EXPECT_EQ(a["train"].size(), 3u);
  for (const auto& s : a["sequences"]) {
    const double initial = s["initial_ml"].get<double>();
    EXPECT_TRUE(initial == 300 || initial == 350 || initial == 400);
    EXPECT_EQ(s["target_ml"].get<double>(), 250.0);
    const std::string name = s["sequence"];
    for (const char* f : {"frames.csv", "rgb/000044.png", "thermal/000020.png"})
      EXPECT_EQ(testing::ReadBytes(killed / name / f), testing::ReadBytes(whole / name / f))
          << name << "/" << f;
  }
  // Another recipe in the same directory is refused, naming why.
  EXPECT_EQ(RunCli("sim dataset --preset paper --sequences 5 --seconds 1.5 --seed 3 --out " +
                   killed.string())
                .status,
            3);
}

TEST(SimCli, BadInputIsStatusThree) {
  testing::TempDir dir;
  EXPECT_EQ(
      RunCli("sim record --container teapot --initial-ml 350 --target-ml 150 --seed 1 --out " +
             (dir / "x").string())
          .status,
      3);
  EXPECT_EQ(
      RunCli("sim record --container tan_mug --initial-ml 5000 --target-ml 150 --seed 1 --out " +
             (dir / "x").string())
          .status,
      3);
  EXPECT_EQ(
      RunCli("sim record --container tan_mug --initial-ml 350 --target-ml 150 --seed 1").status, 2);
  EXPECT_EQ(RunCli("dataset info /nonexistent").status, 3);
  EXPECT_EQ(RunCli("dataset check /nonexistent").status, 3);
  testing::WriteText(dir / "bad.json", R"({"liquid": {"nope": 1}})");
  EXPECT_EQ(RunCli("sim config --config " + (dir / "bad.json").string()).status, 3);
}

TEST(SimCli, RecordWorksOnAnUnseenContainerMesh) {
  testing::TempDir dir;
  const auto out = dir / "ycb";
  const auto r = RunCli(
      "sim record --container-mesh " + (testing::TestDataDir() / "ycb" / "mug.obj").string() +
      " --initial-ml 350 --target-ml 150 --seconds 0.3 --seed 1 --out " + out.string() + " --json");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(RunCli("dataset check " + out.string()).status, 0);
  // The mesh travels with the recording, named inside it: moved elsewhere, the sequence still
  // finds its container, and never reads the path the recorder was given.
  const auto meta = nlohmann::json::parse(std::ifstream(out / "meta.json"));
  EXPECT_EQ(meta["truth"]["target_mesh"], "target_mesh.obj");
  EXPECT_TRUE(std::filesystem::is_regular_file(out / "target_mesh.obj"));
  const auto moved = dir / "moved";
  std::filesystem::rename(out, moved);
  EXPECT_EQ(RunCli("locate " + moved.string() + " --json").status, 0);
  // An image asked for in a format nobody writes is bad input (3), not an internal error.
  const auto preview = RunCli("dataset preview " + moved.string() + " --out sheet.xyz --json");
  EXPECT_EQ(preview.status, 3);
  EXPECT_NE(
      nlohmann::json::parse(preview.out)["error"]["message"].get<std::string>().find("sheet.xyz"),
      std::string::npos);
}

// A mesh in millimetres, recorded with --scale 0.001: the sequence says how its mesh was read,
// so what reads it back (locate, label, detect, estimate) sees the container that was poured
// into, not one a thousand times its size.
TEST(SimCli, AMeshInMillimetresIsReadBackAtTheScaleItWasRecordedAt) {
  testing::TempDir dir;
  geometry::TriangleMesh mug = geometry::LoadMesh(testing::TestDataDir() / "ycb" / "mug.obj").mesh;
  for (auto& v : mug.vertices)
    v *= 1000.0;
  geometry::SaveMesh(dir / "mug_mm.stl", mug);
  const auto out = dir / "mm";
  ASSERT_EQ(RunCli("sim record --container-mesh " + (dir / "mug_mm.stl").string() +
                   " --scale 0.001 --initial-ml 350 --target-ml 150 --seconds 0.3 --seed 1 --out " +
                   out.string() + " --json")
                .status,
            0);
  auto meta = nlohmann::json::parse(std::ifstream(out / "meta.json"));
  EXPECT_EQ(meta["truth"]["target_mesh_load"]["scale"], 0.001);
  EXPECT_EQ(meta["truth"]["target_mesh_load"]["up"], "z");
  const auto located = RunCli("locate " + out.string() + " --json");
  ASSERT_EQ(located.status, 0) << located.out;
  const auto found = nlohmann::json::parse(located.out);
  EXPECT_EQ(found["status"], "ok") << located.out;
  EXPECT_GT(found["container_region_iou"].get<double>(), 0.9) << located.out;
  // Without the field (a sequence from before it), the file is read as it is: here, a mug a
  // thousand times too big, refused with what to add.
  meta["truth"].erase("target_mesh_load");
  std::ofstream(out / "meta.json") << meta.dump();
  const auto old = RunCli("locate " + out.string() + " --json");
  EXPECT_EQ(old.status, 3);
  EXPECT_NE(old.out.find("truth.target_mesh_load"), std::string::npos) << old.out;
  // A malformed field is refused, named.
  meta["truth"]["target_mesh_load"] = {{"scale", -1.0}, {"up", "x"}};
  std::ofstream(out / "meta.json") << meta.dump();
  const auto bad = RunCli("locate " + out.string() + " --json");
  EXPECT_EQ(bad.status, 3);
  EXPECT_NE(bad.out.find("truth.target_mesh_load = "), std::string::npos) << bad.out;
}

TEST(SimCli, CalibrationViewsComeWithTheTrueMapping) {
  testing::TempDir dir;
  const auto out = dir / "cal";
  ASSERT_EQ(RunCli("sim calibration --views 3 --seed 1 --out " + out.string() + " --json").status,
            0);
  for (const char* f : {"rgb/0000.png", "rgb/0002.png", "thermal/0000.png", "thermal/0002.png",
                        "true_mapping.yaml"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  cv::FileStorage fs((out / "true_mapping.yaml").string(), cv::FileStorage::READ);
  cv::Mat H;
  fs["H_thermal_to_rgb"] >> H;
  ASSERT_EQ(H.rows, 3);
  ASSERT_EQ(H.cols, 3);
  // Mostly a shift (the thermal camera sits above the RGB one), near identity in scale.
  EXPECT_NEAR(H.at<double>(2, 2), 1.0, 1e-6);
  EXPECT_GT(std::abs(H.at<double>(1, 2)), 5.0);
}

TEST(SimCli, DatasetHasThePapersDistribution) {
  testing::TempDir dir;
  const auto r = RunCli("sim dataset --sequences 3 --seconds 0.2 --seed 5 --out " +
                        (dir / "ds").string() + " --json");
  ASSERT_EQ(r.status, 0);
  std::ifstream in(dir / "ds" / "dataset.json");
  const auto index = nlohmann::json::parse(in);
  ASSERT_EQ(index["sequences"].size(), 3u);
  std::set<std::string> containers;
  for (const auto& s : index["sequences"]) {
    containers.insert(s["container"].get<std::string>());
    const double initial = s["initial_ml"].get<double>();
    EXPECT_TRUE(initial == 300 || initial == 350 || initial == 400);
    EXPECT_LE(s["target_ml"].get<double>(), initial - 100.0);
    EXPECT_EQ(
        RunCli("dataset check " + (dir / "ds" / s["sequence"].get<std::string>()).string()).status,
        0);
  }
  EXPECT_EQ(containers.size(), 3u);
  // `dataset list` finds the same sequences, each with its container and volumes.
  const auto list = RunCli("dataset list " + (dir / "ds").string() + " --json");
  ASSERT_EQ(list.status, 0) << list.out;
  const auto listed = nlohmann::json::parse(list.out);
  ASSERT_TRUE(listed.is_object()) << list.out;  // one object, as every --json output
  EXPECT_EQ(listed["unreadable"], 0);
  const auto& rows = listed["sequences"];
  ASSERT_EQ(rows.size(), 3u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["sequence"], index["sequences"][i]["sequence"]);
    EXPECT_EQ(rows[i]["container"], index["sequences"][i]["container"]);
    EXPECT_EQ(rows[i]["initial_ml"], index["sequences"][i]["initial_ml"]);
    EXPECT_EQ(rows[i]["labels"], "none");
    EXPECT_FALSE(rows[i]["ground_truth"].get<bool>());
  }
  EXPECT_EQ(RunCli("dataset list /nonexistent").status, 3);
}

}  // namespace
}  // namespace decant
