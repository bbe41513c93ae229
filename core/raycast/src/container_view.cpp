#include "decant/raycast/container_view.h"

namespace decant::raycast {

std::vector<Ray> CameraRays(const sensors::Camera& camera) {
  const auto& k = camera.intrinsics;
  std::vector<Ray> rays(static_cast<std::size_t>(k.width) * k.height);
  const Eigen::Vector3f origin = camera.Origin_W().cast<float>();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      Ray& r = rays[static_cast<std::size_t>(v) * k.width + u];
      r.origin = origin;
      r.direction = camera.RayDirection_W(u, v).cast<float>();
    }
  }
  return rays;
}

ContainerHits CastAtContainer(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                              std::span<const Ray> rays) {
  Scene solid, cavity;
  solid.AddMesh(container.solid(), X_WR);
  solid.Commit();
  cavity.AddMesh(container.cavity().ViewSurface(), X_WR);
  cavity.Commit();
  ContainerHits hits;
  hits.solid.resize(rays.size());
  hits.cavity.resize(rays.size());
  solid.CastBatch(rays, hits.solid);
  cavity.CastBatch(rays, hits.cavity);
  return hits;
}

}  // namespace decant::raycast
