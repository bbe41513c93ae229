#include "decant/geometry/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <system_error>
#include <vector>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include "decant/base/error.h"

namespace decant::geometry {
namespace {

std::string Quoted(const std::filesystem::path& path) {
  return "mesh '" + path.string() + "'";
}

std::string Format(double value, int precision = 3) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(precision);
  out << value;
  return out.str();
}

}  // namespace

UpAxis ParseUpAxis(std::string_view text) {
  std::string lower(text);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "z") return UpAxis::kZ;
  if (lower == "y") return UpAxis::kY;
  throw InputError("up axis '" + std::string(text) + "': expected 'z' or 'y'");
}

std::string ToString(UpAxis up) {
  return up == UpAxis::kZ ? "z" : "y";
}

namespace {

constexpr std::uintmax_t kMaxMeshFileBytes = 1024ull << 20;

// A PLY header declares how many of each element follow; assimp reserves that many before
// reading them, and its reader crashes or hangs on headers it half understands (a "plY" magic,
// "end_header\v", a misspelt keyword: tests/data/fuzz/mesh_ply). So a PLY (by extension or by
// magic) must have a header of exactly the grammar the format defines, counts that fit in the
// file (every property of every element takes at least a byte), and, in ASCII, a body of numbers.
// An ASCII PLY body as the header declares it, row by row: each scalar a finite number, each list
// a count of at most kMaxPlyList then that many numbers. assimp's reader allocates whatever a
// list count says (a 447-byte file asked it for gigabytes: fuzz_mesh_ply).
constexpr long kMaxPlyList = 64;

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<bool> lists;  // per property: a list (true) or a scalar
};

void CheckPlyAsciiBody(std::istream& in, const std::vector<PlyElement>& elements,
                       const std::function<void(const std::string&)>& refuse) {
  std::string token;
  auto number = [&](const std::string& where) {
    if (!(in >> token)) refuse("the ASCII body ends inside " + where);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(v) || std::abs(v) > 1e30)
      refuse("the ASCII body's '" + token.substr(0, 40) + "' in " + where + " is not a number");
    return v;
  };
  for (const PlyElement& e : elements) {
    for (long long row = 0; row < e.count; ++row) {
      const std::string where = "element '" + e.name + "' row " + std::to_string(row + 1);
      for (const bool list : e.lists) {
        if (!list) {
          number(where);
          continue;
        }
        const double n = number(where);
        if (n != std::floor(n) || n < 0 || n > kMaxPlyList)
          refuse("a list in " + where + " holds " + token.substr(0, 40) + " items; expected 0.." +
                 std::to_string(kMaxPlyList));
        for (int k = 0; k < static_cast<int>(n); ++k)
          number(where);
      }
    }
  }
}

void CheckPlyHeader(const std::filesystem::path& path, std::uintmax_t file_bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  std::string lower = path.extension().string();
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  std::string magic = line.substr(0, 3);
  std::transform(magic.begin(), magic.end(), magic.begin(), ::tolower);
  if (lower != ".ply" && magic != "ply") return;  // not a PLY: assimp's call
  auto refuse = [&](const std::string& why) {
    throw InputError(Quoted(path) + ": PLY header: " + why);
  };
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "ply") refuse("the first line is not 'ply'");
  static const std::set<std::string> kTypes{
      "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  long double need = 0.0L, count = 0.0L;
  bool ascii = false, format = false, element = false;
  std::vector<PlyElement> elements;
  for (int lines = 0; std::getline(in, line); ++lines) {
    if (lines > 10000) refuse("more than 10000 lines");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;)
      w.push_back(word);
    if (line.find_first_of("\v\f") != std::string::npos) refuse("a control character");
    if (w.empty()) refuse("an empty line");
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (format || w.size() != 3 || w[2] != "1.0" ||
          (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
        refuse("bad format line '" + line + "'");
      format = true;
      ascii = w[1] == "ascii";
    } else if (w[0] == "element") {
      if (!format || w.size() != 3 || w[2].find_first_not_of("0123456789") != std::string::npos ||
          w[2].size() > 12)
        refuse("bad element line '" + line + "'");
      count = std::stold(w[2]);
      elements.push_back({w[1], std::stoll(w[2]), {}});
      element = true;
    } else if (w[0] == "property") {
      const bool list = w.size() == 5 && w[1] == "list" && kTypes.count(w[2]) && kTypes.count(w[3]);
      const bool scalar = w.size() == 3 && kTypes.count(w[1]);
      if (!element || !(list || scalar)) refuse("bad property line '" + line + "'");
      elements.back().lists.push_back(list);
      need += count;  // at least a byte per property per element
      if (need > static_cast<long double>(file_bytes)) {
        std::ostringstream why;
        why << "it declares more elements than the file's " << file_bytes << " bytes can hold ("
            << static_cast<double>(count) << " of one element)";
        refuse(why.str());
      }
    } else if (w[0] == "end_header") {
      if (line != "end_header") refuse("'end_header' is not alone on its line");
      if (!format) refuse("no format line");
      if (ascii) {
        const auto body = in.tellg();
        char c;
        while (in.get(c)) {
          if (!(std::isdigit(static_cast<unsigned char>(c)) || c == ' ' || c == '\n' || c == '\r' ||
                c == '\t' || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E'))
            refuse("the ASCII body holds a character that is not part of a number");
        }
        in.clear();
        in.seekg(body);
        CheckPlyAsciiBody(in, elements, refuse);
      }
      return;
    } else {
      refuse("unknown keyword '" + w[0] + "'");
    }
  }
  refuse("no end_header");
}

}  // namespace

void MeshLoadOptions::Validate() const {
  if (!(scale > 0.0 && scale <= 1000.0)) {
    throw InputError("scale = " + std::to_string(scale) + ": expected 0 < scale <= 1000");
  }
  if (!(max_extent_m > 0.0 && max_extent_m <= 100.0)) {
    throw InputError("max_extent_m = " + std::to_string(max_extent_m) +
                     ": expected 0 < max_extent_m <= 100");
  }
  if (max_triangles < 4 || max_triangles > 5000000) {
    throw InputError("max_triangles = " + std::to_string(max_triangles) +
                     ": expected 4 <= max_triangles <= 5000000");
  }
  if (!(weld_tolerance_m >= 0.0 && weld_tolerance_m <= 1e-3)) {
    throw InputError("weld_tolerance_m = " + std::to_string(weld_tolerance_m) +
                     ": expected 0 <= weld_tolerance_m <= 0.001");
  }
}

LoadedMesh LoadMesh(const std::filesystem::path& path, const MeshLoadOptions& options) {
  options.Validate();
  if (!std::filesystem::exists(path)) throw InputError(Quoted(path) + ": no such file");
  if (std::filesystem::is_directory(path)) throw InputError(Quoted(path) + ": is a directory");
  const std::uintmax_t bytes = std::filesystem::file_size(path);
  if (bytes > kMaxMeshFileBytes) {
    throw InputError(Quoted(path) + ": " + std::to_string(bytes >> 20) +
                     " MB; expected at most 1024 MB (decimate the mesh)");
  }
  CheckPlyHeader(path, bytes);

  // No assimp post-processing: Debian's assimp is built with its assertions on, and its
  // triangulation and vertex-joining steps abort the process on a hostile file's faces (found by
  // fuzz_mesh_ply). Decant triangulates, checks every index and welds (RepairMesh) itself.
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path.string(), 0);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError(Quoted(path) + ": cannot read: " + importer.GetErrorString());
  }

  LoadedMesh loaded;
  TriangleMesh& mesh = loaded.mesh;
  // Each node's meshes in world coordinates (the node transforms PreTransformVertices applied).
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> nodes{{scene->mRootNode, aiMatrix4x4()}};
  std::size_t visited = 0;
  while (!nodes.empty()) {
    const auto [node, parent] = nodes.back();
    nodes.pop_back();
    if (++visited > 100000) throw InputError(Quoted(path) + ": more than 100000 nodes");
    const aiMatrix4x4 X = parent * node->mTransformation;
    for (unsigned k = 0; k < node->mNumChildren; ++k)
      nodes.emplace_back(node->mChildren[k], X);
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      if (node->mMeshes[k] >= scene->mNumMeshes)
        throw InputError(Quoted(path) + ": bad mesh index");
      const aiMesh* am = scene->mMeshes[node->mMeshes[k]];
      const int offset = static_cast<int>(mesh.vertices.size());
      for (unsigned i = 0; i < am->mNumVertices; ++i) {
        const aiVector3D v = X * am->mVertices[i];
        mesh.vertices.emplace_back(v.x, v.y, v.z);
      }
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        // Points and lines are not surfaces; a polygon becomes a fan of triangles.
        if (face.mNumIndices < 3) continue;
        for (unsigned i = 0; i < face.mNumIndices; ++i) {
          if (face.mIndices[i] >= am->mNumVertices) {
            throw InputError(Quoted(path) + ": face " + std::to_string(f) + " names vertex " +
                             std::to_string(face.mIndices[i]) + " of " +
                             std::to_string(am->mNumVertices));
          }
        }
        for (unsigned i = 1; i + 1 < face.mNumIndices; ++i) {
          mesh.triangles.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                      offset + static_cast<int>(face.mIndices[i]),
                                      offset + static_cast<int>(face.mIndices[i + 1]));
        }
        if (mesh.triangles.size() > options.max_triangles) {
          throw InputError(Quoted(path) + ": more than " + std::to_string(options.max_triangles) +
                           " triangles (decimate the mesh: a container needs a few tens of "
                           "thousands)");
        }
      }
    }
  }
  loaded.file_vertices = mesh.vertices.size();
  loaded.file_triangles = mesh.triangles.size();
  if (mesh.triangles.empty()) {
    throw InputError(Quoted(path) + ": empty: the file holds no triangles");
  }
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite()) throw InputError(Quoted(path) + ": a vertex coordinate is not finite");
  }

  // Units and axes.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (options.up == UpAxis::kY) {
    X.linear() = Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  for (auto& v : mesh.vertices)
    v = X * (v * options.scale);

  const Eigen::Vector3d extent = mesh.Bounds().sizes();
  Eigen::Index axis = 0;
  const double largest = extent.maxCoeff(&axis);
  if (largest > options.max_extent_m) {
    const char* names = "xyz";
    std::string hint = largest > 1000.0 * options.max_extent_m ? " (try --scale 0.000001)"
                       : largest > 10.0 * options.max_extent_m ? " (try --scale 0.001)"
                                                               : " (try --scale 0.01)";
    throw InputError(Quoted(path) + ": extent " + Format(largest, 1) + " m along " + names[axis] +
                     "; expected metres" + hint);
  }

  loaded.repairs = RepairMesh(&mesh, options.weld_tolerance_m);
  if (mesh.triangles.empty()) {
    throw InputError(Quoted(path) + ": degenerate: all " + std::to_string(loaded.file_triangles) +
                     " triangles have zero area");
  }
  const Eigen::Vector3d repaired_extent = mesh.Bounds().sizes();
  if (repaired_extent.minCoeff() < 1e-3) {
    throw InputError(Quoted(path) + ": degenerate: it is flat (extent " +
                     Format(repaired_extent.minCoeff() * 1000.0, 3) +
                     " mm along one axis); a container must enclose a volume");
  }

  loaded.closedness = CheckClosed(mesh);
  if (options.require_closed && !loaded.closedness.closed()) {
    throw InputError(Quoted(path) +
                     ": not watertight: " + std::to_string(loaded.closedness.boundary_edges) +
                     " open (boundary) edges after welding; a solid container mesh must be a "
                     "closed surface");
  }

  // Lowest point at z = 0.
  const double z_min = mesh.Bounds().min().z();
  for (auto& v : mesh.vertices)
    v.z() -= z_min;
  return loaded;
}

void SaveMesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const char* format = ext == ".obj"   ? "objnomtl"
                       : ext == ".stl" ? "stlb"
                       : ext == ".ply" ? "plyb"
                                       : nullptr;
  if (format == nullptr) {
    throw InputError(Quoted(path) + ": unknown extension '" + ext +
                     "'; expected .obj, .stl or .ply");
  }

  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mRootNode->mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMeshes = 1;
  auto* am = new aiMesh();
  scene.mMeshes = new aiMesh* [1] { am };
  am->mMaterialIndex = 0;
  am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  am->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  am->mVertices = new aiVector3D[am->mNumVertices];
  for (unsigned i = 0; i < am->mNumVertices; ++i) {
    const auto& v = mesh.vertices[i];
    am->mVertices[i] = aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()),
                                  static_cast<ai_real>(v.z()));
  }
  am->mNumFaces = static_cast<unsigned>(mesh.triangles.size());
  am->mFaces = new aiFace[am->mNumFaces];
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    aiFace& face = am->mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k)
      face.mIndices[k] = static_cast<unsigned>(mesh.triangles[f][k]);
  }

  const std::filesystem::path folder = path.parent_path().empty() ? "." : path.parent_path();
  if (!std::filesystem::is_directory(folder))
    throw InputError(Quoted(path) + ": cannot write: its folder '" + folder.string() +
                     "' does not exist");
  const std::filesystem::path tmp = path.string() + ".partial";
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, format, tmp.string()) != AI_SUCCESS) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw InputError(Quoted(path) + ": cannot write: " + exporter.GetErrorString());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(Quoted(path) + ": cannot write: " + ec.message());
  }
}

}  // namespace decant::geometry
