// Containers: their definitions on disk, and the meshes and cavities made from them.
//
// A container is defined by `<dir>/container.json` (see resources/containers/README.md for the
// format): an id, a display name, render colours, and either a surface-of-revolution profile
// from which Decant generates the solid mesh and the cavity, or a solid mesh file (a scan, a
// CAD export) whose cavity is found by Cavity::FromSolid. All geometry is in the container's
// frame R (frames.h): metres, +Z up, z = 0 at the lowest point.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "decant/geometry/cavity.h"
#include "decant/geometry/mesh.h"
#include "decant/geometry/mesh_io.h"

namespace decant::geometry {

using Rgb = std::array<double, 3>;  // linear colour, each channel in [0, 1]

// A loop handle: a round tube swept along a half-ellipse outside the wall, its ends sunk into
// the wall.
struct HandleSpec {
  double centre_height_m = 0.05;  // height of the handle's middle above z = 0; > 0
  double span_m = 0.06;           // vertical distance between where it meets the wall; > 0
  double reach_m = 0.03;          // how far it stands out from the wall; > 0
  double thickness_m = 0.012;     // tube diameter; > 0, < span
  double azimuth_deg = 0.0;       // direction around the axis, from +X towards +Y

  void Validate(const std::string& where) const;
};

// A surface of revolution about +Z. `inner` lists (height above the inside of the bottom,
// inner radius) pairs, heights strictly increasing from 0, radii >= 0 and > 0 at the rim.
struct RevolutionProfile {
  std::vector<std::array<double, 2>> inner;
  double wall_thickness_m = 0.004;    // (0, 0.05]
  double bottom_thickness_m = 0.006;  // (0, 0.05]
  double foot_radius_m = 0.0;         // outer radius at z = 0; 0 means inner radius + wall
  int segments = 96;                  // around the axis, [8, 1024]
  std::optional<HandleSpec> handle;

  void Validate(const std::string& where) const;
  double rim_height_m() const { return bottom_thickness_m + inner.back()[0]; }
};

// A solid mesh file, relative to the definition's directory.
struct MeshSource {
  std::filesystem::path file;
  MeshLoadOptions load;
};

struct ContainerColours {
  Rgb outer{0.8, 0.8, 0.8};
  Rgb inner{0.9, 0.9, 0.9};
};

struct ContainerDefinition {
  std::string id;
  std::string name;
  std::string role = "target";  // "target" (on the table) or "source" (held by the robot)
  ContainerColours colours;
  std::optional<RevolutionProfile> profile;  // exactly one of profile and mesh is set
  std::optional<MeshSource> mesh;
  std::filesystem::path directory;  // where container.json was read from; empty if built

  // What `decant-cli containers` shows as the mesh: the file, or "generated from profile".
  std::string MeshDescription() const;
};

// Reads `<dir>/container.json`. Throws InputError naming the file, the field and what was
// expected.
ContainerDefinition ReadContainerDefinition(const std::filesystem::path& dir);

// The definitions of every `<root>/<id>/container.json`, sorted by id.
std::vector<ContainerDefinition> ReadContainerCatalog(const std::filesystem::path& root);

// The closed solid of a profile (body, and handle as a second closed part) and its closed
// cavity surface, with the rim circle.
TriangleMesh GenerateSolid(const RevolutionProfile& profile);
Cavity GenerateCavity(const RevolutionProfile& profile);

// A definition made real: its solid mesh and its cavity.
class Container {
 public:
  // Generates or loads the meshes; throws InputError on a bad mesh or profile.
  explicit Container(ContainerDefinition definition);

  // A container straight from a solid mesh file, as `--mesh FILE` gives.
  static Container FromMeshFile(const std::filesystem::path& file, const MeshLoadOptions& load);

  const ContainerDefinition& definition() const { return definition_; }
  const TriangleMesh& solid() const { return solid_; }
  const Cavity& cavity() const { return cavity_; }
  // What was repaired when the mesh file was loaded (empty for a profile).
  const std::vector<std::string>& repairs() const { return repairs_; }

 private:
  Container(ContainerDefinition definition, TriangleMesh solid, Cavity cavity,
            std::vector<std::string> repairs);

  ContainerDefinition definition_;
  TriangleMesh solid_;
  Cavity cavity_;
  std::vector<std::string> repairs_;
};

// The container `<root>/<id>/container.json`, built; throws InputError naming the id when the
// catalogue has none.
Container ReadCatalogContainer(const std::filesystem::path& root, const std::string& id);

// The built-in catalogue's source cup, the one the robot pours from (resources/containers/).
inline constexpr const char* kSourceCupId = "source_cup";

}  // namespace decant::geometry
