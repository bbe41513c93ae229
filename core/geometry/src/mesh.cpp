#include "decant/geometry/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <random>
#include <unordered_map>
#include <utility>

#include "decant/base/error.h"

namespace decant::geometry {
namespace {

struct EdgeKey {
  int a;
  int b;
  bool operator==(const EdgeKey&) const = default;
};

struct EdgeKeyHash {
  std::size_t operator()(const EdgeKey& e) const noexcept {
    return std::hash<std::uint64_t>()(
        (static_cast<std::uint64_t>(static_cast<std::uint32_t>(e.a)) << 32) |
        static_cast<std::uint32_t>(e.b));
  }
};

double TriangleArea(const TriangleMesh& m, const Eigen::Vector3i& t) {
  return 0.5 *
         (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
}

}  // namespace

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& v : vertices)
    box.extend(v);
  return box;
}

double TriangleMesh::SignedVolume() const {
  // Relative to the first vertex rather than the origin, so that a mesh far from the origin
  // keeps its precision.
  if (triangles.empty()) return 0.0;
  const Eigen::Vector3d o = vertices[triangles[0][0]];
  double six_v = 0.0;
  for (const auto& t : triangles) {
    six_v += (vertices[t[0]] - o).dot((vertices[t[1]] - o).cross(vertices[t[2]] - o));
  }
  return six_v / 6.0;
}

double TriangleMesh::SurfaceArea() const {
  double area = 0.0;
  for (const auto& t : triangles)
    area += TriangleArea(*this, t);
  return area;
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles)
    triangles.emplace_back(t.array() + offset);
}

void TriangleMesh::FlipOrientation() {
  for (auto& t : triangles)
    std::swap(t[1], t[2]);
}

void TriangleMesh::Transform(const Eigen::Isometry3d& X) {
  for (auto& v : vertices)
    v = X * v;
}

ClosednessReport CheckClosed(const TriangleMesh& mesh) {
  // For each undirected edge (lo, hi): uses lo->hi minus uses hi->lo, and total uses.
  std::unordered_map<EdgeKey, std::pair<int, int>, EdgeKeyHash> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k];
      const int b = t[(k + 1) % 3];
      auto& [balance, uses] = edges[EdgeKey{std::min(a, b), std::max(a, b)}];
      balance += a < b ? 1 : -1;
      ++uses;
    }
  }
  ClosednessReport report;
  for (const auto& [edge, counts] : edges) {
    if (counts.first != 0) ++report.boundary_edges;
    if (counts.second > 2) ++report.nonmanifold_edges;
  }
  return report;
}

std::vector<std::string> RepairReport::Describe() const {
  std::vector<std::string> lines;
  if (welded_vertices > 0)
    lines.push_back("welded " + std::to_string(welded_vertices) + " vertices");
  if (removed_degenerate > 0) {
    lines.push_back("removed " + std::to_string(removed_degenerate) + " zero-area triangles");
  }
  if (removed_duplicates > 0) {
    lines.push_back("removed " + std::to_string(removed_duplicates) + " duplicate triangles");
  }
  if (removed_unused_vertices > 0) {
    lines.push_back("removed " + std::to_string(removed_unused_vertices) + " unused vertices");
  }
  if (flipped) lines.push_back("flipped the mesh, which was inside-out");
  return lines;
}

RepairReport RepairMesh(TriangleMesh* mesh, double weld_tolerance_m) {
  RepairReport report;
  const std::size_t n = mesh->vertices.size();

  // Weld: vertices in the same cell of a grid with the tolerance as pitch become one. With a
  // zero tolerance only exact duplicates merge.
  std::vector<int> remap(n);
  {
    std::map<std::array<std::int64_t, 3>, int> cells;
    const double inv = weld_tolerance_m > 0.0 ? 1.0 / weld_tolerance_m : 0.0;
    std::vector<Eigen::Vector3d> kept;
    kept.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& v = mesh->vertices[i];
      std::array<std::int64_t, 3> key;
      for (int k = 0; k < 3; ++k) {
        if (inv > 0.0) {
          key[k] = static_cast<std::int64_t>(std::llround(v[k] * inv));
        } else {
          std::int64_t bits;
          static_assert(sizeof(bits) == sizeof(double));
          std::memcpy(&bits, &v[k], sizeof(bits));
          key[k] = bits;
        }
      }
      auto [it, inserted] = cells.emplace(key, static_cast<int>(kept.size()));
      if (inserted) kept.push_back(v);
      remap[i] = it->second;
    }
    report.welded_vertices = n - kept.size();
    mesh->vertices = std::move(kept);
  }

  // Drop degenerate and duplicate triangles. Duplicates are the same three vertices in the same
  // cyclic order; the same triangle wound both ways is left alone (it cancels in volumes).
  std::vector<Eigen::Vector3i> triangles;
  triangles.reserve(mesh->triangles.size());
  std::map<std::array<int, 3>, int> seen;
  for (const auto& t0 : mesh->triangles) {
    Eigen::Vector3i t(remap[t0[0]], remap[t0[1]], remap[t0[2]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || TriangleArea(*mesh, t) <= 1e-16) {
      ++report.removed_degenerate;
      continue;
    }
    // Rotate so the smallest index comes first; the cyclic order is kept.
    int first = 0;
    if (t[1] < t[first]) first = 1;
    if (t[2] < t[first]) first = 2;
    const std::array<int, 3> key{t[first], t[(first + 1) % 3], t[(first + 2) % 3]};
    if (!seen.emplace(key, 0).second) {
      ++report.removed_duplicates;
      continue;
    }
    triangles.push_back(t);
  }
  mesh->triangles = std::move(triangles);

  // Unused vertices.
  std::vector<int> used(mesh->vertices.size(), -1);
  std::vector<Eigen::Vector3d> compact;
  for (auto& t : mesh->triangles) {
    for (int k = 0; k < 3; ++k) {
      if (used[t[k]] < 0) {
        used[t[k]] = static_cast<int>(compact.size());
        compact.push_back(mesh->vertices[t[k]]);
      }
      t[k] = used[t[k]];
    }
  }
  report.removed_unused_vertices = mesh->vertices.size() - compact.size();
  mesh->vertices = std::move(compact);

  if (!mesh->empty() && CheckClosed(*mesh).closed() && mesh->SignedVolume() < 0.0) {
    mesh->FlipOrientation();
    report.flipped = true;
  }
  return report;
}

void RoughenOptions::Validate() const {
  if (!(sigma_m >= 0.0 && sigma_m <= 0.002))
    throw InputError("sigma_m = " + std::to_string(sigma_m) + " (" +
                     std::to_string(sigma_m * 1000.0) + " mm): expected 0 to 2 mm");
  if (max_triangles < 1 || max_triangles > 1000000)
    throw InputError("max_triangles = " + std::to_string(max_triangles) +
                     ": expected 1 to 1000000");
}

TriangleMesh Roughened(const TriangleMesh& mesh, const RoughenOptions& options) {
  options.Validate();
  if (mesh.empty()) throw InputError("roughening needs a mesh; this one is empty");
  if (!CheckClosed(mesh).closed())
    throw InputError("roughening needs a closed mesh; this one has open edges");
  TriangleMesh out = mesh;
  while (out.triangles.size() * 4 <= options.max_triangles) {
    std::unordered_map<EdgeKey, int, EdgeKeyHash> midpoints;
    const auto midpoint = [&](int a, int b) {
      const EdgeKey key{std::min(a, b), std::max(a, b)};
      const auto [it, inserted] = midpoints.try_emplace(key, static_cast<int>(out.vertices.size()));
      if (inserted) out.vertices.push_back(0.5 * (out.vertices[a] + out.vertices[b]));
      return it->second;
    };
    std::vector<Eigen::Vector3i> split;
    split.reserve(out.triangles.size() * 4);
    for (const Eigen::Vector3i& t : out.triangles) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      split.emplace_back(t[0], ab, ca);
      split.emplace_back(ab, t[1], bc);
      split.emplace_back(ca, bc, t[2]);
      split.emplace_back(ab, bc, ca);
    }
    out.triangles = std::move(split);
  }
  // Area-weighted vertex normals (the unnormalised cross products summed), then the noise.
  std::vector<Eigen::Vector3d> normals(out.vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : out.triangles) {
    const Eigen::Vector3d n =
        (out.vertices[t[1]] - out.vertices[t[0]]).cross(out.vertices[t[2]] - out.vertices[t[0]]);
    for (int k = 0; k < 3; ++k)
      normals[t[k]] += n;
  }
  std::mt19937_64 rng(options.seed ^ 0x5CA77EDULL);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t v = 0; v < out.vertices.size(); ++v) {
    const double offset = options.sigma_m * noise(rng);
    if (normals[v].squaredNorm() > 0.0) out.vertices[v] += offset * normals[v].normalized();
  }
  return out;
}

}  // namespace decant::geometry
