// A mesh file through assimp, as a container's mesh or `--container-mesh` reaches LoadMesh.
// Built once per format: DECANT_FUZZ_MESH_EXTENSION is ".obj", ".stl" or ".ply".
#include "decant/geometry/mesh_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = decant::fuzz::Scratch::Get().Fresh(
      std::string("mesh") + DECANT_FUZZ_MESH_EXTENSION, decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    decant::geometry::MeshLoadOptions options;
    options.require_closed = false;  // reach the repair code too
    (void)decant::geometry::LoadMesh(path, options);
  });
  return 0;
}
