// decant-cli as a user runs it: the JSON contract and exit statuses of DESIGN.md.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "decant/geometry/container.h"
#include "support/cli_runner.h"
#include "support/synthetic_meshes.h"
#include "support/test_support.h"

namespace decant {
namespace {

using Result = testing::CliResult;
using testing::RunCli;

nlohmann::json Json(const Result& r) {
  // Exactly one JSON object: parse must consume all of stdout.
  return nlohmann::json::parse(r.out);
}

TEST(Cli, ContainersListsTheFourBuiltIns) {
  const Result r = RunCli("containers --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = Json(r);
  ASSERT_EQ(j["containers"].size(), 4u);
  for (const auto& c : j["containers"]) {
    for (const char* key : {"id", "name", "capacity_ml", "rim_height_m", "mesh"}) {
      EXPECT_TRUE(c.contains(key)) << key;
    }
    EXPECT_GT(c["capacity_ml"].get<double>(), 300.0);
  }
}

TEST(Cli, FillRoundTripsVolumeAndHeight) {
  const Result by_volume = RunCli("geometry fill --container tan_mug --volume-ml 200 --json");
  ASSERT_EQ(by_volume.status, 0);
  const auto v = Json(by_volume);
  EXPECT_DOUBLE_EQ(v["volume_ml"].get<double>(), 200.0);
  const double h = v["height_m"].get<double>();
  EXPECT_GT(h, 0.008);
  EXPECT_LT(h, v["rim_height_m"].get<double>());
  const Result by_height =
      RunCli("geometry fill --container tan_mug --height-m " + std::to_string(h) + " --json");
  ASSERT_EQ(by_height.status, 0);
  EXPECT_NEAR(Json(by_height)["volume_ml"].get<double>(), 200.0, 0.01);
}

TEST(Cli, FillAboveCapacityIsBadInput) {
  const Result r = RunCli("geometry fill --container small_bowl --volume-ml 5000 --json");
  EXPECT_EQ(r.status, 3);
  // With --json a failure is still one JSON object on stdout, naming what went wrong.
  const auto j = Json(r);
  EXPECT_EQ(j["error"]["status"], 3);
  EXPECT_EQ(j["error"]["kind"], "bad input");
  EXPECT_NE(j["error"]["message"].get<std::string>().find("5000"), std::string::npos) << j.dump();
}

TEST(Cli, AUsageErrorWithJsonIsAnObjectToo) {
  const Result r = RunCli("geometry fill --container tan_mug --volume-ml abc --json");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(Json(r)["error"]["kind"], "usage");
}

TEST(Cli, UnsignedOptionsRefuseNegativeAndOverflowingNumbers) {
  // strtoull would read both as 2^64 - 1.
  for (const char* seed : {"-1", "18446744073709551616", "1e3"}) {
    const Result r = RunCli(std::string("sim record --container tan_mug --initial-ml 300 ") +
                            "--target-ml 100 --seconds 0.1 --out unused --json --seed " + seed);
    EXPECT_EQ(r.status, 2) << seed;
    EXPECT_NE(Json(r)["error"]["message"].get<std::string>().find(
                  "not an integer in [0, 18446744073709551615]"),
              std::string::npos)
        << r.out;
  }
}

TEST(Cli, AnImageOutputWithAnUnknownExtensionIsBadInput) {
  const Result r = RunCli("geometry export --container tan_mug --out solid.xyz");
  EXPECT_EQ(r.status, 3);
}

TEST(Cli, UsageErrorsAreStatusTwo) {
  EXPECT_EQ(RunCli("geometry fill --container tan_mug --json").status,
            2);  // neither volume nor height
  EXPECT_EQ(RunCli("geometry fill --container tan_mug --mesh x.obj --volume-ml 1").status, 2);
  EXPECT_EQ(RunCli("no-such-command").status, 2);
  EXPECT_EQ(RunCli("").status, 2);
  EXPECT_EQ(RunCli("containers --help").status, 0);
  EXPECT_EQ(RunCli("geometry fill --help").status, 0);
}

TEST(Cli, UnknownContainerAndMissingMeshAreBadInput) {
  EXPECT_EQ(RunCli("geometry fill --container teapot --volume-ml 10").status, 3);
  EXPECT_EQ(RunCli("geometry fill --mesh /nonexistent.obj --volume-ml 10").status, 3);
}

TEST(Cli, FillWorksOnAnUnseenMeshInMillimetresYUp) {
  testing::TempDir dir;
  geometry::TriangleMesh cup = testing::SolidCup(64, 0.04, 0.045, 0.006, 0.09);
  const double capacity_ml = testing::PolygonArea(64, 0.04) * 0.084 * 1e6;
  for (auto& v : cup.vertices)
    v = Eigen::Vector3d(v.x(), v.z(), -v.y()) * 1000.0;
  geometry::SaveMesh(dir / "cup.stl", cup);
  EXPECT_EQ(RunCli("geometry fill --mesh " + (dir / "cup.stl").string() + " --volume-ml 10").status,
            3);
  const Result r = RunCli("geometry fill --mesh " + (dir / "cup.stl").string() +
                          " --scale 0.001 --up y --volume-ml 100 --json");
  ASSERT_EQ(r.status, 0);
  const auto j = Json(r);
  EXPECT_NEAR(j["capacity_ml"].get<double>(), capacity_ml, 1e-3 * capacity_ml);
  EXPECT_NEAR(j["height_m"].get<double>(), 0.006 + 100e-6 / testing::PolygonArea(64, 0.04), 1e-4);
}

TEST(Cli, FillOnRealScansGivesPlausibleCapacity) {
  const Result r =
      RunCli("geometry fill --mesh " + (testing::TestDataDir() / "ycb" / "mug.obj").string() +
             " --volume-ml 100 --json");
  ASSERT_EQ(r.status, 0);
  const auto j = Json(r);
  EXPECT_GT(j["capacity_ml"].get<double>(), 200.0);
  EXPECT_FALSE(j["repairs"].empty());
}

TEST(Cli, ExportWritesAMeshThatFillReadsBack) {
  testing::TempDir dir;
  const auto out = (dir / "bowl.ply").string();
  ASSERT_EQ(RunCli("geometry export --container small_bowl --out " + out + " --json").status, 0);
  const auto container =
      Json(RunCli("geometry fill --container small_bowl --volume-ml 100 --json"));
  const auto exported = Json(RunCli("geometry fill --mesh " + out + " --volume-ml 100 --json"));
  EXPECT_NEAR(exported["capacity_ml"].get<double>(), container["capacity_ml"].get<double>(),
              1e-3 * container["capacity_ml"].get<double>());
  EXPECT_NEAR(exported["height_m"].get<double>(), container["height_m"].get<double>(), 1e-4);
}

// A shape of one's own: a folder with a container.json is a container for `geometry`, and its
// mesh holds what its profile says (the straight cylinder of tests/data/shapes: r 41 mm, 92 mm of
// inside height, 96 sides); a missing output folder is named.
TEST(Cli, AShapeOfOnesOwnExportsToAMeshThatHoldsWhatItsProfileSays) {
  testing::TempDir dir;
  const std::string shape = (testing::TestDataDir() / "shapes" / "cylinder").string() + "/";
  const auto out = (dir / "cylinder.stl").string();
  const auto exported =
      Json(RunCli("geometry export --container " + shape + " --out " + out + " --json"));
  EXPECT_EQ(exported["container"], "cylinder");
  const double capacity_ml = testing::PolygonArea(96, 0.041) * 0.092 * 1e6;
  EXPECT_NEAR(exported["capacity_ml"].get<double>(), capacity_ml, 1e-3 * capacity_ml);
  const auto filled = Json(RunCli("geometry fill --mesh " + out + " --volume-ml 300 --json"));
  EXPECT_NEAR(filled["capacity_ml"].get<double>(), capacity_ml, 1e-3 * capacity_ml);
  EXPECT_NEAR(filled["height_m"].get<double>(), 0.006 + 300e-6 / testing::PolygonArea(96, 0.041),
              1e-4);
  // A folder without a definition is named.
  const Result none =
      RunCli("geometry fill --container " + dir.path().string() + "/ --volume-ml 10 --json");
  EXPECT_EQ(none.status, 3);
  EXPECT_NE(none.out.find("container.json"), std::string::npos) << none.out;
  const Result nowhere = RunCli("geometry export --container " + shape + " --out " +
                                (dir / "no" / "such" / "c.stl").string() + " --json");
  EXPECT_EQ(nowhere.status, 3);
  EXPECT_NE(nowhere.out.find("does not exist"), std::string::npos) << nowhere.out;
}

// --roughen-mm: a scan-like copy of a shape for training detectors, which loads back as a
// container holding about what the smooth one holds; seeded; refused beside --cavity-out and
// past 2 mm.
TEST(Cli, ARoughenedExportIsAContainerThatHoldsAboutTheSame) {
  testing::TempDir dir;
  const std::string shape = (testing::TestDataDir() / "shapes" / "cylinder").string() + "/";
  const auto rough = [&](const std::string& name, const std::string& extra) {
    return RunCli("geometry export --container " + shape + " --out " + (dir / name).string() +
                  " --roughen-mm 0.3 " + extra + " --json");
  };
  const Result a = rough("a.stl", "--roughen-seed 4");
  ASSERT_EQ(a.status, 0) << a.out;
  const auto j = Json(a);
  EXPECT_EQ(j["roughened"]["sigma_mm"], 0.3);
  EXPECT_GT(j["triangles"].get<int>(), 960 * 16 - 1) << "subdivided: 960 triangles, split twice";
  const auto filled =
      Json(RunCli("geometry fill --mesh " + (dir / "a.stl").string() + " --volume-ml 300 --json"));
  EXPECT_NEAR(filled["capacity_ml"].get<double>(), j["capacity_ml"].get<double>(), 1e-6)
      << "the roughened file's capacity is reported";
  const double smooth_ml = testing::PolygonArea(96, 0.041) * 0.092 * 1e6;
  EXPECT_NEAR(j["capacity_ml"].get<double>(), smooth_ml, 0.02 * smooth_ml);
  EXPECT_NE(j["capacity_ml"].get<double>(), smooth_ml);
  ASSERT_EQ(rough("b.stl", "--roughen-seed 4").status, 0);
  ASSERT_EQ(rough("c.stl", "--roughen-seed 5").status, 0);
  const auto bytes = [&](const std::string& name) { return testing::ReadBytes(dir / name); };
  EXPECT_EQ(bytes("a.stl"), bytes("b.stl"));
  EXPECT_NE(bytes("a.stl"), bytes("c.stl"));
  EXPECT_EQ(rough("d.stl", "--cavity-out " + (dir / "cavity.stl").string()).status, 2);
  EXPECT_EQ(RunCli("geometry export --container " + shape + " --out " + (dir / "g.stl").string() +
                   " --roughen-seed 4")
                .status,
            2)
      << "a seed without the noise it seeds";
  const Result loud = RunCli("geometry export --container " + shape + " --out " +
                             (dir / "e.stl").string() + " --roughen-mm 3 --json");
  EXPECT_EQ(loud.status, 3);
  EXPECT_NE(loud.out.find("expected 0 to 2 mm"), std::string::npos) << loud.out;
  // A handled mug at 0.4 mm, seed 10: its noisy rim leaves no closed cavity. Refused, saying what
  // to change, and no file is left to pour into.
  const std::string mug = (testing::TestDataDir() / "shapes" / "handled_mug").string() + "/";
  const Result broken =
      RunCli("geometry export --container " + mug + " --out " + (dir / "f.obj").string() +
             " --roughen-mm 0.4 --roughen-seed 10 --json");
  EXPECT_EQ(broken.status, 3) << broken.out;
  EXPECT_NE(broken.out.find("try another --roughen-seed"), std::string::npos) << broken.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "f.obj"));
}

// scripts/random-containers.py (the random shapes detector-lstm-ft4 trains on) writes definitions
// that Decant reads and meshes, each holding what its name says (the script's own frustum sum,
// within the 96-facet polygon's shortfall), and the same seed writes the same files.
TEST(Cli, RandomContainersAreContainersOfTheCapacityTheyState) {
  testing::TempDir dir;
  const std::string script =
      (testing::TestDataDir().parent_path().parent_path() / "scripts" / "random-containers.py")
          .string();
  const auto make = [&](const std::string& out, int seed, const std::string& extra = "") {
    const std::string command = "python3 " + script + " --count 6 --seed " + std::to_string(seed) +
                                extra + " --out " + (dir / out).string() + " > /dev/null";
    return std::system(command.c_str());
  };
  ASSERT_EQ(make("a", 3), 0);
  ASSERT_EQ(make("b", 3), 0);
  ASSERT_EQ(make("c", 4), 0);
  ASSERT_EQ(make("wells", 5, " --floors well"), 0);
  EXPECT_NE(make("none", 5, " --floors stepped 2> /dev/null"), 0) << "an unknown floor is refused";
  // Each shape of `set` is read and meshed by Decant and holds what its name says.
  const auto expect_capacity_as_stated = [&](const std::string& set, const std::string& name) {
    const geometry::ContainerDefinition d = geometry::ReadContainerDefinition(dir / set / name);
    const Result r = RunCli("geometry export --container " + (dir / set / name).string() +
                            " --out " + (dir / (set + name + ".stl")).string() + " --json");
    ASSERT_EQ(r.status, 0) << name << ": " << r.out;
    const double capacity = Json(r)["capacity_ml"].get<double>();
    const std::size_t at = d.name.rfind(", ");
    const double stated = std::stod(d.name.substr(at + 2));
    EXPECT_GE(stated, 380.0) << d.name;
    EXPECT_LE(stated, 800.0) << d.name;
    EXPECT_NEAR(capacity, stated, 0.01 * stated) << d.name;
    EXPECT_LT(capacity, stated + 1.0) << d.name << ": a polygon holds less than its circle";
  };
  int handles = 0;
  for (int i = 0; i < 6; ++i) {
    const std::string name = "shape_000" + std::to_string(i);
    const auto file = [&](const std::string& set) {
      return testing::ReadBytes(dir / set / name / "container.json");
    };
    EXPECT_EQ(file("a"), file("b")) << name;
    EXPECT_NE(file("a"), file("c")) << name;
    const geometry::ContainerDefinition d = geometry::ReadContainerDefinition(dir / "a" / name);
    ASSERT_TRUE(d.profile.has_value()) << name;
    handles += d.profile->handle.has_value();
    expect_capacity_as_stated("a", name);
    // A well: its floor, a near-vertical wall up from it, then a ledge out to the wider wall.
    const geometry::ContainerDefinition w = geometry::ReadContainerDefinition(dir / "wells" / name);
    ASSERT_TRUE(w.profile.has_value()) << name;
    const auto& inner = w.profile->inner;
    ASSERT_GE(inner.size(), 4u) << w.name;
    EXPECT_THAT(w.name, ::testing::HasSubstr("well floor"));
    EXPECT_GT(inner[1][0], 0.009) << w.name << ": the well is about a centimetre deep or more";
    EXPECT_LE(inner[1][1], 1.08 * inner[0][1] + 2e-5) << w.name << ": its wall near vertical";
    EXPECT_GT(inner[2][1], 1.2 * inner[1][1]) << w.name << ": the ledge reaches out";
    EXPECT_LT(inner[2][0] - inner[1][0], 0.0041) << w.name << ": the ledge near flat";
    expect_capacity_as_stated("wells", name);
  }
  EXPECT_GT(handles, 0) << "about half have a handle";
  EXPECT_LT(handles, 6);
}

// The paper's protocol refuses a container too small for its smallest target, before pouring.
TEST(Cli, TheProtocolRefusesAContainerTooSmallForItsTargets) {
  testing::TempDir dir;
  geometry::SaveMesh(dir / "thimble.stl", testing::SolidCup(32, 0.02, 0.024, 0.004, 0.05));
  const Result r = RunCli(
      "bench pours --protocol paper --seed 7 --pours-per-container 1 "
      "--container-mesh " +
      (dir / "thimble.stl").string() + " --out " + (dir / "out").string() + " --json");
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.out.find("needs 115"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace decant
