#include "decant/geometry/cavity.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>
#include <unordered_map>

#include "decant/base/error.h"
#include "decant/geometry/frames.h"

namespace decant::geometry {
namespace {

// A vertex of a triangle clipped to the half-space below a plane; `on_plane` marks points on
// the cutting plane (cut points, and original vertices exactly on it).
struct ClipVertex {
  Eigen::Vector3d p;
  bool on_plane;
};

// Sutherland-Hodgman against one plane: the part of triangle `t` below `plane`, as a polygon
// of 0, 3 or 4 vertices in the triangle's winding.
int ClipTriangle(const std::array<Eigen::Vector3d, 3>& t, const Plane& plane,
                 std::array<ClipVertex, 4>* out) {
  std::array<double, 3> d;
  for (int k = 0; k < 3; ++k)
    d[k] = plane.SignedDistance(t[k]);
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const int next = (k + 1) % 3;
    const bool in_k = d[k] <= 0.0;
    const bool in_next = d[next] <= 0.0;
    if (in_k) (*out)[n++] = ClipVertex{t[k], d[k] == 0.0};
    if (in_k != in_next) {
      // Interpolate from the endpoint with the smaller address-independent key so that both
      // triangles sharing the edge compute the same point.
      const bool forward =
          std::tie(t[k].x(), t[k].y(), t[k].z()) < std::tie(t[next].x(), t[next].y(), t[next].z());
      const Eigen::Vector3d& a = forward ? t[k] : t[next];
      const Eigen::Vector3d& b = forward ? t[next] : t[k];
      const double da = forward ? d[k] : d[next];
      const double db = forward ? d[next] : d[k];
      const double s = da / (da - db);
      (*out)[n++] = ClipVertex{a + s * (b - a), true};
    }
  }
  return n;
}

double SignedTetra6(const Eigen::Vector3d& o, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& c) {
  return (a - o).dot((b - o).cross(c - o));
}

// An apex on the plane near the mesh (its bounds' centre), for precision.
Eigen::Vector3d ApexOnPlane(const Eigen::Vector3d& centre, const Plane& plane) {
  return centre - plane.SignedDistance(centre) * plane.normal;
}
Eigen::Vector3d ApexOnPlane(const TriangleMesh& mesh, const Plane& plane) {
  return ApexOnPlane(mesh.Bounds().center(), plane);
}

std::array<Eigen::Vector3d, 3> Corners(const TriangleMesh& mesh, const Eigen::Vector3i& t) {
  return {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
}

// Six times the signed volume of the part of triangle `t` below `plane`, from apex `o`.
double ClippedVolume6(const std::array<Eigen::Vector3d, 3>& t, const Plane& plane,
                      const Eigen::Vector3d& o) {
  // Most triangles lie wholly above the plane (no polygon) or wholly below it (the triangle
  // itself, in its winding): what the clip would give, bit for bit, without clipping.
  const double d0 = plane.SignedDistance(t[0]), d1 = plane.SignedDistance(t[1]),
               d2 = plane.SignedDistance(t[2]);
  if (d0 > 0.0 && d1 > 0.0 && d2 > 0.0) return 0.0;
  if (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0) return 0.0 + SignedTetra6(o, t[0], t[1], t[2]);
  std::array<ClipVertex, 4> poly;
  const int n = ClipTriangle(t, plane, &poly);
  double six_v = 0.0;
  for (int k = 1; k + 1 < n; ++k)
    six_v += SignedTetra6(o, poly[0].p, poly[k].p, poly[k + 1].p);
  return six_v;
}

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int x) {
    while (parent_[x] != x)
      x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

// The surface of a solid below a horizontal cut, split into edge-connected pieces.
class SolidSlicer {
 public:
  explicit SolidSlicer(const TriangleMesh& solid) : solid_(solid) {
    std::unordered_map<std::uint64_t, int> index;
    for (int f = 0; f < static_cast<int>(solid.triangles.size()); ++f) {
      const auto& t = solid.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const int a = std::min(t[k], t[(k + 1) % 3]);
        const int b = std::max(t[k], t[(k + 1) % 3]);
        const std::uint64_t key = (static_cast<std::uint64_t>(a) << 32) | static_cast<unsigned>(b);
        auto [it, inserted] = index.emplace(key, static_cast<int>(edges_.size()));
        if (inserted) {
          edges_.push_back(Edge{std::min(solid.vertices[a].z(), solid.vertices[b].z()), f, {}});
        } else {
          edges_[it->second].others.push_back(f);
        }
      }
    }
  }

  struct Piece {
    int root = -1;
    double volume_m3 = 0.0;
  };

  // The most negative piece below height h, and the per-triangle piece roots.
  Piece MostNegativePiece(double h, std::vector<int>* roots = nullptr) const {
    const Plane plane = Plane::Horizontal(h);
    const Eigen::Vector3d o = ApexOnPlane(solid_, plane);
    const int n = static_cast<int>(solid_.triangles.size());
    UnionFind pieces(n);
    for (const auto& e : edges_) {
      if (e.z_low >= h) continue;
      for (int other : e.others)
        pieces.Union(e.first, other);
    }
    std::unordered_map<int, double> volume6;
    for (int f = 0; f < n; ++f) {
      const auto t = Corners(solid_, solid_.triangles[f]);
      if (std::min({t[0].z(), t[1].z(), t[2].z()}) >= h) continue;
      volume6[pieces.Find(f)] += ClippedVolume6(t, plane, o);
    }
    Piece best;
    for (const auto& [root, v6] : volume6) {
      if (v6 / 6.0 < best.volume_m3) best = Piece{root, v6 / 6.0};
    }
    if (roots != nullptr) {
      roots->resize(n);
      for (int f = 0; f < n; ++f)
        (*roots)[f] = pieces.Find(f);
    }
    return best;
  }

 private:
  struct Edge {
    double z_low;
    int first;
    std::vector<int> others;
  };
  const TriangleMesh& solid_;
  std::vector<Edge> edges_;
};

}  // namespace

Plane Plane::Through(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const double norm = normal.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    throw InputError("plane normal has zero or non-finite length");
  }
  const Eigen::Vector3d n = normal / norm;
  return Plane{n, n.dot(point)};
}

Eigen::Vector3d UpWhenTilted(double tilt_rad) {
  return Eigen::Vector3d(0.0, std::sin(tilt_rad), std::cos(tilt_rad));
}

namespace {
// Triangle f's share is passed over where `above(f)` says it lies wholly above the plane (the
// share ClippedVolume6 would give it is 0, so the sum is the same, bit for bit).
template <typename Above>
double VolumeBelow(const TriangleMesh& surface, const Plane& plane, const Eigen::Vector3d& centre,
                   Above&& above) {
  if (surface.empty()) return 0.0;
  const Eigen::Vector3d o = ApexOnPlane(centre, plane);
  double six_v = 0.0;
  for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
    if (above(f)) continue;
    six_v += ClippedVolume6(Corners(surface, surface.triangles[f]), plane, o);
  }
  return six_v / 6.0;
}
double VolumeBelow(const TriangleMesh& surface, const Plane& plane, const Eigen::Vector3d& centre) {
  return VolumeBelow(surface, plane, centre, [](std::size_t) { return false; });
}
}  // namespace

double VolumeBelow(const TriangleMesh& surface, const Plane& plane) {
  return VolumeBelow(surface, plane, surface.Bounds().center());
}

void CavityExtractionOptions::Validate() const {
  if (coarse_levels < 8 || coarse_levels > 4096) {
    throw InputError("coarse_levels = " + std::to_string(coarse_levels) +
                     ": expected 8 <= coarse_levels <= 4096");
  }
  if (!(rim_tolerance_m >= 1e-7 && rim_tolerance_m <= 1e-3)) {
    throw InputError("rim_tolerance_m = " + std::to_string(rim_tolerance_m) +
                     ": expected 1e-7 <= rim_tolerance_m <= 1e-3");
  }
  if (!(min_volume_ml >= 0.0)) {
    throw InputError("min_volume_ml = " + std::to_string(min_volume_ml) + ": expected >= 0");
  }
}

Cavity::Cavity(TriangleMesh surface, std::vector<Eigen::Vector3d> rim_points)
    : surface_(std::move(surface)),
      surface_centre_(surface_.Bounds().center()),
      rim_points_(std::move(rim_points)) {
  const ClosednessReport closed = CheckClosed(surface_);
  if (!closed.closed()) {
    throw InputError("cavity surface has " + std::to_string(closed.boundary_edges) +
                     " open edges; it must be closed");
  }
  if (rim_points_.empty()) throw InputError("cavity has no rim points");
  rim_height_m_ = std::numeric_limits<double>::infinity();
  for (const auto& p : rim_points_)
    rim_height_m_ = std::min(rim_height_m_, p.z());
  floor_height_m_ = surface_.Bounds().min().z();
  lowest_z_.reserve(surface_.triangles.size());
  for (const auto& t : surface_.triangles) {
    lowest_z_.push_back(std::min(
        {surface_.vertices[t[0]].z(), surface_.vertices[t[1]].z(), surface_.vertices[t[2]].z()}));
  }
  capacity_ml_ = VolumeBelow(surface_, Plane::Horizontal(rim_height_m_)) * kCubicMetresToMl;
  if (!(capacity_ml_ > 0.0)) {
    throw InputError("cavity encloses no volume below its rim (capacity " +
                     std::to_string(capacity_ml_) + " ml)");
  }
}

TriangleMesh Cavity::ViewSurface() const {
  TriangleMesh view;
  view.vertices = surface_.vertices;
  view.triangles.reserve(surface_.triangles.size());
  const auto on_rim_plane = [this](const Eigen::Vector3d& p) {
    return std::abs(p.z() - rim_height_m_) <= 1e-9;
  };
  for (const Eigen::Vector3i& t : surface_.triangles) {
    const Eigen::Vector3d& a = surface_.vertices[t[0]];
    const Eigen::Vector3d& b = surface_.vertices[t[1]];
    const Eigen::Vector3d& c = surface_.vertices[t[2]];
    const bool reversed_cap =
        on_rim_plane(a) && on_rim_plane(b) && on_rim_plane(c) && (b - a).cross(c - a).z() < 0.0;
    if (!reversed_cap) view.triangles.push_back(t);
  }
  return view;
}

Cavity Cavity::FromSolid(const TriangleMesh& solid, const CavityExtractionOptions& options) {
  options.Validate();
  if (solid.empty()) throw InputError("solid mesh is empty");
  const ClosednessReport closed = CheckClosed(solid);
  if (!closed.closed()) {
    throw InputError("solid mesh has " + std::to_string(closed.boundary_edges) +
                     " open edges; a cavity can only be found in a closed solid");
  }
  const SolidSlicer slicer(solid);
  const Eigen::AlignedBox3d box = solid.Bounds();
  const double z0 = box.min().z();
  const double z1 = box.max().z();
  const double min_volume_m3 = options.min_volume_ml * kMlToCubicMetres;
  auto has_cavity = [&](double h) {
    return -slicer.MostNegativePiece(h).volume_m3 >= min_volume_m3;
  };

  int highest = -1;
  for (int k = options.coarse_levels - 1; k >= 1; --k) {
    if (has_cavity(z0 + (z1 - z0) * k / options.coarse_levels)) {
      highest = k;
      break;
    }
  }
  if (highest < 0) {
    throw InputError(
        "no cavity: at no height does the inside of the mesh separate from its outside; a "
        "container mesh must be a closed solid with walls around an open cavity, standing +Z up "
        "(try --up y)");
  }
  double lo = z0 + (z1 - z0) * highest / options.coarse_levels;
  double hi = z0 + (z1 - z0) * (highest + 1) / options.coarse_levels;
  while (hi - lo > options.rim_tolerance_m) {
    const double mid = 0.5 * (lo + hi);
    (has_cavity(mid) ? lo : hi) = mid;
  }

  std::vector<int> roots;
  const SolidSlicer::Piece piece = slicer.MostNegativePiece(lo, &roots);
  DECANT_DEMAND(piece.root >= 0);
  const Plane cut = Plane::Horizontal(lo);

  TriangleMesh surface;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> cap_edges;
  auto add_vertex = [&surface](const Eigen::Vector3d& p) {
    surface.vertices.push_back(p);
    return static_cast<int>(surface.vertices.size()) - 1;
  };
  // Clipped pieces become triangles of their own; welding afterwards makes them one surface.
  for (int f = 0; f < static_cast<int>(solid.triangles.size()); ++f) {
    if (roots[f] != piece.root) continue;
    const auto t = Corners(solid, solid.triangles[f]);
    std::array<ClipVertex, 4> poly;
    const int n = ClipTriangle(t, cut, &poly);
    for (int k = 1; k + 1 < n; ++k) {
      surface.triangles.emplace_back(add_vertex(poly[0].p), add_vertex(poly[k].p),
                                     add_vertex(poly[k + 1].p));
    }
    for (int k = 0; k < n; ++k) {
      const ClipVertex& a = poly[k];
      const ClipVertex& b = poly[(k + 1) % n];
      if (a.on_plane && b.on_plane && (a.p - b.p).squaredNorm() > 0.0)
        cap_edges.emplace_back(a.p, b.p);
    }
  }
  if (cap_edges.empty()) throw InputError("no cavity: the inside surface has no opening");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> rim;
  rim.reserve(cap_edges.size());
  for (const auto& [a, b] : cap_edges) {
    centre += a;
    rim.push_back(a);
  }
  centre /= static_cast<double>(cap_edges.size());
  centre.z() = lo;
  for (const auto& [a, b] : cap_edges) {
    surface.triangles.emplace_back(add_vertex(centre), add_vertex(b), add_vertex(a));
  }
  // Exact weld: shared cut points were computed identically on both sides of each edge.
  RepairMesh(&surface, 0.0);
  surface.FlipOrientation();
  if (CheckClosed(surface).closed() && surface.SignedVolume() < 0.0) surface.FlipOrientation();
  return Cavity(std::move(surface), std::move(rim));
}

double Cavity::VolumeBelowMl(const Plane& plane_R) const {
  return std::max(0.0, VolumeBelow(surface_, plane_R, surface_centre_) * kCubicMetresToMl);
}

double Cavity::VolumeAtHeightMl(double height_m) const {
  if (height_m <= floor_height_m_) return 0.0;
  if (height_m >= rim_height_m_) return capacity_ml_;
  // VolumeBelowMl(Plane::Horizontal(height_m)), passing over the triangles wholly above the
  // plane by their lowest corner alone (a corner's signed distance, z - h, is positive exactly
  // when z > h).
  const double below = VolumeBelow(surface_, Plane::Horizontal(height_m), surface_centre_,
                                   [&](std::size_t f) { return lowest_z_[f] > height_m; });
  return std::clamp(std::max(0.0, below * kCubicMetresToMl), 0.0, capacity_ml_);
}

namespace {

// The height at which `volume_at` (the volume below a height, rising with it) reaches
// `volume_ml`, by bisection to 1e-9 m over [lo, hi].
template <typename VolumeAt>
double Bisect(double volume_ml, double lo, double hi, VolumeAt&& volume_at) {
  while (hi - lo > 1e-9) {
    const double mid = 0.5 * (lo + hi);
    (volume_at(mid) < volume_ml ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

void Cavity::CheckVolume(double volume_ml) const {
  if (!(volume_ml >= 0.0 && volume_ml <= capacity_ml_)) {
    throw InputError("volume " + std::to_string(volume_ml) + " ml is outside [0, " +
                     std::to_string(capacity_ml_) + "] ml, the container's capacity");
  }
}

double Cavity::HeightForVolumeM(double volume_ml) const {
  CheckVolume(volume_ml);
  return Bisect(volume_ml, floor_height_m_, rim_height_m_,
                [this](double h) { return VolumeAtHeightMl(h); });
}

std::vector<double> Cavity::FillHeightTable(std::span<const double> volumes_ml) const {
  for (double v : volumes_ml)
    CheckVolume(v);
  // Every bisection starts from the same interval, so the heights it tries first are the same
  // for every volume (the first nine or so, for volumes a millilitre apart): each is cut once.
  // The same heights as HeightForVolumeM's, one volume at a time.
  std::unordered_map<double, double> cut;
  const auto volume_at = [&](double h) {
    const auto [it, first] = cut.try_emplace(h, 0.0);
    if (first) it->second = VolumeAtHeightMl(h);
    return it->second;
  };
  std::vector<double> heights;
  heights.reserve(volumes_ml.size());
  for (double v : volumes_ml)
    heights.push_back(Bisect(v, floor_height_m_, rim_height_m_, volume_at));
  return heights;
}

Plane Cavity::SpillPlane(const Eigen::Vector3d& up_R) const {
  const Eigen::Vector3d n = up_R.normalized();
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& p : rim_points_)
    lowest = std::min(lowest, n.dot(p));
  return Plane{n, lowest};
}

double Cavity::CapacityWhenTiltedMl(const Eigen::Vector3d& up_R) const {
  return VolumeBelowMl(SpillPlane(up_R));
}

}  // namespace decant::geometry

namespace decant::geometry {

double Cavity::LipTiltRad(double volume_ml) const {
  if (!(volume_ml >= 0.0 && volume_ml <= capacity_ml_)) {
    throw InputError("volume " + std::to_string(volume_ml) + " ml is outside [0, " +
                     std::to_string(capacity_ml_) + "] ml, the container's capacity");
  }
  double lo = 0.0;
  double hi = M_PI;
  while (hi - lo > 1e-6) {
    const double mid = 0.5 * (lo + hi);
    (CapacityWhenTiltedMl(UpWhenTilted(mid)) > volume_ml ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace decant::geometry
