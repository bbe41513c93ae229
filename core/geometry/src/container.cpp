#include "decant/geometry/container.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"

namespace decant::geometry {
namespace {

using nlohmann::json;

using FieldReader = JsonFields;

Rgb Colour(const JsonFields& f, const std::string& key, const Rgb& fallback) {
  if (!f.Has(key)) return fallback;
  const json& value = f.Raw(key);
  const std::string expected = "[r, g, b] with values in [0, 1]";
  if (!value.is_array() || value.size() != 3) f.Fail(f.Name(key), expected);
  Rgb rgb;
  for (int k = 0; k < 3; ++k) {
    if (!value[k].is_number() || value[k].get<double>() < 0.0 || value[k].get<double>() > 1.0) {
      f.Fail(f.Name(key), expected);
    }
    rgb[k] = value[k].get<double>();
  }
  return rgb;
}

void Require(bool ok, const std::string& where, const std::string& field, double value,
             const std::string& condition) {
  if (!ok) {
    std::ostringstream msg;
    msg << where << ": " << field << " = " << value << ": expected " << condition;
    throw InputError(msg.str());
  }
}

// Revolves a polyline of (radius, height) points about +Z into a closed surface. A point with
// zero radius becomes one vertex on the axis. The result is oriented outward.
TriangleMesh Revolve(const std::vector<std::array<double, 2>>& polyline, int segments) {
  TriangleMesh mesh;
  std::vector<std::vector<int>> rings;
  for (const auto& [r, z] : polyline) {
    std::vector<int> ring;
    if (r == 0.0) {
      ring.assign(segments, static_cast<int>(mesh.vertices.size()));
      mesh.vertices.emplace_back(0.0, 0.0, z);
    } else {
      for (int j = 0; j < segments; ++j) {
        const double theta = 2.0 * M_PI * j / segments;
        ring.push_back(static_cast<int>(mesh.vertices.size()));
        mesh.vertices.emplace_back(r * std::cos(theta), r * std::sin(theta), z);
      }
    }
    rings.push_back(std::move(ring));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) {
    for (int j = 0; j < segments; ++j) {
      const int jn = (j + 1) % segments;
      const int a = rings[k][j], b = rings[k][jn], c = rings[k + 1][jn], d = rings[k + 1][j];
      if (a != b) mesh.triangles.emplace_back(a, b, c);
      if (c != d) mesh.triangles.emplace_back(a, c, d);
    }
  }
  if (mesh.SignedVolume() < 0.0) mesh.FlipOrientation();
  return mesh;
}

double OuterRadiusAt(const RevolutionProfile& p, double z) {
  const double h = z - p.bottom_thickness_m;
  const auto& in = p.inner;
  if (h <= in.front()[0]) return in.front()[1] + p.wall_thickness_m;
  for (std::size_t i = 1; i < in.size(); ++i) {
    if (h <= in[i][0]) {
      const double s = (h - in[i - 1][0]) / (in[i][0] - in[i - 1][0]);
      return in[i - 1][1] + s * (in[i][1] - in[i - 1][1]) + p.wall_thickness_m;
    }
  }
  return in.back()[1] + p.wall_thickness_m;
}

TriangleMesh GenerateHandle(const RevolutionProfile& p, const HandleSpec& h) {
  constexpr int kAlong = 40;
  constexpr int kAround = 16;
  const double b = 0.5 * h.span_m;
  const double r = 0.5 * h.thickness_m;
  // The ends sit in the middle of the wall, so the end caps are hidden inside it.
  const double x_low = OuterRadiusAt(p, h.centre_height_m - b) - 0.5 * p.wall_thickness_m;
  const double x_high = OuterRadiusAt(p, h.centre_height_m + b) - 0.5 * p.wall_thickness_m;
  TriangleMesh tube;
  std::vector<Eigen::Vector3d> centres;
  for (int i = 0; i <= kAlong; ++i) {
    const double phi = -M_PI / 2.0 + M_PI * i / kAlong;
    const double x0 = x_low + (x_high - x_low) * 0.5 * (std::sin(phi) + 1.0);
    const Eigen::Vector3d c(x0 + h.reach_m * std::cos(phi), 0.0,
                            h.centre_height_m + b * std::sin(phi));
    const Eigen::Vector3d tangent =
        Eigen::Vector3d(-h.reach_m * std::sin(phi) + 0.5 * (x_high - x_low) * std::cos(phi), 0.0,
                        b * std::cos(phi))
            .normalized();
    const Eigen::Vector3d normal = tangent.cross(Eigen::Vector3d::UnitY());
    centres.push_back(c);
    for (int j = 0; j < kAround; ++j) {
      const double psi = 2.0 * M_PI * j / kAround;
      tube.vertices.push_back(
          c + r * (std::cos(psi) * normal + std::sin(psi) * Eigen::Vector3d::UnitY()));
    }
  }
  for (int i = 0; i < kAlong; ++i) {
    for (int j = 0; j < kAround; ++j) {
      const int jn = (j + 1) % kAround;
      const int a = i * kAround + j, bb = i * kAround + jn;
      const int c = (i + 1) * kAround + jn, d = (i + 1) * kAround + j;
      tube.triangles.emplace_back(a, bb, c);
      tube.triangles.emplace_back(a, c, d);
    }
  }
  for (int end = 0; end < 2; ++end) {
    const int centre = static_cast<int>(tube.vertices.size());
    tube.vertices.push_back(centres[end == 0 ? 0 : kAlong]);
    const int base = end == 0 ? 0 : kAlong * kAround;
    for (int j = 0; j < kAround; ++j) {
      const int jn = (j + 1) % kAround;
      if (end == 0) {
        tube.triangles.emplace_back(centre, base + jn, base + j);
      } else {
        tube.triangles.emplace_back(centre, base + j, base + jn);
      }
    }
  }
  if (tube.SignedVolume() < 0.0) tube.FlipOrientation();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::AngleAxisd(h.azimuth_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tube.Transform(X);
  return tube;
}

RevolutionProfile ParseProfile(const FieldReader& f) {
  RevolutionProfile p;
  const json& inner = f.Raw("inner");
  const std::string inner_name = f.Name("inner");
  if (!inner.is_array() || inner.size() < 2) {
    f.Fail(inner_name, "an array of at least two [height_m, radius_m] pairs");
  }
  for (const auto& point : inner) {
    if (!point.is_array() || point.size() != 2 || !point[0].is_number() || !point[1].is_number()) {
      f.Fail(inner_name, "an array of [height_m, radius_m] pairs");
    }
    p.inner.push_back({point[0].get<double>(), point[1].get<double>()});
  }
  p.wall_thickness_m = f.Number("wall_thickness_m", p.wall_thickness_m);
  p.bottom_thickness_m = f.Number("bottom_thickness_m", p.bottom_thickness_m);
  p.foot_radius_m = f.Number("foot_radius_m", p.foot_radius_m);
  p.segments = f.Integer("segments", p.segments);
  if (f.Has("handle")) {
    const FieldReader hf = f.Object("handle");
    HandleSpec h;
    h.centre_height_m = hf.Number("centre_height_m");
    h.span_m = hf.Number("span_m");
    h.reach_m = hf.Number("reach_m");
    h.thickness_m = hf.Number("thickness_m");
    h.azimuth_deg = hf.Number("azimuth_deg", 0.0);
    p.handle = h;
  }
  p.Validate(f.what() + ": profile");
  return p;
}

struct Built {
  TriangleMesh solid;
  std::optional<Cavity> cavity;
  std::vector<std::string> repairs;
};

Built Build(const ContainerDefinition& d) {
  Built built;
  if (d.profile) {
    built.solid = GenerateSolid(*d.profile);
    built.cavity = GenerateCavity(*d.profile);
    return built;
  }
  DECANT_DEMAND(d.mesh.has_value());
  const std::filesystem::path file =
      d.directory.empty() ? d.mesh->file : d.directory / d.mesh->file;
  LoadedMesh loaded = LoadMesh(file, d.mesh->load);
  built.repairs = loaded.repairs.Describe();
  if (loaded.closedness.nonmanifold_edges > 0) {
    built.repairs.push_back("kept " + std::to_string(loaded.closedness.nonmanifold_edges) +
                            " pinch edges (more than two triangles on one edge); volumes are "
                            "unaffected");
  }
  built.solid = std::move(loaded.mesh);
  try {
    built.cavity = Cavity::FromSolid(built.solid);
  } catch (const InputError& e) {
    throw InputError("mesh '" + file.string() + "': " + e.what());
  }
  return built;
}

}  // namespace

void HandleSpec::Validate(const std::string& where) const {
  Require(centre_height_m > 0.0, where, "handle.centre_height_m", centre_height_m, "> 0");
  Require(span_m > 0.0, where, "handle.span_m", span_m, "> 0");
  Require(reach_m > 0.0, where, "handle.reach_m", reach_m, "> 0");
  Require(thickness_m > 0.0 && thickness_m < span_m, where, "handle.thickness_m", thickness_m,
          "0 < thickness_m < span_m");
  Require(std::isfinite(azimuth_deg), where, "handle.azimuth_deg", azimuth_deg, "finite");
}

void RevolutionProfile::Validate(const std::string& where) const {
  if (inner.size() < 2) {
    throw InputError(where + ": inner: expected at least two [height_m, radius_m] pairs");
  }
  Require(inner.front()[0] == 0.0, where, "inner[0] height", inner.front()[0],
          "0 (the inside of the bottom)");
  for (std::size_t i = 0; i < inner.size(); ++i) {
    const std::string name = "inner[" + std::to_string(i) + "]";
    Require(std::isfinite(inner[i][1]) && inner[i][1] >= 0.0 && inner[i][1] <= 0.5, where,
            name + " radius", inner[i][1], "0 <= radius <= 0.5 m");
    if (i > 0) {
      Require(inner[i][0] > inner[i - 1][0] && inner[i][0] <= 1.0, where, name + " height",
              inner[i][0], "strictly increasing and <= 1 m");
    }
  }
  Require(inner.back()[1] > 0.0, where, "rim radius", inner.back()[1], "> 0");
  Require(wall_thickness_m > 0.0 && wall_thickness_m <= 0.05, where, "wall_thickness_m",
          wall_thickness_m, "0 < wall_thickness_m <= 0.05");
  Require(bottom_thickness_m > 0.0 && bottom_thickness_m <= 0.05, where, "bottom_thickness_m",
          bottom_thickness_m, "0 < bottom_thickness_m <= 0.05");
  Require(foot_radius_m >= 0.0 && foot_radius_m <= 0.5, where, "foot_radius_m", foot_radius_m,
          "0 <= foot_radius_m <= 0.5");
  Require(segments >= 8 && segments <= 1024, where, "segments", segments, "8 <= segments <= 1024");
  if (handle) {
    handle->Validate(where);
    Require(handle->centre_height_m - 0.5 * handle->span_m > 0.0 &&
                handle->centre_height_m + 0.5 * handle->span_m < rim_height_m(),
            where, "handle.centre_height_m", handle->centre_height_m,
            "the handle's ends between the foot and the rim");
  }
}

std::string ContainerDefinition::MeshDescription() const {
  if (profile) return "generated from profile";
  return mesh ? (directory.empty() ? mesh->file : directory / mesh->file).string() : "";
}

ContainerDefinition ReadContainerDefinition(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "container.json";
  const json root = ReadJsonFile(file, "container definition");
  const FieldReader f(root, "container definition '" + file.string() + "'");
  ContainerDefinition d;
  d.directory = dir;
  if (f.Integer("format", 1) != 1) f.Fail("format", "1 (the only format this Decant reads)");
  d.id = f.String("id");
  d.name = f.String("name", d.id);
  d.role = f.String("role", "target");
  if (d.role != "target" && d.role != "source") f.Fail("role", "\"target\" or \"source\"");
  if (f.Has("colours")) {
    const FieldReader c = f.Object("colours");
    d.colours.outer = Colour(c, "outer", d.colours.outer);
    d.colours.inner = Colour(c, "inner", d.colours.inner);
  }
  if (f.Has("profile") == f.Has("mesh"))
    f.Fail("profile|mesh", "exactly one of 'profile' and 'mesh'");
  if (f.Has("profile")) {
    d.profile = ParseProfile(f.Object("profile"));
  } else {
    const FieldReader m = f.Object("mesh");
    MeshSource source;
    source.file = m.String("file");
    source.load.scale = m.Number("scale", 1.0);
    try {
      source.load.up = ParseUpAxis(m.String("up", "z"));
    } catch (const InputError&) {
      m.Fail(m.Name("up"), "\"z\" or \"y\"");
    }
    d.mesh = source;
  }
  return d;
}

std::vector<ContainerDefinition> ReadContainerCatalog(const std::filesystem::path& root) {
  if (!std::filesystem::is_directory(root)) {
    throw InputError("container catalogue '" + root.string() + "': not a directory");
  }
  std::vector<ContainerDefinition> catalog;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    if (entry.is_directory() && std::filesystem::exists(entry.path() / "container.json")) {
      catalog.push_back(ReadContainerDefinition(entry.path()));
    }
  }
  std::sort(catalog.begin(), catalog.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  return catalog;
}

Container ReadCatalogContainer(const std::filesystem::path& root, const std::string& id) {
  for (auto& d : ReadContainerCatalog(root)) {
    if (d.id == id) return Container(std::move(d));
  }
  throw InputError("container '" + id +
                   "': no such built-in container (see `decant-cli containers`)");
}

TriangleMesh GenerateSolid(const RevolutionProfile& p) {
  p.Validate("profile");
  const double b = p.bottom_thickness_m;
  const double w = p.wall_thickness_m;
  std::vector<std::array<double, 2>> polyline;  // (radius, height)
  polyline.push_back({0.0, 0.0});
  polyline.push_back({p.foot_radius_m > 0.0 ? p.foot_radius_m : p.inner.front()[1] + w, 0.0});
  for (const auto& [h, r] : p.inner)
    polyline.push_back({r + w, b + h});
  for (auto it = p.inner.rbegin(); it != p.inner.rend(); ++it)
    polyline.push_back({(*it)[1], b + (*it)[0]});
  if (p.inner.front()[1] > 0.0) polyline.push_back({0.0, b});
  TriangleMesh solid = Revolve(polyline, p.segments);
  if (p.handle) solid.Append(GenerateHandle(p, *p.handle));
  return solid;
}

Cavity GenerateCavity(const RevolutionProfile& p) {
  p.Validate("profile");
  const double b = p.bottom_thickness_m;
  std::vector<std::array<double, 2>> polyline;
  if (p.inner.front()[1] > 0.0) polyline.push_back({0.0, b});
  for (const auto& [h, r] : p.inner)
    polyline.push_back({r, b + h});
  polyline.push_back({0.0, p.rim_height_m()});
  TriangleMesh surface = Revolve(polyline, p.segments);
  std::vector<Eigen::Vector3d> rim;
  const double r = p.inner.back()[1];
  for (int j = 0; j < p.segments; ++j) {
    const double theta = 2.0 * M_PI * j / p.segments;
    rim.emplace_back(r * std::cos(theta), r * std::sin(theta), p.rim_height_m());
  }
  return Cavity(std::move(surface), std::move(rim));
}

Container::Container(ContainerDefinition definition)
    : Container([&definition]() -> Container {
        Built built = Build(definition);
        return Container(std::move(definition), std::move(built.solid), std::move(*built.cavity),
                         std::move(built.repairs));
      }()) {}

Container::Container(ContainerDefinition definition, TriangleMesh solid, Cavity cavity,
                     std::vector<std::string> repairs)
    : definition_(std::move(definition)),
      solid_(std::move(solid)),
      cavity_(std::move(cavity)),
      repairs_(std::move(repairs)) {}

Container Container::FromMeshFile(const std::filesystem::path& file, const MeshLoadOptions& load) {
  ContainerDefinition d;
  d.id = file.stem().string();
  d.name = file.filename().string();
  d.mesh = MeshSource{file, load};
  return Container(std::move(d));
}

}  // namespace decant::geometry
