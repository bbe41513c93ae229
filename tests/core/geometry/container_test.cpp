#include "decant/geometry/container.h"

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/geometry/frames.h"
#include "support/test_support.h"

namespace decant::geometry {
namespace {

using testing::TempDir;
using testing::WriteText;

std::vector<ContainerDefinition> BuiltIns() {
  return ReadContainerCatalog(testing::ResourceDir() / "containers");
}

TEST(ContainerCatalog, ShipsThePapersFourContainers) {
  std::vector<std::string> ids;
  for (const auto& d : BuiltIns())
    ids.push_back(d.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"redgray_mug", "small_bowl", "source_cup", "tan_mug"}));
}

TEST(ContainerCatalog, SizedLikeTheRealObjects) {
  for (auto& d : BuiltIns()) {
    const Container c(d);
    const double capacity = c.cavity().capacity_ml();
    SCOPED_TRACE(d.id);
    EXPECT_TRUE(CheckClosed(c.solid()).closed());
    EXPECT_GT(c.solid().SignedVolume(), 0.0);
    if (d.role == "target") {
      // The paper pours up to 300 ml into each target.
      EXPECT_GT(capacity, 330.0);
      EXPECT_LT(capacity, 550.0);
      EXPECT_GT(c.cavity().rim_height_m(), 0.05);
      EXPECT_LT(c.cavity().rim_height_m(), 0.13);
    } else {
      // The source starts with 300-400 ml and must not spill before it is tilted.
      EXPECT_GT(capacity, 500.0);
    }
  }
}

TEST(ContainerCatalog, GeneratedSolidAndItsCavityAgree) {
  // Oracle: the cavity found in the generated solid mesh by cutting matches the cavity generated
  // directly from the profile.
  for (auto& d : BuiltIns()) {
    SCOPED_TRACE(d.id);
    ASSERT_TRUE(d.profile.has_value());
    const Cavity direct = GenerateCavity(*d.profile);
    const Cavity found = Cavity::FromSolid(GenerateSolid(*d.profile));
    EXPECT_NEAR(found.rim_height_m(), direct.rim_height_m(), 2e-6);
    EXPECT_NEAR(found.capacity_ml(), direct.capacity_ml(), 1e-3 * direct.capacity_ml());
    for (double f : {0.1, 0.5, 0.9}) {
      const double h =
          direct.floor_height_m() + f * (direct.rim_height_m() - direct.floor_height_m());
      EXPECT_NEAR(found.VolumeAtHeightMl(h), direct.VolumeAtHeightMl(h),
                  1e-3 * direct.capacity_ml());
    }
    const Eigen::Vector3d tilted_up = Eigen::Vector3d(-0.5, 0.1, 0.86).normalized();
    EXPECT_NEAR(found.CapacityWhenTiltedMl(tilted_up), direct.CapacityWhenTiltedMl(tilted_up),
                2e-3 * direct.capacity_ml());
  }
}

TEST(ContainerCatalog, TiltingTheSourceCupLowersWhatItHolds) {
  for (auto& d : BuiltIns()) {
    if (d.id != "source_cup") continue;
    const Container cup(d);
    double last = cup.cavity().capacity_ml();
    for (int deg = 10; deg <= 90; deg += 10) {
      const double a = deg * M_PI / 180.0;
      const double held =
          cup.cavity().CapacityWhenTiltedMl(Eigen::Vector3d(-std::sin(a), 0, std::cos(a)));
      EXPECT_LT(held, last) << deg;
      last = held;
    }
    EXPECT_LT(last, 0.6 * cup.cavity().capacity_ml());
  }
}

TEST(ContainerCatalog, RealScannedMeshesGiveAPlausibleCapacity) {
  TempDir dir;
  for (const char* name : {"bowl", "mug"}) {
    SCOPED_TRACE(name);
    const auto sub = dir / name;
    std::filesystem::create_directories(sub);
    WriteText(sub / "container.json",
              std::string(R"({"id": "ycb_)") + name + R"(", "mesh": {"file": ")" +
                  (testing::TestDataDir() / "ycb" / (std::string(name) + ".obj")).string() +
                  R"("}})");
    const Container c(ReadContainerDefinition(sub));
    // YCB: the bowl holds about half a litre, the mug about a third of one.
    const double capacity = c.cavity().capacity_ml();
    if (std::string(name) == "bowl") {
      EXPECT_GT(capacity, 350.0);
      EXPECT_LT(capacity, 900.0);
    } else {
      EXPECT_GT(capacity, 200.0);
      EXPECT_LT(capacity, 500.0);
    }
    EXPECT_LT(c.cavity().rim_height_m(), c.solid().Bounds().max().z() + 1e-9);
    EXPECT_GT(c.cavity().rim_height_m(), 0.6 * c.solid().Bounds().max().z());
    EXPECT_FALSE(c.repairs().empty());  // pinch edges at least
  }
}

class BadDefinition : public ::testing::Test {
 protected:
  void Expect(const std::string& json, const std::string& part) {
    WriteText(dir_ / "container.json", json);
    EXPECT_THROW_WITH(ReadContainerDefinition(dir_.path()), InputError, part.c_str(),
                      "container.json");
  }
  TempDir dir_;
};

TEST_F(BadDefinition, MalformedJson) {
  Expect("{\"id\": ", "not valid JSON");
}
TEST_F(BadDefinition, MissingId) {
  Expect(R"({"profile": {"inner": [[0, 0.03], [0.1, 0.03]]}})", "field 'id'");
}
TEST_F(BadDefinition, BothForms) {
  Expect(
      R"({"id": "x", "mesh": {"file": "a.obj"}, "profile": {"inner": [[0, 0.03], [0.1, 0.03]]}})",
      "exactly one of");
}
TEST_F(BadDefinition, ProfileHeightsNotIncreasing) {
  Expect(R"({"id": "x", "profile": {"inner": [[0, 0.03], [0.1, 0.03], [0.05, 0.03]]}})",
         "strictly increasing");
}
TEST_F(BadDefinition, NegativeWall) {
  Expect(R"({"id": "x", "profile": {"inner": [[0, 0.03], [0.1, 0.03]], "wall_thickness_m": -1}})",
         "wall_thickness_m = -1");
}
TEST_F(BadDefinition, BadColour) {
  Expect(
      R"({"id": "x", "colours": {"outer": [2, 0, 0]}, "profile": {"inner": [[0, 0.03], [0.1, 0.03]]}})",
      "colours.outer");
}
TEST_F(BadDefinition, BadUpAxis) {
  Expect(R"({"id": "x", "mesh": {"file": "a.obj", "up": "w"}})", "mesh.up");
}
TEST_F(BadDefinition, MissingMeshFileNamesIt) {
  WriteText(dir_ / "container.json", R"({"id": "x", "mesh": {"file": "missing.obj"}})");
  EXPECT_THROW_WITH(Container(ReadContainerDefinition(dir_.path())), InputError, "missing.obj",
                    "no such file");
}

}  // namespace
}  // namespace decant::geometry
