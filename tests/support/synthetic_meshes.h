// Closed test shapes with volumes known in closed form, built independently of the geometry
// module's own generators so that tests do not check the code against itself.
#pragma once

#include <vector>

#include "decant/geometry/mesh.h"

namespace decant::testing {

// Area of a regular n-gon inscribed in a circle of radius r.
double PolygonArea(int n, double r);

// A closed surface of revolution of the (radius, height) polyline `rz` about +Z, tessellated
// into n segments (its polygon cross-sections are inscribed n-gons). The polyline must start
// and end on the axis (radius 0), going up the outside.
geometry::TriangleMesh RevolvedNgon(const std::vector<std::array<double, 2>>& rz, int n);

// Closed n-gon prism (tessellated cylinder) of radius r between heights z0 < z1.
geometry::TriangleMesh Prism(int n, double r, double z0, double z1);
// Closed n-gon frustum, radius r0 at z0 and r1 at z1.
geometry::TriangleMesh Frustum(int n, double r0, double r1, double z0, double z1);
double FrustumVolume(int n, double r0, double r1, double height);

// The cavity of a spherical bowl of sphere radius R, `depth` deep, rings of latitude every
// depth / rings, closed at the top; its exact tessellated volume below height h (measured from
// the bottom of the bowl at z = 0) is `SphericalBowlVolume`.
geometry::TriangleMesh SphericalBowl(int n, int rings, double R, double depth);
double SphericalBowlVolume(int n, int rings, double R, double depth, double h);

// A solid cup: walls between r_in and r_out, a base of thickness `bottom`, rim at `rim` (all
// from z = 0 at the foot), closed, outward normals.
geometry::TriangleMesh SolidCup(int n, double r_in, double r_out, double bottom, double rim);

}  // namespace decant::testing
