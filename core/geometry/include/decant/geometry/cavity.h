// The cavity of a container: the region liquid can fill, as a closed triangle surface in the
// container's frame R (metres; z = 0 at the container's lowest point, +Z up when upright).
//
// Volumes come from the signed-tetrahedron method (Zhang & Chen 2001, as the paper cites): the
// volume of a closed surface below a plane is the sum of the signed tetrahedra of its
// triangles clipped to the half-space, each taken from an apex on the plane, so the cut face
// (which lies on the plane) contributes nothing and never has to be built. The sum is exact for
// the tessellated shape and works for any plane orientation, which the tilting source cup
// needs. Mathematically it integrates the surface's winding number over the half-space, so a
// surface with pinch edges or a cap with overlapping fan triangles still gives the right value.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "decant/geometry/mesh.h"

namespace decant::geometry {

// Points p with normal·p <= offset are below the plane. `normal` is a unit vector.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;

  static Plane Horizontal(double z) { return Plane{Eigen::Vector3d::UnitZ(), z}; }
  // The plane through `point` with the given normal (normalised here).
  static Plane Through(const Eigen::Vector3d& point, const Eigen::Vector3d& normal);
  double SignedDistance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset; }
};

// World up seen from a container rotated by `tilt_rad` about its own +X axis: its -Y side goes
// down (that is where it pours).
Eigen::Vector3d UpWhenTilted(double tilt_rad);

// Volume (m^3) enclosed by the closed surface `surface` below `plane`.
double VolumeBelow(const TriangleMesh& surface, const Plane& plane);

struct CavityExtractionOptions {
  // Heights sampled between the mesh's lowest and highest point while looking for the rim.
  // Range [8, 4096]. Default 128.
  int coarse_levels = 128;
  // The rim height is found by bisection to this tolerance. Range [1e-7, 1e-3] m. Default 1e-6.
  double rim_tolerance_m = 1e-6;
  // A cavity smaller than this is not a cavity (noise in a scan). Range [0, inf) ml. Default 1.
  double min_volume_ml = 1.0;

  void Validate() const;
};

class Cavity {
 public:
  // A cavity from its closed surface (outward normals pointing out of the liquid region) and
  // the points of its rim, the opening's edge, over which liquid spills. Throws InputError if
  // the surface is not closed or encloses no volume.
  Cavity(TriangleMesh surface, std::vector<Eigen::Vector3d> rim_points);
  // A value: copies and moves carry the surface and what is derived from it together.
  Cavity(const Cavity&) = default;
  Cavity(Cavity&&) = default;
  Cavity& operator=(const Cavity&) = default;
  Cavity& operator=(Cavity&&) = default;

  // The cavity of a closed solid container mesh standing upright (+Z up), such as a scan.
  //
  // Cutting the solid's surface at a height h below the rim leaves the part of its surface
  // below h in separate pieces: the outside (outer wall, foot, a handle) and the inside (inner
  // wall and inner bottom). With a cut face added on the plane, the outside encloses a positive
  // volume and the inside, whose normals point into the cavity, a negative one. The cavity is
  // the largest negative piece. Above the lowest point of the rim the two pieces join over the
  // rim and no negative piece is left, so the rim height is the highest h with one, found by
  // sampling then bisection. The cavity surface is the inside piece cut at the rim height, its
  // cap on the cut plane, and its orientation reversed.
  //
  // Throws InputError with the reason when the mesh has no such cavity.
  static Cavity FromSolid(const TriangleMesh& solid, const CavityExtractionOptions& options = {});

  const TriangleMesh& surface() const { return surface_; }
  // The surface as rays should meet it: surface() less the triangles on the rim plane that face
  // down. FromSolid caps a cavity with a fan over the cut at the rim; over a jagged cut (a rough
  // or scanned rim, cut at its lowest point) the fan overlaps itself, which the volumes never
  // notice (they count winding) but a ray entering the opening may meet a reversed triangle
  // first and take the opening for the outside. What is left of the cap still covers the
  // opening. The same as surface() for a cap that does not overlap itself. (Where a fan over a
  // far from star-shaped opening, a C, covers ground outside it, that stays covered: a
  // triangulation of the cut would not.)
  TriangleMesh ViewSurface() const;
  const std::vector<Eigen::Vector3d>& rim_points() const { return rim_points_; }

  // Height of the lowest rim point when upright, m (frame R).
  double rim_height_m() const { return rim_height_m_; }
  // Height of the lowest point of the cavity (the inside of the bottom), m.
  double floor_height_m() const { return floor_height_m_; }
  // Volume up to the lowest rim point when upright, ml.
  double capacity_ml() const { return capacity_ml_; }

  // Liquid volume below an arbitrary plane given in frame R, ml.
  double VolumeBelowMl(const Plane& plane_R) const;
  // Upright: volume below height h (frame R), ml. Clamped to [0, capacity] outside the cavity.
  double VolumeAtHeightMl(double height_m) const;
  // Upright: the height (frame R) at which the surface rests when `volume_ml` is in the
  // cavity, by bisection to 1e-9 m. Throws InputError outside [0, capacity].
  double HeightForVolumeM(double volume_ml) const;
  // Heights for many volumes at once (the paper's fill-height table for the HMM's bins): each
  // HeightForVolumeM's, bit for bit, with the heights the bisections share cut once.
  std::vector<double> FillHeightTable(std::span<const double> volumes_ml) const;

  // The spill plane when the container is tilted so that world up is `up_R` (a unit vector in
  // frame R): the plane normal to up_R through the lowest rim point.
  Plane SpillPlane(const Eigen::Vector3d& up_R) const;
  // The most it holds when tilted so that world up is `up_R`, ml.
  double CapacityWhenTiltedMl(const Eigen::Vector3d& up_R) const;
  // The smallest tilt (rad, about the frame's +X axis, see UpWhenTilted) at which `volume_ml`
  // reaches the lowest rim point: where pouring starts. Bisection to 1e-6 rad over [0, pi].
  double LipTiltRad(double volume_ml) const;

 private:
  void CheckVolume(double volume_ml) const;  // throws outside [0, capacity]

  TriangleMesh surface_;
  Eigen::Vector3d surface_centre_;  // its bounds' centre, VolumeBelow's apex (once, not per call)
  std::vector<double> lowest_z_;    // each surface triangle's lowest corner, for upright cuts
  std::vector<Eigen::Vector3d> rim_points_;
  double rim_height_m_ = 0.0;
  double floor_height_m_ = 0.0;
  double capacity_ml_ = 0.0;
};

}  // namespace decant::geometry
