// Ray casting against triangle meshes, on Embree 3 (kept out of this header).
//
// A Scene holds meshes placed in one frame (usually the world W); Cast* returns, for each ray,
// the nearest hit: distance along the ray (in units of the direction's length), which mesh,
// which triangle, and that triangle's outward normal (from the mesh's winding, not Embree's
// convention). Scenes are cheap to build: a moving object goes in a small scene rebuilt per
// frame, the static world in one built once. Casting is thread-safe on a committed scene.
#pragma once

#include <limits>
#include <memory>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "decant/geometry/mesh.h"

namespace decant::raycast {

struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();
  float t_near = 0.0f;
  float t_far = std::numeric_limits<float>::infinity();
};

struct Hit {
  float t = std::numeric_limits<float>::infinity();
  int mesh = -1;                                     // the id AddMesh returned; -1: no hit
  int triangle = -1;                                 // index into that mesh's triangles
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, outward, in the scene's frame
  bool hit() const { return mesh >= 0; }
};

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Adds `mesh` placed at X_SM (mesh frame M in the scene frame S); returns its id (0, 1, ...).
  // The mesh is copied. Invalidates a previous Commit.
  int AddMesh(const geometry::TriangleMesh& mesh,
              const Eigen::Isometry3d& X_SM = Eigen::Isometry3d::Identity());
  // Builds the acceleration structure. Must be called after the last AddMesh and before casting.
  void Commit();
  bool committed() const;
  int mesh_count() const;

  Hit Cast(const Ray& ray) const;
  // Casts `rays` in packets of 16 (Embree's rtcIntersect16); hits[i] answers rays[i].
  void CastBatch(std::span<const Ray> rays, std::span<Hit> hits) const;
  // Rays from one origin along R * directions[i] (a camera's rays, rotated into the scene's
  // frame), in packets of 16, without building Rays first.
  void CastFan(const Eigen::Vector3f& origin, const Eigen::Matrix3f& R,
               std::span<const Eigen::Vector3f> directions, std::span<Hit> hits) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::raycast
