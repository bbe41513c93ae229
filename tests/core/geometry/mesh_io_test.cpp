#include "decant/geometry/mesh_io.h"

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/synthetic_meshes.h"
#include "support/test_support.h"

namespace decant::geometry {
namespace {

using testing::SolidCup;
using testing::TempDir;
using testing::WriteText;

class MeshFormats : public ::testing::TestWithParam<const char*> {};

TEST_P(MeshFormats, RoundTripKeepsTheSolid) {
  TempDir dir;
  const TriangleMesh cup = SolidCup(48, 0.037, 0.042, 0.007, 0.1);
  const auto path = dir / (std::string("cup.") + GetParam());
  SaveMesh(path, cup);
  const LoadedMesh loaded = LoadMesh(path);
  EXPECT_EQ(loaded.mesh.triangles.size(), cup.triangles.size());
  EXPECT_TRUE(loaded.closedness.closed());
  // Files store single precision.
  EXPECT_NEAR(loaded.mesh.SignedVolume(), cup.SignedVolume(), 1e-6 * cup.SignedVolume());
  EXPECT_NEAR(loaded.mesh.Bounds().min().z(), 0.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(AssimpFormats, MeshFormats, ::testing::Values("obj", "stl", "ply"));

TEST(LoadMesh, ScaleAndUpAxisBringMillimetreYUpFilesIntoMetresZUp) {
  TempDir dir;
  TriangleMesh cup = SolidCup(32, 0.037, 0.042, 0.007, 0.1);
  // Write it as a Y-up file in millimetres: (x, y, z) -> (x, z, -y) * 1000.
  TriangleMesh file = cup;
  for (auto& v : file.vertices)
    v = Eigen::Vector3d(v.x(), v.z(), -v.y()) * 1000.0;
  SaveMesh(dir / "cup_mm_yup.obj", file);

  EXPECT_THROW_WITH(LoadMesh(dir / "cup_mm_yup.obj"), InputError, "cup_mm_yup.obj",
                    "expected metres", "--scale 0.001");
  MeshLoadOptions options;
  options.scale = 0.001;
  options.up = UpAxis::kY;
  const LoadedMesh loaded = LoadMesh(dir / "cup_mm_yup.obj", options);
  const Eigen::Vector3d size = loaded.mesh.Bounds().sizes();
  EXPECT_NEAR(size.z(), 0.1, 1e-6);
  EXPECT_NEAR(size.x(), 0.084, 1e-3);
  EXPECT_NEAR(loaded.mesh.SignedVolume(), cup.SignedVolume(), 1e-6 * cup.SignedVolume());
}

TEST(LoadMesh, RefusesMissingFile) {
  EXPECT_THROW_WITH(LoadMesh("/nonexistent/cup.obj"), InputError, "/nonexistent/cup.obj",
                    "no such file");
}

TEST(LoadMesh, RefusesUnreadableFile) {
  TempDir dir;
  WriteText(dir / "garbage.stl", std::string("\x01\x02 this is not a mesh \xff\xfe"));
  EXPECT_THROW_WITH(LoadMesh(dir / "garbage.stl"), InputError, "garbage.stl", "cannot read");
}

TEST(LoadMesh, RefusesEmptyMesh) {
  TempDir dir;
  WriteText(dir / "empty.obj", "# no faces\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_THROW(LoadMesh(dir / "empty.obj"), InputError);
  try {
    LoadMesh(dir / "empty.obj");
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("empty") != std::string::npos ||
                what.find("cannot read") != std::string::npos)
        << what;
  }
}

TEST(LoadMesh, RefusesDegenerateMesh) {
  TempDir dir;
  WriteText(dir / "flat.obj",
            "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\nf 1 3 2\nf 2 3 4\n");
  EXPECT_THROW_WITH(LoadMesh(dir / "flat.obj"), InputError, "flat.obj", "degenerate");
  WriteText(dir / "zero.obj", "v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n");
  EXPECT_THROW_WITH(LoadMesh(dir / "zero.obj"), InputError, "zero.obj", "degenerate");
}

TEST(LoadMesh, RefusesOpenMeshWhenASolidIsRequired) {
  TempDir dir;
  TriangleMesh cup = SolidCup(32, 0.037, 0.042, 0.007, 0.1);
  cup.triangles.resize(cup.triangles.size() - 3);
  SaveMesh(dir / "open.ply", cup);
  EXPECT_THROW_WITH(LoadMesh(dir / "open.ply"), InputError, "open.ply", "not watertight",
                    "boundary");
  MeshLoadOptions lenient;
  lenient.require_closed = false;
  EXPECT_FALSE(LoadMesh(dir / "open.ply", lenient).closedness.closed());
}

TEST(LoadMesh, RepairsInsideOutMesh) {
  TempDir dir;
  TriangleMesh cup = SolidCup(32, 0.037, 0.042, 0.007, 0.1);
  cup.FlipOrientation();
  SaveMesh(dir / "inside_out.stl", cup);
  const LoadedMesh loaded = LoadMesh(dir / "inside_out.stl");
  EXPECT_TRUE(loaded.repairs.flipped);
  EXPECT_GT(loaded.mesh.SignedVolume(), 0.0);
}

TEST(LoadMesh, BadOptionsNameTheField) {
  MeshLoadOptions options;
  options.scale = -1.0;
  EXPECT_THROW_WITH(LoadMesh("x.obj", options), InputError, "scale");
  EXPECT_THROW_WITH(ParseUpAxis("x"), InputError, "'x'", "'z' or 'y'");
  EXPECT_EQ(ParseUpAxis("Y"), UpAxis::kY);
}

TEST(SaveMesh, RefusesUnknownExtensionAndLeavesNothing) {
  TempDir dir;
  EXPECT_THROW_WITH(SaveMesh(dir / "cup.xyz", SolidCup(8, 0.03, 0.04, 0.01, 0.1)), InputError,
                    "'.xyz'");
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(LoadMesh, RealYcbScansLoadClosedWithPinchEdges) {
  for (const char* name : {"bowl.obj", "mug.obj"}) {
    const LoadedMesh loaded = LoadMesh(testing::TestDataDir() / "ycb" / name);
    EXPECT_TRUE(loaded.closedness.closed()) << name;
    EXPECT_GT(loaded.mesh.SignedVolume(), 0.0) << name;
    const Eigen::Vector3d size = loaded.mesh.Bounds().sizes();
    EXPECT_GT(size.maxCoeff(), 0.05) << name;
    EXPECT_LT(size.maxCoeff(), 0.3) << name;
  }
}

}  // namespace
}  // namespace decant::geometry
