// Reading and writing meshes through assimp (OBJ, STL, PLY, and what else assimp reads).
//
// Sizes are checked before assimp allocates: a file over 1 GB is refused, and a PLY header's
// element counts must fit in the file (a 198-byte header claiming 10^9 vertices is refused
// before a byte of them is reserved).
//
// Loading brings a file into Decant's convention: metres, +Z up, the lowest point at z = 0
// (x and y are kept). It repairs what can be repaired without inventing geometry (see
// RepairMesh) and refuses, with an InputError that names the file and the reason, a file that
// cannot be read, an empty or degenerate mesh, an extent that suggests millimetres, and (when
// a solid is required) a mesh that is not closed.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "decant/geometry/mesh.h"

namespace decant::geometry {

enum class UpAxis { kZ, kY };

// "z" or "y" (case-insensitive); throws InputError otherwise.
UpAxis ParseUpAxis(std::string_view text);
std::string ToString(UpAxis up);

struct MeshLoadOptions {
  // Multiplies every coordinate (after reading, before the extent check): 0.001 for a file in
  // millimetres. Range (0, 1000]. Default 1.
  double scale = 1.0;
  // Which axis of the file points up. Y-up files are rotated +90 degrees about X. Default z.
  UpAxis up = UpAxis::kZ;
  // A container larger than this along any axis (after scaling) is taken for a file in the
  // wrong unit and refused. Range (0, 100] m. Default 1.5 m.
  double max_extent_m = 1.5;
  // Vertices closer than this are welded. Range [0, 1e-3] m. Default 1e-7 m.
  double weld_tolerance_m = 1e-7;
  // Refuse meshes that do not bound a volume (boundary edges). Default true.
  bool require_closed = true;
  // A mesh with more triangles is refused (decimate it first: a cup needs a few tens of
  // thousands; the scanned YCB mug has 16384). Range [4, 5000000]. Default 200000.
  std::size_t max_triangles = 200000;

  // Throws InputError naming the field, its value and the violated condition.
  void Validate() const;
};

struct LoadedMesh {
  TriangleMesh mesh;
  RepairReport repairs;
  ClosednessReport closedness;
  std::size_t file_vertices = 0;
  std::size_t file_triangles = 0;
};

LoadedMesh LoadMesh(const std::filesystem::path& path, const MeshLoadOptions& options = {});

// Writes `mesh` in the format named by the extension (.obj, .stl, .ply). Writes to a temporary
// name and renames, so a failed write leaves nothing behind. Throws InputError on failure.
void SaveMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace decant::geometry
