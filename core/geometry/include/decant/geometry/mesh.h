// A triangle mesh with Eigen vertices, and the checks and repairs a container mesh needs.
//
// Vertices are in metres. Triangles are wound counter-clockwise seen from outside, so a closed
// mesh has positive signed volume. "Closed" here means every edge is used as often in one
// direction as in the other: a 2-manifold surface, but also a scanned surface with pinch edges
// (four triangles on one edge) still bounds a well-defined volume and passes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace decant::geometry {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  bool empty() const { return triangles.empty(); }
  Eigen::AlignedBox3d Bounds() const;
  // Sum of signed tetrahedra from the origin: the enclosed volume of a closed mesh, m^3.
  double SignedVolume() const;
  double SurfaceArea() const;
  // Appends `other`'s vertices and triangles (indices shifted).
  void Append(const TriangleMesh& other);
  void FlipOrientation();
  void Transform(const Eigen::Isometry3d& X);
};

// How far a mesh is from bounding a volume.
struct ClosednessReport {
  std::size_t boundary_edges = 0;     // edges used more often one way than the other
  std::size_t nonmanifold_edges = 0;  // edges on more than two triangles (pinches, in scans)
  bool closed() const { return boundary_edges == 0; }
};
ClosednessReport CheckClosed(const TriangleMesh& mesh);

// What RepairMesh changed.
struct RepairReport {
  std::size_t welded_vertices = 0;     // vertices merged into a neighbour within tolerance
  std::size_t removed_degenerate = 0;  // zero-area triangles (after welding)
  std::size_t removed_duplicates = 0;  // triangles listed twice
  std::size_t removed_unused_vertices = 0;
  bool flipped = false;  // whole mesh was inside-out
  // One line per change, for people.
  std::vector<std::string> Describe() const;
};

// Welds vertices closer than `weld_tolerance_m`, drops degenerate and duplicate triangles and
// unused vertices, and flips an inside-out closed mesh. Never adds geometry.
RepairReport RepairMesh(TriangleMesh* mesh, double weld_tolerance_m);

// A scan-like copy of a closed mesh, for training detectors on surfaces that are not smooth (a
// scanned container shades in speckles that a smooth one never shows): every triangle split in
// four at its edge midpoints (shared, so a closed mesh stays closed) for as long as the count
// stays within `max_triangles`, then every vertex moved along its normal by Gaussian noise of
// `sigma_m`, seeded. Throws InputError, naming the field, for an empty or open mesh or options
// out of range.
struct RoughenOptions {
  // Standard deviation of the displacement, m. Range [0, 0.002] (more would push a thin wall
  // through itself); 0 only subdivides. Default 0.0003.
  double sigma_m = 0.0003;
  // Seeds the noise. Default 1.
  std::uint64_t seed = 1;
  // The subdivision stops before the count would pass this. Range [1, 1 000 000]. Default 60 000.
  std::size_t max_triangles = 60000;

  void Validate() const;
};
TriangleMesh Roughened(const TriangleMesh& mesh, const RoughenOptions& options);

}  // namespace decant::geometry
