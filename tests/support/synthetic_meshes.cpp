#include "support/synthetic_meshes.h"

#include <algorithm>
#include <cmath>

namespace decant::testing {

double PolygonArea(int n, double r) {
  return 0.5 * n * r * r * std::sin(2.0 * M_PI / n);
}

geometry::TriangleMesh RevolvedNgon(const std::vector<std::array<double, 2>>& rz, int n) {
  geometry::TriangleMesh mesh;
  std::vector<std::vector<int>> rings;
  for (const auto& [r, z] : rz) {
    std::vector<int> ring(n);
    if (r == 0.0) {
      std::fill(ring.begin(), ring.end(), static_cast<int>(mesh.vertices.size()));
      mesh.vertices.emplace_back(0, 0, z);
    } else {
      for (int j = 0; j < n; ++j) {
        ring[j] = static_cast<int>(mesh.vertices.size());
        const double a = 2.0 * M_PI * j / n;
        mesh.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
      }
    }
    rings.push_back(ring);
  }
  // Going up the outside with angle increasing counter-clockwise seen from above, the outward
  // normal of (ring k, j) -> (k+1, j) -> (k+1, j+1) points away from the axis.
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) {
    for (int j = 0; j < n; ++j) {
      const int jn = (j + 1) % n;
      const int a = rings[k][j], b = rings[k][jn], c = rings[k + 1][jn], d = rings[k + 1][j];
      if (a != b) mesh.triangles.emplace_back(a, b, c);
      if (c != d) mesh.triangles.emplace_back(a, c, d);
    }
  }
  return mesh;
}

geometry::TriangleMesh Prism(int n, double r, double z0, double z1) {
  return RevolvedNgon({{0, z0}, {r, z0}, {r, z1}, {0, z1}}, n);
}

geometry::TriangleMesh Frustum(int n, double r0, double r1, double z0, double z1) {
  return RevolvedNgon({{0, z0}, {r0, z0}, {r1, z1}, {0, z1}}, n);
}

double FrustumVolume(int n, double r0, double r1, double height) {
  const double a0 = PolygonArea(n, r0), a1 = PolygonArea(n, r1);
  return height / 3.0 * (a0 + a1 + std::sqrt(a0 * a1));
}

namespace {
double BowlRadius(double R, double z) {
  return std::sqrt(std::max(0.0, R * R - (R - z) * (R - z)));
}
}  // namespace

geometry::TriangleMesh SphericalBowl(int n, int rings, double R, double depth) {
  std::vector<std::array<double, 2>> rz{{0.0, 0.0}};
  for (int k = 1; k <= rings; ++k) {
    const double z = depth * k / rings;
    rz.push_back({BowlRadius(R, z), z});
  }
  rz.push_back({0.0, depth});
  return RevolvedNgon(rz, n);
}

double SphericalBowlVolume(int n, int rings, double R, double depth, double h) {
  double volume = 0.0;
  for (int k = 0; k < rings; ++k) {
    const double z0 = depth * k / rings, z1 = depth * (k + 1) / rings;
    if (h <= z0) break;
    const double r0 = BowlRadius(R, z0), r1 = BowlRadius(R, z1);
    const double top = std::min(h, z1);
    const double r_top = r0 + (r1 - r0) * (top - z0) / (z1 - z0);
    volume += FrustumVolume(n, r0, r_top, top - z0);
  }
  return volume;
}

geometry::TriangleMesh SolidCup(int n, double r_in, double r_out, double bottom, double rim) {
  // Up the outside, over the rim, down the inside.
  return RevolvedNgon({{0, 0}, {r_out, 0}, {r_out, rim}, {r_in, rim}, {r_in, bottom}, {0, bottom}},
                      n);
}

}  // namespace decant::testing
